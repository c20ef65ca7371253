//! `promptnav train`: PPO or imitation of the map-aware explorer ([`crate::train::train`]) over
//! threaded navigation envs with the CPU preset network, episodes drawn on the fly from a pool (the built-in `train-easy` split or
//! an episodes file), a progress bar with steps/s, mean return and success.

use super::eval::episodes_and_houses;
use super::{bad, progress};
use crate::agents::ExplorerAgent;
use crate::env::bank::HouseBank;
use crate::env::nav::EnvConfig;
use crate::env::threaded::{ExpertFactory, ThreadedVecEnv};
use crate::error::ClassifyExt;
use crate::mjcf::robot::Robot;
use crate::policy::{EncoderKind, NetConfig, Preset};
use crate::task::episode::Episode;
use crate::task::{TaskKind, Weights};
use crate::train::{train, Flow, ImitationConfig, Pool, PpoConfig, TrainOptions};
use std::path::PathBuf;
use std::sync::Arc;

/// Arguments of `train`.
#[derive(clap::Args, Debug)]
pub struct Args {
    /// The task.
    #[arg(long, value_enum)]
    task: crate::cli::TaskArg,
    /// PPO settings (TOML; unknown keys are errors). Default: the official values.
    #[arg(long)]
    config: Option<PathBuf>,
    /// Reward-weight encoder: codebook (the paper's), lookup or raw. With --fixed-weights the
    /// network has none.
    #[arg(long)]
    encoder: Option<String>,
    /// Train the Prioritized EmbCLIP baseline: this weight vector (comma separated, task
    /// order) for every episode, no weight input to the network.
    #[arg(long)]
    fixed_weights: Option<String>,
    /// Total env steps (overrides `total_steps`).
    #[arg(long)]
    steps: Option<u64>,
    /// Config overrides `key=value` (TOML values), repeatable.
    #[arg(long = "set")]
    set: Vec<String>,
    /// Training episodes: a built-in split (val, test, robothor-like, val-mini, train-easy;
    /// NAME@VERSION such as train-easy@1 insists on a version), generated into
    /// `<out>/splits/<name>`, or a JSONL file; used as a pool sampled per episode.
    #[arg(long, default_value = "train-easy")]
    episodes: PathBuf,
    /// Folder of the episodes' house files (default: the episodes file's own folder, or a
    /// built-in split's generated houses).
    #[arg(long)]
    houses: Option<PathBuf>,
    /// Visual trunk: a pretrained encoder folder from `promptnav pretrain` (frozen; its input
    /// size becomes the network's), by default the shipped one, or `scratch` (a CNN trained
    /// with the policy).
    #[arg(long, default_value = crate::pretrain::SHIPPED_ENCODER)]
    trunk: String,
    /// Fine-tune: start from the parameters of this run folder's newest checkpoint (or of
    /// this checkpoint folder) instead of a random initialisation; the network must be the
    /// same. Recorded in config.toml as `init_from`, so a resume must name it again.
    #[arg(long)]
    init_from: Option<PathBuf>,
    /// Parallel envs (overrides `num_envs`).
    #[arg(long)]
    envs: Option<usize>,
    /// The imitation phase: DAgger on the map-aware explorer's actions instead of PPO (the
    /// `[imitation]` table of the config, defaults where it has none; `--set
    /// imitation.epochs=2` and the like set its fields).
    #[arg(long)]
    imitation: bool,
    /// Give the network goal-perception heads (a goal in view; End would succeed), trained
    /// from the simulator's labels in either phase. A fine-tune's network must match its
    /// `--init-from` run's.
    #[arg(long)]
    aux_heads: bool,
    /// Feed an embedding of the previous action to the GRU (the paper's
    /// `add_prev_actions_embedding`, which its training scripts turn off). A fine-tune's
    /// network must match its `--init-from` run's.
    #[arg(long)]
    prev_action: bool,
    /// The GRU's hidden size, instead of the preset's (the `cpu` preset: 128; the paper: 512).
    #[arg(long, value_name = "N")]
    gru_hidden: Option<i64>,
    /// Give the network ADVISOR's auxiliary actor: a second action head that only imitates
    /// the expert. In the imitation phase it learns beside the actor; in PPO, `--set
    /// bc.advisor_alpha=A` weighs imitation against PPO at each step by how well it imitates
    /// there. A fine-tune's network must match its `--init-from` run's.
    #[arg(long)]
    advisor: bool,
    /// The critic: `scalar` (one value, the paper's) or `vector` (one value per sub-reward
    /// plus one for the success reward, scalarised with the episode's weights for the
    /// advantage). A fine-tune's or resume's critic must match its checkpoint's, unless
    /// `--reinit-critic` starts the fine-tune's critic afresh.
    #[arg(long, value_enum, default_value_t = crate::policy::CriticKind::Scalar)]
    critic: crate::policy::CriticKind,
    /// With --init-from: take every parameter but the critic's from that run and start the
    /// critic afresh (so a fine-tune may change --critic; pair it with a critic warm-up).
    /// Recorded as `reinit_critic` in config.toml.
    #[arg(long, requires = "init_from")]
    reinit_critic: bool,
    /// Feed the pretrained trunk's frozen detector reading of the target (its heads: within
    /// 1 m, in view, the cell map) to the GRU; the `--trunk` folder must have `heads.pt`.
    #[arg(long)]
    goal_detector: bool,
    /// A stop head: End is played exactly where the network's "End would succeed" head gives
    /// at least P (needs --aux-heads; PPO only), in the rollouts and whenever the checkpoint
    /// is played. The actor then only moves the robot; the rule adds no parameters, so a
    /// fine-tune may add it to an --init-from network trained without it.
    #[arg(long, value_name = "P")]
    end_head: Option<f32>,
    /// The stop head with two ways to End: End is played where the "End would succeed" head
    /// gives at least P, and elsewhere the actor may still sample End itself (so a weighting
    /// that pays for stopping early can). Needs --aux-heads; PPO only.
    #[arg(long, value_name = "P", conflicts_with = "end_head")]
    end_override: Option<f32>,
    /// How the envs carry out actions: `physics` (MuJoCo controllers, the default) or
    /// `kinematic` (AI2-THOR semantics, what the paper trained on); recorded as
    /// `action_mode` in `config.toml`, so a resume in the other mode is refused.
    #[arg(long, value_enum)]
    action_mode: Option<crate::cli::ActionModeArg>,
    /// The physics profile: `reference` (the default) or `fast` (a 0.02 s step with the
    /// wheels' rotor inertia, about 2.4× fewer MuJoCo steps per action); recorded as
    /// `physics` in `config.toml`, so a resume under the other profile is refused.
    #[arg(long, value_enum)]
    physics: Option<crate::mjcf::Physics>,
    /// Continue from the newest checkpoint in --out (a finished run stays as it is).
    #[arg(long)]
    resume: bool,
    /// With --resume: start every env's current episode again instead of replaying it (for a
    /// checkpoint written before a simulator change, which a replay cannot reproduce; the run
    /// is then no longer identical to an uninterrupted one).
    #[arg(long, requires = "resume")]
    restart_episodes: bool,
    /// Run directory: config, network, metrics, curves, checkpoints.
    #[arg(long)]
    out: PathBuf,
    /// No progress bar.
    #[arg(long)]
    quiet: bool,
}

