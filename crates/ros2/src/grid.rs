//! A `nav_msgs/OccupancyGrid` (what `map_server` or SLAM publishes on `/map`) as the
//! navigator's planning grid ([`PlanningGrid`]): resampled to `grid.cell_m` in the world
//! frame, a cell occupied when any map cell under it is at least `ros.occupied_threshold`,
//! unknown when all are unknown, then inflated by the robot's radius. Pure.

use glam::{DQuat, DVec3, Vec2};
use oon_geom::grid::CellState;
use oon_geom::{Cell, OccupancyGrid};

use crate::msgs;

/// Why a map cannot be planned on.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum GridError {
    /// The message is not a grid.
    #[error("occupancy grid {field}: {reason}")]
    Invalid {
        /// The message field.
        field: &'static str,
        /// What is wrong.
        reason: String,
    },
}

/// Makes planning grids of occupancy-grid messages.
#[derive(Debug, Clone, Copy)]
pub struct PlanningGrid {
    cell_m: f32,
    radius_m: f32,
    occupied_threshold: i8,
}

impl PlanningGrid {
    /// Cells of `cell_m`, inflated by `radius_m`; a map value of `occupied_threshold` or more
    /// is an obstacle.
    pub fn new(cell_m: f32, radius_m: f32, occupied_threshold: i8) -> Self {
        Self {
            cell_m,
            radius_m,
            occupied_threshold,
        }
    }

