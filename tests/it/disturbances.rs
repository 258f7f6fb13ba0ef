//! Disturbances and measurement errors (issue 30): what they cost in η and ε, the edge of the
//! largest admissible disturbance `swc check` prints, closed loops under random and worst-case
//! disturbances with measurement noise (every guarantee held), a disturbance beyond the
//! certified one caught, and `verify`'s independent estimate.

use crate::common;

use common::Rng;
use swc::closed_loop::simulate::{Disturbance, Perturbation, Policy, simulate_perturbed};
use swc::driver;
use swc::syntax::ast::Semantics;

fn case(path: &str) -> String {
    std::fs::read_to_string(format!("{}/{path}", env!("CARGO_MANIFEST_DIR"))).unwrap()
}

/// specs/boost_drift.sw with only ε given (η derived).
fn drift_epsilon_only() -> String {
    let text = common::spec("boost_drift.sw");
    let both = "precision eta = 1/(4000*sqrt(2)), epsilon = 0.05";
    assert!(text.contains(both));
    text.replace(both, "precision epsilon = 0.05")
}

fn without_perturbations(text: &str) -> String {
    text.lines()
        .filter(|l| !l.starts_with("disturbance") && !l.starts_with("measurement"))
        .collect::<Vec<_>>()
        .join("\n")
}

#[test]
fn a_disturbance_costs_eta_its_term_and_a_zero_one_costs_nothing() {
    let text = drift_epsilon_only();
    let c = driver::check(&text).unwrap();
    let plain = driver::check(&without_perturbations(&text)).unwrap();
    let r = c.robust.as_ref().expect("terms");
    assert!(plain.robust.is_none());
    // η = f·ε − d/γ − e against f·ε − e: the difference is the term, to rounding.
    let lost = plain.eta - c.eta;
    assert!(r.shifts.0 > 0.0);
    assert!(
        (lost - r.shifts.0).abs() <= 1e-12 * plain.eta,
        "η lost {lost}, term {}",
        r.shifts.0
    );
    assert!(c.lattice_points > plain.lattice_points);
    // The disturbance effect is about τs·sup‖w‖_M for this slow system (κτs ≈ 0.007).
    let m = &c.matrices[0].m;
    let sup = 0.0003 * m[(0, 0)].sqrt();
    let d = r.effect_max;
    assert!(d > 0.99 * 0.5 * sup && d < 1.01 * 0.5 * sup, "d = {d}");
    // A zero box and a zero measurement error: the same η, bit for bit.
    let zero =
        without_perturbations(&text) + "\ndisturbance [0, 0] x [0, 0]\nmeasurement error [0, 0]\n";
    let z = driver::check(&zero).unwrap();
    assert_eq!(z.eta.to_bits(), plain.eta.to_bits());
    assert_eq!(z.epsilon.to_bits(), plain.epsilon.to_bits());
    // And with η given, the ε derived grows instead.
    let eta_only = text.replace(
        "precision epsilon = 0.05",
        "precision eta = 1/(4000*sqrt(2))",
    );
    let ce = driver::check(&eta_only).unwrap();
    let pe = driver::check(&without_perturbations(&eta_only)).unwrap();
    assert!(ce.epsilon > pe.epsilon);
    assert_eq!(ce.eta, pe.eta);
}

/// The box scaled about 0: `disturbance [-a, a] x [0, 0]`.
fn scaled(text: &str, factor: f64) -> String {
    let written = "disturbance [-0.0003, 0.0003] x [0, 0]";
    assert!(text.contains(written));
    let a = 0.0003 * factor;
    text.replace(written, &format!("disturbance [-{a:e}, {a:e}] x [0, 0]"))
}

#[test]
fn the_largest_disturbance_printed_is_the_edge() {
    // Both η and ε given: the factor at this η.
    let text = common::spec("boost_drift.sw");
    let c = driver::check(&text).unwrap();
    let s = c.robust.as_ref().unwrap().largest_scale_at_eta.unwrap();
    assert!(s > 1.0 && s < 2.0, "{s}");
    assert!(driver::check(&scaled(&text, s * 0.999)).is_ok());
    let err = driver::check(&scaled(&text, s * 1.001)).unwrap_err();
    assert!(
        err.iter()
            .any(|e| e.describe().code == "swc::precision::eta_too_large"),
        "{err:?}"
    );
    // ε alone: with η → 0.
    let text = drift_epsilon_only();
    let c = driver::check(&text).unwrap();
    let s = c.robust.as_ref().unwrap().largest_scale.unwrap();
    let near = driver::check(&scaled(&text, s * 0.99)).unwrap();
    assert!(near.eta > 0.0 && near.eta < 0.02 * c.eta, "η {}", near.eta);
    let err = driver::check(&scaled(&text, s * 1.001)).unwrap_err();
    assert_eq!(err[0].describe().code, "swc::disturbance::too_large");
}

