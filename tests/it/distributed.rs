//! Issue 32: the distributed synthesis against the single-process one, on worlds of threads
//! (`swc::distributed::local`, the same `Comm` as MPI's): ctrl.bin byte for byte and the summary's
//! counts for 1 to 4 ranks, both semantics; the masks for slabs of 8 points, of one lattice row
//! and of nothing, thinner than the halo; the refusals. (`.ci/run` runs the same comparisons
//! under a real `mpirun`: tests/mpi/run.sh.)

use super::common;
use swc::distributed::Comm;
use swc::distributed::local::Local;
use swc::distributed::{Slabs, run, safety};
use swc::vocab::Semantics;

/// The specs the distributed synthesis solves that these tests run: 2-D and 3-D, a disturbance,
/// an avoid box, lattices from 25 to 1.1·10⁶ points.
fn specs() -> Vec<(String, String)> {
    let mut v: Vec<(String, String)> = ["boost_coarse.sw", "heater3.sw", "boost_drift.sw"]
        .iter()
        .map(|n| (n.to_string(), common::spec(n)))
        .collect();
    for n in [
        "between_samples.sw",
        "condition_1e16.sw",
        "three_dimensional.sw",
        "epsilon_auto_with_eta.sw",
    ] {
        let path = format!("{}/tests/cases/ok/{n}", env!("CARGO_MANIFEST_DIR"));
        v.push((n.to_string(), std::fs::read_to_string(path).unwrap()));
    }
    v
}

/// The summary without its time line (the stages' seconds differ from run to run).
fn untimed(text: &str) -> String {
    text.lines()
        .filter(|l| !l.trim_start().starts_with("time "))
        .collect::<Vec<_>>()
        .join("\n")
}

#[test]
fn every_number_of_ranks_writes_the_single_process_bytes() {
    let dir = common::temp_dir("distributed");
    for (name, src) in specs() {
        for sem in [Semantics::Adversarial, Semantics::Choice] {
            let single = swc::driver::synthesize(&src, Some(sem), 8 << 30, &mut |_| {})
                .unwrap_or_else(|_| panic!("{name}: the single-process synthesis"));
            let want = swc::emit::bin::encode(&single.controller);
            let summary = untimed(&swc::report::synth_text(&single, "x"));
            for k in 1..=4 {
                let path = dir.join(format!("{name}-{sem:?}-{k}.bin"));
                let outcomes = Local::run(k, |comm| {
                    run::synthesize(
                        &src,
                        Some(sem),
                        8 << 30,
                        Some(&path),
                        comm,
                        &Default::default(),
                        &mut |_| {},
                    )
                    .map_err(|f| format!("{:?}", f.errors))
                });
                let got = std::fs::read(&path).unwrap();
                assert!(got == want, "{name} {sem:?} on {k} ranks: ctrl.bin differs");
                let mut outcomes = outcomes.into_iter();
                let root = outcomes.next().unwrap().unwrap().expect("rank 0 reports");
                assert!(
                    outcomes.all(|o| matches!(o, Ok(None))),
                    "{name}: other ranks report"
                );
                let text =
                    swc::report::synth_text_with(&root.synthesis, &root.breakdown, root.steps, "x");
                assert_eq!(
                    untimed(&text),
                    summary,
                    "{name} {sem:?} on {k} ranks: summary"
                );
                assert_eq!(root.slabs.ranks(), k);
                if k == 1 {
                    assert_eq!(root.exchanged, 0, "{name}: one rank sends nothing");
                }
            }
        }
    }
}

