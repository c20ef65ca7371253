//! Episode sampling the official way (`docs/rewards.md#episode-sampling`): ObjectNav
//! targets class-balanced over the categories observable in the house (with p = 0.8 the
//! least-used category so far, else uniform), all observable instances of it as goals; a
//! uniformly random reachable start lattice point from which a goal view point is reachable;
//! yaw a multiple of 30°, pitch 30° down. FleeNav: a uniformly random reachable start.

use super::episode::{Episode, HouseContext, EPISODE_SCHEMA_VERSION};
use super::TaskKind;
use crate::house::{Pose, TARGET_CATEGORIES};
use rand::Rng;

/// Per-category counts of targets sampled so far (the class-balancing state of one sampler).
pub type TargetCounts = [u32; 16];

/// For each of the 16 target categories, the indices of its observable instances in the house.
pub fn observable_targets(ctx: &HouseContext) -> Vec<Vec<usize>> {
    TARGET_CATEGORIES
        .iter()
        .map(|cat| {
            ctx.spec
                .objects
                .iter()
                .enumerate()
                .filter(|(i, o)| o.category == *cat && ctx.vis.observable(&ctx.spec, &ctx.nav, *i))
                .map(|(i, _)| i)
                .collect()
        })
        .collect()
}

/// A uniformly random pose on `points`: yaw a multiple of 30°, pitch 30° down (the episode
/// start convention); `None` when `points` is empty. Draws the point, then the yaw.
pub fn random_lattice_pose<R: Rng>(points: &[[f64; 2]], rng: &mut R) -> Option<Pose> {
    if points.is_empty() {
        return None;
    }
    let p = points[rng.random_range(0..points.len())];
    Some(Pose {
        x: p[0],
        y: p[1],
        yaw_deg: 30.0 * rng.random_range(0..12) as f64,
        pitch_deg: 30.0,
    })
}

fn start_pose<R: Rng>(
    ctx: &HouseContext,
    rng: &mut R,
    ok: &dyn Fn([f64; 2]) -> bool,
) -> Option<Pose> {
    let candidates: Vec<[f64; 2]> = ctx
        .nav
        .lattice()
        .iter()
        .copied()
        .filter(|&p| ok(p))
        .collect();
    random_lattice_pose(&candidates, rng)
}

/// Samples `per_house` episodes in every house of `contexts`, in order, with one sampler
/// (seeded from `seed`) whose ObjectNav class balance runs across the whole set: what
/// `promptnav episodes` writes and what a built-in split's episodes are.
pub fn sample_set(
    contexts: &[HouseContext],
    task: TaskKind,
    per_house: usize,
    seed: u64,
    prefix: &str,
) -> Vec<Episode> {
    let mut counts: TargetCounts = [0; 16];
    let mut rng = crate::seeding::rng(seed, "episodes", 0);
    contexts
        .iter()
        .flat_map(|c| sample(c, task, per_house, prefix, &mut counts, &mut rng))
        .collect()
}

