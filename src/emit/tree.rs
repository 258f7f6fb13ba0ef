//! Decision-tree artifacts (`crate::closed_loop::tree`): `ctrl.tree.json` (what `swc info`, `verify`,
//! `simulate` and `plot` read back) and `ctrl.tree.dot`. docs/formats.md describes the JSON.
//!
//! The JSON holds the controller's header (the lattice, the modes, the semantics, the problem)
//! and its trees (decision, winning, and steps with a target) as flat node lists, root first,
//! children after their parent; `nodes` at the top level is their total. A loader trusts nothing: every field is checked, the node lists must
//! form trees over the declared axes and modes, and the lattice must fit in memory before the
//! controller it defines is built.

use crate::closed_loop::controller::{Controller, Problem, UNREACHABLE};
use crate::closed_loop::tree::{Leaves, Node, Tree, Trees};
use crate::vocab::Semantics;
use serde_json::{Value, json};
use std::io::Write;

/// The `format` value of a tree file.
pub const FORMAT: &str = "swc-tree";
/// The version written for a controller on the lattice.
pub const VERSION: u64 = 1;
/// The version written for a controller on cells (issue 31): `cells` (origin, widths, counts)
/// in place of `spacing`, `eta`, `epsilon`, `lo` and `shape`, and `lt_value` in the splits.
pub const VERSION_CELLS: u64 = 2;
/// The largest tree file read (a tree of 10⁷ nodes is about 1 GiB, pretty-printed).
pub const LIMIT: u64 = 1 << 30;

/// Bytes of memory a parsed JSON value may need per byte of its text: measured 8.45 on swc's
/// tree files (pretty-printed objects); a hostile `[0,0,0,…]` needs a 32-byte value per 2 bytes
/// of text, in a vector up to twice full: 32. A file is parsed only if 32 times its length fits
/// the memory budget.
pub const PARSED_PER_BYTE: u128 = 32;

/// The version a tree file of `ctl` is written in.
pub fn version_of(ctl: &Controller) -> u64 {
    if ctl.cells.is_some() {
        VERSION_CELLS
    } else {
        VERSION
    }
}

/// The names of the coordinates the trees test: the state variables, then `mode` and
/// `counter` with a dwell time, or `mode` (the current mode, tested by a `keep` decision tree
/// only) without one.
pub fn axis_names(ctl: &Controller, leaves: Leaves) -> Vec<String> {
    let mut names = ctl.state_names.clone();
    if ctl.dwell_steps.is_some() {
        names.push("mode".into());
        names.push("counter".into());
    } else if crate::closed_loop::tree::decision_axes(ctl, leaves) > ctl.dimension() {
        names.push("mode".into());
    }
    names
}

/// One node of a tree as the file holds it.
fn node_json(ctl: &Controller, axes: &[String], node: &Node, leaf: &dyn Fn(u64) -> Value) -> Value {
    match *node {
        Node::Split {
            axis,
            le,
            low,
            high,
        } => {
            let mut v = json!({
                "axis": axis,
                "name": axes[axis],
                "le": le,
                "low": low,
                "high": high,
            });
            if let (Some(g), true) = (&ctl.cells, axis < ctl.dimension()) {
                // For people: the face between cells le and le + 1; the low side is below it.
                v["lt_value"] = json!(g.origin[axis] + (le + 1) as f64 * g.widths[axis]);
            } else if axis < ctl.dimension() {
                // For people: the coordinate of the last lattice point on the low side.
                v["le_value"] = json!(le as f64 * ctl.spacing);
            } else if axis == ctl.dimension() {
                v["le_mode"] = json!(ctl.mode_names.get(le as usize));
            }
            v
        }
        Node::Leaf(set) => leaf(set),
    }
}

/// A tree's summary object; its `tree` array is left empty, for [`write_json`] to stream.
fn tree_json(tree: &Tree) -> Value {
    json!({
        "nodes": tree.nodes.len(),
        "depth": tree.depth(),
        "leaves": tree.leaves(),
        "tree": [],
    })
}

/// Where a tree summary's empty `tree` array stands in the pretty-printed document (the only
/// key `tree`: names are identifiers inside string arrays, never an object key here).
const EMPTY_TREE: &str = "\"tree\": []";

