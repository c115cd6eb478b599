//! `pendulab atlas DIR`: the figure set of the paper's methods in one command. The atlas is a
//! list of entries ([`entries::ENTRIES`]), each a pendulab command line as a user would type
//! it; each is parsed by the same clap definitions and run by the same `cli::run` as on the
//! command line (the caller hands that in as a [`Runner`]), with its figure paths put inside
//! DIR, its standard output caught for the JSON the index's numbers come from and its standard
//! error (its `wrote` lines and own bars) kept off the terminal. Then `DIR/index.md` lists each
//! figure with its command and numbers, and `DIR/atlas.json` says how each was made.

#[cfg(unix)]
pub mod capture;
pub mod entries;

use std::fs::File;
use std::io::Read;
use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};

use clap::Args;
use serde_json::{json, Value};

use crate::cli::budget;
use crate::cli::output::{print_json, Out};
use crate::error::{fmt_num, Error, Result};
use entries::{Entry, Pick, ENTRIES};

/// How the atlas runs one command line (`pendulab` first): the command line's own parser and
/// dispatch, handed in by `cli::run`.
pub type Runner<'a> = &'a dyn Fn(&[String]) -> Result<()>;

#[derive(Debug, Args)]
pub struct AtlasArgs {
    /// The directory the figures, index.md and atlas.json go into (made when missing; it must
    /// be empty unless --force).
    #[arg(value_name = "DIR", required_unless_present = "list")]
    pub dir: Option<String>,
    /// Write into DIR even when it is not empty (files of the same names are replaced).
    #[arg(long)]
    pub force: bool,
    /// Run only these entries (their names from --list), e.g. --only lyapunov-chaos,basins.
    #[arg(long, value_delimiter = ',', value_name = "NAME,...")]
    pub only: Vec<String>,
    /// List the entries, each with its section and command, and run nothing.
    #[arg(long)]
    pub list: bool,
    /// Print the index as one JSON object (the content of DIR/atlas.json).
    #[arg(long)]
    pub json: bool,
    /// No progress bar and no estimate on standard error.
    #[arg(long)]
    pub quiet: bool,
    /// Also write the index as a Markdown page FILE.md whose image links are relative to its
    /// own directory, e.g. `pendulab atlas docs/gallery --gallery docs/gallery.md`.
    #[arg(long, value_name = "FILE.md")]
    pub gallery: Option<String>,
}

/// One number an entry's output shows.
#[derive(Debug, Clone, PartialEq)]
pub struct Number {
    pub label: String,
    pub value: Value,
}

/// What running one entry gave.
#[derive(Debug, Clone)]
pub struct Outcome {
    pub entry: &'static Entry,
    pub seconds: f64,
    /// `Err` with the one-line reason when the entry failed.
    pub result: std::result::Result<Vec<Number>, String>,
    /// The `"provenance"` object of the entry's JSON, when it has one.
    pub provenance: Option<Value>,
}

/// The command line of `e` as a user types it, `pendulab` first, its figure paths as given.
pub fn command_line(e: &Entry) -> String {
    std::iter::once("pendulab")
        .chain(e.args.iter().copied())
        .map(shell_word)
        .collect::<Vec<_>>()
        .join(" ")
}

/// `w` quoted for a POSIX shell when it needs it.
fn shell_word(w: &str) -> String {
    let plain = !w.is_empty()
        && w.chars()
            .all(|c| c.is_ascii_alphanumeric() || "-_.,:=/+@%".contains(c));
    if plain {
        w.to_string()
    } else {
        format!("'{}'", w.replace('\'', r"'\''"))
    }
}

/// The argument vector that runs `e` with its figures written inside `dir`.
fn argv_in(e: &Entry, dir: &Path) -> Vec<String> {
    std::iter::once("pendulab".to_string())
        .chain(e.args.iter().map(|a| {
            if e.figures.contains(a) {
                dir.join(a).to_string_lossy().into_owned()
            } else {
                a.to_string()
            }
        }))
        .collect()
}

/// The entries `--only` selects (all without it); an unknown name is a usage error.
pub fn select(only: &[String]) -> Result<Vec<&'static Entry>> {
    if only.is_empty() {
        return Ok(ENTRIES.iter().collect());
    }
    only.iter()
        .map(|name| {
            ENTRIES
                .iter()
                .find(|e| e.name == name.trim())
                .ok_or_else(|| {
                    Error::Usage(format!(
                        "--only: no atlas entry '{name}'; `pendulab atlas --list` names them"
                    ))
                })
        })
        .collect()
}

