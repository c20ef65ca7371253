//! [`VecEnv`]: N navigation envs on the library's `ThreadedVecEnv`, one worker thread (own
//! `MjData` and EGL context) per env, the compiled houses shared. Python's single env is the
//! same class with N = 1, so the single and batched envs run the same code.
//!
//! Episodes: `reset` takes, per env, an episode (index or id) or picks one with the env's own
//! stream, which a seed restarts (`seeding::rng(seed, "python-episodes", 0)`); an autoreset
//! draws the next episode from that stream. So env `i` of a batch reset with seed `s + i`
//! plays the episodes a single env reset with seed `s + i` plays.
//!
//! The reward vector: entry k is objective k's sub-reward plus the success reward (which is
//! shared by every objective), so that `w · r` for weights `w` on the simplex is the library's
//! `scalarize(w, sub_rewards, success_reward)` — what MO-Gymnasium's `LinearReward` computes.
//! The raw sub-rewards and the success reward are in the info
//! (`docs/python.md#the-reward-vector`).

use crate::args;
use crate::errors::{bad, check_process, lib_err, to_py};
use numpy::prelude::*;
use numpy::{PyArray1, PyReadonlyArray1, PyReadonlyArray2};
use promptnav::env::bank::HouseBank;
use promptnav::env::nav::EnvConfig;
use promptnav::env::threaded::{Done, Order, ThreadedVecEnv};
use promptnav::env::{EnvError, Info, Obs, Step};
use promptnav::mjcf::robot::Robot;
use promptnav::mjcf::{Physics, Quality};
use promptnav::render::frames::parse_size;
use promptnav::sim::Mode;
use promptnav::task::episode_set::EpisodeSet;
use promptnav::task::nav::EpisodeMetrics;
use promptnav::task::{Action, TaskKind, Weights};
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyList, PySequence};
use rand::Rng;
use rand_chacha::ChaCha8Rng;
use std::path::Path;
use std::sync::Mutex;

/// One info value of one env.
#[derive(Debug, Clone)]
enum V {
    F(f64),
    B(bool),
    I(i64),
    S(String),
}

/// The info of one env after a reset or step: named values, the raw sub-rewards and the
/// weights.
#[derive(Debug, Default)]
struct Row {
    values: Vec<(&'static str, V)>,
    sub_rewards: Vec<f64>,
    weights: Vec<f64>,
    success_reward: f64,
    terminated: bool,
    truncated: bool,
}

impl Row {
    fn put(&mut self, k: &'static str, v: V) {
        self.values.push((k, v));
    }
}

struct Core {
    env: ThreadedVecEnv,
    set: EpisodeSet,
    task: TaskKind,
    width: usize,
    height: usize,
    /// Each env's episode stream.
    rngs: Vec<ChaCha8Rng>,
    weights: Vec<Weights>,
    /// Index into `set.episodes` of each env's current episode.
    current: Vec<Option<usize>>,
    /// The last step ended the env's episode.
    ended: Vec<bool>,
    collisions: Vec<i64>,
    steps: Vec<i64>,
    rgb: Vec<u8>,
    /// Depth frames (metres), where the env observes depth; else empty.
    depth: Vec<f32>,
    goal: Vec<i64>,
}

/// What a reset of one env asks for.
struct ResetAsk {
    seed: Option<u64>,
    episode: Option<usize>,
    weights: Option<Weights>,
}

impl ResetAsk {
    /// The next episode of the env's stream, with its weights unchanged (an autoreset).
    fn next() -> ResetAsk {
        ResetAsk {
            seed: None,
            episode: None,
            weights: None,
        }
    }
}

impl Core {
    fn frame_len(&self) -> usize {
        self.width * self.height * 3
    }

    /// The order that resets env `i` as `ask` says.
    fn reset_order(&mut self, i: usize, ask: ResetAsk) -> Order {
        if let Some(s) = ask.seed {
            self.rngs[i] = episode_stream(s);
        }
        let n = self.set.episodes.len();
        let index = ask
            .episode
            .unwrap_or_else(|| self.rngs[i].random_range(0..n));
        if let Some(w) = ask.weights {
            self.weights[i] = w;
        }
        let seed = self.rngs[i].random::<u64>();
        self.current[i] = Some(index);
        Order::Reset {
            episode: Box::new(self.set.episodes[index].clone()),
            weights: self.weights[i].clone(),
            seed,
        }
    }

    fn take_obs(&mut self, i: usize, obs: &Obs) {
        let len = self.frame_len();
        self.rgb[i * len..(i + 1) * len].copy_from_slice(&obs.rgb);
        if !self.depth.is_empty() {
            let len = self.width * self.height;
            self.depth[i * len..(i + 1) * len].copy_from_slice(&obs.depth);
        }
        self.goal[i] = obs.target.map_or(-1, |t| t as i64);
    }

