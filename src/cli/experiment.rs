//! `continuum experiment mars` and `continuum experiment mvp`: the paper's simulation studies,
//! both run, written and printed by one pipeline over `studies::experiment`.

use std::io::Write as _;
use std::path::{Path, PathBuf};
use std::time::Instant;

use anyhow::{anyhow, bail, Context as _};
use clap::{Args, Subcommand};
use indicatif::{ProgressBar, ProgressStyle};
use knowledge::{mars_network, mvp_network, BayesNet, MAX_HYPER_PARAMETER};
use planning::MAX_THREADS;
use studies::experiment::{
    run_trials, Column, Metric, Report, Study as _, StudyPlan, StudyPolicy, Trial, TrialKey,
};
use studies::mars::{MarsConfig, MarsModel, MarsSetting, MarsStudy, PolicyKind, Sensor, WorldKind};
use studies::mvp::{mvp_map, MvpConfig, MvpPolicyKind, MvpPriors, MvpSetting, MvpStudy};

use super::values::{
    count, open_probability, seconds, MAX_BUDGET, MAX_JOBS, MAX_RUNS, MAX_SEARCH_ITERATIONS,
};
use super::{read_settings, write_settings, Failure, InputError as _, RuntimeError as _};
use crate::report::{
    box_plot_png, paths_png, stays, BoxGroup, PathPanel, PathsPicture, CLASS_COLOUR_NAMES,
};

#[derive(Debug, Subcommand)]
pub enum ExperimentCommand {
    /// The Mars exploration simulation study (paper Sec. VI-C, Tables I and II, Fig. 6).
    Mars(MarsArgs),
    /// The MVP study: learning P(water | terrain) online (paper Sec. VII, Tables IV to VII).
    Mvp(MvpArgs),
    /// The rover experiment in the simulated Mars Lab (paper Table III).
    Marslab(super::lab_experiment::MarsLabArgs),
    /// The MVP field-data experiment on (ground image, NSS count) pairs (paper Sec. VII-E).
    #[command(name = "mvp-data")]
    MvpData(super::field::MvpDataArgs),
    /// Write a labelled synthetic MVP-like field set (the MVP field data is not public).
    #[command(name = "mvp-synth")]
    MvpSynth(super::field::MvpSynthArgs),
    /// The planners' anytime curves: information gain against planning time per decision.
    Planners(super::anytime::PlannersArgs),
}

#[derive(Debug, Args)]
pub struct MvpArgs {
    /// Number of random Voronoi maps (at most 10000).
    #[arg(long, default_value_t = 50, allow_negative_numbers = true, value_parser = count::<1, MAX_RUNS>)]
    maps: usize,
    /// Sensing budgets, comma-separated.
    #[arg(long, default_value = "60,80,100,120,140", allow_hyphen_values = true)]
    budgets: String,
    /// Policies, comma-separated: greedy, random, lawnmower, mcts, imcts.
    #[arg(long, default_value = "greedy,random,lawnmower,mcts")]
    policies: String,
    /// MCTS iterations per decision (default 50: MCTS-50; at most 1000000).
    #[arg(long, allow_negative_numbers = true, value_parser = count::<0, MAX_SEARCH_ITERATIONS>)]
    iterations: Option<usize>,
    /// Seed of maps, noise and planners.
    #[arg(long, default_value_t = 1, allow_negative_numbers = true)]
    seed: u64,
    /// Worker threads, 1 to 1024 (default: all cores).
    #[arg(long, allow_negative_numbers = true, value_parser = count::<1, MAX_JOBS>)]
    jobs: Option<usize>,
    /// A TOML file of study settings (see `MvpConfig`); unknown keys are errors.
    #[arg(long)]
    config: Option<PathBuf>,
    /// Experiment 1: the prior belief in each cell's true terrain class, strictly between 0 and
    /// 1, e.g. 0.5.
    #[arg(long, allow_negative_numbers = true, value_parser = open_probability)]
    terrain_prior: Option<f64>,
    /// Experiment 2: scientists' Dirichlet prior on one terrain class, `TERRAIN=a1,a2,a3`.
    #[arg(long, value_name = "TERRAIN=a1,a2,a3", allow_hyphen_values = true)]
    dirichlet_prior: Option<String>,
    /// Output folder.
    #[arg(long, default_value = "out/experiment-mvp")]
    out: PathBuf,
}

