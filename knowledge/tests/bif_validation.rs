//! Malformed and inconsistent BIF files: each gives an error naming the file, the line and the
//! node, never a panic.

#![allow(clippy::unwrap_used, clippy::expect_used, clippy::needless_range_loop)]

use knowledge::{BayesNet, BifErrorKind};

/// A valid two-node network to break in one place at a time.
const GOOD: &str = "network test {\n}\n\
variable A {\n  type discrete [ 2 ] { a0, a1 };\n}\n\
variable B {\n  type discrete [ 3 ] { b0, b1, b2 };\n}\n\
probability ( A ) {\n  table 0.4, 0.6;\n}\n\
probability ( B | A ) {\n  (a0) 0.2, 0.3, 0.5;\n  (a1) 0.1, 0.1, 0.8;\n}\n";

fn error_of(text: &str) -> knowledge::BifError {
    match BayesNet::from_bif_str(text, "broken.bif") {
        Ok(_) => panic!("expected an error for:\n{text}"),
        Err(e) => e,
    }
}

#[test]
fn the_good_network_parses() {
    let net = BayesNet::from_bif_str(GOOD, "good.bif").unwrap();
    assert_eq!(net.len(), 2);
    let b = net.var("B").unwrap();
    assert_eq!(net.cpt(b).table, vec![0.2, 0.3, 0.5, 0.1, 0.1, 0.8]);
}

#[test]
fn unknown_parent_names_parent_node_and_line() {
    let err = error_of(&GOOD.replace("( B | A )", "( B | C )"));
    assert_eq!(err.kind, BifErrorKind::UnknownParent("C".into()));
    assert_eq!(err.spot.line, 12);
    assert_eq!(err.spot.node.as_deref(), Some("B"));
    assert_eq!(
        err.to_string(),
        "broken.bif:12: node `B`: unknown parent `C`"
    );
}

#[test]
fn unknown_state_in_a_row() {
    let err = error_of(&GOOD.replace("(a1) 0.1", "(a2) 0.1"));
    assert_eq!(
        err.kind,
        BifErrorKind::UnknownState {
            parent: "A".into(),
            state: "a2".into()
        }
    );
    assert_eq!(err.spot.line, 14);
}

#[test]
fn row_that_does_not_sum_to_one() {
    let err = error_of(&GOOD.replace("0.1, 0.1, 0.8", "0.1, 0.1, 0.7"));
    assert!(
        matches!(err.kind, BifErrorKind::RowSum { ref what, sum } if what == "row (a1)" && (sum - 0.9).abs() < 1e-12)
    );
    assert_eq!(err.spot.line, 14);
    assert_eq!(err.spot.node.as_deref(), Some("B"));
}

#[test]
fn a_row_within_tolerance_is_accepted_and_just_outside_is_not() {
    assert!(BayesNet::from_bif_str(&GOOD.replace("0.4, 0.6", "0.4, 0.6000005"), "x").is_ok());
    let err = error_of(&GOOD.replace("0.4, 0.6", "0.4, 0.600002"));
    assert!(matches!(err.kind, BifErrorKind::RowSum { .. }));
    assert_eq!(err.spot.line, 10);
}

#[test]
fn wrong_number_of_probabilities() {
    let err = error_of(&GOOD.replace("(a0) 0.2, 0.3, 0.5", "(a0) 0.5, 0.5"));
    assert_eq!(
        err.kind,
        BifErrorKind::WrongProbabilityCount {
            what: "row (a0)".into(),
            expected: 3,
            found: 2
        }
    );
    assert_eq!(err.spot.line, 13);
    let err = error_of(&GOOD.replace("table 0.4, 0.6", "table 0.4, 0.3, 0.3"));
    assert!(matches!(
        err.kind,
        BifErrorKind::WrongProbabilityCount {
            expected: 2,
            found: 3,
            ..
        }
    ));
}

#[test]
fn negative_probability() {
    let err = error_of(&GOOD.replace("0.2, 0.3, 0.5", "-0.2, 0.7, 0.5"));
    assert!(matches!(err.kind, BifErrorKind::InvalidProbability { value, .. } if value == -0.2));
}

#[test]
fn directed_cycle_is_named_along_its_arrows() {
    let text = GOOD.replace(
        "probability ( A ) {\n  table 0.4, 0.6;\n}",
        "probability ( A | B ) {\n  (b0) 0.4, 0.6;\n  (b1) 0.4, 0.6;\n  (b2) 0.4, 0.6;\n}",
    );
    let err = error_of(&text);
    match &err.kind {
        BifErrorKind::Cycle(path) => {
            assert_eq!(path.first(), path.last());
            assert_eq!(path.len(), 3, "{path:?}");
            assert!(path.contains(&"A".to_string()) && path.contains(&"B".to_string()));
        }
        other => panic!("expected a cycle, got {other:?}"),
    }
    assert!(err.spot.line > 0);
}

