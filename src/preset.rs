//! Presets: named parameter sets in TOML (`presets/*.toml`, embedded in the binary), loadable by
//! name or path, overridable key by key (`--set gamma=2.05`). The keys are those of the
//! parameter registry ([`crate::registry`]). Every error names the file, line and column, or the
//! key.

use std::collections::BTreeMap;

use serde::ser::SerializeMap;
use serde::{Deserialize, Serialize, Serializer};
use toml::de::{DeTable, ValueDeserializer};

use crate::control::ControlSpec;
use crate::error::{Error, Result};
use crate::integrate::{check_step, check_step_rate, fastest_rate, Rk4, Section, Trajectory};
use crate::model::{Model, Params};
use crate::registry::{self, ModelParam, ParamId, RunParam};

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

/// A TOML table as parsed, with the spans of its keys and values for error positions.
type Table = BTreeMap<toml::Spanned<String>, toml::Spanned<toml::Value>>;

/// A run setting's field in a preset: the initial state or one of the [`RunSettings`].
enum RunField<'a> {
    Number(&'a mut f64),
    Count(&'a mut usize),
    Section(&'a mut Section),
}

/// The one table of the run settings' fields.
fn run_field<'a>(x0: &'a mut [f64; 2], run: &'a mut RunSettings, r: RunParam) -> RunField<'a> {
    match r {
        RunParam::Beta0 => RunField::Number(&mut x0[0]),
        RunParam::V0 => RunField::Number(&mut x0[1]),
        RunParam::StepsPerPeriod => RunField::Count(&mut run.steps_per_period),
        RunParam::Transient => RunField::Count(&mut run.transient),
        RunParam::Periods => RunField::Count(&mut run.periods),
        RunParam::Section => RunField::Section(&mut run.section),
        RunParam::Tau0 => RunField::Number(&mut run.tau0),
    }
}

fn line_col(text: &str, offset: usize) -> (usize, usize) {
    let before = &text[..offset.min(text.len())];
    let line = before.matches('\n').count() + 1;
    let col = before.len() - before.rfind('\n').map_or(0, |i| i + 1) + 1;
    (line, col)
}

/// The keys of a preset file, in the order they are written: `description`, the model
/// parameters, the run settings, `control`.
fn file_keys() -> impl Iterator<Item = &'static str> {
    std::iter::once("description")
        .chain(registry::MODEL.iter().chain(&registry::RUN).map(|e| e.name))
        .chain(std::iter::once("control"))
}

impl Preset {
    /// Parse TOML text; `origin` (a file name or `bundled:NAME`) prefixes every error. The keys
    /// are those of the registry ([`file_keys`]), read in sorted order: the first bad one is
    /// reported at its line and column, then the first missing one.
    pub fn from_toml(name: &str, text: &str, origin: &str) -> Result<Self> {
        let at = |span: std::ops::Range<usize>| {
            let (line, col) = line_col(text, span.start);
            format!("{origin}:{line}:{col}")
        };
        let toml_error = |e: toml::de::Error, span: std::ops::Range<usize>| {
            let span = e.span().unwrap_or(span);
            Error::Preset(format!("{}: {}", at(span), e.message().trim()))
        };
        let root = DeTable::parse(text).map_err(|e| toml_error(e, 0..0))?;
        let mut preset = Preset {
            name: name.to_string(),
            description: String::new(),
            params: Params::default(),
            x0: [0.0; 2],
            run: RunSettings::default(),
            control: ControlSpec::default(),
        };
        let mut control = None;
        let mut seen = Vec::new();
        for (key, value) in root.get_ref() {
            let k: &str = key.get_ref();
            let bad_value = |e| toml_error(e, value.span());
            let de = || ValueDeserializer::from(value.clone());
            match (k, ParamId::parse(k)) {
                ("description", _) => {
                    preset.description = String::deserialize(de()).map_err(bad_value)?;
                }
                ("control", _) => control = Some(Table::deserialize(de()).map_err(bad_value)?),
                (_, Some(ParamId::Model(p))) => {
                    *preset.params.value_mut(p) = f64::deserialize(de()).map_err(bad_value)?;
                }
                (_, Some(ParamId::Run(r))) => match run_field(&mut preset.x0, &mut preset.run, r) {
                    RunField::Number(x) => *x = f64::deserialize(de()).map_err(bad_value)?,
                    RunField::Count(n) => *n = usize::deserialize(de()).map_err(bad_value)?,
                    RunField::Section(s) => *s = Section::deserialize(de()).map_err(bad_value)?,
                },
                _ => {
                    return Err(Error::Preset(format!(
                        "{}: unknown field `{k}`, expected one of {}",
                        at(key.span()),
                        file_keys()
                            .map(|k| format!("`{k}`"))
                            .collect::<Vec<_>>()
                            .join(", ")
                    )))
                }
            }
            seen.push(k);
        }
        let required = registry::MODEL
            .iter()
            .chain(&registry::RUN)
            .filter(|e| e.required);
        for k in std::iter::once("description").chain(required.map(|e| e.name)) {
            if !seen.contains(&k) {
                return Err(Error::Preset(format!("{}: missing field `{k}`", at(0..0))));
            }
        }
        // η_s defaults to η (equation (2.7))
        if !seen.contains(&ModelParam::EtaS.name()) {
            preset.params.eta_s = preset.params.eta;
        }
        if let Some(table) = &control {
            preset.control = ControlSpec::from_table(table, &at)?;
        }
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

    /// [`Preset::load`], except that a name that is no bundled preset (nor a path) is looked
    /// for as `NAME.toml` in `user_dir` first (the dashboard's user presets).
    pub fn load_or_user(name_or_path: &str, user_dir: Option<&std::path::Path>) -> Result<Self> {
        let path_like = name_or_path.contains('/') || name_or_path.ends_with(".toml");
        let bundled = BUNDLED.iter().any(|(n, _)| *n == name_or_path);
        if let (false, false, Some(dir)) = (path_like, bundled, user_dir) {
            let file = dir.join(format!("{name_or_path}.toml"));
            if file.is_file() {
                return Self::load(&file.display().to_string());
            }
        }
        Self::load(name_or_path)
    }

    /// Check the model parameters, then the run settings (every number finite first, then each
    /// entry's rule of [`registry::RUN`]), then the control.
    pub fn validate(&self) -> Result<()> {
        self.params.validate()?;
        let value = |id: ParamId| match id {
            ParamId::Run(r) => self.run_value(r),
            _ => None,
        };
        registry::check_finite(&registry::RUN, value)?;
        registry::check_rules(&registry::RUN, value)?;
        self.control.validate()
    }

    /// The step rule for an integration on this preset's RK4 grid ([`check_step`],
    /// docs/model.md §3, "Step size"): its parameters validated, the step h = Ts /
    /// steps_per_period fine enough for the fastest rate of the model or of the active control
    /// law ([`crate::control::ControlSpec::fastest_rate`]). The integrating commands and
    /// the dashboard's parameter edits call it; the adaptive integrator does not need it.
    pub fn check_step(&self) -> Result<()> {
        let model = self.model()?;
        let (section, n) = (self.run.section, self.run.steps_per_period);
        let model_rate = fastest_rate(&model);
        match self.control.fastest_rate() {
            // NaN (an overflowing law rate) is taken, and refused by the rule
            Some(law) if law.0 > model_rate.0 || law.0.is_nan() => {
                if self.control.scheme == crate::control::SchemeKind::Sliding
                    && self.control.phi == 0.0
                {
                    return Err(Error::Input(
                        "control.phi = 0 (pure sgn) switches infinitely fast, which no fixed \
                         RK4 step follows; give the sliding law a boundary layer control.phi > 0"
                            .into(),
                    ));
                }
                check_step_rate(
                    &model,
                    section,
                    n,
                    law,
                    "raise --steps-per-period (controlled runs integrate on the RK4 grid)",
                )
            }
            _ => check_step(&model, section, n),
        }
    }

    /// The value of a run setting as a number (`None` for the section, a word).
    fn run_value(&self, r: RunParam) -> Option<f64> {
        let (mut x0, mut run) = (self.x0, self.run);
        match run_field(&mut x0, &mut run, r) {
            RunField::Number(x) => Some(*x),
            RunField::Count(n) => Some(*n as f64),
            RunField::Section(_) => None,
        }
    }

    /// The value of any numeric parameter: model, run setting or control key (`None` for words,
    /// lists, the delay and unset optional keys).
    pub fn value(&self, id: ParamId) -> Option<f64> {
        match id {
            ParamId::Model(p) => Some(self.params.value(p)),
            ParamId::Run(r) => self.run_value(r),
            ParamId::Control(p) => self.control.value(p),
        }
    }

    /// Set a numeric parameter to `x`. A model parameter is set alone (η_s stays where it is)
    /// and, like the run settings, checked by [`Preset::validate`] so several can change
    /// together; a count must be a whole number; a control key is checked at once
    /// ([`ControlSpec::set_value`]).
    pub fn set_value(&mut self, id: ParamId, x: f64) -> Result<()> {
        match id {
            ParamId::Model(p) => *self.params.value_mut(p) = x,
            ParamId::Run(r) => match run_field(&mut self.x0, &mut self.run, r) {
                RunField::Number(slot) => *slot = x,
                RunField::Count(slot) => *slot = registry::whole(r.entry().name, x)?,
                RunField::Section(_) => {
                    return Err(Error::Input(format!(
                        "section is a word ('eta' or 'eta_s'), not the number {x}"
                    )))
                }
            },
            ParamId::Control(p) => self.control.set_value(p, x)?,
        }
        Ok(())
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
        match ParamId::parse(key) {
            Some(ParamId::Model(p)) => self.params.set(p, number()?),
            Some(ParamId::Run(r)) => match run_field(&mut self.x0, &mut self.run, r) {
                RunField::Number(x) => *x = number()?,
                RunField::Count(n) => *n = count()?,
                RunField::Section(s) => {
                    *s = match value.trim() {
                        "eta" => Section::Eta,
                        "eta_s" => Section::EtaS,
                        other => {
                            return Err(Error::Input(format!(
                                "--set section={other}: section must be 'eta' or 'eta_s'"
                            )))
                        }
                    }
                }
            },
            _ => {
                return Err(Error::Input(format!(
                    "--set {key}=…: unknown key '{key}'; keys are {}, {} and control.KEY",
                    registry::names(&registry::MODEL),
                    registry::names(&registry::RUN)
                )))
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
                    let keys = self.control.scheme.keys();
                    return Err(Error::Input(format!(
                        "--set {key}: control.{k} is not a parameter of scheme {} (its keys: \
                         start{}{}); choose the scheme with --control or --set control.scheme=…",
                        self.control.scheme.name(),
                        if keys.is_empty() { "" } else { ", " },
                        keys.join(", ")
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
        toml::to_string(&PresetText(self)).expect("a preset always serialises")
    }
}

/// A preset as its file writes it: every key of [`file_keys`], the `[control]` table only when
/// a scheme is on.
struct PresetText<'a>(&'a Preset);

impl Serialize for PresetText<'_> {
    fn serialize<S: Serializer>(&self, s: S) -> std::result::Result<S::Ok, S::Error> {
        let p = self.0;
        let mut map = s.serialize_map(None)?;
        map.serialize_entry("description", &p.description)?;
        for m in ModelParam::ALL {
            map.serialize_entry(m.name(), &p.params.value(m))?;
        }
        let (mut x0, mut run) = (p.x0, p.run);
        for r in RunParam::ALL {
            let name = r.entry().name;
            match run_field(&mut x0, &mut run, r) {
                RunField::Number(x) => map.serialize_entry(name, x)?,
                RunField::Count(n) => map.serialize_entry(name, n)?,
                RunField::Section(section) => map.serialize_entry(name, section)?,
            }
        }
        if p.control.is_active() {
            map.serialize_entry("control", &p.control.to_table())?;
        }
        map.end()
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
    use crate::registry::{ControlParam, Kind};

    #[test]
    fn typo_key_names_line_and_column() {
        let text = "description = \"x\"\nj11 = 1.0\ngama = 2.0\n";
        let e = Preset::from_toml("t", text, "t.toml")
            .unwrap_err()
            .to_string();
        assert!(e.starts_with("t.toml:3:1:"), "{e}");
        assert!(e.contains("gama"), "{e}");
    }

    /// A value inside the rule of `e` that differs from the presets' values.
    fn inside(e: &registry::Entry) -> f64 {
        match e.kind {
            Kind::Count => 7.0,
            _ => 0.625,
        }
    }

    #[test]
    fn every_registry_name_round_trips_through_set_and_get() {
        for e in registry::entries().filter(|e| e.kind.is_numeric()) {
            let mut p = Preset::bundled("control-sliding").unwrap();
            let x = inside(e);
            p.set_value(e.id, x).unwrap();
            // the delay and the control's count are not plain numbers of the spec
            match e.id {
                ParamId::Control(ControlParam::TauD) => {
                    assert_eq!(p.control.tau_d, crate::control::Delay::Time(x))
                }
                ParamId::Control(ControlParam::OrbitTransient) => {
                    assert_eq!(p.control.orbit_transient as f64, x)
                }
                _ => assert_eq!(p.value(e.id), Some(x), "{}", e.name),
            }
            // and through the text of `--set`
            let mut q = Preset::bundled("control-sliding").unwrap();
            q.set(&e.field(), &x.to_string()).unwrap();
            assert_eq!(q.value(e.id), p.value(e.id), "--set {}", e.field());
            assert_eq!(q.control, p.control, "--set {}", e.field());
            if let ParamId::Model(m) = e.id {
                assert_eq!(p.params.get(e.name), Some(x));
                assert_eq!(p.params.value(m), x);
            }
        }
        // words and lists round-trip through their text
        let mut p = Preset::bundled("chaos").unwrap();
        p.apply_overrides(&[
            "section=eta_s",
            "control.scheme=sliding",
            "control.target=orbit",
            "control.orbit_set=gamma=1.9",
            "control.difference=raw",
        ])
        .unwrap();
        assert_eq!(p.run.section, Section::EtaS);
        let entries = p.control.entries();
        for (k, v) in [
            ("target", "orbit"),
            ("orbit_set", "gamma=1.9"),
            ("difference", "raw"),
        ] {
            assert!(entries.contains(&(k, v.to_string())), "{k}: {entries:?}");
        }
    }

    #[test]
    fn set_keeps_eta_s_tied_to_eta_but_a_typed_set_does_not() {
        let mut p = Preset::bundled("chaos").unwrap();
        p.set("eta", "2.5").unwrap();
        assert_eq!((p.params.eta, p.params.eta_s), (2.5, 2.5));
        p.set_value(ParamId::Model(ModelParam::Eta), 3.0).unwrap();
        assert_eq!((p.params.eta, p.params.eta_s), (3.0, 2.5));
    }

    #[test]
    fn a_count_takes_whole_numbers_only() {
        let mut p = Preset::bundled("chaos").unwrap();
        let e = p
            .set_value(ParamId::Run(RunParam::Transient), 2.5)
            .unwrap_err();
        assert_eq!(
            e.to_string(),
            "transient must be a non-negative whole number, got 2.5"
        );
    }

    #[test]
    fn unknown_set_key_lists_the_registry_keys() {
        let mut p = Preset::bundled("chaos").unwrap();
        let e = p.set("gama", "2").unwrap_err().to_string();
        let model: Vec<&str> = registry::MODEL.iter().map(|e| e.name).collect();
        let run: Vec<&str> = registry::RUN.iter().map(|e| e.name).collect();
        assert_eq!(
            e,
            format!(
                "--set gama=…: unknown key 'gama'; keys are {}, {} and control.KEY",
                model.join(", "),
                run.join(", ")
            )
        );
        let e = p.set("control.Kp", "1").unwrap_err().to_string();
        for c in &registry::CONTROL {
            assert!(e.contains(c.name), "{}: {e}", c.name);
        }
    }

    #[test]
    fn round_trip_through_toml() {
        let p = Preset::bundled("chaos").unwrap();
        let q = Preset::from_toml("chaos", &p.to_toml(), "saved").unwrap();
        assert_eq!(p, q);
    }
}
