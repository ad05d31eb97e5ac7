//! From particles to cell fields: deposition (PCM) and diffusion-based smoothing (Sun & Xiao 2015).
//!
//! Smoothing solves d(phi)/d(tau) = div(D grad phi) on the mesh graph, from tau = 0 to tau = b^2 / 4 for a
//! bandwidth b (m). For one deposited particle the exact solution on a fine mesh is the Gaussian kernel
//! exp(−r^2 / b^2) / (pi^(3/2) b^3). Walls are zero-flux; cyclic and processor faces couple their cells. Two
//! schemes ([`DiffusionScheme`], the `diffusionScheme` keyword), both conserving the integral sum_i V_i phi_i to
//! round-off whatever their tolerance, as their last update is in flux form, phi_i += 1 / V_i sum_f c a_f
//! (x_j − x_i): every face flux enters its two cells with opposite signs.
//!
//! - `Chebyshev` (the default): the exact diffusion kernel on the mesh, exp(−tau A) with A = V^(−1) L the
//!   flux-form graph Laplacian, as a Chebyshev polynomial of A whose error is below 1e-3 of the tolerance on A's
//!   whole spectrum (module `chebyshev`): m applications of the operator (m = 33 at b = 4 d on the sheet-flow
//!   meshes), one halo exchange each and no global reduction.
//! - `Euler`: n backward-Euler steps; each solves (V + dtau L) x = V phi by line-preconditioned conjugate gradients
//!   and then applies the step in flux form with x.
//!
//! What they give, for one deposit at b = 8h on a uniform mesh (tests `smoothing_tends_to_the_gaussian_kernel`,
//! `chebyshev_is_the_exact_kernel_on_a_uniform_mesh`):
//!
//! | scheme | L2 distance from the Gaussian | peak / Gaussian peak | second-moment width |
//! | --- | --- | --- | --- |
//! | Euler, 3 steps | 0.378 | 2.46 | b |
//! | Euler, 6 steps (`diffusionSteps` default) | 0.179 | 1.45 | b |
//! | Euler, 20 steps | 0.056 | 1.12 | b |
//! | Euler, 100 steps | 0.016 | 1.03 | b |
//! | Chebyshev (degree 54), the exact kernel on this mesh | 0.0063 | 1.01 | b |
//!
//! Backward Euler keeps the second moment of the kernel exactly, sqrt(2/3 <r^2>) = b, for any n; fewer steps
//! concentrate the kernel (a higher peak) and give it heavier, exponential tails. At the default tolerance 1e-4
//! this one deposit costs Euler 6 steps 168 passes over the operator (with 162 line-preconditioner solves) and
//! 327 global reductions, Chebyshev 54 passes and none.
//!
//! On the sheet-flow mesh's bed cells (0.4677 x 0.1389 x 0.54 mm, 3.4 times flatter than wide) at b = 4 d the
//! mesh itself keeps the exact kernel 8.86% from the Gaussian; Chebyshev is that kernel (1.00 times its distance,
//! 33 passes, no reduction), 6 Euler steps are 28.2% from the Gaussian (50 passes, 91 reductions) and 400 steps
//! 9.1% (test `chebyshev_reaches_the_sheet_flow_mesh_floor`).

mod chebyshev;
mod deposit;
mod operator;
mod preconditioner;
mod region;
mod solve;

pub use chebyshev::MAX_DEGREE;
pub use deposit::{deposit, deposit_vector, fluid_fraction};

use crate::error::{BridgeError, Result};
use crate::mesh::MeshGraph;
use crate::parallel::Comm;
use chebyshev::{gershgorin, series_steps, target_error, Series};
use operator::{normal_coefficient, MeshDiffusion, Operator};
use region::{region_layers, region_tail, LAYERS_MARGIN};
use solve::{implicit_steps, Solve, Work};

/// How the smoothing goes from tau = 0 to b^2 / 4: the `diffusionScheme` keyword of `constant/cloudProperties`.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum DiffusionScheme {
    /// `Euler`: `diffusionSteps` backward-Euler steps (implicit, as OpenFOAM's `Euler` ddtScheme), each solved by
    /// line-preconditioned conjugate gradients to `diffusionTolerance`.
    Euler,
    /// `Chebyshev`: the exact diffusion kernel on the mesh, exp(−tau A), as a Chebyshev polynomial of the operator
    /// whose error is below 1e-3 of `diffusionTolerance` (module `chebyshev`); `diffusionSteps` is not used.
    Chebyshev,
}

