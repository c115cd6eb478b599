//! The parameter registry: one entry for every parameter a preset, `--set`, a sweep or the
//! dashboard can name — the model parameters (docs/model.md §1), the run settings (§3) and the
//! keys of the `[control]` table (§5). Each entry holds the name, the paper's symbol, a one-line
//! meaning, the kind of value, the rule the value must keep and the dashboard's first step;
//! control keys also say which schemes use them.
//!
//! The types that hold the values give typed access by the ids defined here:
//! `Params` (model) by [`ModelParam`], `Preset` (preset) by [`ParamId`] and
//! `ControlSpec` (control) by [`ControlParam`]. Setting a value is an `f64` in, never a
//! string formatted and parsed back. This module sits below the model and imports nothing but
//! the error type.

use crate::error::{fmt_num, Error, Result};

mod tables;

pub use tables::{CONTROL, MODEL, RUN};

/// An enum of parameter ids with `ALL`, its variants in order.
macro_rules! ids {
    ($(#[$doc:meta])* $name:ident { $($variant:ident),* $(,)? }) => {
        $(#[$doc])*
        #[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
        pub enum $name {
            $($variant),*
        }

        impl $name {
            /// Every value, in the order of the entries.
            pub const ALL: [$name; [$($name::$variant),*].len()] = [$($name::$variant),*];
        }
    };
}

ids! {
    /// A model parameter (docs/model.md §1), in the order of the docs.
    ModelParam { J11, J22, J33, J12, J13, J23, C, Rho, D, Eta, EtaS, Gamma }
}

ids! {
    /// A run setting of a preset: the initial state and how it is integrated (docs/model.md §3).
    RunParam { Beta0, V0, StepsPerPeriod, Transient, Periods, Section, Tau0 }
}

ids! {
    /// A key of the `[control]` table (docs/model.md §5).
    ControlParam {
        Scheme, Start, T0, Gamma2, Omega, K, TauD, Parameter, Zeta, MuMin, MuMax, Lambda, Eta, F,
        Phi, ModelError, Target, BetaS, Amplitude, TargetOmega, Phase, Offset, OrbitSet,
        OrbitTransient, Difference,
    }
}

/// Any parameter of the registry.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum ParamId {
    Model(ModelParam),
    Run(RunParam),
    Control(ControlParam),
}

/// Which control law is on (docs/model.md §5).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, serde::Serialize)]
#[serde(rename_all = "lowercase")]
pub enum SchemeKind {
    /// u = 0.
    #[default]
    None,
    /// u = T0 (paper §9 (1)).
    Torque,
    /// u = γ2 sin(Ωτ) (paper §9 (2), equation (9.1)).
    Periodic,
    /// u = K (β(τ − τd) − β(τ)) (paper §10, equation (10.1); Pyragas).
    Delayed,
    /// μ' = −ζ (β − βs) on a chosen parameter μ (paper §11, equation (11.2)).
    Adaptive,
    /// Sliding mode to a target βd(τ) (paper §12, docs/model.md §2 item 6).
    Sliding,
}

/// What adaptive or sliding-mode control steers to.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum TargetKind {
    /// A constant level βs (adaptive).
    Level,
    /// βd = A sin(ωτ + φ) + offset (sliding).
    Sinusoid,
    /// A periodic orbit recorded from the uncontrolled system at the parameters `orbit_set`.
    Orbit,
}

/// The kind of value a parameter takes.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Kind {
    /// A real number.
    Number,
    /// A real number that may be left unset (then the scheme does without it).
    Optional,
    /// A non-negative whole number.
    Count,
    /// A delay: a number of τ units, or a multiple of the section period written `"2T"`.
    Delay,
    /// One of a few words (`eta`/`eta_s`, a scheme name, `wrapped`/`raw`, …).
    Word,
    /// `key=value` parameter overrides separated by commas.
    Pairs,
}

impl Kind {
    /// Whether a number can be given for it (a sweep can vary it).
    pub fn is_numeric(self) -> bool {
        !matches!(self, Kind::Word | Kind::Pairs)
    }
}

/// The rule a numeric value must keep. Every rule except [`Rule::AboveFinite`] is checked on
/// finite values only: a non-finite value breaks "a finite number" first.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Rule {
    /// Any finite number.
    Finite,
    /// Strictly greater than the bound.
    Above(f64),
    /// At least the bound.
    AtLeast(f64),
    /// Anything but zero.
    NonZero,
    /// In [0, 1).
    Fraction,
    /// Strictly greater than the bound, and finite (for values whose finiteness is not checked
    /// before, such as the delay).
    AboveFinite(f64),
    /// In [lo, hi].
    Between(f64, f64),
    /// A rule with a remark on what its edge means.
    Noted(&'static Rule, &'static str),
}

