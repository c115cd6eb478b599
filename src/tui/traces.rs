//! The trace buffers: what the worker's snapshots add up to on screen — the recent trajectory
//! (phase portrait and time history), the section points of this epoch, the running Lyapunov
//! exponents and the spectrum prepared for plotting. A new run (reset, preset load) clears the
//! trajectory, a new epoch (parameter change, clear) the accumulations.

use crate::analysis::classify::{classify, PERIOD_TOL};
use crate::analysis::{Attractor, LyapunovEstimate};
use crate::model::wrap_angle;
use crate::tui::multi::MultiTraces;
use crate::tui::protocol::{Snapshot, SpectrumSnapshot};
use crate::tui::ring::Ring;

/// Trajectory samples the phase portrait keeps (newest brightest).
pub const PHASE_CAPACITY: usize = 20_000;
/// Samples of the time-history pane.
pub const HISTORY_CAPACITY: usize = 600;
/// Section points kept since the last parameter change.
pub const SECTION_CAPACITY: usize = 50_000;
/// Section points handed to the classifier (the newest).
const CLASSIFY_WINDOW: usize = 512;
/// Points kept of each running-exponent curve (thinned by 2 when full).
pub const LYAPUNOV_POINTS: usize = 2048;
/// Periods averaged before a classification is shown.
const CLASSIFY_AFTER: usize = 64;

/// Running exponents against periods, thinned so a long run keeps a bounded number of points.
#[derive(Debug, Clone, Default)]
pub struct LyapunovSeries {
    pub lambda1: Vec<(f64, f64)>,
    pub lambda2: Vec<(f64, f64)>,
    /// λ1 + λ2, which must follow −c (−c + ⟨∂u/∂v⟩ under control).
    pub sum: Vec<(f64, f64)>,
    stride: u64,
}

impl LyapunovSeries {
    /// Keep period `period`'s running values if it falls on the current stride.
    pub fn push(&mut self, period: u64, l: [f64; 2]) {
        if self.stride == 0 {
            self.stride = 1;
        }
        // λ2 is NaN from the two-trajectory method (delayed, adaptive control): λ1 only
        if !period.is_multiple_of(self.stride) || !l[0].is_finite() {
            return;
        }
        let x = period as f64;
        self.lambda1.push((x, l[0]));
        if l[1].is_finite() {
            self.lambda2.push((x, l[1]));
            self.sum.push((x, l[0] + l[1]));
        }
        if self.lambda1.len() >= LYAPUNOV_POINTS {
            self.stride *= 2;
            let s = self.stride as f64;
            for v in [&mut self.lambda1, &mut self.lambda2, &mut self.sum] {
                v.retain(|(x, _)| x % s == 0.0);
            }
        }
    }

    pub fn clear(&mut self) {
        self.lambda1.clear();
        self.lambda2.clear();
        self.sum.clear();
        self.stride = 1;
    }

    pub fn is_empty(&self) -> bool {
        self.lambda1.is_empty()
    }
}

/// The spectrum prepared for plotting: (log2(ω/η), dB), peak-binned.
#[derive(Debug, Clone, Default)]
pub struct SpectrumPlot {
    pub points: Vec<(f64, f64)>,
    /// dB range shown: [peak − 80, peak + 5] rounded to 10 dB.
    pub db_range: [f64; 2],
    /// Frequency/η of the strongest line (None when the signal is constant).
    pub peak: Option<f64>,
    /// The strongest bin is below −150 dB: the motion has settled on a fixed point.
    pub flat: bool,
    pub observable: &'static str,
}

/// log2(ω/η) range of the spectrum pane: 1/16 … 4.
pub const SPECTRUM_LOG2_RANGE: [f64; 2] = [-4.0, 2.0];
const SPECTRUM_BINS: usize = 480;

impl SpectrumPlot {
    fn from_snapshot(s: &SpectrumSnapshot) -> Self {
        let [lo, hi] = SPECTRUM_LOG2_RANGE;
        let width = (hi - lo) / SPECTRUM_BINS as f64;
        let mut bins = vec![f64::NEG_INFINITY; SPECTRUM_BINS];
        for (f, p) in s
            .spectrum
            .freq_over_eta
            .iter()
            .zip(&s.spectrum.power_db)
            .skip(1)
        {
            if !(f.is_finite() && p.is_finite()) || *f <= 0.0 {
                continue;
            }
            let x = f.log2();
            if x < lo || x >= hi {
                continue;
            }
            let i = ((x - lo) / width) as usize;
            bins[i.min(SPECTRUM_BINS - 1)] = bins[i.min(SPECTRUM_BINS - 1)].max(*p);
        }
        let points: Vec<(f64, f64)> = bins
            .iter()
            .enumerate()
            .filter(|(_, p)| p.is_finite())
            .map(|(i, p)| (lo + (i as f64 + 0.5) * width, *p))
            .collect();
        let max = points.iter().map(|p| p.1).fold(f64::NEG_INFINITY, f64::max);
        let top = if max.is_finite() {
            (max / 10.0).ceil() * 10.0 + 5.0
        } else {
            0.0
        };
        let flat = max.is_nan() || max <= -150.0;
        SpectrumPlot {
            points,
            db_range: [top - 85.0, top],
            peak: if flat { None } else { s.spectrum.peak() },
            flat,
            observable: s.observable.symbol(),
        }
    }
}

