//! Stage 4: doors, door frames and open walls between rooms, and the exterior door
//! (ProcTHOR's `doors.py`).
//!
//! Which pairs get an opening follows the room-spec tree: inside each sibling group, take an
//! unconnected sibling, try the others in random order (single-door leaves such as bathrooms
//! last) and connect the first that shares a wall; between groups, leaves flagged
//! `avoid_doors` are used only when nothing else shares a wall. Then recurse into meta rooms.
//! Deviation: if the rooms are still not all connected, adjacent rooms of different components
//! are joined until they are (ProcTHOR leaves that to the validity check).
//!
//! A Kitchen–LivingRoom pair becomes open-plan with p = 0.75 (then half a bare frame, half the
//! whole wall removed); other pairs get a door. The wall is drawn among the pair's shared
//! walls weighted by length, the width uniformly in `config.door_width_m`, the offset
//! uniformly where it fits. Door frames are real geometry: two jambs and a header, slightly
//! deeper than the wall; an open door's leaf lies flat against the wall beside the opening
//! when the wall has room for it. One closed exterior door goes on an outside wall of a
//! kitchen or living room (any room if there is none).

use std::collections::BTreeMap;

use rand::seq::SliceRandom;
use rand::Rng;

use super::config::{min_wall_for_door, END_MARGIN_M, HEADER_M, JAMB_M};
use super::generate::Draft;
use super::geometry::{door_clearances, WallFrame};
use super::roomspec::SpecNode;
use super::spec::{Aabb, Door, Opening, OpeningKind, Part, RoomType, Shape};

/// How far jambs and header stand out of each wall face (m).
pub const FRAME_PROUD_M: f64 = 0.02;
/// Thickness of a door leaf (m).
pub const LEAF_M: f64 = 0.04;
/// Gap between a leaf and the floor, the frame and the wall (m).
const LEAF_GAP_M: f64 = 0.005;
/// Probability that a Kitchen–LivingRoom connection is open-plan (ProcTHOR).
pub const OPEN_PLAN_P: f64 = 0.75;

/// An axis-aligned colliding box part filling `b`.
fn box_part(b: &Aabb, rgba: [f32; 4]) -> Part {
    Part {
        shape: Shape::Box {
            half: [0, 1, 2].map(|k| 0.5 * (b.max[k] - b.min[k])),
        },
        pos: b.center(),
        quat: [1.0, 0.0, 0.0, 0.0],
        rgba,
        collide: true,
    }
}

/// Jambs and header of an opening starting `offset` m along the wall with passage `width` m
/// and passage height `height` m, in a wall `thickness` m thick.
pub fn frame_parts(
    f: &WallFrame,
    offset: f64,
    width: f64,
    height: f64,
    thickness: f64,
    rgba: [f32; 4],
) -> Vec<Part> {
    let d = 0.5 * thickness + FRAME_PROUD_M;
    let end = offset + width + 2.0 * JAMB_M;
    vec![
        box_part(
            &f.slab([offset, offset + JAMB_M], [-d, d], [0.0, height]),
            rgba,
        ),
        box_part(&f.slab([end - JAMB_M, end], [-d, d], [0.0, height]), rgba),
        box_part(
            &f.slab([offset, end], [-d, d], [height, height + HEADER_M]),
            rgba,
        ),
    ]
}

/// Sets of room ids: the leaves under each sibling node, with its avoid-doors flag.
fn sibling_groups(nodes: &[SpecNode], first: u32) -> Vec<(Vec<u32>, bool)> {
    let mut next = first;
    nodes
        .iter()
        .map(|n| {
            let k = n.leaf_count() as u32;
            let ids: Vec<u32> = (next..next + k).collect();
            next += k;
            (
                ids,
                matches!(
                    n,
                    SpecNode::Leaf {
                        avoid_doors: true,
                        ..
                    }
                ),
            )
        })
        .collect()
}

