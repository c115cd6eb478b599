//! The dashboard's configuration file: defaults for the frame rate, ASCII mode, colours, the
//! mouse, the starting speed and the export, and a folder of the user's own presets, shown in
//! the picker beside the bundled ones.
//!
//! The file is `config.toml` in the platform's configuration directory (the `directories`
//! crate: `$XDG_CONFIG_HOME/pendulab` or `~/.config/pendulab` on Linux,
//! `~/Library/Application Support/pendulab` on macOS), or the file `--config PATH` or the
//! environment variable [`ENV`] names (then it must exist). The user presets are the `*.toml`
//! files of `presets/` beside it (or of `presets_dir`). A command-line flag beats the file, the
//! file beats the built-in default. An unknown key or a bad value is an error at its
//! `file:line:col`, as in a preset.

use std::path::{Path, PathBuf};

use serde::Deserialize;
use toml::de::{DeTable, ValueDeserializer};

use crate::error::{Error, Result};
use crate::tui::export::ImageFormat;
use crate::tui::speed::{Speed, SPEED_LEVELS};

/// The environment variable naming the configuration file (tests point it at their own).
pub const ENV: &str = "PENDULAB_CONFIG";

/// The keys of the file, in the order the documentation lists them.
pub const KEYS: [&str; 8] = [
    "fps",
    "ascii",
    "colours",
    "mouse",
    "speed",
    "export_dir",
    "export_format",
    "presets_dir",
];

/// What the file sets (None: not set, the flag or the built-in default decides).
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Config {
    /// The file read (None: there is none).
    pub file: Option<PathBuf>,
    pub fps: Option<u32>,
    pub ascii: Option<bool>,
    pub colours: Option<bool>,
    pub mouse: Option<bool>,
    pub speed: Option<Speed>,
    pub export_dir: Option<PathBuf>,
    pub export_format: Option<ImageFormat>,
    pub presets_dir: Option<PathBuf>,
}

/// A preset of the user's folder as the picker lists it.
#[derive(Debug, Clone, PartialEq)]
pub struct UserPreset {
    /// The file name without `.toml`.
    pub name: String,
    pub path: PathBuf,
    /// Its `description = "…"` line (read without parsing the file).
    pub description: String,
}

/// The platform's configuration file (`<config dir>/pendulab/config.toml`), if the platform
/// has a home directory.
pub fn default_file() -> Option<PathBuf> {
    directories::ProjectDirs::from("", "", "pendulab").map(|d| d.config_dir().join("config.toml"))
}

/// Line and column (from 1) of byte `offset` of `text`.
fn line_col(text: &str, offset: usize) -> (usize, usize) {
    let before = &text[..offset.min(text.len())];
    let line = before.matches('\n').count() + 1;
    let col = before.len() - before.rfind('\n').map_or(0, |i| i + 1) + 1;
    (line, col)
}

/// A speed as the file writes it: a number of periods per second of [`SPEED_LEVELS`], or
/// `"max"`.
fn parse_speed(v: &toml::Value) -> std::result::Result<Speed, String> {
    let levels = || {
        SPEED_LEVELS
            .iter()
            .map(|s| s.label().trim_end_matches("/s").to_string())
            .collect::<Vec<_>>()
            .join(", ")
    };
    let speed = match v {
        toml::Value::String(s) if s == "max" => Some(Speed::Unlimited),
        toml::Value::Integer(n) => u32::try_from(*n).ok().map(Speed::PeriodsPerSecond),
        _ => None,
    };
    speed
        .filter(|s| SPEED_LEVELS.contains(s))
        .ok_or_else(|| format!("speed must be one of {} (periods per second)", levels()))
}

