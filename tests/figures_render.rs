//! The figures of simulate, poincare, spectrum, lyapunov, control-scan, basins, bifurcation,
//! regime, orbit, melnikov and stability (docs/output.md, "Figures"): each PNG decodes at the
//! fixed size with a plot area that is not blank and the provenance in a tEXt chunk; each SVG holds the provenance in `<metadata>`, its axis labels
//! with their symbols and units, its legend entries and the caption, and no "-0" tick.

use std::path::{Path, PathBuf};
use std::process::Command;

fn scratch(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("pendulab-figures-{}-{name}", std::process::id()));
    std::fs::create_dir_all(&dir).expect("scratch directory");
    dir
}

/// Run `command` with --png and --svg (and a caption) into `dir`; the two paths.
fn render(dir: &Path, name: &str, command: &str) -> (PathBuf, PathBuf) {
    let png = dir.join(format!("{name}.png"));
    let svg = dir.join(format!("{name}.svg"));
    let mut args: Vec<String> = command.split(' ').map(String::from).collect();
    args.extend([
        "--png".into(),
        png.to_string_lossy().into_owned(),
        "--svg".into(),
        svg.to_string_lossy().into_owned(),
        "--caption".into(),
        format!("caption of {name}"),
    ]);
    let out = Command::new(env!("CARGO_BIN_EXE_pendulab"))
        .args(&args)
        .output()
        .expect("run pendulab");
    assert!(
        out.status.success(),
        "{command}: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    (png, svg)
}

/// Decode a PNG: (width, height, RGB pixels, text chunks).
fn decode(path: &Path) -> (u32, u32, Vec<u8>, Vec<(String, String)>) {
    let file = std::fs::File::open(path).expect("open png");
    let mut reader = png::Decoder::new(std::io::BufReader::new(file))
        .read_info()
        .expect("a PNG header");
    let mut buf = vec![0; reader.output_buffer_size()];
    let frame = reader.next_frame(&mut buf).expect("the image data");
    let info = reader.info();
    let mut texts: Vec<(String, String)> = info
        .uncompressed_latin1_text
        .iter()
        .map(|t| (t.keyword.clone(), t.text.clone()))
        .collect();
    for t in &info.utf8_text {
        texts.push((t.keyword.clone(), t.get_text().unwrap_or_default()));
    }
    buf.truncate(frame.buffer_size());
    (frame.width, frame.height, buf, texts)
}

/// The share of non-white pixels in the central region (the plot area) of an RGB image.
fn ink(w: u32, h: u32, rgb: &[u8]) -> f64 {
    let (mut dark, mut all) = (0usize, 0usize);
    for y in h / 5..h * 4 / 5 {
        for x in w / 5..w * 4 / 5 {
            let i = 3 * (y * w + x) as usize;
            all += 1;
            if rgb[i..i + 3].iter().any(|c| *c < 200) {
                dark += 1;
            }
        }
    }
    dark as f64 / all as f64
}

/// What every figure must show.
fn check(name: &str, command: &str, labels: &[&str], ticks: &[&str], preset: &str) {
    let dir = scratch(name);
    let (png, svg) = render(&dir, name, command);
    let (w, h, rgb, texts) = decode(&png);
    assert_eq!((w, h), (1000, 700), "{name}");
    let share = ink(w, h, &rgb);
    assert!(share > 0.0003, "{name}: the plot area is blank ({share})");
    let prov = texts
        .iter()
        .find(|(k, _)| k == "pendulab-provenance")
        .unwrap_or_else(|| panic!("{name}: no provenance chunk in {texts:?}"));
    let v: serde_json::Value = serde_json::from_str(&prov.1).expect("provenance JSON");
    assert_eq!(v["preset"], preset, "{name}");
    assert_eq!(v["pendulab"], env!("CARGO_PKG_VERSION"), "{name}");
    assert!(v["parameters"]["gamma"].is_number(), "{name}");
    assert!(texts
        .iter()
        .any(|(k, t)| k == "Description" && t == &format!("caption of {name}")));
    let text = std::fs::read_to_string(&svg).expect("svg");
    assert!(
        text.contains("<metadata id=\"pendulab-provenance\">"),
        "{name}"
    );
    assert!(text.contains(&format!("caption of {name}")), "{name}");
    for label in labels {
        assert!(text.contains(label), "{name}: no '{label}' in the SVG");
    }
    // plotters writes each text's content on a line of its own
    let lines: Vec<&str> = text.lines().map(str::trim).collect();
    for bad in ["-0", "−0", "-0.0", "−0.0"] {
        assert!(!lines.contains(&bad), "{name}: a tick reads {bad}");
    }
    for t in ticks {
        assert!(lines.contains(t), "{name}: no tick {t}");
    }
}

#[test]
fn simulate_draws_a_phase_portrait_and_a_time_history() {
    check(
        "phase",
        "simulate --periods 20 --transient 10 --every 4 --out /dev/null",
        &[
            "β (rad)",
            "v = dβ/dτ (rad per unit τ)",
            "trajectory after the transient",
        ],
        &[],
        "chaos",
    );
    check(
        "history",
        "simulate --periods 5 --transient 0 --every 4 --time-history --out /dev/null",
        &["τ (dimensionless time)", "β(τ)", "v(τ)"],
        &[],
        "chaos",
    );
}

#[test]
fn poincare_colours_the_points_of_a_periodic_orbit_one_by_one() {
    check(
        "section",
        "poincare --preset period-doubling --periods 40 --transient 3000 --out /dev/null",
        &[
            "β (rad)",
            "point 1 of the period-8 orbit",
            "point 8 of the period-8 orbit",
        ],
        &[],
        "period-doubling",
    );
}

#[test]
fn spectrum_marks_the_drive_harmonics() {
    check(
        "spectrum",
        "spectrum --periods 32 --transient 5 --out /dev/null",
        &["ω/η", "power (dB)", "drive harmonics ω = kη", "2η"],
        &[],
        "chaos",
    );
}

#[test]
fn lyapunov_draws_the_running_exponents_with_their_references() {
    check(
        "lyapunov",
        "lyapunov --periods 40 --transient 5",
        &[
            "λ (per unit τ)",
            "λ1",
            "λ2",
            "Σλ = λ1 + λ2",
            "−c (the sum must approach it)",
            "λ1 by two trajectories",
            "final value ± error bar (last quarter)",
        ],
        &["1", "2", "5", "10", "20"],
        "chaos",
    );
}

#[test]
fn control_scan_draws_lambda1_and_the_effort() {
    check(
        "scan",
        "control-scan --scheme torque --param T0 --from 0 --to 1 --count 3 --periods 20 \
         --transient 5 --out /dev/null",
        &[
            "λ1 (per unit τ)",
            "control effort |u|",
            "rms |u|",
            "max |u|",
            "T0 (scanned",
        ],
        &[],
        "chaos",
    );
}

#[test]
fn a_caption_needs_a_figure() {
    let out = Command::new(env!("CARGO_BIN_EXE_pendulab"))
        .args(["lyapunov", "--caption", "x"])
        .output()
        .expect("run");
    assert_eq!(out.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&out.stderr).contains("--caption needs a figure"));
}

