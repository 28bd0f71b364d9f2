//! The shape of a piece of furniture, as far as carrying and seeing things goes.
//!
//! A scene object is one box, but an open shelf, a sofa or a sink is not solid: things stand
//! on its shelves, its seat, in its basin, and a camera sees them there. Each furniture type
//! has a [`Form`]; from it come the surfaces things can be put on ([`surfaces`], used by the
//! house generator and by moving objects) and the boxes the camera renders ([`parts`]).
//! Everything here assumes upright furniture (turned about z only), as scenes have it.
//!
//! | form | types | surfaces | rendered as |
//! |---|---|---|---|
//! | shelving | `ShelvingUnit`, `Shelf`, `TVStand` | top, and shelves every ~0.35 m | posts, shelf boards, top |
//! | seat | `Bed`, `Sofa`, `ArmChair`, `Chair` | the seat (half the height), clear of any backrest | solid to the seat, a backrest on the side nearest a wall |
//! | basin | `Sink`, `GarbageCan`, `Bathtub` | the basin floor (half the height; a sink's at most 0.2 m below its rim), inside its sides | solid to the basin floor, four thin sides |
//! | solid | everything else (tables, a fridge, a dresser) | top | its box: what is inside is hidden |
//!
//! The levels of things already carried inside the box (imported ProcTHOR houses put them on
//! real shelves and mattresses) become boards or seats too, so what a house file says is
//! carried is where the camera sees it.

use glam::{Vec2, Vec3};
use oon_geom::Obb;

use crate::{SceneObject, Wall};

/// How a piece of furniture carries things.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Form {
    /// Open shelves: things stand on boards at several heights.
    Shelving,
    /// A seat or a bed: things lie on the seat, in front of a backrest.
    Seat,
    /// An open container: things lie on its floor, inside its sides.
    Basin,
    /// A box: things stand on its top, or are hidden inside it.
    Solid,
}

/// The form of furniture of type `object_type`.
pub fn form(object_type: &str) -> Form {
    match object_type {
        "ShelvingUnit" | "Shelf" | "TVStand" => Form::Shelving,
        "Bed" | "Sofa" | "ArmChair" | "Chair" => Form::Seat,
        "Sink" | "SinkBasin" | "GarbageCan" | "Bathtub" | "BathtubBasin" => Form::Basin,
        _ => Form::Solid,
    }
}

/// One surface things can be put on: its height (world z), the height of the free space
/// above it, and how far in from the edges of the piece's footprint things must stay.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Surface {
    /// World z of the surface.
    pub z_m: f32,
    /// Free height above it (infinite on a top, a seat or a basin floor).
    pub clearance_m: f32,
    /// Margins from the footprint's edges, metres, along the piece's own x and y axes: the
    /// room a backrest or a basin's sides take (0 on tops and shelves).
    pub inset_m: Vec2,
}

/// Board thickness of shelves, and wall thickness of basins, metres.
const BOARD_M: f32 = 0.025;
/// Shelving: the lowest board stands this high, and boards are about this far apart.
const PLINTH_M: f32 = 0.06;
const SHELF_PITCH_M: f32 = 0.35;
/// A seat is at this share of the piece's height; its backrest is at most this thick.
const SEAT_SHARE: f32 = 0.5;
const BACKREST_M: f32 = 0.2;
/// A backrest is drawn on a side at most this far from a wall.
const BACKREST_WALL_M: f32 = 0.5;
/// A basin's floor lies at this share of its height…
const BASIN_FLOOR_SHARE: f32 = 0.5;
/// …but a sink's basin is no deeper than this, metres (a washbasin's or kitchen sink's).
const SINK_DEPTH_M: f32 = 0.2;

/// The height of the floor of basin `furniture` standing from `bottom` to `top`.
fn basin_floor(furniture: &SceneObject, bottom: f32, top: f32) -> f32 {
    let floor = bottom + BASIN_FLOOR_SHARE * (top - bottom);
    match furniture.object_type.as_str() {
        "Sink" | "SinkBasin" => floor.max(top - SINK_DEPTH_M),
        _ => floor,
    }
}

/// The surfaces of `furniture`, lowest first. Shelving and solid pieces carry on their top
/// (last); a seat carries on its seat only (not on its backrest's top), in front of wherever
/// its backrest may be; a basin carries on its floor only, inside its sides.
pub fn surfaces(furniture: &SceneObject) -> Vec<Surface> {
    surfaces_over(furniture, &[])
}

