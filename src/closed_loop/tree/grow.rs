//! Growing a tree top-down over an index space (the split that leaves the fewest states
//! uncovered, dtControl's MaxFreq) and pruning it bottom-up; the label sets it works with.

use super::space::Space;
use super::{Node, Tree};
use crate::closed_loop::controller::UNREACHABLE;

/// The bytes of [`grow`]'s histograms for `labels` labels: one count per coordinate of every
/// axis, and one per coordinate and label.
pub(super) fn histogram_bytes(space: &Space, labels: usize) -> u128 {
    let coordinates: u128 = space.len.iter().map(|&l| l as u128).sum();
    coordinates * (labels as u128 + 1) * 8
}

/// What [`grow`] reads of a labelled state: the labels acceptable there.
pub(super) trait LabelSet: Copy + PartialEq {
    /// The labels both sets accept, if any.
    fn meet(self, other: Self) -> Option<Self>;
    /// Calls `f` with the number of every label in the set, in increasing order.
    fn each(self, f: impl FnMut(usize));
}

/// A set of at most 64 labels, bit l for label l (modes; winning or losing).
impl LabelSet for u64 {
    fn meet(self, other: u64) -> Option<u64> {
        Some(self & other).filter(|&m| m != 0)
    }

    fn each(self, mut f: impl FnMut(usize)) {
        let mut bits = self;
        while bits != 0 {
            f(bits.trailing_zeros() as usize);
            bits &= bits - 1;
        }
    }
}

/// Exactly one label, by its number (a state's steps, among the distinct values).
#[derive(Clone, Copy, PartialEq, Eq)]
pub(super) struct One(pub(super) u32);

impl LabelSet for One {
    fn meet(self, other: One) -> Option<One> {
        (self == other).then_some(self)
    }

    fn each(self, mut f: impl FnMut(usize)) {
        f(self.0 as usize)
    }
}

/// Two sibling leaves of a mode-set (or winning) tree as one: their intersection, if not empty.
pub(super) fn meet_sets(a: u64, b: u64) -> Option<u64> {
    a.meet(b)
}

/// Two sibling leaves of a steps tree as one: the same value, or one a don't-care.
pub(super) fn meet_steps(a: u64, b: u64) -> Option<u64> {
    let dont_care = UNREACHABLE as u64;
    match (a, b) {
        _ if a == b => Some(a),
        (x, y) if x == dont_care => Some(y),
        (x, y) if y == dont_care => Some(x),
        _ => None,
    }
}

/// A node waiting to be grown: its index, its box (per axis, offsets [lo, hi]) and the labels
/// its parent's box held (a superset of its own).
struct Pending {
    index: usize,
    lo: Vec<usize>,
    hi: Vec<usize>,
    labels: std::rc::Rc<Vec<usize>>,
}

/// The labels of every row of the space (the states along axis 0, the other coordinates
/// fixed) as runs of equal labels: run k covers offsets `first[k]` up to the next run's first
/// (or the row's end), with label `label[k]`; row r's runs are `row[r]..row[r + 1]`. A node's
/// scan then visits runs, not states: the labels are read once, not once per level.
pub(super) struct Runs<L> {
    first: Vec<u32>,
    label: Vec<Option<L>>,
    row: Vec<usize>,
}

/// At most this many runs per state on average, or the runs are not kept (a label that changes
/// at almost every state would cost more memory than it saves time): 1/4.
const RUNS_PER_STATE: (usize, usize) = (1, 4);

impl<L: LabelSet> Runs<L> {
    pub(super) fn of(space: &Space, label: &impl Fn(usize) -> Option<L>) -> Option<Runs<L>> {
        let len0 = space.len[0];
        let states = space.len.iter().product::<usize>();
        let rows = states / len0;
        let most = states / RUNS_PER_STATE.1 * RUNS_PER_STATE.0 + rows;
        if len0 > u32::MAX as usize {
            return None;
        }
        let (mut first, mut labels) = (Vec::new(), Vec::new());
        let mut row = Vec::with_capacity(rows + 1);
        // Rows in the order of their index: base = r·len0 (every other axis's stride is a
        // multiple of len0, Space::of).
        for r in 0..rows {
            row.push(first.len());
            let base = r * len0;
            let mut prev = None;
            for c0 in 0..len0 {
                let l = label(base + c0);
                if c0 == 0 || l != prev {
                    first.push(c0 as u32);
                    labels.push(l);
                    if first.len() > most {
                        return None;
                    }
                    prev = l;
                }
            }
        }
        row.push(first.len());
        Some(Runs {
            first,
            label: labels,
            row,
        })
    }
}

/// Grows a tree top-down over the states' coordinates. `label(s)` is the set of labels
/// acceptable at s, `None` where any will do; `leaf(set)` is the leaf that stands for the
/// meet of a box's labelled states (`None` if it has none). The labels are read once into runs
/// along axis 0 where they are long enough ([`Runs`]), else at every node.
pub(super) fn grow<L: LabelSet>(
    space: &Space,
    labels: usize,
    label: impl Fn(usize) -> Option<L>,
    leaf: impl Fn(Option<L>) -> u64,
) -> Tree {
    let runs = if space.axes() == 0 || space.len.contains(&0) {
        None
    } else {
        Runs::of(space, &label)
    };
    grow_with(space, labels, label, runs.as_ref(), leaf)
}

