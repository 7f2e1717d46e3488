//! Statistics for paired comparisons of planners: each planner runs on the same seeded trials, so a
//! trial's score under the baseline and under the reference form a pair. The paper reports a
//! paired two-sided t-test and Cohen's effect size d, where a negative d means the proposed
//! algorithm (our `reference`) scored higher than the compared one (our `baseline`).

use statrs::distribution::{ContinuousCDF, StudentsT};

/// Why a paired comparison could not be computed.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum StatsError {
    /// The two samples do not have one value per trial each.
    #[error(
        "paired samples differ in length: {baseline} baseline values, {reference} reference values"
    )]
    LengthMismatch {
        /// Number of baseline values.
        baseline: usize,
        /// Number of reference values.
        reference: usize,
    },
    /// A t-test needs at least two pairs to estimate the spread of the differences.
    #[error("a paired t-test needs at least 2 pairs, got {n}")]
    TooFewPairs {
        /// Number of pairs given.
        n: usize,
    },
    /// A value (or a difference between two values) is NaN or infinite.
    #[error("a sample value or a paired difference is NaN or infinite")]
    NonFinite,
}

/// Mean, sample standard deviation (n-1) and count.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Summary {
    /// Number of values.
    pub n: usize,
    /// Arithmetic mean; 0 for an empty sample.
    pub mean: f64,
    /// Sample standard deviation with the n-1 denominator; 0 for fewer than two values.
    pub sd: f64,
}

/// Summarises a sample: count, mean and sample standard deviation (0 when n < 2, mean 0 when empty).
pub fn summary(xs: &[f64]) -> Summary {
    let n = xs.len();
    if n == 0 {
        return Summary {
            n,
            mean: 0.0,
            sd: 0.0,
        };
    }
    let mean = xs.iter().sum::<f64>() / n as f64;
    // Two passes: summing squared deviations from the mean avoids the cancellation of
    // sum(x^2) - n*mean^2 when the spread is small next to the mean.
    let sd = if n < 2 {
        0.0
    } else {
        let ss: f64 = xs.iter().map(|x| (x - mean) * (x - mean)).sum();
        (ss / (n - 1) as f64).sqrt()
    };
    Summary { n, mean, sd }
}

/// Result of a paired two-sided t-test of `baseline` against `reference` (diff = baseline - reference).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PairedComparison {
    /// Number of pairs.
    pub n: usize,
    /// Mean of the paired differences, baseline - reference.
    pub mean_diff: f64,
    /// Sample standard deviation of the paired differences (n - 1 denominator).
    pub sd_diff: f64,
    /// t statistic, mean_diff / (sd_diff / sqrt(n)); +-inf when every difference is the same non-zero value.
    pub t: f64,
    /// Degrees of freedom, n - 1.
    pub df: f64,
    /// Two-sided p-value, 2 * P(T_df > |t|).
    pub p_two_sided: f64,
    /// Cohen's d_s with the pooled standard deviation of the two samples (see [`paired_comparison`]).
    pub cohens_d: f64,
}

