//! Large working buffers, allocated so that the kernel maps each page once.
//!
//! `vec![0; n]` asks the allocator for zeroed memory, which for a large buffer is a fresh
//! mapping whose pages are not yet backed. When such a buffer is *read* before it is written
//! (a counter incremented, a flag tested, a mask or-ed into), each page is first mapped to the
//! shared zero page and then, on the first write, copied: a second fault, and in a
//! multithreaded process a TLB shootdown on every other core. Measured on `swc synth
//! specs/boost.sw`, that path was 9 % of the run. [`zeroed`] writes the zeros itself, so every
//! page takes one write fault and nothing else.

/// A vector of `n` copies of `value`, every page written once before it is returned.
pub fn filled<T: Copy>(n: usize, value: T) -> Vec<T> {
    let mut v = Vec::with_capacity(n);
    v.resize(n, value);
    v
}

/// A vector of `n` zeros (`T::default()`), written, not lazily mapped: see the module docs.
pub fn zeroed<T: Copy + Default>(n: usize) -> Vec<T> {
    filled(n, T::default())
}

#[cfg(test)]
mod tests {
    #[test]
    fn filled_and_zeroed_have_the_values() {
        assert_eq!(super::zeroed::<u32>(5), vec![0; 5]);
        assert_eq!(super::filled(3, 7u8), vec![7, 7, 7]);
        assert!(super::zeroed::<bool>(0).is_empty());
    }
}
