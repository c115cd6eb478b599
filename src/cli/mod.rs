//! The command-line front end: clap definitions and one module per subcommand.

pub mod atlas;
pub mod basins;
pub mod bench;
pub mod bifurcation;
pub mod budget;
pub mod common;
pub mod completions;
pub mod control;
pub mod lyapunov;
pub mod melnikov;
pub mod merge;
pub mod orbit;
pub mod output;
pub mod poincare;
pub mod presets;
pub mod progress;
pub mod provenance;
pub mod regime;
pub mod shard;
pub mod simulate;
pub mod spectrum;
pub mod stability;
pub mod transient;
pub mod tui;

use clap::{CommandFactory, Parser, Subcommand};

pub use common::{CommonArgs, IntegratorArg};

use crate::error::{Error, Result};

/// pendulab — non-linear dynamics and chaos control of a physical pendulum on a spinning,
/// vibrating support.
#[derive(Debug, Parser)]
#[command(name = "pendulab", version, about, long_about = None)]
#[command(
    after_help = "Examples:\n  pendulab presets\n  pendulab lyapunov --preset chaos --json\n  \
                        pendulab poincare --preset period-doubling --set gamma=1.99"
)]
pub struct Cli {
    #[command(subcommand)]
    pub command: Option<Command>,
    /// The memory a command may keep: bytes or a size with a binary unit (512M, 8G, 1.5T;
    /// default: half the physical memory). A command line whose estimate is larger is refused
    /// before it starts.
    #[arg(long, global = true, value_name = "SIZE", value_parser = budget::parse_size)]
    pub max_memory: Option<u64>,
    /// The longest run a command may start: seconds or a duration with a unit (90s, 20m, 2h,
    /// 1d; default: no limit below the 1e13 RK4 steps every command refuses). A command line
    /// whose time estimate is longer is refused before it starts.
    #[arg(long, global = true, value_name = "DURATION", value_parser = budget::parse_duration)]
    pub max_time: Option<f64>,
    /// Worker threads of the heavy commands (default: all cores), e.g. --threads 4 so that
    /// several shards share a node.
    #[arg(long, global = true, value_name = "N", value_parser = common::positive_count)]
    pub threads: Option<usize>,
}

/// Start the worker threads of `--threads` (without it rayon starts one per core); at most
/// [`bench::MAX_THREADS`]. `bench sweep --threads N` also sets this value (clap hands a
/// subcommand's value of a global flag's name up to it), and its own pool of N still times the
/// sweep.
pub fn set_threads(threads: Option<usize>) -> Result<()> {
    let Some(n) = threads else {
        return Ok(());
    };
    if n > bench::MAX_THREADS {
        return Err(Error::Input(format!(
            "--threads {n} is more than {} threads",
            bench::MAX_THREADS
        )));
    }
    rayon::ThreadPoolBuilder::new()
        .num_threads(n)
        .build_global()
        .map_err(|e| Error::thread_pool(format!("--threads {n}: cannot start the threads"), e))
}

