//! Ensemble RK4: [`LANES`] independent trajectories — each with its own parameters and initial
//! state — advanced together in SIMD lanes (`wide::f64x4`, [`BLOCKS`] vectors side by side so
//! the out-of-order core overlaps their dependency chains).
//!
//! Every lane does exactly the arithmetic of the scalar [`Rk4::step`] with [`NoTorque`]: the same
//! step grid, the same drive coefficients (copied from each lane's own [`Rk4`]: filled once when
//! every lane's stepper tabulates the drive, by the one rule [`drive_is_tabulated`], refilled
//! every period otherwise), the same operation order in f(τ, β, v) (docs/model.md §1) and in
//! the RK4 combination, no fused multiply–adds. The only
//! difference is sin/cos of β, computed by [`simd_math::sin_cos`] instead of `std` (≲ 2 ulp), so
//! lanes agree with the scalar integrator to rounding level on regular orbits and for the first
//! periods of chaotic ones. Lanes are independent: a lane's result does not depend on which other
//! trajectories share its batch, nor on its position in it.
//!
//! Divergence is checked as the scalar [`check_finite`] does (β finite, |v| ≤ [`V_LIMIT`] after
//! every step, through a running max of |v|) but reported at the end of the period; a diverged
//! lane is parked at (0, 0) and its error kept.
//!
//! [`NoTorque`]: crate::integrate::NoTorque
//! [`check_finite`]: crate::integrate::check_finite
//! [`drive_is_tabulated`]: crate::integrate::drive_is_tabulated

use wide::f64x4;

use crate::error::{Error, Result};
use crate::integrate::rk4::{Rk4, Section, V_LIMIT};
use crate::integrate::simd_math;
use crate::model::{Drive, Model};

/// f64x4 vectors integrated side by side.
pub const BLOCKS: usize = 2;
/// Trajectories per ensemble.
pub const LANES: usize = 4 * BLOCKS;

/// The drive coefficients of four lanes at one instant.
#[derive(Debug, Clone, Copy)]
struct DriveX4 {
    g: f64x4,
    m: f64x4,
    z: f64x4,
}

/// The per-lane constants of f and of the RK4 combination, in the form the scalar code computes
/// them (2.0 * a, 2.0 * j23, 0.5 * h, h / 6.0).
#[derive(Debug, Clone, Copy)]
struct LaneConstants {
    two_a: f64x4,
    j12: f64x4,
    j13: f64x4,
    two_j23: f64x4,
    c: f64x4,
    h: f64x4,
    half_h: f64x4,
    sixth_h: f64x4,
}

/// Up to [`LANES`] trajectories on a common step grid (same steps per period and τ0; the step
/// size h may differ per lane, e.g. when η is swept).
#[derive(Debug, Clone)]
pub struct Ensemble {
    /// The scalar stepper of each lane (unused lanes repeat lane 0).
    rks: Vec<Rk4>,
    active: usize,
    steps_per_period: usize,
    periodic: bool,
    consts: [LaneConstants; BLOCKS],
    /// Drive at the start, middle and end of each step of the current period:
    /// index (3·step + stage)·BLOCKS + block.
    table: Vec<DriveX4>,
    beta: [f64x4; BLOCKS],
    v: [f64x4; BLOCKS],
    /// Grid steps taken.
    k: u64,
    /// First divergence of each lane.
    diverged: Vec<Option<Error>>,
}

fn gather<const N: usize>(values: impl Fn(usize) -> f64) -> [f64x4; N] {
    std::array::from_fn(|b| f64x4::from(std::array::from_fn::<f64, 4, _>(|i| values(4 * b + i))))
}

impl Ensemble {
    /// Trajectories for `models` (1 to [`LANES`]) from states `x0`, each on the grid
    /// `Rk4::new(model, section, steps_per_period, tau0)`.
    pub fn new(
        models: &[Model],
        x0: &[[f64; 2]],
        section: Section,
        steps_per_period: usize,
        tau0: f64,
    ) -> Result<Self> {
        if models.is_empty() || models.len() > LANES || models.len() != x0.len() {
            return Err(Error::Input(format!(
                "an ensemble takes 1 to {LANES} models with one initial state each, got {} models \
                 and {} states",
                models.len(),
                x0.len()
            )));
        }
        let active = models.len();
        let lane = |i: usize| if i < active { i } else { 0 };
        let rks: Vec<Rk4> = (0..LANES)
            .map(|i| Rk4::new(models[lane(i)], section, steps_per_period, tau0))
            .collect();
        let periodic = rks[..active].iter().all(Rk4::is_tabulated);
        let consts = std::array::from_fn(|b| {
            let f = |g: &dyn Fn(&Rk4) -> f64| {
                f64x4::from(std::array::from_fn::<f64, 4, _>(|i| g(&rks[4 * b + i])))
            };
            LaneConstants {
                two_a: f(&|r| 2.0 * r.model.a),
                j12: f(&|r| r.model.j12),
                j13: f(&|r| r.model.j13),
                two_j23: f(&|r| 2.0 * r.model.j23),
                c: f(&|r| r.model.params.c),
                h: f(&|r| r.h),
                half_h: f(&|r| 0.5 * r.h),
                sixth_h: f(&|r| r.h / 6.0),
            }
        });
        let n = rks[0].steps_per_period;
        let mut e = Ensemble {
            active,
            steps_per_period: n,
            periodic,
            consts,
            table: Vec::with_capacity(3 * n * BLOCKS),
            beta: gather(|i| x0[lane(i)][0]),
            v: gather(|i| x0[lane(i)][1]),
            k: 0,
            diverged: vec![None; active],
            rks,
        };
        e.fill_table(0);
        Ok(e)
    }

