//! The implicit abstraction (issue 11) against the stored tables: identical successor and
//! predecessor lists, point by point and mode by mode, on every affine spec of `specs/` and
//! `tests/cases/ok` and on random affine 2-D and 3-D specs; identical controllers (ctrl.bin
//! bytes) from its bit game, the dwell-time threshold game and the target games (with and
//! without a dwell time), under both semantics; the same bytes for 1 and 2 threads; the
//! choice of `--abstraction`.

use crate::common;

use common::Rng;
use swc::abstraction::{self, Transitions, implicit::Implicit, implicit::Scratch};
use swc::driver::{self, Graph};
use swc::syntax::ast::Semantics;

/// Every successor and predecessor list of the implicit abstraction equals the stored one.
/// Returns the transitions compared.
fn same_graph(text: &str, what: &str) -> usize {
    let c = driver::check(text).unwrap_or_else(|e| panic!("{what}: {e:?}"));
    let imp = Implicit::new(&c).unwrap_or_else(|e| panic!("{what}: {e:?}"));
    let a = abstraction::build(&c);
    let mut s = Scratch::default();
    let (mut row, mut wide) = (Vec::<u32>::new(), Vec::<u64>::new());
    for p in 0..a.modes() {
        let preds = a.posts[p].transpose(a.points());
        for q in 0..a.points() {
            row.clear();
            imp.post(q as u64, p, &mut s, &mut row);
            assert_eq!(
                row,
                a.post(q as u32, p),
                "{what}: successors of {q} under mode {p}"
            );
            // The memory bound of one post's list holds.
            assert!(
                row.len() as u128 <= imp.most_successors,
                "{what}: {} successors, bound {}",
                row.len(),
                imp.most_successors
            );
            row.clear();
            imp.pre(q as u64, p, &mut s, &mut row);
            assert_eq!(
                row,
                preds.row(q),
                "{what}: predecessors of {q} under mode {p}"
            );
            // A game's hint (`pre_where`) drops exactly the points it does not keep.
            if q % 5 == 0 {
                let keep = |x: usize| (x * 7 + p) % 3 != 0;
                let mut kept = Vec::<u32>::new();
                imp.pre_where(q as u64, p, &mut s, keep, &mut kept);
                assert!(
                    kept.iter().copied().eq(preds
                        .row(q)
                        .iter()
                        .copied()
                        .filter(|&x| keep(x as usize))),
                    "{what}: kept predecessors of {q} under mode {p}"
                );
            }
            // The 64-bit numbering (past 2³² points) lists the same points.
            if q % 7 == 0 {
                wide.clear();
                imp.pre(q as u64, p, &mut s, &mut wide);
                assert!(
                    wide.iter().map(|&x| x as u32).eq(row.iter().copied()),
                    "{what}: u64 predecessors of {q}"
                );
                wide.clear();
                imp.post(q as u64, p, &mut s, &mut wide);
                assert!(
                    wide.iter()
                        .map(|&x| x as u32)
                        .eq(a.post(q as u32, p).iter().copied()),
                    "{what}: u64 successors of {q}"
                );
            }
        }
        // Runs of consecutive rows (`each_post`, the dwell game's sweeps) are the same rows.
        let mut buf = Default::default();
        let mut next = 0;
        Transitions::each_post(&imp, p, 0..a.points(), &mut buf, |q, row| {
            assert_eq!(q, next, "{what}: rows in order");
            assert_eq!(
                row,
                a.post(q as u32, p),
                "{what}: row {q} of mode {p} in a run"
            );
            next += 1;
        });
        assert_eq!(next, a.points());
    }
    a.transitions()
}

fn affine(text: &str) -> bool {
    driver::check(text).is_ok_and(|c| c.modes.iter().all(|m| m.affine().is_some()))
}

