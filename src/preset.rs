//! Presets: named parameter sets in TOML (`presets/*.toml`, embedded in the binary), loadable by
//! name or path, overridable key by key (`--set gamma=2.05`). Every error names the file, line
//! and column, or the key.

use serde::{Deserialize, Serialize};

use crate::control::ControlSpec;
use crate::error::{Error, Result};
use crate::integrate::{Rk4, Section, Trajectory};
use crate::model::{Model, Params, PARAM_NAMES};

/// The bundled presets: (name, TOML text).
pub const BUNDLED: &[(&str, &str)] = &[
    ("chaos", include_str!("../presets/chaos.toml")),
    (
        "period-doubling",
        include_str!("../presets/period-doubling.toml"),
    ),
    (
        "chaos-two-frequencies",
        include_str!("../presets/chaos-two-frequencies.toml"),
    ),
    ("upright-spin", include_str!("../presets/upright-spin.toml")),
    ("period-one", include_str!("../presets/period-one.toml")),
    (
        "heavy-damping",
        include_str!("../presets/heavy-damping.toml"),
    ),
    (
        "control-torque",
        include_str!("../presets/control-torque.toml"),
    ),
    (
        "control-periodic",
        include_str!("../presets/control-periodic.toml"),
    ),
    (
        "control-delayed",
        include_str!("../presets/control-delayed.toml"),
    ),
    (
        "control-adaptive",
        include_str!("../presets/control-adaptive.toml"),
    ),
    (
        "control-sliding",
        include_str!("../presets/control-sliding.toml"),
    ),
    (
        "basins-coexisting",
        include_str!("../presets/basins-coexisting.toml"),
    ),
];

/// How a preset is integrated by default.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct RunSettings {
    /// RK4 steps per section period.
    pub steps_per_period: usize,
    /// Section periods discarded before anything is recorded.
    pub transient: usize,
    /// Section periods recorded / averaged.
    pub periods: usize,
    /// Section period 2π/η (`eta`) or 2π/η_s (`eta_s`).
    pub section: Section,
    /// Time of the first step (phase of the section).
    pub tau0: f64,
}

impl Default for RunSettings {
    fn default() -> Self {
        RunSettings {
            steps_per_period: 200,
            transient: 500,
            periods: 2000,
            section: Section::Eta,
            tau0: 0.0,
        }
    }
}

/// A complete parameter set: model, initial state and run settings.
#[derive(Debug, Clone, PartialEq)]
pub struct Preset {
    pub name: String,
    pub description: String,
    pub params: Params,
    /// Initial state (β0, v0).
    pub x0: [f64; 2],
    pub run: RunSettings,
    /// The `[control]` table (scheme `none` when absent; docs/model.md §5).
    pub control: ControlSpec,
}

/// The `[control]` table as parsed, with the spans of its keys and values for error positions.
type ControlTable = std::collections::BTreeMap<toml::Spanned<String>, toml::Spanned<toml::Value>>;

/// The TOML form: flat keys named as in docs/model.md.
#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
struct PresetFile {
    description: String,
    j11: f64,
    j22: f64,
    j33: f64,
    j12: f64,
    j13: f64,
    j23: f64,
    c: f64,
    rho: f64,
    d: f64,
    eta: f64,
    /// Defaults to `eta` (equation (2.7)).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    eta_s: Option<f64>,
    gamma: f64,
    beta0: f64,
    v0: f64,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    steps_per_period: Option<usize>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    transient: Option<usize>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    periods: Option<usize>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    section: Option<Section>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    tau0: Option<f64>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    control: Option<ControlTable>,
}

/// Keys `--set` accepts besides the model parameters.
pub const RUN_KEYS: [&str; 7] = [
    "beta0",
    "v0",
    "steps_per_period",
    "transient",
    "periods",
    "section",
    "tau0",
];

fn line_col(text: &str, offset: usize) -> (usize, usize) {
    let before = &text[..offset.min(text.len())];
    let line = before.matches('\n').count() + 1;
    let col = before.len() - before.rfind('\n').map_or(0, |i| i + 1) + 1;
    (line, col)
}