/// Random winning starts, `runs` of `steps` periods, under `disturbance` with measurement
/// noise: no violation. Returns the largest ‖x − q‖ seen.
fn perturbed_loops(
    s: &driver::Synthesis,
    disturbance: Disturbance,
    runs: usize,
    steps: usize,
    seed: u64,
) -> f64 {
    let semantics = s.controller.semantics;
    let (c, ctl) = (&s.certified, &s.controller);
    let dom = &c.system.domain;
    let mut rng = Rng(seed);
    let (mut started, mut tries, mut largest) = (0, 0, 0.0f64);
    while started < runs {
        tries += 1;
        assert!(tries < 200 * runs, "too few winning starts");
        let x0: Vec<f64> = (0..dom.lo.len())
            .map(|i| dom.lo[i] + rng.next() * (dom.hi[i] - dom.lo[i]))
            .collect();
        let p = Perturbation {
            disturbance,
            noise: true,
            seed: seed + started as u64,
        };
        let Ok(t) = simulate_perturbed(c, ctl, &x0, None, steps, Policy::Lazy, 4, p) else {
            continue;
        };
        started += 1;
        assert_eq!(
            t.violation, None,
            "{semantics:?} {disturbance:?} from {x0:?}"
        );
        assert_eq!(t.samples.len(), steps + 1);
        largest = t.samples.iter().map(|s| s.distance).fold(largest, f64::max);
    }
    largest
}

#[test]
fn disturbed_closed_loops_keep_every_guarantee() {
    let boost = common::spec("boost_drift.sw");
    for semantics in [Semantics::Adversarial, Semantics::Choice] {
        let s = driver::synthesize(&boost, Some(semantics), u128::MAX, &mut |_| {}).unwrap();
        let zero = perturbed_loops(&s, Disturbance::Zero, 10, 300, 1);
        let random = perturbed_loops(&s, Disturbance::Random, 10, 300, 1);
        let worst = perturbed_loops(&s, Disturbance::Worst, 10, 300, 1);
        eprintln!(
            "boost_drift {semantics:?}: max ‖x − q‖ zero {zero}, random {random}, worst {worst}"
        );
        // The worst case really pushes: farther than no disturbance at all.
        assert!(worst > zero, "worst {worst} vs zero {zero}");
    }
    let dwell = case("tests/cases/ok/dwell_disturbed.sw");
    let s = driver::synthesize(&dwell, None, u128::MAX, &mut |_| {}).unwrap();
    for d in [Disturbance::Random, Disturbance::Worst] {
        perturbed_loops(&s, d, 20, 300, 7);
    }
}

/// The checks can fail: the plant pushed by 100 times the certified disturbance (the controller
/// and the certificate unchanged) breaks a guarantee from some winning start.
#[test]
fn a_disturbance_beyond_the_certified_one_is_caught() {
    let text = case("tests/cases/ok/dwell_disturbed.sw");
    let s = driver::synthesize(&text, None, u128::MAX, &mut |_| {}).unwrap();
    let (mut c, ctl) = (s.certified.clone(), &s.controller);
    for m in &mut c.system.modes {
        let w = m.disturbance.as_mut().unwrap();
        for v in w.lo.iter_mut().chain(w.hi.iter_mut()) {
            *v *= 100.0;
        }
    }
    let dom = c.system.domain.clone();
    let mut rng = Rng(11);
    let (mut started, mut caught) = (0, 0);
    while started < 20 {
        let x0: Vec<f64> = (0..2)
            .map(|i| dom.lo[i] + rng.next() * (dom.hi[i] - dom.lo[i]))
            .collect();
        let p = Perturbation {
            disturbance: Disturbance::Worst,
            noise: false,
            seed: 0,
        };
        let Ok(t) = simulate_perturbed(&c, ctl, &x0, None, 200, Policy::Lazy, 1, p) else {
            continue;
        };
        started += 1;
        caught += usize::from(t.violation.is_some());
    }
    assert!(
        caught > 0,
        "no run under 100× the disturbance broke a guarantee"
    );
}

