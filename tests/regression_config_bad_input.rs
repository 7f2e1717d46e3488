//! Bad configuration files: a bounded, seeded corpus of mutated valid files (byte flips,
//! truncation, duplicated and deleted lines, huge, negative and non-finite numbers) for every
//! loader (the MVP and Mars study files, a mission's `[mission]`, the lab's `[sim]`, a rover's
//! `[ros2]`) must read and validate, or give a typed error naming the key; never panic. A study
//! file that validates is built into its setting (which allocates per cell), and an MVP one
//! also runs one short mission. Then the values that misbehaved before, by name.

#![allow(clippy::unwrap_used, clippy::expect_used)]

use autonomy::mission::MissionConfig;
use autonomy::settings::from_toml_over_defaults;
use hal::ros2::Ros2Config;
use hal::FeatureThresholds;
use knowledge::{mars_network, mvp_network};
use perception::PerceptionConfig;
use proptest::prelude::*;
use proptest::test_runner::{Config, RngAlgorithm, TestRng, TestRunner};
use simrover::SimConfig;
use studies::experiment::StudyPlan;
use studies::mars::{MarsConfig, MarsModel, MarsSetting};
use studies::mvp::{run_mvp_study, MvpConfig, MvpPolicyKind, MvpPriors, MvpSetting};

/// Numbers for the `Number` mutation: beyond every integer type, huge, tiny, negative, not
/// numbers, and sizes that allocated gigabytes before they were bounded.
const NUMBERS: [&str; 14] = [
    "1e308",
    "-1e308",
    "nan",
    "inf",
    "-inf",
    "-1",
    "0",
    "-0.0",
    "18446744073709551616",
    "9223372036854775807",
    "4294967296",
    "4096",
    "1000000000",
    "1e-320",
];

#[derive(Debug, Clone)]
enum Mutation {
    Flip(usize, u8),
    Truncate(usize),
    Duplicate(usize),
    Delete(usize),
    Number(usize, usize),
}

fn mutation() -> impl Strategy<Value = Mutation> {
    prop_oneof![
        1 => (any::<usize>(), any::<u8>()).prop_map(|(i, b)| Mutation::Flip(i, b)),
        1 => any::<usize>().prop_map(Mutation::Truncate),
        1 => any::<usize>().prop_map(Mutation::Duplicate),
        1 => any::<usize>().prop_map(Mutation::Delete),
        // Numbers are where values go wrong: three times as likely as the others.
        3 => (any::<usize>(), 0..NUMBERS.len()).prop_map(|(k, n)| Mutation::Number(k, n)),
    ]
}

fn apply(text: &str, m: &Mutation) -> String {
    let lines: Vec<&str> = text.lines().collect();
    let nl = lines.len().max(1);
    match *m {
        Mutation::Flip(i, b) => {
            let mut bytes = text.as_bytes().to_vec();
            if !bytes.is_empty() {
                let i = i % bytes.len();
                bytes[i] = b;
            }
            String::from_utf8_lossy(&bytes).into_owned()
        }
        Mutation::Truncate(n) => {
            let mut n = n % (text.len() + 1);
            while !text.is_char_boundary(n) {
                n -= 1;
            }
            text[..n].to_string()
        }
        Mutation::Duplicate(k) => {
            let mut out = lines.clone();
            if !lines.is_empty() {
                out.insert(k % nl, lines[k % nl]);
            }
            out.join("\n")
        }
        Mutation::Delete(k) => {
            let mut out = lines.clone();
            if !out.is_empty() {
                out.remove(k % nl);
            }
            out.join("\n")
        }
        Mutation::Number(k, n) => {
            // The values after `=` that start like a number.
            let spans: Vec<(usize, usize)> = text
                .match_indices("= ")
                .map(|(i, _)| i + 2)
                .filter(|&i| {
                    text[i..]
                        .chars()
                        .next()
                        .is_some_and(|c| c.is_ascii_digit() || c == '-')
                })
                .map(|i| {
                    let end = text[i..]
                        .find(['\n', ',', ']'])
                        .map_or(text.len(), |e| i + e);
                    (i, end)
                })
                .collect();
            if spans.is_empty() {
                return text.to_string();
            }
            let (a, b) = spans[k % spans.len()];
            format!("{}{}{}", &text[..a], NUMBERS[n], &text[b..])
        }
    }
}

