//! The house generator: runs the stages in ProcTHOR's order on a `Draft`, then checks the
//! result and regenerates from a derived seed on failure.
//!
//! Stages: interior boundary → floorplan (room growth) → walls and wall height → doors and
//! open walls → windows → materials → lights → floor objects → wall objects → small objects →
//! start pose. Every random draw comes from a `ChaCha8Rng` seeded with the house seed: stream 0
//! picks the room spec (kept across attempts, as ProcTHOR-10K re-samples with the same spec),
//! stream `attempt + 1` drives attempt `attempt`. Nothing iterates a hash map, so the same
//! seed and config give byte-identical JSON.
//!
//! Targets that end up unobservable are handled so: a small (surface) or hanging target is
//! removed before the house is emitted (with anything standing on it; ids are renumbered);
//! an unobservable floor target makes the attempt fail. A house that fails
//! [`validate::check`] is never emitted.

use std::collections::BTreeSet;
use std::time::Instant;

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rand_distr::{Beta, Distribution};

use super::assets::AssetLibrary;
use super::boundary::sample_boundary;
use super::config::HouseError;
use super::floorplan::{build_rooms, grow_floorplan, Floorplan};
use super::is_target;
use super::navgrid::NavGrid;
use super::roomspec::{sample_room_spec, RoomSpec};
use super::spec::{
    Aabb, HouseConfig, HouseSpec, LayoutFamily, PlacementKind, Pose, RoomType, SCHEMA_VERSION,
};
use super::validate::{self, Invalid};
use super::visibility::VisibilityIndex;
use super::walls::build_walls;

/// Attempts (derived seeds) before giving up on a seed.
pub const MAX_ATTEMPTS: u32 = 50;
/// Tries of the house structure (outline + floorplan) per attempt (ProcTHOR: 10).
const STRUCTURE_TRIES: usize = 10;

/// Library indices of a placed object.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct ObjMeta {
    /// Category index.
    pub category: usize,
    /// Variant index.
    pub variant: usize,
}

/// A house under construction: the `HouseSpec` filled stage by stage plus what the stages
/// need to share.
pub(crate) struct Draft<'a> {
    /// The asset library.
    pub lib: &'a AssetLibrary,
    /// The configuration.
    pub config: HouseConfig,
    /// The room spec drawn.
    pub tree: RoomSpec,
    /// Leaf room types and avoid-doors flags, by room id − 1.
    pub leaves: Vec<(RoomType, bool)>,
    /// The floorplan cells.
    pub plan: Floorplan,
    /// Cell size (m).
    pub cell_m: f64,
    /// The house so far.
    pub spec: HouseSpec,
    /// Furniture-free zones of all connections.
    pub clearances: Vec<Aabb>,
    /// Library indices per object.
    pub meta: Vec<ObjMeta>,
    /// Keep-out box (footprint plus margins) per object, for floor objects.
    pub keepouts: Vec<Option<Aabb>>,
    /// Children that must go on a receptacle: (object index, category index).
    pub forced: Vec<(usize, usize)>,
    /// Floor placements per room (ProcTHOR's `max_floor_objects`).
    pub max_floor_objects: usize,
    /// Per-house bias added to small-object spawn probabilities.
    pub house_bias: f64,
    /// (category, variant, palette) already used by `unique_per_house` categories.
    pub used_looks: BTreeSet<(usize, usize, usize)>,
}

/// A `ChaCha8Rng` for `seed` on stream `stream`.
pub fn stream_rng(seed: u64, stream: u64) -> ChaCha8Rng {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    rng.set_stream(stream);
    rng
}

/// Draws ProcTHOR's `max_floor_objects`: 1, 4, 5, 6, 7 with p = .005, .01, .02, .10, .865.
fn sample_max_floor_objects(rng: &mut impl Rng) -> usize {
    let u = rng.random::<f64>();
    let table = [(0.005, 1), (0.015, 4), (0.035, 5), (0.135, 6)];
    table.iter().find(|(p, _)| u < *p).map_or(7, |&(_, n)| n)
}

