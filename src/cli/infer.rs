//! `promptnav infer`: turn a person's input into a weight vector for the frozen policy.
//! `infer language` works today (offline cue-based estimator, or any OpenAI-compatible
//! chat-completions endpoint); the trajectory-based modes arrive with the evaluation runner.

use super::bad;
use crate::prefs::language::{offline_estimate, LlmClient, LlmConfig, PromptVariant};
use crate::task::TaskKind;
use std::time::Duration;

/// Arguments of `infer`.
#[derive(clap::Args, Debug)]
pub struct Args {
    #[command(subcommand)]
    mode: Mode,
}

#[derive(clap::Subcommand, Debug)]
enum Mode {
    /// Weights from a sentence describing the user's situation.
    Language(LanguageArgs),
}

/// Arguments of `infer language`.
#[derive(clap::Args, Debug)]
struct LanguageArgs {
    /// objectnav or fleenav.
    #[arg(long, default_value = "objectnav")]
    task: String,
    /// Use the offline estimator (no network; the default when no --endpoint is given).
    #[arg(long)]
    offline: bool,
    /// Base URL of an OpenAI-compatible API (…/v1); `/chat/completions` is appended.
    #[arg(long)]
    endpoint: Option<String>,
    /// Model name for the endpoint.
    #[arg(long, default_value = "gpt-3.5-turbo")]
    model: String,
    /// Environment variable holding the API key ("" = send none).
    #[arg(long, default_value = "OPENAI_API_KEY")]
    api_key_env: String,
    /// Prompt variant: plain, icl, cot or icl-cot.
    #[arg(long, default_value = "cot")]
    variant: String,
    /// Request timeout in seconds.
    #[arg(long, default_value_t = 60)]
    timeout_s: u64,
    /// The sentence.
    sentence: String,
}

fn variant(s: &str) -> Option<PromptVariant> {
    match s {
        "plain" => Some(PromptVariant::Plain),
        "icl" => Some(PromptVariant::Icl),
        "cot" => Some(PromptVariant::Cot),
        "icl-cot" => Some(PromptVariant::IclCot),
        _ => None,
    }
}

/// Runs `infer`.
pub fn run(a: Args) -> anyhow::Result<()> {
    match a.mode {
        Mode::Language(l) => {
            let task = TaskKind::parse(&l.task).map_err(|e| bad(e.to_string()))?;
            if l.sentence.trim().is_empty() {
                return Err(bad("the sentence is empty"));
            }
            let weights = match (&l.endpoint, l.offline) {
                (Some(url), false) => {
                    let v = variant(&l.variant).ok_or_else(|| {
                        bad(format!(
                            "--variant '{}' is not plain, icl, cot or icl-cot",
                            l.variant
                        ))
                    })?;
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
            let rounded: Vec<f64> = weights
                .as_slice()
                .iter()
                .map(|w| (w * 1e4).round() / 1e4)
                .collect();
            println!("{}", serde_json::to_string(&rounded)?);
            Ok(())
        }
    }
}
