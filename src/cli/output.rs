//! Where results go: a CSV file (`--out`) or standard output; JSON on standard output.

use std::io::Write;

use crate::error::{Error, Result};

/// Write CSV `header` and `rows` (already formatted lines) to `out` or stdout.
pub fn write_csv(
    out: Option<&str>,
    header: &str,
    rows: impl Iterator<Item = String>,
) -> Result<()> {
    let mut w: Box<dyn Write> = match out {
        Some(path) => Box::new(std::io::BufWriter::new(
            std::fs::File::create(path)
                .map_err(|e| Error::io(format!("cannot create {path}"), e))?,
        )),
        None => Box::new(std::io::BufWriter::new(std::io::stdout().lock())),
    };
    write_lines(&mut w, header, rows).map_err(|e| {
        Error::io(
            format!("cannot write {}", out.unwrap_or("standard output")),
            e,
        )
    })?;
    if let Some(path) = out {
        eprintln!("wrote {path}");
    }
    Ok(())
}

/// The header line, then each row on its own line.
fn write_lines(
    w: &mut dyn Write,
    header: &str,
    rows: impl Iterator<Item = String>,
) -> std::io::Result<()> {
    writeln!(w, "{header}")?;
    for r in rows {
        writeln!(w, "{r}")?;
    }
    w.flush()
}

/// Print one JSON value on stdout.
pub fn print_json(v: &serde_json::Value) -> Result<()> {
    println!(
        "{}",
        serde_json::to_string(v).map_err(|e| Error::json("cannot encode JSON", e))?
    );
    Ok(())
}

/// A JSON number, or null for a non-finite value.
pub fn num(x: f64) -> serde_json::Value {
    if x.is_finite() {
        serde_json::json!(x)
    } else {
        serde_json::Value::Null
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
