//! A shared, lazily filled cache of compiled houses: each house's `HouseContext` (navigation
//! grid, visibility index) and MuJoCo `World`, built once and shared read-only by every env and
//! worker thread that uses it.

use crate::house::io::{load_spec, SpecError};
use crate::house::HouseSpec;
use crate::mjcf::robot::Robot;
use crate::mjcf::{EmitOptions, Physics, Quality};
use crate::sim::{SimError, World};
use crate::task::episode::HouseContext;
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::sync::{Arc, Mutex};

/// A compiled house.
#[derive(Debug)]
pub struct LoadedHouse {
    /// Task-side context (pure).
    pub ctx: HouseContext,
    /// Simulation-side world.
    pub world: World,
}

/// Why a house could not be loaded.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum BankError {
    /// The spec file is missing or bad.
    #[error(transparent)]
    Spec(#[from] SpecError),
    /// MuJoCo rejected it.
    #[error(transparent)]
    Sim(#[from] SimError),
}

/// The cache (cheap to clone; clones share it).
#[derive(Debug, Clone)]
pub struct HouseBank {
    dir: Option<PathBuf>,
    robot: Arc<Robot>,
    quality: Quality,
    physics: Physics,
    houses: Arc<Mutex<BTreeMap<String, Arc<LoadedHouse>>>>,
}

impl HouseBank {
    /// A bank reading `<dir>/<house id>.json` on demand.
    pub fn from_dir(dir: &Path, robot: Robot) -> HouseBank {
        HouseBank::from_dir_with_quality(dir, robot, Quality::default())
    }

    /// A bank reading `<dir>/<house id>.json` on demand and compiling each house with the
    /// render-quality preset `quality`.
    pub fn from_dir_with_quality(dir: &Path, robot: Robot, quality: Quality) -> HouseBank {
        HouseBank {
            dir: Some(dir.to_path_buf()),
            robot: Arc::new(robot),
            quality,
            physics: Physics::default(),
            houses: Arc::default(),
        }
    }

    /// A bank holding exactly these houses (tests, in-memory use).
    ///
    /// # Errors
    /// A house that does not compile.
    pub fn from_specs(specs: Vec<HouseSpec>, robot: Robot) -> Result<HouseBank, BankError> {
        let bank = HouseBank {
            dir: None,
            robot: Arc::new(robot),
            quality: Quality::default(),
            physics: Physics::default(),
            houses: Arc::default(),
        };
        bank.compile_all(specs)?;
        Ok(bank)
    }

    /// This bank with every house compiled under `physics` (the houses already loaded are
    /// compiled again; the bank no longer shares its cache with its clones).
    ///
    /// # Errors
    /// A loaded house that does not compile under `physics`.
    pub fn with_physics(mut self, physics: Physics) -> Result<HouseBank, BankError> {
        if physics == self.physics {
            return Ok(self);
        }
        self.physics = physics;
        let specs: Vec<HouseSpec> = self.lock().values().map(|h| h.ctx.spec.clone()).collect();
        self.houses = Arc::default();
        self.compile_all(specs)?;
        Ok(self)
    }

    /// The physics profile the houses are compiled with.
    pub fn physics(&self) -> Physics {
        self.physics
    }

    fn lock(&self) -> std::sync::MutexGuard<'_, BTreeMap<String, Arc<LoadedHouse>>> {
        // a panic while holding the lock leaves a valid map behind
        self.houses.lock().unwrap_or_else(|e| e.into_inner())
    }

    fn compile_all(&self, specs: Vec<HouseSpec>) -> Result<(), BankError> {
        for s in specs {
            let loaded = self.compile(s)?;
            self.lock().insert(loaded.ctx.spec.id.clone(), loaded);
        }
        Ok(())
    }

    fn compile(&self, spec: HouseSpec) -> Result<Arc<LoadedHouse>, BankError> {
        let options = EmitOptions {
            quality: self.quality,
            physics: self.physics,
            ..EmitOptions::default()
        };
        let world = World::build(spec.clone(), &self.robot, &options)?;
        Ok(Arc::new(LoadedHouse {
            ctx: HouseContext::new(spec),
            world,
        }))
    }

    /// The house `id`, loading and compiling it on first use.
    ///
    /// # Errors
    /// The file is missing or bad, or MuJoCo rejects it.
    pub fn get(&self, id: &str) -> Result<Arc<LoadedHouse>, BankError> {
        if let Some(h) = self.lock().get(id) {
            return Ok(h.clone());
        }
        let Some(dir) = &self.dir else {
            return Err(BankError::Spec(SpecError::Io {
                path: format!("{id}.json"),
                error: std::io::Error::new(std::io::ErrorKind::NotFound, "house not in this bank"),
            }));
        };
        let spec = load_spec(&dir.join(format!("{id}.json")))?;
        let loaded = self.compile(spec)?;
        Ok(self.lock().entry(id.to_string()).or_insert(loaded).clone())
    }
}