/// Writes the tree JSON of `trees` for controller `ctl`, node by node: a tree of millions of
/// nodes is never held as one JSON value (≈ 8 times the text in memory). The bytes are those
/// of the whole document pretty-printed (keys in serde_json's order), which a test checks.
pub fn write_json(ctl: &Controller, trees: &Trees, w: &mut dyn Write) -> std::io::Result<()> {
    let modes = |set: u64| -> Value {
        json!({
            "modes": (0..ctl.modes())
                .filter(|&p| set >> p & 1 == 1)
                .map(|p| ctl.mode_names[p].as_str())
                .collect::<Vec<_>>()
        })
    };
    let winning = |set: u64| json!({ "winning": set == 0b10 });
    // A steps leaf: the steps, or null for a don't-care (losing states only).
    let steps = |k: u64| json!({ "steps": (k != UNREACHABLE as u64).then_some(k) });
    let mut v = json!({
        "format": FORMAT,
        "version": VERSION,
        "system": ctl.system,
        "spec_hash": format!("{:016x}", ctl.spec_hash),
        "state_names": ctl.state_names,
        "mode_names": ctl.mode_names,
        "spacing": ctl.spacing,
        "eta": ctl.eta,
        "epsilon": ctl.epsilon,
        "tau_s": ctl.tau_s,
        "lo": ctl.lo,
        "shape": ctl.shape,
        "dwell": ctl.dwell_steps,
        "semantics": ctl.semantics.name(),
        "problem": ctl.problem.name(),
        "axes": axis_names(ctl, trees.leaves),
        "leaves": trees.leaves.name(),
        "nodes": trees.nodes(),
        "decision": tree_json(&trees.decision),
        "winning": tree_json(&trees.winning),
    });
    if let Some(t) = &trees.steps {
        v["steps"] = tree_json(t);
    }
    if let (Some(g), Some(o)) = (&ctl.cells, v.as_object_mut()) {
        for k in ["spacing", "eta", "epsilon", "lo", "shape"] {
            o.remove(k);
        }
        o.insert("version".into(), json!(version_of(ctl)));
        o.insert(
            "cells".into(),
            json!({"origin": g.origin, "widths": g.widths, "counts": g.counts}),
        );
    }
    let skeleton = serde_json::to_string_pretty(&v)?;
    // The keys sort `decision`, `steps`, `winning`: the empty arrays are the trees' in that order.
    let axes = axis_names(ctl, trees.leaves);
    let mut rest = skeleton.as_str();
    let mut order = vec![(&trees.decision, &modes as &dyn Fn(u64) -> Value)];
    if let Some(t) = &trees.steps {
        order.push((t, &steps));
    }
    order.push((&trees.winning, &winning));
    for (tree, leaf) in order {
        let at = rest
            .find(EMPTY_TREE)
            .expect("the skeleton holds every tree");
        w.write_all(&rest.as_bytes()[..at])?;
        w.write_all(b"\"tree\": [")?;
        // The array stands at depth 2 (4 spaces); its elements at depth 3.
        for (i, node) in tree.nodes.iter().enumerate() {
            let text = serde_json::to_string_pretty(&node_json(ctl, &axes, node, leaf))?;
            w.write_all(if i == 0 { b"\n      " } else { b",\n      " })?;
            w.write_all(text.replace('\n', "\n      ").as_bytes())?;
        }
        w.write_all(if tree.nodes.is_empty() {
            b"]"
        } else {
            b"\n    ]"
        })?;
        rest = &rest[at + EMPTY_TREE.len()..];
    }
    w.write_all(rest.as_bytes())?;
    writeln!(w)
}

