//! One-way imports (issue 14, 6th section): the modules form the pipeline's layers, and no
//! module's code refers to a later one. The ranks below are the order of ARCHITECTURE.md's code
//! map; a module may use any module of a lower rank. Test code (`#[cfg(test)]` onwards, and
//! `tests.rs` files) may use the driver to set up its cases, and doc comments may name anything.

use std::collections::BTreeMap;
use std::path::Path;

/// (module, rank): leaves first. A module is a top-level file or folder of `src/`, or for the
/// two rooms that hold several ([`ROOMS`]) one file of the room, as `room::file`.
const RANKS: &[(&str, u32)] = &[
    ("numerics::interval", 0),
    ("numerics::ode", 0),
    ("memory", 0),
    ("numfmt", 0),
    ("progress", 0),
    ("vocab", 0),
    ("diag", 1),
    ("closed_loop::modeset", 1),
    ("numerics::flow", 1),
    ("numerics::taylor", 1),
    ("numerics::tube", 2),
    ("syntax", 2),
    ("model", 3),
    ("lattice", 4),
    ("certify", 6),
    ("closed_loop::excursion", 7),
    ("closed_loop::guarantee", 8),
    ("closed_loop::disturbed", 8),
    ("abstraction", 9),
    ("closed_loop::controller", 10),
    ("synthesis", 11),
    ("closed_loop::tree", 11),
    ("closed_loop::query", 11),
    ("driver", 12),
    ("closed_loop::verify", 13),
    ("closed_loop::simulate", 13),
    ("closed_loop::cells", 13),
    ("emit", 14),
    ("distributed", 15),
    ("report", 16),
    ("fuzzing", 17),
];

/// The folders whose files are ranked one by one: the numerics below the pipeline and the
/// controller's life beside it (a file of a room may use a lower-ranked file of the same room).
/// Where the coming rooms go (ARCHITECTURE.md, "Where new things go"): `numerics::tube` (the
/// validated reach tube) beside `numerics::taylor`, disturbances in `closed_loop` and `certify`,
/// the uncertified abstraction in `abstraction`, the MPI layer beside `synthesis`, the Python
/// bindings outside `src/` (a crate of their own over this library).
const ROOMS: &[&str] = &["numerics", "closed_loop"];

/// The modules that `code` (one line, after `crate::`) refers to: `a` for a top-level module,
/// `room::file` inside a room, every name of a `room::{a, b::c}` group.
fn used_modules(rest: &str) -> Vec<String> {
    let word = |s: &str| -> String {
        s.chars()
            .take_while(|c| c.is_ascii_alphanumeric() || *c == '_')
            .collect()
    };
    let first = word(rest);
    if !ROOMS.contains(&first.as_str()) {
        return vec![first];
    }
    let inner = &rest[first.len()..];
    let Some(inner) = inner.strip_prefix("::") else {
        return vec![first]; // the room itself (its mod.rs)
    };
    if let Some(group) = inner.strip_prefix('{') {
        let group = &group[..group.find('}').unwrap_or(group.len())];
        return group
            .split(',')
            .map(|g| word(g.trim()))
            .filter(|w| !w.is_empty())
            .map(|w| format!("{first}::{w}"))
            .collect();
    }
    vec![format!("{first}::{}", word(inner))]
}

fn files(dir: &Path, out: &mut Vec<std::path::PathBuf>) {
    for e in std::fs::read_dir(dir).unwrap() {
        let p = e.unwrap().path();
        if p.is_dir() {
            files(&p, out);
        } else if p.extension().is_some_and(|x| x == "rs") {
            out.push(p);
        }
    }
}

#[test]
fn no_module_uses_a_later_one() {
    let rank: BTreeMap<&str, u32> = RANKS.iter().copied().collect();
    let src = Path::new(env!("CARGO_MANIFEST_DIR")).join("src");
    let mut all = Vec::new();
    files(&src, &mut all);
    all.sort();
    let mut checked = 0;
    let mut wrong = Vec::new();
    for path in &all {
        let rel = path.strip_prefix(&src).unwrap();
        let first = rel
            .components()
            .next()
            .unwrap()
            .as_os_str()
            .to_str()
            .unwrap();
        let mut module = first.trim_end_matches(".rs").to_string();
        // The library's root declares the modules; the binary (`src/bin/swc/`) is above them all
        // and reaches the library only through `swc::`.
        if matches!(module.as_str(), "lib" | "bin") || rel.file_name().unwrap() == "tests.rs" {
            continue;
        }
        if ROOMS.contains(&module.as_str()) {
            let file = rel
                .components()
                .nth(1)
                .unwrap()
                .as_os_str()
                .to_str()
                .unwrap();
            if file == "mod.rs" {
                continue; // a room's mod.rs declares its files and says what they hold
            }
            module = format!("{module}::{}", file.trim_end_matches(".rs"));
        }
        let module = module.as_str();
        let own = *rank
            .get(module)
            .unwrap_or_else(|| panic!("module `{module}` has no rank in tests/it/layers.rs"));
        let text = std::fs::read_to_string(path).unwrap();
        for (no, line) in text.lines().enumerate() {
            let code = line.trim_start();
            if code.starts_with("#[cfg(test)]") {
                break; // the test module is last
            }
            if code.starts_with("//") {
                continue;
            }
            for used in code
                .match_indices("crate::")
                .flat_map(|(at, _)| used_modules(&code[at + 7..]))
            {
                if used == module || used.is_empty() {
                    continue;
                }
                let r = *rank.get(used.as_str()).unwrap_or_else(|| {
                    panic!("{}:{}: unknown module `{used}`", rel.display(), no + 1)
                });
                checked += 1;
                if r >= own {
                    wrong.push(format!(
                        "{}:{}: `{module}` uses `{used}`",
                        rel.display(),
                        no + 1
                    ));
                }
            }
        }
    }
    assert!(
        wrong.is_empty(),
        "imports against the layers:\n{}",
        wrong.join("\n")
    );
    assert!(checked > 100, "only {checked} references checked");
}
