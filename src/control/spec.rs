//! The `[control]` table of a preset and the `--set control.KEY=VALUE` overrides: which scheme is
//! on (docs/model.md §5) and every scheme's parameters. The keys, their aliases, kinds, rules and
//! schemes are the entries of [`registry::CONTROL`]. Each key is checked as it is set, so a TOML
//! error can name the file, line and column of the offending value.

use std::collections::BTreeMap;

use crate::error::{Error, Result};
use crate::registry::{self, ControlParam, Kind, Rule};

pub use crate::registry::{SchemeKind, TargetKind};

/// Whether `key` is a control key or one of its aliases.
pub fn is_control_key(key: &str) -> bool {
    ControlParam::parse(key).is_some()
}

/// The keys of the `[control]` table, for messages.
fn key_list() -> String {
    registry::names(&registry::CONTROL)
}

/// The delay τd: a multiple of the section period (`"2T"`) or a time in units of τ.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Delay {
    /// τd = n·Ts.
    Periods(f64),
    /// τd in units of τ.
    Time(f64),
}

impl Delay {
    /// τd in units of τ for section period `period`.
    pub fn resolve(self, period: f64) -> f64 {
        match self {
            Delay::Periods(n) => n * period,
            Delay::Time(t) => t,
        }
    }

    /// `"2T"`, `"0.5T"`, `"T"` or a number; must be finite and > 0.
    pub fn parse(text: &str) -> Result<Self> {
        let t = text.trim();
        let bad = || {
            Error::Input(format!(
                "control.tau_d = '{t}': give a number of τ units (e.g. 6.283) or a multiple of \
                 the drive period (e.g. \"2T\")"
            ))
        };
        let d = if let Some(n) = t.strip_suffix('T') {
            let n = n.trim();
            let n = if n.is_empty() {
                1.0
            } else {
                n.parse::<f64>().map_err(|_| bad())?
            };
            Delay::Periods(n)
        } else {
            Delay::Time(t.parse::<f64>().map_err(|_| bad())?)
        };
        let v = match d {
            Delay::Periods(n) | Delay::Time(n) => n,
        };
        ControlParam::TauD.entry().check(v)?;
        Ok(d)
    }

    fn text(self) -> String {
        match self {
            Delay::Periods(n) => format!("{n}T"),
            Delay::Time(t) => format!("{t}"),
        }
    }
}

/// How an angle difference (delayed feedback, target errors) is formed (docs/model.md §5).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Difference {
    /// Wrapped to (−π, π]: vanishes on rotating orbits too (default).
    #[default]
    Wrapped,
    /// The raw difference of unwrapped angles (the paper's form; never vanishes on a rotation).
    Raw,
}

impl Difference {
    /// Apply to a raw angle difference.
    #[inline(always)]
    pub fn apply(self, delta: f64) -> f64 {
        match self {
            Difference::Wrapped => {
                if delta > -std::f64::consts::PI && delta <= std::f64::consts::PI {
                    delta
                } else {
                    crate::model::wrap_angle(delta)
                }
            }
            Difference::Raw => delta,
        }
    }
}

/// The parameter adaptive control turns into a state variable.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum AdaptedParam {
    /// The damping c.
    C,
    /// The vibration amplitude γ.
    #[default]
    Gamma,
}

impl AdaptedParam {
    pub fn name(self) -> &'static str {
        match self {
            AdaptedParam::C => "c",
            AdaptedParam::Gamma => "gamma",
        }
    }
}

/// All control settings: the active scheme and the parameters of every scheme (so switching
/// scheme keeps each one's values, as the TUI needs).
#[derive(Debug, Clone, PartialEq)]
pub struct ControlSpec {
    pub scheme: SchemeKind,
    /// Time τ at which the control switches on.
    pub start: f64,
    /// Constant torque T0.
    pub t0: f64,
    /// Second periodic torque amplitude γ2 and frequency Ω.
    pub gamma2: f64,
    pub omega: f64,
    /// Delayed feedback gain K and delay τd.
    pub k: f64,
    pub tau_d: Delay,
    /// Wrapped or raw angle differences (delayed feedback and target errors).
    pub difference: Difference,
    /// Adaptive: the adapted parameter, stiffness ζ and bounds on μ.
    pub parameter: AdaptedParam,
    pub zeta: f64,
    pub mu_min: Option<f64>,
    pub mu_max: Option<f64>,
    /// Target of adaptive (level, orbit) and sliding (sinusoid, orbit) control.
    pub target: Option<TargetKind>,
    /// Adaptive level βs.
    pub beta_s: f64,
    /// `key=value` parameter overrides at which the target orbit is recorded.
    pub orbit_set: Vec<String>,
    /// Section periods discarded before the target orbit is recorded (default 500).
    pub orbit_transient: usize,
    /// Sliding mode: surface slope λ, reaching gain η, bound F ≥ |f − f̂|, boundary layer Φ
    /// (0 = pure sgn), relative error of the model f̂.
    pub lambda: f64,
    pub eta: f64,
    pub f_bound: f64,
    pub phi: f64,
    pub model_error: f64,
    /// Sinusoidal target A sin(ωτ + φ) + offset; ω = η when `target_omega` is unset.
    pub amplitude: f64,
    pub target_omega: Option<f64>,
    pub phase: f64,
    pub offset: f64,
}

