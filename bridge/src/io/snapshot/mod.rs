//! Snapshots of a run in one HDF5 file, with an XDMF sidecar that ParaView opens.
//!
//! Layout (every number in SI units; datasets chunked and deflate-compressed):
//!
//! ```text
//! /                      attrs: format, box_lo (3), box_hi (3), periodic (3, 0|1), gravity (3)
//! /mesh/centre           (cells x 3) cell centres (m)          } written once, by coupled runs
//! /mesh/volume           (cells)     cell volumes (m^3)        }
//! /mesh/height           (cells)     vertical (y) extent (m)   }
//! /mesh/points           (points x 3)                          } only when every cell is a hexahedron:
//! /mesh/hexahedra        (cells x 8) VTK/XDMF vertex order     } the fluid grid of the XDMF file
//! /snapshots/000000      attrs: time (s), step (CFD steps from the run's first start, counted across
//!                        restarts; DEM steps for LAMMPS-only runs)
//!   particles/ tag, type, d (m), density (kg/m^3), x (m), v (m/s), fluid_force (N), contacts (the number of
//!              grains it overlaps)
//!   fluid/     eps_s, U (m/s), Us (m/s), p (m^2/s^2, kinematic), in the order of /mesh/centre
//!   contacts/  ids (pairs x 2, tags), normal_force (N, on the first grain of the pair), tangential_force (N,
//!              on the first grain), branch (m, from the second grain's centre to the first's, minimum image)
//! ```
//!
//! Particles are sorted by tag. Contacts are between grains only (LAMMPS's `pair/local` does not see the
//! contacts of `fix wall/gran`). The file is flushed after every snapshot and the XDMF file rewritten, so a run
//! that stops keeps everything it wrote.
//!
//! A run can be watched: the writer holds an exclusive `flock` on the sidecar `<file>.lock` while it changes the
//! file (its creation, the mesh, each snapshot) and a reader a shared one for as long as it is open, so a reader
//! sees only whole snapshots and the run waits at its next write time for a reader still reading. (HDF5's own
//! lock would refuse the reader for the whole run; readers open the file without it.)

mod reader;
#[cfg(test)]
mod tests;
mod writer;

pub use reader::SnapshotReader;
pub use writer::SnapshotWriter;

use crate::error::BridgeError;
use crate::geom::{sphere_volume, SimulationBox};
use crate::tag_map::TagMap;
use std::path::Path;

/// An advisory lock on a snapshot file, held on its sidecar `<file>.lock` (created if absent) and released when
/// dropped: exclusive while a writer changes the file, shared while a reader reads it.
pub(crate) struct SnapshotLock {
    _file: std::fs::File,
}

impl SnapshotLock {
    pub(crate) fn exclusive(path: &Path) -> crate::error::Result<Self> {
        Self::take(path, libc::LOCK_EX)
    }

    pub(crate) fn shared(path: &Path) -> crate::error::Result<Self> {
        Self::take(path, libc::LOCK_SH)
    }

    fn take(path: &Path, operation: i32) -> crate::error::Result<Self> {
        use std::os::fd::AsRawFd;
        let mut name = path.as_os_str().to_owned();
        name.push(".lock");
        let lock = std::path::PathBuf::from(name);
        let file = std::fs::OpenOptions::new()
            .create(true)
            .truncate(false)
            .write(true)
            .open(&lock)
            .map_err(BridgeError::io(format!("open {}", lock.display())))?;
        // blocks until the other side lets go: a writer's snapshot, or a reader's read
        while unsafe { libc::flock(file.as_raw_fd(), operation) } != 0 {
            let e = std::io::Error::last_os_error();
            if e.kind() != std::io::ErrorKind::Interrupted {
                return Err(BridgeError::io(format!("lock {}", lock.display()))(e));
            }
        }
        Ok(SnapshotLock { _file: file })
    }
}

/// The value of the root attribute `format`.
pub const FORMAT: &str = "sediFoamRs snapshots 1";
const CHUNK_ROWS: usize = 16384;
const DEFLATE_LEVEL: u8 = 4;

/// The grains at one time, sorted by tag.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct ParticleSnapshot {
    pub tag: Vec<i32>,
    /// LAMMPS atom type
    pub kind: Vec<i32>,
    /// diameter (m)
    pub d: Vec<f64>,
    /// density (kg/m^3)
    pub density: Vec<f64>,
    /// position (m)
    pub x: Vec<[f64; 3]>,
    /// velocity (m/s)
    pub v: Vec<[f64; 3]>,
    /// the fluid's force on the grain (N), zero without a fluid
    pub fluid_force: Vec<[f64; 3]>,
    /// number of grains it overlaps (its force-carrying contacts, as in the contacts of the snapshot)
    pub contacts: Vec<i32>,
}

