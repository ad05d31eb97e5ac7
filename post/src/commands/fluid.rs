//! The fluid side of a series, the bed at its start and the samples of a run's earlier chunks (`--prior`), shared
//! by `layers`, `profiles` and `transport`.

use super::{largest_diameter, Result};
use crate::{Bed, Prior};
use sedipost::error::PostError;
use sedipost::series::Series;
use sedipost::{eulerian, table};
use std::path::Path;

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

/// The fluid side's samples in time order: the rows of `--prior`'s layers.dat before the series' first snapshot
/// with fluid fields (snapshot files that are gone, as a run record keeps them), then the snapshots'.
pub struct Timeline {
    pub times: Vec<f64>,
    prior: Vec<eulerian::Layers>,
}

impl Timeline {
    /// The samples of `s` (of fluid side `fl`, bed top `y0`, m), after the earlier layers of `prior` (a folder
    /// with layers.dat, of the same bed top).
    pub fn new(s: &Series, fl: &Fluid, y0: f64, prior: &Prior) -> Result<Self> {
        let snapshot_times: Vec<f64> = fl.with.iter().map(|&i| s.times()[i]).collect();
        let (mut times, mut layers) = (Vec::new(), Vec::new());
        if let Some(dir) = &prior.prior {
            let path = dir.join("layers.dat");
            let t = table::read(&path, "--prior")?;
            let template = layers_at(s, fl, fl.with[0])?;
            let col = |name| t.column(name, "--prior", &path);
            let (tt, y) = (col("t")?, col("y")?);
            let n = template.y.len();
            let distinct: Vec<f64> = tt.chunk_by(|a, b| a == b).map(|c| c[0]).collect();
            let keep = earlier(&distinct, &snapshot_times, &path)?;
            let tol = 1e-9 * template.y.iter().fold(0.0, |m: f64, y| m.max(y.abs()));
            for (j, &tj) in distinct[..keep].iter().enumerate() {
                let rows = j * n..(j + 1) * n;
                let same = tt.len() >= rows.end
                    && tt[rows.clone()].iter().all(|&x| x == tj)
                    && y[rows.clone()].iter().zip(&template.y).all(|(a, b)| (a - b).abs() <= tol);
                if !same {
                    return Err(PostError::Input {
                        option: "--prior".into(),
                        what: Some(path.display().to_string()),
                        message: format!("its rows at t = {tj} s are not the {n} layers of this run's mesh"),
                    });
                }
                let part = |name| col(name).map(|c| c[rows.clone()].to_vec());
                times.push(tj);
                layers.push(eulerian::Layers {
                    eps_s: part("eps_s")?,
                    u_f: part("U_fx")?,
                    u_s: part("U_sx")?,
                    flux: part("phi")?,
                    ..template.clone()
                });
            }
            same_bed_top(y, col("y_rel")?, keep.min(1), y0, &path)?;
        }
        times.extend(snapshot_times);
        Ok(Timeline { times, prior: layers })
    }

    /// How many of the samples come from `--prior`.
    pub fn prior_len(&self) -> usize {
        self.prior.len()
    }

    /// The layers of sample `j` (of the series and fluid side it was made of).
    pub fn layers(&self, s: &Series, fl: &Fluid, j: usize) -> Result<eulerian::Layers> {
        match self.prior.get(j) {
            Some(l) => Ok(l.clone()),
            None => layers_at(s, fl, fl.with[j - self.prior.len()]),
        }
    }
}

/// An error unless the first `rows` rows of the table at `path` (heights `y` and `y_rel`, m) measure their
/// heights above the bed top `y0` (m) of this series: tables of another bed top (the first snapshot's averaged
/// bed, which a later chunk does not share, instead of the poured bed of `--bed`) would move every y_rel.
pub fn same_bed_top(y: &[f64], y_rel: &[f64], rows: usize, y0: f64, path: &Path) -> Result<()> {
    let scale = y.iter().fold(y0.abs(), |m, v| m.max(v.abs()));
    match (0..rows).find(|&i| (y[i] - y_rel[i] - y0).abs() > 1e-9 * scale) {
        Some(i) => Err(PostError::Input {
            option: "--prior".into(),
            what: Some(path.display().to_string()),
            message: format!(
                "its heights are above the bed top y0 = {:e} m, this series' is {y0:e} m: give the run's poured bed \
                 (--bed) to both",
                y[i] - y_rel[i]
            ),
        }),
        None => Ok(()),
    }
}

/// How many of the leading `prior` times (increasing, s; of the table at `path`) come before the first of
/// `snapshots`, the times of the series: those more than 1e-9 s before it. An error if the table's times do not
/// increase, or if its last time taken falls short of the first snapshot by more than 1.5 write intervals (the
/// median spacing of the times taken and the snapshots'): the samples between, a chunk of the run, are missing.
pub fn earlier(prior: &[f64], snapshots: &[f64], path: &Path) -> Result<usize> {
    let bad = |message: String| PostError::Input {
        option: "--prior".into(),
        what: Some(path.display().to_string()),
        message,
    };
    if let Some(w) = prior.windows(2).find(|w| w[1] <= w[0]) {
        return Err(bad(format!("its times do not increase ({} s, then {} s)", w[0], w[1])));
    }
    let first = snapshots[0];
    let keep = prior.partition_point(|&t| t < first - 1e-9);
    if keep > 0 {
        let joined: Vec<f64> = prior[..keep].iter().chain(snapshots).copied().collect();
        let spacing = eulerian::median_spacing(&joined);
        let last = prior[keep - 1];
        if first - last > 1.5 * spacing * (1.0 + 1e-6) {
            return Err(bad(format!(
                "it ends at t = {last} s and the snapshots begin at t = {first} s, {:.3} write intervals later: the \
                 samples between (a chunk of the run) are missing",
                (first - last) / spacing
            )));
        }
    }
    Ok(keep)
}

/// ", after N earlier times from DIR" for the headers of tables with prior samples; nothing without.
pub fn prior_note(line: &Timeline, prior: &Prior) -> String {
    match &prior.prior {
        Some(dir) => format!(", after {} earlier times from {}", line.prior_len(), dir.display()),
        None => String::new(),
    }
}
