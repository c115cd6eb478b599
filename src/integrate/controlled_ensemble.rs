//! The pendulum under a stateless control law in SIMD lanes: [`LANES`] trajectories, each with
//! its own model, initial state and law parameters, x' = (v, f(τ, β, v) + u(τ, β, v)) with u
//! switched on at τ ≥ start (docs/model.md §5), on the ensemble's kernel.
//!
//! Each lane does the arithmetic of [`Rk4::step_with`] on [`Pendulum`] with the law as its
//! torque, gated as [`Gated`] gates it: the same step grid and stage times τk, τk + h/2, τk + h
//! (computed as [`Rk4::tau`] computes them), the same drive coefficients (the ensemble's table),
//! f(τ, β, v) + u in the scalar order. The laws are
//! - constant torque u = T0 (paper §9 (1)), bit for bit the scalar law;
//! - periodic torque u = γ2 sin(Ωτ) (paper equation (9.1)), with sin from [`sin_cos_v`]
//!   (≲ 2 ulp of `std`), so lanes agree with the scalar law to rounding.
//!
//! Every period also gives each lane's control effort of that period as the scalar
//! `EffortMeter` records it: Σu², max |u| and the count of the grid points with the control on,
//! u taken at the start of each step.
//!
//! [`Pendulum`]: crate::integrate::Pendulum
//! [`Gated`]: crate::control::Gated
//! [`Rk4::step_with`]: crate::integrate::Rk4::step_with
//! [`Rk4::tau`]: crate::integrate::Rk4::tau

use wide::f64x4;

use crate::error::{Error, Result};
use crate::integrate::ensemble::{
    accel, DriveTable, Kernel, LaneArray, LaneConstants, Lanes, LANES,
};
use crate::integrate::rk4::Section;
use crate::integrate::simd_math::sin_cos_v;
use crate::integrate::simd_vec::SimdF64;
#[cfg(target_arch = "x86_64")]
use crate::integrate::simd_vec::{Avx2, Avx512};
use crate::model::Model;

/// A stateless law for every lane (one value per trajectory in each vector), switched on at
/// τ ≥ `start`.
#[derive(Debug, Clone, PartialEq)]
pub enum LaneLaw {
    /// u = 0.
    None,
    /// u = T0.
    Constant { t0: Vec<f64>, start: Vec<f64> },
    /// u = γ2 sin(Ωτ).
    Periodic {
        gamma2: Vec<f64>,
        omega: Vec<f64>,
        start: Vec<f64>,
    },
}

/// Which law the lanes run (the kernel is specialised per law).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum LawKind {
    None,
    Constant,
    Periodic,
}

/// The law's parameters per lane: (T0 or γ2, Ω, start).
#[derive(Debug, Clone)]
struct LawLanes {
    kind: LawKind,
    p0: LaneArray,
    p1: LaneArray,
    start: LaneArray,
}

impl LawLanes {
    fn new(law: &LaneLaw, active: usize) -> Result<Self> {
        let lanes = |name: &str, x: &[f64]| -> Result<LaneArray> {
            if x.len() != active {
                return Err(Error::Input(format!(
                    "a controlled ensemble needs one {name} per trajectory, got {} for {active}",
                    x.len()
                )));
            }
            Ok(LaneArray::from_fn(|i| x[Lanes::source(active, i)]))
        };
        let zero = LaneArray([0.0; LANES]);
        Ok(match law {
            LaneLaw::None => LawLanes {
                kind: LawKind::None,
                p0: zero,
                p1: zero,
                start: LaneArray([f64::INFINITY; LANES]),
            },
            LaneLaw::Constant { t0, start } => LawLanes {
                kind: LawKind::Constant,
                p0: lanes("T0", t0)?,
                p1: zero,
                start: lanes("start", start)?,
            },
            LaneLaw::Periodic {
                gamma2,
                omega,
                start,
            } => LawLanes {
                kind: LawKind::Periodic,
                p0: lanes("gamma2", gamma2)?,
                p1: lanes("Omega", omega)?,
                start: lanes("start", start)?,
            },
        })
    }
}

/// One period's control effort of every lane: Σu², max |u| and the number of grid points with
/// the control on.
#[derive(Debug, Clone)]
struct EffortLanes {
    sum_sq: LaneArray,
    max: LaneArray,
    count: LaneArray,
}

/// Up to [`LANES`] controlled trajectories on a common step grid.
#[derive(Debug, Clone)]
pub struct ControlledEnsemble {
    lanes: Lanes,
    law: LawLanes,
    beta: LaneArray,
    v: LaneArray,
    effort: EffortLanes,
}

