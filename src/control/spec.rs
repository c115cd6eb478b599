//! The `[control]` table of a preset and the `--set control.KEY=VALUE` overrides: which scheme is
//! on (docs/model.md §5) and every scheme's parameters. Each key is checked as it is set, so a TOML
//! error can name the file, line and column of the offending value.

use std::collections::BTreeMap;

use crate::error::{Error, Result};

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

impl SchemeKind {
    /// All schemes in the TUI's key order `1`–`6`.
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
                    "unknown control scheme '{t}'; schemes are none, torque, periodic, delayed, \
                     adaptive, sliding"
                ))
            })
    }

    /// The keys of this scheme's parameters (besides `scheme` and `start`).
    pub fn keys(self) -> &'static [&'static str] {
        match self {
            SchemeKind::None => &[],
            SchemeKind::Torque => &["T0"],
            SchemeKind::Periodic => &["gamma2", "Omega"],
            SchemeKind::Delayed => &["K", "tau_d", "difference"],
            SchemeKind::Adaptive => &[
                "parameter",
                "zeta",
                "mu_min",
                "mu_max",
                "target",
                "beta_s",
                "orbit_set",
                "orbit_transient",
                "difference",
            ],
            SchemeKind::Sliding => &[
                "lambda",
                "eta",
                "F",
                "phi",
                "model_error",
                "target",
                "amplitude",
                "target_omega",
                "phase",
                "offset",
                "orbit_set",
                "orbit_transient",
                "difference",
            ],
        }
    }
}

/// Every key of the `[control]` table.
pub const CONTROL_KEYS: [&str; 25] = [
    "scheme",
    "start",
    "T0",
    "gamma2",
    "Omega",
    "K",
    "tau_d",
    "difference",
    "parameter",
    "zeta",
    "mu_min",
    "mu_max",
    "target",
    "beta_s",
    "orbit_set",
    "orbit_transient",
    "lambda",
    "eta",
    "F",
    "phi",
    "model_error",
    "amplitude",
    "target_omega",
    "phase",
    "offset",
];

/// Lower-case spellings accepted on input for `K`, `T0` and `Omega`.
pub const CONTROL_KEY_ALIASES: [&str; 3] = ["k", "t0", "omega"];

