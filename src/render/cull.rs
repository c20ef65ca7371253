//! Culling before `mjr_render`: the geoms that cannot show in a frame are dropped from the
//! scene, so that llvmpipe, whose cost is mostly per geom at the training resolution, draws
//! fewer. Two tests, each of which can only err towards drawing, so frames stay identical pixel
//! for pixel (tested on random poses of generated houses, RGB, depth and segmentation):
//!
//! - **Frustum**: a geom whose bounding sphere lies wholly outside the view frustum.
//! - **Rooms and portals** ([`RoomCulling`], robot views of a house): a static geom that only
//!   shows in rooms the camera cannot see into. Rooms are closed by walls, floor and ceiling
//!   except at their openings (doors, frames, open walls, windows, exterior doors), so a line of
//!   sight from the camera's room into another one crosses a chain of openings, each inside the
//!   frustum. The visible rooms are therefore those reached from the camera's room through
//!   openings whose box the frustum may see; the outside of the house is one more
//!   cell, reached through windows and exterior doors, from which the exterior faces of walls
//!   and other rooms' windows show.

use crate::house::HouseSpec;
use crate::mjcf::rectangles;
use crate::sim::{GeomOwner, World};
use mujoco_rs::prelude::*;

/// The camera's frustum as four planes through the eye plus the far plane, in the camera's
/// frame: `x` right, `y` up, `z` forward (depth).
pub(super) struct Frustum {
    pos: [f32; 3],
    right: [f32; 3],
    up: [f32; 3],
    forward: [f32; 3],
    /// Unit inward normals of the left, right, bottom and top planes, as (x, z) or (y, z)
    /// components: a point is inside a plane when `n · (x or y, z) ≥ 0`.
    sides: [(usize, [f32; 2]); 4],
    far: f32,
}

impl Frustum {
    /// The frustum `mjr_render` draws for `cam` in a viewport of width / height `aspect`.
    /// MuJoCo's rule: a non-zero `frustum_width` is the half-width at the near plane (a
    /// camera with a sensor size or a fixed aspect, as the robot's has: 79° horizontally at
    /// any resolution); zero means the viewport's aspect ratio sets it. The slopes are widened
    /// by 2 % so that rounding can only keep a geom.
    pub(super) fn of(cam: &mujoco_rs::mujoco_c::mjvGLCamera, aspect: f32) -> Frustum {
        let f = cam.forward;
        let u = cam.up;
        let r = [
            f[1] * u[2] - f[2] * u[1],
            f[2] * u[0] - f[0] * u[2],
            f[0] * u[1] - f[1] * u[0],
        ];
        let near = cam.frustum_near;
        let half_w = if cam.frustum_width > 0.0 {
            cam.frustum_width
        } else {
            0.5 * aspect * (cam.frustum_top - cam.frustum_bottom)
        };
        // slopes x/z (or y/z) of each side at unit depth
        const WIDEN: f32 = 1.02;
        let left = (cam.frustum_center - half_w) / near * WIDEN;
        let right = (cam.frustum_center + half_w) / near * WIDEN;
        let bottom = cam.frustum_bottom / near * WIDEN;
        let top = cam.frustum_top / near * WIDEN;
        let unit = |a: f32, b: f32| {
            let l = (a * a + b * b).sqrt();
            [a / l, b / l]
        };
        Frustum {
            pos: cam.pos,
            right: r,
            up: u,
            forward: f,
            sides: [
                // inside the left plane: x ≥ left·z, i.e. (1, −left)·(x, z) ≥ 0
                (0, unit(1.0, -left)),
                (0, unit(-1.0, right)),
                (1, unit(1.0, -bottom)),
                (1, unit(-1.0, top)),
            ],
            far: cam.frustum_far,
        }
    }

    /// World point `p` in the camera's frame (x right, y up, z forward).
    fn to_camera(&self, p: [f32; 3]) -> [f32; 3] {
        let d = [p[0] - self.pos[0], p[1] - self.pos[1], p[2] - self.pos[2]];
        let dot = |a: [f32; 3]| a[0] * d[0] + a[1] * d[1] + a[2] * d[2];
        [dot(self.right), dot(self.up), dot(self.forward)]
    }

