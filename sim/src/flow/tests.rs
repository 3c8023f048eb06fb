//! The flow against what is known: a Coulomb block on a slope and on a
//! jerked plane, a pile coming to rest within the angle of repose, mass and
//! depth over any motion.

use nalgebra::{Vector2, Vector3};
use proptest::prelude::*;

use super::*;
use crate::pan::{GRAVITY, Pan};

/// A square pan `side` metres across with a high wall, on `n²` cells.
fn square(side: f64, n: usize) -> (Pan, Heightfield) {
    let h = side / 2.0;
    let v = |x, y| Vector2::new(x, y);
    let pan = Pan::new(&[v(-h, -h), v(h, -h), v(h, h), v(-h, h)], 0.5).unwrap();
    let hf = Heightfield::new(&pan, n);
    (pan, hf)
}

/// Rice `depth` deep in the cells within `half` of the centre (a square patch).
fn patch(hf: &mut Heightfield, half: f64, depth: f64) {
    for &c in hf.inside_cells().to_vec().iter() {
        let m = hf.centres[c];
        hf.heights[c] = if m.x.abs() <= half && m.y.abs() <= half { depth } else { 0.0 };
    }
    hf.volume = hf.height_volume();
}

/// The force in a pan tilted by `theta` about y: gravity along +x and into the bottom.
fn tilted(theta: f64) -> FrameMotion {
    FrameMotion { force: Vector3::new(theta.sin(), 0.0, -theta.cos()) * GRAVITY, ..FrameMotion::default() }
}

fn run(flow: &mut Flow, hf: &mut Heightfield, motion: &FrameMotion, seconds: f64, dt: f64) {
    let p = Params::default();
    for _ in 0..(seconds / dt).round() as usize {
        flow.step(hf, motion, dt, &p);
    }
}

/// The mean velocity along x of the cells within `half` of the centre.
fn middle_velocity(flow: &Flow, hf: &Heightfield, half: f64) -> f64 {
    let cells: Vec<usize> = hf.inside_cells().iter().copied().filter(|&c| hf.centres[c].norm() <= half).collect();
    cells.iter().map(|&c| flow.cell_velocity(c).x).sum::<f64>() / cells.len() as f64
}

/// The bed's friction coefficient `tan δ` of the default parameters.
fn bed_mu() -> f64 {
    Params::default().bed_friction_in(false).to_radians().tan()
}

#[test]
fn a_layer_on_a_slope_below_the_bed_s_friction_angle_stays_exactly_where_it_is() {
    let (pan, mut hf) = square(1.0, 41);
    hf.fill_flat(0.01);
    let before = hf.heights.clone();
    let mut flow = Flow::new(&pan, &hf);
    let just_below = Params::default().bed_friction_in(false) - 0.5;
    run(&mut flow, &mut hf, &tilted(just_below.to_radians()), 1.0, 1.0 / 240.0);
    assert_eq!(hf.heights, before);
    assert!(flow.velocity.iter().all(|&v| v == 0.0));
}

#[test]
fn a_layer_on_a_slope_above_it_accelerates_at_g_sin_minus_tan_delta_cos() {
    let theta = 40f64.to_radians();
    let want = GRAVITY * (theta.sin() - bed_mu() * theta.cos());
    for (n, dt) in [(41, 1.0 / 240.0), (81, 1.0 / 960.0)] {
        let (pan, mut hf) = square(1.0, n);
        hf.fill_flat(0.01);
        let mut flow = Flow::new(&pan, &hf);
        let t = 0.1;
        run(&mut flow, &mut hf, &tilted(theta), t, dt);
        let got = middle_velocity(&flow, &hf, 0.2) / t;
        assert!((got - want).abs() < 0.005 * want, "{n}²: {got} m/s² against {want}");
    }
}

