//! Rice in the air flies like rice (issue 13): one consistent pan motion,
//! flight in the world frame, results independent of the step.

mod common;

use std::path::{Path, PathBuf};

use chahan::experiments::{MIN_TOSS_HEIGHT, TossLog};
use chahan::pipeline::Pipeline;
use chahan::replay::{Prepared, ReplayOptions};
use chahan::sim::pan::{GRAVITY, PanPose, pitch_roll};
use chahan::sim::{Scene, Simulator};
use common::*;
use nalgebra::Vector3;

const ALL: [&str; 6] = ["slide", "tosses", "throw-out", "flip", "shake", "spin"];

fn bundled(name: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("recordings").join(format!("{name}.jsonl"))
}

/// Replays a bundled recording at step `dt`, calling `each` after every step.
fn replay_steps(name: &str, dt: f64, each: &mut dyn FnMut(&Pipeline)) {
    let path = bundled(name);
    let rec = chahan::recording::read(&path).unwrap();
    let mut prepared = Prepared::new(&rec, &path, &ReplayOptions::default(), false).unwrap();
    prepared.scene.sim.dt = dt;
    let mut p = prepared.pipeline().unwrap();
    for s in &prepared.samples {
        while p.step_before(s.t, &mut |_| {}) {
            each(&p);
        }
        p.push(s, &mut |_| {});
    }
}

#[test]
fn the_pan_s_acceleration_is_the_change_of_its_velocity_while_it_moves_in_every_recording() {
    for name in ALL {
        let dt = 1.0 / 240.0;
        let (mut last, mut worst, mut farthest, mut steps) = (None::<PanPose>, 0.0f64, 0.0f64, 0);
        let (mut still, mut homing) = (0, 0.0f64);
        replay_steps(name, dt, &mut |p| {
            let pose = *p.sim().pose();
            if let Some(l) = last {
                // the remote still: the pan at rest (its velocity's error
                // dropped); moving: the velocity's change is the acceleration
                if pose.velocity == Vector3::zeros() && pose.acceleration == Vector3::zeros() {
                    still += 1;
                } else {
                    worst = worst.max(((pose.velocity - l.velocity) / dt - pose.acceleration).norm());
                }
                // beyond its motion the position only returns home after a
                // stillness (a correction of the estimate, not a motion the
                // rice feels), without a jump
                let dp = pose.position - l.position - l.velocity * dt - pose.acceleration * (0.5 * dt * dt);
                homing = homing.max(dp.norm());
            }
            farthest = farthest.max(pose.position.norm());
            steps += 1;
            last = Some(pose);
        });
        println!(
            "{name}: |Δv/dt − a| ≤ {worst:.1e} m/s², |p| ≤ {farthest:.3} m over {steps} steps; \
             still in {still}, the way home ≤ {:.2} mm per step",
            homing * 1e3
        );
        assert!(steps > 1000, "{name}: {steps} steps");
        // (`home_speed`, 2 m/s, is 8.3 mm per step)
        assert!(homing < 8.5e-3, "{name}: the pan jumped {homing} m home in a step");
        assert!(worst <= 1e-9, "{name}: |Δv/dt − a| up to {worst} m/s²");
        assert!(farthest < 0.3, "{name}: the pan drifted {farthest} m from rest");
    }
}

/// The world position and velocity of the upper group's centre.
fn group_in_world(sim: &Simulator) -> Option<(Vector3<f64>, Vector3<f64>)> {
    let (up, pose) = (sim.upper()?, sim.pose());
    Some((pose.rotation * up.ellipsoid.centre + pose.position, pose.rotation * up.velocity + pose.velocity))
}

#[test]
fn rice_released_at_rest_with_the_pan_flies_as_a_free_particle_until_it_is_caught() {
    let dt = 1.0 / 240.0;
    let g = Vector3::new(0.0, 0.0, -GRAVITY);
    // per flight: where and when it left the pan, and how it has done so far
    let (mut release, mut worst, mut flown, mut throws) = (None, 0.0f64, 0.0f64, 0);
    replay_steps("tosses", dt, &mut |p| {
        let sim = p.sim();
        // a new throw (the last group flies on as particles) starts afresh
        if sim.conversions().inner_to_upper != throws {
            throws = sim.conversions().inner_to_upper;
            release = None;
        }
        let gamma = sim.scene().params.gamma;
        // caught: the centre is back at the bottom (3.22 puts it γ above)
        let flying = group_in_world(sim).filter(|_| sim.upper().unwrap().ellipsoid.centre.z > 2.0 * gamma);
        let Some((x, v)) = flying else {
            release = None;
            return;
        };
        let (x0, v0, t0) = *release.get_or_insert((x, v, sim.time()));
        let t = sim.time() - t0;
        if t <= 0.3 {
            worst = worst.max((x - (x0 + v0 * t + g * (0.5 * t * t))).norm());
            flown = flown.max(t);
        }
    });
    println!("the group's centre against a free particle: {worst:.2e} m over {flown:.3} s");
    assert!(flown > 0.1, "the rice flew {flown} s");
    assert!(worst < 1e-3, "{worst} m off the free particle's path over {flown} s");
}

