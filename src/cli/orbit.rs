//! `pendulab orbit`: a periodic orbit by incremental harmonic balance, its Floquet stability,
//! a check against RK4 started on it, and optionally its branch under continuation in one
//! parameter (docs/model.md §4, paper §4 and Figure 2).

mod plot;

use std::f64::consts::TAU;

use clap::{Args, ValueEnum};
use rustfft::num_complex::Complex64;

use crate::cli::budget::{short, Budget};
use crate::cli::common::{finite, positive_count, CommonArgs};
use crate::cli::output::{check_outputs, num, print_json, write_csv, Fields, Format, Out};
use crate::cli::progress::Progress;
use crate::error::{fmt_num, Error, Result};
use crate::integrate::{Rk4, Section};
use crate::model::Model;
use crate::periodic::continuation::with_param;
use crate::periodic::floquet::FLOQUET_STEPS_PER_PERIOD;
use crate::periodic::ihb::common_period_multiple;
use crate::periodic::{
    continue_branch, floquet_hb, guess_from_simulation, switch_period_doubling, Branch,
    ContinuationConfig, EventKind, Floquet, HarmonicBalance, HbConfig, HbOrbit,
};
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
    /// Print one JSON object instead of text.
    #[arg(long)]
    pub json: bool,
    /// With --continue: write the branch CSV param,amplitude,mean,stable,mult1,mult2,event here
    /// (standard output without --out or --json). Complex multipliers are written a+bi.
    #[arg(long)]
    pub out: Option<String>,
    /// Draw a PNG (or SVG when the name ends in .svg): the branch (amplitude against the
    /// parameter, stable solid, unstable dotted, events marked) with --continue, otherwise the
    /// phase portrait with the IHB orbit as circles over the RK4 solution started on it.
    #[arg(long)]
    pub png: Option<String>,
}

/// `--guess` values.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum GuessArg {
    FromSimulation,
    Zero,
}

/// The continuation request NAME:A:B.
fn parse_continue(s: &str) -> Result<(String, f64, f64)> {
    let parts: Vec<&str> = s.split(':').collect();
    let bad = || {
        Error::Input(format!(
            "--continue expects NAME:A:B with numbers A != B (e.g. gamma:1.9:1.4), got '{s}'"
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
            "--continue: unknown parameter '{name}' (one of {})",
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

fn print_orbit_text(p: &Preset, o: &HbOrbit, f: &Floquet, rk4_error: Option<f64>) -> Result<()> {
    let c = &o.config;
    let mut out = Out::stdout();
    out.line(format_args!("preset         {}", p.name))?;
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
    check_outputs(&[
        ("--out", a.out.as_deref(), Format::Csv),
        ("--png", a.png.as_deref(), Format::PngOrSvg),
    ])?;
    let mut p = a.common.uncontrolled_preset("orbit")?;
    check_orbit_cost(a, &p)?;
    let cont = a.continue_.as_deref().map(parse_continue).transpose()?;
    if let Some((name, from, _)) = &cont {
        p.params = with_param(&p.params, name, *from)?;
        p.params.validate()?;
    }
    common_period_multiple(&p.params)?;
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
        if let Some(path) = &a.png {
            plot::phase_portrait(path, &model, &orbit, &floquet, p.run.steps_per_period)?;
            eprintln!("wrote {path}");
        }
        if a.json {
            return print_json(&orbit_json(&orbit, &floquet, rk4_error));
        }
        return print_orbit_text(&p, &orbit, &floquet, rk4_error);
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
                let span = (to - from).abs();
                let offsets = [1e-3 * span, -1e-3 * span, 1e-2 * span, -1e-2 * span];
                let o2 = switch_period_doubling(&ev, &name, &offsets)?;
                let v2 = o2.params.get(&name).unwrap_or(ev.param);
                // continue the new branch towards whichever end it opens to, within [from, to]
                let (lo, hi) = (from.min(to), from.max(to));
                let target = if v2 > ev.param { hi } else { lo };
                let mut c2 = cfg.clone();
                c2.from = v2;
                c2.to = target;
                branches.push(continue_branch(&o2, &c2)?);
            }
            None => eprintln!("--switch-at-pd: no period doubling on the branch"),
        }
    }
    work.finish();
    if let Some(path) = &a.png {
        plot::branch_diagram(path, &name, &branches)?;
        eprintln!("wrote {path}");
    }
    if a.json {
        return print_json(&serde_json::json!({
            "orbit": orbit_json(&orbit, &floquet, None),
            "branches": branches.iter().map(branch_json).collect::<Vec<_>>(),
        }));
    }
    let header = "param,amplitude,mean,stable,mult1,mult2,event";
    let rows: Vec<String> = branches.iter().flat_map(branch_rows).collect();
    if a.out.is_some() {
        write_csv(a.out.as_deref(), header, rows.into_iter())?;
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
        write_csv(None, header, rows.into_iter())
    }
}
