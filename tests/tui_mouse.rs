//! Choosing the initial state: β0 and v0 as rows of the parameter panel, and a mouse click on
//! the phase portrait or the Poincaré pane, read back through the same layout the panes are
//! drawn with. Mouse events go through the same `Event` type as keys.

mod common;

use std::f64::consts::PI;

use pendulab::tui::app::{App, AppOptions, Mode};
use pendulab::tui::job::Event;
use pendulab::tui::protocol::Command;
use ratatui::crossterm::event::{
    KeyCode, KeyEvent, KeyModifiers, MouseButton, MouseEvent, MouseEventKind,
};

const W: u16 = 120;
const H: u16 = 40;

fn app() -> App {
    let mut a = common::app_after("chaos", &[], 300, AppOptions::default());
    a.handle_event(Event::Resize(W, H));
    a.take_commands();
    a
}

fn press(app: &mut App, code: KeyCode) {
    app.handle_event(Event::Key(KeyEvent::new(code, KeyModifiers::NONE)));
}

fn click(app: &mut App, kind: MouseEventKind, column: u16, row: u16) {
    app.handle_event(Event::Mouse(MouseEvent {
        kind,
        column,
        row,
        modifiers: KeyModifiers::NONE,
    }));
}

fn left_click(app: &mut App, column: u16, row: u16) {
    click(app, MouseEventKind::Down(MouseButton::Left), column, row);
}

fn starts(cmds: &[Command]) -> Vec<[f64; 2]> {
    cmds.iter()
        .filter_map(|c| match c {
            Command::ResetTo(x) => Some(*x),
            _ => None,
        })
        .collect()
}

/// The drawn axes of the pane whose top-left corner is at (`x0`, `y0`) on `screen`: the axis
/// corner '└' (column, row), the column of the β label "0" under it, the row of the v label
/// "0" left of it, and the graph's width and height in cells.
struct DrawnAxes {
    beta_zero_col: usize,
    v_zero_row: usize,
    width: usize,
    height: usize,
}

fn drawn_axes(screen: &str, x0: usize, y0: usize, x1: usize) -> DrawnAxes {
    let rows: Vec<Vec<char>> = screen.lines().map(|l| l.chars().collect()).collect();
    let (corner_row, corner_col) = (y0..rows.len())
        .find_map(|r| (x0..x1).find(|&c| rows[r][c] == '└').map(|c| (r, c)))
        .expect("an axis corner in the pane");
    let labels = &rows[corner_row + 1];
    let right = (corner_col + 1..x1)
        .find(|&c| rows[corner_row][c] != '─')
        .unwrap_or(x1);
    let beta_zero_col = (corner_col + 2..right - 1)
        .find(|&c| labels[c] == '0' && labels[c - 1] == ' ' && labels[c + 1] == ' ')
        .expect("the β label 0 under the axis");
    let v_zero_row = (y0 + 1..corner_row)
        .find(|&r| rows[r][corner_col] == '│' && rows[r][corner_col - 1] == '0')
        .expect("the v label 0 left of the axis");
    DrawnAxes {
        beta_zero_col,
        v_zero_row,
        width: right - corner_col - 1,
        height: corner_row - (y0 + 1),
    }
}

