//! Stage 8: floor objects, by 2-D footprint rules (ProcTHOR's `objects.py`).
//!
//! Per room, up to `max_floor_objects` placements: the room type's must-place categories first
//! in random order, then categories drawn uniformly among those with a non-zero room weight
//! (weight-1 categories skipped with p = 0.8, or 0.6 for RoboTHOR-like apartments). A
//! placement is one object or a group (a parent with its companions: chairs around a dining
//! table, a chair at a desk, night stands by a bed).
//!
//! Anchors: `wall` objects stand with their back against a wall, on an edge or in a corner,
//! facing into the room; `floor` objects stand in the middle with a yaw of 0, 90, 180 or 270°.
//! A footprint must lie inside its room (wall objects `WALL_PAD_M` from the wall faces,
//! middle objects `MIDDLE_WALL_GAP_M`), outside every door clearance zone, below any window it
//! stands in front of (and, against a wall, with wall right behind its whole back), and its keep-out box (0.35 m all round in the middle, 0.5 m in front
//! against a wall) must not overlap another object's keep-out box.

use rand::seq::SliceRandom;
use rand::Rng;

use super::assets::{Arrangement, Companion, Variant};
use super::generate::{Draft, ObjMeta};
use super::geometry::{grow_xy, overlaps_xy, parts_aabb, polygon_bounds, sin_cos_deg};
use super::placement::{
    extend_towards, footprint_half, instantiate, room_edges, sample_look, yaw_of, Look,
    FRONT_MARGIN_M, MIDDLE_MARGIN_M, MIDDLE_WALL_GAP_M, POSE_TRIES, TOL_M, WALL_PAD_M,
};
use super::spec::{Aabb, LayoutFamily, Part, PlacementKind};

/// Placement kinds of floor objects.
pub(crate) const FLOOR_KINDS: [PlacementKind; 2] = [PlacementKind::Floor, PlacementKind::Wall];
/// Gap (m) between a group member and its parent.
const GROUP_GAP_M: f64 = 0.05;
/// Probability of a corner rather than an edge anchor for wall objects.
const CORNER_P: f64 = 0.4;
/// How far beyond the wall line the wall-behind probe looks (m).
const BACK_PROBE_M: f64 = 0.02;

/// A thin strip `dist` behind the back face of footprint `bb` facing `dir` (shrunk 1 cm at
/// its ends): it lies outside the room exactly when a wall is right behind the object.
fn back_probe(bb: &Aabb, dir: [f64; 2], dist: f64) -> Aabb {
    let mut p = *bb;
    for (k, &d) in dir.iter().enumerate() {
        let back = if d > 0.5 {
            Some(bb.min[k] - dist)
        } else if d < -0.5 {
            Some(bb.max[k] + dist)
        } else {
            None
        };
        match back {
            Some(v) => {
                p.min[k] = v - 0.005;
                p.max[k] = v + 0.005;
            }
            None => {
                p.min[k] += 0.01;
                p.max[k] -= 0.01;
            }
        }
    }
    p
}

/// Which free-space rule a footprint follows.
#[derive(Debug, Clone, Copy, PartialEq)]
enum Rule {
    /// In the middle of the room.
    Middle,
    /// Back against a wall, facing `yaw` degrees.
    AgainstWall(f64),
    /// A chair at a table: near walls allowed, middle keep-out.
    Seat,
}

/// A group member waiting to be placed.
struct Member {
    companion: Companion,
    variant: usize,
    look: Look,
    count: u32,
}

/// One object ready to be added.
struct Placed {
    meta: ObjMeta,
    kind: PlacementKind,
    yaw: f64,
    center: [f64; 2],
    parts: Vec<Part>,
    keepout: Aabb,
}

