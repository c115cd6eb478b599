//! `pendulab basins`: basins of attraction on the section by MICM (paper §8), with the check
//! against direct integration, the boundary dimension, PNG/CSV/JSON output and a bench mode.

use std::time::Instant;

use crate::basins::{
    accuracy_warning, basin_entropy, basins_from_images, box_counting_dimension,
    brute_force_labels, check_against_brute_force, compute_basins, compute_basins_reporting,
    default_v_range, estimated_seconds, node_grids, node_image_rows, uncertainty_dimension,
    wada_test, warning_text, BasinEntropy, BasinMap, BasinSettings, CheckReport, DimensionFit,
    Grid, Settle, WadaTest, Window, SINK, TARGET_AGREEMENT,
};
use crate::cli::budget::{short, Budget};
use crate::cli::common::{grid_spec, positive_count, CommonArgs, IntegratorArg};
use crate::cli::output::{check_outputs, num, Fields, FigureArgs, Format, Out};
use crate::cli::progress::Progress;
use crate::cli::provenance::{self, Provenance};
use crate::cli::shard::{bits, from_bits, run_shard, Job, ShardArgs, Shards};
use crate::error::{Error, Result};
use crate::plot::basins::BasinsFigure;
use crate::preset::Preset;
use clap::Args;

#[derive(Debug, Args)]
pub struct BasinsArgs {
    #[command(flatten)]
    pub common: CommonArgs,
    /// Cells along β × along v.
    #[arg(long, default_value = "400x400", value_parser = grid_spec)]
    pub grid: String,
    /// Window B0:B1:V0:V1 of the section (β over at most one turn; `pi` allowed).
    /// Default: β over a full turn, v in ±(1.5 η + 1). A smaller window is a zoom: paths that
    /// leave it continue on a context map of the full turn.
    #[arg(long, allow_hyphen_values = true)]
    pub window: Option<String>,
    /// v range V0:V1 of the context map for a zoom (default: the default window's).
    #[arg(long, allow_hyphen_values = true)]
    pub context_v: Option<String>,
    /// Grid of the context map for a zoom.
    #[arg(long, default_value = "200x200", value_parser = grid_spec)]
    pub context_grid: String,
    /// RK4 steps per period for the node images only (default: the preset's steps per period;
    /// the refinement, --check and --bench always use the preset's).
    #[arg(long, value_name = "N", value_parser = positive_count)]
    pub node_steps: Option<usize>,
    /// Refine adaptively: cells whose image straddles labels are subdivided (--levels) and the
    /// centres of those still unresolved are integrated directly on the SIMD ensemble until
    /// an attractor captures them, e.g. `pendulab basins --preset chaos --set c=0.1 --refine`.
    #[arg(long)]
    pub refine: bool,
    /// Label every cell's centre by direct integration on the SIMD ensemble (the reference
    /// the other maps are measured against), e.g. `pendulab basins --grid 200x200 --exact`.
    #[arg(long, conflicts_with_all = ["refine", "no_settle"])]
    pub exact: bool,
    /// Subdivision levels of --refine (1: 2×2 sub-cells, 2: 4×4, …; 0: integrate every
    /// unresolved cell's centre at once).
    #[arg(long, value_name = "N", default_value_t = 1, value_parser = clap::value_parser!(u32).range(0..=4))]
    pub levels: u32,
    /// Keep the labels of the cell sorting on boundary cells (no boundary settling at all).
    #[arg(long, conflicts_with = "refine")]
    pub no_settle: bool,
    /// Random cells checked by direct integration on the SIMD ensemble for the map's stated
    /// accuracy (Wilson 95 % interval; 0: none). A map whose sampled agreement is below 98 %
    /// carries a warning naming --refine and --exact with their estimated time.
    #[arg(long, value_name = "K", default_value_t = crate::basins::DEFAULT_SAMPLE)]
    pub sample: usize,
    /// Box side in cells of the basin entropy S_b and the boundary basin entropy S_bb.
    #[arg(long, value_name = "N", default_value_t = 5, value_parser = positive_count)]
    pub entropy_box: usize,
    /// Check K random cells' centres against direct integration (agreement away from and on
    /// boundary cells).
    #[arg(long, value_name = "K", value_parser = positive_count)]
    pub check: Option<usize>,
    /// Seed of the random cells of --check.
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
    /// The basin map as a figure (--png F.png, --svg F.svg, --caption TEXT): one colour per
    /// attractor, each attractor's section points marked, the legend beside the map.
    #[command(flatten)]
    pub figure: FigureArgs,
    /// Write the cells as CSV i,j,beta,v,label,attractor,steps,boundary,confidence.
    #[arg(long, value_name = "FILE")]
    pub csv: Option<String>,
    /// Print the result as one JSON object.
    #[arg(long)]
    pub json: bool,
    /// Leave out the CSV's first line, the `# pendulab VERSION command=… preset=…` comment
    /// naming how the cells were made (docs/output.md).
    #[arg(long)]
    pub no_header: bool,
    /// Time MICM and brute-force labelling of every cell in one run and report the ratio.
    #[arg(long)]
    pub bench: bool,
    /// With --shard the part K of N is a share of the node rows (the node images, one period
    /// of RK4 each); merge does the sorting, the attractor merging, the settling, the boundary
    /// dimension and --check.
    #[command(flatten)]
    pub shard: ShardArgs,
}

