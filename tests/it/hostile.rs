//! Hostile inputs (issue 14) that are generated rather than kept as golden cases: endless and
//! huge files, a diagnostic past column 65 535, tens of thousands of errors. Each must end in a
//! clear error, quickly, without a panic.

use crate::common;

use common::swc;

fn temp(name: &str) -> std::path::PathBuf {
    common::temp_dir("hostile").join(name)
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
    let (code, _, err) = swc(&[
        "synth",
        "specs/boost_coarse.sw",
        "-o",
        bin.to_str().unwrap(),
    ]);
    assert_eq!(code, 0, "{err}");
    let b = bin.to_str().unwrap();
    let csv = temp("t.csv");
    for args in [
        vec!["--steps", "18446744073709551615"],
        vec![
            "--steps",
            "5",
            "--dense",
            "100000000",
            "-o",
            csv.to_str().unwrap(),
        ],
    ] {
        let mut all = vec!["simulate", "specs/boost_coarse.sw", b, "--from=1.4,5.7"];
        all.extend(args.iter().copied());
        let (code, out, err) = swc(&all);
        assert_eq!(code, 2, "{all:?}: {out}{err}");
        assert!(err.contains("more than the budget"), "{err}");
        assert!(!csv.exists());
    }
}

#[cfg(unix)]
#[test]
fn outputs_never_replace_what_is_not_a_regular_file() {
    use std::os::unix::fs::FileTypeExt;
    let dir = temp("files");
    std::fs::create_dir_all(&dir).unwrap();
    // A device is written through, not replaced.
    let (code, _, err) = swc(&[
        "synth",
        "specs/boost_coarse.sw",
        "-o",
        "/dev/null",
        "--format",
        "bin",
    ]);
    assert_eq!(code, 0, "{err}");
    assert!(
        std::fs::metadata("/dev/null")
            .unwrap()
            .file_type()
            .is_char_device()
    );
    // A symlink is followed: its target is replaced, the link stays.
    let real = dir.join("real.bin");
    let link = dir.join("link.bin");
    std::fs::write(&real, b"old").unwrap();
    std::os::unix::fs::symlink(&real, &link).unwrap();
    let (code, _, err) = swc(&[
        "synth",
        "specs/boost_coarse.sw",
        "-o",
        link.to_str().unwrap(),
    ]);
    assert_eq!(code, 0, "{err}");
    assert!(
        std::fs::symlink_metadata(&link)
            .unwrap()
            .file_type()
            .is_symlink()
    );
    assert!(swc::emit::bin::read(&real).is_ok());
    // A FIFO is written through to its reader.
    let fifo = dir.join("pipe.json");
    let status = std::process::Command::new("mkfifo").arg(&fifo).status();
    if status.is_ok_and(|s| s.success()) {
        let f = fifo.clone();
        let reader = std::thread::spawn(move || std::fs::read_to_string(f).unwrap());
        let (code, _, err) = swc(&[
            "synth",
            "specs/boost_coarse.sw",
            "-o",
            fifo.to_str().unwrap(),
        ]);
        assert_eq!(code, 0, "{err}");
        let text = reader.join().unwrap();
        assert!(
            text.contains("\"allowed\"") || text.contains("\"states\""),
            "{text:.200}"
        );
        assert!(std::fs::metadata(&fifo).unwrap().file_type().is_fifo());
    }
    // A directory is an error and stays a directory.
    let sub = dir.join("sub.bin");
    std::fs::create_dir_all(&sub).unwrap();
    let (code, _, _) = swc(&[
        "synth",
        "specs/boost_coarse.sw",
        "-o",
        sub.to_str().unwrap(),
    ]);
    assert_eq!(code, 1);
    assert!(sub.is_dir());
    // Temporary names are not predictable, and an existing file is never opened for them: two
    // writes leave only the target.
    let target = dir.join("x.csv");
    swc::emit::write_atomic(&target, b"1").unwrap();
    swc::emit::write_atomic(&target, b"2").unwrap();
    let names: Vec<String> = std::fs::read_dir(&dir)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .filter(|n| n.contains("x.csv"))
        .collect();
    assert_eq!(names, vec!["x.csv".to_string()]);
    assert_eq!(std::fs::read(&target).unwrap(), b"2");
}

#[test]
fn what_the_check_can_refuse_is_refused_before_synthesis() {
    let bin = temp("big.bin");
    let dot = temp("big.dot");
    let (code, _, err) = swc(&[
        "synth",
        "specs/dwell.sw",
        "-o",
        bin.to_str().unwrap(),
        "-o",
        dot.to_str().unwrap(),
    ]);
    assert_eq!(code, 1);
    assert!(err.contains("DOT output is limited"), "{err}");
    assert!(!bin.exists() && !dot.exists(), "nothing written");
}

/// `verify` and `simulate` trust nothing in the file but its bytes: a field changed (with the
/// checksum recomputed, so the file is well-formed) is caught, field by field.
#[test]
fn verify_compares_every_header_field_with_the_spec() {
    let spec = "specs/boost_coarse.sw";
    let good = temp("good.bin");
    let (code, _, err) = swc(&["synth", spec, "-o", good.to_str().unwrap()]);
    assert_eq!(code, 0, "{err}");
    let ctl = swc::emit::bin::read(&good).unwrap();
    type Edit = fn(&mut swc::closed_loop::controller::Controller);
    let edits: [(&str, Edit); 8] = [
        ("spacing", |c| c.spacing /= 2.0),
        ("τs", |c| c.tau_s *= 2.0),
        ("ε", |c| c.epsilon *= 1000.0),
        ("η", |c| c.eta *= 1.0 + 1e-12),
        ("modes", |c| c.mode_names[0] = "other".into()),
        ("state variables", |c| c.state_names[1] = "renamed".into()),
        ("system name", |c| c.system = "another".into()),
        ("lattice", |c| c.lo[0] += 1),
    ];
    for (field, edit) in edits {
        let mut bad = ctl.clone();
        edit(&mut bad);
        let path = temp("bad.bin");
        swc::emit::bin::write(&bad, &path).unwrap();
        for cmd in ["verify", "simulate"] {
            let mut args = vec![cmd, spec, path.to_str().unwrap()];
            if cmd == "simulate" {
                args.push("--from=1.4,5.7");
            }
            let (code, _, err) = swc(&args);
            assert_eq!(code, 1, "{field} {cmd}: {err}");
            assert!(
                err.contains("not this spec's controller") && err.contains(field),
                "{field}: {err}"
            );
        }
    }
    // A safety controller carrying the hash of the reach-avoid spec it was derived from.
    let reach = std::fs::read_to_string("tests/cases/ok/reach_avoid.sw").unwrap();
    let safety: String = reach
        .lines()
        .filter(|l| !l.starts_with("reach"))
        .map(|l| format!("{l}\n"))
        .collect();
    let sp = temp("safety.sw");
    std::fs::write(&sp, &safety).unwrap();
    let bin = temp("safety.bin");
    let (code, _, err) = swc(&["synth", sp.to_str().unwrap(), "-o", bin.to_str().unwrap()]);
    assert_eq!(code, 0, "{err}");
    let mut c = swc::emit::bin::read(&bin).unwrap();
    c.spec_hash = swc::closed_loop::controller::spec_hash(&reach);
    swc::emit::bin::write(&c, &bin).unwrap();
    let (code, _, err) = swc(&[
        "verify",
        "tests/cases/ok/reach_avoid.sw",
        bin.to_str().unwrap(),
    ]);
    assert_eq!(code, 1, "{err}");
    assert!(err.contains("the problem is safety"), "{err}");
}