impl Draft<'_> {
    /// Places the floor objects of every room.
    pub(crate) fn place_floor_objects(&mut self, rng: &mut impl Rng) {
        let lib = self.lib;
        let split = self.config.split;
        let skip = if self.config.layout == LayoutFamily::RobothorLike {
            0.6
        } else {
            0.8
        };
        for r in 0..self.spec.rooms.len() {
            let room = self.spec.rooms[r].id;
            let rt = self.spec.rooms[r].room_type;
            let mut budget = self.max_floor_objects;
            let mut must = lib.must_place(rt).to_vec();
            must.shuffle(rng);
            for m in must {
                if budget == 0 {
                    break;
                }
                budget -= 1;
                self.place_group(r, m.category, &m.children, rng);
            }
            while budget > 0 {
                budget -= 1;
                let cands: Vec<usize> = (0..lib.categories().len())
                    .filter(|&c| {
                        let cat = lib.category_at(c);
                        cat.weight(rt) > 0
                            && !cat.variants_for(split, &FLOOR_KINDS).is_empty()
                            && (cat.multiple_per_room || self.count_in_room(room, c) == 0)
                    })
                    .collect();
                let Some(&c) = cands.get(rng.random_range(0..cands.len().max(1))) else {
                    break;
                };
                if lib.category_at(c).weight(rt) == 1 && rng.random::<f64>() < skip {
                    continue;
                }
                self.place_group(r, c, &[], rng);
            }
        }
    }

    /// Tries to place category `cat` (with its companions) in room index `r`; on success the
    /// `children` categories are queued to go on top of it.
    fn place_group(
        &mut self,
        r: usize,
        cat: usize,
        children: &[usize],
        rng: &mut impl Rng,
    ) -> bool {
        let lib = self.lib;
        let split = self.config.split;
        let room = self.spec.rooms[r].id;
        let category = lib.category_at(cat);
        let choices = category.variants_for(split, &FLOOR_KINDS);
        let Some(&vi) = choices.get(rng.random_range(0..choices.len().max(1))) else {
            return false;
        };
        let v = &category.variants[vi];
        let look = sample_look(category, v, rng);
        let mut members = Vec::new();
        for comp in &category.companions {
            let mc = lib.category_at(comp.category);
            let mv = mc.variants_for(split, &FLOOR_KINDS);
            if let Some(&variant) = mv.get(rng.random_range(0..mv.len().max(1))) {
                let look = sample_look(mc, &mc.variants[variant], rng);
                let count = rng.random_range(comp.min..=comp.max);
                members.push(Member {
                    companion: *comp,
                    variant,
                    look,
                    count,
                });
            }
        }
        for _ in 0..POSE_TRIES {
            let Some((yaw, c)) = self.candidate_pose(r, v, look.scale, rng) else {
                continue;
            };
            let parts = instantiate(v, &look, yaw, [c[0], c[1], 0.0]);
            let Some(bb) = parts_aabb(&parts) else {
                continue;
            };
            let rule = if v.placement == PlacementKind::Wall {
                Rule::AgainstWall(yaw)
            } else {
                Rule::Middle
            };
            let Some(keepout) = self.footprint_ok(room, &bb, rule) else {
                continue;
            };
            let mut group = vec![Placed {
                meta: ObjMeta {
                    category: cat,
                    variant: vi,
                },
                kind: v.placement,
                yaw,
                center: c,
                parts,
                keepout,
            }];
            if !self.add_members(room, v, &look, yaw, c, &members, &mut group, rng) {
                continue;
            }
            for (k, p) in group.into_iter().enumerate() {
                let index = self.add_object(
                    p.meta,
                    room,
                    p.kind,
                    None,
                    [p.center[0], p.center[1], 0.0],
                    p.yaw,
                    p.parts,
                    Some(p.keepout),
                );
                if k == 0 {
                    self.forced.extend(children.iter().map(|&ch| (index, ch)));
                }
            }
            return true;
        }
        false
    }

    /// Adds the group members around the parent in `group[0]`; false if a companion gets fewer
    /// than its minimum.
    #[allow(clippy::too_many_arguments)]
    fn add_members(
        &self,
        room: u32,
        parent: &Variant,
        look: &Look,
        yaw: f64,
        center: [f64; 2],
        members: &[Member],
        group: &mut Vec<Placed>,
        rng: &mut impl Rng,
    ) -> bool {
        let lib = self.lib;
        let ph = footprint_half(parent, look.scale, 0.0);
        for m in members {
            let mc = lib.category_at(m.companion.category);
            let mv = &mc.variants[m.variant];
            let mh = footprint_half(mv, m.look.scale, 0.0);
            let mut seats = seats(m.companion.arrangement, ph, mh);
            if m.companion.arrangement == Arrangement::Beside {
                seats.shuffle(rng);
            }
            let (s, co) = sin_cos_deg(yaw);
            let mut got = 0;
            for (local, turn) in seats {
                if got == m.count {
                    break;
                }
                let c = [
                    center[0] + co * local[0] - s * local[1],
                    center[1] + s * local[0] + co * local[1],
                ];
                let myaw = (yaw + turn).rem_euclid(360.0);
                let parts = instantiate(mv, &m.look, myaw, [c[0], c[1], 0.0]);
                let Some(bb) = parts_aabb(&parts) else {
                    continue;
                };
                let rule = if m.companion.arrangement == Arrangement::Beside {
                    Rule::AgainstWall(myaw)
                } else {
                    Rule::Seat
                };
                let Some(keepout) = self.footprint_ok(room, &bb, rule) else {
                    continue;
                };
                if group
                    .iter()
                    .any(|g| parts_aabb(&g.parts).is_some_and(|o| overlaps_xy(&bb, &o, TOL_M)))
                {
                    continue;
                }
                group.push(Placed {
                    meta: ObjMeta {
                        category: m.companion.category,
                        variant: m.variant,
                    },
                    kind: mv.placement,
                    yaw: myaw,
                    center: c,
                    parts,
                    keepout,
                });
                got += 1;
            }
            if got < m.companion.min {
                return false;
            }
        }
        true
    }

    /// The keep-out box of footprint `bb` if it satisfies `rule` and the shared rules.
    fn footprint_ok(&self, room: u32, bb: &Aabb, rule: Rule) -> Option<Aabb> {
        let half_t = 0.5 * self.spec.wall_thickness_m;
        let keepout = match rule {
            Rule::Middle => {
                if !self.inside_room(room, &grow_xy(bb, half_t + MIDDLE_WALL_GAP_M)) {
                    return None;
                }
                grow_xy(bb, MIDDLE_MARGIN_M)
            }
            Rule::Seat => {
                if !self.inside_room(room, &grow_xy(bb, half_t + WALL_PAD_M - TOL_M)) {
                    return None;
                }
                grow_xy(bb, MIDDLE_MARGIN_M)
            }
            Rule::AgainstWall(yaw) => {
                let (s, c) = sin_cos_deg(yaw);
                let k = extend_towards(bb, [c, s], FRONT_MARGIN_M);
                if !self.inside_room(room, &grow_xy(bb, half_t + WALL_PAD_M - TOL_M))
                    || !self.inside_room(room, &grow_xy(&k, half_t - TOL_M))
                    || self.touches_room(
                        room,
                        &back_probe(bb, [c, s], half_t + WALL_PAD_M + BACK_PROBE_M),
                    )
                {
                    return None;
                }
                k
            }
        };
        (self.clear_of_doors(bb) && self.clear_of_keepouts(&keepout) && self.clear_of_windows(bb))
            .then_some(keepout)
    }

    /// A random pose (yaw, footprint centre) for variant `v` in room index `r`: against a wall
    /// (edge or corner) for `wall` variants, in the middle for `floor` ones.
    fn candidate_pose(
        &self,
        r: usize,
        v: &Variant,
        scale: f64,
        rng: &mut impl Rng,
    ) -> Option<(f64, [f64; 2])> {
        let poly = &self.spec.rooms[r].polygon;
        let g = 0.5 * self.spec.wall_thickness_m + WALL_PAD_M;
        if v.placement != PlacementKind::Wall {
            let yaw = 90.0 * rng.random_range(0..4) as f64;
            let h = footprint_half(v, scale, yaw);
            let b = polygon_bounds(poly);
            let m = 0.5 * self.spec.wall_thickness_m + MIDDLE_WALL_GAP_M;
            let (x0, x1) = (b[0] + m + h[0], b[2] - m - h[0]);
            let (y0, y1) = (b[1] + m + h[1], b[3] - m - h[1]);
            return (x0 <= x1 && y0 <= y1)
                .then(|| (yaw, [rng.random_range(x0..=x1), rng.random_range(y0..=y1)]));
        }
        let edges = room_edges(poly);
        let n = edges.len();
        if rng.random::<f64>() < CORNER_P {
            // convex corners: a left turn from the incoming to the outgoing edge
            let corners: Vec<usize> = (0..n)
                .filter(|&k| {
                    let (e1, e2) = (&edges[(k + n - 1) % n], &edges[k]);
                    let d1 = [e1.b[0] - e1.a[0], e1.b[1] - e1.a[1]];
                    let d2 = [e2.b[0] - e2.a[0], e2.b[1] - e2.a[1]];
                    d1[0] * d2[1] - d1[1] * d2[0] > 0.0
                })
                .collect();
            let k = *corners.get(rng.random_range(0..corners.len().max(1)))?;
            let (mut back, mut side) = (&edges[(k + n - 1) % n], &edges[k]);
            if rng.random::<bool>() {
                std::mem::swap(&mut back, &mut side);
            }
            let yaw = yaw_of(back.normal);
            let h = footprint_half(v, scale, yaw);
            let ax = back.axis();
            let corner = edges[k].a;
            let mut c = [0.0; 2];
            c[1 - ax] = corner[1 - ax] + back.normal[1 - ax] * (g + h[1 - ax]);
            c[ax] = corner[ax] + side.normal[ax] * (g + h[ax]);
            return Some((yaw, c));
        }
        let w: Vec<f64> = edges.iter().map(|e| e.len).collect();
        let total: f64 = w.iter().sum();
        let mut u = rng.random::<f64>() * total;
        let e = edges.iter().find(|e| {
            let hit = u < e.len;
            u -= e.len;
            hit
        })?;
        let yaw = yaw_of(e.normal);
        let h = footprint_half(v, scale, yaw);
        let ax = e.axis();
        let (lo, hi) = (
            e.a[ax].min(e.b[ax]) + g + h[ax],
            e.a[ax].max(e.b[ax]) - g - h[ax],
        );
        if lo > hi {
            return None;
        }
        let mut c = [0.0; 2];
        c[ax] = rng.random_range(lo..=hi);
        c[1 - ax] = e.a[1 - ax] + e.normal[1 - ax] * (g + h[1 - ax]);
        Some((yaw, c))
    }
}

