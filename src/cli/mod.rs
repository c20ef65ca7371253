//! The `promptnav` command line: clap subcommands, progress bars and exit codes. Logic lives in
//! the library modules; each subcommand only parses, validates and calls them.
//!
//! Exit codes: 0 success, 1 a failure while working (I/O, simulation), 2 bad input (arguments,
//! files, values).

mod bench;
mod dataset;
mod episodes;
mod eval;
mod generate;
mod infer;
mod inspect;
#[cfg(feature = "tch")]
mod pretrain;
mod render;
#[cfg(feature = "tch")]
mod train;

use clap::{Parser, Subcommand};
use std::process::ExitCode;

pub use crate::error::ClassifyExt;
use crate::error::{BadInput, Classified, Classify};

/// The error of a subcommand. Its class — bad input (exit 2) or a failure while working
/// (exit 1) — is settled when it is made: a library error's `?` converts it through the
/// error's own [`Classify`]; [`bad`] makes bad input in words; an `anyhow` error keeps the
/// class of what it wraps (none: a failure).
#[derive(Debug)]
pub struct CliError(anyhow::Error);

/// A subcommand's result.
pub type Result<T> = std::result::Result<T, CliError>;

impl<E: Classify + std::error::Error + Send + Sync + 'static> From<E> for CliError {
    fn from(e: E) -> Self {
        CliError(anyhow::Error::new(Classified::new(e)))
    }
}

impl From<anyhow::Error> for CliError {
    fn from(e: anyhow::Error) -> Self {
        CliError(e)
    }
}

impl CliError {
    /// The exit code: 2 for bad input, 1 for a failure while working.
    pub fn exit_code(&self) -> u8 {
        if crate::error::is_bad_input(&self.0) {
            2
        } else {
            1
        }
    }
}

impl std::fmt::Display for CliError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "{:#}", self.0)
    }
}

/// `--task`: the two tasks, as the command line spells them.
#[derive(clap::ValueEnum, Clone, Copy, Debug, PartialEq, Eq)]
pub enum TaskArg {
    /// Find an object of the target category and stop near it.
    Objectnav,
    /// Get as far from the start as possible.
    Fleenav,
}

impl From<TaskArg> for crate::task::TaskKind {
    fn from(t: TaskArg) -> Self {
        match t {
            TaskArg::Objectnav => crate::task::TaskKind::ObjectNav,
            TaskArg::Fleenav => crate::task::TaskKind::FleeNav,
        }
    }
}

/// `--action-mode`: how actions are carried out, as the command line (and the Python
/// package's `action_mode`) spells them.
#[derive(clap::ValueEnum, Clone, Copy, Debug, PartialEq, Eq, Default)]
pub enum ActionModeArg {
    /// Closed-loop controllers on the robot's actuators in MuJoCo (the default).
    #[default]
    #[value(alias = "dynamic")]
    Physics,
    /// AI2-THOR semantics: teleport with a swept collision check; a blocked move fails in
    /// place.
    Kinematic,
}

impl From<ActionModeArg> for crate::task::action::Mode {
    fn from(m: ActionModeArg) -> Self {
        match m {
            ActionModeArg::Physics => crate::task::action::Mode::Dynamic,
            ActionModeArg::Kinematic => crate::task::action::Mode::Kinematic,
        }
    }
}

/// Bad input described in words (exit code 2).
pub fn bad(msg: impl Into<String>) -> CliError {
    CliError(anyhow::Error::new(BadInput(msg.into())))
}

#[derive(Parser, Debug)]
#[command(
    name = "promptnav",
    version,
    about = "Promptable Behaviors benchmark: procedural houses, MuJoCo simulation, EGL rendering"
)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand, Debug)]
enum Command {
    /// Generate procedural houses: spec JSON, MJCF with the robot, top-down map, manifest.
    Generate(generate::Args),
    /// Render RGB, depth or segmentation frames from the robot camera.
    Render(render::Args),
    /// Print a readable summary of a house.
    Inspect(inspect::Args),
    /// Sample a fixed episode list from a folder of generated houses.
    Episodes(episodes::Args),
    /// Speed benchmarks (one flat JSON object).
    Bench(bench::Args),
    /// Infer reward weights from a person's input: comparisons, demonstrations, language;
    /// Table 3.
    Infer(infer::Args),
    /// Evaluate policies over episodes × weight configurations; tables, MORL metrics, plots.
    Eval(eval::EvalArgs),
    /// Merge shard outputs of one evaluation into its tables.
    Merge(eval::MergeArgs),
    /// Roll out one agent with one weight vector; per-episode records.
    Rollout(eval::RolloutArgs),
    /// Build datasets for pretraining (labelled robot-camera frames).
    Dataset(dataset::Args),
    /// Train a weight-conditioned policy (or the fixed-weight baseline) with PPO.
    #[cfg(feature = "tch")]
    Train(train::Args),
    /// Compare training runs: learning curves on one PNG and each run's final means.
    #[cfg(feature = "tch")]
    Curves(train::CurvesArgs),
    /// Pretrain the visual trunk on a frames dataset's labels; saves it frozen (TorchScript).
    #[cfg(feature = "tch")]
    Pretrain(pretrain::Args),
}

