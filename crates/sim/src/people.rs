//! Where people put things: the simulator's model of a person tidying and untidying a house,
//! from the Housekeep study's human judgements (Kant et al., ECCV 2022, MIT licence; the
//! shared data's `housekeep-placements/placements.csv`).
//!
//! Ten people judged, for an object and a (room, receptacle) pair, whether the object belongs
//! there (`correct`), is out of place but plausible there (`misplaced`), or would not be found
//! there (`implausible`). A person moving an object puts it back where it belongs or leaves it
//! somewhere plausible, in proportion to those votes, and never where most people said it
//! would not be: the weight of a pair is `n_correct + n_misplaced` when `n_implausible ≤ 5`,
//! else 0 ([`Judgement::weight`]).
//!
//! ProcTHOR's object, receptacle and room types are mapped to the file's names by the tables
//! [`OBJECT_NAMES`], [`RECEPTACLE_NAMES`] and [`ROOM_NAMES`] (docs/simulator.md prints them).
//! What the file lacks:
//! - an object type without a name in the file is judged by the **mean** of all the file's
//!   objects for that pair (a typical household object);
//! - a carrier type without a receptacle name is never a destination;
//! - a carrier in no room, or in a room type without a name, is judged by the mean over the
//!   file's rooms that have its receptacle;
//! - a (room, receptacle) pair the file does not hold is never a destination.
//!
//! This is data about people, not about the method: only the simulator reads it (the method's
//! crates do not depend on this one, and a test keeps the file's name out of their sources).

use std::collections::{BTreeMap, BTreeSet};
use std::path::{Path, PathBuf};

use crate::SceneError;

/// ProcTHOR object type → the file's object name.
pub const OBJECT_NAMES: &[(&str, &str)] = &[
    ("AlarmClock", "clock"),
    ("Apple", "apple"),
    ("BasketBall", "toy_basketball"),
    ("Book", "book"),
    ("Bottle", "water_bottle"),
    ("Bowl", "bowl"),
    ("Box", "box"),
    ("ButterKnife", "knife"),
    ("CD", "software_cd"),
    ("Candle", "candle_holder"),
    ("Cloth", "cloth"),
    ("Cup", "cup"),
    ("DeskLamp", "table_lamp"),
    ("DishSponge", "sponge"),
    ("Dumbbell", "dumbbell"),
    ("Fork", "fork"),
    ("HandTowel", "towel"),
    ("HousePlant", "plant"),
    ("Kettle", "teapot"),
    ("Knife", "knife"),
    ("Laptop", "laptop"),
    ("Mug", "mug"),
    ("Pan", "pan"),
    ("PepperShaker", "salt_shaker"),
    ("Pillow", "pillow"),
    ("Plate", "plate"),
    ("Pot", "dutch_oven"),
    ("RemoteControl", "remote_control"),
    ("SaltShaker", "salt_shaker"),
    ("SoapBottle", "soap_dispenser"),
    ("Spatula", "spatula"),
    ("Spoon", "spoon"),
    ("TeddyBear", "stuffed_toy"),
    ("Toaster", "toaster"),
    ("Towel", "towel"),
    ("Vase", "vase"),
];

/// ProcTHOR receptacle (carrier) type → the file's receptacle name.
pub const RECEPTACLE_NAMES: &[(&str, &str)] = &[
    ("ArmChair", "sofa_chair"),
    ("Bathtub", "bathtub"),
    ("Bed", "bed"),
    ("Chair", "chair"),
    ("CoffeeMachine", "coffee_machine"),
    ("CoffeeTable", "coffee_table"),
    ("CounterTop", "counter"),
    ("Desk", "table"),
    ("DiningTable", "table"),
    ("Dresser", "chest"),
    ("Fridge", "fridge"),
    ("Microwave", "microwave"),
    ("Ottoman", "stool"),
    ("Shelf", "shelf"),
    ("ShelvingUnit", "shelf"),
    ("SideTable", "table"),
    ("Sink", "sink"),
    ("Sofa", "sofa"),
    ("Stool", "stool"),
    ("TVStand", "bottom_cabinet"),
    ("Toaster", "toaster"),
    ("Toilet", "toilet"),
];

/// ProcTHOR room type → the file's room name.
pub const ROOM_NAMES: &[(&str, &str)] = &[
    ("Bathroom", "bathroom"),
    ("Bedroom", "bedroom"),
    ("Kitchen", "kitchen"),
    ("LivingRoom", "living_room"),
];

