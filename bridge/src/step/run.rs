//! A started run: LAMMPS opened on the bridge's communicator with the case's input script, checked against the
//! fluid, or a prescribed bed; and what the run writes.

use crate::config::CouplingConfig;
use crate::error::{BridgeError, Result, CLOUD_PROPERTIES};
use crate::geom::{Bounds, SimulationBox};
use crate::host::{register_fix_styles, FixApi, FixLibrary, ForceTable, Lammps, SnapshotProbe};
use crate::io::snapshot::{RunInfo, SnapshotWriter};
use crate::io::trajectory::TrajectoryWriter;
use mpi::topology::SimpleCommunicator;
use std::path::{Path, PathBuf};

/// The folder of the case where LAMMPS's restarts go, one file per write time.
pub const LAMMPS_RESTART_DIR: &str = "lammpsRestart";

pub(super) struct CoupledRun {
    pub lammps: Option<Lammps>,
    pub fix_library: Option<FixLibrary>,
    /// Owned here; LAMMPS's fix instances hold a pointer to it until LAMMPS is closed.
    forces: *mut ForceTable,
    /// DEM sub-steps per CFD step, re-derived whenever the CFD step changes
    pub substeps: u64,
    /// LAMMPS's `timestep` (s)
    pub dem_time_step: f64,
    /// LAMMPS must set up its next run (`pre yes`): the first, and after a `write_restart` (which migrates the
    /// atoms and rebuilds the ghosts)
    pub needs_setup: bool,
    pub step: u64,
    pub trajectory: Option<TrajectoryWriter>,
    /// LAMMPS's computes for the snapshots, and the snapshot file (rank 0)
    pub probe: Option<SnapshotProbe>,
    pub snapshots: Option<SnapshotWriter>,
    pub snapshots_written: u64,
}

impl Drop for CoupledRun {
    fn drop(&mut self) {
        // Close LAMMPS first: its fix instances detach from the force table as they are destroyed.
        self.lammps.take();
        drop(unsafe { Box::from_raw(self.forces) });
    }
}

/// The number of DEM sub-steps per CFD step, M = dt_cfd / dt_dem, which must be an integer to 1e-9 of itself
/// (1e-4 / 2e-6 evaluates to 50.00000000000001).
pub fn substeps(dt_cfd: f64, dt_dem: f64) -> std::result::Result<u64, String> {
    whole_dem_steps(dt_cfd, dt_dem).ok_or_else(|| {
        format!(
            "the CFD time step {dt_cfd} s (system/controlDict deltaT) is not an integer multiple of the DEM time \
             step {dt_dem} s (LAMMPS 'timestep'): their ratio is {}",
            dt_cfd / dt_dem
        )
    })
}

/// `span / dt_dem` when it is a whole number (at least 1) to 1e-9 of itself.
fn whole_dem_steps(span: f64, dt_dem: f64) -> Option<u64> {
    let ratio = span / dt_dem;
    let m = ratio.round();
    (ratio.is_finite() && m >= 1.0 && (ratio - m).abs() <= 1e-9 * ratio).then_some(m as u64)
}

/// The DEM sub-steps of the next CFD step when the solver sets its step from the Courant number (controlDict
/// `adjustTimeStep yes`): the most whole DEM steps of `dt_dem` (s) within the step it wants, `dt_wanted` (s), and at
/// least one. With `dem_steps_to_write` (the DEM steps left to the next write time, `writeControl
/// adjustableRunTime`), the CFD steps it takes at that rate to reach the write time share its DEM steps as evenly
/// as they can (never more than the rate), so that the last of them ends on the write time.
pub fn adjusted_substeps(dt_wanted: f64, dt_dem: f64, dem_steps_to_write: Option<u64>) -> u64 {
    // 1e-9: a step of exactly M DEM steps evaluates to M − round-off
    let most = (dt_wanted / dt_dem * (1.0 + 1e-9)).floor().max(1.0) as u64;
    match dem_steps_to_write {
        Some(left) if left > 0 => left.div_ceil(left.div_ceil(most)),
        _ => most,
    }
}

