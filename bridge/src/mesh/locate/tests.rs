use super::*;
use crate::testing::uniform;
use std::collections::HashMap;

/// A mesh from cells given as vertex lists and their faces (vertex loops oriented out of the cell): faces shared
/// by two cells are matched by their vertex sets, the first cell to list a face owning it.
fn from_cells(points: Vec<[f64; 3]>, cells: &[Vec<Vec<u32>>]) -> PolyMesh {
    let mut index: HashMap<Vec<u32>, usize> = HashMap::new();
    let mut mesh = PolyMesh { points, faces: vec![], owner: vec![], neighbour: vec![] };
    for (c, faces) in cells.iter().enumerate() {
        for f in faces {
            let mut key = f.clone();
            key.sort_unstable();
            match index.get(&key) {
                Some(&k) => mesh.neighbour[k] = c as i32,
                None => {
                    index.insert(key, mesh.faces.len());
                    mesh.faces.push(f.clone());
                    mesh.owner.push(c as u32);
                    mesh.neighbour.push(-1);
                }
            }
        }
    }
    mesh
}

fn grid_points(n: [usize; 3], map: impl Fn([f64; 3]) -> [f64; 3]) -> Vec<[f64; 3]> {
    let mut pts = Vec::new();
    for k in 0..=n[2] {
        for j in 0..=n[1] {
            for i in 0..=n[0] {
                pts.push(map([i as f64 / n[0] as f64, j as f64 / n[1] as f64, k as f64 / n[2] as f64]));
            }
        }
    }
    pts
}

/// The 8 corner vertices of grid cell (i, j, k) in OpenFOAM's hex order.
fn hex_vertices(n: [usize; 3], i: usize, j: usize, k: usize) -> [u32; 8] {
    let v = |a: usize, b: usize, c: usize| (a + (n[0] + 1) * (b + (n[1] + 1) * c)) as u32;
    [
        v(i, j, k),
        v(i + 1, j, k),
        v(i + 1, j + 1, k),
        v(i, j + 1, k),
        v(i, j, k + 1),
        v(i + 1, j, k + 1),
        v(i + 1, j + 1, k + 1),
        v(i, j + 1, k + 1),
    ]
}

/// A hex mesh graded in y (cells shrinking toward y = 0) and sheared (non-orthogonal); its faces stay planar.
/// Returns the mesh and each cell's vertices.
fn graded_sheared_hex_mesh(n: [usize; 3]) -> (PolyMesh, Vec<Vec<u32>>) {
    let points = grid_points(n, |[x, y, z]| {
        let y = 2.0 * y.powf(1.6);
        let x = 3.0 * x;
        [x + 0.4 * y, y, 1.5 * z + 0.25 * x]
    });
    let mut cells = Vec::new();
    let mut vertices = Vec::new();
    for k in 0..n[2] {
        for j in 0..n[1] {
            for i in 0..n[0] {
                let h = hex_vertices(n, i, j, k);
                let f = |a: [usize; 4]| a.iter().map(|&x| h[x]).collect::<Vec<u32>>();
                cells.push(vec![
                    f([0, 4, 7, 3]),
                    f([1, 2, 6, 5]),
                    f([0, 1, 5, 4]),
                    f([3, 7, 6, 2]),
                    f([0, 3, 2, 1]),
                    f([4, 5, 6, 7]),
                ]);
                vertices.push(h.to_vec());
            }
        }
    }
    (from_cells(points, &cells), vertices)
}

/// A tet mesh: a grid with jittered interior vertices, each cube split into six tets along its main diagonal.
fn jittered_tet_mesh(n: usize) -> (PolyMesh, Vec<Vec<u32>>) {
    let mut rnd = uniform(11);
    let h = 1.0 / n as f64;
    let points: Vec<[f64; 3]> = grid_points([n; 3], |p| p)
        .into_iter()
        .map(|p| p.map(|c| if c > 1e-9 && c < 1.0 - 1e-9 { c + 0.3 * h * (rnd() - 0.5) } else { c }))
        .collect();
    let mut cells = Vec::new();
    let mut vertices = Vec::new();
    for k in 0..n {
        for j in 0..n {
            for i in 0..n {
                let h = hex_vertices([n; 3], i, j, k);
                // corner of offset bits (x, y, z) in hex order
                let corner = |x: usize, y: usize, z: usize| h[[0, 1, 3, 2][x + 2 * y] + 4 * z];
                let unit = [[1, 0, 0], [0, 1, 0], [0, 0, 1]];
                for perm in [[0, 1, 2], [0, 2, 1], [1, 0, 2], [1, 2, 0], [2, 0, 1], [2, 1, 0]] {
                    let mut at = [0usize; 3];
                    let mut tet = vec![corner(0, 0, 0)];
                    for &axis in &perm[..2] {
                        for d in 0..3 {
                            at[d] += unit[axis][d];
                        }
                        tet.push(corner(at[0], at[1], at[2]));
                    }
                    tet.push(corner(1, 1, 1));
                    let mut faces = Vec::new();
                    for skip in 0..4 {
                        let mut f: Vec<u32> = (0..4).filter(|&q| q != skip).map(|q| tet[q]).collect();
                        let p = |v: u32| Vector3::from(points[v as usize]);
                        let normal = (p(f[1]) - p(f[0])).cross(&(p(f[2]) - p(f[0])));
                        if normal.dot(&(p(tet[skip]) - p(f[0]))) > 0.0 {
                            f.swap(1, 2);
                        }
                        faces.push(f);
                    }
                    cells.push(faces);
                    vertices.push(tet);
                }
            }
        }
    }
    (from_cells(points, &cells), vertices)
}