impl ControlSpec {
    /// The fastest rate the active law adds to the closed loop, and what sets it (docs/model.md
    /// §3, "Step size"; docs/control.md): inside the sliding layer u has ∂u/∂s = −(F + η)/Φ, so
    /// s relaxes at (F + η)/Φ (infinite for pure sgn, Φ = 0), beside the surface slope λ;
    /// delayed feedback adds a spring of stiffness K (rate √|K|); the periodic torque drives at
    /// Ω. None for the constant torque and the adaptive law, which add no rate of their own (a
    /// spin-up the step cannot follow is caught by the speed bound).
    pub fn fastest_rate(&self) -> Option<(f64, String)> {
        let n = crate::error::fmt_num;
        match self.scheme {
            SchemeKind::Sliding => {
                let layer = if self.phi > 0.0 {
                    (self.f_bound + self.eta) / self.phi
                } else {
                    f64::INFINITY
                };
                Some(if layer >= self.lambda.abs() {
                    (
                        layer,
                        format!(
                            "control.phi = {} (the boundary layer relaxes at (F + eta)/phi)",
                            n(self.phi)
                        ),
                    )
                } else {
                    (
                        self.lambda.abs(),
                        format!("control.lambda = {}", n(self.lambda)),
                    )
                })
            }
            SchemeKind::Delayed => {
                Some((self.k.abs().sqrt(), format!("control.K = {}", n(self.k))))
            }
            SchemeKind::Periodic => Some((
                self.omega.abs(),
                format!("control.Omega = {}", n(self.omega)),
            )),
            _ => None,
        }
    }
}

impl Default for ControlSpec {
    fn default() -> Self {
        ControlSpec {
            scheme: SchemeKind::None,
            start: 0.0,
            t0: 0.8,
            gamma2: 1.0,
            omega: 1.0,
            k: 0.02,
            tau_d: Delay::Periods(1.0),
            difference: Difference::Wrapped,
            parameter: AdaptedParam::Gamma,
            zeta: 0.01,
            mu_min: None,
            mu_max: None,
            target: None,
            beta_s: 0.0,
            orbit_set: Vec::new(),
            orbit_transient: 500,
            lambda: 2.0,
            eta: 0.5,
            f_bound: 1.0,
            phi: 0.05,
            model_error: 0.1,
            amplitude: 1.0,
            target_omega: None,
            phase: 0.0,
            offset: std::f64::consts::PI,
        }
    }
}

impl ControlSpec {
    /// A spec with `scheme` on and every parameter at its default.
    pub fn with_scheme(scheme: SchemeKind) -> Self {
        ControlSpec {
            scheme,
            ..Default::default()
        }
    }

    /// Whether any control is on.
    pub fn is_active(&self) -> bool {
        self.scheme != SchemeKind::None
    }

