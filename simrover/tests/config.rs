//! The configuration file: embedded defaults, unknown keys and invalid values.

#![allow(clippy::unwrap_used, clippy::expect_used, clippy::needless_range_loop)]

use std::path::Path;

use simrover::{SimConfig, SimError};

#[test]
fn the_shipped_file_is_the_embedded_default() {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("marslab.toml");
    let from_file = SimConfig::from_file(&path).unwrap();
    assert_eq!(from_file, SimConfig::default());
    let text = SimConfig::default().to_toml_string().unwrap();
    assert_eq!(
        SimConfig::from_toml_str(&text, "round trip").unwrap(),
        SimConfig::default()
    );
}

#[test]
fn missing_keys_keep_their_defaults() {
    let config = SimConfig::from_toml_str("[rocks]\ndensity_per_m2 = 12.5\n", "part.toml").unwrap();
    assert_eq!(config.rocks.density_per_m2, 12.5);
    assert_eq!(config.arena, SimConfig::default().arena);
    assert_eq!(config.rocks.grid_m, 0.02);
}

#[test]
fn an_unknown_key_is_an_error_naming_the_key_and_the_file() {
    let err = SimConfig::from_toml_str("[camera]\nwidht = 320\n", "lab.toml").unwrap_err();
    let text = err.to_string();
    assert!(matches!(err, SimError::Config { .. }));
    assert!(
        text.contains("lab.toml") && text.contains("widht"),
        "{text}"
    );
    let err = SimConfig::from_toml_str("[cameras]\nwidth = 320\n", "lab.toml").unwrap_err();
    assert!(err.to_string().contains("cameras"), "{err}");
}

#[test]
fn invalid_values_are_errors_naming_the_key() {
    for (toml, key) in [
        ("[locations.desert]\npowder = [0.5, 0.5, 0.5]\nground_rgb = [0.5, 0.5, 0.5]\n[locations.desert.rock_kinds]\nsandstone = 1.0\nbasalt = 0.0\nconglomerate = 0.0\nquartz = 0.0\nscoria = 0.0\n", "locations.desert.powder"),
        ("[physics]\ndt_s = 0.0\n", "physics.dt_s"),
        ("[rover]\nmax_speed_mps = -1.0\n", "rover.max_speed_mps"),
        ("[faults]\ndropped_frame_probability = 1.5\n", "faults.dropped_frame_probability"),
        ("[regions]\ncount = 2\n", "regions.count"),
        ("[camera]\nwidth = 0\n", "camera"),
        ("[rocks.thresholds]\ncircularity = [0.9, 0.7]\n", "rocks.thresholds.circularity"),
    ] {
        let err = SimConfig::from_toml_str(toml, "bad.toml").unwrap_err().to_string();
        assert!(err.contains(key) && err.contains("bad.toml"), "{key}: {err}");
    }
}

#[test]
fn a_missing_file_is_an_io_error() {
    let err = SimConfig::from_file(Path::new("/nonexistent/lab.toml")).unwrap_err();
    assert!(matches!(err, SimError::Io { .. }), "{err}");
}

#[test]
fn an_array_of_the_wrong_length_is_an_error_not_silently_cut() {
    // TOML's own reader would take the first two values of the three.
    let err = SimConfig::from_toml_str(
        "[obstacles]\nlarge_rock_radius_m = [0.05, 0.08, 0.3]\n",
        "lab.toml",
    )
    .unwrap_err()
    .to_string();
    assert!(
        err.contains("lab.toml")
            && err.contains("large_rock_radius_m")
            && err.contains("invalid length 3"),
        "{err}"
    );
    let err = SimConfig::from_toml_str("[uv]\nlamp_rgb = [0.1, 0.2]\n", "lab.toml")
        .unwrap_err()
        .to_string();
    assert!(
        err.contains("lamp_rgb") && err.contains("3 numbers"),
        "{err}"
    );
}

