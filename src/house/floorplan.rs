//! Stage 2: the floorplan, by recursive constrained growth (Lopes et al. 2010, as in ProcTHOR's
//! `floorplan_generation.py`): per tree level, seed one cell per sibling, grow rectangles, then
//! grow L-shapes until the region is full; recurse into meta rooms; keep the best of many
//! candidates by Σ min(actual area fraction, ideal fraction). Rooms whose cells do not form a
//! simple polygon (holes, corners touching) make a candidate invalid.
//!
//! Deviations: 30 candidates instead of 100 (see [`CANDIDATES`]); the rectangular phase stops a room at its ideal share of the region's cells
//! (ProcTHOR caps it at 4 × ratio cells), which does not depend on the house size.

use rand::Rng;

use super::boundary::Boundary;
use super::roomspec::{RoomSpec, SpecNode};
use super::spec::{Room, RoomType};

/// Candidates tried per house (1 for single-room specs). ProcTHOR tries 100; 30 keeps the
/// generator within its time budget and changes only how closely areas match their ratios.
pub const CANDIDATES: usize = 30;

/// Room id per cell (`j * nx + i`, 0 = outside).
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Floorplan {
    /// Columns (x).
    pub nx: usize,
    /// Rows (y).
    pub ny: usize,
    /// Room id per cell.
    pub cells: Vec<u32>,
}

impl Floorplan {
    /// Room id at cell `(i, j)`; 0 outside the grid.
    pub fn at(&self, i: i64, j: i64) -> u32 {
        if i < 0 || j < 0 || i as usize >= self.nx || j as usize >= self.ny {
            0
        } else {
            self.cells[j as usize * self.nx + i as usize]
        }
    }
}

/// Cell state during growth of one level.
const OUT: i32 = -2;
const FREE: i32 = -1;

/// Directions +x, −x, +y, −y.
const DIRS: [(i64, i64); 4] = [(1, 0), (-1, 0), (0, 1), (0, -1)];

/// Weighted index draw.
fn pick_weighted(weights: &[f64], rng: &mut impl Rng) -> Option<usize> {
    let total: f64 = weights.iter().sum();
    if total <= 0.0 {
        return None;
    }
    let mut u = rng.random::<f64>() * total;
    for (k, &w) in weights.iter().enumerate() {
        if u < w {
            return Some(k);
        }
        u -= w;
    }
    weights.iter().rposition(|&w| w > 0.0)
}

/// Draws an active room with probability ∝ its ratio.
fn pick_active(ratios: &[f64], active: &[bool], rng: &mut impl Rng) -> Option<usize> {
    let total: f64 = ratios
        .iter()
        .zip(active)
        .filter(|(_, &a)| a)
        .map(|(r, _)| r)
        .sum();
    if total <= 0.0 {
        return None;
    }
    let mut u = rng.random::<f64>() * total;
    let mut last = None;
    for (k, (&r, &a)) in ratios.iter().zip(active).enumerate() {
        if a {
            if u < r {
                return Some(k);
            }
            u -= r;
            last = Some(k);
        }
    }
    last
}