/// Bytes a basin map keeps per cell: its label and step count, its node image, the work arrays
/// of the cell sorting and its CSV row.
const CELL_BYTES: f64 = 64.0;

/// Refuse, before any work, a basin map whose cells exceed the memory limit or whose RK4 steps
/// (one period per grid node, up to the capture's periods per --check cell and, with --bench,
/// per cell) are absurd.
fn check_basins_cost(a: &BasinsArgs, p: &Preset, s: &BasinSettings) -> Result<()> {
    let budget = Budget::current();
    let nodes = |g: Grid| (g.n_beta + 1) as f64 * (g.n_v + 1) as f64;
    let cells = s.grid.cells() as f64
        + if s.window.is_full_turn() {
            0.0
        } else {
            s.context_grid.cells() as f64
        };
    let cause = format!("--grid {}", a.grid);
    budget.keep(
        "basins",
        &cause,
        cells,
        "cells",
        CELL_BYTES,
        "lower --grid (or --context-grid)",
    )?;
    let spp = p.run.steps_per_period as f64;
    let node_steps = s.node_steps_per_period.map_or(spp, |n| n as f64);
    let per_cell = s.capture.max_periods as f64 * spp;
    let checked = a.check.map_or(0.0, |k| k as f64);
    let benched = if a.bench { s.grid.cells() as f64 } else { 0.0 };
    let steps =
        (nodes(s.grid) + nodes(s.context_grid)) * node_steps + (checked + benched) * per_cell;
    budget.steps(
        "basins",
        &format!("{cause} with --check {}", short(checked)),
        steps,
        "lower --grid or --check",
    )?;
    // on the ensemble: the sample (each sampled centre and its perturbed twin, at most one per
    // cell), and with --refine / --exact up to every cell's centre (and
    // the sub-cell corners, one period each), each at most the capture's periods
    let direct = match s.settle {
        Settle::Exact | Settle::Integrated => s.grid.cells() as f64,
        _ => 0.0,
    };
    let corners = if s.settle == Settle::Integrated {
        s.grid.cells() as f64 * ((1u64 << (2 * s.adaptive.levels)) as f64 + 1.0)
    } else {
        0.0
    };
    let flag = match s.settle {
        Settle::Exact => " with --exact",
        Settle::Integrated => " with --refine",
        _ => "",
    };
    budget.lane_steps(
        "basins",
        &format!("{cause}{flag} and --sample {}", a.sample),
        (2.0 * a.sample.min(s.grid.cells()) as f64 + direct) * per_cell + corners * spp,
        "lower --grid or --sample",
    )
}

