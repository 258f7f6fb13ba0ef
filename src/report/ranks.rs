//! What `swc check --ranks K` and a distributed `swc synth` (issue 32) print about the ranks:
//! the slabs, the halo, each rank's memory, and after the work the rounds and bytes exchanged.

use crate::distributed::Slabs;
use crate::distributed::run::Plan;
use crate::numfmt::{bytes, count};
use serde_json::{Value, json};
use std::fmt::Write;

/// The largest slab of `slabs`, in points.
fn largest(slabs: &Slabs) -> usize {
    (0..slabs.ranks())
        .map(|r| slabs.own(r).len())
        .max()
        .unwrap_or(0)
}

/// The synth summary's lines on the ranks: the slabs, the halo, and (after the work) the
/// levels that exchanged states and the bytes sent.
pub fn ranks_text(slabs: &Slabs, exchanged: Option<(u64, u64)>) -> String {
    let mut o = String::new();
    let _ = writeln!(
        o,
        "  ranks             {} (slabs of at most {} points along the last state variable, halo {} points)",
        slabs.ranks(),
        count(largest(slabs) as u128),
        count(slabs.halo as u128)
    );
    if let Some((rounds, sent)) = exchanged {
        let _ = writeln!(
            o,
            "  exchanged         {} in {} {} (each round's lost or reached states sent to the ranks whose windows hold them)",
            bytes(sent as u128),
            count(rounds as u128),
            if rounds == 1 { "round" } else { "rounds" }
        );
    }
    o
}

/// The lines `swc check --ranks K` adds: the split, and the memory of the largest rank.
pub fn ranks_check_text(plan: &Plan) -> String {
    let mut o = ranks_text(&plan.slabs, None);
    let window = (0..plan.slabs.ranks())
        .map(|r| plan.slabs.window(r).len())
        .max()
        .unwrap_or(0) as u128;
    use crate::closed_loop::controller::Problem;
    match plan.problem {
        Problem::ReachAvoid => {
            let _ = writeln!(
                o,
                "  memory per rank   at most {} (the largest slab: {} points; the reach-avoid search holds its own points only, not the halo)",
                bytes(plan.estimate),
                count(largest(&plan.slabs) as u128)
            );
            return o;
        }
        Problem::ReachStay | Problem::Recurrence => {
            let _ = writeln!(
                o,
                "  memory per rank   at most {} (the largest slab: {} points, and a bit per point of the largest window, {} points, for the safety game before the search)",
                bytes(plan.estimate),
                count(largest(&plan.slabs) as u128),
                count(window)
            );
            return o;
        }
        Problem::Safety => {}
    }
    let _ = writeln!(
        o,
        "  memory per rank   at most {} (the largest window: {} points, a slab and the halo on both sides)",
        bytes(plan.estimate),
        count(
            (0..plan.slabs.ranks())
                .map(|r| plan.slabs.window(r).len())
                .max()
                .unwrap_or(0) as u128
        )
    );
    o
}

/// The `ranks` key of `synth --json` (with the rounds) and `check --ranks K --json`.
pub fn ranks_json(slabs: &Slabs, rounds: u64, exchanged: u64) -> Value {
    json!({
        "ranks": slabs.ranks(),
        "largest_slab": largest(slabs),
        "halo": slabs.halo,
        "rounds": rounds,
        "exchanged_bytes": exchanged,
    })
}

/// The `ranks` key of `check --ranks K --json`.
pub fn ranks_check_json(plan: &Plan) -> Value {
    json!({
        "ranks": plan.slabs.ranks(),
        "largest_slab": largest(&plan.slabs),
        "halo": plan.slabs.halo,
        "memory_per_rank": plan.estimate as u64,
    })
}
