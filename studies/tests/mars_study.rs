//! The Mars simulation study: the world, the exact belief update, the planners' simulator
//! (observations sampled from the belief), budgets, and the planners themselves.

#![allow(clippy::unwrap_used, clippy::expect_used, clippy::needless_range_loop)]

use knowledge::{mars_network, Evidence};
use planning::belief::{entropy, KernelConfig};
use planning::{InfoDomain, PlanRng};
use rand::SeedableRng;
use studies::experiment::StudyPlan;
use studies::mars::{
    run_mission, run_study, study_map, CellIndex, GridPose, MarsAction, MarsConfig, MarsDomain,
    MarsModel, MarsObservation, MarsPolicy, MarsSetting, MarsWorld, Motion, PolicyKind,
    RockSighting, Sensor,
};

fn setting_with(config: MarsConfig) -> MarsSetting {
    let model = MarsModel::new(&mars_network().unwrap()).unwrap();
    MarsSetting::new(config, model).unwrap()
}

fn setting() -> MarsSetting {
    setting_with(MarsConfig::default())
}

/// A configuration whose kernel reaches no neighbour: beliefs are then exact per cell.
fn local() -> MarsConfig {
    MarsConfig {
        kernel: KernelConfig {
            sigma_cells: 1.0,
            cutoff_cells: 0.0,
        },
        ..MarsConfig::default()
    }
}

#[test]
fn world_has_homogeneous_regions_and_the_rock_density() {
    let s = setting();
    let mut rng = PlanRng::seed_from_u64(3);
    let world = MarsWorld::generate(&s.config, &s.model, &mut rng);
    let types = world.location_types();
    for y in 0..32 {
        for x in 0..32 {
            let corner = types[(y / 8 * 8) * 32 + x / 8 * 8];
            assert_eq!(types[y * 32 + x], corner, "cell ({x}, {y})");
        }
    }
    let fraction = world.rock_count() as f64 / (640.0 * 640.0);
    assert!((fraction - 0.015).abs() < 0.0006, "{fraction}");
    // Rock types follow R | L: in desert cells, sandstone is the most common type.
    let mut counts = [[0usize; 3]; 3];
    for cell in 0..1024 {
        for r in world.rocks_in(cell) {
            counts[usize::from(types[cell])][usize::from(r.kind)] += 1;
        }
    }
    for l in 0..3 {
        let total: usize = counts[l].iter().sum();
        if total > 500 {
            let share = counts[l][l] as f64 / total as f64;
            assert!((share - 0.5).abs() < 0.05, "type {l}: {share}");
        }
    }
}

#[test]
fn belief_of_a_cell_is_the_exact_posterior_when_the_kernel_is_local() {
    let s = setting_with(local());
    let net = mars_network().unwrap();
    let mut belief = s.prior_belief();
    // One rock seen twice, another once, and two UV readings, all in cell 5 * 32 + 7.
    let cell = CellIndex(5 * 32 + 7);
    let pose = GridPose {
        x: 7,
        y: 5,
        heading: 0,
    };
    let sightings = [
        RockSighting {
            cell,
            bit: 3,
            z: [2, 2, 1, 0],
        },
        RockSighting {
            cell,
            bit: 3,
            z: [2, 1, 1, 0],
        },
        RockSighting {
            cell,
            bit: 77,
            z: [0, 1, 0, 0],
        },
    ];
    for s1 in sightings {
        belief.update(
            &MarsObservation::Camera {
                pose,
                rocks: vec![s1],
            },
            &s.model,
            &s.footprints,
        );
    }
    for reading in [2, 1] {
        belief.update(
            &MarsObservation::Uv { cell, reading },
            &s.model,
            &s.footprints,
        );
    }
    // Exact: rock 1's sightings are soft evidence on its features (product over sightings);
    // two rocks are two independent copies of the rock subtree, so their messages multiply.
    let l = net.var("L").unwrap();
    let z = |f: &str, zs: &[usize]| -> Vec<f64> {
        let zv = net.var(&format!("Z{}", &f[1..])).unwrap();
        let t = &net.cpt(zv).table;
        (0..3)
            .map(|fv| zs.iter().map(|&zz| t[fv * 3 + zz]).product())
            .collect()
    };
    let rock = |zs: [&[usize]; 3]| -> Vec<f64> {
        let mut e = Evidence::new();
        for (k, f) in ["F1", "F2", "F3"].iter().enumerate() {
            e.likelihood(&net, f, &z(f, zs[k])).unwrap();
        }
        let post = net.posterior(l, &e).unwrap();
        post.iter()
            .zip(&net.cpt(l).table)
            .map(|(p, q)| p / q)
            .collect()
    };
    let r1 = rock([&[2, 2], &[2, 1], &[1, 1]]);
    let r2 = rock([&[0], &[1], &[0]]);
    let u = net.var("U").unwrap();
    let ut = &net.cpt(u).table;
    let mut e = Evidence::new();
    let lik_b: Vec<f64> = (0..3).map(|b| ut[b * 3 + 2] * ut[b * 3 + 1]).collect();
    e.likelihood(&net, "B", &lik_b).unwrap();
    let uv = net.posterior(l, &e).unwrap();
    let mut expected: Vec<f64> = (0..3).map(|k| uv[k] * r1[k] * r2[k]).collect();
    let sum: f64 = expected.iter().sum();
    expected.iter_mut().for_each(|x| *x /= sum);
    let got = belief.probabilities(cell.index());
    for k in 0..3 {
        assert!(
            (got[k] - expected[k]).abs() < 1e-12,
            "{got:?} vs {expected:?}"
        );
    }
    // Nothing leaks to a neighbour with a local kernel.
    assert_eq!(
        belief.probabilities(cell.index() + 1),
        &s.prior_belief().probabilities(0).clone()
    );
}

