//! Voronoi solid fractions through LAMMPS's `compute voronoi/atom` (voro++, as the paper's Appendix A.1).
//!
//! The grains of a snapshot are recreated in a LAMMPS of their own with the run's box: periodic where the run
//! was (x and z in the sheet-flow cases) and bounded by the box's faces elsewhere (the bottom and the top). The
//! tessellation is radical (Laguerre: weighted by the radii, the plain one for equal grains). Each grain's
//! fraction is its volume over its cell's. Across periodic sides LAMMPS sees images within the communication
//! cutoff: a cell wider than it (a grain far from any other) comes out truncated. Above the grains, a bounded
//! (non-periodic) top is put at the highest grain's top plus the cutoff, if the run's box reaches higher: the
//! cells of the bed's surface grains then end there instead of at the top of the fluid domain (voro++ would
//! otherwise search the empty domain above the bed, the most of its time), and whatever the top, those cells are
//! a matter of convention.

use crate::error::{PostError, Result};
use mpi::topology::SimpleCommunicator;
use sedibridge::host::Lammps;
use sedibridge::io::snapshot::{ParticleSnapshot, RunInfo};
use std::path::Path;

/// The Voronoi solid fraction of each grain of `p` (in its order), with `cutoff` (m) the ghost-atom reach.
/// LAMMPS's output goes to `log` only (an error there ends the process, after the checks made here). A snapshot
/// without grains, or with one outside the box, is an error of data that does not name the snapshot (a caller may,
/// with [`PostError::at`]); LAMMPS's own failures are [`PostError::Lammps`].
pub fn solid_fractions(
    comm: SimpleCommunicator,
    info: &RunInfo,
    p: &ParticleSnapshot,
    cutoff: f64,
    log: &Path,
) -> Result<Vec<f64>> {
    if p.is_empty() {
        return Err(PostError::Data { what: None, message: "the snapshot has no particles".into() });
    }
    let args = ["-log".into(), log.to_string_lossy().into_owned(), "-screen".into(), "none".into(), "-nocite".into()];
    let lmp = Lammps::open(comm, &args).map_err(PostError::Lammps)?;
    let (lo, mut hi) = (info.sim_box.lo, info.sim_box.hi);
    // LAMMPS remaps its atoms into a periodic box only when it rebuilds its neighbour lists: a snapshot's grain may
    // sit just outside a periodic side, and is its image inside
    let x: Vec<[f64; 3]> = p.x.iter().map(|&x| info.sim_box.wrap(x)).collect();
    if let Some(i) = (0..p.len()).find(|&i| (0..3).any(|d| !(x[i][d] >= lo[d] && x[i][d] <= hi[d]))) {
        return Err(PostError::Data {
            what: None,
            message: format!("grain {} at {:?} is outside the run's box {lo:?} .. {hi:?}", p.tag[i], p.x[i]),
        });
    }
    for d in (0..3).filter(|&d| !info.sim_box.periodic[d]) {
        let highest = (0..p.len()).map(|i| p.x[i][d] + 0.5 * p.d[i]).fold(f64::NEG_INFINITY, f64::max);
        hi[d] = hi[d].min(highest + cutoff);
    }
    let boundary: Vec<&str> = info.sim_box.periodic.iter().map(|&b| if b { "p" } else { "f" }).collect();
    let types = p.kind.iter().copied().max().unwrap_or(1).max(1);
    let run = |c: &str| lmp.command(c).map_err(PostError::Lammps);
    for c in [
        "units si".to_string(),
        "atom_style sphere".into(),
        "atom_modify map array".into(),
        format!("boundary {}", boundary.join(" ")),
        format!("region sedi_box block {} {} {} {} {} {}", lo[0], hi[0], lo[1], hi[1], lo[2], hi[2]),
        format!("create_box {types} sedi_box"),
    ] {
        run(&c)?;
    }
    let radius: Vec<f64> = p.d.iter().map(|d| 0.5 * d).collect();
    // This LAMMPS only tessellates: its masses are the grains' volumes (density 1), from which an atom-style
    // variable gives the radii (a variable cannot read a compute of radii between runs).
    let mass: Vec<f64> = (0..p.len()).map(|i| p.volume(i)).collect();
    lmp.create_spheres(&p.tag, &p.kind, &x, &radius, &mass).map_err(PostError::Lammps)?;
    for c in [
        format!("comm_modify cutoff {cutoff}"),
        "variable sedi_r atom (3*mass/(4*PI))^(1/3)".into(),
        "compute sedi_voronoi all voronoi/atom radius v_sedi_r".into(),
        "run 0 post no".into(),
    ] {
        run(&c)?;
    }
    let volume = lmp.compute_peratom_column("sedi_voronoi", 0).map_err(PostError::Lammps)?;
    let atoms = lmp.local_atoms().map_err(PostError::Lammps)?;
    let index = p.index_by_tag();
    let mut fraction = vec![f64::NAN; p.len()];
    for (k, t) in atoms.tag.iter().enumerate() {
        let i = index[t];
        fraction[i] = p.volume(i) / volume[k];
    }
    Ok(fraction)
}
