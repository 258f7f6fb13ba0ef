//! The end-to-end soundness test: from many random initial states in the controllers' domains,
//! for the paper's two examples and both semantics, the closed loop on the real dynamics with
//! the tracking refinement keeps every guarantee for 1000 periods (‖x − q‖ ≤ ε, the safe set
//! inflated by ε, the avoid set deflated by ε, the dwell time).

use crate::common;

use swc::closed_loop::simulate::{Policy, simulate};
use swc::driver;
use swc::syntax::ast::Semantics;

use common::Rng;

fn closed_loop(name: &str, semantics: Semantics, runs: usize, steps: usize, seed: u64) {
    let text =
        std::fs::read_to_string(format!("{}/specs/{name}", env!("CARGO_MANIFEST_DIR"))).unwrap();
    let s = driver::synthesize(&text, Some(semantics), u128::MAX, &mut |_| {}).unwrap();
    let (c, ctl) = (&s.certified, &s.controller);
    let dom = &c.system.domain;
    let mut rng = Rng(seed);
    let (mut started, mut tries, mut switches) = (0, 0, 0);
    while started < runs {
        tries += 1;
        assert!(tries < 100 * runs, "{name}: too few winning initial states");
        let x0: Vec<f64> = (0..dom.lo.len())
            .map(|i| dom.lo[i] + rng.next() * (dom.hi[i] - dom.lo[i]))
            .collect();
        let policy = if started % 2 == 0 {
            Policy::Lazy
        } else {
            Policy::First
        };
        let t = match simulate(c, ctl, &x0, None, steps, policy) {
            Ok(t) => t,
            Err(_) => continue, // not in the winning set: not a start the controller promises
        };
        started += 1;
        assert_eq!(
            t.violation, None,
            "{name} {semantics:?} from {x0:?} ({policy:?})"
        );
        assert_eq!(t.samples.len(), steps + 1);
        switches += t
            .samples
            .windows(2)
            .filter(|w| w[0].mode != w[1].mode)
            .count();
    }
    // The loop really switches (it is not a trivial single-mode run).
    eprintln!(
        "{name} {semantics:?}: {started} runs of {steps} periods, {tries} tries, {switches} switches"
    );
    assert!(switches > 0, "{name}: no switching at all");
}

#[test]
fn boost_closed_loop_keeps_every_guarantee() {
    closed_loop("boost.sw", Semantics::Adversarial, 40, 1000, 1);
    closed_loop("boost.sw", Semantics::Choice, 40, 1000, 2);
}

#[test]
fn dwell_closed_loop_keeps_every_guarantee() {
    closed_loop("dwell.sw", Semantics::Adversarial, 40, 1000, 3);
    closed_loop("dwell.sw", Semantics::Choice, 40, 1000, 4);
}

#[test]
fn coarse_boost_closed_loop() {
    closed_loop("boost_coarse.sw", Semantics::Adversarial, 40, 1000, 5);
    closed_loop("boost_coarse.sw", Semantics::Choice, 40, 1000, 6);
}

/// The checks can fail: a controller that allows every mode everywhere (not the synthesized
/// one) is caught — the symbolic state runs out of the domain (`Stuck`), or, with a safe set
/// smaller than the domain, the plant leaves the guaranteed safe set (`LeftSafe`).
#[test]
fn a_wrong_controller_is_caught() {
    use swc::closed_loop::simulate::Violation;
    let spec = |name: &str| {
        std::fs::read_to_string(format!("{}/specs/{name}", env!("CARGO_MANIFEST_DIR"))).unwrap()
    };
    let narrow = spec("boost.sw").replace(
        "safe   [1.3, 1.7] x [5.7, 5.8]",
        "safe   [1.45, 1.55] x [5.7, 5.8]",
    );
    assert!(narrow.contains("[1.45, 1.55]"));
    for (text, expect_left_safe) in [(spec("boost_coarse.sw"), false), (narrow, true)] {
        let s = driver::synthesize(&text, None, u128::MAX, &mut |_| {}).unwrap();
        let mut wrong = s.controller.clone();
        let states = wrong.states();
        wrong.allowed = swc::closed_loop::controller::ModeSets::from_sets(vec![0b11; states], 2);
        let x0 = [1.5, 5.75];
        let t = simulate(&s.certified, &wrong, &x0, Some(1), 1000, Policy::Lazy).unwrap();
        match t.violation {
            Some(Violation::LeftSafe { .. }) => {}
            Some(Violation::Stuck { .. }) if !expect_left_safe => {}
            other => panic!("expected a violation, got {other:?}"),
        }
    }
}

