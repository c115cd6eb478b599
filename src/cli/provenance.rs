//! How a result was made: the pendulab version, the command, the preset, every model parameter
//! and run setting actually used (after `--set` and the flags), the integrator and the control
//! table, and the settings that differ from the preset as its file gives them. One value,
//! [`Provenance`], gives the three forms every output carries (docs/output.md): the
//! `"provenance"` object of a JSON result, the `# pendulab …` first line of a CSV file (left
//! out with `--no-header`) and the `set` line of a text report; figures carry its JSON in their
//! metadata.

use crate::cli::common::{CommonArgs, IntegratorArg};
use crate::error::Result;
use crate::preset::Preset;
use crate::registry::{self, ParamId, RunParam};

/// One setting of a run: its key (`gamma`, `periods`, `control.K`), its value as text and as
/// JSON.
#[derive(Debug, Clone, PartialEq)]
pub struct Setting {
    pub key: String,
    pub text: String,
    pub json: serde_json::Value,
}

/// A setting whose value differs from the preset's file.
#[derive(Debug, Clone, PartialEq)]
pub struct Change {
    pub key: String,
    /// The symbol shown in text (γ, η_s, periods, control.K).
    pub symbol: String,
    pub value: String,
    /// The preset's value (`(none)` for a key the preset's control table does not have).
    pub preset: String,
}

/// How a run was made (see the module documentation).
#[derive(Debug, Clone, PartialEq)]
pub struct Provenance {
    pub command: String,
    /// `None` for a command that runs no preset (`presets`).
    pub preset: Option<String>,
    /// The model parameters, in the registry's order.
    pub parameters: Vec<Setting>,
    /// The run settings (initial state, steps per period, transient, periods, section, τ0)
    /// and the integrator.
    pub run: Vec<Setting>,
    /// The `[control]` table in force (`scheme` first).
    pub control: Vec<Setting>,
    /// The settings that differ from the preset's file, in the order above.
    pub changed: Vec<Change>,
}

/// A number as text the way a CSV header shows it (shortest round-trip form).
fn number_text(x: f64) -> String {
    crate::cli::output::csv_num(x)
}

/// A control value as JSON: a number when the text is one, else the text.
fn control_json(text: &str) -> serde_json::Value {
    match text.parse::<f64>() {
        Ok(x) if x.is_finite() => serde_json::json!(x),
        _ => serde_json::Value::String(text.to_string()),
    }
}

/// The model parameters of `p`, in the registry's order.
fn parameters(p: &Preset) -> Vec<Setting> {
    registry::MODEL
        .iter()
        .map(|e| {
            let x = p.value(e.id).unwrap_or(f64::NAN);
            Setting {
                key: e.name.to_string(),
                text: number_text(x),
                json: crate::cli::output::num(x),
            }
        })
        .collect()
}

/// The run settings of `p` (the section as its word).
fn run_settings(p: &Preset) -> Vec<Setting> {
    registry::RUN
        .iter()
        .map(|e| match e.id {
            ParamId::Run(RunParam::Section) => {
                let word = serde_json::to_value(p.run.section)
                    .ok()
                    .and_then(|v| v.as_str().map(str::to_string))
                    .unwrap_or_default();
                Setting {
                    key: e.name.to_string(),
                    text: word.clone(),
                    json: serde_json::Value::String(word),
                }
            }
            id => {
                let x = p.value(id).unwrap_or(f64::NAN);
                let json = if e.kind == registry::Kind::Count {
                    serde_json::json!(x as u64)
                } else {
                    crate::cli::output::num(x)
                };
                Setting {
                    key: e.name.to_string(),
                    text: number_text(x),
                    json,
                }
            }
        })
        .collect()
}

/// The control table of `p` (keys prefixed `control.` in text).
fn control_table(p: &Preset) -> Vec<Setting> {
    p.control
        .entries()
        .into_iter()
        .map(|(k, v)| Setting {
            key: k.to_string(),
            json: control_json(&v),
            text: v,
        })
        .collect()
}

