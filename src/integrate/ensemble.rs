//! Ensemble RK4: [`LANES`] independent trajectories — each with its own parameters and initial
//! state — advanced together in SIMD lanes, several vectors side by side so that the
//! out-of-order core overlaps their dependency chains (4 × 8 lanes with AVX-512, 8 × 4 lanes
//! with AVX2 or the portable `wide::f64x4`; the kernel is picked at run time, [`Kernel`]).
//!
//! Every lane does exactly the arithmetic of the scalar [`Rk4::step`] with [`NoTorque`]: the same
//! step grid, the same drive coefficients (copied from each lane's own [`Rk4`]: filled once when
//! every lane's stepper tabulates the drive, by the one rule [`drive_is_tabulated`], refilled
//! every period otherwise), the same operation order in f(τ, β, v) (docs/model.md §1) and in
//! the RK4 combination, no fused multiply–adds. The only
//! difference is sin/cos of β, computed by [`simd_math::sin_cos_v`] instead of `std` (≲ 2 ulp),
//! so lanes agree with the scalar integrator to rounding level on regular orbits and for the
//! first periods of chaotic ones. The AVX-512 and AVX2 kernels give the same bits. Lanes are
//! independent: a lane's result does not depend on which other trajectories share its batch,
//! nor on its position in it.
//!
//! Divergence is checked as the scalar [`check_finite`] does (|β| ≤ [`BETA_LIMIT`] at the end of
//! the period, |v| ≤ [`V_LIMIT`] after every step, through a running max of |v|) but reported at the end of the period; a diverged
//! lane is parked at (0, 0) and its error kept.
//!
//! [`NoTorque`]: crate::integrate::NoTorque
//! [`check_finite`]: crate::integrate::check_finite
//! [`drive_is_tabulated`]: crate::integrate::drive_is_tabulated

use wide::f64x4;

use crate::error::{Error, Result};
use crate::integrate::rk4::{check_finite, Rk4, Section, BETA_LIMIT, V_LIMIT};
use crate::integrate::simd_math::sin_cos_v;
pub use crate::integrate::simd_vec::Kernel;
use crate::integrate::simd_vec::SimdF64;
#[cfg(target_arch = "x86_64")]
use crate::integrate::simd_vec::{Avx2, Avx512};
use crate::model::Model;

/// Trajectories per ensemble.
pub const LANES: usize = 32;

/// Values of one quantity for every lane, aligned for vector loads.
#[derive(Debug, Clone, Copy)]
#[repr(C, align(64))]
pub(crate) struct LaneArray(pub [f64; LANES]);

impl LaneArray {
    pub(crate) fn from_fn(f: impl FnMut(usize) -> f64) -> Self {
        LaneArray(std::array::from_fn(f))
    }

    /// Block `j` of vectors of `V::WIDTH` lanes.
    #[inline(always)]
    pub(crate) fn get<V: SimdF64>(&self, j: usize) -> V {
        debug_assert!((j + 1) * V::WIDTH <= LANES);
        // SAFETY: the kernels only ask for blocks j < LANES / WIDTH
        unsafe { V::load(self.0.as_ptr().add(j * V::WIDTH)) }
    }

    #[inline(always)]
    pub(crate) fn set<V: SimdF64>(&mut self, j: usize, x: V) {
        debug_assert!((j + 1) * V::WIDTH <= LANES);
        // SAFETY: as in `get`
        unsafe { x.store(self.0.as_mut_ptr().add(j * V::WIDTH)) }
    }
}

/// The per-lane constants of f, ∂f/∂β and of the RK4 combination, in the form the scalar code
/// computes them (2.0 * a, 2.0 * j23, 0.5 * h, h / 6.0).
#[derive(Debug, Clone)]
pub(crate) struct LaneConstants {
    pub a: LaneArray,
    pub two_a: LaneArray,
    pub j12: LaneArray,
    pub j13: LaneArray,
    pub two_j23: LaneArray,
    pub c: LaneArray,
    pub h: LaneArray,
    pub half_h: LaneArray,
    pub sixth_h: LaneArray,
}

/// Bytes of one ensemble's drive table per RK4 step of the period (three stages × (g, m, z) ×
/// [`LANES`] f64): an ensemble holds `steps_per_period` of them.
pub const DRIVE_TABLE_BYTES_PER_STEP: usize = 9 * LANES * std::mem::size_of::<f64>();

