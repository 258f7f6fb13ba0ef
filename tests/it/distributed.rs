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
                let text = swc::report::synth_text_with(&root.synthesis, &root.breakdown, "x");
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
