//! All posterior marginals in one pass: a junction tree (clique tree) built from a greedy
//! elimination order, calibrated by Hugin message passing.
//!
//! The evidence is entered into the CPT factors first (hard observations reduce them, soft
//! evidence multiplies in), barren nodes are pruned, and the moral graph of what remains is
//! triangulated by greedy elimination: at each step the variable whose elimination adds the
//! fewest fill-in edges (min-fill), or the fewest weighted by the sizes of the tables they join
//! (weighted min-fill), ties broken by the smallest clique table (min-weight). Both orders are
//! computed and the one whose cliques hold fewer entries in total is used.
//! Each eliminated variable `v` gives the clique `{v} ∪ neighbours(v)`; its parent is the clique
//! of the first variable eliminated after `v` among those neighbours, which gives a tree with the
//! running-intersection property. One upward pass (children before parents, in elimination
//! order) and one downward pass calibrate every clique; each variable's marginal is then read
//! from the smallest clique that holds it.
//!
//! Messages and beliefs are normalised as they go, so long chains do not underflow; a message
//! that sums to zero means the evidence is impossible. Every clique table is checked against
//! [`MAX_TABLE_ENTRIES`](crate::MAX_TABLE_ENTRIES), and all of them together against
//! [`MAX_TREE_ENTRIES`](crate::MAX_TREE_ENTRIES), before anything is allocated.

use std::cmp::Ordering;
use std::collections::{BTreeSet, BinaryHeap};

use crate::error::QueryError;
use crate::factor::{table_size, Factor, TooLarge, MAX_TREE_ENTRIES};
use crate::inference::Evidence;
use crate::network::{BayesNet, VarId};

/// One step of a greedy elimination order: the variable and its elimination clique (sorted,
/// including the variable itself).
pub(crate) struct Step {
    pub var: usize,
    pub clique: Vec<usize>,
}

/// How a greedy order counts the fill-in edges of a candidate.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Fill {
    /// Each fill-in edge counts one.
    Count,
    /// Each fill-in edge `a - b` counts `card(a) * card(b)`.
    Weighted,
}

/// The score of a candidate: fill-in first, then the log2 size of its clique table.
#[derive(Debug, Clone, Copy, PartialEq)]
struct Score {
    fill: f64,
    log_weight: f64,
    var: usize,
}

impl Eq for Score {}

impl Ord for Score {
    /// Reversed, so that the max-heap pops the best (smallest) candidate.
    fn cmp(&self, other: &Self) -> Ordering {
        other
            .fill
            .total_cmp(&self.fill)
            .then_with(|| other.log_weight.total_cmp(&self.log_weight))
            .then_with(|| other.var.cmp(&self.var))
    }
}

impl PartialOrd for Score {
    fn partial_cmp(&self, other: &Self) -> Option<Ordering> {
        Some(self.cmp(other))
    }
}

/// A greedy elimination order of the `eliminable` variables of the interaction graph of
/// `scopes`: min-fill or weighted min-fill (ties: min-weight), whichever gives fewer clique
/// entries in total. Variables that are in a scope but not eliminable stay in the graph and are
/// never eliminated. Fails, naming the variable, when both orders need a clique above the table
/// limit.
pub(crate) fn elimination_order<'a>(
    scopes: impl IntoIterator<Item = &'a [usize]>,
    cards: &[usize],
    eliminable: &[bool],
) -> Result<Vec<Step>, (usize, TooLarge)> {
    let n = cards.len();
    let mut adj: Vec<BTreeSet<usize>> = vec![BTreeSet::new(); n];
    for scope in scopes {
        for (i, &a) in scope.iter().enumerate() {
            for &b in &scope[i + 1..] {
                if a != b {
                    adj[a].insert(b);
                    adj[b].insert(a);
                }
            }
        }
    }
    let total = |order: &[Step]| -> f64 {
        order
            .iter()
            .map(|s| s.clique.iter().map(|&u| cards[u] as f64).product::<f64>())
            .sum()
    };
    let plain = greedy_order(adj.clone(), cards, eliminable, Fill::Count);
    let weighted = greedy_order(adj, cards, eliminable, Fill::Weighted);
    match (plain, weighted) {
        (Ok(a), Ok(b)) => Ok(if total(&b) < total(&a) { b } else { a }),
        (Ok(a), Err(_)) => Ok(a),
        (Err(_), Ok(b)) => Ok(b),
        (Err(e), Err(_)) => Err(e),
    }
}

