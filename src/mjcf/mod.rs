//! MJCF emission: `HouseSpec` + robot → one MJCF document (a pure function of its inputs, so the
//! same house gives byte-identical XML).
//!
//! Geom naming scheme (the simulator maps every geom back to its owner through it):
//! `<owner>__<kind><k>`, where `<owner>` is a wall id (`wall_003`), door id (`door_01`), object
//! id (`obj_0007`), `floor_r<room>` / `ceiling_r<room>`, or `robot_<link>` for the robot, and
//! `<kind><k>` numbers the owner's geoms (`b` static box, `p` part, `k` floor/ceiling tile).
//! The one collision plane is `floor_plane`.
//!
//! Geom groups: 0 house geometry (walls, doors, objects, floors), 1 ceilings (hidden from
//! bird's-eye views), 2 robot visuals (hidden from the robot's own camera), 3 collision-only
//! geoms (never rendered). Render settings follow `docs/houses-and-rendering.md#render-quality`:
//! no multisampling, no shadows, coarse tessellation.

pub mod robot;
pub mod xml;

use crate::house::geometry::{row_spans, static_boxes};
use crate::house::{HouseSpec, Part, Pose, Shape};
use robot::Robot;
use xml::{num, nums, rgba, Writer};

/// Render-quality presets written into `<visual><quality>` and the lights.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Quality {
    /// promptnav's fast settings (`docs/houses-and-rendering.md#render-quality`): no multisampling,
    /// no shadows, coarse tessellation — about 3× faster on a CPU.
    #[default]
    Fast,
    /// MuJoCo's own defaults (4× multisampling, shadows, fine tessellation): what a plain
    /// MJCF renders with, used as the peer baseline.
    MujocoDefault,
    /// Pretty pictures: multisampling, shadows from the lights, fine tessellation.
    Pretty,
}

impl Quality {
    /// Parses `fast`, `default` (or `mujoco-default`) or `pretty`.
    pub fn parse(s: &str) -> Option<Quality> {
        match s {
            "fast" => Some(Quality::Fast),
            "default" | "mujoco-default" => Some(Quality::MujocoDefault),
            "pretty" => Some(Quality::Pretty),
            _ => None,
        }
    }
}

/// How MuJoCo integrates the robot: its time step, and the reflected rotor inertia
/// (`armature`) of the wheel joints. Recorded by training runs and evaluations, which refuse
/// to mix profiles (`docs/decisions.md#physics-profiles`).
#[derive(
    Debug,
    Clone,
    Copy,
    PartialEq,
    Eq,
    Default,
    serde::Serialize,
    serde::Deserialize,
    clap::ValueEnum,
)]
#[serde(rename_all = "lowercase")]
pub enum Physics {
    /// A 0.01 s step and wheels without rotor inertia: the physics of every table published
    /// before the fast profile (the default).
    #[default]
    Reference,
    /// A 0.02 s step and wheel armature [`WHEEL_ARMATURE_KG_M2`]: about 2.4× fewer MuJoCo
    /// steps per action. Under the reference, a wheel's spin-down time constant (inertia
    /// 2·10⁻⁴ kg·m² over the drive's 0.1 N·m·s damping, 2 ms) is a fifth of the step, and the
    /// under-resolved wheels let the base lag them by up to 36 % while braking, whatever the
    /// solver settings; the lag shrinks as the step does. The rotor inertia slows that mode
    /// enough for a 0.02 s step, and a free move then takes the 0.61–0.64 s that the
    /// reference converges to at a 0.001 s step (0.80 s at its own).
    Fast,
}

/// The wheel joints' armature under [`Physics::Fast`] (kg·m²): ten times a wheel's own
/// inertia about its axle, the order of a small geared motor's rotor reflected through its
/// gearbox.
pub const WHEEL_ARMATURE_KG_M2: f64 = 0.002;

impl Physics {
    /// MuJoCo's time step (s).
    pub fn timestep_s(self) -> f64 {
        match self {
            Physics::Reference => 0.01,
            Physics::Fast => 0.02,
        }
    }

