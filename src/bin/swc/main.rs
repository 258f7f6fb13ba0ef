//! The `swc` command line: parses arguments, calls the library, renders diagnostics, sets the
//! exit code (0 success, 1 input rejected, 2 usage; a panic is always a bug).

use clap::{Parser, Subcommand, ValueEnum};
use std::io::{IsTerminal, Write};
use std::path::PathBuf;
use std::process::ExitCode;
use swc::closed_loop::controller::Problem;
use swc::{diag, driver, report};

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
        /// The spec file (`.sw`, docs/language.md).
        spec: PathBuf,
        /// Print the report as JSON (docs/check-json.md).
        #[arg(long)]
        json: bool,
        /// Print only the certificate, as a spec snippet (for `lyapunov … auto`: what was found).
        #[arg(long)]
        print_certificate: bool,
        /// Report for this abstraction (as `swc synth --abstraction`): its estimate, and whether
        /// it applies.
        #[arg(long, value_enum, default_value_t = GraphArg::Auto)]
        abstraction: GraphArg,
        /// The memory budget `auto` chooses under (as `swc synth --max-memory`); a spec whose
        /// abstraction and controller would not fit in it is refused, as synth refuses it.
        #[arg(long, value_parser = driver::parse_bytes)]
        max_memory: Option<u128>,
    },
    /// Build the abstraction, solve the game and write the controller.
    Synth {
        /// The spec file (`.sw`, docs/language.md).
        spec: PathBuf,
        /// Output files (repeat `-o` for several); the format follows each extension: bin, json,
        /// csv, c (writes .c and .h), scots, dot, png, svg; decision trees: tree.json, tree.dot,
        /// tree.c (ctrl.tree.c and ctrl.tree.h: the C controller with the trees, not the table).
        #[arg(short, long, required = true)]
        output: Vec<PathBuf>,
        /// The format of every output, whatever its extension.
        #[arg(long)]
        format: Option<String>,
        /// Print the summary as JSON (the keys of `check --json` plus synthesis counts).
        #[arg(long)]
        json: bool,
        /// Who resolves the abstraction's nondeterminism (overrides the spec's `semantics`).
        #[arg(long, value_enum)]
        semantics: Option<SemanticsArg>,
        /// Refuse to build when the estimated memory exceeds this (e.g. 800M, 4G; default: half the RAM).
        #[arg(long, value_parser = driver::parse_bytes)]
        max_memory: Option<u128>,
        /// What a leaf of the decision trees holds (ctrl.tree.json, .tree.dot, .tree.c).
        #[arg(long, value_enum, default_value_t = LeavesArg::One)]
        tree_leaves: LeavesArg,
        /// The abstraction: computed on demand (implicit: affine modes, at most 8, a dwell time
        /// under 255 periods), stored tables, or chosen by the system (auto). Same controller
        /// either way.
        #[arg(long, value_enum, default_value_t = GraphArg::Auto)]
        abstraction: GraphArg,
    },
    /// Run the closed loop on the real dynamics with the tracking refinement, checking every
    /// guarantee at every sampling instant.
    Simulate {
        /// The spec file (`.sw`, docs/language.md).
        spec: PathBuf,
        /// The controller file `swc synth` wrote (ctrl.bin, or a tree.json).
        controller: PathBuf,
        /// Initial state, comma-separated (e.g. `--from 1.5,5.75`).
        #[arg(
            long,
            value_delimiter = ',',
            allow_hyphen_values = true,
            required = true
        )]
        from: Vec<f64>,
        /// Initial mode (by name); default: the first whose initial state is winning.
        #[arg(long)]
        mode: Option<String>,
        /// Number of sampling periods.
        #[arg(long, default_value_t = 1000)]
        steps: usize,
        /// Which allowed mode to apply.
        #[arg(long, value_enum, default_value_t = PolicyArg::Lazy)]
        policy: PolicyArg,
        /// Write the trajectory as CSV.
        #[arg(short, long)]
        output: Option<PathBuf>,
        /// Dense output: points per period in the CSV (exact flow between samples; 1 = samples only).
        #[arg(long, default_value_t = 1)]
        dense: usize,
    },
    /// Draw a controller map (PNG or SVG by extension), optionally with a trajectory.
    Plot {
        /// The controller file `swc synth` wrote (ctrl.bin, or a tree.json).
        controller: PathBuf,
        /// The picture to write: PNG or SVG, by its extension.
        #[arg(short, long)]
        output: PathBuf,
        /// A trajectory written by `swc simulate -o traj.csv`.
        #[arg(long)]
        trajectory: Option<PathBuf>,
        /// The controller's spec: its safe, avoid and target boxes are outlined.
        #[arg(long)]
        spec: Option<PathBuf>,
        /// The two state variables to draw (x, then y), e.g. `--axes t1,t2` (default: the first two).
        #[arg(long, value_delimiter = ',')]
        axes: Vec<String>,
        /// Where the slice cuts the other state variables, e.g. `--at t3=21` (default: the middle
        /// of the domain; the nearest lattice point is taken).
        #[arg(long, value_delimiter = ',')]
        at: Vec<String>,
    },
    /// Check a controller file against its spec, independently of the synthesis code.
    Verify {
        /// The spec file (`.sw`, docs/language.md).
        spec: PathBuf,
        /// The controller file `swc synth` wrote (ctrl.bin, or a tree.json).
        controller: PathBuf,
    },
    /// Print the header and counts of a controller file.
    Info {
        /// The controller file `swc synth` wrote (ctrl.bin, or a tree.json).
        controller: PathBuf,
    },
    /// Print a stage's output, for debugging swc itself.
    Debug {
        /// The stage whose output to print.
        #[arg(value_enum)]
        stage: Stage,
        /// The spec file (`.sw`, docs/language.md).
        spec: PathBuf,
    },
}

