//! The Lyapunov spectrum of delay systems (docs/control.md, "Exponents of the delay system"):
//! Benettin's method on the discretised history segment against the characteristic roots of a
//! linear delay equation (Lambert W), against the uncontrolled flow with K = 0, against the
//! Floquet multipliers of the Pyragas-locked orbit, and against the two-trajectory λ1; the
//! adaptive law's three exponents against two trajectories and the mean divergence.

use pendulab::analysis::controlled::{controlled_lyapunov, stateful_lyapunov_spectrum};
use pendulab::analysis::delay_lyapunov::{DelaySpectrum, DelayTangentFlow};
use pendulab::analysis::lyapunov_spectrum;
use pendulab::control::delayed::{
    delay_window, start_tangent, step_delay, DelayHistory, DelayRhs, DelayStencil, DelayTangent,
};
use pendulab::control::SchemeKind;
use pendulab::error::Result;
use pendulab::integrate::{Rk4, Stage};
use pendulab::preset::Preset;
use rustfft::num_complex::Complex64 as C;

// ---------------------------------------------------------------------------------------------
// Lambert W: every branch W_k by Halley's iteration on w e^w = z.

/// W_k(z) by Halley's iteration from the asymptotic start of branch k (or, for k ∈ {0, −1}
/// near the branch point −1/e and for k = 0 at small |z|, the series there).
fn lambert_w(k: i32, z: C) -> C {
    let e = std::f64::consts::E;
    let p = (2.0 * (e * z + 1.0)).sqrt();
    let mut w = if k == 0 && (z + 1.0 / e).norm() < 0.3 {
        -1.0 + p - p * p / 3.0
    } else if k == -1 && (z + 1.0 / e).norm() < 0.3 && z.im.abs() < 1e-12 {
        -1.0 - p - p * p / 3.0
    } else if k == 0 && z.norm() < 1.0 {
        z * (1.0 - z)
    } else {
        let l1 = z.ln() + C::new(0.0, std::f64::consts::TAU * k as f64);
        let l2 = l1.ln();
        l1 - l2 + l2 / l1
    };
    for _ in 0..100 {
        let ew = w.exp();
        let f = w * ew - z;
        let step = f / (ew * (w + 1.0) - (w + 2.0) * f / (2.0 * w + 2.0));
        w -= step;
        if step.norm() < 1e-15 * (1.0 + w.norm()) {
            break;
        }
    }
    w
}

/// The characteristic roots λ = a + W_k(b τd e^{−a τd})/τd of x' = a x + b x(t − τd) from the
/// branches −40 … 40, each checked against λ = a + b e^{−λ τd}, duplicates removed, sorted by
/// real part (largest first).
fn characteristic_roots(a: f64, b: f64, tau_d: f64) -> Vec<C> {
    let z = C::new(b * tau_d * (-a * tau_d).exp(), 0.0);
    let mut roots: Vec<C> = Vec::new();
    for k in -40..=40 {
        let lambda = a + lambert_w(k, z) / tau_d;
        let residual = lambda - a - b * (-lambda * tau_d).exp();
        assert!(
            residual.norm() < 1e-9 * (1.0 + lambda.norm()),
            "branch {k}: λ = {lambda}, residual {residual}"
        );
        if roots.iter().all(|r| (r - lambda).norm() > 1e-8) {
            roots.push(lambda);
        }
    }
    roots.sort_by(|x, y| y.re.total_cmp(&x.re));
    roots
}

