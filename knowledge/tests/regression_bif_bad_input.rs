//! Bad BIF input: a bounded, seeded corpus of mutated valid networks (byte flips, truncation,
//! duplicated, deleted and swapped lines, huge and non-finite numbers, stray tokens) must read
//! as a valid network or give a typed error naming the file, never panic, and never hold a
//! table above the documented limit; then the inputs that crashed or misled before, by name.

#![allow(clippy::unwrap_used, clippy::expect_used)]

use knowledge::{
    write_bif, BayesNet, BifErrorKind, Evidence, VarId, MARS_NETWORK_BIF, MAX_TABLE_ENTRIES,
    MVP_NETWORK_BIF,
};
use proptest::prelude::*;
use proptest::test_runner::{Config, RngAlgorithm, TestRng, TestRunner};

/// A small network in the pgmpy dialect: `default`, rows, comments, properties.
const SMALL: &str = "network \"small\" { property origin = test ; }\n\
/* two roots and a child */\n\
variable A { type discrete [ 2 ] { a0, a1 }; property note = x ; }\n\
variable B { type discrete [ 3 ] { b0, b1, b2 }; }\n\
variable C { type discrete [ 2 ] { c0, c1 }; }\n\
probability ( A ) { table 0.4, 0.6; }\n\
probability ( B ) { table 0.2 0.3 0.5; }\n\
probability ( C | A, B ) {\n  default 0.5, 0.5;\n  (a0, b0) 0.9, 0.1; // one row\n  (a1, b2) 0.2, 0.8;\n}\n";

const SEEDS: [&str; 4] = [
    SMALL,
    MARS_NETWORK_BIF,
    MVP_NETWORK_BIF,
    include_str!("fixtures/bn/brute_small.bif"),
];

/// Numbers that overflow, underflow or are not numbers, for the `Number` mutation.
const HUGE: [&str; 10] = [
    "1e308",
    "-1e308",
    "1e999",
    "18446744073709551616",
    "36893488147419103232",
    "4294967296",
    "nan",
    "-inf",
    "-0",
    "1e-320",
];

/// Tokens that break the structure of a block, for the `Insert` mutation.
const STRAY: [&str; 14] = [
    "{",
    "}",
    ";",
    "(",
    ")",
    "|",
    ",",
    "table 0.5, 0.5;",
    "default 1.0;",
    "type discrete [ 2 ] { x, y };",
    "\u{feff}",
    "/*",
    "\"",
    "property p = q ;",
];

#[derive(Debug, Clone)]
enum Mutation {
    /// Replace the byte at this position (modulo the length) by this byte.
    Flip(usize, u8),
    /// Keep this many bytes (modulo the length).
    Truncate(usize),
    /// Repeat line k (modulo the number of lines).
    Duplicate(usize),
    /// Drop line k.
    Delete(usize),
    /// Swap lines j and k.
    Swap(usize, usize),
    /// Replace the k-th number of the text by one of [`HUGE`].
    Number(usize, usize),
    /// Insert one of [`STRAY`] before byte k.
    Insert(usize, usize),
}

fn mutation() -> impl Strategy<Value = Mutation> {
    prop_oneof![
        (any::<usize>(), any::<u8>()).prop_map(|(i, b)| Mutation::Flip(i, b)),
        any::<usize>().prop_map(Mutation::Truncate),
        any::<usize>().prop_map(Mutation::Duplicate),
        any::<usize>().prop_map(Mutation::Delete),
        (any::<usize>(), any::<usize>()).prop_map(|(j, k)| Mutation::Swap(j, k)),
        (any::<usize>(), 0..HUGE.len()).prop_map(|(k, h)| Mutation::Number(k, h)),
        (any::<usize>(), 0..STRAY.len()).prop_map(|(k, s)| Mutation::Insert(k, s)),
    ]
}

fn apply(text: &str, m: &Mutation) -> String {
    let lines: Vec<&str> = text.lines().collect();
    let nl = lines.len().max(1);
    match *m {
        Mutation::Flip(i, b) => {
            let mut bytes = text.as_bytes().to_vec();
            if !bytes.is_empty() {
                let i = i % bytes.len();
                bytes[i] = b;
            }
            // A file that is not UTF-8 is refused when read; the parser sees text.
            String::from_utf8_lossy(&bytes).into_owned()
        }
        Mutation::Truncate(n) => {
            let mut n = n % (text.len() + 1);
            while !text.is_char_boundary(n) {
                n -= 1;
            }
            text[..n].to_string()
        }
        Mutation::Duplicate(k) => {
            let mut out: Vec<&str> = lines.clone();
            if !lines.is_empty() {
                out.insert(k % nl, lines[k % nl]);
            }
            out.join("\n")
        }
        Mutation::Delete(k) => {
            let mut out = lines.clone();
            if !out.is_empty() {
                out.remove(k % nl);
            }
            out.join("\n")
        }
        Mutation::Swap(j, k) => {
            let mut out = lines.clone();
            if !out.is_empty() {
                out.swap(j % nl, k % nl);
            }
            out.join("\n")
        }
        Mutation::Number(k, h) => {
            let spans = number_spans(text);
            if spans.is_empty() {
                return text.to_string();
            }
            let (a, b) = spans[k % spans.len()];
            format!("{}{}{}", &text[..a], HUGE[h], &text[b..])
        }
        Mutation::Insert(k, s) => {
            let mut k = k % (text.len() + 1);
            while !text.is_char_boundary(k) {
                k -= 1;
            }
            format!("{}{}{}", &text[..k], STRAY[s], &text[k..])
        }
    }
}

