//! The periodic branches across a parameter range, as AUTO draws them over a brute-force
//! bifurcation diagram (docs/model.md §4, docs/periodic.md): a period-q orbit continued both
//! ways to the ends of the range by pseudo-arclength ([`continue_branch`]), and at every period
//! doubling on a branch the period-2q branch switched onto ([`switch_period_doubling`]) and
//! continued towards the end it opens to, up to a largest period. The stable parts are the
//! attractors a simulation finds; the unstable parts, the folds and the doublings are what a
//! simulation cannot show. The fold and period-doubling points are where the two-parameter
//! curves of [`crate::periodic::bifurcation_curve`] cross this line of parameters.

use std::collections::VecDeque;
use std::sync::atomic::{AtomicBool, Ordering};

use crate::error::{Error, Result};
use crate::model::wrap_angle;
use crate::periodic::continuation::{
    continue_branch, switch_period_doubling, BifurcationEvent, Branch, ContinuationConfig,
    EventKind,
};
use crate::periodic::ihb::HbOrbit;

/// The branches found from one start orbit.
#[derive(Debug, Clone)]
pub struct Skeleton {
    /// The parameter continued.
    pub param: String,
    /// Each branch traced, the start orbit's two halves first.
    pub branches: Vec<Branch>,
    /// What could not be followed (a branch that did not continue, a switch that failed),
    /// one line each.
    pub notes: Vec<String>,
}

impl Skeleton {
    /// Every located event of every branch, in order of the parameter; a doubling found on
    /// both halves of a branch (at the start value) is listed once.
    pub fn events(&self) -> Vec<&BifurcationEvent> {
        let mut all: Vec<&BifurcationEvent> =
            self.branches.iter().flat_map(|b| b.events.iter()).collect();
        all.sort_by(|a, b| a.param.total_cmp(&b.param));
        all.dedup_by(|a, b| {
            a.kind == b.kind
                && a.orbit.config.subharmonic == b.orbit.config.subharmonic
                && (a.param - b.param).abs() <= 1e-9 * a.param.abs().max(1.0)
        });
        all
    }
}

/// The section points of `orbit`: its state at τ0 + k·Ts for k = 0 … (period/Ts) − 1, β
/// wrapped to (−π, π]. `ts` must divide the orbit's period (it does for an orbit of a whole
/// number of section periods).
pub fn section_points(orbit: &HbOrbit, tau0: f64, ts: f64) -> Vec<[f64; 2]> {
    let m = (orbit.period / ts).round().max(1.0) as usize;
    (0..m)
        .map(|k| {
            let [b, v] = orbit.state(tau0 + k as f64 * ts);
            [wrap_angle(b), v]
        })
        .collect()
}

/// The period-2q orbit that branches off at the doubling `ev` of a branch over [lo, hi]
/// ([`switch_period_doubling`], tried at 0.1 % and 1 % of the range on either side), its
/// parameter value, and the end of the range it opens towards (where it is continued).
pub fn switch_towards_end(
    ev: &BifurcationEvent,
    param: &str,
    (lo, hi): (f64, f64),
) -> Result<(HbOrbit, f64, f64)> {
    let span = hi - lo;
    let offsets = [1e-3 * span, -1e-3 * span, 1e-2 * span, -1e-2 * span];
    let doubled = switch_period_doubling(ev, param, &offsets)?;
    let v2 = doubled.params.get(param).unwrap_or(ev.param);
    let end = if v2 > ev.param { hi } else { lo };
    Ok((doubled, v2, end))
}

/// Continue `start` (a converged orbit) in `param` over [lo, hi] and switch onto the doubled
/// branch at every period doubling, while the doubled period stays at most `max_subharmonic`
/// (in common drive periods). `cancel` stops the work between branches (the result is then an
/// error).
pub fn skeleton(
    start: &HbOrbit,
    param: &str,
    (lo, hi): (f64, f64),
    max_subharmonic: usize,
    cancel: Option<&AtomicBool>,
) -> Result<Skeleton> {
    let here = start
        .params
        .get(param)
        .ok_or_else(|| Error::Input(format!("unknown parameter '{param}'")))?;
    if lo >= hi || lo.is_nan() || hi.is_nan() || !(lo..=hi).contains(&here) {
        return Err(Error::Input(format!(
            "{param} = {here} must lie in a range lo < hi, got [{lo}, {hi}]"
        )));
    }
    let mut todo: VecDeque<(HbOrbit, f64, f64)> = [hi, lo]
        .into_iter()
        .filter(|&end| end != here)
        .map(|end| (start.clone(), here, end))
        .collect();
    let mut out = Skeleton {
        param: param.into(),
        branches: Vec::new(),
        notes: Vec::new(),
    };
    while let Some((orbit, from, to)) = todo.pop_front() {
        if cancel.is_some_and(|c| c.load(Ordering::Relaxed)) {
            return Err(Error::Input("the continuation was cancelled".into()));
        }
        let q = orbit.config.subharmonic;
        let branch = match continue_branch(&orbit, &ContinuationConfig::new(param, from, to)) {
            Ok(b) => b,
            Err(e) => {
                out.notes.push(format!(
                    "the period-{q} branch from {param} = {from:.6} could not be continued: {e}"
                ));
                continue;
            }
        };
        for ev in &branch.events {
            if ev.kind != EventKind::PeriodDoubling || 2 * q > max_subharmonic {
                continue;
            }
            match switch_towards_end(ev, param, (lo, hi)) {
                Ok((doubled, v2, end)) => {
                    if v2 != end {
                        todo.push_back((doubled, v2, end));
                    }
                }
                Err(e) => out.notes.push(format!(
                    "no switch onto the period-{} branch at {param} = {:.6}: {e}",
                    2 * q,
                    ev.param
                )),
            }
        }
        out.branches.push(branch);
    }
    Ok(out)
}
