//! Where results go. Every byte the command-line front end writes goes through [`Out`]: standard
//! output or a file (`--out`, `--csv`), buffered, each write returning a `Result` that names what
//! was being written ("cannot write to standard output: No space left on device"). A reader
//! that goes away (`| head`) ends the process quietly (SIGPIPE, see `main.rs`); where SIGPIPE
//! is not delivered, the rest of the output is dropped without an error.
//!
//! [`check_outputs`] checks every output path of a command line before the work starts: the
//! extension a format needs, an existing, writable directory.

use std::fs::{File, OpenOptions};
use std::io::{BufWriter, ErrorKind, Write};
use std::path::Path;

use crate::analysis::Attractor;
use crate::error::{fmt_num, Error, Result};

/// A buffered writer to standard output or to a file; [`Out::finish`] flushes it and must end
/// every use (a write error found by the final flush is reported there).
pub struct Out {
    w: BufWriter<Box<dyn Write>>,
    /// "cannot write to standard output" or "cannot write PATH".
    context: String,
    /// The file written, reported on stderr by `finish` ("wrote PATH").
    path: Option<String>,
    /// Standard output's reader has gone away: the rest is dropped.
    closed: bool,
}

impl Out {
    /// Standard output.
    pub fn stdout() -> Out {
        Out {
            w: BufWriter::new(Box::new(std::io::stdout().lock())),
            context: "cannot write to standard output".into(),
            path: None,
            closed: false,
        }
    }

    /// The file `path`, created (or truncated).
    pub fn create(path: &str) -> Result<Out> {
        let file = File::create(path).map_err(|e| Error::io(format!("cannot create {path}"), e))?;
        Ok(Out {
            w: BufWriter::new(Box::new(file)),
            context: format!("cannot write {path}"),
            path: Some(path.to_string()),
            closed: false,
        })
    }

    /// The file `path` if given, otherwise standard output.
    pub fn to(path: Option<&str>) -> Result<Out> {
        path.map_or_else(|| Ok(Out::stdout()), Out::create)
    }

    /// Map an I/O result to this writer's error; a broken pipe on standard output closes it.
    fn check(&mut self, r: std::io::Result<()>) -> Result<()> {
        match r {
            Err(e) if e.kind() == ErrorKind::BrokenPipe && self.path.is_none() => {
                self.closed = true;
                Ok(())
            }
            Err(e) => Err(Error::io(self.context.clone(), e)),
            Ok(()) => Ok(()),
        }
    }

    /// One line of text (a newline is added).
    pub fn line(&mut self, text: impl std::fmt::Display) -> Result<()> {
        if self.closed {
            return Ok(());
        }
        let r = writeln!(self.w, "{text}");
        self.check(r)
    }

    /// Text as it is (no newline added).
    pub fn text(&mut self, text: impl std::fmt::Display) -> Result<()> {
        if self.closed {
            return Ok(());
        }
        let r = write!(self.w, "{text}");
        self.check(r)
    }

    /// One JSON value on one line.
    pub fn json(&mut self, v: &serde_json::Value) -> Result<()> {
        let text = serde_json::to_string(v).map_err(|e| Error::json("cannot encode JSON", e))?;
        self.line(text)
    }

    /// A CSV table: the header line, then each row (already formatted) on its own line.
    pub fn csv(&mut self, header: &str, rows: impl Iterator<Item = String>) -> Result<()> {
        self.line(header)?;
        for r in rows {
            self.line(r)?;
        }
        Ok(())
    }

    /// Flush what is buffered; for a file, say on stderr that it was written.
    pub fn finish(mut self) -> Result<()> {
        if !self.closed {
            let r = self.w.flush();
            self.check(r)?;
        }
        if let Some(path) = &self.path {
            eprintln!("wrote {path}");
        }
        Ok(())
    }
}

/// Write CSV `header` and `rows` (already formatted lines) to the file `out` or stdout.
pub fn write_csv(
    out: Option<&str>,
    header: &str,
    rows: impl Iterator<Item = String>,
) -> Result<()> {
    let mut w = Out::to(out)?;
    w.csv(header, rows)?;
    w.finish()
}

/// Print one JSON value on stdout.
pub fn print_json(v: &serde_json::Value) -> Result<()> {
    let mut w = Out::stdout();
    w.json(v)?;
    w.finish()
}

