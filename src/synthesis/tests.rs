//! Cross-checks of the games: the worklist solvers against naive fixed points computed by
//! repeated full sweeps from the definitions, and the arenas' predecessor enumeration against
//! their successors.

use super::*;
use crate::{abstraction, driver};

fn certified(text: &str) -> Certified {
    driver::check(text).unwrap()
}

fn spec(name: &str) -> String {
    std::fs::read_to_string(format!("{}/specs/{name}", env!("CARGO_MANIFEST_DIR"))).unwrap()
}

/// The dwell example on a coarse lattice (spacing 0.25): small enough for naive sweeps.
fn small_dwell() -> String {
    spec("dwell.sw").replace(
        "precision eta = 1/(100*sqrt(2))",
        "precision eta = 1/(4*sqrt(2))",
    )
}

/// Small reach-avoid variants of both arenas.
fn small_reach(dwell: bool) -> String {
    let base = if dwell {
        small_dwell()
    } else {
        spec("boost_coarse.sw")
    };
    if dwell {
        base + "reach [2, 4] x [2, 3]\n"
    } else {
        base + "reach [1.45, 1.55] x [5.74, 5.76]\n"
    }
}

/// Successors of a slot straight from the definition (Sec. 4.1 / 4.2), without the arena.
fn direct_successors(c: &Certified, a: &Abstraction, s: usize, action: usize) -> Vec<usize> {
    let points = a.points();
    match c.dwell_steps {
        None => a
            .post(s as u32, action)
            .iter()
            .map(|&t| t as usize)
            .collect(),
        Some(n) => {
            let n = n as usize;
            let (q, pi) = (s % points, s / points);
            let (p, i) = (pi / n, pi % n);
            if i < n - 1 && action != p {
                return vec![];
            }
            let i2 = if action == p { (i + 1).min(n - 1) } else { 0 };
            a.post(q as u32, p)
                .iter()
                .map(|&t| (action * n + i2) * points + t as usize)
                .collect()
        }
    }
}

fn check_arena<A: Arena>(arena: &A, c: &Certified, a: &Abstraction) {
    let mut preds_expected: Vec<Vec<usize>> = vec![Vec::new(); arena.states()];
    let mut slot_seen = 0;
    let mut order = Vec::new();
    arena.for_each_state(|s, slots, forced| {
        assert_eq!(arena.slots(s), slots);
        for sl in slots.clone() {
            assert_eq!(arena.action(sl), forced.unwrap_or(sl - slots.start));
        }
        order.push(s);
    });
    assert_eq!(order, (0..arena.states()).collect::<Vec<_>>());
    // The arena's shortcut for the first losing states equals the definition.
    let safe = safe_points(a, &c.safe, &c.avoid);
    for sem in [Semantics::Adversarial, Semantics::Choice] {
        let counts = arena.initial_counts(&safe, sem);
        let mut expected = Vec::new();
        for s in 0..arena.states() {
            if safe[arena.point(s)] && arena.slots(s).all(|sl| counts[sl] == 0) {
                expected.push(s as u32);
            }
        }
        let mut got = arena.initially_losing(&safe, &counts);
        got.sort_unstable();
        assert_eq!(got, expected);
        // The arena's packing equals the generic one.
        let mut generic = vec![0u8; arena.states() * arena.modes().div_ceil(8)];
        let bytes = arena.modes().div_ceil(8);
        for s in 0..arena.states() {
            for sl in arena.slots(s) {
                if counts[sl] > 0 {
                    let p = arena.action(sl);
                    generic[s * bytes + p / 8] |= 1 << (p % 8);
                }
            }
        }
        assert_eq!(arena.pack(&counts), generic);
    }
    for s in 0..arena.states() {
        let mut actions = Vec::new();
        for sl in arena.slots(s) {
            assert_eq!(arena.owner(sl), s);
            actions.push(arena.action(sl));
            let mut succ = Vec::new();
            arena.successors(sl, |t| succ.push(t));
            assert_eq!(
                succ,
                direct_successors(c, a, s, arena.action(sl)),
                "s={s} slot={sl}"
            );
            for t in succ {
                preds_expected[t].push(sl);
            }
            slot_seen += 1;
        }
        assert!(!actions.is_empty());
    }
    assert_eq!(slot_seen, arena.successor_counts().len());
    for (t, expected) in preds_expected.iter_mut().enumerate() {
        let mut got = Vec::new();
        arena.predecessors(t, |sl, o, slots| {
            assert_eq!(arena.owner(sl), o);
            assert_eq!(arena.slots(o), slots);
            got.push(sl);
        });
        got.sort_unstable();
        expected.sort_unstable();
        assert_eq!(&got, expected, "t={t}");
    }
}

