//! Stage 5, synthesis: `solve(&Certified, &Abstraction, Semantics) -> Controller`, fixed points on
//! the abstraction's graph. It sees the graph and the lattice sets, never the dynamics.
//!
//! Two arenas share one solver ([`arena`]): the lattice abstraction itself (Thm 4.1, states q,
//! actions = modes) and the dwell-time product of Sec. 4.2 (states (q, p, i)), which is never
//! stored: its successors and predecessors are derived from the base graph on the fly. Both
//! games are linear-time worklist algorithms over predecessor lists — every (action, successor)
//! pair is touched a bounded number of times, there are no repeated sweeps:
//!
//! - safety: the maximal controlled-invariant subset of safe ∖ avoid, most permissive (every
//!   allowed action kept);
//! - reach-avoid: the least fixed point W₀ = target ∩ safe ∖ avoid, W_{k+1} = W_k ∪ {s ∈ safe ∖ avoid :
//!   some action of s has its successors (all, or one under `choice`) in W_k}, with the
//!   steps-to-target of every winning state; only actions that decrease it are kept.
//!
//! Semantics (DESIGN.md): `adversarial` — every successor must be winning; `choice` — one must.

pub mod arena;
pub mod audit;
pub mod dwell;
pub mod implicit;
pub mod plain;

use crate::abstraction::{Abstraction, Csr};
use crate::certify::Certified;
use crate::closed_loop::controller::{Controller, ModeSets, Problem, UNREACHABLE};
use crate::lattice::IndexBox;
use crate::vocab::Semantics;
use arena::{Arena, DwellArena, PlainArena};
use rayon::prelude::*;

/// Per lattice point: in safe ∖ avoid (closed boxes, decided on indices).
pub fn safe_points(a: &Abstraction, safe: &[IndexBox], avoid: &[IndexBox]) -> Vec<bool> {
    points_in(a, safe, avoid)
}

/// Per lattice point: in the target ∩ safe ∖ avoid.
pub fn target_points(
    a: &Abstraction,
    reach: &[IndexBox],
    safe: &[IndexBox],
    avoid: &[IndexBox],
) -> Vec<bool> {
    let s = points_in(a, safe, avoid);
    let t = points_in(a, reach, &[]);
    s.iter().zip(&t).map(|(a, b)| *a && *b).collect()
}

/// Points in the union of `inside` minus the union of `outside`: for every line of points along
/// the first axis, each box covers one interval of it, filled at once.
fn points_in(a: &Abstraction, inside: &[IndexBox], outside: &[IndexBox]) -> Vec<bool> {
    let n = a.shape.len();
    let s0 = a.shape[0] as usize;
    let mut out = crate::memory::filled(a.points(), false);
    // Lattice indices of the current line (axis 0 ignored), advanced by an odometer.
    let mut k: Vec<i64> = a.lo.clone();
    for line in out.chunks_exact_mut(s0) {
        for (boxes, value) in [(inside, true), (outside, false)] {
            for b in boxes {
                if (1..n).all(|i| b.lo[i] <= k[i] && k[i] <= b.hi[i]) {
                    let from = (b.lo[0] - a.lo[0]).max(0);
                    let to = (b.hi[0] - a.lo[0]).min(s0 as i64 - 1);
                    if from <= to {
                        line[from as usize..=to as usize].fill(value);
                    }
                }
            }
        }
        for i in 1..n {
            if k[i] < a.lo[i] + a.shape[i] as i64 - 1 {
                k[i] += 1;
                break;
            }
            k[i] = a.lo[i];
        }
    }
    out
}

/// Solves the spec's game on its abstraction and packs the controller.
pub fn solve(c: &Certified, a: &Abstraction, semantics: Semantics, spec_hash: u64) -> Controller {
    let (allowed, steps) = solve_sets(
        a,
        &c.safe,
        &c.avoid,
        c.reach.as_deref(),
        c.system.problem,
        c.dwell_steps.map(|n| n as usize),
        semantics,
    );
    controller_of(c, semantics, spec_hash, allowed, steps)
}

