//! JSON and CSV controllers, for people and scripts: the winning symbolic states with their
//! coordinates, current mode and counter (with dwell time), allowed modes, and steps to the
//! target (reach-avoid). The JSON has a header with the lattice and the guarantees.

use crate::certify::Certified;
use crate::closed_loop::controller::{Controller, UNREACHABLE};
use serde_json::json;
use std::fmt::Write;

/// Calls `f(state, lattice indices, current mode, counter)` for every winning symbolic state.
fn winning(ctl: &Controller, mut f: impl FnMut(usize, &[i64], usize, usize)) {
    let n = ctl.dimension();
    let layers = ctl.dwell_steps.unwrap_or(1) as usize;
    let modes = if ctl.dwell_steps.is_some() {
        ctl.modes()
    } else {
        1
    };
    let mut k = vec![0i64; n];
    for p in 0..modes {
        for i in 0..layers {
            for q in 0..ctl.points() {
                let s = ctl.state_index(q, p, i);
                if !ctl.is_winning(s) {
                    continue;
                }
                let mut rest = q;
                for j in 0..n {
                    let sh = ctl.shape[j] as usize;
                    k[j] = ctl.lo[j] + (rest % sh) as i64;
                    rest /= sh;
                }
                f(s, &k, p, i);
            }
        }
    }
}

/// A lattice coordinate k·h for people: to 10 decimals, so 1.5499999999999998 reads 1.55 (the
/// exact point is the index times `lattice.spacing`, in the header).
fn coord(k: i64, h: f64) -> f64 {
    round10(k as f64 * h)
}

/// `x` to 10 decimals (a cell's centre on the abstraction on cells).
fn round10(x: f64) -> f64 {
    format!("{x:.10}").parse().unwrap_or(x)
}

fn allowed_names(ctl: &Controller, s: usize) -> Vec<&str> {
    (0..ctl.modes())
        .filter(|&p| ctl.is_allowed(s, p))
        .map(|p| ctl.mode_names[p].as_str())
        .collect()
}

/// The CSV: header row, then one row per winning symbolic state; its first columns are its
/// coordinates, then (with dwell time) current mode and counter, then the allowed modes
/// separated by `|`, then (with a target) the steps to the goal.
pub fn csv(ctl: &Controller) -> String {
    let mut out = Vec::new();
    write_csv(ctl, &mut out).expect("writing to memory");
    String::from_utf8(out).expect("the CSV is UTF-8")
}

/// [`csv`], streamed to `w` row by row: memory independent of the number of states.
pub fn write_csv(ctl: &Controller, w: &mut dyn std::io::Write) -> std::io::Result<()> {
    let mut o = ctl.state_names.join(",");
    let dwell = ctl.dwell_steps.is_some();
    if dwell {
        o.push_str(",current_mode,counter");
    }
    o.push_str(",allowed");
    if ctl.steps.is_some() {
        o.push_str(",steps");
    }
    o.push('\n');
    w.write_all(o.as_bytes())?;
    let mut result = Ok(());
    winning(ctl, |s, k, p, i| {
        if result.is_err() {
            return;
        }
        o.clear();
        for (j, &kj) in k.iter().enumerate() {
            if j > 0 {
                o.push(',');
            }
            let x = match &ctl.cells {
                Some(g) => round10(g.centre(j, kj)),
                None => coord(kj, ctl.spacing),
            };
            let _ = write!(o, "{x}");
        }
        if dwell {
            let _ = write!(o, ",{},{i}", crate::numfmt::csv_field(&ctl.mode_names[p]));
        }
        let _ = write!(
            o,
            ",{}",
            crate::numfmt::csv_field(&allowed_names(ctl, s).join("|"))
        );
        if let Some(st) = &ctl.steps {
            let _ = write!(o, ",{}", st[s]);
        }
        o.push('\n');
        result = w.write_all(o.as_bytes());
    });
    result
}

/// The JSON controller: a header (lattice, modes, dwell, guarantees) and the winning states.
pub fn json(c: &Certified, ctl: &Controller) -> String {
    let mut out = Vec::new();
    write_json(c, ctl, &mut out).expect("writing to memory");
    String::from_utf8(out).expect("the JSON is UTF-8")
}

/// [`json`], streamed to `w` state by state: memory independent of the number of states. The
/// header is one pretty-printed object with `states` as a placeholder (keys in serde_json's
/// sorted order); each state object is pretty-printed on its own and indented into the array,
/// so the bytes are those of pretty-printing the whole document at once.
pub fn write_json(
    c: &Certified,
    ctl: &Controller,
    w: &mut dyn std::io::Write,
) -> std::io::Result<()> {
    let g = crate::closed_loop::guarantee::guarantees(c);
    let winning_states = ctl.winning_states();
    const PLACEHOLDER: &str = "\u{1}states\u{1}";
    let doc = json!({
        "format": "swc-controller",
        // 2 with the objectives of format version 2 (reach-and-stay, recurrence), as ctrl.bin.
        "version": crate::emit::bin::version_for(ctl.problem),
        "spec_hash": format!("{:016x}", ctl.spec_hash),
        "system": ctl.system,
        "state_names": ctl.state_names,
        "mode_names": ctl.mode_names,
        "problem": ctl.problem.name(),
        "semantics": ctl.semantics.name(),
        "tau_s": ctl.tau_s,
        "eta": ctl.eta,
        "epsilon": ctl.epsilon,
        "dwell_steps": ctl.dwell_steps,
        "lattice": {
            "spacing": ctl.spacing,
            "index_lo": ctl.lo,
            "shape": ctl.shape,
        },
        "guaranteed": g.json_at_instants(),
        "guaranteed_between_samples": g.json_between(),
        "winning_states": winning_states,
        "states": PLACEHOLDER,
    });
    let header = serde_json::to_string_pretty(&doc).map_err(std::io::Error::other)?;
    let marker = format!("\"{}\"", PLACEHOLDER.replace('\u{1}', "\\u0001"));
    let (before, after) = header
        .split_once(&marker)
        .ok_or_else(|| std::io::Error::other("the JSON header lost its placeholder"))?;
    w.write_all(before.as_bytes())?;
    if winning_states == 0 {
        w.write_all(b"[]")?;
    } else {
        w.write_all(b"[")?;
        let mut first = true;
        let mut result = Ok(());
        winning(ctl, |s, k, p, i| {
            if result.is_err() {
                return;
            }
            let mut v = json!({
                "x": k.iter().map(|&kj| coord(kj, ctl.spacing)).collect::<Vec<_>>(),
                "allowed": allowed_names(ctl, s),
            });
            if ctl.dwell_steps.is_some() {
                v["current_mode"] = ctl.mode_names[p].clone().into();
                v["counter"] = i.into();
            }
            if let Some(st) = &ctl.steps {
                if st[s] != UNREACHABLE {
                    v["steps"] = st[s].into();
                }
            }
            let text = serde_json::to_string_pretty(&v).unwrap_or_default();
            let mut item = String::with_capacity(text.len() + 64);
            item.push_str(if first { "\n    " } else { ",\n    " });
            first = false;
            item.push_str(&text.replace('\n', "\n    "));
            result = w.write_all(item.as_bytes());
        });
        result?;
        w.write_all(b"\n  ]")?;
    }
    w.write_all(after.as_bytes())?;
    w.write_all(b"\n")
}
