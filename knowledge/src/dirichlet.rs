//! CPT rows that are Dirichlet distributions (paper Sec. VII-C): a table that is learned during
//! the mission. Row `t` (a parent configuration) holds hyper-parameters `alpha[t][w]` over the
//! child's states; its expectation `E[theta_t][w] = alpha[t][w] / sum_k alpha[t][k]` is the CPT
//! used for inference, and evidence updates it by the conjugate rule
//! `alpha[t][w] += P(T = t, W = w | evidence)`.

use crate::error::{BifError, QueryError};
use crate::inference::Evidence;
use crate::network::{BayesNet, VarId};

/// The largest hyper-parameter a row may start with. A prior that strong is certainty (a
/// reading adds at most 1), and bounding it keeps every row's sum finite: a row of `1e308`s sums
/// to infinity and its expectation to NaN.
pub const MAX_HYPER_PARAMETER: f64 = 1e9;

/// Why a set of Dirichlet hyper-parameters is not acceptable.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum DirichletError {
    /// An entry that is zero, negative or not finite.
    #[error(
        "Dirichlet hyper-parameter {value} at row {row}, state {state} must be positive and finite"
    )]
    NonPositive {
        /// The row (parent configuration).
        row: usize,
        /// The child state.
        state: usize,
        /// The value given.
        value: f64,
    },
    /// An entry above [`MAX_HYPER_PARAMETER`].
    #[error(
        "Dirichlet hyper-parameter {value} at row {row}, state {state} is above the limit of {limit}",
        limit = MAX_HYPER_PARAMETER
    )]
    AboveLimit {
        /// The row (parent configuration).
        row: usize,
        /// The child state.
        state: usize,
        /// The value given.
        value: f64,
    },
    /// The wrong number of hyper-parameters.
    #[error("expected {expected} hyper-parameters, found {found}")]
    Arity {
        /// Rows times child states.
        expected: usize,
        /// Entries given.
        found: usize,
    },
    /// A family posterior with the wrong shape.
    #[error("the family posterior has {found} entries, expected {expected}")]
    PosteriorShape {
        /// Rows times child states.
        expected: usize,
        /// Entries given.
        found: usize,
    },
    /// The node's family cannot be queried.
    #[error(transparent)]
    Query(#[from] QueryError),
    /// The learned node has more than one parent.
    #[error("Dirichlet rows are supported for a node with exactly one parent")]
    ParentCount,
    /// The expectation could not be set as the node's table.
    #[error("the learned table was refused: {0}")]
    Table(BifError),
}

// Not `#[from]`: that would also make the table's error the variant's `source`, and a report of
// the whole chain would then print its message twice.
impl From<BifError> for DirichletError {
    fn from(e: BifError) -> Self {
        Self::Table(e)
    }
}

/// Dirichlet hyper-parameters for every row of one CPT.
#[derive(Debug, Clone, PartialEq)]
pub struct DirichletCpt {
    rows: usize,
    card: usize,
    alpha: Vec<f64>,
}

impl DirichletCpt {
    /// Every hyper-parameter set to `alpha0` (1 gives the uniform prior of the paper).
    pub fn uniform(rows: usize, card: usize, alpha0: f64) -> Result<Self, DirichletError> {
        Self::from_alpha(rows, card, vec![alpha0; rows * card])
    }

    /// Hyper-parameters given row by row.
    pub fn from_alpha(rows: usize, card: usize, alpha: Vec<f64>) -> Result<Self, DirichletError> {
        if alpha.len() != rows * card {
            return Err(DirichletError::Arity {
                expected: rows * card,
                found: alpha.len(),
            });
        }
        if let Some(i) = alpha.iter().position(|a| !a.is_finite() || *a <= 0.0) {
            return Err(DirichletError::NonPositive {
                row: i / card,
                state: i % card,
                value: alpha[i],
            });
        }
        if let Some(i) = alpha.iter().position(|a| *a > MAX_HYPER_PARAMETER) {
            return Err(DirichletError::AboveLimit {
                row: i / card,
                state: i % card,
                value: alpha[i],
            });
        }
        Ok(Self { rows, card, alpha })
    }

    /// Replaces the hyper-parameters of one row.
    pub fn set_row(&mut self, row: usize, alpha: &[f64]) -> Result<(), DirichletError> {
        if alpha.len() != self.card || row >= self.rows {
            return Err(DirichletError::Arity {
                expected: self.card,
                found: alpha.len(),
            });
        }
        if let Some(i) = alpha.iter().position(|a| !a.is_finite() || *a <= 0.0) {
            return Err(DirichletError::NonPositive {
                row,
                state: i,
                value: alpha[i],
            });
        }
        if let Some(i) = alpha.iter().position(|a| *a > MAX_HYPER_PARAMETER) {
            return Err(DirichletError::AboveLimit {
                row,
                state: i,
                value: alpha[i],
            });
        }
        self.alpha[row * self.card..(row + 1) * self.card].copy_from_slice(alpha);
        Ok(())
    }

    /// Number of rows (parent configurations).
    pub fn rows(&self) -> usize {
        self.rows
    }

    /// Number of child states.
    pub fn card(&self) -> usize {
        self.card
    }

    /// The hyper-parameters, row-major.
    pub fn alpha(&self) -> &[f64] {
        &self.alpha
    }

    /// `E[theta[row][state]]`.
    pub fn expected(&self, row: usize, state: usize) -> f64 {
        let r = &self.alpha[row * self.card..(row + 1) * self.card];
        r[state] / r.iter().sum::<f64>()
    }

    /// Writes the expected table (row-major, rows normalised) into `out`.
    pub fn expectation_into(&self, out: &mut [f64]) {
        for (r, o) in self.alpha.chunks(self.card).zip(out.chunks_mut(self.card)) {
            let sum: f64 = r.iter().sum();
            for (ov, a) in o.iter_mut().zip(r) {
                *ov = a / sum;
            }
        }
    }

    /// The expected table as a new vector.
    pub fn expectation(&self) -> Vec<f64> {
        let mut out = vec![0.0; self.alpha.len()];
        self.expectation_into(&mut out);
        out
    }

    /// The conjugate update: adds a family posterior `P(parent = t, child = w | evidence)`
    /// (row-major, one entry per hyper-parameter) to the hyper-parameters.
    pub fn update(&mut self, family_posterior: &[f64]) -> Result<(), DirichletError> {
        if family_posterior.len() != self.alpha.len() {
            return Err(DirichletError::PosteriorShape {
                expected: self.alpha.len(),
                found: family_posterior.len(),
            });
        }
        for (a, p) in self.alpha.iter_mut().zip(family_posterior) {
            *a += p;
        }
        Ok(())
    }

    /// One step of online learning on a network node with one parent: sets the node's table to
    /// the current expectation, queries the family posterior given `evidence`, and updates the
    /// hyper-parameters with it. Returns that family posterior.
    pub fn learn(
        &mut self,
        net: &mut BayesNet,
        child: VarId,
        evidence: &Evidence,
    ) -> Result<Vec<f64>, DirichletError> {
        let [parent] = net.parents(child) else {
            return Err(DirichletError::ParentCount);
        };
        let parent = *parent;
        let expected = self.expectation();
        net.set_table(child, expected)?;
        let joint = net.joint_posterior(&[parent, child], evidence)?;
        self.update(&joint.values)?;
        Ok(joint.values)
    }
}
