//! `continuum experiment mars`: the paper's Mars simulation study.

use std::io::Write as _;
use std::path::{Path, PathBuf};
use std::time::Instant;

use anyhow::{anyhow, bail, Context as _};
use clap::{Args, Subcommand};
use indicatif::{ProgressBar, ProgressStyle};
use knowledge::{mars_network, mvp_network, BayesNet, MAX_HYPER_PARAMETER};
use studies::mars::{
    run_study, summarize, summary_markdown, MarsConfig, MarsModel, MarsSetting, PolicyKind,
    StudyPlan, TrialRecord, WorldKind,
};
use studies::mvp::{
    check_mvp_plan, mvp_summary_markdown, run_mvp_study, MvpConfig, MvpPolicyKind, MvpSetting,
    MvpStudyPlan, MvpTrial,
};

use super::values::{
    count, open_probability, seconds, MAX_BUDGET, MAX_JOBS, MAX_RUNS, MAX_SEARCH_ITERATIONS,
};
use super::{Failure, InputError as _, RuntimeError as _};
use crate::report::{box_plot_png, BoxGroup};

#[derive(Debug, Subcommand)]
pub enum ExperimentCommand {
    /// The Mars exploration simulation study (paper Sec. VI-C, Tables I and II, Fig. 6).
    Mars(MarsArgs),
    /// The MVP study: learning P(water | terrain) online (paper Sec. VII, Tables IV to VII).
    Mvp(MvpArgs),
    /// The rover experiment in the simulated Mars Lab (paper Table III).
    Marslab(super::mission::MarsLabArgs),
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
        ExperimentCommand::Marslab(args) => super::mission::marslab(&args),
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

/// What the plots need of a trial record of any study.
pub(super) trait Trial {
    fn budget(&self) -> u32;
    fn policy_name(&self) -> &'static str;
    fn info_gain(&self) -> f64;
    fn recognition(&self) -> f64;
}

impl Trial for TrialRecord {
    fn budget(&self) -> u32 {
        self.budget
    }
    fn policy_name(&self) -> &'static str {
        self.policy.name()
    }
    fn info_gain(&self) -> f64 {
        self.info_gain
    }
    fn recognition(&self) -> f64 {
        self.recognition
    }
}

impl Trial for MvpTrial {
    fn budget(&self) -> u32 {
        self.budget
    }
    fn policy_name(&self) -> &'static str {
        self.policy.name()
    }
    fn info_gain(&self) -> f64 {
        self.info_gain
    }
    fn recognition(&self) -> f64 {
        self.recognition
    }
}

