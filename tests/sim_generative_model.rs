//! The simulated Mars Lab generates rocks and powder from distributions close to, but not the
//! same as, the Mars knowledge network's CPTs (the rover experiment's "approximately counted"
//! network), and the lab it lays out follows its own configuration.

#![allow(clippy::unwrap_used, clippy::expect_used, clippy::needless_range_loop)]

use knowledge::mars_network;
use simrover::{Level, LocationType, MarsLab, RockKind, SimConfig};

/// Row `parent` of a variable's CPT in the network.
fn row(name: &str, parent: usize) -> Vec<f64> {
    let net = mars_network().unwrap();
    let id = net.var(name).unwrap();
    net.cpt(id).table[parent * 3..parent * 3 + 3].to_vec()
}

/// The generative model's rows: (network row, simulator row) pairs of every compared CPT.
fn compared_rows(config: &SimConfig) -> Vec<(String, Vec<f64>, Vec<f64>)> {
    let mut rows = Vec::new();
    for l in LocationType::ALL {
        let model = config.locations.get(l);
        // P(R | L) over the modelled kinds, renormalised (the network knows no other kind).
        let w = model.rock_kinds.as_array();
        let modelled: f64 = w[..3].iter().sum();
        let sim: Vec<f64> = w[..3].iter().map(|v| v / modelled).collect();
        rows.push((format!("R | {}", l.name()), row("R", l.index()), sim));
        rows.push((
            format!("B | {}", l.name()),
            row("B", l.index()),
            model.powder.to_vec(),
        ));
    }
    for kind in [
        RockKind::Sandstone,
        RockKind::Basalt,
        RockKind::Conglomerate,
    ] {
        let m = config.kinds.get(kind);
        let r = kind.network_state().unwrap();
        rows.push((
            format!("F1 | {}", kind.name()),
            row("F1", r),
            m.circularity.to_vec(),
        ));
        rows.push((
            format!("F2 | {}", kind.name()),
            row("F2", r),
            m.size.to_vec(),
        ));
        rows.push((
            format!("F3 | {}", kind.name()),
            row("F3", r),
            m.colour.to_vec(),
        ));
    }
    rows
}

#[test]
fn the_default_generative_model_is_close_to_but_not_the_network() {
    let config = SimConfig::default();
    let mut largest: f64 = 0.0;
    for (name, net, sim) in compared_rows(&config) {
        // Same typical state in every row: the network is right about what is typical ...
        let argmax = |v: &[f64]| (0..3).max_by(|&a, &b| v[a].total_cmp(&v[b])).unwrap();
        assert_eq!(argmax(&net), argmax(&sim), "{name}: {net:?} vs {sim:?}");
        for k in 0..3 {
            let d = (net[k] - sim[k]).abs();
            assert!(d <= 0.1, "{name}: {net:?} vs {sim:?}");
            largest = largest.max(d);
        }
        // ... but no row is copied.
        assert!(
            (0..3).any(|k| (net[k] - sim[k]).abs() > 0.01),
            "{name}: {net:?} is the network's row"
        );
    }
    assert!(largest > 0.05, "{largest}");
    // About one rock in eight is of a kind the network does not model.
    for l in LocationType::ALL {
        let w = config.locations.get(l).rock_kinds.as_array();
        let unmodelled = (w[3] + w[4]) / w.iter().sum::<f64>();
        assert!(
            unmodelled > 0.08 && unmodelled < 0.16,
            "{}: {unmodelled}",
            l.name()
        );
    }
}

#[test]
fn a_laid_out_lab_follows_its_generative_model() {
    let config = SimConfig::default();
    let mut kind_counts = [[0usize; 5]; 3];
    let mut circularity_counts = [[0usize; 3]; 5];
    let mut powder_counts = [[0usize; 3]; 3];
    for seed in 0..3 {
        let lab = MarsLab::new(config.clone(), seed).unwrap();
        for rock in lab.rocks() {
            kind_counts[rock.location.index()][rock.kind.index()] += 1;
            circularity_counts[rock.kind.index()][rock.levels.circularity.index()] += 1;
        }
        // Powder levels, sampled on a 10 cm lattice.
        let (w, h) = lab.arena_m();
        for i in 0..(w * 10.0) as usize {
            for j in 0..(h * 10.0) as usize {
                let (x, y) = (i as f64 / 10.0 + 0.05, j as f64 / 10.0 + 0.05);
                let l = lab.location_at(x, y).unwrap();
                let p = lab.powder_at(x, y).unwrap();
                powder_counts[l.index()][p.level.index()] += 1;
            }
        }
    }
    for l in LocationType::ALL {
        let counts = kind_counts[l.index()];
        let n: usize = counts.iter().sum();
        let w = config.locations.get(l).rock_kinds.as_array();
        let total: f64 = w.iter().sum();
        for k in 0..5 {
            let share = counts[k] as f64 / n as f64;
            // Thousands of rocks per type: 3 standard errors are under 0.03.
            assert!(
                (share - w[k] / total).abs() < 0.03,
                "{} {k}: {share}",
                l.name()
            );
        }
        let p = powder_counts[l.index()];
        let n: usize = p.iter().sum();
        for level in Level::ALL {
            let share = p[level.index()] as f64 / n as f64;
            let expected = config.locations.get(l).powder[level.index()];
            // Powder patches are 0.5 m: few hundred patches per type, so a looser bound.
            assert!(
                (share - expected).abs() < 0.12,
                "{} {level:?}: {share}",
                l.name()
            );
        }
    }
    for kind in RockKind::ALL {
        let counts = circularity_counts[kind.index()];
        let n: usize = counts.iter().sum();
        for level in Level::ALL {
            let share = counts[level.index()] as f64 / n as f64;
            let expected = config.kinds.get(kind).circularity[level.index()];
            let se = (expected * (1.0 - expected) / n as f64).sqrt();
            assert!(
                (share - expected).abs() < 4.0 * se + 0.01,
                "{kind:?} {level:?}: {share}"
            );
        }
    }
}
