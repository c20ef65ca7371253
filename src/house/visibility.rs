//! Whether an object can be seen at all by the ObjectNav success test: from some reachable
//! lattice point within [`VISIBILITY_DISTANCE_M`] (x–y distance to the object's AABB), a ray
//! from the camera ([`CAMERA_HEIGHT_M`] above the floor) towards one of a few sample points on
//! the object (AABB centre, top centre, part centres) must reach one of the object's own parts
//! before any other solid, with the sample point inside the vertical field the camera can cover
//! by tilting (30° up … 60° down, 63.453° vertical FOV).
//!
//! Solids are the static wall boxes, door parts and all object parts (colliding or not). Other
//! solids are culled by their world AABB and then hit exactly ([`ray_part`]); the object's own
//! parts are hit exactly.

use super::geometry::{part_aabb, static_boxes};
use super::navgrid::NavGrid;
use super::ray::{ray_aabb, ray_part};
use super::spec::{Aabb, HouseSpec, ObjectSpec, Part};

/// Camera height above the floor (m), the LoCoBot's.
pub const CAMERA_HEIGHT_M: f64 = 0.8698;
/// Largest x–y distance (m) from the robot's axis to the object's AABB for it to count as seen.
pub const VISIBILITY_DISTANCE_M: f64 = 1.0;
/// Vertical field of view (degrees).
pub const VERTICAL_FOV_DEG: f64 = 63.453;
/// Largest upward camera tilt (degrees).
pub const MAX_LOOK_UP_DEG: f64 = 30.0;
/// Largest downward camera tilt (degrees).
pub const MAX_LOOK_DOWN_DEG: f64 = 60.0;
/// Side of the broad-phase buckets (m).
const BUCKET_M: f64 = 1.0;

/// What a solid belongs to.
#[derive(Debug, Clone, Copy, PartialEq)]
enum Owner {
    /// A wall box or a door part.
    Static,
    /// Part of the object with this index.
    Object(usize),
}

#[derive(Debug, Clone)]
struct Solid {
    aabb: Aabb,
    /// The exact primitive, where there is one (wall boxes are their AABB).
    part: Option<Part>,
    owner: Owner,
}

/// All solids of a house, bucketed on an x–y grid for ray queries.
#[derive(Debug, Clone)]
pub struct VisibilityIndex {
    solids: Vec<Solid>,
    /// Solid indices per bucket, row-major.
    buckets: Vec<Vec<u32>>,
    origin: [f64; 2],
    dims: [usize; 2],
}

impl VisibilityIndex {
    /// Collects and buckets the solids of `spec`.
    pub fn new(spec: &HouseSpec) -> VisibilityIndex {
        let mut solids: Vec<Solid> = static_boxes(spec)
            .into_iter()
            .map(|b| Solid {
                aabb: b.aabb,
                part: None,
                owner: Owner::Static,
            })
            .collect();
        let with_part = |p: &Part, owner: Owner| Solid {
            aabb: part_aabb(p),
            part: Some(*p),
            owner,
        };
        solids.extend(
            spec.doors
                .iter()
                .flat_map(|d| &d.parts)
                .map(|p| with_part(p, Owner::Static)),
        );
        for (i, o) in spec.objects.iter().enumerate() {
            solids.extend(o.parts.iter().map(|p| with_part(p, Owner::Object(i))));
        }
        let (lo, hi) = solids.iter().fold(
            ([f64::INFINITY; 2], [f64::NEG_INFINITY; 2]),
            |(lo, hi), s| {
                (
                    [lo[0].min(s.aabb.min[0]), lo[1].min(s.aabb.min[1])],
                    [hi[0].max(s.aabb.max[0]), hi[1].max(s.aabb.max[1])],
                )
            },
        );
        let origin = if lo[0].is_finite() { lo } else { [0.0; 2] };
        let dims = [0, 1].map(|k| (((hi[k] - origin[k]) / BUCKET_M).floor().max(0.0) as usize) + 1);
        let mut index = VisibilityIndex {
            solids: Vec::new(),
            buckets: vec![Vec::new(); dims[0] * dims[1]],
            origin,
            dims,
        };
        for (k, s) in solids.iter().enumerate() {
            let (i0, j0, i1, j1) =
                index.bucket_range(s.aabb.min[0], s.aabb.min[1], s.aabb.max[0], s.aabb.max[1]);
            for j in j0..=j1 {
                for i in i0..=i1 {
                    index.buckets[j * dims[0] + i].push(k as u32);
                }
            }
        }
        index.solids = solids;
        index
    }

