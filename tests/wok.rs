//! The chef's toss in Ko & Hu's wok, driven straight into the simulator:
//! the rice rises over the wok each cycle, spreads in flight and lands back
//! in it, on every grid alike.

use chahan::experiments::{TossFigures, WokToss, run_toss, wok_scene};
use chahan::sim::pan::{PanPose, force_in_pan};
use chahan::sim::{Simulator, WOK_BED_FRICTION_DEG};

fn toss(n: usize, dt: f64, toss: &WokToss, seed: u64) -> TossFigures {
    let f = run_toss(wok_scene(n, dt), toss, seed).unwrap();
    println!(
        "{n}² 1/{:.0} s, {:.1} Hz, lag {:.1}: rise {:.1} cm, {:.3} s ≥ 2 cm up, spilled {:.2} %, in the air {:.0} %, spread ×{:.2}",
        1.0 / dt,
        toss.hz,
        toss.lag,
        f.rise_median * 100.0,
        f.up_median,
        f.spilled * 100.0,
        f.airborne * 100.0,
        f.spread_growth.unwrap_or(f64::NAN)
    );
    f
}

#[test]
fn the_chefs_toss_throws_the_rice_5_cm_up_and_keeps_it_in_the_wok() {
    let chef = WokToss::default();
    let fine = toss(81, 1.0 / 240.0, &chef, 1);
    let coarse = toss(41, 1.0 / 240.0, &chef, 1);
    // Ko & Hu: the rice flies about 0.2 s, 5–10 cm high; on both grids the
    // centre of mass rises 5 cm over its rest and stays 2 cm up for 0.15 s a
    // cycle, and the grids agree within 25 %
    for f in [&fine, &coarse] {
        assert!(f.rise_median >= 0.05 && f.up_median >= 0.15, "{f:?}");
    }
    assert!((coarse.rise_median - fine.rise_median).abs() <= 0.25 * fine.rise_median);
    assert!((coarse.up_median - fine.up_median).abs() <= 0.25 * fine.up_median);
    for f in [&fine, &coarse] {
        // the cycles are alike: none of the full ones falls short by a third
        assert!(f.cycles.len() >= 14 && f.cycles.iter().all(|c| c.0 >= 0.66 * f.rise_median), "{:?}", f.cycles);
        assert!(f.spilled <= 0.02, "spilled {}", f.spilled);
        assert!(f.spread_growth.is_some_and(|s| s >= 1.5), "{:?}", f.spread_growth);
        // the group lands where its parabola comes down (a 9.5 mm and a 4.7 mm cell)
        assert!(f.landing_offset.is_some_and(|o| o <= 0.03), "{:?}", f.landing_offset);
        assert!(f.airborne > 0.2 && f.airborne < 0.8, "{}", f.airborne);
    }
}

#[test]
fn other_chefs_lags_and_seeds_keep_the_rice_in_the_wok() {
    for (lag, seed) in [(0.7, 2), (1.3, 3)] {
        let f = toss(41, 1.0 / 240.0, &WokToss { lag, ..WokToss::default() }, seed);
        assert!(f.spilled <= 0.02 && f.rise_median >= 0.03, "lag {lag}: {f:?}");
    }
}

#[test]
fn the_toss_does_not_depend_on_the_step() {
    let chef = WokToss::default();
    let (a, b) = (toss(41, 1.0 / 240.0, &chef, 1), toss(41, 1.0 / 960.0, &chef, 1));
    assert!((a.rise_median - b.rise_median).abs() <= 0.1 * b.rise_median, "{a:?} {b:?}");
    assert!((a.spilled - b.spilled).abs() <= 0.01f64.max(0.05 * b.spilled), "{a:?} {b:?}");
}

#[test]
fn the_rice_at_rest_in_the_wok_never_stands_steeper_than_its_angle_of_repose() {
    // the wok's bed (21°) is weaker than the rice (30°): held level, tilted
    // both ways and level again, the rice on the bowl's slope comes to rest
    // within the angle of repose (held by its bed alone, with the earth
    // pressure tan δ / tan φ, it stood up to 4–5 mm per 9.5 mm cell steeper
    // at 41², 2.9 mm per 19.5 mm cell at 21²)
    for n in [21, 41] {
        let scene = wok_scene(n, 1.0 / 240.0);
        assert_eq!(scene.bed_friction_deg(), WOK_BED_FRICTION_DEG);
        let mut sim = Simulator::new(scene, 1).unwrap();
        let l = sim.heightfield().l();
        let phi = sim.scene().params.repose_deg.to_radians();
        // half a degree over φ between neighbouring columns
        let within = l * ((phi + 0.5f64.to_radians()).tan() - phi.tan());
        let mut from = 0.0f64;
        for to in [0.0f64, 15.0, 0.0, -25.0, 0.0, 25.0, 0.0] {
            let steps = (2.5 * 240.0) as usize;
            for k in 1..=steps {
                // turned over 0.5 s, then held 2 s
                let x = (k as f64 / 120.0).min(1.0);
                let at = from + (to - from) * x * x * (3.0 - 2.0 * x);
                sim.step(&PanPose::tilted(0.0, at.to_radians()));
            }
            let pose = PanPose::tilted(0.0, to.to_radians());
            let excess = sim.slope_excess(force_in_pan(&pose));
            println!("{n}² held at {to}°: {:.3} mm over φ ({:.3} mm allowed)", excess * 1e3, within * 1e3);
            assert!(excess <= within, "{n}² held at {to}°: {excess} m over φ");
            from = to;
        }
    }
}