/// Refuse a DIR that is a file, or a non-empty directory without `--force`; make it when
/// missing.
fn prepare_dir(dir: &Path, force: bool) -> Result<()> {
    let shown = dir.display();
    if dir.exists() {
        if !dir.is_dir() {
            return Err(Error::Input(format!("atlas: {shown} is not a directory")));
        }
        let mut items = std::fs::read_dir(dir)
            .map_err(|e| Error::io(format!("cannot read the directory {shown}"), e))?;
        if items.next().is_some() && !force {
            return Err(Error::Input(format!(
                "atlas: {shown} is not empty; name a new or empty directory, or add --force to \
                 write into it"
            )));
        }
        return Ok(());
    }
    std::fs::create_dir_all(dir).map_err(|e| Error::io(format!("cannot create {shown}"), e))
}

/// Refuse a `--gallery` path that is not a `.md` file in an existing directory.
fn check_gallery(path: &str) -> Result<()> {
    if Path::new(path).extension().and_then(|e| e.to_str()) != Some("md") {
        return Err(Error::Input(format!(
            "--gallery {path}: the page is Markdown, give a name ending in .md"
        )));
    }
    crate::cli::output::check_outputs(&[("--gallery", Some(path), crate::cli::output::Format::Csv)])
}

/// The value at JSON pointer `pointer` of `doc`, or the reason it is missing.
fn at<'a>(doc: &'a Value, pointer: &str) -> std::result::Result<&'a Value, String> {
    doc.pointer(pointer)
        .ok_or_else(|| format!("its JSON has no {pointer}"))
}

/// The list at `pointer` of `doc`.
fn list<'a>(doc: &'a Value, pointer: &str) -> std::result::Result<&'a Vec<Value>, String> {
    at(doc, pointer)?
        .as_array()
        .ok_or_else(|| format!("{pointer} of its JSON is not a list"))
}

/// The numbers `picks` take from the JSON document `doc`; a missing one fails the entry.
pub fn pick_numbers(doc: &Value, picks: &[Pick]) -> std::result::Result<Vec<Number>, String> {
    let mut out = Vec::new();
    for p in picks {
        match *p {
            Pick::One(label, pointer) => out.push(Number {
                label: label.into(),
                value: at(doc, pointer)?.clone(),
            }),
            Pick::Each {
                label,
                array,
                name,
                values,
            } => {
                for item in list(doc, array)? {
                    let n = value_text(at(item, name)?);
                    let found = values
                        .iter()
                        .map(|v| at(item, v).cloned())
                        .collect::<std::result::Result<Vec<_>, _>>()?;
                    out.push(Number {
                        label: if label.contains("{}") {
                            label.replace("{}", &n)
                        } else {
                            format!("{label} ({n})")
                        },
                        value: match <[Value; 1]>::try_from(found) {
                            Ok([one]) => one,
                            Err(many) => Value::Array(many),
                        },
                    });
                }
            }
            Pick::Tally { label, array, key } => {
                let mut counts: Vec<(String, usize)> = Vec::new();
                for item in list(doc, array)? {
                    let k = value_text(at(item, key)?);
                    match counts.iter_mut().find(|(c, _)| *c == k) {
                        Some((_, n)) => *n += 1,
                        None => counts.push((k, 1)),
                    }
                }
                let text = counts
                    .iter()
                    .map(|(k, n)| format!("{k} ×{n}"))
                    .collect::<Vec<_>>()
                    .join(", ");
                out.push(Number {
                    label: label.into(),
                    value: text.into(),
                });
            }
        }
    }
    Ok(out)
}

/// A number's value as the index shows it: six significant digits, `null` as a dash.
pub fn value_text(v: &Value) -> String {
    match v {
        Value::Null => "—".into(),
        Value::Bool(b) => if *b { "yes" } else { "no" }.into(),
        Value::Number(n) => n
            .as_i64()
            .map(|i| i.to_string())
            .or_else(|| n.as_f64().map(fmt_num))
            .unwrap_or_else(|| n.to_string()),
        Value::String(s) => s.clone(),
        Value::Array(items) => items.iter().map(value_text).collect::<Vec<_>>().join(", "),
        Value::Object(_) => v.to_string(),
    }
}

