//! 2D polygons in the world's x–y plane: area, containment, convex hulls and clipping.

use glam::Vec2;

/// Signed area (shoelace formula): positive for counter-clockwise vertex order.
pub fn signed_area(polygon: &[Vec2]) -> f32 {
    let n = polygon.len();
    if n < 3 {
        return 0.0;
    }
    let twice: f64 = (0..n)
        .map(|i| {
            let (a, b) = (polygon[i], polygon[(i + 1) % n]);
            f64::from(a.x) * f64::from(b.y) - f64::from(b.x) * f64::from(a.y)
        })
        .sum();
    (twice / 2.0) as f32
}

/// Absolute area of a simple polygon.
pub fn area(polygon: &[Vec2]) -> f32 {
    signed_area(polygon).abs()
}

/// The smallest axis-aligned rectangle `(lo, hi)` holding every point, or `None` for none.
pub fn bounds(points: impl IntoIterator<Item = Vec2>) -> Option<(Vec2, Vec2)> {
    let mut points = points.into_iter();
    let first = points.next()?;
    Some(points.fold((first, first), |(lo, hi), p| (lo.min(p), hi.max(p))))
}

/// Whether `point` lies inside the polygon (even-odd rule; points on the boundary may go
/// either way).
pub fn contains(polygon: &[Vec2], point: Vec2) -> bool {
    let n = polygon.len();
    let mut inside = false;
    let mut j = n.wrapping_sub(1);
    for i in 0..n {
        let (a, b) = (polygon[i], polygon[j]);
        if (a.y > point.y) != (b.y > point.y) {
            let x = a.x + (point.y - a.y) / (b.y - a.y) * (b.x - a.x);
            if point.x < x {
                inside = !inside;
            }
        }
        j = i;
    }
    inside
}

/// Why a polygon is not a valid simple ring.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum PolygonError {
    /// Fewer than three distinct vertices.
    #[error("polygon has {0} distinct vertices, needs at least 3")]
    TooFewVertices(usize),
    /// Zero (or nearly zero) enclosed area.
    #[error("polygon encloses no area")]
    Degenerate,
    /// Two non-adjacent edges cross.
    #[error("polygon edges {0} and {1} cross each other")]
    SelfIntersecting(usize, usize),
    /// A vertex is NaN or infinite.
    #[error("polygon has a non-finite vertex")]
    NonFinite,
}

/// Checks that `polygon` is a closed simple ring: finite vertices, at least three distinct
/// ones (a repeated first vertex at the end is allowed), non-zero area, no crossing edges.
/// Returns the ring without the repeated closing vertex.
pub fn validate_ring(polygon: &[Vec2]) -> Result<Vec<Vec2>, PolygonError> {
    if polygon.iter().any(|p| !p.is_finite()) {
        return Err(PolygonError::NonFinite);
    }
    let mut ring: Vec<Vec2> = Vec::with_capacity(polygon.len());
    for p in polygon {
        if ring.last().is_none_or(|q: &Vec2| q.distance(*p) > 1e-6) {
            ring.push(*p);
        }
    }
    if ring.len() > 1 && ring[0].distance(ring[ring.len() - 1]) <= 1e-6 {
        ring.pop();
    }
    if ring.len() < 3 {
        return Err(PolygonError::TooFewVertices(ring.len()));
    }
    if area(&ring) < 1e-6 {
        return Err(PolygonError::Degenerate);
    }
    let n = ring.len();
    for i in 0..n {
        for j in (i + 2)..n {
            if i == 0 && j == n - 1 {
                continue; // adjacent through the closing edge
            }
            let (a, b) = (ring[i], ring[(i + 1) % n]);
            let (c, d) = (ring[j], ring[(j + 1) % n]);
            if segments_cross(a, b, c, d) {
                return Err(PolygonError::SelfIntersecting(i, j));
            }
        }
    }
    Ok(ring)
}

fn cross(o: Vec2, a: Vec2, b: Vec2) -> f32 {
    (a - o).perp_dot(b - o)
}

/// Whether segments ab and cd properly cross (touching at an end point does not count).
fn segments_cross(a: Vec2, b: Vec2, c: Vec2, d: Vec2) -> bool {
    let d1 = cross(c, d, a);
    let d2 = cross(c, d, b);
    let d3 = cross(a, b, c);
    let d4 = cross(a, b, d);
    ((d1 > 0.0 && d2 < 0.0) || (d1 < 0.0 && d2 > 0.0))
        && ((d3 > 0.0 && d4 < 0.0) || (d3 < 0.0 && d4 > 0.0))
}

