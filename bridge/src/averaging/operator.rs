//! What the smoothing solves with: the mesh's diffusion graph, and its operator on a set of cells, restricted from
//! that graph: the implicit operator of one backward-Euler step, or the Chebyshev scheme's walk.

use super::preconditioner::Lines;
use crate::geom::{Matrix3, Vector3};
use crate::mesh::MeshGraph;

/// The mesh's diffusion graph in its own numbering, as the smoothing was set up: what regions are cut from.
#[derive(Default)]
pub(super) struct MeshDiffusion {
    pub(super) volume: Vec<f64>,
    /// (owner, neighbour) of the faces between cells of this rank, and their dtau a_f
    pub(super) faces: Vec<[u32; 2]>,
    pub(super) da: Vec<f64>,
    /// each processor face's cell and dtau a_f, in the mesh's order of processor faces (the face exchange's)
    pub(super) proc_cell: Vec<u32>,
    pub(super) da_proc: Vec<f64>,
    /// cell -> faces (indices into `faces`), for growing regions
    pub(super) cell_face_start: Vec<u32>,
    pub(super) cell_faces: Vec<u32>,
}

impl MeshDiffusion {
    /// The graph of `mesh` with dtau a_f at each face, from the coefficients a_f = (n·D n) |S_f| / |d| (m) of its
    /// faces (`a`) and of its processor faces (`a_proc`, in the mesh's order of processor faces).
    pub(super) fn new(mesh: &MeshGraph, a: &[f64], a_proc: &[f64], dtau: f64) -> Self {
        let n = mesh.n_cells();
        let faces: Vec<[u32; 2]> = mesh.faces().iter().map(|f| [f.owner, f.neighbour]).collect();
        let mut cell_face_start = vec![0u32; n + 1];
        for [o, nb] in &faces {
            cell_face_start[*o as usize + 1] += 1;
            cell_face_start[*nb as usize + 1] += 1;
        }
        for i in 0..n {
            cell_face_start[i + 1] += cell_face_start[i];
        }
        let mut fill = cell_face_start.clone();
        let mut cell_faces = vec![0u32; cell_face_start[n] as usize];
        for (f, [o, nb]) in faces.iter().enumerate() {
            for c in [*o, *nb] {
                cell_faces[fill[c as usize] as usize] = f as u32;
                fill[c as usize] += 1;
            }
        }
        MeshDiffusion {
            volume: mesh.volumes().to_vec(),
            faces,
            da: a.iter().map(|a| dtau * a).collect(),
            proc_cell: mesh.processor_patches().iter().flat_map(|p| p.faces.iter().map(|f| f.cell)).collect(),
            da_proc: a_proc.iter().map(|a| dtau * a).collect(),
            cell_face_start,
            cell_faces,
        }
    }

    /// Multiply every face's coefficient by `c`.
    pub(super) fn scale(&mut self, c: f64) {
        self.da.iter_mut().chain(self.da_proc.iter_mut()).for_each(|d| *d *= c);
    }
}

/// The implicit operator M = V + dtau L of one backward-Euler step on a set of cells (the whole mesh, or the
/// region around the particles), in compact arrays numbered line after line of its preconditioner ([`Lines`]),
/// so that the lines' sweeps run through memory in order: the solve is bound by memory traffic.
#[derive(Default)]
pub(super) struct Operator {
    /// the mesh cell of each of the operator's cells
    pub(super) cells: Vec<u32>,
    pub(super) volume: Vec<f64>,
    /// (owner, neighbour) of the faces between cells of the set, and their dtau a_f, by their first cell
    pub(super) faces: Vec<[u32; 2]>,
    pub(super) da: Vec<f64>,
    /// the processor faces the operator couples: each one's cell, its dtau a_f, and its place among the mesh's
    /// processor faces (the order of the face exchange); the whole mesh couples all of them, a region those whose
    /// cells on both sides are in the regions
    pub(super) proc_cell: Vec<u32>,
    pub(super) da_proc: Vec<f64>,
    pub(super) proc_slot: Vec<u32>,
    /// V_i + dtau sum_f a_f
    pub(super) diag: Vec<f64>,
    /// the preconditioner (backward Euler)
    pub(super) lines: Lines,
    /// the walk's rows (the Chebyshev scheme)
    pub(super) rows: Rows,
}

/// The walk W = I − V^(−1) L of the Chebyshev scheme (its faces' coefficients are (2 / lambda_max) a_f, so that W
/// is a stochastic matrix) by rows, for a gather over each cell's faces: W u_i = stay_i u_i + sum_f weight_f u_j
/// + sum over its processor faces of proc_weight u_remote.
#[derive(Default)]
pub(super) struct Rows {
    /// row i's entries at start[i]..start[i + 1]
    pub(super) start: Vec<u32>,
    /// the other cell of each of the row's faces, and da_f / V_i
    pub(super) cell: Vec<u32>,
    pub(super) weight: Vec<f64>,
    /// 1 − (the row's weights and its processor faces')
    pub(super) stay: Vec<f64>,
    /// da_f / V_i at each of the operator's processor faces
    pub(super) proc_weight: Vec<f64>,
}

