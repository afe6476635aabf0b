//! The cell adjacency of a clipped tessellation.

use crate::CellMesh;

/// The cell adjacency as compressed sparse rows: the neighbours of cell `i` are
/// `neighbours[offsets[i]..offsets[i + 1]]`, sorted and distinct.
///
/// What the tessellators fill ([`crate::Tessellation::adjacency`]) is the Delaunay neighbour
/// graph of the sites, from the clipper's own triangulation: every pair of cells sharing a
/// face inside the domain is in it, and so may be a pair whose common Voronoi face lies
/// outside the domain. [`Adjacency::from_meshes`] gives the pairs sharing a face alone.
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
        let mut a = Adjacency {
            offsets: vec![0],
            neighbours: Vec::new(),
        };
        for l in lists {
            a.push_list(|out| out.extend_from_slice(&l));
        }
        a
    }

    /// For cells `0..n`: `neighbours_of(i, out)` appends the neighbours of cell `i` to `out`
    /// (in any order, repeats allowed; sorted and deduplicated here). No list is allocated per
    /// cell, so clippers call it on their Delaunay graph at every update.
    pub fn from_fn(n: usize, mut neighbours_of: impl FnMut(u32, &mut Vec<u32>)) -> Adjacency {
        let mut a = Adjacency {
            offsets: Vec::with_capacity(n + 1),
            neighbours: Vec::new(),
        };
        a.offsets.push(0);
        for i in 0..n as u32 {
            a.push_list(|out| neighbours_of(i, out));
        }
        a
    }

    /// Appends the next cell's list: `fill` appends its neighbours, then they are sorted and
    /// deduplicated in place.
    fn push_list(&mut self, fill: impl FnOnce(&mut Vec<u32>)) {
        let start = *self.offsets.last().unwrap_or(&0) as usize;
        fill(&mut self.neighbours);
        let list = &mut self.neighbours[start..];
        list.sort_unstable();
        let mut kept = 0;
        for k in 0..list.len() {
            if k == 0 || list[k] != list[kept - 1] {
                list[kept] = list[k];
                kept += 1;
            }
        }
        self.neighbours.truncate(start + kept);
        self.offsets.push(self.neighbours.len() as u32);
    }

    /// Every pair `[i, j]` with `i < j` that is adjacent, in increasing order (each pair once
    /// when the adjacency is symmetric).
    pub fn pairs(&self) -> Vec<[u32; 2]> {
        (0..self.len() as u32)
            .flat_map(|i| {
                self.of(i)
                    .iter()
                    .filter(move |&&j| i < j)
                    .map(move |&j| [i, j])
            })
            .collect()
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
    fn from_fn_sorts_deduplicates_and_matches_from_lists() {
        let lists = [vec![3, 1, 3, 2], vec![], vec![0, 0], vec![1]];
        let a = Adjacency::from_fn(4, |i, out| out.extend_from_slice(&lists[i as usize]));
        assert_eq!(a, Adjacency::from_lists(lists.clone()));
        assert_eq!(a.offsets, vec![0, 3, 3, 4, 5]);
        assert_eq!(a.neighbours, vec![1, 2, 3, 0, 1]);
        assert_eq!(a.pairs(), vec![[0, 1], [0, 2], [0, 3]]);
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
