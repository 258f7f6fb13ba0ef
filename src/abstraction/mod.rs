//! Stage 4, abstraction: `build(&Certified) -> Abstraction`, the lattice abstraction T_{τs,η}
//! restricted to the domain C (paper, Sec. 4.1 and the end of Sec. 4).
//!
//! States are the lattice points of C, numbered with the first axis varying fastest. For every
//! (point q, mode p) the post x(τs, q, p) = Φ_p q + ψ_p is computed exactly (affine flow), and its
//! successors are every lattice point q' of C with ‖x(τs, q, p) − q'‖ ≤ η (DESIGN.md,
//! "Transitions"; successors outside C are not part of the model). The result is a compressed
//! sparse row table: row (q, p) lists its successors in increasing order. Rows are computed in
//! parallel with rayon in fixed chunks and concatenated in order, so the table is identical for
//! any thread count. This is the work-in-progress core of the synthesis issue; `swc synth` and
//! the dwell-time game build on it.

use crate::certify::Certified;
use rayon::prelude::*;

/// The lattice abstraction over the domain, as successor lists.
#[derive(Clone, Debug, PartialEq)]
pub struct Abstraction {
    /// Points per axis.
    pub shape: Vec<u64>,
    /// Lowest index per axis (point i has coordinates (lo + digits of i)·h).
    pub lo: Vec<i64>,
    pub modes: usize,
    /// Row r = q·modes + p spans `successors[offsets[r]..offsets[r + 1]]`.
    pub offsets: Vec<u32>,
    pub successors: Vec<u32>,
}

impl Abstraction {
    pub fn points(&self) -> usize {
        self.shape.iter().product::<u64>() as usize
    }

    /// The successors of point `q` under mode `p`, increasing.
    pub fn post(&self, q: u32, p: usize) -> &[u32] {
        let r = q as usize * self.modes + p;
        &self.successors[self.offsets[r] as usize..self.offsets[r + 1] as usize]
    }

    /// Number of transitions (q, p, q').
    pub fn transitions(&self) -> usize {
        self.successors.len()
    }

    /// Lattice indices of flat point `q`.
    pub fn indices(&self, q: u32) -> Vec<i64> {
        let mut rest = q as u64;
        self.shape
            .iter()
            .zip(&self.lo)
            .map(|(&s, &l)| {
                let k = rest % s;
                rest /= s;
                l + k as i64
            })
            .collect()
    }
}

/// Rows per parallel work item: fixed, so the split never depends on the thread count.
const CHUNK: usize = 4096;

/// Builds the abstraction of a certified system.
pub fn build(c: &Certified) -> Abstraction {
    let shape = c.lattice.shape();
    let lo = c.lattice.lo.clone();
    let n = shape.len();
    let h = c.lattice.spacing;
    let eta = c.eta;
    let modes = c.modes.len();
    let points: usize = shape.iter().product::<u64>() as usize;
    let rows = points * modes;

    // Φ_p row-major and ψ_p as flat arrays: the hot loop allocates nothing.
    let phi: Vec<Vec<f64>> = c
        .modes
        .iter()
        .map(|m| (0..n * n).map(|e| m.flow.phi[(e / n, e % n)]).collect())
        .collect();
    let psi: Vec<Vec<f64>> = c
        .modes
        .iter()
        .map(|m| m.flow.psi.iter().copied().collect())
        .collect();
    let chunks: Vec<(Vec<u32>, Vec<u32>)> = (0..rows.div_ceil(CHUNK))
        .into_par_iter()
        .map(|chunk| {
            let mut counts = Vec::with_capacity(CHUNK);
            let mut succ = Vec::new();
            let mut x = vec![0.0; n];
            let mut post = vec![0.0; n];
            let mut k = vec![0i64; n];
            let mut range = vec![(0i64, 0i64); n];
            for r in chunk * CHUNK..((chunk + 1) * CHUNK).min(rows) {
                let (q, p) = (r / modes, r % modes);
                // Coordinates of q.
                let mut rest = q as u64;
                for i in 0..n {
                    x[i] = (lo[i] + (rest % shape[i]) as i64) as f64 * h;
                    rest /= shape[i];
                }
                // Φ q + ψ, summed in the same order as `AffineFlow::apply`.
                for i in 0..n {
                    let mut acc = psi[p][i];
                    for j in 0..n {
                        acc += phi[p][i * n + j] * x[j];
                    }
                    post[i] = acc;
                }
                let before = succ.len();
                successors(&post, eta, h, &lo, &shape, &mut range, &mut k, &mut succ);
                counts.push((succ.len() - before) as u32);
            }
            (counts, succ)
        })
        .collect();

    let mut offsets = Vec::with_capacity(rows + 1);
    offsets.push(0u32);
    let total: usize = chunks.iter().map(|c| c.1.len()).sum();
    let mut successors_all = Vec::with_capacity(total);
    for (counts, succ) in chunks {
        for cnt in counts {
            let last = *offsets.last().unwrap_or(&0);
            offsets.push(last + cnt);
        }
        successors_all.extend_from_slice(&succ);
    }
    Abstraction {
        shape,
        lo,
        modes,
        offsets,
        successors: successors_all,
    }
}

