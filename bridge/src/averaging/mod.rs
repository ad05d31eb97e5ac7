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
use crate::mesh::MeshGraph;
use crate::parallel::Comm;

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
            file: crate::error::CLOUD_PROPERTIES.into(),
            entry: "maxPossibleAlpha".into(),
            message: format!("{max_alpha} is not in (0, 1)"),
        });
    }
    for (i, (e, f)) in eps_s.iter().zip(eps_f.iter_mut()).enumerate() {
        if !(e.is_finite() && *e >= -noise) {
            return Err(BridgeError::Numerical(format!("cell {i}: solid fraction {e} is not a non-negative number")));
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

/// Most conjugate-gradient iterations of one implicit step: a guard against a solve that cannot converge (the
/// smoothing needs about 30 at its default tolerance on the sheet-flow meshes).
pub const MAX_ITERATIONS: u32 = 1000;

impl Smoothing {
    /// Isotropic smoothing of bandwidth `bandwidth` (m) in `steps` steps, each converged to `tolerance`. (The
    /// coupling's defaults are those of `constant/cloudProperties`, in `CouplingConfig`.)
    pub fn isotropic(bandwidth: f64, steps: u32, tolerance: f64) -> Self {
        Smoothing {
            bandwidth,
            steps,
            tensor: [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]],
            tolerance,
            max_iterations: MAX_ITERATIONS,
        }
    }
}

/// The mesh's diffusion graph in its own numbering, as the smoothing was set up: what regions are cut from.
#[derive(Default)]
struct MeshDiffusion {
    volume: Vec<f64>,
    /// (owner, neighbour) of the faces between cells of this rank, and their dtau a_f
    faces: Vec<[u32; 2]>,
    da: Vec<f64>,
    /// each processor face's cell and dtau a_f, in the mesh's order of processor faces (the halo's)
    proc_cell: Vec<u32>,
    da_proc: Vec<f64>,
    /// cell -> faces (indices into `faces`), for growing regions
    cell_face_start: Vec<u32>,
    cell_faces: Vec<u32>,
}

/// The implicit operator M = V + dtau L of one backward-Euler step on a set of cells (the whole mesh, or the
/// region around the particles), in compact arrays numbered line after line of its preconditioner ([`Lines`]),
/// so that the lines' sweeps run through memory in order: the solve is bound by memory traffic.
#[derive(Default)]
struct Operator {
    /// the mesh cell of each of the operator's cells
    cells: Vec<u32>,
    volume: Vec<f64>,
    /// (owner, neighbour) of the faces between cells of the set, and their dtau a_f, by their first cell
    faces: Vec<[u32; 2]>,
    da: Vec<f64>,
    /// the processor faces the operator couples: each one's cell, its dtau a_f, and its place among the mesh's
    /// processor faces (the order of the halo exchange); the whole mesh couples all of them, a region those whose
    /// cells on both sides are in the regions
    proc_cell: Vec<u32>,
    da_proc: Vec<f64>,
    proc_slot: Vec<u32>,
    /// V_i + dtau sum_f a_f
    diag: Vec<f64>,
    /// the preconditioner
    lines: Lines,
}

impl Operator {
    /// The operator on the mesh cells `local` (in mesh order) of `mesh`, coupling the processor faces `f` for
    /// which `coupled(f)`, renumbered along its lines.
    fn restrict(&mut self, mesh: &MeshDiffusion, local: &[u32], coupled: impl Fn(usize) -> bool) {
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
        let order = self.lines.build(&diag, &faces, &da);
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
    }

    fn n(&self) -> usize {
        self.volume.len()
    }
}

/// The conjugate gradients' preconditioner: block Jacobi whose blocks are lines of strongly coupled cells, each
/// solved exactly (a tridiagonal system, by its LDL^T factors). On the sheet-flow meshes the cells in the bed are
/// several times flatter than wide, so that dtau a_f / V is about 3 across their top and bottom faces and 0.2
/// across the others: lines through the top and bottom faces take up the stiff direction whole, and the
/// iterations need only resolve the weak coupling across the lines (Mavriplis' line-implicit relaxation). A face
/// joins a line when it is among the two most strongly coupled faces of both its cells, so that each cell has at
/// most two line neighbours; a closed loop (a periodic direction) is cut once. A cell in no line is a block of
/// one: Jacobi. The blocks are diagonal blocks of M, so the preconditioner is symmetric positive definite as M is.
#[derive(Default)]
struct Lines {
    /// l_i = M(c_{i−1}, c_i) / d_{i−1} at each cell in line order (0 at the first cell of a line)
    lower: Vec<f64>,
    /// 1 / d_i, the inverse pivots d_i = M(c_i, c_i) − l_i M(c_{i−1}, c_i)
    inv_pivot: Vec<f64>,
}

impl Lines {
    /// The lines of M given by its diagonal and faces; returns the cells line after line, in order along each,
    /// the order in which `lower` and `inv_pivot` are kept.
    fn build(&mut self, diag: &[f64], faces: &[[u32; 2]], da: &[f64]) -> Vec<u32> {
        let n = diag.len();
        const NONE: u32 = u32::MAX;
        // each cell's two most strongly coupled faces
        let mut best = vec![[NONE; 2]; n];
        let stronger = |f: u32, g: u32| g == NONE || da[f as usize] > da[g as usize];
        for (f, [o, nb]) in faces.iter().enumerate() {
            for c in [*o, *nb] {
                let b = &mut best[c as usize];
                let f = f as u32;
                if stronger(f, b[0]) {
                    b[1] = b[0];
                    b[0] = f;
                } else if stronger(f, b[1]) {
                    b[1] = f;
                }
            }
        }
        // line neighbours and the coupling to each
        let mut next = vec![[NONE; 2]; n];
        let mut coupling = vec![[0.0; 2]; n];
        for (f, ([o, nb], d)) in faces.iter().zip(da).enumerate() {
            let f = f as u32;
            let (o, nb) = (*o as usize, *nb as usize);
            if *d <= 0.0 || !best[o].contains(&f) || !best[nb].contains(&f) || next[o].contains(&(nb as u32)) {
                continue;
            }
            let (so, sn) = (next[o].iter().position(|&x| x == NONE), next[nb].iter().position(|&x| x == NONE));
            if let (Some(so), Some(sn)) = (so, sn) {
                next[o][so] = nb as u32;
                coupling[o][so] = -d;
                next[nb][sn] = o as u32;
                coupling[nb][sn] = -d;
            }
        }
        let mut order = Vec::with_capacity(n);
        self.lower.clear();
        self.inv_pivot.clear();
        let mut placed = vec![false; n];
        let ends = (0..n).filter(|&c| next[c][1] == NONE);
        // open lines from one of their ends, then the closed loops from any of their cells
        for start in ends.chain(0..n) {
            if placed[start] {
                continue;
            }
            let (mut c, mut previous, mut a) = (start, NONE, 0.0);
            let mut pivot = 0.0;
            loop {
                placed[c] = true;
                let l = if previous == NONE { 0.0 } else { a / pivot };
                pivot = diag[c] - l * a;
                order.push(c as u32);
                self.lower.push(l);
                self.inv_pivot.push(1.0 / pivot);
                let step =
                    (0..2).find(|&s| next[c][s] != NONE && next[c][s] != previous && !placed[next[c][s] as usize]);
                match step {
                    Some(s) => {
                        previous = c as u32;
                        a = coupling[c][s];
                        c = next[c][s] as usize;
                    }
                    None => break,
                }
            }
        }
        order
    }

    /// z = P^(−1) r for K interleaved fields; returns each field's r·z on this rank.
    fn apply<const K: usize>(&self, r: &[[f64; K]], z: &mut [[f64; K]]) -> [f64; K] {
        // forward: y_i = r_i − l_i y_(i−1), in z
        let mut y = [0.0; K];
        for ((rc, zc), &l) in r.iter().zip(z.iter_mut()).zip(&self.lower) {
            for j in 0..K {
                y[j] = rc[j] - l * y[j];
            }
            *zc = y;
        }
        // backward: z_i = y_i / d_i − l_(i+1) z_(i+1)
        let mut rz = [0.0; K];
        let mut after = [0.0; K];
        let mut l_after = 0.0;
        for (((rc, zc), &l), &inv) in r.iter().zip(z.iter_mut()).zip(&self.lower).zip(&self.inv_pivot).rev() {
            for j in 0..K {
                after[j] = zc[j] * inv - l_after * after[j];
                rz[j] += rc[j] * after[j];
            }
            *zc = after;
            l_after = l;
        }
        rz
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
    halo: HaloBuffers,
    /// the field on the region, and its cells' distance (in face layers) from the particles
    region_phi: Vec<f64>,
    layer: Vec<u32>,
}

/// A smoothing on a region starts from the layers in which the last one's mass fell below this fraction of the
/// tail (or from the bound, the first time): a margin for the deposits' spread changing between calls, as they
/// do between coupling steps. Should the outermost layer then still hold more than the tail, the layers are
/// doubled and the smoothing redone, as from the bound.
const LAYERS_MARGIN: f64 = 0.1;

/// Meshes (this rank's part) below this many cells are always solved whole: finding a region costs about one
/// conjugate-gradient iteration. The reduced Case 1 (6,480 cells a rank, the bed in its lowest 40 of 180 layers)
/// runs 18% more CFD steps per second with its regions than solved whole.
const REGION_MIN_CELLS: usize = 2_000;

/// Mass a smoothing may leave beyond its region, relative to the total: the region around the particles grows
/// until its outermost layer holds less than 1e-3 times the solver's tolerance of the total (1e-7 at the default
/// `diffusionTolerance` 1e-4), three orders of magnitude below what the solution's own error may be, and never
/// less than 1e-14, near round-off.
fn region_tail(tolerance: f64) -> f64 {
    (1e-3 * tolerance).max(1e-14)
}

fn normal_coefficient(tensor: &[[f64; 3]; 3], n: &[f64; 3]) -> f64 {
    (0..3).map(|i| n[i] * (0..3).map(|j| tensor[i][j] * n[j]).sum::<f64>()).sum()
}

/// Face layers beyond which n backward-Euler steps leave less than `tail` of the mass. One step's kernel
/// decays by e^(−mu) per layer, cosh(mu) = 1 + 1 / (2 lambda), lambda = max over faces of dtau a_f / V (the
/// one-dimensional resolvent, worst face); n steps convolve n such kernels, which leaves at most
/// C(m + n − 1, n − 1) e^(−mu m) at m layers.
fn region_layers(op: &MeshDiffusion, steps: u32, tail: f64) -> u32 {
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
    let ln_tail = tail.ln();
    let ln_choose = |m: f64| -> f64 { (1..steps).map(|k| ((m + k as f64) / k as f64).ln()).sum() };
    (1..100_000).find(|&m| ln_choose(m as f64) - mu * m as f64 <= ln_tail).unwrap_or(100_000)
}

/// A smoothing prepared for one mesh.
///
/// Smoothing spreads each deposit over a few bandwidths only: cells far from every particle receive nothing
/// measurable. So each call solves on the region of the cells within K face layers of a non-zero value (and of
/// the processor faces, whose other side may hold particles), with zero flux at its border. K bounds the layers
/// beyond which the steps leave less than [`region_tail`] of the mass ([`region_layers`]); if the
/// region's outermost layer still holds more than that, K is doubled and the smoothing redone. Beyond the region
/// the field stays exactly zero. When the region would cover more than three quarters of the mesh, or the mesh has
/// fewer than REGION_MIN_CELLS cells, the whole mesh is solved.
pub struct Smoother {
    steps: u32,
    tolerance: f64,
    max_iterations: u32,
    layers: u32,
    mesh: MeshDiffusion,
    full: Operator,
    region: Operator,
    /// the layers the last smoothing on a region needed: where its kernels' mass fell below LAYERS_MARGIN times
    /// the tail (the bound `layers` is about 1.5 times too many on the sheet-flow meshes)
    layers_needed: Option<u32>,
    /// the seeds and layers of the last region, and whether it was used (false: the whole mesh was solved)
    last_region: Option<(Vec<u32>, u32, bool)>,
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
            file: crate::error::CLOUD_PROPERTIES.into(),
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
            return Err(err(
                "smoothDirection",
                format!("gives a negative diffusivity across face {k}: not positive semi-definite"),
            ));
        }
        let dtau = if s.bandwidth > 0.0 { s.bandwidth * s.bandwidth / 4.0 / s.steps as f64 } else { 0.0 };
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
        let diffusion = MeshDiffusion {
            volume: mesh.volumes().to_vec(),
            faces,
            da: a.iter().map(|a| dtau * a).collect(),
            proc_cell: mesh.processor_patches().iter().flat_map(|p| p.faces.iter().map(|f| f.cell)).collect(),
            da_proc: a_proc.iter().map(|a| dtau * a).collect(),
            cell_face_start,
            cell_faces,
        };
        let mut full = Operator::default();
        full.restrict(&diffusion, &(0..n as u32).collect::<Vec<_>>(), |_| true);
        let layers = region_layers(&diffusion, s.steps, region_tail(s.tolerance));
        Ok(Smoother {
            steps: if dtau > 0.0 { s.steps } else { 0 },
            tolerance: s.tolerance,
            max_iterations: s.max_iterations,
            layers,
            mesh: diffusion,
            full,
            region: Operator::default(),
            layers_needed: None,
            last_region: None,
            work: Work::default(),
        })
    }

    /// The face layers the next smoothing on a region starts from, as the last one found them (None: the bound).
    /// It is the smoothing's only state between calls: a restart that sets it back with
    /// [`resume_layers`](Self::resume_layers) smooths exactly as the uninterrupted run.
    pub fn layers_needed(&self) -> Option<u32> {
        self.layers_needed
    }

    /// Start the next smoothing from these layers (see [`layers_needed`](Self::layers_needed)).
    pub fn resume_layers(&mut self, layers: Option<u32>) {
        self.layers_needed = layers.map(|l| l.clamp(1, self.layers.max(1)));
    }

    /// Smooth a cell field in place (an intensive quantity: per unit volume). Returns the iterations, residuals
    /// and the number of cells solved on.
    pub fn smooth(&mut self, mesh: &MeshGraph, halo: &dyn Comm, phi: &mut [f64]) -> Result<SmoothingReport> {
        self.smooth_many(mesh, halo, &mut [phi])
    }

    /// Smooth several cell fields at once, each as [`smooth`](Self::smooth) would: one conjugate-gradient solve
    /// per step for up to eight of them, so that the operator is read once per iteration for every field (the
    /// solve is bound by memory traffic). The region is the one around all fields' non-zero values. The report
    /// gives, per step, the iterations of the slowest field and the largest final residual.
    pub fn smooth_many(
        &mut self,
        mesh: &MeshGraph,
        halo: &dyn Comm,
        fields: &mut [&mut [f64]],
    ) -> Result<SmoothingReport> {
        self.smooth_alongside(mesh, halo, fields, &mut [])
    }

    /// Smooth `fields` as [`smooth_many`](Self::smooth_many) does, and `alongside` with them on the same cells:
    /// the region around the non-zero values of `fields` only, with zero flux at its border, and zero beyond.
    /// An `alongside` field is so smoothed exactly where the kernels of `fields`' deposits reach (to the
    /// region's tail) and is meant to be read there only: sampling a cell field through the kernel at the
    /// deposits, as the particles' pressure gradient is. The smoothing is self-adjoint on the region as on the
    /// mesh, so that sum_c V_c phi_c (S g)_c = sum_c V_c (S phi)_c g_c holds to the solver's tolerance.
    pub fn smooth_alongside(
        &mut self,
        mesh: &MeshGraph,
        halo: &dyn Comm,
        fields: &mut [&mut [f64]],
        alongside: &mut [&mut [f64]],
    ) -> Result<SmoothingReport> {
        let n = mesh.n_cells();
        for phi in fields.iter().chain(alongside.iter()) {
            if phi.len() != n || self.full.n() != n {
                return Err(BridgeError::usage(format!("smooth: {} values for {n} cells", phi.len())));
            }
            if let Some(i) = phi.iter().position(|v| !v.is_finite()) {
                return Err(BridgeError::usage(format!("smooth: cell {i} holds {}", phi[i])));
            }
        }
        let deposits = fields.len();
        if self.steps == 0 || deposits + alongside.len() == 0 {
            return Ok(SmoothingReport::default());
        }
        // OpenFOAM's residual normalisation refers to the mean over the whole mesh, however many cells are solved.
        let n_total = halo.sum(n as f64);
        let tail = region_tail(self.tolerance);
        let mut layers = self.layers_needed.unwrap_or(self.layers);
        loop {
            // On small meshes the region costs more to find than it saves.
            let use_region = self.build_region(mesh, halo, |c| fields.iter().any(|phi| phi[c] != 0.0), layers);
            let op = if use_region { &self.region } else { &self.full };
            let w = &mut self.work;
            let m = op.n();
            let cells = &op.cells;
            // Every field on the solved cells.
            let mut solved: Vec<Vec<f64>> = fields
                .iter()
                .chain(alongside.iter())
                .map(|phi| cells.iter().map(|&c| phi[c as usize]).collect())
                .collect();
            let mut report = SmoothingReport { cells_solved: m, ..SmoothingReport::default() };
            let region_volume: f64 = op.volume.iter().sum();
            let solve = Solve {
                n_total,
                outside_volume: halo.sum(mesh.volumes().iter().sum::<f64>() - region_volume),
                tolerance: self.tolerance,
                max_iterations: self.max_iterations,
            };
            for together in solved.chunks_mut(MAX_FIELDS_TOGETHER) {
                let k = together.len();
                // interleaved: value j of cell i at k i + j
                w.region_phi.clear();
                w.region_phi.resize(m * k, 0.0);
                for (j, phi) in together.iter().enumerate() {
                    for (i, v) in phi.iter().enumerate() {
                        w.region_phi[k * i + j] = *v;
                    }
                }
                for step in 0..self.steps as usize {
                    let (it, res) = match k {
                        1 => implicit_step::<1>(op, w, mesh, halo, &solve),
                        2 => implicit_step::<2>(op, w, mesh, halo, &solve),
                        3 => implicit_step::<3>(op, w, mesh, halo, &solve),
                        4 => implicit_step::<4>(op, w, mesh, halo, &solve),
                        5 => implicit_step::<5>(op, w, mesh, halo, &solve),
                        6 => implicit_step::<6>(op, w, mesh, halo, &solve),
                        7 => implicit_step::<7>(op, w, mesh, halo, &solve),
                        _ => implicit_step::<8>(op, w, mesh, halo, &solve),
                    }?;
                    if step < report.iterations.len() {
                        report.iterations[step] = report.iterations[step].max(it);
                        report.residuals[step] = report.residuals[step].max(res);
                    } else {
                        report.iterations.push(it);
                        report.residuals.push(res);
                    }
                }
                for (j, phi) in together.iter_mut().enumerate() {
                    for (i, v) in phi.iter_mut().enumerate() {
                        *v = w.region_phi[k * i + j];
                    }
                }
            }
            // Each deposited field's mass by face layer from the deposits (all in layer 0 for a whole-mesh solve):
            // how much reached the region's outermost layer, and in which layer it fell below the tail.
            let n_layers = layers as usize + 1;
            let mut by_layer = vec![0.0; deposits * n_layers];
            for (i, &c) in cells.iter().enumerate() {
                let l = if use_region { w.layer[c as usize] as usize } else { 0 };
                for j in 0..deposits {
                    by_layer[j * n_layers + l] += (solved[j][i] * op.volume[i]).abs();
                }
            }
            halo.sum_many(&mut by_layer);
            let total: Vec<f64> = by_layer.chunks(n_layers).map(|m| m.iter().sum()).collect();
            let edge: Vec<f64> = by_layer.chunks(n_layers).map(|m| m[layers as usize]).collect();
            if use_region {
                self.layers_needed = by_layer
                    .chunks(n_layers)
                    .zip(&total)
                    .map(|(m, t)| m.iter().position(|v| *v <= LAYERS_MARGIN * tail * t).unwrap_or(n_layers) as u32)
                    .max()
                    .map(|l| l.clamp(1, self.layers));
            }
            if (0..deposits).all(|j| edge[j] <= tail * total[j]) {
                let write = |phi: &mut [f64], values: &[f64]| {
                    if use_region {
                        phi.iter_mut().for_each(|v| *v = 0.0);
                    }
                    for (&c, v) in cells.iter().zip(values) {
                        phi[c as usize] = *v;
                    }
                };
                let (of_fields, of_alongside) = solved.split_at(deposits);
                fields.iter_mut().zip(of_fields).for_each(|(phi, values)| write(phi, values));
                alongside.iter_mut().zip(of_alongside).for_each(|(phi, values)| write(phi, values));
                return Ok(report);
            }
            layers *= 2;
        }
    }

    /// Smooth a vector field's three components at once.
    pub fn smooth_vector(&mut self, mesh: &MeshGraph, halo: &dyn Comm, field: &mut [[f64; 3]]) -> Result<()> {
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
    /// than 3/4 of it, on any rank. The last region is kept when no rank's seeds or layers changed (a coupling
    /// step's second smoothing deposits in the cells of its first). Collective.
    fn build_region(
        &mut self,
        mesh: &MeshGraph,
        halo: &dyn Comm,
        nonzero: impl Fn(usize) -> bool,
        layers: u32,
    ) -> bool {
        let n = mesh.n_cells();
        let small = halo.sum(if n < REGION_MIN_CELLS { 1.0 } else { 0.0 });
        if small > 0.0 {
            return false;
        }
        let seeds: Vec<u32> = (0..n as u32).filter(|&c| nonzero(c as usize)).collect();
        let unchanged = matches!(&self.last_region, Some((s, l, _)) if *s == seeds && *l == layers);
        if halo.sum(if unchanged { 0.0 } else { 1.0 }) == 0.0 {
            return self.last_region.as_ref().expect("unchanged").2;
        }
        let use_region = self.grow_region(mesh, halo, &mut seeds.clone(), layers);
        self.last_region = Some((seeds, layers, use_region));
        use_region
    }

    /// The region's cells and operator, for `build_region`.
    fn grow_region(&mut self, mesh: &MeshGraph, halo: &dyn Comm, seeds: &mut Vec<u32>, layers: u32) -> bool {
        let n = mesh.n_cells();
        let w = &mut self.work;
        w.layer.clear();
        w.layer.resize(n, u32::MAX);
        for &c in seeds.iter() {
            w.layer[c as usize] = 0;
        }
        let d = &self.mesh;
        let n_proc = d.proc_cell.len();
        loop {
            grow(&mut w.layer, seeds, layers, &d.faces, &d.cell_face_start, &d.cell_faces);
            // The neighbours' layers across the processor faces seed ours one further.
            w.halo.send.clear();
            w.halo.send.extend(d.proc_cell.iter().map(|&c| f64::from(w.layer[c as usize])));
            w.halo.received.resize(n_proc, 0.0);
            halo.exchange_faces(mesh, 1, &w.halo.send, &mut w.halo.received);
            seeds.clear();
            for (&c, &remote) in d.proc_cell.iter().zip(&w.halo.received) {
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
        let local: Vec<u32> = (0..n as u32).filter(|&c| w.layer[c as usize] != u32::MAX).collect();
        // Which processor faces have their other side in the neighbour's region.
        w.halo.send.clear();
        w.halo.send.extend(d.proc_cell.iter().map(|&c| if w.layer[c as usize] != u32::MAX { 1.0 } else { 0.0 }));
        halo.exchange_faces(mesh, 1, &w.halo.send, &mut w.halo.received);
        let received = &w.halo.received;
        self.region.restrict(d, &local, |f| received[f] == 1.0);
        true
    }
}

/// Breadth-first growth of face-layer distances: from `seeds` (whose `layer` is set), every cell within `layers`
/// gets its distance in face layers to the nearest seed, or keeps a smaller one it had.
fn grow(
    layer: &mut [u32],
    seeds: &[u32],
    layers: u32,
    faces: &[[u32; 2]],
    cell_face_start: &[u32],
    cell_faces: &[u32],
) {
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

/// q += (M − diag M) p for the K interleaved fields of `p`: each face subtracts dtau a_f p_j from q_i; a
/// processor face takes p_j from the neighbour. Returns what the faces take from each field's p·q on this rank,
/// 2 dtau a_f p_i p_j per face.
fn add_faces<const K: usize>(
    op: &Operator,
    p: &[f64],
    q: &mut [f64],
    bufs: &mut HaloBuffers,
    mesh: &MeshGraph,
    halo: &dyn Comm,
) -> [f64; K] {
    exchange::<K>(op, mesh, halo, p, bufs);
    let (pc, qc) = (p.as_chunks::<K>().0, q.as_chunks_mut::<K>().0);
    let mut off = [0.0; K];
    for ([o, n], &d) in op.faces.iter().zip(&op.da) {
        let (o, n) = (*o as usize, *n as usize);
        let (po, pn) = (pc[o], pc[n]);
        for j in 0..K {
            qc[o][j] -= d * pn[j];
            qc[n][j] -= d * po[j];
            off[j] += 2.0 * d * po[j] * pn[j];
        }
    }
    for ((&c, &d), remote) in op.proc_cell.iter().zip(&op.da_proc).zip(bufs.recv.as_chunks::<K>().0) {
        let c = c as usize;
        for j in 0..K {
            qc[c][j] -= d * remote[j];
            off[j] += d * pc[c][j] * remote[j];
        }
    }
    off
}

/// Each entry of `parts` summed over all ranks, in one reduction.
fn sum_over_ranks<const K: usize, const N: usize>(halo: &dyn Comm, parts: [[f64; K]; N]) -> [[f64; K]; N] {
    let mut flat: Vec<f64> = parts.iter().flatten().copied().collect();
    halo.sum_many(&mut flat);
    std::array::from_fn(|i| std::array::from_fn(|j| flat[K * i + j]))
}

/// Fields solved together at most: the kernels are compiled for 1 to 8 interleaved fields.
const MAX_FIELDS_TOGETHER: usize = 8;

/// What every implicit step of a smoothing shares: the mesh-wide cell count and the volume outside the solved
/// cells (for the residual's normalisation), and the solver's limits.
struct Solve {
    n_total: f64,
    outside_volume: f64,
    tolerance: f64,
    max_iterations: u32,
}

/// One backward-Euler step of K interleaved fields: solve, then the conservative update.
fn implicit_step<const K: usize>(
    op: &Operator,
    w: &mut Work,
    mesh: &MeshGraph,
    halo: &dyn Comm,
    solve: &Solve,
) -> Result<(u32, f64)> {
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

/// Solve M x_j = V phi_j for each of the K interleaved fields of `w.region_phi` by conjugate gradients from
/// x = phi, preconditioned by the operator's [`Lines`], the fields in lockstep (one pass over the operator per
/// iteration for all) and the vector updates fused into few passes over memory; a field stops where it has
/// converged. `mean[j]` is the mesh-wide mean of field j, for OpenFOAM's residual normalisation:
/// sum |Ax − A xRef| + |b − A xRef|, with A xRef = V xRef as L annihilates a uniform field; cells outside the
/// region (x = b = 0) add 2 V |xRef| each, which the sum over the mesh's volume accounts for. Returns the
/// iterations of the slowest field and the largest final residual.
fn solve_step<const K: usize>(
    op: &Operator,
    w: &mut Work,
    mesh: &MeshGraph,
    halo: &dyn Comm,
    mean: &[f64; K],
    solve: &Solve,
) -> Result<(u32, f64)> {
    let n = op.n();
    let (tolerance, max_iterations) = (solve.tolerance, solve.max_iterations);
    for buf in [&mut w.x, &mut w.r, &mut w.z, &mut w.p, &mut w.q] {
        buf.resize(n * K, 0.0);
    }
    let Work { x, r, z, p, q, halo: bufs, region_phi: b, .. } = w;
    x.copy_from_slice(b);
    p.copy_from_slice(b);
    let (x, r, z, p, q, b) = (
        x.as_chunks_mut::<K>().0,
        r.as_chunks_mut::<K>().0,
        z.as_chunks_mut::<K>().0,
        p.as_chunks_mut::<K>().0,
        q.as_chunks_mut::<K>().0,
        b.as_chunks::<K>().0,
    );
    for ((qc, bc), &d) in q.iter_mut().zip(b).zip(&op.diag) {
        *qc = bc.map(|v| d * v);
    }
    add_faces::<K>(op, p.as_flattened(), q.as_flattened_mut(), bufs, mesh, halo);
    // per field: normalisation, residual; r = V phi − M x
    let (mut norm, mut res) = ([0.0; K], [0.0; K]);
    for ((rc, qc), (bc, &v)) in r.iter_mut().zip(q.iter()).zip(b.iter().zip(&op.volume)) {
        for j in 0..K {
            let a_ref = v * mean[j];
            let vb = v * bc[j];
            norm[j] += (qc[j] - a_ref).abs() + (vb - a_ref).abs();
            rc[j] = vb - qc[j];
            res[j] += rc[j].abs();
        }
    }
    let rz = op.lines.apply::<K>(r, z);
    let [mut norm, mut res, mut rz] = sum_over_ranks(halo, [norm, res, rz]);
    for j in 0..K {
        norm[j] += 2.0 * solve.outside_volume * mean[j].abs() + 1e-300;
        res[j] /= norm[j];
    }
    let mut active: [bool; K] = std::array::from_fn(|j| res[j] > tolerance);
    let mut beta = [0.0; K];
    let mut it = 0;
    while active.iter().any(|a| *a) && it < max_iterations {
        // p = z + beta p (0 for a converged field), q = diag p
        let gate: [f64; K] = std::array::from_fn(|j| if active[j] { 1.0 } else { 0.0 });
        let gb: [f64; K] = std::array::from_fn(|j| gate[j] * beta[j]);
        let mut pq = [0.0; K];
        for ((pc, qc), (zc, &d)) in p.iter_mut().zip(q.iter_mut()).zip(z.iter().zip(&op.diag)) {
            for j in 0..K {
                let pj = gate[j] * zc[j] + gb[j] * pc[j];
                pc[j] = pj;
                qc[j] = d * pj;
                pq[j] += qc[j] * pj;
            }
        }
        let off = add_faces::<K>(op, p.as_flattened(), q.as_flattened_mut(), bufs, mesh, halo);
        let [pq] = sum_over_ranks::<K, 1>(halo, [std::array::from_fn(|j| pq[j] - off[j])]);
        let alpha: [f64; K] = std::array::from_fn(|j| if active[j] { rz[j] / pq[j] } else { 0.0 });
        let mut res_local = [0.0; K];
        for ((xc, rc), (pc, qc)) in x.iter_mut().zip(r.iter_mut()).zip(p.iter().zip(q.iter())) {
            for j in 0..K {
                xc[j] += alpha[j] * pc[j];
                rc[j] -= alpha[j] * qc[j];
                res_local[j] += rc[j].abs();
            }
        }
        let rz_local = op.lines.apply::<K>(r, z);
        let [rz_new, res_new] = sum_over_ranks(halo, [rz_local, res_local]);
        for j in 0..K {
            if active[j] {
                res[j] = res_new[j] / norm[j];
                beta[j] = rz_new[j] / rz[j];
                rz[j] = rz_new[j];
                active[j] = res[j] > tolerance;
            }
        }
        it += 1;
    }
    let worst = res.iter().cloned().fold(0.0, f64::max);
    if worst > tolerance {
        return Err(BridgeError::Numerical(format!(
            "smoothing did not converge: residual {worst:e} after {it} iterations (tolerance {tolerance:e})"
        )));
    }
    Ok((it, worst))
}

/// phi_i += 1 / V_i sum_f dtau a_f (x_j − x_i) for each interleaved field: the step in conservative flux form.
fn flux_update<const K: usize>(op: &Operator, w: &mut Work, mesh: &MeshGraph, halo: &dyn Comm) {
    let Work { x, q, halo: bufs, region_phi: phi, .. } = w;
    exchange::<K>(op, mesh, halo, x, bufs);
    let (x, q, phi) = (x.as_chunks::<K>().0, q.as_chunks_mut::<K>().0, phi.as_chunks_mut::<K>().0);
    q.iter_mut().for_each(|v| *v = [0.0; K]);
    for ([o, n], &d) in op.faces.iter().zip(&op.da) {
        let (o, n) = (*o as usize, *n as usize);
        for j in 0..K {
            let flux = d * (x[n][j] - x[o][j]);
            q[o][j] += flux;
            q[n][j] -= flux;
        }
    }
    for ((&c, &d), remote) in op.proc_cell.iter().zip(&op.da_proc).zip(bufs.recv.as_chunks::<K>().0) {
        let c = c as usize;
        for j in 0..K {
            q[c][j] += d * (remote[j] - x[c][j]);
        }
    }
    for ((pc, qc), &v) in phi.iter_mut().zip(q.iter()).zip(&op.volume) {
        for j in 0..K {
            pc[j] += qc[j] / v;
        }
    }
}

/// The buffers of the exchanges across processor faces.
#[derive(Default)]
struct HaloBuffers {
    send: Vec<f64>,
    /// what the halo exchange receives at all of the mesh's processor faces
    received: Vec<f64>,
    /// the neighbours' values at the operator's processor faces, K interleaved fields
    recv: Vec<f64>,
}

/// Send the K interleaved fields of `field` at the operator's processor-face cells (zero at the mesh's other
/// processor faces) and receive the neighbours' values for those faces into `bufs.recv`, interleaved the same
/// way, in one exchange. Every rank calls it, with or without processor faces, so that halos that synchronise
/// all ranks (threads) work.
fn exchange<const K: usize>(op: &Operator, mesh: &MeshGraph, halo: &dyn Comm, field: &[f64], bufs: &mut HaloBuffers) {
    let all = mesh.n_processor_faces();
    let field = field.as_chunks::<K>().0;
    bufs.send.clear();
    bufs.send.resize(all * K, 0.0);
    bufs.received.resize(all * K, 0.0);
    let send = bufs.send.as_chunks_mut::<K>().0;
    for (&c, &slot) in op.proc_cell.iter().zip(&op.proc_slot) {
        send[slot as usize] = field[c as usize];
    }
    halo.exchange_faces(mesh, K, &bufs.send, &mut bufs.received);
    let received = bufs.received.as_chunks::<K>().0;
    bufs.recv.clear();
    bufs.recv.extend(op.proc_slot.iter().flat_map(|&slot| received[slot as usize]));
}

#[cfg(test)]
mod tests;