#[test]
fn a_click_on_the_portrait_starts_from_the_state_drawn_there() {
    let mut a = app();
    let screen = common::screen(&a, W, H);
    // the phase portrait is the top-left pane: columns 0 .. half of the plots (120 − 34 panel)
    let axes = drawn_axes(&screen, 0, 0, (W as usize - 34) / 2);
    left_click(&mut a, axes.beta_zero_col as u16, axes.v_zero_row as u16);
    let started = starts(&a.take_commands());
    assert_eq!(started.len(), 1, "one new trajectory");
    let [beta, v] = started[0];
    // where the labels say β = 0 and v = 0, within a cell (and the label's own rounding)
    let cell_beta = 2.0 * PI / axes.width as f64;
    assert!(
        beta.abs() <= 1.5 * cell_beta,
        "β = {beta}, cell {cell_beta}"
    );
    let vmax = a
        .live()
        .traces()
        .phase
        .iter()
        .map(|p| p.1.abs())
        .fold(0.5, f64::max);
    let cell_v = 2.0 * 2.5 * vmax / axes.height as f64;
    assert!(v.abs() <= 1.5 * cell_v, "v = {v}, cell {cell_v}");
    // the panel shows the state started from
    assert_eq!(a.editor().start(), [beta, v]);
    assert!(a.message().unwrap().text.contains("phase portrait"));
    // further right is larger β, further up larger v
    left_click(
        &mut a,
        axes.beta_zero_col as u16 + 5,
        axes.v_zero_row as u16 - 3,
    );
    let [b2, v2] = starts(&a.take_commands())[0];
    assert!(b2 > beta && v2 > v, "({b2}, {v2}) after ({beta}, {v})");
}

#[test]
fn a_click_on_the_section_starts_there_and_elsewhere_does_nothing() {
    let mut a = app();
    let screen = common::screen(&a, W, H);
    let half = (W as usize - 34) / 2;
    let axes = drawn_axes(&screen, half, 0, 2 * half);
    left_click(&mut a, axes.beta_zero_col as u16, axes.v_zero_row as u16);
    let started = starts(&a.take_commands());
    assert_eq!(started.len(), 1);
    assert!(started[0][0].abs() <= 1.5 * 2.0 * PI / axes.width as f64);
    assert!(a.message().unwrap().text.contains("Poincaré"));
    // the panel, the spectrum pane, a right click, a release: nothing
    left_click(&mut a, W - 5, 5);
    left_click(&mut a, 10, H - 8);
    click(&mut a, MouseEventKind::Down(MouseButton::Right), 20, 8);
    click(&mut a, MouseEventKind::Up(MouseButton::Left), 20, 8);
    assert!(a.take_commands().is_empty());
    // under the help, and in the basin view, a click is not a new start
    press(&mut a, KeyCode::Char('?'));
    assert_eq!(a.mode(), Mode::Help);
    left_click(&mut a, axes.beta_zero_col as u16, axes.v_zero_row as u16);
    assert!(starts(&a.take_commands()).is_empty());
}

#[test]
fn beta0_and_v0_are_rows_of_the_panel() {
    let mut a = app();
    let x0 = a.editor().start();
    // below the twelve model parameters
    for _ in 0..12 {
        press(&mut a, KeyCode::Down);
    }
    assert_eq!(a.selected_name(), "beta0");
    press(&mut a, KeyCode::Enter);
    for c in "1.5".chars() {
        press(&mut a, KeyCode::Char(c));
    }
    press(&mut a, KeyCode::Enter);
    assert_eq!(starts(&a.take_commands()), vec![[1.5, x0[1]]]);
    assert!(common::screen(&a, W, H).contains("β0"));
    // a step on v0 starts again from the new (β0, v0)
    press(&mut a, KeyCode::Down);
    assert_eq!(a.selected_name(), "v0");
    press(&mut a, KeyCode::Right);
    let step = a.selected_step();
    assert_eq!(starts(&a.take_commands()), vec![[1.5, x0[1] + step]]);
    // out of the registry's range: refused, naming the field, nothing sent
    press(&mut a, KeyCode::Enter);
    for c in "1e9".chars() {
        press(&mut a, KeyCode::Char(c));
    }
    press(&mut a, KeyCode::Enter);
    assert!(a.take_commands().is_empty());
    let m = a.message().unwrap().text.clone();
    assert!(m.contains("v0") && m.contains("nothing changed"), "{m}");
    press(&mut a, KeyCode::Esc);
    // r returns to the preset's initial condition, and the panel says so
    press(&mut a, KeyCode::Char('r'));
    assert_eq!(a.editor().start(), x0);
}
