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
//! bytes instead of m·N·P, and the result equals the explicit product game (tests).

use crate::abstraction::Transitions;
use crate::vocab::Semantics;
use rayon::prelude::*;

/// Rows per parallel work item of the initialisation (fixed: independent of the thread count).
const BLOCK: usize = 1 << 16;

/// The allowed-mode masks (one byte per product state, m ≤ 8, index (p·N + i)·P + q) of the
/// most permissive safety controller on the dwell-time product, on stored or implicit
/// transitions. Also returns the transitions leaving safe points (counted on the way).
pub fn safety<G: Transitions>(
    g: &G,
    safe: &(dyn Fn(usize) -> bool + Sync),
    n: usize,
    semantics: Semantics,
    meter: &crate::progress::Meter,
) -> (Vec<u8>, u64) {
    let (m, points) = (g.modes(), g.points());
    assert!(
        m <= 8 && (1..255).contains(&n),
        "threshold solver: m ≤ 8, N < 255"
    );
    let lose = n as u8;
    // k(p, q) at p·P + q. Rows of unsafe points, and rows with no successor, lose outright; every
    // other row starts at 0 (everything winning: the top of the lattice) and only grows.
    let mut k = crate::memory::zeroed::<u8>(m * points);
    meter.start("sweep: rows", (m * points) as u64);
    // In parallel over fixed blocks of rows, each listing its lost rows (the first events) in
    // index order.
    let seeds: Vec<(Vec<u32>, u64)> = k
        .par_chunks_mut(BLOCK)
        .enumerate()
        .map_init(G::Buf::default, |buf, (b, block)| {
            let mut lost = Vec::new();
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
                                lost.push((p * points + q) as u32);
                            }
                        });
                    } else {
                        for q in qa..qb {
                            block[p * points + q - r0] = lose;
                            lost.push((p * points + q) as u32);
                        }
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
    let threshold = |k: &[u8], p: usize, q: usize, buf: &mut G::Buf| -> u8 {
        let s = g.post(q as u32, p, buf);
        if s.is_empty() {
            return lose;
        }
        let row = &k[p * points..(p + 1) * points];
        let (mut max, mut min) = (0u8, lose);
        for &t in s {
            let v = row[t as usize];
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
                    Semantics::Adversarial => s.iter().all(|&t| row2[t as usize] == 0),
                    Semantics::Choice => s.iter().any(|&t| row2[t as usize] == 0),
                }
            })
        };
        if stay || switch() {
            inner.saturating_sub(1)
        } else {
            lose
        }
    };
    // Chaotic iteration by events. `told[r]` is the value of k[r] the rows reading it have seen;
    // r is on the worklist exactly while told[r] ≠ k[r]. Invariant: every row either equals its
    // right-hand side or reads a row with a pending event that will recompute it. Each update
    // sets a row to at most its right-hand side, so from the top the iteration stays above the
    // greatest fixed point and ends on it (k only grows, ≤ N: at most N events per row).
    let mut told = crate::memory::zeroed::<u8>(m * points);
    let mut work: Vec<u32> = crate::memory::with_capacity(seeds.iter().map(|(l, _)| l.len()).sum());
    for (s, _) in &seeds {
        work.extend_from_slice(s);
    }
    drop(seeds);
    let adversarial = semantics == Semantics::Adversarial;
    let by_points = super::arena::FastDiv::new(points);
    // Adversarial with N ≥ 2: watched[q'] iff some row at N − 1 has q' among its successors
    // (set when the row gets there, never cleared). Only such rows care whether q' is at 0 in
    // another mode (below), so most events skip the other modes' predecessor lists entirely.
    let watch = adversarial && n >= 2;
    let mut watched = crate::memory::zeroed::<bool>(if watch { points } else { 0 });
    let raise = |k: &mut [u8],
                 work: &mut Vec<u32>,
                 watched: &mut [bool],
                 told: &[u8],
                 r0: usize,
                 cur: u8,
                 cand: u8,
                 buf: &mut G::Buf| {
        if told[r0] == cur {
            work.push(r0 as u32);
        }
        k[r0] = cand;
        if watch && cand == lose - 1 {
            let (p0, q0) = by_points.divmod(r0);
            for &t in g.post(q0 as u32, p0, buf) {
                watched[t as usize] = true;
            }
        }
    };
    // One buffer for the predecessor list being walked, one for the successor lists read
    // meanwhile.
    let (mut pre_buf, mut buf) = (G::Buf::default(), G::Buf::default());
    meter.start("threshold events", 0);
    let mut events = 0u64;
    while let Some(r) = work.pop() {
        events += 1;
        if events % 65536 == 0 {
            meter.add(65536);
        }
        let r = r as usize;
        let (old, new) = (told[r], k[r]);
        told[r] = new;
        let (p, q) = by_points.divmod(r);
        // Rows (p, q0) with q ∈ post_p(q0) read k(p, q) through max (adversarial) or min.
        let live = |q0: usize| k[p * points + q0] != lose;
        for &q0 in g.pre_hint(q as u32, p, &mut pre_buf, live) {
            let r0 = p * points + q0 as usize;
            let cur = k[r0];
            if cur == lose {
                continue;
            }
            // Adversarial, q not lost: stay and switch are unchanged by this event, and the max
            // over post_p(q0) is now at least `new`, so the right-hand side is max(cur, new − 1)
            // (new ≥ 1: it grew). Adversarial with N ≥ 2, q lost and the row already at N − 1:
            // its stay had failed before, and its switch options are unchanged, so is its
            // right-hand side. Otherwise (q lost: stay may fail; or choice: the min may move)
            // the whole right-hand side is recomputed.
            let cand = if adversarial && new < lose {
                new - 1
            } else if watch && cur == lose - 1 {
                continue;
            } else {
                threshold(&k, p, q0 as usize, &mut buf)
            };
            if cand > cur {
                raise(
                    &mut k,
                    &mut work,
                    &mut watched,
                    &told,
                    r0,
                    cur,
                    cand,
                    &mut buf,
                );
            }
        }
        if old != 0 || (watch && !watched[q]) {
            continue;
        }
        // q left k = 0 in mode p: rows (p2, q0) of other modes lose the option to switch to p
        // there. It matters only to rows whose stay fails; adversarial with N ≥ 2 those are
        // exactly the rows at N − 1 (a stay fails iff a successor is at N, and then the row is
        // N − 1 or lost), up to pending events, which recompute them anyway.
        for p2 in (0..m).filter(|&p2| p2 != p) {
            let wanted = |q0: usize| {
                let cur = k[p2 * points + q0];
                cur != lose && !(adversarial && n >= 2 && cur != lose - 1)
            };
            for &q0 in g.pre_hint(q as u32, p2, &mut pre_buf, wanted) {
                let r0 = p2 * points + q0 as usize;
                let cur = k[r0];
                if cur == lose || (adversarial && n >= 2 && cur != lose - 1) {
                    continue;
                }
                let cand = threshold(&k, p2, q0 as usize, &mut buf);
                if cand > cur {
                    raise(
                        &mut k,
                        &mut work,
                        &mut watched,
                        &told,
                        r0,
                        cur,
                        cand,
                        &mut buf,
                    );
                }
            }
        }
    }
    drop((told, watched, work));
    meter.start("controller: states", (m * n * points) as u64);
    (masks(g, &k, n, semantics, meter), transitions)
}

