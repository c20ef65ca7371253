//! Pure geometry on `HouseSpec` data: rotations, exact world AABBs of parts, polygon helpers,
//! the wall frame along a wall's centre line, door clearance zones, and the static wall boxes
//! that the MJCF emitter turns into collision boxes and the renderer into visual geometry.
//!
//! Conventions (the generator guarantees them; hand-made specs should follow them):
//! a wall runs along x ("horizontal") or along y ("vertical"); `Wall::rooms[0]` is the room on
//! the side of lower coordinate across the wall (below a horizontal wall, left of a vertical one)
//! and `rooms[1]` the room on the other side. Opening offsets are measured from `a` towards `b`.

use std::collections::BTreeMap;

use super::spec::{Aabb, Door, HouseSpec, OpeningKind, Part, Shape, Wall};

/// Tolerance for geometric comparisons (m).
pub const EPS: f64 = 1e-9;

/// Colour of the outside face of exterior walls, used for boxes that bound no room.
pub const EXTERIOR_WALL_RGBA: [f32; 4] = [0.82, 0.80, 0.76, 1.0];

/// Depth (m) kept free of furniture in front of each side of a door or exterior door.
pub const DOOR_CLEARANCE_M: f64 = 0.6;
/// Depth (m) kept free on each side of a bare door frame.
pub const FRAME_CLEARANCE_M: f64 = 0.5;
/// Depth (m) of the furniture-free strip on each side of a removed (open) wall (ProcTHOR 0.35).
pub const OPEN_CLEARANCE_M: f64 = 0.35;
/// Extra length (m) of a door clearance zone beyond each side of the opening.
pub const CLEARANCE_SIDE_M: f64 = 0.1;
/// Margin (m) kept free around every solid door part (frame, leaf).
pub const DOOR_PART_MARGIN_M: f64 = 0.05;

/// Sine and cosine of an angle in degrees, exact for multiples of 90°.
pub fn sin_cos_deg(deg: f64) -> (f64, f64) {
    let quarter = deg / 90.0;
    if quarter.fract() == 0.0 {
        match (quarter as i64).rem_euclid(4) {
            0 => (0.0, 1.0),
            1 => (1.0, 0.0),
            2 => (0.0, -1.0),
            _ => (-1.0, 0.0),
        }
    } else {
        deg.to_radians().sin_cos()
    }
}

/// Quaternion (w, x, y, z) of a rotation about +z by `deg` degrees.
pub fn yaw_quat(deg: f64) -> [f64; 4] {
    let (s, c) = (0.5 * deg).to_radians().sin_cos();
    [c, 0.0, 0.0, s]
}

/// Quaternion of the rotation `Rz(rz)·Ry(ry)·Rx(rx)` (degrees): first about x, then y, then z,
/// all about the fixed axes.
pub fn euler_quat(deg: [f64; 3]) -> [f64; 4] {
    let axis = |k: usize, a: f64| {
        let (s, c) = (0.5 * a).to_radians().sin_cos();
        let mut q = [c, 0.0, 0.0, 0.0];
        q[k + 1] = s;
        q
    };
    quat_mul(axis(2, deg[2]), quat_mul(axis(1, deg[1]), axis(0, deg[0])))
}

/// Hamilton product `a ⊗ b` (apply `b` first, then `a`).
pub fn quat_mul(a: [f64; 4], b: [f64; 4]) -> [f64; 4] {
    [
        a[0] * b[0] - a[1] * b[1] - a[2] * b[2] - a[3] * b[3],
        a[0] * b[1] + a[1] * b[0] + a[2] * b[3] - a[3] * b[2],
        a[0] * b[2] - a[1] * b[3] + a[2] * b[0] + a[3] * b[1],
        a[0] * b[3] + a[1] * b[2] - a[2] * b[1] + a[3] * b[0],
    ]
}

