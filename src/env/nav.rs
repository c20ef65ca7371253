//! `NavEnv`: ObjectNav / FleeNav in MuJoCo. Each step carries out the action physically
//! (`sim::execute`), renders the RGB observation, finds the visible objects, and hands all of
//! it to the pure task state machine (`task::nav::NavTask`) for the sub-rewards.
//!
//! Visibility (`docs/decisions.md#visibility`) — success and object exploration: an object is
//! visible when it has ≥ 1 pixel in a segmentation render of the current view **and** its AABB is
//! within 1.0 m (x–y) of the robot's vertical axis. The same render gives each ObjectNav state's
//! goal sight (the goal instances' pixels at any distance: failure analysis, experts and training
//! targets, never an observation). The segmentation render is skipped when neither an object within
//! 1.0 m nor a goal instance can be in the view frustum (exact, and most steps in open
//! space). This lives here, not in `sim`, because it needs the renderer.

use super::bank::{BankError, HouseBank, LoadedHouse};
use super::{scalarize, Env, EnvError, GoalSight, Info, Obs, Step};
use crate::house::visibility::VISIBILITY_DISTANCE_M;
use crate::house::{HouseSpec, Pose};
use crate::render::camera::{Renderer, View};
use crate::render::cull::RoomCulling;
use crate::sim::{execute, ActionParams, GeomOwner, Mode};
use crate::task::episode::Episode;
use crate::task::nav::{EpisodeMetrics, NavTask, Sight, StepInput, TaskConfig};
use crate::task::{Action, TaskKind, Weights};
use mujoco_rs::prelude::{MjData, MjModel};
use serde::{Deserialize, Serialize};
use std::sync::Arc;

/// Env settings.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct EnvConfig {
    /// Observation width (pixels). Default 224.
    pub width: u32,
    /// Observation height (pixels). Default 224.
    pub height: u32,
    /// How actions are carried out. Default dynamic.
    pub mode: Mode,
    /// Action sizes and controller limits.
    pub actions: ActionParams,
    /// Reward constants.
    pub task: TaskConfig,
    /// Also observe depth (metres, from the same render as the RGB frame). Default off.
    pub depth: bool,
}

impl Default for EnvConfig {
    fn default() -> Self {
        EnvConfig {
            width: 224,
            height: 224,
            mode: Mode::Dynamic,
            actions: ActionParams::default(),
            task: TaskConfig::default(),
            depth: false,
        }
    }
}

/// Time spent in each part of `step`, summed since the env was made (seconds).
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub struct StepTimings {
    /// Steps timed.
    pub steps: u64,
    /// Physics: carrying out the action in MuJoCo.
    pub physics_s: f64,
    /// The RGB observation.
    pub render_s: f64,
    /// Visibility (the segmentation render when an object is within 1 m).
    pub visibility_s: f64,
    /// The task's sub-rewards and bookkeeping.
    pub rewards_s: f64,
}

struct Slot {
    house: Arc<LoadedHouse>,
    data: MjData<Arc<MjModel>>,
    renderer: Renderer,
}

/// The navigation env (see the module doc). One per thread: it owns an EGL context.
pub struct NavEnv {
    bank: HouseBank,
    task: TaskKind,
    cfg: EnvConfig,
    weights: Weights,
    slot: Option<Slot>,
    state: Option<NavTask>,
    target: Option<usize>,
    /// The episode's goal instances (object indices; empty for FleeNav).
    goals: Vec<usize>,
    /// What the camera shows in the current state (see [`NavEnv::sight`]).
    sight: Sight,
    seg: Vec<i32>,
    trajectory: Vec<[f64; 4]>,
    collision_points: Vec<[f64; 2]>,
    actions: Vec<u8>,
    timings: StepTimings,
}

impl std::fmt::Debug for NavEnv {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(
            f,
            "NavEnv({}, {}x{})",
            self.task.name(),
            self.cfg.width,
            self.cfg.height
        )
    }
}

/// Objects whose AABB lies within [`VISIBILITY_DISTANCE_M`] (x–y) of the robot at (x, y), as
/// indices into `house.objects`: the distance half of visibility (see the module doc).
pub fn objects_near(house: &HouseSpec, x: f64, y: f64) -> Vec<usize> {
    house
        .objects
        .iter()
        .enumerate()
        .filter(|(_, o)| o.aabb.xy_distance(x, y) <= VISIBILITY_DISTANCE_M)
        .map(|(i, _)| i)
        .collect()
}

/// Half-angle tangents of the robot camera's view, widened by 10 % so that the test below can
/// only err towards "maybe in view": horizontal, vertical.
const FRUSTUM_TAN: [f64; 2] = {
    // tan(63.453° / 2) = 0.618, the AI2-THOR vertical field of view; horizontal × 4/3
    let t = 0.618_034;
    [t * crate::mjcf::robot::ASPECT * 1.1, t * 1.1]
};