#[test]
fn lambert_w_inverts_w_exp_w_on_every_branch() {
    for z in [
        C::new(0.5, 0.0),
        C::new(-0.3, 0.0),
        C::new(-2.0, 0.0),
        C::new(3.0, 1.0),
    ] {
        for k in -3..=3 {
            let w = lambert_w(k, z);
            assert!((w * w.exp() - z).norm() < 1e-13, "W_{k}({z}) = {w}");
        }
    }
    // W_0 is real on (−1/e, ∞): W_0(e) = 1, and W_{−1}(−1/e · 2/e) = −2 … on the real branch
    assert!((lambert_w(0, C::new(std::f64::consts::E, 0.0)) - 1.0).norm() < 1e-14);
    let z = C::new(-2.0 * (-2.0f64).exp(), 0.0);
    assert!((lambert_w(-1, z) - (-2.0)).norm() < 1e-12);
}

// ---------------------------------------------------------------------------------------------
// The linear scalar delay equation through the delay machinery.

/// x' = a x + b x(τ − τd): the history sample is (x, a x + b x_d).
#[derive(Debug, Clone, Copy)]
struct Linear {
    a: f64,
    b: f64,
}

impl DelayRhs<1> for Linear {
    fn deriv(&self, _s: &Stage, x: [f64; 1], yd: f64) -> [f64; 1] {
        [self.a * x[0] + self.b * yd]
    }

    fn deriv_tangent(
        &self,
        s: &Stage,
        x: [f64; 1],
        yd: f64,
        dx: [f64; 1],
        dyd: f64,
    ) -> ([f64; 1], [f64; 1]) {
        (self.deriv(s, x, yd), self.deriv(s, dx, dyd))
    }

    fn sample(&self, _tau: f64, x: [f64; 1], yd: f64) -> [f64; 2] {
        [x[0], self.a * x[0] + self.b * yd]
    }

    fn sample_tangent(&self, tau: f64, _x: [f64; 1], _yd: f64, dx: [f64; 1], dyd: f64) -> [f64; 2] {
        self.sample(tau, dx, dyd)
    }
}

/// The linear equation as a flow on the RK4 grid (the state stays at 0: the equation is
/// linear, only its tangent functions matter).
struct LinearFlow {
    rk: Rk4,
    sys: Linear,
    x: [f64; 1],
    history: DelayHistory,
    stencil: DelayStencil,
    k: u64,
    window: usize,
}

impl LinearFlow {
    fn new(a: f64, b: f64, tau_d: f64, h: f64) -> Self {
        let model = Preset::bundled("chaos").unwrap().model().unwrap();
        // orthonormalise once per unit of time
        let steps = (1.0 / h).round() as usize;
        let rk = Rk4::over(model, 0.0, steps as f64 * h, steps);
        let mut history = DelayHistory::new(0.0, rk.h, tau_d, 0.0).unwrap();
        history.push(0, 0.0, 0.0);
        LinearFlow {
            sys: Linear { a, b },
            x: [0.0],
            history,
            stencil: DelayStencil::new(rk.h, tau_d),
            k: 0,
            window: delay_window(tau_d, rk.h),
            rk,
        }
    }
}

impl DelayTangentFlow<1> for LinearFlow {
    fn stepper(&self) -> &Rk4 {
        &self.rk
    }
    fn tau(&self) -> f64 {
        self.rk.tau(self.k)
    }
    fn state(&self) -> [f64; 1] {
        self.x
    }
    fn window(&self) -> Result<usize> {
        Ok(self.window)
    }
    fn history_index(&self) -> u64 {
        self.k
    }
    fn start_tangent(&self, fill: &mut dyn FnMut() -> f64) -> Result<DelayTangent<1>> {
        Ok(start_tangent(
            &self.sys,
            self.tau(),
            self.x,
            &self.history,
            &self.stencil,
            self.k,
            self.window,
            fill,
        ))
    }
    fn step_tangents(&mut self, tangents: &mut [DelayTangent<1>]) -> Result<()> {
        let (x, _) = step_delay(
            &self.rk,
            self.k,
            self.k,
            &self.sys,
            self.x,
            &mut self.history,
            &self.stencil,
            tangents,
        );
        self.x = x;
        self.k += 1;
        Ok(())
    }
}

