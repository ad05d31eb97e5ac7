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

/// One row of the table, in the order of [`TRAJECTORY_COLUMNS`] (and the record each rank sends to rank 0).
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, PartialEq, bytemuck::Pod, bytemuck::Zeroable)]
pub struct TrajectoryRow {
    /// simulated time (s)
    pub time: f64,
    /// LAMMPS's atom tag
    pub tag: f64,
    /// diameter (m), density (kg/m^3), position (m), velocity (m/s)
    pub d: f64,
    pub rho: f64,
    pub x: [f64; 3],
    pub v: [f64; 3],
    /// the fluid velocity (m/s) and fluid fraction at the particle
    pub fluid_velocity: [f64; 3],
    pub eps_f: f64,
    /// the fluid force on it (N)
    pub force: [f64; 3],
    /// the part of that force whose reaction the fluid gets, drag and lift (N)
    pub exchanged: [f64; 3],
    /// the fluid's material acceleration DU_f/Dt at the particle (m/s^2, what the added mass of
    /// `fix fluid/drag rhof` uses)
    pub fluid_acceleration: [f64; 3],
}

/// Create `postProcessing/<folder>/<startTime>/<file>` in the case, as OpenFOAM's function objects lay out their
/// output, and write its header lines.
pub fn create_table(
    case_dir: &Path,
    folder: &str,
    start_time: &str,
    file: &str,
    header: &str,
) -> Result<(PathBuf, BufWriter<File>)> {
    let dir = case_dir.join("postProcessing").join(folder).join(start_time);
    std::fs::create_dir_all(&dir).map_err(BridgeError::io(format!("create {}", dir.display())))?;
    let path = dir.join(file);
    super::keep_earlier(&path)?;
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

    /// Write rows.
    pub fn write_rows(&mut self, rows: &[TrajectoryRow]) -> Result<()> {
        let error = || BridgeError::io(format!("write {}", self.path.display()));
        for row in rows {
            let r: &[f64] = bytemuck::cast_slice(std::slice::from_ref(row));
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
