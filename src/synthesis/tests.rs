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
            assert_eq!(ctl.allowed.to_sets(), naive, "{sem:?}");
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
        for (x, y) in adv.allowed.packed().iter().zip(cho.allowed.packed()) {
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
    let stored = crate::abstraction::Stored {
        abstraction: &a,
        preds: &preds,
    };
    let is_safe = |q: usize| safe[q];
    [Semantics::Adversarial, Semantics::Choice]
        .into_iter()
        .map(|sem| {
            let product = arena.pack(&safety(&arena, &safe, sem));
            let thresholds = dwell::safety(&stored, &is_safe, n, sem, &Default::default()).0;
            assert_eq!(thresholds.to_sets(), product, "N={n} {sem:?}");
            // Every round split over two threads, in work items of 256 events, with its rows
            // listed or (past 64 of them) scanned from the pending bits: the same masks.
            for listed in [usize::MAX, 64] {
                let split = rayon::ThreadPoolBuilder::new()
                    .num_threads(2)
                    .build()
                    .unwrap()
                    .install(|| {
                        dwell::safety_with(
                            &stored,
                            &is_safe,
                            n,
                            sem,
                            &Default::default(),
                            dwell::Rounds {
                                parallel: 1,
                                listed,
                                // Sets in blocks of 8 or 24 states: planes straddle blocks,
                                // and blocks end inside a packed byte's neighbours.
                                sets_block: if listed == 64 { 24 } else { 8 },
                            },
                        )
                        .0
                    });
                assert_eq!(
                    split.to_sets(),
                    product,
                    "N={n} {sem:?}, rounds in parallel, {listed} listed"
                );
            }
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

/// A random game graph for the solvers: `m` actions per state, each with 0 to 3 successors
/// (0: an action that leaves the domain), no lattice behind it (point s = state s).
struct Explicit {
    m: usize,
    succ: Vec<Vec<usize>>,
    pred: Vec<Vec<usize>>,
}

impl Explicit {
    fn random(seed: u64, states: usize, m: usize) -> Explicit {
        let mut x = seed.wrapping_mul(0x9E37_79B9_7F4A_7C15) | 1;
        let mut next = move |k: usize| {
            x ^= x >> 12;
            x ^= x << 25;
            x ^= x >> 27;
            (x.wrapping_mul(0x2545_F491_4F6C_DD1D) >> 33) as usize % k
        };
        let succ: Vec<Vec<usize>> = (0..states * m)
            .map(|_| {
                let k = [0, 1, 1, 2, 2, 3][next(6)];
                let mut v: Vec<usize> = (0..k).map(|_| next(states)).collect();
                v.sort_unstable();
                v.dedup();
                v
            })
            .collect();
        let mut pred = vec![Vec::new(); states];
        for (sl, ts) in succ.iter().enumerate() {
            for &t in ts {
                pred[t].push(sl);
            }
        }
        Explicit { m, succ, pred }
    }
}

impl Arena for Explicit {
    fn states(&self) -> usize {
        self.succ.len() / self.m
    }
    fn modes(&self) -> usize {
        self.m
    }
    fn point(&self, s: usize) -> usize {
        s
    }
    fn slots(&self, s: usize) -> std::ops::Range<usize> {
        s * self.m..(s + 1) * self.m
    }
    fn owner(&self, slot: usize) -> usize {
        slot / self.m
    }
    fn action(&self, slot: usize) -> usize {
        slot % self.m
    }
    fn successors(&self, slot: usize, mut f: impl FnMut(usize)) {
        self.succ[slot].iter().for_each(|&t| f(t));
    }
    fn predecessors(&self, t: usize, mut f: impl FnMut(usize, usize, std::ops::Range<usize>)) {
        for &sl in &self.pred[t] {
            let o = sl / self.m;
            f(sl, o, self.slots(o));
        }
    }
    fn for_each_state(&self, mut f: impl FnMut(usize, std::ops::Range<usize>, Option<usize>)) {
        for s in 0..self.states() {
            f(s, self.slots(s), None);
        }
    }
    fn successor_counts(&self) -> Vec<u8> {
        // Saturating, as the real arenas' counts.
        self.succ.iter().map(|v| v.len().min(255) as u8).collect()
    }
    fn initial_counts(&self, safe: &[bool], semantics: Semantics) -> Vec<u8> {
        (0..self.succ.len())
            .map(|sl| {
                let v = &self.succ[sl];
                if !safe[sl / self.m] {
                    return 0;
                }
                let inside = v.iter().filter(|&&t| safe[t]).count();
                match semantics {
                    Semantics::Adversarial => (!v.is_empty() && inside == v.len()) as u8,
                    Semantics::Choice => inside.min(255) as u8,
                }
            })
            .collect()
    }
}

/// CPre by definition: some action of `s` has its successors (all and at least one, or one)
/// in `w`.
fn cpre<A: Arena>(arena: &A, s: usize, semantics: Semantics, w: &dyn Fn(usize) -> bool) -> bool {
    arena.slots(s).any(|sl| naive_into(arena, sl, semantics, w))
}

fn naive_into<A: Arena>(
    arena: &A,
    sl: usize,
    semantics: Semantics,
    w: &dyn Fn(usize) -> bool,
) -> bool {
    let mut succ = Vec::new();
    arena.successors(sl, |t| succ.push(t));
    match semantics {
        Semantics::Adversarial => !succ.is_empty() && succ.iter().all(|&t| w(t)),
        Semantics::Choice => succ.iter().any(|&t| w(t)),
    }
}

/// Steps by full sweeps: 0 on `goal`, then k for the safe states that first have an action into
/// the states with steps < k.
fn naive_steps<A: Arena>(
    arena: &A,
    safe: &[bool],
    goal: &dyn Fn(usize) -> bool,
    semantics: Semantics,
) -> Vec<u32> {
    let mut steps: Vec<u32> = (0..arena.states())
        .map(|s| if goal(s) { 0 } else { UNREACHABLE })
        .collect();
    for k in 1.. {
        let prev = steps.clone();
        for s in 0..arena.states() {
            if prev[s] == UNREACHABLE
                && safe[arena.point(s)]
                && cpre(arena, s, semantics, &|t| prev[t] != UNREACHABLE)
            {
                steps[s] = k;
            }
        }
        if steps == prev {
            break;
        }
    }
    steps
}

/// Reach-and-stay from the definitions: I = the greatest fixed point of safety in the target
/// (sweeps), then steps to I by sweeps. Returns (steps, I's masks).
fn naive_reach_stay<A: Arena>(
    arena: &A,
    safe: &[bool],
    target: &[bool],
    semantics: Semantics,
) -> (Vec<u32>, Vec<u8>) {
    let inv = naive_safety(arena, target, semantics);
    let b = arena.modes().div_ceil(8);
    let in_i = |s: usize| inv[s * b..(s + 1) * b].iter().any(|&x| x != 0);
    (naive_steps(arena, safe, &in_i, semantics), inv)
}

/// Recurrence from the formula Z = νZ. safe ∩ μY. (CPre(Y) ∪ (target ∩ CPre(Z))), both fixed
/// points by full sweeps, then the steps of the last inner iteration.
fn naive_recurrence<A: Arena>(
    arena: &A,
    safe: &[bool],
    target: &[bool],
    semantics: Semantics,
) -> Vec<u32> {
    let n = arena.states();
    let mut z: Vec<bool> = (0..n).map(|s| safe[arena.point(s)]).collect();
    loop {
        let mut y = vec![false; n];
        loop {
            let next: Vec<bool> = (0..n)
                .map(|s| {
                    safe[arena.point(s)]
                        && (cpre(arena, s, semantics, &|t| y[t])
                            || (target[arena.point(s)] && cpre(arena, s, semantics, &|t| z[t])))
                })
                .collect();
            if next == y {
                break;
            }
            y = next;
        }
        if y == z {
            break;
        }
        z = y;
    }
    let goal = |s: usize| z[s] && target[arena.point(s)] && cpre(arena, s, semantics, &|t| z[t]);
    naive_steps(arena, safe, &goal, semantics)
}

/// The masks a steps-based controller must have: at the goal what `at_goal` says, elsewhere
/// the actions into states with fewer steps.
fn naive_masks<A: Arena>(
    arena: &A,
    steps: &[u32],
    semantics: Semantics,
    at_goal: &dyn Fn(usize, usize) -> bool,
) -> Vec<u8> {
    let b = arena.modes().div_ceil(8);
    let mut out = vec![0u8; arena.states() * b];
    for s in 0..arena.states() {
        if steps[s] == UNREACHABLE {
            continue;
        }
        for sl in arena.slots(s) {
            let p = arena.action(sl);
            let ok = if steps[s] == 0 {
                at_goal(s, sl)
            } else {
                naive_into(arena, sl, semantics, &|t| steps[t] < steps[s])
            };
            if ok {
                out[s * b + p / 8] |= 1 << (p % 8);
            }
        }
    }
    out
}

/// Both new games on one arena against their naive definitions.
fn check_new_games<A: Arena>(arena: &A, safe: &[bool], target: &[bool], what: &str) -> [usize; 4] {
    let mut won = [0usize; 4];
    let b = arena.modes().div_ceil(8);
    for (j, sem) in [Semantics::Adversarial, Semantics::Choice]
        .into_iter()
        .enumerate()
    {
        // Reach-and-stay.
        let invariant = arena.pack(&safety(arena, target, sem));
        let (masks, steps) = target_game(
            arena,
            safe,
            target,
            Problem::ReachStay,
            Some(&invariant),
            sem,
        );
        let (naive, inv) = naive_reach_stay(arena, safe, target, sem);
        assert_eq!(
            invariant, inv,
            "{what} {sem:?}: the target's invariant part"
        );
        assert_eq!(steps, naive, "{what} {sem:?}: reach-and-stay steps");
        let expect = naive_masks(arena, &naive, sem, &|s, sl| {
            inv[s * b + arena.action(sl) / 8] & (1 << (arena.action(sl) % 8)) != 0
        });
        assert_eq!(masks, expect, "{what} {sem:?}: reach-and-stay masks");
        // Reach-and-stay wins at least the invariant part and at most what reach-avoid wins.
        let (_, reach) = reach_avoid(arena, safe, target, sem);
        for s in 0..arena.states() {
            let in_i = inv[s * b..(s + 1) * b].iter().any(|&x| x != 0);
            assert!(!in_i || steps[s] == 0, "{what}: I ⊆ reach-and-stay");
            assert!(
                steps[s] == UNREACHABLE || reach[s] != UNREACHABLE,
                "{what}: ⊆ reach-avoid"
            );
        }
        won[2 * j] = steps.iter().filter(|&&k| k != UNREACHABLE).count();
        // Recurrence.
        let (masks, steps) = target_game(arena, safe, target, Problem::Recurrence, None, sem);
        let naive = naive_recurrence(arena, safe, target, sem);
        // Started at the safety game's winning set instead of safe: the same fixed point.
        let w = arena.pack(&safety(arena, safe, sem));
        let from_w = target_game(arena, safe, target, Problem::Recurrence, Some(&w), sem);
        assert_eq!(
            from_w,
            (masks.clone(), steps.clone()),
            "{what} {sem:?}: from W"
        );
        assert_eq!(steps, naive, "{what} {sem:?}: recurrence steps");
        let expect = naive_masks(arena, &naive, sem, &|_, sl| {
            naive_into(arena, sl, sem, &|t| naive[t] != UNREACHABLE)
        });
        assert_eq!(masks, expect, "{what} {sem:?}: recurrence masks");
        won[2 * j + 1] = steps.iter().filter(|&&k| k != UNREACHABLE).count();
    }
    won
}

#[test]
fn reach_stay_and_recurrence_equal_naive_fixed_points_on_random_graphs() {
    let mut nonempty = [0usize; 4];
    for seed in 0..300u64 {
        let states = 5 + (seed as usize % 40);
        let m = 1 + (seed as usize % 3);
        let g = Explicit::random(seed, states, m);
        let mut x = seed;
        let mut coin = |k: u64| {
            x = x
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            (x >> 33) % k == 0
        };
        let safe: Vec<bool> = (0..states).map(|_| !coin(6)).collect();
        let target: Vec<bool> = safe.iter().map(|&s| s && coin(3)).collect();
        let won = check_new_games(&g, &safe, &target, &format!("seed {seed}"));
        for (n, w) in nonempty.iter_mut().zip(won) {
            *n += (w > 0) as usize;
        }
    }
    // The random graphs exercise both outcomes of every game.
    assert!(nonempty.iter().all(|&n| n > 30 && n < 300), "{nonempty:?}");
}

/// [`small_reach`] with a target that has a controlled-invariant part (the boost one has none
/// on the coarse lattice).
fn small_target(dwell: bool) -> String {
    small_reach(dwell)
        .replace(
            "reach [1.45, 1.55] x [5.74, 5.76]",
            "reach [1.35, 1.65] x [5.7, 5.8]",
        )
        .replace("reach [2, 4] x [2, 3]", "reach [-5.5, 5.5] x [-4, 4]")
}

#[test]
fn reach_stay_and_recurrence_equal_naive_fixed_points_on_abstractions() {
    for dwell in [false, true] {
        let c = certified(&small_target(dwell));
        let a = abstraction::build(&c);
        let preds: Vec<Csr> = a.posts.iter().map(|p| p.transpose(a.points())).collect();
        let safe = safe_points(&a, &c.safe, &c.avoid);
        let target = target_points(&a, c.reach.as_ref().unwrap(), &c.safe, &c.avoid);
        let won = match c.dwell_steps {
            None => check_new_games(&PlainArena::new(&a, &preds), &safe, &target, "boost"),
            Some(n) => check_new_games(
                &DwellArena::new(&a, &preds, n as usize),
                &safe,
                &target,
                "dwell",
            ),
        };
        assert!(won.iter().all(|&w| w > 0), "dwell={dwell}: {won:?}");
    }
}

/// `solve` picks the specialised safety solvers for the target's invariant part; its
/// controller must equal the generic game's.
#[test]
fn solve_reach_stay_and_recurrence_equal_the_generic_games() {
    for dwell in [false, true] {
        for (keyword, problem) in [("stay", Problem::ReachStay), ("recur", Problem::Recurrence)] {
            let text = small_target(dwell).replace("reach [", &format!("{keyword} ["));
            let c = certified(&text);
            assert_eq!(c.system.problem, problem);
            let a = abstraction::build(&c);
            let preds: Vec<Csr> = a.posts.iter().map(|p| p.transpose(a.points())).collect();
            let safe = safe_points(&a, &c.safe, &c.avoid);
            let target = target_points(&a, c.reach.as_ref().unwrap(), &c.safe, &c.avoid);
            for sem in [Semantics::Adversarial, Semantics::Choice] {
                let ctl = solve(&c, &a, sem, 0);
                assert_eq!(ctl.problem, problem);
                let (masks, steps) = match c.dwell_steps {
                    // The generic solvers, recurrence started at safe.
                    None => {
                        let arena = PlainArena::new(&a, &preds);
                        let inv = arena.pack(&safety(&arena, &target, sem));
                        let inv = (problem == Problem::ReachStay).then_some(&inv[..]);
                        target_game(&arena, &safe, &target, problem, inv, sem)
                    }
                    Some(n) => {
                        let arena = DwellArena::new(&a, &preds, n as usize);
                        let inv = arena.pack(&safety(&arena, &target, sem));
                        let inv = (problem == Problem::ReachStay).then_some(&inv[..]);
                        target_game(&arena, &safe, &target, problem, inv, sem)
                    }
                };
                assert_eq!(
                    ctl.allowed.to_sets(),
                    masks,
                    "{keyword} dwell={dwell} {sem:?}"
                );
                assert_eq!(ctl.steps.as_ref(), Some(&steps));
            }
        }
    }
}

/// A row of 300 successors under `choice`: the safety game's saturated counter kills the action
/// early (s leaves W: sound, smaller), but the attractor finds the visit through it, so the
/// recurrence iteration started at W would grow Z; it must start again from safe and give the
/// same Z as from safe (review of issue 12).
#[test]
fn recurrence_from_a_too_small_safety_set_restarts_from_safe() {
    // State 0: one action to states 1..=299 (safe dead ends, no successor) and 300 (the target,
    // a self-loop). States 301: unused padding so that 300 is not the last.
    let states = 302;
    let mut succ = vec![Vec::new(); states];
    succ[0] = (1..=300).collect();
    succ[300] = vec![300];
    let mut pred = vec![Vec::new(); states];
    for (sl, ts) in succ.iter().enumerate() {
        for &t in ts {
            pred[t].push(sl);
        }
    }
    let g = Explicit { m: 1, succ, pred };
    let safe = vec![true; states];
    let mut target = vec![false; states];
    target[300] = true;
    let sem = Semantics::Choice;
    let w = g.pack(&safety(&g, &safe, sem));
    assert_eq!(
        w[0], 0,
        "the saturated counter makes state 0 lose the safety game"
    );
    let (from_safe, rounds_safe) = recurrence(&g, &safe, &target, None, sem);
    let (from_w, rounds_w) = recurrence(&g, &safe, &target, Some(&w), sem);
    assert_eq!(
        from_safe.steps[0], 1,
        "state 0 visits the target in one step"
    );
    assert_eq!(from_w.steps, from_safe.steps);
    assert!(
        rounds_w > rounds_safe,
        "{rounds_w} rounds from W: it restarted"
    );
    assert_eq!(
        naive_recurrence(&g, &safe, &target, sem),
        from_safe.steps,
        "the definition"
    );
}

/// The threshold solver numbers its rows (point, mode) in 32 bits: a dwell-time spec past 2³²
/// rows is not handed to it (it would wrap row numbers and solve another game). `driver::check`
/// already refuses dwell-time specs past 2³² − 1 symbolic states (more than the rows); this is
/// the solver's own guard, on the certified system before that refusal. The paper's dwell
/// example at η/40 has 1.5·10⁹ points × 2 modes (under 2³²), at η/50 2.4·10⁹ × 2 (over).
#[test]
fn the_threshold_solver_is_not_given_more_than_2_32_rows() {
    let at = |k: u32| {
        let text = spec("dwell.sw").replace(
            "eta = 1/(100*sqrt(2))",
            &format!("eta = 1/({}*sqrt(2))", 100 * k),
        );
        assert!(text.contains(&format!("{}*sqrt(2)", 100 * k)));
        crate::certify::check(driver::lower(&text).unwrap()).unwrap()
    };
    let (under, over) = (at(40), at(50));
    assert!(under.lattice_points * 2 <= 1 << 32);
    assert!(over.lattice_points * 2 > 1 << 32);
    assert!(implicit_game(&under));
    assert!(!implicit_game(&over));
}
