//! Delayed feedback (Pyragas, docs/model.md §5): the history interpolation against an exact delay
//! solution, the non-invasive locking on an unstable periodic orbit, the window of gains where
//! it works, and the delay system's largest exponent.

use pendulab::analysis::controlled_lyapunov;
use pendulab::control::delayed::{DelayHistory, DelayStencil, WithDelayed};
use pendulab::control::{ControlledTrajectory, Delay, SchemeKind};
use pendulab::integrate::{Rk4, Stage, Trajectory};
use pendulab::model::wrap_angle;
use pendulab::preset::Preset;

/// x' = −x(t − 1) with x = 1 for t ≤ 0, by the method of steps:
/// x(t) = Σ_{n=0}^{⌊t⌋+1} (−1)ⁿ (t − n + 1)ⁿ / n!.
fn method_of_steps(t: f64) -> f64 {
    let mut sum = 0.0;
    let mut fact = 1.0;
    for n in 0..=(t.floor() as i32 + 1) {
        if n > 0 {
            fact *= n as f64;
        }
        let arg = t - n as f64 + 1.0;
        if arg > 0.0 || n == 0 {
            sum += (-1f64).powi(n) * arg.max(0.0).powi(n) / fact;
        }
    }
    sum
}

/// The RK4 grid of `steps` steps over [t0, t0 + span] (the pendulum's drive is not used by the
/// scalar test equations).
fn grid(t0: f64, span: f64, steps: usize) -> Rk4 {
    let model = Preset::bundled("chaos").unwrap().model().unwrap();
    Rk4::over(model, t0, span, steps)
}

/// Largest error of RK4 + Hermite history against the exact solution over t ∈ [0, 5].
fn dde_error(h: f64) -> f64 {
    let steps = (5.0 / h).round() as u64;
    let rk = grid(0.0, 5.0, steps as usize);
    assert_eq!(rk.h, h);
    let mut hist = DelayHistory::new(0.0, h, 1.0, 1.0).unwrap();
    hist.push(0, 1.0, -1.0);
    let stencil = DelayStencil::new(h, 1.0);
    let mut x = [1.0, 0.0];
    let mut worst = 0.0f64;
    for j in 0..steps {
        let t = j as f64 * h;
        let delayed = hist.delayed_at_stages(j, &stencil);
        // the general interpolation and the precomputed stencil agree
        for (a, st) in delayed.iter().zip(&stencil.stages) {
            let general = hist.eval(t + st.stage * h - 1.0);
            assert!((a - general).abs() < 1e-13, "stencil {a} vs eval {general}");
        }
        assert_eq!(rk.tau(j), t);
        let f = |_: &Stage, _: [f64; 2], yd: f64| [-yd, 0.0];
        let xn = rk.step_with(j, x, &WithDelayed { delayed, f });
        let t1 = (j + 1) as f64 * h;
        // x'(t1) = −x(t1 − 1), the end-stage delayed value
        let dx = -delayed[2];
        hist.push(j + 1, xn[0], dx);
        x = xn;
        worst = worst.max((x[0] - method_of_steps(t1)).abs());
    }
    worst
}

#[test]
fn history_interpolation_matches_method_of_steps() {
    // sanity of the reference: continuity at the breakpoints
    assert!((method_of_steps(1.0) - 0.0).abs() < 1e-15);
    assert!((method_of_steps(2.0) - (1.0 - 2.0 + 0.5)).abs() < 1e-15);
    let e1 = dde_error(1e-2);
    assert!(e1 < 1e-8, "error {e1:e} at h = 1e-2");
    // fourth order: halving h divides the error by about 16
    let e2 = dde_error(2e-2);
    assert!(e2 / e1 > 10.0, "error ratio {}", e2 / e1);
}

