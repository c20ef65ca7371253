//! Validity of a house, ProcTHOR's `house.validate()` on our own nav grid plus the placement
//! rules: the start is reachable; every room has reachable cells (so, as the reachable set is
//! one flood-filled component, all rooms are mutually reachable) and at least
//! [`MIN_LATTICE_POINTS_PER_ROOM`] reachable lattice points; every reachable lattice point lies
//! in a room; no floor object overlaps a wall, a door clearance zone or another floor object
//! (in x–y); no object at all intersects a wall, a door part or another object in 3-D (a
//! surface object may touch its parent); every surface object rests on a part of its parent;
//! every target is observable.

use std::collections::BTreeMap;

use super::geometry::{door_clearances, overlaps_3d, overlaps_xy, part_aabb, static_boxes};
use super::navgrid::NavGrid;
use super::spec::{HouseSpec, PlacementKind};
use super::visibility::VisibilityIndex;
use super::{is_target, TARGET_CATEGORIES};

/// Fewest reachable lattice points a room may have (ProcTHOR's rule).
pub const MIN_LATTICE_POINTS_PER_ROOM: usize = 5;
/// Overlap tolerance (m): boxes touching within this do not count as overlapping.
pub const OVERLAP_TOL_M: f64 = 1e-6;

/// Why a house is invalid (the first failure found).
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum Invalid {
    /// The start pose is not in a free cell.
    #[error("start pose ({x:.2}, {y:.2}) is not reachable")]
    StartNotReachable {
        /// Start x (m).
        x: f64,
        /// Start y (m).
        y: f64,
    },
    /// A reachable lattice point is outside every room polygon.
    #[error("reachable lattice point ({x:.2}, {y:.2}) lies outside all rooms")]
    LatticePointOutsideRooms {
        /// x (m).
        x: f64,
        /// y (m).
        y: f64,
    },
    /// A room has too few reachable lattice points (none = not reachable at all).
    #[error(
        "room {room} has {count} reachable lattice points (need {MIN_LATTICE_POINTS_PER_ROOM})"
    )]
    TooFewLatticePoints {
        /// Room id.
        room: u32,
        /// Its reachable lattice points.
        count: usize,
    },
    /// A room has no reachable cell.
    #[error("room {room} is not reachable from the start")]
    RoomNotReachable {
        /// Room id.
        room: u32,
    },
    /// A floor object intersects a wall box.
    #[error("{object} overlaps {wall}")]
    ObjectOverlapsWall {
        /// Object id.
        object: String,
        /// Wall id.
        wall: String,
    },
    /// A floor object intersects a door's clearance zone.
    #[error("{object} stands in the clearance of {door}")]
    ObjectInDoorClearance {
        /// Object id.
        object: String,
        /// Door id.
        door: String,
    },
    /// Two floor objects overlap in x–y.
    #[error("{a} overlaps {b}")]
    ObjectsOverlap {
        /// First object id.
        a: String,
        /// Second object id.
        b: String,
    },
    /// A surface object does not rest on a top face of its parent.
    #[error("{object} does not rest on its parent {parent}")]
    NotOnParent {
        /// Object id.
        object: String,
        /// Parent id (or `"none"`).
        parent: String,
    },
    /// A target object cannot be seen from any reachable lattice point.
    #[error("target {object} ({category}) is not observable")]
    TargetNotObservable {
        /// Object id.
        object: String,
        /// Its category.
        category: String,
    },
}

/// Figures from a successful check.
#[derive(Debug, Clone, PartialEq)]
pub struct ValidityReport {
    /// Reachable floor area (m²).
    pub reachable_area_m2: f64,
    /// Reachable lattice points in the whole house.
    pub lattice_points: usize,
    /// Reachable lattice points per room id.
    pub room_lattice_points: BTreeMap<u32, usize>,
    /// Target instances per official target category that are placed (all observable).
    pub targets: BTreeMap<&'static str, usize>,
}

/// Whether the object stands on the floor (floor or wall placement).
pub fn on_floor(kind: PlacementKind) -> bool {
    matches!(kind, PlacementKind::Floor | PlacementKind::Wall)
}