/// A loader: what it does with the text, `Ok` or the error as the user would see it.
type Load = fn(&str) -> Result<(), String>;

fn load_mvp(text: &str) -> Result<(), String> {
    let config: MvpConfig = from_toml_over_defaults(text).map_err(|e| e.to_string())?;
    config.validate().map_err(|e| {
        assert!(!e.key.is_empty(), "{e}");
        e.to_string()
    })?;
    let setting = MvpSetting::new(config, mvp_network().unwrap()).map_err(|e| e.to_string())?;
    // One short mission where the budget reaches the goal (the run must not fail either).
    let budget = setting
        .cost_to_goal(setting.start_cell())
        .saturating_add(3 * setting.config.nss_cost);
    if budget > 400 {
        return Ok(());
    }
    let plan = StudyPlan {
        maps: 1,
        budgets: vec![budget],
        policies: vec![MvpPolicyKind::Greedy],
        seed: 7,
    };
    let trials =
        run_mvp_study(&setting, MvpPriors::default(), &plan, &|| {}).map_err(|e| e.to_string())?;
    assert!(trials[0].outcome.spent <= budget, "{trials:?}");
    Ok(())
}

fn load_mars(text: &str) -> Result<(), String> {
    let config: MarsConfig = from_toml_over_defaults(text).map_err(|e| e.to_string())?;
    config.validate().map_err(|e| {
        assert!(!e.key.is_empty(), "{e}");
        e.to_string()
    })?;
    let model = MarsModel::new(&mars_network().unwrap()).unwrap();
    MarsSetting::new(config, model).map_err(|e| e.to_string())?;
    Ok(())
}

fn load_mission(text: &str) -> Result<(), String> {
    let config: MissionConfig = from_toml_over_defaults(text).map_err(|e| e.to_string())?;
    config.validate().map_err(|e| {
        assert!(!e.key.is_empty(), "{e}");
        e.to_string()
    })
}

fn load_sim(text: &str) -> Result<(), String> {
    SimConfig::from_toml_str(text, "lab.toml")
        .map(|_| ())
        .map_err(|e| e.to_string())
}

fn load_ros2(text: &str) -> Result<(), String> {
    let config: Ros2Config = toml::from_str(text).map_err(|e| e.to_string())?;
    config.validate()
}

fn seeds() -> Vec<(&'static str, String, Load)> {
    vec![
        (
            "mvp",
            toml::to_string(&MvpConfig::default()).unwrap(),
            load_mvp,
        ),
        (
            "mars",
            toml::to_string(&MarsConfig::default()).unwrap(),
            load_mars,
        ),
        (
            "mission",
            toml::to_string(&MissionConfig::default()).unwrap(),
            load_mission,
        ),
        (
            "sim",
            SimConfig::default().to_toml_string().unwrap(),
            load_sim,
        ),
        (
            "ros2",
            toml::to_string(&Ros2Config::default()).unwrap(),
            load_ros2,
        ),
    ]
}

#[test]
fn mutated_configuration_files_load_or_give_a_typed_error() {
    // Seeded, so that a failure repeats; a few seconds for all five loaders.
    let config = Config {
        cases: 300,
        failure_persistence: None,
        ..Config::default()
    };
    for (i, (name, seed, load)) in seeds().into_iter().enumerate() {
        // The unmutated file is valid: a corpus of mutants of a broken file would test nothing.
        load(&seed).unwrap_or_else(|e| panic!("{name}: the seed itself fails: {e}"));
        let rng = TestRng::from_seed(RngAlgorithm::ChaCha, &[i as u8 + 11; 32]);
        let mut runner = TestRunner::new_with_rng(config.clone(), rng);
        runner
            .run(&proptest::collection::vec(mutation(), 1..4), |ms| {
                let mut text = seed.clone();
                for m in &ms {
                    text = apply(&text, m);
                }
                if let Err(e) = load(&text) {
                    prop_assert!(!e.is_empty());
                    prop_assert!(!e.contains("Some(") && !e.contains("None"), "{e}");
                }
                Ok(())
            })
            .unwrap_or_else(|e| panic!("{name}: {e}"));
    }
}

