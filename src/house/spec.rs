//! The `HouseSpec` data model: plain serde data describing one generated house, with no MuJoCo
//! types (like habitat's `Episode`). Everything downstream (MJCF emission, navigation grid,
//! rendering, tasks) reads a house only through these types.
//!
//! Frames and units: metres, z up, MuJoCo world frame; the floor is the plane z = 0. Yaw is in
//! degrees in files (0 = facing +x, counter-clockwise positive), as the CLI uses degrees.

use serde::{Deserialize, Serialize};

/// Version of the JSON layout below; bump it on any incompatible change.
pub const SCHEMA_VERSION: u32 = 1;

/// The four ProcTHOR leaf room types.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord, Serialize, Deserialize)]
pub enum RoomType {
    /// Kitchen.
    Kitchen,
    /// Living room.
    LivingRoom,
    /// Bedroom.
    Bedroom,
    /// Bathroom.
    Bathroom,
}

impl RoomType {
    /// All room types, in a fixed order.
    pub const ALL: [RoomType; 4] = [
        RoomType::Kitchen,
        RoomType::LivingRoom,
        RoomType::Bedroom,
        RoomType::Bathroom,
    ];

    /// Name as written in files (`"Kitchen"`, ...).
    pub fn name(self) -> &'static str {
        match self {
            RoomType::Kitchen => "Kitchen",
            RoomType::LivingRoom => "LivingRoom",
            RoomType::Bedroom => "Bedroom",
            RoomType::Bathroom => "Bathroom",
        }
    }
}

/// Dataset split, as in ProcTHOR: a house of split S only uses asset variants of split S or
/// split-agnostic ones, so val/test houses contain variants never seen in training.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize, Default)]
#[serde(rename_all = "lowercase")]
pub enum Split {
    /// Training houses.
    #[default]
    Train,
    /// Validation houses.
    Val,
    /// Test houses.
    Test,
}

impl Split {
    /// Lower-case name (`train`, `val`, `test`).
    pub fn name(self) -> &'static str {
        match self {
            Split::Train => "train",
            Split::Val => "val",
            Split::Test => "test",
        }
    }
}

/// Which family of house layouts to generate.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "kebab-case")]
pub enum LayoutFamily {
    /// ProcTHOR-10K room specs and constants.
    #[default]
    Procthor,
    /// Smaller, denser apartments (RoboTHOR-like): smaller cells, more objects per room.
    RobothorLike,
}

/// Everything that, with the seed, determines a house. Stored inside each `HouseSpec`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct HouseConfig {
    /// Minimum number of rooms (1..=10). Default 1.
    pub rooms_min: u32,
    /// Maximum number of rooms (rooms_min..=10). Default 10.
    pub rooms_max: u32,
    /// Asset split the house draws from. Default `train`.
    pub split: Split,
    /// Layout family. Default `procthor`.
    pub layout: LayoutFamily,
    /// Wall height in metres; `None` samples ProcTHOR's 2.5 + 4.5·Beta(1.25, 5.5). Default 2.6.
    pub wall_height_m: Option<f64>,
    /// Wall thickness in metres (≥ 0.1). Default 0.12.
    pub wall_thickness_m: f64,
    /// Range of the interior-boundary grid cell size in metres. Default [1.6, 2.2].
    pub cell_size_m: [f64; 2],
    /// Range of interior door widths in metres (≥ 0.9). Default [0.9, 1.2].
    pub door_width_m: [f64; 2],
    /// Door height in metres. Default 2.1.
    pub door_height_m: f64,
    /// Robot base radius used for validity checks (reachability, clearances). Default 0.18.
    pub robot_radius_m: f64,
    /// Maximum active lights per house (MuJoCo's classic renderer lights at most 8). Default 8.
    pub max_lights: u32,
}

impl Default for HouseConfig {
    fn default() -> Self {
        HouseConfig {
            rooms_min: 1,
            rooms_max: 10,
            split: Split::Train,
            layout: LayoutFamily::Procthor,
            wall_height_m: Some(2.6),
            wall_thickness_m: 0.12,
            cell_size_m: [1.6, 2.2],
            door_width_m: [0.9, 1.2],
            door_height_m: 2.1,
            robot_radius_m: 0.18,
            max_lights: 8,
        }
    }
}

/// An axis-aligned box in world coordinates.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Aabb {
    /// Minimum corner (x, y, z).
    pub min: [f64; 3],
    /// Maximum corner (x, y, z).
    pub max: [f64; 3],
}

impl Aabb {
    /// Centre of the box.
    pub fn center(&self) -> [f64; 3] {
        [
            0.5 * (self.min[0] + self.max[0]),
            0.5 * (self.min[1] + self.max[1]),
            0.5 * (self.min[2] + self.max[2]),
        ]
    }

