//! Preference sessions over real rollouts of a frozen policy (`promptnav infer pairwise | group
//! | demo`): the questions of [`crate::prefs::session`] (or demonstrations) answered by a
//! simulated user or by a person through a [`Frontend`], the estimate, and the files that make
//! a session resumable.
//!
//! Files in the session's folder: `labels.jsonl` (run header + one line per answer, appended
//! and synced as given: [`crate::prefs::labels`]), `rollouts.jsonl` (every rollout, so a rerun
//! replays them: the cache of the [`PolicyRollouts`] passed in), `clips/` (what a person is
//! shown: [`Clips`]), `demos.jsonl` (recorded demonstrations), `result.json` (the estimate).
//! Rerunning the same session resumes: the answered questions are replayed, not asked again,
//! and the result is the same as that of an uninterrupted session. A labels file of another
//! run is refused ([`SessionError::Input`]) naming the field.
//!
//! `prefs` stays pure: the rollouts, the clips and the demonstrations, which step the
//! simulator, are here.

use std::cell::RefCell;
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use serde::Serialize;

use super::merge::episodes_hash;
use super::record::{read_records, EpisodeRecord, RecordError, RecordWriter};
use super::run::RunError;
use super::source::{sub_reward_vector, PolicyRollouts};
use crate::agents::Agent;
use crate::prefs::group::{self, GroupConfig, GroupWarning, Selection};
use crate::prefs::harness::{score, Score};
use crate::prefs::labels::{LabelsError, LabelsFile, RunHeader, LABELS_SCHEMA_VERSION};
use crate::prefs::language::language_space;
use crate::prefs::pairwise::{self, PairwiseConfig};
use crate::prefs::session::{Answer, Judge, LabelerJudge, Question};
use crate::prefs::simulate::{calibrate, LabelMode, SimulatedLabeler, SimulatedUser};
use crate::prefs::{demo, PrefSpace, PrefsError, RolloutError, RolloutSource};
use crate::render::film::{gif, trajectories_map, trajectory_frames};
use crate::seeding::derive_parts;
use crate::task::episode::Episode;
use crate::task::{TaskKind, Weights, WeightsError};

/// The three session kinds.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Method {
    /// Pairwise comparison (one pair per query).
    Pairwise,
    /// Group comparison (Algorithm 1) with this hyperplane rule.
    Group(Selection),
    /// Demonstrations, each preferred over `m` policy rollouts of its episode.
    Demo,
}

impl Method {
    /// The name in labels headers and `result.json` (`pairwise`, `group_random`,
    /// `group_active`, `demo`).
    pub fn name(self) -> &'static str {
        match self {
            Method::Pairwise => "pairwise",
            Method::Group(Selection::Random) => "group_random",
            Method::Group(Selection::Active) => "group_active",
            Method::Demo => "demo",
        }
    }
}

/// A simulated user who answers instead of a person.
#[derive(Debug, Clone, PartialEq)]
pub struct SimulatedUserConfig {
    /// Ground-truth weights, in the task's weight order.
    pub weights: Weights,
    /// Bradley–Terry temperature (in calibrated, standardised units).
    pub temperature: f64,
    /// Sample the label, or always prefer the higher utility.
    pub mode: LabelMode,
    /// Rollouts of Dirichlet(1) weights that calibrate the utility units (0 = none).
    pub calibration: usize,
}

/// One session's settings; together with the policy and episodes they identify the run
/// (its labels header).
#[derive(Debug, Clone, PartialEq)]
pub struct SessionConfig {
    /// Pairwise, group or demonstrations.
    pub method: Method,
    /// Queries (pairwise, group) or demonstrations (demo).
    pub n: usize,
    /// Pairs per group query, or policy rollouts per demonstration; 1 for pairwise.
    pub m: usize,
    /// Group threshold α (used by group sessions only).
    pub alpha: f64,
    /// Run seed (the queries' weights, the rollouts, the simulated user's labels).
    pub seed: u64,
    /// How the episodes were named (a file or a split): recorded in the labels header.
    pub episodes: String,
    /// `None`: a person answers through the [`Frontend`].
    pub user: Option<SimulatedUserConfig>,
    /// Side of the square clip frames, pixels.
    pub clip_size: u32,
    /// The session's folder (module docs).
    pub out: PathBuf,
}

