//! The safety game on the dwell-time product (q, p, i) of Sec. 4.2, solved on the base graph with
//! one counter threshold per (mode p, point q) instead of one flag per product state.
//!
//! *Lemma.* In the maximal controlled-invariant set W, the counters that win from (q, p) form a
//! suffix: (q, p, i) ∈ W ⇒ (q, p, i+1) ∈ W. For i < N−1 the only action is p, so
//! W(p, i) = Pre_p(W(p, i+1)), and W(p, N−1) ⊇ Pre_p(W(p, N−1)) (staying in p is one of its
//! actions). Hence W(p, N−2) = Pre_p(W(p, N−1)) ⊆ W(p, N−1), and by induction with Pre_p
//! monotone, W(p, i) ⊆ W(p, i+1) for all i. This holds for both semantics (Pre_p is "all
//! successors in" or "some successor in"; both are monotone).
//!
//! So W is described by k(p, q) ∈ {0..N}: (q, p, i) ∈ W ⇔ i ≥ k(p, q) (N: none). With
//! s = post_p(q), the fixed-point equations are (adversarial; choice replaces ∀ by ∃ over s):
//!
//! - (q, p, N−1) wins ⇔ q safe, s ≠ ∅, and [∀q' ∈ s: k(p, q') ≤ N−1  (stay in p)
//!   or ∃p' ≠ p ∀q' ∈ s: k(p', q') = 0  (switch to p', counter 0)];
//! - for i < N−1, (q, p, i) wins ⇔ ∀q' ∈ s: k(p, q') ≤ i+1, i.e. i ≥ max_{q'} k(p, q') − 1.
//!
//! hence k(p, q) = max(0, max_{q' ∈ s} k(p, q') − 1) when (q, p, N−1) wins, and N otherwise. The
//! greatest fixed point is reached from k = 0 on safe points (everything winning) by events:
//! thresholds only grow, and when k(p, q') grows the rows that read it are updated — those of
//! pred_p(q'), and, when it leaves 0, those of pred_{p'}(q') for p' ≠ p. Under `adversarial` most
//! updates need no recomputation: the max over post_p(q0) has just become at least k(p, q'), so
//! the row becomes max(k, k(p, q') − 1); only a successor that is lost (stay may fail) or that
//! leaves 0 (a switch may be lost) makes a row recompute its whole equation. The state is m·P
//! bytes instead of m·N·P, and the result equals the explicit product game (tests). The events
//! are processed in rounds whose rows are shared between the threads; the fixed point, hence
//! the controller, does not depend on their order.

use crate::abstraction::Transitions;
use crate::closed_loop::controller::ModeSets;
use crate::vocab::Semantics;
use rayon::prelude::*;
use std::sync::atomic::{AtomicU8, AtomicU32, AtomicU64, AtomicUsize, Ordering};

/// Rows per parallel work item of the initialisation (fixed: independent of the thread count).
const BLOCK: usize = 1 << 16;
/// Rounds of at least this many events are split over the threads.
const PARALLEL_ROUND: usize = 1024;
/// Events of a round per parallel work item (a multiple of 64: a scan takes whole words).
const ROUND_BLOCK: usize = 256;

/// One bit per row, set and cleared atomically.
struct Flags(Vec<AtomicU64>);

impl Flags {
    fn new(rows: usize) -> Flags {
        Flags(
            crate::memory::zeroed::<u64>(rows.div_ceil(64))
                .into_iter()
                .map(AtomicU64::new)
                .collect(),
        )
    }

    /// Sets bit i; whether it was clear.
    fn set(&self, i: usize) -> bool {
        let b = 1u64 << (i & 63);
        self.0[i >> 6].fetch_or(b, Ordering::Relaxed) & b == 0
    }

    /// Whether bit i is set.
    #[inline]
    fn get(&self, i: usize) -> bool {
        self.0[i >> 6].load(Ordering::Relaxed) >> (i & 63) & 1 != 0
    }

    /// Clears bit i; whether it was set.
    fn take(&self, i: usize) -> bool {
        let b = 1u64 << (i & 63);
        self.0[i >> 6].fetch_and(!b, Ordering::Relaxed) & b != 0
    }
}

