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
//!   (≲ 2 ulp of `std`), so lanes agree with the scalar law to rounding;
//! - sliding mode u = βd'' − f̂ + λe' + (F + η) sat(s/Φ), e = βd − β, s = e' + λe (paper
//!   §12, equation (12.6); docs/model.md §2 item 6): f and the controller's f̂ (its own lane
//!   constants and drive table) from one vector sin/cos of β per stage, in the order of the
//!   scalar law. The target (βd, βd', βd'') comes from the control layer's own evaluation at
//!   each stage time ([`TargetMotion`], tabulated per period, so bit for bit the scalar
//!   target); the wrap of e to (−π, π] and sat(s/Φ) are done lane by lane in scalar
//!   arithmetic, exactly as the scalar law does them.
//!
//! Every period also gives each lane's control effort of that period as the scalar
//! `EffortMeter` records it: Σu², max |u| and the count of the grid points with the control on,
//! u taken at the start of each step.
//!
//! [`Pendulum`]: crate::integrate::Pendulum
//! [`Gated`]: crate::control::Gated
//! [`Rk4::step_with`]: crate::integrate::Rk4::step_with
//! [`Rk4::tau`]: crate::integrate::Rk4::tau

use std::sync::Arc;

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
use crate::model::{wrap_angle, Model};

/// A desired motion βd(τ) with its first two derivatives, (βd, βd', βd'') at τ, as the law
/// that tracks it evaluates it (the control layer implements it for its targets).
pub trait TargetMotion: Send + Sync + std::fmt::Debug {
    fn eval(&self, tau: f64) -> [f64; 3];
}

/// The sliding-mode law of every lane: one value per trajectory in each vector.
#[derive(Debug, Clone)]
pub struct SlidingLanes {
    /// Surface slope λ.
    pub lambda: Vec<f64>,
    /// Reaching gain η.
    pub eta: Vec<f64>,
    /// Bound F on |f − f̂|.
    pub f_bound: Vec<f64>,
    /// Boundary layer Φ (0: sgn).
    pub phi: Vec<f64>,
    pub start: Vec<f64>,
    /// The controller's model f̂ (on the lane's step grid).
    pub fhat: Vec<Model>,
    /// βd and its derivatives; lanes sharing one `Arc` evaluate it once per stage time.
    pub target: Vec<Arc<dyn TargetMotion>>,
    /// e = βd − β wrapped to (−π, π] (else the raw difference of unwrapped angles).
    pub wrapped: bool,
}

/// A stateless law for every lane (one value per trajectory in each vector), switched on at
/// τ ≥ `start`.
#[derive(Debug, Clone)]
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
    /// u = βd'' − f̂ + λe' + (F + η) sat(s/Φ).
    Sliding(SlidingLanes),
}

/// Which law the lanes run (the kernel is specialised per law).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum LawKind {
    None,
    Constant,
    Periodic,
    Sliding,
}

/// The law's parameters per lane: (T0, γ2 or λ; Ω or F + η; Φ; start), and what sliding mode
/// needs besides.
#[derive(Debug, Clone)]
struct LawLanes {
    kind: LawKind,
    p0: LaneArray,
    p1: LaneArray,
    p2: LaneArray,
    start: LaneArray,
    sliding: Option<SlidingState>,
}

/// The controller's model in lanes and the target of every lane, tabulated per period.
#[derive(Debug, Clone)]
struct SlidingState {
    /// f̂'s lane constants and drive table (its grid is the lanes' grid).
    hat: Lanes,
    /// The target of each of the [`LANES`] lanes (unused lanes repeat lane 0).
    target: Vec<Arc<dyn TargetMotion>>,
    /// (βd, βd', βd'') at the start (0), middle (1) and end (2) of every step of the period
    /// about to be integrated, laid out as the drive table.
    table: Vec<f64>,
    wrapped: bool,
}

impl SlidingState {
    /// Evaluate every lane's target at the stage times of `steps` steps from grid step `k0`, as
    /// [`Rk4::step_with`](crate::integrate::Rk4::step_with) computes them (τk, τk + 0.5 h,
    /// τk + h). A lane whose target is the `Arc` of an earlier lane on the same step size
    /// copies that lane's values.
    fn fill(&mut self, rks: &[crate::integrate::Rk4], steps: usize, k0: u64) {
        self.table.resize(9 * LANES * steps, 0.0);
        for lane in 0..LANES {
            let rk = &rks[lane];
            let twin = (0..lane)
                .find(|&o| Arc::ptr_eq(&self.target[o], &self.target[lane]) && rks[o].h == rk.h);
            for s in 0..steps {
                let at = |stage: usize, field: usize| (3 * (3 * s + stage) + field) * LANES;
                if let Some(o) = twin {
                    for stage in 0..3 {
                        for field in 0..3 {
                            let row = at(stage, field);
                            self.table[row + lane] = self.table[row + o];
                        }
                    }
                    continue;
                }
                let t0 = rk.tau(k0 + s as u64);
                for (stage, tau) in [t0, t0 + 0.5 * rk.h, t0 + rk.h].into_iter().enumerate() {
                    let y = self.target[lane].eval(tau);
                    for (field, &x) in y.iter().enumerate() {
                        self.table[at(stage, field) + lane] = x;
                    }
                }
            }
        }
    }

