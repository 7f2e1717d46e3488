//! Exact inference on any DAG by variable elimination: posterior marginals and joint posteriors
//! given hard evidence (a state) and soft evidence (a likelihood vector per variable).
//!
//! Each query first prunes barren nodes (those that are neither queried, observed, nor ancestors
//! of either), then eliminates the rest in a greedy min-fill order (ties: min-weight), bucket by
//! bucket. Several marginals at once are answered by one calibration of a junction tree built
//! from the same order (see `junction.rs`). No table above
//! [`MAX_TABLE_ENTRIES`] is ever built: such a query fails with [`QueryError::TooLarge`].

use std::collections::BTreeMap;

use crate::error::QueryError;
use crate::factor::{table_size, Factor, TooLarge, MAX_TABLE_ENTRIES};
use crate::junction::elimination_order;
use crate::network::{BayesNet, VarId};

/// Evidence for a query: hard observations and likelihood (soft) evidence.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Evidence {
    hard: BTreeMap<VarId, usize>,
    soft: BTreeMap<VarId, Vec<f64>>,
}

impl Evidence {
    /// No evidence.
    pub fn new() -> Self {
        Self::default()
    }

    /// Observes `variable = state` by name.
    pub fn observe(
        &mut self,
        net: &BayesNet,
        variable: &str,
        state: &str,
    ) -> Result<(), QueryError> {
        let id = net
            .var(variable)
            .ok_or_else(|| QueryError::UnknownVariable(variable.to_string()))?;
        let v = net.variable(id);
        let s = v
            .state_index(state)
            .ok_or_else(|| QueryError::UnknownState {
                variable: variable.to_string(),
                state: state.to_string(),
                states: v.states.clone(),
            })?;
        self.hard.insert(id, s);
        Ok(())
    }

    /// Observes a variable by handle and state index. The state must be in range.
    pub fn observe_index(&mut self, id: VarId, state: usize) {
        self.hard.insert(id, state);
    }

    /// Adds a likelihood vector on a variable by name; several on one variable multiply.
    pub fn likelihood(
        &mut self,
        net: &BayesNet,
        variable: &str,
        values: &[f64],
    ) -> Result<(), QueryError> {
        let id = net
            .var(variable)
            .ok_or_else(|| QueryError::UnknownVariable(variable.to_string()))?;
        self.likelihood_index(net, id, values)
    }

    /// Adds a likelihood vector on a variable by handle.
    pub fn likelihood_index(
        &mut self,
        net: &BayesNet,
        id: VarId,
        values: &[f64],
    ) -> Result<(), QueryError> {
        let name = &net.variable(id).name;
        if values.len() != net.card(id) {
            return Err(QueryError::LikelihoodLength {
                variable: name.clone(),
                expected: net.card(id),
                found: values.len(),
            });
        }
        if values.iter().any(|v| !v.is_finite() || *v < 0.0) || values.iter().all(|v| *v == 0.0) {
            return Err(QueryError::InvalidLikelihood(name.clone()));
        }
        let entry = self
            .soft
            .entry(id)
            .or_insert_with(|| vec![1.0; values.len()]);
        for (e, v) in entry.iter_mut().zip(values) {
            *e *= v;
        }
        Ok(())
    }

    /// The hard observations.
    pub fn hard(&self) -> &BTreeMap<VarId, usize> {
        &self.hard
    }

    /// The soft evidence (the product of all likelihoods given per variable).
    pub fn soft(&self) -> &BTreeMap<VarId, Vec<f64>> {
        &self.soft
    }

    /// True when there is no evidence at all.
    pub fn is_empty(&self) -> bool {
        self.hard.is_empty() && self.soft.is_empty()
    }

    /// The evidence in words: `X=x` for observations, `Y~[l0, l1]` for likelihoods.
    pub fn describe(&self, net: &BayesNet) -> String {
        // Handles of another network may be out of range: they are shown by number.
        let known = |id: VarId| (id.0 < net.len()).then(|| net.variable(id));
        let name = |id: VarId| known(id).map_or_else(|| format!("#{}", id.0), |v| v.name.clone());
        let mut parts: Vec<String> = self
            .hard
            .iter()
            .map(|(&id, &s)| {
                let state = known(id)
                    .and_then(|v| v.states.get(s).cloned())
                    .unwrap_or_else(|| format!("#{s}"));
                format!("{}={state}", name(id))
            })
            .collect();
        parts.extend(self.soft.iter().map(|(&id, lik)| {
            let values: Vec<String> = lik.iter().map(|v| format!("{v}")).collect();
            format!("{}~[{}]", name(id), values.join(", "))
        }));
        if parts.is_empty() {
            "(none)".to_string()
        } else {
            parts.join(", ")
        }
    }
}

