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
//!   `any`, `the`, `my`). A word with no match that misspells a cue word of five letters or more
//!   by one letter (same first letter; a changed or swapped letter only from six letters on)
//!   counts as that cue, unless it is a common word of its own (`quite`, `wonder`, …).
//! * **Cues** (the `lexicon` module) carry signed scores per objective and a polarity: *topic*
//!   cues (harms and costs: `bump`, `scrape`, `detour`, `waste time`) count whatever the
//!   negation (`don't bump into the sofa` is about safety); *desire* cues (wishes and
//!   activities: `rush`, `explore`, `every room`) flip under negation; *state* cues (`urgent`,
//!   `fragile`, `asleep`) flip only under a negation at most two words before them with no cue
//!   between (`not urgent`, `nothing fragile`, but not `don't wake the sleeping baby`).
//! * **Operators and their scope.** No scope crosses a clause break or a word such as `and`,
//!   `so`, `because`, `just`. A *negator* (`not, no, never, without, avoid, nothing`, any `n't`
//!   word) reaches the next four words; a *minimiser* (`as little, as few, less, fewer,
//!   minimise, reduce`) acts as a negator four words both ways (`explore as little as
//!   possible`, and `as little time as possible` is about time efficiency, a cost). A negator
//!   followed within two words by a word of caring (`care, mind, worry, bother, need, have to,
//!   matter, important, necessary, priority, concern`) becomes an *indifference*, which turns
//!   every cue in its scope into negative evidence for its objective (`never mind the bumps`,
//!   `no need to be careful`, `I don't mind if it takes longer`): forward six words for verbs
//!   that take an object, backward four for predicates (`speed is not important`), forward after
//!   a dummy subject (`it doesn't matter how long it takes`). `ignore`, `regardless of`,
//!   `… is fine`, `… can wait` are indifferences of their own.
//! * **Intensity.** `very, really, extra, extremely, especially, absolutely, above all, most`
//!   multiply the next cue within three tokens (×1.5, ×2 for the strongest), `slightly,
//!   somewhat, a bit, a little` halve it.
//! * **Weights** ([`spiked_from_scores`], the rule of the in-context examples): the top
//!   objective gets 0.6 and the others share 0.4; if the runner-up scores at least 0.75 of the
//!   top, both get 0.4 and the others share 0.2. The others share in parts of 1, or
//!   `1 / (1 + |s|)` for a negative score `s`, so a de-emphasised objective gets the least; with
//!   no positive score all share the whole (uniform without any evidence).
//!
//! FleeNav answers in `[TE, HE, S]` and has no path- or object-exploration objective, so path
//! cues (battery, detour, …) count as time efficiency and object cues as house exploration.

use std::sync::OnceLock;

use serde::{Deserialize, Serialize};

use super::language_space;
use super::lexicon::{
    irregular, Polarity, Reach, Role, CLAUSE_WORDS, DUMMY_SUBJECTS, FILLERS, LEXICON, NOT_TYPOS,
    SCOPE_STOPS,
};
use crate::task::{Objective, TaskKind, Weights};

use Objective::{
    HouseExploration as HE, ObjectExploration as OE, PathEfficiency as PE, TimeEfficiency as TE,
};

/// Most words a negator and the word of caring after it may have between them
/// (`isn't a priority`, `don't really care`).
const ATTITUDE_GAP: usize = 2;
/// How many tokens after a negator it still applies to (before it, for a backward one).
const NEGATION_SCOPE: usize = 4;
/// How many tokens after a negator a state cue is still reversed by it.
const STATE_SCOPE: usize = 2;
/// How many tokens after (before) an indifference it applies to.
const INDIFFERENCE_SCOPE: (usize, usize) = (6, 4);
/// How many tokens after an intensifier it still applies to.
const INTENSITY_SCOPE: usize = 3;
/// Runner-up share of the top score above which two objectives get 0.4 each.
const TWO_WAY_RATIO: f64 = 0.75;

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

/// Whether `word` is `cue` with one letter added or dropped (with six letters or more, also
/// one changed, or two neighbours swapped), the first letter kept: a misspelt cue word.
fn one_edit(word: &str, cue: &str) -> bool {
    let (w, c) = (word.as_bytes(), cue.as_bytes());
    if c.len() < 5 || w.first() != c.first() || w == c {
        return false;
    }
    let p = w.iter().zip(c).take_while(|(x, y)| x == y).count();
    match w.len() as isize - c.len() as isize {
        1 => w[p + 1..] == c[p..],
        -1 => w[p..] == c[p + 1..],
        0 if c.len() >= 6 => {
            w[p + 1..] == c[p + 1..]
                || (p + 1 < w.len()
                    && w[p] == c[p + 1]
                    && w[p + 1] == c[p]
                    && w[p + 2..] == c[p + 2..])
        }
        _ => false,
    }
}

