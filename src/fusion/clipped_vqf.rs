//! The VQF-based filters ([`Filter::ClippedVqf`](super::Filter::ClippedVqf)
//! and [`Filter::GatedVqf`](super::Filter::GatedVqf), the default): VQF's
//! core (Laidig & Seel 2023, the `vqf-rs` port: the accelerometer
//! low-passed in an almost-inertial frame, Kalman estimation of the
//! remaining bias in motion and at rest) fed the gyro minus the bias learnt
//! at rest, with chahan's clipping handling in front of it. The gated one
//! weighs each accelerometer reading by how far it is from gravity
//! (`gravity.rs`) and takes the gyro to second order (`integrate.rs`).
//!
//! **Clipping.** The accelerometer saturates at about ±3.4 g. A clipped
//! sample is not gravity plus the true linear acceleration, and skipping
//! just it leaves the low-pass with the other half of a velocity change
//! (the braking after a clipped push), which tilts the estimate. So no
//! accelerometer update happens from a clipped sample until
//! [`FusionParams::clip_recovery`] seconds after the last one (meanwhile
//! the orientation follows the gyro alone); then the low-pass continues from
//! what it held.
//!
//! **Until a bias is known** (neither seeded by a calibration nor learnt at
//! a rest) VQF runs with a short `τ_acc` ([`FusionParams::vqf_unknown_tau_acc`])
//! and a motion bias estimate wide and loose enough for the whole offset
//! ([`FusionParams::vqf_unknown_bias`]): VQF's motion bias estimation
//! (Laidig & Seel 2023, §3.3: the inclination correction's horizontal rate
//! as a measurement of the bias in a Kalman filter) learns it while the
//! remote moves. Once that estimate is certain to
//! [`FusionParams::bias_known_sigma`], or a rest gives the bias, VQF
//! continues with the long `τ_acc`; a rest also feeds the samples so far
//! again with the bias it gave.

use nalgebra::{UnitQuaternion, Vector3};

use super::accel_only::Inclination;
use super::filter::{FilterInput, TiltFilter};
use super::gravity::GravityWeight;
use super::integrate::Integrator;
use super::params::FusionParams;
use crate::sim::pan::GRAVITY;

/// VQF's state and the input it took before the bias was first learnt
/// (fed again once it is).
struct VqfCore {
    filter: Box<vqf_rs::VQF>,
    history: Vec<VqfInput>,
    /// More than [`VqfCore::HISTORY`] samples came before a rest: the history
    /// is dropped, and the filter takes the learnt bias as a step.
    overflowed: bool,
    /// Fed a known bias, or its own estimate has converged: the long `τ_acc`.
    converged: bool,
    /// The accelerometer readings since VQF's last accelerometer update.
    pending: AccelMean,
    /// How the gyro's rotation over each interval is taken.
    integrator: Integrator,
    /// After the gyro saturated: the short `τ_acc` of the recovery.
    recovering: bool,
}

/// Accelerometer readings averaged over [`AccelMean::every`] samples: VQF
/// takes the accelerometer at a lower rate than the gyro
/// ([`FusionParams::vqf_acc_period`]). The readings are averaged in VQF's
/// almost-inertial frame (each turned by the gyro's orientation at its
/// sample, the mean turned back by the current one), as VQF filters them:
/// a body-frame mean would blur them while the remote turns.
///
/// Weighted (the gated filter), an update comes once the readings' weights
/// add up to `every`: readings of half weight make the updates half as
/// frequent, so VQF's low-pass runs at half the speed (its `τ_acc` doubled)
/// for as long as they last, and readings of no weight hold it.
#[derive(Debug, Clone, Copy)]
struct AccelMean {
    every: usize,
    weighted: bool,
    samples: usize,
    readings: usize,
    weight: f64,
    sum: Vector3<f64>,
}

impl AccelMean {
    /// `every` samples of `dt` per update.
    fn new(dt: f64, p: &FusionParams, weighted: bool) -> Self {
        let every = (p.vqf_acc_period / dt).round().max(1.0) as usize;
        Self { every, weighted, samples: 0, readings: 0, weight: 0.0, sum: Vector3::zeros() }
    }

