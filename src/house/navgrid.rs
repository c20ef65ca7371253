//! The navigation grid: an occupancy raster of everything the robot can bump into, its
//! reachable part, AI2-THOR-style reachable positions on a 0.25 m lattice, and geodesic
//! distances.
//!
//! Cells are [`NAV_CELL_M`] = 0.05 m squares, laid out so that the start pose lies on a cell
//! centre; lattice points (`x0 + 0.25 i`, `y0 + 0.25 j` with `(x0, y0)` the start) are therefore
//! exact cell centres. Obstacles are the static wall boxes, door parts and object parts that
//! collide and start below [`ROBOT_HEIGHT_M`]; each is taken as its world AABB. A cell is free
//! when its centre is at least `config.robot_radius_m` from every obstacle (x–y distance), i.e.
//! obstacles are inflated by the robot radius. Moves are 8-connected without corner cutting (a
//! diagonal step needs both orthogonal neighbours free). All positions and distances are in
//! metres, world frame.

use std::cmp::Reverse;
use std::collections::BinaryHeap;

use super::geometry::{part_aabb, polygon_bounds, row_spans, static_boxes, xy_distance_sq};
use super::spec::{Aabb, HouseSpec};

/// Side of an occupancy cell (m).
pub const NAV_CELL_M: f64 = 0.05;
/// Spacing of the reachable-position lattice (m), AI2-THOR's grid size.
pub const LATTICE_STEP_M: f64 = 0.25;
/// Height of the robot (m): geometry whose bottom is at or above it does not block it.
pub const ROBOT_HEIGHT_M: f64 = 0.95;
/// Cells per lattice step.
const LATTICE_CELLS: usize = 5;
/// Margin around the house added to the grid (m).
const GRID_MARGIN_M: f64 = 0.5;
/// The 8 neighbour offsets; the first four are orthogonal.
const NEIGHBOURS: [(i64, i64); 8] = [
    (1, 0),
    (-1, 0),
    (0, 1),
    (0, -1),
    (1, 1),
    (1, -1),
    (-1, 1),
    (-1, -1),
];
/// For each diagonal neighbour (index − 4), the indices of its two orthogonal neighbours.
const DIAG_PARTS: [(usize, usize); 4] = [(0, 2), (0, 3), (1, 2), (1, 3)];

/// Placement of the cell raster in the world: the anchor (the start pose) is the centre of
/// cell `anchor_cell`.
#[derive(Debug, Clone, Copy, PartialEq)]
struct Raster {
    /// World x–y of the anchor point (m).
    anchor: [f64; 2],
    /// Column and row of the anchor's cell.
    anchor_cell: [usize; 2],
    /// Columns (x).
    nx: usize,
    /// Rows (y).
    ny: usize,
}

impl Raster {
    /// Centre coordinate of column (axis 0) or row (axis 1) `i`; exact on lattice nodes.
    fn coord(&self, axis: usize, i: usize) -> f64 {
        let d = i as i64 - self.anchor_cell[axis] as i64;
        if d % LATTICE_CELLS as i64 == 0 {
            self.anchor[axis] + (d / LATTICE_CELLS as i64) as f64 * LATTICE_STEP_M
        } else {
            self.anchor[axis] + d as f64 * NAV_CELL_M
        }
    }

    fn center(&self, c: usize) -> [f64; 2] {
        [self.coord(0, c % self.nx), self.coord(1, c / self.nx)]
    }

    /// Signed column/row index of the cell containing coordinate `v` along `axis`.
    fn index(&self, v: f64, axis: usize) -> i64 {
        ((v - self.anchor[axis]) / NAV_CELL_M + 0.5).floor() as i64 + self.anchor_cell[axis] as i64
    }

    fn cell_of(&self, x: f64, y: f64) -> Option<usize> {
        let (i, j) = (self.index(x, 0), self.index(y, 1));
        (i >= 0 && j >= 0 && (i as usize) < self.nx && (j as usize) < self.ny)
            .then(|| j as usize * self.nx + i as usize)
    }

    /// Neighbour of `c` by `(di, dj)` if inside the raster.
    fn step(&self, c: usize, (di, dj): (i64, i64)) -> Option<usize> {
        let i = (c % self.nx) as i64 + di;
        let j = (c / self.nx) as i64 + dj;
        (i >= 0 && j >= 0 && (i as usize) < self.nx && (j as usize) < self.ny)
            .then(|| j as usize * self.nx + i as usize)
    }

