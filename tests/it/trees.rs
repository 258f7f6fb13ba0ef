//! Decision-tree controllers (issues 13 and 35): every tree is exact on its controller, state by
//! state, for every spec in `specs/` and `tests/cases/ok` under both semantics — safety and
//! every objective with a target — checked here by an evaluation independent of `Trees::check`.

use crate::common;

use swc::closed_loop::controller::{Controller, Problem};
use swc::closed_loop::tree::{self, Leaves, Trees};
use swc::syntax::ast::Semantics;

fn controller(text: &str, semantics: Semantics) -> Option<Controller> {
    let text = text.to_string();
    swc::driver::with_stack(move || {
        swc::driver::synthesize(&text, Some(semantics), 8 << 30, &mut |_| {})
            .ok()
            .map(|s| s.controller)
    })
}

/// The spec files the test covers: every `specs/*.sw` and `tests/cases/ok/*.sw` that this
/// build covers ([`common::this_build_covers`]).
fn specs() -> Vec<(String, String)> {
    let root = env!("CARGO_MANIFEST_DIR");
    let mut out = Vec::new();
    for dir in ["specs", "tests/cases/ok"] {
        let mut names: Vec<_> = std::fs::read_dir(format!("{root}/{dir}"))
            .unwrap()
            .map(|e| e.unwrap().path())
            .filter(|p| p.extension().is_some_and(|e| e == "sw"))
            .collect();
        names.sort();
        for p in names {
            let text = std::fs::read_to_string(&p).unwrap();
            if !common::this_build_covers(&text) {
                continue;
            }
            out.push((p.strip_prefix(root).unwrap().display().to_string(), text));
        }
    }
    out
}

/// The decision and winning leaves at state `s`, walked from the root here (not by
/// `Tree::eval`), with the coordinates decoded here (not by `tree::coordinates`).
fn leaf(t: &swc::closed_loop::tree::Tree, c: &[i64]) -> u64 {
    let mut n = 0;
    loop {
        match &t.nodes[n] {
            swc::closed_loop::tree::Node::Leaf(set) => return *set,
            swc::closed_loop::tree::Node::Split {
                axis,
                le,
                low,
                high,
            } => n = if c[*axis] <= *le { *low } else { *high } as usize,
        }
    }
}

fn exact(ctl: &Controller, trees: &Trees) -> Result<(), String> {
    let points = ctl.points();
    for s in 0..ctl.states() {
        let mut c = ctl.indices(s % points);
        if let Some(n) = ctl.dwell_steps {
            let plane = s / points;
            c.push((plane / n as usize) as i64);
            c.push((plane % n as usize) as i64);
        }
        let winning = leaf(&trees.winning, &c) == 0b10;
        if winning != ctl.is_winning(s) {
            return Err(format!("state {s}: winning tree wrong"));
        }
        // A keep tree without dwell is asked with each current mode as one more coordinate;
        // with dwell the state's own mode is the current one.
        let n = ctl.dimension();
        let currents: Vec<Option<usize>> = match (trees.leaves, ctl.dwell_steps) {
            (Leaves::Keep, None) => (0..ctl.modes()).map(Some).collect(),
            (Leaves::Keep, Some(_)) => vec![Some(c[n] as usize)],
            _ => vec![None],
        };
        for current in currents.into_iter().filter(|_| winning) {
            let mut c = c.clone();
            if trees.leaves == Leaves::Keep && ctl.dwell_steps.is_none() {
                c.push(current.unwrap() as i64);
            }
            let set = leaf(&trees.decision, &c);
            if set == 0 {
                return Err(format!("state {s}: empty leaf"));
            }
            for p in 0..ctl.modes() {
                if set >> p & 1 == 1 && !ctl.is_allowed(s, p) {
                    return Err(format!("state {s}: mode {p} not allowed"));
                }
            }
            if trees.leaves == Leaves::One && set.count_ones() != 1 {
                return Err(format!("state {s}: {set:#b} is not one mode"));
            }
            // Keep: the current mode is in the leaf exactly where the table allows it.
            if let Some(k) = current {
                if (set >> k & 1 == 1) != ctl.is_allowed(s, k) {
                    return Err(format!(
                        "state {s}: current mode {k} kept wrongly ({set:#b})"
                    ));
                }
            }
        }
        // With a target, the steps tree gives every winning state the table's steps.
        match (&trees.steps, &ctl.steps) {
            (None, None) => {}
            (Some(t), Some(st)) => {
                if winning && leaf(t, &c) != st[s] as u64 {
                    return Err(format!(
                        "state {s}: {} steps, the steps tree says {}",
                        st[s],
                        leaf(t, &c)
                    ));
                }
            }
            _ => return Err("a steps tree without steps, or steps without a tree".into()),
        }
    }
    Ok(())
}