    fn reset_row(&mut self, i: usize, obs: &Obs, info: &Info) -> Row {
        self.take_obs(i, obs);
        self.ended[i] = false;
        self.collisions[i] = 0;
        self.steps[i] = 0;
        let index = self.current[i].unwrap_or(0);
        let ep = &self.set.episodes[index];
        let mut row = Row {
            sub_rewards: vec![0.0; self.task.k()],
            weights: info.weights.clone(),
            ..Row::default()
        };
        row.put("episode_id", V::S(ep.id.clone()));
        row.put("house", V::S(ep.house.clone()));
        self.common(i, &mut row, info, 0.0, 0.0);
        row
    }

    /// The values every info carries.
    fn common(&self, i: usize, row: &mut Row, info: &Info, success_reward: f64, reward: f64) {
        let term = |k: &str| info.terms.get(k).copied().unwrap_or(0.0);
        row.put("episode_index", V::I(self.current[i].unwrap_or(0) as i64));
        row.put("success", V::F(f64::from(u8::from(info.success))));
        row.put("success_reward", V::F(success_reward));
        row.put("reward", V::F(reward));
        row.put("collided", V::B(info.collided));
        row.put("collisions", V::I(self.collisions[i]));
        row.put("action_success", V::B(info.action_success));
        row.put("sim_warning", V::B(info.sim_warning));
        row.put("safety_reachability", V::F(term("safety_reachability")));
        row.put("safety_collision", V::F(term("safety_collision")));
        row.put("elapsed_steps", V::I(self.steps[i]));
        if let Some(g) = info.goal {
            row.put("goal_pixels", V::I(i64::from(g.pixels)));
            row.put("end_succeeds", V::B(g.end_succeeds()));
        }
    }

    fn step_row(&mut self, i: usize, step: &Step) -> Row {
        self.take_obs(i, &step.obs);
        self.steps[i] += 1;
        self.collisions[i] += i64::from(step.info.collided);
        self.ended[i] = step.terminated || step.truncated;
        let mut row = Row {
            sub_rewards: step.sub_rewards.0.clone(),
            weights: step.info.weights.clone(),
            success_reward: step.success_reward,
            terminated: step.terminated,
            truncated: step.truncated,
            ..Row::default()
        };
        self.common(i, &mut row, &step.info, step.success_reward, step.reward);
        row
    }

    /// The episode's metrics, on the row of its last step.
    fn end_values(&self, row: &mut Row, m: &EpisodeMetrics) {
        // the episode's success (FleeNav: normalised) replaces the step's flag
        if let Some((_, v)) = row.values.iter_mut().find(|(k, _)| *k == "success") {
            *v = V::F(m.success);
        }
        let objectnav = self.task == TaskKind::ObjectNav;
        row.put("episode_length", V::I(i64::from(m.episode_length)));
        row.put("path_length", V::F(m.path_length));
        row.put("failed_moves", V::I(i64::from(m.failed_moves)));
        if objectnav {
            row.put("spl", V::F(m.spl));
            row.put("spl_geodesic", V::F(m.spl_geodesic));
            row.put("distance_to_goal", V::F(m.distance_to_goal));
        } else {
            row.put("plopl", V::F(m.spl));
            row.put("distance_to_furthest", V::F(m.distance_to_goal));
        }
        if let Some(o) = m.outcome {
            row.put("goal_seen", V::B(o.goal_seen));
            row.put("goal_reached", V::B(o.goal_reached));
            row.put("stopped_wrong", V::B(o.stopped_wrong));
            row.put("timed_out", V::B(o.timed_out));
        }
    }