/// The DEM steps left from `time` (s) to the next write time of a run that writes every `write_interval` (s) from
/// `start_time` (s) (OpenFOAM's `adjustableRunTime`: its write times are start_time + k write_interval), or an error
/// if the write interval is not a whole number of DEM steps.
pub fn dem_steps_to_write(
    time: f64,
    start_time: f64,
    write_interval: f64,
    dt_dem: f64,
) -> std::result::Result<u64, String> {
    let interval = whole_dem_steps(write_interval, dt_dem).ok_or_else(|| {
        format!(
            "with writeControl adjustableRunTime and adjustTimeStep, the write interval {write_interval} s \
             (system/controlDict writeInterval) must be a whole number of DEM time steps {dt_dem} s (LAMMPS \
             'timestep'), so that the CFD steps can end on the write times: their ratio is {}",
            write_interval / dt_dem
        )
    })?;
    let done = ((time - start_time) / dt_dem).round().max(0.0) as u64;
    Ok(interval - done % interval)
}

/// Where a run starts, and what it continues from.
pub(super) struct Start<'a> {
    pub case_dir: &'a Path,
    pub config: &'a CouplingConfig,
    /// the fluid's density (kg/m^3), which the fix's `rhof` must match
    pub rho_f: f64,
    pub dt_cfd: f64,
    /// the solver's start time as it names its time folders, and LAMMPS's restart written then (none at 0)
    pub start_time: &'a str,
    pub restart: Option<&'a Path>,
    /// the fluid mesh's extent and periodic directions, which LAMMPS's box must agree with
    pub domain: MeshDomain,
    pub rank: usize,
    /// the calls `fix fluid/drag` makes into the bridge
    pub fix_api: &'static FixApi,
}

impl CoupledRun {
    /// A run without LAMMPS: a prescribed bed.
    pub fn prescribed() -> Self {
        Self::new(None)
    }

    fn new(lammps: Option<Lammps>) -> Self {
        CoupledRun {
            lammps,
            fix_library: None,
            forces: Box::into_raw(Box::<ForceTable>::default()),
            substeps: 0,
            dem_time_step: 0.0,
            needs_setup: true,
            step: 0,
            trajectory: None,
            probe: None,
            snapshots: None,
            snapshots_written: 0,
        }
    }

    pub fn table(&self) -> &ForceTable {
        unsafe { &*self.forces }
    }

