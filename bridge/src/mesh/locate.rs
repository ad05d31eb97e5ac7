//! Cell location on a general polyhedral mesh: which cell holds a point.
//!
//! Each cell is stored as its bounding planes (outward unit normal n and offset h = n·c_f of each face). A point p
//! is in a cell when n·p − h <= tol for every face (tol: 1e-6 of the cell's size). From a first guess (the
//! particle's cell at the last step, or the cell whose centre is nearest, from a k-d tree), the search walks across
//! the first face whose plane p lies outside of (a visibility walk), until p is inside every plane. For convex
//! cells with planar faces the answer is exact. Visibility walks can cycle on some meshes, and walks stop at the
//! boundary of non-convex domains: a walk that fails after a bounded number of steps falls back to the cells around
//! the nearest centre.

use crate::error::{BridgeError, Result};
use crate::geom::Vector3;

/// A polyhedral mesh in OpenFOAM's form: points, faces as vertex loops (ordered so that the right-hand normal
/// points out of the owner), each face's owner cell and neighbour cell (−1 on a boundary).
pub struct PolyMesh {
    pub points: Vec<[f64; 3]>,
    pub faces: Vec<Vec<u32>>,
    pub owner: Vec<u32>,
    pub neighbour: Vec<i32>,
}

/// Centre and area vector of a polygon, by a fan of triangles about its mean point (as OpenFOAM computes them):
/// triangle k, of vertices a, b and the mean m, has the area vector t/2 with t = (a − m) × (b − m) and the centre
/// (a + b + m)/3; the face's area vector is the sum of the t/2, its centre the mean of the triangles' centres
/// weighted by |t|.
fn face_geometry(points: &[[f64; 3]], face: &[u32]) -> (Vector3<f64>, Vector3<f64>) {
    let p = |k: usize| Vector3::from(points[face[k % face.len()] as usize]);
    let n = face.len() as f64;
    let mut mean = Vector3::zeros();
    for k in 0..face.len() {
        mean += p(k) / n;
    }
    let (mut area, mut centre, mut weight) = (Vector3::zeros(), Vector3::zeros(), 0.0);
    for k in 0..face.len() {
        let (a, b) = (p(k), p(k + 1));
        let t = (a - mean).cross(&(b - mean));
        let m = t.norm();
        area += 0.5 * t;
        centre += m * (a + b + mean) / 3.0;
        weight += m;
    }
    (if weight > 0.0 { centre / weight } else { mean }, area)
}

/// A static k-d tree over points, for the nearest one.
struct KdTree {
    points: Vec<[f64; 3]>,
    /// point indices, arranged so that each subtree is a contiguous range split at its middle
    order: Vec<u32>,
    /// split dimension of the node at the middle of each range
    split: Vec<u8>,
}

impl KdTree {
    fn new(points: Vec<[f64; 3]>) -> Self {
        let mut order: Vec<u32> = (0..points.len() as u32).collect();
        let mut split = vec![0u8; points.len()];
        Self::build(&points, &mut order, &mut split, 0);
        KdTree { points, order, split }
    }

    fn build(points: &[[f64; 3]], order: &mut [u32], split: &mut [u8], offset: usize) {
        if order.len() <= 1 {
            return;
        }
        let (mut lo, mut hi) = ([f64::MAX; 3], [f64::MIN; 3]);
        for &i in order.iter() {
            for d in 0..3 {
                lo[d] = lo[d].min(points[i as usize][d]);
                hi[d] = hi[d].max(points[i as usize][d]);
            }
        }
        let dim = (0..3).max_by(|&a, &b| (hi[a] - lo[a]).total_cmp(&(hi[b] - lo[b]))).unwrap();
        let mid = order.len() / 2;
        order.select_nth_unstable_by(mid, |&a, &b| points[a as usize][dim].total_cmp(&points[b as usize][dim]));
        split[offset + mid] = dim as u8;
        let (left, right) = order.split_at_mut(mid);
        Self::build(points, left, split, offset);
        Self::build(points, &mut right[1..], split, offset + mid + 1);
    }

    fn nearest(&self, p: [f64; 3]) -> Option<u32> {
        let mut best = (f64::MAX, None);
        self.search(p, 0, self.order.len(), &mut best);
        best.1
    }

    fn search(&self, p: [f64; 3], start: usize, end: usize, best: &mut (f64, Option<u32>)) {
        if start >= end {
            return;
        }
        let mid = start + (end - start) / 2;
        let i = self.order[mid];
        let q = self.points[i as usize];
        let d2 = (Vector3::from(p) - Vector3::from(q)).norm_squared();
        if d2 < best.0 {
            *best = (d2, Some(i));
        }
        let dim = self.split[mid] as usize;
        let delta = p[dim] - q[dim];
        let (near, far) = if delta < 0.0 { ((start, mid), (mid + 1, end)) } else { ((mid + 1, end), (start, mid)) };
        self.search(p, near.0, near.1, best);
        if delta * delta < best.0 {
            self.search(p, far.0, far.1, best);
        }
    }
}

