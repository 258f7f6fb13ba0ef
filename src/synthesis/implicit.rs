//! The safety game of Thm 4.1 on the implicit abstraction (issue 11): memory proportional to the
//! lattice points, not to the transitions.
//!
//! Per point one byte, bit p set while mode p is allowed — the controller's mask itself, as in
//! [`super::plain`] — and one bit of safe ∖ avoid. Successors and predecessors are computed on
//! demand ([`Implicit::post`], [`Implicit::pre`]), never stored. The same level-by-level worklist
//! as the stored solver:
//!
//! - initial masks: bit p of a safe q is set when post_p(q) is non-empty and all safe
//!   (`adversarial`), or has a safe point (`choice`);
//! - a state t that left W visits its predecessors (q, p): under `adversarial` bit p of q is
//!   cleared; under `choice` it is cleared when no successor of (q, p) is still winning
//!   (re-counted on demand instead of a stored counter per (point, mode)). A q whose byte
//!   reaches 0 joins the next level.
//!
//! A bit is cleared at most once and each (t, p) is expanded once, so the work is one sweep of
//! every (point, mode) and one predecessor enumeration per (lost state, mode) — plus, under
//! `choice`, one successor enumeration per predecessor visited. The greatest fixed point does
//! not depend on the order in which a level is processed, so the masks are identical for any
//! thread count (the levels are shared between threads with atomic bit clears).

use crate::abstraction::Flat;
use crate::abstraction::implicit::{Implicit, Scratch};
use crate::lattice::IndexBox;
use crate::vocab::Semantics;
use rayon::prelude::*;
use std::sync::OnceLock;
use std::sync::atomic::{AtomicU8, AtomicU64, AtomicUsize, Ordering};

/// Points per parallel work item of the initial sweep (fixed: the split never depends on the
/// thread count).
const CHUNK: usize = 16384;
/// The sweep asks for the successors of at most this many transitions at once (per thread):
/// a run of safe points is cut into pieces of `LIST / most_successors` points, so that a
/// lattice whose posts have thousands of successors (150-D) does not hold a chunk's worth.
/// (Defined in `certify`, whose estimate counts it.)
pub const LIST: usize = crate::certify::SWEEP_LIST;
/// A worklist level lists at most points/`LISTED` states, past that a bit per point (defined in
/// `certify`, whose estimate counts it).
const LISTED: usize = crate::certify::LEVEL_LISTED;
/// Levels with at least this many states are split over the threads.
const PARALLEL_LEVEL: usize = 1024;
/// States of a level per parallel work item.
const LEVEL_BLOCK: usize = 256;

/// One bit per lattice point.
pub struct Bits(Vec<u64>);

impl Bits {
    #[inline]
    pub fn get(&self, i: usize) -> bool {
        self.0[i >> 6] >> (i & 63) & 1 == 1
    }

    /// The words, bit i of the set at bit i % 64 of word i / 64.
    pub fn into_words(self) -> Vec<u64> {
        self.0
    }

    fn fill(&mut self, from: usize, to: usize, value: bool) {
        for i in from..=to {
            let (w, b) = (i >> 6, 1u64 << (i & 63));
            if value {
                self.0[w] |= b;
            } else {
                self.0[w] &= !b;
            }
        }
    }

    /// Bytes held.
    pub fn bytes(&self) -> usize {
        8 * self.0.len()
    }

    /// The points in both sets.
    pub fn and(&self, other: &Bits) -> Bits {
        Bits(self.0.iter().zip(&other.0).map(|(a, b)| a & b).collect())
    }

    /// One flag per point, for the games on `bool` sets (`synthesis::target_game`).
    pub fn flags(&self, points: usize) -> Vec<bool> {
        let mut out = crate::memory::with_capacity(points);
        out.extend((0..points).map(|q| self.get(q)));
        out
    }
}

