//! The documented commands (issue 16): every `$ swc …` line in a code block of README.md and
//! docs/tutorial.md is run, in order, in a scratch directory holding `specs/` (so files the
//! commands write stay there and later commands find them), and the lines quoted after it must be
//! what it prints: each run of quoted lines between `...` lines is a contiguous run of the output
//! (stdout, then stderr), in order; without a leading `...` the first quoted line is the first
//! printed, without a trailing one the last is the last. Commands that need the `sdp` feature run
//! only in that build.

use crate::common;

use std::path::Path;

struct Command {
    line: usize,
    args: Vec<String>,
    quoted: Vec<String>,
}

fn commands(text: &str) -> Vec<Command> {
    let mut out: Vec<Command> = Vec::new();
    let mut in_block = false;
    let mut current: Option<Command> = None;
    for (i, line) in text.lines().enumerate() {
        if line.starts_with("```") {
            if let Some(c) = current.take() {
                out.push(c);
            }
            in_block = !in_block;
            continue;
        }
        if !in_block {
            continue;
        }
        if let Some(cmd) = line.strip_prefix("$ ") {
            if let Some(c) = current.take() {
                out.push(c);
            }
            if let Some(rest) = cmd.strip_prefix("swc ") {
                current = Some(Command {
                    line: i + 1,
                    args: rest.split_whitespace().map(str::to_string).collect(),
                    quoted: Vec::new(),
                });
            }
        } else if let Some(c) = current.as_mut() {
            c.quoted.push(line.trim_end().to_string());
        }
    }
    out
}

/// Whether `quoted` (with `...` for omitted lines) is what `printed` says.
fn matches(quoted: &[String], printed: &[&str]) -> Result<(), String> {
    let segments: Vec<&[String]> = quoted.split(|l| l == "...").collect();
    let mut at = 0;
    for (i, seg) in segments.iter().enumerate() {
        if seg.is_empty() {
            continue;
        }
        let anchored_start = i == 0;
        let found = (at..=printed.len().saturating_sub(seg.len()))
            .find(|&s| {
                seg.iter()
                    .zip(&printed[s..])
                    .all(|(q, p)| q == p.trim_end())
            })
            .ok_or_else(|| format!("not printed as quoted (in this order):\n{}", seg.join("\n")))?;
        if anchored_start && found != 0 {
            return Err(format!(
                "the first quoted line is not the first printed (add `...` before it?): {}",
                seg[0]
            ));
        }
        at = found + seg.len();
    }
    let open_end = quoted.last().is_some_and(|l| l == "...") || quoted.is_empty();
    if !open_end && at != printed.len() {
        return Err(format!(
            "more is printed after the last quoted line (add `...` after it?): {}",
            printed[at]
        ));
    }
    Ok(())
}

fn run_document(doc: &str) {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let text = std::fs::read_to_string(root.join(doc)).unwrap();
    let dir = common::temp_dir(&format!("docs-{}", doc.replace('/', "_")));
    let specs = dir.join("specs");
    if !specs.exists() {
        std::os::unix::fs::symlink(root.join("specs"), &specs).unwrap();
    }
    let tests = dir.join("tests");
    if !tests.exists() {
        std::os::unix::fs::symlink(root.join("tests"), &tests).unwrap();
    }
    let mut ran = 0;
    let mut failures = Vec::new();
    for c in commands(&text) {
        let needs_sdp = c.args.iter().any(|a| a.contains("_auto"));
        if needs_sdp && !cfg!(feature = "sdp") {
            continue;
        }
        let out = std::process::Command::new(env!("CARGO_BIN_EXE_swc"))
            .args(&c.args)
            .current_dir(&dir)
            .env("NO_COLOR", "1")
            .output()
            .unwrap();
        let printed = format!(
            "{}{}",
            String::from_utf8_lossy(&out.stdout),
            String::from_utf8_lossy(&out.stderr)
        );
        let lines: Vec<&str> = printed.lines().collect();
        if let Err(e) = matches(&c.quoted, &lines) {
            failures.push(format!(
                "{doc}:{}: swc {}: {e}\n--- printed:\n{printed}",
                c.line,
                c.args.join(" ")
            ));
        }
        ran += 1;
    }
    std::fs::remove_dir_all(&dir).ok();
    assert!(failures.is_empty(), "{}", failures.join("\n\n"));
    assert!(ran > 0, "{doc}: no command");
    eprintln!("{doc}: {ran} commands as documented");
}

#[test]
fn tutorial_commands_print_what_the_tutorial_says() {
    run_document("docs/tutorial.md");
}

#[test]
fn readme_commands_print_what_the_readme_says() {
    run_document("README.md");
}

#[test]
fn the_matching_rule() {
    let q = |s: &str| s.lines().map(str::to_string).collect::<Vec<_>>();
    assert!(matches(&q("a\nb"), &["a", "b"]).is_ok());
    assert!(matches(&q("a\nb"), &["a", "b", "c"]).is_err());
    assert!(matches(&q("a\n..."), &["a", "b", "c"]).is_ok());
    assert!(matches(&q("...\nc"), &["a", "b", "c"]).is_ok());
    assert!(matches(&q("b"), &["a", "b"]).is_err());
    assert!(matches(&q("a\nc"), &["a", "b", "c"]).is_err());
    assert!(matches(&q("a\n...\nc"), &["a", "b", "c"]).is_ok());
    assert!(matches(&q("c\n...\na"), &["a", "b", "c"]).is_err());
}

/// A refused start says where the nearest winning start is, and that start runs.
#[test]
fn a_refused_start_suggests_the_nearest_winning_one() {
    let dir = common::temp_dir("docs-start");
    let bin = dir.join("bc.bin");
    let (code, _, err) = common::swc(&[
        "synth",
        "specs/boost_coarse.sw",
        "-o",
        bin.to_str().unwrap(),
    ]);
    assert_eq!(code, 0, "{err}");
    let (code, _, err) = common::swc(&[
        "simulate",
        "specs/boost_coarse.sw",
        bin.to_str().unwrap(),
        "--from",
        "1.7,5.8",
    ]);
    assert_eq!(code, 1);
    assert!(
        err.contains("not in the controller's winning set in any mode"),
        "{err}"
    );
    let hint = err
        .lines()
        .find_map(|l| l.split_once("the nearest winning start is "))
        .unwrap_or_else(|| panic!("no suggestion: {err}"))
        .1;
    let args = hint.split_once(": ").unwrap().1;
    let mut argv = vec![
        "simulate",
        "specs/boost_coarse.sw",
        bin.to_str().unwrap(),
        "--steps",
        "20",
    ];
    argv.extend(args.split_whitespace());
    let (code, out, err) = common::swc(&argv);
    assert_eq!(code, 0, "{argv:?}: {out}{err}");
    std::fs::remove_dir_all(&dir).ok();
}
