//! sedibridge: the coupling layer of sediFoamRs, between OpenFOAM (the fluid) and LAMMPS (the grains).
//!
//! - [`config`]: the coupling dictionary `constant/cloudProperties`, read once with clear errors;
//! - [`closures`]: fluid–particle forces;
//! - [`mesh`], [`halo`], [`averaging`]: the mesh graph, processor exchange, deposition and diffusion smoothing;
//! - [`locate`], [`interpolate`]: the cell of a point on a polyhedral mesh, and cell fields at particles;
//! - [`lammps`], [`probe`]: LAMMPS hosted through its C library interface, and snapshots of its grains;
//! - [`exchange`]: routing particle records between LAMMPS's and OpenFOAM's decompositions;
//! - [`fix_link`]: the force table shared with `fix fluid/drag`;
//! - [`coupling`]: one coupled run, step by step;
//! - [`output`], [`timing`], [`snapshot`]: the particle table, the timing breakdown and the HDF5 snapshots;
//! - [`ffi`]: the C ABI used by the solver and the fix.

pub mod averaging;
pub mod closures;
pub mod config;
pub mod coupling;
pub mod error;
pub mod exchange;
pub mod ffi;
pub mod fix_link;
pub mod halo;
pub mod heap;
pub mod interpolate;
pub mod lammps;
pub mod locate;
pub mod mesh;
pub mod output;
pub mod probe;
pub mod snapshot;
pub mod tag_map;
pub mod timing;
pub mod vector3;
#[doc(hidden)]
pub mod testing;

#[global_allocator]
static HEAP: heap::Counting = heap::Counting;
