//! The target games of Thm 4.1 — reach-avoid, reach-and-stay, recurrence — on one rank's slab
//! of the implicit abstraction, and the consistency check of the slab's controller.
//! (Reach-and-stay: the target's safety game by [`super::safety`], then the search below from
//! its winning set; recurrence: rounds of the search from the safety game's winning set.)
//!
//! The single-process game is `synthesis::target_game`'s attractor on the implicit transitions:
//! a breadth-first backward search from the target (safe ∖ avoid ∩ reach, 0 steps), a counter per
//! (point, mode) of the successors not yet winning (`adversarial`, saturated at 255: such a mode
//! is never taken) or 1 until one is (`choice`); a point whose counter reaches 0 while the search
//! processes level k gets k + 1 steps if it had none, and mode p is allowed at it when its steps
//! are k + 1 then. Here each rank holds the counters, steps and masks of its own points only:
//!
//! - the level-k states (the *frontier*, own points) are processed here, in slices of at most
//!   [`super::safety::batch`] states, and each is sent to the other ranks that may own one of its
//!   predecessors (whose slab meets the range of points the predecessor enumeration considered,
//!   and whose window holds it: for heater3, whose halo is the whole lattice, the states near a
//!   slab's ends, not every state), which process its predecessors among their own points at
//!   once;
//! - one `allreduce` per level says how many states it holds on all ranks; the search ends at
//!   the first empty level, whose number all ranks know (the largest steps is one less).
//!
//! Why the result is the single-process one: a counter of (q, p) is decreased once per successor
//! of (q, p) that enters the attractor, by q's rank (q is in the range the enumeration of t's
//! predecessors spans, and within the halo of t, so q's rank receives t), during the level of
//! that successor; so a counter
//! reaches 0 during the same level as in the single-process search, whatever the order within a
//! level, and the steps and modes set at level k depend only on which counters reach 0 during
//! it (docs/theory.md, "Distributed synthesis").

use super::safety::{Limits, Masks, outside};
use super::{Comm, Slabs};
use crate::abstraction::implicit::{Implicit, Scratch};
use crate::closed_loop::controller::UNREACHABLE;
use crate::synthesis::implicit::points_in_range;
use crate::vocab::Semantics;
use rayon::prelude::*;
use std::sync::atomic::{AtomicU8, AtomicU32, AtomicU64, Ordering};

/// Points per parallel work item of the sweep.
const CHUNK: usize = 16384;
/// States of a level per parallel work item.
const LEVEL_BLOCK: usize = 256;
/// Blocks of the consistency check per round of queries (2¹⁴ points): the steps asked of other
/// ranks in one round are at most this many points' allowed modes' successors, 8 bytes each
/// (`certify::rank_reach_memory_estimate` counts them).
pub const AUDIT_ROUND: usize = 4;

/// What one rank computed.
pub struct SlabReached {
    /// The masks of the rank's own points: every mode on the target, the modes that decrease
    /// the steps elsewhere in the attractor, none outside.
    pub masks: Masks,
    /// Steps to the target per own point, [`UNREACHABLE`] outside the attractor.
    pub steps: Vec<u32>,
    /// The largest finite steps over all ranks (none: no state reaches the target).
    pub most_steps: Option<u32>,
    /// Transitions leaving this rank's safe points.
    pub transitions: u64,
    /// Levels of the search (the same on every rank).
    pub rounds: u64,
    /// Exchanges over all levels (the same on every rank).
    pub exchanges: u64,
    /// Bytes this rank sent to the others over all levels.
    pub sent: u64,
}

