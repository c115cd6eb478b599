//! Key handling on `App` alone: no terminal, no worker thread. Commands for the worker are read
//! back with `take_commands`.

mod common;

use pendulab::tui::app::{App, AppOptions, Mode};
use pendulab::tui::keys::{Key, KeyTable, GLOBAL_KEYS};
use pendulab::tui::protocol::Command;
use pendulab::tui::speed::Speed;
use pendulab::tui::{basins_view, bifurcation, dashboard, editor, help, picker};
use ratatui::crossterm::event::{KeyCode, KeyEvent, KeyModifiers};

fn app() -> App {
    App::new(common::preset("chaos", &[]), AppOptions::default())
}

fn press(app: &mut App, code: KeyCode) {
    app.handle_key(KeyEvent::new(code, KeyModifiers::NONE));
}

fn chars(app: &mut App, s: &str) {
    for c in s.chars() {
        press(app, KeyCode::Char(c));
    }
}

fn last_params(cmds: &[Command]) -> Option<pendulab::Params> {
    cmds.iter().rev().find_map(|c| match c {
        Command::SetParams(p) => Some(*p),
        _ => None,
    })
}

#[test]
fn select_and_adjust() {
    let mut a = app();
    assert_eq!(a.selected_name(), "gamma");
    press(&mut a, KeyCode::Right);
    assert!((a.params().gamma - 2.11).abs() < 1e-12);
    assert_eq!(a.params().gamma, 2.11, "no float noise");
    // Shift-← and H take ten steps
    a.handle_key(KeyEvent::new(KeyCode::Left, KeyModifiers::SHIFT));
    assert_eq!(a.params().gamma, 2.01);
    press(&mut a, KeyCode::Char('L'));
    assert_eq!(a.params().gamma, 2.11);
    let cmds = a.take_commands();
    assert_eq!(cmds.len(), 3);
    assert_eq!(last_params(&cmds).unwrap().gamma, 2.11);
    // j / ↓ select the next parameter (eta), k / ↑ come back, wrapping at the ends (the last
    // rows are the start state β0, v0, below the model parameters, whose last is j23)
    press(&mut a, KeyCode::Char('j'));
    assert_eq!(a.selected_name(), "eta");
    press(&mut a, KeyCode::Up);
    press(&mut a, KeyCode::Up);
    assert_eq!(a.selected_name(), "v0");
    press(&mut a, KeyCode::Up);
    press(&mut a, KeyCode::Up);
    assert_eq!(a.selected_name(), "j23");
    press(&mut a, KeyCode::Down);
    press(&mut a, KeyCode::Down);
    // ] makes the step of the selected parameter larger, [ smaller
    press(&mut a, KeyCode::Down);
    press(&mut a, KeyCode::Char(']'));
    assert_eq!(a.selected_step(), 0.1);
    press(&mut a, KeyCode::Char('['));
    press(&mut a, KeyCode::Char('['));
    assert_eq!(a.selected_step(), 0.001);
    press(&mut a, KeyCode::Char('h'));
    assert_eq!(a.params().gamma, 2.109);
}

#[test]
fn invalid_step_changes_nothing() {
    let mut a = app();
    // d is 0.2 and must stay below 1: eight big steps up would reach 1.0
    for _ in 0..4 {
        press(&mut a, KeyCode::Char('j'));
    }
    assert_eq!(a.selected_name(), "d");
    press(&mut a, KeyCode::Char(']'));
    for _ in 0..8 {
        press(&mut a, KeyCode::Char('l'));
    }
    assert!(a.params().d < 1.0);
    assert!((a.params().d - 0.9).abs() < 1e-12);
    let msg = a.message().cloned().unwrap();
    assert!(
        msg.error && msg.text.contains("d must be in [0, 1)"),
        "{}",
        msg.text
    );
    assert_eq!(a.take_commands().len(), 7);
}

