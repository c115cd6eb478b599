//! `pendulab poincare`: stroboscopic section points after the transient (docs/model.md §3),
//! written row by row as they are computed (CSV with RK4 and no control).

use clap::Args;

use crate::analysis::classify::PERIOD_TOL;
use crate::analysis::{poincare_points, poincare_points_dopri};
use crate::cli::budget::{JSON_NUMBER_BYTES, POINT_BYTES};
use crate::cli::common::{CommonArgs, IntegratorArg};
use crate::cli::output::{
    check_outputs, csv_num, num, print_json, Columns, FigureArgs, Format, Out, OutputArgs,
};
use crate::cli::progress::Progress;
use crate::cli::provenance::{self, Provenance};
use crate::cli::simulate::check_history;
use crate::error::Result;
use crate::integrate::section::detect_period;
use crate::integrate::DopriOptions;
use crate::model::wrap_angle;
use crate::plot::figures::SectionFigure;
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
    /// Print one JSON object instead of CSV: provenance, units, section_period and rows
    /// [{k, tau, beta, v}, …] (docs/output.md).
    #[arg(long)]
    pub json: bool,
    #[command(flatten)]
    pub figure: FigureArgs,
    #[command(flatten)]
    pub output: OutputArgs,
}

/// The columns of `poincare`: (name, unit).
pub const COLUMNS: Columns<'static> = Columns(&[
    ("k", "section period index after the transient"),
    ("tau", "dimensionless time"),
    ("beta", "rad (wrapped to (-pi, pi] unless --unwrapped)"),
    ("v", "rad per unit tau"),
]);

/// The longest orbit whose points the figure colours one by one.
const FIGURE_MAX_PERIOD: usize = 8;

/// Draw the section figure of the points (β as shown, v).
fn section_figure(a: &PoincareArgs, p: &Preset, pts: &[[f64; 2]], prov: &Provenance) -> Result<()> {
    if !a.figure.any() {
        return Ok(());
    }
    let period = detect_period(pts, FIGURE_MAX_PERIOD, PERIOD_TOL).map(|(n, _)| n);
    let beta = |b: f64| if a.unwrapped { b } else { wrap_angle(b) };
    let figure = SectionFigure {
        title: format!("Poincaré section, preset {}", p.name),
        points: pts.iter().map(|x| (beta(x[0]), x[1])).collect(),
        unwrapped: a.unwrapped,
        period,
    };
    a.figure.save(&figure, &prov.json())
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
fn kept_bytes(streamed: bool, json: bool, figure: bool) -> f64 {
    let collected = if streamed && !json && !figure {
        0.0
    } else {
        POINT_BYTES
    };
    let doc = if json {
        4.0 * (8.0 + JSON_NUMBER_BYTES) + 96.0
    } else {
        0.0
    };
    collected + doc
}

pub fn run(a: &PoincareArgs) -> Result<()> {
    a.figure.check()?;
    let [png, svg] = a.figure.outputs();
    check_outputs(&[("--out", a.out.as_deref(), Format::Csv), png, svg])?;
    let p = a.common.preset()?;
    let streamed = !p.control.is_active() && a.common.integrator == IntegratorArg::Rk4;
    check_history(
        "poincare",
        &p,
        (p.run.periods as f64, "section points"),
        kept_bytes(streamed, a.json, a.figure.any()),
        "lower --periods",
    )?;
    let prov = provenance::of_run("poincare", &a.common, &p)?;
    let period = p.rk4()?.period;
    let tau = |k: usize| p.run.tau0 + (p.run.transient + k + 1) as f64 * period;
    let beta = |b: f64| if a.unwrapped { b } else { wrap_angle(b) };
    let quiet = a.output.quiet;
    if streamed && !a.json {
        let progress = Progress::new(p.run.periods as u64, "section points", quiet);
        let mut out = Out::to(a.out.as_deref())?;
        out.provenance(&a.output, &prov.csv_line())?;
        out.line(COLUMNS.header())?;
        let mut traj = p.trajectory()?;
        crate::cli::progress::transient(p.run.transient, quiet, |n| traj.skip_periods(n))?;
        let mut drawn = Vec::new();
        for k in 0..p.run.periods {
            let x = traj.advance_period()?;
            out.line(format_args!(
                "{k},{},{},{}",
                csv_num(tau(k)),
                csv_num(beta(x[0])),
                csv_num(x[1])
            ))?;
            if a.figure.any() {
                drawn.push(x);
            }
            if k % 256 == 0 {
                progress.set_position(k as u64);
            }
        }
        progress.finish();
        out.finish()?;
        return section_figure(a, &p, &drawn, &prov);
    }
    let spinner = Progress::spinner("section points", quiet);
    let pts = if p.control.is_active() {
        crate::cli::control::require_rk4(&p, a.common.integrator)?;
        crate::cli::control::controlled_section_points(&p)?
    } else {
        section_points(&p, a.common.integrator)?
    };
    spinner.finish();
    section_figure(a, &p, &pts, &prov)?;
    if a.json {
        let rows = pts
            .iter()
            .enumerate()
            .map(|(k, x)| COLUMNS.record([k.into(), num(tau(k)), num(beta(x[0])), num(x[1])]))
            .collect();
        let fields = serde_json::json!({"section_period": num(period)});
        return print_json(&COLUMNS.document(prov.json(), fields, rows));
    }
    let mut out = Out::to(a.out.as_deref())?;
    out.provenance(&a.output, &prov.csv_line())?;
    out.csv(
        &COLUMNS.header(),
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