/// Particles per simulated second and the transition plate's on-time (s)
/// of a replay at step `dt`.
fn per_second(name: &str, dt: f64) -> (f64, f64) {
    let (mut plate, mut end) = (0.0, (0, 0.0));
    replay_steps(name, dt, &mut |p| {
        let sim = p.sim();
        if sim.last_step().inner.plate {
            plate += dt;
        }
        end = (sim.conversions().upper_to_outer, sim.time());
    });
    (end.0 as f64 / end.1, plate)
}

#[test]
fn particles_per_second_and_the_plate_do_not_depend_on_the_step() {
    let mut off = Vec::new();
    for name in ["tosses", "throw-out", "spin"] {
        let (particles, plate) = per_second(name, 1.0 / 960.0);
        for hz in [120.0, 240.0, 480.0] {
            let (q, l) = per_second(name, 1.0 / hz);
            println!("{name} 1/{hz} s: {q:.1} particles/s ({particles:.1} at 1/960 s), plate {l:.3} s ({plate:.3})");
            if (q - particles).abs() > 0.1 * particles || (l - plate).abs() > 0.1 * plate {
                off.push(format!(
                    "{name} at 1/{hz} s: {q:.1} particles/s vs {particles:.1}, plate {l:.3} s vs {plate:.3}"
                ));
            }
        }
    }
    assert!(off.is_empty(), "{off:?}");
}

/// A toss high enough to leave through the top of the field.
fn high_toss(t: f64) -> PanPose {
    let v = 4.0 * GRAVITY * 0.1;
    vertical(0.2, &[(0.1, 4.0 * GRAVITY), (v / (4.0 * GRAVITY), -4.0 * GRAVITY)], t)
}

#[test]
fn no_rice_leaves_the_field_twice_in_one_toss() {
    for dt in [1.0 / 120.0, 1.0 / 960.0] {
        let mut sim = sim_with_dt(dt);
        let mut emitted = 0.0;
        for k in 0..(1.5 / dt).round() as usize {
            sim.step(&high_toss(k as f64 * dt));
            emitted += sim.last_step().emitted;
        }
        assert_eq!(sim.conversions().inner_to_upper, 1, "dt {dt}");
        assert!(emitted > 0.5 * 1.2e-3, "dt {dt}: the rice left the field ({emitted} m³)");
        assert!(emitted <= 1.2e-3 * (1.0 + 1e-9), "dt {dt}: {emitted} m³ left a field thrown 1.2e-3 m³");
    }
}

/// A toss (up at 2.5 g for 0.1 s, braked at 3 g), the pan rolled by
/// `roll_deg` about its centre between 0.45 and 0.55 s, while the rice flies
/// 15 to 20 cm above it.
fn rolled_toss(roll_deg: f64, t: f64) -> PanPose {
    let v = 2.5 * GRAVITY * 0.1;
    let s = ((t - 0.45) / 0.1).clamp(0.0, 1.0);
    let roll = (roll_deg * s * s * (3.0 - 2.0 * s)).to_radians();
    PanPose {
        rotation: pitch_roll(0.0, roll),
        ..vertical(0.2, &[(0.1, 2.5 * GRAVITY), (v / (3.0 * GRAVITY), -3.0 * GRAVITY)], t)
    }
}

