//! `swc verify`: a controller file checked against its spec by `swc::closed_loop::verify`,
//! independently of the synthesis code, and what was checked.

use crate::input::Input;
use std::io::Write;
use std::path::Path;
use std::process::ExitCode;
use swc::closed_loop::controller::Problem;
use swc::report;

/// `swc verify SPEC CTRL`.
pub fn verify(input: &Input, controller: &Path) -> ExitCode {
    if swc::driver::is_uncertified(&input.src.text) {
        return crate::cover::verify(input, controller);
    }
    let src = &input.src;
    let mut out = std::io::stdout().lock();
    let (c, ctl) = match input.checked_with_controller(controller) {
        Ok(pair) => pair,
        Err(code) => return code,
    };
    // A progress bar on a terminal, after a second (short runs print nothing).
    let mut progress = crate::progress::Progress::new();
    progress.stage("verify");
    let result = swc::closed_loop::verify::verify_with(&c, &ctl, &progress.meter);
    progress.finish();
    match result {
        Ok(v) => {
            let _ = writeln!(
                out,
                "swc verify: `{}` holds for `{}` ({}, {} semantics)\n  winning states    {}\n  actions checked   {}\n  borderline succ.  {} (within 1e-9 of a cell of η: never required; used only inside η)",
                controller.display(),
                src.name,
                ctl.problem.name(),
                ctl.semantics.name(),
                report::count(v.winning_states as u128),
                report::count(v.actions_checked as u128),
                v.borderline
            );
            if let Some(b) = v.steps_bound {
                let _ = match ctl.problem {
                    Problem::ReachStay => writeln!(
                        out,
                        "  progress          every allowed mode decreases the steps to the target's invariant part, or keeps the state in it: arrival within {b} periods from any winning start, and no exit after"
                    ),
                    Problem::Recurrence => writeln!(
                        out,
                        "  progress          every allowed mode decreases the steps to the next visit, or at a visit leads to a winning state: a visit within {b} periods from any winning start, then at most {} periods apart",
                        b + 1
                    ),
                    _ => writeln!(
                        out,
                        "  progress          every allowed mode decreases steps-to-target: arrival within {b} periods from any winning start"
                    ),
                };
            }
            if let Some(r) = &c.robust {
                for (p, d) in v.disturbance_estimates.iter().enumerate() {
                    if let (Some(d), Some(bound)) = (d, r.effect[p]) {
                        let how = if c.modes[p].affine().is_some() {
                            "estimated independently (quadrature of the float exponential)"
                        } else {
                            "the δ-GAS bound recomputed in floats"
                        };
                        let _ = writeln!(
                            out,
                            "  disturbance       mode {}: its effect over a period {how}: {}, within the certified d = {}",
                            ctl.mode_names[p],
                            report::num(*d),
                            report::num(bound)
                        );
                    }
                }
                let _ = writeln!(
                    out,
                    "  robust condition  recomputed with these estimates{}: holds (δ and the margins of `guarantee plant` are check's, not re-derived here)",
                    if c.system.measurement.is_some() {
                        " and the measurement error"
                    } else {
                        ""
                    }
                );
            }
            if v.posts_compared > 0 {
                let _ = writeln!(
                    out,
                    "  nonlinear posts   {} recomputed by an adaptive Dormand–Prince integration: largest difference {} (e = {})",
                    report::count(v.posts_compared as u128),
                    report::num(v.post_deviation),
                    report::num(c.flow_error)
                );
            }
            ExitCode::SUCCESS
        }
        Err(f) if f.indices.is_empty() => {
            // A condition of the spec, not of a symbolic state.
            err_line!(
                "error: `{}` does not hold for `{}`: {}",
                controller.display(),
                src.name,
                f.what
            );
            ExitCode::from(1)
        }
        Err(f) => {
            let coords: Vec<String> = f
                .indices
                .iter()
                .map(|&k| report::num(k as f64 * ctl.spacing))
                .collect();
            err_line!(
                "error: `{}` does not hold: at the symbolic state ({}){}: {}",
                controller.display(),
                coords.join(", "),
                match ctl.dwell_steps {
                    Some(_) => format!(
                        ", current mode {}, counter {}",
                        ctl.mode_names[f.mode], f.counter
                    ),
                    None => String::new(),
                },
                f.what
            );
            ExitCode::from(1)
        }
    }
}
