//! Reading a snapshot file back.

use super::*;
use crate::error::Result;
use std::path::PathBuf;

/// A snapshot file opened for reading. Every failure names the file and the dataset.
pub struct SnapshotReader {
    path: PathBuf,
    file: hdf5::File,
    times: Vec<f64>,
    /// dropped after `file` (fields drop in order): the HDF5 file is closed before a writer may go on
    _lock: SnapshotLock,
}

impl SnapshotReader {
    pub fn open(path: &Path) -> Result<Self> {
        if !path.is_file() {
            return Err(BridgeError::File {
                what: "snapshot file".into(),
                path: path.into(),
                reason: "does not exist".into(),
            });
        }
        // held while the reader is open: a run writing the file waits for it, and it sees only whole snapshots
        let lock = SnapshotLock::shared(path)?;
        let file = hdf5::File::open(path).map_err(h5err(path, "open"))?;
        let format: hdf5::types::VarLenUnicode =
            file.attr("format").and_then(|a| a.read_scalar()).map_err(|_| BridgeError::Hdf5 {
                path: path.into(),
                object: "attribute 'format'".into(),
                message: format!("missing: not a sediFoamRs snapshot file (expected '{FORMAT}')"),
            })?;
        if format.as_str() != FORMAT {
            return Err(BridgeError::Hdf5 {
                path: path.into(),
                object: "attribute 'format'".into(),
                message: format!("is '{}', expected '{FORMAT}'", format.as_str()),
            });
        }
        let snapshots = file.group("snapshots").map_err(h5err(path, "/snapshots"))?;
        let n = snapshots.member_names().map_err(h5err(path, "/snapshots"))?.len();
        let mut times = Vec::with_capacity(n);
        for k in 0..n {
            let name = snapshot_group(k);
            let t: f64 = file
                .group(&name)
                .and_then(|g| g.attr("time"))
                .and_then(|a| a.read_scalar())
                .map_err(h5err(path, format!("/{name} attribute 'time'")))?;
            times.push(t);
        }
        Ok(SnapshotReader { path: path.into(), file, times, _lock: lock })
    }

    pub fn path(&self) -> &Path {
        &self.path
    }

    /// The times of the snapshots (s), in file order.
    pub fn times(&self) -> &[f64] {
        &self.times
    }

    pub fn info(&self) -> Result<RunInfo> {
        let v3 = |name: &str| -> Result<[f64; 3]> {
            let v: Vec<f64> = self
                .file
                .attr(name)
                .and_then(|a| a.read_raw())
                .map_err(h5err(&self.path, format!("attribute '{name}'")))?;
            v.try_into().map_err(|_| BridgeError::Hdf5 {
                path: self.path.clone(),
                object: format!("attribute '{name}'"),
                message: "is not 3 numbers".into(),
            })
        };
        let periodic: Vec<i32> =
            self.file.attr("periodic").and_then(|a| a.read_raw()).map_err(h5err(&self.path, "attribute 'periodic'"))?;
        if periodic.len() != 3 {
            return Err(BridgeError::Hdf5 {
                path: self.path.clone(),
                object: "attribute 'periodic'".into(),
                message: "is not 3 flags".into(),
            });
        }
        Ok(RunInfo {
            sim_box: SimulationBox {
                lo: v3("box_lo")?,
                hi: v3("box_hi")?,
                periodic: [periodic[0] != 0, periodic[1] != 0, periodic[2] != 0],
            },
            gravity: v3("gravity")?,
        })
    }

    fn group(&self, index: usize, sub: &str) -> Result<Option<hdf5::Group>> {
        if index >= self.times.len() {
            return Err(BridgeError::Hdf5 {
                path: self.path.clone(),
                object: format!("snapshot {index}"),
                message: format!("does not exist: the file has {} snapshots", self.times.len()),
            });
        }
        let name = format!("{}/{sub}", snapshot_group(index));
        Ok(self.file.group(&name).ok())
    }