/// The ctrl.bin bytes of both abstractions, under both semantics, where the implicit game
/// applies; returns whether it did.
fn same_controllers(text: &str, what: &str) -> bool {
    // (The `auto` certificates need the sdp build.)
    let Ok(c) = driver::check(text) else {
        return false;
    };
    if driver::plan(&c, Graph::Implicit, u128::MAX).is_err() {
        return false;
    }
    for sem in [Semantics::Adversarial, Semantics::Choice] {
        let run = |g: Graph| {
            let meter = swc::progress::Meter::default();
            let s = driver::synthesize_with(
                text,
                Some(sem),
                u128::MAX,
                g,
                &|_| 0,
                &mut |_| {},
                &meter,
                None,
            )
            .unwrap_or_else(|e| panic!("{what}: {e:?}"));
            assert_eq!(s.implicit, g == Graph::Implicit, "{what}");
            // The progress meter ends on the game's last phase: with a dwell time the
            // controller's states, all of them; else the lost states, every safe point that
            // did not win.
            let (phase, done, total) = meter.read();
            match (g, c.dwell_steps) {
                (Graph::Implicit, _) if c.reach.is_some() => {
                    // Every winning state was reached (recurrence: in each round).
                    assert_eq!((phase, total), ("target game: states reached", 0), "{what}");
                    let won = s.controller.winning_states() as u64;
                    assert!(done >= won, "{what}: {done} reached, {won} winning");
                }
                (Graph::Implicit, Some(_)) => {
                    assert_eq!((phase, done), ("controller: states", total), "{what}");
                    assert_eq!(total as usize, s.controller.states(), "{what}");
                }
                (Graph::Implicit, None) => {
                    assert_eq!(phase, "worklist: states lost", "{what}");
                    let safe = swc::synthesis::implicit::points_in(
                        &s.controller.shape,
                        &s.controller.lo,
                        &c.safe,
                        &c.avoid,
                    );
                    let safe = (0..s.controller.points()).filter(|&q| safe.get(q)).count();
                    assert_eq!(
                        done as usize,
                        safe - s.controller.winning_states(),
                        "{what}"
                    );
                }
                _ => assert_eq!(phase, "rows", "{what}"),
            }
            swc::emit::bin::encode(&s.controller)
        };
        let (stored, implicit) = (run(Graph::Stored), run(Graph::Implicit));
        assert!(
            stored == implicit,
            "{what} ({sem:?}): the controllers differ"
        );
    }
    true
}

fn spec_files() -> Vec<std::path::PathBuf> {
    let root = env!("CARGO_MANIFEST_DIR");
    let mut files: Vec<_> = std::fs::read_dir(format!("{root}/specs"))
        .unwrap()
        .chain(std::fs::read_dir(format!("{root}/tests/cases/ok")).unwrap())
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|x| x == "sw"))
        .filter(|p| common::this_build_covers(&std::fs::read_to_string(p).unwrap()))
        .collect();
    files.sort();
    files
}

#[test]
fn example_and_accepted_specs_have_identical_controllers() {
    let mut compared = Vec::new();
    for f in spec_files() {
        let text = std::fs::read_to_string(&f).unwrap();
        if same_controllers(&text, &f.display().to_string()) {
            compared.push(f.file_name().unwrap().to_string_lossy().into_owned());
        }
    }
    let expected: &[&str] = if cfg!(feature = "sdp") {
        &[
            "boost_auto.sw",
            "dwell_auto.sw",
            "three_auto.sw",
            "three_dwell_auto.sw",
        ]
    } else {
        &[
            "boost.sw",
            "boost_coarse.sw",
            "heater3.sw",
            "boost_regulate.sw",
            "reach_avoid.sw",
            "reach_avoid_choice.sw",
            "reach_stay.sw",
            // Targets with a dwell time.
            "patrol.sw",
            "recurrence.sw",
        ]
    };
    for name in expected {
        assert!(
            compared.iter().any(|c| c == name),
            "{name} not compared: {compared:?}"
        );
    }
}

#[test]
fn random_affine_specs_have_identical_controllers() {
    let mut rng = Rng(0x5eed_0011);
    let (mut compared, mut targets, mut dwell_targets) = (0, 0, 0);
    for k in 0..16 {
        let text = random_spec(&mut rng, 2 + k % 2);
        if affine(&text) && same_controllers(&text, &format!("random spec {k}:\n{text}")) {
            compared += 1;
        }
        // The same system with each target objective (a box around the origin).
        let n = 2 + k % 2;
        let objective = ["reach", "stay", "recur"][k % 3];
        let target = format!("{objective} {}\n", vec!["[-0.4, 0.4]"; n].join(" x "));
        let text = text.replace("safe ", &format!("{target}safe "));
        if affine(&text)
            && same_controllers(&text, &format!("random spec {k}, {objective}:\n{text}"))
        {
            targets += 1;
        }
        // And with a dwell time of two periods (the target games on the dwell-time product).
        let tau = text
            .lines()
            .find_map(|l| l.strip_prefix("sampling "))
            .expect("a sampling period")
            .trim()
            .to_string();
        let text = format!("{text}dwell 2*{tau}\n");
        if affine(&text)
            && same_controllers(
                &text,
                &format!("random spec {k}, {objective}, dwell:\n{text}"),
            )
        {
            dwell_targets += 1;
        }
    }
    assert!(compared >= 12, "only {compared} random specs were compared");
    assert!(
        targets >= 10,
        "only {targets} random target specs were compared"
    );
    assert!(
        dwell_targets >= 12,
        "only {dwell_targets} random target specs with a dwell time were compared"
    );
}

