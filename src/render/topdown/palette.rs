//! The colours of a map: [`TopDownColours`] for everything but objects and trajectories, a
//! stable per-category colour for objects ([`category_colour`]) and a cycled palette for
//! trajectories without a colour of their own ([`trajectory_colour`]).

use crate::hash::fnv1a;
use crate::house::RoomType;

/// Colours of a map. `Default` gives a light, print-friendly scheme.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TopDownColours {
    /// Outside the house and the margin.
    pub background: [u8; 3],
    /// Floor tint per room type, in [`RoomType::ALL`] order (kitchen, living room, bedroom,
    /// bathroom).
    pub rooms: [[u8; 3]; 4],
    /// Walls.
    pub wall: [u8; 3],
    /// Door leaves and swing arcs.
    pub door: [u8; 3],
    /// Jambs of bare door frames.
    pub frame: [u8; 3],
    /// Dotted line where a wall is open.
    pub open_wall: [u8; 3],
    /// Window bars.
    pub window: [u8; 3],
    /// The (closed) exterior door.
    pub exterior_door: [u8; 3],
    /// Start pose ring and arrow.
    pub start: [u8; 3],
    /// Frame around target objects and their labels.
    pub target: [u8; 3],
    /// Collision crosses.
    pub collision: [u8; 3],
    /// Label and legend text.
    pub text: [u8; 3],
    /// Halo around text and collision crosses.
    pub halo: [u8; 3],
}

impl Default for TopDownColours {
    fn default() -> Self {
        TopDownColours {
            background: [255, 255, 255],
            rooms: [
                [247, 232, 196], // kitchen: cream
                [220, 236, 212], // living room: mint
                [227, 220, 241], // bedroom: lavender
                [208, 232, 242], // bathroom: sky
            ],
            wall: [52, 52, 58],
            door: [150, 92, 40],
            frame: [128, 128, 128],
            open_wall: [150, 150, 150],
            window: [120, 190, 240],
            exterior_door: [170, 60, 30],
            start: [20, 150, 60],
            target: [230, 20, 150],
            collision: [225, 20, 20],
            text: [25, 25, 25],
            halo: [255, 255, 255],
        }
    }
}

impl TopDownColours {
    /// Floor tint of a room type.
    pub fn room(&self, room_type: RoomType) -> [u8; 3] {
        let index = match room_type {
            RoomType::Kitchen => 0,
            RoomType::LivingRoom => 1,
            RoomType::Bedroom => 2,
            RoomType::Bathroom => 3,
        };
        self.rooms[index]
    }
}

/// Colours objects are drawn in, picked per category by [`category_colour`]: muted,
/// mutually distinct, and clear of the room tints, walls, target and collision colours.
const CATEGORY_PALETTE: [[u8; 3]; 16] = [
    [140, 109, 79],  // walnut
    [91, 142, 125],  // sage
    [192, 122, 74],  // terracotta
    [106, 127, 181], // slate blue
    [181, 154, 60],  // mustard
    [142, 95, 143],  // plum
    [79, 157, 166],  // teal
    [168, 90, 90],   // brick
    [122, 154, 79],  // olive
    [94, 110, 126],  // slate grey
    [208, 140, 107], // clay
    [74, 120, 90],   // forest
    [155, 127, 196], // heather
    [196, 165, 122], // sand
    [63, 111, 159],  // denim
    [176, 108, 154], // orchid
];

/// Colours of trajectories without their own, by overlay index (cycled): strong hues, none of
/// them the collision red.
const TRAJECTORY_PALETTE: [[u8; 3]; 8] = [
    [30, 90, 230],  // blue
    [245, 135, 0],  // orange
    [0, 160, 100],  // green
    [140, 50, 220], // violet
    [0, 175, 200],  // cyan
    [190, 150, 0],  // gold
    [90, 90, 90],   // graphite
    [200, 0, 110],  // crimson pink
];

/// The stable colour of an object category: the FNV-1a hash of its name picks one of 16
/// palette colours, the same on every machine and in every version.
pub fn category_colour(category: &str) -> [u8; 3] {
    CATEGORY_PALETTE[(fnv1a(category.as_bytes()) % CATEGORY_PALETTE.len() as u64) as usize]
}

/// The colour of the `index`-th trajectory overlay when it has none of its own (8 distinct
/// colours, then repeating).
pub fn trajectory_colour(index: usize) -> [u8; 3] {
    TRAJECTORY_PALETTE[index % TRAJECTORY_PALETTE.len()]
}

/// How much darker than its fill a footprint's (or legend swatch's) rim is.
pub(super) const RIM_SHADE: f64 = 0.65;

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn category_colours_are_stable_and_spread() {
        // pinned: a change to the hash or the palette recolours every map, so it must fail here
        let pinned = [
            ("Sofa", [79, 157, 166]),
            ("Bed", [155, 127, 196]),
            ("Mug", [140, 109, 79]),
            ("Apple", [176, 108, 154]),
            ("Toilet", [122, 154, 79]),
            ("Fridge", [181, 154, 60]),
            ("Chair", [208, 140, 107]),
            ("Lamp", [74, 120, 90]),
            ("Desk", [122, 154, 79]),
            ("Plant", [192, 122, 74]),
        ];
        for (name, colour) in pinned {
            assert_eq!(category_colour(name), colour, "{name}");
            assert!(CATEGORY_PALETTE.contains(&colour));
        }
        let mut distinct: Vec<[u8; 3]> = pinned.iter().map(|p| p.1).collect();
        distinct.sort();
        distinct.dedup();
        assert!(distinct.len() >= 6, "{distinct:?}");
    }
}
