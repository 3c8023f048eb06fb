//! The cheap filter ([`Filter::Cheap`](super::Filter::Cheap)): the world's up
//! seen in the remote's frame, `u`, turned by the gyro (`u̇ = −ω × u`) and
//! pulled toward the measured gravity direction by the fraction
//! `1 − e^{−k·dt}` on unclipped samples within 0.1 g of 1 g (exact for the
//! linear feedback, stable for any gain and step). Yaw is never tracked: the
//! pan needs pitch and roll only, so three numbers are the whole state.

use nalgebra::{UnitQuaternion, Vector3};

use super::filter::{FilterInput, TiltFilter};
use super::params::FusionParams;
use super::rotation::{pitch_roll_rotation, turn};

/// The cheap filter's state.
#[derive(Debug, Clone)]
pub struct CheapFilter {
    params: FusionParams,
    up: Option<Vector3<f64>>,
    /// The correction fraction for the step `fraction.0`.
    fraction: (f64, f64),
}

impl CheapFilter {
    /// A filter that has seen nothing yet.
    pub fn new(params: FusionParams) -> Self {
        Self { params, up: None, fraction: (f64::NAN, 0.0) }
    }

    /// `1 − e^{−k·dt}`, recomputed only when the step changes.
    fn fraction(&mut self, dt: f64) -> f64 {
        if self.fraction.0 != dt {
            self.fraction = (dt, 1.0 - (-self.params.cheap_gain * dt).exp());
        }
        self.fraction.1
    }

    /// The measured up: the first and gyro-less samples normalised; later
    /// ones as they are (|a| within 10 % of 1 g only scales the small gain).
    fn measured(&self, accel: Option<Vector3<f64>>, has_gyro: bool) -> Option<Vector3<f64>> {
        accel.filter(|a| !self.params.clipped(a)).and_then(|a| {
            let n2 = a.norm_squared();
            if self.up.is_none() || !has_gyro {
                Some(a * (1.0 / n2.sqrt()))
            } else {
                (0.81..1.21).contains(&n2).then_some(a)
            }
        })
    }
}

/// Back onto the unit sphere: the steps keep |u| within 1e-3 of 1, where
/// the first-order correction `u·(3 − |u|²)/2` is exact to 1e-6 and needs
/// no square root; anything farther is normalised exactly.
fn renormalised(u: Vector3<f64>) -> Vector3<f64> {
    let n2 = u.norm_squared();
    if (n2 - 1.0).abs() < 1e-2 {
        u * (1.5 - 0.5 * n2)
    } else if n2 > 1e-24 {
        u * (1.0 / n2.sqrt())
    } else {
        Vector3::z()
    }
}

impl TiltFilter for CheapFilter {
    fn update(&mut self, input: &FilterInput) {
        let fraction = self.fraction(input.dt);
        let measured = self.measured(input.accel, input.gyro.is_some());
        let mut u = match (self.up, measured) {
            (Some(u), _) => u,
            (None, Some(m)) => m,
            (None, None) => return,
        };
        match (input.gyro, input.dt > 0.0 && input.dt <= self.params.max_gap) {
            (Some(w), true) => u = turn(u, (w - input.bias) * input.dt),
            // without a gyro the measurement is the tilt
            (None, _) => u = measured.unwrap_or(u),
            _ => {}
        }
        if let (Some(m), Some(_)) = (measured, input.gyro) {
            u += (m - u) * fraction;
        }
        self.up = Some(renormalised(u));
    }

    fn orientation(&self) -> UnitQuaternion<f64> {
        self.up.map_or_else(UnitQuaternion::identity, pitch_roll_rotation)
    }

    fn up_only(&self) -> Option<Vector3<f64>> {
        self.up
    }

    fn bias_learnt(&mut self) {
        self.up = None;
    }
}
