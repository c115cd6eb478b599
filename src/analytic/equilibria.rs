//! Relative equilibria of the spinning pendulum and their stability by Lyapunov's direct method
//! (paper §3, docs/model.md §4).
//!
//! With d = 0 and γ = 0 the system is autonomous; its relative equilibria are the zeros of
//! F(β) = sin β + ½ρ²(a sin 2β − 2 j23 cos 2β) in (−π, π] (docs/model.md §4). They are found robustly:
//! F on a fine periodic grid, every sign change bracketed and polished by safeguarded Newton
//! (Newton with bisection fallback, Press et al., *Numerical Recipes* §9.4 `rtsafe`), and every
//! local minimum of |F| without a sign change searched for a double root (a zero of F' at which
//! F vanishes) or a pair of roots closer than the grid spacing.
//!
//! Stability follows the paper's choice of Lyapunov function, the Jacobi integral
//! H = ½v² + U(β) (paper (3.8)): where U has a strict minimum H − U(β*) is positive definite and
//! H' = −c v² ≤ 0, so the equilibrium is Lyapunov stable (c = 0) and, by LaSalle's invariance
//! principle, asymptotically stable when c > 0. Where U has a strict maximum the paper's function
//! V = β1 β2 (3.11) has a positive definite derivative (3.12) and the equilibrium is unstable
//! (Chetaev). When U'' = 0 the first non-vanishing higher derivative decides (inflection →
//! unstable; quartic minimum → stable; quartic maximum → unstable). The linearised eigenvalues,
//! roots of λ² + cλ + U''(β*) = 0, are given for comparison.

use serde::Serialize;

use super::Unperturbed;
use crate::error::{fmt_num, Error, Result};
use crate::model::{wrap_angle, Params};

/// Intervals of the periodic bracketing grid over one turn.
pub const GRID_INTERVALS: usize = 4096;

/// |U''| below this (relative to [`Unperturbed::scale`]) counts as degenerate.
pub const DEGENERATE_TOL: f64 = 1e-7;

/// The stability of one relative equilibrium by the direct method.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case", tag = "kind")]
pub enum Stability {
    /// Strict minimum of U (U'' > 0, or U'' = U''' = 0 < U''''): stable; asymptotically stable
    /// when c > 0. `degenerate` marks the quartic minimum.
    Stable { asymptotic: bool, degenerate: bool },
    /// Non-degenerate maximum of U (U'' < 0): a hyperbolic saddle, unstable.
    Saddle,
    /// U'' = 0 and U''' ≠ 0: an inflection of U (saddle-node), unstable.
    DegenerateInflection,
    /// U'' = U''' = 0 > U'''': a quartic maximum of U, unstable.
    DegenerateMaximum,
    /// U'' = U''' = U'''' = 0 to the tolerance: not decided by fourth order.
    Undecided,
}

impl Stability {
    /// Stable in the sense of Lyapunov.
    pub fn is_stable(&self) -> bool {
        matches!(self, Stability::Stable { .. })
    }

    /// Proven unstable.
    pub fn is_unstable(&self) -> bool {
        matches!(
            self,
            Stability::Saddle | Stability::DegenerateInflection | Stability::DegenerateMaximum
        )
    }

    /// U'' = 0 at the equilibrium.
    pub fn is_degenerate(&self) -> bool {
        !matches!(
            self,
            Stability::Saddle
                | Stability::Stable {
                    degenerate: false,
                    ..
                }
        )
    }

    /// A short human-readable verdict.
    pub fn label(&self) -> String {
        match self {
            Stability::Stable {
                asymptotic: true,
                degenerate: false,
            } => "asymptotically stable (strict minimum of V, c > 0)".into(),
            Stability::Stable {
                asymptotic: false,
                degenerate: false,
            } => "stable (Lyapunov: strict minimum of V, c = 0)".into(),
            Stability::Stable {
                asymptotic,
                degenerate: true,
            } => format!(
                "degenerate (U'' = 0): quartic minimum of V, {}",
                if *asymptotic {
                    "asymptotically stable"
                } else {
                    "Lyapunov stable"
                }
            ),
            Stability::Saddle => "unstable (saddle: maximum of V)".into(),
            Stability::DegenerateInflection => {
                "degenerate (U'' = 0, U''' ≠ 0): inflection of V, unstable".into()
            }
            Stability::DegenerateMaximum => {
                "degenerate (U'' = 0): quartic maximum of V, unstable".into()
            }
            Stability::Undecided => "degenerate to fourth order: undecided".into(),
        }
    }
}

/// One relative equilibrium β* with its potential, curvature, stability and eigenvalues.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Equilibrium {
    /// β* in (−π, π] (0 upright, π hanging).
    pub beta: f64,
    /// "upright", "hanging" or "tilted".
    pub name: &'static str,
    /// U(β*), the value of the Jacobi integral at rest there.
    pub potential: f64,
    /// U''(β*) (= −∂f/∂β).
    pub curvature: f64,
    /// U'(β*), U''(β*), U'''(β*), U''''(β*).
    pub derivatives: [f64; 4],
    pub stability: Stability,
    /// Roots of λ² + cλ + U'' = 0 as (re, im).
    pub eigenvalues: [[f64; 2]; 2],
}