/// The DOT of the trees: the decision tree (leaves: the modes), the winning tree (leaves:
/// winning or losing) and with a target the steps tree (leaves: the steps), as clusters.
pub fn dot(ctl: &Controller, trees: &Trees) -> String {
    use std::fmt::Write as _;
    let axes = axis_names(ctl, trees.leaves);
    let mut o = String::from("digraph tree {\n  node [fontname=\"Helvetica\"];\n");
    let mut clusters = vec![
        ("d", "decision tree", &trees.decision),
        ("w", "winning tree", &trees.winning),
    ];
    if let Some(t) = &trees.steps {
        clusters.push(("s", "steps tree", t));
    }
    for (prefix, title, tree) in clusters {
        let _ = writeln!(
            o,
            "  subgraph cluster_{prefix} {{\n    label=\"{title} ({} nodes)\";",
            tree.nodes.len()
        );
        for (i, n) in tree.nodes.iter().enumerate() {
            match *n {
                Node::Split {
                    axis,
                    le,
                    low,
                    high,
                } => {
                    let test = if let (Some(g), true) = (&ctl.cells, axis < ctl.dimension()) {
                        format!(
                            "{} < {} (cell ≤ {le})",
                            axes[axis],
                            crate::numfmt::num(g.origin[axis] + (le + 1) as f64 * g.widths[axis])
                        )
                    } else if axis < ctl.dimension() {
                        format!(
                            "{} ≤ {} (k ≤ {le})",
                            axes[axis],
                            crate::numfmt::num(le as f64 * ctl.spacing)
                        )
                    } else if axis == ctl.dimension() {
                        format!(
                            "mode ≤ {}",
                            ctl.mode_names.get(le as usize).map_or("?", |s| s)
                        )
                    } else {
                        format!("counter ≤ {le}")
                    };
                    let _ = writeln!(
                        o,
                        "    {prefix}{i} [shape=box, label=\"{}\"];\n    {prefix}{i} -> {prefix}{low} [label=\"yes\"];\n    {prefix}{i} -> {prefix}{high} [label=\"no\"];",
                        escape(&test)
                    );
                }
                Node::Leaf(set) => {
                    let label = if prefix == "d" {
                        (0..ctl.modes())
                            .filter(|&p| set >> p & 1 == 1)
                            .map(|p| ctl.mode_names[p].as_str())
                            .collect::<Vec<_>>()
                            .join(", ")
                    } else if prefix == "s" {
                        if set == UNREACHABLE as u64 {
                            "any (losing)".into()
                        } else {
                            format!("{set} steps")
                        }
                    } else if set == 0b10 {
                        "winning".into()
                    } else {
                        "losing".into()
                    };
                    let _ = writeln!(
                        o,
                        "    {prefix}{i} [shape=ellipse, label=\"{}\"];",
                        escape(&label)
                    );
                }
            }
        }
        o.push_str("  }\n");
    }
    o.push_str("}\n");
    o
}

fn escape(s: &str) -> String {
    s.replace('\\', "\\\\").replace('"', "\\\"")
}

/// Whether `bytes` look like a tree file (JSON, not ctrl.bin): the first non-blank byte is `{`.
pub fn is_tree(bytes: &[u8]) -> bool {
    bytes
        .iter()
        .find(|b| !b.is_ascii_whitespace())
        .is_some_and(|&b| b == b'{')
}

