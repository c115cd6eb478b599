//! The atlas's entries: the paper's figure set as pendulab command lines on the bundled
//! presets, in the order of the paper's sections, each sized so that the whole atlas runs in
//! a few minutes on two cores. A figure name in an entry's arguments is a file inside the
//! atlas directory.

/// A number an entry's JSON output shows, found by JSON pointer (RFC 6901).
#[derive(Debug, Clone, Copy)]
pub enum Pick {
    /// `(label, pointer)`: the value at `pointer`.
    One(&'static str, &'static str),
    /// For each element of the list at `array`: the values at `values` inside it (a list when
    /// there are several), labelled `label (NAME)` with NAME the element's value at `name`
    /// (or with NAME in place of a `{}` in `label`).
    Each {
        label: &'static str,
        array: &'static str,
        name: &'static str,
        values: &'static [&'static str],
    },
    /// How many elements of the list at `array` have each value at `key`, as one text
    /// (`chaotic ×5, period-2 ×3`, in the list's order of first appearance).
    Tally {
        label: &'static str,
        array: &'static str,
        key: &'static str,
    },
}

/// One figure of the atlas and the command line that makes it.
#[derive(Debug, Clone, Copy)]
pub struct Entry {
    /// The name `--only` takes.
    pub name: &'static str,
    /// The paper's section the figure belongs to (the index's headings).
    pub section: &'static str,
    /// What the figure shows.
    pub title: &'static str,
    /// The command line after `pendulab`, exactly as a user types it.
    pub args: &'static [&'static str],
    /// The files it writes (each also appears in `args`); none for an entry of numbers only.
    pub figures: &'static [&'static str],
    /// The numbers the index takes from its `--json` output.
    pub numbers: &'static [Pick],
    /// Its time on two cores, measured on a quiet machine: the budget estimate's share.
    pub seconds: f64,
}

const S3: &str = "§3 Relative equilibria and their stability";
const S4: &str = "§4 Periodic orbits: harmonic balance, RK4 and Floquet stability";
const S5: &str = "§5 Melnikov threshold and the simulated onset of chaos";
const S6: &str = "§6 Periodic and chaotic motion";
const S7: &str = "§6–7 Bifurcation diagram and regime map";
const S8: &str = "§8 Basins of attraction";
const S9: &str = "§§9–12 Chaos control";

/// λ1, λ2, D_KY and the class from `lyapunov --json`.
const LYAPUNOV: &[Pick] = &[
    Pick::One("λ1 (per unit τ)", "/exponents/0"),
    Pick::One("λ1 error bar", "/error"),
    Pick::One("λ2 (per unit τ)", "/exponents/1"),
    Pick::One("Kaplan–Yorke dimension D_KY (flow)", "/kaplan_yorke_flow"),
    Pick::One("attractor", "/classification"),
];

/// λ1, λ2, the class and the effort from `lyapunov --json` of a controlled run (its exponents
/// are those of the controlled flow; no Kaplan–Yorke dimension is given for it).
const LYAPUNOV_CONTROLLED: &[Pick] = &[
    Pick::One("λ1 under control (per unit τ)", "/exponents/0"),
    Pick::One("λ1 error bar", "/error"),
    Pick::One("λ2 (per unit τ)", "/exponents/1"),
    Pick::One("attractor", "/classification"),
    Pick::One("rms control effort |u|", "/control/rms_u"),
];

/// What the attractors of a `control-scan --json` are, value by value.
const SCAN: &[Pick] = &[Pick::Tally {
    label: "attractors over the scan",
    array: "/rows",
    key: "/classification",
}];

/// The basin fractions, box-counting dimension and basin entropy of `basins --json`.
const BASINS: &[Pick] = &[
    Pick::Each {
        label: "basin fraction",
        array: "/attractors",
        name: "/name",
        values: &["/basin_fraction"],
    },
    Pick::One(
        "box-counting dimension of the boundary",
        "/box_counting/dimension",
    ),
    Pick::One("boundary basin entropy S_bb", "/basin_entropy/s_bb"),
    Pick::One(
        "fractal (S_bb > ln 2)",
        "/basin_entropy/fractal_by_log2_criterion",
    ),
];

