//! Which coordinate of the state a spectrum or a section diagram shows: β or v = β′.

use crate::model::wrap_angle;

/// β or v = β′.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, serde::Serialize)]
#[serde(rename_all = "lowercase")]
pub enum Observable {
    /// β (wrapped to (−π, π] on a section).
    #[default]
    Beta,
    V,
}

impl Observable {
    /// The coordinate of a section point (β wrapped to (−π, π]).
    pub fn of(self, p: [f64; 2]) -> f64 {
        match self {
            Observable::Beta => wrap_angle(p[0]),
            Observable::V => p[1],
        }
    }

    /// The symbol: `β` or `v`.
    pub fn symbol(self) -> &'static str {
        match self {
            Observable::Beta => "β",
            Observable::V => "v",
        }
    }
}

/// β for oscillations, v when β spans more than 2π (rotation) over the samples.
pub fn choose_observable(beta: &[f64]) -> Observable {
    let (lo, hi) = beta
        .iter()
        .fold((f64::MAX, f64::MIN), |(l, h), &b| (l.min(b), h.max(b)));
    if hi - lo > std::f64::consts::TAU {
        Observable::V
    } else {
        Observable::Beta
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn rotation_is_seen_in_v() {
        assert_eq!(choose_observable(&[0.0, 1.0, -2.0]), Observable::Beta);
        assert_eq!(choose_observable(&[0.0, 7.0]), Observable::V);
        assert_eq!(Observable::V.of([9.0, 0.5]), 0.5);
        assert!((Observable::Beta.of([7.0, 0.5]) - (7.0 - std::f64::consts::TAU)).abs() < 1e-12);
    }
}
