//! Simulated users: a ground-truth weight vector `w*` and a Bradley–Terry oracle that labels
//! pairs of trajectories from their sub-reward sums (imitation's `SyntheticGatherer`, made small).
//!
//! A user prefers trajectory `a` over `b` with probability
//! `P(a ≻ b) = (1 − ε)·σ(w*·(r_a/s − r_b/s) / T) + ε/2`, where `s` is a per-objective unit
//! (all ones = raw sub-rewards; the harness uses the standard deviations of a calibration pool,
//! so `w*` is stated in the same standardised units the estimators see), `T` the temperature and
//! `ε` the probability of a random answer. In [`LabelMode::Deterministic`] the user picks the
//! higher utility (the `T → 0` limit) and answers [`Preferred::Equal`] when the two utilities
//! differ by at most the tie tolerance ([`ties`], `docs/preferences.md#equal-answers`); a
//! random answer is A or B with equal odds. Sampled users never answer Equal (Bradley–Terry has
//! no tie outcome). Sampling always goes through an explicit, caller-seeded RNG. Group
//! preferences (Algorithm 1) are [`crate::prefs::group::group_preference`] over a
//! [`SimulatedLabeler`]'s pair labels.

use rand::Rng;
use serde::{Deserialize, Serialize};

use super::pairwise::Standardizer;
use super::simplex::{argmax, dirichlet, dot, on_truncated_simplex, sigmoid};
use super::{
    check_vector, require_positive, rollout_in_space, Labeler, PrefSpace, Preferred, PrefsError,
    RolloutSource,
};
use crate::task::{Objective, Weights};

/// How a simulated user turns a utility difference into a label.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum LabelMode {
    /// Sample the label from the Bradley–Terry probability.
    Sampled,
    /// Always the higher-utility trajectory, [`Preferred::Equal`] on a tie ([`ties`]).
    Deterministic,
}

/// Relative tie tolerance of deterministic users: utilities within this fraction of the larger
/// utility magnitude `Σ_i |w*_i r_i / s_i|` are equal (`docs/preferences.md#equal-answers`).
/// Rounding of a 500-step episode sum and of the weighted sum stays below 1e-13 of that
/// magnitude, and the smallest step of a discrete term (0.005 of safety, 0.01 of time) is above
/// 1e-5 of it for episode sums up to 10², so 1e-9 sits four orders of magnitude from both (path
/// efficiency is continuous, but no person sees a difference of a billionth of the utility).
pub const TIE_RELATIVE: f64 = 1e-9;

/// Absolute tie tolerance (utility units), for two trajectories whose utility terms are all
/// (nearly) zero, where the relative tolerance vanishes.
pub const TIE_ABSOLUTE: f64 = 1e-12;

/// Whether two utilities are a tie for a deterministic user: `|u_a − u_b| ≤` [`TIE_ABSOLUTE`]
/// `+` [`TIE_RELATIVE`] `· max(m_a, m_b)`, where `m` is the magnitude `Σ_i |w*_i r_i / s_i|` of
/// each utility's terms (the scale its rounding error grows with).
pub fn ties((u_a, m_a): (f64, f64), (u_b, m_b): (f64, f64)) -> bool {
    (u_a - u_b).abs() <= TIE_ABSOLUTE + TIE_RELATIVE * m_a.max(m_b)
}

/// A simulated person: ground-truth weights plus the Bradley–Terry answer model.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct SimulatedUser {
    space: PrefSpace,
    w_star: Vec<f64>,
    temperature: f64,
    mode: LabelMode,
    noise_prob: f64,
    scale: Vec<f64>,
}

impl SimulatedUser {
    /// A user with ground truth `w_star` (a point of `space`'s simplex), temperature 1, sampled
    /// labels, no random answers and raw sub-reward units.
    ///
    /// # Errors
    /// [`PrefsError::Dimension`] / [`PrefsError::NotFinite`] for a malformed vector and
    /// [`PrefsError::InvalidConfig`] if it is not on the simplex.
    pub fn new(space: PrefSpace, w_star: Vec<f64>) -> Result<Self, PrefsError> {
        check_vector("ground-truth weights", &w_star, space.k())?;
        if !on_truncated_simplex(&w_star, 0.0) {
            return Err(PrefsError::InvalidConfig {
                field: "w_star",
                value: w_star.iter().sum(),
                reason: "ground truth must be non-negative and sum to 1",
            });
        }
        Ok(SimulatedUser {
            space,
            scale: vec![1.0; space.k()],
            w_star,
            temperature: 1.0,
            mode: LabelMode::Sampled,
            noise_prob: 0.0,
        })
    }

