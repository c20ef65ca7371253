//! `promptnav eval` (every policy × configuration × episode, in parallel, resumable, shardable,
//! then the tables, MORL metrics and Pareto plots), `promptnav merge` (shards → one run's
//! tables) and `promptnav rollout` (one agent, one weight vector, records only).

use super::{bad, progress};
use crate::env::bank::HouseBank;
use crate::env::nav::EnvConfig;
use crate::error::ClassifyExt;
use crate::eval::configs::{resolve, WeightConfig};
use crate::eval::merge::{
    episodes_hash, merge_shards, reusable_records, shard_slice, ShardMeta, RECORDS_FILE, SHARD_FILE,
};
use crate::eval::pareto::{morl_report, MorlOptions};
use crate::eval::pictures::write_pictures;
use crate::eval::plots::pareto_pair_plots;
use crate::eval::record::{completed_keys, read_records, EpisodeRecord, RecordKey, RecordWriter};
use crate::eval::run::{episode_seed, jobs, run_jobs, AgentFactory, Job};
use crate::eval::tables::{aggregate, MethodMap, Table, TableOptions};
use crate::mjcf::robot::Robot;
use crate::render::frames::parse_size;
use crate::task::episode_set::EpisodeSet;
use crate::task::{TaskKind, Weights};
use std::collections::BTreeSet;
use std::path::{Path, PathBuf};

/// Arguments of `eval`.
#[derive(clap::Args, Debug)]
pub struct EvalArgs {
    /// Policy to evaluate (repeatable): random, oracle, explorer, a checkpoint directory (or a training
    /// run's folder: its newest checkpoint), or `baseline:DIR` with one checkpoint per
    /// configuration in DIR/<configuration name> (shown as Prioritized EmbCLIP). A checkpoint
    /// with goal heads may end in `@end-gate=P`: End is then sampled only where its own
    /// "End would succeed" head says at least P; or in `@end-head=P`: End is then played
    /// exactly where that head says at least P (the head decides the stop, the actor moves).
    #[arg(long = "policy", required = true)]
    policies: Vec<String>,
    /// The task.
    #[arg(long, value_enum, default_value_t = crate::cli::TaskArg::Objectnav)]
    task: crate::cli::TaskArg,
    /// Episodes: a JSONL file, or a built-in split (val, test, robothor-like, val-mini,
    /// train-easy; NAME@VERSION such as val@1 insists on a version), generated into
    /// `<out>/splits/<name>` on first use.
    #[arg(long)]
    episodes: PathBuf,
    /// Folder of the episodes' house files (default: the episodes file's own folder, or a
    /// built-in split's generated houses).
    #[arg(long)]
    houses: Option<PathBuf>,
    /// Weight configurations: paper (uniform + each objective x10: supplement Tables 1, 2),
    /// pareto (uniform + x4 ObjectNav / x3 FleeNav: the Pareto figures), all (uniform + both:
    /// Table 4's 11), or a JSON/TOML file of {name, weights}.
    #[arg(long, default_value = "paper")]
    configs: String,
    /// Output folder (records.jsonl, shard.json, tables, plots).
    #[arg(long)]
    out: PathBuf,
    /// Evaluate only shard I of N (`I/N`, 0-based).
    #[arg(long)]
    shard: Option<String>,
    /// Worker threads (default: all cores).
    #[arg(long)]
    threads: Option<usize>,
    /// Run seed.
    #[arg(long, default_value_t = 0)]
    seed: u64,
    /// Observation size WxH, or `auto`: the input size of the checkpoints played (the
    /// resolution they were trained at), 224x224 for the reference agents alone.
    #[arg(long, default_value = "auto")]
    size: String,
    /// How actions are carried out: `physics` (MuJoCo controllers, the default) or
    /// `kinematic` (AI2-THOR semantics, what the paper trained on).
    #[arg(long, value_enum, default_value_t)]
    action_mode: crate::cli::ActionModeArg,
    /// The physics profile: `reference` (the default, the published tables' physics) or
    /// `fast` (a 0.02 s step with the wheels' rotor inertia); recorded in `shard.json`, so
    /// records of the two never resume into or merge with each other.
    #[arg(long, value_enum, default_value_t)]
    physics: crate::mjcf::Physics,
    /// Trajectory pictures for this many episodes (top-down map with every configuration's
    /// path, and an egocentric GIF + filmstrip of the first configuration's).
    #[arg(long, default_value_t = 2)]
    pictures: usize,
    /// Take the records another evaluation folder holds that this run would play
    /// identically (repeatable): same task, episodes, action mode and physics, a policy of
    /// both runs with the same checkpoints, a configuration of the same name and weights, the
    /// same run seed. So a new policy is evaluated against a baseline evaluated before without
    /// playing the baseline again.
    #[arg(long = "reuse", value_name = "DIR")]
    reuse: Vec<PathBuf>,
    /// No progress bar.
    #[arg(long)]
    quiet: bool,
}