/// The settings a command line asks for.
pub fn settings(a: &BasinsArgs, p: &Preset) -> Result<BasinSettings> {
    let grid = Grid::parse(&a.grid)?;
    let (v0, v1) = match &a.context_v {
        Some(t) => {
            let w = Window::parse(&format!("-pi:pi:{t}"))?;
            (w.v_min, w.v_max)
        }
        None => default_v_range(&p.params),
    };
    let window = match &a.window {
        Some(t) => Window::parse(t)?,
        None => Window::full_turn(v0, v1),
    };
    let mut s = BasinSettings::new(window, grid);
    s.context_v = (v0, v1);
    s.context_grid = Grid::parse(&a.context_grid)?;
    s.node_steps_per_period = a.node_steps;
    s.sample = a.sample;
    s.adaptive.levels = a.levels;
    s.settle = if a.exact {
        Settle::Exact
    } else if a.refine {
        Settle::Integrated
    } else if a.no_settle {
        Settle::SortingOnly
    } else {
        Settle::Interpolated
    };
    s.validate()?;
    Ok(s)
}

/// A basins command line checked before any work: the preset, its stepper and the settings.
fn plan(a: &BasinsArgs) -> Result<(Preset, crate::integrate::Rk4, BasinSettings)> {
    if a.common.integrator != IntegratorArg::Rk4 {
        return Err(Error::Usage(
            "--integrator: basins map the section with fixed-step RK4 only (use rk4)".into(),
        ));
    }
    a.figure.check()?;
    let [png, svg] = a.figure.outputs();
    check_outputs(&[png, svg, ("--csv", a.csv.as_deref(), Format::Csv)])?;
    let p = a.common.uncontrolled_preset("basins")?;
    let rk = p.rk4()?;
    let s = settings(a, &p)?;
    check_basins_cost(a, &p, &s)?;
    Ok((p, rk, s))
}

pub fn run(a: &BasinsArgs) -> Result<()> {
    let (p, rk, s) = plan(a)?;
    if let Some(shard) = a.shard.shard {
        if a.bench {
            return Err(Error::Usage(
                "--shard with --bench: the bench times a whole map in one process; drop one".into(),
            ));
        }
        let grids = node_grids(&rk, p.run.section, &s)?;
        let rows = grids.iter().map(|(_, g)| g.n_v + 1).sum();
        let job = Job::of_this_run::<BasinsArgs>("basins", &p, shard, rows)?;
        return run_shard(&job, shard, a.shard.shard_out.as_deref(), |range| {
            let work = Progress::spinner("mapping the node rows", false);
            let mut body = Vec::new();
            let mut first = 0;
            for &grid in &grids {
                let n = grid.1.n_v + 1;
                let (lo, hi) = (
                    range.start.clamp(first, first + n),
                    range.end.clamp(first, first + n),
                );
                if lo < hi {
                    let images =
                        node_image_rows(&rk, p.run.section, &s, grid, lo - first..hi - first)?;
                    let cols = images.len() / (hi - lo);
                    body.extend(images.chunks(cols).map(|row| {
                        serde_json::Value::Array(row.iter().flatten().map(|&x| bits(x)).collect())
                    }));
                }
                first += n;
            }
            work.finish();
            Ok(serde_json::Value::Array(body))
        });
    }
    let work = Progress::spinner("mapping the basins", false);
    let cells = Progress::new(
        s.grid.cells() as u64,
        "cells labelled by direct integration",
        false,
    );
    let map = compute_basins_reporting(&rk, p.run.section, &s, &|n| cells.set_position(n as u64))?;
    cells.finish();
    finish(a, (&p, &rk, &s), map, work, None)
}

/// Join the shards of a basin map (its node rows) into its outputs: the cell sorting, the
/// attractor merging, the settling, the boundary dimension and --check run here (standard
/// output into `stdout`).
pub fn merge(a: &BasinsArgs, shards: &Shards, stdout: Option<&str>) -> Result<()> {
    let (p, rk, s) = plan(a)?;
    let grids = node_grids(&rk, p.run.section, &s)?;
    let rows = grids.iter().map(|(_, g)| g.n_v + 1).sum();
    shards.check_job(&Job::new::<BasinsArgs>(
        "basins",
        shards.argv(),
        &p,
        shards.n(),
        rows,
    )?)?;
    let rows: Vec<Vec<f64>> = shards.join(|body, _| {
        body.as_array()?
            .iter()
            .map(|r| r.as_array()?.iter().map(from_bits).collect())
            .collect()
    })?;
    let mut rows = rows.into_iter();
    let images: Vec<Vec<[f64; 2]>> = grids
        .iter()
        .map(|(_, g)| {
            let flat: Vec<f64> = rows.by_ref().take(g.n_v + 1).flatten().collect();
            flat.chunks_exact(2).map(|x| [x[0], x[1]]).collect()
        })
        .collect();
    let work = Progress::spinner("mapping the basins", false);
    let map = basins_from_images(&rk, p.run.section, &s, images)?;
    finish(a, (&p, &rk, &s), map, work, stdout)
}