/// Writes `info_gain.png` and `recognition.png`: one group per budget, one box per policy.
pub(super) fn study_plots<R: Trial>(
    out: &Path,
    study: &str,
    budgets: &[u32],
    policies: &[&'static str],
    records: &[R],
) -> anyhow::Result<()> {
    for (file, title, y_label, value_of) in [
        (
            "info_gain.png",
            "information gain",
            "information gain (nats)",
            R::info_gain as fn(&R) -> f64,
        ),
        (
            "recognition.png",
            "recognition score",
            "mean belief in the true class",
            R::recognition,
        ),
    ] {
        let groups: Vec<BoxGroup> = budgets
            .iter()
            .map(|&b| BoxGroup {
                label: format!("budget {b}"),
                series: policies
                    .iter()
                    .map(|&p| {
                        let values = records
                            .iter()
                            .filter(|r| r.budget() == b && r.policy_name() == p)
                            .map(value_of)
                            .collect();
                        (p.to_string(), values)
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

fn parse_policies(text: &str) -> anyhow::Result<Vec<PolicyKind>> {
    let mut policies = Vec::new();
    for name in text.split(',').map(str::trim).filter(|s| !s.is_empty()) {
        let p = PolicyKind::parse(name).ok_or_else(|| {
            anyhow!(
                "--policies: unknown policy `{name}` (known: random, fixed, greedy, mcts, imcts)"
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

/// Reads a study configuration file; unknown keys and bad values name the file.
pub fn load_config(path: &Path) -> anyhow::Result<MarsConfig> {
    let text = std::fs::read_to_string(path)
        .with_context(|| format!("reading configuration {}", path.display()))?;
    let config: MarsConfig =
        toml::from_str(&text).with_context(|| format!("configuration {}", path.display()))?;
    config
        .validate()
        .with_context(|| format!("configuration {}", path.display()))?;
    Ok(config)
}

fn mars(args: &MarsArgs) -> Result<(), Failure> {
    let budgets = parse_budgets(&args.budgets).input()?;
    let policies = parse_policies(&args.policies).input()?;
    let mut config = match &args.config {
        Some(path) => load_config(path).input()?,
        None => MarsConfig::default(),
    };
    if let Some(n) = args.iterations {
        config.mcts.iterations = n;
    }
    if let Some(t) = args.time_limit {
        config.mcts.time_limit_s = Some(t);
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
    let iterations = config.mcts.iterations;
    let setting = MarsSetting::new(config, model).input()?;
    let plan = StudyPlan {
        maps: args.maps,
        budgets,
        policies,
        seed: args.seed,
    };
    std::fs::create_dir_all(&args.out)
        .with_context(|| format!("creating {}", args.out.display()))
        .runtime()?;

    let bar = trial_bar((plan.maps * plan.budgets.len() * plan.policies.len()) as u64);
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(args.jobs.unwrap_or(0))
        .build()
        .runtime()?;
    let started = Instant::now();
    let records = pool.install(|| run_study(&setting, &plan, &|| bar.inc(1)));
    bar.finish_and_clear();
    let wall_s = started.elapsed().as_secs_f64();

    write_trials(&args.out.join("trials.csv"), &records).runtime()?;
    let summaries = summarize(&records, &plan);
    let world = (
        setting.config.grid_cells,
        setting.config.rows(),
        setting.config.world.name(),
    );
    let md = summary_markdown(&summaries, &plan, iterations, world);
    std::fs::write(args.out.join("summary.md"), &md)
        .with_context(|| format!("writing {}", args.out.join("summary.md").display()))
        .runtime()?;
    let names: Vec<&'static str> = plan.policies.iter().map(|p| p.name()).collect();
    study_plots(&args.out, "Mars study", &plan.budgets, &names, &records).runtime()?;
    let mut out = std::io::stdout().lock();
    writeln!(out, "{md}").runtime()?;
    writeln!(
        out,
        "{} trials in {wall_s:.1} s; results in {}",
        records.len(),
        args.out.display()
    )
    .runtime()?;
    Ok(())
}

fn write_trials(path: &Path, records: &[TrialRecord]) -> anyhow::Result<()> {
    let mut w =
        csv::Writer::from_path(path).with_context(|| format!("writing {}", path.display()))?;
    w.write_record([
        "map",
        "budget",
        "policy",
        "start_x",
        "start_y",
        "start_heading",
        "info_gain_nats",
        "recognition",
        "camera_actions",
        "uv_actions",
        "spent",
        "planning_time_s",
    ])?;
    for r in records {
        w.write_record([
            r.map.to_string(),
            r.budget.to_string(),
            r.policy.name().to_string(),
            r.start.x.to_string(),
            r.start.y.to_string(),
            r.start.heading.to_string(),
            format!("{:.6}", r.info_gain),
            format!("{:.6}", r.recognition),
            r.camera_actions.to_string(),
            r.uv_actions.to_string(),
            r.spent.to_string(),
            format!("{:.6}", r.planning_time_s),
        ])?;
    }
    w.flush()
        .with_context(|| format!("writing {}", path.display()))?;
    Ok(())
}

pub(super) fn parse_mvp_policies(text: &str) -> anyhow::Result<Vec<MvpPolicyKind>> {
    let mut policies = Vec::new();
    for name in text.split(',').map(str::trim).filter(|s| !s.is_empty()) {
        let p = MvpPolicyKind::parse(name).ok_or_else(|| {
            anyhow!("--policies: unknown policy `{name}` (known: greedy, random, lawnmower, mcts, imcts)")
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

/// Reads an MVP configuration file.
fn load_mvp_config(path: &Path) -> anyhow::Result<MvpConfig> {
    let text = std::fs::read_to_string(path)
        .with_context(|| format!("reading configuration {}", path.display()))?;
    let config: MvpConfig =
        toml::from_str(&text).with_context(|| format!("configuration {}", path.display()))?;
    config
        .validate()
        .with_context(|| format!("configuration {}", path.display()))?;
    Ok(config)
}

fn mvp(args: &MvpArgs) -> Result<(), Failure> {
    let budgets = parse_budgets(&args.budgets).input()?;
    let policies = parse_mvp_policies(&args.policies).input()?;
    let mut config = match &args.config {
        Some(path) => load_mvp_config(path).input()?,
        None => MvpConfig::default(),
    };
    if let Some(n) = args.iterations {
        config.mcts.iterations = n;
    }
    let iterations = config.mcts.iterations;
    let net = mvp_network().runtime()?;
    let dirichlet_prior = args
        .dirichlet_prior
        .as_deref()
        .map(|t| parse_dirichlet_prior(t, &net))
        .transpose()
        .input()?;
    let setting = MvpSetting::new(config, net).input()?;
    let plan = MvpStudyPlan {
        maps: args.maps,
        budgets,
        policies,
        seed: args.seed,
        terrain_prior: args.terrain_prior,
        dirichlet_prior,
    };
    check_mvp_plan(&setting, &plan).input()?;
    std::fs::create_dir_all(&args.out)
        .with_context(|| format!("creating {}", args.out.display()))
        .runtime()?;
    let bar = trial_bar((plan.maps * plan.budgets.len() * plan.policies.len()) as u64);
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(args.jobs.unwrap_or(0))
        .build()
        .runtime()?;
    let started = Instant::now();
    let records = pool
        .install(|| run_mvp_study(&setting, &plan, &|| bar.inc(1)))
        .runtime()?;
    bar.finish_and_clear();
    let wall_s = started.elapsed().as_secs_f64();
    write_mvp_trials(&args.out.join("trials.csv"), &records).runtime()?;
    let md = mvp_summary_markdown(&records, &plan, iterations);
    std::fs::write(args.out.join("summary.md"), &md)
        .with_context(|| format!("writing {}", args.out.join("summary.md").display()))
        .runtime()?;
    let names: Vec<&'static str> = plan.policies.iter().map(|p| p.name()).collect();
    study_plots(&args.out, "MVP study", &plan.budgets, &names, &records).runtime()?;
    let mut out = std::io::stdout().lock();
    writeln!(out, "{md}").runtime()?;
    writeln!(
        out,
        "{} trials in {wall_s:.1} s; results in {}",
        records.len(),
        args.out.display()
    )
    .runtime()?;
    Ok(())
}

fn write_mvp_trials(path: &Path, records: &[MvpTrial]) -> anyhow::Result<()> {
    let mut w =
        csv::Writer::from_path(path).with_context(|| format!("writing {}", path.display()))?;
    w.write_record([
        "map",
        "budget",
        "policy",
        "info_gain_nats",
        "recognition",
        "moves",
        "nss_readings",
        "spent",
        "at_goal",
        "planning_time_s",
    ])?;
    for r in records {
        w.write_record([
            r.map.to_string(),
            r.budget.to_string(),
            r.policy.name().to_string(),
            format!("{:.6}", r.info_gain),
            format!("{:.6}", r.recognition),
            r.moves.to_string(),
            r.nss_readings.to_string(),
            r.spent.to_string(),
            r.at_goal.to_string(),
            format!("{:.6}", r.planning_time_s),
        ])?;
    }
    w.flush()
        .with_context(|| format!("writing {}", path.display()))?;
    Ok(())
}