/// The masks of [`safety::safety`] on slabs cut anywhere (8 points, one row, empty slabs, all
/// thinner than the halo) are the single-process solver's, with the limits in use and with
/// tiny ones (levels exchanged in batches of 3 states, spilled past 5).
#[test]
fn thin_and_empty_slabs_give_the_single_process_masks() {
    let mut exchanged_in_batches = false;
    for (name, src) in specs() {
        let c = swc::driver::check(&src).unwrap();
        let imp = swc::abstraction::implicit::Implicit::new(&c).unwrap();
        let points = imp.points();
        let halo = swc::distributed::halo(&imp);
        let row = imp.shape[0] as usize;
        let mut cuts: Vec<Vec<usize>> = vec![
            vec![8, 16, 24],
            vec![0, 0, points / 2 / 8 * 8],
            vec![points / 8 * 8, points / 8 * 8],
        ];
        if row % 8 == 0 {
            cuts.push((1..points / row).map(|i| i * row).take(5).collect());
        }
        for sem in [Semantics::Adversarial, Semantics::Choice] {
            let safe = swc::synthesis::implicit::points_in(&imp.shape, &imp.lo, &c.safe, &c.avoid);
            let want =
                swc::synthesis::implicit::safety(&imp, &safe, sem, &Default::default()).masks;
            for cut in &cuts {
                let cut: Vec<usize> = cut.iter().map(|&x| x.min(points / 8 * 8)).collect();
                let slabs = Slabs::at(points, &cut, halo);
                // The limits in use, and tiny ones: many exchanges per level, levels spilled.
                for tiny in [false, true] {
                    let parts = Local::run(slabs.ranks(), |comm| {
                        let own = slabs.own(comm.rank()).len();
                        let limits = if tiny {
                            safety::Limits {
                                batch: 3,
                                listed: 5,
                            }
                        } else {
                            safety::Limits::of(own)
                        };
                        let solved = safety::safety_with(
                            &imp,
                            &c.safe,
                            &c.avoid,
                            &slabs,
                            comm,
                            sem,
                            &Default::default(),
                            limits,
                        );
                        // Alive bits of the own points: exactly the non-empty masks.
                        let w0 = slabs.window(comm.rank()).start;
                        let o0 = slabs.own(comm.rank()).start - w0;
                        for i in 0..own {
                            assert_eq!(solved.winning(o0 + i), solved.masks.get(i) != 0);
                        }
                        (
                            solved.masks.unpacked(0..own),
                            solved.exchanges,
                            solved.rounds,
                        )
                    });
                    let got: Vec<u8> = parts.iter().flat_map(|p| p.0.clone()).collect();
                    assert!(
                        got == want,
                        "{name} {sem:?} cut at {cut:?} tiny {tiny}: masks differ"
                    );
                    assert!(parts.iter().all(|p| (p.1, p.2) == (parts[0].1, parts[0].2)));
                    if tiny && parts[0].2 > 0 && parts.len() > 1 {
                        exchanged_in_batches |= parts[0].1 > parts[0].2;
                    }
                }
            }
        }
    }
    assert!(
        exchanged_in_batches,
        "no level was exchanged in more than one batch"
    );
}

/// Where the distributed synthesis does not apply, every rank refuses with the same diagnostic
/// before any work; a budget too small for one rank is refused on every rank.
#[test]
fn refusals_are_agreed_by_every_rank() {
    let dwell = common::spec("dwell.sw");
    let results = Local::run(3, |comm| {
        run::synthesize(
            &dwell,
            None,
            8 << 30,
            None,
            comm,
            &Default::default(),
            &mut |_| {},
        )
        .err()
        .map(|f| {
            (
                f.shared,
                f.errors
                    .iter()
                    .map(|e| e.describe().code)
                    .collect::<Vec<_>>(),
            )
        })
    });
    for r in results {
        let (shared, codes) = r.expect("refused");
        assert!(shared);
        assert_eq!(codes, vec!["swc::lattice::distributed_inapplicable"]);
    }
    let heater = common::spec("heater3.sw");
    let results = Local::run(2, |comm| {
        run::synthesize(
            &heater,
            None,
            1 << 20,
            None,
            comm,
            &Default::default(),
            &mut |_| {},
        )
        .err()
        .map(|f| {
            f.errors
                .iter()
                .map(|e| e.describe().code)
                .collect::<Vec<_>>()
        })
    });
    for codes in results {
        assert_eq!(codes.expect("refused"), vec!["swc::lattice::memory_budget"]);
    }
}

/// A write that fails on rank 0 after the solve (its directory is gone) is agreed: rank 0 has
/// the message, every other rank `rank_failed` for rank 0, which rank 0 alone reports (shared),
/// and no file is left.
#[test]
fn a_failed_write_on_rank_0_stops_every_rank() {
    let heater = common::spec("heater3.sw");
    let dir = common::temp_dir("distributed-write");
    let path = dir.join("gone").join("ctrl.bin");
    let results = Local::run(3, |comm| {
        run::synthesize(
            &heater,
            None,
            8 << 30,
            Some(&path),
            comm,
            &Default::default(),
            &mut |_| {},
        )
        .err()
        .map(|f| {
            let codes: Vec<_> = f.errors.iter().map(|e| e.describe().code).collect();
            (f.message.is_some(), f.shared, codes)
        })
    });
    let mut results = results.into_iter();
    let (message, shared, codes) = results.next().unwrap().expect("rank 0 failed");
    assert!(
        message && !shared && codes.is_empty(),
        "rank 0: {message} {shared} {codes:?}"
    );
    for r in results {
        let (message, shared, codes) = r.expect("every rank stops");
        assert!(!message && shared, "another rank: {message} {shared}");
        assert_eq!(codes, vec!["swc::synth::rank_failed"]);
    }
    assert!(!dir.join("gone").exists());
    assert_eq!(
        std::fs::read_dir(&dir).unwrap().count(),
        0,
        "a file was left"
    );
}