/// The allowed-mode sets (m ≤ 8, state index (p·N + i)·P + q) of the most permissive safety
/// controller on the dwell-time product, on stored or implicit transitions, packed. Also returns
/// the transitions leaving safe points (counted on the way).
pub fn safety<G: Transitions>(
    g: &G,
    safe: &(dyn Fn(usize) -> bool + Sync),
    n: usize,
    semantics: Semantics,
    meter: &crate::progress::Meter,
) -> (ModeSets, u64) {
    let rounds = Rounds {
        parallel: PARALLEL_ROUND,
        // Two lists of 4 bytes per row listed: rows/4 bytes, twice the pending bits.
        listed: (g.points() * g.modes() / 32).max(PARALLEL_ROUND),
        sets_block: BLOCK,
    };
    safety_with(g, safe, n, semantics, meter, rounds)
}

/// How the event rounds of [`safety`] are run (tests split every round, and list few rows).
#[derive(Clone, Copy)]
pub(crate) struct Rounds {
    /// Rounds of at least this many events are split over the threads.
    pub parallel: usize,
    /// Rows listed per round at most (4 bytes each); past it the next round scans the pending
    /// bits (1/8 byte per row).
    pub listed: usize,
    /// States per parallel block of the sets (a multiple of 8).
    pub sets_block: usize,
}

