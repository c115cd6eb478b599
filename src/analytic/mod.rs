//! The analytical side of the paper: relative equilibria and their stability by Lyapunov's
//! direct method (paper §3, docs/model.md §4, [`equilibria`]), Melnikov thresholds for transverse
//! homoclinic / heteroclinic intersections (paper §5, docs/model.md §4, [`melnikov`]), the
//! two-parameter stability chart ([`chart`]), the simulated onset of chaos that the Melnikov
//! curve is compared with (paper Figure 3, [`onset`]) and the PNG renderings ([`plot`]).
//!
//! Both methods start from the autonomous, conservative part of the equation of motion
//! (d = 0, γ = 0, c = 0; docs/model.md §4, paper (5.2)):
//!
//! ```text
//! β'' = F(β) = sin β + ½ρ²(a sin 2β − 2 j23 cos 2β) = −U'(β)
//! U(β) = cos β + ¼ρ²(a cos 2β + 2 j23 sin 2β)      (potential part of the Jacobi integral)
//! H    = ½v² + U(β)                                (Jacobi integral, paper (3.8) / (5.3))
//! ```
//!
//! With d = 0 the rotation-modulation term m·b(β) of docs/model.md §1 vanishes (m ∝ d), so j12 and j13
//! do not enter: only a = (j22 − j33)/j11, j23/j11 and ρ do.

pub mod chart;
pub mod equilibria;
pub mod melnikov;
pub mod onset;
pub mod plot;

use serde::Serialize;

use crate::error::Result;
use crate::model::Params;

pub use equilibria::{relative_equilibria, upright_criterion, Equilibrium, Stability};
pub use melnikov::{homoclinic_orbits, melnikov_integrals, MelnikovIntegrals, Orbit};

/// The conservative unperturbed system β'' = F(β) = −U'(β) (docs/model.md §4, paper (5.2)) and the
/// damping c (which changes stability from Lyapunov to asymptotic, not the equilibria).
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Unperturbed {
    /// a = (j22 − j33)/j11.
    pub a: f64,
    /// j23/j11.
    pub j23: f64,
    /// Spin rate ρ = ω0/ωn.
    pub rho: f64,
    /// Damping c (not part of F; used for eigenvalues and the Melnikov damping term).
    pub c: f64,
}

impl Unperturbed {
    /// The autonomous part of validated `params` (d, γ, η, j12, j13 play no role in it).
    pub fn from_params(params: &Params) -> Result<Self> {
        params.validate()?;
        Ok(Unperturbed {
            a: params.a(),
            j23: params.j23 / params.j11,
            rho: params.rho,
            c: params.c,
        })
    }

    /// k = aρ², the centrifugal-to-gravity ratio of the paper's condition (3.9).
    pub fn k(&self) -> f64 {
        self.a * self.rho * self.rho
    }

    /// F(β) = sin β + ½ρ²(a sin 2β − 2 j23 cos 2β), the right-hand side of (5.2).
    pub fn force(&self, beta: f64) -> f64 {
        let (s2, c2) = (2.0 * beta).sin_cos();
        beta.sin() + 0.5 * self.rho * self.rho * (self.a * s2 - 2.0 * self.j23 * c2)
    }

    /// F'(β) = cos β + ρ²(a cos 2β + 2 j23 sin 2β) = −U''(β).
    pub fn force_slope(&self, beta: f64) -> f64 {
        let (s2, c2) = (2.0 * beta).sin_cos();
        beta.cos() + self.rho * self.rho * (self.a * c2 + 2.0 * self.j23 * s2)
    }

    /// U(β) = cos β + ¼ρ²(a cos 2β + 2 j23 sin 2β), the potential part of the Jacobi integral.
    pub fn potential(&self, beta: f64) -> f64 {
        let (s2, c2) = (2.0 * beta).sin_cos();
        beta.cos() + 0.25 * self.rho * self.rho * (self.a * c2 + 2.0 * self.j23 * s2)
    }

