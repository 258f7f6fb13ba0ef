//! Game arenas over the base graph: who the states are, which actions (slots) each has, and
//! their successors and predecessors. The solver in `synthesis` is written once against
//! [`Arena`]; the two arenas differ only in bookkeeping.
//!
//! A *slot* is one (state, action) pair; slots of a state are contiguous. Per-slot counters are
//! `u8`: a row has at most a handful of successors (≤ 4 for n = 2; the η-ball holds few lattice
//! points). Should a row ever have more than 255, the counter saturates, which can only make the
//! safety game kill an action early — smaller winning sets, never unsound ones.

use crate::abstraction::{Abstraction, Csr};
use crate::syntax::ast::Semantics;
use rayon::prelude::*;
use std::ops::Range;

/// A finite game graph for the synthesis fixed points.
pub trait Arena {
    fn states(&self) -> usize;
    fn modes(&self) -> usize;
    /// The lattice point of state `s`.
    fn point(&self, s: usize) -> usize;
    /// The slots (actions) of state `s`.
    fn slots(&self, s: usize) -> Range<usize>;
    /// The state a slot belongs to.
    fn owner(&self, slot: usize) -> usize;
    /// The mode a slot chooses.
    fn action(&self, slot: usize) -> usize;
    /// Calls `f` with every successor state of `slot`.
    fn successors(&self, slot: usize, f: impl FnMut(usize));
    /// Calls `f(slot, owner, owner's slots)` for every slot that has `t` among its successors
    /// (once per slot). The owner is passed because the enumeration knows it: recomputing it
    /// from the slot costs divisions on the hottest path.
    fn predecessors(&self, t: usize, f: impl FnMut(usize, usize, Range<usize>));
    /// Calls `f(state, slots, forced)` for every state in index order, where `forced` is the
    /// mode of the single slot of a state that may not switch, and `None` when slot k of the
    /// range chooses mode k − start.
    fn for_each_state(&self, f: impl FnMut(usize, Range<usize>, Option<usize>));
    /// Per slot: its number of successors (saturating at 255).
    fn successor_counts(&self) -> Vec<u8>;
    /// Per slot, with W = all states whose point is safe: adversarial — 1 if the slot has
    /// successors and all are in W, else 0; choice — the number of successors in W. Slots of
    /// states outside W are 0, so "some slot is nonzero" is exactly "the state is in W".
    fn initial_counts(&self, safe: &[bool], semantics: Semantics) -> Vec<u8>;
}

/// The per-(point q, mode) value of [`Arena::initial_counts`] (with `safe`) and
/// [`Arena::successor_counts`] (without).
fn row_value(q: usize, row: &[u32], safe: Option<&[bool]>, semantics: Semantics) -> u8 {
    let Some(safe) = safe else {
        return row.len().min(255) as u8;
    };
    if !safe[q] {
        return 0;
    }
    let inside = row.iter().filter(|&&t| safe[t as usize]).count();
    match semantics {
        Semantics::Adversarial => (!row.is_empty() && inside == row.len()) as u8,
        Semantics::Choice => inside.min(255) as u8,
    }
}

/// [`row_value`] for every point of one mode, in parallel over fixed chunks.
fn mode_values(post: &Csr, safe: Option<&[bool]>, semantics: Semantics) -> Vec<u8> {
    let mut v = vec![0u8; post.rows()];
    v.par_chunks_mut(CHUNK).enumerate().for_each(|(c, out)| {
        for (k, x) in out.iter_mut().enumerate() {
            let q = c * CHUNK + k;
            *x = row_value(q, post.row(q), safe, semantics);
        }
    });
    v
}

const CHUNK: usize = 16384;

/// Thm 4.1 abstractions: states are lattice points q, slot q·m + p applies mode p.
pub struct PlainArena<'a> {
    a: &'a Abstraction,
    preds: &'a [Csr],
    m: usize,
}

impl<'a> PlainArena<'a> {
    pub fn new(a: &'a Abstraction, preds: &'a [Csr]) -> Self {
        PlainArena {
            a,
            preds,
            m: a.modes(),
        }
    }

