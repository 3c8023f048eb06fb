//! [`Fusion`]: each sample through the bias learning, the chosen
//! [`TiltFilter`] and the translation, out as the pan's pose.

use std::collections::VecDeque;

use nalgebra::{UnitQuaternion, Vector3};
use wiimote::Sample;

use super::filter::{FilterInput, TiltFilter};
use super::params::{FusionParams, TranslationModel};
use super::rest::{BiasEvent, BiasLearner};
use super::translation::{self, Measured, StillDetector, Translation};
use crate::sim::pan::PanPose;
use crate::sim::pan::{pitch_roll_of, pitch_roll_rotation};

/// The fused pose at one sample.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FusedPose {
    /// Sample time (s).
    pub t: f64,
    /// World up in the remote's frame (unit).
    pub up: Vector3<f64>,
    /// The pan's pose for the simulator, its translation integrated at the
    /// samples' rate (the pipeline integrates its own at the steps' rate from
    /// [`FusedPose::measured`]).
    pub pose: PanPose,
    /// What the translation takes from this sample: the linear
    /// acceleration the accelerometer read (world, gravity removed, m/s²),
    /// before the translation's pull back to rest, and whether the remote
    /// is still.
    pub measured: Measured,
}

impl FusedPose {
    /// Pitch (rad): rotation about the remote's x (computed on request:
    /// only the trace needs it).
    pub fn pitch(&self) -> f64 {
        pitch_roll_of(self.up).0
    }

    /// Roll (rad): rotation about y, after pitch.
    pub fn roll(&self) -> f64 {
        pitch_roll_of(self.up).1
    }
}

/// The fusion: samples in, the pan's pose out.
#[derive(Debug)]
pub struct Fusion {
    params: FusionParams,
    filter: Box<dyn TiltFilter>,
    bias: BiasLearner,
    translation: Translation,
    still: StillDetector,
    last_t: Option<f64>,
    last_gyro: Option<Vector3<f64>>,
    /// The yaw-free rotations of the last [`FusionParams::tilt_rate_time`] s.
    rotations: VecDeque<(f64, UnitQuaternion<f64>)>,
    angular_velocity: Option<Vector3<f64>>,
    last: Option<FusedPose>,
    rejected: u64,
}

impl Fusion {
    /// A filter, with the gyro bias seeded from a calibration file if given.
    pub fn new(params: FusionParams, gyro_bias: Option<[f64; 3]>) -> Self {
        Self {
            filter: params.filter.build(&params),
            params,
            bias: BiasLearner::new(gyro_bias),
            translation: Translation::default(),
            still: StillDetector::default(),
            last_t: None,
            last_gyro: None,
            rotations: VecDeque::new(),
            angular_velocity: None,
            last: None,
            rejected: 0,
        }
    }

    /// The gyro bias estimate (rad/s, remote frame): the one seeded or
    /// learnt at rest plus what the filter estimated itself in motion.
    pub fn bias(&self) -> Vector3<f64> {
        self.bias.bias() + self.filter.own_bias().unwrap_or_default()
    }

    /// A gyro bias is known: seeded from a calibration, learnt at a rest, or
    /// estimated in motion to within [`FusionParams::bias_known_sigma`].
    /// Until then the player is asked to put the remote down.
    pub fn bias_known(&self) -> bool {
        self.bias.known() || self.filter.bias_converged()
    }

    /// The remote was still over the last [`FusionParams::rest_time`].
    pub fn still(&self) -> bool {
        self.bias.still()
    }

    /// Samples rejected for not being finite.
    pub fn rejected(&self) -> u64 {
        self.rejected
    }

    /// The orientation, remote → world.
    pub fn orientation(&self) -> UnitQuaternion<f64> {
        self.filter.orientation()
    }

    /// The fusion's settings.
    pub fn params(&self) -> &FusionParams {
        &self.params
    }

    /// Sets the current position as the pan's rest position.
    pub fn reset_position(&mut self) {
        self.translation.reset();
    }

    /// Takes one sample. A sample with a non-finite value is rejected and the
    /// last good pose returned (`None` before the first good one).
    pub fn update(&mut self, s: &Sample) -> Option<FusedPose> {
        let finite = |v: &[f64; 3]| v.iter().all(|x| x.is_finite());
        let good = s.t.is_finite() && s.accel.as_ref().is_none_or(finite) && s.gyro.as_ref().is_none_or(finite);
        if !good || self.last_t.is_some_and(|t| s.t < t) {
            self.rejected += 1;
            return self.last;
        }
        let dt = self.last_t.map_or(0.0, |t| s.t - t);
        self.last_t = Some(s.t);
        let accel = s.accel.map(Vector3::from);
        // a MotionPlus report without a gyro reading holds the last one
        let gyro = s.gyro.map(Vector3::from).or(if s.motion_plus { self.last_gyro } else { None });
        if let Some(g) = s.gyro {
            self.last_gyro = Some(Vector3::from(g));
        }
        match self.bias.update(s.t, dt, accel, gyro, &self.params) {
            BiasEvent::Learnt => self.filter.bias_learnt(),
            BiasEvent::Guessed => self.filter.bias_guessed(),
            BiasEvent::None => {}
        }
        let input = FilterInput { t: s.t, dt, accel, gyro, bias: self.bias.bias(), bias_known: self.bias.known() };
        self.filter.update(&input);
        let rate = gyro.map(|g| g - self.bias());
        let (still, turning) = match self.params.translation {
            TranslationModel::Zupt => (
                self.still.update(s.t, accel, rate, &self.params),
                rate.is_some_and(|w| w.norm() > self.params.free_rate),
            ),
            TranslationModel::Spring => (false, false),
        };
        let pose = self.pose(s.t, dt, accel, (still, turning));
        self.last = Some(pose);
        Some(pose)
    }