impl<'a> Draft<'a> {
    /// Stages 1–3: outline, floorplan (up to [`STRUCTURE_TRIES`] tries), rooms, walls and
    /// wall height, plus the per-house sampling variables.
    pub(crate) fn structure(
        id: &str,
        seed: u64,
        attempt: u32,
        config: &HouseConfig,
        lib: &'a AssetLibrary,
        tree: &RoomSpec,
        rng: &mut impl Rng,
    ) -> Result<Draft<'a>, String> {
        let [c_lo, c_hi] = config.cell_size_m;
        let cell_m = rng.random_range(c_lo..=c_hi);
        let dense = config.layout == LayoutFamily::RobothorLike;
        let max_floor_objects = sample_max_floor_objects(rng) + if dense { 2 } else { 0 };
        let house_bias = -0.3
            + 0.4 * Beta::new(3.5, 1.9).map_or(0.5, |b| b.sample(rng))
            + if dense { 0.1 } else { 0.0 };
        let n_rooms = tree.room_count();
        let leaves = tree.leaves();
        let mut found = None;
        for _ in 0..STRUCTURE_TRIES {
            let boundary = sample_boundary(n_rooms, config.layout, tree.dims, rng);
            if let Some(plan) = grow_floorplan(&boundary, tree, rng) {
                if let Some(rooms) = build_rooms(&plan, cell_m, &leaves) {
                    found = Some((plan, rooms));
                    break;
                }
            }
        }
        let (plan, rooms) = found.ok_or_else(|| "no valid floorplan".to_string())?;
        let walls = build_walls(&plan, cell_m);
        let wall_height_m = match config.wall_height_m {
            Some(h) => h,
            None => 2.5 + 4.5 * Beta::new(1.25, 5.5).map_or(0.2, |b| b.sample(rng)),
        };
        let spec = HouseSpec {
            schema_version: SCHEMA_VERSION,
            id: id.to_string(),
            seed,
            attempt,
            config: config.clone(),
            room_spec: tree.name.to_string(),
            wall_height_m,
            wall_thickness_m: config.wall_thickness_m,
            rooms,
            walls,
            doors: Vec::new(),
            objects: Vec::new(),
            lights: Vec::new(),
            start_pose: Pose {
                x: 0.0,
                y: 0.0,
                yaw_deg: 0.0,
                pitch_deg: 30.0,
            },
        };
        Ok(Draft {
            lib,
            config: config.clone(),
            tree: tree.clone(),
            leaves,
            plan,
            cell_m,
            spec,
            clearances: Vec::new(),
            meta: Vec::new(),
            keepouts: Vec::new(),
            forced: Vec::new(),
            max_floor_objects,
            house_bias,
            used_looks: BTreeSet::new(),
        })
    }
}

/// Removes unobservable surface and hanging targets (and what stands on them), renumbering
/// object ids in order; returns whether anything was removed.
fn prune_unobservable(spec: &mut HouseSpec, grid: &NavGrid) -> bool {
    let vis = VisibilityIndex::new(spec);
    let mut drop: Vec<bool> = spec
        .objects
        .iter()
        .enumerate()
        .map(|(i, o)| {
            is_target(&o.category)
                && matches!(o.placement, PlacementKind::Surface | PlacementKind::Hanging)
                && !vis.observable(spec, grid, i)
        })
        .collect();
    if !drop.contains(&true) {
        return false;
    }
    // children of dropped objects go too (parents come first in placement order)
    for i in 0..spec.objects.len() {
        if let Some(p) = &spec.objects[i].parent {
            if spec
                .objects
                .iter()
                .position(|q| &q.id == p)
                .is_some_and(|k| drop[k])
            {
                drop[i] = true;
            }
        }
    }
    let old: Vec<_> = std::mem::take(&mut spec.objects);
    let mut renamed: Vec<(String, String)> = Vec::new();
    for (o, gone) in old.into_iter().zip(&drop) {
        if !gone {
            let id = format!("obj_{:04}", spec.objects.len());
            renamed.push((o.id.clone(), id.clone()));
            spec.objects.push(super::spec::ObjectSpec { id, ..o });
        }
    }
    for o in &mut spec.objects {
        if let Some(p) = &o.parent {
            o.parent = renamed
                .iter()
                .find(|(from, _)| from == p)
                .map(|(_, to)| to.clone());
        }
    }
    true
}

