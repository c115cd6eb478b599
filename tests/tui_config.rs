//! The dashboard's configuration file: every key changes the setting it names (a flag beats
//! it), a bad key or value is reported at its file:line:col with exit status 1, and a user
//! preset of its folder appears in the picker, marked, and loads (by the picker and by name).
//! Every file here is a temporary one: the suite never reads the user's configuration.

mod common;

use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};

use common::{insta_settings, screen};
use pendulab::tui::app::{App, AppOptions};
use pendulab::tui::config::Config;
use pendulab::tui::export::ImageFormat;
use pendulab::tui::launch::{load_preset, settings, LaunchArgs};
use pendulab::tui::speed::Speed;
use ratatui::crossterm::event::{KeyCode, KeyEvent, KeyModifiers};
use ratatui::style::Color;

fn temp_dir(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("pendulab-config-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

fn args(fps: Option<u32>, ascii: bool, mouse: bool) -> LaunchArgs {
    LaunchArgs {
        preset: "chaos".into(),
        sets: Vec::new(),
        fps,
        ascii,
        mouse,
        config: None,
        bench: None,
        json: false,
    }
}

fn write(dir: &Path, name: &str, text: &str) -> PathBuf {
    let p = dir.join(name);
    std::fs::write(&p, text).unwrap();
    p
}

const FULL: &str = r#"# every key
fps = 12
ascii = true
colours = false
mouse = false
speed = "max"
export_dir = "exports"
export_format = "svg"
presets_dir = "mine"
"#;

#[test]
fn every_key_changes_its_setting_and_flags_win() {
    let dir = temp_dir("keys");
    let file = write(&dir, "config.toml", FULL);
    let c = Config::read(&file).unwrap();
    let s = settings(&args(None, false, true), &c, false);
    assert_eq!(s.fps, 12);
    assert!(s.ascii);
    assert!(!s.mouse);
    assert_eq!(s.speed, Speed::Unlimited);
    assert!(!s.app.colours);
    assert_eq!(s.app.export_dir, Some(dir.join("exports")));
    assert_eq!(s.app.export_format, ImageFormat::Svg);
    assert_eq!(c.presets_folder(), Some(dir.join("mine")));
    // without a file: the built-in defaults
    let d = settings(&args(None, false, true), &Config::default(), false);
    assert_eq!(
        (d.fps, d.ascii, d.mouse, d.speed),
        (30, false, true, Speed::PeriodsPerSecond(500))
    );
    assert!(d.app.colours && d.app.export_dir.is_none());
    assert_eq!(d.app.export_format, ImageFormat::Png);
    // a flag beats the file
    let f = settings(&args(Some(40), false, true), &c, false);
    assert_eq!(f.fps, 40);
    let speed = write(&dir, "speed.toml", "speed = 50\ncolours = true\n");
    let c = Config::read(&speed).unwrap();
    let s = settings(&args(None, true, false), &c, false);
    assert!(s.ascii && !s.mouse);
    assert_eq!(s.speed, Speed::PeriodsPerSecond(50));
    // NO_COLOR beats colours = true
    assert!(!settings(&args(None, false, true), &c, true).app.colours);
}

#[test]
fn colours_off_draws_every_cell_in_the_terminals_colours() {
    let dir = temp_dir("colours");
    let c = Config::read(&write(&dir, "config.toml", "colours = false\n")).unwrap();
    let s = settings(&args(None, false, true), &c, false);
    let app = common::app_after("chaos", &[], 200, s.app);
    let mut t = ratatui::Terminal::new(ratatui::backend::TestBackend::new(120, 40)).unwrap();
    t.draw(|f| f.render_widget(&app, f.area())).unwrap();
    let buf = t.backend().buffer();
    assert!(buf
        .content()
        .iter()
        .all(|c| c.fg == Color::Reset && c.bg == Color::Reset));
    // the same App in colour has colours
    let coloured = common::app_after("chaos", &[], 200, AppOptions::default());
    t.draw(|f| f.render_widget(&coloured, f.area())).unwrap();
    assert!(t
        .backend()
        .buffer()
        .content()
        .iter()
        .any(|c| c.fg != Color::Reset));
}

#[test]
fn bad_keys_and_values_are_reported_at_their_place() {
    let dir = temp_dir("bad");
    let cases = [
        (
            "unknown.toml",
            "fps = 10\n\nfsp = 20\n",
            ":3:1: unknown key `fsp`",
        ),
        ("value.toml", "ascii = \"yes\"\n", ":1:9: ascii:"),
        (
            "fps.toml",
            "fps = 0\n",
            ":1:7: fps must be a whole number from 1 to 240",
        ),
        (
            "speed.toml",
            "speed = 7\n",
            ":1:9: speed must be one of 1, 2, 5",
        ),
        (
            "format.toml",
            "export_format = \"gif\"\n",
            ":1:17: export_format must be",
        ),
    ];
    for (name, text, want) in cases {
        let file = write(&dir, name, text);
        let e = Config::read(&file).unwrap_err().to_string();
        assert!(
            e.starts_with(&format!("{}{want}", file.display())),
            "{name}: {e}"
        );
        // the command line: exit status 1 with the same message, before the terminal check
        for via_env in [false, true] {
            let mut cmd = Command::new(env!("CARGO_BIN_EXE_pendulab"));
            if via_env {
                cmd.env("PENDULAB_CONFIG", &file).arg("tui");
            } else {
                cmd.env("PENDULAB_CONFIG", "/dev/null")
                    .args(["tui", "--config"])
                    .arg(&file);
            }
            let out = cmd
                .stdin(Stdio::null())
                .stdout(Stdio::piped())
                .stderr(Stdio::piped())
                .output()
                .unwrap();
            assert_eq!(out.status.code(), Some(1), "{name}");
            let err = String::from_utf8_lossy(&out.stderr);
            assert!(
                err.contains(want) && err.lines().count() == 1,
                "{name}: {err}"
            );
        }
    }
    let missing = dir.join("none.toml");
    let e = Config::read(&missing).unwrap_err().to_string();
    assert!(e.starts_with("cannot read the configuration file "), "{e}");
}

#[test]
fn a_user_preset_appears_in_the_picker_and_loads() {
    let dir = temp_dir("presets");
    std::fs::create_dir_all(dir.join("presets")).unwrap();
    let chaos = std::fs::read_to_string(concat!(env!("CARGO_MANIFEST_DIR"), "/presets/chaos.toml"))
        .unwrap();
    let mine: String = chaos
        .lines()
        .map(|l| {
            if l.starts_with("description") {
                "description = \"my period-doubling start, gamma 1.98\"".to_string()
            } else if l.starts_with("gamma") {
                "gamma = 1.98".to_string()
            } else {
                l.to_string()
            }
        })
        .collect::<Vec<_>>()
        .join("\n");
    write(&dir.join("presets"), "my-cascade.toml", &mine);
    let c = Config::read(&write(&dir, "config.toml", "")).unwrap();
    let s = settings(&args(None, false, true), &c, false);
    assert_eq!(s.app.user_presets.len(), 1);
    let mut app = App::new(common::preset("chaos", &[]), s.app);
    app.handle_key(KeyEvent::new(KeyCode::Char('p'), KeyModifiers::NONE));
    let text = screen(&app, 120, 40);
    assert!(
        text.contains("my-cascade") && text.contains("user"),
        "{text}"
    );
    insta_settings().bind(|| insta::assert_snapshot!("picker_user_preset_120x40", text));
    // ↑ from chaos wraps to the last entry: the user preset
    let n = app.picker().presets().len();
    for _ in 0..n - 1 {
        app.handle_key(KeyEvent::new(KeyCode::Down, KeyModifiers::NONE));
    }
    app.handle_key(KeyEvent::new(KeyCode::Enter, KeyModifiers::NONE));
    assert_eq!(app.preset().name, "my-cascade");
    assert_eq!(app.params().gamma, 1.98);
    // and by name, as `pendulab tui --preset my-cascade` loads it
    let p = load_preset("my-cascade", &c).unwrap();
    assert_eq!(p.params.gamma, 1.98);
    // a bundled name stays the bundled preset
    assert_eq!(load_preset("chaos", &c).unwrap().params.gamma, 2.1);
}
