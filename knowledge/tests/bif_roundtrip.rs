//! Writing BIF back: reading the output gives the same network, and writing again the same text.

#![allow(clippy::unwrap_used, clippy::expect_used, clippy::needless_range_loop)]

use knowledge::{mars_network, write_bif, BayesNet};

#[test]
fn mars_network_round_trips_exactly() {
    let net = mars_network().unwrap();
    let text = write_bif(&net);
    let again = BayesNet::from_bif_str(&text, "written.bif").unwrap();
    assert_eq!(net, again);
    assert_eq!(text, write_bif(&again));
    // Properties survive, including on variables.
    let f1 = again.var("F1").unwrap();
    assert_eq!(again.variable(f1).properties, vec!["feature = circularity"]);
    assert!(again.properties()[0].starts_with("source = "));
}

#[test]
fn awkward_numbers_and_names_round_trip_bit_for_bit() {
    let third = 1.0 / 3.0;
    let net = BayesNet::builder("my network")
        .variable("A", &["a-1", "a.2", "a_3"])
        .variable("B", &["yes", "no"])
        .cpt("A", &[], vec![third, third, 1.0 - 2.0 * third])
        .cpt(
            "B",
            &["A"],
            vec![1e-300, 1.0 - 1e-300, 0.1 + 0.2, 1.0 - (0.1 + 0.2), 0.0, 1.0],
        )
        .build()
        .unwrap();
    let text = write_bif(&net);
    let again = BayesNet::from_bif_str(&text, "w.bif").unwrap();
    assert_eq!(again.name(), "my network");
    for id in net.ids() {
        let (a, b) = (&net.cpt(id).table, &again.cpt(id).table);
        assert!(a.iter().zip(b).all(|(x, y)| x.to_bits() == y.to_bits()));
    }
    assert_eq!(net, again);
}
