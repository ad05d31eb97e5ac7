//! Exchange across processor faces, and global reductions, behind one trait, so that the averaging runs the same
//! way in a serial test, across threads standing in for ranks, and over MPI in production.
//!
//! Values are laid out `k` per processor face (k fields interleaved), face after face, patch after patch, in the
//! order of [`MeshGraph::processor_patches`](crate::mesh::MeshGraph::processor_patches): one message per patch
//! carries all k fields.

use crate::mesh::MeshGraph;
use mpi::topology::{Communicator, SimpleCommunicator};
use mpi::traits::*;
use std::collections::HashMap;
use std::sync::{Arc, Barrier, Mutex};

pub trait Halo {
    /// Send this rank's `k` values at each processor face; receive the neighbour's at each, in the same layout.
    fn exchange(&self, mesh: &MeshGraph, k: usize, send: &[f64], recv: &mut [f64]);
    /// Sum of `local` over all ranks.
    fn sum(&self, local: f64) -> f64;
    /// Sum each entry over all ranks, in place.
    fn sum_many(&self, local: &mut [f64]) {
        for v in local.iter_mut() {
            *v = self.sum(*v);
        }
    }
}

/// Tags the patches towards the same neighbour by their order (both sides list them in the same order).
fn patch_tags(mesh: &MeshGraph) -> Vec<i32> {
    let mut seen: HashMap<i32, i32> = HashMap::new();
    mesh.processor_patches()
        .iter()
        .map(|p| {
            let t = seen.entry(p.neighbour_rank).or_insert(0);
            *t += 1;
            *t - 1
        })
        .collect()
}

/// One rank, no processor faces.
pub struct SerialHalo;

impl Halo for SerialHalo {
    fn exchange(&self, mesh: &MeshGraph, _k: usize, _send: &[f64], _recv: &mut [f64]) {
        assert_eq!(mesh.n_processor_faces(), 0, "a serial halo cannot serve a mesh with processor faces");
    }
    fn sum(&self, local: f64) -> f64 {
        local
    }
}

/// Ranks as threads of one process (for tests of decomposed meshes without MPI).
pub struct ThreadHalo {
    rank: i32,
    hub: Arc<ThreadHub>,
}

struct ThreadHub {
    barrier: Barrier,
    mail: Mutex<HashMap<(i32, i32, i32), Vec<f64>>>,
    partial: Mutex<Vec<f64>>,
}

impl ThreadHalo {
    /// One halo per rank of a group of `n` threads.
    pub fn group(n: usize) -> Vec<ThreadHalo> {
        let hub = Arc::new(ThreadHub {
            barrier: Barrier::new(n),
            mail: Mutex::new(HashMap::new()),
            partial: Mutex::new(vec![0.0; n]),
        });
        (0..n as i32).map(|rank| ThreadHalo { rank, hub: hub.clone() }).collect()
    }
}

impl Halo for ThreadHalo {
    fn exchange(&self, mesh: &MeshGraph, k: usize, send: &[f64], recv: &mut [f64]) {
        let tags = patch_tags(mesh);
        let mut offset = 0;
        {
            let mut mail = self.hub.mail.lock().unwrap();
            for (p, tag) in mesh.processor_patches().iter().zip(&tags) {
                let n = k * p.faces.len();
                mail.insert((self.rank, p.neighbour_rank, *tag), send[offset..offset + n].to_vec());
                offset += n;
            }
        }
        self.hub.barrier.wait();
        offset = 0;
        {
            let mut mail = self.hub.mail.lock().unwrap();
            for (p, tag) in mesh.processor_patches().iter().zip(&tags) {
                let n = k * p.faces.len();
                let got = mail.remove(&(p.neighbour_rank, self.rank, *tag)).expect("the neighbour sent this patch");
                assert_eq!(got.len(), n, "patch sizes differ between rank {} and {}", self.rank, p.neighbour_rank);
                recv[offset..offset + n].copy_from_slice(&got);
                offset += n;
            }
        }
        self.hub.barrier.wait();
    }

    fn sum(&self, local: f64) -> f64 {
        self.hub.partial.lock().unwrap()[self.rank as usize] = local;
        self.hub.barrier.wait();
        // In rank order, so that every rank gets the same bits.
        let total = self.hub.partial.lock().unwrap().iter().sum();
        self.hub.barrier.wait();
        total
    }
}

/// Ranks of an MPI communicator.
pub struct MpiHalo {
    comm: SimpleCommunicator,
}

impl MpiHalo {
    pub fn new(comm: SimpleCommunicator) -> Self {
        MpiHalo { comm }
    }
}

impl Halo for MpiHalo {
    fn exchange(&self, mesh: &MeshGraph, k: usize, send: &[f64], recv: &mut [f64]) {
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

    fn sum(&self, local: f64) -> f64 {
        let mut total = 0.0;
        self.comm.all_reduce_into(&local, &mut total, mpi::collective::SystemOperation::sum());
        total
    }

    fn sum_many(&self, local: &mut [f64]) {
        let mine = local.to_vec();
        self.comm.all_reduce_into(&mine[..], local, mpi::collective::SystemOperation::sum());
    }
}
