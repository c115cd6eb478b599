//! `pendulab stability`: relative equilibria, their stability by Lyapunov's direct method, the
//! upright criterion (3.9) and an optional two-parameter stability chart (CSV / PNG).

use clap::Args;

use crate::analytic::chart::{chart_csv_rows, stability_chart, Axis, StabilityChart};
use crate::analytic::equilibria::{check_derived, relative_equilibria, upright_criterion};
use crate::analytic::plot::StabilityChartFigure;
use crate::analytic::Unperturbed;
use crate::cli::common::IntegratorArg;
use crate::cli::output::{check_outputs, fixed, num, print_json, Fields, FigureArgs, Format, Out};
use crate::cli::provenance::Provenance;
use crate::error::{fmt_num, Error, Result};
use crate::preset::Preset;

#[derive(Debug, Args)]
pub struct StabilityArgs {
    /// A bundled preset name or a path to a preset TOML file.
    #[arg(long, default_value = "chaos")]
    pub preset: String,
    /// Override a parameter by its name in docs/model.md, e.g. --set rho=1.5 (repeatable).
    #[arg(long = "set", value_name = "KEY=VALUE")]
    pub sets: Vec<String>,
    /// Print one JSON object (equilibria, upright criterion, chart categories).
    #[arg(long)]
    pub json: bool,
    /// Stability chart over two parameters: X:FROM:TO:N,Y:FROM:TO:N with X, Y among a (varies
    /// j33 = j22 − a j11), rho, j23 or any parameter name.
    #[arg(long, value_name = "X:A:B:N,Y:A:B:N", value_parser = crate::cli::common::two_range_spec)]
    pub chart: Option<String>,
    /// The chart as a figure (--png F.png, --svg F.svg, --caption TEXT): the cells coloured by
    /// their equilibria, the legend beside the chart.
    #[command(flatten)]
    pub figure: FigureArgs,
    /// Write the chart as CSV.
    #[arg(long, value_name = "FILE")]
    pub csv: Option<String>,
    /// Leave out the CSV's first line, the `# pendulab VERSION command=… preset=…` comment
    /// naming how the rows were made (docs/output.md).
    #[arg(long)]
    pub no_header: bool,
}

fn parse_chart(spec: &str) -> Result<(Axis, Axis)> {
    let (x, y) = spec.split_once(',').ok_or_else(|| {
        Error::Input(format!(
            "--chart '{spec}': expected two axes X:FROM:TO:N,Y:FROM:TO:N, e.g. rho:0:3:121,a:-1:1:81"
        ))
    })?;
    Ok((Axis::parse(x)?, Axis::parse(y)?))
}

fn eig_text(e: [[f64; 2]; 2]) -> String {
    let one = |z: [f64; 2]| {
        if z[1] == 0.0 {
            fixed(z[0], 6, true)
        } else {
            format!("{}{}i", fixed(z[0], 6, true), fixed(z[1], 6, true))
        }
    };
    format!("{}, {}", one(e[0]), one(e[1]))
}