/// The allowed modes of every product state from the thresholds.
fn masks<G: Transitions>(
    g: &G,
    k: &[u8],
    n: usize,
    semantics: Semantics,
    meter: &crate::progress::Meter,
) -> Vec<u8> {
    let (m, points) = (g.modes(), g.points());
    let lose = n as u8;
    let mut out = crate::memory::zeroed::<u8>(m * n * points);
    // Planes (p, i) in parallel, and each in fixed blocks: the planes at i = N − 1 do nearly all
    // the work, and blocks let both threads share them.
    out.par_chunks_mut(points)
        .enumerate()
        .for_each(|(plane, masks)| {
            let (p, i) = (plane / n, plane % n);
            let row = &k[p * points..(p + 1) * points];
            masks.par_chunks_mut(BLOCK).enumerate().for_each_init(
                G::Buf::default,
                |buf, (b, block)| {
                    let q0 = b * BLOCK;
                    let winning = |q: usize| (i as u8) >= row[q];
                    if i < n - 1 {
                        for (j, mask) in block.iter_mut().enumerate() {
                            if winning(q0 + j) {
                                *mask = 1 << p;
                            }
                        }
                        meter.add(block.len() as u64);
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
                            let all_or_any =
                                |row2: &[u8], pred: &dyn Fn(u8) -> bool| match semantics {
                                    Semantics::Adversarial => {
                                        !s.is_empty() && s.iter().all(|&t| pred(row2[t as usize]))
                                    }
                                    Semantics::Choice => s.iter().any(|&t| pred(row2[t as usize])),
                                };
                            let mut bits = 0u8;
                            for p2 in 0..m {
                                let row2 = &k[p2 * points..(p2 + 1) * points];
                                let ok = if p2 == p && n >= 2 {
                                    // Staying is allowed iff no successor is lost, and a winning
                                    // row's k is N − 1 exactly when one is (k = max(0, v − 1) of
                                    // the max, or under choice the min, v of its successors): no
                                    // scan needed.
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
                    meter.add(block.len() as u64);
                },
            );
        });
    out
}
