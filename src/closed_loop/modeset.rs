//! The allowed-mode sets of a controller's symbolic states, held bit-packed in memory exactly as
//! ctrl.bin stores them: m bits per state with no per-state padding, the bit of (state s,
//! mode p) at stream bit b = s·m + p, i.e. bit b % 8 (least significant first) of byte b / 8,
//! and the padding bits of the last byte zero.
//!
//! Why packed: a dwell-time controller has m·N sets per lattice point, and a byte per set was
//! the largest buffer of the paper's dwell example (7.7 MB against 1.9 MB packed for 2 modes);
//! the writer now copies the stream as it is, and the loader keeps the file's bytes instead of
//! unpacking them (simulate and verify of a wide controller hold m/8 bytes per state).
//!
//! The games still work on one byte (⌈m/8⌉ bytes) per set where they need random writes;
//! [`ModeSets::from_sets`] packs such a buffer *in place* (block by block in parallel, then the
//! packed blocks moved down), so the sets never exist twice in memory.

use rayon::prelude::*;

/// Sets per parallel packing block: a multiple of 8, so that every block starts on a byte of the
/// packed stream for any m (fixed, so the bytes do not depend on the thread count — they would
/// not anyway, but the split is reproducible).
const BLOCK: usize = 1 << 16;

/// The allowed-mode sets of `states` symbolic states over `modes` modes, bit-packed.
#[derive(Clone, Debug, PartialEq, Eq, Default)]
pub struct ModeSets {
    modes: usize,
    states: usize,
    bits: Vec<u8>,
}

/// ⌈states·m/8⌉, if it fits.
pub fn packed_len(modes: usize, states: usize) -> Option<usize> {
    states.checked_mul(modes).map(|b| b.div_ceil(8))
}

impl ModeSets {
    /// `states` empty sets.
    pub fn empty(modes: usize, states: usize) -> ModeSets {
        let len = packed_len(modes, states).expect("mode sets: states × modes overflows");
        ModeSets {
            modes,
            states,
            bits: crate::memory::zeroed(len),
        }
    }

    /// The packed form of `sets` (⌈m/8⌉ bytes per state, bit p of a set in its byte p / 8 at
    /// bit p % 8, no bit set above m), computed in the same buffer: the memory of the sets is
    /// reused and the tail released. Panics if a bit above m is set or the length is not a
    /// whole number of sets.
    pub fn from_sets(mut sets: Vec<u8>, modes: usize) -> ModeSets {
        assert!(modes > 0, "mode sets: no modes");
        let mb = modes.div_ceil(8);
        assert_eq!(sets.len() % mb, 0, "mode sets: a partial set");
        assert!(
            high_bits_clear(&sets, modes),
            "mode sets: bits set above the last mode"
        );
        let states = sets.len() / mb;
        let len = packed_len(modes, states).expect("fits: ≤ the sets' bytes");
        if modes % 8 != 0 {
            // Each block packs its sets to the front of its own bytes (a packed byte is never
            // after the set bytes it is made of, so in place is safe); the packed blocks are then
            // moved down to their places, in order (every destination is below its source).
            let per_block = BLOCK * modes / 8;
            sets.par_chunks_mut(BLOCK * mb)
                .for_each(|block| pack_front(block, modes));
            for b in 1..states.div_ceil(BLOCK) {
                let n = (states - b * BLOCK).min(BLOCK);
                let bytes = (n * modes).div_ceil(8);
                sets.copy_within(b * BLOCK * mb..b * BLOCK * mb + bytes, b * per_block);
            }
        }
        sets.truncate(len);
        sets.shrink_to_fit();
        ModeSets {
            modes,
            states,
            bits: sets,
        }
    }

    /// The sets whose packed stream is `bits`, or `None` if its length is not ⌈states·m/8⌉ or
    /// a padding bit of the last byte is set.
    pub fn from_packed(bits: Vec<u8>, modes: usize, states: usize) -> Option<ModeSets> {
        if modes == 0 || packed_len(modes, states) != Some(bits.len()) {
            return None;
        }
        let used = (states as u64 * modes as u64 % 8) as u32;
        if used != 0 && bits.last().is_some_and(|&last| last >> used != 0) {
            return None;
        }
        Some(ModeSets {
            modes,
            states,
            bits,
        })
    }

    /// The packed stream: ⌈states·m/8⌉ bytes, as ctrl.bin stores it.
    pub fn packed(&self) -> &[u8] {
        &self.bits
    }

    /// The packed stream, to be written block by block (`synthesis::dwell`): the caller keeps the
    /// padding bits of the last byte zero.
    pub(crate) fn packed_mut(&mut self) -> &mut [u8] {
        &mut self.bits
    }

