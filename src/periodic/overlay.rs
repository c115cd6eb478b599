//! The harmonic-balance orbit in the form a phase-portrait overlay needs (the paper's Figure 2
//! "○ IHB, — RK4" comparison): (β, v) samples over one period, with the Floquet stability.

use crate::error::Result;
use crate::model::{wrap_angle, Model, Params};
use crate::periodic::floquet::{floquet_hb, Floquet, Stability, FLOQUET_STEPS_PER_PERIOD};
use crate::periodic::ihb::{guess_from_simulation, HarmonicBalance, HbConfig, HbOrbit};

/// A converged orbit ready to draw.
#[derive(Debug, Clone)]
pub struct OrbitOverlay {
    /// (β wrapped to (−π, π], v) at `n` equally spaced times over one orbit period.
    pub samples: Vec<[f64; 2]>,
    pub stability: Stability,
    pub floquet: Floquet,
    pub orbit: HbOrbit,
}

impl OrbitOverlay {
    /// A one-line status: "IHB period-2 (N = 24, rotating 2): stable, |μ|max = 0.53".
    pub fn status(&self) -> String {
        let c = &self.orbit.config;
        let rot = if c.rotation != 0 {
            format!(", rotating {}", c.rotation)
        } else {
            String::new()
        };
        format!(
            "IHB period-{} (N = {}{rot}): {}, |mu|max = {:.3}",
            c.subharmonic,
            c.harmonics,
            self.stability.label(),
            self.floquet.spectral_radius()
        )
    }
}

/// Compute the period-q harmonic-balance orbit at `params` from a simulation started at `x0`
/// (τ = 0; pass the current state to find the orbit near the current attractor), with
/// `harmonics` harmonics (0: 12·q), sampled at `n` points, and its Floquet stability.
pub fn ihb_overlay(
    params: &Params,
    x0: [f64; 2],
    q: usize,
    harmonics: usize,
    n: usize,
) -> Result<OrbitOverlay> {
    let model = Model::new(*params)?;
    let mut cfg = HbConfig {
        harmonics: if harmonics == 0 {
            12 * q.max(1)
        } else {
            harmonics
        },
        subharmonic: q,
        ..HbConfig::default()
    };
    let (guess, rotation) = guess_from_simulation(&model, x0, &cfg, 300, 200)?;
    cfg.rotation = rotation;
    let orbit = HarmonicBalance::new(cfg)?.solve(&model, &guess)?;
    let floquet = floquet_hb(&model, &orbit, FLOQUET_STEPS_PER_PERIOD);
    let samples = orbit
        .samples(n.max(2))
        .into_iter()
        .map(|[_, b, v]| [wrap_angle(b), v])
        .collect();
    Ok(OrbitOverlay {
        samples,
        stability: floquet.stability,
        floquet,
        orbit,
    })
}
