//! The world of ranks on MPI (feature `mpi`, through rsmpi): `mpirun -n K swc synth …`. MPI is
//! initialised with `MPI_THREAD_SERIALIZED` (the pipeline runs on a worker thread with a large
//! stack, rayon's threads never call MPI, and one thread makes every call in turn).

use super::Comm;
use mpi::collective::SystemOperation;
use mpi::datatype::{Partition, PartitionMut};
use mpi::traits::*;

/// A message longer than this many elements is refused (MPI counts are C ints).
const MOST: usize = i32::MAX as usize;

/// The MPI world of this process.
pub struct Mpi {
    _universe: mpi::environment::Universe,
    world: mpi::topology::SimpleCommunicator,
}

impl Mpi {
    /// Initialises MPI (once per process), or `None` if it cannot be (already initialised, or
    /// the library refuses serialized threading).
    pub fn init() -> Option<Mpi> {
        let (universe, level) =
            mpi::initialize_with_threading(mpi::environment::Threading::Serialized)?;
        if level < mpi::environment::Threading::Serialized {
            return None;
        }
        let world = universe.world();
        Some(Mpi {
            _universe: universe,
            world,
        })
    }

    /// Ends every rank of the world with exit code `code` (after this rank's error was
    /// reported): the other ranks may be waiting for this one in a collective.
    pub fn abort(&self, code: i32) -> ! {
        self.world.abort(code)
    }
}

fn count(n: usize) -> i32 {
    assert!(
        n <= MOST,
        "distributed: a message of more than 2³¹ − 1 elements"
    );
    n as i32
}

impl Comm for Mpi {
    fn rank(&self) -> usize {
        self.world.rank() as usize
    }

    fn size(&self) -> usize {
        self.world.size() as usize
    }

    fn exchange(&self, out: Vec<Vec<u64>>) -> Vec<u64> {
        let k = self.size();
        assert_eq!(out.len(), k, "exchange: one list per rank");
        let send_counts: Vec<i32> = out.iter().map(|l| count(l.len())).collect();
        let mut recv_counts = vec![0i32; k];
        self.world
            .all_to_all_into(&send_counts[..], &mut recv_counts[..]);
        let displs = |counts: &[i32]| -> Vec<i32> {
            let mut d = Vec::with_capacity(counts.len());
            let mut at = 0usize;
            for &c in counts {
                d.push(count(at));
                at += c as usize;
            }
            count(at);
            d
        };
        let (sd, rd) = (displs(&send_counts), displs(&recv_counts));
        let send: Vec<u64> = out.concat();
        drop(out);
        let mut recv = vec![0u64; recv_counts.iter().map(|&c| c as usize).sum()];
        {
            let s = Partition::new(&send[..], &send_counts[..], &sd[..]);
            let mut r = PartitionMut::new(&mut recv[..], &recv_counts[..], &rd[..]);
            self.world.all_to_all_varcount_into(&s, &mut r);
        }
        recv
    }

    fn sum(&self, values: &[u64]) -> Vec<u64> {
        let mut total = vec![0u64; values.len()];
        self.world
            .all_reduce_into(values, &mut total[..], SystemOperation::sum());
        total
    }

    fn send(&self, to: usize, bytes: &[u8]) {
        count(bytes.len());
        self.world.process_at_rank(to as i32).send(bytes);
    }

    fn recv(&self, from: usize) -> Vec<u8> {
        self.world
            .process_at_rank(from as i32)
            .receive_vec::<u8>()
            .0
    }
}
