//! The planning fast path: likelihood messages up a tree-structured part of a network.
//!
//! For a template such as `L -> R -> F -> Z` (paper Eq. 6), evidence at any nodes of the tree is
//! folded into one likelihood vector over the root, `lambda(root) = P(evidence | root)`, so a
//! cell's belief is updated recursively (`belief *= lambda`, normalise) with no observation
//! history. Each edge costs O(states^2) and an update allocates nothing: all buffers live in a
//! reusable [`TemplateState`].

use crate::error::QueryError;
use crate::network::{BayesNet, VarId};

/// The largest number of states a template node may have (messages live on the stack).
pub const MAX_TEMPLATE_STATES: usize = 64;

/// A node of a compiled template.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub struct TemplateNode(usize);

#[derive(Debug, Clone)]
struct Node {
    var: VarId,
    card: usize,
    parent: Option<usize>,
    /// `P(node = y | parent = x)` at `x * card + y`.
    cpt: Vec<f64>,
    /// Offset of this node's vectors in the state buffers.
    offset: usize,
}

/// A tree of network nodes below a root, compiled for message passing.
#[derive(Debug, Clone)]
pub struct LikelihoodTemplate {
    /// Nodes in breadth-first order from the root, so every parent precedes its children.
    nodes: Vec<Node>,
    total_states: usize,
}

/// Evidence and scratch buffers for one template; reuse it across updates.
#[derive(Debug, Clone)]
pub struct TemplateState {
    evidence: Vec<f64>,
    lambda: Vec<f64>,
    observed: Vec<bool>,
    active: Vec<bool>,
}

impl LikelihoodTemplate {
    /// Compiles the template made of `root` and all its descendants. Every descendant must have
    /// exactly one parent, itself in the template.
    pub fn compile(net: &BayesNet, root: VarId) -> Result<Self, QueryError> {
        let mut members = Vec::new();
        let mut stack = vec![root];
        while let Some(v) = stack.pop() {
            for &c in net.children(v) {
                if !members.contains(&c) {
                    members.push(c);
                    stack.push(c);
                }
            }
        }
        Self::compile_members(net, root, &members)
    }

    /// Compiles the template made of `root` and the given members. Each member must have exactly
    /// one parent, which is the root or another member.
    pub fn compile_members(
        net: &BayesNet,
        root: VarId,
        members: &[VarId],
    ) -> Result<Self, QueryError> {
        let root_name = net.variable(root).name.clone();
        let not_a_tree = |v: VarId, reason: &str| QueryError::NotATree {
            root: root_name.clone(),
            node: net.variable(v).name.clone(),
            reason: reason.to_string(),
        };
        let mut nodes = vec![Node {
            var: root,
            card: net.card(root),
            parent: None,
            cpt: Vec::new(),
            offset: 0,
        }];
        let mut offset = net.card(root);
        let mut frontier = 0;
        while frontier < nodes.len() {
            let parent_var = nodes[frontier].var;
            for &c in net.children(parent_var) {
                if !members.contains(&c) {
                    continue;
                }
                if net.parents(c).len() != 1 {
                    return Err(not_a_tree(c, "it has more than one parent"));
                }
                if nodes.iter().any(|n| n.var == c) {
                    return Err(not_a_tree(c, "it is reached twice"));
                }
                let card = net.card(c);
                nodes.push(Node {
                    var: c,
                    card,
                    parent: Some(frontier),
                    cpt: net.cpt(c).table.clone(),
                    offset,
                });
                offset += card;
            }
            frontier += 1;
        }
        if let Some(&missing) = members.iter().find(|m| !nodes.iter().any(|n| n.var == **m)) {
            return Err(not_a_tree(
                missing,
                "it is not below the root through other members",
            ));
        }
        if let Some(wide) = nodes.iter().find(|n| n.card > MAX_TEMPLATE_STATES) {
            return Err(not_a_tree(wide.var, "it has more than 64 states"));
        }
        Ok(Self {
            nodes,
            total_states: offset,
        })
    }

    /// The template node of a network variable, if it is in the template.
    pub fn node(&self, var: VarId) -> Option<TemplateNode> {
        self.nodes
            .iter()
            .position(|n| n.var == var)
            .map(TemplateNode)
    }