/// What follows the map: the boundary dimensions, --check, --bench and the outputs (the text
/// or JSON into the file `stdout`, else standard output).
fn finish(
    a: &BasinsArgs,
    (p, rk, s): (&Preset, &crate::integrate::Rk4, &BasinSettings),
    map: BasinMap,
    work: Progress,
    stdout: Option<&str>,
) -> Result<()> {
    let wrap = map.window.is_full_turn();
    let boxes = box_counting_dimension(&map.labels, map.grid, wrap);
    let uncertainty = uncertainty_dimension(&map.labels, map.grid, wrap);
    let measures = Measures {
        entropy: basin_entropy(&map.labels, map.grid, a.entropy_box),
        wada: wada_test(&map.labels, map.grid, wrap, WADA_Q),
    };
    let check = match a.check {
        Some(k) => Some(check_against_brute_force(rk, &map, k, a.seed, &s.capture)?),
        None => None,
    };
    let bench = if a.bench {
        Some(bench(rk, p, s, &map)?)
    } else {
        None
    };
    work.finish();
    let prov = provenance::of_run("basins", &a.common, p)?;
    let (nb, nv) = (map.grid.n_beta, map.grid.n_v);
    let figure = BasinsFigure {
        map: &map,
        title: format!("Basins of attraction on the section ({nb} × {nv} cells)"),
        notes: figure_notes(&map, &measures),
    };
    a.figure.save(&figure, &prov.json())?;
    if let Some(path) = &a.csv {
        write_cells_csv(&map, path, (!a.no_header).then_some(&prov))?;
    }
    let mut out = Out::to(stdout)?;
    if a.json {
        let mut v = to_json(
            s.settle,
            &map,
            &boxes,
            &uncertainty,
            &measures,
            check.as_ref(),
            bench.as_ref(),
        );
        v["provenance"] = prov.json();
        v["units"] = serde_json::json!({
            "beta": "rad (the section's β, over at most one turn)",
            "v": "rad per unit τ",
            "basin_fraction": "fraction of the window's cells",
            "lambda1": "natural log per unit τ",
            "s_b": "nats per box", "s_bb": "nats per boundary box",
            "timing": "seconds",
        });
        out.json(&v)?;
        return out.finish();
    }
    out.line(format_args!("set  {}", prov.changed_text()))?;
    print_summary(
        &mut out,
        &map,
        &boxes,
        &uncertainty,
        &measures,
        check.as_ref(),
        bench.as_ref(),
    )?;
    out.finish()
}

/// Largest square half-side (in cells) of the Wada test.
const WADA_Q: usize = 3;

/// The basin entropy and the Wada test of a map.
struct Measures {
    entropy: BasinEntropy,
    wada: Option<WadaTest>,
}

/// The figures of `--bench`.
#[derive(Debug, Clone)]
pub struct BenchReport {
    pub micm_seconds: f64,
    pub brute_seconds: f64,
    pub brute_periods: usize,
    /// Fraction of cells where MICM and brute force agree (brute force unsettled = disagree).
    pub agreement: f64,
    pub agreement_away: f64,
    pub unsettled: usize,
    pub threads: usize,
    /// CPU seconds of the process (all threads) in each part, where the OS reports them.
    pub micm_cpu: Option<f64>,
    pub brute_cpu: Option<f64>,
}