#[test]
fn off_grid_delay_matches_exponential_solution() {
    // x' = a x(t − τd) has the solution e^{st} when a = s e^{sτd}; τd = 0.773 is not a multiple
    // of h, so every stage time falls inside an interval (θ ≠ 0, ½)
    let (s, tau_d, h) = (-0.5f64, 0.773, 1e-2);
    let a = s * (s * tau_d).exp();
    let exact = |t: f64| (s * t).exp();
    // the history grid starts at t = −1 with exact samples up to t = 0
    let t_first = -1.0;
    let mut hist = DelayHistory::new(t_first, h, tau_d, exact(t_first)).unwrap();
    let j0 = 100u64;
    for j in 0..=j0 {
        let t = t_first + j as f64 * h;
        hist.push(j, exact(t), s * exact(t));
    }
    let stencil = DelayStencil::new(h, tau_d);
    assert!(stencil.stages.iter().all(|st| st.weights[2] != 0.0));
    let rk = grid(t_first, 6.0, 600);
    assert_eq!(rk.h, h);
    let mut x = [exact(0.0), 0.0];
    let mut worst = 0.0f64;
    for j in j0..j0 + 500 {
        let t = t_first + j as f64 * h;
        let delayed = hist.delayed_at_stages(j, &stencil);
        assert!((rk.tau(j) - t).abs() < 1e-15);
        let f = |_: &Stage, _: [f64; 2], yd: f64| [a * yd, 0.0];
        let xn = rk.step_with(j, x, &WithDelayed { delayed, f });
        hist.push(j + 1, xn[0], a * delayed[2]);
        x = xn;
        worst = worst.max((x[0] - exact(t + h)).abs());
    }
    assert!(worst < 1e-9, "error {worst:e}");
}

/// The delayed preset after its transient plus `extra` periods.
fn locked(k: f64, transient: usize) -> ControlledTrajectory {
    let mut p = Preset::bundled("control-delayed").unwrap();
    p.control.k = k;
    let mut t = p.controlled_trajectory().unwrap();
    t.skip_periods(transient).unwrap();
    t
}

#[test]
fn pyragas_control_is_non_invasive_on_an_unstable_orbit() {
    let p = Preset::bundled("control-delayed").unwrap();
    assert_eq!(p.control.tau_d, Delay::Periods(1.0));
    let t = locked(p.control.k, p.run.transient + 50);
    // once locked, |u| over the last 50 periods is tiny compared with its initial value
    let initial = t.initial_max_u().unwrap();
    let e = t.effort();
    assert_eq!(e.periods, 50);
    assert!(
        e.max < 1e-3 * initial,
        "max |u| {:e} vs initial {initial:e}",
        e.max
    );

    // the orbit it locked on is a period-1 orbit (τd = T) of the UNCONTROLLED system ...
    let x = t.state();
    let mut free = Trajectory::new(p.rk4().unwrap(), x);
    free.k = t.steps();
    let y = free.advance_period().unwrap();
    let closure = wrap_angle(y[0] - x[0]).hypot(y[1] - x[1]);
    assert!(closure < 1e-6, "P(x) − x = {closure:e}");
    // ... and an unstable one: the monodromy matrix has a multiplier outside the unit circle
    let rk = p.rk4().unwrap();
    let (mut s, mut w) = (x, [[1.0, 0.0], [0.0, 1.0]]);
    for i in 0..rk.steps_per_period as u64 {
        (s, w) = rk.step_tangent(t.steps() + i, s, w);
    }
    let (tr, det) = (w[0][0] + w[1][1], w[0][0] * w[1][1] - w[0][1] * w[1][0]);
    // Liouville: det M = exp(−c T)
    assert!(
        (det - (-p.params.c * rk.period).exp()).abs() < 1e-8,
        "det {det}"
    );
    let disc = tr * tr - 4.0 * det;
    let largest = if disc >= 0.0 {
        (tr.abs() + disc.sqrt()) / 2.0
    } else {
        det.sqrt()
    };
    assert!(
        largest > 1.0,
        "largest Floquet multiplier {largest}: not unstable"
    );
}

#[test]
fn gain_window_of_pyragas_control() {
    // K from 0.20 to 0.45: locking (max |u| < 1e-6 over 50 periods) happens on one window whose
    // ends sit near K = 0.29 and K = 0.32
    let ks: Vec<f64> = (20..=45).map(|i| i as f64 / 100.0).collect();
    let works: Vec<bool> = ks
        .iter()
        .map(|&k| locked(k, 1500).effort().max < 1e-6)
        .collect();
    let first = works.iter().position(|&w| w).expect("no K locks");
    let last = works.iter().rposition(|&w| w).unwrap();
    assert!(
        works[first..=last].iter().all(|&w| w),
        "window has holes: {works:?}"
    );
    let (lo, hi) = (ks[first], ks[last]);
    assert!((0.27..=0.30).contains(&lo), "window starts at K = {lo}");
    assert!((0.31..=0.34).contains(&hi), "window ends at K = {hi}");
}

#[test]
fn delay_system_exponent_without_gain_is_the_flow_exponent() {
    // K = 0: the history does not act, so the delay system's λ1 (separation over the whole
    // history segment) equals the uncontrolled λ1
    let mut p = Preset::bundled("control-delayed").unwrap();
    p.control.k = 0.0;
    p.run.periods = 1500;
    let delayed = controlled_lyapunov(&p).unwrap();
    assert!(delayed.is_delay_system());
    p.control.scheme = SchemeKind::None;
    let free = controlled_lyapunov(&p).unwrap();
    let (a, b) = (delayed.lambda1.exponents[0], free.lambda1.exponents[0]);
    let tol = 2.0 * (delayed.lambda1.error[0] + free.lambda1.error[0]) + 0.01;
    assert!((a - b).abs() < tol, "delay system {a} vs flow {b}");
}