#[test]
fn every_tree_is_exact_on_its_controller() {
    let mut checked = 0;
    let mut targets = 0;
    for (name, text) in specs() {
        for semantics in [Semantics::Adversarial, Semantics::Choice] {
            let Some(ctl) = controller(&text, semantics) else {
                continue;
            };
            for leaves in [Leaves::One, Leaves::Sets, Leaves::Keep] {
                let t0 = std::time::Instant::now();
                match tree::build(&ctl, leaves) {
                    Ok(trees) => {
                        exact(&ctl, &trees)
                            .unwrap_or_else(|e| panic!("{name} {semantics:?} {leaves:?}: {e}"));
                        eprintln!(
                            "{name} {semantics:?} {leaves:?}: decision {} nodes (depth {}), winning {} nodes, steps {} nodes, {:.3} s",
                            trees.decision.nodes.len(),
                            trees.decision.depth(),
                            trees.winning.nodes.len(),
                            trees.steps.as_ref().map_or(0, |t| t.nodes.len()),
                            t0.elapsed().as_secs_f64()
                        );
                        checked += 1;
                        targets += usize::from(ctl.problem != Problem::Safety);
                        // The controller the trees define has the table's steps exactly, and
                        // at every state a subset of its allowed modes.
                        let back = trees.controller(ctl.clone());
                        assert_eq!(back.steps, ctl.steps, "{name}");
                        assert_eq!(back.winning_states(), ctl.winning_states(), "{name}");
                        for s in 0..ctl.states() {
                            for p in 0..ctl.modes() {
                                assert!(!back.is_allowed(s, p) || ctl.is_allowed(s, p), "{name}");
                            }
                        }
                        // A keep tree without dwell holds the table's allowed sets exactly (a
                        // mode is allowed where the tree keeps it as the current one).
                        if leaves == Leaves::Keep && ctl.dwell_steps.is_none() {
                            assert!(back.allowed == ctl.allowed, "{name}: keep tree");
                        }
                        assert!(back == trees.controller_by_walks(ctl.clone()), "{name}");
                    }
                    Err(e) => panic!("{name}: {e}"),
                }
            }
        }
    }
    // The sdp build: the five `auto` specs (safety only) × 2 semantics × 3 kinds of leaves.
    let (least, least_targets) = if cfg!(feature = "sdp") {
        (24, 0)
    } else {
        (90, 30)
    };
    assert!(checked >= least, "only {checked} trees checked");
    assert!(
        targets >= least_targets,
        "only {targets} trees with a target checked"
    );
}

/// A temporary directory for one test.
fn scratch(name: &str) -> std::path::PathBuf {
    common::temp_dir(&format!("trees-{name}"))
}

#[test]
fn tree_json_reads_back_to_the_same_trees_and_controller() {
    for semantics in [Semantics::Adversarial, Semantics::Choice] {
        for spec in [
            "boost_coarse.sw",
            "dwell.sw",
            "tanks_reach.sw",
            "boost_regulate.sw",
        ] {
            let text = common::spec(spec).replace(
                "precision eta = 1/(100*sqrt(2))",
                "precision eta = 1/(10*sqrt(2))",
            );
            let ctl = controller(&text, semantics).unwrap();
            for leaves in [Leaves::One, Leaves::Sets, Leaves::Keep] {
                let trees = tree::build(&ctl, leaves).unwrap();
                let mut json = Vec::new();
                swc::emit::tree::write_json(&ctl, &trees, &mut json).unwrap();
                let (back, read) = swc::emit::tree::decode(&json, 1 << 30).unwrap();
                assert_eq!(read, trees, "{spec}");
                assert_eq!(back, trees.controller(ctl.clone()), "{spec}");
                // The controller the trees define wins exactly where the table does.
                assert_eq!(back.winning_states(), ctl.winning_states(), "{spec}");
            }
        }
    }
}

