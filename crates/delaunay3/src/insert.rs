//! The incremental kernel: point location by a visibility walk, Bowyer-Watson cavity search with
//! exact predicates and symbolic perturbation, and re-triangulation of the cavity.
//!
//! # Storage
//! Tetrahedron `t` has vertices `tv[t]` and neighbours `tn[t]`; face `i` is opposite vertex `i`.
//! A neighbour is stored as `tet << 2 | face` (the face of the neighbour that points back), so
//! adjacency updates never search. The infinite vertex is [`INF`]: a tetrahedron holding it is
//! *infinite*, and its orientation is the one it would have if `INF` were a point far beyond its
//! finite facet (so `orient3d` with `INF` replaced by `p` is positive iff `p` lies strictly
//! outside that hull facet).
//!
//! # Concurrency
//! The same kernel runs sequentially and in parallel. In parallel mode, every tetrahedron that a
//! worker reads or writes is first locked with a compare-and-swap on its flag byte (owner tag in
//! the high bits, conflict mark in the low two bits); a worker that meets a tetrahedron locked by
//! another gives the point up ([`Abort::Locked`]) before it has written anything, and the point
//! is inserted later, sequentially. That discipline is what makes the raw-pointer accesses below
//! free of data races: a tetrahedron's `tv`/`tn` entries are only touched by the worker holding
//! its lock, and lock/unlock are acquire/release operations.

use geom_predicates::{
    insphere_exact, insphere_filtered, insphere_sos_perturbed, lex_ranks, orient3d_exact,
    orient3d_filtered, FaceOrientFilter, LatticeScale, Sign,
};
use glam::DVec3;
use std::sync::atomic::{AtomicU8, AtomicUsize, Ordering};

use crate::sort::Rng;

/// The infinite vertex, as stored during construction (vertex ids use the low 28 bits; the
/// public value is [`crate::INF`]).
pub const INF: u32 = 0x0FFF_FFFF;
/// The vertex-id bits of `v[0]`; bits 28-29 hold the conflict mark of the tetrahedron while an
/// insertion runs (no separate mark array: one cache miss less a visited tetrahedron).
const VMASK: u32 = 0x0FFF_FFFF;
const MARK_SHIFT: u32 = 28;
/// "No tetrahedron".
pub const NO_TET: u32 = u32::MAX;

const CONFLICT: u8 = 1;
const OUTSIDE: u8 = 2;
/// Fresh slots a parallel worker takes from the shared counter at a time.
const CHUNK: usize = 256;

/// `tet << 2 | face`.
#[inline(always)]
pub fn enc(t: u32, f: usize) -> u32 {
    (t << 2) | f as u32
}
/// Tetrahedron of an encoded neighbour.
#[inline(always)]
pub fn tet_of(e: u32) -> u32 {
    e >> 2
}
/// Face of an encoded neighbour.
#[inline(always)]
pub fn face_of(e: u32) -> usize {
    (e & 3) as usize
}

/// Why an insertion did not happen.
#[derive(Copy, Clone, Debug, PartialEq, Eq)]
pub enum Abort {
    /// Parallel mode: a tetrahedron was locked by another worker.
    Locked,
    /// No free slot left in the preallocated storage.
    Full,
}

/// What an insertion did.
#[derive(Copy, Clone, Debug, PartialEq, Eq)]
pub enum Inserted {
    /// The point is now a vertex.
    Vertex,
    /// The point coincides with this existing vertex and was not inserted.
    Duplicate(u32),
}

/// One tetrahedron: vertices and encoded neighbours side by side, 32-byte aligned, so that a
/// visit costs one cache-line fill instead of two.
#[derive(Copy, Clone, Debug, Default, PartialEq, Eq)]
#[repr(C, align(32))]
pub struct Tet {
    /// Vertices (face `i` is opposite `v[i]`).
    pub v: [u32; 4],
    /// Neighbours, `tet << 2 | back face`.
    pub n: [u32; 4],
}

