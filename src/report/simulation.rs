//! The report of `swc simulate` (and of Python's `swc.simulate`): the run's figures, what the
//! objective reached, the warnings about the boxes as written, and which guarantees held.

use super::num;
use crate::certify::Certified;
use crate::closed_loop::controller::{Controller, Problem};
use crate::closed_loop::simulate::{Disturbance, Trajectory};
use std::fmt::Write as _;

/// What a run was asked: its start, length, first mode and perturbation.
pub struct SimulationRun<'a> {
    /// The start as given (`--from`).
    pub x0: &'a [f64],
    /// The periods asked for (`--steps`).
    pub steps: usize,
    /// The current mode at the start (`--mode`).
    pub mode0: Option<usize>,
    pub perturbation: crate::closed_loop::simulate::Perturbation,
    /// Whether a mode of the spec has a disturbance.
    pub has_disturbance: bool,
    /// Whether the plant is the caller's own (Python's `plant=`), not the spec's dynamics.
    pub own_plant: bool,
    /// Points per period checked (`--dense`).
    pub dense: usize,
}

/// What `swc simulate` prints on stdout for a run, line for line, up to the verdict: a broken
/// guarantee is the caller's to report (the CLI writes `error: a guarantee was broken: …` to
/// stderr; Python's `Simulation.report` ends with that line). With the caller's own plant a
/// line says so where the CLI names the perturbation.
pub fn simulation_text(
    c: &Certified,
    ctl: &Controller,
    t: &Trajectory,
    run: &SimulationRun<'_>,
) -> String {
    let mut out = String::new();
    let max = t.samples.iter().map(|s| s.distance).fold(0.0, f64::max);
    let switches = t
        .samples
        .windows(2)
        .filter(|w| w[0].mode != w[1].mode)
        .count();
    let _ = writeln!(
        out,
        "swc simulate: {} periods of τs = {} from {:?}",
        t.samples.len().saturating_sub(1),
        num(ctl.tau_s),
        run.x0
    );
    let _ = writeln!(
        out,
        "  max ‖x − q‖       {} (ε = {})",
        num(max),
        num(c.epsilon)
    );
    let _ = writeln!(out, "  switches          {switches}");
    if run.own_plant {
        let _ = writeln!(
            out,
            "  plant             plant(x, mode, dt) from Python (no disturbance or measurement noise added)"
        );
    } else if run.has_disturbance || c.system.measurement.is_some() {
        let _ = writeln!(
            out,
            "  perturbed by      disturbance {}, measurement noise {} (seed {})",
            match run.perturbation.disturbance {
                Disturbance::Random => "random",
                Disturbance::Worst => "worst",
                Disturbance::Zero => "zero",
            },
            if run.perturbation.noise {
                "random"
            } else {
                "zero"
            },
            run.perturbation.seed
        );
    }
    if let (Some(p), Some(first)) = (run.mode0, t.samples.first()) {
        if first.mode != p {
            let _ = writeln!(
                out,
                "  note              mode `{}` (--mode) is not allowed at the start; the controller applied `{}` first",
                ctl.mode_names[p], ctl.mode_names[first.mode]
            );
        }
    }
    match (ctl.problem, t.reached, t.bound) {
        (Problem::ReachAvoid, Some(k), Some(b)) => {
            let _ = writeln!(
                out,
                "  target reached    at period {k} (guaranteed by period {b}); the run stops there"
            );
        }
        (Problem::ReachStay, Some(k), Some(b)) => {
            let last = t.samples.len().saturating_sub(1);
            let after = if t.violation.is_none() {
                format!(" and not left in the {} periods after", last - k.min(last))
            } else {
                String::new()
            };
            let _ = writeln!(
                out,
                "  target entered    at period {k} (guaranteed by period {b}){after}"
            );
        }
        (Problem::Recurrence, Some(k), Some(b)) => {
            let gap = t.largest_gap().map_or("one visit only".to_string(), |g| {
                format!("at most {g} periods apart")
            });
            let _ = writeln!(
                out,
                "  target visited    {} times, first at period {k} (guaranteed by period {b}), {gap} (guaranteed at most {})",
                t.visits.len(),
                t.gap_bound.unwrap_or(0)
            );
        }
        (_, None, Some(b)) if t.violation.is_none() => {
            let _ = writeln!(
                out,
                "  target not yet reached in {} periods (guaranteed by period {b}: run at least that long)",
                run.steps
            );
        }
        _ => {}
    }
    if t.outside_written > 0 && c.system.guarantee == crate::vocab::Guarantee::Lattice {
        let _ = writeln!(
            out,
            "  warning           at {} of the {} (first at t = {}) the plant was outside the safe boxes or inside an avoid box as written: not promised under the paper's meaning of the boxes (`guarantee lattice`); write `guarantee plant` for that promise",
            t.outside_written,
            if t.dense.is_empty() {
                "samples"
            } else {
                "samples and dense points"
            },
            num(t.first_outside_written.unwrap_or(0.0))
        );
    }
    if c.system.guarantee == crate::vocab::Guarantee::Plant && run.dense <= 1 {
        let _ = writeln!(
            out,
            "  note              `guarantee plant` promises the boxes at every time: --dense K also checks K − 1 points inside each period"
        );
    }
    // A broken guarantee is the caller's to report (above).
    if t.violation.is_none() {
        let _ = writeln!(out, "  every guarantee held at every sampling instant");
        if !t.dense.is_empty() {
            let _ = writeln!(
                out,
                "  and at the {} dense points between them (the sets with ε + δ, δ = {})",
                t.dense.len(),
                num(crate::closed_loop::guarantee::guarantees(c)
                    .between
                    .excursion)
            );
        }
        if c.system.guarantee == crate::vocab::Guarantee::Plant {
            let _ = writeln!(
                out,
                "  and the boxes as written (`guarantee plant`) at every point checked"
            );
        }
    }
    out
}
