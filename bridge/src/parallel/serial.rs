//! One rank: every collective is the identity, and no MPI call is made.

use super::Comm;
use crate::mesh::MeshGraph;

/// The only rank of a serial run.
pub struct SerialComm;

impl Comm for SerialComm {
    fn rank(&self) -> usize {
        0
    }
    fn size(&self) -> usize {
        1
    }
    fn exchange_faces(&self, mesh: &MeshGraph, _k: usize, _send: &[f64], _recv: &mut [f64]) {
        assert_eq!(mesh.n_processor_faces(), 0, "a serial run cannot serve a mesh with processor faces");
    }
    fn sum_many(&self, _local: &mut [f64]) {}
    fn max_many(&self, _local: &mut [f64]) {}
    fn sum_counts(&self, _local: &mut [u64]) {}
    fn all_to_all_counts(&self, send_counts: &[usize]) -> Vec<usize> {
        send_counts.to_vec()
    }
    fn all_to_all_bytes(&self, send: &[u8], _send_counts: &[usize], recv: &mut [u8], _recv_counts: &[usize]) {
        recv.copy_from_slice(send);
    }
    fn all_gather_bytes(&self, mine: &[u8]) -> Vec<Vec<u8>> {
        vec![mine.to_vec()]
    }
    fn gather_bytes_to_root(&self, part: &[u8]) -> Option<Vec<Vec<u8>>> {
        Some(vec![part.to_vec()])
    }
    fn barrier(&self) {}
}