#[test]
fn messages_name_the_real_cause() {
    let (code, _, err) = swc(&[
        "synth",
        "specs/boost_coarse.sw",
        "-o",
        "x.xml",
        "--format",
        "xml",
    ]);
    assert_eq!(code, 2);
    assert!(err.contains("unknown format `xml` (--format)"), "{err}");
    // verify with its arguments swapped.
    let bin = temp("swap.bin");
    let (code, _, err) = swc(&[
        "synth",
        "specs/boost_coarse.sw",
        "-o",
        bin.to_str().unwrap(),
    ]);
    assert_eq!(code, 0, "{err}");
    let (code, _, err) = swc(&["verify", bin.to_str().unwrap(), "specs/boost_coarse.sw"]);
    assert_eq!(code, 2);
    assert!(err.contains("is a controller file, not a spec"), "{err}");
    // A trajectory with a NaN row is refused by `plot`.
    let csv = temp("nan.csv");
    let (code, _, err) = swc(&[
        "simulate",
        "specs/boost_coarse.sw",
        bin.to_str().unwrap(),
        "--from=1.45,5.77",
        "--steps",
        "3",
        "-o",
        csv.to_str().unwrap(),
    ]);
    assert_eq!(code, 0, "{err}");
    let text = std::fs::read_to_string(&csv).unwrap();
    let mut lines: Vec<String> = text.lines().map(String::from).collect();
    let cols: Vec<String> = lines[2].split(',').map(String::from).collect();
    lines[2] = std::iter::once(cols[0].clone())
        .chain(std::iter::once("NaN".to_string()))
        .chain(cols[2..].iter().cloned())
        .collect::<Vec<_>>()
        .join(",");
    std::fs::write(&csv, lines.join("\n") + "\n").unwrap();
    let png = temp("nan.png");
    let (code, _, err) = swc(&[
        "plot",
        bin.to_str().unwrap(),
        "-o",
        png.to_str().unwrap(),
        "--trajectory",
        csv.to_str().unwrap(),
    ]);
    assert_eq!(code, 1, "{err}");
    assert!(err.contains("not a finite number"), "{err}");
}

/// `simulate --mode` names the current mode at the start; where the controller does not allow
/// it, the run says which mode it applied instead (it used to be silent).
#[test]
fn simulate_says_when_the_requested_mode_is_not_allowed() {
    let bin = temp("mode.bin");
    let (code, _, err) = swc(&[
        "synth",
        "specs/boost_coarse.sw",
        "-o",
        bin.to_str().unwrap(),
    ]);
    assert_eq!(code, 0, "{err}");
    let run = |mode: &str| {
        swc(&[
            "simulate",
            "specs/boost_coarse.sw",
            bin.to_str().unwrap(),
            "--from=1.31,5.79",
            "--mode",
            mode,
            "--steps",
            "3",
        ])
    };
    let (code, out, err) = run("2");
    assert_eq!(code, 0, "{err}");
    assert!(
        out.contains("mode `2` (--mode) is not allowed at the start"),
        "{out}"
    );
    let (code, out, _) = run("1");
    assert_eq!(code, 0);
    assert!(!out.contains("not allowed at the start"), "{out}");
}

/// Ctrl-C while the artifacts are written (issue 14, 2nd section): the process exits with 130
/// and leaves no temporary file; the final name holds nothing or the complete file, never a
/// part. Interrupts at 12 moments spread over a whole run, measured first. And (issue 27) the
/// outputs of one command land together: over the previous run's files, either all are still
/// the old ones or all are new.
#[test]
fn an_interrupt_leaves_no_temporary_file() {
    use std::process::{Command, Stdio};
    use std::time::{Duration, Instant};
    let dir = temp("interrupt");
    std::fs::create_dir_all(&dir).unwrap();
    let spec = format!("{}/specs/boost.sw", env!("CARGO_MANIFEST_DIR"));
    let run = |out: &std::path::Path| {
        Command::new(env!("CARGO_BIN_EXE_swc"))
            .args(["synth", &spec, "-o"])
            .arg(out.join("ctrl.csv"))
            .arg("-o")
            .arg(out.join("ctrl.json"))
            .stdout(Stdio::null())
            .stderr(Stdio::piped())
            .spawn()
            .unwrap()
    };
    let full = dir.join("full");
    std::fs::create_dir_all(&full).unwrap();
    let t0 = Instant::now();
    assert!(run(&full).wait().unwrap().success());
    let total = t0.elapsed();
    let sizes: Vec<u64> = ["ctrl.csv", "ctrl.json"]
        .iter()
        .map(|f| std::fs::metadata(full.join(f)).unwrap().len())
        .collect();
    let mut interrupted = 0;
    for k in 1..=12u32 {
        let out = dir.join(format!("k{k}"));
        std::fs::create_dir_all(&out).unwrap();
        for f in ["ctrl.csv", "ctrl.json"] {
            std::fs::write(out.join(f), b"old").unwrap();
        }
        let mut child = run(&out);
        std::thread::sleep(total * k / 12 - Duration::from_millis(5).min(total * k / 12));
        let _ = Command::new("kill")
            .args(["-INT", &child.id().to_string()])
            .status();
        let status = child.wait().unwrap();
        if !status.success() {
            assert_eq!(status.code(), Some(130), "interrupt {k}: {status:?}");
            interrupted += 1;
        }
        let mut old = 0;
        for entry in std::fs::read_dir(&out).unwrap() {
            let name = entry.unwrap().file_name().into_string().unwrap();
            assert!(!name.ends_with(".tmp"), "interrupt {k}: left {name}");
            let i = ["ctrl.csv", "ctrl.json"]
                .iter()
                .position(|f| *f == name)
                .unwrap();
            let len = std::fs::metadata(out.join(&name)).unwrap().len();
            if len == 3 {
                old += 1;
            } else {
                assert_eq!(len, sizes[i], "interrupt {k}: {name} is partial");
            }
        }
        assert!(
            old == 0 || old == 2,
            "interrupt {k}: one old file beside a new one"
        );
    }
    assert!(
        interrupted >= 6,
        "only {interrupted} of 12 runs were interrupted"
    );
    std::fs::remove_dir_all(&dir).ok();
}

