//! Stiff and extreme cases for the whole pipeline. Each states the correct
//! behaviour; all must stay finite, conserve volume to 1e-9 relative, keep
//! heights and expectations ≥ 0, and not panic.

mod common;

use chahan::fusion::{Fusion, FusionParams};
use chahan::pipeline::Pipeline;
use std::collections::HashMap;

use chahan::sim::pan::{GRAVITY, PanPose, pitch_roll};
use chahan::sim::params::Params;
use chahan::sim::{Scene, Simulator};
use common::*;
use nalgebra::{UnitQuaternion, Vector3};

/// The simulator's own invariant check (volumes adding up to the rice in
/// the scene, nothing negative or not finite).
fn check(sim: &Simulator) {
    if let Err(e) = sim.check_invariants() {
        panic!("step {}: {e}", sim.steps());
    }
}

/// Each particle's centre in the pan's frame, by id.
fn in_pan(sim: &Simulator) -> HashMap<u64, Vector3<f64>> {
    let pose = sim.pose();
    sim.particles()
        .iter()
        .map(|q| (q.id, pose.rotation.inverse_transform_vector(&(q.position - pose.position))))
        .collect()
}

/// No particle's centre went through the pan's bottom or a wall over the step.
fn check_no_particle_passes_through(sim: &Simulator, before: &HashMap<u64, Vector3<f64>>) {
    for (id, b) in in_pan(sim) {
        if let Some(&a) = before.get(&id) {
            assert!(!sim.pan().passes_through(a, b), "particle {id} went through the pan: {a:?} → {b:?}");
        }
    }
}

fn drive(scene: Scene, seconds: f64, motion: impl Fn(f64) -> PanPose) -> Simulator {
    let mut sim = Simulator::new(scene, 3).unwrap();
    let dt = sim.scene().dt;
    for k in 0..(seconds / dt).round() as usize {
        let before = in_pan(&sim);
        sim.step(&motion(k as f64 * dt));
        check(&sim);
        check_no_particle_passes_through(&sim, &before);
    }
    sim
}

fn accel(a: Vector3<f64>) -> PanPose {
    PanPose { acceleration: a, ..PanPose::default() }
}

#[test]
fn ten_g_and_more_sideways_throws_the_rice_over_the_wall() {
    let sim = drive(Scene::default(), 0.5, |_| accel(Vector3::new(12.0 * GRAVITY, 0.0, 0.0)));
    // the force on the rice is −a, 85° from the bottom's normal: the rice
    // runs to the −x wall and over it (most of it within 0.1 s, the last
    // crumbs as the avalanches bring them)
    let ps = sim.particles();
    // over the −x half of the rim, where the rice piles against the wall
    let wrong: Vec<_> = ps.iter().filter(|p| p.position.x >= 0.0).collect();
    assert!(!ps.is_empty() && wrong.is_empty(), "over the −x rim: {wrong:?}");
    let sim = drive(Scene::default(), 2.0, |_| accel(Vector3::new(12.0 * GRAVITY, 0.0, 0.0)));
    assert!(sim.totals().spilled > 0.9 * 1.2e-3, "{:?}", sim.totals());
    // the thesis's model has no spilling: it piles against the −x wall and stays in the pan
    let thesis = Scene { model: chahan::sim::params::Model::Thesis, ..Scene::default() };
    let sim = drive(thesis, 2.0, |_| accel(Vector3::new(12.0 * GRAVITY, 0.0, 0.0)));
    assert!(sim.heightfield().centroid().unwrap().x < -0.05);
    assert_eq!(sim.totals().spilled, 0.0);
}

#[test]
fn fifty_hertz_vibration_keeps_the_rice_in_the_pan() {
    let sim = drive(Scene::default(), 2.0, |t| {
        accel(Vector3::new(3.0 * GRAVITY * (std::f64::consts::TAU * 50.0 * t).sin(), 0.0, 0.0))
    });
    assert!((sim.totals().inner - 1.2e-3).abs() < 1e-12);
}

#[test]
fn a_2000_degree_per_second_spin_about_the_normal() {
    let sim = drive(Scene::default(), 2.0, |t| PanPose {
        rotation: UnitQuaternion::from_axis_angle(&Vector3::z_axis(), 2000f64.to_radians() * t),
        ..PanPose::default()
    });
    // spinning about its own normal leaves the rice where it is (no inertial force of rotation)
    assert!((sim.totals().inner - 1.2e-3).abs() < 1e-12);
}

