//! `pendulab orbit`: a periodic orbit by incremental harmonic balance, its Floquet stability,
//! a check against RK4 started on it, and optionally its branch under continuation in one
//! parameter (docs/model.md §4, paper §4 and Figure 2).

mod plot;

use plot::{BranchFigure, OrbitFigure};

use std::f64::consts::TAU;

use clap::{Args, ValueEnum};
use rustfft::num_complex::Complex64;

use crate::analysis::bifurcation::SweptParameter;
use crate::cli::budget::{short, Budget};
use crate::cli::common::{finite, positive_count, CommonArgs};
use crate::cli::output::{check_outputs, num, print_json, Fields, FigureArgs, Format, Out};
use crate::cli::progress::Progress;
use crate::cli::provenance::{self, Provenance};
use crate::error::{fmt_num, Error, Result};
use crate::integrate::{Rk4, Section};
use crate::model::Model;
use crate::periodic::bifurcation_curve::{
    continue_curve, BifurcationCurve, CurveConfig, CurveKind,
};
use crate::periodic::cascade::{
    cascade, follow_to, simulated_period, Cascade, CascadeConfig, FEIGENBAUM_DELTA,
};
use crate::periodic::continuation::with_param;
use crate::periodic::floquet::FLOQUET_STEPS_PER_PERIOD;
use crate::periodic::ihb::common_period_multiple;
use crate::periodic::skeleton::switch_towards_end;
use crate::periodic::{
    continue_branch, floquet_hb, guess_from_simulation, Branch, ContinuationConfig, EventKind,
    Floquet, HarmonicBalance, HbConfig, HbOrbit,
};
use crate::plot::param_axis_label;
use crate::preset::Preset;

#[derive(Debug, Args)]
pub struct OrbitArgs {
    #[command(flatten)]
    pub common: CommonArgs,
    /// Subharmonic order q: the orbit's period is q drive periods (q·T_c if eta_s ≠ eta).
    #[arg(long, default_value_t = 1, value_parser = positive_count)]
    pub subharmonic: usize,
    /// Number of harmonics N of the series (default 12·q).
    #[arg(long, value_parser = positive_count)]
    pub harmonics: Option<usize>,
    /// Starting guess: the simulated attractor from the preset's initial state, or the
    /// constant β = beta0 (all harmonics zero).
    #[arg(long, value_enum, default_value_t = GuessArg::FromSimulation)]
    pub guess: GuessArg,
    /// Whole turns of β per orbit period for a running orbit (default: those of the simulated
    /// attractor with --guess from-simulation, 0 with --guess zero).
    #[arg(long, allow_hyphen_values = true)]
    pub rotation: Option<i64>,
    /// Continue the orbit in parameter NAME from A to B (pseudo-arclength), e.g. gamma:1.9:1.4.
    /// The orbit is first computed at NAME = A.
    #[arg(long = "continue", value_name = "NAME:A:B")]
    pub continue_: Option<String>,
    /// Initial arclength step of the continuation (default |B − A|/100).
    #[arg(long, value_parser = finite)]
    pub step: Option<f64>,
    /// Largest number of branch points.
    #[arg(long, default_value_t = 2000, value_parser = positive_count)]
    pub max_points: usize,
    /// At the first period doubling found, switch to the period-2q branch and continue it to B.
    #[arg(long)]
    pub switch_at_pd: bool,
    /// With --continue: follow the first period doubling (multiplier −1) of the branch in a
    /// second parameter NAME over [A, B], both ways from its value (the harmonic-balance residual
    /// and Hill's bordered test function, by pseudo-arclength), e.g. --set gamma=1.9 --continue
    /// gamma:1.9:1.4 --continue-pd d:0:0.5. The curve CSV goes to --curve-out or standard output.
    #[arg(long, value_name = "NAME:A:B")]
    pub continue_pd: Option<String>,
    /// With --continue: follow the first fold (multiplier +1) of the branch in a second
    /// parameter NAME over [A, B], e.g. --continue eta:1.3:0.5 --continue-fold c:0.02:0.2.
    #[arg(long, value_name = "NAME:A:B")]
    pub continue_fold: Option<String>,
    /// Write the curves of --continue-pd / --continue-fold as CSV here:
    /// curve,NAME1,NAME2,mult1,mult2,multiplier_error,codim2 (codimension-two rows carry only
    /// the two parameters and their kind).
    #[arg(long, value_name = "F.csv")]
    pub curve_out: Option<String>,
    /// Follow the period-doubling cascade in NAME from A towards B: the period-q orbit (solved at
    /// the preset's value and followed to A) is continued to its doubling, the branch switched
    /// to 2q, and so on until harmonic balance cannot resolve the orbit, e.g. gamma:1.4:2.1.
    /// Prints each doubling value and δn = (γn − γn−1)/(γn+1 − γn); --out writes them as CSV.
    #[arg(long, value_name = "NAME:A:B", conflicts_with_all = ["continue_", "switch_at_pd"])]
    pub cascade: Option<String>,
    /// With --cascade: the largest period q (in drive periods) followed.
    #[arg(long, default_value_t = 32, value_parser = positive_count)]
    pub max_subharmonic: usize,
    /// With --cascade: do not check each doubling against simulated attractors (period q just
    /// below it, 2q just above).
    #[arg(long)]
    pub no_confirm: bool,
    /// Print one JSON object instead of text.
    #[arg(long)]
    pub json: bool,
    /// With --continue: write the branch CSV param,amplitude,mean,stable,mult1,mult2,event here
    /// (standard output without --out or --json). Complex multipliers are written a+bi.
    #[arg(long)]
    pub out: Option<String>,
    /// The figure (--png F.png, --svg F.svg, --caption TEXT): with --continue the branches
    /// (amplitude against the parameter, stable stretches solid, unstable dashed, folds and
    /// period doublings marked), otherwise the phase portrait with the IHB orbit as markers over
    /// the RK4 solution started on it.
    #[command(flatten)]
    pub figure: FigureArgs,
    /// Leave out the first line of each CSV, the `# pendulab VERSION command=… preset=…`
    /// comment naming how the rows were made (docs/output.md).
    #[arg(long)]
    pub no_header: bool,
}