/// Arguments of `merge`.
#[derive(clap::Args, Debug)]
pub struct MergeArgs {
    /// Shard output folders.
    #[arg(required = true)]
    dirs: Vec<PathBuf>,
    /// Output folder for the merged tables.
    #[arg(long)]
    out: PathBuf,
}

/// Arguments of `rollout`.
#[derive(clap::Args, Debug)]
pub struct RolloutArgs {
    /// random, oracle, explorer, a checkpoint directory, or `baseline:DIR` (as `eval --policy`).
    #[arg(long, alias = "policy")]
    agent: String,
    /// The task.
    #[arg(long, value_enum, default_value_t = crate::cli::TaskArg::Objectnav)]
    task: crate::cli::TaskArg,
    /// Episodes: a JSONL file, or a built-in split (val, test, robothor-like, val-mini,
    /// train-easy; NAME@VERSION such as val@1 insists on a version), generated into
    /// `splits/<name>` beside `--out`.
    #[arg(long)]
    episodes: PathBuf,
    /// Folder of the episodes' house files (default: the episodes file's own folder, or a
    /// built-in split's generated houses).
    #[arg(long)]
    houses: Option<PathBuf>,
    /// Weight vector, comma separated, in the task's objective order (default uniform).
    #[arg(long)]
    weights: Option<String>,
    /// Records JSONL output (appended; finished episodes are skipped on a rerun).
    #[arg(long)]
    out: PathBuf,
    /// Worker threads (default: all cores).
    #[arg(long)]
    threads: Option<usize>,
    /// Run seed.
    #[arg(long, default_value_t = 0)]
    seed: u64,
    /// Observation size WxH, or `auto`: the input size of the checkpoints played (the
    /// resolution they were trained at), 224x224 for the reference agents alone.
    #[arg(long, default_value = "auto")]
    size: String,
    /// How actions are carried out: `physics` (MuJoCo controllers, the default) or
    /// `kinematic` (AI2-THOR semantics, what the paper trained on).
    #[arg(long, value_enum, default_value_t)]
    action_mode: crate::cli::ActionModeArg,
    /// The physics profile (`reference`, the default, or `fast`; see `eval --help`).
    #[arg(long, value_enum, default_value_t)]
    physics: crate::mjcf::Physics,
    /// No progress bar.
    #[arg(long)]
    quiet: bool,
}

fn threads(t: Option<usize>) -> usize {
    t.unwrap_or_else(|| std::thread::available_parallelism().map_or(1, |n| n.get()))
}

/// The episodes and their houses folder ([`EpisodeSet::open`]): a file (houses beside it
/// unless given), or a built-in split materialised under `split_root`.
///
/// # Errors
/// As [`EpisodeSet::open`].
pub(super) fn episodes_and_houses(
    episodes: &Path,
    houses: &Option<PathBuf>,
    task: TaskKind,
    split_root: &Path,
) -> crate::cli::Result<EpisodeSet> {
    Ok(EpisodeSet::open(
        episodes,
        houses.as_deref(),
        task,
        split_root,
    )?)
}

