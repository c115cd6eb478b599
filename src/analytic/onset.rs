//! The onset of chaos by simulation, to compare with the Melnikov threshold (paper §5, Figure 3;
//! docs/model.md §4): for each η, a scan of γ upwards; at each γ the largest Lyapunov exponent λ1 by
//! Benettin's method on RK4 (`analysis::lyapunov_spectrum`) from a few initial conditions near
//! the separatrix; the onset is the smallest scanned γ at which some λ1 is clearly positive
//! (a chaotic attractor or a long chaotic transient, both evidence of transverse intersection).

use rayon::prelude::*;
use serde::Serialize;

use crate::analysis::lyapunov_spectrum;
use crate::analysis::transient::{is_chaotic, transient_trajectories, TransientOptions};
use crate::error::{Error, Result};
use crate::integrate::{Rk4, Section};
use crate::model::{Model, Params};

/// How the γ scan is run.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct OnsetOptions {
    /// The γ values scanned (ascending).
    pub gammas: Vec<f64>,
    /// Initial states (β, v) tried at every (η, γ); λ1 is the largest over them.
    pub initial_states: Vec<[f64; 2]>,
    pub steps_per_period: usize,
    /// Drive periods discarded, then averaged.
    pub transient: usize,
    pub periods: usize,
    /// λ1 must exceed this and three times its error bar to count as chaos.
    pub lambda_min: f64,
}

/// The scan at one η.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct OnsetScan {
    pub eta: f64,
    pub gammas: Vec<f64>,
    /// Largest λ1 over the initial states at each γ (natural log per unit τ).
    pub lambda1: Vec<f64>,
    /// Its error bar.
    pub error: Vec<f64>,
    /// The smallest scanned γ with λ1 > max(lambda_min, 3 error); None if none up to the last γ.
    pub onset: Option<f64>,
}

/// λ1 (largest over the initial states) and its error bar at one (η, γ).
fn largest_exponent(params: &Params, opts: &OnsetOptions) -> Result<(f64, f64)> {
    let model = Model::new(*params)?;
    let mut best = (f64::NEG_INFINITY, 0.0);
    for &x0 in &opts.initial_states {
        let rk = Rk4::new(model, Section::Eta, opts.steps_per_period, 0.0);
        let (est, _) = lyapunov_spectrum(rk, x0, opts.transient, opts.periods)?;
        if est.exponents[0] > best.0 {
            best = (est.exponents[0], est.error[0]);
        }
    }
    Ok(best)
}

/// Scan γ at every η (rayon over all (η, γ) pairs); `params` gives everything else (d = 0).
pub fn chaos_onset(params: &Params, etas: &[f64], opts: &OnsetOptions) -> Result<Vec<OnsetScan>> {
    chaos_onset_with_progress(params, etas, opts, &|| {})
}

/// [`chaos_onset`], calling `done` after each (η, γ) (progress).
pub fn chaos_onset_with_progress(
    params: &Params,
    etas: &[f64],
    opts: &OnsetOptions,
    done: &(dyn Fn() + Sync),
) -> Result<Vec<OnsetScan>> {
    if opts.gammas.is_empty() || opts.initial_states.is_empty() || opts.periods == 0 {
        return Err(Error::Input(
            "the onset scan needs at least one γ, one initial state and one period".into(),
        ));
    }
    let jobs: Vec<(usize, usize)> = (0..etas.len())
        .flat_map(|i| (0..opts.gammas.len()).map(move |j| (i, j)))
        .collect();
    let results: Vec<Result<(f64, f64)>> = jobs
        .par_iter()
        .map(|&(i, j)| {
            let p = Params {
                eta: etas[i],
                eta_s: etas[i],
                gamma: opts.gammas[j],
                ..*params
            };
            let r = largest_exponent(&p, opts);
            done();
            r
        })
        .collect();
    let mut scans: Vec<OnsetScan> = etas
        .iter()
        .map(|&eta| OnsetScan {
            eta,
            gammas: opts.gammas.clone(),
            lambda1: vec![f64::NAN; opts.gammas.len()],
            error: vec![f64::NAN; opts.gammas.len()],
            onset: None,
        })
        .collect();
    for (&(i, j), r) in jobs.iter().zip(results) {
        let (l, e) = r?;
        scans[i].lambda1[j] = l;
        scans[i].error[j] = e;
    }
    for s in &mut scans {
        s.onset = s
            .gammas
            .iter()
            .zip(s.lambda1.iter().zip(&s.error))
            .find(|(_, (&l, &e))| l > opts.lambda_min.max(3.0 * e))
            .map(|(&g, _)| g);
    }
    Ok(scans)
}

