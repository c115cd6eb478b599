//! Pseudo-arclength continuation of harmonic-balance orbits in any parameter (Keller, "Numerical
//! solution of bifurcation and nonlinear eigenvalue problems", 1977; Allgower & Georg,
//! *Introduction to Numerical Continuation Methods*, §2; Seydel §4): the paper's "Δγ, Δω"
//! increments made robust at turning points.
//!
//! The unknown is u = (c, λ): the 2N+1 coefficients and the parameter. From a point u_k with
//! unit tangent t_k the predictor is u = u_k + Δs t_k; the corrector is Newton on
//! [R(c, λ); t_kᵀ(u − u_k) − Δs] = 0 with the bordered Jacobian [[∂R/∂c, ∂R/∂λ]; t_kᵀ]. ∂R/∂c is
//! the analytic harmonic-balance Jacobian; ∂R/∂λ is a central difference of R in the parameter
//! (one scalar direction, any parameter by name). The new tangent solves
//! [[∂R/∂c, ∂R/∂λ]; t_kᵀ] t = (0, 1). The step grows after easy corrections and shrinks after
//! hard or failed ones, so folds (where dλ/ds changes sign) are passed and both the stable and
//! the unstable side of a fold are traced. Each point gets its Floquet multipliers; sign
//! changes of det(Φ − I), det(Φ + I) and (for a complex pair) det Φ − 1 mark folds, period
//! doublings and Neimark–Sacker points, located by regula falsi (Illinois) along the arc.

use nalgebra::{DMatrix, DVector};

use crate::error::{Error, Result};
use crate::model::{Model, Params};
use crate::periodic::floquet::{
    flip_eigenvector, floquet_hb, monodromy_along, Floquet, FLOQUET_STEPS_PER_PERIOD,
};
use crate::periodic::ihb::{fit_series, HarmonicBalance, HbConfig, HbOrbit};

/// Settings of a continuation run.
#[derive(Debug, Clone, PartialEq)]
pub struct ContinuationConfig {
    /// The parameter continued, by its docs/model.md name (`gamma`, `eta`, `rho`, `d`, `c`, …).
    pub param: String,
    /// The branch starts at the orbit's value and runs towards `to`; it stops when the
    /// parameter leaves [min(from, to), max(from, to)].
    pub from: f64,
    pub to: f64,
    /// Initial, smallest and largest arclength step.
    pub ds: f64,
    pub ds_min: f64,
    pub ds_max: f64,
    /// Stop after this many points.
    pub max_points: usize,
    /// RK4 steps per drive period for the Floquet multipliers.
    pub floquet_steps: usize,
    /// Corrector iterations allowed before the step is halved.
    pub corrector_iter: usize,
    /// Adapt the step (false: constant Δs = ds, for reproducible timings).
    pub adaptive: bool,
    /// Stop at the first located event of this kind (None: run to `to`).
    pub stop_at: Option<EventKind>,
}

impl ContinuationConfig {
    /// Continue `param` from `from` to `to` with default steps (Δs = |to − from|/100).
    pub fn new(param: &str, from: f64, to: f64) -> Self {
        let span = (to - from).abs().max(1e-6);
        ContinuationConfig {
            param: param.into(),
            from,
            to,
            ds: span / 100.0,
            ds_min: span * 1e-7,
            ds_max: span / 20.0,
            max_points: 2000,
            floquet_steps: FLOQUET_STEPS_PER_PERIOD / 2,
            corrector_iter: 8,
            adaptive: true,
            stop_at: None,
        }
    }
}

/// What happens at a special point of a branch.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum EventKind {
    /// A real multiplier crosses +1 (turning point of the branch, cyclic fold).
    Fold,
    /// A real multiplier crosses −1: a period-2q orbit branches off.
    PeriodDoubling,
    /// A complex pair crosses the unit circle.
    NeimarkSacker,
}

