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

/// The fluid fraction eps_f = 1 − min(eps_s, max_alpha) of each cell. The solid fraction is capped at
/// `max_alpha` (SediFoam's `maxPossibleAlpha`), so that eps_f never falls below 1 − max_alpha where smoothing
/// or a coarse mesh packs more particle volume into a cell than a packing can hold; eps_f stays in (0, 1].
/// The smoothing's iterative solution leaves errors of either sign, of the order of its tolerance times the
/// field's size, where the field is nearly zero: values down to −`noise` count as zero; a more negative or
/// non-finite eps_s is an error naming the cell.
pub fn fluid_fraction(eps_s: &[f64], max_alpha: f64, noise: f64, eps_f: &mut [f64]) -> Result<()> {
    if !(max_alpha > 0.0 && max_alpha < 1.0) {
        return Err(BridgeError::Dictionary {
            file: crate::config::CLOUD_PROPERTIES.into(),
            entry: "maxPossibleAlpha".into(),
            message: format!("{max_alpha} is not in (0, 1)"),
        });
    }
    for (i, (e, f)) in eps_s.iter().zip(eps_f.iter_mut()).enumerate() {
        if !(e.is_finite() && *e >= -noise) {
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
    /// the processor faces the operator couples: each one's cell, its dtau a_f, and its place among the mesh's
    /// processor faces (the order of the halo exchange); the whole mesh couples all of them, a region those whose
    /// cells on both sides are in the regions
    proc_cell: Vec<u32>,
    da_proc: Vec<f64>,
    proc_slot: Vec<u32>,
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
    // The vectors interleave the fields solved together: value j of cell i at k i + j.
    x: Vec<f64>,
    r: Vec<f64>,
    z: Vec<f64>,
    p: Vec<f64>,
    q: Vec<f64>,
    send: Vec<f64>,
    recv: Vec<f64>,
    /// what the halo exchange receives at all of the mesh's processor faces
    received: Vec<f64>,
    /// the field on the region, and its cells' distance (in face layers) from the particles
    region_phi: Vec<f64>,
    layer: Vec<u32>,
    local: Vec<u32>,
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
            proc_slot: (0..a_proc.len() as u32).collect(),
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
        self.smooth_many(mesh, halo, &mut [phi])
    }

    /// Smooth several cell fields at once, each as [`smooth`](Self::smooth) would: one conjugate-gradient solve
    /// per step for all of them, so that the operator is read once per iteration for every field (the solve is
    /// bound by memory traffic). The region is the one around all fields' non-zero values. The report gives, per
    /// step, the iterations of the slowest field and the largest final residual.
    pub fn smooth_many(&mut self, mesh: &MeshGraph, halo: &dyn Halo, fields: &mut [&mut [f64]]) -> Result<SmoothingReport> {
        let n = mesh.n_cells();
        let k = fields.len();
        for phi in fields.iter() {
            if phi.len() != n || self.full.n() != n {
                return Err(BridgeError::usage(format!("smooth: {} values for {n} cells", phi.len())));
            }
            if let Some(i) = phi.iter().position(|v| !v.is_finite()) {
                return Err(BridgeError::usage(format!("smooth: cell {i} holds {}", phi[i])));
            }
        }
        if self.steps == 0 || k == 0 {
            return Ok(SmoothingReport::default());
        }
        if k > MAX_FIELDS_TOGETHER {
            let (first, rest) = fields.split_at_mut(MAX_FIELDS_TOGETHER);
            let mut report = self.smooth_many(mesh, halo, first)?;
            let other = self.smooth_many(mesh, halo, rest)?;
            for (s, (i, r)) in other.iterations.iter().zip(&other.residuals).enumerate() {
                report.iterations[s] = report.iterations[s].max(*i);
                report.residuals[s] = report.residuals[s].max(*r);
            }
            report.cells_solved = report.cells_solved.max(other.cells_solved);
            return Ok(report);
        }
        // OpenFOAM's residual normalisation refers to the mean over the whole mesh, however many cells are solved.
        let n_total = halo.sum(n as f64);
        let mut layers = self.layers;
        loop {
            // On small meshes the region costs more to find than it saves.
            let use_region = self.build_region(mesh, halo, |c| fields.iter().any(|phi| phi[c] != 0.0), layers);
            let mut report = SmoothingReport::default();
            let op = if use_region { &self.region } else { &self.full };
            let w = &mut self.work;
            let m = op.n();
            // The fields on the solved cells, interleaved: value j of cell i at k i + j.
            w.region_phi.clear();
            w.region_phi.resize(m * k, 0.0);
            for (j, phi) in fields.iter().enumerate() {
                for i in 0..m {
                    w.region_phi[k * i + j] = phi[if use_region { w.local[i] as usize } else { i }];
                }
            }
            report.cells_solved = m;
            let region_volume: f64 = op.volume.iter().sum();
            let solve = Solve {
                n_total,
                outside_volume: halo.sum(mesh.volumes().iter().sum::<f64>() - region_volume),
                tolerance: self.tolerance,
                max_iterations: self.max_iterations,
            };
            for _ in 0..self.steps {
                let (it, res) = match k {
                    1 => implicit_step::<1>(op, w, mesh, halo, &solve),
                    2 => implicit_step::<2>(op, w, mesh, halo, &solve),
                    3 => implicit_step::<3>(op, w, mesh, halo, &solve),
                    _ => implicit_step::<4>(op, w, mesh, halo, &solve),
                }?;
                report.iterations.push(it);
                report.residuals.push(res);
            }
            // How much of each field reached the region's outermost layer (zero for a whole-mesh solve).
            let (mut edge, mut total) = (vec![0.0; k], vec![0.0; k]);
            for i in 0..m {
                let outermost = use_region && w.layer[w.local[i] as usize] == layers;
                for j in 0..k {
                    let mass = (w.region_phi[k * i + j] * op.volume[i]).abs();
                    total[j] += mass;
                    if outermost {
                        edge[j] += mass;
                    }
                }
            }
            halo.sum_many(&mut edge);
            halo.sum_many(&mut total);
            if (0..k).all(|j| edge[j] <= REGION_TAIL * total[j]) {
                for (j, phi) in fields.iter_mut().enumerate() {
                    if use_region {
                        for (i, &c) in w.local.iter().enumerate() {
                            phi[c as usize] = w.region_phi[k * i + j];
                        }
                    } else {
                        for i in 0..m {
                            phi[i] = w.region_phi[k * i + j];
                        }
                    }
                }
                return Ok(report);
            }
            layers *= 2;
        }
    }

    /// Smooth a vector field's three components at once.
    pub fn smooth_vector(&mut self, mesh: &MeshGraph, halo: &dyn Halo, field: &mut [[f64; 3]]) -> Result<()> {
        let mut components: [Vec<f64>; 3] = std::array::from_fn(|c| field.iter().map(|v| v[c]).collect());
        let [a, b, c] = &mut components;
        self.smooth_many(mesh, halo, &mut [a, b, c])?;
        for (i, v) in field.iter_mut().enumerate() {
            *v = [components[0][i], components[1][i], components[2][i]];
        }
        Ok(())
    }

    /// Mark the cells within `layers` face layers of a cell where `nonzero` holds, on any rank (the layers grow
    /// across processor faces, in rounds of one exchange, until no rank's change), and build the region's
    /// operator from them. A processor face is coupled when the cells on both of its sides are in their regions;
    /// otherwise it is a zero-flux border on both sides, so the integral stays exact. False (the whole mesh is
    /// solved, on every rank) if the mesh has fewer than REGION_MIN_CELLS cells or the region would cover more
    /// than 3/4 of it, on any rank. Collective.
    fn build_region(&mut self, mesh: &MeshGraph, halo: &dyn Halo, nonzero: impl Fn(usize) -> bool, layers: u32) -> bool {
        let n = mesh.n_cells();
        let small = halo.sum(if n < REGION_MIN_CELLS { 1.0 } else { 0.0 });
        if small > 0.0 {
            return false;
        }
        let w = &mut self.work;
        w.layer.clear();
        w.layer.resize(n, u32::MAX);
        let mut seeds: Vec<u32> = (0..n as u32).filter(|&c| nonzero(c as usize)).collect();
        for &c in &seeds {
            w.layer[c as usize] = 0;
        }
        let n_proc = self.full.proc_cell.len();
        loop {
            grow(&mut w.layer, &seeds, layers, &self.full.faces, &self.cell_face_start, &self.cell_faces);
            // The neighbours' layers across the processor faces seed ours one further.
            w.send.clear();
            w.send.extend(self.full.proc_cell.iter().map(|&c| f64::from(w.layer[c as usize])));
            w.recv.resize(n_proc, 0.0);
            halo.exchange(mesh, &w.send, &mut w.recv);
            seeds.clear();
            for (&c, &remote) in self.full.proc_cell.iter().zip(&w.recv) {
                let across = remote + 1.0;
                if across <= f64::from(layers) && across < f64::from(w.layer[c as usize]) {
                    w.layer[c as usize] = across as u32;
                    seeds.push(c);
                }
            }
            if halo.sum(seeds.len() as f64) == 0.0 {
                break;
            }
        }
        let reached = w.layer.iter().filter(|&&l| l != u32::MAX).count();
        if halo.sum(if 4 * reached > 3 * n { 1.0 } else { 0.0 }) > 0.0 {
            return false;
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
        // Which processor faces have their other side in the neighbour's region.
        w.send.clear();
        w.send.extend(self.full.proc_cell.iter().map(|&c| if index[c as usize] != u32::MAX { 1.0 } else { 0.0 }));
        halo.exchange(mesh, &w.send, &mut w.recv);
        r.proc_cell.clear();
        r.da_proc.clear();
        r.proc_slot.clear();
        for (f, &c) in self.full.proc_cell.iter().enumerate() {
            if index[c as usize] != u32::MAX && w.recv[f] == 1.0 {
                r.proc_cell.push(index[c as usize]);
                r.da_proc.push(self.full.da_proc[f]);
                r.proc_slot.push(f as u32);
            }
        }
        r.assemble();
        true
    }
}

/// Breadth-first growth of face-layer distances: from `seeds` (whose `layer` is set), every cell within `layers`
/// gets its distance in face layers to the nearest seed, or keeps a smaller one it had.
fn grow(layer: &mut [u32], seeds: &[u32], layers: u32, faces: &[[u32; 2]], cell_face_start: &[u32], cell_faces: &[u32]) {
    // Buckets by layer: seeds may start at different layers (those seeded across processor faces).
    let mut buckets: Vec<Vec<u32>> = vec![Vec::new(); layers as usize + 1];
    for &c in seeds {
        buckets[layer[c as usize] as usize].push(c);
    }
    for l in 0..layers as usize {
        let current = std::mem::take(&mut buckets[l]);
        for c in current {
            if layer[c as usize] as usize != l {
                continue; // reached at a smaller layer since
            }
            for &f in &cell_faces[cell_face_start[c as usize] as usize..cell_face_start[c as usize + 1] as usize] {
                let [o, nb] = faces[f as usize];
                let other = if o == c { nb } else { o };
                if layer[other as usize] > l as u32 + 1 {
                    layer[other as usize] = l as u32 + 1;
                    buckets[l + 1].push(other);
                }
            }
        }
    }
}

/// q = M p for M = V + dtau L, for the k interleaved fields of `w.p`, given q = diag p already and each field's
/// sum pdp = sum diag p^2 in `pq`; leaves each field's p·q on this rank in `pq`. Each face subtracts
/// dtau a_f p_j from q_i, and 2 dtau a_f p_i p_j from p·q.
fn add_faces<const K: usize>(op: &Operator, w: &mut Work, mesh: &MeshGraph, halo: &dyn Halo, pq: &mut [f64; K]) {
    let k = K;
    exchange(op, mesh, halo, &w.p, k, &mut w.send, &mut w.recv, &mut w.received);
    let (p, q) = (&w.p, &mut w.q);
    let mut off = [0.0; K];
    for ([o, n], d) in op.faces.iter().zip(&op.da) {
        let (o, n) = (k * *o as usize, k * *n as usize);
        for j in 0..k {
            let (po, pn) = (p[o + j], p[n + j]);
            q[o + j] -= d * pn;
            q[n + j] -= d * po;
            off[j] += 2.0 * d * po * pn;
        }
    }
    for (f, (c, d)) in op.proc_cell.iter().zip(&op.da_proc).enumerate() {
        let c = k * *c as usize;
        for j in 0..k {
            let remote = w.recv[k * f + j];
            q[c + j] -= d * remote;
            off[j] += d * p[c + j] * remote;
        }
    }
    for j in 0..k {
        pq[j] -= off[j];
    }
}

/// Fields solved together at most: the kernels are compiled for 1 to 4 interleaved fields.
const MAX_FIELDS_TOGETHER: usize = 4;

/// What every implicit step of a smoothing shares: the mesh-wide cell count and the volume outside the solved
/// cells (for the residual's normalisation), and the solver's limits.
struct Solve {
    n_total: f64,
    outside_volume: f64,
    tolerance: f64,
    max_iterations: u32,
}

/// One backward-Euler step of K interleaved fields: solve, then the conservative update.
fn implicit_step<const K: usize>(op: &Operator, w: &mut Work, mesh: &MeshGraph, halo: &dyn Halo, solve: &Solve) -> Result<(u32, f64)> {
    let mut mean = [0.0; K];
    for cell in w.region_phi.chunks_exact(K) {
        for j in 0..K {
            mean[j] += cell[j];
        }
    }
    halo.sum_many(&mut mean);
    mean.iter_mut().for_each(|s| *s /= solve.n_total);
    let result = solve_step::<K>(op, w, mesh, halo, &mean, solve)?;
    flux_update::<K>(op, w, mesh, halo);
    Ok(result)
}

/// Solve M x_j = V phi_j for each of the k interleaved fields of `w.region_phi` by Jacobi-preconditioned
/// conjugate gradients from x = phi, the fields in lockstep (one pass over the operator per iteration for all)
/// and the vector updates fused into few passes over memory; a field stops where it has converged. `mean[j]` is
/// the mesh-wide mean of field j, for OpenFOAM's residual normalisation: sum |Ax − A xRef| + |b − A xRef|, with
/// A xRef = V xRef as L annihilates a uniform field; cells outside the region (x = b = 0) add 2 V |xRef| each,
/// which the sum over the mesh's volume accounts for. Returns the iterations of the slowest field and the
/// largest final residual.
fn solve_step<const K: usize>(
    op: &Operator,
    w: &mut Work,
    mesh: &MeshGraph,
    halo: &dyn Halo,
    mean: &[f64; K],
    solve: &Solve,
) -> Result<(u32, f64)> {
    let (n, k) = (op.n(), K);
    let (tolerance, max_iterations) = (solve.tolerance, solve.max_iterations);
    for buf in [&mut w.x, &mut w.r, &mut w.z, &mut w.p, &mut w.q] {
        buf.resize(n * k, 0.0);
    }
    w.x.copy_from_slice(&w.region_phi);
    w.p.copy_from_slice(&w.region_phi);
    for i in 0..n {
        for j in 0..k {
            w.q[k * i + j] = op.diag[i] * w.region_phi[k * i + j];
        }
    }
    let mut scratch = [0.0; K];
    add_faces::<K>(op, w, mesh, halo, &mut scratch);
    // per field: normalisation, residual, r·z
    let (mut norm, mut res, mut rz) = ([0.0; K], [0.0; K], [0.0; K]);
    for i in 0..n {
        for j in 0..k {
            let a = k * i + j;
            let a_ref = op.volume[i] * mean[j];
            let b = op.volume[i] * w.region_phi[a];
            norm[j] += (w.q[a] - a_ref).abs() + (b - a_ref).abs();
            let r = b - w.q[a];
            w.r[a] = r;
            w.z[a] = r * op.inv_diag[i];
            res[j] += r.abs();
            rz[j] += r * w.z[a];
        }
    }
    halo.sum_many(&mut norm);
    halo.sum_many(&mut res);
    halo.sum_many(&mut rz);
    for j in 0..k {
        norm[j] += 2.0 * solve.outside_volume * mean[j].abs() + 1e-300;
        res[j] /= norm[j];
    }
    let mut active: [bool; K] = std::array::from_fn(|j| res[j] > tolerance);
    let mut beta = [0.0; K];
    let mut it = 0;
    while active.iter().any(|a| *a) && it < max_iterations {
        let mut pq = [0.0; K];
        for i in 0..n {
            for j in 0..k {
                let a = k * i + j;
                let p = if active[j] { w.z[a] + beta[j] * w.p[a] } else { 0.0 };
                w.p[a] = p;
                w.q[a] = op.diag[i] * p;
                pq[j] += op.diag[i] * p * p;
            }
        }
        add_faces::<K>(op, w, mesh, halo, &mut pq);
        halo.sum_many(&mut pq);
        let alpha: [f64; K] = std::array::from_fn(|j| if active[j] { rz[j] / pq[j] } else { 0.0 });
        let (mut res_local, mut rz_local) = ([0.0; K], [0.0; K]);
        for i in 0..n {
            for j in 0..k {
                let a = k * i + j;
                w.x[a] += alpha[j] * w.p[a];
                let r = w.r[a] - alpha[j] * w.q[a];
                w.r[a] = r;
                let z = r * op.inv_diag[i];
                w.z[a] = z;
                res_local[j] += r.abs();
                rz_local[j] += r * z;
            }
        }
        halo.sum_many(&mut rz_local);
        halo.sum_many(&mut res_local);
        for j in 0..k {
            if active[j] {
                res[j] = res_local[j] / norm[j];
                beta[j] = rz_local[j] / rz[j];
                rz[j] = rz_local[j];
                active[j] = res[j] > tolerance;
            }
        }
        it += 1;
    }
    let worst = res.iter().cloned().fold(0.0, f64::max);
    if worst > tolerance {
        return Err(BridgeError::usage(format!(
            "smoothing did not converge: residual {worst:e} after {it} iterations (tolerance {tolerance:e})"
        )));
    }
    Ok((it, worst))
}

/// phi_i += 1 / V_i sum_f dtau a_f (x_j − x_i) for each interleaved field: the step in conservative flux form.
fn flux_update<const K: usize>(op: &Operator, w: &mut Work, mesh: &MeshGraph, halo: &dyn Halo) {
    let k = K;
    exchange(op, mesh, halo, &w.x, k, &mut w.send, &mut w.recv, &mut w.received);
    w.q.iter_mut().for_each(|v| *v = 0.0);
    for ([o, n], d) in op.faces.iter().zip(&op.da) {
        let (o, n) = (k * *o as usize, k * *n as usize);
        for j in 0..k {
            let flux = d * (w.x[n + j] - w.x[o + j]);
            w.q[o + j] += flux;
            w.q[n + j] -= flux;
        }
    }
    for (f, (c, d)) in op.proc_cell.iter().zip(&op.da_proc).enumerate() {
        let c = k * *c as usize;
        for j in 0..k {
            w.q[c + j] += d * (w.recv[k * f + j] - w.x[c + j]);
        }
    }
    for i in 0..op.n() {
        for j in 0..k {
            w.region_phi[k * i + j] += w.q[k * i + j] / op.volume[i];
        }
    }
}

/// Send the k interleaved fields of `field` at the operator's processor-face cells (zero at the mesh's other
/// processor faces) and receive the neighbours' values for those faces, interleaved the same way, one exchange
/// per field. Every rank calls it, with or without processor faces, so that halos that synchronise all ranks
/// (threads) work.
#[allow(clippy::too_many_arguments)]
fn exchange(
    op: &Operator,
    mesh: &MeshGraph,
    halo: &dyn Halo,
    field: &[f64],
    k: usize,
    send: &mut Vec<f64>,
    recv: &mut Vec<f64>,
    received: &mut Vec<f64>,
) {
    let all = mesh.n_processor_faces();
    recv.resize(op.proc_cell.len() * k, 0.0);
    received.resize(all, 0.0);
    for j in 0..k {
        send.clear();
        send.resize(all, 0.0);
        for (&c, &slot) in op.proc_cell.iter().zip(&op.proc_slot) {
            send[slot as usize] = field[k * c as usize + j];
        }
        halo.exchange(mesh, send, received);
        for (f, &slot) in op.proc_slot.iter().enumerate() {
            recv[k * f + j] = received[slot as usize];
        }
    }
}

#[cfg(test)]
mod tests;
