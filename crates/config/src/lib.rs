//! The one configuration struct of openobject-nav, and the file-system conventions every
//! crate shares (the asset home, atomic writes).
//!
//! Every threshold, weight and size that the method uses lives here, in one [`Config`]
//! loadable from TOML. The defaults are the paper's values (OpenObject-NAV, Tang et al.) or,
//! where the paper is silent, the values of the systems it builds on (ConceptGraphs, Habitat).
//! Each field is declared once, in its section's file of [`sections`]: name, type, default,
//! range, doc and its symbol in the paper. `docs/configuration.md` is generated from those
//! declarations ([`mod@reference`]), and a test keeps it current.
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
mod declare;
pub mod files;
pub mod reference;
pub mod sections;
pub use assets::{AssetHome, MissingAsset, data_dir};
pub use declare::{Check, FieldInfo, SectionInfo};
pub use sections::*;

use declare::Section;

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

/// Declares [`Config`] from its sections, in the order `config show` and the reference list
/// them: the struct, its validation and the reference's section list.
macro_rules! config {
    ($($key:ident: $ty:ident,)*) => {
        /// All parameters of openobject-nav, a section per part of the method. Each section is
        /// declared once, in its own file of [`sections`]; `docs/configuration.md` is made from
        /// those declarations ([`reference::markdown`]).
        #[derive(Debug, Clone, PartialEq, Serialize, Deserialize, Default)]
        #[serde(default, deny_unknown_fields)]
        pub struct Config {
            $(
                #[doc = concat!("The `[", stringify!($key), "]` section: [`", stringify!($ty), "`].")]
                pub $key: $ty,
            )*
        }

        impl Config {
            /// Checks every field against its declared range, then the relations among each
            /// section's fields.
            pub fn validate(&self, origin: &str) -> Result<(), ConfigError> {
                $(
                    Section::validate(&self.$key).map_err(|e| ConfigError::Invalid {
                        origin: origin.to_owned(),
                        field: e.field,
                        reason: e.reason,
                    })?;
                )*
                Ok(())
            }

            /// Every section's declaration, in order: what [`reference::markdown`] prints.
            pub fn sections() -> Vec<SectionInfo> {
                vec![$(<$ty as Section>::info(),)*]
            }
        }
    };
}

config! {
    embed: EmbedConfig,
    robot: RobotConfig,
    grid: GridConfig,
    gt_map: GtMapConfig,
    crsg: CrsgConfig,
    query: QueryConfig,
    commonsense: CommonsenseConfig,
    house: HouseConfig,
    perception: PerceptionConfig,
    tasks: TasksConfig,
    mapping: MappingConfig,
    detector: DetectorConfig,
    box_mask: BoxMaskConfig,
    ros: RosConfig,
    map_eval: MapEvalConfig,
    nav: NavConfig,
    llm: LlmConfig,
    paper: PaperConfig,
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
    fn each_llm_backend_is_accepted_and_others_are_named() {
        for backend in ["kb", "prior", "local", "openai"] {
            let text = format!("[llm]\nbackend = \"{backend}\"\n");
            let cfg = Config::from_toml_str(&text, "x.toml").expect("accepted");
            assert_eq!(cfg.llm.backend, backend);
        }
        let err = Config::from_toml_str("[llm]\nbackend = \"gpt\"\n", "x.toml").unwrap_err();
        assert!(err.to_string().contains("llm.backend"), "{err}");
        let err = Config::from_toml_str("[llm]\nlocal_scoring = \"pmu\"\n", "x.toml").unwrap_err();
        assert!(err.to_string().contains("llm.local_scoring"), "{err}");
        let cfg = Config::from_toml_str("[llm]\nlocal_scoring = \"pmi\"\n", "x.toml").expect("ok");
        assert_eq!(cfg.llm.local_scoring, "pmi");
    }

    #[test]
    fn knowledge_base_parameters_out_of_range_are_named() {
        for (text, field) in [
            (
                "[commonsense]\nkb_prior_weight = -1.0\n",
                "commonsense.kb_prior_weight",
            ),
            (
                "[commonsense]\nkb_min_similarity = 1.5\n",
                "commonsense.kb_min_similarity",
            ),
        ] {
            let err = Config::from_toml_str(text, "x.toml").unwrap_err();
            assert!(err.to_string().contains(field), "{err}");
        }
    }

    #[test]
    fn out_of_range_value_is_named() {
        let err = Config::from_toml_str("[grid]\ncell_m = -1.0\n", "x.toml").unwrap_err();
        assert!(err.to_string().contains("grid.cell_m"), "{err}");
        for bad in [
            "scan_tilt_deg = -5.0",
            "scan_tilt_deg = 70.0",
            "scan_tilt_deg = nan",
        ] {
            let err = Config::from_toml_str(&format!("[robot]\n{bad}\n"), "x.toml").unwrap_err();
            assert!(
                err.to_string().contains("robot.scan_tilt_deg"),
                "{bad}: {err}"
            );
        }
        assert!(Config::from_toml_str("[robot]\nscan_tilt_deg = 0.0\n", "x.toml").is_ok());
    }
}