#[test]
fn the_force_flipping_sign_every_step() {
    let flips = std::cell::Cell::new(false);
    let sim = drive(Scene::default(), 2.0, |_| {
        flips.set(!flips.get());
        accel(Vector3::new(if flips.get() { 30.0 } else { -30.0 }, 0.0, if flips.get() { -25.0 } else { 5.0 }))
    });
    // every other step the pan falls faster than gravity: the rice goes up and lands again
    assert!(sim.conversions().inner_to_upper > 0);
}

#[test]
fn upside_down_for_a_long_time_everything_falls_out() {
    let sim = drive(Scene::default(), 10.0, |_| PanPose::tilted(std::f64::consts::PI, 0.0));
    let t = sim.totals();
    assert_eq!((t.inner, t.upper), (0.0, 0.0));
    assert!((t.spilled - 1.2e-3).abs() < 1e-12, "{t:?}");
}

#[test]
fn held_vertical_all_the_rice_pours_over_the_low_rim() {
    let vertical = |_| PanPose::tilted(0.5 * std::f64::consts::PI, 0.0);
    let early = drive(Scene::default(), 0.2, vertical);
    // pitch +90° about x: the force lies in the bottom plane toward −y, so
    // nothing is thrown up (F·n ≤ 0); the low wall at −y is now the floor of
    // a pan with no lid, and the rice leaves over its rim, falling
    assert_eq!(early.conversions().inner_to_upper, 0);
    let ps = early.particles();
    assert!(!ps.is_empty() && ps.iter().all(|p| p.position.z < 0.0), "falling below the pan");
    let sim = drive(Scene::default(), 3.0, vertical);
    let t = sim.totals();
    // all of it, but for rounding's crumbs
    assert!(t.inner + t.upper + t.outer < 1e-9 * 1.2e-3, "{t:?}");
    assert!((t.spilled - 1.2e-3).abs() < 1e-12, "{t:?}");
}

#[test]
fn flipped_back_while_the_rice_is_in_the_air() {
    let sim = drive(Scene::default(), 3.0, |t| {
        let mut p = toss(t);
        if (0.35..0.6).contains(&t) {
            p.rotation = pitch_roll(std::f64::consts::PI * ((t - 0.35) / 0.25), 0.0);
        } else if t >= 0.6 {
            p.rotation = pitch_roll(0.0, 0.0);
        }
        p
    });
    assert_eq!(sim.totals().upper, 0.0, "the field is empty in the end");
}

#[test]
fn steps_of_one_thirtieth_and_one_two_thousandth_of_a_second() {
    for dt in [1.0 / 30.0, 1.0 / 2000.0] {
        let sim = drive(Scene { dt, ..Scene::default() }, 1.5, toss);
        // the toss still goes up and comes back
        assert_eq!(sim.conversions().inner_to_upper, 1, "dt {dt}");
        assert!((sim.totals().inner - 1.2e-3).abs() < 1e-6, "dt {dt}: {:?}", sim.totals());
    }
}

#[test]
fn a_two_second_gap_then_a_burst_of_equal_timestamps() {
    let sim = Simulator::new(Scene::default(), 1).unwrap();
    let mut p = Pipeline::new(sim, FusionParams::default(), None);
    let mut s = wiimote::Sample::from_values(0.0, [0.0, 0.0, 1.0], Some([0.0; 3]));
    let mut steps = 0;
    for k in 0..100 {
        s.t = k as f64 * 0.01;
        p.push(&s, &mut |_| steps += 1);
    }
    for _ in 0..50 {
        s.t = 3.0; // after a 2 s gap, 50 samples with one timestamp
        p.push(&s, &mut |_| steps += 1);
    }
    let summary = p.finish(&mut |_| steps += 1);
    assert_eq!(summary.dropouts, 1);
    assert!((summary.longest_gap_s - 2.01).abs() < 1e-9);
    assert_eq!(steps as u64, summary.steps);
    assert!((summary.duration_s - 3.0).abs() < 1e-9, "the gap was bridged step by step");
    check(p.sim());
}

#[test]
fn an_empty_pan() {
    let sim = drive(Scene { rice_volume: 0.0, ..Scene::default() }, 1.5, toss);
    assert_eq!(sim.totals().sum(), 0.0);
    assert_eq!(sim.conversions().inner_to_upper, 0);
}

#[test]
fn a_tiny_amount_of_rice() {
    let sim = drive(Scene { rice_volume: 1e-9, ..Scene::default() }, 1.5, toss);
    assert_eq!(sim.conversions().inner_to_upper, 1, "a grain's worth still flies");
    assert!((sim.totals().inner - 1e-9).abs() < 1e-18);
}