/// Convex hull (Andrew's monotone chain), counter-clockwise, without collinear points.
pub fn convex_hull(points: &[Vec2]) -> Vec<Vec2> {
    let mut pts: Vec<Vec2> = points.iter().copied().filter(|p| p.is_finite()).collect();
    pts.sort_by(|a, b| a.x.total_cmp(&b.x).then(a.y.total_cmp(&b.y)));
    pts.dedup();
    if pts.len() < 3 {
        return pts;
    }
    let mut hull: Vec<Vec2> = Vec::with_capacity(pts.len() * 2);
    for pass in 0..2 {
        let start = hull.len();
        let iter: Box<dyn Iterator<Item = &Vec2>> = if pass == 0 {
            Box::new(pts.iter())
        } else {
            Box::new(pts.iter().rev())
        };
        for &p in iter {
            while hull.len() >= start + 2
                && cross(hull[hull.len() - 2], hull[hull.len() - 1], p) <= 0.0
            {
                hull.pop();
            }
            hull.push(p);
        }
        hull.pop();
    }
    hull
}

/// Intersection of two convex polygons (Sutherland–Hodgman). Both counter-clockwise.
pub fn clip_convex(subject: &[Vec2], clip: &[Vec2]) -> Vec<Vec2> {
    let mut output = subject.to_vec();
    let n = clip.len();
    for i in 0..n {
        if output.is_empty() {
            break;
        }
        let (a, b) = (clip[i], clip[(i + 1) % n]);
        let input = std::mem::take(&mut output);
        let m = input.len();
        for j in 0..m {
            let (p, q) = (input[j], input[(j + 1) % m]);
            let (sp, sq) = (cross(a, b, p), cross(a, b, q));
            if sp >= 0.0 {
                output.push(p);
            }
            if (sp >= 0.0) != (sq >= 0.0) {
                let t = sp / (sp - sq);
                output.push(p + (q - p) * t);
            }
        }
    }
    output
}

#[cfg(test)]
mod tests {
    use super::*;

    fn square(x0: f32, y0: f32, s: f32) -> Vec<Vec2> {
        vec![
            Vec2::new(x0, y0),
            Vec2::new(x0 + s, y0),
            Vec2::new(x0 + s, y0 + s),
            Vec2::new(x0, y0 + s),
        ]
    }

    #[test]
    fn area_containment_and_clipping() {
        let a = square(0.0, 0.0, 2.0);
        assert_eq!(area(&a), 4.0);
        assert!(contains(&a, Vec2::new(1.0, 1.0)));
        assert!(!contains(&a, Vec2::new(3.0, 1.0)));
        let b = square(1.0, 1.0, 2.0);
        assert!((area(&clip_convex(&a, &b)) - 1.0).abs() < 1e-5);
        assert!(clip_convex(&a, &square(5.0, 5.0, 1.0)).len() < 3);
    }

    #[test]
    fn ring_validation() {
        assert!(validate_ring(&square(0.0, 0.0, 1.0)).is_ok());
        let mut closed = square(0.0, 0.0, 1.0);
        closed.push(closed[0]);
        assert_eq!(validate_ring(&closed).map(|r| r.len()), Ok(4));
        assert_eq!(
            validate_ring(&[Vec2::ZERO, Vec2::X]),
            Err(PolygonError::TooFewVertices(2))
        );
        let bowtie = [
            Vec2::ZERO,
            Vec2::new(3.0, 2.0),
            Vec2::new(3.0, 0.0),
            Vec2::new(0.0, 1.0),
        ];
        assert!(matches!(
            validate_ring(&bowtie),
            Err(PolygonError::SelfIntersecting(..))
        ));
        assert_eq!(
            validate_ring(&[Vec2::ZERO, Vec2::X, Vec2::X * 2.0]),
            Err(PolygonError::Degenerate)
        );
    }

    #[test]
    fn hull_of_square_with_inner_points() {
        let mut pts = square(0.0, 0.0, 1.0);
        pts.push(Vec2::splat(0.5));
        pts.push(Vec2::new(0.5, 0.0));
        let hull = convex_hull(&pts);
        assert_eq!(hull.len(), 4);
        assert!(signed_area(&hull) > 0.0);
    }
}
