//! Certificates found by semidefinite programming (`lyapunov … auto`, feature `sdp`): the
//! paper's numbers, the search's objective against the paper's certificate, and the printed
//! certificate reproducing the check when pasted back into the spec.
#![cfg(feature = "sdp")]

mod common;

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
    for name in ["boost_auto.sw", "dwell_auto.sw", "three_auto.sw"] {
        let (text, found) = pasted(&spec(name));
        let given = driver::check(&text).unwrap_or_else(|e| panic!("{name}: {e:?}\n{text}"));
        assert_eq!(given.kappa, found.kappa, "{name}");
        assert_eq!(given.mu, found.mu, "{name}");
        assert_eq!(given.eta, found.eta, "{name}");
        assert_eq!(given.lattice_points, found.lattice_points, "{name}");
    }
}