/// Write a CSV table to the file `path` (standard output without one): the provenance comment
/// (unless `--no-header`), the header and the rows.
fn csv_to(
    path: Option<&str>,
    a: &OrbitArgs,
    prov: &Provenance,
    header: &str,
    rows: impl Iterator<Item = String>,
) -> Result<()> {
    let mut w = Out::to(path)?;
    if !a.no_header {
        w.line(prov.csv_line())?;
    }
    w.csv(header, rows)?;
    w.finish()
}

/// `--guess` values.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum GuessArg {
    FromSimulation,
    Zero,
}

/// The continuation request NAME:A:B.
fn parse_continue(s: &str) -> Result<(String, f64, f64)> {
    parse_range("--continue", s)
}

/// A range flag's NAME:A:B (`flag` names it in the messages).
fn parse_range(flag: &str, s: &str) -> Result<(String, f64, f64)> {
    let parts: Vec<&str> = s.split(':').collect();
    let bad = || {
        Error::Input(format!(
            "{flag} expects NAME:A:B with numbers A != B (e.g. gamma:1.9:1.4), got '{s}'"
        ))
    };
    if parts.len() != 3 {
        return Err(bad());
    }
    let a: f64 = parts[1].trim().parse().map_err(|_| bad())?;
    let b: f64 = parts[2].trim().parse().map_err(|_| bad())?;
    if !(a.is_finite() && b.is_finite()) || a == b {
        return Err(bad());
    }
    let name = parts[0].trim().to_string();
    if !crate::model::PARAM_NAMES.contains(&name.as_str()) {
        return Err(Error::Input(format!(
            "{flag}: unknown parameter '{name}' (one of {})",
            crate::model::PARAM_NAMES.join(", ")
        )));
    }
    Ok((name, a, b))
}

/// Seconds one harmonic-balance solve with `n` unknowns takes on one core, per n³ (the dense
/// LU factorisations of the Newton iterations; measured: 3.4 s for n = 1201).
const SOLVE_SECONDS_PER_CUBE: f64 = 2e-9;

/// The harmonics N the arguments ask for (default 12·q).
fn harmonics(a: &OrbitArgs) -> f64 {
    a.harmonics
        .map_or(12.0 * a.subharmonic as f64, |n| n as f64)
}

/// Refuse, before any work, an orbit whose Jacobian matrices (n = 2N + 1 unknowns: the
/// Jacobian, its factorisation and the continuation's bordered copy, n² numbers each) exceed
/// the memory limit, or whose solves (one per branch point with --continue) or simulated
/// guess (the transient of `p`, in whole orbit periods, on one core) take too long.
fn check_orbit_cost(a: &OrbitArgs, p: &Preset) -> Result<()> {
    let budget = Budget::current();
    if a.guess == GuessArg::FromSimulation {
        let q = a.subharmonic.max(1) as f64;
        let k = common_period_multiple(&p.params).map_or(1.0, |k| k as f64);
        let periods = (p.run.transient as f64 / q).ceil().max(1.0) * q * k;
        budget.serial().steps(
            "orbit",
            &format!(
                "--transient {} (the simulated guess)",
                short(p.run.transient as f64)
            ),
            periods * p.run.steps_per_period as f64,
            "lower --transient, or give --guess zero",
        )?;
    }
    let n_harm = harmonics(a);
    let cause = match a.harmonics {
        Some(_) => format!("--harmonics {}", short(n_harm)),
        None => format!(
            "--subharmonic {} (harmonics 12·q = {})",
            short(a.subharmonic as f64),
            short(n_harm)
        ),
    };
    let n = 2.0 * n_harm + 1.0;
    let samples = (8.0 * n_harm).max(64.0).log2().ceil().exp2();
    budget.keep(
        "orbit",
        &cause,
        3.0 * n * n + 8.0 * samples,
        "numbers",
        8.0,
        "lower --harmonics or --subharmonic",
    )?;
    let solves = if a.continue_.is_some() {
        1.0 + a.max_points as f64
    } else {
        1.0
    };
    budget.work(
        "orbit",
        &cause,
        &format!(
            "{} harmonic-balance solves of {} unknowns",
            short(solves),
            short(n)
        ),
        solves * SOLVE_SECONDS_PER_CUBE * n * n * n,
        "lower --harmonics, --subharmonic or --max-points",
    )
}