    /// The wheel joints' armature (kg·m²), `None` for none.
    pub fn wheel_armature_kg_m2(self) -> Option<f64> {
        match self {
            Physics::Reference => None,
            Physics::Fast => Some(WHEEL_ARMATURE_KG_M2),
        }
    }

    /// Parses `reference` or `fast`.
    pub fn parse(s: &str) -> Option<Physics> {
        match s {
            "reference" => Some(Physics::Reference),
            "fast" => Some(Physics::Fast),
            _ => None,
        }
    }
}

/// Options for [`emit`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct EmitOptions {
    /// Render-quality preset.
    pub quality: Quality,
    /// Offscreen buffer size (pixels); renders up to this size need no model copy.
    pub offscreen: (u32, u32),
    /// Robot pose; `None` uses the house's start pose.
    pub robot_pose: Option<Pose>,
    /// Time step and drive-train inertia.
    pub physics: Physics,
}

impl Default for EmitOptions {
    fn default() -> Self {
        EmitOptions {
            quality: Quality::Fast,
            offscreen: (400, 300),
            robot_pose: None,
            physics: Physics::Reference,
        }
    }
}

/// Splits a rectilinear polygon into axis-aligned rectangles `[x0, y0, x1, y1]` (horizontal
/// slabs between consecutive vertex y coordinates).
pub fn rectangles(polygon: &[[f64; 2]]) -> Vec<[f64; 4]> {
    let mut ys: Vec<f64> = polygon.iter().map(|p| p[1]).collect();
    ys.sort_by(f64::total_cmp);
    ys.dedup_by(|a, b| (*a - *b).abs() < 1e-9);
    ys.windows(2)
        .flat_map(|w| {
            row_spans(polygon, 0.5 * (w[0] + w[1]))
                .into_iter()
                .map(move |s| [s[0], w[0], s[1], w[1]])
        })
        .collect()
}

fn part_attrs(name: String, p: &Part) -> Vec<(&'static str, String)> {
    let (ty, size) = match p.shape {
        Shape::Box { half } => ("box", nums(&half)),
        Shape::Cylinder {
            radius,
            half_length,
        } => ("cylinder", nums(&[radius, half_length])),
        Shape::Capsule {
            radius,
            half_length,
        } => ("capsule", nums(&[radius, half_length])),
        Shape::Sphere { radius } => ("sphere", num(radius)),
        Shape::Ellipsoid { radii } => ("ellipsoid", nums(&radii)),
    };
    let mut a = vec![
        ("name", name),
        ("type", ty.to_string()),
        ("size", size),
        ("pos", nums(&p.pos)),
    ];
    if p.quat != [1.0, 0.0, 0.0, 0.0] {
        a.push(("quat", nums(&p.quat)));
    }
    a.push(("rgba", rgba(p.rgba)));
    a.push((
        "class",
        if p.collide { "solid" } else { "decor" }.to_string(),
    ));
    a
}

fn box_attrs(
    name: String,
    min: [f64; 3],
    max: [f64; 3],
    colour: [f32; 4],
    class: &str,
) -> Vec<(&'static str, String)> {
    vec![
        ("name", name),
        ("type", "box".into()),
        (
            "size",
            nums(&[
                (max[0] - min[0]) / 2.0,
                (max[1] - min[1]) / 2.0,
                (max[2] - min[2]) / 2.0,
            ]),
        ),
        (
            "pos",
            nums(&[
                (max[0] + min[0]) / 2.0,
                (max[1] + min[1]) / 2.0,
                (max[2] + min[2]) / 2.0,
            ]),
        ),
        ("rgba", rgba(colour)),
        ("class", class.into()),
    ]
}

/// The house lights written into the MJCF: MuJoCo's fixed-function renderer has eight GL
/// lights and keeps the first for its headlight, so it draws only seven of the model's
/// lights. An eighth (the generator's sun plus one per room for seven or more rooms) never
/// lit a pixel and raised `GL_INVALID_ENUM`, which MuJoCo then reported at the next
/// `mjr_makeContext` ("OpenGL error 0x500"). Frames are the same with it left out (tested).
pub const DRAWN_LIGHTS: usize = 7;

