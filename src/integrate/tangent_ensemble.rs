//! Ensemble Benettin: [`LANES`] trajectories, each with its 2×2 tangent frame, advanced together
//! in SIMD lanes — the state and the variational equation of [`Tangent`] without control
//! (y = (β, v, w00, w01, w10, w11), W' = [[0, 1], [∂f/∂β, −c]] W, docs/model.md §1 and §4) —
//! and re-orthonormalised once per section period by Gram–Schmidt, lane by lane. λi is the mean
//! growth rate of the diagonal of R, the running value after each period kept per lane as the
//! scalar [`Benettin`] keeps it (one QR per period without control; its logarithms added every
//! period).
//!
//! Each lane does the arithmetic of [`Rk4::step_with`] on [`Tangent`] (the state part is that of
//! [`Ensemble`], bit for bit), with sin/cos from [`sin_cos_v`]; the transient integrates the
//! state alone, as [`lyapunov_spectrum`] does. The kernel is the ensemble's: several vectors
//! side by side, AVX-512, AVX2 or portable chosen at run time ([`Kernel`]).
//!
//! [`Tangent`]: crate::integrate::Tangent
//! [`Benettin`]: crate::analysis::lyapunov::Benettin
//! [`lyapunov_spectrum`]: crate::analysis::lyapunov::lyapunov_spectrum
//! [`Rk4::step_with`]: crate::integrate::Rk4::step_with
//! [`Ensemble`]: crate::integrate::ensemble::Ensemble

use wide::f64x4;

use crate::error::Result;
use crate::integrate::ensemble::{
    accel, integrate_period, DriveTable, Kernel, LaneArray, LaneConstants, Lanes, LANES,
};
use crate::integrate::rk4::Section;
use crate::integrate::simd_math::sin_cos_v;
use crate::integrate::simd_vec::SimdF64;
#[cfg(target_arch = "x86_64")]
use crate::integrate::simd_vec::{Avx2, Avx512};
use crate::model::Model;

/// The state and tangent frame of every lane: β, v, w00, w01, w10, w11 (rows δβ, δv; the
/// columns are the tangent vectors).
type TangentState = [LaneArray; 6];

/// Up to [`LANES`] trajectories with their tangent frames on a common step grid.
#[derive(Debug, Clone)]
pub struct TangentEnsemble {
    lanes: Lanes,
    y: TangentState,
    log_sums: Vec<[f64; 2]>,
    running: Vec<Vec<[f64; 2]>>,
}

