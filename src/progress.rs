//! How far a long stage has got: a counter the stages advance and the CLI's progress bar reads
//! from another thread (`swc synth` on a terminal). A leaf: it knows nothing of what is counted.

use std::sync::Mutex;
use std::sync::atomic::{AtomicU64, Ordering};

/// The current phase's name, the work done and the work it will take (0: not known, a count
/// without an end).
#[derive(Debug, Default)]
pub struct Meter {
    phase: Mutex<&'static str>,
    done: AtomicU64,
    total: AtomicU64,
}

impl Meter {
    /// Starts a phase of `total` units (0 if unknown).
    pub fn start(&self, phase: &'static str, total: u64) {
        if let Ok(mut p) = self.phase.lock() {
            *p = phase;
        }
        self.done.store(0, Ordering::Relaxed);
        self.total.store(total, Ordering::Relaxed);
    }

    /// `n` more units done.
    #[inline]
    pub fn add(&self, n: u64) {
        self.done.fetch_add(n, Ordering::Relaxed);
    }

    /// (phase, done, total).
    pub fn read(&self) -> (&'static str, u64, u64) {
        let phase = self.phase.lock().map(|p| *p).unwrap_or("");
        (
            phase,
            self.done.load(Ordering::Relaxed),
            self.total.load(Ordering::Relaxed),
        )
    }
}

#[cfg(test)]
mod tests {
    #[test]
    fn counts_per_phase() {
        let m = super::Meter::default();
        m.start("sweep", 10);
        m.add(3);
        m.add(4);
        assert_eq!(m.read(), ("sweep", 7, 10));
        m.start("worklist", 0);
        assert_eq!(m.read(), ("worklist", 0, 0));
    }
}
