//! DBSCAN clustering (Ester et al. 1996) on a grid of cubes one radius over √3 wide, as in
//! Gunawan's and de Berg et al.'s grid algorithm: any two points in one cube are neighbours,
//! so a cube holding `min_points` points makes them all core points and joins them into one
//! cluster without a distance; a point's neighbours lie in the 5 × 5 × 5 cubes around its own.
//! Clusters are the connected components of the core points; every cube pair is tested
//! (until one close pair is found) only while the two are not yet joined.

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

/// Cube coordinates beyond this (in cubes) fall back to the kd-tree clustering: an `i32` key
/// stays exact.
const MAX_CUBE: f32 = 1.0e6;

/// The box of cubes is allocated whole when it holds at most this many cubes per point (or
/// [`SMALL_BOX`]); points spread wider fall back to the kd-tree clustering.
const MAX_CUBES_PER_POINT: usize = 32;
const SMALL_BOX: usize = 1 << 15;

/// What a cell of the box holds when no point falls in it.
const EMPTY: u32 = u32::MAX;

/// The finite points bucketed by the cube they fall in, stored cube by cube, and the box of
/// cubes around them as one array (two empty cubes of padding on every side), so that a
/// cube's neighbours (cubes at most two steps away along every axis) are found by offsets.
struct Cubes {
    radius_sq: f32,
    /// Each occupied cube's range of `members`.
    ranges: Vec<(u32, u32)>,
    /// Point indices, cube by cube, ascending within a cube.
    members: Vec<u32>,
    /// Each point's cube (`u32::MAX` for a non-finite point, never anyone's neighbour).
    cube_of: Vec<u32>,
    /// Each cube's cell in `cells`.
    cell_of: Vec<u32>,
    /// The padded box, x-major: the cube at each cell, or [`EMPTY`].
    cells: Vec<u32>,
    /// Cell offsets of the 124 neighbours: the 26 adjacent ones first, and of each ring the
    /// half ahead (after the cube in (x, y, z) order) before the half behind.
    offsets: Vec<isize>,
}

impl Cubes {
    /// `None` when the radius is not positive, a point lies too far out for exact keys, or
    /// the box would hold more than `max_cells` cells.
    fn new(points: &[Vec3], radius: f32, max_cells: usize) -> Option<Self> {
        // A hair narrower than radius / √3, so that rounding in the division cannot put two
        // points of one cube more than the radius apart.
        let side = radius / 3f32.sqrt() * (1.0 - 1e-4);
        if !(side > 0.0 && side.is_finite()) {
            return None;
        }
        let mut keys: Vec<[i64; 3]> = Vec::with_capacity(points.len());
        let (mut lo, mut hi) = ([i64::MAX; 3], [i64::MIN; 3]);
        for p in points {
            if !p.is_finite() {
                keys.push([i64::MIN; 3]);
                continue;
            }
            let q = (glam::Vec3A::from(*p) / side).floor();
            if q.abs().max_element() > MAX_CUBE {
                return None;
            }
            let key = Vec3::from(q).as_i64vec3().to_array();
            for a in 0..3 {
                lo[a] = lo[a].min(key[a]);
                hi[a] = hi[a].max(key[a]);
            }
            keys.push(key);
        }
        if lo[0] > hi[0] {
            // No finite point: an empty box.
            (lo, hi) = ([0; 3], [0; 3]);
        }
        let extent = |a: usize| (hi[a] - lo[a] + 5) as usize;
        let (nx, ny, nz) = (extent(0), extent(1), extent(2));
        let volume = nx.checked_mul(ny)?.checked_mul(nz)?;
        // Cells are numbered in `u32`.
        if volume > max_cells.min(u32::MAX as usize) {
            return None;
        }
        let cell_at = |k: &[i64; 3]| {
            let d = |a: usize| (k[a] - lo[a] + 2) as usize;
            (d(0) * ny + d(1)) * nz + d(2)
        };
        let mut cells = vec![EMPTY; volume];
        let mut cell_of: Vec<u32> = Vec::new();
        let mut counts: Vec<u32> = Vec::new();
        let mut cube_of = vec![u32::MAX; points.len()];
        for (i, key) in keys.iter().enumerate() {
            if key[0] == i64::MIN {
                continue;
            }
            let cell = cell_at(key);
            if cells[cell] == EMPTY {
                cells[cell] = cell_of.len() as u32;
                cell_of.push(cell as u32);
                counts.push(0);
            }
            let c = cells[cell];
            counts[c as usize] += 1;
            cube_of[i] = c;
        }
        // Members cube by cube, each cube's in point order.
        let mut ranges = Vec::with_capacity(counts.len());
        let mut at = 0u32;
        for &n in &counts {
            ranges.push((at, at));
            at += n;
        }
        let mut members = vec![0u32; at as usize];
        for (i, &c) in cube_of.iter().enumerate() {
            if c != u32::MAX {
                let r = &mut ranges[c as usize];
                members[r.1 as usize] = i as u32;
                r.1 += 1;
            }
        }
        let (sy, sx) = (nz as isize, (ny * nz) as isize);
        // Adjacent before far; within each, the half after (0, 0, 0) in (x, y, z) order first.
        let mut offsets: Vec<(bool, bool, isize)> = Vec::with_capacity(124);
        for dx in -2isize..=2 {
            for dy in -2isize..=2 {
                for dz in -2isize..=2 {
                    if (dx, dy, dz) != (0, 0, 0) {
                        let far = dx.abs().max(dy.abs()).max(dz.abs()) > 1;
                        let behind = (dx, dy, dz) < (0, 0, 0);
                        offsets.push((far, behind, dx * sx + dy * sy + dz));
                    }
                }
            }
        }
        offsets.sort_by_key(|&(far, behind, _)| (far, behind));
        Some(Self {
            radius_sq: radius * radius,
            ranges,
            members,
            cube_of,
            cell_of,
            cells,
            offsets: offsets.into_iter().map(|(.., o)| o).collect(),
        })
    }