/// A message for whoever runs the session.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum Note {
    /// Always worth showing (torn lines cut off, contradictory answers, a resume of a
    /// demonstration).
    Message(String),
    /// Progress a quiet run leaves out.
    Progress(String),
}

/// How a person takes part: asked questions, or recording demonstrations, through a terminal or
/// a page. A session with a simulated user asks it nothing but [`Frontend::note`].
pub trait Frontend {
    /// Shows a message.
    fn note(&mut self, note: Note);

    /// The person's answer to `q`; `clips` films its two trajectories on request.
    ///
    /// # Errors
    /// [`PrefsError::Labeler`] when no answer can be obtained (the person stopped).
    fn judge(&mut self, clips: &Clips<'_>, q: &Question<'_>) -> Result<Answer, PrefsError>;

    /// The person demonstrating demonstration `demo` (0-based) of `demos`, in `episode`.
    ///
    /// # Errors
    /// The front end cannot be opened (a page that cannot bind its port).
    fn demonstrator(
        &mut self,
        demo: usize,
        demos: usize,
        episode: &Episode,
    ) -> Result<Box<dyn Agent + '_>, std::io::Error>;
}

/// Why a session did not finish.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum SessionError {
    /// A setting or a file of the folder is not usable (bad input, not a failure while
    /// working).
    #[error("{0}")]
    Input(String),
    /// The person stopped answering (or could not be asked); the answers given are saved.
    #[error(
        "stopped: {error}; {saved} answers are saved in {}, rerun the same command to resume",
        path.display()
    )]
    Stopped {
        /// Why no answer came.
        error: PrefsError,
        /// Answers in the labels file.
        saved: usize,
        /// The labels file.
        path: PathBuf,
    },
    /// A demonstration was stopped or failed; the finished ones are saved.
    #[error(
        "{error}; {saved} demonstrations are saved in {}, rerun the same command to resume",
        path.display()
    )]
    DemoStopped {
        /// What stopped it.
        error: Box<RunError>,
        /// Demonstrations finished before it.
        saved: usize,
        /// The demonstrations file.
        path: PathBuf,
    },
    /// Bradley–Terry could not be fitted to the answers (none were given, or their sub-reward
    /// sums overflow); "no preference" answers are ties and fit like the others.
    #[error("the answers cannot be fitted: {0}")]
    Unfitted(PrefsError),
    /// Estimation, calibration or a rollout asked by the estimator failed.
    #[error(transparent)]
    Prefs(#[from] PrefsError),
    /// A rollout failed.
    #[error(transparent)]
    Run(#[from] RunError),
    /// The demonstrations file failed.
    #[error(transparent)]
    Records(#[from] RecordError),
    /// Reading or writing a file of the folder failed.
    #[error(transparent)]
    File(#[from] crate::io::IoError),
    /// A folder could not be created.
    #[error(transparent)]
    Io(#[from] std::io::Error),
    /// A front end could not be opened.
    #[error("could not open the front end: {0}")]
    Frontend(std::io::Error),
    /// `result.json` could not be encoded.
    #[error(transparent)]
    Json(#[from] serde_json::Error),
}

impl SessionError {
    /// Whether the error is the input's fault (a setting, another run's files), not a failure
    /// while working.
    pub fn is_input(&self) -> bool {
        matches!(self, SessionError::Input(_))
    }
}

impl From<WeightsError> for SessionError {
    fn from(e: WeightsError) -> Self {
        SessionError::Input(e.to_string())
    }
}

/// What `result.json` holds.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct SessionResult {
    /// [`Method::name`].
    pub method: String,
    /// The task.
    pub task: TaskKind,
    /// The policy's name.
    pub policy: String,
    /// Queries or demonstrations.
    pub n: usize,
    /// Pairs per query, or rollouts per demonstration.
    pub m: usize,
    /// Answers in the labels file (demo: demonstrations).
    pub answers: usize,
    /// The task's objectives, in weight order.
    pub objectives: Vec<&'static str>,
    /// The policy's weights for the estimate, in the task's weight order (what is printed).
    pub weights: Vec<f64>,
    /// The estimate in the estimator's space (FleeNav: `[TE, HE, S]`).
    pub estimate: Vec<f64>,
    /// Log-likelihood of the answers under the estimate.
    pub log_likelihood: f64,
    /// Contradictory group answers, in words.
    pub warnings: Vec<String>,
    /// The simulated user's ground truth (in the estimator's space) and the estimate's score.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub simulated: Option<(Vec<f64>, Score)>,
}

/// A finished session.
#[derive(Debug, Clone, PartialEq)]
pub struct SessionOutcome {
    /// What was written to `result.json`.
    pub result: SessionResult,
    /// The estimate as the policy's weights.
    pub weights: Weights,
    /// Rollouts simulated by this run (cached ones not counted).
    pub played: usize,
    /// Where the result was written.
    pub result_path: PathBuf,
}

/// Episode indices of the simulated user's calibration rollouts (apart from the queries').
const CALIBRATION_FIRST: u64 = 1 << 32;

/// Stream tags of the run seed.
const QUERY_STREAM: u64 = 1;
const LABEL_STREAM: u64 = 2;
const CALIBRATION_STREAM: u64 = 3;

/// Frames per clip (about; every `len/24`-th pose plus the last).
const CLIP_FRAMES: usize = 24;
/// Delay between clip frames, ms.
const CLIP_DELAY_MS: u32 = 250;

/// The shared rollouts as a [`RolloutSource`] (the clips borrow them too).
struct Shared<'a>(&'a RefCell<PolicyRollouts>);

impl RolloutSource for Shared<'_> {
    fn rollout(&mut self, weights: &Weights, episode: u64) -> Result<Vec<f64>, RolloutError> {
        self.0.borrow_mut().rollout(weights, episode)
    }
}

/// One filmed trajectory of a question, as files in the clips folder plus its figures.
#[derive(Debug, Clone, PartialEq)]
pub struct Clip {
    /// File name of the egocentric GIF (`q{query}-p{pair}-{a|b}.gif`).
    pub gif: String,
    /// File name of the top-down map with the path (`q{query}-p{pair}-{a|b}-map.png`).
    pub map: String,
    /// Steps taken, End included.
    pub steps: u32,
    /// Travelled distance, metres.
    pub path_length_m: f64,
    /// Steps with a collision.
    pub collisions: u32,
}

/// The two filmed trajectories of a question and what the episode asks.
#[derive(Debug, Clone, PartialEq)]
pub struct QuestionClips {
    /// The first and second trajectory.
    pub clips: [Clip; 2],
    /// The episode's id.
    pub episode: String,
    /// The target category (ObjectNav), `None` for FleeNav.
    pub target: Option<String>,
}

/// Films the two trajectories of a question into a folder: an egocentric GIF and a top-down
/// map with the path (eval's picture drawing, [`trajectories_map`]) each.
pub struct Clips<'a> {
    rollouts: &'a RefCell<PolicyRollouts>,
    space: PrefSpace,
    dir: PathBuf,
    size: u32,
}

impl<'a> Clips<'a> {
    /// Clips of `rollouts`' trajectories into `dir` (created), `size × size` frames.
    ///
    /// # Errors
    /// `dir` cannot be created.
    pub fn new(
        rollouts: &'a RefCell<PolicyRollouts>,
        space: PrefSpace,
        dir: PathBuf,
        size: u32,
    ) -> std::io::Result<Self> {
        std::fs::create_dir_all(&dir)?;
        Ok(Clips {
            rollouts,
            space,
            dir,
            size,
        })
    }

    /// The space the trajectories' weights are points of.
    pub fn space(&self) -> PrefSpace {
        self.space
    }

    /// The folder the clips are written to.
    pub fn dir(&self) -> &Path {
        &self.dir
    }

    /// Writes both trajectories' GIFs and maps and returns their names and figures.
    ///
    /// # Errors
    /// [`PrefsError::Labeler`] when a trajectory cannot be played, drawn or written.
    pub fn render(&self, q: &Question<'_>) -> Result<QuestionClips, PrefsError> {
        let fail = |e: String| PrefsError::Labeler(format!("could not film the trajectories: {e}"));
        let mut clips = Vec::with_capacity(2);
        let mut episode = None;
        for (tag, label, shown) in [("a", "first", q.a), ("b", "second", q.b)] {
            let weights = self.space.to_weights(&shown.weights)?;
            let mut rollouts = self.rollouts.borrow_mut();
            let ep = rollouts.episode(shown.episode).clone();
            let rec = rollouts
                .record(&weights, shown.episode)
                .map_err(|e| fail(e.to_string()))?
                .clone();
            let house = rollouts
                .bank()
                .get(&rec.house)
                .map_err(|e| fail(e.to_string()))?;
            drop(rollouts);
            let goals = house.ctx.object_indices(&ep.goal_ids);
            let frames = trajectory_frames(
                &house.world,
                &rec.trajectory,
                &goals,
                self.size,
                CLIP_FRAMES,
            )
            .map_err(|e| fail(e.to_string()))?;
            let bytes = gif(&frames, CLIP_DELAY_MS).map_err(|e| fail(e.to_string()))?;
            let stem = format!("q{}-p{}-{tag}", q.query, q.pair);
            let clip = Clip {
                gif: format!("{stem}.gif"),
                map: format!("{stem}-map.png"),
                steps: rec.episode_length,
                path_length_m: rec.path_length,
                collisions: rec.collisions,
            };
            crate::io::write_atomic(&self.dir.join(&clip.gif), &bytes)
                .map_err(|e| fail(e.to_string()))?;
            let targets: Vec<String> = ep.target.iter().cloned().collect();
            let run = (
                label.to_string(),
                rec.trajectory.clone(),
                rec.collision_points.clone(),
            );
            let map = trajectories_map(&house.ctx.spec, &[run], &targets);
            crate::io::write_png(
                &self.dir.join(&clip.map),
                map.as_raw(),
                map.width(),
                map.height(),
            )
            .map_err(|e| fail(e.to_string()))?;
            clips.push(clip);
            episode = Some(ep);
        }
        let ep = episode.expect("two trajectories");
        let [a, b]: [Clip; 2] = clips.try_into().expect("two clips");
        Ok(QuestionClips {
            clips: [a, b],
            episode: ep.id,
            target: ep.target,
        })
    }
}

/// A person's front end as a [`Judge`] over the session's clips.
struct PersonJudge<'f, 'c> {
    frontend: &'f mut dyn Frontend,
    clips: Clips<'c>,
}

impl Judge for PersonJudge<'_, '_> {
    fn judge(&mut self, q: &Question<'_>) -> Result<Answer, PrefsError> {
        self.frontend.judge(&self.clips, q)
    }
}

fn labels_err(e: LabelsError) -> SessionError {
    match e {
        LabelsError::Io(e) => SessionError::File(e),
        other => SessionError::Input(other.to_string()),
    }
}

/// The estimator's output common to all methods.
struct Estimate {
    weights: Vec<f64>,
    log_likelihood: f64,
    warnings: Vec<String>,
}

/// Runs one session of `cfg` over `rollouts` (module docs): questions or demonstrations go to
/// the simulated user of `cfg.user`, else to `frontend`; the estimate is written to
/// `result.json` and returned.
///
/// # Errors
/// [`SessionError::Input`] for a bad setting or another run's labels file;
/// [`SessionError::Stopped`] / [`SessionError::DemoStopped`] when the person stops (what was
/// given is saved); the others for failures while working.
pub fn run(
    cfg: &SessionConfig,
    rollouts: PolicyRollouts,
    frontend: &mut dyn Frontend,
) -> Result<SessionOutcome, SessionError> {
    let task = rollouts.task();
    let space = language_space(task);
    let (n, m) = (cfg.n, cfg.m);
    if n == 0 || m == 0 {
        return Err(SessionError::Input(format!(
            "n = {n}, m = {m}: a session needs at least one query and one pair"
        )));
    }
    if cfg.method == Method::Pairwise && m != 1 {
        return Err(SessionError::Input(format!(
            "m = {m}: pairwise comparison shows one pair per query (M = 1)"
        )));
    }
    let episodes = rollouts.episodes();
    if cfg.method == Method::Demo && n > episodes.len() {
        return Err(SessionError::Input(format!(
            "n = {n}: one demonstration per episode, and {} has {}",
            cfg.episodes,
            episodes.len()
        )));
    }

    // the run's identity guards the folder
    let ids: Vec<&str> = episodes.iter().map(|e| e.id.as_str()).collect();
    let user = match &cfg.user {
        None => "person".to_string(),
        Some(u) => format!(
            "simulated w*={:?} T={} {} calibration={}",
            u.weights.as_slice(),
            u.temperature,
            match u.mode {
                LabelMode::Deterministic => "deterministic",
                LabelMode::Sampled => "sampled",
            },
            u.calibration
        ),
    };
    let header = RunHeader {
        schema_version: LABELS_SCHEMA_VERSION,
        task,
        policy: rollouts.policy().to_string(),
        episodes: cfg.episodes.clone(),
        episodes_hash: episodes_hash(&ids),
        seed: cfg.seed,
        method: cfg.method.name().into(),
        n,
        m,
        alpha: matches!(cfg.method, Method::Group(_)).then_some(cfg.alpha),
        user,
    };
    let labels_path = cfg.out.join("labels.jsonl");
    let (mut labels, torn) = LabelsFile::open(&labels_path, &header).map_err(labels_err)?;
    if let Some(t) = torn {
        frontend.note(Note::Message(format!(
            "warning: {}:{}: cut off a torn last line of {} bytes (an interrupted append)",
            labels_path.display(),
            t.line,
            t.bytes
        )));
    }
    if !labels.is_empty() {
        frontend.note(Note::Progress(format!(
            "resuming: {} answers in {}",
            labels.len(),
            labels_path.display()
        )));
    }
    let policy = rollouts.policy().to_string();
    let rollouts = RefCell::new(rollouts);

    // who answers
    let user = match &cfg.user {
        Some(u) => Some(simulated_user(space, u, cfg.seed, &rollouts)?),
        None => None,
    };
    let clips = Clips::new(&rollouts, space, cfg.out.join("clips"), cfg.clip_size)?;
    let mut labeler = user.as_ref().map(|u| {
        SimulatedLabeler::new(
            u,
            ChaCha8Rng::seed_from_u64(derive_parts(&[cfg.seed, LABEL_STREAM])),
        )
    });

    // the session
    let mut rng = ChaCha8Rng::seed_from_u64(derive_parts(&[cfg.seed, QUERY_STREAM]));
    let mut source = Shared(&rollouts);
    let stopped = |e: PrefsError, saved: usize| -> SessionError {
        match e {
            PrefsError::Replay { .. } => {
                SessionError::Input(format!("{}: {e}", labels_path.display()))
            }
            PrefsError::Labeler(_) => SessionError::Stopped {
                error: e,
                saved,
                path: labels_path.clone(),
            },
            e => SessionError::Prefs(e),
        }
    };
    let est = match cfg.method {
        Method::Pairwise | Method::Group(_) => {
            let mut person;
            let mut simulated;
            let judge: &mut dyn Judge = match &mut labeler {
                Some(l) => {
                    simulated = LabelerJudge(l);
                    &mut simulated
                }
                None => {
                    person = PersonJudge {
                        frontend: &mut *frontend,
                        clips,
                    };
                    &mut person
                }
            };
            match cfg.method {
                Method::Group(selection) => {
                    let gcfg = GroupConfig {
                        alpha: cfg.alpha,
                        selection,
                        ..GroupConfig::new(m, n)
                    };
                    let out = group::run_session(
                        space,
                        &mut source,
                        judge,
                        &mut labels,
                        gcfg,
                        0,
                        &mut rng,
                    )
                    .map_err(|e| stopped(e, labels.len()))?;
                    let warnings = out
                        .warnings
                        .iter()
                        .map(|GroupWarning::Infeasible { query }| {
                            format!(
                                "the answers to query {} contradict the earlier ones (no weight \
                                 vector satisfies every constraint): its constraint was dropped \
                                 and the estimate maximises the likelihood without it",
                                query + 1
                            )
                        })
                        .collect();
                    Estimate {
                        weights: out.weights,
                        log_likelihood: out.log_likelihood,
                        warnings,
                    }
                }
                _ => {
                    let comps = pairwise::run_session(
                        space,
                        &mut source,
                        judge,
                        &mut labels,
                        n,
                        0,
                        &mut rng,
                    )
                    .map_err(|e| stopped(e, labels.len()))?;
                    let fit = pairwise::fit(&comps, &PairwiseConfig::default())
                        .map_err(SessionError::Unfitted)?;
                    Estimate {
                        weights: fit.weights,
                        log_likelihood: fit.log_likelihood,
                        warnings: Vec::new(),
                    }
                }
            }
        }
        Method::Demo => {
            let w_star = cfg.user.as_ref().map(|u| &u.weights);
            let shown = demonstrations(&rollouts, space, w_star, frontend, n, &cfg.out)?;
            let fit = demo::estimate_many(
                space,
                &mut source,
                &shown,
                m,
                &PairwiseConfig::default(),
                &mut rng,
            )?;
            Estimate {
                weights: fit.weights,
                log_likelihood: fit.log_likelihood,
                warnings: Vec::new(),
            }
        }
    };
    for w in &est.warnings {
        frontend.note(Note::Message(format!("warning: {w}")));
    }
    let weights = space.to_weights(&est.weights)?;
    let result = SessionResult {
        method: cfg.method.name().into(),
        task,
        policy,
        n,
        m,
        answers: if cfg.method == Method::Demo {
            n
        } else {
            labels.len()
        },
        objectives: task.objectives().iter().map(|o| o.name()).collect(),
        weights: weights.as_slice().to_vec(),
        estimate: est.weights.clone(),
        log_likelihood: est.log_likelihood,
        warnings: est.warnings,
        simulated: user
            .as_ref()
            .map(|u| (u.w_star().to_vec(), score(&est.weights, u.w_star()))),
    };
    let text = serde_json::to_string_pretty(&result)? + "\n";
    let result_path = cfg.out.join("result.json");
    crate::io::write_atomic(&result_path, text.as_bytes())?;
    let played = rollouts.borrow().played();
    Ok(SessionOutcome {
        result,
        weights,
        played,
        result_path,
    })
}

/// The simulated user of `u`: its ground truth seen in `space`, utility units from a
/// calibration pool of the policy's own rollouts (none with `calibration` 0).
fn simulated_user(
    space: PrefSpace,
    u: &SimulatedUserConfig,
    seed: u64,
    rollouts: &RefCell<PolicyRollouts>,
) -> Result<SimulatedUser, SessionError> {
    let mut user = SimulatedUser::new(space, space.from_weights(&u.weights)?)?
        .with_temperature(u.temperature)
        .map_err(|e| SessionError::Input(e.to_string()))?
        .with_mode(u.mode);
    if u.calibration > 0 {
        let mut rng = ChaCha8Rng::seed_from_u64(derive_parts(&[seed, CALIBRATION_STREAM]));
        let pool = calibrate(
            space,
            &mut Shared(rollouts),
            u.calibration,
            CALIBRATION_FIRST,
            &mut rng,
        )?;
        user = user.with_scale(pool.std().to_vec())?;
    }
    Ok(user)
}

/// The demonstrations of episodes `0..n` as (sub-reward sums in `space`, episode index):
/// recorded ones from `out/demos.jsonl`, the others recorded now (by the policy prompted with
/// `w_star` when simulated, else by the front end's person) and appended at once.
fn demonstrations(
    rollouts: &RefCell<PolicyRollouts>,
    space: PrefSpace,
    w_star: Option<&Weights>,
    frontend: &mut dyn Frontend,
    n: usize,
    out: &Path,
) -> Result<Vec<(Vec<f64>, u64)>, SessionError> {
    let path = out.join("demos.jsonl");
    let mut recorded: BTreeMap<String, EpisodeRecord> = BTreeMap::new();
    if path.exists() {
        for r in read_records(&path)
            .map_err(|e| SessionError::Input(e.to_string()))?
            .records
        {
            recorded.insert(r.episode_id.clone(), r);
        }
    }
    let (mut writer, torn) = RecordWriter::open(&path)?;
    if let Some(t) = torn {
        frontend.note(Note::Message(t.to_string()));
    }
    let mut shown = Vec::with_capacity(n);
    for d in 0..n as u64 {
        let episode = rollouts.borrow().episode(d).clone();
        let rec = match recorded.get(&episode.id) {
            Some(r) => r.clone(),
            None => {
                let rec = match w_star {
                    Some(w) => rollouts.borrow_mut().record(w, d)?.clone(),
                    None => {
                        let mut person = frontend
                            .demonstrator(d as usize, n, &episode)
                            .map_err(SessionError::Frontend)?;
                        let uniform = Weights::uniform(space.task());
                        rollouts
                            .borrow_mut()
                            .play(person.as_mut(), "person", &uniform, d)
                            .map_err(|error| SessionError::DemoStopped {
                                error: Box::new(error),
                                saved: d as usize,
                                path: path.clone(),
                            })?
                    }
                };
                writer.append(&rec)?;
                rec
            }
        };
        shown.push((space.project(&sub_reward_vector(&rec))?, d));
    }
    Ok(shown)
}