/// How one `--policy` is played.
#[derive(Debug, Clone)]
enum Source {
    /// `random`, `oracle` or `explorer`.
    Reference,
    /// A checkpoint directory (or a training run's newest checkpoint), and its stop rule.
    #[cfg(feature = "tch")]
    Checkpoint(PathBuf, Option<StopRule>),
    /// `baseline:DIR`: DIR/<configuration name> per configuration (Prioritized EmbCLIP).
    #[cfg(feature = "tch")]
    Baseline(PathBuf, Option<StopRule>),
}

#[cfg(feature = "tch")]
use crate::policy::StopRule;

/// The checkpoint at `dir` as the agent `name`, with its stop rule
/// ([`crate::agents::PolicyAgent::with_stop_rule`]).
#[cfg(feature = "tch")]
fn load_agent(
    dir: &Path,
    task: TaskKind,
    name: &str,
    rule: Option<StopRule>,
) -> Result<crate::agents::PolicyAgent, crate::agents::PolicyAgentError> {
    let agent = crate::agents::PolicyAgent::load(dir, task, name)?;
    match rule {
        Some(r) => agent.with_stop_rule(r),
        None => Ok(agent),
    }
}

/// The method name of `baseline:DIR` policies in the tables.
pub const BASELINE_METHOD: &str = "Prioritized EmbCLIP";
/// The policy-name prefix of a per-configuration baseline.
pub(super) const BASELINE_PREFIX: &str = "baseline:";

/// The agents `eval` and `rollout` can build: reference agents, checkpoints, baselines.
#[derive(Debug, Clone)]
pub(super) struct Agents {
    #[cfg_attr(not(feature = "tch"), allow(dead_code))]
    task: TaskKind,
    policies: Vec<(String, Source)>,
    /// The image sizes of the networks of every checkpoint played.
    input_sizes: Vec<i64>,
}

impl Agents {
    /// The env config for `--size` (`auto` or `WxH`) and `--action-mode` with these agents.
    ///
    /// # Errors
    /// A malformed size; `auto` with checkpoints trained at different sizes.
    pub(super) fn env_config(
        &self,
        size: &str,
        mode: crate::cli::ActionModeArg,
    ) -> crate::cli::Result<EnvConfig> {
        let sized = self.sized_env_config(size)?;
        Ok(EnvConfig {
            mode: mode.into(),
            ..sized
        })
    }

    /// Per policy, what it plays ([`ShardMeta::policy_fingerprints`]): the FNV-1a of each
    /// checkpoint's `model.ot` as 16 hex digits, one per configuration (comma-separated) for a
    /// `baseline:` set, empty for a reference agent.
    ///
    /// # Errors
    /// A checkpoint's `model.ot` cannot be read.
    pub(super) fn fingerprints(
        &self,
        #[cfg_attr(not(feature = "tch"), allow(unused_variables))] configs: &[WeightConfig],
    ) -> crate::cli::Result<Vec<String>> {
        #[cfg(feature = "tch")]
        let of = |dir: &Path| -> crate::cli::Result<String> {
            let model = crate::agents::PolicyAgent::checkpoint_dir(dir)
                .join(crate::policy::checkpoint::MODEL_FILE);
            let bytes =
                std::fs::read(&model).map_err(|e| bad(format!("{}: {e}", model.display())))?;
            Ok(crate::hash::fnv1a_hex(&bytes))
        };
        self.policies
            .iter()
            .map(|(_, source)| match source {
                Source::Reference => Ok(String::new()),
                #[cfg(feature = "tch")]
                Source::Checkpoint(dir, _) => of(dir),
                #[cfg(feature = "tch")]
                Source::Baseline(dir, _) => configs
                    .iter()
                    .map(|c| of(&dir.join(&c.name)))
                    .collect::<crate::cli::Result<Vec<_>>>()
                    .map(|v| v.join(",")),
            })
            .collect()
    }

