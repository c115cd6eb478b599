//! Sweeps honour the preset's control scheme and can vary its parameters.

use pendulab::analysis::bifurcation::{run_sweep, Seeding, SweepOptions, SweepSpec};
use pendulab::analysis::controlled_section_points;
use pendulab::preset::Preset;

fn torque_preset() -> Preset {
    let mut p = Preset::bundled("control-torque").unwrap();
    p.run.transient = 300;
    p.run.periods = 64;
    p
}

#[test]
fn a_sweep_of_the_torque_matches_single_controlled_runs() {
    let base = torque_preset();
    let values = (0.0, 0.69, 2);
    let spec = SweepSpec::new(
        base.clone(),
        "control.T0",
        values,
        SweepOptions {
            seeding: Seeding::Fresh,
            ..Default::default()
        },
    )
    .unwrap();
    let d = run_sweep(&spec, |_| {}, None).unwrap();
    for col in &d.columns {
        let mut p = base.clone();
        p.set("control.T0", &col.value.to_string()).unwrap();
        let single = controlled_section_points(&p).unwrap();
        assert_eq!(col.points, single, "T0 = {}", col.value);
    }
    // without torque the chaos preset stays aperiodic; T0 = 0.69 gives period 8
    assert_eq!(d.columns[0].period(), None);
    assert_eq!(d.columns[1].period(), Some(8));
}

#[test]
fn a_model_sweep_with_control_on_is_not_the_uncontrolled_one() {
    let base = torque_preset();
    let opts = SweepOptions {
        seeding: Seeding::Fresh,
        ..Default::default()
    };
    let with = run_sweep(
        &SweepSpec::new(base.clone(), "gamma", (2.1, 2.11, 2), opts).unwrap(),
        |_| {},
        None,
    )
    .unwrap();
    let mut plain = base.clone();
    plain.control = Default::default();
    let without = run_sweep(
        &SweepSpec::new(plain, "gamma", (2.1, 2.11, 2), opts).unwrap(),
        |_| {},
        None,
    )
    .unwrap();
    assert_eq!(with.columns[0].period(), Some(8));
    assert_eq!(without.columns[0].period(), None);
}

#[test]
fn a_control_parameter_needs_a_scheme() {
    let mut p = torque_preset();
    p.control = Default::default();
    let e = SweepSpec::new(p, "control.T0", (0.0, 1.0, 3), SweepOptions::default())
        .unwrap_err()
        .to_string();
    assert!(e.contains("no control scheme is on"), "{e}");
}
