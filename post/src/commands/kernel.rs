//! `sedi-post kernel`: Gaussian-kernel profiles of one snapshot's grains.

use super::sample::sample;
use super::{bed_area, largest_diameter, pick, Result};
use crate::KernelArgs;
use mpi::topology::SimpleCommunicator;
use sedipost::error::PostError;
use sedipost::series::Series;
use sedipost::{kernel, table};

/// Writes kernel_<i>.dat of the picked snapshot and prints its header.
pub fn run(args: KernelArgs, world: &SimpleCommunicator) -> Result<()> {
    let KernelArgs { files, pick: which, grains: g, bandwidth, cells, height, bottom, y0, out } = args;
    let s = Series::open(&files.files)?;
    let i = pick(&s, &which)?;
    let sm = sample(&s, i, &g, world, &out)?;
    let p = &sm.p;
    let dmax = largest_diameter(p);
    let (b, h) = (bandwidth.unwrap_or(4.0 * dmax), height.unwrap_or(dmax));
    if !(b > 0.0 && h > 0.0 && cells > 0) {
        return Err(PostError::Input {
            option: "--bandwidth, --height, --cells".into(),
            what: None,
            message: format!("--bandwidth {b}, --height {h} and --cells {cells} must be positive"),
        });
    }
    let grid = kernel::Grid { bottom: bottom.unwrap_or(s.info().sim_box.lo[1]), h, cells, area: bed_area(&s) };
    let y: Vec<f64> = p.x.iter().map(|x| x[1]).collect();
    let vol: Vec<f64> = (0..p.len()).map(|i| p.volume(i)).collect();
    let ux: Vec<f64> = p.v.iter().map(|v| v[0]).collect();
    let cn: Vec<f64> = sm.loads.cn.iter().map(|&c| f64::from(c)).collect();
    let prof =
        kernel::profiles(&grid, b, &y, &vol, &[&sm.voronoi, &cn, &sm.loads.resultant, &sm.loads.normal_sum, &ux]);
    let y0 = y0.unwrap_or(sm.surface);
    let yc: Vec<f64> = (0..cells).map(|k| grid.centre(k)).collect();
    let y_rel: Vec<f64> = yc.iter().map(|y| y - y0).collect();
    let top = grid.bottom + cells as f64 * h;
    let counted: f64 = prof.number_density.iter().map(|n| n * h * grid.area).sum();
    let comments = vec![
        format!(
            "sedi-post kernel {}: b = {b:e} m, {cells} cells of {h:e} m from y = {:e} m, area {:e} m^2",
            s.name(i),
            grid.bottom,
            grid.area
        ),
        format!(
            "grains {} , integral of n over the grid {counted:.9e} (grains within 3b of the top {})",
            p.len(),
            y.iter().filter(|&&yi| yi > top - 3.0 * b).count()
        ),
        format!("y0 {y0:e} m (y_rel = y - y0), d {dmax:e} m"),
    ];
    table::write(
        &out.join(format!("kernel_{i}.dat")),
        &comments,
        &["y", "y_rel", "n", "solid_fraction", "voronoi", "cn", "resultant", "normal_sum", "u_x"],
        &[
            &yc,
            &y_rel,
            &prof.number_density,
            &prof.solid_fraction,
            &prof.means[0],
            &prof.means[1],
            &prof.means[2],
            &prof.means[3],
            &prof.means[4],
        ],
    )?;
    out!("{}", comments.join("\n"));
    Ok(())
}
