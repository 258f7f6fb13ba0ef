//! The safety game of Thm 4.1 on one rank's slab of the implicit abstraction, and the
//! consistency check of the slab's controller.
//!
//! The single-process solver (`synthesis::implicit`) on a window of the lattice, in less memory:
//! the masks of the rank's own points only, packed (a mode bit each, m rounded up to 1, 2, 4 or
//! 8 bits a point: [`Masks`]), and one *alive* bit per point of the window (safe ∖ avoid at the
//! start; cleared when the point is lost, by this rank for its own points, on receipt for the
//! halo's), so that a rank whose halo is the whole lattice (specs/heater3.sw) still holds a
//! bit, not a byte, per point it does not own. Levels of local indices (lists, spilling into a
//! bit per own point past own/[`LISTED`] states). Each level's own losses are processed, then
//! sent to the ranks whose windows hold them ([`super::Slabs::neighbours`]) in batches of at
//! most [`batch`] states per rank and exchange; a received state is marked dead and its
//! predecessors among the rank's own points are visited at once, as a local loss's are.
//!
//! Why the masks are the single-process ones: a bit of an own point is cleared only when a
//! successor is known lost (`adversarial`) or every successor is (`choice`), and a halo point
//! is known lost only after its owner lost it — so no bit is cleared that the greatest fixed
//! point keeps. Conversely every loss is processed on every rank that holds a predecessor of it
//! (the predecessors of t are within the halo of t, so in the windows that hold t), after it is
//! marked dead there, so every bit the fixed point clears is cleared before the levels end: the
//! result is the greatest fixed point, which does not depend on the order of the work
//! (docs/theory.md, "Distributed synthesis").

use super::{Comm, Slabs};
use crate::abstraction::implicit::{Implicit, Scratch};
use crate::synthesis::implicit::points_in_range;
use crate::vocab::Semantics;
use rayon::prelude::*;
use std::sync::OnceLock;
use std::sync::atomic::{AtomicU8, AtomicU64, AtomicUsize, Ordering};

/// Points per parallel work item of the sweep (a multiple of 8: items start on bytes).
const CHUNK: usize = 16384;
/// A level lists at most own/`LISTED` states, past that a bit per own point.
pub const LISTED: usize = crate::certify::LEVEL_LISTED;
/// States of a level per parallel work item.
const LEVEL_BLOCK: usize = 256;

/// The states a rank sends to one other rank per exchange, at most: own/`LISTED` (the bound
/// of a listed level), between 2¹⁶ (fewer exchanges on small slabs) and 2¹⁸ (2 MiB per
/// destination: the buffers of an exchange, sent and received, were the largest term of a
/// rank's estimate on heater3 at η = 0.0025 with 4 ranks, 211 MB of 612, for a few hundred
/// more exchanges of microseconds each).
pub fn batch(own: usize) -> usize {
    (own / LISTED).clamp(1 << 16, 1 << 18)
}

/// The sizes that bound a rank's buffers: states per exchange and destination, and states a
/// level lists before it spills into bits. [`Limits::of`] in use; the tests make both tiny, so
/// that small lattices exchange in many batches and spill.
#[derive(Clone, Copy, Debug)]
pub struct Limits {
    pub batch: usize,
    pub listed: usize,
}

impl Limits {
    /// The limits of a rank owning `own` points.
    pub fn of(own: usize) -> Limits {
        Limits {
            batch: batch(own),
            listed: (own / LISTED).max(1024),
        }
    }
}

/// The masks of a rank's own points (bit p of point i's field set iff mode p is allowed),
/// `width` bits each, packed in bytes.
pub struct Masks {
    width: u32,
    bytes: Vec<AtomicU8>,
}

impl Masks {
    /// The bits a point's mask takes for `m` modes (1 ≤ m ≤ 8): 1, 2, 4 or 8.
    pub fn width(m: usize) -> u32 {
        m.next_power_of_two() as u32
    }

    /// The bytes of the masks of `points` points of `m` modes.
    pub fn bytes(points: usize, m: usize) -> usize {
        (points * Self::width(m) as usize).div_ceil(8)
    }

    fn field(&self) -> u8 {
        ((1u16 << self.width) - 1) as u8
    }

    /// Point i's mask.
    #[inline]
    pub fn get(&self, i: usize) -> u8 {
        let at = i * self.width as usize;
        self.bytes[at / 8].load(Ordering::Relaxed) >> (at % 8) & self.field()
    }

