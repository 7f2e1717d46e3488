//! The MVP study: goal-constrained missions, the learned belief, the lawnmower construction.

#![allow(clippy::unwrap_used, clippy::expect_used, clippy::needless_range_loop)]

use knowledge::{mvp_network, Evidence};
use planning::MctsConfig;
use studies::mvp::{
    cell_joint, lawnmower_plan, mvp_map, run_mvp_mission, MvpAction, MvpConfig, MvpError,
    MvpPolicy, MvpPolicyKind, MvpSetting, CLASSES,
};

fn setting_with(config: MvpConfig) -> MvpSetting {
    MvpSetting::new(config, mvp_network().unwrap()).unwrap()
}

fn fast() -> MvpSetting {
    setting_with(MvpConfig {
        greedy_samples: 3,
        mcts: MctsConfig {
            iterations: 10,
            ..MctsConfig::default()
        },
        ..MvpConfig::default()
    })
}

#[test]
fn every_mission_ends_at_the_goal_within_budget() {
    let s = fast();
    for map in 0..2 {
        let world = mvp_map(&s, 3, map);
        for budget in [38u32, 39, 43, 60, 97] {
            for kind in MvpPolicyKind::ALL {
                let belief = s.prior_belief(None, None).unwrap();
                let mut policy = MvpPolicy::new(kind, &s, 7 + u64::from(budget));
                let out = run_mvp_mission(&s, &world, belief, budget, &mut policy, 1).unwrap();
                assert!(
                    out.spent <= budget,
                    "{kind:?} {budget}: spent {}",
                    out.spent
                );
                assert!(
                    out.at_goal,
                    "{kind:?} at budget {budget} ended at {:?}",
                    out.path.last()
                );
                assert_eq!(out.spent, out.moves + 5 * out.nss_readings);
                // Consecutive cells are neighbours or the same cell.
                for w in out.path.windows(2) {
                    let (a, b) = (w[0] as i32, w[1] as i32);
                    let d = (a % 20 - b % 20).abs() + (a / 20 - b / 20).abs();
                    assert!(d <= 1);
                }
            }
        }
    }
}

#[test]
fn an_unreachable_budget_is_refused_before_any_work() {
    let s = fast();
    assert_eq!(
        s.check_budget(37),
        Err(MvpError::Unreachable {
            budget: 37,
            needed: 38
        })
    );
    assert!(s.check_budget(38).is_ok());
    let bad = MvpConfig {
        start: [20, 0],
        ..MvpConfig::default()
    };
    assert!(MvpSetting::new(bad, mvp_network().unwrap()).is_err());
}

#[test]
fn the_fast_cell_joint_equals_the_engine() {
    let net = mvp_network().unwrap();
    let (t, w) = (net.var("T").unwrap(), net.var("W").unwrap());
    let theta = [0.7, 0.2, 0.1, 0.25, 0.5, 0.25, 0.05, 0.15, 0.8];
    let mut net2 = net.clone();
    net2.set_table(w, theta.to_vec()).unwrap();
    let lambda_t = [0.3f64, 1.0, 0.2];
    let lambda_w = [0.9, 0.1, 0.4];
    let mut e = Evidence::new();
    e.likelihood_index(&net2, t, &lambda_t).unwrap();
    e.likelihood_index(&net2, w, &lambda_w).unwrap();
    let exact = net2.joint_posterior(&[t, w], &e).unwrap().values;
    let prior = [(1.0f64 / 3.0).ln(); CLASSES];
    let fast = cell_joint(&prior, &lambda_t.map(f64::ln), &theta, &lambda_w);
    for k in 0..9 {
        assert!((fast[k] - exact[k]).abs() < 1e-12, "{fast:?} vs {exact:?}");
    }
}

#[test]
fn water_follows_terrain_with_the_configured_correlation() {
    let s = fast();
    let mut same = 0;
    let mut total = 0;
    for map in 0..20 {
        let world = mvp_map(&s, 9, map);
        for (t, w) in world.terrain().iter().zip(world.water()) {
            same += usize::from(t == w);
            total += 1;
        }
    }
    let share = same as f64 / total as f64;
    assert!((share - 0.85).abs() < 0.01, "{share}");
}