#[derive(Debug, Args)]
pub struct MarsArgs {
    /// Number of random maps (at most 10000); every policy runs on every map from the same
    /// start pose.
    #[arg(long, default_value_t = 50, allow_negative_numbers = true, value_parser = count::<1, MAX_RUNS>)]
    maps: usize,
    /// Sensing budgets, comma-separated.
    #[arg(long, default_value = "50,75,100", allow_hyphen_values = true)]
    budgets: String,
    /// Policies, comma-separated: random, fixed, greedy, mcts, imcts.
    #[arg(long, default_value = "random,fixed,greedy,mcts")]
    policies: String,
    /// MCTS iterations per decision, at most 1000000 (overrides the configuration; 0 for none,
    /// with a time limit).
    #[arg(long, allow_negative_numbers = true, value_parser = count::<0, MAX_SEARCH_ITERATIONS>)]
    iterations: Option<usize>,
    /// MCTS wall-clock limit per decision in seconds, at most a day (overrides the
    /// configuration).
    #[arg(long, allow_negative_numbers = true, value_parser = seconds)]
    time_limit: Option<f64>,
    /// The world: `open` (the paper's) or `rooms` (ridges with one-cell doors; overrides the
    /// configuration's `world`).
    #[arg(long)]
    world: Option<String>,
    /// Seed of the maps, start poses, observation noise and planners.
    #[arg(long, default_value_t = 1, allow_negative_numbers = true)]
    seed: u64,
    /// Worker threads, 1 to 1024 (default: all cores).
    #[arg(long, allow_negative_numbers = true, value_parser = count::<1, MAX_JOBS>)]
    jobs: Option<usize>,
    /// Search trees per informed-MCTS decision, one per thread, 1 to 256 (overrides
    /// `imcts.threads`; each tree searches a share of the first actions: decision 0008). The
    /// trees of a decision share the cores with the missions `--jobs` runs side by side.
    #[arg(long, allow_negative_numbers = true, value_parser = count::<1, MAX_THREADS>)]
    threads: Option<usize>,
    /// A TOML file of study settings (see `MarsConfig`); unknown keys are errors.
    #[arg(long)]
    config: Option<PathBuf>,
    /// A BIF knowledge network to use instead of the shipped Mars network.
    #[arg(long)]
    network: Option<PathBuf>,
    /// Output folder.
    #[arg(long, default_value = "out/experiment-mars")]
    out: PathBuf,
}

pub fn run(cmd: ExperimentCommand) -> Result<(), Failure> {
    match cmd {
        ExperimentCommand::Mars(args) => mars(&args),
        ExperimentCommand::Mvp(args) => mvp(&args),
        ExperimentCommand::Marslab(args) => super::lab_experiment::marslab(&args),
        ExperimentCommand::MvpData(args) => super::field::mvp_data(&args),
        ExperimentCommand::MvpSynth(args) => super::field::synth(&args),
        ExperimentCommand::Planners(args) => super::anytime::planners(&args),
    }
}

/// A progress bar over `total` trials.
pub(super) fn trial_bar(total: u64) -> ProgressBar {
    let bar = ProgressBar::new(total);
    bar.set_style(
        ProgressStyle::with_template("{elapsed_precise} [{bar:40}] {pos}/{len} trials, eta {eta}")
            .unwrap_or_else(|_| ProgressStyle::default_bar()),
    );
    bar
}

