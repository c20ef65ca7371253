//! The robot: a URDF description (parsed with urdf-rs) turned into an MJCF body with wheel
//! actuators and an egocentric camera.
//!
//! Conventions the URDF must follow (checked on load, errors name the file and element):
//! - links form a tree; the root link becomes the free-floating base `robot_<root>`;
//! - joints `left_wheel_joint` and `right_wheel_joint` (continuous, axis +y) drive the wheels;
//!   links whose name ends in `caster` are frictionless casters;
//! - joint `camera_tilt` (revolute about +y, angle = pitch, positive looking down) carries the
//!   link `camera_link`, whose origin is the camera's optical centre, looking along +x.
//!
//! Like MuJoCo's `model/car/car.xml`, the wheels are combined by fixed tendons `robot_forward`
//! (½ left + ½ right) and `robot_turn` (−½ left + ½ right); each tendon has a velocity actuator
//! whose control is the tendon's target rate in rad/s. A position actuator holds the tilt.

use super::xml::{num, nums, rgba, Writer};
use crate::house::geometry::{euler_quat, yaw_quat};
use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;
use std::path::Path;

/// The built-in LoCoBot-like robot (`models/locobot.urdf`).
pub const BUILTIN_URDF: &str = include_str!("../../models/locobot.urdf");

/// AI2-THOR's vertical field of view (degrees) of the LoCoBot camera.
pub const VFOV_DEG: f64 = 63.453048;
/// AI2-THOR's render aspect (400 × 300).
pub const ASPECT: f64 = 4.0 / 3.0;

/// Robot dimensions derived from the URDF (read-only summary; units in the names).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct RobotSpec {
    /// Radius of the base disc (m), the largest collision cylinder of the root link.
    pub base_radius_m: f64,
    /// Wheel radius (m).
    pub wheel_radius_m: f64,
    /// Distance between the two wheel contact points (m).
    pub wheel_track_m: f64,
    /// Camera optical centre above the floor at zero pitch (m).
    pub camera_height_m: f64,
    /// Camera optical centre ahead of the base centre (m).
    pub camera_forward_m: f64,
    /// Lowest pitch (most "up"), degrees (negative = up).
    pub pitch_min_deg: f64,
    /// Highest pitch (most "down"), degrees.
    pub pitch_max_deg: f64,
    /// Total mass (kg).
    pub mass_kg: f64,
}

/// Why a URDF could not be used.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum RobotError {
    /// The file could not be read.
    #[error("{path}: cannot read robot URDF: {error}")]
    Io {
        /// The file.
        path: String,
        /// The cause.
        error: std::io::Error,
    },
    /// urdf-rs could not parse it.
    #[error("{origin}: malformed URDF: {message}")]
    Parse {
        /// File or description of the source.
        origin: String,
        /// Parser message.
        message: String,
    },
    /// It parsed but breaks one of the conventions above.
    #[error("{origin}: {what}")]
    Convention {
        /// File or description of the source.
        origin: String,
        /// What is wrong (names the element and value).
        what: String,
    },
}

/// A parsed, checked robot.
#[derive(Debug, Clone)]
pub struct Robot {
    urdf: urdf_rs::Robot,
    root: String,
    /// Dimensions derived from the URDF.
    pub spec: RobotSpec,
}

/// URDF roll-pitch-yaw (fixed axes x, then y, then z; radians) as a quaternion (w, x, y, z).
fn rpy_quat(rpy: [f64; 3]) -> [f64; 4] {
    euler_quat(rpy.map(f64::to_degrees))
}

