//! Top-down maps drawn from small hand-made houses: sizes and coordinates, the colour of what
//! each pixel shows (floors, objects, walls and every kind of opening, paths, collisions, the
//! start pose, labels and the legend), degenerate input, and an example for a person to look at.

use super::*;
use crate::house::{
    Aabb, Door, HouseConfig, ObjectSpec, Opening, OpeningKind, PlacementKind, Pose, Room, RoomType,
    Wall, SCHEMA_VERSION,
};

/// Wall thickness of the test houses: 0.125 m makes the bounds exact in binary.
const T: f64 = 0.125;

fn room(id: u32, room_type: RoomType, x0: f64, y0: f64, x1: f64, y1: f64) -> Room {
    Room {
        id,
        room_type,
        polygon: vec![[x0, y0], [x1, y0], [x1, y1], [x0, y1]],
        floor_rgba: [0.8, 0.8, 0.8, 1.0],
        wall_rgba: [0.9, 0.9, 0.9, 1.0],
    }
}

fn wall(id: &str, a: [f64; 2], b: [f64; 2], rooms: [Option<u32>; 2]) -> Wall {
    Wall {
        id: id.to_string(),
        a,
        b,
        rooms,
        openings: Vec::new(),
    }
}

fn opening(kind: OpeningKind, offset_m: f64, width_m: f64) -> Opening {
    let (bottom_m, top_m) = if kind == OpeningKind::Window {
        (0.9, 1.9)
    } else {
        (0.0, 2.1)
    };
    Opening {
        kind,
        offset_m,
        width_m,
        bottom_m,
        top_m,
    }
}

fn object(id: &str, category: &str, min: [f64; 2], max: [f64; 2], h: f64) -> ObjectSpec {
    ObjectSpec {
        id: id.to_string(),
        category: category.to_string(),
        variant: format!("{category}_1"),
        room: 1,
        placement: PlacementKind::Floor,
        parent: None,
        pos: [0.5 * (min[0] + max[0]), 0.5 * (min[1] + max[1]), 0.0],
        yaw_deg: 0.0,
        aabb: Aabb {
            min: [min[0], min[1], 0.0],
            max: [max[0], max[1], h],
        },
        parts: Vec::new(),
    }
}

fn house(rooms: Vec<Room>, walls: Vec<Wall>, objects: Vec<ObjectSpec>) -> HouseSpec {
    HouseSpec {
        schema_version: SCHEMA_VERSION,
        id: "house-test".to_string(),
        seed: 0,
        attempt: 0,
        config: HouseConfig::default(),
        room_spec: "test".to_string(),
        wall_height_m: 2.6,
        wall_thickness_m: T,
        rooms,
        walls,
        doors: Vec::<Door>::new(),
        objects,
        lights: Vec::new(),
        start_pose: Pose {
            x: 3.0,
            y: 2.0,
            yaw_deg: 90.0,
            pitch_deg: 30.0,
        },
    }
}

/// The four walls of the axis-aligned rectangle (x0, y0)–(x1, y1), counter-clockwise from
/// the south wall, with `room` inside.
fn box_walls(prefix: &str, x0: f64, y0: f64, x1: f64, y1: f64, room: u32) -> Vec<Wall> {
    let r = [Some(room), None];
    vec![
        wall(&format!("{prefix}_s"), [x0, y0], [x1, y0], r),
        wall(&format!("{prefix}_e"), [x1, y0], [x1, y1], r),
        wall(&format!("{prefix}_n"), [x1, y1], [x0, y1], r),
        wall(&format!("{prefix}_w"), [x0, y1], [x0, y0], r),
    ]
}

/// A 4 m × 3 m living room with a window in the north wall and a sofa.
fn one_room() -> HouseSpec {
    let mut walls = box_walls("w", 0.0, 0.0, 4.0, 3.0, 1);
    // north wall runs from x = 4 to x = 0: the window spans x = 2.5 .. 1.5
    walls[2]
        .openings
        .push(opening(OpeningKind::Window, 1.5, 1.0));
    let sofa = object("obj_0000", "Sofa", [1.0, 1.0], [2.0, 1.5], 0.8);
    house(
        vec![room(1, RoomType::LivingRoom, 0.0, 0.0, 4.0, 3.0)],
        walls,
        vec![sofa],
    )
}

