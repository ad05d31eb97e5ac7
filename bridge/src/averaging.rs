//! From particles to cell fields: deposition (PCM) and diffusion-based smoothing (Sun & Xiao 2015).
//!
//! Smoothing solves d(phi)/d(tau) = div(D grad phi) on the mesh graph, from tau = 0 to tau = b^2 / 4 for a
//! bandwidth b (m), in n backward-Euler steps. For one deposited particle this tends, as the steps are refined,
//! to the Gaussian kernel exp(−r^2 / b^2) / (pi^(3/2) b^3). Walls are zero-flux; cyclic and processor faces couple
//! their cells. Each step solves (V + dtau L) x = V phi by conjugate gradients and then applies the step in flux
//! form, phi_i += dtau / V_i sum_f a_f (x_j − x_i), so that the integral sum_i V_i phi_i is conserved to round-off
//! whatever the solver tolerance: every face flux enters its two cells with opposite signs.
//!
//! What a few steps give, for one deposit at b = 8h on a uniform mesh (tests, `smoothing_tends_to_the_gaussian_kernel`):
//!
//! | steps n | L2 distance from the Gaussian | peak / Gaussian peak | second-moment width |
//! | --- | --- | --- | --- |
//! | 3 | 0.378 | 2.46 | b |
//! | 6 (default) | 0.179 | 1.45 | b |
//! | 20 | 0.056 | 1.12 | b |
//! | 100 | 0.016 | 1.03 | b |
//!
//! Backward Euler keeps the second moment of the kernel exactly, sqrt(2/3 <r^2>) = b, for any n; fewer steps
//! concentrate the kernel (a higher peak) and give it heavier, exponential tails.

use crate::error::{BridgeError, Result};
use crate::halo::Halo;
use crate::mesh::MeshGraph;

/// Add `amount[i]` to the cell `cells[i]` (PCM deposition of an extensive quantity: volume, momentum, force).
/// Particles with no cell on this rank (`cells[i] < 0`) are skipped.
pub fn deposit(cells: &[i32], amount: &[f64], out: &mut [f64]) {
    for (&c, &a) in cells.iter().zip(amount) {
        if c >= 0 {
            out[c as usize] += a;
        }
    }
}

/// PCM deposition of a vector quantity (momentum, force): `amount[i]` added to the cell `cells[i]`.
pub fn deposit_vector(cells: &[i32], amount: &[[f64; 3]], out: &mut [[f64; 3]]) {
    for (&c, a) in cells.iter().zip(amount) {
        if c >= 0 {
            let o = &mut out[c as usize];
            for k in 0..3 {
                o[k] += a[k];
            }
        }
    }
}

/// The largest negative solid fraction taken for round-off of the smoothing's solution (its tolerance is 1e-10
/// of the mean).
pub const ROUND_OFF_SOLID_FRACTION: f64 = 1e-9;

/// The fluid fraction eps_f = 1 − min(eps_s, max_alpha) of each cell. The solid fraction is capped at
/// `max_alpha` (SediFoam's `maxPossibleAlpha`), so that eps_f never falls below 1 − max_alpha where smoothing
/// or a coarse mesh packs more particle volume into a cell than a packing can hold; eps_f stays in (0, 1].
/// The smoothing's iterative solution leaves round-off of either sign where the field is nearly zero: values
/// down to −[`ROUND_OFF_SOLID_FRACTION`] count as zero; a more negative or non-finite eps_s is an error naming
/// the cell.
pub fn fluid_fraction(eps_s: &[f64], max_alpha: f64, eps_f: &mut [f64]) -> Result<()> {
    if !(max_alpha > 0.0 && max_alpha < 1.0) {
        return Err(BridgeError::Dictionary {
            file: crate::config::CLOUD_PROPERTIES.into(),
            entry: "maxPossibleAlpha".into(),
            message: format!("{max_alpha} is not in (0, 1)"),
        });
    }
    for (i, (e, f)) in eps_s.iter().zip(eps_f.iter_mut()).enumerate() {
        if !(e.is_finite() && *e >= -ROUND_OFF_SOLID_FRACTION) {
            return Err(BridgeError::usage(format!("cell {i}: solid fraction {e} is not a non-negative number")));
        }
        *f = 1.0 - e.clamp(0.0, max_alpha);
    }
    Ok(())
}