/// One greedy order over the graph `adj`, scoring fill-in as `fill` says.
fn greedy_order(
    mut adj: Vec<BTreeSet<usize>>,
    cards: &[usize],
    eliminable: &[bool],
    fill_kind: Fill,
) -> Result<Vec<Step>, (usize, TooLarge)> {
    let n = cards.len();
    let log_card: Vec<f64> = cards.iter().map(|&c| (c.max(1) as f64).log2()).collect();
    let score = |adj: &[BTreeSet<usize>], v: usize| -> Score {
        let nb = &adj[v];
        let mut fill = 0.0;
        for (i, &a) in nb.iter().enumerate() {
            for &b in nb.iter().skip(i + 1) {
                if !adj[a].contains(&b) {
                    fill += match fill_kind {
                        Fill::Count => 1.0,
                        Fill::Weighted => cards[a] as f64 * cards[b] as f64,
                    };
                }
            }
        }
        let log_weight = log_card[v] + nb.iter().map(|&u| log_card[u]).sum::<f64>();
        Score {
            fill,
            log_weight,
            var: v,
        }
    };
    let mut current: Vec<Option<Score>> = vec![None; n];
    let mut heap = BinaryHeap::new();
    let mut remaining = 0;
    for v in (0..n).filter(|&v| eliminable.get(v).copied().unwrap_or(false)) {
        let s = score(&adj, v);
        current[v] = Some(s);
        heap.push(s);
        remaining += 1;
    }
    let mut done = vec![false; n];
    let mut order = Vec::with_capacity(remaining);
    while let Some(s) = heap.pop() {
        let v = s.var;
        if done[v] || current[v] != Some(s) {
            continue; // a stale entry
        }
        done[v] = true;
        let neighbours: Vec<usize> = adj[v].iter().copied().collect();
        let mut clique = neighbours.clone();
        clique.push(v);
        clique.sort_unstable();
        table_size(clique.iter().map(|&u| cards[u])).map_err(|e| (v, e))?;
        for (i, &a) in neighbours.iter().enumerate() {
            adj[a].remove(&v);
            for &b in &neighbours[i + 1..] {
                adj[a].insert(b);
                adj[b].insert(a);
            }
        }
        adj[v].clear();
        // The fill of a variable depends on the edges among its neighbours: those changed for
        // the neighbours of `v` and for their neighbours.
        let mut touched: BTreeSet<usize> = BTreeSet::new();
        for &a in &neighbours {
            touched.insert(a);
            touched.extend(adj[a].iter().copied());
        }
        for u in touched {
            if current[u].is_some() && !done[u] {
                let s = score(&adj, u);
                current[u] = Some(s);
                heap.push(s);
            }
        }
        order.push(Step { var: v, clique });
    }
    Ok(order)
}

/// For each variable of `vars` (sorted), its stride in a table over the sorted subset `sub`
/// whose numbers of states are `sub_cards`; 0 for variables not in `sub`.
fn strides(vars: &[usize], sub: &[usize], sub_cards: &[usize]) -> Vec<usize> {
    let mut sub_strides = vec![0; sub.len()];
    let mut stride = 1;
    for i in (0..sub.len()).rev() {
        sub_strides[i] = stride;
        stride *= sub_cards[i];
    }
    vars.iter()
        .map(|v| sub.binary_search(v).map_or(0, |i| sub_strides[i]))
        .collect()
}

/// Calls `f(i, j)` for every index `i` of a row-major table with these `cards`, with `j` the
/// index of the same assignment in a sub-table whose strides (per variable) are `strides`.
#[inline]
fn for_each_pair(cards: &[usize], strides: &[usize], mut f: impl FnMut(usize, usize)) {
    let Some(last) = cards.len().checked_sub(1) else {
        f(0, 0);
        return;
    };
    let (inner, step) = (cards[last], strides[last]);
    let mut counter = vec![0; last];
    let (mut i, mut j) = (0, 0);
    loop {
        for t in 0..inner {
            f(i + t, j + t * step);
        }
        i += inner;
        let mut k = last;
        loop {
            if k == 0 {
                return;
            }
            k -= 1;
            counter[k] += 1;
            j += strides[k];
            if counter[k] < cards[k] {
                break;
            }
            j -= strides[k] * cards[k];
            counter[k] = 0;
        }
    }
}

/// Divides by the sum; returns the sum (0 when the table is all zeros, left unchanged).
fn normalise(values: &mut [f64]) -> f64 {
    let total: f64 = values.iter().sum();
    if total > 0.0 && total.is_finite() {
        values.iter_mut().for_each(|v| *v /= total);
    }
    total
}

struct Clique {
    vars: Vec<usize>,
    cards: Vec<usize>,
    /// The variable eliminated to form the clique; the separator to the parent is the rest.
    var: usize,
    parent: Option<usize>,
    table: Vec<f64>,
}