    /// (βd, βd', βd'') of block `j` at `stage` of step `s`.
    ///
    /// # Safety
    /// `s` must be below the steps the table was filled for, `j` below LANES / WIDTH.
    #[inline(always)]
    unsafe fn target<V: SimdF64>(&self, s: usize, stage: usize, j: usize) -> [V; 3] {
        // SAFETY: within the row of step s (the caller's contract)
        unsafe {
            let p = self
                .table
                .as_ptr()
                .add(3 * (3 * s + stage) * LANES + j * V::WIDTH);
            [V::load(p), V::load(p.add(LANES)), V::load(p.add(2 * LANES))]
        }
    }
}

impl LawLanes {
    fn new(
        law: &LaneLaw,
        active: usize,
        section: Section,
        steps_per_period: usize,
        tau0: f64,
    ) -> Result<Self> {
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
                p2: zero,
                start: LaneArray([f64::INFINITY; LANES]),
                sliding: None,
            },
            LaneLaw::Constant { t0, start } => LawLanes {
                kind: LawKind::Constant,
                p0: lanes("T0", t0)?,
                p1: zero,
                p2: zero,
                start: lanes("start", start)?,
                sliding: None,
            },
            LaneLaw::Periodic {
                gamma2,
                omega,
                start,
            } => LawLanes {
                kind: LawKind::Periodic,
                p0: lanes("gamma2", gamma2)?,
                p1: lanes("Omega", omega)?,
                p2: zero,
                start: lanes("start", start)?,
                sliding: None,
            },
            LaneLaw::Sliding(sl) => {
                let (eta, f_bound) = (lanes("eta", &sl.eta)?, lanes("F", &sl.f_bound)?);
                if sl.fhat.len() != active || sl.target.len() != active {
                    return Err(Error::Input(format!(
                        "a controlled ensemble needs one controller model and one target per \
                         trajectory, got {} and {} for {active}",
                        sl.fhat.len(),
                        sl.target.len()
                    )));
                }
                let hat = Lanes::new(&sl.fhat, active, section, steps_per_period, tau0)?;
                let target = (0..LANES)
                    .map(|i| sl.target[Lanes::source(active, i)].clone())
                    .collect();
                LawLanes {
                    kind: LawKind::Sliding,
                    p0: lanes("lambda", &sl.lambda)?,
                    // F + η, as the scalar law sums them
                    p1: LaneArray::from_fn(|i| f_bound.0[i] + eta.0[i]),
                    p2: lanes("Phi", &sl.phi)?,
                    start: lanes("start", &sl.start)?,
                    sliding: Some(SlidingState {
                        hat,
                        target,
                        table: Vec::new(),
                        wrapped: sl.wrapped,
                    }),
                }
            }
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
            law: LawLanes::new(law, lanes.active, section, steps_per_period, tau0)?,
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
        if let Some(sl) = self.law.sliding.as_mut() {
            // f̂'s drive and the targets of the period about to be integrated
            sl.hat.k = l.k;
            sl.hat.prepare_period();
            sl.fill(&l.rks, l.steps_per_period, l.k);
        }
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
            LawKind::Sliding => controlled_kernel::<V, B, 3>(run, beta, v, effort),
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

/// What one stage of a feedback law reads besides the state: block, step and stage of the
/// drive and target tables, sin β, cos β and the stage time.
#[derive(Clone, Copy)]
struct StageAt<V> {
    j: usize,
    s: usize,
    stage: usize,
    sb: V,
    cb: V,
    tau: V,
}

/// The sliding-mode u at one stage, gated by start: the arithmetic of the scalar law
/// (`SlidingMode::accel_and_torque`, the surface (12.6), then the gate).
///
/// # Safety
/// The tables must cover step `at.s`, and `at.j` be below LANES / WIDTH.
#[inline(always)]
unsafe fn sliding_u<V: SimdF64>(
    law: &LawLanes,
    sl: &SlidingState,
    at: StageAt<V>,
    b: V,
    v: V,
) -> V {
    let j = at.j;
    // SAFETY: the caller's contract
    let (dh, [bd, vd, ad]) = unsafe {
        (
            sl.hat.table.drive::<V>(at.s, at.stage, j),
            sl.target::<V>(at.s, at.stage, j),
        )
    };
    let fhat = accel(&sl.hat.consts, j, dh, at.sb, at.cb, v);
    let raw = bd - b;
    let e = if sl.wrapped { wrapped_lanes(raw) } else { raw };
    let ed = vd - v;
    let lambda = law.p0.get::<V>(j);
    let s = ed + lambda * e;
    let u = ad - fhat + lambda * ed + law.p1.get::<V>(j) * switching_lanes(s, law.p2.get::<V>(j));
    at.tau.select_ge(law.start.get::<V>(j), u, V::splat(0.0))
}

/// u of a feedback law (L = 3: sliding mode) at one stage from the stage's state; 0 for the
/// others (their u depends on τ only).
///
/// # Safety
/// As [`sliding_u`].
#[inline(always)]
unsafe fn feedback<V: SimdF64, const L: u8>(law: &LawLanes, at: StageAt<V>, b: V, v: V) -> V {
    match law.sliding.as_ref() {
        // SAFETY: the caller's contract
        Some(sl) if L == 3 => unsafe { sliding_u(law, sl, at, b, v) },
        _ => V::splat(0.0),
    }
}

/// Each lane's angle difference wrapped to (−π, π] as the control law's `Difference::Wrapped`
/// does it: left alone inside, [`wrap_angle`] outside.
#[inline(always)]
fn wrapped_lanes<V: SimdF64>(x: V) -> V {
    use std::f64::consts::PI;
    let mut a = [0.0; 8];
    // SAFETY: a holds 8 ≥ V::WIDTH values
    unsafe { x.store(a.as_mut_ptr()) };
    for d in a.iter_mut().take(V::WIDTH) {
        if !(*d > -PI && *d <= PI) {
            *d = wrap_angle(*d);
        }
    }
    // SAFETY: as above
    unsafe { V::load(a.as_ptr()) }
}

/// Each lane's switching term: sat(s/Φ) = clamp(s/Φ, −1, 1) with a boundary layer Φ > 0, the
/// sign of s (0 at 0) without one — the scalar law's `switching`.
#[inline(always)]
fn switching_lanes<V: SimdF64>(s: V, phi: V) -> V {
    let (mut a, mut p) = ([0.0; 8], [0.0; 8]);
    // SAFETY: a and p hold 8 ≥ V::WIDTH values
    unsafe {
        s.store(a.as_mut_ptr());
        phi.store(p.as_mut_ptr());
    }
    for (x, &phi) in a.iter_mut().zip(&p).take(V::WIDTH) {
        *x = if phi > 0.0 {
            (*x / phi).clamp(-1.0, 1.0)
        } else if *x > 0.0 {
            1.0
        } else if *x < 0.0 {
            -1.0
        } else {
            0.0
        };
    }
    // SAFETY: as above
    unsafe { V::load(a.as_ptr()) }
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
            let (sb, cb) = sin_cos_v(b[j]);
            let u0 = if L == 3 {
                let at = StageAt {
                    j,
                    s,
                    stage: 0,
                    sb,
                    cb,
                    tau: t0,
                };
                // SAFETY: the tables cover the period's steps, j < B (the caller's contract)
                unsafe { feedback::<V, L>(law, at, b[j], vv[j]) }
            } else {
                torque::<V, L>(law, j, t0)
            };
            k1v[j] = accel(k, j, d(0, j), sb, cb, vv[j]) + u0;
            if L != 0 {
                let on = t0.select_ge(law.start.get::<V>(j), one, zero);
                sum_sq[j] = sum_sq[j] + on * (u0 * u0);
                umax[j] = umax[j].max(on * u0.abs());
                count[j] = count[j] + on;
            }
            if L != 3 {
                u1[j] = torque::<V, L>(law, j, t1[j]);
            }
        }
        // stage 2
        let mut k2 = [(two, two); B];
        for j in 0..B {
            let hh = k.half_h.get::<V>(j);
            let (b2, v2) = (b[j] + hh * vv[j], vv[j] + hh * k1v[j]);
            let (sb, cb) = sin_cos_v(b2);
            let u = if L == 3 {
                let at = StageAt {
                    j,
                    s,
                    stage: 1,
                    sb,
                    cb,
                    tau: t1[j],
                };
                // SAFETY: as above
                unsafe { feedback::<V, L>(law, at, b2, v2) }
            } else {
                u1[j]
            };
            k2[j] = (v2, accel(k, j, d(1, j), sb, cb, v2) + u);
        }
        // stage 3
        let mut k3 = [(two, two); B];
        for j in 0..B {
            let hh = k.half_h.get::<V>(j);
            let (b3, v3) = (b[j] + hh * k2[j].0, vv[j] + hh * k2[j].1);
            let (sb, cb) = sin_cos_v(b3);
            let u = if L == 3 {
                let at = StageAt {
                    j,
                    s,
                    stage: 1,
                    sb,
                    cb,
                    tau: t1[j],
                };
                // SAFETY: as above
                unsafe { feedback::<V, L>(law, at, b3, v3) }
            } else {
                u1[j]
            };
            k3[j] = (v3, accel(k, j, d(1, j), sb, cb, v3) + u);
        }
        // stage 4 and the combination
        for j in 0..B {
            let h = k.h.get::<V>(j);
            let t2 = tau0 + kf * h + h;
            let (b4, v4) = (b[j] + h * k3[j].0, vv[j] + h * k3[j].1);
            let (sb, cb) = sin_cos_v(b4);
            let u2 = if L == 3 {
                let at = StageAt {
                    j,
                    s,
                    stage: 2,
                    sb,
                    cb,
                    tau: t2,
                };
                // SAFETY: as above
                unsafe { feedback::<V, L>(law, at, b4, v4) }
            } else {
                torque::<V, L>(law, j, t2)
            };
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
