//! The index spaces the trees label (symbolic states, or with `keep` the pairs of a state and
//! the current mode) and painting a tree's leaves into a table, box by box.

use crate::closed_loop::controller::Controller;

use super::{Node, Tree};

/// The index space of what a tree labels: per axis the first coordinate, the number of values
/// and the stride of the index. The symbolic states (lattice axes, first fastest; with a dwell
/// time the plane (p, i), index `(p·N + i)·P + q`), or for a `Keep` decision tree without
/// dwell the pairs (q, current mode c) at index `c·P + q`.
pub(super) struct Space {
    pub(super) first: Vec<i64>,
    pub(super) len: Vec<usize>,
    pub(super) stride: Vec<usize>,
}

impl Space {
    pub(super) fn of(ctl: &Controller, mode_axis: bool) -> Space {
        let n = ctl.dimension();
        let mut first = ctl.lo.clone();
        let mut len: Vec<usize> = ctl.shape.iter().map(|&s| s as usize).collect();
        let mut stride = Vec::with_capacity(n + 2);
        let mut acc = 1usize;
        for l in &len {
            stride.push(acc);
            acc = acc.saturating_mul(*l);
        }
        if let Some(d) = ctl.dwell_steps {
            first.extend([0, 0]);
            len.extend([ctl.modes(), d as usize]);
            stride.extend([acc.saturating_mul(d as usize), acc]);
        } else if mode_axis {
            first.push(0);
            len.push(ctl.modes());
            stride.push(acc);
        }
        Space { first, len, stride }
    }

    pub(super) fn axes(&self) -> usize {
        self.len.len()
    }
}

/// Paints every leaf of `tree` whose `paint(label)` is a value: `fill(from, to, value)` gives
/// the indices `from..to` of each row of the leaf's box (in `space`) that value. Leaves are
/// reached by an explicit stack with each node's box (the tree is well-formed: every node has
/// one parent, so each is visited once); an empty box is not descended.
pub(super) fn paint(
    space: &Space,
    tree: &Tree,
    paint: impl Fn(u64) -> Option<u64>,
    fill: &mut dyn FnMut(usize, usize, u64),
) {
    let axes = space.axes();
    let lo: Vec<i64> = space.first.clone();
    let hi: Vec<i64> = (0..axes)
        .map(|j| space.first[j] + space.len[j] as i64 - 1)
        .collect();
    let mut stack = vec![(0usize, lo, hi)];
    while let Some((node, lo, hi)) = stack.pop() {
        if (0..axes).any(|a| lo[a] > hi[a]) {
            continue;
        }
        match tree.nodes[node] {
            Node::Leaf(label) => {
                if let Some(value) = paint(label) {
                    paint_box(space, &lo, &hi, value, fill);
                }
            }
            Node::Split {
                axis,
                le,
                low,
                high,
            } => {
                let (mut low_hi, mut high_lo) = (hi.clone(), lo.clone());
                low_hi[axis] = hi[axis].min(le);
                high_lo[axis] = lo[axis].max(le.saturating_add(1));
                stack.push((high as usize, high_lo, hi));
                stack.push((low as usize, lo, low_hi));
            }
        }
    }
}

/// Gives every index of the box [lo, hi] (within `space`) the value `value`: one fill per row
/// along the first axis, the other axes in odometer order.
pub(super) fn paint_box(
    space: &Space,
    lo: &[i64],
    hi: &[i64],
    value: u64,
    fill: &mut dyn FnMut(usize, usize, u64),
) {
    let axes = space.axes();
    let rel = |j: usize, k: i64| (k - space.first[j]) as usize;
    let mut k: Vec<i64> = lo.to_vec();
    loop {
        let base: usize = (1..axes).map(|j| rel(j, k[j]) * space.stride[j]).sum();
        fill(base + rel(0, lo[0]), base + rel(0, hi[0]) + 1, value);
        let mut j = 1;
        while j < axes {
            if k[j] < hi[j] {
                k[j] += 1;
                break;
            }
            k[j] = lo[j];
            j += 1;
        }
        if j >= axes {
            return;
        }
    }
}
