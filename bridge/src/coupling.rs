//! One coupled run: LAMMPS hosted on the bridge's communicator, and the per-CFD-step exchange with the solver.
//!
//! A coupling step (after SediFoam's algorithm), driven by the solver:
//! 1. `gather`: the particles' state at t_n, from every LAMMPS rank onto every rank (a documented all-gather,
//!    fit for small beds; the count-sized all-to-all routing replaces it for large ones);
//! 2. the solver locates each particle in its own part of the mesh and samples the fluid velocity there;
//! 3. `couple`: forces on the particles from the closures, their reaction deposited into the cells (PCM), and the
//!    forces published to `fix fluid/drag`;
//! 4. the solver advances the fluid to t_{n+1} with that source;
//! 5. `evolve`: LAMMPS runs the M = dt_CFD / dt_DEM sub-steps, the fix holding the forces of step 3.

use crate::averaging::{deposit, fluid_fraction, Smoother, Smoothing};
use crate::closures::{buoyancy, pressure_gradient_force, sphere_volume};
use crate::halo::{Halo, MpiHalo, SerialHalo};
use crate::locate::{CellLocator, PolyMesh};
use crate::mesh::MeshGraph;
use std::collections::HashMap;
use crate::config::{CouplingConfig, FluidProperties, CLOUD_PROPERTIES};
use crate::error::{BridgeError, Result};
use crate::fix_link::{register_fix_styles, FixLibrary, ForceTable};
use crate::lammps::{Lammps, LocalAtoms};
use crate::output::{TrajectoryRow, TrajectoryWriter};
use crate::timing::{SediTimer, Timers, TimingWriter};
use crate::vector3::norm;
use std::time::Instant;
use mpi::collective::SystemOperation;
use mpi::datatype::PartitionMut;
use mpi::environment::Universe;
use mpi::topology::{Communicator, SimpleCommunicator};
use mpi::traits::*;
use std::path::{Path, PathBuf};

/// Particles known to every rank after a gather, sorted by tag.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Particles {
    pub tag: Vec<i32>,
    /// position (m)
    pub x: Vec<[f64; 3]>,
    /// velocity (m/s)
    pub v: Vec<[f64; 3]>,
    /// diameter (m)
    pub d: Vec<f64>,
    /// density (kg/m^3)
    pub rho: Vec<f64>,
}

impl Particles {
    pub fn len(&self) -> usize {
        self.tag.len()
    }
    pub fn is_empty(&self) -> bool {
        self.tag.is_empty()
    }
}

/// Numbers per particle in the gather: tag, x(3), v(3), radius, mass.
const RECORD: usize = 9;

fn pack(local: &LocalAtoms) -> Vec<f64> {
    let mut buf = Vec::with_capacity(local.tag.len() * RECORD);
    for i in 0..local.tag.len() {
        buf.push(f64::from(local.tag[i]));
        buf.extend_from_slice(&local.x[i]);
        buf.extend_from_slice(&local.v[i]);
        buf.push(local.radius[i]);
        buf.push(local.mass[i]);
    }
    buf
}

/// Turn gathered records into particles sorted by tag, checking that every number is usable.
fn unpack(records: &[f64]) -> Result<Particles> {
    let mut rows: Vec<&[f64]> = records.chunks_exact(RECORD).collect();
    rows.sort_by(|a, b| a[0].total_cmp(&b[0]));
    let mut p = Particles::default();
    for r in rows {
        let tag = r[0] as i32;
        if r[1..].iter().any(|x| !x.is_finite()) {
            return Err(BridgeError::Particle {
                tag: tag.into(),
                message: format!("non-finite state from LAMMPS: x = {:?}, v = {:?}", &r[1..4], &r[4..7]),
            });
        }
        let (radius, mass) = (r[7], r[8]);
        if radius <= 0.0 || mass <= 0.0 {
            return Err(BridgeError::Particle {
                tag: tag.into(),
                message: format!("radius {radius} m and mass {mass} kg must be positive (atom_style sphere)"),
            });
        }
        let d = 2.0 * radius;
        p.tag.push(tag);
        p.x.push([r[1], r[2], r[3]]);
        p.v.push([r[4], r[5], r[6]]);
        p.d.push(d);
        p.rho.push(mass / sphere_volume(d));
    }
    Ok(p)
}

