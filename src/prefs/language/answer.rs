//! Parsing a language model's answer into a weight vector (`docs/preferences.md#language`,
//! our rules).
//!
//! 1. Find the last `Answer:` marker (case-insensitive, spaces or `*` allowed before the colon,
//!    so `**Answer**:` counts). If there is one, take the last complete top-level `[...]` list
//!    after it; if there is none after it, that is [`AnswerError::NoList`]. Only when the text
//!    has no marker at all does the parser fall back to the last complete top-level list
//!    anywhere (models often drop the label but end with the list).
//! 2. Nested brackets inside the list are flattened (`[[0.6, 0.1, …]]` is one list of numbers).
//!    Items are separated by commas, semicolons or whitespace; quotes around an item are
//!    ignored, a trailing `%` divides by 100, and any form Rust's `f64` parser accepts is a
//!    number (so `6e-1` and `+0.2` work). NaN and infinities are rejected.
//! 3. There must be exactly K numbers; negatives are clamped to 0 and the vector is
//!    renormalised to sum 1, which fails if everything is zero.

/// Why an answer could not be turned into weights.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum AnswerError {
    /// No complete bracketed list where one was expected.
    #[error("no bracketed list found after \"Answer:\" (or anywhere, without the marker)")]
    NoList,
    /// An item of the list is not a number.
    #[error("list item {item:?} is not a number")]
    NotANumber {
        /// The item as written.
        item: String,
    },
    /// An item is NaN or infinite.
    #[error("list item {item:?} is not a finite number")]
    NotFinite {
        /// The item as written.
        item: String,
    },
    /// The list has the wrong number of items.
    #[error("the answer lists {got} weights, expected {expected}")]
    WrongLength {
        /// K.
        expected: usize,
        /// Items found.
        got: usize,
    },
    /// Every weight is zero or negative.
    #[error("all weights are zero after clamping negatives")]
    AllZero,
}

/// Byte offset just after the last `Answer:` marker, if any.
fn last_marker_end(text: &str) -> Option<usize> {
    let lower = text.to_ascii_lowercase();
    let mut best = None;
    let mut from = 0;
    while let Some(pos) = lower[from..].find("answer") {
        let start = from + pos;
        let rest = &lower[start + "answer".len()..];
        let skipped = rest.len() - rest.trim_start_matches([' ', '\t', '*']).len();
        if rest[skipped..].starts_with(':') {
            best = Some(start + "answer".len() + skipped + 1);
        }
        from = start + "answer".len();
    }
    best
}

/// The content (without the outer brackets) of the last complete top-level `[...]` span.
fn last_list(text: &str) -> Option<&str> {
    let mut depth = 0usize;
    let mut open = 0;
    let mut last = None;
    for (i, ch) in text.char_indices() {
        match ch {
            '[' => {
                if depth == 0 {
                    open = i;
                }
                depth += 1;
            }
            ']' if depth > 0 => {
                depth -= 1;
                if depth == 0 {
                    last = Some(&text[open + 1..i]);
                }
            }
            _ => {}
        }
    }
    last
}

fn parse_item(raw: &str) -> Result<f64, AnswerError> {
    let item = raw.trim_matches(['"', '\'', '`']);
    let (number, scale) = match item.strip_suffix('%') {
        Some(n) => (n, 0.01),
        None => (item, 1.0),
    };
    let v: f64 = number.parse().map_err(|_| AnswerError::NotANumber {
        item: raw.to_string(),
    })?;
    if !v.is_finite() {
        return Err(AnswerError::NotFinite {
            item: raw.to_string(),
        });
    }
    Ok(v * scale)
}

/// Parses a model's reply into `k` weights that sum to 1 (module docs for the rules).
///
/// # Errors
/// [`AnswerError`]: no list, a non-number or non-finite item, the wrong count, or all zeros.
pub fn parse_answer(text: &str, k: usize) -> Result<Vec<f64>, AnswerError> {
    let region = match last_marker_end(text) {
        Some(end) => &text[end..],
        None => text,
    };
    let list = last_list(region).ok_or(AnswerError::NoList)?;
    let values = list
        .split(|c: char| c == ',' || c == ';' || c == '[' || c == ']' || c.is_whitespace())
        .filter(|s| !s.is_empty())
        .map(parse_item)
        .collect::<Result<Vec<f64>, _>>()?;
    if values.len() != k {
        return Err(AnswerError::WrongLength {
            expected: k,
            got: values.len(),
        });
    }
    let clamped: Vec<f64> = values.iter().map(|v| v.max(0.0)).collect();
    let sum: f64 = clamped.iter().sum();
    if sum <= 0.0 {
        return Err(AnswerError::AllZero);
    }
    Ok(clamped.iter().map(|v| v / sum).collect())
}

#[cfg(test)]
mod tests {
    use super::*;

    fn close(a: &[f64], b: &[f64]) -> bool {
        a.len() == b.len() && a.iter().zip(b).all(|(x, y)| (x - y).abs() < 1e-9)
    }

    #[test]
    fn well_formed_answers() {
        let w = parse_answer("Answer: [0.1, 0.1, 0.1, 0.6, 0.1]", 5).unwrap();
        assert!(close(&w, &[0.1, 0.1, 0.1, 0.6, 0.1]));
        // renormalised, text after the list ignored, marker case-insensitive
        let w = parse_answer(
            "Rationale: speed.\nANSWER: [2, 1, 1] -- hope this helps!",
            3,
        )
        .unwrap();
        assert!(close(&w, &[0.5, 0.25, 0.25]));
        let w = parse_answer("**Answer**: [0.2,0.4,0.4]", 3).unwrap();
        assert!(close(&w, &[0.2, 0.4, 0.4]));
        // whitespace-separated and scientific notation
        let w = parse_answer("Answer: [6e-1 2E-1 2e-1]", 3).unwrap();
        assert!(close(&w, &[0.6, 0.2, 0.2]));
        // percentages and quoted items
        let w = parse_answer("Answer: [\"60%\", '20%', 20%]", 3).unwrap();
        assert!(close(&w, &[0.6, 0.2, 0.2]));
    }