#[test]
fn verify_estimates_the_disturbance_apart_and_catches_a_low_term() {
    let text = case("tests/cases/ok/dwell_disturbed.sw");
    let s = driver::synthesize(&text, None, u128::MAX, &mut |_| {}).unwrap();
    let (c, ctl) = (&s.certified, &s.controller);
    let v = swc::closed_loop::verify::verify(c, ctl).unwrap();
    let r = c.robust.as_ref().unwrap();
    for (p, est) in v.disturbance_estimates.iter().enumerate() {
        let (est, d) = (est.unwrap(), r.effect[p].unwrap());
        assert!(
            est <= d && est >= 0.999 * d,
            "mode {p}: estimate {est}, certified {d}"
        );
    }
    // A certified term 10 % too low is caught.
    let mut low = c.clone();
    if let Some(r) = low.robust.as_mut() {
        r.effect[1] = r.effect[1].map(|d| 0.9 * d);
    }
    let f = swc::closed_loop::verify::verify(&low, ctl).unwrap_err();
    assert!(f.what.contains("above the"), "{}", f.what);
}

#[test]
fn simulate_and_verify_through_the_cli() {
    let dir = common::temp_dir("disturbances-cli");
    let spec = dir.join("dwell_disturbed.sw");
    std::fs::write(&spec, case("tests/cases/ok/dwell_disturbed.sw")).unwrap();
    let ctrl = dir.join("ctrl.bin");
    let (code, _, err) = common::swc(&[
        "synth",
        spec.to_str().unwrap(),
        "-o",
        ctrl.to_str().unwrap(),
    ]);
    assert_eq!(code, 0, "{err}");
    for d in ["random", "worst", "zero"] {
        let (code, out, err) = common::swc(&[
            "simulate",
            spec.to_str().unwrap(),
            ctrl.to_str().unwrap(),
            "--from",
            "0,3",
            "--steps",
            "200",
            "--disturbance",
            d,
            "--seed",
            "3",
            "--dense",
            "4",
        ]);
        assert_eq!(code, 0, "{d}: {out}{err}");
        assert!(
            out.contains(&format!(
                "perturbed by      disturbance {d}, measurement noise random (seed 3)"
            )),
            "{out}"
        );
        assert!(out.contains("every guarantee held"), "{out}");
    }
    let (code, out, err) = common::swc(&["verify", spec.to_str().unwrap(), ctrl.to_str().unwrap()]);
    assert_eq!(code, 0, "{err}");
    assert!(out.contains("robust condition  recomputed"), "{out}");
}

/// Reach-avoid runs from random winning starts of `text` to the target, 20 dense points a
/// period: (runs, runs with a point outside the boxes as written). No violation in any.
fn wall_runs(
    text: &str,
    runs: usize,
    disturbance: Disturbance,
    seed: u64,
    right_of_wall: bool,
) -> (usize, usize) {
    let s = driver::synthesize(text, None, u128::MAX, &mut |_| {}).unwrap();
    let (c, ctl) = (&s.certified, &s.controller);
    let dom = &c.system.domain;
    let mut rng = Rng(seed);
    let (mut started, mut outside, mut tries) = (0, 0, 0);
    while started < runs {
        tries += 1;
        assert!(tries < 500 * runs, "too few winning starts");
        // Starts right of the wall (the target behind it), or anywhere.
        let x_lo = if right_of_wall { 0.0 } else { dom.lo[0] };
        let x0 = vec![
            x_lo + rng.next() * (dom.hi[0] - x_lo),
            dom.lo[1] + rng.next() * (dom.hi[1] - dom.lo[1]),
        ];
        let p = Perturbation {
            disturbance,
            noise: true,
            seed: seed + started as u64,
        };
        let Ok(t) = simulate_perturbed(c, ctl, &x0, None, 200, Policy::Lazy, 20, p) else {
            continue;
        };
        started += 1;
        assert_eq!(t.violation, None, "from {x0:?}");
        assert!(
            t.reached.is_some(),
            "from {x0:?}: not reached in 200 periods"
        );
        outside += usize::from(t.outside_written > 0);
    }
    (started, outside)
}

