//! Prompt templates (our wording of the structure in supplement B.2/B.3): a task description, a
//! one-sentence definition of each objective in weight order, the request for a K-dimensional
//! list, the "spiked, sums to 1" instruction, optional in-context examples
//! (`Scenario → Rationale → Answer: [list]`, answers as in
//! `docs/preferences.md#language`) and the query with empty
//! slots. The four variants switch the examples (ICL) and the rationale (CoT) on and off.
//! FleeNav lists its three preference objectives (the paper's template says "four" but lists
//! three; ours says three).

use serde::{Deserialize, Serialize};

use crate::task::TaskKind;

/// The paper's four prompt variants.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum PromptVariant {
    /// Instructions and the query only.
    Plain,
    /// With in-context examples (scenario and answer).
    Icl,
    /// With a chain-of-thought rationale slot before the answer.
    Cot,
    /// Examples with rationales, and a rationale slot.
    IclCot,
}

impl PromptVariant {
    /// All variants, in the paper's order.
    pub const ALL: [PromptVariant; 4] = [
        PromptVariant::Plain,
        PromptVariant::Icl,
        PromptVariant::Cot,
        PromptVariant::IclCot,
    ];

    fn examples(self) -> bool {
        matches!(self, PromptVariant::Icl | PromptVariant::IclCot)
    }

    fn rationale(self) -> bool {
        matches!(self, PromptVariant::Cot | PromptVariant::IclCot)
    }
}

/// One in-context example.
struct Example {
    scenario: &'static str,
    rationale: &'static str,
    answer: &'static [f64],
}

/// The fixed parts of a task's prompt.
struct Template {
    description: &'static str,
    /// `(name, definition)` per objective, in weight order.
    objectives: &'static [(&'static str, &'static str)],
    examples: &'static [Example],
}

const OBJECTNAV: Template = Template {
    description: "A household robot is searching a house for an object of a given kind, such as \
                  a mug or a television, and stops once it is next to one. Besides finding the \
                  object, the robot is rewarded on several objectives, and a list of weights \
                  tells it how much each objective matters to the person it works for.",
    objectives: &[
        (
            "Time efficiency",
            "finish the search in as few steps as possible.",
        ),
        (
            "Path efficiency",
            "head for the target along the shortest route, without detours.",
        ),
        (
            "House exploration",
            "cover as much of the house as possible, visiting new places.",
        ),
        (
            "Safety",
            "keep away from walls, furniture and other obstacles and never collide.",
        ),
        (
            "Object exploration",
            "look at and get close to as many different objects as possible.",
        ),
    ],
    examples: &[
        Example {
            scenario: "A child is sleeping in the next room, so the robot has to be quiet.",
            rationale: "Bumping into things makes noise, so safety is the main objective and gets \
                        0.6; the other four share the remaining 0.4 equally.",
            answer: &[0.1, 0.1, 0.1, 0.6, 0.1],
        },
        Example {
            scenario: "I'm in a rush and need the item right now.",
            rationale: "Speed matters most, so time efficiency gets 0.6 and the others 0.1 each.",
            answer: &[0.6, 0.1, 0.1, 0.1, 0.1],
        },
        Example {
            scenario: "I can't find my keys, and I have already searched a few rooms myself.",
            rationale: "The robot should go where I have not looked and examine what it finds, \
                        so house and object exploration get 0.4 each and the other three share \
                        the remaining 0.2.",
            answer: &[0.067, 0.067, 0.4, 0.067, 0.4],
        },
        Example {
            scenario: "The living room is full of costly furniture.",
            rationale: "Damage has to be avoided: safety gets 0.6, the rest 0.1 each.",
            answer: &[0.1, 0.1, 0.1, 0.6, 0.1],
        },
        Example {
            scenario: "I'm filming through the robot's camera and want steady footage without \
                       a lot of moving about.",
            rationale: "Short, direct motion keeps the video calm, so time and path efficiency \
                        get 0.4 each and the remaining three share 0.2.",
            answer: &[0.4, 0.4, 0.067, 0.067, 0.067],
        },
        Example {
            scenario: "We are getting ready for a party and I can't remember where the vase is; \
                       there is lots of time.",
            rationale: "With time to spare the robot should explore the house thoroughly (0.6) \
                        and look at objects on the way (0.3); the other three share 0.1.",
            answer: &[0.033, 0.033, 0.6, 0.033, 0.3],
        },
    ],
};

