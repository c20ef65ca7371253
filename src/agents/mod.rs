//! Reference agents: a uniformly random agent, and a privileged shortest-path oracle that uses
//! the navigation grid and the goal positions (ObjectNav: follow the geodesic path to the
//! nearest goal view point, turn and tilt to face the goal, call End once it is visible;
//! FleeNav: follow the path to the furthest point and call End there). The oracle proves that
//! targets are reachable and the metrics are right.

mod explorer;

pub use crate::task::expert::ExplorerConfig;
pub use explorer::ExplorerAgent;

use crate::env::nav::NavEnv;
use crate::env::{Env, EnvError, Obs};
use crate::house::navgrid::{DistanceField, NavGrid};
use crate::house::Pose;
use crate::task::{Action, TaskKind, Weights};
use rand::Rng;
use rand_chacha::ChaCha8Rng;

pub use crate::env::Agent;

/// Uniformly random over the six actions (End included, as the official random baseline).
#[derive(Debug, Clone)]
pub struct RandomAgent {
    rng: ChaCha8Rng,
}

impl Default for RandomAgent {
    fn default() -> Self {
        RandomAgent {
            rng: crate::seeding::rng(0, "random-agent", 0),
        }
    }
}

impl Agent for RandomAgent {
    fn name(&self) -> String {
        "random".into()
    }

    fn reset(&mut self, seed: u64) {
        self.rng = crate::seeding::rng(seed, "random-agent", 0);
    }

    fn act(&mut self, _env: &mut NavEnv, _obs: &Obs) -> Result<Action, EnvError> {
        Ok(Action::ALL[self.rng.random_range(0..Action::ALL.len())])
    }
}

/// The privileged shortest-path oracle (see the module doc).
#[derive(Debug, Clone, Default)]
pub struct OracleAgent {
    flee_field: Option<DistanceField>,
    /// Consecutive steps at a view point without seeing the goal.
    stuck_at_goal: u32,
}

fn wrap_deg(a: f64) -> f64 {
    (a + 180.0).rem_euclid(360.0) - 180.0
}

/// Turn towards `heading_deg` if more than 15° off, else `None`.
fn turn_towards(yaw_deg: f64, heading_deg: f64) -> Option<Action> {
    let err = wrap_deg(heading_deg - yaw_deg);
    if err > 15.0 {
        Some(Action::RotateLeft)
    } else if err < -15.0 {
        Some(Action::RotateRight)
    } else {
        None
    }
}

/// Greedy descent of a geodesic field in MoveAhead steps of `step` m from `pose`: among the
/// twelve headings reachable by turning, take the one whose move gains most; move if the
/// current heading gains nearly as much, else turn towards it. `None`: arrived (within 0.12 m
/// of a source) or no heading makes progress.
pub(crate) fn follow(
    nav: &NavGrid,
    field: &DistanceField,
    pose: Pose,
    step: f64,
) -> Option<Action> {
    // a MoveAhead from heading `yaw` stays on reachable cells and gets closer
    let ahead_gain = |yaw: f64| -> Option<f64> {
        let (s, c) = yaw.to_radians().sin_cos();
        let clear = (1..=5).all(|k| {
            let t = step * k as f64 / 5.0;
            nav.is_reachable(pose.x + t * c, pose.y + t * s)
        });
        let now = field.at(pose.x, pose.y).or_else(|| {
            let i = nav.nearest_lattice_index(pose.x, pose.y)?;
            let q = nav.lattice()[i];
            field.at(q[0], q[1])
        })?;
        let next = field.at(pose.x + step * c, pose.y + step * s)?;
        (clear && next < now - 0.02).then_some(now - next)
    };
    if field.at(pose.x, pose.y).is_some_and(|d| d < 0.12) {
        return None;
    }
    let (k, gain) = (0..12)
        .filter_map(|k| ahead_gain(pose.yaw_deg + 30.0 * k as f64).map(|g| (k, g)))
        .max_by(|a, b| a.1.total_cmp(&b.1))?;
    let here = ahead_gain(pose.yaw_deg).unwrap_or(0.0);
    Some(if here >= 0.8 * gain {
        Action::MoveAhead
    } else if k <= 6 {
        Action::RotateLeft
    } else {
        Action::RotateRight
    })
}

