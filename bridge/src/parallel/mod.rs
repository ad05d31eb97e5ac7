//! Communication between the solver's ranks, behind one trait: exchanges across processor faces, global sums and
//! maxima, all-to-all exchanges of typed records, and gathers. Three implementations: [`SerialComm`] (one rank, no
//! MPI calls at all: the smoothing's reductions would dominate a small mesh otherwise), [`ThreadComm`] (ranks as
//! threads of one process, so that routing and averaging on decomposed meshes are unit-tested without MPI) and
//! [`MpiComm`] (production).
//!
//! Every exchange of records is sized by counts: no rank ever holds more than the records sent to it or by it.
//! Records are plain old data ([`bytemuck::Pod`]): each message is one typed record per particle, sent as bytes.
//!
//! [`Counted`] wraps a communicator and counts its messages, bytes and collectives per part of the step
//! ([`traffic`]).

mod mpi_comm;
mod rank_boxes;
mod serial;
mod thread;
pub mod traffic;

pub use mpi_comm::MpiComm;
pub use rank_boxes::RankBoxes;
pub use serial::SerialComm;
pub use thread::ThreadComm;
pub use traffic::{Counted, Part, Traffic};

use crate::mesh::MeshGraph;
use bytemuck::Pod;

/// The ranks of one run. Every method is collective: all ranks call it, in the same order.
pub trait Comm {
    /// This rank, from 0.
    fn rank(&self) -> usize;
    /// The number of ranks.
    fn size(&self) -> usize;
    /// Send this rank's `k` values at each processor face; receive the neighbour's at each, in the same layout:
    /// `k` per face (k fields interleaved), face after face, patch after patch, in the order of
    /// [`MeshGraph::processor_patches`]. One message per patch carries all k fields.
    fn exchange_faces(&self, mesh: &MeshGraph, k: usize, send: &[f64], recv: &mut [f64]);
    /// Sum each entry over all ranks, in place; every rank gets the same bits.
    fn sum_many(&self, local: &mut [f64]);
    /// The largest of each entry over all ranks, in place.
    fn max_many(&self, local: &mut [f64]);
    /// Sum each count over all ranks, in place.
    fn sum_counts(&self, local: &mut [u64]);
    /// The byte counts each rank will send to this one in an all-to-all, given this rank's to each (`send_counts[r]`
    /// to rank r).
    fn all_to_all_counts(&self, send_counts: &[usize]) -> Vec<usize>;
    /// Send the consecutive blocks of `send`, `send_counts[r]` bytes to rank r, and receive each rank's block into
    /// the consecutive blocks of `recv`, `recv_counts[r]` bytes from rank r (as [`Comm::all_to_all_counts`] gave).
    fn all_to_all_bytes(&self, send: &[u8], send_counts: &[usize], recv: &mut [u8], recv_counts: &[usize]);
    /// Every rank's `mine`, by rank, on every rank.
    fn all_gather_bytes(&self, mine: &[u8]) -> Vec<Vec<u8>>;
    /// Every rank's `part` on rank 0, which receives them in turn (so that it holds them all only when it must):
    /// by rank on rank 0, None on the others.
    fn gather_bytes_to_root(&self, part: &[u8]) -> Option<Vec<Vec<u8>>>;
    /// Wait for every rank.
    fn barrier(&self);
    /// This rank's counters of the calls, if they are counted ([`Counted`]).
    fn traffic(&self) -> Option<&Traffic> {
        None
    }

    /// The sum of `local` over all ranks.
    fn sum(&self, local: f64) -> f64 {
        let mut v = [local];
        self.sum_many(&mut v);
        v[0]
    }
    /// The largest `local` over all ranks.
    fn max(&self, local: f64) -> f64 {
        let mut v = [local];
        self.max_many(&mut v);
        v[0]
    }
}

fn records<T: Pod>(bytes: &[u8]) -> Vec<T> {
    bytemuck::pod_collect_to_vec(bytes)
}

/// Records received from every rank, in one buffer: `[r]` is what rank r sent.
pub struct ByRank<T> {
    data: Vec<T>,
    /// where each rank's records start in `data`, and the end
    start: Vec<usize>,
}

impl<T> ByRank<T> {
    /// Each rank's records, in rank order.
    pub fn iter(&self) -> impl Iterator<Item = &[T]> {
        self.start.windows(2).map(|w| &self.data[w[0]..w[1]])
    }
}

impl<T> std::ops::Index<usize> for ByRank<T> {
    type Output = [T];
    fn index(&self, rank: usize) -> &[T] {
        &self.data[self.start[rank]..self.start[rank + 1]]
    }
}

/// Send the records `send[r]` to rank r; return the records every rank sent to this one, by source rank. The
/// records go into MPI's buffers and come out into the returned one without other copies.
pub fn all_to_all<T: Pod>(comm: &dyn Comm, send: &[Vec<T>]) -> ByRank<T> {
    debug_assert_eq!(send.len(), comm.size());
    let size = std::mem::size_of::<T>();
    let send_counts: Vec<usize> = send.iter().map(|s| s.len() * size).collect();
    let recv_counts = comm.all_to_all_counts(&send_counts);
    let flat = send.concat();
    let mut data = vec![T::zeroed(); recv_counts.iter().sum::<usize>() / size];
    comm.all_to_all_bytes(bytemuck::cast_slice(&flat), &send_counts, bytemuck::cast_slice_mut(&mut data), &recv_counts);
    let start = block_starts(recv_counts.iter().map(|c| c / size));
    ByRank { data, start }
}

/// Every rank's records `mine`, by rank, on every rank.
pub fn all_gather<T: Pod>(comm: &dyn Comm, mine: &[T]) -> Vec<Vec<T>> {
    comm.all_gather_bytes(bytemuck::cast_slice(mine)).iter().map(|b| records(b)).collect()
}

/// Every rank's records `part` on rank 0, by rank (see [`Comm::gather_bytes_to_root`]); None on the others.
pub fn gather_to_root<T: Pod>(comm: &dyn Comm, part: &[T]) -> Option<Vec<Vec<T>>> {
    comm.gather_bytes_to_root(bytemuck::cast_slice(part)).map(|parts| parts.iter().map(|b| records(b)).collect())
}

/// Where consecutive blocks of the given sizes start, and where the last ends (one more entry than blocks).
fn block_starts(sizes: impl Iterator<Item = usize>) -> Vec<usize> {
    std::iter::once(0)
        .chain(sizes.scan(0, |end, n| {
            *end += n;
            Some(*end)
        }))
        .collect()
}

/// Tags the patches towards the same neighbour by their order (both sides list them in the same order).
fn patch_tags(mesh: &MeshGraph) -> Vec<i32> {
    let mut seen = std::collections::HashMap::new();
    mesh.processor_patches()
        .iter()
        .map(|p| {
            let t = seen.entry(p.neighbour_rank).or_insert(0);
            *t += 1;
            *t - 1
        })
        .collect()
}