/// Row-major rotation matrix of a quaternion (normalised first; the zero quaternion gives the
/// identity). Entries within 1e-12 of 0 or ±1 are snapped to those values, so quarter turns
/// give exact matrices (and exact AABBs).
pub fn quat_to_mat(q: [f64; 4]) -> [[f64; 3]; 3] {
    let n = (q[0] * q[0] + q[1] * q[1] + q[2] * q[2] + q[3] * q[3]).sqrt();
    if n < EPS {
        return [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]];
    }
    let [w, x, y, z] = [q[0] / n, q[1] / n, q[2] / n, q[3] / n];
    let m = [
        [
            1.0 - 2.0 * (y * y + z * z),
            2.0 * (x * y - w * z),
            2.0 * (x * z + w * y),
        ],
        [
            2.0 * (x * y + w * z),
            1.0 - 2.0 * (x * x + z * z),
            2.0 * (y * z - w * x),
        ],
        [
            2.0 * (x * z - w * y),
            2.0 * (y * z + w * x),
            1.0 - 2.0 * (x * x + y * y),
        ],
    ];
    let snap = |v: f64| {
        if v.abs() < 1e-12 {
            0.0
        } else if (v.abs() - 1.0).abs() < 1e-12 {
            v.signum()
        } else {
            v
        }
    };
    m.map(|row| row.map(snap))
}

/// `m · v`.
pub fn mat_vec(m: &[[f64; 3]; 3], v: [f64; 3]) -> [f64; 3] {
    [
        m[0][0] * v[0] + m[0][1] * v[1] + m[0][2] * v[2],
        m[1][0] * v[0] + m[1][1] * v[1] + m[1][2] * v[2],
        m[2][0] * v[0] + m[2][1] * v[1] + m[2][2] * v[2],
    ]
}

/// `mᵀ · v` (the inverse rotation).
pub fn mat_t_vec(m: &[[f64; 3]; 3], v: [f64; 3]) -> [f64; 3] {
    [
        m[0][0] * v[0] + m[1][0] * v[1] + m[2][0] * v[2],
        m[0][1] * v[0] + m[1][1] * v[1] + m[2][1] * v[2],
        m[0][2] * v[0] + m[1][2] * v[1] + m[2][2] * v[2],
    ]
}

/// Half-extents of a shape's world AABB under rotation `m`.
fn shape_extent(shape: &Shape, m: &[[f64; 3]; 3]) -> [f64; 3] {
    let mut e = [0.0; 3];
    for (k, ek) in e.iter_mut().enumerate() {
        *ek = match *shape {
            Shape::Box { half } => (0..3).map(|j| m[k][j].abs() * half[j]).sum(),
            Shape::Cylinder {
                radius,
                half_length,
            } => {
                let a = m[k][2];
                a.abs() * half_length + radius * (1.0 - a * a).max(0.0).sqrt()
            }
            Shape::Capsule {
                radius,
                half_length,
            } => m[k][2].abs() * half_length + radius,
            Shape::Sphere { radius } => radius,
            Shape::Ellipsoid { radii } => (0..3)
                .map(|j| (m[k][j] * radii[j]).powi(2))
                .sum::<f64>()
                .sqrt(),
        };
    }
    e
}

/// Exact world axis-aligned bounding box of one part (all five primitive shapes, any rotation).
pub fn part_aabb(part: &Part) -> Aabb {
    let e = shape_extent(&part.shape, &quat_to_mat(part.quat));
    Aabb {
        min: [part.pos[0] - e[0], part.pos[1] - e[1], part.pos[2] - e[2]],
        max: [part.pos[0] + e[0], part.pos[1] + e[1], part.pos[2] + e[2]],
    }
}

/// Union of the parts' AABBs; `None` for no parts.
pub fn parts_aabb(parts: &[Part]) -> Option<Aabb> {
    parts.iter().map(part_aabb).reduce(|a, b| a.union(&b))
}

/// Squared x–y distance (m²) from a point to the nearest point of the box (0 inside); the
/// square of [`Aabb::xy_distance`], without the square root.
pub fn xy_distance_sq(b: &Aabb, x: f64, y: f64) -> f64 {
    let dx = (b.min[0] - x).max(0.0).max(x - b.max[0]);
    let dy = (b.min[1] - y).max(0.0).max(y - b.max[1]);
    dx * dx + dy * dy
}