/// Solve the orbit the arguments ask for at the preset's parameters.
pub fn solve_orbit(p: &Preset, a: &OrbitArgs) -> Result<HbOrbit> {
    let model = Model::new(p.params)?;
    let q = a.subharmonic;
    let mut cfg = HbConfig {
        harmonics: a.harmonics.unwrap_or(12 * q.max(1)),
        subharmonic: q,
        ..HbConfig::default()
    };
    let guess = match a.guess {
        GuessArg::FromSimulation => {
            let (g, r) = guess_from_simulation(
                &model,
                p.x0,
                &cfg,
                p.run.transient.div_ceil(q.max(1)),
                p.run.steps_per_period,
            )?;
            cfg.rotation = a.rotation.unwrap_or(r);
            g
        }
        GuessArg::Zero => {
            cfg.rotation = a.rotation.unwrap_or(0);
            let mut g = vec![0.0; cfg.unknowns()];
            g[0] = p.x0[0];
            g
        }
    };
    HarmonicBalance::new(cfg)?.solve(&model, &guess)
}

/// Max |x_HB − x_RK4| over `orbits` orbit periods of RK4 (`steps_per_period` per drive period)
/// started on the orbit's state at τ = 0.
pub fn rk4_check(model: &Model, orbit: &HbOrbit, steps_per_period: usize, orbits: usize) -> f64 {
    let per = (orbit.period / model.drive_period()).round().max(1.0) as usize;
    let rk = Rk4::new(*model, Section::Eta, steps_per_period, 0.0);
    let mut x = orbit.state(0.0);
    let shift = TAU * orbit.config.rotation as f64;
    let mut err: f64 = 0.0;
    let steps = steps_per_period * per;
    for k in 0..(steps * orbits) as u64 {
        x = rk.step(k, x, &crate::integrate::NoTorque);
        let tau = rk.tau(k + 1);
        let turns = ((k + 1) / steps as u64) as f64;
        let hb = orbit.state(tau - turns * orbit.period);
        let d = (x[0] - turns * shift - hb[0])
            .abs()
            .max((x[1] - hb[1]).abs());
        err = err.max(d);
        if !err.is_finite() {
            break;
        }
    }
    err
}

fn mult_json(f: &Floquet) -> serde_json::Value {
    serde_json::json!(f
        .multipliers
        .iter()
        .map(|m| serde_json::json!({"re": num(m.re), "im": num(m.im), "abs": num(m.norm())}))
        .collect::<Vec<_>>())
}

fn mult_text(m: Complex64) -> String {
    if m.im == 0.0 {
        format!("{:.10}", m.re)
    } else {
        format!("{:.10}{:+.10}i", m.re, m.im)
    }
}

/// The JSON of one orbit.
pub fn orbit_json(o: &HbOrbit, f: &Floquet, rk4_error: Option<f64>) -> serde_json::Value {
    let coeffs: Vec<_> = (0..=o.config.harmonics)
        .map(|j| {
            serde_json::json!({"j": j, "a": num(o.a(j)), "b": num(if j == 0 { 0.0 } else { o.b(j) })})
        })
        .collect();
    let x0 = o.state(0.0);
    let v = serde_json::json!({
        "subharmonic": o.config.subharmonic,
        "least_subharmonic": o.least_subharmonic(),
        "harmonics": o.config.harmonics,
        "rotation": o.config.rotation,
        "period": num(o.period),
        "omega": num(o.omega),
        "residual": num(o.residual),
        "truncation": num(o.truncation),
        "iterations": o.iterations,
        "mean": num(o.mean()),
        "amplitude": num(o.amplitude()),
        "x0": [num(x0[0]), num(x0[1])],
        "coefficients": coeffs,
        "multipliers": mult_json(f),
        "det": num(f.det()),
        "det_expected": num(f.det_expected),
        "det_error": num(f.det_error),
        "stability": f.stability.label(),
        "stable": f.stability.is_stable(),
    });
    Fields::from(v)
        .opt(
            "rk4_max_error",
            rk4_error.map(num),
            "skipped: the orbit is unstable, RK4 leaves it",
        )
        .build()
}

fn branch_rows(b: &Branch) -> Vec<String> {
    let mut rows = Vec::new();
    let mut ev = b.events.iter().peekable();
    let row = |param: f64, amp: f64, mean: f64, f: &Floquet, event: &str| {
        format!(
            "{param},{amp},{mean},{},{},{},{event}",
            f.stability.is_stable(),
            mult_text(f.multipliers[0]),
            mult_text(f.multipliers[1])
        )
    };
    for (i, p) in b.points.iter().enumerate() {
        rows.push(row(p.param, p.amplitude, p.orbit.mean(), &p.floquet, ""));
        while let Some(e) = ev.next_if(|e| e.after == i) {
            rows.push(row(
                e.param,
                e.orbit.amplitude(),
                e.orbit.mean(),
                &e.floquet,
                e.kind.label(),
            ));
        }
    }
    rows
}

