//! What `swc check` and `swc synth` print for a spec without a certificate (issue 31): the
//! abstraction on cells, what it guarantees and what it will cost.

use crate::certify::cover::{CentrePost, Covered};
use crate::numfmt::{bytes, count, num};
use serde_json::{Value, json};
use std::fmt::Write;

/// What the controller on cells promises, in one paragraph.
const PROMISE: &str = "the abstraction over-approximates every transition (a feedback \
refinement relation): the controller, acting on the cell of the measured state, is sound for the \
sampled plant, not complete (a spec it refuses may still be controllable)";

fn cells_line(c: &Covered) -> String {
    let per: Vec<String> = c.grid.counts.iter().map(|k| count(*k as u128)).collect();
    let widths: Vec<String> = c.grid.widths.iter().map(|w| num(*w)).collect();
    format!(
        "{} ({} of widths [{}])",
        count(c.cells),
        per.join(" × "),
        widths.join(", ")
    )
}

fn sets_lines(o: &mut String, c: &Covered) {
    let s = &c.system;
    let target = c.system.problem.keyword();
    let _ = writeln!(
        o,
        "  guarantee         at every sampling instant the plant is in a safe cell: inside the safe boxes and away from the avoid boxes as written{}",
        if c.measurement.iter().any(|&z| z > 0.0) {
            " (cells grown by the measurement error)"
        } else {
            ""
        }
    );
    if s.reach.is_some() {
        let _ = writeln!(
            o,
            "                    and its `{target}` target is met in cells inside the target boxes as written"
        );
    }
    let _ = writeln!(
        o,
        "{}",
        if c.between.is_some() {
            "                    and between sampling instants (`guarantee plant`): every trajectory of an allowed mode stays inside a safe box and outside the avoid boxes as written (but for 2·10⁻⁹ of a cell), proven by a-priori enclosures over the period"
        } else {
            "                    between sampling instants nothing is promised (`guarantee plant` would ask for it)"
        }
    );
}

/// The `swc check` report.
pub fn cover_text(c: &Covered) -> String {
    let s = &c.system;
    let mut o = String::new();
    let _ = writeln!(
        o,
        "swc check: {} — no certificate: the abstraction on cells",
        s.name
    );
    let _ = writeln!(
        o,
        "  dynamics          {} states, {} modes, τs = {}",
        s.dimension(),
        s.modes.len(),
        num(c.tau_s)
    );
    let _ = writeln!(o, "  cells             {}", cells_line(c));
    if let Some(n) = c.dwell_steps {
        let _ = writeln!(
            o,
            "  dwell             N = {n} periods (symbolic states {})",
            count(c.symbolic_states)
        );
    }
    let _ = writeln!(o, "  relation          {PROMISE}");
    let _ = writeln!(
        o,
        "  enclosures        per mode, the proven half-widths of the reach set of one period from a cell, about the computed post of its centre:"
    );
    let show = c.modes.len().min(8);
    for (p, m) in c.modes.iter().enumerate().take(show) {
        let how = match (&m.post, m.steps) {
            (CentrePost::Affine(_), _) => "exact flow, |Φ|".to_string(),
            (CentrePost::Taylor(f), Some(k)) => format!(
                "growth bound, Taylor posts of degree {} in {k} step{}",
                f.order,
                if k == 1 { "" } else { "s" }
            ),
            (CentrePost::Taylor(_), None) => "growth bound".to_string(),
        };
        let _ = writeln!(
            o,
            "    {:<20} {}  ({how}; post error ≤ {})",
            s.modes[p].name,
            crate::report::vector(m.radius.iter().copied()),
            num(m.post_error.iter().copied().fold(0.0, f64::max))
        );
    }
    if c.modes.len() > show {
        let _ = writeln!(o, "    … and {} more modes", c.modes.len() - show);
    }
    // The target games' counters saturate at 255 successors: such rows are never taken.
    if s.reach.is_some() {
        if let Some((p, m)) = c
            .modes
            .iter()
            .enumerate()
            .find(|(_, m)| m.successors >= 255)
        {
            let _ = writeln!(
                o,
                "  note              mode {}'s rows can have up to {} successors; the target games never take a row of 255 or more (sound, the winning set may be smaller): narrower reach sets (a shorter period) avoid it",
                s.modes[p].name,
                count(m.successors)
            );
        }
    }
    if let Some((p, b)) = s
        .modes
        .iter()
        .enumerate()
        .find_map(|(p, m)| m.disturbance.as_ref().map(|b| (p, b)))
    {
        let same = s.modes.iter().all(|m| {
            m.disturbance
                .as_ref()
                .is_some_and(|d| d.lo == b.lo && d.hi == b.hi)
        });
        let _ = writeln!(
            o,
            "  disturbance       w(t) in {}{}: inside every enclosure, for any measurable w(t) in the box",
            crate::report::interval_box(&b.lo, &b.hi),
            if same {
                " in every mode".to_string()
            } else {
                format!(" in mode {} (and each mode's own box)", s.modes[p].name)
            }
        );
    }
    if let Some(ms) = &s.measurement {
        let _ = writeln!(
            o,
            "  measurement       |x̂ − x| ≤ {} per axis: the enclosures start from the cell grown by it, and the successors are the cells within it of the reach set",
            crate::report::vector(ms.z.iter().copied())
        );
    }
    sets_lines(&mut o, c);
    let _ = writeln!(
        o,
        "  synthesis         {} game, adversarial over successors",
        s.problem.name()
    );
    let _ = writeln!(
        o,
        "  transitions       at most {}",
        count(c.transitions_bound)
    );
    let _ = writeln!(
        o,
        "  memory            at most {} for the abstraction, the game and the controller",
        bytes(c.memory_estimate)
    );
    o
}