    /// Carries out `orders`; returns each env's info row (`None` for an idle env).
    fn carry_out(&mut self, orders: Vec<Order>) -> Result<Vec<Option<Row>>, EnvError> {
        let done = self.env.carry_out(orders)?;
        let mut rows = Vec::with_capacity(done.len());
        for (i, d) in done.into_iter().enumerate() {
            rows.push(match d {
                Done::Idle => None,
                Done::Reset(obs, info) => Some(self.reset_row(i, &obs, &info)),
                Done::Step(step) => {
                    let mut row = self.step_row(i, &step);
                    if self.ended[i] {
                        let (metrics, _, _) = self.env.episode_summary(i)?;
                        if let Some(m) = metrics {
                            self.end_values(&mut row, &m);
                        }
                    }
                    Some(row)
                }
            });
        }
        Ok(rows)
    }
}

/// The info of a batch as Gymnasium's vector envs give it: each key an array over the envs
/// with a boolean `_key` array saying which envs have it; `sub_rewards` a dict of such
/// arrays, one per objective; `weights` an (N, K) array.
fn infos<'py>(
    py: Python<'py>,
    task: TaskKind,
    rows: &[Option<Row>],
) -> PyResult<Bound<'py, PyDict>> {
    let n = rows.len();
    let d = PyDict::new(py);
    let mut keys: Vec<&'static str> = Vec::new();
    for r in rows.iter().flatten() {
        for (k, _) in &r.values {
            if !keys.contains(k) {
                keys.push(k);
            }
        }
    }
    for k in keys {
        let mask: Vec<bool> = rows
            .iter()
            .map(|r| {
                r.as_ref()
                    .is_some_and(|r| r.values.iter().any(|(kk, _)| *kk == k))
            })
            .collect();
        let get = |i: usize| {
            rows[i].as_ref().and_then(|r| {
                r.values
                    .iter()
                    .find(|(kk, _)| *kk == k)
                    .map(|(_, v)| v.clone())
            })
        };
        let first = (0..n).find_map(get).expect("a key comes from some row");
        match first {
            V::F(_) => {
                let v = column(n, &get, |v| if let V::F(x) = v { Some(x) } else { None });
                d.set_item(k, PyArray1::from_vec(py, v))?;
            }
            V::B(_) => {
                let v = column(n, &get, |v| if let V::B(x) = v { Some(x) } else { None });
                d.set_item(k, PyArray1::from_vec(py, v))?;
            }
            V::I(_) => {
                let v = column(n, &get, |v| if let V::I(x) = v { Some(x) } else { None });
                d.set_item(k, PyArray1::from_vec(py, v))?;
            }
            V::S(_) => {
                let v = column(n, &get, |v| if let V::S(x) = v { Some(x) } else { None });
                d.set_item(k, PyList::new(py, v)?)?;
            }
        }
        d.set_item(format!("_{k}"), PyArray1::from_vec(py, mask))?;
    }
    let present: Vec<bool> = rows.iter().map(Option::is_some).collect();
    let sub = PyDict::new(py);
    for (j, o) in task.objectives().iter().enumerate() {
        let v: Vec<f64> = rows
            .iter()
            .map(|r| r.as_ref().map_or(0.0, |r| r.sub_rewards[j]))
            .collect();
        sub.set_item(o.name(), PyArray1::from_vec(py, v))?;
    }
    d.set_item("sub_rewards", sub)?;
    d.set_item("_sub_rewards", PyArray1::from_vec(py, present.clone()))?;
    let k = task.k();
    let w: Vec<f64> = rows
        .iter()
        .flat_map(|r| {
            r.as_ref()
                .map_or_else(|| vec![0.0; k], |r| r.weights.clone())
        })
        .collect();
    d.set_item("weights", PyArray1::from_vec(py, w).reshape([n, k])?)?;
    d.set_item("_weights", PyArray1::from_vec(py, present))?;
    Ok(d)
}

/// One info key over the envs: each env's value of the key's type, the type's default where
/// the env has none (its `_key` mask says so).
fn column<T: Default>(
    n: usize,
    get: &dyn Fn(usize) -> Option<V>,
    pick: impl Fn(V) -> Option<T>,
) -> Vec<T> {
    (0..n)
        .map(|i| get(i).and_then(&pick).unwrap_or_default())
        .collect()
}

/// Parses a task name as the command line spells it.
pub fn parse_task(task: &str) -> PyResult<TaskKind> {
    TaskKind::parse(task).map_err(lib_err)
}

/// Weights for `task` that must lie on the simplex, as a MO-Gymnasium user passes them (and
/// as evaluation configuration files must).
pub fn simplex_weights(task: TaskKind, w: &[f64]) -> PyResult<Weights> {
    Weights::on_simplex(task, w).map_err(lib_err)
}

/// N navigation envs (see the module doc). Made by the `promptnav` package's env classes.
#[pyclass(module = "promptnav._native", frozen)]
pub struct VecEnv {
    core: Mutex<Option<Core>>,
    made_in: u32,
    task: TaskKind,
    n: usize,
    width: usize,
    height: usize,
    split: String,
    episodes: usize,
    depth: bool,
}

impl VecEnv {
    fn with_core<T>(&self, f: impl FnOnce(&mut Core) -> PyResult<T>) -> PyResult<T> {
        check_process(self.made_in, "env")?;
        let mut g = self.core.lock().unwrap_or_else(|e| e.into_inner());
        let core = g
            .as_mut()
            .ok_or_else(|| pyo3::exceptions::PyRuntimeError::new_err("the env is closed"))?;
        f(core)
    }