    /// Smallest box containing both.
    pub fn union(&self, other: &Aabb) -> Aabb {
        let mut out = *self;
        for k in 0..3 {
            out.min[k] = out.min[k].min(other.min[k]);
            out.max[k] = out.max[k].max(other.max[k]);
        }
        out
    }

    /// Horizontal (x–y) distance from a point to the nearest point of the box (0 inside).
    pub fn xy_distance(&self, x: f64, y: f64) -> f64 {
        let dx = (self.min[0] - x).max(0.0).max(x - self.max[0]);
        let dy = (self.min[1] - y).max(0.0).max(y - self.max[1]);
        dx.hypot(dy)
    }

    /// Whether the two boxes overlap with positive volume in x–y (touching does not count).
    pub fn overlaps_xy(&self, other: &Aabb) -> bool {
        self.min[0] < other.max[0]
            && other.min[0] < self.max[0]
            && self.min[1] < other.max[1]
            && other.min[1] < self.max[1]
    }
}

/// A primitive shape, sized as MuJoCo's `size` attribute for that geom type.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(tag = "type", rename_all = "lowercase")]
pub enum Shape {
    /// Box with half-extents (x, y, z) in its own frame.
    Box {
        /// Half-extents in metres.
        half: [f64; 3],
    },
    /// Cylinder along its local z axis.
    Cylinder {
        /// Radius in metres.
        radius: f64,
        /// Half-length in metres.
        half_length: f64,
    },
    /// Capsule along its local z axis (half_length excludes the caps).
    Capsule {
        /// Radius in metres.
        radius: f64,
        /// Half-length of the cylindrical part in metres.
        half_length: f64,
    },
    /// Sphere.
    Sphere {
        /// Radius in metres.
        radius: f64,
    },
    /// Ellipsoid with semi-axes (x, y, z).
    Ellipsoid {
        /// Semi-axes in metres.
        radii: [f64; 3],
    },
}

/// One rigid, static part of an object, in world coordinates.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Part {
    /// Shape and size.
    pub shape: Shape,
    /// Centre in world coordinates (m).
    pub pos: [f64; 3],
    /// Orientation quaternion (w, x, y, z) in the world frame.
    pub quat: [f64; 4],
    /// Colour (linear RGBA in [0, 1]).
    pub rgba: [f32; 4],
    /// Whether the part takes part in collisions (and so blocks the robot).
    pub collide: bool,
}

/// How an object is placed.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum PlacementKind {
    /// Standing on the floor, in the middle of free space.
    Floor,
    /// Standing on the floor with its back against a wall (or in a corner).
    Wall,
    /// Hanging on a wall above the floor (paintings, wall TVs).
    Hanging,
    /// Resting on the top surface of another object (its `parent`).
    Surface,
}

/// One placed object instance.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ObjectSpec {
    /// Stable id within the house, `"obj_NNNN"` in placement order.
    pub id: String,
    /// Category name from the asset library (e.g. `"Mug"`, `"DiningTable"`).
    pub category: String,
    /// Variant name within the category (asset-library key).
    pub variant: String,
    /// Id of the room the object stands in.
    pub room: u32,
    /// Placement kind.
    pub placement: PlacementKind,
    /// For `Surface` placements, the id of the supporting object.
    pub parent: Option<String>,
    /// Position of the object's base centre (x, y, z of its bottom face), world frame (m).
    pub pos: [f64; 3],
    /// Heading in degrees (multiples of 90 for floor/wall furniture).
    pub yaw_deg: f64,
    /// World-frame axis-aligned bounding box of all parts.
    pub aabb: Aabb,
    /// The parts the object is built from.
    pub parts: Vec<Part>,
}

/// A room: a rectilinear polygon on the floor.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Room {
    /// Room id (1-based; 0 is reserved for "outside").
    pub id: u32,
    /// Room type.
    pub room_type: RoomType,
    /// Floor polygon, counter-clockwise, world x–y (m), rectilinear, not closed (last ≠ first).
    pub polygon: Vec<[f64; 2]>,
    /// Floor colour (RGBA).
    pub floor_rgba: [f32; 4],
    /// Wall colour of this room's side of its walls (RGBA).
    pub wall_rgba: [f32; 4],
}

/// What fills an opening in a wall.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum OpeningKind {
    /// A doorway with a frame and an open door leaf.
    Door,
    /// A bare door frame (open-plan connection).
    Frame,
    /// The whole wall segment removed (open-plan connection).
    Open,
    /// A window (not passable; the hole starts above the floor).
    Window,
    /// The single exterior (front) door: closed, not passable.
    ExteriorDoor,
}

/// An opening in a wall segment.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Opening {
    /// Kind of opening.
    pub kind: OpeningKind,
    /// Distance from the wall's `a` end to the opening's near edge (m).
    pub offset_m: f64,
    /// Width along the wall (m).
    pub width_m: f64,
    /// Bottom of the hole above the floor (m); 0 for doors.
    pub bottom_m: f64,
    /// Top of the hole above the floor (m).
    pub top_m: f64,
}

