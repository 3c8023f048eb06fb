//! The sample → step mapping (see the module's account in [`crate::pipeline`]).

use std::time::Instant;

use nalgebra::Vector3;
use serde::Serialize;
use wiimote::Sample;

use super::trace::TraceRow;
use crate::fusion::{FusedPose, Fusion, FusionParams, Translation};
use crate::scene::SceneFile;
use crate::sim::pan::PanPose;
use crate::sim::{ConversionCounts, Scene, SceneError, Simulator, StageTimes, Totals};

/// Wall times measured around each step and fusion update, when profiling
/// (outside the simulation: nothing in it reads them).
#[derive(Debug, Clone, Default)]
pub struct Profile {
    /// Whole step (s).
    pub steps: Vec<f64>,
    /// Per stage of each step.
    pub stages: Vec<StageTimes>,
    /// Per fusion update (s).
    pub fusion: Vec<f64>,
    /// Per step: rice in the air after it (upper + outer volume > 0).
    pub air: Vec<bool>,
}

/// A run's step wall times (µs): median and p99 of every step and of the
/// steps with rice in the air; `None` where there were no such steps.
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize)]
pub struct StepUs {
    /// Median of every step.
    pub median: Option<f64>,
    /// 99th percentile of every step.
    pub p99: Option<f64>,
    /// Median of the steps with rice in the air.
    pub air_median: Option<f64>,
    /// 99th percentile of the same.
    pub air_p99: Option<f64>,
}

impl Profile {
    /// Step times (µs) of the steps whose air flag is `air`, or of all (`None`).
    pub fn steps_us(&self, air: Option<bool>) -> Vec<f64> {
        let flags = self.air.iter().map(Some).chain(std::iter::repeat(None));
        self.steps.iter().zip(flags).filter(|(_, a)| air.is_none() || a.copied() == air).map(|(t, _)| t * 1e6).collect()
    }

    /// The figures of [`StepUs`].
    pub fn step_us(&self) -> StepUs {
        let q = |v: &[f64], q: f64| (!v.is_empty()).then(|| crate::stats::percentile(v, q));
        let (all, air) = (self.steps_us(None), self.steps_us(Some(true)));
        StepUs { median: q(&all, 0.5), p99: q(&all, 0.99), air_median: q(&air, 0.5), air_p99: q(&air, 0.99) }
    }
}

/// Gaps between samples longer than this (s) count as dropouts.
pub const DROPOUT: f64 = 0.05;

/// What a run did.
#[derive(Debug, Clone, Default, PartialEq, Serialize)]
pub struct Summary {
    /// Simulated time (s).
    pub duration_s: f64,
    /// Steps taken.
    pub steps: u64,
    /// Samples taken in.
    pub samples: u64,
    /// Gaps longer than [`DROPOUT`].
    pub dropouts: u64,
    /// The longest gap between samples (s).
    pub longest_gap_s: f64,
    /// Samples the fusion rejected (not finite).
    pub rejected_samples: u64,
    /// Volumes at the end (m³).
    pub end: Totals,
    /// Conversions of each kind.
    pub conversions: ConversionCounts,
}

/// Fusion and simulator driven by samples.
pub struct Pipeline {
    fusion: Fusion,
    sim: Simulator,
    t0: Option<f64>,
    last_t: Option<f64>,
    pose: Option<FusedPose>,
    /// The pan's translation integrated step by step from the latest
    /// sample's measured acceleration (held until the next sample), at the
    /// simulator's own steps.
    motion: Translation,
    summary: Summary,
    profile: Option<Profile>,
    /// Home held in the last sample (a press resets the rest position).
    home: bool,
    /// Simulated seconds and steps of the simulators refilled away, and how many.
    refilled: (f64, u64, u64),
    /// The clock's time and step count when `dt` last changed; `None`: the
    /// clock is steps × `dt`.
    epoch: Option<(f64, u64)>,
}

impl Pipeline {
    /// A pipeline over a simulator; the fusion seeded with the calibration's gyro bias.
    pub fn new(sim: Simulator, fusion: FusionParams, gyro_bias: Option<[f64; 3]>) -> Self {
        Self {
            fusion: Fusion::new(fusion, gyro_bias),
            sim,
            t0: None,
            last_t: None,
            pose: None,
            motion: Translation::default(),
            summary: Summary::default(),
            profile: None,
            home: false,
            refilled: (0.0, 0, 0),
            epoch: None,
        }
    }