/// The k exponents of the linear equation by Benettin on its discretised history: a warm-up
/// of 200 time units for the directions, then `span` averaged.
fn linear_exponents(a: f64, b: f64, tau_d: f64, k: usize, span: usize) -> Vec<f64> {
    let mut s = DelaySpectrum::start(LinearFlow::new(a, b, tau_d, 0.01), k).unwrap();
    for _ in 0..200 {
        s.advance_period().unwrap();
    }
    s.clear();
    for _ in 0..span {
        s.advance_period().unwrap();
    }
    s.estimate().exponents
}

#[test]
fn linear_delay_equation_exponents_are_the_rightmost_characteristic_roots() {
    // (a, b, τd): a real rightmost root; two real roots then a pair; a complex rightmost pair
    // with τd off the grid (τd/h = 137.5); an unstable complex pair
    let cases = [
        (-1.0, 0.5, 1.0),
        (0.0, -0.3, 1.0),
        (0.1, -1.0, 1.375),
        (0.2, -1.5, 1.0),
    ];
    for (a, b, tau_d) in cases {
        let roots = characteristic_roots(a, b, tau_d);
        let k = 4;
        let got = linear_exponents(a, b, tau_d, k, 4000);
        eprintln!("a={a} b={b} τd={tau_d}: roots {:?}", &roots[..k]);
        eprintln!("  Benettin {got:?}");
        for (i, (l, r)) in got.iter().zip(&roots).enumerate() {
            assert!(
                (l - r.re).abs() < 1e-3,
                "(a, b, τd) = ({a}, {b}, {tau_d}): λ{} = {l} vs Re root {}",
                i + 1,
                r
            );
        }
    }
}

#[test]
fn linear_cases_cover_a_complex_rightmost_pair() {
    let roots = characteristic_roots(0.1, -1.0, 1.375);
    assert!(roots[0].im.abs() > 0.1 && (roots[0].re - roots[1].re).abs() < 1e-12);
    let roots = characteristic_roots(0.0, -0.3, 1.0);
    assert!(roots[0].im == 0.0 && roots[1].im == 0.0 && roots[2].im != 0.0);
}

// ---------------------------------------------------------------------------------------------
// The pendulum under Pyragas control.

/// The spectrum of the delayed preset with gain `k` (4 exponents, the preset's run).
fn delayed_spectrum(gain: f64) -> (Preset, pendulab::analysis::controlled::StatefulSpectrum) {
    let mut p = Preset::bundled("control-delayed").unwrap();
    p.control.k = gain;
    let s = stateful_lyapunov_spectrum(&p, 4).unwrap().unwrap();
    assert_eq!(s.dimension, 2 + 2 * p.run.steps_per_period);
    (p, s)
}

#[test]
fn without_gain_the_two_largest_are_the_flow_exponents() {
    let (p, s) = delayed_spectrum(0.0);
    let e = &s.estimate;
    let (free, _) =
        lyapunov_spectrum(p.rk4().unwrap(), p.x0, p.run.transient, p.run.periods).unwrap();
    eprintln!("K = 0: delay system {e:?}, flow {free:?}");
    let err = e.checked_error().unwrap();
    // λ1 ≈ +0.2165 within its error bar, and the flow's λ1, λ2 within theirs
    assert!(
        (e.exponents[0] - 0.2165).abs() < err[0],
        "λ1 {}",
        e.exponents[0]
    );
    for (i, (l, f)) in e.exponents.iter().zip(free.exponents).enumerate() {
        assert!(
            (l - f).abs() < err[i].max(free.error[i]),
            "λ{}: {l} vs flow {f}",
            i + 1
        );
    }
    // λ1 + λ2 = −c: with K = 0 the history does not act back, the leading two functions span
    // the image of the state's tangent plane, and their area in the state norm contracts
    // exactly as e^{−cτ}. Measured in the history-segment norm at the ends the sum would carry
    // a boundary term O(1)/(periods T) (the first bound); measured in the state norm at the
    // ends (the engine's estimator) it is −c to the RK4 determinant's error (the second).
    let sum = e.exponents[0] + e.exponents[1];
    let bound = 2.0 / (p.run.periods as f64 * p.rk4().unwrap().period);
    assert!(
        (sum + p.params.c).abs() < bound,
        "λ1 + λ2 = {sum}, bound {bound:e}"
    );
    assert!(
        (sum + p.params.c).abs() < 1e-6,
        "λ1 + λ2 + c = {:e} with K = 0",
        sum + p.params.c
    );
    // the history does not act back: the rest sit at the round-off floor of one period's
    // contraction (ln 1e-16 / T ≈ −12)
    for l in &e.exponents[2..] {
        assert!(*l < -10.0, "λ = {l}");
    }
    two_trajectory_within_error_bar(&p, e);
}