impl EventKind {
    pub fn label(self) -> &'static str {
        match self {
            EventKind::Fold => "fold",
            EventKind::PeriodDoubling => "period-doubling",
            EventKind::NeimarkSacker => "neimark-sacker",
        }
    }
}

/// One converged point of a branch.
#[derive(Debug, Clone, PartialEq)]
pub struct BranchPoint {
    /// The parameter value λ.
    pub param: f64,
    pub orbit: HbOrbit,
    pub floquet: Floquet,
    /// dλ/ds of the unit tangent (its sign change is a turning point).
    pub dparam_ds: f64,
    pub amplitude: f64,
}

/// A located special point.
#[derive(Debug, Clone, PartialEq)]
pub struct BifurcationEvent {
    pub kind: EventKind,
    /// The parameter value where the test function vanishes.
    pub param: f64,
    /// Branch point index after which it lies.
    pub after: usize,
    pub orbit: HbOrbit,
    pub floquet: Floquet,
    /// False when the regula falsi failed and the event is reported at the nearer branch point.
    pub located: bool,
}

/// A traced branch with its special points.
#[derive(Debug, Clone)]
pub struct Branch {
    pub param: String,
    pub points: Vec<BranchPoint>,
    pub events: Vec<BifurcationEvent>,
    /// Why the continuation stopped.
    pub stop_reason: String,
}

impl Branch {
    /// Number of points where dλ/ds changes sign (turning points passed).
    pub fn turning_points(&self) -> usize {
        self.points
            .windows(2)
            .filter(|w| w[0].dparam_ds * w[1].dparam_ds < 0.0)
            .count()
    }
}

/// The harmonic-balance residual as a function of (c, λ) for one named parameter.
struct ParamProblem {
    hb: HarmonicBalance,
    base: Params,
    name: String,
}

impl ParamProblem {
    fn model(&self, lambda: f64) -> Result<Model> {
        Model::new(with_param(&self.base, &self.name, lambda)?)
    }

    /// R, ∂R/∂c, ∂R/∂λ and the truncation indicator at (c, λ).
    fn eval(
        &mut self,
        c: &[f64],
        lambda: f64,
    ) -> Result<(DVector<f64>, DMatrix<f64>, DVector<f64>)> {
        let h = 1e-6 * (1.0 + lambda.abs());
        // the probes may step just outside a parameter's range (γ = 0, d = 0, c = 0 at the
        // start of a branch): f is smooth there, so they skip validation
        let probe = |l: f64| with_param(&self.base, &self.name, l).map(Model::new_unchecked);
        let mp = probe(lambda + h)?;
        let mm = probe(lambda - h)?;
        let (rp, _) = self.hb.residual(&mp, c)?;
        let (rm, _) = self.hb.residual(&mm, c)?;
        let model = self.model(lambda)?;
        let (r, j, _) = self.hb.residual_jacobian(&model, c)?;
        Ok((r, j, (rp - rm) / (2.0 * h)))
    }

    fn orbit(
        &mut self,
        c: &[f64],
        lambda: f64,
        residual: f64,
        iterations: usize,
    ) -> Result<HbOrbit> {
        let model = self.model(lambda)?;
        let (_, trunc) = self.hb.residual(&model, c)?;
        let (omega, period) = self.hb.omega_period(&model)?;
        Ok(HbOrbit {
            params: model.params,
            config: self.hb.config,
            coeffs: c.to_vec(),
            omega,
            period,
            residual,
            truncation: trunc,
            iterations,
        })
    }
}

/// `base` with parameter `name` set to `value`. Setting `eta` keeps the ratio η_s/η (so
/// equation (2.7), η_s = η, stays (2.7), and a rational ratio keeps its common period); name
/// `eta_s` to move the spin modulation alone (a harmonic balance then needs d = 0 or ρ = 0, or
/// the ratio stops being rational).
pub fn with_param(base: &Params, name: &str, value: f64) -> Result<Params> {
    let mut p = *base;
    *p.get_mut(name)
        .ok_or_else(|| Error::Input(format!("unknown parameter '{name}' to continue")))? = value;
    if name == "eta" {
        p.eta_s = if base.eta_s == base.eta {
            value
        } else {
            value * (base.eta_s / base.eta)
        };
    }
    Ok(p)
}

