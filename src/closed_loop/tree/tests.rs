//! Painting against walking, and the steps tree's limit.

use super::*;

/// A random well-formed tree over `axes` axes with coordinates in `lo..=hi`, its nodes in
/// pre-order (children after their parent, one parent each).
fn random_tree(
    x: &mut u64,
    depth: usize,
    lo: &[i64],
    hi: &[i64],
    leaf: &dyn Fn(u64) -> u64,
    out: &mut Vec<Node>,
) {
    let mut next = || {
        *x ^= *x << 13;
        *x ^= *x >> 7;
        *x ^= *x << 17;
        *x
    };
    let at = out.len();
    if depth == 0 || next() % 4 == 0 {
        out.push(Node::Leaf(leaf(next())));
        return;
    }
    let axis = (next() % lo.len() as u64) as usize;
    // Sometimes outside the range: an empty side.
    let span = (hi[axis] - lo[axis] + 3) as u64;
    let le = lo[axis] - 2 + (next() % span) as i64;
    out.push(Node::Split {
        axis,
        le,
        low: 0,
        high: 0,
    });
    let low = out.len() as u32;
    random_tree(x, depth - 1, lo, hi, leaf, out);
    let high = out.len() as u32;
    random_tree(x, depth - 1, lo, hi, leaf, out);
    out[at] = Node::Split {
        axis,
        le,
        low,
        high,
    };
}

/// A steps tree whose histograms would pass the limit is refused before anything is
/// grown: 6 000 points on a line, each with its own steps value (6 001 × 6 001 × 8 bytes).
#[test]
fn too_many_steps_values_are_refused() {
    let points = 6000usize;
    let mut allowed = crate::closed_loop::controller::ModeSets::empty(1, points);
    for q in 0..points {
        allowed.insert(q, 0);
    }
    let ctl = Controller {
        spec_hash: 0,
        system: "line".into(),
        state_names: vec!["x".into()],
        mode_names: vec!["go".into()],
        spacing: 0.1,
        eta: 0.1,
        epsilon: 1.0,
        tau_s: 1.0,
        lo: vec![0],
        shape: vec![points as u64],
        dwell_steps: None,
        semantics: crate::vocab::Semantics::Adversarial,
        problem: Problem::ReachAvoid,
        allowed,
        steps: Some((0..points as u32).collect()),
        cells: None,
    };
    match build(&ctl, Leaves::One) {
        Err(TreeError::TooManySteps { values, bytes }) => {
            assert_eq!(values, points);
            assert!(bytes > HISTOGRAM_LIMIT);
        }
        other => panic!("{:?}", other.map(|t| t.nodes())),
    }
}

/// Painting gives the controller that a walk per state gives, on random trees over 1-D to
/// 3-D lattices with and without a dwell time, for 1, 3 and 4 modes, with and without a
/// steps tree.
#[test]
fn painting_equals_walking() {
    let mut x = 0x2545_f491_4f6c_dd1du64;
    for case in 0..60 {
        let n = 1 + case % 3;
        let m = [1, 3, 4][case % 3];
        let dwell = (case % 2 == 1).then_some(1 + (case as u32 / 2) % 3);
        let ctl = Controller {
            spec_hash: 0,
            system: "t".into(),
            state_names: (0..n).map(|i| format!("x{i}")).collect(),
            mode_names: (0..m).map(|i| format!("{i}")).collect(),
            spacing: 0.1,
            eta: 0.1,
            epsilon: 1.0,
            tau_s: 1.0,
            lo: (0..n).map(|i| i as i64 * 3 - 4).collect(),
            shape: (0..n).map(|i| [5u64, 7, 3][i]).collect(),
            dwell_steps: dwell,
            semantics: crate::vocab::Semantics::Adversarial,
            problem: Problem::Safety,
            allowed: Default::default(),
            steps: None,
            cells: None,
        };
        let axes = axes(&ctl);
        let mut lo: Vec<i64> = ctl.lo.clone();
        let mut hi: Vec<i64> = (0..n)
            .map(|j| ctl.lo[j] + ctl.shape[j] as i64 - 1)
            .collect();
        if let Some(d) = dwell {
            lo.extend([0, 0]);
            hi.extend([m as i64 - 1, d as i64 - 1]);
        }
        assert_eq!(lo.len(), axes);
        let full = (1u64 << m) - 1;
        let mut decision = Vec::new();
        random_tree(&mut x, 6, &lo, &hi, &|r| 1 + r % full, &mut decision);
        let mut winning = Vec::new();
        random_tree(
            &mut x,
            6,
            &lo,
            &hi,
            &|r| [0b01, 0b10][(r % 2) as usize],
            &mut winning,
        );
        // Every other case with a target: a steps tree of small values and don't-cares.
        let steps = (case % 4 >= 2).then(|| {
            let mut nodes = Vec::new();
            random_tree(
                &mut x,
                6,
                &lo,
                &hi,
                &|r| {
                    if r % 5 == 0 {
                        UNREACHABLE as u64
                    } else {
                        r % 7
                    }
                },
                &mut nodes,
            );
            Tree { nodes }
        });
        let mut ctl = ctl;
        if steps.is_some() {
            ctl.problem = Problem::ReachAvoid;
        }
        let trees = Trees {
            leaves: Leaves::Sets,
            decision: Tree { nodes: decision },
            winning: Tree { nodes: winning },
            steps,
        };
        trees.decision.well_formed(axes).unwrap();
        trees.winning.well_formed(axes).unwrap();
        assert_eq!(
            trees.controller(ctl.clone()),
            trees.controller_by_walks(ctl.clone()),
            "case {case}"
        );
        // The check by painting and by walks agree: on the controller the trees define (exact,
        // so Ok), on it with one state's modes or steps changed, and with other leaf kinds.
        let exact = trees.controller(ctl);
        assert_eq!(trees.check(&exact), Ok(()), "case {case}");
        assert_eq!(trees.check_by_walks(&exact), Ok(()), "case {case}");
        let mut variants = Vec::new();
        for s in [0, exact.states() / 2, exact.states() - 1] {
            let mut c = exact.clone();
            c.allowed.insert(s, (s + case) % m);
            variants.push(c);
            // One mode fewer at a winning state: a leaf no longer a subset (or, with one
            // mode left, the state losing).
            let w = exact.allowed.word(s);
            if w != 0 {
                let mut c = exact.clone();
                c.allowed.fill(s, s + 1, w & (w - 1));
                variants.push(c);
            }
            if let Some(st) = &exact.steps {
                let mut c = exact.clone();
                c.steps.as_mut().unwrap()[s] = st[s].wrapping_add(1);
                variants.push(c);
            }
        }
        for c in &variants {
            // (The random decision trees never split on a mode axis: valid `keep` trees too.)
            for leaves in [Leaves::Sets, Leaves::One, Leaves::Keep] {
                let t = Trees {
                    leaves,
                    ..trees.clone()
                };
                assert_eq!(
                    t.check(c).is_ok(),
                    t.check_by_walks(c).is_ok(),
                    "case {case}, {leaves:?}: {:?} against {:?}",
                    t.check(c),
                    t.check_by_walks(c)
                );
            }
        }
    }
}

