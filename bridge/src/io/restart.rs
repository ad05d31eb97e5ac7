//! The bridge's own state beside each LAMMPS restart, so that a restarted run continues bit for bit and counts
//! on: where the averaging's regions start (see `Smoother::layers_needed`) and the CFD steps done. A JSON file
//! `<restart>.sedibridge`.

use crate::error::{BridgeError, Result};
use serde::{Deserialize, Serialize};
use std::path::{Path, PathBuf};

/// What the bridge keeps across a restart.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, rename_all = "camelCase")]
pub struct RestartState {
    /// the face layers of the averaging's regions, none if it has used no region yet
    pub region_layers: Option<u32>,
    /// the CFD steps from the run's first start to the restart's time (the snapshots' `step` counts on from it)
    pub cfd_steps: u64,
}

/// The bridge's state beside a LAMMPS restart `restart`: `<restart>.sedibridge`.
pub fn restart_state_file(restart: &Path) -> PathBuf {
    let mut name = restart.as_os_str().to_owned();
    name.push(".sedibridge");
    PathBuf::from(name)
}

impl RestartState {
    pub fn write(&self, path: &Path) -> Result<()> {
        let text = serde_json::to_string_pretty(self).expect("a struct of numbers serialises");
        std::fs::write(path, text + "\n").map_err(BridgeError::io(format!("write {}", path.display())))
    }

    /// Read what `write` wrote.
    pub fn read(path: &Path) -> Result<Self> {
        let text = std::fs::read_to_string(path).map_err(|e| BridgeError::File {
            what: "the bridge's state at the restart".into(),
            path: path.to_path_buf(),
            reason: format!(
                "cannot be read ({e}): sedibridge writes it beside each LAMMPS restart, after it; a run stopped \
                 while writing this time leaves the restart without it: restart from the write time before"
            ),
        })?;
        serde_json::from_str(&text).map_err(|e| BridgeError::File {
            what: "the bridge's state at the restart".into(),
            path: path.to_path_buf(),
            reason: format!("is not what sedibridge wrote: {e}"),
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The bridge's state beside a LAMMPS restart reads back as written; a bad entry, or no file, names the file
    /// and the entry.
    #[test]
    fn restart_state_beside_the_restart_round_trips() {
        let dir = std::env::temp_dir().join(format!("sedi-state-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let file = restart_state_file(&dir.join("0.002"));
        assert!(file.ends_with("0.002.sedibridge"));
        for (layers, steps) in [(Some(37), 20), (None, 0)] {
            let state = RestartState { region_layers: layers, cfd_steps: steps };
            state.write(&file).unwrap();
            assert_eq!(RestartState::read(&file).unwrap(), state);
        }
        std::fs::write(&file, "{\"regionLayers\": \"many\", \"cfdSteps\": 2}\n").unwrap();
        let e = RestartState::read(&file).unwrap_err().to_string();
        assert!(e.contains("0.002.sedibridge") && e.contains("\"many\""), "{e}");
        std::fs::write(&file, "{\"regionLayer\": 3, \"cfdSteps\": 2}\n").unwrap();
        let e = RestartState::read(&file).unwrap_err().to_string();
        assert!(e.contains("regionLayer") && e.contains("regionLayers"), "{e}");
        std::fs::remove_file(&file).unwrap();
        let e = RestartState::read(&file).unwrap_err().to_string();
        assert!(e.contains("0.002.sedibridge") && e.contains("cannot be read"), "{e}");
        std::fs::remove_dir_all(&dir).unwrap();
    }
}
