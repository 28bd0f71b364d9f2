//! A buffer of `tf` transforms and the lookup of a camera's pose at an image's stamp, as
//! `tf2` does it: each frame has one parent; a transform between two frames is the chain of
//! edges through their common ancestor; an edge's transform at a time is interpolated between
//! the two samples around it (linear translation, spherical rotation), or the nearest sample
//! when the time is within the tolerance outside them; static transforms (`/tf_static`) hold
//! at every time. Pure: no I/O.

use std::collections::BTreeMap;

use glam::{DQuat, DVec3};

use crate::msgs::TransformStamped;

/// A rigid transform, f64: `parent_from_child`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Rigid {
    /// Rotation.
    pub rotation: DQuat,
    /// Translation.
    pub translation: DVec3,
}

impl Rigid {
    const IDENTITY: Rigid = Rigid {
        rotation: DQuat::IDENTITY,
        translation: DVec3::ZERO,
    };

    /// `self ∘ inner`.
    pub fn then(&self, inner: &Rigid) -> Rigid {
        Rigid {
            rotation: self.rotation * inner.rotation,
            translation: self.rotation * inner.translation + self.translation,
        }
    }

    /// The inverse.
    pub fn inverse(&self) -> Rigid {
        let r = self.rotation.inverse();
        Rigid {
            rotation: r,
            translation: -(r * self.translation),
        }
    }
}

/// Why no pose could be given.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum LookupError {
    /// A frame never appeared in `tf`.
    #[error("frame {0:?} is in no transform")]
    UnknownFrame(String),
    /// The two frames are in trees that do not meet.
    #[error("frames {0:?} and {1:?} are not connected")]
    NotConnected(String, String),
    /// An edge of the chain has no sample near the time.
    #[error("no transform {parent:?} → {child:?} within {tolerance_s} s of the stamp")]
    NoSample {
        /// The edge's parent.
        parent: String,
        /// The edge's child.
        child: String,
        /// The tolerance.
        tolerance_s: f64,
    },
}

#[derive(Debug, Default)]
struct Edge {
    parent: String,
    /// Samples by stamp (ns); a static edge has one, at `None`.
    samples: BTreeMap<i64, Rigid>,
    fixed: Option<Rigid>,
}

/// The transforms of a recording.
#[derive(Debug, Default)]
pub struct TfBuffer {
    /// By child frame.
    edges: BTreeMap<String, Edge>,
    tolerance_ns: i64,
}

fn rigid(t: &TransformStamped) -> Rigid {
    let [x, y, z, w] = t.rotation;
    let q = DQuat::from_xyzw(x, y, z, w);
    // Unit within single precision (most publishers' float32 maths) is kept as sent, so a
    // pose written from f32 reads back bit for bit; anything further off is normalised.
    let q = if (q.length() - 1.0).abs() <= 1e-6 {
        q
    } else {
        q.normalize()
    };
    Rigid {
        rotation: q,
        translation: DVec3::from_array(t.translation),
    }
}

impl TfBuffer {
    /// An empty buffer; a lookup takes samples within `tolerance_s` outside their span.
    pub fn new(tolerance_s: f64) -> Self {
        Self {
            edges: BTreeMap::new(),
            tolerance_ns: (tolerance_s * 1e9).round() as i64,
        }
    }

    /// Adds a transform (from `/tf`; `fixed` for `/tf_static`). A frame whose parent
    /// changes keeps its latest parent.
    pub fn add(&mut self, t: &TransformStamped, fixed: bool) {
        let edge = self.edges.entry(t.child_frame_id.clone()).or_default();
        if edge.parent != t.header.frame_id {
            edge.parent.clone_from(&t.header.frame_id);
            edge.samples.clear();
            edge.fixed = None;
        }
        if fixed {
            edge.fixed = Some(rigid(t));
        } else {
            edge.samples.insert(t.header.stamp.nanos(), rigid(t));
        }
    }