    /// Set one key from text (a `--set control.KEY=VALUE` or a `[control]` entry), checking the
    /// value's own rule ([`registry::CONTROL`]) at once. Messages name the key as spelled.
    pub fn set(&mut self, key: &str, value: &str) -> Result<()> {
        let v = value.trim();
        let Some(p) = ControlParam::parse(key) else {
            return Err(Error::Input(format!(
                "unknown control key '{key}'; keys are {}",
                key_list()
            )));
        };
        match p {
            ControlParam::Scheme => self.scheme = SchemeKind::parse(v)?,
            ControlParam::TauD => self.tau_d = Delay::parse(v)?,
            ControlParam::Difference => {
                self.difference = match v {
                    "wrapped" => Difference::Wrapped,
                    "raw" => Difference::Raw,
                    _ => {
                        return Err(Error::Input(format!(
                            "control.difference = '{v}': must be 'wrapped' (to (−π, π]) or 'raw'"
                        )))
                    }
                }
            }
            ControlParam::Parameter => {
                self.parameter = match v {
                    "c" => AdaptedParam::C,
                    "gamma" => AdaptedParam::Gamma,
                    _ => {
                        return Err(Error::Input(format!(
                        "control.parameter = '{v}': the adapted parameter must be 'c' or 'gamma'"
                    )))
                    }
                }
            }
            ControlParam::Target => {
                self.target = Some(match v {
                    "level" => TargetKind::Level,
                    "sinusoid" => TargetKind::Sinusoid,
                    "orbit" => TargetKind::Orbit,
                    _ => {
                        return Err(Error::Input(format!(
                            "control.target = '{v}': must be 'level' (adaptive), 'sinusoid' \
                             (sliding) or 'orbit' (both)"
                        )))
                    }
                })
            }
            ControlParam::OrbitSet => {
                let sets: Vec<String> = v
                    .split(',')
                    .map(|s| s.trim().to_string())
                    .filter(|s| !s.is_empty())
                    .collect();
                for s in &sets {
                    if !s.contains('=') {
                        return Err(Error::Input(format!(
                            "control.orbit_set = '{v}': expected key=value pairs separated by \
                             commas, e.g. \"gamma=1.9\""
                        )));
                    }
                }
                self.orbit_set = sets;
            }
            ControlParam::OrbitTransient => {
                self.orbit_transient = v.parse::<usize>().map_err(|_| {
                    Error::Input(format!(
                        "control.{key} = '{v}': not a non-negative whole number"
                    ))
                })?
            }
            _ => {
                let x = v
                    .parse::<f64>()
                    .map_err(|_| Error::Input(format!("control.{key} = '{v}': not a number")))?;
                let rule = p.entry().rule.unwrap_or(Rule::Finite);
                self.assign(p, rule.check(&format!("control.{key}"), x)?)?;
            }
        }
        Ok(())
    }

    /// Set a numeric key to `x`, checked against its rule; the delay is set in units of τ, a
    /// count must be whole. Words and lists are set from text only ([`ControlSpec::set`]).
    pub fn set_value(&mut self, p: ControlParam, x: f64) -> Result<()> {
        let entry = p.entry();
        if entry.kind == Kind::Count {
            self.orbit_transient = registry::whole(&entry.field(), x)?;
            return Ok(());
        }
        self.assign(p, entry.check(x)?)
    }

    /// Store a checked number in the field of `p` (a real number, an optional one, the delay).
    fn assign(&mut self, p: ControlParam, x: f64) -> Result<()> {
        use ControlParam as P;
        match p {
            P::Start => self.start = x,
            P::T0 => self.t0 = x,
            P::Gamma2 => self.gamma2 = x,
            P::Omega => self.omega = x,
            P::K => self.k = x,
            P::TauD => self.tau_d = Delay::Time(x),
            P::Zeta => self.zeta = x,
            P::MuMin => self.mu_min = Some(x),
            P::MuMax => self.mu_max = Some(x),
            P::Lambda => self.lambda = x,
            P::Eta => self.eta = x,
            P::F => self.f_bound = x,
            P::Phi => self.phi = x,
            P::ModelError => self.model_error = x,
            P::BetaS => self.beta_s = x,
            P::Amplitude => self.amplitude = x,
            P::TargetOmega => self.target_omega = Some(x),
            P::Phase => self.phase = x,
            P::Offset => self.offset = x,
            P::Scheme
            | P::Parameter
            | P::Target
            | P::OrbitSet
            | P::OrbitTransient
            | P::Difference => {
                return Err(Error::Input(format!(
                    "control.{} is not a real number: set it from text",
                    p.name()
                )))
            }
        }
        Ok(())
    }

    /// The value of a key that holds a real number (`None` for words, lists, counts, the delay
    /// and unset optional keys).
    pub fn value(&self, p: ControlParam) -> Option<f64> {
        use ControlParam as P;
        Some(match p {
            P::Start => self.start,
            P::T0 => self.t0,
            P::Gamma2 => self.gamma2,
            P::Omega => self.omega,
            P::K => self.k,
            P::Zeta => self.zeta,
            P::BetaS => self.beta_s,
            P::Lambda => self.lambda,
            P::Eta => self.eta,
            P::F => self.f_bound,
            P::Phi => self.phi,
            P::ModelError => self.model_error,
            P::Amplitude => self.amplitude,
            P::Phase => self.phase,
            P::Offset => self.offset,
            P::MuMin => self.mu_min?,
            P::MuMax => self.mu_max?,
            P::TargetOmega => self.target_omega?,
            P::Scheme
            | P::TauD
            | P::Parameter
            | P::Target
            | P::OrbitSet
            | P::OrbitTransient
            | P::Difference => return None,
        })
    }

