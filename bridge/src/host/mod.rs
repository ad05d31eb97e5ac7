//! LAMMPS hosted by the bridge: the library opened through its C interface ([`lammps`]), the table of forces
//! shared with `fix fluid/drag` and the fix library that holds it ([`fix_link`]), and the computes that give the
//! snapshots their grains and contacts ([`probe`]).

pub mod fix_link;
pub mod lammps;
pub mod probe;

pub use fix_link::{register_fix_styles, FixApi, FixLibrary, FixOptions, ForceTable};
pub use lammps::{Lammps, LocalAtoms};
pub use probe::SnapshotProbe;
