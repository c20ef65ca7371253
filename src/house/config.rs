//! Checking a `HouseConfig` before generation, the RoboTHOR-like preset, and the generator's
//! error type.

use super::navgrid::ROBOT_HEIGHT_M;
use super::spec::{HouseConfig, LayoutFamily};

// door sizes that a config must leave room for (the door stage builds with them)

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

/// Lowest wall height ProcTHOR's sampled ceiling can take (m): 2.5 + 4.5·Beta(1.25, 5.5).
pub const MIN_SAMPLED_WALL_HEIGHT_M: f64 = 2.5;
/// Highest accepted fixed wall height (m).
pub const MAX_WALL_HEIGHT_M: f64 = 10.0;
/// Free wall kept above a door header (m).
pub const WALL_ABOVE_DOOR_M: f64 = 0.1;

/// Why a house could not be generated.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum HouseError {
    /// A configuration field has a value the generator cannot honour.
    #[error("house config: {field} = {value}: {reason}")]
    Config {
        /// Field name as written in files (`rooms_min`, `cell_size_m`, ...).
        field: &'static str,
        /// The offending value, formatted.
        value: String,
        /// What is wrong with it.
        reason: String,
    },
    /// No room spec of the layout family has a room count in the configured range.
    #[error("no {layout} room spec has between {rooms_min} and {rooms_max} rooms")]
    NoRoomSpec {
        /// Layout family name.
        layout: &'static str,
        /// Configured minimum.
        rooms_min: u32,
        /// Configured maximum.
        rooms_max: u32,
    },
    /// Every attempt (derived seed) produced an invalid house.
    #[error("house {id} (seed {seed}): no valid house in {attempts} attempts; last: {last}")]
    NoValidHouse {
        /// House id asked for.
        id: String,
        /// Seed asked for.
        seed: u64,
        /// Number of attempts made.
        attempts: u32,
        /// Why the last attempt failed.
        last: String,
    },
}

/// Name of a layout family as written in files.
pub fn layout_name(layout: LayoutFamily) -> &'static str {
    match layout {
        LayoutFamily::Procthor => "procthor",
        LayoutFamily::RobothorLike => "robothor-like",
    }
}

fn config_err(
    field: &'static str,
    value: impl std::fmt::Debug,
    reason: impl Into<String>,
) -> HouseError {
    HouseError::Config {
        field,
        value: format!("{value:?}"),
        reason: reason.into(),
    }
}

/// Checks that a value and a `[lo, hi]` range are finite numbers.
fn finite(field: &'static str, values: &[f64]) -> Result<(), HouseError> {
    match values.iter().find(|v| !v.is_finite()) {
        Some(_) => Err(config_err(field, values, "not a finite number")),
        None => Ok(()),
    }
}

impl HouseConfig {
    /// Preset for smaller, denser RoboTHOR-like apartments: 2–5 rooms, 1.4–1.7 m cells,
    /// 0.9–1.0 m doors; everything else as [`HouseConfig::default`].
    pub fn robothor_like() -> HouseConfig {
        HouseConfig {
            rooms_min: 2,
            rooms_max: 5,
            layout: LayoutFamily::RobothorLike,
            cell_size_m: [1.4, 1.7],
            door_width_m: [0.9, 1.0],
            ..HouseConfig::default()
        }
    }

