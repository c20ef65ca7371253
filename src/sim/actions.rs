//! The six discrete actions, carried out physically: each is a closed-loop controller over the
//! robot's wheel and tilt actuators, stepping MuJoCo until the target is reached, the robot is
//! blocked, or a timeout passes. A `Kinematic` mode (AI2-THOR semantics: sweep the base along
//! the move; on contact the action fails and the pose is unchanged) is selectable for parity
//! runs.
//!
//! Collisions are MuJoCo contacts between a robot geom and any non-floor geom; an action
//! "collided" if such a contact existed at any simulation step during it. MuJoCo warnings
//! (bad accelerations, which make MuJoCo reset the data) are reported, never hidden.

use super::world::{GeomOwner, World};
use mujoco_rs::prelude::*;
use mujoco_rs::wrappers::mj_model::traits::ModelType;
use serde::{Deserialize, Serialize};

pub use crate::task::action::{Action, Mode};

/// Action sizes and controller limits. Defaults are the paper's action sizes.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct ActionParams {
    /// MoveAhead distance (m). Default 0.25.
    pub step_m: f64,
    /// Rotation per RotateLeft/Right (degrees). Default 30.
    pub rotate_deg: f64,
    /// Tilt per LookUp/LookDown (degrees). Default 30.
    pub look_deg: f64,
    /// Top forward speed (m/s). Default 0.6.
    pub max_speed_mps: f64,
    /// Top turn rate (rad/s). Default 2.5.
    pub max_turn_rps: f64,
    /// Give up on an action after this much simulated time (s). Default 3.
    pub timeout_s: f64,
    /// Position tolerance for a completed move (m). Default 0.002.
    pub tol_m: f64,
    /// Heading tolerance for a completed turn (degrees). Default 0.5.
    pub tol_deg: f64,
}

impl Default for ActionParams {
    fn default() -> Self {
        ActionParams {
            step_m: 0.25,
            rotate_deg: 30.0,
            look_deg: 30.0,
            max_speed_mps: 0.6,
            max_turn_rps: 2.5,
            timeout_s: 3.0,
            tol_m: 0.002,
            tol_deg: 0.5,
        }
    }
}

/// A MoveAhead in contact with something counts as blocked once it has made less than
/// `STALL_M` of progress over the last `STALL_S` of simulated time. (A robot pressed against a
/// wall still creeps by fractions of a millimetre as the contact settles or it slides along the
/// wall, so "no new best distance" alone would let a blocked move run for seconds.)
const STALL_M: f64 = 0.005;
/// See [`STALL_M`].
const STALL_S: f64 = 0.25;

/// What happened during one action.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub struct Outcome {
    /// The robot touched a non-floor geom during the action.
    pub collided: bool,
    /// Simulation steps with at least one such contact.
    pub contact_steps: u32,
    /// The action reached its target (false for a blocked or timed-out move, or a tilt at its
    /// limit).
    pub success: bool,
    /// Horizontal distance the base moved (m).
    pub moved_m: f64,
    /// Simulation steps taken.
    pub sim_steps: u32,
    /// Of those, the steps taken with the target within tolerance, waiting for the robot to
    /// come to rest (the settle criterion's share of the physics).
    pub settle_steps: u32,
    /// MuJoCo raised a bad-acceleration (or other) warning; the episode must be truncated.
    pub warning: bool,
}

/// A heading snapped to the nearest multiple of the rotation step when within 5° of it.
fn snap_heading(yaw: f64, p: &ActionParams) -> f64 {
    let s = (yaw / p.rotate_deg).round() * p.rotate_deg;
    if (yaw - s).abs() < 5.0 {
        s
    } else {
        yaw
    }
}

/// A speed command that decelerates at `accel` to stop on the target: `sqrt(2·accel·|err|)`
/// toward it, at least `min` until within `tol`.
fn profile(err: f64, accel: f64, min: f64, tol: f64) -> f64 {
    if err.abs() < tol {
        return 0.0;
    }
    err.signum() * (2.0 * accel * err.abs()).sqrt().max(min)
}

