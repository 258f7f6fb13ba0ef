//! Beyond one machine (issue 32): the lattice split into slabs, one per rank of a message-passing
//! world (MPI under `mpirun`, or threads in one process for the tests), each rank solving its
//! slab's share of a game of Thm 4.1 (safety, reach-avoid, reach-and-stay, recurrence) on the
//! implicit abstraction and the ranks together writing the one ctrl.bin the single-process synthesis
//! writes, byte for byte.
//!
//! - **Slabs** ([`Slabs`]): lattice points are numbered with the first axis fastest, so the
//!   slowest axis is the last one and a contiguous range of flat indices is a slab along it
//!   (whole hyperplanes, but for ragged first and last lines). Rank r owns [lo_r, hi_r), the
//!   ranges of nearly equal length cut at multiples of 8 points (so that each slab's sets start
//!   on a byte of ctrl.bin's packed stream for any m ≤ 8): ranks may own one lattice row or
//!   less, or nothing.
//! - **The halo**: every successor k of a point q lies within D_i cells of q along axis i
//!   ([`crate::abstraction::implicit::Implicit::index_reach`], bounded from each mode's Φ, ψ, η
//!   over the lattice's box), so within H = Σ_i D_i·stride_i flat indices; a rank reads the
//!   points of [lo − H, hi + H) (its *window*) and no others. The predecessors of a point are the
//!   points it is a successor of, so within H too.
//! - **The game** ([`safety`]): each rank sweeps its own points (the initial masks), then runs
//!   the worklist level by level. A state lost on rank r is sent to every rank whose window holds
//!   it (they hold its predecessors, or read its status), in one `alltoallv` per level; one
//!   `allreduce` per level says whether any rank lost anything. A rank clears only its own
//!   points' bits, and only on facts (a successor known lost): what it knows of its halo lags
//!   behind, never ahead, and every loss reaches every rank that reads it, so the levels reach
//!   the same greatest fixed point as the single-process solver (docs/theory.md, "Distributed
//!   synthesis"). The target games ([`reach`]) run the levels of the backward search the same
//!   way, with the states reached in place of the states lost.
//! - **The file**: rank 0 writes ctrl.bin through `emit::bin::write_streamed` (the same atomic
//!   write), its own sets and then each rank's in order (then the steps of a target game, in the
//!   same order), packed and sent in pieces of at most [`PIECE`] states, so that no rank holds
//!   more than its slab.
//!
//! The single-process code stays the reference: nothing here is used without ranks, and the
//! tests compare the two byte for byte.

pub mod local;
#[cfg(feature = "mpi")]
pub mod mpi;
pub mod reach;
pub mod run;
pub mod safety;

/// What the ranks need of each other: the collectives the game and the write use. Every rank
/// calls the same sequence of them (an MPI communicator, or [`local::Local`]).
pub trait Comm {
    /// This rank's number, 0 ..= size − 1.
    fn rank(&self) -> usize;
    /// The number of ranks.
    fn size(&self) -> usize;
    /// `alltoallv`: `out[j]` is sent to rank j (`out` has `size()` entries); returns what every
    /// rank sent to this one, one after the other in the order of the senders.
    fn exchange(&self, out: Vec<Vec<u64>>) -> Vec<u64>;
    /// `allreduce` of element-wise sums (every rank gives as many values).
    fn sum(&self, values: &[u64]) -> Vec<u64>;
    /// Sends `bytes` to rank `to` (matched by a [`Comm::recv`] there, in order).
    fn send(&self, to: usize, bytes: &[u8]);
    /// Receives the next bytes rank `from` sent to this one.
    fn recv(&self, from: usize) -> Vec<u8>;
}

/// States per piece of the sets streamed to rank 0 (a multiple of 8: pieces start on bytes).
pub const PIECE: usize = 1 << 22;

/// Points per alignment of the slabs' ends.
pub const ALIGN: usize = 8;

/// The lattice split among the ranks, and each rank's window.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Slabs {
    pub points: usize,
    /// Rank r owns the points `bounds[r]..bounds[r + 1]`.
    pub bounds: Vec<usize>,
    /// Flat indices between a point and any of its successors (or predecessors), at most.
    pub halo: usize,
}

impl Slabs {
    /// `ranks` slabs of `points` points, of nearly equal length, cut at multiples of [`ALIGN`].
    pub fn even(points: usize, ranks: usize, halo: usize) -> Slabs {
        assert!(ranks >= 1, "slabs: no rank");
        let bounds = (0..=ranks)
            .map(|r| {
                if r == ranks {
                    points
                } else {
                    ((points as u128 * r as u128 / ranks as u128) as usize) / ALIGN * ALIGN
                }
            })
            .collect();
        Slabs {
            points,
            bounds,
            halo,
        }
    }

    /// Slabs cut at the given interior ends (each a multiple of [`ALIGN`], increasing; for
    /// tests: slabs of one row, or thinner than the halo).
    pub fn at(points: usize, cuts: &[usize], halo: usize) -> Slabs {
        let mut bounds = vec![0];
        bounds.extend_from_slice(cuts);
        bounds.push(points);
        assert!(
            bounds.windows(2).all(|w| w[0] <= w[1]) && cuts.iter().all(|c| c % ALIGN == 0),
            "slabs: cuts out of order or not aligned"
        );
        Slabs {
            points,
            bounds,
            halo,
        }
    }