    /// Whether the move `c → c + d` is allowed given a passability test (no corner cutting).
    fn can_move(&self, c: usize, d: (i64, i64), pass: impl Fn(usize) -> bool) -> Option<usize> {
        let n = self.step(c, d).filter(|&n| pass(n))?;
        if d.0 != 0 && d.1 != 0 {
            let a = self.step(c, (d.0, 0)).is_some_and(&pass);
            let b = self.step(c, (0, d.1)).is_some_and(&pass);
            if !(a && b) {
                return None;
            }
        }
        Some(n)
    }

    /// Flat index offsets of the 8 neighbours, in `NEIGHBOURS` order.
    fn deltas(&self) -> [isize; 8] {
        NEIGHBOURS.map(|(di, dj)| di as isize + dj as isize * self.nx as isize)
    }

    /// Inclusive index range of cells whose centres lie in `[lo, hi]` along one axis.
    fn range(&self, lo: f64, hi: f64, axis: usize) -> Option<(usize, usize)> {
        let n = if axis == 0 { self.nx } else { self.ny } as i64;
        let a0 = self.anchor_cell[axis] as i64;
        let a = (((lo - self.anchor[axis]) / NAV_CELL_M).ceil() as i64 + a0).max(0);
        let b = (((hi - self.anchor[axis]) / NAV_CELL_M).floor() as i64 + a0).min(n - 1);
        (a <= b).then_some((a as usize, b as usize))
    }
}

/// World AABBs of everything that blocks the robot: static wall boxes, door parts and object
/// parts that collide, all starting below [`ROBOT_HEIGHT_M`].
pub fn obstacles(spec: &HouseSpec) -> Vec<Aabb> {
    let walls = static_boxes(spec).into_iter().map(|b| b.aabb);
    let parts = spec
        .doors
        .iter()
        .flat_map(|d| &d.parts)
        .chain(spec.objects.iter().flat_map(|o| &o.parts))
        .filter(|p| p.collide)
        .map(part_aabb);
    walls
        .chain(parts)
        .filter(|b| b.min[2] < ROBOT_HEIGHT_M)
        .collect()
}

/// Occupancy, reachability and the reachable lattice of one house.
#[derive(Debug, Clone)]
pub struct NavGrid {
    raster: Raster,
    /// Cell index of the start pose (if inside the raster).
    start_cell: Option<usize>,
    free: Vec<bool>,
    reachable: Vec<bool>,
    /// Room id per cell (0 = none), from the cell centre.
    room: Vec<u32>,
    reachable_cells: usize,
    /// Rooms with at least one reachable cell, sorted.
    reached_rooms: Vec<u32>,
    /// Reachable lattice points, row by row (increasing y, then x).
    lattice: Vec<[f64; 2]>,
    /// Lattice node (column, row) → index into `lattice`, `u32::MAX` where not reachable.
    lattice_map: Vec<u32>,
    /// Cell index of lattice node (0, 0).
    lattice_first: [usize; 2],
    /// Lattice nodes per row and per column.
    lattice_dims: [usize; 2],
}

