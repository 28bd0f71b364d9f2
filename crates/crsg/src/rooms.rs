//! The building and room layer: rooms segmented from wall points and doors.
//!
//! As the paper describes (after Hydra and HOV-SG): wall points in a height band above the
//! floor are projected to an x–y grid, door objects close the gaps they stand in, and the
//! closed contours of the free space are the rooms. Here the closed contours are found by a
//! flood fill of the free cells: a region that reaches the grid's border is the outside, a
//! region smaller than `min_room_area_m2` is noise, the rest are rooms; each room then grows
//! back into the wall cells that the dilation took from it, and its outline is traced.

use std::collections::{BTreeMap, VecDeque};

use glam::{Vec2, Vec3};
use oon_config::CrsgConfig;
use oon_geom::grid::CellState;
use oon_geom::{Cell, Obb, OccupancyGrid, polygon};

/// One segmented room.
#[derive(Debug, Clone, PartialEq)]
pub struct SegmentedRoom {
    /// Outline in world x–y, counter-clockwise.
    pub polygon_in_world: Vec<Vec2>,
    /// Area of its cells, m².
    pub area_m2: f32,
}

/// The result of room segmentation: rooms and a label per grid cell.
#[derive(Debug, Clone)]
pub struct RoomSegmentation {
    /// The rooms, in the order of their first cell (row-major).
    pub rooms: Vec<SegmentedRoom>,
    /// The grid the rooms were segmented on (walls and door lines occupied).
    pub grid: OccupancyGrid,
    labels: Vec<Option<u32>>,
}

impl RoomSegmentation {
    /// The room (index into `rooms`) whose cells hold the point, or the nearest one within
    /// `radius_m` (for objects standing against a wall).
    pub fn room_at(&self, point_in_world: Vec2, radius_m: f32) -> Option<usize> {
        let c = self.grid.cell_at(point_in_world)?;
        let label = |c: Cell| {
            self.grid
                .flat_index(c)
                .and_then(|i| self.labels[i])
                .map(|l| l as usize)
        };
        if let Some(l) = label(c) {
            return Some(l);
        }
        let reach = (radius_m / self.grid.cell_m).ceil() as i32;
        let mut best: Option<(i32, usize)> = None;
        for dy in -reach..=reach {
            for dx in -reach..=reach {
                let d2 = dx * dx + dy * dy;
                if d2 > reach * reach || best.is_some_and(|b| b.0 <= d2) {
                    continue;
                }
                if let Some(l) = label(Cell::new(c.x + dx, c.y + dy)) {
                    best = Some((d2, l));
                }
            }
        }
        best.map(|b| b.1)
    }
}

/// Segments rooms from wall points and door boxes.
pub struct RoomSegmenter {
    cfg: CrsgConfig,
}

impl RoomSegmenter {
    /// A segmenter with the room-layer parameters of `cfg`.
    pub fn new(cfg: &CrsgConfig) -> Self {
        Self { cfg: cfg.clone() }
    }