/// The target games these tests run: those of tests/cases (2-D, unions of avoid boxes, a target
/// partly outside safe, reach-and-stay), boost with a target (23 levels), heater3
/// with one (1.1·10⁶ points, 21 levels), the reach-and-stay example specs/boost_regulate.sw
/// (6.4·10⁵ points), and three recurrence games of Thm 4.1 (no dwell time: specs/patrol.sw has
/// one).
fn reach_specs() -> Vec<(String, String)> {
    let mut v: Vec<(String, String)> = [
        "reach_avoid.sw",
        "reach_avoid_choice.sw",
        "target_partly_unsafe.sw",
        "reach_stay.sw",
    ]
    .iter()
    .map(|n| {
        let path = format!("{}/tests/cases/ok/{n}", env!("CARGO_MANIFEST_DIR"));
        (n.to_string(), std::fs::read_to_string(path).unwrap())
    })
    .collect();
    v.push((
        "boost_coarse + reach".into(),
        common::spec("boost_coarse.sw") + "reach [1.3, 1.4] x [5.7, 5.75]\n",
    ));
    v.push((
        "heater3 + reach".into(),
        common::spec("heater3.sw") + "reach [20.1, 20.5] x [20.1, 20.5] x [20.1, 20.5]\n",
    ));
    v.push((
        "boost_regulate.sw".into(),
        common::spec("boost_regulate.sw"),
    ));
    // Recurrence: tests/cases' example without its dwell time (Thm 4.1), boost and heater3
    // with a target to visit again and again.
    let recurrence = format!(
        "{}/tests/cases/ok/recurrence.sw",
        env!("CARGO_MANIFEST_DIR")
    );
    let recurrence = std::fs::read_to_string(recurrence).unwrap();
    assert!(recurrence.contains("\ndwell 1\n"));
    v.push((
        "recurrence.sw without dwell".into(),
        recurrence.replace("\ndwell 1\n", "\n"),
    ));
    v.push((
        "boost_coarse + recur".into(),
        common::spec("boost_coarse.sw") + "recur [1.3, 1.5] x [5.7, 5.75]\n",
    ));
    v.push((
        "heater3 + recur".into(),
        common::spec("heater3.sw") + "recur [20.1, 20.9] x [20.1, 20.9] x [20.1, 20.9]\n",
    ));
    v
}

/// Reach-avoid, reach-and-stay and recurrence on 1 to 4 ranks write the single-process ctrl.bin
/// (sets and steps) and print its summary (steps included), both semantics.
#[test]
fn target_games_on_every_number_of_ranks_write_the_single_process_bytes() {
    let dir = common::temp_dir("distributed-reach");
    for (name, src) in reach_specs() {
        for sem in [Semantics::Adversarial, Semantics::Choice] {
            // On the implicit abstraction, as the ranks (the stored one counts transitions
            // from every point, not from the safe ones: the summary's line would differ).
            let single = swc::driver::synthesize_with(
                &src,
                Some(sem),
                8 << 30,
                swc::driver::Graph::Implicit,
                &|_| 0,
                &mut |_| {},
                &Default::default(),
                None,
            )
            .unwrap_or_else(|_| panic!("{name}: the single-process synthesis"));
            assert!(single.controller.steps.is_some());
            let auto = swc::driver::synthesize(&src, Some(sem), 8 << 30, &mut |_| {}).unwrap();
            let want = swc::emit::bin::encode(&single.controller);
            assert!(
                swc::emit::bin::encode(&auto.controller) == want,
                "{name}: the stored and implicit abstractions' controllers differ"
            );
            let summary = untimed(&swc::report::synth_text(&single, "x"));
            assert!(summary.contains("  steps to "), "{name}: {summary}");
            for k in 1..=4 {
                let path = dir.join(format!("{name}-{sem:?}-{k}.bin"));
                let outcomes = Local::run(k, |comm| {
                    run::synthesize(
                        &src,
                        Some(sem),
                        8 << 30,
                        Some(&path),
                        comm,
                        &Default::default(),
                        &mut |_| {},
                    )
                    .map_err(|f| format!("{:?}", f.errors))
                });
                let got = std::fs::read(&path).unwrap();
                assert!(got == want, "{name} {sem:?} on {k} ranks: ctrl.bin differs");
                let root = outcomes.into_iter().next().unwrap().unwrap().unwrap();
                let text =
                    swc::report::synth_text_with(&root.synthesis, &root.breakdown, root.steps, "x");
                assert_eq!(
                    untimed(&text),
                    summary,
                    "{name} {sem:?} on {k} ranks: summary"
                );
            }
        }
    }
}

