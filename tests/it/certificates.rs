//! Certificates found by semidefinite programming (`lyapunov … auto`, feature `sdp`): the
//! paper's numbers, the search's objective against the paper's certificate, and the printed
//! certificate reproducing the check when pasted back into the spec.
#![cfg(feature = "sdp")]

use crate::common;

use swc::{driver, report};

use common::spec;

/// The spec with its `auto` certificate replaced by what `--print-certificate` prints.
fn pasted(text: &str) -> (String, swc::certify::Certified) {
    let found = driver::check(text).unwrap();
    let snippet = report::certificate_snippet(&found);
    let start = text.find("lyapunov").unwrap();
    let end = start + text[start..].find("auto").unwrap() + "auto".len();
    let replaced = format!("{}{}{}", &text[..start], snippet.trim_end(), &text[end..]);
    (replaced, found)
}

#[test]
fn boost_certificate_beats_the_papers() {
    let found = driver::check(&spec("boost_auto.sw")).unwrap();
    assert!(found.kappa >= 0.014, "κ = {}", found.kappa);
    let ratio = 1.0 / found.factor;
    assert!(ratio <= 145.0, "ε/η = {ratio}");
    // Against the paper's M at the same ε.
    let paper = spec("boost.sw").replace(
        "precision eta = 1/(4000*sqrt(2))",
        "precision epsilon = 0.026",
    );
    let paper = driver::check(&paper).unwrap();
    assert!(1.0 / paper.factor > ratio);
    assert!(found.lattice_points < paper.lattice_points);
}

#[test]
fn dwell_example_has_no_common_certificate_and_the_papers_multiple_ones() {
    let common = spec("dwell_auto.sw").replace(
        "lyapunov multiple quadratic auto",
        "lyapunov common quadratic auto",
    );
    let errors = driver::check(&common).unwrap_err();
    let d = errors[0].describe();
    assert_eq!(d.code, "swc::certificate::no_common");
    assert!(d.help.unwrap().contains("dwell 1.5"));
    let found = driver::check(&spec("dwell_auto.sw")).unwrap();
    assert!(found.found.as_ref().unwrap().no_common);
    assert!((found.mu - 2f64.sqrt()).abs() < 1e-4, "μ = {}", found.mu);
    assert!((found.kappa - 0.25).abs() < 1e-4, "κ = {}", found.kappa);
    let bound = found.dwell_bound.unwrap();
    assert!(bound <= 2f64.sqrt().ln() / 0.25 + 1e-4, "ln μ/κ = {bound}");
}

#[test]
fn three_modes_common_certificate() {
    let found = driver::check(&spec("three_auto.sw")).unwrap();
    assert_eq!(found.modes.len(), 3);
    assert_eq!(found.matrices.len(), 1);
    // Better than the certificate the system was built from, M = diag(1, 4, 0.25):
    // κ = 0.25, α/γ = 0.25, ε/η = 1/((1 − e^{−0.125})·0.25) ≈ 34.05.
    assert!(1.0 / found.factor < 34.0, "ε/η = {}", 1.0 / found.factor);
}

#[test]
fn printed_certificates_reproduce_the_check() {
    for name in [
        "boost_auto.sw",
        "dwell_auto.sw",
        "three_auto.sw",
        "three_dwell_auto.sw",
    ] {
        let (text, found) = pasted(&spec(name));
        let given = driver::check(&text).unwrap_or_else(|e| panic!("{name}: {e:?}\n{text}"));
        assert_eq!(given.kappa, found.kappa, "{name}");
        assert_eq!(given.mu, found.mu, "{name}");
        assert_eq!(given.eta, found.eta, "{name}");
        assert_eq!(given.lattice_points, found.lattice_points, "{name}");
    }
}

/// With a dwell time, `multiple … auto` maximises the factor of eq. (4.3) — what the lattice
/// costs — not the dwell bound (issue 15): no worse than a hand-written certificate, and the
/// found certificate passes the same checks (Thm 4.2 with the enforced N·τs).
#[test]
fn with_a_dwell_the_search_maximises_the_lattice_factor() {
    use swc::certify::Objective;
    let found = driver::check(&spec("three_dwell_auto.sw")).unwrap();
    let f = found.found.as_ref().unwrap();
    assert_eq!(f.objective, Objective::DwellFactor);
    let hand = spec("three_dwell_auto.sw").replace(
        "lyapunov multiple quadratic auto",
        "lyapunov multiple quadratic { M[1] = [[1.5, 0], [0, 1]]; M[2] = [[1, 0], [0, 1.5]]; \
         M[3] = [[1.125, 0.375], [0.375, 1.125]] }",
    );
    let hand = driver::check(&hand).unwrap();
    let (ours, theirs) = (1.0 / found.factor, 1.0 / hand.factor);
    assert!(
        (theirs - 27.1434).abs() < 1e-3,
        "hand-written ε/η = {theirs}"
    );
    assert!(ours <= theirs, "ε/η = {ours} > {theirs}");
    assert!(found.lattice_points <= hand.lattice_points);
    // The checker's factor agrees with what the search predicted (to its rounding).
    assert!(
        (found.factor - f.value).abs() < 1e-3 * f.value,
        "{} vs {}",
        found.factor,
        f.value
    );
    // The paper's example written with `auto` is no worse than the paper's certificates.
    let dwell = driver::check(&spec("dwell_auto.sw")).unwrap();
    let paper = driver::check(&spec("dwell.sw")).unwrap();
    assert!(1.0 / dwell.factor <= 1.0 / paper.factor * (1.0 + 1e-5));
    // Without a dwell, the objective is the dwell bound, as before: the paper's ln μ/κ ≈ 1.386.
    let a: Vec<nalgebra::DMatrix<f64>> = paper
        .modes
        .iter()
        .map(|m| m.affine().unwrap().0.clone())
        .collect();
    let plain = swc::certify::search::multiple(&a, None).unwrap();
    assert_eq!(plain.objective, Objective::DwellBound);
    assert!(
        (plain.value - 2f64.sqrt().ln() / 0.25).abs() < 1e-3,
        "{}",
        plain.value
    );
    let no_dwell = spec("dwell_auto.sw").replace("dwell 2\n", "");
    assert!(no_dwell != spec("dwell_auto.sw"));
    let errors = driver::check(&no_dwell).unwrap_err();
    assert_eq!(errors[0].describe().code, "swc::time::dwell_required");
}

