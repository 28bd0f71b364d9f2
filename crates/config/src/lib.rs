//! The one configuration struct of openobject-nav, and the file-system conventions every
//! crate shares (the asset home, atomic writes).
//!
//! Every threshold, weight and size that the method uses lives here, in one [`Config`]
//! loadable from TOML. The defaults are the paper's values (OpenObject-NAV, Tang et al.) or,
//! where the paper is silent, the values of the systems it builds on (ConceptGraphs, Habitat).
//! Each field's doc comment names its symbol in the paper where it has one.
//!
//! A TOML file only needs the fields it changes: every section and field has a default.
//!
//! ```
//! let cfg = oon_config::Config::from_toml_str("[robot]\nradius_m = 0.2\n", "inline").unwrap();
//! assert_eq!(cfg.robot.radius_m, 0.2);
//! assert_eq!(cfg.grid.cell_m, 0.05);
//! ```

use std::path::{Path, PathBuf};

pub mod assets;
pub mod files;
pub use assets::{AssetHome, MissingAsset};

use serde::{Deserialize, Serialize};

/// Errors from reading a configuration file.
#[derive(Debug, thiserror::Error)]
pub enum ConfigError {
    /// The file could not be read.
    #[error("cannot read config file {path}: {source}")]
    Io {
        /// The file.
        path: PathBuf,
        /// The underlying error.
        source: std::io::Error,
    },
    /// The file is not valid TOML for [`Config`] (unknown field, wrong type, …).
    #[error("invalid config {origin}: {message}")]
    Parse {
        /// Where the text came from (a path, or a label).
        origin: String,
        /// What is wrong, with the field's location.
        message: String,
    },
    /// A value parsed but is out of its allowed range.
    #[error("invalid config {origin}: field `{field}`: {reason}")]
    Invalid {
        /// Where the text came from.
        origin: String,
        /// The dotted field name, e.g. `robot.radius_m`.
        field: &'static str,
        /// Why the value is rejected.
        reason: String,
    },
}

/// All parameters of openobject-nav. Sections follow the crates that use them.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, Default)]
#[serde(default, deny_unknown_fields)]
pub struct Config {
    /// The text encoder (SBERT).
    pub embed: EmbedConfig,
    /// The robot's body and camera (Habitat defaults, as in the paper's experiments).
    pub robot: RobotConfig,
    /// The 2D navigation grid.
    pub grid: GridConfig,
}

/// Parameters of the SBERT text encoder.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct EmbedConfig {
    /// Texts encoded in one forward pass. Default 32.
    pub batch_size: usize,
    /// Inputs longer than this many tokens are truncated (all-MiniLM-L6-v2 was trained at
    /// 256). Default 256.
    pub max_tokens: usize,
}

impl Default for EmbedConfig {
    fn default() -> Self {
        Self {
            batch_size: 32,
            max_tokens: 256,
        }
    }
}

/// The robot's body and sensor.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct RobotConfig {
    /// Radius of the robot's footprint, metres; obstacles are inflated by it. Default 0.18.
    pub radius_m: f32,
    /// Height of the camera above the floor, metres. Default 0.88.
    pub camera_height_m: f32,
    /// Horizontal field of view of the camera, degrees. Default 79.
    pub hfov_deg: f32,
    /// Nearest valid depth, metres. Default 0.1.
    pub depth_min_m: f32,
    /// Farthest valid depth, metres. Default 5.0.
    pub depth_max_m: f32,
}

impl Default for RobotConfig {
    fn default() -> Self {
        Self {
            radius_m: 0.18,
            camera_height_m: 0.88,
            hfov_deg: 79.0,
            depth_min_m: 0.1,
            depth_max_m: 5.0,
        }
    }
}

/// The 2D occupancy grid used for planning.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct GridConfig {
    /// Side of one grid cell, metres. Default 0.05.
    pub cell_m: f32,
}

impl Default for GridConfig {
    fn default() -> Self {
        Self { cell_m: 0.05 }
    }
}

impl Config {
    /// Parses a TOML text. `origin` names where it came from, for error messages.
    pub fn from_toml_str(text: &str, origin: &str) -> Result<Self, ConfigError> {
        let cfg: Config = toml::from_str(text).map_err(|e| ConfigError::Parse {
            origin: origin.to_owned(),
            message: e.to_string(),
        })?;
        cfg.validate(origin)?;
        Ok(cfg)
    }

    /// Reads and parses a TOML file.
    pub fn load(path: &Path) -> Result<Self, ConfigError> {
        let text = std::fs::read_to_string(path).map_err(|source| ConfigError::Io {
            path: path.to_owned(),
            source,
        })?;
        Self::from_toml_str(&text, &path.display().to_string())
    }

    /// The configuration as TOML, every field written out (for `config show` and reports).
    pub fn to_toml_string(&self) -> String {
        // Serialising plain structs of numbers cannot fail.
        toml::to_string_pretty(self).unwrap_or_else(|e| format!("# cannot serialise: {e}\n"))
    }

    /// Checks value ranges that the type system does not.
    pub fn validate(&self, origin: &str) -> Result<(), ConfigError> {
        let bad = |field: &'static str, reason: &str| ConfigError::Invalid {
            origin: origin.to_owned(),
            field,
            reason: reason.to_owned(),
        };
        let positive = [
            ("robot.radius_m", self.robot.radius_m),
            ("robot.camera_height_m", self.robot.camera_height_m),
            ("robot.depth_max_m", self.robot.depth_max_m),
            ("grid.cell_m", self.grid.cell_m),
        ];
        for (field, v) in positive {
            if !(v.is_finite() && v > 0.0) {
                return Err(bad(field, &format!("must be a positive number, got {v}")));
            }
        }
        if !(self.robot.hfov_deg > 0.0 && self.robot.hfov_deg < 180.0) {
            return Err(bad("robot.hfov_deg", "must be in (0, 180)"));
        }
        if !(self.robot.depth_min_m >= 0.0 && self.robot.depth_min_m < self.robot.depth_max_m) {
            return Err(bad(
                "robot.depth_min_m",
                "must be non-negative and below robot.depth_max_m",
            ));
        }
        if self.embed.batch_size == 0 {
            return Err(bad("embed.batch_size", "must be at least 1"));
        }
        if self.embed.max_tokens < 2 {
            return Err(bad(
                "embed.max_tokens",
                "must be at least 2 ([CLS] and [SEP])",
            ));
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn defaults_round_trip_through_toml() {
        let cfg = Config::default();
        let text = cfg.to_toml_string();
        let back = Config::from_toml_str(&text, "roundtrip").expect("parses");
        assert_eq!(cfg, back);
    }

    #[test]
    fn unknown_field_is_named() {
        let err = Config::from_toml_str("[robot]\nradius = 0.2\n", "x.toml").unwrap_err();
        let msg = err.to_string();
        assert!(msg.contains("x.toml") && msg.contains("radius"), "{msg}");
    }

    #[test]
    fn out_of_range_value_is_named() {
        let err = Config::from_toml_str("[grid]\ncell_m = -1.0\n", "x.toml").unwrap_err();
        assert!(err.to_string().contains("grid.cell_m"), "{err}");
    }
}
