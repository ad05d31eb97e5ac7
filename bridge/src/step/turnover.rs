//! Grains that come and go during a run.
//!
//! LAMMPS may create grains (fix pour, fix deposit): `fix fluid/drag` counts them as LAMMPS creates them (its
//! `set_arrays`, whatever tags they get), the count check follows LAMMPS's total, and they are coupled from the
//! next CFD step on (the fix gives them no fluid force until then).
//!
//! Grains leave the fluid through the boundary patches that `outletPatches` names. A grain outside the fluid mesh,
//! or one that LAMMPS dropped at a fixed boundary of its box, that a rank had in a cell on such a patch at the
//! last step has left through it: the bridge removes it from LAMMPS (`delete_atoms`), counts it, writes it to
//! `postProcessing/outflow/<startTime>/outflow.dat` and says so in the log. The count check stays exact at every
//! step. Any other grain that leaves stops the run with its tag and position.

use super::routing::{lost_grains_error, GrainState, LostGrain, Particles, StepAt};
use super::Bridge;
use crate::error::{BridgeError, Result, CLOUD_PROPERTIES};
use crate::geom::SimulationBox;
use crate::io::outflow::{LeftGrain, OutflowWriter};
use crate::parallel::all_gather;
use std::collections::HashMap;
use std::path::Path;

/// A boundary patch of this rank's mesh as the solver hands it over (walls, inlets, outlets: not the cyclic,
/// processor or empty ones): its name and the local cell of each of its faces.
#[derive(Clone, Debug, PartialEq)]
pub struct BoundaryPatch {
    pub name: String,
    pub cells: Vec<u32>,
}

/// The run's account of the grains that came and went.
#[derive(Default)]
pub(super) struct GrainLedger {
    /// per local cell: whether it has a face on an outlet patch (empty without outlets)
    outlet_cell: Vec<bool>,
    /// the outlet patches' names, for the log
    outlets: Vec<String>,
    /// the grains this rank coupled in an outlet cell at the last step: tag and diameter (m)
    at_outlet: HashMap<i64, f64>,
    /// since this run's start: the grains LAMMPS created, and those that left through the outlets
    created: u64,
    left: u64,
    /// the outflow table (rank 0, with outlets)
    table: Option<OutflowWriter>,
}

impl GrainLedger {
    /// The ledger of a run whose outlets are the patches `outlets` (names) of this rank's `patches`, on a mesh of
    /// `n_cells` cells; `table`: write the outflow table (rank 0) in `case_dir` under `start_time`. A name that is
    /// not one of the patches is an error of the dictionary that lists them.
    pub fn new(
        outlets: &[String],
        patches: &[BoundaryPatch],
        n_cells: usize,
        table: Option<(&Path, &str)>,
    ) -> Result<Self> {
        let mut ledger = GrainLedger::default();
        if outlets.is_empty() {
            return Ok(ledger);
        }
        ledger.outlet_cell = vec![false; n_cells];
        for name in outlets {
            let patch = patches.iter().find(|p| &p.name == name).ok_or_else(|| {
                let known: Vec<&str> = patches.iter().map(|p| p.name.as_str()).collect();
                BridgeError::Dictionary {
                    file: CLOUD_PROPERTIES.into(),
                    entry: "outletPatches".into(),
                    message: format!(
                        "'{name}' is not a boundary patch of the mesh; its patches: {} (cyclic, processor and empty \
                         patches cannot be outlets)",
                        known.join(", ")
                    ),
                }
            })?;
            for &c in &patch.cells {
                let cell = ledger.outlet_cell.get_mut(c as usize).ok_or_else(|| {
                    BridgeError::usage(format!("patch {name}: cell {c} of its faces is not one of the {n_cells} cells"))
                })?;
                *cell = true;
            }
        }
        ledger.outlets = outlets.to_vec();
        if let Some((case_dir, start_time)) = table {
            ledger.table = Some(OutflowWriter::create(case_dir, start_time)?);
        }
        Ok(ledger)
    }

    /// The diameter (m) of the grain `tag` if this rank had it in an outlet cell at the last step.
    pub fn at_outlet(&self, tag: i64) -> Option<f64> {
        self.at_outlet.get(&tag).copied()
    }

    /// After a step's routing: remember which of this rank's particles are in outlet cells.
    pub fn routed(&mut self, particles: &Particles) {
        if self.outlet_cell.is_empty() {
            return;
        }
        self.at_outlet = (0..particles.len())
            .filter(|&i| self.outlet_cell[particles.cell[i] as usize])
            .map(|i| (i64::from(particles.tag[i]), particles.d[i]))
            .collect();
    }
}

