//! Voxel grids: downsampling, and sets of occupied voxels for fast overlap tests.

use std::collections::{HashMap, HashSet};
use std::hash::{BuildHasherDefault, Hasher};

use glam::Vec3;

/// The integer voxel that holds `point`, for voxels of side `voxel_m` anchored at the origin.
pub fn voxel_key(point: Vec3, voxel_m: f32) -> [i32; 3] {
    // In SIMD lanes: the same divisions, one instruction.
    let v = (glam::Vec3A::from(point) / voxel_m).floor();
    [v.x as i32, v.y as i32, v.z as i32]
}

/// A voxel key packed into one integer (21 bits per axis: ±1,048,576 voxels, ±26 km at
/// 2.5 cm). Keys outside that range wrap, which only merges voxels kilometres apart.
fn pack([x, y, z]: [i32; 3]) -> u64 {
    const M: i64 = (1 << 21) - 1;
    let f = |c: i32| ((i64::from(c) + (1 << 20)) & M) as u64;
    (f(x) << 42) | (f(y) << 21) | f(z)
}

/// A multiply-shift hasher for packed voxel keys: keys are already well spread integers, and
/// SipHash would cost more than the rest of a lookup. Not for untrusted keys.
#[derive(Default, Clone, Copy)]
pub struct VoxelHasher(u64);

impl Hasher for VoxelHasher {
    fn finish(&self) -> u64 {
        self.0
    }
    fn write(&mut self, bytes: &[u8]) {
        for &b in bytes {
            self.0 = (self.0.rotate_left(5) ^ u64::from(b)).wrapping_mul(0x51_7c_c1_b7_27_22_0a_95);
        }
    }
    fn write_u64(&mut self, k: u64) {
        self.0 = (k ^ (k >> 29)).wrapping_mul(0xbf58_476d_1ce4_e5b9) ^ (k >> 32);
    }
}

type VoxelBuild = BuildHasherDefault<VoxelHasher>;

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
    let keyed: Vec<([i32; 3], Vec3)> = points
        .iter()
        .filter(|p| p.is_finite())
        .map(|&p| (voxel_key(p, voxel_m), p))
        .collect();
    // f64 sums, in input order, so that the centroid does not depend on how voxels are
    // looked up.
    let sums = match DenseVoxels::new(&keyed) {
        Some(dense) => dense.sums(&keyed),
        None => hashed_sums(&keyed),
    };
    sums.into_iter()
        .map(|(s, n)| {
            let n = f64::from(n);
            Vec3::new((s[0] / n) as f32, (s[1] / n) as f32, (s[2] / n) as f32)
        })
        .collect()
}

/// The sum of a voxel's points and their count.
type VoxelSum = ([f64; 3], u32);

fn add_point(cell: &mut VoxelSum, p: Vec3) {
    cell.0[0] += f64::from(p.x);
    cell.0[1] += f64::from(p.y);
    cell.0[2] += f64::from(p.z);
    cell.1 += 1;
}

/// Voxel sums in key order through a hash map, for points spread too far for
/// [`DenseVoxels`].
fn hashed_sums(keyed: &[([i32; 3], Vec3)]) -> Vec<VoxelSum> {
    let mut cells: HashMap<u64, ([i32; 3], VoxelSum), VoxelBuild> =
        HashMap::with_capacity_and_hasher(keyed.len() / 4, VoxelBuild::default());
    for &(key, p) in keyed {
        let e = cells.entry(pack(key)).or_insert((key, ([0.0; 3], 0)));
        add_point(&mut e.1, p);
    }
    let mut cells: Vec<([i32; 3], VoxelSum)> = cells.into_values().collect();
    cells.sort_unstable_by_key(|c| c.0);
    cells.into_iter().map(|(_, sum)| sum).collect()
}

/// The box of voxels the points occupy, as one dense array: a lookup is an index, not a
/// hash. Used when the box holds at most [`DenseVoxels::MAX_PER_POINT`] voxels per point
/// (one object's points, or one frame's, always do).
struct DenseVoxels {
    min: [i64; 3],
    /// Voxels along y and z.
    ny: i64,
    nz: i64,
    volume: usize,
}