#[test]
fn all_the_rice_in_one_cell() {
    let scene = Scene::default();
    let mut sim = Simulator::new(scene, 1).unwrap();
    let centre = sim.heightfield().n() * sim.heightfield().n() / 2;
    sim.pile_pan_rice_in(centre);
    let dt = sim.scene().dt;
    for k in 0..600 {
        let t = k as f64 * dt;
        sim.step(&if t < 1.0 { tilt(0.3) } else { toss(t - 1.0) });
        check(&sim);
    }
    // a 5 m column: it slid, flew and came back
    assert!(sim.conversions().inner_to_upper >= 1);
}

#[test]
fn more_rice_than_the_pan_holds() {
    // 10 L: a mean height of 12 cm in a pan 6.6 cm deep
    let sim = drive(Scene { rice_volume: 0.01, ..Scene::default() }, 1.5, toss);
    let t = sim.totals();
    assert!((t.sum() - 0.01).abs() < 1e-11);
    // what the pan cannot hold below its rim overflowed at the start
    let capacity = sim.heightfield().inside_cells().len() as f64 * sim.heightfield().l().powi(2) * 0.066;
    assert!((t.overflow - (0.01 - capacity)).abs() < 1e-12, "{t:?}");
    assert_eq!(sim.conversions().inner_to_upper, 1);
}

#[test]
fn grids_of_three_and_eighty_one() {
    let tiny = drive(Scene { heightfield_cells: 1, field_layers: 3, ..Scene::default() }, 1.5, toss);
    assert_eq!(tiny.field().unwrap().dims(), [3, 3, 3]);
    let big = drive(Scene { heightfield_cells: 79, field_layers: 81, ..Scene::default() }, 0.6, toss);
    assert_eq!(big.field().unwrap().dims(), [81, 81, 81]);
    assert_eq!(big.conversions().inner_to_upper, 1);
}

#[test]
fn parameter_extremes() {
    let cases: Vec<(&str, Params)> = vec![
        ("no friction", Params { mu: 0.0, mu_kinetic: 0.0, ..Params::default() }),
        ("huge friction", Params { mu: 1e6, mu_kinetic: 1e6, bed_friction_deg: Some(30.0), ..Params::default() }),
        ("beta 0", Params { beta: 0.0, ..Params::default() }),
        ("beta 4", Params { beta: 4.0, ..Params::default() }),
        ("tiny gamma", Params { gamma: 1e-9, ..Params::default() }),
        ("large gamma", Params { gamma: 0.1, ..Params::default() }),
        ("T 0", Params { t: 0.0, ..Params::default() }),
        ("T 1 m", Params { t: 1.0, ..Params::default() }),
        ("D 1", Params { detail: 1, ..Params::default() }),
        ("D 64", Params { detail: 64, ..Params::default() }),
    ];
    for (name, params) in cases {
        let scene = Scene { params: params.clone(), ..Scene::default() };
        let sim = drive(scene, 1.5, |t| if t < 0.5 { tilt(0.35) } else { toss(t - 0.5) });
        let snapshot = sim.snapshot();
        assert!(snapshot.field_cells.iter().all(|(_, v)| v.is_finite() && *v >= 0.0), "{name}");
        if name == "huge friction" || name == "T 0" {
            // nothing slides: the bed holds the rice at 20° (granular), the
            // lattice has no cylinder (the thesis's model)
            let model = if name == "T 0" { chahan::sim::Model::Thesis } else { chahan::sim::Model::Granular };
            let g = Simulator::new(Scene { params, model, ..Scene::default() }, 3).unwrap();
            let mut g = g;
            for _ in 0..120 {
                g.step(&tilt(0.35));
            }
            assert!(g.heightfield().centroid().unwrap().norm() < 1e-9, "{name}");
        }
    }
}

#[test]
fn stiff_fusion_settings_stay_stable() {
    // a low-pass of 0.1 ms at 100 Hz, and a translation time constant of 1 ms at 30 Hz
    for (params, dt) in [
        (FusionParams { accel_time_constant: 1e-4, calm_time_constant: 1e-4, ..FusionParams::default() }, 0.01),
        (FusionParams { translation_time_constant: 0.001, ..FusionParams::default() }, 1.0 / 30.0),
    ] {
        let mut f = Fusion::new(params, None);
        let mut last = None;
        for k in 0..3000 {
            let t = k as f64 * dt;
            let a = [0.3 * (5.0 * t).sin(), 0.0, 1.0];
            let s = wiimote::Sample::from_values(t, a, Some([0.5 * (3.0 * t).cos(), 0.0, 0.0]));
            last = f.update(&s);
        }
        let p = last.unwrap();
        assert!(p.up.iter().chain(p.pose.position.iter()).all(|v| v.is_finite()));
        assert!((p.up.norm() - 1.0).abs() < 1e-9);
        assert!(p.pose.position.norm() < 1.0);
    }
}
