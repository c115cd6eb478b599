//! Sharded runs for cluster schedulers (`--shard K/N`, see docs/cluster.md): the partition of a
//! command's work items into N contiguous parts, the shard file, its hash and its validation.
//!
//! Shards are numbered from 0: `--shard K/N` with 0 ≤ K < N (Slurm's `--array=0-99` and
//! `seq 0 99` give the K of each task). Part K of T items is the index range
//! [⌊K·T/N⌋, ⌊(K+1)·T/N⌋): every item in exactly one part, the parts differing by at most one
//! item. A sharded run computes its part with the same per-item initial conditions as the whole
//! run, so the values do not depend on N.
//!
//! A shard file is one line of JSON (the header: format, version, command, the command line,
//! the fields that must match between shards and their hash, K/N, the item range, the body's
//! length and checksum) followed by the body, one line of JSON holding the part's results
//! (numbers as their IEEE-754 bit patterns, so the merge reproduces every digit). It is written
//! to a temporary name in the same directory and renamed when complete: a run killed half-way
//! leaves no file that validates, and a rerun skips the shards already present and valid.

use std::collections::BTreeMap;
use std::ops::Range;
use std::path::{Path, PathBuf};

use clap::{Args, FromArgMatches};
use serde::{Deserialize, Serialize};

use crate::cli::common::count;
use crate::error::{Error, Result};
use crate::preset::Preset;

/// The format line of a shard file's header.
pub const FORMAT: &str = "pendulab-shard 1";

/// The extension of shard files (what `merge DIR` reads).
pub const EXTENSION: &str = "shard";

/// Part K of N.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Shard {
    pub k: usize,
    pub n: usize,
}

impl Shard {
    /// The item range of this part of `total` items.
    pub fn range(self, total: usize) -> Range<usize> {
        let at = |k: usize| (k as u128 * total as u128 / self.n as u128) as usize;
        at(self.k)..at(self.k + 1)
    }
}

/// The clap value parser of `--shard K/N`: N ≥ 1 and 0 ≤ K < N.
pub fn parse_shard(text: &str) -> std::result::Result<Shard, String> {
    let (k, n) = text
        .split_once('/')
        .ok_or_else(|| format!("'{text}' is not K/N, e.g. 0/8 (shards are numbered 0 to N-1)"))?;
    let (k, n) = (count(k)?, count(n)?);
    if n == 0 {
        return Err("N must be at least 1".into());
    }
    if k >= n {
        return Err(format!(
            "K must be 0 to {} (shards are numbered from 0, like Slurm's --array=0-{})",
            n - 1,
            n - 1
        ));
    }
    Ok(Shard { k, n })
}

/// The options of a sharded run.
#[derive(Debug, Clone, Args)]
pub struct ShardArgs {
    /// Compute only part K of N (K = 0 … N−1), e.g. --shard 3/8, and write it as a shard
    /// file; `pendulab merge` joins the N shards into the outputs of the whole run
    /// (docs/cluster.md). A valid shard file already present is kept and the run skipped.
    #[arg(long, value_name = "K/N", value_parser = parse_shard)]
    pub shard: Option<Shard>,
    /// With --shard: the shard file, or an existing directory for it (default: the current
    /// directory). Its default name is COMMAND-HASH-K-of-N.shard.
    #[arg(long, value_name = "PATH", requires = "shard")]
    pub shard_out: Option<String>,
}

/// The options that do not change a run's results: left out of the shard's fields.
const NOT_COMPARED: &[&str] = &["shard", "shard_out", "quiet"];

/// What every shard of one run shares: the command, its options (without the shard and global
/// flags), the fields that must match and the number of work items.
#[derive(Debug, Clone, PartialEq)]
pub struct Job {
    pub command: String,
    pub argv: Vec<String>,
    pub fields: BTreeMap<String, String>,
    pub items: usize,
}

