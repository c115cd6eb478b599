//! Sliding-mode control with the controller's model f̂ 10 % wrong (docs/model.md §2 item 6, §5):
//! |s| reaches the boundary layer |s| ≤ Φ within |s(start)|/η, stays there, and the tracking
//! error then obeys |e(τ)| ≤ Φ/λ + |e(τ_r)| e^{−λ(τ−τ_r)}.

use pendulab::control::{ControlledTrajectory, Law};
use pendulab::preset::Preset;

struct Run {
    reach_time: f64,
    reach_bound: f64,
    /// Largest |e| over the last 20 periods.
    late_error: f64,
    /// Largest violation of the tracking-error envelope after reaching (≤ 0 when it holds).
    envelope_violation: f64,
    /// Largest |s| − Φ after reaching (≤ 0 when the layer is kept).
    layer_violation: f64,
    /// Largest |f − f̂| / F seen while on.
    model_error_ratio: f64,
}

fn run(model_error: f64) -> Run {
    let mut p = Preset::bundled("control-sliding").unwrap();
    p.control.model_error = model_error;
    let mut t = p.controlled_trajectory().unwrap();
    while !t.is_on() {
        t.advance(1).unwrap();
    }
    let Law::Sliding(g) = t.law().clone() else {
        panic!("not sliding")
    };
    let law = g.law;
    let (lambda, phi, eta, f_bound) = (law.lambda, law.phi, law.eta, law.f_bound);
    let surface = |t: &ControlledTrajectory| {
        let x = t.state();
        law.surface(t.tau(), x[0], x[1])
    };
    let start = t.tau();
    let s0 = surface(&t).2.abs();
    let mut reached: Option<(f64, f64)> = None; // (τ_r, |e(τ_r)|)
    let total = 200 * t.rk.steps_per_period;
    let late_from = total - 20 * t.rk.steps_per_period;
    let mut out = Run {
        reach_time: f64::INFINITY,
        reach_bound: s0 / eta,
        late_error: 0.0,
        envelope_violation: f64::NEG_INFINITY,
        layer_violation: f64::NEG_INFINITY,
        model_error_ratio: 0.0,
    };
    for i in 0..total {
        let x = t.state();
        let df = (t.rk.model.f(t.tau(), x[0], x[1]) - law.fhat.f(t.tau(), x[0], x[1])).abs();
        out.model_error_ratio = out.model_error_ratio.max(df / f_bound);
        let (e, _, s, _) = surface(&t);
        match reached {
            None if s.abs() <= phi => {
                reached = Some((t.tau(), e.abs()));
                out.reach_time = t.tau() - start;
            }
            None => {}
            Some((tr, e_r)) => {
                out.layer_violation = out.layer_violation.max(s.abs() - phi);
                let envelope = phi / lambda + e_r * (-lambda * (t.tau() - tr)).exp();
                out.envelope_violation = out.envelope_violation.max(e.abs() - envelope);
            }
        }
        if i >= late_from {
            out.late_error = out.late_error.max(e.abs());
        }
        t.advance(1).unwrap();
    }
    out
}

#[test]
fn boundary_layer_reached_in_finite_time_and_error_bounded() {
    let r = run(0.1);
    // the premise of the design: |f − f̂| ≤ F along the whole controlled run
    assert!(
        r.model_error_ratio < 1.0,
        "|f − f̂|/F reached {}",
        r.model_error_ratio
    );
    assert!(
        r.model_error_ratio > 0.1,
        "f̂ is barely wrong: {}",
        r.model_error_ratio
    );
    assert!(
        r.reach_time <= r.reach_bound,
        "reached the layer after {} > |s0|/η = {}",
        r.reach_time,
        r.reach_bound
    );
    assert!(
        r.layer_violation < 1e-6,
        "left the layer by {}",
        r.layer_violation
    );
    assert!(
        r.envelope_violation < 1e-6,
        "error envelope exceeded by {}",
        r.envelope_violation
    );
    let bound = 0.05 / 2.0;
    assert!(
        r.late_error <= bound,
        "late |e| = {} > Φ/λ = {bound}",
        r.late_error
    );
}

#[test]
fn model_error_is_felt_but_contained() {
    // with an exact f̂ the tracking error inside the layer is much smaller: the 10 % error acts
    let exact = run(0.0);
    let wrong = run(0.1);
    assert!(
        wrong.late_error > 5.0 * exact.late_error,
        "wrong f̂: {}, exact f̂: {}",
        wrong.late_error,
        exact.late_error
    );
}

#[test]
fn tabulated_step_agrees_with_the_torque_form() {
    // SlidingMode::step (f̂'s drive tabulated, one sin/cos of β) against the generic
    // Rk4::step with the law as a Torque (f̂ evaluated from scratch)
    let p = Preset::bundled("control-sliding").unwrap();
    let t = p.controlled_trajectory().unwrap();
    let Law::Sliding(g) = t.law().clone() else {
        panic!("not sliding")
    };
    let rk = &t.rk;
    let (mut a, mut b) = (p.x0, p.x0);
    for k in 0..400u64 {
        a = g.law.step(rk, k, a, 0.0).0;
        b = rk.step(k, b, &g.law);
    }
    assert!(
        (a[0] - b[0]).abs() < 1e-10 && (a[1] - b[1]).abs() < 1e-10,
        "{a:?} vs {b:?}"
    );
}
