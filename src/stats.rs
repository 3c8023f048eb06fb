//! Medians and percentiles, the one way every figure here is taken.

use std::collections::VecDeque;
use std::time::{Duration, Instant};

/// The `q`-quantile of `values` (0 ≤ q ≤ 1): the sorted value at the
/// rounded rank `q·(n−1)`; 0 for no values.
pub fn percentile(values: &[f64], q: f64) -> f64 {
    let mut v = values.to_vec();
    v.sort_by(f64::total_cmp);
    sorted_percentile(&v, q)
}

/// The median of `values` (0 for none).
pub fn median(values: &[f64]) -> f64 {
    percentile(values, 0.5)
}

/// [`percentile`] of values already sorted ascending.
fn sorted_percentile(sorted: &[f64], q: f64) -> f64 {
    if sorted.is_empty() {
        return 0.0;
    }
    sorted[((sorted.len() - 1) as f64 * q.clamp(0.0, 1.0)).round() as usize]
}

/// Least-squares slope of `ln y` over `ln x` (an observed order of
/// convergence); points with `x` or `y` not above 0 are left out; `None`
/// with fewer than two points or no spread in `x`.
pub fn log_slope(points: &[(f64, f64)]) -> Option<f64> {
    let pts: Vec<(f64, f64)> = points.iter().filter(|p| p.0 > 0.0 && p.1 > 0.0).map(|p| (p.0.ln(), p.1.ln())).collect();
    if pts.len() < 2 {
        return None;
    }
    let n = pts.len() as f64;
    let (mx, my) = (pts.iter().map(|p| p.0).sum::<f64>() / n, pts.iter().map(|p| p.1).sum::<f64>() / n);
    let sxy: f64 = pts.iter().map(|p| (p.0 - mx) * (p.1 - my)).sum();
    let sxx: f64 = pts.iter().map(|p| (p.0 - mx).powi(2)).sum();
    (sxx > 0.0).then(|| sxy / sxx)
}

/// Median of values over the last second of wall time (the overlay's
/// figures; never read inside the simulation).
#[derive(Debug, Default)]
pub struct RollingMedian {
    values: VecDeque<(Instant, f64)>,
}

impl RollingMedian {
    /// Adds a value measured now.
    pub fn push(&mut self, v: f64) {
        let now = Instant::now();
        self.values.push_back((now, v));
        while self.values.front().is_some_and(|(t, _)| now.duration_since(*t) > Duration::from_secs(1)) {
            self.values.pop_front();
        }
    }

    /// The median (0 when empty).
    pub fn median(&self) -> f64 {
        median(&self.values.iter().map(|(_, x)| *x).collect::<Vec<_>>())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_median_is_the_middle_value_and_the_upper_middle_of_an_even_count() {
        assert_eq!(median(&[3.0, 1.0, 2.0]), 2.0);
        assert_eq!(median(&[4.0, 1.0, 3.0, 2.0]), 3.0);
        assert_eq!(median(&[]), 0.0);
        let hundred: Vec<f64> = (1..=100).map(f64::from).collect();
        assert_eq!(percentile(&hundred, 0.99), 99.0);
        assert_eq!(percentile(&hundred, 1.0), 100.0);
    }

    #[test]
    fn the_order_of_a_power_law_is_its_exponent() {
        let pts: Vec<(f64, f64)> = [0.01, 0.005, 0.0025].iter().map(|&h: &f64| (h, 3.0 * h * h)).collect();
        assert!((log_slope(&pts).unwrap() - 2.0).abs() < 1e-12);
        assert_eq!(log_slope(&pts[..1]), None);
    }
}
