//! The object layer (paper Eq. 5): `h(Oj, Oi)`, whether carrier Oj carries object Oi, and
//! `C(Oj)`, the set each carrier carries.
//!
//! `h` = 1 when all of these hold: Oi is small next to Oj (footprint ratio); Oi's points come
//! within a short distance of Oj's box; most of Oi's x–y footprint lies over Oj's; and Oi
//! rests on a support surface of Oj: on its top ("on top", within a few centimetres) or
//! inside its box (a shelf, a mattress below a headboard, a fridge). Oi must not stand on
//! the floor. When several carriers qualify, the surface just below wins over a box that
//! merely contains the object (a chair tucked under a table contains the table's cups),
//! and among containers the smallest wins (the bowl on that chair's seat).

use oon_config::CrsgConfig;
use oon_geom::bbox::xy_overlap_ratio;

use crate::{ObjectNode, SupportKind};

/// A qualifying carrier for an object, with what ranks it.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SupportMatch {
    /// How the object rests on it.
    pub kind: SupportKind,
    /// Object bottom minus carrier top, metres.
    pub gap_m: f32,
    /// The carrier's box volume, m³.
    pub carrier_volume_m3: f32,
}

/// Evaluates `h` and assigns carried objects to carriers.
pub struct Support {
    cfg: CrsgConfig,
}

impl Support {
    /// The object-layer parameters of `cfg`.
    pub fn new(cfg: &CrsgConfig) -> Self {
        Self { cfg: cfg.clone() }
    }

    /// `h(carrier, object)`: `Some` when `carrier` carries `object`, with how.
    pub fn h(
        &self,
        carrier: &ObjectNode,
        object: &ObjectNode,
        floor_z: f32,
    ) -> Option<SupportMatch> {
        let c = &self.cfg;
        let oa = object.bbox.aabb();
        let (bottom, top) = (oa.min.z, oa.max.z);
        if bottom - floor_z < c.carried_min_floor_gap_m {
            return None;
        }
        // Cheap rejection first: boxes that are apart by more than the distance limit.
        let ca = carrier.bbox.aabb();
        let reach = glam::Vec3::splat(c.carried_max_distance_m);
        if (oa.min - reach).cmpgt(ca.max).any() || (oa.max + reach).cmplt(ca.min).any() {
            return None;
        }
        let carrier_area = carrier.bbox.footprint_area();
        if object.bbox.footprint_area() > c.carried_max_footprint_ratio * carrier_area {
            return None;
        }
        if xy_overlap_ratio(&object.bbox, &carrier.bbox) < c.carried_min_xy_overlap {
            return None;
        }
        let closest = if object.points_in_world.is_empty() {
            carrier.bbox.distance_to_point(object.bbox.center)
        } else {
            object
                .points_in_world
                .iter()
                .map(|p| carrier.bbox.distance_to_point(*p))
                .fold(f32::INFINITY, f32::min)
        };
        if closest > c.carried_max_distance_m {
            return None;
        }
        let (c_bottom, c_top) = carrier.bbox.z_interval();
        let gap = bottom - c_top;
        let kind = if gap >= -c.support_below_m && gap <= c.support_above_m {
            SupportKind::OnTop
        } else if gap < -c.support_below_m
            && bottom >= c_bottom - c.inside_margin_m
            && (bottom + top) * 0.5 <= c_top + c.inside_margin_m
        {
            SupportKind::Inside
        } else {
            return None;
        };
        let s = carrier.bbox.size();
        Some(SupportMatch {
            kind,
            gap_m: gap,
            carrier_volume_m3: s.x * s.y * s.z,
        })
    }

    /// For each object, its carrier (an index into `carriers`) and how it rests there, or
    /// `None` when no carrier carries it. Inverted, this is `C(Oj)` for every carrier.
    pub fn assign(
        &self,
        carriers: &[&ObjectNode],
        objects: &[&ObjectNode],
        floor_z: f32,
    ) -> Vec<Option<(usize, SupportKind)>> {
        objects
            .iter()
            .map(|o| {
                let mut best: Option<(usize, SupportMatch)> = None;
                for (ci, c) in carriers.iter().enumerate() {
                    if c.id == o.id {
                        continue;
                    }
                    let Some(m) = self.h(c, o, floor_z) else {
                        continue;
                    };
                    if best.is_none_or(|(_, b)| better(&m, &b)) {
                        best = Some((ci, m));
                    }
                }
                best.map(|(ci, m)| (ci, m.kind))
            })
            .collect()
    }
}

/// Whether `a` is a better support than `b`: on top beats inside; on top, the nearer
/// surface; inside, the smaller container.
fn better(a: &SupportMatch, b: &SupportMatch) -> bool {
    match (a.kind, b.kind) {
        (SupportKind::OnTop, SupportKind::Inside) => true,
        (SupportKind::Inside, SupportKind::OnTop) => false,
        (SupportKind::OnTop, SupportKind::OnTop) => a.gap_m.abs() < b.gap_m.abs(),
        (SupportKind::Inside, SupportKind::Inside) => a.carrier_volume_m3 < b.carrier_volume_m3,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use glam::Vec3;

    use crate::graph::test_node as node;

    fn table() -> ObjectNode {
        node(1, Vec3::new(0.0, 0.0, 0.375), Vec3::new(1.6, 0.9, 0.75))
    }

    #[test]
    fn on_top_inside_and_not() {
        let s = Support::new(&CrsgConfig::default());
        let t = table();
        let cup_on = node(2, Vec3::new(0.2, 0.1, 0.80), Vec3::splat(0.1));
        assert_eq!(
            s.h(&t, &cup_on, 0.0).map(|m| m.kind),
            Some(SupportKind::OnTop)
        );
        let cup_floating = node(3, Vec3::new(0.2, 0.1, 1.2), Vec3::splat(0.1));
        assert!(s.h(&t, &cup_floating, 0.0).is_none());
        let cup_beside = node(4, Vec3::new(1.5, 0.1, 0.80), Vec3::splat(0.1));
        assert!(s.h(&t, &cup_beside, 0.0).is_none());
        let on_floor_below = node(5, Vec3::new(0.0, 0.0, 0.05), Vec3::splat(0.1));
        assert!(
            s.h(&t, &on_floor_below, 0.0).is_none(),
            "stands on the floor"
        );
        let on_shelf = node(6, Vec3::new(0.0, 0.0, 0.35), Vec3::splat(0.1));
        assert_eq!(
            s.h(&t, &on_shelf, 0.0).map(|m| m.kind),
            Some(SupportKind::Inside)
        );
    }

    #[test]
    fn the_surface_below_beats_a_containing_box_and_small_containers_win() {
        let s = Support::new(&CrsgConfig::default());
        let t = table();
        // A chair tucked under the table, its back above the table top.
        let chair = node(7, Vec3::new(0.5, 0.3, 0.45), Vec3::new(0.45, 0.45, 0.9));
        let cup_on_table = node(2, Vec3::new(0.5, 0.3, 0.80), Vec3::splat(0.1));
        let bowl_on_seat = node(3, Vec3::new(0.5, 0.3, 0.5), Vec3::new(0.15, 0.15, 0.08));
        let carriers = [&t, &chair];
        let got = s.assign(&carriers, &[&cup_on_table, &bowl_on_seat], 0.0);
        assert_eq!(
            got[0],
            Some((0, SupportKind::OnTop)),
            "cup on the table, not in the chair"
        );
        assert_eq!(
            got[1],
            Some((1, SupportKind::Inside)),
            "bowl on the chair, not the table"
        );
    }
}
