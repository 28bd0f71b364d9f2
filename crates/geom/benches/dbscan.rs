//! DBSCAN on one object's points as fusion sees them: the surface of a 0.8 × 0.5 × 0.4 m box
//! sampled every 2.5 cm (the mapping voxel), with the default radius 0.1 m and 10 points.
//! Run: `cargo bench -p oon-geom --bench dbscan`. `kd_tree`, the baseline measured in the
//! same run, is the same clustering with neighbours from kd-tree radius queries.

use glam::Vec3;
use oon_geom::Dbscan;

/// The box surface, every `step` metres.
fn box_surface(size: Vec3, step: f32) -> Vec<Vec3> {
    let n = (size / step).ceil().as_uvec3();
    let mut points = Vec::new();
    for i in 0..=n.x {
        for j in 0..=n.y {
            for k in 0..=n.z {
                let on_face = i == 0 || j == 0 || k == 0 || i == n.x || j == n.y || k == n.z;
                if on_face {
                    points.push(Vec3::new(i as f32, j as f32, k as f32) * step);
                }
            }
        }
    }
    points
}

fn main() {
    divan::main();
}

/// DBSCAN on the grid of cubes (full cubes need no distance).
#[divan::bench]
fn grid(b: divan::Bencher) {
    let points = box_surface(Vec3::new(0.8, 0.5, 0.4), 0.025);
    let dbscan = Dbscan::new(0.1, 10);
    b.bench(|| dbscan.cluster(&points));
}

/// Baseline: the same clustering with kd-tree neighbour queries.
#[divan::bench]
fn kd_tree(b: divan::Bencher) {
    let points = box_surface(Vec3::new(0.8, 0.5, 0.4), 0.025);
    let dbscan = Dbscan::new(0.1, 10);
    b.bench(|| dbscan.cluster_kd_tree(&points));
}