/// The single-word cue a word of at least four letters misspells ([`one_edit`] of its stem),
/// unless it is a common word of its own ([`NOT_TYPOS`]).
fn misspelt_cue(raw: &str, stem: &str) -> Option<&'static Entry> {
    if stem.len() < 4 || NOT_TYPOS.contains(&raw) {
        return None;
    }
    lexicon().iter().find(|e| {
        matches!(e.role, Role::Cue(_, effects) if !effects.is_empty())
            && e.stems.len() == 1
            && one_edit(stem, &e.stems[0])
    })
}

/// A recognised stretch of the instruction: tokens `start..end` and what it does.
#[derive(Debug, Clone, Copy)]
struct Item {
    start: usize,
    end: usize,
    role: Role,
    phrase: &'static str,
}

/// The negator a word of caring at `at` would turn into indifference: the last negator,
/// at most [`ATTITUDE_GAP`] words before, with only intensifiers after it.
fn pending_negator(items: &[Item], at: usize) -> Option<usize> {
    let n = items
        .iter()
        .rposition(|it| !matches!(it.role, Role::Intensifier(_)))?;
    (matches!(items[n].role, Role::Negator(_)) && at - items[n].end <= ATTITUDE_GAP).then_some(n)
}

/// Pass 1: the longest lexicon match at each word (else a misspelt cue word, else an `n't`
/// word as a negator); a negator followed by a word of caring becomes an indifference
/// ([`Role::Attitude`]).
fn scan(tokens: &[Token]) -> Vec<Item> {
    let mut items: Vec<Item> = Vec::new();
    let mut i = 0;
    while i < tokens.len() {
        let Token::Word { raw, stem } = &tokens[i] else {
            i += 1;
            continue;
        };
        let negator = pending_negator(&items, i);
        // after a negator a word of caring wins over a longer cue (`don't mind the noise`)
        let longest = |attitudes_only: bool| {
            lexicon()
                .iter()
                .filter(|e| !attitudes_only || matches!(e.role, Role::Attitude { .. }))
                .find_map(|e| match_at(tokens, i, &e.stems).map(|end| (e, end)))
        };
        let found = negator
            .and_then(|_| longest(true))
            .or_else(|| longest(false))
            .or_else(|| misspelt_cue(raw, stem).map(|e| (e, i + 1)));
        let item = match found {
            Some((e, end)) => Item {
                start: i,
                end,
                role: e.role,
                phrase: e.phrase,
            },
            None if is_negation_word(raw) => Item {
                start: i,
                end: i + 1,
                role: Role::Negator(Reach::Forward),
                phrase: "n't",
            },
            None => {
                i += 1;
                continue;
            }
        };
        i = item.end;
        match (item.role, negator) {
            (Role::Attitude { predicate }, Some(n)) => {
                let start = items[n].start;
                let dummy = tokens[start.saturating_sub(2)..start].iter().any(|t| {
                    matches!(t, Token::Word { raw, .. } if DUMMY_SUBJECTS.contains(&raw.as_str()))
                });
                let reach = if predicate && !dummy {
                    Reach::Backward
                } else {
                    Reach::Forward
                };
                items.truncate(n);
                items.push(Item {
                    start,
                    end: item.end,
                    role: Role::Indifference(reach),
                    phrase: item.phrase,
                });
            }
            _ => items.push(item),
        }
    }
    items
}

/// Whether `op` reaches `cue`: within `scope = (after, before)` tokens in the directions of
/// `reach`, with no clause break or [`SCOPE_STOPS`] word between.
fn reaches(tokens: &[Token], op: &Item, reach: Reach, cue: &Item, scope: (usize, usize)) -> bool {
    let forward =
        reach != Reach::Backward && op.end <= cue.start && cue.start + 1 - op.end <= scope.0;
    let backward =
        reach != Reach::Forward && cue.end <= op.start && op.start + 1 - cue.end <= scope.1;
    let between = if forward {
        op.end..cue.start
    } else if backward {
        cue.end..op.start
    } else {
        return false;
    };
    !tokens[between].iter().any(|t| match t {
        Token::Break => true,
        Token::Word { raw, .. } => SCOPE_STOPS.contains(&raw.as_str()),
    })
}

