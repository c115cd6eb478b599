//! Two-parameter continuation of folds and period doublings of harmonic-balance orbits
//! (Kuznetsov, *Elements of Applied Bifurcation Theory*, §10.2–10.3 on the continuation of
//! codimension-one bifurcations of cycles and on bordered test functions; Govaerts, *Numerical
//! Methods for Bifurcations of Dynamical Equilibria*, §3.4 on bordered matrices; docs/model.md §4
//! and docs/periodic.md).
//!
//! The unknown is u = (c, λ1, λ2): the 2N+1 coefficients of the orbit and two parameters. The
//! extended system is
//!
//! ```text
//! R(c, λ1, λ2) = 0          the harmonic-balance residual (2N+1 equations)
//! g(c, λ1, λ2) = 0          the bordered test function of the bifurcation
//! ```
//!
//! with g the last component of the solution of [[H, b]; [dᵀ, 0]] (v, g) = (0, 1), where H is
//! the Galerkin matrix of the variational operator δβ'' + c δβ' − ∂f/∂β δβ: on the T-periodic
//! functions (H = ∂R/∂c, singular at a multiplier +1, a fold) or on the T-anti-periodic
//! functions (Hill's matrix [`HarmonicBalance::flip_matrix`], singular at a multiplier −1, a
//! period doubling). g vanishes exactly where H is singular, is smooth through it, and v is
//! then the null vector: the critical eigenfunction. The borders b, d are the left and right
//! singular vectors of the smallest singular value at the start and are replaced by the last
//! null vectors along the curve, so the bordered matrix stays well conditioned.
//!
//! The curve is followed by pseudo-arclength (Keller) on [R; g; tᵀ(u − u_k) − Δs] = 0. ∂R/∂c
//! is the analytic harmonic-balance Jacobian; ∂R/∂λ are central differences, the row ∂g/∂u
//! forward differences (each is one harmonic-balance evaluation and one small LU). Every point
//! also gets its Floquet multipliers by RK4 along the series: the independent check that one
//! multiplier is ±1 there. Codimension-two points are flagged where their test functions change
//! sign between two points: the 1:2 resonance (the other multiplier −1 on a period-doubling
//! curve), the 1:1 resonance (the other +1 on a fold curve) and the cusp (the fold curve's
//! direction in the parameter plane reverses: dλ1/ds = dλ2/ds = 0). By Liouville the product of
//! the multipliers is e^{−cT}, so both resonances need c ≤ 0 and cannot occur with damping.

use nalgebra::{DMatrix, DVector};

use crate::error::{Error, Result};
use crate::model::{Model, Params};
use crate::periodic::continuation::with_param;
use crate::periodic::floquet::{floquet_hb, Floquet, FLOQUET_STEPS_PER_PERIOD};
use crate::periodic::ihb::{HarmonicBalance, HbConfig, HbOrbit};

/// Which codimension-one bifurcation a curve follows.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum CurveKind {
    /// A real multiplier +1 (cyclic fold, turning point of the orbit branch).
    Fold,
    /// A real multiplier −1 (period doubling).
    PeriodDoubling,
}

impl CurveKind {
    pub fn label(self) -> &'static str {
        match self {
            CurveKind::Fold => "fold",
            CurveKind::PeriodDoubling => "period-doubling",
        }
    }

    /// The Floquet test function of the kind: det(Φ − I) for a fold, det(Φ + I) for a period
    /// doubling (docs/model.md §4).
    pub fn floquet_test(self, f: &Floquet) -> f64 {
        match self {
            CurveKind::Fold => f.fold_test(),
            CurveKind::PeriodDoubling => f.flip_test(),
        }
    }

    /// The critical multiplier, +1 or −1.
    pub fn multiplier(self) -> f64 {
        match self {
            CurveKind::Fold => 1.0,
            CurveKind::PeriodDoubling => -1.0,
        }
    }
}

/// A codimension-two point on a curve.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum Codim2Kind {
    /// Both multipliers −1 (on a period-doubling curve).
    Resonance1To2,
    /// Both multipliers +1 (on a fold curve).
    Resonance1To1,
    /// Two folds meet: the fold curve turns back in the parameter plane.
    Cusp,
}

impl Codim2Kind {
    pub fn label(self) -> &'static str {
        match self {
            Codim2Kind::Resonance1To2 => "1:2 resonance",
            Codim2Kind::Resonance1To1 => "1:1 resonance",
            Codim2Kind::Cusp => "cusp",
        }
    }
}

