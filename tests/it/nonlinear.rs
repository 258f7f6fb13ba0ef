//! Nonlinear modes end to end (issue 10): a constant Jacobian is the affine path byte for byte;
//! an inactive nonlinearity gives the affine successor sets up to e; every Taylor post of a small
//! spec is within the reported e of an independent fine integration; the closed loop of both
//! nonlinear examples, with the plant integrated independently, keeps every guarantee; and the
//! CLI (verify, simulate, the C output).

use crate::common;

use common::{Rng, spec, swc};
use swc::closed_loop::simulate::{Policy, simulate_plant};
use swc::driver;
use swc::syntax::ast::Semantics;

fn case(name: &str) -> String {
    std::fs::read_to_string(format!(
        "{}/tests/cases/ok/{name}",
        env!("CARGO_MANIFEST_DIR")
    ))
    .unwrap()
}

/// Classical RK4 with `n` steps over `t`, on the expression trees (`Expr::eval`): independent of
/// the Taylor tape and of the adaptive reference.
fn rk4(f: &dyn Fn(&[f64]) -> Vec<f64>, x: &[f64], t: f64, n: usize) -> Vec<f64> {
    let h = t / n as f64;
    let mut y = x.to_vec();
    let d = y.len();
    for _ in 0..n {
        let k1 = f(&y);
        let a: Vec<f64> = (0..d).map(|i| y[i] + h / 2.0 * k1[i]).collect();
        let k2 = f(&a);
        let b: Vec<f64> = (0..d).map(|i| y[i] + h / 2.0 * k2[i]).collect();
        let k3 = f(&b);
        let c: Vec<f64> = (0..d).map(|i| y[i] + h * k3[i]).collect();
        let k4 = f(&c);
        for i in 0..d {
            y[i] += h / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i]);
        }
    }
    y
}

/// specs/pendulum.sw with ε = 0.3 on a smaller domain, without the avoid box: a few thousand
/// lattice points.
fn coarse_pendulum() -> String {
    spec("pendulum.sw")
        .replace("precision epsilon = 0.15", "precision epsilon = 0.3")
        .replace(
            "domain [-0.6, 0.6] x [-1.5, 1.5]",
            "domain [-0.4, 0.4] x [-1, 1]",
        )
        .replace("avoid  [-0.25, 0.25] x [-0.6, 0.6]", "")
}

#[test]
fn a_constant_jacobian_is_the_affine_path_byte_for_byte() {
    let looks = case("nonlinear_constant_jacobian.sw");
    let matrix = r#"
system looks_nonlinear
state x, y
mode 1 { A = [[-1, 0], [0, -1]]; b = [0.5, 0] }
mode 2 { A = [[-1, 0], [0, -1]]; b = [-0.5, 0] }
lyapunov common quadratic { M = [[1, 0], [0, 1]] }
sampling 0.5
precision epsilon = 0.5
domain [-2, 2] x [-2, 2]
"#;
    for semantics in [Semantics::Adversarial, Semantics::Choice] {
        let a = driver::synthesize(&looks, Some(semantics), u128::MAX, &mut |_| {}).unwrap();
        let b = driver::synthesize(matrix, Some(semantics), u128::MAX, &mut |_| {}).unwrap();
        assert!(a.certified.modes.iter().all(|m| m.affine().is_some()));
        for (ma, mb) in a.certified.modes.iter().zip(&b.certified.modes) {
            let (aa, ba, _) = ma.affine().unwrap();
            let (ab, bb, _) = mb.affine().unwrap();
            assert_eq!((aa, ba), (ab, bb));
        }
        let (mut ca, cb) = (a.controller.clone(), b.controller.clone());
        assert_ne!(ca.spec_hash, cb.spec_hash, "the spec texts differ");
        ca.spec_hash = cb.spec_hash;
        assert_eq!(
            swc::emit::bin::encode(&ca),
            swc::emit::bin::encode(&cb),
            "{semantics:?}"
        );
    }
}