/// Whether `key` is a control key or one of its aliases.
pub fn is_control_key(key: &str) -> bool {
    CONTROL_KEYS.contains(&key) || CONTROL_KEY_ALIASES.contains(&key)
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
        if !v.is_finite() || v <= 0.0 {
            return Err(Error::InvalidParameter {
                field: "control.tau_d".into(),
                rule: "> 0 and finite".into(),
                value: v,
            });
        }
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

impl TargetKind {
    fn name(self) -> &'static str {
        match self {
            TargetKind::Level => "level",
            TargetKind::Sinusoid => "sinusoid",
            TargetKind::Orbit => "orbit",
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

fn number(key: &str, value: &str) -> Result<f64> {
    let x = value
        .trim()
        .parse::<f64>()
        .map_err(|_| Error::Input(format!("control.{key} = '{}': not a number", value.trim())))?;
    if !x.is_finite() {
        return Err(Error::InvalidParameter {
            field: format!("control.{key}"),
            rule: "a finite number".into(),
            value: x,
        });
    }
    Ok(x)
}

fn checked(key: &str, x: f64, ok: bool, rule: &str) -> Result<f64> {
    if ok {
        Ok(x)
    } else {
        Err(Error::InvalidParameter {
            field: format!("control.{key}"),
            rule: rule.into(),
            value: x,
        })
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
    /// value's own rule at once.
    pub fn set(&mut self, key: &str, value: &str) -> Result<()> {
        let v = value.trim();
        let num = || number(key, v);
        match key {
            "scheme" => self.scheme = SchemeKind::parse(v)?,
            "start" => self.start = num()?,
            "T0" | "t0" => self.t0 = num()?,
            "gamma2" => self.gamma2 = num()?,
            "Omega" | "omega" => {
                let x = num()?;
                self.omega = checked(key, x, x > 0.0, "> 0")?;
            }
            "K" | "k" => self.k = num()?,
            "tau_d" => self.tau_d = Delay::parse(v)?,
            "difference" => {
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
            "parameter" => {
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
            "zeta" => {
                let x = num()?;
                self.zeta = checked(key, x, x != 0.0, "non-zero")?;
            }
            "mu_min" => self.mu_min = Some(num()?),
            "mu_max" => self.mu_max = Some(num()?),
            "target" => {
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
            "beta_s" => self.beta_s = num()?,
            "orbit_set" => {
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
            "orbit_transient" => {
                self.orbit_transient = v.parse::<usize>().map_err(|_| {
                    Error::Input(format!(
                        "control.orbit_transient = '{v}': not a non-negative whole number"
                    ))
                })?
            }
            "lambda" => {
                let x = num()?;
                self.lambda = checked(key, x, x > 0.0, "> 0")?;
            }
            "eta" => {
                let x = num()?;
                self.eta = checked(key, x, x > 0.0, "> 0")?;
            }
            "F" => {
                let x = num()?;
                self.f_bound = checked(key, x, x >= 0.0, ">= 0")?;
            }
            "phi" => {
                let x = num()?;
                self.phi = checked(key, x, x >= 0.0, ">= 0 (0 = pure sgn)")?;
            }
            "model_error" => {
                let x = num()?;
                self.model_error = checked(key, x, x > -1.0, "> -1")?;
            }
            "amplitude" => self.amplitude = num()?,
            "target_omega" => {
                let x = num()?;
                self.target_omega = Some(checked(key, x, x > 0.0, "> 0")?);
            }
            "phase" => self.phase = num()?,
            "offset" => self.offset = num()?,
            _ => {
                return Err(Error::Input(format!(
                    "unknown control key '{key}'; keys are {}",
                    CONTROL_KEYS.join(", ")
                )))
            }
        }
        Ok(())
    }

    /// The value of a numeric key (for scans and the TUI's parameter panel).
    pub fn get(&self, key: &str) -> Option<f64> {
        Some(match key {
            "start" => self.start,
            "T0" | "t0" => self.t0,
            "gamma2" => self.gamma2,
            "Omega" | "omega" => self.omega,
            "K" | "k" => self.k,
            "zeta" => self.zeta,
            "beta_s" => self.beta_s,
            "lambda" => self.lambda,
            "eta" => self.eta,
            "F" => self.f_bound,
            "phi" => self.phi,
            "model_error" => self.model_error,
            "amplitude" => self.amplitude,
            "phase" => self.phase,
            "offset" => self.offset,
            "mu_min" => self.mu_min?,
            "mu_max" => self.mu_max?,
            "target_omega" => self.target_omega?,
            _ => return None,
        })
    }

    /// Whether `key` belongs to the active scheme (`scheme` and `start` always do).
    pub fn key_applies(&self, key: &str) -> bool {
        let canon = match key {
            "k" => "K",
            "t0" => "T0",
            "omega" => "Omega",
            k => k,
        };
        canon == "scheme" || canon == "start" || self.scheme.keys().contains(&canon)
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
        if !self.start.is_finite() {
            return Err(Error::InvalidParameter {
                field: "control.start".into(),
                rule: "a finite number".into(),
                value: self.start,
            });
        }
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
    /// (unset optional keys are left out). `scheme` and `start` come first.
    pub fn entries(&self) -> Vec<(&'static str, String)> {
        let mut out = vec![("scheme", self.scheme.name().to_string())];
        if self.scheme == SchemeKind::None {
            return out;
        }
        out.push(("start", self.start.to_string()));
        for &key in self.scheme.keys() {
            let for_target = match key {
                "beta_s" => Some(TargetKind::Level),
                "amplitude" | "target_omega" | "phase" | "offset" => Some(TargetKind::Sinusoid),
                "orbit_set" | "orbit_transient" => Some(TargetKind::Orbit),
                _ => None,
            };
            if for_target.is_some() && for_target != self.target {
                continue;
            }
            let text = match key {
                "tau_d" => Some(self.tau_d.text()),
                "difference" => Some(
                    match self.difference {
                        Difference::Wrapped => "wrapped",
                        Difference::Raw => "raw",
                    }
                    .to_string(),
                ),
                "parameter" => Some(self.parameter.name().to_string()),
                "target" => self.target.map(|t| t.name().to_string()),
                "orbit_set" => (!self.orbit_set.is_empty()).then(|| self.orbit_set.join(",")),
                "orbit_transient" => Some(self.orbit_transient.to_string()),
                k => self.get(k).map(|x| x.to_string()),
            };
            if let Some(t) = text {
                out.push((key, t));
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
                "{at}: the [control] table needs scheme = \"none\"|\"torque\"|\"periodic\"|\
                 \"delayed\"|\"adaptive\"|\"sliding\""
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
                    CONTROL_KEYS.join(", ")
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

    /// The `[control]` table of this spec (active scheme's keys only), for saving presets.
    pub fn to_table(&self) -> BTreeMap<toml::Spanned<String>, toml::Spanned<toml::Value>> {
        self.entries()
            .into_iter()
            .map(|(k, text)| {
                let value = match text.parse::<f64>() {
                    Ok(x) if !matches!(k, "tau_d" | "orbit_set" | "scheme" | "target") => {
                        if k == "orbit_transient" {
                            toml::Value::Integer(x as i64)
                        } else {
                            toml::Value::Float(x)
                        }
                    }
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