impl DenseVoxels {
    const MAX_PER_POINT: u64 = 16;
    /// Always dense below this many voxels, whatever the number of points.
    const SMALL: u64 = 4096;

    /// The box of `keyed`, when it is small enough to be worth it.
    fn new(keyed: &[([i32; 3], Vec3)]) -> Option<Self> {
        let limit = (keyed.len() as u64)
            .saturating_mul(Self::MAX_PER_POINT)
            .max(Self::SMALL);
        Self::spanning(keyed).filter(|d| d.volume as u64 <= limit)
    }

    /// The box of `keyed`, however large; `None` for no points or a box whose voxels cannot
    /// be counted.
    fn spanning(keyed: &[([i32; 3], Vec3)]) -> Option<Self> {
        let (mut min, mut max) = ([i64::MAX; 3], [i64::MIN; 3]);
        for (key, _) in keyed {
            for a in 0..3 {
                min[a] = min[a].min(i64::from(key[a]));
                max[a] = max[a].max(i64::from(key[a]));
            }
        }
        if keyed.is_empty() {
            return None;
        }
        let extent = |a: usize| (max[a] - min[a] + 1) as u64;
        let volume = extent(0).checked_mul(extent(1))?.checked_mul(extent(2))?;
        Some(Self {
            min,
            ny: extent(1) as i64,
            nz: extent(2) as i64,
            volume: usize::try_from(volume).ok()?,
        })
    }

    /// The voxel's place in the array; increasing in key order (x, then y, then z).
    fn index(&self, key: [i32; 3]) -> usize {
        let d = |a: usize| i64::from(key[a]) - self.min[a];
        ((d(0) * self.ny + d(1)) * self.nz + d(2)) as usize
    }

    /// Voxel sums in key order.
    fn sums(&self, keyed: &[([i32; 3], Vec3)]) -> Vec<VoxelSum> {
        let mut slot = vec![u32::MAX; self.volume];
        let mut cells: Vec<(usize, VoxelSum)> = Vec::new();
        for &(key, p) in keyed {
            let i = self.index(key);
            if slot[i] == u32::MAX {
                slot[i] = cells.len() as u32;
                cells.push((i, ([0.0; 3], 0)));
            }
            add_point(&mut cells[slot[i] as usize].1, p);
        }
        cells.sort_unstable_by_key(|c| c.0);
        cells.into_iter().map(|(_, sum)| sum).collect()
    }
}

/// The set of voxels (side `voxel_m`) that some point occupies: the spatial part of instance
/// association and merging ("the share of A's points within one voxel of B's").
#[derive(Debug, Clone)]
pub struct VoxelSet {
    voxel_m: f32,
    keys: HashSet<u64, VoxelBuild>,
}

impl VoxelSet {
    /// An empty set of voxels of side `voxel_m`.
    pub fn new(voxel_m: f32) -> Self {
        Self {
            voxel_m,
            keys: HashSet::default(),
        }
    }

    /// The voxels of `points`.
    pub fn from_points(points: &[Vec3], voxel_m: f32) -> Self {
        let mut s = Self::new(voxel_m);
        for p in points {
            s.insert(*p);
        }
        s
    }

    /// Marks the voxel of `point`; whether it was new. Non-finite points are ignored.
    pub fn insert(&mut self, point: Vec3) -> bool {
        point.is_finite() && self.keys.insert(pack(voxel_key(point, self.voxel_m)))
    }

    /// Whether the voxel of `point` is occupied.
    pub fn contains(&self, point: Vec3) -> bool {
        self.keys.contains(&pack(voxel_key(point, self.voxel_m)))
    }

    /// Whether the voxel of `point` or one of its 26 neighbours is occupied: `point` is
    /// within one voxel of an occupied one.
    pub fn near(&self, point: Vec3) -> bool {
        let [x, y, z] = voxel_key(point, self.voxel_m);
        if self.keys.contains(&pack([x, y, z])) {
            return true;
        }
        (-1..=1).any(|dx| {
            (-1..=1)
                .any(|dy| (-1..=1).any(|dz| self.keys.contains(&pack([x + dx, y + dy, z + dz]))))
        })
    }

