//! Voxel-grid downsampling.

use std::collections::BTreeMap;

use glam::Vec3;

/// The integer voxel that holds `point`, for voxels of side `voxel_m` anchored at the origin.
pub fn voxel_key(point: Vec3, voxel_m: f32) -> [i32; 3] {
    let v = (point / voxel_m).floor();
    [v.x as i32, v.y as i32, v.z as i32]
}

/// Replaces the points in each occupied voxel (side `voxel_m`, grid anchored at the frame's
/// origin) by their centroid. Non-finite points are dropped.
///
/// Invariants: the output is never longer than the input; every input point lies in the same
/// voxel as its centroid, so within `voxel_m · √3` of a kept point; the output order (sorted
/// by voxel) does not depend on the input order, so results are deterministic.
///
/// A `voxel_m` that is not positive and finite returns the finite points unchanged.
pub fn voxel_downsample(points: &[Vec3], voxel_m: f32) -> Vec<Vec3> {
    if !(voxel_m.is_finite() && voxel_m > 0.0) {
        return points.iter().copied().filter(|p| p.is_finite()).collect();
    }
    // f64 sums so that the centroid does not depend on summation order beyond rounding.
    let mut cells: BTreeMap<[i32; 3], ([f64; 3], u32)> = BTreeMap::new();
    for p in points.iter().filter(|p| p.is_finite()) {
        let e = cells.entry(voxel_key(*p, voxel_m)).or_insert(([0.0; 3], 0));
        e.0[0] += f64::from(p.x);
        e.0[1] += f64::from(p.y);
        e.0[2] += f64::from(p.z);
        e.1 += 1;
    }
    cells
        .into_values()
        .map(|(s, n)| {
            let n = f64::from(n);
            Vec3::new((s[0] / n) as f32, (s[1] / n) as f32, (s[2] / n) as f32)
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::index::PointIndex;
    use proptest::prelude::*;

    fn arb_points() -> impl Strategy<Value = Vec<Vec3>> {
        prop::collection::vec(
            prop::array::uniform3(-2f32..2.0).prop_map(Vec3::from_array),
            0..300,
        )
    }

    proptest! {
        #[test]
        fn never_adds_points_and_covers_every_input(points in arb_points(), voxel in 0.01f32..0.5) {
            let kept = voxel_downsample(&points, voxel);
            prop_assert!(kept.len() <= points.len());
            if !points.is_empty() {
                let index = PointIndex::new(&kept);
                for p in &points {
                    let (_, d) = index.nearest(*p).expect("non-empty");
                    prop_assert!(d <= voxel * 3f32.sqrt() + 1e-4, "{p} is {d} from the nearest kept point");
                }
            }
        }

        #[test]
        fn order_does_not_matter(mut points in arb_points(), voxel in 0.01f32..0.5) {
            let a = voxel_downsample(&points, voxel);
            points.reverse();
            let b = voxel_downsample(&points, voxel);
            prop_assert_eq!(a.len(), b.len());
            for (x, y) in a.iter().zip(&b) {
                prop_assert!((*x - *y).length() < 1e-5);
            }
        }
    }

    #[test]
    fn drops_non_finite() {
        let pts = [
            Vec3::ZERO,
            Vec3::splat(f32::NAN),
            Vec3::new(0.001, 0.0, 0.0),
        ];
        assert_eq!(voxel_downsample(&pts, 0.1).len(), 1);
    }
}
