//! The bodies of the fuzz targets (`fuzz/`, libFuzzer through cargo-fuzz, nightly) and of their
//! regression tests (`tests/it/fuzz_regressions.rs`, on stable): one function per target, given the
//! raw input bytes, that drives the code a user's file reaches and asserts what must hold.
//! Nothing may panic; a panic is a defect, and its input becomes a file under `tests/fuzz/`.

use crate::{diag, driver, emit, model, report, syntax};

/// A target's body: the input bytes in, a panic if something that must hold does not.
pub type Body = fn(&[u8]);

/// The targets by name (the fuzz crate's binaries, the folders of `tests/fuzz/`).
pub const TARGETS: &[(&str, Body)] = &[
    ("lower", lower),
    ("check", check),
    ("ctrl_bin", ctrl_bin),
    ("scots", scots),
    ("trajectory_csv", trajectory_csv),
    ("tree_json", tree_json),
    ("tree_sizes", tree_sizes),
    ("output_paths", output_paths),
];

/// Spec bytes → decode → parse → lower (the syntax and model stages, without certification),
/// then the rendered diagnostics: the front end alone, fast.
pub fn lower(data: &[u8]) {
    // The CLI refuses more than 1 MiB before decoding; so does this.
    if data.len() > 1 << 20 {
        return;
    }
    let (src, errors) = match driver::decode("fuzz.sw", data) {
        Ok(src) => {
            let errors = match syntax::parse(&src.text) {
                Ok(spec) => match model::lower(&spec) {
                    Ok(_) => return,
                    Err(errors) => errors,
                },
                Err(e) => vec![e],
            };
            (src, errors)
        }
        Err((src, errors)) => (src, errors),
    };
    let _ = diag::render(&errors, &src.name, &src.text, false, 100);
}

/// Spec bytes → decode → check → the report (text and JSON) and the certificate snippet, or the
/// rendered diagnostics and their parts: what `swc check [--json]` does.
pub fn check(data: &[u8]) {
    if data.len() > 1 << 20 {
        return;
    }
    let (src, errors) = match driver::decode("fuzz.sw", data) {
        // A spec without a certificate: the abstraction on cells' check and report.
        Ok(src) if driver::is_uncertified(&src.text) => match driver::check_cover(&src.text) {
            Ok(c) => {
                let _ = report::cover_text(&c);
                let _ = report::cover_json(&c).to_string();
                return;
            }
            Err(errors) => (src, errors),
        },
        Ok(src) => match driver::check(&src.text) {
            Ok(c) => {
                let _ = report::text(&c);
                let _ = report::json(&c).to_string();
                let _ = report::certificate_snippet(&c);
                return;
            }
            Err(errors) => (src, errors),
        },
        Err((src, errors)) => (src, errors),
    };
    let _ = diag::render(&errors, &src.name, &src.text, false, 100);
    for e in &errors {
        let d = e.describe();
        let _ = driver::line_col(&src.text, e.span().start);
        let _ = (d.code, d.message, d.help);
    }
}

/// ctrl.bin bytes → the loader; a file it accepts encodes back to a file that decodes to the
/// same controller, and describes itself (`swc info`).
pub fn ctrl_bin(data: &[u8]) {
    if let Ok(c) = emit::bin::decode(data) {
        let again = emit::bin::encode(&c);
        assert_eq!(
            emit::bin::decode(&again).as_ref(),
            Ok(&c),
            "a decoded controller re-encodes"
        );
        let _ = report::info_text(&c, None, "fuzz.bin", data.len());
    }
}

/// SCOTS controller text → the reader.
pub fn scots(data: &[u8]) {
    if let Ok(text) = std::str::from_utf8(data) {
        let _ = emit::scots::parse(text);
    }
}

/// Trajectory CSV text (`swc plot --trajectory`) → the reader, for a 2-D controller with modes
/// `1` and `2`.
pub fn trajectory_csv(data: &[u8]) {
    if let Ok(text) = std::str::from_utf8(data) {
        let states = ["i_l".to_string(), "v".to_string()];
        let modes = ["1".to_string(), "2".to_string()];
        let _ = crate::closed_loop::simulate::parse_csv(text, &states, &modes);
    }
}

