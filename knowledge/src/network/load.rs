//! Loading a network: the checks that turn a parsed BIF document into a [`BayesNet`] known to be
//! a proper DAG with normalised tables. Every error names the source, the line and the node.

use std::collections::{BTreeMap, HashMap};

use super::{next_config, row_label, BayesNet, Cpt, VarId, Variable, ROW_SUM_TOLERANCE};
use crate::bif::syntax::{Document, Entry, ProbabilityDecl, VariableDecl};
use crate::error::{BifError, BifErrorKind, SourceSpot};
use crate::factor::{table_size, TooLarge, MAX_TABLE_ENTRIES};

/// Errors at the lines of one source.
#[derive(Clone, Copy)]
struct At<'a>(&'a str);

impl At<'_> {
    fn error(self, line: usize, node: Option<&str>, kind: BifErrorKind) -> BifError {
        BifError {
            spot: SourceSpot {
                source: self.0.to_string(),
                line,
                node: node.map(str::to_string),
            },
            kind,
        }
    }
}

/// The declared variables, in order: their index by name and the line that declared each.
struct Declared {
    variables: Vec<Variable>,
    index: HashMap<String, VarId>,
    lines: Vec<usize>,
}

impl BayesNet {
    pub(super) fn from_document(doc: Document, source: &str) -> Result<Self, BifError> {
        let at = At(source);
        if doc.variables.is_empty() {
            return Err(at.error(0, None, BifErrorKind::Empty));
        }
        let Declared {
            variables,
            index,
            lines: decl_lines,
        } = declare(doc.variables, at)?;
        let n = variables.len();
        let blocks = probability_blocks(doc.probabilities, &index, n, at)?;

        let mut cpts = Vec::with_capacity(n);
        let mut renormalised = Vec::new();
        let mut block_lines = Vec::with_capacity(n);
        for (i, block) in blocks.into_iter().enumerate() {
            let name = variables[i].name.as_str();
            let Some(block) = block else {
                return Err(at.error(decl_lines[i], Some(name), BifErrorKind::MissingProbability));
            };
            block_lines.push(block.line);
            let (cpt, rescaled) = build_cpt(&variables, &index, i, block, source)?;
            if rescaled > 0 {
                renormalised.push((VarId(i), rescaled));
            }
            cpts.push(cpt);
        }

        let mut children = vec![Vec::new(); n];
        for (i, cpt) in cpts.iter().enumerate() {
            for p in &cpt.parents {
                children[p.0].push(VarId(i));
            }
        }
        let topological = topological_order(&cpts).map_err(|cycle| {
            let first = cycle[0];
            at.error(
                block_lines[first],
                Some(&variables[first].name),
                BifErrorKind::Cycle(cycle.iter().map(|&v| variables[v].name.clone()).collect()),
            )
        })?;

        Ok(Self {
            name: doc.network.name,
            properties: doc.network.properties,
            variables,
            cpts,
            index,
            children,
            topological,
            renormalised,
        })
    }
}

/// Checks the variable declarations: unique names, a type, as many states as declared, no
/// state twice.
fn declare(decls: Vec<VariableDecl>, at: At<'_>) -> Result<Declared, BifError> {
    let mut variables = Vec::with_capacity(decls.len());
    let mut index: HashMap<String, VarId> = HashMap::new();
    let mut lines = Vec::with_capacity(decls.len());
    for decl in decls {
        let node = Some(decl.name.as_str());
        if let Some(first) = index.get(&decl.name) {
            return Err(at.error(
                decl.line,
                node,
                BifErrorKind::DuplicateVariable {
                    first_line: lines[first.0],
                },
            ));
        }
        let Some((declared, states, type_line)) = decl.states else {
            return Err(at.error(decl.line, node, BifErrorKind::MissingType));
        };
        if states.is_empty() {
            return Err(at.error(
                type_line,
                node,
                BifErrorKind::Syntax {
                    expected: "at least one state".to_string(),
                    found: "none".to_string(),
                },
            ));
        }
        if declared != states.len() {
            return Err(at.error(
                type_line,
                node,
                BifErrorKind::StateCountMismatch {
                    declared,
                    listed: states.len(),
                },
            ));
        }
        for (i, s) in states.iter().enumerate() {
            if states[..i].contains(s) {
                return Err(at.error(type_line, node, BifErrorKind::DuplicateState(s.clone())));
            }
        }
        index.insert(decl.name.clone(), VarId(variables.len()));
        lines.push(decl.line);
        variables.push(Variable {
            name: decl.name,
            states,
            properties: decl.properties,
        });
    }
    Ok(Declared {
        variables,
        index,
        lines,
    })
}

/// The probability block of each variable (none where the file gives none): each block's child
/// declared, and at most one block per child.
fn probability_blocks(
    blocks: Vec<ProbabilityDecl>,
    index: &HashMap<String, VarId>,
    n: usize,
    at: At<'_>,
) -> Result<Vec<Option<ProbabilityDecl>>, BifError> {
    let mut out: Vec<Option<ProbabilityDecl>> = vec![None; n];
    for block in blocks {
        let node = Some(block.child.as_str());
        let Some(&id) = index.get(&block.child) else {
            return Err(at.error(block.line, node, BifErrorKind::UnknownVariable));
        };
        if let Some(first) = &out[id.0] {
            return Err(at.error(
                block.line,
                node,
                BifErrorKind::DuplicateProbability {
                    first_line: first.line,
                },
            ));
        }
        out[id.0] = Some(block);
    }
    Ok(out)
}

