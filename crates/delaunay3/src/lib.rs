//! Fast, exact, incremental 3D Delaunay triangulation.
//!
//! * Bowyer-Watson insertion with an infinite vertex, exact predicates and Simulation of
//!   Simplicity from [`geom_predicates`]: co-spherical and coplanar input (lattices, grids) is
//!   triangulated exactly, as the Delaunay triangulation of symbolically perturbed points.
//! * Insertion order by BRIO with Hilbert-sorted rounds ([`sort`]); point location by a
//!   visibility walk from the last created tetrahedron.
//! * Compact storage: `[u32; 4]` vertices and `[u32; 4]` neighbours (with the back face encoded)
//!   per tetrahedron, one flag byte, 32 + 1 bytes a tetrahedron.
//! * Parallel insertion (rayon): each BRIO round is cut into spatially coherent pieces of its
//!   Hilbert order, inserted concurrently under per-tetrahedron locks; points whose cavity meets
//!   another thread's are inserted afterwards, sequentially (geogram's PDEL scheme, simplified).
//!
//! Thesis section 2.3.1 (Delaunay triangulation) and 2.4.1 (Voronoi duality).
//!
//! ```
//! use delaunay3::{Triangulation, BuildOptions};
//! use glam::DVec3;
//! let pts = vec![
//!     DVec3::new(0.0, 0.0, 0.0), DVec3::new(1.0, 0.0, 0.0),
//!     DVec3::new(0.0, 1.0, 0.0), DVec3::new(0.0, 0.0, 1.0), DVec3::new(1.0, 1.0, 1.0),
//! ];
//! let t = Triangulation::build(pts, &BuildOptions::default()).unwrap();
//! assert_eq!(t.num_finite_tets(), 2);
//! t.validate().unwrap();
//! ```
#![deny(missing_docs)]

pub mod construct;
mod insert;
mod repair;
pub mod sort;
mod validate;
mod voronoi;

/// The infinite vertex: [`Triangulation::tet`] returns it for infinite tetrahedra.
pub const INF: u32 = u32::MAX;
use insert::INF as IINF;
pub use validate::ValidationError;
pub use voronoi::{
    circumcenter, circumcenter_accurate, circumcenter_certified, circumcenter_filtered,
    circumcenter_stable, VoronoiCell, VoronoiFace,
};

use geom_predicates::{collinear3, orient3d, InputError, Sign};
use glam::DVec3;
use insert::{enc, tet_of, Abort, Inserted, Store, Tet, Worker};
use rayon::prelude::*;
use sort::Brio;
use std::sync::atomic::{AtomicU8, AtomicUsize, Ordering};

/// Build options.
#[derive(Clone, Debug, Default)]
pub struct BuildOptions {
    /// Threads for the construction: 0 = rayon's current pool (all cores by default), 1 =
    /// sequential.
    pub threads: usize,
    /// Seed of the insertion order's shuffle (the triangulation itself does not depend on it,
    /// since the perturbation is by lexicographic rank of the coordinates; only the construction
    /// time does).
    pub seed: u64,
}

/// Why a triangulation could not be built.
#[derive(Clone, Debug, PartialEq)]
pub enum BuildError {
    /// Point `index` has an inadmissible coordinate on `axis` (0 = x, 1 = y, 2 = z).
    InvalidCoordinate {
        /// Index of the point in the input.
        index: usize,
        /// Axis of the bad coordinate.
        axis: usize,
        /// What is wrong with it.
        error: InputError,
    },
    /// Fewer than 4 distinct points.
    TooFewDistinct {
        /// Number of distinct points.
        distinct: usize,
    },
    /// All points lie on one line.
    AllCollinear,
    /// All points lie in one plane: there is no 3D triangulation.
    AllCoplanar,
    /// More points than the u32 handles allow (about 150 million tetrahedra bound the input).
    TooManyPoints {
        /// Number of input points.
        n: usize,
    },
}

impl std::fmt::Display for BuildError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            BuildError::InvalidCoordinate { index, axis, error } => write!(
                f,
                "point {index}: {} coordinate: {error}",
                ["x", "y", "z"][*axis]
            ),
            BuildError::TooFewDistinct { distinct } => write!(
                f,
                "a 3D triangulation needs at least 4 distinct points, got {distinct}"
            ),
            BuildError::AllCollinear => write!(f, "all points are collinear"),
            BuildError::AllCoplanar => write!(f, "all points are coplanar"),
            BuildError::TooManyPoints { n } => {
                write!(f, "{n} points exceed the supported maximum of {MAX_POINTS}")
            }
        }
    }
}

impl std::error::Error for BuildError {}

/// Largest supported number of input points (tetrahedron handles are 30-bit in the neighbour
/// encoding: about 7 tetrahedra a point fit).
pub const MAX_POINTS: usize = 150_000_000;

/// An input point that coincides exactly with an earlier inserted one.
#[derive(Copy, Clone, Debug, PartialEq, Eq, PartialOrd, Ord)]
pub struct Duplicate {
    /// Index of the duplicate point (not a vertex of the triangulation).
    pub index: u32,
    /// Index of the vertex it coincides with.
    pub of: u32,
}

/// A set of the few dozen `u32` of one star (tetrahedra or neighbours), kept as the list they
/// are appended to: open addressing on the stack, and a plain scan of the list beyond `CAP / 2`
/// entries (very large stars).
struct SmallSet {
    slots: [u32; SmallSet::CAP],
    len: usize,
}

impl SmallSet {
    const CAP: usize = 256;

    fn new() -> SmallSet {
        SmallSet {
            slots: [u32::MAX; Self::CAP],
            len: 0,
        }
    }

    #[inline]
    fn home(x: u32) -> usize {
        (x.wrapping_mul(0x9E37_79B9) >> 24) as usize
    }

