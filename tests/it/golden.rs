//! Golden tests: every `specs/*.sw` and every `tests/cases/**/*.sw` is a case. Its output —
//! the `swc check` report, or the rendered diagnostics without colour at width 80 — is a
//! snapshot under `tests/it/snapshots/`, reviewed like code. A new spec file gets a new snapshot
//! (`cargo insta review`); in CI a missing or changed snapshot fails.

use std::path::Path;
use swc::{diag, driver, report};

/// The golden text of one spec file.
fn golden(path: &Path) -> String {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let name = path
        .strip_prefix(root)
        .unwrap_or(path)
        .display()
        .to_string();
    let bytes = std::fs::read(path).expect("reading the case");
    let (src, result) = match driver::decode(&name, &bytes) {
        Ok(src) => {
            // A spec without a certificate: the abstraction on cells' report.
            let r = if driver::is_uncertified(&src.text) {
                driver::check_cover(&src.text).map(|c| report::cover_text(&c))
            } else {
                driver::check(&src.text).map(|c| report::text(&c))
            };
            (src, r)
        }
        Err((src, errors)) => (src, Err(errors)),
    };
    match result {
        Ok(text) => format!("== {name}: accepted\n{}", without_time(&text)),
        Err(errors) => format!(
            "== {name}: rejected ({} diagnostic{})\n{}",
            errors.len(),
            if errors.len() == 1 { "" } else { "s" },
            diag::render(&errors, &name, &src.text, false, 80)
        ),
    }
}

/// The certificate search's wall time is the one line that differs between runs: kept, with
/// the seconds replaced by `…`.
fn without_time(report: &str) -> String {
    report
        .lines()
        .map(|l| match l.find(" SDPs in ") {
            Some(i) if l.trim_start().starts_with("search:") => format!("{} SDPs in … s", &l[..i]),
            _ => l.to_string(),
        })
        .collect::<Vec<_>>()
        .join("\n")
        + if report.ends_with('\n') { "\n" } else { "" }
}

/// Specs that ask for certificate search (`auto`) have one golden output per build: found
/// certificates with the `sdp` feature, the "not available" diagnostic without it.
#[test]
fn specs() {
    insta::glob!("../../specs", "*.sw", |path| {
        if uses_search(path) {
            let name = if cfg!(feature = "sdp") {
                "specs_sdp"
            } else {
                "specs_nosdp"
            };
            insta::assert_snapshot!(name, golden(path));
        } else {
            insta::assert_snapshot!(golden(path));
        }
    });
}

fn uses_search(path: &Path) -> bool {
    std::fs::read_to_string(path).is_ok_and(|t| t.contains("quadratic auto"))
}

#[test]
fn cases() {
    insta::glob!("../cases", "**/*.sw", |path| {
        if uses_search(path) {
            let name = if cfg!(feature = "sdp") {
                "cases_sdp"
            } else {
                "cases_nosdp"
            };
            insta::assert_snapshot!(name, golden(path));
        } else {
            insta::assert_snapshot!(golden(path));
        }
    });
}

/// Every bad-input case is rejected and every `ok/` case accepted: the snapshots could not hide
/// a case that silently changed sides.
#[test]
fn cases_land_on_the_side_their_folder_says() {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/cases");
    let mut seen = 0;
    for folder in std::fs::read_dir(&dir).unwrap() {
        let folder = folder.unwrap().path();
        let ok = folder.file_name().unwrap() == "ok";
        for f in std::fs::read_dir(&folder).unwrap() {
            let f = f.unwrap().path();
            // Whether `auto` is accepted depends on the build; both outputs are snapshots.
            if uses_search(&f) {
                continue;
            }
            let text = golden(&f);
            assert_eq!(
                text.contains(": accepted\n"),
                ok,
                "{}:\n{text}",
                f.display()
            );
            seen += 1;
        }
    }
    assert!(seen >= 40, "only {seen} cases");
}