    /// The value of a numeric key by name or alias (for scans and the TUI's parameter panel).
    pub fn get(&self, key: &str) -> Option<f64> {
        self.value(ControlParam::parse(key)?)
    }

    /// Whether `key` belongs to the active scheme (`scheme` and `start` always do).
    pub fn key_applies(&self, key: &str) -> bool {
        ControlParam::parse(key).is_some_and(|p| p.entry().used_by(self.scheme))
    }

    /// Rules that involve several keys (the per-key rules are checked by [`ControlSpec::set`]).
    pub fn validate(&self) -> Result<()> {
        let need_target = |allowed: &[TargetKind]| -> Result<TargetKind> {
            match self.target {
                None => Err(Error::Input(format!(
                    "control.target is missing: scheme {} needs a target ({})",
                    self.scheme.name(),
                    allowed
                        .iter()
                        .map(|t| format!("'{}'", t.name()))
                        .collect::<Vec<_>>()
                        .join(" or ")
                ))),
                Some(t) if !allowed.contains(&t) => Err(Error::Input(format!(
                    "control.target = '{}' does not apply to scheme {}; use {}",
                    t.name(),
                    self.scheme.name(),
                    allowed
                        .iter()
                        .map(|t| format!("'{}'", t.name()))
                        .collect::<Vec<_>>()
                        .join(" or ")
                ))),
                Some(t) => Ok(t),
            }
        };
        ControlParam::Start.entry().check(self.start)?;
        let target = match self.scheme {
            SchemeKind::Adaptive => Some(need_target(&[TargetKind::Level, TargetKind::Orbit])?),
            SchemeKind::Sliding => Some(need_target(&[TargetKind::Sinusoid, TargetKind::Orbit])?),
            _ => None,
        };
        if target == Some(TargetKind::Orbit) && self.orbit_set.is_empty() {
            return Err(Error::Input(
                "control.orbit_set is missing: target 'orbit' records the periodic orbit of the \
                 uncontrolled system at other parameters, e.g. orbit_set = \"gamma=1.9\""
                    .into(),
            ));
        }
        if let (Some(lo), Some(hi)) = (self.mu_min, self.mu_max) {
            if lo > hi {
                return Err(Error::InvalidParameter {
                    field: "control.mu_min".into(),
                    rule: format!("<= control.mu_max = {hi}"),
                    value: lo,
                });
            }
        }
        Ok(())
    }

    /// The active scheme's keys and values as text, in the order of [`SchemeKind::keys`]
    /// (unset optional keys, and keys of another target, are left out). `scheme` and `start`
    /// come first.
    pub fn entries(&self) -> Vec<(&'static str, String)> {
        let mut out = vec![("scheme", self.scheme.name().to_string())];
        if self.scheme == SchemeKind::None {
            return out;
        }
        out.push(("start", self.start.to_string()));
        for p in self.scheme.params() {
            let e = p.entry();
            if e.target.is_some() && e.target != self.target {
                continue;
            }
            let text = match p {
                ControlParam::TauD => Some(self.tau_d.text()),
                ControlParam::Difference => Some(
                    match self.difference {
                        Difference::Wrapped => "wrapped",
                        Difference::Raw => "raw",
                    }
                    .to_string(),
                ),
                ControlParam::Parameter => Some(self.parameter.name().to_string()),
                ControlParam::Target => self.target.map(|t| t.name().to_string()),
                ControlParam::OrbitSet => {
                    (!self.orbit_set.is_empty()).then(|| self.orbit_set.join(","))
                }
                ControlParam::OrbitTransient => Some(self.orbit_transient.to_string()),
                _ => self.value(p).map(|x| x.to_string()),
            };
            if let Some(t) = text {
                out.push((e.name, t));
            }
        }
        out
    }