#[cfg(test)]
mod relation_tests {
    use super::*;

    /// The checks among a section's fields name the field they reject, and the file.
    #[test]
    fn fields_that_disagree_with_each_other_are_named() {
        for (text, field) in [
            ("[robot]\ndepth_min_m = 6.0\n", "robot.depth_min_m"),
            (
                "[robot]\nlight_kelvin_min = 7000.0\n",
                "robot.light_kelvin_min",
            ),
            ("[house]\nrooms_min = 13\n", "house.rooms_min"),
            ("[house]\ndoor_width_m = 1.7\n", "house.door_width_m"),
            ("[tasks]\ngoals_min = 6\n", "tasks.goals_min"),
            (
                "[tasks]\nimage_view_min_m = 2.0\n",
                "tasks.image_view_min_m",
            ),
            ("[crsg]\nwall_band_min_m = 9.0\n", "crsg.wall_band_min_m"),
            (
                "[nav]\ncolour_shading_min = 2.0\n",
                "nav.colour_shading_min",
            ),
            (
                "[mapping]\nworld_up = [0.0, 0.0, 0.0]\n",
                "mapping.world_up",
            ),
            ("[mapping]\ndepth_min_m = 5.0\n", "mapping.depth_min_m"),
        ] {
            let err = Config::from_toml_str(text, "x.toml").unwrap_err();
            let msg = err.to_string();
            assert!(
                msg.contains(field) && msg.contains("x.toml"),
                "{text}: {msg}"
            );
        }
    }

    /// Each declared range is enforced: a value just outside it is refused with the range
    /// in the message, one at its closed bound accepted.
    #[test]
    fn declared_ranges_are_enforced_with_the_range_in_the_message() {
        let err = Config::from_toml_str("[perception]\nmiss_base = 1.5\n", "x.toml").unwrap_err();
        assert!(err.to_string().contains("perception.miss_base"), "{err}");
        assert!(err.to_string().contains("[0, 1]"), "{err}");
        let err = Config::from_toml_str("[llm]\ncache = \"rw\"\n", "x.toml").unwrap_err();
        assert!(err.to_string().contains("`write`"), "{err}");
        let err = Config::from_toml_str("[crsg]\nroom_types = []\n", "x.toml").unwrap_err();
        assert!(err.to_string().contains("crsg.room_types"), "{err}");
        let err = Config::from_toml_str("[box_mask]\ndepth_step = 0.0\n", "x.toml").unwrap_err();
        assert!(err.to_string().contains("box_mask.depth_step"), "{err}");
        assert!(err.to_string().contains("(0, 1]"), "{err}");
        assert!(Config::from_toml_str("[perception]\nmiss_base = 1.0\n", "x.toml").is_ok());
        assert!(Config::from_toml_str("[nav]\nsuccess_score = -1.0\n", "x.toml").is_ok());
    }
}