/// Settings of the smoothing, from `constant/cloudProperties`.
#[derive(Clone, Debug, PartialEq)]
pub struct Smoothing {
    /// `diffusionBandWidth` b (m); 0 gives PCM.
    pub bandwidth: f64,
    /// `diffusionSteps` n, the number of backward-Euler steps to tau = b^2 / 4.
    pub steps: u32,
    /// `smoothDirection` D, a symmetric tensor (row-major); the unit tensor smooths isotropically, a zero
    /// eigenvalue stops smoothing along its direction.
    pub tensor: [[f64; 3]; 3],
    /// Convergence of each implicit step: OpenFOAM's normalised residual (as `tolerance` in fvSolution).
    pub tolerance: f64,
    /// Most conjugate-gradient iterations per step.
    pub max_iterations: u32,
}

impl Default for Smoothing {
    fn default() -> Self {
        Smoothing {
            bandwidth: 0.0,
            steps: 6,
            tensor: [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]],
            tolerance: 1e-10,
            max_iterations: 1000,
        }
    }
}

/// The implicit operator M = V + dtau L of one backward-Euler step on a set of cells (the whole mesh, or the
/// region around the particles), in compact arrays: the solve is bound by memory traffic.
#[derive(Default)]
struct Operator {
    volume: Vec<f64>,
    /// (owner, neighbour) of the faces between cells of the set, and their dtau a_f
    faces: Vec<[u32; 2]>,
    da: Vec<f64>,
    /// the cell of each processor face (all of them, in the mesh's order), and its dtau a_f
    proc_cell: Vec<u32>,
    da_proc: Vec<f64>,
    /// V_i + dtau sum_f a_f, and its inverse (the Jacobi preconditioner)
    diag: Vec<f64>,
    inv_diag: Vec<f64>,
}

impl Operator {
    fn assemble(&mut self) {
        self.diag.clear();
        self.diag.extend_from_slice(&self.volume);
        for ([o, n], d) in self.faces.iter().zip(&self.da) {
            self.diag[*o as usize] += d;
            self.diag[*n as usize] += d;
        }
        for (c, d) in self.proc_cell.iter().zip(&self.da_proc) {
            self.diag[*c as usize] += d;
        }
        self.inv_diag.clear();
        self.inv_diag.extend(self.diag.iter().map(|d| 1.0 / d));
    }

    fn n(&self) -> usize {
        self.volume.len()
    }
}

#[derive(Default)]
struct Work {
    x: Vec<f64>,
    r: Vec<f64>,
    z: Vec<f64>,
    p: Vec<f64>,
    q: Vec<f64>,
    send: Vec<f64>,
    recv: Vec<f64>,
    /// the field on the region, and its cells' distance (in face layers) from the particles
    region_phi: Vec<f64>,
    layer: Vec<u32>,
    local: Vec<u32>,
    frontier: Vec<u32>,
}

/// Meshes (this rank's part) below this many cells are always solved whole.
const REGION_MIN_CELLS: usize = 20_000;

/// Mass a smoothing may leave beyond its region, relative to the total: the region around the particles grows
/// until its outermost layer holds less than this.
const REGION_TAIL: f64 = 1e-14;

fn normal_coefficient(tensor: &[[f64; 3]; 3], n: &[f64; 3]) -> f64 {
    (0..3).map(|i| n[i] * (0..3).map(|j| tensor[i][j] * n[j]).sum::<f64>()).sum()
}

/// Face layers beyond which n backward-Euler steps leave less than REGION_TAIL of the mass. One step's kernel
/// decays by e^(−mu) per layer, cosh(mu) = 1 + 1 / (2 lambda), lambda = max over faces of dtau a_f / V (the
/// one-dimensional resolvent, worst face); n steps convolve n such kernels, which leaves at most
/// C(m + n − 1, n − 1) e^(−mu m) at m layers.
fn region_layers(op: &Operator, steps: u32) -> u32 {
    let lambda = op
        .faces
        .iter()
        .zip(&op.da)
        .map(|([o, n], d)| d / op.volume[*o as usize].min(op.volume[*n as usize]))
        .chain(op.proc_cell.iter().zip(&op.da_proc).map(|(c, d)| d / op.volume[*c as usize]))
        .fold(0.0, f64::max);
    if lambda == 0.0 {
        return 0;
    }
    let mu = (1.0 + 0.5 / lambda).acosh();
    let ln_tail = REGION_TAIL.ln();
    let ln_choose = |m: f64| -> f64 { (1..steps).map(|k| ((m + k as f64) / k as f64).ln()).sum() };
    (1..100_000).find(|&m| ln_choose(m as f64) - mu * m as f64 <= ln_tail).unwrap_or(100_000)
}