/// Solves the game of a spec without a certificate on its abstraction on cells (adversarial:
/// the abstraction over-approximates) and packs the controller on the cells.
pub fn solve_cover(
    c: &crate::certify::cover::Covered,
    a: &Abstraction,
    spec_hash: u64,
) -> Controller {
    let semantics = Semantics::Adversarial;
    let (allowed, steps) = solve_sets(
        a,
        &c.safe,
        &c.avoid,
        c.reach.as_deref(),
        c.system.problem,
        c.dwell_steps.map(|n| n as usize),
        semantics,
    );
    cover_controller(c, allowed, steps, spec_hash)
}

/// [`solve_cover`] on the compact tables (`abstraction::cover::CoverTables`): the same games
/// through `arena::TransitionsArena` (and `arena::DwellArena` over it with a dwell time), the
/// same controller.
pub fn solve_cover_tables(
    c: &crate::certify::cover::Covered,
    t: &crate::abstraction::cover::CoverTables,
    spec_hash: u64,
    meter: &crate::progress::Meter,
) -> Controller {
    use crate::abstraction::Transitions;
    let semantics = Semantics::Adversarial;
    let shape = c.grid.counts.clone();
    let lo = vec![0i64; shape.len()];
    let points = t.points();
    let m = t.modes();
    let safe_bits = implicit::points_in(&shape, &lo, &c.safe, &c.avoid);
    let safe = safe_bits.flags(points);
    let dwell = c.dwell_steps.map(|n| n as usize);
    let problem = c.system.problem;
    // The states the games reach are not known before: counts, no bar.
    meter.start("game: states reached", 0);
    // The most permissive safety controller of `set`: its masks.
    let safety_of = |set: &[bool]| -> Vec<u8> {
        match dwell {
            None => {
                let arena = arena::TransitionsArena::metered(t, meter);
                arena.pack(&safety(&arena, set, semantics))
            }
            Some(n) => {
                let arena = DwellArena::over(t, n);
                arena.pack(&safety(&arena, set, semantics))
            }
        }
    };
    let (allowed, steps) = match &c.reach {
        None => (ModeSets::from_sets(safety_of(&safe), m), None),
        Some(reach) => {
            let target = safe_bits
                .and(&implicit::points_in(&shape, &lo, reach, &[]))
                .flags(points);
            let invariant = match problem {
                Problem::ReachStay => Some(safety_of(&target)),
                Problem::Recurrence => Some(safety_of(&safe)),
                _ => None,
            };
            let (masks, steps) = match dwell {
                None => target_game(
                    &arena::TransitionsArena::metered(t, meter),
                    &safe,
                    &target,
                    problem,
                    invariant.as_deref(),
                    semantics,
                ),
                Some(n) => target_game(
                    &DwellArena::over(t, n),
                    &safe,
                    &target,
                    problem,
                    invariant.as_deref(),
                    semantics,
                ),
            };
            (ModeSets::from_sets(masks, m), Some(steps))
        }
    };
    cover_controller(c, allowed, steps, spec_hash)
}

/// The controller on the cells of `c` with these sets (and steps).
fn cover_controller(
    c: &crate::certify::cover::Covered,
    allowed: ModeSets,
    steps: Option<Vec<u32>>,
    spec_hash: u64,
) -> Controller {
    let semantics = Semantics::Adversarial;
    let s = &c.system;
    Controller {
        spec_hash,
        system: s.name.clone(),
        state_names: s.states.iter().map(|v| v.name.clone()).collect(),
        mode_names: s.modes.iter().map(|m| m.name.clone()).collect(),
        spacing: 0.0,
        eta: 0.0,
        epsilon: 0.0,
        tau_s: c.tau_s,
        lo: vec![0; c.grid.dimension()],
        shape: c.grid.counts.clone(),
        dwell_steps: c.dwell_steps.map(|n| n as u32),
        semantics,
        problem: s.problem,
        allowed,
        steps,
        cells: Some(c.grid.clone()),
    }
}

