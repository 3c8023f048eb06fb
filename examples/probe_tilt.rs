use chahan::sim::pan::PanPose;
use chahan::sim::{Scene, Simulator};
fn main() {
    let mut sim = Simulator::new(Scene::default(), 7).unwrap();
    let pose = PanPose::tilted(0.0, 20f64.to_radians());
    for s in 0..(4 * 240) {
        let info = sim.step(&pose);
        if s % 60 == 0 {
            let g = sim.inner.centroid().unwrap();
            let wall: f64 = sim
                .inner
                .inside_cells()
                .iter()
                .filter(|&&c| sim.inner.wall[c])
                .map(|&c| sim.inner.heights[c])
                .sum::<f64>()
                * sim.inner.l.powi(2);
            let maxh = sim.inner.heights.iter().cloned().fold(0.0, f64::max);
            println!(
                "t={:.2} g.x={:.4} a={:.4} b_rate={:.3} V_side={:.2e} max_h={:.3}",
                s as f64 / 240.0,
                g.x,
                info.inner.a,
                info.inner.b_rate,
                wall,
                maxh
            );
        }
    }
}