/// The target game `problem` of Thm 4.1 (reach-avoid, reach-and-stay or recurrence; m ≤ 8
/// modes, at most 2³² − 1 points) on `comm`'s slab of `slabs`, with the limits in use: every
/// rank calls it.
#[allow(clippy::too_many_arguments)]
pub fn target_game(
    problem: crate::vocab::Problem,
    imp: &Implicit,
    safe_boxes: &[crate::lattice::IndexBox],
    avoid: &[crate::lattice::IndexBox],
    reach: &[crate::lattice::IndexBox],
    slabs: &Slabs,
    comm: &dyn Comm,
    semantics: Semantics,
    meter: &crate::progress::Meter,
) -> SlabReached {
    use crate::vocab::Problem;
    let game = match problem {
        Problem::ReachAvoid => reach_avoid_with,
        Problem::ReachStay => reach_stay_with,
        Problem::Recurrence => recurrence_with,
        Problem::Safety => panic!("distributed::reach::target_game: the safety game has no target"),
    };
    let limits = Limits::of(slabs.own(comm.rank()).len());
    game(
        imp, safe_boxes, avoid, reach, slabs, comm, semantics, meter, limits,
    )
}

/// The reach-avoid game of Thm 4.1 with the given limits (only the batch is used: a level is a
/// list of own points, at most all of them, 4 bytes each).
#[allow(clippy::too_many_arguments)]
pub fn reach_avoid_with(
    imp: &Implicit,
    safe_boxes: &[crate::lattice::IndexBox],
    avoid: &[crate::lattice::IndexBox],
    reach: &[crate::lattice::IndexBox],
    slabs: &Slabs,
    comm: &dyn Comm,
    semantics: Semantics,
    meter: &crate::progress::Meter,
    limits: Limits,
) -> SlabReached {
    search(
        imp,
        safe_boxes,
        avoid,
        Goal::Target(reach),
        slabs,
        comm,
        semantics,
        meter,
        limits,
    )
}

/// The reach-and-stay game of Thm 4.1 on `comm`'s slab (as `synthesis::target_game`), with the
/// given limits (of both games): the safety game of the target (safe ∖ avoid ∩ reach, by
/// [`super::safety`] on ranks), then the search from its winning set, whose points keep the
/// safety controller's modes (0 steps: the target's invariant part).
#[allow(clippy::too_many_arguments)]
pub fn reach_stay_with(
    imp: &Implicit,
    safe_boxes: &[crate::lattice::IndexBox],
    avoid: &[crate::lattice::IndexBox],
    reach: &[crate::lattice::IndexBox],
    slabs: &Slabs,
    comm: &dyn Comm,
    semantics: Semantics,
    meter: &crate::progress::Meter,
    limits: Limits,
) -> SlabReached {
    // safe ∩ reach as boxes: the pairwise intersections (the points in a safe and a reach box).
    let target: Vec<crate::lattice::IndexBox> = safe_boxes
        .iter()
        .flat_map(|s| reach.iter().map(move |t| s.intersect(t)))
        .filter(|b| !b.is_empty())
        .collect();
    let invariant =
        super::safety::safety_with(imp, &target, avoid, slabs, comm, semantics, meter, limits);
    let super::safety::SlabSolved {
        masks,
        alive,
        rounds,
        exchanges,
        sent,
        ..
    } = invariant;
    // The window's alive bits go before the search allocates: it holds own points only.
    drop(alive);
    let mut reached = search(
        imp,
        safe_boxes,
        avoid,
        Goal::Invariant(masks),
        slabs,
        comm,
        semantics,
        meter,
        limits,
    );
    reached.rounds += rounds;
    reached.exchanges += exchanges;
    reached.sent += sent;
    reached
}