    /// The empty masks of `points` points of `m` modes.
    pub(super) fn empty(points: usize, m: usize) -> Masks {
        Masks {
            width: Self::width(m),
            bytes: crate::memory::zeroed::<u8>(Self::bytes(points, m))
                .into_iter()
                .map(AtomicU8::new)
                .collect(),
        }
    }

    /// Allows the modes of `bits` at point i.
    #[inline]
    pub(super) fn allow(&self, i: usize, bits: u8) {
        let at = i * self.width as usize;
        self.bytes[at / 8].fetch_or(bits << (at % 8), Ordering::Relaxed);
    }

    /// Clears mode p of point i; returns the mask before.
    #[inline]
    fn clear(&self, i: usize, p: usize) -> u8 {
        let at = i * self.width as usize;
        let before = self.bytes[at / 8].fetch_and(!(1u8 << (at % 8 + p)), Ordering::Relaxed);
        before >> (at % 8) & self.field()
    }

    /// The masks of points `range`, a byte each.
    pub fn unpacked(&self, range: std::ops::Range<usize>) -> Vec<u8> {
        range.map(|i| self.get(i)).collect()
    }
}

/// What one rank computed.
pub struct SlabSolved {
    /// The masks of the rank's own points.
    pub masks: Masks,
    /// Bit i: point `window.start + i` of the rank's window is winning (for its own points,
    /// iff its mask is not empty).
    pub alive: Vec<u64>,
    /// Transitions leaving this rank's safe points.
    pub transitions: u64,
    /// Levels of the worklist that lost states (the same on every rank).
    pub rounds: u64,
    /// Exchanges over all levels (the same on every rank).
    pub exchanges: u64,
    /// Bytes this rank sent to the others over all rounds.
    pub sent: u64,
}

impl SlabSolved {
    /// Whether point `window.start + i` is winning.
    #[inline]
    pub fn winning(&self, i: usize) -> bool {
        self.alive[i >> 6] >> (i & 63) & 1 == 1
    }
}

/// The states of one level: local indices, a bounded list and a bit per own point past it.
struct Level {
    list: Vec<u64>,
    bits: Option<Vec<AtomicU64>>,
}

/// Where a work item puts the states its level loses (as `synthesis::implicit`'s sink); a
/// spilled state t (a window index) is bit t − `offset` of `spill`.
struct Sink<'a> {
    part: Vec<u64>,
    listed: &'a AtomicUsize,
    limit: usize,
    spill: &'a OnceLock<Vec<AtomicU64>>,
    offset: usize,
    points: usize,
}

impl<'a> Sink<'a> {
    fn new(
        listed: &'a AtomicUsize,
        spill: &'a OnceLock<Vec<AtomicU64>>,
        limit: usize,
        offset: usize,
        points: usize,
    ) -> Sink<'a> {
        Sink {
            part: Vec::new(),
            listed,
            limit,
            spill,
            offset,
            points,
        }
    }

    fn push(&mut self, q: u64) {
        if self.listed.fetch_add(1, Ordering::Relaxed) < self.limit {
            self.part.push(q);
        } else {
            let bits = self.spill.get_or_init(|| {
                crate::memory::zeroed::<u64>(self.points.div_ceil(64))
                    .into_iter()
                    .map(AtomicU64::new)
                    .collect()
            });
            let i = q as usize - self.offset;
            bits[i >> 6].fetch_or(1 << (i & 63), Ordering::Relaxed);
        }
    }
}

/// The halo bound broken: a bug in `Implicit::index_reach`, not an input's fault (every rank
/// would compute wrong masks from here, so the rank stops).
pub(super) fn outside(t: u64, window: &std::ops::Range<usize>) -> ! {
    panic!(
        "distributed: point {t} is a successor or predecessor outside the window {window:?} (the halo bound is wrong)"
    )
}

/// The safety game of Thm 4.1 on `comm`'s slab of `slabs` (m ≤ 8 modes): every rank calls it.
pub fn safety(
    imp: &Implicit,
    safe_boxes: &[crate::lattice::IndexBox],
    avoid: &[crate::lattice::IndexBox],
    slabs: &Slabs,
    comm: &dyn Comm,
    semantics: Semantics,
    meter: &crate::progress::Meter,
) -> SlabSolved {
    let limits = Limits::of(slabs.own(comm.rank()).len());
    safety_with(
        imp, safe_boxes, avoid, slabs, comm, semantics, meter, limits,
    )
}