/// Byte ranges of the runs of digits and dots (probabilities and state counts).
fn number_spans(text: &str) -> Vec<(usize, usize)> {
    let mut spans = Vec::new();
    let mut start = None;
    for (i, c) in text.char_indices() {
        let digit = c.is_ascii_digit() || c == '.';
        match (digit, start) {
            (true, None) => start = Some(i),
            (false, Some(s)) => {
                spans.push((s, i));
                start = None;
            }
            _ => {}
        }
    }
    if let Some(s) = start {
        spans.push((s, text.len()));
    }
    spans
}

/// What every read must give: a network whose tables are within the limit and whose rows are
/// distributions (it also writes and reads back to itself, and answers a query or refuses it
/// with a typed error), or an error that names the file and a line of it.
fn check(text: &str) -> Result<(), TestCaseError> {
    let lines = text.lines().count();
    let net = match BayesNet::from_bif_str(text, "fuzz.bif") {
        Ok(net) => net,
        Err(e) => {
            prop_assert_eq!(&e.spot.source, "fuzz.bif");
            prop_assert!(
                e.spot.line <= lines + 1,
                "line {} of {lines}: {e}",
                e.spot.line
            );
            prop_assert!(e.to_string().starts_with("fuzz.bif"), "{e}");
            return Ok(());
        }
    };
    let ids: Vec<VarId> = net.ids().collect();
    for &v in &ids {
        let cpt = net.cpt(v);
        let card = net.card(v);
        let rows: usize = cpt.parents.iter().map(|&p| net.card(p)).product();
        prop_assert_eq!(cpt.table.len(), rows * card);
        prop_assert!(cpt.table.len() <= MAX_TABLE_ENTRIES);
        for row in cpt.table.chunks(card) {
            prop_assert!(row.iter().all(|p| (0.0..=1.0).contains(p)), "{row:?}");
            let sum: f64 = row.iter().sum();
            prop_assert!((sum - 1.0).abs() < 1e-9, "{sum}");
        }
    }
    prop_assert_eq!(net.topological_order().len(), net.len());
    let again = BayesNet::from_bif_str(&write_bif(&net), "written.bif");
    prop_assert!(again.as_ref() == Ok(&net), "{again:?}");
    let mut evidence = Evidence::new();
    evidence.observe_index(ids[0], 0);
    match net.posteriors(&ids, &evidence) {
        Ok(marginals) => {
            for m in marginals {
                let sum: f64 = m.iter().sum();
                prop_assert!((sum - 1.0).abs() < 1e-9, "{sum}");
            }
        }
        // Impossible evidence or a table above the limit: typed, and said in a sentence.
        Err(e) => prop_assert!(!e.to_string().is_empty()),
    }
    Ok(())
}

#[test]
fn mutated_networks_read_or_give_a_typed_error() {
    // Seeded, so that a failure repeats; 400 cases per seed network take about a second.
    let config = Config {
        cases: 400,
        failure_persistence: None,
        ..Config::default()
    };
    for (i, seed) in SEEDS.iter().enumerate() {
        let rng = TestRng::from_seed(RngAlgorithm::ChaCha, &[i as u8 + 1; 32]);
        let mut runner = TestRunner::new_with_rng(config.clone(), rng);
        runner
            .run(&proptest::collection::vec(mutation(), 1..5), |ms| {
                let mut text = seed.to_string();
                for m in &ms {
                    text = apply(&text, m);
                }
                check(&text)
            })
            .unwrap_or_else(|e| panic!("seed network {i}: {e}"));
    }
}

fn wide_cpt(parents: usize) -> String {
    let mut text = String::from("network wide {}\n");
    for i in 0..=parents {
        text.push_str(&format!(
            "variable P{i} {{ type discrete [ 2 ] {{ a, b }}; }}\n"
        ));
    }
    let names: Vec<String> = (1..=parents).map(|i| format!("P{i}")).collect();
    text.push_str(&format!(
        "probability ( P0 | {} ) {{ default 0.5, 0.5; }}\n",
        names.join(", ")
    ));
    for name in &names {
        text.push_str(&format!("probability ( {name} ) {{ table 0.5, 0.5; }}\n"));
    }
    text
}

