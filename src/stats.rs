//! Sampling and summary statistics shared across modules: the Dirichlet sampler, means (and
//! ratios of means) with percentile-bootstrap intervals (one resampling scheme and one quantile
//! rule for Table 1 and Table 3), and average precision (the encoder's report and the trainer's goal heads).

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

/// What [`bootstrap_statistics`] estimates from the resampled units.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Statistic {
    /// The mean of one column.
    Mean(usize),
    /// The ratio of two columns' means (numerator, denominator), which is the ratio of their
    /// sums over the units: a ratio of means, not a mean of per-unit ratios.
    Ratio(usize, usize),
}

impl Statistic {
    /// The statistic, given the mean of each column.
    fn eval(self, column_mean: impl Fn(usize) -> f64) -> f64 {
        match self {
            Statistic::Mean(c) => column_mean(c),
            Statistic::Ratio(n, d) => column_mean(n) / column_mean(d),
        }
    }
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
    let means: Vec<Statistic> = (0..columns.len()).map(Statistic::Mean).collect();
    bootstrap_statistics(columns, &means, resamples, confidence, rng)
}

/// As [`bootstrap`], for any [`Statistic`]s of the columns: one estimate per statistic, every
/// statistic computed on the same resamples (the draws do not depend on the statistics, so
/// adding one leaves the others' intervals as they were).
pub fn bootstrap_statistics<R: Rng + ?Sized>(
    columns: &[Vec<f64>],
    statistics: &[Statistic],
    resamples: usize,
    confidence: f64,
    rng: &mut R,
) -> Vec<Estimate> {
    let n = columns.first().map_or(0, Vec::len);
    let point = |s: &Statistic| {
        let m = s.eval(|c| mean(columns[c].iter().copied()));
        Estimate {
            mean: m,
            ci_low: m,
            ci_high: m,
        }
    };
    if n == 0 || resamples == 0 {
        return statistics.iter().map(point).collect();
    }
    let mut values = vec![Vec::with_capacity(resamples); statistics.len()];
    let mut picks = vec![0usize; n];
    for _ in 0..resamples {
        for p in picks.iter_mut() {
            *p = rng.random_range(0..n);
        }
        for (s, v) in statistics.iter().zip(values.iter_mut()) {
            v.push(s.eval(|c| mean(picks.iter().map(|&i| columns[c][i]))));
        }
    }
    let alpha = 1.0 - confidence;
    statistics
        .iter()
        .zip(values.iter_mut())
        .map(|(s, v)| {
            v.sort_by(f64::total_cmp);
            Estimate {
                ci_low: quantile(v, alpha / 2.0),
                ci_high: quantile(v, 1.0 - alpha / 2.0),
                ..point(s)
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

    #[test]
    fn ratio_statistics_are_ratios_of_sums_on_the_rows_resamples() {
        // 1, 2, 9 over 2, 4, 6: the ratio of the sums is 12 / 12 = 1, not the mean of the
        // per-unit ratios (0.5 + 0.5 + 1.5) / 3 ≈ 0.833
        let num = vec![1.0, 2.0, 9.0];
        let den = vec![2.0, 4.0, 6.0];
        let cols = [num.clone(), den.clone()];
        let stats = [Statistic::Mean(0), Statistic::Ratio(0, 1)];
        let mut rng = ChaCha8Rng::seed_from_u64(3);
        let e = bootstrap_statistics(&cols, &stats, 500, 0.95, &mut rng);
        assert_eq!(e[1].mean, 1.0);
        // every resampled ratio lies between the smallest and largest per-unit ratio
        assert!(0.5 <= e[1].ci_low && e[1].ci_low < e[1].ci_high && e[1].ci_high <= 1.5);
        // the means are those of plain `bootstrap` with the same stream
        let mut again = ChaCha8Rng::seed_from_u64(3);
        assert_eq!(e[0], bootstrap(&cols, 500, 0.95, &mut again)[0]);
        let point = bootstrap_statistics(&cols, &stats[1..], 0, 0.95, &mut rng);
        assert_eq!((point[0].ci_low, point[0].ci_high), (1.0, 1.0));
    }
}