/// Drive coefficients (g, m, z) at the start (0), middle (1) or end (2) of each step of one
/// period, every lane: value (3·(3·step + stage) + field)·LANES + lane.
#[derive(Debug, Clone)]
pub(crate) struct DriveTable(Vec<f64>);

impl DriveTable {
    /// Rows for `steps` steps from grid step `k0` of each lane's stepper.
    fn fill(&mut self, rks: &[Rk4], steps: usize, k0: u64) {
        self.0.clear();
        self.0.resize(9 * LANES * steps, 0.0);
        for (lane, rk) in rks.iter().enumerate() {
            for s in 0..steps {
                for (stage, d) in rk.drives(k0 + s as u64).iter().enumerate() {
                    let at = |field: usize| (3 * (3 * s + stage) + field) * LANES + lane;
                    self.0[at(0)] = d.g;
                    self.0[at(1)] = d.m;
                    self.0[at(2)] = d.z;
                }
            }
        }
    }

    /// Whether the table covers `steps` steps.
    pub(crate) fn covers(&self, steps: usize) -> bool {
        self.0.len() >= 9 * LANES * steps
    }

    /// (g, m, z) of block `j` at `stage` of step `s`.
    ///
    /// # Safety
    /// `s` must be below the steps the table was filled for, `j` below LANES / WIDTH.
    #[inline(always)]
    pub(crate) unsafe fn drive<V: SimdF64>(&self, s: usize, stage: usize, j: usize) -> [V; 3] {
        let p = unsafe {
            self.0
                .as_ptr()
                .add(3 * (3 * s + stage) * LANES + j * V::WIDTH)
        };
        // SAFETY: within the row of step s (the caller's contract)
        unsafe { [V::load(p), V::load(p.add(LANES)), V::load(p.add(2 * LANES))] }
    }
}

/// What every ensemble shares: the lanes' steppers on one step grid (same steps per period and
/// τ0; the step size h may differ per lane, e.g. when η is swept), their constants, the drive
/// table of the current period, the step count and each lane's divergence.
#[derive(Debug, Clone)]
pub(crate) struct Lanes {
    /// The scalar stepper of each lane (unused lanes repeat lane 0).
    pub rks: Vec<Rk4>,
    pub active: usize,
    pub steps_per_period: usize,
    periodic: bool,
    pub consts: LaneConstants,
    pub table: DriveTable,
    /// Grid steps taken.
    pub k: u64,
    /// First divergence of each lane.
    pub diverged: Vec<Option<Error>>,
    pub kernel: Kernel,
}

impl Lanes {
    /// Lanes for `models` (1 to [`LANES`]) with `states` initial states, each on the grid
    /// `Rk4::new(model, section, steps_per_period, tau0)`.
    pub(crate) fn new(
        models: &[Model],
        states: usize,
        section: Section,
        steps_per_period: usize,
        tau0: f64,
    ) -> Result<Self> {
        if models.is_empty() || models.len() > LANES || models.len() != states {
            return Err(Error::Input(format!(
                "an ensemble takes 1 to {LANES} models with one initial state each, got {} models \
                 and {states} states",
                models.len(),
            )));
        }
        let rks: Vec<Rk4> = models
            .iter()
            .map(|m| Rk4::new(*m, section, steps_per_period, tau0))
            .collect();
        Lanes::from_steppers(&rks)
    }

