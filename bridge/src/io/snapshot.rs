//! Snapshots of a run in one HDF5 file, with an XDMF sidecar that ParaView opens.
//!
//! Layout (every number in SI units; datasets chunked and deflate-compressed):
//!
//! ```text
//! /                      attrs: format, box_lo (3), box_hi (3), periodic (3, 0|1), gravity (3)
//! /mesh/centre           (cells x 3) cell centres (m)          } written once, by coupled runs
//! /mesh/volume           (cells)     cell volumes (m^3)        }
//! /mesh/height           (cells)     vertical (y) extent (m)   }
//! /mesh/points           (points x 3)                          } only when every cell is a hexahedron:
//! /mesh/hexahedra        (cells x 8) VTK/XDMF vertex order     } the fluid grid of the XDMF file
//! /snapshots/000000      attrs: time (s), step (CFD steps, or DEM steps for LAMMPS-only runs)
//!   particles/ tag, type, d (m), density (kg/m^3), x (m), v (m/s), fluid_force (N), contacts (the number of
//!              grains it overlaps)
//!   fluid/     eps_s, U (m/s), Us (m/s), p (m^2/s^2, kinematic), in the order of /mesh/centre
//!   contacts/  ids (pairs x 2, tags), normal_force (N, on the first grain of the pair), tangential_force (N,
//!              on the first grain), branch (m, from the second grain's centre to the first's, minimum image)
//! ```
//!
//! Particles are sorted by tag. Contacts are between grains only (LAMMPS's `pair/local` does not see the
//! contacts of `fix wall/gran`). The file is flushed after every snapshot and the XDMF file rewritten, so a run
//! that stops keeps everything it wrote.

use crate::error::{BridgeError, Result};
use crate::geom::{sphere_volume, SimulationBox};
use crate::mesh::PolyMesh;
use crate::tag_map::TagMap;
use std::fmt::Write as _;
use std::path::{Path, PathBuf};

/// The value of the root attribute `format`.
pub const FORMAT: &str = "sediFoamRs snapshots 1";
const CHUNK_ROWS: usize = 16384;
const DEFLATE_LEVEL: u8 = 4;

/// The grains at one time, sorted by tag.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct ParticleSnapshot {
    pub tag: Vec<i32>,
    /// LAMMPS atom type
    pub kind: Vec<i32>,
    /// diameter (m)
    pub d: Vec<f64>,
    /// density (kg/m^3)
    pub density: Vec<f64>,
    /// position (m)
    pub x: Vec<[f64; 3]>,
    /// velocity (m/s)
    pub v: Vec<[f64; 3]>,
    /// the fluid's force on the grain (N), zero without a fluid
    pub fluid_force: Vec<[f64; 3]>,
    /// number of grains it overlaps (its force-carrying contacts, as in the contacts of the snapshot)
    pub contacts: Vec<i32>,
}

impl ParticleSnapshot {
    pub fn len(&self) -> usize {
        self.tag.len()
    }
    pub fn is_empty(&self) -> bool {
        self.tag.is_empty()
    }
    /// Volume of grain `i` (m^3).
    pub fn volume(&self, i: usize) -> f64 {
        sphere_volume(self.d[i])
    }
    /// Mass of grain `i` (kg): density times the sphere's volume.
    pub fn mass(&self, i: usize) -> f64 {
        self.density[i] * self.volume(i)
    }
    /// The index of each tag.
    pub fn index_by_tag(&self) -> TagMap<usize> {
        self.tag.iter().enumerate().map(|(i, &t)| (t, i)).collect()
    }
    /// Sort every column by tag.
    pub fn sort_by_tag(&mut self) {
        let mut order: Vec<usize> = (0..self.len()).collect();
        order.sort_by_key(|&i| self.tag[i]);
        fn permute<T: Copy>(v: &mut Vec<T>, order: &[usize]) {
            *v = order.iter().map(|&i| v[i]).collect();
        }
        permute(&mut self.tag, &order);
        permute(&mut self.kind, &order);
        permute(&mut self.d, &order);
        permute(&mut self.density, &order);
        permute(&mut self.x, &order);
        permute(&mut self.v, &order);
        permute(&mut self.fluid_force, &order);
        permute(&mut self.contacts, &order);
    }
}

