//! Small numerical kit on the probability simplex shared by the estimators: the exact Euclidean
//! projection onto the truncated simplex `{w : w_i ≥ lb, Σ w_i = 1}`, Dirichlet sampling, and the
//! numerically stable logistic functions of the Bradley–Terry likelihood.

use rand::Rng;

use super::PrefsError;

/// Tolerance on `Σ w = 1` used by [`on_truncated_simplex`].
pub const SUM_TOL: f64 = 1e-9;

/// Checks that a per-component lower bound admits a point: `0 ≤ lb` and `k·lb ≤ 1`.
///
/// # Errors
/// [`PrefsError::InvalidConfig`] otherwise.
pub fn check_lower_bound(lb: f64, k: usize) -> Result<(), PrefsError> {
    if !(lb.is_finite() && lb >= 0.0 && lb * k as f64 <= 1.0 + 1e-12) {
        return Err(PrefsError::InvalidConfig {
            field: "lower_bound",
            value: lb,
            reason: "needs 0 <= lower_bound <= 1/K",
        });
    }
    Ok(())
}

/// Euclidean projection of `v` onto `{w : w_i ≥ lb, Σ w_i = 1}`.
///
/// Shifts by `lb` and projects onto the simplex of radius `1 − k·lb` with the sort-based method
/// (Held, Wolfe & Crowder 1974; Duchi et al. 2008): `w_i = lb + max(v_i − lb − θ, 0)`, with the
/// threshold `θ` chosen so the entries sum to 1. The result satisfies `w_i ≥ lb` exactly.
///
/// # Panics
/// If `v` is empty or contains NaN, or if `lb` fails [`check_lower_bound`] (programmer errors:
/// the estimators validate first).
pub fn project_truncated(v: &[f64], lb: f64) -> Vec<f64> {
    let k = v.len();
    assert!(k > 0, "cannot project an empty vector");
    assert!(v.iter().all(|x| !x.is_nan()), "cannot project NaN");
    assert!(check_lower_bound(lb, k).is_ok(), "invalid lower bound {lb}");
    let radius = 1.0 - k as f64 * lb;
    if radius <= 0.0 {
        // lb = 1/k: the set is the single point 1/k
        return vec![1.0 / k as f64; k];
    }
    let u: Vec<f64> = v.iter().map(|x| x - lb).collect();
    let mut sorted = u.clone();
    sorted.sort_by(|a, b| b.total_cmp(a));
    // largest ρ with sorted[ρ] − (Σ_{i≤ρ} sorted[i] − radius)/(ρ+1) > 0
    let mut cumsum = 0.0;
    let mut theta = 0.0;
    for (j, &s) in sorted.iter().enumerate() {
        cumsum += s;
        let t = (cumsum - radius) / (j + 1) as f64;
        if s - t > 0.0 {
            theta = t;
        }
    }
    let mut w: Vec<f64> = u.iter().map(|x| lb + (x - theta).max(0.0)).collect();
    // remove the rounding residue from the largest entry, which stays above lb
    let residue: f64 = w.iter().sum::<f64>() - 1.0;
    let top = argmax(&w);
    w[top] = (w[top] - residue).max(lb);
    w
}

/// True if `w` lies on the truncated simplex: every entry finite and `≥ lb`, sum within
/// [`SUM_TOL`] of 1.
pub fn on_truncated_simplex(w: &[f64], lb: f64) -> bool {
    w.iter().all(|x| x.is_finite() && *x >= lb) && (w.iter().sum::<f64>() - 1.0).abs() <= SUM_TOL
}

pub use crate::stats::dirichlet;

/// A Dirichlet(1, …, 1) sample: uniform on the `k`-simplex.
pub fn uniform<R: Rng + ?Sized>(k: usize, rng: &mut R) -> Vec<f64> {
    dirichlet(&vec![1.0; k], rng)
}

/// Dot product.
pub fn dot(a: &[f64], b: &[f64]) -> f64 {
    a.iter().zip(b).map(|(x, y)| x * y).sum()
}

/// The logistic function `σ(x) = 1 / (1 + e^{−x})`, stable for large `|x|`.
pub fn sigmoid(x: f64) -> f64 {
    if x >= 0.0 {
        1.0 / (1.0 + (-x).exp())
    } else {
        let e = x.exp();
        e / (1.0 + e)
    }
}

/// `ln σ(x)`, stable for large `|x|`.
pub fn log_sigmoid(x: f64) -> f64 {
    if x >= 0.0 {
        -(-x).exp().ln_1p()
    } else {
        x - x.exp().ln_1p()
    }
}

/// `max_i |a_i − b_i|`, the stopping measure of the iterative solvers.
pub fn max_abs_diff(a: &[f64], b: &[f64]) -> f64 {
    a.iter()
        .zip(b)
        .map(|(x, y)| (x - y).abs())
        .fold(0.0, f64::max)
}