/// det(M(μ) − μ I) for the Floquet multiplier μ of the locked orbit of period T = τd: a
/// Floquet solution has δx(τ − T) = δx(τ)/μ, so the linearised delay equation becomes the ODE
/// δx' = [[0, 1], [∂f/∂β + K(1/μ − 1), −c]] δx, and μ must be an eigenvalue of its monodromy
/// matrix M(μ) (Just, Bernard, Ostheimer, Reibold & Benner 1997). The orbit and M(μ) by an RK4
/// of `steps` steps written here, independent of the delay machinery.
fn floquet_characteristic(p: &Preset, x0: [f64; 2], tau0: f64, mu: C, steps: usize) -> C {
    let model = p.model().unwrap();
    let period = p.rk4().unwrap().period;
    let g = p.control.k * (1.0 / mu - 1.0);
    let c = p.params.c;
    let h = period / steps as f64;
    type S = ([f64; 2], [[C; 2]; 2]);
    let f = |tau: f64, (x, w): S| -> S {
        let dr = model.drive(tau);
        let jb = model.df_dbeta(tau, x[0]) + g;
        let dw = |col: usize| [w[1][col], jb * w[0][col] - c * w[1][col]];
        let (c0, c1) = (dw(0), dw(1));
        (
            [x[1], model.accel(&dr, x[0], x[1])],
            [[c0[0], c1[0]], [c0[1], c1[1]]],
        )
    };
    let add = |(x, w): S, a: f64, (dx, dw): S| -> S {
        (
            [x[0] + a * dx[0], x[1] + a * dx[1]],
            [
                [w[0][0] + a * dw[0][0], w[0][1] + a * dw[0][1]],
                [w[1][0] + a * dw[1][0], w[1][1] + a * dw[1][1]],
            ],
        )
    };
    let one = C::new(1.0, 0.0);
    let zero = C::new(0.0, 0.0);
    let mut y: S = (x0, [[one, zero], [zero, one]]);
    for i in 0..steps {
        let t = tau0 + i as f64 * h;
        let k1 = f(t, y);
        let k2 = f(t + 0.5 * h, add(y, 0.5 * h, k1));
        let k3 = f(t + 0.5 * h, add(y, 0.5 * h, k2));
        let k4 = f(t + h, add(y, h, k3));
        y = add(
            add(add(add(y, h / 6.0, k1), h / 3.0, k2), h / 3.0, k3),
            h / 6.0,
            k4,
        );
    }
    let m = y.1;
    (m[0][0] - mu) * (m[1][1] - mu) - m[0][1] * m[1][0]
}