    /// The observation arrays: `rgb` (N, H, W, 3), `goal` (N,) and, where observed,
    /// `depth` (N, H, W).
    fn frames<'py>(&self, py: Python<'py>, core: &Core) -> PyResult<Bound<'py, PyDict>> {
        let d = PyDict::new(py);
        let rgb =
            PyArray1::from_slice(py, &core.rgb).reshape([self.n, self.height, self.width, 3])?;
        d.set_item("rgb", rgb)?;
        d.set_item("goal", PyArray1::from_slice(py, &core.goal))?;
        if !core.depth.is_empty() {
            let depth =
                PyArray1::from_slice(py, &core.depth).reshape([self.n, self.height, self.width])?;
            d.set_item("depth", depth)?;
        }
        Ok(d)
    }

    /// What resetting one env asks for, checked: its seed, episode (index or id) and weights.
    fn ask(
        &self,
        core: &Core,
        seed: Option<u64>,
        episode: Option<&Bound<'_, PyAny>>,
        weights: Option<&[f64]>,
    ) -> PyResult<ResetAsk> {
        Ok(ResetAsk {
            seed,
            episode: episode.map(|e| self.episode_index(core, e)).transpose()?,
            weights: weights.map(|w| simplex_weights(self.task, w)).transpose()?,
        })
    }

    fn single(&self) -> PyResult<()> {
        if self.n == 1 {
            Ok(())
        } else {
            Err(bad(format!(
                "reset_one / step_one are for a single env; this one has {} envs",
                self.n
            )))
        }
    }

    /// Env 0's observation: `rgb` (H, W, 3), `goal` (an int; ObjectNav) and, where observed,
    /// `depth` (H, W).
    fn frame_one<'py>(&self, py: Python<'py>, core: &Core) -> PyResult<Bound<'py, PyDict>> {
        let d = PyDict::new(py);
        let (h, w) = (self.height, self.width);
        d.set_item(
            "rgb",
            PyArray1::from_slice(py, &core.rgb).reshape([h, w, 3])?,
        )?;
        if self.task == TaskKind::ObjectNav {
            d.set_item("goal", core.goal[0])?;
        }
        if !core.depth.is_empty() {
            d.set_item(
                "depth",
                PyArray1::from_slice(py, &core.depth).reshape([h, w])?,
            )?;
        }
        Ok(d)
    }

    fn episode_index(&self, core: &Core, e: &Bound<'_, PyAny>) -> PyResult<usize> {
        if let Ok(id) = e.extract::<String>() {
            return core
                .set
                .episodes
                .iter()
                .position(|x| x.id == id)
                .ok_or_else(|| {
                    bad(format!(
                        "episode '{id}' is not in this env's episode list ({})",
                        core.set.split
                    ))
                });
        }
        let n = core.set.episodes.len();
        let index = match args::whole::<usize>(e, "episode") {
            Ok(i) => Some(i).filter(|&i| i < n),
            // negative or past any index
            Err(err) if err.is_instance_of::<PyValueError>(e.py()) => None,
            Err(_) => {
                return Err(bad(
                    "an episode is given by its index (int) or its id (str)",
                ))
            }
        };
        index.ok_or_else(|| {
            bad(format!(
                "episode index {e} is out of range: this env has {n} episodes ({})",
                core.set.split
            ))
        })
    }

    /// Each env's reset seed: none; `seed + i` for an int `seed` (as at construction); or one
    /// seed (or `None`) per env from a sequence.
    fn seeds(&self, seed: Option<&Bound<'_, PyAny>>) -> PyResult<Vec<Option<u64>>> {
        let n = self.n;
        let Some(seed) = seed else {
            return Ok(vec![None; n]);
        };
        let Ok(list) = seed.cast::<PySequence>() else {
            let base = args::seed(seed)?;
            return Ok((0..n).map(|i| Some(env_seed(base, i))).collect());
        };
        let seeds = (0..list.len()?)
            .map(|i| args::seed_or_none(&list.get_item(i)?))
            .collect::<PyResult<Vec<_>>>()?;
        if seeds.len() != n {
            return Err(bad(format!(
                "seed has {} entries, the env has {n} envs",
                seeds.len()
            )));
        }
        Ok(seeds)
    }
}

/// An action index in the official order.
fn parse_action(a: i64) -> PyResult<Action> {
    usize::try_from(a)
        .ok()
        .and_then(Action::from_index)
        .ok_or_else(|| {
            bad(format!(
                "action {a} is not one of the {} actions (0 to {})",
                Action::ALL.len(),
                Action::ALL.len() - 1
            ))
        })
}