/// Settings of a two-parameter continuation.
#[derive(Debug, Clone, PartialEq)]
pub struct CurveConfig {
    /// The parameter the bifurcation was found in (λ1).
    pub first: String,
    /// The second parameter (λ2); the curve stops where it leaves [min(from, to), max(from, to)].
    pub second: String,
    pub from: f64,
    pub to: f64,
    /// Initial, smallest and largest arclength step (in the joint space of coefficients and
    /// parameters).
    pub ds: f64,
    pub ds_min: f64,
    pub ds_max: f64,
    /// Points on each side of the start (the curve is traced both ways).
    pub max_points: usize,
    /// RK4 steps per drive period for the Floquet check at each point.
    pub floquet_steps: usize,
    /// Corrector iterations before the step is halved.
    pub corrector_iter: usize,
    /// Adapt the step (false: constant ds, for reproducible timings).
    pub adaptive: bool,
}

impl CurveConfig {
    /// Continue in `second` over [from, to] (default Δs = |to − from|/50).
    pub fn new(first: &str, second: &str, from: f64, to: f64) -> Self {
        let span = (to - from).abs().max(1e-6);
        CurveConfig {
            first: first.into(),
            second: second.into(),
            from,
            to,
            ds: span / 50.0,
            ds_min: span * 1e-6,
            ds_max: span / 10.0,
            max_points: 500,
            floquet_steps: FLOQUET_STEPS_PER_PERIOD / 2,
            corrector_iter: 8,
            adaptive: true,
        }
    }
}

/// A converged bifurcation point: the orbit, its two parameter values and the checks.
#[derive(Debug, Clone, PartialEq)]
pub struct CurvePoint {
    pub first: f64,
    pub second: f64,
    pub orbit: HbOrbit,
    /// Floquet multipliers by RK4 along the series (one of them ≈ ±1).
    pub floquet: Floquet,
    /// The bordered test function's null vector (the critical eigenfunction's coefficients).
    pub null_vector: Vec<f64>,
    /// (dλ1/ds, dλ2/ds) of the unit tangent.
    pub direction: [f64; 2],
}

impl CurvePoint {
    /// |μ − (±1)| for the multiplier nearest the critical value: how far the RK4 monodromy is
    /// from the bifurcation the harmonic balance says this is.
    pub fn multiplier_error(&self, kind: CurveKind) -> f64 {
        let target = kind.multiplier();
        self.floquet
            .multipliers
            .iter()
            .map(|m| (m - target).norm())
            .fold(f64::INFINITY, f64::min)
    }

    /// The multiplier other than the critical one.
    pub fn other_multiplier(&self, kind: CurveKind) -> f64 {
        let target = kind.multiplier();
        let [a, b] = self.floquet.multipliers;
        if (a - target).norm() <= (b - target).norm() {
            b.re
        } else {
            a.re
        }
    }
}

/// A codimension-two point flagged between two curve points.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct Codim2Point {
    pub kind: Codim2Kind,
    /// Linear interpolation of the two parameters where the test function vanishes.
    pub first: f64,
    pub second: f64,
    /// Index of the curve point after which it lies.
    pub after: usize,
}

/// A traced curve of folds or period doublings in the (λ1, λ2) plane.
#[derive(Debug, Clone)]
pub struct BifurcationCurve {
    pub kind: CurveKind,
    pub first: String,
    pub second: String,
    /// The points in order along the curve (the start is at index `start`).
    pub points: Vec<CurvePoint>,
    pub start: usize,
    pub codim2: Vec<Codim2Point>,
    /// Why each end stopped (towards decreasing, then increasing arclength).
    pub stop_reasons: [String; 2],
}

impl BifurcationCurve {
    /// The largest distance of a point's RK4 multiplier from ±1.
    pub fn max_multiplier_error(&self) -> f64 {
        self.points
            .iter()
            .map(|p| p.multiplier_error(self.kind))
            .fold(0.0, f64::max)
    }

    /// (λ1, λ2) of every point.
    pub fn parameter_points(&self) -> Vec<(f64, f64)> {
        self.points.iter().map(|p| (p.first, p.second)).collect()
    }
}

/// The extended system for one orbit configuration and one or two free parameters.
struct Extended {
    hb: HarmonicBalance,
    base: Params,
    names: Vec<String>,
    kind: CurveKind,
    /// Borders of the test matrix: column b, row d.
    b: DVector<f64>,
    d: DVector<f64>,
}

