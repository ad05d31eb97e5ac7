//! The bridge's own state beside each LAMMPS restart, so that a restarted run continues bit for bit: where the
//! averaging's regions start (see `Smoother::layers_needed`). A JSON file `<restart>.smoothing`.

use crate::error::{BridgeError, Result};
use serde::{Deserialize, Serialize};
use std::path::{Path, PathBuf};

/// What the averaging keeps across a restart.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, rename_all = "camelCase")]
pub struct AveragingState {
    /// the face layers of the averaging's regions, none if it has used no region yet
    pub region_layers: Option<u32>,
}

/// The averaging's state beside a LAMMPS restart `restart`: `<restart>.smoothing`.
pub fn averaging_state_file(restart: &Path) -> PathBuf {
    let mut name = restart.as_os_str().to_owned();
    name.push(".smoothing");
    PathBuf::from(name)
}

impl AveragingState {
    pub fn write(&self, path: &Path) -> Result<()> {
        let text = serde_json::to_string_pretty(self).expect("a struct of numbers serialises");
        std::fs::write(path, text + "\n").map_err(BridgeError::io(format!("write {}", path.display())))
    }

    /// Read what `write` wrote; a restart without the file (written before it existed) starts the regions from
    /// their bound.
    pub fn read(path: &Path) -> Result<Self> {
        let Ok(text) = std::fs::read_to_string(path) else { return Ok(Self::default()) };
        serde_json::from_str(&text).map_err(|e| BridgeError::File {
            what: "the averaging's state at the restart".into(),
            path: path.to_path_buf(),
            reason: format!("is not what sedibridge wrote: {e}"),
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The averaging's state beside a LAMMPS restart reads back as written; a bad entry names the file and the
    /// entry; a restart without the file (older runs) starts from the bound.
    #[test]
    fn averaging_state_beside_the_restart_round_trips() {
        let dir = std::env::temp_dir().join(format!("sedi-state-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let file = averaging_state_file(&dir.join("0.002"));
        assert!(file.ends_with("0.002.smoothing"));
        for layers in [Some(37), None] {
            let state = AveragingState { region_layers: layers };
            state.write(&file).unwrap();
            assert_eq!(AveragingState::read(&file).unwrap(), state);
        }
        std::fs::write(&file, "{\"regionLayers\": \"many\"}\n").unwrap();
        let e = AveragingState::read(&file).unwrap_err().to_string();
        assert!(e.contains("0.002.smoothing") && e.contains("\"many\""), "{e}");
        std::fs::write(&file, "{\"regionLayer\": 3}\n").unwrap();
        let e = AveragingState::read(&file).unwrap_err().to_string();
        assert!(e.contains("regionLayer") && e.contains("regionLayers"), "{e}");
        std::fs::remove_file(&file).unwrap();
        assert_eq!(AveragingState::read(&file).unwrap(), AveragingState::default());
        std::fs::remove_dir_all(&dir).unwrap();
    }
}