#[test]
fn readings_teach_the_robot_the_terrain_water_correlation() {
    // Reading NSS in many cells of a map moves E[theta] towards the true 0.85 diagonal.
    let s = fast();
    let world = mvp_map(&s, 2, 0);
    let mut belief = s.prior_belief(None, None).unwrap();
    let mut rng = <planning::PlanRng as rand::SeedableRng>::seed_from_u64(4);
    let kernel = planning::belief::SpatialKernel::new(planning::belief::KernelConfig {
        sigma_cells: 1.0,
        cutoff_cells: 0.0,
    })
    .unwrap();
    let zi = s.net.var("ZI").unwrap();
    let zs = s.net.var("ZS").unwrap();
    for cell in (0..400).step_by(3) {
        let z = world.observe_terrain(cell, &s.config, &mut rng);
        let ll: [f64; 3] = [0, 1, 2].map(|t| s.net.cpt(zi).table[t * 3 + usize::from(z)].ln());
        belief.observe_terrain(cell, &ll, &kernel).unwrap();
        let z = world.observe_water(cell, &s.config, &mut rng);
        let l: [f64; 3] = [0, 1, 2].map(|w| s.net.cpt(zs).table[w * 3 + usize::from(z)]);
        belief.observe_water(cell, &l).unwrap();
    }
    let theta = belief.theta();
    for t in 0..3 {
        for w in 0..3 {
            if w != t {
                assert!(theta[t * 3 + t] > theta[t * 3 + w] + 0.2, "{theta:?}");
            }
        }
    }
    let diagonal = (theta[0] + theta[4] + theta[8]) / 3.0;
    assert!(diagonal > 0.65, "{theta:?}");
    // Each observed cell contributes one family posterior: alpha sums to 9 + cells observed.
    let cells = (0..400).step_by(3).count() as f64;
    assert!((belief.alpha().iter().sum::<f64>() - (9.0 + cells)).abs() < 1e-9);
    // The recognition score is the mean belief in each cell's true water class, and what was
    // learned lifts it above the prior's.
    let water = world.water();
    let by_hand = (0..water.len())
        .map(|i| belief.water(i)[usize::from(water[i])])
        .sum::<f64>()
        / water.len() as f64;
    assert!((belief.recognition(water) - by_hand).abs() < 1e-12);
    let prior = s.prior_belief(None, None).unwrap().recognition(water);
    assert!(
        by_hand > prior + 0.01,
        "{by_hand} after reading, {prior} before"
    );
}

#[test]
fn lawnmower_spends_half_on_its_path_and_reads_at_uniform_intervals() {
    let s = fast();
    for budget in [60u32, 100, 140] {
        let plan = lawnmower_plan(&s, budget);
        let moves = plan
            .iter()
            .filter(|a| matches!(a, MvpAction::Move(_)))
            .count() as u32;
        let reads = plan.iter().filter(|a| **a == MvpAction::Nss).count() as u32;
        assert!(
            moves <= budget / 2 || moves == 38,
            "{budget}: {moves} moves"
        );
        assert_eq!(reads, (budget - moves) / 5, "{budget}");
        assert!(moves + 5 * reads <= budget);
        // Walk the plan: it ends at the goal.
        let (mut x, mut y) = (0i32, 0i32);
        for a in &plan {
            if let MvpAction::Move(d) = a {
                match d {
                    studies::mvp::Direction::North => y += 1,
                    studies::mvp::Direction::South => y -= 1,
                    studies::mvp::Direction::East => x += 1,
                    studies::mvp::Direction::West => x -= 1,
                }
                assert!((0..20).contains(&x) && (0..20).contains(&y));
            }
        }
        assert_eq!((x, y), (19, 19), "{budget}");
    }
    // At 140 the path may use 70 moves: the serpentine uses 68 or more of them (detours come in
    // pairs of moves), well beyond the direct 38.
    let plan = lawnmower_plan(&s, 140);
    let moves = plan
        .iter()
        .filter(|a| matches!(a, MvpAction::Move(_)))
        .count();
    assert!((68..=70).contains(&moves), "{moves}");
}

#[test]
fn a_terrain_prior_raises_the_belief_in_the_true_class() {
    let s = fast();
    let world = mvp_map(&s, 1, 0);
    let belief = s.prior_belief(Some((world.terrain(), 0.5)), None).unwrap();
    let j = belief.joint(0);
    let t = usize::from(world.terrain()[0]);
    let pt: f64 = (0..3).map(|w| j[t * 3 + w]).sum();
    assert!((pt - 0.5).abs() < 1e-12);
    assert!(s.prior_belief(Some((world.terrain(), 1.5)), None).is_err());
    assert!(s.prior_belief(None, Some((0, [1.0, -1.0, 1.0]))).is_err());
}