/// Emits the MJCF document for `house` with `robot` at its start pose (or `opts.robot_pose`).
pub fn emit(house: &HouseSpec, robot: &Robot, opts: &EmitOptions) -> String {
    let mut w = Writer::new();
    w.open("mujoco", &[("model", house.id.clone())]);
    w.comment(&format!(
        "promptnav house {} (seed {}, schema {}, room spec {})",
        house.id, house.seed, house.schema_version, house.room_spec
    ));
    w.leaf(
        "compiler",
        &[("angle", "radian".into()), ("autolimits", "true".into())],
    );
    w.leaf(
        "option",
        &[
            ("timestep", num(opts.physics.timestep_s())),
            ("integrator", "implicitfast".into()),
        ],
    );
    let b = house.bounds();
    let extent = ((b[2] - b[0]).hypot(b[3] - b[1]) * 0.5).max(1.0);
    w.leaf(
        "statistic",
        &[
            ("extent", num(extent)),
            (
                "center",
                nums(&[(b[0] + b[2]) / 2.0, (b[1] + b[3]) / 2.0, 1.0]),
            ),
        ],
    );
    w.open("visual", &[]);
    w.leaf(
        "global",
        &[
            ("offwidth", opts.offscreen.0.to_string()),
            ("offheight", opts.offscreen.1.to_string()),
        ],
    );
    match opts.quality {
        Quality::Fast => w.leaf(
            "quality",
            &[
                ("shadowsize", "0".into()),
                ("offsamples", "0".into()),
                ("numslices", "8".into()),
                ("numstacks", "4".into()),
                ("numquads", "1".into()),
            ],
        ),
        Quality::MujocoDefault => {}
        Quality::Pretty => w.leaf(
            "quality",
            &[
                ("shadowsize", "2048".into()),
                ("offsamples", "4".into()),
                ("numslices", "28".into()),
                ("numstacks", "16".into()),
            ],
        ),
    }
    w.leaf(
        "headlight",
        &[
            ("ambient", "0.35 0.35 0.35".into()),
            ("diffuse", "0.25 0.25 0.25".into()),
            ("specular", "0 0 0".into()),
        ],
    );
    w.leaf(
        "map",
        &[("znear", num(0.02 / extent)), ("zfar", num(60.0 / extent))],
    );
    w.leaf("rgba", &[("haze", "0 0 0 0".into())]);
    w.close("visual");

    w.open("asset", &[]);
    w.leaf(
        "material",
        &[
            ("name", "matte".into()),
            ("specular", "0.05".into()),
            ("shininess", "0.1".into()),
        ],
    );
    w.close("asset");

    w.open("default", &[]);
    w.leaf("geom", &[("material", "matte".into())]);
    for (class, attrs) in [
        (
            "solid",
            vec![("contype", "1"), ("conaffinity", "2"), ("group", "0")],
        ),
        (
            "decor",
            vec![("contype", "0"), ("conaffinity", "0"), ("group", "0")],
        ),
        (
            "ceiling",
            vec![("contype", "0"), ("conaffinity", "0"), ("group", "1")],
        ),
        (
            "floorplane",
            vec![("contype", "1"), ("conaffinity", "2"), ("group", "3")],
        ),
    ] {
        w.open("default", &[("class", class.into())]);
        let a: Vec<(&str, String)> = attrs.into_iter().map(|(k, v)| (k, v.to_string())).collect();
        w.leaf("geom", &a);
        w.close("default");
    }
    Robot::write_defaults(&mut w);
    w.close("default");

    w.open("worldbody", &[]);
    for (i, l) in house.lights.iter().take(DRAWN_LIGHTS).enumerate() {
        let d = l.diffuse.map(f64::from);
        w.leaf(
            "light",
            &[
                ("name", format!("light_{i}")),
                ("pos", nums(&l.pos)),
                ("dir", nums(&l.dir)),
                ("directional", l.directional.to_string()),
                ("diffuse", nums(&d)),
                ("specular", "0.05 0.05 0.05".into()),
                ("castshadow", (opts.quality != Quality::Fast).to_string()),
                (
                    "attenuation",
                    if l.directional {
                        "1 0 0"
                    } else {
                        "0.6 0.08 0.02"
                    }
                    .into(),
                ),
            ],
        );
    }
    w.leaf(
        "geom",
        &[
            ("name", "floor_plane".into()),
            ("type", "plane".into()),
            (
                "size",
                nums(&[(b[2] - b[0]) / 2.0 + 1.0, (b[3] - b[1]) / 2.0 + 1.0, 0.1]),
            ),
            (
                "pos",
                nums(&[(b[0] + b[2]) / 2.0, (b[1] + b[3]) / 2.0, 0.0]),
            ),
            ("class", "floorplane".into()),
        ],
    );
    for room in &house.rooms {
        for (k, r) in rectangles(&room.polygon).iter().enumerate() {
            w.leaf(
                "geom",
                &box_attrs(
                    format!("floor_r{}__k{k}", room.id),
                    [r[0], r[1], -0.02],
                    [r[2], r[3], 0.0],
                    room.floor_rgba,
                    "decor",
                ),
            );
            w.leaf(
                "geom",
                &box_attrs(
                    format!("ceiling_r{}__k{k}", room.id),
                    [r[0], r[1], house.wall_height_m],
                    [r[2], r[3], house.wall_height_m + 0.02],
                    room.wall_rgba,
                    "ceiling",
                ),
            );
        }
    }
    let mut counters = std::collections::BTreeMap::<&str, usize>::new();
    let boxes = static_boxes(house);
    for sb in &boxes {
        let k = counters.entry(sb.owner.as_str()).or_insert(0);
        w.leaf(
            "geom",
            &box_attrs(
                format!("{}__b{k}", sb.owner),
                sb.aabb.min,
                sb.aabb.max,
                sb.rgba,
                "solid",
            ),
        );
        *k += 1;
    }
    for door in &house.doors {
        for (k, p) in door.parts.iter().enumerate() {
            w.leaf("geom", &part_attrs(format!("{}__p{k}", door.id), p));
        }
    }
    for obj in &house.objects {
        for (k, p) in obj.parts.iter().enumerate() {
            w.leaf("geom", &part_attrs(format!("{}__p{k}", obj.id), p));
        }
    }
    let pose = opts.robot_pose.unwrap_or(house.start_pose);
    robot.write_body(
        &mut w,
        pose.x,
        pose.y,
        pose.yaw_deg,
        opts.physics.wheel_armature_kg_m2(),
    );
    w.close("worldbody");
    robot.write_actuators(&mut w);
    w.close("mujoco");
    w.finish()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn l_shaped_polygon_splits_into_two_rectangles() {
        let l = [
            [0.0, 0.0],
            [4.0, 0.0],
            [4.0, 2.0],
            [2.0, 2.0],
            [2.0, 3.0],
            [0.0, 3.0],
        ];
        let r = rectangles(&l);
        assert_eq!(r, vec![[0.0, 0.0, 4.0, 2.0], [0.0, 2.0, 2.0, 3.0]]);
        let area: f64 = r.iter().map(|q| (q[2] - q[0]) * (q[3] - q[1])).sum();
        assert_eq!(area, 10.0);
    }

    #[test]
    fn the_fast_profile_doubles_the_step_and_gives_only_the_wheels_armature() {
        let house = crate::house::fixture::single_room();
        let robot = Robot::builtin();
        let xml = |physics| {
            emit(
                &house,
                &robot,
                &EmitOptions {
                    physics,
                    ..EmitOptions::default()
                },
            )
        };
        let (reference, fast) = (xml(Physics::Reference), xml(Physics::Fast));
        assert!(reference.contains(r#"timestep="0.01""#), "{reference}");
        assert!(!reference.contains("armature"), "{reference}");
        assert!(fast.contains(r#"timestep="0.02""#), "{fast}");
        let armed: Vec<&str> = fast.lines().filter(|l| l.contains("armature")).collect();
        assert_eq!(armed.len(), 2, "{armed:?}");
        assert!(
            armed
                .iter()
                .all(|l| l.contains("wheel_joint") && l.contains(r#"armature="0.002""#)),
            "{armed:?}"
        );
        // nothing else differs
        let strip = |s: &str| {
            s.replace(r#" armature="0.002""#, "")
                .replace(r#"timestep="0.02""#, r#"timestep="0.01""#)
        };
        assert_eq!(strip(&fast), reference);
    }
}