/// The last line of `text` that is a JSON object (an entry prints one with `--json`).
fn json_of(text: &str) -> Option<Value> {
    text.lines()
        .rev()
        .find_map(|l| serde_json::from_str::<Value>(l.trim()).ok())
        .filter(Value::is_object)
}

/// A scratch file for one entry's standard output or error.
struct Scratch {
    path: PathBuf,
    file: File,
}

impl Scratch {
    fn new(entry: &str, stream: &str) -> Result<Scratch> {
        let path = std::env::temp_dir().join(format!(
            "pendulab-atlas-{}-{entry}.{stream}",
            std::process::id()
        ));
        let file = File::create(&path)
            .map_err(|e| Error::io(format!("cannot create {}", path.display()), e))?;
        Ok(Scratch { path, file })
    }

    fn text(&self) -> String {
        let mut s = String::new();
        if let Ok(mut f) = File::open(&self.path) {
            let _ = f.read_to_string(&mut s);
        }
        s
    }
}

impl Drop for Scratch {
    fn drop(&mut self) {
        let _ = std::fs::remove_file(&self.path);
    }
}

/// Run `e` through `runner` with its outputs in `dir`, its standard streams caught.
#[cfg(unix)]
fn run_entry(e: &'static Entry, dir: &Path, runner: Runner) -> Result<Outcome> {
    let out = Scratch::new(e.name, "out")?;
    let err = Scratch::new(e.name, "err")?;
    let argv = argv_in(e, dir);
    let start = Instant::now();
    let ran = {
        let _caught = capture::Redirect::begin(&out.file, &err.file)?;
        runner(&argv)
    };
    let seconds = start.elapsed().as_secs_f64();
    let doc = json_of(&out.text());
    let result = ran
        .map_err(|er| er.to_string())
        .and_then(|()| {
            let missing: Vec<&str> = e
                .figures
                .iter()
                .copied()
                .filter(|f| !dir.join(f).is_file())
                .collect();
            if missing.is_empty() {
                Ok(())
            } else {
                Err(format!("it wrote no {}", missing.join(", ")))
            }
        })
        .and_then(|()| match (&doc, e.numbers.is_empty()) {
            (_, true) => Ok(Vec::new()),
            (Some(d), false) => pick_numbers(d, e.numbers),
            (None, false) => Err("it printed no JSON object".into()),
        });
    let provenance = doc.as_ref().and_then(|d| d.get("provenance")).cloned();
    Ok(Outcome {
        entry: e,
        seconds,
        result,
        provenance,
    })
}

#[cfg(not(unix))]
fn run_entry(_e: &'static Entry, _dir: &Path, _runner: Runner) -> Result<Outcome> {
    Err(Error::Input(
        "atlas catches each command's output through the process's file descriptors, which \
         needs a Unix system; run the commands of `pendulab atlas --list` one by one"
            .into(),
    ))
}

/// The overall bar: on the terminal standard error was when the atlas started, weighted by
/// the entries' estimated seconds.
struct Bar {
    bar: Option<indicatif::ProgressBar>,
}

impl Bar {
    fn new(total: f64, quiet: bool) -> Bar {
        #[cfg(unix)]
        let term = (!quiet).then(capture::Terminal::stderr).flatten();
        #[cfg(not(unix))]
        let term: Option<()> = None;
        let bar = term.map(|t| {
            let target = indicatif::ProgressDrawTarget::term_like(Box::new(t));
            let bar = indicatif::ProgressBar::with_draw_target(
                Some((total * 1000.0).ceil().max(1.0) as u64),
                target,
            );
            if let Ok(style) = indicatif::ProgressStyle::with_template(
                "atlas {bar:40.cyan/blue} {percent:>3}% {elapsed} (eta {eta}) {msg}",
            ) {
                bar.set_style(style);
            }
            bar.enable_steady_tick(Duration::from_millis(250));
            bar
        });
        Bar { bar }
    }

    fn start(&self, k: usize, n: usize, name: &str) {
        if let Some(b) = &self.bar {
            b.set_message(format!("{}/{n} {name}", k + 1));
        }
    }

