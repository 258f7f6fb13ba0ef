//! Sequences the stages: source bytes → AST → model → certified system. Used by the CLI and by
//! the tests, so both exercise exactly the same path. Reads input; writes nothing.

use crate::certify::{self, Certified};
use crate::diag::{Error, Span};
use crate::model::{self, System};
use crate::syntax::{self, ast};

/// A spec's text as given, decoded.
#[derive(Clone, Debug)]
pub struct Source {
    pub name: String,
    pub text: String,
}

/// Decodes spec bytes; invalid UTF-8 is an error pointing at the first bad byte.
pub fn decode(name: &str, bytes: &[u8]) -> Result<Source, (Source, Vec<Error>)> {
    // A UTF-8 byte-order mark (some editors write one) is not part of the spec.
    let bytes = bytes.strip_prefix(b"\xEF\xBB\xBF").unwrap_or(bytes);
    match std::str::from_utf8(bytes) {
        Ok(t) => Ok(Source {
            name: name.to_string(),
            text: line_ends(t),
        }),
        Err(e) => {
            let at = e.valid_up_to();
            let lossy = Source {
                name: name.to_string(),
                text: String::from_utf8_lossy(bytes).into_owned(),
            };
            // The lossy text has the same prefix, so the offset is valid in it.
            Err((
                lossy,
                vec![Error::NotUtf8 {
                    at: Span::new(at, at + 1),
                }],
            ))
        }
    }
}

/// Old Mac line ends (a lone CR) read as LF, byte for byte (so every offset stays the same):
/// a `//` comment ends at the end of its line, and errors are reported on the right line.
fn line_ends(t: &str) -> String {
    if !t.contains('\r') {
        return t.to_string();
    }
    let b = t.as_bytes();
    let out: Vec<u8> = (0..b.len())
        .map(|i| {
            if b[i] == b'\r' && b.get(i + 1) != Some(&b'\n') {
                b'\n'
            } else {
                b[i]
            }
        })
        .collect();
    String::from_utf8(out).unwrap_or_else(|_| t.to_string())
}

/// Stage 1.
pub fn parse(src: &str) -> Result<ast::Spec, Vec<Error>> {
    syntax::parse(src).map_err(|e| vec![e])
}

/// Stages 1–2.
pub fn lower(src: &str) -> Result<System, Vec<Error>> {
    model::lower(&parse(src)?)
}

/// Stages 1–3: everything `swc check` does. Past 2³² − 1 symbolic states only the implicit
/// abstraction's safety game of Thm 4.1 can number the states (in 64 bits); anything else is
/// refused here, so that `check` accepts exactly what `synth` can build.
pub fn check(src: &str) -> Result<Certified, Vec<Error>> {
    let c = certify::check(lower(src)?)?;
    // The implicit abstraction numbers points in 64 bits for the safety game of Thm 4.1 only
    // (with a dwell time, the threshold game's rows are u32).
    let wide_implicit = c.dwell_steps.is_none() && why_not_implicit(&c).is_none();
    if c.symbolic_states > certify::MAX_SYMBOLIC_STATES && !wide_implicit {
        return Err(too_many_states(&c));
    }
    Ok(c)
}

/// `swc::lattice::too_many_states` for `c`.
fn too_many_states(c: &Certified) -> Vec<Error> {
    vec![Error::TooManyStates {
        at: c.system.precision.span,
        dwell: c.system.dwell.map(|d| d.span),
        states: c.symbolic_states,
        points: c.lattice_points,
        limit: certify::MAX_SYMBOLIC_STATES,
    }]
}

/// Why the implicit abstraction and its games cannot solve `c` (`None`: they can).
fn why_not_implicit(c: &Certified) -> Option<String> {
    use crate::abstraction::implicit::{Implicit, Inapplicable};
    if !crate::synthesis::implicit_game(c) {
        return Some(
            "it solves games of at most 8 modes, with a dwell time under 255 periods and at most 2³² lattice points × modes, and a target within 2³² − 1 symbolic states"
                .to_string(),
        );
    }
    match Implicit::new(c) {
        Ok(_) => None,
        Err(Inapplicable::Nonlinear(p)) => Some(format!(
            "mode {} is nonlinear (the implicit abstraction needs affine modes)",
            c.system.modes[p].name
        )),
        Err(Inapplicable::IllConditioned(p)) => Some(format!(
            "mode {}'s flow is too ill-conditioned for its predecessor enumeration",
            c.system.modes[p].name
        )),
        Err(Inapplicable::Costly { mode, candidates }) => Some(format!(
            "mode {}'s flow is nearly singular along a direction that is not an axis: its predecessor enumeration may try {} candidates per lattice point, more than {} per successor",
            c.system.modes[mode].name,
            crate::numfmt::num(candidates),
            crate::abstraction::implicit::MOST_CANDIDATES_PER_SUCCESSOR
        )),
    }
}