fn branch_json(b: &Branch) -> serde_json::Value {
    serde_json::json!({
        "param": b.param,
        "subharmonic": b.points.first().map(|p| p.orbit.config.subharmonic),
        "stop_reason": b.stop_reason,
        "turning_points": b.turning_points(),
        "points": b.points.iter().map(|p| serde_json::json!({
            "param": num(p.param), "amplitude": num(p.amplitude), "mean": num(p.orbit.mean()),
            "stable": p.floquet.stability.is_stable(), "multipliers": mult_json(&p.floquet),
        })).collect::<Vec<_>>(),
        "events": b.events.iter().map(|e| serde_json::json!({
            "kind": e.kind.label(), "param": num(e.param), "amplitude": num(e.orbit.amplitude()),
            "multipliers": mult_json(&e.floquet),
        })).collect::<Vec<_>>(),
    })
}

fn print_orbit_text(
    p: &Preset,
    prov: &Provenance,
    o: &HbOrbit,
    f: &Floquet,
    rk4_error: Option<f64>,
) -> Result<()> {
    let c = &o.config;
    let mut out = Out::stdout();
    out.line(format_args!("preset         {}", p.name))?;
    out.line(format_args!("set            {}", prov.changed_text()))?;
    out.line(format_args!(
        "orbit          period {} drive periods (T = {:.6}), N = {} harmonics, {} samples, rotation {} turns per period",
        o.period / Model::new_unchecked(o.params).drive_period(),
        o.period,
        c.harmonics,
        c.sample_count(),
        c.rotation
    ))?;
    out.line(format_args!(
        "residual       ||R|| = {:.3e} after {} Newton iterations; harmonics above N leave {:.3e}",
        o.residual, o.iterations, o.truncation
    ))?;
    let least = o.least_subharmonic();
    if least != c.subharmonic {
        out.line(format_args!(
            "note           the orbit's least period is {least} drive period(s): only every {}th \
             harmonic is present; the multipliers are those of its {}th iterate",
            c.subharmonic / least,
            c.subharmonic / least
        ))?;
    }
    let x0 = o.state(0.0);
    out.line(format_args!(
        "mean a0        {:.10}   amplitude {:.10}   x(0) = ({:.10}, {:.10})",
        o.mean(),
        o.amplitude(),
        x0[0],
        x0[1]
    ))?;
    out.line("coefficients   j  a_j  b_j")?;
    for j in 0..=c.harmonics {
        let b = if j == 0 { 0.0 } else { o.b(j) };
        out.line(format_args!(
            "               {j:<3}{:+.6e}  {:+.6e}",
            o.a(j),
            b
        ))?;
    }
    out.line(format_args!(
        "multipliers    {}   {}   (|mu| = {:.6}, {:.6})",
        mult_text(f.multipliers[0]),
        mult_text(f.multipliers[1]),
        f.multipliers[0].norm(),
        f.multipliers[1].norm()
    ))?;
    out.line(format_args!(
        "Liouville      mu1 mu2 = {:.10e}, e^(-c T) = {:.10e} (relative error {:.1e})",
        f.det(),
        f.det_expected,
        f.det_error
    ))?;
    out.line(format_args!("stability      {}", f.stability.label()))?;
    match rk4_error {
        Some(e) => out.line(format_args!(
            "RK4 check      max |x_HB - x_RK4| = {e:.3e} over 10 orbit periods (RK4 started on x(0), {} steps per drive period)",
            p.run.steps_per_period
        ))?,
        None => out.line("RK4 check      skipped: the orbit is unstable, RK4 leaves it")?,
    }
    out.finish()
}