    /// The share of `points` within one voxel of this set (0 for no points).
    pub fn overlap_ratio(&self, points: &[Vec3]) -> f32 {
        if points.is_empty() || self.keys.is_empty() {
            return 0.0;
        }
        points.iter().filter(|p| self.near(**p)).count() as f32 / points.len() as f32
    }

    /// Number of occupied voxels.
    pub fn len(&self) -> usize {
        self.keys.len()
    }

    /// Whether no voxel is occupied.
    pub fn is_empty(&self) -> bool {
        self.keys.is_empty()
    }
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

        #[test]
        fn dense_and_hashed_sums_agree_bit_for_bit(
            points in prop::collection::vec(
                prop::array::uniform3(-0.5f32..0.5).prop_map(Vec3::from_array),
                0..300,
            ),
            voxel in 0.01f32..0.5,
        ) {
            let keyed: Vec<([i32; 3], Vec3)> =
                points.iter().map(|&p| (voxel_key(p, voxel), p)).collect();
            let bits = |s: &[VoxelSum]| -> Vec<([u64; 3], u32)> {
                s.iter().map(|(sum, n)| (sum.map(f64::to_bits), *n)).collect()
            };
            // However far apart: the test is not bound by the size limit of `new`.
            if let Some(dense) = DenseVoxels::spanning(&keyed) {
                prop_assert_eq!(bits(&dense.sums(&keyed)), bits(&hashed_sums(&keyed)));
            } else {
                prop_assert!(keyed.is_empty());
            }
        }
    }

    #[test]
    fn far_apart_points_are_hashed_and_near_ones_dense() {
        let near: Vec<([i32; 3], Vec3)> = (0..100)
            .map(|i| Vec3::new(i as f32 * 0.01, 0.0, 0.0))
            .map(|p| (voxel_key(p, 0.025), p))
            .collect();
        assert!(DenseVoxels::new(&near).is_some());
        let far: Vec<([i32; 3], Vec3)> = [Vec3::ZERO, Vec3::splat(1000.0)]
            .into_iter()
            .map(|p| (voxel_key(p, 0.025), p))
            .collect();
        assert!(DenseVoxels::new(&far).is_none());
        assert!(DenseVoxels::new(&[]).is_none());
        assert_eq!(
            voxel_downsample(&[Vec3::ZERO, Vec3::splat(1000.0)], 0.025).len(),
            2
        );
    }

    #[test]
    fn voxel_sets_answer_within_one_voxel() {
        let set = VoxelSet::from_points(&[Vec3::ZERO, Vec3::new(1.0, 0.0, 0.0)], 0.1);
        assert_eq!(set.len(), 2);
        assert!(set.contains(Vec3::new(0.05, 0.05, 0.05)));
        assert!(!set.contains(Vec3::new(0.15, 0.0, 0.0)));
        assert!(set.near(Vec3::new(0.15, -0.05, 0.0)));
        assert!(!set.near(Vec3::new(0.25, 0.0, 0.0)));
        assert!(set.near(Vec3::new(-1.0e6, 0.0, 0.0)) == set.contains(Vec3::new(-1.0e6, 0.0, 0.0)));
        let pts = [Vec3::new(0.01, 0.0, 0.0), Vec3::new(5.0, 0.0, 0.0)];
        assert_eq!(set.overlap_ratio(&pts), 0.5);
        assert_eq!(set.overlap_ratio(&[]), 0.0);
        assert!(!VoxelSet::new(0.1).insert(Vec3::NAN));
    }

    proptest! {
        #[test]
        fn packed_keys_are_distinct_for_distinct_voxels(a in prop::array::uniform3(-100_000i32..100_000), b in prop::array::uniform3(-100_000i32..100_000)) {
            prop_assert_eq!(pack(a) == pack(b), a == b);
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
