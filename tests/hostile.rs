//! Hostile inputs (issue 14) that are generated rather than kept as golden cases: endless and
//! huge files, a diagnostic past column 65 535, tens of thousands of errors. Each must end in a
//! clear error, quickly, without a panic.

mod common;

use common::swc;

fn temp(name: &str) -> std::path::PathBuf {
    let dir = std::env::temp_dir().join(format!("swc-hostile-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    dir.join(name)
}

#[test]
fn endless_and_huge_files_are_read_only_as_far_as_needed() {
    // /dev/zero as a spec: the 1 MiB limit is enforced while reading.
    let (code, out, err) = swc(&["check", "/dev/zero"]);
    assert_eq!(code, 1);
    assert!(out.is_empty() && err.contains("at most 1 MiB"), "{err}");
    assert!(
        err.len() < 2000,
        "the snippet of a 1 MiB line is not printed"
    );
    // A 20 GiB sparse file with a ctrl.bin header: the header's length is believed, not the size.
    let path = temp("sparse.bin");
    let f = std::fs::File::create(&path).unwrap();
    f.set_len(20 << 30).unwrap();
    let mut head = b"SWCCTRL\0".to_vec();
    head.extend_from_slice(&1u32.to_le_bytes());
    head.extend_from_slice(&1000u64.to_le_bytes());
    std::fs::write(&path, &head).unwrap_or(());
    let f = std::fs::OpenOptions::new().write(true).open(&path).unwrap();
    f.set_len(20 << 30).unwrap();
    drop(f);
    let (code, _, err) = swc(&["info", path.to_str().unwrap()]);
    assert_eq!(code, 1);
    assert!(err.contains("not a valid swc controller"), "{err}");
    let _ = std::fs::remove_file(&path);
    let (code, _, err) = swc(&["info", "/dev/zero"]);
    assert_eq!(code, 1, "{err}");
}

#[test]
fn a_diagnostic_past_column_65535_is_shown_as_a_position() {
    let path = temp("long.sw");
    std::fs::write(&path, format!("{}@\n", " ".repeat(65536))).unwrap();
    for json in [false, true] {
        let mut args = vec!["check", path.to_str().unwrap()];
        if json {
            args.push("--json");
        }
        let (code, out, err) = swc(&args);
        assert_eq!(code, 1, "{err}");
        assert!(
            err.contains(":1:65537") && !err.contains("panicked"),
            "{err}"
        );
        if json {
            let v: serde_json::Value = serde_json::from_str(&out).unwrap();
            assert_eq!(v["errors"][0]["column"], 65537);
        }
    }
}

#[test]
fn thousands_of_errors_are_counted_not_all_rendered() {
    let path = temp("many.sw");
    let mut text = String::from("system s\n");
    for i in 0..24000 {
        text.push_str(&format!("const c{i} = zz{i}\n"));
    }
    std::fs::write(&path, text).unwrap();
    let (code, _, err) = swc(&["check", path.to_str().unwrap()]);
    assert_eq!(code, 1);
    assert_eq!(
        err.matches("swc::name::unknown").count(),
        swc::diag::MAX_RENDERED
    );
    // 24 000 unknown names and the missing statements.
    let (_, json, _) = swc(&["check", path.to_str().unwrap(), "--json"]);
    let v: serde_json::Value = serde_json::from_str(&json).unwrap();
    let total = v["errors"].as_array().unwrap().len();
    assert!(total > 24000, "{total}");
    let line = format!("… and {} more errors", total - swc::diag::MAX_RENDERED);
    assert!(err.contains(&line), "{}", &err[err.len() - 200..]);
}

#[test]
fn simulate_refuses_runs_that_would_not_fit_before_running() {
    let bin = temp("coarse.bin");
    let (code, _, err) = swc(&["synth", "specs/boost_coarse.sw", "-o", bin.to_str().unwrap()]);
    assert_eq!(code, 0, "{err}");
    let b = bin.to_str().unwrap();
    let csv = temp("t.csv");
    for args in [
        vec!["--steps", "18446744073709551615"],
        vec!["--steps", "5", "--dense", "100000000", "-o", csv.to_str().unwrap()],
    ] {
        let mut all = vec!["simulate", "specs/boost_coarse.sw", b, "--from=1.4,5.7"];
        all.extend(args.iter().copied());
        let (code, out, err) = swc(&all);
        assert_eq!(code, 2, "{all:?}: {out}{err}");
        assert!(err.contains("more than the budget"), "{err}");
        assert!(!csv.exists());
    }
}