/// A normalised joint distribution over a few variables, row-major in the order they were asked.
#[derive(Debug, Clone, PartialEq)]
pub struct JointPosterior {
    /// The variables, in the order of the query.
    pub vars: Vec<VarId>,
    /// The number of states of each.
    pub cards: Vec<usize>,
    /// The probabilities, last variable fastest.
    pub values: Vec<f64>,
}

impl BayesNet {
    /// The posterior marginal of one variable.
    pub fn posterior(&self, target: VarId, evidence: &Evidence) -> Result<Vec<f64>, QueryError> {
        Ok(self.joint_posterior(&[target], evidence)?.values)
    }

    /// The posterior marginals of several variables, all exact. One target is answered by
    /// variable elimination; several by one calibration of a junction tree, which costs about
    /// as much as two eliminations whatever the number of targets.
    pub fn posteriors(
        &self,
        targets: &[VarId],
        evidence: &Evidence,
    ) -> Result<Vec<Vec<f64>>, QueryError> {
        match targets {
            [] => Ok(Vec::new()),
            [t] => Ok(vec![self.posterior(*t, evidence)?]),
            _ => self.junction_marginals(targets, evidence),
        }
    }

    /// The probability (or, with soft evidence, the likelihood-weighted mass) of the evidence.
    pub fn evidence_probability(&self, evidence: &Evidence) -> Result<f64, QueryError> {
        let factor = self.eliminate(&[], evidence)?;
        Ok(factor.values[0])
    }

    /// The joint posterior of a set of distinct variables.
    pub fn joint_posterior(
        &self,
        targets: &[VarId],
        evidence: &Evidence,
    ) -> Result<JointPosterior, QueryError> {
        let cards: Vec<usize> = targets.iter().map(|&t| self.card(t)).collect();
        let size = table_size(cards.iter().copied())
            .map_err(|size| self.too_large(targets.first().map_or(0, |t| t.0), size))?;
        let factor = self.eliminate(targets, evidence)?;
        let total: f64 = factor.values.iter().sum();
        if total <= 0.0 || !total.is_finite() {
            return Err(QueryError::ImpossibleEvidence {
                evidence: evidence.describe(self),
            });
        }
        // `factor` holds the non-observed targets in ascending order; expand observed targets as
        // one-hot and lay everything out in the order asked.
        let mut values = vec![0.0; size];
        let mut assignment = vec![0; targets.len()];
        for slot in values.iter_mut() {
            let mut index = 0;
            let mut consistent = true;
            for (k, &t) in targets.iter().enumerate() {
                if let Some(&s) = evidence.hard.get(&t) {
                    consistent &= assignment[k] == s;
                }
            }
            if consistent {
                for (pos, &v) in factor.vars.iter().enumerate() {
                    let k = targets.iter().position(|t| t.0 == v).unwrap_or(0);
                    index = index * factor.cards[pos] + assignment[k];
                }
                *slot = factor.values[index] / total;
            }
            for k in (0..assignment.len()).rev() {
                assignment[k] += 1;
                if assignment[k] < cards[k] {
                    break;
                }
                assignment[k] = 0;
            }
        }
        Ok(JointPosterior {
            vars: targets.to_vec(),
            cards,
            values,
        })
    }

    /// Nodes that matter to a query: the targets, the evidence and their ancestors (the rest
    /// are barren and sum to one).
    pub(crate) fn relevant(&self, targets: &[VarId], evidence: &Evidence) -> Vec<bool> {
        let mut relevant = vec![false; self.len()];
        let mut stack: Vec<usize> = targets
            .iter()
            .chain(evidence.hard.keys())
            .chain(evidence.soft.keys())
            .map(|v| v.0)
            .filter(|&v| v < self.len())
            .collect();
        while let Some(v) = stack.pop() {
            if !relevant[v] {
                relevant[v] = true;
                stack.extend(self.parents(VarId(v)).iter().map(|p| p.0));
            }
        }
        relevant
    }

