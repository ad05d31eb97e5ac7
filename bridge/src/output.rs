//! The particle table written during a coupled run: `postProcessing/particles/<startTime>/particles.dat`.
//! One row per particle and coupling step, whitespace-separated, every number in SI units and printed with the
//! shortest decimal form that reads back to the same double (so runs can be compared to round-off).

use crate::error::{BridgeError, Result};
use std::fs::File;
use std::io::{BufWriter, Write};
use std::path::{Path, PathBuf};

pub const TRAJECTORY_COLUMNS: &str = "time tag d rho x y z vx vy vz Ufx Ufy Ufz epsf Fx Fy Fz Fdx Fdy Fdz Ax Ay Az";

pub struct TrajectoryWriter {
    path: PathBuf,
    out: BufWriter<File>,
}

/// Numbers per row of the table, in the order of [`TRAJECTORY_COLUMNS`].
pub const TRAJECTORY_NUMBERS: usize = 23;

/// Create `postProcessing/<folder>/<startTime>/<file>` in the case, as OpenFOAM's function objects lay out their
/// output, and write its header lines.
pub fn create_table(case_dir: &Path, folder: &str, start_time: &str, file: &str, header: &str) -> Result<(PathBuf, BufWriter<File>)> {
    let dir = case_dir.join("postProcessing").join(folder).join(start_time);
    std::fs::create_dir_all(&dir).map_err(BridgeError::io(format!("create {}", dir.display())))?;
    let path = dir.join(file);
    let created = File::create(&path).map_err(BridgeError::io(format!("create {}", path.display())))?;
    let mut out = BufWriter::new(created);
    writeln!(out, "{header}").map_err(BridgeError::io(format!("write {}", path.display())))?;
    Ok((path, out))
}

impl TrajectoryWriter {
    pub fn create(case_dir: &Path, start_time: &str) -> Result<Self> {
        let header = format!("# sedibridge particle table (SI units)\n# {TRAJECTORY_COLUMNS}");
        let (path, out) = create_table(case_dir, "particles", start_time, "particles.dat", &header)?;
        Ok(TrajectoryWriter { path, out })
    }

    /// Write rows of [`TRAJECTORY_NUMBERS`] numbers each: time (s), tag, diameter (m), density (kg/m^3), position
    /// (m), velocity (m/s), fluid velocity and fluid fraction at the particle (m/s, −), the fluid force on it (N),
    /// the part of that force whose reaction the fluid gets, drag and lift (N), and the fluid's material
    /// acceleration DU_f/Dt at the particle (m/s^2, what the added mass of `fix fluid/drag rhof` uses).
    pub fn write_rows(&mut self, rows: &[f64]) -> Result<()> {
        let error = || BridgeError::io(format!("write {}", self.path.display()));
        for r in rows.chunks_exact(TRAJECTORY_NUMBERS) {
            write!(self.out, "{:e} {}", r[0], r[1] as i64).map_err(error())?;
            for x in &r[2..] {
                write!(self.out, " {x:e}").map_err(error())?;
            }
            writeln!(self.out).map_err(error())?;
        }
        Ok(())
    }

    /// Flush to disk, so that what was written survives an abort later in the run.
    pub fn flush(&mut self) -> Result<()> {
        self.out.flush().map_err(BridgeError::io(format!("write {}", self.path.display())))
    }
}