/// The `swc check --json` report.
pub fn cover_json(c: &Covered) -> Value {
    let s = &c.system;
    json!({
        "system": s.name,
        "abstraction": "cells",
        "states": s.dimension(),
        "modes": s.modes.iter().map(|m| m.name.clone()).collect::<Vec<_>>(),
        "tau_s": c.tau_s,
        "dwell_steps": c.dwell_steps,
        "cells": {
            "count": c.cells as u64,
            "per_axis": c.grid.counts,
            "widths": c.grid.widths,
            "origin": c.grid.origin,
        },
        "enclosure_radius": c.modes.iter().map(|m| m.radius.clone()).collect::<Vec<_>>(),
        "post_error": c.modes.iter().map(|m| m.post_error.clone()).collect::<Vec<_>>(),
        "measurement": c.measurement,
        "problem": s.problem.name(),
        "guarantee": if c.between.is_some() { "plant" } else { "sampling instants" },
        "symbolic_states": c.symbolic_states as u64,
        "transitions_bound": c.transitions_bound.min(u64::MAX as u128) as u64,
        "memory_estimate": c.memory_estimate.min(u64::MAX as u128) as u64,
    })
}

/// The `swc synth` summary.
pub fn cover_synth_text(s: &crate::driver::CoverSynthesis, output: &str) -> String {
    let c = &s.controller;
    let mut o = String::new();
    let _ = writeln!(
        o,
        "swc synth: {} ({}, adversarial, abstraction on cells) → {output}",
        c.system,
        c.problem.name()
    );
    let _ = writeln!(o, "  cells             {}", cells_line(&s.covered));
    if c.dwell_steps.is_some() {
        let _ = writeln!(o, "  symbolic states   {}", count(c.states() as u128));
    }
    let _ = writeln!(
        o,
        "  transitions       {} ({})",
        count(s.transitions as u128),
        bytes(s.graph_bytes as u128)
    );
    let _ = writeln!(
        o,
        "  winning           {} of {} states",
        count(c.winning_states() as u128),
        count(c.states() as u128)
    );
    let times: Vec<String> = s
        .stage_seconds
        .iter()
        .map(|(k, t)| format!("{k} {}", crate::numfmt::num(*t)))
        .collect();
    let _ = writeln!(o, "  time (s)          {}", times.join(", "));
    o
}

/// The `swc synth --json` summary.
pub fn cover_synth_json(s: &crate::driver::CoverSynthesis, output: &str) -> Value {
    let c = &s.controller;
    json!({
        "system": c.system,
        "abstraction": "cells",
        "problem": c.problem.name(),
        "cells": s.covered.cells as u64,
        "states": c.states(),
        "transitions": s.transitions,
        "graph_bytes": s.graph_bytes,
        "winning": c.winning_states(),
        "output": output,
        "stage_seconds": s.stage_seconds.iter().map(|(k, t)| (k.to_string(), json!(t))).collect::<serde_json::Map<_, _>>(),
    })
}