/// A smoothing prepared for one mesh.
///
/// Smoothing spreads each deposit over a few bandwidths only: cells far from every particle receive nothing
/// measurable. So each call solves on the region of the cells within K face layers of a non-zero value (and of
/// the processor faces, whose other side may hold particles), with zero flux at its border. K bounds the layers
/// beyond which the steps leave less than 1e-14 of the mass ([`region_layers`]); if the region's outermost layer
/// still holds more than that, K is doubled and the smoothing redone. Beyond the region the field stays exactly
/// zero. When the region would cover more than three quarters of the mesh, or the mesh has fewer than 20,000
/// cells, the whole mesh is solved.
pub struct Smoother {
    steps: u32,
    tolerance: f64,
    max_iterations: u32,
    layers: u32,
    full: Operator,
    region: Operator,
    /// cell -> faces (indices into the full operator's faces), for growing regions
    cell_face_start: Vec<u32>,
    cell_faces: Vec<u32>,
    work: Work,
}

/// What a smoothing did.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct SmoothingReport {
    /// Conjugate-gradient iterations of each step.
    pub iterations: Vec<u32>,
    /// Final normalised residual of each step.
    pub residuals: Vec<f64>,
    /// Cells the steps were solved on (the region around the particles, or the whole mesh).
    pub cells_solved: usize,
}

impl Smoother {
    pub fn new(mesh: &MeshGraph, s: &Smoothing) -> Result<Self> {
        let err = |entry: &str, message: String| BridgeError::Dictionary {
            file: crate::config::CLOUD_PROPERTIES.into(),
            entry: entry.into(),
            message,
        };
        if !(s.bandwidth.is_finite() && s.bandwidth >= 0.0) {
            return Err(err("diffusionBandWidth", format!("{} m is not a non-negative length", s.bandwidth)));
        }
        if s.bandwidth > 0.0 && s.steps == 0 {
            return Err(err("diffusionSteps", "must be at least 1 for a non-zero bandwidth".into()));
        }
        let t = &s.tensor;
        let symmetric = (0..3).all(|i| (0..3).all(|j| (t[i][j] - t[j][i]).abs() <= 1e-12 * (t[i][j].abs() + 1.0)));
        if !symmetric || t.iter().flatten().any(|c| !c.is_finite()) {
            return Err(err("smoothDirection", format!("{t:?} is not a finite symmetric tensor")));
        }
        let a: Vec<f64> = mesh.faces().iter().map(|f| normal_coefficient(t, &f.normal) * f.coeff).collect();
        let a_proc: Vec<f64> = mesh
            .processor_patches()
            .iter()
            .flat_map(|p| p.faces.iter().map(|f| normal_coefficient(t, &f.normal) * f.coeff))
            .collect();
        if let Some(k) = a.iter().chain(&a_proc).position(|v| *v < 0.0) {
            return Err(err("smoothDirection", format!("gives a negative diffusivity across face {k}: not positive semi-definite")));
        }
        let dtau = if s.bandwidth > 0.0 { s.bandwidth * s.bandwidth / 4.0 / s.steps as f64 } else { 0.0 };
        let mut full = Operator {
            volume: mesh.volumes().to_vec(),
            faces: mesh.faces().iter().map(|f| [f.owner, f.neighbour]).collect(),
            da: a.iter().map(|a| dtau * a).collect(),
            proc_cell: mesh.processor_patches().iter().flat_map(|p| p.faces.iter().map(|f| f.cell)).collect(),
            da_proc: a_proc.iter().map(|a| dtau * a).collect(),
            ..Operator::default()
        };
        full.assemble();
        let n = mesh.n_cells();
        let mut cell_face_start = vec![0u32; n + 1];
        for [o, nb] in &full.faces {
            cell_face_start[*o as usize + 1] += 1;
            cell_face_start[*nb as usize + 1] += 1;
        }
        for i in 0..n {
            cell_face_start[i + 1] += cell_face_start[i];
        }
        let mut fill = cell_face_start.clone();
        let mut cell_faces = vec![0u32; cell_face_start[n] as usize];
        for (f, [o, nb]) in full.faces.iter().enumerate() {
            for c in [*o, *nb] {
                cell_faces[fill[c as usize] as usize] = f as u32;
                fill[c as usize] += 1;
            }
        }
        let layers = region_layers(&full, s.steps);
        Ok(Smoother {
            steps: if dtau > 0.0 { s.steps } else { 0 },
            tolerance: s.tolerance,
            max_iterations: s.max_iterations,
            layers,
            full,
            region: Operator::default(),
            cell_face_start,
            cell_faces,
            work: Work::default(),
        })
    }