/// Paired two-sided t-test and Cohen's d of `baseline` against `reference`, pair i being trial i.
///
/// The test is on the differences `baseline[i] - reference[i]`: `t = mean_diff / (sd_diff /
/// sqrt(n))` with `n - 1` degrees of freedom, the same as `scipy.stats.ttest_rel(baseline,
/// reference)`. The p-value comes from the Student t survival function, so p-values far below
/// machine epsilon (1e-20 and smaller) keep their relative accuracy. When every difference is
/// equal, t is 0 with p = 1 if that difference is 0, and +-inf with p = 0 otherwise.
///
/// `cohens_d` is Cohen's d_s, `(mean(baseline) - mean(reference)) / sqrt((sd_b^2 + sd_r^2) / 2)`:
/// the difference of means over the pooled sample standard deviation of the two samples (n-1
/// denominators, equal n). It ignores the pairing, so it is not d_z = t / sqrt(n). It is negative
/// when the reference scored higher, which is the paper's convention when `reference` is the
/// proposed planner and higher scores are better. With a pooled sd of 0 it is 0 for equal means
/// and +-inf otherwise.
///
/// # Errors
///
/// [`StatsError::LengthMismatch`] when the samples differ in length, [`StatsError::TooFewPairs`]
/// for fewer than two pairs, [`StatsError::NonFinite`] when a value or difference is not finite.
pub fn paired_comparison(
    baseline: &[f64],
    reference: &[f64],
) -> Result<PairedComparison, StatsError> {
    if baseline.len() != reference.len() {
        return Err(StatsError::LengthMismatch {
            baseline: baseline.len(),
            reference: reference.len(),
        });
    }
    let n = baseline.len();
    if n < 2 {
        return Err(StatsError::TooFewPairs { n });
    }
    if baseline.iter().chain(reference).any(|x| !x.is_finite()) {
        return Err(StatsError::NonFinite);
    }
    let diffs: Vec<f64> = baseline.iter().zip(reference).map(|(b, r)| b - r).collect();
    let diff = summary(&diffs);
    let base = summary(baseline);
    let refr = summary(reference);
    // Finite inputs can still overflow when subtracted or squared (values near f64::MAX).
    if [diff.mean, diff.sd, base.sd, refr.sd]
        .iter()
        .any(|x| !x.is_finite())
    {
        return Err(StatsError::NonFinite);
    }

    let df = (n - 1) as f64;
    let (t, p_two_sided) = if diff.sd == 0.0 {
        if diff.mean == 0.0 {
            (0.0, 1.0)
        } else {
            (f64::INFINITY.copysign(diff.mean), 0.0)
        }
    } else {
        let t = diff.mean / (diff.sd / (n as f64).sqrt());
        // df >= 1 and the scale is 1, so construction cannot fail; if it did, the degrees of
        // freedom (that is, the number of pairs) would be what is wrong.
        let dist = StudentsT::new(0.0, 1.0, df).map_err(|_| StatsError::TooFewPairs { n })?;
        // sf, not 1 - cdf: the complement would round every p below ~1e-16 to 0.
        (t, (2.0 * dist.sf(t.abs())).min(1.0))
    };

    let mean_gap = base.mean - refr.mean;
    let pooled_sd = ((base.sd * base.sd + refr.sd * refr.sd) / 2.0).sqrt();
    let cohens_d = if pooled_sd == 0.0 {
        if mean_gap == 0.0 {
            0.0
        } else {
            f64::INFINITY.copysign(mean_gap)
        }
    } else {
        mean_gap / pooled_sd
    };

    Ok(PairedComparison {
        n,
        mean_diff: diff.mean,
        sd_diff: diff.sd,
        t,
        df,
        p_two_sided,
        cohens_d,
    })
}