#[test]
fn kernel_spreads_a_uv_reading_with_tempered_weights() {
    let s = setting();
    let mut belief = s.prior_belief();
    let cell = CellIndex(10 * 32 + 10);
    belief.update(
        &MarsObservation::Uv { cell, reading: 2 },
        &s.model,
        &s.footprints,
    );
    let centre = *belief.probabilities(cell.index());
    let side = *belief.probabilities(cell.index() + 1);
    // The neighbour at distance 1 gets the message to the power exp(-1/2).
    let w = (-0.5f64).exp();
    let mut expect: Vec<f64> = centre.iter().map(|p| (p * 3.0).powf(w)).collect();
    let sum: f64 = expect.iter().sum();
    expect.iter_mut().for_each(|x| *x /= sum);
    for k in 0..3 {
        assert!(
            (side[k] - expect[k]).abs() < 1e-12,
            "{side:?} vs {expect:?}"
        );
    }
    assert_eq!(
        belief.probabilities(cell.index() + 3),
        s.prior_belief().probabilities(0)
    );
}

#[test]
fn simulated_uv_gain_matches_the_exact_mutual_information() {
    // With a local kernel, the expected gain of one UV reading on a fresh cell is I(L; U).
    let s = setting_with(local());
    let net = mars_network().unwrap();
    let (l, u) = (net.var("L").unwrap(), net.var("U").unwrap());
    let pu = net.posterior(u, &Evidence::new()).unwrap();
    let mut expected = entropy(&net.cpt(l).table);
    for (us, p) in pu.iter().enumerate() {
        let mut e = Evidence::new();
        e.observe_index(u, us);
        expected -= p * entropy(&net.posterior(l, &e).unwrap());
    }
    let belief = s.prior_belief();
    let domain = MarsDomain {
        setting: &s,
        belief: &belief,
        pose: GridPose {
            x: 3,
            y: 3,
            heading: 0,
        },
        remaining: 100,
    };
    let mut sim = domain.new_sim();
    let mut rng = PlanRng::seed_from_u64(11);
    let n = 40_000;
    let action = MarsAction {
        motion: Motion::TurnLeft90,
        sensor: Sensor::Uv,
    };
    let mut total = 0.0;
    for _ in 0..n {
        domain.reset(&mut sim);
        domain.step(&mut sim, action, &mut rng);
        total += domain.gain(&mut sim);
    }
    let mean = total / f64::from(n);
    assert!(
        (mean - expected).abs() < 0.01 * expected,
        "{mean} vs I(L;U) = {expected}"
    );
}