#[test]
fn the_camera_table_holds_the_hal_camera_model_and_the_noise_under_the_same_keys() {
    let config = SimConfig::from_toml_str(
        "[camera]\nwidth = 320\nheight = 200\nground_sampling_m = 0.001\ncentre_x_m = 0.6\n\
         centre_y_m = -0.05\nnoise_std = 1.5\n",
        "cam.toml",
    )
    .unwrap();
    let expected = simrover::CameraModel {
        width: 320,
        height: 200,
        ground_sampling_m: 0.001,
        centre_x_m: 0.6,
        centre_y_m: -0.05,
    };
    assert_eq!(config.camera.model, expected);
    assert_eq!(config.camera.noise_std, 1.5);
    // The lab reports the geometry it was given.
    assert_eq!(
        hal::ArmCamera::model(&simrover::MarsLab::new(config, 3).unwrap()),
        expected
    );
    // A key left out keeps its default, in either part of the table.
    let config = SimConfig::from_toml_str("[camera]\ncentre_x_m = 0.7\n", "cam.toml").unwrap();
    assert_eq!(config.camera.centre_x_m, 0.7);
    assert_eq!(config.camera.width, 800);
    assert_eq!(config.camera.noise_std, 3.0);
    // The table is written as it is read: geometry and noise side by side.
    let text = SimConfig::default().to_toml_string().unwrap();
    assert!(
        text.contains(
            "[camera]\nwidth = 800\nheight = 600\nground_sampling_m = 0.0005\ncentre_x_m = 0.5\n\
             centre_y_m = 0.0\nnoise_std = 3.0\n"
        ),
        "{text}"
    );
}

#[test]
fn an_unknown_camera_key_is_refused_beside_the_flattened_model() {
    // The model's keys are read through `serde(flatten)`: a key neither the model nor the noise
    // knows must still be an error, whatever its position in the table.
    for (text, key) in [
        ("[camera]\nnoise_sdt = 2.0\n", "noise_sdt"),
        (
            "[camera]\nwidth = 320\ncentre_z_m = 0.1\nnoise_std = 2.0\n",
            "centre_z_m",
        ),
        ("[camera]\nground_sampling = 0.001\n", "ground_sampling"),
    ] {
        let err = SimConfig::from_toml_str(text, "cam.toml")
            .unwrap_err()
            .to_string();
        assert!(
            err.contains("cam.toml") && err.contains(&format!("unknown field `{key}`")),
            "{text}: {err}"
        );
    }
}

#[test]
fn thresholds_read_as_a_pair_or_a_named_table_and_nothing_else() {
    let pair =
        SimConfig::from_toml_str("[rocks.thresholds]\nsize_m2 = [2e-4, 9e-4]\n", "t.toml").unwrap();
    let table = SimConfig::from_toml_str(
        "[rocks.thresholds]\nsize_m2 = { low_max = 2e-4, medium_max = 9e-4 }\n",
        "t.toml",
    )
    .unwrap();
    assert_eq!(pair, table);
    assert_eq!(
        pair.rocks.thresholds.size_m2,
        simrover::LevelThresholds::new(2e-4, 9e-4)
    );
    assert_eq!(
        pair.rocks.thresholds.circularity,
        simrover::FeatureThresholds::default().circularity
    );
    for (text, says) in [
        ("size_m2 = [2e-4, 5e-4, 9e-4]", "invalid length 3"),
        ("size_m2 = [2e-4]", "invalid length 1"),
        (
            "size_m2 = { low_max = 2e-4, medum_max = 9e-4 }",
            "unknown field `medum_max`",
        ),
        ("size_m2 = { low_max = 2e-4 }", "missing field `medium_max`"),
    ] {
        let err = SimConfig::from_toml_str(&format!("[rocks.thresholds]\n{text}\n"), "t.toml")
            .unwrap_err()
            .to_string();
        assert!(
            err.contains("t.toml") && err.contains(says),
            "{text}: {err}"
        );
    }
}