/// The settings of `now` that differ from `base` (matched by key), with `prefix` on the key. A
/// key of `base` that `now` lacks belongs to another control scheme, whose change `scheme`
/// already shows.
fn changes(base: &[Setting], now: &[Setting], prefix: &str, out: &mut Vec<Change>) {
    for s in now {
        let before = base.iter().find(|b| b.key == s.key);
        if before.is_some_and(|b| b.text == s.text) {
            continue;
        }
        let key = format!("{prefix}{}", s.key);
        out.push(Change {
            symbol: if prefix.is_empty() {
                registry::paper_symbol(&s.key).to_string()
            } else {
                key.clone()
            },
            key,
            value: s.text.clone(),
            preset: before.map_or("(none)".into(), |b| b.text.clone()),
        });
    }
}

impl Provenance {
    /// The provenance of `command` run on the resolved preset `p` with `integrator`, compared
    /// with `base`, the preset as its file gives it.
    pub fn new(command: &str, p: &Preset, base: &Preset, integrator: IntegratorArg) -> Self {
        let parameters = parameters(p);
        let mut run = run_settings(p);
        let integrator = match integrator {
            IntegratorArg::Rk4 => "rk4",
            IntegratorArg::Dopri => "dopri",
        };
        run.push(Setting {
            key: "integrator".into(),
            text: integrator.into(),
            json: integrator.into(),
        });
        let control = control_table(p);
        let mut changed = Vec::new();
        changes(&self::parameters(base), &parameters, "", &mut changed);
        changes(&run_settings(base), &run[..run.len() - 1], "", &mut changed);
        changes(&control_table(base), &control, "control.", &mut changed);
        Provenance {
            command: command.into(),
            preset: Some(p.name.clone()),
            parameters,
            run,
            control,
            changed,
        }
    }

    /// The provenance of a command that runs no preset (`presets`).
    pub fn bare(command: &str) -> Self {
        Provenance {
            command: command.into(),
            preset: None,
            parameters: Vec::new(),
            run: Vec::new(),
            control: Vec::new(),
            changed: Vec::new(),
        }
    }

    /// The `"provenance"` object of a JSON result.
    pub fn json(&self) -> serde_json::Value {
        let object = |list: &[Setting]| {
            serde_json::Value::Object(
                list.iter()
                    .map(|s| (s.key.clone(), s.json.clone()))
                    .collect(),
            )
        };
        let mut v = serde_json::json!({
            "pendulab": env!("CARGO_PKG_VERSION"),
            "command": self.command,
        });
        if let Some(name) = &self.preset {
            v["preset"] = name.clone().into();
            v["parameters"] = object(&self.parameters);
            v["run"] = object(&self.run);
            v["control"] = object(&self.control);
            v["changed"] = self
                .changed
                .iter()
                .map(|c| serde_json::json!({"key": c.key, "value": c.value, "preset": c.preset}))
                .collect();
        }
        v
    }

    /// The provenance as one line of `key=value` words after `pendulab VERSION` (a value with
    /// a space or an `=` is quoted).
    pub fn words(&self) -> String {
        let quote = |t: &str| {
            if t.is_empty() || t.contains([' ', '=', '"', '\t']) {
                format!("{t:?}")
            } else {
                t.to_string()
            }
        };
        let mut words = vec![
            format!("pendulab {}", env!("CARGO_PKG_VERSION")),
            format!("command={}", quote(&self.command)),
        ];
        if let Some(name) = &self.preset {
            words.push(format!("preset={}", quote(name)));
        }
        for s in self.parameters.iter().chain(&self.run) {
            words.push(format!("{}={}", s.key, quote(&s.text)));
        }
        for s in &self.control {
            words.push(format!("control.{}={}", s.key, quote(&s.text)));
        }
        words.join(" ")
    }

    /// The commented first line of a CSV file: `# pendulab 0.1.0 command=… preset=chaos
    /// gamma=1.9 …`.
    pub fn csv_line(&self) -> String {
        format!("# {}", self.words())
    }