    fn done(&self, cost: f64) {
        if let Some(b) = &self.bar {
            b.inc((cost * 1000.0).round() as u64);
        }
    }
}

impl Drop for Bar {
    fn drop(&mut self) {
        if let Some(b) = &self.bar {
            b.finish_and_clear();
        }
    }
}

/// The atlas's own command line, as the index names it.
fn atlas_line(a: &AtlasArgs) -> String {
    let mut words = vec!["pendulab".to_string(), "atlas".into()];
    words.extend(a.dir.iter().map(|d| shell_word(d)));
    if !a.only.is_empty() {
        words.push("--only".into());
        words.push(shell_word(&a.only.join(",")));
    }
    if let Some(g) = &a.gallery {
        words.push("--gallery".into());
        words.push(shell_word(g));
    }
    words.join(" ")
}

/// The index as JSON (DIR/atlas.json, `--json`).
fn index_json(a: &AtlasArgs, outcomes: &[Outcome], seconds: f64) -> Value {
    let entries: Vec<Value> = outcomes
        .iter()
        .map(|o| {
            let mut v = json!({
                "name": o.entry.name,
                "section": o.entry.section,
                "title": o.entry.title,
                "command": command_line(o.entry),
                "figures": o.entry.figures,
                "seconds": o.seconds,
            });
            match &o.result {
                Ok(numbers) => {
                    v["status"] = "ok".into();
                    v["numbers"] = numbers
                        .iter()
                        .map(|n| json!({"label": n.label, "value": n.value}))
                        .collect();
                }
                Err(reason) => {
                    v["status"] = "failed".into();
                    v["error"] = reason.clone().into();
                }
            }
            if let Some(p) = &o.provenance {
                v["provenance"] = p.clone();
            }
            v
        })
        .collect();
    json!({
        "pendulab": env!("CARGO_PKG_VERSION"),
        "command": atlas_line(a),
        "threads": rayon::current_num_threads(),
        "seconds": seconds,
        "failed": outcomes.iter().filter(|o| o.result.is_err()).count(),
        "entries": entries,
    })
}

/// The index as Markdown, image links prefixed by `link` (empty inside DIR).
fn index_markdown(a: &AtlasArgs, outcomes: &[Outcome], seconds: f64, link: &str) -> String {
    let failed = outcomes.iter().filter(|o| o.result.is_err()).count();
    let dir = a.dir.as_deref().unwrap_or(".");
    let mut md = String::new();
    md.push_str("# pendulab atlas\n\n");
    md.push_str(&format!(
        "Made by `{}` (pendulab {}, {} threads) in {:.0} s: {} commands, {} failed. Each \
         command below, run inside `{dir}`, makes its figure alone; every number is read from \
         that command's own JSON output (`--json`), none is typed in.\n",
        atlas_line(a),
        env!("CARGO_PKG_VERSION"),
        rayon::current_num_threads(),
        seconds,
        outcomes.len(),
        failed,
    ));
    let mut section = "";
    for o in outcomes {
        let e = o.entry;
        if e.section != section {
            section = e.section;
            md.push_str(&format!("\n## {section}\n"));
        }
        md.push_str(&format!("\n### {}: {}\n\n", e.name, e.title));
        for f in e.figures {
            md.push_str(&format!("![{}]({link}{f})\n\n", e.title));
        }
        md.push_str(&format!("```sh\n{}\n```\n\n", command_line(e)));
        match &o.result {
            Ok(numbers) if numbers.is_empty() => {}
            Ok(numbers) => {
                md.push_str("| number | value |\n|---|---|\n");
                for n in numbers {
                    let cell = |t: &str| t.replace('|', "\\|");
                    md.push_str(&format!(
                        "| {} | {} |\n",
                        cell(&n.label),
                        cell(&value_text(&n.value))
                    ));
                }
                md.push('\n');
            }
            Err(reason) => md.push_str(&format!("**Failed**: {reason}\n\n")),
        }
        md.push_str(&format!("{:.1} s\n", o.seconds));
    }
    md
}

/// The prefix that leads from the directory of `page` to `dir`: relative when `dir` lies
/// below it, else `dir` itself.
fn link_prefix(page: &Path, dir: &Path) -> String {
    let base = page
        .parent()
        .filter(|p| !p.as_os_str().is_empty())
        .unwrap_or(Path::new("."));
    let (Ok(base), Ok(target)) = (base.canonicalize(), dir.canonicalize()) else {
        return format!("{}/", dir.display());
    };
    match target.strip_prefix(&base) {
        Ok(rel) if rel.as_os_str().is_empty() => String::new(),
        Ok(rel) => format!("{}/", rel.display()),
        Err(_) => format!("{}/", target.display()),
    }
}