/// The bordered solve's results at one point.
struct TestValue {
    g: f64,
    v: DVector<f64>,
    w: DVector<f64>,
}

impl Extended {
    fn params(&self, values: &[f64]) -> Result<Params> {
        let mut p = self.base;
        for (name, &v) in self.names.iter().zip(values) {
            p = with_param(&p, name, v)?;
        }
        Ok(p)
    }

    fn split<'a>(&self, u: &'a DVector<f64>) -> (&'a [f64], &'a [f64]) {
        let n = self.hb.config.unknowns();
        (&u.as_slice()[..n], &u.as_slice()[n..])
    }

    fn test_matrix(&mut self, model: &Model, c: &[f64]) -> Result<DMatrix<f64>> {
        match self.kind {
            CurveKind::Fold => Ok(self.hb.residual_jacobian(model, c)?.1),
            CurveKind::PeriodDoubling => self.hb.flip_matrix(model, c),
        }
    }

    fn bordered_test(&self, h: &DMatrix<f64>, adjoint: bool) -> Result<TestValue> {
        let k = h.nrows();
        let mut a = DMatrix::zeros(k + 1, k + 1);
        a.view_mut((0, 0), (k, k)).copy_from(h);
        a.view_mut((0, k), (k, 1)).copy_from(&self.b);
        a.view_mut((k, 0), (1, k)).copy_from(&self.d.transpose());
        let mut e = DVector::zeros(k + 1);
        e[k] = 1.0;
        let lu = a.clone().lu();
        let x = lu.solve(&e).ok_or_else(|| {
            Error::NoConvergence(format!(
                "{} test function: the bordered matrix is singular",
                self.kind.label()
            ))
        })?;
        let w = if adjoint {
            a.transpose()
                .lu()
                .solve(&e)
                .map(|y| y.rows(0, k).into_owned())
                .unwrap_or_else(|| self.b.clone())
        } else {
            self.b.clone()
        };
        Ok(TestValue {
            g: x[k],
            v: x.rows(0, k).into_owned(),
            w,
        })
    }

    fn test(&mut self, model: &Model, c: &[f64]) -> Result<f64> {
        let h = self.test_matrix(model, c)?;
        Ok(self.bordered_test(&h, false)?.g)
    }

    /// F = [R; g] and its Jacobian [[∂R/∂c, ∂R/∂λ…]; [∂g/∂c, ∂g/∂λ…]] at u.
    fn eval(&mut self, u: &DVector<f64>) -> Result<(DVector<f64>, DMatrix<f64>)> {
        let (c, l) = self.split(u);
        let (c, l) = (c.to_vec(), l.to_vec());
        let n = c.len();
        let k = l.len();
        let model = Model::new(self.params(&l)?)?;
        let (r, j, _) = self.hb.residual_jacobian(&model, &c)?;
        let g0 = self.test(&model, &c)?;
        let mut f = DVector::zeros(n + 1);
        f.rows_mut(0, n).copy_from(&r);
        f[n] = g0;
        let mut df = DMatrix::zeros(n + 1, n + k);
        df.view_mut((0, 0), (n, n)).copy_from(&j);
        for i in 0..n {
            let h = 1e-7 * (1.0 + c[i].abs());
            let mut cp = c.clone();
            cp[i] += h;
            df[(n, i)] = (self.test(&model, &cp)? - g0) / h;
        }
        for p in 0..k {
            let h = 1e-6 * (1.0 + l[p].abs());
            // probes may step just outside a parameter's range: f is smooth there
            let probe = |s: &Self, dv: f64| {
                let mut lv = l.clone();
                lv[p] += dv;
                s.params(&lv).map(Model::new_unchecked)
            };
            let (mp, mm) = (probe(self, h)?, probe(self, -h)?);
            let rp = self.hb.residual(&mp, &c)?.0;
            let rm = self.hb.residual(&mm, &c)?.0;
            df.view_mut((0, n + p), (n, 1))
                .copy_from(&((rp - rm) / (2.0 * h)));
            let gp = self.test(&mp, &c)?;
            let gm = self.test(&mm, &c)?;
            df[(n, n + p)] = (gp - gm) / (2.0 * h);
        }
        Ok((f, df))
    }

    /// Point the borders at the null vectors of the test matrix at u (its smallest singular
    /// vectors).
    fn reset_borders(&mut self, u: &DVector<f64>) -> Result<()> {
        let (c, l) = self.split(u);
        let (c, l) = (c.to_vec(), l.to_vec());
        let model = Model::new_unchecked(self.params(&l)?);
        let h = self.test_matrix(&model, &c)?;
        let svd = h.svd(true, true);
        let (Some(uu), Some(vt)) = (svd.u, svd.v_t) else {
            return Err(Error::NoConvergence("SVD of the test matrix failed".into()));
        };
        let imin = svd
            .singular_values
            .iter()
            .enumerate()
            .min_by(|a, b| a.1.total_cmp(b.1))
            .map_or(0, |(i, _)| i);
        self.b = uu.column(imin).into_owned();
        self.d = vt.row(imin).transpose();
        Ok(())
    }

    /// Replace the borders by the current null vectors (normalised).
    fn update_borders(&mut self, u: &DVector<f64>) -> Result<DVector<f64>> {
        let (c, l) = self.split(u);
        let (c, l) = (c.to_vec(), l.to_vec());
        let model = Model::new_unchecked(self.params(&l)?);
        let h = self.test_matrix(&model, &c)?;
        let t = self.bordered_test(&h, true)?;
        let (vn, wn) = (t.v.norm(), t.w.norm());
        if vn > 0.0 && wn > 0.0 && vn.is_finite() && wn.is_finite() {
            self.d = &t.v / vn;
            self.b = &t.w / wn;
        }
        Ok(t.v)
    }

    fn orbit(&mut self, u: &DVector<f64>, iterations: usize) -> Result<HbOrbit> {
        let (c, l) = self.split(u);
        let (c, l) = (c.to_vec(), l.to_vec());
        let model = Model::new(self.params(&l)?)?;
        let (r, trunc) = self.hb.residual(&model, &c)?;
        if trunc > self.hb.config.truncation_tol {
            return Err(Error::NoConvergence(format!(
                "the harmonics above N = {} leave {trunc:.3e} > {:.1e}: the orbit is \
                 under-resolved",
                self.hb.config.harmonics, self.hb.config.truncation_tol
            )));
        }
        let (omega, period) = self.hb.omega_period(&model)?;
        Ok(HbOrbit {
            params: model.params,
            config: self.hb.config,
            coeffs: c,
            omega,
            period,
            residual: r.norm(),
            truncation: trunc,
            iterations,
        })
    }

    /// Newton on the square system [R; g] (one free parameter) or [R; g; arclength] (two).
    /// `arc`: (u0, t0, ds) of the pseudo-arclength condition.
    fn newton(
        &mut self,
        mut u: DVector<f64>,
        arc: Option<(&DVector<f64>, &DVector<f64>, f64)>,
        max_iter: usize,
    ) -> Result<(DVector<f64>, DMatrix<f64>, usize)> {
        let tol = self.hb.config.tol;
        let dim = u.len();
        for it in 1..=max_iter {
            let (f, df) = self.eval(&u)?;
            let mut a = DMatrix::zeros(dim, dim);
            let mut rhs = DVector::zeros(dim);
            a.view_mut((0, 0), (df.nrows(), dim)).copy_from(&df);
            rhs.rows_mut(0, f.len()).copy_from(&f);
            if let Some((u0, t0, ds)) = arc {
                a.view_mut((dim - 1, 0), (1, dim))
                    .copy_from(&t0.transpose());
                rhs[dim - 1] = t0.dot(&(&u - u0)) - ds;
            }
            let du = a.clone().lu().solve(&rhs).ok_or_else(|| {
                Error::NoConvergence(format!(
                    "{} continuation: singular extended Jacobian",
                    self.kind.label()
                ))
            })?;
            let r_norm = f.rows(0, f.len() - 1).norm();
            u -= &du;
            if !u.iter().all(|x| x.is_finite()) {
                break;
            }
            if du.norm() < 1e-11 * (1.0 + u.norm()) && r_norm < 1e3 * tol {
                return Ok((u, df, it));
            }
        }
        Err(Error::NoConvergence(format!(
            "{} continuation: the corrector did not converge in {max_iter} iterations",
            self.kind.label()
        )))
    }
}