pub fn run(a: &OrbitArgs) -> Result<()> {
    a.figure.check()?;
    let [png, svg] = a.figure.outputs_png_or_svg();
    check_outputs(&[
        ("--out", a.out.as_deref(), Format::Csv),
        png,
        svg,
        ("--curve-out", a.curve_out.as_deref(), Format::Csv),
    ])?;
    let curve_specs = curve_requests(a)?;
    let mut p = a.common.uncontrolled_preset("orbit")?;
    check_orbit_cost(a, &p)?;
    if let Some(spec) = &a.cascade {
        if a.figure.any() {
            return Err(Error::Usage(
                "--png/--svg draw an orbit or its branch: --cascade prints its doublings and \
                 writes them with --out"
                    .into(),
            ));
        }
        return run_cascade(a, &p, spec);
    }
    let cont = a.continue_.as_deref().map(parse_continue).transpose()?;
    if let Some((name, from, _)) = &cont {
        p.params = with_param(&p.params, name, *from)?;
        p.params.validate()?;
    }
    common_period_multiple(&p.params)?;
    let prov = provenance::of_run("orbit", &a.common, &p)?;
    let model = Model::new(p.params)?;
    let work = Progress::spinner(
        if cont.is_some() {
            "harmonic balance and continuation"
        } else {
            "harmonic balance"
        },
        false,
    );
    let orbit = solve_orbit(&p, a)?;
    let floquet = floquet_hb(&model, &orbit, FLOQUET_STEPS_PER_PERIOD);
    let Some((name, from, to)) = cont else {
        let rk4_error = floquet
            .stability
            .is_stable()
            .then(|| rk4_check(&model, &orbit, p.run.steps_per_period, 10));
        work.finish();
        if a.figure.any() {
            let figure = OrbitFigure::new(&model, &orbit, &floquet, p.run.steps_per_period);
            a.figure.save(&figure, &prov.json())?;
        }
        if a.json {
            let mut v = orbit_json(&orbit, &floquet, rk4_error);
            v["provenance"] = prov.json();
            v["units"] = orbit_units();
            return print_json(&v);
        }
        return print_orbit_text(&p, &prov, &orbit, &floquet, rk4_error);
    };
    let mut cfg = ContinuationConfig::new(&name, from, to);
    cfg.max_points = a.max_points;
    if let Some(ds) = a.step {
        if !(ds > 0.0 && ds.is_finite()) {
            return Err(Error::Input(format!(
                "--step must be > 0, got {}",
                fmt_num(ds)
            )));
        }
        cfg.ds = ds;
        cfg.ds_max = cfg.ds_max.max(ds);
    }
    let branch = continue_branch(&orbit, &cfg)?;
    let mut branches = vec![branch];
    if a.switch_at_pd {
        let pd = branches[0]
            .events
            .iter()
            .find(|e| e.kind == EventKind::PeriodDoubling)
            .cloned();
        match pd {
            Some(ev) => {
                // continue the new branch towards whichever end it opens to, within [from, to]
                let (o2, v2, target) =
                    switch_towards_end(&ev, &name, (from.min(to), from.max(to)))?;
                let mut c2 = cfg.clone();
                c2.from = v2;
                c2.to = target;
                branches.push(continue_branch(&o2, &c2)?);
            }
            None => eprintln!("--switch-at-pd: no period doubling on the branch"),
        }
    }
    work.finish();
    let curves = curve_specs
        .iter()
        .map(|spec| run_curve(a, &branches[0], &name, spec))
        .collect::<Result<Vec<_>>>()?;
    if a.figure.any() {
        let label = SweptParameter::parse(&name).map_or(name.clone(), param_axis_label);
        a.figure
            .save(&BranchFigure::new(label, &branches), &prov.json())?;
    }
    if a.json {
        return print_json(&serde_json::json!({
            "provenance": prov.json(),
            "units": orbit_units(),
            "made_by": made_by(&p),
            "orbit": orbit_json(&orbit, &floquet, None),
            "branches": branches.iter().map(branch_json).collect::<Vec<_>>(),
            "curves": curves.iter().map(curve_json).collect::<Vec<_>>(),
        }));
    }
    if !curves.is_empty() {
        for c in &curves {
            print_curve_summary(c);
        }
        let (first, second) = (&curves[0].first, &curves[0].second);
        csv_to(
            a.curve_out.as_deref(),
            a,
            &prov,
            &format!("curve,{first},{second},mult1,mult2,multiplier_error,codim2"),
            curves.iter().flat_map(curve_rows),
        )?;
        if a.out.is_none() {
            return Ok(());
        }
    }
    let header = "param,amplitude,mean,stable,mult1,mult2,event";
    let rows: Vec<String> = branches.iter().flat_map(branch_rows).collect();
    if a.out.is_some() {
        csv_to(a.out.as_deref(), a, &prov, header, rows.into_iter())?;
        for b in &branches {
            eprintln!(
                "branch q = {}: {} points, {} turning points; {}",
                b.points[0].orbit.config.subharmonic,
                b.points.len(),
                b.turning_points(),
                b.stop_reason
            );
            for e in &b.events {
                eprintln!(
                    "  {} at {} = {:.8} (amplitude {:.6}, multipliers {} {})",
                    e.kind.label(),
                    b.param,
                    e.param,
                    e.orbit.amplitude(),
                    mult_text(e.floquet.multipliers[0]),
                    mult_text(e.floquet.multipliers[1])
                );
            }
        }
        Ok(())
    } else {
        csv_to(None, a, &prov, header, rows.into_iter())
    }
}

/// The units of an orbit's JSON fields (docs/periodic.md).
fn orbit_units() -> serde_json::Value {
    serde_json::json!({
        "omega": "angular frequency of the harmonics (per unit τ)",
        "period": "τ (dimensionless time)",
        "x0": "[β rad, v rad per unit τ] at τ0",
        "coefficients": "rad: the harmonic coefficients a_j, b_j of β(τ)",
        "amplitude": "rad", "mean": "rad",
        "multipliers": "Floquet multipliers, dimensionless",
        "rk4_max_error": "rad",
        "param": "the continued parameter in the model's units (docs/model.md)",
    })
}

