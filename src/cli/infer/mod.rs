//! `promptnav infer`: turn a person's input into a weight vector for the frozen policy.
//!
//! * `infer pairwise | group | demo`: a session with a person (terminal or a local web page) or
//!   a simulated user (`--simulate W*`) over real rollouts of a frozen policy; answers go to
//!   `DIR/labels.jsonl` as they are given, so rerunning the command resumes ([`session`] turns
//!   the flags into a [`crate::eval::infer`] session).
//! * `infer language`: the offline cue-based estimator, or any OpenAI-compatible
//!   chat-completions endpoint.
//! * `infer eval`: the Table-3 evaluation over simulated users on real rollouts ([`table`]).

mod ask;
mod session;
mod table;
mod web;

use super::bad;
use super::eval::{episodes_and_houses, factory, BASELINE_PREFIX};
use crate::env::bank::HouseBank;
use crate::eval::run::{uniform_only, AgentFactory};
use crate::eval::source::PolicyRollouts;
use crate::mjcf::robot::Robot;
use crate::prefs::group::Selection;
use crate::prefs::language::{offline_estimate, LlmClient, LlmConfig, PromptVariant};
use crate::task::TaskKind;
use std::path::{Path, PathBuf};
use std::time::Duration;

/// Arguments of `infer`.
#[derive(clap::Args, Debug)]
pub struct Args {
    #[command(subcommand)]
    mode: Mode,
}

#[derive(clap::Subcommand, Debug)]
enum Mode {
    /// Weights from pairwise trajectory comparisons (Bradley–Terry,
    /// `docs/preferences.md#pairwise-comparison`).
    Pairwise(SessionArgs),
    /// Weights from group comparisons (Algorithm 1): N queries of M trajectory pairs.
    Group(SessionArgs),
    /// Weights from demonstrations, each preferred over M policy rollouts of its episode
    /// (`docs/preferences.md#demonstrations`).
    Demo(SessionArgs),
    /// Weights from a sentence describing the user's situation.
    Language(LanguageArgs),
    /// Table 3: every estimator over simulated users on real rollouts, plus the language rows.
    Eval(table::EvalArgs),
}

/// Arguments shared by `infer pairwise`, `group` and `demo`.
#[derive(clap::Args, Debug)]
struct SessionArgs {
    /// The frozen policy: random, oracle, or a checkpoint directory (a folder with
    /// network.json, or a training run's folder: its newest checkpoint).
    #[arg(long)]
    policy: String,
    /// The task.
    #[arg(long, value_enum, default_value_t = crate::cli::TaskArg::Objectnav)]
    task: crate::cli::TaskArg,
    /// Episodes: a JSONL file, or a built-in split (val, test, robothor-like, val-mini,
    /// train-easy; NAME@VERSION such as val@1 insists on a version), generated into
    /// `<out>/splits/<name>` on first use. Query i plays episode i (cycling).
    #[arg(long)]
    episodes: PathBuf,
    /// Folder of the episodes' house files (default: the episodes file's own folder, or a
    /// built-in split's generated houses).
    #[arg(long)]
    houses: Option<PathBuf>,
    /// Run seed (the queries' weights, the rollouts, the simulated user's labels).
    #[arg(long, default_value_t = 0)]
    seed: u64,
    /// Queries (pairwise, group) or demonstrations (demo).
    #[arg(long, default_value_t = 10)]
    n: usize,
    /// Trajectory pairs per group query (default 5), or policy rollouts each demonstration is
    /// compared with (default 16); pairwise uses 1.
    #[arg(long)]
    m: Option<usize>,
    /// Output folder: labels.jsonl, rollouts.jsonl, clips/, demos.jsonl, result.json.
    #[arg(long)]
    out: PathBuf,
    /// Observation size WxH (the policy's input and the demonstrator's frame), or `auto`: the
    /// checkpoint's input size (224x224 for the reference agents).
    #[arg(long, default_value = "auto")]
    size: String,
    /// Side of the square clip frames, pixels.
    #[arg(long, default_value_t = 160)]
    clip_size: u32,
    /// A simulated user with these ground-truth weights (comma separated, in the task's
    /// weight order) answers instead of a person.
    #[arg(long)]
    simulate: Option<String>,
    /// Simulated user: Bradley–Terry temperature (in calibrated, standardised units).
    #[arg(long, default_value_t = 1.0)]
    temperature: f64,
    /// Simulated user: always prefer the higher utility instead of sampling.
    #[arg(long)]
    deterministic: bool,
    /// Simulated user: rollouts of Dirichlet(1) weights that calibrate its utility units.
    #[arg(long, default_value_t = 16)]
    calibration: usize,
    /// How a person answers.
    #[arg(long, value_enum, default_value_t = Ui::Terminal)]
    ui: Ui,
    /// Port of the web page (0 = any free port; the URL is printed).
    #[arg(long, default_value_t = 0)]
    port: u16,
    /// Group threshold α: a group is preferred when it wins at least ⌈α·M⌉ pairs.
    #[arg(long, default_value_t = crate::prefs::group::DEFAULT_ALPHA)]
    alpha: f64,
    /// Group hyperplanes.
    #[arg(long, value_enum, default_value_t = SelectionArg::Random)]
    selection: SelectionArg,
    /// No progress messages.
    #[arg(long)]
    quiet: bool,
}

