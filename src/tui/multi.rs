//! Many trajectories side by side: up to [`MAX_TRAJECTORIES`] initial conditions with the same
//! parameters, advanced together in the lanes of one SIMD ensemble (`integrate::ensemble`, one
//! period of every lane at once). Each trajectory has a shadow lane `D0` away for its λ1 by
//! two nearby trajectories (Wolf's method, as `analysis::TwoTrajectory`): the ensemble steps
//! all of its lanes anyway, so the shadows cost nothing.
//!
//! [`MultiRun`] is the worker's side (integration, section points, λ1, samples replayed with
//! the scalar stepper for display); [`MultiTraces`] the dashboard's (the buffers of each
//! trajectory and its classification by `analysis::classify`).

use std::f64::consts::{PI, TAU};

use ratatui::style::Color;

use crate::analysis::classify::{classify, PERIOD_TOL};
use crate::analysis::lyapunov::error_bar;
use crate::analysis::{Attractor, LyapunovEstimate};
use crate::error::Result;
use crate::integrate::ensemble::{Ensemble, LANES};
use crate::integrate::{NoTorque, Rk4, Section};
use crate::model::{wrap_angle, Model};
use crate::tui::protocol::{LaneSnapshot, MultiSnapshot};
use crate::tui::ring::Ring;

/// Trajectories at most.
pub const MAX_TRAJECTORIES: usize = 8;
/// Initial separation of a trajectory and its shadow (as `largest_lyapunov_two_trajectory`).
const D0: f64 = 1e-8;
/// Running λ1 values kept per trajectory (thinned by 2 when full, for the error bar).
const RUNNING_POINTS: usize = 1024;
/// Samples and section points kept pending per trajectory between two snapshots.
const PENDING_SAMPLES: usize = 4000;
const PENDING_SECTION: usize = 4000;

// every trajectory and its shadow in one ensemble
const _: () = assert!(2 * MAX_TRAJECTORIES <= LANES);

/// Colour of trajectory `id`.
pub const COLORS: [Color; MAX_TRAJECTORIES] = [
    Color::LightRed,
    Color::LightGreen,
    Color::LightBlue,
    Color::Yellow,
    Color::LightMagenta,
    Color::LightCyan,
    Color::White,
    Color::Rgb(255, 165, 0),
];

/// Marker of trajectory `id` (ASCII stand-ins after `--ascii`: `* + x o # % @ &`), so the
/// trajectories stay apart without colour.
pub const MARKERS: [char; MAX_TRAJECTORIES] = ['•', '+', '×', '○', '#', '%', '@', '&'];

/// One trajectory being integrated.
#[derive(Debug, Clone)]
struct Slot {
    id: usize,
    start: [f64; 2],
    start_tau: f64,
    settling: usize,
    /// Whole turns taken out of β (the lanes are kept within a turn of 0 so that the
    /// separation from the shadow keeps full precision).
    beta_offset: f64,
    log_sum: f64,
    periods: u64,
    /// Running λ1 every `stride` periods.
    running: Vec<[f64; 2]>,
    stride: u64,
    divergence: Option<String>,
    samples: Vec<[f64; 3]>,
    section: Vec<[f64; 2]>,
    lambda_news: bool,
}

impl Slot {
    fn estimate(&self) -> Option<LyapunovEstimate> {
        let last = self.running.last()?;
        let e = error_bar(&self.running);
        Some(LyapunovEstimate {
            exponents: [last[0], f64::NAN],
            error: [e[0], f64::NAN],
            periods: self.periods as usize,
        })
    }
}

/// The worker's side of the many-trajectories mode.
#[derive(Debug, Clone)]
pub struct MultiRun {
    ens: Ensemble,
    slots: Vec<Slot>,
    epoch: u64,
    settle: usize,
    section: Section,
}

/// The scalar stepper every lane repeats.
fn lane_rk(ens: &Ensemble) -> &Rk4 {
    ens.rk4(0)
}

impl MultiRun {
    /// An empty run on the grid `Rk4::new(model, section, steps_per_period, tau)`; a trajectory
    /// added settles for `settle` periods before its points and λ1 accumulate.
    pub fn new(
        model: Model,
        section: Section,
        steps_per_period: usize,
        tau: f64,
        settle: usize,
    ) -> Result<Self> {
        let models = vec![model; 2 * MAX_TRAJECTORIES];
        let x0 = vec![[0.0, 0.0]; 2 * MAX_TRAJECTORIES];
        let ens = Ensemble::new(&models, &x0, section, steps_per_period, tau)?;
        Ok(MultiRun {
            ens,
            slots: Vec::new(),
            epoch: 0,
            settle,
            section,
        })
    }