    /// Lanes for the scalar steppers `rks` (1 to [`LANES`], one initial state each), which must
    /// share the step grid: the same steps per period and τ0.
    pub(crate) fn from_steppers(steppers: &[Rk4]) -> Result<Self> {
        let first = steppers.first().ok_or_else(|| {
            Error::Input(format!("an ensemble takes 1 to {LANES} steppers, got 0"))
        })?;
        if steppers.len() > LANES
            || steppers
                .iter()
                .any(|r| r.steps_per_period != first.steps_per_period || r.tau0 != first.tau0)
        {
            return Err(Error::Input(format!(
                "an ensemble takes 1 to {LANES} steppers on one step grid (steps per period, \
                 tau0), got {}",
                steppers.len()
            )));
        }
        let active = steppers.len();
        let rks: Vec<Rk4> = (0..LANES)
            .map(|i| steppers[Lanes::source(active, i)].clone())
            .collect();
        let periodic = rks[..active].iter().all(Rk4::is_tabulated);
        let f = |g: &dyn Fn(&Rk4) -> f64| LaneArray::from_fn(|i| g(&rks[i]));
        let consts = LaneConstants {
            a: f(&|r| r.model.a),
            two_a: f(&|r| 2.0 * r.model.a),
            j12: f(&|r| r.model.j12),
            j13: f(&|r| r.model.j13),
            two_j23: f(&|r| 2.0 * r.model.j23),
            c: f(&|r| r.model.params.c),
            h: f(&|r| r.h),
            half_h: f(&|r| 0.5 * r.h),
            sixth_h: f(&|r| r.h / 6.0),
        };
        let n = rks[0].steps_per_period;
        let mut table = DriveTable(Vec::new());
        table.fill(&rks, n, 0);
        Ok(Lanes {
            active,
            steps_per_period: n,
            periodic,
            consts,
            table,
            k: 0,
            diverged: vec![None; active],
            kernel: Kernel::detect(),
            rks,
        })
    }

    /// The trajectory lane `i` repeats (unused lanes repeat lane 0).
    pub(crate) fn source(active: usize, i: usize) -> usize {
        if i < active {
            i
        } else {
            0
        }
    }

    /// β and v of every lane at the start: lane i from `x0[i]`, unused lanes from `x0[0]`.
    pub(crate) fn start(&self, x0: &[[f64; 2]]) -> [LaneArray; 2] {
        let at = |c: usize| LaneArray::from_fn(|i| x0[Lanes::source(self.active, i)][c]);
        [at(0), at(1)]
    }

    /// Choose the kernel (the detected one by default); Err if this CPU cannot run it.
    pub(crate) fn set_kernel(&mut self, kernel: Kernel) -> Result<()> {
        if !kernel.is_available() {
            return Err(Error::Input(format!(
                "kernel: this CPU cannot run the {} kernel",
                kernel.name()
            )));
        }
        self.kernel = kernel;
        Ok(())
    }

    /// Make the drive table hold the period about to be integrated.
    pub(crate) fn prepare_period(&mut self) {
        if !self.periodic && self.k > 0 {
            self.table.fill(&self.rks, self.steps_per_period, self.k);
        }
    }

    /// After a period: record divergence (|β| beyond [`BETA_LIMIT`], or |v| beyond the step's
    /// [`Rk4::speed_limit`] at some step) and park the lane at (0, 0); returns whether any lane
    /// was parked.
    pub(crate) fn finish_period(
        &mut self,
        beta: &mut LaneArray,
        v: &mut LaneArray,
        vmax: &LaneArray,
    ) -> bool {
        self.k += self.steps_per_period as u64;
        let mut parked = false;
        for i in 0..self.active {
            let rk = &self.rks[i];
            let fast = vmax.0[i] > rk.speed_limit();
            let ok = beta.0[i].abs() <= BETA_LIMIT && v.0[i].abs() <= V_LIMIT && !fast;
            if !ok {
                if self.diverged[i].is_none() {
                    let (tau, x) = (rk.tau(self.k), [beta.0[i], v.0[i]]);
                    self.diverged[i] = Some(match check_finite(tau, x) {
                        Err(e) => e,
                        Ok(()) => rk.too_fast(tau, [x[0], vmax.0[i]]),
                    });
                }
                beta.0[i] = 0.0;
                v.0[i] = 0.0;
                parked = true;
            }
        }
        parked
    }

    /// Ok while lane `i` has stayed finite; its divergence error otherwise.
    pub(crate) fn status(&self, i: usize) -> Result<()> {
        match &self.diverged[i] {
            None => Ok(()),
            Some(e) => Err(e.clone()),
        }
    }
}

