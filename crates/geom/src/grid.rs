//! A 2D occupancy grid over the world's x–y plane.

use glam::Vec2;
use serde::{Deserialize, Serialize};

/// A cell index `(x, y)`: column and row, from the grid's origin corner.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord, Serialize, Deserialize)]
pub struct Cell {
    /// Column (along world x).
    pub x: i32,
    /// Row (along world y).
    pub y: i32,
}

impl Cell {
    /// A cell from its column and row.
    pub const fn new(x: i32, y: i32) -> Self {
        Self { x, y }
    }
}

/// What is known of a cell.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub enum CellState {
    /// Traversable floor.
    Free,
    /// An obstacle (wall, furniture, or inflated margin).
    Occupied,
    /// Never observed.
    Unknown,
}

/// A regular grid of square cells in the world's x–y plane. Cell `(0, 0)` has its lower-left
/// corner at `origin_in_world`; cell `(i, j)` covers
/// `origin + [i, i+1) · cell_m × [j, j+1) · cell_m`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct OccupancyGrid {
    /// World x–y of the lower-left corner of cell (0, 0).
    pub origin_in_world: Vec2,
    /// Side of a cell, metres.
    pub cell_m: f32,
    /// Number of columns.
    pub width: u32,
    /// Number of rows.
    pub height: u32,
    cells: Vec<CellState>,
}

impl OccupancyGrid {
    /// A grid of `width × height` cells, all in state `fill`.
    pub fn new(
        origin_in_world: Vec2,
        cell_m: f32,
        width: u32,
        height: u32,
        fill: CellState,
    ) -> Self {
        Self {
            origin_in_world,
            cell_m,
            width,
            height,
            cells: vec![fill; width as usize * height as usize],
        }
    }

    /// The smallest grid that covers the world rectangle `[min, max]` plus `margin_m` on every
    /// side.
    pub fn covering(
        min_in_world: Vec2,
        max_in_world: Vec2,
        margin_m: f32,
        cell_m: f32,
        fill: CellState,
    ) -> Self {
        let origin = min_in_world - Vec2::splat(margin_m);
        let extent = max_in_world + Vec2::splat(margin_m) - origin;
        let width = (extent.x / cell_m).ceil().max(1.0) as u32;
        let height = (extent.y / cell_m).ceil().max(1.0) as u32;
        Self::new(origin, cell_m, width, height, fill)
    }

    /// Whether the cell lies on the grid.
    pub fn in_bounds(&self, c: Cell) -> bool {
        c.x >= 0 && c.y >= 0 && (c.x as u32) < self.width && (c.y as u32) < self.height
    }

    fn idx(&self, c: Cell) -> usize {
        c.y as usize * self.width as usize + c.x as usize
    }

    /// Flat index of an in-bounds cell (row-major), for per-cell arrays.
    pub fn flat_index(&self, c: Cell) -> Option<usize> {
        self.in_bounds(c).then(|| self.idx(c))
    }

    /// The cell of a flat index.
    pub fn cell_of_index(&self, i: usize) -> Cell {
        Cell::new(
            (i % self.width as usize) as i32,
            (i / self.width as usize) as i32,
        )
    }

    /// Number of cells.
    pub fn len(&self) -> usize {
        self.cells.len()
    }

    /// Whether the grid has no cell.
    pub fn is_empty(&self) -> bool {
        self.cells.is_empty()
    }

    /// The cell holding a world point, or `None` off the grid.
    pub fn cell_at(&self, point_in_world: Vec2) -> Option<Cell> {
        let local = (point_in_world - self.origin_in_world) / self.cell_m;
        if !local.is_finite() {
            return None;
        }
        let c = Cell::new(local.x.floor() as i32, local.y.floor() as i32);
        self.in_bounds(c).then_some(c)
    }

    /// World x–y of a cell's centre.
    pub fn cell_center(&self, c: Cell) -> Vec2 {
        self.origin_in_world + (Vec2::new(c.x as f32, c.y as f32) + 0.5) * self.cell_m
    }

    /// State of a cell; off-grid cells are [`CellState::Unknown`].
    pub fn get(&self, c: Cell) -> CellState {
        if self.in_bounds(c) {
            self.cells[self.idx(c)]
        } else {
            CellState::Unknown
        }
    }

    /// Whether a cell is on the grid and free.
    pub fn is_free(&self, c: Cell) -> bool {
        self.get(c) == CellState::Free
    }

    /// Sets a cell's state (off-grid cells are ignored).
    pub fn set(&mut self, c: Cell, state: CellState) {
        if self.in_bounds(c) {
            let i = self.idx(c);
            self.cells[i] = state;
        }
    }

    /// Marks every cell whose centre lies within `half_width_m` of the world segment `a–b`.
    pub fn mark_segment(
        &mut self,
        a_in_world: Vec2,
        b_in_world: Vec2,
        half_width_m: f32,
        state: CellState,
    ) {
        let lo = a_in_world.min(b_in_world) - Vec2::splat(half_width_m);
        let hi = a_in_world.max(b_in_world) + Vec2::splat(half_width_m);
        let (c0, c1) = (self.clamped_cell(lo), self.clamped_cell(hi));
        let ab = b_in_world - a_in_world;
        let len2 = ab.length_squared();
        for y in c0.y..=c1.y {
            for x in c0.x..=c1.x {
                let c = Cell::new(x, y);
                let p = self.cell_center(c);
                let t = if len2 > 0.0 {
                    ((p - a_in_world).dot(ab) / len2).clamp(0.0, 1.0)
                } else {
                    0.0
                };
                if p.distance(a_in_world + ab * t) <= half_width_m {
                    self.set(c, state);
                }
            }
        }
    }