/// Whether any part of `aabb` may lie inside the view frustum of a camera at `pos` whose
/// orientation `mat` (MuJoCo's row-major `cam_xmat`: columns are the camera's x right, y up,
/// z backwards) is given. Conservative: `false` only when all eight corners lie beyond one
/// frustum plane (behind the camera, or beyond the left, right, top or bottom edge, with the
/// 10 % margin of `FRUSTUM_TAN`), in which case no pixel of the box can be rendered.
pub fn aabb_may_be_in_view(pos: [f64; 3], mat: &[f64; 9], aabb: &crate::house::spec::Aabb) -> bool {
    let corners = (0..8).map(|k| {
        let p = [
            if k & 1 == 0 { aabb.min[0] } else { aabb.max[0] },
            if k & 2 == 0 { aabb.min[1] } else { aabb.max[1] },
            if k & 4 == 0 { aabb.min[2] } else { aabb.max[2] },
        ];
        let d = [p[0] - pos[0], p[1] - pos[1], p[2] - pos[2]];
        // camera coordinates: c_i = Σ_j R[j][i] d_j; depth along the view axis is −c_z
        let c = |i: usize| mat[i] * d[0] + mat[3 + i] * d[1] + mat[6 + i] * d[2];
        (c(0), c(1), -c(2))
    });
    let [tx, ty] = FRUSTUM_TAN;
    // bits: behind, left, right, below, above — a box is out if all corners share one
    let outside = corners.fold(0b11111u8, |acc, (x, y, z)| {
        let mut bits = 0;
        if z <= 0.0 {
            bits |= 1;
        }
        if x < -tx * z {
            bits |= 2;
        }
        if x > tx * z {
            bits |= 4;
        }
        if y < -ty * z {
            bits |= 8;
        }
        if y > ty * z {
            bits |= 16;
        }
        acc & bits
    });
    outside == 0
}

fn bank_err(episode: &Episode, e: BankError) -> EnvError {
    EnvError::BadEpisode {
        episode: episode.id.clone(),
        why: e.to_string(),
    }
}

impl NavEnv {
    /// A new env over the houses of `bank`, with uniform weights until `set_weights`.
    pub fn new(bank: HouseBank, task: TaskKind, cfg: EnvConfig) -> NavEnv {
        NavEnv {
            bank,
            task,
            cfg,
            weights: Weights::uniform(task),
            slot: None,
            state: None,
            target: None,
            goals: Vec::new(),
            sight: Sight::default(),
            seg: Vec::new(),
            trajectory: Vec::new(),
            collision_points: Vec::new(),
            actions: Vec::new(),
            timings: StepTimings::default(),
        }
    }

    /// Where step time went so far.
    pub fn timings(&self) -> StepTimings {
        self.timings
    }

    /// The weights of the current episode.
    pub fn weights(&self) -> &Weights {
        &self.weights
    }

    /// The env settings.
    pub fn config(&self) -> &EnvConfig {
        &self.cfg
    }

    fn slot(&self) -> Result<&Slot, EnvError> {
        self.slot.as_ref().ok_or(EnvError::NeedsReset)
    }

    /// The robot's pose.
    ///
    /// # Errors
    /// Before the first reset.
    pub fn pose(&self) -> Result<Pose, EnvError> {
        let s = self.slot()?;
        Ok(s.house.world.pose(&s.data))
    }

    /// The current house (after a reset).
    pub fn house(&self) -> Option<&Arc<LoadedHouse>> {
        self.slot.as_ref().map(|s| &s.house)
    }

    /// The episode's task state (after a reset).
    pub fn task_state(&self) -> Option<&NavTask> {
        self.state.as_ref()
    }

    /// Metrics of the current episode so far.
    pub fn metrics(&self) -> Option<EpisodeMetrics> {
        Some(self.state.as_ref()?.metrics(&self.slot.as_ref()?.house.ctx))
    }

    /// Poses (x, y, yaw_deg, pitch_deg) since the reset, the start included.
    pub fn trajectory(&self) -> &[[f64; 4]] {
        &self.trajectory
    }

    /// Where collisions happened this episode.
    pub fn collision_points(&self) -> &[[f64; 2]] {
        &self.collision_points
    }

    /// Action indices taken this episode.
    pub fn actions_taken(&self) -> &[u8] {
        &self.actions
    }

    /// What the camera shows in the current state: the visible objects and the goal's
    /// pixels (computed once per reset and step).
    pub fn sight(&self) -> &Sight {
        &self.sight
    }