    /// Appends `x` to `list` unless `list[start..]` (the set) has it; `true` when appended.
    #[inline]
    fn insert(&mut self, x: u32, list: &mut Vec<u32>, start: usize) -> bool {
        if self.len >= Self::CAP / 2 {
            if list[start..].contains(&x) {
                return false;
            }
            list.push(x);
            return true;
        }
        let mut h = Self::home(x);
        loop {
            if self.slots[h] == x {
                return false;
            }
            if self.slots[h] == u32::MAX {
                self.slots[h] = x;
                self.len += 1;
                list.push(x);
                return true;
            }
            h = (h + 1) & (Self::CAP - 1);
        }
    }
}

/// Compressed per-vertex lists: the Delaunay graph ([`Triangulation::adjacency`]: the
/// neighbours of `v` are `neighbors[offsets[v]..offsets[v+1]]`, sorted; duplicates have none),
/// or the stars ([`Triangulation::stars`]: incident tetrahedra instead of neighbours).
#[derive(Clone, Debug, Default)]
pub struct Adjacency {
    /// `n + 1` offsets.
    pub offsets: Vec<u32>,
    /// Concatenated sorted neighbour lists.
    pub neighbors: Vec<u32>,
}

impl Adjacency {
    /// Concatenates per-block lists (`(entries, lengths)` of consecutive vertices) of `n`
    /// vertices in all.
    fn from_blocks(n: usize, parts: Vec<(Vec<u32>, Vec<u32>)>) -> Adjacency {
        let mut offsets = Vec::with_capacity(n + 1);
        offsets.push(0u32);
        let mut neighbors = Vec::with_capacity(parts.iter().map(|p| p.0.len()).sum());
        for (nbrs, lens) in parts {
            neighbors.extend_from_slice(&nbrs);
            for l in lens {
                offsets.push(offsets.last().unwrap() + l);
            }
        }
        Adjacency { offsets, neighbors }
    }

    /// The Delaunay neighbours of vertex `v`.
    pub fn of(&self, v: u32) -> &[u32] {
        &self.neighbors[self.offsets[v as usize] as usize..self.offsets[v as usize + 1] as usize]
    }
}

/// A 3D Delaunay triangulation of a point set (with an infinite vertex closing it into a
/// triangulation of the 3-sphere).
pub struct Triangulation {
    points: Vec<DVec3>,
    tets: Vec<Tet>,
    flags: Vec<AtomicU8>,
    vtet: Vec<u32>,
    dups: Vec<Duplicate>,
    brio: Brio,
    n_finite: usize,
    opts: BuildOptions,
    /// Points inserted by the parallel phase / deferred to the sequential one (last build).
    stats: BuildStats,
    lattice: Option<geom_predicates::LatticeScale>,
}

/// Counters of the last construction.
#[derive(Clone, Debug, Default)]
pub struct BuildStats {
    /// Points inserted by parallel workers.
    pub parallel_inserted: usize,
    /// Points a parallel worker gave up (cavity met another worker's) and that were inserted
    /// sequentially afterwards.
    pub deferred: usize,
    /// Times the storage had to grow beyond its initial estimate.
    pub regrowths: usize,
    /// The input was recognised as a lattice (exact stages in `i128`).
    pub lattice: bool,
}

/// What [`Triangulation::update`] did.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Update {
    /// The moved points left the tetrahedra Delaunay: kept, renamed.
    Kept,
    /// Renamed and repaired by flips.
    Repaired,
    /// Built afresh.
    Rebuilt,
}

/// What a parallel worker hands back: deferred points, duplicates, unused slots, insertions.
type WorkerResult = (Vec<u32>, Vec<Duplicate>, Vec<u32>, usize);

/// Expected tetrahedra for `n` points: uniform random points give about 6.7 n.
fn estimate_tets(n: usize) -> usize {
    n * 69 / 10 + 1024
}

impl Triangulation {
    /// Triangulates `points` (taken by value: the triangulation keeps them, no copy).
    pub fn build(points: Vec<DVec3>, opts: &BuildOptions) -> Result<Self, BuildError> {
        let mut t = Triangulation {
            points,
            tets: Vec::new(),
            flags: Vec::new(),
            vtet: Vec::new(),
            dups: Vec::new(),
            brio: Brio::default(),
            n_finite: 0,
            opts: opts.clone(),
            stats: BuildStats::default(),
            lattice: None,
        };
        t.triangulate()?;
        Ok(t)
    }

    /// Triangulates a copy of `points`.
    pub fn from_slice(points: &[DVec3], opts: &BuildOptions) -> Result<Self, BuildError> {
        Self::build(points.to_vec(), opts)
    }

    /// Re-triangulates after the points moved (a CVT iteration): reuses every allocation and,
    /// when the number of points is unchanged, the previous insertion order (the points moved a
    /// little, so it is still spatially coherent).
    pub fn rebuild(&mut self, points: &[DVec3]) -> Result<(), BuildError> {
        if points.len() != self.points.len() {
            self.brio = Brio::default();
        }
        self.points.clear();
        self.points.extend_from_slice(points);
        self.triangulate()
    }

