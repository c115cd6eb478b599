//! Chaos control that works where the user is: when a scheme is switched on from a preset that
//! has no `[control]` values for it, its main gain is chosen by a short scan from the live state
//! (docs/tui.md, "Chaos control").
//!
//! The scan is the engine's [`control_scan`] (the same runs as `pendulab control-scan`: λ1 by
//! two trajectories over the whole controlled state, the classification of the section points,
//! the RMS effort), run as a background [`Job`] one value at a time (its start states in
//! parallel) so that it reports its progress and stops soon when cancelled. Each value runs from two states of the live
//! attractor: the live state itself and the state [`SECOND_START_PERIODS`] uncontrolled periods
//! later, each for [`TRANSIENT`] periods of transient and [`MEASURED`] measured periods. A value
//! passes when both runs end on a periodic orbit of the same period with λ1 + its error bar
//! below 0 ([`passes`]); of the values that pass, the one with the smallest effort is chosen,
//! equal efforts (to 1e-3) going to the smaller gain ([`choose`]). Adaptive control without
//! bounds on μ gets μ0 ± [`ADAPTIVE_RANGE`]. The paper's values are one key away
//! ([`paper_values`]).

use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::mpsc::Sender;

use rayon::prelude::*;

use crate::analysis::control_scan::{control_scan, ScanRow};
use crate::control::{AdaptedParam, ControlSpec, Delay, SchemeKind};
use crate::error::{fmt_num, Result};
use crate::integrate::Trajectory;
use crate::model::Params;
use crate::preset::Preset;
use crate::tui::editor::fmt_value;
use crate::tui::job::{Event, Job, JobError, JobEvent, JobId, JobKind, Output, Report};
use crate::tui::keys::{bind, ch, hint, KeyTable};

/// Periods of transient of each scan run, from its start state with the control on.
pub const TRANSIENT: usize = 400;
/// Periods measured after the transient (λ1, classification, effort).
pub const MEASURED: usize = 300;
/// The second start state: this many uncontrolled periods after the live state.
pub const SECOND_START_PERIODS: usize = 64;

/// The gain a scheme is tuned by and the values tried, smallest effort first.
#[derive(Debug, Clone, PartialEq)]
pub struct Gain {
    /// The `[control]` key.
    pub key: &'static str,
    pub values: Vec<f64>,
}

/// `n` values `step`, 2 `step`, …, `n step`.
fn ladder(step: f64, n: usize) -> Vec<f64> {
    (1..=n)
        .map(|i| (i as f64 * step * 1e9).round() / 1e9)
        .collect()
}

/// The main gain of `scheme` and its scan: the constant torque T0 and the second torque's γ2
/// (the effort grows with them), Pyragas' K, the adaptation rate ζ (both signs, by size: the
/// restoring sign depends on the target) and the sliding surface slope λ. None for `none`.
pub fn main_gain(scheme: SchemeKind) -> Option<Gain> {
    let (key, values) = match scheme {
        SchemeKind::None => return None,
        SchemeKind::Torque => ("T0", ladder(0.05, 20)),
        SchemeKind::Periodic => ("gamma2", ladder(0.25, 16)),
        SchemeKind::Delayed => ("K", ladder(0.05, 16)),
        SchemeKind::Adaptive => (
            "zeta",
            ladder(0.02, 10).into_iter().flat_map(|z| [-z, z]).collect(),
        ),
        SchemeKind::Sliding => ("lambda", ladder(0.25, 12)),
    };
    Some(Gain { key, values })
}

/// Does a run end where control should take it: a periodic orbit whose λ1 is below 0 by more
/// than its error bar?
pub fn passes(row: &ScanRow) -> bool {
    row.period.is_some() && (row.lambda1 + row.lambda1_error) < 0.0
}

/// The gain chosen: its value, the period and λ1 of the run from the live state, the effort.
#[derive(Debug, Clone, PartialEq)]
pub struct Choice {
    pub value: f64,
    pub period: usize,
    pub lambda1: f64,
    pub rms_u: f64,
}

