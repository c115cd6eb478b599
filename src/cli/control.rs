//! The controlled forms of `simulate`, `poincare` and `lyapunov` (used when the preset's
//! `[control]` or `--control` turns a scheme on), and `pendulab control-scan`.

use clap::Args;

use crate::analysis::control_scan::{control_scan, scan_chunk, scan_values, ScanRow};
use crate::analysis::controlled::{
    classify_controlled, controlled_lyapunov, controlled_lyapunov_spectrum, default_exponent_count,
    stateful_dimension, stateful_lyapunov_spectrum, stateful_spectrum_cost, ControlledLyapunov,
    StatefulSpectrum,
};
use crate::analysis::delay_lyapunov::check_exponent_count;
use crate::analysis::LyapunovEstimate;
use crate::cli::budget::{short, Budget, CSV_ROW_BYTES};
use crate::cli::common::{check_range, finite, positive_count, CommonArgs, IntegratorArg};
use crate::cli::output::{
    attractor_fields, attractor_text, check_outputs, csv_num, error_text, num, print_json, Columns,
    Fields, FigureArgs, Format, Out, OutputArgs,
};
use crate::cli::progress::{Progress, PROGRESS_STRIDE};
use crate::cli::provenance::{self, Provenance};
use crate::cli::shard::{
    bits, from_bits, from_opt_bits, opt_bits, run_shard, Job, ShardArgs, Shards,
};
use crate::control::{ControlledTrajectory, SchemeKind};
use crate::error::{fmt_num, Error, Result};
use crate::plot::figures::ScanFigure;
use crate::preset::Preset;

/// Controlled runs integrate with RK4 only (the delay history lives on the RK4 grid).
pub fn require_rk4(p: &Preset, integrator: IntegratorArg) -> Result<()> {
    if integrator == IntegratorArg::Dopri {
        return Err(Error::Input(format!(
            "--integrator dopri is not available with control (scheme {}): controlled runs use \
             the fixed-step RK4 grid",
            p.control.scheme.name()
        )));
    }
    Ok(())
}

/// Call `row` with each sample (τ, β, v, u, μ) of a controlled run after its transient, every
/// `every` steps, in order.
pub fn for_each_controlled_sample(
    p: &Preset,
    every: usize,
    progress: &Progress,
    mut row: impl FnMut([f64; 5]) -> Result<()>,
) -> Result<()> {
    let every = every.max(1);
    let mut traj = p.controlled_trajectory()?;
    crate::cli::progress::transient(p.run.transient, progress.quiet(), |n| traj.skip_periods(n))?;
    let n = p.run.periods * p.run.steps_per_period / every + 1;
    let sample = |t: &ControlledTrajectory| {
        let x = t.state();
        [t.tau(), x[0], x[1], t.u(), t.mu().unwrap_or(f64::NAN)]
    };
    row(sample(&traj))?;
    for i in 1..n {
        traj.advance(every)?;
        row(sample(&traj))?;
        if i % PROGRESS_STRIDE == 0 {
            progress.set_position(i as u64);
        }
    }
    Ok(())
}

/// The columns of `simulate` under control (the last, mu, for adaptive control only).
const CONTROLLED_COLUMNS: Columns<'static> = Columns(&[
    ("tau", "dimensionless time"),
    ("beta", "rad"),
    ("v", "rad per unit tau"),
    (
        "u",
        "control torque over J11 wn^2 (the model's torque unit)",
    ),
    ("mu", "the adapted parameter's own unit"),
]);

/// What `simulate` under control writes: where, in which form, and whether the samples
/// (τ, β, v) are kept for a figure.
pub struct SimulateOutput<'a> {
    pub integrator: IntegratorArg,
    pub every: usize,
    pub out: Option<&'a str>,
    pub json: bool,
    pub header: &'a OutputArgs,
    pub keep: bool,
}

