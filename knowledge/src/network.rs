//! The discrete Bayesian network: variables, their conditional probability tables, and the
//! validation that turns a parsed BIF document (or a builder) into a network that is known to be
//! a proper DAG with normalised tables.
//!
//! Rows that sum to one within [`ROW_SUM_TOLERANCE`] but not to rounding precision (published
//! files often write `0.3333333` three times) are divided by their sum on load, so that every
//! row is a distribution and answers do not depend on which variables a query prunes; the
//! network records which variables had rows rescaled ([`BayesNet::renormalised`]). Tables whose
//! size would exceed [`MAX_TABLE_ENTRIES`] are refused.

use std::collections::{BTreeMap, HashMap};
use std::path::Path;

use crate::bif::syntax::{parse_document, Document, Entry, ProbabilityDecl};
use crate::error::{BifError, BifErrorKind, SourceSpot};
use crate::factor::{table_size, TooLarge, MAX_TABLE_ENTRIES};

/// Tolerance within which every CPT row must sum to one; rows within it are renormalised.
pub const ROW_SUM_TOLERANCE: f64 = 1e-6;

/// A handle to one variable of a [`BayesNet`].
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub struct VarId(pub(crate) usize);

impl VarId {
    /// The position of the variable in declaration order.
    pub fn index(self) -> usize {
        self.0
    }
}

/// One discrete variable: its name, its state names and any `property` lines.
#[derive(Debug, Clone, PartialEq)]
pub struct Variable {
    /// The variable's name as written in the network.
    pub name: String,
    /// The names of its states, in order.
    pub states: Vec<String>,
    /// Raw `property` lines of its `variable` block.
    pub properties: Vec<String>,
}

impl Variable {
    /// The number of states.
    pub fn card(&self) -> usize {
        self.states.len()
    }

    /// The index of a state by name.
    pub fn state_index(&self, state: &str) -> Option<usize> {
        self.states.iter().position(|s| s == state)
    }
}

/// The conditional probability table of one variable given its parents.
#[derive(Debug, Clone, PartialEq)]
pub struct Cpt {
    /// The parents, in the order the probability block lists them.
    pub parents: Vec<VarId>,
    /// One row per parent configuration, in lexicographic order of the parents' state indices
    /// (last parent fastest); each row is the distribution of the child.
    pub table: Vec<f64>,
    /// Raw `property` lines of its `probability` block.
    pub properties: Vec<String>,
}

/// A discrete Bayesian network whose structure is a DAG and whose rows are normalised.
///
/// Two networks are equal when their names, properties, variables and tables are; the record of
/// rows renormalised on load is not compared.
#[derive(Debug, Clone)]
pub struct BayesNet {
    name: String,
    properties: Vec<String>,
    variables: Vec<Variable>,
    cpts: Vec<Cpt>,
    index: HashMap<String, VarId>,
    children: Vec<Vec<VarId>>,
    topological: Vec<VarId>,
    renormalised: Vec<(VarId, usize)>,
}

impl PartialEq for BayesNet {
    fn eq(&self, other: &Self) -> bool {
        self.name == other.name
            && self.properties == other.properties
            && self.variables == other.variables
            && self.cpts == other.cpts
    }
}

impl BayesNet {
    /// Parses and validates BIF text; `source` names it in errors.
    pub fn from_bif_str(text: &str, source: &str) -> Result<Self, BifError> {
        let doc = parse_document(text, source)?;
        Self::from_document(doc, source)
    }

    /// Reads, parses and validates a BIF file.
    pub fn from_bif_file(path: &Path) -> Result<Self, BifError> {
        let source = path.display().to_string();
        let text = std::fs::read_to_string(path).map_err(|e| BifError {
            spot: SourceSpot {
                source: source.clone(),
                line: 0,
                node: None,
            },
            kind: BifErrorKind::Syntax {
                expected: "a readable UTF-8 text file".to_string(),
                found: e.to_string(),
            },
        })?;
        Self::from_bif_str(&text, &source)
    }

    /// A builder for networks made in code.
    pub fn builder(name: &str) -> BayesNetBuilder {
        BayesNetBuilder {
            name: name.to_string(),
            variables: Vec::new(),
            cpts: Vec::new(),
        }
    }

    /// The network's name.
    pub fn name(&self) -> &str {
        &self.name
    }