fn kind_of(text: &str) -> (usize, BifErrorKind) {
    let e = BayesNet::from_bif_str(text, "case.bif").unwrap_err();
    (e.spot.line, e.kind)
}

#[test]
fn regression_cpt_rows_of_2_pow_65_and_2_pow_41_entries_are_refused_before_allocating() {
    // `bn query` panicked with "capacity overflow" on the first and aborted on a 16 TiB
    // allocation on the second.
    for (parents, entries) in [(64, None), (40, Some(1u64 << 41))] {
        match kind_of(&wide_cpt(parents)) {
            (line, BifErrorKind::TableTooLarge { entries: e, .. }) => {
                assert_eq!(line, parents + 3);
                assert_eq!(e, entries);
            }
            other => panic!("{other:?}"),
        }
    }
}

#[test]
fn regression_two_table_or_default_lines_in_a_block_are_refused_at_the_second() {
    // The last one used to win.
    let head = "variable A { type discrete [ 2 ] { x, y }; }\n";
    let (line, kind) = kind_of(&format!(
        "{head}probability ( A ) {{\n  table 0.5, 0.5;\n  table 0.1, 0.9;\n}}\n"
    ));
    assert_eq!(line, 4);
    assert_eq!(
        kind,
        BifErrorKind::DuplicateEntry {
            entry: "table",
            first_line: 3
        }
    );
    let (line, kind) = kind_of(&format!(
        "{head}probability ( A ) {{ default 0.5, 0.5;\n default 0.1, 0.9; }}\n"
    ));
    assert_eq!(line, 3);
    assert!(matches!(
        kind,
        BifErrorKind::DuplicateEntry {
            entry: "default",
            first_line: 2
        }
    ));
    let e = BayesNet::from_bif_str(
        &format!("{head}probability ( A ) {{\n  table 0.5, 0.5;\n  table 0.1, 0.9;\n}}\n"),
        "twice.bif",
    )
    .unwrap_err();
    assert_eq!(
        e.to_string(),
        "twice.bif:4: node `A`: second `table` line (first on line 3)"
    );
}

#[test]
fn regression_two_type_lines_in_a_variable_are_refused_at_the_second() {
    // The last one used to win: `A` had three states.
    let (line, kind) = kind_of(
        "variable A {\n  type discrete [ 2 ] { x, y };\n  type discrete [ 3 ] { x, y, z };\n}\n\
         probability ( A ) { table 0.2, 0.3, 0.5; }\n",
    );
    assert_eq!(line, 3);
    assert_eq!(kind, BifErrorKind::DuplicateType { first_line: 2 });
}

#[test]
fn regression_a_byte_order_mark_is_skipped_and_other_invisible_characters_are_shown() {
    let with_bom = format!("\u{feff}{SMALL}");
    let net = BayesNet::from_bif_str(&with_bom, "bom.bif").unwrap();
    assert_eq!(net, BayesNet::from_bif_str(SMALL, "plain.bif").unwrap());
    // A zero-width space glued to a keyword was reported as `variable`, which looked right; in
    // a type or a name it made two names that print alike.
    let e = BayesNet::from_bif_str("\u{200b}variable A { }\n", "zw.bif").unwrap_err();
    assert_eq!(
        e.to_string(),
        "zw.bif:1: `\\u{200b}variable` holds an invisible or control character (shown escaped)"
    );
    let e = BayesNet::from_bif_str(
        "variable A { type dis\u{feff}crete [ 2 ] { x, y }; }\n",
        "bom.bif",
    )
    .unwrap_err();
    assert_eq!(e.spot.line, 1);
    assert_eq!(
        e.kind,
        BifErrorKind::InvisibleCharacter("dis\\u{feff}crete".to_string())
    );
}

#[test]
fn regression_huge_state_counts_and_probabilities_are_typed_errors() {
    let (_, kind) = kind_of(
        "variable A { type discrete [ 18446744073709551616 ] { x, y }; }\n\
         probability ( A ) { table 0.5, 0.5; }\n",
    );
    assert!(matches!(kind, BifErrorKind::Syntax { .. }), "{kind:?}");
    let (_, kind) = kind_of(
        "variable A { type discrete [ 4294967296 ] { x, y }; }\n\
         probability ( A ) { table 0.5, 0.5; }\n",
    );
    assert!(
        matches!(
            kind,
            BifErrorKind::StateCountMismatch {
                declared: 4294967296,
                listed: 2
            }
        ),
        "{kind:?}"
    );
    for value in ["1e308", "nan", "-inf", "1e999"] {
        let (_, kind) = kind_of(&format!(
            "variable A {{ type discrete [ 2 ] {{ x, y }}; }}\n\
             probability ( A ) {{ table {value}, 0.5; }}\n"
        ));
        assert!(
            matches!(kind, BifErrorKind::InvalidProbability { .. }),
            "{value}: {kind:?}"
        );
    }
}
