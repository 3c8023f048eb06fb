//! The granular model inside the pan: the angle of repose against the force,
//! rice spilling over the rim, and the same behaviour on every grid.

use chahan::sim::pan::PanPose;
use chahan::sim::params::{Model, Params};
use chahan::sim::{Scene, Simulator};
use nalgebra::Vector3;
use proptest::prelude::*;

fn scene(n: usize) -> Scene {
    Scene { heightfield_cells: n, field_layers: n + 2, texture_sliding: false, ..Scene::default() }
}

/// Holds the pan still at `pose` for `seconds`.
fn hold(sim: &mut Simulator, pose: PanPose, seconds: f64) {
    for _ in 0..(seconds / sim.scene().dt).round() as usize {
        sim.step(&pose);
    }
}

/// Tilted about y by `deg` (the force toward +x in the pan frame).
fn tilt(deg: f64) -> PanPose {
    PanPose::tilted(0.0, deg.to_radians())
}

fn force(pose: &PanPose) -> Vector3<f64> {
    chahan::sim::pan::force_in_pan(pose)
}

/// The largest slope excess (m) over the repose limits still able to move.
fn excess(sim: &Simulator, pose: &PanPose) -> f64 {
    sim.slope_excess(force(pose))
}

/// The slope excess (m) of a surface no more than 1° steeper than the
/// repose angle between neighbours: the flow holds the surface within φ
/// along its gradient; measured between neighbouring columns (the
/// diagonals too) that reads up to about a degree more.
fn nearly_at_repose(sim: &Simulator) -> f64 {
    let phi = sim.scene().params.repose_deg.to_radians();
    sim.heightfield().l() * ((phi + 1f64.to_radians()).tan() - phi.tan())
}

#[test]
fn tilted_just_short_of_the_repose_angle_coarse_grids_come_to_rest_too() {
    // the cases the property below found slowest: 29° of tilt, the rice above
    // the low rim pouring out a cell at a time
    for n in [13, 16] {
        let pose = PanPose::tilted((-23.338f64).to_radians(), 17.667f64.to_radians());
        let mut sim = Simulator::new(scene(n), 5).unwrap();
        hold(&mut sim, pose, 5.0);
        assert!(excess(&sim, &pose) <= nearly_at_repose(&sim), "{n}²: excess {} m", excess(&sim, &pose));
    }
}

fn highest(sim: &Simulator) -> f64 {
    sim.heightfield().heights().iter().copied().fold(0.0, f64::max)
}

fn lost(sim: &Simulator) -> f64 {
    let t = sim.totals();
    t.outer + t.spilled + t.upper
}

const GRIDS: [usize; 3] = [21, 41, 81];

#[test]
fn held_at_20_degrees_below_repose_the_rice_stays_where_it_lies() {
    for n in GRIDS {
        let mut sim = Simulator::new(scene(n), 1).unwrap();
        let before = sim.heightfield().centroid().unwrap();
        hold(&mut sim, tilt(20.0), 4.0);
        // a level layer on a bottom tilted below the bed's friction angle does not slide
        assert_eq!(lost(&sim), 0.0, "{n}²");
        assert!((sim.heightfield().centroid().unwrap() - before).norm() < 1e-6, "{n}²");
        assert!(excess(&sim, &tilt(20.0)) <= nearly_at_repose(&sim), "{n}²: {}", excess(&sim, &tilt(20.0)));
    }
}

#[test]
fn held_at_33_degrees_the_rice_slides_to_the_low_wall_and_nothing_spills() {
    for n in GRIDS {
        let mut sim = Simulator::new(scene(n), 1).unwrap();
        hold(&mut sim, tilt(33.0), 4.0);
        assert!(lost(&sim) < 1e-3 * 1.2e-3, "{n}²: {} cm³", lost(&sim) * 1e6);
        assert!(highest(&sim) <= 0.066, "{n}²: {}", highest(&sim));
        // the rice slid to the low (+x) side
        assert!(sim.heightfield().centroid().unwrap().x > 0.03, "{n}²");
        assert!(excess(&sim, &tilt(33.0)) <= nearly_at_repose(&sim), "{n}²: {}", excess(&sim, &tilt(33.0)));
    }
}

