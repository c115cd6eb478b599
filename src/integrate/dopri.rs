//! Adaptive Dormand–Prince 5(4) with its 4th-order dense output (Hairer, Nørsett & Wanner,
//! *Solving ODEs I*, §II.5 and §II.6, code DOPRI5): the accuracy reference for the fixed-step RK4.

use crate::error::{Error, Result};

/// Tolerances and limits of the adaptive integrator.
#[derive(Debug, Clone, Copy)]
pub struct DopriOptions {
    pub rtol: f64,
    pub atol: f64,
    /// Largest step allowed (0 = unbounded).
    pub h_max: f64,
    /// Give up after this many steps in one call.
    pub max_steps: usize,
}

impl Default for DopriOptions {
    fn default() -> Self {
        DopriOptions {
            rtol: 1e-10,
            atol: 1e-12,
            h_max: 0.0,
            max_steps: 50_000_000,
        }
    }
}

/// One accepted step with its dense-output polynomial.
#[derive(Debug, Clone)]
pub struct DenseStep<const N: usize> {
    pub t0: f64,
    pub h: f64,
    r: [[f64; N]; 5],
}

impl<const N: usize> DenseStep<N> {
    /// The continuous extension at t ∈ [t0, t0 + h] (Hairer's CONTD5).
    pub fn eval(&self, t: f64) -> [f64; N] {
        let th = (t - self.t0) / self.h;
        let th1 = 1.0 - th;
        let mut y = [0.0; N];
        for (i, yi) in y.iter_mut().enumerate() {
            let r = &self.r;
            *yi = r[0][i] + th * (r[1][i] + th1 * (r[2][i] + th * (r[3][i] + th1 * r[4][i])));
        }
        y
    }
}

// Butcher tableau of Dormand–Prince 5(4).
const C2: f64 = 0.2;
const C3: f64 = 0.3;
const C4: f64 = 0.8;
const C5: f64 = 8.0 / 9.0;
const A21: f64 = 0.2;
const A31: f64 = 3.0 / 40.0;
const A32: f64 = 9.0 / 40.0;
const A41: f64 = 44.0 / 45.0;
const A42: f64 = -56.0 / 15.0;
const A43: f64 = 32.0 / 9.0;
const A51: f64 = 19372.0 / 6561.0;
const A52: f64 = -25360.0 / 2187.0;
const A53: f64 = 64448.0 / 6561.0;
const A54: f64 = -212.0 / 729.0;
const A61: f64 = 9017.0 / 3168.0;
const A62: f64 = -355.0 / 33.0;
const A63: f64 = 46732.0 / 5247.0;
const A64: f64 = 49.0 / 176.0;
const A65: f64 = -5103.0 / 18656.0;
const A71: f64 = 35.0 / 384.0;
const A73: f64 = 500.0 / 1113.0;
const A74: f64 = 125.0 / 192.0;
const A75: f64 = -2187.0 / 6784.0;
const A76: f64 = 11.0 / 84.0;
const E1: f64 = 71.0 / 57600.0;
const E3: f64 = -71.0 / 16695.0;
const E4: f64 = 71.0 / 1920.0;
const E5: f64 = -17253.0 / 339200.0;
const E6: f64 = 22.0 / 525.0;
const E7: f64 = -1.0 / 40.0;
const D1: f64 = -12715105075.0 / 11282082432.0;
const D3: f64 = 87487479700.0 / 32700410799.0;
const D4: f64 = -10690763975.0 / 1880347072.0;
const D5: f64 = 701980252875.0 / 199316789632.0;
const D6: f64 = -1453857185.0 / 822651844.0;
const D7: f64 = 69997945.0 / 29380423.0;

fn lin<const N: usize>(y: &[f64; N], h: f64, terms: &[(f64, &[f64; N])]) -> [f64; N] {
    let mut out = *y;
    for (i, o) in out.iter_mut().enumerate() {
        let mut s = 0.0;
        for (c, k) in terms {
            s += c * k[i];
        }
        *o += h * s;
    }
    out
}