#[test]
fn basins_draw_the_map_over_beta_and_v_with_the_legend_beside_it() {
    check(
        "basins",
        "basins --preset basins-coexisting --grid 40x40 --sample 20",
        &[
            "β (rad)",
            "v = dβ/dτ (rad per unit τ)",
            "Basins of attraction on the section (40 × 40 cells)",
            "attractor (β, v): basin",
            "0: period-",
            "S_bb = ",
        ],
        &["−π", "−π/2", "0", "π/2", "π"],
        "basins-coexisting",
    );
}

#[test]
fn bifurcation_draws_the_section_points_over_the_parameter() {
    check(
        "bifurcation",
        "bifurcation --param gamma --from 1.8 --to 2.2 --count 20 --periods 20 --transient 20 --quiet",
        &["Bifurcation diagram over γ", "β (section, wrapped to (−π, π])"],
        &[],
        "chaos",
    );
}

#[test]
fn regime_draws_the_cells_in_the_class_colours_with_the_legend_beside_them() {
    check(
        "regime",
        "regime --x gamma:1.8:2.4:6 --y d:0:0.5:4 --periods 20 --transient 5 --quiet --size \
         1000x700",
        &[
            "Regime map: attractor over (γ, d)",
            "γ (vibration amplitude, dimensionless)",
            "d (relative modulation of the spin rate, dimensionless)",
            "attractor",
            "chaotic (λ1 &gt; 0)",
        ],
        &[],
        "chaos",
    );
}

#[test]
fn orbit_draws_the_ihb_orbit_over_rk4_and_the_branch_with_its_stability() {
    check(
        "orbit",
        "orbit --set gamma=1.9 --subharmonic 2",
        &[
            "β (rad), unwrapped",
            "v = dβ/dτ (rad per unit τ)",
            "RK4 started on the orbit",
            "IHB orbit, stable",
        ],
        &[],
        "chaos",
    );
    check(
        "branch",
        "orbit --set gamma=1.9 --continue gamma:1.9:1.5 --switch-at-pd --out /dev/null",
        &[
            "γ (vibration amplitude, dimensionless)",
            "amplitude of β (rad)",
            "period-1, stable",
            "period-1, unstable",
            "period-2, stable",
            "period-doubling at 1.5738",
        ],
        &[],
        "chaos",
    );
}

#[test]
fn melnikov_draws_the_threshold_on_a_log_axis_with_round_ticks() {
    check(
        "melnikov",
        "melnikov --set d=0 --eta 0.25:5:20",
        &[
            "η = ω/ωn (vibration frequency, dimensionless)",
            "γ/c (log scale)",
            "Melnikov: ",
        ],
        &["5", "10", "20", "50"],
        "chaos",
    );
}

#[test]
fn stability_draws_the_chart_in_the_stability_colours() {
    check(
        "stability",
        "stability --preset upright-spin --chart rho:0:3:16,a:-1:0.9:12",
        &[
            "Relative equilibria and their stability over (ρ, a)",
            "ρ = ω0/ωn (spin rate, dimensionless)",
            "invalid parameters",
            "2 equilibria, 1 stable",
            "−aρ² = 1: upright stable above ρ* (3.9)",
        ],
        &[],
        "upright-spin",
    );
}

#[test]
fn a_figure_flag_wants_its_own_extension_on_every_figure_command() {
    for command in [
        "orbit --svg a.png",
        "regime --x gamma:1.8:2.4:2 --y d:0:0.5:2 --svg a.png",
        "melnikov --set d=0 --svg a.png",
        "stability --chart rho:0:3:4,a:-1:0.9:4 --svg a.png",
    ] {
        let out = Command::new(env!("CARGO_BIN_EXE_pendulab"))
            .args(command.split(' '))
            .current_dir(std::env::temp_dir())
            .output()
            .expect("run");
        let err = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(1), "{command}: {err}");
        assert!(err.contains("image's name must end in"), "{command}: {err}");
    }
}
