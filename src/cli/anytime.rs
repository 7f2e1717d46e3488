//! `continuum experiment planners`: the anytime curve. For each compute limit per decision, the
//! mean information gain of informed MCTS and the paper's MCTS (both stopped by the time limit
//! alone) and of Greedy (whose compute is its sample count) on the Mars and MVP studies, so a
//! user can pick the compute their rover can afford.
//!
//! Time limits make the searches depend on the machine: the figures are the machine's, and the
//! measured milliseconds per decision (not the limit) are what the table and plot show.

use std::io::Write as _;
use std::path::PathBuf;
use std::time::Instant;

use anyhow::{anyhow, Context as _};
use clap::Args;
use knowledge::{mars_network, mvp_network};
use planning::{ImctsConfig, MctsConfig};
use studies::experiment::{StudyPlan, Trial};
use studies::mars::{run_study, MarsConfig, MarsModel, MarsSetting, MarsTrial, PolicyKind};
use studies::mvp::{run_mvp_study, MvpConfig, MvpPolicyKind, MvpPriors, MvpSetting, MvpTrial};
use studies::stats::summary;

use super::experiment::trial_bar;
use super::values::{budget, count, MAX_JOBS, MAX_RUNS};
use super::{Failure, InputError as _, RuntimeError as _};
use crate::report::{log_x_lines_png, Panel, Series};

#[derive(Debug, Args)]
pub struct PlannersArgs {
    /// Maps per study, at most 10000 (the same maps for every planner and limit).
    #[arg(long, default_value_t = 20, allow_negative_numbers = true, value_parser = count::<1, MAX_RUNS>)]
    maps: usize,
    /// Compute limits per decision, milliseconds, comma-separated.
    #[arg(long, default_value = "1,3,10,30")]
    ms: String,
    /// Greedy's sample counts per action, comma-separated (its compute).
    #[arg(long, default_value = "5,20,100")]
    greedy_samples: String,
    /// Budget of the Mars missions (at most 100000).
    #[arg(long, default_value_t = 100, allow_negative_numbers = true, value_parser = budget)]
    mars_budget: u32,
    /// Budget of the MVP missions (at most 100000).
    #[arg(long, default_value_t = 140, allow_negative_numbers = true, value_parser = budget)]
    mvp_budget: u32,
    /// Seed of maps, noise and planners.
    #[arg(long, default_value_t = 1, allow_negative_numbers = true)]
    seed: u64,
    /// Worker threads, 1 to 1024 (default: all cores; each decision still runs on one).
    #[arg(long, allow_negative_numbers = true, value_parser = count::<1, MAX_JOBS>)]
    jobs: Option<usize>,
    /// Output folder.
    #[arg(long, default_value = "out/experiment-planners")]
    out: PathBuf,
}

/// One point of the curve.
struct Point {
    study: &'static str,
    planner: &'static str,
    /// The limit asked for (ms) or Greedy's sample count.
    setting: f64,
    /// Measured planning milliseconds per decision.
    ms: f64,
    gain: f64,
    sd: f64,
}

fn parse_list(flag: &str, text: &str) -> anyhow::Result<Vec<f64>> {
    let mut out = Vec::new();
    for item in text.split(',').map(str::trim).filter(|s| !s.is_empty()) {
        let v: f64 = item
            .parse()
            .map_err(|_| anyhow!("{flag}: `{item}` is not a number"))?;
        if !(v.is_finite() && v > 0.0 && v <= 60_000.0) {
            return Err(anyhow!(
                "{flag}: `{item}` must be positive and at most 60000"
            ));
        }
        out.push(v);
    }
    if out.is_empty() {
        return Err(anyhow!("{flag}: give at least one value"));
    }
    Ok(out)
}

/// Stops both searches at the time limit alone.
fn stop_at_time_limit(mcts: &mut MctsConfig, imcts: &mut ImctsConfig, limit_s: Option<f64>) {
    mcts.iterations = 0;
    mcts.time_limit_s = limit_s;
    imcts.iterations = 0;
    imcts.time_limit_s = limit_s;
}

/// The point of one planner and compute setting: mean gain and measured time per decision.
fn point<P, D>(
    study: &'static str,
    planner: &'static str,
    setting: f64,
    trials: &[Trial<P, D>],
    decisions: impl Fn(&Trial<P, D>) -> u32,
) -> Point {
    let decisions: u32 = trials.iter().map(decisions).sum();
    let time: f64 = trials.iter().map(|t| t.outcome.planning_time_s).sum();
    let gains: Vec<f64> = trials.iter().map(|t| t.outcome.info_gain).collect();
    let s = summary(&gains);
    Point {
        study,
        planner,
        setting,
        ms: 1000.0 * time / f64::from(decisions.max(1)),
        gain: s.mean,
        sd: s.sd,
    }
}