impl Rule {
    /// Whether `x` keeps the rule.
    pub fn holds(&self, x: f64) -> bool {
        match *self {
            Rule::Finite => x.is_finite(),
            Rule::Above(b) => x > b,
            Rule::AtLeast(b) => x >= b,
            Rule::NonZero => x != 0.0,
            Rule::Between(lo, hi) => (lo..=hi).contains(&x),
            Rule::Fraction => (0.0..1.0).contains(&x),
            Rule::AboveFinite(b) => x.is_finite() && x > b,
            Rule::Noted(rule, _) => rule.holds(x),
        }
    }

    /// The rule as the error messages write it: "a finite number", "> 0", "in [0, 1)", ….
    pub fn text(&self) -> String {
        match *self {
            Rule::Finite => "a finite number".into(),
            Rule::Above(b) => format!("> {b}"),
            Rule::AtLeast(b) => format!(">= {b}"),
            Rule::NonZero => "non-zero".into(),
            Rule::Fraction => "in [0, 1)".into(),
            Rule::Between(lo, hi) => format!("in [{}, {}]", fmt_num(lo), fmt_num(hi)),
            Rule::AboveFinite(b) => format!("> {b} and finite"),
            Rule::Noted(rule, note) => format!("{} ({note})", rule.text()),
        }
    }

    /// `x` if it keeps the rule (and is finite, unless the rule says so itself), else the error
    /// naming `field`, the rule and the value.
    pub fn check(&self, field: &str, x: f64) -> Result<f64> {
        let broken = if !x.is_finite() && !matches!(self, Rule::AboveFinite(_)) {
            Rule::Finite
        } else if !self.holds(x) {
            *self
        } else {
            return Ok(x);
        };
        Err(Error::InvalidParameter {
            field: field.into(),
            rule: broken.text(),
            value: x,
        })
    }
}

/// Bound on |v| beyond which a run is declared divergent; also the rule of v0.
pub const V_LIMIT: f64 = 1e6;

/// Bound on |β| beyond which the state has lost the precision RK4 needs: 2³³ ≈ 8.6e9, the
/// magnitude where the spacing of doubles (ulp(β) = 2⁻¹⁹ ≈ 1.9e-6) exceeds 1e-6 rad, so β
/// could no longer follow the step's increments h·v (docs/model.md §3, "Step size"); also the rule of β0.
pub const BETA_LIMIT: f64 = 8_589_934_592.0;

/// Which control schemes read a parameter.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Uses {
    /// Not a control key, or a key of every scheme (`scheme`, `start`).
    Always,
    /// The parameters of these schemes.
    Schemes(&'static [SchemeKind]),
}

/// One parameter.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Entry {
    pub id: ParamId,
    /// The key: `gamma`, `beta0`, or a control key without its `control.` prefix (`K`).
    pub name: &'static str,
    /// Other spellings accepted on input (`k`, `t0`, `omega`).
    pub aliases: &'static [&'static str],
    /// The paper's symbol (the name itself where the paper has none).
    pub symbol: &'static str,
    /// What it is, in one line.
    pub meaning: &'static str,
    pub kind: Kind,
    /// The rule of a numeric value; `None` for words and lists (checked as they are read) and
    /// for counts (any whole number).
    pub rule: Option<Rule>,
    /// The dashboard's first step for ←/→ (a rung of [`STEP_LADDER`]).
    pub step: f64,
    /// Whether a preset file must give it.
    pub required: bool,
    pub uses: Uses,
    /// A control key shown only with this target.
    pub target: Option<TargetKind>,
}

impl Entry {
    /// The name error messages use: `gamma`, `beta0`, `control.K`.
    pub fn field(&self) -> String {
        match self.id {
            ParamId::Control(_) => format!("control.{}", self.name),
            _ => self.name.to_string(),
        }
    }

    /// Check `x` against the entry's rule (a count only against being finite); the error names
    /// the field.
    pub fn check(&self, x: f64) -> Result<f64> {
        self.rule.unwrap_or(Rule::Finite).check(&self.field(), x)
    }

    /// Whether `name` is this entry's name or one of its aliases.
    pub fn is_named(&self, name: &str) -> bool {
        self.name == name || self.aliases.contains(&name)
    }

