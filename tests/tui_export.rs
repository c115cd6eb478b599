//! `E` exports what the view shows: driven by keys on an App fed by the worker's synchronous
//! step function, into a temporary export directory. The files must exist, the figures
//! decode, the tables parse with the command line's columns, the section rows lie on the
//! trajectory rows at the same τ, and the preset loads back with the dashboard's parameters.

mod common;

use std::path::{Path, PathBuf};
use std::sync::Mutex;
use std::time::Duration;

use pendulab::analysis::bifurcation::run_sweep;
use pendulab::basins::{compute_basins, Grid, Timing};
use pendulab::preset::Preset;
use pendulab::tui::app::{App, AppOptions, Mode};
use pendulab::tui::basins_map::{settings, MapKey};
use pendulab::tui::protocol::Command;
use pendulab::tui::worker::Worker;
use ratatui::crossterm::event::{KeyCode, KeyEvent, KeyModifiers};

fn press(app: &mut App, code: KeyCode) {
    app.handle_key(KeyEvent::new(code, KeyModifiers::NONE));
}

/// A fresh, empty directory for one test.
fn temp_dir(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("pendulab-export-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

fn options(dir: &Path) -> AppOptions {
    AppOptions {
        export_dir: Some(dir.to_path_buf()),
        background_sweeps: false,
        ..AppOptions::default()
    }
}

/// Press `E`, wait for the job, and return the one folder it made (checking the message
/// names it).
fn export(app: &mut App, dir: &Path) -> PathBuf {
    press(app, KeyCode::Char('E'));
    assert!(app.wait_background(Duration::from_secs(60)), "export hung");
    let folders: Vec<PathBuf> = std::fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap().path())
        .collect();
    assert_eq!(folders.len(), 1, "{folders:?}");
    let folder = folders[0].clone();
    let name = folder.file_name().unwrap().to_string_lossy().into_owned();
    let preset = app.preset().name.clone();
    assert!(
        name.starts_with(&format!("pendulab-{preset}-")) && name.len() == preset.len() + 25,
        "{name}"
    );
    let msg = app.message().expect("a message").text.clone();
    assert!(
        msg.contains(&folder.display().to_string()) && msg.starts_with("exported "),
        "{msg}"
    );
    folder
}

/// Decode a PNG: its size and its provenance text chunk.
fn decode_png(path: &Path) -> ((u32, u32), String) {
    let decoder = png::Decoder::new(std::io::BufReader::new(std::fs::File::open(path).unwrap()));
    let mut reader = decoder.read_info().unwrap();
    let mut buf = vec![0; reader.output_buffer_size()];
    reader.next_frame(&mut buf).unwrap();
    let info = reader.info();
    let prov = info
        .uncompressed_latin1_text
        .iter()
        .find(|t| t.keyword == "pendulab-provenance")
        .map(|t| t.text.clone())
        .unwrap_or_default();
    ((info.width, info.height), prov)
}

/// A CSV: its comment line, its header and its rows of numbers (empty cells as NaN).
fn read_csv(path: &Path) -> (String, String, Vec<Vec<f64>>) {
    let text = std::fs::read_to_string(path).unwrap();
    let mut lines = text.lines();
    let comment = lines.next().unwrap().to_string();
    let header = lines.next().unwrap().to_string();
    let width = header.split(',').count();
    let rows = lines
        .map(|l| {
            let r: Vec<f64> = l
                .split(',')
                .map(|c| {
                    if c.is_empty() {
                        f64::NAN
                    } else {
                        c.parse().unwrap_or_else(|_| panic!("{c:?} in {l:?}"))
                    }
                })
                .collect();
            assert_eq!(r.len(), width, "{l}");
            r
        })
        .collect();
    (comment, header, rows)
}

#[test]
fn the_dashboard_exports_its_panes_and_the_preset_round_trips() {
    let dir = temp_dir("dashboard");
    let mut app = common::app_after("chaos", &[], 700, options(&dir));
    // a change the preset must carry
    press(&mut app, KeyCode::Right);
    let gamma = app.params().gamma;
    assert!((gamma - 2.11).abs() < 1e-12);
    let folder = export(&mut app, &dir);
    for f in [
        "phase.png",
        "section.png",
        "spectrum.png",
        "exponents.png",
        "chaos.toml",
    ] {
        assert!(folder.join(f).is_file(), "{f} missing");
    }
    let (size, prov) = decode_png(&folder.join("phase.png"));
    assert_eq!(size, (1000, 700));
    let prov: serde_json::Value = serde_json::from_str(&prov).unwrap();
    assert_eq!(prov["preset"], "chaos");
    assert_eq!(prov["parameters"]["gamma"], gamma);
    assert_eq!(prov["changed"][0]["key"], "gamma");

    let (comment, header, phase) = read_csv(&folder.join("phase.csv"));
    assert!(comment.starts_with("# pendulab ") && comment.contains("preset=chaos"));
    assert!(comment.contains("gamma=2.11"), "{comment}");
    assert_eq!(header, "tau,beta,v");
    assert_eq!(phase.len(), app.live().traces().phase.len());
    let (_, header, section) = read_csv(&folder.join("section.csv"));
    assert_eq!(header, "k,tau,beta,v");
    assert!(section.len() > 100);
    // consecutive section points one section period apart, the newest at the live τ
    let ts = app.section_period();
    assert!(section.windows(2).all(|w| w[1][0] == w[0][0] + 1.0));
    assert!(section
        .windows(2)
        .all(|w| (w[1][1] - w[0][1] - ts).abs() < 1e-6));
    assert!((section.last().unwrap()[1] - app.live().tau()).abs() < 1e-6);
    // where a trajectory sample falls at a section point's τ, it is the same state
    let mut matched = 0;
    for s in &section {
        if let Some(p) = phase.iter().find(|p| (p[0] - s[1]).abs() < 1e-6) {
            assert!(
                (p[1] - s[2]).abs() < 1e-9 && (p[2] - s[3]).abs() < 1e-9,
                "{p:?} {s:?}"
            );
            matched += 1;
        }
    }
    assert!(matched > 10, "only {matched} section points on the samples");
    let (_, header, spectrum) = read_csv(&folder.join("spectrum.csv"));
    assert_eq!(header, "frequency_over_eta,power_db");
    assert!(spectrum.len() > 100 && spectrum.windows(2).all(|w| w[1][0] > w[0][0]));
    let (_, header, exps) = read_csv(&folder.join("exponents.csv"));
    assert_eq!(header, "periods,lambda1,lambda2,sum");
    // λ1 + λ2 = −c holds for the running values written, as in the pane
    let c = app.params().c;
    let last = exps.last().unwrap();
    assert!((last[1] + last[2] - last[3]).abs() < 1e-9);
    assert!((last[3] + c).abs() < 0.01, "sum {} vs −c {}", last[3], -c);

    let back = Preset::load(folder.join("chaos.toml").to_str().unwrap()).unwrap();
    assert_eq!(back.params, *app.params());
    assert_eq!(back.x0, app.editor().start());
    assert_eq!(back.run, app.preset().run);
}

#[test]
fn many_trajectories_export_every_trajectory() {
    let dir = temp_dir("multi");
    let p = common::preset("basins-coexisting", &[]);
    let mut w = Worker::new(p.clone(), common::config()).unwrap();
    let mut app = App::new(p, options(&dir));
    press(&mut app, KeyCode::Char('m'));
    for c in app.take_commands() {
        w.apply(c);
    }
    for x in [[-2.1, -2.2], [0.6, 2.2]] {
        w.apply(Command::MultiAdd(x));
    }
    for _ in 0..4 {
        w.step_periods(60);
        app.apply(w.take_snapshot());
    }
    let lanes = app.live().traces().multi.lanes.len();
    assert_eq!(lanes, 3);
    let folder = export(&mut app, &dir);
    for l in &app.live().traces().multi.lanes {
        let n = l.id + 1;
        for f in [format!("phase-{n}.png"), format!("section-{n}.png")] {
            assert!(folder.join(&f).is_file(), "{f} missing");
        }
        let (_, header, rows) = read_csv(&folder.join(format!("phase-{n}.csv")));
        assert_eq!(header, "tau,beta,v");
        assert_eq!(rows.len(), l.phase.len());
        // the rows are this trajectory's: its newest sample is its current state
        let last = rows.last().unwrap();
        assert!(
            (last[2] - l.state[1]).abs() < 1e-9,
            "{last:?} {:?}",
            l.state
        );
    }
}

#[test]
fn the_basin_view_exports_its_map() {
    let dir = temp_dir("basins");
    let p = common::preset("chaos", &["gamma=0", "d=0", "c=3", "rho=1.5"]);
    let mut app = App::new(p.clone(), options(&dir));
    app.resize(48, 16);
    let key = MapKey::new(&p, p.params);
    let full = key.full_window();
    let grid = Grid {
        n_beta: 40,
        n_v: 30,
    };
    let s = settings(full, full, grid, p.run.steps_per_period);
    let mut map = compute_basins(&key.rk4().unwrap(), p.run.section, &s).unwrap();
    map.timing = Timing::default();
    app.basins_mut().show_map(&p, p.params, map.clone());
    press(&mut app, KeyCode::Char('B'));
    assert_eq!(app.mode(), Mode::Basins);
    let folder = export(&mut app, &dir);
    assert_eq!(decode_png(&folder.join("basins.png")).0, (1000, 700));
    let (_, header, _) = {
        // the attractor column is a word: read the header and count the rows only
        let text = std::fs::read_to_string(folder.join("basins.csv")).unwrap();
        let mut l = text.lines();
        let c = l.next().unwrap().to_string();
        let h = l.next().unwrap().to_string();
        let rows: Vec<String> = l.map(str::to_string).collect();
        assert_eq!(rows.len(), 40 * 30);
        // every cell's label is the map's
        for (c, r) in rows.iter().enumerate() {
            let label: i64 = r.split(',').nth(4).unwrap().parse().unwrap();
            let want = map.labels[c];
            assert_eq!(label, if want == u32::MAX { -1 } else { want as i64 });
        }
        (c, h, rows)
    };
    assert_eq!(
        header,
        "i,j,beta,v,label,attractor,steps,boundary,confidence"
    );
    assert!(folder.join("chaos.toml").is_file());
}

#[test]
fn the_bifurcation_view_exports_its_diagram() {
    let dir = temp_dir("bifurcation");
    let mut app = App::new(common::preset("chaos", &[]), options(&dir));
    press(&mut app, KeyCode::Char('D'));
    assert_eq!(app.mode(), Mode::Bifurcation);
    // a few of the view's columns, computed here
    let mut spec = app.bifurcation().unwrap().spec().cloned().unwrap();
    spec.values.truncate(6);
    let got = Mutex::new(Vec::new());
    run_sweep(&spec, |c| got.lock().unwrap().push(c.clone()), None).unwrap();
    let columns = got.into_inner().unwrap();
    let view = app.bifurcation_mut().unwrap();
    for c in &columns {
        view.accept(c);
    }
    let folder = export(&mut app, &dir);
    assert!(folder.join("bifurcation.png").is_file());
    let (_, header, rows) = read_csv(&folder.join("bifurcation.csv"));
    assert_eq!(header, "gamma,beta,v");
    let points: usize = columns.iter().map(|c| c.points.len()).sum();
    assert_eq!(rows.len(), points);
    assert!(rows
        .iter()
        .all(|r| spec.values.contains(&r[0]) && r[1].abs() <= std::f64::consts::PI));
}

#[test]
fn an_unwritable_export_directory_is_a_message() {
    let dir = temp_dir("unwritable");
    // a file where the directory should be
    let file = dir.join("not-a-directory");
    std::fs::write(&file, "").unwrap();
    let mut app = common::app_after("chaos", &[], 50, options(&file));
    press(&mut app, KeyCode::Char('E'));
    assert!(app.wait_background(Duration::from_secs(30)));
    let m = app.message().expect("a message");
    assert!(
        m.text
            .starts_with("export failed: cannot create the folder ")
            && m.text.contains("not-a-directory"),
        "{}",
        m.text
    );
    assert!(!app.should_quit());
}