/// The memory guard counts the text artifacts built in memory (issue 14, 1st section): SCOTS
/// files of 4.5 million states (about 85 MB of text) do not fit 100 MB beside the 30 MiB
/// abstraction and are refused before synthesis; JSON and CSV are streamed and need nothing; the
/// trees' worst case is counted.
#[test]
fn the_memory_guard_counts_the_artifacts() {
    let spec = temp("dwell5000.sw");
    std::fs::write(
        &spec,
        "system t\nstate x, y\nmode 1 { A = [[-1, 0], [0, -1]]; b = [0.5, 0] }\n\
         mode 2 { A = [[-1, 0], [0, -1]]; b = [-0.5, 0] }\n\
         lyapunov common quadratic { M = [[1, 0], [0, 1]] }\nsampling 0.5\n\
         precision epsilon = 0.5\ndomain [-2, 2] x [-2, 2]\ndwell 5000\n",
    )
    .unwrap();
    let spec = spec.to_str().unwrap();
    let out = temp("guard.scs");
    let (code, _, err) = swc(&[
        "synth",
        spec,
        "--max-memory",
        "100M",
        "-o",
        out.to_str().unwrap(),
    ]);
    assert_eq!(code, 1, "{err}");
    assert!(err.contains("swc::lattice::memory_budget"), "{err}");
    assert!(!out.exists(), "nothing is written when refused");
    // The same budget with streamed outputs (to /dev/null: the guard, not the disk, is tested).
    for format in ["json", "csv"] {
        let (code, _, err) = swc(&[
            "synth",
            spec,
            "--max-memory",
            "100M",
            "-o",
            "/dev/null",
            "--format",
            format,
        ]);
        assert_eq!(code, 0, "{format}: {err}");
    }
    // Trees are known only after synthesis: their worst case (at most one leaf per state, two
    // trees) is counted before it, ~1.1 GiB here, though the trees have a few nodes.
    let tree = temp("guard.tree.json");
    let tree = tree.to_str().unwrap();
    let (code, _, err) = swc(&["synth", spec, "--max-memory", "100M", "-o", tree]);
    assert_eq!(code, 1, "{err}");
    assert!(err.contains("swc::lattice::memory_budget"), "{err}");
    assert!(
        err.contains("requested outputs would need about 1.1 GiB"),
        "{err}"
    );
    let (code, _, err) = swc(&["synth", spec, "--max-memory", "2G", "-o", tree]);
    assert_eq!(code, 0, "{err}");
    assert!(swc(&["info", tree]).0 == 0);
}

/// A writer that keeps what it is given and the largest single write (for the streaming tests).
struct Largest(Vec<u8>, usize);

impl std::io::Write for Largest {
    fn write(&mut self, b: &[u8]) -> std::io::Result<usize> {
        self.1 = self.1.max(b.len());
        self.0.extend_from_slice(b);
        Ok(b.len())
    }
    fn flush(&mut self) -> std::io::Result<()> {
        Ok(())
    }
}

/// JSON and CSV are written state by state: no write is larger than one state's text, and the
/// bytes are those of the whole-document functions.
#[test]
fn json_and_csv_are_streamed() {
    let text = common::spec("dwell.sw").replace(
        "precision eta = 1/(100*sqrt(2))",
        "precision eta = 1/(10*sqrt(2))",
    );
    let s = swc::driver::synthesize(&text, None, u128::MAX, &mut |_| {}).unwrap();
    let (c, ctl) = (&s.certified, &s.controller);
    let mut w = Largest(Vec::new(), 0);
    swc::emit::table::write_csv(ctl, &mut w).unwrap();
    assert_eq!(w.0, swc::emit::table::csv(ctl).into_bytes());
    assert!(w.1 < 200, "a CSV write of {} bytes", w.1);
    let mut w = Largest(Vec::new(), 0);
    swc::emit::table::write_json(c, ctl, &mut w).unwrap();
    let whole = swc::emit::table::json(c, ctl);
    assert_eq!(String::from_utf8(w.0).unwrap(), whole);
    // The header (with the guarantees) is the one large write; states come one at a time.
    let states = whole.matches("\"allowed\"").count();
    assert!(states > 10);
    assert!(
        w.1 < whole.len() / 4,
        "a JSON write of {} of {} bytes",
        w.1,
        whole.len()
    );
}

