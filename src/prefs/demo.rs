//! Human demonstrations (`docs/decisions.md#demonstration-estimator`, our reconstruction: the
//! paper's estimator is defined only in the unavailable main text). A demonstration's `r(τ)`
//! is taken as preferred over each of `J` rollouts of the frozen policy in the same episode,
//! with weights from a Dirichlet(1) pool, and the weights are fitted exactly as for pairwise
//! comparisons
//! ([`crate::prefs::pairwise::fit`]: z-scoring over the demonstration and the rollouts,
//! Bradley–Terry MLE on the truncated simplex). Equivalently, `ŵ` is the weight vector under
//! which the demonstration's scalarised return most convincingly beats the policy's rollouts.

use rand::Rng;

use super::pairwise::{fit, Comparison, PairwiseConfig, PairwiseFit};
use super::{check_vector, rollout_in_space, PrefSpace, Preferred, PrefsError, RolloutSource};

/// Fits weights to one demonstration `demo` (sub-reward sums in the estimator's space) and the
/// policy rollouts it is preferred over (already rolled out).
///
/// # Errors
/// [`PrefsError::Empty`] without rollouts; dimension, finiteness and configuration errors as
/// [`crate::prefs::pairwise::fit`].
pub fn fit_demo(
    demo: &[f64],
    rollouts: &[Vec<f64>],
    cfg: &PairwiseConfig,
) -> Result<PairwiseFit, PrefsError> {
    if rollouts.is_empty() {
        return Err(PrefsError::Empty {
            what: "policy rollouts to compare the demonstration with",
        });
    }
    check_vector("demonstration sub-rewards", demo, demo.len())?;
    fit(&preferred_over(demo, rollouts.iter().cloned()), cfg)
}

/// The comparisons "`demo` ≻ each rollout".
fn preferred_over(demo: &[f64], rollouts: impl Iterator<Item = Vec<f64>>) -> Vec<Comparison> {
    rollouts
        .map(|b| Comparison {
            a: demo.to_vec(),
            b,
            preferred: Preferred::A,
        })
        .collect()
}

/// Rolls out `j` Dirichlet(1) weight vectors of `space` in the demonstration's `episode` and
/// fits with [`fit_demo`]. `demo` is the demonstration's sub-reward sums in `space`.
///
/// # Errors
/// Rollout errors and those of [`fit_demo`].
pub fn estimate<R: Rng + ?Sized>(
    space: PrefSpace,
    source: &mut dyn RolloutSource,
    demo: &[f64],
    episode: u64,
    j: usize,
    cfg: &PairwiseConfig,
    rng: &mut R,
) -> Result<PairwiseFit, PrefsError> {
    estimate_many(space, source, &[(demo.to_vec(), episode)], j, cfg, rng)
}

/// Several demonstrations `(sub-reward sums in space, episode)`: each is preferred over `j`
/// rollouts of Dirichlet(1) weights in its own episode, and all comparisons are fitted together
/// as in [`fit_demo`].
///
/// # Errors
/// [`PrefsError::Empty`] without demonstrations or with `j = 0`; rollout, dimension,
/// finiteness and configuration errors.
pub fn estimate_many<R: Rng + ?Sized>(
    space: PrefSpace,
    source: &mut dyn RolloutSource,
    demos: &[(Vec<f64>, u64)],
    j: usize,
    cfg: &PairwiseConfig,
    rng: &mut R,
) -> Result<PairwiseFit, PrefsError> {
    if j == 0 {
        return Err(PrefsError::Empty {
            what: "policy rollouts to compare the demonstration with",
        });
    }
    let mut comparisons = Vec::with_capacity(demos.len() * j);
    for (demo, episode) in demos {
        check_vector("demonstration sub-rewards", demo, space.k())?;
        let rollouts = (0..j)
            .map(|_| {
                let w = source.prompts().draw(space.k(), rng);
                rollout_in_space(space, source, &w, *episode)
            })
            .collect::<Result<Vec<_>, _>>()?;
        comparisons.extend(preferred_over(demo, rollouts.into_iter()));
    }
    if comparisons.is_empty() {
        return Err(PrefsError::Empty {
            what: "demonstrations",
        });
    }
    fit(&comparisons, cfg)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::prefs::simplex::{on_truncated_simplex, unique_argmax};
    use crate::prefs::synthetic::LinearBehaviour;
    use crate::task::{TaskKind, Weights};
    use rand::SeedableRng;
    use rand_chacha::ChaCha8Rng;

    #[test]
    fn a_prioritised_demonstration_reveals_its_objective() {
        let space = PrefSpace::Task(TaskKind::ObjectNav);
        let mut source = LinearBehaviour::new(TaskKind::ObjectNav, 9);
        let mut rng = ChaCha8Rng::seed_from_u64(9);
        for (i, &o) in TaskKind::ObjectNav.objectives().iter().enumerate() {
            // an idealised demonstrator: the policy itself prompted with the 10× configuration
            let episode = 50 + i as u64;
            let w = Weights::prioritized(TaskKind::ObjectNav, o, 10.0);
            let demo = source.rollout(&w, episode).unwrap();
            let f = estimate(
                space,
                &mut source,
                &demo,
                episode,
                16,
                &PairwiseConfig::default(),
                &mut rng,
            )
            .unwrap();
            assert!(on_truncated_simplex(&f.weights, 0.05));
            assert_eq!(unique_argmax(&f.weights), Some(i), "{o:?}: {:?}", f.weights);
        }
    }

    #[test]
    fn fleenav3_demonstration() {
        let space = PrefSpace::FleeNav3;
        let mut source = LinearBehaviour::new(TaskKind::FleeNav, 2);
        let mut rng = ChaCha8Rng::seed_from_u64(2);
        let w = space.to_weights(&[0.1, 0.1, 0.8]).unwrap();
        let demo = space.project(&source.rollout(&w, 4).unwrap()).unwrap();
        let f = estimate(
            space,
            &mut source,
            &demo,
            4,
            16,
            &PairwiseConfig::default(),
            &mut rng,
        )
        .unwrap();
        assert_eq!(f.weights.len(), 3);
        assert_eq!(unique_argmax(&f.weights), Some(2), "{:?}", f.weights);
    }

    #[test]
    fn needs_rollouts_of_the_right_size() {
        let cfg = PairwiseConfig::default();
        assert!(matches!(
            fit_demo(&[1.0; 5], &[], &cfg),
            Err(PrefsError::Empty { .. })
        ));
        assert!(matches!(
            fit_demo(&[1.0; 5], &[vec![0.0; 4]], &cfg),
            Err(PrefsError::Dimension { .. })
        ));
        assert!(fit_demo(&[f64::NAN; 5], &[vec![0.0; 5]], &cfg).is_err());
    }
}