/// The room count of every house the episodes use, read from the spec files in `houses`.
fn house_rooms(
    houses: &std::path::Path,
    episodes: &[Episode],
) -> crate::cli::Result<std::collections::BTreeMap<String, u32>> {
    let mut rooms = std::collections::BTreeMap::new();
    for e in episodes {
        if !rooms.contains_key(&e.house) {
            let spec = crate::house::io::load_spec(&houses.join(format!("{}.json", e.house)))
                .classify_with(|| "--houses")?;
            rooms.insert(e.house.clone(), spec.rooms.len() as u32);
        }
    }
    Ok(rooms)
}

/// Parses `--encoder` (none only with fixed weights).
fn encoder(name: Option<&str>, fixed: bool) -> crate::cli::Result<EncoderKind> {
    match (name, fixed) {
        (None | Some("none"), true) => Ok(EncoderKind::None),
        (Some(e), true) => Err(bad(format!(
            "--encoder {e} with --fixed-weights: the Prioritized EmbCLIP baseline has no weight \
             encoder (leave --encoder out)"
        ))),
        (None | Some("codebook"), false) => Ok(EncoderKind::Codebook),
        (Some("lookup"), false) => Ok(EncoderKind::Lookup),
        (Some("raw"), false) => Ok(EncoderKind::Raw),
        (Some(e), false) => Err(bad(format!(
            "--encoder '{e}' is not codebook, lookup or raw"
        ))),
    }
}

/// Parses and checks `--fixed-weights` for `task`, as a TOML array for the config.
fn fixed_weights(text: &str, task: TaskKind) -> crate::cli::Result<Vec<f64>> {
    let v: Result<Vec<f64>, _> = text.split(',').map(|x| x.trim().parse::<f64>()).collect();
    let v = v.map_err(|_| {
        bad(format!(
            "--fixed-weights '{text}' is not a comma-separated list of numbers"
        ))
    })?;
    Weights::new(task, &v).classify_with(|| "--fixed-weights")?;
    Ok(v)
}

