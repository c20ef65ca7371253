//! The map-aware explorer: an ObjectNav expert whose behaviour depends only on what the robot
//! could know, so that a student seeing the same frames can imitate it (ADVISOR's imitation
//! gap; the shortest-path oracle heads for a goal it cannot have seen).
//!
//! * **Exploring.** It keeps a map of the reachable lattice points it has *seen*: those within
//!   [`ExplorerConfig::sight_m`] inside the camera's horizontal field of view with a clear line
//!   on the navigation grid, and those within [`ExplorerConfig::near_m`] of where it stood.
//!   Until a goal instance has been in view it heads for the nearest unseen point (geodesic
//!   distance), the frontier of its map; at the start, with everything unseen, that makes it
//!   look around first. It explores with the camera level, which sees the floor from 1.4 m
//!   on, furniture, and what hangs on walls. The goal's position is never used here.
//! * **Goal in view.** Once a goal instance has shown at least
//!   [`ExplorerConfig::min_goal_pixels`] pixels (the env's segmentation of the robot's own
//!   view), it takes the shortest path to the view points of the instances it has seen and
//!   faces them, as the oracle does.
//! * **End** exactly when the success condition holds (End there succeeds); with
//!   [`ExplorerConfig::end_min_goal_pixels`], only once the goal also shows that many pixels
//!   (or after [`ExplorerConfig::clear_patience`] steps of trying), so that the state where it
//!   stops is one a student can recognise from its frame. It never calls End where End fails
//!   unless it gives up.
//! * **Sweeps.** When every point has been seen without a goal in view, it clears its map and
//!   sweeps the house again, counting points as seen only within half the range
//!   ([`ExplorerConfig::sweeps`]): small goals show only from close by.
//! * **Giving up.** With no unseen reachable point left after the last sweep and no goal seen, or no path to a seen
//!   goal, it calls End and says why ([`Agent::gave_up`]); a frontier it cannot get closer to
//!   for [`ExplorerConfig::patience`] steps is dropped. It never loops without end: every
//!   dropped target shrinks the set of candidates.
//!
//! FleeNav has no goal to find: there it follows the oracle's path to the furthest point,
//! after [`ExplorerConfig::flee_scan_turns`] turns in place with the camera level (a look
//! around, so that the student has seen the room before the route leaves it).

use super::{approach, follow, Agent, OracleAgent};
use crate::env::nav::NavEnv;
use crate::env::{Env, EnvError, Obs};
use crate::house::navgrid::{DistanceField, NavGrid};
use crate::house::Pose;
use crate::task::expert::ExplorerConfig;
use crate::task::{Action, TaskKind};

/// Half the camera's horizontal field of view (degrees): AI2-THOR's 79°.
const HALF_HFOV_DEG: f64 = 39.5;

/// The explorer (see the module doc).
#[derive(Debug, Clone, Default)]
pub struct ExplorerAgent {
    cfg: ExplorerConfig,
    /// House the map belongs to.
    house: String,
    /// Seen flags per reachable lattice point.
    seen: Vec<bool>,
    /// The sweep under way (0-based; see [`ExplorerConfig::sweeps`]).
    sweep: u32,
    /// Goal instances (object indices) seen so far.
    goals: Vec<usize>,
    /// Geodesic field to the view points of `goals`.
    goal_field: Option<DistanceField>,
    /// The frontier point being headed for, its field and the steps spent on it.
    target: Option<(usize, DistanceField, u32)>,
    /// Steps at a goal view point (see [`approach`]).
    stuck_at_goal: u32,
    /// Steps where End would have succeeded but the view was not yet clear.
    unclear: u32,
    /// Why the episode was given up.
    gave_up: Option<String>,
    /// FleeNav: the oracle's route.
    flee: OracleAgent,
    /// FleeNav: the yaw at the last step and the turning done so far (degrees), and the
    /// look-around steps played.
    scan: (Option<f64>, f64, u32),
}