/// Arguments of `infer language`.
#[derive(clap::Args, Debug)]
struct LanguageArgs {
    /// The task.
    #[arg(long, value_enum, default_value_t = crate::cli::TaskArg::Objectnav)]
    task: crate::cli::TaskArg,
    /// Use the offline estimator (no network; the default when no --endpoint is given).
    #[arg(long)]
    offline: bool,
    /// Base URL of an OpenAI-compatible API (…/v1); `/chat/completions` is appended. An
    /// https:// endpoint on another machine (api.openai.com, …) needs the API key; a local
    /// server (llama.cpp, vLLM, Ollama: any http:// URL, or localhost, 127.0.0.1, ::1) is sent
    /// the key only when its variable is set.
    #[arg(long)]
    endpoint: Option<String>,
    /// Model name for the endpoint.
    #[arg(long, default_value = "gpt-3.5-turbo")]
    model: String,
    /// Environment variable holding the API key ("" = send none; see --endpoint for when it
    /// must be set).
    #[arg(long, default_value = "OPENAI_API_KEY")]
    api_key_env: String,
    /// Prompt variant.
    #[arg(long, value_enum, default_value_t = VariantArg::Cot)]
    variant: VariantArg,
    /// Request timeout in seconds.
    #[arg(long, default_value_t = 60)]
    timeout_s: u64,
    /// The sentence.
    sentence: String,
}

/// `--ui`: how a person answers.
#[derive(clap::ValueEnum, Debug, Clone, Copy, PartialEq, Eq)]
enum Ui {
    /// Type 1, 2 or = (or a demonstration's action keys) in the terminal; q stops.
    Terminal,
    /// A page on 127.0.0.1 with the clips, maps and buttons (or the demonstration's frames).
    Web,
}

/// `--selection`: how group comparison picks its hyperplanes.
#[derive(clap::ValueEnum, Debug, Clone, Copy, PartialEq, Eq)]
enum SelectionArg {
    /// A random objective pair and random quantile boundaries (the paper's).
    Random,
    /// An even split of the feasible set along its widest pair.
    Active,
}

impl From<SelectionArg> for Selection {
    fn from(s: SelectionArg) -> Self {
        match s {
            SelectionArg::Random => Selection::Random,
            SelectionArg::Active => Selection::Active,
        }
    }
}

/// `--variant`: the prompt sent to the endpoint.
#[derive(clap::ValueEnum, Debug, Clone, Copy, PartialEq, Eq)]
enum VariantArg {
    /// Instructions and the query only.
    Plain,
    /// With in-context examples.
    Icl,
    /// With a chain-of-thought rationale before the answer.
    Cot,
    /// Examples with rationales, and a rationale slot.
    IclCot,
}