    /// The derivatives U', U'', U''', U'''' at β (for the degenerate cases of the direct method).
    pub fn potential_derivatives(&self, beta: f64) -> [f64; 4] {
        let (s1, c1) = beta.sin_cos();
        let (s2, c2) = (2.0 * beta).sin_cos();
        let r2 = self.rho * self.rho;
        [
            -s1 - 0.5 * r2 * (self.a * s2 - 2.0 * self.j23 * c2),
            -c1 - r2 * (self.a * c2 + 2.0 * self.j23 * s2),
            s1 + r2 * (2.0 * self.a * s2 - 4.0 * self.j23 * c2),
            c1 + r2 * (4.0 * self.a * c2 + 8.0 * self.j23 * s2),
        ]
    }

    /// A scale of F and U (1 + ρ²(|a| + 2|j23|)), for relative tolerances.
    pub fn scale(&self) -> f64 {
        1.0 + self.rho * self.rho * (self.a.abs() + 2.0 * self.j23.abs())
    }
}

/// One equilibrium as the TUI shows it.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct EquilibriumLine {
    /// β in (−π, π].
    pub beta: f64,
    /// "stable (Lyapunov)", "asymptotically stable", "unstable (saddle)", "degenerate: …".
    pub stability: String,
    /// Linearised eigenvalues as (re, im).
    pub eigenvalues: [[f64; 2]; 2],
}

/// What the TUI's analysis pane renders: the relative equilibria of the autonomous part of the
/// current parameters, the upright criterion (3.9), and the Melnikov threshold at the current η, c.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct AnalysisSummary {
    pub equilibria: Vec<EquilibriumLine>,
    /// −aρ² (upright stable iff > 1 when j23 = 0).
    pub minus_a_rho2: f64,
    /// Critical spin ρ* = 1/sqrt(−a) when a < 0 and j23 = 0.
    pub rho_star: Option<f64>,
    /// The smallest γ_crit = c · min over orbits of A/|B| at the current η (None if not
    /// applicable: see `notes`).
    pub gamma_crit: Option<f64>,
    /// min over orbits of A/|B| at the current η ((γ/c)_crit).
    pub gamma_over_c_crit: Option<f64>,
    /// Which orbit gives the smallest threshold.
    pub critical_orbit: Option<String>,
    /// The current γ, for comparison with `gamma_crit`.
    pub gamma: f64,
    pub eta: f64,
    pub c: f64,
    /// Caveats: d and γ are set to 0 for the equilibria; why the Melnikov threshold is missing.
    pub notes: Vec<String>,
}

/// The analysis summary of `params` for the TUI (cheap: a few milliseconds).
pub fn summary(params: &Params) -> Result<AnalysisSummary> {
    let u = Unperturbed::from_params(params)?;
    let eqs = relative_equilibria(&u);
    let crit = upright_criterion(params);
    let mut notes = Vec::new();
    if params.d != 0.0 || params.gamma != 0.0 {
        notes.push(format!(
            "equilibria are those of the autonomous system (d = 0, γ = 0); the current d = {}, γ = {}",
            params.d, params.gamma
        ));
    }
    let (mut gamma_crit, mut ratio, mut orbit_name) = (None, None, None);
    match melnikov::threshold_at(params, params.eta) {
        Ok(Some((r, name))) => {
            ratio = Some(r);
            gamma_crit = Some(params.c * r);
            orbit_name = Some(name);
        }
        Ok(None) => notes.push("Melnikov: no orbit has B ≠ 0 at this η".into()),
        Err(e) => notes.push(format!("Melnikov: {e}")),
    }
    Ok(AnalysisSummary {
        equilibria: eqs
            .iter()
            .map(|e| EquilibriumLine {
                beta: e.beta,
                stability: e.stability.label(),
                eigenvalues: e.eigenvalues,
            })
            .collect(),
        minus_a_rho2: -crit.k,
        rho_star: crit.rho_star,
        gamma_crit,
        gamma_over_c_crit: ratio,
        critical_orbit: orbit_name,
        gamma: params.gamma,
        eta: params.eta,
        c: params.c,
        notes,
    })
}