/// `simulate` under control: CSV tau,beta,v,u (and mu for adaptive control), written row by
/// row as it is computed, or its JSON document; returns the samples (τ, β, v) when `keep`
/// asks for them (for the figure).
pub fn simulate(
    p: &Preset,
    o: &SimulateOutput,
    prov: &Provenance,
    progress: &Progress,
) -> Result<Vec<[f64; 3]>> {
    require_rk4(p, o.integrator)?;
    let adaptive = p.control.scheme == SchemeKind::Adaptive;
    let columns = Columns(&CONTROLLED_COLUMNS.0[..if adaptive { 5 } else { 4 }]);
    let width = columns.0.len();
    let mut drawn = Vec::new();
    if o.json {
        let mut rows = Vec::new();
        for_each_controlled_sample(p, o.every, progress, |r| {
            rows.push(columns.record(r[..width].iter().map(|x| num(*x))));
            if o.keep {
                drawn.push([r[0], r[1], r[2]]);
            }
            Ok(())
        })?;
        progress.finish();
        let doc = columns.document(
            prov.json(),
            serde_json::json!({"scheme": p.control.scheme.name()}),
            rows,
        );
        print_json(&doc)?;
        return Ok(drawn);
    }
    let mut w = Out::to(o.out)?;
    w.provenance(o.header, &prov.csv_line())?;
    w.line(columns.header())?;
    for_each_controlled_sample(p, o.every, progress, |r| {
        if o.keep {
            drawn.push([r[0], r[1], r[2]]);
        }
        let fields: Vec<String> = r[..width].iter().map(|x| csv_num(*x)).collect();
        w.line(fields.join(","))
    })?;
    progress.finish();
    w.finish()?;
    Ok(drawn)
}

pub use crate::analysis::controlled::controlled_section_points;

