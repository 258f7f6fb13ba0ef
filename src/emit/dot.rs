//! DOT (Graphviz) for small models: the lattice abstraction as a graph, nodes at their lattice
//! coordinates filled by the controller's allowed-mode set (the paper's grays for two modes),
//! edges colored by mode (mode 1 red, mode 2 blue, as in the paper's Fig. 2). Refused above
//! [`MAX_POINTS`] lattice points: a picture of more is not readable.

use crate::abstraction::Abstraction;
use crate::closed_loop::controller::Controller;
use std::fmt::Write;

/// The largest lattice drawn.
pub const MAX_POINTS: usize = 2000;

/// Whether the abstraction of `c` is small enough for a DOT file at `path` (checked before
/// synthesizing, so a refused DOT costs no synthesis).
pub fn fits(c: &crate::certify::Certified, path: &std::path::Path) -> Result<(), String> {
    if c.lattice_points > MAX_POINTS as u128 {
        return Err(format!(
            "cannot write `{}`: the abstraction has {} lattice points; DOT output is limited to {} (use a coarser η, or a png/svg map)",
            path.display(),
            c.lattice_points,
            MAX_POINTS
        ));
    }
    Ok(())
}

const EDGE_COLORS: [&str; 8] = [
    "red",
    "blue",
    "darkgreen",
    "orange",
    "purple",
    "brown",
    "cyan",
    "magenta",
];

/// The graph, or why not (too large).
pub fn dot(a: &Abstraction, ctl: &Controller) -> Result<String, String> {
    let points = a.points();
    if points > MAX_POINTS {
        return Err(format!(
            "the abstraction has {points} lattice points; DOT output is limited to {MAX_POINTS} (use a coarser η, or the png/svg map)"
        ));
    }
    let mut o = String::new();
    let _ = writeln!(o, "digraph \"{}\" {{", ctl.system.replace('"', "'"));
    // The edges' mode is their color, said once in the graph's label: a label on every edge
    // (hundreds of "1" and "2") lay on top of each other under neato.
    let legend: Vec<String> = ctl
        .mode_names
        .iter()
        .enumerate()
        .map(|(p, m)| format!("mode {m} {}", EDGE_COLORS[p % EDGE_COLORS.len()]))
        .collect();
    let _ = writeln!(
        o,
        "  graph [outputorder=edgesfirst, fontsize=10, label=\"edges: {}\"];",
        legend.join(", ").replace('"', "'")
    );
    let _ = writeln!(
        o,
        "  node [shape=box, style=filled, fontsize=8, width=0.3, height=0.3];"
    );
    let _ = writeln!(o, "  edge [arrowsize=0.5];");
    for q in 0..points as u32 {
        let k = a.indices(q);
        let coords: Vec<String> = k
            .iter()
            .map(|&k| crate::numfmt::num(k as f64 * ctl.spacing))
            .collect();
        // Without dwell time the state is q; with it, color by (q, first mode, N−1).
        let s = ctl.state_index(q as usize, 0, ctl.dwell_steps.map_or(0, |d| d as usize - 1));
        let mask = ctl.mask(s);
        let fill = match (ctl.modes(), mask[0]) {
            (_, 0) if mask.iter().all(|&b| b == 0) => "white",
            (2, 0b01) => "gray30",
            (2, 0b10) => "gray80",
            (2, 0b11) => "gray55",
            _ => "lightblue",
        };
        // neato reads pos in inches: columns 1.1 apart hold a label of fontsize 8 such as
        // "(1.325, 5.775)", rows 0.9 apart leave the edges room; nodes are drawn over the edges (outputorder).
        let pos = if k.len() == 2 {
            let (x, y) = ((k[0] - a.lo[0]) as f64 * 1.1, (k[1] - a.lo[1]) as f64 * 0.9);
            format!(", pos=\"{x},{y}!\"")
        } else {
            String::new()
        };
        let _ = writeln!(
            o,
            "  q{q} [label=\"({})\", fillcolor={fill}{pos}];",
            coords.join(", ")
        );
    }
    for (p, post) in a.posts.iter().enumerate() {
        let color = EDGE_COLORS[p % EDGE_COLORS.len()];
        for q in 0..points {
            for &t in post.row(q) {
                let _ = writeln!(o, "  q{q} -> q{t} [color={color}];");
            }
        }
    }
    o.push_str("}\n");
    Ok(o)
}