#[test]
fn rice_on_a_pan_jerked_harder_than_tan_delta_g_slides_on_and_stops_like_a_coulomb_block() {
    // the pan accelerates along +x at 2 μ g for 0.1 s, then moves on steadily
    let mu = bed_mu();
    let (a, t1) = (2.0 * mu * GRAVITY, 0.1);
    // the block: relative to the pan −(a − μg) t while jerked, then μg back to rest
    let u1 = -(a - mu * GRAVITY) * t1;
    let stop = t1 + u1.abs() / (mu * GRAVITY);
    let x_end = -0.5 * (a - mu * GRAVITY) * t1 * t1 + u1 * (stop - t1) + 0.5 * mu * GRAVITY * (stop - t1).powi(2);
    let (pan, mut hf) = square(1.0, 81);
    patch(&mut hf, 0.15, 0.01);
    let start = hf.centroid().unwrap();
    let mut flow = Flow::new(&pan, &hf);
    let dt = 1.0 / 480.0;
    let jerked = FrameMotion { force: Vector3::new(-a, 0.0, -GRAVITY), ..FrameMotion::default() };
    let steady = FrameMotion { force: Vector3::new(0.0, 0.0, -GRAVITY), ..FrameMotion::default() };
    run(&mut flow, &mut hf, &jerked, t1, dt);
    let v1 = middle_velocity(&flow, &hf, 0.05);
    assert!((v1 - u1).abs() < 0.01 * u1.abs(), "at the jerk's end {v1} m/s against {u1}");
    // the front, piled up as the rice stopped, slumps to the angle of repose within a quarter second
    run(&mut flow, &mut hf, &steady, stop - t1 + 0.25, dt);
    let moving: Vec<(Vector2<f64>, f64)> =
        flow.faces.iter().zip(&flow.velocity).filter(|(_, v)| **v != 0.0).map(|(f, v)| (f.at, *v)).collect();
    assert!(moving.is_empty(), "at rest once the block would be: {moving:?}");
    let moved = hf.centroid().unwrap().x - start.x;
    // the front's slump moves the centroid a little beyond the block's stop
    assert!((moved - x_end).abs() < 0.05 * x_end.abs(), "slid {moved} m against the block's {x_end}");
}

#[test]
fn a_column_collapses_and_comes_to_rest_within_the_angle_of_repose() {
    let pan = Pan::thesis();
    for n in [21, 41] {
        let mut hf = Heightfield::new(&pan, n);
        let centre = hf.n * hf.n / 2;
        hf.fill_cell(centre, 2e-4);
        let mut flow = Flow::new(&pan, &hf);
        let level = FrameMotion { force: Vector3::new(0.0, 0.0, -GRAVITY), ..FrameMotion::default() };
        run(&mut flow, &mut hf, &level, 3.0, 1.0 / 240.0);
        assert!(flow.at_rest && flow.velocity.iter().all(|&v| v == 0.0), "{n}²: still moving");
        assert!((hf.height_volume() - 2e-4).abs() < 1e-15);
        let lim = crate::repose::SlopeLimits::new(level.force, 30f64.to_radians(), hf.l).unwrap();
        let excess = crate::repose::Repose::new(&hf).largest_excess(&hf.heights, &hf.bed, &lim);
        // within the angle of repose to a tenth of a cell's rise at it
        assert!(excess < 0.1 * hf.l * 30f64.to_radians().tan(), "{n}²: {excess} m over");
        // a column 0.8 m tall runs out past the cone of 30° it would stand in
        // as a quasi-static pile, (3V tan²φ/π)^(1/3) ≈ 4.1 cm high
        let top = hf.heights.iter().copied().fold(0.0, f64::max);
        assert!((0.005..0.041).contains(&top), "{n}²: top {top} m");
    }
}

