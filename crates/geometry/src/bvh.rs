//! A bounding-volume hierarchy of axis-aligned boxes over items (triangles, points, ...).
//!
//! The hierarchy knows only the items' boxes; what an item *is* stays with the caller, who is
//! handed item indices (positions in the slice of boxes given to [`Bvh::build`]). Two queries:
//!
//! - [`Bvh::visit`]: every leaf whose box and ancestors' boxes pass a caller's test (ray
//!   crossings of `voronoi-clip`'s exact inside test, box–box overlap of its self-intersection
//!   test);
//! - [`Bvh::nearest`] / [`Bvh::nearest_within`]: the item nearest to a point for a caller's
//!   distance, near-child-first with pruning of boxes farther than the best so far (the
//!   closest-point queries of the surface accuracy metrics, thesis section 5.3.3).
//!
//! Build: median splits of the box centres along the longest axis, leaves of at most
//! [`LEAF`] items; `O(n log n)`, deterministic, depth `ceil(log2(n / LEAF)) + 1`.

use glam::DVec3;

/// Items per leaf (at most).
pub const LEAF: usize = 4;

/// Depth bound of the traversal stacks: a median-split tree over `u32` items has depth at most
/// 31, so 64 never overflows.
const STACK: usize = 64;

/// A node of a [`Bvh`]: its box; an inner node (`count == 0`) has its left child next in the
/// node array and its right child at `first`; a leaf (`count > 0`) holds the items
/// `order[first..first + count]` (see [`Bvh::order`]).
#[derive(Copy, Clone, Debug, PartialEq)]
pub struct Node {
    /// Lower corner of the box (the union of the items' boxes below the node).
    pub lo: DVec3,
    /// Upper corner of the box.
    pub hi: DVec3,
    /// Leaf: start of its items in [`Bvh::order`]; inner node: index of the right child.
    pub first: u32,
    /// Leaf: number of items (`1..=LEAF`); inner node: 0.
    pub count: u32,
}

/// The hierarchy: nodes in depth-first order (root first), item indices in leaf order. Serves
/// the closest-point queries of the accuracy metrics (thesis 5.3.3) and `voronoi-clip`'s exact
/// inside and self-intersection tests of the clipped volume (thesis 6.1).
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Bvh {
    nodes: Vec<Node>,
    order: Vec<u32>,
}

/// Squared Euclidean distance from `p` to the box `[lo, hi]` (0 inside; NaN for a NaN `p`).
///
/// Computed axis by axis as `max(lo - p, 0, p - hi)`, squared and summed in the order
/// `x, y, z`: for a point item `q` (a box with `lo = hi = q`) it equals
/// `(q - p).length_squared()` exactly, and for an item inside its box it never exceeds the
/// floating-point squared distance to it (rounding is monotone), which is what
/// [`Bvh::nearest`] needs for its results to equal a brute-force search.
#[inline]
pub fn box_dist2(p: DVec3, lo: DVec3, hi: DVec3) -> f64 {
    let d = (lo - p).max(p - hi).max(DVec3::ZERO);
    d.x * d.x + d.y * d.y + d.z * d.z
}

impl Bvh {
    /// Builds the hierarchy over the boxes `(lo, hi)`: median splits along the longest axis
    /// (among those with `split_axes[axis]`) of the box centres. Deterministic: ties of centre
    /// coordinates are broken by item index.
    ///
    /// Items are the indices into `boxes` (at most `u32::MAX` of them). Boxes with NaN corners
    /// are accepted (sorted by `total_cmp`) but are never entered by a query.
    pub fn build(boxes: &[(DVec3, DVec3)], split_axes: [bool; 3]) -> Bvh {
        let mut items: Vec<(u32, DVec3)> = boxes
            .iter()
            .enumerate()
            .map(|(i, (lo, hi))| (i as u32, (*lo + *hi) * 0.5))
            .collect();
        let mut bvh = Bvh {
            nodes: Vec::with_capacity(2 * boxes.len() / LEAF + 1),
            order: Vec::with_capacity(boxes.len()),
        };
        if !items.is_empty() {
            bvh.split(&mut items, boxes, split_axes);
        }
        bvh
    }