/// Checks one distribution (entries in [0, 1], a sum of one within [`ROW_SUM_TOLERANCE`]) and
/// divides it by its sum when that is off by more than rounding; true when it did.
pub(super) fn normalise_row(row: &mut [f64], what: &str) -> Result<bool, BifErrorKind> {
    if let Some(&value) = row.iter().find(|v| !(0.0..=1.0).contains(*v)) {
        return Err(BifErrorKind::InvalidProbability {
            what: what.to_string(),
            value,
        });
    }
    let sum: f64 = row.iter().sum();
    if (sum - 1.0).abs() > ROW_SUM_TOLERANCE {
        return Err(BifErrorKind::RowSum {
            what: what.to_string(),
            sum,
        });
    }
    // A sum within a few units of rounding is left alone, so that writing a network and reading
    // it back gives the same numbers bit for bit.
    if (sum - 1.0).abs() > 4.0 * row.len() as f64 * f64::EPSILON {
        row.iter_mut().for_each(|v| *v /= sum);
        return Ok(true);
    }
    Ok(false)
}

/// The error for a table whose size overflows or exceeds [`MAX_TABLE_ENTRIES`].
pub(super) fn too_large(cards: &[usize], size: TooLarge) -> BifErrorKind {
    BifErrorKind::TableTooLarge {
        entries: size.0,
        shape: cards
            .iter()
            .map(usize::to_string)
            .collect::<Vec<_>>()
            .join(" x "),
        limit: MAX_TABLE_ENTRIES,
    }
}

/// The table of one variable from its probability block: parents resolved, every entry
/// placed, rows a `default` leaves out filled, every row checked and normalised. Also returns
/// how many rows were rescaled.
fn build_cpt(
    variables: &[Variable],
    index: &HashMap<String, VarId>,
    child: usize,
    block: ProbabilityDecl,
    source: &str,
) -> Result<(Cpt, usize), BifError> {
    let name = variables[child].name.as_str();
    let at = |line: usize, kind: BifErrorKind| At(source).error(line, Some(name), kind);
    let parents = resolve_parents(index, child, &block, &at)?;
    let card = variables[child].card();
    let parent_cards: Vec<usize> = parents.iter().map(|p| variables[p.0].card()).collect();
    let mut shape = parent_cards.clone();
    shape.push(card);
    table_size(shape.iter().copied()).map_err(|size| at(block.line, too_large(&shape, size)))?;
    let block_line = block.line;
    let properties = block.properties.clone();
    let mut filled = place_entries(variables, &parents, &parent_cards, card, block, &at)?;
    let rescaled = complete_rows(
        variables,
        &parents,
        &parent_cards,
        card,
        &mut filled,
        block_line,
        &at,
    )?;
    Ok((
        Cpt {
            parents,
            table: filled.table,
            properties,
        },
        rescaled,
    ))
}

/// The parents of a block, each declared and none twice (nor the child itself).
fn resolve_parents(
    index: &HashMap<String, VarId>,
    child: usize,
    block: &ProbabilityDecl,
    at: &dyn Fn(usize, BifErrorKind) -> BifError,
) -> Result<Vec<VarId>, BifError> {
    let mut parents = Vec::with_capacity(block.parents.len());
    for p in &block.parents {
        let Some(&pid) = index.get(p) else {
            return Err(at(block.line, BifErrorKind::UnknownParent(p.clone())));
        };
        if pid.0 == child || parents.contains(&pid) {
            return Err(at(block.line, BifErrorKind::DuplicateParent(p.clone())));
        }
        parents.push(pid);
    }
    Ok(parents)
}

/// A table as its block's entries fill it.
struct Filled {
    table: Vec<f64>,
    /// Which line supplied each row, so a bad sum can be reported where it was written.
    row_lines: Vec<Option<usize>>,
    /// The `default` entry and its line.
    default: Option<(Vec<f64>, usize)>,
}