/// The grain–grain contacts at one time, each once.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Contacts {
    pub ids: Vec<[i32; 2]>,
    /// normal force on the first grain (N)
    pub normal_force: Vec<[f64; 3]>,
    /// tangential force on the first grain (N)
    pub tangential_force: Vec<[f64; 3]>,
    /// from the second grain's centre to the first's (m), the minimum image across periodic sides
    pub branch: Vec<[f64; 3]>,
}

impl Contacts {
    pub fn len(&self) -> usize {
        self.ids.len()
    }
    pub fn is_empty(&self) -> bool {
        self.ids.is_empty()
    }
}

/// Cell fields of the fluid at one time, in the order of the mesh's cells.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct FluidSnapshot {
    pub eps_s: Vec<f64>,
    /// fluid velocity (m/s)
    pub u: Vec<[f64; 3]>,
    /// solid velocity (m/s)
    pub u_s: Vec<[f64; 3]>,
    /// kinematic pressure (m^2/s^2)
    pub p: Vec<f64>,
}

/// One cell's fluid fields as each rank sends them to rank 0 for the snapshot.
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, PartialEq, bytemuck::Pod, bytemuck::Zeroable)]
pub struct FluidCell {
    pub eps_s: f64,
    /// fluid velocity (m/s)
    pub u: [f64; 3],
    /// solid velocity (m/s)
    pub u_s: [f64; 3],
    /// kinematic pressure (m^2/s^2)
    pub p: f64,
}

impl FluidSnapshot {
    /// The snapshot of cells in order.
    pub fn of(cells: impl IntoIterator<Item = FluidCell>) -> Self {
        let mut f = FluidSnapshot::default();
        for c in cells {
            f.eps_s.push(c.eps_s);
            f.u.push(c.u);
            f.u_s.push(c.u_s);
            f.p.push(c.p);
        }
        f
    }
}

/// One cell's geometry as each rank sends it to rank 0 for the snapshot's mesh.
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, PartialEq, bytemuck::Pod, bytemuck::Zeroable)]
pub struct CellGeometry {
    /// centre (m), volume (m^3) and vertical extent (m)
    pub centre: [f64; 3],
    pub volume: f64,
    pub height: f64,
}

/// The fluid mesh as the file holds it.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct FluidMesh {
    pub centre: Vec<[f64; 3]>,
    pub volume: Vec<f64>,
    /// each cell's extent in y (m), the thickness of its layer in horizontal averages
    pub height: Vec<f64>,
    /// vertices and hexahedra (XDMF/VTK order), empty unless every cell is a hexahedron
    pub points: Vec<[f64; 3]>,
    pub hexahedra: Vec<[u32; 8]>,
}

/// The shapes of one rank's cells that the snapshot file needs beyond the mesh graph: each cell's vertical (y)
/// extent, and its vertices and hexahedra (empty unless every cell is a hexahedron).
#[derive(Clone, Debug, Default, PartialEq)]
pub struct CellShapes {
    pub height: Vec<f64>,
    pub points: Vec<[f64; 3]>,
    pub hexahedra: Vec<[u32; 8]>,
}

impl CellShapes {
    pub fn of(mesh: &PolyMesh) -> Self {
        let n_cells = mesh.owner.iter().map(|&o| o as usize + 1).max().unwrap_or(0);
        let mut extent = vec![[f64::INFINITY, f64::NEG_INFINITY]; n_cells];
        for (f, face) in mesh.faces.iter().enumerate() {
            let cells = [Some(mesh.owner[f] as usize), usize::try_from(mesh.neighbour[f]).ok()];
            for c in cells.into_iter().flatten().filter(|&c| c < n_cells) {
                for &v in face {
                    let y = mesh.points[v as usize][1];
                    extent[c] = [extent[c][0].min(y), extent[c][1].max(y)];
                }
            }
        }
        let height = extent.iter().map(|e| e[1] - e[0]).collect();
        match hexahedra(mesh, n_cells) {
            Some(hexahedra) => CellShapes { height, points: mesh.points.clone(), hexahedra },
            None => CellShapes { height, points: Vec::new(), hexahedra: Vec::new() },
        }
    }
}

/// What a file says about the run as a whole.
#[derive(Clone, Debug, PartialEq)]
pub struct RunInfo {
    pub sim_box: SimulationBox,
    /// gravitational acceleration (m/s^2)
    pub gravity: [f64; 3],
}