    /// A fresh simulator of the same scene in this one's place (the rice
    /// refilled); the steps' clock goes on where it was.
    pub fn refill(&mut self) -> Result<(), SceneError> {
        self.rebuild(self.sim.scene().clone())
    }

    /// A fresh simulator of `scene` in this one's place, the fusion kept; the
    /// steps' clock goes on where it was (at the new `dt` from now on).
    pub fn rebuild(&mut self, scene: Scene) -> Result<(), SceneError> {
        let (t, steps) = (self.sim.time(), self.sim.steps());
        let seed = self.refilled.2 + 1;
        let changed_dt = scene.dt != self.sim.scene().dt;
        let mut sim = Simulator::new(scene, seed)?;
        sim.set_profiling(self.profile.is_some());
        if changed_dt {
            self.epoch = Some((self.clock_at(self.steps()), self.steps()));
        }
        self.sim = sim;
        self.refilled = (self.refilled.0 + t, self.refilled.1 + steps, seed);
        Ok(())
    }

    /// Simulated time (s), counting the simulators refilled away.
    pub fn time(&self) -> f64 {
        self.refilled.0 + self.sim.time()
    }

    /// The latest fused pitch and roll (rad), once a sample has been fused.
    pub fn tilt(&self) -> Option<(f64, f64)> {
        self.pose.map(|p| (p.pitch(), p.roll()))
    }

    /// A pipeline over a fresh simulator of `scene`'s simulated part, with its fusion.
    pub fn for_scene(scene: &SceneFile, seed: u64, gyro_bias: Option<[f64; 3]>) -> Result<Self, SceneError> {
        Ok(Self::new(Simulator::new(scene.sim.clone(), seed)?, scene.fusion.clone(), gyro_bias))
    }

    /// Times every step, stage and fusion update from now on.
    pub fn set_profiling(&mut self) {
        self.sim.set_profiling(true);
        self.profile = Some(Profile::default());
    }

    /// The times measured, when profiling.
    pub fn take_profile(&mut self) -> Option<Profile> {
        self.profile.take()
    }

    /// The simulator.
    pub fn sim(&self) -> &Simulator {
        &self.sim
    }

    /// The fusion, to read.
    pub fn fusion(&self) -> &Fusion {
        &self.fusion
    }

    /// The fusion.
    pub fn fusion_mut(&mut self) -> &mut Fusion {
        &mut self.fusion
    }

    /// Takes one sample: runs every step due before it (with the pose held
    /// from the samples before), then fuses it. Calls `on_step` per step.
    pub fn push(&mut self, s: &Sample, on_step: &mut dyn FnMut(&TraceRow)) {
        let t0 = *self.t0.get_or_insert(s.t);
        let t = s.t - t0;
        self.run_until(t, false, on_step);
        if let Some(last) = self.last_t {
            let gap = t - last;
            if gap > DROPOUT {
                self.summary.dropouts += 1;
            }
            self.summary.longest_gap_s = self.summary.longest_gap_s.max(gap);
        }
        self.last_t = Some(self.last_t.map_or(t, |l| l.max(t)));
        self.summary.samples += 1;
        let home = s.buttons & wiimote::protocol::buttons::HOME != 0;
        if home && !self.home {
            // the remote's Home button: the pan's position now is its rest position
            self.fusion.reset_position();
            self.motion.reset();
        }
        self.home = home;
        let shifted = Sample { t, ..*s };
        let start = self.profile.as_ref().map(|_| Instant::now());
        let fused = self.fusion.update(&shifted);
        if let (Some(p), Some(start)) = (self.profile.as_mut(), start) {
            p.fusion.push(start.elapsed().as_secs_f64());
        }
        if let Some(p) = fused {
            self.pose = Some(p);
        }
    }

    /// Runs one step if it falls before the sample at `sample_t` (the
    /// sample's own clock) is due; returns whether it ran. Stepping this way
    /// and then pushing the sample gives exactly the steps `push` alone gives.
    pub fn step_before(&mut self, sample_t: f64, on_step: &mut dyn FnMut(&TraceRow)) -> bool {
        let (Some(t0), Some(pose)) = (self.t0, self.pose) else { return false };
        let next = self.clock_at(self.steps() + 1);
        if next >= sample_t - t0 {
            return false;
        }
        self.step_sim(pose, on_step);
        true
    }