/// The tree JSON is written node by node (no write is more than the header's fields or one
/// node), and the text is exactly the pretty-printed form of
/// the document it parses to (what serde_json wrote when the whole document was one value).
#[test]
fn tree_json_is_streamed() {
    for (spec, leaves) in [
        ("boost.sw", swc::closed_loop::tree::Leaves::One),
        ("dwell.sw", swc::closed_loop::tree::Leaves::Sets),
    ] {
        let text = common::spec(spec).replace(
            "precision eta = 1/(100*sqrt(2))",
            "precision eta = 1/(10*sqrt(2))",
        );
        let s = swc::driver::synthesize(&text, None, u128::MAX, &mut |_| {}).unwrap();
        let trees = swc::closed_loop::tree::build(&s.controller, leaves).unwrap();
        let mut w = Largest(Vec::new(), 0);
        swc::emit::tree::write_json(&s.controller, &trees, &mut w).unwrap();
        let streamed = String::from_utf8(w.0).unwrap();
        let v: serde_json::Value = serde_json::from_str(&streamed).unwrap();
        assert_eq!(
            streamed,
            serde_json::to_string_pretty(&v).unwrap() + "\n",
            "{spec}"
        );
        assert_eq!(v["nodes"].as_u64(), Some(trees.nodes() as u64));
        assert!(trees.nodes() > 50, "{spec}: {} nodes", trees.nodes());
        assert!(
            w.1 < 4096 && w.1 * 20 < streamed.len(),
            "{spec}: a write of {} of {} bytes",
            w.1,
            streamed.len()
        );
    }
}

/// `--max-memory` above what the machine has (issue 14, 1st section): a 44.7 GiB abstraction is
/// refused before anything is allocated, naming the machine as the limit, instead of being
/// allocated buffer by buffer until the process dies.
#[test]
fn more_than_the_machine_has_is_refused_whatever_the_budget() {
    let estimate: u128 = 48_002_473_500;
    match swc::driver::machine_memory() {
        Some(m) if m < estimate => {}
        other => {
            eprintln!(
                "SKIPPED: this machine has {other:?} bytes of RAM and swap, the case needs < {estimate}"
            );
            return;
        }
    }
    let spec = temp("eta1e-4.sw");
    std::fs::write(
        &spec,
        "system t\nstate x, y\nmode 1 { A = [[-1, 0], [0, -1]]; b = [0.5, 0] }\n\
         mode 2 { A = [[-1, 0], [0, -1]]; b = [-0.5, 0] }\n\
         lyapunov common quadratic { M = [[1, 0], [0, 1]] }\nsampling 0.5\n\
         precision eta = 0.0001\ndomain [-2, 2] x [-2, 2]\n",
    )
    .unwrap();
    let out = temp("eta1e-4.bin");
    let t = std::time::Instant::now();
    // (The stored tables: `auto` would take the implicit abstraction, 1 GiB.)
    let (code, _, err) = swc(&[
        "synth",
        spec.to_str().unwrap(),
        "--max-memory",
        "1T",
        "--abstraction",
        "stored",
        "-o",
        out.to_str().unwrap(),
    ]);
    assert_eq!(code, 1, "{err}");
    assert!(err.contains("swc::lattice::memory_machine"), "{err}");
    assert!(t.elapsed().as_secs() < 30, "refused before the work");
    assert!(!out.exists());
}

/// A spec with `n` state variables, A = −I, M = I, ε = 1, the domain [−d, d]ⁿ.
fn high_dimensional(n: usize, d: f64) -> String {
    high_dimensional_in(n, &|_| format!("[{}, {d}]", -d))
}

/// [`high_dimensional`] with axis i of the domain `domain(i)`.
fn high_dimensional_in(n: usize, domain: &dyn Fn(usize) -> String) -> String {
    let names: Vec<String> = (0..n).map(|i| format!("x{i}")).collect();
    let row = |i: usize, v: &str, other: &str| -> String {
        let r: Vec<&str> = (0..n).map(|j| if i == j { v } else { other }).collect();
        format!("[{}]", r.join(", "))
    };
    let a: Vec<String> = (0..n).map(|i| row(i, "-1", "0")).collect();
    let m: Vec<String> = (0..n).map(|i| row(i, "1", "0")).collect();
    let b = |s: &str| row(0, s, "0");
    let domain: Vec<String> = (0..n).map(domain).collect();
    format!(
        "system hd\nstate {}\nmode 1 {{ A = [{}]; b = {} }}\nmode 2 {{ A = [{}]; b = {} }}\n\
         lyapunov common quadratic {{ M = [{}] }}\nsampling 0.5\nprecision epsilon = 1\n\
         domain {}\n",
        names.join(", "),
        a.join(", "),
        b("0.1"),
        a.join(", "),
        b("-0.1"),
        m.join(", "),
        domain.join(" x ")
    )
}

/// `verify` in 8-D and `simulate` in 16-D finish in moments (issue 14, 1st section: their
/// box scans of ~9ⁿ cells did not finish in a minute); the successors are walked within the
/// η-ball (`lattice::for_each_candidate`), and only its points in the lattice (issue 27: a
/// one-point 28-D lattice took 36 s to verify and 11.7 s per simulated step, walking the
/// ~10⁹ points of the ball outside it).
#[test]
fn verify_and_simulate_in_high_dimension_are_quick() {
    for (n, d, what) in [
        (8, 0.3, "verify"),
        (16, 0.1, "simulate"),
        (28, 0.001, "verify"),
        (28, 0.001, "simulate"),
    ] {
        let spec = temp(&format!("hd{n}.sw"));
        std::fs::write(&spec, high_dimensional(n, d)).unwrap();
        let (spec, bin) = (spec.to_str().unwrap(), temp(&format!("hd{n}.bin")));
        let bin = bin.to_str().unwrap();
        let (code, _, err) = swc(&["synth", spec, "-o", bin]);
        assert_eq!(code, 0, "{err}");
        let t = std::time::Instant::now();
        let from = vec!["0"; n].join(",");
        let (code, out, err) = if what == "verify" {
            swc(&["verify", spec, bin])
        } else {
            swc(&["simulate", spec, bin, "--from", &from, "--steps", "20"])
        };
        assert_eq!(code, 0, "{n}-D {what}: {out}{err}");
        assert!(
            t.elapsed().as_secs() < 30,
            "{n}-D {what} took {:?}",
            t.elapsed()
        );
    }
}