/// The masks and steps of [`reach::reach_avoid_with`], [`reach::reach_stay_with`] and
/// [`reach::recurrence_with`] on slabs cut anywhere (8 points, one row,
/// empty slabs, thinner than the halo), with the batch in use and with batches of 3 states,
/// are the single-process target game's; the consistency check passes on every rank and counts
/// what the single-process one counts.
#[test]
fn target_games_on_thin_and_empty_slabs_give_the_single_process_masks_and_steps() {
    use swc::distributed::reach;
    use swc::synthesis::arena::TransitionsArena;
    let mut exchanged_in_batches = false;
    for (name, src) in reach_specs() {
        let c = swc::driver::check(&src).unwrap();
        let reach_boxes = c.reach.clone().unwrap();
        let imp = swc::abstraction::implicit::Implicit::new(&c).unwrap();
        let points = imp.points();
        let halo = swc::distributed::halo(&imp);
        let row = imp.shape[0] as usize;
        let mut cuts: Vec<Vec<usize>> = vec![
            vec![8, 16, 24],
            vec![0, 0, points / 2 / 8 * 8],
            vec![points / 8 * 8, points / 8 * 8],
        ];
        if row % 8 == 0 {
            cuts.push((1..points / row).map(|i| i * row).take(5).collect());
        }
        let m = imp.modes();
        let problem = c.system.problem;
        for sem in [Semantics::Adversarial, Semantics::Choice] {
            let safe = swc::synthesis::implicit::points_in(&imp.shape, &imp.lo, &c.safe, &c.avoid);
            let target = safe.and(&swc::synthesis::implicit::points_in(
                &imp.shape,
                &imp.lo,
                &reach_boxes,
                &[],
            ));
            // As `synthesis::solve_implicit`: the safety controller of the target
            // (reach-and-stay) or of safe ∖ avoid (recurrence).
            let invariant = match problem {
                swc::vocab::Problem::ReachStay => Some(&target),
                swc::vocab::Problem::Recurrence => Some(&safe),
                _ => None,
            }
            .map(|set| swc::synthesis::implicit::safety(&imp, set, sem, &Default::default()).masks);
            let (want_masks, want_steps) = swc::synthesis::target_game(
                &TransitionsArena::new(&imp),
                &safe.flags(points),
                &target.flags(points),
                problem,
                invariant.as_deref(),
                sem,
            );
            let sample = swc::driver::audit_sample(&c);
            for cut in &cuts {
                let cut: Vec<usize> = cut.iter().map(|&x| x.min(points / 8 * 8)).collect();
                let slabs = Slabs::at(points, &cut, halo);
                // Tiny batches on the small lattices only: a level is sent in slices of a batch,
                // and slices of 3 states on 10⁶ points would be minutes of exchanges.
                for tiny in [false, true]
                    .into_iter()
                    .filter(|&t| !t || points <= 100_000)
                {
                    let parts = Local::run(slabs.ranks(), |comm| {
                        let own = slabs.own(comm.rank()).len();
                        let limits = if tiny {
                            safety::Limits {
                                batch: 3,
                                listed: 5,
                            }
                        } else {
                            safety::Limits::of(own)
                        };
                        let solve = match problem {
                            swc::vocab::Problem::ReachStay => reach::reach_stay_with,
                            swc::vocab::Problem::Recurrence => reach::recurrence_with,
                            _ => reach::reach_avoid_with,
                        };
                        let solved = solve(
                            &imp,
                            &c.safe,
                            &c.avoid,
                            &reach_boxes,
                            &slabs,
                            comm,
                            sem,
                            &Default::default(),
                            limits,
                        );
                        let audited = reach::audit(
                            &imp,
                            &c.safe,
                            &c.avoid,
                            &reach_boxes,
                            &slabs,
                            comm,
                            &solved,
                            problem,
                            sem,
                            sample,
                        )
                        .unwrap_or_else(|f| panic!("{name}: audit {f:?}"));
                        (
                            solved.masks.unpacked(0..own),
                            solved.steps.clone(),
                            solved.exchanges,
                            solved.rounds,
                            audited,
                        )
                    });
                    let masks: Vec<u8> = parts.iter().flat_map(|p| p.0.clone()).collect();
                    let steps: Vec<u32> = parts.iter().flat_map(|p| p.1.clone()).collect();
                    assert!(
                        masks.len() == points
                            && (0..points).all(|q| {
                                (0..m).all(|p| {
                                    (masks[q] >> p & 1 == 1)
                                        == (want_masks[q * m.div_ceil(8) + p / 8] >> (p % 8) & 1
                                            == 1)
                                })
                            }),
                        "{name} {sem:?} cut at {cut:?} tiny {tiny}: masks differ"
                    );
                    assert!(
                        steps == want_steps,
                        "{name} {sem:?} cut at {cut:?} tiny {tiny}: steps differ"
                    );
                    assert!(parts.iter().all(|p| (p.2, p.3) == (parts[0].2, parts[0].3)));
                    let audited = parts.iter().fold((0, 0), |a, p| (a.0 + p.4.0, a.1 + p.4.1));
                    let ctl = swc::synthesis::controller_of(
                        &c,
                        sem,
                        0,
                        swc::closed_loop::modeset::ModeSets::from_sets(want_masks.clone(), m),
                        Some(want_steps.clone()),
                    );
                    let single = swc::synthesis::audit::check(
                        &c,
                        &ctl,
                        sample,
                        swc::abstraction::implicit::Scratch::default,
                        |s, q, p, out| imp.post(q, p, s, out),
                    )
                    .unwrap();
                    assert_eq!(
                        audited,
                        (single.states, single.actions),
                        "{name}: audit counts"
                    );
                    if tiny && parts[0].3 > 0 && parts.len() > 1 {
                        exchanged_in_batches |= parts[0].2 > parts[0].3;
                    }
                }
            }
        }
    }
    assert!(
        exchanged_in_batches,
        "no level was exchanged in more than one batch"
    );
}

