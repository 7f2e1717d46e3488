//! All marginals at once (the junction tree) against variable elimination one marginal at a
//! time, on random networks with random evidence; and inference that scales and stays safe:
//! long chains, wide networks whose naive table sizes overflow, tables above the limit, and
//! rows renormalised on load so that answers do not depend on the query.

#![allow(clippy::unwrap_used, clippy::expect_used, clippy::needless_range_loop)]

use knowledge::{
    BayesNet, BifErrorKind, Evidence, QueryError, VarId, MAX_TABLE_ENTRIES, MAX_TREE_ENTRIES,
};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

fn states(card: usize) -> Vec<String> {
    (0..card).map(|s| format!("s{s}")).collect()
}

/// A random row; with `zeros`, some entries are exactly zero (but never the whole row).
fn random_row(rng: &mut ChaCha8Rng, card: usize, zeros: bool) -> Vec<f64> {
    let mut row: Vec<f64> = (0..card)
        .map(|_| {
            if zeros && rng.random_bool(0.25) {
                0.0
            } else {
                rng.random_range(0.01..1.0)
            }
        })
        .collect();
    if row.iter().all(|&v| v == 0.0) {
        row[0] = 1.0;
    }
    let sum: f64 = row.iter().sum();
    row.iter_mut().for_each(|v| *v /= sum);
    row
}

/// A random DAG of `n` variables, each with up to `max_parents` earlier variables as parents.
fn random_net(rng: &mut ChaCha8Rng, n: usize, max_parents: usize, zeros: bool) -> BayesNet {
    let cards: Vec<usize> = (0..n).map(|_| rng.random_range(2..=4)).collect();
    let names: Vec<String> = (0..n).map(|i| format!("V{i}")).collect();
    let all_states: Vec<Vec<String>> = cards.iter().map(|&c| states(c)).collect();
    let mut b = BayesNet::builder("random");
    for (name, st) in names.iter().zip(&all_states) {
        let st: Vec<&str> = st.iter().map(String::as_str).collect();
        b = b.variable(name, &st);
    }
    for v in 0..n {
        let mut parents: Vec<usize> = Vec::new();
        if v > 0 {
            let k = rng.random_range(0..=max_parents.min(v));
            while parents.len() < k {
                let p = rng.random_range(0..v);
                if !parents.contains(&p) {
                    parents.push(p);
                }
            }
        }
        let rows: usize = parents.iter().map(|&p| cards[p]).product();
        let table: Vec<f64> = (0..rows)
            .flat_map(|_| random_row(rng, cards[v], zeros))
            .collect();
        let pnames: Vec<&str> = parents.iter().map(|&p| names[p].as_str()).collect();
        b = b.cpt(&names[v], &pnames, table);
    }
    b.build().unwrap()
}

fn random_evidence(rng: &mut ChaCha8Rng, net: &BayesNet) -> Evidence {
    let mut e = Evidence::new();
    for id in net.ids() {
        match rng.random_range(0..6) {
            0 => e.observe_index(id, rng.random_range(0..net.card(id))),
            1 => {
                let lik: Vec<f64> = (0..net.card(id))
                    .map(|_| rng.random_range(0.0..1.0))
                    .collect();
                e.likelihood_index(net, id, &lik).unwrap();
            }
            _ => {}
        }
    }
    e
}