    /// Warm start (issue 20): the triangulation of `points`, where vertex `v` of this
    /// triangulation is now vertex `relabel[v]`, at `points[relabel[v]]`. The tetrahedra are
    /// renamed and tested, every one, by [`validate`](Self::validate)'s exact geometric test
    /// (the insertion's perturbation, with which the Delaunay triangulation is unique):
    /// [`Update::Kept`] when all pass; [`Update::Repaired`] when flips (the vertices of inverted
    /// tetrahedra held back for a round, `repair.rs`) make it Delaunay; otherwise, and whenever
    /// the point count changes, the points repeat one (duplicates), form an exact lattice,
    /// `relabel` is not a permutation or the hull changes, built afresh as
    /// [`build`](Self::build) would ([`Update::Rebuilt`]). A kept or repaired triangulation has
    /// exactly the tetrahedra of a fresh build. What it saves in a CVT: decision 0019.
    pub fn update(&mut self, points: &[DVec3], relabel: &[u32]) -> Result<Update, BuildError> {
        if let Some(old) = self.renamed(points, relabel) {
            match validate::failing(self) {
                validate::Failing::None => return Ok(Update::Kept),
                validate::Failing::Other => {}
                first => {
                    if repair::move_to(self, old, points, first) {
                        return Ok(Update::Repaired);
                    }
                }
            }
        }
        *self = Triangulation::build(points.to_vec(), &self.opts)?;
        Ok(Update::Rebuilt)
    }

    /// Renames the vertices by `relabel` and moves them to `points`, when this can be a warm
    /// start (see [`Self::update`]), returning their old positions (by new name); `None`
    /// (nothing changed) otherwise.
    fn renamed(&mut self, points: &[DVec3], relabel: &[u32]) -> Option<Vec<DVec3>> {
        let n = self.points.len();
        if points.len() != n || relabel.len() != n || !self.dups.is_empty() {
            return None;
        }
        if self.lattice.is_some() || self.tets.is_empty() {
            return None;
        }
        if points
            .iter()
            .any(|&p| geom_predicates::check_point3(p).is_err())
        {
            return None;
        }
        let mut seen = vec![false; n];
        for &r in relabel {
            if r as usize >= n || std::mem::replace(&mut seen[r as usize], true) {
                return None;
            }
        }
        if geom_predicates::LatticeScale::detect(points).is_some() {
            return None;
        }
        let mut old = vec![DVec3::ZERO; n];
        for (v, &p) in self.points.iter().enumerate() {
            old[relabel[v] as usize] = p;
        }
        self.tets.par_iter_mut().for_each(|t| {
            for x in t.v.iter_mut() {
                if *x != INF {
                    *x = relabel[*x as usize];
                }
            }
        });
        let mut vtet = vec![insert::NO_TET; n];
        for (v, &t) in self.vtet.iter().enumerate() {
            vtet[relabel[v] as usize] = t;
        }
        self.vtet = vtet;
        self.points.clear();
        self.points.extend_from_slice(points);
        Some(old)
    }

    fn check_input(&self) -> Result<(), BuildError> {
        let n = self.points.len();
        if n > MAX_POINTS {
            return Err(BuildError::TooManyPoints { n });
        }
        let bad = self
            .points
            .par_iter()
            .enumerate()
            .filter_map(|(i, &p)| geom_predicates::check_point3(p).err().map(|e| (i, e)))
            .min_by_key(|(i, _)| *i);
        if let Some((index, (axis, error))) = bad {
            return Err(BuildError::InvalidCoordinate { index, axis, error });
        }
        Ok(())
    }

    fn threads(&self) -> usize {
        match self.opts.threads {
            0 => rayon::current_num_threads(),
            t => t,
        }
    }

    fn triangulate(&mut self) -> Result<(), BuildError> {
        self.check_input()?;
        let threads = self.threads();
        let n = self.points.len();
        if self.brio.order.len() != n {
            self.brio = sort::brio_order(&self.points, self.opts.seed, threads > 1);
        }
        self.lattice = geom_predicates::LatticeScale::detect(&self.points);
        self.dups.clear();
        self.stats = BuildStats {
            lattice: self.lattice.is_some(),
            ..BuildStats::default()
        };
        self.vtet.clear();
        self.n_finite = 0;
        let first = self.initial_simplex()?;
        // Internally, vertex i is the i-th point of the insertion order: the points are permuted
        // in place into that order, so that tetrahedra created close in time reference points
        // close in memory. Everything is mapped back to input indices by `finish`.
        permute_gather(&mut self.points, &self.brio.order);
        // storage
        let cap = estimate_tets(n);
        // Slots are always fully written before they are read, so old contents need no
        // clearing: a rebuild reuses the buffer as it is, a first build takes zeroed pages
        // from the allocator (no write pass over ~220 bytes a point).
        if self.tets.capacity() == 0 {
            self.tets = zeroed_tets(cap);
        } else if self.tets.len() > cap {
            self.tets.truncate(cap);
        } else {
            self.tets.resize(cap, Tet::default());
        }
        // the lock bytes are only needed by parallel workers
        self.flags.clear();
        if threads > 1 {
            self.flags.resize_with(cap, || AtomicU8::new(0));
        }
        self.init_tets(first);
        let next = AtomicUsize::new(5);
        let mut seq = Worker::<false>::new(self.store(), &next, 0, 0);
        let rounds = self.brio.rounds.clone();
        let mut pos = 4;
        let par_min = 4096 * threads;
        for w in rounds.windows(2) {
            let (s, e) = (w[0].max(pos), w[1]);
            if s >= e {
                continue;
            }
            if threads > 1 && e - s >= par_min {
                self.parallel_round(s as u32..e as u32, &mut seq, &next, threads);
            } else {
                for pi in s as u32..e as u32 {
                    self.insert_seq(&mut seq, &next, pi);
                }
            }
            pos = e;
        }
        let free = std::mem::take(&mut seq.free);
        drop(seq);
        let used = next.load(Ordering::Relaxed).min(self.tets.len());
        self.finish(used, free);
        Ok(())
    }

    fn store(&mut self) -> Store {
        Store {
            tets: self.tets.as_mut_ptr(),
            flags: self.flags.as_ptr(),
            pts: self.points.as_ptr(),
            cap: self.tets.len(),
            lattice: self.lattice,
        }
    }