/// A living room (0..4) and a bedroom (4..7), 3 m deep, joined by a door in the wall
/// x = 4 between y = 1 and y = 2.
fn two_rooms() -> HouseSpec {
    let mut walls = vec![
        wall("s", [0.0, 0.0], [7.0, 0.0], [Some(1), None]),
        wall("e", [7.0, 0.0], [7.0, 3.0], [Some(2), None]),
        wall("n", [7.0, 3.0], [0.0, 3.0], [Some(1), None]),
        wall("w", [0.0, 3.0], [0.0, 0.0], [Some(1), None]),
        wall("mid", [4.0, 0.0], [4.0, 3.0], [Some(1), Some(2)]),
    ];
    walls[4].openings.push(opening(OpeningKind::Door, 1.0, 1.0));
    house(
        vec![
            room(1, RoomType::LivingRoom, 0.0, 0.0, 4.0, 3.0),
            room(2, RoomType::Bedroom, 4.0, 0.0, 7.0, 3.0),
        ],
        walls,
        Vec::new(),
    )
}

fn plain_style() -> TopDownStyle {
    TopDownStyle {
        px_per_m: 40.0,
        margin_px: 20,
        labels: false,
        ..TopDownStyle::default()
    }
}

/// Colour of the pixel containing world point `p`.
fn at(img: &RgbImage, frame: &MapFrame, p: [f64; 2]) -> [u8; 3] {
    let q = frame.world_to_pixel(p);
    img.get_pixel(q[0].floor() as u32, q[1].floor() as u32).0
}

#[test]
fn image_size_follows_bounds_margin_and_scale() {
    // bounds: walls' outer faces, x −0.0625 .. 4.0625 (4.125 m), y −0.0625 .. 3.0625
    let h = one_room();
    let img = render_topdown(&h, &[], &plain_style());
    assert_eq!(img.dimensions(), (165 + 40, 125 + 40));
    let style = TopDownStyle {
        px_per_m: 20.0,
        margin_px: 5,
        ..plain_style()
    };
    // 82.5 and 62.5 px round up
    assert_eq!(
        render_topdown(&h, &[], &style).dimensions(),
        (83 + 10, 63 + 10)
    );
    let frame = MapFrame::new(&h, &style);
    assert_eq!((frame.width_px(), frame.map_height_px()), (93, 73));
    assert_eq!(frame.px_per_m(), 20.0);
}

#[test]
fn world_and_pixel_coordinates_round_trip() {
    let frame = MapFrame::new(&one_room(), &plain_style());
    // the bounds' top-left corner sits at the margin; world +y is image up
    assert_eq!(frame.world_to_pixel([-0.0625, 3.0625]), [20.0, 20.0]);
    assert_eq!(frame.world_to_pixel([0.0, 0.0]), [22.5, 142.5]);
    assert_eq!(frame.world_to_pixel([1.0, 1.0]), [62.5, 102.5]);
    assert_eq!(frame.pixel_to_world([22.5, 142.5]), [0.0, 0.0]);
    for p in [[0.3, 2.9], [-1.7, 5.25], [123.456, -7.0]] {
        let back = frame.pixel_to_world(frame.world_to_pixel(p));
        assert!((back[0] - p[0]).abs() < 1e-9 && (back[1] - p[1]).abs() < 1e-9);
    }
}

#[test]
fn floors_objects_and_walls_have_their_colours() {
    let h = one_room();
    let style = plain_style();
    let c = &style.colours;
    let frame = MapFrame::new(&h, &style);
    let img = render_topdown(&h, &[], &style);
    assert_eq!(at(&img, &frame, [1.5, 1.25]), category_colour("Sofa"));
    // the sofa's rim is a darker shade of its colour
    assert_eq!(
        at(&img, &frame, [1.01, 1.25]),
        raster::shade(category_colour("Sofa"), 0.65)
    );
    assert_eq!(at(&img, &frame, [3.5, 0.5]), c.room(RoomType::LivingRoom));
    assert_eq!(at(&img, &frame, [0.5, 2.5]), c.room(RoomType::LivingRoom));
    // wall centre lines and faces, corners included
    for p in [
        [4.0, 1.0],
        [4.05, 1.0],
        [3.95, 1.0],
        [0.0, 0.0],
        [4.05, 3.05],
        [2.0, 0.0],
    ] {
        assert_eq!(at(&img, &frame, p), c.wall, "at {p:?}");
    }
    assert_eq!(at(&img, &frame, [3.9, 1.0]), c.room(RoomType::LivingRoom));
    assert_eq!(at(&img, &frame, [4.1, 1.0]), c.background);
    // the window is a light-blue bar inside the wall, whose faces stay dark
    assert_eq!(at(&img, &frame, [2.0, 3.0]), c.window);
    assert_eq!(at(&img, &frame, [2.0, 3.055]), c.wall);
    assert_eq!(at(&img, &frame, [1.3, 3.0]), c.wall);
    assert_eq!(at(&img, &frame, [2.7, 3.0]), c.wall);
}

