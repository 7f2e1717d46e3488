//! `continuum perceive train DIR... --out model.json`: a superpixel classifier learned from
//! labelled sets, with a k-fold evaluation on frames it was not trained on.

use std::io::Write as _;

use anyhow::Context as _;
use indicatif::{ProgressBar, ProgressStyle};
use perception::{
    read_frame, read_mask, score_image, segmenter_for, summarise, EvalReport, LabelledImage,
    LabelledSet, RockSegmenter, SuperpixelModel, TrainConfig, TrainingSamples,
};
use rayon::prelude::*;

use super::perceive::{classify, load_config, with_context, TrainArgs};
use super::{Failure, RuntimeError as _};

/// A superpixel is a rock sample when at least this share of its pixels is rock in the mask;
/// superpixels between `1 - MIXED` and `MIXED` straddle an outline and are left out.
const MIXED: f32 = 0.7;

/// The group of a frame for the folds: the first run of digits in its name (a sol, a scene,
/// a sequence number), so that frames of one scene never sit on both sides of a fold; a name
/// without digits is its own group.
fn group_key(name: &str) -> String {
    let digits: String = name
        .chars()
        .skip_while(|c| !c.is_ascii_digit())
        .take_while(char::is_ascii_digit)
        .collect();
    if digits.is_empty() {
        name.to_string()
    } else {
        digits
    }
}

/// The scenes of the frames, per set, by [`group_key`], sorted and each once.
fn scenes(frames: &[Frame]) -> Vec<(usize, String)> {
    let mut scenes: Vec<(usize, String)> = frames
        .iter()
        .map(|f| (f.set, group_key(&f.image.name)))
        .collect();
    scenes.sort();
    scenes.dedup();
    scenes
}

/// The fold of every frame: its scene's place in `scenes` dealt round-robin over `folds`.
fn assign_folds(frames: &[Frame], scenes: &[(usize, String)], folds: usize) -> Vec<usize> {
    frames
        .iter()
        .map(|f| {
            let key = (f.set, group_key(&f.image.name));
            scenes.binary_search(&key).unwrap_or(0) % folds
        })
        .collect()
}

/// A model and the scores of the frames held out of its training, by frame index.
type Trained = (SuperpixelModel, Vec<(usize, perception::ImageScore)>);

struct Frame {
    set: usize,
    image: LabelledImage,
    samples: TrainingSamples,
}

fn progress(len: usize, what: &str) -> ProgressBar {
    let bar = ProgressBar::new(len as u64);
    bar.set_style(
        ProgressStyle::with_template(&format!(
            "{{elapsed_precise}} [{{bar:40}}] {{pos}}/{{len}} {what}, eta {{eta}}"
        ))
        .unwrap_or_else(|_| ProgressStyle::default_bar()),
    );
    bar
}

/// Trains on the frames whose index `keep` accepts.
fn fit(
    frames: &[Frame],
    keep: impl Fn(usize) -> bool,
    config: &TrainConfig,
    trained_on: String,
) -> Result<SuperpixelModel, Failure> {
    let (mut x, mut y, mut w) = (Vec::new(), Vec::new(), Vec::new());
    for (i, frame) in frames.iter().enumerate() {
        if !keep(i) {
            continue;
        }
        let s = &frame.samples;
        let mean = s.pixels.iter().map(|&p| p as f32).sum::<f32>() / s.pixels.len().max(1) as f32;
        for ((f, &r), &p) in s.features.iter().zip(&s.rock_fraction).zip(&s.pixels) {
            if r > 1.0 - MIXED && r < MIXED {
                continue;
            }
            x.push(*f);
            y.push(r >= MIXED);
            // Each frame weighs as much as any other, each superpixel by its pixels.
            w.push(p as f32 / mean.max(1.0) / s.pixels.len().max(1) as f32 * 1000.0);
        }
    }
    classify(SuperpixelModel::train(&x, &y, &w, config, trained_on))
}

fn line(report: &EvalReport) -> String {
    format!(
        "pixel IoU {:.3} (mean per image {:.3}); rocks: precision {:.3}, recall {:.3}",
        report.pixel_iou, report.mean_image_iou, report.precision, report.recall
    )
}

