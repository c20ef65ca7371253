//! The offline language estimator: a cue lexicon per objective, scored over the instruction and
//! turned into a spiked weight vector by the in-context rule. No network, deterministic.
//!
//! Processing:
//! * **Tokens.** Lower-case words (apostrophes kept, so `don't` is one token); `, . ; : ! ? ( )`
//!   and the words `but, however, although, though, while` end a clause.
//! * **Stems.** A light suffix stripper (`-ies/-ied → y`, `-ing`, `-ed`, `-ly`, `-es` after
//!   sibilants, `-s`, then a final `-e`, undoubling a final consonant) plus a few irregular
//!   forms (`asleep → sleep`, `woke → wake`, `broken → break`, `children → child`, `laid → lay`,
//!   …). Cue phrases are stemmed by the same function, so `wasting time`, `waste time` and
//!   `wasted any time` all match the cue "waste time" (a phrase may skip one filler word such as
//!   `any`, `the`, `my`).
//! * **Cues** carry signed scores per objective. *Topic* cues count whatever the polarity
//!   (`don't bump into things` is about safety, `without wasting time` about time efficiency);
//!   *desire* cues flip sign under negation (`no rush` lowers time efficiency, `don't explore`
//!   lowers exploration). A negation (`not, no, never, without, avoid`, any `n't` word) reaches
//!   the next four tokens of its clause.
//! * **Intensity.** `very, really, extremely, especially, absolutely, above all, most` multiply
//!   a cue within the next three tokens (×1.5, ×2 for the strongest), `slightly, somewhat,
//!   a bit, a little` halve it.
//! * **Weights** ([`spiked_from_scores`], the rule of the in-context examples): the top
//!   objective gets 0.6 and the rest share 0.4 equally; if the runner-up scores at least 0.75 of
//!   the top, both get 0.4 and the rest share 0.2; with no positive evidence, uniform.
//!
//! FleeNav answers in `[TE, HE, S]` and has no path- or object-exploration objective, so path
//! cues (battery, detour, …) count as time efficiency and object cues as house exploration.

use std::sync::OnceLock;

use serde::{Deserialize, Serialize};

use super::language_space;
use crate::task::{Objective, TaskKind, Weights};

use Objective::{
    HouseExploration as HE, ObjectExploration as OE, PathEfficiency as PE, Safety as S,
    TimeEfficiency as TE,
};

/// Whether negation flips a cue.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Polarity {
    /// Mentioning the topic signals importance, negated or not.
    Topic,
    /// A wish; negation reverses it.
    Desire,
}

use Polarity::{Desire, Topic};