/// Grows `ratios.len()` rooms over the cells marked in `region`; returns the child index per
/// cell (`OUT` outside the region), or `None` if a seed cannot be placed.
fn grow_level(
    nx: usize,
    ny: usize,
    region: &[bool],
    ratios: &[f64],
    rng: &mut impl Rng,
) -> Option<Vec<i32>> {
    let k = ratios.len();
    let mut a: Vec<i32> = region.iter().map(|&r| if r { FREE } else { OUT }).collect();
    let total = region.iter().filter(|&&r| r).count();
    if total < k {
        return None;
    }
    let (w, h) = (nx as i64, ny as i64);
    let idx = |i: i64, j: i64| (j * w + i) as usize;
    let free =
        |a: &[i32], i: i64, j: i64| i >= 0 && j >= 0 && i < w && j < h && a[idx(i, j)] == FREE;
    // seeds, kept apart by zeroing the 3 x 3 neighbourhood of each
    let mut weight: Vec<f64> = region.iter().map(|&r| f64::from(u8::from(r))).collect();
    let mut count = vec![1usize; k];
    let mut rects = vec![[0i64; 4]; k];
    for (r, rect) in rects.iter_mut().enumerate() {
        let c = match pick_weighted(&weight, rng) {
            Some(c) => c,
            None => {
                let free_cells: Vec<usize> = (0..a.len()).filter(|&c| a[c] == FREE).collect();
                *free_cells.get(rng.random_range(0..free_cells.len().max(1)))?
            }
        };
        a[c] = r as i32;
        let (i, j) = ((c % nx) as i64, (c / nx) as i64);
        *rect = [i, j, i, j];
        for q in (j - 1).max(0)..=(j + 1).min(h - 1) {
            for p in (i - 1).max(0)..=(i + 1).min(w - 1) {
                weight[idx(p, q)] = 0.0;
            }
        }
    }
    let sum: f64 = ratios.iter().sum();
    let target: Vec<usize> = ratios
        .iter()
        .map(|q| ((q / sum) * total as f64).round().max(1.0) as usize)
        .collect();
    // cells just outside side `d` of a rectangle: (first, last, fixed coordinate, axis)
    let side = |rc: [i64; 4], d: usize| -> (i64, i64, i64, usize) {
        let [x0, y0, x1, y1] = rc;
        match d {
            0 => (y0, y1, x1 + 1, 1),
            1 => (y0, y1, x0 - 1, 1),
            2 => (x0, x1, y1 + 1, 0),
            _ => (x0, x1, y0 - 1, 0),
        }
    };
    let cell = |v: i64, fixed: i64, axis: usize| if axis == 1 { (fixed, v) } else { (v, fixed) };
    let grow_rect = |rc: &mut [i64; 4], d: usize| match d {
        0 => rc[2] += 1,
        1 => rc[0] -= 1,
        2 => rc[3] += 1,
        _ => rc[1] -= 1,
    };
    // rectangular growth: the longest all-free side line, ties at random
    let mut active = vec![true; k];
    while let Some(r) = pick_active(ratios, &active, rng) {
        if count[r] >= target[r] {
            active[r] = false;
            continue;
        }
        let (mut best, mut dirs, mut n) = (0i64, [0usize; 4], 0usize);
        for d in 0..4 {
            let (lo, hi, fixed, axis) = side(rects[r], d);
            if (lo..=hi).all(|v| {
                let (i, j) = cell(v, fixed, axis);
                free(&a, i, j)
            }) {
                let len = hi - lo + 1;
                if len > best {
                    best = len;
                    n = 0;
                }
                if len == best {
                    dirs[n] = d;
                    n += 1;
                }
            }
        }
        if n == 0 {
            active[r] = false;
            continue;
        }
        let d = dirs[rng.random_range(0..n)];
        let (lo, hi, fixed, axis) = side(rects[r], d);
        for v in lo..=hi {
            let (i, j) = cell(v, fixed, axis);
            a[idx(i, j)] = r as i32;
        }
        count[r] += best as usize;
        grow_rect(&mut rects[r], d);
    }
    // L-shaped growth until full: from the bounding-box side facing the most free cells, else
    // from any room cell with a free neighbour in the best direction
    let mut active = vec![true; k];
    let mut grow: Vec<usize> = Vec::new();
    while let Some(r) = pick_active(ratios, &active, rng) {
        let ri = r as i32;
        let [x0, y0, x1, y1] = rects[r];
        let mut chosen = None;
        for side_only in [true, false] {
            let (mut best, mut dirs, mut n) = (0usize, [0usize; 4], 0usize);
            for (d, &(di, dj)) in DIRS.iter().enumerate() {
                let mut m = 0;
                for j in y0..=y1 {
                    for i in x0..=x1 {
                        let on_side = [i == x1, i == x0, j == y1, j == y0][d];
                        if (on_side || !side_only) && a[idx(i, j)] == ri && free(&a, i + di, j + dj)
                        {
                            m += 1;
                        }
                    }
                }
                if m > 0 && m > best {
                    best = m;
                    n = 0;
                }
                if m > 0 && m == best {
                    dirs[n] = d;
                    n += 1;
                }
            }
            if n > 0 {
                chosen = Some((dirs[rng.random_range(0..n)], side_only));
                break;
            }
        }
        let Some((d, side_only)) = chosen else {
            active[r] = false;
            continue;
        };
        let (di, dj) = DIRS[d];
        grow.clear();
        for j in y0..=y1 {
            for i in x0..=x1 {
                let on_side = [i == x1, i == x0, j == y1, j == y0][d];
                if (on_side || !side_only) && a[idx(i, j)] == ri && free(&a, i + di, j + dj) {
                    grow.push(idx(i + di, j + dj));
                }
            }
        }
        for &c in &grow {
            a[c] = ri;
            let (i, j) = ((c % nx) as i64, (c / nx) as i64);
            let rc = &mut rects[r];
            *rc = [rc[0].min(i), rc[1].min(j), rc[2].max(i), rc[3].max(j)];
        }
    }
    (!a.contains(&FREE)).then_some(a)
}

