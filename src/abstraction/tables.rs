//! The stored transitions: flat point indices ([`Flat`]), the blocked successor tables
//! ([`Posts`]) and the predecessor tables ([`Csr`]), and the transpose between them.

/// A flat point index: `u32` in the stored tables (and wherever the points fit it), `u64` on the
/// implicit path past 2³² points. The code that lists successors is generic over it, so both
/// widths run the same float operations.
pub trait Flat: Copy + Send + Sync + std::fmt::Debug + PartialEq + 'static {
    fn from_u64(x: u64) -> Self;
    fn get(self) -> usize;
}

impl Flat for u32 {
    #[inline]
    fn from_u64(x: u64) -> u32 {
        x as u32
    }

    #[inline]
    fn get(self) -> usize {
        self as usize
    }
}

impl Flat for u64 {
    #[inline]
    fn from_u64(x: u64) -> u64 {
        x
    }

    #[inline]
    fn get(self) -> usize {
        self as usize
    }
}

/// A compressed sparse row table: row r is `targets[offsets[r]..offsets[r + 1]]`.
#[derive(Clone, Debug, PartialEq, Eq, Default)]
pub struct Csr {
    pub offsets: Vec<u32>,
    pub targets: Vec<u32>,
}

impl Csr {
    pub fn rows(&self) -> usize {
        self.offsets.len().saturating_sub(1)
    }

    #[inline]
    pub fn row(&self, r: usize) -> &[u32] {
        &self.targets[self.offsets[r] as usize..self.offsets[r + 1] as usize]
    }

    /// The transposed table over `columns` rows: row q' lists every r with q' in row r,
    /// increasing.
    pub fn transpose(&self, columns: usize) -> Csr {
        transpose(self.rows(), columns, |r| self.row(r), |_| true)
    }
}

/// log₂ of the points per block of a [`Posts`] table (and per parallel work item of the build).
pub(super) const BLOCK_SHIFT: u32 = 13;
/// Points per block: fixed, so the split never depends on the thread count.
pub(super) const CHUNK: usize = 1 << BLOCK_SHIFT;

/// One mode's successor table, as the parallel build produced it: per block of [`CHUNK`] rows,
/// the block's lists concatenated, and the block's bounds `[0, end of row 0, end of row 1, …]`.
/// Row r of block b = r / CHUNK is `blocks[b][bounds[r + b] .. bounds[r + b + 1]]`: two loads
/// and no branch, as in a plain CSR.
#[derive(Clone, Debug, PartialEq, Eq, Default)]
pub struct Posts {
    pub(super) rows: usize,
    pub(super) bounds: Vec<u32>,
    pub(super) blocks: Vec<Vec<u32>>,
    /// Transitions in the blocks before each block: global edge positions for petgraph.
    pub(super) before: Vec<u64>,
}

impl Posts {
    /// A table from explicit rows (each increasing), blocked as the build blocks it.
    pub fn from_rows(rows: &[Vec<u32>]) -> Posts {
        let mut bounds = Vec::with_capacity(rows.len() + rows.len().div_ceil(CHUNK));
        let blocks = rows
            .chunks(CHUNK)
            .map(|block| {
                let mut out = Vec::new();
                bounds.push(0);
                for row in block {
                    out.extend_from_slice(row);
                    bounds.push(out.len() as u32);
                }
                out
            })
            .collect();
        Posts::new(rows.len(), bounds, blocks)
    }

    pub(super) fn new(rows: usize, bounds: Vec<u32>, blocks: Vec<Vec<u32>>) -> Posts {
        debug_assert_eq!(bounds.len(), rows + blocks.len());
        let mut before = Vec::with_capacity(blocks.len());
        let mut acc = 0u64;
        for b in &blocks {
            before.push(acc);
            acc += b.len() as u64;
        }
        Posts {
            rows,
            bounds,
            blocks,
            before,
        }
    }

    pub fn rows(&self) -> usize {
        self.rows
    }

    /// The successors of row r, increasing.
    #[inline]
    pub fn row(&self, r: usize) -> &[u32] {
        let b = r >> BLOCK_SHIFT;
        let i = r + b;
        &self.blocks[b][self.bounds[i] as usize..self.bounds[i + 1] as usize]
    }

    /// The position of row r's first transition among all transitions of the table.
    pub fn position(&self, r: usize) -> u64 {
        let b = r >> BLOCK_SHIFT;
        self.before[b] + self.bounds[r + b] as u64
    }

    /// Number of transitions.
    pub fn transitions(&self) -> usize {
        self.blocks.iter().map(Vec::len).sum()
    }

    /// The predecessor table over `columns` points: row q' lists every r with q' in row r,
    /// increasing (the lists the games walk).
    pub fn transpose(&self, columns: usize) -> Csr {
        transpose(self.rows(), columns, |r| self.row(r), |_| true)
    }

    /// [`Posts::transpose`] of the rows r with `keep[r]` only. The games pass the safe points:
    /// an unsafe point is never winning, so no update ever needs to reach it, and the lists of
    /// the (many) points inside an avoid box or outside the safe set come out empty.
    pub fn transpose_kept(&self, columns: usize, keep: &[bool]) -> Csr {
        assert_eq!(keep.len(), self.rows(), "one flag per row");
        transpose(self.rows(), columns, |r| self.row(r), |r| keep[r])
    }
}

/// The transposed table of `rows` rows over `columns` columns, taking the rows r with `keep(r)`.
pub(super) fn transpose<'a>(
    rows: usize,
    columns: usize,
    row: impl Fn(usize) -> &'a [u32],
    keep: impl Fn(usize) -> bool,
) -> Csr {
    // Counts at t + 2, prefix sums so that offsets[t + 1] is the start of row t, then the
    // scatter advances offsets[t + 1] to the end of row t = the start of row t + 1: the
    // offsets come out right with no second array (the classic shifted counting sort).
    let mut offsets = crate::memory::zeroed::<u32>(columns + 2);
    let mut edges = 0usize;
    for r in (0..rows).filter(|&r| keep(r)) {
        let list = row(r);
        edges += list.len();
        for &t in list {
            offsets[t as usize + 2] += 1;
        }
    }
    let mut acc = 0u32;
    for o in offsets.iter_mut() {
        acc += *o;
        *o = acc;
    }
    let mut targets = crate::memory::zeroed::<u32>(edges);
    for r in (0..rows).filter(|&r| keep(r)) {
        for &t in row(r) {
            let f = &mut offsets[t as usize + 1];
            targets[*f as usize] = r as u32;
            *f += 1;
        }
    }
    offsets.truncate(columns + 1);
    Csr { offsets, targets }
}