/// Raw view of the storage shared by the workers.
#[derive(Copy, Clone)]
pub struct Store {
    pub tets: *mut Tet,
    pub flags: *const AtomicU8,
    pub pts: *const DVec3,
    pub cap: usize,
    /// Set when every input coordinate is a small multiple of a power of two: exact arithmetic
    /// then runs in `i128` (see `geom_predicates::LatticeScale`).
    pub lattice: Option<LatticeScale>,
}

// SAFETY: see the module documentation: every access through these pointers is made by the
// worker that holds the tetrahedron's lock (parallel mode) or by the only worker (sequential).
unsafe impl Send for Store {}
unsafe impl Sync for Store {}

/// One inserting thread's state and scratch buffers.
pub struct Worker<'a, const PAR: bool> {
    st: Store,
    next: &'a AtomicUsize,
    tag: u8,
    /// Free slots owned by this worker (parallel: already locked by it).
    pub free: Vec<u32>,
    touched: Vec<u32>,
    cavity: Vec<u32>,
    newv: Vec<([u32; 4], u32, u8)>,
    newt: Vec<u32>,
    hkeys: Vec<u64>,
    hvals: Vec<u32>,
    hused: Vec<u32>,
    /// Where the next walk starts.
    pub hint: u32,
    rng: Rng,
}

impl<'a, const PAR: bool> Worker<'a, PAR> {
    /// A worker (`PAR`: parallel mode, with locks). `tid` is 0 for the sequential worker;
    /// parallel workers use `1..=62`.
    pub fn new(st: Store, next: &'a AtomicUsize, tid: u8, hint: u32) -> Self {
        assert!(tid < 63);
        Worker {
            st,
            next,
            tag: if PAR { (tid + 1) << 2 } else { 0 },
            free: Vec::new(),
            touched: Vec::with_capacity(256),
            cavity: Vec::with_capacity(64),
            newv: Vec::with_capacity(128),
            newt: Vec::with_capacity(128),
            hkeys: vec![u64::MAX; 256],
            hvals: vec![0; 256],
            hused: Vec::with_capacity(256),
            hint,
            rng: Rng::new(0x5EED ^ tid as u64),
        }
    }

    /// Rebinds the worker to storage that was reallocated.
    pub fn rebind(&mut self, st: Store) {
        self.st = st;
    }

    #[inline(always)]
    fn tv(&self, t: u32) -> [u32; 4] {
        debug_assert!((t as usize) < self.st.cap);
        // SAFETY: t < cap, and the caller holds t (module docs).
        let mut v = unsafe { (*self.st.tets.add(t as usize)).v };
        v[0] &= VMASK;
        v
    }
    #[inline(always)]
    fn tn(&self, t: u32) -> [u32; 4] {
        debug_assert!((t as usize) < self.st.cap);
        // SAFETY: as for tv.
        unsafe { (*self.st.tets.add(t as usize)).n }
    }
    #[inline(always)]
    fn set_tv(&mut self, t: u32, v: [u32; 4]) {
        debug_assert!((t as usize) < self.st.cap);
        // SAFETY: t < cap and held by this worker.
        unsafe { (*self.st.tets.add(t as usize)).v = v }
    }
    #[inline(always)]
    fn set_tn(&mut self, t: u32, f: usize, e: u32) {
        debug_assert!((t as usize) < self.st.cap);
        // SAFETY: t < cap and held by this worker.
        unsafe { (*self.st.tets.add(t as usize)).n[f] = e }
    }
    /// Hints the cache about a tetrahedron that is about to be visited.
    #[inline(always)]
    fn prefetch(&self, t: u32) {
        #[cfg(target_arch = "x86_64")]
        // SAFETY: prefetching is a hint; the address is inside the allocation (t < cap).
        unsafe {
            use std::arch::x86_64::{_mm_prefetch, _MM_HINT_T0};
            _mm_prefetch::<_MM_HINT_T0>(self.st.tets.add(t as usize) as *const i8);
            if PAR {
                _mm_prefetch::<_MM_HINT_T0>(self.st.flags.add(t as usize) as *const i8);
            }
        }
        #[cfg(not(target_arch = "x86_64"))]
        let _ = t;
    }

