//! The `swc` command line: parses arguments, calls the library, renders diagnostics, sets the
//! exit code (0 success, 1 input rejected, 2 usage; a panic is always a bug). This file reads
//! the spec and hands it to the subcommand's file; `args.rs` is the grammar.

use args::{Cli, Colour, Command};
use clap::Parser;
use input::Input;
use std::io::{IsTerminal, Write};
use std::process::ExitCode;
use swc::driver;

// Text to stdout or stderr, ignoring write errors: a closed pipe (`swc info x.bin | head -c 10`)
// ends the output quietly instead of panicking, as command-line tools do; the exit code is
// still the command's.
macro_rules! out_line {
    ($($t:tt)*) => {{ let _ = writeln!(std::io::stdout(), $($t)*); }};
}
macro_rules! out_text {
    ($($t:tt)*) => {{ let _ = write!(std::io::stdout(), $($t)*); }};
}
macro_rules! err_line {
    ($($t:tt)*) => {{ let _ = writeln!(std::io::stderr(), $($t)*); }};
}
macro_rules! err_text {
    ($($t:tt)*) => {{ let _ = write!(std::io::stderr(), $($t)*); }};
}

// After the macros, which the files below use.
mod args;
mod check;
mod cover;
mod info;
mod input;
mod plot;
mod progress;
#[cfg(feature = "mpi")]
mod ranks;
mod simulate;
mod synth;
mod verify;

fn main() -> ExitCode {
    // Ctrl-C (and SIGTERM, SIGHUP): no temporary file is left behind; the final names are only
    // ever complete files (written by rename). Exit status 130, as a shell reports SIGINT.
    let _ = ctrlc::set_handler(|| {
        swc::emit::remove_pending();
        // On a terminal the progress line may be showing: clear it first (carriage return,
        // erase line), so the message stands on a line of its own.
        let mut err = std::io::stderr();
        if err.is_terminal() {
            let _ = write!(err, "\r\x1b[2K");
        }
        let _ = writeln!(err, "swc: interrupted");
        std::process::exit(130);
    });
    let cli = Cli::parse();
    // Before any parallel work creates the default pool.
    if let Some(n) = cli.threads {
        if let Err(e) = rayon::ThreadPoolBuilder::new()
            .num_threads(n.into())
            .build_global()
        {
            let _ = writeln!(std::io::stderr(), "error: cannot start {n} threads: {e}");
            return ExitCode::from(1);
        }
    }
    // A large buffer the system refuses (swc::memory) abandons the work; what the driver has not
    // already reported as `swc::lattice::memory_refused` (loading or writing a huge controller)
    // ends here, with no temporary file left, instead of an abort.
    swc::memory::quiet_when_exhausted();
    match swc::memory::guard(move || driver::with_stack(move || run(cli))) {
        Ok(code) => code,
        Err(e) => {
            swc::emit::remove_pending();
            let _ = writeln!(
                std::io::stderr(),
                "error[swc::lattice::memory_refused]: the system refused {} of memory; nothing was written\n  help: free memory or raise this process's limit (ulimit -v, a container's)",
                swc::numfmt::bytes(e.bytes)
            );
            ExitCode::from(1)
        }
    }
}

fn run(cli: Cli) -> ExitCode {
    let colour = match cli.color {
        Colour::Always => true,
        Colour::Never => false,
        Colour::Auto => std::io::stderr().is_terminal() && std::env::var_os("NO_COLOR").is_none(),
    };
    let path = match &cli.command {
        Command::Check { spec, .. }
        | Command::Debug { spec, .. }
        | Command::Synth { spec, .. }
        | Command::Simulate { spec, .. }
        | Command::Verify { spec, .. } => spec.clone(),
        Command::Info { controller } => return info::info(controller),
        Command::Plot {
            controller,
            output,
            trajectory,
            spec,
            axes,
            at,
        } => {
            return plot::plot(
                controller,
                output,
                trajectory.as_deref(),
                spec.as_deref(),
                axes,
                at,
                colour,
            );
        }
    };
    // At most one byte past the 1 MiB limit is read (then `decode` reports the size).
    let bytes = match input::read_limited(&path, swc::syntax::MAX_SOURCE as u64 + 1) {
        Ok(b) => b,
        Err(e) => {
            err_line!("error: cannot read `{}`: {e}", path.display());
            return ExitCode::from(1);
        }
    };
    if bytes.starts_with(&swc::emit::bin::MAGIC) {
        err_line!(
            "error: `{}` is a controller file, not a spec: the spec comes first (swc {} SPEC CTRL)",
            path.display(),
            cli.command.name()
        );
        return ExitCode::from(2);
    }
    let name = path.display().to_string();
    let src = match driver::decode(&name, &bytes) {
        Ok(s) => s,
        Err((s, errors)) => {
            let json = matches!(
                cli.command,
                Command::Check { json: true, .. } | Command::Synth { json: true, .. }
            );
            return input::fail(&s, &errors, json, colour);
        }
    };
    let input = Input { path, src, colour };
    match cli.command {
        Command::Check {
            json,
            print_certificate,
            abstraction,
            max_memory,
            ranks,
            ..
        } => check::check(
            &input,
            check::Asked {
                json,
                print_certificate,
                abstraction,
                max_memory,
                ranks,
            },
        ),
        Command::Debug { stage, .. } => check::debug(&input, stage),
        Command::Synth {
            output,
            format,
            json,
            semantics,
            max_memory,
            tree_leaves,
            abstraction,
            abstraction_cache,
            ..
        } => synth::synth(
            &input,
            synth::Args {
                output,
                format,
                json,
                semantics,
                max_memory,
                tree_leaves,
                abstraction,
                abstraction_cache,
            },
        ),
        Command::Simulate {
            controller,
            from,
            mode,
            steps,
            policy,
            output,
            dense,
            disturbance,
            noise,
            seed,
            ..
        } => simulate::simulate(
            &input,
            simulate::Args {
                controller,
                from,
                mode,
                steps,
                policy,
                output,
                dense,
                disturbance,
                noise,
                seed,
            },
        ),
        Command::Verify { controller, .. } => verify::verify(&input, &controller),
        Command::Info { .. } | Command::Plot { .. } => {
            unreachable!("handled before reading a spec")
        }
    }
}