impl ControlledEnsemble {
    /// Trajectories for `models` (1 to [`LANES`]) from states `x0` under `law` (one parameter
    /// value per trajectory), each on the grid `Rk4::new(model, section, steps_per_period, tau0)`.
    pub fn new(
        models: &[Model],
        x0: &[[f64; 2]],
        law: &LaneLaw,
        section: Section,
        steps_per_period: usize,
        tau0: f64,
    ) -> Result<Self> {
        let lanes = Lanes::new(models, x0.len(), section, steps_per_period, tau0)?;
        let [beta, v] = lanes.start(x0);
        let zero = LaneArray([0.0; LANES]);
        Ok(ControlledEnsemble {
            law: LawLanes::new(law, lanes.active)?,
            beta,
            v,
            lanes,
            effort: EffortLanes {
                sum_sq: zero,
                max: zero,
                count: zero,
            },
        })
    }

    /// Run on `kernel` instead of the detected one (Err if this CPU cannot run it).
    pub fn with_kernel(mut self, kernel: Kernel) -> Result<Self> {
        self.lanes.set_kernel(kernel)?;
        Ok(self)
    }

    /// Number of trajectories (active lanes).
    pub fn len(&self) -> usize {
        self.lanes.active
    }

    /// Always false: an ensemble has at least one trajectory.
    pub fn is_empty(&self) -> bool {
        self.lanes.active == 0
    }

    /// The scalar stepper of lane `i`.
    pub fn rk4(&self, i: usize) -> &crate::integrate::Rk4 {
        &self.lanes.rks[i]
    }

    /// State (β, v) of lane `i`.
    pub fn state(&self, i: usize) -> [f64; 2] {
        [self.beta.0[i], self.v.0[i]]
    }

    /// Set the state of lane `i` (< [`ControlledEnsemble::len`]) at the current step, keeping
    /// its divergence record (the second trajectory of the two-trajectory method moves this way).
    pub fn set_state(&mut self, i: usize, x: [f64; 2]) {
        self.beta.0[i] = x[0];
        self.v.0[i] = x[1];
    }

    /// Ok while lane `i` has stayed finite; its divergence error otherwise.
    pub fn status(&self, i: usize) -> Result<()> {
        self.lanes.status(i)
    }

    /// Whether every lane has diverged.
    pub fn all_diverged(&self) -> bool {
        self.lanes.diverged.iter().all(Option::is_some)
    }

    /// Lane `i`'s effort over the last period: [Σu², max |u|, grid points with the control on].
    pub fn period_effort(&self, i: usize) -> [f64; 3] {
        let e = &self.effort;
        [e.sum_sq.0[i], e.max.0[i], e.count.0[i]]
    }

    /// Advance every lane one section period.
    pub fn advance_period(&mut self) {
        let l = &mut self.lanes;
        l.prepare_period();
        let tau0 = l.rks[0].tau0;
        let run = PeriodRun {
            consts: &l.consts,
            table: &l.table,
            law: &self.law,
            steps: l.steps_per_period,
            k0: l.k,
            tau0,
        };
        let vmax = controlled_period(
            l.kernel,
            &run,
            &mut self.beta,
            &mut self.v,
            &mut self.effort,
        );
        l.finish_period(&mut self.beta, &mut self.v, &vmax);
    }
}

/// What one period of the controlled kernel reads.
struct PeriodRun<'a> {
    consts: &'a LaneConstants,
    table: &'a DriveTable,
    law: &'a LawLanes,
    steps: usize,
    /// Grid step at the start of the period.
    k0: u64,
    tau0: f64,
}