fn write_text(path: &Path, text: &str) -> Result<()> {
    let mut w = Out::create(&path.to_string_lossy())?;
    w.text(text)?;
    w.finish()
}

/// `pendulab atlas --list`.
fn print_list(a: &AtlasArgs, chosen: &[&'static Entry]) -> Result<()> {
    if a.json {
        let v: Vec<Value> = chosen
            .iter()
            .map(|e| {
                json!({"name": e.name, "section": e.section, "title": e.title,
                       "command": command_line(e), "figures": e.figures})
            })
            .collect();
        return print_json(&json!({ "entries": v }));
    }
    let width = chosen.iter().map(|e| e.name.len()).max().unwrap_or(0);
    let mut out = Out::stdout();
    for e in chosen {
        out.line(format!("{:width$}  {}", e.name, command_line(e)))?;
    }
    out.finish()
}

/// `pendulab atlas DIR`.
pub fn run(a: &AtlasArgs, runner: Runner) -> Result<()> {
    let chosen = select(&a.only)?;
    if a.list {
        return print_list(a, &chosen);
    }
    let dir_text = a
        .dir
        .as_deref()
        .ok_or_else(|| Error::Usage("atlas: give the directory DIR to write into".into()))?;
    let dir = Path::new(dir_text);
    if let Some(g) = &a.gallery {
        check_gallery(g)?;
    }
    let costs: Vec<f64> = chosen.iter().map(|e| e.seconds).collect();
    let cause = if a.only.is_empty() {
        "the whole atlas".to_string()
    } else {
        format!("--only {}", a.only.join(","))
    };
    let estimate = budget::check_atlas(&cause, &costs)?;
    prepare_dir(dir, a.force)?;
    if !a.quiet {
        eprintln!(
            "atlas: {} commands into {}, about {} on {} threads",
            chosen.len(),
            dir.display(),
            budget::duration_text(estimate),
            rayon::current_num_threads()
        );
    }
    let bar = Bar::new(costs.iter().sum(), a.quiet);
    let start = Instant::now();
    let mut outcomes = Vec::with_capacity(chosen.len());
    for (k, e) in chosen.iter().enumerate() {
        bar.start(k, chosen.len(), e.name);
        outcomes.push(run_entry(e, dir, runner)?);
        bar.done(e.seconds);
    }
    drop(bar);
    let seconds = start.elapsed().as_secs_f64();
    let doc = index_json(a, &outcomes, seconds);
    write_text(
        &dir.join("index.md"),
        &index_markdown(a, &outcomes, seconds, ""),
    )?;
    let text = serde_json::to_string_pretty(&doc)
        .map_err(|e| Error::json("cannot encode atlas.json", e))?;
    write_text(&dir.join("atlas.json"), &(text + "\n"))?;
    if let Some(g) = &a.gallery {
        let page = Path::new(g);
        let md = index_markdown(a, &outcomes, seconds, &link_prefix(page, dir));
        write_text(page, &md)?;
    }
    if a.json {
        print_json(&doc)?;
    } else {
        let mut out = Out::stdout();
        for o in &outcomes {
            let status = match &o.result {
                Ok(_) => "ok".to_string(),
                Err(r) => format!("FAILED: {r}"),
            };
            out.line(format!("{:24} {:6.1} s  {status}", o.entry.name, o.seconds))?;
        }
        out.line(format!(
            "{} commands in {:.0} s; index {}",
            outcomes.len(),
            seconds,
            dir.join("index.md").display()
        ))?;
        out.finish()?;
    }
    let failed: Vec<&str> = outcomes
        .iter()
        .filter(|o| o.result.is_err())
        .map(|o| o.entry.name)
        .collect();
    if failed.is_empty() {
        Ok(())
    } else {
        Err(Error::Input(format!(
            "atlas: {} of {} entries failed ({}); their reasons are in {}",
            failed.len(),
            outcomes.len(),
            failed.join(", "),
            dir.join("index.md").display()
        )))
    }
}
