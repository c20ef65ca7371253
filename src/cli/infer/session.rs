//! `infer pairwise | group | demo`: the flags of one session turned into a
//! [`SessionConfig`] and a front end (the terminal or the local page), then
//! [`crate::eval::infer::run`], which owns the session, its files and its resume rules.

use super::ask::Terminal;
use super::web::WebFrontend;
use super::{SessionArgs, Ui};
use crate::cli::bad;
use crate::error::ClassifyExt;
use crate::eval::infer::{self, Frontend, Method, SessionConfig, SimulatedUserConfig};
use crate::prefs::simulate::LabelMode;
use crate::task::TaskKind;

/// The three session commands.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(in crate::cli) enum Command {
    /// `infer pairwise`.
    Pairwise,
    /// `infer group`.
    Group,
    /// `infer demo`.
    Demo,
}

/// Runs one session (module docs).
pub(in crate::cli) fn run(command: Command, a: SessionArgs) -> crate::cli::Result<()> {
    // validate the arguments before any work
    let task = TaskKind::from(a.task);
    let method = match command {
        Command::Pairwise => Method::Pairwise,
        Command::Group => Method::Group(a.selection.into()),
        Command::Demo => Method::Demo,
    };
    let m = match command {
        Command::Pairwise => match a.m {
            None | Some(1) => 1,
            Some(m) => {
                return Err(bad(format!(
                    "--m {m}: pairwise comparison shows one pair per query (M = 1)"
                )))
            }
        },
        Command::Group => a.m.unwrap_or(5),
        Command::Demo => a.m.unwrap_or(16),
    };
    if a.n == 0 || m == 0 {
        return Err(bad("--n and --m must be at least 1"));
    }
    if !(0.5..=1.0).contains(&a.alpha) {
        return Err(bad(format!("--alpha {} is not in [0.5, 1]", a.alpha)));
    }
    let user = a
        .simulate
        .as_deref()
        .map(|s| -> crate::cli::Result<SimulatedUserConfig> {
            Ok(SimulatedUserConfig {
                weights: crate::cli::parse_weights("--simulate", s, task)?,
                temperature: a.temperature,
                mode: if a.deterministic {
                    LabelMode::Deterministic
                } else {
                    LabelMode::Sampled
                },
                calibration: a.calibration,
            })
        })
        .transpose()?;
    let rollouts = super::policy_rollouts(
        &a.policy,
        task,
        &a.episodes,
        &a.houses,
        &a.size,
        a.seed,
        &a.out,
    )?;
    let cfg = SessionConfig {
        method,
        n: a.n,
        m,
        alpha: a.alpha,
        seed: a.seed,
        episodes: a.episodes.display().to_string(),
        user,
        clip_size: a.clip_size,
        out: a.out.clone(),
    };

    // who answers: a simulated user needs no page; a demonstration session opens its page
    // only when a demonstration is missing
    let mut frontend: Box<dyn Frontend> = match a.ui {
        Ui::Web if cfg.user.is_none() => {
            let mut web = WebFrontend::new(a.port, a.quiet);
            if method != Method::Demo {
                let url = web.open()?;
                eprintln!("open {url} in a browser to answer");
            }
            Box::new(web)
        }
        _ => Box::new(Terminal::new(a.out.join("demo-frame.png"), a.quiet)),
    };
    let outcome = infer::run(&cfg, rollouts, frontend.as_mut()).classify()?;
    if !a.quiet {
        eprintln!(
            "{} rollouts simulated this run; result in {}",
            outcome.played,
            outcome.result_path.display()
        );
    }
    super::print_weights(&outcome.weights)
}