/// The eigenvalues of the linearisation [[0, 1], [−U'', −c]]: λ² + cλ + U'' = 0, as (re, im).
pub fn linear_eigenvalues(curvature: f64, c: f64) -> [[f64; 2]; 2] {
    let disc = c * c - 4.0 * curvature;
    if disc >= 0.0 {
        let s = disc.sqrt();
        [[0.5 * (-c + s), 0.0], [0.5 * (-c - s), 0.0]]
    } else {
        let w = 0.5 * (-disc).sqrt();
        // + 0.0 turns −0.0 into 0.0 for c = 0
        [[-0.5 * c + 0.0, w], [-0.5 * c + 0.0, -w]]
    }
}

/// Classify by the first non-vanishing derivative of U (Lyapunov's direct method with V = H).
pub fn classify(u: &Unperturbed, derivatives: [f64; 4]) -> Stability {
    let tol = DEGENERATE_TOL * u.scale();
    let [_, u2, u3, u4] = derivatives;
    let asymptotic = u.c > 0.0;
    if u2 > tol {
        Stability::Stable {
            asymptotic,
            degenerate: false,
        }
    } else if u2 < -tol {
        Stability::Saddle
    } else if u3.abs() > 1e2 * tol {
        Stability::DegenerateInflection
    } else if u4 > 1e3 * tol {
        Stability::Stable {
            asymptotic,
            degenerate: true,
        }
    } else if u4 < -1e3 * tol {
        Stability::DegenerateMaximum
    } else {
        Stability::Undecided
    }
}

/// Safeguarded Newton for a root of `g` (derivative `dg`) bracketed by [lo, hi] with
/// g(lo)·g(hi) < 0 (Numerical Recipes `rtsafe`).
fn bracketed_root(g: impl Fn(f64) -> f64, dg: impl Fn(f64) -> f64, lo: f64, hi: f64) -> f64 {
    let (glo, ghi) = (g(lo), g(hi));
    if glo == 0.0 {
        return lo;
    }
    if ghi == 0.0 {
        return hi;
    }
    // orient so that g(xl) < 0 < g(xh)
    let (mut xl, mut xh) = if glo < 0.0 { (lo, hi) } else { (hi, lo) };
    let mut x = 0.5 * (lo + hi);
    for _ in 0..200 {
        let (gx, dgx) = (g(x), dg(x));
        if gx == 0.0 {
            return x;
        }
        if gx < 0.0 {
            xl = x;
        } else {
            xh = x;
        }
        let newton = x - gx / dgx;
        let inside = (newton - xl) * (newton - xh) < 0.0;
        let next = if inside && dgx.is_finite() && dgx != 0.0 {
            newton
        } else {
            0.5 * (xl + xh)
        };
        if (next - x).abs() <= 1e-15 * (1.0 + x.abs()) || (xh - xl).abs() <= 4e-16 {
            return next;
        }
        x = next;
    }
    x
}

/// All zeros of F in (−π, π], sorted (docs/model.md §4 equilibrium condition).
pub fn equilibrium_angles(u: &Unperturbed) -> Vec<f64> {
    use std::f64::consts::{PI, TAU};
    let n = GRID_INTERVALS;
    let h = TAU / n as f64;
    // an offset keeps grid points off the symmetric roots 0 and ±π
    let x = |i: usize| -PI + 0.3819660112501051 * h + i as f64 * h;
    let fs: Vec<f64> = (0..n).map(|i| u.force(x(i))).collect();
    let f = |i: usize| fs[i % n];
    let slope = |b: f64| u.force_slope(b);
    let curv = |b: f64| -u.potential_derivatives(b)[2]; // F'' = −U'''
    let tol = 1e-10 * u.scale();
    let mut roots = Vec::new();
    for i in 0..n {
        let (lo, hi) = (x(i), x(i + 1));
        let (flo, fhi) = (f(i), f(i + 1));
        if flo == 0.0 {
            roots.push(lo);
        } else if flo * fhi < 0.0 {
            roots.push(bracketed_root(|b| u.force(b), slope, lo, hi));
        }
        // a local minimum of |F| with no sign change around it: double root or close pair
        let (fm, fp) = (f(i + n - 1), f(i + 1));
        if flo.abs() <= fm.abs() && flo.abs() <= fp.abs() && fm * flo > 0.0 && flo * fp > 0.0 {
            let (a, b) = (x(i) - h, x(i) + h);
            if slope(a) * slope(b) < 0.0 {
                let bc = bracketed_root(slope, curv, a, b);
                let fc = u.force(bc);
                if fc.abs() <= tol {
                    roots.push(bc);
                } else if fc * flo < 0.0 {
                    roots.push(bracketed_root(|b| u.force(b), slope, a, bc));
                    roots.push(bracketed_root(|b| u.force(b), slope, bc, b));
                }
            }
        }
    }
    // wrap to (−π, π], a root a rounding error above −π being the hanging position π
    let mut wrapped: Vec<f64> = roots
        .into_iter()
        .map(|r| {
            let w = wrap_angle(r);
            // multiple roots are found only to ~eps^(1/m): snap to 0 or π when those are roots to
            // rounding (always so for j23 = 0)
            let snap = [0.0, PI, -PI]
                .into_iter()
                .find(|&s| (w - s).abs() < 1e-6 && u.force(s).abs() <= 1e-15 * u.scale());
            match snap {
                Some(s) if s < 0.0 => PI,
                Some(s) => s,
                None if (w + PI).abs() < 1e-12 => PI,
                None => w,
            }
        })
        .collect();
    wrapped.sort_by(|p, q| p.total_cmp(q));
    let mut out: Vec<f64> = Vec::with_capacity(wrapped.len());
    for r in wrapped {
        let dup = out.iter().any(|&q| wrap_angle(r - q).abs() < 1e-8);
        if !dup {
            out.push(r);
        }
    }
    out
}

