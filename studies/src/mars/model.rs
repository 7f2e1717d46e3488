//! The Mars knowledge network compiled for the study: the tables that sample ground truth and
//! observations, the likelihood templates of the exact belief update, and the precomputed
//! messages and sampling tables that make simulated observations cheap in planning.

use knowledge::{BayesNet, LikelihoodTemplate, QueryError, TemplateNode, VarId};

/// The number of location types the study's belief maps carry.
pub const LOCATION_TYPES: usize = 3;
/// The most rock features a network may model.
pub const MAX_FEATURES: usize = 4;

/// A log-likelihood message over the location types.
pub type LogMessage = [f64; LOCATION_TYPES];

/// Why a network cannot serve as the Mars study's knowledge.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum MarsModelError {
    /// A required variable or edge is missing, or a shape is wrong.
    #[error("the Mars study needs {0}")]
    Shape(String),
    /// The network's rock part is not a tree.
    #[error(transparent)]
    Template(#[from] QueryError),
}

/// One rock feature and the camera's observation of it.
#[derive(Debug, Clone)]
pub(crate) struct Feature {
    pub node: TemplateNode,
    /// `P(F = f | R = r)` at `r * nf + f`.
    pub given_rock: Vec<f64>,
    /// `P(Z = z | F = f)` at `f * nz + z`.
    pub observation: Vec<f64>,
    pub nf: usize,
    pub nz: usize,
}

/// The compiled Mars knowledge.
#[derive(Debug, Clone)]
pub struct MarsModel {
    pub(crate) prior: [f64; LOCATION_TYPES],
    pub(crate) log_prior: LogMessage,
    /// `P(R = r | L = l)` at `l * nr + r`.
    pub(crate) rock_given_location: Vec<f64>,
    pub(crate) nr: usize,
    pub(crate) features: Vec<Feature>,
    /// `P(B = b | L = l)` at `l * nb + b`.
    pub(crate) uv_given_location: Vec<f64>,
    /// `P(U = u | B = b)` at `b * nu + u`.
    pub(crate) reading_given_uv: Vec<f64>,
    pub(crate) nb: usize,
    pub(crate) nu: usize,
    /// Template `L -> R -> F_k`, for exact rock messages from accumulated feature likelihoods.
    pub(crate) rock_template: LikelihoodTemplate,
    /// `log P(Z_1..Z_K = combo | L)` for a rock seen once, per observation combination.
    pub(crate) combo_log_message: Vec<LogMessage>,
    /// Cumulative `P(combo | L = l)`, per location type, for sampling a fresh rock's observation.
    pub(crate) combo_cdf: Vec<Vec<f64>>,
}

fn table(net: &BayesNet, v: VarId) -> Vec<f64> {
    net.cpt(v).table.clone()
}