/// The largest distance (m) of the rice's centre of mass from the free-fall
/// parabola of its launch, while nearly all of it flies (in the field, or as
/// particles where the turning field leaves it) and the group is clear of
/// the pan (4 cm above its bottom). The grains' scatter is off: over half a
/// second of flight it spreads the group ±5 cm in height, and the rolled
/// pan's rim then meets its lowest grains, which is right but is not what
/// this measures (the frame the rice flies in).
fn distance_to_free_fall(roll_deg: f64) -> f64 {
    let mut scene = Scene { dt: 1.0 / 240.0, ..Scene::default() };
    scene.params.launch_scatter = 0.0;
    let mut sim = Simulator::new(scene, 7).unwrap();
    let dt = sim.scene().dt;
    let g = Vector3::new(0.0, 0.0, -GRAVITY);
    let (mut launch, mut worst, mut flown) = (None, 0.0f64, 0.0);
    for k in 0..(1.5 / dt).round() as usize {
        sim.step(&rolled_toss(roll_deg, k as f64 * dt));
        let pose = *sim.pose();
        let flying = sim.centre_of_mass().zip(sim.upper());
        let clear = flying.filter(|(_, up)| sim.totals().inner < 0.01 * 1.2e-3 && up.ellipsoid.centre.z > 0.04);
        let Some((com, up)) = clear else {
            // a flight ends; one of a few steps (the force flickering at the throw) starts again
            if flown > 0.1 {
                break;
            }
            (launch, worst, flown) = (None, 0.0, 0.0);
            continue;
        };
        let (x0, v0, t0) =
            *launch.get_or_insert_with(|| (com, pose.rotation * up.velocity + pose.velocity, sim.time()));
        let s = sim.time() - t0;
        worst = worst.max((com - (x0 + v0 * s + g * (0.5 * s * s))).norm());
        flown = s;
    }
    assert!(flown > 0.3, "flew {flown} s");
    worst
}

#[test]
fn a_roll_of_the_pan_in_mid_flight_leaves_the_rice_on_its_parabola() {
    let level = distance_to_free_fall(0.0);
    let rolled = distance_to_free_fall(30.0);
    println!("distance to free fall: level {level:.4} m, rolled 30° {rolled:.4} m");
    assert!(rolled <= level + 0.002, "rolled {rolled} m vs level {level} m");
}

/// A toss 3 cm high (up at 1.5 g for 0.05 s, braked at 3 g) with the pan
/// moving sideways at `side` m/s until just after the throw and braked to
/// rest in 30 ms: the rice flies on sideways and comes down away from where
/// it was thrown.
fn side_toss(side: f64, t: f64) -> PanPose {
    let v = 1.5 * GRAVITY * 0.05;
    let mut pose = vertical(0.2, &[(0.05, 1.5 * GRAVITY), (v / (3.0 * GRAVITY), -3.0 * GRAVITY)], t);
    let (stop, brake) = (0.26, 0.03);
    let s = ((t - stop) / brake).clamp(0.0, 1.0);
    pose.position.x = side * (t.min(stop) + brake * (s - 0.5 * s * s));
    pose.velocity.x = side * (1.0 - s);
    pose.acceleration.x = if (stop..stop + brake).contains(&t) { -side / brake } else { 0.0 };
    pose
}

/// [`side_toss`] at `dt` on `n²` cells of a third of the rice heaped in a
/// mound 8 cm across in the middle of the pan (so that where it comes down
/// lies within the pan): its log and the simulator at the end.
fn logged_toss(n: usize, dt: f64, side: f64) -> (TossLog, Simulator) {
    let scene = Scene { dt, heightfield_cells: n, field_layers: n + 2, rice_volume: 4e-4, ..Scene::default() };
    let ratio = scene.params.deposit_height_ratio;
    let mut sim = Simulator::new(scene, 7).unwrap();
    sim.gather_pan_rice(nalgebra::Vector2::zeros(), 0.08, ratio);
    let mut log = TossLog::default();
    for k in 0..(1.0 / dt).round() as usize {
        sim.step(&side_toss(side, k as f64 * dt));
        log.observe(&sim);
    }
    (log, sim)
}

#[test]
fn a_toss_spreads_in_height_as_it_flies_and_lands_where_it_comes_down() {
    let side = 0.3;
    for (n, dt) in [(21, 1.0 / 240.0), (41, 1.0 / 240.0), (21, 1.0 / 960.0)] {
        let (log, sim) = logged_toss(n, dt, side);
        let tosses: Vec<_> = log.scored(4e-4, 0.5).collect();
        assert_eq!(tosses.len(), 1, "{n}² at {dt}: {:?}", log.tosses);
        let toss = tosses[0];
        let growth = toss.spread_growth().unwrap();
        let offset = toss.landing_offset().unwrap_or_else(|| panic!("{toss:?} {:?}", sim.totals()));
        println!(
            "{n}² at 1/{:.0} s: rose {:.3} m, spread {:.4} → {:.4} m (×{growth:.2}), landed {offset:.4} m from the parabola",
            1.0 / dt,
            toss.rise(),
            toss.launch_spread,
            toss.apex.unwrap().2,
        );
        assert!(toss.rise() > 4.0 * MIN_TOSS_HEIGHT);
        assert!(growth >= 1.5, "{n}² at {dt}: the spread grew ×{growth}");
        assert!(offset <= 0.01, "{n}² at {dt}: landed {offset} m off");
        // the footprint: the rice lies where the parabola came down (the pan
        // stopped under it), not where it was thrown from, and slid on from
        // there with what it came down with (`side` across the pan), as far
        // as a Coulomb block: v²/(2 g tan δ)
        let (centroid, meets) = (sim.heightfield().centroid().unwrap(), toss.meets_pan.unwrap());
        assert!(meets.x > 0.02, "the parabola meets the pan {meets:?} from its centre");
        let slide = side * side / (2.0 * GRAVITY * sim.scene().bed_friction_deg().to_radians().tan());
        let on = centroid - meets;
        assert!(
            on.x >= -0.01 && on.x <= slide + 0.01 && on.y.abs() < 0.01,
            "{centroid:?} vs {meets:?}: {slide} m slide"
        );
        assert!(sim.totals().spilled < 1e-9, "{:?}", sim.totals());
    }
}