#[test]
fn door_opening_is_a_gap_with_a_leaf() {
    let h = two_rooms();
    let style = plain_style();
    let c = &style.colours;
    let frame = MapFrame::new(&h, &style);
    let img = render_topdown(&h, &[], &style);
    let tints = [c.room(RoomType::LivingRoom), c.room(RoomType::Bedroom)];
    for y in [1.2, 1.5, 1.8] {
        for x in [3.97, 4.0, 4.03] {
            let px = at(&img, &frame, [x, y]);
            assert!(tints.contains(&px), "door gap at ({x}, {y}) is {px:?}");
        }
    }
    for y in [0.5, 0.95, 2.05, 2.5] {
        assert_eq!(at(&img, &frame, [4.0, y]), c.wall, "wall at y = {y}");
    }
    // hinge at (4, 1); the wall runs +y, so its left normal is −x, into room 1 (which is
    // listed first): the leaf lies along y = 1 from x = 4 to x = 3, the arc ends at (4, 2)
    assert_eq!(at(&img, &frame, [3.5, 1.0]), c.door);
    assert_eq!(at(&img, &frame, [4.5, 1.0]), c.room(RoomType::Bedroom));
    let r = std::f64::consts::FRAC_1_SQRT_2;
    assert_eq!(at(&img, &frame, [4.0 - r, 1.0 + r]), c.door);
    assert_eq!(at(&img, &frame, [4.5, 1.5]), c.room(RoomType::Bedroom));
}

#[test]
fn frames_open_walls_and_the_exterior_door_are_drawn_in_the_gap() {
    let mut h = one_room();
    // south wall (x 0 → 4): frame at x 0.5..1.5, open at x 2..3; west wall (y 3 → 0):
    // exterior door at y 2..1
    h.walls[0].openings = vec![
        opening(OpeningKind::Frame, 0.5, 1.0),
        opening(OpeningKind::Open, 2.0, 1.0),
    ];
    h.walls[3].openings = vec![opening(OpeningKind::ExteriorDoor, 1.0, 1.0)];
    let style = plain_style();
    let c = &style.colours;
    let frame = MapFrame::new(&h, &style);
    let img = render_topdown(&h, &[], &style);
    let floor = c.room(RoomType::LivingRoom);
    assert_eq!(at(&img, &frame, [1.0, 0.03]), floor);
    assert_eq!(at(&img, &frame, [1.0, -0.03]), c.background);
    assert_eq!(at(&img, &frame, [0.52, 0.0]), c.frame);
    assert_eq!(at(&img, &frame, [1.48, 0.0]), c.frame);
    assert_eq!(at(&img, &frame, [1.7, 0.0]), c.wall);
    // dots every 6 px (0.15 m) centred in the gap: one at x = 2.5
    assert_eq!(at(&img, &frame, [2.5, 0.0]), c.open_wall);
    assert_eq!(at(&img, &frame, [2.575, 0.02]), floor);
    assert_eq!(at(&img, &frame, [0.0, 1.5]), c.exterior_door);
    assert_eq!(at(&img, &frame, [0.0, 0.5]), c.wall);
}