/// Issue 29, item 3: the SCOTS-grid pendulum with `auto` is accepted with an ε/η no worse than
/// with the hand M of specs/pendulum_scots.sw, on the same lattice, and the search ran on the
/// modes' Jacobian polytopes over R (vertices, one LMI per matrix).
#[test]
fn nonlinear_pendulum_certificate_beats_the_hand_metric() {
    let found = driver::check(&spec("pendulum_scots_auto.sw")).unwrap();
    let hand = driver::check(&spec("pendulum_scots.sw")).unwrap();
    assert_eq!(found.lattice_points, hand.lattice_points);
    assert!(
        1.0 / found.factor <= 1.0 / hand.factor,
        "ε/η {} against {}",
        1.0 / found.factor,
        1.0 / hand.factor
    );
    assert!(found.epsilon <= hand.epsilon);
    let p = found.found.as_ref().unwrap().polytope.as_ref().unwrap();
    assert_eq!(p.modes.len(), 3);
    assert!(
        p.modes
            .iter()
            .all(|m| m.1 == swc::certify::polytope::Kind::Vertices && m.2 > 2)
    );
    assert!(p.kept >= 1 && p.kept <= p.rounds);
    // The search's region holds the domain ⊕ the ε it was built for.
    let domain = [(-1.0, 1.0), (-1.0, 1.0)];
    for (r, d) in p.region.iter().zip(domain) {
        assert!(r.0 <= d.0 - p.epsilon && r.1 >= d.1 + p.epsilon);
    }
}

/// The round that is kept is the best: pasting the certificate back reproduces the check, and
/// no round's ε is beaten by the user's own copy of the same M.
#[test]
fn nonlinear_certificate_pasted_back_checks_the_same() {
    let (text, found) = pasted(&spec("pendulum_scots_auto.sw"));
    let again = driver::check(&text).unwrap();
    assert_eq!(again.epsilon, found.epsilon);
    assert_eq!(again.kappa, found.kappa);
    assert_eq!(again.lattice_points, found.lattice_points);
}

/// `multiple … auto` with a dwell where the common certificate wins: one matrix per mode (the
/// search returned one for all, and the check indexed it per mode: a panic before).
#[test]
fn multiple_search_choosing_the_common_certificate_gives_one_matrix_per_mode() {
    let text = spec("boost_auto.sw").replace(
        "lyapunov common quadratic auto",
        "lyapunov multiple quadratic auto\ndwell 5",
    );
    let found = driver::check(&text).unwrap();
    let f = found.found.as_ref().unwrap();
    assert!(f.common_chosen);
    assert_eq!(found.matrices.len(), 2);
    assert_eq!(found.matrices[0].m, found.matrices[1].m);
    assert_eq!(found.mu, 1.0);
}

/// Nonlinear modes with multiple certificates and a dwell (specs/tanks.sw with `auto`):
/// accepted, one matrix per mode, fewer lattice points than the hand matrices.
#[test]
fn nonlinear_multiple_certificates_with_a_dwell() {
    let hand = spec("tanks.sw");
    let start = hand.find("lyapunov multiple quadratic {").unwrap();
    let end = start + hand[start..].find("\n}").unwrap() + 2;
    let text = format!(
        "{}lyapunov multiple quadratic auto{}",
        &hand[..start],
        &hand[end..]
    );
    let found = driver::check(&text).unwrap();
    let hand = driver::check(&hand).unwrap();
    assert_eq!(found.matrices.len(), 3);
    assert!(found.lattice_points < hand.lattice_points);
    assert_eq!(found.dwell_steps, hand.dwell_steps);
}

/// With the search the SCOTS-grid pendulum is accepted at a sampling period of 0.5 (the hand M
/// of specs/pendulum_scots.sw stops at 0.45; the sampled-trajectory guide expected 0.5
/// only with an exact tube), and its ε stays close to τs 0.3's.
#[test]
fn nonlinear_pendulum_with_the_search_at_half_a_second() {
    let text = spec("pendulum_scots_auto.sw").replace("sampling 0.3", "sampling 0.5");
    let found = driver::check(&text).unwrap();
    assert!(found.epsilon < 0.06, "ε = {}", found.epsilon);
    let hand = spec("pendulum_scots.sw").replace("sampling 0.3", "sampling 0.5");
    assert!(driver::check(&hand).is_err());
}