    /// The orientation once, as a matrix: the translation rotates the
    /// acceleration with it, and "up" is its third row.
    fn pose(&mut self, t: f64, dt: f64, accel: Option<Vector3<f64>>, (still, turning): (bool, bool)) -> FusedPose {
        let r = self.filter.orientation().to_rotation_matrix();
        let m = r.matrix();
        let up = Vector3::new(m[(2, 0)], m[(2, 1)], m[(2, 2)]);
        let rotation = pitch_roll_rotation(up);
        let measured = Measured { acceleration: translation::measured(accel, &r), still, turning };
        self.translation.advance(dt, measured, &self.params);
        let angular_velocity = self.tilt_velocity(t, rotation);
        let tr = &self.translation;
        let pose = PanPose {
            rotation,
            position: tr.position,
            velocity: tr.velocity,
            acceleration: tr.acceleration,
            angular_velocity,
        };
        FusedPose { t, up, pose, measured }
    }

    /// The pan's angular velocity (world, rad/s) from this sample's
    /// yaw-free rotation and the oldest one of the last
    /// [`FusionParams::tilt_rate_time`] s (at least the last sample's), over
    /// the samples' own times, so it does not depend on how often the
    /// simulator steps between them; the filter's accelerometer corrections,
    /// which come every [`FusionParams::vqf_acc_period`], are spread over
    /// the window instead of showing as spikes. A sample with no time since
    /// the last keeps the last rate.
    fn tilt_velocity(&mut self, t: f64, rotation: UnitQuaternion<f64>) -> Option<Vector3<f64>> {
        // the latest sample at least the window old (to rounding) starts it
        let start = t - self.params.tilt_rate_time + 1e-9;
        while self.rotations.len() > 1 && self.rotations.get(1).is_some_and(|r| r.0 <= start) {
            self.rotations.pop_front();
        }
        if let Some(&(t0, r0)) = self.rotations.front().filter(|r| t > r.0) {
            self.angular_velocity = Some((rotation * r0.inverse()).scaled_axis() / (t - t0));
        }
        self.rotations.push_back((t, rotation));
        self.angular_velocity.or(Some(Vector3::zeros()))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::fusion::Filter;
    use crate::sim::pan::GRAVITY;

    fn sample(t: f64, accel: [f64; 3], gyro: Option<[f64; 3]>) -> Sample {
        Sample::from_values(t, accel, gyro)
    }

    /// A turn at 70 °/s whose orientation arrives in 1.4° jumps every
    /// second 10 ms sample (a filter correcting at 50 Hz): the rate over
    /// 20 ms is the turn's, over one sample it spikes to twice it.
    #[test]
    fn the_tilt_rate_spreads_corrections_over_its_window() {
        let rates = |window: f64| {
            let mut f = Fusion::new(FusionParams { tilt_rate_time: window, ..FusionParams::default() }, None);
            (0..20)
                .map(|k| {
                    let angle = (k / 2 * 2) as f64 * 0.7f64.to_radians();
                    let r = UnitQuaternion::from_axis_angle(&Vector3::x_axis(), angle);
                    f.tilt_velocity(k as f64 * 0.01, r).unwrap().norm().to_degrees()
                })
                .skip(3)
                .collect::<Vec<_>>()
        };
        assert!(rates(0.02).iter().all(|r| (r - 70.0).abs() < 1e-6), "{:?}", rates(0.02));
        assert!(rates(0.0).iter().any(|r| (r - 140.0).abs() < 1e-6), "{:?}", rates(0.0));
    }

    #[test]
    fn a_still_remote_is_level_and_learns_its_bias() {
        let bias = [0.05, -0.03, 0.07];
        for filter in [Filter::GatedVqf, Filter::ClippedVqf, Filter::Chahan] {
            let mut f = Fusion::new(FusionParams::for_filter(filter), None);
            let mut out = None;
            for k in 0..1000 {
                out = f.update(&sample(k as f64 * 0.01, [0.0, 0.0, 1.0], Some(bias)));
            }
            let out = out.unwrap();
            let err = out.up.angle(&Vector3::z()).to_degrees();
            assert!(err < 0.05, "{filter:?}: {err}°");
            assert!((f.bias() - Vector3::from(bias)).norm() < 1e-4, "{:?}", f.bias());
        }
        let mut f = Fusion::new(FusionParams::default(), None);
        for k in 0..400 {
            f.update(&sample(k as f64 * 0.01, [0.0, 0.0, 1.0], Some(bias)));
        }
        // (VQF's own estimate, started from the hand's guess, stays within 1e-5 rad/s)
        assert!((f.bias() - Vector3::from(bias)).norm() < 1e-5, "{:?}", f.bias());
    }

    /// A 0.4 s roll about the remote's y at 1800 °/s that its gyro reads
    /// clipped at 1650 °/s (60° lost), then held still: the tilt error 0.6 s
    /// after the roll, with the low-pass restarted after the saturation and without.
    fn error_after_a_saturated_roll(restart: bool) -> f64 {
        let params = FusionParams { saturation_restart: restart, ..FusionParams::default() };
        let mut f = Fusion::new(params, Some([0.0; 3]));
        let (rate, read) = (1800f64.to_radians(), 1650f64.to_radians());
        let mut angle = 0.0f64;
        let mut out = None;
        for k in 0..150 {
            let t = k as f64 * 0.01;
            let spinning = (0.5..0.9).contains(&t);
            if spinning {
                angle += rate * 0.01;
            }
            let gyro = [0.0, if spinning { read } else { 0.0 }, 0.0];
            // the world's up in the remote's frame, turned about y by `angle`
            out = f.update(&sample(t, [-angle.sin(), 0.0, angle.cos()], Some(gyro)));
        }
        let up = out.unwrap().up;
        up.angle(&Vector3::new(-angle.sin(), 0.0, angle.cos())).to_degrees()
    }

    #[test]
    fn a_turn_the_saturated_gyro_lost_is_put_right_once_the_remote_is_calm() {
        let (with, without) = (error_after_a_saturated_roll(true), error_after_a_saturated_roll(false));
        assert!(with < 1.0 && without > 10.0, "restarted {with:.2}°, not {without:.2}°");
    }

    #[test]
    fn input_that_is_not_finite_is_rejected_and_the_last_state_held() {
        let mut f = Fusion::new(FusionParams::default(), None);
        let good = f.update(&sample(0.0, [0.0, 0.5, 0.866], Some([0.0; 3]))).unwrap();
        for bad in [
            sample(0.01, [f64::NAN, 0.0, 1.0], Some([0.0; 3])),
            sample(0.01, [0.0, 0.0, 1.0], Some([f64::INFINITY, 0.0, 0.0])),
        ] {
            assert_eq!(f.update(&bad), Some(good));
        }
        assert_eq!(f.rejected(), 2);
        let next = f.update(&sample(0.02, [0.0, 0.5, 0.866], Some([0.0; 3]))).unwrap();
        assert!(next.up.iter().all(|v| v.is_finite()));
        assert!((next.pitch() - 30f64.to_radians()).abs() < 1e-3);
    }

    #[test]
    fn without_a_gyro_the_accelerometer_gives_the_tilt() {
        let mut f = Fusion::new(FusionParams::default(), None);
        let (s, c) = (20f64.to_radians().sin(), 20f64.to_radians().cos());
        let mut out = None;
        for k in 0..50 {
            out = f.update(&sample(k as f64 * 0.01, [-s, 0.0, c], None));
        }
        assert!((out.unwrap().roll() - 20f64.to_radians()).abs() < 0.01);
    }

    #[test]
    fn translation_stays_bounded_even_when_stiff() {
        // the spring's time constant, and the zero-velocity updates' for motion without a stop
        let spring = |tau| FusionParams {
            translation: TranslationModel::Spring,
            translation_time_constant: tau,
            ..FusionParams::default()
        };
        let zupt = |tau| FusionParams { moving_time_constant: tau, ..FusionParams::default() };
        for (params, tau, dt) in [(spring(0.4), 0.4, 0.01), (spring(0.001), 0.001, 1.0 / 30.0), (zupt(0.4), 0.4, 0.01)]
        {
            let mut f = Fusion::new(params, None);
            let mut out = None;
            // a constant 0.5 g sideways push for 5 s
            for k in 0..(5.0 / dt) as usize {
                out = f.update(&sample(k as f64 * dt, [0.5, 0.0, 1.0], Some([0.0; 3])));
            }
            let pose = out.unwrap().pose;
            // the rest point of a held push is u·τ²; the implicit step overshoots it by under 10 %
            let bound = 0.5 * GRAVITY * tau * tau * 1.1;
            assert!(pose.position.norm() <= bound + 1e-12, "tau {tau}: {:?}", pose.position);
            assert!(pose.velocity.iter().chain(pose.position.iter()).all(|v| v.is_finite()));
        }
    }
}
