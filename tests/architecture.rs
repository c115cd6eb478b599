//! The import architecture of `src/`, checked on the file-level import graph.
//!
//! Layers: 0 `model`, `error`, `registry`; 1 `integrate`; 2 the methods `analysis`, `periodic`,
//! `analytic`, `basins`, `control`, with `preset` (configuration) and `plot` (figures); 3 the
//! front ends `cli`, `tui`. A file imports only its own layer or a lower one; between two modules
//! of layer 2 only the pairs in [`SIBLINGS`] are allowed; `cli` and `tui` never import each
//! other; `lib.rs` and `main.rs` are exempt. No files import each other round a loop (a module's
//! use of its own submodules does not count: they are its parts).
//!
//! An edge is any `use` (also `pub use`, `use super::…`, `use child::…`), any `crate::…`,
//! `super::…` or `self::…` path in code, and `mod x;` (parent to child). A path names the file of
//! its longest module prefix: `crate::a::b::Item` is `src/a/b.rs` when `b` is a module file, else
//! `src/a.rs` or `src/a/mod.rs`. Comments and literals are skipped; a `#[cfg(test)] mod tests`
//! importing its own file is no edge.

use std::collections::{BTreeMap, BTreeSet};
use std::fs;
use std::path::Path;

/// The layer of a top-level module of the crate.
fn layer(top: &str) -> Option<u8> {
    match top {
        "model" | "error" | "registry" => Some(0),
        "integrate" => Some(1),
        "analysis" | "periodic" | "analytic" | "basins" | "control" | "preset" | "plot" => Some(2),
        "cli" | "tui" => Some(3),
        _ => None,
    }
}

/// The imports allowed between two modules of layer 2 (importer, imported). Control laws know
/// the model and the integrator only; presets carry a control specification; analyses read
/// presets and run control laws and periodic orbits; basins classify with the analyses; figures
/// draw analysis results and basin maps.
const SIBLINGS: &[(&str, &str)] = &[
    ("analysis", "control"),
    ("analysis", "periodic"),
    ("analysis", "preset"),
    ("analytic", "analysis"),
    ("analytic", "plot"),
    ("basins", "analysis"),
    ("plot", "analysis"),
    ("plot", "basins"),
    ("preset", "control"),
];

type Module = Vec<String>;

/// One import edge between two files, with the first path that makes it and its line.
struct Edge {
    from: String,
    to: String,
    path: String,
    line: usize,
    declaration: bool,
}

impl std::fmt::Display for Edge {
    fn fmt(&self, f: &mut std::fmt::Formatter) -> std::fmt::Result {
        let (from, to, line, path) = (&self.from, &self.to, self.line, &self.path);
        write!(f, "{from} -> {to} ({from}:{line}: {path})")
    }
}

/// The module path of a file `src/…` (`None` for `main.rs`, a crate of its own).
fn module_of(file: &str) -> Option<Module> {
    let stem = file.strip_prefix("src/")?.strip_suffix(".rs")?;
    let stem = stem.strip_suffix("/mod").unwrap_or(stem);
    match stem {
        "main" => None,
        "lib" => Some(vec![]),
        _ => Some(stem.split('/').map(str::to_string).collect()),
    }
}

fn rs_files(dir: &Path, out: &mut Vec<std::path::PathBuf>) {
    for entry in fs::read_dir(dir).unwrap() {
        let p = entry.unwrap().path();
        if p.is_dir() {
            rs_files(&p, out);
        } else if p.extension().is_some_and(|e| e == "rs") {
            out.push(p);
        }
    }
}