/// The pairs the room-spec tree asks to connect, in order.
fn tree_pairs(
    nodes: &[SpecNode],
    first: u32,
    shared: &BTreeMap<(u32, u32), Vec<usize>>,
    avoid: &[bool],
    pairs: &mut Vec<(u32, u32)>,
    rng: &mut impl Rng,
) {
    let groups = sibling_groups(nodes, first);
    let k = groups.len();
    let mut order: Vec<usize> = (0..k).collect();
    order.shuffle(rng);
    let mut connected = vec![false; k];
    for &i in &order {
        if connected[i] || k < 2 {
            continue;
        }
        let mut others: Vec<usize> = (0..k).filter(|&j| j != i).collect();
        others.shuffle(rng);
        others.sort_by_key(|&j| groups[j].1);
        for j in others {
            let mut cands: Vec<(u32, u32)> = Vec::new();
            for &a in &groups[i].0 {
                for &b in &groups[j].0 {
                    let key = (a.min(b), a.max(b));
                    if shared.contains_key(&key) {
                        cands.push(key);
                    }
                }
            }
            // between groups, use single-door leaves only if nothing else touches
            let plain: Vec<(u32, u32)> = cands
                .iter()
                .copied()
                .filter(|&(a, b)| !avoid[a as usize - 1] && !avoid[b as usize - 1])
                .collect();
            let pool = if plain.is_empty() { cands } else { plain };
            if let Some(&p) = pool.get(rng.random_range(0..pool.len().max(1))) {
                if !pairs.contains(&p) {
                    pairs.push(p);
                }
                connected[i] = true;
                connected[j] = true;
                break;
            }
        }
    }
    for (node, (ids, _)) in nodes.iter().zip(&groups) {
        if let SpecNode::Meta { children, .. } = node {
            tree_pairs(children, ids[0], shared, avoid, pairs, rng);
        }
    }
}

/// Component label of each room under the pairs (union–find, 1-based ids).
fn components(n: usize, pairs: &[(u32, u32)]) -> Vec<usize> {
    let mut parent: Vec<usize> = (0..n).collect();
    fn root(p: &mut [usize], mut x: usize) -> usize {
        while p[x] != x {
            p[x] = p[p[x]];
            x = p[x];
        }
        x
    }
    for &(a, b) in pairs {
        let (ra, rb) = (
            root(&mut parent, a as usize - 1),
            root(&mut parent, b as usize - 1),
        );
        parent[ra.max(rb)] = ra.min(rb);
    }
    (0..n).map(|x| root(&mut parent, x)).collect()
}

/// Picks an index weighted by `w`.
fn weighted(w: &[f64], rng: &mut impl Rng) -> Option<usize> {
    let total: f64 = w.iter().sum();
    if total <= 0.0 {
        return None;
    }
    let mut u = rng.random::<f64>() * total;
    for (k, &x) in w.iter().enumerate() {
        if u < x {
            return Some(k);
        }
        u -= x;
    }
    w.iter().rposition(|&x| x > 0.0)
}