impl NavGrid {
    /// Rasterises the house and flood-fills from its start pose.
    pub fn build(spec: &HouseSpec) -> NavGrid {
        let radius = spec.config.robot_radius_m;
        let start = [spec.start_pose.x, spec.start_pose.y];
        // raster bounds: rooms, walls and the start, plus a margin
        let mut b = [start[0], start[1], start[0], start[1]];
        let mut take = |q: [f64; 4]| {
            b = [
                b[0].min(q[0]),
                b[1].min(q[1]),
                b[2].max(q[2]),
                b[3].max(q[3]),
            ]
        };
        for r in &spec.rooms {
            take(polygon_bounds(&r.polygon));
        }
        for w in &spec.walls {
            take(polygon_bounds(&[w.a, w.b]));
        }
        let m = GRID_MARGIN_M + spec.wall_thickness_m;
        let cells = |d: f64| ((d + m) / NAV_CELL_M).ceil() as usize;
        let (ci, cj) = (cells(start[0] - b[0]), cells(start[1] - b[1]));
        let raster = Raster {
            anchor: start,
            anchor_cell: [ci, cj],
            nx: ci + cells(b[2] - start[0]) + 1,
            ny: cj + cells(b[3] - start[1]) + 1,
        };
        let n = raster.nx * raster.ny;

        // obstacles, inflated by the robot radius; the outermost ring of cells stays blocked
        // so that neighbours of free cells are always inside the raster
        let xs: Vec<f64> = (0..raster.nx).map(|i| raster.coord(0, i)).collect();
        let ys: Vec<f64> = (0..raster.ny).map(|j| raster.coord(1, j)).collect();
        let mut free = vec![true; n];
        for i in 0..raster.nx {
            free[i] = false;
            free[n - 1 - i] = false;
        }
        for j in 0..raster.ny {
            free[j * raster.nx] = false;
            free[j * raster.nx + raster.nx - 1] = false;
        }
        let r2 = radius * radius;
        for bb in obstacles(spec) {
            let (Some((i0, i1)), Some((j0, j1))) = (
                raster.range(bb.min[0] - radius, bb.max[0] + radius, 0),
                raster.range(bb.min[1] - radius, bb.max[1] + radius, 1),
            ) else {
                continue;
            };
            for j in j0..=j1 {
                let row = &mut free[j * raster.nx..(j + 1) * raster.nx];
                for i in i0..=i1 {
                    if xy_distance_sq(&bb, xs[i], ys[j]) < r2 {
                        row[i] = false;
                    }
                }
            }
        }

        // rooms, by cell centre
        let mut room = vec![0u32; n];
        for r in &spec.rooms {
            let rb = polygon_bounds(&r.polygon);
            let Some((j0, j1)) = raster.range(rb[1], rb[3], 1) else {
                continue;
            };
            for j in j0..=j1 {
                for s in row_spans(&r.polygon, raster.coord(1, j)) {
                    // centres in [s0, s1): the upper end is exclusive
                    if let Some((i0, i1)) = raster.range(s[0], s[1], 0) {
                        for i in i0..=i1 {
                            if raster.coord(0, i) < s[1] {
                                room[j * raster.nx + i] = r.id;
                            }
                        }
                    }
                }
            }
        }

        // flood fill from the start
        let start_cell = raster.cell_of(start[0], start[1]);
        let mut reachable = vec![false; n];
        let mut queue = Vec::new();
        let mut queue_len = 0;
        // rooms touched by reachable cells, by id
        let mut seen = vec![
            false;
            spec.rooms
                .iter()
                .map(|r| r.id as usize + 1)
                .max()
                .unwrap_or(1)
        ];
        if let Some(s) = start_cell.filter(|&s| free[s]) {
            reachable[s] = true;
            seen[room[s] as usize] = true;
            queue.push(s);
            queue_len += 1;
        }
        // a diagonal step without corner cutting needs both orthogonal neighbours free, so it
        // reaches nothing a pair of orthogonal steps does not: flooding 4-connected gives the
        // same set as flooding 8-connected
        let deltas = raster.deltas();
        while let Some(c) = queue.pop() {
            for &d in &deltas[..4] {
                let nb = c.wrapping_add_signed(d);
                if !reachable[nb] && free[nb] {
                    reachable[nb] = true;
                    seen[room[nb] as usize] = true;
                    queue.push(nb);
                    queue_len += 1;
                }
            }
        }
        let reachable_cells = queue_len;
        let reached_rooms: Vec<u32> = (1..seen.len())
            .filter(|&k| seen[k])
            .map(|k| k as u32)
            .collect();

        // lattice aligned to the start cell
        let lattice_first = [ci % LATTICE_CELLS, cj % LATTICE_CELLS];
        let lattice_dims = [
            (raster.nx - lattice_first[0]).div_ceil(LATTICE_CELLS),
            (raster.ny - lattice_first[1]).div_ceil(LATTICE_CELLS),
        ];
        let mut lattice = Vec::new();
        let mut lattice_map = vec![u32::MAX; lattice_dims[0] * lattice_dims[1]];
        for lj in 0..lattice_dims[1] {
            for li in 0..lattice_dims[0] {
                let c = (lattice_first[1] + lj * LATTICE_CELLS) * raster.nx
                    + lattice_first[0]
                    + li * LATTICE_CELLS;
                if reachable[c] {
                    lattice_map[lj * lattice_dims[0] + li] = lattice.len() as u32;
                    lattice.push(raster.center(c));
                }
            }
        }
        NavGrid {
            raster,
            start_cell,
            free,
            reachable,
            room,
            reachable_cells,
            reached_rooms,
            lattice,
            lattice_map,
            lattice_first,
            lattice_dims,
        }
    }

