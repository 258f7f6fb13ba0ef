//! `swc verify`: accepts every controller `swc synth` writes for the examples (both semantics,
//! safety and reach-avoid, with and without dwell time) and rejects hand-corrupted ones.

use crate::common;

use swc::closed_loop::verify;
use swc::driver;
use swc::syntax::ast::Semantics;

fn text(path: &str) -> String {
    std::fs::read_to_string(format!("{}/{path}", env!("CARGO_MANIFEST_DIR"))).unwrap()
}

fn small_dwell() -> String {
    text("specs/dwell.sw").replace(
        "precision eta = 1/(100*sqrt(2))",
        "precision eta = 1/(10*sqrt(2))",
    )
}

#[test]
fn synthesized_controllers_verify() {
    for (name, spec) in [
        ("boost_coarse", text("specs/boost_coarse.sw")),
        ("boost", text("specs/boost.sw")),
        ("dwell (coarse)", small_dwell()),
        ("dwell", text("specs/dwell.sw")),
        ("reach_avoid", text("tests/cases/ok/reach_avoid.sw")),
        ("reach_stay", text("tests/cases/ok/reach_stay.sw")),
        ("recurrence", text("tests/cases/ok/recurrence.sw")),
        ("boost_regulate", text("specs/boost_regulate.sw")),
        ("patrol", text("specs/patrol.sw")),
    ] {
        for sem in [Semantics::Adversarial, Semantics::Choice] {
            let s = driver::synthesize(&spec, Some(sem), u128::MAX, &mut |_| {}).unwrap();
            let v = verify::verify(&s.certified, &s.controller)
                .unwrap_or_else(|f| panic!("{name} {sem:?}: {f:?}"));
            assert_eq!(v.winning_states, s.controller.winning_states(), "{name}");
            assert!(v.actions_checked >= v.winning_states);
        }
    }
}

#[test]
fn corrupted_controllers_are_rejected() {
    for spec in [text("specs/boost_coarse.sw"), small_dwell()] {
        let s = driver::synthesize(&spec, None, u128::MAX, &mut |_| {}).unwrap();
        let ctl = &s.controller;
        // 1. A losing state declared winning (all modes allowed): it is outside W, so one of
        //    its modes leads out — or it is unsafe.
        let losing = (0..ctl.states()).find(|&q| !ctl.is_winning(q)).unwrap();
        let mut bad = ctl.clone();
        for p in 0..ctl.modes() {
            bad.allowed.insert(losing, p);
        }
        assert!(
            verify::verify(&s.certified, &bad).is_err(),
            "losing state {losing} passed"
        );
        // 2. A winning state given a mode the game did not allow (if any exists and its
        //    successors are not all winning): found by the check.
        let mut caught = 0;
        for st in 0..ctl.states() {
            if !ctl.is_winning(st) {
                continue;
            }
            for p in 0..ctl.modes() {
                if !ctl.is_allowed(st, p) {
                    let mut bad = ctl.clone();
                    bad.allowed.insert(st, p);
                    if verify::verify(&s.certified, &bad).is_err() {
                        caught += 1;
                    }
                }
            }
            if caught >= 3 {
                break;
            }
        }
        assert!(caught >= 3, "only {caught} corrupted modes caught");
    }
}

/// Reach-and-stay and recurrence controllers with a wrong goal or a wrong action at the goal
/// are rejected (issue 12).
#[test]
fn corrupted_goals_are_rejected() {
    use swc::closed_loop::controller::UNREACHABLE;
    let patrol = text("specs/patrol.sw").replace(
        "precision eta = 1/(100*sqrt(2))",
        "precision eta = 1/(4*sqrt(2))",
    );
    for (name, spec) in [
        ("reach_stay", text("tests/cases/ok/reach_stay.sw")),
        ("boost_regulate", text("specs/boost_regulate.sw")),
        ("patrol (coarse)", patrol),
    ] {
        let s = driver::synthesize(&spec, None, u128::MAX, &mut |_| {}).unwrap();
        let ctl = &s.controller;
        let steps = ctl.steps.as_ref().unwrap();
        assert!(verify::verify(&s.certified, ctl).is_ok(), "{name}");
        // 1. A winning state outside the goal claimed to be at it.
        let outside = (0..ctl.states())
            .find(|&st| steps[st] != UNREACHABLE && steps[st] > 0)
            .unwrap_or_else(|| panic!("{name}: every winning state is at the goal"));
        let mut bad = ctl.clone();
        bad.steps.as_mut().unwrap()[outside] = 0;
        let e = verify::verify(&s.certified, &bad);
        assert!(e.is_err(), "{name}: a false goal state passed");
        // 2. At the goal, a mode the game did not keep there: caught whenever it can lead out
        //    of the goal (reach-and-stay) or of the winning set (recurrence).
        let mut caught = 0;
        for st in (0..ctl.states()).filter(|&st| steps[st] == 0) {
            for p in (0..ctl.modes()).filter(|&p| !ctl.is_allowed(st, p)) {
                let mut bad = ctl.clone();
                bad.allowed.insert(st, p);
                if let Err(f) = verify::verify(&s.certified, &bad) {
                    assert!(
                        f.what.contains("is allowed, but") || f.what.contains("before the dwell"),
                        "{name}: {}",
                        f.what
                    );
                    caught += 1;
                }
            }
            if caught >= 3 {
                break;
            }
        }
        assert!(caught >= 1, "{name}: no corrupted goal action caught");
        eprintln!(
            "{name}: {caught} corrupted goal actions caught; false goal: {:?}",
            e.err().unwrap().what
        );
    }
}