    /// Bucket index ranges covering an x–y box (clamped to the grid).
    fn bucket_range(&self, x0: f64, y0: f64, x1: f64, y1: f64) -> (usize, usize, usize, usize) {
        let b = |v: f64, k: usize| {
            (((v - self.origin[k]) / BUCKET_M).floor().max(0.0) as usize).min(self.dims[k] - 1)
        };
        (b(x0, 0), b(y0, 1), b(x1, 0), b(y1, 1))
    }

    /// Whether a ray from `camera` towards `target` hits object `object`'s own parts before
    /// any other solid.
    pub fn ray_reaches(
        &self,
        spec: &HouseSpec,
        camera: [f64; 3],
        target: [f64; 3],
        object: usize,
    ) -> bool {
        let dir = [
            target[0] - camera[0],
            target[1] - camera[1],
            target[2] - camera[2],
        ];
        let own = spec.objects[object]
            .parts
            .iter()
            .filter_map(|p| ray_part(camera, dir, p))
            .reduce(f64::min);
        let Some(t_own) = own else {
            return false;
        };
        let end = [camera[0] + dir[0] * t_own, camera[1] + dir[1] * t_own];
        let (i0, j0, i1, j1) = self.bucket_range(
            camera[0].min(end[0]),
            camera[1].min(end[1]),
            camera[0].max(end[0]),
            camera[1].max(end[1]),
        );
        let mut candidates: Vec<u32> = Vec::new();
        for j in j0..=j1 {
            for i in i0..=i1 {
                candidates.extend(&self.buckets[j * self.dims[0] + i]);
            }
        }
        candidates.sort_unstable();
        candidates.dedup();
        !candidates.iter().any(|&k| {
            let s = &self.solids[k as usize];
            if s.owner == Owner::Object(object) {
                return false;
            }
            match ray_aabb(camera, dir, &s.aabb) {
                Some(t) if t < t_own => s
                    .part
                    .as_ref()
                    .map_or(Some(t), |p| ray_part(camera, dir, p))
                    .is_some_and(|t| t < t_own),
                _ => false,
            }
        })
    }

    /// Reachable lattice points (indices, nearest first) within [`VISIBILITY_DISTANCE_M`] of
    /// object `object`'s AABB.
    fn near_lattice(&self, spec: &HouseSpec, grid: &NavGrid, object: usize) -> Vec<usize> {
        let bb = spec.objects[object].aabb;
        let r = VISIBILITY_DISTANCE_M;
        let mut near: Vec<(f64, usize)> = grid
            .lattice_in_box(bb.min[0] - r, bb.min[1] - r, bb.max[0] + r, bb.max[1] + r)
            .into_iter()
            .map(|k| {
                let p = grid.lattice()[k];
                (bb.xy_distance(p[0], p[1]), k)
            })
            .filter(|&(d, _)| d <= r)
            .collect();
        near.sort_by(|a, b| a.0.total_cmp(&b.0).then(a.1.cmp(&b.1)));
        near.into_iter().map(|(_, k)| k).collect()
    }

    /// Whether the camera standing at floor point `p` can see object `object` (some sample
    /// point within the tiltable vertical field, reached by a ray before any other solid).
    pub fn sees_from(&self, spec: &HouseSpec, p: [f64; 2], object: usize) -> bool {
        let up = (MAX_LOOK_UP_DEG + 0.5 * VERTICAL_FOV_DEG).to_radians();
        let down = (MAX_LOOK_DOWN_DEG + 0.5 * VERTICAL_FOV_DEG).to_radians();
        let cam = [p[0], p[1], CAMERA_HEIGHT_M];
        sample_points(&spec.objects[object]).iter().any(|t| {
            let elevation = (t[2] - cam[2]).atan2((t[0] - cam[0]).hypot(t[1] - cam[1]));
            elevation <= up && elevation >= -down && self.ray_reaches(spec, cam, *t, object)
        })
    }

    /// Whether object `object` is observable from some reachable lattice point (see the module
    /// documentation). Tries the nearest lattice points first.
    ///
    /// # Panics
    /// If `object` is not an index into `spec.objects`.
    pub fn observable(&self, spec: &HouseSpec, grid: &NavGrid, object: usize) -> bool {
        self.near_lattice(spec, grid, object)
            .into_iter()
            .any(|k| self.sees_from(spec, grid.lattice()[k], object))
    }

    /// Every reachable lattice point from which object `object` is observable (its view
    /// points, Habitat-style), nearest first.
    pub fn viewpoints(&self, spec: &HouseSpec, grid: &NavGrid, object: usize) -> Vec<[f64; 2]> {
        self.near_lattice(spec, grid, object)
            .into_iter()
            .map(|k| grid.lattice()[k])
            .filter(|&p| self.sees_from(spec, p, object))
            .collect()
    }
}