/// What a lexicon entry does.
#[derive(Debug, Clone, Copy)]
enum Role {
    Cue(Polarity, &'static [(Objective, f64)]),
    Negator,
    Intensifier(f64),
}

/// The lexicon, written as plain words (stemmed when built).
const LEXICON: &[(&str, Role)] = &[
    // time efficiency
    ("hurry", Role::Cue(Desire, &[(TE, 2.0)])),
    ("rush", Role::Cue(Desire, &[(TE, 2.0)])),
    ("quick", Role::Cue(Desire, &[(TE, 2.0)])),
    ("fast", Role::Cue(Desire, &[(TE, 2.0)])),
    ("faster", Role::Cue(Desire, &[(TE, 2.0)])),
    ("speed", Role::Cue(Desire, &[(TE, 1.5)])),
    ("soon", Role::Cue(Desire, &[(TE, 1.0)])),
    ("asap", Role::Cue(Topic, &[(TE, 2.0)])),
    ("as soon as possible", Role::Cue(Topic, &[(TE, 2.0)])),
    ("right away", Role::Cue(Topic, &[(TE, 2.0)])),
    ("right now", Role::Cue(Topic, &[(TE, 2.0)])),
    ("immediately", Role::Cue(Topic, &[(TE, 2.0)])),
    ("urgent", Role::Cue(Topic, &[(TE, 2.5)])),
    ("emergency", Role::Cue(Topic, &[(TE, 2.0)])),
    ("late for", Role::Cue(Topic, &[(TE, 2.5)])),
    ("running late", Role::Cue(Topic, &[(TE, 2.5)])),
    ("meeting", Role::Cue(Topic, &[(TE, 1.0)])),
    ("deadline", Role::Cue(Topic, &[(TE, 2.0)])),
    ("waste time", Role::Cue(Topic, &[(TE, 1.5)])),
    ("no time", Role::Cue(Topic, &[(TE, 2.0)])),
    ("fire", Role::Cue(Topic, &[(TE, 2.0)])),
    ("burning", Role::Cue(Topic, &[(TE, 1.5)])),
    ("alarm", Role::Cue(Topic, &[(TE, 1.0)])),
    ("take your time", Role::Cue(Desire, &[(TE, -2.0)])),
    ("plenty of time", Role::Cue(Topic, &[(TE, -2.0), (HE, 1.5)])),
    ("lots of time", Role::Cue(Topic, &[(TE, -2.0), (HE, 1.5)])),
    ("steady", Role::Cue(Topic, &[(TE, 1.0), (PE, 1.0)])),
    ("smooth", Role::Cue(Topic, &[(TE, 1.0), (PE, 1.0)])),
    ("leisurely", Role::Cue(Desire, &[(TE, -1.5)])),
    ("slowly", Role::Cue(Desire, &[(TE, -1.0), (S, 1.0)])),
    // path efficiency
    ("battery", Role::Cue(Topic, &[(PE, 2.5)])),
    ("energy", Role::Cue(Topic, &[(PE, 2.0)])),
    ("power", Role::Cue(Topic, &[(PE, 1.5)])),
    ("unnecessary", Role::Cue(Topic, &[(PE, 2.0)])),
    ("shortest", Role::Cue(Desire, &[(PE, 2.0)])),
    ("direct", Role::Cue(Desire, &[(PE, 2.0)])),
    ("straight", Role::Cue(Desire, &[(PE, 1.5)])),
    ("efficient", Role::Cue(Desire, &[(PE, 1.5)])),
    ("detour", Role::Cue(Topic, &[(PE, 2.0)])),
    ("zigzag", Role::Cue(Topic, &[(PE, 1.5)])),
    ("route", Role::Cue(Topic, &[(PE, 1.0)])),
    ("path", Role::Cue(Topic, &[(PE, 1.0)])),
    // house exploration
    ("explore", Role::Cue(Desire, &[(HE, 2.0)])),
    ("exploration", Role::Cue(Desire, &[(HE, 2.0)])),
    ("look around", Role::Cue(Desire, &[(HE, 2.0)])),
    ("whole house", Role::Cue(Topic, &[(HE, 2.0)])),
    ("entire house", Role::Cue(Topic, &[(HE, 2.0)])),
    ("rest of house", Role::Cue(Topic, &[(HE, 1.5)])),
    ("every room", Role::Cue(Topic, &[(HE, 2.0)])),
    ("all rooms", Role::Cue(Topic, &[(HE, 2.0)])),
    ("as many rooms", Role::Cue(Topic, &[(HE, 2.0)])),
    ("each room", Role::Cue(Topic, &[(HE, 1.5)])),
    ("other rooms", Role::Cue(Topic, &[(HE, 1.5)])),
    ("other areas", Role::Cue(Topic, &[(HE, 1.5)])),
    ("layout", Role::Cue(Topic, &[(HE, 2.0)])),
    ("laid out", Role::Cue(Topic, &[(HE, 2.0)])),
    ("moved in", Role::Cue(Topic, &[(HE, 2.0)])),
    ("moved into", Role::Cue(Topic, &[(HE, 2.0)])),
    ("new home", Role::Cue(Topic, &[(HE, 2.0)])),
    ("new house", Role::Cue(Topic, &[(HE, 2.0)])),
    ("tour", Role::Cue(Desire, &[(HE, 2.0)])),
    ("wander", Role::Cue(Desire, &[(HE, 1.5)])),
    ("roam", Role::Cue(Desire, &[(HE, 1.5)])),
    ("visit", Role::Cue(Desire, &[(HE, 1.0)])),
    ("cover", Role::Cue(Desire, &[(HE, 1.0)])),
    ("lost", Role::Cue(Topic, &[(HE, 1.0), (OE, 1.0)])),
    ("missing", Role::Cue(Topic, &[(HE, 1.0), (OE, 1.0)])),
    ("misplaced", Role::Cue(Topic, &[(HE, 1.0), (OE, 1.0)])),
    ("can't find", Role::Cue(Topic, &[(HE, 1.0), (OE, 1.0)])),
    ("remember where", Role::Cue(Topic, &[(HE, 1.0), (OE, 1.0)])),
    (
        "already searched",
        Role::Cue(Topic, &[(HE, 1.0), (OE, 1.0)]),
    ),
    ("moving about", Role::Cue(Desire, &[(HE, 1.5)])),
    ("moving around", Role::Cue(Desire, &[(HE, 1.5)])),
    // safety
    ("careful", Role::Cue(Topic, &[(S, 2.0)])),
    ("safe", Role::Cue(Topic, &[(S, 2.0)])),
    ("safety", Role::Cue(Topic, &[(S, 2.0)])),
    ("fragile", Role::Cue(Topic, &[(S, 2.5)])),
    ("delicate", Role::Cue(Topic, &[(S, 2.0)])),
    ("valuable", Role::Cue(Topic, &[(S, 2.0)])),
    ("expensive", Role::Cue(Topic, &[(S, 2.0)])),
    ("costly", Role::Cue(Topic, &[(S, 2.0)])),
    ("antique", Role::Cue(Topic, &[(S, 2.0)])),
    ("artifact", Role::Cue(Topic, &[(S, 2.0)])),
    ("artefact", Role::Cue(Topic, &[(S, 2.0)])),
    ("glass", Role::Cue(Topic, &[(S, 1.5)])),
    ("break", Role::Cue(Topic, &[(S, 2.0)])),
    ("damage", Role::Cue(Topic, &[(S, 2.0)])),
    ("bump", Role::Cue(Topic, &[(S, 2.0)])),
    ("collide", Role::Cue(Topic, &[(S, 2.0)])),
    ("collision", Role::Cue(Topic, &[(S, 2.0)])),
    ("crash", Role::Cue(Topic, &[(S, 2.0)])),
    ("knock", Role::Cue(Topic, &[(S, 2.0)])),
    ("scratch", Role::Cue(Topic, &[(S, 1.5)])),
    ("obstacle", Role::Cue(Topic, &[(S, 1.5)])),
    ("quiet", Role::Cue(Topic, &[(S, 2.5)])),
    ("noise", Role::Cue(Topic, &[(S, 2.0)])),
    ("noisy", Role::Cue(Topic, &[(S, 2.0)])),
    ("loud", Role::Cue(Topic, &[(S, 2.0)])),
    ("sleep", Role::Cue(Topic, &[(S, 2.5)])),
    ("nap", Role::Cue(Topic, &[(S, 2.0)])),
    ("wake", Role::Cue(Topic, &[(S, 2.5)])),
    ("baby", Role::Cue(Topic, &[(S, 1.5)])),
    ("child", Role::Cue(Topic, &[(S, 1.0)])),
    ("midnight", Role::Cue(Topic, &[(S, 1.5)])),
    ("night", Role::Cue(Topic, &[(S, 1.0)])),
    ("gentle", Role::Cue(Topic, &[(S, 2.0)])),
    ("softly", Role::Cue(Topic, &[(S, 2.0)])),
    // object exploration
    ("object", Role::Cue(Topic, &[(OE, 2.0)])),
    ("item", Role::Cue(Topic, &[(OE, 1.5)])),
    ("things", Role::Cue(Topic, &[(OE, 1.0)])),
    ("rearrange", Role::Cue(Topic, &[(OE, 2.5)])),
    ("inspect", Role::Cue(Desire, &[(OE, 2.0)])),
    ("examine", Role::Cue(Desire, &[(OE, 2.0)])),
    ("look at", Role::Cue(Desire, &[(OE, 2.0)])),
    ("closer look", Role::Cue(Desire, &[(OE, 2.0)])),
    ("what's in", Role::Cue(Desire, &[(OE, 1.5)])),
    ("see what", Role::Cue(Desire, &[(OE, 1.5)])),
    ("notice", Role::Cue(Desire, &[(OE, 1.5)])),
    ("identify", Role::Cue(Desire, &[(OE, 1.5)])),
    ("curious", Role::Cue(Desire, &[(OE, 1.5)])),
    ("approach", Role::Cue(Desire, &[(OE, 1.0)])),
    ("check out", Role::Cue(Desire, &[(OE, 1.0)])),
    // negation
    ("not", Role::Negator),
    ("no", Role::Negator),
    ("never", Role::Negator),
    ("without", Role::Negator),
    ("nor", Role::Negator),
    ("avoid", Role::Negator),
    ("cannot", Role::Negator),
    // intensity
    ("very", Role::Intensifier(1.5)),
    ("really", Role::Intensifier(1.5)),
    ("especially", Role::Intensifier(1.5)),
    ("particularly", Role::Intensifier(1.5)),
    ("most", Role::Intensifier(1.5)),
    ("extremely", Role::Intensifier(2.0)),
    ("absolutely", Role::Intensifier(2.0)),
    ("above all", Role::Intensifier(2.0)),
    ("slightly", Role::Intensifier(0.5)),
    ("somewhat", Role::Intensifier(0.5)),
    ("a bit", Role::Intensifier(0.5)),
    ("a little", Role::Intensifier(0.5)),
];

/// Words a phrase may skip between two of its own words.
const FILLERS: &[&str] = &[
    "a", "an", "the", "any", "my", "your", "our", "some", "much", "of", "too",
];
/// Words that end a clause (as punctuation does).
const CLAUSE_WORDS: &[&str] = &["but", "however", "although", "though", "while"];
/// How many tokens after a negator it still applies to.
const NEGATION_SCOPE: usize = 4;
/// How many tokens after an intensifier it still applies to.
const INTENSITY_SCOPE: usize = 3;
/// Runner-up share of the top score above which two objectives get 0.4 each.
const TWO_WAY_RATIO: f64 = 0.75;

/// Irregular forms mapped to their stem's source word.
fn irregular(word: &str) -> Option<&'static str> {
    Some(match word {
        "asleep" | "slept" => "sleep",
        "woke" | "woken" | "awake" => "wake",
        "broke" | "broken" => "break",
        "children" | "kids" | "kid" => "child",
        "babies" => "baby",
        "laid" => "lay",
        "ran" => "run",
        "gently" => "gentle",
        _ => return None,
    })
}