/// Integrate y' = f(t, y) from (t0, y0) to exactly t1 (> t0), calling `on_step` with every
/// accepted step's dense output. Returns y(t1).
pub fn dopri5<const N: usize, F, S>(
    mut f: F,
    t0: f64,
    y0: [f64; N],
    t1: f64,
    opts: &DopriOptions,
    mut on_step: S,
) -> Result<[f64; N]>
where
    F: FnMut(f64, &[f64; N]) -> [f64; N],
    S: FnMut(&DenseStep<N>),
{
    if t1 <= t0 {
        return Ok(y0);
    }
    let span = t1 - t0;
    let h_max = if opts.h_max > 0.0 { opts.h_max } else { span };
    let mut t = t0;
    let mut y = y0;
    let mut k1 = f(t, &y);
    // initial step guess (Hairer's HINIT, simplified)
    let sc = |y: &[f64; N], i: usize| opts.atol + opts.rtol * y[i].abs();
    let d0 = (0..N).map(|i| (y[i] / sc(&y, i)).powi(2)).sum::<f64>() / N as f64;
    let d1 = (0..N).map(|i| (k1[i] / sc(&y, i)).powi(2)).sum::<f64>() / N as f64;
    let mut h = if d0 < 1e-10 || d1 < 1e-10 {
        1e-6
    } else {
        0.01 * (d0 / d1).sqrt()
    };
    h = h.min(h_max).min(span);
    let mut fac_old: f64 = 1e-4;
    let mut steps = 0usize;
    let mut last = false;
    loop {
        if t + 1.01 * h >= t1 {
            h = t1 - t;
            last = true;
        }
        steps += 1;
        if steps > opts.max_steps {
            return Err(Error::NoConvergence(format!(
                "adaptive integrator: more than {} steps between t = {t0} and t = {t1} (stuck at t = {t})",
                opts.max_steps
            )));
        }
        let y2 = lin(&y, h, &[(A21, &k1)]);
        let k2 = f(t + C2 * h, &y2);
        let y3 = lin(&y, h, &[(A31, &k1), (A32, &k2)]);
        let k3 = f(t + C3 * h, &y3);
        let y4 = lin(&y, h, &[(A41, &k1), (A42, &k2), (A43, &k3)]);
        let k4 = f(t + C4 * h, &y4);
        let y5 = lin(&y, h, &[(A51, &k1), (A52, &k2), (A53, &k3), (A54, &k4)]);
        let k5 = f(t + C5 * h, &y5);
        let y6 = lin(
            &y,
            h,
            &[(A61, &k1), (A62, &k2), (A63, &k3), (A64, &k4), (A65, &k5)],
        );
        let k6 = f(t + h, &y6);
        let yn = lin(
            &y,
            h,
            &[(A71, &k1), (A73, &k3), (A74, &k4), (A75, &k5), (A76, &k6)],
        );
        let k7 = f(t + h, &yn);
        let mut err = 0.0;
        for i in 0..N {
            let e =
                h * (E1 * k1[i] + E3 * k3[i] + E4 * k4[i] + E5 * k5[i] + E6 * k6[i] + E7 * k7[i]);
            let s = opts.atol + opts.rtol * y[i].abs().max(yn[i].abs());
            err += (e / s).powi(2);
        }
        let err = (err / N as f64).sqrt();
        if !err.is_finite() {
            return Err(Error::Divergence {
                tau: t,
                beta: y[0],
                v: if N > 1 { y[1] } else { f64::NAN },
                steps_needed: None,
            });
        }
        // PI step-size control (Hairer's beta = 0.04)
        let fac11 = err.powf(0.2 - 0.04 * 0.75);
        let fac = (fac11 / fac_old.powf(0.04) / 0.9).clamp(0.1, 5.0);
        let h_new = h / fac;
        if err <= 1.0 {
            fac_old = err.max(1e-4);
            let mut r = [[0.0; N]; 5];
            for i in 0..N {
                let ydiff = yn[i] - y[i];
                let bspl = h * k1[i] - ydiff;
                r[0][i] = y[i];
                r[1][i] = ydiff;
                r[2][i] = bspl;
                r[3][i] = ydiff - h * k7[i] - bspl;
                r[4][i] = h
                    * (D1 * k1[i] + D3 * k3[i] + D4 * k4[i] + D5 * k5[i] + D6 * k6[i] + D7 * k7[i]);
            }
            on_step(&DenseStep { t0: t, h, r });
            y = yn;
            k1 = k7;
            t = if last { t1 } else { t + h };
            if last {
                return Ok(y);
            }
            h = h_new.min(h_max);
        } else {
            last = false;
            h /= (fac11 / 0.9).min(10.0);
        }
        if h.abs() < 1e-14 * t.abs().max(1.0) {
            return Err(Error::NoConvergence(format!(
                "adaptive integrator: step size underflow at t = {t}"
            )));
        }
    }
}

/// Integrate to t1 and also return the solution at the sorted `times` (within [t0, t1]) from
/// the dense output.
pub fn dopri5_sampled<const N: usize, F>(
    f: F,
    t0: f64,
    y0: [f64; N],
    times: &[f64],
    opts: &DopriOptions,
) -> Result<Vec<[f64; N]>>
where
    F: FnMut(f64, &[f64; N]) -> [f64; N],
{
    let Some(&t1) = times.last() else {
        return Ok(Vec::new());
    };
    let mut out = Vec::with_capacity(times.len());
    let mut next = 0;
    while next < times.len() && times[next] <= t0 {
        out.push(y0);
        next += 1;
    }
    let y1 = dopri5(f, t0, y0, t1, opts, |st| {
        while next < times.len() && times[next] <= st.t0 + st.h {
            out.push(st.eval(times[next]));
            next += 1;
        }
    })?;
    while out.len() < times.len() {
        out.push(y1);
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn harmonic_oscillator_and_dense_output() {
        let opts = DopriOptions {
            rtol: 1e-12,
            atol: 1e-14,
            ..Default::default()
        };
        let times: Vec<f64> = (0..=100).map(|i| i as f64 * 0.137).collect();
        let ys = dopri5_sampled(
            |_t, y: &[f64; 2]| [y[1], -y[0]],
            0.0,
            [1.0, 0.0],
            &times,
            &opts,
        )
        .unwrap();
        for (t, y) in times.iter().zip(&ys) {
            assert!((y[0] - t.cos()).abs() < 1e-9, "t={t} y={:?}", y);
            assert!((y[1] + t.sin()).abs() < 1e-9);
        }
    }
}