/// [`safety`] with the given limits.
#[allow(clippy::too_many_arguments)]
pub fn safety_with(
    imp: &Implicit,
    safe_boxes: &[crate::lattice::IndexBox],
    avoid: &[crate::lattice::IndexBox],
    slabs: &Slabs,
    comm: &dyn Comm,
    semantics: Semantics,
    meter: &crate::progress::Meter,
    limits: Limits,
) -> SlabSolved {
    let m = imp.modes();
    assert!((1..=8).contains(&m), "distributed::safety: 1 to 8 modes");
    assert_eq!(
        slabs.ranks(),
        comm.size(),
        "distributed::safety: one slab per rank"
    );
    let choice = semantics == Semantics::Choice;
    let r = comm.rank();
    let own = slabs.own(r);
    let win = slabs.window(r);
    let (w0, o0) = (win.start, own.start - win.start);
    let local = |t: usize| -> usize {
        if !win.contains(&t) {
            outside(t as u64, &win);
        }
        t - w0
    };
    // Alive: safe ∖ avoid over the window; the owners send what they lose.
    let alive: Vec<AtomicU64> =
        points_in_range(&imp.shape, &imp.lo, safe_boxes, avoid, win.clone())
            .into_words()
            .into_iter()
            .map(AtomicU64::new)
            .collect();
    let is_alive = |t: usize| alive[t >> 6].load(Ordering::Relaxed) >> (t & 63) & 1 == 1;
    let kill = |t: usize| {
        alive[t >> 6].fetch_and(!(1 << (t & 63)), Ordering::Relaxed);
    };
    let width = Masks::width(m) as usize;
    let mut packed = crate::memory::zeroed::<u8>(Masks::bytes(own.len(), m));
    let piece = (crate::synthesis::implicit::LIST as u128 / imp.most_successors).max(1) as usize;
    let limit = limits.listed;
    let (listed, spill) = (AtomicUsize::new(0), OnceLock::new());
    meter.start("sweep: points", own.len() as u64);
    let swept: Vec<(Vec<u64>, u64)> = packed
        .par_chunks_mut(CHUNK * width / 8)
        .enumerate()
        .map_init(
            || (Vec::new(), Vec::new()),
            |(ends, masks), (c, out)| {
                let mut lost = Sink::new(&listed, &spill, limit, o0, own.len());
                let mut transitions = 0u64;
                let start = own.start + c * CHUNK;
                let len = CHUNK.min(own.end - start);
                masks.clear();
                masks.resize(len, 0u8);
                let mut i = 0;
                while i < len {
                    if !is_alive(start + i - w0) {
                        i += 1;
                        continue;
                    }
                    let mut j = i;
                    while j < len && j - i < piece && is_alive(start + j - w0) {
                        j += 1;
                    }
                    ends.resize(j - i, 0);
                    for p in 0..m {
                        let list = imp.rows::<u64>(p, start + i..start + j, ends);
                        transitions += list.len() as u64;
                        let mut from = 0usize;
                        for (x, &end) in masks[i..j].iter_mut().zip(ends.iter()) {
                            let row = &list[from..end as usize];
                            from = end as usize;
                            // Rows are increasing: their ends bound them.
                            if let (Some(&a), Some(&b)) = (row.first(), row.last()) {
                                local(a as usize);
                                local(b as usize);
                            }
                            // The sweep reads alive before any point is marked dead: safe ∖ avoid.
                            let ok = if choice {
                                row.iter().any(|&t| is_alive(t as usize - w0))
                            } else {
                                !row.is_empty() && row.iter().all(|&t| is_alive(t as usize - w0))
                            };
                            *x |= (ok as u8) << p;
                        }
                    }
                    for (k, &x) in masks[i..j].iter().enumerate() {
                        if x == 0 {
                            lost.push((start + i + k - w0) as u64);
                        }
                    }
                    i = j;
                }
                for (k, &x) in masks.iter().enumerate() {
                    out[k * width / 8] |= x << (k * width % 8);
                }
                meter.add(len as u64);
                (lost.part, transitions)
            },
        )
        .collect();
    let transitions = swept.iter().map(|(_, t)| t).sum();
    let mut list = crate::memory::with_capacity(swept.iter().map(|(l, _)| l.len()).sum());
    for (l, _) in &swept {
        list.extend_from_slice(l);
    }
    drop(swept);
    let mut level = Level {
        list,
        bits: spill.into_inner(),
    };
    let masks = Masks {
        width: width as u32,
        bytes: packed.into_iter().map(AtomicU8::new).collect(),
    };
    // The sweep's losses are dead from here on (the sweep read safe ∖ avoid only).
    let each = |level: &Level, f: &(dyn Fn(usize) + Sync)| {
        level.list.par_iter().for_each(|&t| f(t as usize));
        if let Some(bits) = &level.bits {
            bits.par_iter().enumerate().for_each(|(w, word)| {
                let mut x = word.load(Ordering::Relaxed);
                while x != 0 {
                    f(o0 + w * 64 + x.trailing_zeros() as usize);
                    x &= x - 1;
                }
            });
        }
    };
    each(&level, &kill);
    let mut count = listed.load(Ordering::Relaxed) as u64;
    let neighbours = slabs.neighbours(r);
    let clear =
        |t: usize, s: &mut Scratch, pre: &mut Vec<u64>, row: &mut Vec<u64>, out: &mut Sink| {
            for p in 0..m {
                let bit = 1u8 << p;
                pre.clear();
                let live = |q: usize| own.contains(&q) && masks.get(q - own.start) & bit != 0;
                imp.pre_where((w0 + t) as u64, p, s, live, pre);
                for &q in pre.iter() {
                    let i = q as usize - own.start;
                    if masks.get(i) & bit == 0 {
                        continue;
                    }
                    if choice {
                        row.clear();
                        imp.post(q, p, s, row);
                        if row.iter().any(|&u| is_alive(local(u as usize))) {
                            continue;
                        }
                    }
                    if masks.clear(i, p) == bit {
                        kill(q as usize - w0);
                        out.push(q - w0 as u64);
                    }
                }
            }
        };
    // Visits the predecessors of every state of `states` (window indices, dead), the new losses
    // into the next level's sink.
    let visit =
        |states: &[u64], listed: &AtomicUsize, spill: &OnceLock<Vec<AtomicU64>>| -> Vec<Vec<u64>> {
            states
                .par_chunks(LEVEL_BLOCK)
                .map_init(
                    || (Scratch::default(), Vec::new(), Vec::new()),
                    |(s, pre, row), ts| {
                        let mut out = Sink::new(listed, spill, limit, o0, own.len());
                        for &t in ts {
                            clear(t as usize, s, pre, row, &mut out);
                        }
                        out.part
                    },
                )
                .collect()
        };
    meter.start("worklist: states lost", 0);
    meter.add(count);
    let (mut rounds, mut exchanges, mut sent) = (0u64, 0u64, 0u64);
    let most = limits.batch.max(1);
    loop {
        if comm.sum(&[count])[0] == 0 {
            break;
        }
        rounds += 1;
        let listed = AtomicUsize::new(0);
        let spill = OnceLock::new();
        // The level's own losses, here.
        let mut parts = visit(&level.list, &listed, &spill);
        if let Some(bits) = &level.bits {
            parts.extend(
                bits.par_chunks(LEVEL_BLOCK / 64)
                    .enumerate()
                    .map_init(
                        || (Scratch::default(), Vec::new(), Vec::new()),
                        |(s, pre, row), (c, words)| {
                            let mut out = Sink::new(&listed, &spill, limit, o0, own.len());
                            for (w, word) in words.iter().enumerate() {
                                let mut x = word.load(Ordering::Relaxed);
                                while x != 0 {
                                    let t = o0
                                        + (c * (LEVEL_BLOCK / 64) + w) * 64
                                        + x.trailing_zeros() as usize;
                                    x &= x - 1;
                                    clear(t, s, pre, row, &mut out);
                                }
                            }
                            out.part
                        },
                    )
                    .collect::<Vec<_>>(),
            );
        }
        // Then to the ranks that read them, in batches; what arrives is marked dead and
        // visited at once.
        let mut states = level
            .list
            .iter()
            .map(|&t| t as usize)
            .chain(level.bits.iter().flat_map(|bits| {
                bits.iter().enumerate().flat_map(move |(w, word)| {
                    let mut x = word.load(Ordering::Relaxed);
                    std::iter::from_fn(move || {
                        (x != 0).then(|| {
                            let t = o0 + w * 64 + x.trailing_zeros() as usize;
                            x &= x - 1;
                            t
                        })
                    })
                })
            }));
        loop {
            let mut out: Vec<Vec<u64>> = vec![Vec::new(); comm.size()];
            let mut more = false;
            for t in states.by_ref() {
                let g = w0 + t;
                for &j in &neighbours {
                    if slabs.window(j).contains(&g) {
                        out[j].push(g as u64);
                    }
                }
                if out.iter().any(|l| l.len() >= most) {
                    more = true;
                    break;
                }
            }
            sent += 8 * out.iter().map(|l| l.len() as u64).sum::<u64>();
            exchanges += 1;
            let mut got = comm.exchange(out);
            got.par_iter_mut().for_each(|t| {
                *t = local(*t as usize) as u64;
                kill(*t as usize);
            });
            parts.extend(visit(&got, &listed, &spill));
            if comm.sum(&[more as u64])[0] == 0 {
                break;
            }
        }
        let mut list = Vec::with_capacity(parts.iter().map(Vec::len).sum());
        for part in parts {
            list.extend_from_slice(&part);
        }
        count = listed.load(Ordering::Relaxed) as u64;
        meter.add(count);
        level = Level {
            list,
            bits: spill.into_inner(),
        };
    }
    SlabSolved {
        masks,
        alive: alive.into_iter().map(AtomicU64::into_inner).collect(),
        transitions,
        rounds,
        exchanges,
        sent,
    }
}