/// `lyapunov` under control: λ1 by two trajectories (of the delay system for delayed
/// feedback), the full spectrum — Benettin with the law's Jacobian for the stateless laws, the
/// k largest exponents of the delay system on its discretised history for delayed feedback,
/// the three of (β, v, μ) for adaptive control ([`stateful_lyapunov_spectrum`]) — the
/// classification by the controlled exponents ([`classify_controlled`]) and the effort.
pub fn lyapunov(
    p: &Preset,
    integrator: IntegratorArg,
    (exponents, json, quiet): (Option<usize>, bool, bool),
    prov: &Provenance,
) -> Result<()> {
    require_rk4(p, integrator)?;
    let stateful_k = match (default_exponent_count(p.control.scheme), exponents) {
        (None, Some(_)) => {
            return Err(Error::Input(format!(
                "--exponents applies to delayed feedback and adaptive control; the spectrum of \
                 scheme {} is the 2 exponents of (β, v)",
                p.control.scheme.name()
            )))
        }
        (None, None) => None,
        (Some(default), k) => Some(k.unwrap_or(default)),
    };
    if let Some(k) = stateful_k {
        check_stateful_spectrum(p, k)?;
    }
    let spinner = Progress::spinner("Lyapunov exponents", quiet);
    let r = controlled_lyapunov(p)?;
    let spectrum = controlled_lyapunov_spectrum(p)?;
    let stateful = match stateful_k {
        Some(k) => stateful_lyapunov_spectrum(p, k)?,
        None => None,
    };
    spinner.finish();
    let l = &r.lambda1;
    let classified = classify_controlled(&r.points, l, spectrum.as_ref());
    let (attractor, unclassified) = match &classified {
        Ok(a) => (a.clone(), None),
        Err(why) => (r.attractor.clone(), Some(why.clone())),
    };
    let error_of = |e: &LyapunovEstimate, i: usize| e.checked_error().map(|x| x[i]);
    if json {
        let f = match (&spectrum, &stateful) {
            (Some(s), _) => {
                let e = &s.estimate;
                Fields::default()
                    .value(
                        "exponents",
                        Ok(serde_json::json!([
                            num(e.exponents[0]),
                            num(e.exponents[1])
                        ])),
                    )
                    .value(
                        "errors",
                        e.checked_error()
                            .map(|x| serde_json::json!([num(x[0]), num(x[1])])),
                    )
                    .num("sum", Ok(e.exponents[0] + e.exponents[1]))
                    .num("expected_sum", Ok(s.mean_divergence))
            }
            (None, Some(s)) => stateful_fields(s, r.scheme),
            (None, None) => {
                let why = format!("scheme {} has no spectrum", r.scheme.name());
                Fields::default()
                    .value("exponents", Err(why.clone()))
                    .value("errors", Err(why.clone()))
                    .value("sum", Err(why.clone()))
                    .value("expected_sum", Err(why))
            }
        };
        let method = match (&spectrum, r.scheme) {
            (Some(_), _) => {
                "Benettin with the control law's Jacobian; lambda1 also by two trajectories"
            }
            (None, SchemeKind::Delayed) => {
                "Benettin on the discretised history segment (tangent functions orthonormalised \
                 once per section period in the history inner product); lambda1 also by two \
                 trajectories"
            }
            (None, _) => {
                "Benettin on (beta, v, mu) with the adaptive law's Jacobian; lambda1 also by two \
                 trajectories"
            }
        };
        let f = f
            .value("provenance", Ok(prov.json()))
            .num("error", error_of(l, 0))
            .value("periods_integrated", Ok(l.periods.into()))
            .value("units", Ok("natural log per unit tau".into()))
            .value("method", Ok(method.into()))
            .value(
                "lambda1_two_trajectory",
                Ok(Fields::default()
                    .num("value", Ok(l.exponents[0]))
                    .num("error", error_of(l, 0))
                    .build()),
            )
            .value("control", Ok(control_json(&r)));
        let f = attractor_fields(f, &attractor, unclassified.as_ref());
        return print_json(&f.build());
    }
    let mut out = Out::stdout();
    out.line(format_args!("preset            {}", p.name))?;
    out.line(format_args!("set               {}", prov.changed_text()))?;
    out.line(format_args!("control           {}", describe(p)))?;
    if let Some(s) = &spectrum {
        let e = &s.estimate;
        out.line(format_args!(
            "exponents         λ1 = {:+.6} {}   λ2 = {:+.6} {}   (Benettin with the control's Jacobian)",
            e.exponents[0],
            error_text(error_of(e, 0)),
            e.exponents[1],
            error_text(error_of(e, 1))
        ))?;
        out.line(format_args!(
            "sum               {:+.8}   (expected mean divergence −c + ⟨∂u/∂v⟩ = {:+.8})",
            e.exponents[0] + e.exponents[1],
            s.mean_divergence
        ))?;
    }
    if let Some(s) = &stateful {
        stateful_text(&mut out, s, r.scheme)?;
    }
    out.line(format_args!(
        "λ1 two-trajectory {:+.6} {}   (per unit τ; {})",
        l.exponents[0],
        error_text(error_of(l, 0)),
        if r.is_delay_system() {
            "the largest exponent of the delay system, separation over the whole history segment"
        } else {
            "of the controlled flow"
        }
    ))?;
    out.line(format_args!(
        "attractor         {}",
        attractor_text(&attractor, unclassified.as_ref())
    ))?;
    out.line(format_args!(
        "effort            rms |u| = {:.4e}, max |u| = {:.4e} over the last {} periods (first period on: max |u| = {})",
        r.effort.rms,
        r.effort.max,
        r.effort.periods,
        r.initial_max_u.map_or("-".into(), |m| format!("{m:.4e}"))
    ))?;
    if let Some(mu) = r.mu {
        out.line(format_args!(
            "adapted μ         {} = {mu:.6}",
            p.control.parameter.name()
        ))?;
    }
    out.line(format_args!("periods averaged  {}", l.periods))?;
    out.finish()
}

