//! `promptnav bench --soak`: a long run of random actions through the threaded vector env
//! on many generated houses, in physics mode, that counts what must never happen (NaN
//! observations or rewards, robot poses outside every room, MuJoCo's warnings) and samples
//! the process's resident size as it goes, so that memory growing with steps shows.
//!
//! End is never chosen, so every episode runs to its step limit and the run covers as many
//! states as it can. Every pose of every episode is checked (the env's trajectory, read when
//! the episode ends), not only the last one.

use super::{round, workload_actions};
use crate::env::bank::HouseBank;
use crate::env::nav::EnvConfig;
use crate::env::threaded::ThreadedVecEnv;
use crate::env::{Obs, Step, VectorEnv};
use crate::house::geometry::point_in_polygon;
use crate::house::{assets::AssetLibrary, generate::generate, HouseConfig, HouseSpec};
use crate::mjcf::robot::Robot;
use crate::task::{episode::Episode, TaskKind, Weights};
use serde_json::{json, Map, Value};

/// What the soak does.
#[derive(Debug, Clone)]
pub struct SoakOptions {
    /// Env steps in all (all envs together).
    pub steps: u64,
    /// Envs of the vector env.
    pub envs: usize,
    /// Generated houses (the default generator config, 1–10 rooms), four episodes each.
    pub houses: u32,
    /// Resident size samples: one every this many env steps.
    pub sample_every: u64,
    /// Frame side (the training resolution by default); depth is observed too, so that its
    /// values are checked.
    pub size: u32,
    /// After each resident-size sample, return the allocator's free pages to the system
    /// ([`crate::io::trim_allocator`]) and sample again: the second curve is live memory, the
    /// first includes what the allocator keeps for reuse.
    pub trim: bool,
    /// The physics profile the houses are compiled with.
    pub physics: crate::mjcf::Physics,
}

impl Default for SoakOptions {
    fn default() -> Self {
        SoakOptions {
            steps: 200_000,
            envs: 8,
            houses: 40,
            sample_every: 10_000,
            size: super::TRAIN_SIZE,
            trim: false,
            physics: crate::mjcf::Physics::Reference,
        }
    }
}

/// What the soak counted.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct SoakCounts {
    /// Env steps taken.
    pub steps: u64,
    /// Episodes finished.
    pub episodes: u64,
    /// Observations with a non-finite depth value.
    pub nan_observations: u64,
    /// Steps with a non-finite reward, sub-reward or info term.
    pub nan_rewards: u64,
    /// Poses (of all episodes' trajectories) whose x–y lies in no room's floor polygon.
    pub poses_outside_rooms: u64,
    /// Poses checked.
    pub poses: u64,
    /// Steps on which the physics warned (the env truncates the episode there).
    pub sim_warnings: u64,
    /// Every warning MuJoCo printed during the soak (physics and rendering), counted by its
    /// warning handler ([`crate::sim::warnings::WarningCount`]).
    pub mujoco_warnings: u64,
    /// Resident size samples: (env steps so far, MiB).
    pub rss_mib: Vec<(u64, f64)>,
    /// With [`SoakOptions::trim`], the resident size right after each sample's trim, at the
    /// same steps.
    pub rss_trimmed_mib: Vec<(u64, f64)>,
}

/// `n` houses of the default generator config (seeds derived from 2, not the train split's).
pub fn soak_houses(n: u32) -> Vec<HouseSpec> {
    let lib = AssetLibrary::builtin();
    (0..n)
        .map(|i| {
            let seed = crate::seeding::derive(2, "soak-house", u64::from(i));
            generate(&format!("soak-{i:05}"), seed, &HouseConfig::default(), lib)
                .expect("the default config generates")
        })
        .collect()
}

/// Whether an observation has a non-finite depth value.
fn obs_has_nan(o: &Obs) -> bool {
    o.depth.iter().any(|d| !d.is_finite())
}

/// Whether a step's rewards or terms have a non-finite value.
fn step_has_nan(s: &Step) -> bool {
    !s.reward.is_finite()
        || !s.success_reward.is_finite()
        || s.sub_rewards.0.iter().any(|v| !v.is_finite())
        || s.info.terms.values().any(|v| !v.is_finite())
}

/// How many of `poses` lie outside every room of `house` (x–y in no floor polygon).
pub fn poses_outside(house: &HouseSpec, poses: &[[f64; 4]]) -> u64 {
    poses
        .iter()
        .filter(|p| {
            !house
                .rooms
                .iter()
                .any(|r| point_in_polygon(&r.polygon, p[0], p[1]))
        })
        .count() as u64
}