/// How many times an idle OpenMP worker of libtorch spins before it sleeps, for the commands
/// that train (libgomp's `GOMP_SPINCOUNT`; its default is 300 000).
///
/// A PPO update runs many small operators, and a short spin keeps the workers awake between
/// them (without any spin, `OMP_WAIT_POLICY=PASSIVE`, updates took 1.4–7× as long). The
/// default spin also runs on through the rollout's env steps, on a core the env threads need:
/// one worker spun for a quarter of all training CPU. With this count, a 16-env fine-tune ran
/// 1.21× as fast (six alternating rounds, each won;
/// `results/throughput-vs-a2a13d4.md#a-shorter-openmp-spin-for-the-commands-that-train`).
/// The count changes no number a run computes.
pub const TRAINING_OMP_SPIN_COUNT: &str = "20000";

/// The environment variable of [`TRAINING_OMP_SPIN_COUNT`].
pub const OMP_SPIN_VAR: &str = "GOMP_SPINCOUNT";

/// Whether the binary is to run again with [`TRAINING_OMP_SPIN_COUNT`]: a command that trains
/// (`trains`), and neither the spin count nor `OMP_WAIT_POLICY` set by someone.
fn needs_omp_spin(
    trains: bool,
    spin: Option<&std::ffi::OsStr>,
    policy: Option<&std::ffi::OsStr>,
) -> bool {
    trains && spin.is_none() && policy.is_none()
}

/// libgomp reads its spin count once, when it is loaded, before `main` runs; so a command that
/// trains runs the binary again with the spin count set (same arguments, same process id:
/// `exec`). Returns where it did not, or could not.
fn respawn_with_training_omp_spin(trains: bool) {
    use std::os::unix::process::CommandExt;
    let (spin, policy) = (
        std::env::var_os(OMP_SPIN_VAR),
        std::env::var_os("OMP_WAIT_POLICY"),
    );
    if !needs_omp_spin(trains, spin.as_deref(), policy.as_deref()) {
        return;
    }
    let Ok(exe) = std::env::current_exe() else {
        return;
    };
    let mut args = std::env::args_os();
    let mut cmd = std::process::Command::new(exe);
    if let Some(arg0) = args.next() {
        cmd.arg0(arg0);
    }
    // `exec` returns only if it failed; the command then runs with libgomp's default spin
    let e = cmd
        .args(args)
        .env(OMP_SPIN_VAR, TRAINING_OMP_SPIN_COUNT)
        .exec();
    eprintln!(
        "promptnav: note: could not restart with {OMP_SPIN_VAR}={TRAINING_OMP_SPIN_COUNT} ({e})"
    );
}

/// Runs the command line and returns the process exit code.
pub fn main() -> ExitCode {
    crate::render::camera::rasterise_on_rendering_thread();
    let cli = Cli::parse();
    let trains = matches!(cli.command, Command::Bench(_));
    #[cfg(feature = "tch")]
    let trains = trains || matches!(cli.command, Command::Train(_) | Command::Pretrain(_));
    respawn_with_training_omp_spin(trains);
    let result = match cli.command {
        Command::Generate(a) => generate::run(a),
        Command::Render(a) => render::run(a),
        Command::Inspect(a) => inspect::run(a),
        Command::Infer(a) => infer::run(a),
        Command::Episodes(a) => episodes::run(a),
        Command::Bench(a) => bench::run(a),
        Command::Eval(a) => eval::eval(a),
        Command::Merge(a) => eval::merge(a),
        Command::Rollout(a) => eval::rollout(a),
        Command::Dataset(a) => dataset::run(a),
        #[cfg(feature = "tch")]
        Command::Train(a) => train::run(a),
        #[cfg(feature = "tch")]
        Command::Pretrain(a) => pretrain::run(a),
        #[cfg(feature = "tch")]
        Command::Curves(a) => train::curves(a),
    };
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("promptnav: error: {e}");
            ExitCode::from(e.exit_code())
        }
    }
}

/// A comma-separated weight vector given to flag `flag`, in `task`'s objective order,
/// normalised.
///
/// # Errors
/// Bad input: not numbers, or not a valid weight vector for the task.
pub fn parse_weights(
    flag: &str,
    text: &str,
    task: crate::task::TaskKind,
) -> Result<crate::task::Weights> {
    let v: std::result::Result<Vec<f64>, _> =
        text.split(',').map(|x| x.trim().parse::<f64>()).collect();
    let v = v.map_err(|_| {
        bad(format!(
            "{flag} '{text}' is not a comma-separated list of numbers"
        ))
    })?;
    Ok(crate::task::Weights::new(task, &v).classify_with(|| flag.to_string())?)
}