/// Identifiers, `::` and punctuation with their lines; comments and literals are skipped.
fn tokens(src: &str) -> Vec<(String, usize)> {
    let c: Vec<char> = src.chars().collect();
    let at = |k: usize| c.get(k).copied().unwrap_or('\0');
    let ident = |ch: char| ch.is_alphanumeric() || ch == '_';
    let (mut toks, mut line, mut i) = (Vec::new(), 1, 0);
    while i < c.len() {
        let start = i;
        if at(i) == '/' && at(i + 1) == '/' {
            while i < c.len() && at(i) != '\n' {
                i += 1;
            }
        } else if at(i) == '/' && at(i + 1) == '*' {
            let mut depth = 0;
            while i < c.len() {
                match (at(i), at(i + 1)) {
                    ('/', '*') => depth += 1,
                    ('*', '/') => depth -= 1,
                    _ => {
                        i += 1;
                        continue;
                    }
                }
                i += 2;
                if depth == 0 {
                    break;
                }
            }
        } else if ident(at(i)) {
            while ident(at(i)) {
                i += 1;
            }
            let word: String = c[start..i].iter().collect();
            let hashes = (i..).take_while(|&k| at(k) == '#').count();
            if matches!(word.as_str(), "r" | "br") && at(i + hashes) == '"' {
                // raw string: up to the quote followed by as many hashes
                i += hashes + 1;
                while i < c.len() && !(at(i) == '"' && (1..=hashes).all(|k| at(i + k) == '#')) {
                    i += 1;
                }
                i += hashes + 1;
            } else {
                toks.push((word, line));
            }
        } else if at(i) == '"' || (at(i) == '\'' && (at(i + 1) == '\\' || at(i + 2) == '\'')) {
            // a string or a char literal (a lifetime 'a has no closing quote)
            let quote = at(i);
            i += 1;
            while i < c.len() && at(i) != quote {
                i += if at(i) == '\\' { 2 } else { 1 };
            }
            i += 1;
        } else if at(i) == ':' && at(i + 1) == ':' {
            toks.push(("::".into(), line));
            i += 2;
        } else {
            if !at(i).is_whitespace() {
                toks.push((at(i).to_string(), line));
            }
            i += 1;
        }
        line += c[start..i.min(c.len())]
            .iter()
            .filter(|&&ch| ch == '\n')
            .count();
    }
    toks
}

/// Expand the use tree at `toks[i]` under `prefix` into `out`; returns the index after it.
fn use_tree(
    toks: &[(String, usize)],
    mut i: usize,
    prefix: Module,
    out: &mut Vec<Module>,
) -> usize {
    let mut path = prefix;
    let is = |i: usize, s: &str| toks.get(i).is_some_and(|(t, _)| t == s);
    while let Some((t, _)) = toks.get(i) {
        match t.as_str() {
            "::" => i += 1,
            "{" => {
                i += 1;
                while i < toks.len() && !is(i, "}") {
                    i = use_tree(toks, i, path.clone(), out);
                    i += usize::from(is(i, ","));
                }
                return i + 1;
            }
            "as" | "*" | "," | "}" | ";" => {
                out.push(path);
                return i + match t.as_str() {
                    "as" => 2,
                    "*" => 1,
                    _ => 0,
                };
            }
            _ => {
                path.push(t.clone());
                i += 1;
            }
        }
    }
    i
}

/// Every path a file names: (the module it is written in, the path, its line, whether it is a
/// `mod x;` declaration). The module is the file's, plus the inline modules around the path.
fn paths_in(src: &str, file_module: &Module) -> Vec<(Module, Module, usize, bool)> {
    let toks = tokens(src);
    let mut scope = file_module.clone();
    // brace depth inside each open inline module
    let (mut inline, mut depth, mut found, mut i) = (Vec::new(), 0, Vec::new(), 0);
    while i < toks.len() {
        let (t, line, at) = (toks[i].0.as_str(), toks[i].1, i);
        let next = |k: usize| toks.get(at + k).map_or("", |(s, _)| s.as_str());
        i += 1;
        match t {
            "{" => depth += 1,
            "}" => {
                if inline.last() == Some(&depth) {
                    inline.pop();
                    scope.pop();
                }
                depth -= 1;
            }
            "mod" if next(2) == ";" => {
                found.push((scope.clone(), vec![next(1).into()], line, true))
            }
            "mod" if next(2) == "{" => {
                scope.push(next(1).into());
                depth += 1;
                inline.push(depth);
                i += 2;
            }
            "use" => {
                let mut paths = Vec::new();
                i = use_tree(&toks, i, vec![], &mut paths);
                found.extend(paths.into_iter().map(|p| (scope.clone(), p, line, false)));
            }
            "crate" | "super" | "self" if next(1) == "::" => {
                let mut p = vec![t.to_string()];
                while toks.get(i).is_some_and(|(s, _)| s == "::")
                    && toks
                        .get(i + 1)
                        .is_some_and(|(s, _)| s.chars().all(|c| c.is_alphanumeric() || c == '_'))
                {
                    p.push(toks[i + 1].0.clone());
                    i += 2;
                }
                found.push((scope.clone(), p, line, false));
            }
            _ => {}
        }
    }
    found
}

/// The module a path written in `scope` names (`None`: another crate's, or a local item).
fn absolute(scope: &Module, path: &[String], files: &BTreeMap<Module, String>) -> Option<Module> {
    let first = path.first()?;
    let child = [scope.clone(), vec![first.clone()]].concat();
    let (mut abs, rest) = match first.as_str() {
        "crate" => (vec![], &path[1..]),
        "self" => (scope.clone(), &path[1..]),
        "super" => (scope.clone(), path),
        _ if files.contains_key(&child) => (scope.clone(), path),
        _ => return None,
    };
    for seg in rest {
        match seg.as_str() {
            "super" => {
                abs.pop();
            }
            "self" => {}
            _ => abs.push(seg.clone()),
        }
    }
    Some(abs)
}

