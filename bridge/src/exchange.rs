//! Moving particle records between ranks: LAMMPS's owner rank of each particle and the OpenFOAM rank whose part of
//! the mesh holds it. The two codes decompose space independently, so every coupling step routes each particle
//! to the fluid ranks whose part of the mesh may hold it, and the forces back. Every exchange is an all-to-all
//! sized by counts: no rank ever holds more than the records sent to it or by it.

use crate::error::{BridgeError, Result};
use mpi::datatype::{Partition, PartitionMut};
use mpi::topology::SimpleCommunicator;
use mpi::traits::*;

/// Send `send[r]` to rank r; return what every rank sent to this one, by source rank.
pub fn all_to_all<T>(comm: &SimpleCommunicator, send: &[Vec<T>]) -> Vec<Vec<T>>
where
    T: Equivalence + Copy + Default,
{
    let size = comm.size() as usize;
    debug_assert_eq!(send.len(), size);
    let send_counts: Vec<i32> = send.iter().map(|s| s.len() as i32).collect();
    let mut recv_counts = vec![0i32; size];
    comm.all_to_all_into(&send_counts[..], &mut recv_counts[..]);
    let offsets = |counts: &[i32]| -> Vec<i32> {
        counts.iter().scan(0, |acc, c| Some(std::mem::replace(acc, *acc + c))).collect()
    };
    let (send_displs, recv_displs) = (offsets(&send_counts), offsets(&recv_counts));
    // Empty buffers get one unused element: Open MPI rejects the dangling pointer of an empty Vec.
    let mut flat: Vec<T> = send.iter().flatten().copied().collect();
    if flat.is_empty() {
        flat.push(T::default());
    }
    let total: usize = recv_counts.iter().map(|&c| c as usize).sum();
    let mut recv = vec![T::default(); total.max(1)];
    {
        let sent = Partition::new(&flat[..], &send_counts[..], &send_displs[..]);
        let mut received = PartitionMut::new(&mut recv[..], &recv_counts[..], &recv_displs[..]);
        comm.all_to_all_varcount_into(&sent, &mut received);
    }
    (0..size)
        .map(|r| {
            let start = recv_displs[r] as usize;
            recv[start..start + recv_counts[r] as usize].to_vec()
        })
        .collect()
}

/// Send `part` to rank 0, which receives every rank's in turn (so that it holds them all only when it must):
/// rank 0 gets the parts by rank, the others None. Point-to-point messages from one rank keep their order, so
/// successive calls pair up.
pub fn gather_to_root<T>(comm: &SimpleCommunicator, part: Vec<T>) -> Option<Vec<Vec<T>>>
where
    T: Equivalence,
{
    if comm.rank() != 0 {
        comm.process_at_rank(0).send(&part[..]);
        return None;
    }
    let mut parts = vec![part];
    parts.extend((1..comm.size()).map(|r| comm.process_at_rank(r).receive_vec::<T>().0));
    Some(parts)
}

/// An axis-aligned box, lower and upper corners (m).
pub type Bounds = [[f64; 3]; 2];

/// The bounding box of a set of points; empty (lower > upper) for none.
pub fn bounds_of(points: &[[f64; 3]]) -> Bounds {
    let mut b = [[f64::INFINITY; 3], [f64::NEG_INFINITY; 3]];
    for p in points {
        for d in 0..3 {
            b[0][d] = b[0][d].min(p[d]);
            b[1][d] = b[1][d].max(p[d]);
        }
    }
    b
}

/// Which fluid ranks may hold a point: those whose part of the mesh has a bounding box containing it. A box is
/// widened by 1e-9 of the whole mesh's size, so that a point on a rank's border goes to both sides, and the cell
/// location there decides.
pub struct RankBoxes {
    boxes: Vec<Bounds>,
}

impl RankBoxes {
    /// Every rank's box, from each rank's own (collective).
    pub fn gather(comm: &SimpleCommunicator, own: Bounds) -> Self {
        let size = comm.size() as usize;
        let mine = [own[0][0], own[0][1], own[0][2], own[1][0], own[1][1], own[1][2]];
        let mut all = vec![0.0f64; 6 * size];
        comm.all_gather_into(&mine[..], &mut all[..]);
        Self::new(all.chunks_exact(6).map(|c| [[c[0], c[1], c[2]], [c[3], c[4], c[5]]]).collect())
    }