#[test]
fn arenas_enumerate_predecessors_exactly() {
    for text in [spec("boost_coarse.sw"), small_dwell()] {
        let c = certified(&text);
        let a = abstraction::build(&c);
        let preds: Vec<Csr> = a.posts.iter().map(|p| p.transpose(a.points())).collect();
        match c.dwell_steps {
            None => check_arena(&PlainArena::new(&a, &preds), &c, &a),
            Some(n) => check_arena(&DwellArena::new(&a, &preds, n as usize), &c, &a),
        }
    }
}

/// Safety by repeated sweeps: W ← {s ∈ W : some action has its successors in W}.
fn naive_safety<A: Arena>(arena: &A, safe: &[bool], semantics: Semantics) -> Vec<u8> {
    let mut w: Vec<bool> = (0..arena.states()).map(|s| safe[arena.point(s)]).collect();
    let ok = |w: &[bool], sl: usize| {
        let mut succ = Vec::new();
        arena.successors(sl, |t| succ.push(t));
        match semantics {
            Semantics::Adversarial => !succ.is_empty() && succ.iter().all(|&t| w[t]),
            Semantics::Choice => succ.iter().any(|&t| w[t]),
        }
    };
    loop {
        let next: Vec<bool> = (0..arena.states())
            .map(|s| w[s] && arena.slots(s).any(|sl| ok(&w, sl)))
            .collect();
        if next == w {
            break;
        }
        w = next;
    }
    let bytes = arena.modes().div_ceil(8);
    let mut out = vec![0u8; arena.states() * bytes];
    for s in 0..arena.states() {
        for sl in arena.slots(s) {
            if w[s] && ok(&w, sl) {
                let p = arena.action(sl);
                out[s * bytes + p / 8] |= 1 << (p % 8);
            }
        }
    }
    out
}

/// Reach-avoid by the iterates W_k of DESIGN.md, one full sweep per k.
fn naive_reach<A: Arena>(
    arena: &A,
    safe: &[bool],
    target: &[bool],
    semantics: Semantics,
) -> Vec<u32> {
    let mut steps: Vec<u32> = (0..arena.states())
        .map(|s| {
            if target[arena.point(s)] {
                0
            } else {
                UNREACHABLE
            }
        })
        .collect();
    for k in 1.. {
        let prev = steps.clone();
        let mut changed = false;
        for s in 0..arena.states() {
            if prev[s] != UNREACHABLE || !safe[arena.point(s)] {
                continue;
            }
            let wins = arena.slots(s).any(|sl| {
                let mut succ = Vec::new();
                arena.successors(sl, |t| succ.push(t));
                let inside = |t: &usize| prev[*t] != UNREACHABLE;
                match semantics {
                    Semantics::Adversarial => !succ.is_empty() && succ.iter().all(inside),
                    Semantics::Choice => succ.iter().any(inside),
                }
            });
            if wins {
                steps[s] = k;
                changed = true;
            }
        }
        if !changed {
            break;
        }
    }
    steps
}

#[test]
fn safety_worklist_equals_naive_sweeps() {
    for text in [spec("boost_coarse.sw"), small_dwell()] {
        let c = certified(&text);
        let a = abstraction::build(&c);
        let preds: Vec<Csr> = a.posts.iter().map(|p| p.transpose(a.points())).collect();
        let safe = safe_points(&a, &c.safe, &c.avoid);
        for sem in [Semantics::Adversarial, Semantics::Choice] {
            let ctl = solve(&c, &a, sem, 0);
            let naive = match c.dwell_steps {
                None => naive_safety(&PlainArena::new(&a, &preds), &safe, sem),
                Some(n) => naive_safety(&DwellArena::new(&a, &preds, n as usize), &safe, sem),
            };
            assert_eq!(ctl.allowed, naive, "{sem:?}");
            assert!(ctl.winning_states() > 0, "{sem:?}: no winning state");
        }
    }
}