/// The seed of env `i`'s episode stream in a batch made (or reset) with seed `seed`.
fn env_seed(seed: u64, i: usize) -> u64 {
    seed.wrapping_add(i as u64)
}

/// The episode stream a seed starts.
fn episode_stream(seed: u64) -> ChaCha8Rng {
    promptnav::seeding::rng(seed, "python-episodes", 0)
}

fn env_err(e: EnvError) -> PyErr {
    lib_err(e)
}

/// Resets the envs `asks` names (`None`: left alone), all at once; their info rows.
fn restart(
    py: Python<'_>,
    core: &mut Core,
    asks: Vec<Option<ResetAsk>>,
) -> PyResult<Vec<Option<Row>>> {
    let orders = asks
        .into_iter()
        .enumerate()
        .map(|(i, ask)| match ask {
            Some(a) => core.reset_order(i, a),
            None => Order::Idle,
        })
        .collect();
    py.detach(|| core.carry_out(orders)).map_err(env_err)
}

/// Steps every env with its action, all at once; with `autoreset`, an env whose episode ended
/// at the previous step is reset instead (reward 0, not done), else stepping it is an error.
/// Returns the info rows, the rewards (N × K, row-major), `terminated` and `truncated`.
#[allow(clippy::type_complexity)]
fn advance(
    py: Python<'_>,
    core: &mut Core,
    actions: &[Action],
    autoreset: bool,
) -> PyResult<(Vec<Option<Row>>, Vec<f64>, Vec<bool>, Vec<bool>)> {
    let n = actions.len();
    let mut orders = Vec::with_capacity(n);
    let mut was_reset = vec![false; n];
    for (i, &a) in actions.iter().enumerate() {
        if core.ended[i] && autoreset {
            was_reset[i] = true;
            orders.push(core.reset_order(i, ResetAsk::next()));
        } else if core.current[i].is_none() || core.ended[i] {
            return Err(env_err(EnvError::NeedsReset));
        } else {
            orders.push(Order::Step(a));
        }
    }
    let rows = py.detach(|| core.carry_out(orders)).map_err(env_err)?;
    let k = core.task.k();
    let mut rewards = vec![0.0; n * k];
    let mut term = vec![false; n];
    let mut trunc = vec![false; n];
    for (i, r) in rows.iter().enumerate() {
        let Some(r) = r else { continue };
        if was_reset[i] {
            continue;
        }
        for j in 0..k {
            rewards[i * k + j] = r.sub_rewards[j] + r.success_reward;
        }
        term[i] = r.terminated;
        trunc[i] = r.truncated;
    }
    Ok((rows, rewards, term, trunc))
}

/// One env's info as plain Python values (the single env's: no arrays, no masks).
fn info_one<'py>(py: Python<'py>, task: TaskKind, row: &Row) -> PyResult<Bound<'py, PyDict>> {
    let d = PyDict::new(py);
    for (k, v) in &row.values {
        match v {
            V::F(x) => d.set_item(k, x)?,
            V::B(b) => d.set_item(k, b)?,
            V::I(i) => d.set_item(k, i)?,
            V::S(s) => d.set_item(k, s)?,
        }
    }
    let sub = PyDict::new(py);
    for (o, v) in task.objectives().iter().zip(&row.sub_rewards) {
        sub.set_item(o.name(), v)?;
    }
    d.set_item("sub_rewards", sub)?;
    d.set_item("weights", PyArray1::from_slice(py, &row.weights))?;
    Ok(d)
}

/// What the single env's `step` returns.
type One<'py> = (
    Bound<'py, PyDict>,
    Bound<'py, PyAny>,
    bool,
    bool,
    Bound<'py, PyDict>,
);

type Batch<'py> = (
    Bound<'py, PyDict>,
    Bound<'py, PyAny>,
    Bound<'py, PyAny>,
    Bound<'py, PyAny>,
    Bound<'py, PyDict>,
);