    /// Smooth a cell field in place (an intensive quantity: per unit volume). Returns the iterations, residuals
    /// and the number of cells solved on.
    pub fn smooth(&mut self, mesh: &MeshGraph, halo: &dyn Halo, phi: &mut [f64]) -> Result<SmoothingReport> {
        let n = mesh.n_cells();
        if phi.len() != n || self.full.n() != n {
            return Err(BridgeError::usage(format!("smooth: {} values for {n} cells", phi.len())));
        }
        if let Some(i) = phi.iter().position(|v| !v.is_finite()) {
            return Err(BridgeError::usage(format!("smooth: cell {i} holds {}", phi[i])));
        }
        if self.steps == 0 {
            return Ok(SmoothingReport::default());
        }
        // OpenFOAM's residual normalisation refers to the mean over the whole mesh, however many cells are solved.
        let n_total = halo.sum(n as f64);
        let mut layers = self.layers;
        loop {
            // On small meshes the region costs more to find than it saves.
            let use_region = n >= REGION_MIN_CELLS && self.build_region(phi, layers);
            let mut report = SmoothingReport::default();
            let op = if use_region { &self.region } else { &self.full };
            let w = &mut self.work;
            if use_region {
                w.region_phi.clear();
                w.region_phi.extend(w.local.iter().map(|&c| phi[c as usize]));
            } else {
                w.region_phi.clear();
                w.region_phi.extend_from_slice(phi);
            }
            report.cells_solved = op.n();
            for _ in 0..self.steps {
                let mean = halo.sum(w.region_phi.iter().sum()) / n_total;
                let (it, res) = solve_step(op, w, mesh, halo, mean, self.tolerance, self.max_iterations)?;
                report.iterations.push(it);
                report.residuals.push(res);
                flux_update(op, w, mesh, halo);
            }
            // How much reached the region's outermost layer (zero for a whole-mesh solve).
            let (mut edge, mut total) = (0.0, 0.0);
            for (k, v) in w.region_phi.iter().enumerate() {
                let m = (v * op.volume[k]).abs();
                total += m;
                if use_region && w.layer[w.local[k] as usize] == layers {
                    edge += m;
                }
            }
            let (edge, total) = (halo.sum(edge), halo.sum(total));
            if edge <= REGION_TAIL * total {
                if use_region {
                    for (k, &c) in w.local.iter().enumerate() {
                        phi[c as usize] = w.region_phi[k];
                    }
                } else {
                    phi.copy_from_slice(&w.region_phi);
                }
                return Ok(report);
            }
            layers *= 2;
        }
    }

    /// Smooth a vector field component by component.
    pub fn smooth_vector(&mut self, mesh: &MeshGraph, halo: &dyn Halo, field: &mut [[f64; 3]]) -> Result<()> {
        let mut component = vec![0.0; field.len()];
        for k in 0..3 {
            for (c, v) in component.iter_mut().zip(field.iter()) {
                *c = v[k];
            }
            self.smooth(mesh, halo, &mut component)?;
            for (v, c) in field.iter_mut().zip(&component) {
                v[k] = *c;
            }
        }
        Ok(())
    }

