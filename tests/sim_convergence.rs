//! Halving the step converges to the same motion (the thesis's per-frame
//! rules rewritten with an explicit `dt`).

mod common;

use common::*;
use nalgebra::Vector3;

/// Centre-of-mass trajectory sampled every 1/120 s.
fn trajectory(dt: f64, motion: fn(f64) -> chahan::sim::pan::PanPose, seconds: f64) -> Vec<Vector3<f64>> {
    let mut sim = sim_with_dt(dt);
    let rows = run(&mut sim, motion, seconds);
    let every = (1.0 / 120.0 / dt).round() as usize;
    rows.iter().skip(every - 1).step_by(every).map(|r| r.com.unwrap_or_default()).collect()
}

fn rms(a: &[Vector3<f64>], b: &[Vector3<f64>]) -> f64 {
    let n = a.len().min(b.len());
    ((0..n).map(|i| (a[i] - b[i]).norm_squared()).sum::<f64>() / n as f64).sqrt()
}

fn errors(motion: fn(f64) -> chahan::sim::pan::PanPose, seconds: f64) -> Vec<f64> {
    let reference = trajectory(1.0 / 960.0, motion, seconds);
    [120.0, 240.0, 480.0].iter().map(|&hz| rms(&trajectory(1.0 / hz, motion, seconds), &reference)).collect()
}

fn tilt_then_back(t: f64) -> chahan::sim::pan::PanPose {
    let roll = if t < 1.0 { 20f64.to_radians() * t } else { 20f64.to_radians() * (2.0 - t).max(-1.0) };
    tilt(roll)
}

#[test]
fn a_toss_converges_as_dt_shrinks() {
    let e = errors(toss, 1.2);
    println!("toss: CoM RMS difference to dt = 1/960 s: {e:?} (dt = 1/120, 1/240, 1/480)");
    assert!(e[0] > e[1] && e[1] > e[2], "{e:?}");
    assert!(e[2] < 2e-3, "{e:?}");
}

#[test]
fn sliding_converges_as_dt_shrinks() {
    let e = errors(tilt_then_back, 3.0);
    println!("tilt: CoM RMS difference to dt = 1/960 s: {e:?} (dt = 1/120, 1/240, 1/480)");
    assert!(e[0] > e[1] && e[1] > e[2], "{e:?}");
    assert!(e[2] < 2e-3, "{e:?}");
}
