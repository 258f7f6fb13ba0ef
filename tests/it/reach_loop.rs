//! Progress in the closed loop (issue 9): for reach-avoid, under both semantics and with and
//! without a dwell time, the tracking refinement must bring the plant's symbolic state into the
//! target within the start's steps-to-target, never get stuck, and keep every safety guarantee
//! at every sampling instant. The plant is integrated by classical Runge–Kutta (RK4, 400 steps
//! per period), independently of the matrix exponential the abstraction and the loop use.

use crate::common;

use swc::closed_loop::simulate::{Policy, simulate_plant};
use swc::driver;
use swc::syntax::ast::Semantics;

use common::{Rng, rk4};

/// Every winning start among `starts` random points: arrives within its bound, no violation.
/// Returns (runs, the largest arrival period, runs that switched).
fn check_spec(text: &str, what: &str, starts: usize, rng: &mut Rng) -> (usize, usize, usize) {
    let s = driver::synthesize(text, None, u128::MAX, &mut |_| {})
        .unwrap_or_else(|e| panic!("{what}: {e:?}\n{text}"));
    let (c, ctl) = (&s.certified, &s.controller);
    let plant = |p: usize, x: &[f64]| {
        let (a, b, _) = c.modes[p].affine().unwrap();
        rk4(a, b, c.tau_s, x)
    };
    let dom = &c.system.domain;
    let (mut runs, mut latest, mut switched) = (0, 0, 0);
    for _ in 0..starts {
        let x0: Vec<f64> = (0..2)
            .map(|i| dom.lo[i] + rng.next() * (dom.hi[i] - dom.lo[i]))
            .collect();
        let policy = if rng.next() < 0.5 {
            Policy::Lazy
        } else {
            Policy::First
        };
        let Ok(t) = simulate_plant(c, ctl, &x0, None, 10_000, policy, &plant) else {
            continue; // not a winning start
        };
        runs += 1;
        let bound = t.bound.expect("a reach-avoid controller has steps");
        assert_eq!(t.violation, None, "{what} from {x0:?}\n{text}");
        let k = t
            .reached
            .unwrap_or_else(|| panic!("{what} from {x0:?}: never reached"));
        assert!(
            k <= bound,
            "{what} from {x0:?}: reached at {k} > bound {bound}"
        );
        assert_eq!(t.samples.len(), k + 1);
        latest = latest.max(k);
        if t.samples.windows(2).any(|w| w[0].mode != w[1].mode) {
            switched += 1;
        }
    }
    (runs, latest, switched)
}

/// A random 2-D reach-avoid spec: modes A_p = −a I + [[0, w/d_p], [−w, 0]] decrease in
/// M_p = diag(d_p, 1) at rate a exactly; with `dwell`, one M per mode (μ > 1 when the d_p
/// differ) and a dwell time long enough for Thm 4.2.
fn random_spec(rng: &mut Rng, semantics: Semantics, dwell: bool) -> String {
    let r = |rng: &mut Rng, lo: f64, hi: f64| lo + rng.next() * (hi - lo);
    let a = r(rng, 0.4, 1.4);
    let d: Vec<f64> = (0..2)
        .map(|_| {
            if dwell {
                [1.0, 1.5, 2.0][(rng.next() * 3.0) as usize]
            } else {
                1.0
            }
        })
        .collect();
    let mut modes = String::new();
    for (p, dp) in d.iter().enumerate() {
        let w = r(rng, -2.0, 2.0);
        let (b1, b2) = (r(rng, -1.5, 1.5), r(rng, -1.5, 1.5));
        modes += &format!(
            "mode m{p} {{ A = [[{}, {}], [{}, {}]]; b = [{b1}, {b2}] }}\n",
            -a,
            w / dp,
            -w,
            -a
        );
    }
    let certificate = if dwell {
        format!(
            "lyapunov multiple quadratic {{ M[m0] = [[{}, 0], [0, 1]]; M[m1] = [[{}, 0], [0, 1]] }}\n",
            d[0], d[1]
        )
    } else {
        "lyapunov common quadratic { M = [[1, 0], [0, 1]] }\n".to_string()
    };
    let tau = 0.5;
    let dwell_line = if dwell {
        // τd > ln μ / κ with μ = √(max d / min d), κ = a; at least 2 periods.
        let mu = (d[0].max(d[1]) / d[0].min(d[1])).sqrt();
        let n = ((mu.ln() / a / tau).floor() as u32 + 1).max(2);
        format!("dwell {}\n", n as f64 * tau)
    } else {
        String::new()
    };
    let (ax, ay) = (r(rng, -1.5, 1.0), r(rng, -1.5, 1.0));
    let (tx, ty) = (r(rng, -1.2, 1.0), r(rng, -1.2, 1.0));
    format!(
        "system random\nstate x1, x2\n{modes}{certificate}sampling {tau}\n{dwell_line}\
         precision epsilon = {eps}\ndomain [-2, 2] x [-2, 2]\nsafe [-1.8, 1.8] x [-1.8, 1.8]\n\
         avoid [{ax}, {}] x [{ay}, {}]\nreach [{tx}, {}] x [{ty}, {}]\nsemantics {}\n",
        ax + r(rng, 0.2, 0.6),
        ay + r(rng, 0.2, 0.6),
        tx + r(rng, 0.1, 0.4),
        ty + r(rng, 0.1, 0.4),
        semantics.name(),
        eps = r(rng, 0.25, 0.5),
    )
}

