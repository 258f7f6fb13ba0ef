//! `swc synth` on the paper's examples: golden summaries (symbolic states, transitions, winning
//! states and the allowed-mode breakdown) under both semantics, adversarial ⊆ choice, the
//! controller file round trip, and identical output for any thread count.

use crate::common;

use std::path::Path;
use swc::closed_loop::controller::Controller;
use swc::syntax::ast::Semantics;
use swc::{driver, emit, report};

use common::spec;

fn synth(name: &str, semantics: Semantics) -> driver::Synthesis {
    driver::synthesize(&spec(name), Some(semantics), u128::MAX, &mut |_| {}).unwrap()
}

/// The summary without the line of timings.
fn golden(s: &driver::Synthesis) -> String {
    report::synth_text(s, "ctrl.bin")
        .lines()
        .filter(|l| !l.trim_start().starts_with("time"))
        .collect::<Vec<_>>()
        .join("\n")
}

fn subset(adv: &Controller, cho: &Controller) {
    assert_eq!(adv.allowed.states(), cho.allowed.states());
    for (a, c) in adv.allowed.packed().iter().zip(cho.allowed.packed()) {
        assert_eq!(a & !c, 0, "an adversarial move that choice does not allow");
    }
    assert!(adv.winning_states() <= cho.winning_states());
}

#[test]
fn paper_examples_under_both_semantics() {
    for name in ["boost_coarse.sw", "boost.sw", "dwell.sw"] {
        let adv = synth(name, Semantics::Adversarial);
        let cho = synth(name, Semantics::Choice);
        subset(&adv.controller, &cho.controller);
        let text = format!("{}\n\n{}\n", golden(&adv), golden(&cho));
        insta::assert_snapshot!(name.trim_end_matches(".sw"), text);
    }
}

/// The nonlinear examples (issue 10), both semantics: adversarial ⊆ choice.
#[test]
fn nonlinear_examples_under_both_semantics() {
    for name in ["pendulum.sw", "tanks.sw"] {
        let adv = synth(name, Semantics::Adversarial);
        let cho = synth(name, Semantics::Choice);
        subset(&adv.controller, &cho.controller);
        let text = format!("{}\n\n{}\n", golden(&adv), golden(&cho));
        insta::assert_snapshot!(name.trim_end_matches(".sw"), text);
    }
}

/// Reach-avoid (a union of avoid boxes, a target) through the whole pipeline, both semantics:
/// steps to target reported, adversarial ⊆ choice.
#[test]
fn reach_avoid_case_under_both_semantics() {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/cases/ok/reach_avoid.sw");
    let text = std::fs::read_to_string(path).unwrap();
    let run = |sem| driver::synthesize(&text, Some(sem), u128::MAX, &mut |_| {}).unwrap();
    let (adv, cho) = (run(Semantics::Adversarial), run(Semantics::Choice));
    // Winning sets nest; the allowed modes need not (choice may reach in fewer steps, and then
    // keeps only the actions that decrease its own count).
    for s in 0..adv.controller.states() {
        assert!(!adv.controller.is_winning(s) || cho.controller.is_winning(s));
    }
    assert!(
        adv.controller.winning_states() > 4,
        "the target is reachable from outside it"
    );
    let steps = adv.controller.steps.as_ref().unwrap();
    for s in 0..adv.controller.states() {
        assert_eq!(
            adv.controller.is_winning(s),
            steps[s] != swc::closed_loop::controller::UNREACHABLE,
            "state {s}"
        );
    }
    let text = format!("{}\n\n{}\n", golden(&adv), golden(&cho));
    insta::assert_snapshot!("reach_avoid", text);
}