/// Bordered matrix [[J, R_λ]; tᵀ].
fn bordered(j: &DMatrix<f64>, rl: &DVector<f64>, t: &DVector<f64>) -> DMatrix<f64> {
    let n = j.nrows();
    let mut a = DMatrix::zeros(n + 1, n + 1);
    a.view_mut((0, 0), (n, n)).copy_from(j);
    a.view_mut((0, n), (n, 1)).copy_from(rl);
    a.view_mut((n, 0), (1, n + 1)).copy_from(&t.transpose());
    a
}

fn split(u: &DVector<f64>) -> (&[f64], f64) {
    let n = u.len() - 1;
    (&u.as_slice()[..n], u[n])
}

struct Corrected {
    u: DVector<f64>,
    tangent: DVector<f64>,
    residual: f64,
    iterations: usize,
}

impl ParamProblem {
    /// Predictor–corrector step of arclength `ds` from (u0, t0).
    fn correct(
        &mut self,
        u0: &DVector<f64>,
        t0: &DVector<f64>,
        ds: f64,
        max_iter: usize,
    ) -> Result<Corrected> {
        let tol = self.hb.config.tol;
        let n = u0.len() - 1;
        let mut u = u0 + ds * t0;
        for it in 1..=max_iter {
            let (c, l) = split(&u);
            let (r, j, rl) = self.eval(c, l)?;
            let arc = t0.dot(&(&u - u0)) - ds;
            let norm = r.norm();
            let a = bordered(&j, &rl, t0);
            if norm < tol && arc.abs() < tol {
                let mut rhs = DVector::zeros(n + 1);
                rhs[n] = 1.0;
                let t = a
                    .lu()
                    .solve(&rhs)
                    .ok_or_else(|| Error::NoConvergence("singular bordered Jacobian".into()))?;
                let t = t.normalize();
                let t = if t.dot(t0) < 0.0 { -t } else { t };
                return Ok(Corrected {
                    u,
                    tangent: t,
                    residual: norm,
                    iterations: it,
                });
            }
            let mut rhs = DVector::zeros(n + 1);
            rhs.rows_mut(0, n).copy_from(&r);
            rhs[n] = arc;
            let du = a.lu().solve(&rhs).ok_or_else(|| {
                Error::NoConvergence(format!(
                    "continuation corrector: singular bordered Jacobian (||R|| = {norm:.3e})"
                ))
            })?;
            u -= du;
            if !u.iter().all(|x| x.is_finite()) {
                break;
            }
        }
        Err(Error::NoConvergence(format!(
            "continuation corrector did not converge in {max_iter} iterations (step {ds:.3e})"
        )))
    }
}

