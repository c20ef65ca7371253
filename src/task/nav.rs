//! ObjectNav and FleeNav as pure per-episode state machines: given what happened in a step
//! (pose, displacement, collision, the action, which objects are visible), they compute the
//! unweighted sub-rewards in the task's objective order, the success reward, termination and,
//! at the end, the episode metrics. The MuJoCo side (actions, rendering, visibility) is the
//! env's; this module never sees it.
//!
//! Semantics follow the official code (`docs/rewards.md`, `docs/metrics.md`) with the
//! resolutions of `docs/decisions.md`; deviations are stated on the fields that select them.

use super::episode::{Episode, HouseContext};
use super::metrics::{flee_success, plopl, spl};
use super::terms::{
    reachability_penalty, HouseExploration, ObjectExploration, PathEfficiencyBest,
    PathEfficiencyGeodesic, TimeEfficiency,
};
use super::{Action, RewardVec, TaskKind};
use crate::house::navgrid::DistanceField;
use crate::house::Pose;
use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;

/// Which distance drives path efficiency and FleeNav's flee reward.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Distance {
    /// Euclidean (the released config's `l2`), with best-so-far path efficiency.
    #[default]
    Euclidean,
    /// Geodesic on the navigation grid, with the clipped-delta path efficiency.
    Geodesic,
}

/// Reward constants and switches; defaults are the official values.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct TaskConfig {
    /// Time-efficiency reward per step. Default −0.01.
    pub step_penalty: f64,
    /// Success reward on a successful End (ObjectNav). Default 10.
    pub success_reward: f64,
    /// House-exploration reward per new lattice point. Default 0.1.
    pub exploration_reward: f64,
    /// Object-exploration reward for seeing all objects. Default 4.0.
    pub object_found: f64,
    /// Reachability penalty per unreachable cell. Default 0.005.
    pub safety_scale: f64,
    /// Unreachable cells above which the penalty applies. Default 55.
    pub safety_threshold: usize,
    /// Goal distance that suspends the reachability penalty (ObjectNav,
    /// `docs/decisions.md#safety-goal-exception`). Default 2.0 m.
    pub safety_goal_distance_m: f64,
    /// Penalty for each action in which the robot collided (our addition,
    /// `docs/decisions.md#collisions-in-safety`).
    /// Default 0.1.
    pub collision_penalty: f64,
    /// Distance for path efficiency / flee. Default Euclidean.
    pub distance: Distance,
    /// Stop paying house exploration once a goal has been seen (the paper; the code never
    /// does, `docs/decisions.md#exploration-gating`). Default false.
    pub gate_exploration_on_goal_seen: bool,
    /// FleeNav's terminal bonus scale on End (`far_from_initial_scale`). Default 2.0.
    pub flee_end_scale: f64,
    /// Step limit. Default 500.
    pub max_steps: u32,
}

impl Default for TaskConfig {
    fn default() -> Self {
        TaskConfig {
            step_penalty: -0.01,
            success_reward: 10.0,
            exploration_reward: 0.1,
            object_found: 4.0,
            safety_scale: 0.005,
            safety_threshold: 55,
            safety_goal_distance_m: 2.0,
            collision_penalty: 0.1,
            distance: Distance::Euclidean,
            gate_exploration_on_goal_seen: false,
            flee_end_scale: 2.0,
            max_steps: 500,
        }
    }
}

/// What the camera shows of the house's objects in one state, from one segmentation render
/// (the env measures it; ground truth for rewards, failure analysis, experts and training
/// targets).
#[derive(Debug, Clone, Default, PartialEq, Eq)]
pub struct Sight {
    /// Objects visible in the sense of `docs/decisions.md#visibility` (≥ 1 pixel and within
    /// 1 m), as object indices.
    pub visible: Vec<usize>,
    /// Pixels showing one of the episode's goal instances, at any distance (ObjectNav).
    pub goal_pixels: u32,
    /// The goal instances with at least one of those pixels (object indices).
    pub goals_in_view: Vec<usize>,
}

/// What happened in one step, as the env measured it.
#[derive(Debug, Clone, Copy)]
pub struct StepInput<'a> {
    /// The action taken.
    pub action: Action,
    /// Pose after the action.
    pub pose: Pose,
    /// Horizontal displacement of the base during the action (m).
    pub moved_m: f64,
    /// The robot touched a non-floor geom during the action.
    pub collided: bool,
    /// The action reached its target (false for a blocked move).
    pub action_success: bool,
    /// Objects visible after the action (≥ 1 pixel and within 1 m), as object indices.
    pub visible: &'a [usize],
    /// Pixels showing a goal instance after the action, at any distance (ObjectNav).
    pub goal_pixels: u32,
}

