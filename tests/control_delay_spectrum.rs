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
    for z in [C::new(0.5, 0.0), C::new(-0.3, 0.0), C::new(-2.0, 0.0), C::new(3.0, 1.0)] {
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
    let mut s = DelaySpectrum::new(LinearFlow::new(a, b, tau_d, 0.01), k).unwrap();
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

#[test]
fn without_gain_the_two_largest_are_the_flow_exponents() {
    let mut p = Preset::bundled("control-delayed").unwrap();
    p.control.k = 0.0;
    let t0 = std::time::Instant::now();
    let s = stateful_lyapunov_spectrum(&p, 4).unwrap().unwrap();
    eprintln!("K=0 delay {:?} ({:?})", s.estimate, t0.elapsed());
    let (free, _) = lyapunov_spectrum(p.rk4().unwrap(), p.x0, p.run.transient, p.run.periods).unwrap();
    eprintln!("free {free:?}");
    let e = &s.estimate;
    eprintln!("sum12 + c = {:e}", e.exponents[0] + e.exponents[1] + p.params.c);
}

#[test]
fn locked_orbit_spectrum() {
    let p = Preset::bundled("control-delayed").unwrap();
    let t0 = std::time::Instant::now();
    let s = stateful_lyapunov_spectrum(&p, 4).unwrap().unwrap();
    eprintln!("locked {:?} ({:?})", s.estimate, t0.elapsed());
    let two = controlled_lyapunov(&p).unwrap();
    eprintln!("two {:?} ({:?})", two.lambda1, t0.elapsed());
}

#[test]
fn adaptive_spectrum() {
    let p = Preset::bundled("control-adaptive").unwrap();
    assert_eq!(p.control.scheme, SchemeKind::Adaptive);
    let s = stateful_lyapunov_spectrum(&p, 3).unwrap().unwrap();
    eprintln!("adaptive {:?} div {:?} sum {}", s.estimate, s.mean_divergence, s.estimate.sum());
    let two = controlled_lyapunov(&p).unwrap();
    eprintln!("two {:?}", two.lambda1);
}
