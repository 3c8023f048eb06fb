//! Scripted pan motions and a runner shared by the simulator's tests.
#![allow(dead_code)]

use chahan::sim::pan::{GRAVITY, PanPose, pitch_roll};
use chahan::sim::{Scene, Simulator, Totals};
use nalgebra::Vector3;

/// One sample of a run.
#[derive(Debug, Clone, Copy)]
pub struct Row {
    pub t: f64,
    pub totals: Totals,
    pub com: Option<Vector3<f64>>,
}

/// Runs `seconds` of `motion` and records every step.
pub fn run(sim: &mut Simulator, motion: impl Fn(f64) -> PanPose, seconds: f64) -> Vec<Row> {
    let dt = sim.scene().dt;
    let steps = (seconds / dt).round() as usize;
    (0..steps)
        .map(|s| {
            let t = s as f64 * dt;
            sim.step(&motion(t));
            Row { t: t + dt, totals: sim.totals(), com: sim.centre_of_mass() }
        })
        .collect()
}

/// A simulator for the default scene with a step.
pub fn sim_with_dt(dt: f64) -> Simulator {
    Simulator::new(Scene { dt, ..Scene::default() }, 7).unwrap()
}

/// Vertical motion with a piecewise-constant acceleration profile
/// `[(duration, acceleration)]` after `start` seconds at rest.
pub fn vertical(start: f64, phases: &[(f64, f64)], t: f64) -> PanPose {
    let mut pose = PanPose::default();
    let (mut t0, mut v, mut z) = (start, 0.0, 0.0);
    if t < start {
        return pose;
    }
    for &(d, a) in phases {
        if t < t0 + d {
            let s = t - t0;
            pose.acceleration = Vector3::new(0.0, 0.0, a);
            pose.velocity = Vector3::new(0.0, 0.0, v + a * s);
            pose.position = Vector3::new(0.0, 0.0, z + v * s + 0.5 * a * s * s);
            return pose;
        }
        z += v * d + 0.5 * a * d * d;
        v += a * d;
        t0 += d;
    }
    pose.position = Vector3::new(0.0, 0.0, z);
    pose
}

/// A toss: up at 2 g for 0.1 s, then braked at 3 g until still, from t = 0.2 s.
pub fn toss(t: f64) -> PanPose {
    let v = 2.0 * GRAVITY * 0.1;
    vertical(0.2, &[(0.1, 2.0 * GRAVITY), (v / (3.0 * GRAVITY), -3.0 * GRAVITY)], t)
}

/// Tosses every `period` seconds.
pub fn tosses(period: f64, t: f64) -> PanPose {
    toss(t % period)
}

/// Turning the pan over about x in `seconds`, then holding it upside down.
pub fn flip(seconds: f64, t: f64) -> PanPose {
    PanPose::tilted((t / seconds).min(1.0) * std::f64::consts::PI, 0.0)
}

/// A steady roll about y.
pub fn tilt(roll: f64) -> PanPose {
    PanPose { rotation: pitch_roll(0.0, roll), ..PanPose::default() }
}