#[test]
fn type_a_value() {
    let mut a = app();
    press(&mut a, KeyCode::Enter);
    assert!(a.mode() == Mode::Input);
    chars(&mut a, "2.02x"); // the x is ignored
    press(&mut a, KeyCode::Backspace);
    chars(&mut a, "5");
    press(&mut a, KeyCode::Enter);
    assert_eq!(a.mode(), Mode::Dashboard);
    assert_eq!(a.params().gamma, 2.05);
    assert_eq!(last_params(&a.take_commands()).unwrap().gamma, 2.05);
}

#[test]
fn bad_typed_values_change_nothing() {
    let mut a = app();
    let before = *a.params();
    press(&mut a, KeyCode::Enter);
    chars(&mut a, "..");
    press(&mut a, KeyCode::Enter);
    assert!(a.message().unwrap().error);
    assert!(a.message().unwrap().text.contains("not a number"));
    assert!(a.mode() == Mode::Input, "stays open to fix the value");
    press(&mut a, KeyCode::Esc);
    assert_eq!(a.mode(), Mode::Dashboard);
    // a number that breaks a rule: gamma >= 0
    press(&mut a, KeyCode::Enter);
    chars(&mut a, "-1");
    press(&mut a, KeyCode::Enter);
    assert!(a.message().unwrap().text.contains("gamma must be >= 0"));
    press(&mut a, KeyCode::Esc);
    assert_eq!(*a.params(), before);
    assert!(a.take_commands().is_empty());
}

#[test]
fn pause_reset_clear_speed() {
    let mut a = app();
    press(&mut a, KeyCode::Char(' '));
    assert!(a.paused());
    press(&mut a, KeyCode::Char(' '));
    assert!(!a.paused());
    press(&mut a, KeyCode::Char('r'));
    press(&mut a, KeyCode::Char('c'));
    for _ in 0..20 {
        press(&mut a, KeyCode::Char('+'));
    }
    assert_eq!(a.speed(), Speed::Unlimited);
    press(&mut a, KeyCode::Char('-'));
    assert_eq!(a.speed(), Speed::PeriodsPerSecond(5000));
    let cmds = a.take_commands();
    assert_eq!(
        &cmds[..4],
        &[
            Command::SetPaused(true),
            Command::SetPaused(false),
            Command::Reset,
            Command::Clear
        ]
    );
    assert_eq!(
        cmds.last(),
        Some(&Command::SetSpeed(Speed::PeriodsPerSecond(5000)))
    );
}

#[test]
fn preset_switching() {
    let mut a = app();
    press(&mut a, KeyCode::Char('n'));
    assert_eq!(a.preset().name, a.picker().presets()[1]);
    let loaded = pendulab::preset::Preset::load(&a.picker().presets()[1]).unwrap();
    assert_eq!(*a.params(), loaded.params);
    press(&mut a, KeyCode::Char('N'));
    press(&mut a, KeyCode::Char('N'));
    assert_eq!(a.preset().name, *a.picker().presets().last().unwrap());
    // the picker
    press(&mut a, KeyCode::Char('p'));
    assert!(a.mode() == Mode::Picker);
    press(&mut a, KeyCode::Down);
    press(&mut a, KeyCode::Enter);
    assert_eq!(a.preset().name, "chaos");
    let names: Vec<String> = a
        .take_commands()
        .into_iter()
        .map(|c| match c {
            Command::LoadPreset(p) => p.name,
            other => panic!("unexpected {other:?}"),
        })
        .collect();
    assert_eq!(names.len(), 4);
    assert_eq!(names[3], "chaos");
}

#[test]
fn control_keys_send_the_scheme() {
    // the full control key handling is in tests/tui_control.rs; here: the digits reach it
    let mut a = app();
    for (c, scheme) in [('6', "sliding"), ('2', "torque"), ('1', "none")] {
        press(&mut a, KeyCode::Char(c));
        let sent = a.take_commands().into_iter().rev().find_map(|c| match c {
            Command::SetControl(s) => Some(s.scheme.name()),
            _ => None,
        });
        assert_eq!(sent, Some(scheme));
    }
}