    fn len(&self) -> usize {
        self.ranges.len()
    }

    fn members(&self, c: usize) -> &[u32] {
        let (a, b) = self.ranges[c];
        &self.members[a as usize..b as usize]
    }

    /// The occupied cubes among `offsets` around cube `c`.
    fn around<'a>(&'a self, c: usize, offsets: &'a [isize]) -> impl Iterator<Item = u32> + 'a {
        // The padding keeps every offset cell inside the box.
        let cell = self.cell_of[c] as isize;
        offsets
            .iter()
            .map(move |&o| self.cells[(cell + o) as usize])
            .filter(|&m| m != EMPTY)
    }

    /// Every occupied neighbour of cube `c`, the adjacent ones first.
    fn neighbours(&self, c: usize) -> impl Iterator<Item = u32> + '_ {
        self.around(c, &self.offsets)
    }

    /// The occupied adjacent neighbours of cube `c` (`adjacent`) or the farther ones, on the
    /// side after it in (x, y, z) order only: every pair of neighbours once.
    fn ring_ahead(&self, c: usize, adjacent: bool) -> impl Iterator<Item = u32> + '_ {
        let ahead = if adjacent {
            &self.offsets[..13]
        } else {
            &self.offsets[26..26 + 49]
        };
        self.around(c, ahead)
    }
}

/// Union–find over cubes, roots by path halving.
fn find(parent: &mut [u32], mut c: u32) -> u32 {
    while parent[c as usize] != c {
        let up = parent[parent[c as usize] as usize];
        parent[c as usize] = up;
        c = up;
    }
    c
}

impl Dbscan {
    /// A clusterer with the given radius and density.
    pub fn new(eps_m: f32, min_points: usize) -> Self {
        Self { eps_m, min_points }
    }

    /// Cluster label of every point (`None` = noise). Labels are `0..k`, numbered in the
    /// order of each cluster's lowest core point index, and a border point near several
    /// clusters belongs to the lowest-numbered: what the classic expansion gives when it
    /// grows each cluster whole from the lowest unvisited core point (the reference,
    /// [`Self::cluster_kd_tree`], does exactly that).
    pub fn cluster(&self, points: &[Vec3]) -> Vec<Option<usize>> {
        if self.min_points == 0 {
            // Every point, even a non-finite one, is then a core point: the classic
            // expansion's corner case, left to it.
            return self.cluster_kd_tree(points);
        }
        let max_cells = (points.len().saturating_mul(MAX_CUBES_PER_POINT)).max(SMALL_BOX);
        self.cluster_within(points, max_cells)
    }