impl ParticleSnapshot {
    pub fn len(&self) -> usize {
        self.tag.len()
    }
    pub fn is_empty(&self) -> bool {
        self.tag.is_empty()
    }
    /// Volume of grain `i` (m^3).
    pub fn volume(&self, i: usize) -> f64 {
        sphere_volume(self.d[i])
    }
    /// Mass of grain `i` (kg): density times the sphere's volume.
    pub fn mass(&self, i: usize) -> f64 {
        self.density[i] * self.volume(i)
    }
    /// The index of each tag.
    pub fn index_by_tag(&self) -> TagMap<usize> {
        self.tag.iter().enumerate().map(|(i, &t)| (t, i)).collect()
    }
    /// Sort every column by tag.
    pub fn sort_by_tag(&mut self) {
        let mut order: Vec<usize> = (0..self.len()).collect();
        order.sort_by_key(|&i| self.tag[i]);
        fn permute<T: Copy>(v: &mut Vec<T>, order: &[usize]) {
            *v = order.iter().map(|&i| v[i]).collect();
        }
        permute(&mut self.tag, &order);
        permute(&mut self.kind, &order);
        permute(&mut self.d, &order);
        permute(&mut self.density, &order);
        permute(&mut self.x, &order);
        permute(&mut self.v, &order);
        permute(&mut self.fluid_force, &order);
        permute(&mut self.contacts, &order);
    }
}

/// The grain–grain contacts at one time, each once.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Contacts {
    pub ids: Vec<[i32; 2]>,
    /// normal force on the first grain (N)
    pub normal_force: Vec<[f64; 3]>,
    /// tangential force on the first grain (N)
    pub tangential_force: Vec<[f64; 3]>,
    /// from the second grain's centre to the first's (m), the minimum image across periodic sides
    pub branch: Vec<[f64; 3]>,
}

impl Contacts {
    pub fn len(&self) -> usize {
        self.ids.len()
    }
    pub fn is_empty(&self) -> bool {
        self.ids.is_empty()
    }
}

/// Cell fields of the fluid at one time, in the order of the mesh's cells.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct FluidSnapshot {
    pub eps_s: Vec<f64>,
    /// fluid velocity (m/s)
    pub u: Vec<[f64; 3]>,
    /// solid velocity (m/s)
    pub u_s: Vec<[f64; 3]>,
    /// kinematic pressure (m^2/s^2)
    pub p: Vec<f64>,
}

/// One cell's fluid fields as each rank sends them to rank 0 for the snapshot.
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, PartialEq, bytemuck::Pod, bytemuck::Zeroable)]
pub struct FluidCell {
    pub eps_s: f64,
    /// fluid velocity (m/s)
    pub u: [f64; 3],
    /// solid velocity (m/s)
    pub u_s: [f64; 3],
    /// kinematic pressure (m^2/s^2)
    pub p: f64,
}

impl FluidSnapshot {
    /// The snapshot of cells in order.
    pub fn of(cells: impl IntoIterator<Item = FluidCell>) -> Self {
        let mut f = FluidSnapshot::default();
        for c in cells {
            f.eps_s.push(c.eps_s);
            f.u.push(c.u);
            f.u_s.push(c.u_s);
            f.p.push(c.p);
        }
        f
    }
}

/// One cell's geometry as each rank sends it to rank 0 for the snapshot's mesh.
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, PartialEq, bytemuck::Pod, bytemuck::Zeroable)]
pub struct CellGeometry {
    /// centre (m), volume (m^3) and vertical extent (m)
    pub centre: [f64; 3],
    pub volume: f64,
    pub height: f64,
}

/// The fluid mesh as the file holds it.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct FluidMesh {
    pub centre: Vec<[f64; 3]>,
    pub volume: Vec<f64>,
    /// each cell's extent in y (m), the thickness of its layer in horizontal averages
    pub height: Vec<f64>,
    /// vertices and hexahedra (XDMF/VTK order), empty unless every cell is a hexahedron
    pub points: Vec<[f64; 3]>,
    pub hexahedra: Vec<[u32; 8]>,
}

/// What a file says about the run as a whole.
#[derive(Clone, Debug, PartialEq)]
pub struct RunInfo {
    pub sim_box: SimulationBox,
    /// gravitational acceleration (m/s^2)
    pub gravity: [f64; 3],
}

fn h5err(path: &Path, object: impl Into<String>) -> impl FnOnce(hdf5::Error) -> BridgeError + '_ {
    let object = object.into();
    move |e| BridgeError::Hdf5 { path: path.to_path_buf(), object, message: e.to_string() }
}

fn flat3(v: &[[f64; 3]]) -> Vec<f64> {
    v.iter().flatten().copied().collect()
}

fn snapshot_group(index: usize) -> String {
    format!("snapshots/{index:06}")
}