/// The game on stored tables: the sets of `safe`, `avoid` and the target (index boxes on the
/// abstraction's points), the objective, the dwell time.
fn solve_sets(
    a: &Abstraction,
    safe_boxes: &[IndexBox],
    avoid_boxes: &[IndexBox],
    reach: Option<&[IndexBox]>,
    problem: Problem,
    dwell: Option<usize>,
    semantics: Semantics,
) -> (ModeSets, Option<Vec<u32>>) {
    let safe = safe_points(a, safe_boxes, avoid_boxes);
    let preds: Vec<Csr> = a
        .posts
        .par_iter()
        .map(|p| p.transpose_kept(a.points(), &safe))
        .collect();
    match reach {
        None => (safety_sets(a, &preds, &safe, dwell, semantics), None),
        Some(reach) => {
            let inside = points_in(a, reach, &[]);
            let target: Vec<bool> = safe.iter().zip(&inside).map(|(a, b)| *a && *b).collect();
            drop(inside);
            // Reach-and-stay: the most permissive safety controller of target ∩ safe ∖ avoid;
            // recurrence: that of safe ∖ avoid, which holds Z (the iteration starts there).
            let invariant = match problem {
                Problem::ReachStay => Some(safety_masks(a, &preds, &target, dwell, semantics)),
                Problem::Recurrence => Some(safety_masks(a, &preds, &safe, dwell, semantics)),
                _ => None,
            };
            let (masks, steps) = match dwell {
                None => target_game(
                    &PlainArena::new(a, &preds),
                    &safe,
                    &target,
                    problem,
                    invariant.as_deref(),
                    semantics,
                ),
                Some(n) => target_game(
                    &DwellArena::new(a, &preds, n),
                    &safe,
                    &target,
                    problem,
                    invariant.as_deref(),
                    semantics,
                ),
            };
            (ModeSets::from_sets(masks, a.modes()), Some(steps))
        }
    }
}

/// Whether [`solve_implicit`] solves this system's game, with at most 8 modes: the safety game
/// under Thm 4.1 or with a dwell time of fewer than 255 periods (the threshold solver); the
/// target games (reach-avoid, reach-and-stay, recurrence) with at most 2³² − 1 symbolic states
/// (their backward search numbers states in 32 bits), with a dwell time also under 255 periods
/// (the invariants of reach-and-stay and recurrence come from the threshold solver) and at most
/// 2³² (point, mode) rows (the threshold solver numbers its rows, and the points, in 32 bits).
/// (The implicit abstraction itself needs affine modes: `abstraction::implicit::Implicit::new`.)
pub fn implicit_game(c: &Certified) -> bool {
    let narrow = c.symbolic_states <= u32::MAX as u128;
    (1..=8).contains(&c.modes.len())
        && match c.dwell_steps {
            None => c.reach.is_none() || narrow,
            Some(n) => {
                (1..255).contains(&n)
                    && c.lattice_points * c.modes.len() as u128 <= 1 << 32
                    && (c.reach.is_none() || narrow)
            }
        }
}

/// [`solve`] on the implicit abstraction (for systems where [`implicit_game`] holds): the same
/// controller, in memory proportional to the lattice points. Also returns the transitions that
/// leave safe points.
pub fn solve_implicit(
    c: &Certified,
    imp: &crate::abstraction::implicit::Implicit,
    semantics: Semantics,
    spec_hash: u64,
    meter: &crate::progress::Meter,
) -> (Controller, u64) {
    assert!(
        implicit_game(c),
        "solve_implicit: m ≤ 8, N < 255; a target within 2³² − 1 states"
    );
    let safe = implicit::points_in(&imp.shape, &imp.lo, &c.safe, &c.avoid);
    if let Some(reach) = &c.reach {
        return target_implicit(c, imp, &safe, reach, semantics, spec_hash, meter);
    }
    let (masks, transitions) = match c.dwell_steps {
        None => {
            let solved = implicit::safety(imp, &safe, semantics, meter);
            (
                ModeSets::from_sets(solved.masks, imp.modes()),
                solved.transitions,
            )
        }
        Some(n) => dwell::safety(imp, &|q| safe.get(q), n as usize, semantics, meter),
    };
    (
        controller_of(c, semantics, spec_hash, masks, None),
        transitions,
    )
}