impl BayesNet {
    /// Posterior marginals of `targets` by one calibration of a junction tree.
    pub(crate) fn junction_marginals(
        &self,
        targets: &[VarId],
        evidence: &Evidence,
    ) -> Result<Vec<Vec<f64>>, QueryError> {
        let n = self.len();
        let relevant = self.relevant(targets, evidence);
        let cards: Vec<usize> = (0..n).map(|v| self.card(VarId(v))).collect();
        let impossible = || QueryError::ImpossibleEvidence {
            evidence: evidence.describe(self),
        };

        // The CPT factors with the evidence entered; factors left without variables are numbers.
        let mut factors: Vec<Factor> = Vec::new();
        for v in (0..n).filter(|&v| relevant[v]) {
            let f = self.evidence_factor(v, evidence);
            if f.vars.is_empty() {
                if f.values.first().copied().unwrap_or(0.0) <= 0.0 {
                    return Err(impossible());
                }
            } else {
                factors.push(f);
            }
        }
        let eliminable: Vec<bool> = (0..n)
            .map(|v| relevant[v] && !evidence.hard().contains_key(&VarId(v)))
            .collect();
        let order = elimination_order(
            factors.iter().map(|f| f.vars.as_slice()),
            &cards,
            &eliminable,
        )
        .map_err(|(v, size)| QueryError::TooLarge {
            network: self.name().to_string(),
            variable: self.variable(VarId(v)).name.clone(),
            entries: size.0,
            limit: crate::MAX_TABLE_ENTRIES,
        })?;

        let mut entries: u64 = 0;
        for step in &order {
            // Each clique is within MAX_TABLE_ENTRIES, so neither product nor sum overflows.
            entries += step
                .clique
                .iter()
                .map(|&u| cards[u] as u64)
                .product::<u64>();
        }
        if entries > MAX_TREE_ENTRIES as u64 {
            return Err(QueryError::TreeTooLarge {
                network: self.name().to_string(),
                entries,
                limit: MAX_TREE_ENTRIES,
            });
        }
        let (mut cliques, position) = cliques_of(order, &cards, n);
        assign_factors(&mut cliques, &factors, &position);
        drop(factors);
        calibrate(&mut cliques, &cards).map_err(|()| impossible())?;

        // The smallest clique holding each variable.
        let mut home: Vec<Option<usize>> = vec![None; n];
        for (k, c) in cliques.iter().enumerate() {
            for &u in &c.vars {
                let better = home[u].is_none_or(|h| cliques[h].table.len() > c.table.len());
                if better {
                    home[u] = Some(k);
                }
            }
        }
        targets
            .iter()
            .map(|&t| {
                let card = cards[t.0];
                if let Some(&s) = evidence.hard().get(&t) {
                    let mut p = vec![0.0; card];
                    if let Some(slot) = p.get_mut(s) {
                        *slot = 1.0;
                    }
                    return Ok(p);
                }
                let Some(c) = home[t.0].map(|h| &cliques[h]) else {
                    // Only a variable outside every clique lands here, which cannot happen for
                    // a relevant, unobserved variable; answer from its own factor all the same.
                    return self.posterior(t, evidence);
                };
                let mut p = vec![0.0; card];
                let s = strides(&c.vars, &[t.0], &[card]);
                for_each_pair(&c.cards, &s, |i, j| p[j] += c.table[i]);
                if normalise(&mut p) <= 0.0 {
                    return Err(impossible());
                }
                Ok(p)
            })
            .collect()
    }
}

/// The cliques of an elimination order, each with its parent (the clique of the first of its
/// other variables to be eliminated) and a table of ones; and each variable's position in the
/// order.
fn cliques_of(order: Vec<Step>, cards: &[usize], n: usize) -> (Vec<Clique>, Vec<usize>) {
    let mut position = vec![usize::MAX; n];
    for (k, step) in order.iter().enumerate() {
        position[step.var] = k;
    }
    let mut cliques: Vec<Clique> = Vec::with_capacity(order.len());
    for step in order {
        let parent = step
            .clique
            .iter()
            .filter(|&&u| u != step.var)
            .map(|&u| position[u])
            .min();
        let ccards: Vec<usize> = step.clique.iter().map(|&u| cards[u]).collect();
        // Checked by `elimination_order`.
        let size: usize = ccards.iter().product();
        cliques.push(Clique {
            vars: step.clique,
            cards: ccards,
            var: step.var,
            parent,
            table: vec![1.0; size],
        });
    }
    (cliques, position)
}