/// CPU time of this process (user + system, all threads) from /proc/self/stat (Linux, clock
/// ticks of 1/100 s); None elsewhere.
fn process_cpu_seconds() -> Option<f64> {
    let stat = std::fs::read_to_string("/proc/self/stat").ok()?;
    // fields after the parenthesised command name; utime and stime are fields 14 and 15
    let rest = &stat[stat.rfind(')')? + 2..];
    let f: Vec<&str> = rest.split_whitespace().collect();
    let ticks: f64 = f.get(11)?.parse::<f64>().ok()? + f.get(12)?.parse::<f64>().ok()?;
    Some(ticks / 100.0)
}

fn bench(
    rk: &crate::integrate::Rk4,
    p: &Preset,
    s: &BasinSettings,
    first: &BasinMap,
) -> Result<BenchReport> {
    // time a second, warm MICM run, then label every cell by direct integration
    let (t, cpu0) = (Instant::now(), process_cpu_seconds());
    let map = compute_basins(rk, p.run.section, s)?;
    let micm_seconds = t.elapsed().as_secs_f64();
    let cpu1 = process_cpu_seconds();
    debug_assert_eq!(map.labels, first.labels);
    let t = Instant::now();
    let (direct, periods) = brute_force_labels(rk, &map, &s.capture)?;
    let brute_seconds = t.elapsed().as_secs_f64();
    let cpu2 = process_cpu_seconds();
    let diff = |a: Option<f64>, b: Option<f64>| Some(b? - a?);
    let boundary = map.boundary();
    let (mut agree, mut away, mut away_agree, mut unsettled) = (0, 0, 0, 0);
    for (c, d) in direct.iter().enumerate() {
        let ok = *d == Some(map.labels[c]);
        agree += usize::from(ok);
        unsettled += usize::from(d.is_none());
        if !boundary[c] {
            away += 1;
            away_agree += usize::from(ok);
        }
    }
    let n = direct.len() as f64;
    Ok(BenchReport {
        micm_seconds,
        brute_seconds,
        brute_periods: periods,
        agreement: agree as f64 / n,
        agreement_away: away_agree as f64 / away.max(1) as f64,
        unsettled,
        threads: rayon::current_num_threads(),
        micm_cpu: diff(cpu0, cpu1),
        brute_cpu: diff(cpu1, cpu2),
    })
}

fn fit_json(f: &DimensionFit) -> serde_json::Value {
    let why = "too few boundary cells at the box sizes for a fit";
    Fields::from(serde_json::json!({
        "points": f.points.iter().map(|(s, v)| serde_json::json!([s, num(*v)])).collect::<Vec<_>>(),
    }))
    .opt(
        "dimension",
        f.dimension.is_finite().then(|| num(f.dimension)),
        why,
    )
    .opt("slope", f.slope.is_finite().then(|| num(f.slope)), why)
    .build()
}

