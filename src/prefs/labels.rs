//! The labels file of an interactive session (`labels.jsonl`): a header line naming the run,
//! then one line per answer ([`Label`]), appended and `fsync`ed as it is given
//! ([`crate::io::JsonlAppender`]), so no answer is lost and a rerun of the same command resumes.
//!
//! ```text
//! {"kind":"header","schema_version":1,"task":"objectnav","policy":"oracle",...}
//! {"kind":"label","query":0,"pair":0,"episode":0,"weights_a":[...],...,"answer":"a"}
//! ```
//!
//! Opening a file written by another run (any header field differs) is refused with the field
//! and both values ([`LabelsError::OtherRun`]); a torn last line (a crash during an append) is
//! cut off and reported.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use serde::{Deserialize, Serialize};

use super::session::{AnswerLog, Label};
use super::PrefsError;
use crate::io::{read_jsonl, IoError, JsonlAppender, TornLine};
use crate::task::TaskKind;

/// Current version of the labels format.
pub const LABELS_SCHEMA_VERSION: u32 = 1;

/// What identifies a run: every field must match for a labels file to be resumed.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct RunHeader {
    /// Format version, [`LABELS_SCHEMA_VERSION`].
    pub schema_version: u32,
    /// The task.
    pub task: TaskKind,
    /// The policy (`oracle`, `random` or a checkpoint path).
    pub policy: String,
    /// The episodes as given (a file or a split name).
    pub episodes: String,
    /// Hash of the episode ids, in order.
    pub episodes_hash: String,
    /// Run seed.
    pub seed: u64,
    /// `pairwise`, `group_random`, `group_active` or `demo`.
    pub method: String,
    /// Queries (or demonstrations).
    pub n: usize,
    /// Trajectories per group (1 for pairwise; rollouts per demonstration for demo).
    pub m: usize,
    /// The group threshold α (group methods only).
    pub alpha: Option<f64>,
    /// Who answers: `person`, or `simulated [w*]` with the ground truth.
    pub user: String,
}

impl RunHeader {
    /// The fields in order, as text, for comparisons.
    fn fields(&self) -> [(&'static str, String); 11] {
        [
            ("schema_version", self.schema_version.to_string()),
            ("task", self.task.name().to_string()),
            ("policy", self.policy.clone()),
            ("episodes", self.episodes.clone()),
            ("episodes_hash", self.episodes_hash.clone()),
            ("seed", self.seed.to_string()),
            ("method", self.method.clone()),
            ("n", self.n.to_string()),
            ("m", self.m.to_string()),
            (
                "alpha",
                self.alpha
                    .map_or_else(|| "none".into(), |a| format!("{a:?}")),
            ),
            ("user", self.user.clone()),
        ]
    }
}

/// One line of the file.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "lowercase")]
enum Line {
    Header(RunHeader),
    Label(Label),
}

/// Why a labels file cannot be used.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum LabelsError {
    /// Reading or writing failed.
    #[error(transparent)]
    Io(#[from] IoError),
    /// A line is malformed.
    #[error("{}:{line}: {reason}", path.display())]
    Bad {
        /// The file.
        path: PathBuf,
        /// 1-based line.
        line: usize,
        /// What is wrong.
        reason: String,
    },
    /// The file was written by another run.
    #[error(
        "{} belongs to another run: its {field} is '{there}', this run's is '{here}'; rerun with \
         the same arguments to resume it, or use another --out",
        path.display()
    )]
    OtherRun {
        /// The file.
        path: PathBuf,
        /// The first differing header field.
        field: &'static str,
        /// Its value in the file.
        there: String,
        /// Its value for this run.
        here: String,
    },
}

/// An open labels file: the answers read from it, and the appender for new ones.
#[derive(Debug)]
pub struct LabelsFile {
    out: JsonlAppender,
    given: BTreeMap<(usize, usize), Label>,
}

