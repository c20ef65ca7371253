//! `infer eval`: Table 3 on real rollouts of a frozen policy. Simulated users (prioritised
//! configurations cycling over the objectives, utility units calibrated on the policy's own
//! rollouts) answer every estimator of [`crate::prefs::harness`]; the rollouts it asks for are
//! played once and cached in `DIR/rollouts.jsonl`, so a rerun (or a resumed, interrupted run)
//! replays them. The offline language estimator's row on the six test instructions is added.
//! Writes `DIR/table3.{md,csv,json}` and, with `--json FILE`, the flat rows.

use crate::error::ClassifyExt;
use std::path::PathBuf;

use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;

use crate::cli::{bad, progress};
use crate::eval::prefs_table;
use crate::eval::source::PolicyRollouts;
use crate::prefs::group::Selection;
use crate::prefs::harness::{self, HarnessConfig};
use crate::prefs::language::language_space;
use crate::prefs::simulate::{calibrate, LabelMode, SimulatedUser};
use crate::prefs::{PromptLibrary, RolloutError, RolloutSource, WithLibrary};
use crate::seeding::derive_parts;
use crate::task::{TaskKind, Weights};

/// Arguments of `infer eval`.
#[derive(clap::Args, Debug)]
pub(in crate::cli) struct EvalArgs {
    /// The frozen policy: random, oracle or a checkpoint directory (default: the first folder
    /// under ./models with a network.json for the task).
    #[arg(long)]
    policy: Option<String>,
    /// The task.
    #[arg(long, value_enum, default_value_t = crate::cli::TaskArg::Objectnav)]
    task: crate::cli::TaskArg,
    /// Episodes: a JSONL file, or a built-in split (val, test, robothor-like, val-mini,
    /// train-easy; NAME@VERSION such as val@1 insists on a version), generated into
    /// `<out>/splits/<name>`.
    #[arg(long, default_value = "val-mini")]
    episodes: PathBuf,
    /// Folder of the episodes' house files (default: the episodes file's own folder, or a
    /// built-in split's generated houses).
    #[arg(long)]
    houses: Option<PathBuf>,
    /// Simulated users.
    #[arg(long, default_value_t = 30)]
    users: usize,
    /// Priority factor of the users' ground truth (10 = the paper's 10× configurations).
    #[arg(long, default_value_t = 10.0)]
    factor: f64,
    /// Users' Bradley–Terry temperature (calibrated, standardised units).
    #[arg(long, default_value_t = 1.0)]
    temperature: f64,
    /// Users always prefer the higher utility instead of sampling.
    #[arg(long)]
    deterministic: bool,
    /// Rollouts of Dirichlet(1) weights that calibrate the users' units.
    #[arg(long, default_value_t = 64)]
    calibration: usize,
    /// Pairwise query counts N (comma separated; empty = none).
    #[arg(long, default_value = "10,20,50,100,200,500")]
    pairwise: String,
    /// Group settings `M:N,N,…` separated by `;` (empty = none).
    #[arg(long, default_value = "2:5,10,25;5:2,4,10")]
    group: String,
    /// Group hyperplane rules (comma separated: random, active or both).
    #[arg(
        long,
        value_enum,
        value_delimiter = ',',
        default_value = "random,active"
    )]
    selection: Vec<super::SelectionArg>,
    /// Policy rollouts each demonstration is compared with (0 = no demonstration row).
    #[arg(long, default_value_t = 16)]
    demo_rollouts: usize,
    /// Prompt library: every query's prompt weights are drawn from this many fixed Dirichlet(1)
    /// samples plus each objective prioritised ×4, ×10 and ×30, so all users share one pool of
    /// at most episodes × (J + 3·objectives) rollouts; 0 = a fresh sample per query (then every
    /// query plays new rollouts).
    #[arg(long, default_value_t = 16)]
    library: usize,
    /// Dirichlet candidates of the group estimate.
    #[arg(long, default_value_t = 100_000)]
    candidates: usize,
    /// Points tracking the feasible set of group comparison.
    #[arg(long, default_value_t = 4000)]
    pool_size: usize,
    /// Bootstrap resamples of the intervals.
    #[arg(long, default_value_t = 1000)]
    bootstrap: usize,
    /// Run seed.
    #[arg(long, default_value_t = 0)]
    seed: u64,
    /// Observation size WxH, or `auto`: the checkpoint's input size (224x224 for the
    /// reference agents).
    #[arg(long, default_value = "auto")]
    size: String,
    /// Output folder (rollouts.jsonl, table3.md/csv/json).
    #[arg(long)]
    out: PathBuf,
    /// Also write the rows (method, n, m, acc, peak, cosine, l1 and interval ends) here.
    #[arg(long)]
    json: Option<PathBuf>,
    /// No progress bar.
    #[arg(long)]
    quiet: bool,
}

/// Counts the harness's rollout requests on a spinner.
struct Ticking<'a> {
    inner: &'a mut PolicyRollouts,
    bar: indicatif::ProgressBar,
}

impl RolloutSource for Ticking<'_> {
    fn rollout(&mut self, weights: &Weights, episode: u64) -> Result<Vec<f64>, RolloutError> {
        let r = self.inner.rollout(weights, episode);
        self.bar.inc(1);
        self.bar
            .set_message(format!("rollouts ({} played)", self.inner.played()));
        r
    }
}

