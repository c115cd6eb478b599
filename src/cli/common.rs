//! What the simulating subcommands share: the preset options and `--integrator`.

use clap::{Args, ValueEnum};

use crate::error::{Error, Result};
use crate::integrate::Integrator;
use crate::preset::Preset;

/// Options every simulating subcommand shares.
#[derive(Debug, Clone, Args)]
pub struct CommonArgs {
    /// A bundled preset name or a path to a preset TOML file.
    #[arg(long, default_value = "chaos")]
    pub preset: String,
    /// Override a parameter by its name in docs/model.md, e.g. --set gamma=2.05 (repeatable).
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
    /// Switch a control scheme on: none, torque, periodic, delayed, adaptive, sliding (its
    /// parameters from the preset's [control] table or --set control.KEY=VALUE).
    #[arg(long, value_name = "SCHEME")]
    pub control: Option<String>,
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
    /// The preset with `--set` and the numeric options applied and validated, and for RK4 the
    /// step rule checked ([`Preset::check_step`]).
    pub fn preset(&self) -> Result<Preset> {
        let mut p = Preset::load(&self.preset)?;
        if let Some(s) = &self.control {
            p.control.scheme = crate::control::SchemeKind::parse(s)?;
        }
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
        if self.integrator == IntegratorArg::Rk4 {
            p.check_step()?;
        }
        Ok(p)
    }

    /// The preset for a method of the uncontrolled system (harmonic balance, Melnikov, cell
    /// mapping): a clear error instead of silently dropping a control scheme that is on.
    pub fn uncontrolled_preset(&self, command: &str) -> Result<Preset> {
        let p = self.preset()?;
        if p.control.is_active() {
            return Err(Error::Input(format!(
                "{command} analyses the uncontrolled system, but control scheme '{}' is on (from \
                 --control or the preset's [control] table); add --control none, or use \
                 simulate, poincare, spectrum, lyapunov, bifurcation, regime or control-scan, \
                 which honour control",
                p.control.scheme.name()
            )));
        }
        Ok(p)
    }
}