#[test]
fn an_inactive_nonlinearity_gives_the_affine_successors_up_to_e() {
    let nl = case("nonlinear_inactive.sw");
    let affine = nl.replace("der x = -max(x, -100) + 0.5", "der x = -x + 0.5");
    let a = driver::check(&nl).unwrap();
    let b = driver::check(&affine).unwrap();
    assert!(a.modes[0].nonlinear().is_some() && b.modes[0].affine().is_some());
    assert_eq!(a.lattice.lo, b.lattice.lo);
    assert_eq!(a.lattice.spacing, b.lattice.spacing);
    let (ga, gb) = (swc::abstraction::build(&a), swc::abstraction::build(&b));
    let h = a.lattice.spacing;
    let slack = a.flow_error + b.flow_error + 1e-9 * h;
    let (mut same, mut differ) = (0, 0);
    for q in 0..ga.points() as u32 {
        let x: Vec<f64> = ga.indices(q).iter().map(|&k| k as f64 * h).collect();
        for p in 0..2 {
            let (sa, sb) = (ga.post(q, p), gb.post(q, p));
            if sa == sb {
                same += 1;
                continue;
            }
            // Only points whose distance to the exact post is within the two e of η may differ.
            differ += 1;
            let exact = b.modes[p].post(&x);
            for &r in sa
                .iter()
                .filter(|r| !sb.contains(r))
                .chain(sb.iter().filter(|r| !sa.contains(r)))
            {
                let y: Vec<f64> = ga.indices(r).iter().map(|&k| k as f64 * h).collect();
                let d = ((y[0] - exact[0]).powi(2) + (y[1] - exact[1]).powi(2)).sqrt();
                assert!(
                    (d - a.eta).abs() <= slack,
                    "q={q} p={p}: {d} vs η = {}",
                    a.eta
                );
            }
        }
    }
    eprintln!("inactive max: {same} equal successor sets, {differ} differing on the boundary");
    assert!(same > 0);
}

#[test]
fn every_post_is_within_e_of_an_independent_integration() {
    // A small pendulum: every lattice point, every mode.
    let text = coarse_pendulum().replace(
        "domain [-0.4, 0.4] x [-1, 1]",
        "domain [-0.1, 0.1] x [-0.2, 0.2]",
    );
    let c = driver::check(&text).unwrap();
    let h = c.lattice.spacing;
    let shape = c.lattice.shape();
    let points: u64 = shape.iter().product();
    assert!(points > 500, "{points}");
    let mut worst: f64 = 0.0;
    for k in 0..points {
        let idx = [
            c.lattice.lo[0] + (k % shape[0]) as i64,
            c.lattice.lo[1] + (k / shape[0]) as i64,
        ];
        let x: Vec<f64> = idx.iter().map(|&i| i as f64 * h).collect();
        for m in &c.modes {
            let nl = m.nonlinear().unwrap();
            let taylor = m.post(&x);
            let fine = rk4(&|y| m.field(y), &x, c.tau_s, 400);
            let d = ((taylor[0] - fine[0]).powi(2) + (taylor[1] - fine[1]).powi(2)).sqrt();
            assert!(d <= nl.post_error, "{x:?}: {d} > e = {}", nl.post_error);
            worst = worst.max(d / nl.post_error);
        }
    }
    eprintln!("posts: {points} points × 3 modes, largest difference / e = {worst:.3e}");
    // The bound is not vacuous: a degree-2, single-step integrator misses it somewhere.
    let m = &c.modes[0];
    let nl = m.nonlinear().unwrap();
    let crude =
        swc::numerics::taylor::TaylorFlow::new(swc::model::tape::compile(&nl.rhs), c.tau_s, 2, 1);
    let x = [0.5, 1.2];
    let d = crude
        .apply(&x)
        .iter()
        .zip(rk4(&|y| m.field(y), &x, c.tau_s, 4000))
        .map(|(a, b)| (a - b).powi(2))
        .sum::<f64>()
        .sqrt();
    assert!(d > nl.post_error, "{d}");
}