/// Refuse a spectrum of k exponents of a stateful law before allocating: k within the
/// dimension of the law's state, the tangent functions within the memory limit and the
/// tangent steps within the bound on run times.
fn check_stateful_spectrum(p: &Preset, k: usize) -> Result<()> {
    if let Some(dim) = stateful_dimension(p)? {
        let what = match p.control.scheme {
            SchemeKind::Delayed => format!(
                "the delay system's discretised dimension 2 + 2⌈τd/h⌉ on {} steps per period",
                p.run.steps_per_period
            ),
            _ => "the adaptive law's state (β, v, μ)".into(),
        };
        check_exponent_count(k, dim, &what)?;
    }
    let Some((bytes, steps)) = stateful_spectrum_cost(p, k)? else {
        return Ok(());
    };
    let budget = Budget::current();
    let cause = format!("--exponents {k}");
    budget.keep(
        "lyapunov",
        &cause,
        bytes,
        "bytes of tangent functions",
        1.0,
        "lower --exponents, tau_d or steps_per_period",
    )?;
    budget.steps(
        "lyapunov",
        &format!("{cause} --periods {}", short(p.run.periods as f64)),
        steps,
        "lower --exponents or --periods",
    )
}

/// The JSON fields of a stateful law's spectrum: exponents, errors, sum, expected_sum (the
/// mean divergence, adaptive control only), the Kaplan–Yorke dimensions and the dimension of
/// the state.
fn stateful_fields(s: &StatefulSpectrum, scheme: SchemeKind) -> Fields {
    let e = &s.estimate;
    let list = |v: &[f64]| serde_json::Value::Array(v.iter().map(|x| num(*x)).collect());
    let expected = s.mean_divergence.ok_or_else(|| {
        format!(
            "scheme {}: the delay system's phase-space contraction is not a pointwise \
             divergence",
            scheme.name()
        )
    });
    Fields::default()
        .value("exponents", Ok(list(&e.exponents)))
        .value("errors", e.checked_error().map(list))
        .num("sum", Ok(e.sum()))
        .num("expected_sum", expected)
        .num("kaplan_yorke_flow", e.kaplan_yorke_flow())
        .num("kaplan_yorke_map", e.kaplan_yorke_map())
        .value("state_dimension", Ok(s.dimension.into()))
}

/// The text lines of a stateful law's spectrum.
fn stateful_text(out: &mut Out, s: &StatefulSpectrum, scheme: SchemeKind) -> Result<()> {
    let e = &s.estimate;
    let errors = e.checked_error();
    let list = e
        .exponents
        .iter()
        .enumerate()
        .map(|(i, l)| {
            let err = errors.clone().map(|x| x[i]);
            format!("λ{} = {l:+.6} {}", i + 1, error_text(err))
        })
        .collect::<Vec<_>>()
        .join("   ");
    let of = match scheme {
        SchemeKind::Delayed => format!(
            "Benettin on the discretised history, dimension {}",
            s.dimension
        ),
        _ => "Benettin on (β, v, μ)".into(),
    };
    out.line(format_args!("exponents         {list}   ({of})"))?;
    match s.mean_divergence {
        Some(d) => out.line(format_args!(
            "sum               {:+.8}   (expected mean divergence −c + ⟨∂u/∂v⟩ = {d:+.8})",
            e.sum()
        ))?,
        None => out.line(format_args!("sum               {:+.8}", e.sum()))?,
    }
    let dim = |d: std::result::Result<f64, String>| d.map_or_else(|why| why, |d| format!("{d:.4}"));
    out.line(format_args!(
        "Kaplan–Yorke      D = {} (flow), {} (section map)",
        dim(e.kaplan_yorke_flow()),
        dim(e.kaplan_yorke_map())
    ))
}

/// `scheme k=v k=v …` for display.
pub fn describe(p: &Preset) -> String {
    p.control
        .entries()
        .iter()
        .skip(1)
        .fold(p.control.scheme.name().to_string(), |s, (k, v)| {
            format!("{s} {k}={v}")
        })
}