/// One attempt: all stages, pruning, and the validity check.
fn attempt_house(
    id: &str,
    seed: u64,
    attempt: u32,
    config: &HouseConfig,
    lib: &AssetLibrary,
    tree: &RoomSpec,
) -> Result<(HouseSpec, NavGrid), String> {
    let mut rng = stream_rng(seed, u64::from(attempt) + 1);
    let mut d = Draft::structure(id, seed, attempt, config, lib, tree, &mut rng)?;
    d.place_doors(&mut rng);
    d.place_windows(&mut rng);
    d.paint(&mut rng);
    d.place_lights(&mut rng);
    d.place_floor_objects(&mut rng);
    d.place_wall_objects(&mut rng);
    d.place_small_objects(&mut rng);
    d.place_start(&mut rng)?;
    let mut spec = d.spec;
    let mut grid = NavGrid::build(&spec);
    let mut verdict = validate::check(&spec, &grid);
    if matches!(verdict, Err(Invalid::TargetNotObservable { .. }))
        && prune_unobservable(&mut spec, &grid)
    {
        grid = NavGrid::build(&spec);
        verdict = validate::check(&spec, &grid);
    }
    verdict.map_err(|e| e.to_string())?;
    Ok((spec, grid))
}

/// Generates house `id` from `seed` and `config` with objects from `lib`, also returning its
/// navigation grid.
///
/// # Errors
/// [`HouseError::Config`] for a bad config, [`HouseError::NoRoomSpec`] if no room spec fits
/// the room range, [`HouseError::NoValidHouse`] if [`MAX_ATTEMPTS`] attempts all fail.
pub fn generate_with_grid(
    id: &str,
    seed: u64,
    config: &HouseConfig,
    lib: &AssetLibrary,
) -> Result<(HouseSpec, NavGrid), HouseError> {
    config.validate()?;
    let tree = sample_room_spec(
        config.layout,
        config.rooms_min,
        config.rooms_max,
        &mut stream_rng(seed, 0),
    )?;
    let mut last = String::new();
    for attempt in 0..MAX_ATTEMPTS {
        match attempt_house(id, seed, attempt, config, lib, &tree) {
            Ok(out) => return Ok(out),
            Err(why) => last = why,
        }
    }
    Err(HouseError::NoValidHouse {
        id: id.to_string(),
        seed,
        attempts: MAX_ATTEMPTS,
        last,
    })
}

/// Generates house `id` from `seed` and `config` with objects from `lib`.
///
/// # Errors
/// As [`generate_with_grid`].
pub fn generate(
    id: &str,
    seed: u64,
    config: &HouseConfig,
    lib: &AssetLibrary,
) -> Result<HouseSpec, HouseError> {
    generate_with_grid(id, seed, config, lib).map(|(spec, _)| spec)
}

/// The id of house `index` of a numbered set: `house-XXXXX` (five digits).
pub fn numbered_id(index: u32) -> String {
    format!("house-{index:05}")
}

/// House `index` of a numbered set with base seed `base_seed`: id [`numbered_id`] and seed
/// `seeding::derive(base_seed, "house", index)`, as `promptnav generate` and the built-in
/// splits number their houses.
///
/// # Errors
/// As [`generate_with_grid`].
pub fn generate_numbered(
    index: u32,
    base_seed: u64,
    config: &HouseConfig,
    lib: &AssetLibrary,
) -> Result<HouseSpec, HouseError> {
    let seed = crate::seeding::derive(base_seed, "house", u64::from(index));
    generate(&numbered_id(index), seed, config, lib)
}

/// Generates `n` five-room ProcTHOR houses (seeds 0..n, built-in library) on this thread and
/// returns houses per second, generation and validation included.
pub fn bench_generate(n: u64) -> f64 {
    let config = HouseConfig {
        rooms_min: 5,
        rooms_max: 5,
        ..HouseConfig::default()
    };
    let lib = AssetLibrary::builtin();
    let t0 = Instant::now();
    let made = (0..n)
        .filter(|&s| generate(&format!("bench-{s}"), s, &config, lib).is_ok())
        .count();
    made as f64 / t0.elapsed().as_secs_f64()
}

#[cfg(test)]
mod tests {
    use std::collections::{BTreeMap, BTreeSet};

    use super::*;
    use crate::house::assets::VariantSplit;
    use crate::house::geometry::{
        door_clearances, overlaps_3d, overlaps_xy, part_aabb, parts_aabb, static_boxes, WallFrame,
    };
    use crate::house::spec::{OpeningKind, Split};
    use crate::house::validate::on_floor;
    use crate::house::visibility::observable;