/// The runs along axis 0 ([`grow::Runs`]) are only a faster way to the same histograms: on
/// random labellings with long and short runs, don't-cares, one to five axes and mode sets or
/// single labels, the tree grown from the runs is the one grown by reading every state at every
/// node, node for node; and a labelling that changes at every state keeps no runs.
#[test]
fn runs_grow_the_tree_the_scan_grows() {
    let mut x = 0x9e37_79b9_7f4a_7c15u64;
    let mut next = move || {
        x ^= x << 13;
        x ^= x >> 7;
        x ^= x << 17;
        x
    };
    for case in 0..300 {
        let axes = 1 + case % 5;
        let len: Vec<usize> = (0..axes).map(|_| 1 + (next() % 9) as usize).collect();
        let mut stride = Vec::new();
        let mut acc = 1;
        for l in &len {
            stride.push(acc);
            acc *= l;
        }
        let space = Space {
            first: (0..axes).map(|_| (next() % 7) as i64 - 3).collect(),
            len: len.clone(),
            stride,
        };
        // Piecewise constant along axis 0 with a break at a state with probability 1/k.
        let k = [1u64, 2, 4, 16][case % 4];
        let labels = 1 + (next() % 6) as usize;
        let mut table: Vec<Option<u64>> = Vec::with_capacity(acc);
        let mut current = None;
        for s in 0..acc {
            if s % len[0] == 0 || next() % k == 0 {
                current = match next() % 5 {
                    0 => None,
                    _ => Some(1 + next() % ((1u64 << labels) - 1)),
                };
            }
            table.push(current);
        }
        let label = |s: usize| table[s];
        let runs = grow::Runs::of(&space, &label);
        if len[0] >= 8 {
            // A label that alternates at every state: a run per state, more than a quarter of
            // them, so none kept.
            let alternating = |s: usize| Some(1u64 << (s % 2));
            assert!(
                grow::Runs::of(&space, &alternating).is_none(),
                "case {case}"
            );
        }
        let scan = grow::grow_with(&space, labels, label, None, |s| s.unwrap_or(0));
        let fast = grow::grow_with(&space, labels, label, runs.as_ref(), |s| s.unwrap_or(0));
        assert_eq!(scan.nodes, fast.nodes, "case {case}: sets");
        // Single labels (a steps tree's).
        let one = |s: usize| table[s].map(|v| grow::One((v % labels as u64) as u32));
        let runs = grow::Runs::of(&space, &one);
        let scan = grow::grow_with(&space, labels, one, None, |s| s.map_or(99, |o| o.0 as u64));
        let fast = grow::grow_with(&space, labels, one, runs.as_ref(), |s| {
            s.map_or(99, |o| o.0 as u64)
        });
        assert_eq!(scan.nodes, fast.nodes, "case {case}: one label");
    }
}