impl DiffusionScheme {
    pub const ALL: [DiffusionScheme; 2] = [DiffusionScheme::Euler, DiffusionScheme::Chebyshev];

    /// The name used in `constant/cloudProperties`.
    pub fn name(self) -> &'static str {
        match self {
            DiffusionScheme::Euler => "Euler",
            DiffusionScheme::Chebyshev => "Chebyshev",
        }
    }
}

impl std::str::FromStr for DiffusionScheme {
    type Err = String;
    fn from_str(s: &str) -> std::result::Result<Self, String> {
        crate::error::by_name(s, &DiffusionScheme::ALL, DiffusionScheme::name, "diffusion scheme")
    }
}

/// Settings of the smoothing, from `constant/cloudProperties`.
#[derive(Clone, Debug, PartialEq)]
pub struct Smoothing {
    /// `diffusionBandWidth` b (m); 0 gives PCM.
    pub bandwidth: f64,
    /// `diffusionScheme`.
    pub scheme: DiffusionScheme,
    /// `diffusionSteps` n, the number of backward-Euler steps to tau = b^2 / 4 (`Euler` only).
    pub steps: u32,
    /// `smoothDirection` D, a symmetric tensor (row-major); the unit tensor smooths isotropically, a zero
    /// eigenvalue stops smoothing along its direction.
    pub tensor: [[f64; 3]; 3],
    /// `Euler`: convergence of each implicit step, OpenFOAM's normalised residual (as `tolerance` in fvSolution).
    /// `Chebyshev`: the series' error is below 1e-3 of it.
    pub tolerance: f64,
    /// Most conjugate-gradient iterations per step (`Euler`).
    pub max_iterations: u32,
}

/// Most conjugate-gradient iterations of one implicit step: a guard against a solve that cannot converge (the
/// smoothing needs about 30 at its default tolerance on the sheet-flow meshes).
pub const MAX_ITERATIONS: u32 = 1000;

impl Smoothing {
    /// Isotropic smoothing of bandwidth `bandwidth` (m) in `steps` backward-Euler steps, each converged to
    /// `tolerance`. (The coupling's defaults are those of `constant/cloudProperties`, in `CouplingConfig`.)
    pub fn isotropic(bandwidth: f64, steps: u32, tolerance: f64) -> Self {
        Smoothing {
            bandwidth,
            scheme: DiffusionScheme::Euler,
            steps,
            tensor: [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]],
            tolerance,
            max_iterations: MAX_ITERATIONS,
        }
    }

    /// Isotropic smoothing of bandwidth `bandwidth` (m) by the Chebyshev series of the exact kernel, its error
    /// below 1e-3 of `tolerance`.
    pub fn chebyshev(bandwidth: f64, tolerance: f64) -> Self {
        Smoothing { scheme: DiffusionScheme::Chebyshev, ..Smoothing::isotropic(bandwidth, 6, tolerance) }
    }
}

/// A smoothing prepared for one mesh.
///
/// Smoothing spreads each deposit over a few bandwidths only: cells far from every particle receive nothing
/// measurable. So each call solves on the region of the cells within K face layers of a non-zero value (and of
/// the processor faces, whose other side may hold particles), with zero flux at its border; beyond the region
/// the field stays exactly zero. When the region would cover more than three quarters of the mesh, or the mesh has
/// fewer than REGION_MIN_CELLS cells, the whole mesh is solved.
///
/// `Euler`: K bounds the layers beyond which the steps leave less than [`region_tail`] of the mass
/// ([`region_layers`]), and then is learned from the last call; if the region's outermost layer still holds more
/// than the tail, K is doubled and the smoothing redone. `Chebyshev`: K is the series' degree m, the layers a
/// degree-m polynomial of the operator reaches: the region's result is the whole mesh's (to round-off), and the
/// smoothing keeps no state between calls. Its series is made at the first smoothing, from all ranks' cells (one
/// maximum and one sum over the ranks); a smoothing itself makes no global reduction.
pub struct Smoother {
    scheme: DiffusionScheme,
    /// false for a zero bandwidth (PCM) or a mesh without faces: a smoothing leaves the fields as they are
    active: bool,
    steps: u32,
    tolerance: f64,
    max_iterations: u32,
    /// `Euler`: the bound of the layers; `Chebyshev`: the series' degree, once made
    layers: u32,
    /// `Euler`: whether `layers` is yet the largest of all ranks' bounds (each rank's comes from its own cells,
    /// none from a rank without cells, and the ranks' solves must agree on it)
    layers_shared: bool,
    mesh: MeshDiffusion,
    full: Operator,
    region: Operator,
    /// the layers the last smoothing on a region needed: where its kernels' mass fell below LAYERS_MARGIN times
    /// the tail (the bound `layers` is about 1.5 times too many on the sheet-flow meshes); `Euler` only
    layers_needed: Option<u32>,
    /// the seeds and layers of the last region, and whether it was used (false: the whole mesh was solved)
    last_region: Option<(Vec<u32>, u32, bool)>,
    work: Work,
    /// `Chebyshev`: tau = b^2 / 4, this rank's Gershgorin bound of the operator, and the series once made
    tau: f64,
    gershgorin: f64,
    series: Option<Series>,
}