/// A bifurcation point located in one parameter with the bordered test function: the orbit,
/// the parameter value and the critical eigenfunction.
#[derive(Debug, Clone, PartialEq)]
pub struct CriticalPoint {
    pub kind: CurveKind,
    pub param: f64,
    pub orbit: HbOrbit,
    /// The null vector of the test matrix: for a period doubling the coefficients (α_j, β_j)
    /// of the anti-periodic eigenfunction Σ α_j cos((j+½)Ωτ) + β_j sin((j+½)Ωτ).
    pub null_vector: Vec<f64>,
    pub iterations: usize,
}

/// Refine a fold or period doubling of `orbit` (e.g. a continuation event, close to it) in
/// parameter `param` by Newton on [R; g] = 0: the value to the accuracy of the harmonic
/// balance, independent of the RK4 monodromy that detected it.
pub fn refine_point(orbit: &HbOrbit, kind: CurveKind, param: &str) -> Result<CriticalPoint> {
    let value = orbit
        .params
        .get(param)
        .ok_or_else(|| Error::Input(format!("unknown parameter '{param}'")))?;
    let mut ext = extended(orbit, kind, vec![param.to_string()])?;
    let u0 = DVector::from_iterator(
        orbit.coeffs.len() + 1,
        orbit.coeffs.iter().copied().chain([value]),
    );
    ext.reset_borders(&u0)?;
    let (u, _, iterations) = ext.newton(u0, None, 30)?;
    let v = ext.update_borders(&u)?;
    let orbit = ext.orbit(&u, iterations)?;
    Ok(CriticalPoint {
        kind,
        param: u[u.len() - 1],
        orbit,
        null_vector: v.as_slice().to_vec(),
        iterations,
    })
}

