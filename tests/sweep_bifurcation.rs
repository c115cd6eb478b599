//! Bifurcation sweeps: the period-doubling cascade located by bisection agrees between the
//! followed and the fresh attractor; results do not depend on the thread count; bad input fails
//! before any work; the CSV round-trips; images have the requested size.

use pendulab::analysis::bifurcation::{
    locate_period_change, run_sweep, Diagram, Seeding, SweepOptions, SweepSpec, SweptParameter,
};
use pendulab::cli::bifurcation::{csv_header, csv_rows, read_csv};
use pendulab::model::wrap_angle;
use pendulab::plot::{bifurcation_image, Observable};
use pendulab::preset::Preset;
use pendulab::Error;

/// The `period-doubling` preset with run settings light enough for tests.
fn base() -> Preset {
    let mut p = Preset::bundled("period-doubling").unwrap();
    p.run.steps_per_period = 100;
    p.run.transient = 600;
    p.run.periods = 64;
    p
}

fn sweep(seeding: Seeding, from: f64, to: f64, count: usize) -> Diagram {
    let spec = SweepSpec::new(
        base(),
        "gamma",
        (from, to, count),
        SweepOptions {
            seeding,
            ..Default::default()
        },
    )
    .unwrap();
    run_sweep(&spec, |_| {}, None).unwrap()
}

/// (index, period before, period after) of every change of period along the sweep.
fn changes(d: &Diagram) -> Vec<(usize, Option<usize>, Option<usize>)> {
    d.columns
        .windows(2)
        .enumerate()
        .filter(|(_, w)| w[0].period() != w[1].period())
        .map(|(i, w)| (i, w[0].period(), w[1].period()))
        .collect()
}

#[test]
fn period_doublings_agree_between_follow_and_fresh() {
    // γ rises through the doubling cascade of the period-doubling preset: the first two
    // doublings p → 2p → 4p found in the range (with the preset as bundled now, 2 → 4 → 8 before
    // chaos) are each located by bisection on fresh runs, and again along the followed attractor
    // (bisection seeded from its state at the last value before the change)
    let (from, to, count) = (1.6, 2.1, 101);
    let fresh = sweep(Seeding::Fresh, from, to, count);
    let follow = sweep(Seeding::Follow, from, to, count);
    // (last index with period p, first index with period 2p, p) along the sweep; values near a
    // doubling point may not settle within the transient (critical slowing down) and are skipped
    let doublings = |d: &Diagram| -> Vec<(usize, usize, usize)> {
        let periodic: Vec<(usize, usize)> = d
            .columns
            .iter()
            .enumerate()
            .filter_map(|(i, c)| c.period().map(|p| (i, p)))
            .collect();
        periodic
            .windows(2)
            .filter(|w| w[1].1 == 2 * w[0].1)
            .map(|w| (w[0].0, w[1].0, w[0].1))
            .collect()
    };
    let (df, dl) = (doublings(&fresh), doublings(&follow));
    assert!(df.len() >= 2, "fresh sweep shows {:?}", changes(&fresh));
    assert!(dl.len() >= 2, "follow sweep shows {:?}", changes(&follow));
    let param = SweptParameter::parse("gamma").unwrap();
    let tol = 5e-4;
    for k in 0..2 {
        let ((i_f, j_f, p_f), (i_l, j_l, p_l)) = (df[k], dl[k]);
        assert_eq!(p_f, p_l, "doubling {k} starts from different periods");
        let v = &fresh.columns;
        let g_fresh =
            locate_period_change(&base(), param, v[i_f].value, v[j_f].value, base().x0, tol)
                .unwrap();
        let c = &follow.columns;
        let seed = *c[i_l].points.last().unwrap();
        let g_follow =
            locate_period_change(&base(), param, c[i_l].value, c[j_l].value, seed, tol).unwrap();
        eprintln!(
            "doubling {p_f} -> {}: fresh {g_fresh:.5}, follow {g_follow:.5}",
            2 * p_f
        );
        assert!(
            (g_fresh - g_follow).abs() < 0.005,
            "doubling {p_f} → {}: fresh {g_fresh}, follow {g_follow}",
            2 * p_f
        );
    }
    // the cascade: the second doubling starts where the first ended
    assert_eq!(df[1].2, 2 * df[0].2);
}

fn pooled(threads: usize, spec: &SweepSpec) -> Diagram {
    rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .unwrap()
        .install(|| run_sweep(spec, |_| {}, None).unwrap())
}

