//! The compiled, immutable `World` of one house: the MuJoCo model, the map from every geom to
//! its owner (wall, door, object, floor, robot), and the robot's element ids, resolved once.
//! Like MuJoCo's mjModel/mjData split, a `World` is shared read-only (`Arc`) and each env owns
//! its own `MjData`.

use crate::house::{HouseSpec, Pose};
use crate::mjcf::robot::{Robot, RobotSpec};
use crate::mjcf::{emit, EmitOptions};
use mujoco_rs::prelude::*;
use mujoco_rs::wrappers::mj_model::traits::ModelType;
use std::sync::Arc;

/// Why a world could not be built.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum SimError {
    /// MuJoCo rejected the emitted MJCF.
    #[error("house {house}: MuJoCo could not compile the MJCF: {message}")]
    Compile {
        /// House id.
        house: String,
        /// MuJoCo's message.
        message: String,
    },
    /// An element the simulator needs is missing from the model.
    #[error("house {house}: the model has no {kind} named '{name}'")]
    Missing {
        /// House id.
        house: String,
        /// Element kind.
        kind: &'static str,
        /// Element name.
        name: String,
    },
}

/// Compiles MJCF text once to check it: `Ok(None)` when MuJoCo compiles it with no warning,
/// `Ok(Some(warning))` when it compiles with one, `Err(message)` when it does not compile.
pub fn compile_check(xml: &str) -> Result<Option<String>, String> {
    use mujoco_rs::mujoco_c::{mj_deleteModel, mj_loadXML};
    let mut vfs = mujoco_rs::wrappers::mj_auxiliary::MjVfs::new();
    vfs.add_from_buffer("model.xml", xml.as_bytes())
        .map_err(|e| e.to_string())?;
    let mut buf = [0 as std::os::raw::c_char; 1000];
    let name = c"model.xml";
    // SAFETY: `name` and `vfs` outlive the call; MuJoCo NUL-terminates what it writes to `buf`.
    let m = unsafe { mj_loadXML(name.as_ptr(), vfs.ffi(), buf.as_mut_ptr(), buf.len() as i32) };
    // SAFETY: `buf` holds a NUL-terminated string (zero-initialised, MuJoCo terminates it).
    let msg = unsafe { std::ffi::CStr::from_ptr(buf.as_ptr()) }
        .to_string_lossy()
        .trim()
        .to_string();
    if m.is_null() {
        return Err(msg);
    }
    // SAFETY: `m` was returned by mj_loadXML and is not used afterwards.
    unsafe { mj_deleteModel(m) };
    Ok((!msg.is_empty()).then_some(msg))
}

/// What a geom belongs to.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum GeomOwner {
    /// The floor (collision plane or a room's floor tile).
    Floor,
    /// A room's ceiling tile.
    Ceiling,
    /// A wall, by id.
    Wall(String),
    /// A door, frame or other opening part, by id.
    Door(String),
    /// A placed object, by index into `HouseSpec::objects`.
    Object(usize),
    /// The robot.
    Robot,
}

/// Indices of the robot's elements in the model.
#[derive(Debug, Clone, Copy)]
pub struct RobotIds {
    /// qpos address of the free joint (x, y, z, qw, qx, qy, qz).
    pub root_qpos: usize,
    /// qvel address of the free joint.
    pub root_qvel: usize,
    /// qpos address of the camera tilt joint.
    pub tilt_qpos: usize,
    /// qvel address of the camera tilt joint.
    pub tilt_qvel: usize,
    /// qpos addresses of the left and right wheel joints.
    pub wheel_qpos: [usize; 2],
    /// qvel addresses of the left and right wheel joints.
    pub wheel_qvel: [usize; 2],
    /// Actuator ids: forward tendon, turn tendon, tilt.
    pub actuators: [usize; 3],
    /// Body id of the base.
    pub base_body: usize,
    /// Camera id.
    pub camera: usize,
}

/// A compiled house with its robot (see the module doc).
pub struct World {
    /// The compiled model, shared by all envs of this house.
    pub model: Arc<MjModel>,
    /// The house it was built from.
    pub house: HouseSpec,
    /// Robot dimensions.
    pub robot: RobotSpec,
    /// Owner of each geom, indexed by geom id.
    pub geom_owner: Vec<GeomOwner>,
    /// Robot element ids.
    pub ids: RobotIds,
}

impl std::fmt::Debug for World {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(
            f,
            "World({}, {} geoms)",
            self.house.id,
            self.geom_owner.len()
        )
    }
}

impl World {
    /// Emits and compiles `house` with `robot`.
    ///
    /// # Errors
    /// MuJoCo rejects the MJCF, or a robot element is missing.
    pub fn build(house: HouseSpec, robot: &Robot, opts: &EmitOptions) -> Result<World, SimError> {
        let xml = emit(&house, robot, opts);
        World::from_xml(house, robot.spec, &xml)
    }