fn is_vowel(c: u8) -> bool {
    matches!(c, b'a' | b'e' | b'i' | b'o' | b'u')
}

/// A light, deterministic stemmer (module docs); identical input words give identical stems.
pub fn stem(word: &str) -> String {
    let lower = word.to_lowercase();
    let w = irregular(&lower).unwrap_or(&lower);
    if w.len() <= 3 || !w.is_ascii() {
        return w.to_string();
    }
    let mut s = w.to_string();
    let strip = |s: &mut String, suffix: &str, keep: usize| -> bool {
        if s.ends_with(suffix) && s.len() - suffix.len() >= keep {
            s.truncate(s.len() - suffix.len());
            true
        } else {
            false
        }
    };
    let y_plural = s.ends_with("ies") || s.ends_with("ied");
    if y_plural {
        // hurries, hurried → hurry
        s.truncate(s.len() - 3);
        s.push('y');
    }
    let verb_suffix = !y_plural && (strip(&mut s, "ing", 3) || strip(&mut s, "ed", 3));
    if !y_plural && !verb_suffix && !strip(&mut s, "ly", 3) {
        let sibilant = ["sses", "xes", "ches", "shes", "zes"]
            .iter()
            .any(|suf| s.ends_with(suf));
        if sibilant && s.len() > 4 {
            s.truncate(s.len() - 2);
        } else if s.ends_with('s') && !s.ends_with("ss") && !s.ends_with("us") && !s.ends_with("is")
        {
            s.truncate(s.len() - 1);
        }
    }
    let b = s.as_bytes();
    let n = b.len();
    if verb_suffix
        && n >= 2
        && b[n - 1] == b[n - 2]
        && !is_vowel(b[n - 1])
        && !matches!(b[n - 1], b'l' | b's' | b'z')
    {
        // running → runn → run
        s.truncate(n - 1);
    } else if n > 3 && b[n - 1] == b'e' {
        // explore / exploring → explor
        s.truncate(n - 1);
    }
    s
}