    fn per_row(&self, safe: Option<&[bool]>, semantics: Semantics) -> Vec<u8> {
        let mut out = vec![0u8; self.a.points() * self.m];
        for (p, post) in self.a.posts.iter().enumerate() {
            for (q, v) in mode_values(post, safe, semantics).into_iter().enumerate() {
                out[q * self.m + p] = v;
            }
        }
        out
    }
}

impl Arena for PlainArena<'_> {
    fn states(&self) -> usize {
        self.a.points()
    }
    fn modes(&self) -> usize {
        self.m
    }
    fn point(&self, s: usize) -> usize {
        s
    }
    fn slots(&self, s: usize) -> Range<usize> {
        s * self.m..(s + 1) * self.m
    }
    fn owner(&self, slot: usize) -> usize {
        slot / self.m
    }
    fn action(&self, slot: usize) -> usize {
        slot % self.m
    }
    fn successors(&self, slot: usize, mut f: impl FnMut(usize)) {
        for &t in self.a.posts[slot % self.m].row(slot / self.m) {
            f(t as usize);
        }
    }
    fn predecessors(&self, t: usize, mut f: impl FnMut(usize, usize, Range<usize>)) {
        for (p, pred) in self.preds.iter().enumerate() {
            for &q in pred.row(t) {
                let q = q as usize;
                f(q * self.m + p, q, q * self.m..(q + 1) * self.m);
            }
        }
    }
    fn for_each_state(&self, mut f: impl FnMut(usize, Range<usize>, Option<usize>)) {
        for q in 0..self.a.points() {
            f(q, q * self.m..(q + 1) * self.m, None);
        }
    }
    fn successor_counts(&self) -> Vec<u8> {
        self.per_row(None, Semantics::Adversarial)
    }
    fn initial_counts(&self, safe: &[bool], semantics: Semantics) -> Vec<u8> {
        self.per_row(Some(safe), semantics)
    }
}

/// The dwell-time product of Sec. 4.2: states (q, p, i) at index (p·N + i)·P + q, p the current
/// mode (the one that flows during the next period), i the periods since the last switch.
///
/// From (q, p, i) the plant flows with p; the action is the mode p' of the period after (paper:
/// (q, p, i) →ᵖ (q', p', i')): with i < N−1 only p' = p, to (q', p, i+1); with i = N−1 any p',
/// to (q', p, N−1) if p' = p, else (q', p', 0); q' ranges over post_p(q). Initial states have
/// i = 0, so the first switch too comes after N periods.
///
/// Slots: region A (i < N−1, one forced slot each) at (p·(N−1) + i)·P + q; region B (i = N−1,
/// m slots each) at m·(N−1)·P + (p·P + q)·m + p'.
pub struct DwellArena<'a> {
    a: &'a Abstraction,
    preds: &'a [Csr],
    m: usize,
    n: usize,
    points: usize,
    region_a: usize,
}

impl<'a> DwellArena<'a> {
    pub fn new(a: &'a Abstraction, preds: &'a [Csr], dwell_steps: usize) -> Self {
        let (m, points) = (a.modes(), a.points());
        DwellArena {
            a,
            preds,
            m,
            n: dwell_steps,
            points,
            region_a: m * (dwell_steps - 1) * points,
        }
    }

    /// (q, p, i) of state s.
    fn decompose(&self, s: usize) -> (usize, usize, usize) {
        let q = s % self.points;
        let pi = s / self.points;
        (q, pi / self.n, pi % self.n)
    }

    fn state(&self, q: usize, p: usize, i: usize) -> usize {
        (p * self.n + i) * self.points + q
    }

    fn forced_slot(&self, q: usize, p: usize, i: usize) -> usize {
        (p * (self.n - 1) + i) * self.points + q
    }

    fn switch_slot(&self, q: usize, p: usize, next: usize) -> usize {
        self.region_a + (p * self.points + q) * self.m + next
    }