    /// Compiles already-emitted MJCF for `house`.
    ///
    /// # Errors
    /// As [`World::build`].
    pub fn from_xml(house: HouseSpec, robot: RobotSpec, xml: &str) -> Result<World, SimError> {
        let model = MjModel::from_xml_string(xml).map_err(|e| SimError::Compile {
            house: house.id.clone(),
            message: e.to_string(),
        })?;
        let object_index: std::collections::BTreeMap<&str, usize> = house
            .objects
            .iter()
            .enumerate()
            .map(|(i, o)| (o.id.as_str(), i))
            .collect();
        let ngeom = model.ffi().ngeom as usize;
        let geom_owner = (0..ngeom)
            .map(|g| {
                let name = model.id_to_name(MjtObjBase::mjOBJ_GEOM, g).unwrap_or("");
                let owner = name.split("__").next().unwrap_or("");
                if name == "floor_plane" || owner.starts_with("floor_") {
                    GeomOwner::Floor
                } else if owner.starts_with("ceiling_") {
                    GeomOwner::Ceiling
                } else if owner.starts_with("wall_") {
                    GeomOwner::Wall(owner.to_string())
                } else if owner.starts_with("door_") {
                    GeomOwner::Door(owner.to_string())
                } else if let Some(&i) = object_index.get(owner) {
                    GeomOwner::Object(i)
                } else {
                    GeomOwner::Robot
                }
            })
            .collect();
        let id = |kind: MjtObjBase, kname: &'static str, name: &str| {
            model
                .name_to_id(kind, name)
                .ok_or_else(|| SimError::Missing {
                    house: house.id.clone(),
                    kind: kname,
                    name: name.to_string(),
                })
        };
        let joint = |name: &str| -> Result<(usize, usize), SimError> {
            let j = id(MjtObjBase::mjOBJ_JOINT, "joint", name)?;
            let m = model.ffi();
            // SAFETY: j < njnt, checked by name_to_id.
            unsafe {
                Ok((
                    *m.jnt_qposadr.add(j) as usize,
                    *m.jnt_dofadr.add(j) as usize,
                ))
            }
        };
        let root = joint("robot_root")?;
        let tilt = joint("robot_camera_tilt")?;
        let lw = joint("robot_left_wheel_joint")?;
        let rw = joint("robot_right_wheel_joint")?;
        let ids = RobotIds {
            root_qpos: root.0,
            root_qvel: root.1,
            tilt_qpos: tilt.0,
            tilt_qvel: tilt.1,
            wheel_qpos: [lw.0, rw.0],
            wheel_qvel: [lw.1, rw.1],
            actuators: [
                id(MjtObjBase::mjOBJ_ACTUATOR, "actuator", "robot_forward")?,
                id(MjtObjBase::mjOBJ_ACTUATOR, "actuator", "robot_turn")?,
                id(MjtObjBase::mjOBJ_ACTUATOR, "actuator", "robot_tilt")?,
            ],
            base_body: id(MjtObjBase::mjOBJ_BODY, "body", "robot_base_link")?,
            camera: id(MjtObjBase::mjOBJ_CAMERA, "camera", "robot_camera")?,
        };
        Ok(World {
            model: Arc::new(model),
            house,
            robot,
            geom_owner,
            ids,
        })
    }

    /// A fresh `MjData` for this world, robot at the house's start pose.
    pub fn make_data(&self) -> MjData<Arc<MjModel>> {
        let mut d = MjData::new(self.model.clone());
        self.reset_data(&mut d, self.house.start_pose);
        d
    }

    /// Resets `d` completely (`mj_resetData`: time, velocities, controls, solver warm start)
    /// and places the robot at `pose`, so an episode never depends on what ran before it.
    pub fn reset_data<M: ModelType>(&self, d: &mut MjData<M>, pose: Pose) {
        d.reset();
        self.set_pose(d, pose);
    }

    /// Teleports the robot to `pose` at rest (zero velocities, tilt held at the pitch) and
    /// recomputes kinematics, so the camera can render from there.
    pub fn set_pose<M: ModelType>(&self, d: &mut MjData<M>, pose: Pose) {
        let ids = self.ids;
        let yaw = pose.yaw_deg.to_radians();
        let pitch = pose.pitch_deg.to_radians();
        {
            let q = d.qpos_mut();
            q[ids.root_qpos..ids.root_qpos + 7].copy_from_slice(&[
                pose.x,
                pose.y,
                0.0,
                (yaw / 2.0).cos(),
                0.0,
                0.0,
                (yaw / 2.0).sin(),
            ]);
            q[ids.tilt_qpos] = pitch;
        }
        d.qvel_mut().iter_mut().for_each(|v| *v = 0.0);
        {
            let c = d.ctrl_mut();
            c[ids.actuators[0]] = 0.0;
            c[ids.actuators[1]] = 0.0;
            c[ids.actuators[2]] = pitch;
        }
        d.forward();
    }

    /// The robot's current pose read from `d`.
    pub fn pose<M: ModelType>(&self, d: &MjData<M>) -> Pose {
        let q = d.qpos();
        let r = &q[self.ids.root_qpos..self.ids.root_qpos + 7];
        // heading of the body x axis
        let (w, x, y, z) = (r[3], r[4], r[5], r[6]);
        let yaw = (2.0 * (w * z + x * y)).atan2(1.0 - 2.0 * (y * y + z * z));
        Pose {
            x: r[0],
            y: r[1],
            yaw_deg: yaw.to_degrees(),
            pitch_deg: q[self.ids.tilt_qpos].to_degrees(),
        }
    }
}