/// Index of the largest entry (the first on ties).
pub fn argmax(v: &[f64]) -> usize {
    let mut best = 0;
    for (i, &x) in v.iter().enumerate() {
        if x > v[best] {
            best = i;
        }
    }
    best
}

/// Index of the largest entry if it is unique (no other entry within `1e-9` of it).
pub fn unique_argmax(v: &[f64]) -> Option<usize> {
    let best = argmax(v);
    let ties = v.iter().filter(|&&x| (x - v[best]).abs() <= 1e-9).count();
    (ties == 1).then_some(best)
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;
    use rand::SeedableRng;

    #[test]
    fn projection_of_known_points() {
        // already feasible: unchanged
        let w = project_truncated(&[0.5, 0.3, 0.2], 0.05);
        for (a, b) in w.iter().zip([0.5, 0.3, 0.2]) {
            assert!((a - b).abs() < 1e-12);
        }
        // a far point along e_0 goes to the vertex of the truncated simplex
        let w = project_truncated(&[10.0, 0.0, 0.0, 0.0, 0.0], 0.05);
        assert!((w[0] - 0.8).abs() < 1e-12);
        assert!(w[1..].iter().all(|&x| (x - 0.05).abs() < 1e-12));
        // equal shift removed evenly
        let w = project_truncated(&[1.0, 1.0], 0.0);
        assert_eq!(w, vec![0.5, 0.5]);
        // K·lb = 1 leaves one point
        let w = project_truncated(&[3.0, -2.0, 7.0, 0.0], 0.25);
        assert!(w.iter().all(|&x| (x - 0.25).abs() < 1e-12));
    }

    #[test]
    fn lower_bound_is_validated() {
        assert!(check_lower_bound(0.05, 5).is_ok());
        assert!(check_lower_bound(0.2, 5).is_ok());
        assert!(check_lower_bound(0.21, 5).is_err());
        assert!(check_lower_bound(-0.01, 5).is_err());
        assert!(check_lower_bound(f64::NAN, 5).is_err());
    }

    #[test]
    fn logistic_functions_are_stable() {
        assert!((sigmoid(0.0) - 0.5).abs() < 1e-15);
        assert!((sigmoid(800.0) - 1.0).abs() < 1e-15);
        assert!(sigmoid(-800.0) >= 0.0);
        assert!((log_sigmoid(-800.0) + 800.0).abs() < 1e-9);
        assert!(log_sigmoid(800.0).abs() < 1e-15);
        for x in [-3.0, -0.5, 0.7, 4.0] {
            assert!((log_sigmoid(x) - sigmoid(x).ln()).abs() < 1e-12);
        }
    }

    #[test]
    fn unique_argmax_fails_on_ties() {
        assert_eq!(unique_argmax(&[0.1, 0.7, 0.2]), Some(1));
        assert_eq!(unique_argmax(&[0.4, 0.4, 0.2]), None);
    }

    #[test]
    fn dirichlet_samples_are_on_the_simplex_and_seeded() {
        let mut a = rand_chacha::ChaCha8Rng::seed_from_u64(3);
        let mut b = rand_chacha::ChaCha8Rng::seed_from_u64(3);
        let mut mean = [0.0; 4];
        for _ in 0..4000 {
            let w = dirichlet(&[4.0, 1.0, 1.0, 1.0], &mut a);
            assert_eq!(w, dirichlet(&[4.0, 1.0, 1.0, 1.0], &mut b));
            assert!(on_truncated_simplex(&w, 0.0));
            mean.iter_mut().zip(&w).for_each(|(m, x)| *m += x / 4000.0);
        }
        // E[w_0] = 4 / 7
        assert!((mean[0] - 4.0 / 7.0).abs() < 0.02, "{mean:?}");
    }

    proptest! {
        #![proptest_config(ProptestConfig::with_cases(512))]
        #[test]
        fn projection_lands_on_the_truncated_simplex(
            v in prop::collection::vec(-1e3f64..1e3, 1..9),
            frac in 0.0f64..=1.0,
        ) {
            let lb = frac / v.len() as f64;
            let w = project_truncated(&v, lb);
            prop_assert!(on_truncated_simplex(&w, lb), "{w:?} lb {lb}");
        }

        #[test]
        fn projection_is_the_nearest_feasible_point(
            v in prop::collection::vec(-5f64..5.0, 2..7),
            seed in any::<u64>(),
        ) {
            // no Dirichlet point of the truncated simplex is closer to v than its projection
            let lb = 0.05 / v.len() as f64;
            let p = project_truncated(&v, lb);
            let d = |w: &[f64]| w.iter().zip(&v).map(|(a, b)| (a - b).powi(2)).sum::<f64>();
            let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(seed);
            for _ in 0..50 {
                let u = uniform(v.len(), &mut rng);
                let scale = 1.0 - lb * v.len() as f64;
                let q: Vec<f64> = u.iter().map(|x| lb + scale * x).collect();
                prop_assert!(d(&p) <= d(&q) + 1e-9);
            }
        }
    }
}
