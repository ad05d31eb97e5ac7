//! A started run: LAMMPS opened on the bridge's communicator with the case's input script, checked against the
//! fluid, or a prescribed bed; and what the run writes.

use crate::config::CouplingConfig;
use crate::error::{BridgeError, Result, CLOUD_PROPERTIES};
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
        let rho_f = s.rho_f;
        if let Some(rho) = run.table().fix_options().carrier_density.filter(|r| (r - rho_f).abs() > 1e-9 * rho_f) {
            return Err(script_error(format!(
                "fix fluid/drag gives 'rhof {rho}' but the fluid's density is {rho_f} kg/m^3 \
                 (constant/transportProperties rhob)"
            )));
        }
        run.dem_time_step = lammps.timestep()?;
        run.substeps = substeps(s.dt_cfd, run.dem_time_step).map_err(script_error)?;
        if let Some(file) = s.restart {
            // LAMMPS keeps its step count in the restart; a script that read its data file instead starts at 0.
            // From the time and the DEM step: the CFD step may have changed on the way (adjustTimeStep).
            let expected = (s.start_time.parse::<f64>().unwrap_or(0.0) / run.dem_time_step).round() as u64;
            let step = lammps.step()?;
            if step != expected {
                return Err(script_error(format!(
                    "the run restarts at time {} (DEM step {expected}) from {}, but LAMMPS is at step \
                     {step}: read it with `variable sedi_restarting index 0` and \
                     if \"${{sedi_restarting}} == 1\" then \"read_restart ${{sedi_restart_file}}\" else \"read_data ...\"",
                    s.start_time,
                    file.display()
                )));
            }
        }
        if s.config.snapshots {
            let pair_style = run.fix_library.as_ref().and_then(|f| f.pair_style(lammps));
            run.probe = Some(SnapshotProbe::define(lammps, pair_style.as_deref())?);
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
