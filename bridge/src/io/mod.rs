//! What a run writes and reads back: the HDF5 snapshots ([`snapshot`]), the particle table ([`trajectory`]), the
//! timing breakdown ([`timing`]), the bridge's communication per rank ([`traffic`]), the bridge's own heap
//! ([`heap`]) and the averaging's state beside each LAMMPS restart ([`restart`]).

pub mod heap;
pub mod restart;
pub mod snapshot;
pub mod timing;
pub mod traffic;
pub mod trajectory;