    /// Read a parsed `[control]` table; every error names the line and column (via `locate`,
    /// which turns a byte span into "origin:line:col").
    pub fn from_table(
        table: &BTreeMap<toml::Spanned<String>, toml::Spanned<toml::Value>>,
        locate: &dyn Fn(std::ops::Range<usize>) -> String,
    ) -> Result<Self> {
        let mut spec = ControlSpec::default();
        // the scheme first, so the other keys can be checked against it
        let scheme_entry = table.iter().find(|(k, _)| k.get_ref() == "scheme");
        let Some((_, scheme_value)) = scheme_entry else {
            let at = table
                .keys()
                .next()
                .map_or_else(|| locate(0..0), |k| locate(k.span()));
            return Err(Error::Preset(format!(
                "{at}: the [control] table needs scheme = {}",
                SchemeKind::ALL
                    .map(|s| format!("\"{}\"", s.name()))
                    .join("|")
            )));
        };
        for (key, value) in std::iter::once(("scheme", scheme_value)).chain(
            table
                .iter()
                .filter(|(k, _)| k.get_ref() != "scheme")
                .map(|(k, v)| (k.get_ref().as_str(), v)),
        ) {
            let at = || locate(value.span());
            let text = match value.get_ref() {
                toml::Value::String(s) => s.clone(),
                toml::Value::Integer(i) => i.to_string(),
                toml::Value::Float(f) => f.to_string(),
                other => {
                    return Err(Error::Preset(format!(
                        "{}: control.{key}: expected a number or a string, found {}",
                        at(),
                        other.type_str()
                    )))
                }
            };
            if !is_control_key(key) {
                let key_span = table
                    .keys()
                    .find(|k| k.get_ref() == key)
                    .map_or(value.span(), |k| k.span());
                return Err(Error::Preset(format!(
                    "{}: unknown control key '{key}'; keys are {}",
                    locate(key_span),
                    key_list()
                )));
            }
            spec.set(key, &text)
                .map_err(|e| Error::Preset(format!("{}: {e}", at())))?;
            if !spec.key_applies(key) {
                return Err(Error::Preset(format!(
                    "{}: control.{key} is not a parameter of scheme {} (its keys: start{}{})",
                    at(),
                    spec.scheme.name(),
                    if spec.scheme.keys().is_empty() {
                        ""
                    } else {
                        ", "
                    },
                    spec.scheme.keys().join(", ")
                )));
            }
        }
        spec.validate().map_err(|e| {
            let at = table
                .keys()
                .next()
                .map_or_else(|| locate(0..0), |k| locate(k.span()));
            Error::Preset(format!("{at}: {e}"))
        })?;
        Ok(spec)
    }

    /// The `[control]` table of this spec (active scheme's keys only), for saving presets:
    /// real numbers as floats, counts as integers, everything else as strings.
    pub fn to_table(&self) -> BTreeMap<toml::Spanned<String>, toml::Spanned<toml::Value>> {
        self.entries()
            .into_iter()
            .map(|(k, text)| {
                let kind = ControlParam::parse(k).map(|p| p.entry().kind);
                let value = match (kind, text.parse::<f64>()) {
                    (Some(Kind::Number | Kind::Optional), Ok(x)) => toml::Value::Float(x),
                    (Some(Kind::Count), Ok(x)) => toml::Value::Integer(x as i64),
                    _ => toml::Value::String(text),
                };
                (
                    toml::Spanned::new(0..0, k.to_string()),
                    toml::Spanned::new(0..0, value),
                )
            })
            .collect()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn delay_forms() {
        assert_eq!(Delay::parse("2T").unwrap(), Delay::Periods(2.0));
        assert_eq!(Delay::parse("T").unwrap(), Delay::Periods(1.0));
        assert_eq!(Delay::parse("6.5").unwrap(), Delay::Time(6.5));
        assert!(Delay::parse("0").is_err());
        assert!(Delay::parse("-1T").is_err());
        assert!(Delay::parse("abc").is_err());
        assert!(
            (Delay::Periods(2.0).resolve(std::f64::consts::PI) - 2.0 * std::f64::consts::PI).abs()
                < 1e-15
        );
    }

    #[test]
    fn entries_round_trip_through_set() {
        let mut s = ControlSpec::with_scheme(SchemeKind::Sliding);
        s.set("target", "orbit").unwrap();
        s.set("orbit_set", "gamma=1.9,c=0.25").unwrap();
        s.set("phi", "0.1").unwrap();
        let mut t = ControlSpec::default();
        for (k, v) in s.entries() {
            t.set(k, &v).unwrap();
        }
        assert_eq!(s, t);
    }
}
