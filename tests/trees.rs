//! Decision-tree controllers (issue 13): every tree is exact on its controller, state by state,
//! for every spec in `specs/` and `tests/cases/ok` under both semantics, checked here by an
//! evaluation independent of `Trees::check`.

mod common;

use swc::controller::{Controller, Problem};
use swc::syntax::ast::Semantics;
use swc::tree::{self, Leaves, Trees};

fn controller(text: &str, semantics: Semantics) -> Option<Controller> {
    let text = text.to_string();
    swc::driver::with_stack(move || {
        swc::driver::synthesize(&text, Some(semantics), 8 << 30, &mut |_| {})
            .ok()
            .map(|s| s.controller)
    })
}

/// The spec files the test covers: every `specs/*.sw` and `tests/cases/ok/*.sw`.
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
            out.push((
                p.strip_prefix(root).unwrap().display().to_string(),
                std::fs::read_to_string(&p).unwrap(),
            ));
        }
    }
    out
}

/// The decision and winning leaves at state `s`, walked from the root here (not by
/// `Tree::eval`), with the coordinates decoded here (not by `tree::coordinates`).
fn leaf(t: &swc::tree::Tree, c: &[i64]) -> u64 {
    let mut n = 0;
    loop {
        match &t.nodes[n] {
            swc::tree::Node::Leaf(set) => return *set,
            swc::tree::Node::Split {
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
        if winning {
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
        }
    }
    Ok(())
}

#[test]
fn every_tree_is_exact_on_its_controller() {
    let mut checked = 0;
    for (name, text) in specs() {
        for semantics in [Semantics::Adversarial, Semantics::Choice] {
            let Some(ctl) = controller(&text, semantics) else {
                continue;
            };
            for leaves in [Leaves::One, Leaves::Sets] {
                let t0 = std::time::Instant::now();
                match tree::build(&ctl, leaves) {
                    Ok(trees) => {
                        exact(&ctl, &trees)
                            .unwrap_or_else(|e| panic!("{name} {semantics:?} {leaves:?}: {e}"));
                        eprintln!(
                            "{name} {semantics:?} {leaves:?}: decision {} nodes (depth {}), winning {} nodes, {:.3} s",
                            trees.decision.nodes.len(),
                            trees.decision.depth(),
                            trees.winning.nodes.len(),
                            t0.elapsed().as_secs_f64()
                        );
                        checked += 1;
                    }
                    Err(tree::TreeError::Target(p)) => assert_ne!(p, Problem::Safety, "{name}"),
                    Err(e) => panic!("{name}: {e}"),
                }
            }
        }
    }
    assert!(checked >= 40, "only {checked} trees checked");
}