impl Job {
    /// The job of this process's command line for `command` (its options parsed as `A`): the
    /// preset as resolved (every parameter), each option (given or default), the version, N and
    /// the number of items.
    pub fn of_this_run<A: Args>(
        command: &str,
        preset: &Preset,
        shard: Shard,
        items: usize,
    ) -> Result<Job> {
        let argv: Vec<String> = std::env::args_os()
            .skip(1)
            .map(|a| a.to_string_lossy().into_owned())
            .collect();
        Job::new::<A>(command, &command_options(&argv), preset, shard.n, items)
    }

    /// The job of the options `argv` of `command` (as stored in a shard) split into `n` shards.
    pub fn new<A: Args>(
        command: &str,
        argv: &[String],
        preset: &Preset,
        n: usize,
        items: usize,
    ) -> Result<Job> {
        let mut fields = preset_fields(preset)?;
        fields.insert("version".into(), env!("CARGO_PKG_VERSION").into());
        fields.insert("command".into(), command.into());
        fields.insert("shards".into(), n.to_string());
        fields.insert("items".into(), items.to_string());
        fields.extend(option_fields::<A>(command, argv)?);
        Ok(Job {
            command: command.into(),
            argv: argv.to_vec(),
            fields,
            items,
        })
    }

    /// FNV-1a (64 bit) of the fields, `key=value` lines in key order, as 16 hex digits.
    pub fn hash(&self) -> String {
        fields_hash(&self.fields)
    }

    /// The first field (preset parameters first) where `other` differs: (key, ours, theirs).
    fn difference(&self, other: &BTreeMap<String, String>) -> Option<(String, String, String)> {
        let keys: Vec<&String> = self
            .fields
            .keys()
            .chain(other.keys().filter(|k| !self.fields.contains_key(*k)))
            .collect();
        let (options, params): (Vec<&String>, Vec<&String>) =
            keys.into_iter().partition(|k| k.starts_with("--"));
        params.into_iter().chain(options).find_map(|k| {
            let a = self
                .fields
                .get(k)
                .cloned()
                .unwrap_or_else(|| "(none)".into());
            let b = other.get(k).cloned().unwrap_or_else(|| "(none)".into());
            (a != b).then(|| (k.clone(), a, b))
        })
    }
}

/// `key=value` for a field (options read `--set gamma=2`, parameters `gamma=2`).
fn field_text(key: &str, value: &str) -> String {
    if key.starts_with("--") {
        format!("{key} {value}")
    } else {
        format!("{key}={value}")
    }
}

fn fields_hash(fields: &BTreeMap<String, String>) -> String {
    let mut h: u64 = 0xcbf2_9ce4_8422_2325;
    for (k, v) in fields {
        for b in k.bytes().chain([b'=']).chain(v.bytes()).chain([b'\n']) {
            h ^= u64::from(b);
            h = h.wrapping_mul(0x0000_0100_0000_01b3);
        }
    }
    format!("{h:016x}")
}

/// FNV-1a (64 bit) of bytes, as 16 hex digits (the body's checksum).
fn bytes_hash(bytes: &[u8]) -> String {
    let mut h: u64 = 0xcbf2_9ce4_8422_2325;
    for &b in bytes {
        h ^= u64::from(b);
        h = h.wrapping_mul(0x0000_0100_0000_01b3);
    }
    format!("{h:016x}")
}

/// Every parameter of the resolved preset (its TOML keys, `control.KEY` for the control table)
/// and its name.
fn preset_fields(p: &Preset) -> Result<BTreeMap<String, String>> {
    let table: toml::Table = toml::from_str(&p.to_toml())
        .map_err(|e| Error::Input(format!("cannot read the preset back: {e}")))?;
    let mut out = BTreeMap::new();
    out.insert("preset".to_string(), p.name.clone());
    for (k, v) in table {
        match v {
            toml::Value::Table(t) => {
                for (kk, vv) in t {
                    out.insert(format!("{k}.{kk}"), vv.to_string());
                }
            }
            _ if k == "description" => {}
            v => {
                out.insert(k, v.to_string());
            }
        }
    }
    Ok(out)
}

