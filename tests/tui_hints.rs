//! Every view's hint bar against its key table: each key a hint names is a key of the table
//! of the component that has the keyboard, and pressing it on a fresh App in that view changes
//! something (the App's state, the commands for the worker or the screen), unless the table
//! below documents it as doing nothing there.

mod common;

use common::screen;
use pendulab::basins::{compute_basins, BasinMap, Grid, Timing};
use pendulab::tui::app::{App, AppOptions, Mode};
use pendulab::tui::basins_map::{settings, MapKey};
use pendulab::tui::keys::{Key, KeyTable};
use pendulab::tui::{basins_view, bifurcation, dashboard, editor, fullscreen, help, picker};
use ratatui::crossterm::event::{KeyCode, KeyEvent, KeyModifiers};

/// The views a user can be in, each with its key table.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum View {
    Dashboard,
    Input,
    Help,
    HelpSearch,
    Picker,
    Basins,
    Bifurcation,
    Fullscreen,
}

const VIEWS: [View; 8] = [
    View::Dashboard,
    View::Input,
    View::Help,
    View::HelpSearch,
    View::Picker,
    View::Basins,
    View::Bifurcation,
    View::Fullscreen,
];

/// Hinted keys that change nothing on a fresh App in that view, and why.
const NO_OPS: &[(View, &str, &str)] = &[
    (View::Help, "↑", "the help opens at the top"),
    (View::Help, "PgUp", "the help opens at the top"),
    (View::Basins, "-", "the map opens on the full window"),
    (View::Basins, "0", "the map opens on the full window"),
    (View::Fullscreen, "0", "the pane opens at its own ranges"),
    (
        View::Bifurcation,
        "←",
        "γ = 0 is the range's lowest value: the cursor starts on the first column",
    ),
];

/// The split parameters of docs/model.md §4 (two tilted equilibria), whose small basin map
/// is computed once and shown by every fresh basin view.
const SPLIT: &[&str] = &["gamma=0", "d=0", "c=3", "rho=1.5"];

fn split_map() -> BasinMap {
    let p = common::preset("chaos", SPLIT);
    let key = MapKey::new(&p, p.params);
    let full = key.full_window();
    let grid = Grid {
        n_beta: 40,
        n_v: 30,
    };
    let s = settings(full, full, grid, p.run.steps_per_period);
    let mut map = compute_basins(&key.rk4().unwrap(), p.run.section, &s).unwrap();
    map.timing = Timing::default();
    map
}

fn event(k: Key) -> KeyEvent {
    let mut m = KeyModifiers::NONE;
    if k.ctrl {
        m |= KeyModifiers::CONTROL;
    }
    if k.shift {
        m |= KeyModifiers::SHIFT;
    }
    KeyEvent::new(k.code, m)
}

fn press(app: &mut App, code: KeyCode) {
    app.handle_key(KeyEvent::new(code, KeyModifiers::NONE));
}

/// Where `s` of these tests writes its presets.
fn save_dir() -> std::path::PathBuf {
    std::env::temp_dir().join(format!("pendulab-tui-hints-{}", std::process::id()))
}

/// A fresh App in `view` (sweeps fed by hand, the basin map already computed, presets saved
/// into [`save_dir`]).
fn fresh(view: View, map: &BasinMap) -> App {
    let p = common::preset("chaos", SPLIT);
    let mut a = App::new(
        p.clone(),
        AppOptions {
            background_sweeps: false,
            save_dir: save_dir(),
            ..AppOptions::default()
        },
    );
    // the small screen the map's 40×30 grid was made for (one cell per cursor step)
    a.resize(48, 16);
    a.basins_mut().show_map(&p, p.params, map.clone());
    match view {
        View::Dashboard => {}
        View::Input => press(&mut a, KeyCode::Enter),
        View::Help => press(&mut a, KeyCode::Char('?')),
        View::HelpSearch => {
            press(&mut a, KeyCode::Char('?'));
            for c in "/basin".chars() {
                press(&mut a, KeyCode::Char(c));
            }
        }
        View::Picker => press(&mut a, KeyCode::Char('p')),
        View::Basins => press(&mut a, KeyCode::Char('B')),
        View::Bifurcation => press(&mut a, KeyCode::Char('D')),
        View::Fullscreen => press(&mut a, KeyCode::F(1)),
    }
    a.take_commands();
    a
}

/// The key tables of `view` as (key, label) lists and its hint labels: the tables' types
/// differ, so each is reduced to what the check needs.
fn keys_and_hints<A: Copy>(t: &KeyTable<A>) -> (Vec<(Key, String)>, Vec<String>, Vec<String>) {
    let keys = t
        .bindings
        .iter()
        .flat_map(|b| b.keys.iter().map(|k| (*k, k.label())))
        .collect();
    let labels = t
        .bindings
        .iter()
        .filter_map(|b| b.label)
        .map(str::to_string);
    let hint_labels = t
        .bindings
        .iter()
        .filter_map(|b| {
            b.hint
                .map(|h| h.keys.map_or_else(|| b.keys[0].label(), str::to_string))
        })
        .collect();
    (keys, labels.collect(), hint_labels)
}