    /// Whether a sphere may show: `false` only when it lies wholly beyond one plane (or
    /// wholly behind the eye), which no fragment of what it bounds can then cross.
    fn may_see(&self, centre: [f32; 3], radius: f32) -> bool {
        let c = self.to_camera(centre);
        // a margin for f32 rounding: culling may only ever err towards drawing
        let r = radius * 1.001 + 1e-3;
        if c[2] < -r || c[2] - self.far > r {
            return false;
        }
        self.sides
            .iter()
            .all(|&(axis, n)| n[0] * c[axis] + n[1] * c[2] >= -r)
    }

    /// Whether a box (world axes, `lo`–`hi`) may show: `false` only when all its corners lie
    /// beyond one plane (or behind the eye), which tests tighter than its bounding sphere.
    fn may_see_box(&self, lo: [f32; 3], hi: [f32; 3]) -> bool {
        let corners: [[f32; 3]; 8] = std::array::from_fn(|k| {
            self.to_camera(std::array::from_fn(|axis| {
                if k >> axis & 1 == 0 {
                    lo[axis]
                } else {
                    hi[axis]
                }
            }))
        });
        // the same rounding margin as for spheres: culling may only err towards drawing
        let r = 1e-3;
        if corners.iter().all(|c| c[2] < -r) || corners.iter().all(|c| c[2] - self.far > r) {
            return false;
        }
        self.sides
            .iter()
            .all(|&(axis, n)| corners.iter().any(|c| n[0] * c[axis] + n[1] * c[2] >= -r))
    }
}

/// Which static geoms show in which cells (each room of a house, and the outside), and the
/// openings between cells, for culling robot views by room (see the module doc). Built
/// once per house from its spec and compiled model ([`RoomCulling::new`]).
#[derive(Debug, Clone)]
pub struct RoomCulling {
    /// Per model geom id: the cells it may show in (bit `i` = `rooms[i]`, the top bit = the
    /// outside); 0 = always drawn (the floor plane, the robot).
    geom_cells: Vec<u64>,
    /// Each room's floor as axis-aligned rectangles `[x0, y0, x1, y1]`.
    rooms: Vec<Vec<[f64; 4]>>,
    /// The openings: the box of the hole through the wall (min, max corners), and the two
    /// cells it joins.
    portals: Vec<([f32; 3], [f32; 3], u64)>,
    /// Wall height (m): an eye above it (or below the floor) sees over the walls.
    wall_height_m: f64,
}

/// The outside of the house as a cell.
const OUTSIDE: u64 = 1 << 63;
/// How far beyond its floor a room still counts as the camera's own (m): an eye in a doorway
/// or against a wall starts in every room it is this close to.
const EYE_MARGIN_M: f64 = 0.3;
/// Slack on every footprint test (m), so that rounding only ever assigns more cells.
const SLACK_M: f64 = 0.02;