    pub fn modes(&self) -> usize {
        self.modes
    }

    pub fn states(&self) -> usize {
        self.states
    }

    /// Whether mode p is in the set of state s.
    #[inline]
    pub fn contains(&self, s: usize, p: usize) -> bool {
        // (A mode past m would read the next state's bits.)
        assert!(p < self.modes, "mode sets: mode {p} of {}", self.modes);
        debug_assert!(s < self.states);
        let b = s * self.modes + p;
        self.bits[b / 8] >> (b % 8) & 1 != 0
    }

    /// Adds mode p to the set of state s.
    pub fn insert(&mut self, s: usize, p: usize) {
        assert!(s < self.states && p < self.modes, "mode sets: out of range");
        let b = s * self.modes + p;
        self.bits[b / 8] |= 1 << (b % 8);
    }

    /// Makes `set` (bit p for mode p, m ≤ 64, no bit at or above m) the set of every state in
    /// `from..to`. Bytes are written whole where m divides 8 (1, 2, 4 or 8 modes), state by
    /// state elsewhere: a fill costs what the range's bits cost.
    pub fn fill(&mut self, from: usize, to: usize, set: u64) {
        let m = self.modes;
        assert!(
            from <= to && to <= self.states,
            "mode sets: fill out of range"
        );
        assert!(
            m <= 64 && (m == 64 || set >> m == 0),
            "mode sets: a set above m"
        );
        let mut s = from;
        if 8 % m == 0 {
            let per_byte = 8 / m;
            // State by state up to a byte boundary, whole bytes, then the tail.
            while s < to && s % per_byte != 0 {
                self.put(s, set);
                s += 1;
            }
            let whole = (to - s) / per_byte;
            let byte = (0..per_byte).fold(0u8, |b, k| b | (set as u8) << (k * m));
            let first = s * m / 8;
            self.bits[first..first + whole].fill(byte);
            s += whole * per_byte;
        }
        while s < to {
            self.put(s, set);
            s += 1;
        }
    }

    /// Writes the m bits of state s (m ≤ 64).
    fn put(&mut self, s: usize, set: u64) {
        let m = self.modes;
        let start = s * m;
        for p in 0..m {
            let b = start + p;
            let bit = 1u8 << (b % 8);
            if set >> p & 1 != 0 {
                self.bits[b / 8] |= bit;
            } else {
                self.bits[b / 8] &= !bit;
            }
        }
    }

    /// The set of state s as a word, bit p for mode p. Needs m ≤ 64.
    #[inline(always)]
    pub fn word(&self, s: usize) -> u64 {
        let m = self.modes;
        assert!(m <= 64, "mode sets: a word holds at most 64 modes");
        debug_assert!(s < self.states);
        if m.is_power_of_two() && m <= 8 {
            // m ∈ {1, 2, 4, 8}: a set never straddles a byte (the trees' and the checks' inner
            // loops read every state this way).
            let bit = s * m;
            return (self.bits[bit >> 3] >> (bit & 7)) as u64 & ((1u64 << m) - 1);
        }
        self.bits_at(s * m, m)
    }

    /// `count` ≤ 64 bits of the stream from bit `start` (all inside the stream).
    #[inline]
    fn bits_at(&self, start: usize, count: usize) -> u64 {
        let (i, shift) = (start / 8, start % 8);
        let low = if count == 64 {
            u64::MAX
        } else {
            (1u64 << count) - 1
        };
        if shift + count <= 8 {
            // Within one byte: every set for m ∈ {1, 2, 4, 8}, most for m ≤ 8.
            return (self.bits[i] >> shift) as u64 & low;
        }
        let n = (shift + count).div_ceil(8); // ≤ 9 bytes
        let mut w = [0u8; 16];
        w[..n].copy_from_slice(&self.bits[i..i + n]);
        (u128::from_le_bytes(w) >> shift) as u64 & low
    }

    /// Whether the set of state s is non-empty (the state is winning).
    #[inline(always)]
    pub fn any(&self, s: usize) -> bool {
        let m = self.modes;
        if m <= 64 {
            return self.word(s) != 0;
        }
        (0..m)
            .step_by(64)
            .any(|p| self.bits_at(s * m + p, (m - p).min(64)) != 0)
    }

    /// The set of state s in the in-memory layout of a set: ⌈m/8⌉ bytes, bit p in byte p / 8.
    pub fn set_bytes(&self, s: usize) -> Vec<u8> {
        let m = self.modes;
        (0..m.div_ceil(8))
            .map(|j| self.bits_at(s * m + 8 * j, (m - 8 * j).min(8)) as u8)
            .collect()
    }

