//! One rank's `swc synth` in a world of ranks: the check (every rank checks the spec itself: it
//! is deterministic), the plan and its refusals agreed by all ranks before any allocates, the
//! slab's game and consistency check, the counts summed, and ctrl.bin written by rank 0 from
//! every rank's sets in turn.

use super::safety::Masks;
use super::{Comm, PIECE, Slabs, reach, safety};
use crate::certify::Certified;
use crate::diag::Error;
use crate::driver::Synthesis;
use crate::vocab::{Problem, Semantics};

/// How a spec is split among `ranks` ranks, and what each needs.
#[derive(Clone, Debug)]
pub struct Plan {
    pub slabs: Slabs,
    /// The largest rank's memory estimate, in bytes (`certify::rank_memory_estimate`, or
    /// `rank_reach_memory_estimate`).
    pub estimate: u128,
    /// The game: safety, or a target game (reach-and-stay and recurrence start with a safety
    /// game, which reads the window).
    pub problem: Problem,
}

/// The plan for `c` on `ranks` ranks, or why the distributed synthesis does not solve it.
pub fn plan(c: &Certified, ranks: usize) -> Result<Plan, String> {
    // Every problem of Thm 4.1: the safety game, or a target game.
    let reach = c.system.problem != Problem::Safety;
    if reach && c.lattice_points > u32::MAX as u128 {
        return Err(format!(
            "its {} game numbers lattice points in 32 bits, and this lattice has more than 2³² − 1",
            c.system.problem.name()
        ));
    }
    if c.dwell_steps.is_some() {
        return Err(
            "it solves the game of Thm 4.1 only; a dwell time (Thm 4.2) runs on one rank".into(),
        );
    }
    if c.modes.len() > 8 {
        return Err(format!(
            "it solves games of at most 8 modes (this spec has {})",
            c.modes.len()
        ));
    }
    let imp = crate::abstraction::implicit::Implicit::new(c).map_err(|_| {
        "it runs on the implicit abstraction, which needs affine modes with a well-conditioned predecessor enumeration (`swc check --abstraction implicit` says why not)".to_string()
    })?;
    let slabs = Slabs::even(imp.points(), ranks, super::halo(&imp));
    // The largest batch any rank sends (slabs are nearly equal, so their batches are too).
    let most_batch = (0..ranks)
        .map(|j| safety::batch(slabs.own(j).len()) as u128 + 1)
        .max()
        .unwrap_or(1);
    let estimate = (0..ranks)
        .map(|r| {
            // What rank r sends in one exchange (at most a batch to each rank that reads its
            // states, and one state past it) and receives (a batch from each rank whose states
            // it reads: the same ranks, the relation being symmetric). `near` holds them all
            // (and r), found by bisection: planning a million ranks takes a moment, not hours.
            let near = slabs.near(r).len().saturating_sub(1) as u128;
            let sent = near * (safety::batch(slabs.own(r).len()) as u128 + 1);
            let received = near * most_batch;
            let own = slabs.own(r).len() as u128;
            let safety = || {
                crate::certify::rank_memory_estimate(
                    slabs.window(r).len() as u128,
                    own,
                    sent + received,
                    c.modes.len(),
                    imp.most_successors,
                    PIECE as u128,
                )
            };
            let search = || {
                crate::certify::rank_reach_memory_estimate(
                    own,
                    sent + received,
                    c.modes.len(),
                    imp.most_successors,
                    PIECE as u128,
                    (reach::AUDIT_ROUND * crate::synthesis::audit::BLOCK) as u128,
                )
            };
            // Reach-and-stay: the target's safety game, then the search (the masks pass from
            // one to the other, counted in both). Recurrence: the safety game of safe ∖ avoid,
            // then the searches with Z, a bit per window point, beside them.
            match c.system.problem {
                Problem::Safety => safety(),
                Problem::ReachStay => safety().max(search()),
                Problem::Recurrence => safety().max(
                    search().saturating_add((slabs.window(r).len() as u128).div_ceil(8) * 65 / 64),
                ),
                Problem::ReachAvoid => search(),
            }
        })
        .max()
        .unwrap_or(0);
    Ok(Plan {
        slabs,
        estimate,
        problem: c.system.problem,
    })
}