fn to_json(
    settle: Settle,
    map: &BasinMap,
    boxes: &DimensionFit,
    uncertainty: &DimensionFit,
    measures: &Measures,
    check: Option<&CheckReport>,
    bench: Option<&BenchReport>,
) -> serde_json::Value {
    let attractors: Vec<_> = map
        .attractors
        .iter()
        .enumerate()
        .map(|(k, a)| {
            Fields::from(serde_json::json!({
                "label": k,
                "name": a.name(),
                "kind": a.kind.label(),
                "rotation": num(a.rotation),
                "basin_fraction": num(a.basin_fraction),
                "cells": a.cells,
                "candidates_merged": a.candidates,
                "points": a.points.iter().map(|x| serde_json::json!([num(x[0]), num(x[1])])).collect::<Vec<_>>(),
            }))
            .opt(
                "period",
                a.period().map(Into::into),
                &format!("not periodic on the section ({})", a.kind.label()),
            )
            .opt(
                "lambda1",
                a.lambda1.map(num),
                "not computed: the attractor is periodic (its section repeats)",
            )
            .opt(
                "sampled_basin_fraction",
                map.accuracy
                    .as_ref()
                    .and_then(|s| s.basin_fractions.get(k))
                    .map(|f| serde_json::json!({"fraction": num(f.fraction), "interval95": [num(f.low), num(f.high)]})),
                "no accuracy sample (--sample 0)",
            )
            .build()
        })
        .collect();
    let boundary_cells = map.boundary().iter().filter(|&&b| b).count();
    let v = serde_json::json!({
        "window": map.window,
        "grid": map.grid,
        "attractors": attractors,
        "sink_fraction": num(map.sink_fraction),
        "candidates": map.candidates,
        "boundary_cells": boundary_cells,
        "boundary_fraction": num(boundary_cells as f64 / map.labels.len() as f64),
        "relabelled_boundary_cells": map.relabelled,
        "box_counting": fit_json(boxes),
        "uncertainty": fit_json(uncertainty),
        "basin_entropy": {
            "box_cells": measures.entropy.box_cells,
            "boxes": measures.entropy.boxes,
            "boundary_boxes": measures.entropy.boundary_boxes,
            "s_b": num(measures.entropy.s_b),
            "s_b_error": num(measures.entropy.s_b_error),
            "s_bb": num(measures.entropy.s_bb),
            "s_bb_error": num(measures.entropy.s_bb_error),
            "fractal_by_log2_criterion": measures.entropy.fractal,
        },
        "method": settle,
        "mean_confidence": num(map.confidence.iter().map(|&c| f64::from(c)).sum::<f64>() / map.confidence.len().max(1) as f64),
        "unresolved_cells": map.unresolved_cells(),
        "timing": map.timing,
    });
    let mut extra = Fields::from(v)
        .opt(
            "wada",
            measures.wada.as_ref().map(|w| {
                serde_json::json!({
                    "basins": w.basins,
                    "boundary_cells": w.boundary_cells,
                    "w_by_q": w.w.iter().map(|ws| ws.iter().map(|&x| num(x)).collect::<Vec<_>>()).collect::<Vec<_>>(),
                    "wada": w.wada,
                })
            }),
            "fewer than three basins on the map",
        )
        .opt(
            "refinement",
            map.refinement.map(|r| serde_json::json!(r)),
            "not refined (neither --refine nor --exact)",
        )
        .opt(
            "accuracy",
            map.accuracy.as_ref().map(|s| {
                serde_json::json!({
                    "samples": s.samples,
                    "agree": s.agree,
                    "unsettled": s.unsettled,
                    "sensitive": s.sensitive,
                    "sensitive_fraction": num(s.sensitive_fraction()),
                    "fraction": num(s.fraction),
                    "interval95": [num(s.low), num(s.high)],
                    "mean_periods": num(s.mean_periods),
                    "target": num(TARGET_AGREEMENT),
                })
            }),
            "no accuracy sample (--sample 0)",
        );
    extra = match warning_text(
        map,
        "timing.estimated_refine seconds",
        "timing.estimated_exact seconds",
    ) {
        Some(w) => extra.value("warning", Ok(w.into())),
        None => extra.opt(
            "warning",
            None,
            "none: the sampled agreement is at least 98 % (or there is no sample)",
        ),
    };
    let mut v = extra.build();
    // wall-clock figures only under "timing" (a merged shard run measures its own)
    if let Some((refine, exact)) = estimated_seconds(map) {
        v["timing"]["estimated_refine"] = num(refine);
        v["timing"]["estimated_exact"] = num(exact);
    }
    if let Some(c) = check {
        v["check"] = serde_json::json!({
            "samples": c.samples,
            "away_from_boundary": {"total": c.away_total, "agree": c.away_agree, "fraction": num(c.away_fraction())},
            "on_boundary": {"total": c.boundary_total, "agree": c.boundary_agree, "fraction": num(c.boundary_fraction())},
            "overall_fraction": num(c.overall_fraction()),
            "unsettled": c.unsettled,
            "seconds": num(c.seconds),
        });
    }
    if let Some(b) = bench {
        v["bench"] = serde_json::json!({
            "threads": b.threads,
            "micm_seconds": num(b.micm_seconds),
            "brute_force_seconds": num(b.brute_seconds),
            "ratio": num(b.brute_seconds / b.micm_seconds),
            "brute_force_periods": b.brute_periods,
            "agreement": num(b.agreement),
            "agreement_away_from_boundary": num(b.agreement_away),
            "brute_force_unsettled": b.unsettled,
            "micm_cpu_seconds": b.micm_cpu.map(num),
            "brute_force_cpu_seconds": b.brute_cpu.map(num),
        });
    }
    v
}