/// [`safety`] with the rounds run as `rounds` says.
pub(crate) fn safety_with<G: Transitions>(
    g: &G,
    safe: &(dyn Fn(usize) -> bool + Sync),
    n: usize,
    semantics: Semantics,
    meter: &crate::progress::Meter,
    rounds: Rounds,
) -> (ModeSets, u64) {
    let (m, points) = (g.modes(), g.points());
    assert!(
        m <= 8 && (1..255).contains(&n),
        "threshold solver: m ≤ 8, N < 255"
    );
    // Rows (and points) are numbered in 32 bits: the lists, the raises, `post`'s argument.
    assert!(
        (m * points) as u128 <= 1 << 32,
        "threshold solver: at most 2³² rows"
    );
    let lose = n as u8;
    // k(p, q) at p·P + q. Rows of unsafe points, and rows with no successor, lose outright; every
    // other row starts at 0 (everything winning: the top of the lattice) and only grows.
    let mut k = crate::memory::zeroed::<u8>(m * points);
    let rows = m * points;
    // A row is *pending* from the raise that changes its k until a round processes it (below).
    let pending = Flags::new(rows);
    meter.start("sweep: rows", (m * points) as u64);
    // In parallel over fixed blocks of rows, each marking its lost rows (the first events)
    // pending and counting them: no list of them (a third of the rows or more are unsafe, and
    // 4 bytes each were the largest buffer of the sweep).
    let seeds: Vec<(u64, u64)> = k
        .par_chunks_mut(BLOCK)
        .enumerate()
        .map_init(G::Buf::default, |buf, (b, block)| {
            let mut lost = 0u64;
            let mut transitions = 0u64;
            // The block's rows mode by mode, and each mode's rows as runs of safe and unsafe
            // points: a run of safe points is handed to `each_post` whole.
            let (r0, r1) = (b * BLOCK, b * BLOCK + block.len());
            let mut r = r0;
            while r < r1 {
                let (p, q) = (r / points, r % points);
                let end = r1.min((p + 1) * points);
                let qend = q + (end - r);
                let mut qa = q;
                while qa < qend {
                    let mut qb = qa + 1;
                    let is_safe = safe(qa);
                    while qb < qend && safe(qb) == is_safe {
                        qb += 1;
                    }
                    if is_safe {
                        g.each_post(p, qa..qb, buf, |q, s| {
                            transitions += s.len() as u64;
                            if s.is_empty() {
                                block[p * points + q - r0] = lose;
                                pending.set(p * points + q);
                                lost += 1;
                            }
                        });
                    } else {
                        for q in qa..qb {
                            block[p * points + q - r0] = lose;
                            pending.set(p * points + q);
                        }
                        lost += (qb - qa) as u64;
                    }
                    qa = qb;
                }
                r = end;
            }
            meter.add(block.len() as u64);
            (lost, transitions)
        })
        .collect();
    let transitions = seeds.iter().map(|(_, t)| t).sum();
    // The full right-hand side of the fixed-point equation of row (p, q).
    let threshold = |k: &[AtomicU8], p: usize, q: usize, buf: &mut G::Buf| -> u8 {
        let s = g.post(q as u32, p, buf);
        if s.is_empty() {
            return lose;
        }
        let row = &k[p * points..(p + 1) * points];
        let (mut max, mut min) = (0u8, lose);
        for &t in s {
            let v = row[t as usize].load(Ordering::Relaxed);
            max = max.max(v);
            min = min.min(v);
        }
        let (stay, inner) = match semantics {
            Semantics::Adversarial => (max < lose, max),
            Semantics::Choice => (min < lose, min),
        };
        let switch = || {
            (0..m).filter(|&p2| p2 != p).any(|p2| {
                let row2 = &k[p2 * points..(p2 + 1) * points];
                match semantics {
                    Semantics::Adversarial => s
                        .iter()
                        .all(|&t| row2[t as usize].load(Ordering::Relaxed) == 0),
                    Semantics::Choice => s
                        .iter()
                        .any(|&t| row2[t as usize].load(Ordering::Relaxed) == 0),
                }
            })
        };
        if stay || switch() {
            inner.saturating_sub(1)
        } else {
            lose
        }
    };
    // Chaotic iteration by events, in rounds. A row is pending from the raise that changes its
    // k until a round processes it (its bit in `pending`); the raise that sets the bit lists the
    // row for the next round (past `limit` listed rows, the next round scans the bits instead).
    // Processing row r = (p, q) updates the rows that read k(p, q) — those of pred_p(q) — and,
    // the first time after k(p, q) left 0 (its bit in `left_zero`, set by that raise), the rows
    // of pred_{p'}(q) for p' ≠ p. A round's rows are processed in parallel when there are many:
    // rows are atomic bytes, raised by `fetch_max`, and a right-hand side read while other rows
    // grow is evaluated at values between the last round's and the current ones. Every value
    // assigned is at most the right-hand side at the current values (F is monotone, k only
    // grows), so k stays below the least fixed point above 0 (the greatest winning set); every
    // raise is processed in a later round, so at the end k = F(k); hence the end is that fixed
    // point for any order and thread count (docs/theory.md, "Dwell time").
    let k: Vec<AtomicU8> = k.into_iter().map(AtomicU8::new).collect();
    let left_zero = Flags::new(rows);
    let adversarial = semantics == Semantics::Adversarial;
    let by_points = super::arena::FastDiv::new(points);
    // Adversarial with N ≥ 2: watched[q'] iff some row at N − 1 has q' among its successors
    // (set when the row gets there, never cleared). Only such rows care whether q' is at 0 in
    // another mode (below), so most events skip the other modes' predecessor lists entirely.
    let watch = adversarial && n >= 2;
    // A bit per point (a byte each was the largest buffer of the rounds after k).
    let watched = Flags::new(if watch { points } else { 0 });
    // Two lists of the rows of a round (the current one, and the next one being filled), with
    // the count of rows the next one was handed (past its length, the next round scans).
    let limit = rounds.listed.min(rows).max(1);
    let lists: [Vec<AtomicU32>; 2] = [(); 2].map(|()| {
        crate::memory::zeroed::<u32>(limit)
            .into_iter()
            .map(AtomicU32::new)
            .collect()
    });
    let listed = AtomicUsize::new(0);
    let load = |r: usize| k[r].load(Ordering::Relaxed);
    // Raises row r0 to `cand` (if that is higher): lists it when this makes it pending.
    let raise = |r0: usize, cand: u8, buf: &mut G::Buf, out: &[AtomicU32]| {
        let prev = k[r0].fetch_max(cand, Ordering::Relaxed);
        if prev >= cand {
            return;
        }
        if prev == 0 {
            left_zero.set(r0);
        }
        if pending.set(r0) {
            let i = listed.fetch_add(1, Ordering::Relaxed);
            if i < limit {
                out[i].store(r0 as u32, Ordering::Relaxed);
            }
        }
        if watch && cand == lose - 1 {
            let (p0, q0) = by_points.divmod(r0);
            for &t in g.post(q0 as u32, p0, buf) {
                // Most successors are watched already: a load, not a read-modify-write.
                if !watched.get(t as usize) {
                    watched.set(t as usize);
                }
            }
        }
    };
    // Processes pending row r (its bit already cleared), listing the rows it raises in `out`
    // (the next round's list).
    // `pre_buf` holds the predecessor list being walked, `buf` the successor lists read meanwhile.
    let process = |r: usize, pre_buf: &mut G::Buf, buf: &mut G::Buf, out: &[AtomicU32]| {
        let new = load(r);
        let (p, q) = by_points.divmod(r);
        // Rows (p, q0) with q ∈ post_p(q0) read k(p, q) through max (adversarial) or min.
        let live = |q0: usize| load(p * points + q0) != lose;
        for &q0 in g.pre_hint(q as u32, p, pre_buf, live) {
            let r0 = p * points + q0 as usize;
            let cur = load(r0);
            if cur == lose {
                continue;
            }
            // Adversarial, q not lost: stay and switch are unchanged by this event, and the max
            // over post_p(q0) is now at least `new`, so the right-hand side is max(cur, new − 1)
            // (new ≥ 1: it grew). Adversarial with N ≥ 2, q lost and the row already at N − 1:
            // its stay had failed before (N − 1 is only ever the value of a failed stay and a
            // possible switch), and its switch options are unchanged, so is its right-hand side.
            // Otherwise (q lost: stay may fail; or choice: the min may move) the whole
            // right-hand side is recomputed.
            let cand = if adversarial && new < lose {
                new - 1
            } else if watch && cur == lose - 1 {
                continue;
            } else {
                threshold(&k, p, q0 as usize, buf)
            };
            if cand > cur {
                raise(r0, cand, buf, out);
            }
        }
        // Only once, after k(p, q) left 0 (a pending row is above 0, so it cannot leave it
        // again while this runs).
        if !left_zero.take(r) || (watch && !watched.get(q)) {
            return;
        }
        // q left k = 0 in mode p: rows (p2, q0) of other modes lose the option to switch to p
        // there. It matters only to rows whose stay fails; adversarial with N ≥ 2 those are
        // exactly the rows at N − 1 (a stay fails iff a successor is at N, and then the row is
        // N − 1 or lost), up to pending events, which recompute them anyway. A row that reaches
        // N − 1 in the round that raised k(p, q) marks q watched before this round; one that
        // reaches it later read k(p, q) > 0.
        for p2 in (0..m).filter(|&p2| p2 != p) {
            let wanted = |q0: usize| {
                let cur = load(p2 * points + q0);
                cur != lose && !(adversarial && n >= 2 && cur != lose - 1)
            };
            for &q0 in g.pre_hint(q as u32, p2, pre_buf, wanted) {
                let r0 = p2 * points + q0 as usize;
                let cur = load(r0);
                if cur == lose || (adversarial && n >= 2 && cur != lose - 1) {
                    continue;
                }
                let cand = threshold(&k, p2, q0 as usize, buf);
                if cand > cur {
                    raise(r0, cand, buf, out);
                }
            }
        }
    };
    // The first round: the lost rows of the sweep, already pending; listed in index order if
    // they fit (else the round scans the bits).
    let lost: u64 = seeds.iter().map(|(l, _)| l).sum();
    listed.store(lost as usize, Ordering::Relaxed);
    if lost as usize <= limit {
        let mut i = 0;
        for (w, word) in pending.0.iter().enumerate() {
            let mut x = word.load(Ordering::Relaxed);
            while x != 0 {
                lists[0][i].store((w * 64) as u32 + x.trailing_zeros(), Ordering::Relaxed);
                i += 1;
                x &= x - 1;
            }
        }
        debug_assert_eq!(i as u64, lost);
    }
    drop(seeds);
    // The rows of a round that scans the bits (allocated at the first such round).
    let mut spare: Option<Flags> = None;
    meter.start("threshold events", 0);
    let mut round = 0usize;
    loop {
        let handed = listed.swap(0, Ordering::Relaxed);
        if handed == 0 {
            break;
        }
        let (list, out) = (&lists[round % 2], &lists[(round + 1) % 2]);
        round += 1;
        let init = || (G::Buf::default(), G::Buf::default());
        if handed > limit {
            // The round's rows are the pending bits, moved to `current` (raises during the
            // round set them again); each word is cleared as it is read, for the next scan.
            let current = spare.get_or_insert_with(|| Flags::new(rows));
            current
                .0
                .par_iter()
                .zip(&pending.0)
                .for_each(|(c, p)| c.store(p.swap(0, Ordering::Relaxed), Ordering::Relaxed));
            current
                .0
                .par_chunks(ROUND_BLOCK / 64)
                .enumerate()
                .for_each_init(init, |(pre_buf, buf), (c, words)| {
                    for (w, word) in words.iter().enumerate() {
                        let mut x = word.swap(0, Ordering::Relaxed);
                        while x != 0 {
                            let r = (c * (ROUND_BLOCK / 64) + w) * 64 + x.trailing_zeros() as usize;
                            x &= x - 1;
                            process(r, pre_buf, buf, out);
                        }
                    }
                });
        } else {
            let list = &list[..handed];
            for r in list {
                pending.take(r.load(Ordering::Relaxed) as usize);
            }
            if handed < rounds.parallel {
                let (mut pre_buf, mut buf) = init();
                for r in list {
                    process(
                        r.load(Ordering::Relaxed) as usize,
                        &mut pre_buf,
                        &mut buf,
                        out,
                    );
                }
            } else {
                list.par_chunks(ROUND_BLOCK)
                    .for_each_init(init, |(pre_buf, buf), rs| {
                        for r in rs {
                            process(r.load(Ordering::Relaxed) as usize, pre_buf, buf, out);
                        }
                    });
            }
        }
        meter.add(handed as u64);
    }
    drop((pending, spare, left_zero, watched, lists));
    let k: Vec<u8> = k.into_iter().map(AtomicU8::into_inner).collect();
    meter.start("controller: states", (m * n * points) as u64);
    (
        masks(g, &k, n, semantics, meter, rounds.sets_block),
        transitions,
    )
}