/// The points of the lattice `shape`, `lo` in the union of `inside` minus the union of `outside`
/// (the bit version of `super::points_in`: each box covers one interval of every line).
pub fn points_in(shape: &[u64], lo: &[i64], inside: &[IndexBox], outside: &[IndexBox]) -> Bits {
    let points = shape.iter().product::<u64>() as usize;
    points_in_range(shape, lo, inside, outside, 0..points)
}

/// [`points_in`] of the points in `range` only, bit i for point `range.start + i` (a rank's
/// window in `distributed`).
pub fn points_in_range(
    shape: &[u64],
    lo: &[i64],
    inside: &[IndexBox],
    outside: &[IndexBox],
    range: std::ops::Range<usize>,
) -> Bits {
    let n = shape.len();
    let s0 = (shape[0] as usize).max(1);
    let mut out = Bits(crate::memory::zeroed::<u64>(range.len().div_ceil(64)));
    if range.is_empty() {
        return out;
    }
    // The lattice indices of the first line that meets the range.
    let first = range.start / s0;
    let mut k: Vec<i64> = lo.to_vec();
    let mut rest = first;
    for i in 1..n {
        k[i] = lo[i] + (rest % shape[i] as usize) as i64;
        rest /= shape[i] as usize;
    }
    for line in first..(range.end - 1) / s0 + 1 {
        for (boxes, value) in [(inside, true), (outside, false)] {
            for b in boxes {
                if (1..n).all(|i| b.lo[i] <= k[i] && k[i] <= b.hi[i]) {
                    let from = (b.lo[0] - lo[0]).max(0);
                    let to = (b.hi[0] - lo[0]).min(s0 as i64 - 1);
                    if from <= to {
                        let from = (line * s0 + from as usize).max(range.start);
                        let to = (line * s0 + to as usize).min(range.end - 1);
                        if from <= to {
                            out.fill(from - range.start, to - range.start, value);
                        }
                    }
                }
            }
        }
        for i in 1..n {
            if k[i] < lo[i] + shape[i] as i64 - 1 {
                k[i] += 1;
                break;
            }
            k[i] = lo[i];
        }
    }
    out
}

/// The states of one level of the worklist: a bounded list, and a bit per point past it.
struct Level<I> {
    list: Vec<I>,
    bits: Option<Vec<AtomicU64>>,
}

impl<I> Level<I> {
    fn is_empty(&self) -> bool {
        self.list.is_empty() && self.bits.is_none()
    }
}

/// Where a work item puts the states that join the next level: its own list while the level's
/// lists hold fewer than `limit` states, then the level's bit array (allocated on first use).
struct Sink<'a, I> {
    part: Vec<I>,
    listed: &'a AtomicUsize,
    limit: usize,
    spill: &'a OnceLock<Vec<AtomicU64>>,
    points: usize,
}

impl<I: Flat> Sink<'_, I> {
    fn push(&mut self, q: I) {
        if self.listed.fetch_add(1, Ordering::Relaxed) < self.limit {
            self.part.push(q);
        } else {
            let bits = self.spill.get_or_init(|| {
                crate::memory::zeroed::<u64>(self.points.div_ceil(64))
                    .into_iter()
                    .map(AtomicU64::new)
                    .collect()
            });
            bits[q.get() >> 6].fetch_or(1 << (q.get() & 63), Ordering::Relaxed);
        }
    }
}

/// What the safety game computed: the masks (the controller) and the transitions leaving safe
/// points (counted in the sweep, for the summary).
pub struct Solved {
    pub masks: Vec<u8>,
    pub transitions: u64,
}

/// The allowed-mode masks of the most permissive safety controller (m ≤ 8). Points are
/// numbered in u32 where they fit, else in u64 (the lists then take twice the bytes).
pub fn safety(
    imp: &Implicit,
    safe: &Bits,
    semantics: Semantics,
    meter: &crate::progress::Meter,
) -> Solved {
    if imp.points() <= u32::MAX as usize {
        safety_in::<u32>(imp, safe, semantics, meter, None)
    } else {
        safety_in::<u64>(imp, safe, semantics, meter, None)
    }
}