fn extended(orbit: &HbOrbit, kind: CurveKind, names: Vec<String>) -> Result<Extended> {
    let hb = HarmonicBalance::new(orbit.config)?;
    let k = match kind {
        CurveKind::Fold => orbit.config.unknowns(),
        CurveKind::PeriodDoubling => 2 * orbit.config.harmonics,
    };
    Ok(Extended {
        hb,
        base: orbit.params,
        names,
        kind,
        b: DVector::from_element(k, 1.0 / (k as f64).sqrt()),
        d: DVector::from_element(k, 1.0 / (k as f64).sqrt()),
    })
}

/// Continue the fold or period doubling of `orbit` (a point close to it, e.g. a continuation
/// event in `cfg.first`) in the second parameter `cfg.second`, both ways from its current
/// value, until the second parameter leaves [from, to], the corrector fails or `max_points`
/// points are made on a side. `progress` is told the number of points made so far.
pub fn continue_curve(
    orbit: &HbOrbit,
    kind: CurveKind,
    cfg: &CurveConfig,
    mut progress: impl FnMut(usize),
) -> Result<BifurcationCurve> {
    if !(cfg.ds > 0.0 && cfg.ds_min > 0.0 && cfg.ds_max >= cfg.ds_min) {
        return Err(Error::Input(format!(
            "curve steps must satisfy 0 < ds_min <= ds_max and ds > 0 (got ds = {}, ds_min = \
             {}, ds_max = {})",
            cfg.ds, cfg.ds_min, cfg.ds_max
        )));
    }
    if cfg.first == cfg.second {
        return Err(Error::Input(format!(
            "the second parameter must differ from the first, both are '{}'",
            cfg.first
        )));
    }
    let (lo, hi) = (cfg.from.min(cfg.to), cfg.from.max(cfg.to));
    let second0 = orbit
        .params
        .get(&cfg.second)
        .ok_or_else(|| Error::Input(format!("unknown parameter '{}'", cfg.second)))?;
    if !(lo..=hi).contains(&second0) {
        return Err(Error::Input(format!(
            "{} = {second0} at the bifurcation is outside the curve's range [{lo}, {hi}]",
            cfg.second
        )));
    }
    let start = refine_point(orbit, kind, &cfg.first)?;
    let mut ext = extended(
        &start.orbit,
        kind,
        vec![cfg.first.clone(), cfg.second.clone()],
    )?;
    let n = start.orbit.coeffs.len();
    let u0 = DVector::from_iterator(
        n + 2,
        start
            .orbit
            .coeffs
            .iter()
            .copied()
            .chain([start.param, second0]),
    );
    ext.reset_borders(&u0)?;
    let v0 = ext.update_borders(&u0)?;
    let (_, df) = ext.eval(&u0)?;
    let t0 = tangent(&df, &{
        let mut e = DVector::zeros(n + 2);
        e[n + 1] = 1.0;
        e
    })?;
    let floquet_of =
        |o: &HbOrbit| floquet_hb(&Model::new_unchecked(o.params), o, cfg.floquet_steps);
    let point = |o: HbOrbit, v: &DVector<f64>, t: &DVector<f64>| CurvePoint {
        first: o.params.get(&cfg.first).unwrap_or(f64::NAN),
        second: o.params.get(&cfg.second).unwrap_or(f64::NAN),
        floquet: floquet_of(&o),
        orbit: o,
        null_vector: v.as_slice().to_vec(),
        direction: [t[n], t[n + 1]],
    };
    let first_point = point(start.orbit.clone(), &v0, &t0);
    let borders = (ext.b.clone(), ext.d.clone());
    let mut sides: Vec<(Vec<CurvePoint>, String)> = Vec::new();
    let mut made = 1;
    for sign in [-1.0, 1.0] {
        ext.b = borders.0.clone();
        ext.d = borders.1.clone();
        let mut u = u0.clone();
        let mut t = sign * &t0;
        let mut ds = cfg.ds;
        let mut pts = Vec::new();
        let reason = loop {
            if pts.len() >= cfg.max_points {
                break format!("reached {} points", cfg.max_points);
            }
            // a step that would leave the range ends the side on its bound exactly
            let ahead = u[n + 1] + ds * t[n + 1];
            if ahead < lo || ahead > hi {
                let bound = if ahead < lo { lo } else { hi };
                match end_point(&ext, &u, bound) {
                    Ok((un, v)) => {
                        let Ok(orbit) = ext.orbit(&un, 0) else {
                            break format!("{} reached {bound}", cfg.second);
                        };
                        pts.push(point(orbit, &v, &t));
                        made += 1;
                        progress(made);
                        break format!("{} reached {bound}", cfg.second);
                    }
                    Err(_) if (u[n + 1] - bound).abs() < 1e-9 * (1.0 + bound.abs()) => {
                        break format!("{} reached {bound}", cfg.second);
                    }
                    Err(_) => {}
                }
            }
            let step = loop {
                match ext.newton(&u + ds * &t, Some((&u, &t, ds)), cfg.corrector_iter) {
                    Ok(s) => break Ok(s),
                    Err(e) => {
                        if !cfg.adaptive || ds * 0.5 < cfg.ds_min {
                            break Err(e);
                        }
                        ds *= 0.5;
                    }
                }
            };
            let (un, df, its) = match step {
                Ok(s) => s,
                Err(e) => break format!("stopped at {} = {}: {e}", cfg.second, u[n + 1]),
            };
            let mut tn = match tangent(&df, &t) {
                Ok(x) => x,
                Err(e) => break e.to_string(),
            };
            if tn.dot(&t) < 0.0 {
                tn = -tn;
            }
            let v = match ext.update_borders(&un) {
                Ok(v) => v,
                Err(e) => break e.to_string(),
            };
            let orbit = match ext.orbit(&un, its) {
                Ok(o) => o,
                Err(e) => break format!("stopped at {} = {}: {e}", cfg.second, un[n + 1]),
            };
            let l2 = un[n + 1];
            pts.push(point(orbit, &v, &tn));
            made += 1;
            progress(made);
            if cfg.adaptive {
                if its <= 3 {
                    ds = (ds * 1.5).min(cfg.ds_max);
                } else if its >= 6 {
                    ds = (ds * 0.6).max(cfg.ds_min);
                }
            }
            u = un;
            t = tn;
            if l2 < lo - 1e-12 || l2 > hi + 1e-12 {
                break format!("{} left [{lo}, {hi}]", cfg.second);
            }
        };
        // directions along increasing index of the joined curve
        if sign < 0.0 {
            for p in &mut pts {
                p.direction = [-p.direction[0], -p.direction[1]];
            }
        }
        sides.push((pts, reason));
    }
    let (mut before, r0) = sides.remove(0);
    let (after, r1) = sides.remove(0);
    before.reverse();
    let start_index = before.len();
    let mut points = before;
    points.push(first_point);
    points.extend(after);
    let codim2 = codim2_points(kind, &points);
    Ok(BifurcationCurve {
        kind,
        first: cfg.first.clone(),
        second: cfg.second.clone(),
        points,
        start: start_index,
        codim2,
        stop_reasons: [r0, r1],
    })
}