#[test]
fn identical_results_with_one_and_two_threads() {
    for (seeding, both_ways, lyapunov) in [
        (Seeding::Fresh, false, false),
        (Seeding::Fresh, false, true),
        (Seeding::Follow, true, false),
    ] {
        let mut b = base();
        b.run.transient = 50;
        b.run.periods = 40;
        let spec = SweepSpec::new(
            b,
            "gamma",
            (1.9, 2.3, 19),
            SweepOptions {
                seeding,
                both_ways,
                lyapunov,
            },
        )
        .unwrap();
        let (one, two) = (pooled(1, &spec), pooled(2, &spec));
        assert!(one.complete && !one.columns.is_empty());
        assert_eq!(
            one, two,
            "{seeding:?} both_ways={both_ways} lyapunov={lyapunov}"
        );
    }
}

#[test]
fn columns_arrive_through_the_callback() {
    use std::sync::Mutex;
    let spec = SweepSpec::new(base(), "gamma", (1.9, 2.0, 11), SweepOptions::default()).unwrap();
    let seen = Mutex::new(Vec::new());
    let d = run_sweep(&spec, |c| seen.lock().unwrap().push(c.index), None).unwrap();
    let mut seen = seen.into_inner().unwrap();
    seen.sort_unstable();
    assert_eq!(seen, (0..11).collect::<Vec<_>>());
    assert_eq!(d.columns.len(), 11);
}

#[test]
fn bad_input_is_refused_before_any_work() {
    let opts = SweepOptions::default();
    let err = |param: &str, range: (f64, f64, usize)| {
        SweepSpec::new(base(), param, range, opts)
            .unwrap_err()
            .to_string()
    };
    let e = err("gama", (1.0, 2.0, 10));
    assert!(
        e.contains("unknown parameter 'gama'") && e.contains("gamma"),
        "{e}"
    );
    let e = err("gamma", (2.0, 2.0, 10));
    assert!(e.contains("from = to"), "{e}");
    let e = err("gamma", (1.0, 2.0, 0));
    assert!(e.contains("at least 1"), "{e}");
    // d must stay below 1: the range 0.5 … 1.2 is refused, naming d
    match SweepSpec::new(base(), "d", (0.5, 1.2, 8), opts) {
        Err(Error::InvalidParameter { field, .. }) => assert!(field.starts_with('d'), "{field}"),
        other => panic!("expected an invalid-parameter error, got {other:?}"),
    }
    let e = SweepSpec::new(
        base(),
        "gamma",
        (1.0, 2.0, 4),
        SweepOptions {
            both_ways: true,
            ..opts
        },
    )
    .unwrap_err()
    .to_string();
    assert!(e.contains("--follow"), "{e}");
}

#[test]
fn csv_round_trips() {
    let mut b = base();
    b.run.transient = 20;
    b.run.periods = 12;
    let spec = SweepSpec::new(
        b,
        "gamma",
        (1.9, 2.2, 7),
        SweepOptions {
            seeding: Seeding::Follow,
            both_ways: true,
            lyapunov: true,
        },
    )
    .unwrap();
    let d = run_sweep(&spec, |_| {}, None).unwrap();
    let text = format!("{}\n{}\n", csv_header(&d), csv_rows(&d).join("\n"));
    let rows = read_csv(&text).unwrap();
    let expected: Vec<_> = d
        .columns
        .iter()
        .flat_map(|c| c.points.iter().map(move |p| (c, p)))
        .collect();
    assert_eq!(rows.len(), expected.len());
    for (r, (c, p)) in rows.iter().zip(expected) {
        assert_eq!(r.value, c.value);
        assert_eq!(r.beta, wrap_angle(p[0]));
        assert_eq!(r.v, p[1]);
        assert_eq!(r.lambda1, c.lambda1);
        assert_eq!(r.direction, c.direction);
    }
}

/// Width and height from a PNG's IHDR chunk.
fn png_size(bytes: &[u8]) -> (u32, u32) {
    assert_eq!(&bytes[..8], b"\x89PNG\r\n\x1a\n");
    let be = |i: usize| u32::from_be_bytes(bytes[i..i + 4].try_into().unwrap());
    (be(16), be(20))
}

#[test]
fn images_have_the_requested_size() {
    let d = sweep(Seeding::Fresh, 1.9, 2.1, 9);
    let dir = std::env::temp_dir().join(format!("pendulab-sweep-img-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let png = dir.join("bif.png");
    bifurcation_image(&d, Observable::V, &png, (640, 480)).unwrap();
    let bytes = std::fs::read(&png).unwrap();
    assert_eq!(png_size(&bytes), (640, 480));
    assert!(bytes.len() > 2000);
    let svg = dir.join("bif.svg");
    bifurcation_image(&d, Observable::Beta, &svg, (800, 500)).unwrap();
    let text = std::fs::read_to_string(&svg).unwrap();
    assert!(text.contains("width=\"800\"") && text.contains("height=\"500\""));
    assert!(text.contains("γ"), "axis labels in the paper's notation");
    std::fs::remove_dir_all(&dir).unwrap();
}
