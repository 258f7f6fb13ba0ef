//! Reach-and-stay and recurrence in the closed loop (issue 12): from random winning starts, for
//! 1000 periods, under both semantics, the plant integrated by classical Runge–Kutta (RK4, 400
//! steps per period) independently of the matrix exponential the abstraction and the loop use.
//! What is checked here from the samples, not from the loop's own verdict alone:
//!
//! - reach-and-stay: the symbolic state enters the goal (0 steps) by the start's steps and is
//!   at it at every later sample, and from then on the plant is within ε of the target box;
//! - recurrence: the symbolic state is at a visit by the start's steps and then again at most
//!   1 + the controller's largest steps periods later, every time, each visit with the plant
//!   within ε of the target box.
//!
//! Both examples (`specs/boost_regulate.sw`, `specs/patrol.sw`) and a wrong controller that
//! must be caught.

use crate::common;

use swc::closed_loop::controller::{Controller, Problem, UNREACHABLE};
use swc::closed_loop::simulate::{Policy, Violation, simulate_plant};
use swc::driver;
use swc::syntax::ast::Semantics;

use common::{Rng, rk4, spec, swc};

/// The steps of the symbolic state of a sample, found from its lattice point, mode and counter.
fn steps_at(ctl: &Controller, q: &[f64], mode: usize, counter: usize) -> u32 {
    let k: Vec<i64> = q.iter().map(|v| (v / ctl.spacing).round() as i64).collect();
    let flat = ctl
        .flat_index(&k)
        .expect("a sample's lattice point is in the domain");
    // With dwell time the sample's mode is the symbolic state's current mode.
    ctl.steps.as_ref().unwrap()[ctl.state_index(flat, mode, counter)]
}

/// Runs `starts` random starts for 1000 periods each; returns (runs, visits or entries, the
/// largest gap between visits seen).
fn check(text: &str, what: &str, starts: usize, rng: &mut Rng) -> (usize, usize, usize) {
    let s = driver::synthesize(text, None, u128::MAX, &mut |_| {})
        .unwrap_or_else(|e| panic!("{what}: {e:?}"));
    let (c, ctl) = (&s.certified, &s.controller);
    let plant = |p: usize, x: &[f64]| {
        let (a, b, _) = c.modes[p].affine().unwrap();
        rk4(a, b, c.tau_s, x)
    };
    let max_steps = ctl
        .steps
        .as_ref()
        .unwrap()
        .iter()
        .filter(|&&k| k != UNREACHABLE)
        .max()
        .copied()
        .unwrap() as usize;
    let target = &c.system.reach.as_ref().unwrap()[0];
    let eps = c.epsilon * (1.0 + 1e-9);
    let near_target =
        |x: &[f64]| (0..x.len()).all(|i| target.lo[i] - eps <= x[i] && x[i] <= target.hi[i] + eps);
    let dom = &c.system.domain;
    let (mut runs, mut tries, mut visits, mut largest) = (0, 0, 0, 0);
    while runs < starts {
        tries += 1;
        assert!(tries < 1000 * starts, "{what}: too few winning starts");
        let x0: Vec<f64> = (0..2)
            .map(|i| dom.lo[i] + rng.next() * (dom.hi[i] - dom.lo[i]))
            .collect();
        let policy = if rng.next() < 0.5 {
            Policy::Lazy
        } else {
            Policy::First
        };
        let Ok(t) = simulate_plant(c, ctl, &x0, None, 1000, policy, &plant) else {
            continue; // not a winning start
        };
        runs += 1;
        let from = format!("{what} from {x0:?} ({policy:?})");
        assert_eq!(t.violation, None, "{from}");
        assert_eq!(t.samples.len(), 1001, "{from}: the run goes on");
        let bound = t.bound.unwrap();
        let at_goal: Vec<bool> = t
            .samples
            .iter()
            .map(|s| steps_at(ctl, &s.q, s.mode, s.counter) == 0)
            .collect();
        let first = at_goal
            .iter()
            .position(|&g| g)
            .unwrap_or_else(|| panic!("{from}: never at the goal"));
        assert!(first <= bound, "{from}: first at {first} > bound {bound}");
        assert_eq!(t.reached, Some(first), "{from}");
        match ctl.problem {
            Problem::ReachStay => {
                for (k, s) in t.samples.iter().enumerate().skip(first) {
                    assert!(at_goal[k], "{from}: left the goal at {k}");
                    assert!(near_target(&s.x), "{from}: plant outside target ⊕ ε at {k}");
                }
                visits += 1;
            }
            Problem::Recurrence => {
                let at: Vec<usize> = (0..at_goal.len()).filter(|&k| at_goal[k]).collect();
                assert_eq!(t.visits, at, "{from}");
                for w in at.windows(2) {
                    let gap = w[1] - w[0];
                    assert!(
                        gap <= max_steps + 1,
                        "{from}: gap {gap} > {}",
                        max_steps + 1
                    );
                    largest = largest.max(gap);
                }
                // The run ends less than a gap after the last visit.
                assert!(1000 - at.last().unwrap() <= max_steps + 1, "{from}");
                for &k in &at {
                    assert!(
                        near_target(&t.samples[k].x),
                        "{from}: visit {k} outside target ⊕ ε"
                    );
                }
                visits += at.len();
            }
            p => panic!("{what}: {p:?}"),
        }
    }
    (runs, visits, largest)
}