/// The columns of a table result: (name, unit) each. The CSV header, the JSON records' keys
/// and the JSON `"units"` object all come from the one list, so they cannot differ
/// (docs/output.md).
#[derive(Debug, Clone, Copy)]
pub struct Columns<'a>(pub &'a [(&'a str, &'a str)]);

impl Columns<'_> {
    /// The CSV header line: the names joined by commas.
    pub fn header(&self) -> String {
        self.0.iter().map(|(n, _)| *n).collect::<Vec<_>>().join(",")
    }

    /// The `"units"` object: each column's unit.
    pub fn units(&self) -> serde_json::Value {
        serde_json::Value::Object(
            self.0
                .iter()
                .map(|(n, u)| (n.to_string(), serde_json::Value::from(*u)))
                .collect(),
        )
    }

    /// One JSON record: the columns' names with `values` in order.
    pub fn record(&self, values: impl IntoIterator<Item = serde_json::Value>) -> serde_json::Value {
        serde_json::Value::Object(
            self.0
                .iter()
                .map(|(n, _)| n.to_string())
                .zip(values)
                .collect(),
        )
    }

    /// The JSON document of a table result: `"provenance"` (the run's provenance object,
    /// `cli::provenance::Provenance::json`), `"units"`, the `fields` of the result as a whole
    /// (an object), then `"rows"`.
    pub fn document(
        &self,
        provenance: serde_json::Value,
        fields: serde_json::Value,
        rows: Vec<serde_json::Value>,
    ) -> serde_json::Value {
        let mut doc = serde_json::Map::new();
        doc.insert("provenance".into(), provenance);
        doc.insert("units".into(), self.units());
        if let serde_json::Value::Object(m) = fields {
            doc.extend(m);
        }
        doc.insert("rows".into(), serde_json::Value::Array(rows));
        serde_json::Value::Object(doc)
    }
}

/// The options of where a table's CSV goes and what it starts with.
#[derive(Debug, Clone, Default, clap::Args)]
pub struct OutputArgs {
    /// Leave out the CSV's first line, the `# pendulab VERSION command=… preset=… gamma=…`
    /// comment naming how the rows were made (docs/output.md).
    #[arg(long)]
    pub no_header: bool,
    /// No progress bar on standard error.
    #[arg(long)]
    pub quiet: bool,
}

impl Out {
    /// The CSV file's provenance comment line (`cli::provenance::Provenance::csv_line`),
    /// unless `--no-header`.
    pub fn provenance(&mut self, header: &OutputArgs, comment: &str) -> Result<()> {
        if header.no_header {
            Ok(())
        } else {
            self.line(comment)
        }
    }
}

/// The figure options of an analysis command: `--png`, `--svg` and `--caption`.
#[derive(Debug, Clone, Default, clap::Args)]
pub struct FigureArgs {
    /// Draw the command's figure as a PNG image (1000×700 pixels unless the command's --size
    /// says otherwise; the provenance in a tEXt chunk), e.g. --png fig.png.
    #[arg(long, value_name = "F.png")]
    pub png: Option<String>,
    /// Draw the command's figure as an SVG image (the provenance in a <metadata> element).
    #[arg(long, value_name = "F.svg")]
    pub svg: Option<String>,
    /// A one-line caption under the figure (and in its metadata).
    #[arg(long, value_name = "TEXT")]
    pub caption: Option<String>,
}

/// The size of every analysis figure, pixels.
pub const FIGURE_SIZE: (u32, u32) = crate::plot::style::FIGURE_SIZE;

impl FigureArgs {
    /// The figure outputs, for [`check_outputs`].
    pub fn outputs(&self) -> [Output<'_>; 2] {
        [
            ("--png", self.png.as_deref(), Format::Png),
            ("--svg", self.svg.as_deref(), Format::Svg),
        ]
    }

    /// [`FigureArgs::outputs`] for the commands whose `--png` has always taken an `.svg` name
    /// too, writing SVG then (`orbit`, `regime`).
    pub fn outputs_png_or_svg(&self) -> [Output<'_>; 2] {
        [
            ("--png", self.png.as_deref(), Format::PngOrSvg),
            ("--svg", self.svg.as_deref(), Format::Svg),
        ]
    }