/// The subcommands.
#[derive(Debug, Subcommand)]
pub enum Command {
    /// List the bundled presets with their descriptions.
    #[command(after_help = "Example:\n  pendulab presets --json")]
    Presets(presets::PresetsArgs),
    /// Time series of (β, v): CSV tau,beta,v.
    #[command(
        after_help = "Example:\n  pendulab simulate --preset chaos --periods 20 --every 10 --out chaos.csv"
    )]
    Simulate(simulate::SimulateArgs),
    /// Stroboscopic (Poincaré) section points after the transient: CSV k,tau,beta,v.
    #[command(
        after_help = "Example:\n  pendulab poincare --preset chaos --periods 5000 --out section.csv"
    )]
    Poincare(poincare::PoincareArgs),
    /// Power spectrum of β (or v for rotations): CSV frequency_over_eta,power_db.
    #[command(after_help = "Example:\n  pendulab spectrum --preset period-doubling --periods 512")]
    Spectrum(spectrum::SpectrumArgs),
    /// Lyapunov spectrum (Benettin), λ1 by two trajectories, Kaplan–Yorke dimension, class.
    #[command(after_help = "Example:\n  pendulab lyapunov --preset chaos --periods 2000 --json")]
    Lyapunov(lyapunov::LyapunovArgs),
    /// Transient chaos from a box of initial conditions: finite-time λ1 distribution,
    /// lifetimes, escape rate κ from the chaotic saddle, mean lifetime, partial dimension d1.
    #[command(
        after_help = "Example:\n  pendulab transient --preset chaos --set d=0 --set eta=1.5 --set eta_s=1.5 --set gamma=0.9 --json"
    )]
    Transient(transient::TransientArgs),
    /// Relative equilibria (d = 0, γ = 0), stability by Lyapunov's direct method, the upright
    /// criterion −aρ² > 1, and a two-parameter stability chart (CSV/PNG).
    #[command(
        after_help = "Example:\n  pendulab stability --set j22=0.2 --set j33=1.0 --set rho=1.5\n  \
                      pendulab stability --chart rho:0:3:121,a:-1:0.9:80 --png chart.png --csv chart.csv"
    )]
    Stability(stability::StabilityArgs),
    /// Melnikov thresholds (γ/c)_crit(η) for every homoclinic/heteroclinic orbit (d = 0), and
    /// with --compare the simulated onset of chaos.
    #[command(
        after_help = "Example:\n  pendulab melnikov --set d=0 --eta 0.25:5:80 --png melnikov.png\n  \
                      pendulab melnikov --set d=0 --set c=0.05 --compare --png compare.png"
    )]
    Melnikov(melnikov::MelnikovArgs),
    /// Periodic orbit by incremental harmonic balance: coefficients, Floquet multipliers,
    /// stability, RK4 check; with --continue its branch (CSV param,amplitude,mean,stable,mult1,mult2,event).
    #[command(
        after_help = "Examples:\n  pendulab orbit --preset chaos --set gamma=1.9 --subharmonic 2\n  \
                      pendulab orbit --preset chaos --set gamma=1.9 --continue gamma:1.9:1.4 --out branch.csv --png branch.png\n  \
                      pendulab orbit --preset chaos --set gamma=1.9 --continue gamma:1.9:1.4 --continue-pd d:0:0.5 --curve-out pd.csv\n  \
                      pendulab orbit --preset period-doubling --cascade gamma:1.4:2.1"
    )]
    Orbit(orbit::OrbitArgs),
    /// Scan one parameter with a control scheme on: classification, λ1 and control effort per
    /// value (CSV or JSON).
    #[command(
        after_help = "Example:\n  pendulab control-scan --scheme torque --param T0 --from 0 --to 1.5 --count 200 --out t0.csv"
    )]
    ControlScan(control::ControlScanArgs),
    /// Benchmarks: `bench sweep` runs the bifurcation-sweep workload (the one `bench/peer_sweep.py` runs in numba) on all cores.
    #[command(after_help = "Example:\n  pendulab bench sweep --json")]
    Bench(bench::BenchArgs),
    /// Bifurcation diagram: section points (and λ1) against one swept parameter (CSV, PNG, SVG).
    #[command(
        after_help = "Example:\n  pendulab bifurcation --preset chaos --param gamma --from 1.8 --to 2.2 --count 400 --png bif.png"
    )]
    Bifurcation(bifurcation::BifurcationArgs),
    /// Parametric diagram: a 2-D parameter plane coloured by attractor period or by λ1.
    #[command(
        after_help = "Example:\n  pendulab regime --preset chaos --x gamma:1.8:2.4:60 --y d:0:0.5:40 --png regime.png"
    )]
    Regime(regime::RegimeArgs),
    /// The live dashboard (also what bare `pendulab` opens, on the chaos preset).
    #[command(
        after_help = "Keys: ? help, q quit, ↑↓ select a parameter, ←→ adjust, Enter type a value.\n\nExample:\n  pendulab tui --preset period-doubling --set gamma=2.02 --fps 20"
    )]
    Tui(tui::TuiArgs),
    /// Basins of attraction on the section by modified interpolated cell mapping (MICM).
    #[command(
        after_help = "Example:\n  pendulab basins --preset basins-coexisting --grid 400x400 --check 1000 --png basins.png"
    )]
    Basins(basins::BasinsArgs),
    /// Join the shard files of a `--shard K/N` run into the outputs of the whole run: the files
    /// its command line names (--csv, --png, …) and its standard output into OUT (docs/cluster.md).
    #[command(
        after_help = "Example:\n  pendulab regime --x gamma:1.8:2.4:600 --y d:0:0.5:400 --csv map.csv --shard 3/8 --shard-out shards\n  \
                      pendulab merge summary.txt shards"
    )]
    Merge(merge::MergeArgs),
    /// The paper's whole figure set in one run: every figure of the methods on the bundled
    /// presets written into DIR, with DIR/index.md listing each figure, the command that makes
    /// it alone and the numbers it shows (DIR/atlas.json the same as JSON).
    #[command(after_help = "Examples:\n  pendulab atlas /tmp/atlas\n  \
                      pendulab atlas --list\n  \
                      pendulab atlas /tmp/two --only lyapunov-chaos,section-chaos --json\n  \
                      pendulab atlas docs/gallery --gallery docs/gallery.md --force")]
    Atlas(atlas::AtlasArgs),
    /// Print the shell completion script for SHELL (bash, zsh, fish, elvish, powershell).
    #[command(
        after_help = "Example:\n  pendulab completions bash > ~/.local/share/bash-completion/completions/pendulab"
    )]
    Completions(completions::CompletionsArgs),
    /// Print the manual page (roff) of pendulab and its subcommands.
    #[command(after_help = "Example:\n  pendulab man > pendulab.1 && man ./pendulab.1")]
    Man(completions::ManArgs),
}

