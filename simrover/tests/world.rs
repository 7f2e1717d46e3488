//! The laid-out lab: determinism, rocks, regions, obstacles and the occupancy grid.

#![allow(clippy::unwrap_used, clippy::expect_used, clippy::needless_range_loop)]

use rand::SeedableRng;
use simrover::{LocationType, MarsLab, ObstacleKind, RockKind, SimConfig};

fn lab(seed: u64) -> MarsLab {
    MarsLab::new(SimConfig::default(), seed).unwrap()
}

#[test]
fn the_same_seed_lays_out_the_same_lab_and_another_seed_does_not() {
    let (a, b, c) = (lab(5), lab(5), lab(6));
    assert_eq!(a.rocks(), b.rocks());
    assert_eq!(a.obstacles(), b.obstacles());
    assert_eq!(a.location_grid(), b.location_grid());
    assert_eq!(a.true_pose(), b.true_pose());
    assert_ne!(a.rocks()[0].centre_m, c.rocks()[0].centre_m);
    assert_ne!(a.location_grid(), c.location_grid());
}

#[test]
fn rocks_sit_on_the_2cm_grid_with_the_configured_density_and_features() {
    let lab = lab(2);
    let config = SimConfig::default();
    let (w, h) = lab.arena_m();
    let n = lab.rocks().len() as f64;
    // Rejected placements (overlaps, obstacles) cost a little of the target density.
    let target = config.rocks.density_per_m2 * w * h;
    assert!(n > 0.9 * target && n <= target, "{n} of {target}");
    let t = &config.rocks.thresholds;
    let mut valuable = 0;
    for rock in lab.rocks() {
        for c in [rock.centre_m.0, rock.centre_m.1] {
            let cells = c / 0.02 - 0.5;
            assert!((cells - cells.round()).abs() < 1e-6, "{c}");
        }
        assert_eq!(lab.rock(rock.id), Some(rock));
        let f = &rock.features;
        assert_eq!(t.levels(f.circularity, f.area_m2, f.colour), rock.levels);
        let luma =
            0.299 * rock.albedo_rgb[0] + 0.587 * rock.albedo_rgb[1] + 0.114 * rock.albedo_rgb[2];
        assert!((luma - rock.features.colour).abs() < 1e-9);
        // A few centimetres across.
        assert!(
            rock.radius_m > 0.005 && rock.radius_m < 0.06,
            "{}",
            rock.radius_m
        );
        assert_eq!(
            lab.location_at(rock.centre_m.0, rock.centre_m.1),
            Some(rock.location)
        );
        valuable += usize::from(rock.valuable);
    }
    let fraction = SimConfig::default().rocks.valuable_fraction;
    assert_eq!(valuable, (fraction * n).round() as usize);
}

#[test]
fn rocks_keep_clear_of_each_other_and_of_obstacles() {
    let lab = lab(3);
    let rocks = lab.rocks();
    for r in rocks {
        let near = lab.rocks_in(
            r.centre_m.0 - 0.15,
            r.centre_m.1 - 0.15,
            r.centre_m.0 + 0.15,
            r.centre_m.1 + 0.15,
        );
        for id in near {
            if id == r.id {
                continue;
            }
            let o = lab.rock(id).unwrap();
            let d = (o.centre_m.0 - r.centre_m.0).hypot(o.centre_m.1 - r.centre_m.1);
            assert!(
                d >= o.radius_m + r.radius_m,
                "rocks {:?} and {:?}",
                r.id,
                o.id
            );
        }
    }
}

#[test]
fn every_location_type_covers_a_real_share_of_the_lab() {
    for seed in 0..5 {
        let lab = lab(seed);
        let f = lab.location_grid().fractions();
        assert!((f.iter().sum::<f64>() - 1.0).abs() < 1e-9);
        for (i, share) in f.iter().enumerate() {
            assert!(
                *share > 0.08,
                "seed {seed}: {:?} covers {share}",
                LocationType::ALL[i]
            );
        }
    }
}

#[test]
fn the_occupancy_grid_covers_every_obstacle_and_little_else() {
    let lab = lab(4);
    let grid = lab.occupancy();
    assert_eq!((grid.width, grid.height), (400, 140));
    for o in lab.obstacles() {
        for &(x, y) in &o.outline_m {
            // Vertices nudged inwards, towards the obstacle's centre.
            let (cx, cy) = o
                .outline_m
                .iter()
                .fold((0.0, 0.0), |a, p| (a.0 + p.0, a.1 + p.1));
            let k = o.outline_m.len() as f64;
            let (cx, cy) = (cx / k, cy / k);
            let (px, py) = (x + 0.01 * (cx - x).signum(), y + 0.01 * (cy - y).signum());
            assert!(grid.is_occupied_at(px, py), "{:?} at ({px}, {py})", o.kind);
        }
    }
    // Walls (0.1 m) around a 20 x 7 m arena, 5 supports, 10 large rocks: about 5-15 %.
    let f = grid.occupied_fraction();
    assert!(f > 0.04 && f < 0.15, "{f}");
    assert_eq!(
        lab.obstacles()
            .iter()
            .filter(|o| o.kind == ObstacleKind::Wall)
            .count(),
        4
    );
    assert_eq!(
        lab.obstacles()
            .iter()
            .filter(|o| o.kind == ObstacleKind::LargeRock)
            .count(),
        10
    );
    // The open middle of a free cell far from everything is free.
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(1);
    let pose = lab.sample_free_pose(&mut rng, 0.5).unwrap();
    assert!(!grid.is_occupied_at(pose.x_m, pose.y_m));
}

#[test]
fn the_lab_holds_rock_kinds_the_network_does_not_model() {
    let lab = lab(7);
    let unmodelled = lab
        .rocks()
        .iter()
        .filter(|r| r.kind.network_state().is_none())
        .count() as f64
        / lab.rocks().len() as f64;
    // About 12 % by the default mix, depending on the regions' shares.
    assert!(unmodelled > 0.07 && unmodelled < 0.17, "{unmodelled}");
    assert!(lab.rocks().iter().any(|r| r.kind == RockKind::Quartz));
    assert!(lab.rocks().iter().any(|r| r.kind == RockKind::Scoria));
}