    /// Builds the subtree of `items` at the end of the node array; returns its box.
    fn split(
        &mut self,
        items: &mut [(u32, DVec3)],
        boxes: &[(DVec3, DVec3)],
        axes: [bool; 3],
    ) -> (DVec3, DVec3) {
        let at = self.nodes.len();
        if items.len() <= LEAF {
            let (mut lo, mut hi) = (DVec3::splat(f64::INFINITY), DVec3::splat(f64::NEG_INFINITY));
            for &(i, _) in items.iter() {
                let (a, b) = boxes[i as usize];
                lo = lo.min(a);
                hi = hi.max(b);
            }
            self.nodes.push(Node {
                lo,
                hi,
                first: self.order.len() as u32,
                count: items.len() as u32,
            });
            self.order.extend(items.iter().map(|&(i, _)| i));
            return (lo, hi);
        }
        let (mut clo, mut chi) = (DVec3::splat(f64::INFINITY), DVec3::splat(f64::NEG_INFINITY));
        for &(_, c) in items.iter() {
            clo = clo.min(c);
            chi = chi.max(c);
        }
        self.nodes.push(Node {
            lo: clo,
            hi: chi,
            first: 0,
            count: 0,
        });
        let ext = chi - clo;
        let mut axis = 0;
        let mut best = f64::NEG_INFINITY;
        for a in 0..3 {
            if axes[a] && ext[a] > best {
                best = ext[a];
                axis = a;
            }
        }
        let mid = items.len() / 2;
        items.select_nth_unstable_by(mid, |a, b| {
            a.1[axis].total_cmp(&b.1[axis]).then(a.0.cmp(&b.0))
        });
        let (left, right) = items.split_at_mut(mid);
        let (llo, lhi) = self.split(left, boxes, axes);
        self.nodes[at].first = self.nodes.len() as u32;
        let (rlo, rhi) = self.split(right, boxes, axes);
        let (lo, hi) = (llo.min(rlo), lhi.max(rhi));
        self.nodes[at].lo = lo;
        self.nodes[at].hi = hi;
        (lo, hi)
    }

    /// The nodes, root first (empty for no items).
    pub fn nodes(&self) -> &[Node] {
        &self.nodes
    }

    /// Item indices in leaf order: a leaf's items are `order()[first..first + count]`.
    pub fn order(&self) -> &[u32] {
        &self.order
    }

    /// Number of items.
    pub fn len(&self) -> usize {
        self.order.len()
    }

    /// No items?
    pub fn is_empty(&self) -> bool {
        self.order.is_empty()
    }

    /// The root box `(lo, hi)`, the union of all items' boxes; `None` without items.
    pub fn bounds(&self) -> Option<(DVec3, DVec3)> {
        self.nodes.first().map(|n| (n.lo, n.hi))
    }

    /// Calls `leaf(range)` for the leaf ranges (into [`Bvh::order`]) of every leaf whose node
    /// passes `enter(lo, hi)` along with all its ancestors. Left subtrees first.
    #[inline]
    pub fn visit(
        &self,
        mut enter: impl FnMut(DVec3, DVec3) -> bool,
        mut leaf: impl FnMut(std::ops::Range<usize>),
    ) {
        if self.nodes.is_empty() {
            return;
        }
        let mut stack: [u32; STACK] = [0; STACK];
        let mut top = 1usize;
        while top > 0 {
            top -= 1;
            let mut k = stack[top] as usize;
            loop {
                let n = &self.nodes[k];
                if !enter(n.lo, n.hi) {
                    break;
                }
                if n.count > 0 {
                    leaf(n.first as usize..(n.first + n.count) as usize);
                    break;
                }
                // inner: go left, remember right (depth <= log2(n) + 1 < 64)
                stack[top] = n.first;
                top += 1;
                k += 1;
            }
        }
    }