/// The import edges between different files of `src/`: the first occurrence of each pair.
fn graph() -> Vec<Edge> {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let mut paths = Vec::new();
    rs_files(&root.join("src"), &mut paths);
    let (mut files, mut sources) = (BTreeMap::new(), Vec::new());
    for p in paths {
        let file = p
            .strip_prefix(root)
            .unwrap()
            .to_string_lossy()
            .replace('\\', "/");
        if let Some(m) = module_of(&file) {
            files.insert(m.clone(), file.clone());
            sources.push((file, m, fs::read_to_string(&p).unwrap()));
        }
    }
    let (mut seen, mut edges) = (BTreeSet::new(), Vec::new());
    for (file, module, src) in &sources {
        for (scope, path, line, declaration) in paths_in(src, module) {
            let Some(abs) = absolute(&scope, &path, &files) else {
                continue;
            };
            // the file of the longest module prefix (the crate root at the least)
            let to = (0..=abs.len())
                .rev()
                .find_map(|n| files.get(&abs[..n]))
                .unwrap()
                .clone();
            if to != *file && seen.insert((file.clone(), to.clone(), declaration)) {
                let (from, path) = (file.clone(), path.join("::"));
                edges.push(Edge {
                    from,
                    to,
                    path,
                    line,
                    declaration,
                });
            }
        }
    }
    edges
}

/// The top-level module of a file (`None` for `lib.rs`).
fn top(file: &str) -> Option<String> {
    module_of(file)?.first().cloned()
}

#[test]
fn imports_follow_the_layers() {
    let mut bad = Vec::new();
    for e in graph() {
        let (Some(a), Some(b)) = (top(&e.from), top(&e.to)) else {
            continue;
        };
        let why = match (layer(&a), layer(&b)) {
            _ if a == b => continue,
            (None, _) => format!("`{a}` has no layer"),
            (_, None) => format!("`{b}` has no layer"),
            (Some(la), Some(lb)) if lb > la => format!("layer {la} `{a}` imports layer {lb} `{b}`"),
            (Some(3), Some(3)) => format!("front end `{a}` imports front end `{b}`"),
            (Some(2), Some(2)) if !SIBLINGS.contains(&(a.as_str(), b.as_str())) => {
                format!("`{a}` may not import its sibling `{b}`")
            }
            _ => continue,
        };
        bad.push(format!("{why}: {e}"));
    }
    assert!(
        bad.is_empty(),
        "{} wrong-way imports:\n{}",
        bad.len(),
        bad.join("\n")
    );
}

#[test]
fn no_import_cycles_between_files() {
    // a module's use of its own submodules is no edge here: they are its parts
    let owns = |e: &Edge| {
        module_of(&e.to)
            .unwrap()
            .starts_with(&module_of(&e.from).unwrap())
    };
    let edges: Vec<Edge> = graph()
        .into_iter()
        .filter(|e| !e.declaration && !owns(e))
        .collect();
    let mut next: BTreeMap<&str, Vec<&str>> = BTreeMap::new();
    for e in &edges {
        next.entry(&e.from).or_default().push(&e.to);
    }
    let reach = |v: &str| {
        let (mut seen, mut todo) = (BTreeSet::new(), vec![v]);
        while let Some(u) = todo.pop() {
            for &w in next.get(u).into_iter().flatten() {
                if seen.insert(w) {
                    todo.push(w);
                }
            }
        }
        seen
    };
    let reach: BTreeMap<&str, BTreeSet<&str>> = next.keys().map(|&v| (v, reach(v))).collect();
    // the strongly connected component of every file on a loop: the files it reaches that reach it
    let cycles: BTreeSet<BTreeSet<&str>> = reach
        .iter()
        .filter(|(v, r)| r.contains(*v))
        .map(|(v, r)| {
            r.iter()
                .copied()
                .filter(|w| reach.get(w).is_some_and(|rw| rw.contains(v)))
                .collect()
        })
        .collect();
    let report: Vec<String> = cycles
        .iter()
        .map(|c| {
            let names: Vec<&str> = c.iter().copied().collect();
            let inside = edges
                .iter()
                .filter(|e| c.contains(e.from.as_str()) && c.contains(e.to.as_str()));
            let lines: Vec<String> = inside.map(|e| format!("    {e}")).collect();
            format!("  {}\n{}", names.join(" <-> "), lines.join("\n"))
        })
        .collect();
    assert!(
        cycles.is_empty(),
        "{} import cycles:\n{}",
        cycles.len(),
        report.join("\n")
    );
}