fn geom_attrs(
    g: &urdf_rs::Geometry,
    origin: &str,
    link: &str,
) -> Result<Vec<(&'static str, String)>, RobotError> {
    Ok(match g {
        urdf_rs::Geometry::Box { size } => vec![
            ("type", "box".into()),
            ("size", nums(&[size[0] / 2.0, size[1] / 2.0, size[2] / 2.0])),
        ],
        urdf_rs::Geometry::Cylinder { radius, length } => vec![
            ("type", "cylinder".into()),
            ("size", nums(&[*radius, length / 2.0])),
        ],
        urdf_rs::Geometry::Capsule { radius, length } => vec![
            ("type", "capsule".into()),
            ("size", nums(&[*radius, length / 2.0])),
        ],
        urdf_rs::Geometry::Sphere { radius } => {
            vec![("type", "sphere".into()), ("size", num(*radius))]
        }
        urdf_rs::Geometry::Mesh { filename, .. } => {
            return Err(RobotError::Convention {
                origin: origin.to_string(),
                what: format!(
                    "link '{link}': mesh geometry '{filename}' is not supported (use primitives)"
                ),
            })
        }
    })
}

fn pose_attrs(p: &urdf_rs::Pose) -> Vec<(&'static str, String)> {
    vec![("pos", nums(&p.xyz.0)), ("quat", nums(&rpy_quat(p.rpy.0)))]
}

impl Robot {
    /// The built-in robot.
    ///
    /// # Panics
    /// Never in practice: the built-in URDF is checked by the test suite.
    pub fn builtin() -> Robot {
        Robot::from_urdf_str(BUILTIN_URDF, "models/locobot.urdf").expect("built-in URDF is valid")
    }

    /// Loads a robot from a URDF file.
    ///
    /// # Errors
    /// Unreadable file, malformed URDF, or a broken convention (see the module doc).
    pub fn from_path(path: &Path) -> Result<Robot, RobotError> {
        let text = std::fs::read_to_string(path).map_err(|error| RobotError::Io {
            path: path.display().to_string(),
            error,
        })?;
        Robot::from_urdf_str(&text, &path.display().to_string())
    }