    fn grow(&mut self) {
        let cap = self.tets.len() + self.tets.len() / 8 + 4096;
        self.tets.resize(cap, Tet::default());
        if !self.flags.is_empty() {
            self.flags.resize_with(cap, || AtomicU8::new(0));
        }
        self.stats.regrowths += 1;
    }

    fn insert_seq(&mut self, w: &mut Worker<'_, false>, next: &AtomicUsize, pi: u32) {
        let p = self.points[pi as usize];
        loop {
            match w.insert(pi, p) {
                Ok(Inserted::Vertex) => return,
                Ok(Inserted::Duplicate(of)) => {
                    self.dups.push(Duplicate { index: pi, of });
                    return;
                }
                Err(Abort::Full) => {
                    debug_assert!(next.load(Ordering::Relaxed) >= self.tets.len());
                    self.grow();
                    w.rebind(self.store());
                }
                Err(Abort::Locked) => unreachable!("no locks in sequential mode"),
            }
        }
    }

    fn parallel_round(
        &mut self,
        range: std::ops::Range<u32>,
        seq: &mut Worker<'_, false>,
        next: &AtomicUsize,
        threads: usize,
    ) {
        // internal ids are insertion positions: the round is the id range itself
        let len = (range.end - range.start) as usize;
        // make sure the round cannot run out of slots in the common case
        let need = next.load(Ordering::Relaxed) + len * 68 / 10 + 1024 * threads;
        while self.tets.len() < need {
            self.grow();
        }
        let cap_round = self.tets.len();
        seq.rebind(self.store());
        let store = self.store();
        // more pieces than threads: rayon balances the load by stealing whole pieces
        let chunk = len.div_ceil((4 * threads).min(62)) as u32;
        let pieces: Vec<std::ops::Range<u32>> = (range.start..range.end)
            .step_by(chunk as usize)
            .map(|s| s..(s + chunk).min(range.end))
            .collect();
        // a start tetrahedron near each piece
        let hints: Vec<u32> = pieces
            .iter()
            .map(|c| {
                let h = seq
                    .locate(self.points[c.start as usize])
                    .unwrap_or(seq.hint);
                seq.hint = h;
                h
            })
            .collect();
        let results: Vec<WorkerResult> = pieces
            .par_iter()
            .zip(hints.par_iter())
            .enumerate()
            .map(|(k, (piece, &hint))| {
                let mut w = Worker::<true>::new(store, next, k as u8 + 1, hint);
                let mut deferred = Vec::new();
                let mut dups = Vec::new();
                let mut done = 0;
                let mut full = false;
                for pi in piece.clone() {
                    if full {
                        deferred.push(pi);
                        continue;
                    }
                    // SAFETY: points are read-only during the construction.
                    let p = unsafe { *store.pts.add(pi as usize) };
                    match w.insert(pi, p) {
                        Ok(Inserted::Vertex) => done += 1,
                        Ok(Inserted::Duplicate(of)) => dups.push(Duplicate { index: pi, of }),
                        Err(Abort::Locked) => deferred.push(pi),
                        Err(Abort::Full) => {
                            full = true;
                            deferred.push(pi);
                        }
                    }
                }
                (deferred, dups, std::mem::take(&mut w.free), done)
            })
            .collect();
        // every slot below the capacity is now used or in a worker's free list
        if next.load(Ordering::Relaxed) > cap_round {
            next.store(cap_round, Ordering::Relaxed);
        }
        // hand the workers' unused slots to the sequential worker (unlocked)
        for (_, dups, free, done) in &results {
            self.dups.extend_from_slice(dups);
            self.stats.parallel_inserted += done;
            for &t in free {
                self.flags[t as usize].store(0, Ordering::Relaxed);
                seq.free.push(t);
            }
        }
        for (deferred, ..) in &results {
            self.stats.deferred += deferred.len();
            for &pi in deferred {
                self.insert_seq(seq, next, pi);
            }
        }
    }

    /// Finds four affinely independent points early in the insertion order and moves them to
    /// the front. Returns them, positively oriented.
    fn initial_simplex(&mut self) -> Result<[u32; 4], BuildError> {
        let pts = &self.points;
        let order = &mut self.brio.order;
        let n = order.len();
        if n == 0 {
            return Err(BuildError::TooFewDistinct { distinct: 0 });
        }
        let a = pts[order[0] as usize];
        let ib = (1..n).find(|&i| pts[order[i] as usize] != a);
        let Some(ib) = ib else {
            return Err(BuildError::TooFewDistinct { distinct: 1 });
        };
        let b = pts[order[ib] as usize];
        let ic = (ib + 1..n).find(|&i| !collinear3(a, b, pts[order[i] as usize]));
        let Some(ic) = ic else {
            return Err(degenerate(pts, BuildError::AllCollinear));
        };
        let c = pts[order[ic] as usize];
        let id = (ic + 1..n).find(|&i| !orient3d(a, b, c, pts[order[i] as usize]).is_zero());
        let Some(id) = id else {
            return Err(degenerate(pts, BuildError::AllCoplanar));
        };
        // move the four to the front, keeping the rest in order
        let chosen = [order[0], order[ib], order[ic], order[id]];
        let mut w = 1;
        for r in 1..n {
            if r == ib || r == ic || r == id {
                continue;
            }
            order[w] = order[r];
            w += 1;
        }
        order.copy_within(1..n - 3, 4);
        order[..4].copy_from_slice(&chosen);
        // internal ids of the four are 0..4 once the points are permuted
        let mut s = [0, 1, 2, 3];
        if orient3d(a, b, c, pts[chosen[3] as usize]) == Sign::Negative {
            s.swap(2, 3);
        }
        Ok(s)
    }