/// What the task makes of a step.
#[derive(Debug, Clone, PartialEq)]
pub struct StepOutput {
    /// Unweighted sub-rewards in the task's objective order.
    pub sub_rewards: RewardVec,
    /// Success reward (never weighted).
    pub success_reward: f64,
    /// End was taken.
    pub terminated: bool,
    /// The step limit was reached.
    pub truncated: bool,
    /// ObjectNav: End with a goal visible.
    pub success: bool,
    /// The two safety parts: reachability, collision.
    pub safety_parts: [f64; 2],
}

/// How an ObjectNav episode went besides success: the flags of Habitat's ObjectNav failure
/// analysis, from the env's segmentation (every state counts, the start included).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
pub struct Outcome {
    /// A goal instance had at least one pixel in some state (at any distance).
    pub goal_seen: bool,
    /// In some state the success condition held: End there would have succeeded (the
    /// "oracle-stop" success).
    pub goal_reached: bool,
    /// The agent called End where it did not succeed.
    pub stopped_wrong: bool,
    /// The episode was cut without End (the step limit, or a simulator warning).
    pub timed_out: bool,
}

/// Where an ObjectNav episode ended up: success, or the one failure category it falls in.
/// The categories partition the episodes: an End that fails is `StoppedWrong`; an episode
/// cut without End is split by how far it got.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Hash, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum FailureMode {
    /// End with the success condition holding.
    Success,
    /// Cut without End, no goal instance ever in view.
    NeverSaw,
    /// Cut without End, a goal seen but the success condition never held.
    SawNotReached,
    /// Cut without End although the success condition held at some state.
    ReachedNotStopped,
    /// End where it did not succeed.
    StoppedWrong,
}

impl FailureMode {
    /// Every category, in the order tables show them.
    pub const ALL: [FailureMode; 5] = [
        FailureMode::Success,
        FailureMode::NeverSaw,
        FailureMode::SawNotReached,
        FailureMode::ReachedNotStopped,
        FailureMode::StoppedWrong,
    ];

    /// The category of an episode with these flags.
    pub fn of(success: bool, o: &Outcome) -> FailureMode {
        if success {
            FailureMode::Success
        } else if o.stopped_wrong || !o.timed_out {
            FailureMode::StoppedWrong
        } else if o.goal_reached {
            FailureMode::ReachedNotStopped
        } else if o.goal_seen {
            FailureMode::SawNotReached
        } else {
            FailureMode::NeverSaw
        }
    }

    /// The column label.
    pub fn label(self) -> &'static str {
        match self {
            FailureMode::Success => "success",
            FailureMode::NeverSaw => "never saw a goal",
            FailureMode::SawNotReached => "saw, never reached",
            FailureMode::ReachedNotStopped => "reached, did not stop",
            FailureMode::StoppedWrong => "stopped wrong",
        }
    }
}

/// Per-episode metrics (habitat-style measures, one number each).
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct EpisodeMetrics {
    /// ObjectNav: 1 on success, else 0. FleeNav: the normalised success.
    pub success: f64,
    /// SPL with the Euclidean ℓ* (ObjectNav) or PLOPL (FleeNav).
    pub spl: f64,
    /// SPL with the geodesic ℓ* (ObjectNav; FleeNav: PLOPL with the geodesic furthest distance).
    pub spl_geodesic: f64,
    /// Distance to the nearest goal (ObjectNav) or to the furthest point (FleeNav) at the end.
    pub distance_to_goal: f64,
    /// Steps taken, End included.
    pub episode_length: u32,
    /// Horizontal path length (every move counted, `docs/decisions.md#path-length`).
    pub path_length: f64,
    /// Actions in which the robot collided.
    pub collisions: u32,
    /// MoveAhead actions that did not complete.
    pub failed_moves: u32,
    /// Unweighted sub-reward sums by objective name, plus `safety_reachability` and
    /// `safety_collision`.
    pub sub_rewards: BTreeMap<String, f64>,
    /// ObjectNav: the failure-analysis flags (`None` for FleeNav).
    pub outcome: Option<Outcome>,
}

enum PathEff {
    Best(PathEfficiencyBest),
    Geodesic(PathEfficiencyGeodesic),
}