#[test]
fn the_plant_meaning_keeps_the_plant_out_of_the_wall_and_the_paper_s_does_not() {
    let plant = case("tests/cases/ok/wall_plant.sw");
    assert!(plant.contains("\nguarantee plant"));
    let (runs, outside) = wall_runs(&plant, 30, Disturbance::Zero, 21, true);
    assert_eq!(
        outside, 0,
        "{outside} of {runs} plant-meaning runs left the boxes as written"
    );
    // The paper's meaning: the same runs keep every promise, and some pass through the wall
    // between samples (warned, not a violation).
    let lattice = plant.replace("\nguarantee plant", "\n");
    let (runs, outside) = wall_runs(&lattice, 30, Disturbance::Zero, 21, true);
    eprintln!("paper's meaning: {outside} of {runs} runs outside the boxes as written");
    assert!(
        outside > 0,
        "no run of the paper's meaning crossed the wall"
    );
}

/// The wall with a disturbance [−a, a]², a = 0, 0.05, 0.1, …, on every mode, under `guarantee plant`: ε and δ
/// grow with s, the margins with them, and the winning set shrinks, monotonically, until no
/// lattice is left (the printed largest disturbance) or the margins close the passage.
#[test]
fn under_the_plant_meaning_the_winning_set_shrinks_with_the_disturbance() {
    let plant = case("tests/cases/ok/wall_plant.sw");
    let mut last = usize::MAX;
    let mut seen = Vec::new();
    for k in 0..8 {
        let a = format!("{:.2}", 0.05 * k as f64);
        let text = format!("{plant}\ndisturbance [-{a}, {a}] x [-{a}, {a}]\n");
        let Ok(s) = driver::synthesize(&text, None, u128::MAX, &mut |_| {}) else {
            seen.push((a.clone(), None));
            break;
        };
        let w = s.controller.winning_states();
        seen.push((a.clone(), Some(w)));
        assert!(w <= last, "{seen:?}");
        last = w;
        if k > 0 && w > 10_000 {
            // And a disturbed closed loop keeps the boxes as written (where enough of the
            // lattice wins for random starts to find it).
            eprintln!("a = {a}: {w} winning states");
            let (_, outside) = wall_runs(&text, 5, Disturbance::Worst, 40 + k, false);
            assert_eq!(outside, 0, "a = {a}");
        }
    }
    eprintln!("winning states against the disturbance: {seen:?}");
    assert!(seen.len() >= 3 && seen[0].1 > seen[2].1, "{seen:?}");
}

/// The full run of issue 30, item 5 (bench/disturbances.md): 1 000 random winning starts ×
/// 1 000 periods under random and worst-case disturbances with measurement noise, on
/// specs/boost_drift.sw and the dwell example, both semantics for the boost. Ignored in CI
/// (about a minute in release): `cargo test --release --test it disturbances::full -- --ignored
/// --nocapture`.
#[test]
#[ignore]
fn full_closed_loop_runs() {
    let boost = common::spec("boost_drift.sw");
    let dwell = case("tests/cases/ok/dwell_disturbed.sw");
    for (name, text, semantics) in [
        ("boost_drift", &boost, Semantics::Adversarial),
        ("boost_drift", &boost, Semantics::Choice),
        ("dwell_disturbed", &dwell, Semantics::Adversarial),
    ] {
        let s = driver::synthesize(text, Some(semantics), u128::MAX, &mut |_| {}).unwrap();
        for d in [Disturbance::Random, Disturbance::Worst] {
            let t0 = std::time::Instant::now();
            let largest = perturbed_loops(&s, d, 1000, 1000, 1000);
            eprintln!(
                "{name} {semantics:?} {d:?}: 1000 × 1000 periods, no guarantee broken, max ‖x − q‖ {largest:.6}, {:.1} s",
                t0.elapsed().as_secs_f64()
            );
        }
    }
}

