//! Exact inference on any DAG by variable elimination: posterior marginals and joint posteriors
//! given hard evidence (a state) and soft evidence (a likelihood vector per variable).
//!
//! Each query first prunes barren nodes (those that are neither queried, observed, nor ancestors
//! of either), then eliminates the rest in a greedy min-weight order.

use std::collections::BTreeMap;

use crate::knowledge::error::QueryError;
use crate::knowledge::factor::Factor;
use crate::knowledge::network::{BayesNet, VarId};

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

    /// The posterior marginals of several variables (each computed exactly).
    pub fn posteriors(
        &self,
        targets: &[VarId],
        evidence: &Evidence,
    ) -> Result<Vec<Vec<f64>>, QueryError> {
        targets
            .iter()
            .map(|&t| self.posterior(t, evidence))
            .collect()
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
        let factor = self.eliminate(targets, evidence)?;
        let total: f64 = factor.values.iter().sum();
        if total <= 0.0 || !total.is_finite() {
            return Err(QueryError::ImpossibleEvidence);
        }
        // `factor` holds the non-observed targets in ascending order; expand observed targets as
        // one-hot and lay everything out in the order asked.
        let cards: Vec<usize> = targets.iter().map(|&t| self.card(t)).collect();
        let size: usize = cards.iter().product();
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

    /// Eliminates every variable but the non-observed `targets`; returns the unnormalised factor.
    fn eliminate(&self, targets: &[VarId], evidence: &Evidence) -> Result<Factor, QueryError> {
        let n = self.len();
        // Relevant nodes: ancestors of the targets and of all evidence.
        let mut relevant = vec![false; n];
        let mut stack: Vec<usize> = targets
            .iter()
            .chain(evidence.hard.keys())
            .chain(evidence.soft.keys())
            .map(|v| v.0)
            .collect();
        while let Some(v) = stack.pop() {
            if !relevant[v] {
                relevant[v] = true;
                stack.extend(self.parents(VarId(v)).iter().map(|p| p.0));
            }
        }

        let mut factors: Vec<Factor> = Vec::new();
        for v in (0..n).filter(|&v| relevant[v]) {
            let id = VarId(v);
            let cpt = self.cpt(id);
            let mut vars: Vec<usize> = cpt.parents.iter().map(|p| p.0).collect();
            vars.push(v);
            let cards: Vec<usize> = vars.iter().map(|&u| self.card(VarId(u))).collect();
            let mut f = Factor::from_layout(&vars, &cards, &cpt.table);
            if let Some(lik) = evidence.soft.get(&id) {
                f = f.product(&Factor::from_layout(&[v], &[lik.len()], lik));
            }
            for (&e, &s) in &evidence.hard {
                if f.vars.contains(&e.0) {
                    f = f.reduce(e.0, s);
                }
            }
            factors.push(f);
        }

        let keep: Vec<usize> = targets
            .iter()
            .filter(|t| !evidence.hard.contains_key(t))
            .map(|t| t.0)
            .collect();
        let mut to_eliminate: Vec<usize> = (0..n)
            .filter(|&v| {
                relevant[v] && !keep.contains(&v) && !evidence.hard.contains_key(&VarId(v))
            })
            .collect();

        while !to_eliminate.is_empty() {
            // Greedy min-weight: the variable whose elimination builds the smallest factor.
            let (best, _) = to_eliminate
                .iter()
                .enumerate()
                .map(|(i, &v)| {
                    let mut scope: Vec<(usize, usize)> = Vec::new();
                    for f in factors.iter().filter(|f| f.vars.contains(&v)) {
                        for (&u, &c) in f.vars.iter().zip(&f.cards) {
                            if !scope.iter().any(|(w, _)| *w == u) {
                                scope.push((u, c));
                            }
                        }
                    }
                    (i, scope.iter().map(|(_, c)| *c).product::<usize>())
                })
                .min_by_key(|&(_, w)| w)
                .unwrap_or((0, 0));
            let v = to_eliminate.swap_remove(best);
            let (with, without): (Vec<Factor>, Vec<Factor>) =
                factors.into_iter().partition(|f| f.vars.contains(&v));
            factors = without;
            if let Some(product) = with.into_iter().reduce(|a, b| a.product(&b)) {
                factors.push(product.sum_out(v));
            }
        }
        let result = factors
            .into_iter()
            .reduce(|a, b| a.product(&b))
            .unwrap_or_else(|| Factor::scalar(1.0));
        let total: f64 = result.values.iter().sum();
        if total <= 0.0 || !total.is_finite() {
            return Err(QueryError::ImpossibleEvidence);
        }
        Ok(result)
    }
}