/// Whether two boxes overlap with positive volume, beyond the tolerance `tol` (m).
pub fn overlaps_3d(a: &Aabb, b: &Aabb, tol: f64) -> bool {
    (0..3).all(|k| a.min[k] < b.max[k] - tol && b.min[k] < a.max[k] - tol)
}

/// Whether two boxes overlap in x–y with positive area beyond the tolerance `tol` (m).
pub fn overlaps_xy(a: &Aabb, b: &Aabb, tol: f64) -> bool {
    (0..2).all(|k| a.min[k] < b.max[k] - tol && b.min[k] < a.max[k] - tol)
}

/// The box grown by `d` (m) in x and y (z unchanged).
pub fn grow_xy(b: &Aabb, d: f64) -> Aabb {
    Aabb {
        min: [b.min[0] - d, b.min[1] - d, b.min[2]],
        max: [b.max[0] + d, b.max[1] + d, b.max[2]],
    }
}

/// Area of a simple polygon (m², absolute value of the shoelace sum).
pub fn polygon_area(poly: &[[f64; 2]]) -> f64 {
    let n = poly.len();
    let twice: f64 = (0..n)
        .map(|i| {
            let (p, q) = (poly[i], poly[(i + 1) % n]);
            p[0] * q[1] - q[0] * p[1]
        })
        .sum();
    0.5 * twice.abs()
}

/// Bounding box `[min_x, min_y, max_x, max_y]` of a polygon.
pub fn polygon_bounds(poly: &[[f64; 2]]) -> [f64; 4] {
    poly.iter().fold(
        [
            f64::INFINITY,
            f64::INFINITY,
            f64::NEG_INFINITY,
            f64::NEG_INFINITY,
        ],
        |b, p| {
            [
                b[0].min(p[0]),
                b[1].min(p[1]),
                b[2].max(p[0]),
                b[3].max(p[1]),
            ]
        },
    )
}

/// The x-intervals `[x0, x1)` where the horizontal line at height `y` lies inside the polygon
/// (even–odd rule, edges counted on a half-open y range so vertices are not counted twice).
pub fn row_spans(poly: &[[f64; 2]], y: f64) -> Vec<[f64; 2]> {
    let n = poly.len();
    let mut xs: Vec<f64> = (0..n)
        .filter_map(|i| {
            let (p, q) = (poly[i], poly[(i + 1) % n]);
            let (lo, hi) = if p[1] < q[1] { (p, q) } else { (q, p) };
            (lo[1] <= y && y < hi[1])
                .then(|| lo[0] + (y - lo[1]) / (hi[1] - lo[1]) * (hi[0] - lo[0]))
        })
        .collect();
    xs.sort_by(f64::total_cmp);
    xs.chunks_exact(2).map(|c| [c[0], c[1]]).collect()
}

impl HouseSpec {
    /// Id of the room whose floor polygon contains (x, y), if any ([`point_in_polygon`]).
    pub fn room_containing(&self, x: f64, y: f64) -> Option<u32> {
        self.rooms
            .iter()
            .find(|r| point_in_polygon(&r.polygon, x, y))
            .map(|r| r.id)
    }
}

/// Whether the point lies inside the polygon (half-open on the upper and right edges).
pub fn point_in_polygon(poly: &[[f64; 2]], x: f64, y: f64) -> bool {
    row_spans(poly, y).iter().any(|s| s[0] <= x && x < s[1])
}

/// A wall's centre line as an axis and a signed direction.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct WallFrame {
    /// Axis the wall runs along: 0 = x, 1 = y.
    pub axis: usize,
    /// Coordinate of `a` along `axis` (m).
    pub start: f64,
    /// +1 if `b` lies at a higher coordinate than `a`, else −1.
    pub dir: f64,
    /// Length of the centre line (m).
    pub len: f64,
    /// The constant coordinate across the wall (y for a wall along x) (m).
    pub line: f64,
}

impl WallFrame {
    /// Frame of a wall (a wall with `a == b` counts as running along x with length 0).
    pub fn of(wall: &Wall) -> WallFrame {
        let dx = wall.b[0] - wall.a[0];
        let dy = wall.b[1] - wall.a[1];
        let axis = usize::from(dy.abs() > dx.abs());
        let d = if axis == 0 { dx } else { dy };
        WallFrame {
            axis,
            start: wall.a[axis],
            dir: if d < 0.0 { -1.0 } else { 1.0 },
            len: d.abs(),
            line: wall.a[1 - axis],
        }
    }