/// Initial states for the scan around an orbit's middle (τ = 0) point (β_m, v_m): just inside
/// and just outside the separatrix, (β_m, 0.9 v_m) and (β_m, 1.1 v_m), and a state at rest
/// 0.05 from the saddle, where transverse intersections show first.
pub fn separatrix_initial_states(orbit: &super::melnikov::Orbit) -> Vec<[f64; 2]> {
    let k = ((0.0 - orbit.tau0) / orbit.dtau).round() as usize;
    let k = k.min(orbit.v.len() - 1);
    let (bm, vm) = (orbit.beta[k], orbit.v[k]);
    vec![
        [bm, 0.9 * vm],
        [bm, 1.1 * vm],
        [orbit.from + 0.05 * orbit.direction, 0.0],
    ]
}

/// How the transient-chaos scan is run: at every (η, γ) a box of initial conditions around the
/// separatrix is followed for `window` periods in the SIMD lanes and its largest finite-time
/// λ1 taken (docs/analytic.md, "Transient chaos").
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct TransientOnsetOptions {
    pub gammas: Vec<f64>,
    /// The box (and its extra states) at every (η, γ); window = max_periods.
    pub transient: TransientOptions,
    /// The largest finite-time λ1 must exceed this to count as chaos (transient or not).
    pub lambda_min: f64,
}

/// The transient-chaos scan at one η.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct TransientOnsetScan {
    pub eta: f64,
    pub gammas: Vec<f64>,
    /// Largest finite-time λ1 over the box at each γ (per unit τ).
    pub lambda1: Vec<f64>,
    /// Trajectories of the box whose separation grew exponentially at each γ ([`is_chaotic`]).
    pub chaotic: Vec<usize>,
    /// The smallest scanned γ with a trajectory that [`is_chaotic`]: the onset of
    /// (transient) chaos. None if none up to the last γ.
    pub onset: Option<f64>,
}

/// The box around an orbit's middle point (β_m, v_m) the transient scan starts from: β within
/// ±1 of β_m, v from 0.5 v_m to 1.5 v_m on a `grid` × `grid` lattice, plus the attractor
/// scan's [`separatrix_initial_states`] (so that a chaotic attractor reached from them counts
/// here too).
pub fn separatrix_box(
    orbit: &super::melnikov::Orbit,
    grid: usize,
    steps_per_period: usize,
    window: usize,
) -> TransientOptions {
    let extra = separatrix_initial_states(orbit);
    let [bm, v] = extra[0];
    let vm = v / 0.9;
    let (v0, v1) = if vm >= 0.0 {
        (0.5 * vm, 1.5 * vm)
    } else {
        (1.5 * vm, 0.5 * vm)
    };
    TransientOptions {
        beta: (bm - 1.0, bm + 1.0),
        v: (v0, v1),
        grid,
        extra,
        section: Section::Eta,
        steps_per_period,
        tau0: 0.0,
        window,
        max_periods: window,
        tol: 1e-6,
        max_period: 1,
    }
}

/// Scan γ at every η for (transient) chaos from the box (rayon over all (η, γ) pairs, each
/// box on the SIMD ensemble); `done` is called after each pair.
pub fn transient_onset(
    params: &Params,
    etas: &[f64],
    opts: &TransientOnsetOptions,
    done: &(dyn Fn() + Sync),
) -> Result<Vec<TransientOnsetScan>> {
    opts.transient.check()?;
    let jobs: Vec<(usize, usize)> = (0..etas.len())
        .flat_map(|i| (0..opts.gammas.len()).map(move |j| (i, j)))
        .collect();
    let results: Vec<Result<(f64, usize)>> = jobs
        .par_iter()
        .map(|&(i, j)| {
            let p = Params {
                eta: etas[i],
                eta_s: etas[i],
                gamma: opts.gammas[j],
                ..*params
            };
            let r = Model::new(p).and_then(|m| {
                let ts = transient_trajectories(&m, &opts.transient, &|_| {})?;
                let l = ts.iter().map(|t| t.lambda1).fold(f64::NAN, f64::max);
                let period = std::f64::consts::TAU / etas[i];
                let w = opts.transient.window;
                let n = ts
                    .iter()
                    .filter(|t| is_chaotic(t, w, period, opts.lambda_min))
                    .count();
                Ok((l, n))
            });
            done();
            r
        })
        .collect();
    let mut scans: Vec<TransientOnsetScan> = etas
        .iter()
        .map(|&eta| TransientOnsetScan {
            eta,
            gammas: opts.gammas.clone(),
            lambda1: vec![f64::NAN; opts.gammas.len()],
            chaotic: vec![0; opts.gammas.len()],
            onset: None,
        })
        .collect();
    for (&(i, j), r) in jobs.iter().zip(results) {
        let (l, n) = r?;
        scans[i].lambda1[j] = l;
        scans[i].chaotic[j] = n;
    }
    for s in &mut scans {
        s.onset = s
            .gammas
            .iter()
            .zip(&s.chaotic)
            .find(|(_, &n)| n > 0)
            .map(|(&g, _)| g);
    }
    Ok(scans)
}
