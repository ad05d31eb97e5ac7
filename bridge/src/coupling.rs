//! One coupled run: LAMMPS hosted on the bridge's communicator, and the per-CFD-step exchange with the solver.
//!
//! A coupling step (after SediFoam's algorithm), driven by the solver:
//! 1. `couple` → `route`: the particles' state at t_n goes from LAMMPS's owner ranks to the ranks whose part of
//!    the mesh holds them (count-sized all-to-all exchanges), which find their cells;
//! 2. `couple_routed`: the particle phase averaged onto the mesh, the forces from the closures with the fluid the
//!    solver handed over, and the reaction for the fluid; the forces go back to the owner ranks, where
//!    `fix fluid/drag` takes them;
//! 3. the solver advances the fluid to t_{n+1} with that source;
//! 4. `evolve`: LAMMPS runs the M = dt_CFD / dt_DEM sub-steps, the fix holding the forces of step 2.

use crate::averaging::{deposit, fluid_fraction, Smoother};
use crate::closures::{buoyancy, lift, pressure_gradient_force, sphere_volume};
use crate::config::{CouplingConfig, FluidProperties, CLOUD_PROPERTIES};
use crate::error::{BridgeError, Result};
use crate::exchange::{all_to_all, bounds_of, check_count, gather_to_root, Bounds, RankBoxes};
use crate::fix_link::{register_fix_styles, FixLibrary, ForceTable, SediHeldForce, SEDI_HELD_DOUBLES};
use crate::halo::{Halo, MpiHalo, SerialHalo};
use crate::interpolate::vector_at;
use crate::lammps::{Lammps, LocalAtoms};
use crate::locate::{CellLocator, PolyMesh};
use crate::mesh::MeshGraph;
use crate::output::{TrajectoryWriter, TRAJECTORY_NUMBERS};
use crate::probe::SnapshotProbe;
use crate::snapshot::{CellShapes, FluidMesh, FluidSnapshot, RunInfo, SnapshotWriter};
use crate::timing::{SediTimer, Timers, TimingWriter};
use crate::vector3::{dot, norm};
use mpi::collective::SystemOperation;
use mpi::environment::Universe;
use mpi::point_to_point::{Destination, Source};
use mpi::topology::{Communicator, SimpleCommunicator};
use mpi::traits::*;
use crate::tag_map::TagMap;
use std::time::Instant;
use std::path::{Path, PathBuf};

/// The particles this rank couples in a CFD step (those in its part of the fluid mesh), sorted by tag.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Particles {
    pub tag: Vec<i32>,
    /// position (m), mapped into the periodic box
    pub x: Vec<[f64; 3]>,
    /// velocity (m/s)
    pub v: Vec<[f64; 3]>,
    /// diameter (m)
    pub d: Vec<f64>,
    /// density (kg/m^3)
    pub rho: Vec<f64>,
    /// the local cell holding it
    pub cell: Vec<u32>,
    /// the LAMMPS rank that owns it, where its force goes
    pub lammps_rank: Vec<i32>,
}

impl Particles {
    pub fn len(&self) -> usize {
        self.tag.len()
    }
    pub fn is_empty(&self) -> bool {
        self.tag.is_empty()
    }
}

/// Numbers per particle in the routing: tag, x(3), v(3), radius, mass.
const RECORD: usize = 9;

/// One routing record of LAMMPS's local atom i, with its position `x` mapped into the periodic box.
fn pack(local: &LocalAtoms, i: usize, x: [f64; 3], buf: &mut Vec<f64>) {
    buf.push(f64::from(local.tag[i]));
    buf.extend_from_slice(&x);
    buf.extend_from_slice(&local.v[i]);
    buf.push(local.radius[i]);
    buf.push(local.mass[i]);
}

/// Check LAMMPS's local atoms: finite state, positive radius and mass (atom style sphere).
fn check_atoms(local: &LocalAtoms) -> Result<()> {
    for i in 0..local.tag.len() {
        let tag = local.tag[i].into();
        if local.x[i].iter().chain(&local.v[i]).any(|c| !c.is_finite()) {
            return Err(BridgeError::Particle {
                tag,
                message: format!("non-finite state from LAMMPS: x = {:?}, v = {:?}", local.x[i], local.v[i]),
            });
        }
        let (radius, mass) = (local.radius[i], local.mass[i]);
        if !(radius > 0.0 && mass > 0.0) {
            return Err(BridgeError::Particle {
                tag,
                message: format!("radius {radius} m and mass {mass} kg must be positive (atom_style sphere)"),
            });
        }
    }
    Ok(())
}

/// Add a routed record to `p`: the particle, its cell here and the LAMMPS rank it came from.
fn unpack_into(r: &[f64], cell: u32, lammps_rank: i32, p: &mut Particles) {
    let (radius, mass) = (r[7], r[8]);
    let d = 2.0 * radius;
    p.tag.push(r[0] as i32);
    p.x.push([r[1], r[2], r[3]]);
    p.v.push([r[4], r[5], r[6]]);
    p.d.push(d);
    p.rho.push(mass / sphere_volume(d));
    p.cell.push(cell);
    p.lammps_rank.push(lammps_rank);
}

impl Particles {
    /// The same particles, ordered by tag (so that output and summation orders do not depend on the routing).
    fn sorted_by_tag(self) -> Particles {
        let mut order: Vec<usize> = (0..self.len()).collect();
        order.sort_unstable_by_key(|&i| self.tag[i]);
        Particles {
            tag: order.iter().map(|&i| self.tag[i]).collect(),
            x: order.iter().map(|&i| self.x[i]).collect(),
            v: order.iter().map(|&i| self.v[i]).collect(),
            d: order.iter().map(|&i| self.d[i]).collect(),
            rho: order.iter().map(|&i| self.rho[i]).collect(),
            cell: order.iter().map(|&i| self.cell[i]).collect(),
            lammps_rank: order.iter().map(|&i| self.lammps_rank[i]).collect(),
        }
    }
}