    /// Every set in the in-memory layout, ⌈m/8⌉ bytes each (tests and small controllers).
    pub fn to_sets(&self) -> Vec<u8> {
        (0..self.states).flat_map(|s| self.set_bytes(s)).collect()
    }

    /// Every set unpacked to ⌈m/8⌉ bytes (for the games that work on bytes, e.g. on the invariant
    /// of reach-and-stay).
    pub fn unpacked(&self) -> Vec<u8> {
        let m = self.modes;
        match m {
            1 | 2 | 4 => {
                let (per, low) = (8 / m, ((1u16 << m) - 1) as u8);
                let mut out = crate::memory::with_capacity(self.bits.len() * per);
                for &byte in &self.bits {
                    for k in 0..per {
                        out.push((byte >> (k * m)) & low);
                    }
                }
                // The last byte's padding decoded to empty sets past the last state.
                out.truncate(self.states);
                out
            }
            _ if m % 8 == 0 => self.bits.clone(),
            _ if m < 8 => (0..self.states).map(|s| self.word(s) as u8).collect(),
            _ => self.to_sets(),
        }
    }

    /// The number of non-empty sets (winning states).
    pub fn non_empty(&self) -> usize {
        match self.modes {
            1 | 2 | 4 | 8 => {
                // Whole sets per byte: a table of non-empty sets per byte value; padding bits
                // are zero and count as empty sets.
                let m = self.modes;
                let mut table = [0u8; 256];
                for (v, t) in table.iter_mut().enumerate() {
                    *t = (0..8 / m)
                        .filter(|k| (v >> (k * m)) & ((1 << m) - 1) != 0)
                        .count() as u8;
                }
                self.bits
                    .par_chunks(1 << 18)
                    .map(|c| c.iter().map(|&b| table[b as usize] as usize).sum::<usize>())
                    .sum()
            }
            _ => (0..self.states)
                .into_par_iter()
                .with_min_len(1 << 16)
                .filter(|&s| self.any(s))
                .count(),
        }
    }
}

/// Packs `sets` (one byte per set, m ≤ 8, no bit above m; overwritten) into `out`, which takes
/// exactly ⌈len·m/8⌉ bytes: a block of a stream written in parallel, starting on a byte.
pub(crate) fn pack_block(sets: &mut [u8], m: usize, out: &mut [u8]) {
    assert!(m <= 8, "pack_block: sets of one byte");
    let bytes = (sets.len() * m).div_ceil(8);
    assert_eq!(out.len(), bytes, "pack_block: output length");
    debug_assert!(high_bits_clear(sets, m));
    if m != 8 {
        pack_front(sets, m);
    }
    out.copy_from_slice(&sets[..bytes]);
}

/// No set has a bit for a mode ≥ m (only the last byte of a set can).
fn high_bits_clear(sets: &[u8], m: usize) -> bool {
    let mb = m.div_ceil(8);
    if m % 8 == 0 {
        return true;
    }
    let high = !((1u8 << (m % 8)) - 1);
    if mb == 1 {
        // One byte per state: or them all (vectorised), then test once.
        return sets.iter().fold(0u8, |acc, &b| acc | b) & high == 0;
    }
    sets.chunks_exact(mb).all(|set| set[mb - 1] & high == 0)
}

/// Appends to `out` the packed stream of `sets` (one byte per set, m ≤ 8 modes): the bytes
/// [`ModeSets::from_sets`] makes of them, for a run of sets that starts on a byte of the whole
/// stream (a multiple of 8 states) — the distributed synthesis packs each slab in pieces.
pub fn pack_into(sets: &[u8], modes: usize, out: &mut Vec<u8>) {
    assert!((1..=8).contains(&modes), "pack_into: 1 to 8 modes");
    assert!(
        high_bits_clear(sets, modes),
        "mode sets: bits set above the last mode"
    );
    let from = out.len();
    out.extend_from_slice(sets);
    if modes < 8 {
        pack_front(&mut out[from..], modes);
        out.truncate(from + (sets.len() * modes).div_ceil(8));
    }
}

/// Packs the sets of `block` (⌈m/8⌉ bytes each, m not a multiple of 8) to its front: m bits per
/// set, the padding bits of the last packed byte zero. Packed byte j holds bits 8j .. 8j + 7 of
/// the stream, which come from set bytes at index ≥ j, all read before j is written.
fn pack_front(block: &mut [u8], m: usize) {
    match m {
        1 => pack_small::<1>(block),
        2 => pack_small::<2>(block),
        4 => pack_small::<4>(block),
        _ => pack_generic(block, m),
    }
}

