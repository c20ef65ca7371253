//! Named reward-weight configurations for evaluation runs
//! (`docs/metrics.md#weight-configurations`, `docs/decisions.md#evaluation-configurations`).
//!
//! "Prioritise objective i by factor m" means weight m on i and 1 on every other objective of
//! the task, normalised ([`Weights::prioritized`]); for FleeNav the flee objective keeps the base
//! weight (`docs/decisions.md#fleenav-objectives`). Sets:
//! - [`paper`]: uniform + each table objective ×10 (supplement Tables 1 and 2; ObjectNav 6
//!   configurations, FleeNav 4 with TE, HE and S prioritised).
//! - [`all`]: uniform + ×4 and ×10 per objective for ObjectNav (the 11 of Table 4), uniform +
//!   ×3 and ×10 for TE, HE and S for FleeNav (7).
//! - [`from_file`]: an explicit list of `{name, weights}` in JSON or TOML.
//! - [`dirichlet_sweep`]: seeded Dirichlet(1) samples for Pareto sweeps.

use std::path::{Path, PathBuf};

use serde::{Deserialize, Serialize};

use crate::task::{Objective, TaskKind, Weights};

/// One named weight configuration.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct WeightConfig {
    /// Name used in records and tables (`uniform`, `TE x10`, `dirichlet-007`).
    pub name: String,
    /// The weights fed to the policy.
    pub weights: Weights,
    /// The prioritised objective ([`priority_of`]); `None` for uniform weights and sweeps.
    pub prioritized: Option<Objective>,
}

impl WeightConfig {
    /// A configuration whose prioritised objective is read off the weights ([`priority_of`]).
    pub fn new(name: impl Into<String>, weights: Weights) -> Self {
        let prioritized = priority_of(&weights).map(|(o, _)| o);
        WeightConfig {
            name: name.into(),
            weights,
            prioritized,
        }
    }
}

/// The objectives the paper's tables show and prioritise, in the tables' column order:
/// ObjectNav TE, PE, HE, OE, S (not the weight order); FleeNav TE, HE, S (flee is never
/// prioritised, `docs/decisions.md#fleenav-objectives`).
pub fn table_objectives(task: TaskKind) -> &'static [Objective] {
    use Objective::*;
    match task {
        TaskKind::ObjectNav => &[
            TimeEfficiency,
            PathEfficiency,
            HouseExploration,
            ObjectExploration,
            Safety,
        ],
        TaskKind::FleeNav => &[TimeEfficiency, HouseExploration, Safety],
    }
}

/// The name of "prioritise `objective` by `factor`": `TE x10`.
pub fn prioritized_name(objective: Objective, factor: f64) -> String {
    format!("{} x{factor}", objective.short())
}

/// Reads the prioritised objective and factor off a weight vector: one entry strictly above
/// all others, which are equal (relative tolerance 1e-9) and positive. `None` otherwise
/// (uniform weights, Dirichlet samples, one-hot vectors).
pub fn priority_of(weights: &Weights) -> Option<(Objective, f64)> {
    let w = weights.as_slice();
    let top = weights.argmax();
    let rest: Vec<f64> = w
        .iter()
        .enumerate()
        .filter(|&(i, _)| i != top)
        .map(|(_, &v)| v)
        .collect();
    let base = *rest.first()?;
    let equal = rest.iter().all(|&v| (v - base).abs() <= 1e-9 * base.abs());
    if base <= 0.0 || !equal || w[top] <= base * (1.0 + 1e-9) {
        return None;
    }
    let objective = weights.task().objectives()[top];
    // factors are written by people: show 10 rather than 9.999999999999998
    let factor = (w[top] / base * 1e9).round() / 1e9;
    Some((objective, factor))
}

fn uniform_and(task: TaskKind, factors: &[f64]) -> Vec<WeightConfig> {
    let mut out = vec![WeightConfig::new("uniform", Weights::uniform(task))];
    for &o in table_objectives(task) {
        for &m in factors {
            out.push(WeightConfig::new(
                prioritized_name(o, m),
                Weights::prioritized(task, o, m),
            ));
        }
    }
    out
}

/// Uniform plus each table objective ×10, in table order (supplement Tables 1 and 2).
pub fn paper(task: TaskKind) -> Vec<WeightConfig> {
    uniform_and(task, &[10.0])
}

/// The factor of the paper's Pareto figures: ×4 for ObjectNav (its ProcTHOR figure), ×3 for
/// FleeNav.
fn figure_factor(task: TaskKind) -> f64 {
    match task {
        TaskKind::ObjectNav => 4.0,
        TaskKind::FleeNav => 3.0,
    }
}

