//! The distribution of training prompts ([`PromptMix`], TOML table `[prompts]`): which
//! reward-weight vector each training episode gets (`docs/policy-and-training.md#prompt-mixture`).
//!
//! Without the table every episode samples Dirichlet(1), the paper's choice. Over five
//! objectives Dirichlet(1) almost never comes near the prompts that evaluation and `infer`
//! play (a ×10 vertex puts 10/14 ≈ 0.71 on one objective), so the mixture adds them: a share of
//! episodes draws Dirichlet(α), a share plays the uniform vector, and a share per factor `m`
//! plays "prioritise objective k by m" (weight m on k, 1 elsewhere, normalised, as
//! `eval::configs` builds its ×4 and ×10 configurations) for an objective k drawn uniformly.

use super::config_error::ConfigError;
use crate::task::{TaskKind, Weights};
use rand::Rng;
use serde::{Deserialize, Serialize};

/// Which kind of prompt an episode drew ([`PromptMix::draw`]).
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum PromptKind {
    /// A Dirichlet(α) sample.
    Dirichlet,
    /// The uniform vector.
    Uniform,
    /// "Prioritise one objective by this factor".
    Prioritized(f64),
}

/// The mixture of training prompts (TOML table `[prompts]`; unknown fields are errors). The
/// shares (`dirichlet`, `uniform` and one per entry of `factors`) must be finite, non-negative
/// and sum to 1.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct PromptMix {
    /// The Dirichlet's concentration α, the same for every objective (1: uniform on the
    /// simplex; larger: nearer the uniform vector; smaller: nearer the vertices).
    pub alpha: f64,
    /// Share of episodes with a Dirichlet(α) prompt.
    pub dirichlet: f64,
    /// Share of episodes with the uniform prompt.
    pub uniform: f64,
    /// Prioritisation factors (each > 1), e.g. `[4, 10, 30]`.
    pub factors: Vec<f64>,
    /// Share of episodes for each factor, in `factors`' order.
    pub factor_shares: Vec<f64>,
}

impl Default for PromptMix {
    fn default() -> Self {
        PromptMix {
            alpha: 1.0,
            dirichlet: 1.0,
            uniform: 0.0,
            factors: Vec::new(),
            factor_shares: Vec::new(),
        }
    }
}

/// How far the shares' sum may lie from 1 (rounding in a hand-written TOML file).
const SUM_TOLERANCE: f64 = 1e-6;

impl PromptMix {
    /// Checks every field.
    ///
    /// # Errors
    /// [`ConfigError::OutOfRange`] naming the first bad field (`prompts.…`).
    pub fn validate(&self) -> Result<(), ConfigError> {
        let bad = ConfigError::out_of_range;
        if !(self.alpha.is_finite() && self.alpha > 0.0) {
            return bad(
                "prompts.alpha",
                self.alpha.to_string(),
                "must be positive and finite",
            );
        }
        for (field, v) in [
            ("prompts.dirichlet", self.dirichlet),
            ("prompts.uniform", self.uniform),
        ] {
            if !(v.is_finite() && v >= 0.0) {
                return bad(field, v.to_string(), "a share must be finite and ≥ 0");
            }
        }
        if self.factors.len() != self.factor_shares.len() {
            return bad(
                "prompts.factor_shares",
                format!("{:?}", self.factor_shares),
                &format!(
                    "needs one share per factor ({} factors)",
                    self.factors.len()
                ),
            );
        }
        if let Some(f) = self.factors.iter().find(|f| !(f.is_finite() && **f > 1.0)) {
            return bad(
                "prompts.factors",
                f.to_string(),
                "a prioritisation factor must be finite and > 1",
            );
        }
        if let Some(s) = self
            .factor_shares
            .iter()
            .find(|s| !(s.is_finite() && **s >= 0.0))
        {
            return bad(
                "prompts.factor_shares",
                s.to_string(),
                "a share must be finite and ≥ 0",
            );
        }
        let sum = self.dirichlet + self.uniform + self.factor_shares.iter().sum::<f64>();
        if (sum - 1.0).abs() > SUM_TOLERANCE {
            return bad(
                "prompts",
                format!(
                    "dirichlet {} + uniform {} + factor_shares {:?} = {sum}",
                    self.dirichlet, self.uniform, self.factor_shares
                ),
                "the shares must sum to 1",
            );
        }
        Ok(())
    }