/// Samples `k` episodes in one house; ids are `<prefix>-<house>-<n>`. ObjectNav updates
/// `counts`. Returns fewer than `k` when the house has no usable target or start.
pub fn sample<R: Rng>(
    ctx: &HouseContext,
    task: TaskKind,
    k: usize,
    prefix: &str,
    counts: &mut TargetCounts,
    rng: &mut R,
) -> Vec<Episode> {
    let house = &ctx.spec.id;
    let mut out = Vec::with_capacity(k);
    let observable = match task {
        TaskKind::ObjectNav => observable_targets(ctx),
        TaskKind::FleeNav => Vec::new(),
    };
    let available: Vec<usize> = (0..observable.len())
        .filter(|&c| !observable[c].is_empty())
        .collect();
    for n in 0..k {
        let id = format!("{prefix}-{house}-{n:03}");
        let episode = match task {
            TaskKind::ObjectNav => {
                if available.is_empty() {
                    break;
                }
                let cat = if rng.random_bool(0.8) {
                    let least = available.iter().map(|&c| counts[c]).min().unwrap_or(0);
                    let ties: Vec<usize> = available
                        .iter()
                        .copied()
                        .filter(|&c| counts[c] == least)
                        .collect();
                    ties[rng.random_range(0..ties.len())]
                } else {
                    available[rng.random_range(0..available.len())]
                };
                let goals = &observable[cat];
                let views = ctx.goal_viewpoints(goals);
                let field = ctx.nav.distance_field(&views);
                let Some(start) =
                    start_pose(ctx, rng, &|p| field.at(p[0], p[1]).is_some_and(|d| d > 0.0))
                else {
                    continue;
                };
                counts[cat] += 1;
                Episode {
                    schema_version: EPISODE_SCHEMA_VERSION,
                    id,
                    task,
                    house: house.clone(),
                    start,
                    target: Some(TARGET_CATEGORIES[cat].to_string()),
                    goal_ids: goals
                        .iter()
                        .map(|&g| ctx.spec.objects[g].id.clone())
                        .collect(),
                    shortest_path_l2: ctx.l2_to_goals(start.x, start.y, goals),
                    shortest_path_geodesic: field.at(start.x, start.y),
                }
            }
            TaskKind::FleeNav => {
                let Some(start) = start_pose(ctx, rng, &|_| true) else {
                    break;
                };
                let p0 = [start.x, start.y];
                let field = ctx.nav.distance_field(&[p0]);
                let far = ctx
                    .nav
                    .lattice()
                    .iter()
                    .map(|q| (q[0] - p0[0]).hypot(q[1] - p0[1]))
                    .fold(0.0, f64::max);
                let far_geo = ctx
                    .nav
                    .lattice()
                    .iter()
                    .filter_map(|q| field.at(q[0], q[1]))
                    .fold(0.0, f64::max);
                Episode {
                    schema_version: EPISODE_SCHEMA_VERSION,
                    id,
                    task,
                    house: house.clone(),
                    start,
                    target: None,
                    goal_ids: Vec::new(),
                    shortest_path_l2: far,
                    shortest_path_geodesic: Some(far_geo),
                }
            }
        };
        out.push(episode);
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::house::fixture;
    use rand::SeedableRng;

    fn ctx() -> HouseContext {
        let mut h = fixture::two_rooms();
        fixture::with_box(
            &mut h,
            "Mug",
            1,
            2.0,
            2.5,
            0.0,
            [0.1, 0.1, 0.4],
            [0.9, 0.9, 0.9, 1.0],
        );
        fixture::with_box(
            &mut h,
            "Vase",
            2,
            6.5,
            1.5,
            0.0,
            [0.1, 0.1, 0.4],
            [0.9, 0.1, 0.1, 1.0],
        );
        fixture::with_box(
            &mut h,
            "Vase",
            2,
            7.5,
            0.5,
            0.0,
            [0.1, 0.1, 0.4],
            [0.9, 0.1, 0.1, 1.0],
        );
        HouseContext::new(h)
    }

    #[test]
    fn objectnav_episodes_are_balanced_reachable_and_seeded() {
        let c = ctx();
        let mut counts = [0; 16];
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(1);
        let eps = sample(&c, TaskKind::ObjectNav, 40, "val", &mut counts, &mut rng);
        assert_eq!(eps.len(), 40);
        let mug = counts[10];
        let vase = counts[15];
        assert_eq!(mug + vase, 40);
        assert!(
            (12..=28).contains(&mug),
            "class balancing: {mug} mugs vs {vase} vases"
        );
        for e in &eps {
            assert!(c.nav.is_reachable(e.start.x, e.start.y));
            assert_eq!(e.start.yaw_deg % 30.0, 0.0);
            assert_eq!(e.start.pitch_deg, 30.0);
            assert!(e.shortest_path_geodesic.is_some_and(|d| d > 0.0));
            if e.target.as_deref() == Some("Vase") {
                assert_eq!(
                    e.goal_ids,
                    vec!["obj_0001".to_string(), "obj_0002".to_string()]
                );
            }
        }
        let mut again = [0; 16];
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(1);
        assert_eq!(
            sample(&c, TaskKind::ObjectNav, 40, "val", &mut again, &mut rng),
            eps
        );
    }

    #[test]
    fn fleenav_episodes_record_the_furthest_distance() {
        let c = ctx();
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(2);
        let eps = sample(&c, TaskKind::FleeNav, 5, "val", &mut [0; 16], &mut rng);
        assert_eq!(eps.len(), 5);
        for e in &eps {
            // the house spans 8 m × 3 m: the furthest point is 4–8 m away
            assert!(
                e.shortest_path_l2 > 3.5 && e.shortest_path_l2 < 8.0,
                "{e:?}"
            );
            assert!(e.shortest_path_geodesic.unwrap() >= e.shortest_path_l2 - 1e-9);
        }
    }
}
