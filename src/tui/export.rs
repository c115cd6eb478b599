//! The dashboard's export (`E`): the panes on screen as figures (PNG, or SVG by the
//! configuration), their data as CSV and the parameters as a preset, in one new folder
//! `pendulab-<preset>-<YYYYMMDD-HHMMSS>` (UTC) under the export directory.
//!
//! [`Export::of_dashboard`], [`Export::of_basins`] and [`Export::of_bifurcation`] copy what the
//! view shows (so the integrator runs on while the files are written); [`Export::write`]
//! writes them, in a background job (`JobKind::Export`). The figures are the command line's
//! (`plot::figures`, `plot::BifurcationFigure`), saved through `plot::style::save` with the
//! provenance in their metadata; each CSV starts with the same `# pendulab VERSION command=…
//! preset=… gamma=…` comment and has the same columns as the command that writes that table
//! (`simulate`, `poincare`, `spectrum`, `bifurcation`, `basins`; the running exponents have no
//! command of their own: `periods,lambda1,lambda2,sum`).

use std::fmt::Write as _;
use std::path::{Path, PathBuf};
use std::sync::Arc;
use std::time::{SystemTime, UNIX_EPOCH};

use crate::analysis::bifurcation::{Column, Diagram, Direction, Seeding};
use crate::analysis::Observable;
use crate::basins::{BasinMap, SINK};
use crate::error::{Error, Result};
use crate::plot::basins::BasinsFigure;
use crate::plot::figures::{LyapunovFigure, PhasePortrait, SectionFigure, SpectrumFigure};
use crate::plot::style::{save, Meta};
use crate::plot::BifurcationFigure;
use crate::preset::Preset;
use crate::registry::{self, Kind, ParamId, RunParam};
use crate::tui::bifurcation::ViewColumn;
use crate::tui::traces::LyapunovSeries;

/// The pixel size of every exported figure (the command line's figure size).
pub const FIGURE_SIZE: (u32, u32) = (1000, 700);

/// The image format of the figures.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, serde::Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum ImageFormat {
    #[default]
    Png,
    Svg,
}

impl ImageFormat {
    pub fn extension(self) -> &'static str {
        match self {
            ImageFormat::Png => "png",
            ImageFormat::Svg => "svg",
        }
    }
}

/// One trajectory of the phase portrait and the section.
#[derive(Debug, Clone, PartialEq)]
pub struct TrajectoryData {
    /// `""` for the single trajectory, `-1`, `-2`, … for those of the many-trajectories mode
    /// (the suffix of their file names).
    pub suffix: String,
    /// What the figure titles call it (`trajectory 1`), empty for the single one.
    pub name: String,
    /// (τ, β wrapped, v), oldest first.
    pub samples: Vec<[f64; 3]>,
    /// (k, τ, β wrapped, v): k counts the section periods since the accumulation restarted.
    pub section: Vec<(u64, [f64; 3])>,
}

impl TrajectoryData {
    /// The trajectory of the `phase` samples (β wrapped, v) at times `tau`, and the newest
    /// `section` points of the `count` taken in since the accumulation restarted, the newest
    /// at `tau_now`, one section period `ts` apart (the integrator hands each period's section
    /// point over at the period's end, with τ at that end).
    pub fn new<'a>(
        (suffix, name): (String, String),
        phase: impl Iterator<Item = &'a (f64, f64)>,
        tau: impl Iterator<Item = &'a f64>,
        section: impl Iterator<Item = &'a (f64, f64)>,
        count: u64,
        tau_now: f64,
        ts: f64,
    ) -> Self {
        let samples = phase.zip(tau).map(|(&(b, v), &t)| [t, b, v]).collect();
        let points: Vec<(f64, f64)> = section.copied().collect();
        let n = points.len() as u64;
        let first = count.saturating_sub(n);
        let section = points
            .iter()
            .enumerate()
            .map(|(i, &(b, v))| {
                let back = (n - 1 - i as u64) as f64;
                (first + i as u64, [tau_now - back * ts, b, v])
            })
            .collect();
        TrajectoryData {
            suffix,
            name,
            samples,
            section,
        }
    }
}

/// The spectrum pane's data.
#[derive(Debug, Clone, PartialEq)]
pub struct SpectrumData {
    pub observable: Observable,
    pub freq_over_eta: Vec<f64>,
    pub power_db: Vec<f64>,
}