/// The allowed modes of every product state from the thresholds, packed as the controller holds
/// them (m bits per state): fixed blocks of `block` states in parallel, each computed into one
/// byte per state and packed into its own bytes of the stream (a block is a multiple of 8 states,
/// so it starts on a byte for any m). The planes (p, i < N − 1) are read off k; the planes at
/// i = N − 1 do nearly all the work, and the blocks let both threads share them.
fn masks<G: Transitions>(
    g: &G,
    k: &[u8],
    n: usize,
    semantics: Semantics,
    meter: &crate::progress::Meter,
    block: usize,
) -> ModeSets {
    assert!(block > 0 && block % 8 == 0, "sets block: a multiple of 8");
    let (m, points) = (g.modes(), g.points());
    let lose = n as u8;
    let states = m * n * points;
    let mut out = ModeSets::empty(m, states);
    out.packed_mut()
        .par_chunks_mut(block * m / 8)
        .enumerate()
        .for_each_init(
            || (G::Buf::default(), vec![0u8; block]),
            |(buf, sets), (b, bytes)| {
                let (s0, s1) = (b * block, states.min((b + 1) * block));
                let sets = &mut sets[..s1 - s0];
                sets.fill(0);
                // The block's states plane by plane.
                let mut s = s0;
                while s < s1 {
                    let (plane, q0) = (s / points, s % points);
                    let end = s1.min((plane + 1) * points);
                    let (p, i) = (plane / n, plane % n);
                    let row = &k[p * points..(p + 1) * points];
                    let block = &mut sets[s - s0..end - s0];
                    plane_masks(g, k, row, (p, i), q0, block, n, lose, semantics, buf);
                    s = end;
                }
                crate::closed_loop::modeset::pack_block(sets, m, bytes);
                meter.add((s1 - s0) as u64);
            },
        );
    out
}

