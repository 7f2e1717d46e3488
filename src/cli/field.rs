//! `continuum experiment mvp-data DIR` (the MVP field-data experiment, paper Sec. VII-E) and
//! `continuum experiment mvp-synth --out DIR` (a labelled synthetic field set in its layout).

use std::fmt::Write as _;
use std::io::Write as _;
use std::path::PathBuf;
use std::time::Instant;

use anyhow::Context as _;
use clap::Args;
use datasets::{load_field_samples, write_synthetic_field_set, SyntheticFieldSpec, TERRAIN_NAMES};
use knowledge::mvp_network;
use studies::experiment::{summarize, Metric};
use studies::mvp::{
    run_field_study, FieldModel, FieldSample, FieldStudyPlan, MvpPolicyKind, MvpTrial,
    FIELD_COLUMNS,
};
use studies::stats::summary;

use super::experiment::{parse_policies, trial_bar, write_outputs};
use super::values::{budget, count, MAX_RUNS};
use super::{Failure, InputError as _, RuntimeError as _};

#[derive(Debug, Args)]
pub struct MvpDataArgs {
    /// The field data set: manifest.csv (image,nss_count,terrain) and its images.
    dir: PathBuf,
    /// Random 10x10 grids the pairs are redistributed into (2 to 10000).
    #[arg(long, default_value_t = 20, allow_negative_numbers = true, value_parser = count::<2, MAX_RUNS>)]
    maps: usize,
    /// Budget of every mission (at most 100000).
    #[arg(long, default_value_t = 40, allow_negative_numbers = true, value_parser = budget)]
    budget: u32,
    /// Cost of a spectrometer reading (the paper uses 2 and 5; a move costs 1).
    #[arg(long, default_value_t = 5, allow_negative_numbers = true, value_parser = budget)]
    nss_cost: u32,
    /// Policies, comma-separated: mcts, lawnmower, greedy, random.
    #[arg(long, default_value = "mcts,lawnmower")]
    policies: String,
    /// Seed of the grids and the planners.
    #[arg(long, default_value_t = 1, allow_negative_numbers = true)]
    seed: u64,
    /// Output folder.
    #[arg(long, default_value = "out/experiment-mvp-data")]
    out: PathBuf,
}

#[derive(Debug, Args)]
pub struct MvpSynthArgs {
    /// Output folder of the set.
    #[arg(long, default_value = "out/mvp-synthetic")]
    out: PathBuf,
    /// Pairs (at most 10000).
    #[arg(long, default_value_t = 100, allow_negative_numbers = true, value_parser = count::<1, MAX_RUNS>)]
    pairs: usize,
    /// Labelled pairs per terrain class.
    #[arg(long, default_value_t = 10, allow_negative_numbers = true, value_parser = count::<0, MAX_RUNS>)]
    labelled: usize,
    /// Seed.
    #[arg(long, default_value_t = 1, allow_negative_numbers = true)]
    seed: u64,
}

/// `experiment mvp-synth`.
pub fn synth(args: &MvpSynthArgs) -> Result<(), Failure> {
    let spec = SyntheticFieldSpec {
        pairs: args.pairs,
        labelled_per_class: args.labelled,
        ..SyntheticFieldSpec::default()
    };
    let s = write_synthetic_field_set(&args.out, &spec, args.seed).input()?;
    let mut out = std::io::stdout().lock();
    writeln!(
        out,
        "{} synthetic pairs ({} labelled) in {}: terrain {} / {} / {} ({}), water low/medium/high {} / {} / {}",
        args.pairs,
        s.labelled,
        args.out.display(),
        s.per_terrain[0],
        s.per_terrain[1],
        s.per_terrain[2],
        TERRAIN_NAMES.join(" / "),
        s.per_water[0],
        s.per_water[1],
        s.per_water[2],
    )
    .runtime()?;
    writeln!(
        out,
        "manifest.csv lists the pairs; truth.csv holds every pair's classes"
    )
    .runtime()?;
    Ok(())
}

fn fmt_matrix(m: &[f64; 9]) -> String {
    m.chunks(3)
        .map(|r| format!("[{:.2}, {:.2}, {:.2}]", r[0], r[1], r[2]))
        .collect::<Vec<_>>()
        .join(" ")
}