impl Config {
    /// Parse the text of the file `origin` (the path shown in errors); relative directories
    /// are taken from the file's folder.
    pub fn parse(text: &str, origin: &Path) -> Result<Config> {
        let shown = origin.display().to_string();
        let at = |span: std::ops::Range<usize>| {
            let (line, col) = line_col(text, span.start);
            format!("{shown}:{line}:{col}")
        };
        let root = DeTable::parse(text).map_err(|e| {
            Error::Input(format!(
                "{}: {}",
                at(e.span().unwrap_or(0..0)),
                e.message().trim()
            ))
        })?;
        let base = origin.parent().unwrap_or(Path::new("."));
        let mut c = Config {
            file: Some(origin.to_path_buf()),
            ..Config::default()
        };
        for (key, value) in root.get_ref() {
            let k: &str = key.get_ref();
            let span = value.span();
            let bad = |m: String| Error::Input(format!("{}: {m}", at(span.clone())));
            let de = || ValueDeserializer::from(value.clone());
            let bool_of =
                || bool::deserialize(de()).map_err(|e| bad(format!("{k}: {}", e.message().trim())));
            let dir_of = || {
                String::deserialize(de())
                    .map(|s| base.join(s))
                    .map_err(|e| bad(format!("{k}: {}", e.message().trim())))
            };
            match k {
                "fps" => {
                    let n = u32::deserialize(de())
                        .ok()
                        .filter(|n| (1..=240).contains(n))
                        .ok_or_else(|| bad("fps must be a whole number from 1 to 240".into()))?;
                    c.fps = Some(n);
                }
                "ascii" => c.ascii = Some(bool_of()?),
                "colours" => c.colours = Some(bool_of()?),
                "mouse" => c.mouse = Some(bool_of()?),
                "speed" => {
                    let v = toml::Value::deserialize(de())
                        .map_err(|e| bad(format!("speed: {}", e.message().trim())))?;
                    c.speed = Some(parse_speed(&v).map_err(bad)?);
                }
                "export_dir" => c.export_dir = Some(dir_of()?),
                "presets_dir" => c.presets_dir = Some(dir_of()?),
                "export_format" => {
                    c.export_format = Some(
                        ImageFormat::deserialize(de())
                            .map_err(|_| bad("export_format must be \"png\" or \"svg\"".into()))?,
                    );
                }
                _ => {
                    return Err(Error::Input(format!(
                        "{}: unknown key `{k}`, expected one of {}",
                        at(key.span()),
                        KEYS.map(|k| format!("`{k}`")).join(", ")
                    )))
                }
            }
        }
        Ok(c)
    }

    /// Read the file at `path`.
    pub fn read(path: &Path) -> Result<Config> {
        let text = std::fs::read_to_string(path).map_err(|e| {
            Error::Input(format!(
                "cannot read the configuration file {}: {e}",
                path.display()
            ))
        })?;
        Config::parse(&text, path)
    }

    /// The configuration in force: the file `flag` names (`--config`), else the one [`ENV`]
    /// names, else the platform's file if there is one (no file: every default built in).
    pub fn load(flag: Option<&Path>) -> Result<Config> {
        if let Some(p) = flag {
            return Config::read(p);
        }
        if let Some(p) = std::env::var_os(ENV).filter(|v| !v.is_empty()) {
            return Config::read(Path::new(&p));
        }
        match default_file() {
            Some(p) if p.is_file() => Config::read(&p),
            _ => Ok(Config::default()),
        }
    }

    /// The folder of the user's presets: `presets_dir`, else `presets/` beside the file.
    pub fn presets_folder(&self) -> Option<PathBuf> {
        self.presets_dir.clone().or_else(|| {
            self.file
                .as_ref()
                .and_then(|f| f.parent())
                .map(|d| d.join("presets"))
        })
    }

    /// The user's presets (the `*.toml` files of [`Config::presets_folder`], by name); none
    /// when the folder does not exist.
    pub fn user_presets(&self) -> Vec<UserPreset> {
        let Some(dir) = self.presets_folder() else {
            return Vec::new();
        };
        let Ok(entries) = std::fs::read_dir(&dir) else {
            return Vec::new();
        };
        let mut out: Vec<UserPreset> = entries
            .filter_map(|e| e.ok().map(|e| e.path()))
            .filter(|p| p.extension().is_some_and(|x| x == "toml") && p.is_file())
            .filter_map(|path| {
                let name = path.file_stem()?.to_str()?.to_string();
                let text = std::fs::read_to_string(&path).unwrap_or_default();
                Some(UserPreset {
                    name,
                    description: description_line(&text).unwrap_or_else(|| "preset file".into()),
                    path,
                })
            })
            .collect();
        out.sort_by(|a, b| a.name.cmp(&b.name));
        out
    }
}

/// The text of a preset's first `description = "…"` line, without parsing the file.
pub fn description_line(text: &str) -> Option<String> {
    text.lines()
        .find_map(|l| l.trim().strip_prefix("description"))
        .map(|rest| {
            rest.trim_start_matches([' ', '='])
                .trim()
                .trim_matches('"')
                .to_string()
        })
}
