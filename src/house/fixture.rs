//! Hand-made houses whose answers are known by hand, for tests, examples and debugging.
//!
//! `single_room`: one 4 m × 3 m living room, corners (0,0)–(4,3), walls 2.6 m high and 0.12 m
//! thick, no objects; `two_rooms`: two such rooms side by side, (0,0)–(4,3) and (4,0)–(8,3),
//! joined by a 1 m doorway in the wall x = 4 spanning y ∈ [1, 2]. `with_box` adds a box-shaped
//! object of a given category and colour.

use super::spec::*;

const WALL_RGBA: [f32; 4] = [0.85, 0.85, 0.8, 1.0];
const FLOOR_RGBA: [f32; 4] = [0.55, 0.45, 0.35, 1.0];

/// An axis-aligned wall segment `wall_<id>` from `a` to `b` between `rooms`.
pub(crate) fn wall(
    id: usize,
    a: [f64; 2],
    b: [f64; 2],
    rooms: [Option<u32>; 2],
    openings: Vec<Opening>,
) -> Wall {
    Wall {
        id: format!("wall_{id:03}"),
        a,
        b,
        rooms,
        openings,
    }
}

fn room(id: u32, x0: f64, x1: f64) -> Room {
    Room {
        id,
        room_type: RoomType::LivingRoom,
        polygon: vec![[x0, 0.0], [x1, 0.0], [x1, 3.0], [x0, 3.0]],
        floor_rgba: FLOOR_RGBA,
        wall_rgba: WALL_RGBA,
    }
}

fn base(id: &str, rooms: Vec<Room>, walls: Vec<Wall>, doors: Vec<Door>, width: f64) -> HouseSpec {
    HouseSpec {
        schema_version: SCHEMA_VERSION,
        id: id.to_string(),
        seed: 0,
        attempt: 0,
        config: HouseConfig::default(),
        room_spec: "fixture".to_string(),
        wall_height_m: 2.6,
        wall_thickness_m: 0.12,
        rooms,
        walls,
        doors,
        objects: Vec::new(),
        lights: vec![
            Light {
                directional: true,
                pos: [width / 2.0, 1.5, 5.0],
                dir: [0.3, 0.2, -1.0],
                diffuse: [0.6, 0.6, 0.6],
                room: None,
            },
            Light {
                directional: false,
                pos: [width / 2.0, 1.5, 2.4],
                dir: [0.0, 0.0, -1.0],
                diffuse: [0.5, 0.5, 0.5],
                room: Some(1),
            },
        ],
        start_pose: Pose {
            x: 1.0,
            y: 1.5,
            yaw_deg: 0.0,
            pitch_deg: 0.0,
        },
    }
}

/// One 4 m × 3 m room, corners (0,0)–(4,3); the start pose is (1, 1.5) facing +x.
pub fn single_room() -> HouseSpec {
    let r = Some(1);
    base(
        "fixture-single-room",
        vec![room(1, 0.0, 4.0)],
        vec![
            wall(0, [0.0, 0.0], [4.0, 0.0], [r, None], vec![]),
            wall(1, [4.0, 0.0], [4.0, 3.0], [r, None], vec![]),
            wall(2, [4.0, 3.0], [0.0, 3.0], [r, None], vec![]),
            wall(3, [0.0, 3.0], [0.0, 0.0], [r, None], vec![]),
        ],
        vec![],
        4.0,
    )
}

/// Two 4 m × 3 m rooms side by side joined by a 1 m doorway at x = 4, y ∈ [1, 2].
pub fn two_rooms() -> HouseSpec {
    let (r1, r2) = (Some(1), Some(2));
    let door = Opening {
        kind: OpeningKind::Frame,
        offset_m: 1.0,
        width_m: 1.0,
        bottom_m: 0.0,
        top_m: 2.1,
    };
    let mut h = base(
        "fixture-two-rooms",
        vec![room(1, 0.0, 4.0), room(2, 4.0, 8.0)],
        vec![
            wall(0, [0.0, 0.0], [4.0, 0.0], [r1, None], vec![]),
            wall(1, [4.0, 0.0], [4.0, 3.0], [r1, r2], vec![door]),
            wall(2, [4.0, 3.0], [0.0, 3.0], [r1, None], vec![]),
            wall(3, [0.0, 3.0], [0.0, 0.0], [r1, None], vec![]),
            wall(4, [4.0, 0.0], [8.0, 0.0], [r2, None], vec![]),
            wall(5, [8.0, 0.0], [8.0, 3.0], [r2, None], vec![]),
            wall(6, [8.0, 3.0], [4.0, 3.0], [r2, None], vec![]),
        ],
        vec![Door {
            id: "door_00".to_string(),
            kind: OpeningKind::Frame,
            wall: "wall_001".to_string(),
            rooms: [r1, r2],
            center: [4.0, 1.5],
            width_m: 1.0,
            parts: vec![],
        }],
        8.0,
    );
    h.rooms[1].room_type = RoomType::Bedroom;
    h
}

/// Adds an axis-aligned box object standing on the floor (or at `z0`), centred at (x, y),
/// with half-extents `half`, colour `rgba`, in room `room`. Returns its id.
#[allow(clippy::too_many_arguments)]
pub fn with_box(
    house: &mut HouseSpec,
    category: &str,
    room: u32,
    x: f64,
    y: f64,
    z0: f64,
    half: [f64; 3],
    rgba: [f32; 4],
) -> String {
    let id = format!("obj_{:04}", house.objects.len());
    let center = [x, y, z0 + half[2]];
    let aabb = Aabb {
        min: [x - half[0], y - half[1], z0],
        max: [x + half[0], y + half[1], z0 + 2.0 * half[2]],
    };
    house.objects.push(ObjectSpec {
        id: id.clone(),
        category: category.to_string(),
        variant: "fixture".to_string(),
        room,
        placement: PlacementKind::Floor,
        parent: None,
        pos: [x, y, z0],
        yaw_deg: 0.0,
        aabb,
        parts: vec![Part {
            shape: Shape::Box { half },
            pos: center,
            quat: [1.0, 0.0, 0.0, 0.0],
            rgba,
            collide: true,
        }],
    });
    id
}
