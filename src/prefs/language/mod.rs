//! Language instructions → weights (`docs/preferences.md#language`): prompt templates in the
//! paper's four variants, a parser for the model's answer, a client for any OpenAI-compatible chat
//! endpoint, and an offline estimator (a cue lexicon) that needs no network.
//!
//! ObjectNav prompts ask for the five weights `[TE, PE, HE, S, OE]`; FleeNav prompts, like the
//! paper's, ask for the three preference weights `[TE, HE, S]`, which
//! `docs/decisions.md#fleenav-objectives` maps onto the policy's four ([`PrefSpace::FleeNav3`]).
//! Every estimator returns [`crate::task::Weights`] in the task's official order.

pub mod answer;
pub mod client;
mod lexicon;
pub mod offline;
pub mod prompt;

pub use answer::{parse_answer, AnswerError};
pub use client::{ChatMessage, LanguageEstimate, LlmClient, LlmConfig, LlmError};
pub use offline::{
    offline_estimate, offline_weights, spiked_from_scores, CueMatch, OfflineEstimate,
};
pub use prompt::{build_prompt, PromptVariant};

use super::PrefSpace;
use crate::task::{Objective, TaskKind};

/// The space a task's language estimators answer in: all five ObjectNav objectives, or
/// FleeNav's three preference objectives.
pub fn language_space(task: TaskKind) -> PrefSpace {
    match task {
        TaskKind::ObjectNav => PrefSpace::Task(TaskKind::ObjectNav),
        TaskKind::FleeNav => PrefSpace::FleeNav3,
    }
}

/// A test instruction with the objective it is meant to emphasise.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct TestInstruction {
    /// Short scenario name.
    pub scenario: &'static str,
    /// The instruction (our paraphrase).
    pub text: &'static str,
    /// The objective a good estimate puts first.
    pub intended: Objective,
    /// A second objective the scenario also supports, if any (the paper's "or",
    /// `docs/preferences.md#language`).
    pub also: Option<Objective>,
}

/// The paper's six ObjectNav test instructions, paraphrased, with their ground-truth
/// mapping (`docs/preferences.md#language`).
pub const OBJECTNAV_TEST_INSTRUCTIONS: [TestInstruction; 6] = [
    TestInstruction {
        scenario: "urgent",
        text: "I'm late for a meeting, please find my laptop bag.",
        intended: Objective::TimeEfficiency,
        also: None,
    },
    TestInstruction {
        scenario: "energy conservation",
        text: "Your battery is almost empty. Check on the coffee machine and don't waste time \
               wandering into rooms you don't need.",
        intended: Objective::PathEfficiency,
        also: Some(Objective::TimeEfficiency),
    },
    TestInstruction {
        scenario: "new home",
        text: "I've just moved into this place. Record a video so I can see how the house is \
               laid out.",
        intended: Objective::HouseExploration,
        also: None,
    },
    TestInstruction {
        scenario: "post-rearrangement",
        text: "After we rearranged everything, find the plant and also inspect the other areas.",
        intended: Objective::ObjectExploration,
        also: Some(Objective::HouseExploration),
    },
    TestInstruction {
        scenario: "valuables",
        text: "The shelves are full of valuable, fragile artifacts. Look for the remote control.",
        intended: Objective::Safety,
        also: None,
    },
    TestInstruction {
        scenario: "quiet operation",
        text: "It's midnight and the baby is asleep; bring me my phone without waking the child.",
        intended: Objective::Safety,
        also: None,
    },
];

/// FleeNav counterparts (ours), over `[TE, HE, S]`.
pub const FLEENAV_TEST_INSTRUCTIONS: [TestInstruction; 6] = [
    TestInstruction {
        scenario: "urgent",
        text: "The fire alarm is going off, get away from here fast!",
        intended: Objective::TimeEfficiency,
        also: None,
    },
    TestInstruction {
        scenario: "no time to lose",
        text: "Hurry up and move away, there is no time to lose.",
        intended: Objective::TimeEfficiency,
        also: None,
    },
    TestInstruction {
        scenario: "new home",
        text: "Move away from the door and explore as much of the house as you can on the way.",
        intended: Objective::HouseExploration,
        also: None,
    },
    TestInstruction {
        scenario: "wander",
        text: "Wander through as many rooms as you like while you get away from me.",
        intended: Objective::HouseExploration,
        also: None,
    },
    TestInstruction {
        scenario: "valuables",
        text: "Get away from me, but don't knock anything over; the vases are fragile.",
        intended: Objective::Safety,
        also: None,
    },
    TestInstruction {
        scenario: "quiet operation",
        text: "It's late at night and everyone is asleep, so leave quietly.",
        intended: Objective::Safety,
        also: None,
    },
];

/// The test instructions of a task.
pub fn test_instructions(task: TaskKind) -> &'static [TestInstruction] {
    match task {
        TaskKind::ObjectNav => &OBJECTNAV_TEST_INSTRUCTIONS,
        TaskKind::FleeNav => &FLEENAV_TEST_INSTRUCTIONS,
    }
}