impl TangentEnsemble {
    /// Trajectories for `models` (1 to [`LANES`]) from states `x0` with the identity frame, each
    /// on the grid `Rk4::new(model, section, steps_per_period, tau0)`.
    pub fn new(
        models: &[Model],
        x0: &[[f64; 2]],
        section: Section,
        steps_per_period: usize,
        tau0: f64,
    ) -> Result<Self> {
        let lanes = Lanes::new(models, x0.len(), section, steps_per_period, tau0)?;
        let [beta, v] = lanes.start(x0);
        let fill = |x: f64| LaneArray([x; LANES]);
        let active = lanes.active;
        Ok(TangentEnsemble {
            y: [beta, v, fill(1.0), fill(0.0), fill(0.0), fill(1.0)],
            lanes,
            log_sums: vec![[0.0; 2]; active],
            running: vec![Vec::new(); active],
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

    /// State (β, v) of lane `i`.
    pub fn state(&self, i: usize) -> [f64; 2] {
        [self.y[0].0[i], self.y[1].0[i]]
    }

    /// Ok while lane `i` has stayed finite; its divergence error otherwise.
    pub fn status(&self, i: usize) -> Result<()> {
        self.lanes.status(i)
    }

    /// Whether every lane has diverged.
    pub fn all_diverged(&self) -> bool {
        self.lanes.diverged.iter().all(Option::is_some)
    }

    /// The running (λ1, λ2) of lane `i` after each averaged period.
    pub fn running(&self, i: usize) -> &[[f64; 2]] {
        &self.running[i]
    }

    /// Advance the states `periods` section periods without the frames (a transient).
    pub fn skip_periods(&mut self, periods: usize) {
        for _ in 0..periods {
            let l = &mut self.lanes;
            l.prepare_period();
            let [beta, v, ..] = &mut self.y;
            let vmax = integrate_period(l.kernel, &l.consts, &l.table, l.steps_per_period, beta, v);
            l.finish_period(beta, v, &vmax);
        }
    }

    /// Advance the states and frames one section period, re-orthonormalise every frame and add
    /// a running value (λ1, λ2) to every live lane.
    pub fn advance_period(&mut self) {
        let l = &mut self.lanes;
        l.prepare_period();
        let vmax = integrate_tangent_period(
            l.kernel,
            &l.consts,
            &l.table,
            l.steps_per_period,
            &mut self.y,
        );
        let [beta, v, w00, w01, w10, w11] = &mut self.y;
        l.finish_period(beta, v, &vmax);
        for i in 0..LANES {
            let (q, r) = gram_schmidt([[w00.0[i], w01.0[i]], [w10.0[i], w11.0[i]]]);
            let q = if i < l.active && l.diverged[i].is_none() {
                let sums = &mut self.log_sums[i];
                sums[0] += r[0].abs().ln();
                sums[1] += r[1].abs().ln();
                let t = (self.running[i].len() + 1) as f64 * l.rks[i].period;
                self.running[i].push([sums[0] / t, sums[1] / t]);
                q
            } else {
                // a diverged or unused lane keeps a finite frame
                [[1.0, 0.0], [0.0, 1.0]]
            };
            (w00.0[i], w01.0[i], w10.0[i], w11.0[i]) = (q[0][0], q[0][1], q[1][0], q[1][1]);
        }
    }
}

/// QR of a 2×2 frame (columns) by Gram–Schmidt: (Q, the diagonal of R).
fn gram_schmidt(w: [[f64; 2]; 2]) -> ([[f64; 2]; 2], [f64; 2]) {
    let (c0, c1) = ([w[0][0], w[1][0]], [w[0][1], w[1][1]]);
    let r11 = c0[0].hypot(c0[1]);
    let q0 = [c0[0] / r11, c0[1] / r11];
    let r12 = q0[0] * c1[0] + q0[1] * c1[1];
    let u = [c1[0] - r12 * q0[0], c1[1] - r12 * q0[1]];
    let r22 = u[0].hypot(u[1]);
    let q1 = [u[0] / r22, u[1] / r22];
    ([[q0[0], q1[0]], [q0[1], q1[1]]], [r11, r22])
}

/// The spectrum of one lane: the running (λ1, λ2) after each averaged period and the section
/// points of those periods.
#[derive(Debug, Clone, PartialEq)]
pub struct LaneSpectrum {
    pub running: Vec<[f64; 2]>,
    pub points: Vec<[f64; 2]>,
}

/// For each (model, x0): `transient` periods of the state, then `periods` periods of Benettin's
/// method, as [`lyapunov_spectrum`] does on one trajectory; or the lane's divergence error.
/// Trajectories are taken [`LANES`] at a time; the result does not depend on the grouping.
///
/// [`lyapunov_spectrum`]: crate::analysis::lyapunov::lyapunov_spectrum
pub fn ensemble_lyapunov_spectra(
    models: &[Model],
    x0: &[[f64; 2]],
    section: Section,
    steps_per_period: usize,
    tau0: f64,
    transient: usize,
    periods: usize,
) -> Result<Vec<Result<LaneSpectrum>>> {
    let mut out = Vec::with_capacity(models.len());
    for (ms, xs) in models.chunks(LANES).zip(x0.chunks(LANES)) {
        let mut e = TangentEnsemble::new(ms, xs, section, steps_per_period, tau0)?;
        out.extend(batch_lyapunov_spectra(&mut e, transient, periods));
    }
    Ok(out)
}

/// [`ensemble_lyapunov_spectra`] of one ensemble, from its current state.
pub fn batch_lyapunov_spectra(
    e: &mut TangentEnsemble,
    transient: usize,
    periods: usize,
) -> Vec<Result<LaneSpectrum>> {
    for _ in 0..transient {
        if e.all_diverged() {
            break;
        }
        e.skip_periods(1);
    }
    let mut pts = vec![Vec::with_capacity(periods); e.len()];
    for _ in 0..periods {
        if e.all_diverged() {
            break;
        }
        e.advance_period();
        for (i, p) in pts.iter_mut().enumerate() {
            p.push(e.state(i));
        }
    }
    pts.into_iter()
        .enumerate()
        .map(|(i, points)| {
            e.status(i).map(|()| LaneSpectrum {
                running: e.running(i).to_vec(),
                points,
            })
        })
        .collect()
}

/// ∂f/∂β for block `j` from sin β, cos β and the drive — the operation order of
/// [`Model::df_dbeta_sc`] (docs/model.md §1, "Jacobian").
#[inline(always)]
fn df_dbeta<V: SimdF64>(k: &LaneConstants, j: usize, [g, m, z]: [V; 3], sb: V, cb: V) -> V {
    let db = k.j12.get::<V>(j) * cb - k.j13.get::<V>(j) * sb;
    let two = V::splat(2.0);
    let dz = two * (k.a.get::<V>(j) * (cb * cb - sb * sb) + k.two_j23.get::<V>(j) * two * sb * cb);
    m * db + z * dz + g * cb
}

/// One period of RK4 steps of state and frame on the chosen kernel; returns the running max of
/// |v| per lane.
fn integrate_tangent_period(
    kernel: Kernel,
    consts: &LaneConstants,
    table: &DriveTable,
    steps: usize,
    y: &mut TangentState,
) -> LaneArray {
    assert!(table.covers(steps), "drive table shorter than the period");
    let (k, t) = (consts, table);
    match kernel {
        // SAFETY: the kernel is only chosen when the CPU has its features (Kernel::is_available),
        // and the table covers `steps` steps
        #[cfg(target_arch = "x86_64")]
        Kernel::Avx512 => unsafe { tangent_avx512(k, t, steps, y) },
        #[cfg(target_arch = "x86_64")]
        Kernel::Avx2 => unsafe { tangent_avx2(k, t, steps, y) },
        // SAFETY: the table covers `steps` steps
        _ => unsafe { tangent_kernel::<f64x4, { LANES / 4 }>(k, t, steps, y) },
    }
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx512f")]
unsafe fn tangent_avx512(
    k: &LaneConstants,
    t: &DriveTable,
    steps: usize,
    y: &mut TangentState,
) -> LaneArray {
    // SAFETY: the caller's contract
    unsafe { tangent_kernel::<Avx512, { LANES / 8 }>(k, t, steps, y) }
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2,fma")]
unsafe fn tangent_avx2(
    k: &LaneConstants,
    t: &DriveTable,
    steps: usize,
    y: &mut TangentState,
) -> LaneArray {
    // SAFETY: the caller's contract
    unsafe { tangent_kernel::<Avx2, { LANES / 4 }>(k, t, steps, y) }
}

/// The derivative of [`Tangent`](crate::integrate::Tangent) without control for block `j`.
#[inline(always)]
fn tangent_deriv<V: SimdF64>(k: &LaneConstants, j: usize, d: [V; 3], y: &[V; 6]) -> [V; 6] {
    let (sb, cb) = sin_cos_v(y[0]);
    let jb = df_dbeta(k, j, d, sb, cb);
    let jv = -k.c.get::<V>(j);
    [
        y[1],
        accel(k, j, d, sb, cb, y[1]),
        y[4],
        y[5],
        jb * y[2] + jv * y[4],
        jb * y[3] + jv * y[5],
    ]
}

/// y + a k, component by component.
#[inline(always)]
fn axpy<V: SimdF64>(y: &[V; 6], a: V, k: &[V; 6]) -> [V; 6] {
    let mut r = *y;
    for i in 0..6 {
        r[i] = y[i] + a * k[i];
    }
    r
}

/// One period of RK4 steps of state and frame for all `B` blocks of `V` (the arithmetic of
/// [`Rk4::step_with`](crate::integrate::Rk4::step_with) on the tangent system), each stage done
/// for every block before the next.
///
/// # Safety
/// The table must cover `steps` steps and `B · V::WIDTH` must be [`LANES`].
#[inline(always)]
unsafe fn tangent_kernel<V: SimdF64, const B: usize>(
    k: &LaneConstants,
    table: &DriveTable,
    steps: usize,
    y: &mut TangentState,
) -> LaneArray {
    debug_assert_eq!(B * V::WIDTH, LANES);
    // plain loops, no `array::from_fn`: its closures would be compiled without the target
    // features of the kernel's entry point
    let zero = V::splat(0.0);
    let mut state = [[zero; 6]; B];
    for (j, sj) in state.iter_mut().enumerate() {
        for (c, x) in sj.iter_mut().enumerate() {
            *x = y[c].get(j);
        }
    }
    let mut vmax = [zero; B];
    let two = V::splat(2.0);
    for s in 0..steps {
        // SAFETY: s < steps, j < B (the caller's contract)
        let d = |stage: usize, j: usize| unsafe { table.drive::<V>(s, stage, j) };
        let (mut k1, mut k2, mut k3) = ([[zero; 6]; B], [[zero; 6]; B], [[zero; 6]; B]);
        for j in 0..B {
            k1[j] = tangent_deriv(k, j, d(0, j), &state[j]);
        }
        for j in 0..B {
            let yj = axpy(&state[j], k.half_h.get(j), &k1[j]);
            k2[j] = tangent_deriv(k, j, d(1, j), &yj);
        }
        for j in 0..B {
            let yj = axpy(&state[j], k.half_h.get(j), &k2[j]);
            k3[j] = tangent_deriv(k, j, d(1, j), &yj);
        }
        for j in 0..B {
            let yj = axpy(&state[j], k.h.get(j), &k3[j]);
            let k4 = tangent_deriv(k, j, d(2, j), &yj);
            let sixth = k.sixth_h.get::<V>(j);
            for c in 0..6 {
                state[j][c] =
                    state[j][c] + sixth * (k1[j][c] + two * k2[j][c] + two * k3[j][c] + k4[c]);
            }
            vmax[j] = vmax[j].max(state[j][1].abs());
        }
    }
    let mut out = LaneArray([0.0; LANES]);
    for j in 0..B {
        for c in 0..6 {
            y[c].set(j, state[j][c]);
        }
        out.set(j, vmax[j]);
    }
    out
}
