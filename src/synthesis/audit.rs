//! The consistency check `swc synth` runs on every controller before it writes one (issue 26):
//! the cheap half of `swc verify`, on the abstraction's own successor lists.
//!
//! The games compute their fixed points backwards, over predecessor lists (stored, or enumerated
//! by the implicit abstraction); this walks forwards, over the successor lists that define the
//! abstraction, and checks what the controller claims state by state:
//!
//! - every winning state is in safe ∖ avoid, with finite steps where the problem has steps, and
//!   every losing state has none; 0 steps exactly on the target (reach-avoid, recurrence), only
//!   there (reach-and-stay);
//! - every allowed mode has a successor, and keeps its promise: all successors (`adversarial`)
//!   or one (`choice`) winning, with fewer steps away from the goal, still in the goal at the
//!   goal of reach-and-stay; with a dwell time, no switch before it, and the successors taken
//!   in the product of Sec. 4.2 as [`crate::closed_loop::verify`] takes them.
//!
//! So a predecessor the enumeration missed (issue 26's stiff mode), or any other disagreement
//! between the backward games and the forward lists, stops `synth` before a controller that
//! would get stuck on the plant is written. It is not a proof against the dynamics (that is
//! `swc verify`, which recomputes the posts independently): it uses the very lists the
//! controller is meant for, so it finds exactly the controllers that are wrong for their own
//! abstraction. Parallel over blocks of lattice points; the failure reported is the first by
//! lattice point (then mode and counter), whatever the threads.

use crate::certify::Certified;
use crate::closed_loop::controller::{Controller, Problem, UNREACHABLE};
use crate::vocab::Semantics;
use rayon::prelude::*;

/// The first state whose claim does not hold for the abstraction it was solved on.
#[derive(Clone, Debug, PartialEq)]
pub struct Inconsistency {
    /// The symbolic state: lattice indices, current mode, counter (0 without a dwell time).
    pub indices: Vec<i64>,
    pub mode: usize,
    pub counter: usize,
    pub what: String,
}

/// Lattice points per parallel work item.
pub const BLOCK: usize = 1 << 12;

/// Which work items (blocks of [`BLOCK`] lattice points, with all their symbolic states) the
/// check covers.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Sample {
    /// Every block.
    All,
    /// One block in `k`, chosen by a fixed hash of the block's number (the same blocks on every
    /// run and for any thread count), at least one.
    OneIn(u32),
}

impl Sample {
    pub fn includes(self, block: usize) -> bool {
        match self {
            Sample::All => true,
            Sample::OneIn(k) => {
                // SplitMix64's finaliser: blocks spread over the lattice, not every k-th.
                let mut z = (block as u64).wrapping_add(0x9e37_79b9_7f4a_7c15);
                z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
                z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
                (z ^ (z >> 31)) % k.max(1) as u64 == 0
            }
        }
    }

    /// The fraction of blocks covered, for the report.
    pub fn fraction(self) -> f64 {
        match self {
            Sample::All => 1.0,
            Sample::OneIn(k) => 1.0 / k.max(1) as f64,
        }
    }
}

/// What was checked.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Audited {
    pub sample: Sample,
    /// Symbolic states looked at, and allowed (state, mode) pairs checked among them.
    pub states: u64,
    pub actions: u64,
}