/// The vertices of each cell of `mesh` in XDMF's (and VTK's) hexahedron order, or None if a cell is not a
/// hexahedron (six quadrilaterals on eight vertices). Faces are oriented out of their owner (OpenFOAM's rule):
/// the first face of a cell, turned inward, is the bottom (0 1 2 3), and each bottom vertex's top partner (4..7)
/// is its neighbour along the edge that leaves the bottom face.
pub fn hexahedra(mesh: &PolyMesh, n_cells: usize) -> Option<Vec<[u32; 8]>> {
    let mut cell_faces: Vec<Vec<(usize, bool)>> = vec![Vec::new(); n_cells];
    for (f, &o) in mesh.owner.iter().enumerate() {
        cell_faces.get_mut(o as usize)?.push((f, true));
        if let Ok(n) = usize::try_from(mesh.neighbour[f]) {
            cell_faces.get_mut(n)?.push((f, false));
        }
    }
    let mut out = Vec::with_capacity(n_cells);
    for faces in &cell_faces {
        if faces.len() != 6 || faces.iter().any(|&(f, _)| mesh.faces[f].len() != 4) {
            return None;
        }
        let (f0, owned) = faces[0];
        let mut bottom: Vec<u32> = mesh.faces[f0].clone();
        if owned {
            bottom.reverse(); // inward: its right-hand normal points into the cell, toward the top
        }
        let mut hex = [0u32; 8];
        hex[..4].copy_from_slice(&bottom);
        for k in 0..4 {
            let a = bottom[k];
            let partner = faces[1..].iter().find_map(|&(f, _)| {
                let face = &mesh.faces[f];
                let i = face.iter().position(|&v| v == a)?;
                [face[(i + 1) % 4], face[(i + 3) % 4]].into_iter().find(|v| !bottom.contains(v))
            })?;
            hex[4 + k] = partner;
        }
        let mut unique = hex.to_vec();
        unique.sort_unstable();
        unique.dedup();
        if unique.len() != 8 {
            return None;
        }
        out.push(hex);
    }
    Some(out)
}

fn h5err(path: &Path, object: impl Into<String>) -> impl FnOnce(hdf5::Error) -> BridgeError + '_ {
    let object = object.into();
    move |e| BridgeError::Hdf5 { path: path.to_path_buf(), object, message: e.to_string() }
}

fn flat3(v: &[[f64; 3]]) -> Vec<f64> {
    v.iter().flatten().copied().collect()
}

/// A snapshot file being written.
pub struct SnapshotWriter {
    path: PathBuf,
    file: hdf5::File,
    /// what each snapshot written holds, for the XDMF sidecar
    written: Vec<SnapshotEntry>,
    /// cells, points and whether the cells are hexahedra, once the mesh is written
    mesh: Option<(usize, usize, bool)>,
}

#[derive(Clone, Debug, PartialEq)]
struct SnapshotEntry {
    time: f64,
    particles: usize,
    fluid: bool,
}

fn snapshot_group(index: usize) -> String {
    format!("snapshots/{index:06}")
}

impl SnapshotWriter {
    /// Create (truncate) `path` and write the run's attributes.
    pub fn create(path: &Path, info: &RunInfo) -> Result<Self> {
        if let Some(dir) = path.parent() {
            std::fs::create_dir_all(dir).map_err(BridgeError::io(format!("create {}", dir.display())))?;
        }
        let file = hdf5::File::create(path).map_err(h5err(path, "create"))?;
        let attr = |name: &str, v: &[f64]| -> Result<()> {
            file.new_attr::<f64>().shape(v.len()).create(name).and_then(|a| a.write(v)).map_err(h5err(path, name))
        };
        attr("box_lo", &info.sim_box.lo)?;
        attr("box_hi", &info.sim_box.hi)?;
        attr("gravity", &info.gravity)?;
        let periodic: Vec<i32> = info.sim_box.periodic.iter().map(|&p| i32::from(p)).collect();
        file.new_attr::<i32>()
            .shape(3)
            .create("periodic")
            .and_then(|a| a.write(&periodic))
            .map_err(h5err(path, "periodic"))?;
        let format: hdf5::types::VarLenUnicode = FORMAT.parse().expect("ASCII");
        file.new_attr::<hdf5::types::VarLenUnicode>()
            .create("format")
            .and_then(|a| a.write_scalar(&format))
            .map_err(h5err(path, "format"))?;
        file.create_group("snapshots").map_err(h5err(path, "/snapshots"))?;
        Ok(SnapshotWriter { path: path.to_path_buf(), file, written: Vec::new(), mesh: None })
    }