/// Tree-file bytes (`ctrl.tree.json`) → the loader, with a 16 MiB budget; a file it accepts
/// writes back to a file that reads to the same trees and controller (with the budget that
/// file's own length needs: written pretty, it may be longer), and describes itself.
pub fn tree_json(data: &[u8]) {
    loads_back(data, 1 << 24);
}

/// [`tree_json`]'s property with a budget of `budget` bytes.
fn loads_back(data: &[u8], budget: u128) {
    if let Ok((ctl, trees)) = emit::tree::decode(data, budget) {
        let mut again = Vec::new();
        emit::tree::write_json(&ctl, &trees, &mut again).expect("writing to memory");
        let budget = budget.max(again.len() as u128 * emit::tree::PARSED_PER_BYTE);
        let (ctl2, trees2) =
            emit::tree::decode(&again, budget).expect("a written tree file reads back");
        assert_eq!(trees2, trees);
        assert_eq!(ctl2, ctl);
        let _ = report::info_text(&ctl, Some(&trees), "fuzz.tree.json", data.len());
    }
}

/// Bytes → a well-formed tree file whose declared sizes (lattice shape and corner, modes, dwell,
/// node counts) and trees come from the input: the loader's cost must be that of the tree,
/// bounded by its budget, whatever the lattice declares (issue 27: a 531-byte file declaring
/// 65 536 × 65 535 points took 241 s). Then as [`tree_json`]: what it accepts reads back.
///
/// The budget is 64 KiB, not `tree_json`'s 16 MiB: a lattice it holds is painted, written and
/// read back on every input (7 executions/s at 16 MiB, instrumented); the declared sizes beyond
/// it are what the target is for, and they are refused before any work.
pub fn tree_sizes(data: &[u8]) {
    loads_back(&tree_sizes_file(data), 1 << 16);
}

