//! Regime maps: the classification of sampled cells agrees with single `lyapunov` runs of the
//! same parameters; the map does not depend on the thread count; bad axes are refused before any
//! work; the image has the requested size.

use pendulab::analysis::regime::{check_axes, regime_map, Colouring, RegimeAxis, RegimeMap};
use pendulab::cli::lyapunov::lyapunov_report;
use pendulab::cli::IntegratorArg;
use pendulab::plot::regime_image;
use pendulab::preset::Preset;

fn base() -> Preset {
    let mut p = Preset::bundled("chaos").unwrap();
    p.run.steps_per_period = 100;
    p.run.transient = 300;
    p.run.periods = 100;
    p
}

fn map(threads: usize, colouring: Colouring) -> RegimeMap {
    let x = RegimeAxis::parse("gamma:1.86:2.22:4").unwrap();
    let y = RegimeAxis::parse("d:0.15:0.35:3").unwrap();
    rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .unwrap()
        .install(|| regime_map(&base(), x, y, colouring, |_| {}, None).unwrap())
}

#[test]
fn cells_agree_with_single_lyapunov_runs() {
    let m = map(2, Colouring::Period);
    let mut kinds = std::collections::BTreeSet::new();
    for (k, cell) in m.cells.iter().enumerate() {
        if k % 2 == 1 {
            continue; // every other cell is sampled
        }
        let mut p = base();
        p.apply_overrides(&[format!("gamma={}", cell.x), format!("d={}", cell.y)])
            .unwrap();
        let single = lyapunov_report(&p, IntegratorArg::Rk4, false).unwrap();
        assert_eq!(
            cell.class.label(),
            single.attractor.label(),
            "cell gamma={} d={}",
            cell.x,
            cell.y
        );
        kinds.insert(cell.class.label());
    }
    // the sample covers periodic and chaotic cells
    assert!(kinds.iter().any(|k| k.starts_with("period-")), "{kinds:?}");
    assert!(kinds.contains("chaotic"), "{kinds:?}");
}

#[test]
fn identical_maps_with_one_and_two_threads() {
    assert_eq!(map(1, Colouring::Lyapunov), map(2, Colouring::Lyapunov));
}

#[test]
fn bad_axes_are_refused() {
    let e = RegimeAxis::parse("gamma:1:2").unwrap_err().to_string();
    assert!(e.contains("NAME:FROM:TO:COUNT"), "{e}");
    let e = RegimeAxis::parse("gamma:1:x:4").unwrap_err().to_string();
    assert!(e.contains("TO 'x'"), "{e}");
    let e = RegimeAxis::parse("gamma:1:2:0").unwrap_err().to_string();
    assert!(e.contains("at least 1"), "{e}");
    let e = RegimeAxis::parse("omega:1:2:4").unwrap_err().to_string();
    assert!(e.contains("unknown parameter 'omega'"), "{e}");
    let x = RegimeAxis::parse("gamma:1.8:2.0:3").unwrap();
    let y = RegimeAxis::parse("d:0.5:1.5:3").unwrap();
    let e = check_axes(&base(), &x, &y).unwrap_err().to_string();
    assert!(e.starts_with("d "), "{e}");
    let e = check_axes(&base(), &x, &x.clone()).unwrap_err().to_string();
    assert!(e.contains("two different parameters"), "{e}");
}

#[test]
fn image_has_the_requested_size() {
    let m = map(2, Colouring::Period);
    let path = std::env::temp_dir().join(format!("pendulab-regime-{}.png", std::process::id()));
    regime_image(&m, &path, (720, 540)).unwrap();
    let bytes = std::fs::read(&path).unwrap();
    std::fs::remove_file(&path).unwrap();
    assert_eq!(&bytes[..8], b"\x89PNG\r\n\x1a\n");
    let be = |i: usize| u32::from_be_bytes(bytes[i..i + 4].try_into().unwrap());
    assert_eq!((be(16), be(20)), (720, 540));
}
