//! A world of ranks in one process: one thread per rank, messages over channels. The same
//! [`super::Comm`] as MPI's, so the distributed game and write run in the default build's tests
//! (any number of ranks, any slabs) without an MPI installation; `mpirun` runs them for real.

use super::Comm;
use std::sync::Mutex;
use std::sync::mpsc::{Receiver, Sender, channel};

enum Message {
    Words(Vec<u64>),
    Bytes(Vec<u8>),
}

/// One rank's end of a world of [`Local`] ranks.
pub struct Local {
    rank: usize,
    /// `to[j]`: the channel to rank j.
    to: Vec<Sender<Message>>,
    /// `from[j]`: the channel from rank j (a mutex only to make the rank `Sync`).
    from: Vec<Mutex<Receiver<Message>>>,
}

impl Local {
    /// A world of `ranks` ranks: rank r's end is the r-th.
    pub fn world(ranks: usize) -> Vec<Local> {
        let mut senders: Vec<Vec<Option<Sender<Message>>>> = (0..ranks)
            .map(|_| (0..ranks).map(|_| None).collect())
            .collect();
        let mut receivers: Vec<Vec<Option<Receiver<Message>>>> = (0..ranks)
            .map(|_| (0..ranks).map(|_| None).collect())
            .collect();
        for i in 0..ranks {
            for j in 0..ranks {
                let (s, r) = channel();
                senders[i][j] = Some(s);
                receivers[j][i] = Some(r);
            }
        }
        senders
            .into_iter()
            .zip(receivers)
            .enumerate()
            .map(|(rank, (to, from))| Local {
                rank,
                to: to.into_iter().map(Option::unwrap).collect(),
                from: from.into_iter().map(|r| Mutex::new(r.unwrap())).collect(),
            })
            .collect()
    }

    /// Runs `f` on every rank of a world of `ranks`, one thread each; the results by rank.
    pub fn run<T: Send>(ranks: usize, f: impl Fn(&Local) -> T + Sync) -> Vec<T> {
        let world = Local::world(ranks);
        std::thread::scope(|scope| {
            let handles: Vec<_> = world
                .iter()
                .map(|c| {
                    let f = &f;
                    std::thread::Builder::new()
                        .stack_size(64 << 20)
                        .spawn_scoped(scope, move || f(c))
                        .expect("spawning a rank's thread")
                })
                .collect();
            handles
                .into_iter()
                .map(|h| h.join().unwrap_or_else(|p| std::panic::resume_unwind(p)))
                .collect()
        })
    }

    fn take(&self, from: usize) -> Message {
        self.from[from]
            .lock()
            .expect("a rank's channel")
            .recv()
            .expect("a rank of the local world ended early")
    }

    fn words(&self, from: usize) -> Vec<u64> {
        match self.take(from) {
            Message::Words(w) => w,
            Message::Bytes(_) => panic!("local world: bytes where words were expected"),
        }
    }
}

impl Comm for Local {
    fn rank(&self) -> usize {
        self.rank
    }

    fn size(&self) -> usize {
        self.to.len()
    }

    fn exchange(&self, out: Vec<Vec<u64>>) -> Vec<u64> {
        assert_eq!(out.len(), self.size(), "exchange: one list per rank");
        for (j, list) in out.into_iter().enumerate() {
            let _ = self.to[j].send(Message::Words(list));
        }
        (0..self.size()).flat_map(|j| self.words(j)).collect()
    }

    fn sum(&self, values: &[u64]) -> Vec<u64> {
        for j in 0..self.size() {
            let _ = self.to[j].send(Message::Words(values.to_vec()));
        }
        let mut total = vec![0u64; values.len()];
        for j in 0..self.size() {
            for (t, v) in total.iter_mut().zip(self.words(j)) {
                *t += v;
            }
        }
        total
    }

    fn send(&self, to: usize, bytes: &[u8]) {
        let _ = self.to[to].send(Message::Bytes(bytes.to_vec()));
    }

    fn recv(&self, from: usize) -> Vec<u8> {
        match self.take(from) {
            Message::Bytes(b) => b,
            Message::Words(_) => panic!("local world: words where bytes were expected"),
        }
    }
}