/// Random winning starts, `steps` periods, the plant integrated by RK4 (400 steps per period
/// on the expression trees): no guarantee may break at any sample.
fn closed_loop(name: &str, semantics: Semantics, runs: usize, steps: usize, seed: u64) {
    let s = driver::synthesize(&spec(name), Some(semantics), u128::MAX, &mut |_| {}).unwrap();
    let (c, ctl) = (&s.certified, &s.controller);
    let plant = |p: usize, x: &[f64]| rk4(&|y| c.modes[p].field(y), x, c.tau_s, 400);
    let dom = &c.system.domain;
    let mut rng = Rng(seed);
    let (mut started, mut tries, mut switches) = (0, 0, 0);
    while started < runs {
        tries += 1;
        assert!(tries < 200 * runs, "{name}: too few winning initial states");
        let x0: Vec<f64> = (0..dom.lo.len())
            .map(|i| dom.lo[i] + rng.next() * (dom.hi[i] - dom.lo[i]))
            .collect();
        let policy = if started % 2 == 0 {
            Policy::Lazy
        } else {
            Policy::First
        };
        let Ok(t) = simulate_plant(c, ctl, &x0, None, steps, policy, &plant) else {
            continue;
        };
        started += 1;
        assert_eq!(t.violation, None, "{name} {semantics:?} from {x0:?}");
        assert_eq!(t.samples.len(), steps + 1);
        switches += t
            .samples
            .windows(2)
            .filter(|w| w[0].mode != w[1].mode)
            .count();
    }
    eprintln!("{name} {semantics:?}: {started} runs of {steps} periods, {switches} switches");
    assert!(switches > 0, "{name}: no switching at all");
}

#[test]
fn pendulum_closed_loop_keeps_every_guarantee() {
    closed_loop("pendulum.sw", Semantics::Adversarial, 8, 1000, 11);
    closed_loop("pendulum.sw", Semantics::Choice, 8, 1000, 12);
}

#[test]
fn tanks_closed_loop_keeps_every_guarantee() {
    closed_loop("tanks.sw", Semantics::Adversarial, 8, 1000, 13);
    closed_loop("tanks.sw", Semantics::Choice, 8, 1000, 14);
}

#[test]
fn cli_verify_simulate_and_the_c_output() {
    let dir = common::temp_dir("nonlinear");
    let text = coarse_pendulum();
    let sw = dir.join("p.sw");
    std::fs::write(&sw, text).unwrap();
    let (sw, bin, c) = (
        sw.to_str().unwrap().to_string(),
        dir.join("p.bin").to_str().unwrap().to_string(),
        dir.join("p.c"),
    );
    // Every artifact, C included (tests/it/c_code.rs compiles and runs it).
    let (code, out, err) = swc(&["synth", &sw, "-o", &bin, "-o", c.to_str().unwrap()]);
    assert_eq!(code, 0, "{err}");
    let csrc = std::fs::read_to_string(&c).unwrap();
    assert!(csrc.contains("swc_taylor_step") && csrc.contains("SWC_OP_SINCOS"));
    assert!(dir.join("p.h").exists());
    assert!(out.contains("Thm 4.1"), "{out}");
    let (code, out, err) = swc(&["check", &sw, "--json"]);
    assert_eq!(code, 0, "{err}");
    let v: serde_json::Value = serde_json::from_str(&out).unwrap();
    assert_eq!(
        v["mode_kinds"],
        serde_json::json!(["nonlinear", "nonlinear", "nonlinear"])
    );
    assert!(v["flow_error_bound"].as_f64().unwrap() > 0.0);
    let region = &v["region"];
    assert_eq!(region["lo"].as_array().unwrap().len(), 2);
    assert!(region["lo"][0].as_f64().unwrap() < -0.4 - 0.3, "{region}");
    assert_eq!(region["modes"][1]["mode"], "zero");
    assert!(region["modes"][0]["kappa"].as_f64().unwrap() > 0.0);
    for f in ["p.json", "p.csv", "p.scs", "p.png"] {
        let path = dir.join(f);
        let (code, _, err) = swc(&["synth", &sw, "-o", path.to_str().unwrap()]);
        assert_eq!(code, 0, "{f}: {err}");
        assert!(std::fs::metadata(&path).unwrap().len() > 0, "{f}");
    }
    let (code, out, err) = swc(&["info", &bin]);
    assert_eq!(code, 0, "{err}");
    assert!(out.contains("pendulum"), "{out}");
    let (code, out, err) = swc(&["verify", &sw, &bin]);
    assert_eq!(code, 0, "{err}");
    assert!(
        out.contains("nonlinear posts") && out.contains("Dormand"),
        "{out}"
    );
    let (code, out, err) = swc(&["simulate", &sw, &bin, "--from=0.3,0.5", "--steps", "300"]);
    assert_eq!(code, 0, "{out}{err}");
    assert!(out.contains("every guarantee held"), "{out}");
    let _ = std::fs::remove_dir_all(&dir);
}