/// [`solve_implicit`] of a target game: [`target_game`] on the implicit transitions
/// (`arena::TransitionsArena` under Thm 4.1, `arena::DwellArena` over them with a dwell time),
/// the invariant of reach-and-stay and recurrence by the bit safety game or the threshold game,
/// so the controller is [`solve`]'s; per state a counter per action, the steps and a queue
/// entry, nothing per transition.
fn target_implicit(
    c: &Certified,
    imp: &crate::abstraction::implicit::Implicit,
    safe: &implicit::Bits,
    reach: &[IndexBox],
    semantics: Semantics,
    spec_hash: u64,
    meter: &crate::progress::Meter,
) -> (Controller, u64) {
    let points = imp.points();
    let target = safe.and(&implicit::points_in(&imp.shape, &imp.lo, reach, &[]));
    let problem = c.system.problem;
    // As in `solve`: reach-and-stay needs the safety controller of the target, recurrence the
    // one of safe ∖ avoid (where its iteration starts).
    let dwell = c.dwell_steps.map(|n| n as usize);
    let invariant_of = |set: &implicit::Bits| match dwell {
        None => implicit::safety(imp, set, semantics, meter).masks,
        Some(n) => dwell::safety(imp, &|q| set.get(q), n, semantics, meter)
            .0
            .unpacked(),
    };
    let invariant = match problem {
        Problem::ReachStay => Some(invariant_of(&target)),
        Problem::Recurrence => Some(invariant_of(safe)),
        _ => None,
    };
    let (safe, target) = (safe.flags(points), target.flags(points));
    // The number of states the searches will reach is not known before: counts, no bar.
    meter.start("target game: states reached", 0);
    let (masks, steps) = match dwell {
        None => target_game(
            &arena::TransitionsArena::metered(imp, meter),
            &safe,
            &target,
            problem,
            invariant.as_deref(),
            semantics,
        ),
        Some(n) => target_game(
            &DwellArena::metered(imp, n, meter),
            &safe,
            &target,
            problem,
            invariant.as_deref(),
            semantics,
        ),
    };
    let transitions = arena::TransitionsArena::new(imp).transitions_from(&safe);
    (
        controller_of(
            c,
            semantics,
            spec_hash,
            ModeSets::from_sets(masks, imp.modes()),
            Some(steps),
        ),
        transitions,
    )
}

/// The controller of `c` with these masks (and steps).
pub fn controller_of(
    c: &Certified,
    semantics: Semantics,
    spec_hash: u64,
    allowed: ModeSets,
    steps: Option<Vec<u32>>,
) -> Controller {
    let s = &c.system;
    Controller {
        spec_hash,
        system: s.name.clone(),
        state_names: s.states.iter().map(|v| v.name.clone()).collect(),
        mode_names: s.modes.iter().map(|m| m.name.clone()).collect(),
        spacing: c.lattice.spacing,
        eta: c.eta,
        epsilon: c.epsilon,
        tau_s: c.tau_s,
        lo: c.lattice.lo.clone(),
        shape: c.lattice.shape(),
        dwell_steps: c.dwell_steps.map(|n| n as u32),
        semantics,
        problem: s.problem,
        allowed,
        steps,
        cells: None,
    }
}

/// The allowed-mode sets of the safety controller, packed: [`safety_masks`], or the threshold
/// game's sets as it computes them (not unpacked and packed again).
fn safety_sets(
    a: &Abstraction,
    preds: &[Csr],
    safe: &[bool],
    dwell: Option<usize>,
    semantics: Semantics,
) -> ModeSets {
    match dwell {
        Some(n) if a.modes() <= 8 && n < 255 => {
            let stored = crate::abstraction::Stored {
                abstraction: a,
                preds,
            };
            dwell::safety(&stored, &|q| safe[q], n, semantics, &Default::default()).0
        }
        _ => ModeSets::from_sets(safety_masks(a, preds, safe, dwell, semantics), a.modes()),
    }
}

