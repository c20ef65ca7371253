//! Where training episodes come from: a fixed pool ([`Pool`]), optionally staged by a
//! curriculum over house size ([`Curriculum`], TOML table `[curriculum]`,
//! `docs/policy-and-training.md#curriculum`).
//!
//! A pool draws episode `derive(seed, "train-episode", 0) % len` of its current stage, so the
//! choice depends only on the episode's seed and the stage. The stage follows from the run's env
//! step alone (the trainer tells the source at every update, [`EpisodeSource::at_step`]), so a
//! resumed run continues at the stage it had reached, and the pool needs no state of its own in
//! checkpoints.

use super::config_error::ConfigError;
use super::interface::{EpisodeSource, SourceError};
use serde::{Deserialize, Serialize};

/// A curriculum over house size: stage `i` trains on the episodes whose house has between
/// `rooms[i][0]` and `rooms[i][1]` rooms; stage `i + 1` starts at env step `boundaries[i]` of the
/// run (TOML table `[curriculum]`; unknown fields are errors).
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Curriculum {
    /// Room range (inclusive) of each stage, e.g. `[[1, 3], [1, 10]]`.
    pub rooms: Vec<[u32; 2]>,
    /// Env steps at which each later stage starts (one fewer than `rooms`, increasing).
    pub boundaries: Vec<u64>,
}

impl Curriculum {
    /// Checks the stages.
    ///
    /// # Errors
    /// [`ConfigError::OutOfRange`] naming `curriculum.rooms` or `curriculum.boundaries`.
    pub fn validate(&self) -> Result<(), ConfigError> {
        let bad = ConfigError::out_of_range;
        let rooms = format!("{:?}", self.rooms);
        if self.rooms.is_empty() {
            return bad("curriculum.rooms", rooms, "needs at least one stage");
        }
        if self.rooms.iter().any(|[a, b]| *a < 1 || a > b || *b > 10) {
            return bad(
                "curriculum.rooms",
                rooms,
                "each stage is [min, max] with 1 ≤ min ≤ max ≤ 10",
            );
        }
        let bounds = format!("{:?}", self.boundaries);
        if self.boundaries.len() + 1 != self.rooms.len() {
            return bad(
                "curriculum.boundaries",
                bounds,
                "needs one entry fewer than curriculum.rooms",
            );
        }
        let increasing = self.boundaries.first().is_none_or(|&b| b > 0)
            && self.boundaries.windows(2).all(|w| w[0] < w[1]);
        if !increasing {
            return bad(
                "curriculum.boundaries",
                bounds,
                "must be positive and increasing",
            );
        }
        Ok(())
    }

    /// The stage in force at env step `step`.
    pub fn stage_at(&self, step: u64) -> usize {
        self.boundaries.iter().take_while(|&&b| step >= b).count()
    }
}

/// Training episodes drawn from a fixed pool, in stages (one stage without a curriculum).
#[derive(Debug, Clone)]
pub struct Pool<E> {
    stages: Vec<Vec<E>>,
    curriculum: Option<Curriculum>,
    stage: usize,
}

impl<E: Clone> Pool<E> {
    /// One pool of every episode.
    pub fn new(episodes: Vec<E>) -> Pool<E> {
        Pool {
            stages: vec![episodes],
            curriculum: None,
            stage: 0,
        }
    }

    /// A pool staged by `curriculum`: each stage holds the episodes whose house's room count
    /// (`rooms_of`) lies in its range, in their given order.
    ///
    /// # Errors
    /// [`SourceError::NoEpisode`] naming a stage with no episode in its range.
    pub fn staged(
        episodes: Vec<E>,
        curriculum: &Curriculum,
        rooms_of: impl Fn(&E) -> u32,
    ) -> Result<Pool<E>, SourceError> {
        let mut stages = Vec::with_capacity(curriculum.rooms.len());
        for (i, [lo, hi]) in curriculum.rooms.iter().enumerate() {
            let stage: Vec<E> = episodes
                .iter()
                .filter(|e| (*lo..=*hi).contains(&rooms_of(e)))
                .cloned()
                .collect();
            if stage.is_empty() {
                return Err(SourceError::NoEpisode(format!(
                    "curriculum stage {i} ({lo}–{hi} rooms): no training episode has a house \
                     of that size"
                )));
            }
            stages.push(stage);
        }
        Ok(Pool {
            stages,
            curriculum: Some(curriculum.clone()),
            stage: 0,
        })
    }

    /// Episodes of each stage.
    pub fn stage_sizes(&self) -> Vec<usize> {
        self.stages.iter().map(Vec::len).collect()
    }
}

