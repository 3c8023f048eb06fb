//! Scoring orientation against ground truth as BROAD does: the angle between
//! the estimated and the true "up" (the inclination error), RMSE over the
//! samples marked moving, per trial. Pure maths over samples: reading the
//! files is the caller's.

use nalgebra::Vector3;
use serde::Deserialize;
use wiimote::Sample;

use super::{Fusion, FusionParams};

/// One ground-truth row (a line of a `NAME.truth.jsonl`).
#[derive(Debug, Clone, Deserialize)]
pub struct TruthRow {
    /// Time of the report (s).
    pub t: f64,
    /// True world up in the remote frame, if the motion capture saw it.
    pub up: Option<[f64; 3]>,
    /// BROAD's movement flag.
    #[serde(default)]
    pub moving: bool,
}

/// A trial's score.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TrialScore {
    /// RMSE of the inclination error over moving samples (degrees).
    pub rmse_deg: f64,
    /// Largest error over moving samples (degrees).
    pub max_deg: f64,
    /// Samples scored.
    pub samples: usize,
    /// Wall time per filter update (ns), measured around the updates only.
    pub ns_per_update: f64,
}

/// The angle between two directions (degrees).
pub fn angle_deg(a: Vector3<f64>, b: Vector3<f64>) -> f64 {
    let d = a.normalize().dot(&b.normalize()).clamp(-1.0, 1.0);
    d.acos().to_degrees()
}

/// RMSE and largest value of a set of errors (degrees; zeros when empty).
pub fn rmse_and_max(errors: &[f64]) -> (f64, f64) {
    let n = errors.len().max(1) as f64;
    ((errors.iter().map(|e| e * e).sum::<f64>() / n).sqrt(), errors.iter().copied().fold(0.0, f64::max))
}

/// Runs a filter (seeded with `gyro_bias`) over `samples` and scores it
/// against `truth` (matched by time, within 0.1 ms).
pub fn score(samples: &[Sample], gyro_bias: Option<[f64; 3]>, truth: &[TruthRow], params: &FusionParams) -> TrialScore {
    let mut fusion = Fusion::new(params.clone(), gyro_bias);
    let start = std::time::Instant::now();
    let ups: Vec<(f64, Option<Vector3<f64>>)> = samples.iter().map(|s| (s.t, fusion.update(s).map(|p| p.up))).collect();
    let elapsed = start.elapsed().as_secs_f64();
    let mut errs = Vec::new();
    let mut j = 0;
    for row in truth {
        let (Some(up), true) = (row.up, row.moving) else { continue };
        while j + 1 < ups.len() && ups[j].0 < row.t - 1e-4 {
            j += 1;
        }
        if let Some((t, Some(est))) = ups.get(j) {
            if (t - row.t).abs() <= 1e-4 {
                errs.push(angle_deg(*est, Vector3::from(up)));
            }
        }
    }
    let (rmse_deg, max_deg) = rmse_and_max(&errs);
    TrialScore { rmse_deg, max_deg, samples: errs.len(), ns_per_update: elapsed * 1e9 / samples.len().max(1) as f64 }
}
