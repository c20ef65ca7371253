//! Top-down maps of a [`HouseSpec`]: a pure-Rust raster image, no GPU, with optional trajectory
//! overlays (for evaluation plots and trajectory videos).
//!
//! What is drawn, bottom to top: room floors tinted by room type; objects as their world AABB
//! footprint, coloured by a stable per-category colour, larger ones first so that small objects
//! on surfaces stay visible, targets framed; walls as thick dark bands with their openings
//! (doors with a leaf and swing arc, frames with jambs, open walls as a dotted line, windows as
//! a light-blue bar, the exterior door as a closed bar); the start pose as a ring with an arrow;
//! trajectories as polylines with pose markers, an arrowhead at the end and red crosses at
//! collisions; object labels; and, below the map, a legend of trajectories (and optionally room
//! types).
//!
//! The image's y axis points down while the world's points up: world +y is image up. The
//! mapping between the two is [`MapFrame`], which depends only on the house and the style, so
//! every frame of a trajectory video over one house has the same geometry.

use image::{Rgb, RgbImage};

use super::font;
use super::raster::{self, Px};
use crate::house::{HouseSpec, ObjectSpec, OpeningKind, RoomType, Wall};

/// Default scale in pixels per metre.
pub const DEFAULT_PX_PER_M: f64 = 40.0;
/// Smallest and largest scale accepted, in pixels per metre; others are clamped.
pub const PX_PER_M_RANGE: [f64; 2] = [1.0, 1000.0];
/// Largest image side in pixels (map part); a house that would be larger at the requested
/// scale is drawn at the largest scale that fits.
pub const MAX_SIDE_PX: u32 = 8192;

/// A path drawn over the map.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Trajectory {
    /// Name shown in the legend.
    pub label: String,
    /// Line colour; `None` picks [`trajectory_colour`] of the overlay's index.
    pub colour: Option<[u8; 3]>,
    /// Poses in order: x (m), y (m), yaw (radians, 0 = +x, counter-clockwise). Poses with a
    /// non-finite x or y are skipped.
    pub poses: Vec<[f64; 3]>,
    /// Points (x, y in m) where the robot collided, drawn as red crosses.
    pub collisions: Vec<[f64; 2]>,
}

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
        let index = RoomType::ALL
            .iter()
            .position(|&t| t == room_type)
            .unwrap_or(0);
        self.rooms[index]
    }
}

/// How a map is drawn.
#[derive(Debug, Clone, PartialEq)]
pub struct TopDownStyle {
    /// Scale in pixels per metre. Default [`DEFAULT_PX_PER_M`] (40). Values outside
    /// [`PX_PER_M_RANGE`] are clamped and non-finite ones replaced by the default.
    pub px_per_m: f64,
    /// Empty border around the house, in pixels (at most a quarter of [`MAX_SIDE_PX`]).
    /// Default 24.
    pub margin_px: u32,
    /// Whether objects get category labels. Default true.
    pub labels: bool,
    /// Font scale of labels and legend (1 = 5 × 7-pixel capitals; 0 hides all text).
    /// Default 1.
    pub label_scale: u32,
    /// Whether the legend lists the room types present, besides the trajectories. Default
    /// false.
    pub room_legend: bool,
    /// Object categories or object ids to mark as targets (framed, always labelled). Default
    /// empty.
    pub targets: Vec<String>,
    /// Colours.
    pub colours: TopDownColours,
}

impl Default for TopDownStyle {
    fn default() -> Self {
        TopDownStyle {
            px_per_m: DEFAULT_PX_PER_M,
            margin_px: 24,
            labels: true,
            label_scale: 1,
            room_legend: false,
            targets: Vec::new(),
            colours: TopDownColours::default(),
        }
    }
}

/// The mapping between world x–y (m) and pixel coordinates of a map, and the map's size.
///
/// Pixel coordinates are continuous: pixel `(i, j)` covers `[i, i + 1) × [j, j + 1)`, x to the
/// right, y down. The house's bounds (rooms, walls with their thickness, objects, start pose)
/// plus the margin make up the map; a legend, when there is one, lies below it.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MapFrame {
    /// World x at the left edge of the house bounds.
    min_x: f64,
    /// World y at the top edge of the house bounds.
    max_y: f64,
    /// Scale actually used.
    px_per_m: f64,
    /// Margin actually used.
    margin_px: u32,
    /// Image width.
    width_px: u32,
    /// Height of the map part of the image (without the legend).
    map_height_px: u32,
}

