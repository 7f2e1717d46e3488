//! `continuum experiment marslab`: the rover experiment of the paper's Table III, trials of
//! closed-loop missions in the simulated Mars Lab from random start poses, every policy from the
//! same poses, with the table, box plots and `paths.png` of trial 0.

use std::io::Write as _;
use std::path::{Path, PathBuf};

use anyhow::{anyhow, Context as _};
use clap::Args;
use planning::MAX_THREADS;
use rayon::prelude::*;
use studies::experiment::{p_text, pairs_to_resolve_text, RESOLUTION_POWER};
use studies::mars::PolicyKind;
use studies::stats::{paired_comparison, summary};

use super::mission::{
    cell_beliefs, end_text, fly, load, mission_picture, parse_policy, sensor_counts, with_threads,
    MissionFile, Outcome, UNIFORM_RECOGNITION,
};
use super::values::{count, MAX_JOBS, MAX_RUNS};
use super::{write_settings, Failure, InputError as _, RuntimeError as _};
use crate::report::{box_plot_png, planners_png, BoxGroup, PlannerRun};

#[derive(Debug, Args)]
pub struct MarsLabArgs {
    /// Trials (random start poses, the same for every policy; at most 10000).
    #[arg(long, default_value_t = 20, allow_negative_numbers = true, value_parser = count::<1, MAX_RUNS>)]
    trials: usize,
    /// Policies, comma-separated.
    #[arg(long, default_value = "random,greedy,mcts,imcts")]
    policies: String,
    /// Seed of the lab and the trials.
    #[arg(long, default_value_t = 1, allow_negative_numbers = true)]
    seed: u64,
    /// A TOML mission file with `[mission]` and `[sim]` tables.
    #[arg(long)]
    config: Option<PathBuf>,
    /// Worker threads, 1 to 1024 (default: all cores).
    #[arg(long, allow_negative_numbers = true, value_parser = count::<1, MAX_JOBS>)]
    jobs: Option<usize>,
    /// Search trees per informed-MCTS decision, one per thread, 1 to 256 (overrides
    /// `mission.imcts.threads`; each tree searches a share of the first actions: decision 0008).
    #[arg(long, allow_negative_numbers = true, value_parser = count::<1, MAX_THREADS>)]
    threads: Option<usize>,
    /// Output folder.
    #[arg(long, default_value = "out/experiment-marslab")]
    out: PathBuf,
}

/// Writes trial 0 as every policy ran it: the lab's truth, then each policy's final belief with
/// its path, footprints and rocks, in the order of `policies`.
fn write_planners_png(
    path: &Path,
    cell_m: f64,
    seed: u64,
    policies: &[PolicyKind],
    runs: &[(PolicyKind, Outcome)],
) -> anyhow::Result<()> {
    let Some((_, any)) = runs.first() else {
        return Ok(());
    };
    // The lab as any of the runs saw it; `planners_png` draws each run's own track.
    let picture = mission_picture(
        &any.picture_parts(cell_m),
        format!("Mars Lab, seed {seed}, trial 0: each planner's path and final belief"),
    );
    let runs: Vec<PlannerRun> = policies
        .iter()
        .filter_map(|p| runs.iter().find(|(q, _)| q == p))
        .map(|(p, o)| {
            let (cameras, uvs) = sensor_counts(&o.log);
            PlannerRun {
                caption: format!(
                    "{}: {:.1} nats, recognition {:.3}, {cameras} camera + {uvs} UV actions, {} rocks",
                    p.name(),
                    o.log.info_gain(),
                    o.recognition,
                    o.log.rocks_known
                ),
                belief: cell_beliefs(&o.log.belief),
                track: o.picture_parts(cell_m).track(),
            }
        })
        .collect();
    planners_png(path, &picture, &runs)
}

pub fn marslab(args: &MarsLabArgs) -> Result<(), Failure> {
    let policies: Vec<PolicyKind> = args
        .policies
        .split(',')
        .filter(|s| !s.trim().is_empty())
        .map(parse_policy)
        .collect::<anyhow::Result<_>>()
        .input()?;
    if policies.is_empty() {
        return Err(anyhow!("--policies: give at least one policy")).input();
    }
    let mut file = load(args.config.as_deref()).input()?;
    file.mission = with_threads(file.mission, args.threads).input()?;
    // Fail on a bad lab or mission before the trials start.
    fly(&file, policies[0], args.seed, 0, None)?;
    write_settings(&args.out, &file).runtime()?;
    let (rows, first_trial) = run_trials(args, &file, &policies)?;
    write_planners_png(
        &args.out.join("paths.png"),
        file.mission.cell_size_m,
        args.seed,
        &policies,
        &first_trial,
    )
    .runtime()?;
    write_trials_csv(&args.out.join("trials.csv"), &rows).runtime()?;
    let md = summary_markdown(args, &file, &policies, &rows);
    write_box_plots(args, &file, &policies, &rows).runtime()?;
    let md_path = args.out.join("summary.md");
    std::fs::write(&md_path, &md)
        .with_context(|| format!("writing {}", md_path.display()))
        .runtime()?;
    let mut out = std::io::stdout().lock();
    writeln!(
        out,
        "{md}\nresults in {} (summary.md, config.toml, trials.csv, info_gain.png, recognition.png, paths.png)",
        args.out.display()
    )
    .runtime()?;
    Ok(())
}