    /// Runs the steps due up to the last sample's time (at the end of input).
    pub fn finish(&mut self, on_step: &mut dyn FnMut(&TraceRow)) -> Summary {
        if let Some(t) = self.last_t {
            self.run_until(t, true, on_step);
        }
        self.summary.duration_s = self.refilled.0 + self.sim.time();
        self.summary.steps = self.refilled.1 + self.sim.steps();
        self.summary.rejected_samples = self.fusion.rejected();
        self.summary.end = self.sim.totals();
        self.summary.conversions = self.sim.conversions();
        self.summary.clone()
    }

    /// Steps run, counting those of the simulators refilled away.
    fn steps(&self) -> u64 {
        self.refilled.1 + self.sim.steps()
    }

    /// The clock's time after `steps` steps in all.
    fn clock_at(&self, steps: u64) -> f64 {
        let dt = self.sim.scene().dt;
        match self.epoch {
            None => steps as f64 * dt,
            Some((t, n)) => t + steps.saturating_sub(n) as f64 * dt,
        }
    }

    /// Steps with time `< t` (or `≤ t` when `inclusive`).
    fn run_until(&mut self, t: f64, inclusive: bool, on_step: &mut dyn FnMut(&TraceRow)) {
        let Some(pose) = self.pose else { return };
        loop {
            let next = self.clock_at(self.steps() + 1);
            if next > t || (!inclusive && next == t) {
                break;
            }
            self.step_sim(pose, on_step);
        }
    }

    /// One simulator step at the fused `pose`: its rotation as the latest
    /// sample gave it, its translation advanced over the step from that
    /// sample's measured acceleration (timed when profiling); then its row.
    fn step_sim(&mut self, fused: FusedPose, on_step: &mut dyn FnMut(&TraceRow)) {
        let pose = self.step_pose(&fused);
        let start = self.profile.as_ref().map(|_| Instant::now());
        self.sim.step(&pose);
        if let (Some(p), Some(start)) = (self.profile.as_mut(), start) {
            p.steps.push(start.elapsed().as_secs_f64());
            p.stages.push(self.sim.stage_times().unwrap_or_default());
            let totals = self.sim.totals();
            p.air.push(totals.upper + totals.outer > 0.0);
        }
        on_step(&self.row(&fused, &pose));
    }

    /// The pose of the next step: `motion` advanced by one step.
    fn step_pose(&mut self, fused: &FusedPose) -> PanPose {
        let dt = self.sim.scene().dt;
        self.motion.advance(dt, fused.measured, self.fusion.params());
        let m = &self.motion;
        PanPose { position: m.position, velocity: m.velocity, acceleration: m.acceleration, ..fused.pose }
    }