/// Reach-avoid with nonlinear modes: the pendulum brought into a band around θ = 0.2 (the
/// torque +2 equilibrium) while avoiding a box it would otherwise swing through; both
/// semantics, plant integrated by RK4: every winning start arrives within its bound.
#[test]
fn nonlinear_reach_avoid_arrives_within_the_bound() {
    let text = coarse_pendulum().replace(
        "domain [-0.4, 0.4] x [-1, 1]",
        "domain [-0.4, 0.4] x [-1, 1]\nreach [0.1, 0.3] x [-0.3, 0.3]\navoid [-0.2, -0.1] x [0.3, 0.6]",
    );
    for semantics in [Semantics::Adversarial, Semantics::Choice] {
        let s = driver::synthesize(&text, Some(semantics), u128::MAX, &mut |_| {}).unwrap();
        let (c, ctl) = (&s.certified, &s.controller);
        let plant = |p: usize, x: &[f64]| rk4(&|y| c.modes[p].field(y), x, c.tau_s, 400);
        let mut rng = Rng(41);
        let (mut runs, mut latest) = (0, 0);
        for _ in 0..400 {
            let x0 = [-0.4 + 0.8 * rng.next(), -1.0 + 2.0 * rng.next()];
            let Ok(t) = simulate_plant(c, ctl, &x0, None, 500, Policy::Lazy, &plant) else {
                continue;
            };
            runs += 1;
            assert_eq!(t.violation, None, "{semantics:?} from {x0:?}");
            let k = t
                .reached
                .unwrap_or_else(|| panic!("{semantics:?} from {x0:?}: not reached"));
            assert!(k <= t.bound.unwrap(), "{semantics:?} from {x0:?}");
            latest = latest.max(k);
        }
        eprintln!("pendulum reach {semantics:?}: {runs} runs, latest arrival at period {latest}");
        assert!(runs >= 50 && latest > 0, "{runs} {latest}");
    }
}

