//! Adaptive control (paper §11, docs/model.md §5): γ becomes a state variable driven by the error
//! from the period-2 orbit recorded at γ = 1.9; μ settles and the attractor has the target's
//! period.

use pendulab::analysis::classify::{detect_period, PERIOD_TOL};
use pendulab::control::{Law, Target};
use pendulab::preset::Preset;

#[test]
fn mu_converges_and_the_attractor_has_the_targets_period() {
    let p = Preset::bundled("control-adaptive").unwrap();
    let mut t = p.controlled_trajectory().unwrap();
    let Law::Adaptive(a) = t.law().clone() else {
        panic!("not adaptive")
    };
    let Target::Orbit(orbit) = a.target.clone() else {
        panic!("target is not an orbit")
    };
    let target_period = orbit.period_sections;
    let target_gamma = orbit.model.params.gamma;
    assert_eq!(target_gamma, 1.9);
    assert_eq!(a.mu, p.params.gamma, "μ starts at the preset's γ");

    t.skip_periods(p.run.transient).unwrap();
    let mut mus = Vec::new();
    let mut pts = Vec::new();
    for _ in 0..200 {
        pts.push(t.advance_period().unwrap());
        mus.push(t.mu().unwrap());
    }
    // μ has settled: constant over the last 100 periods
    let tail = &mus[100..];
    let spread = tail.iter().cloned().fold(f64::MIN, f64::max)
        - tail.iter().cloned().fold(f64::MAX, f64::min);
    assert!(spread < 1e-6, "μ still moves by {spread:e}");
    // on the target orbit: γ itself is recovered and the error vanishes
    let mu = *mus.last().unwrap();
    assert!(
        (mu - target_gamma).abs() < 1e-3,
        "μ = {mu}, target γ = {target_gamma}"
    );
    let (period, _) = detect_period(&pts, 64, PERIOD_TOL).expect("controlled motion not periodic");
    assert_eq!(period, target_period);
    assert_eq!(period, 2);
    // the section points are those of the target orbit
    let x = t.state();
    let [bs, vs, _] = orbit.eval(t.tau());
    let e = pendulab::model::wrap_angle(x[0] - bs).hypot(x[1] - vs);
    assert!(e < 1e-3, "distance from the target orbit {e}");
}

#[test]
fn adaptation_is_off_before_start() {
    let p = Preset::bundled("control-adaptive").unwrap();
    let mut t = p.controlled_trajectory().unwrap();
    t.skip_periods(90).unwrap();
    assert_eq!(t.mu(), Some(p.params.gamma));
    t.skip_periods(20).unwrap();
    assert_ne!(t.mu(), Some(p.params.gamma));
}

#[test]
fn recorded_orbit_is_a_smooth_periodic_solution() {
    let p = Preset::bundled("control-adaptive").unwrap();
    let t = p.controlled_trajectory().unwrap();
    let Law::Adaptive(a) = t.law().clone() else {
        panic!("not adaptive")
    };
    let Target::Orbit(o) = a.target else {
        panic!("not an orbit")
    };
    let period = o.period();
    assert!((period - 2.0 * t.rk.period).abs() < 1e-9);
    for k in 0..40 {
        // off-grid times (θ ≈ 0.37 of a step)
        let tau = o.tau_start + (k as f64 * 13.37) * o.h;
        let [b, v, acc] = o.eval(tau);
        // periodic, one turn gained per orbit period when it rotates
        let [b2, v2, _] = o.eval(tau + period);
        assert!((b2 - b - o.turn).abs() < 1e-9 && (v2 - v).abs() < 1e-9);
        // β' and β'' of the interpolant agree with v and f(τ, β, v) of the orbit's model
        let d = 1e-4;
        let (bp, bm) = (o.eval(tau + d), o.eval(tau - d));
        assert!(
            ((bp[0] - bm[0]) / (2.0 * d) - v).abs() < 1e-4,
            "β' at {tau}"
        );
        assert!(
            ((bp[1] - bm[1]) / (2.0 * d) - acc).abs() < 1e-3,
            "β'' at {tau}"
        );
    }
}
