//! Writing a snapshot file, and its XDMF sidecar.

use super::*;
use crate::error::Result;
use std::fmt::Write as _;
use std::path::PathBuf;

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

impl SnapshotWriter {
    /// Create (truncate) `path` and write the run's attributes.
    pub fn create(path: &Path, info: &RunInfo) -> Result<Self> {
        if let Some(dir) = path.parent() {
            std::fs::create_dir_all(dir).map_err(BridgeError::io(format!("create {}", dir.display())))?;
        }
        let _lock = SnapshotLock::exclusive(path)?;
        if crate::io::keep_earlier(path)?.is_some() {
            crate::io::keep_earlier(&path.with_extension("xmf"))?;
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
        file.flush().map_err(h5err(path, "flush"))?;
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
        let _lock = SnapshotLock::exclusive(&self.path)?;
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
        self.file.flush().map_err(h5err(&self.path, "flush"))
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
        let _lock = SnapshotLock::exclusive(&self.path)?;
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
