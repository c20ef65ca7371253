//! Sampling and summary statistics shared across modules: the Dirichlet sampler, means with
//! percentile-bootstrap intervals (one resampling scheme and one quantile rule for Table 1 and
//! Table 3), and average precision (the encoder's report and the trainer's goal heads).

use rand::Rng;
use rand_distr::{Distribution, Gamma};
use serde::{Deserialize, Serialize};

/// A Dirichlet(α) sample, by normalising independent Gamma(α_i, 1) draws (each at least
/// 10⁻³⁰⁰, so every entry is positive).
///
/// # Panics
/// If an `α_i` is not positive and finite (programmer error).
pub fn dirichlet<R: Rng + ?Sized>(alpha: &[f64], rng: &mut R) -> Vec<f64> {
    let mut g: Vec<f64> = alpha
        .iter()
        .map(|&a| {
            let d = Gamma::new(a, 1.0).expect("positive, finite concentration");
            d.sample(rng).max(1e-300)
        })
        .collect();
    let s: f64 = g.iter().sum();
    g.iter_mut().for_each(|x| *x /= s);
    g
}

/// A mean with its confidence interval.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Estimate {
    /// Mean of the values.
    pub mean: f64,
    /// Lower end of the bootstrap interval.
    pub ci_low: f64,
    /// Upper end of the bootstrap interval.
    pub ci_high: f64,
}

impl Estimate {
    /// The estimate with `f` applied to the mean and both ends.
    pub fn map(self, f: impl Fn(f64) -> f64) -> Estimate {
        Estimate {
            mean: f(self.mean),
            ci_low: f(self.ci_low),
            ci_high: f(self.ci_high),
        }
    }
}

/// Linear-interpolation quantile (type 7) of sorted, non-empty values.
fn quantile(sorted: &[f64], q: f64) -> f64 {
    let pos = q * (sorted.len() - 1) as f64;
    let lo = pos.floor() as usize;
    let hi = pos.ceil() as usize;
    sorted[lo] + (sorted[hi] - sorted[lo]) * (pos - lo as f64)
}

/// The mean of `values` (NaN when there are none).
pub fn mean(values: impl Iterator<Item = f64>) -> f64 {
    let (sum, n) = values.fold((0.0, 0usize), |(s, n), v| (s + v, n + 1));
    sum / n as f64
}

/// Means and `confidence` percentile-bootstrap intervals (type-7 quantiles of `resamples`
/// resampled means) of several columns of the same units (`columns[c][unit]`, all of one
/// length), resampling the units jointly: each resample draws the unit indices once, for every
/// column. With no units every number is NaN; with no resamples the interval is the mean.
pub fn bootstrap<R: Rng + ?Sized>(
    columns: &[Vec<f64>],
    resamples: usize,
    confidence: f64,
    rng: &mut R,
) -> Vec<Estimate> {
    let n = columns.first().map_or(0, Vec::len);
    let point = |col: &Vec<f64>| {
        let m = mean(col.iter().copied());
        Estimate {
            mean: m,
            ci_low: m,
            ci_high: m,
        }
    };
    if n == 0 || resamples == 0 {
        return columns.iter().map(point).collect();
    }
    let mut means = vec![Vec::with_capacity(resamples); columns.len()];
    let mut picks = vec![0usize; n];
    for _ in 0..resamples {
        for p in picks.iter_mut() {
            *p = rng.random_range(0..n);
        }
        for (c, col) in columns.iter().enumerate() {
            means[c].push(mean(picks.iter().map(|&i| col[i])));
        }
    }
    let alpha = 1.0 - confidence;
    columns
        .iter()
        .zip(means.iter_mut())
        .map(|(col, m)| {
            m.sort_by(f64::total_cmp);
            Estimate {
                ci_low: quantile(m, alpha / 2.0),
                ci_high: quantile(m, 1.0 - alpha / 2.0),
                ..point(col)
            }
        })
        .collect()
}

/// Average precision of `scores` against binary `labels` (the mean, over the positives, of
/// the precision among the frames scored at least as high; ties broken towards the lower
/// index, i.e. stably). `None` without a positive.
pub fn average_precision(scores: &[f64], labels: &[bool]) -> Option<f64> {
    assert_eq!(scores.len(), labels.len(), "one label per score");
    let positives = labels.iter().filter(|&&l| l).count();
    if positives == 0 {
        return None;
    }
    let mut order: Vec<usize> = (0..scores.len()).collect();
    order.sort_by(|&a, &b| scores[b].total_cmp(&scores[a]));
    let (mut hits, mut sum) = (0usize, 0.0);
    for (rank, &i) in order.iter().enumerate() {
        if labels[i] {
            hits += 1;
            sum += hits as f64 / (rank + 1) as f64;
        }
    }
    Some(sum / positives as f64)
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::SeedableRng;
    use rand_chacha::ChaCha8Rng;

    #[test]
    fn quantile_interpolates_linearly() {
        let v = [0.0, 1.0, 2.0, 3.0, 4.0];
        assert_eq!(quantile(&v, 0.0), 0.0);
        assert_eq!(quantile(&v, 0.5), 2.0);
        assert_eq!(quantile(&v, 0.125), 0.5);
        assert_eq!(quantile(&v, 1.0), 4.0);
    }

    #[test]
    fn bootstrap_intervals_cover_the_mean_and_resample_columns_jointly() {
        let mut rng = ChaCha8Rng::seed_from_u64(1);
        let x: Vec<f64> = (0..40).map(|i| f64::from(i % 2)).collect();
        let e = bootstrap(&[x.clone(), x], 2000, 0.95, &mut rng);
        assert_eq!(e[0].mean, 0.5);
        assert!(e[0].ci_low < 0.5 && 0.5 < e[0].ci_high, "{e:?}");
        assert!(e[0].ci_low > 0.25 && e[0].ci_high < 0.75, "{e:?}");
        // the same units in every resample: equal columns get equal intervals
        assert_eq!(e[0], e[1]);
        let one = bootstrap(&[vec![0.7]], 100, 0.95, &mut rng);
        assert_eq!((one[0].ci_low, one[0].ci_high), (0.7, 0.7));
        let none = bootstrap(&[vec![]], 100, 0.95, &mut rng);
        assert!(none[0].mean.is_nan() && none[0].ci_low.is_nan());
        let mean_only = bootstrap(&[vec![1.0, 3.0]], 0, 0.95, &mut rng);
        assert_eq!(mean_only[0].ci_high, 2.0);
    }
}