    pub fn path(&self) -> &Path {
        &self.path
    }

    fn dataset<T: hdf5::H5Type>(&self, group: &hdf5::Group, name: &str, data: &[T], cols: usize) -> Result<()> {
        let rows = data.len().checked_div(cols).unwrap_or(data.len());
        let object = format!("{}/{name}", group.name());
        let builder = group.new_dataset::<T>();
        let builder = if rows > 0 {
            let chunk_rows = rows.min(CHUNK_ROWS);
            if cols == 0 { builder.chunk(chunk_rows) } else { builder.chunk((chunk_rows, cols)) }.deflate(DEFLATE_LEVEL)
        } else {
            builder
        };
        let ds = if cols == 0 { builder.shape(rows) } else { builder.shape((rows, cols)) }
            .create(name)
            .map_err(h5err(&self.path, &object))?;
        if rows > 0 {
            ds.write_raw(data).map_err(h5err(&self.path, &object))?;
        }
        Ok(())
    }

    /// Write the fluid mesh (once, before the first snapshot with fluid fields).
    pub fn write_mesh(&mut self, mesh: &FluidMesh) -> Result<()> {
        let g = self.file.create_group("mesh").map_err(h5err(&self.path, "/mesh"))?;
        self.dataset(&g, "centre", &flat3(&mesh.centre), 3)?;
        self.dataset(&g, "volume", &mesh.volume, 0)?;
        self.dataset(&g, "height", &mesh.height, 0)?;
        let hex = !mesh.hexahedra.is_empty();
        if hex {
            self.dataset(&g, "points", &flat3(&mesh.points), 3)?;
            let cells: Vec<u32> = mesh.hexahedra.iter().flatten().copied().collect();
            self.dataset(&g, "hexahedra", &cells, 8)?;
        }
        self.mesh = Some((mesh.centre.len(), mesh.points.len(), hex));
        Ok(())
    }

    /// Write one snapshot: the particles, and the fluid fields and the contacts when given. Flushes the file and
    /// rewrites the XDMF sidecar.
    pub fn write(
        &mut self,
        time: f64,
        step: u64,
        particles: &ParticleSnapshot,
        fluid: Option<&FluidSnapshot>,
        contacts: Option<&Contacts>,
    ) -> Result<()> {
        let index = self.written.len();
        let name = snapshot_group(index);
        let g = self.file.create_group(&name).map_err(h5err(&self.path, &name))?;
        g.new_attr::<f64>().create("time").and_then(|a| a.write_scalar(&time)).map_err(h5err(&self.path, &name))?;
        g.new_attr::<u64>().create("step").and_then(|a| a.write_scalar(&step)).map_err(h5err(&self.path, &name))?;
        let pg = g.create_group("particles").map_err(h5err(&self.path, &name))?;
        self.dataset(&pg, "tag", &particles.tag, 0)?;
        self.dataset(&pg, "type", &particles.kind, 0)?;
        self.dataset(&pg, "d", &particles.d, 0)?;
        self.dataset(&pg, "density", &particles.density, 0)?;
        self.dataset(&pg, "x", &flat3(&particles.x), 3)?;
        self.dataset(&pg, "v", &flat3(&particles.v), 3)?;
        self.dataset(&pg, "fluid_force", &flat3(&particles.fluid_force), 3)?;
        self.dataset(&pg, "contacts", &particles.contacts, 0)?;
        if let Some(f) = fluid {
            let cells = self.mesh.map(|m| m.0);
            if cells != Some(f.eps_s.len()) {
                return Err(BridgeError::usage(format!(
                    "snapshot at t = {time}: {} fluid cells, but the file's mesh has {cells:?}",
                    f.eps_s.len()
                )));
            }
            let fg = g.create_group("fluid").map_err(h5err(&self.path, &name))?;
            self.dataset(&fg, "eps_s", &f.eps_s, 0)?;
            self.dataset(&fg, "U", &flat3(&f.u), 3)?;
            self.dataset(&fg, "Us", &flat3(&f.u_s), 3)?;
            self.dataset(&fg, "p", &f.p, 0)?;
        }
        if let Some(c) = contacts {
            let cg = g.create_group("contacts").map_err(h5err(&self.path, &name))?;
            let ids: Vec<i32> = c.ids.iter().flatten().copied().collect();
            self.dataset(&cg, "ids", &ids, 2)?;
            self.dataset(&cg, "normal_force", &flat3(&c.normal_force), 3)?;
            self.dataset(&cg, "tangential_force", &flat3(&c.tangential_force), 3)?;
            self.dataset(&cg, "branch", &flat3(&c.branch), 3)?;
        }
        self.file.flush().map_err(h5err(&self.path, "flush"))?;
        self.written.push(SnapshotEntry { time, particles: particles.len(), fluid: fluid.is_some() });
        self.write_xdmf()
    }