    /// (q, p, i, action) of a slot.
    fn slot_parts(&self, slot: usize) -> (usize, usize, usize, usize) {
        if slot < self.region_a {
            let q = slot % self.points;
            let pi = slot / self.points;
            let (p, i) = (pi / (self.n - 1), pi % (self.n - 1));
            (q, p, i, p)
        } else {
            let r = slot - self.region_a;
            let (pq, next) = (r / self.m, r % self.m);
            (pq % self.points, pq / self.points, self.n - 1, next)
        }
    }

    fn per_row(&self, safe: Option<&[bool]>, semantics: Semantics) -> Vec<u8> {
        let mut out = vec![0u8; self.region_a + self.m * self.m * self.points];
        for (p, post) in self.a.posts.iter().enumerate() {
            let v = mode_values(post, safe, semantics);
            for i in 0..self.n - 1 {
                let start = self.forced_slot(0, p, i);
                out[start..start + self.points].copy_from_slice(&v);
            }
            let start = self.switch_slot(0, p, 0);
            let block = &mut out[start..start + self.points * self.m];
            for (slots, &x) in block.chunks_exact_mut(self.m).zip(&v) {
                slots.fill(x);
            }
        }
        out
    }
}

impl Arena for DwellArena<'_> {
    fn states(&self) -> usize {
        self.points * self.m * self.n
    }
    fn modes(&self) -> usize {
        self.m
    }
    fn point(&self, s: usize) -> usize {
        s % self.points
    }
    fn slots(&self, s: usize) -> Range<usize> {
        let (q, p, i) = self.decompose(s);
        if i < self.n - 1 {
            let sl = self.forced_slot(q, p, i);
            sl..sl + 1
        } else {
            let sl = self.switch_slot(q, p, 0);
            sl..sl + self.m
        }
    }
    fn owner(&self, slot: usize) -> usize {
        let (q, p, i, _) = self.slot_parts(slot);
        self.state(q, p, i)
    }
    fn action(&self, slot: usize) -> usize {
        self.slot_parts(slot).3
    }
    fn successors(&self, slot: usize, mut f: impl FnMut(usize)) {
        let (q, p, i, next) = self.slot_parts(slot);
        let i2 = if next == p {
            (i + 1).min(self.n - 1)
        } else {
            0
        };
        for &t in self.a.posts[p].row(q) {
            f(self.state(t as usize, next, i2));
        }
    }
    fn predecessors(&self, t: usize, mut f: impl FnMut(usize, usize, Range<usize>)) {
        let (q2, a, i2) = self.decompose(t);
        let last = self.n - 1;
        if i2 >= 1 {
            // From (q, a, i2 − 1), forced to stay in a.
            for &q in self.preds[a].row(q2) {
                let q = q as usize;
                let sl = self.forced_slot(q, a, i2 - 1);
                f(sl, self.state(q, a, i2 - 1), sl..sl + 1);
            }
        }
        if i2 == last {
            // From (q, a, N−1), choosing to stay in a.
            for &q in self.preds[a].row(q2) {
                let q = q as usize;
                let base = self.switch_slot(q, a, 0);
                f(base + a, self.state(q, a, last), base..base + self.m);
            }
        }
        if i2 == 0 {
            // From (q, p, N−1) with p ≠ a, switching to a.
            for p in (0..self.m).filter(|&p| p != a) {
                for &q in self.preds[p].row(q2) {
                    let q = q as usize;
                    let base = self.switch_slot(q, p, 0);
                    f(base + a, self.state(q, p, last), base..base + self.m);
                }
            }
        }
    }
    fn for_each_state(&self, mut f: impl FnMut(usize, Range<usize>, Option<usize>)) {
        for p in 0..self.m {
            for i in 0..self.n {
                for q in 0..self.points {
                    let s = self.state(q, p, i);
                    if i < self.n - 1 {
                        let sl = self.forced_slot(q, p, i);
                        f(s, sl..sl + 1, Some(p));
                    } else {
                        let sl = self.switch_slot(q, p, 0);
                        f(s, sl..sl + self.m, None);
                    }
                }
            }
        }
    }
    fn successor_counts(&self) -> Vec<u8> {
        self.per_row(None, Semantics::Adversarial)
    }
    fn initial_counts(&self, safe: &[bool], semantics: Semantics) -> Vec<u8> {
        self.per_row(Some(safe), semantics)
    }
}
