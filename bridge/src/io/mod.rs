//! What a run writes and reads back: the HDF5 snapshots ([`snapshot`]), the particle table ([`trajectory`]), the
//! grains that left through the outlets ([`outflow`]), the timing breakdown ([`timing`]), the bridge's
//! communication per rank ([`traffic`]), the bridge's own heap ([`heap`]) and the averaging's state beside each
//! LAMMPS restart ([`restart`]).

pub mod heap;
pub mod outflow;
pub mod restart;
pub mod snapshot;
pub mod timing;
pub mod traffic;
pub mod trajectory;

use crate::error::{BridgeError, Result};
use std::path::{Path, PathBuf};

/// Before a run creates `path`: a file of an earlier run there (a run started again at the same time) is kept,
/// renamed to the first free `<path>.<k>` (k = 1, 2, ...), which readers of the run's outputs do not take up, and
/// the log says so. Returns the name it was kept under.
pub fn keep_earlier(path: &Path) -> Result<Option<PathBuf>> {
    if !path.exists() {
        return Ok(None);
    }
    let kept = (1..)
        .map(|k| {
            let mut name = path.as_os_str().to_owned();
            name.push(format!(".{k}"));
            PathBuf::from(name)
        })
        .find(|p| !p.exists())
        .expect("a free name");
    std::fs::rename(path, &kept).map_err(BridgeError::io(format!("keep {} as {}", path.display(), kept.display())))?;
    println!("sedibridge: {} of an earlier run is kept as {}", path.display(), kept.display());
    Ok(Some(kept))
}
