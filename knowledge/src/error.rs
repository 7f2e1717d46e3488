//! Errors of the knowledge engine: where a network file is wrong, and why a query cannot be answered.

use std::fmt;

/// Where in a network source a problem was found.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct SourceSpot {
    /// The file name (or `<input>` for text given in memory).
    pub source: String,
    /// The 1-based line; 0 when the network was built in code and has no line.
    pub line: usize,
    /// The node the problem concerns, when there is one.
    pub node: Option<String>,
}

impl fmt::Display for SourceSpot {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{}", self.source)?;
        if self.line > 0 {
            write!(f, ":{}", self.line)?;
        }
        if let Some(node) = &self.node {
            write!(f, ": node `{node}`")?;
        }
        Ok(())
    }
}

/// A malformed or inconsistent network description, with the place it was found.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("{spot}: {kind}")]
pub struct BifError {
    /// File, line and node of the problem.
    pub spot: SourceSpot,
    /// What is wrong.
    pub kind: BifErrorKind,
}

/// What is wrong with a network description.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum BifErrorKind {
    /// The text does not follow the BIF grammar.
    #[error("expected {expected}, found {found}")]
    Syntax {
        /// What the grammar allows here.
        expected: String,
        /// What the text holds instead.
        found: String,
    },
    /// A `/*` comment is never closed.
    #[error("comment opened here is never closed")]
    UnterminatedComment,
    /// A name or number holding a control character or an invisible one (a byte-order mark or
    /// a zero-width space in the middle of the file), shown escaped.
    #[error("`{0}` holds an invisible or control character (shown escaped)")]
    InvisibleCharacter(String),
    /// A quoted string is never closed.
    #[error("string opened here is never closed")]
    UnterminatedString,
    /// A variable type other than `discrete`.
    #[error("unsupported variable type `{0}` (only `discrete` is supported)")]
    UnsupportedType(String),
    /// A variable declared twice.
    #[error("variable declared twice (first on line {first_line})")]
    DuplicateVariable {
        /// Line of the first declaration.
        first_line: usize,
    },
    /// A second `type` line in one `variable` block.
    #[error("second `type` declaration (first on line {first_line})")]
    DuplicateType {
        /// Line of the first `type` line.
        first_line: usize,
    },
    /// A second `table` or `default` line in one `probability` block.
    #[error("second `{entry}` line (first on line {first_line})")]
    DuplicateEntry {
        /// `table` or `default`.
        entry: &'static str,
        /// Line of the first one.
        first_line: usize,
    },
    /// A variable without a `type discrete` line.
    #[error("variable has no `type discrete[n] {{ ... }}` declaration")]
    MissingType,
    /// The same state listed twice for one variable.
    #[error("state `{0}` listed twice")]
    DuplicateState(String),
    /// `discrete[n]` disagrees with the number of states listed.
    #[error("declared discrete[{declared}] but lists {listed} states")]
    StateCountMismatch {
        /// The n of `discrete[n]`.
        declared: usize,
        /// The number of state names.
        listed: usize,
    },
    /// A probability block for a variable that was never declared.
    #[error("probability block for an undeclared variable")]
    UnknownVariable,
    /// A parent that was never declared.
    #[error("unknown parent `{0}`")]
    UnknownParent(String),
    /// A parent listed twice, or the node listed as its own parent.
    #[error("parent `{0}` listed twice or is the node itself")]
    DuplicateParent(String),
    /// A row names a state its parent does not have.
    #[error("unknown state `{state}` of parent `{parent}`")]
    UnknownState {
        /// The parent variable.
        parent: String,
        /// The state name that is not one of its states.
        state: String,
    },
    /// A row lists the wrong number of parent states.
    #[error("row ({row}) names {found} parent states, expected {expected}")]
    RowArity {
        /// The row as written.
        row: String,
        /// Number of parents.
        expected: usize,
        /// Number of states named.
        found: usize,
    },
    /// Two probability blocks for one variable.
    #[error("second probability block (first on line {first_line})")]
    DuplicateProbability {
        /// Line of the first block.
        first_line: usize,
    },
    /// A declared variable without a probability block.
    #[error("variable has no probability block")]
    MissingProbability,
    /// A row or table with the wrong number of numbers.
    #[error("{what} has {found} probabilities, expected {expected}")]
    WrongProbabilityCount {
        /// `table`, `default` or the row.
        what: String,
        /// The count the variable and its parents require.
        expected: usize,
        /// The count written.
        found: usize,
    },
    /// A probability that is negative, above one or not a number.
    #[error("{what}: probability {value} is not in [0, 1]")]
    InvalidProbability {
        /// `table`, `default` or the row.
        what: String,
        /// The offending value.
        value: f64,
    },
    /// A row whose probabilities do not sum to one.
    #[error("{what} sums to {sum}, not 1 (tolerance 1e-6)")]
    RowSum {
        /// `table`, `default` or the row.
        what: String,
        /// The sum found.
        sum: f64,
    },
    /// A parent configuration given twice.
    #[error("row ({0}) given twice")]
    DuplicateRow(String),
    /// A parent configuration with no row and no `default`.
    #[error("no row for parent states ({0}) and no default")]
    MissingRow(String),
    /// Both a `table` and rows in one block.
    #[error("a probability block holds both `table` and rows")]
    MixedTableAndRows,
    /// The parent relation has a directed cycle.
    #[error("directed cycle {}", .0.join(" -> "))]
    Cycle(Vec<String>),
    /// The network has no variables.
    #[error("network declares no variables")]
    Empty,
    /// A table whose declared size (parent states times child states) overflows or exceeds
    /// [`MAX_TABLE_ENTRIES`](crate::MAX_TABLE_ENTRIES).
    #[error(
        "table of {entries} entries ({shape}) exceeds the limit of {limit} entries",
        entries = .entries.map_or_else(|| "more than 2^64".to_string(), |e| e.to_string())
    )]
    TableTooLarge {
        /// The declared number of entries, `None` when it does not fit in 64 bits.
        entries: Option<u64>,
        /// The numbers of states multiplied, as written (`2 x 3 x 4`).
        shape: String,
        /// The limit.
        limit: usize,
    },
}