impl Command {
    /// The subcommand's name, for messages.
    fn name(&self) -> &'static str {
        match self {
            Command::Check { .. } => "check",
            Command::Synth { .. } => "synth",
            Command::Simulate { .. } => "simulate",
            Command::Plot { .. } => "plot",
            Command::Verify { .. } => "verify",
            Command::Info { .. } => "info",
            Command::Debug { .. } => "debug",
        }
    }
}

#[derive(Clone, Copy, ValueEnum)]
enum PolicyArg {
    /// Keep the current mode whenever it is allowed.
    Lazy,
    /// The allowed mode with the smallest index.
    First,
}

#[derive(Clone, Copy, ValueEnum)]
enum GraphArg {
    /// The implicit abstraction where it applies, else the stored tables.
    Auto,
    /// Successor and predecessor tables in memory.
    Stored,
    /// Computed on demand: memory per lattice point, not per transition.
    Implicit,
}

impl GraphArg {
    fn graph(self) -> driver::Graph {
        match self {
            GraphArg::Auto => driver::Graph::Auto,
            GraphArg::Stored => driver::Graph::Stored,
            GraphArg::Implicit => driver::Graph::Implicit,
        }
    }
}

#[derive(Clone, Copy, ValueEnum)]
enum LeavesArg {
    /// One mode per leaf (determinized: the allowed mode of smallest index).
    One,
    /// Every mode allowed throughout the leaf (the lazy policy keeps the current one there).
    Sets,
}

#[derive(Clone, Copy, ValueEnum)]
enum SemanticsArg {
    Adversarial,
    Choice,
}

