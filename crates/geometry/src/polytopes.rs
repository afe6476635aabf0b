//! The polyhedra of thesis Table 3.1 built from their definitions, as closed outward-oriented
//! triangle meshes ([`Polytope`], the workspace's [`TriMesh`]); the sphere's G as the limit of
//! inscribed geodesic spheres is `regularity::polytopes::sphere_limit`.
//!
//! Nothing here is typed in from the table: vertices come from the classical coordinates
//! (cube corners, the cyclic permutations of `(0, ±1, ±φ)`, ...), faces from the combinatorics
//! (the dodecahedron as the dual of the icosahedron), and G from [`crate::Moments3`]. The
//! space-filling rows (cube, hexagonal prism, rhombic dodecahedron, truncated octahedron) are
//! also obtained as Voronoi cells of lattices by `voronoi-clip` (its test `table_3_1` and
//! `cargo xtask reproduce ch3`); the prism here is the cross-check.

use crate::{mesh_moments, Moments3, TriMesh};
use glam::DVec3;
use std::collections::HashMap;

/// A closed polyhedron as an outward-oriented triangle mesh (triangles counter-clockwise seen
/// from outside): the workspace's one triangle mesh type.
pub type Polytope = TriMesh;

impl TriMesh {
    /// Volume, first and second moments about the vertex centroid (a point inside, which keeps
    /// the cone sums well conditioned; see the crate's accuracy notes).
    pub fn moments(&self) -> Moments3 {
        let o = self.vertices.iter().copied().sum::<DVec3>() / self.vertices.len().max(1) as f64;
        mesh_moments(&self.vertices, &self.triangles, o)
    }

    /// `G(P)`, eq. (3.4) with m = 3.
    pub fn g(&self) -> f64 {
        self.moments().g()
    }

    /// Fan triangulation of the convex planar polygon `face` (indices into `vertices`, counter
    /// clockwise seen from outside).
    fn push_fan(&mut self, face: &[u32]) {
        for k in 1..face.len() - 1 {
            self.triangles.push([face[0], face[k], face[k + 1]]);
        }
    }

    /// Reorients every triangle so that its normal points away from `centre` (valid for a
    /// polytope star-shaped about `centre` whose triangles' planes miss `centre`).
    fn orient_outward(&mut self, centre: DVec3) {
        for t in &mut self.triangles {
            let [a, b, c] = t.map(|i| self.vertices[i as usize]);
            if (b - a).cross(c - a).dot(a - centre) < 0.0 {
                t.swap(1, 2);
            }
        }
    }
}

/// The regular tetrahedron with vertices `(1,1,1), (1,-1,-1), (-1,1,-1), (-1,-1,1)` (edge
/// `2 sqrt 2`).
pub fn tetrahedron() -> Polytope {
    let mut p = Polytope {
        vertices: [
            [1.0, 1.0, 1.0],
            [1.0, -1.0, -1.0],
            [-1.0, 1.0, -1.0],
            [-1.0, -1.0, 1.0],
        ]
        .map(DVec3::from_array)
        .to_vec(),
        triangles: vec![[0, 1, 2], [0, 1, 3], [0, 2, 3], [1, 2, 3]],
    };
    p.orient_outward(DVec3::ZERO);
    p
}

/// The box `[lo, hi]`: 8 vertices (vertex `k` has coordinate `hi` on axis `a` where bit `a`
/// of `k` is set), 12 triangles, each face split along the diagonal through its corners of
/// lowest and highest index.
pub fn cuboid(lo: DVec3, hi: DVec3) -> Polytope {
    let vertices = (0..8)
        .map(|k: u32| {
            DVec3::new(
                if k & 1 != 0 { hi.x } else { lo.x },
                if k & 2 != 0 { hi.y } else { lo.y },
                if k & 4 != 0 { hi.z } else { lo.z },
            )
        })
        .collect();
    let mut p = Polytope {
        vertices,
        triangles: Vec::with_capacity(12),
    };
    // faces counter-clockwise seen from outside
    for face in [
        [0, 4, 6, 2], // x = lo
        [1, 3, 7, 5], // x = hi
        [0, 1, 5, 4], // y = lo
        [2, 6, 7, 3], // y = hi
        [0, 2, 3, 1], // z = lo
        [4, 5, 7, 6], // z = hi
    ] {
        p.push_fan(&face);
    }
    p
}

