//! `[house]`: procedurally generated houses.

use crate::declare::{FieldError, Relations, any, at_least, non_negative, positive, section, unit};

section! {
    /// Procedurally generated houses.
    pub struct HouseConfig in "house" {
        /// Fewest rooms a generated house has (when `--rooms` is not given).
        rooms_min: usize = 3, at_least(1.0);
        /// Most rooms a generated house has.
        rooms_max: usize = 12, any();
        /// Height of every wall, metres (ProcTHOR's houses: 2.61).
        wall_height_m: f32 = 2.6, positive();
        /// Width of a doorway, metres.
        door_width_m: f32 = 0.9, positive();
        /// Height of a doorway, metres.
        door_height_m: f32 = 2.1, positive();
        /// No room is narrower than this, metres.
        min_room_side_m: f32 = 1.8, positive();
        /// Chance that two adjacent rooms get a door beyond the ones that connect the house.
        extra_door_probability: f64 = 0.25, unit();
        /// Furniture covers at most this share of a room's floor.
        furniture_max_cover: f32 = 0.3, unit();
        /// Floor kept clear in front of each door, metres.
        door_clearance_m: f32 = 0.8, non_negative();
        /// Expected small objects per square metre of carrier surface.
        items_per_m2: f32 = 3.0, non_negative();
        /// At most this many small objects on one surface.
        max_items_per_surface: usize = 8, any();
        /// Categories that get same-category distractors of other colours (a black and a white
        /// cup).
        distractor_categories: usize = 4, any();
    }
}

impl Relations for HouseConfig {
    fn relations(&self) -> Result<(), FieldError> {
        if self.rooms_min > self.rooms_max {
            return Err(FieldError::new(
                "house.rooms_min",
                "must be at most house.rooms_max",
            ));
        }
        if self.door_width_m + 0.2 > self.min_room_side_m {
            return Err(FieldError::new(
                "house.door_width_m",
                "must leave 0.2 m of wall in the narrowest room (house.min_room_side_m)",
            ));
        }
        Ok(())
    }
}