/// Uniform plus each table objective at the factor of the paper's Pareto figures (ObjectNav ×4,
/// Fig. 1; FleeNav ×3, Fig. 2), in table order.
pub fn pareto(task: TaskKind) -> Vec<WeightConfig> {
    uniform_and(task, &[figure_factor(task)])
}

/// The factors of the built-in sets, ascending: the Pareto figures' (ObjectNav ×4, FleeNav ×3)
/// and the tables' ×10.
pub fn standard_factors(task: TaskKind) -> [f64; 2] {
    [figure_factor(task), 10.0]
}

/// Uniform plus ×4 and ×10 per objective (ObjectNav, the 11 of Table 4) or ×3 and ×10 for TE,
/// HE and S (FleeNav, 7), per `docs/decisions.md#evaluation-configurations`; grouped by objective
/// in table order.
pub fn all(task: TaskKind) -> Vec<WeightConfig> {
    uniform_and(task, &standard_factors(task))
}

/// `n` Dirichlet(1) weight vectors named `dirichlet-000`, ...; sample i comes from the stream
/// (`seed`, `eval/dirichlet_sweep`, i), so it does not depend on `n`.
pub fn dirichlet_sweep(task: TaskKind, n: usize, seed: u64) -> Vec<WeightConfig> {
    let width = n.saturating_sub(1).to_string().len().max(3);
    (0..n)
        .map(|i| {
            let mut rng = crate::seeding::rng(seed, "eval/dirichlet_sweep", i as u64);
            WeightConfig {
                name: format!("dirichlet-{i:0width$}"),
                weights: Weights::dirichlet(task, &mut rng),
                prioritized: None,
            }
        })
        .collect()
}

/// Why a configuration list was rejected.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum ConfigError {
    /// The file could not be read.
    #[error("{}: {error}", path.display())]
    Io {
        /// The file.
        path: PathBuf,
        /// The cause.
        error: std::io::Error,
    },
    /// The extension is neither `.json` nor `.toml`.
    #[error("{}: unknown configuration file format (expected .json or .toml)", path.display())]
    Format {
        /// The file.
        path: PathBuf,
    },
    /// The file is not valid JSON/TOML of the expected shape.
    #[error("{}: {reason}", path.display())]
    Parse {
        /// The file.
        path: PathBuf,
        /// The parser's message.
        reason: String,
    },
    /// One entry is invalid.
    #[error("{}: entry {index} ('{name}'): {reason}", path.display())]
    Entry {
        /// The file.
        path: PathBuf,
        /// 0-based index of the entry.
        index: usize,
        /// Its name.
        name: String,
        /// What is wrong, with the value.
        reason: String,
    },
    /// The file holds no entries.
    #[error("{}: no configurations", path.display())]
    Empty {
        /// The file.
        path: PathBuf,
    },
    /// Not `paper`, `pareto`, `all` or a file that exists.
    #[error(
        "unknown configuration set '{0}' (expected paper, pareto, all, or a .json/.toml file)"
    )]
    UnknownSet(String),
}

/// One entry of a configuration file.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct Entry {
    name: String,
    weights: Vec<f64>,
}

/// The TOML shape: `[[config]]` tables.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct TomlFile {
    config: Vec<Entry>,
}

/// Reads an explicit configuration list: JSON `[{"name": "...", "weights": [...]}, ...]` or
/// TOML `[[config]]` tables with `name` and `weights`. Weights must already be on the task's
/// simplex ([`Weights::on_simplex`]); names must be unique and non-empty.
///
/// # Errors
/// Unreadable file, unknown extension, parse error, no entries, or an entry with an empty or
/// repeated name or bad weights (wrong length, negative, NaN, not summing to 1): the error
/// names the file, the entry and the value.
pub fn from_file(task: TaskKind, path: &Path) -> Result<Vec<WeightConfig>, ConfigError> {
    let text = std::fs::read_to_string(path).map_err(|error| ConfigError::Io {
        path: path.to_path_buf(),
        error,
    })?;
    let parse = |reason: String| ConfigError::Parse {
        path: path.to_path_buf(),
        reason,
    };
    let entries: Vec<Entry> = match path.extension().and_then(|e| e.to_str()) {
        Some("json") => serde_json::from_str(&text).map_err(|e| parse(e.to_string()))?,
        Some("toml") => {
            toml::from_str::<TomlFile>(&text)
                .map_err(|e| parse(e.to_string()))?
                .config
        }
        _ => {
            return Err(ConfigError::Format {
                path: path.to_path_buf(),
            })
        }
    };
    if entries.is_empty() {
        return Err(ConfigError::Empty {
            path: path.to_path_buf(),
        });
    }
    let mut out: Vec<WeightConfig> = Vec::with_capacity(entries.len());
    for (index, e) in entries.into_iter().enumerate() {
        let entry_err = |reason: String| ConfigError::Entry {
            path: path.to_path_buf(),
            index,
            name: e.name.clone(),
            reason,
        };
        if e.name.trim().is_empty() {
            return Err(entry_err("empty name".into()));
        }
        if out.iter().any(|c| c.name == e.name) {
            return Err(entry_err("name used twice".into()));
        }
        let weights =
            Weights::on_simplex(task, &e.weights).map_err(|err| entry_err(err.to_string()))?;
        out.push(WeightConfig::new(e.name, weights));
    }
    Ok(out)
}