#[pymethods]
impl VecEnv {
    /// Makes `num_envs` envs of `task` over the episodes `episodes` (a built-in split name or
    /// an episodes file; built-in splits are generated under `splits_dir`), with frames of
    /// `size` (`WxH`, as the command line's `--size`), observing depth too with `depth`.
    #[new]
    #[pyo3(signature = (task, episodes, num_envs=1, size="224x224", mode="physics", quality="fast", seed=0, houses=None, splits_dir=".promptnav/splits", weights=None, depth=false, physics="reference"))]
    #[allow(clippy::too_many_arguments)]
    fn new(
        py: Python<'_>,
        task: &str,
        episodes: &str,
        #[pyo3(from_py_with = args::num_envs)] num_envs: usize,
        size: &str,
        mode: &str,
        quality: &str,
        #[pyo3(from_py_with = args::seed)] seed: u64,
        houses: Option<&str>,
        splits_dir: &str,
        #[pyo3(from_py_with = args::weights_or_none)] weights: Option<Vec<f64>>,
        depth: bool,
        physics: &str,
    ) -> PyResult<VecEnv> {
        let task = parse_task(task)?;
        if num_envs == 0 {
            return Err(bad("num_envs must be at least 1"));
        }
        let (width, height) = parse_size(size).map_err(bad)?;
        let mode = match mode {
            "physics" | "dynamic" => Mode::Dynamic,
            "kinematic" => Mode::Kinematic,
            m => {
                return Err(bad(format!(
                    "action mode '{m}': expected physics (MuJoCo dynamics) or kinematic \
                     (AI2-THOR-like teleport with a swept collision check)"
                )))
            }
        };
        let physics = Physics::parse(physics).ok_or_else(|| {
            bad(format!(
                "physics '{physics}': expected reference (a 0.01 s step) or fast (a 0.02 s \
                 step with the wheels' rotor inertia)"
            ))
        })?;
        let quality = Quality::parse(quality).ok_or_else(|| {
            bad(format!(
                "quality '{quality}': expected fast, default or pretty"
            ))
        })?;
        let default_weights = match &weights {
            Some(w) => simplex_weights(task, w)?,
            None => Weights::uniform(task),
        };
        let set = py
            .detach(|| {
                EpisodeSet::open(
                    Path::new(episodes),
                    houses.map(Path::new),
                    task,
                    Path::new(splits_dir),
                )
            })
            .map_err(|e| {
                let missing = e.is_not_found();
                to_py(e, missing)
            })?;
        if set.episodes.is_empty() {
            return Err(bad(format!("{episodes}: the episode list is empty")));
        }
        let cfg = EnvConfig {
            width,
            height,
            mode,
            depth,
            ..EnvConfig::default()
        };
        let bank = HouseBank::from_dir_with_quality(&set.houses, Robot::builtin(), quality)
            .with_physics(physics)
            .map_err(|e| bad(e.to_string()))?;
        let env = ThreadedVecEnv::new(num_envs, bank, task, cfg);
        let (w, h) = (width as usize, height as usize);
        let split = set.split.clone();
        let count = set.episodes.len();
        let core = Core {
            env,
            set,
            task,
            width: w,
            height: h,
            rngs: (0..num_envs)
                .map(|i| episode_stream(env_seed(seed, i)))
                .collect(),
            weights: vec![default_weights; num_envs],
            current: vec![None; num_envs],
            ended: vec![false; num_envs],
            collisions: vec![0; num_envs],
            steps: vec![0; num_envs],
            rgb: vec![0; num_envs * w * h * 3],
            depth: if depth {
                vec![0.0; num_envs * w * h]
            } else {
                Vec::new()
            },
            goal: vec![-1; num_envs],
        };
        Ok(VecEnv {
            core: Mutex::new(Some(core)),
            made_in: std::process::id(),
            task,
            n: num_envs,
            width: w,
            height: h,
            split,
            episodes: count,
            depth,
        })
    }

    /// Number of envs.
    #[getter]
    fn num_envs(&self) -> usize {
        self.n
    }