#[test]
fn on_a_bed_weaker_than_the_rice_a_slope_steeper_than_repose_fails_within_it() {
    // δ = 15° < φ = 30°, the bottom tilted 10° (below δ: a layer stays), rice
    // against the low wall in a ramp rising 42° in the pan, 32° against the
    // force: the bed holds every face of it (the earth pressure tan δ / tan φ
    // pushes it uphill less than tan δ), but the rice within fails, and the
    // ramp comes to rest at φ
    let p = Params { bed_friction_deg: Some(15.0), ..Params::default() };
    let slope = tilted(10f64.to_radians());
    for n in [21, 41] {
        let (pan, mut hf) = square(0.4, n);
        for &c in hf.inside_cells().to_vec().iter() {
            hf.heights[c] = ((hf.centres[c].x - 0.1) * 42f64.to_radians().tan()).max(0.0);
        }
        hf.volume = hf.height_volume();
        let (volume, before) = (hf.volume, hf.centroid().unwrap());
        let lim = crate::repose::SlopeLimits::new(slope.force, 30f64.to_radians(), hf.l).unwrap();
        let repose = crate::repose::Repose::new(&hf);
        assert!(repose.largest_excess(&hf.heights, &hf.bed, &lim) > 0.02 * hf.l);
        let mut flow = Flow::new(&pan, &hf);
        let dt = 1.0 / 240.0;
        for _ in 0..(3.0 / dt) as usize {
            flow.step(&mut hf, &slope, dt, &p);
        }
        assert!(flow.at_rest, "{n}²: still moving");
        assert!((hf.height_volume() - volume).abs() < 1e-12 * volume);
        let excess = repose.largest_excess(&hf.heights, &hf.bed, &lim);
        // within a twentieth of a cell's rise at φ
        assert!(excess < 0.05 * hf.l * 30f64.to_radians().tan(), "{n}²: {excess} m over");
        // the rice moved uphill, down its own surface
        assert!(hf.centroid().unwrap().x < before.x - 5e-4, "{n}²: {:?} from {before:?}", hf.centroid());
    }
}

#[test]
fn the_shortcuts_at_rest_move_the_rice_exactly_as_full_passes_do() {
    // the margins at rest, of the whole bed and of the faces at rest while
    // other rice moves, skip faces only where a full pass would give zero:
    // on a bed as strong as the rice (the thesis pan) and on one weaker (δ
    // 15°, where the rice may also fail within itself: a ramp against the
    // low wall; a wok's bowl at 21°, where rice at the heap's edge creeps),
    // the pan turned slowly, held, jerked and turned past the vertical
    let swinging = |k: usize| {
        let t = k as f64 / 240.0;
        let tilt = (0.6 * t).sin() * 0.5 + if (300..310).contains(&k) { 0.8 } else { 0.0 };
        if (600..640).contains(&k) { 1.7 } else { tilt }
    };
    // a ramp at 28° held by its bed, then the pan turned slowly by 5° so that
    // the ramp stands steeper than φ against the force and slumps
    let steepening = |k: usize| -5f64.to_radians() * ((k as f64 - 240.0) / 480.0).clamp(0.0, 1.0);
    let weak = Params { bed_friction_deg: Some(15.0), ..Params::default() };
    let (square, mut ramp) = square(0.4, 21);
    for &c in ramp.inside_cells().to_vec().iter() {
        ramp.heights[c] = ((ramp.centres[c].x - 0.1) * 28f64.to_radians().tan()).max(0.0);
    }
    ramp.volume = ramp.height_volume();
    let thesis = Pan::thesis();
    let mut flat = Heightfield::new(&thesis, 21);
    flat.fill_flat(1.2e-3);
    let wok = Pan::wok(0.39, 0.13, 64).unwrap();
    let mut bowl = Heightfield::new(&wok, 21);
    bowl.fill_flat(1.2e-3);
    let held = |k: usize| if k < 720 { 0.0 } else { 0.1 * ((k - 720) as f64 / 240.0).sin() };
    // the thesis pan on 61² (over `THREADED_FACES` faces) on two threads
    let mut fine = Heightfield::new(&thesis, 61);
    fine.fill_flat(1.2e-3);
    let two = Params { threads: 2, ..Params::default() };
    /// The tilt (rad) at step k.
    type Tilt<'a> = &'a dyn Fn(usize) -> f64;
    // (pan, rice, parameters, tilt, steps, whether the whole bed comes to rest)
    let cases: [(&Pan, Heightfield, Params, Tilt, usize, bool); 4] = [
        (&thesis, flat, Params::default(), &swinging, 960, true),
        (&square, ramp, weak, &steepening, 960, true),
        (&wok, bowl, Params::default(), &held, 960, false),
        (&thesis, fine, two, &swinging, 360, false),
    ];
    for (pan, hf, p, tilt, steps, rests) in cases {
        let (mut a, mut b) = (hf.clone(), hf);
        let (mut fa, mut fb) = (Flow::new(pan, &a), Flow::new(pan, &b));
        fb.stills.enabled = false;
        let mut shortcut = 0;
        for k in 0..steps {
            let t = tilt(k);
            // the pan also turning about y and z for a while: the force changes with the distance from its origin
            let turning = if (200..320).contains(&k) { (k as f64 / 20.0).sin() } else { 0.0 };
            let m = FrameMotion {
                force: Vector3::new(t.sin(), 0.2 * t.sin(), -t.cos()) * GRAVITY,
                omega: Vector3::new(0.0, 0.5, 0.3) * turning,
                alpha: Vector3::new(0.0, 6.0, -4.0) * turning,
            };
            shortcut += usize::from(fa.at_rest && fa.rest.is_some());
            fa.step(&mut a, &m, 1.0 / 240.0, &p);
            // the other forgets its margins before every step
            fb.rest = None;
            fb.step(&mut b, &m, 1.0 / 240.0, &p);
            assert_eq!(a.heights, b.heights, "step {k}");
            assert_eq!(fa.velocity, fb.velocity, "step {k}");
            if k % 10 == 5 {
                // rice arriving from above on a cell the bed holds: without motion of its
                // own, or (where the bed need not come to rest) every other time sliding
                // as landing rice does
                let cells = a.inside_cells().to_vec();
                let c = cells[(k * 7919) % cells.len()];
                let v = if rests || k % 20 == 5 { Vector2::zeros() } else { Vector2::new(0.3, -0.2) };
                for (hf, flow) in [(&mut a, &mut fa), (&mut b, &mut fb)] {
                    let before = hf.heights[c] * hf.l * hf.l;
                    hf.heights[c] += 2e-3;
                    hf.volume = hf.height_volume();
                    if v != Vector2::zeros() {
                        flow.absorb(c, before, 2e-3 * hf.l * hf.l, v);
                    }
                }
            }
        }
        let passed = fa.stills.passed;
        println!("bed at rest {shortcut} steps, faces passed over {passed}");
        assert!(passed > 10_000, "{passed} faces passed over only");
        assert!(!rests || shortcut > 100, "the margins at rest were kept for {shortcut} steps only");
        assert_eq!(fb.stills.passed, 0);
    }
}