    /// The newest stamp of any sample (ns), `None` when only statics (or nothing) are known.
    pub fn latest_ns(&self) -> Option<i64> {
        self.edges
            .values()
            .filter_map(|e| e.samples.keys().next_back().copied())
            .max()
    }

    /// Forgets the samples stamped before `t_ns`, keeping each edge's newest (a live buffer
    /// stays bounded; a lookup at `t_ns` or later is what it was).
    pub fn forget_before(&mut self, t_ns: i64) {
        for e in self.edges.values_mut() {
            // The last sample before t_ns brackets a lookup at t_ns: it stays.
            let keep_from = e.samples.range(..t_ns).next_back().map(|(k, _)| *k);
            if let Some(k) = keep_from {
                e.samples = e.samples.split_off(&k);
            }
        }
    }

    /// The frames that are nobody's child, and so the roots of their trees.
    pub fn root_of(&self, frame: &str) -> String {
        let mut f = frame.to_owned();
        let mut steps = 0;
        while let Some(e) = self.edges.get(&f) {
            f.clone_from(&e.parent);
            steps += 1;
            if steps > self.edges.len() {
                break; // a cycle: stop where we are
            }
        }
        f
    }

    fn edge_at(&self, child: &str, t_ns: i64) -> Result<Rigid, LookupError> {
        let e = &self.edges[child];
        if let Some(r) = e.fixed {
            return Ok(r);
        }
        let missing = || LookupError::NoSample {
            parent: e.parent.clone(),
            child: child.to_owned(),
            tolerance_s: self.tolerance_ns as f64 / 1e9,
        };
        let before = e.samples.range(..=t_ns).next_back();
        let after = e.samples.range(t_ns..).next();
        match (before, after) {
            (Some((&t0, r0)), _) if t0 == t_ns => Ok(*r0),
            (Some((&t0, r0)), Some((&t1, r1))) => {
                let s = (t_ns - t0) as f64 / (t1 - t0) as f64;
                Ok(Rigid {
                    rotation: r0.rotation.slerp(r1.rotation, s),
                    translation: r0.translation.lerp(r1.translation, s),
                })
            }
            (Some((&t0, r0)), None) if t_ns - t0 <= self.tolerance_ns => Ok(*r0),
            (None, Some((&t1, r1))) if t1 - t_ns <= self.tolerance_ns => Ok(*r1),
            _ => Err(missing()),
        }
    }

    /// The chain of frames from `frame` up to its root, `frame` first.
    fn ancestors(&self, frame: &str) -> Vec<String> {
        let mut out = vec![frame.to_owned()];
        while let Some(e) = self.edges.get(out.last().map_or("", String::as_str)) {
            if out.contains(&e.parent) {
                break;
            }
            out.push(e.parent.clone());
        }
        out
    }