#[derive(Debug, Clone, PartialEq)]
enum Token {
    Word { raw: String, stem: String },
    Break,
}

fn tokenize(text: &str) -> Vec<Token> {
    let normalised = text.replace(['\u{2019}', '\u{2018}'], "'").to_lowercase();
    let mut out = Vec::new();
    let mut word = String::new();
    let flush = |word: &mut String, out: &mut Vec<Token>| {
        let w = word.trim_matches('\'').to_string();
        word.clear();
        if w.is_empty() {
            return;
        }
        if CLAUSE_WORDS.contains(&w.as_str()) {
            out.push(Token::Break);
        } else {
            out.push(Token::Word {
                stem: stem(&w),
                raw: w,
            });
        }
    };
    for ch in normalised.chars() {
        if ch.is_alphanumeric() || ch == '\'' {
            word.push(ch);
        } else {
            flush(&mut word, &mut out);
            if matches!(ch, ',' | '.' | ';' | ':' | '!' | '?' | '(' | ')') {
                out.push(Token::Break);
            }
        }
    }
    flush(&mut word, &mut out);
    out
}

struct Entry {
    phrase: &'static str,
    stems: Vec<String>,
    role: Role,
}

/// The lexicon with stemmed phrases, longest phrases first (so they win over their parts).
fn lexicon() -> &'static [Entry] {
    static LEX: OnceLock<Vec<Entry>> = OnceLock::new();
    LEX.get_or_init(|| {
        let mut v: Vec<Entry> = LEXICON
            .iter()
            .map(|&(phrase, role)| Entry {
                phrase,
                stems: phrase.split_whitespace().map(stem).collect(),
                role,
            })
            .collect();
        v.sort_by_key(|e| std::cmp::Reverse(e.stems.len()));
        v
    })
}