    /// Open LAMMPS on `comm`, register `fix fluid/drag`, run the case's input script and check that the two codes
    /// agree: SI units, a fix fluid/drag, the fix's carrier density, a whole number of DEM steps per CFD step, and
    /// on a restart LAMMPS's step count.
    pub fn open(comm: SimpleCommunicator, s: &Start) -> Result<Self> {
        let input = lammps_input(s.case_dir, s.config)?;
        let log = s.case_dir.join("log.lammps");
        let mut args = vec!["-log".into(), log.to_string_lossy().into_owned(), "-nocite".into()];
        if let Some(file) = s.restart {
            args.extend(["-var".into(), "sedi_restarting".into(), "1".into()]);
            args.extend(["-var".into(), "sedi_restart_file".into(), file.to_string_lossy().into_owned()]);
        }
        let mut run = CoupledRun::new(Some(Lammps::open(comm, &args)?));
        let lammps = run.lammps.as_ref().expect("opened above");
        run.fix_library = Some(register_fix_styles(lammps, run.forces, s.fix_api)?);
        lammps.file(&input)?;
        // LAMMPS drops an atom that leaves a fixed boundary and, at its next thermo output, stops with "Lost
        // atoms" and the counts only: told to warn, it goes on, and the bridge names the grains at the next
        // coupling step from their last records (`Bridge::route`).
        lammps.command("thermo_modify lost warn")?;

        // Every check of the script against the case, all reported at once (but those without which the others
        // cannot be made).
        let mut problems: Vec<String> = Vec::new();
        let units = lammps.units()?;
        if units != "si" {
            problems.push(format!("uses 'units {units}'; the coupling works in SI: use 'units si'"));
        }
        if run.table().fix_instances() == 0 {
            problems.push("defines no 'fix ID group fluid/drag': the particles would feel no fluid force".into());
        }
        let rho_f = s.rho_f;
        if let Some(rho) = run.table().fix_options().carrier_density.filter(|r| (r - rho_f).abs() > 1e-9 * rho_f) {
            problems.push(format!(
                "fix fluid/drag gives 'rhof {rho}' but the fluid's density is {rho_f} kg/m^3 \
                 (constant/transportProperties rhob)"
            ));
        }
        let library = run.fix_library.as_ref().expect("registered above");
        problems.extend(library.fix_problems(lammps).iter().flat_map(|text| text.lines().map(String::from)));
        problems.extend(check_gravity(&library.gravities(lammps), s.config.g).err());
        problems.extend(check_box(&lammps.simulation_box()?, library.fixed_boundaries(lammps), &s.domain).err());
        run.dem_time_step = lammps.timestep()?;
        match substeps(s.dt_cfd, run.dem_time_step) {
            Ok(m) => run.substeps = m,
            Err(e) => problems.push(e),
        }
        // LAMMPS keeps its step count in the restart; a script that read its data file instead starts at 0. From
        // the time and the DEM step: the CFD step may have changed on the way (adjustTimeStep).
        let expected = (s.start_time.parse::<f64>().unwrap_or(0.0) / run.dem_time_step).round() as u64;
        let step = lammps.step()?;
        if step != expected {
            problems.push(step_mismatch(s.start_time, s.restart, run.dem_time_step, expected, step));
        }
        if !problems.is_empty() {
            let message = match problems.as_slice() {
                [one] => one.clone(),
                many => format!(
                    "{} problems:\n{}",
                    many.len(),
                    many.iter().enumerate().map(|(k, p)| format!("  {}. {p}", k + 1)).collect::<Vec<_>>().join("\n")
                ),
            };
            return Err(BridgeError::LammpsInput { path: input.clone(), message });
        }
        if s.config.snapshots {
            let pair_style = run.fix_library.as_ref().and_then(|f| f.pair_style(lammps));
            let probe = SnapshotProbe::define(lammps, pair_style.as_deref())?;
            if !probe.has_contacts() && s.config.contact_write_interval > 0 && s.rank == 0 {
                println!(
                    "sedibridge: the pair style ({}) is not granular: the snapshots carry no contacts",
                    pair_style.as_deref().unwrap_or("none")
                );
            }
            run.probe = Some(probe);
            if s.rank == 0 {
                let path = s.case_dir.join("postProcessing").join("snapshots").join(s.start_time).join("snapshots.h5");
                let info = RunInfo { sim_box: lammps.simulation_box()?, gravity: s.config.g };
                run.snapshots = Some(SnapshotWriter::create(&path, &info)?);
            }
        }
        if s.config.trajectory_write_interval > 0 && s.rank == 0 {
            run.trajectory = Some(TrajectoryWriter::create(s.case_dir, s.start_time)?);
        }
        Ok(run)
    }
}

/// What the fluid mesh is along one axis.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum MeshDirection {
    /// between boundaries
    Bounded,
    /// periodic: cyclic patches
    Periodic,
    /// not solved: empty patches (a 2-D mesh), so LAMMPS's box may be anything there
    Empty,
}

/// What the fluid mesh spans, over all ranks: its bounding box (m) and what it is along each axis.
#[derive(Clone, Copy, Debug)]
pub struct MeshDomain {
    pub bounds: Bounds,
    pub periodic: [MeshDirection; 3],
}

const AXES: [&str; 3] = ["x", "y", "z"];

/// The smoothing's bandwidth against the mesh: beyond the mesh's largest extent the kernel spreads each grain over
/// the whole domain, which no averaging means (the paper's is 4 d).
pub(super) fn check_bandwidth(bandwidth: f64, domain: &MeshDomain) -> Result<()> {
    let [lo, hi] = domain.bounds;
    let largest = (0..3).map(|d| hi[d] - lo[d]).fold(0.0, f64::max);
    if bandwidth > largest {
        return Err(BridgeError::Dictionary {
            file: CLOUD_PROPERTIES.into(),
            entry: "diffusionBandWidth".into(),
            message: format!(
                "{bandwidth} m is wider than the fluid mesh, at most {largest} m across: the averaging would spread \
                 every grain over the whole domain (a few grain diameters is usual: the paper's kernel is 4 d)"
            ),
        });
    }
    Ok(())
}

