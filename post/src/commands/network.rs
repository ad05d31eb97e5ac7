//! `sedi-post network`: the contact-force network of one snapshot for ParaView.

use super::{pick, Result};
use crate::NetworkArgs;
use sedibridge::geom::Vector3;
use sedipost::error::PostError;
use sedipost::series::Series;
use sedipost::{micro, vtk};

/// Writes the counted contacts of the picked snapshot as a .vtp file.
pub fn run(args: NetworkArgs) -> Result<()> {
    let NetworkArgs { files, pick: which, fixed_types, out } = args;
    let s = Series::open(&files.files)?;
    let i = pick(&s, &which)?;
    let p = s.particles(i)?;
    let c = s.contacts(i)?.ok_or_else(|| PostError::data(s.name(i), "has no contacts"))?;
    let counted = micro::counted(&p, &c, &micro::mobile(&p, &fixed_types)).map_err(|e| e.at(s.name(i)))?;
    if let Some(dir) = out.parent() {
        std::fs::create_dir_all(dir).map_err(PostError::io(format!("create {}", dir.display())))?;
    }
    vtk::write_network(&out, &p, &c, &counted, Vector3::from(s.info().gravity).norm())?;
    out!(
        "wrote {} contacts of {} to {} ({} between fixed grains left out)",
        counted.contact.len(),
        s.name(i),
        out.display(),
        counted.fixed_fixed
    );
    Ok(())
}
