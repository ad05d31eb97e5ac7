//! The grains that left the fluid through an outlet patch (`outletPatches`): `postProcessing/outflow/<startTime>/
//! outflow.dat`, one row per grain as it was last seen (written by rank 0, flushed at each step that has some).

use super::trajectory::create_table;
use crate::error::{BridgeError, Result};
use std::fs::File;
use std::io::{BufWriter, Write};
use std::path::{Path, PathBuf};

pub const OUTFLOW_COLUMNS: &str = "time tag d x y z vx vy vz";

/// One grain that left: the coupling step's time (s) at which it was gone, its tag, diameter (m), and its
/// position (m) and velocity (m/s) as the bridge last saw them.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LeftGrain {
    pub time: f64,
    pub tag: i64,
    pub d: f64,
    pub x: [f64; 3],
    pub v: [f64; 3],
}

pub struct OutflowWriter {
    path: PathBuf,
    out: BufWriter<File>,
}

impl OutflowWriter {
    pub fn create(case_dir: &Path, start_time: &str) -> Result<Self> {
        let header =
            format!("# sedibridge: grains that left through the outlet patches (SI units)\n# {OUTFLOW_COLUMNS}");
        let (path, out) = create_table(case_dir, "outflow", start_time, "outflow.dat", &header)?;
        Ok(OutflowWriter { path, out })
    }

    /// Write `grains` and flush, so that the table is whole whenever a run stops.
    pub fn write(&mut self, grains: &[LeftGrain]) -> Result<()> {
        let error = || BridgeError::io(format!("write {}", self.path.display()));
        for g in grains {
            let [x, y, z] = g.x;
            let [vx, vy, vz] = g.v;
            writeln!(self.out, "{:e} {} {:e} {x:e} {y:e} {z:e} {vx:e} {vy:e} {vz:e}", g.time, g.tag, g.d)
                .map_err(error())?;
        }
        self.out.flush().map_err(error())
    }
}