/// The three entries of a control scheme: before and after in time, λ under control, and a
/// scan of one of its parameters.
macro_rules! control_entries {
    ($scheme:literal, $param:literal, $from:literal, $to:literal, $what:literal) => {
        [
            Entry {
                name: concat!("control-", $scheme),
                section: S9,
                title: concat!(
                    "β(τ) and v(τ) of the chaos drive with ",
                    $what,
                    " switched on at τ = 100 T: before and after"
                ),
                args: &[
                    "simulate",
                    "--preset",
                    concat!("control-", $scheme),
                    "--transient",
                    "0",
                    "--periods",
                    "300",
                    "--every",
                    "10",
                    "--time-history",
                    "--png",
                    concat!("control-", $scheme, ".png"),
                ],
                figures: &[concat!("control-", $scheme, ".png")],
                numbers: &[],
                seconds: 0.3,
            },
            Entry {
                name: concat!("lyapunov-control-", $scheme),
                section: S9,
                title: concat!("Lyapunov exponents and attractor under ", $what),
                // (the lyapunov figure is of uncontrolled runs: numbers only)
                args: &[
                    "lyapunov",
                    "--preset",
                    concat!("control-", $scheme),
                    "--json",
                ],
                figures: &[],
                numbers: LYAPUNOV_CONTROLLED,
                seconds: 1.5,
            },
            Entry {
                name: concat!("scan-", $scheme),
                section: S9,
                title: concat!("λ1 and control effort of ", $what, " against ", $param),
                args: &[
                    "control-scan",
                    "--preset",
                    concat!("control-", $scheme),
                    "--scheme",
                    $scheme,
                    "--param",
                    $param,
                    "--from",
                    $from,
                    "--to",
                    $to,
                    "--count",
                    "16",
                    "--png",
                    concat!("scan-", $scheme, ".png"),
                    "--json",
                ],
                figures: &[concat!("scan-", $scheme, ".png")],
                numbers: SCAN,
                seconds: 10.0,
            },
        ]
    };
}

const TORQUE: [Entry; 3] = control_entries!("torque", "T0", "0", "1.5", "a constant torque");
const PERIODIC: [Entry; 3] =
    control_entries!("periodic", "gamma2", "0", "4", "a second periodic torque");
const DELAYED: [Entry; 3] =
    control_entries!("delayed", "K", "0", "0.5", "delayed (Pyragas) feedback");
const ADAPTIVE: [Entry; 3] =
    control_entries!("adaptive", "zeta", "-0.12", "0", "adaptive control of γ");
const SLIDING: [Entry; 3] =
    control_entries!("sliding", "lambda", "0.5", "4", "sliding-mode control");

