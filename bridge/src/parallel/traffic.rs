//! Counting the bridge's own communication, per rank and per part of the step: [`Counted`] wraps any [`Comm`] and
//! counts every call it passes on, into the [`Traffic`] of the part that is running ([`enter`] sets it, and the
//! step's stopwatches set it with their timers). Only the bridge's messages: LAMMPS's own, `fix fluid/drag`'s
//! and OpenFOAM's go through other communicators and are not counted.
//!
//! How each call counts, for the calling rank, as [`super::MpiComm`] makes it (a [`super::ThreadComm`] is counted
//! the same, whatever it moves in memory):
//!
//! | call | messages | bytes sent | bytes received | collectives |
//! | --- | --- | --- | --- | --- |
//! | `exchange_faces` (k values a face) | one per processor patch | 8 k per processor face | the same | 0 (point-to-point) |
//! | `sum_many`, `max_many`, `sum_counts` of n values | 0 | 8 n | 8 n | 1 |
//! | `all_to_all_counts` | one per other rank | 4 per other rank (MPI's `int` counts) | the same | 1 |
//! | `all_to_all_bytes` | one per other rank with a non-empty block | the blocks to other ranks | the blocks from them | 1 |
//! | `all_gather_bytes` of b bytes | 2 per other rank (the length, then the part if b > 0) | (4 + b) per other rank | 4 per other rank and their parts | 2 |
//! | `gather_bytes_to_root` of b bytes | 1 on a rank other than 0 | b on a rank other than 0 | on rank 0, the others' parts | 0 (point-to-point) |
//! | `barrier` | 0 | 0 | 0 | 1 |
//!
//! A message is one block of data addressed to one other rank; what a rank keeps for itself (its own block of an
//! all-to-all) is no message. A reduction is counted as one collective with the rank's 8 n bytes each way: how MPI
//! combines them (a tree, a ring: about log2(ranks) messages of 8 n bytes) is the library's. On one rank nothing is
//! counted: [`super::SerialComm`] makes no MPI call.

use super::Comm;
use crate::mesh::MeshGraph;
use bytemuck::{Pod, Zeroable};
use std::cell::Cell;

/// The parts of a step the traffic is counted in: the coupling's timed parts, the writing at write times and the
/// particle table, and the rest (reporting the timing and the heap, the start).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Part {
    Routing = 0,
    Location = 1,
    Averaging = 2,
    Closures = 3,
    FixExchange = 4,
    Writing = 5,
    Other = 6,
}

pub const N_PARTS: usize = 7;
/// The parts' names, in the order of [`Part`] (the traffic file's column prefixes).
pub const PART_NAMES: [&str; N_PARTS] =
    ["routing", "location", "averaging", "closures", "fix_exchange", "writing", "other"];

/// One rank's counts in one part.
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Pod, Zeroable)]
pub struct Counts {
    /// point-to-point messages sent to other ranks
    pub messages: u64,
    /// bytes sent to other ranks, and received from them (B)
    pub bytes_sent: u64,
    pub bytes_received: u64,
    /// collective calls (every rank enters them together)
    pub collectives: u64,
}

impl Counts {
    fn plus(self, o: Counts) -> Counts {
        Counts {
            messages: self.messages + o.messages,
            bytes_sent: self.bytes_sent + o.bytes_sent,
            bytes_received: self.bytes_received + o.bytes_received,
            collectives: self.collectives + o.collectives,
        }
    }
}

/// One rank's counters, by part, and the part running now.
#[derive(Debug)]
pub struct Traffic {
    part: Cell<Part>,
    counts: [Cell<Counts>; N_PARTS],
}

impl Default for Traffic {
    fn default() -> Self {
        Traffic { part: Cell::new(Part::Other), counts: Default::default() }
    }
}

impl Traffic {
    /// The counts so far, by part.
    pub fn counts(&self) -> [Counts; N_PARTS] {
        std::array::from_fn(|p| self.counts[p].get())
    }
    /// The part the calls count to now.
    pub fn part(&self) -> Part {
        self.part.get()
    }
    fn add(&self, c: Counts) {
        let slot = &self.counts[self.part.get() as usize];
        slot.set(slot.get().plus(c));
    }
}

/// While it lives, the calls count to its part; dropped, to the part before.
#[must_use = "the part ends when this is dropped"]
pub struct InPart<'a> {
    traffic: Option<&'a Traffic>,
    before: Part,
}