#[test]
fn swc_writes_reads_and_verifies_tree_files() {
    let d = scratch("cli");
    let (json, dot, c) = (
        d.join("b.tree.json"),
        d.join("b.tree.dot"),
        d.join("b.tree.c"),
    );
    let (code, out, err) = common::swc(&[
        "synth",
        "specs/boost.sw",
        "-o",
        json.to_str().unwrap(),
        "-o",
        dot.to_str().unwrap(),
        "-o",
        c.to_str().unwrap(),
    ]);
    assert_eq!(code, 0, "{err}");
    assert!(out.contains("b.tree.json"), "{out}");
    assert!(d.join("b.tree.h").exists());
    assert!(
        std::fs::read_to_string(&dot)
            .unwrap()
            .starts_with("digraph tree {")
    );
    let v: serde_json::Value = serde_json::from_slice(&std::fs::read(&json).unwrap()).unwrap();
    let decision = v["decision"]["nodes"].as_u64().unwrap();
    let winning = v["winning"]["nodes"].as_u64().unwrap();
    assert_eq!(v["nodes"].as_u64(), Some(decision + winning));
    // Issue 13's acceptance: at most 7 nodes for boost, determinized.
    assert!(decision <= 7, "{decision} nodes");

    let (code, out, err) = common::swc(&["info", json.to_str().unwrap()]);
    assert_eq!(code, 0, "{err}");
    assert!(
        out.contains(&format!("decision tree    {decision} nodes")),
        "{out}"
    );
    assert!(out.contains("winning states   259 763"), "{out}");

    let (code, out, err) = common::swc(&["verify", "specs/boost.sw", json.to_str().unwrap()]);
    assert_eq!(code, 0, "{out}{err}");
    assert!(out.contains("holds"), "{out}");

    let (code, out, err) = common::swc(&[
        "simulate",
        "specs/boost.sw",
        json.to_str().unwrap(),
        "--from",
        "1.4,5.75",
        "--steps",
        "200",
    ]);
    assert_eq!(code, 0, "{out}{err}");

    // A tree file of another spec is refused by its hash.
    let (code, _, err) = common::swc(&["verify", "specs/dwell.sw", json.to_str().unwrap()]);
    assert_eq!(code, 1);
    assert!(err.contains("another spec"), "{err}");
    std::fs::remove_dir_all(&d).ok();
}

/// Issue 35: trees for every objective. A reach-avoid and a reach-and-stay controller as tree
/// files: written with a steps tree, read back by `info`, verified against the spec (the
/// progress claims with the table's bound), and run by `simulate` to the target within the
/// start's steps.
#[test]
fn trees_hold_controllers_with_a_target() {
    let d = scratch("targets");
    for (spec, from, bound) in [
        ("specs/tanks_reach.sw", "1.7,1.7", "arrival within"),
        ("specs/boost_regulate.sw", "1.31,5.76", "arrival within"),
    ] {
        let json = d.join("t.tree.json");
        let bin = d.join("t.bin");
        let (code, out, err) = common::swc(&[
            "synth",
            spec,
            "-o",
            json.to_str().unwrap(),
            "-o",
            bin.to_str().unwrap(),
        ]);
        assert_eq!(code, 0, "{spec}: {out}{err}");
        let v: serde_json::Value = serde_json::from_slice(&std::fs::read(&json).unwrap()).unwrap();
        let total: u64 = ["decision", "winning", "steps"]
            .iter()
            .map(|t| v[t]["nodes"].as_u64().unwrap())
            .sum();
        assert_eq!(v["nodes"].as_u64(), Some(total), "{spec}");
        let (code, out, err) = common::swc(&["info", json.to_str().unwrap()]);
        assert_eq!(code, 0, "{err}");
        assert!(out.contains("steps tree"), "{out}");
        // The same progress claim, with the same bound, for the table and the trees.
        let claim = |path: &std::path::Path| {
            let (code, out, err) = common::swc(&["verify", spec, path.to_str().unwrap()]);
            assert_eq!(code, 0, "{spec}: {out}{err}");
            out.lines()
                .find(|l| l.contains(bound))
                .unwrap_or_else(|| panic!("{spec}: no progress line in {out}"))
                .to_string()
        };
        assert_eq!(claim(&json), claim(&bin), "{spec}");
        let (code, out, err) = common::swc(&[
            "simulate",
            spec,
            json.to_str().unwrap(),
            "--from",
            from,
            "--steps",
            "400",
        ]);
        assert_eq!(code, 0, "{spec}: {out}{err}");
        assert!(
            out.contains("target reached") || out.contains("target entered"),
            "{spec}: {out}"
        );
        assert!(out.contains("every guarantee held"), "{spec}: {out}");
    }
    std::fs::remove_dir_all(&d).ok();
}

