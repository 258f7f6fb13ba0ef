//! Game arenas over the base graph: who the states are, which actions (slots) each has, and
//! their successors and predecessors. The solver in `synthesis` is written once against
//! [`Arena`]; the two arenas differ only in bookkeeping.
//!
//! A *slot* is one (state, action) pair; slots of a state are contiguous. Per-slot counters are
//! `u8`: a row has at most a handful of successors (≤ 4 for n = 2; the η-ball holds few lattice
//! points). Should a row ever have more than 255, the counter saturates, which can only make the
//! safety game kill an action early — smaller winning sets, never unsound ones.

use crate::abstraction::{Abstraction, Csr, Transitions};
use crate::vocab::Semantics;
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
    /// The allowed-mode masks (`mask_bytes` per state, in index order) of the slots that are
    /// nonzero in `good`.
    fn pack(&self, good: &[u8]) -> Vec<u8> {
        pack_by_states(self, good)
    }
    /// The states whose point is safe but whose slots are all zero in `counts` (as returned by
    /// [`Arena::initial_counts`]): the first to leave W, in any order.
    fn initially_losing(&self, safe: &[bool], counts: &[u8]) -> Vec<u32> {
        let mut out = Vec::new();
        self.for_each_state(|s, slots, _| {
            if safe[self.point(s)] && slots.into_iter().all(|sl| counts[sl] == 0) {
                out.push(s as u32);
            }
        });
        out
    }
}