    /// Marks every cell whose centre lies inside the polygon.
    pub fn mark_polygon(&mut self, polygon_in_world: &[Vec2], state: CellState) {
        if polygon_in_world.len() < 3 {
            return;
        }
        let lo = polygon_in_world
            .iter()
            .copied()
            .fold(Vec2::splat(f32::INFINITY), Vec2::min);
        let hi = polygon_in_world
            .iter()
            .copied()
            .fold(Vec2::splat(f32::NEG_INFINITY), Vec2::max);
        let (c0, c1) = (self.clamped_cell(lo), self.clamped_cell(hi));
        for y in c0.y..=c1.y {
            for x in c0.x..=c1.x {
                let c = Cell::new(x, y);
                if crate::polygon::contains(polygon_in_world, self.cell_center(c)) {
                    self.set(c, state);
                }
            }
        }
    }

    fn clamped_cell(&self, point_in_world: Vec2) -> Cell {
        let local = ((point_in_world - self.origin_in_world) / self.cell_m).floor();
        Cell::new(
            (local.x as i32).clamp(0, self.width as i32 - 1),
            (local.y as i32).clamp(0, self.height as i32 - 1),
        )
    }

    /// Number of cells in a state.
    pub fn count(&self, state: CellState) -> usize {
        self.cells.iter().filter(|s| **s == state).count()
    }

    /// A copy in which every cell whose centre lies within `radius_m` of an occupied cell's
    /// centre is occupied too: the configuration space of a round robot of that radius.
    /// Unknown cells stay unknown unless reached by the margin.
    pub fn inflate(&self, radius_m: f32) -> OccupancyGrid {
        // A hair over the exact ratio, so that 0.45 m / 0.05 m is 9 cells and not 8.99.
        let r = (radius_m / self.cell_m + 1e-4).max(0.0);
        let reach = r.floor() as i32;
        let offsets: Vec<(i32, i32)> = (-reach..=reach)
            .flat_map(|dy| (-reach..=reach).map(move |dx| (dx, dy)))
            .filter(|(dx, dy)| ((dx * dx + dy * dy) as f32) <= r * r + 1e-6)
            .collect();
        let mut out = self.clone();
        for (i, s) in self.cells.iter().enumerate() {
            if *s != CellState::Occupied {
                continue;
            }
            let c = self.cell_of_index(i);
            for (dx, dy) in &offsets {
                out.set(Cell::new(c.x + dx, c.y + dy), CellState::Occupied);
            }
        }
        out
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    proptest! {
        #[test]
        fn metres_and_cells_round_trip(x in 0f32..9.99, y in 0f32..4.99) {
            let g = OccupancyGrid::new(Vec2::ZERO, 0.05, 200, 100, CellState::Free);
            let c = g.cell_at(Vec2::new(x, y)).expect("on grid");
            let centre = g.cell_center(c);
            prop_assert!((centre.x - x).abs() <= 0.025 + 1e-4 && (centre.y - y).abs() <= 0.025 + 1e-4);
            prop_assert_eq!(g.cell_at(centre), Some(c));
        }

        #[test]
        fn inflation_reaches_exactly_the_radius(ox in 5i32..35, oy in 5i32..35, r in 0.0f32..0.3) {
            let mut g = OccupancyGrid::new(Vec2::ZERO, 0.05, 40, 40, CellState::Free);
            let o = Cell::new(ox, oy);
            g.set(o, CellState::Occupied);
            let inflated = g.inflate(r);
            for i in 0..inflated.len() {
                let c = inflated.cell_of_index(i);
                let d = g.cell_center(c).distance(g.cell_center(o));
                let occupied = inflated.get(c) == CellState::Occupied;
                prop_assert!(occupied == (d <= r + 1e-4) || (d - r).abs() < 1e-3);
            }
        }
    }

    #[test]
    fn off_grid_is_unknown() {
        let g = OccupancyGrid::new(Vec2::new(-1.0, -1.0), 0.1, 20, 20, CellState::Free);
        assert_eq!(g.cell_at(Vec2::new(-1.5, 0.0)), None);
        assert_eq!(g.get(Cell::new(-1, 0)), CellState::Unknown);
        assert_eq!(g.cell_at(Vec2::new(f32::NAN, 0.0)), None);
    }

    #[test]
    fn segment_marks_a_wall() {
        let mut g = OccupancyGrid::new(Vec2::ZERO, 0.1, 30, 30, CellState::Free);
        g.mark_segment(
            Vec2::new(0.0, 1.5),
            Vec2::new(3.0, 1.5),
            0.06,
            CellState::Occupied,
        );
        assert_eq!(g.count(CellState::Occupied), 60);
    }
}