/// A random point strictly inside the convex hull of the cell's vertices.
fn point_in(mesh: &PolyMesh, cell_vertices: &[u32], rnd: &mut impl FnMut() -> f64) -> [f64; 3] {
    let w: Vec<f64> = cell_vertices.iter().map(|_| 0.05 + rnd()).collect();
    let total: f64 = w.iter().sum();
    let mut p = [0.0; 3];
    for (v, wi) in cell_vertices.iter().zip(&w) {
        for d in 0..3 {
            p[d] += wi / total * mesh.points[*v as usize][d];
        }
    }
    p
}

fn check_location(mesh: &PolyMesh, vertices: &[Vec<u32>], seed: u64) {
    let locator = CellLocator::new(mesh).unwrap();
    let n = locator.n_cells() as u32;
    assert_eq!(n as usize, vertices.len());
    let mut rnd = uniform(seed);
    for _ in 0..3000 {
        let cell = (rnd() * n as f64) as u32;
        let p = point_in(mesh, &vertices[cell as usize], &mut rnd);
        assert!(locator.contains(cell, p));
        assert_eq!(locator.locate(p, None), Some(cell), "no hint, point {p:?}");
        let far = (rnd() * n as f64) as u32;
        assert_eq!(locator.locate(p, Some(far)), Some(cell), "walk from cell {far} to {p:?}");
        assert_eq!(locator.locate(p, Some(cell)), Some(cell));
    }
}

#[test]
fn locates_points_on_a_graded_non_orthogonal_hex_mesh() {
    let (mesh, vertices) = graded_sheared_hex_mesh([10, 12, 8]);
    check_location(&mesh, &vertices, 5);
}

#[test]
fn locates_points_on_a_tet_mesh() {
    let (mesh, vertices) = jittered_tet_mesh(6);
    assert_eq!(vertices.len(), 6 * 216);
    check_location(&mesh, &vertices, 6);
}

#[test]
fn points_outside_the_mesh_have_no_cell() {
    let (mesh, _) = graded_sheared_hex_mesh([6, 6, 6]);
    let locator = CellLocator::new(&mesh).unwrap();
    // Outside the bounding box, and inside it but beyond the sheared side x = 0.4 y.
    for p in [[10.0, 1.0, 1.0], [-1.0, -1.0, -1.0], [0.1, 1.8, 0.5]] {
        assert_eq!(locator.locate(p, None), None, "{p:?}");
        assert_eq!(locator.locate(p, Some(0)), None, "{p:?}");
    }
}

#[test]
fn kd_tree_finds_the_nearest_point() {
    let mut rnd = uniform(9);
    let pts: Vec<[f64; 3]> = (0..500).map(|_| [rnd(), 2.0 * rnd(), 0.5 * rnd()]).collect();
    let tree = KdTree::new(pts.clone());
    for _ in 0..500 {
        let q = [1.2 * rnd() - 0.1, 2.2 * rnd() - 0.1, 0.6 * rnd() - 0.05];
        let d2 = |p: &[f64; 3]| (Vector3::from(*p) - Vector3::from(q)).norm_squared();
        let brute = (0..pts.len()).min_by(|&a, &b| d2(&pts[a]).total_cmp(&d2(&pts[b]))).unwrap();
        let got = tree.nearest(q).unwrap() as usize;
        assert_eq!(d2(&pts[got]), d2(&pts[brute]));
    }
}

#[test]
fn bad_meshes_are_named() {
    let (mut mesh, _) = graded_sheared_hex_mesh([2, 2, 2]);
    mesh.points[4] = [f64::NAN, 0.0, 0.0];
    let e = CellLocator::new(&mesh).err().unwrap().to_string();
    assert!(e.starts_with("mesh: point 4 is [NaN"), "{e}");
}

/// A point on a face, an edge or a vertex shared by several cells belongs to the lowest-numbered of them, found
/// from any hint or none (the hexagonal beds put grains exactly on cell faces; a restarted run, which has no
/// hints, must locate them as the uninterrupted run did).
#[test]
fn points_on_shared_faces_edges_and_vertices_go_to_the_lowest_cell() {
    let n = [4, 5, 3];
    let (mesh, vertices) = graded_sheared_hex_mesh(n);
    let locator = CellLocator::new(&mesh).unwrap();
    let cell = |i: usize, j: usize, k: usize| (i + n[0] * (j + n[1] * k)) as u32;
    let centre = |c: u32, corners: &[usize]| -> [f64; 3] {
        let v = &vertices[c as usize];
        let mut x = [0.0; 3];
        for &a in corners {
            for d in 0..3 {
                x[d] += mesh.points[v[a] as usize][d] / corners.len() as f64;
            }
        }
        x
    };
    // the centre of cell (1,2,1)'s +x face; the middle of its +x+y edge; its +x+y+z vertex
    let c = cell(1, 2, 1);
    let cases = [
        (centre(c, &[1, 2, 6, 5]), vec![c, cell(2, 2, 1)]),
        (centre(c, &[2, 6]), vec![c, cell(2, 2, 1), cell(1, 3, 1), cell(2, 3, 1)]),
        (centre(c, &[6]), (0..8).map(|b| cell(1 + (b & 1), 2 + ((b >> 1) & 1), 1 + (b >> 2))).collect()),
    ];
    for (p, holders) in cases {
        let lowest = *holders.iter().min().unwrap();
        assert!(holders.iter().all(|&h| locator.contains(h, p)), "{p:?} is on the faces of {holders:?}");
        assert_eq!(locator.locate(p, None), Some(lowest));
        for h in 0..locator.n_cells() as u32 {
            assert_eq!(locator.locate(p, Some(h)), Some(lowest), "from cell {h}");
        }
    }
}