/// The region R (issue 29) against independent computations: every sampled trajectory of one
/// period (RK4 on the expression trees) from the domain ⊕ ε — its corners and random starts —
/// stays in the tubes' hull and in R, and the proven κ is at most the rate sampled on a dense
/// grid of R (Jacobians by central differences, the generalized eigenvalue by nalgebra). Prints
/// the tubes' width against the sampled trajectories' per axis (the tightness the closing note
/// of issue 29 quotes: `cargo test --test it region_against -- --nocapture`).
#[test]
fn region_against_sampled_trajectories_and_rates() {
    for name in ["pendulum.sw", "pendulum_scots.sw", "tanks.sw"] {
        let c = driver::check(&spec(name)).unwrap();
        let r = c.region.as_ref().unwrap();
        let tube = r.tube.as_ref().expect("the tubes are proven on this spec");
        let n = c.system.dimension();
        let mut rng = Rng(0x5eed_0029);
        let mut seen = vec![(f64::INFINITY, f64::NEG_INFINITY); n];
        for m in &c.modes {
            let Some(nl) = m.nonlinear() else { continue };
            let f = |x: &[f64]| nl.rhs.iter().map(|e| e.eval(x)).collect::<Vec<_>>();
            for k in 0..300usize {
                let x0: Vec<f64> = (0..n)
                    .map(|i| {
                        let (lo, hi) = (r.inner[i].lo(), r.inner[i].hi());
                        if k < 1 << n {
                            if (k >> i) & 1 == 0 { lo } else { hi }
                        } else {
                            lo + (hi - lo) * rng.next()
                        }
                    })
                    .collect();
                let mut x = x0;
                for _ in 0..50 {
                    x = rk4(&f, &x, c.tau_s / 50.0, 4);
                    for i in 0..n {
                        assert!(
                            tube[i].contains(x[i]) && r.region[i].contains(x[i]),
                            "{name}: {x:?} outside the tubes {tube:?} or R {:?}",
                            r.region
                        );
                        seen[i] = (seen[i].0.min(x[i]), seen[i].1.max(x[i]));
                    }
                }
            }
        }
        for i in 0..n {
            let sampled = seen[i].1 - seen[i].0;
            eprintln!(
                "{name} axis {i}: tubes [{:.4}, {:.4}] width {:.4}, sampled [{:.4}, {:.4}] width {:.4}: ratio {:.3}; R [{:.4}, {:.4}]",
                tube[i].lo(),
                tube[i].hi(),
                tube[i].width(),
                seen[i].0,
                seen[i].1,
                sampled,
                tube[i].width() / sampled,
                r.region[i].lo(),
                r.region[i].hi()
            );
        }
        // κ_p ≤ the rate −λmax(JᵀM + MJ, M)/2 at every point of a dense grid of R.
        let per: usize = if n == 2 { 80 } else { 20 };
        for (p, m) in c.modes.iter().enumerate() {
            let Some(nl) = m.nonlinear() else { continue };
            let mm = &c.matrices[if c.matrices.len() == 1 { 0 } else { p }].m;
            let l = mm.clone().cholesky().unwrap().l();
            let li = l.clone().try_inverse().unwrap();
            let mut lowest = f64::INFINITY;
            for k in 0..per.pow(n as u32) {
                let z: Vec<f64> = (0..n)
                    .map(|i| {
                        let j = (k / per.pow(i as u32)) % per;
                        r.region[i].lo() + r.region[i].width() * j as f64 / (per - 1) as f64
                    })
                    .collect();
                let jac = nalgebra::DMatrix::from_fn(n, n, |i, j| {
                    let d = 1e-6 * (1.0 + z[j].abs());
                    let (mut a, mut b) = (z.clone(), z.clone());
                    a[j] += d;
                    b[j] -= d;
                    (nl.rhs[i].eval(&a) - nl.rhs[i].eval(&b)) / (2.0 * d)
                });
                let s = jac.transpose() * mm + mm * &jac;
                let w = &li * s * li.transpose();
                let top = w.symmetric_eigen().eigenvalues.max();
                lowest = lowest.min(-top / 2.0);
            }
            assert!(
                nl.proof.kappa <= lowest + 1e-6,
                "{name}, mode {p}: proven κ {} above the sampled rate {lowest}",
                nl.proof.kappa
            );
            eprintln!(
                "{name} mode {p}: κ {} ≤ sampled minimum {lowest}",
                nl.proof.kappa
            );
        }
    }
}

/// `precision epsilon auto` (issue 29, item 6) against brute force: the whole check at 48
/// log-spaced ε from the domain's width down (none of them the search's grid), each written into
/// the spec as `precision epsilon = …`. The search's lattice is within 2 % of the fewest points
/// any of them gives, no ε it reports as accepted beats the one it kept, and the kept ε written
/// back into the spec gives the same η and lattice.
#[test]
fn epsilon_search_against_brute_force() {
    let text = case("nonlinear_epsilon_auto.sw");
    let found = driver::check(&text).unwrap();
    let search = found.epsilon_search.as_ref().unwrap();
    assert_eq!(found.epsilon, search.kept);
    assert!(!search.at_largest);
    for t in &search.tried {
        if let Ok((_, points)) = t.outcome {
            assert!(
                points >= found.lattice_points,
                "ε {} gives {points}",
                t.epsilon
            );
        }
    }
    let at = |e: f64| {
        driver::check(&text.replace(
            "precision epsilon auto",
            &format!("precision epsilon = {e:e}"),
        ))
        .ok()
    };
    let again = at(search.kept).unwrap();
    assert_eq!(
        (again.eta, again.lattice_points),
        (found.eta, found.lattice_points)
    );
    let width = 3.0f64;
    let fewest = (0..48)
        .filter_map(|k| at(width * 2f64.powf(-(k as f64 + 0.37) / 4.0)))
        .map(|c| c.lattice_points)
        .min()
        .unwrap();
    assert!(
        found.lattice_points as f64 <= 1.02 * fewest as f64,
        "searched {} against {fewest}",
        found.lattice_points
    );
}