fn wrap_deg(a: f64) -> f64 {
    (a + 180.0).rem_euclid(360.0) - 180.0
}

/// Whether any contact pairs a robot geom with a non-floor, non-robot geom.
pub fn robot_in_contact<M: ModelType>(world: &World, d: &MjData<M>) -> bool {
    d.contact().iter().any(|c| {
        let a = world.geom_owner.get(c.geom[0] as usize);
        let b = world.geom_owner.get(c.geom[1] as usize);
        let robot = |o: Option<&GeomOwner>| matches!(o, Some(GeomOwner::Robot));
        let other = |o: Option<&GeomOwner>| {
            !matches!(o, Some(GeomOwner::Robot) | Some(GeomOwner::Floor) | None)
        };
        (robot(a) && other(b)) || (robot(b) && other(a))
    })
}

fn warnings<M: ModelType>(d: &MjData<M>) -> i32 {
    d.ffi().warning.iter().map(|w| w.number).sum::<i32>()
}

/// Carries out `action` on `d` (see the module doc).
pub fn execute<M: ModelType>(
    world: &World,
    d: &mut MjData<M>,
    action: Action,
    mode: Mode,
    p: &ActionParams,
) -> Outcome {
    let start = world.pose(d);
    let mut out = match (mode, action) {
        (_, Action::End) => Outcome {
            success: true,
            ..Outcome::default()
        },
        (Mode::Kinematic, _) => kinematic(world, d, action, p),
        (Mode::Dynamic, _) => dynamic(world, d, action, p),
    };
    let end = world.pose(d);
    out.moved_m = (end.x - start.x).hypot(end.y - start.y);
    out
}

fn dynamic<M: ModelType>(
    world: &World,
    d: &mut MjData<M>,
    action: Action,
    p: &ActionParams,
) -> Outcome {
    let ids = world.ids;
    let dt = world.model.ffi().opt.timestep;
    let r = world.robot.wheel_radius_m;
    let track = world.robot.wheel_track_m;
    let max_steps = (p.timeout_s / dt).ceil() as u32;
    let start = world.pose(d);
    let yaw0 = start.yaw_deg;
    let (gx, gy) = {
        let a = snap_heading(yaw0, p).to_radians();
        (start.x + p.step_m * a.cos(), start.y + p.step_m * a.sin())
    };
    // headings snap to multiples of the rotation step when the robot is near one (episodes
    // start on them), so small controller errors do not accumulate over many turns
    let snap = |a: f64| snap_heading(a, p);
    let target_yaw = match action {
        Action::RotateLeft => snap(yaw0 + p.rotate_deg),
        Action::RotateRight => snap(yaw0 - p.rotate_deg),
        _ => snap(yaw0),
    };
    let (pmin, pmax) = (world.robot.pitch_min_deg, world.robot.pitch_max_deg);
    let target_pitch = match action {
        Action::LookUp => (start.pitch_deg - p.look_deg).max(pmin),
        Action::LookDown => (start.pitch_deg + p.look_deg).min(pmax),
        _ => start.pitch_deg,
    };
    let warn0 = warnings(d);
    let mut out = Outcome::default();
    // blocked: while in contact, less than `STALL_M` of progress over the last `STALL_S`
    let window = ((STALL_S / dt).round() as usize).max(1);
    let mut along_hist = std::collections::VecDeque::with_capacity(window + 1);
    for _ in 0..max_steps {
        let pose = world.pose(d);
        let (mut v, mut w) = (0.0, 0.0);
        let done = match action {
            Action::MoveAhead => {
                let (ex, ey) = (gx - pose.x, gy - pose.y);
                let a = target_yaw.to_radians();
                // remaining distance along the original heading; lateral error steers
                let along = ex * a.cos() + ey * a.sin();
                let lateral = -ex * a.sin() + ey * a.cos();
                let heading_err = wrap_deg(target_yaw - pose.yaw_deg).to_radians();
                v = profile(along, 1.5, 0.03, p.tol_m).clamp(-0.2, p.max_speed_mps);
                w = (6.0 * heading_err + 8.0 * lateral).clamp(-p.max_turn_rps, p.max_turn_rps);
                along_hist.push_back(along);
                if along_hist.len() > window + 1 {
                    along_hist.pop_front();
                }
                along.abs() < p.tol_m
            }
            Action::RotateLeft | Action::RotateRight => {
                let err = wrap_deg(target_yaw - pose.yaw_deg);
                w = profile(err.to_radians(), 8.0, 0.05, p.tol_deg.to_radians())
                    .clamp(-p.max_turn_rps, p.max_turn_rps);
                err.abs() < p.tol_deg
            }
            _ => (pose.pitch_deg - target_pitch).abs() < p.tol_deg,
        };
        let qv = d.qvel();
        let speed = qv[ids.root_qvel].hypot(qv[ids.root_qvel + 1]);
        let spin = qv[ids.root_qvel + 5].abs();
        let tilt_rate = qv[ids.tilt_qvel].abs();
        if done && speed < 0.03 && spin < 0.1 && tilt_rate < 0.1 {
            out.success = true;
            break;
        }
        if action == Action::MoveAhead
            && out.contact_steps > 0
            && along_hist.len() > window
            && along_hist[0] - along_hist[window] < STALL_M
        {
            break;
        }
        {
            let c = d.ctrl_mut();
            c[ids.actuators[0]] = v / r;
            c[ids.actuators[1]] = w * track / (2.0 * r);
            c[ids.actuators[2]] = target_pitch.to_radians();
        }
        d.step();
        out.sim_steps += 1;
        out.settle_steps += u32::from(done);
        if robot_in_contact(world, d) {
            out.collided = true;
            out.contact_steps += 1;
        }
        if warnings(d) != warn0 {
            out.warning = true;
            break;
        }
    }
    // hold still
    let c = d.ctrl_mut();
    c[ids.actuators[0]] = 0.0;
    c[ids.actuators[1]] = 0.0;
    out
}

