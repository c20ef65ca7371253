//! Policy checkpoints: a directory holding
//!
//! * `model.ot` — the `VarStore` (named tensors, libtorch's format);
//! * `network.json` — the [`NetConfig`] that built the network;
//! * `meta.json` — [`PolicyMeta`]: task, encoder, K, preset, parameter count.
//!
//! Every file is written atomically ([`crate::io::write_atomic`]). A training checkpoint adds
//! its own files to the same directory ([`super::checkpoint_dir`]), so any training checkpoint is
//! also a policy checkpoint that eval can load.

use super::config::{EncoderKind, NetConfig, Preset};
use super::net::ActorCritic;
use super::PolicyError;
use crate::io::{write_atomic, IoError};
use crate::task::TaskKind;
use serde::{Deserialize, Serialize};
use std::path::Path;
use tch::Device;

/// The weights file.
pub const MODEL_FILE: &str = "model.ot";
/// The network config file.
pub const NETWORK_FILE: &str = "network.json";
/// The metadata file.
pub const META_FILE: &str = "meta.json";

/// What `meta.json` records, for people and tools that do not build the network.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PolicyMeta {
    /// Format version (1).
    pub schema_version: u32,
    /// The task.
    pub task: TaskKind,
    /// The weight encoder.
    pub encoder: EncoderKind,
    /// Number of objectives.
    pub k: usize,
    /// The preset.
    pub preset: Preset,
    /// Trainable scalars.
    pub parameters: i64,
    /// The crate version that wrote it.
    pub written_by: String,
}

/// Reads and parses a JSON file.
pub(crate) fn read_json<T: serde::de::DeserializeOwned>(path: &Path) -> Result<T, PolicyError> {
    let text = std::fs::read_to_string(path).map_err(|error| IoError {
        path: path.to_path_buf(),
        error,
    })?;
    serde_json::from_str(&text).map_err(|error| PolicyError::Json {
        path: path.to_path_buf(),
        error,
    })
}

/// Writes a value as pretty JSON, atomically.
pub(crate) fn write_json<T: Serialize>(path: &Path, value: &T) -> Result<(), PolicyError> {
    let text = serde_json::to_string_pretty(value).map_err(|error| PolicyError::Json {
        path: path.to_path_buf(),
        error,
    })?;
    Ok(write_atomic(path, text.as_bytes())?)
}

impl ActorCritic {
    /// Writes `model.ot`, `network.json` and `meta.json` into `dir` (which must exist).
    ///
    /// # Errors
    /// The directory is missing or not writable.
    pub fn save(&self, dir: &Path) -> Result<(), PolicyError> {
        let mut bytes = Vec::new();
        self.var_store()
            .save_to_stream(&mut bytes)
            .map_err(PolicyError::torch("serialising the parameters"))?;
        write_atomic(&dir.join(MODEL_FILE), &bytes)?;
        let cfg = self.config();
        write_json(&dir.join(NETWORK_FILE), cfg)?;
        write_json(
            &dir.join(META_FILE),
            &PolicyMeta {
                schema_version: 1,
                task: cfg.task,
                encoder: cfg.encoder,
                k: cfg.k(),
                preset: cfg.preset,
                parameters: self.num_parameters(),
                written_by: format!("promptnav {}", env!("CARGO_PKG_VERSION")),
            },
        )
    }

    /// Builds the network a checkpoint describes and loads its parameters.
    ///
    /// # Errors
    /// Missing or malformed files; a pretrained trunk file that changed.
    pub fn load(dir: &Path, device: Device) -> Result<ActorCritic, PolicyError> {
        let cfg: NetConfig = read_json(&dir.join(NETWORK_FILE))?;
        let mut net = ActorCritic::new(&cfg, device, 0)?;
        net.load_parameters(dir)?;
        Ok(net)
    }

    /// Loads a checkpoint's parameters into this network, after checking that the checkpoint
    /// was built with the same config.
    ///
    /// # Errors
    /// [`PolicyError::ConfigMismatch`] naming every field that differs (task, encoder,
    /// sizes …); missing or malformed files.
    pub fn load_parameters(&mut self, dir: &Path) -> Result<(), PolicyError> {
        self.check_same_network(dir, false)?;
        let model = dir.join(MODEL_FILE);
        self.var_store_mut()
            .load(&model)
            .map_err(PolicyError::torch(format!("loading {}", model.display())))
    }

