//! `sedi-post layers`: every layer's horizontal means at every snapshot with fluid fields.

use super::fluid::{fluid_snapshots, prior_note, reference, Timeline};
use super::Result;
use crate::LayersArgs;
use sedipost::series::Series;
use sedipost::table;

/// Writes layers.dat and prints its header.
pub fn run(args: LayersArgs) -> Result<()> {
    let LayersArgs { files, bed, prior, out } = args;
    let s = Series::open(&files.files)?;
    let fl = fluid_snapshots(&s)?;
    let r = reference(&s, &fl, &bed)?;
    let line = Timeline::new(&s, &fl, r.y0, &prior)?;
    let mut cols: [Vec<f64>; 9] = Default::default();
    for (j, &t) in line.times.iter().enumerate() {
        let l = line.layers(&s, &fl, j)?;
        for k in 0..l.y.len() {
            let row = [t, l.y[k], l.y[k] - r.y0, l.dy[k], l.eps_s[k], 1.0 - l.eps_s[k], l.u_f[k], l.u_s[k], l.flux[k]];
            for (c, v) in cols.iter_mut().zip(row) {
                c.push(v);
            }
        }
    }
    let comments = vec![
        format!(
            "sedi-post layers {}: {} snapshots of {} layers{}, volume-weighted horizontal means; eps_f = 1 - eps_s",
            s.label(),
            fl.with.len(),
            fl.layers.len(),
            prior_note(&line, &prior)
        ),
        r.comment.clone(),
    ];
    let refs: Vec<&[f64]> = cols.iter().map(|c| c.as_slice()).collect();
    table::write(
        &out.join("layers.dat"),
        &comments,
        &["t", "y", "y_rel", "dy", "eps_s", "eps_f", "U_fx", "U_sx", "phi"],
        &refs,
    )?;
    out!("{}", comments.join("\n"));
    Ok(())
}
