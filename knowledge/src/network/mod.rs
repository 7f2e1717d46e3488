//! The discrete Bayesian network: variables, their conditional probability tables, and the
//! validation that turns a parsed BIF document (or a builder) into a network that is known to be
//! a proper DAG with normalised tables.
//!
//! Rows that sum to one within [`ROW_SUM_TOLERANCE`] but not to rounding precision (published
//! files often write `0.3333333` three times) are divided by their sum on load, so that every
//! row is a distribution and answers do not depend on which variables a query prunes; the
//! network records which variables had rows rescaled ([`BayesNet::renormalised`]). Tables whose
//! size would exceed [`MAX_TABLE_ENTRIES`] are refused.

use std::collections::HashMap;
use std::path::Path;

use crate::bif::syntax::{parse_document, Document, Entry, ProbabilityDecl};
use crate::error::{BifError, BifErrorKind, SourceSpot};
use crate::factor::table_size;

mod load;
use load::{normalise_row, too_large};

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