    /// Coordinate along the wall's axis of the point at `offset` metres from `a`.
    pub fn along(&self, offset: f64) -> f64 {
        self.start + self.dir * offset
    }

    /// Offset from `a` of a point's coordinate along the wall.
    pub fn offset_of(&self, coord: f64) -> f64 {
        (coord - self.start) * self.dir
    }

    /// World x–y point at `offset` along the wall and `across` metres off the centre line
    /// (positive = towards `rooms[1]`).
    pub fn point(&self, offset: f64, across: f64) -> [f64; 2] {
        let mut p = [0.0; 2];
        p[self.axis] = self.along(offset);
        p[1 - self.axis] = self.line + across;
        p
    }

    /// Box spanning offsets `[o0, o1]` along the wall, `[c0, c1]` across the centre line and
    /// `[z0, z1]` in height.
    pub fn slab(&self, o: [f64; 2], c: [f64; 2], z: [f64; 2]) -> Aabb {
        let (u0, u1) = {
            let (p, q) = (self.along(o[0]), self.along(o[1]));
            (p.min(q), p.max(q))
        };
        let mut min = [0.0, 0.0, z[0]];
        let mut max = [0.0, 0.0, z[1]];
        min[self.axis] = u0;
        max[self.axis] = u1;
        min[1 - self.axis] = self.line + c[0].min(c[1]);
        max[1 - self.axis] = self.line + c[0].max(c[1]);
        Aabb { min, max }
    }
}

/// Whether the wall has been removed entirely (an `Open` opening over its whole length).
pub fn wall_is_removed(wall: &Wall) -> bool {
    let len = WallFrame::of(wall).len;
    wall.openings.iter().any(|o| {
        o.kind == OpeningKind::Open && o.offset_m <= 1e-6 && o.offset_m + o.width_m >= len - 1e-6
    })
}

/// The furniture-free zones of a connection, as boxes from the floor to the door top:
/// in front of each room side of a door or frame (the opening plus `CLEARANCE_SIDE_M` each way,
/// `DOOR_CLEARANCE_M` / `FRAME_CLEARANCE_M` deep from the wall face), a strip of
/// `OPEN_CLEARANCE_M` on both sides of a removed wall, and every door part grown by
/// `DOOR_PART_MARGIN_M`. Depths are measured from the wall face (`wall_thickness / 2` off the
/// centre line). The exterior door gets a zone on its room side only.
pub fn door_clearances(
    door: &Door,
    wall: &Wall,
    wall_thickness_m: f64,
    height_m: f64,
) -> Vec<Aabb> {
    let f = WallFrame::of(wall);
    let half_t = 0.5 * wall_thickness_m;
    let center_off = f.offset_of(door.center[f.axis]);
    let opening = wall
        .openings
        .iter()
        .filter(|o| o.kind == door.kind)
        .min_by(|p, q| {
            let d = |o: &&super::spec::Opening| (o.offset_m + 0.5 * o.width_m - center_off).abs();
            d(p).total_cmp(&d(q))
        });
    let (o0, o1) = match opening {
        Some(o) => (o.offset_m, o.offset_m + o.width_m),
        None => (
            center_off - 0.5 * door.width_m,
            center_off + 0.5 * door.width_m,
        ),
    };
    let (depth, side_extra) = match door.kind {
        OpeningKind::Open => (OPEN_CLEARANCE_M, 0.0),
        OpeningKind::Frame => (FRAME_CLEARANCE_M, CLEARANCE_SIDE_M),
        _ => (DOOR_CLEARANCE_M, CLEARANCE_SIDE_M),
    };
    let mut zones = Vec::new();
    for (side, sign) in [(0usize, -1.0), (1usize, 1.0)] {
        if wall.rooms[side].is_none() {
            continue;
        }
        zones.push(f.slab(
            [o0 - side_extra, o1 + side_extra],
            [sign * half_t, sign * (half_t + depth)],
            [0.0, height_m],
        ));
    }
    zones.extend(
        door.parts
            .iter()
            .map(|p| grow_xy(&part_aabb(p), DOOR_PART_MARGIN_M)),
    );
    zones
}