/// The provenance of a result: the program version, the preset and its model parameters.
fn made_by(p: &Preset) -> serde_json::Value {
    let params: serde_json::Map<String, serde_json::Value> = crate::model::PARAM_NAMES
        .iter()
        .filter_map(|n| Some((n.to_string(), num(p.params.get(n)?))))
        .collect();
    serde_json::json!({
        "program": format!("pendulab {}", env!("CARGO_PKG_VERSION")),
        "preset": p.name,
        "params": params,
    })
}

/// The one-line provenance of a text result.
fn made_by_text(p: &Preset) -> String {
    let params: Vec<String> = crate::model::PARAM_NAMES
        .iter()
        .filter_map(|n| Some(format!("{n}={}", p.params.get(n)?)))
        .collect();
    format!(
        "pendulab {}, preset {}, {}",
        env!("CARGO_PKG_VERSION"),
        p.name,
        params.join(" ")
    )
}

/// The curves the command line asks for: (kind, second parameter, A, B).
fn curve_requests(a: &OrbitArgs) -> Result<Vec<(CurveKind, String, f64, f64)>> {
    let mut out = Vec::new();
    for (flag, spec, kind) in [
        ("--continue-pd", &a.continue_pd, CurveKind::PeriodDoubling),
        ("--continue-fold", &a.continue_fold, CurveKind::Fold),
    ] {
        let Some(spec) = spec else { continue };
        if a.continue_.is_none() {
            return Err(Error::Usage(format!(
                "{flag} needs --continue NAME:A:B: the {} is found on that branch first",
                kind.label()
            )));
        }
        let (name, from, to) = parse_range(flag, spec)?;
        out.push((kind, name, from, to));
    }
    if a.curve_out.is_some() && out.is_empty() {
        return Err(Error::Usage(
            "--curve-out needs --continue-pd or --continue-fold".into(),
        ));
    }
    Ok(out)
}

/// Seconds one point of a bifurcation curve takes per n⁴ (n = 2N + 1): about four corrector
/// iterations, each with n + 8 harmonic-balance evaluations and small LU factorisations
/// (measured: 2.7 ms a point for n = 25).
const CURVE_SECONDS_PER_N4: f64 = 2e-8;

/// Continue the first event of `kind` on `branch` (in `first`) in the second parameter.
fn run_curve(
    a: &OrbitArgs,
    branch: &Branch,
    first: &str,
    (kind, second, from, to): &(CurveKind, String, f64, f64),
) -> Result<BifurcationCurve> {
    let event_kind = match kind {
        CurveKind::Fold => EventKind::Fold,
        CurveKind::PeriodDoubling => EventKind::PeriodDoubling,
    };
    let flag = match kind {
        CurveKind::Fold => "--continue-fold",
        CurveKind::PeriodDoubling => "--continue-pd",
    };
    let ev = branch
        .events
        .iter()
        .find(|e| e.kind == event_kind)
        .ok_or_else(|| {
            Error::NoConvergence(format!(
                "{flag}: no {} on the branch in {first} ({})",
                kind.label(),
                branch.stop_reason
            ))
        })?;
    let mut cfg = CurveConfig::new(first, second, *from, *to);
    cfg.max_points = a.max_points;
    let n = ev.orbit.config.unknowns() as f64;
    let points = 2.0 * a.max_points as f64 + 1.0;
    Budget::current().serial().work(
        "orbit",
        &format!(
            "{flag} {second}:{from}:{to} with --max-points {}",
            a.max_points
        ),
        &format!("{} curve points of {} unknowns", short(points), short(n)),
        points * CURVE_SECONDS_PER_N4 * n.powi(4),
        "lower --max-points or --harmonics",
    )?;
    let progress = Progress::new(points as u64, &format!("{} curve", kind.label()), false);
    let curve = continue_curve(&ev.orbit, *kind, &cfg, |k| progress.set_position(k as u64))
        .map_err(|e| Error::NoConvergence(format!("{flag}: {e}")))?;
    progress.finish();
    Ok(curve)
}

fn curve_rows(c: &BifurcationCurve) -> Vec<String> {
    let mut rows = Vec::new();
    let mut marks = c.codim2.iter().peekable();
    for (i, p) in c.points.iter().enumerate() {
        rows.push(format!(
            "{},{},{},{},{},{:.3e},",
            c.kind.label(),
            p.first,
            p.second,
            mult_text(p.floquet.multipliers[0]),
            mult_text(p.floquet.multipliers[1]),
            p.multiplier_error(c.kind)
        ));
        while let Some(m) = marks.next_if(|m| m.after == i) {
            rows.push(format!(
                "{},{},{},,,,{}",
                c.kind.label(),
                m.first,
                m.second,
                m.kind.label()
            ));
        }
    }
    rows
}