    /// The XDMF sidecar beside the file (same name, `.xmf`): a temporal collection of the particles as points
    /// with their attributes, and of the fluid cells (hexahedra, or their centres as points).
    fn write_xdmf(&self) -> Result<()> {
        let h5 = self.path.file_name().map(|n| n.to_string_lossy().into_owned()).unwrap_or_default();
        let mut x = String::new();
        let item = |x: &mut String, dims: &str, ty: &str, prec: u8, path: &str| {
            let _ = writeln!(
                x,
                "        <DataItem Dimensions=\"{dims}\" NumberType=\"{ty}\" Precision=\"{prec}\" Format=\"HDF\">{h5}:{path}</DataItem>"
            );
        };
        x.push_str("<?xml version=\"1.0\" ?>\n<Xdmf Version=\"3.0\">\n  <Domain>\n");
        x.push_str("    <Grid Name=\"particles\" GridType=\"Collection\" CollectionType=\"Temporal\">\n");
        for (k, e) in self.written.iter().enumerate() {
            let g = format!("/{}/particles", snapshot_group(k));
            let n = e.particles;
            let _ = writeln!(
                x,
                "     <Grid Name=\"particles {k}\" GridType=\"Uniform\">\n      <Time Value=\"{:e}\"/>",
                e.time
            );
            let _ = writeln!(
                x,
                "      <Topology TopologyType=\"Polyvertex\" NumberOfElements=\"{n}\" NodesPerElement=\"1\"/>"
            );
            x.push_str("      <Geometry GeometryType=\"XYZ\">\n");
            item(&mut x, &format!("{n} 3"), "Float", 8, &format!("{g}/x"));
            x.push_str("      </Geometry>\n");
            for (name, cols, ty, prec) in [
                ("tag", 0, "Int", 4),
                ("type", 0, "Int", 4),
                ("d", 0, "Float", 8),
                ("v", 3, "Float", 8),
                ("fluid_force", 3, "Float", 8),
                ("contacts", 0, "Int", 4),
            ] {
                let (kind, dims) = if cols == 3 { ("Vector", format!("{n} 3")) } else { ("Scalar", n.to_string()) };
                let _ = writeln!(x, "      <Attribute Name=\"{name}\" AttributeType=\"{kind}\" Center=\"Node\">");
                item(&mut x, &dims, ty, prec, &format!("{g}/{name}"));
                x.push_str("      </Attribute>\n");
            }
            x.push_str("     </Grid>\n");
        }
        x.push_str("    </Grid>\n");
        if let Some((cells, points, hex)) = self.mesh {
            x.push_str("    <Grid Name=\"fluid\" GridType=\"Collection\" CollectionType=\"Temporal\">\n");
            for (k, e) in self.written.iter().enumerate().filter(|(_, e)| e.fluid) {
                let g = format!("/{}/fluid", snapshot_group(k));
                let _ = writeln!(
                    x,
                    "     <Grid Name=\"fluid {k}\" GridType=\"Uniform\">\n      <Time Value=\"{:e}\"/>",
                    e.time
                );
                let center = if hex {
                    let _ = writeln!(x, "      <Topology TopologyType=\"Hexahedron\" NumberOfElements=\"{cells}\">");
                    item(&mut x, &format!("{cells} 8"), "UInt", 4, "/mesh/hexahedra");
                    x.push_str("      </Topology>\n      <Geometry GeometryType=\"XYZ\">\n");
                    item(&mut x, &format!("{points} 3"), "Float", 8, "/mesh/points");
                    "Cell"
                } else {
                    let _ = writeln!(x, "      <Topology TopologyType=\"Polyvertex\" NumberOfElements=\"{cells}\" NodesPerElement=\"1\"/>");
                    x.push_str("      <Geometry GeometryType=\"XYZ\">\n");
                    item(&mut x, &format!("{cells} 3"), "Float", 8, "/mesh/centre");
                    "Node"
                };
                x.push_str("      </Geometry>\n");
                for (name, cols) in [("eps_s", 0), ("U", 3), ("Us", 3), ("p", 0)] {
                    let (kind, dims) =
                        if cols == 3 { ("Vector", format!("{cells} 3")) } else { ("Scalar", cells.to_string()) };
                    let _ =
                        writeln!(x, "      <Attribute Name=\"{name}\" AttributeType=\"{kind}\" Center=\"{center}\">");
                    item(&mut x, &dims, "Float", 8, &format!("{g}/{name}"));
                    x.push_str("      </Attribute>\n");
                }
                x.push_str("     </Grid>\n");
            }
            x.push_str("    </Grid>\n");
        }
        x.push_str("  </Domain>\n</Xdmf>\n");
        let xmf = self.path.with_extension("xmf");
        std::fs::write(&xmf, x).map_err(BridgeError::io(format!("write {}", xmf.display())))
    }
}