/// The way to a goal instance once its view points' `field` is known: descend the field to a
/// view point; there (or after 12 steps there without seeing it, descending again), face the
/// nearest of `goals`, tilt towards it, and nudge forward. `stuck` counts the steps at a view
/// point. The caller calls End itself when the success condition holds.
pub(crate) fn approach(
    house: &crate::task::episode::HouseContext,
    field: &DistanceField,
    goals: &[usize],
    pose: Pose,
    step: f64,
    stuck: &mut u32,
) -> Option<Action> {
    let at_goal = field.at(pose.x, pose.y).is_some_and(|d| d < 0.12);
    if !at_goal || *stuck > 12 {
        if let Some(a) = follow(&house.nav, field, pose, step) {
            return Some(a);
        }
    }
    // at a view point: face the nearest goal and tilt towards it
    *stuck += 1;
    let c = goals
        .iter()
        .map(|&g| house.spec.objects[g].aabb.center())
        .min_by(|a, b| {
            let da = (a[0] - pose.x).hypot(a[1] - pose.y);
            let db = (b[0] - pose.x).hypot(b[1] - pose.y);
            da.total_cmp(&db)
        })?;
    let heading = (c[1] - pose.y).atan2(c[0] - pose.x).to_degrees();
    if let Some(a) = turn_towards(pose.yaw_deg, heading) {
        return Some(a);
    }
    let horizontal = (c[0] - pose.x).hypot(c[1] - pose.y).max(0.05);
    let down = (crate::task::episode::AGENT_POINT_HEIGHT_M - c[2])
        .atan2(horizontal)
        .to_degrees();
    let want = ((down / 30.0).round() * 30.0).clamp(-30.0, 60.0);
    Some(if want > pose.pitch_deg + 15.0 {
        Action::LookDown
    } else if want < pose.pitch_deg - 15.0 {
        Action::LookUp
    } else {
        // facing it and tilted towards it but not seeing it: nudge forward
        Action::MoveAhead
    })
}

impl Agent for OracleAgent {
    fn name(&self) -> String {
        "oracle".into()
    }

    fn reset(&mut self, _seed: u64) {
        self.flee_field = None;
        self.stuck_at_goal = 0;
    }

    fn act(&mut self, env: &mut NavEnv, _obs: &Obs) -> Result<Action, EnvError> {
        let pose = env.pose()?;
        let house = env.house().ok_or(EnvError::NeedsReset)?.clone();
        let state = env.task_state().ok_or(EnvError::NeedsReset)?;
        let step = env.config().actions.step_m;
        match env.task() {
            TaskKind::FleeNav => {
                if self.flee_field.is_none() {
                    let far = state.furthest_point().ok_or(EnvError::NeedsReset)?;
                    self.flee_field = Some(house.ctx.nav.distance_field(&[far]));
                }
                let field = self.flee_field.as_ref().ok_or(EnvError::NeedsReset)?;
                Ok(follow(&house.ctx.nav, field, pose, step).unwrap_or(Action::End))
            }
            TaskKind::ObjectNav => {
                if env.goal_sight().is_some_and(|g| g.end_succeeds()) {
                    return Ok(Action::End);
                }
                let field = state.goal_field().ok_or(EnvError::NeedsReset)?;
                let goals = state.goals();
                approach(
                    &house.ctx,
                    field,
                    goals,
                    pose,
                    step,
                    &mut self.stuck_at_goal,
                )
                .ok_or(EnvError::NeedsReset)
            }
        }
    }
}

/// Why a [`PolicyAgent`] could not be loaded.
#[cfg(feature = "tch")]
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum PolicyAgentError {
    /// The checkpoint's files are missing or malformed.
    #[error(transparent)]
    Policy(#[from] crate::policy::PolicyError),
    /// The checkpoint was trained for another task.
    #[error("checkpoint {path} is a {checkpoint} policy, the envs run {env}")]
    Task {
        /// The checkpoint.
        path: std::path::PathBuf,
        /// Its task.
        checkpoint: &'static str,
        /// The env's task.
        env: &'static str,
    },
    /// A stop rule for a network without goal heads, or a threshold outside (0, 1).
    #[error("{rule}: {why}")]
    EndGate {
        /// The rule asked for.
        rule: crate::policy::StopRule,
        /// What is wrong.
        why: &'static str,
    },
}

/// A trained actor-critic checkpoint playing episodes: the GRU state is carried across steps
/// and cleared at each episode start, the weights fed to the network are the env's
/// (`env.weights()`), and actions are sampled from the categorical with a stream seeded per
/// episode, as AllenAct's evaluation does (no arg-max).
#[cfg(feature = "tch")]
pub struct PolicyAgent {
    net: crate::policy::ActorCritic,
    name: String,
    hidden: tch::Tensor,
    prev_action: i64,
    rng: ChaCha8Rng,
    stop_rule: Option<crate::policy::StopRule>,
}

#[cfg(feature = "tch")]
impl std::fmt::Debug for PolicyAgent {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "PolicyAgent({})", self.name)
    }
}