    /// The CPT of `v` as a factor, times its soft evidence, reduced by all hard evidence on its
    /// variables.
    pub(crate) fn evidence_factor(&self, v: usize, evidence: &Evidence) -> Factor {
        let id = VarId(v);
        let cpt = self.cpt(id);
        let mut vars: Vec<usize> = cpt.parents.iter().map(|p| p.0).collect();
        vars.push(v);
        let cards: Vec<usize> = vars.iter().map(|&u| self.card(VarId(u))).collect();
        let mut f = Factor::from_layout(&vars, &cards, &cpt.table);
        if let Some(lik) = evidence.soft.get(&id) {
            if let Some(pos) = f.vars.iter().position(|&u| u == v) {
                let inner: usize = f.cards[pos + 1..].iter().product();
                let card = f.cards[pos];
                for (i, value) in f.values.iter_mut().enumerate() {
                    *value *= lik.get((i / inner) % card).copied().unwrap_or(0.0);
                }
            }
        }
        for u in vars {
            if let Some(&s) = evidence.hard.get(&VarId(u)) {
                f = f.reduce(u, s);
            }
        }
        f
    }

    /// The error for a table above the limit, built while eliminating `var`.
    fn too_large(&self, var: usize, size: TooLarge) -> QueryError {
        QueryError::TooLarge {
            network: self.name().to_string(),
            variable: self.variable(VarId(var)).name.clone(),
            entries: size.0,
            limit: MAX_TABLE_ENTRIES,
        }
    }

    /// Eliminates every variable but the non-observed `targets`; returns the unnormalised factor.
    fn eliminate(&self, targets: &[VarId], evidence: &Evidence) -> Result<Factor, QueryError> {
        let n = self.len();
        let relevant = self.relevant(targets, evidence);
        let factors: Vec<Factor> = (0..n)
            .filter(|&v| relevant[v])
            .map(|v| self.evidence_factor(v, evidence))
            .collect();
        let keep: Vec<usize> = targets
            .iter()
            .filter(|t| !evidence.hard.contains_key(t))
            .map(|t| t.0)
            .collect();
        let eliminable: Vec<bool> = (0..n)
            .map(|v| relevant[v] && !keep.contains(&v) && !evidence.hard.contains_key(&VarId(v)))
            .collect();
        let cards: Vec<usize> = (0..n).map(|v| self.card(VarId(v))).collect();
        let order = elimination_order(
            factors.iter().map(|f| f.vars.as_slice()),
            &cards,
            &eliminable,
        )
        .map_err(|(v, size)| self.too_large(v, size))?;

        // Bucket elimination: each factor waits in the bucket of its first variable to go.
        let mut position = vec![usize::MAX; n];
        for (k, step) in order.iter().enumerate() {
            position[step.var] = k;
        }
        let mut buckets: Vec<Vec<Factor>> = vec![Vec::new(); order.len()];
        let mut rest: Vec<Factor> = Vec::new();
        let place = |f: Factor, buckets: &mut Vec<Vec<Factor>>, rest: &mut Vec<Factor>| match f
            .vars
            .iter()
            .map(|&u| position[u])
            .filter(|&k| k != usize::MAX)
            .min()
        {
            Some(k) => buckets[k].push(f),
            None => rest.push(f),
        };
        for f in factors {
            place(f, &mut buckets, &mut rest);
        }
        for (k, step) in order.iter().enumerate() {
            let with = std::mem::take(&mut buckets[k]);
            let mut product: Option<Factor> = None;
            for f in with {
                product = Some(match product {
                    None => f,
                    Some(p) => p
                        .product(&f)
                        .map_err(|size| self.too_large(step.var, size))?,
                });
            }
            if let Some(p) = product {
                place(p.sum_out(step.var), &mut buckets, &mut rest);
            }
        }
        let mut result = Factor::scalar(1.0);
        for f in rest {
            result = result.product(&f).map_err(|size| {
                let var = keep
                    .first()
                    .copied()
                    .or(f.vars.first().copied())
                    .unwrap_or(0);
                self.too_large(var, size)
            })?;
        }
        let total: f64 = result.values.iter().sum();
        if total <= 0.0 || !total.is_finite() {
            return Err(QueryError::ImpossibleEvidence {
                evidence: evidence.describe(self),
            });
        }
        Ok(result)
    }
}