/// Checks every rule of the module documentation, cheapest first.
///
/// # Errors
/// The first [`Invalid`] found.
pub fn check(spec: &HouseSpec, grid: &NavGrid) -> Result<ValidityReport, Invalid> {
    let sp = spec.start_pose;
    if !grid.start_reachable() {
        return Err(Invalid::StartNotReachable { x: sp.x, y: sp.y });
    }
    // lattice points per room, and none outside
    let mut per_room: BTreeMap<u32, usize> = spec.rooms.iter().map(|r| (r.id, 0)).collect();
    for p in grid.lattice() {
        match grid
            .room_at(p[0], p[1])
            .and_then(|id| per_room.get_mut(&id))
        {
            Some(n) => *n += 1,
            None => return Err(Invalid::LatticePointOutsideRooms { x: p[0], y: p[1] }),
        }
    }
    let reached = grid.rooms_with_reachable_cells();
    for (&room, &count) in &per_room {
        if !reached.contains(&room) {
            return Err(Invalid::RoomNotReachable { room });
        }
        if count < MIN_LATTICE_POINTS_PER_ROOM {
            return Err(Invalid::TooFewLatticePoints { room, count });
        }
    }
    check_placements(spec)?;
    // targets
    let vis = VisibilityIndex::new(spec);
    let mut targets: BTreeMap<&'static str, usize> = BTreeMap::new();
    for (i, o) in spec.objects.iter().enumerate() {
        let Some(name) = TARGET_CATEGORIES.iter().find(|&&t| t == o.category) else {
            continue;
        };
        if !vis.observable(spec, grid, i) {
            return Err(Invalid::TargetNotObservable {
                object: o.id.clone(),
                category: o.category.clone(),
            });
        }
        *targets.entry(name).or_insert(0) += 1;
    }
    debug_assert!(targets.keys().all(|t| is_target(t)));
    Ok(ValidityReport {
        reachable_area_m2: grid.reachable_area_m2(),
        lattice_points: grid.lattice().len(),
        room_lattice_points: per_room,
        targets,
    })
}