/// The clap definition of a subcommand's options `A` (parsed without a binary name).
fn definition<A: Args>() -> clap::Command {
    A::augment_args(clap::Command::new("pendulab").no_binary_name(true))
}

/// Parse the stored options `argv` of `command` as `A` (what merge runs).
pub fn parse_options<A: Args + FromArgMatches>(command: &str, argv: &[String]) -> Result<A> {
    definition::<A>()
        .try_get_matches_from(argv)
        .and_then(|m| A::from_arg_matches(&m))
        .map_err(|e| {
            Error::Input(format!(
                "the shards' {command} options do not parse with this pendulab: {}",
                e.to_string().lines().next().unwrap_or_default()
            ))
        })
}

/// Each option of `command` in `argv` (given or default) by its long flag, except the flags of
/// [`NOT_COMPARED`].
fn option_fields<A: Args>(command: &str, argv: &[String]) -> Result<BTreeMap<String, String>> {
    let def = definition::<A>();
    let matches = def.clone().try_get_matches_from(argv).map_err(|e| {
        Error::Input(format!(
            "the {command} options do not parse: {}",
            e.to_string().lines().next().unwrap_or_default()
        ))
    })?;
    let mut out = BTreeMap::new();
    for arg in def.get_arguments() {
        let id = arg.get_id().as_str();
        if NOT_COMPARED.contains(&id) {
            continue;
        }
        let Ok(Some(raw)) = matches.try_get_raw(id) else {
            continue;
        };
        let value: Vec<String> = raw.map(|v| v.to_string_lossy().into_owned()).collect();
        let key = arg
            .get_long()
            .map_or_else(|| id.to_string(), |l| format!("--{l}"));
        out.insert(key, value.join(" "));
    }
    Ok(out)
}

/// The options of the subcommand in a command line `argv` (without the binary name): what
/// follows the subcommand's name, without the global flags (`--threads`, `--max-memory`,
/// `--max-time`) and
/// `--shard`, `--shard-out` (and their values).
fn command_options(argv: &[String]) -> Vec<String> {
    const DROP: &[&str] = &[
        "--shard",
        "--shard-out",
        "--threads",
        "--max-memory",
        "--max-time",
    ];
    let mut out = Vec::with_capacity(argv.len());
    let mut skip = false;
    for a in argv {
        if std::mem::take(&mut skip) {
            continue;
        }
        if DROP.contains(&a.as_str()) {
            skip = true;
        } else if !DROP.iter().any(|d| a.starts_with(&format!("{d}="))) {
            out.push(a.clone());
        }
    }
    // the first word left is the subcommand's name
    out.into_iter().skip(1).collect()
}

/// The header line of a shard file.
#[derive(Debug, Clone, Serialize, Deserialize)]
struct Header {
    format: String,
    version: String,
    command: String,
    argv: Vec<String>,
    fields: BTreeMap<String, String>,
    hash: String,
    shard: usize,
    shards: usize,
    items: usize,
    range: [usize; 2],
    body_bytes: usize,
    body_fnv: String,
}

/// One shard read back and validated.
#[derive(Debug, Clone)]
pub struct ShardFile {
    pub path: String,
    header: Header,
    pub body: serde_json::Value,
}

impl ShardFile {
    /// The items of this part.
    pub fn range(&self) -> Range<usize> {
        self.header.range[0]..self.header.range[1]
    }
}