    /// Refuse a caption without a figure to put it under (a usage error).
    pub fn check(&self) -> Result<()> {
        if self.caption.is_some() && !self.any() {
            return Err(Error::Usage(
                "--caption needs a figure to go under: add --png F.png or --svg F.svg".into(),
            ));
        }
        Ok(())
    }

    /// Whether a figure is asked for.
    pub fn any(&self) -> bool {
        self.png.is_some() || self.svg.is_some()
    }

    /// Write `figure` to each image asked for, with the provenance and the caption in its
    /// metadata; say on stderr which files were written.
    pub fn save<F: crate::plot::style::Figure>(
        &self,
        figure: &F,
        provenance: &serde_json::Value,
    ) -> Result<()> {
        self.save_sized(figure, provenance, FIGURE_SIZE)
    }

    /// [`FigureArgs::save`] at `size` pixels (a command with its own `--size`).
    pub fn save_sized<F: crate::plot::style::Figure>(
        &self,
        figure: &F,
        provenance: &serde_json::Value,
        size: (u32, u32),
    ) -> Result<()> {
        let meta = crate::plot::style::Meta {
            provenance: provenance.to_string(),
            caption: self.caption.clone(),
        };
        for path in [&self.png, &self.svg].into_iter().flatten() {
            crate::plot::style::save(figure, Path::new(path), size, &meta)?;
            eprintln!("wrote {path}");
        }
        Ok(())
    }
}

/// What an output flag writes: the file name's extension must say the same.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Format {
    /// CSV text: any name.
    Csv,
    /// A PNG image: a `.png` name.
    Png,
    /// An SVG image: a `.svg` name.
    Svg,
    /// A PNG image, or an SVG one when the name ends in `.svg`.
    PngOrSvg,
}

impl Format {
    /// The extensions allowed (lower case) and how to say so.
    fn rule(self) -> Option<(&'static [&'static str], &'static str)> {
        match self {
            Format::Csv => None,
            Format::Png => Some((&["png"], "a PNG image's name must end in .png")),
            Format::Svg => Some((&["svg"], "an SVG image's name must end in .svg")),
            Format::PngOrSvg => Some((
                &["png", "svg"],
                "an image's name must end in .png (or .svg for SVG)",
            )),
        }
    }
}

/// One output a command line asks for: its flag, the path given (if any) and the format.
pub type Output<'a> = (&'static str, Option<&'a str>, Format);

/// Check every output path given, before any work: the extension matches the format, no path
/// is given twice, and the file can be written (its directory exists and is writable; a file
/// that did not exist is created and removed again, an existing one is opened for appending,
/// so nothing is truncated). The messages name the flag, the path and the cause:
/// "--svg a.png: an SVG image's name must end in .svg", "cannot create out/a.csv (--out): the
/// directory out does not exist".
pub fn check_outputs(outputs: &[Output]) -> Result<()> {
    let given: Vec<(&str, &str, Format)> = outputs
        .iter()
        .filter_map(|&(flag, path, format)| path.map(|p| (flag, p, format)))
        .collect();
    for (i, &(flag, path, format)) in given.iter().enumerate() {
        check_extension(flag, path, format)?;
        if let Some((other, _, _)) = given[..i].iter().find(|(_, p, _)| *p == path) {
            return Err(Error::Input(format!(
                "{flag} {path}: the same file is already given to {other}"
            )));
        }
        check_writable(flag, path)?;
    }
    Ok(())
}

fn check_extension(flag: &str, path: &str, format: Format) -> Result<()> {
    let Some((allowed, rule)) = format.rule() else {
        return Ok(());
    };
    let ext = Path::new(path)
        .extension()
        .and_then(|e| e.to_str())
        .map(str::to_ascii_lowercase);
    if ext.is_some_and(|e| allowed.contains(&e.as_str())) {
        Ok(())
    } else {
        Err(Error::Input(format!("{flag} {path}: {rule}")))
    }
}