    /// The task's name (`objectnav`, `fleenav`).
    #[getter]
    fn task(&self) -> &'static str {
        self.task.name()
    }

    /// Frame size `(height, width)`.
    #[getter]
    fn size(&self) -> (usize, usize) {
        (self.height, self.width)
    }

    /// Whether the observation holds depth.
    #[getter]
    fn depth(&self) -> bool {
        self.depth
    }

    /// The episode list's label (`val-mini@1`, `custom:<hash>`).
    #[getter]
    fn split(&self) -> String {
        self.split.clone()
    }

    /// Number of episodes in the list.
    #[getter]
    fn num_episodes(&self) -> usize {
        self.episodes
    }

    /// The episodes as JSON lines (the library's episode format), in list order.
    fn episodes_json(&self) -> PyResult<Vec<String>> {
        self.with_core(|c| {
            Ok(c.set
                .episodes
                .iter()
                .map(|e| serde_json::to_string(e).expect("episodes serialise"))
                .collect())
        })
    }

    /// Resets the envs `mask` selects (all when `None`), each with its seed (`seed` an int:
    /// env i gets `seed + i`, as at construction; or one seed or `None` per env), episode
    /// (index or id) and weights where given. Returns `(obs, info)` for all envs (those not
    /// reset keep their frames; their info entries are masked out); `obs` holds `rgb`, `goal`
    /// and, where observed, `depth`.
    #[pyo3(signature = (mask=None, seed=None, episodes=None, weights=None))]
    fn reset<'py>(
        &self,
        py: Python<'py>,
        mask: Option<Vec<bool>>,
        seed: Option<Bound<'py, PyAny>>,
        episodes: Option<Vec<Option<Bound<'py, PyAny>>>>,
        weights: Option<Vec<Bound<'py, PyAny>>>,
    ) -> PyResult<(Bound<'py, PyDict>, Bound<'py, PyDict>)> {
        let n = self.n;
        let len_ok = |what: &str, l: Option<usize>| match l {
            Some(l) if l != n => Err(bad(format!("{what} has {l} entries, the env has {n} envs"))),
            _ => Ok(()),
        };
        len_ok("mask", mask.as_ref().map(Vec::len))?;
        let seeds = self.seeds(seed.as_ref())?;
        len_ok("episodes", episodes.as_ref().map(Vec::len))?;
        len_ok("weights", weights.as_ref().map(Vec::len))?;
        let weights = weights
            .map(|w| {
                w.iter()
                    .map(args::weights_or_none)
                    .collect::<PyResult<Vec<_>>>()
            })
            .transpose()?;
        self.with_core(|core| {
            let mut asks = Vec::with_capacity(n);
            for i in 0..n {
                if !mask.as_ref().is_none_or(|m| m[i]) {
                    asks.push(None);
                    continue;
                }
                asks.push(Some(self.ask(
                    core,
                    seeds[i],
                    episodes.as_ref().and_then(|e| e[i].as_ref()),
                    weights.as_ref().and_then(|w| w[i].as_deref()),
                )?));
            }
            let rows = restart(py, core, asks)?;
            Ok((self.frames(py, core)?, infos(py, self.task, &rows)?))
        })
    }

    /// Steps every env with its action (an int64 array of N indices in the official order).
    /// With `autoreset`, an env whose episode ended at the previous step is reset instead (its
    /// action ignored, reward 0, not done: Gymnasium's next-step autoreset); without, stepping
    /// it is an error. Returns `(obs, rewards (N, K), terminated, truncated, info)`.
    #[pyo3(signature = (actions, autoreset=true))]
    fn step<'py>(
        &self,
        py: Python<'py>,
        actions: PyReadonlyArray1<'py, i64>,
        autoreset: bool,
    ) -> PyResult<Batch<'py>> {
        let n = self.n;
        let acts: Vec<i64> = actions.as_array().iter().copied().collect();
        if acts.len() != n {
            return Err(bad(format!(
                "{} actions for {n} envs: give one action per env",
                acts.len()
            )));
        }
        let parsed = acts
            .iter()
            .map(|&a| parse_action(a))
            .collect::<PyResult<Vec<_>>>()?;
        self.with_core(|core| {
            let (rows, rewards, term, trunc) = advance(py, core, &parsed, autoreset)?;
            let k = self.task.k();
            let rewards = PyArray1::from_vec(py, rewards).reshape([n, k])?.into_any();
            Ok((
                self.frames(py, core)?,
                rewards,
                PyArray1::from_vec(py, term).into_any(),
                PyArray1::from_vec(py, trunc).into_any(),
                infos(py, self.task, &rows)?,
            ))
        })
    }

    /// The single env's `reset` (N = 1): `(obs, info)` with `obs["rgb"]` (H, W, 3), `goal` an
    /// int and `depth` (H, W) where observed, and the info as plain Python values — what
    /// `NavEnv.reset` returns, built without per-key arrays.
    #[pyo3(signature = (seed=None, episode=None, weights=None))]
    fn reset_one<'py>(
        &self,
        py: Python<'py>,
        #[pyo3(from_py_with = args::seed_or_none)] seed: Option<u64>,
        episode: Option<Bound<'py, PyAny>>,
        #[pyo3(from_py_with = args::weights_or_none)] weights: Option<Vec<f64>>,
    ) -> PyResult<(Bound<'py, PyDict>, Bound<'py, PyDict>)> {
        self.single()?;
        self.with_core(|core| {
            let ask = self.ask(core, seed, episode.as_ref(), weights.as_deref())?;
            let rows = restart(py, core, vec![Some(ask)])?;
            let row = rows[0].as_ref().expect("env 0 was reset");
            Ok((self.frame_one(py, core)?, info_one(py, self.task, row)?))
        })
    }

    /// The single env's `step` (N = 1, no autoreset): `(obs, reward (K,), terminated,
    /// truncated, info)` as [`VecEnv::reset_one`] gives them.
    fn step_one<'py>(
        &self,
        py: Python<'py>,
        #[pyo3(from_py_with = args::action)] action: i64,
    ) -> PyResult<One<'py>> {
        self.single()?;
        let a = parse_action(action)?;
        self.with_core(|core| {
            let (rows, rewards, term, trunc) = advance(py, core, &[a], false)?;
            let row = rows[0].as_ref().expect("env 0 stepped");
            Ok((
                self.frame_one(py, core)?,
                PyArray1::from_vec(py, rewards).into_any(),
                term[0],
                trunc[0],
                info_one(py, self.task, row)?,
            ))
        })
    }

    /// Plays `actions` (int64, T × N: row t holds each env's action at batch step t)
    /// entirely in Rust with next-step autoreset (an env whose episode ended is reset instead
    /// of stepped) and returns the seconds it took: the Rust side of the Python speed
    /// benchmark, the same work without Python.
    fn run_actions(&self, py: Python<'_>, actions: PyReadonlyArray2<'_, i64>) -> PyResult<f64> {
        let n = self.n;
        let shape = actions.shape().to_vec();
        if shape.len() != 2 || shape[1] != n {
            return Err(bad(format!(
                "actions have shape {shape:?}: expected (T, {n})"
            )));
        }
        let rows: Vec<Vec<Action>> = actions
            .as_array()
            .rows()
            .into_iter()
            .map(|r| {
                r.iter()
                    .map(|&a| parse_action(a))
                    .collect::<PyResult<Vec<_>>>()
            })
            .collect::<PyResult<_>>()?;
        self.with_core(|core| {
            let t = std::time::Instant::now();
            py.detach(|| -> Result<(), EnvError> {
                for row in &rows {
                    let orders = (0..n)
                        .map(|i| {
                            if core.ended[i] || core.current[i].is_none() {
                                core.reset_order(i, ResetAsk::next())
                            } else {
                                Order::Step(row[i])
                            }
                        })
                        .collect();
                    core.carry_out(orders)?;
                }
                Ok(())
            })
            .map_err(env_err)?;
            Ok(t.elapsed().as_secs_f64())
        })
    }

    /// Stops the worker threads and frees their EGL contexts; later calls raise.
    fn close(&self, py: Python<'_>) {
        let core = self.core.lock().unwrap_or_else(|e| e.into_inner()).take();
        if std::process::id() == self.made_in {
            py.detach(move || drop(core));
        } else {
            // after fork the workers do not exist here: joining them would wait forever
            std::mem::forget(core);
        }
    }

    /// Whether `close` was called.
    #[getter]
    fn closed(&self) -> bool {
        self.core
            .lock()
            .unwrap_or_else(|e| e.into_inner())
            .is_none()
    }
}

