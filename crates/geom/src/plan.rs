//! Shortest paths on an occupancy grid: A* and single-source geodesic distance fields.
//!
//! Both search the same graph: free cells, 8-connected, a diagonal move only where both cells
//! it passes between are free (no corner cutting); a straight move costs `cell_m`, a diagonal
//! `cell_m · √2`. So the A* path length from s to t equals the geodesic field of s at t.

use std::cmp::Ordering;
use std::collections::{BinaryHeap, HashMap};
use std::sync::{Arc, Mutex, PoisonError};

use glam::Vec2;

use crate::grid::{Cell, OccupancyGrid};

const STEPS: [(i32, i32); 8] = [
    (1, 0),
    (-1, 0),
    (0, 1),
    (0, -1),
    (1, 1),
    (1, -1),
    (-1, 1),
    (-1, -1),
];

/// A path on the grid.
#[derive(Debug, Clone, PartialEq)]
pub struct GridPath {
    /// The cells from start to goal, both included.
    pub cells: Vec<Cell>,
    /// Length in metres.
    pub length_m: f64,
}

impl GridPath {
    /// The path as world x–y points at the cell centres.
    pub fn points_in_world(&self, grid: &OccupancyGrid) -> Vec<Vec2> {
        self.cells.iter().map(|c| grid.cell_center(*c)).collect()
    }
}

/// The moves out of `c` with their cost in cells (1 or √2).
fn neighbours(grid: &OccupancyGrid, c: Cell) -> impl Iterator<Item = (Cell, f64)> + '_ {
    STEPS.iter().filter_map(move |&(dx, dy)| {
        let n = Cell::new(c.x + dx, c.y + dy);
        if !grid.is_free(n) {
            return None;
        }
        if dx != 0 && dy != 0 {
            let side_a = Cell::new(c.x + dx, c.y);
            let side_b = Cell::new(c.x, c.y + dy);
            if !grid.is_free(side_a) || !grid.is_free(side_b) {
                return None;
            }
            Some((n, std::f64::consts::SQRT_2))
        } else {
            Some((n, 1.0))
        }
    })
}

#[derive(PartialEq)]
struct Entry {
    priority: f64,
    index: usize,
}
impl Eq for Entry {}
impl Ord for Entry {
    fn cmp(&self, other: &Self) -> Ordering {
        // Min-heap on priority, ties broken by index: deterministic.
        other
            .priority
            .total_cmp(&self.priority)
            .then_with(|| other.index.cmp(&self.index))
    }
}
impl PartialOrd for Entry {
    fn partial_cmp(&self, other: &Self) -> Option<Ordering> {
        Some(self.cmp(other))
    }
}

fn octile(a: Cell, b: Cell) -> f64 {
    let dx = f64::from((a.x - b.x).abs());
    let dy = f64::from((a.y - b.y).abs());
    dx.max(dy) + (std::f64::consts::SQRT_2 - 1.0) * dx.min(dy)
}

/// Shortest path from `start` to `goal` through free cells, or `None` when either is not free
/// or no path exists.
pub fn astar(grid: &OccupancyGrid, start: Cell, goal: Cell) -> Option<GridPath> {
    let (s, t) = (grid.flat_index(start)?, grid.flat_index(goal)?);
    if !grid.is_free(start) || !grid.is_free(goal) {
        return None;
    }
    let mut g = vec![f64::INFINITY; grid.len()];
    let mut parent = vec![usize::MAX; grid.len()];
    let mut closed = vec![false; grid.len()];
    let mut open = BinaryHeap::new();
    g[s] = 0.0;
    open.push(Entry {
        priority: octile(start, goal),
        index: s,
    });
    while let Some(Entry { index, .. }) = open.pop() {
        if closed[index] {
            continue;
        }
        closed[index] = true;
        if index == t {
            break;
        }
        let c = grid.cell_of_index(index);
        for (n, cost) in neighbours(grid, c) {
            let ni = grid.idx_unchecked(n);
            let cand = g[index] + cost;
            if cand < g[ni] {
                g[ni] = cand;
                parent[ni] = index;
                open.push(Entry {
                    priority: cand + octile(n, goal),
                    index: ni,
                });
            }
        }
    }
    if !g[t].is_finite() {
        return None;
    }
    let mut cells = vec![goal];
    let mut i = t;
    while i != s {
        i = parent[i];
        cells.push(grid.cell_of_index(i));
    }
    cells.reverse();
    Some(GridPath {
        cells,
        length_m: g[t] * f64::from(grid.cell_m),
    })
}