/// [`grow`], with the labels' runs where given (the same tree either way).
pub(super) fn grow_with<L: LabelSet>(
    space: &Space,
    labels: usize,
    label: impl Fn(usize) -> Option<L>,
    runs: Option<&Runs<L>>,
    leaf: impl Fn(Option<L>) -> u64,
) -> Tree {
    let axes = space.axes();
    let (len, stride) = (&space.len, &space.stride);
    let mut nodes = vec![Node::Leaf(leaf(None))];
    if axes == 0 || len.contains(&0) {
        return Tree { nodes };
    }
    let mut stack = vec![Pending {
        index: 0,
        lo: vec![0; axes],
        hi: len.iter().map(|l| l - 1).collect(),
        labels: std::rc::Rc::new((0..labels).collect()),
    }];
    // Per axis and offset: labelled states, and per label the states that accept it. Only the
    // entries of the labels the parent held are cleared for a node (the others are still 0):
    // with thousands of steps values, clearing every label at every node would cost more than
    // the counting.
    let mut count: Vec<Vec<u64>> = len.iter().map(|&l| vec![0; l]).collect();
    let mut accept: Vec<Vec<u64>> = len.iter().map(|&l| vec![0; l * labels]).collect();
    let mut run_accept = vec![0u64; labels];
    let mut c = vec![0usize; axes];
    let mut left = vec![0u64; labels];
    let mut total = vec![0u64; labels];
    // With runs: axis 0's histograms as differences (+1 at a run's first offset, −1 after its
    // last), summed once per node; wrapping, as the sums end non-negative.
    let len0 = len[0];
    let mut d_count = vec![0u64; if runs.is_some() { len0 + 1 } else { 0 }];
    let mut d_accept = vec![
        0u64;
        if runs.is_some() {
            (len0 + 1) * labels
        } else {
            0
        }
    ];
    while let Some(node) = stack.pop() {
        for j in 0..axes {
            count[j][node.lo[j]..=node.hi[j]].fill(0);
            for t in node.lo[j]..=node.hi[j] {
                for &l in node.labels.iter() {
                    accept[j][t * labels + l] = 0;
                }
            }
        }
        let mut inter: Option<L> = None;
        let mut conflict = false;
        let mut labelled = 0u64;
        // Every run of the box along axis 0 (contiguous states), in odometer order of the
        // other axes; a run's counts go to the other axes' histograms once.
        c.copy_from_slice(&node.lo);
        loop {
            let base: usize = (1..axes).map(|j| c[j] * stride[j]).sum();
            let mut run = 0u64;
            for &l in node.labels.iter() {
                run_accept[l] = 0;
            }
            if let Some(runs) = runs {
                let (lo0, hi0) = (node.lo[0], node.hi[0]);
                let r = base / len0;
                let (from, to) = (runs.row[r], runs.row[r + 1]);
                // The run that holds lo0 (the row's first run starts at 0).
                let mut k = from + runs.first[from..to].partition_point(|&f| f as usize <= lo0) - 1;
                while k < to && runs.first[k] as usize <= hi0 {
                    let a = (runs.first[k] as usize).max(lo0);
                    let end = if k + 1 < to {
                        runs.first[k + 1] as usize
                    } else {
                        len0
                    };
                    let b = (end - 1).min(hi0);
                    if let Some(set) = runs.label[k] {
                        let n = (b - a + 1) as u64;
                        run += n;
                        if !conflict {
                            match inter.map_or(Some(set), |i| i.meet(set)) {
                                Some(m) => inter = Some(m),
                                None => conflict = true,
                            }
                        }
                        d_count[a] = d_count[a].wrapping_add(1);
                        d_count[b + 1] = d_count[b + 1].wrapping_sub(1);
                        set.each(|l| {
                            d_accept[a * labels + l] = d_accept[a * labels + l].wrapping_add(1);
                            d_accept[(b + 1) * labels + l] =
                                d_accept[(b + 1) * labels + l].wrapping_sub(1);
                            run_accept[l] += n;
                        });
                    }
                    k += 1;
                }
            } else {
                for c0 in node.lo[0]..=node.hi[0] {
                    if let Some(set) = label(base + c0) {
                        run += 1;
                        if !conflict {
                            match inter.map_or(Some(set), |i| i.meet(set)) {
                                Some(m) => inter = Some(m),
                                None => conflict = true,
                            }
                        }
                        count[0][c0] += 1;
                        let row = &mut accept[0][c0 * labels..(c0 + 1) * labels];
                        set.each(|b| {
                            row[b] += 1;
                            run_accept[b] += 1;
                        });
                    }
                }
            }
            if run > 0 {
                labelled += run;
                for j in 1..axes {
                    count[j][c[j]] += run;
                    let row = &mut accept[j][c[j] * labels..(c[j] + 1) * labels];
                    for &l in node.labels.iter() {
                        row[l] += run_accept[l];
                    }
                }
            }
            let mut j = 1;
            while j < axes {
                if c[j] < node.hi[j] {
                    c[j] += 1;
                    break;
                }
                c[j] = node.lo[j];
                j += 1;
            }
            if j == axes {
                break;
            }
        }
        if runs.is_some() {
            // Axis 0's histograms from their differences; the differences cleared for the next
            // node (only the labels this node held were touched).
            let mut n = 0u64;
            for &l in node.labels.iter() {
                run_accept[l] = 0;
            }
            for t in node.lo[0]..=node.hi[0] {
                n = n.wrapping_add(d_count[t]);
                d_count[t] = 0;
                count[0][t] = n;
                for &l in node.labels.iter() {
                    run_accept[l] = run_accept[l].wrapping_add(d_accept[t * labels + l]);
                    d_accept[t * labels + l] = 0;
                    accept[0][t * labels + l] = run_accept[l];
                }
            }
            let t = node.hi[0] + 1;
            d_count[t] = 0;
            for &l in node.labels.iter() {
                d_accept[t * labels + l] = 0;
            }
        }
        if labelled == 0 || !conflict {
            nodes[node.index] = Node::Leaf(leaf(inter));
            continue;
        }
        // The labels of this box (the only ones its histograms hold), and their totals.
        for &l in node.labels.iter() {
            total[l] = 0;
        }
        for t in node.lo[0]..=node.hi[0] {
            for &l in node.labels.iter() {
                total[l] += accept[0][t * labels + l];
            }
        }
        let present: Vec<usize> = node
            .labels
            .iter()
            .copied()
            .filter(|&l| total[l] > 0)
            .collect();
        // The best split: fewest uncovered states, then least weighted entropy.
        let mut best: Option<(u64, f64, usize, usize)> = None;
        for j in 0..axes {
            for &l in &present {
                left[l] = 0;
            }
            let mut left_n = 0u64;
            for t in node.lo[j]..node.hi[j] {
                left_n += count[j][t];
                let row = &accept[j][t * labels..(t + 1) * labels];
                for &l in &present {
                    left[l] += row[l];
                }
                let right_n = labelled - left_n;
                let (mut lmax, mut rmax) = (0u64, 0u64);
                for &l in &present {
                    lmax = lmax.max(left[l]);
                    rmax = rmax.max(total[l] - left[l]);
                }
                let uncovered = (left_n - lmax) + (right_n - rmax);
                if best.is_some_and(|(u, ..)| uncovered > u) {
                    continue;
                }
                let h = weighted_entropy(present.iter().map(|&l| left[l]), left_n)
                    + weighted_entropy(present.iter().map(|&l| total[l] - left[l]), right_n);
                let better = match best {
                    None => true,
                    Some((u, e, _, _)) => uncovered < u || (uncovered == u && h < e),
                };
                if better {
                    best = Some((uncovered, h, j, t));
                }
            }
        }
        let Some((_, _, axis, t)) = best else {
            // Unreachable: a box of one state has no conflict (its own set).
            nodes[node.index] = Node::Leaf(leaf(inter));
            continue;
        };
        let (low, high) = (nodes.len(), nodes.len() + 1);
        nodes.push(Node::Leaf(leaf(None)));
        nodes.push(Node::Leaf(leaf(None)));
        let le = space.first[axis] + t as i64;
        nodes[node.index] = Node::Split {
            axis,
            le,
            low: low as u32,
            high: high as u32,
        };
        let present = std::rc::Rc::new(present);
        let mut hi = node.hi.clone();
        hi[axis] = t;
        let mut lo = node.lo.clone();
        lo[axis] = t + 1;
        stack.push(Pending {
            index: high,
            lo,
            hi: node.hi,
            labels: present.clone(),
        });
        stack.push(Pending {
            index: low,
            lo: node.lo,
            hi,
            labels: present,
        });
    }
    Tree { nodes }
}

/// `size` times the entropy of the labels' frequencies `counts` (0 for no counts).
fn weighted_entropy(counts: impl Iterator<Item = u64> + Clone, size: u64) -> f64 {
    let sum: u64 = counts.clone().sum();
    if sum == 0 {
        return 0.0;
    }
    let mut h = 0.0;
    for v in counts.filter(|&v| v > 0) {
        let p = v as f64 / sum as f64;
        h -= p * p.ln();
    }
    h * size as f64
}

/// Bottom-up merging of sibling leaves that `meet` makes one, then renumbering of what the
/// root still reaches ([`Tree::renumbered`]).
pub(super) fn prune(tree: &mut Tree, meet: fn(u64, u64) -> Option<u64>) {
    for n in (0..tree.nodes.len()).rev() {
        if let Node::Split { low, high, .. } = tree.nodes[n] {
            if let (&Node::Leaf(a), &Node::Leaf(b)) =
                (&tree.nodes[low as usize], &tree.nodes[high as usize])
            {
                if let Some(m) = meet(a, b) {
                    tree.nodes[n] = Node::Leaf(m);
                }
            }
        }
    }
    *tree = tree.renumbered();
}