/// Every `fix gravity` of the script (ID, acceleration in m/s^2) against the dictionary's `g`, from which the bridge
/// computes the grains' buoyancy: they must be the same vector, and a non-zero `g` needs a fix gravity.
pub(super) fn check_gravity(fixes: &[(String, [f64; 3])], g: [f64; 3]) -> std::result::Result<(), String> {
    let norm = |a: [f64; 3]| (a[0] * a[0] + a[1] * a[1] + a[2] * a[2]).sqrt();
    let show = |a: [f64; 3]| format!("({} {} {})", a[0], a[1], a[2]);
    if fixes.is_empty() && norm(g) > 0.0 {
        return Err(format!(
            "has no fix gravity, but {CLOUD_PROPERTIES} gives g {}: the grains would get the fluid's buoyancy \
             against g and no weight. Add 'fix ID group gravity {} vector ...', or set g (0 0 0)",
            show(g),
            norm(g)
        ));
    }
    for (id, a) in fixes {
        let gap = norm([a[0] - g[0], a[1] - g[1], a[2] - g[2]]);
        if gap > 1e-9 * norm(g).max(norm(*a)) {
            return Err(format!(
                "fix {id} gravity pulls with {} m/s^2, but {CLOUD_PROPERTIES} gives g {}: the grains' weight and \
                 their buoyancy must use the same gravity",
                show(*a),
                show(g)
            ));
        }
    }
    Ok(())
}

/// LAMMPS's box against the fluid mesh: periodic in the same directions, over the same span where periodic, and
/// where both ends are fixed (`boundary f`), at least over the mesh (grains could not reach the rest of the fluid,
/// and LAMMPS drops the atoms placed there). Shrink-wrapped directions follow the grains and are not checked.
pub(super) fn check_box(b: &SimulationBox, fixed: [bool; 3], mesh: &MeshDomain) -> std::result::Result<(), String> {
    let [lo, hi] = mesh.bounds;
    for d in 0..3 {
        let (axis, length) = (AXES[d], hi[d] - lo[d]);
        let tolerance = 1e-6 * length;
        let spans = format!(
            "LAMMPS's box spans {} to {} m along {axis}, the fluid mesh {} to {} m",
            b.lo[d], b.hi[d], lo[d], hi[d]
        );
        if mesh.periodic[d] == MeshDirection::Empty {
            continue;
        }
        match (b.periodic[d], mesh.periodic[d] == MeshDirection::Periodic) {
            (true, false) => {
                return Err(format!(
                    "makes the box periodic along {axis} ('boundary' p), but the fluid mesh has no cyclic patches \
                     along {axis}: grains would pass through the fluid's boundary. Make it f (a wall) or s"
                ))
            }
            (false, true) => {
                return Err(format!(
                    "makes the box non-periodic along {axis}, but the fluid mesh is periodic there (cyclic \
                     patches): grains would stop at a boundary the fluid does not have. Make it p ('boundary')"
                ))
            }
            (true, true) if (b.lo[d] - lo[d]).abs() > tolerance || (b.hi[d] - hi[d]).abs() > tolerance => {
                return Err(format!("{spans}: along a periodic direction they must be the same"));
            }
            (false, false) if fixed[d] && (b.lo[d] > lo[d] + tolerance || b.hi[d] < hi[d] - tolerance) => {
                return Err(format!(
                    "{spans}: the box must cover the mesh, or the grains cannot reach all of the fluid and \
                     atoms placed outside the box are not created"
                ));
            }
            _ => {}
        }
    }
    Ok(())
}