/// [`safety`] in numbering `I`, with at most `limit` states listed per level (default
/// points/128; tests make every level spill).
fn safety_in<I: Flat>(
    imp: &Implicit,
    safe: &Bits,
    semantics: Semantics,
    meter: &crate::progress::Meter,
    limit: Option<usize>,
) -> Solved {
    let m = imp.modes();
    assert!((1..=8).contains(&m), "implicit::safety: 1 to 8 modes");
    let choice = semantics == Semantics::Choice;
    let points = imp.points();
    let mut mask = crate::memory::zeroed::<u8>(points);
    let piece = (LIST as u128 / imp.most_successors).max(1) as usize;
    // A level is a list of at most `limit` states plus, past that, a bit per point (so that
    // a level never needs more than points/16 + points/8 bytes). The first level, the points
    // the sweep finds lost, too: where the sweep loses most safe points, a list of them all
    // would take 4 to 8 bytes per point.
    let limit = limit.unwrap_or((points / LISTED).max(PARALLEL_LEVEL));
    let (listed, spill) = (AtomicUsize::new(0), OnceLock::new());
    meter.start("sweep: points", points as u64);
    let swept: Vec<(Vec<I>, u64)> = mask
        .par_chunks_mut(CHUNK)
        .enumerate()
        .map_init(Vec::new, |ends, (c, out)| {
            let mut lost = Sink {
                part: Vec::new(),
                listed: &listed,
                limit,
                spill: &spill,
                points,
            };
            let mut transitions = 0u64;
            let start = c * CHUNK;
            // Runs of consecutive safe points, each swept mode by mode with the stored
            // build's row routine (no division per point; the 2-D fast path).
            let mut i = 0;
            while i < out.len() {
                if !safe.get(start + i) {
                    i += 1;
                    continue;
                }
                let mut j = i;
                while j < out.len() && j - i < piece && safe.get(start + j) {
                    j += 1;
                }
                ends.resize(j - i, 0);
                for p in 0..m {
                    let list = imp.rows::<I>(p, start + i..start + j, ends);
                    transitions += list.len() as u64;
                    let mut from = 0usize;
                    for (x, &end) in out[i..j].iter_mut().zip(ends.iter()) {
                        let row = &list[from..end as usize];
                        from = end as usize;
                        let ok = if choice {
                            row.iter().any(|&t| safe.get(t.get()))
                        } else {
                            !row.is_empty() && row.iter().all(|&t| safe.get(t.get()))
                        };
                        *x |= (ok as u8) << p;
                    }
                }
                for (k, x) in out[i..j].iter().enumerate() {
                    if *x == 0 {
                        lost.push(I::from_u64((start + i + k) as u64));
                    }
                }
                i = j;
            }
            meter.add(out.len() as u64);
            (lost.part, transitions)
        })
        .collect();
    let transitions = swept.iter().map(|(_, t)| t).sum();
    let mut frontier: Vec<I> =
        crate::memory::with_capacity(swept.iter().map(|(l, _)| l.len()).sum());
    for (l, _) in &swept {
        frontier.extend_from_slice(l);
    }
    drop(swept);
    let mask: Vec<AtomicU8> = mask.into_iter().map(AtomicU8::new).collect();
    // t left W: visit its predecessors. `parallel` selects atomic read-modify-writes.
    let clear = |t: I,
                 parallel: bool,
                 s: &mut Scratch,
                 pre: &mut Vec<I>,
                 row: &mut Vec<I>,
                 out: &mut Sink<I>| {
        for p in 0..m {
            let bit = 1u8 << p;
            pre.clear();
            // Only the predecessors that still have bit p can change.
            let live = |q: usize| mask[q].load(Ordering::Relaxed) & bit != 0;
            imp.pre_where(t.get() as u64, p, s, live, pre);
            for &q in pre.iter() {
                let cell = &mask[q.get()];
                let g = cell.load(Ordering::Relaxed);
                if g & bit == 0 {
                    continue;
                }
                if choice {
                    row.clear();
                    imp.post(q.get() as u64, p, s, row);
                    if row
                        .iter()
                        .any(|&u| mask[u.get()].load(Ordering::Relaxed) != 0)
                    {
                        continue;
                    }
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
    meter.start("worklist: states lost", 0);
    meter.add(listed.load(Ordering::Relaxed) as u64);
    let mut level = Level {
        list: frontier,
        bits: spill.into_inner(),
    };
    let (mut s, mut pre, mut row) = (Scratch::default(), Vec::new(), Vec::new());
    while !level.is_empty() {
        let listed = AtomicUsize::new(0);
        let spill = OnceLock::new();
        let sink = || Sink {
            part: Vec::new(),
            listed: &listed,
            limit,
            spill: &spill,
            points,
        };
        let mut list = Vec::new();
        if level.list.len() < PARALLEL_LEVEL && level.bits.is_none() {
            let mut out = sink();
            for &t in &level.list {
                clear(t, false, &mut s, &mut pre, &mut row, &mut out);
            }
            list = out.part;
        } else {
            let init = || (Scratch::default(), Vec::new(), Vec::new());
            let mut parts: Vec<Vec<I>> = level
                .list
                .par_chunks(LEVEL_BLOCK)
                .map_init(init, |(s, pre, row), ts| {
                    let mut out = sink();
                    for &t in ts {
                        clear(t, true, s, pre, row, &mut out);
                    }
                    out.part
                })
                .collect();
            if let Some(bits) = &level.bits {
                parts.extend(
                    bits.par_chunks(LEVEL_BLOCK / 64)
                        .enumerate()
                        .map_init(init, |(s, pre, row), (c, words)| {
                            let mut out = sink();
                            for (w, word) in words.iter().enumerate() {
                                let mut x = word.load(Ordering::Relaxed);
                                while x != 0 {
                                    let t = (c * (LEVEL_BLOCK / 64) + w) * 64
                                        + x.trailing_zeros() as usize;
                                    x &= x - 1;
                                    clear(I::from_u64(t as u64), true, s, pre, row, &mut out);
                                }
                            }
                            out.part
                        })
                        .collect::<Vec<_>>(),
                );
            }
            list.reserve_exact(parts.iter().map(Vec::len).sum());
            for part in parts {
                list.extend_from_slice(&part);
            }
        }
        meter.add(listed.load(Ordering::Relaxed) as u64);
        level = Level {
            list,
            bits: spill.into_inner(),
        };
    }
    Solved {
        masks: mask.into_iter().map(AtomicU8::into_inner).collect(),
        transitions,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The 64-bit numbering (used past 2³² points) gives the masks of the 32-bit one, both
    /// semantics, on the 3-D example and the coarse boost converter.
    #[test]
    fn wide_numbering_gives_the_same_masks() {
        for name in ["heater3.sw", "boost_coarse.sw"] {
            let text =
                std::fs::read_to_string(format!("{}/specs/{name}", env!("CARGO_MANIFEST_DIR")))
                    .unwrap();
            let c = crate::driver::check(&text).unwrap();
            let imp = Implicit::new(&c).unwrap();
            let safe = points_in(&imp.shape, &imp.lo, &c.safe, &c.avoid);
            for sem in [Semantics::Adversarial, Semantics::Choice] {
                let meter = Default::default();
                let narrow = safety_in::<u32>(&imp, &safe, sem, &meter, None);
                let wide = safety_in::<u64>(&imp, &safe, sem, &meter, None);
                assert!(narrow.masks == wide.masks, "{name} {sem:?}");
                // Levels spilled into bits past 0 or 5 listed states, the sweep's first level
                // included: the same masks.
                for limit in [0, 5] {
                    let spilled = safety_in::<u32>(&imp, &safe, sem, &meter, Some(limit));
                    assert!(
                        narrow.masks == spilled.masks,
                        "{name} {sem:?} limit {limit}"
                    );
                }
                assert_eq!(narrow.transitions, wide.transitions);
                assert!(
                    narrow.masks.iter().any(|&x| x != 0),
                    "{name}: nothing winning"
                );
            }
        }
    }
}