/// A snapshot file opened for reading. Every failure names the file and the dataset.
pub struct SnapshotReader {
    path: PathBuf,
    file: hdf5::File,
    times: Vec<f64>,
}

impl SnapshotReader {
    pub fn open(path: &Path) -> Result<Self> {
        if !path.is_file() {
            return Err(BridgeError::File {
                what: "snapshot file".into(),
                path: path.into(),
                reason: "does not exist".into(),
            });
        }
        let file = hdf5::File::open(path).map_err(h5err(path, "open"))?;
        let format: hdf5::types::VarLenUnicode =
            file.attr("format").and_then(|a| a.read_scalar()).map_err(|_| BridgeError::Hdf5 {
                path: path.into(),
                object: "attribute 'format'".into(),
                message: format!("missing: not a sediFoamRs snapshot file (expected '{FORMAT}')"),
            })?;
        if format.as_str() != FORMAT {
            return Err(BridgeError::Hdf5 {
                path: path.into(),
                object: "attribute 'format'".into(),
                message: format!("is '{}', expected '{FORMAT}'", format.as_str()),
            });
        }
        let snapshots = file.group("snapshots").map_err(h5err(path, "/snapshots"))?;
        let n = snapshots.member_names().map_err(h5err(path, "/snapshots"))?.len();
        let mut times = Vec::with_capacity(n);
        for k in 0..n {
            let name = snapshot_group(k);
            let t: f64 = file
                .group(&name)
                .and_then(|g| g.attr("time"))
                .and_then(|a| a.read_scalar())
                .map_err(h5err(path, format!("/{name} attribute 'time'")))?;
            times.push(t);
        }
        Ok(SnapshotReader { path: path.into(), file, times })
    }

    pub fn path(&self) -> &Path {
        &self.path
    }

    /// The times of the snapshots (s), in file order.
    pub fn times(&self) -> &[f64] {
        &self.times
    }

    pub fn info(&self) -> Result<RunInfo> {
        let v3 = |name: &str| -> Result<[f64; 3]> {
            let v: Vec<f64> = self
                .file
                .attr(name)
                .and_then(|a| a.read_raw())
                .map_err(h5err(&self.path, format!("attribute '{name}'")))?;
            v.try_into().map_err(|_| BridgeError::Hdf5 {
                path: self.path.clone(),
                object: format!("attribute '{name}'"),
                message: "is not 3 numbers".into(),
            })
        };
        let periodic: Vec<i32> =
            self.file.attr("periodic").and_then(|a| a.read_raw()).map_err(h5err(&self.path, "attribute 'periodic'"))?;
        if periodic.len() != 3 {
            return Err(BridgeError::Hdf5 {
                path: self.path.clone(),
                object: "attribute 'periodic'".into(),
                message: "is not 3 flags".into(),
            });
        }
        Ok(RunInfo {
            sim_box: SimulationBox {
                lo: v3("box_lo")?,
                hi: v3("box_hi")?,
                periodic: [periodic[0] != 0, periodic[1] != 0, periodic[2] != 0],
            },
            gravity: v3("gravity")?,
        })
    }