/// The cube `[-1, 1]^3`.
pub fn cube() -> Polytope {
    cuboid(DVec3::splat(-1.0), DVec3::ONE)
}

/// The regular octahedron with vertices `±e_x, ±e_y, ±e_z`: one face per octant.
pub fn octahedron() -> Polytope {
    let mut p = Polytope {
        vertices: vec![
            DVec3::X,
            DVec3::NEG_X,
            DVec3::Y,
            DVec3::NEG_Y,
            DVec3::Z,
            DVec3::NEG_Z,
        ],
        triangles: Vec::new(),
    };
    for k in 0..8u32 {
        p.triangles
            .push([k & 1, 2 + (k >> 1 & 1), 4 + (k >> 2 & 1)]);
    }
    p.orient_outward(DVec3::ZERO);
    p
}

/// The regular icosahedron: vertices the cyclic permutations of `(0, ±1, ±φ)`, scaled onto
/// the unit sphere; faces the 20 triples of mutually adjacent vertices (adjacent: at the
/// edge length, the smallest distance between vertices).
pub fn icosahedron() -> Polytope {
    let phi = (1.0 + 5f64.sqrt()) / 2.0;
    let mut vertices = Vec::with_capacity(12);
    for axis in 0..3 {
        for (s, t) in [(-1.0, -1.0), (-1.0, 1.0), (1.0, -1.0), (1.0, 1.0)] {
            let mut v = [0.0; 3];
            v[(axis + 1) % 3] = s;
            v[(axis + 2) % 3] = t * phi;
            vertices.push(DVec3::from_array(v).normalize());
        }
    }
    // squared edge length of the unit icosahedron: 4 / (1 + φ^2) ≈ 1.106; the next distance
    // is φ^2 times larger (≈ 2.894): a threshold in between separates them with a wide margin
    let adjacent = |i: usize, j: usize| vertices[i].distance_squared(vertices[j]) < 2.0;
    let mut p = Polytope {
        vertices: vertices.clone(),
        triangles: Vec::with_capacity(20),
    };
    for i in 0..12 {
        for j in i + 1..12 {
            for k in j + 1..12 {
                if adjacent(i, j) && adjacent(j, k) && adjacent(i, k) {
                    p.triangles.push([i as u32, j as u32, k as u32]);
                }
            }
        }
    }
    debug_assert_eq!(p.triangles.len(), 20);
    p.orient_outward(DVec3::ZERO);
    p
}

/// The regular dodecahedron as the dual of [`icosahedron`]: one vertex at the centroid of
/// each icosahedron face, one pentagonal face around each icosahedron vertex (its five faces
/// in turn), fan-triangulated.
pub fn dodecahedron() -> Polytope {
    let ico = icosahedron();
    let vertices: Vec<DVec3> = ico
        .triangles
        .iter()
        .map(|t| t.iter().map(|&i| ico.vertices[i as usize]).sum::<DVec3>() / 3.0)
        .collect();
    // for each directed edge (a, b) of an outward triangle, the triangle: around vertex v the
    // triangle after (v, a, b) is the one holding the directed edge (v, b)
    let mut by_edge: HashMap<(u32, u32), u32> = HashMap::new();
    for (f, t) in ico.triangles.iter().enumerate() {
        for k in 0..3 {
            by_edge.insert((t[k], t[(k + 1) % 3]), f as u32);
        }
    }
    let mut p = Polytope {
        vertices,
        triangles: Vec::with_capacity(36),
    };
    for v in 0..ico.vertices.len() as u32 {
        let first = ico
            .triangles
            .iter()
            .position(|t| t.contains(&v))
            .expect("every icosahedron vertex is on a face") as u32;
        let mut ring = vec![first];
        let mut f = first;
        loop {
            let t = ico.triangles[f as usize];
            let k = t.iter().position(|&x| x == v).expect("face holds v");
            // the edge (v, b) leaving v in this face: the next face around v shares (b, v)
            let b = t[(k + 1) % 3];
            f = by_edge[&(b, v)];
            if f == first {
                break;
            }
            ring.push(f);
        }
        p.push_fan(&ring);
    }
    p.orient_outward(DVec3::ZERO);
    p
}