/// Geodesic distances from one source cell to every cell of the grid (Dijkstra), metres;
/// infinite where unreachable.
#[derive(Debug, Clone)]
pub struct GeodesicField {
    source: Cell,
    width: u32,
    cell_m: f32,
    distance_cells: Vec<f64>,
}

impl GeodesicField {
    /// Computes the field from `source` (a field with every distance infinite when the source
    /// is not a free cell).
    pub fn new(grid: &OccupancyGrid, source: Cell) -> Self {
        let mut dist = vec![f64::INFINITY; grid.len()];
        if let (Some(s), true) = (grid.flat_index(source), grid.is_free(source)) {
            dist[s] = 0.0;
            let mut open = BinaryHeap::new();
            open.push(Entry {
                priority: 0.0,
                index: s,
            });
            while let Some(Entry { priority, index }) = open.pop() {
                if priority > dist[index] {
                    continue;
                }
                let c = grid.cell_of_index(index);
                for (n, cost) in neighbours(grid, c) {
                    let ni = grid.idx_unchecked(n);
                    let cand = dist[index] + cost;
                    if cand < dist[ni] {
                        dist[ni] = cand;
                        open.push(Entry {
                            priority: cand,
                            index: ni,
                        });
                    }
                }
            }
        }
        Self {
            source,
            width: grid.width,
            cell_m: grid.cell_m,
            distance_cells: dist,
        }
    }

    /// The source cell.
    pub fn source(&self) -> Cell {
        self.source
    }

    /// Geodesic distance (metres) from the source to `c`; infinite when unreachable or off
    /// the grid.
    pub fn distance_m(&self, c: Cell) -> f64 {
        if c.x < 0 || c.y < 0 || c.x as u32 >= self.width {
            return f64::INFINITY;
        }
        let i = c.y as usize * self.width as usize + c.x as usize;
        self.distance_cells
            .get(i)
            .map_or(f64::INFINITY, |d| d * f64::from(self.cell_m))
    }

    /// Whether `c` can be reached from the source.
    pub fn reachable(&self, c: Cell) -> bool {
        self.distance_m(c).is_finite()
    }
}

/// Geodesic fields of one grid by source cell, each computed once (several navigators
/// planning on the same house start from the same places: goal starts, carriers' approach
/// cells). Keeps at most `capacity` fields, the first ones asked for; shared between threads.
#[derive(Debug)]
pub struct FieldCache<'g> {
    grid: &'g OccupancyGrid,
    fields: Mutex<HashMap<Cell, Arc<GeodesicField>>>,
    capacity: usize,
}

impl<'g> FieldCache<'g> {
    /// An empty cache of `grid`'s fields.
    pub fn new(grid: &'g OccupancyGrid, capacity: usize) -> Self {
        Self {
            grid,
            fields: Mutex::new(HashMap::new()),
            capacity,
        }
    }

    /// Whether this caches the fields of `grid` (the same grid, not an equal one).
    pub fn is_for(&self, grid: &OccupancyGrid) -> bool {
        std::ptr::eq(self.grid, grid)
    }

    /// The field of `grid` from `source`: from the cache when it caches `grid`'s fields,
    /// else computed (and not kept).
    pub fn field_on(&self, grid: &OccupancyGrid, source: Cell) -> Arc<GeodesicField> {
        if self.is_for(grid) {
            self.field(source)
        } else {
            Arc::new(GeodesicField::new(grid, source))
        }
    }

    /// The field from `source`, computed now or earlier.
    pub fn field(&self, source: Cell) -> Arc<GeodesicField> {
        let lock = || self.fields.lock().unwrap_or_else(PoisonError::into_inner);
        if let Some(f) = lock().get(&source) {
            return Arc::clone(f);
        }
        // Computed outside the lock: another thread may compute the same field meanwhile.
        let field = Arc::new(GeodesicField::new(self.grid, source));
        let mut fields = lock();
        if fields.len() < self.capacity {
            fields.entry(source).or_insert_with(|| Arc::clone(&field));
        }
        field
    }

    /// Fields held.
    pub fn len(&self) -> usize {
        self.fields
            .lock()
            .unwrap_or_else(PoisonError::into_inner)
            .len()
    }

    /// Whether it holds no field.
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }
}