/// Read and validate a shard file: its format, a complete body with the right checksum, a
/// hash that matches its fields, a range that is part K of N of its items. Errors name the
/// file and the cause.
pub fn read(path: &str) -> Result<ShardFile> {
    let bytes = std::fs::read(path).map_err(|e| Error::io(format!("cannot read {path}"), e))?;
    let bad = |why: String| Error::Input(format!("{path}: {why}"));
    let split = bytes
        .iter()
        .position(|&b| b == b'\n')
        .ok_or_else(|| bad("not a shard file (no header line); truncated?".into()))?;
    let header: Header = serde_json::from_slice(&bytes[..split])
        .map_err(|e| bad(format!("not a shard file (header: {e})")))?;
    if header.format != FORMAT {
        return Err(bad(format!(
            "shard format '{}', this pendulab reads '{FORMAT}'",
            header.format
        )));
    }
    let body = &bytes[split + 1..];
    if body.len() != header.body_bytes {
        return Err(bad(format!(
            "truncated or damaged: its body has {} bytes, its header says {}; rerun shard {}/{}",
            body.len(),
            header.body_bytes,
            header.shard,
            header.shards
        )));
    }
    if bytes_hash(body) != header.body_fnv {
        return Err(bad(format!(
            "damaged: its body's checksum does not match the header; rerun shard {}/{}",
            header.shard, header.shards
        )));
    }
    if fields_hash(&header.fields) != header.hash {
        return Err(bad("damaged: its hash does not match its fields".into()));
    }
    let shard = Shard {
        k: header.shard,
        n: header.shards,
    };
    if shard.n == 0
        || shard.k >= shard.n
        || shard.range(header.items) != (header.range[0]..header.range[1])
    {
        return Err(bad(format!(
            "damaged: items {}..{} are not part {}/{} of {}",
            header.range[0], header.range[1], header.shard, header.shards, header.items
        )));
    }
    let body = serde_json::from_slice(body).map_err(|e| bad(format!("damaged body: {e}")))?;
    Ok(ShardFile {
        path: path.to_string(),
        header,
        body,
    })
}

/// The path of shard `shard` of `job` for `--shard-out` (None: the current directory).
fn shard_path(job: &Job, shard: Shard, out: Option<&str>) -> PathBuf {
    let name = format!(
        "{}-{}-{}-of-{}.{EXTENSION}",
        job.command,
        &job.hash()[..8],
        shard.k,
        shard.n
    );
    match out {
        Some(p) if Path::new(p).is_dir() => Path::new(p).join(name),
        Some(p) => PathBuf::from(p),
        None => PathBuf::from(name),
    }
}

/// Run shard `shard` of `job`: skip it when its file is present and valid, otherwise compute
/// the body of its item range with `compute` and write the file (a temporary name in the same
/// directory, renamed when complete).
pub fn run_shard(
    job: &Job,
    shard: Shard,
    out: Option<&str>,
    compute: impl FnOnce(Range<usize>) -> Result<serde_json::Value>,
) -> Result<()> {
    let path = shard_path(job, shard, out);
    let shown = path.display().to_string();
    if path.exists() {
        match read(&shown) {
            Ok(f) if f.header.hash == job.hash() && f.header.shard == shard.k => {
                eprintln!(
                    "{}: shard {}/{} is already complete in {shown}; skipped",
                    job.command, shard.k, shard.n
                );
                return Ok(());
            }
            Ok(_) => eprintln!(
                "{}: {shown} holds another shard or run; recomputing shard {}/{}",
                job.command, shard.k, shard.n
            ),
            Err(e) => eprintln!(
                "{}: {e}; recomputing shard {}/{}",
                job.command, shard.k, shard.n
            ),
        }
    }
    let dir = path
        .parent()
        .filter(|d| !d.as_os_str().is_empty())
        .unwrap_or(Path::new("."));
    if !dir.is_dir() {
        return Err(Error::Input(format!(
            "--shard-out {shown}: the directory {} does not exist",
            dir.display()
        )));
    }
    let range = shard.range(job.items);
    let body = serde_json::to_vec(&compute(range.clone())?)
        .map_err(|e| Error::json("cannot encode the shard", e))?;
    let header = Header {
        format: FORMAT.into(),
        version: env!("CARGO_PKG_VERSION").into(),
        command: job.command.clone(),
        argv: job.argv.clone(),
        fields: job.fields.clone(),
        hash: job.hash(),
        shard: shard.k,
        shards: shard.n,
        items: job.items,
        range: [range.start, range.end],
        body_bytes: body.len(),
        body_fnv: bytes_hash(&body),
    };
    let mut bytes =
        serde_json::to_vec(&header).map_err(|e| Error::json("cannot encode the shard", e))?;
    bytes.push(b'\n');
    bytes.extend_from_slice(&body);
    let name = path
        .file_name()
        .map_or_else(|| "shard".to_string(), |n| n.to_string_lossy().into_owned());
    let tmp = dir.join(format!(".{name}.tmp-{}", std::process::id()));
    std::fs::write(&tmp, &bytes)
        .map_err(|e| Error::io(format!("cannot write {}", tmp.display()), e))?;
    std::fs::rename(&tmp, &path)
        .map_err(|e| Error::io(format!("cannot rename {} to {shown}", tmp.display()), e))?;
    eprintln!(
        "wrote {shown} (shard {}/{}: items {}..{} of {})",
        shard.k, shard.n, range.start, range.end, job.items
    );
    Ok(())
}