/// Multiplies each factor into the clique of the first of its variables to be eliminated, which
/// holds all of them.
fn assign_factors(cliques: &mut [Clique], factors: &[Factor], position: &[usize]) {
    for f in factors {
        let Some(k) = f.vars.iter().map(|&u| position[u]).min() else {
            continue;
        };
        let Some(c) = cliques.get_mut(k) else {
            continue;
        };
        let s = strides(&c.vars, &f.vars, &f.cards);
        let table = &mut c.table;
        for_each_pair(&c.cards, &s, |i, j| table[i] *= f.values[j]);
    }
}

/// Passes messages up the tree and back down; each clique's table becomes its normalised
/// belief. `Err` when the evidence is impossible (a message or belief sums to zero).
fn calibrate(cliques: &mut [Clique], cards: &[usize]) -> Result<(), ()> {
    // Upward: children come before their parents in elimination order.
    let mut up: Vec<Vec<f64>> = Vec::with_capacity(cliques.len());
    for k in 0..cliques.len() {
        let c = &cliques[k];
        let sep: Vec<usize> = c.vars.iter().copied().filter(|&u| u != c.var).collect();
        let sep_cards: Vec<usize> = sep.iter().map(|&u| cards[u]).collect();
        let mut msg = vec![0.0; sep_cards.iter().product()];
        let s = strides(&c.vars, &sep, &sep_cards);
        for_each_pair(&c.cards, &s, |i, j| msg[j] += c.table[i]);
        if normalise(&mut msg) <= 0.0 {
            return Err(());
        }
        if let Some(p) = c.parent {
            let pc = &mut cliques[p];
            let s = strides(&pc.vars, &sep, &sep_cards);
            let table = &mut pc.table;
            for_each_pair(&pc.cards, &s, |i, j| table[i] *= msg[j]);
        }
        up.push(msg);
    }

    // Downward: parents before children; each clique's table becomes its normalised belief.
    for k in (0..cliques.len()).rev() {
        if let Some(p) = cliques[k].parent {
            let (low, high) = cliques.split_at_mut(p);
            let (child, parent) = (&mut low[k], &high[0]);
            let sep: Vec<usize> = child
                .vars
                .iter()
                .copied()
                .filter(|&u| u != child.var)
                .collect();
            let sep_cards: Vec<usize> = sep.iter().map(|&u| cards[u]).collect();
            let mut msg = vec![0.0; up[k].len()];
            let s = strides(&parent.vars, &sep, &sep_cards);
            for_each_pair(&parent.cards, &s, |i, j| msg[j] += parent.table[i]);
            for (m, u) in msg.iter_mut().zip(&up[k]) {
                *m = if *u > 0.0 { *m / u } else { 0.0 };
            }
            let s = strides(&child.vars, &sep, &sep_cards);
            let table = &mut child.table;
            for_each_pair(&child.cards, &s, |i, j| table[i] *= msg[j]);
        }
        if normalise(&mut cliques[k].table) <= 0.0 {
            return Err(());
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn pairs_follow_the_sub_table_layout() {
        // Table over (a: 2, b: 3); sub-table over b alone.
        let mut seen = Vec::new();
        for_each_pair(&[2, 3], &[0, 1], |i, j| seen.push((i, j)));
        assert_eq!(seen, vec![(0, 0), (1, 1), (2, 2), (3, 0), (4, 1), (5, 2)]);
        let mut seen = Vec::new();
        for_each_pair(&[2, 3], &[1, 0], |i, j| seen.push((i, j)));
        assert_eq!(seen, vec![(0, 0), (1, 0), (2, 0), (3, 1), (4, 1), (5, 1)]);
        let mut seen = Vec::new();
        for_each_pair(&[], &[], |i, j| seen.push((i, j)));
        assert_eq!(seen, vec![(0, 0)]);
    }

    #[test]
    fn a_chain_is_eliminated_from_its_ends_with_cliques_of_two() {
        let scopes: Vec<Vec<usize>> = (0..50).map(|i| vec![i, i + 1]).collect();
        let order =
            elimination_order(scopes.iter().map(Vec::as_slice), &[2; 51], &[true; 51]).unwrap();
        assert_eq!(order.len(), 51);
        assert!(order.iter().all(|s| s.clique.len() <= 2));
    }

    #[test]
    fn a_clique_above_the_limit_is_refused_with_its_variable() {
        // Thirty binary variables all in one factor: any elimination builds 2^30 entries.
        let scope: Vec<usize> = (0..30).collect();
        let err = elimination_order([scope.as_slice()], &[2; 30], &[true; 30])
            .err()
            .unwrap();
        assert_eq!(err.1, TooLarge(Some(1 << 30)));
    }
}