/// Of `values` (with `rows[i]` the runs of value i from each start state), the one whose runs
/// all pass with one period and whose largest effort is smallest, equal efforts (to 1e-3)
/// going to the smaller |gain|; None when no value passes.
pub fn choose(values: &[f64], rows: &[Vec<ScanRow>]) -> Option<Choice> {
    let candidates = values.iter().zip(rows).filter_map(|(&value, runs)| {
        let first = runs.first()?;
        let all = runs
            .iter()
            .all(|r| passes(r) && r.period == first.period && r.rms_u.is_finite());
        all.then(|| Choice {
            value,
            period: first.period.unwrap_or(0),
            lambda1: first.lambda1,
            rms_u: runs.iter().map(|r| r.rms_u).fold(0.0, f64::max),
        })
    });
    candidates.min_by(|a, b| {
        let key = |c: &Choice| ((c.rms_u / 1e-3).round(), c.value.abs());
        key(a)
            .partial_cmp(&key(b))
            .unwrap_or(std::cmp::Ordering::Equal)
    })
}

/// What a tuning scan runs: the scheme, its gain and the start presets (the live parameters,
/// state and time, the control on from the start).
#[derive(Debug, Clone)]
pub struct TuneSetup {
    pub scheme: SchemeKind,
    pub gain: Gain,
    /// The control scanned (and switched on with the chosen gain).
    pub spec: ControlSpec,
    /// What the tuning set besides the gain, for the message ("" when nothing).
    pub note: String,
    pub starts: Vec<Preset>,
}

/// How far adaptive control may move its parameter when the bounds are not set: ±25 % of its
/// value (unbounded, a level target can drive γ to several times its value or past zero).
pub const ADAPTIVE_RANGE: f64 = 0.25;

/// The scan of `spec`'s scheme at `params` from state `x` at time `tau` (with `preset`'s
/// section and steps per period).
pub fn setup(
    preset: &Preset,
    params: Params,
    spec: &ControlSpec,
    tau: f64,
    x: [f64; 2],
) -> Result<Option<TuneSetup>> {
    let Some(gain) = main_gain(spec.scheme) else {
        return Ok(None);
    };
    let mut spec = spec.clone();
    let mut note = String::new();
    if spec.scheme == SchemeKind::Adaptive && spec.mu_min.is_none() && spec.mu_max.is_none() {
        let (name, mu0) = match spec.parameter {
            AdaptedParam::Gamma => ("γ", params.gamma),
            AdaptedParam::C => ("c", params.c),
        };
        let (lo, hi) = (
            crate::tui::editor::tidy((1.0 - ADAPTIVE_RANGE) * mu0),
            crate::tui::editor::tidy((1.0 + ADAPTIVE_RANGE) * mu0),
        );
        spec.mu_min = Some(lo);
        spec.mu_max = Some(hi);
        note = format!(", {name} kept in [{}, {}]", fmt_value(lo), fmt_value(hi));
    }
    let mut base = preset.clone();
    base.params = params;
    base.run.transient = TRANSIENT;
    base.run.periods = MEASURED;
    base.run.tau0 = tau;
    base.x0 = x;
    base.control = spec.clone();
    base.control.start = tau;
    // the second start: further along the uncontrolled attractor, the drive in the same phase
    let mut traj = Trajectory::new(base.rk4()?, x);
    traj.skip_periods(SECOND_START_PERIODS)?;
    let mut second = base.clone();
    second.run.tau0 = traj.tau();
    second.x0 = traj.x;
    second.control.start = traj.tau();
    Ok(Some(TuneSetup {
        scheme: spec.scheme,
        gain,
        spec,
        note,
        starts: vec![base, second],
    }))
}

