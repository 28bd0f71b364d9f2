//! The navigable grid of a scene: where a round robot can be, and how far apart places are.

use std::sync::Arc;

use glam::Vec2;
use oon_geom::grid::CellState;
use oon_geom::plan::{FieldCache, GeodesicField, GridPath, astar};
use oon_geom::{Cell, Obb, OccupancyGrid};

use crate::Scene;

/// Objects whose bottom is below this height stand on the floor and block the robot, metres.
const STANDING_MAX_BOTTOM_M: f32 = 0.3;

/// A scene's navigable area: cells the robot's centre may occupy, on a regular grid.
#[derive(Debug, Clone)]
pub struct NavGrid {
    /// Obstacles (walls, furniture, everything outside the rooms), before inflation.
    pub obstacles: OccupancyGrid,
    /// Free cells are where the robot's centre may be: obstacles inflated by its radius.
    pub grid: OccupancyGrid,
}

impl NavGrid {
    /// The grid of `scene` at `cell_m`, for a robot of radius `radius_m`. Walls are 2 cells
    /// thick with their door holes open; furniture standing on the floor blocks its
    /// footprint; carried objects do not block.
    pub fn from_scene(scene: &Scene, cell_m: f32, radius_m: f32) -> Self {
        let (lo, hi) = scene.floor_bounds().unwrap_or((Vec2::ZERO, Vec2::ONE));
        let mut g = OccupancyGrid::covering(lo, hi, 4.0 * cell_m, cell_m, CellState::Occupied);
        for r in &scene.rooms {
            g.mark_polygon(&r.floor_polygon, CellState::Free);
        }
        for w in &scene.walls {
            let len = w.start.distance(w.end);
            if len <= 0.0 {
                continue;
            }
            let dir = (w.end - w.start) / len;
            let holes: Vec<(f32, f32)> = scene
                .doors
                .iter()
                .filter(|d| {
                    let on = |p: Vec2| (p - w.start).perp_dot(dir).abs() < 0.02;
                    on(d.start) && on(d.end)
                })
                .map(|d| {
                    let a = (d.start - w.start).dot(dir);
                    let b = (d.end - w.start).dot(dir);
                    (a.min(b), a.max(b))
                })
                .collect();
            // The wall's solid stretches: [0, len] minus the holes, each clipped to the wall.
            let mut holes: Vec<(f32, f32)> = holes
                .into_iter()
                .map(|(a, b)| (a.clamp(0.0, len), b.clamp(0.0, len)))
                .filter(|(a, b)| b > a)
                .collect();
            holes.sort_by(|a, b| a.0.total_cmp(&b.0));
            let mut t = 0.0;
            for (a, b) in holes.into_iter().chain(std::iter::once((len, len))) {
                if a > t {
                    g.mark_segment(
                        w.start + dir * t,
                        w.start + dir * a,
                        0.6 * cell_m,
                        CellState::Occupied,
                    );
                }
                t = t.max(b);
            }
        }
        let floor = 0.0;
        for o in scene.objects.iter().filter(|o| o.parent.is_none()) {
            let (bottom, _) = o.bbox.z_interval();
            if bottom - floor < STANDING_MAX_BOTTOM_M {
                mark_box(&mut g, &o.bbox);
            }
        }
        let grid = g.inflate(radius_m);
        Self { obstacles: g, grid }
    }

    /// The free cell nearest to a world point, within `max_m`.
    pub fn nearest_free(&self, point_in_world: Vec2, max_m: f32) -> Option<Cell> {
        let g = &self.grid;
        let reach = (max_m / g.cell_m).ceil() as i32;
        let c = world_cell(g, point_in_world);
        let mut best: Option<(f32, Cell)> = None;
        for dy in -reach..=reach {
            for dx in -reach..=reach {
                let n = Cell::new(c.x + dx, c.y + dy);
                if !g.is_free(n) {
                    continue;
                }
                let d = g.cell_center(n).distance(point_in_world);
                if d <= max_m && best.is_none_or(|b| d < b.0) {
                    best = Some((d, n));
                }
            }
        }
        best.map(|b| b.1)
    }