/// The number of DEM sub-steps per CFD step, M = dt_cfd / dt_dem, which must be an integer to 1e-9 of itself
/// (1e-4 / 2e-6 evaluates to 50.00000000000001).
pub fn substeps(dt_cfd: f64, dt_dem: f64) -> std::result::Result<u64, String> {
    let ratio = dt_cfd / dt_dem;
    let m = ratio.round();
    if !(ratio.is_finite() && m >= 1.0 && (ratio - m).abs() <= 1e-9 * ratio) {
        return Err(format!(
            "the CFD time step {dt_cfd} s (system/controlDict deltaT) is not an integer multiple of the DEM time \
             step {dt_dem} s (LAMMPS 'timestep'): their ratio is {ratio}"
        ));
    }
    Ok(m as u64)
}

struct CoupledRun {
    lammps: Option<Lammps>,
    fix_library: Option<FixLibrary>,
    /// Owned here; LAMMPS's fix instances hold a pointer to it until LAMMPS is closed.
    forces: *mut ForceTable,
    substeps: u64,
    dem_runs: u64,
    step: u64,
    particles: Particles,
    /// Rank whose mesh part holds each gathered particle.
    owner: Vec<i32>,
    fluid_velocity: Vec<[f64; 3]>,
    particle_force: Vec<[f64; 3]>,
    trajectory: Option<TrajectoryWriter>,
}

impl Drop for CoupledRun {
    fn drop(&mut self) {
        // Close LAMMPS first: its fix instances detach from the force table as they are destroyed.
        self.lammps.take();
        drop(unsafe { Box::from_raw(self.forces) });
    }
}

impl CoupledRun {
    /// A run hosting `lammps`, or a prescribed bed (None).
    fn new(lammps: Option<Lammps>) -> Self {
        CoupledRun {
            lammps,
            fix_library: None,
            forces: Box::into_raw(Box::<ForceTable>::default()),
            substeps: 0,
            dem_runs: 0,
            step: 0,
            particles: Particles::default(),
            owner: Vec::new(),
            fluid_velocity: Vec::new(),
            particle_force: Vec::new(),
            trajectory: None,
        }
    }

    fn table(&self) -> &ForceTable {
        unsafe { &*self.forces }
    }
}

/// The bridge of one solver process.
pub struct Bridge {
    case_dir: PathBuf,
    config: CouplingConfig,
    fluid: Option<FluidProperties>,
    mesh: Option<MeshGraph>,
    /// this rank's cells as polyhedra, for finding each particle's cell, and each local particle's last cell
    locator: Option<CellLocator>,
    last_cell: HashMap<i32, u32>,
    /// built at the first coupling step (its default bandwidth depends on the particles)
    smoother: Option<Smoother>,
    /// MPI across processor faces; on one rank, no MPI calls at all (the smoothing's reductions dominate
    /// small meshes otherwise)
    halo: Box<dyn Halo>,
    /// the particle phase of the last coupling step, per cell: eps_s, U_s (m/s), Kd (1/s)
    eps_s: Vec<f64>,
    u_s: Vec<[f64; 3]>,
    k_d: Vec<f64>,
    /// the drive's acceleration −grad(p_drive)/rho_f (m/s^2) of the current CFD step
    drive_acceleration: [f64; 3],
    timers: Timers,
    timing: Option<TimingWriter>,
    run: Option<CoupledRun>,
    comm: SimpleCommunicator,
    /// Set when the bridge itself initialised MPI (a serial solver run); finalises MPI when dropped, last.
    _universe: Option<Universe>,
}