/// The recurrence game of Thm 4.1 on `comm`'s slab (as `synthesis::recurrence`), with the given
/// limits (of both games): Z starts at the safety game's winning set W of safe ∖ avoid (by
/// [`super::safety`] on ranks), and each round searches the attractor of the goal Z ∩ target ∩ {points with a mode into Z}; Z becomes
/// the attractor, until a round changes nothing (should a round grow Z, which W rules out but
/// for saturated counters, Z starts again from safe ∖ avoid). At the end the goal's points allow
/// the modes into Z.
#[allow(clippy::too_many_arguments)]
pub fn recurrence_with(
    imp: &Implicit,
    safe_boxes: &[crate::lattice::IndexBox],
    avoid: &[crate::lattice::IndexBox],
    reach: &[crate::lattice::IndexBox],
    slabs: &Slabs,
    comm: &dyn Comm,
    semantics: Semantics,
    meter: &crate::progress::Meter,
    limits: Limits,
) -> SlabReached {
    let m = imp.modes();
    let r = comm.rank();
    let own = slabs.own(r);
    let win = slabs.window(r);
    let (w0, o) = (win.start, own.start);
    let choice = semantics == Semantics::Choice;
    let invariant = super::safety::safety_with(
        imp, safe_boxes, avoid, slabs, comm, semantics, meter, limits,
    );
    let super::safety::SlabSolved {
        masks,
        alive,
        mut rounds,
        mut exchanges,
        mut sent,
        ..
    } = invariant;
    drop(masks);
    // Z over the window, a bit per point: W (the safety game's alive bits: its winning set, the
    // halo's included, every loss having reached every window that holds it).
    let mut z: Vec<AtomicU64> = alive.into_iter().map(AtomicU64::new).collect();
    let target = points_in_range(&imp.shape, &imp.lo, reach, &[], own.clone());
    let neighbours = slabs.neighbours(r);
    let most = limits.batch.max(1);
    let mut from_w = true;
    let in_z = |z: &[AtomicU64], t: usize| {
        if !win.contains(&t) {
            outside(t as u64, &win);
        }
        let i = t - w0;
        z[i >> 6].load(Ordering::Relaxed) >> (i & 63) & 1 == 1
    };
    // Whether mode p at point q leads into Z: all its successors (and it has one), or one.
    let into = |z: &[AtomicU64], q: usize, p: usize, s: &mut Scratch, row: &mut Vec<u64>| {
        row.clear();
        imp.post(q as u64, p, s, row);
        if choice {
            row.iter().any(|&t| in_z(z, t as usize))
        } else {
            !row.is_empty() && row.iter().all(|&t| in_z(z, t as usize))
        }
    };
    loop {
        // The goal: own points in Z and the target with a mode into Z.
        let goal: Vec<u64> = (0..own.len().div_ceil(64))
            .into_par_iter()
            .map_init(
                || (Scratch::default(), Vec::new()),
                |(s, row), w| {
                    let mut word = 0u64;
                    for i in w * 64..((w + 1) * 64).min(own.len()) {
                        let q = o + i;
                        if target.get(i) && in_z(&z, q) && (0..m).any(|p| into(&z, q, p, s, row)) {
                            word |= 1 << (i & 63);
                        }
                    }
                    word
                },
            )
            .collect();
        let mut reached = search(
            imp,
            safe_boxes,
            avoid,
            Goal::Points(goal),
            slabs,
            comm,
            semantics,
            meter,
            limits,
        );
        rounds += reached.rounds;
        exchanges += reached.exchanges;
        sent += reached.sent;
        let grew = (0..own.len())
            .into_par_iter()
            .any(|i| !in_z(&z, o + i) && reached.steps[i] != UNREACHABLE);
        if comm.sum(&[grew as u64])[0] > 0 {
            assert!(
                from_w,
                "distributed::recurrence: the iteration from safe grew Z"
            );
            from_w = false;
            z = points_in_range(&imp.shape, &imp.lo, safe_boxes, avoid, win.clone())
                .into_words()
                .into_iter()
                .map(AtomicU64::new)
                .collect();
            continue;
        }
        // Z becomes the attractor: its own points that left it are cleared here and sent to the
        // ranks whose windows hold them.
        let left: Vec<u64> = (0..own.len())
            .into_par_iter()
            .filter(|&i| in_z(&z, o + i) && reached.steps[i] == UNREACHABLE)
            .map(|i| (o + i) as u64)
            .collect();
        let clear = |z: &[AtomicU64], t: usize| {
            let i = t - w0;
            z[i >> 6].fetch_and(!(1 << (i & 63)), Ordering::Relaxed);
        };
        left.par_iter().for_each(|&t| clear(&z, t as usize));
        if comm.sum(&[left.len() as u64])[0] == 0 {
            // The fixed point: the goal's points allow the modes into Z.
            (0..own.len()).into_par_iter().for_each_init(
                || (Scratch::default(), Vec::new()),
                |(s, row), i| {
                    if reached.steps[i] == 0 {
                        for p in 0..m {
                            if into(&z, o + i, p, s, row) {
                                reached.masks.allow(i, 1 << p);
                            }
                        }
                    }
                },
            );
            reached.rounds = rounds;
            reached.exchanges = exchanges;
            reached.sent = sent;
            return reached;
        }
        let mut states = left.iter().copied();
        loop {
            let mut out: Vec<Vec<u64>> = vec![Vec::new(); comm.size()];
            let mut more = false;
            for g in states.by_ref() {
                for &j in &neighbours {
                    if slabs.window(j).contains(&(g as usize)) {
                        out[j].push(g);
                    }
                }
                if out.iter().any(|l| l.len() >= most) {
                    more = true;
                    break;
                }
            }
            sent += 8 * out.iter().map(|l| l.len() as u64).sum::<u64>();
            exchanges += 1;
            let got = comm.exchange(out);
            got.par_iter().for_each(|&t| {
                if !win.contains(&(t as usize)) {
                    outside(t, &win);
                }
                clear(&z, t as usize)
            });
            if comm.sum(&[more as u64])[0] == 0 {
                break;
            }
        }
    }
}