    const PROCTHOR_COUNTS: [u32; 9] = [1, 2, 3, 4, 5, 6, 7, 8, 10];
    const SPLITS: [Split; 3] = [Split::Train, Split::Val, Split::Test];

    /// The k-th configuration of the property sweep: ProcTHOR room counts 1..=10 (no spec has
    /// 9), RoboTHOR-like 2..=5, all splits, sampled wall heights every fourth house.
    fn sweep_config(k: usize) -> HouseConfig {
        let split = SPLITS[k % 3];
        let mut c = if k % 2 == 0 {
            let n = PROCTHOR_COUNTS[(k / 2) % PROCTHOR_COUNTS.len()];
            HouseConfig {
                rooms_min: n,
                rooms_max: n,
                ..HouseConfig::default()
            }
        } else {
            let n = 2 + ((k / 2) % 4) as u32;
            HouseConfig {
                rooms_min: n,
                rooms_max: n,
                ..HouseConfig::robothor_like()
            }
        };
        c.split = split;
        if k % 4 == 3 {
            c.wall_height_m = None;
        }
        c
    }

    fn inside(p: [f64; 3], b: &Aabb) -> bool {
        (0..3).all(|k| b.min[k] - 1e-9 <= p[k] && p[k] <= b.max[k] + 1e-9)
    }

