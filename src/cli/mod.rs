//! The command-line front end: clap definitions and one module per subcommand.

pub mod basins;
pub mod lyapunov;
pub mod output;
pub mod poincare;
pub mod presets;
pub mod simulate;
pub mod spectrum;

use clap::{Args, Parser, Subcommand, ValueEnum};

use crate::error::Result;
use crate::integrate::Integrator;
use crate::preset::Preset;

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
    /// Basins of attraction on the section by modified interpolated cell mapping (MICM).
    #[command(
        after_help = "Example:\n  pendulab basins --preset basins-coexisting --grid 400x400 --check 1000 --png basins.png"
    )]
    Basins(basins::BasinsArgs),
}

/// Options every simulating subcommand shares.
#[derive(Debug, Clone, Args)]
pub struct CommonArgs {
    /// A bundled preset name or a path to a preset TOML file.
    #[arg(long, default_value = "chaos")]
    pub preset: String,
    /// Override a parameter by its MODEL.md name, e.g. --set gamma=2.05 (repeatable).
    #[arg(long = "set", value_name = "KEY=VALUE")]
    pub sets: Vec<String>,
    /// Section periods recorded (default: the preset's).
    #[arg(long)]
    pub periods: Option<usize>,
    /// Section periods discarded first (default: the preset's).
    #[arg(long)]
    pub transient: Option<usize>,
    /// RK4 steps per section period (default: the preset's, usually 200).
    #[arg(long)]
    pub steps_per_period: Option<usize>,
    /// Integrator: fixed-step RK4 (the paper's) or adaptive Dormand–Prince 5(4) (reference).
    #[arg(long, value_enum, default_value_t = IntegratorArg::Rk4)]
    pub integrator: IntegratorArg,
}

/// `--integrator` values.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum IntegratorArg {
    Rk4,
    Dopri,
}

impl From<IntegratorArg> for Integrator {
    fn from(a: IntegratorArg) -> Self {
        match a {
            IntegratorArg::Rk4 => Integrator::Rk4,
            IntegratorArg::Dopri => Integrator::Dopri,
        }
    }
}

impl CommonArgs {
    /// The preset with `--set` and the numeric options applied and validated.
    pub fn preset(&self) -> Result<Preset> {
        let mut p = Preset::load(&self.preset)?;
        p.apply_overrides(&self.sets)?;
        if let Some(n) = self.periods {
            p.run.periods = n;
        }
        if let Some(n) = self.transient {
            p.run.transient = n;
        }
        if let Some(n) = self.steps_per_period {
            p.run.steps_per_period = n;
        }
        p.validate()?;
        Ok(p)
    }
}

/// Run a parsed command line. `None` (bare `pendulab`) prints the help.
pub fn run(cli: Cli) -> Result<()> {
    match cli.command {
        None => {
            use clap::CommandFactory;
            Cli::command().print_help()?;
            Ok(())
        }
        Some(Command::Presets(a)) => presets::run(&a),
        Some(Command::Simulate(a)) => simulate::run(&a),
        Some(Command::Poincare(a)) => poincare::run(&a),
        Some(Command::Spectrum(a)) => spectrum::run(&a),
        Some(Command::Lyapunov(a)) => lyapunov::run(&a),
        Some(Command::Basins(a)) => basins::run(&a),
    }
}