    /// A prioritised configuration: weight `factor` on `objective`, 1 on the others of the
    /// space, normalised (the paper's 4× / 10× configurations; [`Weights::prioritized`]).
    ///
    /// # Errors
    /// [`PrefsError::InvalidConfig`] if the objective is not in the space or `factor` is not
    /// positive and finite.
    pub fn prioritized(
        space: PrefSpace,
        objective: Objective,
        factor: f64,
    ) -> Result<Self, PrefsError> {
        if !(space.objectives().contains(&objective) && factor.is_finite() && factor > 0.0) {
            return Err(PrefsError::InvalidConfig {
                field: "prioritized",
                value: factor,
                reason: "objective must belong to the space and factor be positive",
            });
        }
        // FleeNav3: the task vector [1, …, m, …] restricted to [TE, HE, S] and renormalised is
        // the three-objective prioritisation
        let full = Weights::prioritized(space.task(), objective, factor);
        SimulatedUser::new(space, space.from_weights(&full)?)
    }

    /// A "spiked" random ground truth: a Dirichlet sample with concentration `spike` on one
    /// main objective (chosen uniformly) and 1 on the others, so `E[w_main] = spike/(spike+K−1)`
    /// (`spike = 6`, K = 5 gives 0.6, the in-context rule's main weight) while the vector stays
    /// random. The ground-truth top objective is the sample's argmax, usually the main one.
    ///
    /// # Errors
    /// [`PrefsError::InvalidConfig`] if `spike` is not positive and finite.
    pub fn spiked<R: Rng + ?Sized>(
        space: PrefSpace,
        spike: f64,
        rng: &mut R,
    ) -> Result<Self, PrefsError> {
        require_positive("spike", spike)?;
        let k = space.k();
        let main = rng.random_range(0..k);
        let mut alpha = vec![1.0; k];
        alpha[main] = spike;
        SimulatedUser::new(space, dirichlet(&alpha, rng))
    }

    /// Sets the temperature `T > 0`.
    ///
    /// # Errors
    /// [`PrefsError::InvalidConfig`] if `T` is not positive and finite.
    pub fn with_temperature(mut self, temperature: f64) -> Result<Self, PrefsError> {
        require_positive("temperature", temperature)?;
        self.temperature = temperature;
        Ok(self)
    }

    /// Sets the label mode.
    pub fn with_mode(mut self, mode: LabelMode) -> Self {
        self.mode = mode;
        self
    }

    /// Sets the probability `ε ∈ [0, 1]` of answering at random.
    ///
    /// # Errors
    /// [`PrefsError::InvalidConfig`] outside `[0, 1]`.
    pub fn with_noise(mut self, noise_prob: f64) -> Result<Self, PrefsError> {
        if !(0.0..=1.0).contains(&noise_prob) {
            return Err(PrefsError::InvalidConfig {
                field: "noise_prob",
                value: noise_prob,
                reason: "must lie in [0, 1]",
            });
        }
        self.noise_prob = noise_prob;
        Ok(self)
    }

    /// Sets the per-objective units `s` (utility is `w*·(r/s)`).
    ///
    /// # Errors
    /// [`PrefsError::Dimension`] for a wrong length, [`PrefsError::InvalidConfig`] unless every
    /// unit is positive and finite.
    pub fn with_scale(mut self, scale: Vec<f64>) -> Result<Self, PrefsError> {
        check_vector("utility scale", &scale, self.space.k())?;
        if let Some(&bad) = scale.iter().find(|&&s| s <= 0.0) {
            return Err(PrefsError::InvalidConfig {
                field: "scale",
                value: bad,
                reason: "units must be positive",
            });
        }
        self.scale = scale;
        Ok(self)
    }

    /// The space the user's weights live in.
    pub fn space(&self) -> PrefSpace {
        self.space
    }

    /// The ground truth `w*`.
    pub fn w_star(&self) -> &[f64] {
        &self.w_star
    }

    /// Index of the ground truth's top objective.
    pub fn top_objective(&self) -> usize {
        argmax(&self.w_star)
    }