    /// Every property of one generated house, checked independently of `validate::check`.
    fn assert_house(h: &HouseSpec, g: &NavGrid, lib: &AssetLibrary) {
        let ctx = format!(
            "{} seed {} ({} rooms, {:?})",
            h.id,
            h.seed,
            h.rooms.len(),
            h.config.layout
        );
        let report = validate::check(h, g);
        assert!(report.is_ok(), "{ctx}: {report:?}");
        // rooms: ids 1.., count in range, at least 5 reachable lattice points each
        let n = h.rooms.len() as u32;
        assert!(
            (h.config.rooms_min..=h.config.rooms_max).contains(&n),
            "{ctx}"
        );
        assert_eq!(
            h.rooms.iter().map(|r| r.id).collect::<Vec<_>>(),
            (1..=n).collect::<Vec<_>>()
        );
        let mut per_room: BTreeMap<u32, usize> = BTreeMap::new();
        for p in g.lattice() {
            *per_room
                .entry(g.room_at(p[0], p[1]).unwrap_or(0))
                .or_insert(0) += 1;
        }
        assert!(
            !per_room.contains_key(&0),
            "{ctx}: lattice point outside rooms"
        );
        for r in &h.rooms {
            assert!(
                per_room.get(&r.id).copied().unwrap_or(0) >= 5,
                "{ctx}: room {}",
                r.id
            );
        }
        assert!(g.is_reachable(h.start_pose.x, h.start_pose.y), "{ctx}");
        let sp = h.start_pose;
        assert!(
            (sp.x / 0.25).fract() == 0.0
                && (sp.y / 0.25).fract() == 0.0
                && sp.yaw_deg % 90.0 == 0.0
                && sp.pitch_deg == 30.0
        );
        // lights: one sun plus one per room, at most 8
        assert!(
            h.lights.len() <= 8 && h.lights.len() == 1 + h.rooms.len().min(7),
            "{ctx}"
        );
        assert!(
            h.lights[0].directional
                && h.lights[1..]
                    .iter()
                    .all(|l| !l.directional && l.room.is_some())
        );
        // ids
        for (k, o) in h.objects.iter().enumerate() {
            assert_eq!(o.id, format!("obj_{k:04}"));
        }
        for (k, w) in h.walls.iter().enumerate() {
            assert_eq!(w.id, format!("wall_{k:03}"));
        }
        for (k, d) in h.doors.iter().enumerate() {
            assert_eq!(d.id, format!("door_{k:02}"));
        }
        // geometry of objects: exact AABBs, splits, floor rules
        let boxes = static_boxes(h);
        let zones: Vec<(String, Aabb)> = h
            .doors
            .iter()
            .flat_map(|d| {
                let w = h.walls.iter().find(|w| w.id == d.wall).cloned();
                let z = w
                    .map(|w| door_clearances(d, &w, h.wall_thickness_m, h.config.door_height_m))
                    .unwrap_or_default();
                z.into_iter().map(move |z| (d.id.clone(), z))
            })
            .collect();
        for o in &h.objects {
            assert_eq!(parts_aabb(&o.parts), Some(o.aabb), "{ctx}: {}", o.id);
            let cat = lib.category(&o.category).cloned();
            let Some(cat) = cat else {
                panic!("{ctx}: unknown category {}", o.category)
            };
            let v = cat.variants.iter().find(|v| v.name == o.variant).cloned();
            let Some(v) = v else {
                panic!("{ctx}: unknown variant {}", o.variant)
            };
            assert!(
                v.split.allows(h.config.split),
                "{ctx}: {} is a {:?} variant",
                o.variant,
                v.split
            );
            assert_eq!(v.placement, o.placement);
            if on_floor(o.placement) {
                assert_eq!(o.yaw_deg.rem_euclid(90.0), 0.0);
                assert!(
                    o.aabb.min[2].abs() < 1e-9,
                    "{ctx}: {} not on the floor",
                    o.id
                );
                for b in &boxes {
                    assert!(
                        !overlaps_3d(&o.aabb, &b.aabb, 1e-6),
                        "{ctx}: {} in {}",
                        o.id,
                        b.owner
                    );
                }
                for (d, z) in &zones {
                    assert!(
                        !overlaps_xy(&o.aabb, z, 1e-6),
                        "{ctx}: {} in clearance of {d}",
                        o.id
                    );
                }
                for p in h
                    .objects
                    .iter()
                    .filter(|p| p.id > o.id && on_floor(p.placement))
                {
                    assert!(
                        !overlaps_xy(&o.aabb, &p.aabb, 1e-6),
                        "{ctx}: {} overlaps {}",
                        o.id,
                        p.id
                    );
                }
            }
            if o.placement == PlacementKind::Surface {
                let parent = h.objects.iter().find(|p| Some(&p.id) == o.parent.as_ref());
                let Some(parent) = parent else {
                    panic!("{ctx}: {} has no parent", o.id)
                };
                let pv = lib
                    .category(&parent.category)
                    .and_then(|c| c.variants.iter().find(|v| v.name == parent.variant));
                let top = pv
                    .and_then(|v| v.surface)
                    .map(|k| part_aabb(&parent.parts[k]));
                let Some(top) = top else {
                    panic!("{ctx}: parent {} has no surface", parent.id)
                };
                assert!(
                    (o.aabb.min[2] - top.max[2]).abs() < 1e-9,
                    "{ctx}: {} floats",
                    o.id
                );
                for k in 0..2 {
                    assert!(
                        o.aabb.min[k] >= top.min[k] && o.aabb.max[k] <= top.max[k],
                        "{ctx}: {} overhangs",
                        o.id
                    );
                }
                for p in h
                    .objects
                    .iter()
                    .filter(|p| p.id != o.id && p.id != parent.id)
                {
                    assert!(
                        !overlaps_3d(&o.aabb, &p.aabb, 1e-6),
                        "{ctx}: {} overlaps {}",
                        o.id,
                        p.id
                    );
                }
            }
            if o.placement == PlacementKind::Hanging {
                assert!(
                    o.aabb.min[2] >= 1.0 - 1e-9 && o.aabb.max[2] <= h.wall_height_m,
                    "{ctx}: {}",
                    o.id
                );
            }
            let room = &h.rooms[o.room as usize - 1];
            let c = o.aabb.center();
            assert!(
                crate::house::geometry::point_in_polygon(&room.polygon, c[0], c[1]),
                "{ctx}: {} outside room {}",
                o.id,
                o.room
            );
            // wall furniture and hanging objects have solid wall right behind their back
            if matches!(o.placement, PlacementKind::Wall | PlacementKind::Hanging) {
                let (sn, cs) = crate::house::geometry::sin_cos_deg(o.yaw_deg);
                let depth = if sn.abs() > 0.5 {
                    o.aabb.max[1] - o.aabb.min[1]
                } else {
                    o.aabb.max[0] - o.aabb.min[0]
                };
                let c = o.aabb.center();
                let back = 0.5 * depth + 0.05;
                let z = if o.placement == PlacementKind::Wall {
                    0.05
                } else {
                    c[2]
                };
                let p = [c[0] - cs * back, c[1] - sn * back, z];
                assert!(
                    boxes.iter().any(|b| inside(p, &b.aabb)),
                    "{ctx}: no wall behind {} ({})",
                    o.id,
                    o.category
                );
            }
        }
        // targets are observable
        for (i, o) in h.objects.iter().enumerate() {
            if crate::house::is_target(&o.category) {
                assert!(
                    observable(h, g, i),
                    "{ctx}: {} ({}) hidden",
                    o.id,
                    o.category
                );
            }
        }
        // openings: a passable gap at every connection, none at windows
        let covered = |p: [f64; 3]| boxes.iter().any(|b| inside(p, &b.aabb));
        for d in &h.doors {
            assert!(
                !covered([d.center[0], d.center[1], 0.5]),
                "{ctx}: {} walled up",
                d.id
            );
            if d.kind != OpeningKind::Open {
                assert!(
                    d.width_m >= h.config.door_width_m[0] - 1e-9
                        && d.width_m <= h.config.door_width_m[1] + 1e-9
                );
                let parts = if d.kind == OpeningKind::ExteriorDoor {
                    4
                } else {
                    3
                };
                assert!(
                    d.parts.len() >= parts,
                    "{ctx}: {} has {} parts",
                    d.id,
                    d.parts.len()
                );
            }
            let robot = h.config.robot_radius_m;
            let blocked_by_frame = d.parts.iter().map(part_aabb).any(|b| {
                b.min[2] < crate::house::navgrid::ROBOT_HEIGHT_M
                    && b.xy_distance(d.center[0], d.center[1]) < robot
            });
            assert_eq!(
                blocked_by_frame,
                d.kind == OpeningKind::ExteriorDoor,
                "{ctx}: {}",
                d.id
            );
        }
        let mut exterior = 0;
        for w in &h.walls {
            let f = WallFrame::of(w);
            let windows: Vec<_> = w
                .openings
                .iter()
                .filter(|o| o.kind == OpeningKind::Window)
                .collect();
            assert!(
                windows.len() <= 1 && (windows.is_empty() || w.openings.len() == 1),
                "{ctx}: {}",
                w.id
            );
            for o in windows {
                assert!(
                    w.rooms.contains(&None) && o.bottom_m >= 0.85 && o.top_m <= h.wall_height_m
                );
                let p = f.point(o.offset_m + 0.5 * o.width_m, 0.0);
                assert!(
                    covered([p[0], p[1], 0.5 * o.bottom_m]),
                    "{ctx}: {} no sill",
                    w.id
                );
                assert!(
                    !covered([p[0], p[1], 0.5 * (o.bottom_m + o.top_m)]),
                    "{ctx}: {} no hole",
                    w.id
                );
                let room = w
                    .rooms
                    .iter()
                    .flatten()
                    .next()
                    .map(|&id| h.rooms[id as usize - 1].room_type);
                assert_ne!(room, Some(RoomType::Bathroom));
            }
            exterior += w
                .openings
                .iter()
                .filter(|o| o.kind == OpeningKind::ExteriorDoor)
                .count();
        }
        assert_eq!(exterior, 1, "{ctx}");
        assert_eq!(
            h.doors
                .iter()
                .filter(|d| d.kind == OpeningKind::ExteriorDoor)
                .count(),
            1
        );
        if h.config.wall_height_m.is_none() {
            assert!((2.5..=7.0).contains(&h.wall_height_m));
        }
    }