impl Preset {
    /// Parse TOML text; `origin` (a file name or `bundled:NAME`) prefixes every error.
    pub fn from_toml(name: &str, text: &str, origin: &str) -> Result<Self> {
        let file: PresetFile = toml::from_str(text).map_err(|e| {
            let (line, col) = e.span().map_or((1, 1), |s| line_col(text, s.start));
            Error::Preset(format!("{origin}:{line}:{col}: {}", e.message().trim()))
        })?;
        let default = RunSettings::default();
        let control = match &file.control {
            Some(table) => ControlSpec::from_table(table, &|span| {
                let (line, col) = line_col(text, span.start);
                format!("{origin}:{line}:{col}")
            })?,
            None => ControlSpec::default(),
        };
        let preset = Preset {
            name: name.to_string(),
            description: file.description,
            params: Params {
                j11: file.j11,
                j22: file.j22,
                j33: file.j33,
                j12: file.j12,
                j13: file.j13,
                j23: file.j23,
                c: file.c,
                rho: file.rho,
                d: file.d,
                eta: file.eta,
                eta_s: file.eta_s.unwrap_or(file.eta),
                gamma: file.gamma,
            },
            x0: [file.beta0, file.v0],
            run: RunSettings {
                steps_per_period: file.steps_per_period.unwrap_or(default.steps_per_period),
                transient: file.transient.unwrap_or(default.transient),
                periods: file.periods.unwrap_or(default.periods),
                section: file.section.unwrap_or(default.section),
                tau0: file.tau0.unwrap_or(default.tau0),
            },
            control,
        };
        preset
            .validate()
            .map_err(|e| Error::Preset(format!("{origin}: {e}")))?;
        Ok(preset)
    }

    /// A bundled preset by name.
    pub fn bundled(name: &str) -> Result<Self> {
        let (_, text) = BUNDLED.iter().find(|(n, _)| *n == name).ok_or_else(|| {
            Error::Preset(format!(
                "no preset named '{name}'; bundled presets: {} (or give a path to a .toml file)",
                bundled_names().join(", ")
            ))
        })?;
        Self::from_toml(name, text, &format!("bundled:{name}"))
    }

    /// Load by bundled name or by path (anything with a '/' or ending in `.toml`, or an existing
    /// file).
    pub fn load(name_or_path: &str) -> Result<Self> {
        let path = std::path::Path::new(name_or_path);
        if name_or_path.contains('/') || name_or_path.ends_with(".toml") || path.is_file() {
            let text = std::fs::read_to_string(path)
                .map_err(|e| Error::Preset(format!("cannot read preset {name_or_path}: {e}")))?;
            let name = path
                .file_stem()
                .and_then(|s| s.to_str())
                .unwrap_or(name_or_path);
            Self::from_toml(name, &text, name_or_path)
        } else {
            Self::bundled(name_or_path)
        }
    }

    /// Check the model parameters, the initial state and the run settings.
    pub fn validate(&self) -> Result<()> {
        self.params.validate()?;
        for (name, value) in [
            ("beta0", self.x0[0]),
            ("v0", self.x0[1]),
            ("tau0", self.run.tau0),
        ] {
            if !value.is_finite() {
                return Err(Error::InvalidParameter {
                    field: name.into(),
                    rule: "a finite number".into(),
                    value,
                });
            }
        }
        if self.run.steps_per_period < 4 {
            return Err(Error::InvalidParameter {
                field: "steps_per_period".into(),
                rule: ">= 4".into(),
                value: self.run.steps_per_period as f64,
            });
        }
        self.control.validate()
    }

    /// Value of any settable key as a number (section: 0 = eta, 1 = eta_s).
    pub fn get(&self, key: &str) -> Option<f64> {
        match key {
            "beta0" => Some(self.x0[0]),
            "v0" => Some(self.x0[1]),
            "steps_per_period" => Some(self.run.steps_per_period as f64),
            "transient" => Some(self.run.transient as f64),
            "periods" => Some(self.run.periods as f64),
            "tau0" => Some(self.run.tau0),
            _ => match key.strip_prefix("control.") {
                Some(k) => self.control.get(k),
                None => self.params.get(key),
            },
        }
    }

    /// Override one key from text (`--set key=value`); validation of the whole set is left to
    /// [`Preset::validate`] so several keys can change together.
    pub fn set(&mut self, key: &str, value: &str) -> Result<()> {
        let number = || -> Result<f64> {
            value.trim().parse::<f64>().map_err(|_| {
                Error::Input(format!("--set {key}={value}: '{value}' is not a number"))
            })
        };
        let count = || -> Result<usize> {
            value.trim().parse::<usize>().map_err(|_| {
                Error::Input(format!(
                    "--set {key}={value}: '{value}' is not a non-negative whole number"
                ))
            })
        };
        if let Some(k) = key.strip_prefix("control.") {
            return self
                .control
                .set(k, value)
                .map_err(|e| Error::Input(format!("--set {key}={value}: {e}")));
        }
        match key {
            "beta0" => self.x0[0] = number()?,
            "v0" => self.x0[1] = number()?,
            "steps_per_period" => self.run.steps_per_period = count()?,
            "transient" => self.run.transient = count()?,
            "periods" => self.run.periods = count()?,
            "tau0" => self.run.tau0 = number()?,
            "section" => {
                self.run.section = match value.trim() {
                    "eta" => Section::Eta,
                    "eta_s" => Section::EtaS,
                    other => {
                        return Err(Error::Input(format!(
                            "--set section={other}: section must be 'eta' or 'eta_s'"
                        )))
                    }
                }
            }
            _ => {
                if self.params.get(key).is_none() {
                    return Err(Error::Input(format!(
                        "--set {key}=…: unknown key '{key}'; keys are {}, {} and control.KEY",
                        PARAM_NAMES.join(", "),
                        RUN_KEYS.join(", ")
                    )));
                }
                self.params.set(key, number()?);
            }
        }
        Ok(())
    }

