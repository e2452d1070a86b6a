//! The statistics that the summary stage and the report stage both give of evaluations, in one
//! place so that their tables agree.

/// The 95 % Wilson score interval of `k` successes in `n` trials.
pub fn wilson(k: f64, n: usize) -> (f64, f64) {
    if n == 0 {
        return (0.0, 1.0);
    }
    let z = 1.959_963_984_540_054_f64;
    let (n, p) = (n as f64, k / n as f64);
    let den = 1.0 + z * z / n;
    let centre = (p + z * z / (2.0 * n)) / den;
    let half = z * (p * (1.0 - p) / n + z * z / (4.0 * n * n)).sqrt() / den;
    ((centre - half).max(0.0), (centre + half).min(1.0))
}

/// Interquartile mean: the mean of the middle half, by the trimmed-mean rule of rliable
/// (`scipy.stats.trim_mean(x, 0.25)`: drop floor(n/4) from each end).
pub fn iqm(v: &[f64]) -> f64 {
    let mut s = v.to_vec();
    s.sort_by(f64::total_cmp);
    let cut = s.len() / 4;
    let mid = &s[cut..s.len() - cut];
    if mid.is_empty() {
        return f64::NAN;
    }
    mid.iter().sum::<f64>() / mid.len() as f64
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn wilson_holds_the_rate_and_narrows_with_games() {
        let (lo, hi) = wilson(25.0, 50);
        assert!(lo < 0.5 && 0.5 < hi && (hi - lo - 0.27).abs() < 0.01, "{lo} {hi}");
        let (lo2, hi2) = wilson(100.0, 200);
        assert!(hi2 - lo2 < hi - lo);
        assert!(wilson(0.0, 50).0.abs() < 1e-12 && wilson(0.0, 50).1 > 0.05);
        assert!((wilson(50.0, 50).1 - 1.0).abs() < 1e-12 && wilson(50.0, 50).0 < 0.95);
    }
}
