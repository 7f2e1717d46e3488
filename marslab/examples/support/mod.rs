//! What the lab examples share: the mission and lab settings they run with.

use autonomy::mission::MissionConfig;
use simrover::SimConfig;

/// The `[mission]` and `[sim]` tables of the mission file named by `MISSION` (either table may
/// be left out), or the embedded defaults when `MISSION` is not set.
pub fn mission_and_lab() -> (MissionConfig, SimConfig) {
    let Ok(path) = std::env::var("MISSION") else {
        return (MissionConfig::default(), SimConfig::default());
    };
    let text = std::fs::read_to_string(&path).unwrap_or_else(|e| panic!("reading {path}: {e}"));
    let file: toml::Value = toml::from_str(&text).unwrap_or_else(|e| panic!("{path}: {e}"));
    let table = |key: &str| file.get(key).cloned();
    (
        table("mission").map_or_else(MissionConfig::default, |t| {
            t.try_into()
                .unwrap_or_else(|e| panic!("{path}: [mission]: {e}"))
        }),
        table("sim").map_or_else(SimConfig::default, |t| {
            t.try_into()
                .unwrap_or_else(|e| panic!("{path}: [sim]: {e}"))
        }),
    )
}