#[derive(Clone, Copy, ValueEnum)]
enum Stage {
    Ast,
    Model,
    Certified,
}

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
        Command::Info { controller } => return info(controller),
        Command::Plot {
            controller,
            output,
            trajectory,
            spec,
            axes,
            at,
        } => {
            return plot(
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
    let bytes = match read_limited(&path, swc::syntax::MAX_SOURCE as u64 + 1) {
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
    let fail = |src: &driver::Source, errors: &[diag::Error], json: bool| {
        err_text!(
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
            out_line!("{}", serde_json::json!({"ok": false, "errors": list}));
        }
        ExitCode::from(1)
    };
    let src = match driver::decode(&name, &bytes) {
        Ok(s) => s,
        Err((s, errors)) => {
            return fail(
                &s,
                &errors,
                matches!(
                    cli.command,
                    Command::Check { json: true, .. } | Command::Synth { json: true, .. }
                ),
            );
        }
    };
    // simulate and verify: the certified spec and the controller synthesized from it.
    let checked_with_controller = |controller: &std::path::Path| {
        let c = driver::check(&src.text).map_err(|errors| fail(&src, &errors, false))?;
        let ctl = controller_for(controller, &src)?;
        // Every header field must be the spec's (verify and simulate use the spec's values).
        if let Some(why) = swc::closed_loop::verify::header_mismatch(&c, &ctl) {
            err_line!(
                "error: `{}` is not this spec's controller: {why}; run `swc synth` again",
                controller.display()
            );
            return Err(ExitCode::from(1));
        }
        Ok::<_, ExitCode>((c, ctl))
    };
    let mut out = std::io::stdout().lock();
    match cli.command {
        Command::Check {
            json,
            print_certificate,
            abstraction,
            max_memory,
            ..
        } => match driver::check(&src.text) {
            Ok(c) => {
                let budget = max_memory.unwrap_or_else(driver::default_memory_budget);
                let plan = match driver::plan_or_refuse(&c, abstraction.graph(), budget) {
                    Ok(p) => p,
                    Err(errors) => return fail(&src, &errors, json),
                };
                // A budget asked for is checked as synth checks it (without the artifacts,
                // which check does not know): not accepted silently.
                if max_memory.is_some() {
                    if let Err(errors) = driver::within_budget(&c, plan.estimate, budget) {
                        return fail(&src, &errors, json);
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
            Err(errors) => fail(&src, &errors, json),
        },
        Command::Synth {
            output,
            format,
            json,
            semantics,
            max_memory,
            tree_leaves,
            abstraction,
            ..
        } => {
            let graph = abstraction.graph();
            let leaves = match tree_leaves {
                LeavesArg::One => swc::closed_loop::tree::Leaves::One,
                LeavesArg::Sets => swc::closed_loop::tree::Leaves::Sets,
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
            let files: Vec<(PathBuf, PathBuf)> = outputs
                .iter()
                .flat_map(|(o, f)| {
                    swc::emit::outputs::files_of(o, *f, &modes, dwell)
                        .into_iter()
                        .map(move |file| (file, o.clone()))
                })
                .collect();
            if let Err(e) = swc::emit::outputs::check(&[&path], &files) {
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
            let wants_tree = outputs.iter().any(|(_, f)| {
                use swc::emit::Format::*;
                matches!(f, TreeJson | TreeDot | TreeC)
            });
            let wants_map = outputs.iter().any(|(_, f)| {
                use swc::emit::Format::*;
                matches!(f, Png | Svg)
            });
            if wants_map || wants_tree {
                if let Ok(c) = driver::check(&src.text) {
                    if wants_map && c.system.dimension() < 2 {
                        err_line!(
                            "error: a controller map needs 2 state variables; {} has {}",
                            c.system.name,
                            c.system.dimension()
                        );
                        return ExitCode::from(1);
                    }
                    if wants_tree && c.system.problem != swc::model::Problem::Safety {
                        err_line!(
                            "error: {}",
                            swc::closed_loop::tree::TreeError::Target(c.system.problem)
                        );
                        return ExitCode::from(1);
                    }
                }
            }
            let mut progress = Progress::new();
            let formats: Vec<swc::emit::Format> = outputs.iter().map(|(_, f)| *f).collect();
            let artifacts =
                |c: &swc::certify::Certified| -> u128 { swc::emit::memory_estimate(c, &formats) };
            let meter = progress.meter.clone();
            let result = driver::synthesize_with(
                &src.text,
                semantics,
                budget,
                graph,
                &artifacts,
                &mut |stage| progress.stage(stage),
                &meter,
            );
            let mut s = match result {
                Ok(s) => s,
                Err(errors) => {
                    progress.finish();
                    return fail(&src, &errors, json);
                }
            };
            progress.stage("write");
            let t = std::time::Instant::now();
            // All outputs land together or none does (an error or Ctrl-C midway leaves the
            // previous files as they were).
            let written =
                swc::emit::all_or_none(|| swc::emit::write_artifacts(&s, &outputs, leaves));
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
        Command::Simulate {
            controller,
            from,
            mode,
            steps,
            policy,
            output,
            dense,
            ..
        } => {
            if let Some(o) = &output {
                let file = (o.clone(), o.clone());
                if let Err(e) = swc::emit::outputs::check(&[&path, &controller], &[file]) {
                    err_line!("error: {e}");
                    return ExitCode::from(1);
                }
            }
            let (c, ctl) = match checked_with_controller(&controller) {
                Ok(pair) => pair,
                Err(code) => return code,
            };
            let mode0 = match &mode {
                None => None,
                Some(m) => match ctl.mode_names.iter().position(|x| x == m) {
                    Some(p) => Some(p),
                    None => {
                        err_line!(
                            "error: no mode `{m}`; the modes are {}",
                            ctl.mode_names.join(", ")
                        );
                        return ExitCode::from(2);
                    }
                },
            };
            let policy = match policy {
                PolicyArg::Lazy => swc::closed_loop::simulate::Policy::Lazy,
                PolicyArg::First => swc::closed_loop::simulate::Policy::First,
            };
            // The trajectory is held in memory (and its CSV text with -o): refuse, before
            // running, what would not fit in half the RAM. Per point: n coordinates, the
            // symbolic state and bookkeeping (~16n + 64 bytes), twice that with the CSV.
            let n = ctl.dimension() as u128;
            let points = (steps as u128 + 1) * (dense.max(1) as u128);
            let per_point = (16 * n + 64) * if output.is_some() { 3 } else { 1 };
            let need = points.saturating_mul(per_point);
            let budget = driver::default_memory_budget();
            if need > budget {
                err_line!(
                    "error: --steps {steps} with --dense {dense} would hold {} points ({} of trajectory), more than the budget of {}: simulate fewer periods (or fewer dense points), in several runs if needed",
                    report::count(points),
                    report::bytes(need),
                    report::bytes(budget)
                );
                return ExitCode::from(2);
            }
            let t = match swc::closed_loop::simulate::simulate_dense(
                &c, &ctl, &from, mode0, steps, policy, dense,
            ) {
                Ok(t) => t,
                Err(e) => {
                    use swc::closed_loop::simulate::StartError::*;
                    err_line!(
                        "error: cannot start from {from:?}: {}",
                        match e {
                            Dimension { expected, found } => format!(
                                "the spec has {expected} state variables, --from gives {found}"
                            ),
                            OutsideDomain =>
                                "its nearest lattice point is outside the controller's domain"
                                    .into(),
                            NotWinning => match mode0 {
                                Some(p) => format!(
                                    "it is not in the controller's winning set in mode {}",
                                    ctl.mode_names[p]
                                ),
                                None =>
                                    "it is not in the controller's winning set in any mode".into(),
                            },
                            NoSuchMode(p) => format!("no mode {p}"),
                        }
                    );
                    if matches!(e, NotWinning | OutsideDomain) {
                        if let Some((x, p)) =
                            swc::closed_loop::simulate::nearest_winning_start(&ctl, &from, mode0)
                        {
                            let at = x.iter().map(|v| v.to_string()).collect::<Vec<_>>();
                            err_line!(
                                "  the nearest winning start is [{}] in mode {}: --from {} --mode {}",
                                at.join(", "),
                                ctl.mode_names[p],
                                at.join(","),
                                ctl.mode_names[p]
                            );
                        } else {
                            err_line!("  no state of this controller is winning");
                        }
                    }
                    return ExitCode::from(1);
                }
            };
            if let Some(path) = &output {
                let csv = swc::closed_loop::simulate::csv(
                    &t,
                    &ctl.state_names,
                    &ctl.mode_names,
                    ctl.tau_s,
                );
                if let Err(e) = swc::emit::write_atomic(path, csv.as_bytes()) {
                    err_line!("error: cannot write `{}`: {e}", path.display());
                    return ExitCode::from(1);
                }
            }
            let max = t.samples.iter().map(|s| s.distance).fold(0.0, f64::max);
            let switches = t
                .samples
                .windows(2)
                .filter(|w| w[0].mode != w[1].mode)
                .count();
            let _ = writeln!(
                out,
                "swc simulate: {} periods of τs = {} from {from:?}",
                t.samples.len().saturating_sub(1),
                report::num(ctl.tau_s)
            );
            let _ = writeln!(
                out,
                "  max ‖x − q‖       {} (ε = {})",
                report::num(max),
                report::num(c.epsilon)
            );
            let _ = writeln!(out, "  switches          {switches}");
            // `--mode` names the current mode at the start; the controller may not allow it.
            if let (Some(p), Some(first)) = (mode0, t.samples.first()) {
                if first.mode != p {
                    let _ = writeln!(
                        out,
                        "  note              mode `{}` (--mode) is not allowed at the start; the controller applied `{}` first",
                        ctl.mode_names[p], ctl.mode_names[first.mode]
                    );
                }
            }
            match (ctl.problem, t.reached, t.bound) {
                (Problem::ReachAvoid, Some(k), Some(b)) => {
                    let _ = writeln!(
                        out,
                        "  target reached    at period {k} (guaranteed by period {b}); the run stops there"
                    );
                }
                (Problem::ReachStay, Some(k), Some(b)) => {
                    let last = t.samples.len().saturating_sub(1);
                    let after = if t.violation.is_none() {
                        format!(" and not left in the {} periods after", last - k.min(last))
                    } else {
                        String::new()
                    };
                    let _ = writeln!(
                        out,
                        "  target entered    at period {k} (guaranteed by period {b}){after}"
                    );
                }
                (Problem::Recurrence, Some(k), Some(b)) => {
                    let gap = t.largest_gap().map_or("one visit only".to_string(), |g| {
                        format!("at most {g} periods apart")
                    });
                    let _ = writeln!(
                        out,
                        "  target visited    {} times, first at period {k} (guaranteed by period {b}), {gap} (guaranteed at most {})",
                        t.visits.len(),
                        t.gap_bound.unwrap_or(0)
                    );
                }
                (_, None, Some(b)) if t.violation.is_none() => {
                    let _ = writeln!(
                        out,
                        "  target not yet reached in {steps} periods (guaranteed by period {b}: run at least that long)"
                    );
                }
                _ => {}
            }
            match t.violation {
                None => {
                    let _ = writeln!(out, "  every guarantee held at every sampling instant");
                    if !t.dense.is_empty() {
                        let _ = writeln!(
                            out,
                            "  and at the {} dense points between them (the sets with ε + δ, δ = {})",
                            t.dense.len(),
                            report::num(
                                swc::closed_loop::guarantee::guarantees(&c)
                                    .between
                                    .excursion
                            )
                        );
                    }
                    ExitCode::SUCCESS
                }
                Some(v) => {
                    err_line!("error: a guarantee was broken: {v}");
                    ExitCode::from(1)
                }
            }
        }
        Command::Verify { controller, .. } => {
            let (c, ctl) = match checked_with_controller(&controller) {
                Ok(pair) => pair,
                Err(code) => return code,
            };
            match swc::closed_loop::verify::verify(&c, &ctl) {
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
        Command::Info { .. } | Command::Plot { .. } => {
            unreachable!("handled before reading a spec")
        }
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

/// The largest trajectory CSV `swc plot --trajectory` reads.
const TRAJECTORY_LIMIT: u64 = 1 << 30;

/// At most `limit` bytes of the file at `path` (an endless one, like `/dev/zero`, included).
fn read_limited(path: &std::path::Path, limit: u64) -> std::io::Result<Vec<u8>> {
    use std::io::Read as _;
    let mut bytes = Vec::new();
    std::fs::File::open(path)?
        .take(limit)
        .read_to_end(&mut bytes)?;
    Ok(bytes)
}

/// `swc info CTRL` (ctrl.bin or a tree file).
fn info(path: &std::path::Path) -> ExitCode {
    match swc::emit::read_controller(path) {
        Ok(l) => {
            out_text!(
                "{}",
                report::info_text(
                    &l.controller,
                    l.trees.as_ref(),
                    &path.display().to_string(),
                    l.bytes
                )
            );
            ExitCode::SUCCESS
        }
        Err(e) => {
            err_line!("error: {e}");
            ExitCode::from(1)
        }
    }
}

/// A spinner per stage on stderr, shown only on a terminal and only once a stage has run for a
/// second (short runs print nothing).
struct Progress {
    bar: Option<indicatif::ProgressBar>,
    terminal: bool,
    /// What the stages count (rows, points, states), read by the display thread.
    meter: std::sync::Arc<swc::progress::Meter>,
}

impl Progress {
    fn new() -> Progress {
        Progress {
            bar: None,
            terminal: std::io::stderr().is_terminal(),
            meter: Default::default(),
        }
    }

    /// A new stage: after a second (so that short runs print nothing), a bar with counts and
    /// an ETA while the stage's current phase has a known total, else a spinner with the count.
    fn stage(&mut self, name: &'static str) {
        self.finish();
        self.meter.start("", 0);
        if !self.terminal {
            return;
        }
        let bar = indicatif::ProgressBar::hidden();
        let spinner =
            indicatif::ProgressStyle::with_template("{spinner} {msg} {human_pos} ({elapsed})")
                .unwrap_or_else(|_| indicatif::ProgressStyle::default_spinner());
        let counted = indicatif::ProgressStyle::with_template(
            "{msg} [{bar:30}] {human_pos}/{human_len} {prefix}",
        )
        .map(|s| s.progress_chars("=> "))
        .unwrap_or_else(|_| indicatif::ProgressStyle::default_bar());
        bar.set_style(spinner.clone());
        bar.set_message(name);
        // Reveal the bar after a second, from a timer thread that then follows the meter until
        // the bar is finished (a finished bar stays hidden).
        let shown = bar.clone();
        let meter = self.meter.clone();
        std::thread::spawn(move || {
            std::thread::sleep(std::time::Duration::from_secs(1));
            if shown.is_finished() {
                return;
            }
            shown.set_draw_target(indicatif::ProgressDrawTarget::stderr());
            shown.enable_steady_tick(std::time::Duration::from_millis(120));
            let mut last = ("", u64::MAX);
            // The phase's first sight (time, count): the ETA is the rate since then, extended
            // to the total (indicatif's own estimate lags when counts arrive in large chunks).
            let mut seen = (std::time::Instant::now(), 0u64);
            while !shown.is_finished() {
                let (phase, done, total) = meter.read();
                if (phase, total) != last {
                    last = (phase, total);
                    seen = (std::time::Instant::now(), done);
                    shown.reset();
                    shown.set_style(if total > 0 {
                        counted.clone()
                    } else {
                        spinner.clone()
                    });
                    shown.set_length(total);
                    shown.set_message(if phase.is_empty() {
                        name.to_string()
                    } else {
                        format!("{name} ({phase})")
                    });
                }
                shown.set_position(done);
                if total > 0 {
                    let secs = seen.0.elapsed().as_secs_f64();
                    let rate = (done.saturating_sub(seen.1)) as f64 / secs.max(1e-3);
                    shown.set_prefix(if rate > 0.0 && secs >= 0.5 {
                        let left = (total.saturating_sub(done)) as f64 / rate;
                        format!("({:.0} s, about {:.0} s left)", secs, left.ceil())
                    } else {
                        format!("({:.0} s)", secs)
                    });
                }
                std::thread::sleep(std::time::Duration::from_millis(200));
            }
        });
        self.bar = Some(bar);
    }

    fn finish(&mut self) {
        if let Some(b) = self.bar.take() {
            b.finish_and_clear();
        }
    }
}

/// `swc plot CTRL -o map.png [--trajectory traj.csv]`.
fn plot(
    controller: &std::path::Path,
    output: &std::path::Path,
    trajectory: Option<&std::path::Path>,
    spec: Option<&std::path::Path>,
    axes: &[String],
    at: &[String],
    colour: bool,
) -> ExitCode {
    let inputs: Vec<&std::path::Path> = [Some(controller), trajectory, spec]
        .into_iter()
        .flatten()
        .collect();
    let file = (output.to_path_buf(), output.to_path_buf());
    if let Err(e) = swc::emit::outputs::check(&inputs, &[file]) {
        err_line!("error: {e}");
        return ExitCode::from(1);
    }
    let ctl = match load(controller) {
        Ok(c) => c,
        Err(code) => return code,
    };
    let index = |name: &str| -> Result<usize, ExitCode> {
        ctl.state_names
            .iter()
            .position(|x| x == name)
            .ok_or_else(|| {
                err_line!(
                    "error: no state variable `{name}`; the controller's are {}",
                    ctl.state_names.join(", ")
                );
                ExitCode::from(2)
            })
    };
    let pair = match axes {
        [] => (0, 1),
        [x, y] => match (index(x), index(y)) {
            (Ok(a), Ok(b)) => (a, b),
            (Err(code), _) | (_, Err(code)) => return code,
        },
        _ => {
            err_line!(
                "error: --axes takes two state variables, e.g. --axes {}",
                ctl.state_names.join(",")
            );
            return ExitCode::from(2);
        }
    };
    let mut cut = vec![None; ctl.dimension()];
    for item in at {
        let Some((name, value)) = item.split_once('=') else {
            err_line!(
                "error: --at takes name=value, e.g. --at {}=0; got `{item}`",
                ctl.state_names.last().map_or("x", |s| s)
            );
            return ExitCode::from(2);
        };
        let j = match index(name.trim()) {
            Ok(j) => j,
            Err(code) => return code,
        };
        match value.trim().parse::<f64>() {
            Ok(v) if v.is_finite() => cut[j] = Some(v),
            _ => {
                err_line!("error: --at {item}: `{value}` is not a number");
                return ExitCode::from(2);
            }
        }
    }
    let certified = match spec {
        None => None,
        Some(path) => {
            let text = match read_limited(path, swc::syntax::MAX_SOURCE as u64 + 1) {
                Ok(b) => b,
                Err(e) => {
                    err_line!("error: cannot read `{}`: {e}", path.display());
                    return ExitCode::from(1);
                }
            };
            let src = match driver::decode(&path.display().to_string(), &text) {
                Ok(s) => s,
                Err((s, errors)) => {
                    err_text!("{}", diag::render(&errors, &s.name, &s.text, colour, 100));
                    return ExitCode::from(1);
                }
            };
            if swc::closed_loop::controller::spec_hash(&src.text) != ctl.spec_hash {
                err_line!(
                    "error: `{}` was synthesized from another spec than `{}`; run `swc synth` again",
                    controller.display(),
                    path.display()
                );
                return ExitCode::from(1);
            }
            match driver::check(&src.text) {
                Ok(c) => Some(c),
                Err(errors) => {
                    err_text!(
                        "{}",
                        diag::render(&errors, &src.name, &src.text, colour, 100)
                    );
                    return ExitCode::from(1);
                }
            }
        }
    };
    let (map, overlay) = match swc::emit::plot::view(&ctl, certified.as_ref(), pair, &cut) {
        Ok(v) => v,
        Err(e) => {
            err_line!("error: cannot draw `{}`: {e}", output.display());
            return ExitCode::from(1);
        }
    };
    let samples = match trajectory {
        None => None,
        Some(t) => {
            // A trajectory CSV is at most 1 GiB (a million-period run is about 60 MiB).
            let text = match read_limited(t, TRAJECTORY_LIMIT + 1).and_then(|b| {
                if b.len() as u64 > TRAJECTORY_LIMIT {
                    return Err(std::io::Error::other("larger than 1 GiB"));
                }
                String::from_utf8(b).map_err(|_| std::io::Error::other("not UTF-8 text"))
            }) {
                Ok(s) => s,
                Err(e) => {
                    err_line!("error: cannot read `{}`: {e}", t.display());
                    return ExitCode::from(1);
                }
            };
            // What parsing will hold, against the budget (issue 27: a 999 MiB CSV aborted the
            // process allocating 5 GiB): every line becomes a sample with two state vectors.
            let lines = text.bytes().filter(|&b| b == b'\n').count() as u128 + 1;
            let per_sample = std::mem::size_of::<swc::closed_loop::simulate::Sample>() as u128
                + 2 * (8 * ctl.dimension() as u128 + 16);
            let need = lines * per_sample + text.len() as u128;
            let budget = driver::default_memory_budget();
            if need > budget {
                err_line!(
                    "error: `{}` holds {} lines, about {} once read, more than the memory budget of {}: plot a shorter run (`swc simulate --steps`)",
                    t.display(),
                    report::count(lines),
                    report::bytes(need),
                    report::bytes(budget)
                );
                return ExitCode::from(1);
            }
            match swc::closed_loop::simulate::parse_csv(&text, &ctl.state_names, &ctl.mode_names) {
                Ok(s) => Some(s),
                Err(e) => {
                    err_line!("error: `{}`: {e}", t.display());
                    return ExitCode::from(1);
                }
            }
        }
    };
    // The trajectory on the picture's two axes.
    let samples = samples.map(|t| {
        t.into_iter()
            .map(|mut s| {
                if s.x.len() == ctl.dimension() {
                    s.x = vec![s.x[pair.0], s.x[pair.1]];
                }
                s
            })
            .collect::<Vec<_>>()
    });
    match swc::emit::plot::controller_map(&map, output, samples.as_deref(), &overlay) {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            err_line!("error: cannot draw `{}`: {e}", output.display());
            ExitCode::from(1)
        }
    }
}

/// Reads a controller file: ctrl.bin, or a tree file (the controller its trees define).
fn load(path: &std::path::Path) -> Result<swc::closed_loop::controller::Controller, ExitCode> {
    let ctl = if swc::emit::is_tree_file(path) {
        swc::emit::read_tree_file(path)
            .map(|l| l.controller)
            .map_err(|e| {
                err_line!("error: {e}");
                ExitCode::from(1)
            })?
    } else {
        swc::emit::bin::read(path).map_err(|e| {
            err_line!("error: cannot use `{}`: {e}", path.display());
            ExitCode::from(1)
        })?
    };
    // Its names are printed (headers, mismatches, maps): never a control character.
    if let Some(why) = swc::emit::unprintable_name(&ctl) {
        err_line!(
            "error: `{}` is not a valid swc controller: {why}",
            path.display()
        );
        return Err(ExitCode::from(1));
    }
    Ok(ctl)
}

/// Reads a controller file and checks that it was synthesized from this spec (by hash).
fn controller_for(
    path: &std::path::Path,
    src: &driver::Source,
) -> Result<swc::closed_loop::controller::Controller, ExitCode> {
    let ctl = load(path)?;
    let hash = swc::closed_loop::controller::spec_hash(&src.text);
    if ctl.spec_hash != hash {
        err_line!(
            "error: `{}` was synthesized from another spec (hash {:016x}, `{}` has {hash:016x}); run `swc synth` again",
            path.display(),
            ctl.spec_hash,
            src.name,
        );
        return Err(ExitCode::from(1));
    }
    Ok(ctl)
}