    /// Side of one occupancy cell (m), [`NAV_CELL_M`].
    pub fn cell_size(&self) -> f64 {
        NAV_CELL_M
    }

    /// Whether a robot centred at `(x, y)` (m) would be clear of all obstacles (cell resolution);
    /// false outside the raster.
    pub fn is_free(&self, x: f64, y: f64) -> bool {
        self.raster.cell_of(x, y).is_some_and(|c| self.free[c])
    }

    /// Whether `(x, y)` (m) lies in a cell reachable from the start pose.
    pub fn is_reachable(&self, x: f64, y: f64) -> bool {
        self.raster.cell_of(x, y).is_some_and(|c| self.reachable[c])
    }

    /// Whether the start pose's cell is free (and so reachable).
    pub fn start_reachable(&self) -> bool {
        self.start_cell.is_some_and(|c| self.reachable[c])
    }

    /// Reachable lattice points (m), row by row (increasing y, then increasing x).
    pub fn lattice(&self) -> &[[f64; 2]] {
        &self.lattice
    }

    /// Index into [`NavGrid::lattice`] of the reachable lattice point nearest to `(x, y)`
    /// (Euclidean, ties to the lower index); `None` if there is none.
    pub fn nearest_lattice_index(&self, x: f64, y: f64) -> Option<usize> {
        if let Some(k) = self.lattice_node_at(x, y) {
            return Some(k);
        }
        let d2 = |p: &[f64; 2]| (p[0] - x).powi(2) + (p[1] - y).powi(2);
        (0..self.lattice.len())
            .min_by(|&a, &b| d2(&self.lattice[a]).total_cmp(&d2(&self.lattice[b])))
    }

    /// Index of the reachable lattice point whose node is the nearest node to `(x, y)`.
    fn lattice_node_at(&self, x: f64, y: f64) -> Option<usize> {
        let (i, j) = self.lattice_node_coords(x, y);
        if i < 0
            || j < 0
            || i as usize >= self.lattice_dims[0]
            || j as usize >= self.lattice_dims[1]
        {
            return None;
        }
        let k = self.lattice_map[j as usize * self.lattice_dims[0] + i as usize];
        (k != u32::MAX).then_some(k as usize)
    }

    /// Node coordinates (column, row) of the lattice node nearest to `(x, y)`.
    fn lattice_node_coords(&self, x: f64, y: f64) -> (i64, i64) {
        let node = |v: f64, axis: usize| {
            let first = self.raster.coord(axis, self.lattice_first[axis]);
            ((v - first) / LATTICE_STEP_M).round() as i64
        };
        (node(x, 0), node(y, 1))
    }

    /// Indices of the reachable lattice points within the x–y box `[x0, x1] × [y0, y1]` (m).
    pub fn lattice_in_box(&self, x0: f64, y0: f64, x1: f64, y1: f64) -> Vec<usize> {
        let (i0, j0) = self.lattice_node_coords(x0, y0);
        let (i1, j1) = self.lattice_node_coords(x1, y1);
        let clamp = |v: i64, n: usize| v.clamp(0, n as i64 - 1) as usize;
        let mut out = Vec::new();
        if self.lattice_dims[0] == 0 || self.lattice_dims[1] == 0 {
            return out;
        }
        for j in clamp(j0, self.lattice_dims[1])..=clamp(j1, self.lattice_dims[1]) {
            for i in clamp(i0, self.lattice_dims[0])..=clamp(i1, self.lattice_dims[0]) {
                let k = self.lattice_map[j * self.lattice_dims[0] + i];
                if k != u32::MAX {
                    let p = self.lattice[k as usize];
                    if p[0] >= x0 && p[0] <= x1 && p[1] >= y0 && p[1] <= y1 {
                        out.push(k as usize);
                    }
                }
            }
        }
        out
    }

