//! Asking a person in the terminal: the two clips of a question are written as GIFs and the
//! answer is typed (`1` or `a`: the first, `2` or `b`: the second, `=`: no preference, `q`:
//! stop); a demonstration is driven with one key per action (`w` MoveAhead, `a` RotateLeft,
//! `d` RotateRight, `e` End, `u` LookUp, `j` LookDown, `q` stop), the current egocentric frame
//! written to a PNG before each step. Prompts go to stderr; stdout keeps the result.

use std::cell::RefCell;
use std::io::{BufRead, Write};
use std::path::{Path, PathBuf};

use crate::agents::Agent;
use crate::env::nav::NavEnv;
use crate::env::{EnvError, Obs};
use crate::eval::source::PolicyRollouts;
use crate::prefs::session::{Answer, Judge, Question};
use crate::prefs::{PrefSpace, PrefsError};
use crate::render::film::{gif, trajectory_frames};
use crate::task::Action;

/// Frames per clip (about; every `len/24`-th pose plus the last).
const CLIP_FRAMES: usize = 24;
/// Delay between clip frames, ms.
const CLIP_DELAY_MS: u32 = 250;

/// Renders the two trajectories of a question as GIFs into a folder.
pub(super) struct Clips<'a> {
    rollouts: &'a RefCell<PolicyRollouts>,
    space: PrefSpace,
    dir: PathBuf,
    size: u32,
}

impl<'a> Clips<'a> {
    /// Clips of `rollouts`' trajectories into `dir` (created), `size × size` frames.
    pub(super) fn new(
        rollouts: &'a RefCell<PolicyRollouts>,
        space: PrefSpace,
        dir: PathBuf,
        size: u32,
    ) -> std::io::Result<Self> {
        std::fs::create_dir_all(&dir)?;
        Ok(Clips {
            rollouts,
            space,
            dir,
            size,
        })
    }

    /// The folder the clips are written to.
    pub(super) fn dir(&self) -> &Path {
        &self.dir
    }

    /// Writes `q{query}-p{pair}-a.gif` and `…-b.gif` and returns their file names.
    pub(super) fn render(&self, q: &Question<'_>) -> Result<[String; 2], PrefsError> {
        let fail = |e: String| PrefsError::Labeler(format!("could not film the trajectories: {e}"));
        let mut names = [String::new(), String::new()];
        for (name, (tag, shown)) in names.iter_mut().zip([("a", q.a), ("b", q.b)]) {
            let weights = self.space.to_weights(&shown.weights)?;
            let mut rollouts = self.rollouts.borrow_mut();
            let episode = rollouts.episode(shown.episode).clone();
            let rec = rollouts
                .record(&weights, shown.episode)
                .map_err(|e| fail(e.to_string()))?
                .clone();
            let house = rollouts
                .bank()
                .get(&rec.house)
                .map_err(|e| fail(e.to_string()))?;
            drop(rollouts);
            let goals = house.ctx.object_indices(&episode.goal_ids);
            let frames = trajectory_frames(
                &house.world,
                &rec.trajectory,
                &goals,
                self.size,
                CLIP_FRAMES,
            )
            .map_err(|e| fail(e.to_string()))?;
            let bytes = gif(&frames, CLIP_DELAY_MS).map_err(|e| fail(e.to_string()))?;
            *name = format!("q{}-p{}-{tag}.gif", q.query, q.pair);
            crate::io::write_atomic(&self.dir.join(&*name), &bytes)
                .map_err(|e| fail(e.to_string()))?;
        }
        Ok(names)
    }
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

/// A person answering in the terminal.
pub(super) struct Terminal<'a> {
    clips: Clips<'a>,
}

impl<'a> Terminal<'a> {
    pub(super) fn new(clips: Clips<'a>) -> Self {
        Terminal { clips }
    }
}

impl Judge for Terminal<'_> {
    fn judge(&mut self, q: &Question<'_>) -> Result<Answer, PrefsError> {
        let [a, b] = self.clips.render(q)?;
        let dir = self.clips.dir();
        eprintln!(
            "query {}/{}, pair {}/{} (episode {}): which trajectory do you prefer?\n  1: {}\n  2: {}",
            q.query + 1,
            q.queries,
            q.pair + 1,
            q.pairs,
            q.a.episode,
            dir.join(a).display(),
            dir.join(b).display()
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