    /// The free cell paths and fields start from for a world point: the nearest within
    /// 0.5 m.
    fn snap(&self, point_in_world: Vec2) -> Option<Cell> {
        self.nearest_free(point_in_world, 0.5)
    }

    /// Geodesic distances from the free cell nearest to a point (within 0.5 m).
    pub fn field_from(&self, point_in_world: Vec2) -> Option<GeodesicField> {
        Some(GeodesicField::new(&self.grid, self.snap(point_in_world)?))
    }

    /// [`Self::field_from`], taken from `fields` when it caches this grid's fields.
    pub fn cached_field_from(
        &self,
        point_in_world: Vec2,
        fields: &FieldCache<'_>,
    ) -> Option<Arc<GeodesicField>> {
        Some(fields.field_on(&self.grid, self.snap(point_in_world)?))
    }

    /// The shortest path between the free cells nearest to two points.
    pub fn path(&self, from_in_world: Vec2, to_in_world: Vec2) -> Option<GridPath> {
        astar(
            &self.grid,
            self.snap(from_in_world)?,
            self.snap(to_in_world)?,
        )
    }

    /// Where the robot "reaches" an object: of the free cells within `success_radius_m` of
    /// the object's footprint, the one nearest by the geodesic field (`None` if none is
    /// reachable).
    pub fn reach_cell(
        &self,
        target: &Obb,
        success_radius_m: f32,
        field: &GeodesicField,
    ) -> Option<Cell> {
        let g = &self.grid;
        let b = target.aabb();
        let lo = b.min.truncate() - Vec2::splat(success_radius_m);
        let hi = b.max.truncate() + Vec2::splat(success_radius_m);
        let (c0, c1) = (world_cell(g, lo), world_cell(g, hi));
        let fp = target.footprint();
        let mut best: Option<(f64, Cell)> = None;
        for y in c0.y..=c1.y {
            for x in c0.x..=c1.x {
                let c = Cell::new(x, y);
                if !g.is_free(c) {
                    continue;
                }
                let p = g.cell_center(c);
                if distance_to_polygon(&fp, p) > success_radius_m {
                    continue;
                }
                let d = field.distance_m(c);
                if d.is_finite() && best.is_none_or(|bb| d < bb.0) {
                    best = Some((d, c));
                }
            }
        }
        best.map(|b| b.1)
    }

    /// The x–y distance from a point to an object's footprint (0 inside): what "within the
    /// success radius of the object" measures.
    pub fn footprint_distance(target: &Obb, point_in_world: Vec2) -> f32 {
        distance_to_polygon(&target.footprint(), point_in_world)
    }
}

fn world_cell(g: &OccupancyGrid, p: Vec2) -> Cell {
    let l = ((p - g.origin_in_world) / g.cell_m).floor();
    Cell::new(l.x as i32, l.y as i32)
}

/// Marks a box's footprint, thin ones included (their outline too).
fn mark_box(g: &mut OccupancyGrid, b: &Obb) {
    let fp = b.footprint();
    g.mark_polygon(&fp, CellState::Occupied);
    for i in 0..fp.len() {
        g.mark_segment(
            fp[i],
            fp[(i + 1) % fp.len()],
            0.5 * g.cell_m,
            CellState::Occupied,
        );
    }
}

/// Distance from a point to a convex polygon (0 inside).
fn distance_to_polygon(poly: &[Vec2], p: Vec2) -> f32 {
    if oon_geom::polygon::contains(poly, p) {
        return 0.0;
    }
    (0..poly.len())
        .map(|i| {
            let (a, b) = (poly[i], poly[(i + 1) % poly.len()]);
            let ab = b - a;
            let t = if ab.length_squared() > 0.0 {
                ((p - a).dot(ab) / ab.length_squared()).clamp(0.0, 1.0)
            } else {
                0.0
            };
            p.distance(a + ab * t)
        })
        .fold(f32::INFINITY, f32::min)
}
