//! The summary `swc synth` prints (text, and JSON with `--json`).

use super::check;
use crate::numfmt::{bytes, count};
use crate::synthesis::StepsTally;
use serde_json::{Value, json};
use std::fmt::Write;

/// One line per allowed-mode set with its count of winning states, the counts in one column
/// (16 wide, wider for long mode names).
pub(super) fn breakdown_lines(o: &mut String, breakdown: &[(Vec<u8>, usize)], names: &[String]) {
    let labels: Vec<String> = breakdown
        .iter()
        .map(|(mask, _)| mode_set(mask, names))
        .collect();
    let width = labels
        .iter()
        .map(|l| l.chars().count() + 1)
        .fold(16, usize::max);
    for (label, (_, k)) in labels.iter().zip(breakdown) {
        let pad = width - label.chars().count();
        let _ = writeln!(o, "    {label}{}{}", " ".repeat(pad), count(*k as u128));
    }
}

/// "mode 1 only", "both", "modes 1, 3": the words for one allowed-mode set.
pub fn mode_set(mask: &[u8], names: &[String]) -> String {
    let chosen: Vec<&str> = (0..names.len())
        .filter(|&p| mask[p / 8] & (1 << (p % 8)) != 0)
        .map(|p| names[p].as_str())
        .collect();
    match chosen.len() {
        1 => format!("mode {} only", chosen[0]),
        k if k == names.len() && k == 2 => "both".to_string(),
        k if k == names.len() => format!("all {k}"),
        _ => format!("modes {}", chosen.join(", ")),
    }
}

/// The text summary of `swc synth`.
pub fn synth_text(s: &crate::driver::Synthesis, output: &str) -> String {
    let steps = s.controller.steps.as_deref().map(StepsTally::of);
    synth_text_with(
        s,
        &crate::synthesis::breakdown(&s.controller),
        steps,
        output,
    )
}

/// [`synth_text`] with the counts of winning states per allowed-mode set and the steps' tally
/// given (`synthesis::breakdown`'s and [`StepsTally::of`], summed over the ranks of a
/// distributed synthesis, whose `s.controller` holds no sets and no steps).
pub fn synth_text_with(
    s: &crate::driver::Synthesis,
    breakdown: &[(Vec<u8>, usize)],
    steps: Option<StepsTally>,
    output: &str,
) -> String {
    let c = &s.controller;
    let mut o = String::new();
    let states = c.states();
    let winning: usize = breakdown.iter().map(|(_, k)| k).sum();
    let _ = writeln!(
        o,
        "swc synth: {} ({}, {} semantics, Thm {}) → {output}",
        c.system,
        c.problem.name(),
        s.semantics.name(),
        s.certified.theorem.number()
    );
    let _ = writeln!(o, "  lattice points    {}", count(c.points() as u128));
    match c.dwell_steps {
        Some(n) => {
            let _ = writeln!(
                o,
                "  symbolic states   {} (points × {} modes × N = {n})",
                count(states as u128),
                c.modes()
            );
        }
        None => {
            let _ = writeln!(o, "  symbolic states   {}", count(states as u128));
        }
    }
    if s.implicit {
        let _ = writeln!(
            o,
            "  transitions       {} from safe points (implicit abstraction: computed on demand, none stored)",
            count(s.transitions as u128)
        );
    } else {
        let _ = writeln!(
            o,
            "  transitions       {} (lattice abstraction, {} for the graph)",
            count(s.transitions as u128),
            bytes(s.graph_bytes as u128)
        );
    }
    if let Some(u) = &s.cache {
        use crate::abstraction::cache::CacheUse;
        let _ = writeln!(
            o,
            "  abstraction cache {}",
            match u {
                CacheUse::Reused =>
                    "read from the file (the same dynamics and lattice; checked): not built".into(),
                CacheUse::Saved { replaced: None } => "built, and saved to the file".into(),
                CacheUse::Saved {
                    replaced: Some(why),
                } => format!("built, and saved over the file, which was not used: {why}"),
                CacheUse::NotSaved(e) => format!("built; not saved ({e})"),
                CacheUse::Implicit =>
                    "unused: the implicit abstraction stores nothing (--abstraction stored caches)"
                        .into(),
            }
        );
    }
    let _ = writeln!(
        o,
        "  winning states    {} ({:.2} %)",
        count(winning as u128),
        100.0 * winning as f64 / states.max(1) as f64
    );
    breakdown_lines(&mut o, breakdown, &c.mode_names);
    if winning == 0 {
        let _ = writeln!(o, "  note              {}", nothing_winning(c.problem));
    }
    if let Some(steps) = steps {
        let _ = match (steps.most, c.problem) {
            (None, _) => Ok(()),
            (Some(max), crate::closed_loop::controller::Problem::ReachStay) => writeln!(
                o,
                "  steps to stay     at most {max} (into the target's invariant part, {} states)",
                count(steps.at_zero as u128)
            ),
            (Some(max), crate::closed_loop::controller::Problem::Recurrence) => writeln!(
                o,
                "  steps to visit    at most {max} (between visits at most {})",
                max + 1
            ),
            (Some(max), _) => writeln!(o, "  steps to target   at most {max}"),
        };
    }
    let a = &s.audit;
    let _ = match a.sample {
        crate::synthesis::audit::Sample::All => writeln!(
            o,
            "  checked           every winning state's {} allowed modes against the abstraction",
            count(a.actions as u128)
        ),
        crate::synthesis::audit::Sample::OneIn(k) => writeln!(
            o,
            "  checked           a fixed sample against the abstraction: 1 block of lattice points in {k}, {} states, {} allowed modes",
            count(a.states as u128),
            count(a.actions as u128)
        ),
    };
    let stages: Vec<String> = s
        .stage_seconds
        .iter()
        .map(|(name, t)| format!("{name} {}", seconds(*t)))
        .collect();
    let _ = writeln!(o, "  time              {}", stages.join(", "));
    o
}

