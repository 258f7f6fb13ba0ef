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
//! greatest fixed point is reached by a worklist from k = 0 on safe points (everything winning):
//! thresholds only grow, and when k(p, q') grows the rows that read it are rechecked — those
//! of pred_p(q'), and, when it leaves 0, those of pred_{p'}(q') for p' ≠ p. The state is m·P
//! bytes instead of m·N·P, and the result equals the explicit product game (tests).

use crate::abstraction::{Abstraction, Csr};
use crate::syntax::ast::Semantics;

/// The allowed-mode masks (one byte per product state, m ≤ 8, index (p·N + i)·P + q) of the
/// most permissive safety controller on the dwell-time product.
pub fn safety(
    a: &Abstraction,
    preds: &[Csr],
    safe: &[bool],
    n: usize,
    semantics: Semantics,
) -> Vec<u8> {
    let (m, points) = (a.modes(), a.points());
    assert!(
        m <= 8 && (1..255).contains(&n),
        "threshold solver: m ≤ 8, N < 255"
    );
    let lose = n as u8;
    let mut k = crate::memory::zeroed::<u8>(m * points);
    for p in 0..m {
        for q in 0..points {
            if !safe[q] {
                k[p * points + q] = lose;
            }
        }
    }
    let threshold = |k: &[u8], p: usize, q: usize| -> u8 {
        let s = a.post(q as u32, p);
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
    let mut dirty = crate::memory::zeroed::<bool>(m * points);
    let mut work: Vec<u32> = Vec::new();
    // When k(p, q) grows from `old`, the rows that read it must be rechecked.
    let notify =
        |k: &[u8], dirty: &mut [bool], work: &mut Vec<u32>, p: usize, q: usize, old: u8| {
            let mut push = |row: usize| {
                if !dirty[row] && k[row] < lose {
                    dirty[row] = true;
                    work.push(row as u32);
                }
            };
            for &q0 in preds[p].row(q) {
                push(p * points + q0 as usize);
            }
            if old == 0 {
                for p2 in (0..m).filter(|&p2| p2 != p) {
                    for &q0 in preds[p2].row(q) {
                        push(p2 * points + q0 as usize);
                    }
                }
            }
        };
    // One pass over every row in index order, then the worklist of rows whose inputs changed.
    for p in 0..m {
        for q in 0..points {
            let r = p * points + q;
            if k[r] == lose {
                continue;
            }
            let new = threshold(&k, p, q);
            if new > k[r] {
                let old = k[r];
                k[r] = new;
                notify(&k, &mut dirty, &mut work, p, q, old);
            }
        }
    }
    while let Some(r) = work.pop() {
        let r = r as usize;
        dirty[r] = false;
        let (p, q) = (r / points, r % points);
        let new = threshold(&k, p, q);
        if new > k[r] {
            let old = k[r];
            k[r] = new;
            notify(&k, &mut dirty, &mut work, p, q, old);
        }
    }
    masks(a, &k, n, semantics)
}

/// The allowed modes of every product state from the thresholds.
fn masks(a: &Abstraction, k: &[u8], n: usize, semantics: Semantics) -> Vec<u8> {
    use rayon::prelude::*;
    let (m, points) = (a.modes(), a.points());
    let lose = n as u8;
    let mut out = vec![0u8; m * n * points];
    out.par_chunks_mut(points)
        .enumerate()
        .for_each(|(plane, masks)| {
            let (p, i) = (plane / n, plane % n);
            let row = &k[p * points..(p + 1) * points];
            for (q, mask) in masks.iter_mut().enumerate() {
                if (i as u8) < row[q] {
                    continue; // not winning
                }
                if i < n - 1 {
                    *mask = 1 << p;
                    continue;
                }
                let s = a.post(q as u32, p);
                let all_or_any = |row2: &[u8], pred: &dyn Fn(u8) -> bool| match semantics {
                    Semantics::Adversarial => {
                        !s.is_empty() && s.iter().all(|&t| pred(row2[t as usize]))
                    }
                    Semantics::Choice => s.iter().any(|&t| pred(row2[t as usize])),
                };
                let mut bits = 0u8;
                for p2 in 0..m {
                    let row2 = &k[p2 * points..(p2 + 1) * points];
                    let ok = if p2 == p {
                        all_or_any(row2, &|v| v < lose)
                    } else {
                        all_or_any(row2, &|v| v == 0)
                    };
                    if ok {
                        bits |= 1 << p2;
                    }
                }
                *mask = bits;
            }
        });
    out
}