    fn read<T: hdf5::H5Type + Copy>(
        &self,
        g: &hdf5::Group,
        name: &str,
        cols: usize,
        rows: Option<usize>,
    ) -> Result<Vec<T>> {
        let object = format!("{}/{name}", g.name());
        let ds = g.dataset(name).map_err(|_| BridgeError::Hdf5 {
            path: self.path.clone(),
            object: object.clone(),
            message: "missing dataset".into(),
        })?;
        let shape = ds.shape();
        let ok_shape = match cols {
            0 => shape.len() == 1,
            c => shape.len() == 2 && shape[1] == c,
        } && rows.is_none_or(|r| shape[0] == r);
        if !ok_shape {
            return Err(BridgeError::Hdf5 {
                path: self.path.clone(),
                object,
                message: format!(
                    "has shape {shape:?}, expected ({}{})",
                    rows.map_or("n".into(), |r| r.to_string()),
                    if cols > 0 { format!(", {cols}") } else { String::new() }
                ),
            });
        }
        ds.read_raw::<T>().map_err(h5err(&self.path, object))
    }

    fn read3(&self, g: &hdf5::Group, name: &str, rows: usize) -> Result<Vec<[f64; 3]>> {
        Ok(self.read::<f64>(g, name, 3, Some(rows))?.chunks_exact(3).map(|c| [c[0], c[1], c[2]]).collect())
    }

    /// The particles of snapshot `index`.
    pub fn particles(&self, index: usize) -> Result<ParticleSnapshot> {
        let g = self.group(index, "particles")?.ok_or_else(|| BridgeError::Hdf5 {
            path: self.path.clone(),
            object: format!("/{}/particles", snapshot_group(index)),
            message: "missing group".into(),
        })?;
        let tag: Vec<i32> = self.read(&g, "tag", 0, None)?;
        let n = Some(tag.len());
        Ok(ParticleSnapshot {
            kind: self.read(&g, "type", 0, n)?,
            d: self.read(&g, "d", 0, n)?,
            density: self.read(&g, "density", 0, n)?,
            x: self.read3(&g, "x", tag.len())?,
            v: self.read3(&g, "v", tag.len())?,
            fluid_force: self.read3(&g, "fluid_force", tag.len())?,
            contacts: self.read(&g, "contacts", 0, n)?,
            tag,
        })
    }

    /// The contacts of snapshot `index`, if written then.
    pub fn contacts(&self, index: usize) -> Result<Option<Contacts>> {
        let Some(g) = self.group(index, "contacts")? else { return Ok(None) };
        let ids: Vec<i32> = self.read(&g, "ids", 2, None)?;
        let m = ids.len() / 2;
        Ok(Some(Contacts {
            ids: ids.chunks_exact(2).map(|c| [c[0], c[1]]).collect(),
            normal_force: self.read3(&g, "normal_force", m)?,
            tangential_force: self.read3(&g, "tangential_force", m)?,
            branch: self.read3(&g, "branch", m)?,
        }))
    }

    /// The fluid mesh's cell centres, volumes and heights (not its vertices), if the run had a fluid.
    pub fn mesh(&self) -> Result<Option<FluidMesh>> {
        let Ok(g) = self.file.group("mesh") else { return Ok(None) };
        let volume: Vec<f64> = self.read(&g, "volume", 0, None)?;
        Ok(Some(FluidMesh {
            centre: self.read3(&g, "centre", volume.len())?,
            height: self.read(&g, "height", 0, Some(volume.len()))?,
            volume,
            points: Vec::new(),
            hexahedra: Vec::new(),
        }))
    }

    /// The fluid fields of snapshot `index`, if written then (`cells` from [`SnapshotReader::mesh`]).
    pub fn fluid(&self, index: usize, cells: usize) -> Result<Option<FluidSnapshot>> {
        let Some(g) = self.group(index, "fluid")? else { return Ok(None) };
        Ok(Some(FluidSnapshot {
            eps_s: self.read(&g, "eps_s", 0, Some(cells))?,
            u: self.read3(&g, "U", cells)?,
            u_s: self.read3(&g, "Us", cells)?,
            p: self.read(&g, "p", 0, Some(cells))?,
        }))
    }
}