    /// Takes one sample's reading (if any) of weight `weight` (1 unweighted);
    /// the mean once `every` samples have passed (weighted: once the
    /// weights add up to `every`) and a reading came.
    fn take(
        &mut self,
        accel: Option<Vector3<f64>>,
        weight: f64,
        gyro_frame: impl Fn() -> UnitQuaternion<f64>,
    ) -> Option<Vector3<f64>> {
        if self.every == 1 && !self.weighted {
            return accel;
        }
        let gyro_frame = gyro_frame();
        self.samples += 1;
        if let Some(a) = accel.filter(|_| weight > 0.0) {
            self.sum += gyro_frame * a * weight;
            self.weight += weight;
            self.readings += 1;
        }
        // (readings of full weight make an update every `every` samples, to rounding)
        let due = if self.weighted { self.weight >= self.every as f64 - 1e-9 } else { self.samples >= self.every };
        if !due {
            return None;
        }
        let mean = (self.readings > 0).then(|| gyro_frame.inverse_transform_vector(&(self.sum / self.weight)));
        (self.samples, self.readings, self.weight, self.sum) = (0, 0, 0.0, Vector3::zeros());
        mean
    }
}

/// One sample as VQF takes it: the raw gyro (if integrated) and the
/// accelerometer (if not frozen by clipping) with its weight.
#[derive(Debug, Clone, Copy)]
struct VqfInput {
    dt: f64,
    gyro: Option<Vector3<f64>>,
    accel: Option<Vector3<f64>>,
    weight: f64,
    /// The gated filter: recovering from a saturated gyro (the short `τ_acc`).
    recover: bool,
    /// The gated filter: the accelerometer low-pass restarts here, with this prior.
    restart: Option<f64>,
}

impl VqfCore {
    /// VQF for the step `dt`; with `known`, fed a known bias, otherwise
    /// set up to find the whole bias in motion.
    fn new(dt: f64, p: &FusionParams, known: bool, integrator: Integrator) -> Self {
        let weighted = integrator != Integrator::FirstOrder;
        let defaults = vqf_rs::Params { rest_bias_est_enabled: p.vqf_rest_bias, ..vqf_rs::Params::default() };
        let params = if known {
            let sigma = if weighted { p.known_bias_sigma_motion.to_degrees() } else { defaults.bias_sigma_motion };
            vqf_rs::Params { tau_acc: p.vqf_tau_acc, bias_sigma_motion: sigma, ..defaults }
        } else {
            let wide = p.vqf_unknown_bias.to_degrees();
            vqf_rs::Params { tau_acc: p.vqf_unknown_tau_acc, bias_sigma_init: wide, bias_clip: wide, ..defaults }
        };
        let pending = AccelMean::new(dt, p, weighted);
        let acc_ts = dt * pending.every as f64;
        Self {
            filter: Box::new(vqf_rs::VQF::new(dt, Some(acc_ts), None, Some(params))),
            history: Vec::new(),
            overflowed: false,
            converged: known,
            pending,
            integrator,
            recovering: false,
        }
    }

    /// Starts or ends the recovery after the gyro saturated: while it
    /// lasts, VQF's `τ_acc` is [`FusionParams::saturation_tau_acc`] and its
    /// motion bias estimation is off (the turn the gyro lost is no bias).
    fn recover(&mut self, on: bool, p: &FusionParams) {
        if on != self.recovering {
            self.recovering = on;
            self.filter.set_motion_bias_est_enabled(!on);
            let tau = match (on, self.converged) {
                (true, _) => p.saturation_tau_acc,
                (false, true) => p.vqf_tau_acc,
                (false, false) => p.vqf_unknown_tau_acc,
            };
            self.filter.set_tau_acc(tau);
        }
    }

    /// VQF's own bias estimate (on top of the bias it is fed).
    fn own_bias(&self) -> Vector3<f64> {
        Vector3::from(self.filter.bias_estimate().0)
    }

    /// The uncertainty of the bias estimate across the current vertical
    /// (rad/s, root mean square over the two level directions): the part
    /// of the bias that tilts the estimate. About the vertical the bias is
    /// unobservable in motion and only turns the pan's yaw.
    fn level_sigma(&self) -> f64 {
        let (w, x, y, z) = {
            let q = self.filter.quat_6d();
            (q.0, q.1, q.2, q.3)
        };
        let up = Vector3::new(2.0 * (x * z - w * y), 2.0 * (y * z + w * x), 1.0 - 2.0 * (x * x + y * y));
        let p = nalgebra::Matrix3::from_fn(|i, j| self.filter.state().bias_p.0[i][j]);
        let level = (p.trace() - up.dot(&(p * up))).max(0.0) / 2.0;
        // VQF keeps P in (0.01 °/s)²
        (level.sqrt() / 100.0).to_radians()
    }