    #[test]
    fn picks_the_last_list_after_the_last_marker() {
        let text = "Rationale: I compared [0.2, 0.2, 0.6] with others.\n\
                    Answer: [0.6, 0.2, 0.2]";
        assert!(close(&parse_answer(text, 3).unwrap(), &[0.6, 0.2, 0.2]));
        let two = "Answer: [0.6, 0.2, 0.2]\nAnswer: [0.2, 0.2, 0.6]";
        assert!(close(&parse_answer(two, 3).unwrap(), &[0.2, 0.2, 0.6]));
        // several lists after the marker: the last one
        let several = "Answer: first [1, 0, 0], finally [0, 1, 0]";
        assert!(close(&parse_answer(several, 3).unwrap(), &[0.0, 1.0, 0.0]));
        // a list before the marker is not used when the marker has none
        assert_eq!(
            parse_answer("[0.2, 0.2, 0.6]\nAnswer: I am not sure.", 3),
            Err(AnswerError::NoList)
        );
    }

    #[test]
    fn missing_marker_falls_back_to_the_last_list() {
        let w = parse_answer("I'd say [0.1, 0.1, 0.8] or maybe [0.2, 0.6, 0.2].", 3).unwrap();
        assert!(close(&w, &[0.2, 0.6, 0.2]));
        assert_eq!(parse_answer("no list here", 3), Err(AnswerError::NoList));
    }

    #[test]
    fn nested_and_unbalanced_brackets() {
        let w = parse_answer("Answer: [[0.6, 0.2], [0.2]]", 3).unwrap();
        assert!(close(&w, &[0.6, 0.2, 0.2]));
        // an unclosed list is not a list; the earlier complete one is used
        let w = parse_answer("Answer: [0.5, 0.5, 0] and then [0.3, 0.3", 3).unwrap();
        assert!(close(&w, &[0.5, 0.5, 0.0]));
        assert_eq!(
            parse_answer("Answer: [0.3, 0.3, 0.4", 3),
            Err(AnswerError::NoList)
        );
        // a stray closing bracket is ignored
        let w = parse_answer("Answer: ] [1, 1, 2]", 3).unwrap();
        assert!(close(&w, &[0.25, 0.25, 0.5]));
    }

    #[test]
    fn negatives_are_clamped() {
        let w = parse_answer("Answer: [-0.2, 0.5, 0.5]", 3).unwrap();
        assert!(close(&w, &[0.0, 0.5, 0.5]));
        assert_eq!(
            parse_answer("Answer: [-1, 0, -0]", 3),
            Err(AnswerError::AllZero)
        );
        assert_eq!(
            parse_answer("Answer: [0, 0, 0]", 3),
            Err(AnswerError::AllZero)
        );
    }

    #[test]
    fn malformed_answers_are_typed_errors() {
        assert_eq!(
            parse_answer("Answer: [0.5, 0.5]", 3),
            Err(AnswerError::WrongLength {
                expected: 3,
                got: 2
            })
        );
        assert_eq!(
            parse_answer("Answer: [0.2, 0.2, 0.2, 0.2]", 3),
            Err(AnswerError::WrongLength {
                expected: 3,
                got: 4
            })
        );
        assert_eq!(
            parse_answer("Answer: []", 3),
            Err(AnswerError::WrongLength {
                expected: 3,
                got: 0
            })
        );
        assert!(matches!(
            parse_answer("Answer: [0.5, NaN, 0.5]", 3),
            Err(AnswerError::NotFinite { .. })
        ));
        assert!(matches!(
            parse_answer("Answer: [0.5, inf, 0.5]", 3),
            Err(AnswerError::NotFinite { .. })
        ));
        assert!(matches!(
            parse_answer("Answer: [high, low, low]", 3),
            Err(AnswerError::NotANumber { item }) if item == "high"
        ));
        assert!(matches!(
            parse_answer("Answer: [0.6, 0.2, 0.2x]", 3),
            Err(AnswerError::NotANumber { .. })
        ));
    }

    #[test]
    fn adversarial_text_does_not_panic() {
        let nasty = [
            "Answer:",
            "Answer: [",
            "]]]][[[",
            "answer answer: answer:: [1,2,3]",
            "Answer: [ , , ]",
            "Ответ: [0.5, 0.5, 0] Answer: [0.3, 0.3, 0.4] ✓",
            "Answer: [1e400, 0, 0]",
            "Answer: [0.1,,0.2,,0.7]",
        ];
        for t in nasty {
            let _ = parse_answer(t, 3);
        }
        let w = parse_answer("Ответ: [0.5, 0.5, 0] Answer: [0.3, 0.3, 0.4] ✓", 3).unwrap();
        assert!(close(&w, &[0.3, 0.3, 0.4]));
        assert!(close(
            &parse_answer("Answer: [0.1,,0.2,,0.7]", 3).unwrap(),
            &[0.1, 0.2, 0.7]
        ));
        assert!(matches!(
            parse_answer("Answer: [1e400, 0, 0]", 3),
            Err(AnswerError::NotFinite { .. })
        ));
    }
}