/// The sets (one byte each) of the states (q, p, i), q = q0 .. q0 + block.len(), of one plane.
#[allow(clippy::too_many_arguments)]
fn plane_masks<G: Transitions>(
    g: &G,
    k: &[u8],
    row: &[u8],
    (p, i): (usize, usize),
    q0: usize,
    block: &mut [u8],
    n: usize,
    lose: u8,
    semantics: Semantics,
    buf: &mut G::Buf,
) {
    let (m, points) = (g.modes(), g.points());
    let winning = |q: usize| (i as u8) >= row[q];
    if i < n - 1 {
        for (j, mask) in block.iter_mut().enumerate() {
            if winning(q0 + j) {
                *mask = 1 << p;
            }
        }
        return;
    }
    // Runs of winning states, whose successor lists are computed run by run.
    let mut j = 0;
    while j < block.len() {
        if !winning(q0 + j) {
            j += 1;
            continue;
        }
        let mut e = j + 1;
        while e < block.len() && winning(q0 + e) {
            e += 1;
        }
        g.each_post(p, q0 + j..q0 + e, buf, |q, s| {
            let all_or_any = |row2: &[u8], pred: &dyn Fn(u8) -> bool| match semantics {
                Semantics::Adversarial => {
                    !s.is_empty() && s.iter().all(|&t| pred(row2[t as usize]))
                }
                Semantics::Choice => s.iter().any(|&t| pred(row2[t as usize])),
            };
            let mut bits = 0u8;
            for p2 in 0..m {
                let row2 = &k[p2 * points..(p2 + 1) * points];
                let ok = if p2 == p && n >= 2 {
                    // Staying is allowed iff no successor is lost, and a winning row's k is
                    // N − 1 exactly when one is (k = max(0, v − 1) of the max, or under choice
                    // the min, v of its successors): no scan needed.
                    row[q] <= lose - 2
                } else if p2 == p {
                    all_or_any(row2, &|v| v < lose)
                } else {
                    all_or_any(row2, &|v| v == 0)
                };
                if ok {
                    bits |= 1 << p2;
                }
            }
            block[q - q0] = bits;
        });
        j = e;
    }
}