/// The error of a LAMMPS step count that does not match the solver's start time, with the causes it can have.
fn step_mismatch(start_time: &str, restart: Option<&Path>, dt_dem: f64, expected: u64, step: u64) -> String {
    let Some(file) = restart else {
        return format!(
            "LAMMPS is at step {step} before the coupled run starts at time {start_time} (DEM step {expected}): the \
             script runs LAMMPS itself ('run' or 'minimize'). Leave the coupled run to the solver, which runs \
             LAMMPS deltaT / timestep steps every CFD step; a bed the script prepares with runs of its own (before \
             fix fluid/drag) must end with 'reset_timestep {expected}', so that LAMMPS's time is the fluid's"
        );
    };
    let head = format!(
        "the run restarts at time {start_time} (DEM step {expected} of {dt_dem} s) from {}, but LAMMPS is at step \
         {step}",
        file.display()
    );
    if step == 0 {
        format!(
            "{head}: the script reads its data file instead of the restart. Read it with `variable sedi_restarting \
             index 0` and if \"${{sedi_restarting}} == 1\" then \"read_restart ${{sedi_restart_file}}\" else \
             \"read_data ...\""
        )
    } else {
        format!(
            "{head}, {} s at this timestep: either the DEM timestep differs from the one the restart was written \
             with (keep LAMMPS's 'timestep' across a restart), or the script runs LAMMPS itself after reading the \
             restart (leave the runs to the solver)",
            step as f64 * dt_dem
        )
    }
}

/// The LAMMPS input script named by the dictionary, checked to exist before LAMMPS sees it.
pub(super) fn lammps_input(case_dir: &Path, config: &CouplingConfig) -> Result<PathBuf> {
    let path = case_dir.join(&config.lammps_input);
    if !path.is_file() {
        return Err(BridgeError::File {
            what: format!("{CLOUD_PROPERTIES}: entry 'lammpsInput': the LAMMPS input script"),
            path,
            reason: "does not exist".into(),
        });
    }
    Ok(path)
}

