//! Path lengths for the policy from a real planner: a geodesic distance field over the
//! navigable occupancy grid, from where the robot stands, to the nearest free cell within
//! `reach_m` of each object's footprint (where the robot can see and "reach" it).
//!
//! One field per decision point (tens of milliseconds on a house-sized 5 cm grid; the
//! decision itself is microseconds, see `cargo bench -p oon-nav`).

use std::sync::Arc;

use glam::Vec2;
use oon_crsg::Crsg;
use oon_geom::plan::{FieldCache, GeodesicField, astar};
use oon_geom::{Cell, OccupancyGrid, polygon};

use crate::policy::PathLengths;

/// Geodesic path lengths from one point to the graph's objects.
pub struct GridPlanner<'a> {
    grid: &'a OccupancyGrid,
    graph: &'a Crsg,
    reach_m: f32,
    from: Cell,
    field: Arc<GeodesicField>,
}

impl<'a> GridPlanner<'a> {
    /// Distances from `from_in_world` over the free cells of `grid` (already inflated by the
    /// robot's radius) to the objects of `graph`; `None` when `from_in_world` is not on a free
    /// cell.
    pub fn new(
        grid: &'a OccupancyGrid,
        graph: &'a Crsg,
        from_in_world: Vec2,
        reach_m: f32,
    ) -> Option<Self> {
        Self::with_fields(grid, graph, from_in_world, reach_m, None)
    }

    /// [`Self::new`], taking the field from `fields` when it caches `grid`'s.
    pub fn with_fields(
        grid: &'a OccupancyGrid,
        graph: &'a Crsg,
        from_in_world: Vec2,
        reach_m: f32,
        fields: Option<&FieldCache<'_>>,
    ) -> Option<Self> {
        let from = grid.cell_at(from_in_world).filter(|c| grid.is_free(*c))?;
        let field = match fields {
            Some(f) => f.field_on(grid, from),
            None => Arc::new(GeodesicField::new(grid, from)),
        };
        Some(Self {
            grid,
            graph,
            reach_m,
            from,
            field,
        })
    }

    /// The reachable free cell within `reach_m` of `object`'s footprint that is nearest
    /// along the grid, with its distance in metres. Cells in the object's room come first:
    /// a cell behind the wall of the next room is near, but sees nothing of the object; a
    /// cell elsewhere is taken only when the room has none (or the graph has no rooms).
    pub fn approach(&self, object: u32) -> Option<(Cell, f32)> {
        self.approach_by(object, |_, d| d)
    }

    /// The reachable free cell within `reach_m` of `object`'s footprint nearest to
    /// `point_in_world` (ties: nearer along the grid), with its distance along the grid in
    /// metres; cells in the object's room first, as in [`Self::approach`]. To look at one
    /// side of a big carrier.
    pub fn approach_toward(&self, object: u32, point_in_world: Vec2) -> Option<(Cell, f32)> {
        let g = self.grid;
        // Centimetres to the point first, then the path length (under a kilometre).
        self.approach_by(object, |c, d| {
            (f64::from(g.cell_center(c).distance(point_in_world)) * 100.0).round() * 1e5 + d
        })
    }

    /// The reachable approach cell of `object` ([`Self::approach`]) nearest along the grid
    /// among those within `reach_m` of `point_in_world` too (of the object's centre: its box
    /// may be bigger than the object), else the approach cell; with its distance in metres.
    pub fn approach_near(&self, object: u32, point_in_world: Vec2) -> Option<(Cell, f32)> {
        let g = self.grid;
        let reach = self.reach_m;
        self.approach_by(object, |c, d| {
            let far = g.cell_center(c).distance(point_in_world) > reach;
            if far { d + 1e6 } else { d }
        })
    }

    /// The planned path to [`Self::approach_near`]'s cell, world x–y points.
    pub fn path_near(&self, object: u32, point_in_world: Vec2) -> Option<Vec<Vec2>> {
        self.path_to_cell(self.approach_near(object, point_in_world)?.0)
    }