fn print_summary(
    stdout: &mut Out,
    map: &BasinMap,
    boxes: &DimensionFit,
    uncertainty: &DimensionFit,
    measures: &Measures,
    check: Option<&CheckReport>,
    bench: Option<&BenchReport>,
) -> Result<()> {
    use std::fmt::Write as _;
    let mut out = String::new();
    macro_rules! say {
        ($($t:tt)*) => {
            let _ = writeln!(out, $($t)*);
        };
    }
    let w = &map.window;
    say!(
        "basins on beta [{:.4}, {:.4}) x v [{:.4}, {:.4}], {} x {} cells",
        w.beta_min,
        w.beta_max,
        w.v_min,
        w.v_max,
        map.grid.n_beta,
        map.grid.n_v
    );
    say!(
        "{} candidate groups merged into {} attractors",
        map.candidates,
        map.attractors.len()
    );
    say!("label  basin     attractor                      section points (beta, v)");
    for (k, a) in map.attractors.iter().enumerate() {
        let pts: Vec<String> = a
            .points
            .iter()
            .take(4)
            .map(|x| format!("({:+.4}, {:+.4})", x[0], x[1]))
            .collect();
        let more = if a.points.len() > 4 {
            format!(" … {} points", a.points.len())
        } else {
            String::new()
        };
        say!(
            "{k:>5}  {:>6.2}%   {:<30} {}{more}",
            100.0 * a.basin_fraction,
            a.name(),
            pts.join(" ")
        );
    }
    say!("sink   {:>6.2}%", 100.0 * map.sink_fraction);
    let nb = map.boundary().iter().filter(|&&b| b).count();
    say!(
        "boundary: {nb} cells ({:.2}%), {} re-settled; box-counting D = {:.3} ± {:.3}, uncertainty D = {:.3} ± {:.3}",
        100.0 * nb as f64 / map.labels.len() as f64,
        map.relabelled,
        boxes.dimension,
        boxes.error,
        uncertainty.dimension,
        uncertainty.error
    );
    let e = &measures.entropy;
    say!(
        "basin entropy ({0}x{0}-cell boxes): S_b = {1:.4} ± {2:.4}, S_bb = {3:.4} ± {4:.4} ({5} of {6} boxes on a boundary){7}",
        e.box_cells,
        e.s_b,
        e.s_b_error,
        e.s_bb,
        e.s_bb_error,
        e.boundary_boxes,
        e.boxes,
        if e.fractal { "; S_bb > ln 2: fractal boundary" } else { "" }
    );
    if let Some(w) = &measures.wada {
        let last = w.w.last().map_or(0.0, |l| l[w.basins - 1]);
        say!(
            "Wada test ({} basins): {:.1}% of the {} boundary cells see every basin within {} cells: {}",
            w.basins,
            100.0 * last,
            w.boundary_cells,
            w.w.len(),
            if w.wada { "Wada basins" } else { "not Wada" }
        );
    }
    if let Some(r) = map.refinement {
        say!(
            "refinement: {} cells resolved by their corner images ({} of {} checked disagree{}), {} subdivided ({} resolved), {} centres integrated directly ({} periods, {} unsettled)",
            r.resolved,
            r.resolved_disagree,
            r.resolved_checked,
            if r.resolved_disagree > 0 { ": none trusted" } else { "" },
            r.subdivided,
            r.resolved_by_subdivision,
            r.direct,
            r.direct_periods,
            r.unsettled
        );
    }
    if let Some(acc) = &map.accuracy {
        say!(
            "accuracy: {}/{} sampled cells agree with direct integration = {:.2}% (95% interval {:.2}–{:.2}%), {} unsettled; {} sampled centres ({:.1}%) change basin when moved by 1e-9 of a cell",
            acc.agree,
            acc.samples,
            100.0 * acc.fraction,
            100.0 * acc.low,
            100.0 * acc.high,
            acc.unsettled,
            acc.sensitive,
            100.0 * acc.sensitive_fraction()
        );
        let fr: Vec<String> = acc
            .basin_fractions
            .iter()
            .enumerate()
            .map(|(k, f)| {
                format!(
                    "{k}: {:.1}% [{:.1}, {:.1}]",
                    100.0 * f.fraction,
                    100.0 * f.low,
                    100.0 * f.high
                )
            })
            .collect();
        say!("sampled basin fractions: {}", fr.join(", "));
    }
    let t = &map.timing;
    say!(
        "time: {:.3} s (node images {:.3}, sorting {:.3}, refinement {:.3}, boundary {:.3}, direct {:.3}, sample {:.3})",
        t.total,
        t.node_images,
        t.sorting,
        t.refinement,
        t.boundary,
        t.direct,
        t.sample
    );
    if let Some(w) = accuracy_warning(map) {
        say!("{w}");
    }
    if let Some(c) = check {
        say!(
            "check vs direct integration of {} random cells ({:.2} s): away from boundaries {}/{} = {:.2}%, on boundary cells {}/{} = {:.2}%, unsettled {}",
            c.samples,
            c.seconds,
            c.away_agree,
            c.away_total,
            100.0 * c.away_fraction(),
            c.boundary_agree,
            c.boundary_total,
            100.0 * c.boundary_fraction(),
            c.unsettled
        );
    }
    if let Some(b) = bench {
        say!(
            "bench ({} threads): MICM {:.3} s, brute force of every cell {:.3} s ({} periods), ratio {:.1}x; agreement {:.2}% ({:.2}% away from boundaries), {} unsettled",
            b.threads,
            b.micm_seconds,
            b.brute_seconds,
            b.brute_periods,
            b.brute_seconds / b.micm_seconds,
            100.0 * b.agreement,
            100.0 * b.agreement_away,
            b.unsettled
        );
        if let (Some(m), Some(f)) = (b.micm_cpu, b.brute_cpu) {
            say!(
                "bench CPU time (all threads): MICM {m:.2} s, brute force {f:.2} s, ratio {:.1}x",
                f / m
            );
        }
    }
    stdout.text(&out)
}