#[cfg(feature = "tch")]
impl PolicyAgent {
    /// The checkpoint directory `path` names: `path` itself when it holds a model, else (a
    /// training run directory) its newest checkpoint; `path` unchanged when it has neither.
    pub fn checkpoint_dir(path: &std::path::Path) -> std::path::PathBuf {
        use crate::policy::checkpoint::MODEL_FILE;
        if path.join(MODEL_FILE).exists() {
            return path.to_path_buf();
        }
        crate::policy::checkpoint_dir::CheckpointDir::of_run(path)
            .latest()
            .ok()
            .flatten()
            .map_or_else(|| path.to_path_buf(), |(_, p)| p)
    }

    /// Loads the checkpoint at `path` (see [`PolicyAgent::checkpoint_dir`]) on the CPU for
    /// envs running `task`; `name` is the policy name used in records.
    ///
    /// # Errors
    /// Missing or malformed checkpoint files; a checkpoint for another task.
    pub fn load(
        path: &std::path::Path,
        task: TaskKind,
        name: impl Into<String>,
    ) -> Result<PolicyAgent, PolicyAgentError> {
        let dir = PolicyAgent::checkpoint_dir(path);
        let net = crate::policy::ActorCritic::load(&dir, tch::Device::Cpu)?;
        let trained = net.config().task;
        if trained != task {
            return Err(PolicyAgentError::Task {
                path: dir,
                checkpoint: trained.name(),
                env: task.name(),
            });
        }
        let hidden = net.initial_hidden(1);
        let stop_rule = net.config().stop_rule();
        Ok(PolicyAgent {
            net,
            name: name.into(),
            hidden,
            prev_action: crate::policy::NO_PREV_ACTION,
            rng: crate::seeding::rng(0, "policy-agent", 0),
            stop_rule,
        })
    }

    /// Plays End by `rule` on the network's own "End would succeed" head (see [`crate::policy::StopRule`]):
    /// a decision rule on the policy's outputs, which see only observations; not the paper's
    /// policy, which samples End like any action. It replaces the rule a checkpoint trained
    /// with a stop head (`NetConfig::end_head`) brings.
    ///
    /// # Errors
    /// The network has no goal heads, or the rule's threshold is not in (0, 1).
    pub fn with_stop_rule(
        mut self,
        rule: crate::policy::StopRule,
    ) -> Result<PolicyAgent, PolicyAgentError> {
        let p = rule.threshold();
        let why = if !(p > 0.0 && p < 1.0) {
            Some("the threshold must lie in (0, 1)")
        } else if !self.net.config().aux_heads {
            Some("the checkpoint has no goal heads (train it with --aux-heads)")
        } else {
            None
        };
        if let Some(why) = why {
            return Err(PolicyAgentError::EndGate { rule, why });
        }
        self.stop_rule = Some(rule);
        Ok(self)
    }

    /// The action for observation `obs` under `weights`, outside any env (the Python
    /// package steps its policies this way): one step of the GRU, sampled as in `act`.
    ///
    /// # Errors
    /// Weights of another task; an observation the network cannot take (wrong size, a
    /// missing target).
    pub fn act_on(&mut self, obs: &Obs, weights: &Weights) -> Result<Action, EnvError> {
        use crate::policy::{weight_input, PolicyInput, NO_PREV_ACTION};
        use tch::{Kind, Tensor};
        let task = self.net.config().task;
        if weights.task() != task {
            return Err(EnvError::WrongTask {
                expected: task.name(),
                got: weights.task().name(),
            });
        }
        let policy_err = |e: crate::policy::PolicyError| EnvError::Render(format!("policy: {e}"));
        let observed = self.net.observe(&[obs], &[false]).map_err(policy_err)?;
        let w = weight_input(self.net.config(), weights);
        let weights = self.net.weights_tensor(&[&w]).map_err(policy_err)?;
        let start = f32::from(u8::from(self.prev_action == NO_PREV_ACTION));
        let u = |x: &Tensor| x.unsqueeze(0);
        let goal = observed.goal.as_ref().map(u);
        let out = tch::no_grad(|| {
            self.net.forward(
                &PolicyInput {
                    visual: &u(&observed.visual),
                    goal: goal.as_ref(),
                    weights: &u(&weights),
                    prev_action: &Tensor::of_slice(&[self.prev_action]).view([1, 1]),
                    start: &Tensor::of_slice(&[start]).view([1, 1]),
                },
                &self.hidden,
            )
        });
        let mut probs: Vec<f32> = Vec::from(&out.logits.view([-1]).softmax(-1, Kind::Float));
        if let (Some(rule), Some(aux)) = (self.stop_rule, &out.aux) {
            let end_logit = aux
                .view([-1])
                .double_value(&[crate::policy::AUX_END_SUCCEEDS]);
            rule.apply_to_logit(&mut probs, end_logit);
        }
        let picked = crate::policy::sample_action(&probs, &mut self.rng);
        self.hidden = out.hidden;
        self.prev_action = picked as i64;
        Ok(Action::ALL[picked])
    }