enum Kind {
    ObjectNav {
        goals: Vec<usize>,
        pe: PathEff,
        oe: ObjectExploration,
        /// A goal was visible (`docs/decisions.md#visibility`, within 1 m) in some state:
        /// gates house exploration.
        goal_seen: bool,
        /// The failure-analysis flags so far.
        outcome: Outcome,
        l2_star: f64,
        geo_star: Option<f64>,
    },
    FleeNav {
        start: [f64; 2],
        furthest: [f64; 2],
        far: f64,
        far_geo: Option<f64>,
        max_e: f64,
        prev_f: f64,
        from_start: Option<DistanceField>,
        to_furthest: Option<DistanceField>,
    },
}

/// One episode's task state.
pub struct NavTask {
    cfg: TaskConfig,
    kind: Kind,
    te: TimeEfficiency,
    he: HouseExploration,
    steps: u32,
    path: f64,
    collisions: u32,
    failed_moves: u32,
    sums: RewardVec,
    safety_sums: [f64; 2],
    last: Pose,
    success: bool,
    end_called: bool,
    ended: bool,
    geo_goal: Option<DistanceField>,
}

impl std::fmt::Debug for NavTask {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "NavTask(step {}, path {:.2} m)", self.steps, self.path)
    }
}

/// Why an episode cannot start.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum EpisodeError {
    /// The episode is for another house.
    #[error("episode {episode} is for house {want}, the context holds {have}")]
    WrongHouse {
        /// Episode id.
        episode: String,
        /// The episode's house.
        want: String,
        /// The context's house.
        have: String,
    },
    /// The start pose is not reachable.
    #[error("episode {episode}: start ({x:.2}, {y:.2}) is not reachable")]
    Unreachable {
        /// Episode id.
        episode: String,
        /// x.
        x: f64,
        /// y.
        y: f64,
    },
    /// No goal instance, or a target outside the 16 categories.
    #[error("episode {episode}: {why}")]
    Goals {
        /// Episode id.
        episode: String,
        /// What is wrong.
        why: String,
    },
}

impl NavTask {
    /// Starts `episode` in `ctx`; `start` is what the camera shows from the start pose (its
    /// objects count as already seen).
    ///
    /// # Errors
    /// Another house, an unreachable start, or (ObjectNav) a missing or unknown target.
    pub fn reset(
        ctx: &HouseContext,
        episode: &Episode,
        cfg: TaskConfig,
        start: &Sight,
    ) -> Result<NavTask, EpisodeError> {
        let visible_at_start = start.visible.as_slice();
        if episode.house != ctx.spec.id {
            return Err(EpisodeError::WrongHouse {
                episode: episode.id.clone(),
                want: episode.house.clone(),
                have: ctx.spec.id.clone(),
            });
        }
        let s = episode.start;
        if !ctx.nav.is_reachable(s.x, s.y) {
            return Err(EpisodeError::Unreachable {
                episode: episode.id.clone(),
                x: s.x,
                y: s.y,
            });
        }
        let goals_err = |why: String| EpisodeError::Goals {
            episode: episode.id.clone(),
            why,
        };
        let mut geo_goal = None;
        let kind = match episode.task {
            TaskKind::ObjectNav => {
                if episode.target_index().is_none() {
                    return Err(goals_err(format!(
                        "unknown target category {:?} (not one of the 16)",
                        episode.target
                    )));
                }
                let goals = ctx.object_indices(&episode.goal_ids);
                if goals.is_empty() || goals.len() != episode.goal_ids.len() {
                    return Err(goals_err(format!(
                        "goal ids {:?} are not all objects of house {}",
                        episode.goal_ids, ctx.spec.id
                    )));
                }
                let l2 = ctx.l2_to_goals(s.x, s.y, &goals);
                let views = ctx.goal_viewpoints(&goals);
                let field = ctx.nav.distance_field(&views);
                let geo0 = field.at(s.x, s.y);
                let pe = match cfg.distance {
                    Distance::Euclidean => PathEff::Best(PathEfficiencyBest::reset(l2)),
                    Distance::Geodesic => {
                        PathEff::Geodesic(PathEfficiencyGeodesic::reset(geo0.unwrap_or(l2)))
                    }
                };
                geo_goal = Some(field);
                Kind::ObjectNav {
                    oe: ObjectExploration::reset(
                        visible_at_start,
                        ctx.spec.objects.len(),
                        cfg.object_found,
                    ),
                    goal_seen: goals.iter().any(|g| visible_at_start.contains(g)),
                    outcome: Outcome {
                        goal_seen: start.goal_pixels > 0,
                        goal_reached: goals.iter().any(|g| visible_at_start.contains(g)),
                        ..Outcome::default()
                    },
                    goals,
                    pe,
                    l2_star: l2,
                    geo_star: geo0,
                }
            }
            TaskKind::FleeNav => {
                let p0 = [s.x, s.y];
                let from_start = ctx.nav.distance_field(&[p0]);
                let dist = |q: [f64; 2]| match cfg.distance {
                    Distance::Euclidean => Some((q[0] - p0[0]).hypot(q[1] - p0[1])),
                    Distance::Geodesic => from_start.at(q[0], q[1]),
                };
                let (mut furthest, mut far) = (p0, 0.0);
                for &q in ctx.nav.lattice() {
                    if let Some(d) = dist(q) {
                        if d > far {
                            far = d;
                            furthest = q;
                        }
                    }
                }
                let far_geo = from_start.at(furthest[0], furthest[1]);
                let to_furthest = (cfg.distance == Distance::Geodesic)
                    .then(|| ctx.nav.distance_field(&[furthest]));
                Kind::FleeNav {
                    start: p0,
                    furthest,
                    far,
                    far_geo,
                    max_e: 0.0,
                    prev_f: far,
                    from_start: (cfg.distance == Distance::Geodesic).then_some(from_start),
                    to_furthest,
                }
            }
        };
        Ok(NavTask {
            he: HouseExploration::reset(
                ctx.nav.nearest_lattice_index(s.x, s.y),
                cfg.exploration_reward,
            ),
            te: TimeEfficiency {
                per_step: cfg.step_penalty,
            },
            cfg,
            kind,
            steps: 0,
            path: 0.0,
            collisions: 0,
            failed_moves: 0,
            sums: RewardVec(vec![0.0; episode.task.k()]),
            safety_sums: [0.0; 2],
            last: s,
            success: false,
            end_called: false,
            ended: false,
            geo_goal,
        })
    }

