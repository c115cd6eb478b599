//! `pendulab lyapunov`: the Lyapunov spectrum, λ1 by two trajectories, Kaplan–Yorke dimensions
//! and the attractor's classification.

use clap::Args;

use crate::analysis::classify::{classify, classify_checked, PERIOD_TOL};
use crate::analysis::lyapunov::require_periods;
use crate::analysis::lyapunov::{Benettin, TwoTrajectory};
use crate::analysis::{lyapunov_spectrum_dopri, Attractor, LyapunovEstimate};
use crate::cli::budget::short;
use crate::cli::common::{positive_count, CommonArgs, IntegratorArg};
use crate::cli::output::{
    attractor_fields, attractor_text, check_outputs, error_text, num, print_json, Fields,
    FigureArgs, Out, OutputArgs,
};
use crate::cli::progress::Progress;
use crate::cli::provenance::{self, Provenance};
use crate::error::{fmt_num, Error, Result};
use crate::integrate::DopriOptions;
use crate::plot::figures::LyapunovFigure;
use crate::preset::Preset;

#[derive(Debug, Args)]
pub struct LyapunovArgs {
    #[command(flatten)]
    pub common: CommonArgs,
    /// Skip the two-trajectory (Wolf) estimate of λ1.
    #[arg(long)]
    pub no_two_trajectory: bool,
    /// How many exponents the spectrum of a law with a state of its own has: the K largest of
    /// the delay system on its discretised history (delayed feedback, default 4; at most
    /// 2 + 2⌈τd/h⌉), or of (β, v, μ) under adaptive control (default and at most 3). Example:
    /// `pendulab lyapunov --preset control-delayed --exponents 6`.
    #[arg(long, value_name = "K", value_parser = positive_count)]
    pub exponents: Option<usize>,
    /// Print one JSON object: exponents, sum, expected_sum, error, kaplan_yorke_flow,
    /// kaplan_yorke_map, classification, period, periods_integrated, …
    #[arg(long)]
    pub json: bool,
    #[command(flatten)]
    pub figure: FigureArgs,
    #[command(flatten)]
    pub output: OutputArgs,
}

/// Everything `pendulab lyapunov` reports.
#[derive(Debug, Clone)]
pub struct LyapunovReport {
    pub benettin: LyapunovEstimate,
    pub two_trajectory: Option<LyapunovEstimate>,
    /// What [`classify`] makes of the run (with no error bar it cannot say "chaotic").
    pub attractor: Attractor,
    /// Why the run is left unclassified, when it is ([`classify_checked`]): a run too short
    /// for an error bar, or a λ1 that is not finite.
    pub unclassified: Option<String>,
    pub expected_sum: f64,
    /// Benettin's running (λ1, λ2) after each averaged period (RK4 only; empty with the
    /// adaptive integrator, whose run keeps no history).
    pub running: Vec<[f64; 2]>,
    /// The running two-trajectory λ1, when computed.
    pub two_running: Option<Vec<f64>>,
}

/// Benettin (RK4 or the adaptive reference), optionally the two-trajectory λ1, and the
/// classification from the same run's section points.
pub fn lyapunov_report(
    p: &Preset,
    integrator: IntegratorArg,
    two_trajectory: bool,
) -> Result<LyapunovReport> {
    require_periods(p.run.periods)?;
    let model = p.model()?;
    let period = std::f64::consts::TAU / p.run.section.omega(&p.params);
    let (est, pts, running) = match integrator {
        IntegratorArg::Rk4 => {
            let mut traj = p.trajectory()?;
            traj.skip_periods(p.run.transient)?;
            let mut b = Benettin::new(traj);
            let pts = (0..p.run.periods)
                .map(|_| b.advance_period())
                .collect::<Result<Vec<_>>>()?;
            (b.estimate(), pts, b.history.running)
        }
        IntegratorArg::Dopri => {
            let (est, pts) = lyapunov_spectrum_dopri(
                &model,
                p.x0,
                p.run.tau0,
                period,
                p.run.transient,
                p.run.periods,
                &DopriOptions::default(),
            )?;
            (est, pts, Vec::new())
        }
    };
    if est.exponents.iter().any(|l| !l.is_finite()) {
        return Err(Error::NoConvergence(format!(
            "lyapunov: the exponents are not finite (λ = {}, {}): the tangent frame overflowed; \
             raise --steps-per-period or use --integrator dopri",
            fmt_num(est.exponents[0]),
            fmt_num(est.exponents[1])
        )));
    }
    let (two, two_running) = if two_trajectory {
        let mut traj = p.trajectory()?;
        traj.skip_periods(p.run.transient)?;
        let mut t = TwoTrajectory::new(traj, 1e-8);
        for _ in 0..p.run.periods {
            t.advance_period()?;
        }
        let running = t.history.running.iter().map(|r| r[0]).collect();
        (Some(t.estimate()), Some(running))
    } else {
        (None, None)
    };
    let error = est.checked_error().map(|e| e[0]);
    Ok(LyapunovReport {
        attractor: classify(&pts, est.exponents[0], est.error[0], PERIOD_TOL),
        unclassified: classify_checked(&pts, est.exponents[0], error, PERIOD_TOL).err(),
        benettin: est,
        two_trajectory: two,
        expected_sum: -p.params.c,
        running,
        two_running,
    })
}

/// The error bar of exponent `i`, or why there is none.
fn error_of(e: &LyapunovEstimate, i: usize) -> std::result::Result<f64, String> {
    e.checked_error().map(|err| err[i])
}