/// Resolves a configuration set named on a command line: `paper`, `pareto`, `all`, or a path to a
/// `.json`/`.toml` file ([`from_file`]).
///
/// # Errors
/// An unknown name that is not an existing file, or the errors of [`from_file`].
pub fn resolve(task: TaskKind, spec: &str) -> Result<Vec<WeightConfig>, ConfigError> {
    match spec {
        "paper" => Ok(paper(task)),
        "pareto" => Ok(pareto(task)),
        "all" => Ok(all(task)),
        file if Path::new(file).is_file() => from_file(task, Path::new(file)),
        other => Err(ConfigError::UnknownSet(other.to_string())),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn names(c: &[WeightConfig]) -> Vec<&str> {
        c.iter().map(|c| c.name.as_str()).collect()
    }

    #[test]
    fn paper_sets_match_the_supplement_tables() {
        let on = paper(TaskKind::ObjectNav);
        assert_eq!(
            names(&on),
            ["uniform", "TE x10", "PE x10", "HE x10", "OE x10", "S x10"]
        );
        assert_eq!(on[0].prioritized, None);
        assert_eq!(on[4].prioritized, Some(Objective::ObjectExploration));
        // 10× on OE: 10/14 at index 4 of the weight order [TE, PE, HE, S, OE]
        assert!((on[4].weights.as_slice()[4] - 10.0 / 14.0).abs() < 1e-12);
        let flee = paper(TaskKind::FleeNav);
        assert_eq!(names(&flee), ["uniform", "TE x10", "HE x10", "S x10"]);
        // flee keeps the base weight: [1, 10, 1, 1] / 13
        let w = flee[1].weights.as_slice();
        assert!((w[0] - 1.0 / 13.0).abs() < 1e-12 && (w[1] - 10.0 / 13.0).abs() < 1e-12);
    }

    #[test]
    fn all_sets_follow_r18() {
        let on = all(TaskKind::ObjectNav);
        assert_eq!(on.len(), 11);
        assert_eq!(names(&on)[..3], ["uniform", "TE x4", "TE x10"]);
        assert!((on[1].weights.as_slice()[0] - 0.5).abs() < 1e-12);
        let flee = all(TaskKind::FleeNav);
        assert_eq!(
            names(&flee),
            ["uniform", "TE x3", "TE x10", "HE x3", "HE x10", "S x3", "S x10"]
        );
        assert_eq!(flee[6].prioritized, Some(Objective::Safety));
    }

    #[test]
    fn pareto_sets_are_uniform_and_the_figure_factor() {
        let on = resolve(TaskKind::ObjectNav, "pareto").unwrap();
        assert_eq!(
            names(&on),
            ["uniform", "TE x4", "PE x4", "HE x4", "OE x4", "S x4"]
        );
        // ×4 on PE: 4/8 at index 1 of [TE, PE, HE, S, OE]
        assert!((on[2].weights.as_slice()[1] - 0.5).abs() < 1e-12);
        let flee = resolve(TaskKind::FleeNav, "pareto").unwrap();
        assert_eq!(names(&flee), ["uniform", "TE x3", "HE x3", "S x3"]);
        // flee keeps the base weight: [1, 1, 3, 1] / 6 for HE
        assert!((flee[2].weights.as_slice()[2] - 0.5).abs() < 1e-12);
        assert!((flee[2].weights.as_slice()[0] - 1.0 / 6.0).abs() < 1e-12);
    }

    #[test]
    fn priority_is_read_off_the_weights() {
        let t = TaskKind::ObjectNav;
        let w = Weights::prioritized(t, Objective::HouseExploration, 4.0);
        assert_eq!(priority_of(&w), Some((Objective::HouseExploration, 4.0)));
        assert_eq!(priority_of(&Weights::uniform(t)), None);
        let w = Weights::new(t, &[3.0, 2.0, 1.0, 1.0, 1.0]).unwrap();
        assert_eq!(priority_of(&w), None);
        let w = Weights::new(t, &[1.0, 0.0, 0.0, 0.0, 0.0]).unwrap();
        assert_eq!(priority_of(&w), None);
    }

    #[test]
    fn dirichlet_sweep_is_seeded_and_prefix_stable() {
        let a = dirichlet_sweep(TaskKind::ObjectNav, 5, 3);
        let b = dirichlet_sweep(TaskKind::ObjectNav, 8, 3);
        assert_eq!(a[..], b[..5]);
        assert_ne!(a, dirichlet_sweep(TaskKind::ObjectNav, 5, 4));
        assert_eq!(a[2].name, "dirichlet-002");
        assert!(a.iter().all(|c| c.prioritized.is_none()));
        assert_eq!(
            dirichlet_sweep(TaskKind::FleeNav, 1001, 0)[1000].name,
            "dirichlet-1000"
        );
    }

    #[test]
    fn files_in_json_and_toml_are_read_and_validated() {
        let dir = tempfile::tempdir().unwrap();
        let j = dir.path().join("c.json");
        std::fs::write(
            &j,
            r#"[{"name": "safe", "weights": [0.1, 0.1, 0.1, 0.6, 0.1]},
                {"name": "hurry", "weights": [0.6, 0.1, 0.1, 0.1, 0.1]}]"#,
        )
        .unwrap();
        let c = from_file(TaskKind::ObjectNav, &j).unwrap();
        assert_eq!(names(&c), ["safe", "hurry"]);
        assert_eq!(c[0].prioritized, Some(Objective::Safety));
        let t = dir.path().join("c.toml");
        std::fs::write(
            &t,
            "[[config]]\nname = \"even\"\nweights = [0.25, 0.25, 0.25, 0.25]\n",
        )
        .unwrap();
        let c = from_file(TaskKind::FleeNav, &t).unwrap();
        assert_eq!(c[0].weights, Weights::uniform(TaskKind::FleeNav));
        assert_eq!(resolve(TaskKind::FleeNav, t.to_str().unwrap()).unwrap(), c);
        assert_eq!(resolve(TaskKind::FleeNav, "paper").unwrap().len(), 4);
        assert!(matches!(
            resolve(TaskKind::FleeNav, "papers"),
            Err(ConfigError::UnknownSet(_))
        ));
    }

    #[test]
    fn bad_files_name_the_entry_and_value() {
        let dir = tempfile::tempdir().unwrap();
        let t = dir.path().join("bad.toml");
        let check = |body: &str, wants: &[&str]| {
            std::fs::write(&t, body).unwrap();
            let e = from_file(TaskKind::FleeNav, &t).unwrap_err().to_string();
            for w in wants {
                assert!(e.contains(w), "'{w}' not in: {e}");
            }
        };
        let ok = "[[config]]\nname = \"ok\"\nweights = [0.25, 0.25, 0.25, 0.25]\n";
        check(
            &format!("{ok}[[config]]\nname = \"neg\"\nweights = [0.5, 0.75, -0.25, 0.0]\n"),
            &["bad.toml", "entry 1", "'neg'", "-0.25", "negative"],
        );
        check(
            "[[config]]\nname = \"nan\"\nweights = [0.25, nan, 0.25, 0.25]\n",
            &["entry 0", "'nan'", "NaN"],
        );
        check(
            "[[config]]\nname = \"short\"\nweights = [0.5, 0.5]\n",
            &["'short'", "need 4 entries, got 2"],
        );
        check(
            "[[config]]\nname = \"off\"\nweights = [1, 1, 1, 1]\n",
            &["'off'", "sum to 4", "off the simplex"],
        );
        check(&format!("{ok}{ok}"), &["entry 1", "'ok'", "twice"]);
        check("[[config]]\nname = \"x\"\n", &["bad.toml", "weights"]);
        check("config = []\n", &["no configurations"]);
        let y = dir.path().join("c.yaml");
        std::fs::write(&y, "x").unwrap();
        assert!(matches!(
            from_file(TaskKind::FleeNav, &y),
            Err(ConfigError::Format { .. })
        ));
    }
}