/// Runs the soak: `opts.envs` threaded envs step random non-End actions until `opts.steps`
/// env steps are done, each env moving to the next episode of the bank (round robin over all
/// houses) when its episode ends. `log` gets a line per resident-size sample.
///
/// # Errors
/// An env that fails (rendering, a broken house), as text.
pub fn soak(opts: &SoakOptions, log: &dyn Fn(&str)) -> Result<SoakCounts, String> {
    let warnings = crate::sim::warnings::WarningCount::start();
    let houses = soak_houses(opts.houses);
    let episodes: Vec<Episode> = super::bench_episodes(&houses);
    if episodes.is_empty() {
        return Err("the soak's houses gave no episodes".into());
    }
    let by_id: std::collections::HashMap<&str, &HouseSpec> =
        houses.iter().map(|h| (h.id.as_str(), h)).collect();
    let bank = HouseBank::from_specs(houses.clone(), Robot::builtin())
        .and_then(|b| b.with_physics(opts.physics))
        .map_err(|e| e.to_string())?;
    let cfg = EnvConfig {
        width: opts.size,
        height: opts.size,
        depth: true,
        ..EnvConfig::default()
    };
    let n = opts.envs.max(1);
    let mut v = ThreadedVecEnv::new(n, bank, TaskKind::ObjectNav, cfg);
    let weights = Weights::uniform(TaskKind::ObjectNav);
    let mut counts = SoakCounts::default();
    let mut next = 0usize;
    // env i plays episode `k` of the bank, the next one round robin whenever one ends
    let mut start = |v: &mut ThreadedVecEnv, i: usize, counts: &mut SoakCounts| {
        let k = next % episodes.len();
        next += 1;
        let (o, _) = v
            .reset(i, &episodes[k], weights.clone(), 0)
            .map_err(|e| e.to_string())?;
        counts.nan_observations += u64::from(obs_has_nan(&o));
        Ok::<usize, String>(k)
    };
    let mut running: Vec<usize> = Vec::with_capacity(n);
    for i in 0..n {
        running.push(start(&mut v, i, &mut counts)?);
    }
    let mut streams: Vec<_> = (0..n).map(workload_actions).collect();
    let sample = |counts: &mut SoakCounts| {
        if let Some(m) = crate::io::resident_mib() {
            counts.rss_mib.push((counts.steps, m));
            let mut line = format!("{} steps: resident {m:.1} MiB", counts.steps);
            if opts.trim && crate::io::trim_allocator() {
                if let Some(t) = crate::io::resident_mib() {
                    counts.rss_trimmed_mib.push((counts.steps, t));
                    line += &format!(", {t:.1} MiB after trimming the allocator");
                }
            }
            log(&line);
        }
    };
    sample(&mut counts);
    let mut sampled = 0;
    while counts.steps < opts.steps {
        let acts: Vec<_> = streams.iter_mut().map(|a| a()).collect();
        let res = v.step(&acts).map_err(|e| e.to_string())?;
        counts.steps += n as u64;
        for (i, s) in res.iter().enumerate() {
            counts.nan_observations += u64::from(obs_has_nan(&s.obs));
            counts.nan_rewards += u64::from(step_has_nan(s));
            counts.sim_warnings += u64::from(s.info.sim_warning);
            if s.terminated || s.truncated {
                let (_, trajectory, _) = v.episode_summary(i).map_err(|e| e.to_string())?;
                let house = by_id[episodes[running[i]].house.as_str()];
                counts.poses += trajectory.len() as u64;
                counts.poses_outside_rooms += poses_outside(house, &trajectory);
                counts.episodes += 1;
                running[i] = start(&mut v, i, &mut counts)?;
            }
        }
        if counts.steps / opts.sample_every.max(1) > sampled {
            sampled = counts.steps / opts.sample_every.max(1);
            sample(&mut counts);
        }
    }
    drop(v);
    counts.mujoco_warnings = warnings.count();
    Ok(counts)
}

/// The soak's counts as flat bench keys (`soak_*`), the resident-size curve as
/// `soak_rss_mib` ([[steps, MiB], …]) and its growth after the first sample past 10 % of the
/// run (houses being loaded for the first time come before that).
pub fn soak_keys(opts: &SoakOptions, c: &SoakCounts) -> Map<String, Value> {
    let mut out = Map::new();
    out.insert("soak_steps".into(), json!(c.steps));
    out.insert("soak_envs".into(), json!(opts.envs));
    out.insert("soak_houses".into(), json!(opts.houses));
    out.insert("soak_physics".into(), json!(opts.physics));
    out.insert("soak_episodes".into(), json!(c.episodes));
    out.insert("soak_poses_checked".into(), json!(c.poses));
    out.insert("soak_nan_observations".into(), json!(c.nan_observations));
    out.insert("soak_nan_rewards".into(), json!(c.nan_rewards));
    out.insert(
        "soak_poses_outside_rooms".into(),
        json!(c.poses_outside_rooms),
    );
    out.insert("soak_sim_warnings".into(), json!(c.sim_warnings));
    out.insert("soak_mujoco_warnings".into(), json!(c.mujoco_warnings));
    if let Some(last) = rss_curve(&mut out, "soak_rss", &c.rss_mib, c.steps) {
        out.insert("vec_env_rss_mib".into(), round(last));
    }
    rss_curve(&mut out, "soak_rss_trimmed", &c.rss_trimmed_mib, c.steps);
    out
}

