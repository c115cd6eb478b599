//! Transient chaos (Kantz & Grassberger 1985, "Repellers, semi-attractors, and long-lived
//! chaotic transients", Physica D 17, 75; Lai & Tél, *Transient Chaos*, Springer 2011, ch. 1–2):
//! below the onset of a chaotic attractor a chaotic saddle — a horseshoe left by the transverse
//! intersection of the manifolds (docs/analytic.md) — holds trajectories for a while before
//! they escape to a regular attractor. From a box of initial conditions this module measures
//!
//! - the finite-time λ1 of every trajectory over a window of W section periods (Benettin in the
//!   SIMD lanes of [`TangentEnsemble`], from the identity frame at τ0) and its distribution;
//! - each trajectory's lifetime: the first period of a run of [`SETTLE_RUN`] periods whose
//!   section point comes back within `tol` of itself after p ≤ `max_period` periods (it has
//!   settled on a periodic attractor; the approach to it adds the same few periods to every
//!   lifetime, which shifts P(t) and leaves its slope alone);
//! - the survival fraction P(t), its exponential tail P(t) ∝ exp(−κt) on the log-linear part
//!   ([`fit_escape`]), the mean lifetime, and the partial information dimension of the saddle
//!   along its unstable direction, d1 = 1 − κ/λ̄1 with λ̄1 the mean finite-time λ1 of the
//!   trajectories still on the saddle at the end of the window (Kantz & Grassberger's relation
//!   κ = λ1(1 − d1) for a two-dimensional map).
//!
//! Time is counted in section periods (κ per period; divide by T for κ per unit τ).

use rayon::prelude::*;
use serde::Serialize;

use crate::error::{Error, Result};
use crate::integrate::ensemble::LANES;
use crate::integrate::section::section_distance;
use crate::integrate::tangent_ensemble::TangentEnsemble;
use crate::integrate::Section;
use crate::model::Model;

/// Consecutive recurrent periods after which a trajectory counts as settled.
pub const SETTLE_RUN: usize = 8;

/// Fewest trajectories alive at the end of the fitted part of P(t) (ln P is noisy below).
pub const MIN_ALIVE: usize = 20;

/// Fewest escapes inside the fitted part.
pub const MIN_ESCAPES: usize = 20;

/// The log-linear part starts where P(t) first falls to this (after the quick escape of the
/// initial conditions that never came near the saddle).
pub const FIT_START_FRACTION: f64 = 0.5;

/// How the initial conditions are chosen and followed.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct TransientOptions {
    /// The box β ∈ [beta.0, beta.1], v ∈ [v.0, v.1] (grid × grid states at the cell centres).
    pub beta: (f64, f64),
    pub v: (f64, f64),
    pub grid: usize,
    /// States added to the grid's.
    pub extra: Vec<[f64; 2]>,
    pub section: Section,
    pub steps_per_period: usize,
    pub tau0: f64,
    /// Periods of the finite-time λ1.
    pub window: usize,
    /// Periods each trajectory is followed at most (≥ window).
    pub max_periods: usize,
    /// Closeness of a section point to itself p periods later that counts as recurrence.
    pub tol: f64,
    /// Largest period p looked for.
    pub max_period: usize,
}

impl TransientOptions {
    /// The initial states: the grid's cell centres, then the extra states.
    pub fn initial_states(&self) -> Vec<[f64; 2]> {
        let n = self.grid;
        let at = |(a, b): (f64, f64), i: usize| a + (b - a) * (i as f64 + 0.5) / n as f64;
        let mut x: Vec<[f64; 2]> = (0..n * n)
            .map(|k| [at(self.beta, k % n), at(self.v, k / n)])
            .collect();
        x.extend(&self.extra);
        x
    }