    #[test]
    fn property_sweep_over_many_seeds_layouts_and_splits() {
        let lib = AssetLibrary::builtin();
        let mut seen_rooms = BTreeSet::new();
        for k in 0..360usize {
            let config = sweep_config(k);
            let seed = 1000 + k as u64;
            let out = generate_with_grid(&format!("house-{k:05}"), seed, &config, lib);
            let Ok((h, g)) = out else {
                panic!("seed {seed}: {out:?}")
            };
            assert_house(&h, &g, lib);
            seen_rooms.insert((config.layout == LayoutFamily::Procthor, h.rooms.len()));
        }
        // every ProcTHOR room count and every RoboTHOR-like one was exercised
        assert_eq!(seen_rooms.len(), PROCTHOR_COUNTS.len() + 4);
    }

    #[test]
    fn same_seed_gives_identical_json_and_other_seeds_differ() {
        let lib = AssetLibrary::builtin();
        let mut jsons = BTreeSet::new();
        for (k, seed) in [(0usize, 7u64), (3, 8), (5, 9), (10, 10), (13, 11)] {
            let c = sweep_config(k);
            let a =
                generate("h", seed, &c, lib).map(|h| serde_json::to_string(&h).unwrap_or_default());
            let b =
                generate("h", seed, &c, lib).map(|h| serde_json::to_string(&h).unwrap_or_default());
            assert!(a.is_ok());
            assert_eq!(a, b);
            jsons.insert(a.unwrap_or_default());
        }
        let c = HouseConfig::default();
        for seed in 100..110 {
            jsons.insert(
                generate("h", seed, &c, lib)
                    .map(|h| serde_json::to_string(&h).unwrap_or_default())
                    .unwrap_or_default(),
            );
        }
        assert_eq!(jsons.len(), 15);
    }

