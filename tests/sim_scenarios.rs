//! The simulator driven by scripted pan motions (no device): what each
//! motion must do to the rice.

mod common;

use chahan::sim::pan::{GRAVITY, PanPose};
use chahan::sim::particles::Particle;
use chahan::sim::{Regions, Scene, Simulator};
use common::*;
use nalgebra::Vector3;

const RICE: f64 = 1.2e-3;

fn drift(rows: &[Row]) -> f64 {
    rows.iter().map(|r| (r.totals.sum() - RICE).abs() / RICE).fold(0.0, f64::max)
}

#[test]
fn a_steady_tilt_moves_the_rice_downhill_and_piles_it_at_the_low_wall() {
    let mut sim = sim_with_dt(1.0 / 240.0);
    // past the bed's friction angle (30°): rolled +36° about y, the +x side is low
    let rows = run(&mut sim, |_| tilt(36f64.to_radians()), 3.0);
    let com = rows.last().unwrap().com.unwrap();
    assert!(com.x > 0.07, "centroid moved downhill: {com:?}");
    let hf = sim.heightfield();
    let low: f64 = hf.inside_cells().iter().filter(|&&c| hf.centre(c).x > 0.08).map(|&c| hf.heights()[c]).sum();
    let all: f64 = hf.inside_cells().iter().map(|&c| hf.heights()[c]).sum();
    // (the granular surface stops sliding once it lies level against the force,
    // within friction: a pile that leans on the low wall, not a wall of rice)
    assert!(low / all > 0.45, "{:.0}% of the rice lies within 8 cm of the low wall", 100.0 * low / all);
    assert!(hf.heights().iter().all(|&f| f <= 0.066), "no column above the wall");
    // and it stopped there: the last second moved the centroid by under 5 mm
    let before = rows[rows.len() - 240].com.unwrap();
    assert!((com - before).norm() < 0.005);
    assert!(drift(&rows) < 1e-12);
    assert_eq!(sim.totals().upper, 0.0);
}

#[test]
fn below_static_friction_a_slight_tilt_moves_nothing() {
    let mut sim = sim_with_dt(1.0 / 240.0);
    let before = sim.heightfield().heights().to_vec();
    run(&mut sim, |_| tilt(5f64.to_radians()), 1.0);
    assert_eq!(sim.heightfield().heights(), before);
}

#[test]
fn a_toss_sends_all_the_rice_up_and_catches_it_again() {
    let mut sim = sim_with_dt(1.0 / 240.0);
    let rows = run(&mut sim, toss, 1.5);
    let peak_air = rows.iter().map(|r| r.totals.upper + r.totals.outer).fold(0.0, f64::max);
    assert!(peak_air > 0.99 * RICE, "all of it went up: {peak_air}");
    let end = rows.last().unwrap().totals;
    assert!((end.inner - RICE).abs() < 1e-9 * RICE, "all of it landed: {end:?}");
    assert_eq!(sim.conversions().inner_to_upper, 1);
    assert!(sim.conversions().upper_to_inner > 0);
    // it flew: the centre of mass rose by more than 8 cm above the (resting) pan
    let top = rows.iter().filter_map(|r| r.com).map(|c| c.z).fold(f64::MIN, f64::max);
    assert!(top > 0.08, "apex {top}");
    assert!(drift(&rows) < 1e-12);
    assert!(sim.upper().is_none() && sim.field().unwrap().is_empty());
}

#[test]
fn repeated_tosses_each_leave_and_return() {
    let mut sim = sim_with_dt(1.0 / 240.0);
    let rows = run(&mut sim, |t| tosses(1.2, t), 4.8);
    assert_eq!(sim.conversions().inner_to_upper, 4, "four tosses");
    assert!((rows.last().unwrap().totals.inner - RICE).abs() < 1e-6 * RICE);
    assert!(drift(&rows) < 1e-12);
}

#[test]
fn turning_the_pan_over_empties_it_onto_the_floor() {
    let mut sim = sim_with_dt(1.0 / 240.0);
    // 3 s: turning with the pan, the field's rice spreads over more cells, and the
    // relaxation toward the exit face (its rate falls with the cells held) drains the
    // last few cm³ over a further second
    let rows = run(&mut sim, |t| flip(0.5, t), 3.0);
    // once the pan passes 90° the force points out of it: within 0.3 s of
    // that (t = 0.25 s) no rice is left inside
    let gone = rows.iter().find(|r| r.totals.inner == 0.0).map(|r| r.t).unwrap();
    assert!(gone < 0.55, "inner empty at {gone} s");
    let end = rows.last().unwrap().totals;
    assert!(end.spilled > 0.999 * RICE, "{end:?}");
    assert!(sim.conversions().upper_to_outer > 0);
    assert!(drift(&rows) < 1e-12);
    // what fell lies on the table, all of it, under the pan (turned over about
    // x: the rice pours out toward ±y, within the pan's reach)
    let table = sim.table();
    assert!((table.volume() - end.spilled).abs() < 1e-12 * RICE, "{} of {}", table.volume(), end.spilled);
    let patches = table.patches();
    assert!(patches.iter().all(|(c, _)| c.norm() < 0.4), "{patches:?}");
    let centre = table.centre().unwrap();
    assert!(centre.norm() < 0.15, "{centre}");
    // spread over more than a few grains' patches, not one heap
    assert!(patches.len() > 20, "{} patches", patches.len());
}

