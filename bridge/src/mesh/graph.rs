//! The CFD mesh as the averaging sees it: a graph of cells joined by faces.
//!
//! Walls are zero-flux for the diffusion and so carry no entry. A cyclic pair's faces join two cells of this rank
//! and are listed with the internal faces. A processor face joins a cell of this rank to a cell of a neighbour
//! rank; the faces shared with one neighbour are listed in the same order on both sides (as OpenFOAM's processor
//! patches are), so that values can be exchanged face by face.

use crate::error::{BridgeError, Result};

/// A face between two cells of this rank.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Face {
    pub owner: u32,
    pub neighbour: u32,
    /// |S_f| / |d|, face area over the distance between the two cell centres (m).
    pub coeff: f64,
    /// Unit normal, from owner to neighbour.
    pub normal: [f64; 3],
}

/// A face on the border with another rank.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ProcessorFace {
    pub cell: u32,
    /// |S_f| / |d| (m), the same on both sides.
    pub coeff: f64,
    /// Unit normal, out of this rank's cell.
    pub normal: [f64; 3],
}

/// The faces shared with one neighbour rank, in the order both ranks agree on.
#[derive(Clone, Debug, PartialEq)]
pub struct ProcessorPatch {
    pub neighbour_rank: i32,
    pub faces: Vec<ProcessorFace>,
}

/// This rank's part of the mesh.
#[derive(Clone, Debug, PartialEq)]
pub struct MeshGraph {
    volumes: Vec<f64>,
    centres: Vec<[f64; 3]>,
    faces: Vec<Face>,
    processor: Vec<ProcessorPatch>,
}

fn finite3(v: &[f64; 3]) -> bool {
    v.iter().all(|c| c.is_finite())
}

impl MeshGraph {
    /// Build and check the graph: volumes positive, every number finite, every face joining existing cells. An
    /// error names the cell or the face.
    pub fn new(
        volumes: Vec<f64>,
        centres: Vec<[f64; 3]>,
        faces: Vec<Face>,
        processor: Vec<ProcessorPatch>,
    ) -> Result<Self> {
        let n = volumes.len();
        if centres.len() != n {
            return Err(BridgeError::usage(format!("mesh: {n} cell volumes but {} cell centres", centres.len())));
        }
        let bad_cell = |i: usize, what: String| BridgeError::usage(format!("mesh: cell {i}: {what}"));
        for i in 0..n {
            if !(volumes[i].is_finite() && volumes[i] > 0.0) {
                return Err(bad_cell(i, format!("volume {} m^3 is not a positive number", volumes[i])));
            }
            if !finite3(&centres[i]) {
                return Err(bad_cell(i, format!("centre {:?} is not finite", centres[i])));
            }
        }
        let bad_face = |what: String| BridgeError::usage(format!("mesh: {what}"));
        for (k, f) in faces.iter().enumerate() {
            if f.owner as usize >= n || f.neighbour as usize >= n || f.owner == f.neighbour {
                return Err(bad_face(format!("face {k} joins cells {} and {} of {n}", f.owner, f.neighbour)));
            }
            if !(f.coeff.is_finite() && f.coeff >= 0.0 && finite3(&f.normal)) {
                return Err(bad_face(format!("face {k} has coefficient {} and normal {:?}", f.coeff, f.normal)));
            }
        }
        for p in &processor {
            for (k, f) in p.faces.iter().enumerate() {
                if f.cell as usize >= n || !(f.coeff.is_finite() && f.coeff >= 0.0 && finite3(&f.normal)) {
                    return Err(bad_face(format!(
                        "processor face {k} towards rank {}: cell {}, coefficient {}, normal {:?}",
                        p.neighbour_rank, f.cell, f.coeff, f.normal
                    )));
                }
            }
        }
        Ok(MeshGraph { volumes, centres, faces, processor })
    }

    pub fn n_cells(&self) -> usize {
        self.volumes.len()
    }
    pub fn volumes(&self) -> &[f64] {
        &self.volumes
    }
    pub fn centres(&self) -> &[[f64; 3]] {
        &self.centres
    }
    pub fn faces(&self) -> &[Face] {
        &self.faces
    }
    pub fn processor_patches(&self) -> &[ProcessorPatch] {
        &self.processor
    }
    /// Number of processor faces, over all patches.
    pub fn n_processor_faces(&self) -> usize {
        self.processor.iter().map(|p| p.faces.len()).sum()
    }
}

/// A uniform box of nx × ny × nz cells of spacing h (m), cell (i, j, k) at index i + nx (j + ny k), with the lower
/// corner at `origin`. A periodic direction gets cyclic faces; the other sides are walls.
pub fn structured_box(n: [usize; 3], h: f64, origin: [f64; 3], periodic: [bool; 3]) -> MeshGraph {
    graded_box([vec![h; n[0]], vec![h; n[1]], vec![h; n[2]]], origin, periodic)
}

