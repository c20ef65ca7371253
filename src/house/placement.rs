//! Shared helpers of the object stages: drawing an instance's look (scale, colours), building
//! its world parts, the room's boundary edges, and the free-space tests (room interior, door
//! clearances, other objects' keep-out boxes, windows).

use rand::Rng;

use super::assets::{Category, PartColor, Variant};
use super::generate::{Draft, ObjMeta};
use super::geometry::{overlaps_xy, parts_aabb, quat_mul, sin_cos_deg, yaw_quat, WallFrame, EPS};
use super::spec::{Aabb, ObjectSpec, OpeningKind, Part, PlacementKind, Shape};

/// Gap (m) between furniture and a wall face.
pub(crate) const WALL_PAD_M: f64 = 0.03;
/// Keep-out margin (m) around objects in the middle of a room (ProcTHOR 0.35).
pub(crate) const MIDDLE_MARGIN_M: f64 = 0.35;
/// Free floor (m) between a middle object and the walls, so the robot can pass.
pub(crate) const MIDDLE_WALL_GAP_M: f64 = 0.45;
/// Keep-out depth (m) in front of furniture against a wall (ProcTHOR 0.5).
pub(crate) const FRONT_MARGIN_M: f64 = 0.5;
/// Pose candidates tried per placement.
pub(crate) const POSE_TRIES: usize = 20;
/// Tolerance (m) of the overlap tests.
pub(crate) const TOL_M: f64 = 1e-6;

/// How one instance looks: its scale and colours.
#[derive(Debug, Clone, PartialEq)]
pub(crate) struct Look {
    /// Uniform scale factor.
    pub scale: f64,
    /// Index of the palette drawn.
    pub palette: usize,
    /// Slot colours.
    pub colors: Vec<[f32; 3]>,
}

/// Draws scale and palette, and a random slot-0 colour with the category's probability.
pub(crate) fn sample_look(cat: &Category, v: &Variant, rng: &mut impl Rng) -> Look {
    let scale = rng.random_range(v.scale[0]..=v.scale[1]);
    let palette = rng.random_range(0..v.palettes.len().max(1));
    let mut colors = v.palettes.get(palette).cloned().unwrap_or_default();
    if rng.random::<f64>() < cat.random_color && !colors.is_empty() {
        colors[0] = [0, 1, 2].map(|_| rng.random_range(0.1f32..0.9));
    }
    Look {
        scale,
        palette,
        colors,
    }
}

/// The shape scaled by `s`.
fn scaled(shape: Shape, s: f64) -> Shape {
    match shape {
        Shape::Box { half } => Shape::Box {
            half: half.map(|h| h * s),
        },
        Shape::Cylinder {
            radius,
            half_length,
        } => Shape::Cylinder {
            radius: radius * s,
            half_length: half_length * s,
        },
        Shape::Capsule {
            radius,
            half_length,
        } => Shape::Capsule {
            radius: radius * s,
            half_length: half_length * s,
        },
        Shape::Sphere { radius } => Shape::Sphere { radius: radius * s },
        Shape::Ellipsoid { radii } => Shape::Ellipsoid {
            radii: radii.map(|r| r * s),
        },
    }
}

/// World parts of a variant with `look`, turned by `yaw_deg` about z and with its base centre
/// at `base`.
pub(crate) fn instantiate(v: &Variant, look: &Look, yaw_deg: f64, base: [f64; 3]) -> Vec<Part> {
    let (sn, cs) = sin_cos_deg(yaw_deg);
    let q = yaw_quat(yaw_deg);
    v.parts
        .iter()
        .map(|p| {
            let l = p.pos.map(|c| c * look.scale);
            let rgb = match p.color {
                PartColor::Slot(k) => look.colors.get(k).copied().unwrap_or([0.5; 3]),
                PartColor::Fixed(c) => c,
            };
            Part {
                shape: scaled(p.shape, look.scale),
                pos: [
                    base[0] + cs * l[0] - sn * l[1],
                    base[1] + sn * l[0] + cs * l[1],
                    base[2] + l[2],
                ],
                quat: quat_mul(q, p.quat),
                rgba: [rgb[0], rgb[1], rgb[2], 1.0],
                collide: p.collide,
            }
        })
        .collect()
}

