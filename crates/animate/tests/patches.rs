//! k-medoids patches on the cell adjacency graph.

use animate::decompose::{decompose, DecomposeOptions};
use animate::patches::{k_medoids, PatchError, Patches};
use geometry::TriMesh;
use glam::DVec3;
use tessellation::Adjacency;

fn box_cvt(cells: usize) -> (Vec<DVec3>, Adjacency) {
    let mesh = TriMesh::cube(DVec3::ZERO, DVec3::new(2.0, 1.0, 1.0));
    let f = decompose(
        &mesh,
        &DecomposeOptions {
            cells,
            iterations: 10,
            seed: 1,
            threads: 0,
            meshes: false,
        },
    )
    .expect("decompose");
    let c = f.cells.iter().map(|c| c.centroid).collect();
    (c, f.adjacency)
}

/// Each patch's cells reach each other through cells of the same patch.
fn assert_connected(p: &Patches, a: &Adjacency) {
    for (label, cells) in p.cells().iter().enumerate() {
        assert!(!cells.is_empty(), "patch {label} empty");
        assert!(cells.contains(&p.medoids[label]), "patch {label}'s medoid");
        let mut seen = vec![false; p.of_cell.len()];
        let mut stack = vec![cells[0]];
        seen[cells[0] as usize] = true;
        let mut reached = 0;
        while let Some(i) = stack.pop() {
            reached += 1;
            let back = (0..a.len() as u32).filter(|&j| a.of(j).contains(&i));
            for j in a.of(i).iter().copied().chain(back) {
                if !seen[j as usize] && p.of_cell[j as usize] == label as u32 {
                    seen[j as usize] = true;
                    stack.push(j);
                }
            }
        }
        assert_eq!(reached, cells.len(), "patch {label} not connected");
    }
}

#[test]
fn patches_of_a_box_cover_connect_and_balance() {
    let (c, a) = box_cvt(1000);
    let k = 40;
    let p = k_medoids(&c, &a, k, 3).expect("patches");
    assert_eq!(p.of_cell.len(), 1000);
    assert_eq!(p.len(), k);
    assert!(p.of_cell.iter().all(|&l| (l as usize) < k));
    assert_connected(&p, &a);
    let sizes: Vec<usize> = p.cells().iter().map(Vec::len).collect();
    let (min, max) = (sizes.iter().min().unwrap(), sizes.iter().max().unwrap());
    println!(
        "1000 cells, {k} patches: sizes {min}..{max} (mean 25), {} rounds, {} patch pairs",
        p.iterations,
        p.neighbours.len()
    );
    assert!(*min >= 8 && *max <= 60, "sizes {min}..{max}");
    // the patch graph: pairs ordered, in range, each patch with a neighbour
    assert!(p.neighbours.windows(2).all(|w| w[0] < w[1]));
    for q in 0..k as u32 {
        assert!(
            p.neighbours.iter().any(|n| n.contains(&q)),
            "patch {q} alone"
        );
    }
    for &[x, y] in &p.neighbours {
        assert!(x < y && (y as usize) < k);
    }
}

#[test]
fn deterministic_for_a_seed() {
    let (c, a) = box_cvt(300);
    let p = k_medoids(&c, &a, 12, 9).expect("p");
    let q = k_medoids(&c, &a, 12, 9).expect("q");
    assert_eq!(p, q);
    let r = k_medoids(&c, &a, 12, 10).expect("r");
    assert_connected(&r, &a);
    assert_ne!(p.medoids, r.medoids, "another seed, another seeding");
}

#[test]
fn one_patch_per_cell_and_one_patch_for_all() {
    let (c, a) = box_cvt(100);
    let all = k_medoids(&c, &a, 100, 0).expect("k = n");
    let mut m = all.medoids.clone();
    m.sort_unstable();
    assert_eq!(m, (0..100).collect::<Vec<u32>>());
    let one = k_medoids(&c, &a, 1, 0).expect("k = 1");
    assert!(one.of_cell.iter().all(|&l| l == 0));
    assert!(one.neighbours.is_empty());
}

/// A path 0-1-2 and a path 3-4 (listed one way only).
fn two_components() -> (Vec<DVec3>, Adjacency) {
    let c = (0..5).map(|i| DVec3::new(i as f64, 0.0, 0.0)).collect();
    let a = Adjacency::from_lists([vec![1], vec![2], vec![], vec![4], vec![]]);
    (c, a)
}

#[test]
fn disconnected_components_each_get_a_patch() {
    let (c, a) = two_components();
    let p = k_medoids(&c, &a, 2, 0).expect("two patches");
    assert_eq!(p.of_cell[0], p.of_cell[1]);
    assert_eq!(p.of_cell[1], p.of_cell[2]);
    assert_eq!(p.of_cell[3], p.of_cell[4]);
    assert_ne!(p.of_cell[0], p.of_cell[3]);
    assert_eq!(
        p.medoids[p.of_cell[0] as usize], 1,
        "the middle of the path"
    );
    assert!(p.neighbours.is_empty());
    let e = k_medoids(&c, &a, 1, 0).unwrap_err();
    assert_eq!(
        e,
        PatchError::TooFewPatches {
            k: 1,
            components: 2
        }
    );
    assert!(e.to_string().contains("2 connected components"), "{e}");
}

#[test]
fn bad_input_is_refused() {
    let (c, a) = two_components();
    assert_eq!(k_medoids(&c, &a, 0, 0).unwrap_err(), PatchError::NoPatches);
    let e = k_medoids(&c, &a, 6, 0).unwrap_err();
    assert_eq!(e, PatchError::TooManyPatches { k: 6, cells: 5 });
    let msg = e.to_string();
    assert!(msg.contains("more patches than cells") && msg.contains('6') && msg.contains('5'));
    assert_eq!(
        k_medoids(&[], &Adjacency::default(), 1, 0).unwrap_err(),
        PatchError::NoCells
    );
    let mut bad = c.clone();
    bad[2].y = f64::NAN;
    assert_eq!(
        k_medoids(&bad, &a, 2, 0).unwrap_err(),
        PatchError::NonFiniteCentroid { cell: 2 }
    );
    let short = Adjacency::from_lists([vec![1], vec![0]]);
    assert!(matches!(
        k_medoids(&c, &short, 2, 0).unwrap_err(),
        PatchError::BadAdjacency { .. }
    ));
    let out = Adjacency::from_lists([vec![9], vec![], vec![], vec![], vec![]]);
    let e = k_medoids(&c, &out, 2, 0).unwrap_err();
    assert!(
        e.to_string().contains("cell 0") && e.to_string().contains('9'),
        "{e}"
    );
}