/// `swc simulate` through the binary: a run that keeps its guarantees exits 0 and writes the CSV;
/// a controller of another spec, or a start outside the winning set, is refused (exit 1).
#[test]
fn simulate_cli() {
    let run = common::swc;
    let dir = common::temp_dir("sim");
    let ctl = dir.join("c.bin");
    let csv = dir.join("t.csv");
    let (ctl_s, csv_s) = (ctl.to_str().unwrap(), csv.to_str().unwrap());
    assert_eq!(run(&["synth", "specs/boost_coarse.sw", "-o", ctl_s]).0, 0);
    let (code, out, err) = run(&[
        "simulate",
        "specs/boost_coarse.sw",
        ctl_s,
        "--from",
        "1.5,5.75",
        "--steps",
        "200",
        "-o",
        csv_s,
    ]);
    assert_eq!(code, 0, "{err}");
    assert!(out.contains("every guarantee held"), "{out}");
    let text = std::fs::read_to_string(&csv).unwrap();
    assert!(text.starts_with("t,i_l,v,q_i_l,q_v,mode,counter,distance,sample\n"));
    assert_eq!(text.lines().count(), 202);
    let (code, _, err) = run(&["simulate", "specs/boost.sw", ctl_s, "--from", "1.5,5.75"]);
    assert_eq!(code, 1);
    assert!(err.contains("another spec"), "{err}");
    let (code, _, err) = run(&["simulate", "specs/boost_coarse.sw", ctl_s, "--from", "9,9"]);
    assert_eq!(code, 1);
    assert!(err.contains("outside the controller's domain"), "{err}");
    std::fs::remove_dir_all(&dir).ok();
}

/// Dense output: the points between samples lie on the exact flow (the last substep of a period
/// lands on the next sample), and a CSV with dense rows reads back for plotting.
#[test]
fn dense_output_follows_the_flow() {
    let text = std::fs::read_to_string(format!(
        "{}/specs/boost_coarse.sw",
        env!("CARGO_MANIFEST_DIR")
    ))
    .unwrap();
    let s = driver::synthesize(&text, None, u128::MAX, &mut |_| {}).unwrap();
    let t = swc::closed_loop::simulate::simulate_dense(
        &s.certified,
        &s.controller,
        &[1.5, 5.75],
        None,
        50,
        Policy::Lazy,
        5,
    )
    .unwrap();
    assert_eq!(t.violation, None);
    assert_eq!(t.dense.len(), 50 * 4);
    for (k, w) in t.samples.windows(2).enumerate() {
        // One more substep from the period's last dense point reaches the next sample.
        let (_, last, mode) = &t.dense[4 * k + 3];
        assert_eq!(*mode, w[0].mode);
        let (a, b, _) = s.certified.modes[*mode].affine().unwrap();
        let sub = swc::numerics::flow::affine_flow(a, b, s.certified.tau_s / 5.0);
        let next = sub.apply(last);
        for i in 0..2 {
            assert!((next[i] - w[1].x[i]).abs() < 1e-12, "period {k}");
        }
    }
    let csv = swc::closed_loop::simulate::csv(
        &t,
        &s.controller.state_names,
        &s.controller.mode_names,
        s.controller.tau_s,
    );
    let back = swc::closed_loop::simulate::parse_csv(
        &csv,
        &s.controller.state_names,
        &s.controller.mode_names,
    )
    .unwrap();
    assert_eq!(back.len(), t.samples.len() + t.dense.len());
}

/// Guarantees are for sampling instants (issue 9, item 4): a mode turning half a circle per
/// period keeps every sampled guarantee, yet between two instants the plant is inside the box
/// the report guarantees avoided at the instants. What `swc check` guarantees at every time (the
/// sets with ε + δ) holds at every dense point, and δ bounds every observed excursion.
#[test]
fn guarantees_hold_at_samples_and_the_excursion_bound_between() {
    let text = std::fs::read_to_string(format!(
        "{}/tests/cases/ok/between_samples.sw",
        env!("CARGO_MANIFEST_DIR")
    ))
    .unwrap();
    let s = driver::synthesize(&text, None, u128::MAX, &mut |_| {}).unwrap();
    let (c, ctl) = (&s.certified, &s.controller);
    let g = swc::closed_loop::guarantee::guarantees(c);
    let avoided = g.avoids[0].clone().expect("the avoid box is wider than 2ε");
    let inside =
        |x: &[f64], (lo, hi): &(Vec<f64>, Vec<f64>)| (0..2).all(|i| lo[i] <= x[i] && x[i] <= hi[i]);
    let delta = g.between.excursion;
    assert!(delta.is_finite() && delta > 0.0);
    let t =
        swc::closed_loop::simulate::simulate_dense(c, ctl, &[1.0, 0.0], None, 20, Policy::Lazy, 20)
            .unwrap();
    assert_eq!(t.violation, None);
    assert!(t.samples.iter().all(|smp| !inside(&smp.x, &avoided)));
    let crossing = t
        .dense
        .iter()
        .filter(|(_, x, _)| inside(x, &avoided))
        .count();
    assert!(
        crossing > 0,
        "the plant never entered the box between samples"
    );
    // δ bounds the excursion from the period's sample to every dense point of the period.
    for (time, x, _) in &t.dense {
        let smp = &t.samples[(time / c.tau_s).floor() as usize];
        let d = ((x[0] - smp.x[0]).powi(2) + (x[1] - smp.x[1]).powi(2)).sqrt();
        assert!(d <= delta, "excursion {d} > δ = {delta} at t = {time}");
    }
}
