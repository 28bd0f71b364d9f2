//! DBSCAN clustering (Ester et al. 1996), its neighbour queries answered by a hash grid of
//! cubes one radius wide (a point's neighbours lie in its own cube and the 26 around it).

use glam::Vec3;

use crate::index::PointIndex;

/// DBSCAN with neighbourhood radius `eps_m` and `min_points` (a point counts itself).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Dbscan {
    /// Neighbourhood radius, metres.
    pub eps_m: f32,
    /// Neighbours (including the point itself) that make a core point.
    pub min_points: usize,
}

/// The points bucketed by the cube of side `cell` they fall in, stored cube by cube.
struct Grid {
    cell: f32,
    radius_sq: f32,
    /// Each occupied cube and the range of `sorted` it holds, ordered by cube.
    cubes: Vec<([i32; 3], u32, u32)>,
    /// The finite points, cube by cube: position and index in the input.
    sorted: Vec<(Vec3, u32)>,
    /// Each input point's cube (`None` for a non-finite point, never anyone's neighbour).
    keys: Vec<Option<[i32; 3]>>,
    points: Vec<Vec3>,
}

impl Grid {
    fn new(points: &[Vec3], radius: f32) -> Self {
        // A hair wider than the radius, so that rounding in the division can never put two
        // points within the radius more than one cube apart.
        let cell = (radius * (1.0 + 1e-4)).max(f32::MIN_POSITIVE);
        let keys: Vec<Option<[i32; 3]>> = points
            .iter()
            .map(|p| {
                p.is_finite()
                    .then(|| (*p / cell).floor().as_ivec3().to_array())
            })
            .collect();
        let mut order: Vec<u32> = (0..points.len() as u32)
            .filter(|&i| keys[i as usize].is_some())
            .collect();
        order.sort_by_key(|&i| (keys[i as usize], i));
        let mut cubes: Vec<([i32; 3], u32, u32)> = Vec::new();
        for (at, &i) in order.iter().enumerate() {
            let Some(key) = keys[i as usize] else {
                continue;
            };
            match cubes.last_mut() {
                Some(last) if last.0 == key => last.2 = at as u32 + 1,
                _ => cubes.push((key, at as u32, at as u32 + 1)),
            }
        }
        let sorted = order.iter().map(|&i| (points[i as usize], i)).collect();
        Self {
            cell,
            radius_sq: radius * radius,
            cubes,
            sorted,
            keys,
            points: points.to_vec(),
        }
    }

    /// Indices of the points within the radius of point `i` (inclusive, itself too), in
    /// no particular order.
    fn within(&self, i: usize, out: &mut Vec<usize>) {
        out.clear();
        let Some([x, y, z]) = self.keys[i] else {
            return;
        };
        let q = self.points[i];
        // How far q is from its cube's lower and upper faces, per axis: a neighbouring cube
        // is visited only if its nearest point can be within the radius.
        let lower = q - Vec3::new(x as f32, y as f32, z as f32) * self.cell;
        let gap = |d: i32, low: f32| match d {
            -1 => low.max(0.0),
            1 => (self.cell - low).max(0.0),
            _ => 0.0,
        };
        for dx in -1..=1 {
            let gx = gap(dx, lower.x);
            for dy in -1..=1 {
                let gy = gap(dy, lower.y);
                for dz in -1..=1 {
                    let gz = gap(dz, lower.z);
                    // Visited unless surely out of reach (a margin for the rounding of `lower`).
                    if gx * gx + gy * gy + gz * gz > self.radius_sq * 1.001 {
                        continue;
                    }
                    let key = [x + dx, y + dy, z + dz];
                    let Ok(c) = self.cubes.binary_search_by(|cube| cube.0.cmp(&key)) else {
                        continue;
                    };
                    let (_, from, to) = self.cubes[c];
                    out.extend(
                        self.sorted[from as usize..to as usize]
                            .iter()
                            .filter(|(p, _)| p.distance_squared(q) <= self.radius_sq)
                            .map(|&(_, j)| j as usize),
                    );
                }
            }
        }
    }
}

impl Dbscan {
    /// A clusterer with the given radius and density.
    pub fn new(eps_m: f32, min_points: usize) -> Self {
        Self { eps_m, min_points }
    }

    /// Cluster label of every point (`None` = noise). Labels are `0..k`, numbered in the
    /// order of each cluster's lowest point index, so the result is deterministic (and does
    /// not depend on the order neighbours are found in: a cluster is grown whole before the
    /// next starts, so a border point belongs to the first cluster that reaches it).
    pub fn forward(&self, points: &[Vec3]) -> Vec<Option<usize>> {
        let grid = Grid::new(points, self.eps_m);
        cluster(points.len(), self.min_points, |i, out| grid.within(i, out))
    }