fn check_writable(flag: &str, path: &str) -> Result<()> {
    let p = Path::new(path);
    if path.is_empty() {
        return Err(Error::Input(format!("{flag}: the file name is empty")));
    }
    if p.is_dir() {
        return Err(Error::Input(format!("{flag} {path}: is a directory")));
    }
    let dir = p
        .parent()
        .filter(|d| !d.as_os_str().is_empty())
        .unwrap_or(Path::new("."));
    if !dir.exists() {
        return Err(Error::Input(format!(
            "cannot create {path} ({flag}): the directory {} does not exist",
            dir.display()
        )));
    }
    if !dir.is_dir() {
        return Err(Error::Input(format!(
            "cannot create {path} ({flag}): {} is not a directory",
            dir.display()
        )));
    }
    match OpenOptions::new().append(true).open(p) {
        Ok(_) => Ok(()),
        Err(e) if e.kind() == ErrorKind::NotFound => {
            OpenOptions::new()
                .write(true)
                .create_new(true)
                .open(p)
                .map_err(|e| Error::io(format!("cannot create {path} ({flag})"), e))?;
            std::fs::remove_file(p).map_err(|e| {
                Error::io(
                    format!("cannot remove {path} ({flag}) after a test write"),
                    e,
                )
            })
        }
        Err(e) => Err(Error::io(format!("cannot write {path} ({flag})"), e)),
    }
}

/// A JSON number, or null for a non-finite value.
pub fn num(x: f64) -> serde_json::Value {
    if x.is_finite() {
        serde_json::json!(x)
    } else {
        serde_json::Value::Null
    }
}

/// A JSON object built field by field where every value that cannot be given says why: a
/// field is either its value or `null` together with `KEY_reason`, a sentence
/// (`"error": null, "error_reason": "run too short for an error bar: 1 periods, need ≥ 16"`).
/// A number that is not finite counts as missing.
#[derive(Debug, Clone, Default)]
pub struct Fields(serde_json::Map<String, serde_json::Value>);

impl Fields {
    /// Start from the fields of a JSON object (anything else starts empty).
    pub fn from(v: serde_json::Value) -> Self {
        match v {
            serde_json::Value::Object(m) => Fields(m),
            _ => Fields::default(),
        }
    }

    /// `key` = `value`, or `null` with `KEY_reason` = the reason when there is none. A value
    /// that holds a non-finite number (shown as `null` by [`num`]) takes the reason too.
    pub fn value(
        mut self,
        key: &str,
        value: std::result::Result<serde_json::Value, String>,
    ) -> Self {
        let value = value.and_then(|v| {
            if holds_null(&v) {
                Err(format!("{key} is not a finite number"))
            } else {
                Ok(v)
            }
        });
        match value {
            Ok(v) => {
                self.0.insert(key.into(), v);
            }
            Err(why) => {
                self.0.insert(key.into(), serde_json::Value::Null);
                self.0
                    .insert(format!("{key}_reason"), serde_json::Value::String(why));
            }
        }
        self
    }

    /// `key` = the number `x` when it is finite and no reason is given, else `null` with the
    /// reason.
    pub fn num(self, key: &str, x: std::result::Result<f64, String>) -> Self {
        let v = x.and_then(|x| {
            if x.is_finite() {
                Ok(serde_json::json!(x))
            } else {
                Err(format!("{key} is not a finite number ({x})"))
            }
        });
        self.value(key, v)
    }

    /// `key` = `value` when there is one, else `null` with `why`.
    pub fn opt(self, key: &str, value: Option<serde_json::Value>, why: &str) -> Self {
        self.value(key, value.ok_or_else(|| why.to_string()))
    }

    /// The object.
    pub fn build(self) -> serde_json::Value {
        serde_json::Value::Object(self.0)
    }
}

/// Whether `v` is or holds (in an array) a `null`.
fn holds_null(v: &serde_json::Value) -> bool {
    match v {
        serde_json::Value::Null => true,
        serde_json::Value::Array(a) => a.iter().any(holds_null),
        _ => false,
    }
}

/// `± 1.2e-2`, or `± n/a (run too short)`.
pub fn error_text(e: std::result::Result<f64, String>) -> String {
    match e {
        Ok(x) if x.is_finite() => format!("± {x:.1e}"),
        Ok(_) => "± n/a (not finite)".into(),
        Err(_) => "± n/a (run too short)".into(),
    }
}

/// The classification, the period and the rotation number of a run as JSON fields (each a
/// value or null with its reason).
pub fn attractor_fields(f: Fields, attractor: &Attractor, unclassified: Option<&String>) -> Fields {
    let (label, period, rotation) = match (unclassified, attractor) {
        (Some(why), _) => (Err(why.clone()), Err(why.clone()), Err(why.clone())),
        (None, Attractor::Periodic { period, rotation }) => {
            (Ok(attractor.label()), Ok(*period), Ok(*rotation))
        }
        (None, a) => {
            let why = format!("not periodic on the section ({})", a.label());
            (Ok(a.label()), Err(why.clone()), Err(why))
        }
    };
    f.value("classification", label.map(serde_json::Value::from))
        .value("period", period.map(serde_json::Value::from))
        .num("rotation_number", rotation)
}