impl LabelsFile {
    /// Opens `path` for the run `header`: a new (or empty) file gets the header line; an
    /// existing one must have been written by the same run, and its answers are loaded. A torn
    /// last line is cut off and returned for a warning.
    ///
    /// # Errors
    /// I/O failures, malformed lines, a duplicated answer, or another run's file
    /// ([`LabelsError::OtherRun`], naming the first differing field).
    pub fn open(
        path: &Path,
        header: &RunHeader,
    ) -> Result<(LabelsFile, Option<TornLine>), LabelsError> {
        let lines = if path.exists() {
            read_jsonl(path)?.0
        } else {
            Vec::new()
        };
        let bad = |line: usize, reason: String| LabelsError::Bad {
            path: path.to_path_buf(),
            line,
            reason,
        };
        let mut given = BTreeMap::new();
        for (i, (line, text)) in lines.iter().enumerate() {
            let parsed: Line =
                serde_json::from_str(text).map_err(|e| bad(*line, format!("not a label: {e}")))?;
            match (i, parsed) {
                (0, Line::Header(h)) => {
                    if let Some(((field, there), (_, here))) = h
                        .fields()
                        .into_iter()
                        .zip(header.fields())
                        .find(|((_, a), (_, b))| a != b)
                    {
                        return Err(LabelsError::OtherRun {
                            path: path.to_path_buf(),
                            field,
                            there,
                            here,
                        });
                    }
                }
                (0, Line::Label(_)) => {
                    return Err(bad(*line, "the first line must be the run header".into()))
                }
                (_, Line::Header(_)) => return Err(bad(*line, "a second header".into())),
                (_, Line::Label(l)) => {
                    let key = (l.query, l.pair);
                    if given.insert(key, l).is_some() {
                        return Err(bad(
                            *line,
                            format!("a second answer to query {}, pair {}", key.0, key.1),
                        ));
                    }
                }
            }
        }
        let (mut out, torn) = JsonlAppender::open(path)?;
        if lines.is_empty() {
            out.append(&Line::Header(header.clone()))?;
        }
        Ok((LabelsFile { out, given }, torn))
    }

    /// Answers in the file (read or appended since).
    pub fn len(&self) -> usize {
        self.given.len()
    }

    /// True if no answer is stored.
    pub fn is_empty(&self) -> bool {
        self.given.is_empty()
    }
}

impl AnswerLog for LabelsFile {
    fn get(&self, query: usize, pair: usize) -> Option<&Label> {
        self.given.get(&(query, pair))
    }