/// How the operators around the cue `items[c]` change it: (reversed, de-emphasised).
fn modifiers(tokens: &[Token], items: &[Item], c: usize, polarity: Polarity) -> (bool, bool) {
    let cue = &items[c];
    let reversed = items
        .iter()
        .enumerate()
        .any(|(n, op)| match (op.role, polarity) {
            (Role::Negator(_), Polarity::State) => {
                // only a negation right before the state, with no other cue between
                n < c
                    && items[n + 1..c]
                        .iter()
                        .all(|it| !matches!(it.role, Role::Cue(..)))
                    && reaches(tokens, op, Reach::Forward, cue, (STATE_SCOPE, 0))
            }
            (Role::Negator(reach), _) => {
                reaches(tokens, op, reach, cue, (NEGATION_SCOPE, NEGATION_SCOPE))
            }
            _ => false,
        });
    let deemphasised = items.iter().any(|op| {
        matches!(op.role, Role::Indifference(reach) if reaches(tokens, op, reach, cue, INDIFFERENCE_SCOPE))
    });
    (reversed, deemphasised)
}

/// A cue found in the instruction.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct CueMatch {
    /// The lexicon phrase.
    pub cue: String,
    /// The objective it scores.
    pub objective: Objective,
    /// Its contribution after negation, indifference and intensity.
    pub score: f64,
    /// Whether a negation or a minimiser was in scope.
    pub negated: bool,
    /// Whether an indifference was in scope (the cue then lowers its objective).
    #[serde(default)]
    pub deemphasised: bool,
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