    /// Segments the rooms. `floor_z` is the floor's height in the world frame; `doors` are
    /// the boxes of the objects recognised as doors. With `floor_points_in_world` (the floor
    /// a camera saw), cells farther than `room_known_radius_m` from seen floor are not free
    /// (unseen: outside, or behind a window), and when no door is known, rooms are split
    /// where the free space narrows below a doorway (erosion by `room_split_radius_m`, then
    /// the cores grown back breadth-first).
    pub fn segment(
        &self,
        wall_points_in_world: &[Vec3],
        floor_points_in_world: &[Vec3],
        floor_z: f32,
        doors: &[Obb],
    ) -> RoomSegmentation {
        let cell = self.cfg.room_cell_m;
        let band: Vec<Vec2> = wall_points_in_world
            .iter()
            .filter(|p| {
                let h = p.z - floor_z;
                h >= self.cfg.wall_band_min_m && h <= self.cfg.wall_band_max_m
            })
            .map(|p| p.truncate())
            .collect();
        if band.is_empty() {
            let grid = OccupancyGrid::new(Vec2::ZERO, cell, 1, 1, CellState::Free);
            return RoomSegmentation {
                rooms: Vec::new(),
                labels: vec![None; grid.len()],
                grid,
            };
        }
        let lo = band
            .iter()
            .copied()
            .fold(Vec2::splat(f32::INFINITY), Vec2::min);
        let hi = band
            .iter()
            .copied()
            .fold(Vec2::splat(f32::NEG_INFINITY), Vec2::max);
        // The margin reaches past the seen-floor radius, so that unseen cells ring the house.
        let margin = (3.0 * cell).max(self.cfg.room_known_radius_m + 2.0 * cell);
        let mut walls = OccupancyGrid::covering(lo, hi, margin, cell, CellState::Free);
        for p in &band {
            if let Some(c) = walls.cell_at(*p) {
                walls.set(c, CellState::Occupied);
            }
        }
        let dilate = self.cfg.wall_dilate_cells as f32 * cell;
        let mut grid = walls.inflate(dilate);
        // Close each door's gap with a line along its long axis, a cell past each end.
        for d in doors {
            let h = d.half_extents;
            let axis_local = if h.x >= h.y { Vec3::X } else { Vec3::Y };
            let half_len = h.x.max(h.y) + cell;
            let axis = (d.rotation * axis_local).truncate().normalize_or_zero();
            let c = d.center.truncate();
            grid.mark_segment(
                c - axis * half_len,
                c + axis * half_len,
                cell.max(dilate),
                CellState::Occupied,
            );
        }

        if !floor_points_in_world.is_empty() {
            mark_unseen(
                &mut grid,
                floor_points_in_world,
                self.cfg.room_known_radius_m,
            );
        }

        let n = grid.len();
        let mut labels: Vec<Option<u32>> = vec![None; n];
        let mut regions: Vec<Vec<usize>> = Vec::new();
        let mut seen = vec![false; n];
        let min_cells = (self.cfg.min_room_area_m2 / (cell * cell)).ceil() as usize;
        if doors.is_empty()
            && !floor_points_in_world.is_empty()
            && self.cfg.room_split_radius_m > 0.0
        {
            split_at_narrows(
                &grid,
                self.cfg.room_split_radius_m,
                min_cells,
                &mut labels,
                &mut regions,
            );
            grow_into_walls(&grid, &mut labels, &mut regions, self.cfg.wall_dilate_cells);
            return self.finish(grid, labels, regions);
        }
        for start in 0..n {
            if seen[start] || grid.get(grid.cell_of_index(start)) != CellState::Free {
                continue;
            }
            let (region, touches_border) = flood(&grid, start, &mut seen);
            if !touches_border && region.len() >= min_cells {
                let l = regions.len() as u32;
                for &i in &region {
                    labels[i] = Some(l);
                }
                regions.push(region);
            }
        }
        grow_into_walls(&grid, &mut labels, &mut regions, self.cfg.wall_dilate_cells);
        self.finish(grid, labels, regions)
    }

    fn finish(
        &self,
        grid: OccupancyGrid,
        labels: Vec<Option<u32>>,
        regions: Vec<Vec<usize>>,
    ) -> RoomSegmentation {
        let cell = grid.cell_m;
        let rooms = regions
            .iter()
            .enumerate()
            .map(|(l, cells)| SegmentedRoom {
                polygon_in_world: trace_outline(&grid, &labels, l as u32),
                area_m2: cells.len() as f32 * cell * cell,
            })
            .collect();
        RoomSegmentation {
            rooms,
            grid,
            labels,
        }
    }
}

const FOUR: [(i32, i32); 4] = [(1, 0), (-1, 0), (0, 1), (0, -1)];

/// Marks occupied every free cell that is not within `radius_m` of seen floor, walking over
/// free cells only (so what is known does not leak through walls).
fn mark_unseen(grid: &mut OccupancyGrid, floor_points_in_world: &[Vec3], radius_m: f32) {
    let steps = (radius_m / grid.cell_m + 1e-4).floor() as u32;
    let mut dist: Vec<Option<u32>> = vec![None; grid.len()];
    let mut queue = VecDeque::new();
    for p in floor_points_in_world {
        if let Some(c) = grid.cell_at(p.truncate())
            && let Some(i) = grid.flat_index(c)
            && grid.get(c) == CellState::Free
            && dist[i].is_none()
        {
            dist[i] = Some(0);
            queue.push_back(i);
        }
    }
    while let Some(i) = queue.pop_front() {
        let Some(d) = dist[i].filter(|d| *d < steps) else {
            continue;
        };
        let c = grid.cell_of_index(i);
        for (dx, dy) in FOUR {
            let nb = Cell::new(c.x + dx, c.y + dy);
            if let Some(j) = grid.flat_index(nb)
                && dist[j].is_none()
                && grid.get(nb) == CellState::Free
            {
                dist[j] = Some(d + 1);
                queue.push_back(j);
            }
        }
    }
    for (i, d) in dist.iter().enumerate() {
        let c = grid.cell_of_index(i);
        if d.is_none() && grid.get(c) == CellState::Free {
            grid.set(c, CellState::Occupied);
        }
    }
}