/// Runs a study's plan on `jobs` threads (all cores by default), writes `trials.csv`,
/// `summary.md`, `info_gain.png` and `recognition.png` into `out`, and prints the summary.
fn run_experiment<S>(
    study: &S,
    plan: &StudyPlan<S::Policy>,
    jobs: Option<usize>,
    out: &Path,
) -> Result<(), Failure>
where
    S: Report,
    S::Error: std::error::Error + Send + Sync + 'static,
{
    std::fs::create_dir_all(out)
        .with_context(|| format!("creating {}", out.display()))
        .runtime()?;
    let bar = trial_bar(plan.trials() as u64);
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(jobs.unwrap_or(0))
        .build()
        .runtime()?;
    let started = Instant::now();
    let trials = pool
        .install(|| run_trials(study, plan, &|| bar.inc(1)))
        .runtime()?;
    bar.finish_and_clear();
    let wall_s = started.elapsed().as_secs_f64();
    let md = study.summary_markdown(plan, &trials);
    write_outputs(out, S::COLUMNS, S::NAME, plan, &trials, &md)?;
    writeln!(
        std::io::stdout().lock(),
        "{} trials in {wall_s:.1} s; results in {}",
        trials.len(),
        out.display()
    )
    .runtime()?;
    Ok(())
}

/// Writes `trials.csv`, `summary.md`, `info_gain.png` and `recognition.png` into `out` (plots
/// titled by `study`), and prints the summary.
pub(super) fn write_outputs<P: StudyPolicy, D>(
    out: &Path,
    columns: &[Column<D>],
    study: &str,
    plan: &StudyPlan<P>,
    trials: &[Trial<P, D>],
    md: &str,
) -> Result<(), Failure> {
    write_trials(&out.join("trials.csv"), columns, trials).runtime()?;
    let md_path = out.join("summary.md");
    std::fs::write(&md_path, md)
        .with_context(|| format!("writing {}", md_path.display()))
        .runtime()?;
    study_plots(out, study, &plan.budgets, &plan.policies, trials).runtime()?;
    writeln!(std::io::stdout().lock(), "{md}").runtime()?;
    Ok(())
}

/// Writes `trials.csv`: a header of the columns, then one row per trial.
fn write_trials<P: StudyPolicy, D>(
    path: &Path,
    columns: &[Column<D>],
    trials: &[Trial<P, D>],
) -> anyhow::Result<()> {
    let mut w =
        csv::Writer::from_path(path).with_context(|| format!("writing {}", path.display()))?;
    w.write_record(columns.iter().map(Column::header))?;
    for t in trials {
        w.write_record(columns.iter().map(|c| c.value(t)))?;
    }
    w.flush()
        .with_context(|| format!("writing {}", path.display()))?;
    Ok(())
}

/// Writes `info_gain.png` and `recognition.png`: one group per budget, one box per policy.
fn study_plots<P: StudyPolicy, D>(
    out: &Path,
    study: &str,
    budgets: &[u32],
    policies: &[P],
    trials: &[Trial<P, D>],
) -> anyhow::Result<()> {
    for (file, title, y_label, metric) in [
        (
            "info_gain.png",
            "information gain",
            "information gain (nats)",
            Metric::InfoGain,
        ),
        (
            "recognition.png",
            "recognition score",
            "mean belief in the true class",
            Metric::Recognition,
        ),
    ] {
        let groups: Vec<BoxGroup> = budgets
            .iter()
            .map(|&b| BoxGroup {
                label: format!("budget {b}"),
                series: policies
                    .iter()
                    .map(|&p| {
                        let values = trials
                            .iter()
                            .filter(|t| t.budget == b && t.policy == p)
                            .map(|t| metric.of(t))
                            .collect();
                        (p.name().to_string(), values)
                    })
                    .collect(),
            })
            .collect();
        box_plot_png(
            &out.join(file),
            &format!("{study}: {title}"),
            "sensing budget",
            y_label,
            &groups,
        )?;
    }
    Ok(())
}

