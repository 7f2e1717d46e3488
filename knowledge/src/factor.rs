//! Dense factors over discrete variables: the arithmetic of variable elimination.
//!
//! Every table size is computed with checked multiplication and refused above
//! [`MAX_TABLE_ENTRIES`], so no query allocates more than that many numbers per table.

/// The largest number of entries of any table the knowledge engine builds or reads: 2^27
/// (134,217,728 numbers, 1 GiB of `f64`). A CPT, a factor of variable elimination or a clique of
/// the junction tree that would be larger is refused with an error naming it.
pub const MAX_TABLE_ENTRIES: usize = 1 << 27;

/// The largest number of entries of all cliques of one junction tree together: 2^28 (2 GiB of
/// `f64`). A query of several marginals whose tree is larger is refused; single marginals, which
/// hold one clique at a time, may still be answerable.
pub const MAX_TREE_ENTRIES: usize = 1 << 28;

/// A table that would exceed [`MAX_TABLE_ENTRIES`]: its size, `None` when it overflows `u64`.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) struct TooLarge(pub Option<u64>);

/// The number of entries of a table with these numbers of states, if within the limit.
pub(crate) fn table_size(cards: impl IntoIterator<Item = usize>) -> Result<usize, TooLarge> {
    let mut size: u64 = 1;
    let mut overflow = false;
    for c in cards {
        match size.checked_mul(c as u64) {
            Some(s) => size = s,
            None => overflow = true,
        }
    }
    if overflow {
        return Err(TooLarge(None));
    }
    match usize::try_from(size) {
        Ok(s) if s <= MAX_TABLE_ENTRIES => Ok(s),
        _ => Err(TooLarge(Some(size))),
    }
}

/// A non-negative function of a few discrete variables, stored densely.
///
/// `vars` is sorted ascending; `values` is row-major over `vars` (last variable fastest).
#[derive(Debug, Clone, PartialEq)]
pub(crate) struct Factor {
    pub vars: Vec<usize>,
    pub cards: Vec<usize>,
    pub values: Vec<f64>,
}

impl Factor {
    /// A factor with no variables: a single number.
    pub fn scalar(value: f64) -> Self {
        Self {
            vars: Vec::new(),
            cards: Vec::new(),
            values: vec![value],
        }
    }

    /// A factor from values laid out row-major over `vars` in the given (any) order.
    pub fn from_layout(vars: &[usize], cards: &[usize], values: &[f64]) -> Self {
        let mut order: Vec<usize> = (0..vars.len()).collect();
        order.sort_by_key(|&i| vars[i]);
        let sorted_vars: Vec<usize> = order.iter().map(|&i| vars[i]).collect();
        let sorted_cards: Vec<usize> = order.iter().map(|&i| cards[i]).collect();
        if order.iter().enumerate().all(|(k, &i)| k == i) {
            return Self {
                vars: sorted_vars,
                cards: sorted_cards,
                values: values.to_vec(),
            };
        }
        // Strides of the source layout, read in the sorted order.
        let mut src_strides = vec![0; vars.len()];
        let mut stride = 1;
        for i in (0..vars.len()).rev() {
            src_strides[i] = stride;
            stride *= cards[i];
        }
        let strides: Vec<usize> = order.iter().map(|&i| src_strides[i]).collect();
        let mut out = vec![0.0; values.len()];
        let mut assignment = vec![0; vars.len()];
        let mut src = 0;
        for slot in out.iter_mut() {
            *slot = values[src];
            for k in (0..assignment.len()).rev() {
                assignment[k] += 1;
                src += strides[k];
                if assignment[k] < sorted_cards[k] {
                    break;
                }
                src -= strides[k] * sorted_cards[k];
                assignment[k] = 0;
            }
        }
        Self {
            vars: sorted_vars,
            cards: sorted_cards,
            values: out,
        }
    }

    /// The pointwise product, refused when its table would exceed [`MAX_TABLE_ENTRIES`].
    pub fn product(&self, other: &Factor) -> Result<Factor, TooLarge> {
        let mut vars = Vec::with_capacity(self.vars.len() + other.vars.len());
        let mut cards = Vec::with_capacity(vars.capacity());
        let (mut i, mut j) = (0, 0);
        while i < self.vars.len() || j < other.vars.len() {
            let take_self =
                j >= other.vars.len() || (i < self.vars.len() && self.vars[i] <= other.vars[j]);
            if take_self {
                if j < other.vars.len() && self.vars[i] == other.vars[j] {
                    j += 1;
                }
                vars.push(self.vars[i]);
                cards.push(self.cards[i]);
                i += 1;
            } else {
                vars.push(other.vars[j]);
                cards.push(other.cards[j]);
                j += 1;
            }
        }
        let stride_a = strides_in(&vars, &self.vars, &self.cards);
        let stride_b = strides_in(&vars, &other.vars, &other.cards);
        let size = table_size(cards.iter().copied())?;
        let mut values = Vec::with_capacity(size);
        let mut assignment = vec![0; vars.len()];
        let (mut ia, mut ib) = (0usize, 0usize);
        for _ in 0..size {
            values.push(self.values[ia] * other.values[ib]);
            for k in (0..vars.len()).rev() {
                assignment[k] += 1;
                ia += stride_a[k];
                ib += stride_b[k];
                if assignment[k] < cards[k] {
                    break;
                }
                ia -= stride_a[k] * cards[k];
                ib -= stride_b[k] * cards[k];
                assignment[k] = 0;
            }
        }
        Ok(Factor {
            vars,
            cards,
            values,
        })
    }

