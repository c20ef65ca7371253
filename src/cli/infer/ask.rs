//! Asking a person in the terminal: the two clips of a question are written as GIFs and the
//! answer is typed (`1` or `a`: the first, `2` or `b`: the second, `=`: no preference, `q`:
//! stop); a demonstration is driven with one key per action (`w` MoveAhead, `a` RotateLeft,
//! `d` RotateRight, `e` End, `u` LookUp, `j` LookDown, `q` stop), the current egocentric frame
//! written to a PNG before each step. Prompts go to stderr; stdout keeps the result.

use std::io::{BufRead, Write};
use std::path::PathBuf;

use crate::agents::Agent;
use crate::env::nav::NavEnv;
use crate::env::{EnvError, Obs};
use crate::eval::infer::{Clips, Frontend, Note};
use crate::prefs::session::{Answer, Question};
use crate::prefs::PrefsError;
use crate::task::episode::Episode;
use crate::task::Action;

/// Shows a session's note on stderr (progress only when not `quiet`).
pub(super) fn show_note(note: Note, quiet: bool) {
    match note {
        Note::Message(m) => eprintln!("{m}"),
        Note::Progress(m) if !quiet => eprintln!("{m}"),
        Note::Progress(_) => {}
    }
}

/// Announces demonstration `demo` (0-based) of `demos` on stderr.
pub(super) fn announce_demo(demo: usize, demos: usize, episode: &Episode) {
    eprintln!(
        "demonstration {}/{demos}: episode {} in house {}",
        demo + 1,
        episode.id,
        episode.house
    );
}

/// One line from stdin, trimmed; `None` at the end of input.
fn read_line() -> Option<String> {
    let mut line = String::new();
    match std::io::stdin().lock().read_line(&mut line) {
        Ok(0) | Err(_) => None,
        Ok(_) => Some(line.trim().to_string()),
    }
}

/// Prompts until a line parses; `None` when the person stops (`q`) or input ends.
fn prompt<T>(text: &str, parse: impl Fn(&str) -> Option<T>) -> Option<T> {
    loop {
        eprint!("{text}");
        let _ = std::io::stderr().flush();
        let line = read_line()?;
        if line == STOP_KEY {
            return None;
        }
        if let Some(v) = parse(&line) {
            return Some(v);
        }
        eprintln!("'{line}' is not one of the choices");
    }
}

/// A terminal answer: `1`/`a`, `2`/`b` or `=`.
pub(super) fn parse_answer(s: &str) -> Option<Answer> {
    match s {
        "1" | "a" | "A" => Some(Answer::A),
        "2" | "b" | "B" => Some(Answer::B),
        "=" | "0" | "e" => Some(Answer::Equal),
        _ => None,
    }
}

/// A person answering, or demonstrating, in the terminal.
pub(super) struct Terminal {
    /// Where a demonstration's current frame is written.
    frame: PathBuf,
    /// No progress notes.
    quiet: bool,
}

impl Terminal {
    /// A terminal front end writing demonstration frames to `frame` (a PNG path).
    pub(super) fn new(frame: PathBuf, quiet: bool) -> Self {
        Terminal { frame, quiet }
    }
}

impl Frontend for Terminal {
    fn note(&mut self, note: Note) {
        show_note(note, self.quiet);
    }

    fn demonstrator(
        &mut self,
        demo: usize,
        demos: usize,
        episode: &Episode,
    ) -> Result<Box<dyn Agent + '_>, std::io::Error> {
        announce_demo(demo, demos, episode);
        Ok(Box::new(Person::new(
            self.frame.clone(),
            episode.target.clone(),
        )))
    }

    fn judge(&mut self, clips: &Clips<'_>, q: &Question<'_>) -> Result<Answer, PrefsError> {
        let [a, b] = &clips.render(q)?.clips;
        let dir = clips.dir();
        eprintln!(
            "query {}/{}, pair {}/{} (episode {}): which trajectory do you prefer?\n  1: {}\n  2: {}",
            q.query + 1,
            q.queries,
            q.pair + 1,
            q.pairs,
            q.a.episode,
            dir.join(&a.gif).display(),
            dir.join(&b.gif).display()
        );
        prompt(
            "answer [1 first, 2 second, = no preference, q stop]: ",
            parse_answer,
        )
        .ok_or_else(|| PrefsError::Labeler("no answer (stopped or end of input)".into()))
    }
}

/// The key that stops a session, in the terminal and on the web page.
pub(super) const STOP_KEY: &str = "q";

/// The demonstration keys, in the official action order (module docs).
pub(super) const ACTION_KEYS: [(&str, Action); 6] = [
    ("w", Action::MoveAhead),
    ("a", Action::RotateLeft),
    ("d", Action::RotateRight),
    ("e", Action::End),
    ("u", Action::LookUp),
    ("j", Action::LookDown),
];

/// A demonstration key's action ([`ACTION_KEYS`]).
pub(super) fn parse_action(s: &str) -> Option<Action> {
    ACTION_KEYS.iter().find(|(k, _)| *k == s).map(|&(_, a)| a)
}

/// A person demonstrating in the terminal: each step's frame goes to `frame`, then a key.
pub(super) struct Person {
    frame: PathBuf,
    target: Option<String>,
    step: usize,
}

impl Person {
    /// A demonstrator seeing frames in `frame` (a PNG path), told the episode's target.
    pub(super) fn new(frame: PathBuf, target: Option<String>) -> Self {
        Person {
            frame,
            target,
            step: 0,
        }
    }
}

impl Agent for Person {
    fn name(&self) -> String {
        "person".into()
    }

    fn reset(&mut self, _seed: u64) {
        self.step = 0;
    }

    fn act(&mut self, _env: &mut NavEnv, obs: &Obs) -> Result<Action, EnvError> {
        crate::io::write_png(&self.frame, &obs.rgb, obs.width as u32, obs.height as u32)
            .map_err(|e| EnvError::Agent(e.to_string()))?;
        let goal = self
            .target
            .as_deref()
            .map_or_else(String::new, |t| format!(", find the {t}"));
        eprintln!(
            "step {}{goal}: frame in {}",
            self.step,
            self.frame.display()
        );
        self.step += 1;
        prompt(
            "action [w ahead, a left, d right, u up, j down, e end, q stop]: ",
            parse_action,
        )
        .ok_or_else(|| EnvError::Agent("the demonstration was stopped".into()))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn keys_map_to_answers_and_actions() {
        assert_eq!(parse_answer("1"), Some(Answer::A));
        assert_eq!(parse_answer("b"), Some(Answer::B));
        assert_eq!(parse_answer("="), Some(Answer::Equal));
        assert_eq!(parse_answer("3"), None);
        let keys: Vec<Option<Action>> = ["w", "a", "d", "e", "u", "j", "x"]
            .into_iter()
            .map(parse_action)
            .collect();
        let mut want: Vec<Option<Action>> = Action::ALL.map(Some).to_vec();
        want.push(None);
        assert_eq!(keys, want);
    }
}