impl Bridge {
    /// Create the bridge of the case in `case_dir`, initialising MPI if the solver did not (serial run).
    pub fn new(case_dir: &Path) -> Result<Self> {
        let universe = if mpi::is_initialized() { None } else { mpi::initialize() };
        let comm = SimpleCommunicator::world().duplicate();
        Ok(Bridge {
            case_dir: case_dir.to_path_buf(),
            config: CouplingConfig::default(),
            fluid: None,
            mesh: None,
            locator: None,
            last_cell: HashMap::new(),
            smoother: None,
            halo: if comm.size() > 1 { Box::new(MpiHalo::new(comm.duplicate())) } else { Box::new(SerialHalo) },
            eps_s: Vec::new(),
            u_s: Vec::new(),
            k_d: Vec::new(),
            drive_acceleration: [0.0; 3],
            timers: Timers::default(),
            timing: None,
            run: None,
            comm,
            _universe: universe,
        })
    }

    pub fn config_mut(&mut self) -> Result<&mut CouplingConfig> {
        if self.run.is_some() {
            return Err(BridgeError::usage("the coupling dictionary cannot change once the run has started"));
        }
        Ok(&mut self.config)
    }

    pub fn set_fluid(&mut self, fluid: FluidProperties) {
        self.fluid = Some(fluid);
    }

    /// The drive's acceleration a = −grad(p_drive)/rho_f (m/s^2) for the next coupling step.
    pub fn set_drive_acceleration(&mut self, a: [f64; 3]) -> Result<()> {
        if a.iter().any(|c| !c.is_finite()) {
            return Err(BridgeError::usage(format!("drive acceleration {a:?} is not finite")));
        }
        self.drive_acceleration = a;
        Ok(())
    }

    /// Hand the bridge this rank's part of the mesh.
    pub fn set_mesh(&mut self, mesh: MeshGraph) {
        let n = mesh.n_cells();
        self.eps_s = vec![0.0; n];
        self.u_s = vec![[0.0; 3]; n];
        self.k_d = vec![0.0; n];
        self.mesh = Some(mesh);
        self.smoother = None;
    }

    /// Hand the bridge this rank's cells as polyhedra, for locating the particles.
    pub fn set_polymesh(&mut self, mesh: &PolyMesh) -> Result<()> {
        self.locator = Some(CellLocator::new(mesh)?);
        self.last_cell.clear();
        Ok(())
    }

    fn mesh(&self) -> Result<&MeshGraph> {
        self.mesh.as_ref().ok_or_else(|| BridgeError::usage("the mesh was not handed to the bridge"))
    }

    fn running(&self) -> Result<&CoupledRun> {
        self.run.as_ref().ok_or_else(|| BridgeError::usage("the coupled run has not been started"))
    }
    fn running_mut(&mut self) -> Result<&mut CoupledRun> {
        self.run.as_mut().ok_or_else(|| BridgeError::usage("the coupled run has not been started"))
    }

    /// The LAMMPS input script named by the dictionary, checked to exist before LAMMPS sees it.
    fn lammps_input(&self) -> Result<PathBuf> {
        let path = self.case_dir.join(&self.config.lammps_input);
        if !path.is_file() {
            return Err(BridgeError::File {
                what: format!("{CLOUD_PROPERTIES}: entry 'lammpsInput': the LAMMPS input script"),
                path,
                reason: "does not exist".into(),
            });
        }
        Ok(path)
    }