#[test]
fn three_node_cycle_order_follows_edges() {
    let text = "variable X { type discrete[2] {0, 1}; }\nvariable Y { type discrete[2] {0, 1}; }\nvariable W { type discrete[2] {0, 1}; }\n\
probability (X | W) { (0) 0.5, 0.5; (1) 0.5, 0.5; }\n\
probability (Y | X) { (0) 0.5, 0.5; (1) 0.5, 0.5; }\n\
probability (W | Y) { (0) 0.5, 0.5; (1) 0.5, 0.5; }\n";
    let err = error_of(text);
    let BifErrorKind::Cycle(path) = &err.kind else {
        panic!("{err}")
    };
    // Every consecutive pair must be an edge parent -> child of the file.
    let edges = [("W", "X"), ("X", "Y"), ("Y", "W")];
    for pair in path.windows(2) {
        assert!(
            edges.contains(&(pair[0].as_str(), pair[1].as_str())),
            "{path:?}"
        );
    }
}

#[test]
fn duplicates_are_reported_with_the_first_line() {
    let dup_var = GOOD.replace(
        "variable B {",
        "variable A {\n  type discrete [ 2 ] { x, y };\n}\nvariable B {",
    );
    let err = error_of(&dup_var);
    assert_eq!(err.kind, BifErrorKind::DuplicateVariable { first_line: 3 });
    assert_eq!(err.spot.line, 6);

    let dup_block = format!("{GOOD}probability ( A ) {{\n  table 0.5, 0.5;\n}}\n");
    let err = error_of(&dup_block);
    assert_eq!(
        err.kind,
        BifErrorKind::DuplicateProbability { first_line: 9 }
    );

    let dup_row = GOOD.replace("(a1) 0.1, 0.1, 0.8;", "(a0) 0.1, 0.1, 0.8;");
    assert_eq!(
        error_of(&dup_row).kind,
        BifErrorKind::DuplicateRow("a0".into())
    );

    let dup_state = GOOD.replace("{ b0, b1, b2 }", "{ b0, b1, b1 }");
    assert_eq!(
        error_of(&dup_state).kind,
        BifErrorKind::DuplicateState("b1".into())
    );
}

#[test]
fn missing_pieces() {
    let no_block = GOOD.replace("probability ( A ) {\n  table 0.4, 0.6;\n}\n", "");
    let err = error_of(&no_block);
    assert_eq!(err.kind, BifErrorKind::MissingProbability);
    assert_eq!(err.spot.node.as_deref(), Some("A"));
    assert_eq!(err.spot.line, 3);

    let no_row = GOOD.replace("  (a1) 0.1, 0.1, 0.8;\n", "");
    assert_eq!(
        error_of(&no_row).kind,
        BifErrorKind::MissingRow("a1".into())
    );

    let undeclared = format!("{GOOD}probability ( Q ) {{\n  table 1.0;\n}}\n");
    let err = error_of(&undeclared);
    assert_eq!(err.kind, BifErrorKind::UnknownVariable);
    assert_eq!(err.spot.node.as_deref(), Some("Q"));
    assert_eq!(err.spot.line, 16);

    assert_eq!(error_of("// nothing here\n").kind, BifErrorKind::Empty);
}

#[test]
fn state_count_mismatch_and_unsupported_type() {
    let err = error_of(&GOOD.replace("discrete [ 3 ]", "discrete [ 4 ]"));
    assert_eq!(
        err.kind,
        BifErrorKind::StateCountMismatch {
            declared: 4,
            listed: 3
        }
    );
    assert_eq!(err.spot.line, 7);
    let err = error_of(&GOOD.replace("type discrete [ 2 ]", "type continuous [ 2 ]"));
    assert_eq!(err.kind, BifErrorKind::UnsupportedType("continuous".into()));
}

#[test]
fn default_fills_rows_that_are_not_given() {
    let text = GOOD.replace("  (a1) 0.1, 0.1, 0.8;\n", "  default 0.6, 0.2, 0.2;\n");
    let net = BayesNet::from_bif_str(&text, "x").unwrap();
    let b = net.var("B").unwrap();
    assert_eq!(net.cpt(b).table, vec![0.2, 0.3, 0.5, 0.6, 0.2, 0.2]);
}

#[test]
fn table_for_a_child_lists_child_states_slowest() {
    // pgmpy's reading of `table` with parents: all parent configurations for b0, then b1, ...
    let text = GOOD.replace(
        "  (a0) 0.2, 0.3, 0.5;\n  (a1) 0.1, 0.1, 0.8;\n",
        "  table 0.2, 0.1, 0.3, 0.1, 0.5, 0.8;\n",
    );
    let net = BayesNet::from_bif_str(&text, "x").unwrap();
    let b = net.var("B").unwrap();
    assert_eq!(net.cpt(b).table, vec![0.2, 0.3, 0.5, 0.1, 0.1, 0.8]);
}

#[test]
fn truncated_files_and_garbage_do_not_panic() {
    for cut in 0..GOOD.len() {
        if !GOOD.is_char_boundary(cut) {
            continue;
        }
        let _ = BayesNet::from_bif_str(&GOOD[..cut], "cut.bif");
    }
    let err = error_of("variable A { type discrete [ 2 ] { a0, a1 };\n");
    assert!(matches!(err.kind, BifErrorKind::Syntax { .. }));
    assert!(err.to_string().contains("end of the file"), "{err}");
}

#[test]
fn builder_validates_like_the_parser() {
    let err = BayesNet::builder("b")
        .variable("A", &["x", "y"])
        .cpt("A", &[], vec![0.5, 0.6])
        .build()
        .unwrap_err();
    assert!(matches!(err.kind, BifErrorKind::RowSum { .. }));
    assert_eq!(err.spot.node.as_deref(), Some("A"));
}