/// What the search starts from (0 steps).
enum Goal<'a> {
    /// Reach-avoid: the target's points in safe ∖ avoid, every mode allowed there.
    Target(&'a [crate::lattice::IndexBox]),
    /// Reach-and-stay: the winning points of the target's safety controller (these masks of the
    /// own points), which keep its modes.
    Invariant(Masks),
    /// Recurrence: these own points (a bit each), their modes left to the caller.
    Points(Vec<u64>),
}

/// The attractor of `goal` within safe ∖ avoid on ranks (the module's doc).
#[allow(clippy::too_many_arguments)]
fn search(
    imp: &Implicit,
    safe_boxes: &[crate::lattice::IndexBox],
    avoid: &[crate::lattice::IndexBox],
    goal: Goal,
    slabs: &Slabs,
    comm: &dyn Comm,
    semantics: Semantics,
    meter: &crate::progress::Meter,
    limits: Limits,
) -> SlabReached {
    let m = imp.modes();
    assert!((1..=8).contains(&m), "distributed::reach: 1 to 8 modes");
    assert!(
        imp.points() <= u32::MAX as usize,
        "distributed::reach: at most 2³² − 1 points"
    );
    assert_eq!(
        slabs.ranks(),
        comm.size(),
        "distributed::reach: one slab per rank"
    );
    let choice = semantics == Semantics::Choice;
    let r = comm.rank();
    let own = slabs.own(r);
    let win = slabs.window(r);
    let o = own.start;
    let safe = points_in_range(&imp.shape, &imp.lo, safe_boxes, avoid, own.clone());
    let (target, points, masks) = match goal {
        Goal::Target(reach) => (
            Some(points_in_range(
                &imp.shape,
                &imp.lo,
                reach,
                &[],
                own.clone(),
            )),
            None,
            Masks::empty(own.len(), m),
        ),
        Goal::Invariant(masks) => (None, None, masks),
        Goal::Points(bits) => (None, Some(bits), Masks::empty(own.len(), m)),
    };
    // Per (own point, mode): successors not yet winning, saturated (adversarial), or 1 until one
    // is (choice); 0 means "never again" (no successor, a saturated row, or a point outside
    // safe ∖ avoid, which never wins).
    let remaining: Vec<AtomicU8> = crate::memory::zeroed::<u8>(own.len() * m)
        .into_iter()
        .map(AtomicU8::new)
        .collect();
    let steps: Vec<AtomicU32> = crate::memory::filled(own.len(), UNREACHABLE)
        .into_iter()
        .map(AtomicU32::new)
        .collect();
    let all = ((1u16 << m) - 1) as u8;
    meter.start("sweep: points", own.len() as u64);
    let swept: Vec<(Vec<u32>, u64)> = (0..own.len().div_ceil(CHUNK))
        .into_par_iter()
        .map_init(
            || (Scratch::default(), Vec::<u64>::new()),
            |(s, row), c| {
                let (mut goal, mut transitions) = (Vec::new(), 0u64);
                let (from, to) = (c * CHUNK, ((c + 1) * CHUNK).min(own.len()));
                for i in from..to {
                    if !safe.get(i) {
                        continue;
                    }
                    for p in 0..m {
                        row.clear();
                        imp.post((o + i) as u64, p, s, row);
                        transitions += row.len() as u64;
                        // Rows are increasing: their ends bound them.
                        for &t in row.first().iter().chain(row.last().iter()) {
                            if !win.contains(&(*t as usize)) {
                                outside(*t, &win);
                            }
                        }
                        let count = match (choice, row.len()) {
                            (true, n) => (n > 0) as u8,
                            (false, n) if n >= 255 => 0,
                            (false, n) => n as u8,
                        };
                        remaining[i * m + p].store(count, Ordering::Relaxed);
                    }
                    let at_goal = match (&target, &points) {
                        (Some(target), _) => target.get(i),
                        (_, Some(bits)) => bits[i >> 6] >> (i & 63) & 1 == 1,
                        _ => masks.get(i) != 0,
                    };
                    if at_goal {
                        steps[i].store(0, Ordering::Relaxed);
                        if target.is_some() {
                            masks.allow(i, all);
                        }
                        goal.push(i as u32);
                    }
                }
                meter.add((to - from) as u64);
                (goal, transitions)
            },
        )
        .collect();
    let transitions = swept.iter().map(|(_, t)| t).sum();
    // A level: own indices in parts (never concatenated: the parts of two levels together hold
    // each own point at most once).
    let mut frontier: Vec<Vec<u32>> = swept.into_iter().map(|(g, _)| g).collect();
    // Processes the predecessors of t (a point of the window, in level k) among the own points;
    // those that reach the attractor join `out` (own indices). Returns the smallest and largest
    // point the enumeration considered (every predecessor is between them, on any rank).
    let visit = |t: usize,
                 k: u32,
                 s: &mut Scratch,
                 pre: &mut Vec<u64>,
                 out: &mut Vec<u32>|
     -> (usize, usize) {
        if !win.contains(&t) {
            outside(t as u64, &win);
        }
        let (first, last) = (std::cell::Cell::new(usize::MAX), std::cell::Cell::new(0));
        for p in 0..m {
            pre.clear();
            let live = |q: usize| {
                first.set(first.get().min(q));
                last.set(last.get().max(q));
                own.contains(&q) && remaining[(q - o) * m + p].load(Ordering::Relaxed) != 0
            };
            imp.pre_where(t as u64, p, s, live, pre);
            for &q in pre.iter() {
                let i = q as usize - o;
                let before =
                    remaining[i * m + p]
                        .fetch_update(Ordering::Relaxed, Ordering::Relaxed, |c| c.checked_sub(1));
                if before != Ok(1) {
                    continue;
                }
                if steps[i]
                    .compare_exchange(UNREACHABLE, k + 1, Ordering::Relaxed, Ordering::Relaxed)
                    .is_ok()
                {
                    out.push(i as u32);
                }
                if steps[i].load(Ordering::Relaxed) == k + 1 {
                    masks.allow(i, 1 << p);
                }
            }
        }
        (first.get(), last.get())
    };
    // The states `base + x` of a list, in parallel: the states reached, and per state of the
    // list the range of points its predecessors may be in.
    let visit_all = |states: &[u32], base: usize, k: u32| -> (Vec<Vec<u32>>, Vec<(usize, usize)>) {
        type Done = (Vec<u32>, Vec<(usize, usize)>);
        let done: Vec<Done> = states
            .par_chunks(LEVEL_BLOCK)
            .map_init(
                || (Scratch::default(), Vec::new()),
                |(s, pre), ts| {
                    let mut out = Vec::new();
                    let spans = ts
                        .iter()
                        .map(|&t| visit(base + t as usize, k, s, pre, &mut out))
                        .collect();
                    (out, spans)
                },
            )
            .collect();
        let mut spans = Vec::with_capacity(states.len());
        let mut reached = Vec::with_capacity(done.len());
        for (out, sp) in done {
            reached.push(out);
            spans.extend(sp);
        }
        (reached, spans)
    };
    meter.start("target game: states reached", 0);
    let most = limits.batch.max(1);
    let (mut rounds, mut exchanges, mut sent) = (0u64, 0u64, 0u64);
    let mut most_steps = None;
    let mut k = 0u32;
    let owner = |t: usize| slabs.bounds.partition_point(|&b| b <= t) - 1;
    loop {
        let count: usize = frontier.iter().map(Vec::len).sum();
        meter.add(count as u64);
        if comm.sum(&[count as u64])[0] == 0 {
            break;
        }
        most_steps = Some(k);
        rounds += 1;
        let mut parts: Vec<Vec<u32>> = Vec::new();
        // The level's own states in slices of at most a batch: each slice processed here, then
        // each of its states sent to the other ranks that may own a predecessor of it (those
        // whose slab meets the range the enumeration considered, and whose window holds it),
        // so at most a batch to each; what arrives is processed at once.
        let mut states = frontier.iter().flatten().copied();
        let mut slice = Vec::with_capacity(most.min(count));
        loop {
            slice.clear();
            slice.extend(states.by_ref().take(most));
            let (reached, spans) = visit_all(&slice, o, k);
            parts.extend(reached);
            let mut out: Vec<Vec<u64>> = vec![Vec::new(); comm.size()];
            for (&i, &(first, last)) in slice.iter().zip(&spans) {
                if first > last {
                    continue; // no predecessor
                }
                let g = o + i as usize;
                for j in owner(first)..=owner(last) {
                    if j != r && slabs.window(j).contains(&g) {
                        out[j].push(g as u64);
                    }
                }
            }
            sent += 8 * out.iter().map(|l| l.len() as u64).sum::<u64>();
            exchanges += 1;
            // Lattice points fit in 32 bits (asserted above).
            let got: Vec<u32> = comm.exchange(out).into_iter().map(|t| t as u32).collect();
            parts.extend(visit_all(&got, 0, k).0);
            let more = slice.len() == most;
            if comm.sum(&[more as u64])[0] == 0 {
                break;
            }
        }
        frontier = parts;
        k = k
            .checked_add(1)
            .expect("distributed::reach: more than 2³² levels");
    }
    SlabReached {
        masks,
        steps: steps.into_iter().map(AtomicU32::into_inner).collect(),
        most_steps,
        transitions,
        rounds,
        exchanges,
        sent,
    }
}

