//! Periodic solutions (docs/model.md §4, paper §4 and Figure 2): incremental harmonic balance
//! ([`ihb`]), pseudo-arclength continuation ([`continuation`]), Floquet stability
//! ([`floquet`]), shooting as an independent check ([`shooting`]), two-parameter continuation
//! of folds and period doublings ([`bifurcation_curve`]) and the period-doubling cascade
//! ([`cascade`]).

pub mod bifurcation_curve;
pub mod cascade;
pub mod continuation;
pub mod floquet;
pub mod ihb;
pub mod overlay;
pub mod shooting;
pub mod skeleton;

pub use continuation::{
    continue_branch, switch_period_doubling, BifurcationEvent, Branch, BranchPoint,
    ContinuationConfig, EventKind,
};
pub use floquet::{floquet_hb, Floquet, Stability};
pub use ihb::{guess_from_simulation, HarmonicBalance, HbConfig, HbOrbit};
pub use overlay::{ihb_overlay, OrbitOverlay};
pub use shooting::{shoot, ShootingConfig, ShootingOrbit};