/// The geometric placement rules: floor objects against walls, door clearances and each
/// other; surface objects on their parents.
fn check_placements(spec: &HouseSpec) -> Result<(), Invalid> {
    let boxes = static_boxes(spec);
    let zones: Vec<(&str, Vec<super::spec::Aabb>)> = spec
        .doors
        .iter()
        .filter_map(|d| {
            let w = spec.walls.iter().find(|w| w.id == d.wall)?;
            Some((
                d.id.as_str(),
                door_clearances(d, w, spec.wall_thickness_m, spec.config.door_height_m),
            ))
        })
        .collect();
    let floor: Vec<&super::spec::ObjectSpec> = spec
        .objects
        .iter()
        .filter(|o| on_floor(o.placement))
        .collect();
    // no object intersects a wall box, a door part or another object (a surface object may
    // touch its parent)
    let door_parts: Vec<(&str, super::spec::Aabb)> = spec
        .doors
        .iter()
        .flat_map(|d| d.parts.iter().map(move |p| (d.id.as_str(), part_aabb(p))))
        .collect();
    for (k, o) in spec.objects.iter().enumerate() {
        if let Some(b) = boxes
            .iter()
            .find(|b| overlaps_3d(&o.aabb, &b.aabb, OVERLAP_TOL_M))
        {
            return Err(Invalid::ObjectOverlapsWall {
                object: o.id.clone(),
                wall: b.owner.clone(),
            });
        }
        if let Some((door, _)) = door_parts
            .iter()
            .find(|(_, p)| overlaps_3d(&o.aabb, p, OVERLAP_TOL_M))
        {
            return Err(Invalid::ObjectInDoorClearance {
                object: o.id.clone(),
                door: door.to_string(),
            });
        }
        let related = |p: &super::spec::ObjectSpec| {
            o.parent.as_ref() == Some(&p.id) || p.parent.as_ref() == Some(&o.id)
        };
        if let Some(p) = spec.objects[k + 1..]
            .iter()
            .find(|p| !related(p) && overlaps_3d(&o.aabb, &p.aabb, OVERLAP_TOL_M))
        {
            return Err(Invalid::ObjectsOverlap {
                a: o.id.clone(),
                b: p.id.clone(),
            });
        }
    }
    for (k, o) in floor.iter().enumerate() {
        if let Some((door, _)) = zones
            .iter()
            .find(|(_, zs)| zs.iter().any(|z| overlaps_xy(&o.aabb, z, OVERLAP_TOL_M)))
        {
            return Err(Invalid::ObjectInDoorClearance {
                object: o.id.clone(),
                door: door.to_string(),
            });
        }
        if let Some(other) = floor[k + 1..]
            .iter()
            .find(|p| overlaps_xy(&o.aabb, &p.aabb, OVERLAP_TOL_M))
        {
            return Err(Invalid::ObjectsOverlap {
                a: o.id.clone(),
                b: other.id.clone(),
            });
        }
    }
    for o in spec
        .objects
        .iter()
        .filter(|o| o.placement == PlacementKind::Surface)
    {
        let parent = o
            .parent
            .as_ref()
            .and_then(|p| spec.objects.iter().find(|q| &q.id == p));
        let rests = parent.is_some_and(|p| {
            p.parts.iter().map(part_aabb).any(|top| {
                (top.max[2] - o.aabb.min[2]).abs() < OVERLAP_TOL_M
                    && (0..2).all(|k| {
                        top.min[k] <= o.aabb.min[k] + OVERLAP_TOL_M
                            && o.aabb.max[k] <= top.max[k] + OVERLAP_TOL_M
                    })
            })
        });
        if !rests {
            return Err(Invalid::NotOnParent {
                object: o.id.clone(),
                parent: o.parent.clone().unwrap_or_else(|| "none".into()),
            });
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::house::fixtures;
    use crate::house::spec::PlacementKind;

    #[test]
    fn fixtures_are_valid_with_hand_counted_lattice() {
        let h = fixtures::two_rooms();
        let g = NavGrid::build(&h);
        let r = check(&h, &g);
        let r = r
            .as_ref()
            .map(|r| (r.lattice_points, r.room_lattice_points.clone()));
        // the three door points lie on the room boundary x = 4 and count for room 2
        // (polygons are half-open on their upper x edge)
        let want: BTreeMap<u32, usize> = [(1, 163), (2, 166)].into_iter().collect();
        assert_eq!(r, Ok((329, want)));
    }

    #[test]
    fn a_closed_door_makes_room_two_unreachable() {
        let mut h = fixtures::two_rooms();
        h.doors[0]
            .parts
            .push(fixtures::boxed([4.0, 1.5, 1.0], [0.02, 0.5, 1.0]));
        let g = NavGrid::build(&h);
        assert_eq!(check(&h, &g), Err(Invalid::RoomNotReachable { room: 2 }));
    }

    #[test]
    fn a_tiny_room_fails_the_lattice_rule() {
        // shrink room 2's polygon to a sliver: reachable points beyond it lie outside all rooms
        let mut h = fixtures::two_rooms();
        let mut r3 = h.rooms[1].clone();
        r3.id = 3;
        r3.polygon = vec![[4.3, 0.0], [8.0, 0.0], [8.0, 3.0], [4.3, 3.0]];
        h.rooms[1].polygon = vec![[4.0, 0.0], [4.3, 0.0], [4.3, 3.0], [4.0, 3.0]];
        h.rooms.push(r3);
        let g = NavGrid::build(&h);
        // room 2 holds the door column (3) and x = 4.25 (9) → 12; make it hold only x = 4.0
        assert_eq!(check(&h, &g).map(|r| r.room_lattice_points[&2]), Ok(12));
        h.rooms[1].polygon = vec![[4.0, 0.0], [4.1, 0.0], [4.1, 3.0], [4.0, 3.0]];
        h.rooms[2].polygon = vec![[4.1, 0.0], [8.0, 0.0], [8.0, 3.0], [4.1, 3.0]];
        let g = NavGrid::build(&h);
        assert_eq!(
            check(&h, &g),
            Err(Invalid::TooFewLatticePoints { room: 2, count: 3 })
        );
        // and removing room 3 leaves reachable points outside every room
        h.rooms.pop();
        let g = NavGrid::build(&h);
        assert!(matches!(
            check(&h, &g),
            Err(Invalid::LatticePointOutsideRooms { .. })
        ));
    }

    #[test]
    fn placement_rules_catch_walls_doors_overlaps_and_floating_objects() {
        let base = fixtures::two_rooms();
        let with = |objs: Vec<crate::house::spec::ObjectSpec>| {
            let mut h = base.clone();
            h.objects = objs;
            check_placements(&h)
        };
        let table = |id: &str, x: f64, y: f64| {
            fixtures::object(
                id,
                "Table",
                vec![fixtures::boxed([x, y, 0.4], [0.3, 0.3, 0.4])],
            )
        };
        assert_eq!(
            with(vec![
                table("obj_0000", 1.0, 1.0),
                table("obj_0001", 2.0, 1.0)
            ]),
            Ok(())
        );
        assert_eq!(
            with(vec![
                table("obj_0000", 1.0, 1.0),
                table("obj_0001", 1.5, 1.0)
            ]),
            Err(Invalid::ObjectsOverlap {
                a: "obj_0000".into(),
                b: "obj_0001".into()
            })
        );
        assert_eq!(
            with(vec![table("obj_0000", 0.2, 1.0)]),
            Err(Invalid::ObjectOverlapsWall {
                object: "obj_0000".into(),
                wall: "wall_004".into()
            })
        );
        // 0.5 m in front of the door (clearance reaches 0.6 m from the wall face)
        assert_eq!(
            with(vec![table("obj_0000", 3.3, 1.5)]),
            Err(Invalid::ObjectInDoorClearance {
                object: "obj_0000".into(),
                door: "door_00".into()
            })
        );
        // a mug on the table's top face, and one floating above it
        let mut mug = fixtures::object(
            "obj_0001",
            "Mug",
            vec![fixtures::boxed([1.0, 1.0, 0.85], [0.04, 0.04, 0.05])],
        );
        mug.placement = PlacementKind::Surface;
        mug.parent = Some("obj_0000".into());
        assert_eq!(with(vec![table("obj_0000", 1.0, 1.0), mug.clone()]), Ok(()));
        let mut floating = mug.clone();
        floating.aabb.min[2] += 0.1;
        assert_eq!(
            with(vec![table("obj_0000", 1.0, 1.0), floating]),
            Err(Invalid::NotOnParent {
                object: "obj_0001".into(),
                parent: "obj_0000".into()
            })
        );
    }
}
