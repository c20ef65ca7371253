//! What is drawn over the house: the start pose (a ring and an arrow), trajectories (paths with
//! pose dots and a final arrowhead) and collision crosses, with the sizes of these marks.

use image::RgbImage;

use super::frame::{finite_or_zero, MapFrame};
use super::palette::trajectory_colour;
use crate::house::HouseSpec;
use crate::render::raster::{self, Px};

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

/// Colour of overlay `i`: its own, or the palette's.
pub(super) fn overlay_colour(overlays: &[Trajectory], i: usize) -> [u8; 3] {
    overlays[i].colour.unwrap_or(trajectory_colour(i))
}

/// Unit vector in pixel coordinates of a world heading (radians); image y points down.
fn heading_px(yaw: f64) -> Px {
    [yaw.cos(), -yaw.sin()]
}

/// Sizes of overlay marks in pixels.
pub(super) struct Marks {
    /// Half width of lines.
    pub(super) line: f64,
    /// Radius of pose dots.
    pub(super) dot: f64,
    /// Radius of the ring at a trajectory's first pose.
    pub(super) ring: f64,
    /// Length of a trajectory's final arrowhead.
    pub(super) arrow: f64,
    /// Distance of a collision cross's arm ends from its centre, along each axis.
    pub(super) arm: f64,
    /// Half width of a cross's arms, and of their halo.
    pub(super) cross: [f64; 2],
}

impl Marks {
    /// Default sizes times `scale` (clamped to 0.25..=10; non-finite means 1).
    pub(super) fn new(scale: f64) -> Marks {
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
pub(super) fn draw_start(
    img: &mut RgbImage,
    frame: &MapFrame,
    house: &HouseSpec,
    marks: &Marks,
    c: [u8; 3],
) {
    let pose = &house.start_pose;
    if !(pose.x.is_finite() && pose.y.is_finite() && pose.yaw_deg.is_finite()) {
        return;
    }
    let centre = frame.world_to_pixel([pose.x, pose.y]);
    let r = (finite_or_zero(house.config.robot_radius_m) * frame.px_per_m()).max(4.0);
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
pub(super) fn draw_trajectory(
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
pub(super) fn draw_cross(img: &mut RgbImage, p: Px, marks: &Marks, c: [u8; 3], halo: [u8; 3]) {
    let r = marks.arm;
    for (width, colour) in [(marks.cross[1], halo), (marks.cross[0], c)] {
        for sign in [1.0, -1.0] {
            let a = [p[0] - r, p[1] - sign * r];
            let b = [p[0] + r, p[1] + sign * r];
            raster::stroke_segment(img, a, b, width, colour);
        }
    }
}