/// Up to [`LANES`] trajectories on a common step grid (same steps per period and τ0; the step
/// size h may differ per lane, e.g. when η is swept).
#[derive(Debug, Clone)]
pub struct Ensemble {
    lanes: Lanes,
    beta: LaneArray,
    v: LaneArray,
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
        let lanes = Lanes::new(models, x0.len(), section, steps_per_period, tau0)?;
        let [beta, v] = lanes.start(x0);
        Ok(Ensemble { beta, v, lanes })
    }

    /// Trajectories on the scalar steppers `rks` (1 to [`LANES`], sharing steps per period and
    /// τ0) from states `x0`, one per stepper: each lane is that stepper's trajectory.
    pub fn from_steppers(rks: &[Rk4], x0: &[[f64; 2]]) -> Result<Self> {
        if rks.len() != x0.len() {
            return Err(Error::Input(format!(
                "an ensemble takes one initial state per stepper, got {} states for {} steppers",
                x0.len(),
                rks.len()
            )));
        }
        let lanes = Lanes::from_steppers(rks)?;
        let [beta, v] = lanes.start(x0);
        Ok(Ensemble { beta, v, lanes })
    }

    /// Run on `kernel` instead of the detected one (Err if this CPU cannot run it).
    pub fn with_kernel(mut self, kernel: Kernel) -> Result<Self> {
        self.lanes.set_kernel(kernel)?;
        Ok(self)
    }

    /// The kernel the lanes run on.
    pub fn kernel(&self) -> Kernel {
        self.lanes.kernel
    }

    /// Number of trajectories (active lanes).
    pub fn len(&self) -> usize {
        self.lanes.active
    }

    /// Always false: an ensemble has at least one trajectory.
    pub fn is_empty(&self) -> bool {
        self.lanes.active == 0
    }

    /// Grid steps taken since τ0.
    pub fn steps_taken(&self) -> u64 {
        self.lanes.k
    }

    /// The scalar stepper of lane `i`.
    pub fn rk4(&self, i: usize) -> &Rk4 {
        &self.lanes.rks[i]
    }

    /// State (β, v) of lane `i`.
    pub fn state(&self, i: usize) -> [f64; 2] {
        [self.beta.0[i], self.v.0[i]]
    }

    /// Ok while lane `i` has stayed finite; its divergence error otherwise.
    pub fn status(&self, i: usize) -> Result<()> {
        self.lanes.status(i)
    }

    /// Restart lane `i` (< [`Ensemble::len`]) from state `x` at the current period boundary,
    /// forgetting its divergence: on a section map that repeats every period this is a new
    /// trajectory from `x`, so a lane whose trajectory is done can take the next one.
    pub fn set_state(&mut self, i: usize, x: [f64; 2]) {
        self.beta.0[i] = x[0];
        self.v.0[i] = x[1];
        self.lanes.diverged[i] = None;
    }

    /// Whether every lane has diverged (nothing left worth integrating).
    pub fn all_diverged(&self) -> bool {
        self.lanes.diverged.iter().all(Option::is_some)
    }

    /// Advance every lane one section period; the states are then read with [`Ensemble::state`].
    pub fn advance_period(&mut self) {
        let l = &mut self.lanes;
        l.prepare_period();
        let vmax = integrate_period(
            l.kernel,
            &l.consts,
            &l.table,
            l.steps_per_period,
            &mut self.beta,
            &mut self.v,
        );
        l.finish_period(&mut self.beta, &mut self.v, &vmax);
    }

    /// Advance `periods` section periods.
    pub fn skip_periods(&mut self, periods: usize) {
        for _ in 0..periods {
            self.advance_period();
        }
    }
}

/// f(τ, β, v) for block `j` from sin β, cos β and the drive (g, m, z) — the operation order of
/// [`Model::accel_sc`] (docs/model.md §1).
#[inline(always)]
pub(crate) fn accel<V: SimdF64>(
    k: &LaneConstants,
    j: usize,
    [g, m, z]: [V; 3],
    sb: V,
    cb: V,
    v: V,
) -> V {
    let b = k.j12.get::<V>(j) * sb + k.j13.get::<V>(j) * cb;
    let zz = k.two_a.get::<V>(j) * sb * cb - k.two_j23.get::<V>(j) * (cb * cb - sb * sb);
    m * b + z * zz - k.c.get::<V>(j) * v + g * sb
}