impl<E: Clone> EpisodeSource<E> for Pool<E> {
    fn episode(&mut self, _env: usize, _index: u64, seed: u64) -> Result<E, SourceError> {
        let pool = &self.stages[self.stage];
        let n = pool.len() as u64;
        if n == 0 {
            return Err(SourceError::NoEpisode("the episode pool is empty".into()));
        }
        let k = crate::seeding::derive(seed, "train-episode", 0) % n;
        Ok(pool[k as usize].clone())
    }

    fn at_step(&mut self, global_step: u64) -> Option<usize> {
        let c = self.curriculum.as_ref()?;
        self.stage = c.stage_at(global_step).min(self.stages.len() - 1);
        Some(self.stage)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Episodes named by their room count: `(id, rooms)`.
    fn episodes() -> Vec<(u32, u32)> {
        (0..60).map(|i| (i, 1 + i % 10)).collect()
    }

    fn two_stages() -> Curriculum {
        Curriculum {
            rooms: vec![[1, 3], [1, 10]],
            boundaries: vec![1000],
        }
    }

    #[test]
    fn the_stage_follows_the_step_and_restricts_the_houses() {
        let c = two_stages();
        c.validate().unwrap();
        let mut pool = Pool::staged(episodes(), &c, |e| e.1).unwrap();
        assert_eq!(pool.stage_sizes(), vec![18, 60]);
        let draw = |pool: &mut Pool<(u32, u32)>| -> Vec<(u32, u32)> {
            (0..400)
                .map(|i| {
                    pool.episode(0, i, crate::seeding::derive(9, "s", i))
                        .unwrap()
                })
                .collect()
        };
        assert_eq!(pool.at_step(0), Some(0));
        let first = draw(&mut pool);
        assert!(
            first.iter().all(|e| e.1 <= 3),
            "stage 0 drew a larger house"
        );
        assert_eq!(pool.at_step(999), Some(0));
        assert_eq!(
            draw(&mut pool),
            first,
            "the draw depends on the seed and stage only"
        );
        assert_eq!(pool.at_step(1000), Some(1));
        let second = draw(&mut pool);
        assert!(second.iter().any(|e| e.1 > 3));
        // every room count 1–10 is drawn in the last stage
        for rooms in 1..=10 {
            assert!(
                second.iter().any(|e| e.1 == rooms),
                "{rooms} rooms never drawn"
            );
        }
        // a resumed run's pool, told the step, is at the same stage
        let mut resumed = Pool::staged(episodes(), &c, |e| e.1).unwrap();
        assert_eq!(resumed.at_step(5000), Some(1));
        assert_eq!(draw(&mut resumed), second);
    }

    #[test]
    fn a_pool_without_curriculum_has_one_stage() {
        let mut pool = Pool::new(episodes());
        assert_eq!(pool.at_step(1_000_000), None);
        assert_eq!(pool.stage_sizes(), vec![60]);
        let seed = crate::seeding::derive(1, "x", 0);
        let k = crate::seeding::derive(seed, "train-episode", 0) % 60;
        assert_eq!(pool.episode(3, 7, seed).unwrap(), episodes()[k as usize]);
        let mut empty: Pool<(u32, u32)> = Pool::new(Vec::new());
        assert!(matches!(
            empty.episode(0, 0, 1),
            Err(SourceError::NoEpisode(_))
        ));
    }

    #[test]
    fn bad_curricula_are_refused_naming_the_field() {
        let field = |c: Curriculum| match c.validate() {
            Err(ConfigError::OutOfRange { field, .. }) => field,
            other => panic!("{other:?}"),
        };
        let with = |rooms: Vec<[u32; 2]>, boundaries: Vec<u64>| Curriculum { rooms, boundaries };
        assert_eq!(field(with(vec![], vec![])), "curriculum.rooms");
        assert_eq!(field(with(vec![[0, 3]], vec![])), "curriculum.rooms");
        assert_eq!(field(with(vec![[4, 3]], vec![])), "curriculum.rooms");
        assert_eq!(field(with(vec![[1, 11]], vec![])), "curriculum.rooms");
        assert_eq!(
            field(with(vec![[1, 3], [1, 10]], vec![])),
            "curriculum.boundaries"
        );
        assert_eq!(
            field(with(vec![[1, 3], [1, 5], [1, 10]], vec![50, 50])),
            "curriculum.boundaries"
        );
        // a stage that no episode fits is refused when the pool is built
        let e = Pool::staged(episodes(), &with(vec![[1, 3]], vec![]), |_| 11).unwrap_err();
        assert!(e.to_string().contains("stage 0"), "{e}");
    }
}