    /// Id of the room whose floor polygon contains the centre of the cell at `(x, y)`.
    pub fn room_at(&self, x: f64, y: f64) -> Option<u32> {
        self.raster
            .cell_of(x, y)
            .map(|c| self.room[c])
            .filter(|&r| r != 0)
    }

    /// Rooms that contain at least one reachable cell, sorted.
    pub fn rooms_with_reachable_cells(&self) -> Vec<u32> {
        self.reached_rooms.clone()
    }

    /// Reachable floor area (m²): reachable cells times the cell area.
    pub fn reachable_area_m2(&self) -> f64 {
        self.reachable_cells as f64 * NAV_CELL_M * NAV_CELL_M
    }

    /// Geodesic distances from the nearest of `sources` (m) over reachable cells (multi-source
    /// Dijkstra, 8-connected, diagonal steps √2 cells long, no corner cutting). Sources outside
    /// reachable cells are ignored. Distances are between cell centres.
    pub fn distance_field(&self, sources: &[[f64; 2]]) -> DistanceField {
        let mut dist = vec![f64::INFINITY; self.reachable.len()];
        let mut heap = BinaryHeap::new();
        for s in sources {
            if let Some(c) = self
                .raster
                .cell_of(s[0], s[1])
                .filter(|&c| self.reachable[c])
            {
                if dist[c] > 0.0 {
                    dist[c] = 0.0;
                    heap.push(Reverse((0u64, c)));
                }
            }
        }
        let diag = NAV_CELL_M * std::f64::consts::SQRT_2;
        let deltas = self.raster.deltas();
        let ok = |c: usize| self.reachable[c];
        while let Some(Reverse((bits, c))) = heap.pop() {
            let d = f64::from_bits(bits);
            if d > dist[c] {
                continue;
            }
            // reachable cells never touch the raster border, so neighbours are in range
            for (k, &off) in deltas.iter().enumerate() {
                let nb = c.wrapping_add_signed(off);
                if !ok(nb) {
                    continue;
                }
                let step = if k < 4 {
                    NAV_CELL_M
                } else {
                    let (p, q) = DIAG_PARTS[k - 4];
                    if !(ok(c.wrapping_add_signed(deltas[p]))
                        && ok(c.wrapping_add_signed(deltas[q])))
                    {
                        continue;
                    }
                    diag
                };
                let nd = d + step;
                if nd < dist[nb] {
                    dist[nb] = nd;
                    heap.push(Reverse((nd.to_bits(), nb)));
                }
            }
        }
        DistanceField {
            raster: self.raster,
            dist,
        }
    }

    /// Shortest path from `from` to the nearest of `to` (waypoints in m, see
    /// [`DistanceField::path_to_nearest`]); `None` if unreachable.
    pub fn shortest_path(&self, from: [f64; 2], to: &[[f64; 2]]) -> Option<Vec<[f64; 2]>> {
        self.distance_field(to).path_to_nearest(from[0], from[1])
    }
}

/// Geodesic distances to a set of sources over the reachable cells of a [`NavGrid`].
#[derive(Debug, Clone)]
pub struct DistanceField {
    raster: Raster,
    /// Distance per cell (m), infinite where unreachable.
    dist: Vec<f64>,
}

impl DistanceField {
    /// Distance (m) from the cell containing `(x, y)` to the nearest source; `None` if that cell
    /// is not reachable from any source.
    pub fn at(&self, x: f64, y: f64) -> Option<f64> {
        self.raster
            .cell_of(x, y)
            .map(|c| self.dist[c])
            .filter(|d| d.is_finite())
    }

