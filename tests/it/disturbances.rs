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
    text: &str,
    semantics: Semantics,
    disturbance: Disturbance,
    runs: usize,
    steps: usize,
    seed: u64,
) -> f64 {
    let s = driver::synthesize(text, Some(semantics), u128::MAX, &mut |_| {}).unwrap();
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
        let zero = perturbed_loops(&boost, semantics, Disturbance::Zero, 10, 300, 1);
        let random = perturbed_loops(&boost, semantics, Disturbance::Random, 10, 300, 1);
        let worst = perturbed_loops(&boost, semantics, Disturbance::Worst, 10, 300, 1);
        eprintln!(
            "boost_drift {semantics:?}: max ‖x − q‖ zero {zero}, random {random}, worst {worst}"
        );
        // The worst case really pushes: farther than no disturbance at all.
        assert!(worst > zero, "worst {worst} vs zero {zero}");
    }
    let dwell = case("tests/cases/ok/dwell_disturbed.sw");
    for d in [Disturbance::Random, Disturbance::Worst] {
        perturbed_loops(&dwell, Semantics::Adversarial, d, 20, 300, 7);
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
