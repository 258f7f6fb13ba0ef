//! `swc check` and `swc synth` for a spec without a certificate (issue 31): the abstraction on
//! cells. The other commands take certified specs only, for now.

use crate::input::Input;
use crate::progress::Progress;
use std::io::Write;
use std::path::PathBuf;
use std::process::ExitCode;
use swc::{driver, report};

/// `swc check SPEC` on cells.
pub fn check(input: &Input, json: bool, max_memory: Option<u128>) -> ExitCode {
    let src = &input.src;
    let c = match driver::check_cover(&src.text) {
        Ok(c) => c,
        Err(errors) => return input.fail(&errors, json),
    };
    if let Some(budget) = max_memory {
        if let Err(errors) = driver::cover_within_budget(&c, c.memory_estimate, budget) {
            return input.fail(&errors, json);
        }
    }
    let text = if json {
        let mut v = report::cover_json(&c);
        v["ok"] = true.into();
        format!("{}\n", serde_json::to_string_pretty(&v).unwrap_or_default())
    } else {
        report::cover_text(&c)
    };
    let _ = std::io::stdout().lock().write_all(text.as_bytes());
    ExitCode::SUCCESS
}

/// `swc synth SPEC -o OUT…` on cells: ctrl.bin and CSV outputs.
pub fn synth(
    input: &Input,
    outputs: &[(PathBuf, swc::emit::Format)],
    json: bool,
    max_memory: Option<u128>,
) -> ExitCode {
    let (src, path) = (&input.src, input.path.as_path());
    for (_, f) in outputs {
        if let Some(why) = swc::emit::cells_format(*f) {
            err_line!("error: {why}");
            return ExitCode::from(1);
        }
    }
    let files: Vec<(PathBuf, PathBuf)> = outputs
        .iter()
        .map(|(o, _)| (o.clone(), o.clone()))
        .collect();
    if let Err(e) = swc::emit::outputs::check(&[path], &files) {
        err_line!("error: {e}");
        return ExitCode::from(1);
    }
    let budget = max_memory.unwrap_or_else(driver::default_memory_budget);
    let mut progress = Progress::new();
    let meter = progress.meter.clone();
    // The controller's sets: a bit per (state, mode).
    let result = driver::synthesize_cover(&src.text, budget, 0, &mut |s| progress.stage(s), &meter);
    let mut s = match result {
        Ok(s) => s,
        Err(errors) => {
            progress.finish();
            return input.fail(&errors, json);
        }
    };
    progress.stage("write");
    let t = std::time::Instant::now();
    let written =
        swc::emit::all_or_none(|| swc::emit::write_cover_artifacts(&s.controller, outputs));
    progress.finish();
    if let Err(e) = written {
        err_line!("error: {e}");
        return ExitCode::from(1);
    }
    s.stage_seconds.push(("write", t.elapsed().as_secs_f64()));
    let shown = files
        .iter()
        .map(|(f, _)| f.display().to_string())
        .collect::<Vec<_>>()
        .join(", ");
    let text = if json {
        let mut v = report::cover_synth_json(&s, &shown);
        v["ok"] = true.into();
        format!("{}\n", serde_json::to_string_pretty(&v).unwrap_or_default())
    } else {
        report::cover_synth_text(&s, &shown)
    };
    let _ = std::io::stdout().lock().write_all(text.as_bytes());
    ExitCode::SUCCESS
}