fn random_motion() -> impl Strategy<Value = FrameMotion> {
    let v = |m: f64| (-m..m, -m..m, -m..m).prop_map(|(x, y, z)| Vector3::new(x, y, z));
    (v(40.0), v(20.0), v(300.0)).prop_map(|(force, omega, alpha)| FrameMotion { force, omega, alpha })
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(32))]

    #[test]
    fn any_motion_keeps_the_volume_and_no_depth_goes_negative(
        motion in random_motion(),
        wok in any::<bool>(),
        n in 8usize..40,
        dt in prop::sample::select(vec![1.0 / 30.0, 1.0 / 240.0, 1.0 / 2000.0]),
    ) {
        let pan = if wok { Pan::wok(0.39, 0.13, 64).unwrap() } else { Pan::thesis() };
        let mut hf = Heightfield::new(&pan, n);
        hf.fill_flat(1.2e-3);
        let mut flow = Flow::new(&pan, &hf);
        let mut gone = 0.0;
        for _ in 0..20 {
            let (info, lip) = flow.step(&mut hf, &motion, dt, &Params::default());
            gone += lip.iter().map(|o| o.volume).sum::<f64>();
            prop_assert!(info.substeps <= MAX_SUBSTEPS);
        }
        prop_assert!((hf.volume + gone - 1.2e-3).abs() < 1e-12 * 1.2e-3, "{} + {gone}", hf.volume);
        prop_assert!((hf.height_volume() - hf.volume).abs() < 1e-12 * 1.2e-3);
        prop_assert!(hf.heights.iter().all(|h| h.is_finite() && *h >= 0.0));
        prop_assert!(flow.velocity.iter().all(|v| v.is_finite()));
        prop_assert!(wok || gone == 0.0, "rice left a flat pan through its wall");
    }
}
