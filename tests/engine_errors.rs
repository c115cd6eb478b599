//! Every error path of the core engine gives a message naming the field or the cause.

use pendulab::preset::Preset;
use pendulab::Error;

fn chaos_with(sets: &[&str]) -> Result<Preset, Error> {
    let mut p = Preset::bundled("chaos").unwrap();
    p.apply_overrides(sets)?;
    Ok(p)
}

#[test]
fn preset_file_with_a_typo_names_file_line_and_column() {
    let dir = std::env::temp_dir().join(format!("pendulab-typo-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let path = dir.join("typo.toml");
    let text = Preset::bundled("chaos")
        .unwrap()
        .to_toml()
        .replace("\ngamma = ", "\ngamma_ = ");
    std::fs::write(&path, &text).unwrap();
    let e = Preset::load(path.to_str().unwrap())
        .unwrap_err()
        .to_string();
    let line = text.lines().position(|l| l.starts_with("gamma_")).unwrap() + 1;
    assert!(e.contains(&format!("typo.toml:{line}:1:")), "{e}");
    assert!(e.contains("gamma_"), "{e}");
    // a wrong type
    std::fs::write(&path, text.replace("\ngamma_ = ", "\ngamma = \"x\"\n#")).unwrap();
    let e = Preset::load(path.to_str().unwrap())
        .unwrap_err()
        .to_string();
    assert!(e.contains("typo.toml:") && e.contains("string"), "{e}");
    // a missing value
    let missing: String = Preset::bundled("chaos")
        .unwrap()
        .to_toml()
        .lines()
        .filter(|l| !l.starts_with("rho"))
        .map(|l| format!("{l}\n"))
        .collect();
    std::fs::write(&path, missing).unwrap();
    let e = Preset::load(path.to_str().unwrap())
        .unwrap_err()
        .to_string();
    assert!(e.contains("typo.toml:") && e.contains("rho"), "{e}");
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn invalid_parameters_name_the_field_and_rule() {
    let cases = [
        ("j11=-1", "j11 must be > 0, got -1"),
        ("d=1.5", "d must be in [0, 1), got 1.5"),
        ("gamma=NaN", "gamma must be a finite number, got NaN"),
        ("eta=0", "eta must be > 0, got 0"),
        ("c=-0.1", "c must be >= 0, got -0.1"),
    ];
    for (set, msg) in cases {
        let e = chaos_with(&[set]).unwrap_err().to_string();
        assert_eq!(e, msg, "--set {set}");
    }
    let e = chaos_with(&["j12=2"]).unwrap_err().to_string();
    assert!(e.contains("positive definite"), "{e}");
    let e = chaos_with(&["gama=2"]).unwrap_err().to_string();
    assert!(e.contains("unknown key 'gama'"), "{e}");
    let e = chaos_with(&["gamma=two"]).unwrap_err().to_string();
    assert!(e.contains("'two' is not a number"), "{e}");
    let e = chaos_with(&["beta0=inf"]).unwrap_err().to_string();
    assert!(e.contains("beta0 must be a finite number"), "{e}");
    let e = Preset::load("no-such-preset").unwrap_err().to_string();
    assert!(
        e.contains("no preset named 'no-such-preset'") && e.contains("chaos"),
        "{e}"
    );
}

#[test]
fn a_diverging_run_stops_with_time_and_place() {
    // four RK4 steps per period with an enormous vibration: the scheme blows up
    let p = chaos_with(&["gamma=1e6", "steps_per_period=4"]).unwrap();
    let mut traj = p.trajectory().unwrap();
    match traj.skip_periods(1000) {
        Err(Error::Divergence { tau, v, .. }) => {
            assert!(tau > 0.0 && tau.is_finite());
            // non-finite, or faster than the step resolves (|v| h > 1, below the bound 1e6)
            assert!(v.is_nan() || v.abs() > traj.rk.speed_limit());
        }
        other => panic!("expected divergence, got {other:?}"),
    }
    // the state kept is the last one within the range
    assert!(traj.x[0].is_finite() && traj.x[1].abs() <= traj.rk.speed_limit());
}

#[test]
fn setting_eta_keeps_equation_2_7_unless_eta_s_is_set() {
    let p = chaos_with(&["eta=3"]).unwrap();
    assert_eq!((p.params.eta, p.params.eta_s), (3.0, 3.0));
    let p = chaos_with(&["eta=3", "eta_s=1"]).unwrap();
    assert_eq!((p.params.eta, p.params.eta_s), (3.0, 1.0));
    let p = chaos_with(&["eta_s=1", "eta=3"]).unwrap();
    assert_eq!((p.params.eta, p.params.eta_s), (3.0, 1.0));
}
