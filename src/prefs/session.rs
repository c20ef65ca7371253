//! Sessions of questions put to a person (or a simulated one): pairwise comparison and group
//! comparison (Algorithm 1), with every trajectory identified by the weights that prompted the
//! policy and the episode it ran in, so a front end can show it.
//!
//! A question goes to a [`Judge`]; the answer goes to an [`AnswerLog`] the moment it is given.
//! On a rerun the log already holds the earlier answers: the session draws the same queries
//! (the same seeded RNG, consumed in the same order, since answers never consume randomness),
//! checks that each logged answer was given about the same episode and weights (else
//! [`PrefsError::Replay`]), and uses it with its logged sub-reward sums, so only unanswered
//! questions are asked and the result equals that of an uninterrupted session.
//! [`crate::prefs::pairwise::collect`] and [`crate::prefs::group::run`] are these sessions with
//! a [`Labeler`] as judge and a [`MemoryLog`].
//!
//! A person may answer [`Answer::Equal`] ("no preference"): such a pair is left out of the
//! pairwise likelihood and counts for neither group in a group vote.

use std::collections::BTreeMap;

use rand::Rng;
use serde::{Deserialize, Serialize};

use super::group::{GroupConfig, GroupEstimator, GroupOutcome, GroupVote};
use super::pairwise::Comparison;
use super::{rollout_in_space, Labeler, PrefSpace, Preferred, PrefsError, RolloutSource};

/// A judge's answer to one question.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Answer {
    /// The first trajectory is preferred.
    A,
    /// The second trajectory is preferred.
    B,
    /// No preference.
    Equal,
}

impl From<Preferred> for Answer {
    fn from(p: Preferred) -> Self {
        match p {
            Preferred::A => Answer::A,
            Preferred::B => Answer::B,
        }
    }
}

impl Answer {
    /// The preference, `None` for [`Answer::Equal`].
    pub fn preferred(self) -> Option<Preferred> {
        match self {
            Answer::A => Some(Preferred::A),
            Answer::B => Some(Preferred::B),
            Answer::Equal => None,
        }
    }
}

/// One trajectory of a question.
#[derive(Debug, Clone, PartialEq)]
pub struct Shown {
    /// The weights (a point of the session's space) the policy was prompted with.
    pub weights: Vec<f64>,
    /// The episode index it ran in.
    pub episode: u64,
    /// Its sub-reward sums in the session's space.
    pub r: Vec<f64>,
}

/// One question: which of two trajectories of one episode is preferred.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Question<'a> {
    /// Query index (0-based).
    pub query: usize,
    /// Pair index within the query (0 for pairwise; `0..M` in a group query).
    pub pair: usize,
    /// Pairs in the query (1 for pairwise, `M` for a group query).
    pub pairs: usize,
    /// Queries in the session.
    pub queries: usize,
    /// The first trajectory (for a group query, the one from G1).
    pub a: &'a Shown,
    /// The second trajectory.
    pub b: &'a Shown,
}

/// Answers questions: a person through a front end, or a simulated user.
pub trait Judge {
    /// The answer to `q`.
    ///
    /// # Errors
    /// [`PrefsError::Labeler`] when no answer can be obtained (the person quit, input ended).
    fn judge(&mut self, q: &Question<'_>) -> Result<Answer, PrefsError>;
}

/// A [`Labeler`] as a judge: it sees only the two sub-reward vectors.
#[derive(Debug)]
pub struct LabelerJudge<'a, L: ?Sized>(pub &'a mut L);

impl<L: Labeler + ?Sized> Judge for LabelerJudge<'_, L> {
    fn judge(&mut self, q: &Question<'_>) -> Result<Answer, PrefsError> {
        self.0.prefer(&q.a.r, &q.b.r).map(Answer::from)
    }
}

