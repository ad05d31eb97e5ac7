//! Taking a snapshot of LAMMPS's grains: their state, contact counts and contacts, gathered to rank 0.
//!
//! The contacts come from LAMMPS's own computes, defined here before the first run (which initialises them):
//! `pair/local fx fy fz p1 p2 p3` with `property/local patom1 patom2`, both with `cutoff radius`, so that the two
//! list the same overlapping pairs in the same order. Each grain's contact count is its number of such pairs:
//! grains that overlap, whose contact carries a force (`contact/atom` would also count pairs exactly touching,
//! such as the neighbours in a generated hexagonal layer). For the `gran/*` and
//! `granular` pair styles `fx fy fz` is the normal force on the first atom (its spring and dashpot) and `p1 p2 p3`
//! the tangential force on it. Other pair styles have no contacts to report.

use super::Lammps;
use crate::error::{BridgeError, Result};
use crate::geom::{sphere_volume, SimulationBox};
use crate::io::snapshot::{Contacts, ParticleSnapshot};
use crate::parallel::{gather_to_root, Comm};

const PAIRS: &str = "sedi_snapshot_pairs";
const PAIR_IDS: &str = "sedi_snapshot_pair_ids";
/// One grain as each rank sends it to rank 0.
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, bytemuck::Pod, bytemuck::Zeroable)]
struct GrainRow {
    tag: i64,
    kind: i64,
    /// diameter (m), density (kg/m^3), position (m), velocity (m/s), the fluid's force on it (N)
    d: f64,
    density: f64,
    x: [f64; 3],
    v: [f64; 3],
    fluid_force: [f64; 3],
}

/// One contact as each rank sends it to rank 0: the two grains' tags (as `property/local` gives them) and the
/// normal and tangential force on the first (N).
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, bytemuck::Pod, bytemuck::Zeroable)]
struct ContactRow {
    ids: [f64; 2],
    normal: [f64; 3],
    tangential: [f64; 3],
}

/// Whether the pair style computes granular contacts whose forces `pair/local` can report.
pub fn is_granular(pair_style: &str) -> bool {
    pair_style.starts_with("gran/") || pair_style == "granular"
}

/// The computes of a LAMMPS instance that snapshots read.
pub struct SnapshotProbe {
    granular: bool,
}

impl SnapshotProbe {
    /// Define the computes, if the pair style is granular (`pair_style`: the script's, if any). Call before the
    /// first `run`.
    pub fn define(lammps: &Lammps, pair_style: Option<&str>) -> Result<Self> {
        let granular = pair_style.is_some_and(is_granular);
        if granular {
            lammps.command(&format!("compute {PAIRS} all pair/local fx fy fz p1 p2 p3 cutoff radius"))?;
            lammps.command(&format!("compute {PAIR_IDS} all property/local patom1 patom2 cutoff radius"))?;
        }
        Ok(SnapshotProbe { granular })
    }

    /// Whether the snapshots carry contacts (a granular pair style).
    pub fn has_contacts(&self) -> bool {
        self.granular
    }

    /// Take a snapshot (collective over `comm`, LAMMPS's communicator): this rank's atoms, with the fluid force
    /// of each from `fluid_force(tag)`, and their contacts; rank 0 returns the whole, sorted by tag, with each
    /// grain's contact count, and the contacts with their branch vectors (the minimum image in LAMMPS's box) if
    /// `with_contacts`; the other ranks return None.
    pub fn gather(
        &self,
        lammps: &Lammps,
        comm: &dyn Comm,
        fluid_force: impl Fn(i32) -> [f64; 3],
        with_contacts: bool,
    ) -> Result<Option<(ParticleSnapshot, Option<Contacts>)>> {
        let atoms = lammps.local_atoms()?;
        let kind = lammps.atom_types()?;
        let rows: Vec<GrainRow> = (0..atoms.tag.len())
            .map(|i| {
                let d = 2.0 * atoms.radius[i];
                GrainRow {
                    tag: atoms.tag[i].into(),
                    kind: kind[i].into(),
                    d,
                    density: atoms.mass[i] / sphere_volume(d),
                    x: atoms.x[i],
                    v: atoms.v[i],
                    fluid_force: fluid_force(atoms.tag[i]),
                }
            })
            .collect();
        let mut contact_rows = Vec::new();
        if self.granular {
            let (forces, fc) = lammps.compute_local_array(PAIRS)?;
            let (ids, ic) = lammps.compute_local_array(PAIR_IDS)?;
            if fc != 6 || ic != 2 || forces.len() / 6 != ids.len() / 2 {
                return Err(BridgeError::Lammps(format!(
                    "compute pair/local and property/local disagree: {} and {} pairs",
                    forces.len() / fc.max(1),
                    ids.len() / ic.max(1)
                )));
            }
            for (f, id) in forces.chunks_exact(6).zip(ids.chunks_exact(2)) {
                contact_rows.push(ContactRow {
                    ids: [id[0], id[1]],
                    normal: [f[0], f[1], f[2]],
                    tangential: [f[3], f[4], f[5]],
                });
            }
        }
        let (Some(rows), Some(contact_rows)) = (gather_to_root(comm, &rows), gather_to_root(comm, &contact_rows))
        else {
            return Ok(None);
        };
        let (rows, contact_rows) = (rows.concat(), contact_rows.concat());
        let mut p = ParticleSnapshot::default();
        for r in &rows {
            p.tag.push(r.tag as i32);
            p.kind.push(r.kind as i32);
            p.d.push(r.d);
            p.density.push(r.density);
            p.x.push(r.x);
            p.v.push(r.v);
            p.fluid_force.push(r.fluid_force);
            p.contacts.push(0);
        }
        p.sort_by_tag();
        let contacts = contacts_of(&contact_rows, &mut p, &lammps.simulation_box()?)?;
        Ok(Some((p, (with_contacts && self.granular).then_some(contacts))))
    }
}

/// The contacts from gathered rows, with branch vectors from the particles' positions; counts each grain's.
fn contacts_of(rows: &[ContactRow], p: &mut ParticleSnapshot, sim_box: &SimulationBox) -> Result<Contacts> {
    let index = p.index_by_tag();
    let mut c = Contacts::default();
    for r in rows {
        let (a, b) = (r.ids[0] as i32, r.ids[1] as i32);
        let (Some(&i), Some(&j)) = (index.get(&a), index.get(&b)) else {
            return Err(BridgeError::Lammps(format!("a contact between atoms {a} and {b}, one of which no rank owns")));
        };
        p.contacts[i] += 1;
        p.contacts[j] += 1;
        c.ids.push([a, b]);
        c.normal_force.push(r.normal);
        c.tangential_force.push(r.tangential);
        c.branch.push(sim_box.minimum_image(p.x[i], p.x[j]));
    }
    Ok(c)
}