    /// Sums one variable out.
    pub fn sum_out(&self, var: usize) -> Factor {
        let Some(pos) = self.vars.iter().position(|&v| v == var) else {
            return self.clone();
        };
        let card = self.cards[pos];
        let inner: usize = self.cards[pos + 1..].iter().product();
        let outer: usize = self.cards[..pos].iter().product();
        let mut values = vec![0.0; outer * inner];
        for o in 0..outer {
            for s in 0..card {
                let src = (o * card + s) * inner;
                let dst = o * inner;
                for k in 0..inner {
                    values[dst + k] += self.values[src + k];
                }
            }
        }
        let mut vars = self.vars.clone();
        let mut cards = self.cards.clone();
        vars.remove(pos);
        cards.remove(pos);
        Factor {
            vars,
            cards,
            values,
        }
    }

    /// Fixes one variable to a state, removing it; a state out of range leaves all zeros.
    pub fn reduce(&self, var: usize, state: usize) -> Factor {
        let Some(pos) = self.vars.iter().position(|&v| v == var) else {
            return self.clone();
        };
        let card = self.cards[pos];
        if state >= card {
            let mut zero = self.sum_out(var);
            zero.values.iter_mut().for_each(|v| *v = 0.0);
            return zero;
        }
        let inner: usize = self.cards[pos + 1..].iter().product();
        let outer: usize = self.cards[..pos].iter().product();
        let mut values = Vec::with_capacity(outer * inner);
        for o in 0..outer {
            let src = (o * card + state) * inner;
            values.extend_from_slice(&self.values[src..src + inner]);
        }
        let mut vars = self.vars.clone();
        let mut cards = self.cards.clone();
        vars.remove(pos);
        cards.remove(pos);
        Factor {
            vars,
            cards,
            values,
        }
    }
}

/// For each variable of `all`, the stride of that variable in a factor over `sub` (0 if absent).
fn strides_in(all: &[usize], sub: &[usize], sub_cards: &[usize]) -> Vec<usize> {
    let mut sub_strides = vec![0; sub.len()];
    let mut stride = 1;
    for i in (0..sub.len()).rev() {
        sub_strides[i] = stride;
        stride *= sub_cards[i];
    }
    all.iter()
        .map(|v| {
            sub.iter()
                .position(|s| s == v)
                .map_or(0, |i| sub_strides[i])
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn product_and_sum_out_match_hand_computation() {
        // f(a, b) and g(b, c), all binary.
        let f = Factor::from_layout(&[0, 1], &[2, 2], &[0.1, 0.2, 0.3, 0.4]);
        let g = Factor::from_layout(&[1, 2], &[2, 2], &[1.0, 2.0, 3.0, 4.0]);
        let h = f.product(&g).unwrap();
        assert_eq!(h.vars, vec![0, 1, 2]);
        // h(a=1, b=0, c=1) = f(1,0) * g(0,1) = 0.3 * 2.0
        assert!((h.values[0b101] - 0.6).abs() < 1e-12);
        let s = h.sum_out(1);
        // s(a=0, c=0) = 0.1*1 + 0.2*3
        assert!((s.values[0] - 0.7).abs() < 1e-12);
        let r = h.reduce(2, 1);
        assert_eq!(r.vars, vec![0, 1]);
        assert!((r.values[3] - 0.4 * 4.0).abs() < 1e-12);
    }

    #[test]
    fn sizes_are_checked_not_wrapped() {
        assert_eq!(table_size([2, 3, 4]), Ok(24));
        assert_eq!(table_size([]), Ok(1));
        assert_eq!(table_size([1 << 14, 1 << 14]), Err(TooLarge(Some(1 << 28))));
        // 2^65 wraps to 2 in u64 arithmetic; checked multiplication reports the overflow.
        let mut cards = vec![2; 65];
        cards.push(1);
        assert_eq!(table_size(cards), Err(TooLarge(None)));
    }

    #[test]
    fn from_layout_permutes_to_sorted_order() {
        // Layout (b, a) with cards (3, 2).
        let f = Factor::from_layout(&[5, 2], &[3, 2], &[1.0, 2.0, 3.0, 4.0, 5.0, 6.0]);
        assert_eq!(f.vars, vec![2, 5]);
        // f(a=1, b=2) was at b*2 + a = 5 -> 6.0; now at a*3 + b = 5.
        assert_eq!(f.values, vec![1.0, 3.0, 5.0, 2.0, 4.0, 6.0]);
    }
}