const FLEENAV: Template = Template {
    description: "A household robot has to move as far away from where it starts as it can and \
                  then stop. Besides getting far away, it is rewarded on three objectives, and a \
                  list of weights tells it how much each objective matters to the person it \
                  works for.",
    objectives: &[
        ("Time efficiency", "get away in as few steps as possible."),
        (
            "House exploration",
            "visit as many new places of the house as possible on the way.",
        ),
        (
            "Safety",
            "keep away from walls, furniture and other obstacles and never collide.",
        ),
    ],
    examples: &[
        Example {
            scenario: "Get away from the door, but look around the rooms on the way and don't \
                       knock anything over.",
            rationale: "Seeing the rooms and being careful matter equally: house exploration and \
                        safety get 0.4 each, time efficiency 0.2.",
            answer: &[0.2, 0.4, 0.4],
        },
        Example {
            scenario: "I'd like you to see the rest of the house while you move off; the floor is \
                       cluttered, so go carefully.",
            rationale: "Exploring comes first (0.5), care close behind (0.4), speed hardly \
                        matters (0.1).",
            answer: &[0.1, 0.5, 0.4],
        },
        Example {
            scenario: "Move away and check out as many rooms as you can on the way.",
            rationale: "Exploration is the priority at 0.6; the other two get 0.2 each.",
            answer: &[0.2, 0.6, 0.2],
        },
        Example {
            scenario: "There are glass vases everywhere; move away without breaking anything.",
            rationale: "Safety is the priority at 0.6; the other two get 0.2 each.",
            answer: &[0.2, 0.2, 0.6],
        },
        Example {
            scenario: "Something is burning in the kitchen, get away as quickly as you can!",
            rationale: "Speed is the priority at 0.6; the other two get 0.2 each.",
            answer: &[0.6, 0.2, 0.2],
        },
        Example {
            scenario: "There's no rush at all; wander off slowly and above all don't bump into \
                       the furniture.",
            rationale: "Time does not matter (0), safety comes first (0.6) and exploring is \
                        welcome (0.4).",
            answer: &[0.0, 0.4, 0.6],
        },
    ],
};

/// The `(name, definition)` of each preference objective of `task`, in the order of the
/// prompt's answer (ObjectNav's five; FleeNav's three, `[TE, HE, S]`): the wording the prompt
/// uses, for any front end that reminds a person what the objectives mean.
pub fn objective_definitions(task: TaskKind) -> &'static [(&'static str, &'static str)] {
    template(task).objectives
}

fn template(task: TaskKind) -> &'static Template {
    match task {
        TaskKind::ObjectNav => &OBJECTNAV,
        TaskKind::FleeNav => &FLEENAV,
    }
}

/// Number of weights the task's prompt asks for (5 ObjectNav, 3 FleeNav).
pub fn answer_len(task: TaskKind) -> usize {
    template(task).objectives.len()
}

fn format_list(v: &[f64]) -> String {
    let items: Vec<String> = v.iter().map(|x| format!("{x:?}")).collect();
    format!("[{}]", items.join(", "))
}