#[test]
fn junction_tree_matches_variable_elimination_on_random_networks() {
    let mut rng = ChaCha8Rng::seed_from_u64(20_261_216);
    let (mut answered, mut impossible) = (0, 0);
    for case in 0..300 {
        let n = rng.random_range(2..=12);
        let net = random_net(&mut rng, n, 3, case % 3 == 0);
        let e = random_evidence(&mut rng, &net);
        // All variables, or a random subset (which prunes barren nodes).
        let targets: Vec<VarId> = if case % 2 == 0 {
            net.ids().collect()
        } else {
            net.ids().filter(|_| rng.random_bool(0.5)).collect()
        };
        let all = net.posteriors(&targets, &e);
        let one: Result<Vec<Vec<f64>>, QueryError> =
            targets.iter().map(|&t| net.posterior(t, &e)).collect();
        match (all, one) {
            (Ok(all), Ok(one)) => {
                answered += 1;
                for ((t, a), b) in targets.iter().zip(&all).zip(&one) {
                    assert_eq!(a.len(), net.card(*t));
                    let sum: f64 = a.iter().sum();
                    assert!((sum - 1.0).abs() < 1e-12, "case {case}: sum {sum}");
                    for (x, y) in a.iter().zip(b) {
                        assert!(
                            (x - y).abs() < 1e-9,
                            "case {case}, {}: junction tree {a:?}, elimination {b:?}",
                            net.variable(*t).name
                        );
                    }
                }
            }
            (
                Err(QueryError::ImpossibleEvidence { .. }),
                Err(QueryError::ImpossibleEvidence { .. }),
            ) => {
                impossible += 1;
            }
            // No targets: nothing to compare.
            (Ok(all), Err(_)) if all.is_empty() => {}
            (all, one) => panic!("case {case}: junction tree {all:?}, elimination {one:?}"),
        }
    }
    // Both outcomes must have been exercised for the comparison to mean something.
    assert!(answered > 100, "{answered} answered");
    assert!(impossible > 5, "{impossible} impossible");
}

/// A chain X0 -> X1 -> ... of binary variables with one transition matrix.
fn chain(n: usize) -> BayesNet {
    let mut b = BayesNet::builder("chain");
    let names: Vec<String> = (0..n).map(|i| format!("X{i}")).collect();
    for name in &names {
        b = b.variable(name, &["a", "b"]);
    }
    b = b.cpt(&names[0], &[], vec![0.3, 0.7]);
    for i in 1..n {
        b = b.cpt(
            &names[i],
            &[names[i - 1].as_str()],
            vec![0.9, 0.1, 0.2, 0.8],
        );
    }
    b.build().unwrap()
}

#[test]
fn all_marginals_of_a_long_chain_match_forward_propagation() {
    let n = 30_000;
    let net = chain(n);
    let targets: Vec<VarId> = net.ids().collect();
    let all = net.posteriors(&targets, &Evidence::new()).unwrap();
    let mut p = [0.3, 0.7];
    for (i, m) in all.iter().enumerate() {
        assert!((m[0] - p[0]).abs() < 1e-12, "X{i}: {m:?} vs {p:?}");
        p = [0.9 * p[0] + 0.2 * p[1], 0.1 * p[0] + 0.8 * p[1]];
    }
}

#[test]
fn a_long_chain_with_evidence_at_both_ends_neither_underflows_nor_disagrees() {
    // Products of 30,000 probabilities underflow f64; the messages are normalised as they go.
    let n = 30_000;
    let net = chain(n);
    let mut e = Evidence::new();
    e.observe(&net, "X0", "a").unwrap();
    e.observe(&net, &format!("X{}", n - 1), "b").unwrap();
    for i in (7..n).step_by(1000) {
        e.likelihood(&net, &format!("X{i}"), &[0.01, 0.02]).unwrap();
    }
    let targets: Vec<VarId> = net.ids().collect();
    let all = net.posteriors(&targets, &e).unwrap();
    assert_eq!(all[0], vec![1.0, 0.0]);
    assert_eq!(all[n - 1], vec![0.0, 1.0]);
    for i in [1, 7, 8, 15_000, n - 2] {
        let one = net.posterior(net.ids().nth(i).unwrap(), &e).unwrap();
        for (x, y) in all[i].iter().zip(&one) {
            assert!((x - y).abs() < 1e-9, "X{i}: {:?} vs {one:?}", all[i]);
        }
    }
}

