//! Closed boundary triangulations of clipped cells.

use glam::DVec3;

/// What a triangle of a cell's boundary lies on.
///
/// 8 bytes per triangle (a tag and the neighbour's index), next to 12 bytes of vertex indices.
#[derive(Copy, Clone, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum Support {
    /// The surface `S` of the domain.
    Surface,
    /// The bisector with this Delaunay neighbour (input site index).
    Bisector(u32),
}

impl Support {
    /// The neighbour of a bisector triangle, `None` on the surface.
    pub fn neighbour(self) -> Option<u32> {
        match self {
            Support::Surface => None,
            Support::Bisector(j) => Some(j),
        }
    }
}

/// The closed, outward-oriented boundary triangulation of one clipped cell.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct CellMesh {
    /// Vertex positions, one per symbolic vertex (a Voronoi vertex, a mesh vertex, an edge or
    /// triangle crossing, a surface point): in degenerate input two of them can coincide
    /// geometrically and still be distinct vertices, which keeps the boundary exactly closed.
    pub vertices: Vec<DVec3>,
    /// Triangles, counter-clockwise seen from outside the cell.
    pub triangles: Vec<[u32; 3]>,
    /// Per triangle: what it lies on.
    pub support: Vec<Support>,
}

impl CellMesh {
    /// Volume by the divergence theorem (for checks against the cell's moments).
    pub fn volume(&self) -> f64 {
        let o = self.vertices.first().copied().unwrap_or_default();
        self.triangles
            .iter()
            .map(|t| {
                let [a, b, c] = t.map(|v| self.vertices[v as usize] - o);
                a.dot(b.cross(c)) / 6.0
            })
            .sum()
    }

    /// Is every edge used exactly once in each direction (closed, consistently oriented)?
    /// Returns the first offending directed edge otherwise.
    pub fn check_closed(&self) -> Result<(), [u32; 2]> {
        let mut e: Vec<(u32, u32)> = Vec::with_capacity(self.triangles.len() * 3);
        for t in &self.triangles {
            for k in 0..3 {
                e.push((t[k], t[(k + 1) % 3]));
            }
        }
        e.sort_unstable();
        for w in e.windows(2) {
            if w[0] == w[1] {
                return Err([w[0].0, w[0].1]);
            }
        }
        for &(a, b) in &e {
            if e.binary_search(&(b, a)).is_err() {
                return Err([a, b]);
            }
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn tetra() -> CellMesh {
        CellMesh {
            vertices: vec![DVec3::ZERO, DVec3::X, DVec3::Y, DVec3::Z],
            triangles: vec![[0, 2, 1], [0, 1, 3], [0, 3, 2], [1, 2, 3]],
            support: vec![
                Support::Surface,
                Support::Bisector(1),
                Support::Bisector(2),
                Support::Bisector(3),
            ],
        }
    }

    #[test]
    fn closed_tetrahedron_and_its_volume() {
        let m = tetra();
        assert_eq!(m.check_closed(), Ok(()));
        assert!((m.volume() - 1.0 / 6.0).abs() < 1e-15);
    }

    #[test]
    fn open_or_flipped_meshes_are_reported() {
        let mut m = tetra();
        m.triangles.pop();
        assert!(m.check_closed().is_err());
        let mut m = tetra();
        m.triangles[3] = [1, 3, 2];
        assert!(m.check_closed().is_err());
    }

    #[test]
    fn support_neighbour() {
        assert_eq!(Support::Surface.neighbour(), None);
        assert_eq!(Support::Bisector(7).neighbour(), Some(7));
    }
}