#[test]
fn trajectory_colours_its_path_and_marks_collisions() {
    let h = one_room();
    let style = plain_style();
    let c = &style.colours;
    let frame = MapFrame::new(&h, &style);
    let blue = [0, 0, 255];
    let poses = (0..=12)
        .map(|i| [0.5 + 0.25 * f64::from(i), 2.5, 0.0])
        .collect();
    let t = Trajectory {
        label: "ours".to_string(),
        colour: Some(blue),
        poses,
        collisions: vec![[3.0, 0.7]],
    };
    let img = render_topdown(&h, std::slice::from_ref(&t), &style);
    for x in [0.6, 1.0, 1.37, 2.11, 3.4] {
        assert_eq!(at(&img, &frame, [x, 2.5]), blue, "path at x = {x}");
    }
    assert_eq!(at(&img, &frame, [2.0, 2.2]), c.room(RoomType::LivingRoom));
    // the arrowhead reaches 8 px (0.2 m) past the last pose, along yaw 0
    assert_eq!(at(&img, &frame, [3.65, 2.5]), blue);
    assert_ne!(at(&img, &frame, [3.75, 2.5]), blue);
    // the cross is centred on pixel (142, 114): both diagonals red, the axes not
    let q = frame.world_to_pixel([3.0, 0.7]);
    assert_eq!(q, [142.5, 114.5]);
    let px = |dx: i32, dy: i32| img.get_pixel((142 + dx) as u32, (114 + dy) as u32).0;
    for (dx, dy) in [(0, 0), (3, 3), (-3, -3), (3, -3), (-3, 3)] {
        assert_eq!(px(dx, dy), c.collision, "cross at {dx},{dy}");
    }
    for (dx, dy) in [(5, 0), (0, 5), (-5, 0), (0, -5)] {
        assert_eq!(
            px(dx, dy),
            c.room(RoomType::LivingRoom),
            "beside at {dx},{dy}"
        );
    }
    // the legend below the map shows the label and the collision mark
    assert!(img.height() > frame.map_height_px());
    let below = |colour: [u8; 3]| {
        img.enumerate_pixels()
            .filter(|(_, y, p)| *y >= frame.map_height_px() && p.0 == colour)
            .count()
    };
    assert!(below(c.text) > 0);
    assert!(below(blue) > 0);
    assert!(below(c.collision) > 0);
}

#[test]
fn several_trajectories_get_distinct_colours() {
    let h = one_room();
    let style = plain_style();
    let frame = MapFrame::new(&h, &style);
    let line = |y: f64| Trajectory {
        label: format!("y = {y}"),
        poses: vec![[0.5, y, 0.0], [3.5, y, 0.0]],
        ..Trajectory::default()
    };
    let img = render_topdown(&h, &[line(0.5), line(2.5)], &style);
    assert_ne!(trajectory_colour(0), trajectory_colour(1));
    assert_eq!(at(&img, &frame, [2.0, 0.5]), trajectory_colour(0));
    assert_eq!(at(&img, &frame, [2.0, 2.5]), trajectory_colour(1));
}

#[test]
fn label_scale_zero_hides_labels_and_legend_and_mark_scale_grows_marks() {
    let h = one_room();
    let t = Trajectory {
        label: "ours".to_string(),
        poses: vec![[0.5, 2.5, 0.0], [3.5, 2.5, 0.0]],
        collisions: vec![[3.0, 0.7]],
        ..Trajectory::default()
    };
    let style = TopDownStyle {
        labels: true,
        label_scale: 0,
        mark_scale: 2.0,
        ..plain_style()
    };
    let frame = MapFrame::new(&h, &style);
    let img = render_topdown(&h, std::slice::from_ref(&t), &style);
    assert_eq!(img.height(), frame.map_height_px());
    assert!(!img.pixels().any(|p| p.0 == style.colours.text));
    // the cross at pixel (142, 114) now reaches 6 px along each diagonal
    let red = style.colours.collision;
    assert_eq!(img.get_pixel(142 + 6, 114 + 6).0, red);
    assert_eq!(img.get_pixel(142 - 6, 114 + 6).0, red);
    let thin = render_topdown(&h, std::slice::from_ref(&t), &plain_style());
    assert_ne!(thin.get_pixel(142 + 6, 114 + 6).0, red);
}

#[test]
fn start_pose_arrow_points_along_its_heading() {
    let h = one_room(); // start at (3, 2) facing +y
    let style = plain_style();
    let frame = MapFrame::new(&h, &style);
    let img = render_topdown(&h, &[], &style);
    let green = style.colours.start;
    assert_eq!(at(&img, &frame, [3.0, 2.1]), green);
    assert_eq!(at(&img, &frame, [3.0, 2.3]), green);
    // the ring of the robot's radius (0.18 m) surrounds the centre
    assert_eq!(at(&img, &frame, [3.18, 2.0]), green);
    assert_eq!(at(&img, &frame, [3.0, 1.82]), green);
    assert_ne!(at(&img, &frame, [3.0, 1.7]), green);
    assert_ne!(at(&img, &frame, [3.0, 1.95]), green);
}

