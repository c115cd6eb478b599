//! Transient chaos from a box of initial conditions (docs/analytic.md, "Transient chaos"):
//! the escape rate from the chaotic saddle is a property of the saddle, not of where the
//! trajectories start or of the tolerance that decides they have settled; the least-squares
//! slope of ln P(t) agrees with the censored maximum-likelihood rate; the partial dimension
//! d1 = 1 − κ/λ1 (Kantz & Grassberger 1985) lies in (0, 1); the lanes' finite-time λ1 is the
//! scalar Benettin's.

use pendulab::analysis::lyapunov_spectrum;
use pendulab::analysis::transient::{
    transient_stats, transient_trajectories, EscapeFit, TransientOptions, TransientStats,
};
use pendulab::integrate::{Rk4, Section};
use pendulab::model::{Model, Params};
use pendulab::preset::Preset;

/// The chaos preset's body with constant spin at (η, γ) = (1.5, 0.9): below the onset of a
/// chaotic attractor on the γ scan of docs/analytic.md, above the Melnikov threshold.
fn params() -> Params {
    let mut q = Preset::bundled("chaos").unwrap().params;
    q.d = 0.0;
    q.eta = 1.5;
    q.eta_s = 1.5;
    q.gamma = 0.9;
    q
}

fn options(beta: (f64, f64), tol: f64) -> TransientOptions {
    TransientOptions {
        beta,
        v: (-2.5, 2.5),
        grid: 24,
        extra: vec![],
        section: Section::Eta,
        steps_per_period: 200,
        tau0: 0.0,
        window: 30,
        max_periods: 1500,
        tol,
        max_period: 16,
    }
}

fn run(o: &TransientOptions) -> TransientStats {
    let p = params();
    let m = Model::new(p).unwrap();
    let ts = transient_trajectories(&m, o, &|_| {}).unwrap();
    transient_stats(ts, o, std::f64::consts::TAU / p.eta)
}

fn fit(s: &TransientStats) -> &EscapeFit {
    s.escape.as_ref().expect("an escape fit")
}

#[test]
fn escape_rate_is_the_saddles_not_the_boxes_or_the_tolerances() {
    let pi = std::f64::consts::PI;
    let left = run(&options((-pi, 0.0), 1e-4));
    let right = run(&options((0.0, pi), 1e-4));
    let fine = run(&options((-pi, 0.0), 1e-7));
    let (a, b, f) = (fit(&left), fit(&right), fit(&fine));
    eprintln!("left {a:?}\nright {b:?}\nfine tol {f:?}");
    eprintln!(
        "mean lifetime {:?}, saddle λ1 {:?}, d1 {:?}",
        left.mean_lifetime, left.saddle_lambda1, left.dimension
    );
    // transient chaos: every trajectory settles, after a lifetime of many periods
    assert_eq!(left.survivors + left.diverged, 0);
    assert!(left.mean_lifetime.unwrap() > 10.0);
    // two disjoint boxes, and a tolerance 1000× finer, give the same rate within 3σ
    for (x, y) in [(a, b), (a, f)] {
        let sigma = x.error.hypot(y.error);
        assert!(
            (x.kappa - y.kappa).abs() < 3.0 * sigma,
            "κ {} vs {} (σ {sigma})",
            x.kappa,
            y.kappa
        );
    }
    // the slope of ln P and the likelihood of the lifetimes: two estimates of one rate
    for x in [a, b, f] {
        assert!(
            (x.kappa - x.kappa_mle).abs() < 3.0 * x.error,
            "slope {} vs likelihood {} ± {}",
            x.kappa,
            x.kappa_mle,
            x.error
        );
    }
    // on the saddle λ1 > 0, and the escape is slower than the stretching: 0 < d1 < 1
    let d1 = left.dimension.unwrap();
    assert!(
        left.saddle_lambda1.unwrap() > 0.0 && d1 > 0.0 && d1 < 1.0,
        "d1 {d1}"
    );
}

#[test]
fn lane_finite_time_exponent_is_the_scalar_benettins() {
    let p = params();
    let m = Model::new(p).unwrap();
    let mut o = options((-1.0, 1.0), 1e-4);
    o.grid = 3;
    o.window = 10;
    o.max_periods = 10;
    let ts = transient_trajectories(&m, &o, &|_| {}).unwrap();
    for t in &ts {
        let rk = Rk4::new(m, Section::Eta, o.steps_per_period, 0.0);
        let (e, _) = lyapunov_spectrum(rk, t.x0, 0, o.window).unwrap();
        assert!(
            (t.lambda1 - e.exponents[0]).abs() < 1e-9,
            "{:?}: lanes {} vs scalar {}",
            t.x0,
            t.lambda1,
            e.exponents[0]
        );
    }
}
