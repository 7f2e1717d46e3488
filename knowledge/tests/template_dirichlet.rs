//! The planning fast path (likelihood messages to the root) agrees with exact inference, and
//! Dirichlet rows follow the conjugate update of the paper's Sec. VII-C.

#![allow(clippy::unwrap_used, clippy::expect_used, clippy::needless_range_loop)]

use knowledge::{
    mars_network, BayesNet, DirichletCpt, DirichletError, Evidence, LikelihoodTemplate, QueryError,
};

fn normalise(v: &mut [f64]) {
    let s: f64 = v.iter().sum();
    v.iter_mut().for_each(|x| *x /= s);
}

#[test]
fn root_message_times_prior_is_the_exact_posterior() {
    let net = mars_network().unwrap();
    let l = net.var("L").unwrap();
    let template = LikelihoodTemplate::compile(&net, l).unwrap();
    assert_eq!(template.len(), 10);
    let mut state = template.state();
    type Case<'a> = (&'a [(&'a str, &'a str)], &'a [(&'a str, [f64; 3])]);
    let cases: &[Case] = &[
        (&[], &[]),
        (&[("U", "high")], &[]),
        (&[("Z1", "high"), ("Z2", "low"), ("U", "medium")], &[]),
        (
            &[("Z3", "medium")],
            &[("F1", [0.2, 0.5, 0.9]), ("B", [1.0, 0.1, 0.1])],
        ),
        (&[("R", "basalt"), ("Z2", "high")], &[]),
    ];
    for (hard, soft) in cases {
        let mut e = Evidence::new();
        template.clear(&mut state);
        for (var, s) in *hard {
            e.observe(&net, var, s).unwrap();
            let id = net.var(var).unwrap();
            let node = template.node(id).unwrap();
            let idx = net.variable(id).state_index(s).unwrap();
            template.observe(&mut state, node, idx);
        }
        for (var, lik) in *soft {
            e.likelihood(&net, var, lik).unwrap();
            let node = template.node(net.var(var).unwrap()).unwrap();
            template.likelihood(&mut state, node, lik);
        }
        let mut msg = [0.0; 3];
        template.root_message(&mut state, &mut msg);
        let mut belief: Vec<f64> = net
            .cpt(l)
            .table
            .iter()
            .zip(&msg)
            .map(|(p, m)| p * m)
            .collect();
        normalise(&mut belief);
        let exact = net.posterior(l, &e).unwrap();
        for (a, b) in belief.iter().zip(&exact) {
            assert!((a - b).abs() < 1e-12, "{hard:?}: {belief:?} vs {exact:?}");
        }
    }
}

#[test]
fn recursive_updates_equal_one_batch_update() {
    // Two rocks seen in one cell: multiplying their messages into the belief one at a time gives
    // the posterior of the network with two copies of the rock subtree.
    let net = mars_network().unwrap();
    let l = net.var("L").unwrap();
    let template = LikelihoodTemplate::compile(&net, l).unwrap();
    let mut state = template.state();
    let z1 = template.node(net.var("Z1").unwrap()).unwrap();
    let z3 = template.node(net.var("Z3").unwrap()).unwrap();
    let mut belief = net.cpt(l).table.clone();
    let mut msg = [0.0; 3];
    for (s1, s3) in [(2, 1), (2, 2)] {
        template.clear(&mut state);
        template.observe(&mut state, z1, s1);
        template.observe(&mut state, z3, s3);
        template.root_message(&mut state, &mut msg);
        belief.iter_mut().zip(&msg).for_each(|(b, m)| *b *= m);
        normalise(&mut belief);
    }
    // Hand-built two-rock network: L -> R1 -> (F1a, F3a), L -> R2 -> (F1b, F3b).
    let r = net.cpt(net.var("R").unwrap()).table.clone();
    let f1 = net.cpt(net.var("F1").unwrap()).table.clone();
    let f3 = net.cpt(net.var("F3").unwrap()).table.clone();
    let z = net.cpt(net.var("Z1").unwrap()).table.clone();
    let s = ["a", "b", "c"];
    let mut b = BayesNet::builder("two rocks").variable("L", &s);
    for k in ["1", "2"] {
        for v in ["R", "Fa", "Fc", "Za", "Zc"] {
            b = b.variable(&format!("{v}{k}"), &s);
        }
    }
    b = b.cpt("L", &[], net.cpt(l).table.clone());
    for k in ["1", "2"] {
        let name = |v: &str| format!("{v}{k}");
        b = b
            .cpt(&name("R"), &["L"], r.clone())
            .cpt(&name("Fa"), &[&name("R")], f1.clone())
            .cpt(&name("Fc"), &[&name("R")], f3.clone())
            .cpt(&name("Za"), &[&name("Fa")], z.clone())
            .cpt(&name("Zc"), &[&name("Fc")], z.clone());
    }
    let two = b.build().unwrap();
    let mut e = Evidence::new();
    for (var, st) in [("Za1", "c"), ("Zc1", "b"), ("Za2", "c"), ("Zc2", "c")] {
        e.observe(&two, var, st).unwrap();
    }
    let exact = two.posterior(two.var("L").unwrap(), &e).unwrap();
    for (a, b) in belief.iter().zip(&exact) {
        assert!((a - b).abs() < 1e-12, "{belief:?} vs {exact:?}");
    }
}