/// The error of `load` on `text`, which must fail.
fn error_of(load: Load, text: &str) -> String {
    match load(text) {
        Ok(()) => panic!("accepted:\n{text}"),
        Err(e) => e,
    }
}

#[test]
fn regression_values_that_misbehaved_are_refused_naming_their_key() {
    // (loader, file, what the error must say)
    let cases: [(Load, &str, &str); 12] = [
        // TOML's reader kept the first two numbers.
        (load_mvp, "goal = [19, 19, 19]\n", "`goal` as a cell [x, y]"),
        // Said "expected 9 hyper-parameters, found 9" mid-run.
        (load_mvp, "alpha0 = 1e308\n", "`alpha0`"),
        (load_mvp, "nss_cost = 0\n", "`nss_cost`"),
        (
            load_mvp,
            "[mcts]\niterations = 1000000000000\n",
            "`mcts.iterations`",
        ),
        // Reported as `camera_cost`.
        (load_mars, "uv_cost = 0\n", "`uv_cost`"),
        // Aborted on an 8 GiB allocation.
        (
            load_mars,
            "grid_cells = 4096\ngrid_rows = 4096\n",
            "`grid_cells`",
        ),
        (
            load_mars,
            "camera_width_rock_cells = 1000000000\n",
            "`camera_width_rock_cells`",
        ),
        (load_mission, "uv_cost = 0\n", "`mission.uv_cost`"),
        (
            load_mission,
            "cell_size_m = 0.001\n",
            "`mission.cell_size_m`",
        ),
        (
            load_mission,
            "[kernel]\nsigma_cells = 1.0\ncutoff_cells = 1e9\n",
            "`mission.kernel`",
        ),
        (
            load_sim,
            "[obstacles]\nlarge_rock_radius_m = [0.1, 0.2, 0.3]\n",
            "invalid length 3",
        ),
        (
            load_ros2,
            "image_timeout_s = 1e300\n",
            "ros2.image_timeout_s",
        ),
    ];
    for (load, text, message) in cases {
        let e = error_of(load, text);
        assert!(e.contains(message), "{text}: {e}");
    }
}

/// A file overrides the defaults key by key, in nested tables too: a key left out keeps the
/// value of the file's own defaults, not the nested type's.
#[test]
fn a_partial_file_keeps_every_default_it_leaves_out() {
    fn empty_is_default<C>()
    where
        C: serde::Serialize + serde::de::DeserializeOwned + Default + PartialEq + std::fmt::Debug,
    {
        assert_eq!(from_toml_over_defaults::<C>("").unwrap(), C::default());
    }
    empty_is_default::<MvpConfig>();
    empty_is_default::<MarsConfig>();
    empty_is_default::<MissionConfig>();
    empty_is_default::<SimConfig>();
    empty_is_default::<Ros2Config>();
    // Perception's circularity and colour thresholds are the lab's, not the nested type's.
    let perception = PerceptionConfig::default();
    assert_ne!(perception.feature_thresholds, FeatureThresholds::default());
    let config: PerceptionConfig =
        from_toml_over_defaults("[feature_thresholds]\nsize_m2 = [2e-4, 9e-4]\n").unwrap();
    assert_eq!(config.feature_thresholds.size_m2.low_max, 2e-4);
    assert_eq!(config.feature_thresholds.size_m2.medium_max, 9e-4);
    assert_eq!(
        config.feature_thresholds.circularity,
        perception.feature_thresholds.circularity
    );
    assert_eq!(
        config.feature_thresholds.colour,
        perception.feature_thresholds.colour
    );
    // The MVP study's planner looks two actions ahead; the nested type's own default is the
    // Mars study's (full rollouts, 40 iterations).
    let mvp = MvpConfig::default();
    assert_ne!(mvp.imcts, planning::ImctsConfig::default());
    let config: MvpConfig = from_toml_over_defaults("[imcts]\niterations = 50\n").unwrap();
    assert_eq!(config.imcts.iterations, 50);
    assert_eq!(config.imcts.horizon, mvp.imcts.horizon);
}