    pub fn ranks(&self) -> usize {
        self.bounds.len() - 1
    }

    /// The points rank `r` owns.
    pub fn own(&self, r: usize) -> std::ops::Range<usize> {
        self.bounds[r]..self.bounds[r + 1]
    }

    /// The points rank `r` reads: its own and the halo on both sides, within the lattice (empty
    /// for a rank that owns nothing).
    pub fn window(&self, r: usize) -> std::ops::Range<usize> {
        let own = self.own(r);
        if own.is_empty() {
            return own;
        }
        own.start.saturating_sub(self.halo)..own.end.saturating_add(self.halo).min(self.points)
    }

    /// The ranks other than `r` whose window meets `r`'s slab: those a state lost on `r` may
    /// have to be sent to (each one whose window holds it), increasing.
    pub fn neighbours(&self, r: usize) -> Vec<usize> {
        let own = self.own(r);
        self.near(r)
            .filter(|&j| {
                let w = self.window(j);
                j != r && w.start < own.end && own.start < w.end
            })
            .collect()
    }

    /// The ranks whose slab widened by the halo on both sides meets `r`'s slab (with `r` itself
    /// if its slab is not empty): the neighbours are among them. An interval, found by
    /// bisection: both ends of the widened slabs increase with the rank (so planning K ranks
    /// costs K·log K, not K²). Ranks with an empty slab inside it read nothing.
    pub fn near(&self, r: usize) -> std::ops::Range<usize> {
        let own = self.own(r);
        let start = |j: usize| self.bounds[j].saturating_sub(self.halo);
        let end = |j: usize| {
            self.bounds[j + 1]
                .saturating_add(self.halo)
                .min(self.points)
        };
        // The first rank for which `past` holds, `past` false and then true along the ranks.
        let first = |past: &dyn Fn(usize) -> bool| {
            let (mut lo, mut hi) = (0, self.ranks());
            while lo < hi {
                let mid = lo + (hi - lo) / 2;
                if past(mid) { hi = mid } else { lo = mid + 1 }
            }
            lo
        };
        let from = first(&|j| end(j) > own.start);
        let to = first(&|j| start(j) >= own.end);
        from..to.max(from)
    }
}

/// The halo of `imp`'s lattice: Σ_i D_i·stride_i (`Implicit::index_reach`), at most the points.
pub fn halo(imp: &crate::abstraction::implicit::Implicit) -> usize {
    let reach = imp.index_reach();
    let mut stride = 1u128;
    let mut h = 0u128;
    for (i, &d) in reach.iter().enumerate() {
        h = h.saturating_add(d as u128 * stride);
        stride *= imp.shape[i] as u128;
    }
    h.min(imp.points() as u128) as usize
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn slabs_cover_the_lattice_and_neighbours_hold_every_window_that_reads_a_point() {
        for (points, ranks, halo) in [(1000, 3, 70), (64, 4, 200), (10_000, 4, 10), (5, 2, 1)] {
            let s = Slabs::even(points, ranks, halo);
            assert_eq!(s.bounds[0], 0);
            assert_eq!(s.bounds[ranks], points);
            for r in 0..ranks {
                let near = s.neighbours(r);
                for t in s.own(r) {
                    let want: Vec<usize> = (0..ranks)
                        .filter(|&j| j != r && s.window(j).contains(&t))
                        .collect();
                    let got: Vec<usize> = near
                        .iter()
                        .copied()
                        .filter(|&j| s.window(j).contains(&t))
                        .collect();
                    assert_eq!(got, want, "{points} {ranks} {halo} rank {r} point {t}");
                }
            }
        }
    }

    /// The bisection finds every neighbour the scan over all ranks finds, with empty slabs
    /// anywhere (cut where others are), halos from 0 to past the lattice.
    #[test]
    fn near_holds_every_neighbour_of_a_scan_over_all_ranks() {
        let mut seed = 7u64;
        let mut next = |n: usize| {
            seed = seed
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            (seed >> 33) as usize % n
        };
        for _ in 0..2000 {
            let points = next(400);
            let ranks = 1 + next(9);
            let mut cuts: Vec<usize> = (1..ranks).map(|_| next(points / 8 + 1) * 8).collect();
            cuts.sort();
            let cuts: Vec<usize> = cuts.into_iter().map(|c| c.min(points / 8 * 8)).collect();
            let s = Slabs::at(points, &cuts, next(points + 2));
            for r in 0..ranks {
                let own = s.own(r);
                let scan: Vec<usize> = (0..ranks)
                    .filter(|&j| {
                        let w = s.window(j);
                        j != r && w.start < own.end && own.start < w.end
                    })
                    .collect();
                assert_eq!(
                    s.neighbours(r),
                    scan,
                    "{:?} halo {} rank {r}",
                    s.bounds,
                    s.halo
                );
                let near = s.near(r);
                assert!(scan.iter().all(|j| near.contains(j)));
                assert!(
                    own.is_empty() || near.contains(&r),
                    "{:?} rank {r}",
                    s.bounds
                );
            }
        }
    }
}