/// The tree file [`tree_sizes`] builds from its input.
pub fn tree_sizes_file(data: &[u8]) -> Vec<u8> {
    use serde_json::json;
    let mut bytes = data.iter().copied();
    let mut next = move || bytes.next().unwrap_or(0);
    let wide =
        |k: usize, next: &mut dyn FnMut() -> u8| (0..k).fold(0u64, |a, _| (a << 8) | next() as u64);
    let n = 1 + next() as usize % 3;
    let m = 1 + next() as usize % 4;
    // Half the files have a target and a steps tree (rarely a target without one, or a steps
    // tree for safety: both refused); read early, so that short inputs have both kinds.
    let kind = next();
    // Mostly lattices the budget holds, sometimes ones it cannot (up to 2^24 per axis).
    let shape: Vec<u64> = (0..n)
        .map(|_| {
            if next() % 4 == 0 {
                1 + wide(3, &mut next)
            } else {
                1 + next() as u64 % 64
            }
        })
        .collect();
    let lo: Vec<i64> = (0..n)
        .map(|_| wide(4, &mut next) as u32 as i32 as i64)
        .collect();
    let dwell = match next() % 3 {
        0 => serde_json::Value::Null,
        k => json!(k as u64 + next() as u64 % 4),
    };
    let tree = |leaf: &dyn Fn(u8) -> serde_json::Value, next: &mut dyn FnMut() -> u8| {
        let count = 1 + next() as usize % 24;
        let nodes: Vec<serde_json::Value> = (0..count)
            .enumerate()
            .map(|(i, _)| {
                // A split's children come after it (else the loader refuses: sometimes so).
                let child = |b: u8| {
                    if b % 8 == 0 || i + 1 >= count {
                        b as usize % (count + 1)
                    } else {
                        i + 1 + b as usize % (count - i - 1)
                    }
                };
                if i + 1 < count && next() % 2 == 0 {
                    let axis = next() as usize % (n + 1);
                    let spread = if next() % 4 == 0 { 1 << 23 } else { 64 };
                    let le = lo.get(axis.min(n - 1)).copied().unwrap_or(0)
                        + (wide(3, next) as i64 % (2 * spread) - spread);
                    // Without the fields for people (`name`, `le_value`), which the loader
                    // does not read: three trees then fit the parse budget more often.
                    json!({
                        "axis": axis,
                        "le": le,
                        "low": child(next()),
                        "high": child(next()),
                    })
                } else {
                    leaf(next())
                }
            })
            .collect();
        // The counts the file states: true ones, as swc writes them (the loader checks them).
        let leaves = nodes.iter().filter(|v| v.get("axis").is_none()).count();
        let mut depth = vec![0usize; count];
        for i in (0..count).rev() {
            depth[i] = 1 + ["low", "high"]
                .iter()
                .filter_map(|k| nodes[i].get(*k)?.as_u64())
                .map(|c| c as usize)
                .filter(|&c| c > i && c < count)
                .map(|c| depth[c])
                .max()
                .unwrap_or(0);
        }
        let depth = depth[0] - 1;
        (
            json!({"depth": depth, "leaves": leaves, "nodes": count, "tree": nodes}),
            count,
        )
    };
    let names: Vec<String> = (0..m).map(|p| format!("{}", p + 1)).collect();
    let mode_leaf = |b: u8| {
        // Modes of the system, rarely none or one it does not have.
        let top = if b >= 0xf0 { 4 } else { m };
        let b = if b & 0x0f == 0 && b < 0xe0 { 1 } else { b };
        let modes: Vec<String> = (0..top)
            .filter(|p| b & (1 << p) != 0)
            .map(|p| format!("{}", p + 1))
            .collect();
        json!({ "modes": modes })
    };
    let winning_leaf = |b: u8| json!({ "winning": b % 2 == 0 });
    // Steps leaves (issue 35): small counts, don't-cares, rarely one out of range.
    let steps_leaf = |b: u8| match b {
        0..=15 => json!({ "steps": null }),
        0xff => json!({ "steps": 5_000_000_000u64 }),
        _ => json!({ "steps": b % 17 }),
    };
    let (decision, d_nodes) = tree(&mode_leaf, &mut next);
    let (winning, w_nodes) = tree(&winning_leaf, &mut next);
    let problem = if kind % 2 == 0 {
        "safety"
    } else {
        "reach-avoid"
    };
    let steps = (kind % 2 == 1) != (kind % 16 == 15);
    let (steps_tree, s_nodes) = if steps {
        let (t, k) = tree(&steps_leaf, &mut next);
        (Some(t), k)
    } else {
        (None, 0)
    };
    let leaves = ["one", "sets", "keep", "all"][next() as usize % 4];
    let mut file = json!({
        "axes": (0..n).map(|i| format!("x{i}")).collect::<Vec<_>>(),
        "decision": decision,
        "dwell": dwell,
        "epsilon": 2.5,
        "eta": 0.0176,
        "format": "swc-tree",
        "leaves": leaves,
        "lo": lo,
        "mode_names": names,
        "nodes": d_nodes + w_nodes + s_nodes,
        "problem": problem,
        "semantics": "adversarial",
        "shape": shape,
        "spacing": 0.025,
        "spec_hash": "e8445bcbdb37efb1",
        "state_names": (0..n).map(|i| format!("x{i}")).collect::<Vec<_>>(),
        "system": "fuzz",
        "tau_s": 0.5,
        "version": 1,
        "winning": winning,
    });
    if let Some(t) = steps_tree {
        file["steps"] = t;
    }
    file.to_string().into_bytes()
}

/// Bytes → a scratch folder of files, links and subfolders, and a command's inputs and outputs
/// among them (with the companions each output's format writes): what `emit::outputs::check`
/// accepts never writes onto an input or twice onto one file, checked independently by
/// canonical paths, and what it refuses it says why.
pub fn output_paths(data: &[u8]) {
    let _ = output_paths_verdict(data);
}

