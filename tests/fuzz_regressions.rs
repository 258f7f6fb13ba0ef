//! Every input a fuzz run reported (`tests/fuzz/TARGET/*`, see its README) replayed through its
//! target's body (`swc::fuzzing`), on stable: none may panic, and none may hang (30 s each, in
//! the unoptimised test build; the slowest takes 0.5 s in release).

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