/// The in-context rule, extended to negative evidence: the main objective gets 0.6, or two get
/// 0.4 each when the runner-up scores at least 0.75 of the top (K ≥ 3); the others share the
/// rest in parts of 1, or `1 / (1 + |s|)` for a negative score `s`, so a de-emphasised
/// objective gets less than a neutral one. Without a positive score nobody gets a head share
/// (uniform when no score is negative either). Ties go to the earlier objective.
pub fn spiked_from_scores(scores: &[f64]) -> Vec<f64> {
    let k = scores.len();
    if k == 0 {
        return Vec::new();
    }
    let mut order: Vec<usize> = (0..k).collect();
    order.sort_by(|&a, &b| scores[b].total_cmp(&scores[a]).then(a.cmp(&b)));
    let (top, second) = (scores[order[0]], scores[order[1.min(k - 1)]]);
    let (heads, head_weight) = if top <= 0.0 || k == 1 {
        (0, 0.0)
    } else if k >= 3 && second > 0.0 && second >= TWO_WAY_RATIO * top {
        (2, 0.4)
    } else {
        (1, 0.6)
    };
    let part = |s: f64| if s < 0.0 { 1.0 / (1.0 - s) } else { 1.0 };
    let rest = 1.0 - heads as f64 * head_weight;
    let parts: f64 = order[heads..].iter().map(|&i| part(scores[i])).sum();
    let mut w = vec![head_weight; k];
    for &i in &order[heads..] {
        w[i] = rest * part(scores[i]) / parts;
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
    let items = scan(&tokens);
    let mut scores = vec![0.0; objectives.len()];
    let mut cues = Vec::new();
    // an intensifier applies to the next cue only; a negation to its whole scope
    let mut intensity: Option<(Item, f64)> = None;
    for (c, item) in items.iter().enumerate() {
        let (polarity, effects) = match item.role {
            Role::Intensifier(f) => {
                intensity = Some((*item, f));
                continue;
            }
            Role::Cue(polarity, effects) => (polarity, effects),
            _ => continue,
        };
        let factor = intensity
            .take()
            .filter(|(op, _)| reaches(&tokens, op, Reach::Forward, item, (INTENSITY_SCOPE, 0)))
            .map_or(1.0, |(_, f)| f);
        let (negated, deemphasised) = modifiers(&tokens, &items, c, polarity);
        for &(objective, base) in effects {
            let Some(j) = slot(objective) else { continue };
            let score = factor
                * if deemphasised {
                    -base.abs()
                } else if negated && polarity != Polarity::Topic {
                    -base
                } else {
                    base
                };
            scores[j] += score;
            cues.push(CueMatch {
                cue: item.phrase.to_string(),
                objective: objectives[j],
                score,
                negated,
                deemphasised,
            });
        }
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
    use crate::task::Objective::Safety as S;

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
        // "no rush" lowers time efficiency below the others, which share the rest
        let e = offline_estimate(TaskKind::ObjectNav, "There's no rush.");
        assert!(e.scores[0] < 0.0);
        let p = &e.preference;
        assert!(
            p[1..].iter().all(|&v| (v - p[1]).abs() < 1e-12 && v > p[0]),
            "{p:?}"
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
        // negative evidence: a part of 1 / (1 + 1) against 1 of the rest's 0.4
        let neg = spiked_from_scores(&[1.0, 3.0, -1.0]);
        for (a, b) in neg.iter().zip([0.4 * 2.0 / 3.0, 0.6, 0.4 / 3.0]) {
            assert!((a - b).abs() < 1e-12, "{neg:?}");
        }
        let only_negative = spiked_from_scores(&[0.0, -2.0, 0.0]);
        for (a, b) in only_negative.iter().zip([3.0 / 7.0, 1.0 / 7.0, 3.0 / 7.0]) {
            assert!((a - b).abs() < 1e-12, "{only_negative:?}");
        }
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

    /// Objectives named by their codes in `testdata/instructions.tsv`.
    fn objective_code(code: &str) -> Objective {
        match code {
            "TE" => TE,
            "PE" => PE,
            "HE" => HE,
            "S" => S,
            "OE" => OE,
            other => panic!("unknown objective code {other:?}"),
        }
    }

    /// Why the estimate misses one expectation (`top=…` / `low=…`), if it does.
    fn miss(objectives: &[Objective], p: &[f64], expectation: &str) -> Option<String> {
        let (kind, codes) = expectation
            .split_once('=')
            .unwrap_or_else(|| panic!("bad expectation {expectation:?}"));
        let extreme = match kind {
            "top" => p.iter().copied().fold(f64::NEG_INFINITY, f64::max),
            "low" => p.iter().copied().fold(f64::INFINITY, f64::min),
            other => panic!("unknown expectation {other:?}"),
        };
        let at: Vec<Objective> = (0..p.len())
            .filter(|&i| (p[i] - extreme).abs() < 1e-12)
            .map(|i| objectives[i])
            .collect();
        let ok = if codes.contains('|') {
            let allowed: Vec<Objective> = codes.split('|').map(objective_code).collect();
            at.iter().all(|o| allowed.contains(o))
        } else {
            let mut want: Vec<Objective> = codes.split('+').map(objective_code).collect();
            want.sort_by_key(|o| objectives.iter().position(|x| x == o));
            at == want
        };
        (!ok).then(|| format!("{expectation} but {kind} is {at:?}"))
    }

    #[test]
    fn the_instruction_set_gets_the_expected_objectives() {
        let data = include_str!("testdata/instructions.tsv");
        let mut misses = Vec::new();
        let mut total = 0;
        for line in data
            .lines()
            .filter(|l| !l.starts_with('#') && !l.trim().is_empty())
        {
            let mut fields = line.splitn(3, '\t');
            let (task, expect, text) = match (fields.next(), fields.next(), fields.next()) {
                (Some(t), Some(e), Some(x)) => (t, e, x),
                _ => panic!("malformed line {line:?}"),
            };
            let task = match task {
                "objectnav" => TaskKind::ObjectNav,
                "fleenav" => TaskKind::FleeNav,
                other => panic!("unknown task {other:?}"),
            };
            total += 1;
            let e = offline_estimate(task, text);
            let objectives = language_space(task).objectives();
            let why: Vec<String> = expect
                .split(';')
                .filter_map(|x| miss(objectives, &e.preference, x))
                .collect();
            if !why.is_empty() {
                let cues: Vec<String> = e
                    .cues
                    .iter()
                    .map(|c| format!("{}:{:?}={:+.2}", c.cue, c.objective, c.score))
                    .collect();
                misses.push(format!(
                    "{task:?} {text:?}: {} (weights {:?}, cues {})",
                    why.join("; "),
                    e.preference,
                    cues.join(" ")
                ));
            }
        }
        assert!(total >= 40, "only {total} instructions");
        eprintln!(
            "offline language estimator: {}/{total} instructions as expected",
            total - misses.len()
        );
        assert!(
            misses.is_empty(),
            "{} misses:\n{}",
            misses.len(),
            misses.join("\n")
        );
    }
}