/// A progress bar on stderr (hidden with `quiet`).
pub fn progress(len: u64, quiet: bool, what: &str) -> indicatif::ProgressBar {
    if quiet {
        return indicatif::ProgressBar::hidden();
    }
    let pb = indicatif::ProgressBar::new(len);
    pb.set_style(
        indicatif::ProgressStyle::with_template(
            "{msg:>10} [{bar:40}] {pos}/{len} {per_sec} eta {eta}",
        )
        .expect("valid template")
        .progress_chars("=> "),
    );
    pb.set_message(what.to_string());
    pb
}

#[cfg(test)]
mod tests {
    use super::{needs_omp_spin, Cli, TaskArg};
    use clap::CommandFactory;
    use clap::Parser;

    #[test]
    fn only_commands_that_train_restart_for_the_omp_spin_and_only_where_nobody_set_one() {
        assert!(needs_omp_spin(true, None, None));
        assert!(!needs_omp_spin(false, None, None));
        assert!(!needs_omp_spin(true, Some("300000".as_ref()), None));
        assert!(!needs_omp_spin(true, None, Some("PASSIVE".as_ref())));
    }

    /// Every `--episodes` flag (`eval`, `rollout`, `train`, `infer …`), which takes a file or
    /// a built-in split, lists every built-in split in its help, so the help cannot fall
    /// behind `assets/splits.toml`.
    #[test]
    fn every_episodes_flag_lists_the_builtin_splits() {
        fn walk(cmd: &clap::Command, path: &str, found: &mut Vec<(String, String)>) {
            for arg in cmd.get_arguments() {
                if arg.get_id() == "episodes" {
                    let help = arg.get_help().map(|h| h.to_string()).unwrap_or_default();
                    found.push((path.to_string(), help));
                }
            }
            for sub in cmd.get_subcommands() {
                walk(sub, &format!("{path} {}", sub.get_name()), found);
            }
        }
        let mut found = Vec::new();
        walk(&Cli::command(), "promptnav", &mut found);
        assert!(found.len() >= 4, "{found:?}");
        for (cmd, help) in &found {
            for name in crate::task::splits::builtin().keys() {
                assert!(
                    help.contains(name.as_str()),
                    "{cmd} --episodes: {name} missing in {help:?}"
                );
            }
            assert!(
                help.contains("@"),
                "{cmd} --episodes: no NAME@VERSION in {help:?}"
            );
        }
    }

    #[test]
    fn generate_split_offers_the_three_asset_splits() {
        let cli = Cli::command();
        let generate = cli.find_subcommand("generate").unwrap();
        let split = generate
            .get_arguments()
            .find(|a| a.get_id() == "split")
            .unwrap();
        let values: Vec<String> = split
            .get_possible_values()
            .iter()
            .map(|v| v.get_name().to_string())
            .collect();
        assert_eq!(values, ["train", "val", "test"]);
    }

    /// The closed-set choices clap offers for flag `id` of every (sub)command that has it.
    fn choices(cmd: &clap::Command, id: &str, out: &mut Vec<(String, Vec<String>)>) {
        for a in cmd.get_arguments().filter(|a| a.get_id() == id) {
            let values = a
                .get_possible_values()
                .iter()
                .map(|v| v.get_name().to_string())
                .collect();
            out.push((cmd.get_name().to_string(), values));
        }
        for sub in cmd.get_subcommands() {
            choices(sub, id, out);
        }
    }

    #[test]
    fn every_task_flag_offers_the_two_tasks_and_they_parse_to_the_task_kinds() {
        let mut found = Vec::new();
        choices(&Cli::command(), "task", &mut found);
        assert!(found.len() >= 7, "{found:?}");
        for (cmd, values) in &found {
            assert_eq!(values, &["objectnav", "fleenav"], "{cmd}");
        }
        for (arg, kind) in [
            (TaskArg::Objectnav, crate::task::TaskKind::ObjectNav),
            (TaskArg::Fleenav, crate::task::TaskKind::FleeNav),
        ] {
            assert_eq!(crate::task::TaskKind::from(arg), kind);
            let name = clap::ValueEnum::to_possible_value(&arg).unwrap();
            assert_eq!(crate::task::TaskKind::parse(name.get_name()).unwrap(), kind);
        }
    }

    #[test]
    fn the_layout_flag_offers_the_families_as_house_specs_spell_them() {
        use crate::house::LayoutFamily;
        let mut found = Vec::new();
        choices(&Cli::command(), "layout", &mut found);
        assert_eq!(found.len(), 1);
        assert_eq!(found[0].1, ["procthor", "robothor-like"]);
        for f in [LayoutFamily::Procthor, LayoutFamily::RobothorLike] {
            let name = clap::ValueEnum::to_possible_value(&f).unwrap();
            let json = serde_json::to_string(&f).unwrap();
            assert_eq!(json, format!("\"{}\"", name.get_name()));
        }
        let err =
            Cli::try_parse_from(["promptnav", "generate", "--layout", "castle", "--out", "x"])
                .unwrap_err();
        assert_eq!(err.exit_code(), 2);
        assert!(err.to_string().contains("robothor-like"), "{err}");
    }
}
