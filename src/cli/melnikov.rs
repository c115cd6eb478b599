//! `pendulab melnikov`: Melnikov thresholds (γ/c)_crit(η) = A/sqrt(Bs² + Bc²) for every
//! homoclinic / heteroclinic orbit (paper §5), and with `--compare` the simulated onset of a
//! chaotic attractor and of transient chaos on a coarser η grid (paper Figure 3).

use clap::Args;

use crate::analytic::chart::parse_range;
use crate::analytic::melnikov::{
    default_dtau, homoclinic_orbits, threshold_curves, ThresholdCurves,
};
use crate::analytic::onset::{
    chaos_onset_with_progress, separatrix_box, separatrix_initial_states, transient_onset,
    OnsetOptions, OnsetScan, TransientOnsetOptions, TransientOnsetScan,
};
use crate::analytic::plot::MelnikovFigure;
use crate::analytic::Unperturbed;
use crate::cli::budget::{short, Budget};
use crate::cli::common::{finite, range_spec, CommonArgs};
use crate::cli::output::{
    check_outputs, num, print_json, Columns, Fields, FigureArgs, Format, Out,
};
use crate::cli::progress::Progress;
use crate::cli::provenance;
use crate::error::{Error, Result};
use crate::registry::{linspace, Spacing};

#[derive(Debug, Args)]
pub struct MelnikovArgs {
    #[command(flatten)]
    pub common: CommonArgs,
    /// The η grid of the threshold curve, FROM:TO:N.
    #[arg(long, default_value = "0.25:5:80", value_name = "FROM:TO:N", value_parser = range_spec)]
    pub eta: String,
    /// Print one JSON object (orbits, their integrals over η, the minimum, the comparison).
    #[arg(long)]
    pub json: bool,
    /// Write the curve as CSV (one row per η and orbit).
    #[arg(long, value_name = "FILE")]
    pub csv: Option<String>,
    /// Leave out the first line of each CSV, the `# pendulab VERSION command=… preset=…`
    /// comment naming how the rows were made (docs/output.md).
    #[arg(long)]
    pub no_header: bool,
    /// The figure of the curves (and of the simulated onsets with --compare): --png F.png,
    /// --svg F.svg, --caption TEXT.
    #[command(flatten)]
    pub figure: FigureArgs,
    /// Also find the simulated onset of chaos (λ1 > 0 on a γ scan) at the preset's c.
    #[arg(long)]
    pub compare: bool,
    /// The coarser η grid of the comparison, FROM:TO:N.
    #[arg(long, default_value = "0.5:4:8", value_name = "FROM:TO:N", value_parser = range_spec)]
    pub compare_eta: String,
    /// The γ scan of the comparison, FROM:TO:N.
    #[arg(long, default_value = "0.02:1.5:38", value_name = "FROM:TO:N", value_parser = range_spec)]
    pub compare_gamma: String,
    /// Write the comparison scan as CSV (one row per η and γ).
    #[arg(long, value_name = "FILE")]
    pub compare_csv: Option<String>,
    /// Periods of the finite-time λ1 of the transient-chaos scan (--compare).
    #[arg(long, default_value_t = 100, value_parser = crate::cli::common::positive_count)]
    pub transient_window: usize,
    /// The transient-chaos box around the separatrix has N × N initial states (plus the three
    /// of the attractor scan).
    #[arg(long, default_value_t = 5, value_parser = crate::cli::common::positive_count)]
    pub transient_grid: usize,
    /// λ1 must exceed this (and 3× its error bar) to count as chaos.
    #[arg(long, default_value_t = 0.01, allow_hyphen_values = true, value_parser = finite)]
    pub lambda_min: f64,
}

/// One comparison row: the Melnikov γ_crit, the simulated onset of a chaotic attractor and
/// the onset of transient chaos at one η.
struct CompareRow<'a> {
    scan: &'a OnsetScan,
    transient: &'a TransientOnsetScan,
    gamma_crit: f64,
}