/// What [`audit`] found wrong first: the point, the mode (none: the point itself), what.
pub type AuditFailure = (usize, Option<usize>, String);

/// `synthesis::audit`'s check of a safety controller under Thm 4.1 on this rank's points of the
/// blocks `sample` selects (the same blocks as the single-process check, so the counts summed
/// over the ranks are its counts): every winning point safe, every allowed mode with a
/// successor and keeping its promise, by the successor lists. Returns (states, actions) or the
/// first failure: (point, mode, what).
#[allow(clippy::too_many_arguments)]
pub fn audit(
    imp: &Implicit,
    safe_boxes: &[crate::lattice::IndexBox],
    avoid: &[crate::lattice::IndexBox],
    slabs: &Slabs,
    rank: usize,
    solved: &SlabSolved,
    semantics: Semantics,
    sample: crate::synthesis::audit::Sample,
) -> Result<(u64, u64), AuditFailure> {
    use crate::synthesis::audit::BLOCK;
    let own = slabs.own(rank);
    let win = slabs.window(rank);
    let w0 = win.start;
    let safe = points_in_range(&imp.shape, &imp.lo, safe_boxes, avoid, own.clone());
    let m = imp.modes();
    let blocks: Vec<usize> = (own.start / BLOCK..own.end.div_ceil(BLOCK))
        .filter(|&b| b == 0 || sample.includes(b))
        .collect();
    let results: Vec<Result<(u64, u64), AuditFailure>> = blocks
        .par_iter()
        .map_init(
            || (Scratch::default(), Vec::<u64>::new()),
            |(s, list), &b| {
                let (mut states, mut actions) = (0u64, 0u64);
                for q in (b * BLOCK).max(own.start)..((b + 1) * BLOCK).min(own.end) {
                    states += 1;
                    let g = solved.masks.get(q - own.start);
                    if g == 0 {
                        continue;
                    }
                    if !safe.get(q - own.start) {
                        return Err((q, None, "a winning state outside safe ∖ avoid".into()));
                    }
                    for p in 0..m {
                        if g >> p & 1 == 0 {
                            continue;
                        }
                        actions += 1;
                        list.clear();
                        imp.post(q as u64, p, s, list);
                        let winning = |t: &u64| {
                            win.contains(&(*t as usize)) && solved.winning(*t as usize - w0)
                        };
                        let ok = !list.is_empty()
                            && match semantics {
                                Semantics::Adversarial => list.iter().all(winning),
                                Semantics::Choice => list.iter().any(winning),
                            };
                        if !ok {
                            return Err((
                                q,
                                Some(p),
                                match (list.is_empty(), semantics) {
                                    (true, _) => "allowed but has no successor".into(),
                                    (_, Semantics::Adversarial) => {
                                        "allowed, but one of its successors is not winning".into()
                                    }
                                    (_, Semantics::Choice) => {
                                        "allowed, but none of its successors is winning".into()
                                    }
                                },
                            ));
                        }
                    }
                }
                Ok((states, actions))
            },
        )
        .collect();
    let (mut states, mut actions) = (0, 0);
    for r in results {
        let (s, a) = r?;
        states += s;
        actions += a;
    }
    Ok((states, actions))
}
