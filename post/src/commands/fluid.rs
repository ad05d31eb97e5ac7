//! The fluid side of a series and the bed at its start, shared by `layers`, `profiles` and `transport`.

use super::{largest_diameter, Result};
use crate::Bed;
use sedipost::error::PostError;
use sedipost::eulerian;
use sedipost::series::Series;

/// The fluid side of a series: its mesh's layers and the snapshots with fluid fields; an error if there are none.
pub struct Fluid {
    pub layers: Vec<Vec<usize>>,
    pub centre_y: Vec<f64>,
    pub with: Vec<usize>,
}

/// The fluid side of `s` (see [`Fluid`]).
pub fn fluid_snapshots(s: &Series) -> Result<Fluid> {
    let mesh = s.mesh().ok_or_else(|| PostError::data(s.label(), "no fluid mesh (/mesh): not a coupled run"))?;
    let mut with = Vec::new();
    for i in 0..s.len() {
        if s.fluid(i)?.is_some() {
            with.push(i);
        }
    }
    if with.is_empty() {
        return Err(PostError::data(s.label(), "no snapshot holds fluid fields"));
    }
    let centre_y: Vec<f64> = mesh.centre.iter().map(|c| c[1]).collect();
    Ok(Fluid { layers: eulerian::layers_of(&centre_y), centre_y, with })
}

/// The horizontal averages over `fl`'s layers of snapshot `i`'s fluid fields.
pub fn layers_at(s: &Series, fl: &Fluid, i: usize) -> Result<eulerian::Layers> {
    let mesh = s.mesh().expect("a fluid series");
    let f = s.fluid(i)?.ok_or_else(|| PostError::data(s.name(i), "no fluid fields"))?;
    let ux: Vec<f64> = f.u.iter().map(|u| u[0]).collect();
    let usx: Vec<f64> = f.u_s.iter().map(|u| u[0]).collect();
    Ok(eulerian::average(&fl.layers, &fl.centre_y, &mesh.volume, &mesh.height, &f.eps_s, &ux, &usx))
}

/// The bed at the start: the initial bed top y0 (m, of `--bed`'s grains deposited on the layers, or of the first
/// snapshot with fluid fields: the coupling's own averaging of the bed before it moves) and the grain diameter d
/// (m, the largest) for y/d.
pub struct Reference {
    pub y0: f64,
    pub d: f64,
    pub comment: String,
}

/// The bed at the start of `s` (see [`Reference`]).
pub fn reference(s: &Series, fl: &Fluid, bed: &Bed) -> Result<Reference> {
    let first = fl.with[0];
    let l = layers_at(s, fl, first)?;
    let d = largest_diameter(&s.particles(first)?);
    let (eps, source) = match &bed.bed {
        Some(path) => {
            let b = Series::open(std::slice::from_ref(path))?;
            let p =
                b.particles(b.len().checked_sub(1).ok_or_else(|| PostError::data(path.display(), "no snapshots"))?)?;
            let lo: Vec<f64> = l.y.iter().zip(&l.dy).map(|(y, d)| y - 0.5 * d).collect();
            let hi: Vec<f64> = l.y.iter().zip(&l.dy).map(|(y, d)| y + 0.5 * d).collect();
            let y: Vec<f64> = p.x.iter().map(|x| x[1]).collect();
            (
                eulerian::deposit(&lo, &hi, &l.volume, &y, &p.d),
                format!("the grains of {} deposited on the layers", path.display()),
            )
        }
        None => (l.eps_s.clone(), format!("the eps_s of {}", s.name(first))),
    };
    let (y0, interior) = eulerian::bed_top(&l.y, &l.dy, &eps).map_err(|e| e.at(&source))?;
    let comment = format!(
        "y0 {y0:e} m: the initial bed top, where {source} falls to half its interior value {interior:.4}; d {d:e} m"
    );
    Ok(Reference { y0, d, comment })
}