    /// The task.
    pub fn task(&self) -> TaskKind {
        match self.kind {
            Kind::ObjectNav { .. } => TaskKind::ObjectNav,
            Kind::FleeNav { .. } => TaskKind::FleeNav,
        }
    }

    /// Whether the episode has ended.
    pub fn done(&self) -> bool {
        self.ended
    }

    /// Geodesic distance from (x, y) to the nearest goal view point (ObjectNav).
    pub fn geodesic_to_goal(&self, x: f64, y: f64) -> Option<f64> {
        self.geo_goal.as_ref()?.at(x, y)
    }

    /// The geodesic distance field to the goal view points (ObjectNav).
    pub fn goal_field(&self) -> Option<&DistanceField> {
        self.geo_goal.as_ref()
    }

    /// FleeNav: the furthest reachable point from the start.
    pub fn furthest_point(&self) -> Option<[f64; 2]> {
        match &self.kind {
            Kind::FleeNav { furthest, .. } => Some(*furthest),
            Kind::ObjectNav { .. } => None,
        }
    }

    /// FleeNav: what End at (x, y) would score, the normalised flee distance `e / F`
    /// ([`flee_success`] of an ended episode); `None` for ObjectNav.
    pub fn flee_fraction(&self, x: f64, y: f64) -> Option<f64> {
        match &self.kind {
            Kind::FleeNav {
                start,
                far,
                from_start,
                ..
            } => Some(flee_success(
                true,
                Self::flee_dist(from_start, *start, x, y),
                *far,
            )),
            Kind::ObjectNav { .. } => None,
        }
    }

    /// The goal object indices (ObjectNav; empty for FleeNav).
    pub fn goals(&self) -> &[usize] {
        match &self.kind {
            Kind::ObjectNav { goals, .. } => goals,
            Kind::FleeNav { .. } => &[],
        }
    }

    fn flee_dist(field: &Option<DistanceField>, from: [f64; 2], x: f64, y: f64) -> f64 {
        match field {
            Some(f) => f
                .at(x, y)
                .unwrap_or_else(|| (x - from[0]).hypot(y - from[1])),
            None => (x - from[0]).hypot(y - from[1]),
        }
    }