    /// The item nearest to `p`: `Some((item, d2))` with the least `d2 = dist2_to_item(item)`,
    /// ties broken towards the smaller item index; `None` without items or when every item's
    /// distance is NaN (NaN distances are skipped). Same as [`Bvh::nearest_within`] with an
    /// infinite bound.
    ///
    /// See [`Bvh::nearest_within`] for the contract on `dist2_to_item`.
    #[inline]
    pub fn nearest(&self, p: DVec3, dist2_to_item: impl FnMut(u32) -> f64) -> Option<(u32, f64)> {
        self.nearest_within(p, f64::INFINITY, dist2_to_item)
    }

    /// The item nearest to `p` among those with `dist2_to_item(item) <= max_d2`: the same
    /// answer as a brute-force minimum of `(d2, item)` over those items, found by a
    /// near-child-first traversal that skips every box with [`box_dist2`] greater than the
    /// best `d2` so far (or than `max_d2`).
    ///
    /// Contract: `dist2_to_item(i)` is a squared distance from `p` to something inside item
    /// `i`'s box, so that it is at least [`box_dist2`] of that box (true of a point of the
    /// box, or of the closest point on a triangle whose box was given to
    /// [`Bvh::build`], up to rounding of the caller's computation). Under it the result is
    /// exact; if it is violated, items in pruned boxes may be missed. Each item is evaluated at
    /// most once. A NaN `p` visits everything and returns `None` when the callback gives NaN.
    pub fn nearest_within(
        &self,
        p: DVec3,
        max_d2: f64,
        mut dist2_to_item: impl FnMut(u32) -> f64,
    ) -> Option<(u32, f64)> {
        let root = self.nodes.first()?;
        let mut best: Option<(u32, f64)> = None;
        let mut bound = max_d2;
        let mut stack: [(u32, f64); STACK] = [(0, 0.0); STACK];
        stack[0] = (0, box_dist2(p, root.lo, root.hi));
        let mut top = 1usize;
        while top > 0 {
            top -= 1;
            let (mut k, mut bd2) = stack[top];
            loop {
                // strict: a box at exactly the best distance may hold a tie of smaller index
                if bd2 > bound {
                    break;
                }
                let n = &self.nodes[k as usize];
                if n.count > 0 {
                    for &i in &self.order[n.first as usize..(n.first + n.count) as usize] {
                        let d2 = dist2_to_item(i);
                        if d2.is_nan() || d2 > bound {
                            continue;
                        }
                        let better = match best {
                            None => true,
                            Some((bi, bd)) => d2 < bd || (d2 == bd && i < bi),
                        };
                        if better {
                            best = Some((i, d2));
                            bound = d2;
                        }
                    }
                    break;
                }
                let (l, r) = (k + 1, n.first);
                let (nl, nr) = (&self.nodes[l as usize], &self.nodes[r as usize]);
                let (dl, dr) = (box_dist2(p, nl.lo, nl.hi), box_dist2(p, nr.lo, nr.hi));
                // descend into the nearer child, remember the farther (one entry per level)
                let (near, dn, far, df) = if dr < dl {
                    (r, dr, l, dl)
                } else {
                    (l, dl, r, dr)
                };
                if df.is_nan() || df <= bound {
                    stack[top] = (far, df);
                    top += 1;
                }
                k = near;
                bd2 = dn;
            }
        }
        best
    }
}

/// Points for nearest-neighbour queries: a [`Bvh`] over their degenerate boxes, the one
/// point index of the workspace (the animation's observations, template samples and clouds).
#[derive(Clone, Debug)]
pub struct PointBvh {
    points: Vec<DVec3>,
    bvh: Bvh,
}