/// The allowed-mode masks of the most permissive controller that keeps the states whose point is
/// in `safe` there for ever (the safety game; for reach-and-stay also the target's invariant
/// part), by the fastest solver that applies.
fn safety_masks(
    a: &Abstraction,
    preds: &[Csr],
    safe: &[bool],
    dwell: Option<usize>,
    semantics: Semantics,
) -> Vec<u8> {
    match dwell {
        None if a.modes() <= 8 && semantics == Semantics::Adversarial => {
            plain::safety(a, preds, safe)
        }
        None => {
            let arena = PlainArena::new(a, preds);
            arena.pack(&safety(&arena, safe, semantics))
        }
        Some(n) if a.modes() <= 8 && n < 255 => {
            let stored = crate::abstraction::Stored {
                abstraction: a,
                preds,
            };
            dwell::safety(&stored, &|q| safe[q], n, semantics, &Default::default())
                .0
                .unpacked()
        }
        Some(n) => {
            let arena = DwellArena::new(a, preds, n);
            arena.pack(&safety(&arena, safe, semantics))
        }
    }
}

/// The safety game. Returns per state "winning" and per action slot a nonzero value iff the
/// action is allowed (adversarial: all successors winning; choice: the number of winning
/// successors).
///
/// A state is winning iff one of its slots is nonzero: slots only decrease, so a state leaves W
/// exactly once, when its last slot reaches zero, and is pushed on the worklist then. No
/// separate membership array is kept (it would cost a byte per symbolic state and a cache miss
/// per predecessor).
pub fn safety<A: Arena>(arena: &A, safe: &[bool], semantics: Semantics) -> Vec<u8> {
    let mut good = arena.initial_counts(safe, semantics);
    let mut work = arena.initially_losing(safe, &good);
    while let Some(t) = work.pop() {
        arena.predecessors(t as usize, |sl, o, slots| {
            if good[sl] == 0 {
                return;
            }
            good[sl] = match semantics {
                Semantics::Adversarial => 0,
                Semantics::Choice => good[sl] - 1,
            };
            if good[sl] == 0 && slots.into_iter().all(|x| good[x] == 0) {
                work.push(o as u32);
            }
        });
    }
    good
}

/// The reach-avoid game: allowed-mode masks and steps-to-target per state.
pub fn reach_avoid<A: Arena>(
    arena: &A,
    safe: &[bool],
    target: &[bool],
    semantics: Semantics,
) -> (Vec<u8>, Vec<u32>) {
    target_game(arena, safe, target, Problem::ReachAvoid, None, semantics)
}