fn numbers(flag: &str, text: &str) -> crate::cli::Result<Vec<usize>> {
    text.split(',')
        .map(str::trim)
        .filter(|s| !s.is_empty())
        .map(|s| match s.parse::<usize>() {
            Ok(v) if v > 0 => Ok(v),
            _ => Err(bad(format!(
                "{flag} '{text}': '{s}' is not a positive count"
            ))),
        })
        .collect()
}

/// `M:N,N;M:N` group settings.
fn group_settings(text: &str) -> crate::cli::Result<Vec<(usize, Vec<usize>)>> {
    text.split(';')
        .map(str::trim)
        .filter(|s| !s.is_empty())
        .map(|part| {
            let (m, ns) = part
                .split_once(':')
                .ok_or_else(|| bad(format!("--group '{text}': '{part}' is not M:N,N,…")))?;
            let m = numbers("--group", m)?;
            match m.as_slice() {
                [m] => Ok((*m, numbers("--group", ns)?)),
                _ => Err(bad(format!("--group '{text}': '{part}' needs one M"))),
            }
        })
        .collect()
}

/// The first `models/<name>` folder (sorted) holding a checkpoint for `task`.
#[cfg(feature = "tch")]
fn shipped_policy(task: TaskKind) -> Option<String> {
    let mut dirs: Vec<PathBuf> = std::fs::read_dir("models")
        .ok()?
        .filter_map(|e| e.ok().map(|e| e.path()))
        .filter(|p| p.join(crate::policy::checkpoint::NETWORK_FILE).exists())
        .collect();
    dirs.sort();
    dirs.into_iter()
        .find(|d| crate::agents::PolicyAgent::load(d, task, "shipped").is_ok())
        .map(|d| d.display().to_string())
}

/// Without libtorch no checkpoint can be loaded.
#[cfg(not(feature = "tch"))]
fn shipped_policy(_task: TaskKind) -> Option<String> {
    None
}

/// Runs `infer eval`.
pub(in crate::cli) fn run(a: EvalArgs) -> crate::cli::Result<()> {
    let task = TaskKind::from(a.task);
    let space = language_space(task);
    let policy = match a.policy.clone().or_else(|| shipped_policy(task)) {
        Some(p) => p,
        None => {
            return Err(bad(
                "no --policy given and no checkpoint for the task under ./models (a folder \
                 with network.json); pass --policy CKPT, oracle or random",
            ))
        }
    };
    if a.users == 0 {
        return Err(bad("--users must be at least 1"));
    }
    let cfg = HarnessConfig {
        pairwise_ns: numbers("--pairwise", &a.pairwise)?,
        group_settings: group_settings(&a.group)?,
        selections: a.selection.iter().map(|&s| Selection::from(s)).collect(),
        demo_rollouts: (a.demo_rollouts > 0).then_some(a.demo_rollouts),
        group_candidates: a.candidates,
        group_pool_size: a.pool_size,
        bootstrap: a.bootstrap,
        seed: a.seed,
        ..HarnessConfig::default()
    };
    let mut rollouts = super::policy_rollouts(
        &policy,
        task,
        &a.episodes,
        &a.houses,
        &a.size,
        a.seed,
        &a.out,
    )?;
    let bar = if a.quiet {
        indicatif::ProgressBar::hidden()
    } else {
        progress(0, false, "rollouts").with_style(
            indicatif::ProgressStyle::with_template("{spinner} {pos} {msg} {elapsed}")
                .expect("valid template"),
        )
    };
    let library = (a.library > 0)
        .then(|| PromptLibrary::sample(space, a.library, a.seed))
        .transpose()?;
    let mut ticking = Ticking {
        inner: &mut rollouts,
        bar,
    };
    let mut with_library;
    let source: &mut dyn RolloutSource = match &library {
        Some(library) => {
            with_library = WithLibrary {
                source: &mut ticking,
                library,
            };
            &mut with_library
        }
        None => &mut ticking,
    };

    // the users, in the units of the policy's own rollouts
    let mut rng = ChaCha8Rng::seed_from_u64(derive_parts(&[a.seed, 3]));
    let scale = (a.calibration > 0)
        .then(|| calibrate(space, source, a.calibration, 1 << 40, &mut rng))
        .transpose()?;
    let objectives = space.objectives();
    let users = (0..a.users)
        .map(|u| {
            let mut user =
                SimulatedUser::prioritized(space, objectives[u % objectives.len()], a.factor)
                    .classify_with(|| "--factor")?
                    .with_temperature(a.temperature)
                    .classify_with(|| "--temperature")?
                    .with_mode(if a.deterministic {
                        LabelMode::Deterministic
                    } else {
                        LabelMode::Sampled
                    });
            if let Some(s) = &scale {
                user = user.with_scale(s.std().to_vec())?;
            }
            Ok(user)
        })
        .collect::<crate::cli::Result<Vec<_>>>()?;

    let mut rows = harness::run(source, &users, &cfg)?;
    ticking.bar.finish_and_clear();
    rows.extend(harness::language_rows(task, a.bootstrap, a.seed));
    let split = rollouts.split().to_string();
    prefs_table::write(&rows, &split, &a.out, "table3")?;
    if let Some(path) = &a.json {
        crate::io::write_atomic(path, prefs_table::json_rows(&rows, &split).as_bytes())?;
    }
    print!("{}", prefs_table::markdown(&rows, &split));
    if !a.quiet {
        eprintln!(
            "{} rollouts played this run (the rest replayed from {}); tables in {}",
            rollouts.played(),
            a.out.join("rollouts.jsonl").display(),
            a.out.display()
        );
    }
    Ok(())
}