    /// Open LAMMPS, register `fix fluid/drag`, run the case's input script and check that the two codes agree.
    /// `start_time` is the solver's start time as it names its time folders.
    pub fn start(&mut self, dt_cfd: f64, start_time: &str) -> Result<()> {
        if self.run.is_some() {
            return Err(BridgeError::usage("the coupled run has already started"));
        }
        if self.fluid.is_none() {
            return Err(BridgeError::usage("the fluid properties were not set before the start"));
        }
        // The averaging's settings are checked now, before LAMMPS starts (its bandwidth may wait for the
        // particles' diameters).
        let smoothing = Smoothing {
            bandwidth: self.config.diffusion_bandwidth.unwrap_or(0.0),
            steps: self.config.diffusion_steps,
            tensor: self.config.smooth_direction,
            ..Smoothing::default()
        };
        Smoother::new(self.mesh()?, &smoothing)?;
        if self.comm.rank() == 0 {
            self.timing = Some(TimingWriter::create(&self.case_dir, start_time)?);
        }
        if self.config.prescribed() {
            if self.config.prescribed_diameter <= 0.0 {
                return Err(BridgeError::Dictionary {
                    file: CLOUD_PROPERTIES.into(),
                    entry: "prescribedDiameter".into(),
                    message: "is needed with prescribedSolidFraction (the particle diameter, m)".into(),
                });
            }
            self.run = Some(CoupledRun::new(None));
            return Ok(());
        }
        let input = self.lammps_input()?;
        let log = self.case_dir.join("log.lammps");
        let lammps = Lammps::open(
            self.comm.duplicate(),
            &["-log".into(), log.to_string_lossy().into_owned(), "-nocite".into()],
        )?;
        let mut run = CoupledRun::new(Some(lammps));
        let lammps = run.lammps.as_ref().expect("opened above");
        run.fix_library = Some(register_fix_styles(lammps, run.forces)?);
        lammps.file(&input)?;

        let script_error = |message: String| BridgeError::LammpsInput { path: input.clone(), message };
        let units = lammps.units()?;
        if units != "si" {
            return Err(script_error(format!("uses 'units {units}'; the coupling works in SI: use 'units si'")));
        }
        if run.table().fix_instances() == 0 {
            return Err(script_error(
                "defines no 'fix ID group fluid/drag': the particles would feel no fluid force".into(),
            ));
        }
        run.substeps = substeps(dt_cfd, lammps.timestep()?).map_err(script_error)?;
        if self.config.trajectory_write_interval > 0 && self.comm.rank() == 0 {
            run.trajectory = Some(TrajectoryWriter::create(&self.case_dir, start_time)?);
        }
        self.run = Some(run);
        Ok(())
    }

    /// DEM sub-steps per CFD step.
    pub fn substeps(&self) -> Result<u64> {
        Ok(self.running()?.substeps)
    }

    /// Gather the particles' current state from LAMMPS onto every rank (sorted by tag).
    fn gather(&mut self) -> Result<()> {
        let start = Instant::now();
        let local = match self.running()?.lammps.as_ref() {
            Some(lammps) => lammps.local_atoms()?,
            None => LocalAtoms::default(), // a prescribed bed: no discrete particles
        };
        let send = pack(&local);
        let size = self.comm.size() as usize;
        let mut counts = vec![0i32; size];
        self.comm.all_gather_into(&(send.len() as i32), &mut counts[..]);
        let displs: Vec<i32> = counts.iter().scan(0, |acc, c| Some(std::mem::replace(acc, *acc + c))).collect();
        let total = counts.iter().map(|&c| c as usize).sum();
        let mut recv = vec![0.0f64; total];
        {
            let mut partition = PartitionMut::new(&mut recv[..], &counts[..], &displs[..]);
            self.comm.all_gather_varcount_into(&send[..], &mut partition);
        }
        let particles = unpack(&recv)?;
        self.timers.add(SediTimer::Routing, start.elapsed().as_secs_f64());
        self.running_mut()?.particles = particles;
        Ok(())
    }

    /// One coupling step at simulated time `time` (s), given the fluid velocity `u` of this rank's cells (m/s):
    /// gather the particles, find their cells (from each particle's last cell), take the fluid velocity of its
    /// cell, and couple them ([`couple_located`](Self::couple_located)), filling `force_density`.
    pub fn couple(&mut self, time: f64, u: &[[f64; 3]], force_density: &mut [[f64; 3]]) -> Result<()> {
        self.gather()?;
        let clock = Instant::now();
        let locator = self.locator.as_ref().ok_or_else(|| BridgeError::usage("the cells were not handed to the bridge"))?;
        if u.len() != locator.n_cells() {
            return Err(BridgeError::usage(format!("couple: {} velocities for {} cells", u.len(), locator.n_cells())));
        }
        let particles = &self.run.as_ref().ok_or_else(|| BridgeError::usage("the coupled run has not been started"))?.particles;
        let mut cells = Vec::with_capacity(particles.len());
        let mut fluid_velocity = Vec::with_capacity(particles.len());
        for (tag, x) in particles.tag.iter().zip(&particles.x) {
            let cell = locator.locate(*x, self.last_cell.get(tag).copied());
            match cell {
                Some(c) => {
                    self.last_cell.insert(*tag, c);
                    cells.push(c as i32);
                    fluid_velocity.push(u[c as usize]);
                }
                None => {
                    self.last_cell.remove(tag);
                    cells.push(-1);
                    fluid_velocity.push([0.0; 3]);
                }
            }
        }
        self.timers.add(SediTimer::Location, clock.elapsed().as_secs_f64());
        self.couple_located(time, &cells, &fluid_velocity, force_density)
    }

