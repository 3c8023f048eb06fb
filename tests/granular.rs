//! The granular model inside the pan: the angle of repose against the force,
//! rice spilling over the rim, and the same behaviour on every grid.

use chahan::sim::pan::{GRAVITY, PanPose};
use chahan::sim::params::{Model, Params};
use chahan::sim::repose::{Repose, SlopeLimits};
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
    let lim = SlopeLimits::new(force(pose), sim.scene().params.repose_deg.to_radians(), sim.inner.l).unwrap();
    Repose::new(&sim.inner).largest_excess(&sim.inner.heights, &lim)
}

fn highest(sim: &Simulator) -> f64 {
    sim.inner.heights.iter().copied().fold(0.0, f64::max)
}

fn lost(sim: &Simulator) -> f64 {
    let t = sim.totals();
    t.outer + t.spilled + t.upper
}

#[test]
#[ignore]
fn print_scenarios() {
    for n in [21, 41, 81] {
        for deg in [20.0, 60.0, 90.0] {
            let mut sim = Simulator::new(scene(n), 1).unwrap();
            hold(&mut sim, tilt(deg), 2.0);
            let a = lost(&sim);
            hold(&mut sim, tilt(deg), 3.0);
            println!(
                "n {n} tilt {deg}: lost after 2 s {:.1} cm³, 5 s {:.1} cm³, highest {:.2} cm, excess {:.2e}",
                a * 1e6,
                lost(&sim) * 1e6,
                highest(&sim) * 100.0,
                excess(&sim, &tilt(deg))
            );
        }
    }
}

#[test]
#[ignore]
fn print_grid_table() {
    use chahan::report::grid::{GridPlan, grid_table, markdown};
    let plan = GridPlan { recordings: vec!["slide"], grids: vec![21, 41, 81], reference: 161 };
    let start = std::time::Instant::now();
    let t = grid_table(&plan, &mut || eprintln!("{:.1} s", start.elapsed().as_secs_f64())).unwrap();
    println!("{}", markdown(&t));
}