impl LyapunovReport {
    /// The JSON object of `lyapunov --json`: every value that cannot be given is null with a
    /// `KEY_reason`.
    pub fn to_json(&self, prov: &Provenance) -> serde_json::Value {
        let e = &self.benettin;
        let errors = e.checked_error();
        let f = Fields::from(serde_json::json!({
            "provenance": prov.json(),
            "exponents": [num(e.exponents[0]), num(e.exponents[1])],
            "periods_integrated": e.periods,
            "units": "natural log per unit tau",
            "control": {"scheme": "none", "rms_u": 0.0, "max_u": 0.0},
        }))
        .num("sum", Ok(e.exponents[0] + e.exponents[1]))
        .num("expected_sum", Ok(self.expected_sum))
        .num("error", errors.clone().map(|x| x[0].max(x[1])))
        .value(
            "errors",
            errors.map(|x| serde_json::json!([num(x[0]), num(x[1])])),
        )
        .num("kaplan_yorke_flow", Ok(e.kaplan_yorke_flow()))
        .num("kaplan_yorke_map", Ok(e.kaplan_yorke_map()));
        let f = attractor_fields(f, &self.attractor, self.unclassified.as_ref());
        let two = self.two_trajectory.as_ref().map(|t| {
            Fields::default()
                .num("value", Ok(t.exponents[0]))
                .num("error", error_of(t, 0))
                .build()
        });
        f.opt(
            "lambda1_two_trajectory",
            two,
            "not computed (--no-two-trajectory)",
        )
        .build()
    }
}

/// The figure of the running exponents.
fn lyapunov_figure(
    a: &LyapunovArgs,
    p: &Preset,
    r: &LyapunovReport,
    prov: &Provenance,
) -> Result<()> {
    if !a.figure.any() {
        return Ok(());
    }
    let figure = LyapunovFigure {
        title: format!("Running Lyapunov exponents, preset {}", p.name),
        running: r.running.clone(),
        two_trajectory: r.two_running.clone(),
        error: r.benettin.checked_error().ok(),
        expected_sum: r.expected_sum,
    };
    a.figure.save(&figure, &prov.json())
}

pub fn run(a: &LyapunovArgs) -> Result<()> {
    a.figure.check()?;
    let [png, svg] = a.figure.outputs();
    check_outputs(&[png, svg])?;
    let p = a.common.preset()?;
    // Benettin's run, and as many steps again for the two trajectories
    let runs = if a.no_two_trajectory { 1.0 } else { 2.0 };
    crate::cli::budget::Budget::current().serial().steps(
        "lyapunov",
        &format!(
            "--transient {} --periods {}",
            short(p.run.transient as f64),
            short(p.run.periods as f64)
        ),
        runs * (p.run.transient + p.run.periods) as f64 * p.run.steps_per_period as f64,
        "lower --periods or --transient",
    )?;
    let prov = provenance::of_run("lyapunov", &a.common, &p)?;
    if p.control.is_active() {
        if a.figure.any() {
            return Err(Error::Input(
                "--png/--svg of lyapunov draws the uncontrolled run's running exponents; with \
                 control on, drop the figure or add --control none"
                    .into(),
            ));
        }
        return crate::cli::control::lyapunov(
            &p,
            a.common.integrator,
            (a.exponents, a.json, a.output.quiet),
            &prov,
        );
    }
    if a.exponents.is_some() {
        return Err(Error::Input(
            "--exponents applies to delayed feedback and adaptive control; the uncontrolled \
             spectrum is the 2 exponents of (β, v)"
                .into(),
        ));
    }
    if a.figure.any() && a.common.integrator == IntegratorArg::Dopri {
        return Err(Error::Input(
            "--png/--svg of lyapunov draws the running exponents of the RK4 run; the adaptive \
             integrator keeps none: drop --integrator dopri or the figure"
                .into(),
        ));
    }
    let spinner = Progress::spinner("Lyapunov exponents", a.output.quiet);
    let r = lyapunov_report(&p, a.common.integrator, !a.no_two_trajectory)?;
    spinner.finish();
    lyapunov_figure(a, &p, &r, &prov)?;
    if a.json {
        return print_json(&r.to_json(&prov));
    }
    let e = &r.benettin;
    let mut out = Out::stdout();
    out.line(format_args!("preset            {}", p.name))?;
    out.line(format_args!("set               {}", prov.changed_text()))?;
    out.line(format_args!(
        "exponents         λ1 = {:+.6} {}   λ2 = {:+.6} {}   (per unit τ; × 1/ln 2 for bits)",
        e.exponents[0],
        error_text(error_of(e, 0)),
        e.exponents[1],
        error_text(error_of(e, 1))
    ))?;
    out.line(format_args!(
        "sum               {:+.8}   (expected −c = {:+.8})",
        e.exponents[0] + e.exponents[1],
        r.expected_sum
    ))?;
    if let Some(t) = &r.two_trajectory {
        out.line(format_args!(
            "λ1 two-trajectory {:+.6} {}",
            t.exponents[0],
            error_text(error_of(t, 0))
        ))?;
    }
    out.line(format_args!(
        "Kaplan–Yorke      D = {:.4} (flow), {:.4} (section map)",
        e.kaplan_yorke_flow(),
        e.kaplan_yorke_map()
    ))?;
    out.line(format_args!(
        "attractor         {}",
        attractor_text(&r.attractor, r.unclassified.as_ref())
    ))?;
    out.line(format_args!("periods averaged  {}", e.periods))?;
    out.finish()
}