    /// The kinds of prompt with their shares, in draw order.
    fn kinds(&self) -> impl Iterator<Item = (PromptKind, f64)> + '_ {
        [
            (PromptKind::Dirichlet, self.dirichlet),
            (PromptKind::Uniform, self.uniform),
        ]
        .into_iter()
        .chain(
            self.factors
                .iter()
                .zip(&self.factor_shares)
                .map(|(&f, &s)| (PromptKind::Prioritized(f), s)),
        )
    }

    /// Draws one episode's prompt from `rng`: the kind first (one uniform draw against the
    /// cumulative shares), then a Dirichlet sample or the prioritised objective.
    pub fn draw<R: Rng + ?Sized>(&self, task: TaskKind, rng: &mut R) -> (PromptKind, Weights) {
        let u: f64 = rng.random();
        let mut acc = 0.0;
        let mut chosen = PromptKind::Dirichlet;
        for (kind, share) in self.kinds() {
            // a kind with no share is never drawn, even where rounding leaves u past the sum
            if share > 0.0 {
                chosen = kind;
                acc += share;
                if u < acc {
                    break;
                }
            }
        }
        let weights = match chosen {
            PromptKind::Dirichlet => {
                let w = crate::stats::dirichlet(&vec![self.alpha; task.k()], rng);
                Weights::new(task, &w).expect("a Dirichlet sample is on the simplex")
            }
            PromptKind::Uniform => Weights::uniform(task),
            PromptKind::Prioritized(factor) => {
                let objectives = task.objectives();
                let k = rng.random_range(0..objectives.len());
                Weights::prioritized(task, objectives[k], factor)
            }
        };
        (chosen, weights)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::seeding;

    fn mix() -> PromptMix {
        PromptMix {
            alpha: 1.0,
            dirichlet: 0.4,
            uniform: 0.1,
            factors: vec![4.0, 10.0, 30.0],
            factor_shares: vec![0.1, 0.3, 0.1],
        }
    }

    #[test]
    fn the_empirical_shares_match_the_config() {
        let m = mix();
        m.validate().unwrap();
        let task = TaskKind::ObjectNav;
        let mut rng = seeding::rng(3, "prompts-test", 0);
        let n = 20_000;
        let mut counts = [0usize; 5];
        let mut per_objective = [0usize; 5];
        for _ in 0..n {
            let (kind, w) = m.draw(task, &mut rng);
            let slot = match kind {
                PromptKind::Dirichlet => 0,
                PromptKind::Uniform => 1,
                PromptKind::Prioritized(f) => {
                    // the prompt is the one evaluation plays: weight f on one objective, 1
                    // elsewhere, normalised
                    let top = w.argmax();
                    per_objective[top] += 1;
                    let base = 1.0 / (f + 4.0);
                    for (i, &x) in w.as_slice().iter().enumerate() {
                        let want = if i == top { f * base } else { base };
                        assert!((x - want).abs() < 1e-12, "{w:?} for x{f}");
                    }
                    match f {
                        4.0 => 2,
                        10.0 => 3,
                        _ => 4,
                    }
                }
            };
            if kind == PromptKind::Uniform {
                assert!(w.as_slice().iter().all(|&x| (x - 0.2).abs() < 1e-12));
            }
            counts[slot] += 1;
        }
        let want = [0.4, 0.1, 0.1, 0.3, 0.1];
        for (c, w) in counts.iter().zip(want) {
            // four standard deviations of a binomial share at n = 20 000
            let sd = (w * (1.0 - w) / n as f64).sqrt();
            let got = *c as f64 / n as f64;
            assert!((got - w).abs() < 4.0 * sd, "share {got} against {w}");
        }
        // the prioritised objective is uniform over the five
        let prioritized: usize = per_objective.iter().sum();
        for c in per_objective {
            let share = c as f64 / prioritized as f64;
            assert!((share - 0.2).abs() < 0.03, "objective share {share}");
        }
    }

    #[test]
    fn a_larger_alpha_draws_nearer_the_uniform_vector() {
        let spread = |alpha: f64| {
            let m = PromptMix {
                alpha,
                ..PromptMix::default()
            };
            let mut rng = seeding::rng(5, "prompts-alpha", 0);
            let n = 4000;
            let total: f64 = (0..n)
                .map(|_| {
                    let (kind, w) = m.draw(TaskKind::ObjectNav, &mut rng);
                    assert_eq!(kind, PromptKind::Dirichlet);
                    w.as_slice().iter().map(|x| (x - 0.2).powi(2)).sum::<f64>()
                })
                .sum();
            total / n as f64
        };
        // E‖w − u‖² = (1 − 1/K) / (Kα + 1) for a symmetric Dirichlet: 0.8/6 at α = 1, 0.8/51
        // at α = 10
        let (one, ten) = (spread(1.0), spread(10.0));
        assert!((one - 0.8 / 6.0).abs() < 0.01, "{one}");
        assert!((ten - 0.8 / 51.0).abs() < 0.002, "{ten}");
    }

    #[test]
    fn bad_mixtures_are_refused_naming_the_field() {
        let field = |m: PromptMix| match m.validate() {
            Err(ConfigError::OutOfRange { field, .. }) => field,
            other => panic!("{other:?}"),
        };
        let with = |f: &dyn Fn(&mut PromptMix)| {
            let mut m = mix();
            f(&mut m);
            m
        };
        assert_eq!(field(with(&|m| m.dirichlet = -0.1)), "prompts.dirichlet");
        assert_eq!(field(with(&|m| m.uniform = f64::NAN)), "prompts.uniform");
        assert_eq!(
            field(with(&|m| m.factor_shares[1] = f64::NAN)),
            "prompts.factor_shares"
        );
        assert_eq!(field(with(&|m| m.dirichlet = 0.5)), "prompts");
        assert_eq!(field(with(&|m| m.alpha = 0.0)), "prompts.alpha");
        assert_eq!(field(with(&|m| m.factors[0] = 1.0)), "prompts.factors");
        assert_eq!(
            field(with(&|m| {
                m.factor_shares.pop();
            })),
            "prompts.factor_shares"
        );
    }
}