impl Draft<'_> {
    /// Places every connection and the exterior door, and computes the clearance zones.
    pub(crate) fn place_doors(&mut self, rng: &mut impl Rng) {
        let n = self.spec.rooms.len();
        let mut shared: BTreeMap<(u32, u32), Vec<usize>> = BTreeMap::new();
        for (k, w) in self.spec.walls.iter().enumerate() {
            if let [Some(a), Some(b)] = w.rooms {
                shared.entry((a.min(b), a.max(b))).or_default().push(k);
            }
        }
        let avoid: Vec<bool> = self.leaves.iter().map(|l| l.1).collect();
        let mut pairs = Vec::new();
        tree_pairs(
            &self.tree.nodes.clone(),
            1,
            &shared,
            &avoid,
            &mut pairs,
            rng,
        );
        // join what the tree left apart
        loop {
            let comp = components(n, &pairs);
            let across: Vec<(u32, u32)> = shared
                .keys()
                .copied()
                .filter(|&(a, b)| comp[a as usize - 1] != comp[b as usize - 1])
                .collect();
            if across.is_empty() {
                break;
            }
            let plain: Vec<(u32, u32)> = across
                .iter()
                .copied()
                .filter(|&(a, b)| !avoid[a as usize - 1] && !avoid[b as usize - 1])
                .collect();
            let pool = if plain.is_empty() { across } else { plain };
            pairs.push(pool[rng.random_range(0..pool.len())]);
        }
        let colors = &self.lib.materials().door_colors;
        let c = colors[rng.random_range(0..colors.len())];
        let rgba = [c[0], c[1], c[2], 1.0];
        for (a, b) in pairs {
            let types = [a, b].map(|id| self.spec.rooms[id as usize - 1].room_type);
            let open_plan = types.contains(&RoomType::Kitchen)
                && types.contains(&RoomType::LivingRoom)
                && rng.random::<f64>() < OPEN_PLAN_P;
            let kind = match (open_plan, rng.random::<f64>() < 0.5) {
                (false, _) => OpeningKind::Door,
                (true, true) => OpeningKind::Frame,
                (true, false) => OpeningKind::Open,
            };
            self.add_connection(&shared[&(a, b)], kind, rgba, rng);
        }
        // exterior door, preferring kitchens and living rooms
        let outside: Vec<usize> = (0..self.spec.walls.len())
            .filter(|&k| {
                self.spec.walls[k]
                    .rooms
                    .iter()
                    .filter(|r| r.is_none())
                    .count()
                    == 1
            })
            .collect();
        let social = |k: &usize| {
            self.spec.walls[*k].rooms.iter().flatten().any(|&id| {
                matches!(
                    self.spec.rooms[id as usize - 1].room_type,
                    RoomType::Kitchen | RoomType::LivingRoom
                )
            })
        };
        let preferred: Vec<usize> = outside.iter().copied().filter(social).collect();
        let pool = if preferred.is_empty() {
            outside
        } else {
            preferred
        };
        self.add_connection(&pool, OpeningKind::ExteriorDoor, rgba, rng);
        let t = self.spec.wall_thickness_m;
        let h = self.config.door_height_m;
        self.clearances = self
            .spec
            .doors
            .iter()
            .flat_map(|d| {
                let w = self.spec.walls.iter().find(|w| w.id == d.wall);
                w.map(|w| door_clearances(d, w, t, h)).unwrap_or_default()
            })
            .collect();
    }

    /// Cuts one connection of `kind` into one of `walls` (weighted by length, long enough).
    fn add_connection(
        &mut self,
        walls: &[usize],
        kind: OpeningKind,
        rgba: [f32; 4],
        rng: &mut impl Rng,
    ) {
        let t = self.spec.wall_thickness_m;
        let [w_lo, w_hi] = self.config.door_width_m;
        let width = rng.random_range(w_lo..=w_hi);
        let lens: Vec<f64> = walls
            .iter()
            .map(|&k| WallFrame::of(&self.spec.walls[k]).len)
            .collect();
        let fits = |len: f64| kind == OpeningKind::Open || len >= min_wall_for_door(w_lo, t);
        let weights: Vec<f64> = lens
            .iter()
            .map(|&l| if fits(l) { l } else { 0.0 })
            .collect();
        let Some(pick) = weighted(&weights, rng) else {
            return;
        };
        let k = walls[pick];
        let f = WallFrame::of(&self.spec.walls[k]);
        let door_id = format!("door_{:02}", self.spec.doors.len());
        let height = self.config.door_height_m;
        let (opening, door) = if kind == OpeningKind::Open {
            let opening = Opening {
                kind,
                offset_m: 0.0,
                width_m: f.len,
                bottom_m: 0.0,
                top_m: self.spec.wall_height_m,
            };
            let door = Door {
                id: door_id,
                kind,
                wall: self.spec.walls[k].id.clone(),
                rooms: self.spec.walls[k].rooms,
                center: f.point(0.5 * f.len, 0.0),
                width_m: f.len,
                parts: Vec::new(),
            };
            (opening, door)
        } else {
            // passage width, shrunk to the wall if needed (never below the configured minimum)
            let width = width.min(f.len - (min_wall_for_door(0.0, t)));
            let hole = width + 2.0 * JAMB_M;
            let lo = 0.5 * t + END_MARGIN_M;
            let offset = rng.random_range(lo..=(f.len - lo - hole).max(lo));
            let mut parts = frame_parts(&f, offset, width, height, t, rgba);
            match kind {
                OpeningKind::ExteriorDoor => {
                    let leaf = f.slab(
                        [
                            offset + JAMB_M + LEAF_GAP_M,
                            offset + JAMB_M + width - LEAF_GAP_M,
                        ],
                        [-0.5 * LEAF_M, 0.5 * LEAF_M],
                        [LEAF_GAP_M, height - LEAF_GAP_M],
                    );
                    parts.push(box_part(&leaf, rgba));
                }
                OpeningKind::Door => {
                    if let Some(leaf) = self.open_leaf(&f, k, offset, width, rng) {
                        parts.push(box_part(&leaf, rgba));
                    }
                }
                _ => {}
            }
            let opening = Opening {
                kind,
                offset_m: offset,
                width_m: hole,
                bottom_m: 0.0,
                top_m: height + HEADER_M,
            };
            let door = Door {
                id: door_id,
                kind,
                wall: self.spec.walls[k].id.clone(),
                rooms: self.spec.walls[k].rooms,
                center: f.point(offset + 0.5 * hole, 0.0),
                width_m: width,
                parts,
            };
            (opening, door)
        };
        let wall = &mut self.spec.walls[k];
        wall.openings.push(opening);
        wall.openings
            .sort_by(|p, q| p.offset_m.total_cmp(&q.offset_m));
        self.spec.doors.push(door);
    }

    /// An open leaf lying flat against the wall beside the opening, on a room side and at a
    /// hinge end where the wall is long enough; `None` if it fits nowhere.
    fn open_leaf(
        &self,
        f: &WallFrame,
        wall: usize,
        offset: f64,
        width: f64,
        rng: &mut impl Rng,
    ) -> Option<Aabb> {
        let t = self.spec.wall_thickness_m;
        let mut sides: Vec<f64> = [(0usize, -1.0), (1usize, 1.0)]
            .iter()
            .filter(|(s, _)| self.spec.walls[wall].rooms[*s].is_some())
            .map(|&(_, sign)| sign)
            .collect();
        sides.shuffle(rng);
        let mut ends = [false, true];
        ends.shuffle(rng);
        let end = offset + width + 2.0 * JAMB_M;
        let limit = 0.5 * t + FRAME_PROUD_M;
        for &sign in &sides {
            for &at_b in &ends {
                let span = if at_b {
                    [end + LEAF_GAP_M, end + LEAF_GAP_M + width]
                } else {
                    [offset - LEAF_GAP_M - width, offset - LEAF_GAP_M]
                };
                if span[0] >= limit && span[1] <= f.len - limit {
                    let c0 = sign * (0.5 * t + LEAF_GAP_M);
                    let c1 = sign * (0.5 * t + LEAF_GAP_M + LEAF_M);
                    return Some(f.slab(
                        span,
                        [c0, c1],
                        [LEAF_GAP_M, self.config.door_height_m - LEAF_GAP_M],
                    ));
                }
            }
        }
        None
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::house::assets::AssetLibrary;
    use crate::house::generate::stream_rng;
    use crate::house::roomspec::sample_room_spec;
    use crate::house::spec::HouseConfig;

    #[test]
    fn frame_parts_are_two_jambs_and_a_header_around_the_passage() {
        // wall along x at y = 0, 0.1 thick; hole from 1.0 to 2.1 (1.0 passage + 2 jambs)
        let f = WallFrame {
            axis: 0,
            start: 0.0,
            dir: 1.0,
            len: 4.0,
            line: 0.0,
        };
        let p = frame_parts(&f, 1.0, 1.0, 2.0, 0.1, [1.0; 4]);
        let bb: Vec<Aabb> = p.iter().map(crate::house::geometry::part_aabb).collect();
        let close = |a: f64, b: f64| (a - b).abs() < 1e-12;
        assert!(close(bb[0].min[0], 1.0) && close(bb[0].max[0], 1.05) && close(bb[0].max[2], 2.0));
        assert!(close(bb[1].min[0], 2.05) && close(bb[1].max[0], 2.1));
        assert!(
            close(bb[2].min[2], 2.0)
                && close(bb[2].max[2], 2.0 + HEADER_M)
                && close(bb[2].max[0] - bb[2].min[0], 1.1)
        );
        // jambs stand proud of both wall faces
        assert!(
            close(bb[0].min[1], -0.05 - FRAME_PROUD_M) && close(bb[0].max[1], 0.05 + FRAME_PROUD_M)
        );
        assert!(close(min_wall_for_door(1.0, 0.1), 1.0 + 0.1 + 0.1 + 0.1));
    }

    #[test]
    fn components_join_through_pairs() {
        assert_eq!(components(4, &[(1, 2), (3, 4)]), vec![0, 0, 2, 2]);
        assert_eq!(components(4, &[(1, 2), (2, 3), (4, 3)]), vec![0, 0, 0, 0]);
    }

    #[test]
    fn every_house_is_connected_with_one_exterior_door_and_sane_openings() {
        let lib = AssetLibrary::builtin();
        for seed in 0..120u64 {
            let config = if seed % 2 == 0 {
                HouseConfig::default()
            } else {
                HouseConfig::robothor_like()
            };
            let tree = sample_room_spec(
                config.layout,
                config.rooms_min,
                config.rooms_max,
                &mut stream_rng(seed, 0),
            );
            let Ok(tree) = tree else { panic!("no spec") };
            let mut rng = stream_rng(seed, 1);
            let Ok(mut d) = Draft::structure("t", seed, 0, &config, lib, &tree, &mut rng) else {
                continue;
            };
            d.place_doors(&mut rng);
            let n = d.spec.rooms.len();
            let pairs: Vec<(u32, u32)> = d
                .spec
                .doors
                .iter()
                .filter_map(|x| match x.rooms {
                    [Some(a), Some(b)] => Some((a, b)),
                    _ => None,
                })
                .collect();
            assert!(components(n, &pairs).iter().all(|&c| c == 0), "seed {seed}");
            let ext: Vec<&Door> = d
                .spec
                .doors
                .iter()
                .filter(|x| x.kind == OpeningKind::ExteriorDoor)
                .collect();
            assert_eq!(ext.len(), 1);
            let social = ext[0].rooms.iter().flatten().any(|&id| {
                matches!(
                    d.spec.rooms[id as usize - 1].room_type,
                    RoomType::Kitchen | RoomType::LivingRoom
                )
            });
            // a kitchen or living room with an outside wall long enough for a door gets it
            let t = d.spec.wall_thickness_m;
            let social_wall = d.spec.walls.iter().any(|w| {
                w.rooms.contains(&None)
                    && WallFrame::of(w).len >= min_wall_for_door(config.door_width_m[0], t)
                    && w.rooms.iter().flatten().any(|&id| {
                        matches!(
                            d.spec.rooms[id as usize - 1].room_type,
                            RoomType::Kitchen | RoomType::LivingRoom
                        )
                    })
            });
            assert_eq!(social, social_wall, "seed {seed}");
            for w in &d.spec.walls {
                let len = WallFrame::of(w).len;
                let t = d.spec.wall_thickness_m;
                for o in &w.openings {
                    if o.kind != OpeningKind::Open {
                        assert!(o.offset_m >= 0.5 * t + END_MARGIN_M - 1e-9, "seed {seed}");
                        assert!(
                            o.offset_m + o.width_m <= len - 0.5 * t - END_MARGIN_M + 1e-9,
                            "seed {seed}"
                        );
                    }
                }
                assert!(w.openings.len() <= 1, "one connection per wall");
            }
        }
    }
}