    fn sized_env_config(&self, size: &str) -> crate::cli::Result<EnvConfig> {
        if size != "auto" {
            return env_config(size);
        }
        let mut sizes = self.input_sizes.clone();
        sizes.sort_unstable();
        sizes.dedup();
        match sizes.as_slice() {
            [] => env_config("224x224"),
            [s] => env_config(&format!("{s}x{s}")),
            _ => Err(bad(format!(
                "--size auto: the checkpoints take different input sizes ({sizes:?} pixels); \
                 pass --size WxH"
            ))),
        }
    }
}

impl AgentFactory for Agents {
    fn policies(&self) -> Vec<String> {
        self.policies.iter().map(|(p, _)| p.clone()).collect()
    }

    fn make(
        &self,
        policy: &str,
        config: &WeightConfig,
    ) -> Result<Box<dyn crate::agents::Agent>, String> {
        let source = self
            .policies
            .iter()
            .find(|(p, _)| p == policy)
            .map(|(_, s)| s)
            .ok_or_else(|| format!("unknown policy '{policy}'"))?;
        match source {
            Source::Reference => {
                crate::eval::run::ReferenceAgents(vec![policy.to_string()]).make(policy, config)
            }
            #[cfg(feature = "tch")]
            Source::Checkpoint(dir, gate) => load_agent(dir, self.task, policy, *gate)
                .map(|a| Box::new(a) as Box<dyn crate::agents::Agent>)
                .map_err(|e| e.to_string()),
            #[cfg(feature = "tch")]
            Source::Baseline(dir, gate) => {
                load_agent(&dir.join(&config.name), self.task, policy, *gate)
                    .map(|a| Box::new(a) as Box<dyn crate::agents::Agent>)
                    .map_err(|e| e.to_string())
            }
        }
    }
}

/// Shows every `baseline:DIR` policy as the Prioritized EmbCLIP method.
fn methods<'a>(policies: impl IntoIterator<Item = &'a str>) -> MethodMap {
    policies
        .into_iter()
        .filter(|p| p.starts_with(BASELINE_PREFIX))
        .map(|p| (p, BASELINE_METHOD))
        .collect()
}

/// The policies `eval` and `rollout` can build for `task` under `configs`; every checkpoint
/// is loaded once here so a bad one is refused before any episode runs.
pub(super) fn factory(
    policies: &[String],
    task: TaskKind,
    configs: &[WeightConfig],
) -> crate::cli::Result<Agents> {
    let mut out = Vec::new();
    let mut input_sizes = Vec::new();
    for p in policies {
        let source = match p.as_str() {
            "random" | "oracle" | "explorer" => Source::Reference,
            #[cfg(feature = "tch")]
            _ => checkpoint_source(p, task, configs, &mut input_sizes)?,
            #[cfg(not(feature = "tch"))]
            _ => {
                let _ = (task, configs);
                return Err(bad(format!(
                    "--policy '{p}' is not random, oracle or explorer (this build cannot load checkpoints)"
                )));
            }
        };
        out.push((p.clone(), source));
    }
    #[cfg(feature = "tch")]
    if out.iter().any(|(_, s)| !matches!(s, Source::Reference)) {
        // episodes run in parallel on worker threads: one libtorch thread each
        tch::set_num_threads(1);
    }
    Ok(Agents {
        task,
        policies: out,
        input_sizes,
    })
}