fn table(view: View) -> (Vec<(Key, String)>, Vec<String>, Vec<String>) {
    match view {
        View::Dashboard => keys_and_hints(&dashboard::KEYS),
        View::Input => keys_and_hints(&editor::INPUT_KEYS),
        View::Help => keys_and_hints(&help::KEYS),
        View::HelpSearch => keys_and_hints(&help::SEARCH_KEYS),
        View::Picker => keys_and_hints(&picker::KEYS),
        View::Basins => keys_and_hints(&basins_view::KEYS),
        View::Bifurcation => keys_and_hints(&bifurcation::KEYS),
        View::Fullscreen => keys_and_hints(&fullscreen::KEYS),
    }
}

/// The keys a hint label names: "B/Esc" → B, Esc; "↑↓" → ↑, ↓; "1-6" → the binding labelled
/// so. A token naming no key of the table is an error.
fn hinted_keys(
    label: &str,
    keys: &[(Key, String)],
    labels: &[String],
) -> Result<Vec<(String, Vec<Key>)>, String> {
    let find = |token: &str| -> Vec<Key> {
        keys.iter()
            .filter(|(_, l)| l == token)
            .map(|(k, _)| *k)
            .take(1)
            .collect()
    };
    let mut out = Vec::new();
    for part in label.split('/') {
        let whole = find(part);
        if !whole.is_empty() {
            out.push((part.to_string(), whole));
        } else if labels.iter().any(|l| l == part) {
            let (lo, hi) = part.split_once('-').ok_or(part.to_string())?;
            if lo.chars().count() > 1 {
                // a range of named keys (F1-F4): its two ends
                for end in [lo, hi] {
                    out.push((end.to_string(), find(end)));
                }
                continue;
            }
            for c in lo.chars().next().unwrap()..=hi.chars().next().unwrap() {
                out.push((c.to_string(), find(&c.to_string())));
            }
        } else {
            for c in part.chars() {
                let k = find(&c.to_string());
                if k.is_empty() {
                    return Err(format!("{c:?} of the hint {label:?}"));
                }
                out.push((c.to_string(), k));
            }
        }
    }
    Ok(out)
}

/// Everything a key can change, as text: the App's state with the redraw flag cleared, the
/// commands it sent and the screen.
fn fingerprint(a: &mut App) -> String {
    let commands = a.take_commands();
    a.mark_drawn();
    format!("{a:?}\n{commands:?}\n{}", screen(a, 120, 40))
}

#[test]
fn every_hinted_key_works_in_its_view() {
    let map = split_map();
    std::fs::create_dir_all(save_dir()).unwrap();
    let mut failures = Vec::new();
    for view in VIEWS {
        let (keys, labels, hints) = table(view);
        assert!(!hints.is_empty(), "{view:?} shows no hints");
        for label in &hints {
            let named = match hinted_keys(label, &keys, &labels) {
                Ok(n) => n,
                Err(e) => {
                    failures.push(format!("{view:?}: {e} is no key of the view"));
                    continue;
                }
            };
            for (token, ks) in named {
                for k in ks {
                    let mut a = fresh(view, &map);
                    let before = fingerprint(&mut a);
                    a.handle_key(event(k));
                    let after = fingerprint(&mut a);
                    let documented = NO_OPS.iter().any(|(v, t, _)| *v == view && *t == token);
                    if (before == after) != documented {
                        failures.push(format!(
                            "{view:?}: {token} ({label}) {}",
                            if documented {
                                "is documented as a no-op but changes something"
                            } else {
                                "changes nothing"
                            }
                        ));
                    }
                }
            }
        }
    }
    std::fs::remove_dir_all(save_dir()).unwrap();
    assert!(failures.is_empty(), "{failures:#?}");
}

#[test]
fn each_mode_shows_its_own_hints() {
    let map = split_map();
    let a = fresh(View::Help, &map);
    assert_eq!(a.mode(), Mode::Help);
    assert_eq!(a.hints(), help::KEYS.hints());
    let a = fresh(View::HelpSearch, &map);
    assert_eq!(a.hints(), help::SEARCH_KEYS.hints());
    let a = fresh(View::Picker, &map);
    assert_eq!(a.hints(), picker::KEYS.hints());
    // the bifurcation view's back key is Esc (and D), not B
    let a = fresh(View::Bifurcation, &map);
    let hints = a.hints();
    assert!(hints.iter().any(|h| h == "Esc back"), "{hints:?}");
    assert!(!hints.iter().any(|h| h.contains('B')), "{hints:?}");
}
