//! Scoring orientation against ground truth as BROAD does: the angle between
//! the estimated and the true "up" (the inclination error), RMSE over the
//! samples marked moving, per trial.

use std::path::Path;

use nalgebra::Vector3;
use serde::Deserialize;

use super::{Fusion, FusionParams};
use crate::recording::{self, Recording};

/// One line of a `NAME.truth.jsonl`.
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

/// Reads a truth file.
pub fn read_truth(path: &Path) -> anyhow::Result<Vec<TruthRow>> {
    let text = std::fs::read_to_string(path).map_err(|e| anyhow::anyhow!("cannot read {}: {e}", path.display()))?;
    text.lines()
        .enumerate()
        .filter(|(_, l)| !l.trim().is_empty())
        .map(|(i, l)| serde_json::from_str(l).map_err(|e| anyhow::anyhow!("{}:{}: {e}", path.display(), i + 1)))
        .collect()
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

fn angle_deg(a: Vector3<f64>, b: Vector3<f64>) -> f64 {
    let d = a.normalize().dot(&b.normalize()).clamp(-1.0, 1.0);
    d.acos().to_degrees()
}

/// Runs a filter over a recording and scores it against `truth` (matched
/// by time, within 0.1 ms).
pub fn score(rec: &Recording, truth: &[TruthRow], params: &FusionParams) -> TrialScore {
    let (samples, _) = recording::decode_samples(rec);
    let bias = rec.header.user_calibration.as_ref().and_then(|u| u.gyro_bias);
    let mut fusion = Fusion::new(params.clone(), bias);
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
    let n = errs.len().max(1) as f64;
    TrialScore {
        rmse_deg: (errs.iter().map(|e| e * e).sum::<f64>() / n).sqrt(),
        max_deg: errs.iter().copied().fold(0.0, f64::max),
        samples: errs.len(),
        ns_per_update: elapsed * 1e9 / samples.len().max(1) as f64,
    }
}