#[test]
fn a_hub_whose_naive_weight_overflows_usize_is_eliminated_last() {
    // H with 70 binary children: eliminating H first would build 2^71 entries, a product that
    // wraps to zero in usize arithmetic. The leaves go first; every table stays tiny.
    let k = 70;
    let mut b =
        BayesNet::builder("hub")
            .variable("H", &["off", "on"])
            .cpt("H", &[], vec![0.4, 0.6]);
    for i in 0..k {
        let name = format!("C{i}");
        b = b
            .variable(&name, &["no", "yes"])
            .cpt(&name, &["H"], vec![0.8, 0.2, 0.3, 0.7]);
    }
    let net = b.build().unwrap();
    let mut e = Evidence::new();
    e.observe(&net, "C0", "yes").unwrap();
    e.observe(&net, "C1", "no").unwrap();
    let targets: Vec<VarId> = net.ids().collect();
    let all = net.posteriors(&targets, &e).unwrap();
    // P(H | C0 = yes, C1 = no) by hand.
    let (off, on) = (0.4 * 0.2 * 0.8, 0.6 * 0.7 * 0.3);
    let h_on = on / (off + on);
    assert!((all[0][1] - h_on).abs() < 1e-12, "{:?}", all[0]);
    let c_yes = (1.0 - h_on) * 0.2 + h_on * 0.7;
    assert!((all[5][1] - c_yes).abs() < 1e-12, "{:?}", all[5]);
    let one = net.posterior(net.var("H").unwrap(), &e).unwrap();
    assert!((one[1] - h_on).abs() < 1e-12);
}

#[test]
fn a_network_needing_a_clique_above_the_limit_is_refused_by_name() {
    // 30 binary roots, and a child of every pair: the moral graph is complete, so any exact
    // method needs a table of 2^30 entries.
    let roots = 30;
    let mut b = BayesNet::builder("dense");
    for i in 0..roots {
        let name = format!("R{i}");
        b = b
            .variable(&name, &["0", "1"])
            .cpt(&name, &[], vec![0.5, 0.5]);
    }
    for i in 0..roots {
        for j in i + 1..roots {
            let (name, pi, pj) = (format!("C{i}_{j}"), format!("R{i}"), format!("R{j}"));
            b = b.variable(&name, &["0", "1"]).cpt(
                &name,
                &[pi.as_str(), pj.as_str()],
                vec![0.5; 8],
            );
        }
    }
    let net = b.build().unwrap();
    // Evidence on every child keeps every node relevant.
    let mut e = Evidence::new();
    for i in 0..roots {
        for j in i + 1..roots {
            e.observe(&net, &format!("C{i}_{j}"), "1").unwrap();
        }
    }
    let targets: Vec<VarId> = net.ids().collect();
    for result in [
        net.posteriors(&targets, &e).map(|_| ()),
        net.posterior(targets[0], &e).map(|_| ()),
    ] {
        match result {
            Err(QueryError::TooLarge { network, limit, .. }) => {
                assert_eq!(network, "dense");
                assert_eq!(limit, MAX_TABLE_ENTRIES);
            }
            other => panic!("{other:?}"),
        }
    }
    let err = net.posteriors(&targets, &e).unwrap_err().to_string();
    assert!(
        err.contains("network `dense`") && err.contains("134217728"),
        "{err}"
    );
}

fn wide_cpt_bif(parents: usize) -> String {
    let mut text = String::from("network wide {}\n");
    for i in 0..=parents {
        text.push_str(&format!(
            "variable P{i} {{ type discrete [ 2 ] {{ a, b }}; }}\n"
        ));
    }
    let names: Vec<String> = (1..=parents).map(|i| format!("P{i}")).collect();
    text.push_str(&format!(
        "probability ( P0 | {} ) {{\n  default 0.5, 0.5;\n}}\n",
        names.join(", ")
    ));
    for name in &names {
        text.push_str(&format!("probability ( {name} ) {{ table 0.5, 0.5; }}\n"));
    }
    text
}

#[test]
fn a_cpt_whose_size_overflows_or_exceeds_the_limit_is_refused_at_its_line() {
    // 64 binary parents and a binary child: 2^65 entries (overflows u64); 40 parents: 2^41.
    for (parents, entries) in [(64, None), (40, Some(1u64 << 41))] {
        let err = BayesNet::from_bif_str(&wide_cpt_bif(parents), "wide.bif").unwrap_err();
        assert_eq!(err.spot.line, parents + 3, "{err}");
        assert_eq!(err.spot.node.as_deref(), Some("P0"));
        match &err.kind {
            BifErrorKind::TableTooLarge {
                entries: e, limit, ..
            } => {
                assert_eq!(*e, entries);
                assert_eq!(*limit, MAX_TABLE_ENTRIES);
            }
            other => panic!("{other:?}"),
        }
        assert!(
            err.to_string()
                .starts_with(&format!("wide.bif:{}", parents + 3)),
            "{err}"
        );
    }
    // 16 parents: 2^17 entries, within the limit, still reads.
    let net = BayesNet::from_bif_str(&wide_cpt_bif(16), "wide.bif").unwrap();
    assert_eq!(net.cpt(net.var("P0").unwrap()).table.len(), 1 << 17);
}

