//! A [`VectorEnv`] of navigation envs on worker threads: one `NavEnv` (its own `MjData` and EGL
//! context) per worker, the compiled houses shared through the `HouseBank`. Autoreset mode:
//! none (see [`VectorEnv`]).
//!
//! An expert can ride along ([`ThreadedVecEnv::with_expert`], AllenAct's expert-action
//! sensor): each worker then asks its own expert for the action it would take in every state
//! the episode reaches, whatever action was actually taken, and reports it as
//! [`Info::expert_action`] — the labels of imitation learning.

use super::bank::HouseBank;
use super::nav::{EnvConfig, NavEnv};
use super::{Action, Agent, Env, EnvError, Info, Obs, Step, VectorEnv};
use crate::task::episode::Episode;
use crate::task::nav::EpisodeMetrics;
use crate::task::{TaskKind, Weights};
use std::sync::mpsc::{channel, Receiver, Sender};
use std::sync::Arc;
use std::thread::JoinHandle;

enum Cmd {
    Reset(Box<Episode>, Weights, u64),
    Step(Action),
    Metrics,
}

enum Reply {
    Obs(Result<(Obs, Info), EnvError>),
    Step(Box<Result<Step, EnvError>>),
    Metrics(EpisodeSummary),
}

struct Worker {
    tx: Sender<Cmd>,
    rx: Receiver<Reply>,
    handle: Option<JoinHandle<()>>,
}

/// An episode's metrics (if one ran), trajectory and collision points.
pub type EpisodeSummary = (Option<EpisodeMetrics>, Vec<[f64; 4]>, Vec<[f64; 2]>);

/// Makes one expert per worker (see the module doc).
pub type ExpertFactory = Arc<dyn Fn() -> Box<dyn Agent + Send> + Send + Sync>;

/// The expert's action in `env`'s current state, `None` where it gave up.
fn ask(expert: &mut dyn Agent, env: &mut NavEnv, obs: &Obs) -> Result<Option<Action>, EnvError> {
    let a = expert.act(env, obs)?;
    Ok(expert.gave_up().is_none().then_some(a))
}

/// Runs one command on a worker's env (and its expert, if any).
fn serve(env: &mut NavEnv, expert: &mut Option<Box<dyn Agent + Send>>, cmd: Cmd) -> Reply {
    match cmd {
        Cmd::Reset(ep, w, seed) => Reply::Obs((|| {
            env.set_weights(w)?;
            let (obs, mut info) = env.reset(&ep, seed)?;
            if let Some(x) = expert {
                x.reset(seed);
                info.expert_action = ask(x.as_mut(), env, &obs)?;
            }
            Ok((obs, info))
        })()),
        Cmd::Step(a) => Reply::Step(Box::new((|| {
            let mut step = env.step(a)?;
            if let Some(x) = expert {
                if !(step.terminated || step.truncated) {
                    step.info.expert_action = ask(x.as_mut(), env, &step.obs)?;
                }
            }
            Ok(step)
        })())),
        Cmd::Metrics => Reply::Metrics((
            env.metrics(),
            env.trajectory().to_vec(),
            env.collision_points().to_vec(),
        )),
    }
}

/// N `NavEnv`s on N threads.
pub struct ThreadedVecEnv {
    task: TaskKind,
    workers: Vec<Worker>,
}

impl std::fmt::Debug for ThreadedVecEnv {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(
            f,
            "ThreadedVecEnv({} x {})",
            self.workers.len(),
            self.task.name()
        )
    }
}

fn worker_gone() -> EnvError {
    EnvError::Render("an env worker thread stopped".into())
}

impl ThreadedVecEnv {
    /// Starts `n` workers (at least one).
    pub fn new(n: usize, bank: HouseBank, task: TaskKind, cfg: EnvConfig) -> ThreadedVecEnv {
        ThreadedVecEnv::start(n, bank, task, cfg, None)
    }

    /// Starts `n` workers, each with an expert from `expert` whose action in every state is
    /// reported as [`Info::expert_action`] (see the module doc).
    pub fn with_expert(
        n: usize,
        bank: HouseBank,
        task: TaskKind,
        cfg: EnvConfig,
        expert: ExpertFactory,
    ) -> ThreadedVecEnv {
        ThreadedVecEnv::start(n, bank, task, cfg, Some(expert))
    }

    fn start(
        n: usize,
        bank: HouseBank,
        task: TaskKind,
        cfg: EnvConfig,
        expert: Option<ExpertFactory>,
    ) -> ThreadedVecEnv {
        let workers = (0..n.max(1))
            .map(|_| {
                let (tx, crx) = channel::<Cmd>();
                let (ctx, rx) = channel::<Reply>();
                let bank = bank.clone();
                let expert = expert.clone();
                let handle = std::thread::spawn(move || {
                    let mut env = NavEnv::new(bank, task, cfg);
                    let mut expert = expert.map(|make| make());
                    for cmd in crx {
                        let reply = serve(&mut env, &mut expert, cmd);
                        if ctx.send(reply).is_err() {
                            break;
                        }
                    }
                });
                Worker {
                    tx,
                    rx,
                    handle: Some(handle),
                }
            })
            .collect();
        ThreadedVecEnv { task, workers }
    }