    /// The planned path to the approach cell toward `point_in_world`
    /// ([`Self::approach_toward`]), world x–y points.
    pub fn path_toward(&self, object: u32, point_in_world: Vec2) -> Option<Vec<Vec2>> {
        self.path_to_cell(self.approach_toward(object, point_in_world)?.0)
    }

    /// The reachable approach cell of `object` of least `key(cell, distance along the grid)`.
    fn approach_by(&self, object: u32, key: impl Fn(Cell, f64) -> f64) -> Option<(Cell, f32)> {
        let o = self.graph.object(object)?;
        let room = o
            .room
            .and_then(|r| self.graph.room(r))
            .map(|r| r.polygon_in_world.as_slice())
            .filter(|p| p.len() >= 3);
        let g = self.grid;
        let z = o.bbox.center.z;
        // (in the object's room, elsewhere), as (cell, key, distance)
        let mut best: [Option<(Cell, f64, f64)>; 2] = [None, None];
        for (c, d) in self.reachable_cells_around(o, self.reach_m) {
            let k = key(c, d);
            // A cell in the room wins over any elsewhere: once one is found, only a lower key
            // can change the answer.
            if best[0].is_some_and(|b| b.1 <= k) {
                continue;
            }
            let at = g.cell_center(c);
            if o.bbox.distance_to_point(at.extend(z)) > self.reach_m {
                continue;
            }
            let slot = usize::from(!room.is_none_or(|p| polygon::contains(p, at)));
            if best[slot].is_none_or(|b| k < b.1) {
                best[slot] = Some((c, k, d));
            }
        }
        best[0].or(best[1]).map(|(c, _, d)| (c, d as f32))
    }

    /// The cells within `margin_m` of `o`'s box in x–y (row by row) that the robot can
    /// reach, with their distance along the grid.
    fn reachable_cells_around(
        &self,
        o: &oon_crsg::ObjectNode,
        margin_m: f32,
    ) -> impl Iterator<Item = (Cell, f64)> + '_ {
        let b = o.bbox.aabb();
        let g = self.grid;
        let lo = g
            .cell_at(b.min.truncate() - Vec2::splat(margin_m))
            .unwrap_or(Cell::new(0, 0));
        let hi = g
            .cell_at(b.max.truncate() + Vec2::splat(margin_m))
            .unwrap_or(Cell::new(g.width as i32 - 1, g.height as i32 - 1));
        (lo.y.max(0)..=hi.y.min(g.height as i32 - 1))
            .flat_map(move |y| {
                (lo.x.max(0)..=hi.x.min(g.width as i32 - 1)).map(move |x| Cell::new(x, y))
            })
            .filter_map(|c| {
                let d = self.field.distance_m(c);
                d.is_finite().then_some((c, d))
            })
    }

    /// The planned path to the reachable cell nearest to `object`'s box within `within_m`
    /// of it (ties to the shorter way), for the final approach to an object no cell within
    /// reach of stands by (in the middle of a bed): as close as the robot can get.
    pub fn path_closest(&self, object: u32, within_m: f32) -> Option<Vec<Vec2>> {
        let o = self.graph.object(object)?;
        let z = o.bbox.center.z;
        let mut best: Option<(Cell, f32, f64)> = None;
        for (c, d) in self.reachable_cells_around(o, within_m) {
            let gap = o.bbox.distance_to_point(self.grid.cell_center(c).extend(z));
            if gap <= within_m && best.is_none_or(|(_, bg, bd)| (gap, d) < (bg, bd)) {
                best = Some((c, gap, d));
            }
        }
        self.path_to_cell(best?.0)
    }

    /// The planned path to `object`'s approach cell, world x–y points.
    pub fn path_to(&self, object: u32) -> Option<Vec<Vec2>> {
        self.path_to_cell(self.approach(object)?.0)
    }

    /// The planned path from the planner's origin to `goal`, world x–y points.
    fn path_to_cell(&self, goal: Cell) -> Option<Vec<Vec2>> {
        astar(self.grid, self.from, goal).map(|p| p.points_in_world(self.grid))
    }
}