#[derive(Debug, Args)]
pub struct ControlScanArgs {
    #[command(flatten)]
    pub common: CommonArgs,
    /// The scheme to switch on (none, torque, periodic, delayed, adaptive, sliding); it is the
    /// scheme --set control.KEY=VALUE applies to (as --control would be).
    #[arg(long)]
    pub scheme: String,
    /// The parameter scanned: a control key (T0, gamma2, Omega, K, zeta, lambda, …) or any
    /// preset key (gamma, beta0, …).
    #[arg(long)]
    pub param: String,
    /// First value (negative values are accepted: --from -0.2).
    #[arg(long, allow_hyphen_values = true, value_parser = finite)]
    pub from: f64,
    /// Last value.
    #[arg(long, allow_hyphen_values = true, value_parser = finite)]
    pub to: f64,
    /// Number of values, both ends included.
    #[arg(long, default_value_t = 50, value_parser = positive_count)]
    pub count: usize,
    /// Write CSV here instead of standard output.
    #[arg(long)]
    pub out: Option<String>,
    /// Print one JSON object: provenance, units, preset, scheme, param, lambda1_of and rows
    /// [{PARAM, classification, period, lambda1, …}, …], the first key the scanned
    /// parameter's name as in the CSV header (docs/output.md).
    #[arg(long)]
    pub json: bool,
    #[command(flatten)]
    pub figure: FigureArgs,
    #[command(flatten)]
    pub output: OutputArgs,
    #[command(flatten)]
    pub shard: ShardArgs,
}

/// The units of the scan's columns after the scanned parameter's.
const SCAN_UNITS: [(&str, &str); 7] = [
    (
        "classification",
        "period-p, chaotic, quasi-periodic or diverged",
    ),
    ("period", "section periods"),
    ("lambda1", "natural log per unit tau"),
    ("lambda1_error", "natural log per unit tau"),
    ("rms_u", "control torque over J11 wn^2"),
    ("max_u", "control torque over J11 wn^2"),
    ("mu", "the adapted parameter's own unit"),
];

/// The scan's columns: the scanned parameter (named as given to --param), then [`SCAN_UNITS`].
fn scan_columns(param: &str) -> Vec<(&str, &'static str)> {
    std::iter::once((
        param,
        "the scanned parameter's own unit (the model is dimensionless)",
    ))
    .chain(SCAN_UNITS)
    .collect()
}

/// Refuse, before the values are made, a scan whose RK4 steps (two trajectories per value) are
/// absurd or whose rows exceed the memory limit.
fn check_scan_cost(a: &ControlScanArgs, p: &Preset) -> Result<()> {
    let budget = Budget::current();
    let count = a.count as f64;
    let cause = format!(
        "--count {} with --periods {}",
        short(count),
        short(p.run.periods as f64)
    );
    budget.steps(
        "control-scan",
        &cause,
        2.0 * count * (p.run.transient + p.run.periods) as f64 * p.run.steps_per_period as f64,
        "lower --count, --periods or --transient",
    )?;
    budget.keep(
        "control-scan",
        &cause,
        count,
        "rows",
        (8 + std::mem::size_of::<ScanRow>()) as f64 + CSV_ROW_BYTES,
        "lower --count",
    )
}

/// A control-scan command line checked before any work: its preset, scheme and values.
fn control_scan_plan(a: &ControlScanArgs) -> Result<(Preset, SchemeKind, Vec<f64>)> {
    a.figure.check()?;
    let [png, svg] = a.figure.outputs();
    check_outputs(&[("--out", a.out.as_deref(), Format::Csv), png, svg])?;
    let scheme = SchemeKind::parse(&a.scheme)?;
    if let Some(c) = &a.common.control {
        if SchemeKind::parse(c)? != scheme {
            return Err(Error::Usage(format!(
                "--control {c} and --scheme {}: control-scan runs the --scheme; drop --control",
                a.scheme
            )));
        }
    }
    let p = a.common.preset_with_scheme(Some(&a.scheme))?;
    require_rk4(&p, a.common.integrator)?;
    check_range(a.from, a.to, a.count)?;
    check_scan_cost(a, &p)?;
    let values = scan_values(a.from, a.to, a.count)?;
    Ok((p, scheme, values))
}