/// Decodes a tree file: the controller it defines (on its lattice, with the masks the trees
/// give) and the trees. `max_bytes` bounds the parse ([`PARSED_PER_BYTE`]) and the controller's
/// table.
pub fn decode(bytes: &[u8], max_bytes: u128) -> Result<(Controller, Trees), String> {
    let parsed = (bytes.len() as u128).saturating_mul(PARSED_PER_BYTE);
    if parsed > max_bytes {
        return Err(format!(
            "reading its {} would need up to {} of memory, more than the budget of {} (half the RAM)",
            crate::numfmt::bytes(bytes.len() as u128),
            crate::numfmt::bytes(parsed),
            crate::numfmt::bytes(max_bytes)
        ));
    }
    let v: Value = serde_json::from_slice(bytes).map_err(|e| format!("not valid JSON: {e}"))?;
    let field = |k: &str| v.get(k).ok_or_else(|| format!("no `{k}` field"));
    let string = |k: &str| -> Result<String, String> {
        field(k)?
            .as_str()
            .map(str::to_string)
            .ok_or_else(|| format!("`{k}` is not a string"))
    };
    let number = |k: &str| -> Result<f64, String> {
        let x = field(k)?
            .as_f64()
            .ok_or_else(|| format!("`{k}` is not a number"))?;
        if x.is_finite() && x > 0.0 {
            Ok(x)
        } else {
            Err(format!("`{k}` is {x}, not a positive number"))
        }
    };
    let strings = |k: &str| -> Result<Vec<String>, String> {
        field(k)?
            .as_array()
            .ok_or_else(|| format!("`{k}` is not a list"))?
            .iter()
            .map(|s| {
                s.as_str()
                    .map(str::to_string)
                    .ok_or_else(|| format!("`{k}` holds a non-string"))
            })
            .collect()
    };
    if string("format")? != FORMAT {
        return Err(format!("`format` is not \"{FORMAT}\""));
    }
    let version = field("version")?.as_u64();
    if version != Some(VERSION) && version != Some(VERSION_CELLS) {
        return Err(format!(
            "version {} is not supported (this swc reads versions {VERSION} and {VERSION_CELLS})",
            field("version")?
        ));
    }
    let on_cells = version == Some(VERSION_CELLS);
    let spec_hash = string("spec_hash")?;
    let spec_hash = (spec_hash.len() == 16)
        .then(|| u64::from_str_radix(&spec_hash, 16).ok())
        .flatten()
        .ok_or("`spec_hash` is not 16 hexadecimal digits")?;
    let state_names = strings("state_names")?;
    let mode_names = strings("mode_names")?;
    let n = state_names.len();
    let m = mode_names.len();
    if n == 0 || m == 0 || m > 64 {
        return Err(format!(
            "{n} state variables and {m} modes: a tree needs at least one of each and at most 64 modes"
        ));
    }
    let grid = if on_cells {
        Some(read_cells(field("cells")?, n)?)
    } else {
        None
    };
    let (lo, shape) = match &grid {
        Some(g) => (vec![0; n], g.counts.clone()),
        None => lattice_fields(&v, n)?,
    };
    let dwell = match field("dwell")? {
        Value::Null => None,
        d => Some(
            d.as_u64()
                .filter(|&d| (1..=u32::MAX as u64).contains(&d))
                .ok_or("`dwell` is neither null nor a positive integer")? as u32,
        ),
    };
    let semantics = match string("semantics")?.as_str() {
        "adversarial" => Semantics::Adversarial,
        "choice" => Semantics::Choice,
        s => return Err(format!("unknown semantics `{s}`")),
    };
    let problem = string("problem")?;
    let problem = Problem::from_name(&problem).ok_or_else(|| {
        format!(
            "unknown problem `{problem}` (one of {})",
            Problem::ALL.map(Problem::name).join(", ")
        )
    })?;
    let leaves = match string("leaves")?.as_str() {
        "one" => Leaves::One,
        "sets" => Leaves::Sets,
        "keep" => Leaves::Keep,
        s => {
            return Err(format!(
                "`leaves` is `{s}`, not \"one\", \"sets\" or \"keep\""
            ));
        }
    };
    // The controller's size, before anything is allocated.
    let points = shape
        .iter()
        .try_fold(1u128, |a, &s| a.checked_mul(s as u128))
        .ok_or("the lattice's size overflows")?;
    let states = match dwell {
        None => points,
        Some(d) => points.saturating_mul(m as u128 * d as u128),
    };
    // The table, and with a target the steps (4 bytes a state) the trees define.
    let steps_bytes = if problem == Problem::Safety { 0 } else { 4 };
    let bytes_needed = states.saturating_mul(m.div_ceil(8) as u128 + steps_bytes);
    if states > u32::MAX as u128 || bytes_needed > max_bytes {
        return Err(format!(
            "it declares {states} symbolic states ({bytes_needed} bytes of table and steps), more than this machine's budget of {max_bytes} bytes or 2^32 states"
        ));
    }
    let ctl = Controller {
        spec_hash,
        system: string("system")?,
        state_names,
        mode_names,
        spacing: if on_cells { 0.0 } else { number("spacing")? },
        eta: if on_cells { 0.0 } else { number("eta")? },
        epsilon: if on_cells { 0.0 } else { number("epsilon")? },
        tau_s: number("tau_s")?,
        lo,
        shape,
        dwell_steps: dwell,
        semantics,
        problem,
        allowed: Default::default(),
        steps: None,
        cells: grid,
    };
    let axes = crate::closed_loop::tree::axes(&ctl);
    let mode_index = |name: &str| ctl.mode_names.iter().position(|x| x == name);
    let decision_axes = crate::closed_loop::tree::decision_axes(&ctl, leaves);
    let decision = read_tree(field("decision")?, "decision", decision_axes, &|leaf| {
        let modes = leaf
            .get("modes")?
            .as_array()?
            .iter()
            .map(|x| x.as_str().and_then(mode_index))
            .collect::<Option<Vec<usize>>>()?;
        let set = modes.iter().fold(0u64, |a, &p| a | 1 << p);
        (set != 0 && (leaves != Leaves::One || set.count_ones() == 1)).then_some(set)
    })?;
    let winning = read_tree(field("winning")?, "winning", axes, &|leaf| {
        Some(if leaf.get("winning")?.as_bool()? {
            0b10
        } else {
            0b01
        })
    })?;
    let steps = match (problem, v.get("steps")) {
        (Problem::Safety, None) => None,
        (Problem::Safety, Some(_)) => return Err("a safety controller has no `steps` tree".into()),
        (_, None) => {
            return Err(format!(
                "no `steps` tree: a {} controller needs the steps to {}",
                problem.name(),
                problem.goal()
            ));
        }
        (_, Some(t)) => Some(read_tree(
            t,
            "steps",
            axes,
            &|leaf| match leaf.get("steps")? {
                Value::Null => Some(UNREACHABLE as u64),
                k => k.as_u64().filter(|&k| k < UNREACHABLE as u64),
            },
        )?),
    };
    let trees = Trees {
        leaves,
        decision,
        winning,
        steps,
    };
    if let Some(total) = field("nodes")?.as_u64() {
        if total != trees.nodes() as u64 {
            return Err(format!(
                "`nodes` says {total}; the trees have {}",
                trees.nodes()
            ));
        }
    } else {
        return Err("`nodes` is not a count".into());
    }
    let ctl = trees.controller(ctl);
    Ok((ctl, trees))
}

