//! The template's cells grouped into patches (thesis 6.2.5.2, Figure 6.6: K = 200 patches of
//! 5000 cells): k-medoids on the cell adjacency graph, each edge `(i, j)` weighted by the
//! distance `|c_i - c_j|` of the cells' centroids.
//!
//! - **Seeding** (k-means++ on the graph, from the seed): one medoid in each connected
//!   component (a uniformly random cell of it, components in order of their smallest cell),
//!   then each further medoid drawn with probability proportional to `D(i)^2`, `D` the graph
//!   distance to the nearest medoid so far.
//! - **Assignment**: multi-source Dijkstra from the medoids; every cell joins the medoid its
//!   shortest path comes from (ties to the smaller patch index). A patch is then the
//!   shortest-path tree of its medoid, hence connected, and never empty (its medoid is at
//!   distance 0).
//! - **Update**: the medoid of a patch becomes the cell minimising the sum of graph distances
//!   to the patch's cells, the distances measured inside the patch (its induced subgraph,
//!   connected by the assignment): exact, `O(s^2 log s)` per patch of `s` cells.
//! - Alternate until the medoids no longer change, or [`MAX_ITERATIONS`].
//!
//! The adjacency is read as undirected (a pair listed by either cell is an edge); self-loops
//! are ignored. Every step is deterministic, so the patches are a function of the input and the
//! seed.

use geometry::rng::SplitMix64;
use glam::DVec3;
use std::cmp::Ordering;
use std::collections::BinaryHeap;
use tessellation::Adjacency;

/// Most assignment / update rounds.
pub const MAX_ITERATIONS: usize = 100;

/// The patches of [`k_medoids`].
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Patches {
    /// The patch of each cell (`0..k`).
    pub of_cell: Vec<u32>,
    /// The medoid (a cell) of each patch.
    pub medoids: Vec<u32>,
    /// The pairs `[a, b]`, `a < b`, of patches with an adjacency edge between their cells,
    /// sorted.
    pub neighbours: Vec<[u32; 2]>,
    /// Assignment / update rounds run.
    pub iterations: usize,
}

impl Patches {
    /// The number of patches.
    pub fn len(&self) -> usize {
        self.medoids.len()
    }

    /// No patches.
    pub fn is_empty(&self) -> bool {
        self.medoids.is_empty()
    }

    /// The cells of each patch, in increasing order.
    pub fn cells(&self) -> Vec<Vec<u32>> {
        let mut out = vec![Vec::new(); self.medoids.len()];
        for (i, &p) in self.of_cell.iter().enumerate() {
            out[p as usize].push(i as u32);
        }
        out
    }
}

/// Why [`k_medoids`] refused its input.
#[derive(Clone, Debug, PartialEq)]
pub enum PatchError {
    /// `k == 0`.
    NoPatches,
    /// No cells.
    NoCells,
    /// More patches than cells.
    TooManyPatches {
        /// Patches asked for.
        k: usize,
        /// Cells.
        cells: usize,
    },
    /// Fewer patches than connected components of the adjacency graph: a component without a
    /// medoid could not be covered by connected patches.
    TooFewPatches {
        /// Patches asked for.
        k: usize,
        /// Connected components.
        components: usize,
    },
    /// A centroid has a non-finite coordinate.
    NonFiniteCentroid {
        /// The cell.
        cell: usize,
    },
    /// The adjacency does not match the centroids.
    BadAdjacency {
        /// What is wrong, naming the cell.
        message: String,
    },
}

impl std::fmt::Display for PatchError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            PatchError::NoPatches => write!(f, "k = 0: at least one patch is needed"),
            PatchError::NoCells => write!(f, "no cells to group into patches"),
            PatchError::TooManyPatches { k, cells } => {
                write!(
                    f,
                    "more patches than cells: k = {k} patches of {cells} cells"
                )
            }
            PatchError::TooFewPatches { k, components } => write!(
                f,
                "k = {k} patches for an adjacency graph of {components} connected components: \
                 each component needs a patch of its own"
            ),
            PatchError::NonFiniteCentroid { cell } => {
                write!(f, "cell {cell}: the centroid is not finite")
            }
            PatchError::BadAdjacency { message } => write!(f, "adjacency: {message}"),
        }
    }
}

impl std::error::Error for PatchError {}

/// The undirected weighted graph: CSR with edge lengths.
struct Graph {
    offsets: Vec<usize>,
    to: Vec<u32>,
    len: Vec<f64>,
}