impl CompareRow<'_> {
    fn bound_holds(&self) -> Option<bool> {
        self.scan.onset.map(|g| self.gamma_crit <= g)
    }

    /// γ_crit ≤ transient onset ≤ attractor onset, where the onsets were found.
    fn order_holds(&self) -> Option<bool> {
        let t = self.transient.onset?;
        Some(self.gamma_crit <= t && self.scan.onset.is_none_or(|a| t <= a))
    }
}

/// One η of the comparison as JSON: a missing onset, bound or λ1 has its reason.
fn compare_json(r: &CompareRow) -> serde_json::Value {
    let no_onset = "no γ of the scan had λ1 above --lambda-min";
    let lambda1: Vec<_> = r.scan.lambda1.iter().map(|&l| num(l)).collect();
    let diverged = lambda1.iter().any(|l| l.is_null());
    let mut f = Fields::from(serde_json::json!({
        "eta": num(r.scan.eta),
        "gammas": r.scan.gammas,
    }))
    .num("melnikov_gamma_crit", Ok(r.gamma_crit))
    .opt("simulated_onset", r.scan.onset.map(num), no_onset)
    .opt(
        "bound_holds",
        r.bound_holds().map(serde_json::Value::Bool),
        no_onset,
    );
    let no_transient = "no γ of the scan had a finite-time λ1 above --lambda-min in the box";
    f = f
        .opt("transient_onset", r.transient.onset.map(num), no_transient)
        .opt(
            "order_holds",
            r.order_holds().map(serde_json::Value::Bool),
            no_transient,
        )
        .value(
            "transient_lambda1",
            Ok(serde_json::Value::Array(
                r.transient.lambda1.iter().map(|&l| num(l)).collect(),
            )),
        )
        .value(
            "transient_chaotic",
            Ok(serde_json::json!(r.transient.chaotic)),
        );
    f = if diverged {
        f.value(
            "lambda1",
            Err("null at a γ whose run left the range where RK4 is accurate".into()),
        )
    } else {
        f.value("lambda1", Ok(serde_json::Value::Array(lambda1)))
    };
    f.build()
}

fn grid(spec: &str, what: &str) -> Result<Vec<f64>> {
    let (a, b, n) = parse_range(spec, what)?;
    Ok(linspace(a, b, n, Spacing::Fraction))
}

/// Seconds one Melnikov integral takes per orbit sample (a sine, a cosine and two products).
const SECONDS_PER_INTEGRAL_SAMPLE: f64 = 20e-9;

/// Refuse, before the orbits are sampled, an η grid whose orbit samples (spacing 0.2/η_max,
/// two numbers each) exceed the memory limit or whose integrals take absurdly long. The
/// orbits' lengths come from sampling them once at the spacing of η = 1; when that fails the
/// threshold computation reports why.
fn check_eta_cost(a: &MelnikovArgs, params: &crate::model::Params, etas: &[f64]) -> Result<()> {
    let Ok(u) = Unperturbed::from_params(params) else {
        return Ok(());
    };
    let unit = default_dtau(&u, 1.0);
    let Ok(orbits) = homoclinic_orbits(&u, unit) else {
        return Ok(());
    };
    let eta_max = etas.iter().copied().fold(0.0, f64::max);
    let at_unit: f64 = orbits.iter().map(|o| o.beta.len() as f64).sum();
    let samples = at_unit * unit / default_dtau(&u, eta_max);
    let budget = Budget::current();
    let cause = format!("--eta {} (η up to {})", a.eta, short(eta_max));
    budget.keep(
        "melnikov",
        &cause,
        samples,
        "orbit samples",
        16.0,
        "lower the largest η of --eta",
    )?;
    let integrals = samples * etas.len() as f64;
    budget.work(
        "melnikov",
        &cause,
        &format!("{} integrand evaluations", short(integrals)),
        integrals * SECONDS_PER_INTEGRAL_SAMPLE,
        "lower the largest η or the count of --eta",
    )
}

