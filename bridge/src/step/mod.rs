//! One coupled run: the bridge's state, and the per-CFD-step exchange with the solver.
//!
//! A coupling step (after SediFoam's algorithm), driven by the solver, one room per hop:
//! 1. [`routing`]: the grains' state at t_n goes from LAMMPS's owner ranks to the ranks whose part of the mesh
//!    holds them, which find their cells;
//! 2. [`couple`]: the particle phase averaged onto the mesh, the forces from the closures with the fluid the
//!    solver handed over, and the reaction for the fluid; the forces go back to the owner ranks, where
//!    `fix fluid/drag` takes them;
//! 3. the solver advances the fluid to t_{n+1} with that source ([`cell_fields`] gives it the particle phase);
//! 4. [`Bridge::evolve`]: LAMMPS runs the M = dt_CFD / dt_DEM sub-steps, the fix holding the forces of step 2.
//!
//! At the write times, [`writing`] writes LAMMPS's restart, the averaging's state beside it and the snapshot.

mod cell_fields;
mod couple;
pub mod routing;
mod run;
mod turnover;
mod writing;

pub use run::{adjusted_substeps, dem_steps_to_write, substeps, LAMMPS_RESTART_DIR};
pub use turnover::BoundaryPatch;

use crate::averaging::Smoother;
use crate::closures::FluidProperties;
use crate::config::CouplingConfig;
use crate::error::{BridgeError, Result, CLOUD_PROPERTIES};
use crate::geom::{bounds_of, Bounds, Vector3};
use crate::host::FixApi;
use crate::io::heap;
use crate::io::restart::{restart_state_file, RestartState};
use crate::io::timing::{SediTimer, Timers, TimingWriter};
use crate::io::traffic::{RankTraffic, TrafficWriter};
use crate::mesh::CellShapes;
use crate::mesh::{CellLocator, MeshGraph, PolyMesh};
use crate::parallel::{gather_to_root, Comm, Counted, MpiComm, RankBoxes, SerialComm};
use crate::tag_map::TagMap;
use mpi::environment::Universe;
use mpi::topology::{Communicator, SimpleCommunicator};
pub use run::MeshDirection;
use run::{CoupledRun, MeshDomain, Start};
use std::path::{Path, PathBuf};
use std::rc::Rc;
use std::time::Instant;

/// An error of the solver's `system/controlDict` entry `entry`, from its message.
fn control_dict_error(entry: &'static str) -> impl Fn(String) -> BridgeError {
    move |message| BridgeError::Dictionary { file: "system/controlDict".into(), entry: entry.into(), message }
}

/// The bridge of one solver process.
pub struct Bridge {
    case_dir: PathBuf,
    config: CouplingConfig,
    /// the coupling dictionary's entries as the case gave them (keyword, text), in order
    entries_given: Vec<(String, String)>,
    fluid: Option<FluidProperties>,
    mesh: Option<MeshGraph>,
    /// this rank's cells as polyhedra, for finding each particle's cell, and each local particle's last cell
    locator: Option<CellLocator>,
    /// this rank's cells for the snapshot file: vertical extents, and vertices and hexahedra when all are hexahedra
    cell_shapes: Option<CellShapes>,
    /// the bounding box of this rank's cells, and every rank's (gathered at the first coupling step)
    mesh_bounds: Bounds,
    /// what the mesh is along each axis (bounded, periodic, empty), as the solver found it
    mesh_periodic: [MeshDirection; 3],
    rank_boxes: Option<RankBoxes>,
    /// the cell of each particle this rank coupled at the last step, the start of the next step's search
    last_cell: TagMap<u32>,
    /// the grains LAMMPS owned after the last coupling step (and the removal of those that left), over all ranks
    grains_coupled: Option<u64>,
    /// this rank's boundary patches (for `outletPatches`), and the account of the grains that came and went
    boundary_patches: Vec<BoundaryPatch>,
    ledger: turnover::GrainLedger,
    /// the write times of this run whose LAMMPS restarts are on disk, oldest first (for `purgeWrite`; rank 0)
    restarts_written: std::collections::VecDeque<String>,
    /// whether this start has coupled the particles yet (before, the solver's particle phase stays that of its
    /// start time's folder)
    has_coupled: bool,
    /// the step's forces waiting for the pressure the fluid step solves for (`particlePressureGradTheta` above 0)
    pending: Option<couple::PendingForces>,
    /// built at the first coupling step (its default bandwidth depends on the particles)
    smoother: Option<Smoother>,
    /// the bridge's state read back with a restart: the averaging's, for the smoother when it is built, and the
    /// CFD steps before this start
    resumed: RestartState,
    /// the particle phase of the last coupling step, per cell: eps_s, U_s (m/s), Kd (1/s)
    eps_s: Vec<f64>,
    u_s: Vec<[f64; 3]>,
    k_d: Vec<f64>,
    /// the drive's acceleration −grad(p_drive)/rho_f (m/s^2) of the current CFD step
    drive_acceleration: [f64; 3],
    timers: Timers,
    /// the most grains this rank has coupled in a step
    most_grains: usize,
    timing: Option<TimingWriter>,
    traffic: Option<TrafficWriter>,
    run: Option<CoupledRun>,
    /// the solver's ranks for the bridge's own messages: MPI, or on one rank no MPI calls at all (the smoothing's
    /// reductions dominate small meshes otherwise); counted per part of the step (shared, so that a part can be
    /// entered while the bridge is borrowed mutably)
    comm: Rc<dyn Comm>,
    /// the communicator LAMMPS runs on
    world: SimpleCommunicator,
    /// the calls `fix fluid/drag` makes into the bridge (the C ABI's)
    fix_api: &'static FixApi,
    /// Set when the bridge itself initialised MPI (a serial solver run); finalises MPI when dropped, last.
    _universe: Option<Universe>,
}