#[test]
fn tilted_and_levelled_again_the_surface_is_within_the_repose_angle() {
    for n in GRIDS {
        let mut sim = Simulator::new(scene(n), 1).unwrap();
        hold(&mut sim, tilt(33.0), 3.0);
        hold(&mut sim, PanPose::default(), 2.0);
        let level = PanPose::default();
        assert!(excess(&sim, &level) <= nearly_at_repose(&sim), "{n}²: {}", excess(&sim, &level));
        assert!(highest(&sim) <= 0.066, "{n}²");
        // the pile leans on the low side
        assert!(sim.heightfield().centroid().unwrap().x > 0.02, "{n}²");
        assert!(lost(&sim) < 1e-3 * 1.2e-3, "{n}²: {} cm³", lost(&sim) * 1e6);
    }
}

#[test]
fn held_at_60_degrees_most_of_the_rice_leaves_within_2_s() {
    for n in GRIDS {
        let mut sim = Simulator::new(scene(n), 1).unwrap();
        hold(&mut sim, tilt(60.0), 2.0);
        let t = sim.totals();
        println!("{n}²: {:.0} % left the pan in 2 s", 100.0 * (1.0 - t.inner / 1.2e-3));
        assert!(t.inner < 0.5 * 1.2e-3, "{n}²: {t:?}");
        assert!(highest(&sim) <= 0.066, "{n}²");
        assert!((t.sum() - 1.2e-3).abs() < 1e-15, "{n}²");
    }
}

#[test]
fn held_at_90_degrees_all_of_it_leaves_as_particles_and_falls() {
    for n in GRIDS {
        // the table a metre down: the pan's low wall would reach into one a
        // hand's breadth below
        let p = Params { floor_z: Some(-1.0), ..Params::default() };
        let mut sim = Simulator::new(Scene { params: p, ..scene(n) }, 1).unwrap();
        hold(&mut sim, PanPose::tilted(0.5 * std::f64::consts::PI, 0.0), 0.3);
        // pitch +90° about x: the low wall is at −y; the rice leaves over it as particles
        let ps = sim.particles();
        assert!(!ps.is_empty(), "{n}²");
        assert!(ps.iter().all(|p| p.position.z < 0.0 && p.velocity.z < 0.0), "{n}²: they fall");
        hold(&mut sim, PanPose::tilted(0.5 * std::f64::consts::PI, 0.0), 2.0);
        let t = sim.totals();
        // all of it, but for rounding's crumbs
        assert!(t.inner + t.upper + t.outer < 1e-9 * 1.2e-3, "{n}²: {t:?}");
        assert!((t.spilled - 1.2e-3).abs() < 1e-12, "{n}²");
        // and it all lies on the table, below where it left
        let table = sim.table();
        assert!((table.volume() - t.spilled).abs() < 1e-12, "{n}²: {}", table.volume());
        let c = table.centre().unwrap();
        assert!(c.y < 0.0 && c.y > -0.4 && c.x.abs() < 0.05, "{n}²: {c:?}");
        // a heap no steeper than the rice's angle of repose (30°), not a column
        assert!(table.steepest() <= 30f64.to_radians().tan() + 1e-6, "{n}²: {}", table.steepest());
        assert!(table.patches().len() > 20, "{n}²: {} patches", table.patches().len());
    }
}

#[test]
fn without_an_outer_region_spilled_rice_counts_as_spilled_at_once() {
    let s = Scene { regions: chahan::sim::Regions { upper: false, outer: false }, ..scene(21) };
    let mut sim = Simulator::new(s, 1).unwrap();
    hold(&mut sim, tilt(60.0), 2.0);
    let t = sim.totals();
    assert!(t.spilled > 0.6e-3 && t.outer == 0.0, "{t:?}");
    assert!((t.sum() - 1.2e-3).abs() < 1e-15);
}