/// Every entry, in the paper's order.
pub const ENTRIES: &[Entry] = &[
    Entry {
        name: "stability-chart",
        section: S3,
        title: "Relative equilibria and their stability over (ρ, a), upright-spin preset",
        args: &[
            "stability",
            "--preset",
            "upright-spin",
            "--chart",
            "rho:0:3:61,a:-1:0.9:48",
            "--png",
            "stability-chart.png",
            "--json",
        ],
        figures: &["stability-chart.png"],
        numbers: &[
            Pick::One("upright criterion −aρ² (> 1: stable)", "/upright/minus_a_rho2"),
            Pick::Each {
                label: "equilibrium β (rad), verdict",
                array: "/equilibria",
                name: "/name",
                values: &["/beta", "/verdict"],
            },
            Pick::Each {
                label: "chart cells",
                array: "/chart/categories",
                name: "/category",
                values: &["/cells"],
            },
        ],
        seconds: 1.0,
    },
    Entry {
        name: "orbit-ihb",
        section: S4,
        title: "The period-2 orbit at γ = 1.9 by incremental harmonic balance against RK4 started on it",
        args: &[
            "orbit",
            "--preset",
            "chaos",
            "--set",
            "gamma=1.9",
            "--subharmonic",
            "2",
            "--png",
            "orbit-ihb.png",
            "--json",
        ],
        figures: &["orbit-ihb.png"],
        numbers: &[
            Pick::One("harmonics N", "/harmonics"),
            Pick::One("largest RK4 deviation from the IHB orbit", "/rk4_max_error"),
            Pick::One("Floquet multiplier 1, modulus", "/multipliers/0/abs"),
            Pick::One("Floquet multiplier 2, modulus", "/multipliers/1/abs"),
            Pick::One("stability", "/stability"),
        ],
        seconds: 0.3,
    },
    Entry {
        name: "orbit-branch",
        section: S4,
        title: "The period-1 orbit continued in γ from 1.9 to 1.4 with Floquet stability, and the period-2 branch born at its period doubling",
        args: &[
            "orbit",
            "--preset",
            "chaos",
            "--set",
            "gamma=1.9",
            "--continue",
            "gamma:1.9:1.4",
            "--switch-at-pd",
            "--png",
            "orbit-branch.png",
            "--json",
        ],
        figures: &["orbit-branch.png"],
        numbers: &[Pick::Each {
            label: "γ of the bifurcation",
            array: "/branches/0/events",
            name: "/kind",
            values: &["/param"],
        }],
        seconds: 0.5,
    },
    Entry {
        name: "melnikov",
        section: S5,
        title: "Melnikov threshold (γ/c)_crit(η) against the simulated onset of chaos, c = 0.05",
        args: &[
            "melnikov",
            "--set",
            "d=0",
            "--set",
            "c=0.05",
            "--compare",
            "--compare-eta",
            "0.5:4:4",
            "--compare-gamma",
            "0.02:1.5:25",
            "--png",
            "melnikov.png",
            "--json",
        ],
        figures: &["melnikov.png"],
        numbers: &[Pick::Each {
            label: "γ_crit, transient onset, attractor onset at η = {}",
            array: "/compare",
            name: "/eta",
            values: &["/melnikov_gamma_crit", "/transient_onset", "/simulated_onset"],
        }],
        seconds: 15.0,
    },
    Entry {
        name: "portrait-period",
        section: S6,
        title: "Phase portrait of the period-8 rotation (period-doubling preset)",
        args: &[
            "simulate",
            "--preset",
            "period-doubling",
            "--periods",
            "40",
            "--every",
            "2",
            "--png",
            "portrait-period.png",
        ],
        figures: &["portrait-period.png"],
        numbers: &[],
        seconds: 0.2,
    },
    Entry {
        name: "portrait-chaos",
        section: S6,
        title: "Phase portrait of the chaotic attractor (chaos preset)",
        args: &[
            "simulate",
            "--preset",
            "chaos",
            "--periods",
            "200",
            "--every",
            "2",
            "--png",
            "portrait-chaos.png",
        ],
        figures: &["portrait-chaos.png"],
        numbers: &[],
        seconds: 0.2,
    },
    Entry {
        name: "section-period",
        section: S6,
        title: "Poincaré section of the period-8 rotation: eight points",
        args: &[
            "poincare",
            "--preset",
            "period-doubling",
            "--periods",
            "64",
            "--png",
            "section-period.png",
            "--json",
        ],
        figures: &["section-period.png"],
        numbers: &[Pick::One("section period (τ)", "/section_period")],
        seconds: 0.2,
    },
    Entry {
        name: "section-chaos",
        section: S6,
        title: "Poincaré section of the chaotic attractor, 5000 periods",
        args: &[
            "poincare",
            "--preset",
            "chaos",
            "--periods",
            "5000",
            "--png",
            "section-chaos.png",
        ],
        figures: &["section-chaos.png"],
        numbers: &[],
        seconds: 0.6,
    },
    Entry {
        name: "spectrum-period",
        section: S6,
        title: "Power spectrum of the period-8 rotation: lines at multiples of η/8",
        args: &[
            "spectrum",
            "--preset",
            "period-doubling",
            "--periods",
            "512",
            "--png",
            "spectrum-period.png",
            "--json",
        ],
        figures: &["spectrum-period.png"],
        numbers: &[
            Pick::One("observable", "/observable"),
            Pick::One("peak ω/η", "/peak_frequency_over_eta"),
        ],
        seconds: 0.2,
    },
    Entry {
        name: "spectrum-chaos",
        section: S6,
        title: "Power spectrum of the chaotic attractor: broadband",
        args: &[
            "spectrum",
            "--preset",
            "chaos",
            "--periods",
            "512",
            "--png",
            "spectrum-chaos.png",
            "--json",
        ],
        figures: &["spectrum-chaos.png"],
        numbers: &[
            Pick::One("observable", "/observable"),
            Pick::One("peak ω/η", "/peak_frequency_over_eta"),
        ],
        seconds: 0.2,
    },
    Entry {
        name: "lyapunov-period",
        section: S6,
        title: "Lyapunov exponents of the period-8 rotation",
        args: &[
            "lyapunov",
            "--preset",
            "period-doubling",
            "--png",
            "lyapunov-period.png",
            "--json",
        ],
        figures: &["lyapunov-period.png"],
        numbers: LYAPUNOV,
        seconds: 0.7,
    },
    Entry {
        name: "lyapunov-chaos",
        section: S6,
        title: "Lyapunov exponents of the chaotic attractor (the state every control scheme starts from)",
        args: &[
            "lyapunov",
            "--preset",
            "chaos",
            "--png",
            "lyapunov-chaos.png",
            "--json",
        ],
        figures: &["lyapunov-chaos.png"],
        numbers: LYAPUNOV,
        seconds: 0.7,
    },
    Entry {
        name: "bifurcation",
        section: S7,
        title: "Bifurcation diagram over γ with λ1: the period-doubling cascade into chaos",
        args: &[
            "bifurcation",
            "--preset",
            "chaos",
            "--param",
            "gamma",
            "--from",
            "1.8",
            "--to",
            "2.2",
            "--count",
            "400",
            "--lyapunov",
            "--png",
            "bifurcation.png",
            "--json",
        ],
        figures: &["bifurcation.png"],
        numbers: &[Pick::Tally {
            label: "attractors over γ",
            array: "/columns",
            key: "/classification",
        }],
        seconds: 2.0,
    },
    Entry {
        name: "regime",
        section: S7,
        title: "Regime map over (γ, d): attractor period, chaos and quasi-periodic motion",
        args: &[
            "regime",
            "--preset",
            "chaos",
            "--x",
            "gamma:1.8:2.3:50",
            "--y",
            "d:0:0.5:30",
            "--png",
            "regime.png",
            "--json",
        ],
        figures: &["regime.png"],
        numbers: &[Pick::Tally {
            label: "cells",
            array: "/rows",
            key: "/classification",
        }],
        seconds: 8.0,
    },
    Entry {
        name: "basins",
        section: S8,
        title: "Basins of the five coexisting attractors on the section (MICM)",
        args: &[
            "basins",
            "--preset",
            "basins-coexisting",
            "--png",
            "basins.png",
            "--json",
        ],
        figures: &["basins.png"],
        numbers: BASINS,
        seconds: 12.0,
    },
    Entry {
        name: "basins-zoom",
        section: S8,
        title: "Zoom on the fractal boundary, β ∈ [−1, 0.5], v ∈ [−1, 1]",
        args: &[
            "basins",
            "--preset",
            "basins-coexisting",
            "--window=-1:0.5:-1:1",
            "--png",
            "basins-zoom.png",
            "--json",
        ],
        figures: &["basins-zoom.png"],
        numbers: BASINS,
        seconds: 12.0,
    },
    TORQUE[0],
    TORQUE[1],
    TORQUE[2],
    PERIODIC[0],
    PERIODIC[1],
    PERIODIC[2],
    DELAYED[0],
    DELAYED[1],
    DELAYED[2],
    ADAPTIVE[0],
    ADAPTIVE[1],
    ADAPTIVE[2],
    SLIDING[0],
    SLIDING[1],
    SLIDING[2],
];
