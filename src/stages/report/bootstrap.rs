//! 95 % intervals over episodes and seeds: a two-level (cluster) percentile bootstrap.
//!
//! Each resample draws the seeds of a group with replacement, then, inside every drawn seed, its
//! episodes with replacement, and takes the mean of the pooled draw. So the interval reflects
//! both the spread between trained policies (seeds) and between episodes; with one seed it is the
//! ordinary episode bootstrap. The generator is seeded from a fixed constant and the group's name,
//! so intervals are reproducible and do not depend on which other groups exist.

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

/// Resamples per interval.
pub const RESAMPLES: usize = 2000;
/// Coverage of the interval.
pub const LEVEL: f64 = 0.95;
/// Base seed of the resampler.
const BASE_SEED: u64 = 0x6761_6974_6c61_6221;

/// Percentile intervals of the means of `K` quantities, one cluster (seed) per inner vector.
///
/// Non-finite observations are left out of the mean of their quantity; a quantity with no finite
/// observation gets `(NaN, NaN)`.
pub fn mean_intervals<const K: usize>(clusters: &[Vec<[f64; K]>], name: &str) -> [(f64, f64); K] {
    let mut out = [(f64::NAN, f64::NAN); K];
    let clusters: Vec<&Vec<[f64; K]>> = clusters.iter().filter(|c| !c.is_empty()).collect();
    if clusters.is_empty() {
        return out;
    }
    let h = blake3::hash(name.as_bytes());
    let mut word = [0u8; 8];
    word.copy_from_slice(&h.as_bytes()[..8]);
    let mut rng = ChaCha8Rng::seed_from_u64(BASE_SEED ^ u64::from_le_bytes(word));
    let mut stats: Vec<Vec<f64>> = (0..K).map(|_| Vec::with_capacity(RESAMPLES)).collect();
    for _ in 0..RESAMPLES {
        let mut sum = [0.0; K];
        let mut count = [0usize; K];
        for _ in 0..clusters.len() {
            let c = clusters[rng.gen_range(0..clusters.len())];
            for _ in 0..c.len() {
                let obs = &c[rng.gen_range(0..c.len())];
                for ((s, n), &x) in sum.iter_mut().zip(count.iter_mut()).zip(obs) {
                    if x.is_finite() {
                        *s += x;
                        *n += 1;
                    }
                }
            }
        }
        for ((st, s), n) in stats.iter_mut().zip(sum).zip(count) {
            if n > 0 {
                st.push(s / n as f64);
            }
        }
    }
    let tail = 0.5 * (1.0 - LEVEL);
    for (o, s) in out.iter_mut().zip(stats.iter_mut()) {
        if s.is_empty() {
            continue;
        }
        s.sort_by(f64::total_cmp);
        *o = (quantile_sorted(s, tail), quantile_sorted(s, 1.0 - tail));
    }
    out
}

/// Linear-interpolated quantile `q` in [0, 1] of sorted, non-empty `v`.
pub fn quantile_sorted(v: &[f64], q: f64) -> f64 {
    let x = q.clamp(0.0, 1.0) * (v.len() - 1) as f64;
    let i = x.floor() as usize;
    let j = (i + 1).min(v.len() - 1);
    v[i] + (v[j] - v[i]) * (x - i as f64)
}

/// Median of the finite values; NaN when there is none.
pub fn median(values: impl IntoIterator<Item = f64>) -> f64 {
    let mut v: Vec<f64> = values.into_iter().filter(|x| x.is_finite()).collect();
    if v.is_empty() {
        return f64::NAN;
    }
    v.sort_by(f64::total_cmp);
    quantile_sorted(&v, 0.5)
}

/// Mean of the finite values; NaN when there is none.
pub fn mean(values: impl IntoIterator<Item = f64>) -> f64 {
    let (s, n) = values
        .into_iter()
        .filter(|x| x.is_finite())
        .fold((0.0, 0usize), |(s, n), x| (s + x, n + 1));
    if n == 0 {
        f64::NAN
    } else {
        s / n as f64
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn constant_data_gives_a_point_interval_and_spread_data_covers_the_mean() {
        let c = vec![vec![[2.0, 1.0]; 5], vec![[2.0, 3.0]; 5]];
        let [(lo0, hi0), (lo1, hi1)] = mean_intervals(&c, "g");
        assert_eq!((lo0, hi0), (2.0, 2.0));
        assert!(
            lo1 < 2.0 && hi1 > 2.0 && lo1 >= 1.0 && hi1 <= 3.0,
            "{lo1} {hi1}"
        );
        assert_eq!(mean_intervals(&c, "g"), mean_intervals(&c, "g"));
    }

    #[test]
    fn quantiles_and_medians() {
        assert_eq!(median([3.0, 1.0, 2.0, f64::NAN]), 2.0);
        assert_eq!(median([1.0, 2.0]), 1.5);
        assert!(median([f64::NAN]).is_nan());
        assert_eq!(mean([1.0, 3.0, f64::INFINITY]), 2.0);
    }
}
