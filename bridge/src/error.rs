//! Typed errors of the bridge. Every failure that a user can cause names the file, the entry or the particle,
//! and what was expected, so that it can be reported before LAMMPS or OpenFOAM abort on their own.

use std::path::PathBuf;

/// File name of the coupling dictionary, relative to the case folder (named in error messages).
pub const CLOUD_PROPERTIES: &str = "constant/cloudProperties";

/// Result alias used throughout the bridge.
pub type Result<T> = std::result::Result<T, BridgeError>;

/// The one of `known` that `name_of` names `name`, or the message "unknown `what` 'name' (known: ...)": the
/// lookup of a run-time selected model by its dictionary name.
pub fn by_name<T: Copy>(
    name: &str,
    known: &[T],
    name_of: impl Fn(T) -> &'static str,
    what: &str,
) -> std::result::Result<T, String> {
    known.iter().copied().find(|&k| name_of(k) == name).ok_or_else(|| {
        let names: Vec<&str> = known.iter().map(|&k| name_of(k)).collect();
        format!("unknown {what} '{name}' (known: {})", names.join(", "))
    })
}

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

    /// A computation failed its own check: the averaging did not converge, the reaction does not conserve
    /// momentum, particles were lost or counted twice.
    #[error("{0}")]
    Numerical(String),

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
    /// The error as it happened at CFD step `step`, simulated time `time` (s): said in its message.
    pub fn at_step(self, step: u64, time: f64) -> Self {
        match self {
            BridgeError::Particle { tag, message } => {
                BridgeError::Particle { tag, message: format!("at CFD step {step} (t = {time} s): {message}") }
            }
            BridgeError::Numerical(message) => {
                BridgeError::Numerical(format!("CFD step {step} (t = {time} s): {message}"))
            }
            other => other,
        }
    }
    pub fn io(context: impl Into<String>) -> impl FnOnce(std::io::Error) -> Self {
        let context = context.into();
        move |source| BridgeError::Io { context, source }
    }
}
