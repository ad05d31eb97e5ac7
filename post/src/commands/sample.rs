//! The micromechanics of one snapshot, shared by `micro`, `kernel` and `pdf`.

use super::{bed_area, largest_diameter, Result};
use crate::Grains;
use mpi::topology::{Communicator, SimpleCommunicator};
use sedibridge::geom::Vector3;
use sedibridge::io::snapshot::{Contacts, ParticleSnapshot};
use sedipost::error::PostError;
use sedipost::series::Series;
use sedipost::{eulerian, micro, voronoi};
use std::path::Path;

/// The surface of a snapshot's grains (m): [`eulerian::bed_top`] of their solid fraction deposited on horizontal
/// slabs one largest diameter thick from the box's bottom, over the box's area.
fn grain_surface(p: &ParticleSnapshot, bottom: f64, area: f64) -> Result<f64> {
    let h = largest_diameter(p);
    let top = p.x.iter().zip(&p.d).map(|(x, d)| x[1] + 0.5 * d).fold(bottom, f64::max);
    let n = ((top - bottom) / h).ceil().max(1.0) as usize;
    let lo: Vec<f64> = (0..n).map(|k| bottom + k as f64 * h).collect();
    let hi: Vec<f64> = lo.iter().map(|l| l + h).collect();
    let y: Vec<f64> = p.x.iter().map(|x| x[1]).collect();
    let eps = eulerian::deposit(&lo, &hi, &vec![h * area; n], &y, &p.d);
    let centre: Vec<f64> = lo.iter().map(|l| l + 0.5 * h).collect();
    Ok(eulerian::bed_top(&centre, &vec![h; n], &eps)?.0)
}

/// The micromechanics of one snapshot (see `sedi-post micro`): the grains, their counted contacts and forces,
/// Voronoi fractions, which are mobile and which of those form the interior.
pub struct Sample {
    pub p: ParticleSnapshot,
    pub contacts: Contacts,
    pub mobile: Vec<bool>,
    pub counted: micro::Counted,
    pub loads: micro::GrainLoads,
    pub forces: micro::ContactForces,
    pub voronoi: Vec<f64>,
    pub interior: Vec<bool>,
    pub surface: f64,
}

/// The micromechanics of snapshot `i` of `s` with the grains `g`; the tessellation's LAMMPS log goes into `out`.
pub fn sample(s: &Series, i: usize, g: &Grains, world: &SimpleCommunicator, out: &Path) -> Result<Sample> {
    let p = s.particles(i)?;
    let contacts = s
        .contacts(i)?
        .ok_or_else(|| PostError::data(s.name(i), "has no contacts (written at contactWriteInterval)"))?;
    let info = s.info();
    let gravity = Vector3::from(info.gravity).norm();
    let mobile = micro::mobile(&p, &g.fixed_types);
    if !mobile.iter().any(|&m| m) {
        return Err(PostError::Input {
            option: "--fixed-types".into(),
            what: Some(s.name(i)),
            message: format!("no mobile grains (every grain's type is in --fixed-types {:?})", g.fixed_types),
        });
    }
    let counted = micro::counted(&p, &contacts, &mobile).map_err(|e| e.at(s.name(i)))?;
    let loads = micro::grain_loads(&p, &contacts, &counted, gravity);
    let forces = micro::contact_forces(&p, &contacts, &counted, gravity);
    let dmax = largest_diameter(&p);
    std::fs::create_dir_all(out).map_err(PostError::io(format!("create {}", out.display())))?;
    let voronoi = voronoi::solid_fractions(
        world.duplicate(),
        info,
        &p,
        g.voronoi_cutoff * dmax,
        &out.join("voronoi.log.lammps"),
    )?;
    let surface = grain_surface(&p, info.sim_box.lo[1], bed_area(s)).map_err(|e| e.at(s.name(i)))?;
    let lowest = (0..p.len()).filter(|&k| mobile[k]).map(|k| p.x[k][1]).fold(f64::INFINITY, f64::min);
    let interior = (0..p.len())
        .map(|k| mobile[k] && p.x[k][1] >= lowest + g.interior * dmax && p.x[k][1] <= surface - g.interior * dmax)
        .collect();
    Ok(Sample { p, contacts, mobile, counted, loads, forces, voronoi, interior, surface })
}