impl RoomCulling {
    /// The cells of `world`'s geoms and openings; `None` for a house of more than 63 rooms
    /// (the cells are bits of a `u64`), which is then drawn without room culling.
    pub fn new(world: &World) -> Option<RoomCulling> {
        let house = &world.house;
        if house.rooms.len() >= 63 {
            return None;
        }
        let rooms: Vec<Vec<[f64; 4]>> =
            house.rooms.iter().map(|r| rectangles(&r.polygon)).collect();
        let bit_of = |id: Option<u32>| match id {
            None => OUTSIDE,
            Some(id) => house
                .rooms
                .iter()
                .position(|r| r.id == id)
                .map_or(OUTSIDE, |i| 1 << i),
        };
        let meets = |fp: [f64; 4]| rooms_meeting(&rooms, fp, SLACK_M);
        let geom_cells = world
            .geom_owner
            .iter()
            .enumerate()
            .map(|(g, owner)| {
                let name = world
                    .model
                    .id_to_name(MjtObjBase::mjOBJ_GEOM, g)
                    .unwrap_or("");
                let Some(fp) = static_footprint(&world.model, g) else {
                    return 0; // the robot's geoms move
                };
                match owner {
                    GeomOwner::Floor if name == "floor_plane" => 0,
                    GeomOwner::Floor | GeomOwner::Ceiling => {
                        room_of_tile(house, name).map_or(u64::MAX, |id| bit_of(Some(id)))
                    }
                    GeomOwner::Wall(id) => {
                        let exterior = house
                            .walls
                            .iter()
                            .find(|w| &w.id == id)
                            .is_none_or(|w| w.rooms.contains(&None));
                        meets(fp) | if exterior { OUTSIDE } else { 0 }
                    }
                    GeomOwner::Door(id) => {
                        let sides = house
                            .doors
                            .iter()
                            .find(|d| &d.id == id)
                            .map_or(u64::MAX, |d| bit_of(d.rooms[0]) | bit_of(d.rooms[1]));
                        sides | meets(fp)
                    }
                    GeomOwner::Object(i) => {
                        let o = &house.objects[*i];
                        let (a, b) = (o.aabb.min, o.aabb.max);
                        bit_of(Some(o.room)) | meets([a[0], a[1], b[0], b[1]]) | meets(fp)
                    }
                    GeomOwner::Robot => u64::MAX,
                }
            })
            .collect();
        let t = house.wall_thickness_m;
        let portals = house
            .walls
            .iter()
            .flat_map(|w| {
                let len = (w.b[0] - w.a[0]).hypot(w.b[1] - w.a[1]).max(1e-9);
                let u = [(w.b[0] - w.a[0]) / len, (w.b[1] - w.a[1]) / len];
                let cells = bit_of(w.rooms[0]) | bit_of(w.rooms[1]);
                w.openings.iter().map(move |o| {
                    // the hole through the wall's thickness (walls are axis-aligned)
                    let (p, q) = (o.offset_m, o.offset_m + o.width_m);
                    let (e0, e1) = (
                        [w.a[0] + u[0] * p, w.a[1] + u[1] * p],
                        [w.a[0] + u[0] * q, w.a[1] + u[1] * q],
                    );
                    let half_t = t / 2.0 + SLACK_M;
                    let lo = [
                        e0[0].min(e1[0]) - half_t,
                        e0[1].min(e1[1]) - half_t,
                        o.bottom_m - SLACK_M,
                    ];
                    let hi = [
                        e0[0].max(e1[0]) + half_t,
                        e0[1].max(e1[1]) + half_t,
                        o.top_m + SLACK_M,
                    ];
                    (lo.map(|v| v as f32), hi.map(|v| v as f32), cells)
                })
            })
            .collect();
        Some(RoomCulling {
            geom_cells,
            rooms,
            portals,
            wall_height_m: house.wall_height_m,
        })
    }

    /// The cells a camera at `eye` with view `frustum` may see into: those of the rooms the
    /// eye is in (within [`EYE_MARGIN_M`]), and every cell reached from them through openings
    /// the frustum may see. All cells when the eye is in no room or above the walls.
    fn visible(&self, eye: [f32; 3], frustum: &Frustum) -> u64 {
        let (x, y, z) = (f64::from(eye[0]), f64::from(eye[1]), f64::from(eye[2]));
        if !(0.0..self.wall_height_m).contains(&z) {
            return u64::MAX;
        }
        let mut seen = rooms_meeting(&self.rooms, [x, y, x, y], EYE_MARGIN_M);
        if seen == 0 {
            return u64::MAX;
        }
        loop {
            let before = seen;
            for &(lo, hi, cells) in &self.portals {
                if cells & seen != 0 && cells & !seen != 0 && frustum.may_see_box(lo, hi) {
                    seen |= cells;
                }
            }
            if seen == before {
                return seen;
            }
        }
    }
}

/// The x–y footprint `[x0, y0, x1, y1]` of static geom `g` (one of the world body's): its box
/// exactly when it is an axis-aligned box, else the square around its bounding sphere. `None`
/// for a geom of a moving body.
fn static_footprint(model: &MjModel, g: usize) -> Option<[f64; 4]> {
    let m = model.ffi();
    // SAFETY: g < ngeom (the caller iterates over the model's geoms); the arrays hold ngeom,
    // 3·ngeom and 4·ngeom entries and are not written while the model is shared.
    let (body, ty, pos, size, quat, rbound) = unsafe {
        let v3 = |a: *const f64| [*a.add(3 * g), *a.add(3 * g + 1), *a.add(3 * g + 2)];
        (
            *m.geom_bodyid.add(g),
            *m.geom_type.add(g),
            v3(m.geom_pos),
            v3(m.geom_size),
            [
                *m.geom_quat.add(4 * g),
                *m.geom_quat.add(4 * g + 1),
                *m.geom_quat.add(4 * g + 2),
                *m.geom_quat.add(4 * g + 3),
            ],
            *m.geom_rbound.add(g),
        )
    };
    if body != 0 {
        return None;
    }
    let axis_aligned = quat == [1.0, 0.0, 0.0, 0.0];
    let (hx, hy) = if ty == MjtGeom::mjGEOM_BOX as i32 && axis_aligned {
        (size[0], size[1])
    } else {
        (rbound, rbound)
    };
    Some([pos[0] - hx, pos[1] - hy, pos[0] + hx, pos[1] + hy])
}