/// Reach-and-stay and recurrence (issue 12): golden summaries under both semantics; the
/// winning sets nest (adversarial ⊆ choice); for the same target, reach-and-stay wins at least
/// the target's invariant part (the safety game with safe = the target) and at most what
/// reach-avoid wins; recurrence wins at most what safety wins.
#[test]
fn objective_examples_under_both_semantics() {
    let winning =
        |c: &Controller| -> Vec<bool> { (0..c.states()).map(|s| c.is_winning(s)).collect() };
    let within = |a: &[bool], b: &[bool], what: &str| {
        assert!(a.iter().zip(b).all(|(x, y)| !x || *y), "{what}");
    };
    for (name, keyword) in [("boost_regulate.sw", "stay"), ("patrol.sw", "recur")] {
        let adv = synth(name, Semantics::Adversarial);
        let cho = synth(name, Semantics::Choice);
        let (wa, wc) = (winning(&adv.controller), winning(&cho.controller));
        within(&wa, &wc, "adversarial ⊆ choice");
        assert!(adv.controller.winning_states() > 0, "{name}: nothing won");
        let text = format!("{}\n\n{}\n", golden(&adv), golden(&cho));
        insta::assert_snapshot!(name.trim_end_matches(".sw"), text);
        let line = spec(name)
            .lines()
            .find(|l| l.starts_with(keyword))
            .unwrap()
            .to_string();
        let target = line.trim_start_matches(keyword).trim().to_string();
        let variant = |replacement: &str| {
            let text = spec(name).replace(&line, replacement);
            let s = driver::synthesize(&text, Some(Semantics::Adversarial), u128::MAX, &mut |_| {})
                .unwrap();
            winning(&s.controller)
        };
        if keyword == "stay" {
            let reach = variant(&format!("reach {target}"));
            within(&wa, &reach, "reach-and-stay ⊆ reach-avoid");
            // The invariant part: safety in the target (the safe line replaced by the target).
            let text = spec(name)
                .replace(&line, "")
                .replace("safe   [1.3, 1.7] x [5.7, 5.8]", &format!("safe {target}"));
            let inv =
                driver::synthesize(&text, Some(Semantics::Adversarial), u128::MAX, &mut |_| {})
                    .unwrap();
            let inv = winning(&inv.controller);
            assert!(inv.iter().any(|&x| x));
            within(&inv, &wa, "the target's invariant part ⊆ reach-and-stay");
            let steps = adv.controller.steps.as_ref().unwrap();
            for (s, &i) in inv.iter().enumerate() {
                assert_eq!(
                    i,
                    steps[s] == 0,
                    "state {s}: 0 steps exactly on the invariant part"
                );
            }
        } else {
            within(&wa, &variant(""), "recurrence ⊆ safety");
        }
    }
}

#[test]
fn controller_file_round_trip() {
    let s = synth("boost_coarse.sw", Semantics::Adversarial);
    let dir = common::temp_dir("synth");
    let path = dir.join("ctrl.bin");
    emit::bin::write(&s.controller, &path).unwrap();
    let back = emit::bin::read(&path).unwrap();
    assert_eq!(back, s.controller);
    assert_eq!(
        back.spec_hash,
        swc::closed_loop::controller::spec_hash(&spec("boost_coarse.sw"))
    );
    std::fs::remove_dir_all(&dir).ok();
}

fn run(args: &[&str], threads: &str) -> (i32, String, String) {
    common::swc_env(args, &[("RAYON_NUM_THREADS", threads)])
}

