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
use crate::hash::fnv1a;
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
        let index = match room_type {
            RoomType::Kitchen => 0,
            RoomType::LivingRoom => 1,
            RoomType::Bedroom => 2,
            RoomType::Bathroom => 3,
        };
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
    /// Font scale of labels and legend (1 = 5 × 7-pixel capitals; 0 hides labels and the
    /// legend). Default 1.
    pub label_scale: u32,
    /// Size of overlay marks (trajectory lines and dots, arrowheads, collision crosses)
    /// relative to the defaults (a 2.5-px line, 9-px arrowhead, 8-px cross); clamped to
    /// 0.25..=10, non-finite values mean 1. Default 1.
    pub mark_scale: f64,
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
            mark_scale: 1.0,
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
    CATEGORY_PALETTE[(fnv1a(category.as_bytes()) % CATEGORY_PALETTE.len() as u64) as usize]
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
    let marks = Marks::new(style.mark_scale);
    draw_start(&mut img, &frame, house, &marks, colours.start);
    for (i, trajectory) in overlays.iter().enumerate() {
        let c = overlay_colour(overlays, i);
        draw_trajectory(&mut img, &frame, trajectory, &marks, c);
    }
    for trajectory in overlays {
        for &c in &trajectory.collisions {
            let p = frame.world_to_pixel(c);
            draw_cross(&mut img, p, &marks, colours.collision, colours.halo);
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
        &marks,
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
    finite_or_zero((o.aabb.max[0] - o.aabb.min[0]) * (o.aabb.max[1] - o.aabb.min[1])).max(0.0)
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

/// How much darker than its fill a footprint's (or legend swatch's) rim is.
const RIM_SHADE: f64 = 0.65;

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
            raster::fill_rect_rimmed(img, a, b, fill, raster::shade(fill, RIM_SHADE));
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

/// Places a label per object: targets first and always, then the others largest first. A label
/// goes on its footprint when it fits there (overhanging by at most a character a side), else
/// above, below, right or left of it, at the first of these places whose box (halo and a small
/// gap included) overlaps no label placed before; a non-target label with no free place is
/// skipped, a target's takes its first place. Names longer than the footprint's width plus two characters (and more than eight characters)
/// are abbreviated.
fn place_labels(frame: &MapFrame, objects: &[&ObjectSpec], style: &TopDownStyle) -> Vec<Label> {
    let scale = style.label_scale;
    if scale == 0 {
        return Vec::new();
    }
    let advance = f64::from(font::ADVANCE * scale);
    let cap = f64::from(font::CAP_HEIGHT * scale);
    let gap = f64::from(scale) + 1.0;
    let pad = 1 + i64::from(scale);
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
        let (tw, th) = (font::text_width(&text, scale), font::text_height(scale));
        let (w, h) = (f64::from(tw), f64::from(th));
        let (cx, cy) = (0.5 * (a[0] + b[0]), 0.5 * (a[1] + b[1]));
        let fits = w <= b[0] - a[0] + 2.0 * advance && cap + 2.0 <= b[1] - a[1];
        let inside = [cx - 0.5 * w, cy - 0.5 * cap];
        let beside = [
            [cx - 0.5 * w, a[1] - gap - h],
            [cx - 0.5 * w, b[1] + gap],
            [b[0] + gap, cy - 0.5 * cap],
            [a[0] - gap - w, cy - 0.5 * cap],
        ];
        let candidates: Vec<(i32, i32, LabelBox)> = fits
            .then_some(inside)
            .into_iter()
            .chain(beside)
            .filter(|p| p[0].is_finite() && p[1].is_finite())
            .filter_map(|[x, y]| {
                let (x, y) = (x.round() as i64, y.round() as i64);
                let bx = [
                    x - pad,
                    y - 1,
                    x + i64::from(tw) + pad,
                    y + i64::from(th) + 1,
                ];
                Some((i32::try_from(x).ok()?, i32::try_from(y).ok()?, bx))
            })
            .collect();
        let free = candidates
            .iter()
            .find(|(_, _, bx)| !boxes.iter().any(|p| boxes_overlap(p, bx)));
        let Some(&(x, y, bx)) = free.or(candidates.first().filter(|_| target)) else {
            continue;
        };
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
            let [x, y] = line.at(s, side * probe);
            if crate::house::geometry::point_in_polygon(&room.polygon, x, y) {
                return side;
            }
        }
    }
    1.0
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

/// Sizes of overlay marks in pixels.
struct Marks {
    /// Half width of lines.
    line: f64,
    /// Radius of pose dots.
    dot: f64,
    /// Radius of the ring at a trajectory's first pose.
    ring: f64,
    /// Length of a trajectory's final arrowhead.
    arrow: f64,
    /// Distance of a collision cross's arm ends from its centre, along each axis.
    arm: f64,
    /// Half width of a cross's arms, and of their halo.
    cross: [f64; 2],
}

impl Marks {
    /// Default sizes times `scale` (clamped to 0.25..=10; non-finite means 1).
    fn new(scale: f64) -> Marks {
        let k = if scale.is_finite() {
            scale.clamp(0.25, 10.0)
        } else {
            1.0
        };
        Marks {
            line: 1.25 * k,
            dot: 2.2 * k,
            ring: 4.5 * k,
            arrow: 9.0 * k,
            arm: 4.0 * k,
            cross: [1.0 * k, 2.2 * k],
        }
    }
}

/// The start pose: a ring of the robot's radius and an arrow along its heading.
fn draw_start(img: &mut RgbImage, frame: &MapFrame, house: &HouseSpec, marks: &Marks, c: [u8; 3]) {
    let pose = &house.start_pose;
    if !(pose.x.is_finite() && pose.y.is_finite() && pose.yaw_deg.is_finite()) {
        return;
    }
    let centre = frame.world_to_pixel([pose.x, pose.y]);
    let r = (finite_or_zero(house.config.robot_radius_m) * frame.px_per_m).max(4.0);
    let line = 0.8 * marks.line;
    let ring = raster::arc_points(centre, r, 0.0, std::f64::consts::TAU, 32);
    raster::stroke_polyline(img, &ring, line, c);
    let d = heading_px(pose.yaw_deg.to_radians());
    let tip = [centre[0] + d[0] * 1.8 * r, centre[1] + d[1] * 1.8 * r];
    let size = (0.8 * r).max(5.0);
    let neck = [tip[0] - d[0] * size, tip[1] - d[1] * size];
    raster::stroke_segment(img, centre, neck, line, c);
    raster::arrowhead(img, tip, d, size, c);
}

/// One trajectory: a ring at its first pose, the path, a dot per pose and an arrowhead just
/// past the last pose pointing along its yaw.
fn draw_trajectory(
    img: &mut RgbImage,
    frame: &MapFrame,
    t: &Trajectory,
    marks: &Marks,
    c: [u8; 3],
) {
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
    let ring = raster::arc_points(first, marks.ring, 0.0, std::f64::consts::TAU, 16);
    raster::stroke_polyline(img, &ring, 0.8 * marks.line, c);
    raster::stroke_polyline(img, &pts, marks.line, c);
    for &p in &pts {
        raster::stroke_segment(img, p, p, marks.dot, c);
    }
    if last[2].is_finite() {
        let d = heading_px(last[2]);
        let ahead = 0.9 * marks.arrow;
        let tip = [end[0] + d[0] * ahead, end[1] + d[1] * ahead];
        raster::arrowhead(img, tip, d, marks.arrow, c);
    }
}

/// A collision cross centred on `p`, with a halo.
fn draw_cross(img: &mut RgbImage, p: Px, marks: &Marks, c: [u8; 3], halo: [u8; 3]) {
    let r = marks.arm;
    for (width, colour) in [(marks.cross[1], halo), (marks.cross[0], c)] {
        for sign in [1.0, -1.0] {
            let a = [p[0] - r, p[1] - sign * r];
            let b = [p[0] + r, p[1] + sign * r];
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
/// any trajectory collided; none when text is hidden (`label_scale` 0).
fn legend_entries(
    house: &HouseSpec,
    overlays: &[Trajectory],
    style: &TopDownStyle,
) -> Vec<LegendEntry> {
    let mut entries = Vec::new();
    if style.label_scale == 0 {
        return entries;
    }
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

/// Smallest legend swatch side in pixels (it grows with the text).
const SWATCH_PX: i64 = 14;
/// Padding around and between legend entries in pixels.
const LEGEND_PAD: i64 = 8;

/// Side of a legend swatch in pixels for text at `scale`.
fn swatch_px(scale: u32) -> i64 {
    SWATCH_PX.max(i64::from(font::text_height(scale)) + 4)
}

/// Lays entries out left to right in rows that wrap at `width` pixels.
fn layout_legend(entries: &[LegendEntry], width: u32, scale: u32) -> LegendLayout {
    if entries.is_empty() {
        return LegendLayout {
            origins: Vec::new(),
            height: 0,
        };
    }
    let swatch = swatch_px(scale);
    let row_h = swatch + LEGEND_PAD / 2;
    let (mut x, mut y) = (LEGEND_PAD, LEGEND_PAD / 2);
    let mut origins = Vec::with_capacity(entries.len());
    for e in entries {
        let w = swatch + LEGEND_PAD + i64::from(font::text_width(&e.text, scale));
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
    marks: &Marks,
    style: &TopDownStyle,
) {
    let colours = &style.colours;
    let scale = style.label_scale;
    let swatch = swatch_px(scale);
    for (e, o) in entries.iter().zip(&layout.origins) {
        let (x, y) = (o[0] as f64, f64::from(top) + o[1] as f64);
        let s = swatch as f64;
        let mid = [x + 0.5 * s, y + 0.5 * s];
        match e.swatch {
            Swatch::Fill(c) => {
                raster::fill_rect_rimmed(
                    img,
                    [x, y],
                    [x + s, y + s],
                    c,
                    raster::shade(c, RIM_SHADE),
                );
            }
            Swatch::Line(c) => {
                let (a, b) = ([x + 1.0, mid[1]], [x + s - 1.0, mid[1]]);
                raster::stroke_segment(img, a, b, marks.line, c);
                raster::stroke_segment(img, mid, mid, marks.dot, c);
            }
            Swatch::Cross => draw_cross(img, mid, marks, colours.collision, colours.halo),
        }
        let text_top = y + 0.5 * (s - f64::from(font::CAP_HEIGHT * scale));
        let (Ok(tx), Ok(ty)) = (
            i32::try_from(o[0] + swatch + LEGEND_PAD),
            i32::try_from(text_top.round() as i64),
        ) else {
            continue;
        };
        font::draw_text(img, tx, ty, &e.text, colours.text, scale);
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::house::{
        Aabb, Door, HouseConfig, Opening, PlacementKind, Pose, Room, SCHEMA_VERSION,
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
    fn abbreviations_keep_short_names_and_cut_long_ones() {
        assert_eq!(abbreviate("Mug", 8), "Mug");
        assert_eq!(abbreviate("ArmChair", 8), "ArmChair");
        assert_eq!(abbreviate("Refrigerator", 8), "Refrige.");
        assert_eq!(abbreviate("Refrigerator", 1), "R.");
        assert_eq!(abbreviate("", 0), "");
    }

    #[test]
    fn category_colours_are_stable_and_spread() {
        let names = [
            "Sofa", "Bed", "Mug", "Apple", "Toilet", "Fridge", "Chair", "Lamp", "Desk", "Plant",
        ];
        let colours: Vec<[u8; 3]> = names.iter().map(|n| category_colour(n)).collect();
        for (n, c) in names.iter().zip(&colours) {
            assert_eq!(CATEGORY_PALETTE[(fnv1a(n.as_bytes()) % 16) as usize], *c);
        }
        let mut distinct = colours.clone();
        distinct.sort();
        distinct.dedup();
        assert!(distinct.len() >= 6, "{distinct:?}");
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
}