    /// Refuse a run that measures nothing.
    pub fn check(&self) -> Result<()> {
        let bad = |what: &str| Err(Error::Input(format!("transient chaos: {what}")));
        if self.grid == 0 && self.extra.is_empty() {
            return bad("the box needs at least one initial state (--grid ≥ 1)");
        }
        if self.window == 0 || self.max_periods < self.window {
            return bad("--window must be ≥ 1 and --max-periods ≥ --window");
        }
        if !(self.tol > 0.0 && self.tol.is_finite()) || self.max_period == 0 {
            return bad("--tol must be positive and finite, --max-period ≥ 1");
        }
        Ok(())
    }

    /// Lane-periods of the run at most (the budget of a caller), tangent periods counted as 3.
    pub fn lane_periods(&self) -> f64 {
        let n = (self.grid * self.grid + self.extra.len()) as f64;
        n * (3 * self.window + self.max_periods - self.window) as f64
    }
}

/// One trajectory: finite-time λ1 over the window (NaN if it diverged) and its lifetime in
/// periods (None: still chaotic at `max_periods`, or diverged).
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Transient {
    pub x0: [f64; 2],
    pub lambda1: f64,
    /// Finite-time λ1 over the second half of the window, periods ⌊W/2⌋ … W (NaN if diverged).
    pub lambda1_late: f64,
    pub lifetime: Option<usize>,
    pub diverged: bool,
}

/// The exponential tail of P(t).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct EscapeFit {
    /// κ per period from the least-squares slope of ln P(t) on [from, to].
    pub kappa: f64,
    /// Its statistical error κ/√n, n the escapes in [from, to] (Poisson).
    pub error: f64,
    /// κ by maximum likelihood of the residual lifetimes after `from`, censored at `to`: an
    /// independent estimate of the same rate.
    pub kappa_mle: f64,
    pub from: usize,
    pub to: usize,
    pub escapes: usize,
}

/// What a box of initial conditions shows.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct TransientStats {
    pub trajectories: Vec<Transient>,
    /// P(t) for t = 0 … max_periods (fraction of the non-diverged trajectories not settled).
    pub survival: Vec<f64>,
    /// Mean lifetime of the trajectories that settled (periods), None if none did.
    pub mean_lifetime: Option<f64>,
    /// Trajectories still unsettled at max_periods.
    pub survivors: usize,
    pub diverged: usize,
    /// Mean finite-time λ1 (per unit τ) of the trajectories unsettled at the window's end.
    pub saddle_lambda1: Option<f64>,
    /// The fit, or why there is none.
    pub escape: std::result::Result<EscapeFit, String>,
    /// d1 = 1 − κ/(λ̄1 T) (Kantz & Grassberger 1985), when both are known and λ̄1 > 0.
    pub dimension: Option<f64>,
}

/// Whether a section point recurs after p ≤ max_p periods (β modulo 2π) in `recent` (newest
/// last).
fn recurs(recent: &[[f64; 2]], max_p: usize, tol: f64) -> bool {
    let n = recent.len();
    (1..=max_p.min(n.saturating_sub(1)))
        .any(|p| section_distance(recent[n - 1], recent[n - 1 - p]) < tol)
}

/// One batch of at most [`LANES`] trajectories on the ensemble.
fn batch(model: &Model, x0: &[[f64; 2]], o: &TransientOptions) -> Result<Vec<Transient>> {
    let models = vec![*model; x0.len()];
    let mut e = TangentEnsemble::new(&models, x0, o.section, o.steps_per_period, o.tau0)?;
    let n = x0.len();
    let mut recent: Vec<Vec<[f64; 2]>> = vec![Vec::with_capacity(o.max_period + 2); n];
    let mut run = vec![0usize; n];
    let mut lifetime: Vec<Option<usize>> = vec![None; n];
    let mut lambda1 = vec![f64::NAN; n];
    let mut half = vec![0.0; n];
    let h = o.window / 2;
    for t in 1..=o.max_periods {
        if t <= o.window {
            e.advance_period();
        } else {
            e.skip_periods(1);
        }
        if t == h {
            for (i, l) in half.iter_mut().enumerate() {
                *l = e.running(i).last().map_or(f64::NAN, |r| r[0]);
            }
        }
        if t == o.window {
            for (i, l) in lambda1.iter_mut().enumerate() {
                *l = e.running(i).last().map_or(f64::NAN, |r| r[0]);
            }
        }
        for i in 0..n {
            if lifetime[i].is_some() || e.status(i).is_err() {
                continue;
            }
            let r = &mut recent[i];
            if r.len() > o.max_period {
                r.remove(0);
            }
            r.push(e.state(i));
            run[i] = if recurs(r, o.max_period, o.tol) {
                run[i] + 1
            } else {
                0
            };
            if run[i] >= SETTLE_RUN {
                lifetime[i] = Some(t + 1 - run[i]);
            }
        }
        if t >= o.window
            && lifetime
                .iter()
                .enumerate()
                .all(|(i, l)| l.is_some() || e.status(i).is_err())
        {
            break;
        }
    }
    Ok((0..n)
        .map(|i| Transient {
            x0: x0[i],
            lambda1: lambda1[i],
            lambda1_late: (lambda1[i] * o.window as f64 - half[i] * h as f64)
                / (o.window - h) as f64,
            lifetime: lifetime[i],
            diverged: e.status(i).is_err(),
        })
        .collect())
}