fn parse_budgets(text: &str) -> anyhow::Result<Vec<u32>> {
    let budgets = text
        .split(',')
        .map(str::trim)
        .filter(|s| !s.is_empty())
        .map(|s| {
            let v: i64 = s
                .parse()
                .map_err(|_| anyhow!("--budgets: `{s}` is not a whole number"))?;
            if v <= 0 || v > i64::from(MAX_BUDGET) {
                bail!("--budgets: {v} is not a positive budget of at most {MAX_BUDGET}");
            }
            Ok(v as u32)
        })
        .collect::<anyhow::Result<Vec<u32>>>()?;
    if budgets.is_empty() {
        bail!("--budgets: give at least one budget");
    }
    Ok(budgets)
}

/// Parses a comma-separated list of policy names, each once, in the order given.
pub(super) fn parse_policies<P: StudyPolicy>(text: &str) -> anyhow::Result<Vec<P>> {
    let mut policies = Vec::new();
    for name in text.split(',').map(str::trim).filter(|s| !s.is_empty()) {
        let p = P::ALL
            .iter()
            .copied()
            .find(|p| p.name() == name)
            .ok_or_else(|| {
                let known: Vec<&str> = P::ALL.iter().map(|p| p.name()).collect();
                anyhow!(
                    "--policies: unknown policy `{name}` (known: {})",
                    known.join(", ")
                )
            })?;
        if !policies.contains(&p) {
            policies.push(p);
        }
    }
    if policies.is_empty() {
        bail!("--policies: give at least one policy");
    }
    Ok(policies)
}

/// A study's configuration: read from its file over the defaults (a key left out keeps its default
/// value; unknown keys and bad values name the file), or the defaults without one.
fn load_config<C, E>(path: Option<&Path>, validate: fn(&C) -> Result<(), E>) -> anyhow::Result<C>
where
    C: serde::de::DeserializeOwned + serde::Serialize + Default,
    E: std::error::Error + Send + Sync + 'static,
{
    let Some(path) = path else {
        return Ok(C::default());
    };
    let config: C = read_settings(path)?;
    validate(&config).with_context(|| format!("configuration {}", path.display()))?;
    Ok(config)
}

fn mars(args: &MarsArgs) -> Result<(), Failure> {
    let budgets = parse_budgets(&args.budgets).input()?;
    let policies = parse_policies::<PolicyKind>(&args.policies).input()?;
    let mut config = load_config(args.config.as_deref(), MarsConfig::validate).input()?;
    if let Some(n) = args.iterations {
        config.mcts.iterations = n;
    }
    if let Some(t) = args.time_limit {
        config.mcts.time_limit_s = Some(t);
    }
    if let Some(t) = args.threads {
        config.imcts.threads = t;
    }
    if let Some(name) = &args.world {
        config.world = WorldKind::parse(name.trim())
            .ok_or_else(|| anyhow!("--world: unknown world `{name}` (known: open, rooms)"))
            .input()?;
    }
    config.validate().input()?;
    let net = match &args.network {
        Some(path) => BayesNet::from_bif_file(path).input()?,
        None => mars_network().runtime()?,
    };
    let model = MarsModel::new(&net)
        .with_context(|| format!("knowledge network `{}`", net.name()))
        .input()?;
    let setting = MarsSetting::new(config, model).input()?;
    let plan = StudyPlan {
        maps: args.maps,
        budgets,
        policies,
        seed: args.seed,
    };
    write_settings(&args.out, &setting.config).runtime()?;
    let study = MarsStudy::new(&setting);
    run_experiment(&study, &plan, args.jobs, &args.out)?;
    mars_paths(&study, &setting, &net, &plan, &args.out).runtime()
}

