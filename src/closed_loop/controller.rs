//! The synthesized controller: what `synthesis` produces, what `emit` writes (ctrl.bin, …),
//! what the loader reads back and what simulation runs. It holds the lattice and the
//! allowed-mode set of every symbolic state — nothing of the dynamics.
//!
//! Symbolic states are numbered with the first lattice axis varying fastest. Without dwell time a
//! state is a lattice point q (index = flat point index). With dwell time N a state is (q, p, i),
//! p the current mode and i ∈ {0..N−1} the periods since the last switch (paper, Sec. 4.2), at
//! index `(p·N + i)·P + q` (P = lattice points): one plane of lattice points per (p, i).

use crate::vocab::Semantics;

pub use crate::closed_loop::modeset::ModeSets;

pub use crate::model::Problem;

/// Steps-to-target of a state that cannot reach the target.
pub const UNREACHABLE: u32 = u32::MAX;

/// A most permissive (safety) or steps-decreasing (reach-avoid) controller on the lattice.
#[derive(Clone, Debug, PartialEq)]
pub struct Controller {
    /// Hash of the spec text it was synthesized from (FNV-1a, 64 bits; see [`spec_hash`]).
    pub spec_hash: u64,
    pub system: String,
    pub state_names: Vec<String>,
    pub mode_names: Vec<String>,
    /// Lattice spacing h = 2η/√n; point k has coordinates k·h.
    pub spacing: f64,
    pub eta: f64,
    pub epsilon: f64,
    pub tau_s: f64,
    /// Lowest lattice index per axis, and points per axis.
    pub lo: Vec<i64>,
    pub shape: Vec<u64>,
    /// N with dwell time (states (q, p, i)); `None` without (states q).
    pub dwell_steps: Option<u32>,
    pub semantics: Semantics,
    pub problem: Problem,
    /// Per symbolic state the set of allowed modes, bit-packed as ctrl.bin stores it (m bits per
    /// state). An empty set: the state is not winning.
    pub allowed: ModeSets,
    /// Every problem but safety: per symbolic state the steps to its goal ([`UNREACHABLE`] if
    /// losing; [`Problem::goal`] says what the goal is, where the steps are 0).
    pub steps: Option<Vec<u32>>,
    /// A controller on cells (a spec without a certificate, issue 31): the cells, whose indices
    /// are the states' (`lo` is all zeros; `spacing`, `eta` and `epsilon` are 0: they do not
    /// apply, and every reader of them refuses a controller on cells first). The controller
    /// acts on the cell that holds the measured state.
    pub cells: Option<crate::lattice::CellGrid>,
}

impl Controller {
    pub fn modes(&self) -> usize {
        self.mode_names.len()
    }

    pub fn dimension(&self) -> usize {
        self.shape.len()
    }

    /// Bytes of one allowed-mode set in its unpacked layout ([`ModeSets::set_bytes`]).
    pub fn mask_bytes(&self) -> usize {
        self.modes().div_ceil(8)
    }

    /// Lattice points P.
    pub fn points(&self) -> usize {
        self.shape.iter().product::<u64>() as usize
    }

    /// Symbolic states: P, or P·m·N with dwell time.
    pub fn states(&self) -> usize {
        match self.dwell_steps {
            None => self.points(),
            Some(n) => self.points() * self.modes() * n as usize,
        }
    }

    /// The allowed-mode set of symbolic state `s`: `mask_bytes()` bytes, bit p (byte p / 8,
    /// bit p % 8) set iff mode p is allowed.
    pub fn mask(&self, s: usize) -> Vec<u8> {
        self.allowed.set_bytes(s)
    }

    #[inline]
    pub fn is_allowed(&self, s: usize, p: usize) -> bool {
        self.allowed.contains(s, p)
    }

    #[inline]
    pub fn is_winning(&self, s: usize) -> bool {
        self.allowed.any(s)
    }

    pub fn winning_states(&self) -> usize {
        self.allowed.non_empty()
    }

    /// The flat lattice index of the point with lattice indices `k`, if it is in the domain.
    pub fn flat_index(&self, k: &[i64]) -> Option<usize> {
        let (mut flat, mut stride) = (0usize, 1usize);
        for i in 0..self.dimension() {
            let d = k[i] - self.lo[i];
            if d < 0 || d >= self.shape[i] as i64 {
                return None;
            }
            flat += d as usize * stride;
            stride *= self.shape[i] as usize;
        }
        Some(flat)
    }

    /// The lattice indices of flat point `q` (first axis fastest).
    pub fn indices(&self, q: usize) -> Vec<i64> {
        let mut rest = q;
        (0..self.dimension())
            .map(|i| {
                let s = self.shape[i] as usize;
                let k = self.lo[i] + (rest % s) as i64;
                rest /= s;
                k
            })
            .collect()
    }

    /// The symbolic state index of (q, p, i) (with dwell time) or q (without; p, i ignored).
    pub fn state_index(&self, q: usize, p: usize, i: usize) -> usize {
        match self.dwell_steps {
            None => q,
            Some(n) => (p * n as usize + i) * self.points() + q,
        }
    }
}

/// FNV-1a, 64 bits, of the spec text: identifies the spec a controller was built from.
pub fn spec_hash(text: &str) -> u64 {
    let mut h: u64 = 0xcbf2_9ce4_8422_2325;
    for b in text.bytes() {
        h ^= b as u64;
        h = h.wrapping_mul(0x0000_0100_0000_01b3);
    }
    h
}