/// The curve's point at second parameter `bound`, from the point `u` near it: Newton on
/// [R; g] = 0 in (c, λ1) with λ2 = bound. Returns the point (with λ2) and the null vector.
fn end_point(ext: &Extended, u: &DVector<f64>, bound: f64) -> Result<(DVector<f64>, DVector<f64>)> {
    let n = ext.hb.config.unknowns();
    let base = with_param(&ext.base, &ext.names[1], bound)?;
    let mut one = Extended {
        hb: HarmonicBalance::new(ext.hb.config)?,
        base,
        names: vec![ext.names[0].clone()],
        kind: ext.kind,
        b: ext.b.clone(),
        d: ext.d.clone(),
    };
    let (u1, _, _) = one.newton(u.rows(0, n + 1).into_owned(), None, 20)?;
    let v = one.update_borders(&u1)?;
    let mut out = DVector::zeros(n + 2);
    out.rows_mut(0, n + 1).copy_from(&u1);
    out[n + 1] = bound;
    Ok((out, v))
}

/// The unit tangent: the solution of [DF; eᵀ] t = (0, 1), DF of one row fewer than columns.
fn tangent(df: &DMatrix<f64>, e: &DVector<f64>) -> Result<DVector<f64>> {
    let (rows, cols) = df.shape();
    let mut a = DMatrix::zeros(cols, cols);
    a.view_mut((0, 0), (rows, cols)).copy_from(df);
    a.view_mut((rows, 0), (1, cols)).copy_from(&e.transpose());
    let mut rhs = DVector::zeros(cols);
    rhs[rows] = 1.0;
    Ok(a.lu()
        .solve(&rhs)
        .ok_or_else(|| Error::NoConvergence("singular Jacobian for the curve's tangent".into()))?
        .normalize())
}