    /// Utility `w*·(r/s)` of a trajectory.
    ///
    /// # Errors
    /// [`PrefsError::Dimension`] / [`PrefsError::NotFinite`] for a malformed `r`.
    pub fn utility(&self, r: &[f64]) -> Result<f64, PrefsError> {
        self.utility_and_magnitude(r).map(|(u, _)| u)
    }

    /// Utility `w*·(r/s)` and the magnitude `Σ_i |w*_i r_i / s_i|` of its terms.
    fn utility_and_magnitude(&self, r: &[f64]) -> Result<(f64, f64), PrefsError> {
        check_vector("trajectory sub-rewards", r, self.space.k())?;
        let scaled: Vec<f64> = r.iter().zip(&self.scale).map(|(x, s)| x / s).collect();
        let magnitude: Vec<f64> = scaled.iter().map(|x| x.abs()).collect();
        Ok((dot(&self.w_star, &scaled), dot(&self.w_star, &magnitude)))
    }

    /// The probabilities of the answers [`Preferred::A`], [`Preferred::B`] and
    /// [`Preferred::Equal`], in that order, under the user's model: Bradley–Terry (never
    /// Equal) when sampled; when deterministic 1 for the better trajectory, or for Equal on a
    /// tie ([`ties`]); then mixed with a random A-or-B answer of probability `ε`.
    ///
    /// # Errors
    /// As [`SimulatedUser::utility`].
    pub fn answer_probs(&self, a: &[f64], b: &[f64]) -> Result<[(Preferred, f64); 3], PrefsError> {
        let (ua, ub) = (
            self.utility_and_magnitude(a)?,
            self.utility_and_magnitude(b)?,
        );
        let d = ua.0 - ub.0;
        let (p_a, p_equal) = match self.mode {
            LabelMode::Sampled => (sigmoid(d / self.temperature), 0.0),
            LabelMode::Deterministic if ties(ua, ub) => (0.0, 1.0),
            LabelMode::Deterministic => (if d > 0.0 { 1.0 } else { 0.0 }, 0.0),
        };
        let keep = 1.0 - self.noise_prob;
        let random = 0.5 * self.noise_prob;
        Ok([
            (Preferred::A, keep * p_a + random),
            (Preferred::B, keep * (1.0 - p_a - p_equal) + random),
            (Preferred::Equal, keep * p_equal),
        ])
    }

    /// One label, drawn with `rng` (no draw when one answer is certain).
    ///
    /// # Errors
    /// As [`SimulatedUser::utility`].
    pub fn label<R: Rng + ?Sized>(
        &self,
        a: &[f64],
        b: &[f64],
        rng: &mut R,
    ) -> Result<Preferred, PrefsError> {
        let probs = self.answer_probs(a, b)?;
        if let Some(&(certain, _)) = probs.iter().find(|(_, p)| *p >= 1.0) {
            return Ok(certain);
        }
        let u = rng.random::<f64>();
        let mut below = 0.0;
        for (answer, p) in probs {
            below += p;
            if u < below {
                return Ok(answer);
            }
        }
        // rounding left the cumulative sum a hair under 1
        Ok(probs[1].0)
    }
}

/// A calibration pool: `n` rollouts of Dirichlet(1) weights of `space`, one per episode from
/// `first_episode` on, and their [`Standardizer`]. Its standard deviations are the natural
/// utility units for simulated users ([`SimulatedUser::with_scale`]): `w*` then weighs
/// objectives in the same standardised units the estimators fit in.
///
/// # Errors
/// Rollout and dimension errors; [`PrefsError::Empty`] for `n = 0`.
pub fn calibrate<R: Rng + ?Sized>(
    space: PrefSpace,
    source: &mut dyn RolloutSource,
    n: usize,
    first_episode: u64,
    rng: &mut R,
) -> Result<Standardizer, PrefsError> {
    let pool = (0..n as u64)
        .map(|i| {
            let w = source.prompts().draw(space.k(), rng);
            rollout_in_space(space, source, &w, first_episode + i)
        })
        .collect::<Result<Vec<_>, _>>()?;
    Standardizer::fit(pool.iter().map(|r| r.as_slice()))
}

/// A [`SimulatedUser`] with its own RNG, usable wherever a [`Labeler`] is expected.
#[derive(Debug)]
pub struct SimulatedLabeler<'a, R> {
    user: &'a SimulatedUser,
    rng: R,
}

