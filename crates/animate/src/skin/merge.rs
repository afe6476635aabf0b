//! Coincident vertices merged and skinning influences normalized.

use glam::{DMat4, DVec3};
use std::collections::HashMap;

/// A vertex's (or point's) skinning influences: `(joint, weight)` pairs, joints distinct and
/// ascending, weights positive and summing to 1.
pub type Influence = Vec<(u32, f64)>;

/// `pairs` with equal joints summed, zero weights dropped, the weights divided by their sum
/// (empty where the sum is not positive).
pub fn normalized(pairs: impl IntoIterator<Item = (u32, f64)>) -> Influence {
    let mut v: Vec<(u32, f64)> = pairs.into_iter().filter(|&(_, w)| w > 0.0).collect();
    v.sort_by_key(|&(j, _)| j);
    let mut out: Influence = Vec::with_capacity(v.len());
    for (j, w) in v {
        match out.last_mut() {
            Some(last) if last.0 == j => last.1 += w,
            _ => out.push((j, w)),
        }
    }
    let sum: f64 = out.iter().map(|&(_, w)| w).sum();
    if !(sum > 0.0 && sum.is_finite()) {
        return Vec::new();
    }
    for p in &mut out {
        p.1 /= sum;
    }
    out
}

/// The blended matrix `sum_k w_k J_k` of linear blend skinning (joints out of range ignored).
pub fn blend(joints: &[DMat4], influence: &Influence) -> DMat4 {
    let mut m = DMat4::ZERO;
    for &(j, w) in influence {
        if let Some(&jm) = joints.get(j as usize) {
            m += jm * w;
        }
    }
    m
}

/// The point `x` moved by its blended matrix, coordinates below the exact predicates' range
/// (`|c| < 2^-120`, e.g. the rounding residue of a rotation by `sin(pi)`) flushed to zero so
/// that the pose is a valid [`geometry::TriMesh`].
pub fn skin_point(joints: &[DMat4], influence: &Influence, x: DVec3) -> DVec3 {
    let p = blend(joints, influence).transform_point3(x);
    let tiny = 2f64.powi(-120);
    let flush = |c: f64| if c.abs() < tiny { 0.0 } else { c };
    DVec3::new(flush(p.x), flush(p.y), flush(p.z))
}

/// What merging coincident vertices found ([`crate::skin::Skinned::merge_report`]).
#[derive(Clone, Debug, Default, PartialEq)]
pub struct MergeReport {
    /// Vertices of the input (every primitive), referenced or not.
    pub input_vertices: usize,
    /// Vertices after merging (referenced ones only).
    pub vertices: usize,
    /// Merged vertices made of more than one input vertex.
    pub merged_groups: usize,
    /// Of those, the groups whose members' influences differ (by more than `1e-6` in some
    /// joint's weight).
    pub disagreeing_groups: usize,
    /// The largest difference of a joint's weight between two members of a group (0 when they
    /// all agree).
    pub max_weight_difference: f64,
}

/// The merged mesh: positions, influences, triangles.
pub type Merged = (Vec<DVec3>, Vec<Influence>, Vec<[u32; 3]>);

/// Merges the vertices with bit-identical positions (`-0.0 == 0.0`) among those the triangles
/// use, in the order of their first input index; a merged vertex's influence is the mean of
/// its members' (normalized) influences, renormalized, so that members that disagree (glTF
/// splits vertices for normals and texture coordinates; their weights should agree, the report
/// says whether they do) move as their average.
pub fn merge(
    positions: &[DVec3],
    influences: &[Influence],
    triangles: &[[u32; 3]],
) -> (Merged, MergeReport) {
    let mut used = vec![false; positions.len()];
    for t in triangles {
        for &i in t {
            if let Some(u) = used.get_mut(i as usize) {
                *u = true;
            }
        }
    }
    let key = |p: DVec3| [p.x + 0.0, p.y + 0.0, p.z + 0.0].map(f64::to_bits);
    let mut index: HashMap<[u64; 3], u32> = HashMap::new();
    let mut new_of = vec![u32::MAX; positions.len()];
    let mut groups: Vec<Vec<usize>> = Vec::new();
    let mut vertices = Vec::new();
    for (i, &p) in positions.iter().enumerate().filter(|&(i, _)| used[i]) {
        let k = *index.entry(key(p)).or_insert_with(|| {
            vertices.push(p);
            groups.push(Vec::new());
            (vertices.len() - 1) as u32
        });
        new_of[i] = k;
        groups[k as usize].push(i);
    }
    let mut report = MergeReport {
        input_vertices: positions.len(),
        vertices: vertices.len(),
        ..MergeReport::default()
    };
    let empty = Influence::new();
    let infl = |i: usize| influences.get(i).unwrap_or(&empty);
    let merged: Vec<Influence> = groups
        .iter()
        .map(|g| {
            if g.len() > 1 {
                report.merged_groups += 1;
                let d = g
                    .iter()
                    .map(|&i| difference(infl(g[0]), infl(i)))
                    .fold(0.0, f64::max);
                if d > 1e-6 {
                    report.disagreeing_groups += 1;
                }
                report.max_weight_difference = report.max_weight_difference.max(d);
            }
            normalized(g.iter().flat_map(|&i| infl(i).iter().copied()))
        })
        .collect();
    let triangles = triangles
        .iter()
        .map(|t| t.map(|i| new_of.get(i as usize).copied().unwrap_or(0)))
        .collect();
    ((vertices, merged, triangles), report)
}

/// The largest difference of a joint's weight between two influences.
fn difference(a: &Influence, b: &Influence) -> f64 {
    let w = |inf: &Influence, j: u32| inf.iter().find(|&&(k, _)| k == j).map_or(0.0, |&(_, w)| w);
    a.iter()
        .chain(b.iter())
        .map(|&(j, _)| (w(a, j) - w(b, j)).abs())
        .fold(0.0, f64::max)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn normalized_sums_joints_and_divides() {
        let n = normalized([(2, 1.0), (0, 1.0), (2, 2.0), (1, 0.0)]);
        assert_eq!(n, vec![(0, 0.25), (2, 0.75)]);
        assert!(normalized([(0, 0.0)]).is_empty());
    }

    #[test]
    fn merge_reports_disagreeing_groups() {
        let p = [DVec3::ZERO, DVec3::X, DVec3::Y, DVec3::ZERO, DVec3::Z];
        let inf = [
            vec![(0, 1.0)],
            vec![(0, 1.0)],
            vec![(0, 1.0)],
            vec![(1, 1.0)],
            vec![(0, 1.0)],
        ];
        let ((v, i, t), r) = merge(&p, &inf, &[[0, 1, 2], [3, 2, 1]]);
        assert_eq!(v.len(), 3);
        assert_eq!(t, vec![[0, 1, 2], [0, 2, 1]]);
        assert_eq!(i[0], vec![(0, 0.5), (1, 0.5)]);
        assert_eq!((r.merged_groups, r.disagreeing_groups), (1, 1));
        assert_eq!(r.max_weight_difference, 1.0);
        assert_eq!(r.input_vertices, 5);
    }
}