    #[inline(always)]
    fn flag(&self, t: u32) -> &AtomicU8 {
        // SAFETY: t < cap.
        unsafe { &*self.st.flags.add(t as usize) }
    }
    #[inline(always)]
    fn pt(&self, v: u32) -> DVec3 {
        // SAFETY: v is a finite vertex index < number of points.
        unsafe { *self.st.pts.add(v as usize) }
    }
    #[inline(always)]
    fn mark_of(&self, t: u32) -> u8 {
        // SAFETY: t < cap and held by this worker.
        let v0 = unsafe { (*self.st.tets.add(t as usize)).v[0] };
        (v0 >> MARK_SHIFT) as u8 & 3
    }
    #[inline(always)]
    fn set_mark(&mut self, t: u32, m: u8) {
        // SAFETY: t < cap and held by this worker.
        unsafe {
            let v0 = &mut (*self.st.tets.add(t as usize)).v[0];
            *v0 = (*v0 & VMASK) | ((m as u32) << MARK_SHIFT);
        }
        // Sequential: the marks are cleared without a list: cavity tetrahedra are overwritten,
        // boundary ones are cleared when their back pointer is rewritten (and both explicitly on
        // an abort). Parallel: t is in `touched` since it was locked, and cleared on release.
    }

    #[inline(always)]
    fn clear_mark(&mut self, t: u32) {
        // SAFETY: t < cap and held by this worker.
        unsafe { (*self.st.tets.add(t as usize)).v[0] &= VMASK }
    }

    /// Locks `t` for this worker (always succeeds sequentially).
    #[inline(always)]
    fn acquire(&mut self, t: u32) -> bool {
        if !PAR {
            return true;
        }
        let f = self.flag(t);
        let cur = f.load(Ordering::Relaxed);
        if cur == self.tag {
            return true;
        }
        if cur != 0 {
            return false;
        }
        if f.compare_exchange(0, self.tag, Ordering::Acquire, Ordering::Relaxed)
            .is_ok()
        {
            self.touched.push(t);
            true
        } else {
            false
        }
    }

    /// Clears the marks, and in parallel mode releases every lock.
    fn release_all(&mut self) {
        let ord = if PAR {
            Ordering::Release
        } else {
            Ordering::Relaxed
        };
        for &t in &self.touched {
            // SAFETY: t < cap and held by this worker until the store below.
            unsafe {
                (*self.st.tets.add(t as usize)).v[0] &= VMASK;
                if PAR {
                    (*self.st.flags.add(t as usize)).store(0, ord);
                }
            }
        }
        self.touched.clear();
    }

    #[inline(always)]
    fn orient_with(&self, v: [u32; 4], i: usize, p: DVec3) -> Sign {
        let mut q = [DVec3::ZERO; 4];
        for k in 0..4 {
            q[k] = if k == i { p } else { self.pt(v[k]) };
        }
        self.orient(q)
    }

    /// Exact orientation (filter, then lattice integers or adaptive expansions).
    #[inline(always)]
    fn orient(&self, q: [DVec3; 4]) -> Sign {
        if let Some(s) = orient3d_filtered(q[0], q[1], q[2], q[3]) {
            return s;
        }
        match self.st.lattice {
            Some(l) => l.orient3d(q[0], q[1], q[2], q[3]),
            None => orient3d_exact(q[0], q[1], q[2], q[3]),
        }
    }

