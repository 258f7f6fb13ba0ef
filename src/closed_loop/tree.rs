//! Decision-tree controllers: a safety controller's allowed-mode sets as an axis-aligned decision
//! tree over the symbolic state's coordinates (the lattice indices k_j, and with a dwell time the
//! mode p and the counter i), built greedily top-down and pruned bottom-up; plus a second tree
//! that tells the winning states from the losing ones, exactly.
//!
//! **What is exact.** The *decision* tree is built from the winning states only: at a losing
//! state its leaf is a don't-care. The closed loop never asks there (a winning state's chosen
//! mode leads only to winning successors under `adversarial` semantics, and the refinement moves
//! only to winning ones under `choice`), but the start (`swc_init`) and, under `choice`, every
//! successor must be told winning or not: that is what the *winning* tree answers, for every
//! symbolic state, with no don't-cares. For every winning state the decision leaf holds a
//! non-empty set of modes, each allowed there by the controller; [`Trees::check`] proves it
//! state by state, and [`build`] refuses to return trees that fail it.
//!
//! **Construction.** A node is a box of coordinates. It becomes a leaf when some mode is allowed
//! at every winning state in it (the leaf holds all such modes), or when it holds no winning
//! state (a don't-care leaf, which allows every mode). Otherwise it is split at the threshold
//! `c_axis ≤ t` that leaves the fewest states uncovered by the best single mode of each side
//! (dtControl's MaxFreq), ties broken by the smaller weighted entropy of the modes' frequencies,
//! then by the lower axis and threshold: deterministic, and integer counts throughout except
//! for the tie-break, which is computed in the same order every time.
//!
//! **Pruning.** Bottom-up, a split whose two children are leaves with sets A and B that meet
//! becomes one leaf A ∩ B (every mode of A ∩ B is allowed at every winning state of both; a
//! don't-care leaf is the set of all modes, so it takes its sibling's set).
//!
//! **Determinization** (`Leaves::One`): each leaf keeps the mode of smallest index in its set —
//! the same rule the table's lazy policy uses when the current mode is not allowed. With
//! `Leaves::Sets` the leaves keep their sets, and the lazy policy keeps the current mode
//! wherever the leaf allows it.

use crate::closed_loop::controller::{Controller, Problem};

/// What a decision leaf holds.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Leaves {
    /// One mode (determinized).
    One,
    /// Every mode the pruned tree allows there.
    Sets,
}

/// A node of a tree; the root is node 0 and a split's children have larger indices than it.
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum Node {
    /// `coordinate[axis] ≤ le` goes to `low`, else to `high`.
    Split {
        axis: usize,
        le: i64,
        low: u32,
        high: u32,
    },
    /// A set of labels, bit l for label l: the modes (decision tree), or bit 1 for winning and
    /// bit 0 for losing (winning tree).
    Leaf(u64),
}

/// A tree over the coordinates of symbolic states.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Tree {
    pub nodes: Vec<Node>,
}

impl Tree {
    /// The leaf set of the state with coordinates `c`. The walk takes at most one step per node
    /// (children have larger indices), so a malformed tree cannot loop.
    pub fn eval(&self, c: &[i64]) -> u64 {
        let mut n = 0usize;
        for _ in 0..self.nodes.len() {
            match self.nodes[n] {
                Node::Leaf(set) => return set,
                Node::Split {
                    axis,
                    le,
                    low,
                    high,
                    ..
                } => n = if c[axis] <= le { low } else { high } as usize,
            }
        }
        0
    }

    /// Nodes on the longest path from the root to a leaf (a single leaf has depth 1).
    pub fn depth(&self) -> usize {
        let mut depth = vec![1usize; self.nodes.len()];
        let mut deepest = 0;
        for n in 0..self.nodes.len() {
            if let Node::Split { low, high, .. } = self.nodes[n] {
                depth[low as usize] = depth[n] + 1;
                depth[high as usize] = depth[n] + 1;
            }
            deepest = deepest.max(depth[n]);
        }
        deepest
    }