    /// Restarts the accelerometer low-pass: VQF then averages its next
    /// `τ_acc` s in its inertial frame and aligns the estimate with their
    /// mean from the first (its own start-up), instead of continuing from
    /// what it held before the gyro alone turned the estimate.
    ///
    /// What it held counts as `prior` readings of that mean, so a single
    /// reading cannot swing the estimate.
    fn restart_lowpass(&mut self, prior: f64) {
        let state = self.filter.state_mut();
        let held = state.last_acc_lp;
        // VQF's start-up: row 0's first entry NaN, row 1's the count, each row's second the sum
        state.acc_lp_state = [0, 1, 2].map(|i| [f64::NAN, prior * held[i]]);
        state.acc_lp_state[1][0] = prior;
    }

    /// Once the motion bias estimate is certain enough, the long `τ_acc`.
    fn check_convergence(&mut self, p: &FusionParams) {
        if !self.converged && self.level_sigma() < p.bias_known_sigma {
            self.converged = true;
            if !self.recovering {
                self.filter.set_tau_acc(p.vqf_tau_acc);
            }
        }
    }

    /// At most about 40 s at 100 Hz are kept.
    const HISTORY: usize = 4096;

    fn remember(&mut self, input: VqfInput) {
        if self.history.len() >= Self::HISTORY {
            self.history = Vec::new();
            self.overflowed = true;
        }
        if !self.overflowed {
            self.history.push(input);
        }
    }

    fn feed(&mut self, input: &VqfInput, bias: Vector3<f64>, p: &FusionParams) {
        self.recover(input.recover, p);
        if let Some(prior) = input.restart {
            self.restart_lowpass(prior);
        }
        match input.gyro {
            Some(w) => {
                let w = self.integrator.rate(w - bias, input.dt);
                self.filter.update_gyr_with_ts([w.x, w.y, w.z], input.dt);
            }
            None => self.integrator.reset(),
        }
        let filter = &self.filter;
        let gyro_frame = || {
            let q = filter.quat_3d();
            UnitQuaternion::new_unchecked(nalgebra::Quaternion::new(q.0, q.1, q.2, q.3))
        };
        if let Some(a) = self.pending.take(input.accel, input.weight, gyro_frame) {
            self.filter.update_acc([a.x * GRAVITY, a.y * GRAVITY, a.z * GRAVITY]);
        }
    }

    /// The bias is known now: what came before is fed again without it, so
    /// the filter starts as if it had been known from the start.
    fn replay(&mut self, dt: f64, bias: Vector3<f64>, p: &FusionParams) {
        let history = std::mem::take(&mut self.history);
        let mut integrator = self.integrator;
        integrator.reset();
        *self = VqfCore::new(history[0].dt.max(dt), p, true, integrator);
        for h in &history {
            self.feed(h, bias, p);
        }
    }
}

/// A VQF-based filter's state.
pub struct VqfFilter {
    params: FusionParams,
    core: Option<VqfCore>,
    /// VQF's last orientation.
    orientation: UnitQuaternion<f64>,
    /// Without a gyro: the accelerometer's inclination.
    fallback: Inclination,
    frozen_until: f64,
    /// The gated filter's weighting of the accelerometer (`None`: `clipped_vqf`).
    gate: Option<GravityWeight>,
    /// The gated filter recovers from a saturated gyro until then (s).
    recover_until: f64,
    /// The gated filter: since when the accelerometer has weighed nothing (s).
    blind_since: Option<f64>,
    /// The gated filter: the accelerometer low-pass restarts once calm, with this prior.
    restart: Option<f64>,
    /// The gated filter: since when the remote has been calm (s).
    calm_since: Option<f64>,
}

impl std::fmt::Debug for VqfFilter {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("VqfFilter").field("running", &self.core.is_some()).field("gated", &self.gate.is_some()).finish()
    }
}

impl VqfFilter {
    /// `clipped_vqf`, having seen nothing yet.
    pub fn clipped(params: FusionParams) -> Self {
        Self {
            params,
            core: None,
            orientation: UnitQuaternion::identity(),
            fallback: Inclination::default(),
            frozen_until: f64::NEG_INFINITY,
            gate: None,
            recover_until: f64::NEG_INFINITY,
            blind_since: None,
            restart: None,
            calm_since: None,
        }
    }

    /// `gated_vqf`, having seen nothing yet.
    pub fn gated(params: FusionParams) -> Self {
        Self { gate: Some(GravityWeight::default()), ..Self::clipped(params) }
    }

    /// The integrator this filter's VQF is fed by.
    fn integrator(&self) -> Integrator {
        if self.gate.is_some() { Integrator::SecondOrder { last: None } } else { Integrator::FirstOrder }
    }