    /// Couple the gathered particles, located, to the fluid at simulated time `time` (s).
    ///
    /// `cells[i]` is the local cell holding particle i on this rank, or −1 if this rank's mesh does not hold it;
    /// `fluid_velocity[i]` is the fluid velocity there (m/s, read only where `cells[i] >= 0`). The particle
    /// phase is averaged onto the mesh (deposition and diffusion smoothing): the solid fraction eps_s (capped at
    /// maxPossibleAlpha), the solid velocity U_s and the drag coefficient Kd, for `cell_fields`; each particle's
    /// drag uses eps_f = 1 − eps_s of its cell. On return, `force_density` (three per local cell) holds the
    /// smoothed reaction of the particles' drag on the fluid (N/m^3), whose integral is minus the sum of the drag
    /// forces to 1e-10 (checked), and `fix fluid/drag` has the new forces.
    fn couple_located(
        &mut self,
        time: f64,
        cells: &[i32],
        fluid_velocity: &[[f64; 3]],
        force_density: &mut [[f64; 3]],
    ) -> Result<()> {
        let rank = self.comm.rank();
        let size = self.comm.size();
        let fluid = self.fluid.expect("checked at start");
        let config = &self.config;
        let mesh = self.mesh.as_ref().ok_or_else(|| BridgeError::usage("the mesh was not handed to the bridge"))?;
        let n_cells = mesh.n_cells();
        let comm = &self.comm;
        let run = self.run.as_mut().ok_or_else(|| BridgeError::usage("the coupled run has not been started"))?;
        let n = run.particles.len();
        if cells.len() != n || fluid_velocity.len() != n || force_density.len() != n_cells {
            return Err(BridgeError::usage(format!(
                "couple: {n} particles and {n_cells} cells, but {} cells, {} velocities and {} force densities given",
                cells.len(),
                fluid_velocity.len(),
                force_density.len()
            )));
        }
        if let Some(i) = cells.iter().position(|&c| c >= n_cells as i32) {
            return Err(BridgeError::usage(format!("couple: cell {} of particle {} is not a cell of this rank", cells[i], run.particles.tag[i])));
        }

        // The owner of each particle is the lowest rank that holds it; only the owner deposits it.
        let clock = Instant::now();
        let claim: Vec<i32> = cells.iter().map(|&c| if c >= 0 { rank } else { size }).collect();
        run.owner.resize(n, 0);
        comm.all_reduce_into(&claim[..], &mut run.owner[..], SystemOperation::min());
        if let Some(i) = run.owner.iter().position(|&o| o == size) {
            return Err(BridgeError::Particle {
                tag: run.particles.tag[i].into(),
                message: format!(
                    "at {:?} m, outside the fluid mesh at CFD step {} (t = {time} s)",
                    run.particles.x[i], run.step
                ),
            });
        }
        self.timers.add(SediTimer::Routing, clock.elapsed().as_secs_f64());
        let clock = Instant::now();
        let p = &run.particles;
        let owned: Vec<i32> = (0..n).map(|i| if run.owner[i] == rank { cells[i] } else { -1 }).collect();

        // The averaging's bandwidth defaults to 4 times the largest diameter (the paper's b = 4 d).
        if self.smoother.is_none() {
            let bandwidth = match config.diffusion_bandwidth {
                Some(b) => b,
                None => {
                    let local = p.d.iter().cloned().fold(0.0, f64::max);
                    let mut largest = 0.0;
                    comm.all_reduce_into(&local, &mut largest, SystemOperation::max());
                    4.0 * largest
                }
            };
            let smoothing = Smoothing {
                bandwidth,
                steps: config.diffusion_steps,
                tensor: config.smooth_direction,
                ..Smoothing::default()
            };
            self.smoother = Some(Smoother::new(mesh, &smoothing)?);
        }
        let smoother = self.smoother.as_mut().expect("built above");
        let halo = self.halo.as_ref();
        let volumes = mesh.volumes();
        // Deposit an extensive quantity per particle, turn it into a density and smooth it.
        let mut average = |amount: &[f64]| -> Result<Vec<f64>> {
            let mut field = vec![0.0; n_cells];
            deposit(&owned, amount, &mut field);
            for (f, v) in field.iter_mut().zip(volumes) {
                *f /= v;
            }
            smoother.smooth(mesh, halo, &mut field)?;
            Ok(field)
        };

        // Solid fraction first: the drag of each particle depends on eps_f at it.
        let particle_volume: Vec<f64> = p.d.iter().map(|d| sphere_volume(*d)).collect();
        let solid = average(&particle_volume)?;
        let mut eps_f_cells = vec![0.0; n_cells];
        fluid_fraction(&solid, config.max_possible_alpha, &mut eps_f_cells)?;

        self.timers.add(SediTimer::Averaging, clock.elapsed().as_secs_f64());
        let clock = Instant::now();
        // Fluid velocity and fraction at each particle, from its owner.
        let mine: Vec<f64> = (0..n)
            .flat_map(|i| {
                if run.owner[i] == rank {
                    let u = fluid_velocity[i];
                    [u[0], u[1], u[2], eps_f_cells[cells[i] as usize]]
                } else {
                    [0.0; 4]
                }
            })
            .collect();
        let mut summed = vec![0.0; 4 * n];
        comm.all_reduce_into(&mine[..], &mut summed[..], SystemOperation::sum());
        run.fluid_velocity = summed.chunks_exact(4).map(|c| [c[0], c[1], c[2]]).collect();
        let eps_f: Vec<f64> = summed.chunks_exact(4).map(|c| c[3]).collect();
        if let Some(i) = run.fluid_velocity.iter().position(|u| u.iter().any(|c| !c.is_finite())) {
            return Err(BridgeError::Particle {
                tag: p.tag[i].into(),
                message: format!("the fluid velocity at the particle is {:?}", run.fluid_velocity[i]),
            });
        }

        self.timers.add(SediTimer::Routing, clock.elapsed().as_secs_f64());
        let clock = Instant::now();
        // Forces on the particles: drag (implicit coefficient K and force), buoyancy, the drive's gradient.
        run.particle_force.clear();
        let drive_grad_p = self.drive_acceleration.map(|a| -fluid.rho * a);
        let mut k = vec![0.0; n];
        let mut drag = vec![[0.0; 3]; n];
        for i in 0..n {
            let mut f = [0.0; 3];
            if config.particle_drag {
                let slip: [f64; 3] = std::array::from_fn(|c| run.fluid_velocity[i][c] - p.v[i][c]);
                let speed = norm(slip);
                k[i] = config.drag_model.coefficient(&fluid, p.d[i], eps_f[i], speed);
                drag[i] = slip.map(|c| k[i] * c);
                f = drag[i];
            }
            if config.particle_buoyancy {
                let b = buoyancy(&fluid, p.d[i], config.g);
                for c in 0..3 {
                    f[c] += b[c];
                }
            }
            if config.particle_pressure_grad {
                let fp = pressure_gradient_force(p.d[i], drive_grad_p);
                for c in 0..3 {
                    f[c] += fp[c];
                }
            }
            run.particle_force.push(f);
        }
        run.table().publish(&p.tag, &run.particle_force);

        self.timers.add(SediTimer::Closures, clock.elapsed().as_secs_f64());
        let clock = Instant::now();
        // The particle phase on the mesh: eps_s, U_s = (V_p u_p averaged) / eps_s, Kd = (K averaged) / rho_f,
        // and the drag's reaction, minus the averaged drag forces.
        let k_d = average(&k)?;
        let mut reaction = vec![[0.0; 3]; n_cells];
        let mut momentum = vec![[0.0; 3]; n_cells];
        for c in 0..3 {
            let r = average(&drag.iter().map(|f| -f[c]).collect::<Vec<f64>>())?;
            let m = average(&(0..n).map(|i| particle_volume[i] * p.v[i][c]).collect::<Vec<f64>>())?;
            for j in 0..n_cells {
                reaction[j][c] = r[j];
                momentum[j][c] = m[j];
            }
        }
        // The reaction conserves momentum: its integral is minus the sum of the drag forces.
        let mut check = [0.0; 3];
        for j in 0..n_cells {
            for c in 0..3 {
                check[c] += reaction[j][c] * volumes[j];
            }
        }
        let (mut integral, mut magnitude) = ([0.0; 3], 0.0);
        for c in 0..3 {
            integral[c] = halo.sum(check[c]);
        }
        let mut sum_drag = [0.0; 3];
        for f in &drag {
            for c in 0..3 {
                sum_drag[c] += f[c];
            }
            magnitude += norm(*f);
        }
        let imbalance = (0..3).map(|c| (integral[c] + sum_drag[c]).abs()).fold(0.0, f64::max);
        if imbalance > 1e-10 * magnitude {
            return Err(BridgeError::usage(format!(
                "CFD step {}: the averaged reaction integrates to {integral:?} N but the particles' drag sums to \
                 {sum_drag:?} N (imbalance {imbalance:e} N, more than 1e-10 of {magnitude:e} N)",
                run.step
            )));
        }
        self.timers.add(SediTimer::Averaging, clock.elapsed().as_secs_f64());
        force_density.copy_from_slice(&reaction);
        for j in 0..n_cells {
            self.eps_s[j] = (1.0 - eps_f_cells[j]).max(0.0);
            self.k_d[j] = k_d[j] / fluid.rho;
            self.u_s[j] = if solid[j] > 0.0 { momentum[j].map(|m| m / solid[j]) } else { [0.0; 3] };
        }

        let interval = config.trajectory_write_interval;
        if let Some(out) = run.trajectory.as_mut().filter(|_| interval > 0 && run.step % interval == 0) {
            for i in 0..n {
                out.write(&TrajectoryRow {
                    time,
                    tag: p.tag[i],
                    d: p.d[i],
                    rho: p.rho[i],
                    x: &p.x[i],
                    v: &p.v[i],
                    fluid_velocity: &run.fluid_velocity[i],
                    eps_f: eps_f[i],
                    force: &run.particle_force[i],
                })?;
            }
            out.flush()?;
        }
        run.step += 1;
        Ok(())
    }

