//! Hand-made tiny houses for unit tests (compiled only for tests): a 4 × 3 m room and two such
//! rooms joined by a 1 m door, with 0.12 m walls and the default 0.18 m robot.

use super::spec::{
    Aabb, Door, HouseConfig, HouseSpec, ObjectSpec, Opening, OpeningKind, Part, PlacementKind,
    Pose, Room, RoomType, Shape, Wall, SCHEMA_VERSION,
};

/// A colliding axis-aligned box part with centre `pos` and half-extents `half`.
pub fn boxed(pos: [f64; 3], half: [f64; 3]) -> Part {
    Part {
        shape: Shape::Box { half },
        pos,
        quat: [1.0, 0.0, 0.0, 0.0],
        rgba: [0.5, 0.5, 0.5, 1.0],
        collide: true,
    }
}

/// A floor object in room 1 made of `parts`, with its AABB filled in.
pub fn object(id: &str, category: &str, parts: Vec<Part>) -> ObjectSpec {
    let aabb = super::geometry::parts_aabb(&parts).unwrap_or(Aabb {
        min: [0.0; 3],
        max: [0.0; 3],
    });
    ObjectSpec {
        id: id.into(),
        category: category.into(),
        variant: "test".into(),
        room: 1,
        placement: PlacementKind::Floor,
        parent: None,
        pos: [
            0.5 * (aabb.min[0] + aabb.max[0]),
            0.5 * (aabb.min[1] + aabb.max[1]),
            aabb.min[2],
        ],
        yaw_deg: 0.0,
        aabb,
        parts,
    }
}

use super::fixture::wall;

fn room(id: u32, room_type: RoomType, x0: f64) -> Room {
    Room {
        id,
        room_type,
        polygon: vec![[x0, 0.0], [x0 + 4.0, 0.0], [x0 + 4.0, 3.0], [x0, 3.0]],
        floor_rgba: [0.6, 0.5, 0.4, 1.0],
        wall_rgba: [0.9, 0.9, 0.85, 1.0],
    }
}

fn house(rooms: Vec<Room>, walls: Vec<Wall>, doors: Vec<Door>) -> HouseSpec {
    HouseSpec {
        schema_version: SCHEMA_VERSION,
        id: "fixture".into(),
        seed: 0,
        attempt: 0,
        config: HouseConfig::default(),
        room_spec: "fixture".into(),
        wall_height_m: 2.6,
        wall_thickness_m: 0.12,
        rooms,
        walls,
        doors,
        objects: vec![],
        lights: vec![],
        start_pose: Pose {
            x: 2.0,
            y: 1.5,
            yaw_deg: 0.0,
            pitch_deg: 30.0,
        },
    }
}

/// One 4 × 3 m living room, corners (0, 0) and (4, 3), start at (2, 1.5).
pub fn one_room() -> HouseSpec {
    house(
        vec![room(1, RoomType::LivingRoom, 0.0)],
        vec![
            wall(0, [0.0, 0.0], [4.0, 0.0], [None, Some(1)], vec![]),
            wall(1, [0.0, 3.0], [4.0, 3.0], [Some(1), None], vec![]),
            wall(2, [0.0, 0.0], [0.0, 3.0], [None, Some(1)], vec![]),
            wall(3, [4.0, 0.0], [4.0, 3.0], [Some(1), None], vec![]),
        ],
        vec![],
    )
}

/// Rooms 1 (x 0..4) and 2 (x 4..8), both 3 m deep, joined at x = 4 by a door whose passage is
/// y 1.0..2.0 between two 0.05 m jambs (0.16 m deep) under a header at 2.1..2.15 m.
pub fn two_rooms() -> HouseSpec {
    let hole = Opening {
        kind: OpeningKind::Door,
        offset_m: 0.95,
        width_m: 1.1,
        bottom_m: 0.0,
        top_m: 2.15,
    };
    let door = Door {
        id: "door_00".into(),
        kind: OpeningKind::Door,
        wall: "wall_005".into(),
        rooms: [Some(1), Some(2)],
        center: [4.0, 1.5],
        width_m: 1.0,
        parts: vec![
            boxed([4.0, 0.975, 1.05], [0.08, 0.025, 1.05]),
            boxed([4.0, 2.025, 1.05], [0.08, 0.025, 1.05]),
            boxed([4.0, 1.5, 2.125], [0.08, 0.55, 0.025]),
        ],
    };
    house(
        vec![
            room(1, RoomType::LivingRoom, 0.0),
            room(2, RoomType::Kitchen, 4.0),
        ],
        vec![
            wall(0, [0.0, 0.0], [4.0, 0.0], [None, Some(1)], vec![]),
            wall(1, [4.0, 0.0], [8.0, 0.0], [None, Some(2)], vec![]),
            wall(2, [0.0, 3.0], [4.0, 3.0], [Some(1), None], vec![]),
            wall(3, [4.0, 3.0], [8.0, 3.0], [Some(2), None], vec![]),
            wall(4, [0.0, 0.0], [0.0, 3.0], [None, Some(1)], vec![]),
            wall(5, [4.0, 0.0], [4.0, 3.0], [Some(1), Some(2)], vec![hole]),
            wall(6, [8.0, 0.0], [8.0, 3.0], [Some(2), None], vec![]),
        ],
        vec![door],
    )
}