/// The buffers and what is derived from them.
#[derive(Debug, Clone)]
pub struct Traces {
    run: u64,
    epoch: u64,
    /// (β wrapped, v) of the recent trajectory, oldest first.
    pub phase: Ring<(f64, f64)>,
    /// τ of each phase sample (to break the line where samples are missing).
    pub phase_tau: Ring<f64>,
    /// Time between two trajectory samples.
    pub sample_dt: f64,
    /// (τ, β wrapped) of the most recent samples.
    pub history: Ring<(f64, f64)>,
    /// (β wrapped, v) section points of this epoch.
    pub section: Ring<(f64, f64)>,
    /// The newest section points, β unwrapped, for the classifier.
    section_recent: Vec<[f64; 2]>,
    pub lyapunov: LyapunovSeries,
    /// The current estimate with its error bars.
    pub estimate: Option<LyapunovEstimate>,
    pub spectrum: Option<SpectrumPlot>,
    /// The spectrum the pane was made from, as the worker computed it (for the export).
    pub spectrum_data: Option<SpectrumSnapshot>,
    /// Section points taken in since the accumulations restarted (the ring keeps the newest).
    pub section_count: u64,
    /// The classification of the newest section points (once enough periods are averaged).
    pub attractor: Option<Attractor>,
    /// The trajectories of the many-trajectories mode.
    pub multi: MultiTraces,
}

impl Default for Traces {
    fn default() -> Self {
        Traces {
            run: 0,
            epoch: 0,
            phase: Ring::new(PHASE_CAPACITY),
            phase_tau: Ring::new(PHASE_CAPACITY),
            sample_dt: 0.0,
            history: Ring::new(HISTORY_CAPACITY),
            section: Ring::new(SECTION_CAPACITY),
            section_recent: Vec::new(),
            lyapunov: LyapunovSeries::default(),
            estimate: None,
            spectrum: None,
            spectrum_data: None,
            section_count: 0,
            attractor: None,
            multi: MultiTraces::default(),
        }
    }
}

impl Traces {
    /// Take in the data of one snapshot; `settling` is the transient still to run.
    pub fn apply(&mut self, s: &Snapshot) {
        self.multi.apply(s.multi.as_ref());
        if s.run != self.run {
            self.run = s.run;
            self.phase.clear();
            self.phase_tau.clear();
            self.history.clear();
            self.spectrum = None;
            self.spectrum_data = None;
        }
        if s.epoch != self.epoch {
            self.epoch = s.epoch;
            self.section.clear();
            self.section_recent.clear();
            self.lyapunov.clear();
            self.estimate = None;
            self.attractor = None;
            self.spectrum = None;
            self.spectrum_data = None;
            self.section_count = 0;
        }
        for &[tau, beta, v] in &s.samples {
            if tau.is_finite() && beta.is_finite() && v.is_finite() {
                let b = wrap_angle(beta);
                self.phase.push((b, v));
                self.phase_tau.push(tau);
                self.history.push((tau, b));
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
        for &(k, l) in &s.lyapunov {
            self.lyapunov.push(k, l);
        }
        if let Some(e) = &s.estimate {
            self.estimate = Some(e.clone());
        }
        if let Some(sp) = &s.spectrum {
            self.spectrum = Some(SpectrumPlot::from_snapshot(sp));
            self.spectrum_data = Some(sp.clone());
        }
        self.sample_dt = s.sample_dt;
        self.attractor = match &self.estimate {
            Some(e) if e.periods >= CLASSIFY_AFTER && s.settling == 0 => Some(classify(
                &self.section_recent,
                e.exponents[0],
                e.error[0],
                PERIOD_TOL,
            )),
            _ => None,
        };
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn lyapunov_series_stays_bounded() {
        let mut s = LyapunovSeries::default();
        for k in 1..=100_000u64 {
            s.push(k, [0.1, -0.3]);
        }
        assert!(s.lambda1.len() < LYAPUNOV_POINTS);
        assert!(s.lambda1.len() > LYAPUNOV_POINTS / 4);
        assert!(s.lambda1.windows(2).all(|w| w[0].0 < w[1].0));
    }
}