impl Graph {
    fn new(centroids: &[DVec3], adjacency: &Adjacency) -> Result<Graph, PatchError> {
        let n = centroids.len();
        if adjacency.len() != n {
            return Err(PatchError::BadAdjacency {
                message: format!(
                    "{} cells in the adjacency for {n} centroids",
                    adjacency.len()
                ),
            });
        }
        let mut lists: Vec<Vec<u32>> = vec![Vec::new(); n];
        for i in 0..n as u32 {
            for &j in adjacency.of(i) {
                if j as usize >= n {
                    return Err(PatchError::BadAdjacency {
                        message: format!("cell {i} lists neighbour {j} of {n} cells"),
                    });
                }
                if j != i {
                    lists[i as usize].push(j);
                    lists[j as usize].push(i);
                }
            }
        }
        let sym = Adjacency::from_lists(lists);
        let offsets = sym.offsets.iter().map(|&o| o as usize).collect();
        let mut len = Vec::with_capacity(sym.neighbours.len());
        for i in 0..n as u32 {
            for &j in sym.of(i) {
                len.push((centroids[i as usize] - centroids[j as usize]).length());
            }
        }
        Ok(Graph {
            offsets,
            to: sym.neighbours,
            len,
        })
    }

    fn n(&self) -> usize {
        self.offsets.len() - 1
    }

    fn edges(&self, i: u32) -> impl Iterator<Item = (u32, f64)> + '_ {
        let r = self.offsets[i as usize]..self.offsets[i as usize + 1];
        self.to[r.clone()]
            .iter()
            .copied()
            .zip(self.len[r].iter().copied())
    }

    /// The connected component of each cell, numbered in order of their smallest cell.
    fn components(&self) -> (Vec<u32>, usize) {
        let mut comp = vec![u32::MAX; self.n()];
        let mut count = 0u32;
        let mut stack = Vec::new();
        for s in 0..self.n() {
            if comp[s] != u32::MAX {
                continue;
            }
            comp[s] = count;
            stack.push(s as u32);
            while let Some(i) = stack.pop() {
                for (j, _) in self.edges(i) {
                    if comp[j as usize] == u32::MAX {
                        comp[j as usize] = count;
                        stack.push(j);
                    }
                }
            }
            count += 1;
        }
        (comp, count as usize)
    }
}

/// A Dijkstra queue entry: smallest distance first, then smallest label, then cell.
#[derive(Copy, Clone, PartialEq)]
struct Entry {
    d: f64,
    label: u32,
    cell: u32,
}

impl Eq for Entry {}

impl Ord for Entry {
    fn cmp(&self, o: &Self) -> Ordering {
        o.d.total_cmp(&self.d)
            .then(o.label.cmp(&self.label))
            .then(o.cell.cmp(&self.cell))
    }
}

impl PartialOrd for Entry {
    fn partial_cmp(&self, o: &Self) -> Option<Ordering> {
        Some(self.cmp(o))
    }
}

/// Multi-source Dijkstra from `sources` (label = index in `sources`), over the cells where
/// `allowed` holds: the distance to and the label of the nearest source (`INFINITY` and
/// `u32::MAX` where unreached; equal distances to the smaller label). Each cell's label is
/// that of its shortest-path parent, so the cells of one label are connected.
fn dijkstra(g: &Graph, sources: &[u32], allowed: impl Fn(u32) -> bool) -> (Vec<f64>, Vec<u32>) {
    let mut dist = vec![f64::INFINITY; g.n()];
    let mut label = vec![u32::MAX; g.n()];
    let mut done = vec![false; g.n()];
    let mut heap = BinaryHeap::new();
    for (l, &s) in sources.iter().enumerate() {
        if label[s as usize] == u32::MAX {
            dist[s as usize] = 0.0;
            label[s as usize] = l as u32;
            heap.push(Entry {
                d: 0.0,
                label: l as u32,
                cell: s,
            });
        }
    }
    while let Some(Entry { d, label: l, cell }) = heap.pop() {
        let c = cell as usize;
        if done[c] || d > dist[c] || l != label[c] {
            continue;
        }
        done[c] = true;
        for (j, w) in g.edges(cell) {
            let ju = j as usize;
            if done[ju] || !allowed(j) {
                continue;
            }
            let nd = d + w;
            if nd < dist[ju] || (nd == dist[ju] && l < label[ju]) {
                dist[ju] = nd;
                label[ju] = l;
                heap.push(Entry {
                    d: nd,
                    label: l,
                    cell: j,
                });
            }
        }
    }
    (dist, label)
}

/// Lowers `dist` to the distances from `src` where they are shorter (Dijkstra from `src`
/// pruned where it does not improve): `dist` becomes the distance to the nearest of the old
/// sources and `src`.
fn improve(g: &Graph, src: u32, dist: &mut [f64]) {
    let mut heap = BinaryHeap::new();
    dist[src as usize] = 0.0;
    heap.push(Entry {
        d: 0.0,
        label: 0,
        cell: src,
    });
    while let Some(Entry { d, cell, .. }) = heap.pop() {
        if d > dist[cell as usize] {
            continue;
        }
        for (j, w) in g.edges(cell) {
            let nd = d + w;
            if nd < dist[j as usize] {
                dist[j as usize] = nd;
                heap.push(Entry {
                    d: nd,
                    label: 0,
                    cell: j,
                });
            }
        }
    }
}

