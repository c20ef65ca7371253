//! Stage 10: small objects on receptacles (ProcTHOR's `small_objects.py`, without a physics
//! engine). The must-place children (a TV on the TV stand) go first; then for every receptacle
//! and each child category with a non-zero weight for the room, a child spawns if
//! u < p + parent_bias + child_bias + house_bias, with 1 + geometric extra instances (p = 0.25,
//! at most 3), respecting `multiple_per_room`.
//!
//! A child stands on the top face of its parent's `surface` part, at a random yaw, with its
//! whole AABB inside the face (a disc for round tops) 1 cm from the edge, and overlaps no other
//! object nor any other part of its parent.

use rand::Rng;

use super::generate::{Draft, ObjMeta};
use super::geometry::{overlaps_3d, part_aabb, parts_aabb};
use super::placement::{instantiate, sample_look, POSE_TRIES, TOL_M};
use super::spec::{Aabb, Part, PlacementKind, Shape};

/// Distance kept from the edge of a receptacle top (m).
const EDGE_GAP_M: f64 = 0.01;
/// Probability of one more instance of a spawned child.
const EXTRA_P: f64 = 0.25;
/// Most instances of one child category per receptacle.
const MAX_INSTANCES: usize = 3;

/// Moves parts and their AABB by `(dx, dy)`.
fn shift(parts: &mut [Part], bb: &mut Aabb, dx: f64, dy: f64) {
    for p in parts {
        p.pos[0] += dx;
        p.pos[1] += dy;
    }
    bb.min[0] += dx;
    bb.max[0] += dx;
    bb.min[1] += dy;
    bb.max[1] += dy;
}

impl Draft<'_> {
    /// Puts small objects on every receptacle.
    pub(crate) fn place_small_objects(&mut self, rng: &mut impl Rng) {
        let lib = self.lib;
        for (parent, cat) in self.forced.clone() {
            self.put_on(parent, cat, rng);
        }
        for i in 0..self.spec.objects.len() {
            let pc = lib.category_at(self.meta[i].category);
            if pc.children.is_empty() {
                continue;
            }
            let room = self.spec.objects[i].room;
            let rt = self.spec.rooms[room as usize - 1].room_type;
            for spawn in &pc.children {
                let cc = lib.category_at(spawn.category);
                if cc.weight(rt) == 0 || self.forced.contains(&(i, spawn.category)) {
                    continue;
                }
                let p = spawn.probability + pc.parent_bias + cc.child_bias + self.house_bias;
                if rng.random::<f64>() >= p {
                    continue;
                }
                let mut n = 1;
                while n < MAX_INSTANCES && rng.random::<f64>() < EXTRA_P {
                    n += 1;
                }
                for _ in 0..n {
                    if !cc.multiple_per_room && self.count_in_room(room, spawn.category) > 0 {
                        break;
                    }
                    self.put_on(i, spawn.category, rng);
                }
            }
        }
    }

    /// Tries to put one object of category `cat` on object `parent`.
    fn put_on(&mut self, parent: usize, cat: usize, rng: &mut impl Rng) -> bool {
        let lib = self.lib;
        let pm = self.meta[parent];
        let Some(k) = lib.category_at(pm.category).variants[pm.variant].surface else {
            return false;
        };
        let top_part = self.spec.objects[parent].parts[k];
        let top = part_aabb(&top_part);
        let disc = match top_part.shape {
            Shape::Cylinder { radius, .. } => Some(radius),
            _ => None,
        };
        let category = lib.category_at(cat);
        let choices = category.variants_for(self.config.split, &[PlacementKind::Surface]);
        let Some(&vi) = choices.get(rng.random_range(0..choices.len().max(1))) else {
            return false;
        };
        let v = &category.variants[vi];
        let look = sample_look(category, v, rng);
        let room = self.spec.objects[parent].room;
        for _ in 0..POSE_TRIES {
            let yaw = f64::from(rng.random_range(0..360u16));
            let mut parts = instantiate(v, &look, yaw, [0.0, 0.0, top.max[2]]);
            let Some(mut bb) = parts_aabb(&parts) else {
                return false;
            };
            let (x0, x1) = (
                top.min[0] + EDGE_GAP_M - bb.min[0],
                top.max[0] - EDGE_GAP_M - bb.max[0],
            );
            let (y0, y1) = (
                top.min[1] + EDGE_GAP_M - bb.min[1],
                top.max[1] - EDGE_GAP_M - bb.max[1],
            );
            if x0 > x1 || y0 > y1 {
                return false;
            }
            let (dx, dy) = (rng.random_range(x0..=x1), rng.random_range(y0..=y1));
            shift(&mut parts, &mut bb, dx, dy);
            if let Some(r) = disc {
                let c = top_part.pos;
                let corners = [
                    [bb.min[0], bb.min[1]],
                    [bb.min[0], bb.max[1]],
                    [bb.max[0], bb.min[1]],
                    [bb.max[0], bb.max[1]],
                ];
                if corners
                    .iter()
                    .any(|p| (p[0] - c[0]).hypot(p[1] - c[1]) > r - EDGE_GAP_M)
                {
                    continue;
                }
            }
            let hits_parent = self.spec.objects[parent]
                .parts
                .iter()
                .enumerate()
                .any(|(j, p)| j != k && overlaps_3d(&part_aabb(p), &bb, TOL_M));
            let hits_other = self
                .spec
                .objects
                .iter()
                .enumerate()
                .any(|(j, o)| j != parent && overlaps_3d(&o.aabb, &bb, TOL_M));
            if hits_parent || hits_other {
                continue;
            }
            self.add_object(
                ObjMeta {
                    category: cat,
                    variant: vi,
                },
                room,
                PlacementKind::Surface,
                Some(parent),
                [dx, dy, top.max[2]],
                yaw,
                parts,
                None,
            );
            return true;
        }
        false
    }
}