/// [`surfaces`] of `furniture` carrying things whose bottoms (world z) are
/// `carried_bottoms_m`: a seat or a basin floor is where [`parts`] draws it for them — an
/// imported bed whose laptop lies on the mattress, above half the bed's height, carries on
/// the mattress, not inside it — when that is more than `SAME_HEIGHT_M` from where it
/// would be alone.
pub fn surfaces_over(furniture: &SceneObject, carried_bottoms_m: &[f32]) -> Vec<Surface> {
    let (bottom, top) = furniture.bbox.z_interval();
    let inner = inner_heights(bottom, top, carried_bottoms_m);
    let drawn = |alone: f32, drawn: Option<f32>| match drawn {
        Some(z) if (z - alone).abs() > SAME_HEIGHT_M => z,
        _ => alone,
    };
    let height = top - bottom;
    let on_top = Surface {
        z_m: top,
        clearance_m: f32::INFINITY,
        inset_m: Vec2::ZERO,
    };
    match form(&furniture.object_type) {
        Form::Shelving => {
            let boards = shelf_boards(bottom, top);
            let mut out: Vec<Surface> = boards
                .windows(2)
                .map(|w| Surface {
                    z_m: w[0],
                    clearance_m: w[1] - BOARD_M - w[0],
                    inset_m: Vec2::ZERO,
                })
                .collect();
            out.push(on_top);
            out
        }
        Form::Seat => {
            // The backrest may stand on any side (the one nearest a wall): keep clear of
            // its thickness on every side.
            let h = furniture.bbox.half_extents;
            vec![Surface {
                z_m: drawn(bottom + SEAT_SHARE * height, inner.last().copied()),
                clearance_m: f32::INFINITY,
                inset_m: Vec2::new(backrest_thickness(h.x), backrest_thickness(h.y)),
            }]
        }
        Form::Basin => vec![Surface {
            z_m: drawn(basin_floor(furniture, bottom, top), inner.first().copied()),
            clearance_m: f32::INFINITY,
            inset_m: Vec2::splat(BOARD_M),
        }],
        Form::Solid => vec![on_top],
    }
}

/// Heights closer than this are one board, seat or floor, metres.
const SAME_HEIGHT_M: f32 = 0.03;

/// The heights, lowest first, of the carried bottoms `carried_bottoms_m` that lie inside a box
/// from `bottom` to `top` (world z), those within [`SAME_HEIGHT_M`] of each other as one.
fn inner_heights(bottom: f32, top: f32, carried_bottoms_m: &[f32]) -> Vec<f32> {
    let mut v: Vec<f32> = carried_bottoms_m
        .iter()
        .copied()
        .filter(|&z| z > bottom + 0.01 && z < top - 0.02)
        .collect();
    v.sort_by(f32::total_cmp);
    v.dedup_by(|a, b| (*a - *b).abs() < SAME_HEIGHT_M);
    v
}

/// The thickness of a backrest standing on a side `reach` (a half extent) from the centre.
fn backrest_thickness(reach: f32) -> f32 {
    2.0 * (0.25 * reach).min(BACKREST_M / 2.0)
}

/// Heights (world z) of the upper faces of a shelving unit's boards, the top included.
fn shelf_boards(bottom: f32, top: f32) -> Vec<f32> {
    let height = top - bottom;
    if height < 2.0 * PLINTH_M + BOARD_M {
        return vec![top];
    }
    let n = ((height - PLINTH_M) / SHELF_PITCH_M).round().max(1.0) as usize;
    (0..=n)
        .map(|i| bottom + PLINTH_M + (height - PLINTH_M) * i as f32 / n as f32)
        .collect()
}