/// Trace the branch of `start` (a converged orbit at parameter value `cfg.from`) towards
/// `cfg.to`, with Floquet multipliers at every point and the special points located.
pub fn continue_branch(start: &HbOrbit, cfg: &ContinuationConfig) -> Result<Branch> {
    let base = with_param(&start.params, &cfg.param, cfg.from)?;
    if !(cfg.ds > 0.0 && cfg.ds_min > 0.0 && cfg.ds_max >= cfg.ds_min) {
        return Err(Error::Input(format!(
            "continuation steps must satisfy 0 < ds_min <= ds_max and ds > 0 (got ds = {}, \
             ds_min = {}, ds_max = {})",
            cfg.ds, cfg.ds_min, cfg.ds_max
        )));
    }
    let mut prob = ParamProblem {
        hb: HarmonicBalance::new(start.config)?,
        base,
        name: cfg.param.clone(),
    };
    let model0 = prob.model(cfg.from)?;
    // make sure the start point solves the problem at `from`
    let start = prob.hb.solve(&model0, &start.coeffs)?;
    let n = start.coeffs.len();
    let mut u = DVector::from_iterator(n + 1, start.coeffs.iter().copied().chain([cfg.from]));
    // initial tangent: [J, R_λ; e_λᵀ] t = (0, 1), oriented towards `to`
    let (_, j, rl) = prob.eval(&start.coeffs, cfg.from)?;
    let mut e = DVector::zeros(n + 1);
    e[n] = 1.0;
    let mut t = bordered(&j, &rl, &e)
        .lu()
        .solve(&e)
        .ok_or_else(|| Error::NoConvergence("singular Jacobian at the start of the branch".into()))?
        .normalize();
    if (t[n] > 0.0) != (cfg.to > cfg.from) {
        t = -t;
    }
    let (lo, hi) = (cfg.from.min(cfg.to), cfg.from.max(cfg.to));
    let floquet_of = |orbit: &HbOrbit| {
        let model = Model::new_unchecked(orbit.params);
        floquet_hb(&model, orbit, cfg.floquet_steps)
    };
    let mut points = vec![BranchPoint {
        param: cfg.from,
        amplitude: start.amplitude(),
        floquet: floquet_of(&start),
        orbit: start,
        dparam_ds: t[n],
    }];
    let mut events = Vec::new();
    let mut ds = cfg.ds;
    let stop_reason;
    loop {
        if points.len() >= cfg.max_points {
            stop_reason = format!("reached {} points", cfg.max_points);
            break;
        }
        let step = loop {
            match prob.correct(&u, &t, ds, cfg.corrector_iter) {
                Ok(s) => break Ok(s),
                Err(e) => {
                    if !cfg.adaptive || ds * 0.5 < cfg.ds_min {
                        break Err(e);
                    }
                    ds *= 0.5;
                }
            }
        };
        let step = match step {
            Ok(s) => s,
            Err(e) => {
                stop_reason = format!("stopped at {} = {}: {e}", cfg.param, u[n]);
                break;
            }
        };
        let (c, l) = split(&step.u);
        let orbit = prob.orbit(c, l, step.residual, step.iterations)?;
        let point = BranchPoint {
            param: l,
            amplitude: orbit.amplitude(),
            floquet: floquet_of(&orbit),
            orbit,
            dparam_ds: step.tangent[n],
        };
        let prev = points.last().expect("branch has a start point");
        for kind in crossings(&prev.floquet, &point.floquet) {
            let after = points.len() - 1;
            let ev = match locate(&mut prob, &u, &t, ds, kind, cfg, after) {
                Ok(ev) => ev,
                Err(_) => {
                    let prev = &points[after];
                    let near = if test_value(&prev.floquet, kind).abs()
                        < test_value(&point.floquet, kind).abs()
                    {
                        prev
                    } else {
                        &point
                    };
                    BifurcationEvent {
                        kind,
                        param: near.param,
                        after,
                        orbit: near.orbit.clone(),
                        floquet: near.floquet,
                        located: false,
                    }
                }
            };
            events.push(ev);
        }
        let stop_event = cfg
            .stop_at
            .and_then(|k| events.iter().find(|e| e.kind == k))
            .map(|e| e.param);
        if cfg.adaptive {
            if step.iterations <= 3 {
                ds = (ds * 1.5).min(cfg.ds_max);
            } else if step.iterations >= 6 {
                ds = (ds * 0.6).max(cfg.ds_min);
            }
        }
        u = step.u;
        t = step.tangent;
        let outside = l < lo - 1e-12 || l > hi + 1e-12;
        points.push(point);
        if let Some(at) = stop_event {
            stop_reason = format!(
                "stopped at the {} at {} = {at}",
                cfg.stop_at.map_or("", EventKind::label),
                cfg.param
            );
            break;
        }
        if outside {
            stop_reason = format!("{} left [{lo}, {hi}]", cfg.param);
            break;
        }
    }
    Ok(Branch {
        param: cfg.param.clone(),
        points,
        events,
        stop_reason,
    })
}