fn controlled_period(
    kernel: Kernel,
    run: &PeriodRun,
    beta: &mut LaneArray,
    v: &mut LaneArray,
    effort: &mut EffortLanes,
) -> LaneArray {
    assert!(
        run.table.covers(run.steps),
        "drive table shorter than the period"
    );
    match kernel {
        // SAFETY: the kernel is only chosen when the CPU has its features (Kernel::is_available),
        // and the table covers the period's steps
        #[cfg(target_arch = "x86_64")]
        Kernel::Avx512 => unsafe { controlled_avx512(run, beta, v, effort) },
        #[cfg(target_arch = "x86_64")]
        Kernel::Avx2 => unsafe { controlled_avx2(run, beta, v, effort) },
        // SAFETY: the table covers the period's steps
        _ => unsafe { dispatch_law::<f64x4, { LANES / 4 }>(run, beta, v, effort) },
    }
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx512f")]
unsafe fn controlled_avx512(
    run: &PeriodRun,
    beta: &mut LaneArray,
    v: &mut LaneArray,
    effort: &mut EffortLanes,
) -> LaneArray {
    // SAFETY: the caller's contract
    unsafe { dispatch_law::<Avx512, { LANES / 8 }>(run, beta, v, effort) }
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2,fma")]
unsafe fn controlled_avx2(
    run: &PeriodRun,
    beta: &mut LaneArray,
    v: &mut LaneArray,
    effort: &mut EffortLanes,
) -> LaneArray {
    // SAFETY: the caller's contract
    unsafe { dispatch_law::<Avx2, { LANES / 4 }>(run, beta, v, effort) }
}

/// The kernel specialised to the lanes' law.
///
/// # Safety
/// As [`controlled_kernel`].
#[inline(always)]
unsafe fn dispatch_law<V: SimdF64, const B: usize>(
    run: &PeriodRun,
    beta: &mut LaneArray,
    v: &mut LaneArray,
    effort: &mut EffortLanes,
) -> LaneArray {
    // SAFETY: the caller's contract
    unsafe {
        match run.law.kind {
            LawKind::None => controlled_kernel::<V, B, 0>(run, beta, v, effort),
            LawKind::Constant => controlled_kernel::<V, B, 1>(run, beta, v, effort),
            LawKind::Periodic => controlled_kernel::<V, B, 2>(run, beta, v, effort),
        }
    }
}

/// u of law `L` (0 none, 1 constant, 2 periodic) for block `j` at time `tau`, gated by start.
#[inline(always)]
fn torque<V: SimdF64, const L: u8>(law: &LawLanes, j: usize, tau: V) -> V {
    let zero = V::splat(0.0);
    let u = match L {
        0 => return zero,
        1 => law.p0.get::<V>(j),
        _ => law.p0.get::<V>(j) * sin_cos_v(law.p1.get::<V>(j) * tau).0,
    };
    tau.select_ge(law.start.get::<V>(j), u, zero)
}

/// One period of RK4 steps of the controlled pendulum for all `B` blocks of `V` (the arithmetic
/// of [`Rk4::step_with`](crate::integrate::Rk4::step_with) on the pendulum with a gated torque),
/// each stage done for every block before the next; the effort of the period into `effort`.
///
/// # Safety
/// The table must cover `run.steps` steps and `B · V::WIDTH` must be [`LANES`].
#[inline(always)]
unsafe fn controlled_kernel<V: SimdF64, const B: usize, const L: u8>(
    run: &PeriodRun,
    beta: &mut LaneArray,
    v: &mut LaneArray,
    effort: &mut EffortLanes,
) -> LaneArray {
    debug_assert_eq!(B * V::WIDTH, LANES);
    let (k, table, law) = (run.consts, run.table, run.law);
    // plain loops, no `array::from_fn`: its closures would be compiled without the target
    // features of the kernel's entry point
    let zero = V::splat(0.0);
    let (mut b, mut vv, mut vmax) = ([zero; B], [zero; B], [zero; B]);
    let (mut sum_sq, mut umax, mut count) = ([zero; B], [zero; B], [zero; B]);
    for j in 0..B {
        b[j] = beta.get(j);
        vv[j] = v.get(j);
    }
    let (two, one, tau0) = (V::splat(2.0), V::splat(1.0), V::splat(run.tau0));
    for s in 0..run.steps {
        // SAFETY: s < steps, j < B (the caller's contract)
        let d = |stage: usize, j: usize| unsafe { table.drive::<V>(s, stage, j) };
        // τ of the step's start as Rk4::tau computes it: τ0 + k h
        let kf = V::splat((run.k0 + s as u64) as f64);
        // stage 1 (k1b = v), u at the step start for the effort
        let mut k1v = [zero; B];
        let mut t1 = [zero; B];
        let mut u1 = [zero; B];
        for j in 0..B {
            let h = k.h.get::<V>(j);
            let t0 = tau0 + kf * h;
            t1[j] = t0 + k.half_h.get::<V>(j);
            let u0 = torque::<V, L>(law, j, t0);
            let (sb, cb) = sin_cos_v(b[j]);
            k1v[j] = accel(k, j, d(0, j), sb, cb, vv[j]) + u0;
            if L != 0 {
                let on = t0.select_ge(law.start.get::<V>(j), one, zero);
                sum_sq[j] = sum_sq[j] + on * (u0 * u0);
                umax[j] = umax[j].max(on * u0.abs());
                count[j] = count[j] + on;
            }
            u1[j] = torque::<V, L>(law, j, t1[j]);
        }
        // stage 2
        let mut k2 = [(two, two); B];
        for j in 0..B {
            let hh = k.half_h.get::<V>(j);
            let (b2, v2) = (b[j] + hh * vv[j], vv[j] + hh * k1v[j]);
            let (sb, cb) = sin_cos_v(b2);
            k2[j] = (v2, accel(k, j, d(1, j), sb, cb, v2) + u1[j]);
        }
        // stage 3
        let mut k3 = [(two, two); B];
        for j in 0..B {
            let hh = k.half_h.get::<V>(j);
            let (b3, v3) = (b[j] + hh * k2[j].0, vv[j] + hh * k2[j].1);
            let (sb, cb) = sin_cos_v(b3);
            k3[j] = (v3, accel(k, j, d(1, j), sb, cb, v3) + u1[j]);
        }
        // stage 4 and the combination
        for j in 0..B {
            let h = k.h.get::<V>(j);
            let t2 = tau0 + kf * h + h;
            let u2 = torque::<V, L>(law, j, t2);
            let (b4, v4) = (b[j] + h * k3[j].0, vv[j] + h * k3[j].1);
            let (sb, cb) = sin_cos_v(b4);
            let k4v = accel(k, j, d(2, j), sb, cb, v4) + u2;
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
        effort.sum_sq.set(j, sum_sq[j]);
        effort.max.set(j, umax[j]);
        effort.count.set(j, count[j]);
    }
    out
}