/// What a smoothing did.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct SmoothingReport {
    /// Conjugate-gradient iterations of each step (`Euler`; none for `Chebyshev`).
    pub iterations: Vec<u32>,
    /// Final normalised residual of each step (`Euler`).
    pub residuals: Vec<f64>,
    /// Cells the steps were solved on (the region around the particles, or the whole mesh).
    pub cells_solved: usize,
    /// Passes over the operator's faces, summed over the groups of up to eight fields solved together: `Euler`,
    /// the conjugate-gradient iterations plus two a step (the initial residual, the flux update), each iteration
    /// with a line-preconditioner solve besides; `Chebyshev`, the series' degree.
    pub applications: u32,
    /// Global reductions (sums over the ranks) of the steps and of checking their region, besides those that find
    /// the region (a few, for either scheme): `Euler`, two a conjugate-gradient iteration, two a step and three a
    /// call; `Chebyshev`, none.
    pub reductions: u32,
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
        let euler = s.scheme == DiffusionScheme::Euler;
        if euler && s.bandwidth > 0.0 && s.steps == 0 {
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
        let n = mesh.n_cells();
        let tau = s.bandwidth * s.bandwidth / 4.0;
        let mut smoother = Smoother {
            scheme: s.scheme,
            active: tau > 0.0,
            steps: s.steps,
            tolerance: s.tolerance,
            max_iterations: s.max_iterations,
            layers: 0,
            layers_shared: false,
            mesh: MeshDiffusion::default(),
            full: Operator::default(),
            region: Operator::default(),
            layers_needed: None,
            last_region: None,
            work: Work::default(),
            tau,
            gershgorin: 0.0,
            series: None,
        };
        if euler {
            let dtau = if tau > 0.0 { tau / s.steps as f64 } else { 0.0 };
            smoother.mesh = MeshDiffusion::new(mesh, &a, &a_proc, dtau);
            smoother.full.restrict(&smoother.mesh, &(0..n as u32).collect::<Vec<_>>(), |_| true, true);
            smoother.layers = region_layers(&smoother.mesh, s.steps, region_tail(s.tolerance));
        } else {
            // The faces' coefficients become (2 / lambda_max) a_f when the series is made, from all ranks' bound.
            smoother.mesh = MeshDiffusion::new(mesh, &a, &a_proc, 1.0);
            smoother.gershgorin = gershgorin(mesh, &a, &a_proc);
            // This rank's series, as a check before the run: the mesh-wide one is made at the first smoothing.
            if smoother.active && smoother.gershgorin > 0.0 {
                let volumes = mesh.volumes();
                let min_volume = volumes.iter().cloned().fold(f64::INFINITY, f64::min);
                let target = target_error(s.tolerance, volumes.iter().sum(), min_volume);
                smoother.make_series(smoother.gershgorin, target)?;
                smoother.series = None;
            }
        }
        Ok(smoother)
    }

    /// The Chebyshev series for the bound `lambda_max` and error `target`, or the error that it needs too high a
    /// degree.
    fn make_series(&mut self, lambda_max: f64, target: f64) -> Result<()> {
        let series = Series::new(self.tau, lambda_max, target).ok_or_else(|| BridgeError::Dictionary {
            file: crate::error::CLOUD_PROPERTIES.into(),
            entry: "diffusionScheme".into(),
            message: format!(
                "Chebyshev: the kernel of bandwidth {:e} m on this mesh (tau lambda_max / 2 = {:.3e}) needs a \
                 series of degree above {MAX_DEGREE}; use Euler, or a smaller diffusionBandWidth",
                2.0 * self.tau.sqrt(),
                0.5 * self.tau * lambda_max
            ),
        })?;
        self.series = Some(series);
        Ok(())
    }

    /// The Chebyshev series from all ranks' cells, and the operators it needs. Collective.
    fn prepare_series(&mut self, comm: &dyn Comm) -> Result<()> {
        let volumes = &self.mesh.volume;
        let mut most = [self.gershgorin, 1.0 / volumes.iter().cloned().fold(f64::INFINITY, f64::min)];
        comm.max_many(&mut most);
        let total_volume = comm.sum(volumes.iter().sum());
        if most[0] == 0.0 {
            // no faces anywhere: nothing moves
            self.active = false;
            return Ok(());
        }
        self.make_series(most[0], target_error(self.tolerance, total_volume, 1.0 / most[1]))?;
        let series = self.series.as_ref().expect("made above");
        self.mesh.scale(series.scale);
        self.layers = series.degree();
        let n = self.mesh.volume.len();
        self.full.restrict(&self.mesh, &(0..n as u32).collect::<Vec<_>>(), |_| true, false);
        Ok(())
    }

    /// The face layers the next smoothing on a region starts from, as the last one found them (None: the bound).
    /// It is the smoothing's only state between calls (`Euler`; `Chebyshev` keeps none, and this is None): a
    /// restart that sets it back with [`resume_layers`](Self::resume_layers) smooths exactly as the uninterrupted
    /// run.
    pub fn layers_needed(&self) -> Option<u32> {
        self.layers_needed
    }

    /// Start the next smoothing from these layers (see [`layers_needed`](Self::layers_needed)); `Chebyshev`
    /// ignores them.
    pub fn resume_layers(&mut self, layers: Option<u32>) {
        if self.scheme == DiffusionScheme::Euler {
            self.layers_needed = layers; // clamped to the ranks' bound at the first smoothing
        }
    }

    /// The series' degree, the operator applications of one `Chebyshev` smoothing (None before the first
    /// smoothing has made it, and for `Euler`).
    pub fn chebyshev_degree(&self) -> Option<u32> {
        self.series.as_ref().map(|s| s.degree())
    }

    /// Smooth a cell field in place (an intensive quantity: per unit volume). Returns the iterations, residuals
    /// and the number of cells solved on.
    pub fn smooth(&mut self, mesh: &MeshGraph, comm: &dyn Comm, phi: &mut [f64]) -> Result<SmoothingReport> {
        self.smooth_many(mesh, comm, &mut [phi])
    }

    /// Smooth several cell fields at once, each as [`smooth`](Self::smooth) would: one conjugate-gradient solve
    /// per step (or one series) for up to eight of them, so that the operator is read once per iteration for every
    /// field (the smoothing is bound by memory traffic). The region is the one around all fields' non-zero values.
    /// The report gives, per step, the iterations of the slowest field and the largest final residual.
    pub fn smooth_many(
        &mut self,
        mesh: &MeshGraph,
        comm: &dyn Comm,
        fields: &mut [&mut [f64]],
    ) -> Result<SmoothingReport> {
        self.smooth_alongside(mesh, comm, fields, &mut [])
    }

    /// Smooth `fields` as [`smooth_many`](Self::smooth_many) does, and `alongside` with them on the same cells:
    /// the region around the non-zero values of `fields` only, with zero flux at its border, and zero beyond.
    /// An `alongside` field is so smoothed exactly where the kernels of `fields`' deposits reach (to the
    /// region's tail) and is meant to be read there only: sampling a cell field through the kernel at the
    /// deposits, as the particles' pressure gradient is. The smoothing is self-adjoint on the region as on the
    /// mesh, so that sum_c V_c phi_c (S g)_c = sum_c V_c (S phi)_c g_c holds to the solver's tolerance (`Euler`)
    /// or to round-off (`Chebyshev`: a polynomial of the self-adjoint operator).
    pub fn smooth_alongside(
        &mut self,
        mesh: &MeshGraph,
        comm: &dyn Comm,
        fields: &mut [&mut [f64]],
        alongside: &mut [&mut [f64]],
    ) -> Result<SmoothingReport> {
        let n = mesh.n_cells();
        for phi in fields.iter().chain(alongside.iter()) {
            if phi.len() != n || self.mesh.volume.len() != n {
                return Err(BridgeError::usage(format!("smooth: {} values for {n} cells", phi.len())));
            }
            if let Some(i) = phi.iter().position(|v| !v.is_finite()) {
                return Err(BridgeError::usage(format!("smooth: cell {i} holds {}", phi[i])));
            }
        }
        let deposits = fields.len();
        if !self.active || deposits + alongside.len() == 0 {
            return Ok(SmoothingReport::default());
        }
        if self.scheme == DiffusionScheme::Chebyshev {
            if self.series.is_none() {
                self.prepare_series(comm)?;
                if !self.active {
                    return Ok(SmoothingReport::default());
                }
            }
            let use_region = self.build_region(mesh, comm, |c| fields.iter().any(|phi| phi[c] != 0.0), self.layers);
            let op = if use_region { &self.region } else { &self.full };
            let mut solved = gather(op, fields, alongside);
            let series = self.series.as_ref().expect("made above");
            let report = series_steps(op, &mut self.work, mesh, comm, series, &mut solved);
            scatter(op, use_region, &solved, fields, alongside);
            return Ok(report);
        }
        if !self.layers_shared {
            self.layers = comm.max(f64::from(self.layers)) as u32;
            self.layers_needed = self.layers_needed.map(|l| l.clamp(1, self.layers.max(1)));
            self.layers_shared = true;
        }
        // OpenFOAM's residual normalisation refers to the mean over the whole mesh, however many cells are solved.
        let n_total = comm.sum(n as f64);
        let tail = region_tail(self.tolerance);
        let mut layers = self.layers_needed.unwrap_or(self.layers);
        loop {
            // On small meshes the region costs more to find than it saves.
            let use_region = self.build_region(mesh, comm, |c| fields.iter().any(|phi| phi[c] != 0.0), layers);
            let op = if use_region { &self.region } else { &self.full };
            let w = &mut self.work;
            let cells = &op.cells;
            // Every field on the solved cells.
            let mut solved = gather(op, fields, alongside);
            let region_volume: f64 = op.volume.iter().sum();
            let solve = Solve {
                n_total,
                outside_volume: comm.sum(mesh.volumes().iter().sum::<f64>() - region_volume),
                tolerance: self.tolerance,
                max_iterations: self.max_iterations,
            };
            let mut report = implicit_steps(op, w, mesh, comm, &solve, self.steps, &mut solved)?;
            // the mesh's cell count, the volume outside the region, the mass by layer (below)
            report.reductions += 3;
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
            comm.sum_many(&mut by_layer);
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
            // A whole-mesh solve is the smoothing itself, whatever the bound (0 on a mesh without faces).
            if !use_region || (0..deposits).all(|j| edge[j] <= tail * total[j]) {
                scatter(op, use_region, &solved, fields, alongside);
                return Ok(report);
            }
            layers = (2 * layers).max(1);
        }
    }

    /// Smooth a vector field's three components at once.
    pub fn smooth_vector(&mut self, mesh: &MeshGraph, comm: &dyn Comm, field: &mut [[f64; 3]]) -> Result<()> {
        let mut components: [Vec<f64>; 3] = std::array::from_fn(|c| field.iter().map(|v| v[c]).collect());
        let [a, b, c] = &mut components;
        self.smooth_many(mesh, comm, &mut [a, b, c])?;
        for (i, v) in field.iter_mut().enumerate() {
            *v = [components[0][i], components[1][i], components[2][i]];
        }
        Ok(())
    }
}

/// Every field's values on the operator's cells.
fn gather(op: &Operator, fields: &[&mut [f64]], alongside: &[&mut [f64]]) -> Vec<Vec<f64>> {
    fields.iter().chain(alongside.iter()).map(|phi| op.cells.iter().map(|&c| phi[c as usize]).collect()).collect()
}

/// The smoothed values back into the fields (`solved`: those of `fields`, then of `alongside`), zero beyond a
/// region.
fn scatter(
    op: &Operator,
    use_region: bool,
    solved: &[Vec<f64>],
    fields: &mut [&mut [f64]],
    alongside: &mut [&mut [f64]],
) {
    let all = fields.iter_mut().map(|phi| &mut **phi).chain(alongside.iter_mut().map(|phi| &mut **phi));
    for (phi, values) in all.zip(solved) {
        if use_region {
            phi.iter_mut().for_each(|v| *v = 0.0);
        }
        for (&c, v) in op.cells.iter().zip(values) {
            phi[c as usize] = *v;
        }
    }
}

#[cfg(test)]
mod tests;
