//! No input may panic: mutated example specs (byte edits, truncations, duplicated and dropped
//! lines) go through the whole `check` path — decode, parse, lower, certify, and the rendering
//! of the report or of the diagnostics.

use proptest::prelude::*;
use swc::{diag, driver, report};

fn examples() -> Vec<Vec<u8>> {
    let root = std::path::Path::new(env!("CARGO_MANIFEST_DIR"));
    let mut out = Vec::new();
    for dir in ["specs", "tests/cases/ok"] {
        for f in std::fs::read_dir(root.join(dir)).unwrap() {
            let p = f.unwrap().path();
            // Certificate search specs are left out: each check would run an SDP search, and the
            // mutations exercise the parser and checker, not the solver.
            let text = std::fs::read(&p).unwrap();
            if p.extension().is_some_and(|e| e == "sw")
                && !String::from_utf8_lossy(&text).contains("quadratic auto")
            {
                out.push(text);
            }
        }
    }
    out.sort();
    out
}

/// The whole `swc check` path on arbitrary bytes; returns whether the spec was accepted.
fn check_path(bytes: &[u8]) -> bool {
    let (src, result) = match driver::decode("mutant.sw", bytes) {
        Ok(s) if driver::is_uncertified(&s.text) => {
            // The abstraction on cells: its report, no NaN.
            match driver::check_cover(&s.text) {
                Ok(c) => {
                    let text = report::cover_text(&c);
                    assert!(!text.contains("NaN"), "NaN in an accepted report:\n{text}");
                    return true;
                }
                Err(e) => (s, Err(e)),
            }
        }
        Ok(s) => {
            let r = driver::check(&s.text);
            (s, r)
        }
        Err((s, e)) => (s, Err(e)),
    };
    match result {
        Ok(c) => {
            let text = report::text(&c);
            let json = report::json(&c);
            assert!(!text.contains("NaN"), "NaN in an accepted report:\n{text}");
            assert!(
                json["eta"]
                    .as_f64()
                    .is_some_and(|x| x > 0.0 && x.is_finite())
            );
            true
        }
        Err(errors) => {
            assert!(!errors.is_empty());
            let shown = diag::render(&errors, &src.name, &src.text, false, 80);
            assert!(!shown.is_empty());
            for e in &errors {
                let span = e.span();
                assert!(
                    span.start <= span.end && span.end as usize <= src.text.len(),
                    "span {span:?} outside a {}-byte source: {e:?}",
                    src.text.len()
                );
            }
            false
        }
    }
}

#[derive(Debug, Clone)]
enum Mutation {
    /// Replace the byte at a position (taken modulo the length).
    Set(usize, u8),
    Insert(usize, u8),
    Delete(usize),
    Truncate(usize),
    DuplicateLine(usize),
    DropLine(usize),
    /// Insert a fragment of the language at a position.
    Splice(usize, &'static str),
}

const FRAGMENTS: &[&str] = &[
    "(",
    ")",
    "[",
    "]",
    "{",
    "}",
    ",",
    "|",
    "x",
    "-",
    "^",
    "/0",
    "1e999",
    "0",
    "-1",
    "nan",
    "\n",
    "mode 1 { der x = -x }",
    "dwell 0.3",
    "eta = 1e-12",
    "M[9] = [[1]]",
    "ε",
    "//",
    "sqrt(-1)",
    "kappa = 99",
    "reach [0, 0] x [0, 0]",
    "avoid [1e300, 1e301] x [0, 1]",
    "precision eta = 1e-9",
    "precision epsilon = 1e300",
    "sampling 1e-300",
    "1e-320",
];

fn mutation() -> impl Strategy<Value = Mutation> {
    prop_oneof![
        (any::<usize>(), any::<u8>()).prop_map(|(i, b)| Mutation::Set(i, b)),
        (any::<usize>(), any::<u8>()).prop_map(|(i, b)| Mutation::Insert(i, b)),
        any::<usize>().prop_map(Mutation::Delete),
        any::<usize>().prop_map(Mutation::Truncate),
        any::<usize>().prop_map(Mutation::DuplicateLine),
        any::<usize>().prop_map(Mutation::DropLine),
        (any::<usize>(), prop::sample::select(FRAGMENTS)).prop_map(|(i, f)| Mutation::Splice(i, f)),
    ]
}

fn apply(mut s: Vec<u8>, m: &Mutation) -> Vec<u8> {
    let len = s.len().max(1);
    match *m {
        Mutation::Set(i, b) => {
            if !s.is_empty() {
                let i = i % s.len();
                s[i] = b;
            }
        }
        Mutation::Insert(i, b) => s.insert(i % (s.len() + 1), b),
        Mutation::Delete(i) => {
            if !s.is_empty() {
                s.remove(i % len);
            }
        }
        Mutation::Truncate(i) => s.truncate(i % len),
        Mutation::DuplicateLine(i) | Mutation::DropLine(i) => {
            let mut lines: Vec<Vec<u8>> = s.split(|&b| b == b'\n').map(<[u8]>::to_vec).collect();
            let k = i % lines.len();
            if matches!(m, Mutation::DuplicateLine(_)) {
                let line = lines[k].clone();
                lines.insert(k, line);
            } else {
                lines.remove(k);
            }
            s = lines.join(&b'\n');
        }
        Mutation::Splice(i, f) => {
            let i = i % (s.len() + 1);
            s.splice(i..i, f.bytes());
        }
    }
    s
}

#[test]
fn examples_are_accepted() {
    for e in examples() {
        assert!(check_path(&e), "{}", String::from_utf8_lossy(&e));
    }
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 3000, ..ProptestConfig::default() })]
    #[test]
    fn mutated_specs_never_panic(
        which in any::<usize>(),
        mutations in prop::collection::vec(mutation(), 1..6),
    ) {
        let examples = examples();
        let mut s = examples[which % examples.len()].clone();
        for m in &mutations {
            s = apply(s, m);
        }
        check_path(&s);
    }
}