/// Issue 35: off a terminal (here stderr is a pipe) a stage that runs longer than 2 s says so in
/// a line, and says when it is done; a short one prints nothing. `verify` of the SCOTS pendulum
/// takes about 4 s on 2 cores (`--threads 1` makes sure it is long enough on any machine).
#[test]
fn long_stages_print_lines_off_a_terminal() {
    let dir = common::temp_dir("verify-lines");
    let path = dir.join("p.bin");
    let p = path.to_str().unwrap();
    let started = std::time::Instant::now();
    let (code, _, err) = common::swc(&["synth", "specs/pendulum_scots.sw", "-o", p]);
    let took = started.elapsed().as_secs_f64();
    assert_eq!(code, 0, "{err}");
    // About 0.8 s on an idle machine; on a loaded one its stage may pass the 2 s at which a
    // line is due, and then the line is right: only a run well under 2 s must print nothing.
    assert!(
        took > 1.8 || !err.contains("swc: "),
        "a short synthesis printed progress: {err}"
    );
    let (code, out, err) = common::swc(&["verify", "specs/pendulum_scots.sw", p, "--threads", "1"]);
    assert_eq!(code, 0, "{out}{err}");
    let lines: Vec<&str> = err.lines().collect();
    assert!(
        lines
            .first()
            .is_some_and(|l| l.starts_with("swc: verify (")),
        "{err}"
    );
    assert!(
        lines
            .last()
            .is_some_and(|l| l.starts_with("swc: verify done (")),
        "{err}"
    );
    assert!(out.contains("holds"), "{out}");
    std::fs::remove_dir_all(&dir).ok();
}

/// `swc verify` through the binary: accepts what `swc synth` wrote, rejects a hand-corrupted file
/// (re-sealed with a valid checksum) and a controller of another spec.
#[test]
fn verify_cli() {
    let run = common::swc;
    let dir = common::temp_dir("verify");
    let path = dir.join("c.bin");
    let p = path.to_str().unwrap();
    assert_eq!(run(&["synth", "specs/boost_coarse.sw", "-o", p]).0, 0);
    let (code, out, err) = run(&["verify", "specs/boost_coarse.sw", p]);
    assert_eq!(code, 0, "{err}");
    assert!(out.contains("holds"), "{out}");
    // Corrupt: declare a losing state winning with every mode, and re-seal the file.
    let mut ctl = swc::emit::bin::read(&path).unwrap();
    let losing = (0..ctl.states()).find(|&s| !ctl.is_winning(s)).unwrap();
    ctl.allowed.insert(losing, 0);
    ctl.allowed.insert(losing, 1);
    swc::emit::bin::write(&ctl, &path).unwrap();
    let (code, _, err) = run(&["verify", "specs/boost_coarse.sw", p]);
    assert_eq!(code, 1);
    assert!(err.contains("does not hold"), "{err}");
    let (code, _, err) = run(&["verify", "specs/boost.sw", p]);
    assert_eq!(code, 1);
    assert!(err.contains("another spec"), "{err}");
    std::fs::remove_dir_all(&dir).ok();
}

/// The reference integration catches a Taylor post that is off by more than e (issue 35: the
/// references are now integrated in batches of lattice points, and this must still fail): the
/// pendulum's controller checked against a certificate whose integrator takes one step of
/// degree 2 per period instead of the proven ones.
#[test]
fn a_wrong_taylor_post_is_caught_by_the_reference() {
    let text =
        common::spec("pendulum.sw").replace("precision epsilon = 0.15", "precision epsilon = 0.3");
    let s = swc::driver::synthesize(&text, None, u128::MAX, &mut |_| {}).unwrap();
    assert!(swc::closed_loop::verify::verify(&s.certified, &s.controller).is_ok());
    let mut bad = s.certified.clone();
    let mut changed = 0;
    for m in &mut bad.modes {
        if let swc::certify::ModeDynamics::Nonlinear(n) = &mut m.dynamics {
            n.flow.order = 2;
            n.flow.h *= n.flow.steps as f64;
            n.flow.steps = 1;
            changed += 1;
        }
    }
    assert!(changed > 0);
    let e = swc::closed_loop::verify::verify(&bad, &s.controller).unwrap_err();
    assert!(
        e.what.contains("differs from an independent integration"),
        "{}",
        e.what
    );
}
