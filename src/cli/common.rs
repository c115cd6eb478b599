//! What the simulating subcommands share: the preset options, `--integrator`, and the value
//! parsers of every count and number flag ([`count`], [`positive_count`], [`finite`]).

use clap::{Args, ValueEnum};

use crate::error::{Error, Result};
use crate::integrate::Integrator;
use crate::preset::Preset;
use crate::registry::{ParamId, RunParam};

/// The largest count a flag accepts: 2^53, the last integer every f64 spells exactly (so `1e8`
/// and `100000000` are the same count).
pub const MAX_COUNT: u64 = 1 << 53;

/// A count: a whole number written plainly (`200`) or in scientific form (`1e8`, `2.5e3`).
/// Negative, fractional, NaN, infinite and larger than [`MAX_COUNT`] values are refused.
pub fn parse_count(text: &str) -> std::result::Result<u64, String> {
    let t = text.trim();
    if let Ok(n) = t.parse::<u64>() {
        return if n <= MAX_COUNT {
            Ok(n)
        } else {
            Err(format!("{t} is larger than {MAX_COUNT}"))
        };
    }
    let x: f64 = t
        .parse()
        .map_err(|_| format!("'{t}' is not a whole number (e.g. 200 or 1e8)"))?;
    if !x.is_finite() {
        Err(format!("'{t}' is not a finite number"))
    } else if x < 0.0 {
        Err(format!("{t} is negative"))
    } else if x.fract() != 0.0 {
        Err(format!("{t} is not a whole number"))
    } else if x > MAX_COUNT as f64 {
        Err(format!("{t} is larger than {MAX_COUNT}"))
    } else {
        Ok(x as u64)
    }
}

/// The clap value parser of a count that may be 0 (see [`parse_count`]).
pub fn count(text: &str) -> std::result::Result<usize, String> {
    let n = parse_count(text)?;
    usize::try_from(n).map_err(|_| format!("{text} does not fit this machine's counts"))
}

/// The clap value parser of a count that must be at least 1 (see [`parse_count`]).
pub fn positive_count(text: &str) -> std::result::Result<usize, String> {
    match count(text)? {
        0 => Err("must be at least 1".into()),
        n => Ok(n),
    }
}

/// The clap value parser of a number that must be finite (no NaN, no ±inf).
pub fn finite(text: &str) -> std::result::Result<f64, String> {
    let x: f64 = text
        .trim()
        .parse()
        .map_err(|_| format!("'{}' is not a number", text.trim()))?;
    if x.is_finite() {
        Ok(x)
    } else {
        Err(format!("'{}' is not a finite number", text.trim()))
    }
}

/// Check that a `--from A --to B` range has a finite width B − A, so that no value the user
/// did not type (such as inf) can appear among the values.
pub fn check_width(from: f64, to: f64) -> Result<()> {
    if (to - from).is_finite() {
        return Ok(());
    }
    Err(Error::Input(format!(
        "--from {from:e} --to {to:e}: the width of the range is not a finite number; narrow \
         the range"
    )))
}

/// Check a `--from A --to B --count N` range before any value is made: a finite width and,
/// for N > 1, two different ends.
pub fn check_range(from: f64, to: f64, count: usize) -> Result<()> {
    check_width(from, to)?;
    if count > 1 && from == to {
        return Err(Error::Input(format!(
            "--from {from} --to {to}: the range is empty; give two different ends, or --count 1"
        )));
    }
    Ok(())
}

/// `spec` with its last `sep`-separated field, a count, rewritten plainly (`rho:0:3:1e2` →
/// `rho:0:3:100`), or the count parser's complaint.
fn with_plain_count(spec: &str, sep: char, min: usize) -> std::result::Result<String, String> {
    let (head, n) = spec
        .rsplit_once(sep)
        .ok_or_else(|| format!("'{spec}' has no count after '{sep}'"))?;
    let n = count(n).map_err(|e| format!("the count in '{spec}': {e}"))?;
    if n < min {
        return Err(format!("the count in '{spec}' must be at least {min}"));
    }
    Ok(format!("{head}{sep}{n}"))
}

