//! Point queries on a controller, for the language bindings (issue 33): the symbolic state a
//! measured state stands for, whether it wins, its allowed modes, the refined controller's
//! choice and its steps to the goal, one state or many at once.
//!
//! The rules are the closed loop's ([`crate::closed_loop::simulate`]): a state on the lattice
//! stands for its nearest lattice point (`round(x / h)` per axis, as the loop quantises its
//! start), a state on cells for the cell that holds it; with a dwell time N the symbolic state
//! is (q, p, i), the counter i saturating at N − 1; the mode chosen is the loop's
//! [`Policy::Lazy`](crate::closed_loop::simulate::Policy::Lazy): the current mode if it is
//! allowed, else the allowed mode of smallest index.

use crate::closed_loop::controller::{Controller, UNREACHABLE};

/// The flat lattice point (or cell) that `x` stands for; `None` outside the controller's
/// domain, or for `x` of the wrong dimension or not finite.
pub fn point_of(ctl: &Controller, x: &[f64]) -> Option<usize> {
    if x.len() != ctl.dimension() || x.iter().any(|v| !v.is_finite()) {
        return None;
    }
    match &ctl.cells {
        Some(g) => ctl.flat_index(&g.cell_of(x)?),
        // As `Controller::flat_index` of the indices round(x / h), without allocating them
        // (a query runs once per state, 10⁶ at a time).
        None => {
            let (mut flat, mut stride) = (0usize, 1usize);
            for (j, v) in x.iter().enumerate() {
                let d = ((v / ctl.spacing).round() as i64).saturating_sub(ctl.lo[j]);
                if d < 0 || d >= ctl.shape[j] as i64 {
                    return None;
                }
                flat += d as usize * stride;
                stride *= ctl.shape[j] as usize;
            }
            Some(flat)
        }
    }
}

/// The symbolic state of point `q` in current mode `mode` with `counter` periods since the last
/// switch (saturated at N − 1; both ignored without a dwell time).
pub fn state_at(ctl: &Controller, q: usize, mode: usize, counter: usize) -> usize {
    match ctl.dwell_steps {
        None => q,
        Some(n) => ctl.state_index(q, mode, counter.min(n as usize - 1)),
    }
}

/// The refined controller's mode at symbolic state `s` when `current` is applied now: `current`
/// if allowed there, else the allowed mode of smallest index; `None` if `s` is not winning.
pub fn choose(ctl: &Controller, s: usize, current: usize) -> Option<usize> {
    if current < ctl.modes() && ctl.is_allowed(s, current) {
        return Some(current);
    }
    (0..ctl.modes()).find(|&m| ctl.is_allowed(s, m))
}

/// Whether the point `q` is a winning start: without a dwell time its state wins; with one,
/// the state (q, p, 0) wins for some mode p (the starts `swc simulate` accepts).
pub fn winning_start(ctl: &Controller, q: usize) -> bool {
    match ctl.dwell_steps {
        None => ctl.is_winning(q),
        Some(_) => (0..ctl.modes()).any(|p| ctl.is_winning(ctl.state_index(q, p, 0))),
    }
}

/// The steps to the goal of state `s` (`None`: no target, or the state cannot reach it).
pub fn steps(ctl: &Controller, s: usize) -> Option<u32> {
    ctl.steps
        .as_ref()
        .map(|st| st[s])
        .filter(|&k| k != UNREACHABLE)
}

/// What one query asks for each state: its mode and counter, or none (winning starts).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Query {
    /// Whether the state wins (given a mode) or is a winning start (without one).
    Winning,
    /// The allowed-mode set, as a bit mask (bit p: mode p).
    Allowed,
    /// The refined controller's mode (`-1`: none).
    Choose,
    /// The steps to the goal (`-1`: none).
    Steps,
}