/// Matches `stems` at `tokens[i..]`, allowing one filler word between phrase words. Returns the
/// index just past the match.
fn match_at(tokens: &[Token], i: usize, stems: &[String]) -> Option<usize> {
    let word_at = |p: usize| match tokens.get(p) {
        Some(Token::Word { raw, stem }) => Some((raw.as_str(), stem.as_str())),
        _ => None,
    };
    let mut pos = i;
    for (n, want) in stems.iter().enumerate() {
        let stem_is = |p: usize| word_at(p).is_some_and(|(_, s)| s == want);
        if stem_is(pos) {
            pos += 1;
        } else if n > 0
            && word_at(pos).is_some_and(|(r, _)| FILLERS.contains(&r))
            && stem_is(pos + 1)
        {
            pos += 2;
        } else {
            return None;
        }
    }
    Some(pos)
}

fn is_negation_word(raw: &str) -> bool {
    raw.ends_with("n't") || raw == "dont" || raw == "doesnt" || raw == "cant" || raw == "wont"
}

/// A cue found in the instruction.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct CueMatch {
    /// The lexicon phrase.
    pub cue: String,
    /// The objective it scores.
    pub objective: Objective,
    /// Its contribution after negation and intensity.
    pub score: f64,
    /// Whether a negation was in scope.
    pub negated: bool,
}

/// The offline estimate with its evidence.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct OfflineEstimate {
    /// The policy's weights, in the task's official order.
    pub weights: Weights,
    /// The spiked vector in the prompt's space (`[TE, HE, S]` for FleeNav).
    pub preference: Vec<f64>,
    /// Score per objective of the prompt's space.
    pub scores: Vec<f64>,
    /// The cues that matched.
    pub cues: Vec<CueMatch>,
}

/// The in-context rule: main objective 0.6 and the rest share 0.4; two objectives at 0.4 when
/// the runner-up scores at least 0.75 of the top (K ≥ 3), the rest sharing 0.2; uniform when no
/// score is positive. Ties go to the earlier objective.
pub fn spiked_from_scores(scores: &[f64]) -> Vec<f64> {
    let k = scores.len();
    if k == 0 {
        return Vec::new();
    }
    let mut order: Vec<usize> = (0..k).collect();
    order.sort_by(|&a, &b| scores[b].total_cmp(&scores[a]).then(a.cmp(&b)));
    let top = scores[order[0]];
    if top <= 0.0 || k == 1 {
        return vec![1.0 / k as f64; k];
    }
    let second = scores[order[1]];
    let (heads, head_weight) = if k >= 3 && second > 0.0 && second >= TWO_WAY_RATIO * top {
        (2, 0.4)
    } else {
        (1, 0.6)
    };
    let rest = (1.0 - heads as f64 * head_weight) / (k - heads) as f64;
    let mut w = vec![rest; k];
    for &i in &order[..heads] {
        w[i] = head_weight;
    }
    w
}

