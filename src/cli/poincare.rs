//! `pendulab poincare`: stroboscopic section points after the transient (docs/model.md §3),
//! written row by row as they are computed (CSV with RK4 and no control).

use clap::Args;

use crate::analysis::{poincare_points, poincare_points_dopri};
use crate::cli::budget::{JSON_NUMBER_BYTES, POINT_BYTES};
use crate::cli::common::{CommonArgs, IntegratorArg};
use crate::cli::output::{check_outputs, csv_num, num, print_json, Format, Out};
use crate::cli::progress::Progress;
use crate::cli::simulate::check_history;
use crate::error::Result;
use crate::integrate::DopriOptions;
use crate::model::wrap_angle;
use crate::preset::Preset;

#[derive(Debug, Args)]
pub struct PoincareArgs {
    #[command(flatten)]
    pub common: CommonArgs,
    /// Keep β unwrapped (rotating solutions) instead of wrapping it to (−π, π].
    #[arg(long)]
    pub unwrapped: bool,
    /// Write CSV here instead of standard output.
    #[arg(long)]
    pub out: Option<String>,
    /// Print {"period":Ts,"points":[[tau,beta,v],…]} instead of CSV.
    #[arg(long)]
    pub json: bool,
}

/// Section points of a preset with the chosen integrator (β unwrapped).
pub fn section_points(p: &Preset, integrator: IntegratorArg) -> Result<Vec<[f64; 2]>> {
    let rk = p.rk4()?;
    match integrator {
        IntegratorArg::Rk4 => {
            let mut traj = p.trajectory()?;
            poincare_points(&mut traj, p.run.transient, p.run.periods)
        }
        IntegratorArg::Dopri => poincare_points_dopri(
            &rk.model,
            p.x0,
            p.run.tau0,
            rk.period,
            p.run.transient,
            p.run.periods,
            &DopriOptions::default(),
        ),
    }
}

/// Bytes kept per section point: none when RK4 points are streamed as CSV, the point when the
/// integrator or the control law collects them, and the JSON document's numbers.
fn kept_bytes(streamed: bool, json: bool) -> f64 {
    let collected = if streamed && !json { 0.0 } else { POINT_BYTES };
    let doc = if json {
        3.0 * (8.0 + JSON_NUMBER_BYTES) + 32.0
    } else {
        0.0
    };
    collected + doc
}

pub fn run(a: &PoincareArgs) -> Result<()> {
    check_outputs(&[("--out", a.out.as_deref(), Format::Csv)])?;
    let p = a.common.preset()?;
    let streamed = !p.control.is_active() && a.common.integrator == IntegratorArg::Rk4;
    check_history(
        "poincare",
        &p,
        (p.run.periods as f64, "section points"),
        kept_bytes(streamed, a.json),
        "lower --periods",
    )?;
    let period = p.rk4()?.period;
    let tau = |k: usize| p.run.tau0 + (p.run.transient + k + 1) as f64 * period;
    let beta = |b: f64| if a.unwrapped { b } else { wrap_angle(b) };
    if streamed && !a.json {
        let progress = Progress::new(p.run.periods as u64, "section points", false);
        let mut out = Out::to(a.out.as_deref())?;
        out.line("k,tau,beta,v")?;
        let mut traj = p.trajectory()?;
        crate::cli::progress::transient(p.run.transient, |n| traj.skip_periods(n))?;
        for k in 0..p.run.periods {
            let x = traj.advance_period()?;
            out.line(format_args!(
                "{k},{},{},{}",
                csv_num(tau(k)),
                csv_num(beta(x[0])),
                csv_num(x[1])
            ))?;
            if k % 256 == 0 {
                progress.set_position(k as u64);
            }
        }
        progress.finish();
        return out.finish();
    }
    let spinner = Progress::spinner("section points", false);
    let pts = if p.control.is_active() {
        crate::cli::control::require_rk4(&p, a.common.integrator)?;
        crate::cli::control::controlled_section_points(&p)?
    } else {
        section_points(&p, a.common.integrator)?
    };
    spinner.finish();
    if a.json {
        let list: Vec<_> = pts
            .iter()
            .enumerate()
            .map(|(k, x)| serde_json::json!([num(tau(k)), num(beta(x[0])), num(x[1])]))
            .collect();
        return print_json(&serde_json::json!({"period": period, "points": list}));
    }
    let mut out = Out::to(a.out.as_deref())?;
    out.csv(
        "k,tau,beta,v",
        pts.iter().enumerate().map(|(k, x)| {
            format!(
                "{k},{},{},{}",
                csv_num(tau(k)),
                csv_num(beta(x[0])),
                csv_num(x[1])
            )
        }),
    )?;
    out.finish()
}