/// A checkpoint path or `baseline:DIR`, checked by loading every checkpoint it names.
#[cfg(feature = "tch")]
fn checkpoint_source(
    p: &str,
    task: TaskKind,
    configs: &[WeightConfig],
    input_sizes: &mut Vec<i64>,
) -> crate::cli::Result<Source> {
    use crate::agents::PolicyAgent;
    let suffixed = StopRule::SUFFIXES
        .iter()
        .find_map(|suffix| p.rsplit_once(suffix).map(|(spec, g)| (spec, *suffix, g)));
    let (spec, gate) = match suffixed {
        Some((spec, suffix, g)) => {
            let rule = |t| StopRule::from_suffix(suffix, t).expect("one of the SUFFIXES");
            let threshold = g.parse::<f32>().map_err(|_| {
                bad(format!(
                    "--policy '{p}': the {} threshold '{g}' is not a number",
                    rule(0.5).name()
                ))
            })?;
            (spec, Some(rule(threshold)))
        }
        None => (p, None),
    };
    let mut check = |dir: &Path| -> crate::cli::Result<()> {
        let ckpt = PolicyAgent::checkpoint_dir(dir);
        if !ckpt.join(crate::policy::checkpoint::NETWORK_FILE).exists() {
            return Err(bad(format!(
                "--policy '{p}': {} is not random, oracle, explorer, or a checkpoint directory (no {})",
                dir.display(),
                crate::policy::checkpoint::NETWORK_FILE
            )));
        }
        let agent =
            load_agent(&ckpt, task, p, gate).map_err(|e| bad(format!("--policy '{p}': {e}")))?;
        input_sizes.push(agent.net().config().image_size);
        Ok(())
    };
    if let Some(dir) = spec.strip_prefix(BASELINE_PREFIX) {
        let dir = PathBuf::from(dir);
        for c in configs {
            check(&dir.join(&c.name))?;
        }
        return Ok(Source::Baseline(dir, gate));
    }
    let dir = PathBuf::from(spec);
    check(&dir)?;
    Ok(Source::Checkpoint(dir, gate))
}

pub(super) fn env_config(size: &str) -> crate::cli::Result<EnvConfig> {
    let (width, height) = parse_size(size).map_err(bad)?;
    Ok(EnvConfig {
        width,
        height,
        ..EnvConfig::default()
    })
}

fn parse_shard(s: &str) -> crate::cli::Result<(usize, usize)> {
    let (i, n) = s
        .split_once('/')
        .ok_or_else(|| bad(format!("--shard '{s}' is not I/N")))?;
    let p = |v: &str| {
        v.trim()
            .parse::<usize>()
            .map_err(|_| bad(format!("--shard '{s}': '{v}' is not a number")))
    };
    let (i, n) = (p(i)?, p(n)?);
    if n == 0 || i >= n {
        return Err(bad(format!("--shard '{s}': need 0 <= I < N")));
    }
    Ok((i, n))
}

/// Writes the tables, the MORL report and the Pareto plots of `records` into `out`, and
/// returns the table, whose Markdown `eval` and `merge` print as the run's comparison (for
/// ObjectNav with the oracle-stop success beside Success and the failure breakdown section).
pub fn report(
    records: &[EpisodeRecord],
    methods: &MethodMap,
    out: &Path,
) -> crate::cli::Result<Table> {
    let table = aggregate(records, methods, &TableOptions::default())?;
    table.write(out, "table")?;
    table.summary().write(out, "summary")?;
    if table.rows.len() >= 2 {
        let morl = morl_report(&table, records, methods, &MorlOptions::default())?;
        morl.write(out, "morl")?;
        // the promptable policy against the dedicated set, when both were evaluated together
        if let Some(gap) = crate::eval::gap_report(&table, &morl, BASELINE_METHOD) {
            gap.write(out, "gap")?;
        }
        let plots = out.join("pareto");
        std::fs::create_dir_all(&plots)?;
        pareto_pair_plots(&table, &plots)?;
    }
    Ok(table)
}

#[allow(clippy::too_many_arguments)]
fn run_and_report(
    task: TaskKind,
    factory: &dyn AgentFactory,
    configs: &[WeightConfig],
    set: &EpisodeSet,
    env_cfg: EnvConfig,
    physics: crate::mjcf::Physics,
    seed: u64,
    n_threads: usize,
    records: &Path,
    quiet: bool,
    shard: (usize, usize),
) -> crate::cli::Result<usize> {
    let all: Vec<Job> = jobs(&factory.policies(), configs, &set.episodes);
    let mine: Vec<Job> = shard_slice(&all, shard.0, shard.1)?
        .into_iter()
        .cloned()
        .collect();
    let bank = HouseBank::from_dir(&set.houses, Robot::builtin())
        .with_physics(physics)
        .classify()?;
    let pb = progress(mine.len() as u64, quiet, "episodes");
    let t = std::time::Instant::now();
    let n = run_jobs(
        &mine,
        &set.split,
        task,
        &bank,
        env_cfg,
        factory,
        seed,
        n_threads,
        records,
        &|| pb.inc(1),
    )?;
    pb.finish_and_clear();
    let s = t.elapsed().as_secs_f64();
    if !quiet {
        eprintln!(
            "ran {n} episodes ({} already done) in {s:.1} s ({:.1} episodes/min, {n_threads} threads)",
            mine.len() - n,
            n as f64 * 60.0 / s.max(1e-9)
        );
    }
    Ok(n)
}