/// Runs `continuum perceive train`.
pub(super) fn train(args: &TrainArgs) -> Result<(), Failure> {
    let config = load_config(&args.common)?;
    let gsd_m = args.common.gsd_mm * 1e-3;
    let train_config = TrainConfig {
        rounds: args.rounds,
        depth: args.depth,
        ..TrainConfig::default()
    };
    let mut sets = Vec::new();
    let mut segmenters: Vec<RockSegmenter> = Vec::new();
    for dir in &args.dirs {
        let set = classify(LabelledSet::open(dir))?;
        segmenters.push(classify(segmenter_for(&set, config.clone()))?);
        sets.push(set);
    }
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(args.jobs.unwrap_or(0))
        .build()
        .runtime()?;
    let jobs: Vec<(usize, &LabelledImage)> = sets
        .iter()
        .enumerate()
        .flat_map(|(k, set)| set.images.iter().map(move |image| (k, image)))
        .collect();
    let bar = progress(jobs.len(), "frames described");
    let described: Vec<Result<Frame, Failure>> = pool.install(|| {
        jobs.par_iter()
            .map(|&(k, image)| {
                let frame = classify(read_frame(&image.image))?;
                let mask = classify(read_mask(&image.mask, &frame))?;
                let samples = classify(segmenters[k].training_samples(&frame, &mask))
                    .map_err(|f| with_context(f, &image.image))?;
                bar.inc(1);
                Ok(Frame {
                    set: k,
                    image: image.clone(),
                    samples,
                })
            })
            .collect()
    });
    bar.finish_and_clear();
    // The first failure in the sets' order, as a sequential run would report it.
    let frames = described
        .into_iter()
        .collect::<Result<Vec<Frame>, Failure>>()?;
    let mut out = std::io::stdout().lock();
    let superpixels: usize = frames.iter().map(|f| f.samples.pixels.len()).sum();
    writeln!(
        out,
        "{} frames from {} sets, {superpixels} superpixels",
        frames.len(),
        sets.len()
    )
    .runtime()?;
    // A fold holds whole scenes, so there are at most as many folds as scenes; with one scene
    // nothing can be held out.
    let scenes = scenes(&frames);
    let folds = match args.folds {
        0 | 1 => 0,
        _ if scenes.len() < 2 => {
            writeln!(
                out,
                "no held-out evaluation: the frames are of one scene (names sharing their first digits)"
            )
            .runtime()?;
            0
        }
        asked => asked.min(scenes.len()),
    };
    let fold_of = assign_folds(&frames, &scenes, folds.max(1));
    let names: Vec<String> = sets.iter().map(|s| s.dir.display().to_string()).collect();
    let trained_on = format!(
        "{} frames ({superpixels} superpixels) of {}; {} rounds of depth {}",
        frames.len(),
        names.join(", "),
        train_config.rounds,
        train_config.depth
    );
    // Job `k < folds` trains without fold `k` and scores its frames; job `folds` trains the
    // model on every frame. They run side by side; the scores are gathered in the frames'
    // order, so the figures and the model are those of a sequential run.
    let bar = progress(folds + 1, "models trained");
    let jobs: Vec<Result<Trained, Failure>> = pool.install(|| {
        (0..=folds)
            .into_par_iter()
            .map(|job| {
                if job == folds {
                    let model = fit(&frames, |_| true, &train_config, trained_on.clone())?;
                    bar.inc(1);
                    return Ok((model, Vec::new()));
                }
                let model = fit(&frames, |i| fold_of[i] != job, &train_config, String::new())?;
                let mut scores = Vec::new();
                for (i, frame) in frames.iter().enumerate() {
                    if fold_of[i] != job {
                        continue;
                    }
                    let segmenter =
                        classify(segmenters[frame.set].clone().with_model(model.clone()))?;
                    let score = classify(score_image(&segmenter, &frame.image, gsd_m))
                        .map_err(|f| with_context(f, &frame.image.image))?;
                    scores.push((i, score));
                }
                bar.inc(1);
                Ok((model, scores))
            })
            .collect()
    });
    bar.finish_and_clear();
    let mut jobs = jobs
        .into_iter()
        .collect::<Result<Vec<Trained>, Failure>>()?;
    // The last job is the model of every frame; the others hold the held-out scores.
    let Some((model, _)) = jobs.pop() else {
        return Err(anyhow::anyhow!("no model was trained")).runtime();
    };
    let mut by_frame: Vec<(usize, perception::ImageScore)> =
        jobs.into_iter().flat_map(|(_, scores)| scores).collect();
    if folds > 0 {
        by_frame.sort_by_key(|(i, _)| *i);
        let mut per_set: Vec<Vec<perception::ImageScore>> = vec![Vec::new(); sets.len()];
        for (i, score) in by_frame {
            per_set[frames[i].set].push(score);
        }
        for (set, scores) in sets.iter().zip(per_set) {
            let report = summarise(scores);
            writeln!(
                out,
                "{folds}-fold held-out, {}: {}",
                set.dir.display(),
                line(&report)
            )
            .runtime()?;
        }
    }
    let json = serde_json::to_string(&model).runtime()?;
    std::fs::write(&args.out, json)
        .with_context(|| format!("writing {}", args.out.display()))
        .runtime()?;
    writeln!(out, "model: {}", args.out.display()).runtime()?;
    Ok(())
}