#[test]
fn small_objects_stay_visible_on_large_ones_and_targets_are_framed() {
    let mut h = one_room();
    h.objects = vec![
        object("obj_0001", "Mug", [1.4, 1.1], [1.5, 1.2], 0.9),
        object("obj_0000", "DiningTable", [0.5, 0.5], [2.5, 1.5], 0.75),
    ];
    assert_ne!(category_colour("Mug"), category_colour("DiningTable"));
    let style = TopDownStyle {
        targets: vec!["Mug".to_string()],
        ..plain_style()
    };
    let frame = MapFrame::new(&h, &style);
    let img = render_topdown(&h, &[], &style);
    assert_eq!(at(&img, &frame, [1.45, 1.15]), category_colour("Mug"));
    assert_eq!(at(&img, &frame, [2.0, 1.0]), category_colour("DiningTable"));
    // a 2-px frame just outside the mug's footprint
    assert_eq!(
        at(&img, &frame, [1.45, 1.2 + 1.5 / 40.0]),
        style.colours.target
    );
    assert_eq!(
        at(&img, &frame, [1.4 - 1.5 / 40.0, 1.15]),
        style.colours.target
    );
    assert_eq!(
        at(&img, &frame, [1.45, 1.2 + 3.5 / 40.0]),
        category_colour("DiningTable")
    );
}

#[test]
fn labels_are_placed_abbreviated_and_kept_apart() {
    let mut h = one_room();
    h.objects = vec![
        object("obj_0000", "Bed", [0.5, 0.5], [2.5, 2.5], 0.5),
        object("obj_0001", "AlarmClock", [1.45, 1.45], [1.55, 1.55], 0.6),
        object("obj_0002", "Television", [3.0, 2.0], [3.2, 2.1], 1.2),
        object("obj_0003", "Pillow", [0.6, 1.4], [0.8, 1.6], 0.6),
    ];
    let style = TopDownStyle {
        labels: true,
        targets: vec!["obj_0002".to_string()],
        ..plain_style()
    };
    let frame = MapFrame::new(&h, &style);
    let objects = objects_by_size(&h);
    let labels = place_labels(&frame, &objects, &style);
    let texts: Vec<(&str, bool)> = labels.iter().map(|l| (l.text.as_str(), l.target)).collect();
    // target first; the clock's label would sit on the bed's, so it is skipped; the pillow
    // is far enough left; "Television" (10 chars) is cut to 7 and a stop
    assert_eq!(
        texts,
        [("Televis.", true), ("Bed", false), ("Pillow", false)]
    );
    // "Bed" is centred on the bed: 17 px wide, cap height centred on (82.5, 82.5)
    let bed = &labels[1];
    assert_eq!((bed.x, bed.y), (74, 79));
    let img = render_topdown(&h, &[], &style);
    let ink = |x0: u32, y0: u32, x1: u32, y1: u32, c: [u8; 3]| {
        (y0..y1)
            .flat_map(|y| (x0..x1).map(move |x| (x, y)))
            .filter(|&(x, y)| img.get_pixel(x, y).0 == c)
            .count()
    };
    assert!(ink(74, 79, 91, 88, style.colours.text) > 10);
    assert!(ink(0, 0, img.width(), img.height(), style.colours.target) > 10);
}

#[test]
fn degenerate_inputs_neither_panic_nor_explode() {
    // nothing at all: a 1 m frame at the origin
    let mut empty = house(Vec::new(), Vec::new(), Vec::new());
    empty.start_pose.x = f64::NAN;
    let img = render_topdown(&empty, &[], &plain_style());
    assert_eq!(img.dimensions(), (80, 80));
    // absurd scale and coordinates: clamped to MAX_SIDE_PX
    let mut h = two_rooms();
    h.walls
        .push(wall("far", [0.0, 0.0], [1e7, 0.0], [None, None]));
    h.walls[0]
        .openings
        .push(opening(OpeningKind::Door, f64::NAN, 1.0));
    h.objects.push(object(
        "obj_0009",
        "Ghost",
        [f64::NAN, 0.0],
        [1.0, f64::INFINITY],
        1.0,
    ));
    let style = TopDownStyle {
        px_per_m: f64::INFINITY,
        margin_px: u32::MAX,
        ..plain_style()
    };
    let frame = MapFrame::new(&h, &style);
    assert!(frame.width_px() <= MAX_SIDE_PX);
    assert_eq!(frame.map_height_px(), 1 + 2 * (MAX_SIDE_PX / 4));
    let t = Trajectory {
        poses: vec![
            [f64::NAN, 0.0, 0.0],
            [1.0, 1.0, f64::NAN],
            [1e300, -1e300, 0.0],
        ],
        collisions: vec![[f64::INFINITY, 0.0]],
        ..Trajectory::default()
    };
    let img = render_topdown(&h, &[t], &style);
    assert_eq!(img.width(), frame.width_px());
    // a tiny scale is clamped up to PX_PER_M_RANGE[0]
    let tiny = TopDownStyle {
        px_per_m: 1e-9,
        ..plain_style()
    };
    assert_eq!(
        MapFrame::new(&one_room(), &tiny).px_per_m(),
        PX_PER_M_RANGE[0]
    );
}

