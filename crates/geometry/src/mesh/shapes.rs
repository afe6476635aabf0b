//! Generated closed, outward-oriented shapes (tests and examples need no files).

use super::TriMesh;
use glam::DVec3;

impl TriMesh {
    /// The axis-aligned box `[lo, hi]`: 8 vertices, 12 outward triangles (two per face).
    ///
    /// Vertex `k` is the corner whose coordinate on axis `a` is `hi` if bit `a` of `k` is set,
    /// `lo` otherwise. Each face is split along the diagonal through its corners with the
    /// lowest and the highest index.
    pub fn cube(lo: DVec3, hi: DVec3) -> TriMesh {
        crate::polytopes::cuboid(lo, hi)
    }

    /// The octahedron of centre `c` and radius `r`: vertices `c + r d` for
    /// `d = +x, -x, +y, -y, +z, -z` in that order, 8 outward triangles (the fuzz target's
    /// octahedron, so that its crash cases can be written as tests).
    pub fn octahedron(c: DVec3, r: f64) -> TriMesh {
        let dirs = [
            DVec3::X,
            -DVec3::X,
            DVec3::Y,
            -DVec3::Y,
            DVec3::Z,
            -DVec3::Z,
        ];
        TriMesh {
            vertices: dirs.iter().map(|&d| c + d * r).collect(),
            triangles: vec![
                [0, 2, 4],
                [2, 0, 5],
                [2, 1, 4],
                [1, 2, 5],
                [1, 3, 4],
                [3, 1, 5],
                [3, 0, 4],
                [0, 3, 5],
            ],
        }
    }

    /// The surfaces of `parts` as one mesh: vertices appended in order, each part's triangles
    /// offset to its vertices. Two overlapping closed meshes give one closed surface that
    /// intersects itself (what linear blend skinning makes of a bent limb).
    pub fn concat(parts: &[&TriMesh]) -> TriMesh {
        let mut out = TriMesh {
            vertices: Vec::new(),
            triangles: Vec::new(),
        };
        for m in parts {
            let n = out.vertices.len() as u32;
            out.vertices.extend(&m.vertices);
            out.triangles
                .extend(m.triangles.iter().map(|t| t.map(|v| v + n)));
        }
        out
    }

    /// A geodesic sphere of radius `radius` centred at the origin: the regular icosahedron
    /// with each triangle split into four `subdivisions` times, vertices projected onto the
    /// sphere (`10 * 4^s + 2` vertices, `20 * 4^s` triangles, outward). Its volume tends to
    /// `4/3 pi r^3` from below, the error shrinking by about 4 per subdivision.
    pub fn icosphere(subdivisions: u32, radius: f64) -> TriMesh {
        crate::polytopes::icosphere(subdivisions, radius)
    }

    /// A torus around the z axis: tube centre circle of radius `major` in the plane `z = 0`,
    /// tube radius `minor`; `nu` segments around the axis and `nv` around the tube (each at
    /// least 3; smaller values are raised to 3). `nu * nv` vertices, `2 nu nv` outward
    /// triangles. Its volume tends to `2 pi^2 major minor^2`.
    pub fn torus(major: f64, minor: f64, nu: u32, nv: u32) -> TriMesh {
        let (nu, nv) = (nu.max(3), nv.max(3));
        let tau = std::f64::consts::TAU;
        let mut vertices = Vec::with_capacity((nu * nv) as usize);
        for i in 0..nu {
            let u = tau * f64::from(i) / f64::from(nu);
            for j in 0..nv {
                let v = tau * f64::from(j) / f64::from(nv);
                let rho = major + minor * v.cos();
                vertices.push(DVec3::new(rho * u.cos(), rho * u.sin(), minor * v.sin()));
            }
        }
        let id = |i: u32, j: u32| (i % nu) * nv + (j % nv);
        let mut triangles = Vec::with_capacity((2 * nu * nv) as usize);
        for i in 0..nu {
            for j in 0..nv {
                let (v00, v10, v11, v01) = (id(i, j), id(i + 1, j), id(i + 1, j + 1), id(i, j + 1));
                triangles.push([v00, v10, v11]);
                triangles.push([v00, v11, v01]);
            }
        }
        TriMesh {
            vertices,
            triangles,
        }
    }

    /// A non-convex closed polyhedron with exact coordinates: the L-shaped prism
    /// `([0,2] x [0,1] u [0,1] x [0,2]) x [0,1]` (12 vertices, 20 outward triangles, volume
    /// exactly 3). The reflex edge is the segment `x = y = 1`, `0 <= z <= 1`.
    pub fn l_shape() -> TriMesh {
        // The L outline, counter-clockwise in the xy plane; vertex 3 = (1, 1) is the reflex one.
        let outline = [
            [0.0, 0.0],
            [2.0, 0.0],
            [2.0, 1.0],
            [1.0, 1.0],
            [1.0, 2.0],
            [0.0, 2.0],
        ];
        let n = outline.len() as u32;
        let mut vertices = Vec::with_capacity(12);
        for z in [0.0, 1.0] {
            for [x, y] in outline {
                vertices.push(DVec3::new(x, y, z));
            }
        }
        let (b, t) = (|i: u32| i % n, |i: u32| n + i % n);
        let mut triangles = Vec::with_capacity(20);
        // Caps: the L is star-shaped from its reflex vertex 3: fan from there.
        for (i, j) in [(4, 5), (5, 0), (0, 1), (1, 2)] {
            triangles.push([t(3), t(i), t(j)]); // top, normal +z
            triangles.push([b(3), b(j), b(i)]); // bottom, normal -z
        }
        // Sides: edge i -> i+1 of the counter-clockwise outline has its outside on the right.
        for i in 0..n {
            triangles.push([b(i), b(i + 1), t(i + 1)]);
            triangles.push([b(i), t(i + 1), t(i)]);
        }
        TriMesh {
            vertices,
            triangles,
        }
    }
}