impl Bridge {
    /// Create the bridge of the case in `case_dir`, initialising MPI if the solver did not (serial run);
    /// `fix_api` is what `fix fluid/drag` will call.
    pub fn new(case_dir: &Path, fix_api: &'static FixApi) -> Result<Self> {
        let universe = if mpi::is_initialized() { None } else { mpi::initialize() };
        let world = SimpleCommunicator::world().duplicate();
        let comm: Rc<dyn Comm> = if world.size() > 1 {
            Rc::new(Counted::new(MpiComm::new(world.duplicate())))
        } else {
            Rc::new(Counted::new(SerialComm))
        };
        Ok(Bridge {
            case_dir: case_dir.to_path_buf(),
            config: CouplingConfig::default(),
            entries_given: Vec::new(),
            fluid: None,
            mesh: None,
            locator: None,
            cell_shapes: None,
            mesh_bounds: bounds_of(&[]),
            mesh_periodic: [MeshDirection::Bounded; 3],
            rank_boxes: None,
            last_cell: TagMap::default(),
            grains_coupled: None,
            boundary_patches: Vec::new(),
            ledger: Default::default(),
            restarts_written: Default::default(),
            has_coupled: false,
            pending: None,
            smoother: None,
            resumed: RestartState::default(),
            eps_s: Vec::new(),
            u_s: Vec::new(),
            k_d: Vec::new(),
            drive_acceleration: [0.0; 3],
            timers: Timers::default(),
            most_grains: 0,
            timing: None,
            traffic: None,
            run: None,
            comm,
            world,
            fix_api,
            _universe: universe,
        })
    }

    /// Set one entry of the coupling dictionary (its keyword and text), remembering that the case gave it.
    pub fn set_entry(&mut self, keyword: &str, value: &str) -> Result<()> {
        self.config_mut()?.set(keyword, value)?;
        self.entries_given.retain(|(k, _)| k != keyword);
        self.entries_given.push((keyword.to_string(), value.trim().to_string()));
        Ok(())
    }

    /// The entries the case gave, as they are in effect (a keyword given twice: the last), one line.
    pub fn entries_given(&self) -> String {
        self.entries_given.iter().map(|(k, v)| format!("{k} {v}")).collect::<Vec<_>>().join("; ")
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
        self.cell_shapes = Some(CellShapes::of(mesh));
        self.mesh_bounds = bounds_of(&mesh.points);
        self.rank_boxes = None;
        self.last_cell.clear();
        Ok(())
    }

    /// Hand the bridge one of this rank's boundary patches (not cyclic, processor or empty): its name and the local
    /// cell of each of its faces.
    pub fn add_boundary_patch(&mut self, patch: BoundaryPatch) {
        self.boundary_patches.retain(|p| p.name != patch.name);
        self.boundary_patches.push(patch);
    }

    /// What the mesh is along each axis (x, y, z): its cyclic and empty patches, over all ranks.
    pub fn set_periodic(&mut self, periodic: [MeshDirection; 3]) {
        self.mesh_periodic = periodic;
    }