impl PointBvh {
    /// An index of `points` (item `i` is `points[i]`).
    pub fn new(points: Vec<DVec3>) -> PointBvh {
        let boxes: Vec<(DVec3, DVec3)> = points.iter().map(|&p| (p, p)).collect();
        PointBvh {
            bvh: Bvh::build(&boxes, [true; 3]),
            points,
        }
    }

    /// The indexed points.
    pub fn points(&self) -> &[DVec3] {
        &self.points
    }

    /// The point nearest to `p` among those `keep` accepts: `(item, squared distance)`, ties
    /// towards the smaller item ([`Bvh::nearest_within`]); `None` when none is accepted.
    pub fn nearest_where(&self, p: DVec3, mut keep: impl FnMut(u32) -> bool) -> Option<(u32, f64)> {
        self.bvh.nearest_within(p, f64::MAX, |i| {
            if keep(i) {
                (self.points[i as usize] - p).length_squared()
            } else {
                f64::INFINITY
            }
        })
    }

    /// The point nearest to `p`: `(item, squared distance)`; `None` without points.
    pub fn nearest(&self, p: DVec3) -> Option<(u32, f64)> {
        self.nearest_where(p, |_| true)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn point_bvh_agrees_with_brute_force() {
        let mut rng = crate::rng::SplitMix64::new(7);
        let pts: Vec<DVec3> = (0..300)
            .map(|_| DVec3::new(rng.f64(), rng.f64(), rng.f64()))
            .collect();
        let index = PointBvh::new(pts.clone());
        for _ in 0..200 {
            let q = DVec3::new(rng.f64(), rng.f64(), rng.f64()) * 1.4 - 0.2;
            let even = |i: u32| i % 2 == 0;
            let brute = (0..pts.len() as u32)
                .filter(|&i| even(i))
                .map(|i| ((pts[i as usize] - q).length_squared(), i))
                .min_by(|a, b| a.partial_cmp(b).unwrap())
                .unwrap();
            assert_eq!(index.nearest_where(q, even), Some((brute.1, brute.0)));
        }
        assert_eq!(index.nearest_where(DVec3::ZERO, |_| false), None);
        assert_eq!(PointBvh::new(Vec::new()).nearest(DVec3::ZERO), None);
    }

    /// The workspace's generator, with the two draws the tests use.
    struct Rng(crate::rng::SplitMix64);
    impl Rng {
        fn next(&mut self) -> f64 {
            self.0.f64()
        }
        fn vec(&mut self) -> DVec3 {
            DVec3::new(self.next(), self.next(), self.next())
        }
    }

    fn brute(items: &[DVec3], p: DVec3, max_d2: f64) -> Option<(u32, f64)> {
        let mut best: Option<(u32, f64)> = None;
        for (i, q) in items.iter().enumerate() {
            let d2 = (*q - p).length_squared();
            if d2 <= max_d2 && best.is_none_or(|(_, b)| d2 < b) {
                best = Some((i as u32, d2));
            }
        }
        best
    }

    #[test]
    fn nearest_point_matches_brute_force() {
        let mut rng = Rng(crate::rng::SplitMix64(7));
        for &n in &[1usize, 2, 3, 5, 17, 100, 1000] {
            let pts: Vec<DVec3> = (0..n).map(|_| rng.vec()).collect();
            let boxes: Vec<(DVec3, DVec3)> = pts.iter().map(|&q| (q, q)).collect();
            let bvh = Bvh::build(&boxes, [true; 3]);
            assert_eq!(bvh.len(), n);
            for _ in 0..200 {
                let p = rng.vec() * 3.0 - DVec3::ONE;
                let mut evaluated = 0usize;
                let got = bvh.nearest(p, |i| {
                    evaluated += 1;
                    (pts[i as usize] - p).length_squared()
                });
                assert_eq!(got, brute(&pts, p, f64::INFINITY), "n = {n}, p = {p}");
                assert!(evaluated <= n);
                let r2 = 0.01;
                let got = bvh.nearest_within(p, r2, |i| (pts[i as usize] - p).length_squared());
                assert_eq!(got, brute(&pts, p, r2), "n = {n}, p = {p}, within");
            }
        }
    }

    #[test]
    fn nearest_prunes() {
        // a query next to one point of a large set evaluates few items
        let mut rng = Rng(crate::rng::SplitMix64(11));
        let pts: Vec<DVec3> = (0..20_000).map(|_| rng.vec()).collect();
        let boxes: Vec<(DVec3, DVec3)> = pts.iter().map(|&q| (q, q)).collect();
        let bvh = Bvh::build(&boxes, [true; 3]);
        let mut total = 0usize;
        for k in 0..100 {
            let p = pts[k * 37] + DVec3::splat(1e-4);
            let mut evaluated = 0usize;
            let got = bvh.nearest(p, |i| {
                evaluated += 1;
                (pts[i as usize] - p).length_squared()
            });
            assert_eq!(got, brute(&pts, p, f64::INFINITY));
            total += evaluated;
        }
        // brute force would evaluate 2e6 items in all
        assert!(total < 100 * 400, "evaluated {total} items for 100 queries");
    }

    #[test]
    fn ties_go_to_the_smaller_index() {
        // duplicates of one point: the smallest index wins whatever the tree order
        let q = DVec3::new(0.5, 0.5, 0.5);
        let mut pts = vec![DVec3::ZERO; 40];
        for k in [31, 9, 22] {
            pts[k] = q;
        }
        let boxes: Vec<(DVec3, DVec3)> = pts.iter().map(|&q| (q, q)).collect();
        let bvh = Bvh::build(&boxes, [true; 3]);
        let p = DVec3::new(0.6, 0.5, 0.5);
        let got = bvh.nearest(p, |i| (pts[i as usize] - p).length_squared());
        assert_eq!(got.map(|g| g.0), Some(9));
    }

    #[test]
    fn empty_and_nan() {
        let bvh = Bvh::build(&[], [true; 3]);
        assert!(bvh.is_empty());
        assert_eq!(bvh.bounds(), None);
        assert_eq!(bvh.nearest(DVec3::ZERO, |_| 0.0), None);
        let pts = [DVec3::ZERO, DVec3::ONE];
        let boxes: Vec<(DVec3, DVec3)> = pts.iter().map(|&q| (q, q)).collect();
        let bvh = Bvh::build(&boxes, [true; 3]);
        let p = DVec3::new(f64::NAN, 0.0, 0.0);
        assert_eq!(
            bvh.nearest(p, |i| (pts[i as usize] - p).length_squared()),
            None
        );
        // NaN distances are skipped
        assert_eq!(
            bvh.nearest(DVec3::ZERO, |i| if i == 0 { f64::NAN } else { 3.0 }),
            Some((1, 3.0))
        );
    }

    #[test]
    fn visit_finds_overlapping_boxes() {
        let mut rng = Rng(crate::rng::SplitMix64(3));
        let boxes: Vec<(DVec3, DVec3)> = (0..500)
            .map(|_| {
                let c = rng.vec();
                let h = rng.vec() * 0.05;
                (c - h, c + h)
            })
            .collect();
        let bvh = Bvh::build(&boxes, [true; 3]);
        for _ in 0..50 {
            let (lo, hi) = {
                let c = rng.vec();
                (c - DVec3::splat(0.1), c + DVec3::splat(0.1))
            };
            let overlap = |a: DVec3, b: DVec3| a.cmple(hi).all() && lo.cmple(b).all();
            let mut got = Vec::new();
            bvh.visit(overlap, |r| {
                for &i in &bvh.order()[r] {
                    if overlap(boxes[i as usize].0, boxes[i as usize].1) {
                        got.push(i);
                    }
                }
            });
            got.sort_unstable();
            let want: Vec<u32> = (0..boxes.len() as u32)
                .filter(|&i| overlap(boxes[i as usize].0, boxes[i as usize].1))
                .collect();
            assert_eq!(got, want);
        }
    }
}