#[test]
fn an_overfull_scene_overflows_at_the_start_and_says_how_much() {
    let s = Scene { rice_volume: 0.012, ..scene(21) };
    let sim = Simulator::new(s, 1).unwrap();
    let t = sim.totals();
    let capacity = sim.heightfield().inside_cells().len() as f64 * sim.heightfield().l().powi(2) * 0.066;
    assert!((t.inner - capacity).abs() < 1e-12, "{t:?}");
    assert!((t.overflow - (0.012 - capacity)).abs() < 1e-12 && t.spilled == t.overflow);
    assert!(highest(&sim) <= 0.066 + 1e-15);
    assert!((t.sum() - 0.012).abs() < 1e-15);
    // a scene that fits does not overflow
    assert_eq!(Simulator::new(scene(21), 1).unwrap().totals().overflow, 0.0);
}

#[test]
fn the_thesis_model_keeps_everything_in_the_pan() {
    let s = Scene { model: Model::Thesis, rice_volume: 0.012, ..scene(21) };
    let mut sim = Simulator::new(s, 1).unwrap();
    assert_eq!(sim.totals().overflow, 0.0);
    hold(&mut sim, PanPose::tilted(0.5 * std::f64::consts::PI, 0.0), 1.0);
    assert!((sim.totals().inner - 0.012).abs() < 1e-12);
}

#[test]
fn the_resting_shape_is_the_same_on_every_grid() {
    // CoM after a 33° tilt and levelling, and the share poured at 60°, per grid
    let run = |n: usize| {
        let mut sim = Simulator::new(scene(n), 1).unwrap();
        hold(&mut sim, tilt(33.0), 3.0);
        hold(&mut sim, PanPose::default(), 1.0);
        let com = sim.centre_of_mass().unwrap();
        let mut pour = Simulator::new(scene(n), 1).unwrap();
        hold(&mut pour, tilt(60.0), 2.0);
        (com, lost(&pour) / 1.2e-3)
    };
    let (fine, fine_poured) = run(81);
    // what stays at 60° is the rice the wall cells hold up to the rim, a strip
    // one cell wide: the poured share converges at first order in the cell
    // size (78, 88, 94 % at 21², 41², 81²)
    for (n, within) in [(21, 0.2), (41, 0.1)] {
        let (com, poured) = run(n);
        assert!((com - fine).norm() < 0.01, "{n}²: {com:?} vs {fine:?}");
        assert!(poured < fine_poured && fine_poured - poured < within, "{n}²: {poured} vs {fine_poured}");
    }
}

#[test]
fn a_bad_repose_angle_is_refused_with_its_key() {
    let s = Scene { params: Params { repose_deg: 95.0, ..Params::default() }, ..Scene::default() };
    let e = Simulator::new(s, 1).err().unwrap().to_string();
    assert!(e.contains("repose_deg") && e.contains("0 < repose_deg < 90"), "{e}");
    for (params, key) in [
        (Params { release_patch: -0.01, ..Params::default() }, "release_patch"),
        (Params { bed_friction_deg: Some(31.0), ..Params::default() }, "bed_friction_deg"),
    ] {
        let e = Simulator::new(Scene { params, ..Scene::default() }, 1).err().unwrap().to_string();
        assert!(e.contains(key) && e.contains(&format!("< {key} <=")), "{e}");
    }
    for threads in [0, 65] {
        let params = Params { threads, ..Params::default() };
        let e = Simulator::new(Scene { params, ..Scene::default() }, 1).err().unwrap().to_string();
        assert!(e.contains("threads") && e.contains("1 to 64"), "{e}");
    }
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(24))]

    #[test]
    fn a_tilted_pan_conserves_volume_and_rests_within_the_repose_angle(
        n in 11usize..=81,
        pitch in -25.0..25f64,
        roll in -25.0..25f64,
    ) {
        let pose = PanPose::tilted(pitch.to_radians(), roll.to_radians());
        let mut sim = Simulator::new(scene(n), 5).unwrap();
        // avalanches run at `avalanche_speed`: tilted just short of the
        // repose angle the rice above the low rim pours out over seconds
        hold(&mut sim, pose, 5.0);
        let t = sim.totals();
        prop_assert!((t.sum() - 1.2e-3).abs() <= 1e-12 * 1.2e-3, "{:?}", t);
        prop_assert!(sim.heightfield().heights().iter().all(|h| h.is_finite() && *h >= 0.0));
        prop_assert!(highest(&sim) <= 0.066);
        prop_assert!(excess(&sim, &pose) <= nearly_at_repose(&sim), "excess {} m", excess(&sim, &pose));
    }
}