    /// The whole mesh's extent and periodic directions (collective).
    fn mesh_domain(&self) -> MeshDomain {
        let [lo, hi] = self.mesh_bounds;
        let mut extremes = [-lo[0], -lo[1], -lo[2], hi[0], hi[1], hi[2]];
        self.comm.max_many(&mut extremes);
        MeshDomain {
            bounds: [[-extremes[0], -extremes[1], -extremes[2]], [extremes[3], extremes[4], extremes[5]]],
            periodic: self.mesh_periodic,
        }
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

    /// Open LAMMPS, register `fix fluid/drag`, run the case's input script and check that the two codes agree.
    /// `start_time` is the solver's start time as it names its time folders.
    pub fn start(&mut self, dt_cfd: f64, start_time: &str) -> Result<()> {
        if self.run.is_some() {
            return Err(BridgeError::usage("the coupled run has already started"));
        }
        let Some(fluid) = self.fluid else {
            return Err(BridgeError::usage("the fluid properties were not set before the start"));
        };
        // The averaging's settings are checked now, before LAMMPS starts (its bandwidth may wait for the
        // particles' diameters).
        if self.comm.rank() == 0 {
            // what the case's dictionary set, as it holds (a keyword given twice: the last), for the log
            println!("sedibridge: {CLOUD_PROPERTIES}: {}", self.entries_given());
        }
        let domain = self.mesh_domain();
        if let Some(b) = self.config.diffusion_bandwidth {
            run::check_bandwidth(b, &domain)?;
        }
        let smoothing = self.config.smoothing(self.config.diffusion_bandwidth.unwrap_or(0.0));
        Smoother::new(self.mesh()?, &smoothing)?;
        if self.comm.rank() == 0 {
            self.timing = Some(TimingWriter::create(&self.case_dir, start_time)?);
            self.traffic = Some(TrafficWriter::create(&self.case_dir, start_time)?);
        }
        if self.config.prescribed() {
            let entry_error = |entry: &str, message: String| BridgeError::Dictionary {
                file: CLOUD_PROPERTIES.into(),
                entry: entry.into(),
                message,
            };
            if self.entries_given.iter().any(|(k, _)| k == "lammpsInput") {
                return Err(entry_error(
                    "prescribedSolidFraction",
                    "makes the run a prescribed bed without LAMMPS, but lammpsInput names a LAMMPS script too, \
                     which would be ignored: remove one of the two"
                        .into(),
                ));
            }
            if self.config.prescribed_solid_fraction > self.config.max_possible_alpha {
                return Err(entry_error(
                    "prescribedSolidFraction",
                    format!(
                        "{} is above maxPossibleAlpha {}, the largest solid fraction the coupling allows",
                        self.config.prescribed_solid_fraction, self.config.max_possible_alpha
                    ),
                ));
            }
            if self.config.prescribed_diameter <= 0.0 {
                return Err(BridgeError::Dictionary {
                    file: CLOUD_PROPERTIES.into(),
                    entry: "prescribedDiameter".into(),
                    message: "is needed with prescribedSolidFraction (the particle diameter, m)".into(),
                });
            }
            if self.config.prescribed_bed_height.is_some() && Vector3::from(self.config.g).norm() == 0.0 {
                return Err(BridgeError::Dictionary {
                    file: CLOUD_PROPERTIES.into(),
                    entry: "prescribedBedHeight".into(),
                    message: "is measured against gravity, but g is zero: give g its direction".into(),
                });
            }
            self.run = Some(CoupledRun::prescribed());
            return Ok(());
        }
        run::lammps_input(&self.case_dir, &self.config)?;
        let table = (self.comm.rank() == 0).then_some((self.case_dir.as_path(), start_time));
        self.ledger = turnover::GrainLedger::new(
            &self.config.outlet_patches,
            &self.boundary_patches,
            self.mesh()?.n_cells(),
            table,
        )?;
        let restart = run::lammps_restart_file(&self.case_dir, start_time)?;
        if let Some(file) = &restart {
            self.resumed = RestartState::read(&restart_state_file(file))?;
        }
        let start = Start {
            case_dir: &self.case_dir,
            config: &self.config,
            rho_f: fluid.rho,
            dt_cfd,
            start_time,
            restart: restart.as_deref(),
            domain,
            rank: self.comm.rank(),
            fix_api: self.fix_api,
        };
        self.run = Some(CoupledRun::open(self.world.duplicate(), &start)?);
        Ok(())
    }

    /// DEM sub-steps per CFD step (0 for a prescribed bed).
    pub fn substeps(&self) -> Result<u64> {
        Ok(self.running()?.substeps)
    }

    /// Take `dt_cfd` (s) as the CFD step from now on, re-deriving the DEM sub-steps per CFD step: the solver calls
    /// it before every step, as its step may have been adjusted to the Courant number or edited in
    /// system/controlDict during the run. An error, before LAMMPS runs, if it is not a whole number of DEM steps.
    pub fn set_time_step(&mut self, dt_cfd: f64) -> Result<()> {
        let run = self.running_mut()?;
        if run.lammps.is_some() {
            run.substeps = substeps(dt_cfd, run.dem_time_step).map_err(control_dict_error("deltaT"))?;
        }
        Ok(())
    }

    /// The CFD step (s) to take under `adjustTimeStep`: the whole DEM steps of [`adjusted_substeps`] for the step
    /// the Courant number allows, `dt_wanted` (s), at time `time` (s); `write` = (start time, write interval) (s)
    /// when the run writes on `adjustableRunTime`, so that a step ends on each write time. Without LAMMPS (a
    /// prescribed bed) it is `dt_wanted`.
    pub fn adjusted_time_step(&self, dt_wanted: f64, time: f64, write: Option<(f64, f64)>) -> Result<f64> {
        let run = self.running()?;
        if run.lammps.is_none() {
            return Ok(dt_wanted);
        }
        if !(dt_wanted.is_finite() && dt_wanted > 0.0) {
            return Err(BridgeError::usage(format!("adjusted_time_step: {dt_wanted} s is not a positive step")));
        }
        let dt_dem = run.dem_time_step;
        if dt_wanted < dt_dem * (1.0 - 1e-9) {
            // one DEM step a CFD step is the least the coupling can take: it would exceed what the fluid asks
            return Err(control_dict_error("adjustTimeStep")(format!(
                "the fluid asks for a CFD step of {dt_wanted:e} s (maxCo, maxDeltaT) at t = {time} s, below one DEM \
                 step of {dt_dem:e} s (LAMMPS 'timestep'): give LAMMPS a smaller timestep, or raise maxDeltaT"
            )));
        }
        let to_write = write
            .map(|(start, interval)| dem_steps_to_write(time, start, interval, dt_dem))
            .transpose()
            .map_err(control_dict_error("writeInterval"))?;
        Ok(adjusted_substeps(dt_wanted, dt_dem, to_write) as f64 * dt_dem)
    }

    /// Advance LAMMPS by the M sub-steps of one CFD step, with the forces of the last `couple` held. `write_time`:
    /// the step ends on a write time or the run, where LAMMPS's output of the run is shown (`lammpsOutput`).
    pub fn evolve(&mut self, write_time: bool) -> Result<()> {
        if self.pending.is_some() {
            return Err(BridgeError::usage(
                "evolve: the step's forces wait for the pressure the fluid step solved (pressure_force first)",
            ));
        }
        let lammps_output = self.config.lammps_output;
        let run = self.running_mut()?;
        if run.table().generation() != run.step {
            return Err(BridgeError::usage("evolve: couple the particles to the fluid first, once per CFD step"));
        }
        let pre = if run.needs_setup { "yes" } else { "no" };
        run.needs_setup = false;
        let shown = lammps_output.shows(run.step == 1, write_time);
        if let Some(lammps) = run.lammps.as_ref() {
            let fix = run.fix_library.as_ref().expect("registered when LAMMPS was opened");
            let (clock, fetched) = (Instant::now(), run.table().lookup_seconds());
            fix.refresh_forces(lammps)?;
            fix.with_output(lammps, shown, || lammps.command(&format!("run {} pre {pre} post no", run.substeps)))?;
            let exchange = run.table().lookup_seconds() - fetched;
            self.timers.add(SediTimer::FixExchange, exchange);
            self.timers.add(SediTimer::Dem, clock.elapsed().as_secs_f64() - exchange);
        }
        Ok(())
    }

    /// Add wall time measured by the solver (the fluid, the cell location).
    pub fn add_time(&mut self, part: SediTimer, seconds: f64) {
        self.timers.add(part, seconds);
    }

    /// The bridge's heap (collective): the most any rank's has held (B), and the most per grain on a rank (its peak
    /// over the most grains it coupled in a step, B; 0 before any).
    pub fn heap(&self) -> [f64; 2] {
        let peak = heap::bytes().1 as f64;
        let per_grain = if self.most_grains > 0 { peak / self.most_grains as f64 } else { 0.0 };
        let mut most = [peak, per_grain];
        self.comm.max_many(&mut most);
        most
    }

    /// The timing so far, the slowest rank's per part (collective): written as a row of the timing file at
    /// simulated time `time` and returned; with it, every rank's traffic counters and peak heap, gathered to rank 0
    /// and written to the traffic file.
    pub fn timing(&mut self, time: f64) -> Result<Timers> {
        let mine = RankTraffic {
            counts: self.comm.traffic().map(|t| t.counts()).unwrap_or_default(),
            heap_peak: heap::bytes().1 as u64,
        };
        let mut slowest = self.timers.clone();
        self.comm.max_many(&mut slowest.seconds);
        let ranks = gather_to_root(self.comm.as_ref(), &[mine]);
        let steps = self.running()?.step;
        if let Some(out) = self.timing.as_mut() {
            out.write(time, steps, &slowest)?;
        }
        if let (Some(out), Some(ranks)) = (self.traffic.as_mut(), ranks) {
            out.write(time, steps, &ranks.concat())?;
        }
        Ok(slowest)
    }
}