    fn init_tets(&mut self, s: [u32; 4]) {
        self.tets[0].v = s;
        for f in 0..4 {
            let mut v = s;
            v[f] = IINF;
            v.swap((f + 1) % 4, (f + 2) % 4);
            self.tets[1 + f].v = v;
            self.tets[0].n[f] = enc(1 + f as u32, f);
            self.tets[1 + f].n[f] = enc(0, f);
        }
        // infinite tets: link faces that share three vertices
        for a in 1..5usize {
            for b in 1..5usize {
                if a == b {
                    continue;
                }
                for fa in 0..4 {
                    if self.tets[a].v[fa] == IINF {
                        continue;
                    }
                    let face: Vec<u32> = (0..4)
                        .filter(|&k| k != fa)
                        .map(|k| self.tets[a].v[k])
                        .collect();
                    if let Some(fb) = (0..4).find(|&fb| {
                        (0..4)
                            .filter(|&k| k != fb)
                            .all(|k| face.contains(&self.tets[b].v[k]))
                    }) {
                        self.tets[a].n[fa] = enc(b as u32, fb);
                    }
                }
            }
        }
    }

    /// Moves the last live tetrahedra of `0..used` into the `holes` (sorted, distinct, all
    /// below `used`), relinking their neighbours, and truncates the storage to the live ones;
    /// returns the moves `(from, to)` (for whoever keeps tetrahedron ids, like `vtet`).
    fn fill_holes(&mut self, used: usize, holes: &[u32]) -> Vec<(u32, u32)> {
        let mut moves = Vec::new();
        let mut end = used;
        let (mut lo, mut hi) = (0, holes.len());
        while lo < hi {
            // drop the holes at the end of the used range
            while hi > lo && holes[hi - 1] as usize == end - 1 {
                hi -= 1;
                end -= 1;
            }
            if lo >= hi {
                break;
            }
            // end - 1 is live: move it into the lowest hole
            let (src, dst) = (end - 1, holes[lo] as usize);
            lo += 1;
            self.tets[dst] = self.tets[src];
            for f in 0..4 {
                let e = self.tets[dst].n[f];
                self.tets[tet_of(e) as usize].n[insert::face_of(e)] = enc(dst as u32, f);
            }
            moves.push((src as u32, dst as u32));
            end -= 1;
        }
        self.tets.truncate(end);
        moves
    }

    /// Compacts the storage (moves the last tetrahedra into the holes left by unused slots),
    /// counts finite tetrahedra and computes one incident tetrahedron per vertex.
    fn finish(&mut self, used: usize, mut free: Vec<u32>) {
        free.sort_unstable();
        free.dedup();
        let holes: Vec<u32> = free.into_iter().filter(|&t| (t as usize) < used).collect();
        self.fill_holes(used, &holes);
        // no shrink_to_fit: for a 32-byte aligned type the allocator cannot shrink in place, it
        // would copy the whole array (a transient doubling of the peak memory); the initial
        // estimate leaves only a few percent of slack anyway.
        // lock bytes are only used while building
        self.flags = Vec::new();
        // back to input indices; one incident tetrahedron a vertex and the finite count, all in
        // one pass over the tetrahedra
        let order = &self.brio.order;
        // The incident tetrahedron is first recorded by internal id (tetrahedra are allocated
        // in insertion order, so these writes are local), then scattered to input ids once a
        // vertex: scattering from every tetrahedron corner would take ~27 random writes a
        // point instead of one.
        let mut inner = std::mem::take(&mut self.vtet);
        inner.clear();
        inner.resize(self.points.len(), insert::NO_TET);
        let mut n_finite = 0;
        for (t, tt) in self.tets.iter_mut().enumerate() {
            let mut finite = true;
            for x in tt.v.iter_mut() {
                if *x == IINF {
                    *x = INF;
                    finite = false;
                } else {
                    inner[*x as usize] = t as u32;
                    *x = order[*x as usize];
                }
            }
            n_finite += finite as usize;
        }
        self.n_finite = n_finite;
        permute_scatter(&mut inner, order);
        let mut vtet = inner;
        permute_scatter_in_place(&mut self.points, order);
        for d in self.dups.iter_mut() {
            d.index = order[d.index as usize];
            d.of = order[d.of as usize];
        }
        if self.canonical_duplicates() {
            vtet.iter_mut().for_each(|x| *x = insert::NO_TET);
            for (t, tt) in self.tets.iter().enumerate() {
                for &x in &tt.v {
                    if x != INF {
                        vtet[x as usize] = t as u32;
                    }
                }
            }
        }
        self.vtet = vtet;
        self.dups.sort_unstable();
    }

    /// Makes the lowest input index of each group of equal points its vertex (the copy inserted
    /// first depends on the insertion order; the perturbation does not, so only the labels move).
    /// Returns whether any vertex was relabelled.
    fn canonical_duplicates(&mut self) -> bool {
        if self.dups.is_empty() {
            return false;
        }
        let n = self.points.len();
        let mut rep: Vec<u32> = (0..n as u32).collect();
        for d in &self.dups {
            let r = &mut rep[d.of as usize];
            *r = (*r).min(d.index);
        }
        if !self.dups.iter().any(|d| rep[d.of as usize] != d.of) {
            return false;
        }
        self.tets.par_iter_mut().for_each(|t| {
            for x in t.v.iter_mut() {
                if *x != INF {
                    *x = rep[*x as usize];
                }
            }
        });
        for d in self.dups.iter_mut() {
            let r = rep[d.of as usize];
            if d.index == r {
                d.index = d.of;
            }
            d.of = r;
        }
        true
    }

    // ------------------------------------------------------------------ queries