/// One given answer, as logged (and stored in a labels file).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Label {
    /// Query index.
    pub query: usize,
    /// Pair index within the query.
    pub pair: usize,
    /// Episode index of both trajectories.
    pub episode: u64,
    /// Weights of the first trajectory.
    pub weights_a: Vec<f64>,
    /// Weights of the second trajectory.
    pub weights_b: Vec<f64>,
    /// Sub-reward sums of the first trajectory.
    pub r_a: Vec<f64>,
    /// Sub-reward sums of the second trajectory.
    pub r_b: Vec<f64>,
    /// The answer.
    pub answer: Answer,
}

/// Where answers are kept: earlier ones are looked up, new ones stored at once.
pub trait AnswerLog {
    /// The logged answer to question `(query, pair)`, if any.
    fn get(&self, query: usize, pair: usize) -> Option<&Label>;
    /// Stores a new answer (a file-backed log makes it durable before returning).
    ///
    /// # Errors
    /// [`PrefsError::Log`] when it cannot be stored.
    fn put(&mut self, label: Label) -> Result<(), PrefsError>;
}

/// An in-memory log.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct MemoryLog(pub BTreeMap<(usize, usize), Label>);

impl AnswerLog for MemoryLog {
    fn get(&self, query: usize, pair: usize) -> Option<&Label> {
        self.0.get(&(query, pair))
    }

    fn put(&mut self, label: Label) -> Result<(), PrefsError> {
        self.0.insert((label.query, label.pair), label);
        Ok(())
    }
}

/// Same weights up to JSON rounding.
fn same(a: &[f64], b: &[f64]) -> bool {
    a.len() == b.len() && a.iter().zip(b).all(|(x, y)| (x - y).abs() <= 1e-12)
}

/// One question of a session: the logged answer if there is one (checked against the query),
/// else the two rollouts, the judge's answer, logged. Returns the answer and both sub-reward
/// vectors.
#[allow(clippy::too_many_arguments)]
fn ask(
    space: PrefSpace,
    source: &mut dyn RolloutSource,
    judge: &mut dyn Judge,
    log: &mut dyn AnswerLog,
    (query, pair, pairs, queries): (usize, usize, usize, usize),
    episode: u64,
    wa: &[f64],
    wb: &[f64],
) -> Result<(Answer, Vec<f64>, Vec<f64>), PrefsError> {
    if let Some(l) = log.get(query, pair) {
        if l.episode != episode || !same(&l.weights_a, wa) || !same(&l.weights_b, wb) {
            return Err(PrefsError::Replay { query, pair });
        }
        return Ok((l.answer, l.r_a.clone(), l.r_b.clone()));
    }
    let a = Shown {
        weights: wa.to_vec(),
        episode,
        r: rollout_in_space(space, source, wa, episode)?,
    };
    let b = Shown {
        weights: wb.to_vec(),
        episode,
        r: rollout_in_space(space, source, wb, episode)?,
    };
    let answer = judge.judge(&Question {
        query,
        pair,
        pairs,
        queries,
        a: &a,
        b: &b,
    })?;
    log.put(Label {
        query,
        pair,
        episode,
        weights_a: a.weights,
        weights_b: b.weights,
        r_a: a.r.clone(),
        r_b: b.r.clone(),
        answer,
    })?;
    Ok((answer, a.r, b.r))
}

/// Pairwise comparison: `n` queries, each two Dirichlet(1) weight vectors of `space` drawn from
/// `rng` and rolled out in episode `first_episode + query`. Returns the comparisons with a
/// preference (answers "equal" are left out).
///
/// # Errors
/// Rollout, judge, log and replay errors.
pub fn pairwise<R: Rng + ?Sized>(
    space: PrefSpace,
    source: &mut dyn RolloutSource,
    judge: &mut dyn Judge,
    log: &mut dyn AnswerLog,
    n: usize,
    first_episode: u64,
    rng: &mut R,
) -> Result<Vec<Comparison>, PrefsError> {
    let mut out = Vec::with_capacity(n);
    for q in 0..n {
        let prompts = source.prompts();
        let (wa, wb) = (prompts.draw(space.k(), rng), prompts.draw(space.k(), rng));
        let episode = first_episode + q as u64;
        let at = (q, 0, 1, n);
        let (answer, a, b) = ask(space, source, judge, log, at, episode, &wa, &wb)?;
        if let Some(preferred) = answer.preferred() {
            out.push(Comparison { a, b, preferred });
        }
    }
    Ok(out)
}