/// Trial 0 as each policy ran it.
type FirstTrial = Vec<(PolicyKind, Outcome)>;

/// Every trial of every policy, on `--jobs` threads with a progress bar: each mission reduced to
/// its row as soon as it ends, and trial 0's missions (which `paths.png` draws) kept whole, so
/// memory does not grow with `--trials`.
fn run_trials(
    args: &MarsLabArgs,
    file: &MissionFile,
    policies: &[PolicyKind],
) -> Result<(Vec<LabTrial>, FirstTrial), Failure> {
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(args.jobs.unwrap_or(0))
        .build()
        .runtime()?;
    let bar = indicatif::ProgressBar::new((args.trials * policies.len()) as u64);
    let jobs: Vec<(usize, PolicyKind)> = (0..args.trials)
        .flat_map(|t| policies.iter().map(move |&p| (t, p)))
        .collect();
    type Done = Result<(LabTrial, Option<Outcome>), Failure>;
    let results: Vec<Done> = pool.install(|| {
        jobs.par_iter()
            .map(|&(t, p)| {
                let r = fly(file, p, args.seed, marslab::trial_seed(args.seed, t), None);
                bar.inc(1);
                r.map(|o| (LabTrial::of(t, p, &o), (t == 0).then_some(o)))
            })
            .collect()
    });
    bar.finish_and_clear();
    let mut rows: Vec<LabTrial> = Vec::new();
    let mut first_trial: FirstTrial = Vec::new();
    for r in results {
        let (row, kept) = r?;
        if let Some(o) = kept {
            first_trial.push((row.policy, o));
        }
        rows.push(row);
    }
    Ok((rows, first_trial))
}

/// `trials.csv`: one row per trial and policy.
fn write_trials_csv(path: &Path, rows: &[LabTrial]) -> anyhow::Result<()> {
    let mut w =
        csv::Writer::from_path(path).with_context(|| format!("writing {}", path.display()))?;
    w.write_record([
        "trial",
        "policy",
        "info_gain_nats",
        "recognition",
        "recognition_reachable",
        "reachable_share",
        "collisions",
        "spent",
        "end",
        "camera_actions",
        "uv_actions",
        "cells_visited",
        "rocks_registered",
    ])?;
    for r in rows {
        w.write_record([
            r.trial.to_string(),
            r.policy.name().to_string(),
            format!("{:.6}", r.info_gain),
            format!("{:.6}", r.recognition),
            format!("{:.6}", r.recognition_reachable),
            format!("{:.4}", r.reachable_share),
            r.collisions.to_string(),
            r.spent.to_string(),
            r.end.clone(),
            r.camera_actions.to_string(),
            r.uv_actions.to_string(),
            r.cells_visited.to_string(),
            r.rocks_registered.to_string(),
        ])?;
    }
    w.flush()
        .with_context(|| format!("writing {}", path.display()))?;
    Ok(())
}

/// A score of `policy`'s trials, in trial order (so that two policies pair trial by trial).
fn metric(rows: &[LabTrial], policy: PolicyKind, f: fn(&LabTrial) -> f64) -> Vec<f64> {
    let mut v: Vec<(usize, f64)> = rows
        .iter()
        .filter(|r| r.policy == policy)
        .map(|r| (r.trial, f(r)))
        .collect();
    v.sort_by_key(|x| x.0);
    v.into_iter().map(|x| x.1).collect()
}

fn gain(r: &LabTrial) -> f64 {
    r.info_gain
}
fn recog(r: &LabTrial) -> f64 {
    r.recognition
}
fn reach(r: &LabTrial) -> f64 {
    r.recognition_reachable
}