/// Answers `query` for each of the `x.len() / n` states in `x` (row-major, n = the
/// controller's dimension), with `modes[j]` and `counters[j]` (or their only element, when they
/// have one) as the current mode and counter of state j; `modes` may be empty for
/// [`Query::Winning`] (winning starts) and without a dwell time. Outside the domain a state is
/// not winning, allows nothing, chooses `-1` and has `-1` steps. In parallel over the states.
pub fn answer(
    ctl: &Controller,
    query: Query,
    x: &[f64],
    modes: &[usize],
    counters: &[usize],
) -> Vec<i64> {
    use rayon::prelude::*;
    let n = ctl.dimension().max(1);
    let pick = |v: &[usize], j: usize| -> usize {
        match v.len() {
            0 => 0,
            1 => v[0],
            _ => v[j],
        }
    };
    let one = |j: usize, row: &[f64]| -> i64 {
        let Some(q) = point_of(ctl, row) else {
            return match query {
                Query::Winning | Query::Allowed => 0,
                Query::Choose | Query::Steps => -1,
            };
        };
        let mode = pick(modes, j);
        let s = state_at(ctl, q, mode, pick(counters, j));
        match query {
            Query::Winning if modes.is_empty() => winning_start(ctl, q) as i64,
            Query::Winning => ctl.is_winning(s) as i64,
            Query::Allowed => (0..ctl.modes().min(63))
                .filter(|&p| ctl.is_allowed(s, p))
                .fold(0i64, |m, p| m | (1 << p)),
            Query::Choose => choose(ctl, s, mode).map_or(-1, |p| p as i64),
            Query::Steps => steps(ctl, s).map_or(-1, |k| k as i64),
        }
    };
    x.par_chunks(n)
        .with_min_len(4096)
        .enumerate()
        .map(|(j, row)| one(j, row))
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::closed_loop::controller::ModeSets;

    fn controller(dwell: Option<u32>) -> Controller {
        let points = 4usize;
        let states = dwell.map_or(points, |d| points * 2 * d as usize);
        let mut allowed = ModeSets::empty(2, states);
        Controller {
            spec_hash: 0,
            system: "s".into(),
            state_names: vec!["x".into()],
            mode_names: vec!["a".into(), "b".into()],
            spacing: 0.5,
            eta: 0.25,
            epsilon: 1.0,
            tau_s: 1.0,
            lo: vec![-1],
            shape: vec![points as u64],
            dwell_steps: dwell,
            semantics: crate::vocab::Semantics::Adversarial,
            problem: crate::model::Problem::Safety,
            allowed: {
                // Point 1 (x = 0) allows both modes; point 2 (x = 0.5) mode b only.
                allowed.insert(1, 0);
                allowed.insert(1, 1);
                allowed.insert(2, 1);
                allowed
            },
            steps: None,
            cells: None,
        }
    }

    #[test]
    fn quantises_to_the_nearest_point_and_chooses_lazily() {
        let c = controller(None);
        assert_eq!(point_of(&c, &[0.1]), Some(1));
        assert_eq!(point_of(&c, &[0.4]), Some(2));
        assert_eq!(point_of(&c, &[-0.8]), None);
        assert_eq!(point_of(&c, &[f64::NAN]), None);
        assert_eq!(choose(&c, 1, 1), Some(1));
        assert_eq!(choose(&c, 1, 0), Some(0));
        assert_eq!(choose(&c, 2, 0), Some(1));
        assert_eq!(choose(&c, 3, 0), None);
        let x = [0.0, 0.5, 1.0, 9.0];
        assert_eq!(answer(&c, Query::Choose, &x, &[0], &[]), vec![0, 1, -1, -1]);
        assert_eq!(answer(&c, Query::Allowed, &x, &[], &[]), vec![3, 2, 0, 0]);
        assert_eq!(answer(&c, Query::Winning, &x, &[], &[]), vec![1, 1, 0, 0]);
    }

    #[test]
    fn a_counter_saturates_at_the_dwell_time() {
        let c = controller(Some(3));
        assert_eq!(state_at(&c, 1, 0, 7), state_at(&c, 1, 0, 2));
        assert_eq!(state_at(&c, 1, 1, 0), c.state_index(1, 1, 0));
    }
}
