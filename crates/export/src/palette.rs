//! Colours shared by the exporters: a fixed palette of distinct instance colours and the
//! colours of the graph's layers.

/// Twelve well-separated colours (Kelly's / Tableau-like), cycled by instance id.
const INSTANCE_COLOURS: [[u8; 3]; 12] = [
    [230, 25, 75],
    [60, 180, 75],
    [0, 130, 200],
    [245, 130, 48],
    [145, 30, 180],
    [70, 190, 190],
    [240, 50, 230],
    [188, 156, 34],
    [0, 128, 128],
    [154, 99, 36],
    [128, 0, 0],
    [0, 0, 117],
];

/// The colour of instance `id`: the same id always gets the same colour.
pub fn instance_colour(id: u32) -> [u8; 3] {
    INSTANCE_COLOURS[id as usize % INSTANCE_COLOURS.len()]
}

/// Wall points.
pub const WALL: [u8; 3] = [150, 150, 150];
/// Floor points.
pub const FLOOR: [u8; 3] = [205, 200, 190];
/// Carriers (furniture) in the graph.
pub const CARRIER: [u8; 3] = [139, 94, 60];
/// Carried objects.
pub const CARRIED: [u8; 3] = [214, 39, 40];
/// Objects not on a carrier, and doors.
pub const OTHER: [u8; 3] = [120, 120, 120];

/// Fill colour of a room by its type, as every picture and drawing uses it.
pub fn room_colour(room_type: &str) -> [u8; 3] {
    match room_type {
        "Kitchen" => [252, 236, 196],
        "LivingRoom" => [214, 234, 248],
        "Bedroom" => [226, 239, 218],
        "Bathroom" => [236, 222, 243],
        _ => [235, 235, 235],
    }
}