#[test]
fn the_issue_reproducer_reaches_the_target() {
    let text = std::fs::read_to_string(format!(
        "{}/tests/cases/ok/reach_avoid_choice.sw",
        env!("CARGO_MANIFEST_DIR")
    ))
    .unwrap();
    let s = driver::synthesize(&text, None, u128::MAX, &mut |_| {}).unwrap();
    let (c, ctl) = (&s.certified, &s.controller);
    let t = swc::closed_loop::simulate::simulate(c, ctl, &[-0.32, 0.74], None, 1000, Policy::Lazy)
        .unwrap();
    assert_eq!(t.violation, None);
    assert_eq!(t.bound, Some(2));
    assert_eq!(t.reached, Some(2), "{:?}", t.samples);
    let mut rng = Rng(9);
    let (runs, _, _) = check_spec(&text, "reproducer", 300, &mut rng);
    assert!(runs > 100, "{runs} winning starts");
}

#[test]
fn random_reach_avoid_closed_loops_arrive_within_the_bound() {
    let mut rng = Rng(0x9e37_79b9_7f4a_7c15);
    let (mut specs, mut runs, mut switched, mut latest) = (0, 0, 0, 0);
    for k in 0..48 {
        let semantics = if k % 2 == 0 {
            Semantics::Choice
        } else {
            Semantics::Adversarial
        };
        let dwell = k % 4 >= 2;
        let text = random_spec(&mut rng, semantics, dwell);
        let what = format!("spec {k} ({semantics:?}, dwell {dwell})");
        // A spec whose target meets no safe lattice point, or that the theorems refuse, is
        // skipped: this test is about the closed loop of accepted specs.
        if driver::check(&text).is_err() {
            continue;
        }
        let (r, l, sw) = check_spec(&text, &what, 150, &mut rng);
        if r > 0 {
            specs += 1;
        }
        runs += r;
        switched += sw;
        latest = latest.max(l);
    }
    eprintln!("{specs} specs, {runs} runs, {switched} with a switch, latest arrival {latest}");
    assert!(specs >= 30 && runs >= 1000, "{specs} specs, {runs} runs");
    assert!(switched > 0 && latest > 2);
}

/// The checks can fail: with steps-to-target that do not decrease along the abstraction (every
/// winning non-target state claims 1 step), the loop finds no successor closer to the target
/// and reports it, never a silent success.
#[test]
fn a_controller_without_progress_is_caught() {
    let text = std::fs::read_to_string(format!(
        "{}/tests/cases/ok/reach_avoid_choice.sw",
        env!("CARGO_MANIFEST_DIR")
    ))
    .unwrap();
    let s = driver::synthesize(&text, None, u128::MAX, &mut |_| {}).unwrap();
    let mut wrong = s.controller.clone();
    for k in wrong.steps.as_mut().unwrap().iter_mut() {
        if *k != u32::MAX && *k > 1 {
            *k = 1;
        }
    }
    let t = swc::closed_loop::simulate::simulate(
        &s.certified,
        &wrong,
        &[-0.32, 0.74],
        None,
        100,
        Policy::Lazy,
    )
    .unwrap();
    assert_eq!(t.bound, Some(1));
    assert!(
        matches!(
            t.violation,
            Some(
                swc::closed_loop::simulate::Violation::Stuck { .. }
                    | swc::closed_loop::simulate::Violation::NotReached { .. }
            )
        ),
        "{:?}",
        t.violation
    );
}

/// `swc simulate` says when the target was reached and by when it was promised, and stops.
#[test]
fn simulate_cli_reports_arrival() {
    let dir = common::temp_dir("reach");
    let ctl = dir.join("ra.bin");
    let spec = "tests/cases/ok/reach_avoid_choice.sw";
    let (code, _, err) = common::swc(&["synth", spec, "-o", ctl.to_str().unwrap()]);
    assert_eq!(code, 0, "{err}");
    let (code, out, err) = common::swc(&[
        "simulate",
        spec,
        ctl.to_str().unwrap(),
        "--from=-0.32,0.74",
        "--steps",
        "1000",
    ]);
    assert_eq!(code, 0, "{err}");
    assert!(out.contains("swc simulate: 2 periods"), "{out}");
    assert!(
        out.contains("target reached    at period 2 (guaranteed by period 2)"),
        "{out}"
    );
    let (code, out, _) = common::swc(&[
        "simulate",
        spec,
        ctl.to_str().unwrap(),
        "--from=-0.32,0.74",
        "--steps",
        "1",
    ]);
    assert_eq!(code, 0);
    assert!(
        out.contains("target not yet reached in 1 periods (guaranteed by period 2"),
        "{out}"
    );
    std::fs::remove_dir_all(&dir).ok();
}