    /// The input points (vertex `i` is point `i`).
    pub fn points(&self) -> &[DVec3] {
        &self.points
    }
    /// Number of input points.
    pub fn num_points(&self) -> usize {
        self.points.len()
    }
    /// Number of distinct points (= vertices).
    pub fn num_distinct(&self) -> usize {
        self.points.len() - self.dups.len()
    }
    /// Input points that coincide with an inserted one, sorted by index.
    pub fn duplicates(&self) -> &[Duplicate] {
        &self.dups
    }
    /// Is point `v` a vertex (not a duplicate)?
    pub fn is_vertex(&self, v: u32) -> bool {
        self.vtet[v as usize] != insert::NO_TET
    }
    /// Counters of the last construction.
    pub fn stats(&self) -> &BuildStats {
        &self.stats
    }
    /// Number of tetrahedra, infinite ones included.
    pub fn num_tets(&self) -> usize {
        self.tets.len()
    }
    /// Number of finite tetrahedra.
    pub fn num_finite_tets(&self) -> usize {
        self.n_finite
    }
    /// Vertices of tetrahedron `t` (may contain [`INF`]); positively oriented.
    #[inline]
    pub fn tet(&self, t: u32) -> [u32; 4] {
        self.tets[t as usize].v
    }
    /// Does tetrahedron `t` have the infinite vertex?
    #[inline]
    pub fn is_infinite(&self, t: u32) -> bool {
        self.tets[t as usize].v.contains(&INF)
    }
    /// The tetrahedron across face `f` (opposite vertex `f`) of `t`.
    #[inline]
    pub fn neighbor(&self, t: u32, f: usize) -> u32 {
        tet_of(self.tets[t as usize].n[f])
    }
    /// The face of `neighbor(t, f)` that is shared with `t`.
    #[inline]
    pub fn neighbor_face(&self, t: u32, f: usize) -> usize {
        insert::face_of(self.tets[t as usize].n[f])
    }
    /// The finite tetrahedra.
    pub fn finite_tets(&self) -> impl Iterator<Item = [u32; 4]> + '_ {
        self.tets.iter().map(|t| t.v).filter(|v| !v.contains(&INF))
    }
    /// One tetrahedron incident to vertex `v` (`None` for a duplicate).
    pub fn vertex_tet(&self, v: u32) -> Option<u32> {
        let t = self.vtet[v as usize];
        (t != insert::NO_TET).then_some(t)
    }

    /// Appends the tetrahedra incident to `v` (infinite ones included) to `out`.
    pub fn incident_tets(&self, v: u32, out: &mut Vec<u32>) {
        let start = out.len();
        let Some(t0) = self.vertex_tet(v) else {
            return;
        };
        // breadth-first over the tetrahedra around v, with a small open-addressing set on the
        // stack (a star has ~27 tetrahedra; a linear `contains` made this quadratic)
        let mut set = SmallSet::new();
        set.insert(t0, out, start);
        let mut i = start;
        while i < out.len() {
            let t = out[i];
            i += 1;
            let tv = self.tets[t as usize].v;
            for f in 0..4 {
                if tv[f] == v {
                    continue;
                }
                let m = self.neighbor(t, f);
                set.insert(m, out, start);
            }
        }
    }

    /// Appends the Delaunay neighbours of `v` (finite vertices, sorted, each once) to `out`;
    /// returns `true` when `v` is on the convex hull (adjacent to the infinite vertex).
    pub fn vertex_neighbors(&self, v: u32, out: &mut Vec<u32>) -> bool {
        self.neighbors_into(v, &mut Vec::with_capacity(32), out)
    }

    /// [`Triangulation::vertex_neighbors`] with a caller-owned scratch buffer for the incident
    /// tetrahedra (no allocation per vertex in loops).
    fn neighbors_into(&self, v: u32, tets: &mut Vec<u32>, out: &mut Vec<u32>) -> bool {
        tets.clear();
        self.incident_tets(v, tets);
        let start = out.len();
        let mut hull = false;
        for &t in tets.iter() {
            for &x in &self.tets[t as usize].v {
                if x == INF {
                    hull = true;
                } else if x != v {
                    out.push(x);
                }
            }
        }
        out[start..].sort_unstable();
        let mut w = start;
        for i in start..out.len() {
            if w == start || out[i] != out[w - 1] {
                out[w] = out[i];
                w += 1;
            }
        }
        out.truncate(w);
        hull
    }

    /// Is `v` a vertex of the convex hull?
    pub fn is_hull_vertex(&self, v: u32) -> bool {
        let mut tets = Vec::with_capacity(32);
        self.incident_tets(v, &mut tets);
        tets.iter().any(|&t| self.is_infinite(t))
    }

    /// The Delaunay graph as compressed adjacency lists (computed in parallel; buffers are per
    /// block of vertices, not per vertex).
    pub fn adjacency(&self) -> Adjacency {
        const BLOCK: usize = 4096;
        let n = self.points.len();
        let parts: Vec<(Vec<u32>, Vec<u32>)> = (0..n.div_ceil(BLOCK))
            .into_par_iter()
            .map(|b| {
                let (lo, hi) = (b * BLOCK, ((b + 1) * BLOCK).min(n));
                let mut tets = Vec::with_capacity(64);
                let mut nbrs = Vec::with_capacity((hi - lo) * 15);
                let mut lens = Vec::with_capacity(hi - lo);
                for v in lo as u32..hi as u32 {
                    let s = nbrs.len();
                    if self.vertex_tet(v).is_some() {
                        self.neighbors_into(v, &mut tets, &mut nbrs);
                    }
                    lens.push((nbrs.len() - s) as u32);
                }
                (nbrs, lens)
            })
            .collect();
        Adjacency::from_blocks(n, parts)
    }

    /// Renumbers the tetrahedra in a canonical order: by their vertex ids sorted increasingly
    /// (the infinite vertex last), compared lexicographically. Tetrahedron ids then depend only
    /// on the triangulation, not on the insertion schedule (which varies with the thread
    /// count), so anything iterated in id order ([`Self::stars`] included) sums in a
    /// reproducible order. When the vertex ids follow a space-filling curve, the tetrahedra of
    /// neighbouring vertices also end up close in memory.
    ///
    /// Cost: one counting pass by smallest vertex, a small sort per vertex, and one gather of
    /// the tetrahedra (measured with 50k points on 2 cores: see `docs/decisions/0003-clipping.md`).
    /// Each tetrahedron keeps its vertex rotation, so the orientation is unchanged.
    pub fn sort_tets(&mut self) {
        let m = self.tets.len();
        let n = self.points.len();
        let keys: Vec<[u32; 4]> = self
            .tets
            .par_iter()
            .map(|t| {
                let mut v = t.v;
                v.sort_unstable();
                v
            })
            .collect();
        // bucket by smallest vertex (always finite), stable, then sort each bucket
        let mut start = vec![0u32; n + 1];
        for k in &keys {
            start[k[0] as usize + 1] += 1;
        }
        for v in 0..n {
            start[v + 1] += start[v];
        }
        let mut perm = vec![0u32; m];
        {
            let mut fill = start.clone();
            for (t, k) in keys.iter().enumerate() {
                let f = &mut fill[k[0] as usize];
                perm[*f as usize] = t as u32;
                *f += 1;
            }
        }
        // the buckets' sorts in parallel, over blocks of vertices (disjoint slices of `perm`)
        const BLOCK: usize = 2048;
        let mut blocks: Vec<(usize, &mut [u32])> = Vec::with_capacity(n.div_ceil(BLOCK));
        let mut rest: &mut [u32] = &mut perm;
        for lo in (0..n).step_by(BLOCK) {
            let hi = (lo + BLOCK).min(n);
            let (b, r) = rest.split_at_mut((start[hi] - start[lo]) as usize);
            blocks.push((lo, b));
            rest = r;
        }
        blocks.into_par_iter().for_each(|(lo, b)| {
            let base = start[lo];
            let hi = (lo + BLOCK).min(n);
            for v in lo..hi {
                let s = &mut b[(start[v] - base) as usize..(start[v + 1] - base) as usize];
                // the smallest vertex is the bucket's: compare the other three
                let key = |t: u32| {
                    let k = keys[t as usize];
                    (k[1] as u128) << 64 | (k[2] as u128) << 32 | k[3] as u128
                };
                // insertion sort: buckets hold about 7 tetrahedra
                for a in 1..s.len() {
                    let x = s[a];
                    let kx = key(x);
                    let mut b = a;
                    while b > 0 && key(s[b - 1]) > kx {
                        s[b] = s[b - 1];
                        b -= 1;
                    }
                    s[b] = x;
                }
            }
        });
        let mut new_id = vec![0u32; m];
        for (k, &t) in perm.iter().enumerate() {
            new_id[t as usize] = k as u32;
        }
        let old = &self.tets;
        let tets: Vec<Tet> = perm
            .par_iter()
            .map(|&t| {
                let mut x = old[t as usize];
                for e in x.n.iter_mut() {
                    *e = enc(new_id[tet_of(*e) as usize], insert::face_of(*e));
                }
                x
            })
            .collect();
        self.tets = tets;
        for t in self.vtet.iter_mut() {
            if *t != insert::NO_TET {
                *t = new_id[*t as usize];
            }
        }
    }

    /// For every vertex, its incident tetrahedra (finite and infinite), in increasing id, as
    /// compressed lists: one counting pass over the tetrahedra, cheaper than
    /// [`Self::incident_tets`] per vertex when all stars are wanted (4 bytes a tetrahedron
    /// corner, about 108 bytes a point).
    pub fn stars(&self) -> Adjacency {
        let n = self.points.len();
        let mut offsets = vec![0u32; n + 1];
        for t in &self.tets {
            for &x in &t.v {
                if x != INF {
                    offsets[x as usize + 1] += 1;
                }
            }
        }
        for v in 0..n {
            offsets[v + 1] += offsets[v];
        }
        let mut fill = offsets.clone();
        let mut neighbors = vec![0u32; offsets[n] as usize];
        for (ti, t) in self.tets.iter().enumerate() {
            for &x in &t.v {
                if x != INF {
                    let f = &mut fill[x as usize];
                    neighbors[*f as usize] = ti as u32;
                    *f += 1;
                }
            }
        }
        Adjacency { offsets, neighbors }
    }

    /// [`Self::adjacency`] computed from precomputed [`Self::stars`] (faster when the stars
    /// are needed anyway).
    pub fn adjacency_from_stars(&self, stars: &Adjacency) -> Adjacency {
        let n = self.points.len();
        const BLOCK: usize = 4096;
        let parts: Vec<(Vec<u32>, Vec<u32>)> = (0..n.div_ceil(BLOCK))
            .into_par_iter()
            .map_init(
                // `seen[w] == v + 1`: `w` is already a neighbour of `v` (a stamp per vertex, so
                // the array is never cleared; zeroed pages come lazily from the allocator)
                || vec![0u32; n],
                |seen, b| {
                    let (lo, hi) = (b * BLOCK, ((b + 1) * BLOCK).min(n));
                    let mut nbrs = Vec::with_capacity((hi - lo) * 15);
                    let mut lens = Vec::with_capacity(hi - lo);
                    // each neighbour appears in several tetrahedra of the star: keep its first
                    // appearance, then sort the ~15 survivors
                    for v in lo as u32..hi as u32 {
                        let s = nbrs.len();
                        for &t in stars.of(v) {
                            for &w in &self.tets[t as usize].v {
                                if w != v && w != INF && seen[w as usize] != v + 1 {
                                    seen[w as usize] = v + 1;
                                    nbrs.push(w);
                                }
                            }
                        }
                        nbrs[s..].sort_unstable();
                        lens.push((nbrs.len() - s) as u32);
                    }
                    (nbrs, lens)
                },
            )
            .collect();
        Adjacency::from_blocks(n, parts)
    }

    /// Every finite Delaunay edge once, as `[a, b]` with `a < b`, sorted.
    pub fn edges(&self) -> Vec<[u32; 2]> {
        let adj = self.adjacency();
        let mut out = Vec::with_capacity(adj.neighbors.len() / 2);
        for v in 0..self.points.len() as u32 {
            for &w in adj.of(v) {
                if v < w {
                    out.push([v, w]);
                }
            }
        }
        out
    }

    /// Exhaustive validity check (exact): see [`ValidationError`].
    pub fn validate(&self) -> Result<(), ValidationError> {
        validate::validate(self)
    }

    /// Raw neighbour array (encoded `tet << 2 | face`), for the validation module.
    pub(crate) fn raw_neighbors(&self, t: usize) -> [u32; 4] {
        self.tets[t].n
    }
}