/// A box of cells whose widths along each axis are `widths[d]` (m), as blockMesh's graded blocks: cell (i, j, k)
/// at index i + nx (j + ny k), the lower corner at `origin`. A periodic direction gets cyclic faces (their
/// centre distance across the cycle is half the two end cells); the other sides are walls.
pub fn graded_box(widths: [Vec<f64>; 3], origin: [f64; 3], periodic: [bool; 3]) -> MeshGraph {
    let n = [widths[0].len(), widths[1].len(), widths[2].len()];
    let index = |i: usize, j: usize, k: usize| (i + n[0] * (j + n[1] * k)) as u32;
    // cell centres along each axis
    let mid: [Vec<f64>; 3] = std::array::from_fn(|d| {
        let mut x = origin[d];
        widths[d]
            .iter()
            .map(|w| {
                x += w;
                x - 0.5 * w
            })
            .collect()
    });
    let mut centres = Vec::with_capacity(n[0] * n[1] * n[2]);
    let mut volumes = Vec::with_capacity(n[0] * n[1] * n[2]);
    let mut faces = Vec::new();
    for k in 0..n[2] {
        for j in 0..n[1] {
            for i in 0..n[0] {
                let ijk = [i, j, k];
                centres.push(std::array::from_fn(|d| mid[d][ijk[d]]));
                let w: [f64; 3] = std::array::from_fn(|d| widths[d][ijk[d]]);
                volumes.push(w[0] * w[1] * w[2]);
                for d in 0..3 {
                    let last = ijk[d] + 1 == n[d];
                    if last && !(periodic[d] && n[d] > 1) {
                        continue;
                    }
                    let mut next = ijk;
                    next[d] = (ijk[d] + 1) % n[d];
                    let mut normal = [0.0; 3];
                    normal[d] = 1.0;
                    let area = w[(d + 1) % 3] * w[(d + 2) % 3];
                    let distance = 0.5 * (widths[d][ijk[d]] + widths[d][next[d]]);
                    faces.push(Face {
                        owner: index(i, j, k),
                        neighbour: index(next[0], next[1], next[2]),
                        coeff: area / distance,
                        normal,
                    });
                }
            }
        }
    }
    MeshGraph::new(volumes, centres, faces, Vec::new()).expect("a graded box is a valid mesh")
}

/// Split a mesh among ranks by `rank_of[cell]`, as decomposePar does: each part keeps its cells (in order) and
/// its internal faces, and gets a processor face for each face that joins two parts, listed in the global face
/// order on both sides. Returns each part with the global indices of its cells.
pub fn decompose(mesh: &MeshGraph, rank_of: &[i32], n_ranks: i32) -> Vec<(MeshGraph, Vec<usize>)> {
    let mut local = vec![0u32; mesh.n_cells()];
    let mut cells: Vec<Vec<usize>> = vec![Vec::new(); n_ranks as usize];
    for (c, &r) in rank_of.iter().enumerate() {
        local[c] = cells[r as usize].len() as u32;
        cells[r as usize].push(c);
    }
    (0..n_ranks)
        .map(|r| {
            let mine = &cells[r as usize];
            let mut faces = Vec::new();
            let mut patches: Vec<ProcessorPatch> = Vec::new();
            for f in mesh.faces() {
                let (ro, rn) = (rank_of[f.owner as usize], rank_of[f.neighbour as usize]);
                let (cell, other, normal) = match (ro == r, rn == r) {
                    (true, true) => {
                        faces.push(Face {
                            owner: local[f.owner as usize],
                            neighbour: local[f.neighbour as usize],
                            ..*f
                        });
                        continue;
                    }
                    (true, false) => (f.owner, rn, f.normal),
                    (false, true) => (f.neighbour, ro, f.normal.map(|c| -c)),
                    (false, false) => continue,
                };
                let face = ProcessorFace { cell: local[cell as usize], coeff: f.coeff, normal };
                match patches.iter_mut().find(|p| p.neighbour_rank == other) {
                    Some(p) => p.faces.push(face),
                    None => patches.push(ProcessorPatch { neighbour_rank: other, faces: vec![face] }),
                }
            }
            let volumes = mine.iter().map(|&c| mesh.volumes()[c]).collect();
            let centres = mine.iter().map(|&c| mesh.centres()[c]).collect();
            (MeshGraph::new(volumes, centres, faces, patches).unwrap(), mine.clone())
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn structured_box_has_the_right_faces() {
        // 3 x 2 x 2, periodic in x only: x faces 3 per row (cyclic) x 4 rows, y faces 3 x 1 x 2, z faces 3 x 2 x 1.
        let m = structured_box([3, 2, 2], 0.5, [0.0; 3], [true, false, false]);
        assert_eq!(m.n_cells(), 12);
        assert_eq!(m.faces().len(), 12 + 6 + 6);
        assert!(m.faces().iter().all(|f| (f.coeff - 0.5).abs() < 1e-15));
        assert_eq!(m.centres()[5], [1.25, 0.75, 0.25]);
    }

    #[test]
    fn bad_meshes_name_the_cell_or_face() {
        let e = MeshGraph::new(vec![1.0, f64::NAN], vec![[0.0; 3]; 2], vec![], vec![]).unwrap_err();
        assert!(e.to_string().starts_with("mesh: cell 1: volume NaN"), "{e}");
        let e = MeshGraph::new(vec![1.0; 2], vec![[0.0; 3], [f64::INFINITY, 0.0, 0.0]], vec![], vec![]).unwrap_err();
        assert!(e.to_string().starts_with("mesh: cell 1: centre"), "{e}");
        let f = Face { owner: 0, neighbour: 2, coeff: 1.0, normal: [1.0, 0.0, 0.0] };
        let e = MeshGraph::new(vec![1.0; 2], vec![[0.0; 3]; 2], vec![f], vec![]).unwrap_err();
        assert!(e.to_string().contains("face 0 joins cells 0 and 2 of 2"), "{e}");
    }
}