/// The games with a target (`target`: per lattice point, in target ∩ safe ∖ avoid), all within
/// safe ∖ avoid (`safe`): allowed-mode masks and per state the steps to its goal.
///
/// - reach-avoid: the goal is the target; at the target every admissible action is allowed
///   (the objective is met there);
/// - reach-and-stay: the goal is I, the states from which the target is controlled invariant
///   (`invariant`: the masks of the most permissive safety controller of the target, nonzero
///   exactly on I), whose actions are kept on I;
/// - recurrence (Büchi): Z = νZ. safe ∩ μY. (CPre(Y) ∪ (target ∩ CPre(Z))), computed by the
///   classic iteration Z₀ = safe, Z_{j+1} = Attr(B_j), B_j = target ∩ Z_j ∩ CPre(Z_j), until it
///   is stable: at most |target| + 2 attractors (each round that changes Z removes a target state
///   from B; one more confirms), each linear, so O(|target|·(slots + edges)) in
///   the worst case (docs/theory.md, "Reach-and-stay and recurrence", says what it takes here).
///   The goal is B (the target states of Z, which all have an action into Z); there the actions
///   into Z are kept, elsewhere those that decrease the steps to the next visit.
///
/// Outside the goal, the actions kept are those that decrease the steps (all successors under
/// `adversarial`, one under `choice`).
pub fn target_game<A: Arena>(
    arena: &A,
    safe: &[bool],
    target: &[bool],
    problem: Problem,
    invariant: Option<&[u8]>,
    semantics: Semantics,
) -> (Vec<u8>, Vec<u32>) {
    let bytes = arena.modes().div_ceil(8);
    let set = |masks: &mut [u8], s: usize, p: usize| masks[s * bytes + p / 8] |= 1 << (p % 8);
    match problem {
        Problem::Safety => unreachable!("the safety game has no target"),
        Problem::ReachAvoid => {
            let mut a = attractor(arena, safe, semantics, |s| target[arena.point(s)]);
            for &s in &a.goal {
                for sl in arena.slots(s as usize) {
                    set(&mut a.masks, s as usize, arena.action(sl));
                }
            }
            (a.masks, a.steps)
        }
        Problem::ReachStay => {
            let inv = invariant.expect("reach-and-stay needs the target's safety controller");
            let goal = |s: usize| inv[s * bytes..(s + 1) * bytes].iter().any(|&b| b != 0);
            let mut a = attractor(arena, safe, semantics, goal);
            for &s in &a.goal {
                let s = s as usize;
                a.masks[s * bytes..(s + 1) * bytes]
                    .copy_from_slice(&inv[s * bytes..(s + 1) * bytes]);
            }
            (a.masks, a.steps)
        }
        Problem::Recurrence => {
            let (mut a, _) = recurrence(arena, safe, target, invariant, semantics);
            // At a visit: the actions into Z (the winning states).
            for &s in &a.goal {
                for sl in arena.slots(s as usize) {
                    if into(arena, sl, semantics, |t| a.steps[t] != UNREACHABLE) {
                        set(&mut a.masks, s as usize, arena.action(sl));
                    }
                }
            }
            (a.masks, a.steps)
        }
    }
}

/// The recurrence game's attractor of its last round (steps to the next visit, `UNREACHABLE`
/// outside Z) and the number of rounds. `safety`: the masks of the safety controller of
/// safe ∖ avoid, if known, whose winning set W holds Z; the iteration then starts at W instead
/// of safe. (It reaches the same fixed point: the operator F(Z) = Attr(target ∩ Z ∩ CPre(Z))
/// is monotone, F(W) ⊆ W — a state that can force a visit with a way back into W can stay
/// safe for ever — and Z = F(Z) ⊆ W, so F^j(W) decreases to a fixed point that contains Z and
/// hence is Z, the greatest one. It takes far fewer rounds: with the band of
/// `specs/boost_regulate.sw` as a `recur` target, 42 from safe and 1 from W.)
///
/// That argument needs W to be the exact safety winning set. The safety game's counters
/// saturate at 255 successors (`arena`: an action may then die early, a smaller W), while the
/// attractor's `choice` counters do not, so with rows of 256 successors or more Z could leave
/// W. Should a round ever grow Z, the iteration starts again from safe, where the decreasing
/// chain needs nothing of W (a test builds that case).
pub fn recurrence<A: Arena>(
    arena: &A,
    safe: &[bool],
    target: &[bool],
    safety: Option<&[u8]>,
    semantics: Semantics,
) -> (Attracted, usize) {
    let states = arena.states();
    let bytes = arena.modes().div_ceil(8);
    let mut z: Vec<bool> = match safety {
        Some(w) => w
            .chunks_exact(bytes)
            .map(|m| m.iter().any(|&b| b != 0))
            .collect(),
        None => (0..states).map(|s| safe[arena.point(s)]).collect(),
    };
    let mut rounds = 0;
    let mut from_w = safety.is_some();
    loop {
        rounds += 1;
        let a = attractor(arena, safe, semantics, |s| {
            z[s] && target[arena.point(s)]
                && arena
                    .slots(s)
                    .any(|sl| into(arena, sl, semantics, |t| z[t]))
        });
        // Z only shrinks (the next B is a subset of this one, so is its attractor), unless the
        // start W was too small (see above): then start again from safe.
        let grew = z
            .iter()
            .zip(&a.steps)
            .any(|(&zs, &k)| !zs && k != UNREACHABLE);
        if grew {
            assert!(from_w, "the recurrence iteration from safe grew Z");
            from_w = false;
            z = (0..states).map(|s| safe[arena.point(s)]).collect();
            continue;
        }
        let mut changed = false;
        for (zs, &k) in z.iter_mut().zip(&a.steps) {
            let w = k != UNREACHABLE;
            changed |= *zs != w;
            *zs = w;
        }
        if !changed {
            return (a, rounds);
        }
    }
}