    /// As [`ActorCritic::load_parameters`], but the critic head keeps its fresh
    /// initialisation, and the checkpoint's critic may be of the other kind (a fine-tune that
    /// changes `critic`, e.g. a vector critic on a policy trained with a scalar one; the
    /// critic warm-up then teaches it before the actor moves).
    ///
    /// # Errors
    /// As [`ActorCritic::load_parameters`]; a checkpoint without one of this network's
    /// other parameters.
    pub fn load_parameters_but_critic(&mut self, dir: &Path) -> Result<(), PolicyError> {
        self.check_same_network(dir, true)?;
        let model = dir.join(MODEL_FILE);
        let theirs: std::collections::HashMap<String, tch::Tensor> =
            tch::Tensor::load_multi_with_device(&model, self.device())
                .map_err(PolicyError::torch(format!("loading {}", model.display())))?
                .into_iter()
                .collect();
        let mut ours = self.var_store().variables();
        for (name, var) in ours.iter_mut() {
            if name.starts_with("critic.") {
                continue;
            }
            let from = theirs.get(name).ok_or_else(|| PolicyError::Torch {
                context: format!("loading {}", model.display()),
                error: tch::TchError::Torch(format!("no parameter {name}")),
            })?;
            tch::no_grad(|| var.f_copy_(from)).map_err(PolicyError::torch(format!(
                "loading {name} from {}",
                model.display()
            )))?;
        }
        Ok(())
    }

    /// Checks that the checkpoint in `dir` was built with this network's config, but for the
    /// stop rule (which adds no parameters, so a fine-tune may start or stop using it) and,
    /// with `any_critic`, the critic.
    fn check_same_network(&self, dir: &Path, any_critic: bool) -> Result<(), PolicyError> {
        let mut theirs: NetConfig = read_json(&dir.join(NETWORK_FILE))?;
        theirs.end_head = self.config().end_head;
        theirs.end_override = self.config().end_override;
        if any_critic {
            theirs.critic = self.config().critic;
        }
        let differences = theirs.differences(self.config());
        if differences.is_empty() {
            Ok(())
        } else {
            Err(PolicyError::ConfigMismatch {
                path: dir.to_path_buf(),
                differences,
            })
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::env::Obs;
    use crate::policy::weight_input;
    use crate::task::Weights;
    use tch::Tensor;

    fn logits(net: &ActorCritic) -> Tensor {
        let f = Obs {
            depth: Vec::new(),
            rgb: (0..64 * 64 * 3).map(|i| (i % 251) as u8).collect(),
            width: 64,
            height: 64,
            target: Some(2),
        };
        let o = net.observe(&[&f], &[true]).unwrap();
        let w = weight_input(net.config(), &Weights::uniform(net.config().task));
        let out = net.first_step(&o, &[&w], &[1.0]);
        Tensor::cat(&[out.logits.flatten(0, -1), out.values.flatten(0, -1)], 0)
    }

    #[test]
    fn save_load_round_trip_is_exact() {
        tch::set_num_threads(1);
        let dir = tempfile::tempdir().unwrap();
        let cfg = NetConfig::preset(Preset::Cpu, TaskKind::ObjectNav, EncoderKind::Codebook);
        let net = ActorCritic::new(&cfg, Device::Cpu, 11).unwrap();
        net.save(dir.path()).unwrap();
        let back = ActorCritic::load(dir.path(), Device::Cpu).unwrap();
        assert!(
            logits(&net).equal(&logits(&back)),
            "outputs must be bit-identical"
        );
        for (name, t) in net.var_store().variables() {
            assert!(t.equal(&back.var_store().variables()[&name]), "{name}");
        }
        let meta: PolicyMeta = read_json(&dir.path().join(META_FILE)).unwrap();
        assert_eq!(meta.k, 5);
        assert_eq!(meta.encoder, EncoderKind::Codebook);
        assert_eq!(meta.parameters, net.num_parameters());
    }

    #[test]
    fn another_encoder_or_task_is_refused_by_name() {
        tch::set_num_threads(1);
        let dir = tempfile::tempdir().unwrap();
        let cfg = NetConfig::preset(Preset::Cpu, TaskKind::ObjectNav, EncoderKind::Codebook);
        ActorCritic::new(&cfg, Device::Cpu, 0)
            .unwrap()
            .save(dir.path())
            .unwrap();
        let lookup = NetConfig::preset(Preset::Cpu, TaskKind::ObjectNav, EncoderKind::Lookup);
        let mut other = ActorCritic::new(&lookup, Device::Cpu, 0).unwrap();
        let e = other.load_parameters(dir.path()).unwrap_err().to_string();
        assert!(
            e.contains("encoder: checkpoint \"codebook\", network \"lookup\""),
            "{e}"
        );
        let flee = NetConfig::preset(Preset::Cpu, TaskKind::FleeNav, EncoderKind::Codebook);
        let mut other = ActorCritic::new(&flee, Device::Cpu, 0).unwrap();
        let e = other.load_parameters(dir.path()).unwrap_err().to_string();
        assert!(
            e.contains("task: checkpoint \"objectnav\", network \"fleenav\""),
            "{e}"
        );
        let missing = ActorCritic::load(&dir.path().join("nope"), Device::Cpu).unwrap_err();
        assert!(missing.to_string().contains("network.json"), "{missing}");
    }
}
