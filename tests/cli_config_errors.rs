//! Configuration files with bad values: exit 2 before any work, an error that names the file
//! and the right key (never a neighbouring one, never Rust debug text); a byte-order mark at the
//! start of a file is read past.

#![allow(clippy::unwrap_used, clippy::expect_used)]

mod support;
use support::{continuum, temp_dir};

/// Runs `args` with `--config FILE` holding `text`: the exit code and standard error.
fn with_config(dir: &std::path::Path, args: &[&str], name: &str, text: &str) -> (i32, String) {
    let file = dir.join(name);
    std::fs::write(&file, text).unwrap();
    let mut full = args.to_vec();
    full.extend_from_slice(&["--config", file.to_str().unwrap(), "--out"]);
    full.push(dir.to_str().unwrap());
    let (code, _, stderr) = continuum(&full);
    (code, stderr)
}

#[test]
fn mission_file_errors_name_the_file_and_the_right_key() {
    let dir = temp_dir("mission");
    // (file text, the key the error must name, a key it must not name)
    let cases = [
        ("[mission]\nuv_cost = 0\n", "mission.uv_cost", "camera_cost"),
        (
            "[mission]\ncamera_cost = 0\n",
            "mission.camera_cost",
            "uv_cost",
        ),
        (
            "[mission]\ncell_size_m = 0.001\n",
            "mission.cell_size_m",
            "grid_cells",
        ),
        (
            "[mission.mcts]\niterations = 1000000000000\n",
            "mission.mcts.iterations",
            "imcts",
        ),
        ("[mission]\nbudget = 1000000\n", "mission.budget", "cost"),
        // The camera's geometry is a flattened `hal::CameraModel`: a typo beside it is still
        // refused by name.
        (
            "[sim.camera]\nwidth = 320\nnoise_sdt = 2.0\n",
            "unknown field `noise_sdt`",
            "widht",
        ),
        (
            "[mission.perception.feature_thresholds]\ncolour = [0.3, 0.4, 0.5]\n",
            "colour",
            "circularity",
        ),
        // A byte-order mark before the first table is read past: the error is the value's.
        ("\u{feff}[mission]\nuv_cost = 0\n", "mission.uv_cost", "BOM"),
    ];
    for (text, key, wrong) in cases {
        let (code, stderr) = with_config(&dir, &["mission"], "lab_mission.toml", text);
        assert_eq!(code, 2, "{text}: {stderr}");
        assert!(
            stderr.contains("lab_mission.toml") && stderr.contains(key),
            "{text}: expected the file and `{key}`: {stderr}"
        );
        assert!(!stderr.contains(wrong), "{text}: names `{wrong}`: {stderr}");
    }
}

#[test]
fn a_value_of_the_wrong_type_is_told_once() {
    let dir = temp_dir("wrong-type");
    let (code, stderr) = with_config(
        &dir,
        &["mission"],
        "lab_mission.toml",
        "[mission]\nbudget = \"x\"\n",
    );
    assert_eq!(code, 2, "{stderr}");
    assert!(
        stderr.contains("lab_mission.toml") && stderr.contains("line 2"),
        "{stderr}"
    );
    assert_eq!(
        stderr.matches("expected u32").count(),
        1,
        "the parser's message is printed once: {stderr}"
    );
}

#[test]
fn mvp_study_file_errors_name_the_file_and_the_key() {
    let dir = temp_dir("mvp");
    let args = ["experiment", "mvp", "--maps", "1", "--budgets", "60"];
    let cases = [
        ("nss_cost = 0\n", "`nss_cost`", "move_cost"),
        ("move_cost = 0\n", "`move_cost`", "nss_cost"),
        // TOML's reader takes the first two of three numbers for a cell; the file says three.
        ("goal = [19, 19, 19]\n", "`goal` as a cell [x, y]", "start"),
        ("start = [3]\n", "`start` as a cell [x, y]", "goal"),
        // This used to run and fail as "expected 9 hyper-parameters, found 9".
        ("alpha0 = 1e308\n", "`alpha0`", "hyper-parameters, found"),
        (
            "[mcts]\niterations = 1000000000000\n",
            "`mcts.iterations`",
            "imcts",
        ),
        ("\u{feff}nss_cost = 0\n", "`nss_cost`", "move_cost"),
    ];
    for (text, key, wrong) in cases {
        let (code, stderr) = with_config(&dir, &args, "study.toml", text);
        assert_eq!(code, 2, "{text}: {stderr}");
        assert!(
            stderr.contains("study.toml") && stderr.contains(key),
            "{text}: expected the file and {key}: {stderr}"
        );
        assert!(!stderr.contains(wrong), "{text}: names `{wrong}`: {stderr}");
    }
    // With a byte-order mark a valid file is read as it is without one.
    let (code, stderr) = with_config(
        &dir,
        &[
            "experiment",
            "mvp",
            "--maps",
            "1",
            "--budgets",
            "60",
            "--policies",
            "greedy",
        ],
        "bom.toml",
        "\u{feff}nss_cost = 2\n",
    );
    assert_eq!(code, 0, "{stderr}");
}

#[test]
fn rover_file_errors_are_sentences_naming_the_key() {
    let dir = temp_dir("rover");
    let cases = [
        (
            "[ros2.topics]\nimage = \"/a b//c\"\n",
            "ros2.topics.image: `/a b//c` is not a ROS 2 name",
        ),
        (
            "[ros2.topics]\ncmd_vel = \"/cmd//vel\"\n",
            "ros2.topics.cmd_vel: `/cmd//vel` is not a ROS 2 name: it has an empty part",
        ),
        ("[ros2]\nnode_name = \"rover 1\"\n", "ros2.node_name"),
        ("[ros2]\nimage_timeout_s = 1e300\n", "ros2.image_timeout_s"),
        ("[ros2]\nhistory_depth = 100000000\n", "ros2.history_depth"),
        ("[ros2.camera]\nwidht = 320\n", "unknown field `widht`"),
        (
            "[ros2.camera]\nground_sampling_m = 0.0\n",
            "ros2.camera.ground_sampling_m",
        ),
    ];
    for (text, message) in cases {
        let (code, stderr) = with_config(&dir, &["rover", "--no-record"], "rover.toml", text);
        assert_eq!(code, 2, "{text}: {stderr}");
        assert!(
            stderr.contains("rover.toml") && stderr.contains(message),
            "{text}: {stderr}"
        );
        assert!(!stderr.contains("BadSlash"), "{stderr}");
    }
}