/// Parses `TERRAIN=a1,a2,a3`, the terrain given by name or index.
fn parse_dirichlet_prior(text: &str, net: &BayesNet) -> anyhow::Result<(usize, [f64; 3])> {
    let (terrain, values) = text
        .split_once('=')
        .ok_or_else(|| anyhow!("--dirichlet-prior `{text}`: expected TERRAIN=a1,a2,a3"))?;
    let t = net
        .var("T")
        .ok_or_else(|| anyhow!("the network has no variable `T`"))?;
    let states = &net.variable(t).states;
    let row = states
        .iter()
        .position(|s| s == terrain.trim())
        .or_else(|| {
            terrain
                .trim()
                .parse::<usize>()
                .ok()
                .filter(|i| *i < states.len())
        })
        .ok_or_else(|| {
            anyhow!(
                "--dirichlet-prior: unknown terrain `{}` (known: {})",
                terrain.trim(),
                states.join(", ")
            )
        })?;
    let alpha: Vec<f64> = values
        .split(',')
        .map(|v| {
            v.trim()
                .parse::<f64>()
                .map_err(|_| anyhow!("--dirichlet-prior: `{}` is not a number", v.trim()))
        })
        .collect::<anyhow::Result<_>>()?;
    let alpha: [f64; 3] = alpha.as_slice().try_into().map_err(|_| {
        anyhow!(
            "--dirichlet-prior: {} values given, the water variable has 3 states",
            alpha.len()
        )
    })?;
    if let Some(bad) = alpha
        .iter()
        .find(|a| !(a.is_finite() && **a > 0.0 && **a <= MAX_HYPER_PARAMETER))
    {
        bail!("--dirichlet-prior: hyper-parameter {bad} must be positive and at most {MAX_HYPER_PARAMETER:e}");
    }
    Ok((row, alpha))
}

fn mvp(args: &MvpArgs) -> Result<(), Failure> {
    let budgets = parse_budgets(&args.budgets).input()?;
    let policies = parse_policies::<MvpPolicyKind>(&args.policies).input()?;
    let mut config = load_config(args.config.as_deref(), MvpConfig::validate).input()?;
    if let Some(n) = args.iterations {
        config.mcts.iterations = n;
    }
    let net = mvp_network().runtime()?;
    let dirichlet = args
        .dirichlet_prior
        .as_deref()
        .map(|t| parse_dirichlet_prior(t, &net))
        .transpose()
        .input()?;
    let setting = MvpSetting::new(config, net).input()?;
    let priors = MvpPriors {
        terrain: args.terrain_prior,
        dirichlet,
    };
    let plan = StudyPlan {
        maps: args.maps,
        budgets,
        policies,
        seed: args.seed,
    };
    let study = MvpStudy::new(&setting, priors);
    // Refused before any work, with exit code 2.
    study.check(&plan).input()?;
    write_settings(&args.out, &setting.config).runtime()?;
    run_experiment(&study, &plan, args.jobs, &args.out)?;
    mvp_paths(&study, &setting, &plan, &args.out).runtime()
}

/// The trials of map 0 at `budget`, one per planner of the plan, as the study ran them.
fn map_zero_trials<P: Copy>(
    plan: &StudyPlan<P>,
    budget: u32,
) -> impl Iterator<Item = TrialKey<P>> + '_ {
    plan.policies
        .iter()
        .enumerate()
        .map(move |(slot, &policy)| TrialKey {
            map: 0,
            budget,
            policy,
            slot,
            seed: plan.seed,
        })
}

/// Writes `OUT/paths.png` and says where.
fn write_paths(out: &Path, budget: u32, picture: &PathsPicture) -> anyhow::Result<()> {
    let file = out.join("paths.png");
    paths_png(&file, picture)?;
    writeln!(
        std::io::stdout().lock(),
        "paths of map 0 at budget {budget}: {}",
        file.display()
    )?;
    Ok(())
}

/// `name (sand), name (grey), name (blue)`: the first three states of the network's variable
/// `var` with the colours of `paths.png`.
fn class_legend(net: &BayesNet, var: &str) -> anyhow::Result<String> {
    let v = net
        .var(var)
        .with_context(|| format!("the network `{}` has no variable `{var}`", net.name()))?;
    Ok(net
        .variable(v)
        .states
        .iter()
        .zip(CLASS_COLOUR_NAMES)
        .map(|(n, c)| format!("{n} ({c})"))
        .collect::<Vec<_>>()
        .join(", "))
}