/// Issue 35: a tree of one mode per leaf chatters (on the pendulum 111 switches in 300 periods
/// where the table's lazy closed loop switches about 20 times); a `keep` tree keeps the current
/// mode exactly where the table does, so its closed loop switches as often as the table's.
#[test]
fn keep_trees_switch_where_the_table_does() {
    let d = scratch("keep");
    let (bin, keep, one) = (
        d.join("p.bin"),
        d.join("k.tree.json"),
        d.join("o.tree.json"),
    );
    for (out, leaves) in [(&keep, "keep"), (&one, "one")] {
        let (code, _, err) = common::swc(&[
            "synth",
            "specs/pendulum.sw",
            "-o",
            out.to_str().unwrap(),
            "-o",
            bin.to_str().unwrap(),
            "--tree-leaves",
            leaves,
        ]);
        assert_eq!(code, 0, "{err}");
    }
    let switches = |ctl: &std::path::Path, from: &str| -> u64 {
        let (code, out, err) = common::swc(&[
            "simulate",
            "specs/pendulum.sw",
            ctl.to_str().unwrap(),
            "--from",
            from,
            "--steps",
            "300",
        ]);
        assert_eq!(code, 0, "{out}{err}");
        let line = out.lines().find(|l| l.contains("switches")).unwrap();
        line.split_whitespace().last().unwrap().parse().unwrap()
    };
    let (mut table, mut kept, mut chattered) = (0, 0, 0);
    for from in ["0.3,0.5", "-0.4,1", "0.1,-1.2"] {
        let t = switches(&bin, from);
        assert_eq!(switches(&keep, from), t, "from {from}");
        table += t;
        kept += switches(&keep, from);
        chattered += switches(&one, from);
    }
    assert_eq!(kept, table);
    assert!(
        chattered > 2 * table,
        "one mode per leaf: {chattered} against {table}"
    );
    std::fs::remove_dir_all(&d).ok();
}

/// `verify` catches a steps tree that promises too little: one leaf's steps lowered to 0 makes
/// states "at the goal" outside the target, or steps that no mode decreases.
#[test]
fn verify_catches_a_wrong_steps_tree() {
    let d = scratch("wrong-steps");
    let json = d.join("r.tree.json");
    let (code, _, err) = common::swc(&[
        "synth",
        "specs/tanks_reach.sw",
        "-o",
        json.to_str().unwrap(),
    ]);
    assert_eq!(code, 0, "{err}");
    let text = std::fs::read(&json).unwrap();
    let v: serde_json::Value = serde_json::from_slice(&text).unwrap();
    let leaves: Vec<usize> = v["steps"]["tree"]
        .as_array()
        .unwrap()
        .iter()
        .enumerate()
        .filter(|(_, n)| n["steps"].as_u64().is_some_and(|k| k >= 2))
        .map(|(i, _)| i)
        .collect();
    assert!(!leaves.is_empty());
    for (i, k) in [(leaves[0], 0u64), (leaves[leaves.len() / 2], 1)] {
        let mut w = v.clone();
        w["steps"]["tree"][i]["steps"] = k.into();
        std::fs::write(&json, serde_json::to_vec_pretty(&w).unwrap()).unwrap();
        let (code, out, err) =
            common::swc(&["verify", "specs/tanks_reach.sw", json.to_str().unwrap()]);
        assert_eq!(code, 1, "leaf {i} at {k} steps accepted: {out}{err}");
        assert!(err.contains("steps") || out.contains("steps"), "{out}{err}");
    }
    std::fs::remove_dir_all(&d).ok();
}

/// `verify` checks the controller the trees define, trusting nothing: a winning tree that
/// calls a losing region winning is caught.
#[test]
fn verify_catches_a_wrong_tree() {
    let d = scratch("wrong");
    let json = d.join("c.tree.json");
    let (code, _, err) = common::swc(&[
        "synth",
        "specs/boost_coarse.sw",
        "-o",
        json.to_str().unwrap(),
    ]);
    assert_eq!(code, 0, "{err}");
    let mut v: serde_json::Value = serde_json::from_slice(&std::fs::read(&json).unwrap()).unwrap();
    let nodes = v["winning"]["tree"].as_array_mut().unwrap();
    let mut flipped = 0;
    for n in nodes.iter_mut() {
        if n.get("winning") == Some(&serde_json::Value::Bool(false)) {
            n["winning"] = true.into();
            flipped += 1;
        }
    }
    assert!(flipped > 0);
    std::fs::write(&json, serde_json::to_vec(&v).unwrap()).unwrap();
    let (code, out, err) =
        common::swc(&["verify", "specs/boost_coarse.sw", json.to_str().unwrap()]);
    assert_eq!(code, 1, "{out}{err}");
    std::fs::remove_dir_all(&d).ok();
}