/// The exponent pane's data.
#[derive(Debug, Clone)]
pub struct ExponentData {
    pub series: LyapunovSeries,
    /// The error bars of the current estimate, when the run is long enough.
    pub error: Option<[f64; 2]>,
    /// The line λ1 + λ2 follows (−c, or −c + ⟨∂u/∂v⟩ under control).
    pub expected_sum: f64,
}

/// What is exported: the dashboard's panes, the basin map or the bifurcation diagram.
#[derive(Debug, Clone)]
pub enum ExportView {
    Dashboard {
        trajectories: Vec<TrajectoryData>,
        spectrum: Option<SpectrumData>,
        exponents: Option<ExponentData>,
    },
    Basins(Arc<BasinMap>),
    Bifurcation {
        param: &'static str,
        observable: Observable,
        columns: Vec<ViewColumn>,
    },
}

/// An export: what is written, the preset it was made with and where it goes.
#[derive(Debug, Clone)]
pub struct Export {
    /// The current parameters as a preset (what `s` saves).
    pub preset: Preset,
    /// The preset as it was loaded (the provenance's `changed` compares with it).
    pub base: Preset,
    pub view: ExportView,
    pub format: ImageFormat,
    /// The folder to create (it must not exist yet).
    pub folder: PathBuf,
}

/// The files an export wrote.
#[derive(Debug, Clone, PartialEq)]
pub struct Written {
    pub folder: PathBuf,
    pub files: Vec<PathBuf>,
}

/// Days since 1970-01-01 as (year, month, day) of the proleptic Gregorian calendar (Howard
/// Hinnant's `civil_from_days`).
fn civil_from_days(z: i64) -> (i64, u32, u32) {
    let z = z + 719_468;
    let era = z.div_euclid(146_097);
    let doe = z.rem_euclid(146_097);
    let yoe = (doe - doe / 1460 + doe / 36_524 - doe / 146_096) / 365;
    let doy = doe - (365 * yoe + yoe / 4 - yoe / 100);
    let mp = (5 * doy + 2) / 153;
    let d = (doy - (153 * mp + 2) / 5 + 1) as u32;
    let m = if mp < 10 { mp + 3 } else { mp - 9 } as u32;
    (yoe + era * 400 + i64::from(m <= 2), m, d)
}

/// `YYYYMMDD-HHMMSS` of `t` in UTC.
pub fn timestamp(t: SystemTime) -> String {
    let s = t.duration_since(UNIX_EPOCH).map_or(0, |d| d.as_secs()) as i64;
    let (y, m, d) = civil_from_days(s.div_euclid(86_400));
    let r = s.rem_euclid(86_400);
    format!(
        "{y:04}{m:02}{d:02}-{:02}{:02}{:02}",
        r / 3600,
        r / 60 % 60,
        r % 60
    )
}

/// A preset name as a file-name part (letters, digits, `-` and `_`; others become `_`).
pub fn file_stem(name: &str) -> String {
    name.chars()
        .map(|c| {
            if c.is_ascii_alphanumeric() || c == '-' || c == '_' {
                c
            } else {
                '_'
            }
        })
        .collect()
}

/// The folder `<dir>/pendulab-<preset>-<YYYYMMDD-HHMMSS>` for an export at `t`, with `-2`,
/// `-3`, … when that name is taken (two exports within a second).
pub fn folder_for(dir: &Path, preset: &str, t: SystemTime) -> PathBuf {
    let base = format!("pendulab-{}-{}", file_stem(preset), timestamp(t));
    let mut path = dir.join(&base);
    let mut k = 2;
    while path.exists() {
        path = dir.join(format!("{base}-{k}"));
        k += 1;
    }
    path
}

/// A CSV number: shortest round-trip form, in scientific notation when very small or large
/// (the command line's format).
fn num(x: f64) -> String {
    let a = x.abs();
    if a != 0.0 && !(1e-4..1e15).contains(&a) {
        format!("{x:e}")
    } else {
        format!("{x}")
    }
}

/// A number as JSON (null when not finite).
fn json_num(x: f64) -> serde_json::Value {
    if x.is_finite() {
        serde_json::json!(x)
    } else {
        serde_json::Value::Null
    }
}

