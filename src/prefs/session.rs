//! Sessions of questions put to a person (or a simulated one), as pairwise comparison and
//! group comparison (Algorithm 1) ask them, with every trajectory identified by the weights that prompted the
//! policy and the episode it ran in, so a front end can show it.
//!
//! A question goes to a [`Judge`]; the answer goes to an [`AnswerLog`] the moment it is given.
//! On a rerun the log already holds the earlier answers: the session draws the same queries
//! (the same seeded RNG, consumed in the same order, since answers never consume randomness),
//! checks that each logged answer was given about the same episode and weights (else
//! [`PrefsError::Replay`]), and uses it with its logged sub-reward sums, so only unanswered
//! questions are asked and the result equals that of an uninterrupted session.
//! The algorithms drive their own sessions through `ask` (`pairwise::run_session`,
//! `group::run_session`, below which this module sits); with a [`Labeler`] as judge and a
//! [`MemoryLog`] they are `pairwise::collect` and `group::run`.
//!
//! A person (or a deterministic simulated user facing a tie) may answer [`Answer::Equal`] ("no
//! preference"): half a win each way, in the pairwise likelihood and in a group vote alike
//! (`docs/preferences.md#equal-answers`).

use std::collections::BTreeMap;

use serde::{Deserialize, Serialize};

use super::{rollout_in_space, Labeler, PrefSpace, PrefsError, RolloutSource};

/// A judge's answer to one question: the [`Preferred`](super::Preferred) a labeler gives, under
/// the name the front ends use.
pub use super::Preferred as Answer;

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
        self.0.prefer(&q.a.r, &q.b.r)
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
pub(super) fn ask(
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

#[cfg(test)]
pub(super) mod tests {
    use super::*;
    use crate::prefs::simulate::{LabelMode, SimulatedUser};
    use crate::task::TaskKind;

    /// A judge that answers from a script and then gives up (a person closing the session).
    pub(in crate::prefs) struct Scripted(pub Vec<Answer>, pub usize);

    impl Judge for Scripted {
        fn judge(&mut self, _q: &Question<'_>) -> Result<Answer, PrefsError> {
            let a = self.0.get(self.1).copied();
            self.1 += 1;
            a.ok_or_else(|| PrefsError::Labeler("no more answers".into()))
        }
    }

    /// A deterministic user who cares mostly about the fourth ObjectNav objective.
    pub(in crate::prefs) fn user() -> SimulatedUser {
        SimulatedUser::new(
            PrefSpace::Task(TaskKind::ObjectNav),
            vec![0.05, 0.05, 0.05, 0.8, 0.05],
        )
        .unwrap()
        .with_mode(LabelMode::Deterministic)
    }

    #[test]
    fn a_logged_answer_about_other_weights_is_refused() {
        let label = Label {
            query: 0,
            pair: 0,
            episode: 3,
            weights_a: vec![0.5, 0.5],
            weights_b: vec![0.2, 0.8],
            r_a: vec![1.0, 2.0],
            r_b: vec![3.0, 4.0],
            answer: Answer::B,
        };
        let mut log = MemoryLog::default();
        log.put(label.clone()).unwrap();
        let mut source = crate::prefs::synthetic::LinearBehaviour::new(TaskKind::ObjectNav, 1);
        let mut judge = Scripted(Vec::new(), 0);
        let space = PrefSpace::Task(TaskKind::ObjectNav);
        // the logged answer is reused without asking
        let got = ask(
            space,
            &mut source,
            &mut judge,
            &mut log,
            (0, 0, 1, 1),
            3,
            &[0.5, 0.5],
            &[0.2, 0.8],
        )
        .unwrap();
        assert_eq!(got, (Answer::B, vec![1.0, 2.0], vec![3.0, 4.0]));
        assert_eq!(judge.1, 0);
        // the same question about another episode is a replay error
        let err = ask(
            space,
            &mut source,
            &mut judge,
            &mut log,
            (0, 0, 1, 1),
            4,
            &[0.5, 0.5],
            &[0.2, 0.8],
        )
        .unwrap_err();
        assert!(
            matches!(err, PrefsError::Replay { query: 0, pair: 0 }),
            "{err}"
        );
    }
}
