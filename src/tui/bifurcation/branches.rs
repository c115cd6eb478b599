//! The bifurcation view's continuation overlay (`c`): the periodic branches across the swept
//! range, computed by harmonic balance and pseudo-arclength continuation
//! ([`crate::periodic::skeleton`]) from the periodic column nearest the cursor, drawn over the
//! simulated columns — stable parts as solid lines, unstable parts dotted, the fold and
//! period-doubling points marked on the axis and listed with their values. Those points are
//! where the two-parameter fold and period-doubling curves (`orbit --continue-pd`) cross the
//! swept line. Run as a [`Job`]; a new sweep or leaving the view drops it.

use std::f64::consts::TAU;
use std::sync::mpsc::Sender;

use crate::analysis::Attractor;
use crate::integrate::Section;
use crate::model::Params;
use crate::periodic::continuation::{with_param, EventKind};
use crate::periodic::ihb::{common_period_multiple, HbOrbit};
use crate::periodic::ihb_overlay;
use crate::periodic::skeleton::{section_points, skeleton, Skeleton};
use crate::tui::job::{Event, Job, JobError, JobEvent, JobId, JobKind, Output};

/// The largest orbit period the overlay follows the doublings to (in common drive periods).
pub const MAX_SUBHARMONIC: usize = 8;

/// One branch point as drawn: the parameter, the orbit's section points, its stability.
#[derive(Debug, Clone, PartialEq)]
pub struct DrawnPoint {
    pub value: f64,
    pub section: Vec<[f64; 2]>,
    pub stable: bool,
}

/// One branch as drawn.
#[derive(Debug, Clone, PartialEq)]
pub struct DrawnBranch {
    /// Its period in section periods.
    pub period: usize,
    pub points: Vec<DrawnPoint>,
}

/// A located special point: its kind, the period of the orbit it lies on, its value.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Mark {
    pub kind: EventKind,
    pub period: usize,
    pub value: f64,
}

/// The overlay's branches and marks.
#[derive(Debug, Clone, PartialEq)]
pub struct Branches {
    /// The value and period of the column the continuation started from.
    pub seed: (f64, usize),
    pub branches: Vec<DrawnBranch>,
    pub marks: Vec<Mark>,
    /// What could not be followed.
    pub notes: Vec<String>,
}

impl Branches {
    /// The skeleton in section coordinates: each orbit at the section times τ0 + k·Ts, Ts of
    /// its own parameters (it varies along a sweep of η or η_s).
    pub fn from_skeleton(s: &Skeleton, seed: (f64, usize), tau0: f64, section: Section) -> Self {
        let ts = |o: &HbOrbit| TAU / section.omega(&o.params);
        let period = |o: &HbOrbit| (o.period / ts(o)).round().max(1.0) as usize;
        let branches = s
            .branches
            .iter()
            .filter_map(|b| {
                let first = b.points.first()?;
                Some(DrawnBranch {
                    period: period(&first.orbit),
                    points: b
                        .points
                        .iter()
                        .map(|p| DrawnPoint {
                            value: p.param,
                            section: section_points(&p.orbit, tau0, ts(&p.orbit)),
                            stable: p.floquet.stability.is_stable(),
                        })
                        .collect(),
                })
            })
            .collect();
        let marks = s
            .events()
            .into_iter()
            .map(|e| Mark {
                kind: e.kind,
                period: period(&e.orbit),
                value: e.param,
            })
            .collect();
        Branches {
            seed,
            branches,
            marks,
            notes: s.notes.clone(),
        }
    }
}

impl Branches {
    /// "period-1 from γ = 1.9: period doubling γ = 1.93121 (1→2), 2.00117 (2→4) · 1 note".
    pub fn summary(&self, param: &str) -> String {
        let sym = crate::analysis::bifurcation::paper_symbol(param);
        let mut parts = Vec::new();
        for kind in [
            EventKind::PeriodDoubling,
            EventKind::Fold,
            EventKind::NeimarkSacker,
        ] {
            let at: Vec<String> = self
                .marks
                .iter()
                .filter(|m| m.kind == kind)
                .map(|m| match kind {
                    EventKind::PeriodDoubling => {
                        format!("{:.6} ({}→{})", m.value, m.period, 2 * m.period)
                    }
                    _ => format!("{:.6} (period-{})", m.value, m.period),
                })
                .collect();
            if !at.is_empty() {
                parts.push(format!("{} {sym} = {}", kind.label(), at.join(", ")));
            }
        }
        if parts.is_empty() {
            parts.push("no fold or period doubling in the range".into());
        }
        let notes = match self.notes.len() {
            0 => String::new(),
            1 => " · 1 branch not followed".into(),
            n => format!(" · {n} branches not followed"),
        };
        format!(
            "branches from period-{} at {sym} = {}: {}{notes}",
            self.seed.1,
            crate::tui::editor::fmt_value(self.seed.0),
            parts.join(" · ")
        )
    }
}

