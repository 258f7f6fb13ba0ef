//! The safety game of Thm 4.1 under `adversarial` semantics, for up to 8 modes: the common case
//! (`swc synth specs/boost.sw`), specialised from the generic worklist in [`super::safety`].
//!
//! Each state keeps one byte, bit p set while mode p is allowed (all of post_p(q) winning). That
//! byte *is* the controller's allowed-mode set (one mask byte per state), so nothing is packed
//! afterwards, and a state is winning exactly while its byte is nonzero. The states that left W
//! are processed level by level: t clears bit p of every q ∈ pred_p(t), and a q whose byte
//! reaches 0 joins the next level. Each predecessor edge is read once, the linear-time algorithm
//! of the generic solver with one byte of state per point instead of one per (point, mode), and
//! large levels are shared between the threads. A test checks it equals the generic solver.

use crate::abstraction::{Abstraction, Csr};
use rayon::prelude::*;
use std::sync::atomic::{AtomicU8, Ordering};

/// Points per parallel work item (fixed: the result never depends on the thread count).
const CHUNK: usize = 16384;

/// The allowed-mode masks of the most permissive safety controller (adversarial, m ≤ 8).
pub fn safety(a: &Abstraction, preds: &[Csr], safe: &[bool]) -> Vec<u8> {
    let m = a.modes();
    assert!((1..=8).contains(&m), "plain::safety: 1 to 8 modes");
    let points = a.points();
    // Initial masks: q safe, post_p(q) nonempty and all safe. Parallel over fixed chunks; each
    // chunk also lists its safe states with no allowed mode, the first to leave W.
    let mut mask = crate::memory::zeroed::<u8>(points);
    let losing: Vec<Vec<u32>> = mask
        .par_chunks_mut(CHUNK)
        .enumerate()
        .map(|(c, out)| {
            let mut lost = Vec::new();
            for (k, x) in out.iter_mut().enumerate() {
                let q = c * CHUNK + k;
                if !safe[q] {
                    continue;
                }
                let mut bits = 0u8;
                for (p, post) in a.posts.iter().enumerate() {
                    let row = post.row(q);
                    if !row.is_empty() && row.iter().all(|&t| safe[t as usize]) {
                        bits |= 1 << p;
                    }
                }
                *x = bits;
                if bits == 0 {
                    lost.push(q as u32);
                }
            }
            lost
        })
        .collect();
    let mut frontier: Vec<u32> = crate::memory::with_capacity(losing.iter().map(Vec::len).sum());
    for l in &losing {
        frontier.extend_from_slice(l);
    }
    drop(losing);
    // Level by level: the states that left W, then those that left because of them, … Each
    // predecessor edge is still read once (a bit is cleared at most once). A large level is
    // split over the threads; the bits are atomics, and exactly one thread sees a byte reach 0
    // (fetch_and returns the old value), so each state enters the next level once. The levels'
    // order may vary with the thread count, the greatest fixed point, which is all that is
    // returned, does not.
    let mask: Vec<AtomicU8> = mask.into_iter().map(AtomicU8::new).collect();
    let clear = |t: u32, parallel: bool, out: &mut Vec<u32>| {
        for (p, pred) in preds.iter().enumerate() {
            let bit = 1u8 << p;
            for &q in pred.row(t as usize) {
                let cell = &mask[q as usize];
                let g = cell.load(Ordering::Relaxed);
                if g & bit == 0 {
                    continue;
                }
                let old = if parallel {
                    cell.fetch_and(!bit, Ordering::Relaxed)
                } else {
                    cell.store(g & !bit, Ordering::Relaxed);
                    g
                };
                if old == bit {
                    out.push(q);
                }
            }
        }
    };
    let mut next = Vec::new();
    while !frontier.is_empty() {
        next.clear();
        if frontier.len() < PARALLEL_LEVEL {
            for &t in &frontier {
                clear(t, false, &mut next);
            }
        } else {
            let parts: Vec<Vec<u32>> = frontier
                .par_chunks(LEVEL_BLOCK)
                .map(|ts| {
                    let mut part = Vec::new();
                    for &t in ts {
                        clear(t, true, &mut part);
                    }
                    part
                })
                .collect();
            for part in parts {
                next.extend_from_slice(&part);
            }
        }
        // The two level buffers swap roles: no allocation per level once they have grown.
        std::mem::swap(&mut frontier, &mut next);
    }
    mask.into_iter().map(AtomicU8::into_inner).collect()
}

/// Levels with at least this many states are split over the threads.
const PARALLEL_LEVEL: usize = 8192;
/// States of a level per parallel work item.
const LEVEL_BLOCK: usize = 2048;

#[cfg(test)]
mod tests {
    use super::super::{Semantics, arena::Arena, arena::PlainArena, safe_points};
    use crate::{abstraction, driver};

    /// The specialised solver against the generic worklist over the plain arena.
    #[test]
    fn equals_the_generic_worklist() {
        for name in ["boost_coarse.sw", "boost.sw"] {
            let text =
                std::fs::read_to_string(format!("{}/specs/{name}", env!("CARGO_MANIFEST_DIR")))
                    .unwrap();
            let c = driver::check(&text).unwrap();
            let a = abstraction::build(&c);
            let preds: Vec<_> = a.posts.iter().map(|p| p.transpose(a.points())).collect();
            let safe = safe_points(&a, &c.safe, &c.avoid);
            let arena = PlainArena::new(&a, &preds);
            let generic = arena.pack(&super::super::safety(&arena, &safe, Semantics::Adversarial));
            let fast = super::safety(&a, &preds, &safe);
            assert_eq!(fast, generic, "{name}");
            assert!(fast.iter().any(|&x| x != 0), "{name}: nothing winning");
            assert!(fast.contains(&0), "{name}: everything winning");
        }
    }
}