/// The right prism over the regular hexagon of side `side` in the plane `z = 0`, of height
/// `height`. Its G is smallest at `height = sqrt(12 G_2 A)` (A the hexagon's area), i.e.
/// `height / side = sqrt(5/2)`; thesis Table 3.1 gives the prism at its optimal height.
pub fn hexagonal_prism(side: f64, height: f64) -> Polytope {
    let mut vertices = Vec::with_capacity(12);
    for z in [0.0, height] {
        for k in 0..6 {
            let a = k as f64 * std::f64::consts::FRAC_PI_3;
            vertices.push(DVec3::new(side * a.cos(), side * a.sin(), z));
        }
    }
    let mut p = Polytope {
        vertices,
        triangles: Vec::with_capacity(20),
    };
    p.push_fan(&[5, 4, 3, 2, 1, 0]); // bottom, seen from below
    p.push_fan(&[6, 7, 8, 9, 10, 11]); // top
    for k in 0..6u32 {
        let j = (k + 1) % 6;
        p.push_fan(&[k, j, j + 6, k + 6]);
    }
    p
}

/// A geodesic sphere inscribed in the sphere of radius `radius` about the origin: the
/// [`icosahedron`] with each triangle split into four `subdivisions` times and the new
/// vertices projected onto the sphere (`10 * 4^s + 2` vertices, `20 * 4^s` triangles, outward).
pub fn icosphere(subdivisions: u32, radius: f64) -> Polytope {
    let ico = icosahedron();
    let (mut vertices, mut triangles) = (ico.vertices, ico.triangles);
    for _ in 0..subdivisions {
        let mut mid: HashMap<(u32, u32), u32> = HashMap::with_capacity(triangles.len() * 2);
        let mut midpoint = |a: u32, b: u32, vertices: &mut Vec<DVec3>| -> u32 {
            *mid.entry((a.min(b), a.max(b))).or_insert_with(|| {
                vertices.push((vertices[a as usize] + vertices[b as usize]).normalize());
                (vertices.len() - 1) as u32
            })
        };
        let mut next = Vec::with_capacity(triangles.len() * 4);
        for [a, b, c] in triangles {
            let ab = midpoint(a, b, &mut vertices);
            let bc = midpoint(b, c, &mut vertices);
            let ca = midpoint(c, a, &mut vertices);
            next.extend_from_slice(&[[a, ab, ca], [b, bc, ab], [c, ca, bc], [ab, bc, ca]]);
        }
        triangles = next;
    }
    for v in &mut vertices {
        *v *= radius;
    }
    Polytope {
        vertices,
        triangles,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Every edge is in exactly two triangles, in opposite directions (closed, consistently
    /// oriented), and the volume is positive (outward).
    fn assert_closed_outward(p: &Polytope) {
        let mut e: HashMap<(u32, u32), i32> = HashMap::new();
        for t in &p.triangles {
            for k in 0..3 {
                *e.entry((t[k], t[(k + 1) % 3])).or_default() += 1;
            }
        }
        for (&(a, b), &c) in &e {
            assert_eq!(c, 1, "edge {a}-{b} used {c} times");
            assert_eq!(e.get(&(b, a)), Some(&1), "edge {a}-{b} has no twin");
        }
        assert!(p.moments().volume > 0.0);
    }

    #[test]
    fn closed_and_outward() {
        for p in [
            tetrahedron(),
            cube(),
            octahedron(),
            icosahedron(),
            dodecahedron(),
            hexagonal_prism(1.0, 1.5),
            icosphere(2, 1.0),
        ] {
            assert_closed_outward(&p);
        }
        assert_eq!(dodecahedron().vertices.len(), 20);
        assert_eq!(dodecahedron().triangles.len(), 36);
    }

    #[test]
    fn dodecahedron_is_regular() {
        let d = dodecahedron();
        // all vertices at one distance from the centre, all 30 edges of one length
        let r = d.vertices[0].length();
        assert!(d.vertices.iter().all(|v| (v.length() - r).abs() < 1e-15));
        let mut lens: Vec<f64> = Vec::new();
        for t in &d.triangles {
            for k in 0..3 {
                lens.push(d.vertices[t[k] as usize].distance(d.vertices[t[(k + 1) % 3] as usize]));
            }
        }
        let edge = lens.iter().copied().fold(f64::INFINITY, f64::min);
        let n_edges = lens.iter().filter(|&&l| (l - edge).abs() < 1e-12).count();
        assert_eq!(
            n_edges,
            2 * 30,
            "each pentagon edge seen once from each side"
        );
    }
}
