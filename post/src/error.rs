//! Typed errors of sedi-post. Each kind says what went wrong: a results file that cannot be written, a snapshot
//! file that cannot be read, the Voronoi tessellation's LAMMPS, snapshots that lack or contradict what a command
//! needs, or a command-line value that does not fit the series. `sedi-post` prints them after `sedi-post: `.

use sedibridge::error::BridgeError;
use std::fmt::Display;

/// Result alias used throughout sedipost and sedi-post.
pub type Result<T> = std::result::Result<T, PostError>;

#[derive(Debug, thiserror::Error)]
pub enum PostError {
    /// A results file or folder cannot be created or written: `context` says which ("write FILE", "create FOLDER").
    #[error("{context}: {source}")]
    Io { context: String, source: std::io::Error },

    /// A snapshot file cannot be opened or read as one (the bridge's reader names the file and the object).
    #[error(transparent)]
    Snapshot(#[from] BridgeError),

    /// The LAMMPS of the Voronoi tessellation cannot be opened, or rejects the grains or a command.
    #[error(transparent)]
    Lammps(BridgeError),

    /// The snapshots lack what a command needs (particles, contacts, fluid fields, a bed), or contradict each other
    /// or themselves (two runs, a contact naming a grain that is not there, times that do not increase). `what`
    /// names the file, the snapshot or the series; `None` where the function that found it does not know which,
    /// until its caller says ([`PostError::at`]).
    #[error("{}{message}", lead(.what))]
    Data { what: Option<String>, message: String },

    /// A command-line value is out of range, or asks for what the series does not hold (a snapshot index or time, a
    /// phase, files). `option` names the option (`FILES` for the files given, `index` for a snapshot index given to
    /// [`crate::series::Series`]); `what`, as for [`PostError::Data`], the series or file it was applied to.
    #[error("{}{message}", lead(.what))]
    Input { option: String, what: Option<String>, message: String },

    /// MPI could not be initialised (the Voronoi tessellation runs LAMMPS on a copy of MPI's world).
    #[error("MPI could not be initialised")]
    Mpi,
}

/// `what` as it leads a message: "WHAT: ", or nothing.
fn lead(what: &Option<String>) -> String {
    what.as_ref().map_or_else(String::new, |w| format!("{w}: "))
}

impl PostError {
    /// Snapshot data of `what` (a file, a snapshot, a series) that lack or contradict what is needed.
    pub fn data(what: impl Display, message: impl Into<String>) -> Self {
        PostError::Data { what: Some(what.to_string()), message: message.into() }
    }

    /// The error as found in `what` (a file, a snapshot, a series, a profile): said first in its message, before
    /// what was said already. Data and Input only: the other kinds name their file or object themselves and are
    /// returned as they are.
    pub fn at(self, what: impl Display) -> Self {
        let within = |inner: Option<String>| Some(inner.map_or_else(|| what.to_string(), |w| format!("{what}: {w}")));
        match self {
            PostError::Data { what: inner, message } => PostError::Data { what: within(inner), message },
            PostError::Input { option, what: inner, message } => {
                PostError::Input { option, what: within(inner), message }
            }
            other => other,
        }
    }

    /// An I/O failure in `context` ("write FILE", "create FOLDER"), for `map_err`.
    pub fn io(context: impl Into<String>) -> impl FnOnce(std::io::Error) -> Self {
        let context = context.into();
        move |source| PostError::Io { context, source }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_object_leads_the_message_outermost_first() {
        let e = PostError::Data { what: None, message: "the bed's profile holds no solid".into() };
        let e = e.at("run.h5 snapshot 0").at("the series");
        assert_eq!(e.to_string(), "the series: run.h5 snapshot 0: the bed's profile holds no solid");
        let message = "phase 1.5: a phase t/T must be in [0, 1)".into();
        let e = PostError::Input { option: "--phases".into(), what: None, message }.at("run.h5");
        assert!(matches!(&e, PostError::Input { option, .. } if option == "--phases"));
        assert_eq!(e.to_string(), "run.h5: phase 1.5: a phase t/T must be in [0, 1)");
        let io = PostError::io("write x.dat")(std::io::Error::other("disk full")).at("ignored");
        assert_eq!(io.to_string(), "write x.dat: disk full");
    }
}