    /// The network.
    pub fn net(&self) -> &crate::policy::ActorCritic {
        &self.net
    }
}

#[cfg(feature = "tch")]
impl Agent for PolicyAgent {
    fn name(&self) -> String {
        self.name.clone()
    }

    fn reset(&mut self, seed: u64) {
        self.hidden = self.net.initial_hidden(1);
        self.prev_action = crate::policy::NO_PREV_ACTION;
        self.rng = crate::seeding::rng(seed, "policy-agent", 0);
    }

    fn act(&mut self, env: &mut NavEnv, obs: &Obs) -> Result<Action, EnvError> {
        let task = self.net.config().task;
        if env.task() != task {
            return Err(EnvError::WrongTask {
                expected: env.task().name(),
                got: task.name(),
            });
        }
        let weights = env.weights().clone();
        self.act_on(obs, &weights)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn turning_picks_the_short_way() {
        assert_eq!(turn_towards(0.0, 40.0), Some(Action::RotateLeft));
        assert_eq!(turn_towards(170.0, -170.0), Some(Action::RotateLeft));
        assert_eq!(turn_towards(10.0, -30.0), Some(Action::RotateRight));
        assert_eq!(turn_towards(0.0, 10.0), None);
    }

    #[cfg(feature = "tch")]
    #[test]
    fn a_policy_agent_refuses_another_tasks_checkpoint_and_finds_run_checkpoints() {
        use crate::policy::{ActorCritic, EncoderKind, NetConfig, Preset, StopRule};
        let dir = tempfile::tempdir().unwrap();
        let cfg = NetConfig::preset(Preset::Cpu, TaskKind::FleeNav, EncoderKind::Codebook);
        let net = ActorCritic::new(&cfg, tch::Device::Cpu, 1).unwrap();
        let ckpt = dir.path().join("checkpoints/update-0000000003");
        std::fs::create_dir_all(&ckpt).unwrap();
        net.save(&ckpt).unwrap();
        // a run directory resolves to its newest checkpoint
        assert_eq!(PolicyAgent::checkpoint_dir(dir.path()), ckpt);
        assert_eq!(PolicyAgent::checkpoint_dir(&ckpt), ckpt);
        let agent = PolicyAgent::load(dir.path(), TaskKind::FleeNav, "p").unwrap();
        assert_eq!(agent.name(), "p");
        assert_eq!(agent.net().config().task, TaskKind::FleeNav);
        let err = PolicyAgent::load(&ckpt, TaskKind::ObjectNav, "p").unwrap_err();
        assert!(matches!(err, PolicyAgentError::Task { .. }), "{err}");
        assert!(err.to_string().contains("fleenav"), "{err}");
        // an End gate needs the goal heads, and a threshold inside (0, 1)
        let err = agent.with_stop_rule(StopRule::Gate(0.5)).unwrap_err();
        assert!(err.to_string().contains("no goal heads"), "{err}");
        let mut cfg = NetConfig::preset(Preset::Cpu, TaskKind::ObjectNav, EncoderKind::Codebook);
        cfg.aux_heads = true;
        let saved = |cfg: &NetConfig, name: &str| {
            let path = dir.path().join(name);
            std::fs::create_dir_all(&path).unwrap();
            ActorCritic::new(cfg, tch::Device::Cpu, 1)
                .unwrap()
                .save(&path)
                .unwrap();
            path
        };
        let heads = saved(&cfg, "heads");
        let load = || PolicyAgent::load(&heads, TaskKind::ObjectNav, "h").unwrap();
        assert!(load().with_stop_rule(StopRule::Gate(0.5)).is_ok());
        assert_eq!(load().stop_rule, None);
        // a checkpoint trained with a stop head plays with it
        cfg.end_head = Some(0.4);
        let headed = saved(&cfg, "headed");
        let agent = PolicyAgent::load(&headed, TaskKind::ObjectNav, "s").unwrap();
        assert_eq!(agent.stop_rule, Some(StopRule::Head(0.4)));
        // and one trained with two ways to End plays with those
        cfg.end_head = None;
        cfg.end_override = Some(0.6);
        let agent = PolicyAgent::load(&saved(&cfg, "override"), TaskKind::ObjectNav, "o").unwrap();
        assert_eq!(agent.stop_rule, Some(StopRule::Override(0.6)));
        assert!(load().with_stop_rule(StopRule::Head(0.5)).is_ok());
        for bad in [0.0, 1.0, f32::NAN] {
            let err = load().with_stop_rule(StopRule::Head(bad)).unwrap_err();
            assert!(err.to_string().contains("(0, 1)"), "{err}");
        }
    }
}