fn compare(
    a: &MelnikovArgs,
    params: &crate::model::Params,
    preset: &crate::preset::Preset,
) -> Result<(ThresholdCurves, Vec<OnsetScan>, Vec<TransientOnsetScan>)> {
    let etas = grid(&a.compare_eta, "--compare-eta")?;
    let gammas = grid(&a.compare_gamma, "--compare-gamma")?;
    if gammas.iter().any(|&g| g < 0.0) {
        return Err(Error::InvalidParameter {
            field: "--compare-gamma".into(),
            rule: ">= 0".into(),
            value: gammas.iter().copied().fold(f64::INFINITY, f64::min),
        });
    }
    let curves = threshold_curves(params, &etas)?;
    // initial states around the orbit with the smallest threshold in the middle of the grid
    let u = Unperturbed::from_params(params)?;
    let orbits = homoclinic_orbits(&u, default_dtau(&u, 1.0))?;
    let mid = etas.len() / 2;
    let best = (0..curves.orbits.len())
        .min_by(|&i, &j| {
            curves.orbits[i].points[mid]
                .ratio
                .total_cmp(&curves.orbits[j].points[mid].ratio)
        })
        .unwrap_or(0);
    let opts = OnsetOptions {
        gammas,
        initial_states: separatrix_initial_states(&orbits[best]),
        steps_per_period: preset.run.steps_per_period,
        transient: a.common.transient.unwrap_or(200),
        periods: a.common.periods.unwrap_or(400),
        lambda_min: a.lambda_min,
    };
    let tr = TransientOnsetOptions {
        gammas: opts.gammas.clone(),
        transient: separatrix_box(
            &orbits[best],
            a.transient_grid,
            opts.steps_per_period,
            a.transient_window,
        ),
        lambda_min: a.lambda_min,
    };
    let pairs = etas.len() as f64 * opts.gammas.len() as f64;
    Budget::current().lane_steps(
        "melnikov",
        &format!(
            "the transient-chaos scan over {} η × {} γ, {} states of --transient-window {}",
            etas.len(),
            opts.gammas.len(),
            tr.transient.initial_states().len(),
            a.transient_window
        ),
        pairs * tr.transient.lane_periods() * opts.steps_per_period as f64,
        "lower --transient-grid or --transient-window",
    )?;
    let runs = pairs * opts.initial_states.len() as f64;
    Budget::current().steps(
        "melnikov",
        &format!(
            "--compare over {} η × {} γ with --periods {}",
            etas.len(),
            opts.gammas.len(),
            short(opts.periods as f64)
        ),
        runs * (opts.transient + opts.periods) as f64 * opts.steps_per_period as f64,
        "lower the counts of --compare-eta or --compare-gamma, or --periods",
    )?;
    let work = Progress::new(
        2 * pairs as u64,
        "attractor and transient-chaos onsets",
        false,
    );
    let step = || work.inc(1);
    let scans = chaos_onset_with_progress(params, &etas, &opts, &step)?;
    let transient = transient_onset(params, &etas, &tr, &step)?;
    work.finish();
    Ok((curves, scans, transient))
}

/// The columns of the threshold curve's CSV (and of the JSON `"rows"`), with their units.
const CURVE_COLUMNS: Columns = Columns(&[
    ("eta", "drive frequency η (dimensionless, per unit τ)"),
    ("orbit", "index of the unperturbed orbit"),
    ("label", "the orbit"),
    ("a", "A = ∫ v0² dτ along the orbit (rad² per unit τ)"),
    ("bs", "Bs = ∫ v0 sin β0 sin ητ dτ (rad)"),
    ("bc", "Bc = ∫ v0 sin β0 cos ητ dτ (rad)"),
    ("b", "|B| = √(Bs² + Bc²) (rad)"),
    ("gamma_over_c_crit", "(γ/c)_crit = A/|B| (dimensionless)"),
    ("gamma_crit", "γ_crit at the preset's c (model units of γ)"),
]);