fn curve_json(c: &BifurcationCurve) -> serde_json::Value {
    serde_json::json!({
        "kind": c.kind.label(),
        "first": c.first,
        "second": c.second,
        "method": "pseudo-arclength on the harmonic-balance residual and a bordered test function \
                   (Hill's matrix on anti-periodic functions for a period doubling, dR/dc for a \
                   fold); multipliers by RK4 along each point's series",
        "stop_reasons": c.stop_reasons,
        "max_multiplier_error": num(c.max_multiplier_error()),
        "points": c.points.iter().map(|p| serde_json::json!({
            "first": num(p.first), "second": num(p.second),
            "amplitude": num(p.orbit.amplitude()),
            "multipliers": mult_json(&p.floquet),
            "multiplier_error": num(p.multiplier_error(c.kind)),
        })).collect::<Vec<_>>(),
        "codim2": c.codim2.iter().map(|m| serde_json::json!({
            "kind": m.kind.label(), "first": num(m.first), "second": num(m.second),
        })).collect::<Vec<_>>(),
    })
}

fn print_curve_summary(c: &BifurcationCurve) {
    let (lo, hi) = c
        .points
        .iter()
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(l, h), p| {
            (l.min(p.second), h.max(p.second))
        });
    eprintln!(
        "{} curve in ({}, {}): {} points, {} from {lo:.8} to {hi:.8}; largest |mu {} 1| of the \
         RK4 multipliers {:.1e}",
        c.kind.label(),
        c.first,
        c.second,
        c.points.len(),
        c.second,
        if c.kind == CurveKind::Fold { "-" } else { "+" },
        c.max_multiplier_error()
    );
    eprintln!("  ends: {}; {}", c.stop_reasons[0], c.stop_reasons[1]);
    if c.codim2.is_empty() {
        eprintln!(
            "  codimension two: none on the curve (mu1 mu2 = e^(-cT): a {} needs c <= 0)",
            if c.kind == CurveKind::Fold {
                "1:1 resonance"
            } else {
                "1:2 resonance"
            }
        );
    }
    for m in &c.codim2 {
        eprintln!(
            "  {} near {} = {:.8}, {} = {:.8}",
            m.kind.label(),
            c.first,
            m.first,
            c.second,
            m.second
        );
    }
}

/// The simulated attractor's period on each side of each doubling: q at γn − 0.3 (γn − γn−1),
/// 2q at γn + 0.3 (γn+1 − γn) (the neighbouring intervals estimated by δ at the ends).
fn confirm_doublings(
    p: &Preset,
    name: &str,
    c: &Cascade,
) -> Result<Vec<(Option<usize>, Option<usize>)>> {
    let vals: Vec<f64> = c.doublings.iter().map(|d| d.param).collect();
    let k = vals.len();
    let mut out = Vec::new();
    for (i, d) in c.doublings.iter().enumerate() {
        let below = if i > 0 {
            vals[i] - vals[i - 1]
        } else if k > 1 {
            vals[1] - vals[0]
        } else {
            1e-2
        };
        let above = if i + 1 < k {
            vals[i + 1] - vals[i]
        } else {
            below / FEIGENBAUM_DELTA
        };
        let x0 = d.orbit.state(0.0);
        let side = |offset: f64| -> Result<Option<usize>> {
            let model = Model::new(with_param(&d.orbit.params, name, d.param + offset)?)?;
            // drive periods per common period of the drive
            let per = ((d.orbit.period / model.drive_period()).round() as usize / d.q).max(1);
            let max_p = (4 * d.q * per).min(crate::integrate::section::MAX_PERIOD);
            let period = simulated_period(
                &model,
                x0,
                3000,
                64 * d.q.max(4) * per,
                p.run.steps_per_period,
                max_p,
            )?;
            Ok(period.map(|x| x / per))
        };
        out.push((side(-0.3 * below)?, side(0.3 * above)?));
    }
    Ok(out)
}