impl OccupancyGrid {
    fn idx_unchecked(&self, c: Cell) -> usize {
        c.y as usize * self.width as usize + c.x as usize
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::grid::CellState;
    use proptest::prelude::*;

    fn arb_grid() -> impl Strategy<Value = OccupancyGrid> {
        (4u32..24, 4u32..24, prop::collection::vec(0u8..10, 24 * 24)).prop_map(|(w, h, noise)| {
            let mut g = OccupancyGrid::new(Vec2::ZERO, 0.05, w, h, CellState::Free);
            for (i, n) in noise.iter().enumerate().take(g.len()) {
                if *n < 3 {
                    let c = g.cell_of_index(i);
                    g.set(c, CellState::Occupied);
                }
            }
            g
        })
    }

    proptest! {
        #[test]
        fn astar_length_equals_geodesic_field(g in arb_grid(), a in 0usize..576, b in 0usize..576) {
            let (s, t) = (g.cell_of_index(a % g.len()), g.cell_of_index(b % g.len()));
            let field = GeodesicField::new(&g, s);
            match astar(&g, s, t) {
                Some(path) => {
                    prop_assert!((path.length_m - field.distance_m(t)).abs() < 1e-9,
                        "A* {} vs field {}", path.length_m, field.distance_m(t));
                    // The path is made of legal moves between free cells, and its length is
                    // the sum of its steps.
                    let mut len = 0.0;
                    for w in path.cells.windows(2) {
                        prop_assert!(g.is_free(w[0]) && g.is_free(w[1]));
                        let step = neighbours(&g, w[0]).find(|(n, _)| *n == w[1]);
                        prop_assert!(step.is_some(), "illegal move {:?} -> {:?}", w[0], w[1]);
                        len += step.map_or(0.0, |s| s.1);
                    }
                    prop_assert!((len * 0.05 - path.length_m).abs() < 1e-6);
                    prop_assert_eq!(path.cells.first(), Some(&s));
                    prop_assert_eq!(path.cells.last(), Some(&t));
                }
                None => prop_assert!(!field.reachable(t)),
            }
        }
    }

    #[test]
    fn goes_around_a_wall() {
        let mut g = OccupancyGrid::new(Vec2::ZERO, 0.1, 10, 10, CellState::Free);
        for y in 0..9 {
            g.set(Cell::new(5, y), CellState::Occupied);
        }
        let p = astar(&g, Cell::new(0, 0), Cell::new(9, 0)).expect("path");
        assert!(p.cells.iter().all(|c| c.x != 5 || c.y == 9));
        // Up to row 9 and back down: 22.9 cells, against 9 in a straight line.
        assert!((p.length_m - 2.29).abs() < 0.01, "{}", p.length_m);
        g.set(Cell::new(5, 9), CellState::Occupied);
        assert!(astar(&g, Cell::new(0, 0), Cell::new(9, 0)).is_none());
        assert!(!GeodesicField::new(&g, Cell::new(0, 0)).reachable(Cell::new(9, 0)));
    }

    #[test]
    fn a_field_cache_gives_the_fields_it_would_compute_and_keeps_up_to_its_capacity() {
        let mut g = OccupancyGrid::new(Vec2::ZERO, 0.1, 10, 10, CellState::Free);
        for y in 0..9 {
            g.set(Cell::new(5, y), CellState::Occupied);
        }
        let other = g.clone();
        let cache = FieldCache::new(&g, 2);
        assert!(cache.is_for(&g) && !cache.is_for(&other));
        let sources = [
            Cell::new(0, 0),
            Cell::new(9, 9),
            Cell::new(0, 0),
            Cell::new(3, 7),
        ];
        for s in sources {
            let f = cache.field(s);
            let fresh = GeodesicField::new(&g, s);
            assert_eq!(f.distance_cells, fresh.distance_cells);
            assert_eq!(f.source(), s);
        }
        assert_eq!(
            cache.len(),
            2,
            "the third distinct source is computed, not kept"
        );
        assert!(Arc::ptr_eq(
            &cache.field(Cell::new(0, 0)),
            &cache.field(Cell::new(0, 0))
        ));
        // Another grid's field is computed on that grid, and not kept.
        let mut open = other.clone();
        open.set(Cell::new(5, 0), CellState::Free);
        let f = cache.field_on(&open, Cell::new(0, 0));
        let fresh = GeodesicField::new(&open, Cell::new(0, 0));
        assert_eq!(f.distance_cells, fresh.distance_cells);
        assert_eq!(cache.len(), 2);
    }
}