#[test]
fn simulated_camera_gain_matches_real_images_of_prior_worlds() {
    // At the start the belief is the prior, and worlds are drawn from the same network: the mean
    // gain the simulator predicts for an image equals the mean gain real images give. The belief
    // treats cells as independent, so the worlds here are too (regions of one cell); with the
    // study's 8x8 regions real images give more, because neighbouring messages agree.
    let s = setting_with(MarsConfig {
        region_cells: 1,
        ..MarsConfig::default()
    });
    let pose = GridPose {
        x: 12,
        y: 20,
        heading: 1,
    };
    let action = MarsAction {
        motion: Motion::Forward,
        sensor: Sensor::Camera,
    };
    let prior = s.prior_belief();
    let h0 = prior.total_entropy();
    let mut rng = PlanRng::seed_from_u64(5);
    let trials = 600;
    let mut real = 0.0;
    for _ in 0..trials {
        let world = MarsWorld::generate(&s.config, &s.model, &mut rng);
        let mut belief = prior.clone();
        let next = action.motion.apply(pose);
        let obs = world.observe_camera(next, &s.model, &s.footprints, &mut rng);
        belief.update(&obs, &s.model, &s.footprints);
        real += h0 - belief.total_entropy();
    }
    let real = real / f64::from(trials);
    let domain = MarsDomain {
        setting: &s,
        belief: &prior,
        pose,
        remaining: 10,
    };
    let mut sim = domain.new_sim();
    let n = 20_000;
    let mut predicted = 0.0;
    for _ in 0..n {
        domain.reset(&mut sim);
        domain.step(&mut sim, action, &mut rng);
        predicted += domain.gain(&mut sim);
    }
    let predicted = predicted / f64::from(n);
    assert!(
        (predicted - real).abs() < 0.05 * real,
        "simulated {predicted} vs real {real}"
    );
}

#[test]
fn no_planner_exceeds_the_budget_and_none_stops_early() {
    let s = setting_with(MarsConfig {
        mcts: planning::MctsConfig {
            iterations: 30,
            ..Default::default()
        },
        greedy_samples: 4,
        ..MarsConfig::default()
    });
    for map in 0..3 {
        let (world, start) = study_map(&s, 99, map);
        for budget in [1u32, 7, 8, 9, 23, 50] {
            for kind in PolicyKind::ALL {
                let mut policy = MarsPolicy::new(kind, &s, map as u64 * 31 + u64::from(budget));
                let out = run_mission(&s, &world, start, budget, &mut policy, 5);
                assert!(
                    out.spent <= budget,
                    "{kind:?} spent {} of {budget}",
                    out.spent
                );
                // The camera costs 1 and a turn is always possible: every budget is used up.
                assert_eq!(
                    out.spent, budget,
                    "{kind:?} stopped early at budget {budget}"
                );
                assert_eq!(out.spent, out.camera_actions + 8 * out.uv_actions);
                for (pose, _) in &out.path {
                    assert!(s.on_map(*pose));
                }
            }
        }
    }
}

#[test]
fn fixed_policy_cycles_through_its_five_stages() {
    let s = setting();
    let (world, _) = study_map(&s, 1, 0);
    let start = GridPose {
        x: 16,
        y: 16,
        heading: 0,
    };
    let mut policy = MarsPolicy::new(PolicyKind::Fixed, &s, 0);
    let out = run_mission(&s, &world, start, 24, &mut policy, 0);
    let actions: Vec<MarsAction> = out.path.iter().filter_map(|(_, a)| *a).collect();
    use Motion::*;
    use Sensor::*;
    let expected = [
        (TurnRight90, Camera),
        (TurnLeft90, Camera),
        (TurnLeft90, Camera),
        (TurnRight90, Uv),
        (Forward, Camera),
        (TurnRight90, Camera),
        (TurnLeft90, Camera),
        (TurnLeft90, Camera),
        (TurnRight90, Uv),
        (Forward, Camera),
    ];
    for (a, (m, sen)) in actions.iter().zip(expected) {
        assert_eq!((a.motion, a.sensor), (m, sen));
    }
    // 2 cycles cost 2 * 12 = 24: the path ends two cells east of the start, facing east.
    assert_eq!(out.spent, 24);
    let end = out.path.last().unwrap().0;
    assert_eq!((end.x, end.y, end.heading), (18, 16, 0));
}