    /// Mark the cells within `layers` face layers of a non-zero value or a processor face, and build the region's
    /// operator from them; false if the region would cover more than 3/4 of the mesh (then the whole is solved).
    fn build_region(&mut self, phi: &[f64], layers: u32) -> bool {
        let n = phi.len();
        let w = &mut self.work;
        w.layer.clear();
        w.layer.resize(n, u32::MAX);
        w.frontier.clear();
        for (c, v) in phi.iter().enumerate() {
            if *v != 0.0 {
                w.layer[c] = 0;
                w.frontier.push(c as u32);
            }
        }
        for &c in &self.full.proc_cell {
            if w.layer[c as usize] != 0 {
                w.layer[c as usize] = 0;
                w.frontier.push(c);
            }
        }
        let mut reached = w.frontier.len();
        let mut next = Vec::new();
        for l in 1..=layers {
            next.clear();
            for &c in &w.frontier {
                let c = c as usize;
                for &f in &self.cell_faces[self.cell_face_start[c] as usize..self.cell_face_start[c + 1] as usize] {
                    let [o, nb] = self.full.faces[f as usize];
                    let other = if o as usize == c { nb } else { o };
                    if w.layer[other as usize] == u32::MAX {
                        w.layer[other as usize] = l;
                        next.push(other);
                    }
                }
            }
            reached += next.len();
            std::mem::swap(&mut w.frontier, &mut next);
            if 4 * reached > 3 * n {
                return false;
            }
        }
        // Local numbering in mesh order, for locality.
        w.local.clear();
        let mut index = vec![u32::MAX; n];
        for c in 0..n {
            if w.layer[c] != u32::MAX {
                index[c] = w.local.len() as u32;
                w.local.push(c as u32);
            }
        }
        let r = &mut self.region;
        r.volume.clear();
        r.volume.extend(w.local.iter().map(|&c| self.full.volume[c as usize]));
        r.faces.clear();
        r.da.clear();
        for ([o, nb], d) in self.full.faces.iter().zip(&self.full.da) {
            let (lo, ln) = (index[*o as usize], index[*nb as usize]);
            if lo != u32::MAX && ln != u32::MAX {
                r.faces.push([lo, ln]);
                r.da.push(*d);
            }
        }
        r.proc_cell.clear();
        r.proc_cell.extend(self.full.proc_cell.iter().map(|&c| index[c as usize]));
        r.da_proc.clear();
        r.da_proc.extend_from_slice(&self.full.da_proc);
        r.assemble();
        true
    }
}

/// q = M p for M = V + dtau L, given q = diag p already and its sum pdp = sum diag p^2; returns this rank's p·q.
/// Each face subtracts dtau a_f p_j from q_i, and 2 dtau a_f p_i p_j from p·q.
fn add_faces(op: &Operator, w: &mut Work, mesh: &MeshGraph, halo: &dyn Halo, pdp: f64) -> f64 {
    exchange(op, mesh, halo, &w.p, &mut w.send, &mut w.recv);
    let (p, q) = (&w.p, &mut w.q);
    let mut off = 0.0;
    for ([o, n], d) in op.faces.iter().zip(&op.da) {
        let (o, n) = (*o as usize, *n as usize);
        let (po, pn) = (p[o], p[n]);
        q[o] -= d * pn;
        q[n] -= d * po;
        off += d * po * pn;
    }
    let mut off_proc = 0.0;
    for ((c, d), remote) in op.proc_cell.iter().zip(&op.da_proc).zip(&w.recv) {
        let c = *c as usize;
        q[c] -= d * remote;
        off_proc += d * p[c] * remote;
    }
    pdp - 2.0 * off - off_proc
}

