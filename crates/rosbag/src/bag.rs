//! A rosbag2 MCAP recording read as posed RGB-D frames ([`BagSource`], an `RgbdSource`).
//!
//! Opening reads the whole file: the channels and their types; the colour, depth and
//! camera-info topics (named in `[ros]`, else found by type and encoding); every `/tf` and
//! `/tf_static` transform into a [`TfBuffer`]; and the colour and depth messages. Frame `i`
//! is the `i`-th colour image in stamp order, paired with the depth image nearest in stamp
//! (within `ros.pairing_tolerance_s`), posed by `tf` at the colour stamp from the camera's
//! optical frame to the world frame (within `ros.pose_tolerance_s` of a sample). A frame
//! without depth or pose, or with an encoding this reader does not decode, is an error when
//! read (the mapper skips and counts it); a file that is not MCAP, or lacks a colour, depth
//! or camera-info topic, is an error when opened, naming the file and what it lacks.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use oon_config::RosConfig;
use oon_config::files::FileError;
use oon_geom::{PinholeIntrinsics, Pose};
use oon_mapping::{RgbdFrame, RgbdSource};

use crate::frames::{COLOUR_ENCODINGS, DEPTH_ENCODINGS, frame_of, intrinsics_of, pose_of};
use crate::msgs::{CameraInfo, Image, decode_header, decode_tf};
use crate::tf::TfBuffer;

/// Why a recording cannot be opened.
#[derive(Debug, thiserror::Error)]
pub enum BagError {
    /// The file cannot be read.
    #[error("cannot read {}: {source}", path.display())]
    Io {
        /// The file.
        path: PathBuf,
        /// Why.
        source: std::io::Error,
    },
    /// The file is not a readable MCAP file (truncated, corrupt, not MCAP).
    #[error("{}: not a readable MCAP file: {reason}", path.display())]
    Mcap {
        /// The file.
        path: PathBuf,
        /// What the reader said.
        reason: String,
    },
    /// A message or the recording is not what a mapping run needs.
    #[error("{}: {reason}", path.display())]
    Content {
        /// The file.
        path: PathBuf,
        /// What is wrong.
        reason: String,
    },
}

const IMAGE: &str = "sensor_msgs/msg/Image";
const CAMERA_INFO: &str = "sensor_msgs/msg/CameraInfo";
const TF: &str = "tf2_msgs/msg/TFMessage";

/// One message kept: its stamp (ns), its frame and its CDR bytes.
struct Kept {
    stamp_ns: i64,
    frame_id: String,
    topic: String,
    data: Vec<u8>,
}

/// A frame as indexed: where its parts are.
struct Entry {
    colour: usize,
    depth: Result<usize, String>,
    pose: Result<Pose, String>,
    stamp_ns: i64,
}

/// A rosbag2 MCAP recording as posed RGB-D frames.
pub struct BagSource {
    path: PathBuf,
    intrinsics: PinholeIntrinsics,
    colour: Vec<Kept>,
    depth: Vec<Kept>,
    entries: Vec<Entry>,
    /// The topics used: colour, depth, camera info.
    pub topics: [String; 3],
}

fn topic_type(ch: &mcap::Channel<'_>) -> String {
    ch.schema
        .as_ref()
        .map(|s| s.name.clone())
        .unwrap_or_default()
}