    /// Advance LAMMPS by the M sub-steps of one CFD step, with the forces of the last `couple` held.
    pub fn evolve(&mut self) -> Result<()> {
        let run = self.running_mut()?;
        if run.table().generation() != run.step {
            return Err(BridgeError::usage("evolve: couple the particles to the fluid first, once per CFD step"));
        }
        let pre = if run.dem_runs == 0 { "yes" } else { "no" };
        if let Some(lammps) = run.lammps.as_ref() {
            let (clock, fetched) = (Instant::now(), run.table().lookup_seconds());
            if let Some(fix) = run.fix_library.as_ref() {
                fix.refresh_forces(lammps)?;
            }
            lammps.command(&format!("run {} pre {pre} post no", run.substeps))?;
            run.dem_runs += 1;
            let exchange = run.table().lookup_seconds() - fetched;
            self.timers.add(SediTimer::FixExchange, exchange);
            self.timers.add(SediTimer::Dem, clock.elapsed().as_secs_f64() - exchange);
        }
        Ok(())
    }

    /// The particle phase as cell fields, given the fluid velocity `u` of each cell (m/s): the solid fraction
    /// `eps_s`, the solid velocity `u_s` (m/s), and the drag's implicit part, a coefficient `k_d` (1/s) and the
    /// velocity `u_d` it pulls the fluid toward (m/s): the fluid gets −k_d (U − u_d).
    /// - LAMMPS's particles: the averages of the last `couple`, and u_d = u, the fluid velocity of the coupling:
    ///   the implicit part then only stabilises the explicit reaction of `couple`, and vanishes as U → u.
    /// - A prescribed bed of diameter d at solid fraction eps_s: u_s = u_d = 0 and
    ///   k_d = eps_s / V_p K(d, 1 − eps_s, |U|) / rho_f, K the drag law's coefficient of one particle.
    pub fn cell_fields(
        &self,
        u: &[[f64; 3]],
        eps_s: &mut [f64],
        u_s: &mut [[f64; 3]],
        k_d: &mut [f64],
        u_d: &mut [[f64; 3]],
    ) -> Result<()> {
        let n = self.mesh()?.n_cells();
        if u.len() != n || eps_s.len() != n || u_s.len() != n || k_d.len() != n || u_d.len() != n {
            return Err(BridgeError::usage(format!("cell_fields: {n} cells, but fields of other sizes given")));
        }
        self.running()?;
        if let Some(i) = u.iter().position(|v| v.iter().any(|c| !c.is_finite())) {
            return Err(BridgeError::usage(format!("cell_fields: cell {i} has fluid velocity {:?}", u[i])));
        }
        if !self.config.prescribed() {
            eps_s.copy_from_slice(&self.eps_s);
            u_s.copy_from_slice(&self.u_s);
            k_d.copy_from_slice(&self.k_d);
            u_d.copy_from_slice(u);
            return Ok(());
        }
        let fluid = self.fluid.expect("checked at start");
        let (alpha, d) = (self.config.prescribed_solid_fraction, self.config.prescribed_diameter);
        let per_volume = alpha / sphere_volume(d) / fluid.rho;
        u_s.iter_mut().for_each(|v| *v = [0.0; 3]);
        u_d.iter_mut().for_each(|v| *v = [0.0; 3]);
        for i in 0..n {
            let slip = norm(u[i]);
            eps_s[i] = alpha;
            k_d[i] = per_volume * self.config.drag_model.coefficient(&fluid, d, 1.0 - alpha, slip);
        }
        Ok(())
    }