/// Run the scan of `setup` value by value (the start states in parallel), calling
/// `progress(done, total)` (runs) after each; None when `cancel` was raised.
pub fn run_scan(
    setup: &TuneSetup,
    cancel: &AtomicBool,
    mut progress: impl FnMut(usize, usize),
) -> Result<Option<Vec<Vec<ScanRow>>>> {
    let values = &setup.gain.values;
    let total = values.len() * setup.starts.len();
    let mut rows: Vec<Vec<ScanRow>> = Vec::with_capacity(values.len());
    let mut done = 0;
    // one value at a time, its start states in parallel: a cancelled scan ends within one run
    for &value in values {
        if cancel.load(Ordering::Relaxed) {
            return Ok(None);
        }
        let runs = setup
            .starts
            .par_iter()
            .map(|start| control_scan(start, setup.scheme, setup.gain.key, &[value]))
            .collect::<Result<Vec<_>>>()?;
        rows.push(runs.into_iter().flatten().collect());
        done += setup.starts.len();
        progress(done, total);
    }
    Ok(Some(rows))
}

/// The paper's values for `scheme` set into `spec` where the paper gives them (§9: T0 = 0.8;
/// §10: K = 0.02, τd = 8π), else those of the bundled preset `control-<scheme>`; with the
/// message that says which.
pub fn paper_values(spec: &ControlSpec) -> Result<(ControlSpec, String)> {
    let mut out = spec.clone();
    let text = match spec.scheme {
        SchemeKind::None => {
            return Ok((out, "no control scheme selected: press 2–6 first".into()));
        }
        SchemeKind::Torque => {
            out.t0 = 0.8;
            "paper's values (§9, P-8T): T0 = 0.8".to_string()
        }
        SchemeKind::Delayed => {
            out.k = 0.02;
            out.tau_d = Delay::Time(8.0 * std::f64::consts::PI);
            "paper's values (§10, P-4T): K = 0.02, tau_d = 8π".to_string()
        }
        scheme => {
            let name = format!("control-{}", scheme.name());
            let bundled = Preset::bundled(&name)?.control;
            let mut set = Vec::new();
            for (key, value) in bundled.entries() {
                if key == "scheme" || key == "start" {
                    continue;
                }
                out.set(key, &value)?;
                set.push(format!("{key} = {value}"));
            }
            format!(
                "the paper gives no single value for {}: values of the bundled preset {name}: {}",
                scheme.name(),
                set.join(", ")
            )
        }
    };
    Ok((out, text))
}

/// The tuning keys of the dashboard.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum TuneAction {
    /// Scan the selected scheme's main gain again from the current state.
    Retune,
    /// The paper's values for the selected scheme.
    Paper,
}

/// The dashboard's chaos-control tuning keys (after the dashboard's own table).
pub const KEYS: KeyTable<TuneAction> = KeyTable {
    title: "chaos control tuning",
    bindings: &[
        bind(
            &[ch('T')],
            "tune the selected scheme's main gain to the current state (a short scan)",
            TuneAction::Retune,
            hint(16, "tune"),
        ),
        bind(
            &[ch('P')],
            "the paper's values for the selected scheme (else its bundled preset's)",
            TuneAction::Paper,
            None,
        ),
    ],
};

/// A scan in progress.
#[derive(Debug)]
struct Running {
    job: Job,
    scheme: SchemeKind,
    gain: Gain,
    /// The control to switch on with the chosen gain.
    spec: ControlSpec,
    note: String,
    done: usize,
    total: usize,
}

/// What a tuning job's message means for the dashboard.
#[derive(Debug, Clone, PartialEq)]
pub enum TuneEvent {
    /// More runs are done (the gauge moved).
    Progress,
    /// The gain was chosen: the control to switch on and the message saying what was chosen.
    Tuned(Box<ControlSpec>, String),
    /// No value passed, or the scan failed: why.
    Failed(String),
}

/// The tuning scan of the dashboard (at most one at a time).
#[derive(Debug, Default)]
pub struct Tuning {
    running: Option<Running>,
}

