//! `swc check` (the theorem conditions, η/ε and the plan) and `swc debug` (a stage's output).

use crate::args::{GraphArg, Stage};
use crate::input::Input;
use std::io::Write;
use std::process::ExitCode;
use swc::{driver, report};

/// `swc check SPEC`: the report as text or JSON, or the certificate as a spec snippet.
pub fn check(
    input: &Input,
    json: bool,
    print_certificate: bool,
    abstraction: GraphArg,
    max_memory: Option<u128>,
) -> ExitCode {
    let src = &input.src;
    if driver::is_uncertified(&src.text) && !print_certificate {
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
            // which check does not know): not accepted silently.
            if max_memory.is_some() {
                if let Err(errors) = driver::within_budget(&c, plan.estimate, budget) {
                    return input.fail(&errors, json);
                }
            }
            let text = if print_certificate {
                report::certificate_snippet(&c)
            } else if json {
                let mut v = report::json_with(&c, &plan);
                v["ok"] = true.into();
                format!("{}\n", serde_json::to_string_pretty(&v).unwrap_or_default())
            } else {
                report::text_with(&c, &plan)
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