    /// [`Self::cluster`] on a box of at most `max_cells` cubes, else by the kd-tree.
    fn cluster_within(&self, points: &[Vec3], max_cells: usize) -> Vec<Option<usize>> {
        let Some(cubes) = Cubes::new(points, self.eps_m, max_cells) else {
            return self.cluster_kd_tree(points);
        };
        let near = |i: u32, j: u32| {
            points[i as usize].distance_squared(points[j as usize]) <= cubes.radius_sq
        };
        // Core points: a full cube's at once, else counted until `min_points`.
        let mut core = vec![false; points.len()];
        for c in 0..cubes.len() {
            let own = cubes.members(c);
            if own.len() >= self.min_points {
                own.iter().for_each(|&i| core[i as usize] = true);
                continue;
            }
            for &i in own {
                let mut count = own.len();
                'count: for m in cubes.neighbours(c) {
                    for &j in cubes.members(m as usize) {
                        if near(i, j) {
                            count += 1;
                            if count >= self.min_points {
                                break 'count;
                            }
                        }
                    }
                }
                core[i as usize] = count >= self.min_points;
            }
        }
        // Components of the core points, cube by cube.
        let has_core: Vec<bool> = (0..cubes.len())
            .map(|c| cubes.members(c).iter().any(|&i| core[i as usize]))
            .collect();
        let mut parent: Vec<u32> = (0..cubes.len() as u32).collect();
        // Adjacent cubes first: they join most components, so that the farther pairs are
        // mostly found joined already and need no distance.
        for adjacent in [true, false] {
            for c in 0..cubes.len() {
                if !has_core[c] {
                    continue;
                }
                for m in cubes.ring_ahead(c, adjacent) {
                    if !has_core[m as usize] {
                        continue;
                    }
                    let (a, b) = (find(&mut parent, c as u32), find(&mut parent, m));
                    if a == b {
                        continue;
                    }
                    let close = cubes.members(c).iter().any(|&i| {
                        core[i as usize]
                            && cubes
                                .members(m as usize)
                                .iter()
                                .any(|&j| core[j as usize] && near(i, j))
                    });
                    if close {
                        parent[a.max(b) as usize] = a.min(b);
                    }
                }
            }
        }
        // Labels in the order of each component's lowest core point.
        let mut lowest = vec![u32::MAX; cubes.len()];
        for (i, _) in core.iter().enumerate().filter(|(_, c)| **c) {
            let root = find(&mut parent, cubes.cube_of[i]) as usize;
            lowest[root] = lowest[root].min(i as u32);
        }
        let mut roots: Vec<u32> = (0..cubes.len() as u32)
            .filter(|&r| lowest[r as usize] != u32::MAX)
            .collect();
        roots.sort_unstable_by_key(|&r| lowest[r as usize]);
        let mut label_of_root = vec![usize::MAX; cubes.len()];
        for (l, &r) in roots.iter().enumerate() {
            label_of_root[r as usize] = l;
        }
        let mut cube_label = vec![usize::MAX; cubes.len()];
        for (c, label) in cube_label.iter_mut().enumerate() {
            if has_core[c] {
                *label = label_of_root[find(&mut parent, c as u32) as usize];
            }
        }
        // Core points take their component's label; a border point the lowest label among
        // the core points within reach (in its own cube every point is).
        let mut labels = vec![None; points.len()];
        for (i, label) in labels.iter_mut().enumerate() {
            let c = cubes.cube_of[i];
            if c == u32::MAX {
                continue;
            }
            let c = c as usize;
            if core[i] {
                *label = Some(cube_label[c]);
                continue;
            }
            let mut best = cube_label[c];
            for m in cubes.neighbours(c) {
                let l = cube_label[m as usize];
                if l < best
                    && cubes
                        .members(m as usize)
                        .iter()
                        .any(|&j| core[j as usize] && near(i as u32, j))
                {
                    best = l;
                }
            }
            *label = (best != usize::MAX).then_some(best);
        }
        labels
    }

    /// The same clustering by the classic expansion, each point's neighbours found by a
    /// kd-tree radius query: slower than [`Self::cluster`], and the independent reference it
    /// is tested and benchmarked against.
    pub fn cluster_kd_tree(&self, points: &[Vec3]) -> Vec<Option<usize>> {
        let index = PointIndex::new(points);
        cluster(points.len(), self.min_points, |i, out| {
            out.clear();
            if points[i].is_finite() {
                out.extend(index.within(points[i], self.eps_m));
            }
        })
    }

    /// The points of the largest cluster (ties go to the lower label); empty when every point
    /// is noise.
    pub fn largest_cluster(&self, points: &[Vec3]) -> Vec<Vec3> {
        let labels = self.cluster(points);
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
                // A point met earlier as noise is still this cluster's border point.
                queue.extend(
                    found
                        .iter()
                        .copied()
                        .filter(|&m| !visited[m] || labels[m].is_none()),
                );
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
        let labels = Dbscan::new(0.05, 5).cluster(&pts);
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
            min_points in 0usize..16,
        ) {
            let mut pts: Vec<Vec3> = points.into_iter().map(Vec3::from_array).collect();
            if pts.len() > 3 {
                pts[3] = Vec3::NAN; // never a neighbour, always noise
            }
            let dbscan = Dbscan::new(eps, min_points);
            let reference = dbscan.cluster_kd_tree(&pts);
            proptest::prop_assert_eq!(&dbscan.cluster(&pts), &reference);
            // The box of cubes however sparse (`cluster` falls back to the kd-tree for a
            // sparse one; below 3 cm a box of 1 m has millions of cubes, too slow to test).
            if min_points > 0 && eps >= 0.03 {
                proptest::prop_assert_eq!(&dbscan.cluster_within(&pts, usize::MAX), &reference);
            }
        }

        /// Voxel-spaced surfaces with jitter and specks, as fusion feeds it: full cubes,
        /// border points between clusters, noise.
        #[test]
        fn dense_surfaces_cluster_as_kd_tree_queries_do(
            size in proptest::array::uniform2(2usize..30),
            jitter in proptest::collection::vec(proptest::array::uniform3(-0.01f32..0.01), 900),
            specks in proptest::collection::vec(proptest::array::uniform3(-1.0f32..1.0), 0..40),
            gap in 0.0f32..0.3,
            min_points in 1usize..20,
        ) {
            let step = 0.025;
            let mut pts = Vec::new();
            for i in 0..size[0] {
                for j in 0..size[1] {
                    let x = i as f32 * step + if i >= size[0] / 2 { gap } else { 0.0 };
                    pts.push(Vec3::new(x, j as f32 * step, 0.0));
                }
            }
            for (p, d) in pts.iter_mut().zip(&jitter) {
                *p += Vec3::from_array(*d);
            }
            pts.extend(specks.iter().map(|s| Vec3::from_array(*s)));
            let dbscan = Dbscan::new(0.1, min_points);
            proptest::prop_assert_eq!(dbscan.cluster(&pts), dbscan.cluster_kd_tree(&pts));
        }
    }

    #[test]
    fn a_point_met_first_as_noise_is_a_border_point_of_a_later_cluster() {
        // Point 0 has one neighbour (too few), but that neighbour is a core point.
        let pts = [
            Vec3::ZERO,
            Vec3::new(0.09, 0.0, 0.0),
            Vec3::new(0.12, 0.0, 0.0),
            Vec3::new(0.12, 0.01, 0.0),
            Vec3::new(0.12, 0.0, 0.01),
            Vec3::new(0.13, 0.0, 0.0),
        ];
        let dbscan = Dbscan::new(0.1, 4);
        assert_eq!(dbscan.cluster(&pts), vec![Some(0); 6]);
        assert_eq!(dbscan.cluster_kd_tree(&pts), vec![Some(0); 6]);
    }

    #[test]
    fn points_spread_wide_are_clustered_by_the_kd_tree() {
        let pts: Vec<Vec3> = (0..20).map(|i| Vec3::ONE * i as f32 * 0.6).collect();
        let dbscan = Dbscan::new(0.1, 1);
        assert!(Cubes::new(&pts, 0.1, 1 << 15).is_none());
        assert!(Cubes::new(&pts, 0.1, usize::MAX).is_some());
        assert_eq!(dbscan.cluster(&pts), (0..20).map(Some).collect::<Vec<_>>());
    }

    #[test]
    fn all_noise_gives_empty_cluster() {
        let pts = [Vec3::ZERO, Vec3::X * 10.0];
        assert!(Dbscan::new(0.1, 3).largest_cluster(&pts).is_empty());
        assert!(Dbscan::new(0.1, 3).cluster(&[]).is_empty());
    }
}