/// The overlay's state.
#[derive(Debug, Default)]
pub enum BranchState {
    #[default]
    Off,
    Computing {
        job: Job,
        seed: (f64, usize),
    },
    Shown(Branches),
    Failed(String),
}

/// What the continuation starts from: the swept parameter, the column's value and period, the
/// parameters and start state of the sweep, its section and the range.
#[derive(Debug, Clone)]
pub struct BranchRequest {
    pub param: &'static str,
    pub value: f64,
    pub period: usize,
    pub params: Params,
    pub x0: [f64; 2],
    pub tau0: f64,
    pub section: Section,
    pub range: (f64, f64),
}

/// The column to start from: the periodic one nearest `cursor` (its index and period).
pub fn seed_column(
    attractors: &[Option<Option<Attractor>>],
    cursor: usize,
) -> Option<(usize, usize)> {
    let period = |i: usize| match attractors.get(i)? {
        Some(Some(Attractor::Periodic { period, .. })) => Some(*period),
        _ => None,
    };
    (0..attractors.len())
        .flat_map(|d| [cursor.checked_sub(d), cursor.checked_add(d)])
        .flatten()
        .find_map(|i| period(i).map(|p| (i, p)))
}

/// The harmonic-balance subharmonic order of an orbit of `period` section periods: its period
/// in common drive periods, when it is a whole number of them.
pub fn subharmonic_order(
    params: &Params,
    period: usize,
    section: Section,
) -> Result<usize, String> {
    let k = common_period_multiple(params).map_err(|e| e.to_string())?;
    let q = period as f64 * params.eta / (k as f64 * section.omega(params));
    if q >= 1.0 && (q - q.round()).abs() < 1e-9 * q {
        Ok(q.round() as usize)
    } else {
        Err(format!(
            "a period-{period} orbit on this section is not a whole number of the drive's \
             common period: harmonic balance cannot represent it"
        ))
    }
}

/// Start the continuation of `req` as a job reporting to `events`.
pub fn spawn(req: BranchRequest, events: &Sender<Event>) -> std::io::Result<Job> {
    Job::spawn(JobKind::Branches, events, move |job| {
        let params = with_param(&req.params, req.param, req.value).map_err(|e| e.to_string())?;
        let q = subharmonic_order(&params, req.period, req.section)?;
        let start = ihb_overlay(&params, req.x0, q, 0, 2).map_err(|e| {
            format!(
                "no period-{} orbit by harmonic balance at {} = {}: {e}",
                req.period, req.param, req.value
            )
        })?;
        let s = skeleton(
            &start.orbit,
            req.param,
            req.range,
            MAX_SUBHARMONIC.max(q),
            Some(job.cancel_flag()),
        )
        .map_err(|e| e.to_string())?;
        Ok(Output::Skeleton(Box::new(s)))
    })
}

impl BranchState {
    /// The job's id while it runs.
    pub fn job_id(&self) -> Option<JobId> {
        match self {
            BranchState::Computing { job, .. } => Some(job.id()),
            _ => None,
        }
    }

    /// Take in the job's end; false for a job no longer wanted.
    pub fn finished(&mut self, id: JobId, event: JobEvent, tau0: f64, section: Section) -> bool {
        let JobEvent::Done(result) = event else {
            return false;
        };
        let BranchState::Computing { job, seed } = self else {
            return false;
        };
        if job.id() != id {
            return false;
        }
        let seed = *seed;
        *self = match result {
            Ok(Output::Skeleton(s)) => {
                BranchState::Shown(Branches::from_skeleton(&s, seed, tau0, section))
            }
            Ok(_) => BranchState::Failed("the continuation stopped without a result".into()),
            Err(JobError::Failed(e)) => BranchState::Failed(e),
            Err(JobError::Panicked(m)) => {
                BranchState::Failed(format!("the continuation panicked: {m}"))
            }
        };
        true
    }
}
