//! The ranks of an MPI communicator.

use super::{patch_tags, Comm};
use crate::mesh::MeshGraph;
use mpi::collective::SystemOperation;
use mpi::datatype::{Partition, PartitionMut};
use mpi::topology::SimpleCommunicator;
use mpi::traits::*;

/// The solver's ranks over MPI.
pub struct MpiComm {
    comm: SimpleCommunicator,
}

impl MpiComm {
    /// The ranks of `comm` (a duplicate of the solver's, so that the bridge's messages never meet its own).
    pub fn new(comm: SimpleCommunicator) -> Self {
        MpiComm { comm }
    }
}

/// Displacements of consecutive blocks of the given sizes.
fn offsets(counts: &[i32]) -> Vec<i32> {
    counts.iter().scan(0, |acc, c| Some(std::mem::replace(acc, *acc + c))).collect()
}

/// A block's size as MPI counts it.
fn block(bytes: usize) -> i32 {
    i32::try_from(bytes).expect("a message block under 2 GiB: more grains per rank than the coupling can route")
}

/// Blocks of `flat` of the given sizes, in order.
fn split(flat: &[u8], counts: &[i32]) -> Vec<Vec<u8>> {
    let mut start = 0;
    counts
        .iter()
        .map(|&c| {
            let block = flat[start..start + c as usize].to_vec();
            start += c as usize;
            block
        })
        .collect()
}

impl Comm for MpiComm {
    fn rank(&self) -> usize {
        self.comm.rank() as usize
    }
    fn size(&self) -> usize {
        self.comm.size() as usize
    }

    fn exchange_faces(&self, mesh: &MeshGraph, k: usize, send: &[f64], recv: &mut [f64]) {
        let tags = patch_tags(mesh);
        mpi::request::scope(|scope| {
            let mut pending = Vec::new();
            let mut rest_recv: &mut [f64] = recv;
            let mut rest_send: &[f64] = send;
            for (p, tag) in mesh.processor_patches().iter().zip(&tags) {
                let n = k * p.faces.len();
                let (r, rr) = std::mem::take(&mut rest_recv).split_at_mut(n);
                let (s, rs) = rest_send.split_at(n);
                rest_recv = rr;
                rest_send = rs;
                let peer = self.comm.process_at_rank(p.neighbour_rank);
                pending.push(mpi::request::WaitGuard::from(peer.immediate_receive_into_with_tag(scope, r, *tag)));
                pending.push(mpi::request::WaitGuard::from(peer.immediate_send_with_tag(scope, s, *tag)));
            }
            drop(pending);
        });
    }

    fn sum_many(&self, local: &mut [f64]) {
        let mine = local.to_vec();
        self.comm.all_reduce_into(&mine[..], local, SystemOperation::sum());
    }
    fn max_many(&self, local: &mut [f64]) {
        let mine = local.to_vec();
        self.comm.all_reduce_into(&mine[..], local, SystemOperation::max());
    }
    fn sum_counts(&self, local: &mut [u64]) {
        let mine = local.to_vec();
        self.comm.all_reduce_into(&mine[..], local, SystemOperation::sum());
    }

    fn all_to_all_counts(&self, send_counts: &[usize]) -> Vec<usize> {
        let send: Vec<i32> = send_counts.iter().map(|&c| block(c)).collect();
        let mut recv = vec![0i32; self.size()];
        self.comm.all_to_all_into(&send[..], &mut recv[..]);
        recv.into_iter().map(|c| c as usize).collect()
    }

    fn all_to_all_bytes(&self, send: &[u8], send_counts: &[usize], recv: &mut [u8], recv_counts: &[usize]) {
        let send_counts: Vec<i32> = send_counts.iter().map(|&c| block(c)).collect();
        let recv_counts: Vec<i32> = recv_counts.iter().map(|&c| block(c)).collect();
        let (send_displs, recv_displs) = (offsets(&send_counts), offsets(&recv_counts));
        // Empty buffers are replaced by a real one: Open MPI rejects the dangling pointer of an empty slice.
        let (pad_send, mut pad_recv) = ([0u8; 1], [0u8; 1]);
        let send: &[u8] = if send.is_empty() { &pad_send[..0] } else { send };
        let recv: &mut [u8] = if recv.is_empty() { &mut pad_recv[..0] } else { recv };
        let sent = Partition::new(send, &send_counts[..], &send_displs[..]);
        let mut received = PartitionMut::new(recv, &recv_counts[..], &recv_displs[..]);
        self.comm.all_to_all_varcount_into(&sent, &mut received);
    }

    fn all_gather_bytes(&self, mine: &[u8]) -> Vec<Vec<u8>> {
        let mut counts = vec![0i32; self.size()];
        self.comm.all_gather_into(&(mine.len() as i32), &mut counts[..]);
        let displs = offsets(&counts);
        let total: usize = counts.iter().map(|&c| c as usize).sum();
        let mut all = vec![0u8; total.max(1)];
        // An empty part is sent from a real buffer: Open MPI rejects the dangling pointer of an empty slice.
        let pad = [0u8; 1];
        let sent: &[u8] = if mine.is_empty() { &pad[..0] } else { mine };
        {
            let mut received = PartitionMut::new(&mut all[..], &counts[..], &displs[..]);
            self.comm.all_gather_varcount_into(sent, &mut received);
        }
        split(&all, &counts)
    }

    fn gather_bytes_to_root(&self, part: &[u8]) -> Option<Vec<Vec<u8>>> {
        if self.comm.rank() != 0 {
            self.comm.process_at_rank(0).send(part);
            return None;
        }
        let mut parts = vec![part.to_vec()];
        // Point-to-point messages from one rank keep their order, so successive gathers pair up.
        parts.extend((1..self.comm.size()).map(|r| self.comm.process_at_rank(r).receive_vec::<u8>().0));
        Some(parts)
    }

    fn barrier(&self) {
        self.comm.barrier();
    }
}