    fn group(&self, index: usize, sub: &str) -> Result<Option<hdf5::Group>> {
        if index >= self.times.len() {
            return Err(BridgeError::Hdf5 {
                path: self.path.clone(),
                object: format!("snapshot {index}"),
                message: format!("does not exist: the file has {} snapshots", self.times.len()),
            });
        }
        let name = format!("{}/{sub}", snapshot_group(index));
        Ok(self.file.group(&name).ok())
    }

    fn read<T: hdf5::H5Type + Copy>(
        &self,
        g: &hdf5::Group,
        name: &str,
        cols: usize,
        rows: Option<usize>,
    ) -> Result<Vec<T>> {
        let object = format!("{}/{name}", g.name());
        let ds = g.dataset(name).map_err(|_| BridgeError::Hdf5 {
            path: self.path.clone(),
            object: object.clone(),
            message: "missing dataset".into(),
        })?;
        let shape = ds.shape();
        let ok_shape = match cols {
            0 => shape.len() == 1,
            c => shape.len() == 2 && shape[1] == c,
        } && rows.is_none_or(|r| shape[0] == r);
        if !ok_shape {
            return Err(BridgeError::Hdf5 {
                path: self.path.clone(),
                object,
                message: format!(
                    "has shape {shape:?}, expected ({}{})",
                    rows.map_or("n".into(), |r| r.to_string()),
                    if cols > 0 { format!(", {cols}") } else { String::new() }
                ),
            });
        }
        ds.read_raw::<T>().map_err(h5err(&self.path, object))
    }

    fn read3(&self, g: &hdf5::Group, name: &str, rows: usize) -> Result<Vec<[f64; 3]>> {
        Ok(self.read::<f64>(g, name, 3, Some(rows))?.chunks_exact(3).map(|c| [c[0], c[1], c[2]]).collect())
    }

    /// The particles of snapshot `index`.
    pub fn particles(&self, index: usize) -> Result<ParticleSnapshot> {
        let g = self.group(index, "particles")?.ok_or_else(|| BridgeError::Hdf5 {
            path: self.path.clone(),
            object: format!("/{}/particles", snapshot_group(index)),
            message: "missing group".into(),
        })?;
        let tag: Vec<i32> = self.read(&g, "tag", 0, None)?;
        let n = Some(tag.len());
        Ok(ParticleSnapshot {
            kind: self.read(&g, "type", 0, n)?,
            d: self.read(&g, "d", 0, n)?,
            density: self.read(&g, "density", 0, n)?,
            x: self.read3(&g, "x", tag.len())?,
            v: self.read3(&g, "v", tag.len())?,
            fluid_force: self.read3(&g, "fluid_force", tag.len())?,
            contacts: self.read(&g, "contacts", 0, n)?,
            tag,
        })
    }

    /// The contacts of snapshot `index`, if written then.
    pub fn contacts(&self, index: usize) -> Result<Option<Contacts>> {
        let Some(g) = self.group(index, "contacts")? else { return Ok(None) };
        let ids: Vec<i32> = self.read(&g, "ids", 2, None)?;
        let m = ids.len() / 2;
        Ok(Some(Contacts {
            ids: ids.chunks_exact(2).map(|c| [c[0], c[1]]).collect(),
            normal_force: self.read3(&g, "normal_force", m)?,
            tangential_force: self.read3(&g, "tangential_force", m)?,
            branch: self.read3(&g, "branch", m)?,
        }))
    }

    /// The fluid mesh's cell centres, volumes and heights (not its vertices), if the run had a fluid.
    pub fn mesh(&self) -> Result<Option<FluidMesh>> {
        let Ok(g) = self.file.group("mesh") else { return Ok(None) };
        let volume: Vec<f64> = self.read(&g, "volume", 0, None)?;
        Ok(Some(FluidMesh {
            centre: self.read3(&g, "centre", volume.len())?,
            height: self.read(&g, "height", 0, Some(volume.len()))?,
            volume,
            points: Vec::new(),
            hexahedra: Vec::new(),
        }))
    }