/// The shards of one run, validated as a set, in the order of K.
#[derive(Debug, Clone)]
pub struct Shards {
    pub files: Vec<ShardFile>,
}

impl Shards {
    /// Read the shard files `paths` (a directory stands for its `*.shard` files) and check
    /// that they belong together (the same fields: the first difference is named), that none is
    /// given twice and none is missing.
    pub fn read(paths: &[String]) -> Result<Shards> {
        let mut list = Vec::new();
        for p in paths {
            if Path::new(p).is_dir() {
                let mut found: Vec<String> = std::fs::read_dir(p)
                    .map_err(|e| Error::io(format!("cannot read the directory {p}"), e))?
                    .filter_map(|e| e.ok().map(|e| e.path()))
                    .filter(|f| f.extension().is_some_and(|x| x == EXTENSION))
                    .map(|f| f.display().to_string())
                    .collect();
                if found.is_empty() {
                    return Err(Error::Input(format!(
                        "{p}: the directory holds no .{EXTENSION} files"
                    )));
                }
                found.sort();
                list.extend(found);
            } else {
                list.push(p.clone());
            }
        }
        let mut files = list.iter().map(|p| read(p)).collect::<Result<Vec<_>>>()?;
        files.sort_by_key(|f| f.header.shard);
        let first = &files[0].header;
        let reference = Job {
            command: first.command.clone(),
            argv: first.argv.clone(),
            fields: first.fields.clone(),
            items: first.items,
        };
        for f in &files[1..] {
            if let Some((key, ours, theirs)) = reference.difference(&f.header.fields) {
                return Err(Error::Input(format!(
                    "shard {} ({}) has {}, shard {} ({}) has {}: they are not shards of one run",
                    f.header.shard,
                    f.path,
                    field_text(&key, &theirs),
                    first.shard,
                    files[0].path,
                    field_text(&key, &ours)
                )));
            }
        }
        let n = first.shards;
        for w in files.windows(2) {
            if w[0].header.shard == w[1].header.shard {
                return Err(Error::Input(format!(
                    "shard {}/{n} is given twice ({} and {})",
                    w[0].header.shard, w[0].path, w[1].path
                )));
            }
        }
        let missing: Vec<String> = (0..n)
            .filter(|k| !files.iter().any(|f| f.header.shard == *k))
            .map(|k| k.to_string())
            .collect();
        if !missing.is_empty() {
            return Err(Error::Input(format!(
                "{} {} of {n} {} missing (found {} of {n} shards); run {} and merge again",
                if missing.len() == 1 {
                    "shard"
                } else {
                    "shards"
                },
                missing.join(", "),
                if missing.len() == 1 { "is" } else { "are" },
                files.len(),
                if missing.len() == 1 { "it" } else { "them" }
            )));
        }
        Ok(Shards { files })
    }

    /// The command the shards ran.
    pub fn command(&self) -> &str {
        &self.files[0].header.command
    }

    /// The provenance of the merged run: version, command, preset, every field the shards
    /// share (the parameters and options), the hash, N and the files.
    pub fn provenance(&self) -> serde_json::Value {
        let h = &self.files[0].header;
        serde_json::json!({
            "version": h.version,
            "command": h.command,
            "preset": h.fields.get("preset"),
            "fields": h.fields,
            "hash": h.hash,
            "shards": h.shards,
            "items": h.items,
            "files": self.files.iter().map(|f| f.path.as_str()).collect::<Vec<_>>(),
        })
    }