    /// Visibility walk from the hint to a tetrahedron whose closure contains `p`, or to an
    /// infinite tetrahedron whose hull facet `p` sees strictly. The result is locked.
    pub fn locate(&mut self, p: DVec3) -> Result<u32, Abort> {
        let mut t = self.hint;
        if !self.acquire(t) {
            return Err(Abort::Locked);
        }
        let mut prev = NO_TET;
        let mut steps = 0usize;
        'walk: loop {
            steps += 1;
            debug_assert!(steps < 10_000_000, "walk does not terminate");
            let v = self.tv(t);
            let n = self.tn(t);
            if let Some(k) = v.iter().position(|&x| x == INF) {
                if prev != NO_TET {
                    return Ok(t);
                }
                let m = tet_of(n[k]);
                if !self.acquire(m) {
                    return Err(Abort::Locked);
                }
                self.release_last_before(t, m);
                // not a visibility step: the facet towards the hint must be tested too
                prev = NO_TET;
                t = m;
                continue;
            }
            // the four orientations share the differences to p and one error bound
            let filter = FaceOrientFilter::new(
                [self.pt(v[0]), self.pt(v[1]), self.pt(v[2]), self.pt(v[3])],
                p,
            );
            let r = self.rng.next_u64() as usize;
            for s in 0..4 {
                let i = (r + s) & 3;
                let nb = tet_of(n[i]);
                if nb == prev {
                    continue;
                }
                let o = match filter.orient(i) {
                    Some(o) => o,
                    None => self.orient_with(v, i, p),
                };
                if o == Sign::Negative {
                    if !self.acquire(nb) {
                        return Err(Abort::Locked);
                    }
                    self.release_last_before(t, nb);
                    prev = t;
                    t = nb;
                    continue 'walk;
                }
            }
            return Ok(t);
        }
    }

    /// Parallel walk: after locking `next`, drop the lock on `cur` (hand over hand).
    #[inline(always)]
    fn release_last_before(&mut self, cur: u32, next: u32) {
        if PAR {
            // touched ends with [.., cur, next] when both were locked during this walk
            let n = self.touched.len();
            if n >= 2 && self.touched[n - 1] == next && self.touched[n - 2] == cur {
                self.touched.swap_remove(n - 2);
                self.flag(cur).store(0, Ordering::Release);
            }
        }
    }

    #[inline(always)]
    fn conflict_finite(&self, v: [u32; 4], p: DVec3) -> bool {
        let q = [
            self.pt(v[0]),
            self.pt(v[1]),
            self.pt(v[2]),
            self.pt(v[3]),
            p,
        ];
        match insphere_filtered(q[0], q[1], q[2], q[3], q[4]) {
            Some(s) => s == Sign::Positive,
            None => self.conflict_exact(q),
        }
    }

    #[cold]
    #[inline(never)]
    fn conflict_exact(&self, q: [DVec3; 5]) -> bool {
        // Symbolic perturbation by lexicographic rank of the coordinates: the triangulation of
        // a degenerate set depends only on the set (not on indices, order, seed, threads, or
        // which copy of a repeated point was kept).
        let s = match self.st.lattice {
            Some(l) => match l.insphere(q) {
                Sign::Zero => l.insphere_perturbed(q, lex_ranks(&q)),
                s => s,
            },
            None => match insphere_exact(q[0], q[1], q[2], q[3], q[4]) {
                Sign::Zero => insphere_sos_perturbed(q, lex_ranks(&q)),
                s => s,
            },
        };
        s == Sign::Positive
    }

    /// Is tetrahedron `t` (held) in conflict with `p`?
    #[inline]
    fn conflict(&mut self, t: u32, p: DVec3) -> Result<bool, Abort> {
        let v = self.tv(t);
        match v.iter().position(|&x| x == INF) {
            None => Ok(self.conflict_finite(v, p)),
            Some(k) => match self.orient_with(v, k, p) {
                Sign::Positive => Ok(true),
                Sign::Negative => Ok(false),
                Sign::Zero => {
                    // p on the plane of the hull facet: in conflict iff it is in the
                    // (perturbed) circumcircle of the facet, i.e. iff the finite tetrahedron
                    // behind the facet is in conflict.
                    let m = tet_of(self.tn(t)[k]);
                    if !self.acquire(m) {
                        return Err(Abort::Locked);
                    }
                    match self.mark_of(m) {
                        CONFLICT => Ok(true),
                        OUTSIDE => Ok(false),
                        _ => Ok(self.conflict_finite(self.tv(m), p)),
                    }
                }
            },
        }
    }

    #[inline]
    fn fresh(&mut self) -> Result<u32, Abort> {
        if let Some(t) = self.free.pop() {
            return Ok(t);
        }
        if PAR {
            Err(Abort::Full) // refilled by the caller in chunks, see `refill`
        } else {
            // The sequential worker never runs beside the parallel ones, so a plain load and
            // store suffice (a `fetch_add` is a locked instruction, ~7 of them an insertion).
            let t = self.next.load(Ordering::Relaxed);
            if t >= self.st.cap {
                return Err(Abort::Full);
            }
            self.next.store(t + 1, Ordering::Relaxed);
            Ok(t as u32)
        }
    }

    /// Parallel mode: takes a chunk of fresh slots from the shared counter.
    fn refill(&mut self) -> bool {
        let start = self.next.fetch_add(CHUNK, Ordering::Relaxed);
        let end = (start + CHUNK).min(self.st.cap);
        if start >= end {
            return false;
        }
        for t in (start..end).rev() {
            // fresh slots are unreachable by others: taking the lock cannot fail
            self.flag(t as u32).store(self.tag, Ordering::Relaxed);
            self.free.push(t as u32);
        }
        true
    }

    #[inline]
    fn hash_slot(&self, key: u64) -> usize {
        let h = key.wrapping_mul(0x9E37_79B9_7F4A_7C15);
        (h >> 32) as usize & (self.hkeys.len() - 1)
    }

    /// Links face `g` of new tet `t` to the other new tet that shares edge `key`.
    #[inline]
    fn link(&mut self, key: u64, t: u32, g: usize) {
        let mask = self.hkeys.len() - 1;
        let mut s = self.hash_slot(key);
        loop {
            // SAFETY: s is masked by len - 1 (the length is a power of two)
            let k = unsafe { *self.hkeys.get_unchecked(s) };
            if k == key {
                // SAFETY: as above; hvals has the length of hkeys
                let e = unsafe { *self.hvals.get_unchecked(s) };
                self.set_tn(t, g, e);
                self.set_tn(tet_of(e), face_of(e), enc(t, g));
                // the entry stays: every edge is matched exactly once, and leaving it keeps the
                // probe chains intact without a tombstone write
                return;
            }
            if k == u64::MAX {
                // SAFETY: as above
                unsafe {
                    *self.hkeys.get_unchecked_mut(s) = key;
                    *self.hvals.get_unchecked_mut(s) = enc(t, g);
                }
                self.hused.push(s as u32);
                return;
            }
            s = (s + 1) & mask;
        }
    }

    /// Inserts point `pi` (coordinates `p`).
    pub fn insert(&mut self, pi: u32, p: DVec3) -> Result<Inserted, Abort> {
        let r = self.insert_inner(pi, p);
        if r.is_err() && !PAR {
            // the cavity and its boundary were marked but not rebuilt
            for i in 0..self.cavity.len() {
                let t = self.cavity[i];
                self.clear_mark(t);
            }
            for i in 0..self.newv.len() {
                let t = tet_of(self.newv[i].1);
                self.clear_mark(t);
            }
        }
        self.release_all();
        r
    }

    fn insert_inner(&mut self, pi: u32, p: DVec3) -> Result<Inserted, Abort> {
        let t0 = self.locate(p)?;
        let v0 = self.tv(t0);
        if !v0.contains(&INF) {
            for &x in &v0 {
                if self.pt(x) == p {
                    return Ok(Inserted::Duplicate(x));
                }
            }
        }
        // --- cavity: tetrahedra whose (perturbed) circumsphere contains p
        self.cavity.clear();
        self.newv.clear();
        self.set_mark(t0, CONFLICT);
        self.cavity.push(t0);
        for &e in &self.tn(t0) {
            self.prefetch(tet_of(e));
        }
        // the cavity list is the BFS queue
        let mut head = 0;
        while head < self.cavity.len() {
            let c = self.cavity[head];
            head += 1;
            let n = self.tn(c);
            // the new tetrahedron on a boundary face (c, f) is c with v[f] replaced by p:
            // record it now, while c is in cache (the slots are overwritten only later)
            let vc = self.tv(c);
            for f in 0..4 {
                let m = tet_of(n[f]);
                if !self.acquire(m) {
                    return Err(Abort::Locked);
                }
                match self.mark_of(m) {
                    CONFLICT => {}
                    OUTSIDE => {
                        let mut v = vc;
                        v[f] = pi;
                        self.newv.push((v, n[f], f as u8));
                    }
                    _ => {
                        if self.conflict(m, p)? {
                            // m's record is in cache now: start fetching its neighbours,
                            // which the BFS visits after the rest of c's
                            for &e in &self.tn(m) {
                                self.prefetch(tet_of(e));
                            }
                            self.set_mark(m, CONFLICT);
                            self.cavity.push(m);
                        } else {
                            self.set_mark(m, OUTSIDE);
                            let mut v = vc;
                            v[f] = pi;
                            self.newv.push((v, n[f], f as u8));
                        }
                    }
                }
            }
        }
        // --- slots: reuse the cavity, then fresh ones
        let nb = self.newv.len();
        self.newt.clear();
        let reuse = self.cavity.len().min(nb);
        self.newt.extend_from_slice(&self.cavity[..reuse]);
        while self.newt.len() < nb {
            match self.fresh() {
                Ok(t) => self.newt.push(t),
                Err(Abort::Full) if PAR && self.refill() => {}
                Err(e) => {
                    // give the fresh slots back
                    for &t in &self.newt[reuse..] {
                        self.free.push(t);
                    }
                    return Err(e);
                }
            }
        }
        if PAR {
            // fresh slots were locked when taken; release them with the rest
            for i in reuse..nb {
                let t = self.newt[i];
                self.touched.push(t);
            }
        }
        // --- hash table large enough for the 3 nb / 2 edges
        let need = (nb * 3).next_power_of_two().max(64) * 2;
        if self.hkeys.len() < need {
            self.hkeys = vec![u64::MAX; need];
            self.hvals = vec![0; need];
        }
        for i in 0..nb {
            let (v, outer, f) = self.newv[i];
            let f = f as usize;
            let t = self.newt[i];
            self.set_tv(t, v);
            self.set_tn(t, f, outer);
            self.set_tn(tet_of(outer), face_of(outer), enc(t, f));
            if !PAR {
                self.clear_mark(tet_of(outer));
            }
            for g in 0..4 {
                if g == f {
                    continue;
                }
                // the two vertices other than v[f] (= pi) and v[g]
                let (a, b) = match (f.min(g), f.max(g)) {
                    (0, 1) => (v[2], v[3]),
                    (0, 2) => (v[1], v[3]),
                    (0, 3) => (v[1], v[2]),
                    (1, 2) => (v[0], v[3]),
                    (1, 3) => (v[0], v[2]),
                    _ => (v[0], v[1]),
                };
                let key = ((a.min(b) as u64) << 32) | a.max(b) as u64;
                self.link(key, t, g);
            }
        }
        // surplus cavity slots (a star with fewer tetrahedra than the cavity) are freed; in
        // parallel mode they stay locked by this worker while they sit in its free list
        for i in reuse..self.cavity.len() {
            let t = self.cavity[i];
            self.set_tv(t, [INF; 4]);
            self.free.push(t);
            if PAR {
                if let Some(k) = self.touched.iter().position(|&x| x == t) {
                    self.touched.swap_remove(k);
                }
                self.flag(t).store(self.tag, Ordering::Relaxed);
            }
        }
        for &s in &self.hused {
            self.hkeys[s as usize] = u64::MAX;
        }
        self.hused.clear();
        self.hint = self.newt[nb - 1];
        Ok(Inserted::Vertex)
    }
}