impl From<VariantArg> for PromptVariant {
    fn from(v: VariantArg) -> Self {
        match v {
            VariantArg::Plain => PromptVariant::Plain,
            VariantArg::Icl => PromptVariant::Icl,
            VariantArg::Cot => PromptVariant::Cot,
            VariantArg::IclCot => PromptVariant::IclCot,
        }
    }
}

/// Runs `infer`.
pub fn run(a: Args) -> crate::cli::Result<()> {
    match a.mode {
        Mode::Pairwise(s) => session::run(session::Command::Pairwise, s),
        Mode::Group(s) => session::run(session::Command::Group, s),
        Mode::Demo(s) => session::run(session::Command::Demo, s),
        Mode::Eval(e) => table::run(e),
        Mode::Language(l) => {
            let task = TaskKind::from(l.task);
            if l.sentence.trim().is_empty() {
                return Err(bad("the sentence is empty"));
            }
            let weights = match (&l.endpoint, l.offline) {
                (Some(url), false) => {
                    let v = PromptVariant::from(l.variant);
                    let mut cfg = LlmConfig::new(url.clone(), l.model.clone());
                    cfg.api_key_env = (!l.api_key_env.is_empty()).then(|| l.api_key_env.clone());
                    cfg.timeout = Duration::from_secs(l.timeout_s);
                    let client = LlmClient::new(cfg)?;
                    let est = client.estimate(task, v, &l.sentence)?;
                    eprintln!("{}", est.reply.trim());
                    est.weights
                }
                _ => offline_estimate(task, &l.sentence).weights,
            };
            print_weights(&weights)
        }
    }
}

/// The frozen `policy`'s rollouts over `episodes` (a file or a split, materialised under
/// `out/splits`), cached in `out/rollouts.jsonl`: what every trajectory-based mode asks.
///
/// # Errors
/// Bad input: a baseline, an unknown policy or checkpoint, no episodes, a bad size; a cache
/// that cannot be read.
fn policy_rollouts(
    policy: &str,
    task: TaskKind,
    episodes: &Path,
    houses: &Option<PathBuf>,
    size: &str,
    seed: u64,
    out: &Path,
) -> crate::cli::Result<PolicyRollouts> {
    if policy.starts_with(BASELINE_PREFIX) {
        return Err(bad(format!(
            "--policy '{policy}': a baseline has one checkpoint per fixed configuration; \
             inference prompts one weight-conditioned policy"
        )));
    }
    std::fs::create_dir_all(out)?;
    let set = episodes_and_houses(episodes, houses, task, &out.join("splits"))?;
    if set.episodes.is_empty() {
        return Err(bad(format!(
            "--episodes {}: no episodes",
            episodes.display()
        )));
    }
    let configs = uniform_only(task);
    let agents = factory(&[policy.to_string()], task, &configs)?;
    let env_cfg = agents.env_config(size, crate::cli::ActionModeArg::Physics)?;
    let agent = agents.make(policy, &configs[0]).map_err(bad)?;
    let (rollouts, torn) = PolicyRollouts::new(
        HouseBank::from_dir(&set.houses, Robot::builtin()),
        task,
        env_cfg,
        agent,
        policy,
        &set.split,
        set.episodes,
        seed,
        Some(&out.join("rollouts.jsonl")),
    )?;
    if let Some(t) = torn {
        eprintln!("{t}");
    }
    Ok(rollouts)
}

/// Prints weights on stdout as a JSON list in the task's weight order, rounded to 4 decimals.
fn print_weights(weights: &crate::task::Weights) -> crate::cli::Result<()> {
    let rounded: Vec<f64> = weights
        .as_slice()
        .iter()
        .map(|w| (w * 1e4).round() / 1e4)
        .collect();
    println!("{}", serde_json::to_string(&rounded)?);
    Ok(())
}