    /// Whether scheme `scheme` reads this control key.
    pub fn used_by(&self, scheme: SchemeKind) -> bool {
        match self.uses {
            Uses::Always => true,
            Uses::Schemes(list) => list.contains(&scheme),
        }
    }

    /// The rung of [`STEP_LADDER`] the dashboard starts this parameter at.
    pub fn default_rung(&self) -> usize {
        rung_of(self.step)
    }

    /// The symbol with its subscript run on (η_s → ηs), for narrow columns.
    pub fn compact_symbol(&self) -> String {
        self.symbol.replace('_', "")
    }
}

/// Step sizes the dashboard's `[` and `]` move through.
pub const STEP_LADDER: [f64; 7] = [1e-5, 1e-4, 1e-3, 1e-2, 1e-1, 1.0, 10.0];

/// The first step of most parameters (0.01).
pub const DEFAULT_STEP: f64 = 0.01;

/// The rung of [`STEP_LADDER`] holding `step` (the nearest rung below for a step between
/// rungs, the lowest for one below them all).
pub fn rung_of(step: f64) -> usize {
    STEP_LADDER.iter().rposition(|s| *s <= step).unwrap_or(0)
}

impl ModelParam {
    pub fn entry(self) -> &'static Entry {
        &MODEL[self as usize]
    }

    pub fn name(self) -> &'static str {
        self.entry().name
    }

    /// The parameter named `name` (docs/model.md).
    pub fn parse(name: &str) -> Option<Self> {
        Self::ALL.into_iter().find(|p| p.name() == name)
    }
}

/// The model parameters in the order the dashboard's panel lists them (the ones people turn
/// first on top).
pub const PANEL_ORDER: [ModelParam; 12] = {
    use ModelParam::*;
    [Gamma, Eta, C, Rho, D, EtaS, J11, J22, J33, J12, J13, J23]
};

/// The names of `params`, in their order.
pub const fn model_names<const N: usize>(params: [ModelParam; N]) -> [&'static str; N] {
    let mut names = [""; N];
    let mut i = 0;
    while i < N {
        names[i] = MODEL[params[i] as usize].name;
        i += 1;
    }
    names
}

impl RunParam {
    pub fn entry(self) -> &'static Entry {
        &RUN[self as usize]
    }

    pub fn parse(name: &str) -> Option<Self> {
        Self::ALL.into_iter().find(|p| p.entry().name == name)
    }
}

impl ControlParam {
    pub fn entry(self) -> &'static Entry {
        &CONTROL[self as usize]
    }

    pub fn name(self) -> &'static str {
        self.entry().name
    }

    /// The control key `key` (its name or an alias), without the `control.` prefix.
    pub fn parse(key: &str) -> Option<Self> {
        Self::ALL.into_iter().find(|p| p.entry().is_named(key))
    }
}

impl ParamId {
    pub fn entry(self) -> &'static Entry {
        match self {
            ParamId::Model(p) => p.entry(),
            ParamId::Run(p) => p.entry(),
            ParamId::Control(p) => p.entry(),
        }
    }

    /// The parameter a `--set` key names: a model parameter, a run setting or `control.KEY`.
    pub fn parse(key: &str) -> Option<Self> {
        match key.strip_prefix("control.") {
            Some(k) => ControlParam::parse(k).map(ParamId::Control),
            None => ModelParam::parse(key)
                .map(ParamId::Model)
                .or_else(|| RunParam::parse(key).map(ParamId::Run)),
        }
    }
}

impl SchemeKind {
    /// All schemes in the dashboard's key order `1`–`6`.
    pub const ALL: [SchemeKind; 6] = [
        SchemeKind::None,
        SchemeKind::Torque,
        SchemeKind::Periodic,
        SchemeKind::Delayed,
        SchemeKind::Adaptive,
        SchemeKind::Sliding,
    ];