impl BagSource {
    /// Opens and indexes `path` with the topics, frames and tolerances of `cfg`.
    pub fn open(path: &Path, cfg: &RosConfig) -> Result<Self, BagError> {
        let content = |reason: String| BagError::Content {
            path: path.to_owned(),
            reason,
        };
        let bytes = std::fs::read(path).map_err(|source| BagError::Io {
            path: path.to_owned(),
            source,
        })?;
        let stream = mcap::MessageStream::new(&bytes).map_err(|e| BagError::Mcap {
            path: path.to_owned(),
            reason: e.to_string(),
        })?;
        // Every message: tf into the buffer, images and camera info kept by topic.
        let mut tf = TfBuffer::new(cfg.pose_tolerance_s);
        let mut types: BTreeMap<String, String> = BTreeMap::new();
        let mut first_encoding: BTreeMap<String, String> = BTreeMap::new();
        let mut images: Vec<Kept> = Vec::new();
        let mut infos: BTreeMap<String, CameraInfo> = BTreeMap::new();
        let mut bad_tf = 0usize;
        for message in stream {
            let m = message.map_err(|e| BagError::Mcap {
                path: path.to_owned(),
                reason: e.to_string(),
            })?;
            let topic = m.channel.topic.clone();
            let ty = topic_type(&m.channel);
            types.entry(topic.clone()).or_insert_with(|| ty.clone());
            match ty.as_str() {
                TF => match decode_tf(&m.data) {
                    Ok(ts) => {
                        let fixed = topic == "/tf_static" || topic.ends_with("/tf_static");
                        for t in &ts {
                            tf.add(t, fixed);
                        }
                    }
                    Err(e) => {
                        bad_tf += 1;
                        tracing::warn!(%topic, error = %e, "a malformed tf message skipped");
                    }
                },
                IMAGE => {
                    // The whole image is decoded once per topic, for its encoding; of the
                    // others only the header is read here.
                    if let std::collections::btree_map::Entry::Vacant(slot) =
                        first_encoding.entry(topic.clone())
                        && let Ok(img) = Image::decode(&m.data)
                    {
                        slot.insert(img.encoding);
                    }
                    let (stamp_ns, frame_id) = match decode_header(&m.data) {
                        Ok(h) => (h.stamp.nanos(), h.frame_id),
                        Err(_) => (m.log_time as i64, String::new()),
                    };
                    images.push(Kept {
                        stamp_ns,
                        frame_id,
                        topic,
                        data: m.data.into_owned(),
                    });
                }
                CAMERA_INFO => match CameraInfo::decode(&m.data) {
                    Ok(info) => {
                        infos.entry(topic).or_insert(info);
                    }
                    Err(e) => tracing::warn!(%topic, error = %e, "a malformed camera info skipped"),
                },
                _ => {}
            }
        }
        let listing = || {
            types
                .iter()
                .map(|(t, ty)| format!("{t} ({ty})"))
                .collect::<Vec<_>>()
                .join(", ")
        };
        let pick = |named: &str,
                    what: &str,
                    ok: &dyn Fn(&str, &str) -> bool|
         -> Result<String, BagError> {
            if !named.is_empty() {
                return if types.contains_key(named) {
                    Ok(named.to_owned())
                } else {
                    Err(content(format!(
                        "no topic {named} ({what}); topics: {}",
                        listing()
                    )))
                };
            }
            types
                .iter()
                .find(|(t, ty)| ok(t, ty))
                .map(|(t, _)| t.clone())
                .ok_or_else(|| content(format!("no {what} topic; topics: {}", listing())))
        };
        let enc = |t: &str| first_encoding.get(t).map(String::as_str).unwrap_or("");
        let rgb_topic = pick(
            &cfg.rgb_topic,
            "colour image (sensor_msgs/msg/Image, rgb8/bgr8/rgba8/bgra8)",
            &|t, ty| ty == IMAGE && COLOUR_ENCODINGS.contains(&enc(t)),
        )?;
        let depth_topic = pick(
            &cfg.depth_topic,
            "depth image (sensor_msgs/msg/Image, 16UC1/32FC1)",
            &|t, ty| ty == IMAGE && DEPTH_ENCODINGS.contains(&enc(t)),
        )?;
        let info_topic = pick(
            &cfg.camera_info_topic,
            "camera info (sensor_msgs/msg/CameraInfo)",
            &|_, ty| ty == CAMERA_INFO,
        )?;
        let info = infos
            .get(&info_topic)
            .ok_or_else(|| content(format!("{info_topic}: no readable camera info message")))?;
        let intrinsics = intrinsics_of(info).map_err(|e| content(format!("{info_topic}: {e}")))?;
        let (mut colour, mut depth): (Vec<Kept>, Vec<Kept>) = (Vec::new(), Vec::new());
        for k in images {
            if k.topic == rgb_topic {
                colour.push(k);
            } else if k.topic == depth_topic {
                depth.push(k);
            }
        }
        colour.sort_by_key(|k| k.stamp_ns);
        depth.sort_by_key(|k| k.stamp_ns);
        if colour.is_empty() {
            return Err(content(format!("{rgb_topic}: no colour images")));
        }
        // Pair and pose.
        let pairing_ns = (cfg.pairing_tolerance_s * 1e9).round() as i64;
        let stamps: Vec<i64> = depth.iter().map(|k| k.stamp_ns).collect();
        let mut entries = Vec::with_capacity(colour.len());
        for (ci, c) in colour.iter().enumerate() {
            let at = stamps.partition_point(|&s| s < c.stamp_ns);
            let nearest = [at.checked_sub(1), Some(at)]
                .into_iter()
                .flatten()
                .filter(|&j| j < stamps.len())
                .min_by_key(|&j| (stamps[j] - c.stamp_ns).abs());
            let depth_index = match nearest {
                Some(j) if (stamps[j] - c.stamp_ns).abs() <= pairing_ns => Ok(j),
                _ => Err(format!(
                    "no depth image on {depth_topic} within {} s",
                    cfg.pairing_tolerance_s
                )),
            };
            let camera_frame = if cfg.camera_frame.is_empty() {
                c.frame_id.clone()
            } else {
                cfg.camera_frame.clone()
            };
            let world = if cfg.world_frame.is_empty() {
                tf.root_of(&camera_frame)
            } else {
                cfg.world_frame.clone()
            };
            let pose = tf
                .lookup(&world, &camera_frame, c.stamp_ns)
                .map_err(|e| format!("no pose of {camera_frame:?} in {world:?}: {e}"))
                .and_then(|r| pose_of(&r));
            entries.push(Entry {
                colour: ci,
                depth: depth_index,
                pose,
                stamp_ns: c.stamp_ns,
            });
        }
        let unposed = entries.iter().filter(|e| e.pose.is_err()).count();
        let unpaired = entries.iter().filter(|e| e.depth.is_err()).count();
        tracing::info!(
            frames = entries.len(),
            without_pose = unposed,
            without_depth = unpaired,
            malformed_tf = bad_tf,
            rgb = %rgb_topic,
            depth = %depth_topic,
            "recording indexed"
        );
        Ok(Self {
            path: path.to_owned(),
            intrinsics,
            colour,
            depth,
            entries,
            topics: [rgb_topic, depth_topic, info_topic],
        })
    }