    /// N, the number of shards.
    pub fn n(&self) -> usize {
        self.files[0].header.shards
    }

    /// The options the shards ran their command with (without the shard and global flags).
    pub fn argv(&self) -> &[String] {
        &self.files[0].header.argv
    }

    /// Check that the command line, as this merge rebuilds it, is the shards' (the preset file
    /// may have changed, or this pendulab be another version): the first difference is named.
    pub fn check_job(&self, job: &Job) -> Result<()> {
        match job.difference(&self.files[0].header.fields) {
            None => Ok(()),
            Some((key, ours, theirs)) => Err(Error::Input(format!(
                "the shards have {}, this merge has {}: rerun the shards with this pendulab and \
                 preset",
                field_text(&key, &theirs),
                field_text(&key, &ours)
            ))),
        }
    }

    /// The items of every shard decoded by `decode` (body, number of items) and joined in
    /// order.
    pub fn join<T>(
        &self,
        decode: impl Fn(&serde_json::Value, usize) -> Option<Vec<T>>,
    ) -> Result<Vec<T>> {
        let mut out = Vec::with_capacity(self.files[0].header.items);
        for f in &self.files {
            let items = decode(&f.body, f.range().len()).ok_or_else(|| {
                Error::Input(format!(
                    "{}: its body is not what a {} shard holds",
                    f.path,
                    self.command()
                ))
            })?;
            if items.len() != f.range().len() {
                return Err(Error::Input(format!(
                    "{}: {} items, its range {}..{} has {}",
                    f.path,
                    items.len(),
                    f.range().start,
                    f.range().end,
                    f.range().len()
                )));
            }
            out.extend(items);
        }
        Ok(out)
    }
}

/// A number for a shard body: its bit pattern (exact, NaN and ±inf included).
pub fn bits(x: f64) -> serde_json::Value {
    serde_json::Value::from(x.to_bits())
}

/// A number from a shard body ([`bits`]).
pub fn from_bits(v: &serde_json::Value) -> Option<f64> {
    v.as_u64().map(f64::from_bits)
}

/// An optional number for a shard body (`null` for none).
pub fn opt_bits(x: Option<f64>) -> serde_json::Value {
    x.map_or(serde_json::Value::Null, bits)
}

/// An optional number from a shard body ([`opt_bits`]): None when the value is malformed,
/// Some(None) for `null`.
pub fn from_opt_bits(v: &serde_json::Value) -> Option<Option<f64>> {
    if v.is_null() {
        Some(None)
    } else {
        from_bits(v).map(Some)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_parts_cover_every_item_once() {
        for total in [0, 1, 5, 7, 100, 1001] {
            for n in 1..12 {
                let mut next = 0;
                for k in 0..n {
                    let r = Shard { k, n }.range(total);
                    assert_eq!(r.start, next);
                    assert!(r.len() <= total / n + 1 && r.len() >= total / n);
                    next = r.end;
                }
                assert_eq!(next, total);
            }
        }
    }

    #[test]
    fn shard_values_are_checked() {
        assert_eq!(parse_shard("3/8"), Ok(Shard { k: 3, n: 8 }));
        assert!(parse_shard("8/8").unwrap_err().contains("0 to 7"));
        assert!(parse_shard("0/0").is_err());
        assert!(parse_shard("3").is_err());
        assert!(parse_shard("-1/4").is_err());
    }

    #[test]
    fn the_shard_flags_are_dropped_from_the_stored_command_line() {
        let argv: Vec<String> = [
            "--max-memory",
            "1G",
            "--max-time",
            "1h",
            "regime",
            "--shard",
            "1/4",
            "--x",
            "gamma:1:2:3",
            "--threads=2",
        ]
        .map(String::from)
        .to_vec();
        assert_eq!(command_options(&argv), ["--x", "gamma:1:2:3"]);
    }
}
