//! Attractor classification from section points and λ1 (docs/model.md §3–4):
//! `period-p` when the section repeats after p points (β taken modulo 2π, so rotating orbits
//! are recognised, with their rotation number), otherwise `chaotic` when λ1 > 0 beyond its
//! error bar, otherwise `quasi-periodic`.

pub use crate::integrate::section::{detect_period, section_distance, MAX_PERIOD, PERIOD_TOL};

/// What the motion settles on.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
#[serde(tag = "kind", rename_all = "kebab-case")]
pub enum Attractor {
    /// A period-p orbit on the section; `rotation` is the mean number of turns of β per section
    /// period (0 for oscillations, ±w/p for an orbit gaining w turns in p periods).
    Periodic {
        period: usize,
        rotation: f64,
    },
    QuasiPeriodic,
    Chaotic,
}

impl Attractor {
    /// `period-4`, `chaotic`, `quasi-periodic`.
    pub fn label(&self) -> String {
        match self {
            Attractor::Periodic { period, .. } => format!("period-{period}"),
            Attractor::QuasiPeriodic => "quasi-periodic".into(),
            Attractor::Chaotic => "chaotic".into(),
        }
    }

    /// The period, if periodic.
    pub fn period(&self) -> Option<usize> {
        match self {
            Attractor::Periodic { period, .. } => Some(*period),
            _ => None,
        }
    }
}

/// Classify from section points and λ1 with its error bar.
pub fn classify(points: &[[f64; 2]], lambda1: f64, lambda1_error: f64, tol: f64) -> Attractor {
    if let Some((period, rotation)) = detect_period(points, MAX_PERIOD, tol) {
        return Attractor::Periodic { period, rotation };
    }
    if is_chaotic(lambda1, lambda1_error) {
        Attractor::Chaotic
    } else {
        Attractor::QuasiPeriodic
    }
}

/// The classification of a run whose λ1 or error bar may be missing (docs/model.md §4,
/// "Classification"), or why there is none. A period found on the section stands by itself;
/// otherwise "chaotic" and "quasi-periodic" are judged on λ1 against its error bar, so without
/// a finite λ1 or an error bar (a run too short for one) the run is left unclassified, the
/// reason given. A λ1 clearly below 0 on a section that does not repeat is a run still
/// settling on a periodic orbit, not a quasi-periodic one (λ1 ≈ 0): unclassified too.
pub fn classify_checked(
    points: &[[f64; 2]],
    lambda1: f64,
    lambda1_error: std::result::Result<f64, String>,
    tol: f64,
) -> std::result::Result<Attractor, String> {
    if let Some((period, rotation)) = detect_period(points, MAX_PERIOD, tol) {
        return Ok(Attractor::Periodic { period, rotation });
    }
    if !lambda1.is_finite() {
        return Err(format!("λ1 is not a finite number ({lambda1})"));
    }
    let error = lambda1_error?;
    if is_chaotic(-lambda1, error) {
        return Err(format!(
            "λ1 = {} < 0 beyond its error bar, but the {} section points do not repeat to {}: \
             still settling on a periodic orbit; run longer (--periods, --transient)",
            crate::error::fmt_num(lambda1),
            points.len(),
            crate::error::fmt_num(tol)
        ));
    }
    Ok(classify(points, lambda1, error, tol))
}

/// λ1 > 0 beyond its error bar (and above a floor of 1e-3 per unit τ).
pub fn is_chaotic(lambda1: f64, lambda1_error: f64) -> bool {
    lambda1 > 1e-3 && lambda1 > 2.0 * lambda1_error
}

#[cfg(test)]
mod tests {
    use std::f64::consts::TAU;

    use super::*;

    #[test]
    fn detects_period_and_rotation() {
        let pts: Vec<[f64; 2]> = (0..200)
            .map(|k| {
                let phase = [0.1, -1.0, 2.0][k % 3];
                [phase + TAU * k as f64, 0.5 * phase]
            })
            .collect();
        let (p, rot) = detect_period(&pts, 64, 1e-9).unwrap();
        assert_eq!(p, 3);
        assert!((rot - 1.0).abs() < 1e-12);
        let chaotic: Vec<[f64; 2]> = (0..200).map(|k| [(k as f64 * 1.7).sin(), 0.0]).collect();
        assert_eq!(detect_period(&chaotic, 64, 1e-6), None);
    }
}