    #[test]
    fn val_and_test_houses_hold_out_variants() {
        let lib = AssetLibrary::builtin();
        let mut used: BTreeMap<&str, BTreeSet<String>> = BTreeMap::new();
        for split in SPLITS {
            let c = HouseConfig {
                rooms_min: 4,
                rooms_max: 8,
                split,
                ..HouseConfig::default()
            };
            for seed in 0..25 {
                let h = generate("h", seed, &c, lib);
                let Ok(h) = h else { panic!("{h:?}") };
                for o in &h.objects {
                    used.entry(split.name())
                        .or_default()
                        .insert(format!("{}/{}", o.category, o.variant));
                }
            }
        }
        let split_of = |name: &str| -> VariantSplit {
            let (c, v) = name.split_once('/').unwrap_or_default();
            lib.category(c)
                .and_then(|c| c.variants.iter().find(|x| x.name == v))
                .map_or(VariantSplit::Any, |v| v.split)
        };
        for split in SPLITS {
            let names = &used[split.name()];
            assert!(names.iter().all(|n| split_of(n).allows(split)), "{split:?}");
        }
        for split in [Split::Val, Split::Test] {
            let held: Vec<&String> = used[split.name()]
                .iter()
                .filter(|n| !used["train"].contains(*n))
                .collect();
            assert!(
                held.len() >= 20,
                "{split:?}: only {} held-out variants used",
                held.len()
            );
            assert!(held
                .iter()
                .all(|n| split_of(n) == VariantSplit::from(split)));
        }
    }

    #[test]
    fn failed_attempts_are_regenerated_from_derived_seeds() {
        let lib = AssetLibrary::builtin();
        // find a seed whose first attempt fails, and check the recorded attempt
        let c = HouseConfig::default();
        let mut found = false;
        for seed in 0..200 {
            let h = generate("h", seed, &c, lib);
            let Ok(h) = h else { panic!("{h:?}") };
            if h.attempt > 0 {
                let tree =
                    sample_room_spec(c.layout, c.rooms_min, c.rooms_max, &mut stream_rng(seed, 0));
                let Ok(tree) = tree else { panic!("no spec") };
                for a in 0..h.attempt {
                    assert!(attempt_house("h", seed, a, &c, lib, &tree).is_err());
                }
                assert_eq!(h.seed, seed);
                assert_eq!(h.room_spec, tree.name);
                found = true;
                break;
            }
        }
        assert!(found, "no seed needed a second attempt");
    }

    #[test]
    fn bad_inputs_are_errors_not_panics() {
        let lib = AssetLibrary::builtin();
        let c = HouseConfig {
            rooms_min: 9,
            rooms_max: 9,
            ..HouseConfig::default()
        };
        assert!(matches!(
            generate("h", 0, &c, lib),
            Err(HouseError::NoRoomSpec { rooms_min: 9, .. })
        ));
        let c = HouseConfig {
            rooms_min: 1,
            rooms_max: 1,
            ..HouseConfig::robothor_like()
        };
        assert!(matches!(
            generate("h", 0, &c, lib),
            Err(HouseError::NoRoomSpec {
                layout: "robothor-like",
                ..
            })
        ));
        let c = HouseConfig {
            max_lights: 0,
            ..HouseConfig::default()
        };
        assert!(matches!(
            generate("h", 0, &c, lib),
            Err(HouseError::Config {
                field: "max_lights",
                ..
            })
        ));
    }

