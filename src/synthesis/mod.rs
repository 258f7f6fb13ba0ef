//! Stage 5, synthesis: fixed points on the abstraction's graph. It sees the graph and the
//! lattice sets, never the dynamics.
//!
//! Implemented so far: the safety game without dwell time (Thm 4.1 abstractions), both
//! semantics of DESIGN.md, as a linear-time worklist over predecessor lists — each transition is
//! looked at a bounded number of times, no repeated sweeps. The result is the most permissive
//! controller: the maximal controlled-invariant subset of safe ∖ avoid, with every allowed mode
//! at every winning point. Work in progress towards the synthesis issue (dwell-time product,
//! reach-avoid, `swc synth`).

use crate::abstraction::Abstraction;
use crate::lattice::IndexBox;
use crate::syntax::ast::Semantics;

/// The most permissive safety controller: for each lattice point, the bit set of allowed modes
/// (bit p = mode p); 0 = not winning.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Controller {
    pub allowed: Vec<u64>,
}

impl Controller {
    pub fn winning(&self) -> usize {
        self.allowed.iter().filter(|&&m| m != 0).count()
    }
}

/// The lattice points of `safe ∖ avoid` (closed boxes, on indices).
pub fn safe_points(a: &Abstraction, safe: &[IndexBox], avoid: &[IndexBox]) -> Vec<bool> {
    (0..a.points() as u32)
        .map(|q| {
            let k = a.indices(q);
            safe.iter().any(|b| b.contains(&k)) && !avoid.iter().any(|b| b.contains(&k))
        })
        .collect()
}

/// Predecessor lists: for each point q', the rows r = q·m + p with q' ∈ post(q, p).
fn predecessors(a: &Abstraction) -> (Vec<u32>, Vec<u32>) {
    let points = a.points();
    let mut count = vec![0u32; points + 1];
    for &s in &a.successors {
        count[s as usize + 1] += 1;
    }
    for i in 0..points {
        count[i + 1] += count[i];
    }
    let offsets = count.clone();
    let mut fill = count;
    let mut rows = vec![0u32; a.successors.len()];
    for r in 0..points * a.modes {
        for &s in &a.successors[a.offsets[r] as usize..a.offsets[r + 1] as usize] {
            rows[fill[s as usize] as usize] = r as u32;
            fill[s as usize] += 1;
        }
    }
    (offsets, rows)
}

/// The safety game: the maximal W ⊆ `safe` such that every point of W has an action whose
/// successors are all in W (`adversarial`) or one of whose successors is in W (`choice`);
/// actions with no successor in the domain are never allowed.
pub fn solve_safety(a: &Abstraction, safe: &[bool], semantics: Semantics) -> Controller {
    let m = a.modes;
    let points = a.points();
    let (pred_off, pred) = predecessors(a);
    // Per row: adversarial — "still good" flag; choice — successors still in W.
    let mut good_succ = vec![0u32; points * m];
    let mut alive_actions = vec![0u32; points];
    let mut in_w = safe.to_vec();
    for q in 0..points {
        for p in 0..m {
            let r = q * m + p;
            let post = &a.successors[a.offsets[r] as usize..a.offsets[r + 1] as usize];
            let inside = post.iter().filter(|&&s| in_w[s as usize]).count() as u32;
            let good = match semantics {
                Semantics::Adversarial => !post.is_empty() && inside as usize == post.len(),
                Semantics::Choice => inside > 0,
            };
            good_succ[r] = if good { inside.max(1) } else { 0 };
            if good {
                alive_actions[q] += 1;
            }
        }
    }
    let mut work: Vec<u32> = (0..points as u32)
        .filter(|&q| in_w[q as usize] && alive_actions[q as usize] == 0)
        .collect();
    for &q in &work {
        in_w[q as usize] = false;
    }
    while let Some(q) = work.pop() {
        for &r in &pred[pred_off[q as usize] as usize..pred_off[q as usize + 1] as usize] {
            let r = r as usize;
            if good_succ[r] == 0 {
                continue;
            }
            let kill = match semantics {
                Semantics::Adversarial => true,
                Semantics::Choice => {
                    good_succ[r] -= 1;
                    good_succ[r] == 0
                }
            };
            if kill {
                good_succ[r] = 0;
                let q0 = r / m;
                alive_actions[q0] -= 1;
                if alive_actions[q0] == 0 && in_w[q0] {
                    in_w[q0] = false;
                    work.push(q0 as u32);
                }
            }
        }
    }
    let allowed = (0..points)
        .map(|q| {
            if !in_w[q] {
                return 0;
            }
            (0..m)
                .filter(|&p| good_succ[q * m + p] > 0)
                .fold(0u64, |acc, p| acc | 1 << p)
        })
        .collect();
    Controller { allowed }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::{abstraction, driver};

    /// The same game by repeated full sweeps, straight from the definition.
    fn naive(a: &Abstraction, safe: &[bool], semantics: Semantics) -> Controller {
        let mut w = safe.to_vec();
        let ok = |w: &[bool], q: usize, p: usize| {
            let post = a.post(q as u32, p);
            match semantics {
                Semantics::Adversarial => !post.is_empty() && post.iter().all(|&s| w[s as usize]),
                Semantics::Choice => post.iter().any(|&s| w[s as usize]),
            }
        };
        loop {
            let next: Vec<bool> = (0..a.points())
                .map(|q| w[q] && (0..a.modes).any(|p| ok(&w, q, p)))
                .collect();
            if next == w {
                break;
            }
            w = next;
        }
        Controller {
            allowed: (0..a.points())
                .map(|q| {
                    if !w[q] {
                        return 0;
                    }
                    (0..a.modes)
                        .filter(|&p| ok(&w, q, p))
                        .fold(0, |acc, p| acc | 1 << p)
                })
                .collect(),
        }
    }

    fn game(spec: &str) -> (Abstraction, Vec<bool>) {
        let path = format!("{}/specs/{spec}", env!("CARGO_MANIFEST_DIR"));
        let c = driver::check(&std::fs::read_to_string(path).unwrap()).unwrap();
        let a = abstraction::build(&c);
        let safe = safe_points(&a, &c.safe, &c.avoid);
        (a, safe)
    }

    #[test]
    fn worklist_equals_naive_fixed_point_on_coarse_boost() {
        let (a, safe) = game("boost_coarse.sw");
        for s in [Semantics::Adversarial, Semantics::Choice] {
            assert_eq!(solve_safety(&a, &safe, s), naive(&a, &safe, s), "{s:?}");
        }
    }

    #[test]
    fn adversarial_wins_no_more_than_choice() {
        let (a, safe) = game("boost_coarse.sw");
        let adv = solve_safety(&a, &safe, Semantics::Adversarial);
        let cho = solve_safety(&a, &safe, Semantics::Choice);
        for q in 0..a.points() {
            // Every winning point and allowed mode of adversarial is one of choice.
            assert_eq!(adv.allowed[q] & !cho.allowed[q], 0, "q={q}");
        }
        assert!(
            adv.winning() > 0,
            "the coarse boost has winning states (DESIGN.md)"
        );
    }
}