/// A query the network cannot answer as asked.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum QueryError {
    /// A variable name that is not in the network.
    #[error("unknown variable `{0}`")]
    UnknownVariable(String),
    /// A state name the variable does not have.
    #[error("variable `{variable}` has no state `{state}` (states: {})", .states.join(", "))]
    UnknownState {
        /// The variable.
        variable: String,
        /// The state asked for.
        state: String,
        /// The states it has.
        states: Vec<String>,
    },
    /// A likelihood vector of the wrong length.
    #[error(
        "soft evidence on `{variable}` has {found} values, the variable has {expected} states"
    )]
    LikelihoodLength {
        /// The variable.
        variable: String,
        /// Its number of states.
        expected: usize,
        /// Values given.
        found: usize,
    },
    /// A likelihood with a negative or non-finite entry, or all zeros.
    #[error("soft evidence on `{0}` must be finite, non-negative and not all zero")]
    InvalidLikelihood(String),
    /// The evidence has probability zero under the network.
    #[error("the evidence {evidence} has probability zero under the network")]
    ImpossibleEvidence {
        /// The evidence, as `X=x` for observations and `Y~[l0, l1]` for likelihoods.
        evidence: String,
    },
    /// Exact inference would need a table above
    /// [`MAX_TABLE_ENTRIES`](crate::MAX_TABLE_ENTRIES).
    #[error(
        "network `{network}`: eliminating `{variable}` needs a table of {entries} entries, above the limit of {limit}",
        entries = .entries.map_or_else(|| "more than 2^64".to_string(), |e| e.to_string())
    )]
    TooLarge {
        /// The network's name.
        network: String,
        /// The variable whose elimination (or clique) builds the table.
        variable: String,
        /// The number of entries the table would have, `None` when it does not fit in 64 bits.
        entries: Option<u64>,
        /// The limit.
        limit: usize,
    },
    /// The cliques of the junction tree for all marginals would together exceed
    /// [`MAX_TREE_ENTRIES`](crate::MAX_TREE_ENTRIES).
    #[error(
        "network `{network}`: the junction tree for these marginals needs {entries} entries in all, above the limit of {limit} (ask for fewer targets)"
    )]
    TreeTooLarge {
        /// The network's name.
        network: String,
        /// The number of entries of all cliques together.
        entries: u64,
        /// The limit.
        limit: usize,
    },
    /// A template asked of a part of the network that is not a tree under its root.
    #[error("`{node}` cannot be in a likelihood template rooted at `{root}`: {reason}")]
    NotATree {
        /// The root of the template.
        root: String,
        /// The node that breaks the tree shape.
        node: String,
        /// Why.
        reason: String,
    },
}