    fn row(&self, fused: &FusedPose, pose: &PanPose) -> TraceRow {
        let totals = self.sim.totals();
        let v = |x: Vector3<f64>| [x.x, x.y, x.z];
        TraceRow {
            t: self.refilled.0 + self.sim.time(),
            up: v(fused.up),
            pitch: fused.pitch(),
            roll: fused.roll(),
            pos: v(pose.position),
            acc: v(pose.acceleration),
            inner: totals.inner,
            upper: totals.upper,
            outer: totals.outer,
            spilled: totals.spilled,
            com: self.sim.centre_of_mass().map_or([0.0; 3], v),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn sample(t: f64) -> Sample {
        Sample::from_values(t, [0.0, 0.0, 1.0], Some([0.0; 3]))
    }

    fn run(times: &[f64]) -> (Vec<f64>, Summary) {
        let sim = Simulator::new(Scene { dt: 0.01, ..Scene::default() }, 1).unwrap();
        let mut p = Pipeline::new(sim, FusionParams::default(), None);
        let mut steps = Vec::new();
        for &t in times {
            p.push(&sample(t), &mut |r| steps.push(r.t));
        }
        let s = p.finish(&mut |r| steps.push(r.t));
        (steps, s)
    }

    #[test]
    fn a_refill_starts_a_full_pan_and_the_clock_goes_on() {
        let sim = Simulator::new(Scene { dt: 0.01, ..Scene::default() }, 1).unwrap();
        let full = sim.totals().inner;
        let mut p = Pipeline::new(sim, FusionParams::default(), None);
        let mut steps = 0;
        for k in 0..=50 {
            p.push(&sample(5.0 + f64::from(k) * 0.01), &mut |_| steps += 1);
        }
        p.refill().unwrap();
        assert_eq!((p.sim().steps(), p.sim().totals().inner), (0, full));
        for k in 51..=100 {
            p.push(&sample(5.0 + f64::from(k) * 0.01), &mut |_| steps += 1);
        }
        let s = p.finish(&mut |_| steps += 1);
        assert_eq!((s.steps, p.sim().steps()), (100, 51), "no step run twice, none lost");
        assert!((s.duration_s - 1.0).abs() < 1e-9 && s.dropouts == 0, "{s:?}");
    }

    #[test]
    fn a_rebuild_at_another_step_keeps_the_clock_at_the_new_rate() {
        let sim = Simulator::new(Scene { dt: 0.01, ..Scene::default() }, 1).unwrap();
        let mut p = Pipeline::new(sim, FusionParams::default(), None);
        let mut times = Vec::new();
        for k in 0..=100 {
            p.push(&sample(f64::from(k) * 0.01), &mut |r| times.push(r.t));
        }
        let wok = Scene {
            dt: 0.005,
            pan: crate::sim::PanSpec { shape: crate::sim::PanShape::Wok, ..Default::default() },
            ..Scene::default()
        };
        p.rebuild(wok).unwrap();
        assert_eq!((p.sim().steps(), p.sim().scene().pan.shape), (0, crate::sim::PanShape::Wok));
        let before = times.len();
        for k in 101..=200 {
            p.push(&sample(f64::from(k) * 0.01), &mut |r| times.push(r.t));
        }
        let s = p.finish(&mut |r| times.push(r.t));
        // steps at 0.01 … 0.99 s, then every 5 ms from there to 2 s
        assert_eq!(before, 99);
        assert_eq!(times.len() - before, 202, "at 200 steps a second from the change, no stall, no burst");
        assert!(times.windows(2).all(|w| w[1] > w[0]), "the time goes on");
        assert!((s.duration_s - 2.0).abs() < 1e-9 && (p.time() - 2.0).abs() < 1e-9, "{s:?}");
    }

    #[test]
    fn steps_follow_the_sample_clock_and_bridge_gaps() {
        let (steps, s) = run(&[5.0, 5.025, 5.05, 5.6, 5.6, 5.61]);
        // from the first sample's time: steps at 0.01 … 0.61
        assert_eq!(steps.len(), 61);
        assert!((steps[0] - 0.01).abs() < 1e-12 && (steps[60] - 0.61).abs() < 1e-9);
        assert_eq!((s.samples, s.dropouts), (6, 1));
        assert!((s.longest_gap_s - 0.55).abs() < 1e-9);
    }

    #[test]
    fn the_home_button_makes_the_position_now_the_rest_position() {
        let run = |home_at: Option<usize>| {
            let sim = Simulator::new(Scene::default(), 1).unwrap();
            // the spring translation: coasting, the pan stays up until Home
            let params =
                FusionParams { translation: crate::fusion::TranslationModel::Spring, ..FusionParams::default() };
            let mut p = Pipeline::new(sim, params, None);
            let mut last = [0.0; 3];
            for k in 0..300 {
                // at rest, then 0.3 s pushed up at 0.5 g, then coasting
                let up = if (200..230).contains(&k) { 1.5 } else { 1.0 };
                let mut s = Sample::from_values(k as f64 * 0.01, [0.0, 0.0, up], Some([0.0; 3]));
                if home_at == Some(k) {
                    s.buttons = wiimote::protocol::buttons::HOME;
                }
                p.push(&s, &mut |r| last = r.pos);
            }
            last[2]
        };
        let (moved, reset) = (run(None), run(Some(240)));
        assert!(moved > 0.01, "the push moved the pan up: {moved}");
        assert!(reset.abs() < moved / 4.0, "Home made that the rest position: {reset} vs {moved}");
    }

    #[test]
    fn step_figures_split_by_rice_in_the_air_and_are_none_without_such_steps() {
        let profile =
            |air: Vec<bool>| Profile { steps: (1..=100).map(|k| k as f64 * 1e-6).collect(), air, ..Profile::default() };
        let near = |v: Option<f64>, want: f64| v.is_some_and(|v| (v - want).abs() < 1e-9);
        let s = profile(vec![false; 100]).step_us();
        assert!(near(s.median, 51.0) && near(s.p99, 99.0) && s.air_median.is_none() && s.air_p99.is_none(), "{s:?}");
        let s = profile((0..100).map(|k| k >= 90).collect()).step_us();
        assert!(near(s.air_median, 96.0) && near(s.air_p99, 100.0), "{s:?}");
        assert_eq!(Profile::default().step_us(), StepUs::default());
    }

    #[test]
    fn the_mapping_depends_on_timestamps_only() {
        let times: Vec<f64> = (0..300).map(|k| k as f64 * 0.0105).collect();
        assert_eq!(run(&times), run(&times));
    }
}