/// World half-extents in x and y of a variant's footprint at `scale`, turned by a multiple of
/// 90°.
pub(crate) fn footprint_half(v: &Variant, scale: f64, yaw_deg: f64) -> [f64; 2] {
    let h = [
        0.5 * (v.bounds.max[0] - v.bounds.min[0]) * scale,
        0.5 * (v.bounds.max[1] - v.bounds.min[1]) * scale,
    ];
    let (s, _) = sin_cos_deg(yaw_deg);
    if s.abs() > 0.5 {
        [h[1], h[0]]
    } else {
        h
    }
}

/// Heading (degrees) of a unit axis direction.
pub(crate) fn yaw_of(dir: [f64; 2]) -> f64 {
    match (dir[0].round() as i64, dir[1].round() as i64) {
        (1, _) => 0.0,
        (_, 1) => 90.0,
        (-1, _) => 180.0,
        _ => 270.0,
    }
}

/// One side of a room polygon.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct Edge {
    /// Start vertex (m).
    pub a: [f64; 2],
    /// End vertex (m).
    pub b: [f64; 2],
    /// Unit normal pointing into the room.
    pub normal: [f64; 2],
    /// Length (m).
    pub len: f64,
}

impl Edge {
    /// Axis the edge runs along (0 = x).
    pub fn axis(&self) -> usize {
        usize::from(self.normal[0].abs() > 0.5)
    }
}

/// The sides of a counter-clockwise rectilinear polygon with inward normals.
pub(crate) fn room_edges(poly: &[[f64; 2]]) -> Vec<Edge> {
    let n = poly.len();
    (0..n)
        .map(|k| {
            let (a, b) = (poly[k], poly[(k + 1) % n]);
            let len = (b[0] - a[0]).hypot(b[1] - a[1]);
            let d = [(b[0] - a[0]) / len, (b[1] - a[1]) / len];
            Edge {
                a,
                b,
                normal: [-d[1], d[0]],
                len,
            }
        })
        .collect()
}

/// `b` grown by `d` towards direction `dir` only (a unit axis vector).
pub(crate) fn extend_towards(b: &Aabb, dir: [f64; 2], d: f64) -> Aabb {
    let mut out = *b;
    for (k, &v) in dir.iter().enumerate() {
        if v > 0.5 {
            out.max[k] += d;
        } else if v < -0.5 {
            out.min[k] -= d;
        }
    }
    out
}

