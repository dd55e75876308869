//! Solve-time statistics of an expert's optimiser (the Go2 MPC, the Bolt stepper QP) in fixed
//! memory: a log-spaced histogram, so recording in the control loop never allocates and an
//! hour-long collection costs the same 2 KiB as a one-second test.

use std::time::Duration;

/// Histogram bins per decade of seconds: quantiles are resolved to a factor 10^(1/64) ≈ 3.7 %.
const BINS_PER_DECADE: usize = 64;
/// The lowest bin starts at 10^MIN_DECADE s (100 ns); faster solves land in it.
const MIN_DECADE: i32 = -7;
/// Decades covered: 100 ns to 100 s; slower solves land in the top bin.
const DECADES: usize = 9;
const BINS: usize = BINS_PER_DECADE * DECADES;

/// Every solve's duration and outcome, for medians and tails.
#[derive(Debug, Clone)]
pub struct SolveTimes {
    counts: [u32; BINS],
    solves: usize,
    failures: usize,
    max_s: f64,
}

impl Default for SolveTimes {
    fn default() -> Self {
        Self {
            counts: [0; BINS],
            solves: 0,
            failures: 0,
            max_s: 0.0,
        }
    }
}

/// What [`SolveTimes`] reports, in milliseconds.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct SolveStats {
    /// Solves attempted.
    pub solves: usize,
    /// Solves that failed (the expert kept its previous plan).
    pub failures: usize,
    /// Median solve time (ms), to the histogram's 3.7 %.
    pub median_ms: f64,
    /// 99th percentile solve time (ms), to the histogram's 3.7 %.
    pub p99_ms: f64,
    /// Longest solve (ms), exact.
    pub max_ms: f64,
}

impl SolveTimes {
    /// Records one solve that took `elapsed`; `ok` is false when it failed.
    pub fn record(&mut self, elapsed: Duration, ok: bool) {
        let s = elapsed.as_secs_f64();
        self.counts[bin_of(s)] = self.counts[bin_of(s)].saturating_add(1);
        self.solves += 1;
        self.failures += usize::from(!ok);
        self.max_s = self.max_s.max(s);
    }

    /// The `q` quantile (0 to 1) of the recorded times in seconds: the geometric centre of the
    /// bin holding it, capped by the longest solve; 0 with nothing recorded.
    pub fn quantile_s(&self, q: f64) -> f64 {
        let total: u64 = self.counts.iter().map(|&c| u64::from(c)).sum();
        if total == 0 {
            return 0.0;
        }
        // The same rank rule as a sorted list's `t[round((n - 1) q)]`.
        let rank = ((total - 1) as f64 * q.clamp(0.0, 1.0)).round() as u64;
        let mut seen = 0u64;
        for (i, &c) in self.counts.iter().enumerate() {
            seen += u64::from(c);
            if seen > rank {
                let centre =
                    10f64.powf(MIN_DECADE as f64 + (i as f64 + 0.5) / BINS_PER_DECADE as f64);
                return centre.min(self.max_s);
            }
        }
        self.max_s
    }

    /// Counts, median, 99th percentile and maximum.
    pub fn stats(&self) -> SolveStats {
        SolveStats {
            solves: self.solves,
            failures: self.failures,
            median_ms: self.quantile_s(0.5) * 1e3,
            p99_ms: self.quantile_s(0.99) * 1e3,
            max_ms: self.max_s * 1e3,
        }
    }
}

fn bin_of(seconds: f64) -> usize {
    if seconds.is_nan() || seconds <= 0.0 {
        return 0;
    }
    let x = (seconds.log10() - MIN_DECADE as f64) * BINS_PER_DECADE as f64;
    (x.max(0.0) as usize).min(BINS - 1)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn quantiles_match_a_sorted_list_to_the_bin_width_in_fixed_memory() {
        let mut h = SolveTimes::default();
        // 1000 solves from 10 µs to 10 ms, log-uniform, the last ten failing.
        let times: Vec<f64> = (0..1000)
            .map(|i| 1e-5 * 10f64.powf(3.0 * i as f64 / 999.0))
            .collect();
        for (i, &t) in times.iter().enumerate() {
            h.record(Duration::from_secs_f64(t), i < 990);
        }
        let pick = |q: f64| times[((times.len() - 1) as f64 * q).round() as usize];
        for q in [0.0, 0.1, 0.5, 0.9, 0.99] {
            let (got, want) = (h.quantile_s(q), pick(q));
            assert!((got / want - 1.0).abs() < 0.04, "q {q}: {got} vs {want}");
        }
        let s = h.stats();
        assert_eq!((s.solves, s.failures), (1000, 10));
        assert!((s.max_ms - 10.0).abs() < 1e-9, "{s:?}");
        assert!((s.p99_ms / (pick(0.99) * 1e3) - 1.0).abs() < 0.04, "{s:?}");
        assert!(std::mem::size_of::<SolveTimes>() < 4096);
    }

    #[test]
    fn empty_and_out_of_range_times_are_safe() {
        let mut h = SolveTimes::default();
        assert_eq!(h.stats(), SolveStats::default());
        h.record(Duration::ZERO, true);
        h.record(Duration::from_secs(1000), true);
        assert!(h.quantile_s(0.0) < 1e-6);
        assert!(h.quantile_s(1.0) > 10.0);
        assert_eq!(h.stats().max_ms, 1e6);
    }
}
