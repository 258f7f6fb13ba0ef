//! `mpirun -n K swc synth SPEC -o ctrl.bin` (feature `mpi`, issue 32): the same command line on
//! every rank, the world size read from MPI, the synthesis of `swc::distributed` on the world.
//! Rank 0 shows the progress and prints the summary and the spec's errors; a rank that fails
//! alone reports its own error, and a failure after the work began ends the world (no rank is
//! left waiting for a dead one).

use crate::input::Input;
use crate::progress::Progress;
use std::io::Write;
use std::path::PathBuf;
use std::process::ExitCode;
use swc::distributed::Comm;
use swc::distributed::mpi::Mpi;
use swc::{driver, emit, report};

/// Whether this process was started by an MPI launcher (`mpirun`, `mpiexec`, `srun` with PMI):
/// only then is MPI initialised (a plain `swc synth` stays the single-process one).
fn launched_by_mpi() -> bool {
    [
        "OMPI_COMM_WORLD_SIZE",
        "PMI_SIZE",
        "PMIX_RANK",
        "PMI_RANK",
        "MPI_LOCALNRANKS",
    ]
    .iter()
    .any(|v| std::env::var_os(v).is_some())
}

/// The ranks the launcher started on this machine (OpenMPI's and MPICH's variables; 1 when
/// neither says): they share its default memory budget.
pub fn local_ranks() -> u128 {
    ["OMPI_COMM_WORLD_LOCAL_SIZE", "MPI_LOCALNRANKS"]
        .iter()
        .find_map(|v| std::env::var(v).ok()?.parse::<u128>().ok())
        .unwrap_or(1)
        .max(1)
}

/// What `swc synth` asked for, as far as the distributed synthesis reads it.
pub struct Asked<'a> {
    pub outputs: &'a [(PathBuf, emit::Format)],
    pub json: bool,
    pub semantics: Option<swc::syntax::ast::Semantics>,
    pub budget: u128,
    pub graph: driver::Graph,
    pub cache: bool,
}

/// The distributed `swc synth`, or `None` where it does not apply: not under an MPI launcher,
/// or one rank for a spec the distributed synthesis does not solve (the single-process
/// synthesis then runs, as without MPI).
pub fn synth(input: &Input, asked: Asked) -> Option<ExitCode> {
    if !launched_by_mpi() {
        return None;
    }
    let Some(world) = Mpi::init() else {
        err_line!(
            "error: started by an MPI launcher, but MPI could not be initialised with serialized threading"
        );
        return Some(ExitCode::from(1));
    };
    let (k, root) = (world.size(), world.rank() == 0);
    let src = &input.src.text;
    // What the ranks cannot do, refused on every rank before the work (the same verdict on
    // every rank: it depends on the command line and the spec only).
    let refusal = if driver::is_uncertified(src) {
        Some(
            "the ranks solve the game of Thm 4.1 on the implicit abstraction; a spec without a certificate (the abstraction on cells) runs on one rank",
        )
    } else if asked.outputs.len() != 1 || asked.outputs[0].1 != emit::Format::Bin {
        Some(
            "on several ranks swc writes one ctrl.bin (`-o ctrl.bin`): the other artifacts need the whole controller in one process; make them from the spec on one machine",
        )
    } else if asked.graph == driver::Graph::Stored {
        Some("the ranks run on the implicit abstraction: leave `--abstraction` at auto or implicit")
    } else if asked.cache {
        Some("the ranks store no abstraction: `--abstraction-cache` does not apply")
    } else {
        None
    };
    // One rank is the single-process synthesis wherever the ranks' one does not apply.
    if k == 1
        && (refusal.is_some()
            || !driver::check(src).is_ok_and(|c| swc::distributed::run::plan(&c, 1).is_ok()))
    {
        return None;
    }
    if let Some(why) = refusal {
        if root {
            err_line!("error: {why}");
        }
        return Some(ExitCode::from(2));
    }
    // Rank 0 writes the file: it alone checks that the place takes it (neither the spec nor
    // in a directory that refuses it), and tells the others.
    let output = asked.outputs[0].0.as_path();
    let placed = if root {
        swc::emit::outputs::check(
            &[input.path.as_path()],
            &[(output.to_path_buf(), output.to_path_buf())],
        )
    } else {
        Ok(())
    };
    let misplaced = world.sum(&[placed.is_err() as u64])[0] > 0;
    if let Err(e) = placed {
        err_line!("error: {e}");
    }
    if misplaced {
        return Some(ExitCode::from(1));
    }
    let mut progress = root.then(Progress::new);
    let meter = progress
        .as_ref()
        .map_or_else(Default::default, |p| p.meter.clone());
    // A panic on this rank (memory the system refused outside the solver's guard, or a defect
    // of swc) must end the world here: unwinding past `world` would call MPI_Finalize, which
    // waits for the other ranks while they wait for this one in a collective.
    let result = std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| {
        swc::distributed::run::synthesize(
            src,
            asked.semantics,
            asked.budget,
            Some(output),
            &world,
            &meter,
            &mut |stage| {
                if let Some(p) = progress.as_mut() {
                    p.stage(stage)
                }
            },
        )
    }));
    let result = match result {
        Ok(result) => result,
        Err(payload) => {
            let rank = world.rank();
            match payload.downcast_ref::<swc::memory::Exhausted>() {
                Some(e) => err_line!(
                    "error: rank {rank}: the system refused {} of memory; ending every rank",
                    swc::numfmt::bytes(e.bytes)
                ),
                None => err_line!(
                    "error: rank {rank} stopped on an internal error of swc (the panic above); ending every rank"
                ),
            }
            world.abort(70);
        }
    };
    if let Some(p) = progress.as_mut() {
        p.finish();
    }
    match result {
        Ok(Some(outcome)) => {
            let shown = asked.outputs[0].0.display().to_string();
            let s = &outcome.synthesis;
            let text = if asked.json {
                let mut v = report::synth_json_with(s, &outcome.breakdown, &shown);
                v["ok"] = true.into();
                v["ranks"] = report::ranks_json(&outcome.slabs, outcome.rounds, outcome.exchanged);
                format!("{}\n", serde_json::to_string_pretty(&v).unwrap_or_default())
            } else {
                let mut t = report::synth_text_with(s, &outcome.breakdown, outcome.steps, &shown);
                t.push_str(&report::ranks_text(
                    &outcome.slabs,
                    Some((outcome.rounds, outcome.exchanged)),
                ));
                t
            };
            let _ = std::io::stdout().lock().write_all(text.as_bytes());
            Some(ExitCode::SUCCESS)
        }
        Ok(None) => Some(ExitCode::SUCCESS),
        Err(f) => {
            // Rank 0 reports for all; another rank only what is its own.
            if root || !f.shared {
                if let Some(m) = &f.message {
                    err_line!("error: {m}");
                }
                if !f.errors.is_empty() {
                    let _ = input.fail(&f.errors, asked.json && root);
                }
                let memory = |e: &swc::diag::Error| {
                    matches!(
                        e,
                        swc::diag::Error::MemoryBudget { .. }
                            | swc::diag::Error::MemoryRefused { .. }
                    )
                };
                if root && f.errors.iter().any(memory) {
                    err_line!(
                        "note: on {k} ranks the estimate and --max-memory are per rank (`swc check --ranks {k}` shows the split)"
                    );
                }
            }
            if f.abort {
                world.abort(1);
            }
            Some(ExitCode::from(1))
        }
    }
}
