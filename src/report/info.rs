//! `swc info`: the header and counts of a controller file.

use super::synth::breakdown_lines;
use crate::numfmt::{bytes, count, num};
use std::fmt::Write;

/// `swc info`: the header and counts of a controller file.
/// With `trees`, a tree file (`ctrl.tree.json`): its trees' sizes, and the counts of the
/// controller they define.
pub fn info_text(
    c: &crate::closed_loop::controller::Controller,
    trees: Option<&crate::closed_loop::tree::Trees>,
    path: &str,
    file_bytes: usize,
) -> String {
    let mut o = String::new();
    match trees {
        None => {
            let _ = writeln!(
                o,
                "{path}: swc controller, format version {}",
                crate::emit::bin::version_of(c)
            );
        }
        Some(t) => {
            let _ = writeln!(
                o,
                "{path}: swc decision trees, format {} version {}",
                crate::emit::tree::FORMAT,
                crate::emit::tree::version_of(c)
            );
            let _ = writeln!(
                o,
                "  decision tree    {} nodes, depth {}, {} leaves ({})",
                count(t.decision.nodes.len() as u128),
                t.decision.depth(),
                count(t.decision.leaves() as u128),
                match t.leaves {
                    crate::closed_loop::tree::Leaves::One => "one mode each",
                    crate::closed_loop::tree::Leaves::Sets => "sets of modes",
                    crate::closed_loop::tree::Leaves::Keep => "sets that keep the current mode",
                }
            );
            let _ = writeln!(
                o,
                "  winning tree     {} nodes, depth {}, {} leaves",
                count(t.winning.nodes.len() as u128),
                t.winning.depth(),
                count(t.winning.leaves() as u128)
            );
            if let Some(st) = &t.steps {
                let _ = writeln!(
                    o,
                    "  steps tree       {} nodes, depth {}, {} leaves",
                    count(st.nodes.len() as u128),
                    st.depth(),
                    count(st.leaves() as u128)
                );
            }
        }
    }
    let _ = writeln!(
        o,
        "  file size        {} ({} bytes)",
        bytes(file_bytes as u128),
        count(file_bytes as u128)
    );
    let _ = writeln!(o, "  spec hash        {:016x}", c.spec_hash);
    let _ = writeln!(o, "  system           {}", c.system);
    let _ = writeln!(o, "  states           {}", c.state_names.join(", "));
    let _ = writeln!(o, "  modes            {}", c.mode_names.join(", "));
    let _ = writeln!(
        o,
        "  problem          {} ({} semantics)",
        c.problem.name(),
        c.semantics.name()
    );
    match &c.cells {
        None => {
            let _ = writeln!(
                o,
                "  τs, η, ε         {}, {}, {}",
                num(c.tau_s),
                num(c.eta),
                num(c.epsilon)
            );
            let _ = writeln!(o, "  lattice spacing  {}", num(c.spacing));
        }
        Some(g) => {
            let _ = writeln!(o, "  τs               {}", num(c.tau_s));
            let _ = writeln!(
                o,
                "  cells            widths {}, from {} (the abstraction on cells)",
                crate::report::vector(g.widths.iter().copied()),
                crate::report::vector(g.origin.iter().copied())
            );
        }
    }
    let ranges: Vec<String> =
        c.lo.iter()
            .zip(&c.shape)
            .map(|(l, s)| format!("{}..{}", l, l + *s as i64 - 1))
            .collect();
    let _ = writeln!(o, "  index ranges     {}", ranges.join(" × "));
    let shape: Vec<String> = c.shape.iter().map(|s| s.to_string()).collect();
    let _ = writeln!(
        o,
        "  lattice points   {} ({})",
        count(c.points() as u128),
        shape.join(" × ")
    );
    match c.dwell_steps {
        Some(n) => {
            let _ = writeln!(o, "  dwell steps      N = {n}");
        }
        None => {
            let _ = writeln!(o, "  dwell steps      none");
        }
    }
    let _ = writeln!(o, "  symbolic states  {}", count(c.states() as u128));
    let breakdown = crate::synthesis::breakdown(c);
    let winning: usize = breakdown.iter().map(|(_, k)| k).sum();
    let _ = writeln!(o, "  winning states   {}", count(winning as u128));
    // At most 24 lines of sets (49 modes have thousands of combinations).
    if breakdown.len() <= 24 {
        breakdown_lines(&mut o, &breakdown, &c.mode_names);
    } else {
        let mut largest = breakdown.clone();
        largest.sort_by(|a, b| b.1.cmp(&a.1).then(a.0.cmp(&b.0)));
        largest.truncate(24);
        breakdown_lines(&mut o, &largest, &c.mode_names);
        let _ = writeln!(
            o,
            "    … {} more sets of modes",
            count((breakdown.len() - 24) as u128)
        );
    }
    if let Some(max) = c.steps.as_ref().and_then(|st| {
        st.iter()
            .filter(|&&k| k != crate::closed_loop::controller::UNREACHABLE)
            .max()
    }) {
        let _ = writeln!(
            o,
            "  steps            at most {max} to {}",
            c.problem.goal()
        );
    }
    o
}