#[test]
fn reach_avoid_worklist_equals_naive_iterates() {
    for dwell in [false, true] {
        let c = certified(&small_reach(dwell));
        let a = abstraction::build(&c);
        let preds: Vec<Csr> = a.posts.iter().map(|p| p.transpose(a.points())).collect();
        let safe = safe_points(&a, &c.safe, &c.avoid);
        let target = target_points(&a, c.reach.as_ref().unwrap(), &c.safe, &c.avoid);
        for sem in [Semantics::Adversarial, Semantics::Choice] {
            let ctl = solve(&c, &a, sem, 0);
            let naive = match c.dwell_steps {
                None => naive_reach(&PlainArena::new(&a, &preds), &safe, &target, sem),
                Some(n) => naive_reach(
                    &DwellArena::new(&a, &preds, n as usize),
                    &safe,
                    &target,
                    sem,
                ),
            };
            let steps = ctl.steps.as_ref().unwrap();
            assert_eq!(steps, &naive, "dwell={dwell} {sem:?}");
            assert!(steps.iter().filter(|&&k| k != UNREACHABLE && k > 0).count() > 0);
            // Every allowed action of a non-target winning state decreases the steps.
            let arena_check = |s: usize, p: usize| -> bool {
                let k = steps[s];
                let sl = match c.dwell_steps {
                    None => s * a.modes() + p,
                    Some(_) => {
                        let arena = DwellArena::new(&a, &preds, c.dwell_steps.unwrap() as usize);
                        arena.slots(s).find(|&sl| arena.action(sl) == p).unwrap()
                    }
                };
                let mut succ = Vec::new();
                match c.dwell_steps {
                    None => PlainArena::new(&a, &preds).successors(sl, |t| succ.push(t)),
                    Some(n) => {
                        DwellArena::new(&a, &preds, n as usize).successors(sl, |t| succ.push(t))
                    }
                }
                match sem {
                    Semantics::Adversarial => {
                        !succ.is_empty() && succ.iter().all(|&t| steps[t] < k)
                    }
                    Semantics::Choice => succ.iter().any(|&t| steps[t] < k),
                }
            };
            for s in 0..ctl.states() {
                if steps[s] != UNREACHABLE && steps[s] > 0 {
                    assert!(ctl.is_winning(s));
                    for p in 0..ctl.modes() {
                        if ctl.is_allowed(s, p) {
                            assert!(arena_check(s, p), "s={s} p={p}");
                        }
                    }
                }
            }
        }
    }
}

#[test]
fn adversarial_wins_no_more_than_choice() {
    for text in [spec("boost_coarse.sw"), small_dwell()] {
        let c = certified(&text);
        let a = abstraction::build(&c);
        let adv = solve(&c, &a, Semantics::Adversarial, 0);
        let cho = solve(&c, &a, Semantics::Choice, 0);
        for (x, y) in adv.allowed.iter().zip(&cho.allowed) {
            assert_eq!(x & !y, 0);
        }
        assert!(adv.winning_states() <= cho.winning_states());
    }
}

#[test]
fn dwell_product_respects_the_dwell_time() {
    // Along any path the controller allows, a mode is kept for at least N periods after every
    // switch, and from the initial states (i = 0) too: the slots at i < N−1 offer only p.
    let c = certified(&small_dwell());
    let a = abstraction::build(&c);
    let ctl = solve(&c, &a, Semantics::Adversarial, 0);
    let n = c.dwell_steps.unwrap() as usize;
    for p in 0..ctl.modes() {
        for i in 0..n - 1 {
            for q in 0..ctl.points() {
                let s = ctl.state_index(q, p, i);
                for p2 in 0..ctl.modes() {
                    if p2 != p {
                        assert!(!ctl.is_allowed(s, p2));
                    }
                }
            }
        }
    }
}