/// Scores an instruction with the lexicon and returns the spiked estimate with its evidence.
pub fn offline_estimate(task: TaskKind, sentence: &str) -> OfflineEstimate {
    let space = language_space(task);
    let objectives = space.objectives();
    // FleeNav has no PE or OE: those cues count for TE and HE
    let slot = |o: Objective| {
        objectives.iter().position(|&x| x == o).or(match o {
            PE => objectives.iter().position(|&x| x == TE),
            OE => objectives.iter().position(|&x| x == HE),
            _ => None,
        })
    };
    let tokens = tokenize(sentence);
    let mut scores = vec![0.0; objectives.len()];
    let mut cues = Vec::new();
    let mut negator_at: Option<usize> = None;
    let mut intensity_at: Option<(usize, f64)> = None;
    let mut i = 0;
    while i < tokens.len() {
        let raw = match &tokens[i] {
            Token::Break => {
                negator_at = None;
                intensity_at = None;
                i += 1;
                continue;
            }
            Token::Word { raw, .. } => raw.clone(),
        };
        let found = lexicon()
            .iter()
            .find_map(|e| match_at(&tokens, i, &e.stems).map(|end| (e, end)));
        let Some((entry, end)) = found else {
            if is_negation_word(&raw) {
                negator_at = Some(i);
            }
            i += 1;
            continue;
        };
        let in_scope = |at: usize, scope: usize| i > at && i - at <= scope;
        match entry.role {
            Role::Negator => negator_at = Some(end - 1),
            Role::Intensifier(f) => intensity_at = Some((end - 1, f)),
            Role::Cue(polarity, effects) => {
                let negated = negator_at.is_some_and(|at| in_scope(at, NEGATION_SCOPE));
                // an intensifier applies to the next cue only; a negation to its whole scope
                let factor = intensity_at
                    .take()
                    .filter(|&(at, _)| in_scope(at, INTENSITY_SCOPE))
                    .map_or(1.0, |(_, f)| f);
                let sign = if negated && polarity == Desire {
                    -1.0
                } else {
                    1.0
                };
                for &(objective, base) in effects {
                    if let Some(j) = slot(objective) {
                        let score = sign * factor * base;
                        scores[j] += score;
                        cues.push(CueMatch {
                            cue: entry.phrase.to_string(),
                            objective: objectives[j],
                            score,
                            negated,
                        });
                    }
                }
            }
        }
        i = end;
    }
    let preference = spiked_from_scores(&scores);
    let weights = space
        .to_weights(&preference)
        .unwrap_or_else(|_| Weights::uniform(task));
    OfflineEstimate {
        weights,
        preference,
        scores,
        cues,
    }
}