#[test]
fn template_refuses_nodes_with_two_parents() {
    let net = BayesNet::builder("v")
        .variable("A", &["x", "y"])
        .variable("B", &["x", "y"])
        .variable("C", &["x", "y"])
        .cpt("A", &[], vec![0.5, 0.5])
        .cpt("B", &["A"], vec![0.5, 0.5, 0.5, 0.5])
        .cpt("C", &["A", "B"], vec![0.5; 8])
        .build()
        .unwrap();
    let err = LikelihoodTemplate::compile(&net, net.var("A").unwrap()).unwrap_err();
    assert!(
        matches!(err, QueryError::NotATree { ref node, .. } if node == "C"),
        "{err}"
    );
}

#[test]
fn dirichlet_expectation_and_conjugate_update() {
    let mut d = DirichletCpt::uniform(3, 3, 1.0).unwrap();
    assert!((d.expected(1, 2) - 1.0 / 3.0).abs() < 1e-15);
    // A certain observation (T = 0, W = 2) adds one count.
    let mut post = vec![0.0; 9];
    post[2] = 1.0;
    d.update(&post).unwrap();
    assert!((d.expected(0, 2) - 0.5).abs() < 1e-15);
    assert!((d.expected(0, 0) - 0.25).abs() < 1e-15);
    assert!((d.expected(1, 0) - 1.0 / 3.0).abs() < 1e-15);
    let table = d.expectation();
    assert!((table[0..3].iter().sum::<f64>() - 1.0).abs() < 1e-15);
    assert!(matches!(
        DirichletCpt::from_alpha(1, 3, vec![1.0, 0.0, 2.0]),
        Err(DirichletError::NonPositive { state: 1, .. })
    ));
    assert!(matches!(
        DirichletCpt::from_alpha(1, 3, vec![1.0, 2.0]),
        Err(DirichletError::Arity {
            expected: 3,
            found: 2
        })
    ));
}

#[test]
fn dirichlet_learning_on_a_network_adds_the_family_posterior() {
    // T -> W -> ZS, T -> ZI: the MVP model of Fig. 10 with theta = E[Dirichlet].
    let s = ["c0", "c1", "c2"];
    let noisy = |d: f64| {
        let o = (1.0 - d) / 2.0;
        vec![d, o, o, o, d, o, o, o, d]
    };
    let mut net = BayesNet::builder("mvp")
        .variable("T", &s)
        .variable("W", &s)
        .variable("ZI", &s)
        .variable("ZS", &s)
        .cpt("T", &[], vec![1.0 / 3.0, 1.0 / 3.0, 1.0 / 3.0])
        .cpt("W", &["T"], vec![1.0 / 3.0; 9])
        .cpt("ZI", &["T"], noisy(0.9))
        .cpt("ZS", &["W"], noisy(0.95))
        .build()
        .unwrap();
    let (t, w) = (net.var("T").unwrap(), net.var("W").unwrap());
    let mut d = DirichletCpt::uniform(3, 3, 1.0).unwrap();
    let mut e = Evidence::new();
    e.observe(&net, "ZI", "c0").unwrap();
    e.observe(&net, "ZS", "c2").unwrap();
    let family = d.learn(&mut net, w, &e).unwrap();
    let expect = net.joint_posterior(&[t, w], &e).unwrap().values;
    assert_eq!(family, expect);
    assert!((d.alpha().iter().sum::<f64>() - 10.0).abs() < 1e-12);
    // P(T = c0, W = c2 | Z) is the largest entry: the counts move toward that pairing.
    let best = (0..9)
        .max_by(|&a, &b| family[a].total_cmp(&family[b]))
        .unwrap();
    assert_eq!(best, 2);
    assert!(d.expected(0, 2) > 1.0 / 3.0);
}