/// The checkpoint `--init-from` names (see [`crate::agents::PolicyAgent::checkpoint_dir`]).
fn init_checkpoint(from: &std::path::Path) -> crate::cli::Result<PathBuf> {
    let ckpt = crate::agents::PolicyAgent::checkpoint_dir(from);
    if ckpt.join(crate::policy::checkpoint::MODEL_FILE).is_file() {
        return Ok(ckpt);
    }
    Err(bad(format!(
        "--init-from {}: neither a run folder with checkpoints nor a checkpoint folder",
        from.display()
    )))
}

/// Runs `train`.
pub fn run(a: Args) -> crate::cli::Result<()> {
    let task = TaskKind::from(a.task);
    let fixed = a
        .fixed_weights
        .as_deref()
        .map(|w| fixed_weights(w, task))
        .transpose()?;
    let encoder = encoder(a.encoder.as_deref(), fixed.is_some())?;
    let mut overrides = a.set.clone();
    if let Some(s) = a.steps {
        overrides.push(format!("total_steps={s}"));
    }
    if let Some(n) = a.envs {
        overrides.push(format!("num_envs={n}"));
    }
    if a.action_mode == Some(crate::cli::ActionModeArg::Kinematic) {
        overrides.push("action_mode=\"kinematic\"".into());
    }
    if a.physics == Some(crate::mjcf::Physics::Fast) {
        overrides.push("physics=\"fast\"".into());
    }
    if let Some(w) = &fixed {
        let items: Vec<String> = w.iter().map(|x| format!("{x:?}")).collect();
        overrides.push(format!("fixed_weights=[{}]", items.join(", ")));
    }
    if a.reinit_critic {
        overrides.push("reinit_critic=true".into());
    }
    if let Some(from) = &a.init_from {
        let ckpt = init_checkpoint(from)?;
        overrides.push(format!(
            "init_from={}",
            toml::Value::String(ckpt.display().to_string())
        ));
    }
    let refs: Vec<&str> = overrides.iter().map(String::as_str).collect();
    let mut cfg = PpoConfig::load(a.config.as_deref(), &refs).classify()?;
    if a.imitation && cfg.imitation.is_none() {
        cfg.imitation = Some(ImitationConfig::default());
        cfg.validate().classify()?;
    }
    let mut net = NetConfig::preset(Preset::Cpu, task, encoder);
    net.aux_heads = a.aux_heads;
    net.goal_detector = a.goal_detector;
    net.prev_action_embedding = a.prev_action;
    net.advisor_head = a.advisor;
    net.critic = a.critic;
    if let Some(h) = a.gru_hidden {
        net.gru_hidden = h;
    }
    net.end_head = a.end_head;
    net.end_override = a.end_override;
    if a.trunk != "scratch" {
        crate::pretrain::use_trunk(&mut net, std::path::Path::new(&a.trunk))
            .classify_with(|| "--trunk")?;
    }
    net.validate().map_err(|e| {
        bad(format!(
            "--trunk {}, --goal-detector, --end-head, --gru-hidden: {e}",
            a.trunk
        ))
    })?;
    let set = episodes_and_houses(&a.episodes, &a.houses, task, &a.out.join("splits"))?;
    let (episodes, houses) = (set.episodes, set.houses);
    if episodes.is_empty() {
        return Err(bad(format!("{}: no episodes", a.episodes.display())));
    }
    let side = u32::try_from(net.image_size).map_err(|_| bad("network image size"))?;
    let env_cfg = EnvConfig {
        width: side,
        height: side,
        mode: cfg.action_mode.unwrap_or_default(),
        ..EnvConfig::default()
    };
    let bank = HouseBank::from_dir(&houses, Robot::builtin())
        .with_physics(cfg.physics.unwrap_or_default())
        .classify()?;
    let expert = cfg
        .imitation
        .map(|il| il.expert)
        .or(cfg.bc.map(|bc| bc.expert));
    let mut venv = match expert {
        Some(expert) => {
            let make: ExpertFactory = Arc::new(move || Box::new(ExplorerAgent::new(expert)));
            ThreadedVecEnv::with_expert(cfg.num_envs, bank, task, env_cfg, make)
        }
        None => ThreadedVecEnv::new(cfg.num_envs, bank, task, env_cfg),
    };
    let mut pool = match &cfg.curriculum {
        Some(c) => {
            let rooms = house_rooms(&houses, &episodes)?;
            Pool::staged(episodes, c, |e| rooms[&e.house])
                .map_err(|e| bad(format!("curriculum: {e}")))?
        }
        None => Pool::new(episodes),
    };
    let pb = progress(cfg.num_updates(), a.quiet, "updates");
    let mut hook = |r: &crate::train::UpdateReport| {
        let get = |k: &str| r.metrics.get(k).copied();
        let fmt = |v: Option<f64>, digits: usize| {
            v.map_or_else(|| "-".to_string(), |x| format!("{x:.digits$}"))
        };
        pb.set_position(r.update);
        pb.set_message(format!(
            "{} steps/s, return {}, success {}",
            fmt(get("charts/SPS"), 0),
            fmt(get("charts/episodic_return"), 2),
            fmt(get("charts/success"), 2),
        ));
        Flow::Continue
    };
    let opts = TrainOptions {
        out_dir: a.out.clone(),
        resume: a.resume,
        restart_episodes: a.restart_episodes,
    };
    let summary = train(&cfg, &net, &mut venv, &mut pool, &opts, &mut hook)?;
    pb.finish_and_clear();
    println!(
        "{} updates, {} env steps; checkpoint {}; curves {}",
        summary.updates,
        summary.global_step,
        summary.checkpoint.display(),
        summary.plot.display()
    );
    Ok(())
}