/// What [`audit`] found wrong first: the point, the mode (none: the point itself), what.
pub type AuditFailure = super::safety::AuditFailure;

/// `synthesis::audit`'s check of a target game's controller under Thm 4.1 on this rank's points
/// of the blocks `sample` selects (the same blocks as the single-process check, so the counts
/// summed over the ranks are its counts): every winning point safe with finite steps, 0 steps
/// exactly on the target (reach-avoid, recurrence) or only there (reach-and-stay), every losing
/// point without steps, and every allowed mode with a successor and all (`adversarial`) or one
/// (`choice`) of its successors closer to the goal — at the goal still at 0 steps
/// (reach-and-stay) or winning (recurrence); at reach-avoid's target every mode is allowed — by
/// the successor lists. The steps of
/// successors on other ranks are asked of their owners, in rounds of [`AUDIT_ROUND`] blocks
/// (three exchanges each, as many rounds on every rank: every rank calls this). Returns
/// (states, actions) or the first failure on this rank: (point, mode, what).
#[allow(clippy::too_many_arguments)]
pub fn audit(
    imp: &Implicit,
    safe_boxes: &[crate::lattice::IndexBox],
    avoid: &[crate::lattice::IndexBox],
    reach: &[crate::lattice::IndexBox],
    slabs: &Slabs,
    comm: &dyn Comm,
    solved: &SlabReached,
    problem: crate::vocab::Problem,
    semantics: Semantics,
    sample: crate::synthesis::audit::Sample,
) -> Result<(u64, u64), AuditFailure> {
    use crate::vocab::Problem;
    assert!(
        problem != Problem::Safety,
        "distributed::reach::audit: a target game"
    );
    let stay = problem == Problem::ReachStay;
    // A successor's steps keep the promise of an allowed mode at a point of `k` steps: closer to
    // the goal, or at the goal still in the invariant part (reach-and-stay) or winning
    // (recurrence).
    let good = |v: u64, k: u32| match (k, problem) {
        (1.., _) => v < k as u64,
        (0, Problem::ReachStay) => v == 0,
        _ => v != UNREACHABLE as u64,
    };
    use crate::synthesis::audit::BLOCK;
    let rank = comm.rank();
    let own = slabs.own(rank);
    let o = own.start;
    let safe = points_in_range(&imp.shape, &imp.lo, safe_boxes, avoid, own.clone());
    let target = points_in_range(&imp.shape, &imp.lo, reach, &[], own.clone());
    let m = imp.modes();
    let adversarial = semantics == Semantics::Adversarial;
    let blocks: Vec<usize> = (own.start / BLOCK..own.end.div_ceil(BLOCK))
        .filter(|&b| b == 0 || sample.includes(b))
        .collect();
    // An allowed mode whose promise depends on successors of other ranks: the point, the mode,
    // its steps, and its queries' range in the block's list.
    struct Pending {
        q: usize,
        p: usize,
        k: u32,
        queries: std::ops::Range<usize>,
    }
    type Block = (u64, u64, Option<AuditFailure>, Vec<Pending>, Vec<u64>);
    let promise = |empty: bool, k: u32| -> String {
        let what = match (k, problem) {
            (1.., _) => "closer to its goal",
            (0, Problem::ReachStay) => "in the target's invariant part",
            _ => "winning",
        };
        match (empty, semantics) {
            (true, _) => "allowed but has no successor".into(),
            (_, Semantics::Adversarial) => {
                format!("allowed, but one of its successors is not {what}")
            }
            (_, Semantics::Choice) => format!("allowed, but none of its successors is {what}"),
        }
    };
    // The blocks in rounds of `AUDIT_ROUND`, as many rounds on every rank (the most any rank
    // has), each ending with its queries answered.
    let rounds = {
        let mut mine = vec![0u64; comm.size()];
        mine[rank] = blocks.len().div_ceil(AUDIT_ROUND) as u64;
        comm.sum(&mine).into_iter().max().unwrap_or(0) as usize
    };
    let owner = |t: usize| slabs.bounds.partition_point(|&b| b <= t) - 1;
    let mut first: Option<AuditFailure> = None;
    let (mut states, mut actions) = (0, 0);
    for round in 0..rounds {
        let these = blocks
            .get(round * AUDIT_ROUND..((round + 1) * AUDIT_ROUND).min(blocks.len()))
            .unwrap_or(&[]);
        let checked: Vec<Block> = these
            .par_iter()
            .map_init(
                || (Scratch::default(), Vec::<u64>::new()),
                |(s, list), &b| {
                    let (mut states, mut actions) = (0u64, 0u64);
                    let (mut pending, mut queries) = (Vec::new(), Vec::new());
                    for q in (b * BLOCK).max(own.start)..((b + 1) * BLOCK).min(own.end) {
                        let i = q - o;
                        states += 1;
                        let g = solved.masks.get(i);
                        let k = solved.steps[i];
                        // (The counts of a block that failed are not used.)
                        let fail = |mode: Option<usize>, what: String| {
                            (0, 0, Some((q, mode, what)), Vec::new(), Vec::new())
                        };
                        if g == 0 {
                            if k != UNREACHABLE {
                                return fail(None, "a losing state has steps to its goal".into());
                            }
                            continue;
                        }
                        if !safe.get(i) {
                            return fail(None, "a winning state outside safe ∖ avoid".into());
                        }
                        if k == UNREACHABLE {
                            return fail(None, "a winning state without steps to its goal".into());
                        }
                        if !stay && (k == 0) != target.get(i) {
                            return fail(None, "0 steps, but not exactly on the target".into());
                        }
                        if stay && k == 0 && !target.get(i) {
                            return fail(None, "0 steps outside the target".into());
                        }
                        for p in 0..m {
                            if g >> p & 1 == 0 {
                                continue;
                            }
                            actions += 1;
                            if k == 0 && problem == Problem::ReachAvoid {
                                continue; // at the target every mode is allowed
                            }
                            list.clear();
                            imp.post(q as u64, p, s, list);
                            if list.is_empty() {
                                return fail(Some(p), promise(true, k));
                            }
                            let from = queries.len();
                            let (mut all, mut any) = (true, false);
                            for &t in list.iter() {
                                let t = t as usize;
                                if own.contains(&t) {
                                    let closer = good(solved.steps[t - o] as u64, k);
                                    all &= closer;
                                    any |= closer;
                                } else {
                                    queries.push(t as u64);
                                }
                            }
                            let decided = if adversarial { !all } else { any };
                            if decided || queries.len() == from {
                                if (adversarial && !all) || (!adversarial && !any) {
                                    return fail(Some(p), promise(false, k));
                                }
                                queries.truncate(from);
                                continue;
                            }
                            pending.push(Pending {
                                q,
                                p,
                                k,
                                queries: from..queries.len(),
                            });
                        }
                    }
                    (states, actions, None, pending, queries)
                },
            )
            .collect();
        // The first failure found locally, if any (blocks in order; within one, points in order).
        for (s, a, f, _, _) in &checked {
            states += s;
            actions += a;
            if first.is_none() {
                first = f.clone();
            }
        }
        // The steps of the other ranks' successors, from their owners: per owner the points asked
        // (sorted, each once), their number, the points, the answers in the order asked.
        let mut asked: Vec<Vec<u64>> = vec![Vec::new(); comm.size()];
        for (_, _, _, _, queries) in &checked {
            for &t in queries {
                asked[owner(t as usize)].push(t);
            }
        }
        for l in asked.iter_mut() {
            l.sort_unstable();
            l.dedup();
        }
        let counts = comm.exchange(asked.iter().map(|l| vec![l.len() as u64]).collect());
        let got = comm.exchange(asked.clone());
        let mut answers: Vec<Vec<u64>> = Vec::with_capacity(comm.size());
        let mut at = 0;
        for &n in &counts {
            let n = n as usize;
            answers.push(
                got[at..at + n]
                    .iter()
                    .map(|&t| {
                        assert!(
                            own.contains(&(t as usize)),
                            "distributed::reach::audit: asked for the steps of another rank's point"
                        );
                        solved.steps[t as usize - o] as u64
                    })
                    .collect(),
            );
            at += n;
        }
        drop(got);
        let answered = comm.exchange(answers);
        // The answers of each owner start at the sum of the counts asked of the ranks before it.
        let mut start = vec![0usize; comm.size() + 1];
        for j in 0..comm.size() {
            start[j + 1] = start[j] + asked[j].len();
        }
        let steps_of = |t: u64| -> u64 {
            let j = owner(t as usize);
            let i = asked[j]
                .binary_search(&t)
                .expect("distributed::reach::audit: a point asked");
            answered[start[j] + i]
        };
        for (_, _, f, pending, queries) in &checked {
            if f.is_some() {
                continue;
            }
            for pe in pending {
                let mut closer = queries[pe.queries.clone()]
                    .iter()
                    .map(|&t| good(steps_of(t), pe.k));
                // (The successors on this rank were decided above: all closer under adversarial, none
                // under choice.)
                let ok = if adversarial {
                    closer.all(|c| c)
                } else {
                    closer.any(|c| c)
                };
                if !ok {
                    let failure = (pe.q, Some(pe.p), promise(false, pe.k));
                    if first
                        .as_ref()
                        .is_none_or(|f| (f.0, f.1) > (pe.q, Some(pe.p)))
                    {
                        first = Some(failure);
                    }
                    break;
                }
            }
        }
    }
    match first {
        Some(f) => Err(f),
        None => Ok((states, actions)),
    }
}
