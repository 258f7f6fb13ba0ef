//! Decision-tree controllers: a controller's allowed-mode sets as an axis-aligned decision tree
//! over the symbolic state's coordinates (the lattice indices k_j, and with a dwell time the
//! mode p and the counter i), built greedily top-down and pruned bottom-up; plus a second tree
//! that tells the winning states from the losing ones, exactly, and for every objective with a
//! target a third that gives each winning state its steps to the goal, exactly.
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
//! **Targets** (reach-avoid, reach-and-stay, recurrence). The closed loop of such a controller
//! moves only to successors with fewer steps to the goal (docs/theory.md, "Progress in the
//! closed loop"), so it needs the steps of every winning state: the *steps* tree gives them, one
//! value per leaf, equal to the table's at every winning state (a don't-care at losing ones,
//! which the winning tree covers). The controller the three trees define then has the table's
//! steps and, at every winning state, a subset of its allowed modes — each of which decreases
//! the steps (all successors under `adversarial`, one under `choice`) — so every progress
//! claim of the table holds for it, with the same bound; `swc verify` checks them again on the
//! controller read from the tree file, against the spec, as it does for ctrl.bin.
//!
//! **Construction.** A node is a box of coordinates. It becomes a leaf when some label is
//! acceptable at every labelled state in it (a decision leaf holds all such modes; a steps leaf
//! the one value), or when it holds no labelled state (a don't-care leaf: every mode, or no
//! steps). Otherwise it is split at the threshold `c_axis ≤ t` that leaves the fewest states
//! uncovered by the best single label of each side (dtControl's MaxFreq), ties broken by the
//! smaller weighted entropy of the labels' frequencies, then by the lower axis and threshold:
//! deterministic, and integer counts throughout except for the tie-break, which is computed in
//! the same order every time.
//!
//! **Pruning.** Bottom-up, a split whose two children are leaves with sets A and B that meet
//! becomes one leaf A ∩ B (every mode of A ∩ B is allowed at every winning state of both; a
//! don't-care leaf is the set of all modes, so it takes its sibling's set); two steps leaves
//! merge when they hold the same value or one is a don't-care.
//!
//! **Determinization** (`Leaves::One`): each leaf keeps the mode of smallest index in its set —
//! the same rule the table's lazy policy uses when the current mode is not allowed. With
//! `Leaves::Sets` the leaves keep their sets, and the lazy policy keeps the current mode
//! wherever the leaf allows it. Both chatter: the mode changes at leaf borders where the current
//! one was still allowed. `Leaves::Keep` asks the tree with the current mode too (the state's
//! own with a dwell time, an axis of its own without) and grows it from the labels {c} where the
//! current mode c is allowed and the allowed set where it is not, so that the leaf holds c
//! exactly where the table allows it and the closed loop switches exactly where the table's
//! does (docs/theory.md, "Trees that keep the current mode").

use crate::closed_loop::controller::{Controller, Problem, UNREACHABLE};

/// What a decision leaf holds.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Leaves {
    /// One mode (determinized).
    One,
    /// Every mode the pruned tree allows there.
    Sets,
    /// Sets that keep the current mode exactly where the table allows it: at a state where the
    /// current mode c is allowed the leaf is {c}-compatible (holds c), where it is not the leaf
    /// holds only modes allowed there, never c. The tree tests the current mode (the state's
    /// own with a dwell time, an axis of its own without), so the lazy closed loop switches
    /// exactly where the table's does.
    Keep,
}

impl Leaves {
    /// The name in tree files and on the command line.
    pub fn name(self) -> &'static str {
        match self {
            Leaves::One => "one",
            Leaves::Sets => "sets",
            Leaves::Keep => "keep",
        }
    }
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
    /// bit 0 for losing (winning tree); in a steps tree, the steps ([`UNREACHABLE`]: a
    /// don't-care).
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