/// `orbit --cascade NAME:A:B`.
fn run_cascade(a: &OrbitArgs, p: &Preset, spec: &str) -> Result<()> {
    let (name, from, to) = parse_range("--cascade", spec)?;
    let prov = provenance::of_run("orbit", &a.common, p)?;
    with_param(&p.params, &name, from)?.validate()?;
    with_param(&p.params, &name, to)?.validate()?;
    let levels = (a.max_subharmonic as f64 / a.subharmonic as f64)
        .log2()
        .floor()
        .max(0.0)
        + 1.0;
    let n_max = 2.0 * 12.0 * a.max_subharmonic as f64 + 1.0;
    let budget = Budget::current();
    let cause = format!(
        "--cascade {spec} with --max-subharmonic {}",
        a.max_subharmonic
    );
    budget.keep(
        "orbit",
        &cause,
        3.0 * n_max * n_max,
        "numbers",
        8.0,
        "lower --max-subharmonic",
    )?;
    let mut seconds = 0.0;
    let mut q = a.subharmonic as f64;
    while q <= a.max_subharmonic as f64 {
        let n = 24.0 * q + 1.0;
        seconds += a.max_points.min(400) as f64 * 4.0 * SOLVE_SECONDS_PER_CUBE * n * n * n;
        q *= 2.0;
    }
    budget.serial().work(
        "orbit",
        &cause,
        &format!(
            "{} levels of continuation, up to {} points each",
            short(levels),
            a.max_points.min(400)
        ),
        seconds,
        "lower --max-subharmonic or --max-points",
    )?;
    let progress = Progress::new(levels as u64, "period-doubling cascade", false);
    let orbit = solve_orbit(p, a)?;
    let start = follow_to(&orbit, &name, from)
        .map_err(|e| Error::NoConvergence(format!("--cascade: {e}")))?;
    let mut cfg = CascadeConfig::new(&name, from, to);
    cfg.max_subharmonic = a.max_subharmonic;
    cfg.max_points = a.max_points.min(400);
    cfg.harmonics_per_q = a.harmonics.map_or(12, |h| h.div_ceil(a.subharmonic).max(1));
    let mut done = 0;
    let c = cascade(&start, &cfg, |_| {
        done += 1;
        progress.set_position(done);
    })?;
    progress.finish();
    let confirm = if a.no_confirm {
        None
    } else {
        Some(confirm_doublings(p, &name, &c)?)
    };
    let ratios = c.ratios();
    let delta = |i: usize| (i >= 1).then(|| ratios.get(i - 1).copied()).flatten();
    let side = |i: usize, k: usize| {
        confirm
            .as_ref()
            .and_then(|v| if k == 0 { v[i].0 } else { v[i].1 })
    };
    if let Some(path) = &a.out {
        csv_to(
            Some(path),
            a,
            &prov,
            &format!("n,q,{name},{name}_floquet,delta,simulated_below,simulated_above"),
            c.doublings.iter().enumerate().map(|(i, d)| {
                format!(
                    "{},{},{},{},{},{},{}",
                    i + 1,
                    d.q,
                    d.param,
                    d.floquet_param,
                    delta(i).map_or(String::new(), |x| x.to_string()),
                    side(i, 0).map_or(String::new(), |x| x.to_string()),
                    side(i, 1).map_or(String::new(), |x| x.to_string())
                )
            }),
        )?;
        eprintln!("wrote {path}");
    }
    if a.json {
        return print_json(&serde_json::json!({
            "provenance": prov.json(),
            "units": {
                "param": format!("{name} in the model's units (docs/model.md)"),
                "floquet_param": format!("{name} where the RK4 multiplier crosses −1"),
                "q": "drive periods of the orbit before the doubling",
                "delta": "dimensionless ratio of successive doubling intervals",
            },
            "made_by": made_by(p),
            "param": name,
            "from": num(from),
            "to": num(to),
            "harmonics_per_q": cfg.harmonics_per_q,
            "method": "continuation to each period doubling (RK4 multiplier through -1), refined \
                       by Newton on the harmonic-balance residual and Hill's bordered test \
                       function; branch switched q -> 2q along the flip eigenfunction",
            "doublings": c.doublings.iter().enumerate().map(|(i, d)| {
                Fields::from(serde_json::json!({
                    "n": i + 1, "q": d.q, "param": num(d.param),
                    "floquet_param": num(d.floquet_param),
                    "via_shooting": d.via_shooting,
                }))
                .opt("delta", delta(i).map(num), "needs the doublings on both sides")
                .opt("simulated_period_below", side(i, 0).map(serde_json::Value::from),
                     if confirm.is_some() { "no period found by simulation" } else { "not checked (--no-confirm)" })
                .opt("simulated_period_above", side(i, 1).map(serde_json::Value::from),
                     if confirm.is_some() { "no period found by simulation" } else { "not checked (--no-confirm)" })
                .build()
            }).collect::<Vec<_>>(),
            "feigenbaum_delta": FEIGENBAUM_DELTA,
            "stop_reason": c.stop_reason,
        }));
    }
    let mut out = Out::stdout();
    out.line(format_args!("made by        {}", made_by_text(p)))?;
    out.line(format_args!("set            {}", prov.changed_text()))?;
    out.line(format_args!(
        "cascade        {name} from {from} towards {to}, N = {}·q harmonics",
        cfg.harmonics_per_q
    ))?;
    out.line(format_args!(
        "  n  q -> 2q   {name:<16}  RK4 multiplier -1 at  delta_n        simulated period below / above"
    ))?;
    for (i, d) in c.doublings.iter().enumerate() {
        let sim = match &confirm {
            Some(_) => format!(
                "{} / {}",
                side(i, 0).map_or("none".into(), |x: usize| x.to_string()),
                side(i, 1).map_or("none".into(), |x: usize| x.to_string())
            ),
            None => "-".into(),
        };
        out.line(format_args!(
            "  {:<2} {:<3}-> {:<4} {:<16.10}  {:<20.10}  {:<13}  {sim}{}",
            i + 1,
            d.q,
            2 * d.q,
            d.param,
            d.floquet_param,
            delta(i).map_or("".into(), |x| format!("{x:.6}")),
            if d.via_shooting {
                "  (switched by shooting)"
            } else {
                ""
            }
        ))?;
    }
    out.line(format_args!(
        "Feigenbaum     delta = {FEIGENBAUM_DELTA:.10}"
    ))?;
    out.line(format_args!("stopped        {}", c.stop_reason))?;
    out.finish()
}