    /// The network variable of a template node.
    pub fn var(&self, node: TemplateNode) -> VarId {
        self.nodes[node.0].var
    }

    /// The number of states of the root.
    pub fn root_card(&self) -> usize {
        self.nodes[0].card
    }

    /// Number of nodes, root included.
    pub fn len(&self) -> usize {
        self.nodes.len()
    }

    /// Always false: a template holds at least its root.
    pub fn is_empty(&self) -> bool {
        false
    }

    /// A fresh state with no evidence.
    pub fn state(&self) -> TemplateState {
        TemplateState {
            evidence: vec![1.0; self.total_states],
            lambda: vec![1.0; self.total_states],
            observed: vec![false; self.nodes.len()],
            active: vec![false; self.nodes.len()],
        }
    }

    /// Removes all evidence from a state.
    pub fn clear(&self, state: &mut TemplateState) {
        state.evidence.fill(1.0);
        state.observed.fill(false);
    }

    /// Sets hard evidence `node = s` (replacing earlier evidence on that node).
    pub fn observe(&self, state: &mut TemplateState, node: TemplateNode, s: usize) {
        let n = &self.nodes[node.0];
        let ev = &mut state.evidence[n.offset..n.offset + n.card];
        ev.fill(0.0);
        if let Some(slot) = ev.get_mut(s) {
            *slot = 1.0;
        }
        state.observed[node.0] = true;
    }

    /// Sets soft evidence on a node (replacing earlier evidence on that node). `likelihood` must
    /// have one entry per state of the node; extra entries are ignored.
    pub fn likelihood(&self, state: &mut TemplateState, node: TemplateNode, likelihood: &[f64]) {
        let n = &self.nodes[node.0];
        for (e, l) in state.evidence[n.offset..n.offset + n.card]
            .iter_mut()
            .zip(likelihood)
        {
            *e = *l;
        }
        state.observed[node.0] = true;
    }

    /// Propagates the evidence to the root and writes `P(evidence | root)` into `out` (one entry
    /// per root state). Subtrees with no evidence contribute a factor of one and are skipped.
    pub fn root_message(&self, state: &mut TemplateState, out: &mut [f64]) {
        // A node is active if it or a descendant holds evidence.
        state.active.copy_from_slice(&state.observed);
        for i in (1..self.nodes.len()).rev() {
            if state.active[i] {
                if let Some(p) = self.nodes[i].parent {
                    state.active[p] = true;
                }
            }
        }
        for (i, n) in self.nodes.iter().enumerate() {
            if state.active[i] {
                let (ev, lam) = (
                    &state.evidence[n.offset..n.offset + n.card],
                    &mut state.lambda[n.offset..n.offset + n.card],
                );
                lam.copy_from_slice(ev);
            }
        }
        // Children have larger indices than parents: fold from the leaves up.
        let mut message = [0.0f64; MAX_TEMPLATE_STATES];
        for i in (1..self.nodes.len()).rev() {
            if !state.active[i] {
                continue;
            }
            let n = &self.nodes[i];
            let Some(p) = n.parent else { continue };
            let pc = self.nodes[p].card;
            let (child_lambda, parent_offset) = (n.offset, self.nodes[p].offset);
            // message(x) = sum_y P(y | x) lambda_child(y)
            for (x, m) in message.iter_mut().enumerate().take(pc) {
                let row = &n.cpt[x * n.card..(x + 1) * n.card];
                *m = row
                    .iter()
                    .zip(&state.lambda[child_lambda..child_lambda + n.card])
                    .map(|(a, b)| a * b)
                    .sum();
            }
            for (l, m) in state.lambda[parent_offset..parent_offset + pc]
                .iter_mut()
                .zip(&message[..pc])
            {
                *l *= m;
            }
        }
        let root = &self.nodes[0];
        if state.active[0] {
            for (o, l) in out.iter_mut().zip(&state.lambda[..root.card]) {
                *o = *l;
            }
        } else {
            out.iter_mut().take(root.card).for_each(|o| *o = 1.0);
        }
    }
}