/// Member poses in the parent's frame (front = +x): centre and turn relative to the parent,
/// in order of preference. `ph` and `mh` are the parent's and member's half-extents
/// (depth along x, width along y) at yaw 0.
fn seats(arr: Arrangement, ph: [f64; 2], mh: [f64; 2]) -> Vec<([f64; 2], f64)> {
    let g = GROUP_GAP_M;
    match arr {
        Arrangement::Front => vec![([ph[0] + g + mh[0], 0.0], 180.0)],
        Arrangement::Beside => vec![
            ([-ph[0] + mh[0], ph[1] + g + mh[1]], 0.0),
            ([-ph[0] + mh[0], -ph[1] - g - mh[1]], 0.0),
        ],
        Arrangement::Around => {
            // side = (outward axis, sign, turn); a seat faces the table
            let along = |side_len: f64| -> Vec<f64> {
                let m = (((side_len + g) / (2.0 * mh[1] + g)).floor() as usize).min(2);
                (0..m)
                    .map(|k| -0.5 * side_len + side_len * (2 * k + 1) as f64 / (2 * m) as f64)
                    .collect()
            };
            let x_sides = [(1.0, 180.0), (-1.0, 0.0)];
            let y_sides = [(1.0, 270.0), (-1.0, 90.0)];
            let on_x: Vec<Vec<([f64; 2], f64)>> = x_sides
                .iter()
                .map(|&(s, t)| {
                    along(2.0 * ph[1])
                        .into_iter()
                        .map(|y| ([s * (ph[0] + g + mh[0]), y], t))
                        .collect()
                })
                .collect();
            let on_y: Vec<Vec<([f64; 2], f64)>> = y_sides
                .iter()
                .map(|&(s, t)| {
                    along(2.0 * ph[0])
                        .into_iter()
                        .map(|x| ([x, s * (ph[1] + g + mh[0])], t))
                        .collect()
                })
                .collect();
            let (long, short) = if ph[1] >= ph[0] {
                (on_x, on_y)
            } else {
                (on_y, on_x)
            };
            let mut out = Vec::new();
            for sides in [long, short] {
                let most = sides.iter().map(Vec::len).max().unwrap_or(0);
                for k in 0..most {
                    out.extend(sides.iter().filter_map(|s| s.get(k).copied()));
                }
            }
            out
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn seats_around_a_long_table_fill_the_long_sides_first() {
        let near = |a: ([f64; 2], f64), b: ([f64; 2], f64)| {
            (a.0[0] - b.0[0]).abs() < 1e-12 && (a.0[1] - b.0[1]).abs() < 1e-12 && a.1 == b.1
        };
        // table 0.9 deep (x) x 1.6 wide (y); chair 0.5 x 0.45
        let s = seats(Arrangement::Around, [0.45, 0.8], [0.25, 0.225]);
        // long sides (±x) hold two each, the ends one each
        assert_eq!(s.len(), 6);
        let x = 0.45 + GROUP_GAP_M + 0.25;
        assert!(near(s[0], ([x, -0.4], 180.0)));
        assert!(near(s[1], ([-x, -0.4], 0.0)));
        assert!(near(s[2], ([x, 0.4], 180.0)));
        assert!(near(s[3], ([-x, 0.4], 0.0)));
        assert!(near(s[4], ([0.0, 0.8 + GROUP_GAP_M + 0.25], 270.0)));
        assert!(near(s[5], ([0.0, -(0.8 + GROUP_GAP_M + 0.25)], 90.0)));
        let front = seats(Arrangement::Front, [0.3, 0.6], [0.25, 0.225]);
        assert_eq!(front.len(), 1);
        assert!(near(front[0], ([0.3 + GROUP_GAP_M + 0.25, 0.0], 180.0)));
        let beside = seats(Arrangement::Beside, [1.0, 0.75], [0.2, 0.22]);
        assert!(near(beside[0], ([-0.8, 0.75 + GROUP_GAP_M + 0.22], 0.0)));
        assert!(near(beside[1], ([-0.8, -(0.75 + GROUP_GAP_M + 0.22)], 0.0)));
    }
}
