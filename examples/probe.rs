use chahan::sim::pan::{GRAVITY, PanPose};
use chahan::sim::{Scene, Simulator};
use nalgebra::Vector3;

fn toss(t: f64) -> PanPose {
    // up at +2g for 0.1 s, then -3g until stopped, then still
    let (t1, a1, a2) = (0.1, 2.0 * GRAVITY, -3.0 * GRAVITY);
    let v1 = a1 * t1;
    let t2 = t1 + v1 / -a2;
    let mut p = PanPose::default();
    let (acc, vel) = if t < 0.2 {
        (0.0, 0.0)
    } else if t < 0.2 + t1 {
        (a1, a1 * (t - 0.2))
    } else if t < 0.2 + t2 {
        (a2, v1 + a2 * (t - 0.2 - t1))
    } else {
        (0.0, 0.0)
    };
    p.acceleration = Vector3::new(0.0, 0.0, acc);
    p.velocity = Vector3::new(0.0, 0.0, vel);
    p
}

fn main() {
    let kind = std::env::args().nth(1).unwrap_or("toss".into());
    let scene = Scene::default();
    let dt = scene.dt;
    let mut sim = Simulator::new(scene, 7).unwrap();
    let steps = (1.5 / dt) as usize;
    for s in 0..steps {
        let t = s as f64 * dt;
        let pose = match kind.as_str() {
            "tilt" => PanPose::tilted(0.0, 20f64.to_radians()),
            "flip" => PanPose::tilted((t / 0.5).min(1.0) * std::f64::consts::PI, 0.0),
            _ => toss(t),
        };
        sim.step(&pose);
        if s % 12 == 0 {
            let tot = sim.totals();
            let com = sim.centre_of_mass().unwrap_or_default();
            let up = sim.upper.as_ref().map(|u| (u.ellipsoid.centre.z, u.velocity.z, u.prisms.len()));
            println!(
                "t={t:.3} inner={:.3e} upper={:.3e} outer={:.3e} spilled={:.3e} sum-err={:.1e} com=({:.3},{:.3},{:.3}) up={up:?}",
                tot.inner,
                tot.upper,
                tot.outer,
                tot.spilled,
                tot.sum() - 1.2e-3,
                com.x,
                com.y,
                com.z
            );
        }
    }
    println!("{:?}", sim.conversions());
}
