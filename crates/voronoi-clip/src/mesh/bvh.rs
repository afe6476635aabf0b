//! A bounding-volume hierarchy (axis-aligned boxes) over triangles.

use glam::DVec3;

/// Triangles per leaf (at most).
const LEAF: usize = 4;

/// A node: its box; an inner node has its left child next in the array and its right child
/// at `first`; a leaf (`count > 0`) holds the items `order[first..first + count]`.
#[derive(Copy, Clone, Debug)]
pub(crate) struct Node {
    pub(crate) lo: DVec3,
    pub(crate) hi: DVec3,
    pub(crate) first: u32,
    pub(crate) count: u32,
}

/// The hierarchy: nodes in depth-first order (root first), items in leaf order.
#[derive(Clone, Debug, Default)]
pub(crate) struct Bvh {
    pub(crate) nodes: Vec<Node>,
    /// Item (triangle) indices in leaf order.
    pub(crate) order: Vec<u32>,
}

impl Bvh {
    /// Builds the hierarchy over the boxes `(lo, hi)`: median splits along the longest axis
    /// (among those with `split_axes[axis]`) of the box centres. Deterministic.
    pub(crate) fn build(boxes: &[(DVec3, DVec3)], split_axes: [bool; 3]) -> Bvh {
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

    /// Calls `leaf(range)` for the leaf ranges (into `order`) of every leaf whose node passes
    /// `enter(lo, hi)` along with all its ancestors.
    #[inline]
    pub(crate) fn visit(
        &self,
        mut enter: impl FnMut(DVec3, DVec3) -> bool,
        mut leaf: impl FnMut(std::ops::Range<usize>),
    ) {
        if self.nodes.is_empty() {
            return;
        }
        let mut stack: [u32; 64] = [0; 64];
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
}