impl ExplorerAgent {
    /// An explorer with these settings.
    pub fn new(cfg: ExplorerConfig) -> ExplorerAgent {
        ExplorerAgent {
            cfg,
            ..ExplorerAgent::default()
        }
    }

    /// Marks the lattice points seen from `pose`.
    fn look(&mut self, nav: &NavGrid, pose: Pose) {
        let r = self.cfg.sight_m / f64::from(1u32 << self.sweep.min(8));
        let near = self.cfg.near_m.min(r);
        for k in nav.lattice_in_box(pose.x - r, pose.y - r, pose.x + r, pose.y + r) {
            if self.seen[k] {
                continue;
            }
            let q = nav.lattice()[k];
            let (dx, dy) = (q[0] - pose.x, q[1] - pose.y);
            let d = dx.hypot(dy);
            let seen = d <= near
                || (d <= r
                    && super::wrap_deg(dy.atan2(dx).to_degrees() - pose.yaw_deg).abs()
                        <= HALF_HFOV_DEG
                    && line_is_clear(nav, [pose.x, pose.y], q));
            self.seen[k] = seen;
        }
    }

    /// The next frontier point: the nearest unseen reachable lattice point (geodesic).
    fn next_target(&self, nav: &NavGrid, pose: Pose) -> Option<usize> {
        // from the robot's cell, or the nearest lattice point when a contact left it on a
        // cell the grid counts as blocked
        let source = if nav.is_reachable(pose.x, pose.y) {
            [pose.x, pose.y]
        } else {
            nav.lattice()[nav.nearest_lattice_index(pose.x, pose.y)?]
        };
        let from = nav.distance_field(&[source]);
        nav.lattice()
            .iter()
            .enumerate()
            .filter(|(k, _)| !self.seen[*k])
            .filter_map(|(k, q)| from.at(q[0], q[1]).map(|d| (d, k)))
            .min_by(|a, b| a.0.total_cmp(&b.0).then(a.1.cmp(&b.1)))
            .map(|(_, k)| k)
    }

    /// FleeNav's look-around, while it lasts: level the camera, then turn left until the
    /// robot has turned [`ExplorerConfig::flee_scan_turns`] × 30° (within half a turn's
    /// step), counted from its poses, so that a student's own turns count too under DAgger.
    /// It ends after turns + 2 of its own steps whatever the poses say (a blocked turn).
    fn look_around(&mut self, pose: Pose) -> Option<Action> {
        let (last, turned, played) = &mut self.scan;
        if let Some(yaw) = *last {
            *turned += super::wrap_deg(pose.yaw_deg - yaw).abs();
        }
        *last = Some(pose.yaw_deg);
        let turns = self.cfg.flee_scan_turns;
        if *turned + 15.0 >= f64::from(turns) * 30.0 || *played >= turns + 2 {
            return None;
        }
        *played += 1;
        Some(if pose.pitch_deg > 15.0 {
            Action::LookUp
        } else {
            Action::RotateLeft
        })
    }

    fn give_up(&mut self, why: &str) -> Action {
        self.gave_up = Some(why.to_string());
        Action::End
    }

