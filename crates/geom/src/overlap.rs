//! Overlap between point sets.

use glam::Vec3;

use crate::index::PointIndex;

/// Fraction of `a`'s points that lie within `delta_m` of some point of `b` (given as an
/// index over b's points). 0 for an empty `a`. Not symmetric: it answers "how much of A is
/// covered by B".
pub fn point_overlap_ratio(a: &[Vec3], b: &PointIndex, delta_m: f32) -> f32 {
    if a.is_empty() || b.is_empty() {
        return 0.0;
    }
    let covered = a.iter().filter(|p| b.any_within(**p, delta_m)).count();
    covered as f32 / a.len() as f32
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn half_covered() {
        let a = [Vec3::ZERO, Vec3::X * 10.0];
        let b = PointIndex::new(&[Vec3::new(0.01, 0.0, 0.0)]);
        assert_eq!(point_overlap_ratio(&a, &b, 0.025), 0.5);
        assert_eq!(point_overlap_ratio(&[], &b, 0.025), 0.0);
    }
}