impl Draft<'_> {
    /// Floorplan cell ranges `[i0, i1) × [j0, j1)` overlapped by an x–y rectangle.
    fn cell_span(&self, b: &Aabb) -> (i64, i64, i64, i64) {
        let s = self.cell_m;
        (
            (b.min[0] / s + EPS).floor() as i64,
            (b.max[0] / s - EPS).ceil() as i64,
            (b.min[1] / s + EPS).floor() as i64,
            (b.max[1] / s - EPS).ceil() as i64,
        )
    }

    /// Whether the x–y rectangle lies in cells of room `room` only.
    pub(crate) fn inside_room(&self, room: u32, b: &Aabb) -> bool {
        let (i0, i1, j0, j1) = self.cell_span(b);
        i0 < i1 && j0 < j1 && (j0..j1).all(|j| (i0..i1).all(|i| self.plan.at(i, j) == room))
    }

    /// Whether the x–y rectangle overlaps any cell of room `room`.
    pub(crate) fn touches_room(&self, room: u32, b: &Aabb) -> bool {
        let (i0, i1, j0, j1) = self.cell_span(b);
        (j0..j1).any(|j| (i0..i1).any(|i| self.plan.at(i, j) == room))
    }

    /// Whether the box keeps out of every door clearance zone.
    pub(crate) fn clear_of_doors(&self, b: &Aabb) -> bool {
        !self.clearances.iter().any(|z| overlaps_xy(b, z, TOL_M))
    }

    /// Whether the keep-out box `k` is clear of every other object's keep-out box.
    pub(crate) fn clear_of_keepouts(&self, k: &Aabb) -> bool {
        !self
            .keepouts
            .iter()
            .flatten()
            .any(|o| overlaps_xy(k, o, TOL_M))
    }

    /// Whether an object occupying `b` stays below every window it stands in front of.
    pub(crate) fn clear_of_windows(&self, b: &Aabb) -> bool {
        let t = self.spec.wall_thickness_m;
        self.spec.walls.iter().all(|w| {
            let f = WallFrame::of(w);
            w.openings
                .iter()
                .filter(|o| o.kind == OpeningKind::Window)
                .all(|o| {
                    let reach = 0.5 * t + WALL_PAD_M + 0.15;
                    let zone = f.slab(
                        [o.offset_m, o.offset_m + o.width_m],
                        [-reach, reach],
                        [0.0, o.top_m],
                    );
                    !overlaps_xy(b, &zone, TOL_M) || b.max[2] < o.bottom_m - 0.02
                })
        })
    }

    /// Number of objects of category `cat` in room `room`.
    pub(crate) fn count_in_room(&self, room: u32, cat: usize) -> usize {
        self.meta
            .iter()
            .zip(&self.spec.objects)
            .filter(|(m, o)| m.category == cat && o.room == room)
            .count()
    }

    /// Appends an object built from `parts`; returns its index.
    #[allow(clippy::too_many_arguments)]
    pub(crate) fn add_object(
        &mut self,
        meta: ObjMeta,
        room: u32,
        placement: PlacementKind,
        parent: Option<usize>,
        pos: [f64; 3],
        yaw_deg: f64,
        parts: Vec<Part>,
        keepout: Option<Aabb>,
    ) -> usize {
        let cat = self.lib.category_at(meta.category);
        let aabb = parts_aabb(&parts).unwrap_or(Aabb { min: pos, max: pos });
        let index = self.spec.objects.len();
        self.spec.objects.push(ObjectSpec {
            id: format!("obj_{index:04}"),
            category: cat.name.clone(),
            variant: cat.variants[meta.variant].name.clone(),
            room,
            placement,
            parent: parent.map(|p| self.spec.objects[p].id.clone()),
            pos,
            yaw_deg,
            aabb,
            parts,
        });
        self.meta.push(meta);
        self.keepouts.push(keepout);
        index
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::house::assets::AssetLibrary;
    use crate::house::geometry::part_aabb;

    #[test]
    fn instantiate_turns_and_scales_parts_exactly() {
        let lib = AssetLibrary::builtin();
        let cat = lib.category("Sofa").map(|c| c.variants[0].clone());
        let Some(v) = cat else { panic!("no sofa") };
        let look = Look {
            scale: 1.0,
            palette: 0,
            colors: v.palettes[0].clone(),
        };
        // facing +y: the 2 m width now runs along x, depth along y
        let parts = instantiate(&v, &look, 90.0, [1.0, 2.0, 0.0]);
        let bb = parts_aabb(&parts).map(|b| [b.max[0] - b.min[0], b.max[1] - b.min[1], b.min[2]]);
        let want = [2.0, 0.85, 0.0];
        assert!(
            bb.is_some_and(|b| (0..3).all(|k| (b[k] - want[k]).abs() < 1e-12)),
            "{bb:?}"
        );
        let fh = footprint_half(&v, 1.0, 90.0);
        assert!((fh[0] - 1.0).abs() < 1e-12 && (fh[1] - 0.425).abs() < 1e-12);
        // the back (local −x) is now at −y
        let back = part_aabb(&parts[2]);
        assert!(back.max[1] < 2.0 - 0.2 && back.min[1] >= 2.0 - 0.425 - 1e-12);
        let big = Look { scale: 1.1, ..look };
        let p = instantiate(&v, &big, 0.0, [0.0; 3]);
        let bb = parts_aabb(&p).map(|b| b.max[2]);
        assert!(bb.is_some_and(|z| (z - 1.1 * v.bounds.max[2]).abs() < 1e-12));
    }

    #[test]
    fn edges_of_ccw_square_point_inwards() {
        let e = room_edges(&[[0.0, 0.0], [2.0, 0.0], [2.0, 1.0], [0.0, 1.0]]);
        let normals: Vec<[f64; 2]> = e.iter().map(|e| e.normal).collect();
        assert_eq!(
            normals,
            vec![[-0.0, 1.0], [-1.0, 0.0], [-0.0, -1.0], [1.0, -0.0]]
        );
        assert_eq!(
            e.iter().map(|e| e.len).collect::<Vec<_>>(),
            vec![2.0, 1.0, 2.0, 1.0]
        );
        assert_eq!(yaw_of(e[0].normal), 90.0);
        assert_eq!(yaw_of(e[1].normal), 180.0);
        assert_eq!(e[0].axis(), 0);
        assert_eq!(e[1].axis(), 1);
    }
}
