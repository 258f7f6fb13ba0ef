//! The `swc` command line: parses arguments, calls the library, renders diagnostics, sets the
//! exit code (0 success, 1 input rejected, 2 usage; a panic is always a bug).

use clap::{Parser, Subcommand, ValueEnum};
use std::io::{IsTerminal, Write};
use std::path::PathBuf;
use std::process::ExitCode;
use swc::{diag, driver, report};

#[derive(Parser)]
#[command(
    name = "swc",
    version,
    about = "Compile switched-system specs into correct-by-construction controllers"
)]
struct Cli {
    /// When to colour diagnostics.
    #[arg(long, value_enum, default_value_t = Colour::Auto, global = true)]
    color: Colour,
    #[command(subcommand)]
    command: Command,
}

#[derive(Clone, Copy, ValueEnum)]
enum Colour {
    Auto,
    Always,
    Never,
}

#[derive(Subcommand)]
enum Command {
    /// Check the theorem conditions, derive η/ε and report what will be built.
    Check {
        spec: PathBuf,
        /// Print the report as JSON (docs/check-json.md).
        #[arg(long)]
        json: bool,
    },
    /// Print a stage's output, for debugging swc itself.
    Debug {
        #[arg(value_enum)]
        stage: Stage,
        spec: PathBuf,
    },
}

#[derive(Clone, Copy, ValueEnum)]
enum Stage {
    Ast,
    Model,
    Certified,
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    driver::with_stack(move || run(cli))
}

fn run(cli: Cli) -> ExitCode {
    let colour = match cli.color {
        Colour::Always => true,
        Colour::Never => false,
        Colour::Auto => std::io::stderr().is_terminal() && std::env::var_os("NO_COLOR").is_none(),
    };
    let path = match &cli.command {
        Command::Check { spec, .. } | Command::Debug { spec, .. } => spec.clone(),
    };
    let bytes = match std::fs::read(&path) {
        Ok(b) => b,
        Err(e) => {
            eprintln!("error: cannot read `{}`: {e}", path.display());
            return ExitCode::from(1);
        }
    };
    let name = path.display().to_string();
    let fail = |src: &driver::Source, errors: &[diag::Error], json: bool| {
        eprint!(
            "{}",
            diag::render(errors, &src.name, &src.text, colour, 100)
        );
        if json {
            let list: Vec<_> = errors
                .iter()
                .map(|e| {
                    let d = e.describe();
                    let (line, column) = driver::line_col(&src.text, e.span().start);
                    serde_json::json!({"code": d.code, "message": d.message, "help": d.help,
                                       "line": line, "column": column})
                })
                .collect();
            println!("{}", serde_json::json!({"ok": false, "errors": list}));
        }
        ExitCode::from(1)
    };
    let src = match driver::decode(&name, &bytes) {
        Ok(s) => s,
        Err((s, errors)) => {
            return fail(
                &s,
                &errors,
                matches!(cli.command, Command::Check { json: true, .. }),
            );
        }
    };
    let mut out = std::io::stdout().lock();
    match cli.command {
        Command::Check { json, .. } => match driver::check(&src.text) {
            Ok(c) => {
                let text = if json {
                    let mut v = report::json(&c);
                    v["ok"] = true.into();
                    format!("{}\n", serde_json::to_string_pretty(&v).unwrap_or_default())
                } else {
                    report::text(&c)
                };
                let _ = out.write_all(text.as_bytes());
                ExitCode::SUCCESS
            }
            Err(errors) => fail(&src, &errors, json),
        },
        Command::Debug { stage, .. } => {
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
                Err(errors) => fail(&src, &errors, false),
            }
        }
    }
}
