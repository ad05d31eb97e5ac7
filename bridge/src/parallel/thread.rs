//! Ranks as threads of one process, for unit tests of decomposed meshes and of the routing without MPI.

use super::{block_starts, patch_tags, Comm};
use crate::mesh::MeshGraph;
use std::collections::HashMap;
use std::sync::{Arc, Barrier, Mutex};

/// One rank of a group of threads; each thread holds its own.
pub struct ThreadComm {
    rank: usize,
    hub: Arc<Hub>,
}

/// What the threads of a group share: a barrier, and the messages in flight, keyed by (from, to, tag).
struct Hub {
    size: usize,
    barrier: Barrier,
    faces: Mutex<HashMap<(usize, usize, i32), Vec<f64>>>,
    bytes: Mutex<HashMap<(usize, usize), Vec<u8>>>,
    partial: Mutex<Vec<Vec<f64>>>,
}

impl ThreadComm {
    /// One communicator per rank of a group of `n` threads.
    pub fn group(n: usize) -> Vec<ThreadComm> {
        let hub = Arc::new(Hub {
            size: n,
            barrier: Barrier::new(n),
            faces: Mutex::new(HashMap::new()),
            bytes: Mutex::new(HashMap::new()),
            partial: Mutex::new(vec![Vec::new(); n]),
        });
        (0..n).map(|rank| ThreadComm { rank, hub: hub.clone() }).collect()
    }

    /// Post `send[r]` to each rank r, then collect what each rank posted to this one.
    fn post_and_collect(&self, send: impl Fn(usize) -> Vec<u8>) -> Vec<Vec<u8>> {
        let n = self.hub.size;
        {
            let mut mail = self.hub.bytes.lock().unwrap();
            for to in 0..n {
                mail.insert((self.rank, to), send(to));
            }
        }
        self.hub.barrier.wait();
        let got = {
            let mut mail = self.hub.bytes.lock().unwrap();
            (0..n).map(|from| mail.remove(&(from, self.rank)).expect("every rank posted")).collect()
        };
        self.hub.barrier.wait();
        got
    }

    /// Reduce each entry over the ranks, in rank order, so that every rank gets the same bits.
    fn reduce(&self, local: &mut [f64], op: fn(f64, f64) -> f64) {
        self.hub.partial.lock().unwrap()[self.rank] = local.to_vec();
        self.hub.barrier.wait();
        {
            let partial = self.hub.partial.lock().unwrap();
            for (k, v) in local.iter_mut().enumerate() {
                *v = partial.iter().map(|p| p[k]).reduce(op).expect("at least one rank");
            }
        }
        self.hub.barrier.wait();
    }
}

impl Comm for ThreadComm {
    fn rank(&self) -> usize {
        self.rank
    }
    fn size(&self) -> usize {
        self.hub.size
    }

    fn exchange_faces(&self, mesh: &MeshGraph, k: usize, send: &[f64], recv: &mut [f64]) {
        let tags = patch_tags(mesh);
        let mut offset = 0;
        {
            let mut mail = self.hub.faces.lock().unwrap();
            for (p, tag) in mesh.processor_patches().iter().zip(&tags) {
                let n = k * p.faces.len();
                mail.insert((self.rank, p.neighbour_rank as usize, *tag), send[offset..offset + n].to_vec());
                offset += n;
            }
        }
        self.hub.barrier.wait();
        offset = 0;
        {
            let mut mail = self.hub.faces.lock().unwrap();
            for (p, tag) in mesh.processor_patches().iter().zip(&tags) {
                let n = k * p.faces.len();
                let from = p.neighbour_rank as usize;
                let got = mail.remove(&(from, self.rank, *tag)).expect("the neighbour sent this patch");
                assert_eq!(got.len(), n, "patch sizes differ between rank {} and {from}", self.rank);
                recv[offset..offset + n].copy_from_slice(&got);
                offset += n;
            }
        }
        self.hub.barrier.wait();
    }

    fn sum_many(&self, local: &mut [f64]) {
        self.reduce(local, |a, b| a + b);
    }
    fn max_many(&self, local: &mut [f64]) {
        self.reduce(local, f64::max);
    }
    fn sum_counts(&self, local: &mut [u64]) {
        // Counts below 2^53 are exact as f64.
        let mut as_f64: Vec<f64> = local.iter().map(|&c| c as f64).collect();
        self.sum_many(&mut as_f64);
        local.iter_mut().zip(as_f64).for_each(|(c, s)| *c = s as u64);
    }
    fn all_to_all_counts(&self, send_counts: &[usize]) -> Vec<usize> {
        let got = self.post_and_collect(|to| send_counts[to].to_le_bytes().to_vec());
        got.iter().map(|b| usize::from_le_bytes(b[..].try_into().expect("one count"))).collect()
    }
    fn all_to_all_bytes(&self, send: &[u8], send_counts: &[usize], recv: &mut [u8], _recv_counts: &[usize]) {
        let starts = block_starts(send_counts.iter().copied());
        let got = self.post_and_collect(|to| send[starts[to]..starts[to] + send_counts[to]].to_vec());
        recv.copy_from_slice(&got.concat());
    }
    fn all_gather_bytes(&self, mine: &[u8]) -> Vec<Vec<u8>> {
        self.post_and_collect(|_| mine.to_vec())
    }
    fn gather_bytes_to_root(&self, part: &[u8]) -> Option<Vec<Vec<u8>>> {
        let all = self.post_and_collect(|_| part.to_vec());
        (self.rank == 0).then_some(all)
    }
    fn barrier(&self) {
        self.hub.barrier.wait();
    }
}