/// Appends, in increasing flat order, every lattice point of the domain within η of `post`.
#[allow(clippy::too_many_arguments)]
fn successors(
    post: &[f64],
    eta: f64,
    h: f64,
    lo: &[i64],
    shape: &[u64],
    range: &mut [(i64, i64)],
    k: &mut [i64],
    out: &mut Vec<u32>,
) {
    let n = shape.len();
    // Candidate index range per axis, clipped to the domain (relative to lo).
    for i in 0..n {
        let a = ((post[i] - eta) / h).floor() as i64 - lo[i];
        let b = ((post[i] + eta) / h).ceil() as i64 - lo[i];
        range[i] = (a.max(0), b.min(shape[i] as i64 - 1));
        if range[i].0 > range[i].1 {
            return;
        }
        k[i] = range[i].0;
    }
    // Odometer over the candidate box, last axis slowest, so flat indices increase.
    let eta2 = eta * eta;
    loop {
        let mut d2 = 0.0;
        let mut flat: u64 = 0;
        let mut stride: u64 = 1;
        for i in 0..n {
            let xi = (lo[i] + k[i]) as f64 * h;
            d2 += (post[i] - xi) * (post[i] - xi);
            flat += k[i] as u64 * stride;
            stride *= shape[i];
        }
        if d2 <= eta2 {
            out.push(flat as u32);
        }
        let mut i = 0;
        loop {
            if i == n {
                return;
            }
            if k[i] < range[i].1 {
                k[i] += 1;
                break;
            }
            k[i] = range[i].0;
            i += 1;
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::driver;

    fn certified(name: &str) -> Certified {
        let path = format!("{}/specs/{name}", env!("CARGO_MANIFEST_DIR"));
        driver::check(&std::fs::read_to_string(path).unwrap()).unwrap()
    }

    /// Every transition and every non-transition of the coarse boost abstraction, against a
    /// brute-force scan over all pairs of lattice points computed from the definition.
    #[test]
    fn coarse_boost_matches_the_definition_by_brute_force() {
        let c = certified("boost_coarse.sw");
        let a = build(&c);
        assert_eq!(a.points(), 85);
        let h = c.lattice.spacing;
        for q in 0..a.points() as u32 {
            let xq: Vec<f64> = a.indices(q).iter().map(|k| *k as f64 * h).collect();
            for p in 0..a.modes {
                let post = c.modes[p].flow.apply(&xq);
                let expected: Vec<u32> = (0..a.points() as u32)
                    .filter(|&q2| {
                        let y: Vec<f64> = a.indices(q2).iter().map(|k| *k as f64 * h).collect();
                        let d: f64 = (0..2).map(|i| (post[i] - y[i]).powi(2)).sum::<f64>().sqrt();
                        d <= c.eta
                    })
                    .collect();
                assert_eq!(a.post(q, p), expected.as_slice(), "q={q} p={p}");
            }
        }
        assert!(a.transitions() > 0);
    }

    #[test]
    fn identical_for_any_thread_count() {
        let c = certified("boost.sw");
        let one = rayon::ThreadPoolBuilder::new()
            .num_threads(1)
            .build()
            .unwrap()
            .install(|| build(&c));
        let two = rayon::ThreadPoolBuilder::new()
            .num_threads(2)
            .build()
            .unwrap()
            .install(|| build(&c));
        assert_eq!(one, two);
        assert_eq!(one.points(), 642_001);
    }
}