/// Arguments of `curves`.
#[derive(clap::Args, Debug)]
pub struct CurvesArgs {
    /// A run directory of `promptnav train`, optionally `DIR=LABEL` (repeatable, up to 8);
    /// `DIR1+DIR2` joins consecutive phases (imitation, then the PPO run started from it) into
    /// one curve, the second phase's steps counted after the first's.
    #[arg(long = "run", required = true)]
    runs: Vec<String>,
    /// Compare the runs up to this many env steps (default: the shortest run's last step).
    #[arg(long)]
    steps: Option<f64>,
    /// Trailing-mean window in updates.
    #[arg(long, default_value_t = 20)]
    window: usize,
    /// The PNG to write.
    #[arg(long)]
    out: PathBuf,
}

/// Runs `curves`: several runs' learning curves on one PNG, and a table of each run's final
/// means.
pub fn curves(a: CurvesArgs) -> crate::cli::Result<()> {
    use crate::train::metrics::read_phases;
    use crate::train::plot::comparison_curves;
    if a.runs.len() > crate::train::plot::MAX_CURVES {
        return Err(bad(format!(
            "--run given {} times; at most {}",
            a.runs.len(),
            crate::train::plot::MAX_CURVES
        )));
    }
    let mut runs = Vec::new();
    for r in &a.runs {
        let (dir, label) = r.split_once('=').unwrap_or((r, r));
        let phases: Vec<&std::path::Path> = dir.split('+').map(std::path::Path::new).collect();
        let rows = read_phases(&phases).classify()?;
        if rows.is_empty() {
            return Err(bad(format!("{dir}: the run has no metrics rows yet")));
        }
        runs.push((label.to_string(), rows));
    }
    let last = |rows: &[crate::train::metrics::Row]| {
        rows.iter()
            .filter_map(|r| r.get("global_step").copied())
            .fold(0.0, f64::max)
    };
    let limit = a
        .steps
        .unwrap_or_else(|| runs.iter().map(|(_, r)| last(r)).fold(f64::MAX, f64::min));
    for (_, rows) in &mut runs {
        rows.retain(|r| r.get("global_step").is_some_and(|&s| s <= limit));
    }
    comparison_curves(&runs, a.window, &a.out)?;
    println!("| run | env steps | success | SPL | return | episode length | steps/s |");
    println!("|---|---|---|---|---|---|---|");
    for (label, rows) in &runs {
        let tail = &rows[rows.len().saturating_sub(a.window)..];
        let mean = |k: &str| {
            let v: Vec<f64> = tail.iter().filter_map(|r| r.get(k).copied()).collect();
            if v.is_empty() {
                "-".to_string()
            } else {
                format!("{:.3}", v.iter().sum::<f64>() / v.len() as f64)
            }
        };
        println!(
            "| {label} | {} | {} | {} | {} | {} | {} |",
            last(rows),
            mean("charts/success"),
            mean("charts/spl"),
            mean("charts/episodic_return"),
            mean("charts/episodic_length"),
            mean("charts/SPS")
        );
    }
    println!(
        "(means over each run's last {} updates up to {limit} steps; curves in {})",
        a.window,
        a.out.display()
    );
    Ok(())
}