/// The lines under the figure's legend: the grid, the basin entropy and the Wada test.
fn figure_notes(map: &BasinMap, measures: &Measures) -> Vec<String> {
    let e = &measures.entropy;
    let mut lines = vec![
        format!("{} × {} cells", map.grid.n_beta, map.grid.n_v),
        format!("S_b = {:.4} ± {:.4}", e.s_b, e.s_b_error),
        format!(
            "S_bb = {:.4} ± {:.4} ({} ln 2: {})",
            e.s_bb,
            e.s_bb_error,
            if e.fractal { ">" } else { "≤" },
            if e.fractal {
                "fractal"
            } else {
                "not shown fractal"
            }
        ),
    ];
    if let Some(w) = &measures.wada {
        lines.push(format!(
            "Wada ({} basins): {}",
            w.basins,
            if w.wada { "yes" } else { "no" }
        ));
    }
    lines
}

/// The cells as CSV, after the provenance comment when one is given (none with --no-header).
fn write_cells_csv(map: &BasinMap, path: &str, prov: Option<&Provenance>) -> Result<()> {
    let boundary = map.boundary();
    let nb = map.grid.n_beta;
    let mut w = Out::create(path)?;
    if let Some(prov) = prov {
        w.line(prov.csv_line())?;
    }
    w.csv(
        "i,j,beta,v,label,attractor,steps,boundary,confidence",
        (0..map.labels.len()).map(|c| {
            let (i, j) = (c % nb, c / nb);
            let x = map.cell_centre(i, j);
            let l = map.labels[c];
            let label = if l == SINK { -1 } else { l as i64 };
            format!(
                "{i},{j},{},{},{label},{},{},{},{}",
                x[0],
                x[1],
                map.label_name(l),
                map.steps[c],
                u8::from(boundary[c]),
                map.confidence[c]
            )
        }),
    )?;
    w.finish()
}