/// Inserts a resident-size curve as `{prefix}_mib` ([[steps, MiB], …]) and its growth from
/// the first sample past 10 % of `steps` to the last as `{prefix}_growth_mib`; returns the
/// last sample (none for an empty curve).
fn rss_curve(
    out: &mut Map<String, Value>,
    prefix: &str,
    curve: &[(u64, f64)],
    steps: u64,
) -> Option<f64> {
    let (_, last) = *curve.last()?;
    let points = curve
        .iter()
        .map(|&(s, m)| json!([s, (m * 10.0).round() / 10.0]))
        .collect();
    out.insert(format!("{prefix}_mib"), Value::Array(points));
    if let Some(&(_, settled)) = curve.iter().find(|(s, _)| *s * 10 >= steps) {
        out.insert(format!("{prefix}_growth_mib"), round(last - settled));
    }
    Some(last)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn poses_are_checked_against_every_room() {
        let h = soak_houses(1).remove(0);
        let r = &h.rooms[0];
        // the mean of a rectilinear polygon's corners may fall outside it; a point just
        // inside the first corner's angle, found on a fine scan, does not
        let inside = r
            .polygon
            .iter()
            .flat_map(|c| {
                [[0.05, 0.05], [-0.05, 0.05], [0.05, -0.05], [-0.05, -0.05]]
                    .map(|d| [c[0] + d[0], c[1] + d[1]])
            })
            .find(|p| point_in_polygon(&r.polygon, p[0], p[1]))
            .expect("a point just inside a corner");
        let far = [-1000.0, -1000.0, 0.0, 0.0];
        let poses = [[inside[0], inside[1], 0.0, 0.0], far, far];
        assert_eq!(poses_outside(&h, &poses), 2);
        assert_eq!(poses_outside(&h, &poses[..1]), 0);
    }

    #[test]
    fn non_finite_values_are_counted() {
        let mut s = Step {
            obs: Obs {
                rgb: vec![0; 3],
                depth: vec![1.0],
                width: 1,
                height: 1,
                target: None,
            },
            sub_rewards: crate::task::RewardVec(vec![0.0, 1.0]),
            success_reward: 0.0,
            reward: 0.5,
            terminated: false,
            truncated: false,
            info: crate::env::Info::default(),
        };
        assert!(!step_has_nan(&s) && !obs_has_nan(&s.obs));
        s.info.terms.insert("safety".into(), f64::NAN);
        assert!(step_has_nan(&s));
        s.info.terms.clear();
        s.sub_rewards.0[1] = f64::INFINITY;
        assert!(step_has_nan(&s));
        s.obs.depth = vec![1.0, f32::NAN];
        assert!(obs_has_nan(&s.obs));
    }

    #[test]
    fn keys_report_the_growth_after_the_first_tenth() {
        let c = SoakCounts {
            steps: 100,
            rss_mib: vec![(0, 50.0), (5, 80.0), (10, 100.0), (50, 101.0), (100, 102.5)],
            ..SoakCounts::default()
        };
        let k = soak_keys(&SoakOptions::default(), &c);
        assert_eq!(k["soak_rss_growth_mib"], json!(2.5));
        assert_eq!(k["vec_env_rss_mib"], json!(102.5));
        assert_eq!(k["soak_rss_mib"].as_array().unwrap().len(), 5);
        assert!(!k.contains_key("soak_rss_trimmed_mib"), "no trim, no curve");
        let trimmed = SoakCounts {
            rss_trimmed_mib: vec![(0, 40.0), (10, 90.0), (100, 90.5)],
            ..c
        };
        let k = soak_keys(&SoakOptions::default(), &trimmed);
        assert_eq!(k["soak_rss_trimmed_growth_mib"], json!(0.5));
        assert_eq!(
            k["soak_rss_trimmed_mib"],
            json!([[0, 40.0], [10, 90.0], [100, 90.5]])
        );
        assert_eq!(k["vec_env_rss_mib"], json!(102.5), "the untrimmed figure");
    }
}