/// δ between samples from the reach tubes (issue 30, item 6): on the pendulum, the tanks and the
/// disturbed pendulum, the proven excursion bound over the domain ⊕ ε is above the largest
/// excursion of sampled trajectories (a 41 × 41 grid of starts, every mode, RK4 on 200 steps a
/// period, w piecewise constant at the box's corners and random where the spec has one) and
/// within a few percent of it (measured: 0.6 % on the pendulum; the speed bound sup_R ‖f‖·τs
/// it replaced was 23 % above).
#[test]
fn the_excursion_bound_is_tight_against_sampled_trajectories() {
    let disturbed = case("nonlinear_disturbed.sw")
        .replace("precision epsilon = 0.15", "precision epsilon = 0.3");
    for (name, text, slack) in [
        ("pendulum", spec("pendulum.sw"), 1.02),
        ("tanks_reach", spec("tanks_reach.sw"), 1.05),
        ("pendulum disturbed", disturbed, 1.05),
    ] {
        let c = driver::check(&text).unwrap();
        let (d, eps) = (&c.system.domain, c.epsilon);
        let lo: Vec<f64> = d.lo.iter().map(|x| x - eps).collect();
        let hi: Vec<f64> = d.hi.iter().map(|x| x + eps).collect();
        let delta = swc::closed_loop::excursion::per_period(&c, &lo, &hi);
        let mut rng = Rng(7);
        let mut seen: f64 = 0.0;
        for (p, mode) in c.modes.iter().enumerate() {
            let nl = mode.nonlinear().unwrap();
            let w = c.system.modes[p]
                .disturbance
                .as_ref()
                .map(|w| (w.lo.clone(), w.hi.clone()));
            for k in 0..=40 {
                for l in 0..=40 {
                    let x0 = [
                        lo[0] + (hi[0] - lo[0]) * k as f64 / 40.0,
                        lo[1] + (hi[1] - lo[1]) * l as f64 / 40.0,
                    ];
                    // Without a disturbance one run; with one, each corner and a random w.
                    let kinds = if w.is_some() { 5 } else { 1 };
                    for kind in 0..kinds {
                        let mut x = x0.to_vec();
                        for _piece in 0..20 {
                            let wv: Vec<f64> = match &w {
                                None => vec![0.0, 0.0],
                                Some((wl, wh)) => (0..2)
                                    .map(|i| match kind {
                                        0 => wl[i] + (wh[i] - wl[i]) * rng.next(),
                                        _ if (kind - 1) >> i & 1 == 1 => wh[i],
                                        _ => wl[i],
                                    })
                                    .collect(),
                            };
                            let f = |y: &[f64]| -> Vec<f64> {
                                nl.rhs
                                    .iter()
                                    .zip(&wv)
                                    .map(|(e, wi)| e.eval(y) + wi)
                                    .collect()
                            };
                            for _ in 0..10 {
                                x = rk4(&f, &x, c.tau_s / 200.0, 1);
                                let moved =
                                    ((x[0] - x0[0]).powi(2) + (x[1] - x0[1]).powi(2)).sqrt();
                                seen = seen.max(moved);
                            }
                        }
                    }
                }
            }
        }
        eprintln!("{name}: δ = {delta}, largest sampled excursion {seen}");
        assert!(seen <= delta, "{name}: sampled {seen} > δ = {delta}");
        assert!(
            delta <= slack * seen,
            "{name}: δ = {delta} against sampled {seen}"
        );
    }
}
