//! What `swc synth` will need, computed before anything is built: the memory of the stored
//! tables and games, and of the implicit sweep.

/// Bytes `swc synth` is estimated to need at its peak, computed before building; an upper
/// estimate (measured peaks are 55–75 % of it on the examples), so the memory guard errs on the
/// safe side:
///
/// - the successor tables and the predecessor tables of the games: per (point, mode) a 4-byte
///   row offset, and per transition 4 bytes, twice; the expected number of transitions per
///   (point, mode) is the volume of the η-ball in lattice cells, V_n(√n/2), rounded up;
/// - the game: per (point, mode) N + m bytes of counters (thresholds and flags, or action
///   slots), per symbolic state 4 bytes of worklist at worst; with a target 4 bytes of steps
///   and 1 of counter, for reach-and-stay also the target's safety controller (its allowed
///   sets), for recurrence the steps of two rounds and a membership byte (10 bytes in all);
/// - the output: the allowed-mode sets (packed in place into the controller's, and the file
///   streamed from them); the other
///   artifacts `swc synth` is asked for add `emit::memory_estimate` (`driver::synthesize_with`).
pub fn memory_estimate(
    points: u128,
    modes: usize,
    n: usize,
    dwell_steps: u128,
    symbolic_states: u128,
    problem: crate::model::Problem,
) -> u128 {
    use crate::model::Problem;
    // Saturating throughout: a huge estimate must stay huge, never wrap to a small one.
    let m = modes as u128;
    // A post has at most as many successors as there are lattice points (in 50-D the η-ball
    // holds ~10¹⁰ cells, but a 1-point lattice has 1).
    let per_post = (ball_cells(n).ceil() as u128).min(points).max(1);
    let mul = |a: u128, b: u128| a.saturating_mul(b);
    let transitions = mul(mul(points, m), per_post);
    let graphs = mul(
        2,
        mul(4, mul(points, m)).saturating_add(mul(4, transitions)),
    );
    let game = mul(mul(points, m), dwell_steps.saturating_add(m))
        .saturating_add(mul(4, symbolic_states))
        .saturating_add(match problem {
            Problem::Safety => 0,
            Problem::ReachAvoid => mul(5, symbolic_states),
            Problem::ReachStay => mul(5 + modes.div_ceil(8) as u128, symbolic_states),
            Problem::Recurrence => mul(10, symbolic_states),
        });
    let output = mul(symbolic_states, modes.div_ceil(8) as u128);
    graphs.saturating_add(game).saturating_add(output)
}

/// The most transitions the implicit sweep (`synthesis::implicit`) lists at once per thread.
pub const SWEEP_LIST: usize = 1 << 14;
/// A worklist level of the implicit safety game lists at most points/`LEVEL_LISTED` states
/// (4 bytes each; past that a bit per point), so two levels at once take at most points/16
/// bytes. 128, not 64: the estimate is then 1.07 times the peak RSS of specs/heater3.sw at
/// 1.1·10⁹ points, not 1.12 (bench/speed.md), and no level of it came near the limit.
pub const LEVEL_LISTED: usize = 128;