/// `--reuse DIR`: appends to `records` the records of `dir` that this run (`meta`, run seed
/// `seed`, shard `shard`) would play identically and has not played yet
/// ([`reusable_records`]); returns how many.
fn reuse_records(
    dir: &Path,
    meta: &ShardMeta,
    configs: &[WeightConfig],
    episodes: &[crate::task::episode::Episode],
    seed: u64,
    records: &Path,
    shard: (usize, usize),
) -> crate::cli::Result<usize> {
    let there = ShardMeta::read(dir).classify_with(|| format!("--reuse {}", dir.display()))?;
    let theirs = read_records(&dir.join(RECORDS_FILE))
        .classify_with(|| format!("--reuse {}", dir.display()))?
        .records;
    let done = completed_keys(records, &meta.split).classify()?;
    let all = jobs(&meta.policies, configs, episodes);
    let wanted: BTreeSet<RecordKey> = shard_slice(&all, shard.0, shard.1)
        .classify()?
        .into_iter()
        .map(Job::key)
        .filter(|k| !done.contains(k))
        .collect();
    let weights_of = |c: &str| {
        configs
            .iter()
            .find(|x| x.name == c)
            .map(|x| x.weights.as_slice().to_vec())
    };
    let seed_of = |id: &str| episode_seed(seed, id);
    let taken = reusable_records(meta, &there, theirs, &weights_of, &seed_of, &wanted).map_err(
        |(field, was, now)| {
            bad(format!(
                "--reuse {}: another run ({field} is {was} there, {now} here)",
                dir.display()
            ))
        },
    )?;
    let (mut writer, _) = RecordWriter::open(records).classify()?;
    for r in &taken {
        writer.append(r).classify()?;
    }
    Ok(taken.len())
}

/// Runs `eval`.
pub fn eval(a: EvalArgs) -> crate::cli::Result<()> {
    let task = TaskKind::from(a.task);
    let configs = resolve(task, &a.configs).classify()?;
    std::fs::create_dir_all(&a.out)?;
    let set = episodes_and_houses(&a.episodes, &a.houses, task, &a.out.join("splits"))?;
    let factory = factory(&a.policies, task, &configs)?;
    let env_cfg = factory.env_config(&a.size, a.action_mode)?;
    let shard = a
        .shard
        .as_deref()
        .map(parse_shard)
        .transpose()?
        .unwrap_or((0, 1));
    std::fs::create_dir_all(&a.out)?;
    let ids: Vec<&str> = set.episodes.iter().map(|e| e.id.as_str()).collect();
    let meta = ShardMeta {
        index: shard.0,
        count: shard.1,
        task,
        policies: factory.policies(),
        configs: configs.iter().map(|c| c.name.clone()).collect(),
        episodes_hash: episodes_hash(&ids),
        split: set.split.clone(),
        action_mode: (env_cfg.mode != crate::task::action::Mode::Dynamic).then_some(env_cfg.mode),
        physics: (a.physics != crate::mjcf::Physics::Reference).then_some(a.physics),
        policy_fingerprints: factory.fingerprints(&configs)?,
    };
    if a.out.join(SHARD_FILE).exists() {
        let old = ShardMeta::read(&a.out)?;
        let differ = old.run_difference(&meta).or_else(|| {
            (old.index != meta.index)
                .then(|| ("index", old.index.to_string(), meta.index.to_string()))
        });
        if let Some((field, was, now)) = differ {
            return Err(bad(format!(
                "{} holds another run ({}: {field} is {was} there, {now} here); use a new --out \
                 folder",
                a.out.display(),
                a.out.join(SHARD_FILE).display()
            )));
        }
    } else {
        meta.write(&a.out)?;
    }
    let records = a.out.join(RECORDS_FILE);
    for dir in &a.reuse {
        let n = reuse_records(dir, &meta, &configs, &set.episodes, a.seed, &records, shard)?;
        if !a.quiet {
            eprintln!("reused {n} records from {}", dir.display());
        }
    }
    run_and_report(
        task,
        &factory,
        &configs,
        &set,
        env_cfg,
        a.physics,
        a.seed,
        threads(a.threads),
        &records,
        a.quiet,
        shard,
    )?;
    let recs = read_records(&records)?.records;
    let policies = factory.policies();
    let table = report(&recs, &methods(policies.iter().map(String::as_str)), &a.out)?;
    let bank = HouseBank::from_dir(&set.houses, Robot::builtin());
    write_pictures(
        &recs,
        &set.episodes,
        &bank,
        &a.out.join("pictures"),
        a.pictures,
    )?;
    print!("{}", table.to_markdown());
    eprintln!("tables, MORL metrics and plots in {}", a.out.display());
    Ok(())
}