/// m ∈ {1, 2, 4}: 8 / M one-byte sets per packed byte.
fn pack_small<const M: usize>(block: &mut [u8]) {
    let per = 8 / M;
    let whole = block.len() / per;
    for j in 0..whole {
        let mut group = [0u8; 8];
        group[..per].copy_from_slice(&block[j * per..(j + 1) * per]);
        block[j] = pack_group::<M>(&group);
    }
    // The last byte of the stream may hold fewer than 8 / M sets.
    let rest = block.len() - whole * per;
    if rest > 0 {
        let mut b = 0u8;
        for k in 0..rest {
            b |= block[whole * per + k] << (k * M);
        }
        block[whole] = b;
    }
}

/// 8 / M set bytes (each < 2^M, in the first 8 / M of `group`, the rest zero) into one byte,
/// the first in the low bits: shifts and masks on one machine word.
#[inline]
fn pack_group<const M: usize>(group: &[u8; 8]) -> u8 {
    let x = u64::from_le_bytes(*group);
    match M {
        1 => {
            // Bit 8k of x to bit 56 + k: the multiplier has bits 7i (i = 1..8), and 8k + 7i lands
            // in the top byte exactly when i = 8 − k; all products 8k + 7i are distinct, so
            // nothing carries (the classic byte-gather multiplication).
            (((x & 0x0101_0101_0101_0101).wrapping_mul(0x0102_0408_1020_4080)) >> 56) as u8
        }
        2 => ((x & 0x3) | ((x >> 6) & 0xC) | ((x >> 12) & 0x30) | ((x >> 18) & 0xC0)) as u8,
        _ => ((x & 0xF) | ((x >> 4) & 0xF0)) as u8,
    }
}

/// Any m: a bit accumulator fed one set byte (8 bits, or the rest of m in a set's last byte) at
/// a time, writing each packed byte as soon as it is full.
fn pack_generic(block: &mut [u8], m: usize) {
    let mb = m.div_ceil(8);
    let last = (m - 8 * (mb - 1)) as u32; // bits in a set's last byte, 1 ..= 8
    let (mut acc, mut pending, mut out) = (0u32, 0u32, 0usize);
    for s in 0..block.len() / mb {
        for j in 0..mb {
            let byte = block[s * mb + j] as u32;
            if j + 1 < mb {
                acc |= byte << pending;
                block[out] = acc as u8;
                out += 1;
                acc >>= 8;
            } else {
                acc |= byte << pending;
                pending += last;
                if pending >= 8 {
                    block[out] = acc as u8;
                    out += 1;
                    acc >>= 8;
                    pending -= 8;
                }
            }
        }
    }
    if pending > 0 {
        block[out] = acc as u8;
    }
}

#[cfg(test)]
pub(crate) mod tests {
    use super::*;

    /// xorshift64.
    struct Rng(u64);
    impl Rng {
        fn next(&mut self) -> u64 {
            self.0 ^= self.0 << 13;
            self.0 ^= self.0 >> 7;
            self.0 ^= self.0 << 17;
            self.0
        }
    }

    /// The definition, bit by bit: bit s·m + p of the stream (byte b / 8, bit b % 8) is mode p
    /// of set s (`sets`: ⌈m/8⌉ bytes per set). Also the reference of ctrl.bin's tests.
    pub(crate) fn reference_pack(sets: &[u8], m: usize) -> Vec<u8> {
        let mb = m.div_ceil(8);
        let states = sets.len() / mb;
        let mut out = vec![0u8; (states * m).div_ceil(8)];
        for s in 0..states {
            for p in 0..m {
                if sets[s * mb + p / 8] >> (p % 8) & 1 != 0 {
                    let b = s * m + p;
                    out[b / 8] |= 1 << (b % 8);
                }
            }
        }
        out
    }

    fn random_sets(rng: &mut Rng, states: usize, m: usize, percent: u64) -> Vec<u8> {
        let mb = m.div_ceil(8);
        let mut sets = vec![0u8; states * mb];
        for s in 0..states {
            for p in 0..m {
                if rng.next() % 100 < percent {
                    sets[s * mb + p / 8] |= 1 << (p % 8);
                }
            }
        }
        sets
    }