/// [`memory_estimate`] for the implicit abstraction's games (`synthesis::implicit`, and the
/// dwell-time threshold game `synthesis::dwell` with `dwell_steps`). Nothing grows with the
/// transitions. The peak is the largest of the phases, on top of the process itself (`BASE`:
/// the binary, its libraries, the thread stacks in use), plus a slack for what the allocator
/// keeps around the large buffers:
/// - Thm 4.1, the game: per point the mask byte(s) and a bit of safe ∖ avoid, and two worklist
///   levels, each a list of at most points/128 states (4 bytes, 8 past 2³² points):
///   points · (mask + 1/8 + 1/16), or + 1/8 past 2³² points.
///   A level past the list spills into a bit per point, which is *not* counted: two spilled
///   levels at once would add 2 bits per point (docs/theory.md, "Sizes");
/// - with N, the rounds of the threshold game: the thresholds k (m bytes per point), three bits
///   per row (pending, left_zero, and the rows of a scanned round), two lists of rows/32 4-byte
///   entries, a watched bit per point and the safe bits; then the sets, computed straight into
///   their packed form (m bits per state) while k and the safe bits are alive;
/// - writing ctrl.bin: the controller's sets (the game's masks packed in place, or the threshold
///   game's packed sets) and the steps; the file is streamed from them;
/// - the sweep's lists: each thread holds the successors of at most
///   [`SWEEP_LIST`] transitions, or of one post where a post may have more
///   (`most_successors`, from `Lattice::most_successors`): in a 150-D lattice of 2¹² points
///   every point is within η of every other. The excess over `LIST` is counted (4 bytes each,
///   twice for the vector's growth, for up to 64 threads); the rest is in `BASE`.
///
/// Measured (`bench/stages.py --big`, 2026-12-25): 1.07 times the peak RSS of heater3 at
/// η = 0.0025 (1298 MiB against 1217 MiB, bench/speed.md). Before, with levels of points/64
/// (`bench/scale.py --big`, 2026-12-22): 1.12 times the peak RSS of heater3 at
/// η = 0.005 and 0.0025 (and at 0.0015, 5.2·10⁹ points: 6.13 GiB against 5.46 GiB), 1.08 times
/// that of the paper's second example at η/10, and 1.02–1.17 times it for the small lattices
/// where `BASE` dominates. A sweep that loses every safe point (a drift spec of 32 M points)
/// spills its first level: 0.85 times.
pub fn implicit_memory_estimate(
    points: u128,
    modes: usize,
    dwell_steps: Option<u128>,
    most_successors: u128,
    problem: crate::model::Problem,
) -> u128 {
    use crate::model::Problem;
    const BASE: u128 = 7 << 20;
    let m = modes as u128;
    let mul = |a: u128, b: u128| a.saturating_mul(b);
    let states = mul(points, dwell_steps.map_or(1, |n| mul(m, n)));
    let mask = mul(states, modes.div_ceil(8) as u128);
    let bits = points.div_ceil(8);
    // A listed state: 4 bytes, 8 past 2³² points (`synthesis::implicit` numbers them in u64).
    let entry = if points <= u32::MAX as u128 { 4 } else { 8 };
    // Thm 4.1: the masks, the safe bits, two worklist levels of up to points/128 listed states
    // (`LEVEL_LISTED`).
    let safety = mask
        .saturating_add(bits)
        .saturating_add(mul(points.div_ceil(LEVEL_LISTED as u128), 2 * entry));
    // The target games (Thm 4.1): per point the safe and target flags, a counter per mode, the
    // steps, a queue entry and the masks, beside the two bit sets; reach-and-stay and
    // recurrence also keep their invariant's masks (computed first, by the safety game), and
    // recurrence its current Z (a flag per point).
    let target = mul(points, 2 + m + 8)
        .saturating_add(mask)
        .saturating_add(mul(bits, 2));
    let game = match (problem, dwell_steps) {
        (Problem::ReachAvoid, None) => target,
        (Problem::ReachStay, None) => safety.max(target.saturating_add(mask)),
        (Problem::Recurrence, None) => {
            safety.max(target.saturating_add(mask).saturating_add(points))
        }
        (_, None) => safety,
        (problem, Some(n)) => {
            // The threshold game (safety, and the invariants of reach-and-stay and recurrence):
            // k, three bits per row (pending, left_zero, and the rows of a scanned round), two
            // lists of rows/32 entries of 4 bytes, a watched bit per point; then k and the
            // packed sets. The safe bits throughout.
            let k = mul(points, m);
            let events = k
                .saturating_add(mul(3, k.div_ceil(8)))
                .saturating_add(k.div_ceil(4))
                .saturating_add(bits);
            let masks = k.saturating_add(mul(states, m).div_ceil(8));
            let threshold = events.max(masks).saturating_add(bits);
            // The target games on the dwell-time product (`synthesis::arena::DwellArena`): a
            // counter per action slot (m (N − 1) + m² per point, at most m (N + m)), a queue
            // entry and the steps per state, a flag per state for recurrence, beside the
            // invariant's masks and the safe and target flags.
            let product = mul(k, n.saturating_add(m))
                .saturating_add(mul(states, 4 + 4))
                .saturating_add(mul(points, 2))
                .saturating_add(mul(bits, 2));
            match problem {
                Problem::Safety => threshold,
                Problem::ReachAvoid => product.saturating_add(mask),
                Problem::ReachStay => threshold.max(product.saturating_add(mul(mask, 2))),
                Problem::Recurrence => {
                    threshold.max(product.saturating_add(mul(mask, 2)).saturating_add(states))
                }
            }
        }
    };
    // The masks, packed in place into the controller's sets, and with a target the steps; the
    // file is streamed from them.
    let steps = match problem {
        Problem::Safety => 0,
        _ => mul(states, 4),
    };
    // (The threshold game computes the packed sets directly.)
    let sets = match (problem, dwell_steps) {
        (Problem::Safety, Some(_)) => mul(states, m).div_ceil(8),
        _ => mask,
    };
    let write = sets.saturating_add(steps);
    // What the allocator keeps around the large buffers: measured below 1/64 of the points for
    // Thm 4.1 and near 1/40 of the symbolic states with a dwell time.
    let slack = match dwell_steps {
        None => points / 64,
        Some(_) => states / 24,
    };
    let lists = most_successors
        .saturating_sub(SWEEP_LIST as u128)
        .saturating_mul(8 * 64);
    BASE.saturating_add(game.max(write))
        .saturating_add(slack)
        .saturating_add(lists)
}

/// The volume of the n-ball of radius √n/2 (η in units of the lattice spacing): the mean
/// number of lattice points within η of a post.
pub(super) fn ball_cells(n: usize) -> f64 {
    let r: f64 = (n as f64).sqrt() / 2.0;
    // V_n(r) = π^{n/2} rⁿ / Γ(n/2 + 1), with Γ by its recurrence from Γ(1) or Γ(1/2).
    let half = n as f64 / 2.0 + 1.0;
    let mut gamma = if n % 2 == 0 {
        1.0
    } else {
        std::f64::consts::PI.sqrt()
    };
    let mut x = if n % 2 == 0 { 1.0 } else { 0.5 };
    while x < half - 0.25 {
        gamma *= x;
        x += 1.0;
    }
    std::f64::consts::PI.powf(n as f64 / 2.0) * r.powi(n as i32) / gamma
}

