//! BIF output in the bnlearn layout: `table` for root nodes, one row per parent configuration
//! otherwise. Numbers are written in Rust's shortest round-trip form, so reading the output back
//! gives a network equal to the one written, bit for bit.

use std::fmt::Write as _;

use crate::network::{next_config, row_label, BayesNet};

fn is_bare_word(s: &str) -> bool {
    !s.is_empty()
        && s.chars()
            .all(|c| !c.is_whitespace() && !"{}()[],;|\"/".contains(c))
        && s != "property"
}

fn numbers(values: &[f64]) -> String {
    values
        .iter()
        .map(|v| format!("{v:?}"))
        .collect::<Vec<_>>()
        .join(", ")
}

/// Writes a network as BIF text.
pub fn write_bif(net: &BayesNet) -> String {
    let mut out = String::new();
    let name = if is_bare_word(net.name()) {
        net.name().to_string()
    } else {
        format!("\"{}\"", net.name().replace('"', "'"))
    };
    // `writeln!` into a String cannot fail; the results are ignored for that reason.
    let _ = writeln!(out, "network {name} {{");
    for p in net.properties() {
        let _ = writeln!(out, "  property {p} ;");
    }
    let _ = writeln!(out, "}}");
    let variables: Vec<_> = net.ids().map(|id| net.variable(id).clone()).collect();
    for v in &variables {
        let _ = writeln!(out, "variable {} {{", v.name);
        let _ = writeln!(
            out,
            "  type discrete [ {} ] {{ {} }};",
            v.states.len(),
            v.states.join(", ")
        );
        for p in &v.properties {
            let _ = writeln!(out, "  property {p} ;");
        }
        let _ = writeln!(out, "}}");
    }
    for id in net.ids() {
        let v = net.variable(id);
        let cpt = net.cpt(id);
        if cpt.parents.is_empty() {
            let _ = writeln!(out, "probability ( {} ) {{", v.name);
            let _ = writeln!(out, "  table {};", numbers(&cpt.table));
        } else {
            let parents: Vec<&str> = cpt
                .parents
                .iter()
                .map(|p| net.variable(*p).name.as_str())
                .collect();
            let _ = writeln!(
                out,
                "probability ( {} | {} ) {{",
                v.name,
                parents.join(", ")
            );
            let cards: Vec<usize> = cpt.parents.iter().map(|p| net.card(*p)).collect();
            let mut config = vec![0; cards.len()];
            for row in cpt.table.chunks(v.card()) {
                let label = row_label(&variables, &cpt.parents, &config);
                let _ = writeln!(out, "  ({label}) {};", numbers(row));
                next_config(&mut config, &cards);
            }
        }
        for p in &cpt.properties {
            let _ = writeln!(out, "  property {p} ;");
        }
        let _ = writeln!(out, "}}");
    }
    out
}