    /// Packing in place, across block boundaries and partial last bytes, equals the bit-by-bit
    /// definition; every accessor agrees with the unpacked sets; the stream round-trips.
    #[test]
    fn packing_in_place_is_the_definition() {
        let mut rng = Rng(0x9E37_79B9_7F4A_7C15);
        let counts = [
            0usize,
            1,
            2,
            3,
            5,
            7,
            8,
            9,
            17,
            63,
            64,
            65,
            1000,
            BLOCK - 1,
            BLOCK,
            BLOCK + 3,
            2 * BLOCK + 5,
        ];
        for m in (1..=10).chain([15, 16, 17, 31, 63, 64, 65, 70, 130]) {
            for &states in &counts {
                if m > 17 && states > 1000 {
                    continue;
                }
                for percent in [0, 30, 100] {
                    let sets = random_sets(&mut rng, states, m, percent);
                    let packed = ModeSets::from_sets(sets.clone(), m);
                    let what = format!("m {m}, {states} states, {percent} %");
                    assert_eq!(packed.packed(), &reference_pack(&sets, m)[..], "{what}");
                    assert_eq!(packed.states(), states, "{what}");
                    assert_eq!(packed.to_sets(), sets, "{what}");
                    assert_eq!(packed.unpacked(), sets, "{what}");
                    let mb = m.div_ceil(8);
                    let winning = (0..states)
                        .filter(|&s| sets[s * mb..(s + 1) * mb].iter().any(|&b| b != 0))
                        .count();
                    assert_eq!(packed.non_empty(), winning, "{what}");
                    for s in (0..states).step_by(1 + states / 300) {
                        let set = &sets[s * mb..(s + 1) * mb];
                        assert_eq!(packed.any(s), set.iter().any(|&b| b != 0), "{what}");
                        for p in 0..m {
                            assert_eq!(
                                packed.contains(s, p),
                                set[p / 8] >> (p % 8) & 1 != 0,
                                "{what}"
                            );
                        }
                        if m <= 64 {
                            let word = (0..m)
                                .filter(|&p| set[p / 8] >> (p % 8) & 1 != 0)
                                .fold(0u64, |w, p| w | 1 << p);
                            assert_eq!(packed.word(s), word, "{what}");
                        }
                    }
                    let again = ModeSets::from_packed(packed.packed().to_vec(), m, states);
                    assert_eq!(again.as_ref(), Some(&packed), "{what}");
                }
            }
        }
    }

    #[test]
    fn from_packed_rejects_a_wrong_length_or_padding_bits() {
        // 3 states of 3 modes: 9 bits, 2 bytes, 7 padding bits.
        assert!(ModeSets::from_packed(vec![0xFF, 0x01], 3, 3).is_some());
        assert!(ModeSets::from_packed(vec![0xFF, 0x02], 3, 3).is_none());
        assert!(ModeSets::from_packed(vec![0xFF], 3, 3).is_none());
        assert!(ModeSets::from_packed(vec![0xFF, 0x01, 0], 3, 3).is_none());
        assert!(ModeSets::from_packed(vec![], 0, 0).is_none());
        let mut s = ModeSets::empty(3, 3);
        s.insert(2, 2);
        assert_eq!(s.packed(), &[0, 0x01]);
        assert!(s.contains(2, 2) && !s.contains(2, 1) && s.any(2) && !s.any(1));
    }

    #[test]
    #[should_panic(expected = "bits set above the last mode")]
    fn from_sets_rejects_bits_above_m() {
        ModeSets::from_sets(vec![0b01, 0b100], 2);
    }

    /// `fill` against state-by-state inserts, for every m from 1 to 10 and 64, ranges that start
    /// and end inside bytes and span whole ones, over earlier contents.
    #[test]
    fn fill_sets_exactly_the_range() {
        for m in (1..=10).chain([16, 64]) {
            let states = 77;
            let full = if m == 64 { u64::MAX } else { (1u64 << m) - 1 };
            let mut sets = ModeSets::empty(m, states);
            let mut model = vec![0u64; states];
            let mut x = 0x9e37_79b9u64;
            for _ in 0..40 {
                x ^= x << 13;
                x ^= x >> 7;
                x ^= x << 17;
                let (a, b) = ((x % 78) as usize, ((x >> 20) % 78) as usize);
                let (from, to) = (a.min(b), a.max(b));
                let set = (x >> 30) & full;
                sets.fill(from, to, set);
                model[from..to].fill(set);
                for s in 0..states {
                    assert_eq!(
                        sets.word(s),
                        model[s],
                        "m {m}, state {s}, fill {from}..{to}"
                    );
                }
            }
            // The padding bits of the last byte stay clear.
            let used = states * m;
            if used % 8 != 0 {
                assert_eq!(sets.packed()[used / 8] >> (used % 8), 0, "m {m}");
            }
        }
    }
}
