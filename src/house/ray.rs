//! Ray casting against boxes and MuJoCo primitives: small pure functions, shared by the
//! visibility check here and usable by the simulator.
//!
//! A ray is `origin + t·dir` for `t ≥ 0`; `dir` need not be a unit vector and every returned `t`
//! is in units of `dir`'s length. A ray that starts inside a solid hits it at `t = 0`.
//!
//! Why our own and not a collision crate or MuJoCo's `mj_ray`: `house` is pure and must not link
//! MuJoCo (it runs in the generator and in tests without it), and the few shapes it meets (boxes,
//! MuJoCo primitives) need a few dozen lines, not a geometry library's dependencies.

use super::geometry::{mat_t_vec, quat_to_mat};
use super::spec::{Aabb, Part, Shape};

/// Entry parameter of the ray into an axis-aligned box (slab method), if it hits at `t ≥ 0`.
pub fn ray_aabb(origin: [f64; 3], dir: [f64; 3], b: &Aabb) -> Option<f64> {
    slab(origin, dir, b.min, b.max)
}

/// Slab test for the box `[lo, hi]`.
fn slab(o: [f64; 3], d: [f64; 3], lo: [f64; 3], hi: [f64; 3]) -> Option<f64> {
    let mut t0 = 0.0f64;
    let mut t1 = f64::INFINITY;
    for k in 0..3 {
        if d[k] == 0.0 {
            if o[k] < lo[k] || o[k] > hi[k] {
                return None;
            }
        } else {
            let inv = 1.0 / d[k];
            let (a, b) = ((lo[k] - o[k]) * inv, (hi[k] - o[k]) * inv);
            t0 = t0.max(a.min(b));
            t1 = t1.min(a.max(b));
            if t0 > t1 {
                return None;
            }
        }
    }
    Some(t0)
}

/// Smallest `t ≥ 0` with `a t² + b t + c = 0`, taking `c ≤ 0` (start inside) as a hit at 0.
fn quadratic_hit(a: f64, b: f64, c: f64) -> Option<f64> {
    if c <= 0.0 {
        return Some(0.0);
    }
    if a <= 0.0 {
        return None;
    }
    let disc = b * b - 4.0 * a * c;
    if disc < 0.0 {
        return None;
    }
    let t = (-b - disc.sqrt()) / (2.0 * a);
    (t >= 0.0).then_some(t)
}

/// Sphere of radius `r` at the origin.
fn hit_sphere(o: [f64; 3], d: [f64; 3], r: f64) -> Option<f64> {
    let a = d[0] * d[0] + d[1] * d[1] + d[2] * d[2];
    let b = 2.0 * (o[0] * d[0] + o[1] * d[1] + o[2] * d[2]);
    let c = o[0] * o[0] + o[1] * o[1] + o[2] * o[2] - r * r;
    quadratic_hit(a, b, c)
}

/// Cylinder about the z axis, radius `r`, `|z| ≤ h`, with flat caps.
fn hit_cylinder(o: [f64; 3], d: [f64; 3], r: f64, h: f64) -> Option<f64> {
    let inside_r = |p: [f64; 3]| p[0] * p[0] + p[1] * p[1] <= r * r;
    if o[2].abs() <= h && inside_r(o) {
        return Some(0.0);
    }
    let mut best: Option<f64> = None;
    let mut keep = |t: f64| best = Some(best.map_or(t, |b: f64| b.min(t)));
    // side: x² + y² = r² with |z| ≤ h
    let a = d[0] * d[0] + d[1] * d[1];
    if a > 0.0 {
        let b = 2.0 * (o[0] * d[0] + o[1] * d[1]);
        let c = o[0] * o[0] + o[1] * o[1] - r * r;
        let disc = b * b - 4.0 * a * c;
        if disc >= 0.0 {
            for t in [
                (-b - disc.sqrt()) / (2.0 * a),
                (-b + disc.sqrt()) / (2.0 * a),
            ] {
                if t >= 0.0 && (o[2] + t * d[2]).abs() <= h {
                    keep(t);
                }
            }
        }
    }
    // caps: z = ±h inside the radius
    if d[2] != 0.0 {
        for zc in [-h, h] {
            let t = (zc - o[2]) / d[2];
            let p = [o[0] + t * d[0], o[1] + t * d[1], zc];
            if t >= 0.0 && inside_r(p) {
                keep(t);
            }
        }
    }
    best
}