/// The bytes one rank of a distributed synthesis (issue 32) needs for the safety game of
/// Thm 4.1 (`distributed::safety`) on a window of `window` points (its slab and the halo on both
/// sides), `own` of them its own, with at most `in_flight` states sent and received in one
/// exchange. The peak is the game's, on top of the process (`BASE`, the MPI library's share
/// included):
/// - the own points' masks, packed (m rounded up to 1, 2, 4 or 8 bits a point), and an alive
///   bit per window point: own · width/8 + window/8;
/// - two worklist levels, each a list of at most own/128 states (8 bytes) and, past it, a bit
///   per own point (both counted: a level that loses more than own/128 states spills);
/// - one exchange: what is sent, its concatenation and what is received, 8 bytes a state;
/// - then the slab's safe bits for the consistency check (own/8, while the masks and alive bits
///   live: less than the levels), and the sets on their way to rank 0: a piece of `piece`
///   states unpacked (a byte each) and packed (m bits), and one more packed piece received;
/// - the allocator's slack around the large buffers (as the single-process estimate's, a 64th
///   of the points, here of the own points, and of the alive bits), and the sweep's lists past
///   `SWEEP_LIST` (as there).
pub fn rank_memory_estimate(
    window: u128,
    own: u128,
    in_flight: u128,
    modes: usize,
    most_successors: u128,
    piece: u128,
) -> u128 {
    const BASE: u128 = 9 << 20;
    let m = modes as u128;
    let width = m.next_power_of_two();
    let masks = own.saturating_mul(width).div_ceil(8);
    let alive = window.div_ceil(8);
    let level = own
        .div_ceil(LEVEL_LISTED as u128)
        .saturating_mul(8)
        .saturating_add(own.div_ceil(8));
    let exchange = in_flight.saturating_mul(8 * 2);
    let write = piece
        .saturating_add(piece.saturating_mul(m).div_ceil(8).saturating_mul(2))
        .max(own.div_ceil(8));
    let game = level.saturating_mul(2).saturating_add(exchange).max(write);
    let slack = own / 64 + alive / 64;
    let lists = most_successors
        .saturating_sub(SWEEP_LIST as u128)
        .saturating_mul(8 * 64);
    BASE.saturating_add(masks)
        .saturating_add(alive)
        .saturating_add(game)
        .saturating_add(slack)
        .saturating_add(lists)
}

/// The bytes one rank of a distributed synthesis needs for the reach-avoid game of Thm 4.1
/// (`distributed::reach`) on `own` points, with at most `in_flight` states sent and received in
/// one exchange. On top of the process (`BASE`):
/// - per own point: the packed masks (width/8), a counter per mode (m), the steps (4), the
///   safe and target bits (2/8);
/// - the levels: two at a time (the one processed and the next), lists of own indices (4 bytes),
///   each own point in at most one level, so 4·own at most (a bound: most levels are far smaller);
/// - one exchange: sent and received, 8 bytes a state, and the received list narrowed (4);
/// - after the levels: the consistency check's safe and target bits (2·own/8) and one round of
///   its queries (`audit_round` points, each allowed mode's successors: 40 bytes each for the
///   query, its sorted copy, what arrives, the answer sent and received), or the sets on their way to rank 0: a piece of `piece` states unpacked (a byte
///   each) and packed (m bits, twice), and its steps (4 bytes, twice: sent and received);
/// - the allocator's slack (a 64th of the own points) and the sweep's lists past `SWEEP_LIST`.
pub fn rank_reach_memory_estimate(
    own: u128,
    in_flight: u128,
    modes: usize,
    most_successors: u128,
    piece: u128,
    audit_round: u128,
) -> u128 {
    const BASE: u128 = 9 << 20;
    let m = modes as u128;
    let width = m.next_power_of_two();
    let per_point = own
        .saturating_mul(width)
        .div_ceil(8)
        .saturating_add(own.saturating_mul(m + 4))
        .saturating_add(own.div_ceil(4));
    let levels = own.saturating_mul(4);
    let exchange = in_flight.saturating_mul(8 * 2 + 4);
    let write = piece
        .saturating_add(piece.saturating_mul(m).div_ceil(8).saturating_mul(2))
        .saturating_add(piece.saturating_mul(8));
    let audit = own.div_ceil(4).saturating_add(
        audit_round
            .min(own)
            .saturating_mul(m)
            .saturating_mul(most_successors)
            .saturating_mul(40),
    );
    let game = levels.saturating_add(exchange).max(write).max(audit);
    let lists = most_successors
        .saturating_sub(SWEEP_LIST as u128)
        .saturating_mul(8 * 64);
    BASE.saturating_add(per_point)
        .saturating_add(game)
        .saturating_add(own / 64)
        .saturating_add(lists)
}
