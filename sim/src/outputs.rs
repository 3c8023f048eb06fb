//! What the simulator tells: volumes per region, conversion counts, what a
//! step did, and the snapshot a viewer draws.

use nalgebra::{Vector2, Vector3};
use serde::Serialize;

use super::heightfield;

/// Volumes per region (m³) and the centre of mass of the rice in play.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize)]
pub struct Totals {
    /// In the heightfield.
    pub inner: f64,
    /// Expected volume in the probability field (÷ δ).
    pub upper: f64,
    /// In flying particles.
    pub outer: f64,
    /// Fallen to the floor.
    pub spilled: f64,
    /// Of `spilled`, what the scene put in beyond what the pan holds and
    /// overflowed at the start (not counted again in [`Totals::sum`]).
    pub overflow: f64,
}

impl Totals {
    /// The sum, constant over a run.
    pub fn sum(&self) -> f64 {
        self.inner + self.upper + self.outer + self.spilled
    }
}

/// How many conversions of each kind happened.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize)]
pub struct ConversionCounts {
    /// Inner → upper (the rice thrown up).
    pub inner_to_upper: u64,
    /// Steps in which rice landed (upper → inner).
    pub upper_to_inner: u64,
    /// Particles made (upper → outer).
    pub upper_to_outer: u64,
    /// Particles taken into the field (outer → upper).
    pub outer_to_upper: u64,
    /// Particles made from a group still in the air when the rice in the
    /// pan was thrown (granular model: 3.109 relaxed), one per field column.
    pub group_to_outer: u64,
    /// Particles that landed on the rice in the pan while the field held
    /// another group (outer → inner; granular model, not in the thesis).
    pub outer_to_inner: u64,
    /// Particles thrown straight from the pan while a larger group held the
    /// field (granular model, not in the thesis).
    pub inner_to_outer: u64,
}

/// What one step did, for tests and the overlay.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct StepInfo {
    /// The force per unit mass in the pan frame (m/s²).
    pub force: Vector3<f64>,
    /// The lattice step.
    pub inner: heightfield::InnerStep,
    /// The pose was not finite and the last good one was held.
    pub pose_rejected: bool,
    /// The volume that left the field through its conversion regions (m³):
    /// made into particles, or spilled without an outer region.
    pub emitted: f64,
    /// The rice that landed in the pan this step, from the field, from
    /// particles or as the field's last dust.
    pub landed: Landed,
    /// The part of [`StepInfo::landed`] that came down from the field (the
    /// group in the air), dust aside.
    pub landed_from_field: Landed,
    /// Rice that had landed and was thrown up again this step as particles
    /// while a larger group held the field (granular model).
    pub rethrown: Landed,
}

/// Rice landing in the pan: its volume and where it came down.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Landed {
    /// Volume (m³).
    pub volume: f64,
    /// Its first moment over the pan's bottom, pan frame (m⁴): the
    /// centroid is `moment / volume`.
    pub moment: Vector2<f64>,
}

impl Landed {
    /// Counts `volume` coming down at `at` (pan frame).
    pub fn add(&mut self, volume: f64, at: Vector2<f64>) {
        if volume > 0.0 {
            self.volume += volume;
            self.moment += at * volume;
        }
    }

    /// Where it came down on average (pan frame), if anything did.
    pub fn centroid(&self) -> Option<Vector2<f64>> {
        (self.volume > 0.0).then(|| self.moment / self.volume)
    }
}

/// The rice in the air at one moment: the field's and the particles'.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct AirRice {
    /// Volume (m³).
    pub volume: f64,
    /// Centroid, world frame (m).
    pub centroid: Vector3<f64>,
    /// Standard deviation of its height (world z) about the centroid (m).
    pub vertical_spread: f64,
}