/// Whether action `slot` leads into the set `inside`: all its successors (and it has one) under
/// `adversarial`, one of them under `choice`.
fn into<A: Arena>(
    arena: &A,
    slot: usize,
    semantics: Semantics,
    inside: impl Fn(usize) -> bool,
) -> bool {
    let (mut count, mut all, mut any) = (0usize, true, false);
    arena.successors(slot, |t| {
        count += 1;
        let i = inside(t);
        all &= i;
        any |= i;
    });
    match semantics {
        Semantics::Adversarial => count > 0 && all,
        Semantics::Choice => any,
    }
}

/// What [`attractor`] computes.
pub struct Attracted {
    /// Per state the steps to the goal (0 on it), [`UNREACHABLE`] outside the attractor.
    pub steps: Vec<u32>,
    /// Per state, outside the goal, the actions that decrease the steps (all successors, or
    /// one under `choice`); nothing on the goal (the caller's to fill).
    pub masks: Vec<u8>,
    /// The goal states, in index order.
    pub goal: Vec<u32>,
}

/// The least fixed point W₀ = goal, W_{k+1} = W_k ∪ {s : point safe, some action of s has its
/// successors (all, or one under `choice`) in W_k}: per state the smallest such k (0 on the
/// goal, which the caller keeps within safe), [`UNREACHABLE`] outside. A linear-time backward
/// search over the predecessor lists.
///
/// The actions that decrease the steps are found on the way. A slot's counter reaches 0 while
/// the search processes the states of some level k: under `adversarial` then k is the largest
/// steps of its successors, under `choice` the smallest. Its owner o has steps ≤ k + 1 by
/// then (it is winning once that slot is), and the slot decreases the steps — all its
/// successors below steps(o), or one — exactly when steps(o) = k + 1.
fn attractor<A: Arena>(
    arena: &A,
    safe: &[bool],
    semantics: Semantics,
    goal: impl Fn(usize) -> bool,
) -> Attracted {
    let states = arena.states();
    let bytes = arena.modes().div_ceil(8);
    // Adversarial: per action, successors not yet winning; choice: 1 until one is.
    let mut remaining = arena.successor_counts();
    for r in remaining.iter_mut() {
        *r = match semantics {
            // A saturated count (a row of 255 successors or more) could reach 0 before the
            // last successor wins: such an action is never taken (smaller winning sets, never
            // unsound ones). 0 means "never again" below.
            Semantics::Adversarial if *r == 255 => 0,
            Semantics::Adversarial => *r,
            Semantics::Choice => (*r > 0) as u8,
        };
    }
    let mut steps = crate::memory::filled(states, UNREACHABLE);
    let mut masks = crate::memory::zeroed::<u8>(states * bytes);
    let mut queue: Vec<u32> = Vec::new();
    for (s, st) in steps.iter_mut().enumerate() {
        if goal(s) {
            *st = 0;
            queue.push(s as u32);
        }
    }
    let goals = queue.len();
    // Breadth first: states leave the queue in nondecreasing steps, so the first time an action
    // becomes winning is at the smallest k (W_k is the least fixed point's k-th iterate).
    let mut head = 0;
    while head < queue.len() {
        let t = queue[head] as usize;
        head += 1;
        let k = steps[t];
        arena.predecessors(t, |sl, o, _| {
            if remaining[sl] == 0 {
                return;
            }
            remaining[sl] -= 1;
            if remaining[sl] != 0 || !safe[arena.point(o)] {
                return;
            }
            if steps[o] == UNREACHABLE {
                steps[o] = k + 1;
                queue.push(o as u32);
            }
            if steps[o] == k + 1 {
                let p = arena.action(sl);
                masks[o * bytes + p / 8] |= 1 << (p % 8);
            }
        });
    }
    queue.truncate(goals);
    Attracted {
        steps,
        masks,
        goal: queue,
    }
}