impl Tuning {
    /// Start the scan of `setup`, replacing any scan running.
    pub fn start(&mut self, setup: TuneSetup, events: &Sender<Event>) -> std::io::Result<()> {
        self.cancel();
        let total = setup.gain.values.len() * setup.starts.len();
        let (scheme, gain) = (setup.scheme, setup.gain.clone());
        let (spec, note) = (setup.spec.clone(), setup.note.clone());
        let job = Job::spawn(JobKind::Tune, events, move |ctx| {
            let reported = |done, total| {
                ctx.report(Report::Tuning { done, total });
            };
            match run_scan(&setup, ctx.cancel_flag(), reported) {
                Ok(Some(rows)) => Ok(Output::ControlScan(rows)),
                Ok(None) => Err("cancelled".into()),
                Err(e) => Err(e.to_string()),
            }
        })?;
        self.running = Some(Running {
            job,
            scheme,
            gain,
            spec,
            note,
            done: 0,
            total,
        });
        Ok(())
    }

    /// Stop the running scan; true if one was running.
    pub fn cancel(&mut self) -> bool {
        self.running.take().is_some()
    }

    /// Is a scan running?
    pub fn is_running(&self) -> bool {
        self.running.is_some()
    }

    /// The scheme being tuned.
    pub fn scheme(&self) -> Option<SchemeKind> {
        self.running.as_ref().map(|r| r.scheme)
    }

    /// Take in a message of job `id`; None when it is not the running scan's.
    pub fn on_event(&mut self, id: JobId, event: JobEvent) -> Option<TuneEvent> {
        let running = self.running.as_mut().filter(|r| r.job.id() == id)?;
        match event {
            JobEvent::Progress(Report::Tuning { done, total }) => {
                running.done = done;
                running.total = total;
                Some(TuneEvent::Progress)
            }
            JobEvent::Progress(_) => None,
            JobEvent::Done(result) => {
                let r = self.running.take()?;
                Some(match result {
                    Ok(Output::ControlScan(rows)) => finish(&r, &rows),
                    Ok(_) => TuneEvent::Failed("the tuning scan returned nothing".into()),
                    Err(JobError::Failed(e) | JobError::Panicked(e)) => {
                        TuneEvent::Failed(format!("tuning {} failed: {e}", r.scheme.name()))
                    }
                })
            }
        }
    }

    /// The message line while a scan runs: what is scanned and a gauge of the runs done.
    pub fn gauge(&self, ascii: bool) -> Option<String> {
        let r = self.running.as_ref()?;
        Some(gauge_text(r.scheme, &r.gain, r.done, r.total, ascii))
    }
}

/// "tuning delayed: K from 0.05 to 0.8 from the current state ▕███░░░░░░░▏ 30 %".
pub fn gauge_text(
    scheme: SchemeKind,
    gain: &Gain,
    done: usize,
    total: usize,
    ascii: bool,
) -> String {
    const WIDTH: usize = 10;
    let fraction = if total == 0 {
        0.0
    } else {
        done as f64 / total as f64
    };
    let full = ((fraction * WIDTH as f64).round() as usize).min(WIDTH);
    let (on, off, l, r) = if ascii {
        ("#", "-", "[", "]")
    } else {
        ("█", "░", "▕", "▏")
    };
    format!(
        "tuning {}: {} {} from the current state {l}{}{}{r} {:.0} % (changing a parameter cancels)",
        scheme.name(),
        gain.key,
        range_text(&gain.values),
        on.repeat(full),
        off.repeat(WIDTH - full),
        100.0 * fraction
    )
}

/// "from 0.05 to 0.8", or "±0.02 to ±0.2" when both signs are tried.
fn range_text(values: &[f64]) -> String {
    let (lo, hi) = values
        .iter()
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), v| {
            (lo.min(*v), hi.max(*v))
        });
    if lo < 0.0 && hi > 0.0 {
        let (small, big) = values.iter().fold((f64::INFINITY, 0.0_f64), |(s, b), v| {
            (s.min(v.abs()), b.max(v.abs()))
        });
        format!("±{} to ±{}", fmt_value(small), fmt_value(big))
    } else {
        format!("from {} to {}", fmt_value(lo), fmt_value(hi))
    }
}