    /// The nodes the root reaches, numbered breadth-first: children after their parent, and
    /// siblings consecutive (`high == low + 1`), which the C tables rely on.
    pub fn renumbered(&self) -> Tree {
        let mut out: Vec<Node> = Vec::new();
        let mut queue = std::collections::VecDeque::from([(0usize, usize::MAX, false)]);
        while let Some((old, parent, is_high)) = queue.pop_front() {
            let new = out.len() as u32;
            if parent != usize::MAX {
                if let Node::Split { low, high, .. } = &mut out[parent] {
                    if is_high {
                        *high = new;
                    } else {
                        *low = new;
                    }
                }
            }
            out.push(self.nodes[old].clone());
            if let Node::Split { low, high, .. } = self.nodes[old] {
                queue.push_back((low as usize, new as usize, false));
                queue.push_back((high as usize, new as usize, true));
            }
        }
        Tree { nodes: out }
    }

    pub fn leaves(&self) -> usize {
        self.nodes
            .iter()
            .filter(|n| matches!(n, Node::Leaf(_)))
            .count()
    }

    /// Whether the node list is a tree: children after their parent and in range, axes below
    /// `axes`, every node reached exactly once from the root. What a loader checks.
    pub fn well_formed(&self, axes: usize) -> Result<(), String> {
        if self.nodes.is_empty() {
            return Err("a tree has no nodes".into());
        }
        let mut parents = vec![0u32; self.nodes.len()];
        for (n, node) in self.nodes.iter().enumerate() {
            if let Node::Split {
                axis, low, high, ..
            } = *node
            {
                if axis >= axes {
                    return Err(format!("node {n} tests axis {axis}; there are {axes}"));
                }
                for child in [low, high] {
                    let c = child as usize;
                    if c <= n || c >= self.nodes.len() {
                        return Err(format!(
                            "node {n} has child {child}: children come after their parent and within the {} nodes",
                            self.nodes.len()
                        ));
                    }
                    parents[c] += 1;
                }
            }
        }
        if let Some(n) = (1..self.nodes.len()).find(|&n| parents[n] != 1) {
            return Err(format!(
                "node {n} has {} parents; every node but the root has one",
                parents[n]
            ));
        }
        Ok(())
    }
}

/// A controller as trees: the decision tree and the winning tree (module docs).
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Trees {
    pub leaves: Leaves,
    pub decision: Tree,
    pub winning: Tree,
}

/// Why a controller has no tree.
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum TreeError {
    /// A controller with a target needs its steps to the goal in the closed loop, which a tree
    /// of modes does not hold.
    Target(Problem),
    /// Leaf sets are 64-bit masks.
    TooManyModes(usize),
    /// The trees disagree with the controller (a bug in this module: never written out).
    Inexact(String),
}

impl std::fmt::Display for TreeError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            TreeError::Target(p) => write!(
                f,
                "decision trees are built for safety controllers; this one is {} and its closed loop needs the steps to {} that only the table holds: write ctrl.bin, .c or .json instead",
                p.name(),
                p.goal()
            ),
            TreeError::TooManyModes(m) => write!(
                f,
                "decision trees hold at most 64 modes; this controller has {m}"
            ),
            TreeError::Inexact(e) => write!(
                f,
                "internal error: the decision tree does not match the controller ({e}); nothing was written, please report it"
            ),
        }
    }
}

/// The coordinates of a symbolic state: the lattice indices k_j, then (with a dwell time) the
/// mode p and the counter i. Axis names for people: the state variables, `mode`, `counter`.
pub fn axes(ctl: &Controller) -> usize {
    ctl.dimension() + if ctl.dwell_steps.is_some() { 2 } else { 0 }
}