/// Solve M x = V phi (phi in `w.region_phi`) by Jacobi-preconditioned conjugate gradients from x = phi, with the
/// vector updates fused into few passes over memory. `mean` is the mesh-wide mean of phi, for OpenFOAM's
/// residual normalisation: sum |Ax − A xRef| + |b − A xRef|, with A xRef = V xRef as L annihilates a uniform field;
/// cells outside the region (x = b = 0) add 2 V |xRef| each, which the sum over the mesh's volume accounts for.
fn solve_step(
    op: &Operator,
    w: &mut Work,
    mesh: &MeshGraph,
    halo: &dyn Halo,
    mean: f64,
    tolerance: f64,
    max_iterations: u32,
) -> Result<(u32, f64)> {
    let n = op.n();
    for buf in [&mut w.x, &mut w.r, &mut w.z, &mut w.p, &mut w.q] {
        buf.resize(n, 0.0);
    }
    w.x.copy_from_slice(&w.region_phi);
    w.p.copy_from_slice(&w.region_phi);
    for i in 0..n {
        w.q[i] = op.diag[i] * w.region_phi[i];
    }
    add_faces(op, w, mesh, halo, 0.0);
    let (mut norm_local, mut res_local, mut rz_local) = (0.0, 0.0, 0.0);
    let region_volume: f64 = op.volume.iter().sum();
    let outside_volume = halo.sum(mesh.volumes().iter().sum::<f64>() - region_volume);
    for i in 0..n {
        let a_ref = op.volume[i] * mean;
        let b = op.volume[i] * w.region_phi[i];
        norm_local += (w.q[i] - a_ref).abs() + (b - a_ref).abs();
        let r = b - w.q[i];
        w.r[i] = r;
        w.z[i] = r * op.inv_diag[i];
        res_local += r.abs();
        rz_local += r * w.z[i];
    }
    let norm = halo.sum(norm_local) + 2.0 * outside_volume * mean.abs() + 1e-300;
    let mut res = halo.sum(res_local) / norm;
    let mut rz = halo.sum(rz_local);
    let mut beta = 0.0;
    let mut it = 0;
    while res > tolerance && it < max_iterations {
        let mut pdp = 0.0;
        for i in 0..n {
            let p = w.z[i] + beta * w.p[i];
            w.p[i] = p;
            w.q[i] = op.diag[i] * p;
            pdp += op.diag[i] * p * p;
        }
        let pq = halo.sum(add_faces(op, w, mesh, halo, pdp));
        let alpha = rz / pq;
        let (mut res_local, mut rz_local) = (0.0, 0.0);
        for i in 0..n {
            w.x[i] += alpha * w.p[i];
            let r = w.r[i] - alpha * w.q[i];
            w.r[i] = r;
            let z = r * op.inv_diag[i];
            w.z[i] = z;
            res_local += r.abs();
            rz_local += r * z;
        }
        let rz_new = halo.sum(rz_local);
        res = halo.sum(res_local) / norm;
        beta = rz_new / rz;
        rz = rz_new;
        it += 1;
    }
    if res > tolerance {
        return Err(BridgeError::usage(format!(
            "smoothing did not converge: residual {res:e} after {it} iterations (tolerance {tolerance:e})"
        )));
    }
    Ok((it, res))
}

/// phi_i += 1 / V_i sum_f dtau a_f (x_j − x_i): the step in conservative flux form.
fn flux_update(op: &Operator, w: &mut Work, mesh: &MeshGraph, halo: &dyn Halo) {
    exchange(op, mesh, halo, &w.x, &mut w.send, &mut w.recv);
    w.q.iter_mut().for_each(|v| *v = 0.0);
    for ([o, n], d) in op.faces.iter().zip(&op.da) {
        let (o, n) = (*o as usize, *n as usize);
        let flux = d * (w.x[n] - w.x[o]);
        w.q[o] += flux;
        w.q[n] -= flux;
    }
    for ((c, d), remote) in op.proc_cell.iter().zip(&op.da_proc).zip(&w.recv) {
        let c = *c as usize;
        w.q[c] += d * (remote - w.x[c]);
    }
    for ((p, q), v) in w.region_phi.iter_mut().zip(&w.q).zip(&op.volume) {
        *p += q / v;
    }
}

/// Fill `send` with `field` at the processor-face cells and receive the neighbours' values.
/// Every rank calls it, with or without processor faces, so that halos that synchronise all ranks (threads) work.
fn exchange(op: &Operator, mesh: &MeshGraph, halo: &dyn Halo, field: &[f64], send: &mut Vec<f64>, recv: &mut Vec<f64>) {
    send.clear();
    send.extend(op.proc_cell.iter().map(|&c| field[c as usize]));
    recv.resize(op.proc_cell.len(), 0.0);
    halo.exchange(mesh, send, recv);
}

#[cfg(test)]
mod tests;
