//! The CRC-32 of ctrl.bin (IEEE 802.3, reflected polynomial `0xEDB88320`, as zlib and PNG):
//! slicing-by-8 tables built at compile time, and a writer that checksums what passes through it.

use std::io;

/// The byte-wise CRC-32 table of the reflected IEEE polynomial, built at compile time.
pub(super) const CRC_TABLE: [u32; 256] = crc_table();
/// Slicing-by-8 tables: `CRC_SLICES[k][b]` is the CRC of byte b followed by k zero bytes.
const CRC_SLICES: [[u32; 256]; 8] = crc_slices();

const fn crc_slices() -> [[u32; 256]; 8] {
    let mut t = [[0u32; 256]; 8];
    t[0] = crc_table();
    let mut k = 1;
    while k < 8 {
        let mut i = 0;
        while i < 256 {
            let prev = t[k - 1][i];
            t[k][i] = (prev >> 8) ^ t[0][(prev & 0xff) as usize];
            i += 1;
        }
        k += 1;
    }
    t
}

const fn crc_table() -> [u32; 256] {
    let mut table = [0u32; 256];
    let mut i = 0;
    while i < 256 {
        let mut c = i as u32;
        let mut k = 0;
        while k < 8 {
            c = if c & 1 != 0 {
                0xEDB8_8320 ^ (c >> 1)
            } else {
                c >> 1
            };
            k += 1;
        }
        table[i] = c;
        i += 1;
    }
    table
}

/// CRC-32 (IEEE 802.3, as zlib and PNG): initial value and final xor `0xFFFFFFFF`.
/// Eight bytes per step (slicing-by-8); a controller file is megabytes.
pub(super) fn crc32(data: &[u8]) -> u32 {
    !crc32_update(!0u32, data)
}

/// The CRC register after `data`, from register `c` (the initial value and the final xor are the
/// caller's): the checksum of a file written in pieces.
pub(super) fn crc32_update(mut c: u32, data: &[u8]) -> u32 {
    let t = &CRC_SLICES;
    let mut chunks = data.chunks_exact(8);
    for w in &mut chunks {
        let lo = c ^ u32::from_le_bytes([w[0], w[1], w[2], w[3]]);
        let hi = u32::from_le_bytes([w[4], w[5], w[6], w[7]]);
        c = t[7][(lo & 0xff) as usize]
            ^ t[6][((lo >> 8) & 0xff) as usize]
            ^ t[5][((lo >> 16) & 0xff) as usize]
            ^ t[4][(lo >> 24) as usize]
            ^ t[3][(hi & 0xff) as usize]
            ^ t[2][((hi >> 8) & 0xff) as usize]
            ^ t[1][((hi >> 16) & 0xff) as usize]
            ^ t[0][(hi >> 24) as usize];
    }
    for &b in chunks.remainder() {
        c = CRC_TABLE[((c ^ b as u32) & 0xff) as usize] ^ (c >> 8);
    }
    c
}

/// A writer that checksums what passes through it.
pub(super) struct Checksummed<'a> {
    pub(super) out: &'a mut dyn io::Write,
    pub(super) crc: u32,
    pub(super) written: u64,
}

impl Checksummed<'_> {
    pub(super) fn put(&mut self, bytes: &[u8]) -> io::Result<()> {
        self.crc = crc32_update(self.crc, bytes);
        self.written += bytes.len() as u64;
        self.out.write_all(bytes)
    }
}