/// The one-line error of the delayed preset with `control.tau_d` set to `tau_d`.
fn delay_error(tau_d: &str) -> String {
    let mut p = Preset::bundled("control-delayed").unwrap();
    p.apply_overrides(&[&format!("control.tau_d={tau_d}")])
        .unwrap();
    p.controlled_trajectory().unwrap_err().to_string()
}

#[test]
fn a_delay_whose_history_does_not_fit_is_refused_before_allocating() {
    // from the first delay past 2^24 samples up to where the step count overflowed u64 and the
    // index wrapped: every one is a one-line InvalidParameter naming the field and the value
    for tau_d in ["1e6", "1e7", "1e9", "1e15", "1e16", "2e17", "3e17", "1e300"] {
        let e = delay_error(tau_d);
        assert!(
            e.starts_with("control.tau_d must be at most 16777213 RK4 steps of history"),
            "{tau_d}: {e}"
        );
        assert!(
            e.contains("lower tau_d or steps_per_period"),
            "{tau_d}: {e}"
        );
        assert!(e.contains("256 MiB"), "{tau_d}: {e}");
        let v: f64 = tau_d.parse().unwrap();
        assert!(
            e.ends_with(&format!("got {}", pendulab::error::fmt_num(v))),
            "{tau_d}: {e}"
        );
        assert!(!e.contains('\n'), "{e}");
    }
    // in periods as well: 1e5 periods of 200 steps are 2e7 steps
    assert!(delay_error("1e5T").contains("RK4 steps of history"));
    // a long delay that fits still runs
    let mut p = Preset::bundled("control-delayed").unwrap();
    p.apply_overrides(&["control.tau_d=50T"]).unwrap();
    let mut t = p.controlled_trajectory().unwrap();
    t.skip_periods(2).unwrap();
}

#[test]
fn the_history_bound_is_exact_and_non_finite_delays_are_refused() {
    use pendulab::control::delayed::{check_delay, history_samples, MAX_HISTORY_SAMPLES};
    let max = MAX_HISTORY_SAMPLES;
    assert_eq!(max, 1 << 24);
    // ⌈τd/h⌉ + 3 samples, rounded up to a power of two
    assert_eq!(history_samples(1.0, 0.5), Some(8));
    assert_eq!(history_samples((max - 3) as f64 * 0.5, 0.5), Some(max));
    assert_eq!(history_samples((max - 2) as f64 * 0.5, 0.5), None);
    assert_eq!(history_samples(f64::INFINITY, 0.5), None);
    assert_eq!(history_samples(f64::NAN, 0.5), None);
    assert!(check_delay((max - 3) as f64 * 0.5, 0.5).is_ok());
    assert!(check_delay((max - 2) as f64 * 0.5, 0.5).is_err());
    assert!(check_delay(f64::NAN, 0.5).is_err());
    assert!(DelayHistory::new(0.0, 0.5, 1e300, 0.0).is_err());
    // the spec refuses non-finite delays as they are set
    let mut p = Preset::bundled("control-delayed").unwrap();
    for bad in ["inf", "nan", "infT", "-inf"] {
        let e = p
            .apply_overrides(&[&format!("control.tau_d={bad}")])
            .unwrap_err()
            .to_string();
        assert!(e.contains("control.tau_d"), "{bad}: {e}");
    }
}

#[test]
fn the_cli_refuses_a_delay_too_long_with_one_line() {
    for args in [
        &["lyapunov", "--preset", "control-delayed"][..],
        &[
            "control-scan",
            "--preset",
            "control-delayed",
            "--scheme",
            "delayed",
            "--param",
            "tau_d",
            "--from",
            "1e9",
            "--to",
            "1e10",
            "--count",
            "2",
        ][..],
    ] {
        let out = std::process::Command::new(env!("CARGO_BIN_EXE_pendulab"))
            .args(args)
            .args(["--set", "control.tau_d=1e9"])
            .output()
            .unwrap();
        let err = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(1), "{args:?}: {err}");
        assert!(
            err.contains("control.tau_d must be at most"),
            "{args:?}: {err}"
        );
        assert_eq!(err.trim_end().lines().count(), 1, "{args:?}: {err}");
    }
}