    /// τ of every trajectory.
    pub fn tau(&self) -> f64 {
        lane_rk(&self.ens).tau(self.ens.steps_taken())
    }

    /// The model the lanes integrate.
    pub fn model(&self) -> &Model {
        &lane_rk(&self.ens).model
    }

    /// Trajectories running.
    pub fn len(&self) -> usize {
        self.slots.len()
    }

    pub fn is_empty(&self) -> bool {
        self.slots.is_empty()
    }

    /// The current states (β unwrapped, v) with their starts, in slot order.
    pub fn states(&self) -> Vec<[f64; 2]> {
        self.slots.iter().map(|s| self.state_of(s)).collect()
    }

    fn state_of(&self, s: &Slot) -> [f64; 2] {
        let [b, v] = self.ens.state(s.id);
        [b + s.beta_offset, v]
    }

    /// Add a trajectory from `x` at the current τ; Err (with the reason) when all
    /// [`MAX_TRAJECTORIES`] are taken or `x` is not finite.
    pub fn add(&mut self, x: [f64; 2]) -> std::result::Result<usize, String> {
        if !x.iter().all(|c| c.is_finite()) {
            return Err(format!("a trajectory needs a finite start, got {x:?}"));
        }
        let Some(id) = (0..MAX_TRAJECTORIES).find(|i| self.slots.iter().all(|s| s.id != *i)) else {
            return Err(format!(
                "{MAX_TRAJECTORIES} trajectories at most: clear them (X) to start new ones"
            ));
        };
        let shift = TAU * (x[0] / TAU).round();
        let s = D0 / std::f64::consts::SQRT_2;
        self.ens.set_state(id, [x[0] - shift, x[1]]);
        self.ens
            .set_state(MAX_TRAJECTORIES + id, [x[0] - shift + s, x[1] + s]);
        self.slots.push(Slot {
            id,
            start: x,
            start_tau: self.tau(),
            settling: self.settle,
            beta_offset: shift,
            log_sum: 0.0,
            periods: 0,
            running: Vec::new(),
            stride: 1,
            divergence: None,
            samples: Vec::new(),
            section: Vec::new(),
            lambda_news: false,
        });
        Ok(id)
    }

    /// Forget every trajectory.
    pub fn clear(&mut self) {
        self.slots.clear();
        self.epoch += 1;
    }

    /// Restart every trajectory from its current state with `model` (a parameter change):
    /// the section points and λ1 start again after the transient.
    pub fn rebuild(&mut self, model: Model, settle: usize) -> Result<()> {
        let rk = lane_rk(&self.ens);
        let states = self.states();
        let mut next = MultiRun::new(model, self.section, rk.steps_per_period, self.tau(), settle)?;
        next.epoch = self.epoch + 1;
        for x in states {
            // at most MAX_TRAJECTORIES finite states: cannot fail
            let _ = next.add(x);
        }
        *self = next;
        Ok(())
    }

    /// Forget the section points and λ1 of every trajectory, keeping the states.
    pub fn restart_accumulation(&mut self) {
        self.epoch += 1;
        for s in &mut self.slots {
            s.log_sum = 0.0;
            s.periods = 0;
            s.running.clear();
            s.stride = 1;
            s.section.clear();
            s.lambda_news = false;
        }
    }

    /// Integrate one section period of every lane. With `record` each trajectory's period is
    /// replayed by the scalar stepper for display, a sample every `stride` steps.
    pub fn step_period(&mut self, record: bool, stride: usize) {
        if self.slots.is_empty() {
            return;
        }
        let k0 = self.ens.steps_taken();
        let starts: Vec<[f64; 2]> = self.slots.iter().map(|s| self.ens.state(s.id)).collect();
        self.ens.advance_period();
        let rk = lane_rk(&self.ens).clone();
        let period = rk.period;
        for (slot, x_start) in self.slots.iter_mut().zip(starts) {
            if slot.divergence.is_some() {
                continue;
            }
            let (i, j) = (slot.id, MAX_TRAJECTORIES + slot.id);
            if let Err(e) = self.ens.status(i) {
                slot.divergence = Some(e.to_string());
                self.ens.set_state(i, x_start);
                continue;
            }
            if record {
                replay(&rk, k0, x_start, stride, slot);
            }
            let a = self.ens.state(i);
            let b = match self.ens.status(j) {
                Ok(()) => self.ens.state(j),
                Err(_) => [a[0] + D0, a[1]],
            };
            let (db, dv) = (b[0] - a[0], b[1] - a[1]);
            let d = db.hypot(dv).max(1e-300);
            let scale = D0 / d;
            // f is 2π-periodic in β: both lanes back by whole turns
            let shift = TAU * (a[0] / TAU).round();
            self.ens.set_state(i, [a[0] - shift, a[1]]);
            self.ens
                .set_state(j, [a[0] - shift + db * scale, a[1] + dv * scale]);
            let point = [a[0] + slot.beta_offset, a[1]];
            slot.beta_offset += shift;
            if slot.settling > 0 {
                slot.settling -= 1;
                continue;
            }
            slot.log_sum += (d / D0).ln();
            slot.periods += 1;
            if slot.periods.is_multiple_of(slot.stride) {
                let t = slot.periods as f64 * period;
                slot.running.push([slot.log_sum / t, f64::NAN]);
                if slot.running.len() >= RUNNING_POINTS {
                    slot.running = slot.running.iter().copied().skip(1).step_by(2).collect();
                    slot.stride *= 2;
                }
            }
            slot.lambda_news = true;
            slot.section.push(point);
            if slot.section.len() > PENDING_SECTION {
                slot.section
                    .drain(..slot.section.len() - PENDING_SECTION / 2);
            }
        }
    }

