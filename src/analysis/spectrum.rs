//! Power spectrum of a time series: Hann window, one-sided, in dB, frequency in units of the
//! drive η so that subharmonics sit at 1/2, 1/4, … (docs/model.md §4).

use rustfft::{num_complex::Complex, FftPlanner};

/// A one-sided power spectrum.
#[derive(Debug, Clone, PartialEq, Default, serde::Serialize)]
pub struct Spectrum {
    /// Angular frequency over η for each bin.
    pub freq_over_eta: Vec<f64>,
    /// Power in dB (10 log10, floor at −300 dB), normalised so a unit-amplitude sinusoid on a
    /// bin reads about −3 dB (mean-square power 1/2).
    pub power_db: Vec<f64>,
}

impl Spectrum {
    /// The frequency/η of the strongest bin above the zero-frequency bin.
    pub fn peak(&self) -> Option<f64> {
        self.power_db
            .iter()
            .enumerate()
            .skip(1)
            .max_by(|a, b| a.1.total_cmp(b.1))
            .map(|(i, _)| self.freq_over_eta[i])
    }
}

/// Hann window of length n (periodic form).
pub fn hann(n: usize) -> Vec<f64> {
    (0..n)
        .map(|i| 0.5 - 0.5 * (std::f64::consts::TAU * i as f64 / n as f64).cos())
        .collect()
}

/// Power spectrum of `signal` sampled every `dt` (in τ), frequency axis over `eta`.
/// The mean is removed first.
pub fn power_spectrum(signal: &[f64], dt: f64, eta: f64) -> Spectrum {
    let n = signal.len();
    if n < 2 {
        return Spectrum::default();
    }
    let mean = signal.iter().sum::<f64>() / n as f64;
    let w = hann(n);
    let wsum: f64 = w.iter().sum();
    let mut buf: Vec<Complex<f64>> = signal
        .iter()
        .zip(&w)
        .map(|(x, wi)| Complex::new((x - mean) * wi, 0.0))
        .collect();
    FftPlanner::new().plan_fft_forward(n).process(&mut buf);
    let half = n / 2;
    let df = std::f64::consts::TAU / (n as f64 * dt) / eta;
    let mut spec = Spectrum {
        freq_over_eta: Vec::with_capacity(half + 1),
        power_db: Vec::with_capacity(half + 1),
    };
    for (k, c) in buf.iter().take(half + 1).enumerate() {
        let one_sided = if k == 0 || (n.is_multiple_of(2) && k == half) {
            1.0
        } else {
            2.0
        };
        let p = one_sided * c.norm_sqr() / (wsum * wsum);
        spec.freq_over_eta.push(k as f64 * df);
        spec.power_db.push(10.0 * p.max(1e-30).log10());
    }
    spec
}

/// Steps between samples: the divisor of `steps_per_period` that gives the number of samples
/// per period nearest `samples_per_period` (1 for an empty period).
pub fn sample_stride(steps_per_period: usize, samples_per_period: usize) -> usize {
    let n = steps_per_period;
    let want = samples_per_period.clamp(1, n.max(1));
    (1..=n)
        .filter(|s| n.is_multiple_of(*s))
        .min_by_key(|s| (n / s).abs_diff(want))
        .unwrap_or(1)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn stride_divides_the_period() {
        assert_eq!(sample_stride(200, 20), 10);
        assert_eq!(sample_stride(7, 20), 1);
        assert_eq!(sample_stride(64, 20), 4); // 16 samples (nearest divisor to 20)
        assert_eq!(sample_stride(0, 20), 1);
    }

    #[test]
    fn sinusoid_peaks_at_its_frequency() {
        let eta = 2.0;
        let dt = 0.05;
        let omega = 0.5 * eta; // a subharmonic at η/2
        let s: Vec<f64> = (0..4096).map(|i| (omega * i as f64 * dt).sin()).collect();
        let sp = power_spectrum(&s, dt, eta);
        let peak = sp.peak().unwrap();
        assert!(
            (peak - 0.5).abs() < 2.0 * sp.freq_over_eta[1],
            "peak at {peak}"
        );
        let max = sp.power_db.iter().cloned().fold(f64::MIN, f64::max);
        assert!((max - (-3.0)).abs() < 2.0, "peak power {max} dB");
    }
}