#[test]
fn the_gain_model_is_the_expectation_of_the_simulators_sampled_gains() {
    use planning::{GainModel, InfoDomain, PlanRng};
    use rand::SeedableRng;
    use studies::mvp::{Direction, MvpDomain};
    let s = fast();
    let world = mvp_map(&s, 3, 0);
    let mut belief = s.prior_belief(None, None).unwrap();
    // Some evidence first, so that learning moves the belief everywhere.
    for cell in [0usize, 1, 21] {
        let t = usize::from(world.terrain()[cell]);
        let ll = [0, 1, 2].map(|k| if k == t { 0.9f64.ln() } else { 0.05f64.ln() });
        belief.observe_terrain(cell, &ll, &s.kernel).unwrap();
        let lik = [0, 1, 2].map(|k| if k == t { 0.95 } else { 0.025 });
        belief.observe_water(cell, &lik).unwrap();
    }
    let domain = MvpDomain {
        setting: &s,
        belief: &belief,
        cell: 21,
        remaining: 80,
    };
    let sketch = domain.new_sketch();
    let mut sim = domain.new_sim();
    let mut rng = PlanRng::seed_from_u64(8);
    for action in [MvpAction::Nss, MvpAction::Move(Direction::North)] {
        let estimate = domain.estimate(&sketch, action).value;
        let n = 20000;
        let (mut total, mut squares) = (0.0, 0.0);
        for _ in 0..n {
            domain.reset(&mut sim);
            domain.step(&mut sim, action, &mut rng);
            let g = domain.gain(&mut sim);
            total += g;
            squares += g * g;
        }
        let sampled = total / f64::from(n);
        let se = ((squares / f64::from(n) - sampled * sampled).max(0.0) / f64::from(n)).sqrt();
        // Within four standard errors of the sampled mean, and the sampled mean is precise.
        assert!(
            (estimate - sampled).abs() < 4.0 * se && se < 0.05 * sampled.abs(),
            "{action:?}: estimate {estimate} against sampled {sampled} (se {se})"
        );
    }
}

#[test]
fn a_trial_replays_as_the_same_mission() {
    use studies::experiment::{run_trials, StudyPlan, TrialKey};
    use studies::mvp::{MvpPriors, MvpStudy};
    let s = fast();
    let study = MvpStudy::new(&s, MvpPriors::default());
    let plan = StudyPlan {
        maps: 2,
        budgets: vec![60],
        policies: vec![MvpPolicyKind::Greedy, MvpPolicyKind::Imcts],
        seed: 4,
    };
    let trials = run_trials(&study, &plan, &|| ()).unwrap();
    for t in &trials {
        let world = mvp_map(&s, plan.seed, t.map);
        let slot = plan.policies.iter().position(|p| *p == t.policy).unwrap();
        let key = TrialKey {
            map: t.map,
            budget: t.budget,
            policy: t.policy,
            slot,
            seed: plan.seed,
        };
        let mission = study.mission(&world, &key).unwrap();
        assert_eq!(
            mission.info_gain, t.outcome.info_gain,
            "{:?} map {}",
            t.policy, t.map
        );
        assert_eq!(mission.path.last(), Some(&s.goal_cell()));
        let stays = mission.path.windows(2).filter(|w| w[0] == w[1]).count();
        assert_eq!(stays as u32, mission.nss_readings);
    }
}

#[test]
fn the_learning_rule_decides_which_cells_teach_the_correlation() {
    use std::collections::HashSet;
    use studies::mvp::MvpLearning;
    for learning in [
        MvpLearning::EveryObservedCell,
        MvpLearning::SpectrometerCells,
    ] {
        let s = setting_with(MvpConfig {
            learning,
            greedy_samples: 3,
            ..MvpConfig::default()
        });
        let world = mvp_map(&s, 5, 0);
        let belief = s.prior_belief(None, None).unwrap();
        let mut policy = MvpPolicy::new(MvpPolicyKind::Greedy, &s, 1);
        let out = run_mvp_mission(&s, &world, belief, 100, &mut policy, 3).unwrap();
        // Every action observes the cell it ends in; a spectrometer reading stays in its cell.
        let observed: HashSet<usize> = out.path[1..].iter().copied().collect();
        let read: HashSet<usize> = out
            .path
            .windows(2)
            .filter(|w| w[0] == w[1])
            .map(|w| w[1])
            .collect();
        assert!(out.nss_readings > 0 && read.len() < observed.len());
        let teaching = match learning {
            MvpLearning::EveryObservedCell => observed.len(),
            MvpLearning::SpectrometerCells => read.len(),
        };
        // Each teaching cell adds one family posterior to the nine prior counts.
        let counts: f64 = out.belief.alpha().iter().sum();
        assert!(
            (counts - (9.0 + teaching as f64)).abs() < 1e-9,
            "{learning:?}: {counts} counts, {} cells observed, {} read",
            observed.len(),
            read.len()
        );
    }
}
