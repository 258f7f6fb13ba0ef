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

/// `swc synth SPEC -o OUT…` on cells: ctrl.bin, CSV, C, maps and the decision trees.
pub fn synth(
    input: &Input,
    outputs: &[(PathBuf, swc::emit::Format)],
    json: bool,
    max_memory: Option<u128>,
    leaves: swc::closed_loop::tree::Leaves,
) -> ExitCode {
    let (src, path) = (&input.src, input.path.as_path());
    for (_, f) in outputs {
        if let Some(why) = swc::emit::cells_format(*f) {
            err_line!("error: {why}");
            return ExitCode::from(1);
        }
    }
    // A map needs two state variables: refused before the work.
    if outputs
        .iter()
        .any(|(_, f)| matches!(f, swc::emit::Format::Png | swc::emit::Format::Svg))
    {
        if let Ok(s) = driver::lower(&src.text) {
            if s.dimension() < 2 {
                err_line!(
                    "error: a controller map needs 2 state variables; {} has {}",
                    s.name,
                    s.dimension()
                );
                return ExitCode::from(1);
            }
        }
    }
    // The modes and the dwell time name a SCOTS output's files; SCOTS's grid must hold the
    // cells. Both known from the check, before the work.
    // The check, once: what it refuses is refused again, with its diagnostics, by the synthesis.
    let checked = driver::check_cover(&src.text).ok();
    let (modes, dwell) = match &checked {
        Some(c) => {
            if outputs.iter().any(|(_, f)| *f == swc::emit::Format::Scots) {
                let names: Vec<String> = c.system.states.iter().map(|v| v.name.clone()).collect();
                if let Err(e) = swc::emit::scots::on_scots_grid(&c.grid, &names) {
                    err_line!("error: {e}");
                    return ExitCode::from(1);
                }
            }
            (
                c.system.modes.iter().map(|m| m.name.clone()).collect(),
                c.dwell_steps,
            )
        }
        None => (Vec::new(), None),
    };
    let files: Vec<(PathBuf, PathBuf)> = outputs
        .iter()
        .flat_map(|(o, f)| {
            swc::emit::outputs::files_of(o, *f, &modes, dwell)
                .into_iter()
                .map(move |file| (file, o.clone()))
        })
        .collect();
    for (o, f) in outputs {
        if matches!(f, swc::emit::Format::C | swc::emit::Format::TreeC) {
            if let Err(e) = swc::emit::outputs::c_include_ok(o) {
                err_line!("error: {e}");
                return ExitCode::from(1);
            }
        }
    }
    if let Err(e) = swc::emit::outputs::check(&[path], &files) {
        err_line!("error: {e}");
        return ExitCode::from(1);
    }
    let budget = max_memory.unwrap_or_else(driver::default_memory_budget);
    let mut progress = Progress::new();
    let meter = progress.meter.clone();
    // The controller's sets: a bit per (state, mode).
    // What the artifacts need beyond the controller (the trees, the C text), counted in the
    // budget before the work.
    let formats: Vec<swc::emit::Format> = outputs.iter().map(|(_, f)| *f).collect();
    let artifacts = checked.as_ref().map_or(0, |c| {
        swc::emit::artifacts_estimate(
            &c.system,
            c.symbolic_states,
            c.dwell_steps.is_some(),
            &formats,
            leaves,
        )
    });
    let result = driver::synthesize_cover(
        &src.text,
        budget,
        artifacts,
        &mut |s| progress.stage(s),
        &meter,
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
    let written = swc::emit::all_or_none(|| {
        swc::emit::write_cover_artifacts(&s.controller, &s.covered.system, outputs, leaves)
    });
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

/// The spec's checked cells and the controller synthesised from it (by hash, and the same
/// cells, modes and problem).
fn covered_with_controller(
    input: &Input,
    controller: &std::path::Path,
) -> Result<
    (
        swc::certify::cover::Covered,
        swc::closed_loop::controller::Controller,
    ),
    ExitCode,
> {
    let c = driver::check_cover(&input.src.text).map_err(|e| input.fail(&e, false))?;
    let ctl = crate::input::controller_for(controller, &input.src)?;
    let why = if ctl.cells.as_ref() != Some(&c.grid) {
        Some("its cells are not the spec's")
    } else if ctl.mode_names.len() != c.system.modes.len()
        || ctl
            .mode_names
            .iter()
            .zip(&c.system.modes)
            .any(|(a, b)| a != &b.name)
    {
        Some("its modes are not the spec's")
    } else if ctl.problem != c.system.problem || ctl.dwell_steps != c.dwell_steps.map(|n| n as u32)
    {
        Some("its objective or dwell time is not the spec's")
    } else {
        None
    };
    if let Some(why) = why {
        err_line!(
            "error: `{}` is not this spec's controller: {why}; run `swc synth` again",
            controller.display()
        );
        return Err(ExitCode::from(1));
    }
    Ok((c, ctl))
}

/// `swc simulate SPEC CTRL --from X` on cells.
pub fn simulate(input: &Input, args: crate::args::SimulateArgs) -> ExitCode {
    use swc::closed_loop::cells::{self, CellViolation};
    if args.dense > 1 || args.mode.is_some() {
        err_line!(
            "error: `--dense` and `--mode` do not apply to a controller on cells: it starts in the first mode its cell allows (with a dwell time, the first whose (cell, mode, 0) is winning), and the boxes between samples are checked at 16 points a period under `guarantee plant`"
        );
        return ExitCode::from(2);
    }
    if let Some(o) = &args.output {
        let file = (o.clone(), o.clone());
        if let Err(e) =
            swc::emit::outputs::check(&[input.path.as_path(), &args.controller], &[file])
        {
            err_line!("error: {e}");
            return ExitCode::from(1);
        }
    }
    let (c, ctl) = match covered_with_controller(input, &args.controller) {
        Ok(p) => p,
        Err(code) => return code,
    };
    if args.from.len() != ctl.dimension() {
        err_line!(
            "error: --from has {} coordinates; {} has {} state variables ({})",
            args.from.len(),
            c.system.name,
            ctl.dimension(),
            ctl.state_names.join(", ")
        );
        return ExitCode::from(2);
    }
    if args.steps > 10_000_000 {
        err_line!(
            "error: --steps {} is more than 10⁷ periods: simulate fewer, in several runs",
            args.steps
        );
        return ExitCode::from(2);
    }
    let g = ctl.cells.as_ref().expect("checked");
    let start = g.cell_of(&args.from).and_then(|k| ctl.flat_index(&k));
    // With a dwell time the start is (cell, p, 0) for some mode p.
    let winning_start =
        |q: usize| (0..ctl.modes()).any(|p| ctl.is_winning(ctl.state_index(q, p, 0)));
    if !start.is_some_and(winning_start) {
        err_line!(
            "error: the start ({}) is not in a winning cell of the controller",
            args.from
                .iter()
                .map(|x| x.to_string())
                .collect::<Vec<_>>()
                .join(", ")
        );
        return ExitCode::from(1);
    }
    let perturb = cells::Perturb {
        disturbance: match args.disturbance {
            Some(crate::args::DisturbanceArg::Random) => cells::CellDisturbance::Random,
            Some(crate::args::DisturbanceArg::Worst) => cells::CellDisturbance::Worst,
            _ => cells::CellDisturbance::Zero,
        },
        noise: matches!(args.noise, Some(crate::args::NoiseArg::Random)),
        seed: args.seed,
    };
    let lazy = matches!(args.policy, crate::args::PolicyArg::Lazy);
    let run = cells::simulate(&c, &ctl, &args.from, args.steps, lazy, perturb);
    if let Some(o) = &args.output {
        let text = cells::csv(&run, &ctl, c.tau_s);
        if let Err(e) = swc::emit::write_atomic(o, text.as_bytes()) {
            err_line!("error: cannot write `{}`: {e}", o.display());
            return ExitCode::from(1);
        }
    }
    let mut out = std::io::stdout().lock();
    let periods = run.samples.len() - 1;
    let _ = writeln!(
        out,
        "swc simulate: {} on cells, {} periods of {} s{}",
        c.system.name,
        periods,
        swc::report::num(c.tau_s),
        match run.arrived {
            Some(t) => format!(", at the target after {t}"),
            None => String::new(),
        }
    );
    match run.violation {
        None => {
            let _ = writeln!(
                out,
                "  every guarantee held at every sampling instant: in a winning cell, inside the safe boxes and outside the avoid boxes as written{}{}",
                if ctl.problem == swc::closed_loop::controller::Problem::ReachAvoid {
                    ", within the start's steps"
                } else {
                    ""
                },
                if c.system.guarantee == swc::vocab::Guarantee::Plant {
                    "; and the boxes at 16 points of every period (`guarantee plant`)"
                } else {
                    ""
                }
            );
            ExitCode::SUCCESS
        }
        Some(v) => {
            let what = match v {
                CellViolation::LeftDomain { t } => {
                    format!("the plant left the domain at period {t}")
                }
                CellViolation::Losing { t } => {
                    format!("the measured state is in a losing cell at period {t}")
                }
                CellViolation::InAvoid { t } => {
                    format!("the plant is in an avoid box at period {t}")
                }
                CellViolation::OutsideSafe { t } => {
                    format!("the plant is outside the safe boxes at period {t}")
                }
                CellViolation::Late { steps } => {
                    format!("the target was not reached within the start's {steps} steps")
                }
                CellViolation::Integration { t } => {
                    format!("the plant's integration failed at period {t}")
                }
                CellViolation::BetweenSamples { t } => format!(
                    "between periods {t} and {} the plant left the safe boxes or entered an avoid box as written (`guarantee plant`)",
                    t + 1
                ),
                CellViolation::Dwell { t, periods } => format!(
                    "the mode switched at period {t} after {periods} periods, before the dwell time"
                ),
            };
            let _ = writeln!(out, "  VIOLATION: {what}");
            ExitCode::from(3)
        }
    }
}

/// `swc verify SPEC CTRL` on cells.
pub fn verify(input: &Input, controller: &std::path::Path) -> ExitCode {
    let (c, ctl) = match covered_with_controller(input, controller) {
        Ok(p) => p,
        Err(code) => return code,
    };
    let mut progress = Progress::new();
    progress.stage("verify");
    let result = swc::closed_loop::cells::verify(&c, &ctl, 4, 1, &progress.meter);
    progress.finish();
    let mut out = std::io::stdout().lock();
    match result {
        Ok(v) => {
            let _ = writeln!(
                out,
                "swc verify: `{}` holds for `{}` ({}, on cells{})\n  winning {:<10}{}\n  actions checked   {}\n  posts integrated  {} (the centre, the corners and 4 random starts of each winning cell and mode it flows in, moved by up to the measurement error, under no and random disturbances, by an adaptive integrator; a sampled check of the proven enclosures)",
                controller.display(),
                input.src.name,
                ctl.problem.name(),
                match ctl.dwell_steps {
                    Some(d) => format!(", a dwell time of {d} periods"),
                    None => String::new(),
                },
                if ctl.dwell_steps.is_some() {
                    "states"
                } else {
                    "cells"
                },
                report::count(v.winning as u128),
                report::count(v.actions as u128),
                report::count(v.posts as u128),
            );
            ExitCode::SUCCESS
        }
        Err(f) => {
            let _ = writeln!(
                out,
                "swc verify: `{}` FAILS for `{}`: from {:?} in cell {:?} under mode {}, the post {:?}: {}",
                controller.display(),
                input.src.name,
                f.start,
                f.cell,
                ctl.mode_names[f.mode],
                f.post,
                f.why
            );
            ExitCode::from(3)
        }
    }
}
