//! The subcommands of `sedi-post`, one module each, and what several of them share: picking a snapshot, the
//! bed's area, the largest grain, the spin-up cut and the text files they write.

mod fluid;
mod info;
mod kernel;
mod layers;
mod micro;
mod network;
mod pdf;
mod profiles;
mod sample;
mod transport;

use crate::{Command, Pick};
use sedibridge::io::snapshot::ParticleSnapshot;
use sedipost::error::PostError;
use sedipost::eulerian;
use sedipost::series::Series;
use std::path::Path;

/// The commands' result: its error is printed after `sedi-post: `.
pub use sedipost::error::Result;

/// Runs `command` with MPI initialised (the Voronoi tessellation runs LAMMPS on a copy of the world communicator).
pub fn run(command: Command) -> Result<()> {
    let universe = mpi::initialize().ok_or(PostError::Mpi)?;
    let world = {
        use mpi::topology::Communicator;
        universe.world().duplicate()
    };
    match command {
        Command::Info(files) => info::run(files),
        Command::Micro(args) => micro::run(args, &world),
        Command::Kernel(args) => kernel::run(args, &world),
        Command::Layers(args) => layers::run(args),
        Command::Profiles(args) => profiles::run(args),
        Command::Transport(args) => transport::run(args),
        Command::Pdf(args) => pdf::run(args, &world),
        Command::Network(args) => network::run(args),
    }
}

/// The index of the snapshot that `p` picks in `s`: `--index`, or the nearest to `--time` within half a write
/// interval, or the last.
fn pick(s: &Series, p: &Pick) -> Result<usize> {
    let n = s.len();
    if n == 0 {
        return Err(PostError::data(s.label(), "no snapshots"));
    }
    if let Some(i) = p.index {
        return if i < n {
            Ok(i)
        } else {
            Err(PostError::Input {
                option: "--index".into(),
                what: Some(s.label()),
                message: format!("snapshot {i} does not exist (0 .. {})", n - 1),
            })
        };
    }
    let Some(t) = p.time else { return Ok(n - 1) };
    let times = s.times();
    let tol = eulerian::default_tolerance(times, 1.0).max(1e-12 * t.abs());
    let i = (0..n).min_by(|&a, &b| (times[a] - t).abs().total_cmp(&(times[b] - t).abs())).expect("n > 0");
    if (times[i] - t).abs() > tol {
        return Err(PostError::Input {
            option: "--time".into(),
            what: Some(s.label()),
            message: format!("no snapshot at t = {t} s (the snapshots span {} to {} s)", times[0], times[n - 1]),
        });
    }
    Ok(i)
}

/// The largest grain diameter of a snapshot (m); 0 without grains.
fn largest_diameter(p: &ParticleSnapshot) -> f64 {
    p.d.iter().cloned().fold(0.0, f64::max)
}

/// The bed's area (m^2): the box's extent in x times its extent in z.
fn bed_area(s: &Series) -> f64 {
    let b = &s.info().sim_box;
    (b.hi[0] - b.lo[0]) * (b.hi[2] - b.lo[2])
}

/// A phase t/T as it appears in file names (two decimals).
fn phase_name(phase: f64) -> String {
    format!("{phase:.2}")
}

/// Writes `lines` into `path`, each ended by a newline.
fn write_text(path: &Path, lines: &[String]) -> Result<()> {
    let text = lines.join("\n") + "\n";
    std::fs::write(path, text).map_err(PostError::io(format!("write {}", path.display())))
}

/// The snapshots (indices into `times`) from `spinup` periods on.
fn after_spinup(times: &[f64], period: f64, spinup: usize) -> Vec<usize> {
    (0..times.len()).filter(|&i| times[i] >= spinup as f64 * period * (1.0 - 1e-9)).collect()
}
