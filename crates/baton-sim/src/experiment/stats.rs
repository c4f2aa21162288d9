//! The statistics of the experiment's tables: means, spreads, normal 95% intervals and
//! nearest-rank percentiles.

/// Arithmetic mean (0 for no values).
pub fn mean(xs: &[f64]) -> f64 {
    if xs.is_empty() {
        0.0
    } else {
        xs.iter().sum::<f64>() / xs.len() as f64
    }
}

/// Sample standard deviation (n − 1 in the denominator; 0 for fewer than two values).
pub fn std_dev(xs: &[f64]) -> f64 {
    if xs.len() < 2 {
        return 0.0;
    }
    let m = mean(xs);
    let ss: f64 = xs.iter().map(|x| (x - m) * (x - m)).sum();
    (ss / (xs.len() - 1) as f64).sqrt()
}

/// The `p`-quantile (0 ≤ p ≤ 1) by nearest rank: the smallest value with at least a fraction `p`
/// of the values at or below it (0 for no values).
pub fn percentile(xs: &[f64], p: f64) -> f64 {
    if xs.is_empty() {
        return 0.0;
    }
    let mut v = xs.to_vec();
    v.sort_by(f64::total_cmp);
    let rank = (p.clamp(0.0, 1.0) * v.len() as f64).ceil() as usize;
    v[rank.clamp(1, v.len()) - 1]
}

/// Mean, spread and a normal 95% confidence interval of a sample.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Estimate {
    /// Sample size.
    pub n: usize,
    /// Mean.
    pub mean: f64,
    /// Sample standard deviation.
    pub std: f64,
    /// Half-width of the 95% interval of the mean: 1.96 · std / √n.
    pub ci95: f64,
}

impl Estimate {
    /// The estimate of `xs`.
    pub fn of(xs: &[f64]) -> Self {
        let n = xs.len();
        let std = std_dev(xs);
        Estimate {
            n,
            mean: mean(xs),
            std,
            ci95: if n == 0 {
                0.0
            } else {
                1.96 * std / (n as f64).sqrt()
            },
        }
    }
}

/// Per-request latency of one arm at one size, pooled over its runs.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Latency {
    /// Mean, µs.
    pub mean_us: f64,
    /// 99th percentile, µs.
    pub p99_us: f64,
}

/// A latency in the unit that reads best: µs below a millisecond, ms above.
pub fn latency_text(us: f64) -> String {
    if us < 1000.0 {
        format!("{us:.0} µs")
    } else {
        format!("{:.1} ms", us / 1000.0)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn close(a: f64, b: f64) -> bool {
        (a - b).abs() < 1e-9 * a.abs().max(b.abs()).max(1.0)
    }

    #[test]
    fn statistics_on_known_numbers() {
        let xs = [2.0, 4.0, 4.0, 4.0, 5.0, 5.0, 7.0, 9.0];
        assert!(close(mean(&xs), 5.0));
        // Σ(x − 5)² = 32, over n − 1 = 7.
        assert!(close(std_dev(&xs), (32.0f64 / 7.0).sqrt()));
        let e = Estimate::of(&xs);
        assert_eq!(e.n, 8);
        assert!(close(e.ci95, 1.96 * (32.0f64 / 7.0).sqrt() / 8f64.sqrt()));
        assert_eq!(Estimate::of(&[3.0]).std, 0.0);
        assert_eq!(Estimate::of(&[]), Estimate::default());
        let hundred: Vec<f64> = (1..=100).map(f64::from).collect();
        assert_eq!(percentile(&hundred, 0.99), 99.0);
        assert_eq!(percentile(&hundred, 1.0), 100.0);
        assert_eq!(percentile(&hundred, 0.5), 50.0);
        assert_eq!(percentile(&[7.0, 1.0], 0.99), 7.0);
        assert_eq!(percentile(&[], 0.99), 0.0);
        assert_eq!(latency_text(250.4), "250 µs");
        assert_eq!(latency_text(2500.0), "2.5 ms");
    }
}
