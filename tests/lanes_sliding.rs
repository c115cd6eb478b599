//! Sliding-mode control in SIMD lanes against the scalar controlled trajectory, lane by lane:
//! the recorded-orbit and sinusoid targets, wrapped and raw differences, several boundary
//! layers, a controller model off by different amounts; states and per-period effort to
//! rounding while the law tracks (a contracting flow keeps the rounding from growing), and a
//! scan batch on the lanes against the scalar two-trajectory λ1 of each value.

use pendulab::analysis::control_scan::{lane_law, scan_batch, SCAN_BATCH};
use pendulab::analysis::controlled_lyapunov;
use pendulab::control::{EffortMeter, EFFORT_WINDOW};
use pendulab::integrate::controlled_ensemble::ControlledEnsemble;
use pendulab::integrate::ensemble::Kernel;
use pendulab::preset::Preset;

/// The sliding preset with the control on from τ = 5.5 T and each lane's own settings.
fn presets(settings: &[&[(&str, &str)]]) -> Vec<Preset> {
    settings
        .iter()
        .map(|kv| {
            let mut p = Preset::bundled("control-sliding").unwrap();
            p.set("control.start", &(5.5 * std::f64::consts::PI).to_string())
                .unwrap();
            for (k, v) in kv.iter() {
                p.set(k, v).unwrap();
            }
            p
        })
        .collect()
}

/// Largest deviation of lane states and of the per-period effort from the scalar controlled
/// trajectories over `periods` periods, on every kernel this CPU runs.
fn deviation(ps: &[Preset], periods: usize) -> (f64, f64) {
    for p in ps {
        p.controlled_trajectory().expect("a valid sliding-mode run");
    }
    let law = lane_law(ps).expect("sliding mode runs in lanes");
    let models: Vec<_> = ps.iter().map(|p| p.model().unwrap()).collect();
    let x0: Vec<_> = ps.iter().map(|p| p.x0).collect();
    let run = ps[0].run;
    let (mut dx, mut du) = (0.0f64, 0.0f64);
    for kernel in Kernel::ALL.into_iter().filter(|k| k.is_available()) {
        let mut e = ControlledEnsemble::new(
            &models,
            &x0,
            &law,
            run.section,
            run.steps_per_period,
            run.tau0,
        )
        .unwrap()
        .with_kernel(kernel)
        .unwrap();
        let mut scalar: Vec<_> = ps
            .iter()
            .map(|p| p.controlled_trajectory().unwrap())
            .collect();
        let mut meters = vec![EffortMeter::new(EFFORT_WINDOW); ps.len()];
        for _ in 0..periods {
            e.advance_period();
            for (i, t) in scalar.iter_mut().enumerate() {
                let x = t.advance_period().unwrap();
                let y = e.state(i);
                e.status(i).unwrap();
                dx = dx.max((x[0] - y[0]).abs()).max((x[1] - y[1]).abs());
                meters[i].record_period(e.period_effort(i));
                let (a, b) = (t.effort(), meters[i].effort());
                du = du.max((a.rms - b.rms).abs()).max((a.max - b.max).abs());
                assert_eq!(a.periods, b.periods, "lane {i}: periods of effort");
            }
        }
    }
    eprintln!("{} lanes: state {dx:e}, effort {du:e}", ps.len());
    (dx, du)
}

#[test]
fn sliding_lanes_match_the_scalar_law_lane_by_lane() {
    // the preset's recorded period-2 orbit with several slopes, layers and model errors, a
    // sinusoid target, the raw difference; the chaotic start is 5 periods short
    let ps = presets(&[
        &[],
        &[("control.lambda", "1.0")],
        &[("control.lambda", "3.5"), ("control.phi", "0.2")],
        &[("control.model_error", "0.0")],
        &[("control.model_error", "-0.2"), ("control.eta", "1.0")],
    ]);
    let (dx, du) = deviation(&ps, 40);
    assert!(
        dx < 1e-10 && du < 1e-10,
        "orbit target: state {dx:e}, effort {du:e}"
    );
    let sinusoid: &[(&str, &str)] = &[
        ("control.target", "sinusoid"),
        ("control.amplitude", "0.8"),
        ("control.phase", "0.3"),
        ("control.offset", "0.1"),
    ];
    let mut ps = presets(&[sinusoid, sinusoid]);
    ps[1].set("control.amplitude", "1.5").unwrap();
    let (dx, du) = deviation(&ps, 40);
    assert!(
        dx < 1e-10 && du < 1e-10,
        "sinusoid target: state {dx:e}, effort {du:e}"
    );
    let raw_difference: &[(&str, &str)] = &[("control.difference", "raw")];
    let mut raw = presets(&[raw_difference, raw_difference]);
    raw[1].set("control.lambda", "2.5").unwrap();
    let (dx, du) = deviation(&raw, 40);
    assert!(
        dx < 1e-10 && du < 1e-10,
        "raw difference: state {dx:e}, effort {du:e}"
    );
}

#[test]
fn a_sliding_scan_batch_agrees_with_the_scalar_two_trajectory_exponent() {
    let mut ps = presets(&[
        &[("control.lambda", "1.0")],
        &[("control.lambda", "2.0")],
        &[("control.lambda", "3.0"), ("control.phi", "0.0")],
    ]);
    for p in &mut ps {
        p.run.transient = 20;
        p.run.periods = 200;
    }
    assert!(ps.len() <= SCAN_BATCH);
    let values: Vec<f64> = (0..ps.len()).map(|i| i as f64).collect();
    let rows = scan_batch(&ps, &values).unwrap();
    for (p, row) in ps.iter().zip(&rows) {
        let r = controlled_lyapunov(p).unwrap();
        let (l, e) = (r.lambda1.exponents[0], r.lambda1.error[0]);
        let what = format!("{row:?}: scalar λ1 {l} ± {e}");
        assert_eq!(r.attractor.label(), row.classification, "{what}");
        // two estimates from differently rounded runs: within three times the two bars
        assert!(
            (l - row.lambda1).abs() <= 3.0 * (e + row.lambda1_error) + 1e-6,
            "{what}"
        );
        // on a regular orbit the effort agrees to rounding; on chaos (and under sgn switching,
        // which chatters) the lanes' run is a second sample of the same motion
        let tol = if r.attractor.period().is_some() && p.control.phi > 0.0 {
            1e-9
        } else {
            0.05
        };
        assert!(
            (r.effort.rms - row.rms_u).abs() <= tol * r.effort.rms,
            "{what}"
        );
        assert!(
            (r.effort.max - row.max_u).abs() <= tol * r.effort.max,
            "{what}"
        );
    }
}