/// The outcome of a finished scan.
fn finish(r: &Running, rows: &[Vec<ScanRow>]) -> TuneEvent {
    let values = &r.gain.values;
    match choose(values, rows) {
        Some(c) => {
            let mut spec = r.spec.clone();
            let set = spec.set(r.gain.key, &format!("{}", c.value));
            if let Err(e) = set {
                return TuneEvent::Failed(e.to_string());
            }
            let passed = values
                .iter()
                .zip(rows)
                .filter(|(_, runs)| runs.iter().all(passes))
                .count();
            TuneEvent::Tuned(
                Box::new(spec),
                format!(
                    "tuned {} = {}{} → period-{}, λ1 = {}, rms |u| = {} ({} of {} values lock from 2 states) · T re-tunes, P paper's values",
                    r.gain.key,
                    fmt_value(c.value),
                    r.note,
                    c.period,
                    fmt_lambda(c.lambda1),
                    fmt_num((c.rms_u * 1e4).round() / 1e4),
                    passed,
                    values.len(),
                ),
            )
        }
        None => TuneEvent::Failed(format!(
            "tuning {}: no {} from {} to {} gives a periodic orbit with λ1 < 0 from the current state; control stays as it was (P: paper's values)",
            r.scheme.name(),
            r.gain.key,
            fmt_value(values.first().copied().unwrap_or(f64::NAN)),
            fmt_value(values.last().copied().unwrap_or(f64::NAN)),
        )),
    }
}

/// λ1 with a true minus sign and 2 significant decimals past the leading zeros.
fn fmt_lambda(l: f64) -> String {
    let s = if l.abs() >= 0.01 {
        format!("{:.2}", l.abs())
    } else {
        format!("{:.1e}", l.abs())
    };
    if l < 0.0 {
        format!("−{s}")
    } else {
        s
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn row(value: f64, period: Option<usize>, lambda1: f64, rms_u: f64) -> ScanRow {
        ScanRow {
            value,
            classification: period.map_or("chaotic".into(), |p| format!("period-{p}")),
            period,
            lambda1,
            lambda1_error: 0.002,
            rms_u,
            max_u: rms_u,
            mu: None,
        }
    }

    #[test]
    fn a_chaotic_gain_is_never_chosen() {
        let values = [0.05, 0.1, 0.2];
        // the cheapest value is chaotic, the next periodic from one start only
        let rows = vec![
            vec![row(0.05, None, 0.2, 0.05), row(0.05, None, 0.2, 0.05)],
            vec![row(0.1, Some(8), -0.03, 0.1), row(0.1, None, 0.1, 0.1)],
            vec![row(0.2, Some(2), -0.1, 0.2), row(0.2, Some(2), -0.1, 0.2)],
        ];
        let c = choose(&values, &rows).unwrap();
        assert_eq!(c.value, 0.2);
        assert_eq!(c.period, 2);
        // λ1 within its error bar of 0 does not pass
        assert!(!passes(&row(0.3, Some(1), -0.001, 0.0)));
        // nothing passes: no choice
        assert!(choose(&values[..1], &rows[..1]).is_none());
    }

    #[test]
    fn equal_efforts_go_to_the_smaller_gain() {
        let values = [-0.14, 0.1, 0.3];
        let rows = vec![
            vec![row(-0.14, Some(1), -0.2, 6e-12)],
            vec![row(0.1, Some(1), -0.2, 7e-12)],
            vec![row(0.3, Some(2), -0.05, 0.6)],
        ];
        assert_eq!(choose(&values, &rows).unwrap().value, 0.1);
    }

    #[test]
    fn every_scheme_but_none_has_a_gain() {
        for s in SchemeKind::ALL {
            let g = main_gain(s);
            assert_eq!(g.is_none(), s == SchemeKind::None);
            if let Some(g) = g {
                assert!(s.keys().contains(&g.key), "{:?} {}", s, g.key);
                assert!(g.values.iter().all(|v| v.is_finite() && *v != 0.0));
            }
        }
    }
}
