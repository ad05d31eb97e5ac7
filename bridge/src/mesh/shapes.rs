//! The shapes of one rank's cells that the snapshot file needs beyond the mesh graph.

use super::PolyMesh;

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
        let p = |i: usize| crate::geom::Vector3::from(mesh.points[hex[i] as usize]);
        // VTK: the bottom quad's right-hand normal points toward the top face, and vertex 4+k is above k.
        let (a, b, d) = (p(0), p(1), p(3));
        let n = (b - a).cross(&(d - a));
        let up = p(4) - a;
        assert!(n.dot(&up) > 0.0, "bottom normal {n:?} does not point to the top {up:?}");
        for k in 0..4 {
            let e = p(4 + k) - p(k);
            assert!((e.norm_squared() - 1.0).abs() < 1e-12, "edge {k} is not a cube edge");
        }
    }

    #[test]
    fn a_prism_is_not_a_hexahedron() {
        let mut mesh = unit_cube();
        mesh.faces[0] = vec![0, 2, 3];
        assert!(hexahedra(&mesh, 1).is_none());
    }
}