/// Runs `merge`.
pub fn merge(a: MergeArgs) -> crate::cli::Result<()> {
    let merged = merge_shards(&a.dirs).classify()?;
    for t in &merged.torn_tails {
        eprintln!("warning: {t}");
    }
    std::fs::create_dir_all(&a.out)?;
    let methods = methods(merged.records.iter().map(|r| r.policy.as_str()));
    let table = report(&merged.records, &methods, &a.out)?;
    print!("{}", table.to_markdown());
    Ok(())
}

/// Runs `rollout`.
pub fn rollout(a: RolloutArgs) -> crate::cli::Result<()> {
    let task = TaskKind::from(a.task);
    let weights = match &a.weights {
        None => Weights::uniform(task),
        Some(w) => super::parse_weights("--weights", w, task)?,
    };
    let config = WeightConfig::new(
        crate::eval::configs::priority_of(&weights)
            .map(|(o, f)| crate::eval::configs::prioritized_name(o, f))
            .unwrap_or_else(|| {
                if weights == Weights::uniform(task) {
                    "uniform".into()
                } else {
                    "custom".into()
                }
            }),
        weights,
    );
    let root = a
        .out
        .parent()
        .map_or_else(|| PathBuf::from("."), Path::to_path_buf)
        .join("splits");
    let set = episodes_and_houses(&a.episodes, &a.houses, task, &root)?;
    let factory = factory(
        std::slice::from_ref(&a.agent),
        task,
        std::slice::from_ref(&config),
    )?;
    let n = run_and_report(
        task,
        &factory,
        &[config],
        &set,
        factory.env_config(&a.size, a.action_mode)?,
        a.physics,
        a.seed,
        threads(a.threads),
        &a.out,
        a.quiet,
        (0, 1),
    )?;
    println!("wrote {n} records to {}", a.out.display());
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    fn agents(input_sizes: Vec<i64>) -> Agents {
        Agents {
            task: TaskKind::ObjectNav,
            policies: vec![("random".into(), Source::Reference)],
            input_sizes,
        }
    }

    #[test]
    fn size_auto_is_the_checkpoints_input_size() {
        let side = |a: &Agents, s: &str| {
            a.env_config(s, crate::cli::ActionModeArg::Physics)
                .map(|c| (c.width, c.height))
        };
        assert_eq!(side(&agents(vec![]), "auto").unwrap(), (224, 224));
        assert_eq!(side(&agents(vec![64, 64]), "auto").unwrap(), (64, 64));
        assert_eq!(side(&agents(vec![64]), "96x72").unwrap(), (96, 72));
        let e = side(&agents(vec![64, 224]), "auto")
            .unwrap_err()
            .to_string();
        assert!(e.contains("[64, 224]") && e.contains("--size WxH"), "{e}");
    }
}