    /// The goal as seen in the current state (ObjectNav; `None` for FleeNav).
    pub fn goal_sight(&self) -> Option<GoalSight> {
        let goals = &self.goals;
        (self.task == TaskKind::ObjectNav).then(|| GoalSight {
            pixels: self.sight.goal_pixels,
            end_distance_m: self.slot.as_ref().and_then(|s| {
                let p = s.house.world.pose(&s.data);
                let objects = &s.house.world.house.objects;
                self.sight
                    .visible
                    .iter()
                    .filter(|v| goals.contains(v))
                    .map(|&g| objects[g].aabb.xy_distance(p.x, p.y))
                    .min_by(f64::total_cmp)
            }),
        })
    }

    /// Recomputes [`NavEnv::sight`] for the current state: one segmentation render, skipped
    /// when neither an object within 1 m nor a goal instance can be in the view frustum.
    fn look(&mut self) -> Result<(), EnvError> {
        let slot = self.slot.as_mut().ok_or(EnvError::NeedsReset)?;
        let w = &slot.house.world;
        let p = w.pose(&slot.data);
        let cam = w.ids.camera;
        let (pos, mat) = (slot.data.cam_xpos()[cam], slot.data.cam_xmat()[cam]);
        let objects = &w.house.objects;
        let in_frustum = |i: usize| aabb_may_be_in_view(pos, &mat, &objects[i].aabb);
        // objects entirely outside the view cannot have a pixel: skip the render without them
        let near: Vec<usize> = objects_near(&w.house, p.x, p.y)
            .into_iter()
            .filter(|&i| in_frustum(i))
            .collect();
        let goal_may_show = self.goals.iter().any(|&g| in_frustum(g));
        self.sight.visible.clear();
        self.sight.goal_pixels = 0;
        self.sight.goals_in_view.clear();
        if near.is_empty() && !goal_may_show {
            return Ok(());
        }
        slot.renderer
            .segmentation(&mut slot.data, View::Robot, &mut self.seg)
            .map_err(|e| EnvError::Render(e.to_string()))?;
        let mut pixels = vec![0u32; objects.len()];
        for &g in &self.seg {
            if let Some(GeomOwner::Object(i)) =
                usize::try_from(g).ok().and_then(|g| w.geom_owner.get(g))
            {
                pixels[*i] += 1;
            }
        }
        self.sight.goals_in_view = self
            .goals
            .iter()
            .copied()
            .filter(|&g| pixels[g] > 0)
            .collect();
        self.sight.goal_pixels = self.goals.iter().map(|&g| pixels[g]).sum();
        self.sight.visible = near.into_iter().filter(|&i| pixels[i] > 0).collect();
        Ok(())
    }

    fn observe(&mut self) -> Result<Obs, EnvError> {
        let slot = self.slot.as_mut().ok_or(EnvError::NeedsReset)?;
        let render = |e: crate::render::camera::RenderError| EnvError::Render(e.to_string());
        let (rgb, depth) = if self.cfg.depth {
            let (rgb, depth) = slot
                .renderer
                .rgb_depth(&mut slot.data, View::Robot)
                .map_err(render)?;
            (rgb.to_vec(), depth.to_vec())
        } else {
            let rgb = slot
                .renderer
                .rgb(&mut slot.data, View::Robot)
                .map_err(render)?;
            (rgb.to_vec(), Vec::new())
        };
        Ok(Obs {
            rgb,
            depth,
            width: self.cfg.width as usize,
            height: self.cfg.height as usize,
            target: self.target,
        })
    }

    fn record_pose(&mut self) -> Result<Pose, EnvError> {
        let p = self.pose()?;
        self.trajectory.push([p.x, p.y, p.yaw_deg, p.pitch_deg]);
        Ok(p)
    }
}

impl Env for NavEnv {
    type Episode = Episode;

    fn task(&self) -> TaskKind {
        self.task
    }

    fn set_weights(&mut self, weights: Weights) -> Result<(), EnvError> {
        if weights.task() != self.task {
            return Err(EnvError::WrongTask {
                expected: self.task.name(),
                got: weights.task().name(),
            });
        }
        self.weights = weights;
        Ok(())
    }