#[test]
fn reach_and_stay_enters_and_stays_from_random_starts() {
    let mut rng = Rng(1201);
    for sem in [Semantics::Adversarial, Semantics::Choice] {
        let text = format!("{}\nsemantics {}\n", spec("boost_regulate.sw"), sem.name());
        let (runs, entries, _) = check(&text, &format!("boost_regulate {sem:?}"), 20, &mut rng);
        eprintln!(
            "boost_regulate {sem:?}: {runs} runs of 1000 periods, {entries} entered and stayed"
        );
        assert_eq!(entries, runs);
    }
}

#[test]
fn recurrence_visits_again_and_again_from_random_starts() {
    let mut rng = Rng(1202);
    for sem in [Semantics::Adversarial, Semantics::Choice] {
        let text = format!("{}\nsemantics {}\n", spec("patrol.sw"), sem.name());
        let (runs, visits, largest) = check(&text, &format!("patrol {sem:?}"), 20, &mut rng);
        eprintln!(
            "patrol {sem:?}: {runs} runs of 1000 periods, {visits} visits, largest gap {largest}"
        );
        assert!(visits > 20 * runs, "{visits} visits in {runs} runs");
    }
}

/// A controller whose steps claim more than it has (every goal state's 0 moved to the
/// neighbouring state) is caught by the loop, not run silently.
#[test]
fn a_wrong_recurrence_controller_is_caught() {
    let s = driver::synthesize(&spec("patrol.sw"), None, u128::MAX, &mut |_| {}).unwrap();
    let (c, mut ctl) = (&s.certified, s.controller.clone());
    // Claim that every winning state is a visit: the loop must then find the plant outside
    // the target ⊕ ε at a "visit".
    for k in ctl.steps.as_mut().unwrap().iter_mut() {
        if *k != UNREACHABLE {
            *k = 0;
        }
    }
    let plant = |p: usize, x: &[f64]| {
        let (a, b, _) = c.modes[p].affine().unwrap();
        rk4(a, b, c.tau_s, x)
    };
    let t = simulate_plant(c, &ctl, &[3.0, -3.0], None, 100, Policy::Lazy, &plant).unwrap();
    assert!(
        matches!(t.violation, Some(Violation::OutsideTarget { .. })),
        "{:?}",
        t.violation
    );
}

/// Through the binary: synth writes a version 2 file, info and verify read it, simulate reports
/// the entry or the visits (issue 12).
#[test]
fn cli_runs_both_objectives() {
    let dir = common::temp_dir("objectives");
    for (case, from, expect) in [
        ("reach_stay", "1.5,1.5", "target entered    at period"),
        ("recurrence", "1.5,1.5", "target visited    "),
    ] {
        let spec = format!("tests/cases/ok/{case}.sw");
        let bin = dir.join(format!("{case}.bin"));
        let bin = bin.to_str().unwrap();
        let (code, out, err) = swc(&["synth", &spec, "-o", bin]);
        assert_eq!(code, 0, "{out}{err}");
        let (code, out, _) = swc(&["info", bin]);
        assert_eq!(code, 0);
        assert!(out.contains("format version 2"), "{out}");
        assert!(out.contains("steps            at most"), "{out}");
        let (code, out, err) = swc(&["verify", &spec, bin]);
        assert_eq!(code, 0, "{out}{err}");
        let (code, out, err) = swc(&["simulate", &spec, bin, "--from", from, "--steps", "200"]);
        assert_eq!(code, 0, "{out}{err}");
        assert!(out.contains(expect), "{case}: {out}");
        assert!(out.contains("every guarantee held"), "{out}");
    }
    std::fs::remove_dir_all(&dir).ok();
}