    /// The planning grid of `map` (already in the world frame: its header's frame is the
    /// world's).
    pub fn resample(&self, map: &msgs::OccupancyGrid) -> Result<OccupancyGrid, GridError> {
        let info = &map.info;
        let bad = |field, reason: String| GridError::Invalid { field, reason };
        if !(info.resolution.is_finite() && info.resolution > 0.0) {
            return Err(bad(
                "info.resolution",
                format!("{} is not a cell size", info.resolution),
            ));
        }
        let n = info.width as usize * info.height as usize;
        if info.width == 0 || info.height == 0 || map.data.len() != n {
            return Err(bad(
                "data",
                format!(
                    "{} values for {} × {} cells",
                    map.data.len(),
                    info.width,
                    info.height
                ),
            ));
        }
        let o = info.origin;
        let q = DQuat::from_xyzw(
            o.orientation.x,
            o.orientation.y,
            o.orientation.z,
            o.orientation.w,
        );
        if !(q.is_finite() && q.length() > 0.5) {
            return Err(bad(
                "info.origin.orientation",
                format!("{:?} is not a rotation", o.orientation),
            ));
        }
        let world_from_map = |q: DQuat, p: DVec3| q.normalize() * p;
        let origin = DVec3::new(o.position.x, o.position.y, o.position.z);
        let res = f64::from(info.resolution);
        let (w, h) = (f64::from(info.width), f64::from(info.height));
        // The map's corners in the world, for the extent of the resampled grid.
        let corners = [(0.0, 0.0), (w, 0.0), (0.0, h), (w, h)]
            .map(|(x, y)| origin + world_from_map(q, DVec3::new(x * res, y * res, 0.0)));
        let lo = corners
            .iter()
            .fold(DVec3::splat(f64::INFINITY), |a, c| a.min(*c));
        let hi = corners
            .iter()
            .fold(DVec3::splat(f64::NEG_INFINITY), |a, c| a.max(*c));
        let mut grid = OccupancyGrid::covering(
            Vec2::new(lo.x as f32, lo.y as f32),
            Vec2::new(hi.x as f32, hi.y as f32),
            0.0,
            self.cell_m,
            CellState::Unknown,
        );
        let map_from_world = q.normalize().inverse();
        // Sample each planning cell at a few points (a finer map is read at every one of its
        // cells under the planning cell).
        let sub = ((f64::from(self.cell_m) / res).ceil() as usize).clamp(1, 8);
        for y in 0..grid.height as i32 {
            for x in 0..grid.width as i32 {
                let c = Cell::new(x, y);
                let corner = grid.origin_in_world + Vec2::new(x as f32, y as f32) * self.cell_m;
                let (mut any, mut occupied, mut free) = (false, false, false);
                for sy in 0..sub {
                    for sx in 0..sub {
                        let p = corner
                            + Vec2::new(
                                (sx as f32 + 0.5) / sub as f32,
                                (sy as f32 + 0.5) / sub as f32,
                            ) * self.cell_m;
                        let in_map = map_from_world
                            * (DVec3::new(f64::from(p.x), f64::from(p.y), origin.z) - origin);
                        let (i, j) = ((in_map.x / res).floor(), (in_map.y / res).floor());
                        if i < 0.0 || j < 0.0 || i >= w || j >= h {
                            continue;
                        }
                        let v = map.data[j as usize * info.width as usize + i as usize] as i8;
                        any = true;
                        if v >= self.occupied_threshold {
                            occupied = true;
                        } else if v >= 0 {
                            free = true;
                        }
                    }
                }
                let state = if occupied {
                    CellState::Occupied
                } else if free {
                    CellState::Free
                } else {
                    CellState::Unknown
                };
                if any {
                    grid.set(c, state);
                }
            }
        }
        Ok(grid.inflate(self.radius_m))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn map(
        width: u32,
        height: u32,
        res: f32,
        origin: (f64, f64, f64),
        data: Vec<i8>,
    ) -> msgs::OccupancyGrid {
        msgs::OccupancyGrid {
            header: msgs::Header::default(),
            info: msgs::MapMetaData {
                map_load_time: msgs::Time::default(),
                resolution: res,
                width,
                height,
                origin: msgs::Pose {
                    position: msgs::Vector3 {
                        x: origin.0,
                        y: origin.1,
                        z: 0.0,
                    },
                    orientation: msgs::Quaternion::from_yaw(origin.2),
                },
            },
            data: data.into_iter().map(|v| v as u8).collect(),
        }
    }

    #[test]
    fn free_walls_and_unknown_cells_land_where_the_map_puts_them() {
        // 40 × 20 cells of 5 cm from (−1, 2): a wall at column 30, unknown rows 15–19.
        let (w, h) = (40u32, 20u32);
        let data: Vec<i8> = (0..w * h)
            .map(|k| {
                let (i, j) = (k % w, k / w);
                if j >= 15 {
                    -1
                } else if i == 30 {
                    100
                } else {
                    0
                }
            })
            .collect();
        let g = PlanningGrid::new(0.05, 0.0, 65)
            .resample(&map(w, h, 0.05, (-1.0, 2.0, 0.0), data))
            .expect("a grid");
        assert_eq!((g.width, g.height), (40, 20));
        assert!((g.origin_in_world - Vec2::new(-1.0, 2.0)).length() < 1e-6);
        let at = |x: f32, y: f32| g.get(g.cell_at(Vec2::new(x, y)).expect("inside"));
        assert_eq!(at(-0.9, 2.1), CellState::Free);
        assert_eq!(at(-1.0 + 30.5 * 0.05, 2.1), CellState::Occupied);
        assert_eq!(at(-0.9, 2.0 + 17.5 * 0.05), CellState::Unknown);
        // Inflated by 10 cm: two cells either side of the wall.
        let fat = PlanningGrid::new(0.05, 0.1, 65)
            .resample(&map(
                w,
                h,
                0.05,
                (-1.0, 2.0, 0.0),
                (0..w * h)
                    .map(|k| if k % w == 30 { 100 } else { 0 })
                    .collect(),
            ))
            .expect("a grid");
        assert_eq!(fat.count(CellState::Occupied), 5 * 20);
    }

    #[test]
    fn a_turned_coarser_map_is_resampled_into_the_world() {
        // One 1 m cell, turned a quarter: it covers x ∈ [−1, 0], y ∈ [0, 1].
        let g = PlanningGrid::new(0.25, 0.0, 65)
            .resample(&map(
                1,
                1,
                1.0,
                (0.0, 0.0, std::f64::consts::FRAC_PI_2),
                vec![100],
            ))
            .expect("a grid");
        assert!(
            (g.origin_in_world - Vec2::new(-1.0, 0.0)).length() < 1e-5,
            "{:?}",
            g.origin_in_world
        );
        assert_eq!((g.width, g.height), (4, 4));
        assert_eq!(g.count(CellState::Occupied), 16);
    }

    #[test]
    fn a_grid_that_is_not_one_is_refused_by_field() {
        let p = PlanningGrid::new(0.05, 0.1, 65);
        let e = p
            .resample(&map(4, 4, 0.05, (0.0, 0.0, 0.0), vec![0; 15]))
            .expect_err("short");
        assert!(e.to_string().contains("data: 15 values for 4 × 4"), "{e}");
        let e = p
            .resample(&map(4, 4, 0.0, (0.0, 0.0, 0.0), vec![0; 16]))
            .expect_err("no size");
        assert!(e.to_string().contains("info.resolution"), "{e}");
    }
}
