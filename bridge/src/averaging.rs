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

/// What a smoothing did.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct SmoothingReport {
    /// Conjugate-gradient iterations of each step.
    pub iterations: Vec<u32>,
    /// Final normalised residual of each step.
    pub residuals: Vec<f64>,
}

/// A smoothing operator prepared for one mesh: the face coefficients dtau a_f, with a_f = n·D·n |S_f|/|d|, in
/// compact arrays, and work space.
pub struct Smoother {
    dtau: f64,
    steps: u32,
    tolerance: f64,
    max_iterations: u32,
    /// (owner, neighbour) of the internal and cyclic faces, and their dtau a_f
    cells: Vec<[u32; 2]>,
    da: Vec<f64>,
    /// the cell of each processor face, and its dtau a_f
    proc_cell: Vec<u32>,
    da_proc: Vec<f64>,
    /// V_i + dtau sum_f a_f, the diagonal, and its inverse (the Jacobi preconditioner)
    diag: Vec<f64>,
    inv_diag: Vec<f64>,
    work: Work,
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
}

fn normal_coefficient(tensor: &[[f64; 3]; 3], n: &[f64; 3]) -> f64 {
    (0..3).map(|i| n[i] * (0..3).map(|j| tensor[i][j] * n[j]).sum::<f64>()).sum()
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
        let cells: Vec<[u32; 2]> = mesh.faces().iter().map(|f| [f.owner, f.neighbour]).collect();
        let da: Vec<f64> = a.iter().map(|a| dtau * a).collect();
        let proc_cell: Vec<u32> = mesh.processor_patches().iter().flat_map(|p| p.faces.iter().map(|f| f.cell)).collect();
        let da_proc: Vec<f64> = a_proc.iter().map(|a| dtau * a).collect();
        let mut diag = mesh.volumes().to_vec();
        for ([o, n], d) in cells.iter().zip(&da) {
            diag[*o as usize] += d;
            diag[*n as usize] += d;
        }
        for (c, d) in proc_cell.iter().zip(&da_proc) {
            diag[*c as usize] += d;
        }
        let inv_diag = diag.iter().map(|d| 1.0 / d).collect();
        Ok(Smoother {
            dtau,
            steps: if dtau > 0.0 { s.steps } else { 0 },
            tolerance: s.tolerance,
            max_iterations: s.max_iterations,
            cells,
            da,
            proc_cell,
            da_proc,
            diag,
            inv_diag,
            work: Work::default(),
        })
    }

    /// Smooth a cell field in place (an intensive quantity: per unit volume). Returns the iterations and residuals.
    pub fn smooth(&mut self, mesh: &MeshGraph, halo: &dyn Halo, phi: &mut [f64]) -> Result<SmoothingReport> {
        let n = mesh.n_cells();
        if phi.len() != n || self.diag.len() != n {
            return Err(BridgeError::usage(format!("smooth: {} values for {n} cells", phi.len())));
        }
        if let Some(i) = phi.iter().position(|v| !v.is_finite()) {
            return Err(BridgeError::usage(format!("smooth: cell {i} holds {}", phi[i])));
        }
        let mut report = SmoothingReport::default();
        for buf in [&mut self.work.x, &mut self.work.r, &mut self.work.z, &mut self.work.p, &mut self.work.q] {
            buf.resize(n, 0.0);
        }
        for _ in 0..self.steps {
            let (iterations, residual) = self.solve_step(mesh, halo, phi)?;
            report.iterations.push(iterations);
            report.residuals.push(residual);
            self.flux_update(mesh, halo, phi);
        }
        Ok(report)
    }

    /// q = M p for M = V + dtau L; returns this rank's part of p·q. The diagonal part is done by the caller's
    /// loop (`q = diag p`, with its sum of diag p^2 in `pdp`), this adds the faces: each face subtracts
    /// dtau a_f p_j from q_i, and 2 dtau a_f p_i p_j from p·q.
    fn add_faces(&mut self, mesh: &MeshGraph, halo: &dyn Halo, pdp: f64) -> f64 {
        let w = &mut self.work;
        exchange(mesh, halo, &w.p, &mut w.send, &mut w.recv);
        let (p, q) = (&w.p, &mut w.q);
        let mut off = 0.0;
        for ([o, n], d) in self.cells.iter().zip(&self.da) {
            let (o, n) = (*o as usize, *n as usize);
            let (po, pn) = (p[o], p[n]);
            q[o] -= d * pn;
            q[n] -= d * po;
            off += d * po * pn;
        }
        let mut off_proc = 0.0;
        for ((c, d), remote) in self.proc_cell.iter().zip(&self.da_proc).zip(&w.recv) {
            let c = *c as usize;
            q[c] -= d * remote;
            off_proc += d * p[c] * remote;
        }
        pdp - 2.0 * off - off_proc
    }

    /// Solve (V + dtau L) x = V phi by Jacobi-preconditioned conjugate gradients from x = phi, with the vector
    /// updates fused into few passes over memory (the solve is bound by memory traffic).
    fn solve_step(&mut self, mesh: &MeshGraph, halo: &dyn Halo, phi: &[f64]) -> Result<(u32, f64)> {
        let n = phi.len();
        let vol = mesh.volumes();
        {
            let w = &mut self.work;
            w.x.copy_from_slice(phi);
            w.p.copy_from_slice(phi);
            for i in 0..n {
                w.q[i] = self.diag[i] * phi[i];
            }
        }
        self.add_faces(mesh, halo, 0.0);
        // OpenFOAM's normalisation: sum |Ax − A xRef| + |b − A xRef|, xRef the mean of x; A xRef = V xRef,
        // because L annihilates a uniform field.
        let mean = halo.sum(phi.iter().sum()) / halo.sum(n as f64);
        let (mut norm_local, mut res_local, mut rz_local) = (0.0, 0.0, 0.0);
        {
            let w = &mut self.work;
            for i in 0..n {
                let a_ref = vol[i] * mean;
                let b = vol[i] * phi[i];
                norm_local += (w.q[i] - a_ref).abs() + (b - a_ref).abs();
                let r = b - w.q[i];
                w.r[i] = r;
                w.z[i] = r * self.inv_diag[i];
                res_local += r.abs();
                rz_local += r * w.z[i];
            }
        }
        let norm = halo.sum(norm_local) + 1e-300;
        let mut res = halo.sum(res_local) / norm;
        let mut rz = halo.sum(rz_local);
        let mut beta = 0.0;
        let mut it = 0;
        while res > self.tolerance && it < self.max_iterations {
            let mut pdp = 0.0;
            {
                let w = &mut self.work;
                for i in 0..n {
                    let p = w.z[i] + beta * w.p[i];
                    w.p[i] = p;
                    w.q[i] = self.diag[i] * p;
                    pdp += self.diag[i] * p * p;
                }
            }
            let pq = halo.sum(self.add_faces(mesh, halo, pdp));
            let alpha = rz / pq;
            let (mut res_local, mut rz_local) = (0.0, 0.0);
            {
                let w = &mut self.work;
                for i in 0..n {
                    w.x[i] += alpha * w.p[i];
                    let r = w.r[i] - alpha * w.q[i];
                    w.r[i] = r;
                    let z = r * self.inv_diag[i];
                    w.z[i] = z;
                    res_local += r.abs();
                    rz_local += r * z;
                }
            }
            let rz_new = halo.sum(rz_local);
            res = halo.sum(res_local) / norm;
            beta = rz_new / rz;
            rz = rz_new;
            it += 1;
        }
        if res > self.tolerance {
            return Err(BridgeError::usage(format!(
                "smoothing did not converge: residual {res:e} after {it} iterations (tolerance {:e})",
                self.tolerance
            )));
        }
        Ok((it, res))
    }

    /// phi_i += 1 / V_i sum_f dtau a_f (x_j − x_i): the step in conservative flux form.
    fn flux_update(&mut self, mesh: &MeshGraph, halo: &dyn Halo, phi: &mut [f64]) {
        let w = &mut self.work;
        exchange(mesh, halo, &w.x, &mut w.send, &mut w.recv);
        w.q.iter_mut().for_each(|v| *v = 0.0);
        for ([o, n], d) in self.cells.iter().zip(&self.da) {
            let (o, n) = (*o as usize, *n as usize);
            let flux = d * (w.x[n] - w.x[o]);
            w.q[o] += flux;
            w.q[n] -= flux;
        }
        for ((c, d), remote) in self.proc_cell.iter().zip(&self.da_proc).zip(&w.recv) {
            let c = *c as usize;
            w.q[c] += d * (remote - w.x[c]);
        }
        for ((p, q), v) in phi.iter_mut().zip(&w.q).zip(mesh.volumes()) {
            *p += q / v;
        }
    }
}

/// Fill `send` with `field` at this rank's processor-face cells and receive the neighbours' values.
fn exchange(mesh: &MeshGraph, halo: &dyn Halo, field: &[f64], send: &mut Vec<f64>, recv: &mut Vec<f64>) {
    let m = mesh.n_processor_faces();
    if m == 0 {
        return;
    }
    send.clear();
    send.extend(mesh.processor_patches().iter().flat_map(|p| p.faces.iter().map(|f| field[f.cell as usize])));
    recv.resize(m, 0.0);
    halo.exchange(mesh, send, recv);
}

#[cfg(test)]
mod tests;
