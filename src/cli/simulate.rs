//! `pendulab simulate`: the time history (τ, β, v) after the transient.

use clap::Args;

use crate::cli::common::{CommonArgs, IntegratorArg};
use crate::cli::output::{check_outputs, csv_num, num, print_json, write_csv, Format};
use crate::error::Result;
use crate::integrate::{check_finite, dopri5_sampled, state_rhs, DopriOptions};
use crate::preset::Preset;

#[derive(Debug, Args)]
pub struct SimulateArgs {
    #[command(flatten)]
    pub common: CommonArgs,
    /// Record every N-th RK4 step (the dopri integrator samples the same times).
    #[arg(long, default_value_t = 1)]
    pub every: usize,
    /// Write CSV here instead of standard output.
    #[arg(long)]
    pub out: Option<String>,
    /// Print {"tau":[…],"beta":[…],"v":[…]} instead of CSV.
    #[arg(long)]
    pub json: bool,
}

/// The recorded samples (τ, β, v) of a preset after its transient.
pub fn time_history(p: &Preset, integrator: IntegratorArg, every: usize) -> Result<Vec<[f64; 3]>> {
    let every = every.max(1);
    let mut traj = p.trajectory()?;
    traj.skip_periods(p.run.transient)?;
    let n_samples = p.run.periods * p.run.steps_per_period / every + 1;
    match integrator {
        IntegratorArg::Rk4 => {
            let mut out = Vec::with_capacity(n_samples);
            out.push([traj.tau(), traj.x[0], traj.x[1]]);
            for _ in 1..n_samples {
                traj.advance(every)?;
                out.push([traj.tau(), traj.x[0], traj.x[1]]);
            }
            Ok(out)
        }
        IntegratorArg::Dopri => {
            let model = p.model()?;
            let t_start = p.run.tau0;
            let t_rec = traj
                .rk
                .tau((p.run.transient * p.run.steps_per_period) as u64);
            let times: Vec<f64> = (0..n_samples)
                .map(|i| t_rec + (i * every) as f64 * traj.rk.h)
                .collect();
            let ys = dopri5_sampled(
                state_rhs(&model),
                t_start,
                p.x0,
                &times,
                &DopriOptions::default(),
            )?;
            times
                .iter()
                .zip(ys)
                .map(|(t, y)| check_finite(*t, y).map(|_| [*t, y[0], y[1]]))
                .collect()
        }
    }
}

pub fn run(a: &SimulateArgs) -> Result<()> {
    check_outputs(&[("--out", a.out.as_deref(), Format::Csv)])?;
    let p = a.common.preset()?;
    if p.control.is_active() {
        return crate::cli::control::simulate(
            &p,
            a.common.integrator,
            a.every,
            a.out.as_deref(),
            a.json,
        );
    }
    let rows = time_history(&p, a.common.integrator, a.every)?;
    if a.json {
        let col = |i: usize| rows.iter().map(|r| num(r[i])).collect::<Vec<_>>();
        return print_json(&serde_json::json!({"tau": col(0), "beta": col(1), "v": col(2)}));
    }
    write_csv(
        a.out.as_deref(),
        "tau,beta,v",
        rows.iter()
            .map(|r| format!("{},{},{}", csv_num(r[0]), csv_num(r[1]), csv_num(r[2]))),
    )
}
