//! The five real Kinect frames of `../shared/data/rgbd-kinect-5frames` fuse into one
//! consistent cloud: the floor and the dining-table top are planes that every frame agrees
//! on. (No labels come with the frames, so this checks back-projection and poses, the
//! geometry every instance map stands on.)

use glam::Vec3;
use oon_mapping::{Layout, RgbdDataset, RgbdSource};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

/// A plane `normal · p = offset` with a unit normal.
#[derive(Debug, Clone, Copy)]
struct Plane {
    normal: Vec3,
    offset: f32,
}

impl Plane {
    fn distance(&self, p: Vec3) -> f32 {
        self.normal.dot(p) - self.offset
    }

    /// Least squares through `points` (the normal is the smallest principal axis), oriented
    /// like `like`.
    fn fit(points: &[Vec3], like: Vec3) -> Plane {
        let mean = points.iter().copied().sum::<Vec3>() / points.len() as f32;
        let mut cov = glam::Mat3::ZERO;
        for p in points {
            let d = *p - mean;
            cov += glam::Mat3::from_cols(d * d.x, d * d.y, d * d.z);
        }
        // Power iteration on (trace·I − cov) finds the smallest axis of cov.
        let shifted =
            glam::Mat3::from_diagonal(Vec3::splat(cov.x_axis.x + cov.y_axis.y + cov.z_axis.z))
                - cov;
        let mut n = like.normalize();
        for _ in 0..200 {
            n = (shifted * n).normalize();
        }
        if n.dot(like) < 0.0 {
            n = -n;
        }
        Plane {
            normal: n,
            offset: n.dot(mean),
        }
    }
}

/// RANSAC for the plane with most points within `tol` whose normal is within 15° of `up`.
fn ransac(points: &[Vec3], up: Vec3, tol: f32, rng: &mut ChaCha8Rng) -> Plane {
    let mut best = (
        0usize,
        Plane {
            normal: up,
            offset: 0.0,
        },
    );
    for _ in 0..400 {
        let [a, b, c] = [0; 3].map(|_| points[rng.random_range(0..points.len())]);
        let n = (b - a).cross(c - a).normalize_or_zero();
        if n.dot(up).abs() < 15f32.to_radians().cos() {
            continue;
        }
        let plane = Plane {
            normal: n,
            offset: n.dot(a),
        };
        let count = points
            .iter()
            .filter(|p| plane.distance(**p).abs() < tol)
            .count();
        if count > best.0 {
            best = (count, plane);
        }
    }
    let inliers: Vec<Vec3> = points
        .iter()
        .copied()
        .filter(|p| best.1.distance(*p).abs() < tol)
        .collect();
    Plane::fit(&inliers, up)
}

fn rms_mm(points: &[Vec3], plane: &Plane) -> f32 {
    (points
        .iter()
        .map(|p| plane.distance(*p).powi(2))
        .sum::<f32>()
        / points.len() as f32)
        .sqrt()
        * 1000.0
}

#[test]
fn floor_and_table_top_are_planes_every_frame_agrees_on() {
    let data =
        RgbdDataset::open(&oon_config::data_dir().join("rgbd-kinect-5frames")).expect("opens");
    assert_eq!(data.layout(), Layout::Folder);
    let k = data.intrinsics();
    // Every 4th pixel of every frame, in the world frame, tagged with its frame.
    let mut points: Vec<(usize, Vec3)> = Vec::new();
    for f in 0..data.len() {
        let frame = data.frame(f).expect("loads");
        for v in (0..k.height).step_by(4) {
            for u in (0..k.width).step_by(4) {
                let z = frame.depth_m[(v * k.width + u) as usize];
                if z.is_finite() && z > 0.1 && z < 6.0 {
                    let point_in_camera = k.unproject(u as f32, v as f32, z);
                    points.push((f, frame.world_from_camera.transform_point(point_in_camera)));
                }
            }
        }
    }
    let cloud: Vec<Vec3> = points.iter().map(|p| p.1).collect();
    // The first camera looks level, so world "up" is about its −y.
    let up = -Vec3::Y;
    let mut rng = ChaCha8Rng::seed_from_u64(5);
    let first = ransac(&cloud, up, 0.02, &mut rng);
    let rest: Vec<Vec3> = cloud
        .iter()
        .copied()
        .filter(|p| first.distance(*p).abs() > 0.06)
        .collect();
    let second = ransac(&rest, up, 0.02, &mut rng);
    // The floor is the lower of the two (heights along up = offsets).
    let (floor, table) = if first.offset < second.offset {
        (first, second)
    } else {
        (second, first)
    };
    let height = table.offset - floor.offset;
    let tilt = floor.normal.angle_between(table.normal).to_degrees();
    println!(
        "floor normal {:?}, table {:.3} m above it, planes {:.2}° apart",
        floor.normal, height, tilt
    );
    assert!(
        (0.55..0.95).contains(&height),
        "a dining table stands 0.7–0.8 m high: {height}"
    );
    assert!(tilt < 5.0, "floor and table top are parallel: {tilt}°");

    // Each frame's own table-top points against the plane fitted to the other frames.
    let mut frames_with_table = 0;
    for plane_name in ["floor", "table"] {
        let common = if plane_name == "floor" { floor } else { table };
        let all: Vec<(usize, Vec3)> = points
            .iter()
            .copied()
            .filter(|(_, p)| common.distance(*p).abs() < 0.03)
            .collect();
        let total = rms_mm(&all.iter().map(|p| p.1).collect::<Vec<_>>(), &common);
        println!(
            "{plane_name}: {} points, residual {:.1} mm RMS",
            all.len(),
            total
        );
        assert!(total < 20.0, "{plane_name}: {total} mm");
        for f in 0..data.len() {
            let mine: Vec<Vec3> = all.iter().filter(|p| p.0 == f).map(|p| p.1).collect();
            let others: Vec<Vec3> = all.iter().filter(|p| p.0 != f).map(|p| p.1).collect();
            if mine.len() < 200 || others.len() < 200 {
                continue;
            }
            let from_others = Plane::fit(&others, up);
            let offset_mm = mine.iter().map(|p| from_others.distance(*p)).sum::<f32>()
                / mine.len() as f32
                * 1000.0;
            let residual = rms_mm(&mine, &from_others);
            println!(
                "  frame {}: {} points, {:+.1} mm from the others' plane, {:.1} mm RMS",
                f + 1,
                mine.len(),
                offset_mm,
                residual
            );
            // Frames agree on where the surface is: the table top (near, ~2 m) within 1 cm,
            // the floor (seen up to 5 m away, where Kinect depth is coarse) within 2.5 cm.
            let agree_mm = if plane_name == "table" { 10.0 } else { 25.0 };
            assert!(
                offset_mm.abs() < agree_mm,
                "{plane_name}, frame {}: {offset_mm} mm",
                f + 1
            );
            assert!(
                residual < 25.0,
                "{plane_name}, frame {}: {residual} mm",
                f + 1
            );
            frames_with_table += usize::from(plane_name == "table");
        }
    }
    assert!(
        frames_with_table >= 3,
        "the table top is seen from several frames"
    );
}
