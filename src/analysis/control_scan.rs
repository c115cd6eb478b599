//! Parameter scans under control (`pendulab control-scan`): for each value of one parameter the
//! classification, λ1 (two trajectories) and the control effort — e.g. the paper's Figure 8(b),
//! λ1 against γ2. Values run in parallel (rayon); each value's run is independent and
//! deterministic, and the rows come back in the order of the values.

use rayon::prelude::*;

use crate::analysis::controlled::controlled_lyapunov;
use crate::control::spec::{is_control_key, SchemeKind};
use crate::error::{Error, Result};
use crate::preset::Preset;
use crate::registry::{linspace, Spacing};

/// One value of a scan.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct ScanRow {
    pub value: f64,
    /// `period-p`, `chaotic`, `quasi-periodic`, or `diverged`.
    pub classification: String,
    pub period: Option<usize>,
    pub lambda1: f64,
    pub lambda1_error: f64,
    pub rms_u: f64,
    pub max_u: f64,
    /// Final μ (adaptive).
    pub mu: Option<f64>,
}

/// The `--set` key a scan parameter names: a control key (bare, e.g. `T0`, or `control.T0`)
/// or any preset key (`gamma`, `beta0`, …).
pub fn scan_key(param: &str) -> String {
    let bare = param.strip_prefix("control.").unwrap_or(param);
    if is_control_key(bare) && bare != "scheme" {
        format!("control.{bare}")
    } else {
        param.to_string()
    }
}

/// `count` evenly spaced values from `from` to `to` (both included).
pub fn scan_values(from: f64, to: f64, count: usize) -> Result<Vec<f64>> {
    if !from.is_finite() || !to.is_finite() {
        return Err(Error::Input(format!(
            "--from/--to must be finite, got {from} and {to}"
        )));
    }
    if count == 0 {
        return Err(Error::Input("--count must be at least 1".into()));
    }
    Ok(linspace(from, to, count, Spacing::Fraction))
}

/// Scan `param` over `values` with `scheme` on, starting each run from the preset's state.
pub fn control_scan(
    base: &Preset,
    scheme: SchemeKind,
    param: &str,
    values: &[f64],
) -> Result<Vec<ScanRow>> {
    let key = scan_key(param);
    let mut template = base.clone();
    template.control.scheme = scheme;
    // check the key and the template once, before the parallel part
    let first = values.first().copied().unwrap_or(0.0);
    let mut probe = template.clone();
    probe.apply_overrides(&[format!("{key}={first}")])?;
    if key.starts_with("control.") && !probe.control.key_applies(&key["control.".len()..]) {
        return Err(Error::Input(format!(
            "--param {param} is not a parameter of scheme {} (its keys: start, {})",
            scheme.name(),
            scheme.keys().join(", ")
        )));
    }
    // the values integrate on the RK4 grid: one too fast for the step refuses the scan
    for &value in values {
        let mut p = template.clone();
        p.apply_overrides(&[format!("{key}={value}")])?;
        p.check_step().map_err(|e| {
            Error::Input(format!(
                "--param {param} = {}: {e}",
                crate::error::fmt_num(value)
            ))
        })?;
    }
    values
        .par_iter()
        .map(|&value| {
            let mut p = template.clone();
            p.apply_overrides(&[format!("{key}={value}")])?;
            Ok(match controlled_lyapunov(&p) {
                Ok(r) => ScanRow {
                    value,
                    classification: r.attractor.label(),
                    period: r.attractor.period(),
                    lambda1: r.lambda1.exponents[0],
                    lambda1_error: r.lambda1.error[0],
                    rms_u: r.effort.rms,
                    max_u: r.effort.max,
                    mu: r.mu,
                },
                Err(Error::Divergence { .. }) => ScanRow {
                    value,
                    classification: "diverged".into(),
                    period: None,
                    lambda1: f64::NAN,
                    lambda1_error: f64::NAN,
                    rms_u: f64::NAN,
                    max_u: f64::NAN,
                    mu: None,
                },
                Err(e) => return Err(e),
            })
        })
        .collect()
}
