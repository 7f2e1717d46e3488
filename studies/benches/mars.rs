//! Benchmarks of the Mars study: MCTS iterations per second from the start state at budget 100,
//! one informed-MCTS decision (the study's default: 40 iterations) there, the same on two threads
//! and with 100 iterations, one Greedy decision, and one belief update from a camera image.

#![allow(clippy::unwrap_used, clippy::expect_used, missing_docs)]

use std::hint::black_box;

use criterion::{criterion_group, criterion_main, Criterion, Throughput};
use knowledge::mars_network;
use planning::{
    GreedyPlanner, ImctsConfig, ImctsPlanner, MctsConfig, MctsPlanner, PlanRng, Planner,
};
use rand::SeedableRng;
use studies::mars::{study_map, GridPose, MarsConfig, MarsDomain, MarsModel, MarsSetting, Motion};

fn setting() -> MarsSetting {
    let model = MarsModel::new(&mars_network().unwrap()).unwrap();
    MarsSetting::new(MarsConfig::default(), model).unwrap()
}

fn mars(c: &mut Criterion) {
    let s = setting();
    let belief = s.prior_belief();
    let domain = MarsDomain {
        setting: &s,
        belief: &belief,
        pose: GridPose {
            x: 16,
            y: 16,
            heading: 0,
        },
        remaining: 100,
    };
    let mut group = c.benchmark_group("mars");
    const ITERATIONS: usize = 1000;
    group.throughput(Throughput::Elements(ITERATIONS as u64));
    let mut mcts = MctsPlanner::new(
        MctsConfig {
            iterations: ITERATIONS,
            ..MctsConfig::default()
        },
        1,
    );
    group.bench_function("mcts_1000_iterations_budget_100", |b| {
        b.iter(|| black_box(mcts.plan(&domain)))
    });
    group.throughput(Throughput::Elements(1));
    let mut imcts = ImctsPlanner::new(s.config.imcts, 1);
    group.bench_function("imcts_decision_budget_100", |b| {
        b.iter(|| black_box(imcts.plan(&domain)))
    });
    // Root parallelism: two trees of 40 iterations, one per thread (as good as one tree of 100
    // iterations at budget 100; decision 0008).
    let mut imcts2 = ImctsPlanner::new(
        ImctsConfig {
            threads: 2,
            ..s.config.imcts
        },
        1,
    );
    group.bench_function("imcts_decision_budget_100_two_threads", |b| {
        b.iter(|| black_box(imcts2.plan(&domain)))
    });
    let mut imcts100 = ImctsPlanner::new(
        ImctsConfig {
            iterations: 100,
            ..s.config.imcts
        },
        1,
    );
    group.bench_function("imcts_decision_budget_100_100_iterations", |b| {
        b.iter(|| black_box(imcts100.plan(&domain)))
    });
    let mut greedy = GreedyPlanner::new(20, 1);
    group.bench_function("greedy_decision_budget_100", |b| {
        b.iter(|| black_box(greedy.plan(&domain)))
    });
    let (world, _) = study_map(&s, 1, 0);
    let pose = Motion::Forward.apply(domain.pose);
    let mut rng = PlanRng::seed_from_u64(2);
    let observation = world.observe_camera(pose, &s.model, &s.footprints, &mut rng);
    if let studies::mars::MarsObservation::Camera { rocks, .. } = &observation {
        eprintln!("the benchmarked image holds {} rocks", rocks.len());
    }
    group.bench_function("belief_update_camera_image", |b| {
        b.iter_batched_ref(
            || belief.clone(),
            |bel| bel.update(&observation, &s.model, &s.footprints),
            criterion::BatchSize::SmallInput,
        )
    });
    group.finish();
}

criterion_group!(benches, mars);
criterion_main!(benches);
