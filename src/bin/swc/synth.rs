//! `swc synth`: every output checked before the work, the synthesis with progress, the
//! artifacts written all or none, the summary.

use crate::args::{GraphArg, LeavesArg, SemanticsArg};
use crate::input::Input;
use crate::progress::Progress;
use std::io::Write;
use std::path::PathBuf;
use std::process::ExitCode;
use swc::{driver, report};

/// The arguments of `swc synth` after the spec.
pub struct Args {
    pub output: Vec<PathBuf>,
    pub format: Option<String>,
    pub json: bool,
    pub semantics: Option<SemanticsArg>,
    pub max_memory: Option<u128>,
    pub tree_leaves: LeavesArg,
    pub abstraction: GraphArg,
    pub abstraction_cache: Option<PathBuf>,
}

/// `swc synth SPEC -o OUT…`.
pub fn synth(input: &Input, args: Args) -> ExitCode {
    let Args {
        output,
        format,
        json,
        semantics,
        max_memory,
        tree_leaves,
        abstraction,
        abstraction_cache,
    } = args;
    let (src, path) = (&input.src, input.path.as_path());
    let mut out = std::io::stdout().lock();
    let graph = abstraction.graph();
    let leaves = match tree_leaves {
        LeavesArg::One => swc::closed_loop::tree::Leaves::One,
        LeavesArg::Sets => swc::closed_loop::tree::Leaves::Sets,
        LeavesArg::Keep => swc::closed_loop::tree::Leaves::Keep,
    };
    let mut outputs = Vec::new();
    for o in &output {
        match swc::emit::Format::of(o, format.as_deref()) {
            Ok(f) => outputs.push((o.clone(), f)),
            Err(e) => {
                err_line!("error: {e}");
                return ExitCode::from(2);
            }
        }
    }
    // Under `mpirun` (feature `mpi`): the lattice split among the ranks. First, so that no
    // rank but rank 0 prints what every rank would find, and no rank runs the single-process
    // synthesis beside the others.
    #[cfg(feature = "mpi")]
    if let Some(code) = crate::ranks::synth(
        input,
        crate::ranks::Asked {
            outputs: &outputs,
            json,
            semantics: semantics.map(|s| match s {
                SemanticsArg::Adversarial => swc::syntax::ast::Semantics::Adversarial,
                SemanticsArg::Choice => swc::syntax::ast::Semantics::Choice,
            }),
            // The default (half the RAM) is shared by the ranks on this machine.
            budget: max_memory
                .unwrap_or_else(|| driver::default_memory_budget() / crate::ranks::local_ranks()),
            graph,
            cache: abstraction_cache.is_some(),
        },
    ) {
        return code;
    }
    if driver::is_uncertified(&src.text) {
        if matches!(semantics, Some(SemanticsArg::Choice)) {
            err_line!(
                "error: `--semantics choice` is not sound on the abstraction on cells (a spec without a certificate): the abstraction over-approximates, so the controller must win against every successor"
            );
            return ExitCode::from(2);
        }
        return crate::cover::synth(input, &outputs, json, max_memory, leaves);
    }
    let semantics = semantics.map(|s| match s {
        SemanticsArg::Adversarial => swc::syntax::ast::Semantics::Adversarial,
        SemanticsArg::Choice => swc::syntax::ast::Semantics::Choice,
    });
    let budget = max_memory.unwrap_or_else(driver::default_memory_budget);
    // Every file the outputs will write (companions included), none of them the spec or
    // another output, each in a directory that takes it: refused before the work.
    let (modes, dwell) = match driver::check(&src.text) {
        Ok(c) => (
            c.system.modes.iter().map(|m| m.name.clone()).collect(),
            c.dwell_steps,
        ),
        Err(_) => (Vec::new(), None),
    };
    // The abstraction cache is read and written: it too must be neither the spec nor an output.
    let files: Vec<(PathBuf, PathBuf)> = outputs
        .iter()
        .flat_map(|(o, f)| {
            swc::emit::outputs::files_of(o, *f, &modes, dwell)
                .into_iter()
                .map(move |file| (file, o.clone()))
        })
        .chain(abstraction_cache.iter().map(|a| (a.clone(), a.clone())))
        .collect();
    if let Err(e) = swc::emit::outputs::check(&[path], &files) {
        err_line!("error: {e}");
        return ExitCode::from(1);
    }
    for (o, f) in &outputs {
        if matches!(f, swc::emit::Format::C | swc::emit::Format::TreeC) {
            if let Err(e) = swc::emit::outputs::c_include_ok(o) {
                err_line!("error: {e}");
                return ExitCode::from(1);
            }
        }
    }
    // What can be refused from the check alone is refused before the long work.
    if let Some((path, _)) = outputs.iter().find(|(_, f)| *f == swc::emit::Format::Dot) {
        if let Ok(c) = driver::check(&src.text) {
            if let Err(e) = swc::emit::dot::fits(&c, path) {
                err_line!("error: {e}");
                return ExitCode::from(1);
            }
        }
    }
    let wants_map = outputs.iter().any(|(_, f)| {
        use swc::emit::Format::*;
        matches!(f, Png | Svg)
    });
    if wants_map {
        if let Ok(c) = driver::check(&src.text) {
            if c.system.dimension() < 2 {
                err_line!(
                    "error: a controller map needs 2 state variables; {} has {}",
                    c.system.name,
                    c.system.dimension()
                );
                return ExitCode::from(1);
            }
        }
    }
    let mut progress = Progress::new();
    let formats: Vec<swc::emit::Format> = outputs.iter().map(|(_, f)| *f).collect();
    let artifacts =
        |c: &swc::certify::Certified| -> u128 { swc::emit::memory_estimate(c, &formats, leaves) };
    let meter = progress.meter.clone();
    let result = driver::synthesize_with(
        &src.text,
        semantics,
        budget,
        graph,
        &artifacts,
        &mut |stage| progress.stage(stage),
        &meter,
        abstraction_cache.as_deref(),
    );
    let mut s = match result {
        Ok(s) => s,
        Err(errors) => {
            progress.finish();
            return input.fail(&errors, json);
        }
    };
    progress.stage("write");
    let t = std::time::Instant::now();
    // All outputs land together or none does (an error or Ctrl-C midway leaves the
    // previous files as they were).
    let written = swc::emit::all_or_none(|| swc::emit::write_artifacts(&s, &outputs, leaves));
    progress.finish();
    if let Err(e) = written {
        err_line!("error: {e}");
        return ExitCode::from(1);
    }
    s.stage_seconds.push(("write", t.elapsed().as_secs_f64()));
    // The files written, as they are named (`-o x.c` writes x.h and x.c).
    let shown = files
        .iter()
        .map(|(f, _)| f.display().to_string())
        .collect::<Vec<_>>()
        .join(", ");
    let text = if json {
        let mut v = report::synth_json(&s, &shown);
        v["ok"] = true.into();
        format!("{}\n", serde_json::to_string_pretty(&v).unwrap_or_default())
    } else {
        report::synth_text(&s, &shown)
    };
    let _ = out.write_all(text.as_bytes());
    ExitCode::SUCCESS
}