#[test]
fn help_quit_and_ctrl_c() {
    let mut a = app();
    press(&mut a, KeyCode::Char('?'));
    assert!(a.mode() == Mode::Help);
    press(&mut a, KeyCode::Esc);
    assert_eq!(a.mode(), Mode::Dashboard);
    assert!(!a.should_quit());
    // in the input line q is not quit, Ctrl-C is
    press(&mut a, KeyCode::Enter);
    press(&mut a, KeyCode::Char('q'));
    assert!(!a.should_quit());
    a.handle_key(KeyEvent::new(KeyCode::Char('c'), KeyModifiers::CONTROL));
    assert!(a.should_quit());
    let mut b = app();
    press(&mut b, KeyCode::Char('q'));
    assert!(b.should_quit());
}

#[test]
fn save_never_overwrites() {
    let dir = std::env::temp_dir().join(format!("pendulab-tui-save-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    let mut a = App::new(
        common::preset("chaos", &[]),
        AppOptions {
            save_dir: dir.clone(),
            ..AppOptions::default()
        },
    );
    press(&mut a, KeyCode::Right);
    press(&mut a, KeyCode::Char('s'));
    press(&mut a, KeyCode::Char('s'));
    let first = dir.join("chaos-saved.toml");
    let second = dir.join("chaos-saved-2.toml");
    assert!(a.message().unwrap().text.contains("chaos-saved-2.toml"));
    for path in [&first, &second] {
        let p = pendulab::preset::Preset::load(path.to_str().unwrap()).unwrap();
        assert_eq!(p.params.gamma, 2.11);
        assert!(
            p.description.contains("gamma 2.1 -> 2.11"),
            "{}",
            p.description
        );
    }
    std::fs::remove_dir_all(&dir).unwrap();
}

/// The description and the keys of every binding of a table.
type Rows = Vec<(&'static str, &'static [Key])>;

fn rows<A: Copy>(table: &KeyTable<A>) -> Rows {
    table
        .bindings
        .iter()
        .map(|b| (b.description, b.keys))
        .collect()
}

/// Every key table of the dashboard with its heading.
fn all_tables() -> Vec<(&'static str, Rows)> {
    vec![
        (dashboard::KEYS.title, rows(&dashboard::KEYS)),
        (basins_view::KEYS.title, rows(&basins_view::KEYS)),
        (bifurcation::KEYS.title, rows(&bifurcation::KEYS)),
        (GLOBAL_KEYS.title, rows(&GLOBAL_KEYS)),
        (editor::INPUT_KEYS.title, rows(&editor::INPUT_KEYS)),
        (picker::KEYS.title, rows(&picker::KEYS)),
        (help::KEYS.title, rows(&help::KEYS)),
    ]
}

#[test]
fn help_and_hints_come_from_the_keymap() {
    // every hint names a key that is in the table, and the help lists every binding
    let help: Vec<String> = help::lines().iter().map(|l| l.to_string()).collect();
    for (title, table) in all_tables() {
        assert!(
            help.iter().any(|l| l == title),
            "{title} missing from the help"
        );
        for (description, _) in table {
            assert!(
                help.iter().any(|l| l.contains(description)),
                "{description} missing from the help"
            );
        }
    }
    assert!(dashboard::KEYS.hints()[0].starts_with("q quit"));
}

fn ev(code: KeyCode, m: KeyModifiers) -> KeyEvent {
    KeyEvent::new(code, m)
}

#[test]
fn ctrl_c_quits_but_c_clears() {
    use dashboard::DashboardAction;
    let c = ev(KeyCode::Char('c'), KeyModifiers::NONE);
    let cc = ev(KeyCode::Char('c'), KeyModifiers::CONTROL);
    assert_eq!(dashboard::action_for(&c), Some(DashboardAction::Clear));
    assert_eq!(GLOBAL_KEYS.action_for(&c), None);
    assert_eq!(
        GLOBAL_KEYS.action_for(&cc),
        Some(pendulab::tui::keys::GlobalAction::Quit)
    );
    // Ctrl-C is not c: it clears nothing on the dashboard and types nothing
    assert_eq!(dashboard::action_for(&cc), None);
    assert_eq!(editor::INPUT_KEYS.action_for(&cc), None);
}

#[test]
fn shift_arrows_and_capitals_take_big_steps() {
    use dashboard::DashboardAction as D;
    use editor::EditorAction as E;
    let sl = ev(KeyCode::Left, KeyModifiers::SHIFT);
    let cap = ev(KeyCode::Char('L'), KeyModifiers::SHIFT);
    assert_eq!(dashboard::action_for(&sl), Some(D::Edit(E::DecreaseBig)));
    assert_eq!(dashboard::action_for(&cap), Some(D::Edit(E::IncreaseBig)));
    let l = ev(KeyCode::Left, KeyModifiers::NONE);
    assert_eq!(dashboard::action_for(&l), Some(D::Edit(E::Decrease)));
    // the scheme keys carry their digit
    let five = ev(KeyCode::Char('5'), KeyModifiers::NONE);
    assert_eq!(dashboard::action_for(&five), Some(D::Edit(E::Scheme(5))));
}

#[test]
fn every_key_is_bound_once_per_table() {
    for (title, table) in all_tables() {
        let mut seen = Vec::new();
        for (_, keys) in table {
            for k in keys {
                assert!(!seen.contains(k), "{k:?} bound twice in {title}");
                seen.push(*k);
            }
        }
    }
}

#[test]
fn one_marker_and_one_cursor_with_a_control_parameter_selected() {
    let mut a = app();
    a.resize(120, 40);
    press(&mut a, KeyCode::Char('2'));
    // ↑ from the first model parameter wraps to the last control parameter
    press(&mut a, KeyCode::Up);
    assert!(a.editor().control_selected().is_some());
    // the panel's rows are those with a step (±); the status bar's ▶ says "running"
    let marked = |s: &str| {
        s.lines()
            .filter(|l| l.contains('±'))
            .map(|l| l.matches('▶').count())
            .sum::<usize>()
    };
    let s = common::screen(&a, 120, 40);
    assert_eq!(marked(&s), 1, "{s}");
    press(&mut a, KeyCode::Enter);
    chars(&mut a, "7");
    let s = common::screen(&a, 120, 40);
    assert_eq!(marked(&s), 1, "{s}");
    // the panel row and the status line's prompt, never a model row too
    let panel_rows = s
        .lines()
        .filter(|l| l.contains("7_") && l.contains('▶'))
        .count();
    assert_eq!(panel_rows, 1, "{s}");
    assert!(!s.contains("▶γ"), "{s}");
}

#[test]
fn u_undoes_and_ctrl_r_redoes_parameter_changes() {
    let mut a = app();
    press(&mut a, KeyCode::Char('u'));
    assert!(a.message().unwrap().text.starts_with("nothing to undo"));
    press(&mut a, KeyCode::Right); // gamma 2.1 -> 2.11
    press(&mut a, KeyCode::Char('z')); // d 0.2 -> 0
    assert_eq!((a.params().gamma, a.params().d), (2.11, 0.0));
    a.take_commands();
    press(&mut a, KeyCode::Char('u'));
    assert_eq!((a.params().gamma, a.params().d), (2.11, 0.2));
    let text = a.message().unwrap().text.clone();
    assert!(text.starts_with("undid d 0.2 -> 0"), "{text}");
    assert!(
        text.contains("history: gamma 2.1 -> 2.11 · 1 to redo"),
        "{text}"
    );
    // the worker gets the parameters undone to
    assert_eq!(last_params(&a.take_commands()).unwrap().d, 0.2);
    press(&mut a, KeyCode::Char('u'));
    assert_eq!(a.params().gamma, 2.1);
    let redo = KeyEvent::new(KeyCode::Char('r'), KeyModifiers::CONTROL);
    a.handle_key(redo);
    assert_eq!(a.params().gamma, 2.11);
    assert!(a
        .message()
        .unwrap()
        .text
        .starts_with("redid gamma 2.1 -> 2.11"));
    // a new change forgets what could be redone
    press(&mut a, KeyCode::Left);
    a.handle_key(redo);
    assert!(a.message().unwrap().text.starts_with("nothing to redo"));
    assert_eq!((a.params().gamma, a.params().d), (2.1, 0.2));
    // Ctrl-R is not r: the state was not reset
    assert!(!a.take_commands().contains(&Command::Reset));
}
