//! `[crsg]`: building the graph (paper Sec. III-B): its room, carrier and carried-object layers.

use crate::declare::{
    FieldError, Relations, any, closed, non_empty, non_negative, positive, section,
};

section! {
    /// Building the graph (paper Sec. III-B): its room, carrier and carried-object layers.
    pub struct CrsgConfig in "crsg" {
        /// Room layer: wall points from this height above the floor…
        wall_band_min_m: f32 = 0.3, non_negative();
        /// …up to this height are projected to the room grid.
        wall_band_max_m: f32 = 2.0, non_negative();
        /// Cell size of the room-segmentation grid, metres.
        room_cell_m: f32 = 0.05, positive();
        /// Adaptation: an observed object is a graph carrier when its centre is this close to the
        /// carrier's box in x–y (0 inside), metres …
        adapt_carrier_distance_m: f32 = 0.6, non_negative();
        /// … a carried object seen again when within this distance of where it is listed, metres …
        adapt_object_distance_m: f32 = 0.3, non_negative();
        /// … and both need at least this appearance similarity (CLIP, else SBERT).
        adapt_min_similarity: f32 = 0.5, closed(-1.0, 1.0);
        /// … and sizes that agree: the larger box diagonal at most this many times the smaller (one
        /// view sees part of an object, so only roughly).
        adapt_max_size_ratio: f32 = 2.5, positive();
        /// A listed object whose place the camera saw through (its centre in view, the depth there
        /// at least this far beyond its centre: what is behind it, not the object itself) without
        /// detecting it there is removed, metres.
        adapt_visible_margin_m: f32 = 0.03, non_negative();
        /// Adaptation: a carrier matched by an observation grows its box (in its own axes) to hold
        /// what the observation saw of it (the scan may have seen one end of a bed), by at most
        /// `adapt_max_size_ratio` times its diagonal at once. Not in the paper.
        adapt_grow_carriers: bool = true, any(), source "not in the paper";
        /// Adaptation: furniture the graph does not know — an observed object passing Eq. 4's size-
        /// and-floor test, away from every known carrier — becomes a carrier when something else
        /// observed rests on it (Eq. 5), and what rests on it is added on it.
        adapt_add_carriers: bool = true, any(), source "not in the paper";
        /// Wall cells are grown by this many cells before flood fill, closing gaps between sparse
        /// wall points.
        wall_dilate_cells: u32 = 1, any();
        /// Text that door objects are found by (SBERT similarity of their captions).
        door_query: String = "door", any();
        /// An object whose caption feature has cosine above this with `door_query` is a door.
        door_sim_threshold: f32 = 0.6, closed(-1.0, 1.0);
        /// Free regions smaller than this are not rooms (wall thickness, closets of noise), m².
        min_room_area_m2: f32 = 1.0, positive();
        /// With floor points, grid cells farther than this from seen floor are not free (never
        /// seen: outside, behind a window), metres.
        room_known_radius_m: f32 = 0.3, non_negative();
        /// When the map has no door objects, rooms are split where the free space is narrower than
        /// twice this (a doorway), metres; 0 turns the split off (the default is half of ProcTHOR's
        /// 0.9 m doors).
        room_split_radius_m: f32 = 0.45, non_negative();
        /// Objects whose centre falls on a wall cell are assigned to the nearest room within this
        /// distance, metres.
        room_assign_radius_m: f32 = 0.5, non_negative();
        /// The room types the commonsense backend chooses from.
        room_types: Vec<String> = ["Kitchen", "LivingRoom", "Bedroom", "Bathroom"], non_empty();
        /// T̃ of Eq. 2: the text carriers are compared with.
        carrier_query: String = "furniture for holding objects", any(), source "T̃ (Eq. 2)";
        /// σ of Eq. 3: objects whose caption feature has cosine above this with T̃ go on to the
        /// commonsense filter. SBERT alone ranks "teddy bear" (0.32) above "bed" (0.17) and "sink"
        /// (0.12), so the default only drops the clearly unrelated.
        carrier_sim_threshold: f32 = 0.1, closed(-1.0, 1.0), source "σ (Eq. 3)";
        /// How many of an object's most frequent captions the commonsense filter sees.
        carrier_top_captions: usize = 3, any();
        /// `f` of Eq. 4: a carrier's x–y footprint is at least this, m².
        carrier_min_footprint_m2: f32 = 0.08, non_negative(), source "f (Eq. 4)";
        /// `f` of Eq. 4: a carrier is at least this tall, metres.
        carrier_min_height_m: f32 = 0.25, non_negative(), source "f (Eq. 4)";
        /// `f` of Eq. 4: a carrier's bottom is at most this far above the floor (it stands on it),
        /// metres.
        carrier_max_floor_gap_m: f32 = 0.1, non_negative(), source "f (Eq. 4)";
        /// Furniture seen only from its top (legs too thin to map, its box floating above the
        /// floor) is a carrier when something rests on it: a candidate that passes Eq. 2–3, the
        /// commonsense filter and Eq. 4's size but not its floor contact becomes one when an object
        /// no carrier holds rests on it (Eq. 5; not in the paper).
        carrier_by_holding: bool = true, any(), source "not in the paper";
        /// A furniture top seen without its legs (chairs or shadow hide them: a dining table in
        /// real frames is often only its top, a slab floating at table height): a candidate that
        /// passes Eq. 2–3 and the commonsense filter, whose box is thinner than
        /// `carrier_min_height_m` and does not reach the floor but whose top stands at least
        /// `carrier_min_height_m` above it, with Eq. 4's footprint, is a carrier (not in the
        /// paper). Off by default: on the simulator's scans, whose furniture is whole, it made
        /// thin shelves carriers and cost the ProcTHOR house's edge F1 (0.949 → 0.938, `map
        /// bench`); `docs/kinect-sample.toml` turns it on for real frames.
        carrier_top_without_legs: bool = false, any(), source "not in the paper";
        /// `h` of Eq. 5, size: a carried object's footprint is at most this multiple of its
        /// carrier's (a television is often wider than the stand it stands on).
        carried_max_footprint_ratio: f32 = 1.5, positive(), source "h (Eq. 5) size";
        /// `h` of Eq. 5, closest distance between the two point sets, metres.
        carried_max_distance_m: f32 = 0.1, non_negative(), source "h (Eq. 5) distance";
        /// `h` of Eq. 5, overlap: at least this fraction of the carried object's x–y footprint lies
        /// over the carrier's.
        carried_min_xy_overlap: f32 = 0.5, closed(-1.0, 1.0), source "h (Eq. 5) overlap";
        /// `h` of Eq. 5, support "on top": the object's bottom is at most this far above the
        /// carrier's top, metres (ProcTHOR objects float up to 6 cm).
        support_above_m: f32 = 0.08, non_negative(), source "h (Eq. 5) support";
        /// `h` of Eq. 5, support "on top": …and at most this far below it (a raised rim, a soft
        /// top).
        support_below_m: f32 = 0.08, non_negative(), source "h (Eq. 5) support";
        /// `h` of Eq. 5, support "inside" (a shelf, a mattress below a headboard): the object's box
        /// lies within the carrier's, up to this margin, metres.
        inside_margin_m: f32 = 0.05, non_negative(), source "h (Eq. 5) support";
        /// Objects whose bottom is within this of the floor stand on it and are not carried,
        /// metres.
        carried_min_floor_gap_m: f32 = 0.02, non_negative();
        /// Points kept per graph object are downsampled to this voxel, metres.
        graph_voxel_m: f32 = 0.05, positive();
    }
}

impl Relations for CrsgConfig {
    fn relations(&self) -> Result<(), FieldError> {
        if self.wall_band_min_m >= self.wall_band_max_m {
            return Err(FieldError::new(
                "crsg.wall_band_min_m",
                "must be below crsg.wall_band_max_m",
            ));
        }
        Ok(())
    }
}
