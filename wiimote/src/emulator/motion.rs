//! What drives the emulated remote: its true orientation, linear
//! acceleration and angular velocity over time.

use nalgebra::{UnitQuaternion, Vector3};

/// The true state of the remote at one instant.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MotionSample {
    /// Rotation from the remote's frame to the world (z up).
    pub orientation: UnitQuaternion<f64>,
    /// Linear acceleration of the remote in the world frame, m/s², gravity excluded.
    pub acceleration: Vector3<f64>,
    /// Angular velocity in the remote's frame, rad/s.
    pub angular_velocity: Vector3<f64>,
    /// Buttons held (see [`crate::protocol::buttons`]).
    pub buttons: u16,
}

impl MotionSample {
    /// Lying face up, still.
    pub fn at_rest() -> Self {
        Self::still(UnitQuaternion::identity())
    }

    /// Still in the given orientation.
    pub fn still(orientation: UnitQuaternion<f64>) -> Self {
        Self { orientation, acceleration: Vector3::zeros(), angular_velocity: Vector3::zeros(), buttons: 0 }
    }
}

/// Anything that says where the remote is at time `t` (seconds on the
/// emulator's clock).
pub trait MotionSource: Send {
    /// The state at `t`; called with non-decreasing `t`.
    fn sample(&mut self, t: f64) -> MotionSample;
}

impl<F: FnMut(f64) -> MotionSample + Send> MotionSource for F {
    fn sample(&mut self, t: f64) -> MotionSample {
        self(t)
    }
}

/// A motion given by its orientation and position over time; angular
/// velocity and acceleration are derived by central differences, so they are
/// consistent with the orientation by construction.
pub struct Trajectory<O, P> {
    orientation: O,
    position: P,
    buttons: Box<dyn FnMut(f64) -> u16 + Send>,
}

/// Step for the central differences, seconds.
const H: f64 = 1e-4;

impl<O, P> Trajectory<O, P>
where
    O: Fn(f64) -> UnitQuaternion<f64> + Send,
    P: Fn(f64) -> Vector3<f64> + Send,
{
    /// From an orientation (remote → world) and a position (world, m) over time.
    pub fn new(orientation: O, position: P) -> Self {
        Self { orientation, position, buttons: Box::new(|_| 0) }
    }

    /// With buttons held as a function of time.
    pub fn with_buttons(mut self, buttons: impl FnMut(f64) -> u16 + Send + 'static) -> Self {
        self.buttons = Box::new(buttons);
        self
    }
}

/// Body-frame angular velocity of an orientation path at `t`:
/// `ω = log(q(t−h)⁻¹ q(t+h)) / 2h`.
pub fn body_rate(q: &impl Fn(f64) -> UnitQuaternion<f64>, t: f64) -> Vector3<f64> {
    let d = q(t - H).inverse() * q(t + H);
    d.scaled_axis() / (2.0 * H)
}

impl<O, P> MotionSource for Trajectory<O, P>
where
    O: Fn(f64) -> UnitQuaternion<f64> + Send,
    P: Fn(f64) -> Vector3<f64> + Send,
{
    fn sample(&mut self, t: f64) -> MotionSample {
        let p = &self.position;
        let acceleration = (p(t + H) - 2.0 * p(t) + p(t - H)) / (H * H);
        MotionSample {
            orientation: (self.orientation)(t),
            acceleration,
            angular_velocity: body_rate(&self.orientation, t),
            buttons: (self.buttons)(t),
        }
    }
}

/// A remote lying still, face up.
pub fn still() -> impl MotionSource {
    |_t: f64| MotionSample::at_rest()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn derived_rates_match_the_path() {
        let mut m = Trajectory::new(
            |t| UnitQuaternion::from_axis_angle(&Vector3::x_axis(), 0.5 * t),
            |t| Vector3::new(0.0, 0.0, 0.5 * 3.0 * t * t),
        );
        let s = m.sample(1.0);
        assert!((s.angular_velocity - Vector3::new(0.5, 0.0, 0.0)).norm() < 1e-6);
        assert!((s.acceleration - Vector3::new(0.0, 0.0, 3.0)).norm() < 1e-3);
    }
}