    /// Checks every field.
    ///
    /// # Errors
    /// [`HouseError::Config`] naming the first bad field and its value: room counts outside
    /// 1..=10 or `rooms_min > rooms_max`; a non-finite number; wall thickness < 0.1 m; door
    /// width < 0.9 m or a reversed range; a door narrower than the robot plus 0.1 m; a cell size
    /// range whose smallest cell cannot hold the widest door with its frame and the wall ends;
    /// a door too low for the robot or too high for the walls; `max_lights` outside 1..=8.
    pub fn validate(&self) -> Result<(), HouseError> {
        for (field, v) in [("rooms_min", self.rooms_min), ("rooms_max", self.rooms_max)] {
            if !(1..=10).contains(&v) {
                return Err(config_err(field, v, "must be in 1..=10"));
            }
        }
        if self.rooms_min > self.rooms_max {
            return Err(config_err(
                "rooms_min",
                self.rooms_min,
                format!("greater than rooms_max = {}", self.rooms_max),
            ));
        }
        finite("wall_thickness_m", &[self.wall_thickness_m])?;
        if !(0.1..=0.5).contains(&self.wall_thickness_m) {
            return Err(config_err(
                "wall_thickness_m",
                self.wall_thickness_m,
                "must be in [0.1, 0.5] m",
            ));
        }
        finite("robot_radius_m", &[self.robot_radius_m])?;
        if !(self.robot_radius_m > 0.0 && self.robot_radius_m <= 0.5) {
            return Err(config_err(
                "robot_radius_m",
                self.robot_radius_m,
                "must be in (0, 0.5] m",
            ));
        }
        finite("door_width_m", &self.door_width_m)?;
        let [dw_lo, dw_hi] = self.door_width_m;
        if dw_lo < 0.9 {
            return Err(config_err(
                "door_width_m",
                self.door_width_m,
                "doors must be at least 0.9 m wide",
            ));
        }
        if dw_lo > dw_hi {
            return Err(config_err(
                "door_width_m",
                self.door_width_m,
                "lower bound above upper bound",
            ));
        }
        if dw_lo < 2.0 * self.robot_radius_m + 0.1 {
            return Err(config_err(
                "door_width_m",
                self.door_width_m,
                format!(
                    "narrower than the robot (radius {} m) plus 0.1 m",
                    self.robot_radius_m
                ),
            ));
        }
        finite("cell_size_m", &self.cell_size_m)?;
        let [c_lo, c_hi] = self.cell_size_m;
        if !(c_lo > 0.0 && c_lo <= c_hi) {
            return Err(config_err(
                "cell_size_m",
                self.cell_size_m,
                "need 0 < lower bound ≤ upper bound",
            ));
        }
        let need = min_wall_for_door(dw_hi, self.wall_thickness_m);
        if c_lo < need {
            return Err(config_err(
                "cell_size_m",
                self.cell_size_m,
                format!("a one-cell wall must hold a {dw_hi} m door with its frame: need cells ≥ {need:.3} m"),
            ));
        }
        finite("door_height_m", &[self.door_height_m])?;
        if self.door_height_m < ROBOT_HEIGHT_M + 0.05 {
            return Err(config_err(
                "door_height_m",
                self.door_height_m,
                format!("lower than the robot ({ROBOT_HEIGHT_M} m) plus 0.05 m"),
            ));
        }
        let lowest_wall = match self.wall_height_m {
            Some(h) => {
                finite("wall_height_m", &[h])?;
                if h > MAX_WALL_HEIGHT_M {
                    return Err(config_err(
                        "wall_height_m",
                        h,
                        format!("above {MAX_WALL_HEIGHT_M} m"),
                    ));
                }
                h
            }
            None => MIN_SAMPLED_WALL_HEIGHT_M,
        };
        if self.door_height_m + HEADER_M + WALL_ABOVE_DOOR_M > lowest_wall {
            return Err(config_err(
                "door_height_m",
                self.door_height_m,
                format!(
                    "door, header ({HEADER_M} m) and {WALL_ABOVE_DOOR_M} m of wall must fit under the {lowest_wall} m wall"
                ),
            ));
        }
        if !(1..=8).contains(&self.max_lights) {
            return Err(config_err(
                "max_lights",
                self.max_lights,
                "must be in 1..=8",
            ));
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn field_of(c: &HouseConfig) -> Option<&'static str> {
        match c.validate() {
            Err(HouseError::Config { field, .. }) => Some(field),
            _ => None,
        }
    }

    #[test]
    fn defaults_and_preset_are_valid() {
        assert_eq!(HouseConfig::default().validate(), Ok(()));
        assert_eq!(HouseConfig::robothor_like().validate(), Ok(()));
        let sampled = HouseConfig {
            wall_height_m: None,
            ..HouseConfig::default()
        };
        assert_eq!(sampled.validate(), Ok(()));
    }

    #[test]
    fn each_bad_field_is_named_with_its_value() {
        let d = HouseConfig::default;
        let cases: Vec<(HouseConfig, &str)> = vec![
            (
                HouseConfig {
                    rooms_min: 0,
                    ..d()
                },
                "rooms_min",
            ),
            (
                HouseConfig {
                    rooms_max: 11,
                    ..d()
                },
                "rooms_max",
            ),
            (
                HouseConfig {
                    rooms_min: 6,
                    rooms_max: 5,
                    ..d()
                },
                "rooms_min",
            ),
            (
                HouseConfig {
                    wall_thickness_m: 0.05,
                    ..d()
                },
                "wall_thickness_m",
            ),
            (
                HouseConfig {
                    wall_thickness_m: f64::NAN,
                    ..d()
                },
                "wall_thickness_m",
            ),
            (
                HouseConfig {
                    door_width_m: [0.8, 1.0],
                    ..d()
                },
                "door_width_m",
            ),
            (
                HouseConfig {
                    door_width_m: [1.1, 1.0],
                    ..d()
                },
                "door_width_m",
            ),
            (
                HouseConfig {
                    door_width_m: [0.9, f64::INFINITY],
                    ..d()
                },
                "door_width_m",
            ),
            (
                HouseConfig {
                    cell_size_m: [1.0, 2.0],
                    ..d()
                },
                "cell_size_m",
            ),
            (
                HouseConfig {
                    cell_size_m: [2.0, 1.8],
                    ..d()
                },
                "cell_size_m",
            ),
            (
                HouseConfig {
                    cell_size_m: [f64::NAN, 2.0],
                    ..d()
                },
                "cell_size_m",
            ),
            (
                HouseConfig {
                    max_lights: 9,
                    ..d()
                },
                "max_lights",
            ),
            (
                HouseConfig {
                    max_lights: 0,
                    ..d()
                },
                "max_lights",
            ),
            (
                HouseConfig {
                    door_height_m: 2.5,
                    ..d()
                },
                "door_height_m",
            ),
            (
                HouseConfig {
                    door_height_m: 0.5,
                    ..d()
                },
                "door_height_m",
            ),
            (
                HouseConfig {
                    wall_height_m: Some(f64::NAN),
                    ..d()
                },
                "wall_height_m",
            ),
            (
                HouseConfig {
                    robot_radius_m: 0.0,
                    ..d()
                },
                "robot_radius_m",
            ),
            (
                HouseConfig {
                    robot_radius_m: 0.45,
                    ..d()
                },
                "door_width_m",
            ),
        ];
        for (c, want) in cases {
            assert_eq!(field_of(&c), Some(want), "{c:?}");
        }
        let msg = HouseConfig {
            rooms_max: 11,
            ..d()
        }
        .validate()
        .map_err(|e| e.to_string());
        assert_eq!(
            msg,
            Err("house config: rooms_max = 11: must be in 1..=10".to_string())
        );
    }

    #[test]
    fn cell_size_bound_follows_door_width() {
        // 1.2 m door + 2 jambs (0.1) + wall (0.12) + 2 end margins (0.1) = 1.52 m
        let ok = HouseConfig {
            cell_size_m: [1.521, 2.0],
            ..HouseConfig::default()
        };
        assert_eq!(ok.validate(), Ok(()));
        let bad = HouseConfig {
            cell_size_m: [1.519, 2.0],
            ..HouseConfig::default()
        };
        assert_eq!(field_of(&bad), Some("cell_size_m"));
    }
}