    /// Raw `property` lines of the `network` block.
    pub fn properties(&self) -> &[String] {
        &self.properties
    }

    /// The number of variables.
    pub fn len(&self) -> usize {
        self.variables.len()
    }

    /// True when the network has no variables (never, once validated).
    pub fn is_empty(&self) -> bool {
        self.variables.is_empty()
    }

    /// All variable handles in declaration order.
    pub fn ids(&self) -> impl Iterator<Item = VarId> + '_ {
        (0..self.variables.len()).map(VarId)
    }

    /// The handle of a variable by name.
    pub fn var(&self, name: &str) -> Option<VarId> {
        self.index.get(name).copied()
    }

    /// The variable behind a handle.
    pub fn variable(&self, id: VarId) -> &Variable {
        &self.variables[id.0]
    }

    /// The number of states of a variable.
    pub fn card(&self, id: VarId) -> usize {
        self.variables[id.0].states.len()
    }

    /// The conditional probability table of a variable.
    pub fn cpt(&self, id: VarId) -> &Cpt {
        &self.cpts[id.0]
    }

    /// The parents of a variable.
    pub fn parents(&self, id: VarId) -> &[VarId] {
        &self.cpts[id.0].parents
    }

    /// The children of a variable, in declaration order.
    pub fn children(&self, id: VarId) -> &[VarId] {
        &self.children[id.0]
    }

    /// The variables whose rows were rescaled to sum to one on load (their sums were within
    /// [`ROW_SUM_TOLERANCE`] of one but off by more than rounding), each with the number of
    /// rows rescaled, in declaration order.
    pub fn renormalised(&self) -> &[(VarId, usize)] {
        &self.renormalised
    }

    /// All variables, parents before children.
    pub fn topological_order(&self) -> &[VarId] {
        &self.topological
    }

    /// The number of directed edges.
    pub fn edge_count(&self) -> usize {
        self.cpts.iter().map(|c| c.parents.len()).sum()
    }

    /// Replaces the table of a variable (for example with the expectation of a Dirichlet row
    /// set), keeping the parents. The new table must have the same shape and normalised rows.
    pub fn set_table(&mut self, id: VarId, table: Vec<f64>) -> Result<(), BifError> {
        let card = self.card(id);
        let expected = self.cpts[id.0].table.len();
        let spot = SourceSpot {
            source: self.name.clone(),
            line: 0,
            node: Some(self.variables[id.0].name.clone()),
        };
        if table.len() != expected {
            return Err(BifError {
                spot,
                kind: BifErrorKind::WrongProbabilityCount {
                    what: "table".to_string(),
                    expected,
                    found: table.len(),
                },
            });
        }
        let mut table = table;
        for (r, row) in table.chunks_mut(card).enumerate() {
            normalise_row(row, &format!("row {r}")).map_err(|kind| BifError {
                spot: spot.clone(),
                kind,
            })?;
        }
        self.cpts[id.0].table = table;
        Ok(())
    }

    fn from_document(doc: Document, source: &str) -> Result<Self, BifError> {
        let at = |line: usize, node: Option<&str>, kind: BifErrorKind| BifError {
            spot: SourceSpot {
                source: source.to_string(),
                line,
                node: node.map(str::to_string),
            },
            kind,
        };
        if doc.variables.is_empty() {
            return Err(at(0, None, BifErrorKind::Empty));
        }

        let mut variables = Vec::with_capacity(doc.variables.len());
        let mut index: HashMap<String, VarId> = HashMap::new();
        let mut decl_lines = Vec::with_capacity(doc.variables.len());
        for decl in doc.variables {
            let node = Some(decl.name.as_str());
            if let Some(first) = index.get(&decl.name) {
                return Err(at(
                    decl.line,
                    node,
                    BifErrorKind::DuplicateVariable {
                        first_line: decl_lines[first.0],
                    },
                ));
            }
            let Some((declared, states, type_line)) = decl.states else {
                return Err(at(decl.line, node, BifErrorKind::MissingType));
            };
            if states.is_empty() {
                return Err(at(
                    type_line,
                    node,
                    BifErrorKind::Syntax {
                        expected: "at least one state".to_string(),
                        found: "none".to_string(),
                    },
                ));
            }
            if declared != states.len() {
                return Err(at(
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
                    return Err(at(type_line, node, BifErrorKind::DuplicateState(s.clone())));
                }
            }
            index.insert(decl.name.clone(), VarId(variables.len()));
            decl_lines.push(decl.line);
            variables.push(Variable {
                name: decl.name,
                states,
                properties: decl.properties,
            });
        }

        let n = variables.len();
        let mut blocks: Vec<Option<ProbabilityDecl>> = vec![None; n];
        for block in doc.probabilities {
            let node = Some(block.child.as_str());
            let Some(&id) = index.get(&block.child) else {
                return Err(at(block.line, node, BifErrorKind::UnknownVariable));
            };
            if let Some(first) = &blocks[id.0] {
                return Err(at(
                    block.line,
                    node,
                    BifErrorKind::DuplicateProbability {
                        first_line: first.line,
                    },
                ));
            }
            blocks[id.0] = Some(block);
        }

        let mut cpts = Vec::with_capacity(n);
        let mut renormalised = Vec::new();
        let mut block_lines = Vec::with_capacity(n);
        for (i, block) in blocks.into_iter().enumerate() {
            let name = variables[i].name.as_str();
            let Some(block) = block else {
                return Err(at(
                    decl_lines[i],
                    Some(name),
                    BifErrorKind::MissingProbability,
                ));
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
            at(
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

/// Checks one distribution (entries in [0, 1], a sum of one within [`ROW_SUM_TOLERANCE`]) and
/// divides it by its sum when that is off by more than rounding; true when it did.
fn normalise_row(row: &mut [f64], what: &str) -> Result<bool, BifErrorKind> {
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
fn too_large(cards: &[usize], size: TooLarge) -> BifErrorKind {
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

/// The state names of a parent configuration, as a BIF row writes them.
pub(crate) fn row_label(variables: &[Variable], parents: &[VarId], config: &[usize]) -> String {
    parents
        .iter()
        .zip(config)
        .map(|(p, &s)| variables[p.0].states[s].as_str())
        .collect::<Vec<_>>()
        .join(", ")
}

/// Advances a mixed-radix counter (last digit fastest); false once it wraps to zero.
pub(crate) fn next_config(config: &mut [usize], cards: &[usize]) -> bool {
    for i in (0..config.len()).rev() {
        config[i] += 1;
        if config[i] < cards[i] {
            return true;
        }
        config[i] = 0;
    }
    false
}

fn build_cpt(
    variables: &[Variable],
    index: &HashMap<String, VarId>,
    child: usize,
    block: ProbabilityDecl,
    source: &str,
) -> Result<(Cpt, usize), BifError> {
    let name = variables[child].name.as_str();
    let at = |line: usize, kind: BifErrorKind| BifError {
        spot: SourceSpot {
            source: source.to_string(),
            line,
            node: Some(name.to_string()),
        },
        kind,
    };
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
    let card = variables[child].card();
    let parent_cards: Vec<usize> = parents.iter().map(|p| variables[p.0].card()).collect();
    let mut shape = parent_cards.clone();
    shape.push(card);
    table_size(shape.iter().copied()).map_err(|size| at(block.line, too_large(&shape, size)))?;
    // Within the limit, so neither product can overflow.
    let rows: usize = parent_cards.iter().product();

    // Which line supplied each row, so a bad sum can be reported where it was written.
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
    for entry in block.entries {
        match entry {
            Entry::Table { values, line } => {
                if values.len() != rows * card {
                    return Err(at(
                        line,
                        BifErrorKind::WrongProbabilityCount {
                            what: "table".to_string(),
                            expected: rows * card,
                            found: values.len(),
                        },
                    ));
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
                    return Err(at(
                        line,
                        BifErrorKind::WrongProbabilityCount {
                            what: "default".to_string(),
                            expected: card,
                            found: values.len(),
                        },
                    ));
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
                for ((p, state), &pc) in parents.iter().zip(&states).zip(&parent_cards) {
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
                        BifErrorKind::WrongProbabilityCount {
                            what: format!("row ({label})"),
                            expected: card,
                            found: values.len(),
                        },
                    ));
                }
                table[r * card..(r + 1) * card].copy_from_slice(&values);
                row_lines[r] = Some(line);
            }
        }
    }

    let mut config = vec![0; parents.len()];
    let mut rescaled = 0;
    for r in 0..rows {
        let label = row_label(variables, &parents, &config);
        let line = match (row_lines[r], &default) {
            (Some(line), _) => line,
            (None, Some((values, line))) => {
                table[r * card..(r + 1) * card].copy_from_slice(values);
                *line
            }
            (None, None) => return Err(at(block.line, BifErrorKind::MissingRow(label))),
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
        next_config(&mut config, &parent_cards);
    }
    Ok((
        Cpt {
            parents,
            table,
            properties: block.properties,
        },
        rescaled,
    ))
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

/// Builds a [`BayesNet`] in code, with the same validation as a BIF file.
#[derive(Debug, Clone)]
pub struct BayesNetBuilder {
    name: String,
    variables: Vec<(String, Vec<String>)>,
    cpts: Vec<(String, Vec<String>, Vec<f64>)>,
}

impl BayesNetBuilder {
    /// Declares a variable with its state names.
    pub fn variable(mut self, name: &str, states: &[&str]) -> Self {
        self.variables.push((
            name.to_string(),
            states.iter().map(|s| s.to_string()).collect(),
        ));
        self
    }

    /// Gives a variable's table: one row per parent configuration (last parent fastest), each
    /// row the child's distribution.
    pub fn cpt(mut self, child: &str, parents: &[&str], table: Vec<f64>) -> Self {
        self.cpts.push((
            child.to_string(),
            parents.iter().map(|s| s.to_string()).collect(),
            table,
        ));
        self
    }

    /// Validates and builds the network.
    pub fn build(self) -> Result<BayesNet, BifError> {
        use crate::bif::syntax::{NetworkDecl, VariableDecl};
        let states_of: HashMap<&str, &Vec<String>> = self
            .variables
            .iter()
            .map(|(n, s)| (n.as_str(), s))
            .collect();
        let mut doc = Document {
            network: NetworkDecl {
                name: self.name.clone(),
                properties: Vec::new(),
            },
            ..Document::default()
        };
        for (name, states) in &self.variables {
            doc.variables.push(VariableDecl {
                name: name.clone(),
                line: 0,
                states: Some((states.len(), states.clone(), 0)),
                properties: Vec::new(),
            });
        }
        for (child, parents, table) in self.cpts {
            let entries = if parents.is_empty() {
                vec![Entry::Table {
                    values: table,
                    line: 0,
                }]
            } else {
                // Rows in the documented order; unknown parents are left for validation to name.
                let cards: Vec<usize> = parents
                    .iter()
                    .map(|p| states_of.get(p.as_str()).map_or(1, |s| s.len()))
                    .collect();
                let card = states_of.get(child.as_str()).map_or(1, |s| s.len());
                let mut shape = cards.clone();
                shape.push(card);
                if let Err(size) = table_size(shape.iter().copied()) {
                    return Err(BifError {
                        spot: SourceSpot {
                            source: self.name.clone(),
                            line: 0,
                            node: Some(child.clone()),
                        },
                        kind: too_large(&shape, size),
                    });
                }
                // Within the limit, so the product cannot overflow.
                let rows: usize = cards.iter().product();
                if table.len() != rows * card {
                    return Err(BifError {
                        spot: SourceSpot {
                            source: self.name.clone(),
                            line: 0,
                            node: Some(child.clone()),
                        },
                        kind: BifErrorKind::WrongProbabilityCount {
                            what: "table".to_string(),
                            expected: rows * card,
                            found: table.len(),
                        },
                    });
                }
                let mut config = vec![0; parents.len()];
                let mut entries = Vec::with_capacity(rows);
                for r in 0..rows {
                    let states = parents
                        .iter()
                        .zip(&config)
                        .map(|(p, &s)| {
                            states_of
                                .get(p.as_str())
                                .and_then(|st| st.get(s).cloned())
                                .unwrap_or_default()
                        })
                        .collect();
                    entries.push(Entry::Row {
                        states,
                        values: table[r * card..(r + 1) * card].to_vec(),
                        line: 0,
                    });
                    next_config(&mut config, &cards);
                }
                entries
            };
            doc.probabilities.push(ProbabilityDecl {
                child,
                parents,
                line: 0,
                entries,
                properties: Vec::new(),
            });
        }
        BayesNet::from_document(doc, &self.name)
    }
}