    /// The same clustering with each point's neighbours found by a kd-tree radius query:
    /// slower than [`Self::forward`], and the independent reference it is tested and
    /// benchmarked against.
    pub fn forward_kd_tree(&self, points: &[Vec3]) -> Vec<Option<usize>> {
        let index = PointIndex::new(points);
        cluster(points.len(), self.min_points, |i, out| {
            out.clear();
            out.extend(index.within(points[i], self.eps_m));
        })
    }

    /// The points of the largest cluster (ties go to the lower label); empty when every point
    /// is noise.
    pub fn largest_cluster(&self, points: &[Vec3]) -> Vec<Vec3> {
        let labels = self.forward(points);
        let k = labels.iter().flatten().max().map_or(0, |m| m + 1);
        let mut sizes = vec![0usize; k];
        for l in labels.iter().flatten() {
            sizes[*l] += 1;
        }
        let Some(best) = (0..k).max_by_key(|&l| (sizes[l], std::cmp::Reverse(l))) else {
            return Vec::new();
        };
        points
            .iter()
            .zip(&labels)
            .filter(|(_, l)| **l == Some(best))
            .map(|(p, _)| *p)
            .collect()
    }
}

/// DBSCAN's expansion over `n` points, `within(i, out)` filling `out` with point `i`'s
/// neighbours.
fn cluster(
    n: usize,
    min_points: usize,
    mut within: impl FnMut(usize, &mut Vec<usize>),
) -> Vec<Option<usize>> {
    let mut labels: Vec<Option<usize>> = vec![None; n];
    let mut visited = vec![false; n];
    let mut next_label = 0;
    let mut found = Vec::new();
    let mut queue = Vec::new();
    for start in 0..n {
        if visited[start] {
            continue;
        }
        visited[start] = true;
        within(start, &mut found);
        if found.len() < min_points {
            continue; // noise for now; may become a border point later
        }
        let label = next_label;
        next_label += 1;
        labels[start] = Some(label);
        queue.clear();
        queue.extend_from_slice(&found);
        let mut head = 0;
        while head < queue.len() {
            let q = queue[head];
            head += 1;
            if labels[q].is_none() {
                labels[q] = Some(label);
            }
            if visited[q] {
                continue;
            }
            visited[q] = true;
            within(q, &mut found);
            if found.len() >= min_points {
                queue.extend(found.iter().copied().filter(|&m| !visited[m]));
            }
        }
    }
    labels
}

#[cfg(test)]
mod tests {
    use super::*;

    fn blob(center: Vec3, n: usize, step: f32) -> Vec<Vec3> {
        (0..n)
            .map(|i| {
                center + Vec3::new((i % 5) as f32, ((i / 5) % 5) as f32, (i / 25) as f32) * step
            })
            .collect()
    }

    #[test]
    fn separates_two_blobs_and_noise() {
        let mut pts = blob(Vec3::ZERO, 50, 0.02);
        pts.extend(blob(Vec3::new(5.0, 0.0, 0.0), 30, 0.02));
        pts.push(Vec3::new(-9.0, 9.0, 9.0));
        let labels = Dbscan::new(0.05, 5).forward(&pts);
        assert!(labels[..50].iter().all(|l| *l == Some(0)));
        assert!(labels[50..80].iter().all(|l| *l == Some(1)));
        assert_eq!(labels[80], None);
        assert_eq!(Dbscan::new(0.05, 5).largest_cluster(&pts).len(), 50);
    }

    proptest::proptest! {
        #[test]
        fn the_grid_clusters_as_kd_tree_queries_do(
            points in proptest::collection::vec(proptest::array::uniform3(-0.5f32..0.5), 0..300),
            eps in 0.01f32..0.3,
            min_points in 1usize..8,
        ) {
            let mut pts: Vec<Vec3> = points.into_iter().map(Vec3::from_array).collect();
            if pts.len() > 3 {
                pts[3] = Vec3::NAN; // never a neighbour, always noise
            }
            let dbscan = Dbscan::new(eps, min_points);
            proptest::prop_assert_eq!(dbscan.forward(&pts), dbscan.forward_kd_tree(&pts));
        }
    }

    #[test]
    fn all_noise_gives_empty_cluster() {
        let pts = [Vec3::ZERO, Vec3::X * 10.0];
        assert!(Dbscan::new(0.1, 3).largest_cluster(&pts).is_empty());
        assert!(Dbscan::new(0.1, 3).forward(&[]).is_empty());
    }
}