pub fn run(a: &MelnikovArgs) -> Result<()> {
    a.figure.check()?;
    let [png, svg] = a.figure.outputs();
    check_outputs(&[
        ("--csv", a.csv.as_deref(), Format::Csv),
        png,
        svg,
        ("--compare-csv", a.compare_csv.as_deref(), Format::Csv),
    ])?;
    let preset = a.common.uncontrolled_preset("melnikov")?;
    let prov = provenance::of_run("melnikov", &a.common, &preset)?;
    let csv = |path: &str, header: &str, lines: Vec<String>| -> Result<()> {
        let mut w = Out::create(path)?;
        if !a.no_header {
            w.line(prov.csv_line())?;
        }
        w.csv(header, lines.into_iter())?;
        w.finish()
    };
    let params = preset.params;
    let etas = grid(&a.eta, "--eta")?;
    check_eta_cost(a, &params, &etas)?;
    let curves = threshold_curves(&params, &etas)?;
    let cmp = if a.compare {
        Some(compare(a, &params, &preset)?)
    } else {
        None
    };
    let c = params.c;
    let rows: Vec<CompareRow> = cmp.as_ref().map_or(vec![], |(cc, scans, tr)| {
        scans
            .iter()
            .zip(tr)
            .enumerate()
            .map(|(i, (s, t))| CompareRow {
                scan: s,
                transient: t,
                gamma_crit: c * cc.min_ratio[i],
            })
            .collect()
    });
    if let Some(path) = &a.csv {
        let lines = etas.iter().enumerate().flat_map(|(i, &eta)| {
            curves.orbits.iter().enumerate().map(move |(j, o)| {
                let p = &o.points[i];
                format!(
                    "{eta},{j},\"{}\",{},{},{},{},{},{}",
                    o.label,
                    p.a,
                    p.bs,
                    p.bc,
                    p.b,
                    p.ratio,
                    c * p.ratio
                )
            })
        });
        csv(path, CURVE_COLUMNS.header().as_str(), lines.collect())?;
    }
    if let (Some(path), true) = (&a.compare_csv, cmp.is_some()) {
        let lines: Vec<String> = rows
            .iter()
            .flat_map(|r| {
                (0..r.scan.gammas.len()).map(move |j| {
                    format!(
                        "{},{},{},{},{},{},{},{},{}",
                        r.scan.eta,
                        r.scan.gammas[j],
                        r.scan.lambda1[j],
                        r.scan.error[j],
                        r.scan.onset.is_some_and(|g| r.scan.gammas[j] >= g),
                        r.transient.lambda1[j],
                        r.transient.chaotic[j],
                        r.transient.onset.is_some_and(|g| r.scan.gammas[j] >= g),
                        r.gamma_crit
                    )
                })
            })
            .collect();
        csv(
            path,
            "eta,gamma,lambda1,lambda1_error,at_or_above_onset,transient_lambda1,\
             transient_chaotic,at_or_above_transient_onset,melnikov_gamma_crit",
            lines,
        )?;
    }
    if a.figure.any() {
        let figure = MelnikovFigure {
            curves: &curves,
            compare: cmp.as_ref().map(|(_, s, t)| (s.as_slice(), t.as_slice())),
        };
        figure.check()?;
        a.figure.save(&figure, &prov.json())?;
    }
    if a.json {
        let records: Vec<serde_json::Value> = etas
            .iter()
            .enumerate()
            .flat_map(|(i, &eta)| {
                curves.orbits.iter().enumerate().map(move |(j, o)| {
                    let p = &o.points[i];
                    CURVE_COLUMNS.record([
                        num(eta),
                        j.into(),
                        o.label.clone().into(),
                        num(p.a),
                        num(p.bs),
                        num(p.bc),
                        num(p.b),
                        num(p.ratio),
                        num(c * p.ratio),
                    ])
                })
            })
            .collect();
        let v = serde_json::json!({
            "provenance": prov.json(),
            "units": CURVE_COLUMNS.units(),
            "rows": records,
            "c": num(c),
            "etas": etas,
            "orbits": curves.orbits.iter().map(|o| serde_json::json!({
                "label": o.label, "kind": o.kind, "from": num(o.from), "to": num(o.to),
                "energy": num(o.energy), "a": num(o.a), "a_quadrature": num(o.a_quadrature),
                "junction_mismatch": num(o.junction_mismatch), "energy_error": num(o.energy_error),
                "has_mirror": o.has_mirror,
                "points": o.points.iter().map(|p| serde_json::json!({
                    "eta": num(p.eta), "bs": num(p.bs), "bc": num(p.bc), "b": num(p.b),
                    "gamma_over_c_crit": num(p.ratio),
                })).collect::<Vec<_>>(),
            })).collect::<Vec<_>>(),
        });
        let no_threshold = "null at an η where no orbit gives a finite threshold (B = 0)";
        let list = |scale: f64| {
            let v: Vec<_> = curves.min_ratio.iter().map(|&r| num(scale * r)).collect();
            if v.iter().any(|x| x.is_null()) {
                Err(no_threshold.to_string())
            } else {
                Ok(serde_json::Value::Array(v))
            }
        };
        let compare = cmp
            .as_ref()
            .map(|_| serde_json::Value::Array(rows.iter().map(compare_json).collect()));
        let v = Fields::from(v)
            .value("min_gamma_over_c_crit", list(1.0))
            .value("gamma_crit", list(c))
            .opt("compare", compare, "not computed (no --compare)")
            .build();
        return print_json(&v);
    }
    let mut out = Out::stdout();
    out.line(format_args!("set  {}", prov.changed_text()))?;
    out.line("orbits of the unperturbed system (d = 0, γ = 0, c = 0):")?;
    for (j, o) in curves.orbits.iter().enumerate() {
        out.line(format_args!(
            "  [{j}] {}{}: H = {:+.6}, A = {:.10} (∫|v|dβ = {:.10}), junction {:.1e}, |ΔH| ≤ {:.1e}",
            o.label,
            if o.has_mirror {
                " and its mirror"
            } else {
                ""
            },
            o.energy,
            o.a,
            o.a_quadrature,
            o.junction_mismatch,
            o.energy_error
        ))?;
    }
    out.text(format_args!("{:>8}", "η"))?;
    for j in 0..curves.orbits.len() {
        out.text(format_args!("  {:>13}", format!("A/|B| [{j}]")))?;
    }
    out.line(format_args!(
        "  {:>13}  {:>13}",
        "(γ/c)_crit",
        format!("γ_crit(c={c})")
    ))?;
    for (i, &eta) in etas.iter().enumerate() {
        out.text(format_args!("{eta:8.4}"))?;
        for o in &curves.orbits {
            out.text(format_args!("  {:13.6}", o.points[i].ratio))?;
        }
        out.line(format_args!(
            "  {:13.6}  {:13.6}",
            curves.min_ratio[i],
            c * curves.min_ratio[i]
        ))?;
    }
    if !rows.is_empty() {
        out.line(format_args!(
            "comparison with simulation (c = {c}, λ1 > {} on the γ scan {}):",
            a.lambda_min, a.compare_gamma
        ))?;
        out.line(format_args!(
            "{:>8}  {:>14}  {:>16}  {:>15}  bound",
            "η", "Melnikov γ_crit", "attractor onset", "transient onset"
        ))?;
        for r in &rows {
            let onset = r
                .scan
                .onset
                .map_or("none found".to_string(), |g| format!("{g:.4}"));
            let transient = r
                .transient
                .onset
                .map_or("none found".to_string(), |g| format!("{g:.4}"));
            let verdict = match r.bound_holds() {
                Some(true) => "holds",
                Some(false) => "VIOLATED (γ, c not small: outside the theory)",
                None => "holds (no chaos found in the scan)",
            };
            let order = match r.order_holds() {
                Some(true) => "",
                Some(false) => "; order γ_crit ≤ transient ≤ attractor VIOLATED",
                None => "",
            };
            out.line(format_args!(
                "{:8.4}  {:14.6}  {:>16}  {:>15}  {verdict}{order}",
                r.scan.eta, r.gamma_crit, onset, transient
            ))?;
        }
        if c > 0.1 {
            out.line(format_args!(
                "note: c = {c} is not small; Melnikov's first-order theory may not bound the onset"
            ))?;
        }
    }
    out.finish()
}
