//! `infer pairwise | group | demo`: one session over real rollouts of a frozen policy.
//!
//! Files in `--out`: `labels.jsonl` (run header + one line per answer, appended and synced as
//! given: [`crate::prefs::labels`]), `rollouts.jsonl` (every rollout, so a rerun replays them:
//! [`crate::eval::source`]), `clips/` (the GIFs shown to a person), `demos.jsonl` (recorded
//! demonstrations), `result.json` (the estimate). Rerunning the same command resumes: the
//! answered questions are replayed, not asked again, and the result is the same as that of an
//! uninterrupted session. A labels file of another run is refused (exit 2) naming the field.

use std::cell::RefCell;
use std::collections::BTreeMap;
use std::path::Path;

use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use serde::Serialize;

use super::ask::{Clips, Person, Terminal};
use super::web::{DemoPage, Web};
use super::SessionArgs;
use crate::agents::Agent;
use crate::cli::bad;
use crate::eval::merge::episodes_hash;
use crate::eval::record::{read_records, EpisodeRecord, RecordWriter};
use crate::eval::source::{sub_reward_vector, PolicyRollouts};
use crate::prefs::group::{GroupConfig, GroupWarning, Selection};
use crate::prefs::harness::{score, Score};
use crate::prefs::labels::{LabelsError, LabelsFile, RunHeader, LABELS_SCHEMA_VERSION};
use crate::prefs::language::language_space;
use crate::prefs::pairwise::{self, PairwiseConfig};
use crate::prefs::session::{self as prefs_session, Judge, LabelerJudge};
use crate::prefs::simulate::{calibrate, LabelMode, SimulatedLabeler, SimulatedUser};
use crate::prefs::{demo, PrefSpace, PrefsError, RolloutError, RolloutSource};
use crate::seeding::derive_parts;
use crate::task::{TaskKind, Weights};

/// The three session kinds.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(in crate::cli) enum Method {
    /// Pairwise comparison.
    Pairwise,
    /// Group comparison.
    Group,
    /// Demonstrations.
    Demo,
}

/// Episode indices of the simulated user's calibration rollouts (apart from the queries').
const CALIBRATION_FIRST: u64 = 1 << 32;

/// Stream tags of the run seed.
const QUERY_STREAM: u64 = 1;
const LABEL_STREAM: u64 = 2;
const CALIBRATION_STREAM: u64 = 3;

/// The shared rollouts as a [`RolloutSource`] (the clips borrow them too).
struct Shared<'a>(&'a RefCell<PolicyRollouts>);

impl RolloutSource for Shared<'_> {
    fn rollout(&mut self, weights: &Weights, episode: u64) -> Result<Vec<f64>, RolloutError> {
        self.0.borrow_mut().rollout(weights, episode)
    }
}

/// What `result.json` holds.
#[derive(Debug, Serialize)]
struct SessionResult {
    method: String,
    task: TaskKind,
    policy: String,
    n: usize,
    m: usize,
    /// Answers in the labels file (demo: demonstrations).
    answers: usize,
    /// The task's objectives, in weight order.
    objectives: Vec<&'static str>,
    /// The policy's weights for the estimate, in the task's weight order (what is printed).
    weights: Vec<f64>,
    /// The estimate in the estimator's space (FleeNav: `[TE, HE, S]`).
    estimate: Vec<f64>,
    log_likelihood: f64,
    warnings: Vec<String>,
    /// The simulated user's ground truth (in the estimator's space) and the estimate's score.
    #[serde(skip_serializing_if = "Option::is_none")]
    simulated: Option<(Vec<f64>, Score)>,
}

/// The estimator's output common to all methods.
struct Estimate {
    weights: Vec<f64>,
    log_likelihood: f64,
    warnings: Vec<String>,
}

/// How a person answers.
enum Ui {
    Terminal,
    /// The local page on `port`.
    Web {
        port: u16,
    },
}

fn ui(a: &SessionArgs) -> anyhow::Result<Ui> {
    match a.ui.as_str() {
        "terminal" => Ok(Ui::Terminal),
        "web" => Ok(Ui::Web { port: a.port }),
        o => Err(bad(format!("--ui '{o}' is not terminal or web"))),
    }
}

fn labels_err(e: LabelsError) -> anyhow::Error {
    match e {
        LabelsError::Io(e) => e.into(),
        other => bad(other.to_string()),
    }
}