/// The test functions whose sign changes between two consecutive points.
fn crossings(a: &Floquet, b: &Floquet) -> Vec<EventKind> {
    let mut out = Vec::new();
    if a.fold_test() * b.fold_test() < 0.0 {
        out.push(EventKind::Fold);
    }
    if a.flip_test() * b.flip_test() < 0.0 {
        out.push(EventKind::PeriodDoubling);
    }
    if let (Some(x), Some(y)) = (a.neimark_sacker_test(), b.neimark_sacker_test()) {
        if x * y < 0.0 {
            out.push(EventKind::NeimarkSacker);
        }
    }
    out
}

fn test_value(f: &Floquet, kind: EventKind) -> f64 {
    match kind {
        EventKind::Fold => f.fold_test(),
        EventKind::PeriodDoubling => f.flip_test(),
        EventKind::NeimarkSacker => f.neimark_sacker_test().unwrap_or(f.det() - 1.0),
    }
}

/// Regula falsi (Illinois) on the test function along the arc from (u0, t0), σ ∈ (0, ds).
fn locate(
    prob: &mut ParamProblem,
    u0: &DVector<f64>,
    t0: &DVector<f64>,
    ds: f64,
    kind: EventKind,
    cfg: &ContinuationConfig,
    after: usize,
) -> Result<BifurcationEvent> {
    // σ = 0 is the previous point itself
    let f0 = {
        let (c, l) = split(u0);
        let orbit = prob.orbit(c, l, 0.0, 0)?;
        test_value(
            &floquet_hb(
                &Model::new_unchecked(orbit.params),
                &orbit,
                cfg.floquet_steps,
            ),
            kind,
        )
    };
    let mut eval = |s: f64| -> Result<(f64, HbOrbit, Floquet)> {
        let st = prob.correct(u0, t0, s, cfg.corrector_iter + 4)?;
        let (c, l) = split(&st.u);
        let orbit = prob.orbit(c, l, st.residual, st.iterations)?;
        let f = floquet_hb(
            &Model::new_unchecked(orbit.params),
            &orbit,
            cfg.floquet_steps,
        );
        Ok((test_value(&f, kind), orbit, f))
    };
    let (mut a, mut fa) = (0.0, f0);
    let (mut b, mut fb_, mut best) = {
        let (v, o, f) = eval(ds)?;
        (ds, v, (o, f))
    };
    let mut side = 0;
    for _ in 0..40 {
        if (b - a).abs() < 1e-12 * ds.max(1e-300) || fb_.abs() < 1e-12 {
            break;
        }
        let s = (a * fb_ - b * fa) / (fb_ - fa);
        let (fs, o, f) = eval(s)?;
        best = (o, f);
        if fs * fb_ < 0.0 {
            a = b;
            fa = fb_;
            side = 0;
        } else {
            // Illinois: halve the retained end's value when it is kept twice
            if side == 1 {
                fa *= 0.5;
            }
            side = 1;
        }
        b = s;
        fb_ = fs;
        if fs.abs() < 1e-12 {
            break;
        }
    }
    let (orbit, floquet) = best;
    Ok(BifurcationEvent {
        kind,
        param: orbit.params.get(&cfg.param).unwrap_or(f64::NAN),
        after,
        orbit,
        floquet,
        located: true,
    })
}