/// The settings of `p` as (key, text, JSON) in the command line's order: the model
/// parameters, the run settings and the integrator, the `[control]` table.
fn settings(p: &Preset) -> [Vec<(String, String, serde_json::Value)>; 3] {
    let model = registry::MODEL
        .iter()
        .map(|e| {
            let x = p.value(e.id).unwrap_or(f64::NAN);
            (e.name.to_string(), num(x), json_num(x))
        })
        .collect();
    let mut run: Vec<_> = registry::RUN
        .iter()
        .map(|e| match e.id {
            ParamId::Run(RunParam::Section) => {
                let word = serde_json::to_value(p.run.section)
                    .ok()
                    .and_then(|v| v.as_str().map(str::to_string))
                    .unwrap_or_default();
                (e.name.to_string(), word.clone(), word.into())
            }
            id => {
                let x = p.value(id).unwrap_or(f64::NAN);
                let json = if e.kind == Kind::Count {
                    serde_json::json!(x as u64)
                } else {
                    json_num(x)
                };
                (e.name.to_string(), num(x), json)
            }
        })
        .collect();
    run.push(("integrator".into(), "rk4".into(), "rk4".into()));
    let control = p
        .control
        .entries()
        .into_iter()
        .map(|(k, v)| {
            let json = match v.parse::<f64>() {
                Ok(x) if x.is_finite() => serde_json::json!(x),
                _ => serde_json::Value::String(v.clone()),
            };
            (k.to_string(), v, json)
        })
        .collect();
    [model, run, control]
}

/// The command the provenance names.
const COMMAND: &str = "tui export";

/// The first line of every exported CSV: `# pendulab VERSION command="tui export"
/// preset=NAME gamma=… … integrator=rk4 control.scheme=…` (the command line's form).
pub fn csv_comment(p: &Preset) -> String {
    let quote = |t: &str| {
        if t.is_empty() || t.contains([' ', '=', '"', '\t']) {
            format!("{t:?}")
        } else {
            t.to_string()
        }
    };
    let [model, run, control] = settings(p);
    let mut line = format!(
        "# pendulab {} command={} preset={}",
        env!("CARGO_PKG_VERSION"),
        quote(COMMAND),
        quote(&p.name)
    );
    for (k, t, _) in model.iter().chain(&run) {
        let _ = write!(line, " {k}={}", quote(t));
    }
    for (k, t, _) in &control {
        let _ = write!(line, " control.{k}={}", quote(t));
    }
    line
}

/// The provenance object the figures carry in their metadata (the command line's
/// `"provenance"`: version, command, preset, parameters, run, control, what changed from
/// `base`).
pub fn provenance(p: &Preset, base: &Preset) -> serde_json::Value {
    let object = |list: &[(String, String, serde_json::Value)]| {
        serde_json::Value::Object(
            list.iter()
                .map(|(k, _, j)| (k.clone(), j.clone()))
                .collect(),
        )
    };
    let now = settings(p);
    let was = settings(base);
    let mut changed = Vec::new();
    for (prefix, (n, b)) in ["", "", "control."].iter().zip(now.iter().zip(&was)) {
        for (k, t, _) in n {
            if k == "integrator" {
                continue;
            }
            let before = b.iter().find(|(bk, _, _)| bk == k);
            if before.is_some_and(|(_, bt, _)| bt == t) {
                continue;
            }
            changed.push(serde_json::json!({
                "key": format!("{prefix}{k}"),
                "value": t,
                "preset": before.map_or("(none)".to_string(), |(_, bt, _)| bt.clone()),
            }));
        }
    }
    serde_json::json!({
        "pendulab": env!("CARGO_PKG_VERSION"),
        "command": COMMAND,
        "preset": p.name,
        "parameters": object(&now[0]),
        "run": object(&now[1]),
        "control": object(&now[2]),
        "changed": changed,
    })
}

/// Write `header`, its comment line first, and `rows` to `path`.
fn write_csv(
    path: &Path,
    comment: &str,
    header: &str,
    rows: impl Iterator<Item = String>,
) -> Result<()> {
    let mut text = String::with_capacity(1 << 16);
    text.push_str(comment);
    text.push('\n');
    text.push_str(header);
    text.push('\n');
    for r in rows {
        text.push_str(&r);
        text.push('\n');
    }
    std::fs::write(path, text).map_err(|e| Error::io(format!("cannot write {}", path.display()), e))
}