/// `experiment mvp-data`.
pub fn mvp_data(args: &MvpDataArgs) -> Result<(), Failure> {
    let policies = parse_policies::<MvpPolicyKind>(&args.policies).input()?;
    let samples = load_field_samples(&args.dir).input()?;
    let net = mvp_network().runtime()?;
    let plan = FieldStudyPlan {
        maps: args.maps,
        budget: args.budget,
        nss_cost: args.nss_cost,
        policies,
        seed: args.seed,
        ..FieldStudyPlan::default()
    };
    std::fs::create_dir_all(&args.out)
        .with_context(|| format!("creating {}", args.out.display()))
        .runtime()?;
    let bar = trial_bar((plan.maps * plan.policies.len()) as u64);
    let started = Instant::now();
    let (model, trials) = run_field_study(&samples, &net, &plan, &|| bar.inc(1)).input()?;
    bar.finish_and_clear();
    let wall_s = started.elapsed().as_secs_f64();

    let md = field_markdown(args, &samples, &plan, &model, &trials);
    write_outputs(
        &args.out,
        FIELD_COLUMNS,
        "MVP field data",
        &plan.study_plan(),
        &trials,
        &md,
    )?;
    writeln!(
        std::io::stdout().lock(),
        "{} missions in {wall_s:.1} s; results in {} (trials.csv, summary.md, info_gain.png, recognition.png)",
        trials.len(),
        args.out.display()
    )
    .runtime()?;
    Ok(())
}

/// The summary: the trained models, then each policy's figures against MCTS-50.
fn field_markdown(
    args: &MvpDataArgs,
    samples: &[FieldSample],
    plan: &FieldStudyPlan,
    model: &FieldModel,
    trials: &[MvpTrial],
) -> String {
    let mut md = format!(
        "# MVP field-data experiment (paper Sec. VII-E)\n\n{} pairs from `{}` ({} labelled), {} random {}x{} grids, budget {}, NSS cost {}, seed {}.\n\n",
        samples.len(),
        args.dir.display(),
        samples.iter().filter(|s| s.terrain.is_some()).count(),
        plan.maps,
        plan.grid,
        plan.grid,
        plan.budget,
        plan.nss_cost,
        plan.seed
    );
    let _ = writeln!(
        md,
        "Terrain classifier centres (luma median, IQR): {}",
        model
            .classifier
            .centres
            .iter()
            .zip(TERRAIN_NAMES)
            .map(|(c, n)| format!("{n} ({:.3}, {:.3})", c[0], c[1]))
            .collect::<Vec<_>>()
            .join(", ")
    );
    let _ = writeln!(
        md,
        "\nCamera model P(Z_I | T), leave-one-out: {}",
        fmt_matrix(&model.classifier.confusion)
    );
    let _ = writeln!(
        md,
        "\nNSS count clusters (low, medium, high): centres {:.1}, {:.1}, {:.1}; P(Z_S | W): {}\n",
        model.clusters.centres[0],
        model.clusters.centres[1],
        model.clusters.centres[2],
        fmt_matrix(&model.clusters.confusion)
    );
    md.push_str("| policy | information gain mu (sigma) | p | d | recognition mu (sigma) | p | d | NSS readings |\n|---|---|---|---|---|---|---|---|\n");
    // The field experiment compares with the paper's MCTS-50 even when informed MCTS ran.
    let reference = plan
        .policies
        .contains(&MvpPolicyKind::Mcts)
        .then_some(MvpPolicyKind::Mcts);
    for s in summarize(trials, &plan.study_plan(), reference) {
        for f in &s.policies {
            let test = |metric| {
                let c = s.comparisons.iter().find(|c| c.policy == f.policy);
                match c.map(|c| c.get(metric)) {
                    Some(Ok(c)) => (
                        format!("{:.2e}", c.p_two_sided),
                        format!("{:.2}", c.cohens_d),
                    ),
                    _ => ("-".into(), "-".into()),
                }
            };
            let (gp, gd) = test(Metric::InfoGain);
            let (rp, rd) = test(Metric::Recognition);
            let readings: Vec<f64> = trials
                .iter()
                .filter(|t| t.policy == f.policy)
                .map(|t| f64::from(t.outcome.detail.nss_readings))
                .collect();
            let (g, r) = (&f.info_gain, &f.recognition);
            let _ = writeln!(
                md,
                "| {} | {:.2} ({:.2}) | {gp} | {gd} | {:.4} ({:.4}) | {rp} | {rd} | {:.1} |",
                f.policy.name(),
                g.mean,
                g.sd,
                r.mean,
                r.sd,
                summary(&readings).mean
            );
        }
    }
    md.push_str("\np and d: paired t-test and Cohen's d of each policy against MCTS-50 over the same grids.\n");
    md
}