    /// The name used in presets and on the command line.
    pub fn name(self) -> &'static str {
        match self {
            SchemeKind::None => "none",
            SchemeKind::Torque => "torque",
            SchemeKind::Periodic => "periodic",
            SchemeKind::Delayed => "delayed",
            SchemeKind::Adaptive => "adaptive",
            SchemeKind::Sliding => "sliding",
        }
    }

    /// Parse a scheme name.
    pub fn parse(text: &str) -> Result<Self> {
        let t = text.trim();
        SchemeKind::ALL
            .into_iter()
            .find(|s| s.name() == t)
            .ok_or_else(|| {
                Error::Input(format!(
                    "unknown control scheme '{t}'; schemes are {}",
                    SchemeKind::ALL.map(SchemeKind::name).join(", ")
                ))
            })
    }

    /// This scheme's parameters (besides `scheme` and `start`), in order.
    pub fn params(self) -> impl Iterator<Item = ControlParam> {
        ControlParam::ALL
            .into_iter()
            .filter(move |p| matches!(p.entry().uses, Uses::Schemes(list) if list.contains(&self)))
    }

    /// The keys of this scheme's parameters (besides `scheme` and `start`).
    pub fn keys(self) -> Vec<&'static str> {
        self.params().map(ControlParam::name).collect()
    }
}

impl TargetKind {
    /// The name used in presets and on the command line.
    pub fn name(self) -> &'static str {
        match self {
            TargetKind::Level => "level",
            TargetKind::Sinusoid => "sinusoid",
            TargetKind::Orbit => "orbit",
        }
    }
}

/// Check that every value of `entries` (as `value` reads it; `None` for words) is finite; the
/// error names the first that is not.
pub fn check_finite(entries: &[Entry], value: impl Fn(ParamId) -> Option<f64>) -> Result<()> {
    for e in entries {
        if let Some(x) = value(e.id) {
            Rule::Finite.check(&e.field(), x)?;
        }
    }
    Ok(())
}

/// Check every value of `entries` against its entry's rule; the error names the first that
/// breaks one.
pub fn check_rules(entries: &[Entry], value: impl Fn(ParamId) -> Option<f64>) -> Result<()> {
    for e in entries {
        if let (Some(rule), Some(x)) = (e.rule, value(e.id)) {
            rule.check(&e.field(), x)?;
        }
    }
    Ok(())
}

/// `x` as a count, or the error naming `field`: a count is a non-negative whole number.
pub fn whole(field: &str, x: f64) -> Result<usize> {
    if x.is_finite() && x >= 0.0 && x.fract() == 0.0 && x <= usize::MAX as f64 {
        Ok(x as usize)
    } else {
        Err(Error::InvalidParameter {
            field: field.into(),
            rule: "a non-negative whole number".into(),
            value: x,
        })
    }
}

/// The names of `entries` joined by ", " (for messages that list the keys).
pub fn names(entries: &[Entry]) -> String {
    entries
        .iter()
        .map(|e| e.name)
        .collect::<Vec<_>>()
        .join(", ")
}

/// Every entry: the model parameters, the run settings, the control keys.
pub fn entries() -> impl Iterator<Item = &'static Entry> {
    MODEL.iter().chain(&RUN).chain(&CONTROL)
}

/// The paper's symbol of a model parameter name (γ, η_s, J11, …); any other name (a control key)
/// comes back unchanged.
pub fn paper_symbol(name: &str) -> &str {
    ModelParam::parse(name).map_or(name, |p| p.entry().symbol)
}

/// How [`linspace`] rounds.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Spacing {
    /// `from + i·step`, step = (to − from)/(n − 1), the last value exactly `to`: numpy's
    /// `linspace` bit for bit (sweeps and regime maps, the benchmark workload).
    Numpy,
    /// `from + (to − from)·i/(n − 1)` (stability charts, Melnikov ranges, control scans).
    Fraction,
}

/// `n` evenly spaced values from `from` to `to`, both included (`[from]` for n = 1).
pub fn linspace(from: f64, to: f64, n: usize, spacing: Spacing) -> Vec<f64> {
    if n == 1 {
        return vec![from];
    }
    let last = n.saturating_sub(1) as f64;
    // a range whose width (Numpy) or width × (n − 1) (Fraction) is beyond f64, such as −1e308
    // to 1e308: split at the fraction instead, so every value stays in [from, to]
    let overflows = match spacing {
        Spacing::Numpy => !(to - from).is_finite(),
        Spacing::Fraction => !((to - from) * last).is_finite(),
    };
    if overflows {
        return (0..n)
            .map(|i| {
                let t = i as f64 / last;
                (from - from * t) + to * t
            })
            .collect();
    }
    match spacing {
        Spacing::Numpy => {
            let step = (to - from) / last;
            let mut v: Vec<f64> = (0..n).map(|i| i as f64 * step + from).collect();
            if let Some(end) = v.last_mut() {
                *end = to;
            }
            v
        }
        Spacing::Fraction => (0..n)
            .map(|i| from + (to - from) * i as f64 / last)
            .collect(),
    }
}

#[cfg(test)]
mod tests;