/// [`output_paths`], returning whether `check` accepted the outputs (`None`: no scratch folder).
pub fn output_paths_verdict(data: &[u8]) -> Option<bool> {
    use std::path::PathBuf;
    static SEQ: std::sync::atomic::AtomicU64 = std::sync::atomic::AtomicU64::new(0);
    let dir = std::env::temp_dir().join(format!(
        "swc-fuzz-paths-{}-{}",
        std::process::id(),
        SEQ.fetch_add(1, std::sync::atomic::Ordering::Relaxed)
    ));
    let _ = std::fs::remove_dir_all(&dir);
    if std::fs::create_dir_all(dir.join("sub")).is_err() {
        return None;
    }
    // Names from a small alphabet, so that collisions (and `x.c` beside `x.h`) are common.
    const NAMES: [&str; 12] = [
        "s.sw",
        "s.h",
        "s.c",
        "c.bin",
        "c.json",
        "sub/s.sw",
        "sub/../s.sw",
        "./s.h",
        "link",
        "sub/link",
        "d_mode1_i0",
        "d",
    ];
    let mut bytes = data.iter().copied();
    let mut next = move || bytes.next();
    // The scratch folder's contents: some names exist as files, some as links to others.
    for name in NAMES {
        let path = dir.join(name);
        match next().map(|b| b % 4) {
            Some(0) => {
                let _ = std::fs::write(&path, b"x");
            }
            #[cfg(unix)]
            Some(1) => {
                let target = NAMES[next().unwrap_or(0) as usize % NAMES.len()];
                let _ = std::os::unix::fs::symlink(dir.join(target), &path);
            }
            _ => {}
        }
    }
    let pick = |b: Option<u8>| dir.join(NAMES[b.unwrap_or(0) as usize % NAMES.len()]);
    let inputs: Vec<PathBuf> = (0..1 + next().unwrap_or(0) % 2)
        .map(|_| pick(next()))
        .collect();
    let formats = [
        emit::Format::Bin,
        emit::Format::Json,
        emit::Format::C,
        emit::Format::Scots,
        emit::Format::TreeC,
    ];
    let modes = ["1".to_string(), "2".to_string()];
    let dwell = next().and_then(|b| (b % 2 == 0).then_some(1 + b as u64 % 3));
    let mut files: Vec<(PathBuf, PathBuf)> = Vec::new();
    for _ in 0..1 + next().unwrap_or(0) % 3 {
        let out = pick(next());
        let format = formats[next().unwrap_or(0) as usize % formats.len()];
        for f in emit::outputs::files_of(&out, format, &modes, dwell) {
            files.push((f, out.clone()));
        }
    }
    let input_refs: Vec<&std::path::Path> = inputs.iter().map(PathBuf::as_path).collect();
    let verdict = emit::outputs::check(&input_refs, &files);
    // Independently: where each path lands, links followed (a file not there yet: its folder's
    // real path and its name; a dangling link: where it points).
    let landing = |p: &std::path::Path| -> Option<PathBuf> {
        if let Ok(c) = std::fs::canonicalize(p) {
            return Some(c);
        }
        let mut p = p.to_path_buf();
        for _ in 0..8 {
            match std::fs::read_link(&p) {
                Ok(t) => p = p.parent()?.join(t),
                Err(_) => break,
            }
        }
        Some(
            std::fs::canonicalize(p.parent()?)
                .ok()?
                .join(p.file_name()?),
        )
    };
    let accepted = verdict.is_ok();
    match verdict {
        Ok(()) => {
            let ins: Vec<PathBuf> = inputs.iter().filter_map(|p| landing(p)).collect();
            let mut outs: Vec<PathBuf> = Vec::new();
            for (f, _) in &files {
                let l = landing(f).expect("an accepted output lands somewhere");
                assert!(!ins.contains(&l), "{f:?} would overwrite an input ({l:?})");
                assert!(!outs.contains(&l), "{f:?} written twice ({l:?})");
                outs.push(l);
            }
        }
        Err(why) => assert!(!why.is_empty()),
    }
    let _ = std::fs::remove_dir_all(&dir);
    Some(accepted)
}