    /// The accelerometer as VQF takes it, with its weight; the gated
    /// filter's reading turned back to the gyro's instant by `turn`.
    fn accel(
        &mut self,
        input: &FilterInput,
        rate: Vector3<f64>,
        turn: UnitQuaternion<f64>,
    ) -> (Option<Vector3<f64>>, f64) {
        let (t, p) = (input.t, &self.params);
        match self.gate.as_mut() {
            Some(gate) => {
                let w = gate.weight(t, input.dt, input.accel, rate, p);
                (input.accel.filter(|_| w > 0.0).map(|a| turn * a), w)
            }
            None => {
                if input.accel.is_some_and(|a| p.clipped(&a)) {
                    self.frozen_until = t + p.clip_recovery;
                }
                (input.accel.filter(|_| t >= self.frozen_until), 1.0)
            }
        }
    }

    /// A remote without MotionPlus: the accelerometer alone; a gyro that
    /// comes back starts VQF afresh.
    fn without_gyro(&mut self, input: &FilterInput) {
        self.core = None;
        self.orientation = UnitQuaternion::identity();
        self.fallback.accel_only(input.dt, input.accel, &self.params);
    }
}

impl TiltFilter for VqfFilter {
    fn update(&mut self, input: &FilterInput) {
        let Some(gyro) = input.gyro else { return self.without_gyro(input) };
        let dt = input.dt;
        // the gated filter's gyro reads `gyro_lag` before the report: the
        // turn since then brings the accelerometer to the gyro's instant
        // and the estimate to the report's
        let rate = gyro - input.bias - self.own_bias().unwrap_or_default();
        let turn = match self.gate {
            Some(_) => UnitQuaternion::from_scaled_axis(rate * self.params.gyro_lag),
            None => UnitQuaternion::identity(),
        };
        let (accel, weight) = self.accel(input, rate, turn);
        let mut step = VqfInput {
            dt,
            gyro: Some(gyro).filter(|_| dt > 0.0 && dt <= self.params.max_gap),
            accel,
            weight,
            recover: false,
            restart: None,
        };
        let integrator = self.integrator();
        let core = match self.core.as_mut() {
            Some(core) => core,
            None if dt > 0.0 => self.core.insert(VqfCore::new(dt, &self.params, input.bias_known, integrator)),
            None => return,
        };
        if self.gate.is_some() {
            // a rate beyond what every unit's fast range holds may have
            // been clipped: the gyro lost some of the turn
            if gyro.iter().any(|w| w.abs() >= self.params.gyro_saturation) {
                self.recover_until = input.t + self.params.saturation_recovery;
                // the turn lost is put right at once: no prior
                if self.params.saturation_restart {
                    self.restart = Some(0.0);
                }
            }
            // the accelerometer ignored (clipping) while the gyro alone, with
            // the bias uncertain, may have turned the estimate `blind_drift` off
            if weight > 0.0 {
                let blind = self.blind_since.take().map_or(0.0, |since| input.t - since);
                if blind > 0.0 && blind * core.level_sigma() >= self.params.blind_drift {
                    self.restart =
                        Some(self.restart.map_or(self.params.restart_prior, |p| p.min(self.params.restart_prior)));
                }
            } else if input.accel.is_some() {
                self.blind_since.get_or_insert(input.t);
            }
            // the short time constant only while the remote turns slowly and
            // the accelerometer reads about 1 g: a fast turn's, a toss's or
            // a shake's is far from gravity
            let calm = rate.norm() < self.params.saturation_calm
                && input.accel.is_some_and(|a| (a.norm() - 1.0).abs() < self.params.rest_accel * 3.0);
            step.recover = input.t < self.recover_until && calm;
            let usable = calm && weight > 0.0;
            if !usable {
                self.calm_since = None;
            }
            let calm_for = if usable { input.t - *self.calm_since.get_or_insert(input.t) } else { -1.0 };
            if self.restart.is_some() && calm_for >= self.params.restart_settle - 1e-9 {
                step.restart = self.restart.take();
            }
        }
        if !input.bias_known {
            core.remember(step);
        } else if !core.history.is_empty() {
            core.replay(dt, input.bias, &self.params);
        }
        core.feed(&step, input.bias, &self.params);
        core.check_convergence(&self.params);
        let q = core.filter.quat_6d();
        let q = nalgebra::Quaternion::new(q.0, q.1, q.2, q.3);
        // VQF keeps its quaternion normalised: checked, not normalised again
        if (q.norm_squared() - 1.0).abs() < 1e-9 {
            self.orientation = UnitQuaternion::new_unchecked(q);
            if self.gate.is_some() {
                self.orientation *= turn;
            }
        }
    }