/// Count `comm`'s calls to `part` until the returned guard is dropped (nothing if `comm` is not counted).
pub fn enter(comm: &dyn Comm, part: Part) -> InPart<'_> {
    let traffic = comm.traffic();
    let before = traffic.map_or(Part::Other, |t| t.part.replace(part));
    InPart { traffic, before }
}

impl Drop for InPart<'_> {
    fn drop(&mut self) {
        if let Some(t) = self.traffic {
            t.part.set(self.before);
        }
    }
}

/// A communicator whose calls are counted (see the module for how).
pub struct Counted<C> {
    inner: C,
    traffic: Traffic,
}

impl<C: Comm> Counted<C> {
    pub fn new(inner: C) -> Self {
        Counted { inner, traffic: Traffic::default() }
    }

    /// Count a call, if there are other ranks to talk to.
    fn count(&self, c: Counts) {
        if self.inner.size() > 1 {
            self.traffic.add(c);
        }
    }

    /// What this rank sends to and receives from the other ranks in blocks by rank.
    fn others(&self, by_rank: &[usize]) -> (u64, u64) {
        let me = self.inner.rank();
        let other = || by_rank.iter().enumerate().filter(|&(r, _)| r != me).map(|(_, &b)| b as u64);
        (other().filter(|&b| b > 0).count() as u64, other().sum())
    }
}

fn reduction(n: usize) -> Counts {
    let bytes = 8 * n as u64;
    Counts { messages: 0, bytes_sent: bytes, bytes_received: bytes, collectives: 1 }
}

impl<C: Comm> Comm for Counted<C> {
    fn rank(&self) -> usize {
        self.inner.rank()
    }
    fn size(&self) -> usize {
        self.inner.size()
    }
    fn traffic(&self) -> Option<&Traffic> {
        Some(&self.traffic)
    }

    fn exchange_faces(&self, mesh: &MeshGraph, k: usize, send: &[f64], recv: &mut [f64]) {
        self.inner.exchange_faces(mesh, k, send, recv);
        let bytes = (8 * k * mesh.n_processor_faces()) as u64;
        let messages = mesh.processor_patches().len() as u64;
        self.count(Counts { messages, bytes_sent: bytes, bytes_received: bytes, collectives: 0 });
    }
    fn sum_many(&self, local: &mut [f64]) {
        self.inner.sum_many(local);
        self.count(reduction(local.len()));
    }
    fn max_many(&self, local: &mut [f64]) {
        self.inner.max_many(local);
        self.count(reduction(local.len()));
    }
    fn sum_counts(&self, local: &mut [u64]) {
        self.inner.sum_counts(local);
        self.count(reduction(local.len()));
    }
    fn all_to_all_counts(&self, send_counts: &[usize]) -> Vec<usize> {
        let recv = self.inner.all_to_all_counts(send_counts);
        let others = (self.size() - 1) as u64;
        self.count(Counts { messages: others, bytes_sent: 4 * others, bytes_received: 4 * others, collectives: 1 });
        recv
    }
    fn all_to_all_bytes(&self, send: &[u8], send_counts: &[usize], recv: &mut [u8], recv_counts: &[usize]) {
        self.inner.all_to_all_bytes(send, send_counts, recv, recv_counts);
        let (messages, bytes_sent) = self.others(send_counts);
        let (_, bytes_received) = self.others(recv_counts);
        self.count(Counts { messages, bytes_sent, bytes_received, collectives: 1 });
    }
    fn all_gather_bytes(&self, mine: &[u8]) -> Vec<Vec<u8>> {
        let all = self.inner.all_gather_bytes(mine);
        let others = (self.size() - 1) as u64;
        let lengths: Vec<usize> = all.iter().map(|p| p.len()).collect();
        let (_, received) = self.others(&lengths);
        self.count(Counts {
            messages: others * (1 + u64::from(!mine.is_empty())),
            bytes_sent: others * (4 + mine.len() as u64),
            bytes_received: 4 * others + received,
            collectives: 2,
        });
        all
    }
    fn gather_bytes_to_root(&self, part: &[u8]) -> Option<Vec<Vec<u8>>> {
        let parts = self.inner.gather_bytes_to_root(part);
        let c = match &parts {
            Some(all) => Counts { bytes_received: all[1..].iter().map(|p| p.len() as u64).sum(), ..Counts::default() },
            None => Counts { messages: 1, bytes_sent: part.len() as u64, ..Counts::default() },
        };
        self.count(c);
        parts
    }
    fn barrier(&self) {
        self.inner.barrier();
        self.count(Counts { collectives: 1, ..Counts::default() });
    }
}

#[cfg(test)]
mod tests;
