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

mod grow;
mod space;

use crate::closed_loop::controller::{Controller, Problem, UNREACHABLE};
use grow::{One, grow, histogram_bytes, meet_sets, meet_steps, prune};
use space::{Space, paint};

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
    // The current mode of index x: its plane of (q, p, i) with dwell, else its mode axis.
    let per_mode = points * ctl.dwell_steps.unwrap_or(1) as usize;
    let current = |x: usize| x / per_mode;
    let mode_axis = keeps_mode_axis(ctl, leaves);
    // The decision and the winning tree are independent: grown side by side (each the same
    // tree as alone, so the result does not depend on the threads).
    let (decision, winning) = rayon::join(
        || {
            let mut decision = grow(
                &decision_space,
                ctl.modes(),
                |x| {
                    let s = if mode_axis { x % points } else { x };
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
            decision
        },
        || {
            let mut winning = grow(
                &states,
                2,
                |s| Some(if ctl.is_winning(s) { 0b10u64 } else { 0b01 }),
                |set| set.unwrap_or(0b11),
            );
            prune(&mut winning, meet_sets);
            winning
        },
    );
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

impl Trees {
    /// Total nodes of the trees.
    pub fn nodes(&self) -> usize {
        self.decision.nodes.len()
            + self.winning.nodes.len()
            + self.steps.as_ref().map_or(0, |t| t.nodes.len())
    }

    /// Whether the trees are exact for `ctl`, state by state: the winning tree classifies every
    /// state as the controller does, at every winning state the decision leaf is a non-empty
    /// set of modes the controller allows there (one mode if determinized; with `keep`, holding
    /// the current mode exactly where the table allows it), and with a target the steps tree
    /// gives every winning state the controller's steps.
    ///
    /// By painting ([`Trees::controller`]'s way): each leaf is a box of states, and every state
    /// of it is checked against the leaf's label — the states once per tree, whatever its
    /// depth (a walk per state cost 7·10⁶ × the depth on specs/dwell.sw, most of the trees'
    /// time). The trees must be well-formed ([`Tree::well_formed`]: `build`'s are, and a tree
    /// file's are checked when it is read); their leaves' boxes then partition the space, and
    /// that they add up to it is checked too. [`Trees::check_by_walks`] is the same check by
    /// walks.
    pub fn check(&self, ctl: &Controller) -> Result<(), String> {
        self.steps_agree(ctl)?;
        let mode_axis = keeps_mode_axis(ctl, self.leaves);
        let n = ctl.dimension();
        let at = |s: usize| {
            let mut c = vec![0i64; axes(ctl)];
            coordinates(ctl, s, &mut c);
            c
        };
        let states = Space::of(ctl, false);
        // The three trees are checked side by side; the first error in this order is reported.
        let check_winning = || -> Result<(), String> {
            let mut first: Option<String> = None;
            let mut painted = 0usize;
            paint(&states, &self.winning, Some, &mut |a, b, w| {
                painted += b - a;
                if first.is_some() {
                    return;
                }
                for s in a..b {
                    let winning = ctl.is_winning(s);
                    if w != if winning { 0b10 } else { 0b01 } {
                        first = Some(format!(
                            "state {s} at {:?} is {} but the winning tree says {w:#b}",
                            at(s),
                            if winning { "winning" } else { "losing" }
                        ));
                        return;
                    }
                }
            });
            if let Some(e) = first {
                return Err(e);
            }
            if painted != ctl.states() {
                return Err(format!(
                    "the winning tree's leaves cover {painted} indices of {}",
                    ctl.states()
                ));
            }
            Ok(())
        };
        // The decision tree: over (state, current mode) pairs with its own mode axis.
        let check_decision = || -> Result<(), String> {
            let mut first: Option<String> = None;
            let space = Space::of(ctl, mode_axis);
            let (points, per_plane) = (
                ctl.points(),
                ctl.points() * ctl.dwell_steps.unwrap_or(1) as usize,
            );
            let size = if mode_axis {
                points * ctl.modes()
            } else {
                ctl.states()
            };
            let mut painted = 0usize;
            paint(&space, &self.decision, Some, &mut |a, b, set| {
                painted += b - a;
                if first.is_some() {
                    return;
                }
                for u in a..b {
                    // The state, and the mode the tree is asked with: its own axis (Keep without
                    // dwell), or the state's mode (with dwell).
                    let s = if mode_axis { u % points } else { u };
                    let allowed = ctl.allowed.word(s);
                    if allowed == 0 {
                        continue;
                    }
                    // (A division per state: only where it is read.)
                    let current = || {
                        if mode_axis {
                            Some(u / points)
                        } else {
                            ctl.dwell_steps.map(|_| u / per_plane)
                        }
                    };
                    // The coordinates, for a message only.
                    let c = || {
                        let mut c = at(s);
                        if mode_axis {
                            c.truncate(n);
                            c.push(current().unwrap_or(0) as i64);
                        }
                        c
                    };
                    if set == 0 || set & !allowed != 0 {
                        first = Some(format!(
                            "state {s} at {:?} allows the modes {allowed:#b}; the decision tree gives {set:#b}",
                            c()
                        ));
                        return;
                    }
                    if self.leaves == Leaves::One && set.count_ones() != 1 {
                        first = Some(format!("a determinized leaf holds {set:#b} at state {s}"));
                        return;
                    }
                    if self.leaves == Leaves::Keep {
                        let kept = current().unwrap_or(0);
                        if (set ^ allowed) >> kept & 1 == 1 {
                            first = Some(format!(
                                "state {s} at {:?}: the leaf {set:#b} does not keep the current mode {kept} as the table ({allowed:#b}) does",
                                c()
                            ));
                            return;
                        }
                    }
                }
            });
            if let Some(e) = first {
                return Err(e);
            }
            if painted != size {
                return Err(format!(
                    "the decision tree's leaves cover {painted} indices of {size}"
                ));
            }
            Ok(())
        };
        let check_steps = || -> Result<(), String> {
            let mut first: Option<String> = None;
            if let (Some(tree), Some(st)) = (&self.steps, &ctl.steps) {
                let mut painted = 0usize;
                paint(&states, tree, Some, &mut |a, b, k| {
                    painted += b - a;
                    if first.is_some() {
                        return;
                    }
                    for s in a..b {
                        if ctl.is_winning(s) && k != st[s] as u64 {
                            first = Some(format!(
                                "state {s} at {:?} has {} steps; the steps tree gives {k}",
                                at(s),
                                st[s]
                            ));
                            return;
                        }
                    }
                });
                if let Some(e) = first {
                    return Err(e);
                }
                if painted != ctl.states() {
                    return Err(format!(
                        "the steps tree's leaves cover {painted} indices of {}",
                        ctl.states()
                    ));
                }
            }
            Ok(())
        };
        let (w, (d, st)) = rayon::join(check_winning, || rayon::join(check_decision, check_steps));
        w.and(d).and(st)
    }

    /// Whether the trees have a steps tree exactly where the controller has steps.
    fn steps_agree(&self, ctl: &Controller) -> Result<(), String> {
        match (&self.steps, &ctl.steps) {
            (Some(_), Some(_)) | (None, None) => Ok(()),
            (t, _) => Err(format!(
                "the controller is {} and the trees {} steps",
                ctl.problem.name(),
                if t.is_some() { "have" } else { "have no" }
            )),
        }
    }

    /// [`Trees::check`] by a walk of every tree per state: the definition, for tests.
    ///
    /// Whether the trees are exact for `ctl`, state by state: the winning tree classifies every
    /// state as the controller does, at every winning state the decision leaf is a non-empty
    /// set of modes the controller allows there (one mode if determinized), and with a target
    /// the steps tree gives every winning state the controller's steps.
    pub fn check_by_walks(&self, ctl: &Controller) -> Result<(), String> {
        self.steps_agree(ctl)?;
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
                    // Keep: the mode asked with (its own axis, or with dwell the state's mode)
                    // is in the leaf exactly where the table allows it.
                    if self.leaves == Leaves::Keep {
                        let kept = if mode_axis { current } else { c[n] as usize };
                        if (set ^ allowed) >> kept & 1 == 1 {
                            return Err(format!(
                                "state {s} at {c:?}: the leaf {set:#b} does not keep the current mode {kept} as the table ({allowed:#b}) does"
                            ));
                        }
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
mod tests;