/// Points a visibility ray aims at: the AABB centre, a point just under the top centre, and the
/// centre of each part.
pub fn sample_points(obj: &ObjectSpec) -> Vec<[f64; 3]> {
    let c = obj.aabb.center();
    let top = obj.aabb.max[2] - 0.1 * (obj.aabb.max[2] - obj.aabb.min[2]);
    let mut pts = vec![c, [c[0], c[1], top]];
    pts.extend(obj.parts.iter().map(|p| p.pos));
    pts
}

/// Whether object `object_index` of `spec` is observable (builds a [`VisibilityIndex`]; use
/// the index directly to test many objects of one house).
pub fn observable(spec: &HouseSpec, grid: &NavGrid, object_index: usize) -> bool {
    VisibilityIndex::new(spec).observable(spec, grid, object_index)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::house::fixtures;

    #[test]
    fn object_in_open_room_is_observable_and_hidden_one_is_not() {
        let mut h = fixtures::one_room();
        // a mug-sized box on the floor in the middle of the room
        let mug = fixtures::boxed([1.0, 1.5, 0.05], [0.04, 0.04, 0.05]);
        h.objects
            .push(fixtures::object("obj_0000", "Mug", vec![mug]));
        let g = NavGrid::build(&h);
        assert!(observable(&h, &g, 0));
        // enclose it in a closed box (non-colliding so the nav grid is unchanged): hidden
        let shell = [
            fixtures::boxed([1.0, 1.35, 0.2], [0.2, 0.01, 0.2]),
            fixtures::boxed([1.0, 1.65, 0.2], [0.2, 0.01, 0.2]),
            fixtures::boxed([0.8, 1.5, 0.2], [0.01, 0.2, 0.2]),
            fixtures::boxed([1.2, 1.5, 0.2], [0.01, 0.2, 0.2]),
            fixtures::boxed([1.0, 1.5, 0.41], [0.2, 0.2, 0.01]),
        ];
        let mut parts = shell.to_vec();
        for p in &mut parts {
            p.collide = false;
        }
        h.objects.push(fixtures::object("obj_0001", "Box", parts));
        let g = NavGrid::build(&h);
        assert!(!observable(&h, &g, 0));
        assert!(observable(&h, &g, 1));
    }

    #[test]
    fn object_behind_a_wall_or_too_high_is_not_observable() {
        // an object outside the room, 0.3 m behind the west wall: every lattice point within
        // 1 m sees the wall first
        let mut h = fixtures::one_room();
        let thing = fixtures::boxed([-0.3, 1.5, 0.5], [0.1, 0.1, 0.1]);
        h.objects
            .push(fixtures::object("obj_0000", "Vase", vec![thing]));
        let g = NavGrid::build(&h);
        assert!(!observable(&h, &g, 0));
        // a non-colliding thing high up: at 2.55 m (1.68 m above the camera) it is seen from
        // lattice points ≥ 0.9 m away (elevation ≤ 30° + 63.453°/2); at 3.0 m it would need
        // 1.15 m, beyond the 1 m visibility distance
        for (z, seen) in [(2.55, true), (3.0, false)] {
            let mut h = fixtures::one_room();
            let mut lamp = fixtures::boxed([2.0, 1.5, z], [0.05, 0.05, 0.05]);
            lamp.collide = false;
            h.objects
                .push(fixtures::object("obj_0000", "Lamp", vec![lamp]));
            let g = NavGrid::build(&h);
            assert_eq!(observable(&h, &g, 0), seen, "z = {z}");
            // the ray itself is free from right below
            let vis = VisibilityIndex::new(&h);
            assert!(vis.ray_reaches(&h, [2.0, 1.5, CAMERA_HEIGHT_M], [2.0, 1.5, z], 0));
        }
    }

    #[test]
    fn door_frame_occludes_but_the_door_opening_does_not() {
        let mut h = fixtures::two_rooms();
        // object in room 2 right behind the middle wall, level with the door centre
        let thing = fixtures::boxed([4.5, 1.5, 0.5], [0.1, 0.1, 0.1]);
        h.objects
            .push(fixtures::object("obj_0000", "Vase", vec![thing]));
        let g = NavGrid::build(&h);
        let vis = VisibilityIndex::new(&h);
        // from room 1 through the doorway: seen
        assert!(vis.ray_reaches(&h, [3.6, 1.5, CAMERA_HEIGHT_M], [4.5, 1.5, 0.5], 0));
        // from room 1 through the wall beside the door: hidden
        assert!(!vis.ray_reaches(&h, [3.6, 0.3, CAMERA_HEIGHT_M], [4.45, 1.5, 0.5], 0));
        assert!(vis.observable(&h, &g, 0));
    }
}