/// The LAMMPS restart to continue from when the run starts at `start_time`: none at time 0; otherwise the one
/// written at that time, which must exist.
pub(super) fn lammps_restart_file(case_dir: &Path, start_time: &str) -> Result<Option<PathBuf>> {
    if start_time.parse::<f64>().is_ok_and(|t| t == 0.0) {
        return Ok(None);
    }
    let file = case_dir.join(LAMMPS_RESTART_DIR).join(start_time);
    if !file.is_file() {
        return Err(BridgeError::File {
            what: format!(
                "the run starts at time {start_time}: LAMMPS's restart (written at the write times with lammpsRestart on)"
            ),
            path: file,
            reason: "does not exist".into(),
        });
    }
    Ok(Some(file))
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

    /// A Courant-limited step becomes whole DEM steps, at least one, and the steps before a write time share its
    /// DEM steps evenly: 100 left at up to 30 a step are 4 steps of 25, not 30 + 30 + 30 + 10.
    #[test]
    fn adjusted_steps_are_whole_dem_steps_that_end_on_the_write_times() {
        let dt = 2.5e-6;
        assert_eq!(adjusted_substeps(2.5e-4, dt, None), 100);
        assert_eq!(adjusted_substeps(2.5e-4 - 1e-12, dt, None), 99);
        assert_eq!(adjusted_substeps(1e-7, dt, None), 1);
        assert_eq!(adjusted_substeps(30.5 * dt, dt, Some(100)), 25);
        assert_eq!(adjusted_substeps(30.5 * dt, dt, Some(7)), 7);
        assert_eq!(adjusted_substeps(30.0 * dt, dt, Some(30)), 30);
        // every split of any remainder lands on the write time, none larger than the rate
        for most in 1..40u64 {
            for left in 1..200u64 {
                let (mut t, mut steps) = (0, 0);
                while t < left {
                    let m = adjusted_substeps(most as f64 * dt, dt, Some(left - t));
                    assert!(m >= 1 && m <= most);
                    t += m;
                    steps += 1;
                }
                assert_eq!(t, left);
                assert_eq!(steps, left.div_ceil(most), "{left} DEM steps at up to {most} a CFD step");
            }
        }
    }

    /// The reduced sheet-flow case's box (cyclic in x and z, walls in y) against LAMMPS boxes.
    #[test]
    fn lammps_box_must_match_the_periodic_mesh_and_cover_it_elsewhere() {
        use MeshDirection::{Bounded, Empty, Periodic};
        let mesh =
            MeshDomain { bounds: [[0.0, 0.0, 0.0], [5.6e-3, 75e-3, 3.24e-3]], periodic: [Periodic, Bounded, Periodic] };
        let lammps =
            |hi_y: f64, periodic: [bool; 3]| SimulationBox { lo: [0.0; 3], hi: [5.6e-3, hi_y, 3.24e-3], periodic };
        let fixed = [false, true, false];
        assert_eq!(check_box(&lammps(75e-3, [true, false, true]), fixed, &mesh), Ok(()));
        // taller than the mesh: a grain above it is caught when it gets there
        assert_eq!(check_box(&lammps(80e-3, [true, false, true]), fixed, &mesh), Ok(()));
        let low = check_box(&lammps(70e-3, [true, false, true]), fixed, &mesh).unwrap_err();
        assert!(low.contains("along y") && low.contains("must cover the mesh"), "{low}");
        // shrink-wrapped: follows the grains
        assert_eq!(check_box(&lammps(70e-3, [true, false, true]), [false; 3], &mesh), Ok(()));
        let walls = check_box(&lammps(75e-3, [false, false, true]), fixed, &mesh).unwrap_err();
        assert!(walls.contains("non-periodic along x"), "{walls}");
        let through = check_box(&lammps(75e-3, [true, true, true]), fixed, &mesh).unwrap_err();
        assert!(through.contains("periodic along y"), "{through}");
        let mut short = lammps(75e-3, [true, false, true]);
        short.hi[2] = 3.0e-3;
        assert!(check_box(&short, fixed, &mesh).unwrap_err().contains("along z"));
        // a 2-D mesh (empty in z): the box may be periodic there, or not, of any span
        let flat = MeshDomain { periodic: [Periodic, Bounded, Empty], ..mesh };
        assert_eq!(check_box(&short, fixed, &flat), Ok(()));
        assert_eq!(check_box(&lammps(75e-3, [true, false, false]), fixed, &flat), Ok(()));
    }

    #[test]
    fn gravity_of_the_script_must_be_the_dictionarys() {
        let g = [0.0, -9.81, 0.0];
        assert_eq!(check_gravity(&[("weight".into(), g)], g), Ok(()));
        assert_eq!(check_gravity(&[], [0.0; 3]), Ok(()));
        let tenfold = check_gravity(&[("weight".into(), [0.0, -98.1, 0.0])], g).unwrap_err();
        assert!(tenfold.starts_with("fix weight gravity pulls with (0 -98.1 0) m/s^2"), "{tenfold}");
        assert!(check_gravity(&[], g).unwrap_err().starts_with("has no fix gravity"));
    }

    #[test]
    fn a_step_mismatch_names_its_likely_cause() {
        let restart = Path::new("lammpsRestart/0.01");
        assert!(step_mismatch("0", None, 1e-5, 0, 10).contains("runs LAMMPS itself"));
        assert!(step_mismatch("0.01", Some(restart), 1e-5, 1000, 0).contains("reads its data file instead"));
        let other = step_mismatch("0.01", Some(restart), 1e-5, 1000, 500);
        assert!(other.contains("0.005 s at this timestep") && other.contains("DEM timestep differs"), "{other}");
    }

    #[test]
    fn bandwidth_wider_than_the_mesh_is_refused() {
        let mesh = MeshDomain { bounds: [[0.0; 3], [4e-3, 8e-3, 4e-3]], periodic: [MeshDirection::Bounded; 3] };
        assert!(check_bandwidth(1.08e-3, &mesh).is_ok());
        let e = check_bandwidth(0.2, &mesh).unwrap_err().to_string();
        assert!(e.contains("diffusionBandWidth") && e.contains("at most 0.008 m across"), "{e}");
    }

    #[test]
    fn write_times_count_in_dem_steps_from_the_start_time() {
        let dt = 2.5e-6;
        assert_eq!(dem_steps_to_write(0.0, 0.0, 0.05, dt), Ok(20_000));
        assert_eq!(dem_steps_to_write(0.0499, 0.0, 0.05, dt), Ok(40));
        // on a write time, the next one is a whole interval away
        assert_eq!(dem_steps_to_write(0.05, 0.0, 0.05, dt), Ok(20_000));
        assert_eq!(dem_steps_to_write(0.06, 0.01, 0.05, dt), Ok(20_000));
        let msg = dem_steps_to_write(0.0, 0.0, 0.05 + 1e-6, dt).unwrap_err();
        assert!(msg.contains("writeInterval") && msg.contains("whole number of DEM"), "{msg}");
    }
}