/// The threshold solver against the explicit product game under both semantics; returns the
/// product game's masks (adversarial, choice) for further checks.
fn thresholds_equal_product(c: &Certified) -> Vec<Vec<u8>> {
    let n = c.dwell_steps.expect("a dwell time") as usize;
    let a = abstraction::build(c);
    let preds: Vec<Csr> = a.posts.iter().map(|p| p.transpose(a.points())).collect();
    let safe = safe_points(&a, &c.safe, &c.avoid);
    let arena = DwellArena::new(&a, &preds, n);
    [Semantics::Adversarial, Semantics::Choice]
        .into_iter()
        .map(|sem| {
            let product = arena.pack(&safety(&arena, &safe, sem));
            let thresholds = dwell::safety(&a, &preds, &safe, n, sem);
            assert_eq!(thresholds, product, "N={n} {sem:?}");
            let winning = product.iter().filter(|&&m| m != 0).count();
            assert!(winning > 0, "N={n} {sem:?}: nothing winning");
            product
        })
        .collect()
}

/// The threshold solver equals the explicit product game (generic worklist over the dwell
/// arena) for N = 1, 2, 4 and both semantics.
#[test]
fn threshold_solver_equals_the_product_game() {
    for dwell in ["0.5", "1", "2"] {
        let text = small_dwell().replace("dwell 2\n", &format!("dwell {dwell}\n"));
        let text = if dwell == "2" {
            text
        } else {
            // Shorter dwell times need a common certificate (μ = 1) to pass Thm 4.2.
            text.replace(
                "lyapunov multiple quadratic {\n  M[1] = [[2, 0], [0, 1]]\n  M[2] = [[1, 0], [0, 2]]\n}",
                "lyapunov multiple quadratic {\n  M[1] = [[1, 0], [0, 1]]\n  M[2] = [[1, 0], [0, 1]]\n}",
            ).replace("mode 1 {\n  A = [[-0.25, 1], [-2, -0.25]]", "mode 1 {\n  A = [[-0.25, 1], [-1, -0.25]]")
            .replace("mode 2 {\n  A = [[-0.25, 2], [-1, -0.25]]", "mode 2 {\n  A = [[-0.25, -1], [1, -0.25]]")
        };
        let c = match driver::check(&text) {
            Ok(c) => c,
            Err(e) => panic!("dwell {dwell}: {e:?}"),
        };
        assert!(c.dwell_steps.is_some(), "dwell {dwell}");
        thresholds_equal_product(&c);
    }
}

/// The event-driven threshold solver against the explicit product game on a finer dwell lattice
/// (spacing 0.05, 38 000 points, 309 000 product states), where long chains of threshold
/// increases and switches between the modes occur.
#[test]
fn threshold_solver_equals_the_product_game_on_a_finer_lattice() {
    let text = spec("dwell.sw").replace(
        "precision eta = 1/(100*sqrt(2))",
        "precision eta = 1/(20*sqrt(2))",
    );
    let c = certified(&text);
    assert!(c.lattice_points > 30_000, "{}", c.lattice_points);
    for product in thresholds_equal_product(&c) {
        assert!(product.contains(&0), "everything winning");
        // Both single-mode sets and both modes occur.
        assert!(product.contains(&1) && product.contains(&2) && product.contains(&3));
    }
}

/// Three modes in three dimensions, N = 1, 2, 5: the threshold solver (with its shortcuts for
/// rows at N − 1 and its watched points) against the explicit product game.
#[test]
fn threshold_solver_equals_the_product_game_with_three_modes() {
    let base = std::fs::read_to_string(format!(
        "{}/tests/cases/ok/three_dimensional.sw",
        env!("CARGO_MANIFEST_DIR")
    ))
    .unwrap();
    for dwell in ["0.25", "0.5", "1.25"] {
        let text = base.replace(
            "sampling 0.25\n",
            &format!("sampling 0.25\ndwell {dwell}\n"),
        );
        let c = certified(&text);
        assert_eq!(c.modes.len(), 3);
        for product in thresholds_equal_product(&c) {
            assert!(product.contains(&0), "dwell {dwell}: everything winning");
        }
    }
}