/// Exact first hit of the ray with a part's primitive (box, cylinder, capsule, sphere,
/// ellipsoid, in the part's pose).
pub fn ray_part(origin: [f64; 3], dir: [f64; 3], part: &Part) -> Option<f64> {
    let m = quat_to_mat(part.quat);
    let rel = [
        origin[0] - part.pos[0],
        origin[1] - part.pos[1],
        origin[2] - part.pos[2],
    ];
    let o = mat_t_vec(&m, rel);
    let d = mat_t_vec(&m, dir);
    match part.shape {
        Shape::Box { half } => slab(o, d, [-half[0], -half[1], -half[2]], half),
        Shape::Sphere { radius } => hit_sphere(o, d, radius),
        Shape::Ellipsoid { radii } => {
            let s = |v: [f64; 3]| [v[0] / radii[0], v[1] / radii[1], v[2] / radii[2]];
            hit_sphere(s(o), s(d), 1.0)
        }
        Shape::Cylinder {
            radius,
            half_length,
        } => hit_cylinder(o, d, radius, half_length),
        Shape::Capsule {
            radius,
            half_length,
        } => {
            let body = hit_cylinder(o, d, radius, half_length);
            let caps = [-half_length, half_length]
                .into_iter()
                .filter_map(|zc| hit_sphere([o[0], o[1], o[2] - zc], d, radius));
            body.into_iter().chain(caps).reduce(f64::min)
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::house::geometry::euler_quat;

    fn part(shape: Shape, pos: [f64; 3], quat: [f64; 4]) -> Part {
        Part {
            shape,
            pos,
            quat,
            rgba: [1.0; 4],
            collide: true,
        }
    }

    fn close(a: Option<f64>, b: f64) -> bool {
        a.is_some_and(|a| (a - b).abs() < 1e-9)
    }

    #[test]
    fn aabb_hits_entry_face_misses_beside_and_is_zero_inside() {
        let b = Aabb {
            min: [1.0, -0.5, 0.0],
            max: [2.0, 0.5, 1.0],
        };
        assert!(close(ray_aabb([0.0, 0.0, 0.5], [1.0, 0.0, 0.0], &b), 1.0));
        // direction not normalised: t is in units of |dir|
        assert!(close(ray_aabb([0.0, 0.0, 0.5], [2.0, 0.0, 0.0], &b), 0.5));
        assert_eq!(ray_aabb([0.0, 1.0, 0.5], [1.0, 0.0, 0.0], &b), None);
        assert_eq!(ray_aabb([3.0, 0.0, 0.5], [1.0, 0.0, 0.0], &b), None);
        assert!(close(ray_aabb([1.5, 0.0, 0.5], [0.0, 0.0, 1.0], &b), 0.0));
    }

    #[test]
    fn primitives_hit_at_hand_computed_distances() {
        let id = [1.0, 0.0, 0.0, 0.0];
        let o = [0.0, 0.0, 0.0];
        let x = [1.0, 0.0, 0.0];
        let sphere = part(Shape::Sphere { radius: 0.5 }, [3.0, 0.0, 0.0], id);
        assert!(close(ray_part(o, x, &sphere), 2.5));
        let ell = part(
            Shape::Ellipsoid {
                radii: [1.0, 0.2, 0.2],
            },
            [3.0, 0.0, 0.0],
            id,
        );
        assert!(close(ray_part(o, x, &ell), 2.0));
        // upright cylinder seen from the side, and from above onto its cap
        let cyl = part(
            Shape::Cylinder {
                radius: 0.25,
                half_length: 0.5,
            },
            [3.0, 0.0, 0.0],
            id,
        );
        assert!(close(ray_part(o, x, &cyl), 2.75));
        assert!(close(
            ray_part([3.0, 0.1, 2.0], [0.0, 0.0, -1.0], &cyl),
            1.5
        ));
        assert_eq!(ray_part([0.0, 0.0, 0.6], x, &cyl), None);
        // capsule: the cap sphere sticks out above the cylinder body
        let cap = part(
            Shape::Capsule {
                radius: 0.25,
                half_length: 0.5,
            },
            [3.0, 0.0, 0.0],
            id,
        );
        assert!(close(
            ray_part([3.0, 0.0, 2.0], [0.0, 0.0, -1.0], &cap),
            1.25
        ));
        assert!(ray_part([0.0, 0.0, 0.6], x, &cap).is_some());
        // a box turned by 45° about z: its corner faces the ray
        let bx = part(
            Shape::Box {
                half: [0.5, 0.5, 0.5],
            },
            [3.0, 0.0, 0.0],
            euler_quat([0.0, 0.0, 45.0]),
        );
        assert!(close(ray_part(o, x, &bx), 3.0 - 0.5 * 2f64.sqrt()));
        // a cylinder lying along y, hit from the side at its round face
        let lying = part(
            Shape::Cylinder {
                radius: 0.25,
                half_length: 1.0,
            },
            [3.0, 0.0, 0.0],
            euler_quat([90.0, 0.0, 0.0]),
        );
        assert!(close(ray_part(o, x, &lying), 2.75));
        assert!(close(
            ray_part([3.0, -3.0, 0.0], [0.0, 1.0, 0.0], &lying),
            2.0
        ));
    }
}