    /// What changed since the previous snapshot, taken out.
    pub fn take_snapshot(&mut self) -> MultiSnapshot {
        let tau = self.tau();
        let lanes = (0..self.slots.len())
            .map(|k| {
                let state = self.state_of(&self.slots[k]);
                let s = &mut self.slots[k];
                let lambda1 = if std::mem::take(&mut s.lambda_news) {
                    s.estimate()
                } else {
                    None
                };
                LaneSnapshot {
                    id: s.id,
                    start: s.start,
                    start_tau: s.start_tau,
                    state,
                    settling: s.settling,
                    samples: std::mem::take(&mut s.samples),
                    section: std::mem::take(&mut s.section),
                    lambda1,
                    divergence: s.divergence.clone(),
                }
            })
            .collect();
        MultiSnapshot {
            epoch: self.epoch,
            tau,
            lanes,
        }
    }
}

/// The period from `x_start` (lane state at step `k0`) again with the scalar stepper, keeping
/// every `stride`-th state (β with the slot's whole turns put back).
fn replay(rk: &Rk4, k0: u64, x_start: [f64; 2], stride: usize, slot: &mut Slot) {
    let stride = stride.max(1) as u64;
    let mut x = x_start;
    for j in 0..rk.steps_per_period as u64 {
        x = rk.step(k0 + j, x, &NoTorque);
        if (j + 1) % stride == 0 {
            let tau = rk.tau(k0 + j + 1);
            slot.samples.push([tau, x[0] + slot.beta_offset, x[1]]);
        }
    }
    if slot.samples.len() > PENDING_SAMPLES {
        slot.samples
            .drain(..slot.samples.len() - PENDING_SAMPLES / 2);
    }
}

/// Samples of each trajectory's portrait (eight of them hold about what the single
/// trajectory's portrait does).
pub const LANE_PHASE_CAPACITY: usize = 2500;
/// Section points of each trajectory kept for drawing.
pub const LANE_SECTION_CAPACITY: usize = 2000;
/// Section points handed to the classifier (the newest), and how many before it is asked.
const CLASSIFY_WINDOW: usize = 512;
const CLASSIFY_AFTER: usize = 64;

/// One trajectory as the dashboard keeps it.
#[derive(Debug, Clone)]
pub struct LaneTrace {
    pub id: usize,
    pub start: [f64; 2],
    pub state: [f64; 2],
    pub settling: usize,
    /// (β wrapped, v) of the recent samples, oldest first.
    pub phase: Ring<(f64, f64)>,
    /// τ of each sample (to break the line where samples are missing).
    pub phase_tau: Ring<f64>,
    /// (β wrapped, v) section points.
    pub section: Ring<(f64, f64)>,
    /// Section points taken in since it started (the ring keeps the newest).
    pub section_count: u64,
    section_recent: Vec<[f64; 2]>,
    pub lambda1: Option<LyapunovEstimate>,
    pub attractor: Option<Attractor>,
    pub divergence: Option<String>,
}

impl LaneTrace {
    fn new(id: usize) -> Self {
        LaneTrace {
            id,
            start: [f64::NAN; 2],
            state: [f64::NAN; 2],
            settling: 0,
            phase: Ring::new(LANE_PHASE_CAPACITY),
            phase_tau: Ring::new(LANE_PHASE_CAPACITY),
            section: Ring::new(LANE_SECTION_CAPACITY),
            section_count: 0,
            section_recent: Vec::new(),
            lambda1: None,
            attractor: None,
            divergence: None,
        }
    }

    /// Colour and marker.
    pub fn color(&self) -> Color {
        COLORS[self.id % MAX_TRAJECTORIES]
    }

    pub fn marker(&self) -> char {
        MARKERS[self.id % MAX_TRAJECTORIES]
    }