    /// Apply `key=value` overrides in order, then validate.
    pub fn apply_overrides<S: AsRef<str>>(&mut self, sets: &[S]) -> Result<()> {
        for s in sets {
            let s = s.as_ref();
            let (k, v) = s.split_once('=').ok_or_else(|| {
                Error::Input(format!(
                    "--set {s}: expected key=value, e.g. --set gamma=2.05"
                ))
            })?;
            self.set(k.trim(), v)?;
        }
        for s in sets {
            let key = s.as_ref().split_once('=').map_or("", |(k, _)| k.trim());
            if let Some(k) = key.strip_prefix("control.") {
                if !self.control.key_applies(k) {
                    return Err(Error::Input(format!(
                        "--set {key}: control.{k} is not a parameter of scheme {} (its keys: \
                         start{}{}); choose the scheme with --control or --set control.scheme=…",
                        self.control.scheme.name(),
                        if self.control.scheme.keys().is_empty() {
                            ""
                        } else {
                            ", "
                        },
                        self.control.scheme.keys().join(", ")
                    )));
                }
            }
        }
        self.validate()
    }

    /// The validated model.
    pub fn model(&self) -> Result<Model> {
        Model::new(self.params)
    }

    /// The RK4 stepper of this preset with `steps_per_period` steps per section period.
    pub fn rk4(&self) -> Result<Rk4> {
        Ok(Rk4::new(
            self.model()?,
            self.run.section,
            self.run.steps_per_period,
            self.run.tau0,
        ))
    }

    /// The preset's run with its `[control]` (and overrides) applied.
    pub fn controlled_trajectory(&self) -> Result<crate::control::ControlledTrajectory> {
        crate::control::ControlledTrajectory::new(
            self.rk4()?,
            self.run.section,
            self.x0,
            &self.control,
        )
    }

    /// A trajectory from the preset's initial state.
    pub fn trajectory(&self) -> Result<Trajectory> {
        Ok(Trajectory::new(self.rk4()?, self.x0))
    }

    /// The preset as TOML text (what the TUI's save key writes).
    pub fn to_toml(&self) -> String {
        let p = &self.params;
        let file = PresetFile {
            description: self.description.clone(),
            j11: p.j11,
            j22: p.j22,
            j33: p.j33,
            j12: p.j12,
            j13: p.j13,
            j23: p.j23,
            c: p.c,
            rho: p.rho,
            d: p.d,
            eta: p.eta,
            eta_s: Some(p.eta_s),
            gamma: p.gamma,
            beta0: self.x0[0],
            v0: self.x0[1],
            steps_per_period: Some(self.run.steps_per_period),
            transient: Some(self.run.transient),
            periods: Some(self.run.periods),
            section: Some(self.run.section),
            tau0: Some(self.run.tau0),
            control: self.control.is_active().then(|| self.control.to_table()),
        };
        toml::to_string(&file).expect("a preset always serialises")
    }
}

/// Names of the bundled presets.
pub fn bundled_names() -> Vec<&'static str> {
    BUNDLED.iter().map(|(n, _)| *n).collect()
}

/// All bundled presets, parsed.
pub fn bundled_presets() -> Result<Vec<Preset>> {
    BUNDLED.iter().map(|(n, _)| Preset::bundled(n)).collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn typo_key_names_line_and_column() {
        let text = "description = \"x\"\nj11 = 1.0\ngama = 2.0\n";
        let e = Preset::from_toml("t", text, "t.toml")
            .unwrap_err()
            .to_string();
        assert!(e.starts_with("t.toml:3:1:"), "{e}");
        assert!(e.contains("gama"), "{e}");
    }

    #[test]
    fn round_trip_through_toml() {
        let p = Preset::bundled("chaos").unwrap();
        let q = Preset::from_toml("chaos", &p.to_toml(), "saved").unwrap();
        assert_eq!(p, q);
    }
}