#[test]
fn locked_orbit_exponents_are_negative_and_match_its_floquet_multipliers() {
    let (p, s) = delayed_spectrum(p_gain());
    let e = &s.estimate;
    eprintln!("locked orbit: {e:?}");
    assert!(e.exponents.iter().all(|l| *l < 0.0), "{:?}", e.exponents);
    // the locked state after the same transient
    let mut t = p.controlled_trajectory().unwrap();
    t.skip_periods(p.run.transient).unwrap();
    let (x0, tau0) = (t.state(), t.tau());
    let period = p.rk4().unwrap().period;
    // the multipliers from a spread of starting points by the secant method
    let char_fn = |mu: C| floquet_characteristic(&p, x0, tau0, mu, 4000);
    let mut roots: Vec<C> = Vec::new();
    for r in [0.99, 0.9, 0.7, 0.5] {
        for i in 0..12 {
            let theta = std::f64::consts::TAU * i as f64 / 12.0 + 0.1;
            let (mut a, mut b) = (
                C::from_polar(r, theta),
                C::from_polar(r * 1.01, theta + 0.01),
            );
            let (mut fa, mut fb) = (char_fn(a), char_fn(b));
            for _ in 0..60 {
                if (fb - fa).norm() == 0.0 {
                    break;
                }
                let next = b - fb * (b - a) / (fb - fa);
                (a, fa) = (b, fb);
                b = next;
                fb = char_fn(b);
                if (b - a).norm() < 1e-13 {
                    break;
                }
            }
            if fb.norm() < 1e-10 && b.norm() > 0.05 && roots.iter().all(|q| (q - b).norm() > 1e-7) {
                roots.push(b);
            }
        }
    }
    roots.sort_by(|x, y| y.norm().total_cmp(&x.norm()));
    eprintln!("Floquet multipliers {roots:?}");
    let floquet: Vec<f64> = roots.iter().map(|m| m.norm().ln() / period).collect();
    eprintln!("Floquet exponents {floquet:?}");
    // λ1, λ2 (a complex pair of multipliers) and λ3 against the Floquet exponents
    assert!(floquet.len() >= 3, "{roots:?}");
    for (i, (l, f)) in e.exponents.iter().zip(&floquet).take(3).enumerate() {
        assert!((l - f).abs() < 1e-3, "λ{} {l} vs Floquet {f}", i + 1);
    }
    two_trajectory_within_error_bar(&p, e);
}

/// The two-trajectory λ1 of the same run lies within the Benettin λ1's error bar.
fn two_trajectory_within_error_bar(
    p: &Preset,
    e: &pendulab::analysis::delay_lyapunov::SpectrumEstimate,
) {
    let two = controlled_lyapunov(p).unwrap().lambda1;
    let err = e.checked_error().unwrap()[0];
    eprintln!("two trajectories {} ± {}", two.exponents[0], two.error[0]);
    assert!(
        (two.exponents[0] - e.exponents[0]).abs() < err,
        "two trajectories {} vs Benettin {} ± {err}",
        two.exponents[0],
        e.exponents[0]
    );
}

/// The preset's gain.
fn p_gain() -> f64 {
    Preset::bundled("control-delayed").unwrap().control.k
}

#[test]
fn adaptive_law_has_three_exponents_summing_to_the_mean_divergence() {
    let p = Preset::bundled("control-adaptive").unwrap();
    assert_eq!(p.control.scheme, SchemeKind::Adaptive);
    let s = stateful_lyapunov_spectrum(&p, 3).unwrap().unwrap();
    let e = &s.estimate;
    eprintln!("adaptive: {e:?}, mean divergence {:?}", s.mean_divergence);
    assert_eq!((e.exponents.len(), s.dimension), (3, 3));
    // γ stays off its bounds [1.5, 2.5] (it settles at 1.9): the sum is the mean divergence
    // −c + ⟨∂u/∂v⟩ (Liouville in (β, v, μ); the Euclidean norm keeps no boundary term)
    let div = s.mean_divergence.unwrap();
    assert!(
        (e.sum() - div).abs() < 1e-6,
        "Σλ {} vs divergence {div}",
        e.sum()
    );
    // the largest against two trajectories over (β, v, μ)
    two_trajectory_within_error_bar(&p, e);
}