/// The rows of `values`, a few values per core at a time (a SIMD batch each for the laws that
/// run in lanes) so the bar moves while the scan stays parallel.
fn control_scan_rows(
    a: &ControlScanArgs,
    p: &Preset,
    scheme: SchemeKind,
    values: &[f64],
) -> Result<Vec<ScanRow>> {
    let progress = Progress::new(values.len() as u64, "scanning", a.output.quiet);
    let mut rows = Vec::with_capacity(values.len());
    for chunk in values.chunks(scan_chunk(scheme)) {
        rows.extend(control_scan(p, scheme, &a.param, chunk)?);
        progress.inc(chunk.len() as u64);
    }
    progress.finish();
    Ok(rows)
}

pub fn control_scan_run(a: &ControlScanArgs) -> Result<()> {
    let (p, scheme, values) = control_scan_plan(a)?;
    if let Some(shard) = a.shard.shard {
        let job = Job::of_this_run::<ControlScanArgs>("control-scan", &p, shard, values.len())?;
        return run_shard(&job, shard, a.shard.shard_out.as_deref(), |range| {
            let rows = control_scan_rows(a, &p, scheme, &values[range])?;
            Ok(serde_json::Value::Array(
                rows.iter().map(row_body).collect(),
            ))
        });
    }
    let rows = control_scan_rows(a, &p, scheme, &values)?;
    control_scan_write(a, &p, scheme, &rows, None)
}

/// Join the shards of a scan into its outputs (standard output into `stdout`).
pub fn control_scan_merge(
    a: &ControlScanArgs,
    shards: &Shards,
    stdout: Option<&str>,
) -> Result<()> {
    let (p, scheme, values) = control_scan_plan(a)?;
    shards.check_job(&Job::new::<ControlScanArgs>(
        "control-scan",
        shards.argv(),
        &p,
        shards.n(),
        values.len(),
    )?)?;
    let rows = shards.join(|body, _| body.as_array()?.iter().map(row_from_body).collect())?;
    control_scan_write(a, &p, scheme, &rows, stdout)
}

/// A row in a shard body: [value, classification, period, λ1, its error, rms u, max u, μ].
fn row_body(r: &ScanRow) -> serde_json::Value {
    serde_json::json!([
        bits(r.value),
        r.classification,
        r.period,
        bits(r.lambda1),
        bits(r.lambda1_error),
        bits(r.rms_u),
        bits(r.max_u),
        opt_bits(r.mu),
    ])
}

fn row_from_body(v: &serde_json::Value) -> Option<ScanRow> {
    let [value, class, period, l, e, rms, max, mu] = v.as_array()?.as_slice() else {
        return None;
    };
    Some(ScanRow {
        value: from_bits(value)?,
        classification: class.as_str()?.to_string(),
        period: match period {
            serde_json::Value::Null => None,
            p => Some(usize::try_from(p.as_u64()?).ok()?),
        },
        lambda1: from_bits(l)?,
        lambda1_error: from_bits(e)?,
        rms_u: from_bits(rms)?,
        max_u: from_bits(max)?,
        mu: from_opt_bits(mu)?,
    })
}