/// Malformed tree files end in a clear error, never a panic or an allocation of what they
/// declare.
#[test]
fn malformed_tree_files_are_refused() {
    let ctl = controller(&common::spec("boost_coarse.sw"), Semantics::Adversarial).unwrap();
    let trees = tree::build(&ctl, Leaves::One).unwrap();
    let mut json = Vec::new();
    swc::emit::tree::write_json(&ctl, &trees, &mut json).unwrap();
    let good: serde_json::Value = serde_json::from_slice(&json).unwrap();
    type Corrupt = Box<dyn Fn(&mut serde_json::Value)>;
    let cases: Vec<(&str, Corrupt)> = vec![
        (
            "after their parent",
            Box::new(|v| v["decision"]["tree"][0]["low"] = 0.into()),
        ),
        (
            "neither a split",
            Box::new(|v| {
                let t = v["decision"]["tree"].as_array_mut().unwrap();
                let leaf = t.iter_mut().find(|n| n.get("modes").is_some()).unwrap();
                leaf["modes"] = serde_json::json!(["no such mode"]);
            }),
        ),
        (
            "tests axis",
            Box::new(|v| v["winning"]["tree"][0]["axis"] = 7.into()),
        ),
        (
            "does not match",
            Box::new(|v| v["decision"]["nodes"] = 1.into()),
        ),
        ("`nodes` says", Box::new(|v| v["nodes"] = 3.into())),
        (
            "budget",
            Box::new(|v| v["shape"] = serde_json::json!([4294967296u64, 4294967296u64])),
        ),
        ("version", Box::new(|v| v["version"] = 3.into())),
        // Version 2 is a controller on cells: it must say where they are.
        ("no `cells` field", Box::new(|v| v["version"] = 2.into())),
        (
            "positive number",
            Box::new(|v| v["spacing"] = (-1.0).into()),
        ),
        (
            "no `steps` tree",
            Box::new(|v| v["problem"] = "reach-avoid".into()),
        ),
        (
            "unknown problem",
            Box::new(|v| v["problem"] = "reach".into()),
        ),
        (
            "has no `steps` tree",
            Box::new(|v| v["steps"] = v["winning"].clone()),
        ),
    ];
    for (want, corrupt) in &cases {
        let mut v = good.clone();
        corrupt(&mut v);
        let bytes = serde_json::to_vec(&v).unwrap();
        match swc::emit::tree::decode(&bytes, 1 << 30) {
            Ok(_) => panic!("accepted a tree file whose {want} is wrong"),
            Err(e) => assert!(e.contains(want), "{want}: {e}"),
        }
    }
    assert!(swc::emit::tree::decode(b"{\"format\": ", 1 << 30).is_err());
    // A file is parsed only where 32 times its length fits the budget (a JSON value can take
    // that much memory per byte of text): the good file is refused one byte under, read at it.
    let need = json.len() as u128 * swc::emit::tree::PARSED_PER_BYTE;
    let e = swc::emit::tree::decode(&json, need - 1).unwrap_err();
    assert!(
        e.contains("would need up to") && e.contains("budget"),
        "{e}"
    );
    assert!(swc::emit::tree::decode(&json, need.max(1 << 20)).is_ok());
    // Through the CLI: exit 1, a message, no panic.
    let d = scratch("malformed");
    let path = d.join("bad.tree.json");
    std::fs::write(&path, b"{ \"format\": \"swc-tree\" }").unwrap();
    let (code, _, err) = common::swc(&["info", path.to_str().unwrap()]);
    assert_eq!(code, 1);
    assert!(err.contains("not a valid swc tree file"), "{err}");
    std::fs::remove_dir_all(&d).ok();
}

/// The tree formats are named by a double extension; other names with `.tree.` keep their
/// format (`x.tree.bin` is a ctrl.bin).
#[test]
fn tree_formats_are_told_by_their_double_extension() {
    use std::path::Path;
    use swc::emit::Format;
    for (name, f) in [
        ("ctrl.tree.json", Format::TreeJson),
        ("CTRL.TREE.DOT", Format::TreeDot),
        ("a/b.tree.c", Format::TreeC),
        ("ctrl.tree.h", Format::TreeC),
        ("ctrl.json", Format::Json),
        ("x.tree.bin", Format::Bin),
        ("x.tree.png", Format::Png),
        ("tree.json", Format::Json),
    ] {
        assert_eq!(Format::of(Path::new(name), None), Ok(f), "{name}");
    }
    assert_eq!(
        Format::of(Path::new("x.json"), Some("tree.json")),
        Ok(Format::TreeJson)
    );
}