    /// `target_from_source` at `t_ns`.
    pub fn lookup(&self, target: &str, source: &str, t_ns: i64) -> Result<Rigid, LookupError> {
        let known =
            |f: &str| self.edges.contains_key(f) || self.edges.values().any(|e| e.parent == f);
        for f in [target, source] {
            if !known(f) {
                return Err(LookupError::UnknownFrame(f.to_owned()));
            }
        }
        let up_source = self.ancestors(source);
        let up_target = self.ancestors(target);
        let Some(common) = up_source.iter().find(|f| up_target.contains(f)).cloned() else {
            return Err(LookupError::NotConnected(
                target.to_owned(),
                source.to_owned(),
            ));
        };
        // common_from_x for x = source and x = target, along their chains.
        let to_common = |chain: &[String]| -> Result<Rigid, LookupError> {
            let mut acc = Rigid::IDENTITY;
            for child in chain.iter().take_while(|f| **f != common) {
                acc = self.edge_at(child, t_ns)?.then(&acc);
            }
            Ok(acc)
        };
        let common_from_source = to_common(&up_source)?;
        let common_from_target = to_common(&up_target)?;
        Ok(common_from_target.inverse().then(&common_from_source))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::msgs::{Header, Time};

    fn tf(
        parent: &str,
        child: &str,
        t_ns: i64,
        translation: [f64; 3],
        yaw: f64,
    ) -> TransformStamped {
        let q = DQuat::from_rotation_z(yaw);
        TransformStamped {
            header: Header {
                stamp: Time::from_nanos(t_ns),
                frame_id: parent.to_owned(),
            },
            child_frame_id: child.to_owned(),
            translation,
            rotation: [q.x, q.y, q.z, q.w],
        }
    }

    #[test]
    fn chains_interpolate_and_statics_hold() {
        let mut b = TfBuffer::new(0.05);
        b.add(&tf("map", "base", 0, [0.0, 0.0, 0.0], 0.0), false);
        b.add(
            &tf(
                "map",
                "base",
                1_000_000_000,
                [2.0, 0.0, 0.0],
                std::f64::consts::FRAC_PI_2,
            ),
            false,
        );
        b.add(&tf("base", "camera", 0, [0.0, 0.0, 1.0], 0.0), true);
        // Halfway: base at x = 1 turned 45°, the camera 1 m above it.
        let r = b.lookup("map", "camera", 500_000_000).unwrap();
        assert!(r.translation.abs_diff_eq(DVec3::new(1.0, 0.0, 1.0), 1e-12));
        assert!(
            (r.rotation.to_euler(glam::EulerRot::ZYX).0 - std::f64::consts::FRAC_PI_4).abs()
                < 1e-12
        );
        // At a sample the transform is that sample's, exactly.
        let r = b.lookup("map", "camera", 1_000_000_000).unwrap();
        assert_eq!(r.translation, DVec3::new(2.0, 0.0, 1.0));
        // The other way round is the inverse.
        let inv = b.lookup("camera", "map", 500_000_000).unwrap();
        let id = inv.then(&b.lookup("map", "camera", 500_000_000).unwrap());
        assert!(id.translation.length() < 1e-12);
        assert_eq!(b.root_of("camera"), "map");
    }

    #[test]
    fn forgetting_old_samples_keeps_lookups_from_then_on() {
        const T: i64 = 100_000_000;
        let mut b = TfBuffer::new(0.05);
        assert_eq!(b.latest_ns(), None);
        for k in 0..10 {
            b.add(&tf("map", "base", k * T, [k as f64, 0.0, 0.0], 0.0), false);
        }
        b.add(&tf("base", "camera", 0, [0.0, 0.0, 1.0], 0.0), true);
        assert_eq!(b.latest_ns(), Some(9 * T));
        let before = b.lookup("map", "camera", 65 * T / 10).unwrap();
        b.forget_before(65 * T / 10);
        assert_eq!(
            b.lookup("map", "camera", 65 * T / 10).unwrap(),
            before,
            "bracketed still"
        );
        assert!(b.lookup("map", "camera", T).is_err(), "forgotten");
        assert_eq!(b.lookup("map", "camera", 9 * T).unwrap().translation.x, 9.0);
    }

    #[test]
    fn lookups_outside_the_samples_are_refused_beyond_the_tolerance() {
        let mut b = TfBuffer::new(0.05);
        b.add(
            &tf("map", "camera", 1_000_000_000, [1.0, 0.0, 0.0], 0.0),
            false,
        );
        assert!(b.lookup("map", "camera", 1_040_000_000).is_ok());
        assert!(matches!(
            b.lookup("map", "camera", 1_100_000_000),
            Err(LookupError::NoSample { .. })
        ));
        assert!(matches!(
            b.lookup("map", "lidar", 0),
            Err(LookupError::UnknownFrame(_))
        ));
        b.add(&tf("odom", "wheel", 0, [0.0; 3], 0.0), true);
        assert!(matches!(
            b.lookup("map", "wheel", 0),
            Err(LookupError::NotConnected(..))
        ));
    }
}
