//! One-way imports (issue 14, 6th section): the modules form the pipeline's layers, and no
//! module's code refers to a later one. The ranks below are the order of ARCHITECTURE.md's code
//! map; a module may use any module of a lower rank. Test code (`#[cfg(test)]` onwards, and
//! `tests.rs` files) may use the driver to set up its cases, and doc comments may name anything.

use std::collections::BTreeMap;
use std::path::Path;

/// (module, rank): leaves first.
const RANKS: &[(&str, u32)] = &[
    ("interval", 0),
    ("memory", 0),
    ("numfmt", 0),
    ("progress", 0),
    ("vocab", 0),
    ("diag", 1),
    ("modeset", 1),
    ("syntax", 2),
    ("model", 3),
    ("taylor", 4),
    ("flow", 4),
    ("lattice", 4),
    ("ode", 5),
    ("certify", 6),
    ("excursion", 7),
    ("guarantee", 8),
    ("abstraction", 9),
    ("controller", 10),
    ("synthesis", 11),
    ("tree", 11),
    ("driver", 12),
    ("verify", 13),
    ("simulate", 13),
    ("emit", 14),
    ("report", 15),
    ("fuzzing", 16),
];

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
        let module = first.trim_end_matches(".rs");
        if matches!(module, "lib" | "main") || rel.file_name().unwrap() == "tests.rs" {
            continue;
        }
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
            for (at, _) in code.match_indices("crate::") {
                let used: String = code[at + 7..]
                    .chars()
                    .take_while(|c| c.is_ascii_alphanumeric() || *c == '_')
                    .collect();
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