    /// The settings that differ from the preset, for a text report: `γ = 1.9 (preset 2),
    /// periods = 50 (preset 2000)`, or `none` when the run is the preset's.
    pub fn changed_text(&self) -> String {
        if self.changed.is_empty() {
            return "none (the preset as its file gives it)".into();
        }
        self.changed
            .iter()
            .map(|c| format!("{} = {} (preset {})", c.symbol, c.value, c.preset))
            .collect::<Vec<_>>()
            .join(", ")
    }
}

/// The provenance of `command` run on `p`, resolved from `common` (the preset named there,
/// without `--set` and the flags, is the comparison).
pub fn of_run(command: &str, common: &CommonArgs, p: &Preset) -> Result<Provenance> {
    let base = Preset::load(&common.preset)?;
    Ok(Provenance::new(command, p, &base, common.integrator))
}

/// The provenance of `bench WORKLOAD`: the preset its work runs with the run settings the
/// workload uses. `basins` runs the `basins-coexisting` preset as it is, `control-scan` the
/// `control-torque` preset over 100 + 200 periods; `sweep`, `regime` and `lyapunov-map` run the
/// benchmark model (preset name `benchmark`: every term of the model on, β0 = π + 0.5, 100 RK4
/// steps per period), whose γ is swept over the range the report's `work` states (γ here is
/// the range's start).
pub fn of_bench(workload: &str) -> Result<Provenance> {
    use crate::analysis::bench_sweep::{
        bench_params, BENCH_RECORDED, BENCH_STEPS_PER_PERIOD, BENCH_TRANSIENT, BENCH_X0,
        WORKLOAD_PERIODS,
    };
    let rk4 = IntegratorArg::Rk4;
    Ok(match workload {
        "basins" => {
            let p = Preset::bundled("basins-coexisting")?;
            Provenance::new("bench", &p, &p, rk4)
        }
        "control-scan" => {
            let base = Preset::bundled("control-torque")?;
            let mut p = base.clone();
            (p.run.transient, p.run.periods) = WORKLOAD_PERIODS;
            Provenance::new("bench", &p, &base, rk4)
        }
        _ => {
            let mut p = Preset::bundled("chaos")?;
            p.name = "benchmark".into();
            p.params = bench_params(1.8);
            p.x0 = BENCH_X0;
            p.run.steps_per_period = BENCH_STEPS_PER_PERIOD;
            (p.run.transient, p.run.periods) = if workload == "sweep" {
                (BENCH_TRANSIENT, BENCH_RECORDED)
            } else {
                WORKLOAD_PERIODS
            };
            Provenance::new("bench", &p, &p, rk4)
        }
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_set_shows_as_a_change_and_in_every_form() {
        let base = Preset::bundled("chaos").expect("chaos");
        let mut p = base.clone();
        p.apply_overrides(&["gamma=1.9", "periods=40"])
            .expect("set");
        let prov = Provenance::new("lyapunov", &p, &base, IntegratorArg::Rk4);
        let keys: Vec<&str> = prov.changed.iter().map(|c| c.key.as_str()).collect();
        assert_eq!(keys, ["gamma", "periods"]);
        assert!(prov.changed_text().contains("γ = 1.9 (preset "));
        assert!(prov.csv_line().contains(" gamma=1.9 "));
        assert!(prov.csv_line().starts_with("# pendulab "));
        let j = prov.json();
        assert_eq!(j["parameters"]["gamma"], 1.9);
        assert_eq!(j["run"]["periods"], 40);
        assert_eq!(j["run"]["integrator"], "rk4");
        assert_eq!(j["control"]["scheme"], "none");
    }

    #[test]
    fn the_preset_itself_changes_nothing() {
        let base = Preset::bundled("control-torque").expect("preset");
        let prov = Provenance::new("simulate", &base, &base, IntegratorArg::Rk4);
        assert!(prov.changed.is_empty());
        assert_eq!(prov.json()["control"]["scheme"], "torque");
        assert!(prov.words().contains("control.scheme=torque"));
    }
}