/// Whether a trajectory's separation grew exponentially over the window, not just linearly
/// (the shear of nearly conservative motion near the separatrix): λ1 over the window above
/// `lambda_min`, and over its second half above `lambda_min` plus ln(W/h)/((W − h)T), the most
/// a separation growing linearly from the start can give between periods h = ⌊W/2⌋ and W.
pub fn is_chaotic(t: &Transient, window: usize, period: f64, lambda_min: f64) -> bool {
    let h = window / 2;
    let linear = if h == 0 {
        0.0
    } else {
        (window as f64 / h as f64).ln() / ((window - h) as f64 * period)
    };
    t.lambda1 > lambda_min && t.lambda1_late > lambda_min + linear
}

/// The trajectories of the box, [`LANES`] at a time in parallel; `done` is called after each
/// batch with the number of trajectories it held (progress).
pub fn transient_trajectories(
    model: &Model,
    o: &TransientOptions,
    done: &(dyn Fn(usize) + Sync),
) -> Result<Vec<Transient>> {
    o.check()?;
    let x0 = o.initial_states();
    let parts: Vec<Result<Vec<Transient>>> = x0
        .par_chunks(LANES)
        .map(|xs| {
            let r = batch(model, xs, o);
            done(xs.len());
            r
        })
        .collect();
    let mut out = Vec::with_capacity(x0.len());
    for p in parts {
        out.extend(p?);
    }
    Ok(out)
}

/// P(t), t = 0 … max_periods, of the non-diverged trajectories.
pub fn survival(ts: &[Transient], max_periods: usize) -> Vec<f64> {
    let live: Vec<&Transient> = ts.iter().filter(|t| !t.diverged).collect();
    let n = live.len().max(1) as f64;
    (0..=max_periods)
        .map(|t| {
            live.iter()
                .filter(|x| x.lifetime.is_none_or(|l| l > t))
                .count() as f64
                / n
        })
        .collect()
}

