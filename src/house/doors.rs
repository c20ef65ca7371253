//! Doors stage (placeholder while building).

/// Thickness of a door jamb along the wall (m).
pub const JAMB_M: f64 = 0.05;
/// Height of the door header above the passage (m).
pub const HEADER_M: f64 = 0.05;
/// Solid wall kept between an opening and a wall end, beyond the half thickness (m).
pub const END_MARGIN_M: f64 = 0.05;

/// Shortest wall segment (m) that can hold a door of passage width `width_m`: the passage, two
/// jambs, half the wall thickness at each end (where perpendicular walls meet) and a margin.
pub fn min_wall_for_door(width_m: f64, wall_thickness_m: f64) -> f64 {
    width_m + 2.0 * JAMB_M + wall_thickness_m + 2.0 * END_MARGIN_M
}