fn seconds(t: f64) -> String {
    if t < 1.0 {
        format!("{:.1} ms", t * 1000.0)
    } else {
        format!("{t:.2} s")
    }
}

/// The JSON summary of `swc synth --json`: the keys of `check --json` and the synthesis ones.
/// Why a controller with no winning state may be so, and what to change: the objective decides.
pub fn nothing_winning(problem: crate::closed_loop::controller::Problem) -> &'static str {
    use crate::closed_loop::controller::Problem::*;
    match problem {
        Safety => {
            "no state can be kept in safe ∖ avoid: from every lattice point every mode leaves it (or the dwell time forbids the switch that would stay); widen the safe set, shorten the sampling period or the dwell time, or try `semantics choice`"
        }
        ReachAvoid => {
            "no state reaches the target within safe ∖ avoid; widen the target (by more than 2η per axis it holds lattice points) or the safe set, or check that some mode's flow leads towards it"
        }
        ReachStay => {
            "no state reaches the target and stays in it: no part of the target can be kept by the modes (its invariant part is empty); widen the target, or ask for `recur` (visit it again and again) or `reach` instead"
        }
        Recurrence => {
            "no state visits the target again and again: from no target state do the modes come back to it within safe ∖ avoid; widen the target or the safe set, or ask for `reach` instead"
        }
    }
}

pub fn synth_json(s: &crate::driver::Synthesis, output: &str) -> Value {
    synth_json_with(s, &crate::synthesis::breakdown(&s.controller), output)
}

/// [`synth_json`] with the counts given, as [`synth_text_with`].
pub fn synth_json_with(
    s: &crate::driver::Synthesis,
    breakdown: &[(Vec<u8>, usize)],
    output: &str,
) -> Value {
    let c = &s.controller;
    let winning: usize = breakdown.iter().map(|(_, k)| k).sum();
    let mut v = check::json(&s.certified);
    v["semantics"] = s.semantics.name().into();
    v["output"] = output.into();
    v["transitions"] = (s.transitions as u64).into();
    if let Some(u) = &s.cache {
        use crate::abstraction::cache::CacheUse;
        v["abstraction_cache"] = match u {
            CacheUse::Reused => "reused",
            CacheUse::Saved { replaced: None } => "saved",
            CacheUse::Saved { replaced: Some(_) } => "replaced",
            CacheUse::NotSaved(_) => "not saved",
            CacheUse::Implicit => "implicit",
        }
        .into();
    }
    v["graph_bytes"] = (s.graph_bytes as u64).into();
    v["abstraction"] = if s.implicit { "implicit" } else { "stored" }.into();
    v["winning_states"] = (winning as u64).into();
    if winning == 0 {
        v["note"] = nothing_winning(c.problem).into();
    }
    v["allowed_modes"] = breakdown
        .iter()
        .map(|(mask, k)| {
            let modes: Vec<&str> = (0..c.modes())
                .filter(|&p| mask[p / 8] & (1 << (p % 8)) != 0)
                .map(|p| c.mode_names[p].as_str())
                .collect();
            json!({"modes": modes, "states": k})
        })
        .collect::<Vec<_>>()
        .into();
    let mut stages = serde_json::Map::new();
    for (name, t) in &s.stage_seconds {
        stages.insert((*name).into(), (*t).into());
    }
    v["stage_seconds"] = stages.into();
    v["audit"] = json!({
        "fraction": s.audit.sample.fraction(),
        "states": s.audit.states,
        "allowed_modes": s.audit.actions,
    });
    v
}
