//! Benchmarks of the MVP study: one decision of each search planner (MCTS-50, informed MCTS with
//! the study's defaults) and of Greedy at the start of a budget-140 mission.

#![allow(clippy::unwrap_used, clippy::expect_used, missing_docs)]

use std::hint::black_box;

use criterion::{criterion_group, criterion_main, Criterion, Throughput};
use knowledge::mvp_network;
use planning::{GreedyPlanner, ImctsPlanner, MctsPlanner, Planner};
use studies::mvp::{MvpConfig, MvpDomain, MvpSetting};

fn mvp(c: &mut Criterion) {
    let setting = MvpSetting::new(MvpConfig::default(), mvp_network().unwrap()).unwrap();
    let belief = setting.prior_belief(None, None).unwrap();
    let domain = MvpDomain {
        setting: &setting,
        belief: &belief,
        cell: setting.start_cell(),
        remaining: 140,
    };
    let mut mcts = MctsPlanner::new(setting.config.mcts, 1);
    let mut group = c.benchmark_group("mvp");
    group.throughput(Throughput::Elements(1));
    group.bench_function("mcts50_decision_budget_140", |b| {
        b.iter(|| black_box(mcts.plan(&domain)))
    });
    let mut imcts = ImctsPlanner::new(setting.config.imcts, 1);
    group.bench_function("imcts_decision_budget_140", |b| {
        b.iter(|| black_box(imcts.plan(&domain)))
    });
    let mut greedy = GreedyPlanner::new(setting.config.greedy_samples, 1);
    group.bench_function("greedy_decision_budget_140", |b| {
        b.iter(|| black_box(greedy.plan(&domain)))
    });
    group.finish();
}

criterion_group!(benches, mvp);
criterion_main!(benches);