    /// Number of trajectories (active lanes).
    pub fn len(&self) -> usize {
        self.active
    }

    /// Always false: an ensemble has at least one trajectory.
    pub fn is_empty(&self) -> bool {
        self.active == 0
    }

    /// Grid steps taken since τ0.
    pub fn steps_taken(&self) -> u64 {
        self.k
    }

    /// The scalar stepper of lane `i`.
    pub fn rk4(&self, i: usize) -> &Rk4 {
        &self.rks[i]
    }

    /// Drive values of the period starting at grid step `k0`, from each lane's scalar stepper.
    fn fill_table(&mut self, k0: u64) {
        self.table.clear();
        for s in 0..self.steps_per_period as u64 {
            let drives: Vec<[Drive; 3]> = self.rks.iter().map(|r| r.drives(k0 + s)).collect();
            let stages: [Vec<Drive>; 3] =
                std::array::from_fn(|st| drives.iter().map(|d| d[st]).collect());
            for lanes in &stages {
                for d in lanes.chunks(4) {
                    self.table.push(DriveX4 {
                        g: f64x4::from([d[0].g, d[1].g, d[2].g, d[3].g]),
                        m: f64x4::from([d[0].m, d[1].m, d[2].m, d[3].m]),
                        z: f64x4::from([d[0].z, d[1].z, d[2].z, d[3].z]),
                    });
                }
            }
        }
    }

    /// State (β, v) of lane `i`.
    pub fn state(&self, i: usize) -> [f64; 2] {
        [
            self.beta[i / 4].to_array()[i % 4],
            self.v[i / 4].to_array()[i % 4],
        ]
    }

    /// Ok while lane `i` has stayed finite; its divergence error otherwise.
    pub fn status(&self, i: usize) -> Result<()> {
        match &self.diverged[i] {
            None => Ok(()),
            Some(e) => Err(e.clone()),
        }
    }

    /// Whether every lane has diverged (nothing left worth integrating).
    pub fn all_diverged(&self) -> bool {
        self.diverged.iter().all(Option::is_some)
    }

    /// Advance every lane one section period; the states are then read with [`Ensemble::state`].
    pub fn advance_period(&mut self) {
        if !self.periodic && self.k > 0 {
            self.fill_table(self.k);
        }
        let vmax = integrate_period(
            &self.consts,
            &self.table,
            self.steps_per_period,
            &mut self.beta,
            &mut self.v,
        );
        self.k += self.steps_per_period as u64;
        self.check_lanes(vmax);
    }

    /// Advance `periods` section periods.
    pub fn skip_periods(&mut self, periods: usize) {
        for _ in 0..periods {
            self.advance_period();
        }
    }

    /// Record divergence (non-finite β, or |v| beyond [`V_LIMIT`] at some step) and park the lane.
    fn check_lanes(&mut self, vmax: [f64x4; BLOCKS]) {
        for i in 0..self.active {
            let (b, lane) = (i / 4, i % 4);
            let beta = self.beta[b].to_array()[lane];
            let v = self.v[b].to_array()[lane];
            let peak = vmax[b].to_array()[lane];
            let ok = beta.is_finite() && v.abs() <= V_LIMIT && peak <= V_LIMIT;
            if !ok {
                if self.diverged[i].is_none() {
                    self.diverged[i] = Some(Error::Divergence {
                        tau: self.rks[i].tau(self.k),
                        beta,
                        v,
                    });
                }
                self.beta[b].as_array_mut()[lane] = 0.0;
                self.v[b].as_array_mut()[lane] = 0.0;
            }
        }
    }
}

/// f(τ, β, v) for four lanes from sin β, cos β — the operation order of [`Model::accel_sc`].
#[inline(always)]
fn accel(k: &LaneConstants, d: &DriveX4, sb: f64x4, cb: f64x4, v: f64x4) -> f64x4 {
    let b = k.j12 * sb + k.j13 * cb;
    let z = k.two_a * sb * cb - k.two_j23 * (cb * cb - sb * sb);
    d.m * b + d.z * z - k.c * v + d.g * sb
}