/// Morphological room splitting: the free space eroded by `radius_m` falls apart at doorways
/// into room cores; cores of at least a quarter of `min_cells` (not touching the border) are
/// grown back over the free cells breadth-first, all at once, so each doorway cell goes to
/// the nearer core. Grown regions smaller than `min_cells` are dropped.
fn split_at_narrows(
    grid: &OccupancyGrid,
    radius_m: f32,
    min_cells: usize,
    labels: &mut [Option<u32>],
    regions: &mut Vec<Vec<usize>>,
) {
    let eroded = grid.inflate(radius_m);
    let n = grid.len();
    let mut seen = vec![false; n];
    let mut queue = VecDeque::new();
    let mut cores = 0u32;
    for start in 0..n {
        if seen[start] || eroded.get(eroded.cell_of_index(start)) != CellState::Free {
            continue;
        }
        let (core, touches_border) = flood(&eroded, start, &mut seen);
        if touches_border || core.len() * 4 < min_cells {
            continue;
        }
        for &i in &core {
            labels[i] = Some(cores);
            queue.push_back(i);
        }
        cores += 1;
    }
    while let Some(i) = queue.pop_front() {
        let Some(l) = labels[i] else { continue };
        let c = grid.cell_of_index(i);
        for (dx, dy) in FOUR {
            let nb = Cell::new(c.x + dx, c.y + dy);
            if let Some(j) = grid.flat_index(nb)
                && labels[j].is_none()
                && grid.get(nb) == CellState::Free
            {
                labels[j] = Some(l);
                queue.push_back(j);
            }
        }
    }
    let mut grown: Vec<Vec<usize>> = vec![Vec::new(); cores as usize];
    for (i, l) in labels.iter().enumerate() {
        if let Some(l) = l {
            grown[*l as usize].push(i);
        }
    }
    // Renumber the big enough regions in order.
    let mut renumber = vec![None; cores as usize];
    for (l, cells) in grown.into_iter().enumerate() {
        if cells.len() >= min_cells {
            renumber[l] = Some(regions.len() as u32);
            regions.push(cells);
        }
    }
    for l in labels.iter_mut() {
        *l = l.and_then(|x| renumber[x as usize]);
    }
}

/// The 4-connected free region holding `start`, and whether it reaches the grid's border.
fn flood(grid: &OccupancyGrid, start: usize, seen: &mut [bool]) -> (Vec<usize>, bool) {
    let mut region = Vec::new();
    let mut border = false;
    let mut queue = VecDeque::from([start]);
    seen[start] = true;
    while let Some(i) = queue.pop_front() {
        region.push(i);
        let c = grid.cell_of_index(i);
        if c.x == 0 || c.y == 0 || c.x as u32 + 1 == grid.width || c.y as u32 + 1 == grid.height {
            border = true;
        }
        for (dx, dy) in FOUR {
            let n = Cell::new(c.x + dx, c.y + dy);
            if let Some(j) = grid.flat_index(n)
                && !seen[j]
                && grid.get(n) == CellState::Free
            {
                seen[j] = true;
                queue.push_back(j);
            }
        }
    }
    region.sort_unstable();
    (region, border)
}

/// Gives each room back the wall cells next to it, up to `layers` cells deep, breadth-first
/// from all rooms at once (a cell goes to the room that reaches it first; ties to the lower
/// cell index).
fn grow_into_walls(
    grid: &OccupancyGrid,
    labels: &mut [Option<u32>],
    regions: &mut [Vec<usize>],
    layers: u32,
) {
    let mut frontier: Vec<usize> = regions.iter().flatten().copied().collect();
    frontier.sort_unstable();
    for _ in 0..layers {
        let mut next = Vec::new();
        for &i in &frontier {
            let Some(l) = labels[i] else { continue };
            let c = grid.cell_of_index(i);
            for (dx, dy) in FOUR {
                let n = Cell::new(c.x + dx, c.y + dy);
                if let Some(j) = grid.flat_index(n)
                    && labels[j].is_none()
                    && grid.get(n) == CellState::Occupied
                {
                    labels[j] = Some(l);
                    regions[l as usize].push(j);
                    next.push(j);
                }
            }
        }
        next.sort_unstable();
        frontier = next;
    }
}