#[test]
fn cli_output_is_identical_for_any_thread_count() {
    let dir = common::temp_dir("threads");
    let mut files = Vec::new();
    // Both abstractions (`auto` takes the implicit one here), each on 1 and 2 threads.
    for graph in ["auto", "stored"] {
        for threads in ["1", "2"] {
            let path = dir.join(format!("t{threads}.bin"));
            let (code, out, err) = run(
                &[
                    "synth",
                    "specs/boost.sw",
                    "-o",
                    path.to_str().unwrap(),
                    "--json",
                    "--abstraction",
                    graph,
                ],
                threads,
            );
            assert_eq!(code, 0, "{err}");
            let v: serde_json::Value = serde_json::from_str(&out).unwrap();
            assert_eq!(v["winning_states"], 259_763);
            // Every point of boost's domain is safe: the implicit count (of the transitions
            // leaving safe points) is the whole graph's.
            assert_eq!(v["transitions"], 1_163_237);
            assert_eq!(v["symbolic_states"], 642_001);
            assert_eq!(v["semantics"], "adversarial");
            assert_eq!(
                v["abstraction"],
                if graph == "auto" {
                    "implicit"
                } else {
                    "stored"
                }
            );
            assert_eq!(
                v["stage_seconds"]["abstract"].as_f64().is_some(),
                graph == "stored"
            );
            files.push(std::fs::read(&path).unwrap());
        }
    }
    assert!(files.iter().all(|f| *f == files[0]));
    // `swc info` reads it back.
    let (code, out, _) = run(&["info", dir.join("t1.bin").to_str().unwrap()], "2");
    assert_eq!(code, 0);
    assert!(out.contains("winning states   259 763"), "{out}");
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn cli_rejects_what_it_cannot_do() {
    // The memory guard points at the precision and says what to change.
    let (code, _, err) = run(
        &[
            "synth",
            "--color",
            "never",
            "specs/dwell.sw",
            "-o",
            "/tmp/never.bin",
            "--max-memory",
            "10M",
        ],
        "2",
    );
    assert_eq!(code, 1);
    assert!(
        err.contains("swc::lattice::memory_budget") && err.contains("--max-memory"),
        "{err}"
    );
    assert!(!Path::new("/tmp/never.bin").exists());
    // A corrupted controller is refused by `swc info`, not a panic.
    let dir = common::temp_dir("corrupt");
    let path = dir.join("c.bin");
    let (code, _, _) = run(
        &[
            "synth",
            "specs/boost_coarse.sw",
            "-o",
            path.to_str().unwrap(),
        ],
        "2",
    );
    assert_eq!(code, 0);
    let mut bytes = std::fs::read(&path).unwrap();
    let mid = bytes.len() / 2;
    bytes[mid] ^= 0x40;
    std::fs::write(&path, &bytes).unwrap();
    let (code, _, err) = run(&["info", path.to_str().unwrap()], "2");
    assert_eq!(code, 1);
    assert!(err.contains("not a valid swc controller"), "{err}");
    // Usage: an unknown format, a bad size, a bad semantics.
    assert_eq!(
        run(&["synth", "specs/boost_coarse.sw", "-o", "x.txt"], "2").0,
        2
    );
    assert_eq!(
        run(
            &[
                "synth",
                "specs/boost_coarse.sw",
                "-o",
                "x.bin",
                "--max-memory",
                "lots"
            ],
            "2"
        )
        .0,
        2
    );
    assert_eq!(
        run(
            &[
                "synth",
                "specs/boost_coarse.sw",
                "-o",
                "x.bin",
                "--semantics",
                "nice"
            ],
            "2"
        )
        .0,
        2
    );
    std::fs::remove_dir_all(&dir).ok();
}

/// Every solver path gives byte-identical ctrl.bin files with 1, 2 and 3 threads (the plain
/// game shares its levels between threads, the builds split work in fixed blocks).
#[test]
fn controllers_are_identical_for_1_2_and_3_threads() {
    for (name, semantics) in [
        ("boost.sw", Semantics::Adversarial),
        ("boost.sw", Semantics::Choice),
        ("dwell.sw", Semantics::Adversarial),
        ("dwell.sw", Semantics::Choice),
    ] {
        let text = spec(name);
        let bytes: Vec<Vec<u8>> = [1, 2, 3]
            .iter()
            .map(|&threads| {
                let pool = rayon::ThreadPoolBuilder::new()
                    .num_threads(threads)
                    .build()
                    .unwrap();
                pool.install(|| {
                    let s =
                        driver::synthesize(&text, Some(semantics), u128::MAX, &mut |_| {}).unwrap();
                    emit::bin::encode(&s.controller)
                })
            })
            .collect();
        assert_eq!(bytes[0], bytes[1], "{name} {semantics:?}: 1 and 2 threads");
        assert_eq!(bytes[0], bytes[2], "{name} {semantics:?}: 1 and 3 threads");
    }
}

/// `--threads N` (issue 35, item 3): the same controller for 1 and 3 threads on a nonlinear spec
/// (whose tubes and κ proofs run in parallel too), each beside a different RAYON_NUM_THREADS,
/// and 0 refused before any work.
#[test]
fn threads_option_gives_the_same_controller() {
    let dir = common::temp_dir("threads_option");
    let mut files = Vec::new();
    for (threads, env) in [("1", "2"), ("3", "1")] {
        let path = dir.join(format!("t{threads}.bin"));
        let (code, _, err) = run(
            &[
                "synth",
                "specs/pendulum.sw",
                "-o",
                path.to_str().unwrap(),
                "--threads",
                threads,
            ],
            env,
        );
        assert_eq!(code, 0, "{err}");
        files.push(std::fs::read(&path).unwrap());
    }
    assert_eq!(files[0], files[1]);
    let (code, _, err) = common::swc(&["--threads", "0", "check", "specs/boost.sw"]);
    assert_eq!(code, 2, "{err}");
    assert!(err.contains("0 is not in 1..=1024"), "{err}");
    std::fs::remove_dir_all(&dir).ok();
}

/// Issue 35, item 5: `--abstraction-cache FILE` reads a saved abstraction instead of building
/// it when only what the abstraction does not depend on changed (here the avoid set and the
/// semantics), and rebuilds over the file when the lattice changed or the file is damaged —
/// the controller byte-identical to one synthesized without the cache every time.
#[test]
fn abstraction_cache_is_reused_only_for_the_same_abstraction() {
    let dir = common::temp_dir("abstraction-cache");
    let cache = dir.join("p.abs");
    let spec = |name: &str, text: &str| {
        let p = dir.join(name);
        std::fs::write(&p, text).unwrap();
        p
    };
    let base = common::spec("pendulum.sw");
    let other_sets = base.replace(
        "avoid  [-0.25, 0.25] x [-0.6, 0.6]",
        "avoid  [-0.2, 0.3] x [-0.5, 0.6]",
    );
    let other_lattice = base.replace("precision epsilon = 0.15", "precision epsilon = 0.2");
    assert!(other_sets != base && other_lattice != base);
    let fresh = |path: &Path, extra: &[&str]| -> Vec<u8> {
        let out = dir.join("fresh.bin");
        let mut args = vec!["synth", path.to_str().unwrap(), "-o", out.to_str().unwrap()];
        args.extend_from_slice(extra);
        let (code, _, err) = common::swc(&args);
        assert_eq!(code, 0, "{err}");
        std::fs::read(&out).unwrap()
    };
    let cached = |path: &Path, extra: &[&str], want: &str| -> Vec<u8> {
        let out = dir.join("cached.bin");
        let mut args = vec![
            "synth",
            path.to_str().unwrap(),
            "-o",
            out.to_str().unwrap(),
            "--abstraction-cache",
            cache.to_str().unwrap(),
        ];
        args.extend_from_slice(extra);
        let (code, stdout, err) = common::swc(&args);
        assert_eq!(code, 0, "{err}");
        let line = stdout
            .lines()
            .find(|l| l.contains("abstraction cache"))
            .unwrap_or_else(|| panic!("no cache line in {stdout}"));
        assert!(line.contains(want), "want `{want}`: {line}");
        std::fs::read(&out).unwrap()
    };
    let a = spec("a.sw", &base);
    let b = spec("b.sw", &other_sets);
    let c = spec("c.sw", &other_lattice);
    assert_eq!(
        cached(&a, &[], "built, and saved to the file"),
        fresh(&a, &[])
    );
    assert_eq!(cached(&a, &[], "read from the file"), fresh(&a, &[]));
    assert_eq!(cached(&b, &[], "read from the file"), fresh(&b, &[]));
    let choice = ["--semantics", "choice"];
    assert_eq!(
        cached(&b, &choice, "read from the file"),
        fresh(&b, &choice)
    );
    assert_eq!(cached(&c, &[], "its key differs"), fresh(&c, &[]));
    assert_eq!(cached(&c, &[], "read from the file"), fresh(&c, &[]));
    // A damaged file is caught and rebuilt over: a successor flipped (here the rows' check
    // sees it), the checksum itself flipped.
    for (back, want) in [(1000, "which was not used"), (1, "the file is damaged")] {
        let mut bytes = std::fs::read(&cache).unwrap();
        let at = bytes.len() - back;
        bytes[at] ^= 1;
        std::fs::write(&cache, &bytes).unwrap();
        assert_eq!(cached(&c, &[], want), fresh(&c, &[]));
    }
    // The cache may not be the spec or an output.
    let (code, _, err) = common::swc(&[
        "synth",
        a.to_str().unwrap(),
        "-o",
        dir.join("x.bin").to_str().unwrap(),
        "--abstraction-cache",
        a.to_str().unwrap(),
    ]);
    assert_eq!(code, 1);
    assert!(!err.is_empty());
    assert_eq!(
        std::fs::read_to_string(&a).unwrap(),
        base,
        "the spec was overwritten"
    );
    // An implicit abstraction stores nothing: the cache is left alone, and says so.
    let (code, out, err) = common::swc(&[
        "synth",
        "specs/boost.sw",
        "-o",
        dir.join("x.bin").to_str().unwrap(),
        "--abstraction-cache",
        dir.join("boost.abs").to_str().unwrap(),
    ]);
    assert_eq!(code, 0, "{err}");
    assert!(out.contains("unused: the implicit abstraction"), "{out}");
    assert!(!dir.join("boost.abs").exists());
    std::fs::remove_dir_all(&dir).ok();
}