    /// Waypoints (cell centres, m) of a shortest path from the cell of `(x, y)` to the nearest
    /// source cell, keeping only the first point, the points where the direction changes and
    /// the last point. Its length equals [`DistanceField::at`]. `None` if unreachable.
    pub fn path_to_nearest(&self, x: f64, y: f64) -> Option<Vec<[f64; 2]>> {
        let mut c = self
            .raster
            .cell_of(x, y)
            .filter(|&c| self.dist[c].is_finite())?;
        let mut cells = vec![c];
        let diag = NAV_CELL_M * std::f64::consts::SQRT_2;
        while self.dist[c] > 0.0 {
            // the neighbour through which the shortest path arrived
            let prev = NEIGHBOURS.iter().enumerate().filter_map(|(k, step)| {
                let nb = self
                    .raster
                    .can_move(c, *step, |q| self.dist[q].is_finite())?;
                Some((self.dist[nb] + if k < 4 { NAV_CELL_M } else { diag }, nb))
            });
            let (_, nb) = prev.min_by(|a, b| a.0.total_cmp(&b.0))?;
            if self.dist[nb] >= self.dist[c] {
                return None;
            }
            c = nb;
            cells.push(c);
        }
        let pts: Vec<[f64; 2]> = cells.iter().map(|&c| self.raster.center(c)).collect();
        let mut out = vec![pts[0]];
        for w in pts.windows(3) {
            let d1 = [w[1][0] - w[0][0], w[1][1] - w[0][1]];
            let d2 = [w[2][0] - w[1][0], w[2][1] - w[1][1]];
            if (d1[0] - d2[0]).abs() > 1e-9 || (d1[1] - d2[1]).abs() > 1e-9 {
                out.push(w[1]);
            }
        }
        if pts.len() > 1 {
            out.push(pts[pts.len() - 1]);
        }
        Some(out)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::house::fixtures;

    fn path_len(p: &[[f64; 2]]) -> f64 {
        p.windows(2)
            .map(|w| (w[1][0] - w[0][0]).hypot(w[1][1] - w[0][1]))
            .sum()
    }

    #[test]
    fn single_room_area_and_lattice_match_hand_count() {
        // 4 x 3 m, walls 0.12 thick, robot radius 0.18: free centres are ≥ 0.24 m from the wall
        // lines; centres sit at 2.0 + 0.05 k, so x in 0.25..=3.75 (71), y in 0.25..=2.75 (51)
        let h = fixtures::one_room();
        let g = NavGrid::build(&h);
        assert!(g.start_reachable());
        assert!((g.reachable_area_m2() - 71.0 * 51.0 * 0.0025).abs() < 1e-9);
        // lattice: x in {0.25, ..., 3.75} (15) times y in {0.25, ..., 2.75} (11)
        assert_eq!(g.lattice().len(), 15 * 11);
        assert_eq!(g.lattice()[0], [0.25, 0.25]);
        assert!(g.is_free(0.25, 1.5) && !g.is_free(0.2, 1.5) && !g.is_free(-1.0, 1.5));
        assert_eq!(g.room_at(1.0, 1.0), Some(1));
        assert_eq!(g.room_at(-0.3, 1.0), None);
        assert_eq!(g.rooms_with_reachable_cells(), vec![1]);
        // nearest lattice point to a point outside the free area
        let k = g.nearest_lattice_index(0.0, 0.0);
        assert_eq!(k.map(|k| g.lattice()[k]), Some([0.25, 0.25]));
        let k = g.nearest_lattice_index(1.9, 1.6);
        assert_eq!(k.map(|k| g.lattice()[k]), Some([2.0, 1.5]));
        // straight-line geodesic inside the room
        let f = g.distance_field(&[[0.5, 0.5]]);
        assert!((f.at(3.5, 0.5).unwrap_or(0.0) - 3.0).abs() < 1e-9);
        assert!((f.at(1.0, 1.0).unwrap_or(0.0) - 0.5 * 2f64.sqrt()).abs() < 1e-9);
        assert_eq!(f.at(0.1, 0.5), None);
    }

    #[test]
    fn two_rooms_joined_by_a_door_have_hand_computed_geodesics() {
        let h = fixtures::two_rooms();
        let g = NavGrid::build(&h);
        // per room: 14 full lattice columns of 11 plus the column next to the middle wall,
        // where the two points beside the jambs (y = 1.0, 2.0) are blocked; 3 points in the door
        assert_eq!(g.lattice().len(), 2 * (14 * 11 + 9) + 3);
        assert!(g.is_reachable(6.0, 1.5));
        assert!(g.is_reachable(4.0, 1.2) && !g.is_reachable(4.0, 1.15));
        assert_eq!(g.rooms_with_reachable_cells(), vec![1, 2]);
        // through the door centre: a straight line
        let f = g.distance_field(&[[2.0, 1.5]]);
        assert!((f.at(6.0, 1.5).unwrap_or(0.0) - 4.0).abs() < 1e-9);
        // from (2, 0.5) to (6, 0.5): must cross the door column x = 4 at y ≥ 1.2; the octile
        // distance via (4, 1.2) is 2 (0.7 √2 + 1.3) and a free path realises it
        let f = g.distance_field(&[[2.0, 0.5]]);
        let want = 2.0 * (0.7 * 2f64.sqrt() + 1.3);
        let got = f.at(6.0, 0.5).unwrap_or(0.0);
        assert!((got - want).abs() < 1e-9, "{got} vs {want}");
        let path = f.path_to_nearest(6.0, 0.5).unwrap_or_default();
        assert_eq!(path.first(), Some(&[6.0, 0.5]));
        assert_eq!(path.last(), Some(&[2.0, 0.5]));
        assert!((path_len(&path) - want).abs() < 1e-9);
        assert!(path.iter().all(|p| g.is_reachable(p[0], p[1])));
        // shortest_path is the same thing from the other end
        let back = g
            .shortest_path([2.0, 0.5], &[[6.0, 0.5]])
            .unwrap_or_default();
        assert!((path_len(&back) - want).abs() < 1e-9);
        // an unreachable source gives no distances
        assert_eq!(g.distance_field(&[[4.0, 0.5]]).at(2.0, 0.5), None);
    }

    #[test]
    fn closing_the_door_disconnects_the_rooms() {
        let mut h = fixtures::two_rooms();
        let leaf = fixtures::boxed([4.0, 1.5, 1.0], [0.02, 0.5, 1.0]);
        h.doors[0].parts.push(leaf);
        let g = NavGrid::build(&h);
        assert_eq!(g.rooms_with_reachable_cells(), vec![1]);
        assert!(!g.is_reachable(6.0, 1.5));
        assert_eq!(g.distance_field(&[[2.0, 1.5]]).at(6.0, 1.5), None);
    }

    #[test]
    fn high_or_non_colliding_parts_do_not_block() {
        let mut h = fixtures::one_room();
        let mut shelf = fixtures::boxed([2.0, 1.5, 1.5], [0.5, 0.5, 0.1]);
        h.objects
            .push(fixtures::object("obj_0000", "Painting", vec![shelf]));
        shelf.pos[2] = 0.5;
        shelf.collide = false;
        h.objects
            .push(fixtures::object("obj_0001", "Painting", vec![shelf]));
        let g = NavGrid::build(&h);
        assert!((g.reachable_area_m2() - 71.0 * 51.0 * 0.0025).abs() < 1e-9);
        // a low colliding box blocks its footprint inflated by the radius
        let mut h = fixtures::one_room();
        let table = fixtures::boxed([1.0, 1.5, 0.3], [0.2, 0.2, 0.3]);
        h.objects
            .push(fixtures::object("obj_0000", "Table", vec![table]));
        let g = NavGrid::build(&h);
        assert!(!g.is_free(1.0, 1.5) && !g.is_free(1.35, 1.5) && g.is_free(1.4, 1.5));
    }

    #[test]
    #[ignore = "timing figure, printed; run in release mode"]
    fn bench_ten_room_grid() {
        let lib = crate::house::AssetLibrary::builtin();
        let c = crate::house::HouseConfig {
            rooms_min: 10,
            rooms_max: 10,
            ..Default::default()
        };
        let houses: Vec<HouseSpec> = (0..10)
            .filter_map(|s| crate::house::generate("b", s, &c, lib).ok())
            .collect();
        let t = std::time::Instant::now();
        let mut cells = 0.0;
        for h in &houses {
            cells += NavGrid::build(h).reachable_area_m2();
        }
        let ms = t.elapsed().as_secs_f64() * 1000.0 / houses.len() as f64;
        println!(
            "10-room nav grid: {ms:.2} ms per house ({:.0} m² reachable on average)",
            cells / houses.len() as f64
        );
        let t = std::time::Instant::now();
        for h in &houses {
            let g = NavGrid::build(h);
            let f = g.distance_field(&[[h.start_pose.x, h.start_pose.y]]);
            assert!(f.at(h.start_pose.x, h.start_pose.y) == Some(0.0));
        }
        let ms = t.elapsed().as_secs_f64() * 1000.0 / houses.len() as f64;
        println!("10-room nav grid + one distance field: {ms:.2} ms per house");
    }
}