pub fn run(a: &StabilityArgs) -> Result<()> {
    let base = Preset::load(&a.preset)?;
    let mut preset = base.clone();
    preset.apply_overrides(&a.sets)?;
    preset.validate()?;
    let prov = Provenance::new("stability", &preset, &base, IntegratorArg::Rk4);
    let params = preset.params;
    a.figure.check()?;
    if a.chart.is_none() && (a.figure.any() || a.csv.is_some()) {
        return Err(Error::Usage(
            "--png, --svg and --csv write the stability chart: give its axes with --chart \
             X:A:B:N,Y:A:B:N"
                .into(),
        ));
    }
    let [png, svg] = a.figure.outputs();
    check_outputs(&[png, svg, ("--csv", a.csv.as_deref(), Format::Csv)])?;
    let u = Unperturbed::from_params(&params)?;
    check_derived(&u)?;
    let eqs = relative_equilibria(&u);
    let crit = upright_criterion(&params);
    let chart: Option<StabilityChart> = match &a.chart {
        Some(spec) => {
            let (x, y) = parse_chart(spec)?;
            let spinner = crate::cli::progress::Progress::spinner("stability chart", false);
            let chart = stability_chart(&params, &x, &y)?;
            spinner.finish();
            Some(chart)
        }
        None => None,
    };
    if let Some(ch) = &chart {
        if let Some(path) = &a.csv {
            let (header, rows) = chart_csv_rows(ch);
            let mut w = Out::create(path)?;
            if !a.no_header {
                w.line(prov.csv_line())?;
            }
            w.csv(&header, rows.into_iter())?;
            w.finish()?;
        }
        a.figure
            .save(&StabilityChartFigure { chart: ch }, &prov.json())?;
    }
    let note = (params.d != 0.0 || params.gamma != 0.0).then(|| {
        format!(
            "d = {} and γ = {} are set to 0: relative equilibria are those of the autonomous system (paper §3)",
            params.d, params.gamma
        )
    });
    let categories: Vec<(String, usize)> = chart.as_ref().map_or(vec![], |ch| {
        ch.categories()
            .into_iter()
            .map(|k| {
                let n = ch.cells.iter().filter(|c| c.category() == k).count();
                (k, n)
            })
            .collect()
    });
    if a.json {
        let upright = Fields::from(serde_json::json!({
            "applies": crit.applies, "minus_a_rho2": num(-crit.k), "verdict": crit.verdict,
        }))
        .opt(
            "upright_stable",
            crit.upright_stable.map(Into::into),
            "j23 ≠ 0: β = 0 is not an equilibrium",
        )
        .opt(
            "rho_star",
            crit.rho_star.map(num),
            "a ≥ 0: no spin rate stabilises the upright position",
        )
        .build();
        let v = serde_json::json!({
            "provenance": prov.json(),
            "units": {
                "beta": "rad", "potential": "U(β), dimensionless (docs/model.md)",
                "curvature": "U''(β), per unit τ²", "eigenvalues": "[re, im] per unit τ",
                "a": "(j22 − j33)/j11, dimensionless", "j23": "j23/j11, dimensionless", "rho": "ρ, dimensionless spin rate",
                "c": "c, dimensionless damping", "k": "aρ², dimensionless",
            },
            "a": num(u.a), "j23": num(u.j23), "rho": num(u.rho), "c": num(u.c), "k": num(u.k()),
            "equilibria": eqs.iter().map(|e| serde_json::json!({
                "beta": num(e.beta), "name": e.name, "potential": num(e.potential),
                "curvature": num(e.curvature),
                "derivatives": e.derivatives.iter().map(|&d| num(d)).collect::<Vec<_>>(),
                "stability": e.stability, "verdict": e.stability.label(),
                "eigenvalues": e.eigenvalues.iter().map(|z| [num(z[0]), num(z[1])]).collect::<Vec<_>>(),
            })).collect::<Vec<_>>(),
            "upright": upright,
        });
        let v = Fields::from(v)
            .opt(
                "note",
                note.clone().map(Into::into),
                "d = γ = 0 already: the system is autonomous",
            )
            .opt(
                "chart",
                chart.as_ref().map(|ch| serde_json::json!({
                    "x": ch.x, "y": ch.y,
                    "categories": categories.iter().map(|(k, n)| serde_json::json!({"category": k, "cells": n})).collect::<Vec<_>>(),
                })),
                "no chart asked for (--chart X:A:B:N,Y:A:B:N)",
            )
            .build();
        return print_json(&v);
    }
    let mut out = Out::stdout();
    out.line(format_args!(
        "parameters  a = {}  j23/j11 = {}  ρ = {}  c = {}  (k = aρ² = {})",
        fixed(u.a, 6, false),
        fixed(u.j23, 6, false),
        fmt_num(u.rho),
        fmt_num(u.c),
        fixed(u.k(), 6, false)
    ))?;
    out.line(format_args!("set         {}", prov.changed_text()))?;
    if let Some(n) = &note {
        out.line(format_args!("note        {n}"))?;
    }
    out.line("equilibria  β in (−π, π]; V = U(β); eigenvalues of λ² + cλ + U'' = 0")?;
    for e in &eqs {
        out.line(format_args!(
            "  β = {:+.8} ({:+8.3}°) {:8} U = {}  U'' = {}  λ = {}  → {}",
            e.beta,
            e.beta.to_degrees(),
            e.name,
            fixed(e.potential, 6, true),
            fixed(e.curvature, 6, true),
            eig_text(e.eigenvalues),
            e.stability.label()
        ))?;
    }
    out.line(format_args!("upright     {}", crit.verdict))?;
    if let Some(ch) = &chart {
        out.line(format_args!(
            "chart       {} × {} ({} cells):",
            ch.x.name,
            ch.y.name,
            ch.cells.len()
        ))?;
        for (k, n) in &categories {
            out.line(format_args!("  {n:6} cells  {k}"))?;
        }
    }
    out.finish()
}
