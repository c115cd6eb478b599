//! `pendulab lyapunov`: the Lyapunov spectrum, λ1 by two trajectories, Kaplan–Yorke dimensions
//! and the attractor's classification.

use clap::Args;

use crate::analysis::classify::{classify, PERIOD_TOL};
use crate::analysis::{
    largest_lyapunov_two_trajectory, lyapunov_spectrum, lyapunov_spectrum_dopri, Attractor,
    LyapunovEstimate,
};
use crate::cli::common::{CommonArgs, IntegratorArg};
use crate::cli::output::{num, print_json, Out};
use crate::error::Result;
use crate::integrate::DopriOptions;
use crate::preset::Preset;

#[derive(Debug, Args)]
pub struct LyapunovArgs {
    #[command(flatten)]
    pub common: CommonArgs,
    /// Skip the two-trajectory (Wolf) estimate of λ1.
    #[arg(long)]
    pub no_two_trajectory: bool,
    /// Print one JSON object: exponents, sum, expected_sum, error, kaplan_yorke_flow,
    /// kaplan_yorke_map, classification, period, periods_integrated, …
    #[arg(long)]
    pub json: bool,
}

/// Everything `pendulab lyapunov` reports.
#[derive(Debug, Clone)]
pub struct LyapunovReport {
    pub benettin: LyapunovEstimate,
    pub two_trajectory: Option<LyapunovEstimate>,
    pub attractor: Attractor,
    pub expected_sum: f64,
}

/// Benettin (RK4 or the adaptive reference), optionally the two-trajectory λ1, and the
/// classification from the same run's section points.
pub fn lyapunov_report(
    p: &Preset,
    integrator: IntegratorArg,
    two_trajectory: bool,
) -> Result<LyapunovReport> {
    let rk = p.rk4()?;
    let (est, pts) = match integrator {
        IntegratorArg::Rk4 => lyapunov_spectrum(rk.clone(), p.x0, p.run.transient, p.run.periods)?,
        IntegratorArg::Dopri => lyapunov_spectrum_dopri(
            &rk.model,
            p.x0,
            p.run.tau0,
            rk.period,
            p.run.transient,
            p.run.periods,
            &DopriOptions::default(),
        )?,
    };
    let two = if two_trajectory {
        Some(largest_lyapunov_two_trajectory(
            rk,
            p.x0,
            p.run.transient,
            p.run.periods,
        )?)
    } else {
        None
    };
    Ok(LyapunovReport {
        attractor: classify(&pts, est.exponents[0], est.error[0], PERIOD_TOL),
        benettin: est,
        two_trajectory: two,
        expected_sum: -p.params.c,
    })
}

impl LyapunovReport {
    /// The JSON object of `lyapunov --json`.
    pub fn to_json(&self) -> serde_json::Value {
        let e = &self.benettin;
        let rotation = match self.attractor {
            Attractor::Periodic { rotation, .. } => num(rotation),
            _ => serde_json::Value::Null,
        };
        serde_json::json!({
            "exponents": [num(e.exponents[0]), num(e.exponents[1])],
            "sum": num(e.exponents[0] + e.exponents[1]),
            "expected_sum": num(self.expected_sum),
            "error": num(e.error[0].max(e.error[1])),
            "errors": [num(e.error[0]), num(e.error[1])],
            "kaplan_yorke_flow": num(e.kaplan_yorke_flow()),
            "kaplan_yorke_map": num(e.kaplan_yorke_map()),
            "classification": self.attractor.label(),
            "period": self.attractor.period(),
            "rotation_number": rotation,
            "periods_integrated": e.periods,
            "units": "natural log per unit tau",
            "control": {"scheme": "none", "rms_u": 0.0, "max_u": 0.0},
            "lambda1_two_trajectory": self.two_trajectory.as_ref().map(|t| serde_json::json!({
                "value": num(t.exponents[0]), "error": num(t.error[0]),
            })),
        })
    }
}

pub fn run(a: &LyapunovArgs) -> Result<()> {
    let p = a.common.preset()?;
    if p.control.is_active() {
        return crate::cli::control::lyapunov(&p, a.common.integrator, a.json);
    }
    let r = lyapunov_report(&p, a.common.integrator, !a.no_two_trajectory)?;
    if a.json {
        return print_json(&r.to_json());
    }
    let e = &r.benettin;
    let mut out = Out::stdout();
    out.line(format_args!("preset            {}", p.name))?;
    out.line(format_args!(
        "exponents         λ1 = {:+.6} ± {:.1e}   λ2 = {:+.6} ± {:.1e}   (per unit τ; × 1/ln 2 for bits)",
        e.exponents[0], e.error[0], e.exponents[1], e.error[1]
    ))?;
    out.line(format_args!(
        "sum               {:+.8}   (expected −c = {:+.8})",
        e.exponents[0] + e.exponents[1],
        r.expected_sum
    ))?;
    if let Some(t) = &r.two_trajectory {
        out.line(format_args!(
            "λ1 two-trajectory {:+.6} ± {:.1e}",
            t.exponents[0], t.error[0]
        ))?;
    }
    out.line(format_args!(
        "Kaplan–Yorke      D = {:.4} (flow), {:.4} (section map)",
        e.kaplan_yorke_flow(),
        e.kaplan_yorke_map()
    ))?;
    match r.attractor {
        Attractor::Periodic { period, rotation } if rotation != 0.0 => out.line(format_args!(
            "attractor         period-{period}, rotating: {rotation:+.4} turns per period"
        ))?,
        ref a => out.line(format_args!("attractor         {}", a.label()))?,
    }
    out.line(format_args!("periods averaged  {}", e.periods))?;
    out.finish()
}
