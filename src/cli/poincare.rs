//! `pendulab poincare`: stroboscopic section points after the transient (docs/model.md §3).

use clap::Args;

use crate::analysis::{poincare_points, poincare_points_dopri};
use crate::cli::common::{CommonArgs, IntegratorArg};
use crate::cli::output::{check_outputs, csv_num, num, print_json, write_csv, Format};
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

pub fn run(a: &PoincareArgs) -> Result<()> {
    check_outputs(&[("--out", a.out.as_deref(), Format::Csv)])?;
    let p = a.common.preset()?;
    let pts = if p.control.is_active() {
        crate::cli::control::require_rk4(&p, a.common.integrator)?;
        crate::cli::control::controlled_section_points(&p)?
    } else {
        section_points(&p, a.common.integrator)?
    };
    let period = p.rk4()?.period;
    let tau = |k: usize| p.run.tau0 + (p.run.transient + k + 1) as f64 * period;
    let beta = |b: f64| if a.unwrapped { b } else { wrap_angle(b) };
    if a.json {
        let list: Vec<_> = pts
            .iter()
            .enumerate()
            .map(|(k, x)| serde_json::json!([num(tau(k)), num(beta(x[0])), num(x[1])]))
            .collect();
        return print_json(&serde_json::json!({"period": period, "points": list}));
    }
    write_csv(
        a.out.as_deref(),
        "k,tau,beta,v",
        pts.iter().enumerate().map(|(k, x)| {
            format!(
                "{k},{},{},{}",
                csv_num(tau(k)),
                csv_num(beta(x[0])),
                csv_num(x[1])
            )
        }),
    )
}