/// One period of RK4 steps for all blocks (the arithmetic of [`Rk4::step`]); returns the running
/// max of |v| per lane.
#[inline(never)]
fn integrate_period(
    consts: &[LaneConstants; BLOCKS],
    table: &[DriveX4],
    steps: usize,
    beta: &mut [f64x4; BLOCKS],
    v: &mut [f64x4; BLOCKS],
) -> [f64x4; BLOCKS] {
    let mut vmax = [f64x4::splat(0.0); BLOCKS];
    let zero = [f64x4::splat(0.0); BLOCKS];
    for s in 0..steps {
        let row = &table[3 * s * BLOCKS..3 * (s + 1) * BLOCKS];
        let (d0, d1, d2) = (&row[..BLOCKS], &row[BLOCKS..2 * BLOCKS], &row[2 * BLOCKS..]);
        let (b, vv) = (*beta, *v);
        // stage 1
        let mut k1v = zero;
        for j in 0..BLOCKS {
            let (sb, cb) = simd_math::sin_cos(b[j]);
            k1v[j] = accel(&consts[j], &d0[j], sb, cb, vv[j]);
        }
        let k1b = vv;
        // stage 2
        let (mut k2b, mut k2v) = (zero, zero);
        for j in 0..BLOCKS {
            let hh = consts[j].half_h;
            let (b2, v2) = (b[j] + hh * k1b[j], vv[j] + hh * k1v[j]);
            let (sb, cb) = simd_math::sin_cos(b2);
            k2b[j] = v2;
            k2v[j] = accel(&consts[j], &d1[j], sb, cb, v2);
        }
        // stage 3
        let (mut k3b, mut k3v) = (zero, zero);
        for j in 0..BLOCKS {
            let hh = consts[j].half_h;
            let (b3, v3) = (b[j] + hh * k2b[j], vv[j] + hh * k2v[j]);
            let (sb, cb) = simd_math::sin_cos(b3);
            k3b[j] = v3;
            k3v[j] = accel(&consts[j], &d1[j], sb, cb, v3);
        }
        // stage 4 and the combination
        for j in 0..BLOCKS {
            let k = &consts[j];
            let (b4, v4) = (b[j] + k.h * k3b[j], vv[j] + k.h * k3v[j]);
            let (sb, cb) = simd_math::sin_cos(b4);
            let k4b = v4;
            let k4v = accel(k, &d2[j], sb, cb, v4);
            let two = f64x4::splat(2.0);
            beta[j] = b[j] + k.sixth_h * (k1b[j] + two * k2b[j] + two * k3b[j] + k4b);
            v[j] = vv[j] + k.sixth_h * (k1v[j] + two * k2v[j] + two * k3v[j] + k4v);
            vmax[j] = vmax[j].max(v[j].abs());
        }
    }
    vmax
}

/// Section points of many trajectories: for each (model, x0), `count` points after `transient`
/// periods (β unwrapped), or the lane's divergence error. Trajectories are taken [`LANES`] at a
/// time; the result does not depend on the grouping.
pub fn ensemble_section_points(
    models: &[Model],
    x0: &[[f64; 2]],
    section: Section,
    steps_per_period: usize,
    tau0: f64,
    transient: usize,
    count: usize,
) -> Result<Vec<Result<Vec<[f64; 2]>>>> {
    let mut out = Vec::with_capacity(models.len());
    for (ms, xs) in models.chunks(LANES).zip(x0.chunks(LANES)) {
        out.extend(batch_section_points(
            ms,
            xs,
            section,
            steps_per_period,
            tau0,
            transient,
            count,
        )?);
    }
    Ok(out)
}

/// Section points of one batch of at most [`LANES`] trajectories.
pub fn batch_section_points(
    models: &[Model],
    x0: &[[f64; 2]],
    section: Section,
    steps_per_period: usize,
    tau0: f64,
    transient: usize,
    count: usize,
) -> Result<Vec<Result<Vec<[f64; 2]>>>> {
    let mut e = Ensemble::new(models, x0, section, steps_per_period, tau0)?;
    let mut pts = vec![Vec::with_capacity(count); models.len()];
    for _ in 0..transient {
        if e.all_diverged() {
            break;
        }
        e.advance_period();
    }
    for _ in 0..count {
        if e.all_diverged() {
            break;
        }
        e.advance_period();
        for (i, p) in pts.iter_mut().enumerate() {
            p.push(e.state(i));
        }
    }
    Ok(pts
        .into_iter()
        .enumerate()
        .map(|(i, p)| e.status(i).map(|()| p))
        .collect())
}