    /// Parses and checks URDF text; `origin` names the source in errors.
    ///
    /// # Errors
    /// Malformed URDF, or a broken convention (see the module doc).
    pub fn from_urdf_str(text: &str, origin: &str) -> Result<Robot, RobotError> {
        let urdf = urdf_rs::read_from_string(text).map_err(|e| RobotError::Parse {
            origin: origin.to_string(),
            message: e.to_string(),
        })?;
        let conv = |what: String| RobotError::Convention {
            origin: origin.to_string(),
            what,
        };
        let links: BTreeMap<&str, &urdf_rs::Link> =
            urdf.links.iter().map(|l| (l.name.as_str(), l)).collect();
        if links.len() != urdf.links.len() {
            return Err(conv("duplicate link names".into()));
        }
        let mut children = BTreeMap::new();
        for j in &urdf.joints {
            for end in [&j.parent.link, &j.child.link] {
                if !links.contains_key(end.as_str()) {
                    return Err(conv(format!(
                        "joint '{}' names unknown link '{end}'",
                        j.name
                    )));
                }
            }
            if children.insert(j.child.link.as_str(), j).is_some() {
                return Err(conv(format!(
                    "link '{}' has two parent joints",
                    j.child.link
                )));
            }
            match j.joint_type {
                urdf_rs::JointType::Fixed
                | urdf_rs::JointType::Continuous
                | urdf_rs::JointType::Revolute => {}
                ref t => {
                    return Err(conv(format!(
                        "joint '{}' has unsupported type {t:?} (fixed, continuous, revolute)",
                        j.name
                    )))
                }
            }
        }
        let roots: Vec<&str> = links
            .keys()
            .copied()
            .filter(|l| !children.contains_key(l))
            .collect();
        let [root] = roots.as_slice() else {
            return Err(conv(format!("links must form one tree; roots: {roots:?}")));
        };
        let joint = |name: &str| {
            urdf.joints
                .iter()
                .find(|j| j.name == name)
                .ok_or_else(|| conv(format!("missing joint '{name}'")))
        };
        let lw = joint("left_wheel_joint")?;
        let rw = joint("right_wheel_joint")?;
        let tilt = joint("camera_tilt")?;
        for j in [lw, rw, tilt] {
            let a = j.axis.xyz.0;
            if (a[0].abs() + a[2].abs()) > 1e-9 || (a[1] - 1.0).abs() > 1e-9 {
                return Err(conv(format!(
                    "joint '{}' must have axis 0 1 0, has {a:?}",
                    j.name
                )));
            }
        }
        if tilt.child.link != "camera_link" {
            return Err(conv(format!(
                "joint 'camera_tilt' must carry link 'camera_link', carries '{}'",
                tilt.child.link
            )));
        }
        if tilt.joint_type != urdf_rs::JointType::Revolute || tilt.limit.lower >= tilt.limit.upper {
            return Err(conv(
                "joint 'camera_tilt' must be revolute with lower < upper".into(),
            ));
        }
        // wheel radius: the wheel link's collision cylinder
        let cyl_radius = |link: &str| {
            links[link].collision.iter().find_map(|c| match c.geometry {
                urdf_rs::Geometry::Cylinder { radius, .. } => Some(radius),
                _ => None,
            })
        };
        let wheel_radius_m = cyl_radius(&lw.child.link).ok_or_else(|| {
            conv(format!(
                "wheel link '{}' has no collision cylinder",
                lw.child.link
            ))
        })?;
        let base_radius_m = cyl_radius(root).ok_or_else(|| {
            conv(format!(
                "root link '{root}' has no collision cylinder (base disc)"
            ))
        })?;
        let wheel_track_m = (lw.origin.xyz[1] - rw.origin.xyz[1]).abs();
        if wheel_track_m < 1e-3 || lw.origin.xyz[1] <= rw.origin.xyz[1] {
            return Err(conv(
                "left wheel must be at +y and right wheel at −y".into(),
            ));
        }
        // camera position: chain of joint origins from the root to camera_link
        let mut cam = [0.0; 3];
        let mut link = "camera_link";
        while let Some(j) = children.get(link) {
            if j.origin.rpy.0.iter().any(|a| a.abs() > 1e-9) && link != "camera_link" {
                return Err(conv(format!(
                    "joint '{}' above the camera must not rotate",
                    j.name
                )));
            }
            for (c, o) in cam.iter_mut().zip(j.origin.xyz.0) {
                *c += o;
            }
            link = j.parent.link.as_str();
        }
        for l in &urdf.links {
            for g in l
                .visual
                .iter()
                .map(|v| &v.geometry)
                .chain(l.collision.iter().map(|c| &c.geometry))
            {
                geom_attrs(g, origin, &l.name)?;
            }
        }
        let mass_kg = urdf.links.iter().map(|l| l.inertial.mass.value).sum();
        let spec = RobotSpec {
            base_radius_m,
            wheel_radius_m,
            wheel_track_m,
            camera_height_m: cam[2],
            camera_forward_m: cam[0],
            pitch_min_deg: tilt.limit.lower.to_degrees(),
            pitch_max_deg: tilt.limit.upper.to_degrees(),
            mass_kg,
        };
        Ok(Robot {
            root: root.to_string(),
            urdf,
            spec,
        })
    }

    /// Writes the robot's body tree into `<worldbody>`, its base at floor position (x, y) with
    /// heading `yaw_deg`, its continuous (wheel) joints with `wheel_armature` (kg·m²) where
    /// given, and its camera named `robot_camera`.
    pub fn write_body(
        &self,
        w: &mut Writer,
        x: f64,
        y: f64,
        yaw_deg: f64,
        wheel_armature: Option<f64>,
    ) {
        let pos = nums(&[x, y, 0.0]);
        let quat = nums(&yaw_quat(yaw_deg));
        let attrs = vec![("pos", pos), ("quat", quat)];
        self.write_link(w, &self.root, attrs, None, wheel_armature);
    }