impl MapFrame {
    /// The frame for drawing `house` with `style`: image width `ceil(w · s) + 2 · margin` and map
    /// height `ceil(h · s) + 2 · margin` for house bounds `w × h` metres at scale `s` (at least
    /// one pixel of map). A house without any finite coordinate gets a 1 m × 1 m frame at the
    /// origin.
    pub fn new(house: &HouseSpec, style: &TopDownStyle) -> MapFrame {
        let [min_x, min_y, max_x, max_y] = house_bounds(house).unwrap_or([0.0, 0.0, 1.0, 1.0]);
        let margin_px = style.margin_px.min(MAX_SIDE_PX / 4);
        let requested = if style.px_per_m.is_finite() {
            style.px_per_m.clamp(PX_PER_M_RANGE[0], PX_PER_M_RANGE[1])
        } else {
            DEFAULT_PX_PER_M
        };
        let (w_m, h_m) = (max_x - min_x, max_y - min_y);
        let room = f64::from(MAX_SIDE_PX - 2 * margin_px);
        let px_per_m = requested.min(room / w_m.max(h_m).max(f64::MIN_POSITIVE));
        let side = |m: f64| ((m * px_per_m).ceil().clamp(1.0, room) as u32) + 2 * margin_px;
        MapFrame {
            min_x,
            max_y,
            px_per_m,
            margin_px,
            width_px: side(w_m),
            map_height_px: side(h_m),
        }
    }

    /// Continuous pixel coordinates of world point (x, y) in metres.
    pub fn world_to_pixel(&self, p: [f64; 2]) -> [f64; 2] {
        let m = f64::from(self.margin_px);
        [
            m + (p[0] - self.min_x) * self.px_per_m,
            m + (self.max_y - p[1]) * self.px_per_m,
        ]
    }

    /// World point (x, y) in metres at continuous pixel coordinates `p`; the inverse of
    /// [`MapFrame::world_to_pixel`]. The centre of pixel `(i, j)` is `[i + 0.5, j + 0.5]`.
    pub fn pixel_to_world(&self, p: [f64; 2]) -> [f64; 2] {
        let m = f64::from(self.margin_px);
        [
            self.min_x + (p[0] - m) / self.px_per_m,
            self.max_y - (p[1] - m) / self.px_per_m,
        ]
    }

    /// Scale in pixels per metre (the style's, clamped, or less if the house is huge).
    pub fn px_per_m(&self) -> f64 {
        self.px_per_m
    }

    /// Image width in pixels.
    pub fn width_px(&self) -> u32 {
        self.width_px
    }

    /// Height in pixels of the map part of the image; a legend adds rows below it.
    pub fn map_height_px(&self) -> u32 {
        self.map_height_px
    }
}

/// Smallest x–y box `[min_x, min_y, max_x, max_y]` holding every finite coordinate of the
/// house's rooms, walls (with half their thickness), objects and start pose.
fn house_bounds(house: &HouseSpec) -> Option<[f64; 4]> {
    let half = finite_or_zero(house.wall_thickness_m).max(0.0) * 0.5;
    let rooms = house.rooms.iter().flat_map(|r| r.polygon.iter().copied());
    let walls = house.walls.iter().flat_map(|w| {
        [w.a, w.b]
            .into_iter()
            .flat_map(move |p| [[p[0] - half, p[1] - half], [p[0] + half, p[1] + half]])
    });
    let objects = house.objects.iter().flat_map(|o| {
        [
            [o.aabb.min[0], o.aabb.min[1]],
            [o.aabb.max[0], o.aabb.max[1]],
        ]
    });
    let start = std::iter::once([house.start_pose.x, house.start_pose.y]);
    rooms
        .chain(walls)
        .chain(objects)
        .chain(start)
        .filter(|p| p[0].is_finite() && p[1].is_finite())
        .fold(None, |acc, p| {
            let [x0, y0, x1, y1] = acc.unwrap_or([p[0], p[1], p[0], p[1]]);
            Some([x0.min(p[0]), y0.min(p[1]), x1.max(p[0]), y1.max(p[1])])
        })
}