/// The file's name for ProcTHOR type `t` in `table`.
fn lookup(table: &[(&str, &'static str)], t: &str) -> Option<&'static str> {
    table.iter().find(|(p, _)| *p == t).map(|(_, h)| *h)
}

/// Ten people's votes on one placement (means of votes where the file lacks the object or
/// the room, so not always whole numbers; the three sum to 10).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Judgement {
    /// People who said the object belongs there.
    pub correct: f64,
    /// People who said it is out of place but plausible there.
    pub misplaced: f64,
    /// People who said it would not be found there.
    pub implausible: f64,
}

impl Judgement {
    /// How strongly a person moving the object picks this placement: the plausible votes
    /// (`correct + misplaced`), or 0 where most (more than 5 of 10) said implausible.
    pub fn weight(&self) -> f64 {
        if self.implausible > 5.0 {
            0.0
        } else {
            self.correct + self.misplaced
        }
    }

    fn mean<'a>(all: impl Iterator<Item = &'a Judgement>) -> Option<Judgement> {
        let (mut c, mut m, mut i, mut n) = (0.0, 0.0, 0.0, 0usize);
        for j in all {
            c += j.correct;
            m += j.misplaced;
            i += j.implausible;
            n += 1;
        }
        (n > 0).then(|| {
            let n = n as f64;
            Judgement {
                correct: c / n,
                misplaced: m / n,
                implausible: i / n,
            }
        })
    }
}

/// The file's judgements, by (object, room, receptacle) in its own names.
#[derive(Debug, Clone)]
pub struct PeoplePlacements {
    votes: BTreeMap<(String, String, String), Judgement>,
    objects: BTreeSet<String>,
}

const HEADER: [&str; 6] = [
    "object",
    "room",
    "receptacle",
    "n_correct",
    "n_misplaced",
    "n_implausible",
];

impl PeoplePlacements {
    /// Where the shared data keeps the file: `$OPENOBJECT_NAV_DATA/housekeep-placements/
    /// placements.csv` (the data folder of [`oon_config::data_dir`]).
    pub fn default_path() -> PathBuf {
        oon_config::data_dir().join("housekeep-placements/placements.csv")
    }

    /// Reads `path`; an error names the file, the line and the column.
    pub fn load(path: &Path) -> Result<Self, SceneError> {
        let text = std::fs::read_to_string(path).map_err(|cause| SceneError::Read {
            file: path.to_owned(),
            cause,
        })?;
        Self::parse(path, &text)
    }

    /// Parses the CSV `text` of `path` (used in messages).
    pub fn parse(path: &Path, text: &str) -> Result<Self, SceneError> {
        let bad = |line: usize, col: &str, why: String| {
            SceneError::invalid(path, format!("line {line}, {col}"), why)
        };
        let mut lines = text.lines().enumerate().map(|(i, l)| (i + 1, l));
        let header: Vec<&str> = lines
            .next()
            .map(|(_, l)| l.trim().split(',').collect())
            .unwrap_or_default();
        if header != HEADER {
            return Err(bad(
                1,
                "header",
                format!(
                    "expected `{}`, found `{}`",
                    HEADER.join(","),
                    header.join(",")
                ),
            ));
        }
        let mut votes = BTreeMap::new();
        let mut objects = BTreeSet::new();
        for (n, line) in lines {
            let line = line.trim();
            if line.is_empty() {
                continue;
            }
            let f: Vec<&str> = line.split(',').collect();
            if f.len() != HEADER.len() {
                return Err(bad(
                    n,
                    "row",
                    format!("{} fields, expected {}", f.len(), HEADER.len()),
                ));
            }
            for (k, col) in HEADER.iter().enumerate().take(3) {
                if f[k].is_empty() {
                    return Err(bad(n, col, "empty name".into()));
                }
            }
            let mut counts = [0f64; 3];
            for k in 0..3 {
                let v: u32 = f[3 + k].parse().map_err(|_| {
                    bad(
                        n,
                        HEADER[3 + k],
                        format!("`{}` is not a whole number of people", f[3 + k]),
                    )
                })?;
                counts[k] = f64::from(v);
            }
            if counts.iter().sum::<f64>() != 10.0 {
                return Err(bad(
                    n,
                    "n_correct + n_misplaced + n_implausible",
                    format!("the votes sum to {}, not 10", counts.iter().sum::<f64>()),
                ));
            }
            let key = (f[0].to_owned(), f[1].to_owned(), f[2].to_owned());
            let j = Judgement {
                correct: counts[0],
                misplaced: counts[1],
                implausible: counts[2],
            };
            if votes.insert(key, j).is_some() {
                return Err(bad(
                    n,
                    "row",
                    format!("({}, {}, {}) appears twice", f[0], f[1], f[2]),
                ));
            }
            objects.insert(f[0].to_owned());
        }
        if votes.is_empty() {
            return Err(bad(2, "row", "no judgements in the file".into()));
        }
        Ok(Self { votes, objects })
    }

    /// Rows read.
    pub fn len(&self) -> usize {
        self.votes.len()
    }

    /// Whether no row was read (never, for a loaded file).
    pub fn is_empty(&self) -> bool {
        self.votes.is_empty()
    }

    /// Whether the file judges ProcTHOR object type `object_type` itself (rather than by the
    /// mean of its objects).
    pub fn knows_object(&self, object_type: &str) -> bool {
        lookup(OBJECT_NAMES, object_type).is_some_and(|o| self.objects.contains(o))
    }

    /// People's judgement of an object of ProcTHOR type `object_type` on a carrier of type
    /// `carrier_type` in a room of type `room_type` (`None`: in no room), with the module's
    /// rules for what the file lacks; `None` where the carrier is never a destination.
    pub fn judgement(
        &self,
        object_type: &str,
        room_type: Option<&str>,
        carrier_type: &str,
    ) -> Option<Judgement> {
        let receptacle = lookup(RECEPTACLE_NAMES, carrier_type)?;
        let object = lookup(OBJECT_NAMES, object_type).filter(|o| self.objects.contains(*o));
        let room = room_type.and_then(|r| lookup(ROOM_NAMES, r));
        let of_pair = |room: &str| -> Option<Judgement> {
            match object {
                Some(o) => self
                    .votes
                    .get(&(o.to_owned(), room.to_owned(), receptacle.to_owned()))
                    .copied(),
                None => Judgement::mean(
                    self.objects
                        .iter()
                        .filter_map(|o| {
                            self.votes
                                .get(&(o.clone(), room.to_owned(), receptacle.to_owned()))
                        })
                        .collect::<Vec<_>>()
                        .into_iter(),
                ),
            }
        };
        match room {
            Some(r) => of_pair(r),
            None => {
                let rooms: BTreeSet<&str> = self
                    .votes
                    .keys()
                    .filter(|(_, _, rc)| rc == receptacle)
                    .map(|(_, r, _)| r.as_str())
                    .collect();
                let all: Vec<Judgement> = rooms.into_iter().filter_map(of_pair).collect();
                Judgement::mean(all.iter())
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn table(rows: &str) -> Result<PeoplePlacements, SceneError> {
        PeoplePlacements::parse(Path::new("p.csv"), &format!("{}\n{rows}", HEADER.join(",")))
    }

    #[test]
    fn weight_is_the_plausible_votes_unless_most_say_implausible() {
        let j = |c, m, i| Judgement {
            correct: c,
            misplaced: m,
            implausible: i,
        };
        assert_eq!(j(3.0, 2.0, 5.0).weight(), 5.0);
        assert_eq!(j(2.0, 2.0, 6.0).weight(), 0.0);
        assert_eq!(j(7.0, 3.0, 0.0).weight(), 10.0);
    }

    #[test]
    fn missing_names_follow_the_documented_rules() {
        let p = table(
            "mug,kitchen,counter,8,2,0\n\
             mug,living_room,counter,2,2,6\n\
             cup,kitchen,counter,4,4,2\n\
             mug,kitchen,shelf,5,3,2",
        )
        .expect("parses");
        // Known object, mapped room and receptacle: the row itself.
        let k = p
            .judgement("Mug", Some("Kitchen"), "CounterTop")
            .expect("row");
        assert_eq!((k.correct, k.implausible), (8.0, 0.0));
        // An object the file lacks: the mean of its objects for the pair.
        let egg = p
            .judgement("Egg", Some("Kitchen"), "CounterTop")
            .expect("mean");
        assert_eq!(
            (egg.correct, egg.misplaced, egg.implausible),
            (6.0, 3.0, 1.0)
        );
        assert!(!p.knows_object("Egg") && p.knows_object("Mug"));
        // A carrier type without a name, or a pair the file lacks: never a destination.
        assert!(p.judgement("Mug", Some("Kitchen"), "GarbageCan").is_none());
        assert!(p.judgement("Mug", Some("Bedroom"), "CounterTop").is_none());
        // No room: the mean over the rooms that have the receptacle.
        let nowhere = p.judgement("Mug", None, "CounterTop").expect("mean");
        assert_eq!(
            (nowhere.correct, nowhere.misplaced, nowhere.implausible),
            (5.0, 2.0, 3.0)
        );
    }

    #[test]
    fn bad_rows_name_the_line_and_column() {
        let cases = [
            ("mug,kitchen,counter,8,2", "line 2, row"),
            ("mug,kitchen,counter,8,x,0", "line 2, n_misplaced"),
            ("mug,kitchen,counter,8,2,1", "sum to 11"),
            (
                "mug,kitchen,counter,8,2,0\nmug,kitchen,counter,8,2,0",
                "line 3, row",
            ),
            (",kitchen,counter,8,2,0", "line 2, object"),
            ("", "no judgements"),
        ];
        for (rows, want) in cases {
            let e = table(rows).expect_err(rows).to_string();
            assert!(e.contains("p.csv") && e.contains(want), "{rows:?}: {e}");
        }
        let e = PeoplePlacements::parse(Path::new("p.csv"), "a,b,c\n")
            .expect_err("header")
            .to_string();
        assert!(e.contains("line 1, header"), "{e}");
    }
}
