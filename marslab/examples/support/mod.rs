//! What the lab examples share: the mission and lab settings they run with.

use autonomy::mission::MissionConfig;
use autonomy::settings::from_toml_over_defaults;
use simrover::SimConfig;

/// The `[mission]` and `[sim]` tables of the mission file named by `MISSION` (either table may
/// be left out, and a key left out keeps its default, as in `continuum mission --config`), or
/// the embedded defaults when `MISSION` is not set.
pub fn mission_and_lab() -> (MissionConfig, SimConfig) {
    let Ok(path) = std::env::var("MISSION") else {
        return (MissionConfig::default(), SimConfig::default());
    };
    let text = std::fs::read_to_string(&path).unwrap_or_else(|e| panic!("reading {path}: {e}"));
    let file: toml::Table = toml::from_str(&text).unwrap_or_else(|e| panic!("{path}: {e}"));
    let table = |key: &str| {
        file.get(key)
            .map(|t| toml::to_string(t).unwrap_or_else(|e| panic!("{path}: [{key}]: {e}")))
            .unwrap_or_default()
    };
    (
        from_toml_over_defaults(&table("mission"))
            .unwrap_or_else(|e| panic!("{path}: [mission]: {e}")),
        from_toml_over_defaults(&table("sim")).unwrap_or_else(|e| panic!("{path}: [sim]: {e}")),
    )
}