/// Replays map 0 at the largest budget for every planner of the plan and writes `paths.png`.
fn mars_paths(
    study: &MarsStudy<'_>,
    setting: &MarsSetting,
    net: &BayesNet,
    plan: &StudyPlan<PolicyKind>,
    out: &Path,
) -> anyhow::Result<()> {
    let Some(&budget) = plan.budgets.iter().max() else {
        return Ok(());
    };
    let map = match study.map(plan.seed, 0) {
        Ok(map) => map,
        Err(never) => match never {},
    };
    let (w, h) = (map.world.grid(), map.world.rows());
    let cell = |p: &studies::mars::GridPose| p.y as usize * w + p.x as usize;
    let mut panels = Vec::new();
    for key in map_zero_trials(plan, budget) {
        let policy = key.policy;
        let mission = study.mission(&map, &key);
        let readings = mission
            .path
            .iter()
            .filter(|(_, a)| a.is_some_and(|a| a.sensor == Sensor::Uv))
            .filter_map(|(p, _)| setting.uv_cell(*p))
            .collect();
        panels.push(PathPanel {
            caption: format!(
                "{}: {:.1} nats, {} images, {} UV",
                StudyPolicy::title(policy),
                mission.info_gain,
                mission.camera_actions,
                mission.uv_actions
            ),
            path: mission.path.iter().map(|(p, _)| cell(p)).collect(),
            readings,
            seen: (0..w * h).map(|c| mission.belief.camera_saw(c)).collect(),
        });
    }
    let blocked = map.walls.as_ref().map_or_else(Vec::new, |walls| {
        (0..w * h)
            .map(|c| !walls.free((c % w) as i32, (c / w) as i32))
            .collect()
    });
    let picture = PathsPicture {
        width: w,
        height: h,
        classes: map.world.location_types().to_vec(),
        blocked,
        title: format!(
            "Mars study ({} world), map 0 of seed {}, budget {budget}: each planner's path",
            setting.config.world.name(),
            plan.seed
        ),
        legend: format!(
            "true location type: {}, faded where the camera saw nothing; dark: ridges; black: \
             path from the start (black dot) to the end (white dot); red: UV readings, larger \
             where a cell was read again",
            class_legend(net, "L")?
        ),
        panels,
    };
    write_paths(out, budget, &picture)
}

/// Replays map 0 at the largest budget for every planner of the plan and writes `paths.png`.
fn mvp_paths(
    study: &MvpStudy<'_>,
    setting: &MvpSetting,
    plan: &StudyPlan<MvpPolicyKind>,
    out: &Path,
) -> anyhow::Result<()> {
    let Some(&budget) = plan.budgets.iter().max() else {
        return Ok(());
    };
    let world = mvp_map(setting, plan.seed, 0);
    let mut panels = Vec::new();
    for key in map_zero_trials(plan, budget) {
        let policy = key.policy;
        let mission = study.mission(&world, &key)?;
        panels.push(PathPanel {
            caption: format!(
                "{}: {:.1} nats, {} readings, {} moves",
                StudyPolicy::title(policy),
                mission.info_gain,
                mission.nss_readings,
                mission.moves
            ),
            readings: stays(&mission.path),
            path: mission.path,
            seen: Vec::new(),
        });
    }
    let g = setting.config.grid_cells;
    let picture = PathsPicture {
        width: g,
        height: g,
        classes: world.terrain().to_vec(),
        blocked: Vec::new(),
        title: format!(
            "MVP study, map 0 of seed {}, budget {budget}: each planner's path and spectrometer readings",
            plan.seed
        ),
        legend: format!(
            "true terrain: {}; black: path from the start (black dot) to the goal (white dot); \
             red: spectrometer readings, larger where a cell was read again",
            class_legend(&setting.net, "T")?
        ),
        panels,
    };
    write_paths(out, budget, &picture)
}