/// Poses every 0.25 m along straight legs between waypoints, heading along each leg.
fn walk(waypoints: &[[f64; 2]]) -> Vec<[f64; 3]> {
    let mut poses = Vec::new();
    for leg in waypoints.windows(2) {
        let (a, b) = (leg[0], leg[1]);
        let (dx, dy) = (b[0] - a[0], b[1] - a[1]);
        let steps = (dx.hypot(dy) / 0.25).ceil().max(1.0) as usize;
        for i in 0..steps {
            let t = i as f64 / steps as f64;
            poses.push([a[0] + t * dx, a[1] + t * dy, dy.atan2(dx)]);
        }
    }
    if let (Some(&end), Some(last)) = (waypoints.last(), poses.last().copied()) {
        poses.push([end[0], end[1], last[2]]);
    }
    poses
}

/// A 10 m × 8 m four-room house with every kind of opening and a furnished room of each
/// type.
fn example_house() -> HouseSpec {
    use OpeningKind::*;
    let l = |id, t, pts: &[[f64; 2]]| Room {
        polygon: pts.to_vec(),
        ..room(id, t, 0.0, 0.0, 1.0, 1.0)
    };
    let rooms = vec![
        l(
            1,
            RoomType::LivingRoom,
            &[
                [0.0, 0.0],
                [6.0, 0.0],
                [6.0, 5.0],
                [3.0, 5.0],
                [3.0, 4.0],
                [0.0, 4.0],
            ],
        ),
        l(
            2,
            RoomType::Kitchen,
            &[
                [0.0, 4.0],
                [3.0, 4.0],
                [3.0, 5.0],
                [6.0, 5.0],
                [6.0, 8.0],
                [0.0, 8.0],
            ],
        ),
        room(3, RoomType::Bedroom, 6.0, 0.0, 10.0, 5.0),
        room(4, RoomType::Bathroom, 6.0, 5.0, 10.0, 8.0),
    ];
    let w = |id: &str, a, b, r0, r1: Option<u32>, openings: &[(OpeningKind, f64, f64)]| Wall {
        openings: openings
            .iter()
            .map(|&(k, o, wd)| opening(k, o, wd))
            .collect(),
        ..wall(id, a, b, [Some(r0), r1])
    };
    let walls = vec![
        w(
            "wall_000",
            [0.0, 0.0],
            [6.0, 0.0],
            1,
            None,
            &[(ExteriorDoor, 2.5, 1.0), (Window, 4.2, 1.2)],
        ),
        w(
            "wall_001",
            [6.0, 0.0],
            [10.0, 0.0],
            3,
            None,
            &[(Window, 1.4, 1.2)],
        ),
        w(
            "wall_002",
            [10.0, 0.0],
            [10.0, 5.0],
            3,
            None,
            &[(Window, 1.8, 1.2)],
        ),
        w(
            "wall_003",
            [10.0, 5.0],
            [10.0, 8.0],
            4,
            None,
            &[(Window, 1.0, 0.8)],
        ),
        w("wall_004", [10.0, 8.0], [6.0, 8.0], 4, None, &[]),
        w(
            "wall_005",
            [6.0, 8.0],
            [0.0, 8.0],
            2,
            None,
            &[(Window, 2.0, 1.5)],
        ),
        w("wall_006", [0.0, 8.0], [0.0, 4.0], 2, None, &[]),
        w(
            "wall_007",
            [0.0, 4.0],
            [0.0, 0.0],
            1,
            None,
            &[(Window, 1.2, 1.5)],
        ),
        w(
            "wall_008",
            [0.0, 4.0],
            [3.0, 4.0],
            1,
            Some(2),
            &[(Open, 0.0, 3.0)],
        ),
        w("wall_009", [3.0, 4.0], [3.0, 5.0], 1, Some(2), &[]),
        w(
            "wall_010",
            [3.0, 5.0],
            [6.0, 5.0],
            1,
            Some(2),
            &[(Frame, 1.0, 1.0)],
        ),
        w(
            "wall_011",
            [6.0, 0.0],
            [6.0, 5.0],
            1,
            Some(3),
            &[(Door, 3.0, 1.0)],
        ),
        w(
            "wall_012",
            [6.0, 5.0],
            [10.0, 5.0],
            3,
            Some(4),
            &[(Door, 0.5, 0.9)],
        ),
        w("wall_013", [6.0, 5.0], [6.0, 8.0], 2, Some(4), &[]),
    ];
    let items: &[(&str, [f64; 2], [f64; 2], f64)] = &[
        ("Sofa", [0.3, 0.3], [2.3, 1.2], 0.8),
        ("CoffeeTable", [0.8, 1.6], [1.8, 2.2], 0.45),
        ("RemoteControl", [1.05, 1.8], [1.25, 1.86], 0.5),
        ("Book", [1.5, 1.75], [1.7, 1.95], 0.5),
        ("TVStand", [4.3, 3.5], [5.7, 3.95], 0.5),
        ("Television", [4.5, 3.62], [5.5, 3.78], 1.2),
        ("ArmChair", [4.8, 0.4], [5.7, 1.3], 0.9),
        ("FloorLamp", [0.3, 3.4], [0.6, 3.7], 1.6),
        ("HousePlant", [5.5, 4.4], [5.8, 4.7], 0.9),
        ("Fridge", [0.1, 7.1], [0.9, 7.9], 1.8),
        ("CounterTop", [1.0, 7.3], [4.0, 7.9], 0.9),
        ("Sink", [2.0, 7.4], [2.6, 7.8], 0.95),
        ("Toaster", [3.2, 7.5], [3.5, 7.75], 1.1),
        ("Stove", [4.1, 7.3], [4.9, 7.9], 0.9),
        ("DiningTable", [1.2, 5.2], [2.8, 6.4], 0.75),
        ("Chair", [1.45, 4.7], [1.95, 5.15], 0.9),
        ("Chair", [2.05, 4.7], [2.55, 5.15], 0.9),
        ("Chair", [1.45, 6.45], [1.95, 6.9], 0.9),
        ("Chair", [2.05, 6.45], [2.55, 6.9], 0.9),
        ("Mug", [1.5, 5.6], [1.6, 5.7], 0.85),
        ("Apple", [2.3, 6.0], [2.4, 6.1], 0.85),
        ("Bed", [7.5, 0.2], [9.5, 2.4], 0.6),
        ("Pillow", [7.7, 1.95], [8.4, 2.3], 0.7),
        ("Pillow", [8.6, 1.95], [9.3, 2.3], 0.7),
        ("Desk", [9.3, 3.0], [9.9, 4.6], 0.75),
        ("Chair", [8.75, 3.55], [9.25, 4.05], 0.9),
        ("Laptop", [9.4, 3.6], [9.8, 3.95], 0.8),
        ("Dresser", [6.2, 0.2], [7.3, 0.7], 0.9),
        ("AlarmClock", [6.5, 0.35], [6.65, 0.5], 1.0),
        ("Toilet", [9.4, 7.2], [9.9, 7.9], 0.8),
        ("Bathtub", [6.2, 6.8], [7.9, 7.8], 0.6),
        ("SinkBasin", [8.3, 7.4], [9.0, 7.9], 0.9),
        ("SoapBottle", [8.5, 7.6], [8.6, 7.7], 1.0),
    ];
    let objects = items
        .iter()
        .enumerate()
        .map(|(i, &(c, a, b, h))| object(&format!("obj_{i:04}"), c, a, b, h))
        .collect();
    let mut h = house(rooms, walls, objects);
    h.start_pose = Pose {
        x: 2.0,
        y: 3.0,
        yaw_deg: 0.0,
        pitch_deg: 30.0,
    };
    h
}

