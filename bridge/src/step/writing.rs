//! What a coupled run writes: the particle table at its interval, and at the write times LAMMPS's restart with
//! the averaging's state beside it, and the snapshot (grains, contacts, fluid fields, the mesh with the first).
//! Everything goes to rank 0 one rank at a time, cells in rank order, so that no rank holds more than one rank's
//! share beyond its own.

use super::routing::Particles;
use super::{Bridge, LAMMPS_RESTART_DIR};
use crate::closures::{GrainForces, HeldForce};
use crate::error::{BridgeError, Result};
use crate::io::restart::{restart_state_file, RestartState};
use crate::io::snapshot::{CellGeometry, FluidCell, FluidMesh, FluidSnapshot};
use crate::io::trajectory::TrajectoryRow;
use crate::mesh::CellShapes;
use crate::parallel::{gather_to_root, traffic, Part};
use std::rc::Rc;

impl Bridge {
    /// Write the particle table at its interval (its gather counts to the writing).
    pub(super) fn write_trajectory(
        &mut self,
        time: f64,
        p: &Particles,
        forces: &GrainForces,
        eps_f: &[f64],
    ) -> Result<()> {
        let comm = Rc::clone(&self.comm);
        let _writing = traffic::enter(comm.as_ref(), Part::Writing);
        let interval = self.config.trajectory_write_interval;
        let run = self.running_mut()?;
        // A prescribed bed has no particles to write.
        if interval == 0 || !run.step.is_multiple_of(interval) || run.lammps.is_none() {
            return Ok(());
        }
        let rows: Vec<TrajectoryRow> = (0..p.len())
            .map(|i| TrajectoryRow {
                time,
                tag: f64::from(p.tag[i]),
                d: p.d[i],
                rho: p.rho[i],
                x: p.x[i],
                v: p.v[i],
                fluid_velocity: forces.fluid_velocity[i],
                eps_f: eps_f[i],
                force: forces.held[i].force,
                exchanged: forces.exchanged[i],
                fluid_acceleration: forces.held[i].fluid_acceleration,
            })
            .collect();
        let Some(parts) = gather_to_root(self.comm.as_ref(), &rows) else { return Ok(()) };
        let out = self.running_mut()?.trajectory.as_mut().expect("rank 0 writes the particle table");
        for part in &parts {
            out.write_rows(part)?;
        }
        out.flush()
    }

    /// At a write time `time` (s; `time_name` as the solver names its folder), collective: the snapshot
    /// (`snapshots`, flushed), then LAMMPS's restart (`lammpsRestart`) and the bridge's state beside it. In that
    /// order a run stopped in between keeps the snapshot, and its restart from the write time before writes it
    /// again; the other way round, the restart of this time would continue without ever writing its snapshot.
    /// The bridge's messages count to the writing.
    ///
    /// The environment variable `SEDIBRIDGE_ABORT_BEFORE_RESTART`, set to a time's folder name, aborts every rank
    /// between the two writes of that time: a fault hook for the tests.
    pub fn write(&mut self, time: f64, time_name: &str, u: &[[f64; 3]], p: &[f64], purge_write: usize) -> Result<()> {
        let comm = Rc::clone(&self.comm);
        let _writing = traffic::enter(comm.as_ref(), Part::Writing);
        if self.config.snapshots {
            self.write_snapshot(time, u, p)?;
        }
        if std::env::var_os("SEDIBRIDGE_ABORT_BEFORE_RESTART").is_some_and(|t| t == time_name) {
            eprintln!("sedibridge: SEDIBRIDGE_ABORT_BEFORE_RESTART={time_name}: aborting after the snapshot");
            std::process::abort();
        }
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
                let state = RestartState {
                    region_layers: self.smoother.as_ref().and_then(|s| s.layers_needed()),
                    cfd_steps: self.cfd_steps_done()?,
                };
                state.write(&restart_state_file(&dir.join(time_name)))?;
                // purgeWrite N: the restarts of this run's N latest write times stay, as OpenFOAM's time folders
                self.restarts_written.push_back(time_name.to_string());
                while purge_write > 0 && self.restarts_written.len() > purge_write {
                    let old = dir.join(self.restarts_written.pop_front().expect("longer than purge_write"));
                    for file in [restart_state_file(&old), old] {
                        std::fs::remove_file(&file).map_err(BridgeError::io(format!("remove {}", file.display())))?;
                    }
                }
            }
        }
        Ok(())
    }

    /// The CFD steps from the run's first start: those before this start (the restart's state) and this start's.
    fn cfd_steps_done(&self) -> Result<u64> {
        Ok(self.resumed.cfd_steps + self.running()?.step)
    }

    /// Write a snapshot at a write time (collective): LAMMPS's grains with the fluid force of the last coupling
    /// step and their contact counts, the contacts at `contactWriteInterval`, and the fluid fields: the fluid
    /// velocity `u` (m/s) and kinematic pressure `p` (m^2/s^2) given per cell, eps_s and U_s of the last
    /// coupling step. The mesh is written with the first.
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
            let mut held = [HeldForce::default()];
            table.lookup(&[tag], &mut held, None).map_or([0.0; 3], |_| held[0].force)
        };
        let grains = probe.gather(lammps, self.comm.as_ref(), fluid_force, with_contacts)?;
        let (step, first) = (self.cfd_steps_done()?, run.snapshots_written == 0);
        let whole_mesh = if first { self.gather_snapshot_mesh()? } else { None };
        let cells: Vec<FluidCell> =
            (0..n).map(|c| FluidCell { eps_s: self.eps_s[c], u: u[c], u_s: self.u_s[c], p: p[c] }).collect();
        let gathered = gather_to_root(self.comm.as_ref(), &cells);
        let run = self.running_mut()?;
        run.snapshots_written += 1;
        let Some(parts) = gathered else { return Ok(()) };
        let fluid = FluidSnapshot::of(parts.into_iter().flatten());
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
        let cells: Vec<CellGeometry> = (0..mesh.n_cells())
            .map(|c| CellGeometry {
                centre: mesh.centres()[c],
                volume: mesh.volumes()[c],
                height: height.get(c).copied().unwrap_or(0.0),
            })
            .collect();
        let mut not_hex = [u64::from(hex.len() != mesh.n_cells())];
        self.comm.sum_counts(&mut not_hex);
        let (points, hex) = if not_hex[0] == 0 { (points, hex) } else { (Vec::new(), Vec::new()) };
        let cells = gather_to_root(self.comm.as_ref(), &cells);
        let points = gather_to_root(self.comm.as_ref(), &points);
        let hex = gather_to_root(self.comm.as_ref(), &hex);
        let (Some(cells), Some(points), Some(hex)) = (cells, points, hex) else { return Ok(None) };
        let mut whole = FluidMesh::default();
        for c in cells.iter().flatten() {
            whole.centre.push(c.centre);
            whole.volume.push(c.volume);
            whole.height.push(c.height);
        }
        for (pts, cells) in points.iter().zip(&hex) {
            let offset = whole.points.len() as u32;
            whole.points.extend_from_slice(pts);
            whole.hexahedra.extend(cells.iter().map(|c| c.map(|v| v + offset)));
        }
        Ok(Some(whole))
    }
}