/// Parse and run one command line (`pendulab` first), as the atlas runs its entries.
fn run_line(argv: &[String]) -> Result<()> {
    let cli = Cli::try_parse_from(argv)
        .map_err(|e| Error::Usage(e.to_string().lines().next().unwrap_or_default().to_string()))?;
    match cli.command {
        Some(command) => run(command),
        None => Err(Error::Usage("no subcommand".into())),
    }
}

/// Run a parsed subcommand that prints results. The dashboard (`tui`, and bare `pendulab`) is
/// the other front end: the binary starts it.
pub fn run(command: Command) -> Result<()> {
    match command {
        Command::Tui(_) => Err(Error::Usage(
            "the dashboard is started by the pendulab binary: run `pendulab tui`".into(),
        )),
        Command::Presets(a) => presets::run(&a),
        Command::Simulate(a) => simulate::run(&a),
        Command::Poincare(a) => poincare::run(&a),
        Command::Spectrum(a) => spectrum::run(&a),
        Command::Transient(a) => transient::run(&a),
        Command::Lyapunov(a) => lyapunov::run(&a),
        Command::Stability(a) => {
            if let Some(spec) = &a.chart {
                budget::check_chart(spec)?;
            }
            stability::run(&a)
        }
        Command::Melnikov(a) => melnikov::run(&a),
        Command::Orbit(a) => orbit::run(&a),
        Command::ControlScan(a) => control::control_scan_run(&a),
        Command::Bench(a) => bench::run(&a),
        Command::Bifurcation(a) => bifurcation::run(&a),
        Command::Regime(a) => regime::run(&a),
        Command::Basins(a) => basins::run(&a),
        Command::Merge(a) => merge::run(&a),
        Command::Atlas(a) => atlas::run(&a, &run_line),
        Command::Completions(a) => completions::completions(a.shell, &mut Cli::command()),
        Command::Man(_) => completions::man(Cli::command()),
    }
}
