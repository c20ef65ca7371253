//! [`Policy`]: a trained checkpoint (a shipped model folder or a training run) stepped from
//! Python, one episode at a time, exactly as `promptnav eval` plays it: the GRU state carried
//! across steps and cleared by `reset`, actions sampled with a stream the reset seed starts.

use crate::args;
use crate::env::{parse_task, simplex_weights};
use crate::errors::{bad, check_process, lib_err};
use numpy::prelude::*;
use numpy::PyReadonlyArray3;
use promptnav::agents::PolicyAgent;
use promptnav::env::Agent;
use promptnav::env::Obs;
use promptnav::policy::StopRule;
use promptnav::task::{TaskKind, Weights};
use pyo3::prelude::*;
use std::path::PathBuf;
use std::sync::Mutex;

/// A trained policy for one env.
#[pyclass(module = "promptnav._native", frozen)]
pub struct Policy {
    agent: Mutex<PolicyAgent>,
    task: TaskKind,
    input: i64,
    made_in: u32,
}

#[pymethods]
impl Policy {
    /// Loads the checkpoint at `path` (a model folder, or a training run's newest
    /// checkpoint) for envs of `task`; `end_gate` gates End on the network's own goal head,
    /// as `eval --policy PATH@end-gate=P` does, `end_head` lets that head alone decide End,
    /// as `PATH@end-head=P` does, and `end_override` plays the head's End beside the actor's
    /// own, as `PATH@end-override=P` does (at most one of the three).
    #[new]
    #[pyo3(signature = (path, task="objectnav", end_gate=None, end_head=None, end_override=None))]
    fn new(
        py: Python<'_>,
        path: PathBuf,
        task: &str,
        end_gate: Option<f32>,
        end_head: Option<f32>,
        end_override: Option<f32>,
    ) -> PyResult<Policy> {
        let task = parse_task(task)?;
        let rules: Vec<StopRule> = [
            end_gate.map(StopRule::Gate),
            end_head.map(StopRule::Head),
            end_override.map(StopRule::Override),
        ]
        .into_iter()
        .flatten()
        .collect();
        if rules.len() > 1 {
            return Err(pyo3::exceptions::PyValueError::new_err(
                "give one of end_gate, end_head and end_override, not several",
            ));
        }
        let rule = rules.first().copied();
        let name = path.display().to_string();
        let dir = PolicyAgent::checkpoint_dir(&path);
        if !dir.exists() {
            return Err(pyo3::exceptions::PyFileNotFoundError::new_err(format!(
                "{}: no such checkpoint folder",
                path.display()
            )));
        }
        let agent = py
            .detach(|| {
                let a = PolicyAgent::load(&path, task, name)?;
                match rule {
                    Some(r) => a.with_stop_rule(r),
                    None => Ok(a),
                }
            })
            .map_err(lib_err)?;
        let input = agent.net().config().image_size;
        Ok(Policy {
            agent: Mutex::new(agent),
            task,
            input,
            made_in: std::process::id(),
        })
    }

    /// The observation side the network was trained at (make the env at this size).
    #[getter]
    fn input_size(&self) -> i64 {
        self.input
    }

    /// The task it plays.
    #[getter]
    fn task(&self) -> &'static str {
        self.task.name()
    }

    /// Starts an episode: clears the recurrent state and seeds action sampling.
    #[pyo3(signature = (seed=0))]
    fn reset(&self, #[pyo3(from_py_with = args::seed)] seed: u64) -> PyResult<()> {
        check_process(self.made_in, "policy")?;
        self.agent
            .lock()
            .unwrap_or_else(|e| e.into_inner())
            .reset(seed);
        Ok(())
    }

    /// The action (index in the official order) for one observation: `rgb`, uint8 (H, W, 3)
    /// at the network's input size, `goal` the target category index (ObjectNav) and
    /// `weights` on the simplex (default uniform).
    #[pyo3(signature = (rgb, goal=None, weights=None))]
    fn act(
        &self,
        py: Python<'_>,
        rgb: PyReadonlyArray3<'_, u8>,
        #[pyo3(from_py_with = args::goal_or_none)] goal: Option<i64>,
        #[pyo3(from_py_with = args::weights_or_none)] weights: Option<Vec<f64>>,
    ) -> PyResult<usize> {
        check_process(self.made_in, "policy")?;
        let shape = rgb.shape().to_vec();
        if shape[2] != 3 {
            return Err(bad(format!("rgb has shape {shape:?}: expected (H, W, 3)")));
        }
        let w = match weights {
            Some(w) => simplex_weights(self.task, &w)?,
            None => Weights::uniform(self.task),
        };
        let target = match (self.task, goal) {
            (TaskKind::ObjectNav, None) => {
                return Err(bad("an ObjectNav policy needs the goal category"))
            }
            (TaskKind::ObjectNav, Some(g)) => Some(
                usize::try_from(g)
                    .ok()
                    .filter(|&g| g < promptnav::house::TARGET_CATEGORIES.len())
                    .ok_or_else(|| bad(format!("goal {g} is not a category index (0 to 15)")))?,
            ),
            (TaskKind::FleeNav, _) => None,
        };
        let obs = Obs {
            // any strides (a crop, a view): the pixels in row-major order
            rgb: rgb.as_array().iter().copied().collect(),
            depth: Vec::new(),
            width: shape[1],
            height: shape[0],
            target,
        };
        let mut guard = self.agent.lock().unwrap_or_else(|e| e.into_inner());
        let agent: &mut PolicyAgent = &mut guard;
        let a = py.detach(|| agent.act_on(&obs, &w)).map_err(lib_err)?;
        Ok(a.index())
    }
}