/// A vector of `cap` all-zero tetrahedra straight from `alloc_zeroed` (lazily zeroed pages).
fn zeroed_tets(cap: usize) -> Vec<Tet> {
    let layout = std::alloc::Layout::array::<Tet>(cap).expect("tetrahedron storage size");
    if layout.size() == 0 {
        return Vec::new();
    }
    // SAFETY: `Tet` is plain `u32` data, for which all-zero bytes are a valid value; the memory
    // comes from the global allocator with exactly the layout `Vec<Tet>` uses for `cap`
    // elements, so `from_raw_parts` may take ownership of it.
    unsafe {
        let p = std::alloc::alloc_zeroed(layout) as *mut Tet;
        if p.is_null() {
            std::alloc::handle_alloc_error(layout);
        }
        Vec::from_raw_parts(p, cap, cap)
    }
}

/// `a[i] <- a[order[i]]` (`order` is a permutation), into a new buffer: the reads are
/// independent, so the memory system overlaps their cache misses, where in-place cycle
/// following waits for dependent misses (measured, 10^6 points of 24 bytes in random order:
/// 25-30 ms against 68-72 ms in place). Used before the tetrahedra are allocated, so the
/// transient copy does not raise the peak memory.
fn permute_gather<T: Copy>(a: &mut Vec<T>, order: &[u32]) {
    debug_assert_eq!(a.len(), order.len());
    let b: Vec<T> = order.iter().map(|&k| a[k as usize]).collect();
    *a = b;
}