/// One period of RK4 steps on the chosen kernel; returns the running max of |v| per lane.
pub(crate) fn integrate_period(
    kernel: Kernel,
    consts: &LaneConstants,
    table: &DriveTable,
    steps: usize,
    beta: &mut LaneArray,
    v: &mut LaneArray,
) -> LaneArray {
    assert!(table.covers(steps), "drive table shorter than the period");
    let (k, t) = (consts, table);
    match kernel {
        // SAFETY: the kernel is only chosen when the CPU has its features (Kernel::is_available),
        // and the table covers `steps` steps
        #[cfg(target_arch = "x86_64")]
        Kernel::Avx512 => unsafe { period_avx512(k, t, steps, beta, v) },
        #[cfg(target_arch = "x86_64")]
        Kernel::Avx2 => unsafe { period_avx2(k, t, steps, beta, v) },
        // SAFETY: the table covers `steps` steps
        _ => unsafe { period_kernel::<f64x4, { LANES / 4 }>(k, t, steps, beta, v) },
    }
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx512f")]
unsafe fn period_avx512(
    k: &LaneConstants,
    t: &DriveTable,
    steps: usize,
    beta: &mut LaneArray,
    v: &mut LaneArray,
) -> LaneArray {
    // SAFETY: the caller's contract
    unsafe { period_kernel::<Avx512, { LANES / 8 }>(k, t, steps, beta, v) }
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2,fma")]
unsafe fn period_avx2(
    k: &LaneConstants,
    t: &DriveTable,
    steps: usize,
    beta: &mut LaneArray,
    v: &mut LaneArray,
) -> LaneArray {
    // SAFETY: the caller's contract
    unsafe { period_kernel::<Avx2, { LANES / 4 }>(k, t, steps, beta, v) }
}

/// One period of RK4 steps for all `B` blocks of `V` (the arithmetic of [`Rk4::step`]), each
/// stage done for every block before the next so that the blocks' chains overlap.
///
/// # Safety
/// The table must cover `steps` steps and `B · V::WIDTH` must be [`LANES`].
#[inline(always)]
unsafe fn period_kernel<V: SimdF64, const B: usize>(
    k: &LaneConstants,
    table: &DriveTable,
    steps: usize,
    beta: &mut LaneArray,
    v: &mut LaneArray,
) -> LaneArray {
    debug_assert_eq!(B * V::WIDTH, LANES);
    // plain loops, no `array::from_fn`: its closures would be compiled without the target
    // features of the kernel's entry point
    let zero = V::splat(0.0);
    let (mut b, mut vv, mut vmax) = ([zero; B], [zero; B], [zero; B]);
    for j in 0..B {
        b[j] = beta.get(j);
        vv[j] = v.get(j);
    }
    let two = V::splat(2.0);
    for s in 0..steps {
        // SAFETY: s < steps, j < B (the caller's contract)
        let d = |stage: usize, j: usize| unsafe { table.drive::<V>(s, stage, j) };
        // stage 1 (k1b = v)
        let mut k1v = [zero; B];
        for j in 0..B {
            let (sb, cb) = sin_cos_v(b[j]);
            k1v[j] = accel(k, j, d(0, j), sb, cb, vv[j]);
        }
        // stage 2
        let mut k2 = [(two, two); B];
        for j in 0..B {
            let hh = k.half_h.get::<V>(j);
            let (b2, v2) = (b[j] + hh * vv[j], vv[j] + hh * k1v[j]);
            let (sb, cb) = sin_cos_v(b2);
            k2[j] = (v2, accel(k, j, d(1, j), sb, cb, v2));
        }
        // stage 3
        let mut k3 = [(two, two); B];
        for j in 0..B {
            let hh = k.half_h.get::<V>(j);
            let (b3, v3) = (b[j] + hh * k2[j].0, vv[j] + hh * k2[j].1);
            let (sb, cb) = sin_cos_v(b3);
            k3[j] = (v3, accel(k, j, d(1, j), sb, cb, v3));
        }
        // stage 4 and the combination
        for j in 0..B {
            let h = k.h.get::<V>(j);
            let (b4, v4) = (b[j] + h * k3[j].0, vv[j] + h * k3[j].1);
            let (sb, cb) = sin_cos_v(b4);
            let k4v = accel(k, j, d(2, j), sb, cb, v4);
            let sixth = k.sixth_h.get::<V>(j);
            b[j] = b[j] + sixth * (vv[j] + two * k2[j].0 + two * k3[j].0 + v4);
            vv[j] = vv[j] + sixth * (k1v[j] + two * k2[j].1 + two * k3[j].1 + k4v);
            vmax[j] = vmax[j].max(vv[j].abs());
        }
    }
    let mut out = LaneArray([0.0; LANES]);
    for j in 0..B {
        beta.set(j, b[j]);
        v.set(j, vv[j]);
        out.set(j, vmax[j]);
    }
    out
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