    /// Metrics, trajectory (x, y, yaw_deg, pitch_deg) and collision points (x, y) of env `i`'s
    /// current (or just ended) episode.
    ///
    /// # Errors
    /// The worker stopped.
    pub fn episode_summary(&mut self, i: usize) -> Result<EpisodeSummary, EnvError> {
        let w = &self.workers[i];
        w.tx.send(Cmd::Metrics).map_err(|_| worker_gone())?;
        match w.rx.recv().map_err(|_| worker_gone())? {
            Reply::Metrics(summary) => Ok(summary),
            _ => Err(worker_gone()),
        }
    }
    /// Carries out one order per env, all envs at once: a step, a reset, or nothing, so
    /// that the envs whose episode ended can start the next one while the others step (a
    /// batched env's autoreset).
    ///
    /// # Errors
    /// The first env that fails, in env order.
    ///
    /// # Panics
    /// If `orders.len() != num_envs()`.
    pub fn carry_out(&mut self, orders: Vec<Order>) -> Result<Vec<Done>, EnvError> {
        assert_eq!(orders.len(), self.workers.len(), "one order per env");
        let mut busy = Vec::with_capacity(orders.len());
        for (w, o) in self.workers.iter().zip(orders) {
            let cmd = match o {
                Order::Idle => None,
                Order::Step(a) => Some(Cmd::Step(a)),
                Order::Reset {
                    episode,
                    weights,
                    seed,
                } => Some(Cmd::Reset(episode, weights, seed)),
            };
            busy.push(cmd.is_some());
            if let Some(c) = cmd {
                w.tx.send(c).map_err(|_| worker_gone())?;
            }
        }
        // every busy worker's reply is taken before an error is returned, so none is left
        // queued for the next call
        let replies: Vec<Result<Done, EnvError>> = self
            .workers
            .iter()
            .zip(busy)
            .map(|(w, busy)| {
                if !busy {
                    return Ok(Done::Idle);
                }
                match w.rx.recv().map_err(|_| worker_gone())? {
                    Reply::Step(r) => r.map(|s| Done::Step(Box::new(s))),
                    Reply::Obs(r) => r.map(|(o, i)| Done::Reset(o, i)),
                    Reply::Metrics(_) => Err(worker_gone()),
                }
            })
            .collect();
        replies.into_iter().collect()
    }
}

/// What one env of a [`ThreadedVecEnv`] is to do in [`ThreadedVecEnv::carry_out`].
#[derive(Debug, Clone)]
pub enum Order {
    /// Nothing this time.
    Idle,
    /// One action.
    Step(Action),
    /// Start `episode` with `weights` (as [`VectorEnv::reset`]).
    Reset {
        /// The episode.
        episode: Box<Episode>,
        /// Its weights.
        weights: Weights,
        /// The env's seed.
        seed: u64,
    },
}

/// What an env did for its [`Order`].
#[derive(Debug, Clone)]
pub enum Done {
    /// Nothing was asked.
    Idle,
    /// The step.
    Step(Box<Step>),
    /// The first observation and its info.
    Reset(Obs, Info),
}

impl VectorEnv for ThreadedVecEnv {
    type Episode = Episode;

    fn num_envs(&self) -> usize {
        self.workers.len()
    }

    fn task(&self) -> TaskKind {
        self.task
    }

    fn reset(
        &mut self,
        i: usize,
        episode: &Episode,
        weights: Weights,
        seed: u64,
    ) -> Result<(Obs, Info), EnvError> {
        let w = &self.workers[i];
        w.tx.send(Cmd::Reset(Box::new(episode.clone()), weights, seed))
            .map_err(|_| worker_gone())?;
        match w.rx.recv().map_err(|_| worker_gone())? {
            Reply::Obs(r) => r,
            _ => Err(worker_gone()),
        }
    }

    fn step(&mut self, actions: &[Action]) -> Result<Vec<Step>, EnvError> {
        assert_eq!(actions.len(), self.workers.len(), "one action per env");
        let orders = actions.iter().map(|&a| Order::Step(a)).collect();
        self.carry_out(orders)?
            .into_iter()
            .map(|d| match d {
                Done::Step(s) => Ok(*s),
                _ => Err(worker_gone()),
            })
            .collect()
    }
}

impl Drop for ThreadedVecEnv {
    fn drop(&mut self) {
        for w in &mut self.workers {
            // closing the command channel ends the worker's loop
            let (dead, _) = channel();
            drop(std::mem::replace(&mut w.tx, dead));
            if let Some(h) = w.handle.take() {
                let _ = h.join();
            }
        }
    }
}