/// The attractor line of the text output.
pub fn attractor_text(attractor: &Attractor, unclassified: Option<&String>) -> String {
    match (unclassified, attractor) {
        (Some(why), _) => format!("unclassified ({why})"),
        (None, Attractor::Periodic { period, rotation }) if *rotation != 0.0 => {
            format!("period-{period}, rotating: {rotation:+.4} turns per period")
        }
        (None, a) => a.label(),
    }
}

/// A number for text output: fixed with `decimals` places (and a sign when `signed`) while
/// 1e-4 ≤ |x| < 1e6 or x = 0, beyond that the few digits of [`fmt_num`] (so 1e200 is not two
/// hundred digits).
pub fn fixed(x: f64, decimals: usize, signed: bool) -> String {
    let a = x.abs();
    if x == 0.0 || (1e-4..1e6).contains(&a) {
        if signed {
            format!("{x:+.decimals$}")
        } else {
            format!("{x:.decimals$}")
        }
    } else if signed && x >= 0.0 {
        format!("+{}", fmt_num(x))
    } else {
        fmt_num(x)
    }
}

/// A CSV number: shortest round-trip form, in scientific notation when very small or large
/// (so 5.5e-20 is not printed as twenty zeros).
pub fn csv_num(x: f64) -> String {
    let a = x.abs();
    if a != 0.0 && !(1e-4..1e15).contains(&a) {
        format!("{x:e}")
    } else {
        format!("{x}")
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn tmp(name: &str) -> String {
        let dir = std::env::temp_dir().join(format!("pendulab-output-{}", std::process::id()));
        std::fs::create_dir_all(&dir).expect("temp dir");
        dir.join(name).to_string_lossy().into_owned()
    }

    #[test]
    fn extensions_must_match_the_format() {
        let png = tmp("a.png");
        let svg = tmp("a.SVG");
        assert!(check_outputs(&[("--png", Some(&png), Format::Png)]).is_ok());
        assert!(check_outputs(&[("--svg", Some(&svg), Format::Svg)]).is_ok());
        assert!(check_outputs(&[("--png", Some(&svg), Format::PngOrSvg)]).is_ok());
        let e = check_outputs(&[("--svg", Some(&png), Format::Svg)]).unwrap_err();
        assert_eq!(
            e.to_string(),
            format!("--svg {png}: an SVG image's name must end in .svg")
        );
        let e = check_outputs(&[("--png", Some("chart"), Format::Png)]).unwrap_err();
        assert_eq!(
            e.to_string(),
            "--png chart: a PNG image's name must end in .png"
        );
        // the checks leave no file behind
        assert!(!Path::new(&png).exists());
    }

    #[test]
    fn a_missing_directory_or_a_repeated_path_is_named() {
        let e = check_outputs(&[("--csv", Some("/no/such/dir/a.csv"), Format::Csv)]).unwrap_err();
        assert_eq!(
            e.to_string(),
            "cannot create /no/such/dir/a.csv (--csv): the directory /no/such/dir does not exist"
        );
        let a = tmp("b.csv");
        let e = check_outputs(&[
            ("--csv", Some(&a), Format::Csv),
            ("--compare-csv", Some(&a), Format::Csv),
        ])
        .unwrap_err();
        assert_eq!(
            e.to_string(),
            format!("--compare-csv {a}: the same file is already given to --csv")
        );
        let dir = std::env::temp_dir().to_string_lossy().into_owned();
        let e = check_outputs(&[("--out", Some(&dir), Format::Csv)]).unwrap_err();
        assert_eq!(e.to_string(), format!("--out {dir}: is a directory"));
    }

    #[test]
    fn an_existing_file_is_not_truncated_by_the_check() {
        let a = tmp("keep.csv");
        std::fs::write(&a, "x\n").expect("write");
        check_outputs(&[("--out", Some(&a), Format::Csv)]).expect("writable");
        assert_eq!(std::fs::read_to_string(&a).expect("read"), "x\n");
        std::fs::remove_file(&a).expect("remove");
    }
}