/// The cells of the rooms (as rectangles) whose floor comes within `margin` of a footprint
/// `[x0, y0, x1, y1]` (a point when `x0 = x1`, `y0 = y1`).
fn rooms_meeting(rooms: &[Vec<[f64; 4]>], fp: [f64; 4], margin: f64) -> u64 {
    rooms.iter().enumerate().fold(0, |acc, (i, rects)| {
        let hit = rects.iter().any(|r| {
            fp[0] <= r[2] + margin
                && r[0] <= fp[2] + margin
                && fp[1] <= r[3] + margin
                && r[1] <= fp[3] + margin
        });
        acc | (u64::from(hit) << i)
    })
}

/// The room id of a floor or ceiling tile from its name (`floor_r<id>__k<n>`,
/// `ceiling_r<id>__k<n>`).
fn room_of_tile(house: &HouseSpec, name: &str) -> Option<u32> {
    let owner = name.split("__").next()?;
    let id: u32 = owner.rsplit("_r").next()?.parse().ok()?;
    house.rooms.iter().any(|r| r.id == id).then_some(id)
}

/// Drops from `scn` every model geom whose bounding sphere (MuJoCo's `geom_rbound` around
/// the geom's position) lies wholly outside the view frustum, and with `rooms` every static
/// geom that shows only in cells the camera cannot see into ([`RoomCulling`]), keeping the
/// others in order and renumbering their segmentation ids to their new places, so that frames
/// are unchanged (no culled geom can have a fragment in view; shadows and reflections are off).
/// Geoms without a bounding sphere (planes) and decorations are always kept. Returns the
/// number dropped by each test (a geom both would drop counts as the frustum's).
///
/// # Safety
/// `scn` must be a scene filled by `mjv_updateScene` (its `geoms` array holds `ngeom` geoms)
/// for the model `rooms` was built from.
pub(super) unsafe fn cull(
    scn: &mut mujoco_rs::mujoco_c::mjvScene,
    aspect: f32,
    rooms: Option<&RoomCulling>,
) -> (usize, usize) {
    let cam = &scn.camera[0];
    if cam.orthographic != 0 || scn.ngeom <= 0 || cam.frustum_near <= 0.0 {
        return (0, 0);
    }
    let frustum = Frustum::of(cam, aspect);
    let seen = rooms.map_or(u64::MAX, |r| r.visible(cam.pos, &frustum));
    let n = scn.ngeom as usize;
    // SAFETY: the caller guarantees `geoms` holds `ngeom` initialised geoms.
    let geoms = unsafe { std::slice::from_raw_parts_mut(scn.geoms, n) };
    let (mut kept, mut by_room) = (0, 0);
    for k in 0..n {
        let g = &geoms[k];
        let model_geom = g.objtype == MjtObj::mjOBJ_GEOM as i32 && g.modelrbound > 0.0;
        let mut keep = !model_geom || frustum.may_see(g.pos, g.modelrbound);
        if keep && model_geom {
            let cells = rooms.map_or(0, |r| {
                r.geom_cells.get(g.objid as usize).copied().unwrap_or(0)
            });
            if cells != 0 && cells & seen == 0 {
                keep = false;
                by_room += 1;
            }
        }
        if keep {
            // kept geoms move forward in order; the dropped ones end up past `kept`
            geoms.swap(kept, k);
            geoms[kept].segid = kept as i32;
            kept += 1;
        }
    }
    scn.ngeom = kept as i32;
    (n - kept - by_room, by_room)
}