    fn explore(&mut self, nav: &NavGrid, pose: Pose, step: f64) -> Action {
        // a level camera sees the floor from 1.4 m on, tables, and what hangs on walls
        if pose.pitch_deg > 15.0 {
            return Action::LookUp;
        }
        if pose.pitch_deg < -15.0 {
            return Action::LookDown;
        }
        // a bounded number of target changes per step: each drops one candidate
        for _ in 0..8 {
            if let Some((k, _, spent)) = &self.target {
                if self.seen[*k] || *spent >= self.cfg.patience {
                    let k = *k;
                    self.seen[k] = true;
                    self.target = None;
                }
            }
            if self.target.is_none() {
                let Some(k) = self.next_target(nav, pose) else {
                    if self.sweep + 1 < self.cfg.sweeps {
                        // look again, closer
                        self.sweep += 1;
                        self.seen.fill(false);
                        self.look(nav, pose);
                        continue;
                    }
                    return self.give_up("explored every reachable place without seeing a goal");
                };
                let field = nav.distance_field(&[nav.lattice()[k]]);
                self.target = Some((k, field, 0));
            }
            let Some((k, field, spent)) = &mut self.target else {
                continue;
            };
            *spent += 1;
            match follow(nav, field, pose, step) {
                Some(a) => return a,
                // arrived or stuck: it is as seen as it will get
                None => self.seen[*k] = true,
            }
        }
        // no target this step made progress: look around
        Action::RotateLeft
    }
}

/// Whether the straight line from `a` to `b` (m) stays on free cells of the grid (sampled every
/// 10 cm; inflated obstacles count as occluders, so the test errs towards "not seen").
fn line_is_clear(nav: &NavGrid, a: [f64; 2], b: [f64; 2]) -> bool {
    let d = (b[0] - a[0]).hypot(b[1] - a[1]);
    let n = (d / 0.1).ceil().max(1.0) as usize;
    (1..n).all(|i| {
        let t = i as f64 / n as f64;
        nav.is_free(a[0] + t * (b[0] - a[0]), a[1] + t * (b[1] - a[1]))
    })
}

impl Agent for ExplorerAgent {
    fn name(&self) -> String {
        "explorer".into()
    }

    fn reset(&mut self, seed: u64) {
        *self = ExplorerAgent::new(self.cfg);
        self.flee.reset(seed);
    }

    fn act(&mut self, env: &mut NavEnv, obs: &Obs) -> Result<Action, EnvError> {
        if env.task() == TaskKind::FleeNav {
            if let Some(a) = self.look_around(env.pose()?) {
                return Ok(a);
            }
            return self.flee.act(env, obs);
        }
        if self.gave_up.is_some() {
            return Ok(Action::End);
        }
        let pose = env.pose()?;
        let house = env.house().ok_or(EnvError::NeedsReset)?.clone();
        let sight = env.goal_sight().ok_or(EnvError::NeedsReset)?;
        if sight.end_succeeds() {
            let clear = sight.pixels >= self.cfg.end_min_goal_pixels;
            if clear || self.unclear >= self.cfg.clear_patience {
                return Ok(Action::End);
            }
            self.unclear += 1;
        }
        let ctx = &house.ctx;
        let nav = &ctx.nav;
        if self.house != ctx.spec.id || self.seen.len() != nav.lattice().len() {
            self.house = ctx.spec.id.clone();
            self.seen = vec![false; nav.lattice().len()];
        }
        self.look(nav, pose);
        if sight.pixels >= self.cfg.min_goal_pixels {
            let new: Vec<usize> = env
                .sight()
                .goals_in_view
                .iter()
                .copied()
                .filter(|g| !self.goals.contains(g))
                .collect();
            if !new.is_empty() {
                self.goals.extend(new);
                self.goal_field = Some(nav.distance_field(&ctx.goal_viewpoints(&self.goals)));
            }
        }
        let step = env.config().actions.step_m;
        Ok(match &self.goal_field {
            Some(field) => {
                let here = field.at(pose.x, pose.y).or_else(|| {
                    let q = nav.lattice()[nav.nearest_lattice_index(pose.x, pose.y)?];
                    field.at(q[0], q[1])
                });
                if here.is_none() {
                    self.give_up("no path to the goal in view")
                } else {
                    approach(ctx, field, &self.goals, pose, step, &mut self.stuck_at_goal)
                        .unwrap_or(Action::RotateLeft)
                }
            }
            None => self.explore(nav, pose, step),
        })
    }

    fn gave_up(&self) -> Option<String> {
        self.gave_up.clone()
    }
}