/// One axis-aligned solid box of the static house geometry (a piece of a wall).
#[derive(Debug, Clone, PartialEq)]
pub struct StaticBox {
    /// Id of the wall it belongs to.
    pub owner: String,
    /// The box in world coordinates (m).
    pub aabb: Aabb,
    /// Colour: the wall colour of `rooms[0]`'s room, else of `rooms[1]`'s, else
    /// [`EXTERIOR_WALL_RGBA`]. Per-side colours are in `Room::wall_rgba` via `owner`.
    pub rgba: [f32; 4],
}

/// Key of a wall end point for junction look-ups (micrometre grid).
fn point_key(p: [f64; 2]) -> (i64, i64) {
    ((p[0] * 1e6).round() as i64, (p[1] * 1e6).round() as i64)
}

/// Cuts every wall into axis-aligned boxes around its openings (full height beside openings,
/// below and above each hole), `wall_thickness_m` thick and `wall_height_m` high.
///
/// Corners are closed without gaps or double cover: a wall along x is extended by half the
/// thickness at an end where no other wall along x continues it, so it covers the junction
/// square; a wall along y is shortened by half the thickness at an end where a wall along x
/// ends, and extended by half the thickness where nothing meets it. Removed walls (open-plan)
/// produce no boxes and do not count at junctions.
pub fn static_boxes(spec: &HouseSpec) -> Vec<StaticBox> {
    let half_t = 0.5 * spec.wall_thickness_m;
    let height = spec.wall_height_m;
    let present: Vec<&Wall> = spec.walls.iter().filter(|w| !wall_is_removed(w)).collect();
    // end-point counts per orientation, for the junction rules
    let mut ends: [BTreeMap<(i64, i64), u32>; 2] = [BTreeMap::new(), BTreeMap::new()];
    for w in &present {
        let axis = WallFrame::of(w).axis;
        for p in [w.a, w.b] {
            *ends[axis].entry(point_key(p)).or_insert(0) += 1;
        }
    }
    let count = |axis: usize, p: [f64; 2]| ends[axis].get(&point_key(p)).copied().unwrap_or(0);
    let ext = |axis: usize, p: [f64; 2]| -> f64 {
        if axis == 0 {
            if count(0, p) >= 2 {
                0.0
            } else {
                half_t
            }
        } else if count(0, p) >= 1 {
            -half_t
        } else if count(1, p) >= 2 {
            0.0
        } else {
            half_t
        }
    };
    let room_rgba = |id: Option<u32>| {
        id.and_then(|id| spec.rooms.iter().find(|r| r.id == id))
            .map(|r| r.wall_rgba)
    };

    let mut out = Vec::new();
    for w in present {
        let f = WallFrame::of(w);
        let rgba = room_rgba(w.rooms[0])
            .or_else(|| room_rgba(w.rooms[1]))
            .unwrap_or(EXTERIOR_WALL_RGBA);
        let mut push = |o0: f64, o1: f64, z0: f64, z1: f64| {
            if o1 - o0 > EPS && z1 - z0 > EPS {
                out.push(StaticBox {
                    owner: w.id.clone(),
                    aabb: f.slab([o0, o1], [-half_t, half_t], [z0, z1]),
                    rgba,
                });
            }
        };
        let mut openings = w.openings.clone();
        openings.sort_by(|p, q| p.offset_m.total_cmp(&q.offset_m));
        // solid run from the previous opening's end; holes with wall below and above
        let mut cursor = -ext(f.axis, w.a);
        for o in &openings {
            push(cursor, o.offset_m, 0.0, height);
            push(o.offset_m, o.offset_m + o.width_m, 0.0, o.bottom_m);
            push(o.offset_m, o.offset_m + o.width_m, o.top_m, height);
            cursor = cursor.max(o.offset_m + o.width_m);
        }
        push(cursor, f.len + ext(f.axis, w.b), 0.0, height);
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::house::spec::{HouseConfig, Opening, Pose, Room, RoomType};

    fn close(a: f64, b: f64) -> bool {
        (a - b).abs() < 1e-12
    }

    fn part(shape: Shape, quat: [f64; 4]) -> Part {
        Part {
            shape,
            pos: [1.0, 2.0, 3.0],
            quat,
            rgba: [1.0; 4],
            collide: true,
        }
    }

    #[test]
    fn aabb_of_rotated_box_matches_its_corners() {
        let q = euler_quat([20.0, -35.0, 50.0]);
        let half = [0.3, 0.2, 0.1];
        let bb = part_aabb(&part(Shape::Box { half }, q));
        let m = quat_to_mat(q);
        let mut lo = [f64::INFINITY; 3];
        let mut hi = [f64::NEG_INFINITY; 3];
        for sx in [-1.0, 1.0] {
            for sy in [-1.0, 1.0] {
                for sz in [-1.0, 1.0] {
                    let c = mat_vec(&m, [sx * half[0], sy * half[1], sz * half[2]]);
                    for k in 0..3 {
                        lo[k] = lo[k].min(c[k] + [1.0, 2.0, 3.0][k]);
                        hi[k] = hi[k].max(c[k] + [1.0, 2.0, 3.0][k]);
                    }
                }
            }
        }
        for k in 0..3 {
            assert!((bb.min[k] - lo[k]).abs() < 1e-12 && (bb.max[k] - hi[k]).abs() < 1e-12);
        }
    }

    #[test]
    fn aabb_of_cylinder_lying_along_x() {
        // axis along x: x extent = half length, y/z extents = radius
        let q = euler_quat([0.0, 90.0, 0.0]);
        let bb = part_aabb(&part(
            Shape::Cylinder {
                radius: 0.1,
                half_length: 0.5,
            },
            q,
        ));
        assert!(close(bb.min[0], 0.5) && close(bb.max[0], 1.5));
        assert!(close(bb.min[1], 1.9) && close(bb.max[1], 2.1));
        assert!(close(bb.min[2], 2.9) && close(bb.max[2], 3.1));
        // a capsule adds the caps along its axis
        let bb = part_aabb(&part(
            Shape::Capsule {
                radius: 0.1,
                half_length: 0.5,
            },
            q,
        ));
        assert!(close(bb.min[0], 0.4) && close(bb.max[0], 1.6));
    }

    #[test]
    fn aabb_of_sampled_ellipsoid_and_tilted_cylinder_is_tight() {
        // sample the surfaces densely: every sample inside the box, extremes reach it
        let q = euler_quat([30.0, 40.0, -70.0]);
        let m = quat_to_mat(q);
        let radii = [0.4, 0.2, 0.1];
        let bb = part_aabb(&part(Shape::Ellipsoid { radii }, q));
        let mut reach = [0.0f64; 3];
        for i in 0..200 {
            for j in 0..100 {
                let th = i as f64 / 200.0 * std::f64::consts::TAU;
                let ph = j as f64 / 99.0 * std::f64::consts::PI;
                let l = [
                    radii[0] * ph.sin() * th.cos(),
                    radii[1] * ph.sin() * th.sin(),
                    radii[2] * ph.cos(),
                ];
                let w = mat_vec(&m, l);
                for k in 0..3 {
                    let c = [1.0, 2.0, 3.0][k];
                    assert!(w[k] + c <= bb.max[k] + 1e-12 && w[k] + c >= bb.min[k] - 1e-12);
                    reach[k] = reach[k].max((w[k]).abs());
                }
            }
        }
        for k in 0..3 {
            let e = bb.max[k] - [1.0, 2.0, 3.0][k];
            assert!(e - reach[k] < 2e-3, "extent {e} vs sampled {}", reach[k]);
        }
    }

    #[test]
    fn spans_and_point_in_l_shaped_polygon() {
        // L: 0..4 x 0..2 plus 0..2 x 2..4 (counter-clockwise)
        let poly = [
            [0.0, 0.0],
            [4.0, 0.0],
            [4.0, 2.0],
            [2.0, 2.0],
            [2.0, 4.0],
            [0.0, 4.0],
        ];
        assert!(close(polygon_area(&poly), 12.0));
        assert_eq!(row_spans(&poly, 1.0), vec![[0.0, 4.0]]);
        assert_eq!(row_spans(&poly, 3.0), vec![[0.0, 2.0]]);
        assert!(point_in_polygon(&poly, 3.0, 1.0));
        assert!(!point_in_polygon(&poly, 3.0, 3.0));
        assert!(!point_in_polygon(&poly, -0.1, 1.0));
        assert_eq!(polygon_bounds(&poly), [0.0, 0.0, 4.0, 4.0]);
    }

    fn wall(
        id: &str,
        a: [f64; 2],
        b: [f64; 2],
        rooms: [Option<u32>; 2],
        openings: Vec<Opening>,
    ) -> Wall {
        Wall {
            id: id.into(),
            a,
            b,
            rooms,
            openings,
        }
    }

    fn room(id: u32, poly: Vec<[f64; 2]>) -> Room {
        Room {
            id,
            room_type: RoomType::LivingRoom,
            polygon: poly,
            floor_rgba: [0.5; 4],
            wall_rgba: [0.9, 0.9, 0.9, 1.0],
        }
    }

    /// A 4 x 3 m room with a window on the south wall and a 1 m door hole on the east wall.
    fn box_house() -> HouseSpec {
        let window = Opening {
            kind: OpeningKind::Window,
            offset_m: 1.0,
            width_m: 1.5,
            bottom_m: 0.9,
            top_m: 2.0,
        };
        let door = Opening {
            kind: OpeningKind::Door,
            offset_m: 1.0,
            width_m: 1.0,
            bottom_m: 0.0,
            top_m: 2.1,
        };
        HouseSpec {
            schema_version: 1,
            id: "t".into(),
            seed: 0,
            attempt: 0,
            config: HouseConfig::default(),
            room_spec: "test".into(),
            wall_height_m: 2.5,
            wall_thickness_m: 0.1,
            rooms: vec![room(
                1,
                vec![[0.0, 0.0], [4.0, 0.0], [4.0, 3.0], [0.0, 3.0]],
            )],
            walls: vec![
                wall(
                    "wall_000",
                    [0.0, 0.0],
                    [4.0, 0.0],
                    [None, Some(1)],
                    vec![window],
                ),
                wall("wall_001", [0.0, 3.0], [4.0, 3.0], [Some(1), None], vec![]),
                wall("wall_002", [0.0, 0.0], [0.0, 3.0], [None, Some(1)], vec![]),
                wall(
                    "wall_003",
                    [4.0, 0.0],
                    [4.0, 3.0],
                    [Some(1), None],
                    vec![door],
                ),
            ],
            doors: vec![],
            objects: vec![],
            lights: vec![],
            start_pose: Pose {
                x: 2.0,
                y: 1.5,
                yaw_deg: 0.0,
                pitch_deg: 30.0,
            },
        }
    }

    fn covered(boxes: &[StaticBox], p: [f64; 3]) -> bool {
        boxes
            .iter()
            .any(|b| (0..3).all(|k| b.aabb.min[k] - 1e-12 <= p[k] && p[k] <= b.aabb.max[k] + 1e-12))
    }

    #[test]
    fn static_boxes_close_corners_and_cut_openings() {
        let h = box_house();
        let boxes = static_boxes(&h);
        // south wall: left, below window, above window, right = 4 boxes; north: 1; west: 1;
        // east: below-door piece, door hole (nothing below), above, after = 3
        assert_eq!(boxes.len(), 4 + 1 + 1 + 3);
        // horizontal walls own the corner squares; vertical walls stop at their faces
        let south: Vec<&StaticBox> = boxes.iter().filter(|b| b.owner == "wall_000").collect();
        assert!(close(south[0].aabb.min[0], -0.05) && close(south[3].aabb.max[0], 4.05));
        let west = boxes.iter().find(|b| b.owner == "wall_002").map(|b| b.aabb);
        assert_eq!(west.map(|a| (a.min[1], a.max[1])), Some((0.05, 2.95)));
        // every corner point of the outline is covered at mid height
        for p in [
            [0.0, 0.0],
            [4.0, 0.0],
            [4.0, 3.0],
            [0.0, 3.0],
            [-0.05, -0.05],
            [4.05, 3.05],
        ] {
            assert!(covered(&boxes, [p[0], p[1], 1.0]), "gap at {p:?}");
        }
        // door hole: free at floor level across the wall; window: wall below, hole above
        assert!(!covered(&boxes, [4.0, 1.5, 0.3]));
        assert!(!covered(&boxes, [4.0, 1.5, 2.0]));
        assert!(covered(&boxes, [4.0, 1.5, 2.2]));
        assert!(covered(&boxes, [2.0, 0.0, 0.5]));
        assert!(!covered(&boxes, [2.0, 0.0, 1.5]));
        assert!(covered(&boxes, [2.0, 0.0, 2.2]));
        for b in &boxes {
            let t = b.aabb.max[0] - b.aabb.min[0];
            let u = b.aabb.max[1] - b.aabb.min[1];
            assert!(close(t.min(u), 0.1));
        }
    }

    #[test]
    fn removed_wall_leaves_no_box_and_collinear_walls_abut() {
        // two rooms side by side sharing an open wall at x = 4; the outer walls along x are split
        // at x = 4 and must abut exactly there, and the exterior walls along y at x = 0 / 8 close
        let mut h = box_house();
        h.walls = vec![
            wall("wall_000", [0.0, 0.0], [4.0, 0.0], [None, Some(1)], vec![]),
            wall("wall_001", [4.0, 0.0], [8.0, 0.0], [None, Some(2)], vec![]),
            wall("wall_002", [0.0, 3.0], [4.0, 3.0], [Some(1), None], vec![]),
            wall("wall_003", [4.0, 3.0], [8.0, 3.0], [Some(2), None], vec![]),
            wall("wall_004", [0.0, 0.0], [0.0, 3.0], [None, Some(1)], vec![]),
            wall(
                "wall_005",
                [4.0, 0.0],
                [4.0, 3.0],
                [Some(1), Some(2)],
                vec![Opening {
                    kind: OpeningKind::Open,
                    offset_m: 0.0,
                    width_m: 3.0,
                    bottom_m: 0.0,
                    top_m: 2.5,
                }],
            ),
            wall("wall_006", [8.0, 0.0], [8.0, 3.0], [Some(2), None], vec![]),
        ];
        let boxes = static_boxes(&h);
        assert_eq!(boxes.len(), 6);
        assert!(boxes.iter().all(|b| b.owner != "wall_005"));
        let a = boxes
            .iter()
            .find(|b| b.owner == "wall_000")
            .map(|b| b.aabb.max[0]);
        let b = boxes
            .iter()
            .find(|b| b.owner == "wall_001")
            .map(|b| b.aabb.min[0]);
        assert_eq!((a, b), (Some(4.0), Some(4.0)));
        assert!(!covered(&boxes, [4.0, 1.5, 1.0]));
        for p in [[0.0, 0.0], [8.0, 3.0], [4.0, 0.0], [4.0, 3.0]] {
            assert!(covered(&boxes, [p[0], p[1], 1.0]));
        }
    }

    #[test]
    fn clearance_zones_lie_on_room_sides_of_the_opening() {
        let h = box_house();
        let w = &h.walls[3];
        let door = Door {
            id: "door_00".into(),
            kind: OpeningKind::ExteriorDoor,
            wall: w.id.clone(),
            rooms: [Some(1), None],
            center: [4.0, 1.5],
            width_m: 1.0,
            parts: vec![],
        };
        // the hole on this wall is a `Door`; exterior door looks for its own kind, falls back
        // to the door centre and width
        let z = door_clearances(&door, w, 0.1, 2.1);
        assert_eq!(z.len(), 1);
        assert!(close(z[0].min[0], 4.0 - 0.05 - DOOR_CLEARANCE_M) && close(z[0].max[0], 3.95));
        assert!(close(z[0].min[1], 0.9) && close(z[0].max[1], 2.1));
    }
}