/// What rank 0 reports (the other ranks report nothing).
pub struct Outcome {
    /// The summary's facts; its controller holds no sets (they were streamed to the file).
    pub synthesis: Synthesis,
    /// Winning states per allowed-mode set, over all ranks.
    pub breakdown: Vec<(Vec<u8>, usize)>,
    pub slabs: Slabs,
    /// Levels that exchanged states, and the bytes all ranks sent in them.
    pub rounds: u64,
    pub exchanged: u64,
    /// A reach-avoid game's steps, over all ranks (none for the safety game).
    pub steps: Option<crate::synthesis::StepsTally>,
}

/// One rank's solved game.
enum Solved {
    Safety(safety::SlabSolved),
    Reach(reach::SlabReached),
}

impl Solved {
    fn masks(&self) -> &Masks {
        match self {
            Solved::Safety(s) => &s.masks,
            Solved::Reach(s) => &s.masks,
        }
    }

    /// Transitions, rounds and bytes sent.
    fn counts(&self) -> (u64, u64, u64) {
        match self {
            Solved::Safety(s) => (s.transitions, s.rounds, s.sent),
            Solved::Reach(s) => (s.transitions, s.rounds, s.sent),
        }
    }
}

/// A rank's failure: the diagnostics, and whether the other ranks may be waiting for this one
/// in a collective (then the caller aborts the world after reporting).
pub struct Failure {
    pub errors: Vec<Error>,
    /// A failure that is not the spec's (writing the file): printed as `error: …`.
    pub message: Option<String>,
    /// Rank 0 reports it for all: every rank failed with the same errors (the spec's), or
    /// another rank failed (`RankFailed`, which the ranks that did not fail keep to
    /// themselves). Not shared: this rank's own failure, which it reports itself.
    pub shared: bool,
    pub abort: bool,
}

/// Every rank's verdict on a step: this rank's own errors if it failed (`shared` if every rank
/// failed with it: then the errors are the spec's, the same on every rank), else the first
/// failed rank's (as `RankFailed`, shared: rank 0 says it once), else the value.
fn agree<T>(
    comm: &dyn Comm,
    c: Option<&Certified>,
    r: Result<T, Vec<Error>>,
) -> Result<T, Failure> {
    let mut flags = vec![0u64; comm.size()];
    flags[comm.rank()] = r.is_err() as u64;
    let all = comm.sum(&flags);
    match r {
        Err(errors) => Err(Failure {
            errors,
            message: None,
            shared: all.iter().all(|&f| f != 0),
            abort: false,
        }),
        Ok(v) => match all.iter().position(|&f| f != 0) {
            None => Ok(v),
            Some(rank) => Err(Failure {
                errors: vec![Error::RankFailed {
                    at: c.map_or(crate::diag::Span::new(0, 0), |c| c.system.precision.span),
                    rank,
                    what: "it refused the spec or failed (its message above)".into(),
                }],
                message: None,
                shared: true,
                abort: false,
            }),
        },
    }
}