    #[test]
    fn kitchen_living_connections_are_open_plan_three_times_in_four() {
        let lib = AssetLibrary::builtin();
        let c = HouseConfig {
            rooms_min: 2,
            rooms_max: 2,
            ..HouseConfig::default()
        };
        let mut kinds: BTreeMap<&str, usize> = BTreeMap::new();
        for seed in 0..300 {
            let Ok(h) = generate("h", seed, &c, lib) else {
                continue;
            };
            let types: Vec<RoomType> = h.rooms.iter().map(|r| r.room_type).collect();
            if types != [RoomType::Kitchen, RoomType::LivingRoom] {
                continue;
            }
            for d in h
                .doors
                .iter()
                .filter(|d| d.kind != OpeningKind::ExteriorDoor)
            {
                let k = match d.kind {
                    OpeningKind::Door => "door",
                    OpeningKind::Frame => "frame",
                    _ => "open",
                };
                *kinds.entry(k).or_insert(0) += 1;
            }
        }
        let total: usize = kinds.values().sum();
        let open =
            kinds.get("frame").copied().unwrap_or(0) + kinds.get("open").copied().unwrap_or(0);
        assert!(total > 80, "{kinds:?}");
        let p = open as f64 / total as f64;
        assert!((0.62..0.88).contains(&p), "{kinds:?}");
        assert!(
            kinds.get("frame").copied().unwrap_or(0) > 10
                && kinds.get("open").copied().unwrap_or(0) > 10
        );
    }

    #[test]
    fn robothor_like_houses_are_smaller_and_denser() {
        let lib = AssetLibrary::builtin();
        let stats = |c: &HouseConfig| {
            let (mut area, mut objects, mut rooms) = (0.0, 0usize, 0usize);
            for seed in 0..30 {
                if let Ok(h) = generate("h", seed, c, lib) {
                    area += h
                        .rooms
                        .iter()
                        .map(|r| crate::house::geometry::polygon_area(&r.polygon))
                        .sum::<f64>();
                    objects += h.objects.iter().filter(|o| on_floor(o.placement)).count();
                    rooms += h.rooms.len();
                }
            }
            (area / rooms as f64, objects as f64 / area)
        };
        let pt = HouseConfig {
            rooms_min: 2,
            rooms_max: 5,
            ..HouseConfig::default()
        };
        let (room_area_pt, density_pt) = stats(&pt);
        let (room_area_rt, density_rt) = stats(&HouseConfig::robothor_like());
        assert!(
            room_area_rt < 0.8 * room_area_pt,
            "{room_area_rt} vs {room_area_pt}"
        );
        assert!(density_rt > density_pt, "{density_rt} vs {density_pt}");
    }

    #[test]
    fn big_houses_light_the_largest_rooms() {
        let lib = AssetLibrary::builtin();
        let c = HouseConfig {
            rooms_min: 10,
            rooms_max: 10,
            ..HouseConfig::default()
        };
        let h = generate("h", 5, &c, lib);
        let Ok(h) = h else { panic!("{h:?}") };
        assert_eq!(h.lights.len(), 8);
        let area =
            |id: u32| crate::house::geometry::polygon_area(&h.rooms[id as usize - 1].polygon);
        let lit: Vec<u32> = h.lights.iter().filter_map(|l| l.room).collect();
        let smallest_lit = lit.iter().map(|&id| area(id)).fold(f64::INFINITY, f64::min);
        let largest_dark = h
            .rooms
            .iter()
            .filter(|r| !lit.contains(&r.id))
            .map(|r| area(r.id))
            .fold(0.0, f64::max);
        assert!(smallest_lit >= largest_dark);
        // point lights sit inside their rooms under the wall top
        for l in h.lights.iter().filter(|l| !l.directional) {
            let room = l.room.map(|id| &h.rooms[id as usize - 1]);
            assert!(
                room.is_some_and(|r| crate::house::geometry::point_in_polygon(
                    &r.polygon, l.pos[0], l.pos[1]
                ))
            );
            assert!((l.pos[2] - (h.wall_height_m - 0.2)).abs() < 1e-9);
        }
    }

    #[test]
    #[ignore = "timing figure, printed; run in release mode"]
    fn bench_five_room_houses() {
        let n = 300;
        let rate = bench_generate(n);
        println!(
            "{rate:.0} five-room houses/s ({:.2} ms each)",
            1000.0 / rate
        );
    }
}