impl Drop for VecEnv {
    fn drop(&mut self) {
        if std::process::id() != self.made_in {
            let core = self
                .core
                .get_mut()
                .unwrap_or_else(|e| e.into_inner())
                .take();
            std::mem::forget(core);
        }
    }
}

/// The task's objectives (names, in weight order), actions and target categories:
/// `{"objectives": [...], "actions": [...], "categories": [...]}`.
#[pyfunction]
pub fn task_info<'py>(py: Python<'py>, task: &str) -> PyResult<Bound<'py, PyDict>> {
    let task = parse_task(task)?;
    let d = PyDict::new(py);
    let names: Vec<&str> = task.objectives().iter().map(|o| o.name()).collect();
    d.set_item("objectives", names)?;
    let actions: Vec<String> = Action::ALL.iter().map(|a| format!("{a:?}")).collect();
    d.set_item("actions", actions)?;
    d.set_item("categories", promptnav::house::TARGET_CATEGORIES.to_vec())?;
    Ok(d)
}

/// The library's scalar reward `Σ ŵ_k r_k + success_reward` for weights on the simplex.
#[pyfunction]
pub fn scalarize(
    task: &str,
    #[pyo3(from_py_with = args::weights)] weights: Vec<f64>,
    sub_rewards: Vec<f64>,
    success_reward: f64,
) -> PyResult<f64> {
    let task = parse_task(task)?;
    let w = simplex_weights(task, &weights)?;
    if sub_rewards.len() != task.k() {
        return Err(bad(format!(
            "{} sub-rewards for {}, which has {} objectives",
            sub_rewards.len(),
            task.name(),
            task.k()
        )));
    }
    Ok(promptnav::env::scalarize(
        &w,
        &promptnav::task::RewardVec(sub_rewards),
        success_reward,
    ))
}

/// The seed `promptnav eval` / `rollout` with `--seed RUN_SEED` plays episode `episode_id`
/// with: reset a `Policy` with it to play the episode as the command line does.
#[pyfunction]
pub fn episode_seed(#[pyo3(from_py_with = args::run_seed)] run_seed: u64, episode_id: &str) -> u64 {
    promptnav::eval::run::episode_seed(run_seed, episode_id)
}