/// Runs `f` on a thread with a large stack: the recursive stages are bounded by
/// [`syntax::MAX_DEPTH`], and this makes that bound comfortably safe.
pub fn with_stack<T: Send + 'static>(f: impl FnOnce() -> T + Send + 'static) -> T {
    std::thread::Builder::new()
        .stack_size(256 << 20)
        .spawn(f)
        .expect("spawning the worker thread")
        .join()
        .unwrap_or_else(|p| std::panic::resume_unwind(p))
}

pub use crate::diag::line_col;

/// Stored tables estimated above this many bytes are left for the implicit abstraction by
/// `auto` where it applies, even when they fit the budget (see [`plan`]).
pub const LARGE_STORED: u128 = 1 << 30;

/// Which abstraction `swc synth` builds (`--abstraction`).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub enum Graph {
    /// The implicit one where it applies and pays (see [`plan`]), else the stored tables.
    #[default]
    Auto,
    /// Successor tables (and predecessor tables for the games), as `abstraction::build`.
    Stored,
    /// Computed on demand (`abstraction::implicit`): affine modes, the safety game of Thm 4.1.
    Implicit,
}

/// What `swc synth` will build for a certified system, and the memory it will need.
#[derive(Clone, Debug, PartialEq)]
pub struct Plan {
    /// The implicit abstraction (else the stored tables).
    pub implicit: bool,
    /// Upper estimate of the bytes the abstraction, the game and ctrl.bin need.
    pub estimate: u128,
}

/// The abstraction `choice` selects for `c` under the memory budget `budget`, or why the
/// implicit one cannot be used when it was asked for.
///
/// `auto` takes the implicit abstraction where it applies for the safety games (with or without
/// a dwell time), in any dimension. It needs 3× to 10× less memory, and is about as fast in 2-D
/// and faster in 3-D (same binary, interleaved medians of 41 runs, 2026-12-22: boost 43 against
/// 46 ms and 8.1 against 28 MiB; the paper's dwell example 121 against 114 ms and 10.8 against
/// 46 MiB; heater3 0.08 against 0.23 s; f3eb563, before the implicit abstraction, took 46 and
/// 147 ms). The target games are slower on the implicit
/// abstraction (a sequential backward search that enumerates predecessors: heater3 with a
/// target, 0.77 s and 19 MB against 0.58 s and 99 MB), so there it is taken only where the
/// stored tables would not fit the budget or would need more than [`LARGE_STORED`]; and a
/// target game *with a dwell time* keeps a counter per action slot of the product either way,
/// so the implicit path saves little there (the patrol spec at η/4: 1.35 GB against 1.89 GB,
/// 39 s against 21 s): it is taken only past the budget.
pub fn plan(c: &Certified, choice: Graph, budget: u128) -> Result<Plan, String> {
    let why_not = why_not_implicit(c);
    let wide = c.symbolic_states > certify::MAX_SYMBOLIC_STATES;
    let implicit = match (choice, &why_not) {
        // (`check` refused a wide spec the implicit abstraction does not solve, and
        // `synthesize_with` a wide one forced onto the stored tables.)
        (Graph::Auto, None) if wide => true,
        (Graph::Stored, _) => false,
        (Graph::Implicit, Some(why)) => return Err(why.clone()),
        (Graph::Implicit, None) => true,
        (Graph::Auto, w) => {
            let dwell_target = c.reach.is_some() && c.dwell_steps.is_some();
            w.is_none()
                && (c.reach.is_none()
                    || c.memory_estimate > budget
                    || (c.memory_estimate > LARGE_STORED && !dwell_target))
        }
    };
    let estimate = if implicit {
        certify::implicit_memory_estimate(
            c.lattice_points,
            c.modes.len(),
            c.dwell_steps.map(|n| n as u128),
            c.lattice.most_successors(),
            c.system.problem,
        )
    } else {
        c.memory_estimate
    };
    Ok(Plan { implicit, estimate })
}