/// A controller as trees: the decision tree, the winning tree and, with a target, the steps
/// tree (module docs).
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Trees {
    pub leaves: Leaves,
    pub decision: Tree,
    pub winning: Tree,
    /// Every problem but safety: the steps to the goal of each winning state.
    pub steps: Option<Tree>,
}

/// Why a controller has no tree.
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum TreeError {
    /// The steps tree's histograms (points per axis × distinct steps values, 8 bytes each)
    /// would take more than [`HISTOGRAM_LIMIT`] bytes.
    TooManySteps { values: usize, bytes: u128 },
    /// Leaf sets are 64-bit masks.
    TooManyModes(usize),
    /// The trees disagree with the controller (a bug in this module: never written out).
    Inexact(String),
}

impl std::fmt::Display for TreeError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            TreeError::TooManySteps { values, bytes } => write!(
                f,
                "the steps tree of this controller would need {} of histograms for its {values} distinct steps values, more than the {} a tree may take: write ctrl.bin, .c or .json instead",
                crate::numfmt::bytes(*bytes),
                crate::numfmt::bytes(HISTOGRAM_LIMIT)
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

/// The most memory the histograms of one tree's construction may take: per axis, one count per
/// coordinate and label (8 bytes). Reached only by a steps tree with very many distinct values.
pub const HISTOGRAM_LIMIT: u128 = 1 << 28;

/// The coordinates of a symbolic state: the lattice indices k_j, then (with a dwell time) the
/// mode p and the counter i. Axis names for people: the state variables, `mode`, `counter`.
pub fn axes(ctl: &Controller) -> usize {
    ctl.dimension() + if ctl.dwell_steps.is_some() { 2 } else { 0 }
}

/// The coordinates the decision tree tests: a symbolic state's ([`axes`]), and with
/// `Leaves::Keep` and no dwell time also the current mode (the mode applied in the period
/// before), axis `mode`. With a dwell time the state's mode is the current one already.
pub fn decision_axes(ctl: &Controller, leaves: Leaves) -> usize {
    axes(ctl) + usize::from(keeps_mode_axis(ctl, leaves))
}

/// Whether the decision tree has an axis of its own for the current mode.
fn keeps_mode_axis(ctl: &Controller, leaves: Leaves) -> bool {
    leaves == Leaves::Keep && ctl.dwell_steps.is_none()
}

/// The index space of what a tree labels: per axis the first coordinate, the number of values
/// and the stride of the index. The symbolic states (lattice axes, first fastest; with a dwell
/// time the plane (p, i), index `(p·N + i)·P + q`), or for a `Keep` decision tree without
/// dwell the pairs (q, current mode c) at index `c·P + q`.
struct Space {
    first: Vec<i64>,
    len: Vec<usize>,
    stride: Vec<usize>,
}

impl Space {
    fn of(ctl: &Controller, mode_axis: bool) -> Space {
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

    fn axes(&self) -> usize {
        self.len.len()
    }
}

/// Paints every leaf of `tree` whose `paint(label)` is a value: `fill(from, to, value)` gives
/// the indices `from..to` of each row of the leaf's box (in `space`) that value. Leaves are
/// reached by an explicit stack with each node's box (the tree is well-formed: every node has
/// one parent, so each is visited once); an empty box is not descended.
fn paint(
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
fn paint_box(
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

/// Builds the trees of a controller, and checks them against it state by state.
pub fn build(ctl: &Controller, leaves: Leaves) -> Result<Trees, TreeError> {
    if ctl.modes() > 64 {
        return Err(TreeError::TooManyModes(ctl.modes()));
    }
    let all = if ctl.modes() == 64 {
        u64::MAX
    } else {
        (1u64 << ctl.modes()) - 1
    };
    // The steps tree's labels: the distinct steps values of the winning states, numbered in
    // increasing order, and each state's number (u32::MAX where losing). Checked against the
    // histograms' budget before the decision tree is grown.
    let steps = match (&ctl.steps, ctl.problem) {
        (Some(st), p) if p != Problem::Safety => {
            let mut values: Vec<u32> = st.iter().copied().filter(|&k| k != UNREACHABLE).collect();
            values.sort_unstable();
            values.dedup();
            let bytes = histogram_bytes(&Space::of(ctl, false), values.len());
            if bytes > HISTOGRAM_LIMIT {
                return Err(TreeError::TooManySteps {
                    values: values.len(),
                    bytes,
                });
            }
            let ids: Vec<u32> = st
                .iter()
                .map(|&k| match values.binary_search(&k) {
                    Ok(i) if k != UNREACHABLE => i as u32,
                    _ => u32::MAX,
                })
                .collect();
            Some((values, ids))
        }
        _ => None,
    };
    // Labels: none where any will do (a losing state, for the decision tree). With `Keep`, at
    // (state, current mode c): {c} where c is allowed, else the allowed set (which lacks c).
    let states = Space::of(ctl, false);
    let decision_space = Space::of(ctl, keeps_mode_axis(ctl, leaves));
    let points = ctl.points();
    let current = |x: usize| match ctl.dwell_steps {
        Some(d) => x / points / d as usize,
        None => x / points,
    };
    let mut decision = grow(
        &decision_space,
        ctl.modes(),
        |x| {
            let s = if keeps_mode_axis(ctl, leaves) {
                x % points
            } else {
                x
            };
            let w = ctl.allowed.word(s);
            match leaves {
                _ if w == 0 => None,
                Leaves::Keep if w >> current(x) & 1 == 1 => Some(1u64 << current(x)),
                _ => Some(w),
            }
        },
        |set| set.unwrap_or(all),
    );
    prune(&mut decision, meet_sets);
    if leaves == Leaves::One {
        for node in &mut decision.nodes {
            if let Node::Leaf(set) = node {
                *set &= set.wrapping_neg();
            }
        }
    }
    let mut winning = grow(
        &states,
        2,
        |s| Some(if ctl.is_winning(s) { 0b10u64 } else { 0b01 }),
        |set| set.unwrap_or(0b11),
    );
    prune(&mut winning, meet_sets);
    let steps = steps.map(|(values, ids)| {
        let mut tree = grow(
            &states,
            values.len(),
            |s| (ids[s] != u32::MAX).then_some(One(ids[s])),
            |id| id.map_or(UNREACHABLE as u64, |One(i)| values[i as usize] as u64),
        );
        prune(&mut tree, meet_steps);
        tree
    });
    let trees = Trees {
        leaves,
        decision,
        winning,
        steps,
    };
    // The construction is exact by design; this makes it a fact for the trees returned.
    trees.check(ctl).map_err(TreeError::Inexact)?;
    Ok(trees)
}

/// The bytes of [`grow`]'s histograms for `labels` labels: one count per coordinate of every
/// axis, and one per coordinate and label.
fn histogram_bytes(space: &Space, labels: usize) -> u128 {
    let coordinates: u128 = space.len.iter().map(|&l| l as u128).sum();
    coordinates * (labels as u128 + 1) * 8
}

/// What [`grow`] reads of a labelled state: the labels acceptable there.
trait LabelSet: Copy {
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
struct One(u32);

impl LabelSet for One {
    fn meet(self, other: One) -> Option<One> {
        (self == other).then_some(self)
    }

    fn each(self, mut f: impl FnMut(usize)) {
        f(self.0 as usize)
    }
}

/// Two sibling leaves of a mode-set (or winning) tree as one: their intersection, if not empty.
fn meet_sets(a: u64, b: u64) -> Option<u64> {
    a.meet(b)
}

/// Two sibling leaves of a steps tree as one: the same value, or one a don't-care.
fn meet_steps(a: u64, b: u64) -> Option<u64> {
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

/// Grows a tree top-down over the states' coordinates. `label(s)` is the set of labels
/// acceptable at s, `None` where any will do; `leaf(set)` is the leaf that stands for the
/// meet of a box's labelled states (`None` if it has none).
fn grow<L: LabelSet>(
    space: &Space,
    labels: usize,
    label: impl Fn(usize) -> Option<L>,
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
fn prune(tree: &mut Tree, meet: fn(u64, u64) -> Option<u64>) {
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

impl Trees {
    /// Total nodes of the trees.
    pub fn nodes(&self) -> usize {
        self.decision.nodes.len()
            + self.winning.nodes.len()
            + self.steps.as_ref().map_or(0, |t| t.nodes.len())
    }

    /// Whether the trees are exact for `ctl`, state by state: the winning tree classifies every
    /// state as the controller does, at every winning state the decision leaf is a non-empty
    /// set of modes the controller allows there (one mode if determinized), and with a target
    /// the steps tree gives every winning state the controller's steps.
    pub fn check(&self, ctl: &Controller) -> Result<(), String> {
        match (&self.steps, &ctl.steps) {
            (Some(_), Some(_)) | (None, None) => {}
            (t, _) => {
                return Err(format!(
                    "the controller is {} and the trees {} steps",
                    ctl.problem.name(),
                    if t.is_some() { "have" } else { "have no" }
                ));
            }
        }
        let mode_axis = keeps_mode_axis(ctl, self.leaves);
        let n = ctl.dimension();
        let mut c = vec![0i64; decision_axes(ctl, self.leaves)];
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
                let allowed = ctl.allowed.word(s);
                // The current modes the decision tree is asked with: its own axis (Keep
                // without dwell), or the state's mode (with dwell), or none.
                for current in 0..if mode_axis { ctl.modes() } else { 1 } {
                    if mode_axis {
                        c[n] = current as i64;
                    }
                    let set = self.decision.eval(&c);
                    if set == 0 || set & !allowed != 0 {
                        return Err(format!(
                            "state {s} at {c:?} allows the modes {allowed:#b}; the decision tree gives {set:#b}"
                        ));
                    }
                    if self.leaves == Leaves::One && set.count_ones() != 1 {
                        return Err(format!("a determinized leaf holds {set:#b} at state {s}"));
                    }
                    let kept = if mode_axis {
                        current
                    } else {
                        c[n.min(c.len() - 1)] as usize
                    };
                    if self.leaves == Leaves::Keep && (set ^ allowed) >> kept & 1 == 1 {
                        return Err(format!(
                            "state {s} at {c:?}: the leaf {set:#b} does not keep the current mode {kept} as the table ({allowed:#b}) does"
                        ));
                    }
                }
                if let (Some(tree), Some(st)) = (&self.steps, &ctl.steps) {
                    let k = tree.eval(&c);
                    if k != st[s] as u64 {
                        return Err(format!(
                            "state {s} at {c:?} has {} steps; the steps tree gives {k}",
                            st[s]
                        ));
                    }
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
    ///
    /// With a steps tree the steps are painted the same way ([`UNREACHABLE`] where the winning
    /// tree says losing), and `ctl`'s problem is kept; without one the controller has no steps.
    ///
    /// A `Keep` decision tree without dwell labels (state, current mode c): the controller
    /// allows c at a state where the leaf there holds c — the modes the closed loop may keep.
    pub fn controller(&self, mut ctl: Controller) -> Controller {
        let mut allowed =
            crate::closed_loop::controller::ModeSets::empty(ctl.modes(), ctl.states());
        let states = Space::of(&ctl, false);
        if keeps_mode_axis(&ctl, self.leaves) {
            let points = ctl.points();
            paint(
                &Space::of(&ctl, true),
                &self.decision,
                Some,
                &mut |a, b, set| {
                    let current = a / points;
                    if set >> current & 1 == 1 {
                        for q in a % points..a % points + (b - a) {
                            allowed.insert(q, current);
                        }
                    }
                },
            );
        } else {
            paint(&states, &self.decision, Some, &mut |a, b, set| {
                allowed.fill(a, b, set)
            });
        }
        paint(
            &states,
            &self.winning,
            |w| (w != 0b10).then_some(0),
            &mut |a, b, set| allowed.fill(a, b, set),
        );
        ctl.steps = self.steps.as_ref().map(|tree| {
            let mut st = vec![UNREACHABLE; ctl.states()];
            paint(&states, tree, Some, &mut |a, b, k| {
                st[a..b].fill(u32::try_from(k).unwrap_or(UNREACHABLE))
            });
            paint(
                &states,
                &self.winning,
                |w| (w != 0b10).then_some(0),
                &mut |a, b, _| st[a..b].fill(UNREACHABLE),
            );
            st
        });
        ctl.allowed = allowed;
        ctl
    }

    /// [`Trees::controller`] by a walk of both trees per state: the definition, for tests.
    pub fn controller_by_walks(&self, mut ctl: Controller) -> Controller {
        let mode_axis = keeps_mode_axis(&ctl, self.leaves);
        let n = ctl.dimension();
        let mut c = vec![0i64; decision_axes(&ctl, self.leaves)];
        let mut allowed =
            crate::closed_loop::controller::ModeSets::empty(ctl.modes(), ctl.states());
        let mut steps = self.steps.as_ref().map(|_| vec![UNREACHABLE; ctl.states()]);
        for s in 0..ctl.states() {
            coordinates(&ctl, s, &mut c);
            if self.winning.eval(&c) == 0b10 {
                for p in 0..ctl.modes() {
                    let set = if mode_axis {
                        c[n] = p as i64;
                        self.decision.eval(&c)
                    } else {
                        self.decision.eval(&c)
                    };
                    if set >> p & 1 != 0 {
                        allowed.insert(s, p);
                    }
                }
                if let (Some(st), Some(tree)) = (&mut steps, &self.steps) {
                    st[s] = u32::try_from(tree.eval(&c)).unwrap_or(UNREACHABLE);
                }
            }
        }
        ctl.allowed = allowed;
        ctl.steps = steps;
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

    /// A steps tree whose histograms would pass the limit is refused before anything is
    /// grown: 6 000 points on a line, each with its own steps value (6 001 × 6 001 × 8 bytes).
    #[test]
    fn too_many_steps_values_are_refused() {
        let points = 6000usize;
        let mut allowed = crate::closed_loop::controller::ModeSets::empty(1, points);
        for q in 0..points {
            allowed.insert(q, 0);
        }
        let ctl = Controller {
            spec_hash: 0,
            system: "line".into(),
            state_names: vec!["x".into()],
            mode_names: vec!["go".into()],
            spacing: 0.1,
            eta: 0.1,
            epsilon: 1.0,
            tau_s: 1.0,
            lo: vec![0],
            shape: vec![points as u64],
            dwell_steps: None,
            semantics: crate::vocab::Semantics::Adversarial,
            problem: Problem::ReachAvoid,
            allowed,
            steps: Some((0..points as u32).collect()),
        };
        match build(&ctl, Leaves::One) {
            Err(TreeError::TooManySteps { values, bytes }) => {
                assert_eq!(values, points);
                assert!(bytes > HISTOGRAM_LIMIT);
            }
            other => panic!("{:?}", other.map(|t| t.nodes())),
        }
    }

    /// Painting gives the controller that a walk per state gives, on random trees over 1-D to
    /// 3-D lattices with and without a dwell time, for 1, 3 and 4 modes, with and without a
    /// steps tree.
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
            // Every other case with a target: a steps tree of small values and don't-cares.
            let steps = (case % 4 >= 2).then(|| {
                let mut nodes = Vec::new();
                random_tree(
                    &mut x,
                    6,
                    &lo,
                    &hi,
                    &|r| {
                        if r % 5 == 0 {
                            UNREACHABLE as u64
                        } else {
                            r % 7
                        }
                    },
                    &mut nodes,
                );
                Tree { nodes }
            });
            let mut ctl = ctl;
            if steps.is_some() {
                ctl.problem = Problem::ReachAvoid;
            }
            let trees = Trees {
                leaves: Leaves::Sets,
                decision: Tree { nodes: decision },
                winning: Tree { nodes: winning },
                steps,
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
