//! Settings files override the embedded defaults key by key.
//!
//! serde's `#[serde(default)]` fills the missing keys of a table from the `Default` of that
//! table's own type, not from the default of the file it sits in. A mission's default planner
//! runs informed MCTS with 100 iterations and a 2 s limit, while `ImctsConfig::default()` (the
//! Mars study's) has 40 and no limit: read the plain serde way, a mission file holding only
//! `[mission.imcts] exploration = 0.15` would also cut the iterations and drop the limit.
//! [`from_toml_over_defaults`] instead lays the file's tables over the whole default
//! configuration, so a key left out keeps the value it has when the file is left out.

use serde::de::DeserializeOwned;
use serde::Serialize;

/// Why a settings text cannot be read.
#[derive(Debug, thiserror::Error)]
pub enum SettingsError {
    /// The text is not TOML, has an unknown key, or a value of the wrong type; the message
    /// names the key and, where the parser knows it, the line.
    #[error(transparent)]
    Toml(#[from] toml::de::Error),
    /// The embedded defaults could not be written as TOML: a defect of the settings type.
    #[error("the default settings cannot be written as TOML: {0}")]
    Defaults(toml::ser::Error),
}

// Not `#[from]`: that would also make the error the variant's `source`, and a report of the
// whole chain would then print its message twice.
impl From<toml::ser::Error> for SettingsError {
    fn from(e: toml::ser::Error) -> Self {
        Self::Defaults(e)
    }
}

/// Reads settings of type `C` from TOML text: every key the text gives overrides that key of
/// `C::default()`, and every key it leaves out keeps its default value, however deep the table.
/// Arrays are replaced whole. Errors name the key and the line, as serde's would.
pub fn from_toml_over_defaults<C>(text: &str) -> Result<C, SettingsError>
where
    C: Serialize + DeserializeOwned + Default,
{
    let file: toml::Table = toml::from_str(text)?;
    let mut merged = toml::Table::try_from(C::default())?;
    overlay(&mut merged, file);
    toml::Value::Table(merged).try_into().map_err(|layered| {
        // The merged table has lost the file's lines: where the text read on its own fails
        // too (an unknown key, a wrong type), its error says where.
        match toml::from_str::<C>(text) {
            Err(direct) => SettingsError::Toml(direct),
            Ok(_) => SettingsError::Toml(layered),
        }
    })
}

/// Lays `file` over `base`: tables merge key by key, every other value replaces the base's.
fn overlay(base: &mut toml::Table, file: toml::Table) {
    for (key, value) in file {
        match (base.get_mut(&key), value) {
            (Some(toml::Value::Table(below)), toml::Value::Table(above)) => overlay(below, above),
            (_, value) => {
                base.insert(key, value);
            }
        }
    }
}

#[cfg(test)]
mod tests {
    #![allow(clippy::unwrap_used)]

    use super::*;
    use crate::mission::MissionConfig;

    #[test]
    fn an_empty_file_is_the_default() {
        let config: MissionConfig = from_toml_over_defaults("").unwrap();
        assert_eq!(config, MissionConfig::default());
    }

    #[test]
    fn a_key_left_out_of_a_nested_table_keeps_the_missions_default() {
        let defaults = MissionConfig::default();
        // The mission's planner defaults differ from `ImctsConfig::default()`: the test means
        // something only while they do.
        assert_ne!(defaults.imcts, planning::ImctsConfig::default());
        let config: MissionConfig =
            from_toml_over_defaults("[imcts]\nexploration = 0.15\n").unwrap();
        assert_eq!(config.imcts.exploration, 0.15);
        assert_eq!(config.imcts.iterations, defaults.imcts.iterations);
        assert_eq!(config.imcts.time_limit_s, defaults.imcts.time_limit_s);
        assert_eq!(config.mcts, defaults.mcts);
        assert_eq!(config.budget, defaults.budget);
    }

    #[test]
    fn given_keys_and_arrays_replace_the_defaults() {
        let text = "budget = 12\n[kernel]\nsigma_cells = 1.5\n\
                    [camera_model]\ndetected_rocks_per_frame = 2.0\n";
        let config: MissionConfig = from_toml_over_defaults(text).unwrap();
        let defaults = MissionConfig::default();
        assert_eq!(config.budget, 12);
        assert_eq!(config.kernel.sigma_cells, 1.5);
        assert_eq!(config.kernel.cutoff_cells, defaults.kernel.cutoff_cells);
        assert_eq!(config.camera_model.detected_rocks_per_frame, Some(2.0));
        assert_eq!(
            config.camera_model.confusion,
            defaults.camera_model.confusion
        );
    }

    #[test]
    fn errors_name_the_key_and_the_line() {
        let err = from_toml_over_defaults::<MissionConfig>("budget = 3\n[imcts]\nexplore = 1\n")
            .unwrap_err()
            .to_string();
        assert!(err.contains("explore") && err.contains("line 3"), "{err}");
        let err = from_toml_over_defaults::<MissionConfig>("[imcts]\niterations = \"many\"\n")
            .unwrap_err()
            .to_string();
        assert!(
            err.contains("iterations") || err.contains("line 2"),
            "{err}"
        );
        assert!(from_toml_over_defaults::<MissionConfig>("[imcts\n").is_err());
    }
}