/// `summary.md`: the table of means, what the rover did, and each baseline against the
/// reference policy.
fn summary_markdown(
    args: &MarsLabArgs,
    file: &MissionFile,
    policies: &[PolicyKind],
    rows: &[LabTrial],
) -> String {
    let share = summary(&rows.iter().map(|r| r.reachable_share).collect::<Vec<_>>());
    let mut md = String::from("# Mars Lab rover experiment (paper Table III)\n\n");
    md.push_str(&format!(
        "{} trials from random start poses (the same for every policy), budget {}, camera cost {}, UV cost {}, seed {}. \
         Recognition: the mean belief in the true location type over all cells of the lab (the paper's score; \
         {UNIFORM_RECOGNITION:.4} for a belief that knows nothing) and over the cells the rover can reach from its start \
         ({:.0}% of the lab on average).\n\n",
        args.trials, file.mission.budget, file.mission.camera_cost, file.mission.uv_cost, args.seed,
        100.0 * share.mean
    ));
    md.push_str(
        "| Policy | Information Gain | Recognition Score | over reachable cells | collisions |\n|---|---|---|---|---|\n",
    );
    for &p in policies {
        let (g, r, rr) = (
            summary(&metric(rows, p, gain)),
            summary(&metric(rows, p, recog)),
            summary(&metric(rows, p, reach)),
        );
        let c: usize = rows
            .iter()
            .filter(|x| x.policy == p)
            .map(|x| x.collisions)
            .sum();
        md.push_str(&format!(
            "| {} | {:.2} ({:.2}) | {:.4} ({:.4}) | {:.4} ({:.4}) | {c} |\n",
            p.name(),
            g.mean,
            g.sd,
            r.mean,
            r.sd,
            rr.mean,
            rr.sd
        ));
    }
    md.push_str(
        "\nWhat the rover did, mean per mission: actions with each sensor, distinct lattice cells \
         stood on (the start included) and rocks registered.\n\n\
         | Policy | camera | UV | cells | rocks |\n|---|---|---|---|---|\n",
    );
    for &p in policies {
        let mean = |f: fn(&LabTrial) -> usize| {
            let v: Vec<f64> = rows
                .iter()
                .filter(|x| x.policy == p)
                .map(|x| f(x) as f64)
                .collect();
            summary(&v).mean
        };
        md.push_str(&format!(
            "| {} | {:.1} | {:.1} | {:.1} | {:.1} |\n",
            p.name(),
            mean(|x| x.camera_actions),
            mean(|x| x.uv_actions),
            mean(|x| x.cells_visited),
            mean(|x| x.rocks_registered),
        ));
    }
    if let Some(reference) = studies::mars::reference_policy(policies) {
        let name = reference.name();
        md.push_str(&format!("\nEach baseline against {name} (paired t-test over trials; d = (mean baseline - mean {name}) / pooled SD; trials to resolve: how many trials a paired t-test needs to find the gain's difference at p < 0.05 and p < 0.01 with {power:.0}% probability, if the difference and its spread measured here are the true ones):\n\n| Policy | gain p | gain d | trials to resolve the gain | recognition p | recognition d |\n|---|---|---|---|---|---|\n", power = RESOLUTION_POWER * 100.0));
        for &p in policies.iter().filter(|p| **p != reference) {
            let g = paired_comparison(&metric(rows, p, gain), &metric(rows, reference, gain));
            let r = paired_comparison(&metric(rows, p, recog), &metric(rows, reference, recog));
            if let (Ok(g), Ok(r)) = (g, r) {
                md.push_str(&format!(
                    "| {} | {} | {:.2} | {} / {} | {} | {:.2} |\n",
                    p.name(),
                    p_text(g.p_two_sided),
                    g.cohens_d,
                    pairs_to_resolve_text(&g, 0.05),
                    pairs_to_resolve_text(&g, 0.01),
                    p_text(r.p_two_sided),
                    r.cohens_d
                ));
            }
        }
    }
    md
}

/// `info_gain.png` and `recognition.png`: a box per policy.
fn write_box_plots(
    args: &MarsLabArgs,
    file: &MissionFile,
    policies: &[PolicyKind],
    rows: &[LabTrial],
) -> anyhow::Result<()> {
    for (file_name, label, f) in [
        (
            "info_gain.png",
            "information gain (nats)",
            gain as fn(&LabTrial) -> f64,
        ),
        ("recognition.png", "recognition score", recog),
    ] {
        let group = BoxGroup {
            label: format!("budget {}", file.mission.budget),
            series: policies
                .iter()
                .map(|&p| (p.name().to_string(), metric(rows, p, f)))
                .collect(),
        };
        box_plot_png(
            &args.out.join(file_name),
            &format!("Mars Lab, {} trials", args.trials),
            "sensing budget",
            label,
            &[group],
        )?;
    }
    Ok(())
}

/// One trial of the Mars Lab experiment.
struct LabTrial {
    trial: usize,
    policy: PolicyKind,
    info_gain: f64,
    recognition: f64,
    recognition_reachable: f64,
    reachable_share: f64,
    collisions: usize,
    spent: u32,
    end: String,
    camera_actions: usize,
    uv_actions: usize,
    /// Distinct lattice cells the rover stood on, its start included.
    cells_visited: usize,
    rocks_registered: usize,
}

impl LabTrial {
    /// The row of trial `trial` of `policy`, from its mission.
    fn of(trial: usize, policy: PolicyKind, o: &Outcome) -> Self {
        let (cameras, uvs) = sensor_counts(&o.log);
        let mut cells: Vec<(i32, i32)> = std::iter::once(o.log.start)
            .chain(o.log.steps.iter().map(|s| s.to))
            .map(|p| (p.x, p.y))
            .collect();
        cells.sort_unstable();
        cells.dedup();
        Self {
            trial,
            policy,
            info_gain: o.log.info_gain(),
            recognition: o.recognition,
            recognition_reachable: o.recognition_reachable,
            reachable_share: o.reachable_share,
            collisions: o.collisions,
            spent: o.log.spent,
            end: end_text(&o.log.end),
            camera_actions: cameras,
            uv_actions: uvs,
            cells_visited: cells.len(),
            rocks_registered: o.log.rocks_known,
        }
    }
}