pub fn planners(args: &PlannersArgs) -> Result<(), Failure> {
    let limits = parse_list("--ms", &args.ms).input()?;
    let samples = parse_list("--greedy-samples", &args.greedy_samples).input()?;
    if samples.iter().any(|s| s.fract() != 0.0 || *s > 10_000.0) {
        return Err(anyhow!("--greedy-samples: whole numbers of at most 10000")).input();
    }
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(args.jobs.unwrap_or(0))
        .build()
        .runtime()?;
    std::fs::create_dir_all(&args.out)
        .with_context(|| format!("creating {}", args.out.display()))
        .runtime()?;
    let runs = (limits.len() * 2 + samples.len()) * 2;
    let bar = trial_bar((runs * args.maps) as u64);
    let started = Instant::now();
    let mut points = Vec::new();

    let mars_model = MarsModel::new(&mars_network().runtime()?).runtime()?;
    let mvp_net = mvp_network().runtime()?;
    // (planner name, config edit) for every run of one study.
    let mut mars_runs: Vec<(&'static str, f64, MarsConfig, PolicyKind)> = Vec::new();
    let mut mvp_runs: Vec<(&'static str, f64, MvpConfig, MvpPolicyKind)> = Vec::new();
    for &ms in &limits {
        let s = Some(ms / 1000.0);
        let mut c = MarsConfig::default();
        stop_at_time_limit(&mut c.mcts, &mut c.imcts, s);
        mars_runs.push(("imcts", ms, c.clone(), PolicyKind::Imcts));
        mars_runs.push(("mcts", ms, c, PolicyKind::Mcts));
        let mut c = MvpConfig::default();
        stop_at_time_limit(&mut c.mcts, &mut c.imcts, s);
        mvp_runs.push(("imcts", ms, c.clone(), MvpPolicyKind::Imcts));
        mvp_runs.push(("mcts", ms, c, MvpPolicyKind::Mcts));
    }
    for &n in &samples {
        let mars = MarsConfig {
            greedy_samples: n as usize,
            ..MarsConfig::default()
        };
        mars_runs.push(("greedy", n, mars, PolicyKind::Greedy));
        let mvp = MvpConfig {
            greedy_samples: n as usize,
            ..MvpConfig::default()
        };
        mvp_runs.push(("greedy", n, mvp, MvpPolicyKind::Greedy));
    }
    for (planner, setting_value, config, kind) in mars_runs {
        let setting = MarsSetting::new(config, mars_model.clone()).input()?;
        let plan = StudyPlan {
            maps: args.maps,
            budgets: vec![args.mars_budget],
            policies: vec![kind],
            seed: args.seed,
        };
        let trials = pool.install(|| run_study(&setting, &plan, &|| bar.inc(1)));
        let decisions =
            |t: &MarsTrial| t.outcome.detail.camera_actions + t.outcome.detail.uv_actions;
        points.push(point("mars", planner, setting_value, &trials, decisions));
    }
    for (planner, setting_value, config, kind) in mvp_runs {
        let setting = MvpSetting::new(config, mvp_net.clone()).input()?;
        let plan = StudyPlan {
            maps: args.maps,
            budgets: vec![args.mvp_budget],
            policies: vec![kind],
            seed: args.seed,
        };
        let priors = MvpPriors::default();
        let trials = pool
            .install(|| run_mvp_study(&setting, priors, &plan, &|| bar.inc(1)))
            .input()?;
        let decisions = |t: &MvpTrial| t.outcome.detail.moves + t.outcome.detail.nss_readings;
        points.push(point("mvp", planner, setting_value, &trials, decisions));
    }
    bar.finish_and_clear();

    let mut csv_text = String::from(
        "study,planner,limit_ms_or_samples,ms_per_decision,info_gain_mean,info_gain_sd\n",
    );
    let mut md = format!(
        "# Anytime curves: information gain against planning time per decision\n\n\
         {} maps per study, Mars budget {}, MVP budget {}, seed {}. imcts and mcts stop at the \
         time limit alone; Greedy's compute is its sample count. ms: measured planning time per \
         decision on this machine.\n\n\
         | study | planner | limit (ms) or samples | ms per decision | information gain mean (sd) |\n\
         |---|---|---|---|---|\n",
        args.maps, args.mars_budget, args.mvp_budget, args.seed
    );
    for p in &points {
        csv_text.push_str(&format!(
            "{},{},{},{:.4},{:.4},{:.4}\n",
            p.study, p.planner, p.setting, p.ms, p.gain, p.sd
        ));
        md.push_str(&format!(
            "| {} | {} | {} | {:.3} | {:.2} ({:.2}) |\n",
            p.study, p.planner, p.setting, p.ms, p.gain, p.sd
        ));
    }
    let write = |name: &str, text: &str| {
        let path = args.out.join(name);
        std::fs::write(&path, text).with_context(|| format!("writing {}", path.display()))
    };
    write("anytime.csv", &csv_text).runtime()?;
    write("summary.md", &md).runtime()?;
    let panels: Vec<Panel> = [
        ("mars", format!("Mars study, budget {}", args.mars_budget)),
        ("mvp", format!("MVP study, budget {}", args.mvp_budget)),
    ]
    .into_iter()
    .map(|(study, title)| Panel {
        title,
        series: ["imcts", "mcts", "greedy"]
            .into_iter()
            .map(|planner| Series {
                name: planner.to_string(),
                points: points
                    .iter()
                    .filter(|p| p.study == study && p.planner == planner)
                    .map(|p| (p.ms, p.gain))
                    .collect(),
            })
            .collect(),
    })
    .collect();
    log_x_lines_png(
        &args.out.join("anytime.png"),
        "planning time per decision (ms, log scale)",
        "mean information gain (nats)",
        &panels,
    )
    .runtime()?;
    let mut out = std::io::stdout().lock();
    writeln!(
        out,
        "{md}\n{} runs in {:.1} s; results in {} (summary.md, anytime.csv, anytime.png)",
        points.len(),
        started.elapsed().as_secs_f64(),
        args.out.display()
    )
    .runtime()?;
    Ok(())
}