/// A straight wall segment on a room boundary (interior walls appear once, not per side).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Wall {
    /// Stable id, `"wall_NNN"`.
    pub id: String,
    /// First end point of the centre line (x, y).
    pub a: [f64; 2],
    /// Second end point (x, y); the segment is axis-aligned.
    pub b: [f64; 2],
    /// Rooms on the two sides (`None` = outside the house).
    pub rooms: [Option<u32>; 2],
    /// Openings along the wall, sorted by offset, non-overlapping.
    pub openings: Vec<Opening>,
}

/// A connection between two rooms (or a room and the outside).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Door {
    /// Stable id, `"door_NN"`.
    pub id: String,
    /// Kind of connection.
    pub kind: OpeningKind,
    /// The wall it is cut into.
    pub wall: String,
    /// The two rooms it connects (`None` = outside, for the exterior door).
    pub rooms: [Option<u32>; 2],
    /// Centre of the opening on the floor (x, y).
    pub center: [f64; 2],
    /// Width of the passage (m).
    pub width_m: f64,
    /// Frame, leaf and other solid parts (world frame).
    pub parts: Vec<Part>,
}

/// A light source.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Light {
    /// Whether it is directional (sun-like) rather than a point light.
    pub directional: bool,
    /// Position (point light) or a point on the light's axis (directional), world frame.
    pub pos: [f64; 3],
    /// Direction it shines in (directional lights; ignored for point lights).
    pub dir: [f64; 3],
    /// Diffuse colour (RGB).
    pub diffuse: [f32; 3],
    /// Room it belongs to (point lights).
    pub room: Option<u32>,
}

/// A robot pose on the floor: position, heading and camera pitch.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Pose {
    /// x (m).
    pub x: f64,
    /// y (m).
    pub y: f64,
    /// Heading in degrees (0 = +x, counter-clockwise).
    pub yaw_deg: f64,
    /// Camera pitch in degrees, positive = looking down (AI2-THOR horizon convention).
    pub pitch_deg: f64,
}

/// One generated house.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct HouseSpec {
    /// Must equal [`SCHEMA_VERSION`].
    pub schema_version: u32,
    /// House id, e.g. `"house-00042"`.
    pub id: String,
    /// Seed that produced it, with `config`. For a house regenerated after a failed validity
    /// check, this is still the requested seed; `attempt` says which derived seed succeeded.
    pub seed: u64,
    /// Index of the derived seed that produced a valid house (0 = first try).
    pub attempt: u32,
    /// Generator configuration.
    pub config: HouseConfig,
    /// Name of the room spec (house type) drawn, e.g. `"4-room"`.
    pub room_spec: String,
    /// Wall height (m).
    pub wall_height_m: f64,
    /// Wall thickness (m).
    pub wall_thickness_m: f64,
    /// Rooms.
    pub rooms: Vec<Room>,
    /// Wall segments with their openings.
    pub walls: Vec<Wall>,
    /// Doors, frames and open connections.
    pub doors: Vec<Door>,
    /// Placed objects (furniture, small objects, wall objects).
    pub objects: Vec<ObjectSpec>,
    /// Lights (at most `config.max_lights`).
    pub lights: Vec<Light>,
    /// Default robot start pose (reachable).
    pub start_pose: Pose,
}

impl HouseSpec {
    /// Floor bounds `[x_min, y_min, x_max, y_max]` over all rooms.
    pub fn bounds(&self) -> [f64; 4] {
        let mut b = [
            f64::INFINITY,
            f64::INFINITY,
            f64::NEG_INFINITY,
            f64::NEG_INFINITY,
        ];
        for p in self.rooms.iter().flat_map(|r| r.polygon.iter()) {
            b[0] = b[0].min(p[0]);
            b[1] = b[1].min(p[1]);
            b[2] = b[2].max(p[0]);
            b[3] = b[3].max(p[1]);
        }
        b
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn aabb_distance_and_overlap() {
        let a = Aabb {
            min: [0.0, 0.0, 0.0],
            max: [1.0, 1.0, 1.0],
        };
        assert_eq!(a.xy_distance(0.5, 0.5), 0.0);
        assert!((a.xy_distance(4.0, 5.0) - 5.0).abs() < 1e-12);
        let b = Aabb {
            min: [1.0, 0.0, 0.0],
            max: [2.0, 1.0, 1.0],
        };
        assert!(!a.overlaps_xy(&b));
        let c = Aabb {
            min: [0.5, 0.5, 0.0],
            max: [2.0, 1.0, 1.0],
        };
        assert!(a.overlaps_xy(&c));
    }
}
