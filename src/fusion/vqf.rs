//! Reference: VQF (Laidig & Seel 2023, the `vqf-rs` port) as published, 6D,
//! fed the gyro minus the [`ZeroRate`] of its first samples. For comparison
//! only.

use nalgebra::UnitQuaternion;

use super::filter::{FilterInput, TiltFilter};
use super::zero_rate::ZeroRate;
use crate::sim::pan::GRAVITY;

/// The VQF reference's state (built at the first sample with a step).
#[derive(Default)]
pub struct VqfReference {
    filter: Option<Box<vqf_rs::VQF>>,
    zero_rate: ZeroRate,
    orientation: Option<UnitQuaternion<f64>>,
}

impl std::fmt::Debug for VqfReference {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str("VqfReference")
    }
}

/// VQF's quaternion `(w, x, y, z)` as nalgebra's, if it is a rotation.
pub(crate) fn from_vqf(q: vqf_rs::Quaternion) -> Option<UnitQuaternion<f64>> {
    UnitQuaternion::try_new(nalgebra::Quaternion::new(q.0, q.1, q.2, q.3), 1e-12)
}

impl TiltFilter for VqfReference {
    fn update(&mut self, input: &FilterInput) {
        let (Some(a), Some(gyro)) = (input.accel, input.gyro) else { return };
        let filter = match self.filter.as_mut() {
            Some(f) => f,
            // the filter is built with the sample period
            None if input.dt > 0.0 => self.filter.insert(Box::new(vqf_rs::VQF::new(input.dt, None, None, None))),
            None => return,
        };
        let w = self.zero_rate.corrected(input.t, gyro);
        if input.dt > 0.0 {
            filter.update_gyr_with_ts([w.x, w.y, w.z], input.dt);
        }
        filter.update_acc([a.x * GRAVITY, a.y * GRAVITY, a.z * GRAVITY]);
        if let Some(q) = from_vqf(filter.quat_6d()) {
            self.orientation = Some(q);
        }
    }

    fn orientation(&self) -> UnitQuaternion<f64> {
        self.orientation.unwrap_or_else(UnitQuaternion::identity)
    }
}