/// The running exponents held between the kept points: one (λ1, λ2) per averaged period, as
/// `LyapunovFigure` takes them (the pane keeps every `stride`-th period of a long run).
fn running_per_period(s: &LyapunovSeries) -> Vec<[f64; 2]> {
    let mut out: Vec<[f64; 2]> = Vec::new();
    for (&(k, l1), &(_, l2)) in s.lambda1.iter().zip(&s.lambda2) {
        let k = k.max(1.0) as usize;
        let fill = out.last().copied().unwrap_or([l1, l2]);
        while out.len() + 1 < k {
            out.push(fill);
        }
        out.push([l1, l2]);
    }
    out
}

impl Export {
    /// Write every file into a new [`Export::folder`]; the first failure is the error.
    pub fn write(&self) -> Result<Written> {
        std::fs::create_dir(&self.folder).map_err(|e| {
            Error::io(
                format!("cannot create the folder {}", self.folder.display()),
                e,
            )
        })?;
        let mut files = Vec::new();
        let comment = csv_comment(&self.preset);
        let meta = Meta::of(&provenance(&self.preset, &self.base));
        let ext = self.format.extension();
        let name = &self.preset.name;
        let dir = &self.folder;
        let mut figure = |file: String, f: &dyn Fn(&Path) -> Result<()>| -> Result<()> {
            let path = dir.join(file);
            f(&path)?;
            files.push(path);
            Ok(())
        };
        match &self.view {
            ExportView::Dashboard {
                trajectories,
                spectrum,
                exponents,
            } => {
                for t in trajectories {
                    let of = if t.name.is_empty() {
                        String::new()
                    } else {
                        format!(", {}", t.name)
                    };
                    let portrait = PhasePortrait {
                        title: format!("Phase portrait, preset {name}{of}"),
                        points: t.samples.iter().map(|s| (s[1], s[2])).collect(),
                    };
                    figure(format!("phase{}.{ext}", t.suffix), &|p| {
                        save(&portrait, p, FIGURE_SIZE, &meta)
                    })?;
                    figure(format!("phase{}.csv", t.suffix), &|p| {
                        write_csv(
                            p,
                            &comment,
                            "tau,beta,v",
                            t.samples
                                .iter()
                                .map(|s| format!("{},{},{}", num(s[0]), num(s[1]), num(s[2]))),
                        )
                    })?;
                    let section = SectionFigure {
                        title: format!("Poincaré section, preset {name}{of}"),
                        points: t.section.iter().map(|(_, x)| (x[1], x[2])).collect(),
                        unwrapped: false,
                        period: None,
                    };
                    figure(format!("section{}.{ext}", t.suffix), &|p| {
                        save(&section, p, FIGURE_SIZE, &meta)
                    })?;
                    figure(format!("section{}.csv", t.suffix), &|p| {
                        write_csv(
                            p,
                            &comment,
                            "k,tau,beta,v",
                            t.section.iter().map(|(k, x)| {
                                format!("{k},{},{},{}", num(x[0]), num(x[1]), num(x[2]))
                            }),
                        )
                    })?;
                }
                if let Some(s) = spectrum {
                    let signal = s.observable.symbol();
                    let fig = SpectrumFigure {
                        title: format!("Power spectrum of {signal}, preset {name}"),
                        signal: signal.into(),
                        freq_over_eta: s.freq_over_eta.clone(),
                        power_db: s.power_db.clone(),
                    };
                    figure(format!("spectrum.{ext}"), &|p| {
                        save(&fig, p, FIGURE_SIZE, &meta)
                    })?;
                    figure("spectrum.csv".into(), &|p| {
                        write_csv(
                            p,
                            &comment,
                            "frequency_over_eta,power_db",
                            s.freq_over_eta
                                .iter()
                                .zip(&s.power_db)
                                .map(|(f, d)| format!("{},{}", num(*f), num(*d))),
                        )
                    })?;
                }
                if let Some(e) = exponents {
                    let running = running_per_period(&e.series);
                    if running.len() >= 2 {
                        let fig = LyapunovFigure {
                            title: format!("Running Lyapunov exponents, preset {name}"),
                            running,
                            two_trajectory: None,
                            error: e.error,
                            expected_sum: e.expected_sum,
                        };
                        figure(format!("exponents.{ext}"), &|p| {
                            save(&fig, p, FIGURE_SIZE, &meta)
                        })?;
                    }
                    figure("exponents.csv".into(), &|p| {
                        let l2 = |k: f64, v: &[(f64, f64)]| {
                            v.iter()
                                .find(|(x, _)| *x == k)
                                .map_or(String::new(), |(_, y)| num(*y))
                        };
                        write_csv(
                            p,
                            &comment,
                            "periods,lambda1,lambda2,sum",
                            e.series.lambda1.iter().map(|&(k, l1)| {
                                format!(
                                    "{},{},{},{}",
                                    k as u64,
                                    num(l1),
                                    l2(k, &e.series.lambda2),
                                    l2(k, &e.series.sum)
                                )
                            }),
                        )
                    })?;
                }
            }
            ExportView::Basins(map) => {
                let (nb, nv) = (map.grid.n_beta, map.grid.n_v);
                let fig = BasinsFigure {
                    map,
                    title: format!("Basins of attraction, preset {name} ({nb} × {nv} cells)"),
                    notes: vec![format!("{nb} × {nv} cells")],
                };
                figure(format!("basins.{ext}"), &|p| {
                    save(&fig, p, FIGURE_SIZE, &meta)
                })?;
                figure("basins.csv".into(), &|p| {
                    write_csv(
                        p,
                        &comment,
                        "i,j,beta,v,label,attractor,steps,boundary,confidence",
                        basin_rows(map).into_iter(),
                    )
                })?;
            }
            ExportView::Bifurcation {
                param,
                observable,
                columns,
            } => {
                let diagram = diagram_of(param, columns);
                let fig = BifurcationFigure {
                    diagram: &diagram,
                    observable: *observable,
                };
                figure(format!("bifurcation.{ext}"), &|p| {
                    save(&fig, p, FIGURE_SIZE, &meta)
                })?;
                figure("bifurcation.csv".into(), &|p| {
                    write_csv(
                        p,
                        &comment,
                        &format!("{param},beta,v"),
                        columns.iter().flat_map(|c| {
                            c.beta
                                .iter()
                                .zip(&c.v)
                                .map(|(b, v)| format!("{},{b},{v}", c.value))
                        }),
                    )
                })?;
            }
        }
        let preset_path = dir.join(format!("{}.toml", file_stem(name)));
        std::fs::write(&preset_path, self.preset.to_toml())
            .map_err(|e| Error::io(format!("cannot write {}", preset_path.display()), e))?;
        files.push(preset_path);
        Ok(Written {
            folder: self.folder.clone(),
            files,
        })
    }
}

