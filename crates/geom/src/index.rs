//! Nearest-neighbour and radius search over a fixed point set (a kd-tree).

use glam::Vec3;
use kiddo::{ImmutableKdTree, SquaredEuclidean};

/// A kd-tree over a point set that does not change after construction. Query results refer
/// to points by their index in the slice given to [`PointIndex::new`].
pub struct PointIndex {
    tree: Option<ImmutableKdTree<f32, 3>>,
    points: Vec<Vec3>,
}

impl PointIndex {
    /// Builds the index. Non-finite points are not indexed (they can never be found).
    pub fn new(points: &[Vec3]) -> Self {
        // Non-finite points are replaced by a far sentinel that no query reaches, so indices
        // stay aligned with `points`.
        let entries: Vec<[f32; 3]> = points
            .iter()
            .map(|p| {
                if p.is_finite() {
                    p.to_array()
                } else {
                    [1.0e30; 3]
                }
            })
            .collect();
        let tree = if entries.is_empty() {
            None
        } else {
            ImmutableKdTree::new_from_slice(&entries).ok()
        };
        Self {
            tree,
            points: points.to_vec(),
        }
    }

    /// Number of points indexed.
    pub fn len(&self) -> usize {
        self.points.len()
    }

    /// Whether the index holds no point.
    pub fn is_empty(&self) -> bool {
        self.points.is_empty()
    }

    /// Point `i` of the indexed set.
    pub fn point(&self, i: usize) -> Vec3 {
        self.points[i]
    }

    /// The nearest point to `query`: its index and Euclidean distance.
    pub fn nearest(&self, query: Vec3) -> Option<(usize, f32)> {
        let tree = self.tree.as_ref()?;
        let hit = tree
            .query(&query.to_array())
            .nearest_one::<SquaredEuclidean<f32>>()
            .execute();
        Some((hit.item as usize, hit.distance.sqrt()))
    }

    /// Indices of all points within `radius` of `query` (inclusive), in ascending index order.
    pub fn within(&self, query: Vec3, radius: f32) -> Vec<usize> {
        let Some(tree) = self.tree.as_ref() else {
            return Vec::new();
        };
        let mut out: Vec<usize> = tree
            .query(&query.to_array())
            .within::<SquaredEuclidean<f32>>(radius * radius)
            .unsorted()
            .execute()
            .into_iter()
            .map(|hit| hit.item as usize)
            .collect();
        out.sort_unstable();
        out
    }

    /// Whether any point lies within `radius` of `query`.
    pub fn any_within(&self, query: Vec3, radius: f32) -> bool {
        self.nearest(query).is_some_and(|(_, d)| d <= radius)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    proptest! {
        #[test]
        fn matches_brute_force(points in prop::collection::vec(prop::array::uniform3(-1f32..1.0), 1..200),
                               q in prop::array::uniform3(-1f32..1.0), r in 0.0f32..0.8) {
            let pts: Vec<Vec3> = points.into_iter().map(Vec3::from_array).collect();
            let q = Vec3::from_array(q);
            let index = PointIndex::new(&pts);
            let brute: Vec<usize> = (0..pts.len()).filter(|&i| pts[i].distance_squared(q) <= r * r).collect();
            prop_assert_eq!(index.within(q, r), brute);
            let best = pts.iter().map(|p| p.distance(q)).fold(f32::INFINITY, f32::min);
            let (_, d) = index.nearest(q).expect("non-empty");
            prop_assert!((d - best).abs() < 1e-5);
        }
    }

    #[test]
    fn many_duplicates_are_fine() {
        let pts = vec![Vec3::ONE; 500];
        let index = PointIndex::new(&pts);
        assert_eq!(index.within(Vec3::ONE, 0.01).len(), 500);
        assert!(PointIndex::new(&[]).nearest(Vec3::ZERO).is_none());
    }
}