/// The outer outline of the cells labelled `label`, counter-clockwise, in world x–y, with
/// collinear corners removed.
fn trace_outline(grid: &OccupancyGrid, labels: &[Option<u32>], label: u32) -> Vec<Vec2> {
    let inside = |x: i32, y: i32| {
        grid.flat_index(Cell::new(x, y))
            .is_some_and(|i| labels[i] == Some(label))
    };
    // Directed boundary edges between cell corners, region on the left.
    let mut edges: BTreeMap<(i32, i32), Vec<(i32, i32)>> = BTreeMap::new();
    for (i, l) in labels.iter().enumerate() {
        if *l != Some(label) {
            continue;
        }
        let c = grid.cell_of_index(i);
        let (x, y) = (c.x, c.y);
        if !inside(x, y - 1) {
            edges.entry((x, y)).or_default().push((x + 1, y));
        }
        if !inside(x + 1, y) {
            edges.entry((x + 1, y)).or_default().push((x + 1, y + 1));
        }
        if !inside(x, y + 1) {
            edges.entry((x + 1, y + 1)).or_default().push((x, y + 1));
        }
        if !inside(x - 1, y) {
            edges.entry((x, y + 1)).or_default().push((x, y));
        }
    }
    let mut best: Vec<(i32, i32)> = Vec::new();
    let mut best_area = 0.0f32;
    while let Some((&start, _)) = edges.iter().find(|(_, v)| !v.is_empty()) {
        let mut ring = vec![start];
        let mut at = start;
        let mut prev_dir: Option<(i32, i32)> = None;
        while let Some(outs) = edges.get_mut(&at).filter(|o| !o.is_empty()) {
            // At a pinch (cells touching only at a corner) turn right, so that the outline
            // goes on around the far cell and the whole region stays one ring.
            let pick = match prev_dir {
                Some(d) if outs.len() > 1 => outs
                    .iter()
                    .position(|o| (o.0 - at.0, o.1 - at.1) == (d.1, -d.0))
                    .unwrap_or(0),
                _ => 0,
            };
            let next = outs.swap_remove(pick);
            prev_dir = Some((next.0 - at.0, next.1 - at.1));
            at = next;
            if at == start {
                break;
            }
            ring.push(at);
        }
        let pts: Vec<Vec2> = ring
            .iter()
            .map(|&(x, y)| Vec2::new(x as f32, y as f32))
            .collect();
        let area = polygon::signed_area(&pts);
        if area > best_area {
            best_area = area;
            best = ring;
        }
    }
    let n = best.len();
    let simplified: Vec<(i32, i32)> = (0..n)
        .filter(|&i| {
            let (a, b, c) = (best[(i + n - 1) % n], best[i], best[(i + 1) % n]);
            (b.0 - a.0) * (c.1 - b.1) - (b.1 - a.1) * (c.0 - b.0) != 0
        })
        .map(|i| best[i])
        .collect();
    simplified
        .into_iter()
        .map(|(x, y)| grid.origin_in_world + Vec2::new(x as f32, y as f32) * grid.cell_m)
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Wall points of a rectangle `[x0, x1] × [y0, y1]`, 5 cm apart, 0–2.5 m high.
    fn rectangle_walls(x0: f32, y0: f32, x1: f32, y1: f32) -> Vec<Vec3> {
        let mut pts = Vec::new();
        let seg = |a: Vec2, b: Vec2, pts: &mut Vec<Vec3>| {
            let n = (a.distance(b) / 0.05).ceil() as usize;
            for i in 0..=n {
                let p = a + (b - a) * (i as f32 / n as f32);
                for k in 0..=50 {
                    pts.push(p.extend(k as f32 * 0.05));
                }
            }
        };
        let (a, b, c, d) = (
            Vec2::new(x0, y0),
            Vec2::new(x1, y0),
            Vec2::new(x1, y1),
            Vec2::new(x0, y1),
        );
        seg(a, b, &mut pts);
        seg(b, c, &mut pts);
        seg(c, d, &mut pts);
        seg(d, a, &mut pts);
        pts
    }

    #[test]
    fn two_rooms_split_by_a_wall_with_a_door() {
        let mut walls = rectangle_walls(0.0, 0.0, 8.0, 4.0);
        // An inner wall at x = 4 with a door gap from y = 1.5 to 2.5.
        for i in 0..=80 {
            let y = i as f32 * 0.05;
            if !(1.5..=2.5).contains(&y) {
                for k in 0..=50 {
                    walls.push(Vec3::new(4.0, y, k as f32 * 0.05));
                }
            }
        }
        let cfg = CrsgConfig::default();
        // Without the door, the gap joins the two halves into one room.
        let one = RoomSegmenter::new(&cfg).segment(&walls, &[], 0.0, &[]);
        assert_eq!(one.rooms.len(), 1);
        let door = Obb::upright(Vec3::new(4.0, 2.0, 1.0), Vec3::new(0.04, 1.0, 2.0), 0.0);
        let seg = RoomSegmenter::new(&cfg).segment(&walls, &[], 0.0, &[door]);
        assert_eq!(seg.rooms.len(), 2);
        for r in &seg.rooms {
            assert!((r.area_m2 - 16.0).abs() < 1.0, "{}", r.area_m2);
            let traced = polygon::area(&r.polygon_in_world);
            assert!(
                (traced - r.area_m2).abs() < 1e-3,
                "outline area {traced} vs cells {}",
                r.area_m2
            );
            assert!(polygon::signed_area(&r.polygon_in_world) > 0.0);
        }
        let left = seg.room_at(Vec2::new(1.0, 1.0), 0.5).expect("inside");
        let right = seg.room_at(Vec2::new(7.0, 3.0), 0.5).expect("inside");
        assert_ne!(left, right);
        assert!(
            seg.room_at(Vec2::new(4.0, 0.5), 0.5).is_some(),
            "on the wall: nearest room"
        );
        assert_eq!(seg.room_at(Vec2::new(20.0, 20.0), 0.5), None);
    }

    #[test]
    fn seen_floor_closes_wall_gaps_and_doorways_split_rooms_without_doors() {
        let mut walls = rectangle_walls(0.0, 0.0, 8.0, 4.0);
        // A 1.2 m hole in the outer wall the camera never saw past (a window), at y = 0.
        walls.retain(|p| !(p.y < 0.01 && (5.0..6.2).contains(&p.x)));
        for i in 0..=80 {
            let y = i as f32 * 0.05;
            if !(1.55..=2.45).contains(&y) {
                for k in 0..=50 {
                    walls.push(Vec3::new(4.0, y, k as f32 * 0.05));
                }
            }
        }
        // Floor seen inside the house only, every 5 cm.
        let floor: Vec<Vec3> = (1..160)
            .flat_map(|i| (1..80).map(move |j| Vec3::new(i as f32 * 0.05, j as f32 * 0.05, 0.0)))
            .collect();
        let cfg = CrsgConfig::default();
        // Walls alone: the hole joins the house to the outside, no room at all.
        assert!(
            RoomSegmenter::new(&cfg)
                .segment(&walls, &[], 0.0, &[])
                .rooms
                .is_empty()
        );
        let seg = RoomSegmenter::new(&cfg).segment(&walls, &floor, 0.0, &[]);
        assert_eq!(seg.rooms.len(), 2, "{:?}", seg.rooms);
        for r in &seg.rooms {
            assert!((r.area_m2 - 16.0).abs() < 1.5, "{}", r.area_m2);
        }
        assert_ne!(
            seg.room_at(Vec2::new(1.0, 1.0), 0.5),
            seg.room_at(Vec2::new(7.0, 3.0), 0.5)
        );
        // Turned off, the doorway joins them again.
        let joined = RoomSegmenter::new(&CrsgConfig {
            room_split_radius_m: 0.0,
            ..cfg
        })
        .segment(&walls, &floor, 0.0, &[]);
        assert_eq!(joined.rooms.len(), 1);
    }

    #[test]
    fn no_walls_no_rooms() {
        let seg = RoomSegmenter::new(&CrsgConfig::default()).segment(&[], &[], 0.0, &[]);
        assert!(seg.rooms.is_empty());
        assert_eq!(seg.room_at(Vec2::ZERO, 1.0), None);
    }
}