/// Codimension-two points between consecutive points, by sign changes of their test
/// functions, placed by linear interpolation.
fn codim2_points(kind: CurveKind, points: &[CurvePoint]) -> Vec<Codim2Point> {
    let mut out = Vec::new();
    for (i, w) in points.windows(2).enumerate() {
        let (a, b) = (&w[0], &w[1]);
        let lerp = |fa: f64, fb: f64, kind: Codim2Kind| {
            let s = fa / (fa - fb);
            Codim2Point {
                kind,
                first: a.first + s * (b.first - a.first),
                second: a.second + s * (b.second - a.second),
                after: i,
            }
        };
        let (ra, rb) = (
            a.other_multiplier(kind) - kind.multiplier(),
            b.other_multiplier(kind) - kind.multiplier(),
        );
        if ra * rb < 0.0 {
            out.push(lerp(
                ra,
                rb,
                match kind {
                    CurveKind::Fold => Codim2Kind::Resonance1To1,
                    CurveKind::PeriodDoubling => Codim2Kind::Resonance1To2,
                },
            ));
        }
        if kind == CurveKind::Fold {
            // the projection's direction reverses: its component along the previous
            // direction changes sign where dλ1/ds and dλ2/ds vanish together
            let (da, db) = (a.direction, b.direction);
            let dot = da[0] * db[0] + da[1] * db[1];
            if dot < 0.0 {
                let na = (da[0] * da[0] + da[1] * da[1]).sqrt();
                let nb = (db[0] * db[0] + db[1] * db[1]).sqrt();
                out.push(lerp(na, -nb, Codim2Kind::Cusp));
            }
        }
    }
    out
}

/// The configuration of a period-2q series built from a period-q one (harmonics and rotation
/// doubled).
pub fn doubled_config(config: &HbConfig) -> HbConfig {
    HbConfig {
        harmonics: 2 * config.harmonics,
        subharmonic: 2 * config.subharmonic,
        rotation: 2 * config.rotation,
        samples: 0,
        ..*config
    }
}

/// The anti-periodic null vector of a period doubling written as the odd harmonics of the
/// period-2q series with `harmonics` harmonics: α_j cos((j+½)Ωτ) is harmonic 2j+1 of Ω/2.
pub fn flip_direction(point: &CriticalPoint, harmonics: usize) -> Vec<f64> {
    let mut c = vec![0.0; 2 * harmonics + 1];
    for (j, pair) in point.null_vector.chunks(2).enumerate() {
        let k = 2 * j + 1;
        if k > harmonics {
            break;
        }
        c[2 * k - 1] = pair[0];
        c[2 * k] = pair[1];
    }
    c
}