/// `swc synth` of `src` on this rank of `comm`, with at most `max_memory` bytes per rank and
/// ctrl.bin written to `output` (by rank 0). Rank 0 gets the outcome; the others `None`.
#[allow(clippy::too_many_arguments)]
pub fn synthesize(
    src: &str,
    semantics: Option<Semantics>,
    max_memory: u128,
    output: Option<&std::path::Path>,
    comm: &dyn Comm,
    meter: &crate::progress::Meter,
    on_stage: &mut dyn FnMut(&'static str),
) -> Result<Option<Outcome>, Failure> {
    use std::time::Instant;
    let mut stage_seconds = Vec::new();
    on_stage("check");
    let t = Instant::now();
    let c = agree(comm, None, crate::driver::check(src))?;
    stage_seconds.push(("check", t.elapsed().as_secs_f64()));
    let at = c.system.precision.span;
    let plan = agree(
        comm,
        Some(&c),
        plan(&c, comm.size()).map_err(|why| {
            vec![Error::DistributedInapplicable {
                at,
                ranks: comm.size(),
                why,
            }]
        }),
    )?;
    let estimate = plan.estimate;
    agree(
        comm,
        Some(&c),
        crate::driver::within_budget(&c, estimate, max_memory),
    )?;
    let refused = |e: crate::memory::Exhausted| {
        vec![Error::MemoryRefused {
            at,
            bytes: e.bytes,
            estimate,
        }]
    };
    agree(
        comm,
        Some(&c),
        crate::memory::available(estimate).map_err(refused),
    )?;
    let semantics = semantics.unwrap_or(c.system.semantics);
    let slabs = plan.slabs;
    let rank = comm.rank();
    // From here on every rank is in the collectives: a rank that fails alone must end the world.
    let fatal = |errors: Vec<Error>| Failure {
        errors,
        message: None,
        shared: false,
        abort: true,
    };
    on_stage("solve");
    let t = Instant::now();
    let imp = crate::abstraction::implicit::Implicit::new(&c)
        .expect("plan checked that the implicit abstraction applies");
    let solved = crate::memory::guard(|| match &c.reach {
        None => Solved::Safety(safety::safety(
            &imp, &c.safe, &c.avoid, &slabs, comm, semantics, meter,
        )),
        Some(reach) => Solved::Reach(reach::target_game(
            c.system.problem,
            &imp,
            &c.safe,
            &c.avoid,
            reach,
            &slabs,
            comm,
            semantics,
            meter,
        )),
    })
    .map_err(|e| fatal(refused(e)))?;
    stage_seconds.push(("solve", t.elapsed().as_secs_f64()));
    on_stage("audit");
    let t = Instant::now();
    let sample = crate::driver::audit_sample(&c);
    let mode_names: Vec<String> = c.system.modes.iter().map(|m| m.name.clone()).collect();
    let audited = match (&solved, &c.reach) {
        (Solved::Safety(solved), _) => safety::audit(
            &imp, &c.safe, &c.avoid, &slabs, rank, solved, semantics, sample,
        ),
        (Solved::Reach(solved), Some(reach)) => reach::audit(
            &imp,
            &c.safe,
            &c.avoid,
            reach,
            &slabs,
            comm,
            solved,
            c.system.problem,
            semantics,
            sample,
        ),
        (Solved::Reach(_), None) => unreachable!("a reach-avoid game without a target"),
    }
    .map_err(|(q, p, what)| {
        let mut rest = q as u64;
        let indices = (0..imp.shape.len())
            .map(|i| {
                let k = imp.lo[i] + (rest % imp.shape[i]) as i64;
                rest /= imp.shape[i];
                k
            })
            .collect();
        vec![Error::Inconsistent {
            at,
            abstraction: "implicit",
            indices,
            mode: p.map_or(String::new(), |p| mode_names[p].clone()),
            counter: None,
            what: match p {
                Some(p) => format!("mode {} is {what}", mode_names[p]),
                None => what,
            },
        }]
    });
    let (states, actions) = agree(comm, Some(&c), audited)?;
    // The counts over all ranks: winning states per mask value, transitions, audited states
    // and actions, rounds' bytes.
    let own = slabs.own(rank);
    let mut counts = {
        use rayon::prelude::*;
        (0..own.len())
            .into_par_iter()
            .fold(
                || vec![0u64; 256],
                |mut c, i| {
                    c[solved.masks().get(i) as usize] += 1;
                    c
                },
            )
            .reduce(
                || vec![0u64; 256],
                |mut a, b| {
                    a.iter_mut().zip(b).for_each(|(x, y)| *x += y);
                    a
                },
            )
    };
    let (transitions, rounds, sent) = solved.counts();
    counts.extend([transitions, states, actions, sent]);
    if let Solved::Reach(r) = &solved {
        counts.push(r.steps.iter().filter(|&&k| k == 0).count() as u64);
    }
    let total = comm.sum(&counts);
    stage_seconds.push(("audit", t.elapsed().as_secs_f64()));
    let breakdown: Vec<(Vec<u8>, usize)> = (1..256)
        .filter(|&v| total[v] > 0)
        .map(|v| (vec![v as u8], total[v] as usize))
        .collect();
    let (transitions, states, actions, exchanged) =
        (total[256], total[257], total[258], total[259]);
    let steps_tally = match &solved {
        Solved::Safety(_) => None,
        Solved::Reach(r) => Some(crate::synthesis::StepsTally {
            most: r.most_steps,
            at_zero: total[260],
        }),
    };
    let m = c.modes.len();
    let hash = crate::closed_loop::controller::spec_hash(src);
    let controller = crate::synthesis::controller_of(
        &c,
        semantics,
        hash,
        crate::closed_loop::modeset::ModeSets::empty(m, 0),
        None,
    );
    // The sets of this rank's points, packed as ctrl.bin packs them (m bits a state), in
    // pieces (a slab starts on a multiple of 8 points, so on a byte of the packed stream).
    let masks = solved.masks();
    let own_steps = match &solved {
        Solved::Safety(_) => None,
        Solved::Reach(r) => Some(&r.steps[..]),
    };
    let pieces = |put: &mut dyn FnMut(&[u8]) -> std::io::Result<()>| -> std::io::Result<()> {
        let mut buf = Vec::new();
        for from in (0..own.len()).step_by(PIECE) {
            let sets = masks.unpacked(from..(from + PIECE).min(own.len()));
            buf.clear();
            crate::closed_loop::modeset::pack_into(&sets, m, &mut buf);
            put(&buf)?;
        }
        Ok(())
    };
    let t = Instant::now();
    let written: Result<(), String> = match output {
        None => Ok(()),
        Some(path) if rank == 0 => {
            on_stage("write");
            // Every piece is received whatever happens to the file, so that no rank waits.
            // Each rank sends its sets' pieces, then (a target game) its steps' pieces.
            let pieces_of =
                |r: usize| slabs.own(r).len().div_ceil(PIECE) * (1 + own_steps.is_some() as usize);
            let received = std::cell::RefCell::new(vec![0usize; comm.size()]);
            let mut sets = |put: &mut dyn FnMut(&[u8]) -> std::io::Result<()>| {
                pieces(put)?;
                let mut received = received.borrow_mut();
                for (from, got) in received.iter_mut().enumerate().skip(1) {
                    while *got < slabs.own(from).len().div_ceil(PIECE) {
                        let bytes = comm.recv(from);
                        *got += 1;
                        put(&bytes)?;
                    }
                }
                Ok(())
            };
            let mut steps = |put: &mut dyn FnMut(&[u32]) -> std::io::Result<()>| {
                for piece in own_steps.unwrap_or(&[]).chunks(PIECE) {
                    put(piece)?;
                }
                let mut received = received.borrow_mut();
                let mut values = Vec::new();
                for (from, got) in received.iter_mut().enumerate().skip(1) {
                    while *got < pieces_of(from) {
                        let bytes = comm.recv(from);
                        *got += 1;
                        values.clear();
                        values.extend(
                            bytes
                                .chunks_exact(4)
                                .map(|b| u32::from_le_bytes(b.try_into().unwrap())),
                        );
                        put(&values)?;
                    }
                }
                Ok(())
            };
            let most = match &solved {
                Solved::Reach(r) => Some(r.most_steps),
                Solved::Safety(_) => None,
            };
            let r = crate::emit::bin::write_streamed(
                &controller,
                path,
                &mut sets,
                most.map(|most| crate::emit::bin::StreamedSteps {
                    most,
                    pieces: &mut steps,
                }),
            );
            for (from, got) in received.borrow_mut().iter_mut().enumerate().skip(1) {
                while *got < pieces_of(from) {
                    comm.recv(from);
                    *got += 1;
                }
            }
            r.map_err(|e| format!("writing {}: {e}", path.display()))
        }
        Some(_) => {
            let _ = pieces(&mut |bytes| {
                comm.send(0, bytes);
                Ok(())
            });
            let mut bytes = Vec::new();
            for piece in own_steps.unwrap_or(&[]).chunks(PIECE) {
                bytes.clear();
                bytes.extend(piece.iter().flat_map(|k| k.to_le_bytes()));
                comm.send(0, &bytes);
            }
            Ok(())
        }
    };
    let failed = comm.sum(&[written.is_err() as u64])[0] > 0;
    if let Err(message) = written {
        return Err(Failure {
            errors: Vec::new(),
            message: Some(message),
            shared: false,
            abort: false,
        });
    }
    if failed {
        return Err(Failure {
            errors: vec![Error::RankFailed {
                at,
                rank: 0,
                what: "writing the controller failed (its message above)".into(),
            }],
            message: None,
            shared: true,
            abort: false,
        });
    }
    if output.is_some() {
        stage_seconds.push(("write", t.elapsed().as_secs_f64()));
    }
    if rank != 0 {
        return Ok(None);
    }
    let synthesis = Synthesis {
        certified: c,
        transitions: transitions as usize,
        implicit: true,
        graph_bytes: 0,
        controller,
        semantics,
        audit: crate::synthesis::audit::Audited {
            sample,
            states,
            actions,
        },
        stage_seconds,
        cache: None,
    };
    Ok(Some(Outcome {
        synthesis,
        breakdown,
        slabs,
        rounds,
        exchanged,
        steps: steps_tally,
    }))
}