/// The exponential tail of P(t): from the first t with P ≤ [`FIT_START_FRACTION`] to the last t
/// with at least [`MIN_ALIVE`] trajectories alive, least squares of ln P on t; or why there is
/// none (too few escapes, too few alive).
pub fn fit_escape(ts: &[Transient], max_periods: usize) -> std::result::Result<EscapeFit, String> {
    let p = survival(ts, max_periods);
    let n = ts.iter().filter(|t| !t.diverged).count();
    let alive = |t: usize| (p[t] * n as f64).round() as usize;
    let Some(from) = (0..=max_periods).find(|&t| p[t] <= FIT_START_FRACTION) else {
        return Err(format!(
            "P(t) stays above {FIT_START_FRACTION} up to {max_periods} periods: no escape to fit \
             (a chaotic attractor, or raise --max-periods)"
        ));
    };
    let Some(to) = (from..=max_periods).rev().find(|&t| alive(t) >= MIN_ALIVE) else {
        return Err(format!(
            "fewer than {MIN_ALIVE} trajectories alive when P(t) reaches {FIT_START_FRACTION}: \
             raise --grid"
        ));
    };
    let escapes = alive(from) - alive(to);
    if escapes < MIN_ESCAPES || to < from + 2 {
        return Err(format!(
            "{escapes} escapes on the log-linear part (periods {from}–{to}), need ≥ {MIN_ESCAPES}: \
             raise --grid or --max-periods"
        ));
    }
    let pts: Vec<(f64, f64)> = (from..=to).map(|t| (t as f64, p[t].ln())).collect();
    let m = pts.len() as f64;
    let (sx, sy) = pts.iter().fold((0.0, 0.0), |a, q| (a.0 + q.0, a.1 + q.1));
    let (mx, my) = (sx / m, sy / m);
    let (sxy, sxx) = pts.iter().fold((0.0, 0.0), |a, q| {
        (a.0 + (q.0 - mx) * (q.1 - my), a.1 + (q.0 - mx) * (q.0 - mx))
    });
    let kappa = -sxy / sxx;
    // censored exponential likelihood of the residual lifetimes after `from`
    let mut exposure = 0.0;
    for t in ts.iter().filter(|t| !t.diverged) {
        let end = t.lifetime.unwrap_or(usize::MAX);
        if end > from {
            exposure += (end.min(to) - from) as f64;
        }
    }
    Ok(EscapeFit {
        kappa,
        error: kappa / (escapes as f64).sqrt(),
        kappa_mle: escapes as f64 / exposure,
        from,
        to,
        escapes,
    })
}

/// The statistics of a box of trajectories; `period` is the section period T (λ1 is per unit
/// τ, κ per period).
pub fn transient_stats(ts: Vec<Transient>, o: &TransientOptions, period: f64) -> TransientStats {
    let survival_curve = survival(&ts, o.max_periods);
    let settled: Vec<f64> = ts
        .iter()
        .filter_map(|t| t.lifetime)
        .map(|l| l as f64)
        .collect();
    let mean_lifetime =
        (!settled.is_empty()).then(|| settled.iter().sum::<f64>() / settled.len() as f64);
    let on_saddle: Vec<f64> = ts
        .iter()
        .filter(|t| !t.diverged && t.lifetime.is_none_or(|l| l > o.window))
        .map(|t| t.lambda1)
        .filter(|l| l.is_finite())
        .collect();
    let saddle_lambda1 =
        (!on_saddle.is_empty()).then(|| on_saddle.iter().sum::<f64>() / on_saddle.len() as f64);
    let escape = fit_escape(&ts, o.max_periods);
    let dimension = match (&escape, saddle_lambda1) {
        (Ok(f), Some(l)) if l > 0.0 => Some(1.0 - f.kappa / (l * period)),
        _ => None,
    };
    TransientStats {
        survivors: ts
            .iter()
            .filter(|t| !t.diverged && t.lifetime.is_none())
            .count(),
        diverged: ts.iter().filter(|t| t.diverged).count(),
        survival: survival_curve,
        mean_lifetime,
        saddle_lambda1,
        escape,
        dimension,
        trajectories: ts,
    }
}

/// A histogram of the finite values in `xs` over `bins` equal bins between their extremes:
/// (the bin edges, the counts).
pub fn histogram(xs: &[f64], bins: usize) -> (Vec<f64>, Vec<usize>) {
    let v: Vec<f64> = xs.iter().copied().filter(|x| x.is_finite()).collect();
    let bins = bins.max(1);
    let (lo, hi) = v
        .iter()
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), &x| {
            (a.min(x), b.max(x))
        });
    if v.is_empty() {
        return (vec![], vec![]);
    }
    let w = ((hi - lo) / bins as f64).max(f64::MIN_POSITIVE);
    let mut counts = vec![0usize; bins];
    for x in &v {
        counts[(((x - lo) / w) as usize).min(bins - 1)] += 1;
    }
    ((0..=bins).map(|i| lo + i as f64 * w).collect(), counts)
}