#[test]
#[ignore = "writes /tmp/topdown_example.png for a person to look at"]
fn example_map_png() {
    let h = example_house();
    let overlays = [
        Trajectory {
            label: "w = [0.1, 0.6, 0.3] (safe)".to_string(),
            colour: None,
            poses: walk(&[[2.0, 3.0], [2.7, 3.4], [2.7, 4.5], [2.1, 4.55]]),
            collisions: Vec::new(),
        },
        Trajectory {
            label: "w = [0.8, 0.1, 0.1] (fast)".to_string(),
            colour: None,
            poses: walk(&[[2.0, 3.0], [4.0, 3.3], [6.6, 3.5], [8.4, 3.2]]),
            collisions: vec![[4.25, 3.4], [8.7, 3.3]],
        },
    ];
    let style = TopDownStyle {
        targets: vec!["Mug".to_string(), "AlarmClock".to_string()],
        room_legend: true,
        ..TopDownStyle::default()
    };
    let img = render_topdown(&h, &overlays, &style);
    crate::io::write_png(
        std::path::Path::new("/tmp/topdown_example.png"),
        img.as_raw(),
        img.width(),
        img.height(),
    )
    .unwrap();
    let big = TopDownStyle {
        px_per_m: 80.0,
        label_scale: 2,
        mark_scale: 2.0,
        ..style
    };
    let img = render_topdown(&h, &overlays, &big);
    crate::io::write_png(
        std::path::Path::new("/tmp/topdown_example_80.png"),
        img.as_raw(),
        img.width(),
        img.height(),
    )
    .unwrap();
}

