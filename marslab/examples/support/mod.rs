//! What the lab examples share: the mission and lab settings they run with.

use autonomy::mission::MissionConfig;
use autonomy::settings::from_toml_over_defaults;
use marslab::MissionFile;
use simrover::SimConfig;

/// The `[mission]` and `[sim]` tables of the mission file named by `MISSION`, read as
/// `continuum mission --config` reads it (either table may be left out, and a key left out keeps
/// its default), or the embedded defaults when `MISSION` is not set.
pub fn mission_and_lab() -> (MissionConfig, SimConfig) {
    let Ok(path) = std::env::var("MISSION") else {
        return (MissionConfig::default(), SimConfig::default());
    };
    let text = std::fs::read_to_string(&path).unwrap_or_else(|e| panic!("reading {path}: {e}"));
    let file: MissionFile =
        from_toml_over_defaults(&text).unwrap_or_else(|e| panic!("{path}: {e}"));
    file.validate().unwrap_or_else(|e| panic!("{path}: {e}"));
    (file.mission, file.sim)
}