impl<'a, R: Rng> SimulatedLabeler<'a, R> {
    /// Wraps a user and the RNG that draws its labels.
    pub fn new(user: &'a SimulatedUser, rng: R) -> Self {
        SimulatedLabeler { user, rng }
    }
}

impl<R: Rng> Labeler for SimulatedLabeler<'_, R> {
    fn prefer(&mut self, a: &[f64], b: &[f64]) -> Result<Preferred, PrefsError> {
        self.user.label(a, b, &mut self.rng)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::task::TaskKind;
    use rand::SeedableRng;
    use rand_chacha::ChaCha8Rng;

    const OBJ: PrefSpace = PrefSpace::Task(TaskKind::ObjectNav);

    #[test]
    fn prioritized_users_match_the_task_configurations() {
        let u = SimulatedUser::prioritized(OBJ, Objective::Safety, 10.0).unwrap();
        assert!((u.w_star()[3] - 10.0 / 14.0).abs() < 1e-12);
        assert_eq!(u.top_objective(), 3);
        let f = SimulatedUser::prioritized(PrefSpace::FleeNav3, Objective::Safety, 4.0).unwrap();
        let expect = [1.0 / 6.0, 1.0 / 6.0, 4.0 / 6.0];
        for (a, b) in f.w_star().iter().zip(expect) {
            assert!((a - b).abs() < 1e-12);
        }
        assert!(SimulatedUser::prioritized(PrefSpace::FleeNav3, Objective::Flee, 4.0).is_err());
        assert!(SimulatedUser::prioritized(OBJ, Objective::Safety, -1.0).is_err());
    }

    #[test]
    fn spiked_users_concentrate_on_a_main_objective() {
        let mut rng = ChaCha8Rng::seed_from_u64(11);
        let mut peak = 0.0;
        for _ in 0..2000 {
            let u = SimulatedUser::spiked(OBJ, 6.0, &mut rng).unwrap();
            assert!(on_truncated_simplex(u.w_star(), 0.0));
            peak += u.w_star()[u.top_objective()] / 2000.0;
        }
        // the main component has mean 0.6, and the argmax is at least as large
        assert!(peak > 0.6 && peak < 0.75, "{peak}");
        assert!(SimulatedUser::spiked(OBJ, 0.0, &mut rng).is_err());
    }

    #[test]
    fn sampled_labels_follow_bradley_terry() {
        let u = SimulatedUser::new(OBJ, vec![0.2; 5])
            .unwrap()
            .with_temperature(0.5)
            .unwrap();
        let a = [1.0, 0.0, 0.0, 0.0, 0.0];
        let b = [0.0; 5];
        // Δu = 0.2, T = 0.5 → σ(0.4), and never Equal
        let probs = u.answer_probs(&a, &b).unwrap();
        let p = probs[0].1;
        assert!((p - sigmoid(0.4)).abs() < 1e-12);
        assert!((probs[1].1 - sigmoid(-0.4)).abs() < 1e-12 && probs[2].1 == 0.0);
        assert_eq!(u.answer_probs(&b, &b).unwrap()[0].1, 0.5);
        let mut rng = ChaCha8Rng::seed_from_u64(5);
        let n = 20_000;
        let wins = (0..n)
            .filter(|_| u.label(&a, &b, &mut rng).unwrap() == Preferred::A)
            .count();
        assert!((wins as f64 / n as f64 - p).abs() < 0.015);
    }

    #[test]
    fn deterministic_noise_and_scale() {
        let u = SimulatedUser::new(OBJ, vec![0.0, 0.0, 0.0, 1.0, 0.0])
            .unwrap()
            .with_mode(LabelMode::Deterministic);
        let safe = [0.0, 0.0, 0.0, -1.0, 0.0];
        let risky = [5.0, 5.0, 5.0, -2.0, 5.0];
        let mut rng = ChaCha8Rng::seed_from_u64(0);
        for _ in 0..10 {
            assert_eq!(u.label(&safe, &risky, &mut rng).unwrap(), Preferred::A);
        }
        let noisy = u.clone().with_noise(1.0).unwrap();
        assert!((noisy.answer_probs(&safe, &risky).unwrap()[0].1 - 0.5).abs() < 1e-12);
        // a unit of 10 on safety shrinks the utility gap by 10
        let scaled = SimulatedUser::new(OBJ, vec![0.0, 0.0, 0.0, 1.0, 0.0])
            .unwrap()
            .with_scale(vec![1.0, 1.0, 1.0, 10.0, 1.0])
            .unwrap();
        assert!((scaled.utility(&safe).unwrap() + 0.1).abs() < 1e-12);
        assert!(u.clone().with_noise(1.5).is_err());
        assert!(u.clone().with_scale(vec![1.0; 4]).is_err());
        assert!(u.clone().with_scale(vec![0.0; 5]).is_err());
        assert!(u.utility(&[0.0; 4]).is_err());
    }

    #[test]
    fn deterministic_users_answer_equal_on_a_tie_and_the_better_one_beyond_it() {
        let u = SimulatedUser::new(OBJ, vec![0.2; 5])
            .unwrap()
            .with_mode(LabelMode::Deterministic)
            .with_scale(vec![0.7, 1.3, 2.0, 0.3, 1.1])
            .unwrap();
        let mut rng = ChaCha8Rng::seed_from_u64(0);
        // other trajectories with equal utility: the same sums permuted under uniform w* and
        // unit scale, and sums whose rounding differs
        let a = [3.0, -1.5, 12.25, -0.4, 7.0];
        assert_eq!(u.label(&a, &a, &mut rng).unwrap(), Preferred::Equal);
        let plain = SimulatedUser::new(OBJ, vec![0.2; 5])
            .unwrap()
            .with_mode(LabelMode::Deterministic);
        let perm = [7.0, 12.25, -0.4, 3.0, -1.5];
        assert_eq!(plain.label(&a, &perm, &mut rng).unwrap(), Preferred::Equal);
        let rounded = [0.1 + 0.2, 0.0, 0.0, 0.0, 0.0];
        let exact = [0.3, 0.0, 0.0, 0.0, 0.0];
        assert_ne!(rounded[0], exact[0]);
        assert_eq!(
            plain.label(&rounded, &exact, &mut rng).unwrap(),
            Preferred::Equal
        );
        assert_eq!(
            plain
                .label(&[0.0; 5], &[1e-14, 0.0, 0.0, 0.0, 0.0], &mut rng)
                .unwrap(),
            Preferred::Equal
        );
        // beyond the tolerance the better one wins, in either order
        let mut better = a;
        better[2] += 1e-6 * 12.25;
        assert_eq!(u.label(&better, &a, &mut rng).unwrap(), Preferred::A);
        assert_eq!(u.label(&a, &better, &mut rng).unwrap(), Preferred::B);
        assert!(!ties((1.0, 1.0), (1.0 + 1e-8, 1.0 + 1e-8)));
        assert!(ties((1.0, 1.0), (1.0 + 1e-10, 1.0 + 1e-10)));
        // a noisy user answers a tie at random half the time, A and B alike
        let noisy = plain.clone().with_noise(0.5).unwrap();
        let probs = noisy.answer_probs(&a, &perm).unwrap();
        assert_eq!(probs.map(|(_, p)| p), [0.25, 0.25, 0.5]);
        let n = 20_000;
        let equal = (0..n)
            .filter(|_| noisy.label(&a, &perm, &mut rng).unwrap() == Preferred::Equal)
            .count();
        assert!((equal as f64 / n as f64 - 0.5).abs() < 0.015, "{equal}");
    }

    #[test]
    fn invalid_ground_truth_is_rejected() {
        assert!(SimulatedUser::new(OBJ, vec![0.5; 5]).is_err());
        assert!(SimulatedUser::new(OBJ, vec![0.25; 4]).is_err());
        assert!(SimulatedUser::new(OBJ, vec![1.2, -0.2, 0.0, 0.0, 0.0]).is_err());
    }

    #[test]
    fn labeler_is_deterministic_for_a_seed() {
        let u = SimulatedUser::new(OBJ, vec![0.6, 0.1, 0.1, 0.1, 0.1]).unwrap();
        let pairs: Vec<([f64; 5], [f64; 5])> = (0..50)
            .map(|i| {
                let x = i as f64 * 0.1;
                ([x, 0.0, 1.0, 0.0, 0.0], [1.0, x, 0.0, 0.0, 0.5])
            })
            .collect();
        let run = |seed| {
            let mut l = SimulatedLabeler::new(&u, ChaCha8Rng::seed_from_u64(seed));
            pairs
                .iter()
                .map(|(a, b)| l.prefer(a, b).unwrap())
                .collect::<Vec<_>>()
        };
        assert_eq!(run(9), run(9));
        assert_ne!(run(9), run(10));
    }
}
