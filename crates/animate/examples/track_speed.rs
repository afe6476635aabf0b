//! Seconds per frame of `animate::track` on a synthetic articulated sequence: an ellipsoid of
//! `N` inner samples and `N` surface samples grouped into `K` patches by nearest of random
//! centres, each frame a fresh sampling of the ellipsoid bent at `x = 0` by a growing angle and
//! moved globally. Prints one line per frame and the median, with the point error (template
//! samples under the tracked pose against their true positions, in cell sizes `h`).
//!
//! `cargo run --release -p animate --example track_speed -- [N] [K] [FRAMES] [PRIOR_WEIGHT]
//! [MAX_ITERATIONS] [BIDIRECTIONAL 0|1]` (default 5000 200 12 and `TrackOptions`' defaults).

use animate::track::synthetic::{bend, ellipsoid_samples, nearest_centre_template};
use animate::track::{Observation, TrackOptions, Tracker};
use animate::Rigid;
use glam::{DQuat, DVec3};
use std::time::Instant;

fn main() {
    let args: Vec<f64> = std::env::args()
        .skip(1)
        .filter_map(|a| a.parse().ok())
        .collect();
    let n = args.first().map_or(5000, |&v| v as usize);
    let k = args.get(1).map_or(200, |&v| v as usize);
    let frames = args.get(2).map_or(12, |&v| v as usize);
    let axes = DVec3::new(3.0, 1.5, 1.0);
    let h = (4.0 / 3.0 * std::f64::consts::PI * axes.x * axes.y * axes.z / n as f64).cbrt();
    let template = nearest_centre_template(ellipsoid_samples(axes, n, n, 1), k, h, 2);
    let defaults = TrackOptions::for_cell_size(h);
    let options = TrackOptions {
        prior_weight: args.get(3).copied().unwrap_or(defaults.prior_weight),
        max_iterations: args.get(4).map_or(defaults.max_iterations, |&v| v as usize),
        bidirectional: args.get(5).map_or(defaults.bidirectional, |&v| v != 0.0),
        ..defaults
    };
    let t0 = Instant::now();
    let mut tracker = Tracker::new(template.clone(), options).expect("synthetic template");
    println!(
        "N = {n} inner + {n} surface samples, K = {k} patches, {} neighbour pairs, h = {h:.4}; \
         prior weight {}; Tracker::new {:.3} s",
        template.neighbours.len(),
        options.prior_weight,
        t0.elapsed().as_secs_f64()
    );
    let mut times = Vec::new();
    for f in 1..=frames {
        let angle = 0.04 * f as f64;
        let global = Rigid::new(
            DQuat::from_rotation_y(0.02 * f as f64),
            DVec3::new(0.3 * h * f as f64, 0.0, 0.0),
        );
        let obs = Observation {
            samples: bend(
                &ellipsoid_samples(axes, n, n, 1000 + f as u64),
                angle,
                &global,
            ),
        };
        let t = Instant::now();
        let pose = tracker.track(&obs).expect("tracking");
        let dt = t.elapsed().as_secs_f64();
        times.push(dt);
        let truth = bend(&template.samples, angle, &global);
        let err: f64 = template
            .samples
            .iter()
            .zip(&template.patch)
            .zip(&truth)
            .map(|((s, &p), tr)| (pose[p as usize].apply(s.p) - tr.p).length())
            .sum::<f64>()
            / template.samples.len() as f64;
        println!("frame {f:3}: {dt:.3} s, point error mean {:.4} h", err / h);
    }
    times.sort_by(f64::total_cmp);
    println!("median {:.3} s/frame", times[times.len() / 2]);
}