/// This rank's cell fields, as the solver hands them over at each coupling step.
pub struct CellFlow<'a> {
    /// fluid velocity U_f (m/s)
    pub u: &'a [[f64; 3]],
    /// its gradient, grad[i][j] = dU_j/dx_i (1/s)
    pub grad_u: &'a [[[f64; 3]; 3]],
    /// gradient of the solved pressure (Pa/m): without its hydrostatic part and without the drive's
    pub grad_p: &'a [[f64; 3]],
    /// the fluid's material acceleration DU_f/Dt (m/s^2)
    pub ddt_u: &'a [[f64; 3]],
}

impl CellFlow<'_> {
    fn check(&self, n_cells: usize) -> Result<()> {
        let sizes = [self.u.len(), self.grad_u.len(), self.grad_p.len(), self.ddt_u.len()];
        if sizes.iter().any(|&n| n != n_cells) {
            return Err(BridgeError::usage(format!("couple: {n_cells} cells, but fields of sizes {sizes:?} given")));
        }
        if let Some(i) = self.u.iter().position(|v| v.iter().any(|c| !c.is_finite())) {
            return Err(BridgeError::usage(format!("couple: cell {i} has fluid velocity {:?}", self.u[i])));
        }
        Ok(())
    }
}

/// What a coupling step computed for each particle of this rank.
struct Coupled {
    /// the records `fix fluid/drag` holds
    held: Vec<SediHeldForce>,
    /// the part of the force whose reaction the fluid gets, drag and lift (N)
    exchanged: Vec<[f64; 3]>,
    /// the fluid velocity (m/s) and fraction at the particle
    fluid_velocity: Vec<[f64; 3]>,
    eps_f: Vec<f64>,
}

/// The vorticity curl U (1/s) of a velocity gradient grad[i][j] = dU_j/dx_i.
fn vorticity(g: &[[f64; 3]; 3]) -> [f64; 3] {
    [g[1][2] - g[2][1], g[2][0] - g[0][2], g[0][1] - g[1][0]]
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
    /// LAMMPS must set up its next run (`pre yes`): the first, and after a `write_restart` (which migrates the
    /// atoms and rebuilds the ghosts)
    needs_setup: bool,
    step: u64,
    trajectory: Option<TrajectoryWriter>,
    /// LAMMPS's computes for the snapshots, and the snapshot file (rank 0)
    probe: Option<SnapshotProbe>,
    snapshots: Option<SnapshotWriter>,
    snapshots_written: u64,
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
            needs_setup: true,
            step: 0,
            trajectory: None,
            probe: None,
            snapshots: None,
            snapshots_written: 0,
        }
    }

    fn table(&self) -> &ForceTable {
        unsafe { &*self.forces }
    }
}

/// The folder of the case where LAMMPS's restarts go, one file per write time.
pub const LAMMPS_RESTART_DIR: &str = "lammpsRestart";

/// The bridge of one solver process.
pub struct Bridge {
    case_dir: PathBuf,
    config: CouplingConfig,
    fluid: Option<FluidProperties>,
    mesh: Option<MeshGraph>,
    /// this rank's cells as polyhedra, for finding each particle's cell, and each local particle's last cell
    locator: Option<CellLocator>,
    /// this rank's cells for the snapshot file: vertical extents, and vertices and hexahedra when all are hexahedra
    cell_shapes: Option<CellShapes>,
    /// the bounding box of this rank's cells, and every rank's (gathered at the first coupling step)
    mesh_bounds: Bounds,
    rank_boxes: Option<RankBoxes>,
    /// the cell of each particle this rank coupled at the last step, the start of the next step's search
    last_cell: TagMap<u32>,
    /// built at the first coupling step (its default bandwidth depends on the particles)
    smoother: Option<Smoother>,
    /// the smoothing's region layers read back with a restart, for the smoother when it is built
    resumed_layers: Option<u32>,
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
    /// the most grains this rank has coupled in a step
    most_grains: usize,
    timing: Option<TimingWriter>,
    run: Option<CoupledRun>,
    comm: SimpleCommunicator,
    /// Set when the bridge itself initialised MPI (a serial solver run); finalises MPI when dropped, last.
    _universe: Option<Universe>,
}

/// The smoothing's state beside a LAMMPS restart `restart`: `<restart>.smoothing`.
fn smoothing_state_file(restart: &Path) -> PathBuf {
    let mut name = restart.as_os_str().to_owned();
    name.push(".smoothing");
    PathBuf::from(name)
}

/// Write the smoothing's region layers (see `Smoother::layers_needed`) as `regionLayers N;` (none: nothing to keep).
fn write_smoothing_state(path: &Path, layers: Option<u32>) -> Result<()> {
    let text = match layers {
        Some(l) => format!("// sedibridge: where the averaging's regions start, for a restart to continue exactly\nregionLayers {l};\n"),
        None => "// sedibridge: the averaging has used no region yet\n".to_string(),
    };
    std::fs::write(path, text).map_err(BridgeError::io(format!("write {}", path.display())))
}