impl PathLengths for GridPlanner<'_> {
    /// From the planner's own origin; another `from` gets `None` (build a new planner).
    fn path_length_m(&self, from: Vec2, object: u32) -> Option<f32> {
        if self.grid.cell_at(from) != Some(self.from) {
            return None;
        }
        self.approach(object).map(|(_, d)| d)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use oon_crsg::ObjectNode;
    use oon_geom::grid::CellState;

    fn node(id: u32, x: f32, y: f32) -> ObjectNode {
        crate::test_nodes::node(
            id,
            glam::Vec3::new(x, y, 0.4),
            glam::Vec3::new(0.4, 0.4, 0.8),
            Vec::new(),
            None,
        )
    }

    /// 10 m × 6 m at 5 cm; a wall at x = 5 with a door at y 0.5–1.5.
    fn walled_grid() -> OccupancyGrid {
        let mut g = OccupancyGrid::new(Vec2::ZERO, 0.05, 200, 120, CellState::Free);
        g.mark_segment(
            Vec2::new(5.0, 1.5),
            Vec2::new(5.0, 6.0),
            0.05,
            CellState::Occupied,
        );
        g
    }

    #[test]
    fn lengths_follow_the_grid_around_walls_and_boxed_in_objects_are_unreachable() {
        let mut g = walled_grid();
        // A closet around (8.75, 4.75), its walls more than the reach from the object.
        for (a, b) in [
            ((7.5, 3.5), (10.0, 3.5)),
            ((10.0, 3.5), (10.0, 6.0)),
            ((10.0, 6.0), (7.5, 6.0)),
            ((7.5, 6.0), (7.5, 3.5)),
        ] {
            g.mark_segment(
                Vec2::new(a.0, a.1),
                Vec2::new(b.0, b.1),
                0.05,
                CellState::Occupied,
            );
        }
        let mut graph = Crsg::new("test");
        graph.objects = vec![node(1, 3.0, 5.0), node(2, 6.5, 5.0), node(3, 8.75, 4.75)];
        let from = Vec2::new(3.0, 3.0);
        let p = GridPlanner::new(&g, &graph, from, 1.0).expect("free start");
        let near = p.path_length_m(from, 1).expect("reachable");
        assert!(
            (near - 0.8).abs() < 0.1,
            "2 m less the box half-size and the reach: {near}"
        );
        let far = p.path_length_m(from, 2).expect("through the door");
        assert!(
            far > 5.0,
            "around the wall, not the 3.3 m straight line to the approach: {far}"
        );
        assert_eq!(p.path_length_m(from, 3), None, "boxed in");
        assert_eq!(
            p.path_length_m(Vec2::new(1.0, 1.0), 1),
            None,
            "another origin"
        );
        let path = p.path_to(2).expect("a path");
        assert!(
            path.iter().any(|q| (q.x - 5.0).abs() < 0.1 && q.y < 1.6),
            "through the door"
        );
        assert!(
            GridPlanner::new(&g, &graph, Vec2::new(5.0, 3.0), 1.0).is_none(),
            "in the wall"
        );
    }

    #[test]
    fn an_object_no_cell_is_within_reach_of_is_approached_as_close_as_can_be() {
        // The object stands 1.2 m inside an occupied block (a bed's middle): no free cell is
        // within the 0.8 m reach, the nearest free one is 1.2 m from it.
        let mut g = OccupancyGrid::new(Vec2::ZERO, 0.05, 200, 120, CellState::Free);
        for y in 0..120 {
            for x in 120..200 {
                g.set(oon_geom::grid::Cell::new(x, y), CellState::Occupied);
            }
        }
        let mut graph = Crsg::new("test");
        graph.objects = vec![node(1, 7.4, 3.0)];
        let p = GridPlanner::new(&g, &graph, Vec2::new(1.0, 3.0), 0.8).expect("free start");
        assert_eq!(p.path_to(1), None);
        let end = *p
            .path_closest(1, 2.0)
            .expect("a path")
            .last()
            .expect("a point");
        assert!(
            (end.x - 5.975).abs() < 0.06 && (end.y - 3.0).abs() < 0.06,
            "{end}"
        );
        assert_eq!(p.path_closest(1, 1.0), None, "nothing within 1 m");
    }

    #[test]
    fn an_approach_can_lean_toward_a_point_or_stay_near_it() {
        let g = OccupancyGrid::new(Vec2::ZERO, 0.05, 200, 120, CellState::Free);
        let mut graph = Crsg::new("test");
        // A 3 m long box along x at (5, 3) (perception's box of a small thing at its east end).
        graph.objects = vec![crate::test_nodes::node(
            1,
            glam::Vec3::new(5.0, 3.0, 0.4),
            glam::Vec3::new(3.0, 0.4, 0.8),
            Vec::new(),
            None,
        )];
        let from = Vec2::new(2.0, 3.0);
        let p = GridPlanner::new(&g, &graph, from, 0.8).expect("free start");
        let cell = |c: Option<(Cell, f32)>| g.cell_center(c.expect("reachable").0);
        // Nearest along the grid: the west end.
        assert!(cell(p.approach(1)).x < 3.5);
        // Toward the east end, and within reach of it.
        let east = Vec2::new(6.4, 3.0);
        assert!(cell(p.approach_toward(1, east)).distance(east) < 0.3);
        let near = cell(p.approach_near(1, east));
        assert!(near.distance(east) <= 0.8, "{near}");
        // Near a point no approach cell is within reach of: the plain approach.
        assert_eq!(p.approach_near(1, Vec2::new(5.0, 9.0)), p.approach(1));
    }

    #[test]
    fn the_approach_is_in_the_objects_room_not_behind_its_wall() {
        // Rooms A (x < 5) and B (x > 5), a wall at x = 5 with a door at y 0.5–1.5; an object
        // against the wall in A, at (4.7, 5). From B the nearest cell within reach is just
        // behind the wall; the approach goes through the door to A's side.
        let g = walled_grid();
        let mut graph = Crsg::new("test");
        let mut o = node(1, 4.7, 5.0);
        o.room = Some(0);
        graph.objects = vec![o];
        let square = |x0: f32, x1: f32| {
            vec![
                Vec2::new(x0, 0.0),
                Vec2::new(x1, 0.0),
                Vec2::new(x1, 6.0),
                Vec2::new(x0, 6.0),
            ]
        };
        graph.rooms = vec![
            oon_crsg::RoomNode {
                id: 0,
                room_type: "A".into(),
                polygon_in_world: square(0.0, 5.0),
                area_m2: 30.0,
            },
            oon_crsg::RoomNode {
                id: 1,
                room_type: "B".into(),
                polygon_in_world: square(5.0, 10.0),
                area_m2: 30.0,
            },
        ];
        let from = Vec2::new(7.0, 5.0);
        let p = GridPlanner::new(&g, &graph, from, 1.0).expect("free start");
        let (cell, d) = p.approach(1).expect("reachable");
        assert!(g.cell_center(cell).x < 5.0, "on A's side: {cell:?}");
        assert!(d > 6.0, "through the door: {d}");
        // Without rooms, the nearest cell is behind the wall.
        graph.rooms.clear();
        let p = GridPlanner::new(&g, &graph, from, 1.0).expect("free start");
        let (cell, _) = p.approach(1).expect("reachable");
        assert!(g.cell_center(cell).x > 5.0, "{cell:?}");
    }
}