    fn apply(&mut self, s: &LaneSnapshot) {
        self.start = s.start;
        self.state = s.state;
        self.settling = s.settling;
        for &[tau, beta, v] in &s.samples {
            if tau.is_finite() && beta.is_finite() && v.is_finite() {
                self.phase.push((wrap_angle(beta), v));
                self.phase_tau.push(tau);
            }
        }
        for &[beta, v] in &s.section {
            if beta.is_finite() && v.is_finite() {
                self.section.push((wrap_angle(beta), v));
                self.section_recent.push([beta, v]);
                self.section_count += 1;
            }
        }
        if self.section_recent.len() > 2 * CLASSIFY_WINDOW {
            self.section_recent
                .drain(..self.section_recent.len() - CLASSIFY_WINDOW);
        }
        if let Some(l) = &s.lambda1 {
            self.lambda1 = Some(l.clone());
        }
        self.divergence = s.divergence.clone();
        self.attractor = match &self.lambda1 {
            Some(e) if e.periods >= CLASSIFY_AFTER && s.settling == 0 => Some(classify(
                &self.section_recent,
                e.exponents[0],
                e.error[0],
                PERIOD_TOL,
            )),
            _ => None,
        };
    }

    /// What the legend says of it: "settling", "period-2", "period-1 rotating +1", "chaotic
    /// λ1 +0.13", "quasi-periodic", "diverged".
    pub fn label(&self) -> String {
        if self.divergence.is_some() {
            return "diverged".into();
        }
        if self.settling > 0 {
            return format!("settling {}", self.settling);
        }
        match &self.attractor {
            None => "classifying".into(),
            Some(Attractor::Periodic { period, rotation }) if rotation.abs() > 1e-9 => {
                let r = format!("{rotation:+.3}");
                let r = r.trim_end_matches('0').trim_end_matches('.');
                format!("period-{period} rotating {r}")
            }
            Some(a @ Attractor::Chaotic) => match &self.lambda1 {
                Some(l) => format!("{} λ1 {:+.3}", a.label(), l.exponents[0]),
                None => a.label(),
            },
            Some(a) => a.label(),
        }
    }
}

/// The trajectories of the many-trajectories mode as the dashboard keeps them.
#[derive(Debug, Clone, Default)]
pub struct MultiTraces {
    epoch: Option<u64>,
    /// The mode is on.
    pub on: bool,
    pub tau: f64,
    /// In slot order of arrival.
    pub lanes: Vec<LaneTrace>,
    /// Largest |v| of the samples and section points taken in since the trajectories
    /// restarted (the axes' range, kept so a frame need not scan the buffers).
    v_max: f64,
}

impl MultiTraces {
    /// Take in the mode's part of a snapshot (None: the mode is off).
    pub fn apply(&mut self, s: Option<&MultiSnapshot>) {
        let Some(s) = s else {
            self.on = false;
            self.lanes.clear();
            self.epoch = None;
            return;
        };
        self.on = true;
        self.tau = s.tau;
        if self.epoch != Some(s.epoch) {
            self.epoch = Some(s.epoch);
            self.lanes.clear();
            self.v_max = 0.0;
        }
        for ls in &s.lanes {
            let v = ls
                .samples
                .iter()
                .map(|p| p[2])
                .chain(ls.section.iter().map(|p| p[1]));
            for v in v.filter(|v| v.is_finite()) {
                self.v_max = self.v_max.max(v.abs());
            }
        }
        self.lanes.retain(|l| s.lanes.iter().any(|n| n.id == l.id));
        for ls in &s.lanes {
            let k = match self.lanes.iter().position(|l| l.id == ls.id) {
                Some(k) => k,
                None => {
                    self.lanes.push(LaneTrace::new(ls.id));
                    self.lanes.len() - 1
                }
            };
            self.lanes[k].apply(ls);
        }
    }

    /// Largest |v| of the trajectories' samples and section points since they restarted.
    pub fn max_abs_v(&self) -> f64 {
        self.v_max
    }
}

/// A start (β, v) uniformly in the box β ∈ [−π, π], v ∈ [−v_max, v_max], from the state of a
/// xorshift generator (advanced).
pub fn random_start(rng: &mut u64, v_max: f64) -> [f64; 2] {
    let mut next = || {
        let mut x = *rng;
        x ^= x << 13;
        x ^= x >> 7;
        x ^= x << 17;
        *rng = x;
        (x >> 11) as f64 / (1u64 << 53) as f64
    };
    let (u, w) = (next(), next());
    let round = |c: f64| (c * 1e3).round() / 1e3;
    [round(-PI + 2.0 * PI * u), round(v_max * (2.0 * w - 1.0))]
}