/// Places a block's `table`, `default` and row entries, checking their counts and states.
fn place_entries(
    variables: &[Variable],
    parents: &[VarId],
    parent_cards: &[usize],
    card: usize,
    block: ProbabilityDecl,
    at: &dyn Fn(usize, BifErrorKind) -> BifError,
) -> Result<Filled, BifError> {
    // Within the size limit, so neither product can overflow.
    let rows: usize = parent_cards.iter().product();
    let mut row_lines: Vec<Option<usize>> = vec![None; rows];
    let mut table = vec![0.0; rows * card];
    let mut default: Option<(Vec<f64>, usize)> = None;
    let has_table = block
        .entries
        .iter()
        .any(|e| matches!(e, Entry::Table { .. }));
    let has_rows = block.entries.iter().any(|e| matches!(e, Entry::Row { .. }));
    if has_table && has_rows {
        return Err(at(block.line, BifErrorKind::MixedTableAndRows));
    }
    let count = |what: String, expected: usize, found: usize| BifErrorKind::WrongProbabilityCount {
        what,
        expected,
        found,
    };
    for entry in block.entries {
        match entry {
            Entry::Table { values, line } => {
                if values.len() != rows * card {
                    return Err(at(line, count("table".into(), rows * card, values.len())));
                }
                // A `table` lists the child's states slowest and the parent configurations
                // fastest (as pgmpy reads it); for a root node this is simply the distribution.
                for r in 0..rows {
                    for s in 0..card {
                        table[r * card + s] = values[s * rows + r];
                    }
                    row_lines[r] = Some(line);
                }
            }
            Entry::Default { values, line } => {
                if values.len() != card {
                    return Err(at(line, count("default".into(), card, values.len())));
                }
                default = Some((values, line));
            }
            Entry::Row {
                states,
                values,
                line,
            } => {
                let label = states.join(", ");
                if states.len() != parents.len() {
                    return Err(at(
                        line,
                        BifErrorKind::RowArity {
                            row: label,
                            expected: parents.len(),
                            found: states.len(),
                        },
                    ));
                }
                let mut r = 0;
                for ((p, state), &pc) in parents.iter().zip(&states).zip(parent_cards) {
                    let parent = &variables[p.0];
                    let Some(s) = parent.state_index(state) else {
                        return Err(at(
                            line,
                            BifErrorKind::UnknownState {
                                parent: parent.name.clone(),
                                state: state.clone(),
                            },
                        ));
                    };
                    r = r * pc + s;
                }
                if row_lines[r].is_some() {
                    return Err(at(line, BifErrorKind::DuplicateRow(label)));
                }
                if values.len() != card {
                    return Err(at(
                        line,
                        count(format!("row ({label})"), card, values.len()),
                    ));
                }
                table[r * card..(r + 1) * card].copy_from_slice(&values);
                row_lines[r] = Some(line);
            }
        }
    }
    Ok(Filled {
        table,
        row_lines,
        default,
    })
}

/// Fills the rows no entry gave from the `default` (an error without one), then checks and
/// normalises every row; the number of rows rescaled.
fn complete_rows(
    variables: &[Variable],
    parents: &[VarId],
    parent_cards: &[usize],
    card: usize,
    filled: &mut Filled,
    block_line: usize,
    at: &dyn Fn(usize, BifErrorKind) -> BifError,
) -> Result<usize, BifError> {
    let table = &mut filled.table;
    let mut config = vec![0; parents.len()];
    let mut rescaled = 0;
    for r in 0..filled.row_lines.len() {
        let label = row_label(variables, parents, &config);
        let line = match (filled.row_lines[r], &filled.default) {
            (Some(line), _) => line,
            (None, Some((values, line))) => {
                table[r * card..(r + 1) * card].copy_from_slice(values);
                *line
            }
            (None, None) => return Err(at(block_line, BifErrorKind::MissingRow(label))),
        };
        let what = if parents.is_empty() {
            "table".to_string()
        } else {
            format!("row ({label})")
        };
        if normalise_row(&mut table[r * card..(r + 1) * card], &what)
            .map_err(|kind| at(line, kind))?
        {
            rescaled += 1;
        }
        next_config(&mut config, parent_cards);
    }
    Ok(rescaled)
}

/// Kahn's algorithm over parent lists; on a cycle, returns the nodes of one cycle in order.
fn topological_order(cpts: &[Cpt]) -> Result<Vec<VarId>, Vec<usize>> {
    let n = cpts.len();
    let mut indegree: Vec<usize> = cpts.iter().map(|c| c.parents.len()).collect();
    let mut children = vec![Vec::new(); n];
    for (i, c) in cpts.iter().enumerate() {
        for p in &c.parents {
            children[p.0].push(i);
        }
    }
    let mut ready: Vec<usize> = (0..n).rev().filter(|&i| indegree[i] == 0).collect();
    let mut order = Vec::with_capacity(n);
    while let Some(v) = ready.pop() {
        order.push(VarId(v));
        for &c in children[v].iter().rev() {
            indegree[c] -= 1;
            if indegree[c] == 0 {
                ready.push(c);
            }
        }
    }
    if order.len() == n {
        return Ok(order);
    }
    // Every remaining node has a remaining parent: walk parents until a node repeats.
    let mut v = (0..n).find(|&i| indegree[i] > 0).unwrap_or(0);
    let mut seen: BTreeMap<usize, usize> = BTreeMap::new();
    let mut path = Vec::new();
    while !seen.contains_key(&v) {
        seen.insert(v, path.len());
        path.push(v);
        v = cpts[v]
            .parents
            .iter()
            .map(|p| p.0)
            .find(|&p| indegree[p] > 0)
            .unwrap_or(v);
    }
    let mut cycle: Vec<usize> = path[seen[&v]..].to_vec();
    // The walk followed parent edges; print the cycle along the arrows, ending where it began.
    cycle.reverse();
    cycle.push(cycle[0]);
    Err(cycle)
}
