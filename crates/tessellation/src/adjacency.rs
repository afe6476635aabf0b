//! The cell adjacency of a clipped tessellation.

use crate::CellMesh;

/// Which cells share a face inside the domain (the Delaunay neighbour graph restricted to the
/// faces that meet `V`), as compressed sparse rows: the neighbours of cell `i` are
/// `neighbours[offsets[i]..offsets[i + 1]]`, sorted and distinct.
#[derive(Clone, Debug, Default, PartialEq, Eq)]
pub struct Adjacency {
    /// `n + 1` offsets into `neighbours`.
    pub offsets: Vec<u32>,
    /// The concatenated neighbour lists.
    pub neighbours: Vec<u32>,
}

impl Adjacency {
    /// From one neighbour list per cell (sorted and deduplicated here).
    pub fn from_lists(lists: impl IntoIterator<Item = Vec<u32>>) -> Adjacency {
        let mut offsets = vec![0u32];
        let mut neighbours = Vec::new();
        for mut l in lists {
            l.sort_unstable();
            l.dedup();
            neighbours.extend_from_slice(&l);
            offsets.push(neighbours.len() as u32);
        }
        Adjacency {
            offsets,
            neighbours,
        }
    }

    /// From the cells' boundary meshes: `j` is a neighbour of `i` when a triangle of `i`'s
    /// mesh lies on the bisector with `j`.
    pub fn from_meshes(meshes: &[CellMesh]) -> Adjacency {
        Adjacency::from_lists(
            meshes
                .iter()
                .map(|m| m.support.iter().filter_map(|s| s.neighbour()).collect()),
        )
    }

    /// The number of cells.
    pub fn len(&self) -> usize {
        self.offsets.len().saturating_sub(1)
    }

    /// No cells.
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// The neighbours of cell `i`.
    pub fn of(&self, i: u32) -> &[u32] {
        let i = i as usize;
        &self.neighbours[self.offsets[i] as usize..self.offsets[i + 1] as usize]
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::Support;

    #[test]
    fn lists_are_sorted_and_deduplicated() {
        let a = Adjacency::from_lists([vec![2, 1, 2], vec![], vec![0]]);
        assert_eq!(a.len(), 3);
        assert_eq!(a.of(0), &[1, 2]);
        assert!(a.of(1).is_empty());
        assert_eq!(a.of(2), &[0]);
    }

    #[test]
    fn from_meshes_reads_the_bisector_supports() {
        let m = CellMesh {
            support: vec![Support::Surface, Support::Bisector(3), Support::Bisector(1)],
            ..CellMesh::default()
        };
        let a = Adjacency::from_meshes(&[m, CellMesh::default()]);
        assert_eq!(a.of(0), &[1, 3]);
        assert!(a.of(1).is_empty());
    }
}