/// A limit below the estimate that the machine would allow (issue 14, 1st section: allocation
/// failure aborted the process): under `ulimit -v` of 2 GB, a 2.7 GiB run on the stored tables
/// with `--max-memory 1T` ends in `swc::lattice::memory_limit`, exit 1, before any work and with nothing written.
/// (A refusal midway, inside a parallel stage, is `memory`'s unit test.)
#[test]
fn a_limit_below_the_estimate_is_a_clear_error() {
    let spec = temp("eta4e-4.sw");
    std::fs::write(
        &spec,
        "system t\nstate x, y\nmode 1 { A = [[-1, 0], [0, -1]]; b = [0.5, 0] }\n\
         mode 2 { A = [[-1, 0], [0, -1]]; b = [-0.5, 0] }\n\
         lyapunov common quadratic { M = [[1, 0], [0, 1]] }\nsampling 0.5\n\
         precision eta = 0.0004\ndomain [-2, 2] x [-2, 2]\n",
    )
    .unwrap();
    let out = temp("eta4e-4.bin");
    let run = std::process::Command::new("sh")
        .arg("-c")
        .arg("ulimit -v 2000000 && exec \"$0\" synth \"$1\" --max-memory 1T --abstraction stored -o \"$2\"")
        .arg(env!("CARGO_BIN_EXE_swc"))
        .arg(&spec)
        .arg(&out)
        .output()
        .expect("running sh");
    let err = String::from_utf8_lossy(&run.stderr);
    assert_eq!(run.status.code(), Some(1), "{err}");
    // The limit is read from /proc (issue 27) and named; the allocator's refusal of the
    // estimate (`swc::lattice::memory_refused`) is the fallback where it cannot be read.
    assert!(
        err.contains("swc::lattice::memory_limit") && err.contains("ulimit -v"),
        "{err}"
    );
    assert!(err.contains("about 2.7 GiB"), "{err}");
    assert!(!err.contains("panicked"), "{err}");
    assert!(!out.exists());
}

/// The 150-variable spec (A = −I, M = I, ε = 1, 12 axes of [0, 0.06426] and a point on
/// the others: 2¹² lattice points, each within η of every other). `check` took 33 s in dense
/// 151 × 151 interval products (now the non-zeros only: 0.4 s), and the implicit sweep held a
/// chunk's 16.7 million successors at once (67 MB beside a 7 MiB estimate; now pieces of
/// `LIST` transitions). `check` finishes; with 10 such axes (kept small for CI) both
/// abstractions build the same controller.
#[test]
fn the_150_variable_spec_is_checked_and_built_at_its_real_size() {
    let spec_with = |axes: usize| {
        let spec = temp(&format!("v150_{axes}.sw"));
        let text = high_dimensional_in(150, &|i| {
            if i < axes { "[0, 0.06426]" } else { "[0, 0]" }.to_string()
        });
        std::fs::write(&spec, text).unwrap();
        spec.to_str().unwrap().to_string()
    };
    let spec = spec_with(12);
    let t = std::time::Instant::now();
    let (code, out, err) = swc(&["check", &spec]);
    assert_eq!(code, 0, "{err}");
    assert!(out.contains("lattice points    4096"), "{out}");
    assert!(t.elapsed().as_secs() < 30, "check took {:?}", t.elapsed());
    let spec = spec_with(10);
    let (implicit, stored) = (temp("v150i.bin"), temp("v150s.bin"));
    for (path, graph) in [(&implicit, "implicit"), (&stored, "stored")] {
        let (code, _, err) = swc(&[
            "synth",
            &spec,
            "--abstraction",
            graph,
            "-o",
            path.to_str().unwrap(),
        ]);
        assert_eq!(code, 0, "{graph}: {err}");
    }
    assert_eq!(
        std::fs::read(implicit).unwrap(),
        std::fs::read(stored).unwrap()
    );
}

/// Issue 27, data loss: an output that is an input (by any name, through a link, or as a
/// companion file), two outputs that are one file, and an output whose directory is missing
/// are refused before the work, exit 1, with the inputs untouched and nothing written; a file
/// replaced keeps its permissions; the summary names the files written; several outputs land
/// together or not at all.
#[test]
fn outputs_never_overwrite_inputs_and_land_together() {
    let dir = common::temp_dir("outputs27");
    let spec = dir.join("s.sw");
    let text = common::spec("boost_coarse.sw");
    std::fs::write(&spec, &text).unwrap();
    let p = |n: &str| dir.join(n).display().to_string();
    let s = spec.display().to_string();
    let refused = |args: &[&str], what: &str| {
        let (code, _, err) = common::swc(args);
        assert_eq!(code, 1, "{args:?}: {err}");
        assert!(err.contains(what), "{args:?}: {err}");
        assert_eq!(std::fs::read_to_string(&spec).unwrap(), text, "{args:?}");
    };
    for format in ["json", "bin", "csv", "scots", "tree.json"] {
        refused(
            &["synth", &s, "-o", &s, "--format", format],
            "it is the input",
        );
    }
    std::os::unix::fs::symlink(&spec, dir.join("link.bin")).unwrap();
    refused(&["synth", &s, "-o", &p("link.bin")], "it is the input");
    refused(
        &["synth", &s, "-o", &p("./s.sw"), "--format", "csv"],
        "it is the input",
    );
    // A spec named like the header of a C output.
    let header = dir.join("spec.h");
    std::fs::write(&header, &text).unwrap();
    let (code, _, err) = common::swc(&["synth", &p("spec.h"), "-o", &p("spec.c")]);
    assert_eq!(code, 1, "{err}");
    assert!(err.contains("written for"), "{err}");
    assert_eq!(std::fs::read_to_string(&header).unwrap(), text);
    assert!(!dir.join("spec.c").exists());
    // simulate -o onto its spec or its controller; plot -o onto its controller.
    let (code, _, err) = common::swc(&["synth", &s, "-o", &p("c.bin")]);
    assert_eq!(code, 0, "{err}");
    let ctrl = std::fs::read(dir.join("c.bin")).unwrap();
    for target in [s.clone(), p("c.bin")] {
        let (code, _, err) = common::swc(&[
            "simulate",
            &s,
            &p("c.bin"),
            "--from",
            "1.3,5.6",
            "--steps",
            "2",
            "-o",
            &target,
        ]);
        assert_eq!(code, 1, "{err}");
        assert!(err.contains("it is the input"), "{err}");
    }
    let (code, _, err) = common::swc(&["plot", &p("c.bin"), "-o", &p("c.bin")]);
    assert_eq!(code, 1, "{err}");
    assert_eq!(std::fs::read(dir.join("c.bin")).unwrap(), ctrl);
    assert_eq!(std::fs::read_to_string(&spec).unwrap(), text);
    // Two outputs that are one file.
    refused(
        &["synth", &s, "-o", &p("a.json"), "-o", &p("./a.json")],
        "same file",
    );
    // A missing directory, also after an output that could be written: nothing is written.
    refused(
        &["synth", &s, "-o", "/nonexistent/d/x.bin"],
        "/nonexistent/d",
    );
    refused(
        &[
            "synth",
            &s,
            "-o",
            &p("first.bin"),
            "-o",
            "/nonexistent/x.json",
        ],
        "/nonexistent",
    );
    assert!(!dir.join("first.bin").exists());
    // A file replaced keeps its mode.
    use std::os::unix::fs::PermissionsExt;
    let kept = dir.join("kept.bin");
    std::fs::write(&kept, b"old").unwrap();
    std::fs::set_permissions(&kept, std::fs::Permissions::from_mode(0o600)).unwrap();
    let (code, _, err) = common::swc(&["synth", &s, "-o", &p("kept.bin")]);
    assert_eq!(code, 0, "{err}");
    let mode = std::fs::metadata(&kept).unwrap().permissions().mode() & 0o777;
    assert_eq!(mode, 0o600);
    // The summary names what was written.
    let (code, out, err) = common::swc(&["synth", &s, "--format", "c", "-o", &p("named.json")]);
    assert_eq!(code, 0, "{err}");
    assert!(out.contains("named.h") && out.contains("named.c"), "{out}");
    assert!(
        !out.contains("named.json") && !dir.join("named.json").exists(),
        "{out}"
    );
    // No temporary file is left anywhere.
    let left: Vec<_> = std::fs::read_dir(&dir)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .filter(|n| n.ends_with(".tmp"))
        .collect();
    assert!(left.is_empty(), "{left:?}");
    std::fs::remove_dir_all(&dir).ok();
}