impl Bridge {
    /// The grains that came and went since the last coupling step (collective), given this step's routing: those
    /// LAMMPS created (as fix fluid/drag counted them), the `leaving` ones outside the mesh at an outlet (removed
    /// from LAMMPS here), and, when LAMMPS owns fewer than `expected` (the last step's grains and the created),
    /// those it dropped, which must have been at an outlet too (or the error names them). Logs and writes what
    /// left; returns the grains LAMMPS holds now.
    pub(super) fn account_turnover(
        &mut self,
        at: StepAt,
        owned: &[GrainState],
        grains: u64,
        leaving: &[GrainState],
        sim_box: Option<&SimulationBox>,
    ) -> Result<u64> {
        let run = self.running()?;
        let created = match (run.lammps.as_ref(), run.fix_library.as_ref()) {
            (Some(lammps), Some(fix)) => fix.take_created(lammps),
            _ => 0,
        };
        // the first step of a run: its grains, those the script created among them, are all there is
        let created = if self.grains_coupled.is_some() { created } else { 0 };
        let mut left: Vec<LeftGrain> = Vec::new();
        let expected = self.grains_coupled.map(|before| before + created);
        if let (Some(expected), Some(sim_box)) = (expected.filter(|&e| grains < e), sim_box) {
            let lost = self.lost_since(owned);
            if (lost.len() as u64) < expected - grains {
                return Err(BridgeError::Numerical(format!(
                    "CFD step {} (t = {} s): LAMMPS has {grains} grains, {expected} were expected (the last step's \
                     and {created} it created), and {} of the last step's are gone: it dropped {} grains it had \
                     just created, before the bridge could couple them (created outside the fluid mesh, or \
                     overlapping others?)",
                    at.step,
                    at.time,
                    lost.len(),
                    expected - grains - lost.len() as u64
                )));
            }
            // the rank that had a grain at an outlet gives its diameter, the others 0
            let mut diameters: Vec<f64> = lost.iter().map(|g| self.ledger.at_outlet(g.tag).unwrap_or(0.0)).collect();
            self.comm.sum_many(&mut diameters);
            let stray: Vec<LostGrain> =
                lost.iter().zip(&diameters).filter(|(_, &d)| d == 0.0).map(|(g, _)| *g).collect();
            if !stray.is_empty() {
                let dt_cfd = self.run.as_ref().map_or(0.0, |r| r.substeps as f64 * r.dem_time_step);
                return Err(lost_grains_error(at, expected, expected - stray.len() as u64, &stray, sim_box, dt_cfd));
            }
            left.extend(lost.iter().zip(&diameters).map(|(g, &d)| LeftGrain {
                time: at.time,
                tag: g.tag,
                d,
                x: g.x,
                v: g.v,
            }));
        }
        if !leaving.is_empty() {
            self.remove_from_lammps(leaving)?;
            left.extend(leaving.iter().map(|g| LeftGrain {
                time: at.time,
                tag: g.tag,
                d: 2.0 * g.radius,
                x: g.x,
                v: g.v,
            }));
        }
        let ledger = &mut self.ledger;
        ledger.created += created;
        ledger.left += left.len() as u64;
        let now = grains - leaving.len() as u64;
        if (created > 0 || !left.is_empty()) && self.comm.rank() == 0 {
            let mut news = Vec::new();
            if created > 0 {
                news.push(format!("LAMMPS created {created} grains ({} since the start)", ledger.created));
            }
            if !left.is_empty() {
                left.sort_by_key(|g| g.tag);
                let tags: Vec<String> = left.iter().take(10).map(|g| g.tag.to_string()).collect();
                let more = if left.len() > 10 { ", ..." } else { "" };
                news.push(format!(
                    "{} left through outletPatches ({}): {}{more} ({} since the start)",
                    left.len(),
                    ledger.outlets.join(" "),
                    tags.join(", "),
                    ledger.left
                ));
            }
            println!("sedibridge: CFD step {} (t = {} s): {}; {now} grains", at.step, at.time, news.join("; "));
            if let Some(table) = ledger.table.as_mut() {
                table.write(&left)?;
            }
        }
        Ok(now)
    }

    /// The grains whose records this rank published at the last step and that no rank's LAMMPS owns now
    /// (collective; every rank gets them all, sorted by tag).
    fn lost_since(&self, owned: &[GrainState]) -> Vec<LostGrain> {
        let comm = self.comm.as_ref();
        let tags: Vec<i64> = owned.iter().map(|g| g.tag).collect();
        let present: std::collections::HashSet<i64> = all_gather(comm, &tags).into_iter().flatten().collect();
        let records = self.run.as_ref().map(|r| r.table().records()).unwrap_or_default();
        let gone: Vec<LostGrain> = records
            .iter()
            .filter(|(tag, _)| !present.contains(&i64::from(*tag)))
            .map(|(tag, h)| LostGrain { tag: i64::from(*tag), x: h.position, v: h.velocity })
            .collect();
        let mut lost: Vec<LostGrain> = all_gather(comm, &gone).concat();
        lost.sort_by_key(|g| g.tag);
        lost
    }

    /// Remove `grains` from LAMMPS (collective: every rank has the same list), keeping the other atoms' tags; its
    /// next run sets up again.
    fn remove_from_lammps(&mut self, grains: &[GrainState]) -> Result<()> {
        let run = self.running_mut()?;
        let Some(lammps) = run.lammps.as_ref() else { return Ok(()) };
        for chunk in grains.chunks(500) {
            let tags: Vec<String> = chunk.iter().map(|g| g.tag.to_string()).collect();
            lammps.command(&format!("group sedi_outflow id {}", tags.join(" ")))?;
        }
        lammps.command("delete_atoms group sedi_outflow compress no")?;
        lammps.command("group sedi_outflow delete")?;
        run.needs_setup = true;
        Ok(())
    }
}