/// The k-means++ seeding on the graph (see the [module docs](self)).
fn seed_medoids(g: &Graph, comp: &[u32], components: usize, k: usize, seed: u64) -> Vec<u32> {
    let mut rng = SplitMix64::new(seed);
    let mut members: Vec<Vec<u32>> = vec![Vec::new(); components];
    for (i, &c) in comp.iter().enumerate() {
        members[c as usize].push(i as u32);
    }
    let mut medoids: Vec<u32> = members
        .iter()
        .map(|m| m[((rng.f64() * m.len() as f64) as usize).min(m.len() - 1)])
        .collect();
    let mut is_medoid = vec![false; g.n()];
    for &m in &medoids {
        is_medoid[m as usize] = true;
    }
    let (mut dist, _) = dijkstra(g, &medoids, |_| true);
    while medoids.len() < k {
        let total: f64 = dist.iter().map(|d| d * d).sum();
        let pick = if total > 0.0 && total.is_finite() {
            let mut r = rng.f64() * total;
            let mut pick = None;
            for (i, d) in dist.iter().enumerate() {
                r -= d * d;
                if r < 0.0 && !is_medoid[i] {
                    pick = Some(i);
                    break;
                }
            }
            pick.or_else(|| dist.iter().rposition(|&d| d > 0.0))
        } else {
            None
        };
        // every remaining cell at distance 0 (coincident centroids): the first free one
        let pick = pick
            .filter(|&i| !is_medoid[i])
            .or_else(|| is_medoid.iter().position(|&b| !b))
            .unwrap_or(0);
        is_medoid[pick] = true;
        medoids.push(pick as u32);
        improve(g, pick as u32, &mut dist);
    }
    medoids
}

/// The cell of `cells` (a connected patch) minimising the sum of distances inside the patch to
/// the others; ties to the current medoid, then the smaller cell.
fn patch_medoid(g: &Graph, cells: &[u32], current: u32, of_cell: &[u32], label: u32) -> u32 {
    let mut best = (f64::INFINITY, current);
    for &c in cells {
        let (d, _) = dijkstra(g, &[c], |j| of_cell[j as usize] == label);
        let s: f64 = cells.iter().map(|&j| d[j as usize]).sum();
        let better = s < best.0 || (s == best.0 && c == current);
        if better {
            best = (s, c);
        }
    }
    best.1
}

/// The pairs of patches joined by an edge.
fn patch_neighbours(g: &Graph, of_cell: &[u32]) -> Vec<[u32; 2]> {
    let mut out = Vec::new();
    for i in 0..g.n() as u32 {
        let a = of_cell[i as usize];
        for (j, _) in g.edges(i) {
            let b = of_cell[j as usize];
            if a < b {
                out.push([a, b]);
            }
        }
    }
    out.sort_unstable();
    out.dedup();
    out
}

fn check_input(centroids: &[DVec3], k: usize) -> Result<(), PatchError> {
    if k == 0 {
        return Err(PatchError::NoPatches);
    }
    if centroids.is_empty() {
        return Err(PatchError::NoCells);
    }
    if k > centroids.len() {
        return Err(PatchError::TooManyPatches {
            k,
            cells: centroids.len(),
        });
    }
    if let Some(cell) = centroids.iter().position(|c| !c.is_finite()) {
        return Err(PatchError::NonFiniteCentroid { cell });
    }
    Ok(())
}

/// `k` connected patches of the cells (centroids `centroids`, adjacency `adjacency`) by
/// k-medoids on the adjacency graph with edge lengths `|c_i - c_j|` (thesis 6.2.5.2; see the
/// [module docs](self) for the seeding, assignment and update). Deterministic for `seed`.
///
/// Errors: `k == 0`, no cells, `k` above the number of cells, fewer patches than connected
/// components, a non-finite centroid, an adjacency of another size or with an index out of
/// range.
pub fn k_medoids(
    centroids: &[DVec3],
    adjacency: &Adjacency,
    k: usize,
    seed: u64,
) -> Result<Patches, PatchError> {
    check_input(centroids, k)?;
    let g = Graph::new(centroids, adjacency)?;
    let (comp, components) = g.components();
    if k < components {
        return Err(PatchError::TooFewPatches { k, components });
    }
    let mut medoids = seed_medoids(&g, &comp, components, k, seed);
    let mut of_cell = dijkstra(&g, &medoids, |_| true).1;
    let mut iterations = 0;
    while iterations < MAX_ITERATIONS {
        iterations += 1;
        let mut cells: Vec<Vec<u32>> = vec![Vec::new(); k];
        for (i, &p) in of_cell.iter().enumerate() {
            cells[p as usize].push(i as u32);
        }
        let next: Vec<u32> = (0..k)
            .map(|p| patch_medoid(&g, &cells[p], medoids[p], &of_cell, p as u32))
            .collect();
        if next == medoids {
            break;
        }
        medoids = next;
        of_cell = dijkstra(&g, &medoids, |_| true).1;
    }
    let neighbours = patch_neighbours(&g, &of_cell);
    Ok(Patches {
        of_cell,
        medoids,
        neighbours,
        iterations,
    })
}