/// Grows the nodes into `region`, writing leaf room ids (depth-first from `next_id`) into
/// `out`; returns false if a level fails.
fn grow_nodes(
    nx: usize,
    ny: usize,
    region: &[bool],
    nodes: &[SpecNode],
    next_id: &mut u32,
    out: &mut [u32],
    rng: &mut impl Rng,
) -> bool {
    let ratios: Vec<f64> = nodes.iter().map(SpecNode::ratio).collect();
    let Some(a) = grow_level(nx, ny, region, &ratios, rng) else {
        return false;
    };
    for (k, node) in nodes.iter().enumerate() {
        let sub: Vec<bool> = a.iter().map(|&v| v == k as i32).collect();
        match node {
            SpecNode::Leaf { .. } => {
                for (c, &m) in sub.iter().enumerate() {
                    if m {
                        out[c] = *next_id;
                    }
                }
                *next_id += 1;
            }
            SpecNode::Meta { children, .. } => {
                if !grow_nodes(nx, ny, &sub, children, next_id, out, rng) {
                    return false;
                }
            }
        }
    }
    true
}

/// Ideal area fraction of each leaf (ratios normalised down the tree), depth-first.
fn ideal_fractions(nodes: &[SpecNode], share: f64, out: &mut Vec<f64>) {
    let sum: f64 = nodes.iter().map(SpecNode::ratio).sum();
    for n in nodes {
        let s = share * n.ratio() / sum;
        match n {
            SpecNode::Leaf { .. } => out.push(s),
            SpecNode::Meta { children, .. } => ideal_fractions(children, s, out),
        }
    }
}

/// Outline of room `id` as grid vertices, counter-clockwise, without collinear vertices;
/// `None` if its cells do not bound one simple polygon (a hole, or corners touching).
pub fn room_outline(plan: &Floorplan, id: u32) -> Option<Vec<[i64; 2]>> {
    // directed boundary edges with the room on their left
    let mut edges: Vec<([i64; 2], [i64; 2])> = Vec::new();
    for j in 0..plan.ny as i64 {
        for i in 0..plan.nx as i64 {
            if plan.at(i, j) != id {
                continue;
            }
            if plan.at(i, j - 1) != id {
                edges.push(([i, j], [i + 1, j]));
            }
            if plan.at(i + 1, j) != id {
                edges.push(([i + 1, j], [i + 1, j + 1]));
            }
            if plan.at(i, j + 1) != id {
                edges.push(([i + 1, j + 1], [i, j + 1]));
            }
            if plan.at(i - 1, j) != id {
                edges.push(([i, j + 1], [i, j]));
            }
        }
    }
    edges.sort_unstable();
    if edges.is_empty() || edges.windows(2).any(|w| w[0].0 == w[1].0) {
        return None;
    }
    let next = |p: [i64; 2]| {
        edges
            .binary_search_by(|e| e.0.cmp(&p))
            .ok()
            .map(|k| edges[k].1)
    };
    let start = edges[0].0;
    let mut loop_pts = vec![start];
    let mut p = next(start)?;
    while p != start {
        loop_pts.push(p);
        if loop_pts.len() > edges.len() {
            return None;
        }
        p = next(p)?;
    }
    if loop_pts.len() != edges.len() {
        return None;
    }
    // drop collinear vertices
    let n = loop_pts.len();
    let corners: Vec<[i64; 2]> = (0..n)
        .filter(|&k| {
            let (a, b, c) = (
                loop_pts[(k + n - 1) % n],
                loop_pts[k],
                loop_pts[(k + 1) % n],
            );
            (b[0] - a[0]) * (c[1] - b[1]) - (b[1] - a[1]) * (c[0] - b[0]) != 0
        })
        .map(|k| loop_pts[k])
        .collect();
    Some(corners)
}