/// Everything `swc synth` computed, with the time of each stage.
pub struct Synthesis {
    pub certified: Certified,
    /// The transitions of the abstraction (the implicit one counts those leaving safe points).
    pub transitions: usize,
    /// Whether the abstraction was implicit (computed on demand, nothing stored).
    pub implicit: bool,
    /// Bytes of the abstraction's successor tables (0 for the implicit abstraction).
    pub graph_bytes: usize,
    pub controller: crate::closed_loop::controller::Controller,
    pub semantics: ast::Semantics,
    /// What the consistency check before writing covered (`synthesis::audit`).
    pub audit: crate::synthesis::audit::Audited,
    /// (stage, seconds) in pipeline order.
    pub stage_seconds: Vec<(&'static str, f64)>,
    /// With `--abstraction-cache`: whether the abstraction was read from the file or written
    /// to it.
    pub cache: Option<crate::abstraction::cache::CacheUse>,
}

/// [`plan`], with its refusals as diagnostics: the stored tables asked for past 2³² − 1
/// symbolic states, the implicit abstraction asked for where it does not apply.
pub fn plan_or_refuse(c: &Certified, graph: Graph, budget: u128) -> Result<Plan, Vec<Error>> {
    if graph == Graph::Stored && c.symbolic_states > certify::MAX_SYMBOLIC_STATES {
        return Err(too_many_states(c));
    }
    plan(c, graph, budget).map_err(|why| {
        vec![Error::ImplicitInapplicable {
            at: c.system.precision.span,
            why,
        }]
    })
}

/// Refuses an `estimate` of bytes beyond the machine (whatever the budget; checked first: it
/// names the machine, not the flag, as the limit) or beyond `max_memory`. `synth` before the
/// work, and `check --max-memory`, which says so instead of accepting silently.
pub fn within_budget(c: &Certified, estimate: u128, max_memory: u128) -> Result<(), Vec<Error>> {
    let at = c.system.precision.span;
    within_machine(at, estimate, max_memory, c.symbolic_states)?;
    if estimate > max_memory {
        return Err(vec![Error::MemoryBudget {
            at,
            estimate,
            budget: max_memory,
            states: c.symbolic_states,
        }]);
    }
    Ok(())
}

/// The machine's and the process's limits, whatever the budget (checked first: they name the
/// machine, not the flag, as the limit): `estimate` bytes beyond the RAM and swap, or beyond
/// what ulimit -v or a cgroup leave the process (the allocator or the kernel would end the work
/// midway), unless `max_memory` stays below them.
fn within_machine(
    at: Span,
    estimate: u128,
    max_memory: u128,
    states: u128,
) -> Result<(), Vec<Error>> {
    if let Some(machine) = machine_memory() {
        if estimate > machine && max_memory > machine {
            return Err(vec![Error::MemoryMachine {
                at,
                estimate,
                machine,
                states,
            }]);
        }
    }
    if let Some((room, which)) = crate::memory::process_limit() {
        if estimate > room && max_memory > room {
            return Err(vec![Error::MemoryLimit {
                at,
                estimate,
                room,
                which,
                states,
            }]);
        }
    }
    Ok(())
}

/// Stages 1–5: check, refuse what will not fit in `max_memory` bytes, abstract, solve.
/// `on_stage` is told when each stage starts (for progress display).
pub fn synthesize(
    src: &str,
    semantics: Option<ast::Semantics>,
    max_memory: u128,
    on_stage: &mut dyn FnMut(&'static str),
) -> Result<Synthesis, Vec<Error>> {
    let meter = crate::progress::Meter::default();
    synthesize_with(
        src,
        semantics,
        max_memory,
        Graph::Auto,
        &|_| 0,
        on_stage,
        &meter,
        None,
    )
}

/// [`synthesize`], with `artifacts(certified)` bytes more counted against `max_memory` (what
/// writing the requested artifacts will need, `emit::memory_estimate`), the abstraction chosen
/// by `graph`, the long stages' progress counted on `meter` (for a progress bar), and the
/// stored abstraction read from or saved to `cache` (`abstraction::cache`).
#[allow(clippy::too_many_arguments)]
pub fn synthesize_with(
    src: &str,
    semantics: Option<ast::Semantics>,
    max_memory: u128,
    graph: Graph,
    artifacts: &dyn Fn(&Certified) -> u128,
    on_stage: &mut dyn FnMut(&'static str),
    meter: &crate::progress::Meter,
    cache: Option<&std::path::Path>,
) -> Result<Synthesis, Vec<Error>> {
    use std::time::Instant;
    let mut stage_seconds = Vec::new();
    on_stage("check");
    let t = Instant::now();
    let certified = check(src)?;
    stage_seconds.push(("check", t.elapsed().as_secs_f64()));
    let plan = plan_or_refuse(&certified, graph, max_memory)?;
    // (The u32 limit on symbolic states is `check`'s: `certify::MAX_SYMBOLIC_STATES`.)
    let estimate = plan.estimate.saturating_add(artifacts(&certified));
    within_budget(&certified, estimate, max_memory)?;
    // The whole estimate asked for once, untouched, before the long work (a limit below it is
    // reported now, not midway); then every large buffer is allocated fallibly, and a refusal
    // abandons the work with this error (`memory::guard`).
    let at = certified.system.precision.span;
    let refused = |e: crate::memory::Exhausted| {
        vec![Error::MemoryRefused {
            at,
            bytes: e.bytes,
            estimate,
        }]
    };
    crate::memory::available(estimate).map_err(refused)?;
    let semantics = semantics.unwrap_or(certified.system.semantics);
    let hash = crate::closed_loop::controller::spec_hash(src);
    if plan.implicit {
        // Abstraction and game are one pass: the transitions are computed where the game
        // needs them.
        on_stage("solve");
        let t = Instant::now();
        let (controller, transitions) = crate::memory::guard(|| {
            let imp = crate::abstraction::implicit::Implicit::new(&certified)
                .expect("plan checked that the implicit abstraction applies");
            crate::synthesis::solve_implicit(&certified, &imp, semantics, hash, meter)
        })
        .map_err(refused)?;
        stage_seconds.push(("solve", t.elapsed().as_secs_f64()));
        on_stage("audit");
        let t = Instant::now();
        let imp = crate::abstraction::implicit::Implicit::new(&certified)
            .expect("plan checked that the implicit abstraction applies");
        let audit = crate::synthesis::audit::check(
            &certified,
            &controller,
            audit_sample(&certified),
            crate::abstraction::implicit::Scratch::default,
            |s, q, p, out| imp.post(q, p, s, out),
        )
        .map_err(|e| inconsistent(&certified, &controller, "implicit", e))?;
        stage_seconds.push(("audit", t.elapsed().as_secs_f64()));
        return Ok(Synthesis {
            audit,
            transitions: transitions as usize,
            implicit: true,
            graph_bytes: 0,
            certified,
            controller,
            semantics,
            stage_seconds,
            cache: cache.map(|_| crate::abstraction::cache::CacheUse::Implicit),
        });
    }
    use crate::abstraction::cache::{self, CacheUse};
    // A saved abstraction of the same dynamics and lattice is read (and checked) instead of
    // built; any other file is rebuilt over, with the reason.
    let (loaded, stale) = match cache {
        Some(path) => {
            on_stage("load");
            let t = Instant::now();
            let r = crate::memory::guard(|| cache::load(path, &certified, estimate))
                .map_err(refused)?;
            if !matches!(r, Ok(None)) {
                stage_seconds.push(("load", t.elapsed().as_secs_f64()));
            }
            match r {
                Ok(a) => (a, None),
                Err(why) => (None, Some(why)),
            }
        }
        None => (None, None),
    };
    let (abstraction, cache_use) = match loaded {
        Some(a) => (a, cache.map(|_| CacheUse::Reused)),
        None => {
            on_stage("abstract");
            let t = Instant::now();
            let a = crate::memory::guard(|| crate::abstraction::build_metered(&certified, meter))
                .map_err(refused)?;
            stage_seconds.push(("abstract", t.elapsed().as_secs_f64()));
            let used = cache.map(|path| {
                on_stage("save");
                let t = Instant::now();
                let r = match cache::save(path, &certified, &a) {
                    Ok(()) => CacheUse::Saved { replaced: stale },
                    Err(e) => CacheUse::NotSaved(e.to_string()),
                };
                stage_seconds.push(("save", t.elapsed().as_secs_f64()));
                r
            });
            (a, used)
        }
    };
    on_stage("solve");
    let t = Instant::now();
    let controller =
        crate::memory::guard(|| crate::synthesis::solve(&certified, &abstraction, semantics, hash))
            .map_err(refused)?;
    stage_seconds.push(("solve", t.elapsed().as_secs_f64()));
    on_stage("audit");
    let t = Instant::now();
    let audit = crate::synthesis::audit::check(
        &certified,
        &controller,
        audit_sample(&certified),
        || (),
        |_, q, p, out| out.extend(abstraction.post(q as u32, p).iter().map(|&t| t as u64)),
    )
    .map_err(|e| inconsistent(&certified, &controller, "stored", e))?;
    stage_seconds.push(("audit", t.elapsed().as_secs_f64()));
    Ok(Synthesis {
        audit,
        transitions: abstraction.transitions(),
        implicit: false,
        graph_bytes: abstraction.bytes(),
        certified,
        controller,
        semantics,
        stage_seconds,
        cache: cache_use,
    })
}

/// Lattices up to this many points are audited whole (at most 16 blocks: a few ms).
pub const AUDIT_WHOLE: usize = 1 << 18;

/// Which part of a controller `synth` checks against its abstraction before writing it
/// (`synthesis::audit`). A whole check costs 17–76 % of the solve (measured on the examples,
/// 2026-12-23: a post per allowed action, where the games touch most transitions once), more
/// than the ~10 % issue 26 allows; so past [`AUDIT_WHOLE`] points it covers one block of lattice
/// points in 10 for the safety games (whole: 59 % of heater3's solve, 76 % of the dwell
/// example's) and one in 4 for the target games (17–27 %), a fixed sample, the first block
/// always included (docs/theory.md, "The consistency check").
pub fn audit_sample(c: &Certified) -> crate::synthesis::audit::Sample {
    use crate::synthesis::audit::Sample;
    if c.lattice_points <= AUDIT_WHOLE as u128 {
        Sample::All
    } else if c.reach.is_some() {
        Sample::OneIn(4)
    } else {
        Sample::OneIn(12)
    }
}

/// `synth`'s consistency check failed (`synthesis::audit`): the diagnostic.
fn inconsistent(
    c: &Certified,
    ctl: &crate::closed_loop::controller::Controller,
    abstraction: &'static str,
    e: crate::synthesis::audit::Inconsistency,
) -> Vec<Error> {
    vec![Error::Inconsistent {
        at: c.system.precision.span,
        abstraction,
        indices: e.indices,
        mode: ctl.mode_names[e.mode].clone(),
        counter: ctl.dwell_steps.map(|_| e.counter),
        what: e.what,
    }]
}

/// A field of /proc/meminfo, in bytes.
fn meminfo(field: &str) -> Option<u128> {
    std::fs::read_to_string("/proc/meminfo").ok().and_then(|s| {
        s.lines()
            .find(|l| l.starts_with(field) && l[field.len()..].starts_with(':'))
            .and_then(|l| l.split_whitespace().nth(1))
            .and_then(|v| v.parse::<u128>().ok())
            .map(|k| k * 1024)
    })
}

/// The default memory budget: half of the machine's RAM (4 GiB if it cannot be read), and at
/// most 80 % of what the process's own limits leave it (`memory::process_limit`: ulimit -v, a
/// cgroup), so that what the guards accept the allocator gives.
pub fn default_memory_budget() -> u128 {
    let ram = meminfo("MemTotal").map_or(4 << 30, |b| b / 2);
    match crate::memory::process_limit() {
        Some((room, _)) => ram.min(room / 5 * 4),
        None => ram,
    }
}

/// What the machine can hold at all: RAM and swap (`None` if it cannot be read). A budget
/// given with `--max-memory` may exceed it; the work may not, whatever the budget: its buffers
/// would be allocated one by one until the allocator, or the kernel, kills the process.
pub fn machine_memory() -> Option<u128> {
    Some(meminfo("MemTotal")? + meminfo("SwapTotal").unwrap_or(0))
}

/// Parses a byte size: `800M`, `2G`, `1.5GiB`, `123456`.
pub fn parse_bytes(s: &str) -> Result<u128, String> {
    let t = s.trim();
    let split = t
        .find(|c: char| !(c.is_ascii_digit() || c == '.'))
        .unwrap_or(t.len());
    let (num, unit) = t.split_at(split);
    let value: f64 = num
        .parse()
        .map_err(|_| format!("`{s}` is not a size (examples: 800M, 2G, 123456)"))?;
    let scale: f64 = match unit.trim().to_ascii_lowercase().as_str() {
        "" | "b" => 1.0,
        "k" | "kb" | "kib" => 1024.0,
        "m" | "mb" | "mib" => 1024.0 * 1024.0,
        "g" | "gb" | "gib" => 1024.0 * 1024.0 * 1024.0,
        "t" | "tb" | "tib" => 1024f64.powi(4),
        _ => return Err(format!("unknown unit in `{s}` (use K, M, G or T)")),
    };
    Ok((value * scale) as u128)
}

/// Whether the spec asks for the abstraction on cells (no certificate): decided on the model,
/// `false` for a spec that does not lower (its errors come from the command's own check).
pub fn is_uncertified(src: &str) -> bool {
    lower(src).is_ok_and(|s| s.certificate.is_none())
}

/// Stages 1–3 for a spec without a certificate: `certify::cover::check`.
pub fn check_cover(src: &str) -> Result<crate::certify::cover::Covered, Vec<Error>> {
    crate::certify::cover::check(lower(src)?)
}

/// Everything `swc synth` computed for a spec without a certificate.
pub struct CoverSynthesis {
    pub covered: crate::certify::cover::Covered,
    pub transitions: usize,
    pub graph_bytes: usize,
    pub controller: crate::closed_loop::controller::Controller,
    /// (stage, seconds) in pipeline order.
    pub stage_seconds: Vec<(&'static str, f64)>,
}

/// [`synthesize_with`] for a spec without a certificate: check, refuse what will not fit in
/// `max_memory` (with `artifacts` bytes more), build the abstraction on cells, solve.
pub fn synthesize_cover(
    src: &str,
    max_memory: u128,
    artifacts: u128,
    on_stage: &mut dyn FnMut(&'static str),
    meter: &crate::progress::Meter,
) -> Result<CoverSynthesis, Vec<Error>> {
    use std::time::Instant;
    let mut stage_seconds = Vec::new();
    on_stage("check");
    let t = Instant::now();
    let covered = check_cover(src)?;
    stage_seconds.push(("check", t.elapsed().as_secs_f64()));
    let at = covered.system.precision.span;
    let estimate = covered.memory_estimate.saturating_add(artifacts);
    cover_within_budget(&covered, estimate, max_memory)?;
    let refused = |e: crate::memory::Exhausted| {
        vec![Error::MemoryRefused {
            at,
            bytes: e.bytes,
            estimate,
        }]
    };
    crate::memory::available(estimate).map_err(refused)?;
    on_stage("abstract");
    let t = Instant::now();
    // The compact tables (boxes and coded predecessor lists, `abstraction::cover`).
    let tables =
        crate::memory::guard(|| crate::abstraction::cover::build_cover_tables(&covered, meter))
            .map_err(refused)?
            .map_err(|why| {
                vec![Error::Cells {
                    at,
                    problem: crate::diag::CellsProblem::Storage { why },
                }]
            })?;
    stage_seconds.push(("abstract", t.elapsed().as_secs_f64()));
    on_stage("solve");
    let t = Instant::now();
    let hash = crate::closed_loop::controller::spec_hash(src);
    let controller = crate::memory::guard(|| {
        crate::synthesis::solve_cover_tables(&covered, &tables, hash, meter)
    })
    .map_err(refused)?;
    stage_seconds.push(("solve", t.elapsed().as_secs_f64()));
    Ok(CoverSynthesis {
        transitions: tables.transitions() as usize,
        graph_bytes: tables.bytes(),
        covered,
        controller,
        stage_seconds,
    })
}

/// [`within_budget`] for the abstraction on cells.
pub fn cover_within_budget(
    c: &crate::certify::cover::Covered,
    estimate: u128,
    max_memory: u128,
) -> Result<(), Vec<Error>> {
    let at = c.system.precision.span;
    within_machine(at, estimate, max_memory, c.symbolic_states)?;
    if estimate > max_memory {
        return Err(vec![Error::Cells {
            at: c.system.cells.as_ref().map_or(at, |cells| cells.span),
            problem: crate::diag::CellsProblem::MemoryBudget {
                estimate,
                budget: max_memory,
            },
        }]);
    }
    Ok(())
}
