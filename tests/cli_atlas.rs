//! `pendulab atlas`: every entry is a command line the parser takes; a subset run writes its
//! figures (real images with a drawn plot area), an index naming each figure with its command,
//! and numbers that the entry's command, run alone, gives again; a non-empty directory is
//! refused.

use std::path::{Path, PathBuf};
use std::process::Command;

use clap::Parser;
use pendulab::cli::atlas::entries::ENTRIES;
use pendulab::cli::atlas::{command_line, pick_numbers};
use pendulab::cli::Cli;
use serde_json::Value;

/// Two cheap entries with numbers, of two different commands.
const CHEAP: [&str; 2] = ["orbit-ihb", "section-period"];

fn pendulab_in(dir: &Path, args: &[&str]) -> std::process::Output {
    Command::new(env!("CARGO_BIN_EXE_pendulab"))
        .current_dir(dir)
        .args(args)
        .output()
        .expect("run pendulab")
}

fn scratch(name: &str) -> PathBuf {
    let dir =
        std::env::temp_dir().join(format!("pendulab-atlas-test-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    dir
}

fn entry(name: &str) -> &'static pendulab::cli::atlas::entries::Entry {
    ENTRIES.iter().find(|e| e.name == name).expect("entry")
}

/// The RGB pixels of a PNG file, with its width and height.
fn decode(path: &Path) -> (Vec<[u8; 3]>, u32, u32) {
    let file = std::fs::File::open(path).expect("open png");
    let mut decoder = png::Decoder::new(std::io::BufReader::new(file));
    decoder.set_transformations(png::Transformations::EXPAND | png::Transformations::STRIP_16);
    let mut reader = decoder.read_info().expect("png header");
    let mut buf = vec![0; reader.output_buffer_size()];
    let info = reader.next_frame(&mut buf).expect("png frame");
    let channels = info.color_type.samples();
    let pixels = buf[..info.buffer_size()]
        .chunks(channels)
        .map(|c| match channels {
            1 | 2 => [c[0], c[0], c[0]],
            _ => [c[0], c[1], c[2]],
        })
        .collect();
    (pixels, info.width, info.height)
}

#[test]
fn every_entry_is_a_command_line_the_parser_takes() {
    let mut names = std::collections::BTreeSet::new();
    for e in ENTRIES {
        assert!(names.insert(e.name), "two entries are named {}", e.name);
        let argv = std::iter::once("pendulab").chain(e.args.iter().copied());
        if let Err(err) = Cli::try_parse_from(argv) {
            panic!("{}: `{}` does not parse: {err}", e.name, command_line(e));
        }
        assert!(
            !e.figures.is_empty() || !e.numbers.is_empty(),
            "{} makes no figure and shows no number",
            e.name
        );
        for f in e.figures {
            assert!(e.args.contains(f), "{}: {f} is not in its command", e.name);
        }
        assert!(
            e.numbers.is_empty() || e.args.contains(&"--json"),
            "{} takes numbers from JSON it does not ask for",
            e.name
        );
    }
    // the paper's methods are all there
    for section in ["§3", "§4", "§5", "§6", "§8", "§§9–12"] {
        assert!(
            ENTRIES.iter().any(|e| e.section.starts_with(section)),
            "no entry of {section}"
        );
    }
}

#[test]
fn a_subset_writes_figures_an_index_and_numbers_its_commands_give_again() {
    let dir = scratch("subset");
    let out = pendulab_in(
        &std::env::temp_dir(),
        &[
            "atlas",
            dir.to_str().unwrap(),
            "--only",
            &CHEAP.join(","),
            "--json",
            "--quiet",
        ],
    );
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let printed: Value = serde_json::from_slice(&out.stdout).expect("--json prints one object");
    let file: Value =
        serde_json::from_str(&std::fs::read_to_string(dir.join("atlas.json")).unwrap()).unwrap();
    assert_eq!(printed, file, "--json prints atlas.json");
    assert_eq!(file["pendulab"], env!("CARGO_PKG_VERSION"));
    let index = std::fs::read_to_string(dir.join("index.md")).expect("index.md");
    let listed = file["entries"].as_array().unwrap();
    assert_eq!(listed.len(), CHEAP.len());
    for (name, item) in CHEAP.iter().zip(listed) {
        let e = entry(name);
        assert_eq!(item["status"], "ok", "{item}");
        assert_eq!(item["command"], command_line(e));
        assert!(
            index.contains(&command_line(e)),
            "index.md lacks {name}'s command"
        );
        for f in e.figures {
            assert!(index.contains(&format!("]({f})")), "index.md lacks {f}");
            let (pixels, w, h) = decode(&dir.join(f));
            assert!(w >= 600 && h >= 400, "{f} is {w}×{h}");
            // the plot area (the middle of the image) holds drawn marks, not one flat colour
            let middle: Vec<[u8; 3]> = pixels
                .iter()
                .enumerate()
                .filter(|(i, _)| {
                    let (x, y) = ((*i as u32) % w, (*i as u32) / w);
                    x > w / 5 && x < 4 * w / 5 && y > h / 5 && y < 4 * h / 5
                })
                .map(|(_, p)| *p)
                .collect();
            let background = middle[0];
            let drawn = middle.iter().filter(|p| **p != background).count();
            assert!(
                drawn > middle.len() / 200,
                "{f}: only {drawn} of {} plot-area pixels drawn",
                middle.len()
            );
        }
        // the entry's command run alone (inside a directory of its own) gives the same numbers
        // and the same figure bytes
        let alone = scratch(&format!("alone-{name}"));
        std::fs::create_dir_all(&alone).unwrap();
        let run = pendulab_in(&alone, e.args);
        assert!(run.status.success(), "{name} alone failed");
        let text = String::from_utf8_lossy(&run.stdout);
        let doc: Value = text
            .lines()
            .rev()
            .find_map(|l| serde_json::from_str(l).ok())
            .expect("its JSON");
        let again = pick_numbers(&doc, e.numbers).expect("its numbers");
        let index_numbers = item["numbers"].as_array().unwrap();
        assert_eq!(again.len(), index_numbers.len());
        assert!(!again.is_empty(), "{name} shows no numbers");
        for (n, m) in again.iter().zip(index_numbers) {
            assert_eq!(m["label"], n.label.as_str());
            assert_eq!(m["value"], n.value, "{name}: {}", n.label);
        }
        for f in e.figures {
            assert_eq!(
                std::fs::read(alone.join(f)).unwrap(),
                std::fs::read(dir.join(f)).unwrap(),
                "{name}: {f} differs when its command runs alone"
            );
        }
        let _ = std::fs::remove_dir_all(&alone);
    }
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn a_non_empty_directory_is_refused_without_force() {
    let dir = scratch("full");
    std::fs::create_dir_all(&dir).unwrap();
    std::fs::write(dir.join("notes.txt"), "mine").unwrap();
    let d = dir.to_str().unwrap();
    let out = pendulab_in(&std::env::temp_dir(), &["atlas", d, "--only", CHEAP[1]]);
    assert_eq!(out.status.code(), Some(1));
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(err.trim().lines().count(), 1, "{err}");
    assert!(err.contains(d) && err.contains("--force"), "{err}");
    let left: Vec<_> = std::fs::read_dir(&dir).unwrap().collect();
    assert_eq!(left.len(), 1, "nothing is written into a refused directory");
    // an unknown entry is a usage error naming it
    let out = pendulab_in(&std::env::temp_dir(), &["atlas", d, "--only", "no-such"]);
    assert_eq!(out.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&out.stderr).contains("no-such"));
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn list_names_every_entry_with_its_command() {
    let out = pendulab_in(&std::env::temp_dir(), &["atlas", "--list"]);
    assert!(out.status.success());
    let text = String::from_utf8_lossy(&out.stdout);
    for e in ENTRIES {
        assert!(text.contains(&command_line(e)), "--list lacks {}", e.name);
    }
    let help = pendulab_in(&std::env::temp_dir(), &["atlas", "--help"]);
    assert!(String::from_utf8_lossy(&help.stdout).contains("Example"));
}

/// The whole atlas (about 16 s on 2 quiet cores): every entry succeeds and every number it
/// names is found in its command's JSON, so a change of a command's JSON that moves a field
/// the index reads fails here rather than in the gallery.
#[test]
fn the_whole_atlas_runs_and_every_entry_finds_its_numbers() {
    let dir = scratch("whole");
    let out = pendulab_in(
        &std::env::temp_dir(),
        &["atlas", dir.to_str().unwrap(), "--json", "--quiet"],
    );
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(out.status.success(), "{stderr}");
    let index: Value = serde_json::from_slice(&out.stdout).expect("atlas --json");
    let entries = index["entries"].as_array().expect("entries");
    assert_eq!(entries.len(), ENTRIES.len());
    for (got, e) in entries.iter().zip(ENTRIES) {
        assert_eq!(got["name"], e.name);
        assert_eq!(got["status"], "ok", "{}: {}", e.name, got);
        for f in e.figures {
            assert!(dir.join(f).is_file(), "{}: no {f}", e.name);
        }
        if !e.numbers.is_empty() {
            let numbers = got["numbers"].as_array().expect("numbers");
            assert!(!numbers.is_empty(), "{}: no numbers", e.name);
        }
    }
    let _ = std::fs::remove_dir_all(&dir);
}