/// The boxes the camera sees of `furniture`, in the world frame. `carried_bottoms_m` are the
/// bottoms (world z) of the things it carries; those inside its box become boards or seats.
/// `walls` place a seat's backrest.
pub fn parts(furniture: &SceneObject, carried_bottoms_m: &[f32], walls: &[Wall]) -> Vec<Obb> {
    let b = &furniture.bbox;
    let (bottom, top) = b.z_interval();
    let inner = inner_heights(bottom, top, carried_bottoms_m);
    // A slab of the box between two heights, over the whole footprint.
    let slab = |z0: f32, z1: f32| local_box(b, Vec3::ZERO, b.half_extents, (z0, z1));
    match form(&furniture.object_type) {
        Form::Solid => vec![*b],
        Form::Shelving => {
            let mut boards = shelf_boards(bottom, top);
            boards.extend(&inner);
            boards.sort_by(f32::total_cmp);
            boards.dedup_by(|a, b| (*a - *b).abs() < 0.03);
            let mut out: Vec<Obb> = boards
                .iter()
                .map(|&z| slab((z - BOARD_M).max(bottom), z))
                .collect();
            let post = Vec3::new(0.02, 0.02, 0.0);
            let h = b.half_extents;
            for (sx, sy) in [(-1.0, -1.0), (1.0, -1.0), (1.0, 1.0), (-1.0, 1.0)] {
                let at = Vec3::new(sx * (h.x - post.x), sy * (h.y - post.y), 0.0);
                out.push(local_box(b, at, post, (bottom, top)));
            }
            out
        }
        Form::Seat => {
            let seat = inner
                .last()
                .copied()
                .unwrap_or(bottom + SEAT_SHARE * (top - bottom));
            let mut out = vec![slab(bottom, seat)];
            if let Some(back) = backrest(b, seat, top, walls) {
                out.push(back);
            }
            out
        }
        Form::Basin => {
            let floor = inner
                .first()
                .copied()
                .unwrap_or_else(|| basin_floor(furniture, bottom, top));
            let h = b.half_extents;
            let t = BOARD_M / 2.0;
            let mut out = vec![slab(bottom, floor)];
            for (at, half) in [
                (Vec3::new(h.x - t, 0.0, 0.0), Vec3::new(t, h.y, 0.0)),
                (Vec3::new(-h.x + t, 0.0, 0.0), Vec3::new(t, h.y, 0.0)),
                (Vec3::new(0.0, h.y - t, 0.0), Vec3::new(h.x, t, 0.0)),
                (Vec3::new(0.0, -h.y + t, 0.0), Vec3::new(h.x, t, 0.0)),
            ] {
                out.push(local_box(b, at, half, (floor, top)));
            }
            out
        }
    }
}

/// The backrest of a seat from `seat` to `top`, along the side of its footprint nearest a
/// wall (none when no wall is within [`BACKREST_WALL_M`]).
fn backrest(b: &Obb, seat: f32, top: f32, walls: &[Wall]) -> Option<Obb> {
    let h = b.half_extents;
    let sides = [
        (Vec3::X, h.x, h.y),
        (-Vec3::X, h.x, h.y),
        (Vec3::Y, h.y, h.x),
        (-Vec3::Y, h.y, h.x),
    ];
    let (side, reach, along, gap) = sides
        .iter()
        .map(|&(n, reach, along)| {
            let mid = (b.center + b.rotation * (n * reach)).truncate();
            let gap = walls
                .iter()
                .map(|w| segment_distance(mid, w.start, w.end))
                .fold(f32::INFINITY, f32::min);
            (n, reach, along, gap)
        })
        .min_by(|a, b| a.3.total_cmp(&b.3))?;
    if gap > BACKREST_WALL_M {
        return None;
    }
    let thick = backrest_thickness(reach) / 2.0;
    let at = side * (reach - thick);
    let half = if side.x != 0.0 {
        Vec3::new(thick, along, 0.0)
    } else {
        Vec3::new(along, thick, 0.0)
    };
    Some(local_box(b, at, half, (seat, top)))
}

/// A box in `b`'s frame: centred at `at` in x–y (z ignored), with x–y half extents `half`,
/// spanning world heights `z`.
fn local_box(b: &Obb, at: Vec3, half: Vec3, (z0, z1): (f32, f32)) -> Obb {
    let z1 = z1.max(z0 + 1e-3);
    let centre_xy = b.center + b.rotation * Vec3::new(at.x, at.y, 0.0);
    Obb {
        center: Vec3::new(centre_xy.x, centre_xy.y, (z0 + z1) / 2.0),
        half_extents: Vec3::new(half.x, half.y, (z1 - z0) / 2.0),
        rotation: b.rotation,
    }
}