    /// Processes one step (see [`StepInput`]).
    pub fn step(&mut self, ctx: &HouseContext, s: &StepInput) -> StepOutput {
        let p = s.pose;
        self.steps += 1;
        self.path += s.moved_m;
        self.collisions += s.collided as u32;
        self.failed_moves += (s.action == Action::MoveAhead && !s.action_success) as u32;
        let end = s.action == Action::End;
        let te = self.te.update();
        let lattice = ctx.nav.nearest_lattice_index(p.x, p.y);
        let collision = if s.collided {
            -self.cfg.collision_penalty
        } else {
            0.0
        };
        let mut success_reward = 0.0;
        let (values, reach) = match &mut self.kind {
            Kind::ObjectNav {
                goals,
                pe,
                oe,
                goal_seen,
                outcome,
                ..
            } => {
                let visible = s.visible;
                let d = ctx.l2_to_goals(p.x, p.y, goals);
                let pe_r = match pe {
                    PathEff::Best(t) => t.update(d),
                    PathEff::Geodesic(t) => {
                        let g = self
                            .geo_goal
                            .as_ref()
                            .and_then(|f| f.at(p.x, p.y))
                            .unwrap_or(d);
                        t.update(g, s.moved_m)
                    }
                };
                let he_r = if self.cfg.gate_exploration_on_goal_seen && *goal_seen {
                    0.0
                } else {
                    self.he.update(lattice)
                };
                let reached = goals.iter().any(|g| visible.contains(g));
                *goal_seen |= reached;
                outcome.goal_seen |= s.goal_pixels > 0;
                outcome.goal_reached |= reached;
                let near = goals.iter().any(|&g| {
                    let c = ctx.spec.objects[g].aabb.center();
                    let dz = c[2] - super::episode::AGENT_POINT_HEIGHT_M;
                    ((c[0] - p.x).powi(2) + (c[1] - p.y).powi(2) + dz * dz).sqrt()
                        < self.cfg.safety_goal_distance_m
                });
                let reach = Self::reach_term(&self.cfg, ctx, p, near);
                let oe_r = oe.update(visible);
                if end && reached {
                    self.success = true;
                    success_reward = self.cfg.success_reward;
                }
                outcome.stopped_wrong = end && !reached;
                (vec![te, pe_r, he_r, reach + collision, oe_r], reach)
            }
            Kind::FleeNav {
                start,
                furthest,
                max_e,
                prev_f,
                from_start,
                to_furthest,
                ..
            } => {
                let e = Self::flee_dist(from_start, *start, p.x, p.y);
                let f = Self::flee_dist(to_furthest, *furthest, p.x, p.y);
                let flee = if end {
                    self.cfg.flee_end_scale * e
                } else {
                    0.0
                } + (e - *max_e).max(0.0)
                    + (*prev_f - f);
                *max_e = max_e.max(e);
                *prev_f = f;
                let he_r = self.he.update(lattice);
                let reach = Self::reach_term(&self.cfg, ctx, p, false);
                (vec![flee, te, he_r, reach + collision], reach)
            }
        };
        let sub = RewardVec(values);
        self.sums.add(&sub);
        self.safety_sums[0] += reach;
        self.safety_sums[1] += collision;
        self.last = p;
        let truncated = !end && self.steps >= self.cfg.max_steps;
        self.end_called |= end;
        self.ended = end || truncated;
        StepOutput {
            sub_rewards: sub,
            success_reward,
            terminated: end,
            truncated,
            success: self.success,
            safety_parts: [reach, collision],
        }
    }

    fn reach_term(cfg: &TaskConfig, ctx: &HouseContext, p: Pose, goal_near: bool) -> f64 {
        reachability_penalty(
            ctx.reach.unreachable_around(p.x, p.y),
            cfg.safety_threshold,
            cfg.safety_scale,
            goal_near,
        )
    }

    /// Ends the episode early (a simulator warning): counts as a timeout.
    pub fn truncate(&mut self) {
        self.ended = true;
    }

