//! sedibridge: the coupling layer of sediFoamRs, between OpenFOAM (the fluid) and LAMMPS (the grains).
//!
//! The modules, each importing only those listed before it:
//! - [`error`]: typed errors, which name the file, the entry or the particle;
//! - [`geom`]: 3-vectors and tensors (nalgebra's), boxes, LAMMPS's periodic box, sphere volumes; [`tag_map`]: maps
//!   keyed by atom tag;
//! - [`mesh`]: this rank's cells as a graph of faces, as polyhedra for locating points, and interpolation;
//! - [`parallel`]: one communication trait (serial, threads, MPI): face exchanges, reductions, all-to-all of
//!   typed records, gathers, and which rank's mesh may hold a point;
//! - [`closures`]: fluid–particle forces: the drag laws, lift, buoyancy, the pressure force, and the per-grain
//!   loop of the coupled step;
//! - [`averaging`]: deposition and diffusion smoothing of the particle phase onto the mesh;
//! - [`config`]: the coupling dictionary `constant/cloudProperties`, read once with clear errors;
//! - [`io`]: snapshots (HDF5), the particle table, the timing breakdown, the heap, the state beside restarts;
//! - [`host`]: LAMMPS hosted through its C library interface, the force table of `fix fluid/drag`, the computes
//!   of the snapshots;
//! - [`step`]: one coupled run, step by step: routing, the averaging phase and the forces, writing.
//!
//! The C ABI that the solver and the fix call is the crate `sedibridge-capi` (libsedibridge.so).

pub mod averaging;
pub mod closures;
pub mod config;
pub mod error;
pub mod geom;
pub mod host;
pub mod io;
pub mod mesh;
pub mod parallel;
pub mod step;
pub mod tag_map;
#[doc(hidden)]
pub mod testing;

/// The unit tests count the heap as libsedibridge.so does (the C ABI crate installs the allocator in production).
#[cfg(test)]
#[global_allocator]
static HEAP: io::heap::Counting = io::heap::Counting;