#[test]
fn study_is_reproducible_and_independent_of_thread_count() {
    let s = setting_with(MarsConfig {
        mcts: planning::MctsConfig {
            iterations: 20,
            ..Default::default()
        },
        greedy_samples: 3,
        ..MarsConfig::default()
    });
    let plan = StudyPlan {
        maps: 3,
        budgets: vec![12, 20],
        policies: PolicyKind::ALL.to_vec(),
        seed: 42,
    };
    let run = |threads| {
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .unwrap();
        pool.install(|| run_study(&s, &plan, &|| {}))
    };
    let strip = |v: Vec<studies::mars::MarsTrial>| {
        v.into_iter()
            .map(|mut r| {
                r.outcome.planning_time_s = 0.0;
                r
            })
            .collect::<Vec<_>>()
    };
    let a = strip(run(1));
    let b = strip(run(2));
    assert_eq!(a.len(), 3 * 2 * PolicyKind::ALL.len());
    assert_eq!(a, b);
    // Paired design: every policy of a map starts from the same pose.
    for m in 0..3 {
        let starts: Vec<_> = a
            .iter()
            .filter(|r| r.map == m)
            .map(|r| r.outcome.detail.start)
            .collect();
        assert!(starts.windows(2).all(|w| w[0] == w[1]));
    }
}

#[test]
fn every_cell_of_an_open_map_is_reachable_and_ridges_are_not() {
    let s = setting();
    let start = GridPose {
        x: 3,
        y: 4,
        heading: 1,
    };
    let open = s.reachable_cells(start);
    assert_eq!(open.iter().filter(|r| **r).count(), s.config.cells());
    let rooms = setting_with(MarsConfig {
        world: studies::mars::WorldKind::Rooms,
        ..MarsConfig::default()
    });
    let (_, start, walls) = studies::mars::study_map_with_walls(&rooms, 3, 0);
    let walls = walls.unwrap();
    let mut walled = rooms.clone();
    walled.restrict_motions(|pose, motion| walls.allows(pose, motion));
    let reach = walled.reachable_cells(start);
    let free = (0..32 * 32)
        .filter(|&i: &i32| walls.free(i % 32, i / 32))
        .count();
    assert_eq!(reach.iter().filter(|r| **r).count(), free);
    for (i, r) in reach.iter().enumerate() {
        if *r {
            assert!(walls.free((i % 32) as i32, (i / 32) as i32));
        }
    }
}

#[test]
fn recognition_is_the_mean_belief_in_the_true_type_over_the_known_cells() {
    let s = setting();
    let mut belief = s.prior_belief();
    for (cell, reading) in [(10 * 32 + 10, 2), (20 * 32 + 3, 0), (5, 1)] {
        belief.update(
            &MarsObservation::Uv {
                cell: CellIndex(cell),
                reading,
            },
            &s.model,
            &s.footprints,
        );
    }
    let mut rng = PlanRng::seed_from_u64(5);
    let world = MarsWorld::generate(&s.config, &s.model, &mut rng);
    let truth = world.location_types();
    let cells = truth.len();
    let by_hand = |known: &dyn Fn(usize) -> bool| {
        let scored: Vec<f64> = (0..cells)
            .filter(|&i| known(i))
            .map(|i| belief.probabilities(i)[usize::from(truth[i])])
            .collect();
        scored.iter().sum::<f64>() / scored.len() as f64
    };
    let all = belief.recognition(truth);
    assert!((all - by_hand(&|_| true)).abs() < 1e-12, "{all}");
    // The score of the mission executive and of `dataset eval`, where the truth of some cells
    // is unknown: those cells are left out, not counted as wrong.
    let odd = |i: usize| i % 2 == 1;
    let part = belief.recognition_of((0..cells).map(|i| odd(i).then(|| usize::from(truth[i]))));
    assert!((part - by_hand(&odd)).abs() < 1e-12, "{part}");
    assert_eq!(
        belief.recognition_of(truth.iter().map(|&t| Some(usize::from(t)))),
        all
    );
    // The updated cells moved away from the prior, so the two subsets score differently.
    assert!((part - all).abs() > 1e-6, "{part} {all}");
}