#[test]
fn rows_within_tolerance_are_renormalised_so_answers_do_not_depend_on_the_query() {
    let text = "network thirds {}\n\
        variable A { type discrete [ 3 ] { a, b, c }; }\n\
        variable B { type discrete [ 2 ] { x, y }; }\n\
        variable C { type discrete [ 3 ] { p, q, r }; }\n\
        probability ( A ) { table 0.3333333, 0.3333333, 0.3333333; }\n\
        probability ( B | A ) { (a) 0.5, 0.5; (b) 0.2, 0.8; (c) 0.9, 0.1; }\n\
        probability ( C | B ) { (x) 0.3333333, 0.3333333, 0.3333333; (y) 0.2, 0.3, 0.5; }\n";
    let net = BayesNet::from_bif_str(text, "thirds.bif").unwrap();
    let (a, b, c) = (
        net.var("A").unwrap(),
        net.var("B").unwrap(),
        net.var("C").unwrap(),
    );
    assert_eq!(net.renormalised(), &[(a, 1), (c, 1)]);
    let row_sum: f64 = net.cpt(a).table.iter().sum();
    assert!((row_sum - 1.0).abs() <= 3.0 * f64::EPSILON);
    // Written and read back, the rescaled rows are kept bit for bit and not rescaled again.
    let again = BayesNet::from_bif_str(&knowledge::write_bif(&net), "again.bif").unwrap();
    assert_eq!(again, net);
    assert!(again.renormalised().is_empty());
    // B alone prunes C (barren); B with C keeps it. Before renormalisation these differed by
    // about 1e-7.
    let e = Evidence::new();
    let alone = net.posterior(b, &e).unwrap();
    let with_c = net.posteriors(&[b, c], &e).unwrap();
    let with_all = net.posteriors(&[a, b, c], &e).unwrap();
    for s in 0..2 {
        assert!((alone[s] - with_c[0][s]).abs() < 1e-15);
        assert!((alone[s] - with_all[1][s]).abs() < 1e-15);
    }
    let mut e = Evidence::new();
    e.observe(&net, "B", "y").unwrap();
    let p = net.evidence_probability(&e).unwrap();
    assert!((p - (0.5 + 0.8 + 0.1) / 3.0).abs() < 1e-15, "{p}");
}

#[test]
fn a_junction_tree_above_the_total_limit_is_refused_before_allocating() {
    // Two components, each 27 binary roots with a child of every pair: every clique fits the
    // table limit (at most 2^27 entries), all of them together (about 2^29) do not.
    let mut b = BayesNet::builder("two-dense");
    let roots = 27;
    for part in 0..2 {
        for i in 0..roots {
            let name = format!("R{part}_{i}");
            b = b
                .variable(&name, &["0", "1"])
                .cpt(&name, &[], vec![0.5, 0.5]);
        }
        for i in 0..roots {
            for j in i + 1..roots {
                let (name, pi, pj) = (
                    format!("C{part}_{i}_{j}"),
                    format!("R{part}_{i}"),
                    format!("R{part}_{j}"),
                );
                b = b.variable(&name, &["0", "1"]).cpt(
                    &name,
                    &[pi.as_str(), pj.as_str()],
                    vec![0.5; 8],
                );
            }
        }
    }
    let net = b.build().unwrap();
    let targets: Vec<VarId> = net.ids().collect();
    match net.posteriors(&targets, &Evidence::new()) {
        Err(QueryError::TreeTooLarge {
            network,
            limit,
            entries,
        }) => {
            assert_eq!(network, "two-dense");
            assert_eq!(limit, MAX_TREE_ENTRIES);
            assert!(entries > MAX_TREE_ENTRIES as u64);
        }
        other => panic!("{other:?}"),
    }
}
