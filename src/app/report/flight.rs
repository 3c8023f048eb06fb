//! The rice in flight against a free-fall parabola.

use nalgebra::Vector3;
use serde::Serialize;

use super::harness::Replayed;
use crate::sim::pan::GRAVITY;

/// The rice in flight against a free-fall parabola.
#[derive(Debug, Clone, Serialize)]
pub struct Ballistic {
    /// Recording.
    pub recording: String,
    /// Flights measured (all the rice off the pan's bottom).
    pub flights: usize,
    /// RMSE of the centre of mass against the parabola through its release (m).
    pub rmse_m: f64,
    /// Largest height difference (m).
    pub max_m: f64,
    /// Time the model's centre of mass spends within 1 cm of its apex (s).
    pub model_near_apex_s: f64,
    /// The same for the parabola (s).
    pub parabola_near_apex_s: f64,
}

/// The flights in a run (all rice off the bottom) against free fall from
/// their release: position and velocity of the centre of mass at the first
/// two samples of the flight, then `p0 + v0 t − ½ g t²`.
pub fn flight(name: &str, r: &Replayed) -> Option<Ballistic> {
    let mut flights = Vec::new();
    let mut current: Vec<(f64, Vector3<f64>)> = Vec::new();
    for &(t, inner, com) in &r.rows {
        if inner == 0.0 {
            current.push((t, com));
        } else if !current.is_empty() {
            flights.push(std::mem::take(&mut current));
        }
    }
    flights.retain(|f| f.len() >= 6);
    if flights.is_empty() {
        return None;
    }
    let (mut e2, mut n, mut max, mut model_top, mut free_top) = (0.0, 0usize, 0.0f64, 0.0, 0.0);
    for f in &flights {
        let (t0, p0) = f[0];
        let v0 = (f[1].1 - f[0].1) / (f[1].0 - f[0].0);
        let free = |t: f64| p0 + v0 * (t - t0) - Vector3::new(0.0, 0.0, 0.5 * GRAVITY * (t - t0).powi(2));
        let dt = f[1].0 - f[0].0;
        let model_apex = f.iter().map(|x| x.1.z).fold(f64::MIN, f64::max);
        let free_apex = f.iter().map(|x| free(x.0).z).fold(f64::MIN, f64::max);
        for &(t, c) in f {
            let d = (c - free(t)).norm();
            e2 += d * d;
            n += 1;
            max = max.max(d);
            if model_apex - c.z < 0.01 {
                model_top += dt;
            }
            if free_apex - free(t).z < 0.01 {
                free_top += dt;
            }
        }
    }
    Some(Ballistic {
        recording: name.into(),
        flights: flights.len(),
        rmse_m: (e2 / n as f64).sqrt(),
        max_m: max,
        model_near_apex_s: model_top / flights.len() as f64,
        parabola_near_apex_s: free_top / flights.len() as f64,
    })
}
