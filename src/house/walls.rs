//! Stage 3: wall segments from the floorplan. A wall runs wherever two neighbouring cells
//! belong to different rooms (or one is outside); collinear unit edges between the same pair of
//! rooms are merged. Interior walls appear once. `rooms[0]` is the room below (for walls along
//! x) or left (walls along y) of the centre line, `rooms[1]` the one above or right; `a` has
//! the lower coordinate. Order: walls along x by (y, x), then walls along y by (x, y); ids
//! `wall_000`, ...

use super::floorplan::Floorplan;
use super::spec::Wall;

/// The walls of a floorplan with cells of `cell_m` metres.
pub fn build_walls(plan: &Floorplan, cell_m: f64) -> Vec<Wall> {
    let mut walls = Vec::new();
    let id = |v: u32| (v != 0).then_some(v);
    let mut push = |a: [i64; 2], b: [i64; 2], pair: (u32, u32)| {
        walls.push(Wall {
            id: format!("wall_{:03}", walls.len()),
            a: [a[0] as f64 * cell_m, a[1] as f64 * cell_m],
            b: [b[0] as f64 * cell_m, b[1] as f64 * cell_m],
            rooms: [id(pair.0), id(pair.1)],
            openings: Vec::new(),
        });
    };
    let (nx, ny) = (plan.nx as i64, plan.ny as i64);
    // along x at y = j, between cell rows j - 1 and j
    for j in 0..=ny {
        let mut run: Option<(i64, (u32, u32))> = None;
        for i in 0..=nx {
            let pair = (plan.at(i, j - 1), plan.at(i, j));
            let edge = (i < nx && pair.0 != pair.1).then_some(pair);
            if run.map(|r| r.1) != edge {
                if let Some((start, p)) = run {
                    push([start, j], [i, j], p);
                }
                run = edge.map(|p| (i, p));
            }
        }
    }
    // along y at x = i, between cell columns i - 1 and i
    for i in 0..=nx {
        let mut run: Option<(i64, (u32, u32))> = None;
        for j in 0..=ny {
            let pair = (plan.at(i - 1, j), plan.at(i, j));
            let edge = (j < ny && pair.0 != pair.1).then_some(pair);
            if run.map(|r| r.1) != edge {
                if let Some((start, p)) = run {
                    push([i, start], [i, j], p);
                }
                run = edge.map(|p| (j, p));
            }
        }
    }
    walls
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A wall as (a, b, rooms).
    type Seg = ([f64; 2], [f64; 2], [Option<u32>; 2]);

    #[test]
    fn two_rooms_and_an_l_give_the_hand_listed_walls() {
        // 3 x 2 cells of 2 m: room 1 = (0,0), (1,0), (0,1); room 2 = (2,0), (1,1), (2,1)
        let plan = Floorplan {
            nx: 3,
            ny: 2,
            cells: vec![1, 1, 2, 1, 2, 2],
        };
        let w = build_walls(&plan, 2.0);
        let got: Vec<Seg> = w.iter().map(|w| (w.a, w.b, w.rooms)).collect();
        let want = vec![
            ([0.0, 0.0], [4.0, 0.0], [None, Some(1)]),
            ([4.0, 0.0], [6.0, 0.0], [None, Some(2)]),
            ([2.0, 2.0], [4.0, 2.0], [Some(1), Some(2)]),
            ([0.0, 4.0], [2.0, 4.0], [Some(1), None]),
            ([2.0, 4.0], [6.0, 4.0], [Some(2), None]),
            ([0.0, 0.0], [0.0, 4.0], [None, Some(1)]),
            ([2.0, 2.0], [2.0, 4.0], [Some(1), Some(2)]),
            ([4.0, 0.0], [4.0, 2.0], [Some(1), Some(2)]),
            ([6.0, 0.0], [6.0, 4.0], [Some(2), None]),
        ];
        assert_eq!(got, want);
        assert_eq!(w[8].id, "wall_008");
    }
}