impl MarsModel {
    /// Compiles a network with the structure of the paper's Fig. 3: `L -> R -> F_k -> Z_k` and
    /// `L -> B -> U`, with `L` having three states.
    pub fn new(net: &BayesNet) -> Result<Self, MarsModelError> {
        let need = |name: &str| {
            net.var(name)
                .ok_or_else(|| MarsModelError::Shape(format!("a variable `{name}`")))
        };
        let (l, r, b, u) = (need("L")?, need("R")?, need("B")?, need("U")?);
        if net.card(l) != LOCATION_TYPES || !net.parents(l).is_empty() {
            return Err(MarsModelError::Shape(
                "`L` to be a root with three states".to_string(),
            ));
        }
        let only_parent = |child: VarId, parent: VarId, what: &str| {
            if net.parents(child) == [parent] {
                Ok(())
            } else {
                Err(MarsModelError::Shape(what.to_string()))
            }
        };
        only_parent(r, l, "`R` to have exactly the parent `L`")?;
        only_parent(b, l, "`B` to have exactly the parent `L`")?;
        only_parent(u, b, "`U` to have exactly the parent `B`")?;
        let feature_vars: Vec<VarId> = net.children(r).to_vec();
        if feature_vars.is_empty() || feature_vars.len() > MAX_FEATURES {
            return Err(MarsModelError::Shape(format!(
                "`R` to have between 1 and {MAX_FEATURES} feature children"
            )));
        }
        let mut observation_vars = Vec::new();
        for &f in &feature_vars {
            let name = &net.variable(f).name;
            match net.children(f) {
                [z] if net.parents(*z) == [f] && net.children(*z).is_empty() => {
                    observation_vars.push(*z)
                }
                _ => {
                    return Err(MarsModelError::Shape(format!(
                        "feature `{name}` to have exactly one observation child, a leaf"
                    )))
                }
            }
        }
        if net.card(b) > 64 || net.card(u) > 64 {
            return Err(MarsModelError::Shape(
                "`B` and `U` to have at most 64 states".to_string(),
            ));
        }
        let mut members = vec![r];
        members.extend(&feature_vars);
        let rock_template = LikelihoodTemplate::compile_members(net, l, &members)?;
        let features: Vec<Feature> = feature_vars
            .iter()
            .zip(&observation_vars)
            .map(|(&f, &z)| {
                Ok(Feature {
                    node: rock_template
                        .node(f)
                        .ok_or_else(|| MarsModelError::Shape("a feature in the template".into()))?,
                    given_rock: table(net, f),
                    observation: table(net, z),
                    nf: net.card(f),
                    nz: net.card(z),
                })
            })
            .collect::<Result<_, MarsModelError>>()?;

        // Messages of a rock seen once: the template with the observation leaves.
        let mut full_members = members.clone();
        full_members.extend(&observation_vars);
        let full = LikelihoodTemplate::compile_members(net, l, &full_members)?;
        let z_nodes: Vec<TemplateNode> = observation_vars
            .iter()
            .filter_map(|&z| full.node(z))
            .collect();
        let combos: usize = features.iter().map(|f| f.nz).product();
        let mut state = full.state();
        let mut combo_log_message = Vec::with_capacity(combos);
        let mut combo_p = vec![[0.0; LOCATION_TYPES]; combos];
        for (c, p) in combo_p.iter_mut().enumerate() {
            full.clear(&mut state);
            let mut rest = c;
            for (k, f) in features.iter().enumerate().rev() {
                full.observe(&mut state, z_nodes[k], rest % f.nz);
                rest /= f.nz;
            }
            full.root_message(&mut state, p);
            combo_log_message.push(p.map(f64::ln));
        }
        let combo_cdf = (0..LOCATION_TYPES)
            .map(|lt| {
                let mut acc = 0.0;
                combo_p
                    .iter()
                    .map(|p| {
                        acc += p[lt];
                        acc
                    })
                    .collect()
            })
            .collect();
        let prior: [f64; LOCATION_TYPES] = [
            net.cpt(l).table[0],
            net.cpt(l).table[1],
            net.cpt(l).table[2],
        ];
        Ok(Self {
            prior,
            log_prior: prior.map(f64::ln),
            rock_given_location: table(net, r),
            nr: net.card(r),
            features,
            uv_given_location: table(net, b),
            reading_given_uv: table(net, u),
            nb: net.card(b),
            nu: net.card(u),
            rock_template,
            combo_log_message,
            combo_cdf,
        })
    }

    /// The number of rock features.
    pub fn feature_count(&self) -> usize {
        self.features.len()
    }

    /// `log sum_b P(b | l) lambda(b)` for every location type.
    pub(crate) fn uv_log_message(&self, lambda_b: &[f64]) -> LogMessage {
        let mut m = [0.0; LOCATION_TYPES];
        for (l, out) in m.iter_mut().enumerate() {
            let row = &self.uv_given_location[l * self.nb..(l + 1) * self.nb];
            *out = row
                .iter()
                .zip(lambda_b)
                .map(|(p, x)| p * x)
                .sum::<f64>()
                .ln();
        }
        m
    }
}
