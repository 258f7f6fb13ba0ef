//! Every input a fuzz run reported (`tests/fuzz/TARGET/*`, see its README) replayed through its
//! target's body (`swc::fuzzing`), on stable: none may panic, and none may hang (30 s each, in
//! the unoptimised test build; the slowest takes 0.5 s in release).

use crate::common;

#[test]
fn every_reported_input_runs_cleanly() {
    let root = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/fuzz");
    let mut ran = 0;
    for entry in std::fs::read_dir(&root).unwrap() {
        let dir = entry.unwrap().path();
        if !dir.is_dir() {
            continue;
        }
        let name = dir.file_name().unwrap().to_str().unwrap().to_string();
        let (_, body) = swc::fuzzing::TARGETS
            .iter()
            .find(|(t, _)| *t == name)
            .unwrap_or_else(|| panic!("tests/fuzz/{name}: no such fuzz target"));
        let mut inputs: Vec<_> = std::fs::read_dir(&dir)
            .unwrap()
            .map(|e| e.unwrap().path())
            .collect();
        inputs.sort();
        for input in inputs {
            let data = std::fs::read(&input).unwrap();
            let t = std::time::Instant::now();
            body(&data);
            assert!(
                t.elapsed().as_secs() < 30,
                "{} took {:?}",
                input.display(),
                t.elapsed()
            );
            ran += 1;
        }
    }
    assert!(ran >= 3, "the kept inputs were found ({ran})");
}

/// The fuzz targets are the library's: each fuzz/fuzz_targets file calls the body of its name,
/// and every body has a file (so a regression folder can never name a target that is not run).
#[test]
fn fuzz_targets_and_bodies_agree() {
    let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("fuzz/fuzz_targets");
    let mut files: Vec<String> = std::fs::read_dir(&dir)
        .unwrap()
        .map(|e| {
            let p = e.unwrap().path();
            let text = std::fs::read_to_string(&p).unwrap();
            let name = p.file_stem().unwrap().to_str().unwrap().to_string();
            assert!(
                text.contains(&format!("swc::fuzzing::{name}(data)")),
                "{}: calls swc::fuzzing::{name}",
                p.display()
            );
            name
        })
        .collect();
    files.sort();
    let mut bodies: Vec<String> = swc::fuzzing::TARGETS
        .iter()
        .map(|(t, _)| t.to_string())
        .collect();
    bodies.sort();
    assert_eq!(files, bodies);
}

/// The structured targets (`tree_sizes`, `output_paths`) over a few thousand random inputs on
/// stable, so CI exercises their properties without nightly (the long runs: fuzz/README.md).
#[test]
fn the_structured_targets_hold_on_random_inputs() {
    let mut rng = common::Rng(0x2545_f491_4f6c_dd1d);
    let mut byte = || (rng.next() * 256.0) as u8;
    // Both reach past the first refusal: some inputs are accepted, some refused.
    let (mut loaded, mut refused, mut with_steps) = (0, 0, 0);
    for k in 0..3000 {
        let data: Vec<u8> = (0..(k % 200)).map(|_| byte()).collect();
        swc::fuzzing::tree_sizes(&data);
        let file = swc::fuzzing::tree_sizes_file(&data);
        match swc::emit::tree::decode(&file, 1 << 16) {
            Ok((ctl, trees)) => {
                loaded += 1;
                // Issue 35: files with a target reach the steps tree's painting too.
                if trees.steps.is_some() && ctl.steps.is_some() {
                    with_steps += 1;
                }
            }
            Err(_) => refused += 1,
        }
    }
    assert!(
        loaded > 0 && refused > 0 && with_steps > 0,
        "{loaded} loaded ({with_steps} with a steps tree), {refused} refused"
    );
    let (mut accepted, mut rejected) = (0, 0);
    for k in 0..600 {
        let data: Vec<u8> = (0..(k % 60)).map(|_| byte()).collect();
        match swc::fuzzing::output_paths_verdict(&data) {
            Some(true) => accepted += 1,
            Some(false) => rejected += 1,
            None => {}
        }
    }
    assert!(
        accepted > 0 && rejected > 0,
        "{accepted} accepted, {rejected} refused"
    );
}