fn kinematic<M: ModelType>(
    world: &World,
    d: &mut MjData<M>,
    action: Action,
    p: &ActionParams,
) -> Outcome {
    let start = world.pose(d);
    let mut target = start;
    match action {
        Action::MoveAhead => {
            let a = start.yaw_deg.to_radians();
            target.x += p.step_m * a.cos();
            target.y += p.step_m * a.sin();
        }
        Action::RotateLeft => target.yaw_deg = wrap_deg(start.yaw_deg + p.rotate_deg),
        Action::RotateRight => target.yaw_deg = wrap_deg(start.yaw_deg - p.rotate_deg),
        Action::LookUp => target.pitch_deg = start.pitch_deg - p.look_deg,
        Action::LookDown => target.pitch_deg = start.pitch_deg + p.look_deg,
        Action::End => {}
    }
    let (pmin, pmax) = (world.robot.pitch_min_deg, world.robot.pitch_max_deg);
    let mut out = Outcome::default();
    if target.pitch_deg < pmin - 1e-6 || target.pitch_deg > pmax + 1e-6 {
        return out; // at the tilt limit: nothing happens, the action fails
    }
    // sweep in 0.05 m (or 10°) sub-steps
    let n = match action {
        Action::MoveAhead => (p.step_m / 0.05).ceil() as usize,
        Action::RotateLeft | Action::RotateRight => (p.rotate_deg / 10.0).ceil() as usize,
        _ => 1,
    }
    .max(1);
    for k in 1..=n {
        let t = k as f64 / n as f64;
        let mut q = start;
        q.x += t * (target.x - start.x);
        q.y += t * (target.y - start.y);
        q.yaw_deg = start.yaw_deg + t * wrap_deg(target.yaw_deg - start.yaw_deg);
        q.pitch_deg += t * (target.pitch_deg - start.pitch_deg);
        world.set_pose(d, q);
        out.sim_steps += 1;
        if robot_in_contact(world, d) {
            out.collided = true;
            out.contact_steps += 1;
            world.set_pose(d, start);
            return out;
        }
    }
    out.success = true;
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn wrap_deg_wraps_to_plus_minus_180() {
        assert_eq!(wrap_deg(190.0), -170.0);
    }
}