fn segment_distance(p: Vec2, a: Vec2, b: Vec2) -> f32 {
    let ab = b - a;
    let t = ((p - a).dot(ab) / ab.length_squared().max(1e-12)).clamp(0.0, 1.0);
    p.distance(a + ab * t)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn piece(t: &str, size: Vec3) -> SceneObject {
        crate::scene::test_piece(t, 1.0, 1.0, size, 0.3)
    }

    fn inside(outer: &Obb, inner: &Obb) -> bool {
        inner.corners().iter().all(|c| {
            let local = outer.rotation.inverse() * (*c - outer.center);
            (local.abs() - outer.half_extents).max_element() < 1e-4
        })
    }

    #[test]
    fn every_form_stays_inside_its_box_and_leaves_its_surfaces_open() {
        let wall = Wall {
            id: "w".into(),
            room: None,
            start: Vec2::new(-3.0, 0.6),
            end: Vec2::new(5.0, 0.6),
            height_m: 2.5,
        };
        for (t, size) in [
            ("ShelvingUnit", Vec3::new(0.9, 0.4, 1.6)),
            ("TVStand", Vec3::new(1.4, 0.5, 0.55)),
            ("Sofa", Vec3::new(2.0, 0.9, 0.9)),
            ("Sink", Vec3::new(0.6, 0.5, 0.95)),
            ("DiningTable", Vec3::new(1.6, 1.0, 0.75)),
        ] {
            let f = piece(t, size);
            let ps = parts(&f, &[], std::slice::from_ref(&wall));
            assert!(ps.iter().all(|p| inside(&f.bbox, p)), "{t}");
            // Just above every surface, at the centre, nothing is solid.
            for s in surfaces(&f) {
                let probe = f.bbox.center.truncate().extend(s.z_m + 0.01);
                let blocked = ps.iter().any(|p| {
                    let l = p.rotation.inverse() * (probe - p.center);
                    (l.abs() - p.half_extents).max_element() < 0.0
                });
                assert!(!blocked, "{t}: surface at {} is covered", s.z_m);
            }
        }
        assert_eq!(
            surfaces(&piece("ShelvingUnit", Vec3::new(0.9, 0.4, 1.6))).len(),
            5
        );
        assert_eq!(surfaces(&piece("DiningTable", Vec3::ONE)).len(), 1);
    }

    #[test]
    fn a_thing_put_on_an_imported_seat_or_basin_lies_on_what_the_camera_sees() {
        // An imported bed (0.84 m) whose laptop lies on the mattress at 0.58 m, and a sink
        // whose soap lies on a basin floor above the usual one: what moves put there lies
        // on the drawn seat or floor, not inside the solid below it.
        for (t, size, carried) in [
            ("Bed", Vec3::new(2.1, 1.3, 0.84), [0.46_f32, 0.58]),
            ("Sink", Vec3::new(0.6, 0.5, 0.95), [0.9, 0.9]),
        ] {
            let f = piece(t, size);
            let z = surfaces_over(&f, &carried)[0].z_m;
            let ps = parts(&f, &carried, &[]);
            // At the centre: solid just below the surface, open just above it.
            let blocked = |dz: f32| {
                let probe = f.bbox.center.truncate().extend(z + dz);
                ps.iter().any(|p| {
                    let l = p.rotation.inverse() * (probe - p.center);
                    (l.abs() - p.half_extents).max_element() < 0.0
                })
            };
            assert!(blocked(-0.01) && !blocked(0.01), "{t}: surface at {z}");
            assert!(
                (z - surfaces(&f)[0].z_m).abs() > 0.03,
                "{t}: not the usual height"
            );
        }
        // Things at the usual height (a generated house's) leave it where it was.
        let bed = piece("Bed", Vec3::new(2.1, 1.3, 0.84));
        let usual = surfaces(&bed)[0].z_m;
        assert_eq!(surfaces_over(&bed, &[usual + 0.002])[0].z_m, usual);
    }

    #[test]
    fn a_seat_gets_its_backrest_on_the_wall_side_only_near_a_wall() {
        let f = piece("Sofa", Vec3::new(2.0, 0.9, 0.9));
        let near = Wall {
            id: "w".into(),
            room: None,
            start: Vec2::new(-3.0, 1.7),
            end: Vec2::new(5.0, 1.7),
            height_m: 2.5,
        };
        let ps = parts(&f, &[], std::slice::from_ref(&near));
        assert_eq!(ps.len(), 2);
        assert!(ps[1].center.y > f.bbox.center.y, "backrest toward the wall");
        let far = Wall {
            start: Vec2::new(-3.0, 9.0),
            end: Vec2::new(5.0, 9.0),
            ..near
        };
        assert_eq!(parts(&f, &[], &[far]).len(), 1);
    }

    #[test]
    fn carried_levels_inside_a_box_become_boards() {
        let f = piece("TVStand", Vec3::new(1.4, 0.5, 0.8));
        let plain = parts(&f, &[], &[]).len();
        assert_eq!(parts(&f, &[0.2, 0.21, 0.9], &[]).len(), plain + 1);
    }
}