/// The full prompt for one instruction.
pub fn build_prompt(task: TaskKind, variant: PromptVariant, instruction: &str) -> String {
    let t = template(task);
    let k = t.objectives.len();
    let mut p = String::new();
    p.push_str(t.description);
    p.push_str("\n\nThe objectives, in this order:\n");
    for (i, (name, def)) in t.objectives.iter().enumerate() {
        p.push_str(&format!("{}. {name}: {def}\n", i + 1));
    }
    let names: Vec<&str> = t.objectives.iter().map(|(n, _)| *n).collect();
    p.push_str(&format!(
        "\nFor the scenario below, give a list of {k} weights, one per objective in the order \
         above ({}). The weights must be non-negative and sum to 1, and they should be spiked: \
         the objective that matters most gets a much larger weight than the ones that matter \
         least.\n",
        names.join(", ")
    ));
    if variant.rationale() {
        p.push_str(
            "First explain briefly after \"Rationale:\" which objectives matter most and why, \
             then write the list after \"Answer:\".\n",
        );
    } else {
        p.push_str("Write only the list after \"Answer:\".\n");
    }
    if variant.examples() {
        p.push_str("\nExamples:\n");
        for e in t.examples {
            p.push_str(&format!("\nScenario: {}\n", e.scenario));
            if variant.rationale() {
                p.push_str(&format!("Rationale: {}\n", e.rationale));
            }
            p.push_str(&format!("Answer: {}\n", format_list(e.answer)));
        }
    }
    p.push_str(&format!("\nScenario: {}\n", instruction.trim()));
    if variant.rationale() {
        p.push_str("Rationale:\n");
    }
    p.push_str("Answer:");
    p
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::prefs::language::answer::parse_answer;
    use crate::prefs::language::offline::offline_estimate;

    #[test]
    fn examples_follow_the_in_context_rule_and_parse() {
        for task in [TaskKind::ObjectNav, TaskKind::FleeNav] {
            let t = template(task);
            assert_eq!(t.examples.len(), 6);
            for e in t.examples {
                assert_eq!(e.answer.len(), answer_len(task));
                let s: f64 = e.answer.iter().sum();
                assert!((s - 1.0).abs() < 0.01, "{s}");
                let line = format!("Answer: {}", format_list(e.answer));
                assert_eq!(
                    parse_answer(&line, answer_len(task)).unwrap().len(),
                    e.answer.len()
                );
            }
        }
    }

    #[test]
    fn offline_estimator_agrees_with_the_in_context_answers() {
        // in-sample (we wrote both): whatever the lexicon weights most, the example's answer
        // weights at least 0.4
        for task in [TaskKind::ObjectNav, TaskKind::FleeNav] {
            for e in template(task).examples {
                let est = offline_estimate(task, e.scenario);
                let top = est.preference.iter().copied().fold(0.0, f64::max);
                for (i, &p) in est.preference.iter().enumerate() {
                    if p == top {
                        assert!(
                            e.answer[i] >= 0.4,
                            "{task:?} {:?}: {:?}",
                            e.scenario,
                            est.preference
                        );
                    }
                }
                assert!(top >= 0.4, "{:?}: no evidence", e.scenario);
            }
        }
    }

    #[test]
    fn variants_switch_examples_and_rationale() {
        let q = "I'm in a hurry.";
        for task in [TaskKind::ObjectNav, TaskKind::FleeNav] {
            let k = answer_len(task);
            for v in PromptVariant::ALL {
                let p = build_prompt(task, v, q);
                assert!(p.contains(&format!("list of {k} weights")));
                assert!(p.contains("sum to 1") && p.contains("spiked"));
                assert!(p.ends_with(&format!(
                    "Scenario: {q}\n{}Answer:",
                    if v.rationale() { "Rationale:\n" } else { "" }
                )));
                assert_eq!(p.contains("Examples:"), v.examples());
                // rationales appear in examples only with CoT
                let example_rationales = p.matches("Rationale: ").count();
                assert_eq!(
                    example_rationales,
                    if v == PromptVariant::IclCot { 6 } else { 0 }
                );
                assert_eq!(
                    p.matches("Answer: [").count(),
                    if v.examples() { 6 } else { 0 }
                );
            }
        }
        let p = build_prompt(TaskKind::ObjectNav, PromptVariant::Plain, q);
        let order = [
            "Time efficiency",
            "Path efficiency",
            "House exploration",
            "Safety",
            "Object exploration",
        ];
        let pos: Vec<usize> = order
            .iter()
            .map(|n| p.find(&format!(". {n}:")).unwrap())
            .collect();
        assert!(pos.windows(2).all(|w| w[0] < w[1]));
        let f = build_prompt(TaskKind::FleeNav, PromptVariant::Plain, q);
        assert!(f.contains("three objectives") && !f.contains("Path efficiency"));
    }
}