    /// The fluid fields of snapshot `index`, if written then (`cells` from [`SnapshotReader::mesh`]).
    pub fn fluid(&self, index: usize, cells: usize) -> Result<Option<FluidSnapshot>> {
        let Some(g) = self.group(index, "fluid")? else { return Ok(None) };
        Ok(Some(FluidSnapshot {
            eps_s: self.read(&g, "eps_s", 0, Some(cells))?,
            u: self.read3(&g, "U", cells)?,
            u_s: self.read3(&g, "Us", cells)?,
            p: self.read(&g, "p", 0, Some(cells))?,
        }))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn unit_cube() -> PolyMesh {
        // One hexahedron, points of the unit cube, faces oriented outward (OpenFOAM's rule for boundary faces).
        let points = (0..8).map(|i| [(i & 1) as f64, ((i >> 1) & 1) as f64, ((i >> 2) & 1) as f64]).collect();
        let faces = vec![
            vec![0, 2, 3, 1],
            vec![4, 5, 7, 6],
            vec![0, 1, 5, 4],
            vec![2, 6, 7, 3],
            vec![0, 4, 6, 2],
            vec![1, 3, 7, 5],
        ];
        PolyMesh { points, faces, owner: vec![0; 6], neighbour: vec![-1; 6] }
    }

    #[test]
    fn hexahedron_order_has_positive_volume_and_top_above_bottom() {
        let mesh = unit_cube();
        let hex = hexahedra(&mesh, 1).expect("a hexahedron")[0];
        let p = |i: usize| mesh.points[hex[i] as usize];
        // VTK: the bottom quad's right-hand normal points toward the top face, and vertex 4+k is above k.
        let (a, b, d) = (p(0), p(1), p(3));
        let n = crate::geom::cross(crate::geom::sub(b, a), crate::geom::sub(d, a));
        let up = crate::geom::sub(p(4), a);
        assert!(crate::geom::dot(n, up) > 0.0, "bottom normal {n:?} does not point to the top {up:?}");
        for k in 0..4 {
            let e = crate::geom::sub(p(4 + k), p(k));
            assert!((crate::geom::dot(e, e) - 1.0).abs() < 1e-12, "edge {k} is not a cube edge");
        }
    }

    #[test]
    fn a_prism_is_not_a_hexahedron() {
        let mut mesh = unit_cube();
        mesh.faces[0] = vec![0, 2, 3];
        assert!(hexahedra(&mesh, 1).is_none());
    }

    #[test]
    fn snapshot_round_trips_and_names_missing_data() {
        let dir = std::env::temp_dir().join(format!("sedi-snapshot-test-{}", std::process::id()));
        let path = dir.join("run.h5");
        let info = RunInfo {
            sim_box: SimulationBox { lo: [0.0; 3], hi: [1.0, 2.0, 3.0], periodic: [true, false, true] },
            gravity: [0.0, -9.81, 0.0],
        };
        let p = ParticleSnapshot {
            tag: vec![1, 2],
            kind: vec![1, 2],
            d: vec![1e-3, 2e-3],
            density: vec![2650.0; 2],
            x: vec![[0.1, 0.2, 0.3], [0.4, 0.5, 0.6]],
            v: vec![[1.0, 0.0, 0.0], [0.0, 1.0, 0.0]],
            fluid_force: vec![[0.0; 3]; 2],
            contacts: vec![1, 1],
        };
        let c = Contacts {
            ids: vec![[2, 1]],
            normal_force: vec![[0.0, 1.0, 0.0]],
            tangential_force: vec![[0.0; 3]],
            branch: vec![[0.3, 0.3, 0.3]],
        };
        let mut w = SnapshotWriter::create(&path, &info).unwrap();
        w.write(0.5, 10, &p, None, Some(&c)).unwrap();
        w.write(1.0, 20, &p, None, None).unwrap();
        drop(w);
        let r = SnapshotReader::open(&path).unwrap();
        assert_eq!(r.times(), &[0.5, 1.0]);
        assert_eq!(r.info().unwrap(), info);
        assert_eq!(r.particles(1).unwrap(), p);
        assert_eq!(r.contacts(0).unwrap(), Some(c));
        assert_eq!(r.contacts(1).unwrap(), None);
        assert!(r.mesh().unwrap().is_none());
        let msg = r.particles(2).unwrap_err().to_string();
        assert!(msg.contains("snapshot 2") && msg.contains("has 2 snapshots"), "{msg}");
        let xmf = std::fs::read_to_string(path.with_extension("xmf")).unwrap();
        assert!(xmf.contains("run.h5:/snapshots/000001/particles/x"), "{xmf}");
        std::fs::remove_dir_all(dir).ok();
    }
}