/// How far a point r (relative to the cell's reference point) lies beyond a face plane: positive outside. By hand,
/// not nalgebra: the plane is packed in single precision as [n_x, n_y, n_z, h] (see `plane`), and this is the
/// inner loop of the walks.
#[inline]
fn outside(q: &[f32; 4], r: [f32; 3]) -> f32 {
    q[0] * r[0] + q[1] * r[1] + q[2] * r[2] - q[3]
}

/// Finds the cell of a point; built once per mesh.
pub struct CellLocator {
    /// cell i's faces are `start[i]..start[i + 1]` of the arrays below
    start: Vec<u32>,
    /// each face's plane relative to its cell's reference point x_c (the tree's point of the cell):
    /// (n, n·(c_f − x_c) + tol), p being outside when n·(p − x_c) exceeds the last entry; tol is 1e-6 of the
    /// cell's size. In single precision, relative to x_c: accurate to ~1e-7 of the cell's size, and a cell's six
    /// planes fit on two cache lines.
    plane: Vec<[f32; 4]>,
    /// the cell across each face, −1 on a boundary
    across: Vec<i32>,
    /// how far inside a face (in `outside`'s measure, negative) a point may still be in the cell across it: the
    /// two cells' tolerances, with a margin for single precision
    shared: Vec<f32>,
    tree: KdTree,
    max_walk: usize,
}

impl CellLocator {
    pub fn new(mesh: &PolyMesh) -> Result<Self> {
        let nf = mesh.faces.len();
        if mesh.owner.len() != nf || mesh.neighbour.len() != nf {
            return Err(BridgeError::usage(format!(
                "mesh: {nf} faces, {} owners, {} neighbours",
                mesh.owner.len(),
                mesh.neighbour.len()
            )));
        }
        if let Some(i) = mesh.points.iter().position(|p| p.iter().any(|c| !c.is_finite())) {
            return Err(BridgeError::usage(format!("mesh: point {i} is {:?}", mesh.points[i])));
        }
        let n_cells = mesh.owner.iter().map(|&o| o as usize + 1).max().unwrap_or(0);
        let mut count = vec![0u32; n_cells + 1];
        for f in 0..nf {
            if mesh.faces[f].len() < 3 || mesh.faces[f].iter().any(|&v| v as usize >= mesh.points.len()) {
                return Err(BridgeError::usage(format!("mesh: face {f} is not a polygon of the mesh's points")));
            }
            count[mesh.owner[f] as usize + 1] += 1;
            if mesh.neighbour[f] >= 0 {
                if mesh.neighbour[f] as usize >= n_cells {
                    return Err(BridgeError::usage(format!("mesh: face {f} has neighbour {}", mesh.neighbour[f])));
                }
                count[mesh.neighbour[f] as usize + 1] += 1;
            }
        }
        for i in 0..n_cells {
            count[i + 1] += count[i];
        }
        let start = count.clone();
        let total = start[n_cells] as usize;
        let (mut normal, mut offset, mut across) =
            (vec![Vector3::zeros(); total], vec![0.0; total], vec![-1i32; total]);
        let mut fill = start.clone();
        let mut centre_sum = vec![Vector3::zeros(); n_cells];
        for f in 0..nf {
            let (c, s) = face_geometry(&mesh.points, &mesh.faces[f]);
            let m = s.norm();
            if m.is_nan() || m <= 0.0 {
                return Err(BridgeError::usage(format!("mesh: face {f} has no area")));
            }
            let n = s / m;
            let o = mesh.owner[f] as usize;
            let mut put = |cell: usize, sign: f64, other: i32| {
                let k = fill[cell] as usize;
                fill[cell] += 1;
                normal[k] = sign * n;
                offset[k] = sign * n.dot(&c);
                across[k] = other;
                centre_sum[cell] += c;
            };
            put(o, 1.0, mesh.neighbour[f]);
            if mesh.neighbour[f] >= 0 {
                put(mesh.neighbour[f] as usize, -1.0, o as i32);
            }
        }
        // The mean of the face centres stands in for the cell centre: inside a convex cell, good for a first guess.
        let centres: Vec<[f64; 3]> = (0..n_cells)
            .map(|i| {
                let k = (start[i + 1] - start[i]) as f64;
                (centre_sum[i] / k).into()
            })
            .collect();
        let mut plane = vec![[0.0f32; 4]; total];
        let mut tolerance = vec![0.0; n_cells];
        for i in 0..n_cells {
            let faces = start[i] as usize..start[i + 1] as usize;
            let rel: Vec<f64> = faces.clone().map(|k| offset[k] - normal[k].dot(&Vector3::from(centres[i]))).collect();
            let size = rel.iter().fold(0.0, |m: f64, r| m.max(r.abs()));
            tolerance[i] = 1e-6 * size;
            for (k, r) in faces.zip(rel) {
                plane[k] = [normal[k][0] as f32, normal[k][1] as f32, normal[k][2] as f32, (r + tolerance[i]) as f32];
            }
        }
        let mut shared = vec![f32::INFINITY; total];
        for i in 0..n_cells {
            for k in start[i] as usize..start[i + 1] as usize {
                if across[k] >= 0 {
                    shared[k] = (-2.0 * (tolerance[i] + tolerance[across[k] as usize])) as f32;
                }
            }
        }
        let max_walk = 8 * (n_cells as f64).cbrt() as usize + 64;
        Ok(CellLocator { start, plane, across, shared, tree: KdTree::new(centres), max_walk })
    }

