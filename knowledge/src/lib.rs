//! The knowledge engine: discrete Bayesian networks read from and written to BIF files, exact
//! inference for any DAG, likelihood-message templates for recursive belief updates, and
//! Dirichlet-distributed CPT rows learned online.
//!
//! Inference is exact: one marginal by variable elimination, all marginals at once by a junction
//! tree. No table (a CPT read from a file, a factor, a clique) may have more than
//! [`MAX_TABLE_ENTRIES`] = 2^27 entries; sizes are computed with checked arithmetic, and a larger
//! table is refused with a typed error naming the variable and the network (or the file's line)
//! instead of being allocated. The cliques of one junction tree may hold at most
//! [`MAX_TREE_ENTRIES`] = 2^28 entries together.

mod bif;
mod dirichlet;
mod error;
mod factor;
mod inference;
mod junction;
mod network;
mod template;

pub use bif::write_bif;
pub use dirichlet::{DirichletCpt, DirichletError, MAX_HYPER_PARAMETER};
pub use error::{BifError, BifErrorKind, QueryError, SourceSpot};
pub use factor::{MAX_TABLE_ENTRIES, MAX_TREE_ENTRIES};
pub use inference::{Evidence, JointPosterior};
pub use network::{BayesNet, BayesNetBuilder, Cpt, VarId, Variable, ROW_SUM_TOLERANCE};
pub use template::{LikelihoodTemplate, TemplateNode, TemplateState, MAX_TEMPLATE_STATES};

/// The Mars knowledge network of the paper's Sec. VI-B, as shipped with the binary.
pub const MARS_NETWORK_BIF: &str = include_str!("../networks/mars.bif");

/// The MVP knowledge network of the paper's Sec. VII (Fig. 10), as shipped with the binary.
pub const MVP_NETWORK_BIF: &str = include_str!("../networks/mvp.bif");

/// Parses the embedded MVP network.
pub fn mvp_network() -> Result<BayesNet, BifError> {
    BayesNet::from_bif_str(MVP_NETWORK_BIF, "networks/mvp.bif")
}

/// Parses the embedded Mars network.
pub fn mars_network() -> Result<BayesNet, BifError> {
    BayesNet::from_bif_str(MARS_NETWORK_BIF, "networks/mars.bif")
}