/// Nonlinear modes disturbed (issue 30, item 3): the pendulum with a torque disturbance and a
/// sensor error, at a coarser ε. R is built from reach tubes that take w as an interval input:
/// it holds the undisturbed spec's R, grows by no more than a small multiple of the drift bound
/// τs·sup‖w‖_M/√λmin (the earlier construction; measured 0.87× and 1.34× of it per axis), and
/// holds every sampled disturbed trajectory of a period from the domain ⊕ ε (RK4 here, w
/// piecewise constant: random, and each constant vertex). Closed loops with the plant integrated
/// piece by piece with f + w (random and worst), every guarantee held; verify's estimate within
/// the certified d_p.
#[test]
fn disturbed_nonlinear_modes_keep_every_guarantee() {
    let text = case("tests/cases/ok/nonlinear_disturbed.sw")
        .replace("precision epsilon = 0.15", "precision epsilon = 0.3");
    let plain = driver::check(&without_perturbations(&text)).unwrap();
    let s = driver::synthesize(&text, None, u128::MAX, &mut |_| {}).unwrap();
    let c = &s.certified;
    let (r, r0) = (c.region.as_ref().unwrap(), plain.region.as_ref().unwrap());
    let sup = 0.02 * c.matrices[0].m[(1, 1)].sqrt();
    let drift = 0.1 * sup / c.matrices[0].spectrum.min.sqrt();
    for i in 0..2 {
        assert!(
            r.region[i].lo() <= r0.region[i].lo() && r0.region[i].hi() <= r.region[i].hi(),
            "axis {i}: R {:?} does not hold the undisturbed R {:?}",
            r.region[i],
            r0.region[i]
        );
        let grown = r.region[i].hi() - r0.region[i].hi();
        assert!(
            grown > 0.0 && grown <= 2.0 * drift,
            "axis {i}: R grew by {grown}, the drift bound is {drift}"
        );
    }
    // Sampled disturbed trajectories from C_ε stay in R.
    let (g, damping, eps) = (9.81, 2.0, c.epsilon);
    let d = &c.system.domain;
    let mut rng = 0x2545_f491_4f6c_dd1du64;
    let mut uniform = |lo: f64, hi: f64| {
        rng ^= rng << 13;
        rng ^= rng >> 7;
        rng ^= rng << 17;
        lo + (hi - lo) * ((rng >> 11) as f64 / (1u64 << 53) as f64)
    };
    let mut checked = 0;
    for u in [-2.0, 0.0, 2.0] {
        for k in 0..=8 {
            for l in 0..=8 {
                let mut x = [
                    d.lo[0] - eps + (d.hi[0] - d.lo[0] + 2.0 * eps) * k as f64 / 8.0,
                    d.lo[1] - eps + (d.hi[1] - d.lo[1] + 2.0 * eps) * l as f64 / 8.0,
                ];
                for kind in 0..3 {
                    let start = x;
                    for _piece in 0..16 {
                        let w = match kind {
                            0 => uniform(-0.02, 0.02),
                            1 => -0.02,
                            _ => 0.02,
                        };
                        let f = |x: [f64; 2]| [x[1], -g * x[0].sin() - damping * x[1] + u + w];
                        let h = 0.1 / 16.0 / 20.0;
                        for _ in 0..20 {
                            let k1 = f(x);
                            let k2 = f([x[0] + h / 2.0 * k1[0], x[1] + h / 2.0 * k1[1]]);
                            let k3 = f([x[0] + h / 2.0 * k2[0], x[1] + h / 2.0 * k2[1]]);
                            let k4 = f([x[0] + h * k3[0], x[1] + h * k3[1]]);
                            for i in 0..2 {
                                x[i] += h / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i]);
                                assert!(
                                    r.region[i].contains(x[i]),
                                    "u = {u}: from {start:?} the plant reached {x:?}, outside R {:?}",
                                    r.region
                                );
                            }
                            checked += 1;
                        }
                    }
                    x = start;
                }
            }
        }
    }
    assert_eq!(checked, 3 * 81 * 3 * 16 * 20);
    let v = swc::closed_loop::verify::verify(c, &s.controller).unwrap();
    let robust = c.robust.as_ref().unwrap();
    for (p, est) in v.disturbance_estimates.iter().enumerate() {
        let (est, d) = (est.unwrap(), robust.effect[p].unwrap());
        assert!(est <= d && est >= 0.999 * d, "mode {p}: {est} vs {d}");
    }
    for d in [Disturbance::Random, Disturbance::Worst] {
        let largest = perturbed_loops(&s, d, 8, 100, 5);
        eprintln!("pendulum with a torque disturbance, {d:?}: max ‖x − q‖ {largest}");
    }
}
