//! Which fluid ranks may hold a point, from the bounding boxes of every rank's part of the mesh.

use super::{all_gather, Comm};
use crate::geom::Bounds;

/// Which fluid ranks may hold a point: those whose part of the mesh has a bounding box containing it. A box is
/// widened by 1e-9 of the whole mesh's size, so that a point on a rank's border goes to both sides, and the cell
/// location there decides.
pub struct RankBoxes {
    boxes: Vec<Bounds>,
}

impl RankBoxes {
    /// Every rank's box, from each rank's own (collective).
    pub fn gather(comm: &dyn Comm, own: Bounds) -> Self {
        Self::new(all_gather(comm, &[own]).into_iter().map(|b| b[0]).collect())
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

#[cfg(test)]
mod tests {
    use super::*;
    use crate::geom::bounds_of;

    #[test]
    fn a_point_on_a_shared_border_has_both_ranks_as_candidates() {
        let boxes =
            RankBoxes::new(vec![[[0.0; 3], [1.0, 1.0, 1.0]], [[1.0, 0.0, 0.0], [2.0, 1.0, 1.0]], bounds_of(&[])]);
        let mut c = Vec::new();
        boxes.candidates([1.0, 0.5, 0.5], &mut c);
        assert_eq!(c, vec![0, 1]);
        boxes.candidates([1.5, 0.5, 0.5], &mut c);
        assert_eq!(c, vec![1]);
        boxes.candidates([2.5, 0.5, 0.5], &mut c);
        assert!(c.is_empty());
    }
}