/// The diagram the bifurcation view shows, as `BifurcationFigure` draws it (the finished
/// columns, β already wrapped).
fn diagram_of(param: &'static str, columns: &[ViewColumn]) -> Diagram {
    Diagram {
        param,
        seeding: Seeding::Fresh,
        columns: columns
            .iter()
            .enumerate()
            .map(|(index, c)| Column {
                index,
                value: c.value,
                direction: Direction::Up,
                points: c.beta.iter().zip(&c.v).map(|(&b, &v)| [b, v]).collect(),
                lambda1: None,
                attractor: c.attractor.clone(),
                diverged: c.diverged.clone(),
            })
            .collect(),
        complete: true,
    }
}

/// The basin map's cells as the rows of `basins --csv`.
fn basin_rows(map: &BasinMap) -> Vec<String> {
    let boundary = map.boundary();
    let nb = map.grid.n_beta;
    (0..map.labels.len())
        .map(|c| {
            let (i, j) = (c % nb, c / nb);
            let x = map.cell_centre(i, j);
            let l = map.labels[c];
            let label = if l == SINK { -1 } else { i64::from(l) };
            format!(
                "{i},{j},{},{},{label},{},{},{},{}",
                x[0],
                x[1],
                map.label_name(l),
                map.steps[c],
                u8::from(boundary[c]),
                map.confidence[c]
            )
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn timestamps_are_utc_calendar_dates() {
        // 2000-02-29 12:34:56 UTC (a leap day) is 951827696 s after the epoch
        let t = UNIX_EPOCH + std::time::Duration::from_secs(951_827_696);
        assert_eq!(timestamp(t), "20000229-123456");
        assert_eq!(timestamp(UNIX_EPOCH), "19700101-000000");
    }
}