    pub fn new(mut boxes: Vec<Bounds>) -> Self {
        let mut whole = [[f64::INFINITY; 3], [f64::NEG_INFINITY; 3]];
        for b in boxes.iter().filter(|b| b[0][0] <= b[1][0]) {
            for d in 0..3 {
                whole[0][d] = whole[0][d].min(b[0][d]);
                whole[1][d] = whole[1][d].max(b[1][d]);
            }
        }
        let size = (0..3).map(|d| whole[1][d] - whole[0][d]).fold(0.0, f64::max);
        let pad = if size.is_finite() { 1e-9 * size } else { 0.0 };
        for b in boxes.iter_mut() {
            b[0] = b[0].map(|x| x - pad);
            b[1] = b[1].map(|x| x + pad);
        }
        RankBoxes { boxes }
    }

    /// The ranks whose box contains `p`, in ascending order, into `out`.
    pub fn candidates(&self, p: [f64; 3], out: &mut Vec<usize>) {
        out.clear();
        for (r, b) in self.boxes.iter().enumerate() {
            if (0..3).all(|d| p[d] >= b[0][d] && p[d] <= b[1][d]) {
                out.push(r);
            }
        }
    }
}

/// LAMMPS's simulation box: its corners (m) and which directions are periodic.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SimulationBox {
    pub lo: [f64; 3],
    pub hi: [f64; 3],
    pub periodic: [bool; 3],
}

impl SimulationBox {
    /// A position mapped into the box along its periodic directions. LAMMPS remaps its atoms only when it
    /// rebuilds its neighbour lists, so between rebuilds an atom may sit just outside a periodic box.
    pub fn wrap(&self, mut x: [f64; 3]) -> [f64; 3] {
        for d in 0..3 {
            if self.periodic[d] {
                let length = self.hi[d] - self.lo[d];
                let mut s = (x[d] - self.lo[d]).rem_euclid(length);
                if s >= length {
                    s -= length; // rem_euclid of a tiny negative number rounds to the length itself
                }
                x[d] = self.lo[d] + s;
            }
        }
        x
    }

    /// The shortest vector from `b` to `a` across the periodic directions.
    pub fn minimum_image(&self, a: [f64; 3], b: [f64; 3]) -> [f64; 3] {
        std::array::from_fn(|d| {
            let mut r = a[d] - b[d];
            if self.periodic[d] {
                let length = self.hi[d] - self.lo[d];
                r -= length * (r / length).round();
            }
            r
        })
    }
}

/// The check the routing makes at every step: as many particles coupled on the fluid ranks as LAMMPS holds.
pub fn check_count(step: u64, lammps_total: u64, lammps_owned: u64, coupled: u64) -> Result<()> {
    if lammps_total != lammps_owned || lammps_owned != coupled {
        return Err(BridgeError::usage(format!(
            "CFD step {step}: particle count mismatch: LAMMPS has {lammps_total} atoms, its ranks own {lammps_owned}, \
             and the fluid ranks coupled {coupled} (a particle was lost or counted twice)"
        )));
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn wrapping_maps_into_the_box_and_back_to_the_same_image() {
        let b = SimulationBox { lo: [0.0, -1.0, 0.0], hi: [2.0, 1.0, 1.0], periodic: [true, false, true] };
        assert_eq!(b.wrap([2.5, 3.0, -0.25]), [0.5, 3.0, 0.75]);
        let w = b.wrap([-1e-300, 0.0, 0.0]);
        assert!(w[0] >= 0.0 && w[0] < 2.0, "{w:?}");
        let r = b.minimum_image([0.1, 0.0, 0.9], [1.9, 0.5, 0.1]);
        assert!((r[0] - 0.2).abs() < 1e-15 && (r[1] + 0.5).abs() < 1e-15 && (r[2] + 0.2).abs() < 1e-15, "{r:?}");
    }

    #[test]
    fn a_point_on_a_shared_border_has_both_ranks_as_candidates() {
        let boxes = RankBoxes::new(vec![[[0.0; 3], [1.0, 1.0, 1.0]], [[1.0, 0.0, 0.0], [2.0, 1.0, 1.0]], bounds_of(&[])]);
        let mut c = Vec::new();
        boxes.candidates([1.0, 0.5, 0.5], &mut c);
        assert_eq!(c, vec![0, 1]);
        boxes.candidates([1.5, 0.5, 0.5], &mut c);
        assert_eq!(c, vec![1]);
        boxes.candidates([2.5, 0.5, 0.5], &mut c);
        assert!(c.is_empty());
    }

    #[test]
    fn count_mismatch_names_the_step_and_counts() {
        assert!(check_count(3, 10, 10, 10).is_ok());
        let msg = check_count(7, 10, 10, 9).unwrap_err().to_string();
        assert!(msg.contains("CFD step 7") && msg.contains("10 atoms") && msg.contains("coupled 9"), "{msg}");
    }
}