    /// Add wall time measured by the solver (the fluid, the cell location).
    pub fn add_time(&mut self, part: SediTimer, seconds: f64) {
        self.timers.add(part, seconds);
    }

    /// The timing so far, the slowest rank's per part (collective): written as a row of the timing file at
    /// simulated time `time` and returned.
    pub fn timing(&mut self, time: f64) -> Result<Timers> {
        let mut slowest = Timers::default();
        self.comm.all_reduce_into(&self.timers.seconds[..], &mut slowest.seconds[..], SystemOperation::max());
        let steps = self.running()?.step;
        if let Some(out) = self.timing.as_mut() {
            out.write(time, steps, &slowest)?;
        }
        Ok(slowest)
    }

}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn substep_ratio_tolerates_round_off_only() {
        assert_eq!(substeps(1e-4, 2e-6), Ok(50));
        let msg = substeps(1e-4, 3e-6).unwrap_err();
        assert!(msg.contains("not an integer multiple") && msg.contains("33.33"), "{msg}");
        assert!(substeps(1e-6, 2e-6).is_err());
    }

    #[test]
    fn unpack_sorts_by_tag_and_derives_diameter_and_density() {
        let local = LocalAtoms {
            tag: vec![5, 2],
            x: vec![[1.0, 2.0, 3.0], [4.0, 5.0, 6.0]],
            v: vec![[0.0; 3], [0.1, 0.2, 0.3]],
            radius: vec![1e-4, 2e-4],
            mass: vec![2650.0 * sphere_volume(2e-4), 1000.0 * sphere_volume(4e-4)],
        };
        let p = unpack(&pack(&local)).unwrap();
        assert_eq!(p.tag, vec![2, 5]);
        assert_eq!(p.x[0], [4.0, 5.0, 6.0]);
        assert_eq!(p.d, vec![4e-4, 2e-4]);
        assert!((p.rho[0] - 1000.0).abs() < 1e-9 && (p.rho[1] - 2650.0).abs() < 1e-9);
    }

    #[test]
    fn non_finite_particle_state_names_the_tag() {
        let local = LocalAtoms {
            tag: vec![42],
            x: vec![[f64::NAN, 0.0, 0.0]],
            v: vec![[0.0; 3]],
            radius: vec![1e-4],
            mass: vec![1e-8],
        };
        let msg = unpack(&pack(&local)).unwrap_err().to_string();
        assert!(msg.starts_with("particle 42: non-finite"), "{msg}");
    }
}
