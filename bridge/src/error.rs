//! Typed errors of the bridge. Every failure that a user can cause names the file, the entry or the particle,
//! and what was expected, so that it can be reported before LAMMPS or OpenFOAM abort on their own.

use std::path::PathBuf;

/// Result alias used throughout the bridge.
pub type Result<T> = std::result::Result<T, BridgeError>;

#[derive(Debug, thiserror::Error)]
pub enum BridgeError {
    /// An entry of a case dictionary is unknown, malformed or out of range.
    #[error("{file}: entry '{entry}': {message}")]
    Dictionary { file: String, entry: String, message: String },

    /// A file that the case names does not exist or cannot be read.
    #[error("{what} '{}' {reason}", path.display())]
    File { what: String, path: PathBuf, reason: String },

    /// The LAMMPS library or the fix library could not be loaded or used.
    #[error("LAMMPS: {0}")]
    Lammps(String),

    /// The LAMMPS input script does not set the run up as the coupling needs.
    #[error("LAMMPS input script '{}': {message}", path.display())]
    LammpsInput { path: PathBuf, message: String },

    /// A particle cannot be coupled (outside the mesh, non-finite state, ...).
    #[error("particle {tag}: {message}")]
    Particle { tag: i64, message: String },

    /// The API was called in the wrong order or with inconsistent sizes.
    #[error("{0}")]
    Usage(String),

    /// An HDF5 file of results cannot be written or read as expected (a missing dataset, a wrong shape, ...).
    #[error("HDF5 file '{}': {object}: {message}", path.display())]
    Hdf5 { path: PathBuf, object: String, message: String },

    /// An I/O failure while writing results.
    #[error("{context}: {source}")]
    Io { context: String, source: std::io::Error },
}

impl BridgeError {
    pub fn usage(msg: impl Into<String>) -> Self {
        BridgeError::Usage(msg.into())
    }
    pub fn io(context: impl Into<String>) -> impl FnOnce(std::io::Error) -> Self {
        let context = context.into();
        move |source| BridgeError::Io { context, source }
    }
}
