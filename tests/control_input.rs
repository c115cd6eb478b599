//! Bad control input gives clear errors naming the key (and, in preset files, the line and
//! column), never a panic.

use pendulab::control::{ControlSpec, SchemeKind};
use pendulab::preset::{bundled_names, Preset};

const BASE: &str = "description = \"t\"\nj11 = 1.0\nj22 = 1.0\nj33 = 0.2\nj12 = 0.0\nj13 = 0.0\n\
j23 = 0.0\nc = 0.2\nrho = 0.5\nd = 0.2\neta = 2.0\ngamma = 2.1\nbeta0 = 3.64\nv0 = 0.0\n";

/// Parse BASE + a [control] table (its header on line 15).
fn parse(control: &str) -> Result<Preset, String> {
    let text = format!("{BASE}[control]\n{control}");
    Preset::from_toml("t", &text, "t.toml").map_err(|e| e.to_string())
}

fn err(control: &str) -> String {
    parse(control).expect_err("expected an error")
}

#[test]
fn unknown_scheme() {
    let e = err("scheme = \"pid\"\n");
    assert!(e.starts_with("t.toml:16:10:"), "{e}");
    assert!(
        e.contains("unknown control scheme 'pid'") && e.contains("delayed"),
        "{e}"
    );
    let mut p = Preset::bundled("chaos").unwrap();
    let e = p
        .apply_overrides(&["control.scheme=pid"])
        .unwrap_err()
        .to_string();
    assert!(e.contains("unknown control scheme 'pid'"), "{e}");
    assert!(SchemeKind::parse("Torque").is_err());
}

#[test]
fn gain_not_a_number() {
    let e = err("scheme = \"delayed\"\nK = nan\n");
    assert!(e.starts_with("t.toml:17:5:"), "{e}");
    assert!(e.contains("control.K must be a finite number"), "{e}");
    let mut p = Preset::bundled("control-delayed").unwrap();
    let e = p
        .apply_overrides(&["control.K=NaN"])
        .unwrap_err()
        .to_string();
    assert!(e.contains("control.K must be a finite number"), "{e}");
    let e = p
        .apply_overrides(&["control.K=strong"])
        .unwrap_err()
        .to_string();
    assert!(e.contains("control.K") && e.contains("not a number"), "{e}");
}

#[test]
fn delay_not_positive() {
    for bad in [
        "tau_d = 0",
        "tau_d = -1.0",
        "tau_d = \"-2T\"",
        "tau_d = \"0T\"",
    ] {
        let e = err(&format!("scheme = \"delayed\"\n{bad}\n"));
        assert!(e.starts_with("t.toml:17:"), "{e}");
        assert!(e.contains("control.tau_d must be > 0"), "{bad}: {e}");
    }
    let e = err("scheme = \"delayed\"\ntau_d = \"two periods\"\n");
    assert!(e.contains("multiple of the drive period"), "{e}");
    // a delay shorter than one RK4 step cannot be interpolated from the past
    let mut p = Preset::bundled("control-delayed").unwrap();
    p.apply_overrides(&["control.tau_d=0.001"]).unwrap();
    let e = p.controlled_trajectory().unwrap_err().to_string();
    assert!(e.contains("control.tau_d must be >= the RK4 step"), "{e}");
}

#[test]
fn missing_target() {
    let e = err("scheme = \"sliding\"\nlambda = 2.0\n");
    assert!(e.starts_with("t.toml:"), "{e}");
    assert!(
        e.contains("control.target is missing") && e.contains("'sinusoid' or 'orbit'"),
        "{e}"
    );
    let e = err("scheme = \"adaptive\"\nzeta = 0.1\n");
    assert!(
        e.contains("control.target is missing") && e.contains("'level' or 'orbit'"),
        "{e}"
    );
    let e = err("scheme = \"adaptive\"\ntarget = \"orbit\"\n");
    assert!(e.contains("control.orbit_set is missing"), "{e}");
    let e = err("scheme = \"adaptive\"\ntarget = \"sinusoid\"\n");
    assert!(e.contains("does not apply to scheme adaptive"), "{e}");
    // --control sliding with no target in the preset
    let mut p = Preset::bundled("chaos").unwrap();
    let e = p
        .apply_overrides(&["control.scheme=sliding"])
        .unwrap_err()
        .to_string();
    assert!(e.contains("control.target is missing"), "{e}");
    // a target orbit at parameters where the motion is chaotic
    let mut p = Preset::bundled("control-sliding").unwrap();
    p.apply_overrides(&["control.orbit_set=gamma=2.1"]).unwrap();
    let e = p.controlled_trajectory().unwrap_err().to_string();
    assert!(e.contains("is not periodic"), "{e}");
}

#[test]
fn unknown_and_misplaced_keys() {
    let e = err("scheme = \"delayed\"\nKp = 0.1\n");
    assert!(e.starts_with("t.toml:17:1:"), "{e}");
    assert!(e.contains("unknown control key 'Kp'"), "{e}");
    let e = err("scheme = \"torque\"\nK = 0.1\n");
    assert!(e.starts_with("t.toml:17:5:"), "{e}");
    assert!(
        e.contains("control.K is not a parameter of scheme torque"),
        "{e}"
    );
    let e = err("T0 = 0.5\n");
    assert!(e.contains("needs scheme ="), "{e}");
    let mut p = Preset::bundled("control-torque").unwrap();
    let e = p
        .apply_overrides(&["control.K=0.1"])
        .unwrap_err()
        .to_string();
    assert!(e.contains("not a parameter of scheme torque"), "{e}");
    let e = p
        .apply_overrides(&["control.Kp=0.1"])
        .unwrap_err()
        .to_string();
    assert!(e.contains("unknown control key 'Kp'"), "{e}");
}

#[test]
fn control_presets_round_trip_through_toml() {
    for name in bundled_names() {
        let p = Preset::bundled(name).unwrap();
        let q = Preset::from_toml(name, &p.to_toml(), "saved").unwrap();
        assert_eq!(p, q, "{name}");
    }
    let spec = Preset::bundled("control-delayed").unwrap().control;
    assert_eq!(spec.scheme, SchemeKind::Delayed);
    assert_ne!(spec, ControlSpec::default());
}

#[test]
fn cli_reports_bad_control_input() {
    let bin = env!("CARGO_BIN_EXE_pendulab");
    let run = |args: &[&str]| {
        let out = std::process::Command::new(bin).args(args).output().unwrap();
        (
            out.status.success(),
            String::from_utf8_lossy(&out.stderr).to_string(),
        )
    };
    let (ok, e) = run(&["lyapunov", "--control", "pid"]);
    assert!(!ok && e.contains("unknown control scheme 'pid'"), "{e}");
    let (ok, e) = run(&[
        "poincare",
        "--preset",
        "control-torque",
        "--integrator",
        "dopri",
    ]);
    assert!(
        !ok && e.contains("--integrator dopri is not available with control"),
        "{e}"
    );
    let (ok, e) = run(&[
        "control-scan",
        "--scheme",
        "torque",
        "--param",
        "K",
        "--from",
        "0",
        "--to",
        "1",
    ]);
    assert!(!ok && e.contains("not a parameter of scheme torque"), "{e}");
}
