//! The rotation helpers the filters share: the pitch/roll convention, the
//! pan's rotation from an up vector, and the exact first-order low-pass
//! coefficient.

use nalgebra::{UnitQuaternion, Vector3};

/// Pitch and roll of an up vector given in the remote's frame, with
/// `R = R_x(pitch)·R_y(roll)` taking the remote frame to the world:
/// `up = (−sin roll·cos pitch, sin pitch, cos roll·cos pitch)`.
pub fn pitch_roll_of(up: Vector3<f64>) -> (f64, f64) {
    (up.y.clamp(-1.0, 1.0).asin(), (-up.x).atan2(up.z))
}

/// First-order low-pass coefficient for a step: `1 − e^{−dt/τ}` (exact,
/// stable for any step). A cache keyed by (dt, τ) was measured slower than
/// the exponential itself.
pub(crate) fn alpha(dt: f64, tau: f64) -> f64 {
    if tau <= 0.0 { 1.0 } else { 1.0 - (-dt / tau).exp() }
}

/// `R_x(pitch)·R_y(roll)` for the up vector `up = R⁻¹ ẑ` (unit), without
/// trigonometry. With `up = (−sin r·cos p, sin p, cos r·cos p)` the half
/// angles are the directions of `(1 + cos p, sin p)` and
/// `(cos p + up.z, −up.x) = cos p·(1 + cos r, sin r)`, so the quaternion
/// `(c_p c_r, s_p c_r, c_p s_r, s_p s_r)` (half angles) is their products
/// under one normalisation: two square roots in a row, not five.
pub(crate) fn pitch_roll_rotation(up: Vector3<f64>) -> UnitQuaternion<f64> {
    let sp = up.y.clamp(-1.0, 1.0);
    let cp = (1.0 - sp * sp).max(0.0).sqrt();
    let (pc, ps) = (1.0 + cp, sp);
    let (mut rc, mut rs) = (cp + up.z, -up.x);
    let roll_norm2 = rc * rc + rs * rs;
    if roll_norm2 < 1e-24 {
        // upside down (roll π), or pitch ±90° where roll is undefined (take 0)
        (rc, rs) = if cp > 1e-9 { (0.0, 1.0) } else { (1.0, 0.0) };
    }
    let inv = 1.0 / ((pc * pc + ps * ps) * (rc * rc + rs * rs)).sqrt();
    UnitQuaternion::new_unchecked(nalgebra::Quaternion::new(pc * rc * inv, ps * rc * inv, pc * rs * inv, ps * rs * inv))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::sim::pan::pitch_roll;

    #[test]
    fn pitch_and_roll_convention() {
        for (p, r) in [(0.3, 0.0), (0.0, -0.4), (0.5, 0.7), (-1.2, 2.5)] {
            let up = pitch_roll(p, r).inverse_transform_vector(&Vector3::z());
            let (p2, r2) = pitch_roll_of(up);
            assert!((p - p2).abs() < 1e-12 && (r - r2).abs() < 1e-12, "({p}, {r}) → ({p2}, {r2})");
        }
        // tilting the remote's +y end up (positive pitch) shows +y in "up"
        let up = pitch_roll(0.2, 0.0).inverse_transform_vector(&Vector3::z());
        assert!(up.y > 0.0);
    }

    #[test]
    fn the_rotation_from_up_matches_pitch_then_roll() {
        for (p, r) in [(0.3, 0.0), (0.0, -0.4), (0.5, 0.7), (-1.2, 2.5), (0.0, 3.1)] {
            let q = pitch_roll(p, r);
            let up = q.inverse_transform_vector(&Vector3::z());
            assert!(pitch_roll_rotation(up).angle_to(&q) < 1e-9, "({p}, {r})");
        }
    }
}