fn read_tree(
    v: &Value,
    name: &str,
    axes: usize,
    leaf: &dyn Fn(&Value) -> Option<u64>,
) -> Result<Tree, String> {
    let list = v
        .get("tree")
        .and_then(Value::as_array)
        .ok_or_else(|| format!("`{name}.tree` is not a list"))?;
    let mut nodes = Vec::with_capacity(list.len());
    for (i, n) in list.iter().enumerate() {
        let bad = || format!("`{name}.tree[{i}]` is neither a split nor a valid leaf");
        if let Some(axis) = n.get("axis") {
            let int = |k: &str| n.get(k).and_then(Value::as_i64).ok_or_else(bad);
            let axis = axis.as_u64().ok_or_else(bad)? as usize;
            let child = |k: &str| {
                n.get(k)
                    .and_then(Value::as_u64)
                    .filter(|&c| c <= u32::MAX as u64)
                    .map(|c| c as u32)
                    .ok_or_else(bad)
            };
            nodes.push(Node::Split {
                axis,
                le: int("le")?,
                low: child("low")?,
                high: child("high")?,
            });
        } else {
            nodes.push(Node::Leaf(leaf(n).ok_or_else(bad)?));
        }
    }
    let tree = Tree { nodes };
    tree.well_formed(axes)
        .map_err(|e| format!("`{name}.tree`: {e}"))?;
    if v.get("nodes").and_then(Value::as_u64) != Some(tree.nodes.len() as u64) {
        return Err(format!(
            "`{name}.nodes` does not match the {} nodes of its tree",
            tree.nodes.len()
        ));
    }
    Ok(tree)
}

/// `lo` and `shape` of a tree file on the lattice (version 1).
fn lattice_fields(v: &Value, n: usize) -> Result<(Vec<i64>, Vec<u64>), String> {
    let list = |k: &str| {
        v.get(k)
            .ok_or_else(|| format!("no `{k}` field"))?
            .as_array()
            .ok_or_else(|| format!("`{k}` is not a list"))
    };
    let lo: Vec<i64> = list("lo")?
        .iter()
        .map(|x| x.as_i64().ok_or("`lo` holds a non-integer"))
        .collect::<Result<_, _>>()?;
    let shape: Vec<u64> = list("shape")?
        .iter()
        .map(|x| {
            x.as_u64()
                .filter(|&s| s > 0)
                .ok_or("`shape` holds a non-positive or non-integer entry")
        })
        .collect::<Result<_, _>>()?;
    if lo.len() != n || shape.len() != n {
        return Err(format!(
            "`lo` has {} entries and `shape` {}; there are {n} state variables",
            lo.len(),
            shape.len()
        ));
    }
    if lo
        .iter()
        .zip(&shape)
        .any(|(&l, &s)| l.checked_add(s as i64).is_none() || s > i64::MAX as u64)
    {
        return Err("`lo` + `shape` overflows".into());
    }
    Ok((lo, shape))
}

/// The `cells` object of a tree file on cells (version 2): origin, widths and counts, one
/// per state variable, checked as ctrl.bin's are.
fn read_cells(v: &Value, n: usize) -> Result<crate::lattice::CellGrid, String> {
    let numbers = |k: &str| -> Result<Vec<f64>, String> {
        v.get(k)
            .and_then(Value::as_array)
            .ok_or_else(|| format!("`cells.{k}` is not a list"))?
            .iter()
            .map(|x| {
                x.as_f64()
                    .ok_or_else(|| format!("`cells.{k}` holds a non-number"))
            })
            .collect()
    };
    let origin = numbers("origin")?;
    let widths = numbers("widths")?;
    let counts: Vec<u64> = v
        .get("counts")
        .and_then(Value::as_array)
        .ok_or("`cells.counts` is not a list")?
        .iter()
        .map(|x| {
            x.as_u64()
                .filter(|&s| s > 0 && s <= i64::MAX as u64)
                .ok_or("`cells.counts` holds a non-positive or non-integer entry")
        })
        .collect::<Result<_, _>>()?;
    if counts.len() != n || !crate::emit::bin::cells_ok(&origin, &widths, &counts) {
        return Err(format!(
            "`cells` must give a finite origin, a positive width and a count for each of the {n} state variables"
        ));
    }
    Ok(crate::lattice::CellGrid {
        origin,
        widths,
        counts,
    })
}