fn name_of(beta: f64) -> &'static str {
    if beta.abs() < 1e-9 {
        "upright"
    } else if (beta.abs() - std::f64::consts::PI).abs() < 1e-9 {
        "hanging"
    } else {
        "tilted"
    }
}

/// All relative equilibria in (−π, π] with their stability (paper §3, docs/model.md §4).
pub fn relative_equilibria(u: &Unperturbed) -> Vec<Equilibrium> {
    equilibrium_angles(u)
        .into_iter()
        .map(|beta| {
            let derivatives = u.potential_derivatives(beta);
            Equilibrium {
                beta,
                name: name_of(beta),
                potential: u.potential(beta),
                curvature: derivatives[1],
                derivatives,
                stability: classify(u, derivatives),
                eigenvalues: linear_eigenvalues(derivatives[1], u.c),
            }
        })
        .collect()
}

/// The paper's closed-form condition for the upright position (3.9)/(3.13).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct UprightCriterion {
    /// k = aρ²; the condition reads −k > 1.
    pub k: f64,
    /// β = 0 is an equilibrium only when j23 = 0.
    pub applies: bool,
    /// −aρ² > 1 (stable), < 1 (unstable); at = 1 the upright is a quartic maximum of V (unstable).
    pub upright_stable: Option<bool>,
    /// The critical spin ρ* = 1/sqrt(−a) when a < 0 (none when a ≥ 0: spin cannot stabilise).
    pub rho_star: Option<f64>,
    /// A sentence saying which side of the condition the parameters are on.
    pub verdict: String,
}

/// Refuse parameters whose derived quantities overflow (docs/model.md §4, "Relative
/// equilibria"): k = aρ² and ρ² j23 must be finite numbers, or U, U'' and the eigenvalues of
/// every equilibrium would be infinite.
pub fn check_derived(u: &Unperturbed) -> Result<()> {
    let k = u.k();
    let tilt = u.rho * u.rho * u.j23;
    if k.is_finite() && tilt.is_finite() {
        return Ok(());
    }
    Err(Error::Input(format!(
        "rho = {} makes {} not a finite number (a = {}, j23/j11 = {}): the potential U of the \
         relative equilibria overflows; lower rho",
        fmt_num(u.rho),
        if k.is_finite() {
            "ρ² j23"
        } else {
            "k = aρ²"
        },
        fmt_num(u.a),
        fmt_num(u.j23)
    )))
}

/// Which side of (J33 − J22)ω0² > m g0 h, i.e. −aρ² > 1 (paper (3.9)), `params` are on.
pub fn upright_criterion(params: &Params) -> UprightCriterion {
    let a = params.a();
    let k = a * params.rho * params.rho;
    let applies = params.j23 == 0.0;
    let rho_star = (a < 0.0).then(|| 1.0 / (-a).sqrt());
    let upright_stable = applies.then_some(-k > 1.0);
    let star = match rho_star {
        Some(r) => format!(
            "critical spin ρ* = 1/sqrt(−a) = {r:.6} (ρ = {})",
            fmt_num(params.rho)
        ),
        None => format!(
            "a = {} ≥ 0: no spin rate stabilises the upright position",
            fmt_num(a)
        ),
    };
    // −aρ² with six decimals, or a few digits once it is large (k = 1e200 is one short number)
    let minus_k = if k.abs() < 1e6 {
        format!("{:.6}", -k)
    } else {
        fmt_num(-k)
    };
    let verdict = if !applies {
        format!(
            "j23 = {} ≠ 0: β = 0 is not an equilibrium, (3.9) does not apply; {star}",
            fmt_num(params.j23)
        )
    } else if -k > 1.0 {
        format!("−aρ² = {minus_k} > 1: upright stable (3.9); {star}")
    } else if -k < 1.0 {
        format!("−aρ² = {minus_k} < 1: upright unstable (3.13); {star}")
    } else {
        format!("−aρ² = 1: borderline, the upright is a quartic maximum of V (unstable); {star}")
    };
    UprightCriterion {
        k,
        applies,
        upright_stable,
        rho_star,
        verdict,
    }
}