/// Write the rows of a scan: its JSON or CSV on standard output (or into the file `stdout`),
/// the CSV into --out.
fn control_scan_write(
    a: &ControlScanArgs,
    p: &Preset,
    scheme: SchemeKind,
    rows: &[ScanRow],
    stdout: Option<&str>,
) -> Result<()> {
    let diverged: Vec<String> = rows
        .iter()
        .filter(|r| !r.lambda1.is_finite())
        .map(|r| fmt_num(r.value))
        .collect();
    if !diverged.is_empty() {
        eprintln!(
            "control-scan: {} of {} values gave no exponent ({} = {}); their fields are empty",
            diverged.len(),
            rows.len(),
            a.param,
            diverged.join(", ")
        );
    }
    let prov = provenance::of_run("control-scan", &a.common, p)?;
    let list = scan_columns(&a.param);
    let columns = Columns(&list);
    if a.figure.any() {
        let symbol = crate::registry::paper_symbol(&a.param);
        let figure = ScanFigure {
            title: format!("Control scan over {symbol}, scheme {}", scheme.name()),
            param_label: format!("{symbol} (scanned, dimensionless)"),
            values: rows.iter().map(|r| r.value).collect(),
            classification: rows.iter().map(|r| r.classification.clone()).collect(),
            lambda1: rows.iter().map(|r| r.lambda1).collect(),
            lambda1_error: rows.iter().map(|r| r.lambda1_error).collect(),
            rms_u: rows.iter().map(|r| r.rms_u).collect(),
            max_u: rows.iter().map(|r| r.max_u).collect(),
        };
        a.figure.save(&figure, &prov.json())?;
    }
    if a.json {
        let records: Vec<_> = rows.iter().map(|r| row_json(&a.param, r)).collect();
        let fields = serde_json::json!({
            "preset": p.name,
            "scheme": scheme.name(),
            "param": a.param,
            "lambda1_of": if scheme == SchemeKind::Delayed { "the delay system" } else { "the controlled flow" },
        });
        let mut out = Out::to(stdout)?;
        out.json(&columns.document(prov.json(), fields, records))?;
        return out.finish();
    }
    // a number that could not be computed is an empty field; its row's classification says why
    let field = |x: f64| {
        if x.is_finite() {
            csv_num(x)
        } else {
            String::new()
        }
    };
    let mut out = Out::to(a.out.as_deref().or(stdout))?;
    out.provenance(&a.output, &prov.csv_line())?;
    out.csv(
        &columns.header(),
        rows.iter().map(|r| {
            format!(
                "{},{},{},{},{},{},{},{}",
                field(r.value),
                r.classification,
                r.period.map_or(String::new(), |p| p.to_string()),
                field(r.lambda1),
                field(r.lambda1_error),
                field(r.rms_u),
                field(r.max_u),
                r.mu.map_or(String::new(), field)
            )
        }),
    )?;
    out.finish()
}

/// A scan row as a JSON record: the scanned parameter under its own name (as in the CSV).
fn row_json(param: &str, r: &ScanRow) -> serde_json::Value {
    let mut first = serde_json::Map::new();
    first.insert(param.to_string(), num(r.value));
    first.insert("classification".into(), r.classification.clone().into());
    Fields::from(serde_json::Value::Object(first))
        .opt(
            "period",
            r.period.map(Into::into),
            &format!("not periodic on the section ({})", r.classification),
        )
        .num("lambda1", Ok(r.lambda1))
        .num("lambda1_error", Ok(r.lambda1_error))
        .num("rms_u", Ok(r.rms_u))
        .num("max_u", Ok(r.max_u))
        .opt("mu", r.mu.map(num), NO_MU)
        .build()
}

/// Why a controlled run has no adapted μ.
const NO_MU: &str = "only adaptive control adapts a parameter";

/// The `"control"` object of `lyapunov --json`.
fn control_json(r: &ControlledLyapunov) -> serde_json::Value {
    Fields::from(serde_json::json!({
        "scheme": r.scheme.name(),
        "effort_periods": r.effort.periods,
        "lambda1_of": if r.is_delay_system() {
            "the delay system (separation over the whole history segment)"
        } else {
            "the controlled flow"
        },
    }))
    .num("rms_u", Ok(r.effort.rms))
    .num("max_u", Ok(r.effort.max))
    .opt(
        "initial_max_u",
        r.initial_max_u.map(num),
        "the control was not on for a whole section period of the run",
    )
    .opt("mu", r.mu.map(num), NO_MU)
    .build()
}
