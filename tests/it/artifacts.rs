//! Artifact formats of `swc synth -o …`: several at once, by extension; JSON and CSV list exactly
//! the winning states; DOT lists every transition and refuses large models.

use crate::common;

use common::swc as run;

#[test]
fn several_formats_at_once() {
    let dir = common::temp_dir("art");
    let f = |name: &str| dir.join(name).to_str().unwrap().to_string();
    let (code, _, err) = run(&[
        "synth",
        "specs/boost_coarse.sw",
        "-o",
        &f("c.bin"),
        "-o",
        &f("c.json"),
        "-o",
        &f("c.csv"),
        "-o",
        &f("c.dot"),
    ]);
    assert_eq!(code, 0, "{err}");
    let ctl = swc::emit::bin::read(&dir.join("c.bin")).unwrap();
    let winning = ctl.winning_states();
    // CSV: header + one row per winning state, coordinates first.
    let csv = std::fs::read_to_string(dir.join("c.csv")).unwrap();
    let mut lines = csv.lines();
    assert_eq!(lines.next(), Some("i_l,v,allowed"));
    assert_eq!(lines.count(), winning);
    assert!(csv.contains("\n1.55,5.7,"), "{csv}");
    // JSON: the header and the same states.
    let json: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.join("c.json")).unwrap()).unwrap();
    assert_eq!(json["format"], "swc-controller");
    assert_eq!(json["winning_states"], winning);
    assert_eq!(json["states"].as_array().unwrap().len(), winning);
    assert_eq!(json["lattice"]["shape"], serde_json::json!([17, 5]));
    assert!(
        json["guaranteed"]["stays_in"][0]["lo"][0]
            .as_f64()
            .is_some()
    );
    // DOT: every transition, edges colored by mode.
    let dot = std::fs::read_to_string(dir.join("c.dot")).unwrap();
    assert!(dot.starts_with("digraph"));
    assert_eq!(dot.matches(" -> ").count(), 217);
    assert!(dot.contains("color=red") && dot.contains("color=blue"));
    // Large models are refused for DOT; unknown extensions are usage errors.
    let (code, _, err) = run(&["synth", "specs/boost.sw", "-o", &f("big.dot")]);
    assert_eq!(code, 1);
    assert!(err.contains("limited to 2000"), "{err}");
    assert_eq!(
        run(&["synth", "specs/boost_coarse.sw", "-o", &f("x.txt")]).0,
        2
    );
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn dwell_csv_has_mode_and_counter() {
    let text = std::fs::read_to_string(format!("{}/specs/dwell.sw", env!("CARGO_MANIFEST_DIR")))
        .unwrap()
        .replace(
            "precision eta = 1/(100*sqrt(2))",
            "precision eta = 1/(4*sqrt(2))",
        );
    let s = swc::driver::synthesize(&text, None, u128::MAX, &mut |_| {}).unwrap();
    let csv = swc::emit::table::csv(&s.controller);
    assert!(csv.starts_with("x1,x2,current_mode,counter,allowed\n"));
    assert_eq!(csv.lines().count() - 1, s.controller.winning_states());
    // Before the dwell time has elapsed only the current mode is allowed.
    for line in csv.lines().skip(1) {
        let cols: Vec<&str> = line.split(',').collect();
        if cols[3] != "3" {
            assert_eq!(cols[4], cols[2], "{line}");
        }
    }
}