/// Issue 27: several outputs of one command land together (`emit::all_or_none`, which `synth`
/// writes its outputs in): when the batch's body fails no target changes and no temporary file
/// is left; inside it no target changes; when it succeeds every target is in place.
#[test]
fn a_failed_batch_leaves_the_previous_files() {
    let dir = common::temp_dir("batch27");
    let a = dir.join("a.txt");
    let b = dir.join("b.txt");
    std::fs::write(&a, b"old a").unwrap();
    let r: Result<(), String> = swc::emit::all_or_none(|| {
        swc::emit::write_atomic(&a, b"new a").map_err(|e| e.to_string())?;
        swc::emit::write_atomic(&b, b"new b").map_err(|e| e.to_string())?;
        Err("the third output failed".into())
    });
    assert!(r.is_err());
    assert_eq!(std::fs::read(&a).unwrap(), b"old a");
    assert!(!b.exists());
    let r: Result<(), String> = swc::emit::all_or_none(|| {
        swc::emit::write_atomic(&a, b"new a").map_err(|e| e.to_string())?;
        // Not yet in place inside the batch.
        assert_eq!(std::fs::read(&a).unwrap(), b"old a");
        swc::emit::write_atomic(&b, b"new b").map_err(|e| e.to_string())
    });
    assert!(r.is_ok());
    assert_eq!(std::fs::read(&a).unwrap(), b"new a");
    assert_eq!(std::fs::read(&b).unwrap(), b"new b");
    let names: Vec<_> = std::fs::read_dir(&dir)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    assert_eq!(names.len(), 2, "{names:?}");
    std::fs::remove_dir_all(&dir).ok();
}

/// Issue 27: a CRC-valid controller (ctrl.bin and tree file) with a subnormal spacing,
/// 5·10⁻³²⁴, is drawn or refused with a message, never a panic (it was "capacity overflow" in
/// the tick layout, exit 101; the tick function itself is tested at the float limits in
/// `emit::plot`).
#[test]
fn a_subnormal_spacing_is_no_panic_in_plot() {
    let dir = common::temp_dir("subnormal27");
    let spec = dir.join("s.sw");
    std::fs::write(&spec, common::spec("boost_coarse.sw")).unwrap();
    let p = |n: &str| dir.join(n).display().to_string();
    let (code, _, err) = common::swc(&[
        "synth",
        &p("s.sw"),
        "-o",
        &p("c.bin"),
        "-o",
        &p("c.tree.json"),
    ]);
    assert_eq!(code, 0, "{err}");
    let mut ctl = swc::emit::bin::decode(&std::fs::read(dir.join("c.bin")).unwrap()).unwrap();
    ctl.spacing = 5e-324;
    std::fs::write(dir.join("tiny.bin"), swc::emit::bin::encode(&ctl)).unwrap();
    let mut tree: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.join("c.tree.json")).unwrap()).unwrap();
    tree["spacing"] = 5e-324.into();
    std::fs::write(dir.join("tiny.tree.json"), tree.to_string()).unwrap();
    for file in ["tiny.bin", "tiny.tree.json"] {
        let (code, _, err) = common::swc(&["plot", &p(file), "-o", &p("tiny.png")]);
        assert!(code == 0 || code == 1, "{file}: exit {code}: {err}");
        assert!(!err.contains("panicked"), "{file}: {err}");
        let (code, _, err) = common::swc(&["info", &p(file)]);
        assert!(code == 0 || code == 1, "{file}: exit {code}: {err}");
    }
    std::fs::remove_dir_all(&dir).ok();
}