/// One pseudo-arclength step of length `ds` along the unit direction `t` (coefficients, then
/// parameter) from the solution (`coeffs`, `value`) of the harmonic balance `config` in
/// parameter `param` of `base`: the predictor u0 + ds·t corrected by the bordered Newton
/// iteration. Used to step off a period doubling onto the branch of period 2q along the flip
/// eigenfunction (a pitchfork in the doubled basis).
pub fn arclength_step(
    config: HbConfig,
    base: &Params,
    param: &str,
    (coeffs, value): (&[f64], f64),
    t: &[f64],
    ds: f64,
) -> Result<HbOrbit> {
    let mut prob = ParamProblem {
        hb: HarmonicBalance::new(config)?,
        base: *base,
        name: param.to_string(),
    };
    let n = coeffs.len();
    if t.len() != n + 1 {
        return Err(Error::Input(format!(
            "arclength step: direction has {} components, expected {}",
            t.len(),
            n + 1
        )));
    }
    let u0 = DVector::from_iterator(n + 1, coeffs.iter().copied().chain([value]));
    let t0 = DVector::from_column_slice(t).normalize();
    let st = prob.correct(&u0, &t0, ds, 16)?;
    let (c, l) = split(&st.u);
    prob.orbit(c, l, st.residual, st.iterations)
}

/// Branch switching at a period doubling: the period-2T orbit that bifurcates from `event`.
/// The guess is the period-T orbit written in the doubled basis plus ε times the flip
/// eigenfunction (the solution of the variational equation from the eigenvector of μ = −1,
/// anti-periodic over T), solved a little past the bifurcation on either side; the result must
/// be a genuine period-2T orbit (its least period is 2T, not the old orbit seen twice).
pub fn switch_period_doubling(
    event: &BifurcationEvent,
    param: &str,
    offsets: &[f64],
) -> Result<HbOrbit> {
    if event.kind != EventKind::PeriodDoubling {
        return Err(Error::Input(format!(
            "branch switching q -> 2q needs a period-doubling point, got a {}",
            event.kind.label()
        )));
    }
    let base = &event.orbit;
    let cfg2 = HbConfig {
        harmonics: 2 * base.config.harmonics,
        subharmonic: 2 * base.config.subharmonic,
        rotation: 2 * base.config.rotation,
        samples: 0,
        ..base.config
    };
    let model = Model::new_unchecked(base.params);
    let ev = flip_eigenvector(&event.floquet)
        .ok_or_else(|| Error::Input("no real multiplier near -1 at this point".into()))?;
    // δβ(τ) over 2T from the eigenvector, by RK4 on the variational equation
    let m2 = cfg2.sample_count();
    let period2 = 2.0 * base.period;
    let substeps = 8;
    let h = period2 / (m2 * substeps) as f64;
    let mut dbeta = Vec::with_capacity(m2);
    let mut x = ev;
    let beta = |tau: f64| base.state(tau)[0];
    for i in 0..m2 {
        dbeta.push(x[0]);
        let t0 = i as f64 * substeps as f64 * h;
        let w = monodromy_along(&model, beta, t0, h * substeps as f64, substeps);
        x = [
            w[0][0] * x[0] + w[0][1] * x[1],
            w[1][0] * x[0] + w[1][1] * x[1],
        ];
    }
    let omega2 = std::f64::consts::TAU / period2;
    let eig = fit_series(&dbeta, cfg2.harmonics, 0, omega2, period2);
    let doubled = base.doubled_coeffs(cfg2.harmonics);
    let mut hb = HarmonicBalance::new(cfg2)?;
    let mut last_err = None;
    for &off in offsets {
        let value = base.params.get(param).unwrap_or(f64::NAN) + off;
        let Ok(model) = with_param(&base.params, param, value).and_then(Model::new) else {
            continue;
        };
        for eps in [0.2, -0.2, 0.05, -0.05, 0.5, -0.5] {
            let guess: Vec<f64> = doubled.iter().zip(&eig).map(|(d, e)| d + eps * e).collect();
            match hb.solve(&model, &guess) {
                Ok(o) => {
                    if o.least_subharmonic() == o.config.subharmonic {
                        return Ok(o);
                    }
                }
                Err(e) => last_err = Some(e),
            }
        }
    }
    Err(last_err.unwrap_or_else(|| {
        Error::NoConvergence(format!(
            "branch switching at {param} = {}: every guess collapsed onto the period-{} orbit",
            event.param, base.config.subharmonic
        ))
    }))
}