    pub fn n_cells(&self) -> usize {
        self.start.len() - 1
    }

    /// Whether `p` is in `cell` (on its faces counts as in).
    #[inline]
    pub fn contains(&self, cell: u32, p: [f64; 3]) -> bool {
        let c = cell as usize;
        let r = self.relative(c, p);
        self.plane[self.start[c] as usize..self.start[c + 1] as usize].iter().all(|q| outside(q, r) <= 0.0)
    }

    #[inline]
    fn relative(&self, cell: usize, p: [f64; 3]) -> [f32; 3] {
        let x = self.tree.points[cell];
        [(p[0] - x[0]) as f32, (p[1] - x[1]) as f32, (p[2] - x[2]) as f32]
    }

    /// One step of a walk towards `p` from `cell`: Ok(cell) if `p` is in it, Err(next) with the cell across the
    /// first face `p` lies beyond (−1: a boundary face). The first, not the furthest: the step then stops
    /// early, and measures 1.3 times faster than the furthest-face walk (benches/kernels.rs).
    #[inline]
    fn step(&self, cell: u32, p: [f64; 3]) -> std::result::Result<u32, i32> {
        let c = cell as usize;
        let (first, last) = (self.start[c] as usize, self.start[c + 1] as usize);
        let r = self.relative(c, p);
        match self.plane[first..last].iter().position(|q| outside(q, r) > 0.0) {
            None => Ok(cell),
            Some(k) => Err(self.across[first + k]),
        }
    }

    /// Walk from `cell` towards `p`: the cell that holds it, or None if the walk reached the boundary or went on
    /// too long.
    fn walk(&self, mut cell: u32, p: [f64; 3]) -> Option<u32> {
        for _ in 0..self.max_walk {
            match self.step(cell, p) {
                Ok(c) => return Some(c),
                Err(next) if next >= 0 => cell = next as u32,
                Err(_) => return None,
            }
        }
        None
    }

    /// The cell that holds `p`, starting from `hint` (the particle's last cell) if given; None if no cell of this
    /// mesh holds it. A point on a face (within the cells' tolerance) is in the lowest-numbered of the cells
    /// that hold it, whatever the search's start: a run restarted without the hints locates every particle as
    /// the uninterrupted run did.
    pub fn locate(&self, p: [f64; 3], hint: Option<u32>) -> Option<u32> {
        self.search(p, hint).map(|c| self.lowest_holding(c, p))
    }

    /// The lowest-numbered cell holding `p` among `cell` and the cells joined to it across faces that `p` is on.
    fn lowest_holding(&self, cell: u32, p: [f64; 3]) -> u32 {
        // nearly every point lies on none of its cell's faces: no search, no allocation
        let c = cell as usize;
        let r = self.relative(c, p);
        let faces = self.start[c] as usize..self.start[c + 1] as usize;
        if !faces.into_iter().any(|f| self.across[f] >= 0 && outside(&self.plane[f], r) > self.shared[f]) {
            return cell;
        }
        let mut holding = vec![cell];
        let mut k = 0;
        while k < holding.len() {
            let c = holding[k] as usize;
            let r = self.relative(c, p);
            for f in self.start[c] as usize..self.start[c + 1] as usize {
                let other = self.across[f];
                if other >= 0
                    && outside(&self.plane[f], r) > self.shared[f]
                    && !holding.contains(&(other as u32))
                    && self.contains(other as u32, p)
                {
                    holding.push(other as u32);
                }
            }
            k += 1;
        }
        holding.into_iter().min().expect("holds cell")
    }

    /// Some cell that holds `p` (see `locate`).
    fn search(&self, p: [f64; 3], hint: Option<u32>) -> Option<u32> {
        if let Some(h) = hint.filter(|&h| (h as usize) < self.n_cells()) {
            if let Some(c) = self.walk(h, p) {
                return Some(c);
            }
        }
        let nearest = self.tree.nearest(p)?;
        if let Some(c) = self.walk(nearest, p) {
            return Some(c);
        }
        // Around the nearest centre: its neighbours and theirs.
        let mut ring = vec![nearest];
        for _ in 0..2 {
            let mut next = Vec::new();
            for &c in &ring {
                for k in self.start[c as usize] as usize..self.start[c as usize + 1] as usize {
                    if self.across[k] >= 0 {
                        next.push(self.across[k] as u32);
                    }
                }
            }
            ring.extend(next);
            ring.sort_unstable();
            ring.dedup();
        }
        ring.into_iter().find(|&c| self.contains(c, p))
    }
}

#[cfg(test)]
mod tests;