/// Issue 27: a term whose derivative folds to 0 but which is undefined somewhere in the region
/// is not folded away by the constant-Jacobian rule: the mode stays nonlinear and the region
/// check refuses it, pointing at the term; a total term (`0*x`, `0*exp(x)`) still folds.
#[test]
fn the_constant_jacobian_rule_does_not_hide_undefined_terms() {
    let dir = common::temp_dir("fold27");
    let spec = dir.join("c.sw");
    for (rhs, accepted) in [
        ("-x + 0*sqrt(x)", false),
        ("-x + 0*x^0.5", false),
        ("-x + 0*tan(10*x)", false),
        ("-x + 0*(1/(x - 0.3))", false),
        ("-x + 0*(1/x)", false),
        ("-x + 0*sqrt(x - 5)", false),
        ("-x + 0*x", true),
        ("-x + 0*exp(x)", true),
    ] {
        std::fs::write(
            &spec,
            format!(
                "system t\nstate x\nmode 1 {{ der x = {rhs} }}\n\
                 lyapunov common quadratic {{ M = [[1]] }}\nsampling 0.1\n\
                 precision eta = 0.01\ndomain [-1, 1]\n"
            ),
        )
        .unwrap();
        let (code, out, err) = common::swc(&["check", &spec.display().to_string()]);
        if accepted {
            assert_eq!(code, 0, "{rhs}: {err}");
            assert!(out.contains("1 affine mode"), "{rhs}: {out}");
        } else {
            assert_eq!(code, 1, "{rhs}: {out}");
            assert!(
                err.contains("swc::mode::undefined_in_region"),
                "{rhs}: {err}"
            );
        }
    }
    std::fs::remove_dir_all(&dir).ok();
}

/// A snippet that would show a very long line (between or beside the labels, not only under
/// one) is given as positions (issue 27: a 28 KB `der` line between a mode and its metric was
/// printed whole, once per diagnostic).
#[test]
fn a_long_line_inside_a_snippet_is_not_printed() {
    // 12 groups of 50 terms: under the nesting limit, 10 KB on one line.
    let terms: Vec<String> = (0..12)
        .map(|g| {
            let t: Vec<String> = (0..50)
                .map(|k| format!("0*sin(x + {})", g * 50 + k))
                .collect();
            format!("({})", t.join(" + "))
        })
        .collect();
    let spec = temp("long_between.sw");
    std::fs::write(
        &spec,
        format!(
            "system s\nstate x\nmode up {{\n  der x = 1 + x*x\n}}\nmode two {{\n  der x = -x + ({})\n}}\n\
             lyapunov common quadratic {{ M = [[1]] }}\nsampling 0.1\nprecision epsilon = 0.5\n\
             domain [-1, 1]\n",
            terms.join(" + ")
        ),
    )
    .unwrap();
    let (code, _, err) = swc(&["check", spec.to_str().unwrap()]);
    assert_eq!(code, 1, "{err}");
    assert!(err.len() < 4000, "{} bytes: {}", err.len(), &err[..2000]);
    assert!(
        err.contains("swc::certificate::not_contracting_region")
            && err.contains("its snippet would show a line of"),
        "{err}"
    );
}

/// `check --max-memory` refuses what synth would refuse, instead of accepting silently; a
/// controller with no winning state says why that may be, per objective; every positional
/// argument and option has help text (issue 27, messages).
#[test]
fn budgets_empty_controllers_and_help_say_something() {
    let boost = format!("{}/specs/boost.sw", env!("CARGO_MANIFEST_DIR"));
    let (code, _, err) = swc(&["check", &boost, "--max-memory", "1"]);
    assert_eq!(code, 1, "{err}");
    assert!(err.contains("swc::lattice::memory_budget"), "{err}");
    let (code, _, err) = swc(&["check", &boost, "--max-memory", "1G"]);
    assert_eq!(code, 0, "{err}");

    let base = "system t\nstate x, y\nmode 1 { A = [[-1, 0], [0, -1]]; b = [0.5, 0] }\n\
                mode 2 { A = [[-1, 0], [0, -1]]; b = [-0.5, 0] }\n\
                lyapunov common quadratic { M = [[1, 0], [0, 1]] }\nsampling 0.5\n\
                precision epsilon = 0.5\ndomain [-2, 2] x [-2, 2]\n";
    for (objective, says) in [
        ("stay", "no state reaches the target and stays in it"),
        ("recur", "no state visits the target again and again"),
    ] {
        let spec = temp(&format!("empty_{objective}.sw"));
        std::fs::write(&spec, format!("{base}{objective} [1.5, 2] x [1.5, 2]\n")).unwrap();
        let bin = temp(&format!("empty_{objective}.bin"));
        let (code, out, err) = swc(&["synth", spec.to_str().unwrap(), "-o", bin.to_str().unwrap()]);
        assert_eq!(code, 0, "{err}");
        assert!(
            out.contains("winning states    0 ") && out.contains(says),
            "{out}"
        );
    }

    for command in [
        "check", "synth", "simulate", "plot", "verify", "info", "debug",
    ] {
        let (code, out, _) = swc(&[command, "--help"]);
        assert_eq!(code, 0);
        // An argument or option line has its help after two spaces (short layout) or on the
        // next, deeper-indented line (long layout); clap prints the bare name otherwise.
        let lines: Vec<&str> = out.lines().collect();
        let indent = |l: &str| l.len() - l.trim_start().len();
        for (i, line) in lines.iter().enumerate() {
            let t = line.trim();
            // ("- value: …" lines list an option's possible values.)
            if !(t.starts_with('-') || t.starts_with('<')) || t.starts_with("- ") {
                continue;
            }
            let same_line = t.contains("  ");
            let next_line = lines
                .get(i + 1)
                .is_some_and(|n| !n.trim().is_empty() && indent(n) > indent(line));
            assert!(
                same_line || next_line,
                "`swc {command} --help`: `{line}` has no help"
            );
        }
    }
}