/// `a[order[i]] <- a[i]` (the inverse of [`permute_gather`]), into a new buffer (for small
/// elements; see [`permute_scatter_in_place`]).
fn permute_scatter<T: Copy + Default>(a: &mut Vec<T>, order: &[u32]) {
    debug_assert_eq!(a.len(), order.len());
    let mut b = vec![T::default(); a.len()];
    for (&k, &x) in order.iter().zip(a.iter()) {
        b[k as usize] = x;
    }
    *a = b;
}

/// In place: `a[order[i]] <- a[i]`, by cycle following. Slower than [`permute_scatter`]
/// (~70 ms against ~28 ms for 10^6 points) but with no copy: it runs while the tetrahedra are
/// allocated, where a copy of the points would add 24 bytes a point to the peak memory.
fn permute_scatter_in_place<T: Copy>(a: &mut [T], order: &[u32]) {
    let n = a.len();
    let mut done = vec![0u64; n.div_ceil(64)];
    for i in 0..n {
        if done[i / 64] >> (i % 64) & 1 != 0 {
            continue;
        }
        // the cycle i -> order[i] -> order[order[i]] ...
        let mut carry = a[i];
        let mut j = order[i] as usize;
        done[i / 64] |= 1 << (i % 64);
        while j != i {
            std::mem::swap(&mut a[j], &mut carry);
            done[j / 64] |= 1 << (j % 64);
            j = order[j] as usize;
        }
        a[i] = carry;
    }
}

/// The error for input without a tetrahedron: too few distinct points, else `flat`.
fn degenerate(pts: &[DVec3], flat: BuildError) -> BuildError {
    match count_distinct(pts) {
        distinct @ 0..=3 => BuildError::TooFewDistinct { distinct },
        _ => flat,
    }
}

fn count_distinct(pts: &[DVec3]) -> usize {
    let mut v: Vec<[u64; 3]> = pts
        .iter()
        .map(|p| [p.x.to_bits(), p.y.to_bits(), p.z.to_bits()])
        .map(|[x, y, z]| {
            // +0.0 and -0.0 are the same point
            let f = |b: u64| if b == 1u64 << 63 { 0 } else { b };
            [f(x), f(y), f(z)]
        })
        .collect();
    v.sort_unstable();
    v.dedup();
    v.len()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn permutations_roundtrip() {
        let mut r = sort::Rng::new(5);
        let n = 1000;
        let mut order: Vec<u32> = (0..n as u32).collect();
        for i in (1..n).rev() {
            let j = r.below(i + 1);
            order.swap(i, j);
        }
        let orig: Vec<u64> = (0..n as u64).map(|i| i * 7 + 1).collect();
        let mut a = orig.clone();
        permute_gather(&mut a, &order);
        for i in 0..n {
            assert_eq!(a[i], orig[order[i] as usize]);
        }
        let mut b = a.clone();
        permute_scatter(&mut a, &order);
        assert_eq!(a, orig);
        permute_scatter_in_place(&mut b, &order);
        assert_eq!(b, orig);
    }
}
