//! `eval::infer::run` driven from a test: a scripted front end answers questions about real
//! rollouts on the `cli_eval` fixture, sees each question's clips and maps, stops part way,
//! and the rerun resumes to the uninterrupted result.

use super::cli_eval::setup;
use promptnav::agents::{Agent, RandomAgent};
use promptnav::env::bank::HouseBank;
use promptnav::env::nav::EnvConfig;
use promptnav::eval::infer::{
    run, Clips, Frontend, Method, Note, QuestionClips, SessionConfig, SessionError,
};
use promptnav::eval::source::PolicyRollouts;
use promptnav::mjcf::robot::Robot;
use promptnav::prefs::session::{Answer, Question};
use promptnav::prefs::PrefsError;
use promptnav::task::episode::{read_episodes, Episode};
use promptnav::task::TaskKind;
use std::path::Path;

/// Answers from a script, then stops; keeps what it was shown and told.
struct Scripted {
    answers: Vec<Answer>,
    asked: Vec<(usize, QuestionClips)>,
    notes: Vec<Note>,
}

impl Scripted {
    fn new(answers: &[Answer]) -> Self {
        Scripted {
            answers: answers.to_vec(),
            asked: Vec::new(),
            notes: Vec::new(),
        }
    }
}

impl Frontend for Scripted {
    fn note(&mut self, note: Note) {
        self.notes.push(note);
    }

    fn judge(&mut self, clips: &Clips<'_>, q: &Question<'_>) -> Result<Answer, PrefsError> {
        let shown = clips.render(q)?;
        for c in &shown.clips {
            assert!(clips.dir().join(&c.gif).exists(), "{}", c.gif);
            assert!(image::open(clips.dir().join(&c.map)).is_ok(), "{}", c.map);
        }
        let n = self.asked.len();
        self.asked.push((q.query, shown));
        self.answers
            .get(n)
            .copied()
            .ok_or_else(|| PrefsError::Labeler("the person closed the page".into()))
    }

    fn demonstrator(
        &mut self,
        _demo: usize,
        _demos: usize,
        _episode: &Episode,
    ) -> Result<Box<dyn Agent + '_>, std::io::Error> {
        panic!("a pairwise session asks for no demonstration")
    }
}

/// The random policy's cached rollouts over the fixture's episodes, 64 × 64.
fn rollouts(dir: &Path, out: &Path) -> PolicyRollouts {
    let episodes = read_episodes(&dir.join("episodes.jsonl")).unwrap();
    std::fs::create_dir_all(out).unwrap();
    let env = EnvConfig {
        width: 64,
        height: 64,
        ..EnvConfig::default()
    };
    PolicyRollouts::new(
        HouseBank::from_dir(dir, Robot::builtin()),
        TaskKind::ObjectNav,
        env,
        Box::new(RandomAgent::default()),
        "random",
        "custom:infer-session-test",
        episodes,
        5,
        Some(&out.join("rollouts.jsonl")),
    )
    .unwrap()
    .0
}

fn config(out: &Path) -> SessionConfig {
    SessionConfig {
        method: Method::Pairwise,
        n: 4,
        m: 1,
        alpha: 0.5,
        seed: 5,
        episodes: "episodes.jsonl".into(),
        user: None,
        clip_size: 32,
        out: out.to_path_buf(),
    }
}

#[test]
fn a_stopped_session_resumes_to_the_uninterrupted_result() {
    let dir = tempfile::tempdir().unwrap();
    setup(dir.path());
    let answers = [Answer::A, Answer::B, Answer::Equal, Answer::A];
    // the uninterrupted session: every question shows the episode's target and figures that
    // match the recorded rollouts
    let full_out = dir.path().join("full");
    let mut person = Scripted::new(&answers);
    let full = run(
        &config(&full_out),
        rollouts(dir.path(), &full_out),
        &mut person,
    )
    .unwrap();
    let queries: Vec<usize> = person.asked.iter().map(|(q, _)| *q).collect();
    assert_eq!(queries, [0, 1, 2, 3]);
    let targets: Vec<Option<&str>> = person
        .asked
        .iter()
        .map(|(_, s)| s.target.as_deref())
        .collect();
    // query i plays episode i, cycling over the fixture's three
    assert_eq!(
        targets,
        [Some("Vase"), Some("Mug"), Some("Vase"), Some("Vase")]
    );
    let records = promptnav::eval::record::read_records(&full_out.join("rollouts.jsonl"))
        .unwrap()
        .records;
    for (_, shown) in &person.asked {
        for c in &shown.clips {
            assert!(
                records.iter().any(|r| r.episode_id == shown.episode
                    && r.episode_length == c.steps
                    && r.collisions == c.collisions
                    && r.path_length == c.path_length_m),
                "{c:?}"
            );
        }
    }
    assert_eq!(full.result.answers, 4);
    assert_eq!(full.result.method, "pairwise");
    assert!(full_out.join("result.json").exists());

    // a person who answers two questions and closes the page: both are saved
    let out = dir.path().join("part");
    let mut person = Scripted::new(&answers[..2]);
    let err = run(&config(&out), rollouts(dir.path(), &out), &mut person).unwrap_err();
    match &err {
        SessionError::Stopped { saved: 2, .. } => {}
        e => panic!("{e}"),
    }
    assert!(!err.is_input());
    assert!(err.to_string().contains("rerun the same command"), "{err}");
    // the rerun asks only the other two and ends where the uninterrupted one did
    let mut person = Scripted::new(&answers[2..]);
    let resumed = run(&config(&out), rollouts(dir.path(), &out), &mut person).unwrap();
    let queries: Vec<usize> = person.asked.iter().map(|(q, _)| *q).collect();
    assert_eq!(queries, [2, 3]);
    assert!(person.notes.contains(&Note::Progress(format!(
        "resuming: 2 answers in {}",
        out.join("labels.jsonl").display()
    ))));
    assert_eq!(resumed.result, full.result);
    assert_eq!(resumed.weights, full.weights);

    // the same folder under another seed is another run: refused as bad input
    let other = SessionConfig {
        seed: 6,
        ..config(&out)
    };
    let err = run(&other, rollouts(dir.path(), &out), &mut Scripted::new(&[])).unwrap_err();
    assert!(err.is_input(), "{err}");
    assert!(err.to_string().contains("seed"), "{err}");
}