/// Under `ulimit -v`, what the guards accept the allocator gives (issue 27: `simulate --steps
/// 100000000` aborted at 5.4 GB under an 8 GB limit, `plot` of a large trajectory CSV aborted
/// allocating 5 GiB): the limit is in the budget, and the rest is refused by name.
#[test]
fn the_address_space_limit_is_in_the_budget() {
    let under_limit = |kb: u64, args: &[&str]| {
        let run = std::process::Command::new("sh")
            .arg("-c")
            .arg(format!("ulimit -v {kb} && exec \"$0\" \"$@\""))
            .arg(env!("CARGO_BIN_EXE_swc"))
            .args(args)
            .current_dir(env!("CARGO_MANIFEST_DIR"))
            .output()
            .expect("running sh");
        (
            run.status.code(),
            String::from_utf8_lossy(&run.stderr).into_owned(),
        )
    };
    let bin = temp("limit.bin");
    let (code, _, err) = swc(&[
        "synth",
        "specs/boost_coarse.sw",
        "-o",
        bin.to_str().unwrap(),
    ]);
    assert_eq!(code, 0, "{err}");
    let b = bin.to_str().unwrap();
    let (code, err) = under_limit(
        2_000_000,
        &[
            "simulate",
            "specs/boost_coarse.sw",
            b,
            "--from",
            "1.4,5.7",
            "--steps",
            "100000000",
        ],
    );
    // (Exit 2: the arguments ask for more than the budget, refused before the run.)
    assert_eq!(code, Some(2), "{err}");
    assert!(
        err.contains("more than the budget") && !err.contains("memory allocation"),
        "{err}"
    );
    // A 300 MB trajectory (5 million lines) is more than a 1 GB address space can parse.
    let csv = temp("long.csv");
    {
        use std::io::Write as _;
        let mut f = std::io::BufWriter::new(std::fs::File::create(&csv).unwrap());
        writeln!(f, "t,i_l,v,q_i_l,q_v,mode,counter,distance,sample").unwrap();
        for k in 0..5_000_000u32 {
            writeln!(f, "{k},1.4,5.7,1.4,5.7,1,0,0.000000000001,1").unwrap();
        }
    }
    let png = temp("long.png");
    let (code, err) = under_limit(
        1_000_000,
        &[
            "plot",
            b,
            "-o",
            png.to_str().unwrap(),
            "--trajectory",
            csv.to_str().unwrap(),
        ],
    );
    assert_eq!(code, Some(1), "{err}");
    assert!(err.contains("more than the memory budget"), "{err}");
    assert!(!png.exists());
    let _ = std::fs::remove_file(&csv);
    // A tree file padded with a 40 MB array: its parse (32 bytes per byte at most) is counted
    // against what the limit leaves, not against half the RAM (info aborted at 4.6 GB).
    let tree = temp("padded.tree.json");
    let (code, _, err) = swc(&[
        "synth",
        "specs/boost_coarse.sw",
        "-o",
        tree.to_str().unwrap(),
    ]);
    assert_eq!(code, 0, "{err}");
    let text = std::fs::read_to_string(&tree).unwrap();
    let padding = "0,".repeat(20_000_000);
    std::fs::write(
        &tree,
        text.replacen('{', &format!("{{\"pad\": [{padding}0],"), 1),
    )
    .unwrap();
    let (code, err) = under_limit(1_000_000, &["info", tree.to_str().unwrap()]);
    assert_eq!(code, Some(1), "{err}");
    assert!(err.contains("more than the budget"), "{err}");
    let _ = std::fs::remove_file(&tree);
}

/// Names and text from files reach the terminal escaped and short (issue 27): a controller file
/// whose names carry ESC sequences, NUL or newlines is refused; a trajectory's 200 KB header is
/// quoted in 80 characters; a C output whose header name `#include "…"` cannot hold, and a
/// name longer than 255 bytes, are refused before the work.
#[test]
fn names_and_text_from_files_are_escaped_and_short() {
    let good = temp("names.bin");
    let (code, _, err) = swc(&[
        "synth",
        "specs/boost_coarse.sw",
        "-o",
        good.to_str().unwrap(),
    ]);
    assert_eq!(code, 0, "{err}");
    let ctl = swc::emit::bin::read(&good).unwrap();
    type Edit = fn(&mut swc::closed_loop::controller::Controller);
    let edits: [(&str, Edit); 4] = [
        ("U+001B", |c| {
            c.mode_names[0] = "\u{1b}[2J\u{1b}[31mon".into()
        }),
        ("U+0000", |c| c.state_names[0] = "i\0l".into()),
        ("U+000A", |c| c.system = "boost\nerror: fake".into()),
        ("bytes long", |c| c.mode_names[1] = "m".repeat(300)),
    ];
    for (says, edit) in edits {
        let mut bad = ctl.clone();
        edit(&mut bad);
        let path = temp("names_bad.bin");
        swc::emit::bin::write(&bad, &path).unwrap();
        let p = path.to_str().unwrap();
        for args in [
            vec!["info", p],
            vec!["verify", "specs/boost_coarse.sw", p],
            vec!["plot", p, "-o", "/tmp/never-written.png"],
        ] {
            let (code, out, err) = swc(&args);
            assert_eq!(code, 1, "{args:?}: {err}");
            assert!(err.contains(says), "{args:?}: {err}");
            assert!(
                !format!("{out}{err}").contains(['\u{1b}', '\0']),
                "{args:?} printed a raw control character"
            );
        }
    }
    let csv = temp("header.csv");
    std::fs::write(&csv, format!("t,{}\u{1b}[31m\n0,1\n", "x".repeat(200_000))).unwrap();
    let png = temp("header.png");
    let (code, _, err) = swc(&[
        "plot",
        good.to_str().unwrap(),
        "-o",
        png.to_str().unwrap(),
        "--trajectory",
        csv.to_str().unwrap(),
    ]);
    assert_eq!(code, 1, "{err}");
    assert!(err.len() < 1000 && err.contains("bytes in all"), "{err}");

    for name in ["a\"b.c", "a\\b.c", "a\nb.c", "it's.c"] {
        let out = temp(name);
        let (code, _, err) = swc(&[
            "synth",
            "specs/boost_coarse.sw",
            "-o",
            out.to_str().unwrap(),
        ]);
        assert_eq!(code, 1, "{name:?}: {err}");
        assert!(err.contains("#include"), "{err}");
        assert!(!out.with_extension("h").exists() && !out.exists());
    }
    let spec = temp("long_name.sw");
    std::fs::write(
        &spec,
        format!(
            "system s\nstate {}\nmode 1 {{ A = [[-1]] }}\nlyapunov common quadratic {{ M = [[1]] }}\n\
             sampling 0.1\nprecision epsilon = 0.5\ndomain [-1, 1]\n",
            "x".repeat(4096)
        ),
    )
    .unwrap();
    let (code, _, err) = swc(&["check", spec.to_str().unwrap()]);
    assert_eq!(code, 1, "{err}");
    assert!(
        err.contains("swc::name::too_long") && err.len() < 4000,
        "{err}"
    );
}