    fn put(&mut self, label: Label) -> Result<(), PrefsError> {
        self.out
            .append(&Line::Label(label.clone()))
            .map_err(|e| PrefsError::Log(e.to_string()))?;
        self.given.insert((label.query, label.pair), label);
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::prefs::session::Answer;

    fn header() -> RunHeader {
        RunHeader {
            schema_version: LABELS_SCHEMA_VERSION,
            task: TaskKind::ObjectNav,
            policy: "oracle".into(),
            episodes: "episodes.jsonl".into(),
            episodes_hash: "abc".into(),
            seed: 3,
            method: "pairwise".into(),
            n: 4,
            m: 1,
            alpha: None,
            user: "person".into(),
        }
    }

    fn label(query: usize) -> Label {
        Label {
            query,
            pair: 0,
            episode: query as u64,
            weights_a: vec![0.2; 5],
            weights_b: vec![0.1, 0.1, 0.1, 0.1, 0.6],
            r_a: vec![1.0, -2.0, 0.5, 0.0, 3.25],
            r_b: vec![0.0; 5],
            answer: Answer::B,
        }
    }

    #[test]
    fn answers_survive_a_reopen_and_another_run_is_refused() {
        let dir = tempfile::tempdir().unwrap();
        let p = dir.path().join("labels.jsonl");
        let (mut f, torn) = LabelsFile::open(&p, &header()).unwrap();
        assert!(torn.is_none() && f.is_empty());
        f.put(label(0)).unwrap();
        f.put(label(1)).unwrap();
        drop(f);
        // a crash during the third append
        let mut text = std::fs::read_to_string(&p).unwrap();
        text.push_str("{\"kind\":\"label\",\"query\":2");
        std::fs::write(&p, text).unwrap();
        let (f, torn) = LabelsFile::open(&p, &header()).unwrap();
        assert_eq!(torn.map(|t| t.line), Some(4));
        assert_eq!(f.len(), 2);
        assert_eq!(f.get(1, 0), Some(&label(1)));
        assert!(f.get(2, 0).is_none());
        drop(f);
        // one differing field is named with both values
        let mut other = header();
        other.seed = 4;
        let err = LabelsFile::open(&p, &other).unwrap_err();
        match &err {
            LabelsError::OtherRun {
                field, there, here, ..
            } => assert_eq!((*field, there.as_str(), here.as_str()), ("seed", "3", "4")),
            e => panic!("{e}"),
        }
        assert!(err.to_string().contains("labels.jsonl"), "{err}");
        let mut other = header();
        other.alpha = Some(0.75);
        let err = LabelsFile::open(&p, &other).unwrap_err().to_string();
        assert!(
            err.contains("its alpha is 'none', this run's is '0.75'"),
            "{err}"
        );
        let mut other = header();
        other.method = "group_random".into();
        let err = LabelsFile::open(&p, &other).unwrap_err().to_string();
        assert!(
            err.contains("method") && err.contains("group_random"),
            "{err}"
        );
    }

    #[test]
    fn malformed_files_are_refused_with_the_line() {
        let dir = tempfile::tempdir().unwrap();
        let p = dir.path().join("labels.jsonl");
        let l = serde_json::to_string(&Line::Label(label(0))).unwrap();
        std::fs::write(&p, format!("{l}\n")).unwrap();
        let err = LabelsFile::open(&p, &header()).unwrap_err().to_string();
        assert!(err.contains(":1:") && err.contains("header"), "{err}");
        let h = serde_json::to_string(&Line::Header(header())).unwrap();
        std::fs::write(&p, format!("{h}\n{l}\n{l}\n")).unwrap();
        let err = LabelsFile::open(&p, &header()).unwrap_err().to_string();
        assert!(
            err.contains(":3:") && err.contains("second answer"),
            "{err}"
        );
        std::fs::write(&p, format!("{h}\nnot json\n")).unwrap();
        let err = LabelsFile::open(&p, &header()).unwrap_err().to_string();
        assert!(err.contains(":2:"), "{err}");
    }

    #[test]
    fn a_file_written_before_equal_answers_existed_still_opens() {
        // lines as the first version wrote them, with answers "a" and "b" only
        let dir = tempfile::tempdir().unwrap();
        let p = dir.path().join("labels.jsonl");
        let h = serde_json::to_string(&Line::Header(header())).unwrap();
        let old = [
            r#"{"kind":"label","query":0,"pair":0,"episode":0,"weights_a":[0.2,0.2,0.2,0.2,0.2],"weights_b":[0.1,0.1,0.1,0.1,0.6],"r_a":[1.0,-2.0,0.5,0.0,3.25],"r_b":[0.0,0.0,0.0,0.0,0.0],"answer":"a"}"#,
            r#"{"kind":"label","query":1,"pair":0,"episode":1,"weights_a":[0.2,0.2,0.2,0.2,0.2],"weights_b":[0.1,0.1,0.1,0.1,0.6],"r_a":[1.0,-2.0,0.5,0.0,3.25],"r_b":[0.0,0.0,0.0,0.0,0.0],"answer":"b"}"#,
        ];
        std::fs::write(&p, format!("{h}\n{}\n{}\n", old[0], old[1])).unwrap();
        let (mut f, torn) = LabelsFile::open(&p, &header()).unwrap();
        assert!(torn.is_none());
        assert_eq!(f.get(0, 0).map(|l| l.answer), Some(Answer::A));
        assert_eq!(f.get(1, 0), Some(&label(1)));
        // an Equal answer appended now reads back beside them
        let tie = Label {
            answer: Answer::Equal,
            ..label(2)
        };
        f.put(tie.clone()).unwrap();
        drop(f);
        let text = std::fs::read_to_string(&p).unwrap();
        assert!(
            text.lines()
                .last()
                .unwrap()
                .ends_with(r#""answer":"equal"}"#),
            "{text}"
        );
        let (f, _) = LabelsFile::open(&p, &header()).unwrap();
        assert_eq!((f.len(), f.get(2, 0)), (3, Some(&tie)));
    }
}