#[test]
fn particles_dropped_from_above_convert_and_land_in_the_pan() {
    let scene = Scene { rice_volume: 0.0, ..Scene::default() };
    let mut sim = Simulator::new(scene, 3).unwrap();
    let drop: Vec<Particle> = (0..20)
        .map(|k| Particle {
            position: Vector3::new(0.01 * (k % 5) as f64 - 0.02, 0.01 * (k / 5) as f64 - 0.02, 0.5),
            velocity: Vector3::zeros(),
            volume: 2e-5,
            radius: 0.01,
            id: 0,
        })
        .collect();
    sim.add_particles(drop);
    let total = 20.0 * 2e-5;
    let rows = run(&mut sim, |_| PanPose::default(), 1.5);
    assert_eq!(sim.conversions().outer_to_upper, 20);
    let end = rows.last().unwrap().totals;
    assert!((end.inner - total).abs() < 1e-9 * total, "{end:?}");
    assert_eq!(end.spilled, 0.0);
    // landed near where they fell (within 3 cm of the centre)
    let g = sim.heightfield().centroid().unwrap();
    assert!(g.norm() < 0.03, "{g:?}");
    assert!(rows.iter().all(|r| (r.totals.sum() - total).abs() < 1e-12 * total));
}

#[test]
fn a_sideways_jerk_while_the_rice_is_up_throws_some_out() {
    let mut sim = sim_with_dt(1.0 / 240.0);
    // the toss, then at t = 0.4 s (rice rising) the pan jerks +x at 4 g for 0.15 s
    let motion = |t: f64| {
        let mut p = toss(t);
        if (0.4..0.55).contains(&t) {
            p.acceleration.x = 4.0 * GRAVITY;
            p.velocity.x = 4.0 * GRAVITY * (t - 0.4);
        } else if t >= 0.55 {
            p.velocity.x = 0.6 * GRAVITY;
        }
        p
    };
    let rows = run(&mut sim, motion, 2.0);
    assert!(sim.conversions().upper_to_outer > 0, "particles left through a conversion region");
    let end = rows.last().unwrap().totals;
    assert!(end.spilled > 0.05 * RICE, "some fell out: {end:?}");
    assert!(end.spilled < RICE, "not all: {end:?}");
    assert!(drift(&rows) < 1e-12);
    // the pan went on at 5.9 m/s along +x; the rice it left behind kept the
    // little horizontal speed it had and lies on the table near where it flew
    let table = sim.table();
    assert!((table.volume() - end.spilled).abs() < 1e-12 * RICE);
    let centre = table.centre().unwrap();
    assert!(centre.norm() < 0.25, "{centre}");
}

#[test]
fn a_tilt_only_scene_allocates_no_field_or_particles() {
    let scene = Scene { regions: Regions { upper: false, outer: false }, ..Scene::default() };
    let mut sim = Simulator::new(scene.clone(), 1).unwrap();
    assert!(sim.field().is_none() && !sim.has_outer());
    let rows = run(&mut sim, |t| flip(0.5, t), 1.0);
    // without an upper region the rice cannot be thrown up; it pours over
    // the rim as the pan turns past the vertical and, with no outer region,
    // counts as spilled at once
    let end = rows.last().unwrap().totals;
    assert!(end.spilled > 0.5 * RICE && end.outer == 0.0 && end.upper == 0.0, "{end:?}");
    assert!(drift(&rows) < 1e-12);
    // the thesis's model keeps it all in the pan
    let thesis = Scene { model: chahan::sim::params::Model::Thesis, ..scene };
    let mut sim = Simulator::new(thesis, 1).unwrap();
    let rows = run(&mut sim, |t| flip(0.5, t), 1.0);
    assert!((rows.last().unwrap().totals.inner - RICE).abs() < 1e-12);
}

#[test]
fn the_same_seed_and_motion_give_bit_identical_state() {
    let go = || {
        let mut sim = Simulator::new(Scene::default(), 11).unwrap();
        let rows = run(
            &mut sim,
            |t| {
                let mut p = tosses(0.9, t);
                p.acceleration.y = 30.0 * (7.0 * t).sin();
                p
            },
            2.0,
        );
        (
            rows.iter().map(|r| r.totals.sum().to_bits() ^ r.totals.inner.to_bits()).collect::<Vec<_>>(),
            sim.heightfield().heights().to_vec(),
            sim.conversions(),
        )
    };
    let (a, b) = (go(), go());
    assert_eq!(a.0, b.0);
    assert_eq!(a.1, b.1);
    assert_eq!(a.2, b.2);
}

#[test]
fn the_flow_on_two_threads_moves_the_rice_exactly_as_on_one() {
    // 81²: enough faces for the pass to be cut over threads; a pan rocked
    // ±40° at 1.5 Hz keeps the rice sliding from wall to wall
    let run = |threads: usize| {
        let mut scene = Scene { heightfield_cells: 81, field_layers: 83, ..Scene::default() };
        scene.params.threads = threads;
        let mut sim = Simulator::new(scene, 1).unwrap();
        let mut fastest = 0.0f64;
        for k in 0..240 {
            let t = k as f64 / 240.0;
            let info = sim.step(&tilt(40f64.to_radians() * (std::f64::consts::TAU * 1.5 * t).sin()));
            fastest = fastest.max(info.inner.max_speed);
        }
        (sim.heightfield().heights().to_vec(), sim.totals(), fastest)
    };
    let (one, two) = (run(1), run(2));
    assert!(one.2 > 0.1, "the rice slid: {} m/s", one.2);
    assert_eq!(one.0.len(), two.0.len());
    assert!(one.0.iter().zip(&two.0).all(|(a, b)| a.to_bits() == b.to_bits()), "heights differ");
    assert_eq!(one.1, two.1);
    assert_eq!(one.2.to_bits(), two.2.to_bits());
}
