//! sedipost: the quantities of the sheet-flow paper from sediFoamRs snapshot files (`sedibridge::io::snapshot`).
//!
//! - [`kernel`]: Gaussian-kernel profiles of particle quantities (the paper's appendix, Eqs. A.1–A.2);
//! - [`eulerian`]: horizontally averaged fluid profiles, phase averages, the transport rate q_sf (Eq. 9) and the
//!   fluxes beside it, the bed's top, means over whole wave periods;
//! - [`micro`]: coordination numbers, contact forces (per contact and per grain), probability densities;
//! - [`series`]: a run's snapshot files (one per start) read as one series in time order;
//! - [`voronoi`]: Voronoi solid fractions through LAMMPS's `compute voronoi/atom` (voro++);
//! - [`vtk`]: the contact-force network as VTK polydata;
//! - [`table`]: the whitespace-separated tables the commands write;
//! - [`error`]: the errors, typed by what went wrong.

pub mod error;
pub mod eulerian;
pub mod kernel;
pub mod micro;
pub mod series;
pub mod table;
pub mod voronoi;
pub mod vtk;