/// The fewest pairs with which a paired two-sided t-test at level `alpha` would find a true
/// mean difference `mean_diff`, with paired standard deviation `sd_diff`, with probability
/// `power`: how many maps a study needs to resolve a difference of the size it measured.
///
/// It is the smallest `n` with `sqrt(n) |mean_diff| / sd_diff >= t(1 - alpha / 2, n - 1) +
/// t(power, n - 1)`, `t(q, df)` the Student quantile: the usual approximation of the noncentral
/// t's power, within a pair of the exact answer for effects that need ten or more pairs (an
/// effect of half a standard deviation needs 34 pairs at `alpha` 0.05 and power 0.8, as in
/// power tables). `None` when there is no difference to find, when an input is not finite or
/// out of range, or when more than ten million pairs would be needed; `Some(2)` for a difference
/// without spread.
pub fn pairs_to_resolve(mean_diff: f64, sd_diff: f64, alpha: f64, power: f64) -> Option<usize> {
    const MOST: usize = 10_000_000;
    let valid = mean_diff.is_finite()
        && sd_diff.is_finite()
        && sd_diff >= 0.0
        && alpha > 0.0
        && alpha < 1.0
        && power > 0.0
        && power < 1.0;
    if !valid || mean_diff == 0.0 {
        return None;
    }
    if sd_diff == 0.0 {
        return Some(2);
    }
    let effect = mean_diff.abs() / sd_diff;
    let enough = |n: usize| -> bool {
        let df = (n - 1) as f64;
        match StudentsT::new(0.0, 1.0, df) {
            Ok(t) => {
                (n as f64).sqrt() * effect
                    >= t.inverse_cdf(1.0 - alpha / 2.0) + t.inverse_cdf(power)
            }
            Err(_) => false,
        }
    };
    // The left side grows with n and the right side shrinks: double, then bisect.
    if enough(2) {
        return Some(2);
    }
    let (mut low, mut high) = (2, 4);
    while !enough(high) {
        if high >= MOST {
            return None;
        }
        low = high;
        high = (high * 2).min(MOST);
    }
    while high - low > 1 {
        let mid = low + (high - low) / 2;
        if enough(mid) {
            high = mid;
        } else {
            low = mid;
        }
    }
    Some(high)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn assert_rel(actual: f64, expected: f64, rel: f64, what: &str) {
        let err = ((actual - expected) / expected).abs();
        assert!(
            err <= rel,
            "{what}: got {actual:e}, expected {expected:e} (relative error {err:e} > {rel:e})"
        );
    }

    // Reference values for the tests below come from scipy 1.17.1 / numpy, one line per case:
    //   python3 -c "import numpy as np; from scipy import stats; a=np.array(A); b=np.array(B);
    //     r=stats.ttest_rel(a,b); d=(a.mean()-b.mean())/np.sqrt((a.std(ddof=1)**2+b.std(ddof=1)**2)/2);
    //     print(repr(float(r.statistic)), repr(float(r.pvalue)), repr(float((a-b).mean())), repr(float(d)))"
    // with A and B the literal arrays of each test (for the n = 50 case, the list comprehensions
    // written in `large_effect_arrays`).

    #[test]
    fn pairs_to_resolve_matches_power_tables() {
        // Paired t-test, two-sided alpha 0.05, power 0.8: an effect of half a standard deviation
        // needs 34 pairs, of 0.8 standard deviations 15, as power tables of the paired test give.
        assert_eq!(pairs_to_resolve(0.5, 1.0, 0.05, 0.8), Some(34));
        assert_eq!(pairs_to_resolve(-8.0, 10.0, 0.05, 0.8), Some(15));
        // The sign does not matter, the scale does not either.
        assert_eq!(
            pairs_to_resolve(-5.0, 10.0, 0.05, 0.8),
            pairs_to_resolve(0.05, 0.1, 0.05, 0.8)
        );
        // A stricter level or more power needs more pairs.
        let base = pairs_to_resolve(0.5, 1.0, 0.05, 0.8).unwrap();
        assert!(pairs_to_resolve(0.5, 1.0, 0.01, 0.8).unwrap() > base);
        assert!(pairs_to_resolve(0.5, 1.0, 0.05, 0.95).unwrap() > base);
        // At the found n the test is strong enough, one pair fewer it is not.
        let t = |df: f64, q: f64| StudentsT::new(0.0, 1.0, df).unwrap().inverse_cdf(q);
        let n = pairs_to_resolve(0.3, 1.0, 0.01, 0.8).unwrap();
        let side =
            |n: usize| (n as f64).sqrt() * 0.3 - t((n - 1) as f64, 0.995) - t((n - 1) as f64, 0.8);
        assert!(side(n) >= 0.0 && side(n - 1) < 0.0, "n = {n}");
    }

    #[test]
    fn pairs_to_resolve_says_none_where_there_is_nothing_to_find() {
        assert_eq!(pairs_to_resolve(0.0, 1.0, 0.05, 0.8), None);
        assert_eq!(pairs_to_resolve(1.0, 0.0, 0.05, 0.8), Some(2));
        assert_eq!(pairs_to_resolve(f64::NAN, 1.0, 0.05, 0.8), None);
        assert_eq!(pairs_to_resolve(1.0, -1.0, 0.05, 0.8), None);
        assert_eq!(pairs_to_resolve(1.0, 1.0, 0.0, 0.8), None);
        assert_eq!(pairs_to_resolve(1.0, 1.0, 0.05, 1.0), None);
        // A huge effect needs the fewest pairs a t-test has; a tiny one more than can be run.
        assert_eq!(pairs_to_resolve(1e6, 1.0, 0.05, 0.8), Some(2));
        assert_eq!(pairs_to_resolve(1e-6, 1.0, 0.05, 0.8), None);
    }

    #[test]
    fn paired_comparison_matches_scipy_ttest_rel_positive_effect() {
        let baseline = [0.62, 0.71, 0.55, 0.80, 0.67, 0.74, 0.59, 0.69];
        let reference = [0.58, 0.66, 0.57, 0.72, 0.61, 0.70, 0.60, 0.63];
        let c = paired_comparison(&baseline, &reference).unwrap();
        assert_eq!(c.n, 8);
        assert_eq!(c.df, 7.0);
        assert_rel(c.t, 3.034884893334423, 1e-10, "t");
        assert_rel(c.p_two_sided, 0.018983337096532514, 1e-10, "p");
        assert_rel(c.mean_diff, 0.03750000000000002, 1e-10, "mean_diff");
        assert_rel(c.cohens_d, 0.5369878151175937, 1e-10, "d");
    }

    #[test]
    fn paired_comparison_matches_scipy_ttest_rel_negative_effect() {
        // The reference scores higher on every trial: t and d are negative (paper's convention).
        let baseline = [12.1, 9.8, 11.4, 10.2, 13.0];
        let reference = [13.4, 10.1, 12.9, 11.8, 13.2];
        let c = paired_comparison(&baseline, &reference).unwrap();
        assert_eq!(c.df, 4.0);
        assert_rel(c.t, -3.241551888112546, 1e-10, "t");
        assert_rel(c.p_two_sided, 0.03162746164088514, 1e-10, "p");
        assert_rel(c.mean_diff, -0.9800000000000001, 1e-10, "mean_diff");
        assert_rel(c.cohens_d, -0.7287302859721945, 1e-10, "d");
    }

    #[test]
    fn paired_comparison_matches_scipy_ttest_rel_two_pairs() {
        let c = paired_comparison(&[1.0, 2.5], &[0.5, 3.5]).unwrap();
        assert_eq!(c.df, 1.0);
        assert_rel(c.t, -0.3333333333333333, 1e-10, "t");
        assert_rel(c.p_two_sided, 0.7951672353008665, 1e-10, "p");
        assert_rel(c.mean_diff, -0.25, 1e-10, "mean_diff");
        assert_rel(c.cohens_d, -0.14907119849998599, 1e-10, "d");
    }

    /// n = 50 pairs with a large effect, from integer arithmetic so Rust and Python build the
    /// same arrays bit for bit:
    ///   reference = [10+((i*17)%23)/10 for i in range(50)]
    ///   baseline  = [10+((i*17)%23)/10 + 1.0+(((i*29)%31)-15)/20 for i in range(50)]
    fn large_effect_arrays() -> (Vec<f64>, Vec<f64>) {
        let reference: Vec<f64> = (0..50_i64)
            .map(|i| 10.0 + ((i * 17) % 23) as f64 / 10.0)
            .collect();
        let baseline: Vec<f64> = (0..50_i64)
            .zip(&reference)
            .map(|(i, r)| r + 1.0 + (((i * 29) % 31) - 15) as f64 / 20.0)
            .collect();
        (baseline, reference)
    }

    #[test]
    fn paired_comparison_keeps_tiny_p_values_accurate() {
        let (baseline, reference) = large_effect_arrays();
        let c = paired_comparison(&baseline, &reference).unwrap();
        assert_eq!(c.df, 49.0);
        assert_rel(c.t, 15.407965129139106, 1e-10, "t");
        // 1 - cdf(t) would give exactly 0 here.
        assert_rel(c.p_two_sided, 2.02953091475592e-20, 1e-6, "p");
        assert_rel(c.mean_diff, 1.024, 1e-10, "mean_diff");
        assert_rel(c.cohens_d, 1.3018146507076371, 1e-10, "d");
    }

    #[test]
    fn summary_matches_numpy_and_handles_short_samples() {
        // numpy: np.mean / np.std(ddof=1) of [0.62, 0.71, 0.55, 0.80, 0.67, 0.74, 0.59, 0.69].
        let s = summary(&[0.62, 0.71, 0.55, 0.80, 0.67, 0.74, 0.59, 0.69]);
        assert_eq!(s.n, 8);
        assert_rel(s.mean, 0.67125, 1e-12, "mean");
        assert_rel(s.sd, 0.08201698430377524, 1e-12, "sd");
        assert_eq!(
            summary(&[]),
            Summary {
                n: 0,
                mean: 0.0,
                sd: 0.0
            }
        );
        assert_eq!(
            summary(&[4.5]),
            Summary {
                n: 1,
                mean: 4.5,
                sd: 0.0
            }
        );
    }

    #[test]
    fn identical_samples_give_t_zero_p_one_d_zero() {
        let xs = [3.0, 1.0, 4.0, 1.0, 5.0];
        let c = paired_comparison(&xs, &xs).unwrap();
        assert_eq!(c.mean_diff, 0.0);
        assert_eq!(c.t, 0.0);
        assert_eq!(c.p_two_sided, 1.0);
        assert_eq!(c.cohens_d, 0.0);
    }

    #[test]
    fn constant_nonzero_difference_gives_infinite_t_and_p_zero() {
        // Every baseline value is exactly 2 below its reference (integers, so no rounding).
        let reference = [5.0, 7.0, 6.0, 9.0];
        let baseline = [3.0, 5.0, 4.0, 7.0];
        let c = paired_comparison(&baseline, &reference).unwrap();
        assert_eq!(c.mean_diff, -2.0);
        assert_eq!(c.t, f64::NEG_INFINITY);
        assert_eq!(c.p_two_sided, 0.0);
        // The samples themselves vary (sd = sqrt(35/12) each), so d is finite: -2 / sqrt(35/12).
        assert_rel(c.cohens_d, -2.0 / (35.0_f64 / 12.0).sqrt(), 1e-12, "d");

        let up = paired_comparison(&reference, &baseline).unwrap();
        assert_eq!(up.t, f64::INFINITY);
        assert_eq!(up.p_two_sided, 0.0);
    }

    #[test]
    fn constant_samples_give_infinite_d_when_means_differ() {
        let c = paired_comparison(&[2.0, 2.0, 2.0], &[1.0, 1.0, 1.0]).unwrap();
        assert_eq!(c.t, f64::INFINITY);
        assert_eq!(c.p_two_sided, 0.0);
        assert_eq!(c.cohens_d, f64::INFINITY);
        let same = paired_comparison(&[1.0, 1.0], &[1.0, 1.0]).unwrap();
        assert_eq!((same.t, same.p_two_sided, same.cohens_d), (0.0, 1.0, 0.0));
    }

    #[test]
    fn mismatched_lengths_are_an_error() {
        assert_eq!(
            paired_comparison(&[1.0, 2.0, 3.0], &[1.0, 2.0]),
            Err(StatsError::LengthMismatch {
                baseline: 3,
                reference: 2
            })
        );
    }

    #[test]
    fn fewer_than_two_pairs_are_an_error() {
        assert_eq!(
            paired_comparison(&[1.0], &[2.0]),
            Err(StatsError::TooFewPairs { n: 1 })
        );
        assert_eq!(
            paired_comparison(&[], &[]),
            Err(StatsError::TooFewPairs { n: 0 })
        );
    }

    #[test]
    fn non_finite_values_are_an_error() {
        assert_eq!(
            paired_comparison(&[1.0, f64::NAN], &[1.0, 2.0]),
            Err(StatsError::NonFinite)
        );
        assert_eq!(
            paired_comparison(&[1.0, 2.0], &[f64::INFINITY, 2.0]),
            Err(StatsError::NonFinite)
        );
        // Finite values whose difference overflows.
        assert_eq!(
            paired_comparison(&[f64::MAX, 0.0], &[-f64::MAX, 0.0]),
            Err(StatsError::NonFinite)
        );
    }
}