/// Group comparison (Algorithm 1): per query the estimator's hyperplane and `M` weights from
/// each group, pair `j` of query `n` in episode `first_episode + n·M + j`, the vote of the
/// answers, then the constrained estimate. A contradictory vote is kept in the outcome's
/// warnings ([`crate::prefs::group::GroupWarning::Infeasible`]).
///
/// # Errors
/// Configuration, rollout, judge, log, replay and group-sampling errors.
pub fn group<R: Rng + ?Sized>(
    space: PrefSpace,
    source: &mut dyn RolloutSource,
    judge: &mut dyn Judge,
    log: &mut dyn AnswerLog,
    cfg: GroupConfig,
    first_episode: u64,
    rng: &mut R,
) -> Result<GroupOutcome, PrefsError> {
    let mut est = GroupEstimator::new(space.k(), cfg, rng)?;
    for n in 0..cfg.n_queries {
        let q = est.draw_query(source.prompts(), rng)?;
        let (mut g1, mut g2) = (0, 0);
        for (j, (w1, w2)) in q.g1.iter().zip(&q.g2).enumerate() {
            let episode = first_episode + (n * cfg.m + j) as u64;
            let at = (n, j, cfg.m, cfg.n_queries);
            match ask(space, source, judge, log, at, episode, w1, w2)?.0 {
                Answer::A => g1 += 1,
                Answer::B => g2 += 1,
                Answer::Equal => {}
            }
        }
        let vote = GroupVote::new(g1, g2, cfg.m, cfg.alpha);
        est.record(q.hyperplane, vote, rng)?;
    }
    Ok(est.estimate(rng))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::prefs::simulate::{LabelMode, SimulatedLabeler, SimulatedUser};
    use crate::prefs::synthetic::LinearBehaviour;
    use crate::task::TaskKind;
    use rand::SeedableRng;
    use rand_chacha::ChaCha8Rng;

    const OBJ: PrefSpace = PrefSpace::Task(TaskKind::ObjectNav);

    /// A judge that answers from a script and then gives up (a person closing the session).
    struct Scripted(Vec<Answer>, usize);

    impl Judge for Scripted {
        fn judge(&mut self, _q: &Question<'_>) -> Result<Answer, PrefsError> {
            let a = self.0.get(self.1).copied();
            self.1 += 1;
            a.ok_or_else(|| PrefsError::Labeler("no more answers".into()))
        }
    }

    fn user() -> SimulatedUser {
        SimulatedUser::new(OBJ, vec![0.05, 0.05, 0.05, 0.8, 0.05])
            .unwrap()
            .with_mode(LabelMode::Deterministic)
    }

    #[test]
    fn an_interrupted_pairwise_session_resumes_to_the_same_answers() {
        let u = user();
        let mut source = LinearBehaviour::new(TaskKind::ObjectNav, 4);
        // the uninterrupted session
        let mut lab = SimulatedLabeler::new(&u, ChaCha8Rng::seed_from_u64(1));
        let mut full = MemoryLog::default();
        let mut rng = ChaCha8Rng::seed_from_u64(7);
        let all = pairwise(
            OBJ,
            &mut source,
            &mut LabelerJudge(&mut lab),
            &mut full,
            6,
            0,
            &mut rng,
        )
        .unwrap();
        assert_eq!(all.len(), 6);
        let answers: Vec<Answer> = full.0.values().map(|l| l.answer).collect();
        // a person who answers three questions and quits: three labels are logged
        let mut log = MemoryLog::default();
        let mut judge = Scripted(answers[..3].to_vec(), 0);
        let mut rng = ChaCha8Rng::seed_from_u64(7);
        let err = pairwise(OBJ, &mut source, &mut judge, &mut log, 6, 0, &mut rng).unwrap_err();
        assert!(matches!(err, PrefsError::Labeler(_)), "{err}");
        assert_eq!(log.0.len(), 3);
        // the rerun asks only the other three
        let mut judge = Scripted(answers[3..].to_vec(), 0);
        let mut rng = ChaCha8Rng::seed_from_u64(7);
        let again = pairwise(OBJ, &mut source, &mut judge, &mut log, 6, 0, &mut rng).unwrap();
        assert_eq!(judge.1, 3);
        assert_eq!(again, all);
        assert_eq!(log, full);
        // another seed draws other queries: the log is refused, not silently reused
        let mut rng = ChaCha8Rng::seed_from_u64(8);
        let err = pairwise(OBJ, &mut source, &mut judge, &mut log, 6, 0, &mut rng).unwrap_err();
        assert!(
            matches!(err, PrefsError::Replay { query: 0, pair: 0 }),
            "{err}"
        );
    }

    #[test]
    fn equal_answers_drop_out_of_pairwise_and_group_votes() {
        let mut source = LinearBehaviour::new(TaskKind::ObjectNav, 4);
        let mut rng = ChaCha8Rng::seed_from_u64(3);
        let script = vec![Answer::Equal, Answer::A, Answer::Equal];
        let got = pairwise(
            OBJ,
            &mut source,
            &mut Scripted(script, 0),
            &mut MemoryLog::default(),
            3,
            0,
            &mut rng,
        )
        .unwrap();
        assert_eq!(got.len(), 1);
        assert_eq!(got[0].preferred, Preferred::A);
        // M = 3: two "equal" and one A is no group preference
        let cfg = GroupConfig {
            candidates: 2000,
            pool_size: 300,
            ..GroupConfig::new(3, 1)
        };
        let script = vec![Answer::Equal, Answer::A, Answer::Equal];
        let out = group(
            OBJ,
            &mut source,
            &mut Scripted(script, 0),
            &mut MemoryLog::default(),
            cfg,
            0,
            &mut rng,
        )
        .unwrap();
        assert_eq!(out.queries[0].vote.g1_wins, 1);
        assert_eq!(out.queries[0].vote.g2_wins, 0);
        assert_eq!(out.queries[0].vote.label, None);
    }

    #[test]
    fn a_resumed_group_session_equals_the_uninterrupted_one() {
        let u = user();
        let mut source = LinearBehaviour::new(TaskKind::ObjectNav, 6);
        let cfg = GroupConfig {
            candidates: 3000,
            pool_size: 400,
            ..GroupConfig::new(2, 4)
        };
        let mut lab = SimulatedLabeler::new(&u, ChaCha8Rng::seed_from_u64(2));
        let mut full = MemoryLog::default();
        let mut rng = ChaCha8Rng::seed_from_u64(5);
        let mut judge = LabelerJudge(&mut lab);
        let a = group(OBJ, &mut source, &mut judge, &mut full, cfg, 0, &mut rng).unwrap();
        let answers: Vec<Answer> = full.0.values().map(|l| l.answer).collect();
        assert_eq!(answers.len(), 8);
        let mut log = MemoryLog::default();
        let mut rng = ChaCha8Rng::seed_from_u64(5);
        let mut judge = Scripted(answers[..5].to_vec(), 0);
        assert!(group(OBJ, &mut source, &mut judge, &mut log, cfg, 0, &mut rng).is_err());
        let mut rng = ChaCha8Rng::seed_from_u64(5);
        let mut judge = Scripted(answers[5..].to_vec(), 0);
        let b = group(OBJ, &mut source, &mut judge, &mut log, cfg, 0, &mut rng).unwrap();
        assert_eq!(judge.1, 3);
        assert_eq!(a, b);
    }
}
