//! The numbers of the paper's Section 5 (and of issue #2's acceptance list), asserted on the
//! JSON report of `swc check`, through the real binary: exit codes, stdout/stderr, JSON keys.

use crate::common;

use serde_json::Value;

use common::swc;

fn check_json(spec: &str) -> Value {
    let (code, out, err) = swc(&["check", "--json", spec]);
    assert_eq!(code, 0, "{err}");
    serde_json::from_str(&out).expect("valid JSON")
}

fn close(v: &Value, key: &str, expected: f64, tol: f64) {
    let x = v[key]
        .as_f64()
        .unwrap_or_else(|| panic!("{key} missing in {v}"));
    assert!(
        (x - expected).abs() <= tol,
        "{key} = {x}, expected {expected} ± {tol}"
    );
}

#[test]
fn boost_fine() {
    let v = check_json("specs/boost.sw");
    assert_eq!(v["theorem"], "4.1");
    assert_eq!(v["modes"], 2);
    assert_eq!(v["dimension"], 2);
    let kp = v["kappa_per_mode"].as_array().unwrap();
    assert!((kp[0].as_f64().unwrap() - 0.014215).abs() < 5e-7);
    assert!((kp[1].as_f64().unwrap() - 0.014001).abs() < 5e-7);
    close(&v, "kappa", 0.014001, 5e-7);
    close(&v, "alpha_upper", 1.01269, 5e-6);
    close(&v, "gamma", 1.01269, 5e-6);
    close(&v, "alpha_lower", 0.99998, 5e-6);
    close(&v, "mu", 1.0, 0.0);
    close(&v, "eps_over_eta", 145.17, 0.005);
    close(&v, "epsilon", 0.02566, 5e-6);
    close(&v, "lattice_spacing", 0.00025, 1e-15);
    assert_eq!(v["lattice_shape"], serde_json::json!([1601, 401]));
    assert_eq!(v["lattice_points"], 642_001);
    assert_eq!(v["symbolic_states"], 642_001);
    assert_eq!(v["tau_d"], Value::Null);
    assert!(v["memory_estimate_bytes"].as_u64().unwrap() > 642_001 * 2 * 4);
}

#[test]
fn boost_coarse() {
    let v = check_json("specs/boost_coarse.sw");
    assert_eq!(v["lattice_shape"], serde_json::json!([17, 5]));
    assert_eq!(v["lattice_points"], 85);
    close(&v, "epsilon", 2.566, 5e-4);
}

#[test]
fn dwell() {
    let v = check_json("specs/dwell.sw");
    assert_eq!(v["theorem"], "4.2");
    close(&v, "kappa", 0.25, 1e-12);
    close(&v, "mu", 2f64.sqrt(), 1e-12);
    close(&v, "dwell_bound", 2f64.sqrt().ln() / 0.25, 1e-9);
    close(&v, "tau_d", 2.0, 0.0);
    assert_eq!(v["dwell_steps"], 4);
    close(&v, "eps_over_eta", 47.08, 0.005);
    close(&v, "epsilon", 0.3329, 5e-5);
    assert_eq!(v["lattice_shape"], serde_json::json!([1201, 801]));
    assert_eq!(v["lattice_points"], 962_001);
    assert_eq!(v["symbolic_states"], 7_696_008);
}

/// The paper's stated pairs (ε, η) satisfy the theorem when both are given.
#[test]
fn paper_precisions_are_admissible() {
    let dir = common::temp_dir("paper");
    for (spec, from, to) in [
        (
            "specs/boost.sw",
            "precision eta = 1/(4000*sqrt(2))",
            "precision epsilon = 0.026, eta = 1/(4000*sqrt(2))",
        ),
        (
            "specs/boost_coarse.sw",
            "precision eta = 1/(40*sqrt(2))",
            "precision epsilon = 2.6, eta = 1/(40*sqrt(2))",
        ),
        (
            "specs/dwell.sw",
            "precision eta = 1/(100*sqrt(2))",
            "precision epsilon = 0.34, eta = 1/(100*sqrt(2))",
        ),
    ] {
        let text = std::fs::read_to_string(spec).unwrap().replace(from, to);
        assert!(text.contains(to));
        let path = dir.join(std::path::Path::new(spec).file_name().unwrap());
        std::fs::write(&path, text).unwrap();
        let v = check_json(path.to_str().unwrap());
        assert_eq!(v["eta_given"], true);
        assert_eq!(v["epsilon_given"], true);
    }
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn exit_codes_and_streams() {
    // Accepted: report on stdout, nothing on stderr.
    let (code, out, err) = swc(&["check", "specs/boost_coarse.sw"]);
    assert_eq!(code, 0);
    assert!(out.contains("theorem 4.1"), "{out}");
    assert!(err.is_empty(), "{err}");
    // Rejected: diagnostics on stderr, exit 1.
    let (code, out, err) = swc(&[
        "check",
        "--color",
        "never",
        "tests/cases/time/dwell_too_short.sw",
    ]);
    assert_eq!(code, 1);
    assert!(out.is_empty());
    assert!(
        err.contains("swc::time::dwell_too_short") && err.contains("dwell 1.5"),
        "{err}"
    );
    // Rejected with --json: also a machine-readable error list on stdout.
    let (code, out, _) = swc(&[
        "check",
        "--json",
        "tests/cases/certificate/not_symmetric.sw",
    ]);
    assert_eq!(code, 1);
    let v: Value = serde_json::from_str(&out).unwrap();
    assert_eq!(v["ok"], false);
    assert_eq!(v["errors"][0]["code"], "swc::certificate::not_symmetric");
    assert_eq!(v["errors"][0]["line"], 7);
    // A missing file is rejected input, not a panic.
    let (code, _, err) = swc(&["check", "no/such/file.sw"]);
    assert_eq!(code, 1);
    assert!(err.contains("cannot read"));
    // Usage errors exit 2.
    let (code, _, _) = swc(&["check"]);
    assert_eq!(code, 2);
    let (code, _, _) = swc(&["frobnicate"]);
    assert_eq!(code, 2);
}

/// A closed pipe ends the output quietly (issue 14): `swc check spec | head -c 10` must not
/// panic (exit 101) when stdout or stderr is gone before swc writes.
#[test]
fn a_closed_pipe_is_not_a_panic() {
    use std::process::{Command, Stdio};
    for args in [
        &["check", "specs/boost_coarse.sw"][..],
        &["check", "--json", "specs/boost_coarse.sw"],
        &["check", "tests/cases/syntax/missing_brace.sw"],
        &["check", "--json", "tests/cases/syntax/missing_brace.sw"],
    ] {
        let mut child = Command::new(env!("CARGO_BIN_EXE_swc"))
            .args(args)
            .current_dir(env!("CARGO_MANIFEST_DIR"))
            .stdout(Stdio::piped())
            .stderr(Stdio::piped())
            .spawn()
            .unwrap();
        // Both read ends closed before swc has had time to write.
        drop(child.stdout.take());
        drop(child.stderr.take());
        let status = child.wait().unwrap();
        assert_ne!(status.code(), Some(101), "{args:?} panicked");
        assert!(status.code().is_some(), "{args:?} killed by a signal");
    }
}