/// [`Arena::pack`] by one walk over the states (any number of modes).
fn pack_by_states<A: Arena + ?Sized>(arena: &A, good: &[u8]) -> Vec<u8> {
    let bytes = arena.modes().div_ceil(8);
    let mut out = crate::memory::zeroed::<u8>(arena.states() * bytes);
    arena.for_each_state(|s, slots, forced| {
        let start = slots.start;
        for sl in slots {
            if good[sl] > 0 {
                let p = forced.unwrap_or(sl - start);
                out[s * bytes + p / 8] |= 1 << (p % 8);
            }
        }
    });
    out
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

const CHUNK: usize = 16384;

pub use crate::abstraction::FastDiv;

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

    /// Slot q·m + p holds [`row_value`] of (q, p): written in place, in parallel over fixed
    /// chunks of points.
    fn per_row(&self, safe: Option<&[bool]>, semantics: Semantics) -> Vec<u8> {
        let m = self.m;
        let mut out = crate::memory::zeroed::<u8>(self.a.points() * m);
        out.par_chunks_mut(CHUNK * m)
            .enumerate()
            .for_each(|(c, slots)| {
                for (k, row) in slots.chunks_exact_mut(m).enumerate() {
                    let q = c * CHUNK + k;
                    for (p, post) in self.a.posts.iter().enumerate() {
                        row[p] = row_value(q, post.row(q), safe, semantics);
                    }
                }
            });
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

/// Thm 4.1 states over any [`Transitions`] (the implicit abstraction: no tables), laid out as
/// [`PlainArena`]'s: states are lattice points q, slot q·m + p applies mode p. The target games
/// (`attractor`) query it from one thread, through one buffer per kind of list; the counts are
/// computed in parallel with a buffer per thread. A meter, if given, counts the states whose
/// predecessors were asked for (the states the backward searches reached, over all rounds).
pub struct TransitionsArena<'a, T: Transitions> {
    t: &'a T,
    m: usize,
    post: std::cell::RefCell<T::Buf>,
    pre: std::cell::RefCell<T::Buf>,
    meter: Option<&'a crate::progress::Meter>,
}

impl<'a, T: Transitions> TransitionsArena<'a, T> {
    pub fn new(t: &'a T) -> Self {
        TransitionsArena {
            t,
            m: t.modes(),
            post: Default::default(),
            pre: Default::default(),
            meter: None,
        }
    }

    /// [`TransitionsArena::new`], counting on `meter`.
    pub fn metered(t: &'a T, meter: &'a crate::progress::Meter) -> Self {
        TransitionsArena {
            meter: Some(meter),
            ..Self::new(t)
        }
    }

    /// Slot q·m + p holds [`row_value`] of (q, p), in parallel over fixed chunks of points.
    fn per_row(&self, safe: Option<&[bool]>, semantics: Semantics) -> Vec<u8> {
        // (The closures take the transitions, not `self`: its query buffers are one thread's.)
        let (t, m) = (self.t, self.m);
        let mut out = crate::memory::zeroed::<u8>(t.points() * m);
        out.par_chunks_mut(CHUNK * m).enumerate().for_each_init(
            T::Buf::default,
            |buf, (c, slots)| {
                for (k, row) in slots.chunks_exact_mut(m).enumerate() {
                    let q = c * CHUNK + k;
                    for (p, x) in row.iter_mut().enumerate() {
                        *x = row_value(q, t.post(q as u32, p, buf), safe, semantics);
                    }
                }
            },
        );
        out
    }

    /// The transitions (q, p, q') from the points q with `safe[q]`, in parallel (an exact
    /// integer sum: the same for any split).
    pub fn transitions_from(&self, safe: &[bool]) -> u64 {
        let (t, m) = (self.t, self.m);
        (0..t.points())
            .into_par_iter()
            .with_min_len(CHUNK)
            .map_init(T::Buf::default, |buf, q| {
                if !safe[q] {
                    return 0;
                }
                (0..m)
                    .map(|p| t.post(q as u32, p, buf).len() as u64)
                    .sum::<u64>()
            })
            .sum()
    }
}

impl<T: Transitions> Arena for TransitionsArena<'_, T> {
    fn states(&self) -> usize {
        self.t.points()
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
        let mut buf = self.post.borrow_mut();
        for &t in self.t.post((slot / self.m) as u32, slot % self.m, &mut buf) {
            f(t as usize);
        }
    }
    fn predecessors(&self, t: usize, mut f: impl FnMut(usize, usize, Range<usize>)) {
        if let Some(meter) = self.meter {
            meter.add(1);
        }
        let mut buf = self.pre.borrow_mut();
        for p in 0..self.m {
            for &q in self.t.pre(t as u32, p, &mut buf) {
                let q = q as usize;
                f(q * self.m + p, q, q * self.m..(q + 1) * self.m);
            }
        }
    }
    fn for_each_state(&self, mut f: impl FnMut(usize, Range<usize>, Option<usize>)) {
        for q in 0..self.t.points() {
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
///
/// Generic over the base graph's [`Transitions`] (stored tables, or the implicit abstraction by
/// reference); like [`TransitionsArena`] it answers queries from one thread through one buffer
/// per kind of list, and computes its counts in parallel with a buffer per thread.
pub struct DwellArena<'a, T: Transitions> {
    t: T,
    post: std::cell::RefCell<T::Buf>,
    pre: std::cell::RefCell<T::Buf>,
    meter: Option<&'a crate::progress::Meter>,
    m: usize,
    n: usize,
    points: usize,
    region_a: usize,
    by_points: FastDiv,
    by_n: FastDiv,
    by_n1: FastDiv,
    by_m: FastDiv,
}

impl<'a> DwellArena<'a, crate::abstraction::Stored<'a>> {
    /// The product over stored tables.
    pub fn new(a: &'a Abstraction, preds: &'a [Csr], dwell_steps: usize) -> Self {
        DwellArena::over(
            crate::abstraction::Stored {
                abstraction: a,
                preds,
            },
            dwell_steps,
        )
    }
}

impl<'a, T: Transitions> DwellArena<'a, T> {
    /// [`DwellArena::over`], counting on `meter` the states whose predecessors were asked for.
    pub fn metered(t: T, dwell_steps: usize, meter: &'a crate::progress::Meter) -> Self {
        DwellArena {
            meter: Some(meter),
            ..Self::over(t, dwell_steps)
        }
    }

    /// [`Arena::predecessors`] of state (q2, a, i2), with one query buffer: the list of mode a
    /// serves both the forced and the staying predecessors.
    fn predecessors_with(
        &self,
        q2: usize,
        a: usize,
        i2: usize,
        last: usize,
        buf: &mut T::Buf,
        f: &mut impl FnMut(usize, usize, Range<usize>),
    ) {
        if i2 >= 1 || i2 == last {
            let preds = self.t.pre(q2 as u32, a, buf);
            if i2 >= 1 {
                // From (q, a, i2 − 1), forced to stay in a.
                for &q in preds {
                    let q = q as usize;
                    let sl = self.forced_slot(q, a, i2 - 1);
                    f(sl, self.state(q, a, i2 - 1), sl..sl + 1);
                }
            }
            if i2 == last {
                // From (q, a, N−1), choosing to stay in a.
                for &q in preds {
                    let q = q as usize;
                    let base = self.switch_slot(q, a, 0);
                    f(base + a, self.state(q, a, last), base..base + self.m);
                }
            }
        }
        if i2 == 0 {
            // From (q, p, N−1) with p ≠ a, switching to a.
            for p in (0..self.m).filter(|&p| p != a) {
                for &q in self.t.pre(q2 as u32, p, buf) {
                    let q = q as usize;
                    let base = self.switch_slot(q, p, 0);
                    f(base + a, self.state(q, p, last), base..base + self.m);
                }
            }
        }
    }

    /// The product over any base graph.
    pub fn over(t: T, dwell_steps: usize) -> Self {
        let (m, points) = (t.modes(), t.points());
        DwellArena {
            t,
            post: Default::default(),
            pre: Default::default(),
            meter: None,
            m,
            n: dwell_steps,
            points,
            region_a: m * (dwell_steps - 1) * points,
            by_points: FastDiv::new(points),
            by_n: FastDiv::new(dwell_steps),
            by_n1: FastDiv::new(dwell_steps.saturating_sub(1).max(1)),
            by_m: FastDiv::new(m),
        }
    }

    /// (q, p, i) of state s.
    fn decompose(&self, s: usize) -> (usize, usize, usize) {
        let (pi, q) = self.by_points.divmod(s);
        let (p, i) = self.by_n.divmod(pi);
        (q, p, i)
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
            let (pi, q) = self.by_points.divmod(slot);
            let (p, i) = self.by_n1.divmod(pi);
            (q, p, i, p)
        } else {
            let (pq, next) = self.by_m.divmod(slot - self.region_a);
            let (p, q) = self.by_points.divmod(pq);
            (q, p, self.n - 1, next)
        }
    }

    fn per_row(&self, safe: Option<&[bool]>, semantics: Semantics) -> Vec<u8> {
        let mut out = crate::memory::zeroed::<u8>(self.region_a + self.m * self.m * self.points);
        let t = &self.t;
        for p in 0..self.m {
            // [`row_value`] of every (q, p), in parallel over fixed chunks of points.
            let mut v = crate::memory::zeroed::<u8>(self.points);
            v.par_chunks_mut(CHUNK)
                .enumerate()
                .for_each_init(T::Buf::default, |buf, (c, out)| {
                    let q0 = c * CHUNK;
                    t.each_post(p, q0..q0 + out.len(), buf, |q, s| {
                        out[q - q0] = row_value(q, s, safe, semantics);
                    });
                });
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

impl<T: Transitions> Arena for DwellArena<'_, T> {
    fn states(&self) -> usize {
        self.points * self.m * self.n
    }
    fn modes(&self) -> usize {
        self.m
    }
    fn point(&self, s: usize) -> usize {
        self.by_points.divmod(s).1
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
        for &t in self.t.post(q as u32, p, &mut self.post.borrow_mut()) {
            f(self.state(t as usize, next, i2));
        }
    }
    fn predecessors(&self, t: usize, mut f: impl FnMut(usize, usize, Range<usize>)) {
        if let Some(meter) = self.meter {
            meter.add(1);
        }
        let (q2, a, i2) = self.decompose(t);
        let last = self.n - 1;
        self.predecessors_with(q2, a, i2, last, &mut self.pre.borrow_mut(), &mut f)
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
    /// One plane of P states per (p, i), each filled in parallel (up to 8 modes: one byte each).
    fn pack(&self, good: &[u8]) -> Vec<u8> {
        if self.m > 8 {
            return pack_by_states(self, good);
        }
        let mut out = crate::memory::zeroed::<u8>(self.states());
        // (The closure takes the layout, not `self`: its query buffers are one thread's.)
        let (m, n, points) = (self.m, self.n, self.points);
        let (forced, switch) = (self.forced_slot(0, 0, 0), self.switch_slot(0, 0, 0));
        out.par_chunks_mut(points)
            .enumerate()
            .for_each(|(plane, masks)| {
                let (p, i) = (plane / n, plane % n);
                if i < n - 1 {
                    let slots = &good[forced + (p * (n - 1) + i) * points..][..points];
                    for (mask, &g) in masks.iter_mut().zip(slots) {
                        *mask = ((g > 0) as u8) << p;
                    }
                } else {
                    let slots = &good[switch + p * points * m..][..points * m];
                    for (mask, s) in masks.iter_mut().zip(slots.chunks_exact(m)) {
                        *mask = s
                            .iter()
                            .enumerate()
                            .fold(0u8, |acc, (k, &g)| acc | (((g > 0) as u8) << k));
                    }
                }
            });
        out
    }
    /// All slots of (q, p, ·) start with the same value (they share post_p(q)), so one
    /// representative slot per (q, p) decides for all N counters.
    fn initially_losing(&self, safe: &[bool], counts: &[u8]) -> Vec<u32> {
        let mut out = Vec::new();
        for p in 0..self.m {
            for q in 0..self.points {
                if safe[q] && counts[self.switch_slot(q, p, 0)] == 0 {
                    out.extend((0..self.n).map(|i| self.state(q, p, i) as u32));
                }
            }
        }
        out
    }
}

#[cfg(test)]
mod tests {
    use super::FastDiv;

    #[test]
    fn fast_division_is_exact() {
        for d in [
            1usize,
            2,
            3,
            4,
            7,
            85,
            641_999,
            642_001,
            962_001,
            (1 << 31) + 11,
            (1 << 32) - 1,
        ] {
            let f = FastDiv::new(d);
            let mut xs: Vec<usize> = (0..2000).collect();
            for k in [1usize, 2, 3, 1000, 4095] {
                let base = k * d;
                if base < (1 << 32) {
                    xs.extend(base.saturating_sub(2)..(base + 2).min(1 << 32));
                }
            }
            xs.extend([(1usize << 32) - 1, (1 << 32) - 2, (1 << 31)]);
            for x in xs {
                assert_eq!(f.divmod(x), (x / d, x % d), "x={x} d={d}");
            }
        }
    }
}
