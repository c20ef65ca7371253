//! The polytope sampler of group comparison: the feasible set `Δ ∩ {constraints}` of the
//! answers so far, tracked by a pool of points uniform in it (Dirichlet(1) draws filtered by
//! the constraints, replenished by hit-and-run walks). The hyperplanes that split it into the
//! two groups of a query are chosen in [`super`] ([`FeasibleSet::select`]).

use rand::Rng;
use rand_distr::{Distribution, StandardNormal};
use serde::{Deserialize, Serialize};

use crate::prefs::simplex::{dot, on_truncated_simplex, uniform};

/// A linear constraint `normal·w ≥ offset`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Constraint {
    /// The normal.
    pub normal: Vec<f64>,
    /// The offset.
    pub offset: f64,
}

impl Constraint {
    /// True if `w` satisfies it.
    pub fn satisfied(&self, w: &[f64]) -> bool {
        dot(&self.normal, w) >= self.offset
    }
}

/// The feasible set `Δ ∩ {constraints}`, tracked by a pool of points spread uniformly in it.
#[derive(Debug, Clone)]
pub struct FeasibleSet {
    k: usize,
    constraints: Vec<Constraint>,
    pool: Vec<Vec<f64>>,
    target: usize,
}

/// Fresh Dirichlet draws tried when a new constraint removes the whole pool.
const RESCUE_DRAWS: usize = 20_000;
/// Hit-and-run steps per replenished pool point.
const HIT_AND_RUN_STEPS: usize = 4;

impl FeasibleSet {
    /// The whole simplex, tracked by `pool_size` Dirichlet(1) points.
    pub fn new<R: Rng + ?Sized>(k: usize, pool_size: usize, rng: &mut R) -> Self {
        FeasibleSet {
            k,
            constraints: Vec::new(),
            pool: (0..pool_size.max(1)).map(|_| uniform(k, rng)).collect(),
            target: pool_size.max(1),
        }
    }

    /// The dimension `k` of the simplex the set lies in.
    pub fn dim(&self) -> usize {
        self.k
    }

    /// The accumulated constraints.
    pub fn constraints(&self) -> &[Constraint] {
        &self.constraints
    }

    /// The current pool (every point satisfies [`FeasibleSet::contains`]).
    pub fn pool(&self) -> &[Vec<f64>] {
        &self.pool
    }

    /// True if `w` is on the simplex and satisfies every constraint.
    pub fn contains(&self, w: &[f64]) -> bool {
        w.len() == self.k
            && on_truncated_simplex(w, 0.0)
            && self.constraints.iter().all(|c| c.satisfied(w))
    }

    /// Adds a constraint and replenishes the pool. If no pool point and none of
    /// `RESCUE_DRAWS` fresh Dirichlet draws satisfies all constraints, the set is taken to be
    /// empty: the constraint is not added and `false` is returned.
    pub fn try_add<R: Rng + ?Sized>(&mut self, c: Constraint, rng: &mut R) -> bool {
        let mut kept: Vec<Vec<f64>> = self
            .pool
            .iter()
            .filter(|w| c.satisfied(w))
            .cloned()
            .collect();
        if kept.is_empty() {
            kept = (0..RESCUE_DRAWS)
                .map(|_| uniform(self.k, rng))
                .filter(|w| c.satisfied(w) && self.contains(w))
                .collect();
            if kept.is_empty() {
                return false;
            }
        }
        self.constraints.push(c);
        self.pool = kept;
        self.replenish(rng);
        true
    }

    /// Tops the pool up to its target size by hit-and-run walks from random pool points.
    fn replenish<R: Rng + ?Sized>(&mut self, rng: &mut R) {
        while self.pool.len() < self.target {
            let start = rng.random_range(0..self.pool.len());
            let mut w = self.pool[start].clone();
            for _ in 0..HIT_AND_RUN_STEPS {
                if let Some(next) = self.hit_and_run_step(&w, rng) {
                    w = next;
                }
            }
            self.pool.push(w);
        }
    }

    /// One hit-and-run move inside the set: a random direction in the plane `Σ w = 1`, the
    /// feasible segment along it, a uniform point on the segment. `None` if rounding put the
    /// point outside (the walk then stays where it is).
    fn hit_and_run_step<R: Rng + ?Sized>(&self, w: &[f64], rng: &mut R) -> Option<Vec<f64>> {
        let mut d: Vec<f64> = (0..self.k).map(|_| StandardNormal.sample(rng)).collect();
        let mean = d.iter().sum::<f64>() / self.k as f64;
        d.iter_mut().for_each(|x| *x -= mean);
        let (mut lo, mut hi) = (f64::NEG_INFINITY, f64::INFINITY);
        let mut bound = |slope: f64, slack: f64| {
            // slope·t ≥ −slack
            if slope > 0.0 {
                lo = lo.max(-slack / slope);
            } else if slope < 0.0 {
                hi = hi.min(-slack / slope);
            }
        };
        for (wi, di) in w.iter().zip(&d) {
            bound(*di, *wi);
        }
        for c in &self.constraints {
            bound(dot(&c.normal, &d), dot(&c.normal, w) - c.offset);
        }
        if !(lo.is_finite() && hi.is_finite() && hi > lo) {
            return None;
        }
        let t = rng.random_range(lo..hi);
        let mut next: Vec<f64> = w
            .iter()
            .zip(&d)
            .map(|(x, y)| (x + t * y).max(0.0))
            .collect();
        let s: f64 = next.iter().sum();
        next.iter_mut().for_each(|x| *x /= s);
        self.contains(&next).then_some(next)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::SeedableRng;
    use rand_chacha::ChaCha8Rng;

    #[test]
    fn the_pool_stays_inside_and_a_contradiction_is_refused() {
        let mut rng = ChaCha8Rng::seed_from_u64(3);
        let mut set = FeasibleSet::new(3, 500, &mut rng);
        assert_eq!((set.dim(), set.pool().len()), (3, 500));
        // w0 ≥ 0.5 holds on a quarter of the simplex: the pool is refilled inside it
        let half = Constraint {
            normal: vec![1.0, 0.0, 0.0],
            offset: 0.5,
        };
        assert!(set.try_add(half.clone(), &mut rng));
        assert_eq!(set.pool().len(), 500);
        assert!(set.pool().iter().all(|w| set.contains(w) && w[0] >= 0.5));
        // hit-and-run spreads the refill over the region, not onto the few survivors
        let mut firsts: Vec<u64> = set.pool().iter().map(|w| w[0].to_bits()).collect();
        firsts.sort_unstable();
        firsts.dedup();
        assert!(firsts.len() > 400, "{} distinct points", firsts.len());
        // w0 ≤ 0.2 contradicts it: refused, nothing changes
        let low = Constraint {
            normal: vec![-1.0, 0.0, 0.0],
            offset: -0.2,
        };
        assert!(!set.try_add(low, &mut rng));
        assert_eq!(set.constraints(), &[half]);
        assert!(!set.contains(&[0.1, 0.45, 0.45]));
        assert!(set.contains(&[0.6, 0.2, 0.2]));
    }
}