    /// The episode's metrics so far (final once [`NavTask::done`]).
    pub fn metrics(&self, ctx: &HouseContext) -> EpisodeMetrics {
        let p = self.last;
        let mut sub_rewards = BTreeMap::new();
        for (o, v) in self.task().objectives().iter().zip(&self.sums.0) {
            sub_rewards.insert(o.name().to_string(), *v);
        }
        sub_rewards.insert("safety_reachability".into(), self.safety_sums[0]);
        sub_rewards.insert("safety_collision".into(), self.safety_sums[1]);
        let (success, spl_l2, spl_geo, dist) = match &self.kind {
            Kind::ObjectNav {
                goals,
                l2_star,
                geo_star,
                ..
            } => (
                self.success as u8 as f64,
                spl(self.success, *l2_star, self.path),
                spl(self.success, geo_star.unwrap_or(f64::INFINITY), self.path),
                ctx.l2_to_goals(p.x, p.y, goals),
            ),
            Kind::FleeNav {
                start,
                furthest,
                far,
                far_geo,
                from_start,
                to_furthest,
                ..
            } => {
                let e = Self::flee_dist(from_start, *start, p.x, p.y);
                (
                    flee_success(self.end_called, e, *far),
                    plopl(self.path, *far),
                    plopl(self.path, far_geo.unwrap_or(0.0)),
                    Self::flee_dist(to_furthest, *furthest, p.x, p.y),
                )
            }
        };
        let outcome = match &self.kind {
            Kind::ObjectNav { outcome, .. } => Some(Outcome {
                timed_out: self.ended && !self.end_called,
                ..*outcome
            }),
            Kind::FleeNav { .. } => None,
        };
        EpisodeMetrics {
            outcome,
            success,
            spl: spl_l2,
            spl_geodesic: spl_geo,
            distance_to_goal: dist,
            episode_length: self.steps,
            path_length: self.path,
            collisions: self.collisions,
            failed_moves: self.failed_moves,
            sub_rewards,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::house::fixture;

    fn episode(task: TaskKind, goals: &[&str]) -> Episode {
        Episode {
            schema_version: super::super::episode::EPISODE_SCHEMA_VERSION,
            id: "ep-0".into(),
            task,
            house: "fixture-two-rooms".into(),
            start: Pose {
                x: 1.0,
                y: 1.5,
                yaw_deg: 0.0,
                pitch_deg: 30.0,
            },
            target: (task == TaskKind::ObjectNav).then(|| "Mug".to_string()),
            goal_ids: goals.iter().map(|s| s.to_string()).collect(),
            shortest_path_l2: 0.0,
            shortest_path_geodesic: None,
        }
    }

    fn ctx() -> HouseContext {
        let mut h = fixture::two_rooms();
        // a mug on a low stand in room 2 and a vase in room 1
        fixture::with_box(
            &mut h,
            "Mug",
            2,
            6.5,
            1.5,
            0.0,
            [0.1, 0.1, 0.3],
            [0.9, 0.9, 0.9, 1.0],
        );
        fixture::with_box(
            &mut h,
            "Vase",
            1,
            2.0,
            2.6,
            0.0,
            [0.1, 0.1, 0.3],
            [0.9, 0.1, 0.1, 1.0],
        );
        HouseContext::new(h)
    }

    fn input(action: Action, x: f64, y: f64, moved: f64, visible: &[usize]) -> StepInput<'_> {
        StepInput {
            action,
            pose: Pose {
                x,
                y,
                yaw_deg: 0.0,
                pitch_deg: 30.0,
            },
            moved_m: moved,
            collided: false,
            action_success: true,
            visible,
            // the goal (object 0, the mug) shows some pixels whenever it is visible
            // (docs/decisions.md#visibility)
            goal_pixels: if visible.contains(&0) { 12 } else { 0 },
        }
    }

    #[test]
    fn objectnav_rewards_and_success_on_a_scripted_path() {
        let c = ctx();
        let ep = episode(TaskKind::ObjectNav, &["obj_0000"]);
        let mut t = NavTask::reset(&c, &ep, TaskConfig::default(), &Sight::default()).unwrap();
        let d0 = c.l2_to_goals(1.0, 1.5, &[0]);
        // walk straight towards the mug along y = 1.5 through the doorway
        let mut pe_sum = 0.0;
        let mut x = 1.0;
        for _ in 0..18 {
            x += 0.25;
            let out = t.step(&c, &input(Action::MoveAhead, x, 1.5, 0.25, &[]));
            assert_eq!(out.sub_rewards.0[0], -0.01);
            assert!(
                (out.sub_rewards.0[2] - 0.1).abs() < 1e-12,
                "each step a new lattice point"
            );
            pe_sum += out.sub_rewards.0[1];
            assert!(!out.terminated);
        }
        let dmin = c.l2_to_goals(x, 1.5, &[0]);
        assert!((pe_sum - (d0 - dmin)).abs() < 1e-9);
        // the mug comes into view: 4.0 / N with N = 2 objects
        let out = t.step(&c, &input(Action::RotateLeft, x, 1.5, 0.0, &[0]));
        assert!((out.sub_rewards.0[4] - 2.0).abs() < 1e-12);
        assert_eq!(
            out.sub_rewards.0[2], 0.0,
            "turning in place visits nothing new"
        );
        let out = t.step(&c, &input(Action::End, x, 1.5, 0.0, &[0]));
        assert!(out.terminated && out.success);
        assert_eq!(out.success_reward, 10.0);
        let m = t.metrics(&c);
        assert_eq!(m.success, 1.0);
        assert_eq!(m.episode_length, 20);
        assert!((m.path_length - 4.5).abs() < 1e-9);
        // ℓ* = d0 ≈ 5.53 m (3-D, to the mug's centre) exceeds p = 4.5 m: SPL = 1
        assert!(d0 > 4.5);
        assert_eq!(m.spl, 1.0);
        assert!((m.sub_rewards["time_efficiency"] + 0.2).abs() < 1e-9);
    }

    #[test]
    fn end_without_the_target_visible_fails_and_collisions_cost_safety() {
        let c = ctx();
        let ep = episode(TaskKind::ObjectNav, &["obj_0000"]);
        let mut t = NavTask::reset(&c, &ep, TaskConfig::default(), &Sight::default()).unwrap();
        let mut s = input(Action::MoveAhead, 1.1, 1.5, 0.1, &[1]);
        s.collided = true;
        s.action_success = false;
        let out = t.step(&c, &s);
        assert!((out.safety_parts[1] + 0.1).abs() < 1e-12);
        assert!((out.sub_rewards.0[3] - (out.safety_parts[0] + out.safety_parts[1])).abs() < 1e-12);
        // the vase (not a goal) is visible, the mug is not
        let out = t.step(&c, &input(Action::End, 1.1, 1.5, 0.0, &[1]));
        assert!(out.terminated && !out.success);
        assert_eq!(out.success_reward, 0.0);
        let m = t.metrics(&c);
        assert_eq!(
            (m.success, m.spl, m.collisions, m.failed_moves),
            (0.0, 0.0, 1, 1)
        );
    }

    /// Plays `steps` (action, visible objects, goal pixels) from a start that shows `start`,
    /// with a 4-step limit, and returns the final flags and category.
    fn outcome_of(start: Sight, steps: &[(Action, &[usize], u32)]) -> (Outcome, FailureMode) {
        let c = ctx();
        let ep = episode(TaskKind::ObjectNav, &["obj_0000"]);
        let cfg = TaskConfig {
            max_steps: 4,
            ..TaskConfig::default()
        };
        let mut t = NavTask::reset(&c, &ep, cfg, &start).unwrap();
        let mut success = false;
        for &(action, visible, goal_pixels) in steps {
            let mut s = input(action, 1.0, 1.5, 0.0, visible);
            s.goal_pixels = goal_pixels;
            success = t.step(&c, &s).success;
        }
        assert!(t.done());
        let o = t.metrics(&c).outcome.expect("ObjectNav has an outcome");
        (o, FailureMode::of(success, &o))
    }

    #[test]
    fn failure_flags_and_categories_follow_what_was_seen_and_done() {
        let (l, r, e) = (Action::RotateLeft, Action::RotateRight, Action::End);
        let none = Sight::default();
        // never a goal pixel (the vase, object 1, is in view): timed out, never saw
        let far: &[usize] = &[1];
        let (o, m) = outcome_of(none.clone(), &[(l, far, 0); 4]);
        assert_eq!(
            (o.goal_seen, o.goal_reached, o.stopped_wrong, o.timed_out),
            (false, false, false, true)
        );
        assert_eq!(m, FailureMode::NeverSaw);
        // the mug shows far away (pixels, not visible in the success sense), then leaves the view
        let (o, m) = outcome_of(
            none.clone(),
            &[(l, &[], 0), (l, &[], 3), (r, &[], 0), (l, &[], 0)],
        );
        assert!(o.goal_seen && !o.goal_reached && o.timed_out);
        assert_eq!(m, FailureMode::SawNotReached);
        // the success condition held at step 2, but the agent turned away and timed out
        let (o, m) = outcome_of(
            none.clone(),
            &[(l, &[], 0), (l, &[0], 40), (r, &[], 0), (r, &[], 0)],
        );
        assert!(o.goal_seen && o.goal_reached && o.timed_out && !o.stopped_wrong);
        assert_eq!(m, FailureMode::ReachedNotStopped);
        // End with the goal only far away: stopped wrong, whatever was reached before
        let (o, m) = outcome_of(none.clone(), &[(l, &[0], 40), (r, &[], 5), (e, &[], 5)]);
        assert!(o.goal_reached && o.stopped_wrong && !o.timed_out);
        assert_eq!(m, FailureMode::StoppedWrong);
        // End with the mug visible in the success sense: success
        let (o, m) = outcome_of(none, &[(l, &[], 0), (e, &[0], 30)]);
        assert!(o.goal_seen && o.goal_reached && !o.stopped_wrong && !o.timed_out);
        assert_eq!(m, FailureMode::Success);
        // the start state counts: the goal in reach from the first frame, then a timeout
        let start = Sight {
            visible: vec![0],
            goal_pixels: 25,
            goals_in_view: vec![0],
        };
        let nothing: &[usize] = &[];
        let (o, m) = outcome_of(start, &[(l, nothing, 0); 4]);
        assert!(o.goal_seen && o.goal_reached);
        assert_eq!(m, FailureMode::ReachedNotStopped);
        // the categories partition: every combination of flags falls in exactly one
        let cats: std::collections::BTreeSet<FailureMode> = (0..32u8)
            .map(|b| {
                let o = Outcome {
                    goal_seen: b & 1 != 0,
                    goal_reached: b & 2 != 0,
                    stopped_wrong: b & 4 != 0,
                    timed_out: b & 8 != 0,
                };
                FailureMode::of(b & 16 != 0, &o)
            })
            .collect();
        assert_eq!(cats.len(), FailureMode::ALL.len());
    }

    #[test]
    fn timeout_truncates_at_the_step_limit() {
        let c = ctx();
        let ep = episode(TaskKind::ObjectNav, &["obj_0000"]);
        let cfg = TaskConfig {
            max_steps: 3,
            ..TaskConfig::default()
        };
        let mut t = NavTask::reset(&c, &ep, cfg, &Sight::default()).unwrap();
        for k in 0..3 {
            let out = t.step(&c, &input(Action::RotateLeft, 1.0, 1.5, 0.0, &[]));
            assert_eq!(out.truncated, k == 2);
            assert!(!out.terminated);
        }
        assert!(t.done());
    }

    #[test]
    fn fleenav_pays_new_maximum_distance_shaping_and_the_end_bonus() {
        let c = ctx();
        let ep = episode(TaskKind::FleeNav, &[]);
        let mut t = NavTask::reset(&c, &ep, TaskConfig::default(), &Sight::default()).unwrap();
        let out = t.step(&c, &input(Action::MoveAhead, 1.25, 1.5, 0.25, &[]));
        // e = 0.25 (a new maximum), and f decreased by the same 0.25 if the furthest point
        // lies straight ahead (it is in room 2, far right)
        let flee = out.sub_rewards.0[0];
        assert!(flee > 0.25 && flee <= 0.5 + 1e-9, "{flee}");
        let back = t.step(&c, &input(Action::MoveAhead, 1.0, 1.5, 0.25, &[]));
        assert!(
            back.sub_rewards.0[0] < 0.0,
            "walking back towards the start is penalised"
        );
        let end = t.step(&c, &input(Action::End, 1.0, 1.5, 0.0, &[]));
        assert!(end.terminated);
        assert!(
            end.sub_rewards.0[0].abs() < 1e-9,
            "at the start: no bonus, no shaping"
        );
        let m = t.metrics(&c);
        assert_eq!(m.success, 0.0, "normalised distance 0 at the start");
        assert!((m.path_length - 0.5).abs() < 1e-12);
        // what End would score anywhere: the metric's own value where it ended, 1 at the
        // furthest point, and the share of the way there on a step that gained 0.25 m
        assert_eq!(t.flee_fraction(1.0, 1.5), Some(m.success));
        let far = t.furthest_point().unwrap();
        assert_eq!(t.flee_fraction(far[0], far[1]), Some(1.0));
        let f = t.flee_fraction(1.25, 1.5).unwrap();
        assert!(f > 0.0 && f < 0.5, "{f}");
        let objectnav = episode(TaskKind::ObjectNav, &["obj_0000"]);
        let o = NavTask::reset(&c, &objectnav, TaskConfig::default(), &Sight::default()).unwrap();
        assert_eq!(o.flee_fraction(1.0, 1.5), None);
    }

    #[test]
    fn bad_episodes_are_rejected() {
        let c = ctx();
        let mut ep = episode(TaskKind::ObjectNav, &["obj_0099"]);
        assert!(matches!(
            NavTask::reset(&c, &ep, TaskConfig::default(), &Sight::default()),
            Err(EpisodeError::Goals { .. })
        ));
        ep.goal_ids = vec!["obj_0000".into()];
        ep.target = Some("Unicorn".into());
        assert!(matches!(
            NavTask::reset(&c, &ep, TaskConfig::default(), &Sight::default()),
            Err(EpisodeError::Goals { .. })
        ));
        ep.target = Some("Mug".into());
        ep.start.x = 4.0; // inside the wall x = 4 (its doorway spans y ∈ [1, 2])
        ep.start.y = 0.5;
        assert!(matches!(
            NavTask::reset(&c, &ep, TaskConfig::default(), &Sight::default()),
            Err(EpisodeError::Unreachable { .. })
        ));
        ep.house = "elsewhere".into();
        assert!(matches!(
            NavTask::reset(&c, &ep, TaskConfig::default(), &Sight::default()),
            Err(EpisodeError::WrongHouse { .. })
        ));
    }
}
