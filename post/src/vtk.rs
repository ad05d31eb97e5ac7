//! The contact-force network as VTK XML polydata (`.vtp`): one line per counted contact ([`micro::counted`]: not
//! between two fixed grains), from the second grain's centre along the branch vector to the first's (so a contact
//! across a periodic side is drawn at the grain that holds it, not across the box), with the normal force
//! magnitude (N) and the compressive normal force over the pair's weight, F_n / m g ([`micro::normal_component`],
//! [`micro::pair_weight`]; negative for a tensile contact), as cell data. In ParaView: the Tube filter, scaled by
//! the force.

use crate::error::{PostError, Result};
use crate::micro;
use sedibridge::geom::Vector3;
use sedibridge::io::snapshot::{Contacts, ParticleSnapshot};
use std::fmt::Write as _;
use std::path::Path;

/// Write the network of the `counted` contacts of `c` between the grains of `p` to `path`, |g| = `g` (m/s^2).
pub fn write_network(path: &Path, p: &ParticleSnapshot, c: &Contacts, counted: &micro::Counted, g: f64) -> Result<()> {
    let mut points = String::new();
    let (mut force, mut ratio) = (String::new(), String::new());
    for (&k, &pair) in counted.contact.iter().zip(&counted.pairs) {
        let from = Vector3::from(p.x[pair[1]]);
        let to = from + Vector3::from(c.branch[k]);
        let _ = writeln!(points, "{:e} {:e} {:e} {:e} {:e} {:e}", from[0], from[1], from[2], to[0], to[1], to[2]);
        let _ = write!(force, "{:e} ", Vector3::from(c.normal_force[k]).norm());
        let _ = write!(ratio, "{:e} ", micro::normal_component(c, k) / micro::pair_weight(p, pair, g));
    }
    let m = counted.contact.len();
    let connectivity: String = (0..2 * m).map(|i| format!("{i} ")).collect();
    let offsets: String = (1..=m).map(|i| format!("{} ", 2 * i)).collect();
    let xml = format!(
        "<?xml version=\"1.0\"?>\n<VTKFile type=\"PolyData\" version=\"0.1\" byte_order=\"LittleEndian\">\n<PolyData>\n\
<Piece NumberOfPoints=\"{np}\" NumberOfVerts=\"0\" NumberOfLines=\"{m}\" NumberOfStrips=\"0\" NumberOfPolys=\"0\">\n\
<Points><DataArray type=\"Float64\" NumberOfComponents=\"3\" format=\"ascii\">\n{points}</DataArray></Points>\n\
<Lines><DataArray type=\"Int64\" Name=\"connectivity\" format=\"ascii\">{connectivity}</DataArray>\n\
<DataArray type=\"Int64\" Name=\"offsets\" format=\"ascii\">{offsets}</DataArray></Lines>\n\
<CellData Scalars=\"normal_force\"><DataArray type=\"Float64\" Name=\"normal_force\" format=\"ascii\">{force}</DataArray>\n\
<DataArray type=\"Float64\" Name=\"normal_force_over_weight\" format=\"ascii\">{ratio}</DataArray></CellData>\n\
</Piece>\n</PolyData>\n</VTKFile>\n",
        np = 2 * m
    );
    std::fs::write(path, xml).map_err(PostError::io(format!("write {}", path.display())))
}