/// Paints every leaf of `tree` whose `paint(label)` is a set: the states of the leaf's box get
/// that set. Leaves are reached by an explicit stack with each node's box (the tree is
/// well-formed: every node has one parent, so each is visited once); an empty box is not
/// descended.
fn paint(
    ctl: &Controller,
    tree: &Tree,
    allowed: &mut crate::closed_loop::controller::ModeSets,
    paint: impl Fn(u64) -> Option<u64>,
) {
    let n = ctl.dimension();
    let axes = axes(ctl);
    let mut lo: Vec<i64> = ctl.lo.clone();
    let mut hi: Vec<i64> = (0..n)
        .map(|j| ctl.lo[j] + ctl.shape[j] as i64 - 1)
        .collect();
    if let Some(d) = ctl.dwell_steps {
        lo.extend([0, 0]);
        hi.extend([ctl.modes() as i64 - 1, d as i64 - 1]);
    }
    let mut stack = vec![(0usize, lo, hi)];
    while let Some((node, lo, hi)) = stack.pop() {
        if (0..axes).any(|a| lo[a] > hi[a]) {
            continue;
        }
        match tree.nodes[node] {
            Node::Leaf(label) => {
                if let Some(set) = paint(label) {
                    paint_box(ctl, allowed, &lo, &hi, set);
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

/// Gives every state of the box [lo, hi] (coordinates as [`coordinates`] numbers them, within
/// the lattice) the set `set`: one fill per row along the first axis.
fn paint_box(
    ctl: &Controller,
    allowed: &mut crate::closed_loop::controller::ModeSets,
    lo: &[i64],
    hi: &[i64],
    set: u64,
) {
    let n = ctl.dimension();
    let points = ctl.points();
    let planes: Vec<usize> = match ctl.dwell_steps {
        None => vec![0],
        Some(d) => (lo[n]..=hi[n])
            .flat_map(|p| {
                (lo[n + 1]..=hi[n + 1]).map(move |i| (p as usize) * d as usize + i as usize)
            })
            .collect(),
    };
    let rel = |j: usize, k: i64| (k - ctl.lo[j]) as usize;
    let mut k: Vec<i64> = lo[..n].to_vec();
    loop {
        // The row k[1..] of axis 0 from lo[0] to hi[0].
        let (mut base, mut stride) = (0usize, ctl.shape[0] as usize);
        for j in 1..n {
            base += rel(j, k[j]) * stride;
            stride *= ctl.shape[j] as usize;
        }
        for &plane in &planes {
            let start = plane * points + base;
            allowed.fill(start + rel(0, lo[0]), start + rel(0, hi[0]) + 1, set);
        }
        let mut j = 1;
        while j < n {
            if k[j] < hi[j] {
                k[j] += 1;
                break;
            }
            k[j] = lo[j];
            j += 1;
        }
        if j >= n {
            return;
        }
    }
}

/// The coordinates of symbolic state `s` into `c` (length [`axes`]).
pub fn coordinates(ctl: &Controller, s: usize, c: &mut [i64]) {
    let points = ctl.points();
    let (mut q, plane) = (s % points, s / points);
    for j in 0..ctl.dimension() {
        let len = ctl.shape[j] as usize;
        c[j] = ctl.lo[j] + (q % len) as i64;
        q /= len;
    }
    if let Some(n) = ctl.dwell_steps {
        let n = n as usize;
        c[ctl.dimension()] = (plane / n) as i64;
        c[ctl.dimension() + 1] = (plane % n) as i64;
    }
}

/// Builds the trees of a safety controller, and checks them against it state by state.
pub fn build(ctl: &Controller, leaves: Leaves) -> Result<Trees, TreeError> {
    if ctl.problem != Problem::Safety {
        return Err(TreeError::Target(ctl.problem));
    }
    if ctl.modes() > 64 {
        return Err(TreeError::TooManyModes(ctl.modes()));
    }
    let all = if ctl.modes() == 64 {
        u64::MAX
    } else {
        (1u64 << ctl.modes()) - 1
    };
    // Labels: 0 is "any will do" (a losing state, for the decision tree).
    let mut decision = grow(ctl, ctl.modes(), all, |s| ctl.allowed.word(s));
    prune(&mut decision);
    if leaves == Leaves::One {
        for node in &mut decision.nodes {
            if let Node::Leaf(set) = node {
                *set &= set.wrapping_neg();
            }
        }
    }
    let mut winning = grow(
        ctl,
        2,
        0b11,
        |s| if ctl.is_winning(s) { 0b10 } else { 0b01 },
    );
    prune(&mut winning);
    let trees = Trees {
        leaves,
        decision,
        winning,
    };
    // The construction is exact by design; this makes it a fact for the trees returned.
    trees.check(ctl).map_err(TreeError::Inexact)?;
    Ok(trees)
}

/// A node waiting to be grown: its index and its box (per axis, offsets [lo, hi]).
struct Pending {
    index: usize,
    lo: Vec<usize>,
    hi: Vec<usize>,
}

/// Grows a tree top-down over the states' coordinates. `label(s)` is the set of labels
/// acceptable at s (bit l for label l), 0 where any will do; a leaf's set is the intersection
/// over its labelled states (`all` if it has none).
fn grow(ctl: &Controller, labels: usize, all: u64, label: impl Fn(usize) -> u64) -> Tree {
    let axes = axes(ctl);
    let n = ctl.dimension();
    let len: Vec<usize> = (0..axes)
        .map(|j| match j {
            _ if j < n => ctl.shape[j] as usize,
            _ if j == n => ctl.modes(),
            _ => ctl.dwell_steps.unwrap_or(1) as usize,
        })
        .collect();
    let mut nodes = vec![Node::Leaf(all)];
    if n == 0 || len.contains(&0) {
        return Tree { nodes };
    }
    // State index = Σ_j c_j·stride_j (lattice axes first axis fastest, then the plane (p, i)).
    let mut stride = vec![0usize; axes];
    let mut acc = 1usize;
    for j in 0..n {
        stride[j] = acc;
        acc *= len[j];
    }
    if ctl.dwell_steps.is_some() {
        stride[n + 1] = acc;
        stride[n] = acc * len[n + 1];
    }
    let mut stack = vec![Pending {
        index: 0,
        lo: vec![0; axes],
        hi: len.iter().map(|l| l - 1).collect(),
    }];
    // Per axis and offset: labelled states, and per label the states that accept it.
    let mut count: Vec<Vec<u64>> = len.iter().map(|&l| vec![0; l]).collect();
    let mut accept: Vec<Vec<u64>> = len.iter().map(|&l| vec![0; l * labels]).collect();
    let mut run_accept = vec![0u64; labels];
    let mut c = vec![0usize; axes];
    let mut left = vec![0u64; labels];
    while let Some(node) = stack.pop() {
        for j in 0..axes {
            count[j][node.lo[j]..=node.hi[j]].fill(0);
            accept[j][node.lo[j] * labels..(node.hi[j] + 1) * labels].fill(0);
        }
        let mut inter = all;
        let mut labelled = 0u64;
        // Every run of the box along axis 0 (contiguous states), in odometer order of the
        // other axes; a run's counts go to the other axes' histograms once.
        c.copy_from_slice(&node.lo);
        loop {
            let base: usize = (1..axes).map(|j| c[j] * stride[j]).sum();
            let mut run = 0u64;
            run_accept.fill(0);
            for c0 in node.lo[0]..=node.hi[0] {
                let set = label(base + c0);
                if set != 0 {
                    run += 1;
                    inter &= set;
                    count[0][c0] += 1;
                    let row = &mut accept[0][c0 * labels..(c0 + 1) * labels];
                    let mut bits = set;
                    while bits != 0 {
                        let b = bits.trailing_zeros() as usize;
                        row[b] += 1;
                        run_accept[b] += 1;
                        bits &= bits - 1;
                    }
                }
            }
            if run > 0 {
                labelled += run;
                for j in 1..axes {
                    count[j][c[j]] += run;
                    for (a, r) in accept[j][c[j] * labels..(c[j] + 1) * labels]
                        .iter_mut()
                        .zip(&run_accept)
                    {
                        *a += r;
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
        if labelled == 0 || inter != 0 {
            nodes[node.index] = Node::Leaf(if labelled == 0 { all } else { inter });
            continue;
        }
        // The best split: fewest uncovered states, then least weighted entropy.
        let total = accept_total(&accept[0], node.lo[0], node.hi[0], labels);
        let mut best: Option<(u64, f64, usize, usize)> = None;
        for j in 0..axes {
            left.fill(0);
            let mut left_n = 0u64;
            for t in node.lo[j]..node.hi[j] {
                left_n += count[j][t];
                for (l, a) in left
                    .iter_mut()
                    .zip(&accept[j][t * labels..(t + 1) * labels])
                {
                    *l += a;
                }
                let right_n = labelled - left_n;
                let (mut lmax, mut rmax) = (0u64, 0u64);
                for (l, all) in left.iter().zip(&total) {
                    lmax = lmax.max(*l);
                    rmax = rmax.max(all - l);
                }
                let uncovered = (left_n - lmax) + (right_n - rmax);
                if best.is_some_and(|(u, ..)| uncovered > u) {
                    continue;
                }
                let h = weighted_entropy(left.iter().copied(), left_n)
                    + weighted_entropy(left.iter().zip(&total).map(|(l, a)| a - l), right_n);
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
            // Unreachable: a box of one state has a non-empty intersection (its own set).
            nodes[node.index] = Node::Leaf(inter);
            continue;
        };
        let (low, high) = (nodes.len(), nodes.len() + 1);
        nodes.push(Node::Leaf(all));
        nodes.push(Node::Leaf(all));
        let le = if axis < n {
            ctl.lo[axis] + t as i64
        } else {
            t as i64
        };
        nodes[node.index] = Node::Split {
            axis,
            le,
            low: low as u32,
            high: high as u32,
        };
        let mut hi = node.hi.clone();
        hi[axis] = t;
        let mut lo = node.lo.clone();
        lo[axis] = t + 1;
        stack.push(Pending {
            index: high,
            lo,
            hi: node.hi,
        });
        stack.push(Pending {
            index: low,
            lo: node.lo,
            hi,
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

/// Per label, the accepting states of the whole box (summed along one axis).
fn accept_total(accept: &[u64], lo: usize, hi: usize, labels: usize) -> Vec<u64> {
    let mut total = vec![0u64; labels];
    for t in lo..=hi {
        for (s, a) in total.iter_mut().zip(&accept[t * labels..(t + 1) * labels]) {
            *s += a;
        }
    }
    total
}

/// Bottom-up merging of sibling leaves whose sets meet, then renumbering of what the root
/// still reaches ([`Tree::renumbered`]).
fn prune(tree: &mut Tree) {
    for n in (0..tree.nodes.len()).rev() {
        if let Node::Split { low, high, .. } = tree.nodes[n] {
            if let (Node::Leaf(a), Node::Leaf(b)) =
                (&tree.nodes[low as usize], &tree.nodes[high as usize])
            {
                if a & b != 0 {
                    tree.nodes[n] = Node::Leaf(a & b);
                }
            }
        }
    }
    *tree = tree.renumbered();
}

impl Trees {
    /// Total nodes of both trees.
    pub fn nodes(&self) -> usize {
        self.decision.nodes.len() + self.winning.nodes.len()
    }

    /// Whether the trees are exact for `ctl`, state by state: the winning tree classifies every
    /// state as the controller does, and at every winning state the decision leaf is a
    /// non-empty set of modes the controller allows there (one mode if determinized).
    pub fn check(&self, ctl: &Controller) -> Result<(), String> {
        let mut c = vec![0i64; axes(ctl)];
        for s in 0..ctl.states() {
            coordinates(ctl, s, &mut c);
            let w = self.winning.eval(&c);
            let winning = ctl.is_winning(s);
            if w != if winning { 0b10 } else { 0b01 } {
                return Err(format!(
                    "state {s} at {c:?} is {} but the winning tree says {w:#b}",
                    if winning { "winning" } else { "losing" }
                ));
            }
            if winning {
                let set = self.decision.eval(&c);
                let allowed = ctl.allowed.word(s);
                if set == 0 || set & !allowed != 0 {
                    return Err(format!(
                        "state {s} at {c:?} allows the modes {allowed:#b}; the decision tree gives {set:#b}"
                    ));
                }
                if self.leaves == Leaves::One && set.count_ones() != 1 {
                    return Err(format!("a determinized leaf holds {set:#b} at state {s}"));
                }
            }
        }
        Ok(())
    }

    /// The controller the trees define on `ctl`'s lattice (whose masks are replaced): at a
    /// state the winning tree calls winning, the decision leaf's modes; elsewhere none.
    ///
    /// Computed by painting, not by a walk per state (issue 27: a 531-byte file declaring
    /// 65 536 × 65 535 points took 241 s by walks, a 100-deep chain hours): each leaf of the
    /// decision tree is a box of states, painted with its set row by row, then each losing
    /// leaf of the winning tree is painted empty. The cost is the trees' nodes plus the rows of
    /// their boxes plus the table's bytes, whatever the depth.
    pub fn controller(&self, mut ctl: Controller) -> Controller {
        let mut allowed =
            crate::closed_loop::controller::ModeSets::empty(ctl.modes(), ctl.states());
        paint(&ctl, &self.decision, &mut allowed, Some);
        paint(&ctl, &self.winning, &mut allowed, |w| {
            (w != 0b10).then_some(0)
        });
        ctl.allowed = allowed;
        ctl
    }

    /// [`Trees::controller`] by a walk of both trees per state: the definition, for tests.
    pub fn controller_by_walks(&self, mut ctl: Controller) -> Controller {
        let mut c = vec![0i64; axes(&ctl)];
        let mut allowed =
            crate::closed_loop::controller::ModeSets::empty(ctl.modes(), ctl.states());
        for s in 0..ctl.states() {
            coordinates(&ctl, s, &mut c);
            if self.winning.eval(&c) == 0b10 {
                let set = self.decision.eval(&c);
                for p in (0..ctl.modes()).filter(|&p| set >> p & 1 != 0) {
                    allowed.insert(s, p);
                }
            }
        }
        ctl.allowed = allowed;
        ctl
    }
}

#[cfg(test)]
mod paint_tests {
    use super::*;

    /// A random well-formed tree over `axes` axes with coordinates in `lo..=hi`, its nodes in
    /// pre-order (children after their parent, one parent each).
    fn random_tree(
        x: &mut u64,
        depth: usize,
        lo: &[i64],
        hi: &[i64],
        leaf: &dyn Fn(u64) -> u64,
        out: &mut Vec<Node>,
    ) {
        let mut next = || {
            *x ^= *x << 13;
            *x ^= *x >> 7;
            *x ^= *x << 17;
            *x
        };
        let at = out.len();
        if depth == 0 || next() % 4 == 0 {
            out.push(Node::Leaf(leaf(next())));
            return;
        }
        let axis = (next() % lo.len() as u64) as usize;
        // Sometimes outside the range: an empty side.
        let span = (hi[axis] - lo[axis] + 3) as u64;
        let le = lo[axis] - 2 + (next() % span) as i64;
        out.push(Node::Split {
            axis,
            le,
            low: 0,
            high: 0,
        });
        let low = out.len() as u32;
        random_tree(x, depth - 1, lo, hi, leaf, out);
        let high = out.len() as u32;
        random_tree(x, depth - 1, lo, hi, leaf, out);
        out[at] = Node::Split {
            axis,
            le,
            low,
            high,
        };
    }

    /// Painting gives the controller that a walk per state gives, on random trees over 1-D to
    /// 3-D lattices with and without a dwell time, for 1, 3 and 4 modes.
    #[test]
    fn painting_equals_walking() {
        let mut x = 0x2545_f491_4f6c_dd1du64;
        for case in 0..60 {
            let n = 1 + case % 3;
            let m = [1, 3, 4][case % 3];
            let dwell = (case % 2 == 1).then_some(1 + (case as u32 / 2) % 3);
            let ctl = Controller {
                spec_hash: 0,
                system: "t".into(),
                state_names: (0..n).map(|i| format!("x{i}")).collect(),
                mode_names: (0..m).map(|i| format!("{i}")).collect(),
                spacing: 0.1,
                eta: 0.1,
                epsilon: 1.0,
                tau_s: 1.0,
                lo: (0..n).map(|i| i as i64 * 3 - 4).collect(),
                shape: (0..n).map(|i| [5u64, 7, 3][i]).collect(),
                dwell_steps: dwell,
                semantics: crate::vocab::Semantics::Adversarial,
                problem: Problem::Safety,
                allowed: Default::default(),
                steps: None,
            };
            let axes = axes(&ctl);
            let mut lo: Vec<i64> = ctl.lo.clone();
            let mut hi: Vec<i64> = (0..n)
                .map(|j| ctl.lo[j] + ctl.shape[j] as i64 - 1)
                .collect();
            if let Some(d) = dwell {
                lo.extend([0, 0]);
                hi.extend([m as i64 - 1, d as i64 - 1]);
            }
            assert_eq!(lo.len(), axes);
            let full = (1u64 << m) - 1;
            let mut decision = Vec::new();
            random_tree(&mut x, 6, &lo, &hi, &|r| 1 + r % full, &mut decision);
            let mut winning = Vec::new();
            random_tree(
                &mut x,
                6,
                &lo,
                &hi,
                &|r| [0b01, 0b10][(r % 2) as usize],
                &mut winning,
            );
            let trees = Trees {
                leaves: Leaves::Sets,
                decision: Tree { nodes: decision },
                winning: Tree { nodes: winning },
            };
            trees.decision.well_formed(axes).unwrap();
            trees.winning.well_formed(axes).unwrap();
            assert_eq!(
                trees.controller(ctl.clone()),
                trees.controller_by_walks(ctl),
                "case {case}"
            );
        }
    }
}