/// `v`, or 0 when it is not finite.
fn finite_or_zero(v: f64) -> f64 {
    if v.is_finite() {
        v
    } else {
        0.0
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
    let hash = category.bytes().fold(0xcbf2_9ce4_8422_2325_u64, |h, b| {
        (h ^ u64::from(b)).wrapping_mul(0x0000_0100_0000_01b3)
    });
    CATEGORY_PALETTE[(hash % CATEGORY_PALETTE.len() as u64) as usize]
}

/// The colour of the `index`-th trajectory overlay when it has none of its own (8 distinct
/// colours, then repeating).
pub fn trajectory_colour(index: usize) -> [u8; 3] {
    TRAJECTORY_PALETTE[index % TRAJECTORY_PALETTE.len()]
}

/// Draws the top-down map of `house` with `overlays` on top.
///
/// The image is [`MapFrame::new`]`(house, style)` wide and its map height tall, plus a legend
/// strip below the map when there are overlays (or `style.room_legend` is set and the house
/// has rooms). A house of 15 m × 15 m at 40 px/m takes a few milliseconds.
pub fn render_topdown(
    house: &HouseSpec,
    overlays: &[Trajectory],
    style: &TopDownStyle,
) -> RgbImage {
    let frame = MapFrame::new(house, style);
    let colours = &style.colours;
    let legend = legend_entries(house, overlays, style);
    let legend_layout = layout_legend(&legend, frame.width_px, style.label_scale);
    let height = frame.map_height_px.saturating_add(legend_layout.height);
    let mut img = RgbImage::from_pixel(frame.width_px, height, Rgb(colours.background));

    // floors
    for room in &house.rooms {
        let pts: Vec<Px> = room
            .polygon
            .iter()
            .map(|&p| frame.world_to_pixel(p))
            .collect();
        raster::fill_polygon(&mut img, &pts, colours.room(room.room_type));
    }

    let objects = objects_by_size(house);
    draw_objects(&mut img, &frame, &objects, style);
    draw_walls(&mut img, &frame, house, colours);
    draw_start(&mut img, &frame, house, colours.start);
    for (i, trajectory) in overlays.iter().enumerate() {
        draw_trajectory(&mut img, &frame, trajectory, overlay_colour(overlays, i));
    }
    for trajectory in overlays {
        for &c in &trajectory.collisions {
            draw_cross(
                &mut img,
                frame.world_to_pixel(c),
                colours.collision,
                colours.halo,
            );
        }
    }
    if style.labels {
        draw_labels(&mut img, &place_labels(&frame, &objects, style), style);
    }
    draw_legend(
        &mut img,
        frame.map_height_px,
        &legend,
        &legend_layout,
        style,
    );
    img
}

/// Colour of overlay `i`: its own, or the palette's.
fn overlay_colour(overlays: &[Trajectory], i: usize) -> [u8; 3] {
    overlays[i].colour.unwrap_or(trajectory_colour(i))
}

// ---------------------------------------------------------------------------------------------
// objects

/// Footprint area of an object's AABB in m² (0 when degenerate or not finite).
fn footprint_area(o: &ObjectSpec) -> f64 {
    let a = (o.aabb.max[0] - o.aabb.min[0]) * (o.aabb.max[1] - o.aabb.min[1]);
    if a.is_finite() {
        a.max(0.0)
    } else {
        0.0
    }
}

/// The house's objects, largest footprint first (ties keep the house's order).
fn objects_by_size(house: &HouseSpec) -> Vec<&ObjectSpec> {
    let mut objects: Vec<&ObjectSpec> = house.objects.iter().collect();
    objects.sort_by(|a, b| footprint_area(b).total_cmp(&footprint_area(a)));
    objects
}

/// Whether the style marks `o` as a target (by category or id).
fn is_target(o: &ObjectSpec, style: &TopDownStyle) -> bool {
    style.targets.iter().any(|t| *t == o.category || *t == o.id)
}

/// Smallest side of a drawn object footprint in pixels, so tiny objects stay visible.
const MIN_OBJECT_PX: f64 = 3.0;

/// Pixel rectangle `[top-left, bottom-right]` of an object's footprint, grown about its centre
/// to at least [`MIN_OBJECT_PX`] a side.
fn object_rect(frame: &MapFrame, o: &ObjectSpec) -> [Px; 2] {
    let a = frame.world_to_pixel([o.aabb.min[0], o.aabb.max[1]]);
    let b = frame.world_to_pixel([o.aabb.max[0], o.aabb.min[1]]);
    let grow = |lo: f64, hi: f64| {
        let pad = 0.5 * (MIN_OBJECT_PX - (hi - lo)).max(0.0);
        (lo - pad, hi + pad)
    };
    let (x0, x1) = grow(a[0], b[0]);
    let (y0, y1) = grow(a[1], b[1]);
    [[x0, y0], [x1, y1]]
}

/// Fills each object's footprint (with a darker 1-pixel rim when it is big enough), then frames
/// the targets so that objects on top of them cannot hide the frame.
fn draw_objects(
    img: &mut RgbImage,
    frame: &MapFrame,
    objects: &[&ObjectSpec],
    style: &TopDownStyle,
) {
    for o in objects {
        let [a, b] = object_rect(frame, o);
        let fill = category_colour(&o.category);
        if b[0] - a[0] >= 5.0 && b[1] - a[1] >= 5.0 {
            raster::fill_rect(img, a, b, raster::shade(fill, 0.65));
            raster::fill_rect(
                img,
                [a[0] + 1.0, a[1] + 1.0],
                [b[0] - 1.0, b[1] - 1.0],
                fill,
            );
        } else {
            raster::fill_rect(img, a, b, fill);
        }
    }
    for o in objects.iter().filter(|o| is_target(o, style)) {
        let [a, b] = object_rect(frame, o);
        let (a, b) = ([a[0] - 2.0, a[1] - 2.0], [b[0] + 2.0, b[1] + 2.0]);
        raster::frame_rect(img, a, b, 2.0, style.colours.target);
    }
}

/// A label's box in pixels: left, top, right, bottom (exclusive).
type LabelBox = [i64; 4];

/// Whether two label boxes share any pixel.
fn boxes_overlap(a: &LabelBox, b: &LabelBox) -> bool {
    a[0] < b[2] && b[0] < a[2] && a[1] < b[3] && b[1] < a[3]
}

/// `name` if it fits in `max_chars` characters, else its first `max_chars − 1` characters and a
/// full stop (at least one character and the stop).
fn abbreviate(name: &str, max_chars: usize) -> String {
    if name.chars().count() <= max_chars {
        return name.to_string();
    }
    let mut short: String = name
        .chars()
        .take(max_chars.saturating_sub(1).max(1))
        .collect();
    short.push('.');
    short
}

/// A label to draw: its text, the top-left corner of its text, and whether it is a target's.
#[derive(Debug, Clone, PartialEq)]
struct Label {
    /// Text (the category, perhaps abbreviated).
    text: String,
    /// Left edge of the text in pixels.
    x: i32,
    /// Top edge of the text in pixels.
    y: i32,
    /// Whether the object is a target.
    target: bool,
}

/// Places a label per object, centred on its footprint: targets first and always, then the
/// others largest first, skipping any label whose box (halo included) would overlap one already
/// placed. Names longer than the footprint's width plus two characters (and more than eight
/// characters) are abbreviated.
fn place_labels(frame: &MapFrame, objects: &[&ObjectSpec], style: &TopDownStyle) -> Vec<Label> {
    let scale = style.label_scale;
    if scale == 0 {
        return Vec::new();
    }
    let advance = f64::from(font::ADVANCE * scale);
    let (targets, others): (Vec<&ObjectSpec>, Vec<&ObjectSpec>) =
        objects.iter().partition(|o| is_target(o, style));
    let mut boxes: Vec<LabelBox> = Vec::new();
    let mut labels = Vec::new();
    for (o, target) in targets
        .iter()
        .map(|o| (o, true))
        .chain(others.iter().map(|o| (o, false)))
    {
        let [a, b] = object_rect(frame, o);
        let budget = (b[0] - a[0] + 2.0 * advance).max(8.0 * advance);
        let text = abbreviate(&o.category, (budget / advance) as usize);
        let (w, h) = (font::text_width(&text, scale), font::text_height(scale));
        let cx = 0.5 * (a[0] + b[0]);
        let cy = 0.5 * (a[1] + b[1]);
        let (Ok(x), Ok(y)) = (
            i32::try_from((cx - 0.5 * f64::from(w)).round() as i64),
            i32::try_from((cy - 0.5 * f64::from(font::CAP_HEIGHT * scale)).round() as i64),
        ) else {
            continue;
        };
        let (l, t) = (i64::from(x), i64::from(y));
        let bx: LabelBox = [l - 1, t - 1, l + i64::from(w) + 1, t + i64::from(h) + 1];
        if !target && boxes.iter().any(|p| boxes_overlap(p, &bx)) {
            continue;
        }
        boxes.push(bx);
        labels.push(Label { text, x, y, target });
    }
    labels
}

/// Draws placed labels with a halo, targets in the target colour.
fn draw_labels(img: &mut RgbImage, labels: &[Label], style: &TopDownStyle) {
    let colours = &style.colours;
    for l in labels {
        let colour = if l.target {
            colours.target
        } else {
            colours.text
        };
        font::draw_text_with_halo(
            img,
            l.x,
            l.y,
            &l.text,
            colour,
            colours.halo,
            style.label_scale,
        );
    }
}

// ---------------------------------------------------------------------------------------------
// walls and openings

/// A wall's centre line as a start point, unit direction, left normal and length (m).
struct WallLine {
    /// End `a`.
    a: [f64; 2],
    /// Unit vector from `a` to `b`.
    u: [f64; 2],
    /// `u` turned 90° counter-clockwise.
    n: [f64; 2],
    /// Length (m).
    len: f64,
}

impl WallLine {
    /// The wall's line, or `None` when it has no finite, positive length.
    fn new(wall: &Wall) -> Option<WallLine> {
        let d = [wall.b[0] - wall.a[0], wall.b[1] - wall.a[1]];
        let len = d[0].hypot(d[1]);
        (len.is_finite() && len > 0.0).then(|| {
            let u = [d[0] / len, d[1] / len];
            WallLine {
                a: wall.a,
                u,
                n: [-u[1], u[0]],
                len,
            }
        })
    }

    /// The point `s` metres along the wall, offset `t` metres along its left normal.
    fn at(&self, s: f64, t: f64) -> [f64; 2] {
        [
            self.a[0] + s * self.u[0] + t * self.n[0],
            self.a[1] + s * self.u[1] + t * self.n[1],
        ]
    }

    /// Fills the band from `s0` to `s1` along the wall, `half` metres either side of it.
    fn fill_band(
        &self,
        img: &mut RgbImage,
        frame: &MapFrame,
        s0: f64,
        s1: f64,
        half: f64,
        c: [u8; 3],
    ) {
        let corners = [
            self.at(s0, -half),
            self.at(s1, -half),
            self.at(s1, half),
            self.at(s0, half),
        ];
        let pts: Vec<Px> = corners.iter().map(|&p| frame.world_to_pixel(p)).collect();
        raster::fill_polygon(img, &pts, c);
    }
}

/// Draws every wall: the solid parts (windows included), then each opening's mark.
fn draw_walls(img: &mut RgbImage, frame: &MapFrame, house: &HouseSpec, colours: &TopDownColours) {
    let px = 1.0 / frame.px_per_m; // one pixel in metres
    let half = (0.5 * finite_or_zero(house.wall_thickness_m)).max(px);
    for wall in &house.walls {
        let Some(line) = WallLine::new(wall) else {
            continue;
        };
        // openings as [start, end] along the wall, clamped and in order
        let mut spans: Vec<(OpeningKind, f64, f64)> = wall
            .openings
            .iter()
            .filter(|o| o.offset_m.is_finite() && o.width_m.is_finite())
            .map(|o| {
                let s0 = o.offset_m.clamp(0.0, line.len);
                (o.kind, s0, (o.offset_m + o.width_m).clamp(s0, line.len))
            })
            .collect();
        spans.sort_by(|a, b| a.1.total_cmp(&b.1));

        // solid parts: everything but the passable openings; outer ends reach the corners
        let mut cursor = 0.0;
        let mut solid = Vec::new();
        for &(kind, s0, s1) in &spans {
            if kind != OpeningKind::Window {
                if s0 > cursor {
                    solid.push((cursor, s0));
                }
                cursor = f64::max(cursor, s1);
            }
        }
        if cursor < line.len {
            solid.push((cursor, line.len));
        }
        for (s0, s1) in solid {
            let lo = if s0 <= 0.0 { -half } else { s0 };
            let hi = if s1 >= line.len { line.len + half } else { s1 };
            line.fill_band(img, frame, lo, hi, half, colours.wall);
        }

        for &(kind, s0, s1) in &spans {
            match kind {
                OpeningKind::Door => {
                    let side = door_side(house, wall, &line, 0.5 * (s0 + s1));
                    draw_door(img, frame, &line, s0, s1, side, colours.door);
                }
                OpeningKind::Frame => {
                    let jamb = (0.06_f64).max(2.0 * px).min(0.5 * (s1 - s0));
                    line.fill_band(img, frame, s0, s0 + jamb, half, colours.frame);
                    line.fill_band(img, frame, s1 - jamb, s1, half, colours.frame);
                }
                OpeningKind::Open => {
                    let step = 6.0 * px;
                    let dots = ((s1 - s0) / step).floor() as usize;
                    for i in 0..=dots {
                        let s = s0 + 0.5 * ((s1 - s0) - dots as f64 * step) + i as f64 * step;
                        let p = frame.world_to_pixel(line.at(s, 0.0));
                        raster::stroke_segment(img, p, p, 1.0, colours.open_wall);
                    }
                }
                OpeningKind::Window => {
                    line.fill_band(img, frame, s0, s1, (0.4 * half).max(px), colours.window);
                }
                OpeningKind::ExteriorDoor => {
                    line.fill_band(img, frame, s0, s1, 0.6 * half, colours.exterior_door);
                }
            }
        }
    }
}

/// Which side of the wall (+1: its left normal, −1: the other) a door swings into: the side of
/// the first of the wall's rooms found beside the door, else +1.
fn door_side(house: &HouseSpec, wall: &Wall, line: &WallLine, s: f64) -> f64 {
    let probe = 0.3;
    for id in wall.rooms.iter().flatten() {
        let Some(room) = house.rooms.iter().find(|r| r.id == *id) else {
            continue;
        };
        for side in [1.0, -1.0] {
            if point_in_polygon(line.at(s, side * probe), &room.polygon) {
                return side;
            }
        }
    }
    1.0
}

/// Even–odd point-in-polygon test.
fn point_in_polygon(p: [f64; 2], poly: &[[f64; 2]]) -> bool {
    let mut inside = false;
    for (i, a) in poly.iter().enumerate() {
        let b = poly[(i + 1) % poly.len()];
        if (a[1] <= p[1]) != (b[1] <= p[1]) {
            let x = a[0] + (p[1] - a[1]) * (b[0] - a[0]) / (b[1] - a[1]);
            if p[0] < x {
                inside = !inside;
            }
        }
    }
    inside
}

/// A door from `s0` (the hinge) to `s1` along the wall: the open leaf at right angles to the
/// wall on `side`, and the quarter arc its edge sweeps.
fn draw_door(
    img: &mut RgbImage,
    frame: &MapFrame,
    line: &WallLine,
    s0: f64,
    s1: f64,
    side: f64,
    c: [u8; 3],
) {
    let w = s1 - s0;
    let hinge = frame.world_to_pixel(line.at(s0, 0.0));
    let leaf = frame.world_to_pixel(line.at(s0, side * w));
    raster::stroke_segment(img, hinge, leaf, 1.0, c);
    let arc: Vec<Px> = (0..=16)
        .map(|i| {
            let t = std::f64::consts::FRAC_PI_2 * f64::from(i) / 16.0;
            let p = line.at(s0 + w * t.cos(), side * w * t.sin());
            frame.world_to_pixel(p)
        })
        .collect();
    raster::stroke_polyline(img, &arc, 0.5, c);
}

// ---------------------------------------------------------------------------------------------
// poses and trajectories

/// Unit vector in pixel coordinates of a world heading (radians); image y points down.
fn heading_px(yaw: f64) -> Px {
    [yaw.cos(), -yaw.sin()]
}

/// The start pose: a ring of the robot's radius and an arrow along its heading.
fn draw_start(img: &mut RgbImage, frame: &MapFrame, house: &HouseSpec, c: [u8; 3]) {
    let pose = &house.start_pose;
    if !(pose.x.is_finite() && pose.y.is_finite() && pose.yaw_deg.is_finite()) {
        return;
    }
    let centre = frame.world_to_pixel([pose.x, pose.y]);
    let r = (finite_or_zero(house.config.robot_radius_m) * frame.px_per_m).max(4.0);
    let ring = raster::arc_points(centre, r, 0.0, std::f64::consts::TAU, 32);
    raster::stroke_polyline(img, &ring, 1.0, c);
    let d = heading_px(pose.yaw_deg.to_radians());
    let tip = [centre[0] + d[0] * 1.8 * r, centre[1] + d[1] * 1.8 * r];
    let size = (0.8 * r).max(5.0);
    let neck = [tip[0] - d[0] * size, tip[1] - d[1] * size];
    raster::stroke_segment(img, centre, neck, 1.0, c);
    raster::arrowhead(img, tip, d, size, c);
}

/// One trajectory: a ring at its first pose, the path, a dot per pose and an arrowhead at the
/// last pose pointing along its yaw.
fn draw_trajectory(img: &mut RgbImage, frame: &MapFrame, t: &Trajectory, c: [u8; 3]) {
    let poses: Vec<&[f64; 3]> = t
        .poses
        .iter()
        .filter(|p| p[0].is_finite() && p[1].is_finite())
        .collect();
    let pts: Vec<Px> = poses
        .iter()
        .map(|p| frame.world_to_pixel([p[0], p[1]]))
        .collect();
    let (Some(&first), Some(&end), Some(last)) = (pts.first(), pts.last(), poses.last()) else {
        return;
    };
    let ring = raster::arc_points(first, 4.5, 0.0, std::f64::consts::TAU, 16);
    raster::stroke_polyline(img, &ring, 1.0, c);
    raster::stroke_polyline(img, &pts, 1.25, c);
    for &p in &pts {
        raster::stroke_segment(img, p, p, 2.2, c);
    }
    if last[2].is_finite() {
        let d = heading_px(last[2]);
        raster::arrowhead(img, [end[0] + d[0] * 8.0, end[1] + d[1] * 8.0], d, 9.0, c);
    }
}

/// A collision cross (arms 4 px from the centre) with a halo.
fn draw_cross(img: &mut RgbImage, p: Px, c: [u8; 3], halo: [u8; 3]) {
    let arms = [([-4.0, -4.0], [4.0, 4.0]), ([-4.0, 4.0], [4.0, -4.0])];
    for (width, colour) in [(2.2, halo), (1.0, c)] {
        for (a, b) in arms {
            let a = [p[0] + a[0], p[1] + a[1]];
            let b = [p[0] + b[0], p[1] + b[1]];
            raster::stroke_segment(img, a, b, width, colour);
        }
    }
}

// ---------------------------------------------------------------------------------------------
// legend

/// What a legend entry shows before its text.
enum Swatch {
    /// A filled square (room tints).
    Fill([u8; 3]),
    /// A line with a dot (trajectories).
    Line([u8; 3]),
    /// A collision cross.
    Cross,
}

/// One legend entry.
struct LegendEntry {
    /// The sample drawn.
    swatch: Swatch,
    /// The text beside it.
    text: String,
}

/// Legend entries: room types present (if asked), each trajectory, and the collision mark if
/// any trajectory collided.
fn legend_entries(
    house: &HouseSpec,
    overlays: &[Trajectory],
    style: &TopDownStyle,
) -> Vec<LegendEntry> {
    let mut entries = Vec::new();
    if style.room_legend {
        for t in RoomType::ALL {
            if house.rooms.iter().any(|r| r.room_type == t) {
                entries.push(LegendEntry {
                    swatch: Swatch::Fill(style.colours.room(t)),
                    text: t.name().to_string(),
                });
            }
        }
    }
    for (i, t) in overlays.iter().enumerate() {
        entries.push(LegendEntry {
            swatch: Swatch::Line(overlay_colour(overlays, i)),
            text: t.label.clone(),
        });
    }
    if overlays.iter().any(|t| !t.collisions.is_empty()) {
        entries.push(LegendEntry {
            swatch: Swatch::Cross,
            text: "collision".to_string(),
        });
    }
    entries
}

/// Where legend entries go: each entry's top-left corner relative to the legend's top-left,
/// and the legend's height (0 without entries).
struct LegendLayout {
    /// Top-left corner of each entry.
    origins: Vec<[i64; 2]>,
    /// Height of the legend strip in pixels.
    height: u32,
}

/// Legend swatch side in pixels.
const SWATCH_PX: i64 = 14;
/// Padding around and between legend entries in pixels.
const LEGEND_PAD: i64 = 8;

/// Lays entries out left to right in rows that wrap at `width` pixels.
fn layout_legend(entries: &[LegendEntry], width: u32, scale: u32) -> LegendLayout {
    if entries.is_empty() {
        return LegendLayout {
            origins: Vec::new(),
            height: 0,
        };
    }
    let row_h = SWATCH_PX.max(i64::from(font::text_height(scale))) + LEGEND_PAD / 2;
    let (mut x, mut y) = (LEGEND_PAD, LEGEND_PAD / 2);
    let mut origins = Vec::with_capacity(entries.len());
    for e in entries {
        let w = SWATCH_PX + LEGEND_PAD / 2 + i64::from(font::text_width(&e.text, scale));
        if x > LEGEND_PAD && x + w > i64::from(width) - LEGEND_PAD {
            x = LEGEND_PAD;
            y += row_h;
        }
        origins.push([x, y]);
        x += w + 2 * LEGEND_PAD;
    }
    let height = y + row_h + LEGEND_PAD / 2;
    LegendLayout {
        origins,
        height: u32::try_from(height).unwrap_or(u32::MAX),
    }
}

/// Draws the legend entries at their laid-out places below the map (`top` = map height).
fn draw_legend(
    img: &mut RgbImage,
    top: u32,
    entries: &[LegendEntry],
    layout: &LegendLayout,
    style: &TopDownStyle,
) {
    let colours = &style.colours;
    let scale = style.label_scale;
    for (e, o) in entries.iter().zip(&layout.origins) {
        let (x, y) = (o[0] as f64, f64::from(top) + o[1] as f64);
        let s = SWATCH_PX as f64;
        let mid = [x + 0.5 * s, y + 0.5 * s];
        match e.swatch {
            Swatch::Fill(c) => {
                raster::fill_rect(img, [x, y], [x + s, y + s], raster::shade(c, 0.7));
                raster::fill_rect(img, [x + 1.0, y + 1.0], [x + s - 1.0, y + s - 1.0], c);
            }
            Swatch::Line(c) => {
                raster::stroke_segment(img, [x + 1.0, mid[1]], [x + s - 1.0, mid[1]], 1.25, c);
                raster::stroke_segment(img, mid, mid, 2.2, c);
            }
            Swatch::Cross => draw_cross(img, mid, colours.collision, colours.halo),
        }
        let text_top = y + 0.5 * (s - f64::from(font::CAP_HEIGHT * scale));
        let (Ok(tx), Ok(ty)) = (
            i32::try_from(o[0] + SWATCH_PX + LEGEND_PAD / 2),
            i32::try_from(text_top.round() as i64),
        ) else {
            continue;
        };
        font::draw_text(img, tx, ty, &e.text, colours.text, scale);
    }
}