impl Operator {
    /// The operator on the mesh cells `local` (in mesh order) of `mesh`, coupling the processor faces `f` for
    /// which `coupled(f)`: with its lines (backward Euler), renumbered along them, or else with the walk's rows
    /// (Chebyshev), in the order of `local`.
    pub(super) fn restrict(
        &mut self,
        mesh: &MeshDiffusion,
        local: &[u32],
        coupled: impl Fn(usize) -> bool,
        lines: bool,
    ) {
        const NONE: u32 = u32::MAX;
        let mut index = vec![NONE; mesh.volume.len()];
        for (i, &c) in local.iter().enumerate() {
            index[c as usize] = i as u32;
        }
        // in the order of `local` first
        let volume: Vec<f64> = local.iter().map(|&c| mesh.volume[c as usize]).collect();
        let (mut faces, mut da) = (Vec::new(), Vec::new());
        for ([o, nb], d) in mesh.faces.iter().zip(&mesh.da) {
            let (lo, ln) = (index[*o as usize], index[*nb as usize]);
            if lo != NONE && ln != NONE {
                faces.push([lo, ln]);
                da.push(*d);
            }
        }
        let mut diag = volume.clone();
        for ([o, n], d) in faces.iter().zip(&da) {
            diag[*o as usize] += d;
            diag[*n as usize] += d;
        }
        self.proc_cell.clear();
        self.da_proc.clear();
        self.proc_slot.clear();
        for (f, (&c, &d)) in mesh.proc_cell.iter().zip(&mesh.da_proc).enumerate() {
            if index[c as usize] != NONE && coupled(f) {
                diag[index[c as usize] as usize] += d;
                self.proc_cell.push(index[c as usize]);
                self.da_proc.push(d);
                self.proc_slot.push(f as u32);
            }
        }
        // then line after line
        let order = if lines {
            self.lines.build(&diag, &faces, &da)
        } else {
            self.lines = Lines::default();
            (0..local.len() as u32).collect()
        };
        let mut renumbered = vec![0u32; order.len()];
        for (new, &old) in order.iter().enumerate() {
            renumbered[old as usize] = new as u32;
        }
        self.cells.clear();
        self.cells.extend(order.iter().map(|&i| local[i as usize]));
        self.volume.clear();
        self.volume.extend(order.iter().map(|&i| volume[i as usize]));
        self.diag.clear();
        self.diag.extend(order.iter().map(|&i| diag[i as usize]));
        // the faces by their first cell (a counting sort), so that the face loop runs through memory in order
        let mut start = vec![0u32; order.len() + 1];
        for [o, n] in &faces {
            start[renumbered[*o as usize].min(renumbered[*n as usize]) as usize + 1] += 1;
        }
        for i in 0..order.len() {
            start[i + 1] += start[i];
        }
        self.faces.clear();
        self.faces.resize(faces.len(), [0, 0]);
        self.da.clear();
        self.da.resize(faces.len(), 0.0);
        for ([o, n], d) in faces.iter().zip(&da) {
            let (o, n) = (renumbered[*o as usize], renumbered[*n as usize]);
            let slot = &mut start[o.min(n) as usize];
            self.faces[*slot as usize] = [o, n];
            self.da[*slot as usize] = *d;
            *slot += 1;
        }
        self.proc_cell.iter_mut().for_each(|c| *c = renumbered[*c as usize]);
        if lines {
            self.rows = Rows::default();
        } else {
            self.build_rows();
        }
    }

    /// The walk's rows from the faces (the Chebyshev scheme).
    fn build_rows(&mut self) {
        let n = self.n();
        let rows = &mut self.rows;
        rows.start.clear();
        rows.start.resize(n + 1, 0);
        for [o, nb] in &self.faces {
            rows.start[*o as usize + 1] += 1;
            rows.start[*nb as usize + 1] += 1;
        }
        for i in 0..n {
            rows.start[i + 1] += rows.start[i];
        }
        let mut fill = rows.start.clone();
        let entries = rows.start[n] as usize;
        rows.cell.clear();
        rows.cell.resize(entries, 0);
        rows.weight.clear();
        rows.weight.resize(entries, 0.0);
        rows.stay.clear();
        rows.stay.resize(n, 1.0);
        for ([o, nb], &d) in self.faces.iter().zip(&self.da) {
            for (c, other) in [(*o, *nb), (*nb, *o)] {
                let (c, slot) = (c as usize, &mut fill[c as usize]);
                let w = d / self.volume[c];
                rows.cell[*slot as usize] = other;
                rows.weight[*slot as usize] = w;
                rows.stay[c] -= w;
                *slot += 1;
            }
        }
        rows.proc_weight.clear();
        for (&c, &d) in self.proc_cell.iter().zip(&self.da_proc) {
            let w = d / self.volume[c as usize];
            rows.proc_weight.push(w);
            rows.stay[c as usize] -= w;
        }
    }

    pub(super) fn n(&self) -> usize {
        self.volume.len()
    }
}

/// n·D n: the diffusivity of the tensor D (row-major) across a face of unit normal n.
pub(super) fn normal_coefficient(tensor: &[[f64; 3]; 3], n: &[f64; 3]) -> f64 {
    let (d, n) = (Matrix3::from_row_slice(tensor.as_flattened()), Vector3::from(*n));
    n.dot(&(d * n))
}