    /// How many frames have no pose.
    pub fn frames_without_pose(&self) -> usize {
        self.entries.iter().filter(|e| e.pose.is_err()).count()
    }

    fn decode(&self, i: usize) -> Result<RgbdFrame, String> {
        let e = &self.entries[i];
        let k = self.intrinsics;
        let pose = e.pose.clone()?;
        let depth_index = e.depth.clone()?;
        let colour = Image::decode(&self.colour[e.colour].data)
            .map_err(|err| format!("colour image: {err}"))?;
        let depth = Image::decode(&self.depth[depth_index].data)
            .map_err(|err| format!("depth image: {err}"))?;
        frame_of(&colour, &depth, k, pose, e.stamp_ns as f64 / 1e9)
    }
}

impl RgbdSource for BagSource {
    fn len(&self) -> usize {
        self.entries.len()
    }

    fn intrinsics(&self) -> PinholeIntrinsics {
        self.intrinsics
    }

    fn frame(&self, i: usize) -> Result<RgbdFrame, FileError> {
        if i >= self.entries.len() {
            return Err(FileError::invalid(
                &self.path,
                format!("frame {i}"),
                format!("only {} frames", self.entries.len()),
            ));
        }
        self.decode(i).map_err(|reason| {
            FileError::invalid(
                &self.path,
                format!(
                    "frame {i} ({} at {} ns)",
                    self.topics[0], self.entries[i].stamp_ns
                ),
                reason,
            )
        })
    }
}