    fn write_link(
        &self,
        w: &mut Writer,
        name: &str,
        mut attrs: Vec<(&'static str, String)>,
        joint: Option<&urdf_rs::Joint>,
        wheel_armature: Option<f64>,
    ) {
        let Some(link) = self.urdf.links.iter().find(|l| l.name == name) else {
            return;
        };
        attrs.insert(0, ("name", format!("robot_{name}")));
        w.open("body", &attrs);
        match joint {
            None => w.leaf("freejoint", &[("name", "robot_root".into())]),
            Some(j) if j.joint_type == urdf_rs::JointType::Fixed => {}
            Some(j) => {
                let mut a = vec![
                    ("name", format!("robot_{}", j.name)),
                    ("type", "hinge".to_string()),
                    ("axis", nums(&j.axis.xyz.0)),
                ];
                if j.joint_type == urdf_rs::JointType::Revolute {
                    a.push(("range", nums(&[j.limit.lower, j.limit.upper])));
                }
                if let Some(d) = &j.dynamics {
                    a.push(("damping", num(d.damping)));
                }
                if let Some(arm) = wheel_armature {
                    if j.joint_type == urdf_rs::JointType::Continuous {
                        a.push(("armature", num(arm)));
                    }
                }
                w.leaf("joint", &a);
            }
        }
        let inertial = &link.inertial;
        let i = &inertial.inertia;
        w.leaf(
            "inertial",
            &[
                ("pos", nums(&inertial.origin.xyz.0)),
                ("mass", num(inertial.mass.value.max(1e-4))),
                (
                    "fullinertia",
                    nums(&[i.ixx, i.iyy, i.izz, i.ixy, i.ixz, i.iyz]),
                ),
            ],
        );
        let caster = name.ends_with("caster");
        for (k, v) in link.visual.iter().enumerate() {
            // shapes were checked in from_urdf_str
            let Ok(mut a) = geom_attrs(&v.geometry, "", name) else {
                continue;
            };
            a.insert(0, ("name", format!("robot_{name}_vis{k}")));
            a.push(("class", "robot_visual".into()));
            a.extend(pose_attrs(&v.origin));
            if let Some(c) = v.material.as_ref().and_then(|m| m.color.as_ref()) {
                let c = c.rgba.0;
                a.push((
                    "rgba",
                    rgba([c[0] as f32, c[1] as f32, c[2] as f32, c[3] as f32]),
                ));
            }
            w.leaf("geom", &a);
        }
        for (k, c) in link.collision.iter().enumerate() {
            let Ok(mut a) = geom_attrs(&c.geometry, "", name) else {
                continue;
            };
            a.insert(0, ("name", format!("robot_{name}_col{k}")));
            a.push((
                "class",
                if caster {
                    "robot_caster"
                } else {
                    "robot_collision"
                }
                .into(),
            ));
            a.extend(pose_attrs(&c.origin));
            w.leaf("geom", &a);
        }
        if name == "camera_link" {
            let t = (VFOV_DEG.to_radians() / 2.0).tan();
            w.leaf(
                "camera",
                &[
                    ("name", "robot_camera".into()),
                    ("pos", "0 0 0".into()),
                    ("xyaxes", "0 -1 0 0 0 1".into()),
                    ("focal", "1 1".into()),
                    ("sensorsize", nums(&[2.0 * t * ASPECT, 2.0 * t])),
                    ("resolution", "400 300".into()),
                ],
            );
        }
        for j in self.urdf.joints.iter().filter(|j| j.parent.link == name) {
            self.write_link(
                w,
                &j.child.link,
                pose_attrs(&j.origin),
                Some(j),
                wheel_armature,
            );
        }
        w.close("body");
    }

    /// Writes the `<default>` classes the robot's geoms use (inside `<default>`).
    pub fn write_defaults(w: &mut Writer) {
        w.open("default", &[("class", "robot_visual".into())]);
        w.leaf(
            "geom",
            &[
                ("contype", "0".into()),
                ("conaffinity", "0".into()),
                ("group", "2".into()),
                ("density", "0".into()),
            ],
        );
        w.close("default");
        w.open("default", &[("class", "robot_collision".into())]);
        w.leaf(
            "geom",
            &[
                ("group", "3".into()),
                ("contype", "2".into()),
                ("conaffinity", "1".into()),
                ("friction", "1.2 0.01 0.001".into()),
                ("density", "0".into()),
                ("rgba", "0.8 0.2 0.2 0.4".into()),
            ],
        );
        w.close("default");
        w.open("default", &[("class", "robot_caster".into())]);
        w.leaf(
            "geom",
            &[
                ("group", "3".into()),
                ("contype", "2".into()),
                ("conaffinity", "1".into()),
                ("condim", "1".into()),
                ("priority", "1".into()),
                ("density", "0".into()),
                ("rgba", "0.8 0.2 0.2 0.4".into()),
            ],
        );
        w.close("default");
    }

    /// Writes the `<tendon>` and `<actuator>` sections.
    pub fn write_actuators(&self, w: &mut Writer) {
        w.open("tendon", &[]);
        for (name, l, r) in [("robot_forward", 0.5, 0.5), ("robot_turn", -0.5, 0.5)] {
            w.open("fixed", &[("name", name.into())]);
            w.leaf(
                "joint",
                &[("joint", "robot_left_wheel_joint".into()), ("coef", num(l))],
            );
            w.leaf(
                "joint",
                &[
                    ("joint", "robot_right_wheel_joint".into()),
                    ("coef", num(r)),
                ],
            );
            w.close("fixed");
        }
        w.close("tendon");
        w.open("actuator", &[]);
        for name in ["robot_forward", "robot_turn"] {
            w.leaf(
                "velocity",
                &[
                    ("name", name.into()),
                    ("tendon", name.into()),
                    ("kv", "0.4".into()),
                    ("ctrlrange", "-40 40".into()),
                    ("forcerange", "-3 3".into()),
                ],
            );
        }
        w.leaf(
            "position",
            &[
                ("name", "robot_tilt".into()),
                ("joint", "robot_camera_tilt".into()),
                ("kp", "4".into()),
                ("kv", "0.3".into()),
                (
                    "ctrlrange",
                    nums(&[
                        self.spec.pitch_min_deg.to_radians(),
                        self.spec.pitch_max_deg.to_radians(),
                    ]),
                ),
            ],
        );
        w.close("actuator");
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn builtin_robot_has_locobot_dimensions() {
        let r = Robot::builtin();
        assert!((r.spec.base_radius_m - 0.18).abs() < 1e-9);
        assert!((r.spec.camera_height_m - 0.8698).abs() < 1e-9);
        assert!((r.spec.wheel_radius_m - 0.035).abs() < 1e-9);
        assert!((r.spec.wheel_track_m - 0.23).abs() < 1e-9);
        assert!((r.spec.pitch_min_deg + 30.0).abs() < 1e-4);
        assert!((r.spec.pitch_max_deg - 60.0).abs() < 1e-4);
    }

    #[test]
    fn malformed_urdf_is_a_clear_error() {
        let e = Robot::from_urdf_str("<robot name='x'><link name='a'>", "bad.urdf").unwrap_err();
        assert!(e.to_string().starts_with("bad.urdf: malformed URDF"), "{e}");
        let no_tilt = BUILTIN_URDF.replace("camera_tilt", "camera_pan");
        let e = Robot::from_urdf_str(&no_tilt, "x.urdf").unwrap_err();
        assert_eq!(e.to_string(), "x.urdf: missing joint 'camera_tilt'");
        let bad_link =
            BUILTIN_URDF.replace("<child link=\"left_wheel\"/>", "<child link=\"nowhere\"/>");
        let e = Robot::from_urdf_str(&bad_link, "y.urdf").unwrap_err();
        assert!(e.to_string().contains("unknown link 'nowhere'"), "{e}");
    }

    #[test]
    fn rpy_quaternion_rotates_like_urdf() {
        // roll of 90° maps +y to +z
        let q = rpy_quat([std::f64::consts::FRAC_PI_2, 0.0, 0.0]);
        let s = std::f64::consts::FRAC_1_SQRT_2;
        assert!((q[0] - s).abs() < 1e-12 && (q[1] - s).abs() < 1e-12);
        let q = rpy_quat([0.0, 0.0, 0.3]);
        assert!((q[3] - 0.15f64.sin()).abs() < 1e-12);
    }
}
