//! `swc check` (the theorem conditions, η/ε and the plan) and `swc debug` (a stage's output).

use crate::args::{GraphArg, Stage};
use crate::input::Input;
use std::io::Write;
use std::process::ExitCode;
use swc::{driver, report};

/// The options of `swc check`.
pub struct Asked {
    pub json: bool,
    pub print_certificate: bool,
    pub abstraction: GraphArg,
    pub max_memory: Option<u128>,
    /// `--ranks K`: the split of a distributed synthesis on K ranks.
    pub ranks: Option<u32>,
}

/// `swc check SPEC`: the report as text or JSON, or the certificate as a spec snippet.
pub fn check(input: &Input, asked: Asked) -> ExitCode {
    let Asked {
        json,
        print_certificate,
        abstraction,
        max_memory,
        ranks,
    } = asked;
    let src = &input.src;
    if driver::is_uncertified(&src.text) && !print_certificate {
        if ranks.is_some() {
            err_line!(
                "error: `--ranks`: the distributed synthesis needs a certified spec (the implicit abstraction of Thm 4.1); this spec has no certificate"
            );
            return ExitCode::from(2);
        }
        return crate::cover::check(input, json, max_memory);
    }
    let mut out = std::io::stdout().lock();
    match driver::check(&src.text) {
        Ok(c) => {
            let budget = max_memory.unwrap_or_else(driver::default_memory_budget);
            let plan = match driver::plan_or_refuse(&c, abstraction.graph(), budget) {
                Ok(p) => p,
                Err(errors) => return input.fail(&errors, json),
            };
            // A budget asked for is checked as synth checks it (without the artifacts,
            // which check does not know): not accepted silently. (With `--ranks`, per rank.)
            if max_memory.is_some() && ranks.is_none() {
                if let Err(errors) = driver::within_budget(&c, plan.estimate, budget) {
                    return input.fail(&errors, json);
                }
            }
            // `--ranks K`: the split, refused where the distributed synthesis does not apply,
            // and a budget asked for checked per rank.
            let split = match ranks {
                None => None,
                Some(k) => match swc::distributed::run::plan(&c, k as usize) {
                    Ok(p) => {
                        if max_memory.is_some() {
                            if let Err(errors) = driver::within_budget(&c, p.estimate, budget) {
                                return input.fail(&errors, json);
                            }
                        }
                        Some(p)
                    }
                    // `mpirun -n 1` runs such a spec single-process: nothing to refuse.
                    Err(_) if k == 1 => None,
                    Err(why) => {
                        let errors = [swc::diag::Error::DistributedInapplicable {
                            at: c.system.precision.span,
                            ranks: k as usize,
                            why,
                        }];
                        return input.fail(&errors, json);
                    }
                },
            };
            let text = if print_certificate {
                report::certificate_snippet(&c)
            } else if json {
                let mut v = report::json_with(&c, &plan);
                if let Some(p) = &split {
                    v["ranks"] = report::ranks_check_json(p);
                }
                v["ok"] = true.into();
                format!("{}\n", serde_json::to_string_pretty(&v).unwrap_or_default())
            } else {
                let mut t = report::text_with(&c, &plan);
                if let Some(p) = &split {
                    t.push_str(&report::ranks_check_text(p));
                }
                t
            };
            let _ = out.write_all(text.as_bytes());
            ExitCode::SUCCESS
        }
        Err(errors) => input.fail(&errors, json),
    }
}

/// `swc debug STAGE SPEC`: the parser's tree, the model or the certified system, as Rust prints it.
pub fn debug(input: &Input, stage: Stage) -> ExitCode {
    let src = &input.src;
    let mut out = std::io::stdout().lock();
    let shown = match stage {
        Stage::Ast => driver::parse(&src.text).map(|a| format!("{a:#?}")),
        Stage::Model => driver::lower(&src.text).map(|m| format!("{m:#?}")),
        Stage::Certified => driver::check(&src.text).map(|c| format!("{c:#?}")),
    };
    match shown {
        Ok(s) => {
            let _ = writeln!(out, "{s}");
            ExitCode::SUCCESS
        }
        Err(errors) => input.fail(&errors, false),
    }
}