/// A 15 m × 15 m house: 3 × 3 rooms of 5 m, doors between neighbours, 12 objects a room.
fn typical_house() -> HouseSpec {
    let mut rooms = Vec::new();
    let mut walls = Vec::new();
    let mut objects = Vec::new();
    for j in 0..3u32 {
        for i in 0..3u32 {
            let id = 1 + i + 3 * j;
            let (x0, y0) = (5.0 * f64::from(i), 5.0 * f64::from(j));
            rooms.push(room(
                id,
                RoomType::ALL[(id % 4) as usize],
                x0,
                y0,
                x0 + 5.0,
                y0 + 5.0,
            ));
            let door = vec![opening(OpeningKind::Door, 2.0, 1.0)];
            let mut east = wall(
                &format!("e{id}"),
                [x0 + 5.0, y0],
                [x0 + 5.0, y0 + 5.0],
                [Some(id), None],
            );
            let mut north = wall(
                &format!("n{id}"),
                [x0 + 5.0, y0 + 5.0],
                [x0, y0 + 5.0],
                [Some(id), None],
            );
            if i < 2 {
                east.openings = door.clone();
            }
            if j < 2 {
                north.openings = door;
            } else {
                north.openings = vec![opening(OpeningKind::Window, 1.5, 2.0)];
            }
            walls.extend([east, north]);
            for k in 0..12 {
                let (ox, oy) = (
                    x0 + 0.5 + 1.3 * f64::from(k % 3),
                    y0 + 0.4 + 1.1 * f64::from(k / 3),
                );
                let size = 0.2 + 0.1 * f64::from(k % 5);
                objects.push(object(
                    &format!("obj_{id}_{k}"),
                    ["Chair", "Table", "Mug", "Lamp", "Shelf", "Plant"][k as usize % 6],
                    [ox, oy],
                    [ox + size, oy + size],
                    1.0,
                ));
            }
        }
    }
    walls.push(wall("s", [0.0, 0.0], [15.0, 0.0], [Some(1), None]));
    walls.push(wall("w", [0.0, 15.0], [0.0, 0.0], [Some(1), None]));
    house(rooms, walls, objects)
}

#[test]
#[ignore = "timing figure, printed; run in release mode"]
fn typical_house_render_time() {
    let h = typical_house();
    let t = Trajectory {
        label: "path".to_string(),
        poses: walk(&[[1.0, 1.0], [14.0, 1.0], [14.0, 14.0], [1.0, 14.0]]),
        collisions: vec![[7.0, 1.0]],
        ..Trajectory::default()
    };
    let style = TopDownStyle::default();
    let runs = 50;
    let start = std::time::Instant::now();
    let mut size = (0, 0);
    for _ in 0..runs {
        size = render_topdown(&h, std::slice::from_ref(&t), &style).dimensions();
    }
    let ms = start.elapsed().as_secs_f64() * 1e3 / f64::from(runs);
    eprintln!(
        "15 m × 15 m house, {} objects, {size:?} px: {ms:.2} ms a render",
        h.objects.len()
    );
}