/// Grows `CANDIDATES` floorplans (1 for a single room) and returns the best valid one, or
/// `None` if none is valid.
pub fn grow_floorplan(
    boundary: &Boundary,
    spec: &RoomSpec,
    rng: &mut impl Rng,
) -> Option<Floorplan> {
    let n_rooms = spec.room_count();
    let tries = if n_rooms == 1 { 1 } else { CANDIDATES };
    let mut ideal = Vec::new();
    ideal_fractions(&spec.nodes, 1.0, &mut ideal);
    let total = boundary.count() as f64;
    let mut plans: Vec<(f64, Floorplan)> = Vec::new();
    for _ in 0..tries {
        let mut cells = vec![0u32; boundary.nx * boundary.ny];
        let mut next_id = 1;
        if !grow_nodes(
            boundary.nx,
            boundary.ny,
            &boundary.inside,
            &spec.nodes,
            &mut next_id,
            &mut cells,
            rng,
        ) {
            continue;
        }
        let mut area = vec![0usize; n_rooms];
        for &c in &cells {
            if c > 0 {
                area[c as usize - 1] += 1;
            }
        }
        let score: f64 = (0..n_rooms)
            .map(|r| (area[r] as f64 / total).min(ideal[r]))
            .sum();
        plans.push((
            score,
            Floorplan {
                nx: boundary.nx,
                ny: boundary.ny,
                cells,
            },
        ));
    }
    // best score first (stable: earlier candidates win ties); the first with simple rooms
    plans.sort_by(|a, b| b.0.total_cmp(&a.0));
    plans
        .into_iter()
        .map(|(_, p)| p)
        .find(|p| (1..=n_rooms as u32).all(|id| room_outline(p, id).is_some()))
}

/// The rooms of a floorplan: ids 1.. in leaf order, polygons scaled by `cell_m` (m), colours
/// left for the materials stage. `None` if a room is not a simple polygon.
pub fn build_rooms(
    plan: &Floorplan,
    cell_m: f64,
    leaves: &[(RoomType, bool)],
) -> Option<Vec<Room>> {
    leaves
        .iter()
        .enumerate()
        .map(|(k, &(room_type, _))| {
            let id = k as u32 + 1;
            let outline = room_outline(plan, id)?;
            Some(Room {
                id,
                room_type,
                polygon: outline
                    .iter()
                    .map(|p| [p[0] as f64 * cell_m, p[1] as f64 * cell_m])
                    .collect(),
                floor_rgba: [1.0; 4],
                wall_rgba: [1.0; 4],
            })
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::house::boundary::sample_boundary;
    use crate::house::roomspec::room_specs;
    use crate::house::spec::LayoutFamily;
    use rand::SeedableRng;
    use rand_chacha::ChaCha8Rng;

    #[test]
    fn outline_of_l_shape_and_rejection_of_holes_and_pinches() {
        // 3 x 2: room 1 is an L (cells (0,0), (1,0), (0,1)), room 2 the rest
        let plan = Floorplan {
            nx: 3,
            ny: 2,
            cells: vec![1, 1, 2, 1, 2, 2],
        };
        assert_eq!(
            room_outline(&plan, 1),
            Some(vec![[0, 0], [2, 0], [2, 1], [1, 1], [1, 2], [0, 2]])
        );
        // a ring around a hole
        let ring = Floorplan {
            nx: 3,
            ny: 3,
            cells: vec![1, 1, 1, 1, 2, 1, 1, 1, 1],
        };
        assert_eq!(room_outline(&ring, 1), None);
        assert_eq!(
            room_outline(&ring, 2),
            Some(vec![[1, 1], [2, 1], [2, 2], [1, 2]])
        );
        // two cells touching at a corner
        let pinch = Floorplan {
            nx: 2,
            ny: 2,
            cells: vec![1, 2, 2, 1],
        };
        assert_eq!(room_outline(&pinch, 1), None);
    }

    #[test]
    fn every_room_is_grown_as_a_simple_polygon_inside_the_outline() {
        for seed in 0..150u64 {
            let mut rng = ChaCha8Rng::seed_from_u64(seed);
            let specs = room_specs(LayoutFamily::Procthor);
            let spec = &specs[seed as usize % specs.len()];
            let b = sample_boundary(
                spec.room_count(),
                LayoutFamily::Procthor,
                spec.dims,
                &mut rng,
            );
            let Some(plan) = grow_floorplan(&b, spec, &mut rng) else {
                continue;
            };
            for (c, &id) in plan.cells.iter().enumerate() {
                assert_eq!(id == 0, !b.inside[c], "seed {seed}");
            }
            for id in 1..=spec.room_count() as u32 {
                assert!(plan.cells.contains(&id));
                assert!(room_outline(&plan, id).is_some());
            }
        }
    }

    #[test]
    fn ideal_fractions_normalise_down_the_tree() {
        let specs = room_specs(LayoutFamily::Procthor);
        let four = specs
            .iter()
            .find(|s| s.name == "4-room")
            .map(|s| s.nodes.clone())
            .unwrap_or_default();
        let mut f = Vec::new();
        ideal_fractions(&four, 1.0, &mut f);
        // [K/L meta 2 : bed/bath meta 2] → 0.25, 0.25, then 3:1 → 0.375, 0.125
        assert_eq!(f, vec![0.25, 0.25, 0.375, 0.125]);
    }
}