/// The clap value parser of a range `…:N` whose last field is a count (≥ 1): the text with the
/// count written plainly, for the range's own parser.
pub fn range_spec(text: &str) -> std::result::Result<String, String> {
    with_plain_count(text, ':', 1)
}

/// The count (the last `:` field) of a range that went through [`range_spec`]; 0 when there is
/// none.
pub fn range_count(spec: &str) -> usize {
    spec.rsplit_once(':')
        .and_then(|(_, n)| n.parse().ok())
        .unwrap_or(0)
}

/// The clap value parser of two ranges `X:…:N,Y:…:M` (a stability chart): each count written
/// plainly.
pub fn two_range_spec(text: &str) -> std::result::Result<String, String> {
    let (x, y) = text
        .split_once(',')
        .ok_or_else(|| format!("'{text}' is not two axes X:A:B:N,Y:A:B:M"))?;
    Ok(format!("{},{}", range_spec(x)?, range_spec(y)?))
}

/// The clap value parser of a grid `NxM` (counts ≥ 1 each, `1e3x1e3` allowed): `NxM` written
/// plainly.
pub fn grid_spec(text: &str) -> std::result::Result<String, String> {
    // the separator is the 'x' that is not part of a number (no 'x' appears in one)
    let (a, b) = text
        .split_once(['x', 'X'])
        .ok_or_else(|| format!("'{text}' is not N1xN2, e.g. 400x400"))?;
    Ok(format!("{}x{}", positive_count(a)?, positive_count(b)?))
}

/// Options every simulating subcommand shares.
#[derive(Debug, Clone, Args)]
pub struct CommonArgs {
    /// A bundled preset name or a path to a preset TOML file.
    #[arg(long, default_value = "chaos")]
    pub preset: String,
    /// Override a parameter by its name in docs/model.md, e.g. --set gamma=2.05 (repeatable).
    /// A flag of the same setting wins: with --periods, --transient, --steps-per-period or
    /// --control given, a --set of periods, transient, steps_per_period or control.scheme is
    /// neither applied nor checked.
    #[arg(long = "set", value_name = "KEY=VALUE")]
    pub sets: Vec<String>,
    /// Section periods recorded (default: the preset's).
    #[arg(long, value_parser = positive_count)]
    pub periods: Option<usize>,
    /// Section periods discarded first (default: the preset's).
    #[arg(long, value_parser = count)]
    pub transient: Option<usize>,
    /// RK4 steps per section period (default: the preset's, usually 200).
    #[arg(long, value_parser = positive_count)]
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
        self.preset_with_scheme(self.control.as_deref())
    }

    /// [`CommonArgs::preset`] with the control scheme `scheme` (when given) switched on before
    /// `--set control.*` is read.
    pub fn preset_with_scheme(&self, scheme: Option<&str>) -> Result<Preset> {
        let mut p = Preset::load(&self.preset)?;
        if let Some(s) = scheme {
            p.control.scheme = crate::control::SchemeKind::parse(s)?;
        }
        p.apply_overrides(&self.sets_without_flags(scheme.is_some()))?;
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

    /// The `--set` entries whose setting no flag gives (the flag wins).
    fn sets_without_flags(&self, scheme_given: bool) -> Vec<&str> {
        let by_flag = |key: &str| match ParamId::parse(key) {
            Some(ParamId::Run(RunParam::Periods)) => self.periods.is_some(),
            Some(ParamId::Run(RunParam::Transient)) => self.transient.is_some(),
            Some(ParamId::Run(RunParam::StepsPerPeriod)) => self.steps_per_period.is_some(),
            _ => key == "control.scheme" && scheme_given,
        };
        self.sets
            .iter()
            .map(String::as_str)
            .filter(|s| !s.split_once('=').is_some_and(|(k, _)| by_flag(k.trim())))
            .collect()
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
