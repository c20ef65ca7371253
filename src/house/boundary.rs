//! Stage 1: the interior boundary (house outline) as a grid of cells, ProcTHOR's
//! `interior_boundaries.py`: a rectangle whose sides grow with √rooms, with corner rectangles
//! cut away ("chops") to give L-, T- and U-like outlines. Cells are scaled to metres later.

use rand::Rng;
use rand_distr::{Beta, Distribution};

use super::spec::LayoutFamily;

/// The house outline on the cell grid.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Boundary {
    /// Columns (x).
    pub nx: usize,
    /// Rows (y).
    pub ny: usize,
    /// Whether each cell (row-major, `j * nx + i`) is inside the house.
    pub inside: Vec<bool>,
}

impl Boundary {
    /// Number of inside cells.
    pub fn count(&self) -> usize {
        self.inside.iter().filter(|&&c| c).count()
    }
}

/// Whether the marked cells form one 4-connected component (false for none).
pub fn connected4(nx: usize, ny: usize, cells: &[bool]) -> bool {
    let total = cells.iter().filter(|&&c| c).count();
    let Some(first) = cells.iter().position(|&c| c) else {
        return false;
    };
    let mut seen = vec![false; cells.len()];
    let mut stack = vec![first];
    seen[first] = true;
    let mut n = 0;
    while let Some(c) = stack.pop() {
        n += 1;
        let (i, j) = (c % nx, c / nx);
        let nbs = [
            (i > 0).then(|| c - 1),
            (i + 1 < nx).then(|| c + 1),
            (j > 0).then(|| c - nx),
            (j + 1 < ny).then(|| c + nx),
        ];
        for nb in nbs.into_iter().flatten() {
            if cells[nb] && !seen[nb] {
                seen[nb] = true;
                stack.push(nb);
            }
        }
    }
    n == total
}

/// Side length range in cells for `n` rooms (ProcTHOR: `[max(2, ⌊3√n − 1⌋), ⌊3√n + 1⌋]`;
/// RoboTHOR-like: `[max(2, ⌊2.5√n − 1⌋), ⌊2.5√n + 0.5⌋]`).
pub fn side_range(n: usize, layout: LayoutFamily) -> [usize; 2] {
    let r = (n as f64).sqrt();
    let (k, up) = match layout {
        LayoutFamily::Procthor => (3.0, 1.0),
        LayoutFamily::RobothorLike => (2.5, 0.5),
    };
    let lo = ((k * r - 1.0).floor() as usize).max(2);
    [lo, ((k * r + up).floor() as usize).max(lo)]
}

/// Draws the outline for `n_rooms` rooms, with fixed dimensions when the room spec has them.
/// Chops that would disconnect the outline or leave fewer than two cells per room are skipped.
pub fn sample_boundary(
    n_rooms: usize,
    layout: LayoutFamily,
    dims: Option<[[usize; 2]; 2]>,
    rng: &mut impl Rng,
) -> Boundary {
    let range = side_range(n_rooms, layout);
    let [rx, ry] = dims.unwrap_or([range, range]);
    let nx = rng.random_range(rx[0]..=rx[1]);
    let ny = rng.random_range(ry[0]..=ry[1]);
    let mut inside = vec![true; nx * ny];
    // number of chops: round(k · Beta(n / 2, 6)), k = 10 (ProcTHOR) or 5 (denser apartments)
    let scale = match layout {
        LayoutFamily::Procthor => 10.0,
        LayoutFamily::RobothorLike => 5.0,
    };
    let chops = Beta::new(0.5 * n_rooms as f64, 6.0).map_or(0.0, |b| b.sample(rng)) * scale;
    for _ in 0..chops.round() as usize {
        let xc = rng.random_range(1..=2.min(nx - 1));
        let zc = rng.random_range(1..=3.min(ny - 1).min(6 / xc));
        let corner = rng.random_range(0..4);
        let mut next = inside.clone();
        for j in 0..zc {
            for i in 0..xc {
                let (ci, cj) = match corner {
                    0 => (i, j),
                    1 => (nx - 1 - i, j),
                    2 => (i, ny - 1 - j),
                    _ => (nx - 1 - i, ny - 1 - j),
                };
                next[cj * nx + ci] = false;
            }
        }
        let left = next.iter().filter(|&&c| c).count();
        if left >= 2 * n_rooms.max(1) && connected4(nx, ny, &next) {
            inside = next;
        }
    }
    Boundary { nx, ny, inside }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::SeedableRng;
    use rand_chacha::ChaCha8Rng;

    #[test]
    fn side_ranges_follow_the_procthor_formula() {
        assert_eq!(side_range(1, LayoutFamily::Procthor), [2, 4]);
        assert_eq!(side_range(4, LayoutFamily::Procthor), [5, 7]);
        assert_eq!(side_range(10, LayoutFamily::Procthor), [8, 10]);
        assert_eq!(side_range(2, LayoutFamily::RobothorLike), [2, 4]);
        assert_eq!(side_range(5, LayoutFamily::RobothorLike), [4, 6]);
    }

    #[test]
    fn outlines_are_connected_big_enough_and_often_chopped() {
        let mut chopped = 0;
        for seed in 0..300u64 {
            let mut rng = ChaCha8Rng::seed_from_u64(seed);
            let n = 1 + (seed % 10) as usize;
            let b = sample_boundary(n, LayoutFamily::Procthor, None, &mut rng);
            let [lo, hi] = side_range(n, LayoutFamily::Procthor);
            assert!((lo..=hi).contains(&b.nx) && (lo..=hi).contains(&b.ny));
            assert!(connected4(b.nx, b.ny, &b.inside));
            assert!(b.count() >= (2 * n).min(b.nx * b.ny));
            if b.count() < b.nx * b.ny {
                chopped += 1;
            }
        }
        assert!(chopped > 50, "{chopped}");
        let mut rng = ChaCha8Rng::seed_from_u64(3);
        let b = sample_boundary(
            8,
            LayoutFamily::Procthor,
            Some([[13, 16], [5, 8]]),
            &mut rng,
        );
        assert!((13..=16).contains(&b.nx) && (5..=8).contains(&b.ny));
    }

    #[test]
    fn connectivity_test_sees_a_split_grid() {
        // 3 x 2 grid with the middle column removed
        let cells = [true, false, true, true, false, true];
        assert!(!connected4(3, 2, &cells));
        assert!(connected4(3, 2, &[true, true, true, false, false, true]));
        assert!(!connected4(3, 2, &[false; 6]));
    }
}
