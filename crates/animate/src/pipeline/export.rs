//! The simulated and morphed cells as an animation for the glTF writer
//! ([`mesh_io::write::write_animated_glb`]) and the pictures ([`super::pictures`]).

use super::TemplateCvt;
use crate::simulate::{Ghost, MorphShape, Recording};
use crate::Rigid;
use mesh_io::write::{RigidAnimation, RigidNode};

/// The recording (and its ghosts) as an animation: one node per cell, its polyhedron in
/// template coordinates, its recorded poses; then one node per cell of every ghost, sharing
/// the cell's mesh, shown from its spawn until its erosion. With the colour values of the
/// pictures: 1 released, 0 held, 0.5 a ghost.
pub fn animation<'a>(
    t: &'a TemplateCvt,
    cell: &[usize],
    rec: &Recording,
    ghosts: &[Ghost],
) -> (RigidAnimation<'a>, Vec<Vec<f64>>) {
    let node = |c: usize, name: String| RigidNode {
        name,
        vertices: &t.cvt.meshes[c].vertices,
        triangles: &t.cvt.meshes[c].triangles,
        morph: None,
    };
    let mut nodes: Vec<RigidNode<'a>> =
        cell.iter().map(|&c| node(c, format!("cell_{c}"))).collect();
    for (g, _) in ghosts.iter().enumerate() {
        nodes.extend(cell.iter().map(|&c| node(c, format!("ghost_{g}_cell_{c}"))));
    }
    let frames = rec.poses.len();
    let pose = |p: &Rigid| (p.rot, p.trans);
    let poses = (0..frames)
        .map(|k| {
            let main = rec.poses[k].iter().map(pose);
            main.chain(ghosts.iter().flat_map(|g| g.poses[k].iter().map(pose)))
                .collect()
        })
        .collect();
    let visible = (!ghosts.is_empty()).then(|| {
        (0..frames)
            .map(|k| {
                let main = std::iter::repeat_n(true, cell.len());
                main.chain(ghosts.iter().flat_map(|g| g.visible[k].iter().copied()))
                    .collect()
            })
            .collect()
    });
    let values = (0..frames)
        .map(|k| {
            let time = k as f64 / rec.fps;
            let released = rec.released_at.iter().map(|r| match r {
                Some(r) if *r <= time => 1.0,
                _ => 0.0,
            });
            let ghost = std::iter::repeat_n(0.5, ghosts.len() * cell.len());
            released.chain(ghost).collect()
        })
        .collect();
    let anim = RigidAnimation {
        nodes,
        times: (0..frames).map(|k| k as f64 / rec.fps).collect(),
        poses,
        visible,
        weights: None,
    };
    (anim, values)
}

/// The morphs as an animation: one node a pair, its morph target the target cell's shape.
pub fn morph_animation(
    shapes: &[MorphShape],
    poses: Vec<Vec<Rigid>>,
    weights: Vec<Vec<f64>>,
    fps: f64,
) -> RigidAnimation<'_> {
    let nodes = shapes
        .iter()
        .map(|m| RigidNode {
            name: format!("morph_{}_to_{}", m.source, m.target),
            vertices: &m.start,
            triangles: &m.triangles,
            morph: Some(&m.end),
        })
        .collect();
    RigidAnimation {
        nodes,
        times: (0..poses.len()).map(|k| k as f64 / fps).collect(),
        poses: poses
            .iter()
            .map(|f| f.iter().map(|p| (p.rot, p.trans)).collect())
            .collect(),
        visible: None,
        weights: Some(weights),
    }
}

#[cfg(test)]
mod tests {
    use crate::simulate::MorphShape;
    use crate::Rigid;

    #[test]
    fn morphs_become_nodes_with_their_end_shapes() {
        let shape = MorphShape {
            source: 3,
            target: 7,
            start: vec![glam::DVec3::ZERO; 4],
            end: vec![glam::DVec3::ONE; 4],
            triangles: vec![[0, 1, 2]],
        };
        let poses = vec![vec![Rigid::IDENTITY]; 2];
        let shapes = [shape];
        let anim = super::morph_animation(&shapes, poses, vec![vec![0.0], vec![1.0]], 10.0);
        assert_eq!(anim.nodes[0].name, "morph_3_to_7");
        assert_eq!(anim.nodes[0].morph.map(<[_]>::len), Some(4));
        assert_eq!(anim.times, vec![0.0, 0.1]);
        assert_eq!(anim.weights, Some(vec![vec![0.0], vec![1.0]]));
    }
}