/// Read what `write_smoothing_state` wrote; a restart without the file (written before it existed) starts the
/// regions from their bound.
fn read_smoothing_state(path: &Path) -> Result<Option<u32>> {
    let Ok(text) = std::fs::read_to_string(path) else { return Ok(None) };
    let entry = text.lines().map(str::trim).find(|l| l.starts_with("regionLayers"));
    let Some(entry) = entry else { return Ok(None) };
    let value = entry.trim_start_matches("regionLayers").trim().trim_end_matches(';').trim();
    value.parse::<u32>().map(Some).map_err(|_| BridgeError::File {
        what: "the averaging's state at the restart".into(),
        path: path.to_path_buf(),
        reason: format!("entry regionLayers: '{value}' is not a whole number of face layers"),
    })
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
            cell_shapes: None,
            mesh_bounds: bounds_of(&[]),
            rank_boxes: None,
            last_cell: TagMap::default(),
            smoother: None,
            resumed_layers: None,
            halo: if comm.size() > 1 { Box::new(MpiHalo::new(comm.duplicate())) } else { Box::new(SerialHalo) },
            eps_s: Vec::new(),
            u_s: Vec::new(),
            k_d: Vec::new(),
            drive_acceleration: [0.0; 3],
            timers: Timers::default(),
            most_grains: 0,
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
        self.cell_shapes = Some(CellShapes::of(mesh));
        self.mesh_bounds = bounds_of(&mesh.points);
        self.rank_boxes = None;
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
        let smoothing = self.config.smoothing(self.config.diffusion_bandwidth.unwrap_or(0.0));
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
            if self.config.prescribed_bed_height.is_some() && norm(self.config.g) == 0.0 {
                return Err(BridgeError::Dictionary {
                    file: CLOUD_PROPERTIES.into(),
                    entry: "prescribedBedHeight".into(),
                    message: "is measured against gravity, but g is zero: give g its direction".into(),
                });
            }
            self.run = Some(CoupledRun::new(None));
            return Ok(());
        }
        let input = self.lammps_input()?;
        let restart = self.lammps_restart_file(start_time)?;
        if let Some(file) = &restart {
            self.resumed_layers = read_smoothing_state(&smoothing_state_file(file))?;
        }
        let log = self.case_dir.join("log.lammps");
        let mut args = vec!["-log".into(), log.to_string_lossy().into_owned(), "-nocite".into()];
        if let Some(file) = &restart {
            args.extend(["-var".into(), "sedi_restarting".into(), "1".into()]);
            args.extend(["-var".into(), "sedi_restart_file".into(), file.to_string_lossy().into_owned()]);
        }
        let lammps = Lammps::open(self.comm.duplicate(), &args)?;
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
        let rho_f = self.fluid.expect("checked above").rho;
        if let Some(rho) = run.table().carrier_density().filter(|r| (r - rho_f).abs() > 1e-9 * rho_f) {
            return Err(script_error(format!(
                "fix fluid/drag gives 'rhof {rho}' but the fluid's density is {rho_f} kg/m^3 \
                 (constant/transportProperties rhob)"
            )));
        }
        run.substeps = substeps(dt_cfd, lammps.timestep()?).map_err(script_error)?;
        if let Some(file) = &restart {
            // LAMMPS keeps its step count in the restart; a script that read its data file instead starts at 0.
            let expected = (start_time.parse::<f64>().unwrap_or(0.0) / dt_cfd).round() as u64 * run.substeps;
            let step = lammps.step()?;
            if step != expected {
                return Err(script_error(format!(
                    "the run restarts at time {start_time} (DEM step {expected}) from {}, but LAMMPS is at step \
                     {step}: read it with `variable sedi_restarting index 0` and \
                     if \"${{sedi_restarting}} == 1\" then \"read_restart ${{sedi_restart_file}}\" else \"read_data ...\"",
                    file.display()
                )));
            }
        }
        if self.config.snapshots {
            let pair_style = run.fix_library.as_ref().and_then(|f| f.pair_style(lammps));
            run.probe = Some(SnapshotProbe::define(lammps, pair_style.as_deref())?);
            if self.comm.rank() == 0 {
                let path = self.case_dir.join("postProcessing").join("snapshots").join(start_time).join("snapshots.h5");
                let info = RunInfo { sim_box: lammps.simulation_box()?, gravity: self.config.g };
                run.snapshots = Some(SnapshotWriter::create(&path, &info)?);
            }
        }
        if self.config.trajectory_write_interval > 0 && self.comm.rank() == 0 {
            run.trajectory = Some(TrajectoryWriter::create(&self.case_dir, start_time)?);
        }
        self.run = Some(run);
        Ok(())
    }

    /// The LAMMPS restart to continue from when the run starts at `start_time`: none at time 0; otherwise the one
    /// written at that time, which must exist.
    fn lammps_restart_file(&self, start_time: &str) -> Result<Option<PathBuf>> {
        if start_time.parse::<f64>().is_ok_and(|t| t == 0.0) {
            return Ok(None);
        }
        let file = self.case_dir.join(LAMMPS_RESTART_DIR).join(start_time);
        if !file.is_file() {
            return Err(BridgeError::File {
                what: format!("the run starts at time {start_time}: LAMMPS's restart (written at the write times with lammpsRestart on)"),
                path: file,
                reason: "does not exist".into(),
            });
        }
        Ok(Some(file))
    }

    /// DEM sub-steps per CFD step.
    pub fn substeps(&self) -> Result<u64> {
        Ok(self.running()?.substeps)
    }

    /// Route LAMMPS's particles to the ranks whose cells hold them (collective). Each rank sends each of its
    /// LAMMPS atoms to the fluid ranks whose mesh box contains it (usually one; two or more on a border); those
    /// ranks look for its cell and answer; the owner picks the lowest rank that found it and tells them. Every
    /// message is sized by counts. A particle that no rank's cells hold is an error that names it; the global
    /// counts are checked at every step. Returns this rank's particles, sorted by tag.
    fn route(&mut self, time: f64) -> Result<Particles> {
        let start = Instant::now();
        let size = self.comm.size() as usize;
        let step = self.running()?.step;
        let (local, sim_box, natoms) = match self.running()?.lammps.as_ref() {
            Some(lammps) => (lammps.local_atoms()?, Some(lammps.simulation_box()?), lammps.natoms() as u64),
            None => (LocalAtoms::default(), None, 0), // a prescribed bed: no discrete particles
        };
        check_atoms(&local)?;
        if self.rank_boxes.is_none() {
            self.rank_boxes = Some(RankBoxes::gather(&self.comm, self.mesh_bounds));
        }
        let boxes = self.rank_boxes.as_ref().expect("gathered above");
        let outside = |tag: i32, x: [f64; 3]| BridgeError::Particle {
            tag: tag.into(),
            message: format!("at {x:?} m, outside the fluid mesh at CFD step {step} (t = {time} s)"),
        };

        // 1. Each atom to its candidate ranks; `routes` remembers (atom, rank, slot) in ascending rank order.
        let mut send = vec![Vec::new(); size];
        let mut routes: Vec<(u32, u32, u32)> = Vec::with_capacity(local.tag.len());
        let mut candidates = Vec::new();
        for i in 0..local.tag.len() {
            let x = sim_box.map_or(local.x[i], |b| b.wrap(local.x[i]));
            boxes.candidates(x, &mut candidates);
            if candidates.is_empty() {
                return Err(outside(local.tag[i], x));
            }
            for &r in &candidates {
                routes.push((i as u32, r as u32, (send[r].len() / RECORD) as u32));
                pack(&local, i, x, &mut send[r]);
            }
        }
        let received = all_to_all(&self.comm, &send);
        self.timers.add(SediTimer::Routing, start.elapsed().as_secs_f64());

        // 2. Look for each received particle's cell, from its cell at the last step when this rank had it.
        let clock = Instant::now();
        let locator = self.locator.as_ref().ok_or_else(|| BridgeError::usage("the cells were not handed to the bridge"))?;
        let found: Vec<Vec<i32>> = received
            .iter()
            .map(|records| {
                records
                    .chunks_exact(RECORD)
                    .map(|r| {
                        let hint = self.last_cell.get(&(r[0] as i32)).copied();
                        locator.locate([r[1], r[2], r[3]], hint).map_or(-1, |c| c as i32)
                    })
                    .collect()
            })
            .collect();
        self.timers.add(SediTimer::Location, clock.elapsed().as_secs_f64());

        // 3. The answers back to the owners, who pick the lowest rank that found each atom.
        let clock = Instant::now();
        let answers = all_to_all(&self.comm, &found);
        let mut accept: Vec<Vec<u8>> = answers.iter().map(|a| vec![0u8; a.len()]).collect();
        for atom in routes.chunk_by(|a, b| a.0 == b.0) {
            let (i, _, _) = atom[0];
            let chosen = atom.iter().find(|&&(_, r, slot)| answers[r as usize][slot as usize] >= 0);
            let &(_, r, slot) = chosen.ok_or_else(|| {
                let i = i as usize;
                outside(local.tag[i], sim_box.map_or(local.x[i], |b| b.wrap(local.x[i])))
            })?;
            accept[r as usize][slot as usize] = 1;
        }
        let accepted = all_to_all(&self.comm, &accept);

        // 4. Keep the accepted ones, and check that each of LAMMPS's atoms is coupled exactly once.
        let mut particles = Particles::default();
        for (source, records) in received.iter().enumerate() {
            for (k, r) in records.chunks_exact(RECORD).enumerate() {
                if accepted[source][k] == 1 {
                    unpack_into(r, found[source][k] as u32, source as i32, &mut particles);
                }
            }
        }
        self.most_grains = self.most_grains.max(particles.len());
        let counts = [local.tag.len() as u64, particles.len() as u64];
        let mut totals = [0u64; 2];
        self.comm.all_reduce_into(&counts[..], &mut totals[..], SystemOperation::sum());
        if sim_box.is_some() {
            check_count(step, natoms, totals[0], totals[1])?;
        }
        self.last_cell = particles.tag.iter().copied().zip(particles.cell.iter().copied()).collect();
        self.timers.add(SediTimer::Routing, clock.elapsed().as_secs_f64());
        Ok(particles.sorted_by_tag())
    }

    /// One coupling step at simulated time `time` (s), given this rank's cell fields: route the particles to the
    /// ranks whose cells hold them ([`route`](Self::route)), average them onto the mesh, compute their forces,
    /// and send the forces back to LAMMPS's owner ranks, where `fix fluid/drag` takes them.
    ///
    /// The particle phase is averaged onto the mesh (deposition and diffusion smoothing): the solid fraction eps_s
    /// (capped at maxPossibleAlpha), the solid velocity U_s and the drag coefficient Kd, for `cell_fields`; each
    /// particle's drag uses eps_f = 1 − eps_s of its cell. On return, `force_density` (three per local cell) holds
    /// the smoothed reaction of the particles' drag and lift on the fluid (N/m^3), whose integral is minus the
    /// sum of those forces to 1e-10 (checked).
    pub fn couple(&mut self, time: f64, flow: &CellFlow, force_density: &mut [[f64; 3]]) -> Result<()> {
        let n_cells = self.mesh()?.n_cells();
        flow.check(n_cells)?;
        if force_density.len() != n_cells {
            return Err(BridgeError::usage(format!("couple: {n_cells} cells but {} force densities", force_density.len())));
        }
        let particles = self.route(time)?;
        let coupled = self.couple_routed(time, &particles, flow, force_density)?;

        // The forces back to the LAMMPS ranks that own the particles; those this rank owns too stay here.
        let clock = Instant::now();
        let me = self.comm.rank();
        let mut send = vec![Vec::new(); self.comm.size() as usize];
        let mut kept = Vec::new();
        for (i, h) in coupled.held.iter().enumerate() {
            let owner = particles.lammps_rank[i];
            if owner == me {
                kept.push((particles.tag[i], *h));
            } else {
                let out = &mut send[owner as usize];
                out.push(f64::from(particles.tag[i]));
                h.to_doubles(out);
            }
        }
        let received = all_to_all(&self.comm, &send);
        let run = self.run.as_mut().expect("routed above");
        run.table().publish(
            kept.into_iter().chain(
                received
                    .iter()
                    .flat_map(|r| r.chunks_exact(1 + SEDI_HELD_DOUBLES))
                    .map(|r| (r[0] as i32, SediHeldForce::from_doubles(&r[1..]))),
            ),
        );
        self.timers.add(SediTimer::Routing, clock.elapsed().as_secs_f64());
        self.write_trajectory(time, &particles, &coupled)?;
        self.running_mut()?.step += 1;
        Ok(())
    }

    /// Average this rank's routed particles onto its cells and compute their forces (see `couple`).
    fn couple_routed(
        &mut self,
        time: f64,
        p: &Particles,
        flow: &CellFlow,
        force_density: &mut [[f64; 3]],
    ) -> Result<Coupled> {
        let fluid = self.fluid.expect("checked at start");
        let config = &self.config;
        let mesh = self.mesh.as_ref().ok_or_else(|| BridgeError::usage("the mesh was not handed to the bridge"))?;
        let n_cells = mesh.n_cells();
        let comm = &self.comm;
        let step = self.running()?.step;
        let n = p.len();
        let clock = Instant::now();
        let cells: Vec<i32> = p.cell.iter().map(|&c| c as i32).collect();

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
            let smoothing = config.smoothing(bandwidth);
            let mut smoother = Smoother::new(mesh, &smoothing)?;
            smoother.resume_layers(self.resumed_layers);
            self.smoother = Some(smoother);
        }
        let smoother = self.smoother.as_mut().expect("built above");
        let halo = self.halo.as_ref();
        let volumes = mesh.volumes();
        // Deposit extensive quantities per particle, turn them into densities and smooth them together, with
        // the cell fields `alongside` sampled through the same kernels.
        let average = |smoother: &mut Smoother, amounts: &[Vec<f64>], alongside: &mut [Vec<f64>]| -> Result<Vec<Vec<f64>>> {
            let mut fields: Vec<Vec<f64>> = amounts
                .iter()
                .map(|amount| {
                    let mut field = vec![0.0; n_cells];
                    deposit(&cells, amount, &mut field);
                    for (f, v) in field.iter_mut().zip(volumes) {
                        *f /= v;
                    }
                    field
                })
                .collect();
            let mut views: Vec<&mut [f64]> = fields.iter_mut().map(|f| f.as_mut_slice()).collect();
            let mut along: Vec<&mut [f64]> = alongside.iter_mut().map(|f| f.as_mut_slice()).collect();
            smoother.smooth_alongside(mesh, halo, &mut views, &mut along)?;
            Ok(fields)
        };

        // Solid fraction first, with the solid momentum: the drag of each particle depends on eps_f at it.
        // Alongside, the pressure gradient the particles feel, sampled through the same kernels: the smoothing
        // is self-adjoint (volume-weighted), so sum_i V_p (S grad p)(cell_i) = integral of eps_s grad p, and the
        // particles' pressure force is exactly the complement of the fluid's −eps_f grad p: the mixture carries
        // the whole gradient (a fluidised bed's pressure drop is its weight).
        let particle_volume: Vec<f64> = p.d.iter().map(|d| sphere_volume(*d)).collect();
        let mut grad_p: Vec<Vec<f64>> = if config.particle_pressure_grad {
            (0..3).map(|k| flow.grad_p.iter().map(|g| g[k]).collect()).collect()
        } else {
            Vec::new()
        };
        let mut phase = average(
            smoother,
            &[
                particle_volume.clone(),
                (0..n).map(|i| particle_volume[i] * p.v[i][0]).collect(),
                (0..n).map(|i| particle_volume[i] * p.v[i][1]).collect(),
                (0..n).map(|i| particle_volume[i] * p.v[i][2]).collect(),
            ],
            &mut grad_p,
        )?
        .into_iter();
        let solid = phase.next().expect("four fields");
        let momentum: Vec<Vec<f64>> = phase.collect();
        let mut eps_f_cells = vec![0.0; n_cells];
        // The smoothing's solution is exact to its tolerance, relative to the field: 100 times that is noise.
        let largest = solid.iter().cloned().fold(0.0, f64::max);
        fluid_fraction(&solid, config.max_possible_alpha, 100.0 * config.diffusion_tolerance * largest, &mut eps_f_cells)?;
        let grad_p_seen: Vec<[f64; 3]> = if config.particle_pressure_grad {
            (0..n_cells).map(|c| [grad_p[0][c], grad_p[1][c], grad_p[2][c]]).collect()
        } else {
            vec![[0.0; 3]; n_cells]
        };
        self.timers.add(SediTimer::Averaging, clock.elapsed().as_secs_f64());

        // Forces on the particles: drag (implicit coefficient K), lift, buoyancy, the pressure gradient.
        let clock = Instant::now();
        let centres = mesh.centres();
        let drive_grad_p = self.drive_acceleration.map(|a| -fluid.rho * a);
        let mut held = vec![SediHeldForce::default(); n];
        let mut exchange = vec![[0.0; 3]; n]; // the forces whose reaction the fluid gets: drag and lift
        let mut fluid_velocity = vec![[0.0; 3]; n];
        for i in 0..n {
            let c = p.cell[i] as usize;
            let g = &flow.grad_u[c];
            let u_f = vector_at(config.interpolation, flow.u[c], g, centres[c], p.x[i]);
            let slip: [f64; 3] = std::array::from_fn(|k| u_f[k] - p.v[i][k]);
            let mut f = [0.0; 3];
            let mut k = 0.0;
            if config.particle_drag {
                k = config.drag_model.coefficient(&fluid, p.d[i], eps_f_cells[c], norm(slip));
                f = slip.map(|s| k * s);
            }
            if config.particle_lift {
                let l = lift(&fluid, config.lift_coefficient, p.d[i], slip, vorticity(g));
                (0..3).for_each(|k| f[k] += l[k]);
            }
            exchange[i] = f;
            if config.particle_buoyancy {
                let b = buoyancy(&fluid, p.d[i], config.g);
                (0..3).for_each(|k| f[k] += b[k]);
            }
            if config.particle_pressure_grad {
                let grad_p: [f64; 3] = std::array::from_fn(|k| grad_p_seen[c][k] + drive_grad_p[k]);
                let fp = pressure_gradient_force(p.d[i], grad_p);
                (0..3).for_each(|k| f[k] += fp[k]);
            }
            held[i] = SediHeldForce {
                force: f,
                drag_coefficient: k,
                position: p.x[i],
                velocity: p.v[i],
                velocity_gradient: std::array::from_fn(|k| g[k / 3][k % 3]),
                fluid_acceleration: flow.ddt_u[c],
            };
            fluid_velocity[i] = u_f;
            if let Some(bad) = f.iter().chain(&u_f).find(|x| !x.is_finite()) {
                return Err(BridgeError::Particle {
                    tag: p.tag[i].into(),
                    message: format!("at CFD step {step} (t = {time} s): non-finite force or fluid velocity ({bad})"),
                });
            }
        }
        self.timers.add(SediTimer::Closures, clock.elapsed().as_secs_f64());

        // The particle phase on the mesh: eps_s, U_s = (V_p u_p averaged) / eps_s, Kd = (K averaged) / rho_f,
        // and the reaction, minus the averaged drag and lift.
        let clock = Instant::now();
        let mut exchanged = average(
            smoother,
            &[
                held.iter().map(|h| h.drag_coefficient).collect(),
                exchange.iter().map(|f| -f[0]).collect(),
                exchange.iter().map(|f| -f[1]).collect(),
                exchange.iter().map(|f| -f[2]).collect(),
            ],
            &mut [],
        )?
        .into_iter();
        let k_d = exchanged.next().expect("four fields");
        let r: Vec<Vec<f64>> = exchanged.collect();
        // The reaction conserves momentum: its integral is minus the sum of the forces, over all ranks.
        let mut sums = [0.0; 7];
        for j in 0..n_cells {
            force_density[j] = [r[0][j], r[1][j], r[2][j]];
            for c in 0..3 {
                sums[c] += force_density[j][c] * volumes[j];
            }
        }
        for f in &exchange {
            for c in 0..3 {
                sums[3 + c] += f[c];
            }
            sums[6] += norm(*f);
        }
        let sums = sums.map(|s| halo.sum(s));
        let (integral, sum_forces, magnitude) = ([sums[0], sums[1], sums[2]], [sums[3], sums[4], sums[5]], sums[6]);
        let imbalance = (0..3).map(|c| (integral[c] + sum_forces[c]).abs()).fold(0.0, f64::max);
        if imbalance > 1e-10 * magnitude {
            return Err(BridgeError::usage(format!(
                "CFD step {step}: the averaged reaction integrates to {integral:?} N but the particles' drag and \
                 lift sum to {sum_forces:?} N (imbalance {imbalance:e} N, more than 1e-10 of {magnitude:e} N)"
            )));
        }
        self.timers.add(SediTimer::Averaging, clock.elapsed().as_secs_f64());
        for j in 0..n_cells {
            self.eps_s[j] = (1.0 - eps_f_cells[j]).max(0.0);
            self.k_d[j] = k_d[j] / fluid.rho;
            self.u_s[j] =
                if solid[j] > 0.0 { std::array::from_fn(|c| momentum[c][j] / solid[j]) } else { [0.0; 3] };
        }
        let eps_f = p.cell.iter().map(|&c| eps_f_cells[c as usize]).collect();
        Ok(Coupled { held, exchanged: exchange, fluid_velocity, eps_f })
    }

    /// Write the particle table at its interval: each rank's rows go to rank 0 in turn, so that no rank holds
    /// more than one rank's particles.
    fn write_trajectory(&mut self, time: f64, p: &Particles, coupled: &Coupled) -> Result<()> {
        let interval = self.config.trajectory_write_interval;
        let run = self.run.as_mut().expect("coupling");
        // A prescribed bed has no particles to write.
        if interval == 0 || !run.step.is_multiple_of(interval) || run.lammps.is_none() {
            return Ok(());
        }
        let mut rows = Vec::with_capacity(p.len() * TRAJECTORY_NUMBERS);
        for i in 0..p.len() {
            rows.push(time);
            rows.push(f64::from(p.tag[i]));
            rows.push(p.d[i]);
            rows.push(p.rho[i]);
            rows.extend_from_slice(&p.x[i]);
            rows.extend_from_slice(&p.v[i]);
            rows.extend_from_slice(&coupled.fluid_velocity[i]);
            rows.push(coupled.eps_f[i]);
            rows.extend_from_slice(&coupled.held[i].force);
            rows.extend_from_slice(&coupled.exchanged[i]);
            rows.extend_from_slice(&coupled.held[i].fluid_acceleration);
        }
        let root = self.comm.process_at_rank(0);
        if self.comm.rank() != 0 {
            root.send(&rows[..]);
            return Ok(());
        }
        let out = run.trajectory.as_mut().expect("rank 0 writes the particle table");
        out.write_rows(&rows)?;
        for r in 1..self.comm.size() {
            let (other, _) = self.comm.process_at_rank(r).receive_vec::<f64>();
            out.write_rows(&other)?;
        }
        out.flush()
    }

    /// At a write time `time` (s; `time_name` as the solver names its folder), collective: LAMMPS's restart
    /// (`lammpsRestart`), then the snapshot (`snapshots`).
    pub fn write(&mut self, time: f64, time_name: &str, u: &[[f64; 3]], p: &[f64]) -> Result<()> {
        if self.config.lammps_restart && self.running()?.lammps.is_some() {
            let dir = self.case_dir.join(LAMMPS_RESTART_DIR);
            if self.comm.rank() == 0 {
                std::fs::create_dir_all(&dir).map_err(BridgeError::io(format!("create {}", dir.display())))?;
            }
            self.comm.barrier();
            let run = self.running_mut()?;
            let lammps = run.lammps.as_ref().expect("checked above");
            lammps.command(&format!("write_restart {}", dir.join(time_name).display()))?;
            run.needs_setup = true;
            if self.comm.rank() == 0 {
                let layers = self.smoother.as_ref().and_then(|s| s.layers_needed());
                write_smoothing_state(&smoothing_state_file(&dir.join(time_name)), layers)?;
            }
        }
        if self.config.snapshots {
            self.write_snapshot(time, u, p)?;
        }
        Ok(())
    }

    /// Write a snapshot at a write time (collective): LAMMPS's grains with the fluid force of the last coupling
    /// step and their contact counts, the contacts at `contactWriteInterval`, and the fluid fields: the fluid
    /// velocity `u` (m/s) and kinematic pressure `p` (m^2/s^2) given per cell, eps_s and U_s of the last
    /// coupling step. Everything goes to rank 0 one rank at a time, cells in rank order. The mesh is written
    /// with the first.
    fn write_snapshot(&mut self, time: f64, u: &[[f64; 3]], p: &[f64]) -> Result<()> {
        let n = self.mesh()?.n_cells();
        if u.len() != n || p.len() != n {
            return Err(BridgeError::usage(format!("write_snapshot: {n} cells, but fields of other sizes given")));
        }
        let interval = self.config.contact_write_interval;
        let run = self.running()?;
        let (Some(probe), Some(lammps)) = (run.probe.as_ref(), run.lammps.as_ref()) else { return Ok(()) };
        let with_contacts = interval > 0 && run.snapshots_written.is_multiple_of(interval);
        let table = run.table();
        let fluid_force = |tag: i32| {
            let mut held = [SediHeldForce::default()];
            table.lookup(&[tag], &mut held).map_or([0.0; 3], |_| held[0].force)
        };
        let grains = probe.gather(lammps, &self.comm, fluid_force, with_contacts)?;
        let (step, first) = (run.step, run.snapshots_written == 0);
        let whole_mesh = if first { self.gather_snapshot_mesh()? } else { None };
        let mut rows = Vec::with_capacity(n * 8);
        for c in 0..n {
            rows.push(self.eps_s[c]);
            rows.extend_from_slice(&u[c]);
            rows.extend_from_slice(&self.u_s[c]);
            rows.push(p[c]);
        }
        let gathered = gather_to_root(&self.comm, rows);
        let run = self.running_mut()?;
        run.snapshots_written += 1;
        let Some(rows) = gathered else { return Ok(()) };
        let mut fluid = FluidSnapshot::default();
        for r in rows.concat().chunks_exact(8) {
            fluid.eps_s.push(r[0]);
            fluid.u.push([r[1], r[2], r[3]]);
            fluid.u_s.push([r[4], r[5], r[6]]);
            fluid.p.push(r[7]);
        }
        let out = run.snapshots.as_mut().expect("rank 0 writes the snapshots");
        if let Some(mesh) = whole_mesh {
            out.write_mesh(&mesh)?;
        }
        let (particles, contacts) = grains.expect("rank 0 gathers the grains");
        out.write(time, step, &particles, Some(&fluid), contacts.as_ref())
    }

    /// Every rank's cells for the snapshot file, on rank 0 (collective): centres, volumes and heights in rank
    /// order, and the vertices and hexahedra (their vertex numbers offset by rank) if every rank's cells are
    /// hexahedra.
    fn gather_snapshot_mesh(&self) -> Result<Option<FluidMesh>> {
        let mesh = self.mesh()?;
        let CellShapes { height, points, hexahedra: hex } = self.cell_shapes.clone().unwrap_or_default();
        let mut rows = Vec::with_capacity(mesh.n_cells() * 5);
        for c in 0..mesh.n_cells() {
            rows.extend_from_slice(&mesh.centres()[c]);
            rows.push(mesh.volumes()[c]);
            rows.push(height.get(c).copied().unwrap_or(0.0));
        }
        let mut not_hex = 0i32;
        self.comm.all_reduce_into(&i32::from(hex.len() != mesh.n_cells()), &mut not_hex, SystemOperation::sum());
        let (points, hex) = if not_hex == 0 { (points, hex) } else { (Vec::new(), Vec::new()) };
        let rows = gather_to_root(&self.comm, rows);
        let points = gather_to_root(&self.comm, points.iter().flatten().copied().collect::<Vec<f64>>());
        let hex = gather_to_root(&self.comm, hex.iter().flatten().copied().collect::<Vec<u32>>());
        let (Some(rows), Some(points), Some(hex)) = (rows, points, hex) else { return Ok(None) };
        let mut whole = FluidMesh::default();
        for r in rows.concat().chunks_exact(5) {
            whole.centre.push([r[0], r[1], r[2]]);
            whole.volume.push(r[3]);
            whole.height.push(r[4]);
        }
        for (pts, cells) in points.iter().zip(&hex) {
            let offset = whole.points.len() as u32;
            whole.points.extend(pts.chunks_exact(3).map(|c| [c[0], c[1], c[2]]));
            whole.hexahedra.extend(cells.chunks_exact(8).map(|c| std::array::from_fn(|k| c[k] + offset)));
        }
        Ok(Some(whole))
    }

    /// Advance LAMMPS by the M sub-steps of one CFD step, with the forces of the last `couple` held.
    pub fn evolve(&mut self) -> Result<()> {
        let run = self.running_mut()?;
        if run.table().generation() != run.step {
            return Err(BridgeError::usage("evolve: couple the particles to the fluid first, once per CFD step"));
        }
        let pre = if run.needs_setup { "yes" } else { "no" };
        run.needs_setup = false;
        if let Some(lammps) = run.lammps.as_ref() {
            let (clock, fetched) = (Instant::now(), run.table().lookup_seconds());
            if let Some(fix) = run.fix_library.as_ref() {
                fix.refresh_forces(lammps)?;
            }
            lammps.command(&format!("run {} pre {pre} post no", run.substeps))?;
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
    ///   k_d = eps_s / V_p K(d, 1 − eps_s, |U|) / rho_f, K the drag law's coefficient of one particle, in every
    ///   cell or, with `prescribedBedHeight` h, in the cells whose centre x has −x·g/|g| < h (clear fluid above:
    ///   eps_s = k_d = 0).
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
            // Before the first coupling step the solver's eps_s and U_s stay: those of its start time's folder (a
            // restart continues with the particle phase it wrote), or zero at a fresh start.
            if self.running()?.step > 0 {
                eps_s.copy_from_slice(&self.eps_s);
                u_s.copy_from_slice(&self.u_s);
            }
            k_d.copy_from_slice(&self.k_d);
            u_d.copy_from_slice(u);
            return Ok(());
        }
        let fluid = self.fluid.expect("checked at start");
        let (alpha, d) = (self.config.prescribed_solid_fraction, self.config.prescribed_diameter);
        let per_volume = alpha / sphere_volume(d) / fluid.rho;
        u_s.iter_mut().for_each(|v| *v = [0.0; 3]);
        u_d.iter_mut().for_each(|v| *v = [0.0; 3]);
        let up = self.config.g.map(|c| -c / norm(self.config.g));
        let centres = self.mesh()?.centres();
        for i in 0..n {
            let in_bed = self.config.prescribed_bed_height.is_none_or(|h| dot(centres[i], up) < h);
            if in_bed {
                eps_s[i] = alpha;
                k_d[i] = per_volume * self.config.drag_model.coefficient(&fluid, d, 1.0 - alpha, norm(u[i]));
            } else {
                eps_s[i] = 0.0;
                k_d[i] = 0.0;
            }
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
        let peak = crate::heap::bytes().1 as f64;
        let per_grain = if self.most_grains > 0 { peak / self.most_grains as f64 } else { 0.0 };
        let local = [peak, per_grain];
        let mut most = [0.0; 2];
        self.comm.all_reduce_into(&local[..], &mut most[..], SystemOperation::max());
        most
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
    fn routed_records_give_diameter_and_density_and_sort_by_tag() {
        let local = LocalAtoms {
            tag: vec![5, 2],
            x: vec![[1.0, 2.0, 3.0], [4.0, 5.0, 6.0]],
            v: vec![[0.0; 3], [0.1, 0.2, 0.3]],
            radius: vec![1e-4, 2e-4],
            mass: vec![2650.0 * sphere_volume(2e-4), 1000.0 * sphere_volume(4e-4)],
        };
        let mut p = Particles::default();
        for i in 0..2 {
            let mut buf = Vec::new();
            pack(&local, i, local.x[i], &mut buf);
            assert_eq!(buf.len(), RECORD);
            unpack_into(&buf, 10 + i as u32, 3, &mut p);
        }
        let p = p.sorted_by_tag();
        assert_eq!(p.tag, vec![2, 5]);
        assert_eq!(p.x[0], [4.0, 5.0, 6.0]);
        assert_eq!(p.cell, vec![11, 10]);
        assert_eq!(p.lammps_rank, vec![3, 3]);
        assert_eq!(p.d, vec![4e-4, 2e-4]);
        assert!((p.rho[0] - 1000.0).abs() < 1e-9 && (p.rho[1] - 2650.0).abs() < 1e-9);
    }

    /// The averaging's state beside a LAMMPS restart reads back as written; a bad entry names the file and the
    /// entry; a restart without the file (older runs) starts from the bound.
    #[test]
    fn smoothing_state_beside_the_restart_round_trips() {
        let dir = std::env::temp_dir().join(format!("sedi-state-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let file = smoothing_state_file(&dir.join("0.002"));
        assert!(file.ends_with("0.002.smoothing"));
        for layers in [Some(37), None] {
            write_smoothing_state(&file, layers).unwrap();
            assert_eq!(read_smoothing_state(&file).unwrap(), layers);
        }
        std::fs::write(&file, "regionLayers many;\n").unwrap();
        let e = read_smoothing_state(&file).unwrap_err().to_string();
        assert!(e.contains("0.002.smoothing") && e.contains("regionLayers") && e.contains("'many'"), "{e}");
        std::fs::remove_file(&file).unwrap();
        assert_eq!(read_smoothing_state(&file).unwrap(), None);
        std::fs::remove_dir_all(&dir).unwrap();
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
        let msg = check_atoms(&local).unwrap_err().to_string();
        assert!(msg.starts_with("particle 42: non-finite"), "{msg}");
    }

    #[test]
    fn vorticity_of_a_shear_flow() {
        // U = (s y, 0, 0): grad[1][0] = s, curl U = (0, 0, −s).
        let mut g = [[0.0; 3]; 3];
        g[1][0] = 2.0;
        assert_eq!(vorticity(&g), [0.0, 0.0, -2.0]);
    }
}