/// Checks `ctl` against the successor lists `post(buf, q, p, out)` (appends the successors of
/// lattice point q under mode p, increasing) of the abstraction it was solved on, on the blocks
/// of lattice points `sample` selects (the first block always); `init` makes one thread's
/// buffer.
pub fn check<B: Send>(
    c: &Certified,
    ctl: &Controller,
    sample: Sample,
    init: impl Fn() -> B + Sync + Send,
    post: impl Fn(&mut B, u64, usize, &mut Vec<u64>) + Sync + Send,
) -> Result<Audited, Inconsistency> {
    let points = ctl.points();
    let m = ctl.modes();
    let dwell = ctl.dwell_steps.map(|d| d as usize);
    let safe = super::implicit::points_in(&ctl.shape, &ctl.lo, &c.safe, &c.avoid);
    let target = c
        .reach
        .as_ref()
        .map(|r| super::implicit::points_in(&ctl.shape, &ctl.lo, r, &[]));
    let steps = ctl.steps.as_deref();
    let layers = dwell.unwrap_or(1);
    let planes = if dwell.is_some() { m } else { 1 };
    // Work items are blocks of lattice points; within one, every symbolic state of those points
    // (all (p, i) planes with a dwell time). A post is computed once per (q, flowing mode) and
    // shared by the states and actions that need it: with a dwell time the flowing mode is the
    // state's own, so the N counters and m actions of (q, p) share one list.
    let outcomes: Vec<Result<(u64, u64), Inconsistency>> = (0..points.div_ceil(BLOCK))
        .into_par_iter()
        .filter(|&block| block == 0 || sample.includes(block))
        .map_init(
            || (init(), vec![Vec::<u64>::new(); m], vec![usize::MAX; m]),
            |(buf, lists, listed), block| {
                let (mut states, mut actions) = (0u64, 0u64);
                for q in block * BLOCK..points.min((block + 1) * BLOCK) {
                    for p in 0..planes {
                        for i in 0..layers {
                            let s = ctl.state_index(q, p, i);
                            states += 1;
                            let fail = |what: String| Inconsistency {
                                indices: ctl.indices(q),
                                mode: p,
                                counter: i,
                                what,
                            };
                            let my_steps = steps.map(|st| st[s]);
                            if !ctl.is_winning(s) {
                                if my_steps.is_some_and(|k| k != UNREACHABLE) {
                                    return Err(fail("a losing state has steps to its goal".into()));
                                }
                                continue;
                            }
                            if !safe.get(q) {
                                return Err(fail("a winning state outside safe ∖ avoid".into()));
                            }
                            if my_steps == Some(UNREACHABLE) {
                                return Err(fail(
                                    "a winning state without steps to its goal".into(),
                                ));
                            }
                            let at_goal = my_steps == Some(0);
                            let in_target = target.as_ref().is_some_and(|t| t.get(q));
                            match ctl.problem {
                                Problem::ReachAvoid | Problem::Recurrence
                                    if at_goal != in_target =>
                                {
                                    return Err(fail(
                                        "0 steps, but not exactly on the target".into(),
                                    ));
                                }
                                Problem::ReachStay if at_goal && !in_target => {
                                    return Err(fail("0 steps outside the target".into()));
                                }
                                _ => {}
                            }
                            for a in 0..m {
                                if !ctl.is_allowed(s, a) {
                                    continue;
                                }
                                // The mode that flows, and the successor's discrete part
                                // (Sec. 4.2).
                                let (flow, next_mode, next_i) = match dwell {
                                    None => (a, 0, 0),
                                    Some(d) => {
                                        if i < d - 1 && a != p {
                                            return Err(fail(
                                                "a switch before the dwell time".into(),
                                            ));
                                        }
                                        (p, a, if a == p { (i + 1).min(d - 1) } else { 0 })
                                    }
                                };
                                actions += 1;
                                if at_goal && ctl.problem == Problem::ReachAvoid {
                                    continue; // at the target every action is allowed
                                }
                                if listed[flow] != q {
                                    lists[flow].clear();
                                    post(buf, q as u64, flow, &mut lists[flow]);
                                    listed[flow] = q;
                                }
                                let list = &lists[flow];
                                let good = |t: u64| {
                                    let t = ctl.state_index(t as usize, next_mode, next_i);
                                    match (ctl.problem, steps, my_steps) {
                                        (_, Some(st), Some(k)) if k > 0 => st[t] < k,
                                        (Problem::ReachStay, Some(st), _) => st[t] == 0,
                                        _ => ctl.is_winning(t),
                                    }
                                };
                                let ok = !list.is_empty()
                                    && match ctl.semantics {
                                        Semantics::Adversarial => list.iter().all(|&t| good(t)),
                                        Semantics::Choice => list.iter().any(|&t| good(t)),
                                    };
                                if !ok {
                                    let name = &ctl.mode_names[a];
                                    let promise = match (ctl.problem, my_steps) {
                                        (_, Some(k)) if k > 0 => "closer to its goal",
                                        (Problem::ReachStay, _) => "in the target's invariant part",
                                        _ => "winning",
                                    };
                                    return Err(fail(match (list.is_empty(), ctl.semantics) {
                                        (true, _) => {
                                            format!("mode {name} is allowed but has no successor")
                                        }
                                        (_, Semantics::Adversarial) => format!(
                                            "mode {name} is allowed, but one of its successors is not {promise}"
                                        ),
                                        (_, Semantics::Choice) => format!(
                                            "mode {name} is allowed, but none of its successors is {promise}"
                                        ),
                                    }));
                                }
                            }
                        }
                    }
                }
                Ok((states, actions))
            },
        )
        .collect();
    let (mut states, mut actions) = (0, 0);
    for o in outcomes {
        let (s, a) = o?;
        states += s;
        actions += a;
    }
    Ok(Audited {
        sample,
        states,
        actions,
    })
}