/// Runs one session (module docs).
pub(in crate::cli) fn run(method: Method, a: SessionArgs) -> anyhow::Result<()> {
    // validate the arguments before any work
    let task = TaskKind::parse(&a.task).map_err(|e| bad(e.to_string()))?;
    let space = language_space(task);
    let selection = match a.selection.as_str() {
        "random" => Selection::Random,
        "active" => Selection::Active,
        o => return Err(bad(format!("--selection '{o}' is not random or active"))),
    };
    let m = match method {
        Method::Pairwise => match a.m {
            None | Some(1) => 1,
            Some(m) => {
                return Err(bad(format!(
                    "--m {m}: pairwise comparison shows one pair per query (M = 1)"
                )))
            }
        },
        Method::Group => a.m.unwrap_or(5),
        Method::Demo => a.m.unwrap_or(16),
    };
    if a.n == 0 || m == 0 {
        return Err(bad("--n and --m must be at least 1"));
    }
    if !(0.5..=1.0).contains(&a.alpha) {
        return Err(bad(format!("--alpha {} is not in [0.5, 1]", a.alpha)));
    }
    let w_star = a
        .simulate
        .as_deref()
        .map(|s| crate::cli::parse_weights("--simulate", s, task))
        .transpose()?;
    let ui = ui(&a)?;
    let rollouts = super::policy_rollouts(
        &a.policy,
        task,
        &a.episodes,
        &a.houses,
        &a.size,
        a.seed,
        &a.out,
    )?;
    let episodes = rollouts.episodes();
    if method == Method::Demo && a.n > episodes.len() {
        return Err(bad(format!(
            "--n {}: one demonstration per episode, and {} has {}",
            a.n,
            a.episodes.display(),
            episodes.len()
        )));
    }

    // the run's identity guards the folder
    let ids: Vec<&str> = episodes.iter().map(|e| e.id.as_str()).collect();
    let method_name = match (method, selection) {
        (Method::Pairwise, _) => "pairwise",
        (Method::Group, Selection::Random) => "group_random",
        (Method::Group, Selection::Active) => "group_active",
        (Method::Demo, _) => "demo",
    };
    let user = match &w_star {
        None => "person".to_string(),
        Some(w) => format!(
            "simulated w*={:?} T={} {} calibration={}",
            w.as_slice(),
            a.temperature,
            if a.deterministic {
                "deterministic"
            } else {
                "sampled"
            },
            a.calibration
        ),
    };
    let header = RunHeader {
        schema_version: LABELS_SCHEMA_VERSION,
        task,
        policy: a.policy.clone(),
        episodes: a.episodes.display().to_string(),
        episodes_hash: episodes_hash(&ids),
        seed: a.seed,
        method: method_name.into(),
        n: a.n,
        m,
        alpha: (method == Method::Group).then_some(a.alpha),
        user,
    };
    let labels_path = a.out.join("labels.jsonl");
    let (mut labels, torn) = LabelsFile::open(&labels_path, &header).map_err(labels_err)?;
    if let Some(t) = torn {
        eprintln!(
            "warning: {}:{}: cut off a torn last line of {} bytes (an interrupted append)",
            labels_path.display(),
            t.line,
            t.bytes
        );
    }
    if !labels.is_empty() && !a.quiet {
        eprintln!(
            "resuming: {} answers in {}",
            labels.len(),
            labels_path.display()
        );
    }
    let rollouts = RefCell::new(rollouts);

    // who answers
    let user = match &w_star {
        Some(w) => Some(simulated_user(space, w, &a, &rollouts)?),
        None => None,
    };
    let clips = Clips::new(&rollouts, space, a.out.join("clips"), a.clip_size)?;
    let mut labeler = user.as_ref().map(|u| {
        SimulatedLabeler::new(
            u,
            ChaCha8Rng::seed_from_u64(derive_parts(&[a.seed, LABEL_STREAM])),
        )
    });
    // (a demonstration session asks no questions: its page is opened by `demonstrations`)
    let mut judge: Box<dyn Judge + '_> = match (&mut labeler, &ui) {
        (Some(l), _) => Box::new(LabelerJudge(l)),
        (None, Ui::Web { port }) if method != Method::Demo => {
            let web = Web::bind(*port, clips)?;
            eprintln!("open {} in a browser to answer", web.url());
            Box::new(web)
        }
        (None, _) => Box::new(Terminal::new(clips)),
    };

    // the session
    let mut rng = ChaCha8Rng::seed_from_u64(derive_parts(&[a.seed, QUERY_STREAM]));
    let mut source = Shared(&rollouts);
    let stopped = |e: PrefsError, answered: usize| -> anyhow::Error {
        match e {
            PrefsError::Replay { .. } => bad(format!("{}: {e}", labels_path.display())),
            PrefsError::Labeler(_) => anyhow::anyhow!(
                "stopped: {e}; {answered} answers are saved in {}, rerun the same command to \
                 resume",
                labels_path.display()
            ),
            e => e.into(),
        }
    };
    let est = match method {
        Method::Pairwise => {
            let comps = prefs_session::pairwise(
                space,
                &mut source,
                judge.as_mut(),
                &mut labels,
                a.n,
                0,
                &mut rng,
            )
            .map_err(|e| stopped(e, labels.len()))?;
            let fit = pairwise::fit(&comps, &PairwiseConfig::default())
                .map_err(|e| anyhow::anyhow!("{e}: every answer was 'no preference'"))?;
            Estimate {
                weights: fit.weights,
                log_likelihood: fit.log_likelihood,
                warnings: Vec::new(),
            }
        }
        Method::Group => {
            let cfg = GroupConfig {
                alpha: a.alpha,
                selection,
                ..GroupConfig::new(m, a.n)
            };
            let out = prefs_session::group(
                space,
                &mut source,
                judge.as_mut(),
                &mut labels,
                cfg,
                0,
                &mut rng,
            )
            .map_err(|e| stopped(e, labels.len()))?;
            let warnings = out
                .warnings
                .iter()
                .map(|GroupWarning::Infeasible { query }| {
                    format!(
                        "the answers to query {} contradict the earlier ones (no weight vector \
                         satisfies every constraint): its constraint was dropped and the \
                         estimate maximises the likelihood without it",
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
        Method::Demo => {
            drop(judge);
            let shown = demonstrations(&rollouts, space, w_star.as_ref(), &ui, a.n, &a.out)?;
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
        eprintln!("warning: {w}");
    }
    let weights = space.to_weights(&est.weights)?;
    let result = SessionResult {
        method: method_name.into(),
        task,
        policy: a.policy.clone(),
        n: a.n,
        m,
        answers: if method == Method::Demo {
            a.n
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
    crate::io::write_atomic(&a.out.join("result.json"), text.as_bytes())?;
    if !a.quiet {
        eprintln!(
            "{} rollouts simulated this run; result in {}",
            rollouts.borrow().played(),
            a.out.join("result.json").display()
        );
    }
    super::print_weights(&weights)
}

/// The simulated user of `--simulate`: ground truth `w` seen in `space`, utility units from a
/// calibration pool of the policy's own rollouts (none with `--calibration 0`).
fn simulated_user(
    space: PrefSpace,
    w: &Weights,
    a: &SessionArgs,
    rollouts: &RefCell<PolicyRollouts>,
) -> anyhow::Result<SimulatedUser> {
    let mut user = SimulatedUser::new(space, space.from_weights(w)?)?
        .with_temperature(a.temperature)
        .map_err(|e| bad(format!("--temperature: {e}")))?
        .with_mode(if a.deterministic {
            LabelMode::Deterministic
        } else {
            LabelMode::Sampled
        });
    if a.calibration > 0 {
        let mut rng = ChaCha8Rng::seed_from_u64(derive_parts(&[a.seed, CALIBRATION_STREAM]));
        let pool = calibrate(
            space,
            &mut Shared(rollouts),
            a.calibration,
            CALIBRATION_FIRST,
            &mut rng,
        )?;
        user = user.with_scale(pool.std().to_vec())?;
    }
    Ok(user)
}

/// The demonstrations of episodes `0..n` as (sub-reward sums in `space`, episode index):
/// recorded ones from `out/demos.jsonl`, the others recorded now (by the policy prompted with
/// `w_star` when simulated, else by a person in the terminal or on the web page, which is
/// opened only when a demonstration is missing) and appended at once.
fn demonstrations(
    rollouts: &RefCell<PolicyRollouts>,
    space: PrefSpace,
    w_star: Option<&Weights>,
    ui: &Ui,
    n: usize,
    out: &Path,
) -> anyhow::Result<Vec<(Vec<f64>, u64)>> {
    let path = out.join("demos.jsonl");
    let mut recorded: BTreeMap<String, EpisodeRecord> = BTreeMap::new();
    if path.exists() {
        for r in read_records(&path).map_err(|e| bad(e.to_string()))?.records {
            recorded.insert(r.episode_id.clone(), r);
        }
    }
    let (mut writer, torn) = RecordWriter::open(&path)?;
    if let Some(t) = torn {
        eprintln!("{t}");
    }
    let missing = (0..n as u64).any(|d| !recorded.contains_key(&rollouts.borrow().episode(d).id));
    let mut page = match ui {
        Ui::Web { port } if w_star.is_none() && missing => {
            let page = DemoPage::bind(*port)?;
            eprintln!("open {} in a browser to demonstrate", page.url());
            Some(page)
        }
        _ => None,
    };
    let mut shown = Vec::with_capacity(n);
    for d in 0..n as u64 {
        let episode = rollouts.borrow().episode(d).clone();
        let rec = match recorded.get(&episode.id) {
            Some(r) => r.clone(),
            None => {
                let rec = match w_star {
                    Some(w) => rollouts.borrow_mut().record(w, d)?.clone(),
                    None => {
                        eprintln!(
                            "demonstration {}/{n}: episode {} in house {}",
                            d + 1,
                            episode.id,
                            episode.house
                        );
                        let mut person: Box<dyn Agent + '_> = match page.as_mut() {
                            Some(p) => Box::new(p.person(d as usize, n, episode.target.clone())),
                            None => Box::new(Person::new(
                                out.join("demo-frame.png"),
                                episode.target.clone(),
                            )),
                        };
                        let uniform = Weights::uniform(space.task());
                        rollouts
                            .borrow_mut()
                            .play(person.as_mut(), "person", &uniform, d)
                            .map_err(|e| {
                                anyhow::anyhow!(
                                    "{e}; {d} demonstrations are saved in {}, rerun the same \
                                     command to resume",
                                    path.display()
                                )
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