    fn reset(&mut self, episode: &Episode, _seed: u64) -> Result<(Obs, Info), EnvError> {
        if episode.task != self.task {
            return Err(EnvError::BadEpisode {
                episode: episode.id.clone(),
                why: format!(
                    "is a {} episode, this env runs {}",
                    episode.task.name(),
                    self.task.name()
                ),
            });
        }
        let same_house = self
            .slot
            .as_ref()
            .is_some_and(|s| s.house.ctx.spec.id == episode.house);
        if !same_house {
            let house = self
                .bank
                .get(&episode.house)
                .map_err(|e| bank_err(episode, e))?;
            let render_err =
                |e: crate::render::camera::RenderError| EnvError::Render(e.to_string());
            // keep the renderer's OpenGL context across houses (a new one recompiles shaders)
            let mut renderer = match self.slot.take() {
                Some(old) => {
                    let mut r = old.renderer;
                    r.set_model(&house.world.model).map_err(render_err)?;
                    r
                }
                None => Renderer::new(&house.world.model, self.cfg.width, self.cfg.height)
                    .map_err(render_err)?,
            };
            renderer.set_room_culling(RoomCulling::new(&house.world));
            let data = house.world.make_data();
            self.slot = Some(Slot {
                house,
                data,
                renderer,
            });
        }
        let slot = self.slot.as_mut().ok_or(EnvError::NeedsReset)?;
        slot.house.world.reset_data(&mut slot.data, episode.start);
        self.target = episode.target_index();
        self.goals = slot.house.ctx.object_indices(&episode.goal_ids);
        self.trajectory.clear();
        self.collision_points.clear();
        self.actions.clear();
        self.state = None;
        self.look()?;
        let house = self.slot()?.house.clone();
        let start = self.sight.clone();
        let state = NavTask::reset(&house.ctx, episode, self.cfg.task, &start).map_err(|e| {
            EnvError::BadEpisode {
                episode: episode.id.clone(),
                why: e.to_string(),
            }
        })?;
        let pose = self.record_pose()?;
        let flee_fraction = state.flee_fraction(pose.x, pose.y);
        self.state = Some(state);
        let obs = self.observe()?;
        let info = Info {
            weights: self.weights.as_slice().to_vec(),
            action_success: true,
            goal: self.goal_sight(),
            flee_fraction,
            ..Info::default()
        };
        Ok((obs, info))
    }

    fn step(&mut self, action: Action) -> Result<Step, EnvError> {
        if self.state.as_ref().is_none_or(|s| s.done()) {
            return Err(EnvError::NeedsReset);
        }
        let (mode, params) = (self.cfg.mode, self.cfg.actions);
        let t0 = std::time::Instant::now();
        let outcome = {
            let slot = self.slot.as_mut().ok_or(EnvError::NeedsReset)?;
            execute(&slot.house.world, &mut slot.data, action, mode, &params)
        };
        let pose = self.record_pose()?;
        self.actions.push(action.index() as u8);
        if outcome.collided {
            self.collision_points.push([pose.x, pose.y]);
        }
        let t1 = std::time::Instant::now();
        self.look()?;
        let goal = self.goal_sight();
        let t2 = std::time::Instant::now();
        let house = self.slot()?.house.clone();
        let state = self.state.as_mut().ok_or(EnvError::NeedsReset)?;
        let out = state.step(
            &house.ctx,
            &StepInput {
                action,
                pose,
                moved_m: outcome.moved_m,
                collided: outcome.collided,
                action_success: outcome.success,
                visible: &self.sight.visible,
                goal_pixels: self.sight.goal_pixels,
            },
        );
        let mut truncated = out.truncated;
        if outcome.warning {
            state.truncate();
            truncated = true;
        }
        let reward = scalarize(&self.weights, &out.sub_rewards, out.success_reward);
        let mut info = Info {
            weights: self.weights.as_slice().to_vec(),
            collided: outcome.collided,
            action_success: outcome.success,
            sim_warning: outcome.warning,
            success: out.success,
            ..Info::default()
        };
        info.goal = goal;
        info.flee_fraction = state.flee_fraction(pose.x, pose.y);
        for (o, v) in self.task.objectives().iter().zip(&out.sub_rewards.0) {
            info.terms.insert(o.name().to_string(), *v);
        }
        info.terms
            .insert("safety_reachability".into(), out.safety_parts[0]);
        info.terms
            .insert("safety_collision".into(), out.safety_parts[1]);
        info.terms
            .insert("success_reward".into(), out.success_reward);
        info.terms.insert("reward".into(), reward);
        info.terms
            .insert("visible_objects".into(), self.sight.visible.len() as f64);
        if out.terminated || truncated {
            let m = state.metrics(&house.ctx);
            info.terms.insert("success".into(), m.success);
            info.terms.insert("spl".into(), m.spl);
            info.terms.insert("spl_geodesic".into(), m.spl_geodesic);
        }
        let t3 = std::time::Instant::now();
        let obs = self.observe()?;
        let t4 = std::time::Instant::now();
        let tm = &mut self.timings;
        tm.steps += 1;
        tm.physics_s += (t1 - t0).as_secs_f64();
        tm.visibility_s += (t2 - t1).as_secs_f64();
        tm.rewards_s += (t3 - t2).as_secs_f64();
        tm.render_s += (t4 - t3).as_secs_f64();
        Ok(Step {
            obs,
            sub_rewards: out.sub_rewards,
            success_reward: out.success_reward,
            reward,
            terminated: out.terminated,
            truncated,
            info,
        })
    }
}
