//! DBSCAN clustering (Ester et al. 1996) on a kd-tree.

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

impl Dbscan {
    /// A clusterer with the given radius and density.
    pub fn new(eps_m: f32, min_points: usize) -> Self {
        Self { eps_m, min_points }
    }

    /// Cluster label of every point (`None` = noise). Labels are `0..k`, numbered in the
    /// order of each cluster's lowest point index, so the result is deterministic.
    pub fn forward(&self, points: &[Vec3]) -> Vec<Option<usize>> {
        let index = PointIndex::new(points);
        let mut labels: Vec<Option<usize>> = vec![None; points.len()];
        let mut visited = vec![false; points.len()];
        let mut next_label = 0;
        for start in 0..points.len() {
            if visited[start] {
                continue;
            }
            visited[start] = true;
            let neighbours = index.within(points[start], self.eps_m);
            if neighbours.len() < self.min_points {
                continue; // noise for now; may become a border point later
            }
            let label = next_label;
            next_label += 1;
            labels[start] = Some(label);
            let mut queue = neighbours;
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
                let more = index.within(points[q], self.eps_m);
                if more.len() >= self.min_points {
                    queue.extend(more.into_iter().filter(|&m| !visited[m]));
                }
            }
        }
        labels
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

    #[test]
    fn all_noise_gives_empty_cluster() {
        let pts = [Vec3::ZERO, Vec3::X * 10.0];
        assert!(Dbscan::new(0.1, 3).largest_cluster(&pts).is_empty());
        assert!(Dbscan::new(0.1, 3).forward(&[]).is_empty());
    }
}