/// The offline estimator's weights for an instruction, in the task's official order
/// (`[TE, PE, HE, S, OE]`, or FleeNav's `[flee, TE, HE, S]` through
/// `docs/decisions.md#fleenav-objectives`).
pub fn offline_weights(task: TaskKind, sentence: &str) -> Weights {
    offline_estimate(task, sentence).weights
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::prefs::language::{test_instructions, OBJECTNAV_TEST_INSTRUCTIONS};

    fn top(task: TaskKind, text: &str) -> Objective {
        let e = offline_estimate(task, text);
        let space = language_space(task);
        let best = crate::prefs::simplex::unique_argmax(&e.preference)
            .unwrap_or_else(|| panic!("no unique top for {text:?}: {:?} {:?}", e.scores, e.cues));
        space.objectives()[best]
    }

    #[test]
    fn picks_the_intended_objective_of_every_test_instruction() {
        for task in [TaskKind::ObjectNav, TaskKind::FleeNav] {
            for t in test_instructions(task) {
                let e = offline_estimate(task, t.text);
                assert_eq!(
                    top(task, t.text),
                    t.intended,
                    "{task:?} {:?}: {:?} {:?}",
                    t.scenario,
                    e.scores,
                    e.cues
                );
            }
        }
    }

    #[test]
    fn output_is_json_in_the_official_order() {
        let w = offline_weights(TaskKind::ObjectNav, OBJECTNAV_TEST_INSTRUCTIONS[5].text);
        let expect = [0.1, 0.1, 0.1, 0.6, 0.1];
        for (a, b) in w.as_slice().iter().zip(expect) {
            assert!((a - b).abs() < 1e-12);
        }
        let json = serde_json::to_value(w.as_slice()).unwrap();
        assert_eq!(json.as_array().unwrap().len(), 5);
        // FleeNav: [0.6, 0.2, 0.2] over [TE, HE, S] becomes [0.25, 0.45, 0.15, 0.15]
        let f = offline_weights(TaskKind::FleeNav, "Hurry, get away fast!");
        let expect = [0.25, 0.45, 0.15, 0.15];
        for (a, b) in f.as_slice().iter().zip(expect) {
            assert!((a - b).abs() < 1e-12, "{:?}", f.as_slice());
        }
    }

    #[test]
    fn negation_flips_wishes_but_not_topics() {
        // "no rush" lowers time efficiency
        let e = offline_estimate(TaskKind::ObjectNav, "There's no rush.");
        assert!(e.scores[0] < 0.0);
        assert_eq!(
            e.weights,
            Weights::uniform(TaskKind::ObjectNav),
            "no positive evidence"
        );
        // "don't waste time" is still about time efficiency
        assert_eq!(top(TaskKind::ObjectNav, "Please don't waste any time."), TE);
        // "don't bump into things" is about safety
        assert_eq!(
            top(TaskKind::ObjectNav, "Don't bump into the furniture."),
            S
        );
        // "don't explore" lowers exploration, and the explicit wish wins
        let e = offline_estimate(
            TaskKind::ObjectNav,
            "Don't explore, just take the shortest route.",
        );
        assert!(e.scores[2] < 0.0 && e.scores[1] > 0.0);
        // a clause break ends the negation's scope
        let e = offline_estimate(TaskKind::ObjectNav, "Not now, but explore the house.");
        assert!(e.scores[2] > 0.0);
    }

    #[test]
    fn two_main_objectives_share_the_spike() {
        let e = offline_estimate(
            TaskKind::ObjectNav,
            "Look around the whole house and examine the objects you find.",
        );
        let p = &e.preference;
        assert!(
            (p[2] - 0.4).abs() < 1e-12 && (p[4] - 0.4).abs() < 1e-12,
            "{p:?} {:?}",
            e.scores
        );
        assert!((p[0] - 0.2 / 3.0).abs() < 1e-12);
    }

    #[test]
    fn intensity_changes_the_balance() {
        let plain = offline_estimate(TaskKind::ObjectNav, "Be careful and quick.");
        assert!((plain.scores[3] - plain.scores[0]).abs() < 1e-12);
        let strong = offline_estimate(TaskKind::ObjectNav, "Be extremely careful and quick.");
        assert!(strong.scores[3] > strong.scores[0]);
        assert_eq!(
            top(TaskKind::ObjectNav, "Be extremely careful and a bit quick."),
            S
        );
    }

    #[test]
    fn spiked_rule_matches_the_in_context_answers() {
        assert_eq!(
            spiked_from_scores(&[0.0, 0.0, 0.0, 3.0, 0.0]),
            vec![0.1, 0.1, 0.1, 0.6, 0.1]
        );
        let two = spiked_from_scores(&[0.0, 0.0, 2.0, 0.0, 1.8]);
        assert!((two[2] - 0.4).abs() < 1e-12 && (two[4] - 0.4).abs() < 1e-12);
        assert!((two[0] - 0.0666666).abs() < 1e-6);
        assert_eq!(spiked_from_scores(&[1.0, 3.0, -1.0]), vec![0.2, 0.6, 0.2]);
        assert_eq!(spiked_from_scores(&[0.0, 0.0]), vec![0.5, 0.5]);
        assert!(spiked_from_scores(&[]).is_empty());
    }

    #[test]
    fn stemmer_conflates_inflections() {
        for (a, b) in [
            ("explore", "exploring"),
            ("explored", "explores"),
            ("waste", "wasting"),
            ("hurried", "hurry"),
            ("quickly", "quick"),
            ("carefully", "careful"),
            ("running", "run"),
            ("bumped", "bump"),
            ("asleep", "sleeping"),
            ("woke", "waking"),
            ("rooms", "room"),
            ("rearranged", "rearrange"),
            ("boxes", "box"),
        ] {
            assert_eq!(stem(a), stem(b), "{a} vs {b}");
        }
        assert_ne!(stem("need"), stem("ne"));
        assert_eq!(stem("bring"), "bring");
    }

    #[test]
    fn deterministic_and_robust_to_odd_input() {
        for t in ["", "!!!", "ÄÖÜ ß 漢字", "n't n't no not", "'''", "a a a a"] {
            let a = offline_estimate(TaskKind::ObjectNav, t);
            assert_eq!(a, offline_estimate(TaskKind::ObjectNav, t));
            assert!((a.weights.as_slice().iter().sum::<f64>() - 1.0).abs() < 1e-12);
        }
    }
}