    fn orientation(&self) -> UnitQuaternion<f64> {
        if self.core.is_some() { self.orientation } else { self.fallback.q_inc }
    }

    fn bias_learnt(&mut self) {
        self.fallback.filtered = None;
        // without a history to feed again, VQF's own estimate (of the whole
        // bias) gives way to the one learnt at rest
        if let Some(core) = self.core.as_mut().filter(|c| c.history.is_empty()) {
            core.filter.set_bias_estimate([0.0; 3], Some(0.03f64.to_radians()));
            core.converged = true;
            core.filter.set_tau_acc(self.params.vqf_tau_acc);
        }
    }

    fn bias_guessed(&mut self) {
        if let Some(core) = self.core.as_mut() {
            core.filter.set_bias_estimate([0.0; 3], Some(self.params.hand_guess_sigma));
        }
    }

    fn own_bias(&self) -> Option<Vector3<f64>> {
        self.core.as_ref().map(VqfCore::own_bias)
    }

    fn bias_converged(&self) -> bool {
        self.core.as_ref().is_some_and(|c| c.converged)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_accelerometer_is_averaged_in_the_gyro_s_frame() {
        let p = FusionParams { vqf_acc_period: 0.02, ..FusionParams::default() };
        let mut mean = AccelMean::new(0.01, &p, false);
        assert_eq!(mean.every, 2);
        // gravity fixed in the world while the remote turns 20° between samples
        let g = Vector3::z();
        let q1 = UnitQuaternion::from_axis_angle(&Vector3::x_axis(), 0.3);
        let q2 = UnitQuaternion::from_axis_angle(&Vector3::x_axis(), 0.3 + 20f64.to_radians());
        let (a1, a2) = (q1.inverse_transform_vector(&g), q2.inverse_transform_vector(&g));
        assert_eq!(mean.take(Some(a1), 1.0, || q1), None);
        let m = mean.take(Some(a2), 1.0, || q2).unwrap();
        assert!((q2 * m - g).norm() < 1e-12, "{m:?}");
        // the remote-frame mean would lag the turn by half of it
        assert!((q2 * ((a1 + a2) / 2.0)).angle(&g) > 9f64.to_radians());
    }

    #[test]
    fn samples_without_a_reading_are_left_out_of_the_mean() {
        let p = FusionParams { vqf_acc_period: 0.03, ..FusionParams::default() };
        let mut mean = AccelMean::new(0.01, &p, false);
        let q = UnitQuaternion::identity();
        let a = Vector3::new(0.1, 0.0, 1.0);
        assert_eq!(mean.take(None, 1.0, || q), None);
        assert_eq!(mean.take(Some(a), 1.0, || q), None);
        assert!((mean.take(None, 1.0, || q).unwrap() - a).norm() < 1e-15);
        for _ in 0..2 {
            assert_eq!(mean.take(None, 1.0, || q), None);
        }
        assert_eq!(mean.take(None, 1.0, || q), None, "three samples, none with a reading");
        let every_sample =
            AccelMean::new(0.01, &FusionParams { vqf_acc_period: 0.0, ..FusionParams::default() }, false);
        assert_eq!(every_sample.every, 1);
    }

    #[test]
    fn readings_of_half_weight_make_updates_half_as_frequent() {
        let p = FusionParams { vqf_acc_period: 0.02, ..FusionParams::default() };
        let mut mean = AccelMean::new(0.01, &p, true);
        let q = UnitQuaternion::identity();
        let (gravity, push) = (Vector3::new(0.0, 0.0, 1.0), Vector3::new(1.0, 0.0, 1.0));
        let updates = |mean: &mut AccelMean, a, w| (0..40).filter(|_| mean.take(Some(a), w, || q).is_some()).count();
        assert_eq!(updates(&mut mean, gravity, 1.0), 20);
        assert_eq!(updates(&mut mean, gravity, 0.5), 10);
        assert_eq!(updates(&mut mean, push, 0.0), 0, "readings of no weight hold the low-pass");
        // a mean of readings weighted 0.9 and 0.1 lies a tenth of the way to the second
        let mut mean = AccelMean::new(0.01, &p, true);
        assert_eq!(mean.take(Some(gravity), 0.9, || q), None);
        assert_eq!(mean.take(Some(push), 0.1, || q), None);
        let m = mean.take(Some(push), 1.0, || q).unwrap();
        assert!((m - Vector3::new(0.55, 0.0, 1.0)).norm() < 1e-12, "{m:?}");
    }
}