#[test]
fn crumbs_that_landed_under_a_flying_group_do_not_take_the_field_from_it() {
    let dt = 1.0 / 240.0;
    let mut sim = sim_with_dt(dt);
    // a toss 20 cm high: at 0.4 s the rice is high in the air
    for k in 0..(0.4 / dt).round() as usize {
        sim.step(&toss(k as f64 * dt));
    }
    assert_eq!(sim.conversions().inner_to_upper, 1);
    assert!(sim.upper().is_some() && sim.totals().inner < 1e-9, "{:?}", sim.totals());
    let flying = sim.totals().upper;
    // 2 cm³ of crumbs in the pan, and the pan drops away faster than g for a step
    let ratio = sim.scene().params.deposit_height_ratio;
    sim.add_to_pan(2e-6, nalgebra::Vector2::zeros(), 0.03, ratio);
    let mut pose = toss(0.4);
    pose.acceleration.z = -2.0 * GRAVITY;
    let before = sim.last_particle_id();
    sim.step(&pose);
    let c = sim.conversions();
    assert_eq!(c.inner_to_upper, 1, "the crumbs did not take the field");
    assert!(c.inner_to_outer > 0 && sim.last_particle_id() > before, "{c:?}");
    assert_eq!(sim.totals().inner, 0.0);
    assert!((sim.last_step().rethrown.volume - 2e-6).abs() < 1e-15, "{:?}", sim.last_step().rethrown);
    // the flying group is the same rice
    assert!((sim.totals().upper - flying).abs() < 1e-12 * flying, "{} vs {flying}", sim.totals().upper);
}

#[test]
fn the_spread_of_the_rice_in_the_air_counts_each_particle_s_own_height() {
    let mut sim = Simulator::new(Scene { rice_volume: 0.0, ..Scene::default() }, 1).unwrap();
    let at = |z: f64, id: u64| chahan::sim::particles::Particle {
        position: Vector3::new(0.0, 0.0, z),
        velocity: Vector3::zeros(),
        volume: 1e-6,
        radius: 0.01,
        id,
    };
    sim.add_particles([at(0.1, 0), at(0.2, 0)]);
    let air = sim.air_rice(0).unwrap();
    // ±5 cm about 15 cm, and each sphere's own r²/5
    let want = (0.05f64.powi(2) + 0.01f64.powi(2) / 5.0).sqrt();
    assert!((air.centroid.z - 0.15).abs() < 1e-12 && (air.vertical_spread - want).abs() < 1e-12, "{air:?}");
    assert!((air.volume - 2e-6).abs() < 1e-18);
    // particles up to an id are left out
    let last = sim.last_particle_id();
    assert!(sim.air_rice(last).is_none());
}

#[test]
fn the_bundled_tosses_linger_at_their_apex_as_free_fall_does() {
    // the report's measure: the flights with all but 1 % of the rice off the
    // bottom, against the parabola from their first two samples
    let rec = chahan::experiments::bundled("tosses").unwrap();
    let r = chahan::experiments::replay_scene(&rec, chahan::experiments::grid_scene(21, 1.0 / 240.0)).unwrap();
    let b = chahan::experiments::flight("tosses", &r).unwrap();
    println!("{b:?}");
    assert!(b.flights >= 3, "{b:?}");
    let (model, free) = (b.model_near_apex_s, b.parabola_near_apex_s);
    assert!((model - free).abs() <= 0.1 * free, "{model} s within 1 cm of the apex, free fall {free} s");
}
