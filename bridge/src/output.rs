//! The particle table written during a coupled run: `postProcessing/particles/<startTime>/particles.dat`.
//! One row per particle and coupling step, whitespace-separated, every number in SI units and printed with the
//! shortest decimal form that reads back to the same double (so runs can be compared to round-off).

use crate::error::{BridgeError, Result};
use std::fs::File;
use std::io::{BufWriter, Write};
use std::path::{Path, PathBuf};

pub const TRAJECTORY_COLUMNS: &str = "time tag d rho x y z vx vy vz Ufx Ufy Ufz epsf Fx Fy Fz";

pub struct TrajectoryWriter {
    path: PathBuf,
    out: BufWriter<File>,
}

/// One particle's row: time (s), tag, diameter (m), density (kg/m^3), position (m), velocity (m/s), fluid velocity
/// and fluid fraction at the particle (m/s, −) and the fluid force on it (N).
pub struct TrajectoryRow<'a> {
    pub time: f64,
    pub tag: i32,
    pub d: f64,
    pub rho: f64,
    pub x: &'a [f64; 3],
    pub v: &'a [f64; 3],
    pub fluid_velocity: &'a [f64; 3],
    pub eps_f: f64,
    pub force: &'a [f64; 3],
}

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

    pub fn write(&mut self, r: &TrajectoryRow) -> Result<()> {
        let [x, v, u, f] = [r.x, r.v, r.fluid_velocity, r.force];
        writeln!(
            self.out,
            "{:e} {} {:e} {:e} {:e} {:e} {:e} {:e} {:e} {:e} {:e} {:e} {:e} {:e} {:e} {:e} {:e}",
            r.time, r.tag, r.d, r.rho, x[0], x[1], x[2], v[0], v[1], v[2], u[0], u[1], u[2], r.eps_f, f[0], f[1], f[2]
        )
        .map_err(BridgeError::io(format!("write {}", self.path.display())))
    }

    /// Flush to disk, so that what was written survives an abort later in the run.
    pub fn flush(&mut self) -> Result<()> {
        self.out.flush().map_err(BridgeError::io(format!("write {}", self.path.display())))
    }
}