/// `auto` picks the implicit abstraction in 3-D and the stored tables for a 2-D spec that fits;
/// `implicit` is refused with a diagnostic where it does not apply; the implicit ctrl.bin is the
/// same for 1 and 2 threads.
#[test]
fn the_cli_chooses_and_refuses() {
    let dir = common::temp_dir("implicit");
    let root = env!("CARGO_MANIFEST_DIR");
    let heater = format!("{root}/specs/heater3.sw");
    let out = |n: &str| dir.join(n).display().to_string();
    let (code, stdout, _) = common::swc(&["synth", &heater, "-o", &out("h.bin"), "--json"]);
    assert_eq!(code, 0);
    assert!(stdout.contains("\"abstraction\": \"implicit\""), "{stdout}");
    // A 2-D safety game is implicit too; a small target game keeps the stored tables.
    let (code, stdout, _) = common::swc(&[
        "synth",
        &format!("{root}/specs/boost_coarse.sw"),
        "-o",
        &out("b.bin"),
    ]);
    assert_eq!(code, 0);
    assert!(stdout.contains("implicit abstraction"), "{stdout}");
    let (code, stdout, _) = common::swc(&[
        "synth",
        &format!("{root}/specs/boost_regulate.sw"),
        "-o",
        &out("regulate.bin"),
    ]);
    assert_eq!(code, 0);
    assert!(stdout.contains("for the graph"), "{stdout}");
    // A dwell time of 255 periods or more is not covered (the threshold game's counters are
    // bytes).
    let long = dir.join("patrol_long.sw");
    std::fs::write(
        &long,
        common::spec("patrol.sw").replace("dwell 2\n", "dwell 128\n"),
    )
    .unwrap();
    let (code, _, stderr) = common::swc(&[
        "synth",
        &long.display().to_string(),
        "-o",
        &out("r.bin"),
        "--abstraction",
        "implicit",
    ]);
    assert_eq!(code, 1, "{stderr}");
    assert!(
        stderr.contains("swc::lattice::implicit_inapplicable") && stderr.contains("255 periods"),
        "{stderr}"
    );
    assert!(!dir.join("r.bin").exists());
    // `swc check --abstraction` reports the plan synth would take, and refuses as synth does.
    let boost = format!("{root}/specs/boost.sw");
    for (graph, kind) in [
        ("auto", "implicit"),
        ("stored", "stored"),
        ("implicit", "implicit"),
    ] {
        let (code, stdout, e) = common::swc(&["check", &boost, "--abstraction", graph]);
        assert_eq!(code, 0, "{e}");
        assert!(
            stdout.contains(&format!("; {kind} abstraction)")),
            "{graph}: {stdout}"
        );
    }
    let (code, stdout, _) = common::swc(&["check", &heater, "--json", "--abstraction", "stored"]);
    assert_eq!(code, 0);
    assert!(stdout.contains("\"abstraction\": \"stored\""), "{stdout}");
    let (code, _, stderr) = common::swc(&[
        "check",
        &long.display().to_string(),
        "--abstraction",
        "implicit",
    ]);
    assert_eq!(code, 1);
    assert!(
        stderr.contains("swc::lattice::implicit_inapplicable"),
        "{stderr}"
    );
    let mut files = Vec::new();
    for threads in ["1", "2"] {
        let name = out(&format!("h{threads}.bin"));
        let (code, _, e) = common::swc_env(
            &["synth", &heater, "-o", &name, "--abstraction", "implicit"],
            &[("RAYON_NUM_THREADS", threads)],
        );
        assert_eq!(code, 0, "{e}");
        files.push(std::fs::read(&name).unwrap());
    }
    assert!(
        files[0] == files[1],
        "the implicit ctrl.bin depends on the thread count"
    );
    assert!(files[0] == std::fs::read(out("h.bin")).unwrap());
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn example_and_accepted_specs_have_identical_graphs() {
    let files = spec_files();
    let mut compared = 0;
    for f in &files {
        let text = std::fs::read_to_string(f).unwrap();
        if affine(&text) {
            let n = same_graph(&text, &f.display().to_string());
            assert!(n > 0, "{}: no transitions", f.display());
            compared += 1;
        }
    }
    let least = if cfg!(feature = "sdp") { 4 } else { 12 };
    assert!(compared >= least, "only {compared} affine specs compared");
}

/// A random δ-GAS affine spec in `n` dimensions: A = −a I + K + E with K skew and |E| small
/// against a, so that M = I decreases at a rate ≥ a − ‖E‖ (the check proves it).
fn random_spec(rng: &mut Rng, n: usize) -> String {
    let r = |rng: &mut Rng, lo: f64, hi: f64| lo + rng.next() * (hi - lo);
    let names: Vec<String> = (0..n).map(|i| format!("x{i}")).collect();
    let mut modes = String::new();
    for p in 0..2 {
        let a = r(rng, 0.3, 1.5);
        let mut m = vec![vec![0.0; n]; n];
        for i in 0..n {
            for j in 0..i {
                let k = r(rng, -2.0, 2.0);
                m[i][j] = k + r(rng, -0.1, 0.1) * a;
                m[j][i] = -k + r(rng, -0.1, 0.1) * a;
            }
            m[i][i] = -a + r(rng, -0.1, 0.1) * a;
        }
        let rows: Vec<String> = m
            .iter()
            .map(|row| {
                format!(
                    "[{}]",
                    row.iter()
                        .map(f64::to_string)
                        .collect::<Vec<_>>()
                        .join(", ")
                )
            })
            .collect();
        let b: Vec<String> = (0..n).map(|_| r(rng, -1.0, 1.0).to_string()).collect();
        modes += &format!(
            "mode m{p} {{ A = [{}]; b = [{}] }}\n",
            rows.join(", "),
            b.join(", ")
        );
    }
    let eye: Vec<String> = (0..n)
        .map(|i| {
            format!(
                "[{}]",
                (0..n)
                    .map(|j| if i == j { "1" } else { "0" })
                    .collect::<Vec<_>>()
                    .join(", ")
            )
        })
        .collect();
    let domain = vec!["[-1.5, 1.5]"; n].join(" x ");
    let safe = vec!["[-1.2, 1.2]"; n].join(" x ");
    let tau = r(rng, 0.2, 1.0);
    let eta = if n == 2 {
        r(rng, 0.01, 0.04)
    } else {
        r(rng, 0.06, 0.12)
    };
    format!(
        "system random\nstate {}\n{modes}lyapunov common quadratic {{ M = [{}] }}\n\
         sampling {tau}\nprecision eta = {eta}\ndomain {domain}\nsafe {safe}\n",
        names.join(", "),
        eye.join(", ")
    )
}

#[test]
fn random_affine_specs_have_identical_graphs() {
    let mut rng = Rng(0x1d_2024);
    let mut compared = 0;
    for k in 0..40 {
        let n = if k % 2 == 0 { 2 } else { 3 };
        let text = random_spec(&mut rng, n);
        if !affine(&text) {
            continue;
        }
        same_graph(&text, &format!("random spec {k}:\n{text}"));
        compared += 1;
    }
    assert!(compared >= 30, "only {compared} random specs were accepted");
}

/// Past 2³² − 1 states (issue 11): heater3 at η = 0.0015 has 5.2·10⁹ points; `check` accepts it
/// for the implicit abstraction (64-bit point numbers), a target or the stored tables are
/// refused by name before anything is allocated. (Synthesizing it takes minutes and 7.3 GiB:
/// `bench/scale.py --big`.)
#[test]
fn past_two_to_the_32_states() {
    let wide = common::spec("heater3.sw").replace("eta = 0.025", "eta = 0.0015");
    let c = driver::check(&wide).unwrap_or_else(|e| panic!("{e:?}"));
    assert!(
        c.symbolic_states > u32::MAX as u128,
        "{}",
        c.symbolic_states
    );
    let plan = driver::plan(&c, Graph::Auto, u128::MAX).unwrap();
    assert!(plan.implicit);
    assert!(
        plan.estimate < 8 << 30 && plan.estimate > c.lattice_points,
        "{plan:?}"
    );
    let code = |e: &[swc::diag::Error]| e[0].describe().code.to_string();
    let stored = driver::synthesize_with(
        &wide,
        None,
        u128::MAX,
        Graph::Stored,
        &|_| 0,
        &mut |_| {},
        &Default::default(),
        None,
    );
    assert_eq!(
        code(&stored.err().unwrap_or_else(|| panic!("accepted"))),
        "swc::lattice::too_many_states"
    );
    let target = wide.replace(
        "safe   [20, 22]",
        "reach [20.5, 21.5] x [20.5, 21.5] x [20.5, 21.5]\nsafe   [20, 22]",
    );
    assert_ne!(target, wide);
    assert_eq!(
        code(
            &driver::check(&target)
                .err()
                .unwrap_or_else(|| panic!("accepted"))
        ),
        "swc::lattice::too_many_states"
    );
}

/// `auto` in 2-D: the implicit abstraction for the safety games (the paper's examples, with and
/// without a dwell time); for a target the stored tables where they are small, the implicit
/// abstraction where the stored ones would pass 1 GiB even within the budget, and with a dwell
/// time (the product's counters are the bulk either way) only past the budget.
#[test]
fn auto_leaves_large_stored_tables_for_the_implicit_abstraction() {
    let budget = 64u128 << 30;
    let plan = |text: &str| {
        let c = driver::check(text).unwrap();
        let p = driver::plan(&c, driver::Graph::Auto, budget).unwrap();
        (p.implicit, c.memory_estimate)
    };
    let dwell = common::spec("dwell.sw");
    assert!(plan(&dwell).0);
    assert!(plan(&common::spec("boost.sw")).0);
    let small_target = common::spec("boost.sw").replace(
        "precision eta = ",
        "reach [1.4, 1.5] x [5.74, 5.76]\nprecision eta = ",
    );
    let (implicit, stored) = plan(&small_target);
    assert!(stored < driver::LARGE_STORED, "{stored}");
    assert!(!implicit);
    let fine = dwell.replace(
        "precision eta = 1/(100*sqrt(2))",
        "precision eta = 1/(1000*sqrt(2))",
    );
    let (implicit, stored) = plan(&fine);
    assert!(stored > driver::LARGE_STORED && stored < budget, "{stored}");
    assert!(implicit);
    // A target is covered too; with a dwell time only past the budget (the product's counters
    // are the bulk either way).
    let reach = common::spec("boost.sw")
        .replace(
            "precision eta = ",
            "reach [1.4, 1.5] x [5.74, 5.76]\nprecision eta = ",
        )
        .replace("4000*sqrt(2)", "40000*sqrt(2)");
    let (implicit, stored) = plan(&reach);
    assert!(stored > driver::LARGE_STORED, "{stored}");
    assert!(implicit);
    let patrol = common::spec("patrol.sw").replace("100*sqrt(2)", "1000*sqrt(2)");
    let (implicit, stored) = plan(&patrol);
    assert!(stored > driver::LARGE_STORED && stored < budget, "{stored}");
    assert!(!implicit);
    let c = driver::check(&patrol).unwrap();
    let tight = driver::plan(&c, driver::Graph::Auto, stored - 1).unwrap();
    assert!(tight.implicit && tight.estimate < stored, "{tight:?}");
}

/// A random affine spec of issue 26's property test, in `n` dimensions with `modes` modes: each
/// A = Q diag(−λ) Qᵀ + K with Q a rotation (or the identity: axis-aligned), K skew and λ mixed
/// per mode from slow (λτs ∈ [0.3, 2]), stiff near the review's defect (λτs ∈ [30, 45], where
/// e^{−λτs} is below the old enumeration's 2⁻⁵⁰ cut) and very stiff (λτs up to 10³, where
/// e^{−λτs} underflows); so Φ = e^{Aτs} is near-singular, anisotropic and rotated. The symmetric
/// part of A is −Q diag(λ) Qᵀ, so M = I is a common certificate. Each mode has its own
/// equilibrium x*, in or outside the domain (b = −A x*). The domain's sides differ per axis.
/// Returns the spec without an objective line and the sampling period.
fn random_stiff_spec(rng: &mut Rng, n: usize, modes: usize) -> (String, f64) {
    let r = |rng: &mut Rng, lo: f64, hi: f64| lo + rng.next() * (hi - lo);
    let tau = r(rng, 0.2, 1.0);
    let mut text = format!(
        "system stiff\nstate {}\n",
        (0..n)
            .map(|i| format!("x{i}"))
            .collect::<Vec<_>>()
            .join(", ")
    );
    let matrix = |m: &nalgebra::DMatrix<f64>| {
        let rows: Vec<String> = (0..m.nrows())
            .map(|i| {
                let row: Vec<String> = (0..m.ncols()).map(|j| format!("{:e}", m[(i, j)])).collect();
                format!("[{}]", row.join(", "))
            })
            .collect();
        format!("[{}]", rows.join(", "))
    };
    for p in 0..modes {
        let lambda: Vec<f64> = (0..n)
            .map(|_| {
                let lt = match (rng.next() * 10.0) as u32 {
                    0..=3 => r(rng, 0.3, 2.0),
                    4..=8 => r(rng, 30.0, 45.0),
                    _ => r(rng, 45.0, 1000.0),
                };
                lt / tau
            })
            .collect();
        // A rotation: a product of Givens rotations with random angles, or none.
        let mut q = nalgebra::DMatrix::<f64>::identity(n, n);
        if rng.next() < 0.6 {
            for i in 0..n {
                for j in i + 1..n {
                    let (c, s) = {
                        let t = r(rng, -std::f64::consts::PI, std::f64::consts::PI);
                        (t.cos(), t.sin())
                    };
                    let mut g = nalgebra::DMatrix::<f64>::identity(n, n);
                    g[(i, i)] = c;
                    g[(j, j)] = c;
                    g[(i, j)] = -s;
                    g[(j, i)] = s;
                    q *= g;
                }
            }
        }
        let mut a = &q
            * nalgebra::DMatrix::from_diagonal(&nalgebra::DVector::from_vec(lambda))
            * q.transpose();
        a.neg_mut();
        if rng.next() < 0.5 {
            for i in 0..n {
                for j in 0..i {
                    let k = r(rng, -1.0, 1.0) / tau;
                    a[(i, j)] += k;
                    a[(j, i)] -= k;
                }
            }
        }
        let x_star = nalgebra::DVector::from_fn(n, |_, _| r(rng, -2.5, 2.5));
        let b = -(&a * x_star);
        let b: Vec<String> = b.iter().map(|v| format!("{v:e}")).collect();
        text += &format!(
            "mode m{p} {{ A = {}; b = [{}] }}\n",
            matrix(&a),
            b.join(", ")
        );
    }
    let extent: Vec<f64> = (0..n)
        .map(|_| [1.0, 0.5, 1.5][(rng.next() * 3.0) as usize])
        .collect();
    let boxes = |scale: f64| {
        extent
            .iter()
            .map(|e| format!("[{}, {}]", -e * scale, e * scale))
            .collect::<Vec<_>>()
            .join(" x ")
    };
    let eta = [0.0, 0.0, 0.05, 0.12, 0.2][n] * r(rng, 0.8, 1.2);
    text += &format!(
        "lyapunov common quadratic {{ M = {} }}\nsampling {tau}\nprecision eta = {eta}\n\
         domain {}\nsafe {}\n",
        matrix(&nalgebra::DMatrix::identity(n, n)),
        boxes(1.0),
        boxes(0.9)
    );
    if rng.next() < 0.3 {
        text += &format!("avoid {}\n", boxes(0.15));
    }
    (text, tau)
}

/// Issue 26: the implicit abstraction gives the stored one's controller byte for byte on random
/// stiff, near-singular, anisotropic and rotated affine systems, 2-D to 4-D, 1 to 3 modes, every
/// objective (safety, reach, stay, recur), both semantics (`same_controllers`), with and
/// without a dwell time. Where the implicit abstraction is refused (an underflowed Φ, a costly
/// enumeration), `auto` takes the stored tables, so nothing is compared; the test requires most
/// systems to be compared, and stiff ones among them. `SWC_STIFF_CASES` sets the number of
/// systems (CI: 24; the documented long run in docs/theory.md: 2000) and `SWC_STIFF_SEED` the
/// seed. Against the code before the fix it fails on the first stiff 2-D system (checked).
#[test]
fn random_stiff_specs_have_identical_controllers() {
    let cases: usize = std::env::var("SWC_STIFF_CASES")
        .ok()
        .and_then(|v| v.parse().ok())
        .unwrap_or(24);
    let seed: u64 = std::env::var("SWC_STIFF_SEED")
        .ok()
        .and_then(|v| v.parse().ok())
        .unwrap_or(0x2026_1223);
    let mut rng = Rng(seed);
    let (mut systems, mut compared, mut runs) = (0, 0, 0);
    for k in 0..cases {
        let n = 2 + k % 3;
        let modes = 1 + (k / 3) % 3;
        let (text, tau) = random_stiff_spec(&mut rng, n, modes);
        if !affine(&text) {
            continue;
        }
        systems += 1;
        // Every successor and predecessor list, where the implicit abstraction applies.
        if Implicit::new(&driver::check(&text).unwrap()).is_ok() {
            same_graph(&text, &format!("stiff spec {k}:\n{text}"));
        }
        let centre: Vec<f64> = (0..n).map(|_| rng.next() - 0.5).collect();
        let target = centre
            .iter()
            .map(|c| format!("[{}, {}]", c - 0.3, c + 0.3))
            .collect::<Vec<_>>()
            .join(" x ");
        let mut any = false;
        for objective in ["", "reach", "stay", "recur"] {
            let text = if objective.is_empty() {
                text.clone()
            } else {
                text.replace("safe ", &format!("{objective} {target}\nsafe "))
            };
            for dwell in [false, true] {
                let text = if dwell {
                    format!("{text}dwell {}\n", 2.0 * tau)
                } else {
                    text.clone()
                };
                if same_controllers(&text, &format!("stiff spec {k}:\n{text}")) {
                    runs += 1;
                    any = true;
                }
            }
        }
        compared += any as usize;
    }
    assert!(
        systems * 4 >= cases * 3,
        "only {systems} of {cases} random stiff systems were accepted by check"
    );
    assert!(
        compared * 4 >= systems * 3,
        "only {compared} of {systems} random stiff systems went through the implicit abstraction"
    );
    eprintln!("{compared} of {systems} systems compared, {runs} specs × 2 semantics");
}

/// Issue 26's reproducer: one mode whose x₂ drifts out of the domain, so nothing is winning, and
/// whose x₁ is so stiff (e^{−40}) that the old enumeration dropped every predecessor and called
/// 319 states winning. Both abstractions now find none; so does a mode at e^{−35}, which the
/// old code got right.
#[test]
fn a_stiff_mode_keeps_its_predecessors() {
    for a11 in ["-40", "-35", "-400"] {
        let text = format!(
            "system implicit_singular\nstate x1, x2\nmode 1 {{ A = [[{a11}, 0], [0, -0.5]]; b = [0, 1.5] }}\n\
             lyapunov common quadratic {{ M = [[1, 0], [0, 1]] }}\nsampling 1\nprecision eta = 0.05\n\
             domain [-1, 1] x [-1, 1]\n"
        );
        if a11 != "-400" {
            same_graph(&text, a11);
        }
        for g in [Graph::Stored, Graph::Implicit] {
            let s = driver::synthesize_with(
                &text,
                None,
                u128::MAX,
                g,
                &|_| 0,
                &mut |_| {},
                &Default::default(),
                None,
            );
            match s {
                Ok(s) => assert_eq!(s.controller.winning_states(), 0, "{a11} {g:?}"),
                // e^{−400} underflows: Φ is singular and the implicit abstraction refused.
                Err(e) => assert!(a11 == "-400" && g == Graph::Implicit, "{a11} {g:?}: {e:?}"),
            }
        }
    }
}

/// A nearly singular Φ whose flat direction is the diagonal: the predecessors of a point lie on
/// a long oblique needle, whose bounding box is the whole lattice. The enumeration would be
/// complete but cost a lattice per point, so the implicit abstraction is refused by name, and
/// `auto` takes the stored tables.
#[test]
fn an_oblique_needle_is_left_to_the_stored_tables() {
    // A = −Q diag(40, 0.5) Qᵀ with Q the rotation by 45°.
    let text = "system needle\nstate x1, x2\n\
        mode 1 { A = [[-20.25, -19.75], [-19.75, -20.25]]; b = [0.1, 0.3] }\n\
        lyapunov common quadratic { M = [[1, 0], [0, 1]] }\nsampling 1\nprecision eta = 0.002\n\
        domain [-1, 1] x [-1, 1]\n";
    let c = driver::check(text).unwrap();
    match Implicit::new(&c) {
        Err(swc::abstraction::implicit::Inapplicable::Costly {
            mode: 0,
            candidates,
        }) => {
            assert!(candidates > 1e5, "{candidates}")
        }
        Err(e) => panic!("{e:?}"),
        Ok(_) => panic!("the needle was not refused"),
    }
    assert!(!driver::plan(&c, Graph::Auto, u128::MAX).unwrap().implicit);
    let why = driver::plan(&c, Graph::Implicit, u128::MAX).unwrap_err();
    assert!(why.contains("nearly singular"), "{why}");
}

/// `synth`'s consistency check (issue 26, `synthesis::audit`): it passes every controller the
/// games produce, counts the same allowed (state, mode) pairs as `swc verify` (an independent
/// walk), and catches a controller made wrong in each of three ways.
#[test]
fn the_consistency_check_passes_good_controllers_and_catches_wrong_ones() {
    use swc::synthesis::audit::{self, Sample};
    let reach = std::fs::read_to_string(format!(
        "{}/tests/cases/ok/reach_avoid.sw",
        env!("CARGO_MANIFEST_DIR")
    ))
    .unwrap();
    for (what, text) in [
        ("boost_coarse", common::spec("boost_coarse.sw")),
        ("dwell_coarse", common::dwell_coarse()),
        ("reach_avoid", reach),
    ] {
        let s = driver::synthesize_with(
            &text,
            None,
            u128::MAX,
            Graph::Stored,
            &|_| 0,
            &mut |_| {},
            &Default::default(),
            None,
        )
        .unwrap_or_else(|e| panic!("{what}: {e:?}"));
        let (c, ctl) = (&s.certified, &s.controller);
        let a = abstraction::build(c);
        let audit = |ctl: &swc::closed_loop::controller::Controller| {
            audit::check(
                c,
                ctl,
                Sample::All,
                || (),
                |_, q, p, out| out.extend(a.post(q as u32, p).iter().map(|&t| t as u64)),
            )
        };
        let ok = audit(ctl).unwrap_or_else(|e| panic!("{what}: {e:?}"));
        let verified =
            swc::closed_loop::verify::verify(c, ctl).unwrap_or_else(|e| panic!("{what}: {e:?}"));
        assert_eq!(ok.actions as usize, verified.actions_checked, "{what}");
        assert_eq!(ok.states as usize, ctl.states(), "{what}");
        assert_eq!(s.audit, ok, "{what}: synth audited the whole small lattice");
        // A successor of an allowed action made losing.
        let m = ctl.modes();
        let (q, p) = (0..ctl.points())
            .flat_map(|q| (0..m).map(move |p| (q, p)))
            .find(|&(q, p)| {
                ctl.dwell_steps.is_none()
                    && ctl.steps.as_ref().is_none_or(|st| st[q] > 0)
                    && ctl.is_allowed(q, p)
            })
            .unwrap_or((usize::MAX, 0));
        if q != usize::MAX {
            // (All of them: under `choice` one winning successor is enough.)
            let mut sets = ctl.allowed.to_sets();
            let mut bad = ctl.clone();
            for &t in a.post(q as u32, p) {
                sets[t as usize] = 0;
                if let Some(st) = bad.steps.as_mut() {
                    st[t as usize] = swc::closed_loop::controller::UNREACHABLE;
                }
            }
            bad.allowed = swc::closed_loop::modeset::ModeSets::from_sets(sets, m);
            let e = audit(&bad).expect_err(what);
            assert!(e.what.contains("of its successors is"), "{what}: {e:?}");
        }
        // A mode allowed at a losing state (with a dwell time: in the first plane).
        let losing = (0..ctl.points()).find(|&q| !ctl.is_winning(q)).unwrap();
        let mut bad = ctl.clone();
        bad.allowed.insert(losing, 0);
        assert!(audit(&bad).is_err(), "{what}");
        // Reach-avoid: a winning state off the target claims 0 steps.
        if let Some(st) = ctl.steps.as_ref() {
            let q = (0..ctl.points())
                .find(|&q| st[q] > 0 && st[q] != u32::MAX)
                .unwrap();
            let mut bad = ctl.clone();
            bad.steps.as_mut().unwrap()[q] = 0;
            let e = audit(&bad).expect_err(what);
            assert!(e.what.contains("0 steps"), "{e:?}");
        }
    }
}
