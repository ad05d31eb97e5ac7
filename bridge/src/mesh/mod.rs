//! The fluid mesh as the bridge sees it: this rank's cells as a graph of faces ([`graph`]: volumes, centres,
//! face areas, processor patches), as polyhedra for finding the cell that holds a point ([`locate`]), and cell
//! fields taken to points ([`interpolate`]); the cells' heights and hexahedra for the snapshots ([`shapes`]).

pub mod graph;
pub mod interpolate;
pub mod locate;
pub mod shapes;

pub use graph::{decompose, graded_box, structured_box, Face, MeshGraph, ProcessorFace, ProcessorPatch};
pub use interpolate::{vector_at, Interpolation};
pub use locate::{CellLocator, PolyMesh};
pub use shapes::{hexahedra, CellShapes};