/// The consistency check of a reach-avoid slab finds a wrong step on another rank's point: a
/// successor's steps asked of its owner (heater3 with a target: 1.1·10⁶ points, the queries in
/// many rounds).
#[test]
fn the_reach_audit_asks_other_ranks_for_their_steps() {
    use swc::distributed::reach;
    let (name, src) = reach_specs()
        .into_iter()
        .find(|(n, _)| n == "heater3 + reach")
        .unwrap();
    let c = swc::driver::check(&src).unwrap();
    let reach_boxes = c.reach.clone().unwrap();
    let imp = swc::abstraction::implicit::Implicit::new(&c).unwrap();
    let points = imp.points();
    let slabs = Slabs::at(points, &[points / 2 / 8 * 8], swc::distributed::halo(&imp));
    let sample = swc::driver::audit_sample(&c);
    let results = Local::run(2, |comm| {
        let mut solved = reach::target_game(
            swc::vocab::Problem::ReachAvoid,
            &imp,
            &c.safe,
            &c.avoid,
            &reach_boxes,
            &slabs,
            comm,
            Semantics::Adversarial,
            &Default::default(),
        );
        // Rank 1 claims its winning points are all one step further than they are: their
        // predecessors on rank 0 no longer get closer.
        if comm.rank() == 1 {
            for k in solved.steps.iter_mut() {
                if *k != swc::closed_loop::controller::UNREACHABLE && *k > 0 {
                    *k += 1;
                }
            }
        }
        reach::audit(
            &imp,
            &c.safe,
            &c.avoid,
            &reach_boxes,
            &slabs,
            comm,
            &solved,
            swc::vocab::Problem::ReachAvoid,
            Semantics::Adversarial,
            sample,
        )
    });
    let failures: Vec<_> = results.iter().filter_map(|r| r.as_ref().err()).collect();
    assert!(
        !failures.is_empty(),
        "{name}: the audit missed the wrong steps"
    );
    assert!(
        results[0].is_err(),
        "{name}: rank 0's points lead to rank 1's (its failure needs rank 1's steps)"
    );
}