/// What `swc synth`'s summary says of a target game's steps: the largest finite value (none: no state
/// reaches the goal) and the states at 0 steps.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct StepsTally {
    pub most: Option<u32>,
    pub at_zero: u64,
}

impl StepsTally {
    pub fn of(steps: &[u32]) -> StepsTally {
        use crate::closed_loop::controller::UNREACHABLE;
        StepsTally {
            most: steps.iter().filter(|&&k| k != UNREACHABLE).max().copied(),
            at_zero: steps.iter().filter(|&&k| k == 0).count() as u64,
        }
    }
}

/// How many winning states allow each set of modes: (mask, count), by mask.
pub fn breakdown(c: &Controller) -> Vec<(Vec<u8>, usize)> {
    let m = c.modes();
    if matches!(m, 1 | 2 | 4 | 8) {
        // Whole sets per packed byte: one counter per byte value, in parallel over fixed blocks
        // (integer sums: the same for any split), then each byte value's sets counted. Within a
        // block, four interleaved histograms, so that runs of equal bytes do not serialize on
        // one counter. Padding bits are zero: empty sets, not counted.
        let bytes = c
            .allowed
            .packed()
            .par_chunks(1 << 18)
            .map(|block| {
                let mut h = [[0usize; 256]; 4];
                let mut quads = block.chunks_exact(4);
                for w in &mut quads {
                    h[0][w[0] as usize] += 1;
                    h[1][w[1] as usize] += 1;
                    h[2][w[2] as usize] += 1;
                    h[3][w[3] as usize] += 1;
                }
                for &m in quads.remainder() {
                    h[0][m as usize] += 1;
                }
                let mut total = [0usize; 256];
                for (m, t) in total.iter_mut().enumerate() {
                    *t = h.iter().map(|x| x[m]).sum();
                }
                total
            })
            .reduce(
                || [0usize; 256],
                |mut a, b| {
                    for (x, y) in a.iter_mut().zip(b) {
                        *x += y;
                    }
                    a
                },
            );
        let mut counts = [0usize; 256];
        for (v, &n) in bytes.iter().enumerate() {
            for k in 0..8 / m {
                counts[(v >> (k * m)) & ((1 << m) - 1)] += n;
            }
        }
        return (1..256)
            .filter(|&m| counts[m] > 0)
            .map(|m| (vec![m as u8], counts[m]))
            .collect();
    }
    if m < 8 {
        // The other m ≤ 8 (3, 5, 6, 7 modes): the same histogram over each state's set, read
        // as a word, in parallel over fixed blocks of states.
        let counts = (0..c.states())
            .into_par_iter()
            .with_min_len(1 << 16)
            .fold(
                || vec![0usize; 256],
                |mut h, s| {
                    h[c.allowed.word(s) as usize] += 1;
                    h
                },
            )
            .reduce(
                || vec![0usize; 256],
                |mut a, b| {
                    for (x, y) in a.iter_mut().zip(b) {
                        *x += y;
                    }
                    a
                },
            );
        return (1..256)
            .filter(|&m| counts[m] > 0)
            .map(|m| (vec![m as u8], counts[m]))
            .collect();
    }
    let mut map: std::collections::BTreeMap<Vec<u8>, usize> = Default::default();
    for s in 0..c.states() {
        if c.is_winning(s) {
            *map.entry(c.mask(s)).or_default() += 1;
        }
    }
    map.into_iter().collect()
}

#[cfg(test)]
mod tests;
