//! Cost of one simulation step, whole and per stage (`cargo bench`; not part
//! of CI). Each iteration steps a copy of the same prepared state.

use chahan::app::report::bench_toss as toss;
use chahan::sim::{Scene, Simulator};
use criterion::{BatchSize, Criterion, criterion_group, criterion_main};

/// A simulator with `n²` heightfield cells and `(n+2)³` field cells, stepped
/// `seconds` into a toss (0.25 s: all the rice in the air).
fn prepared(n: usize, seconds: f64) -> Simulator {
    let scene = Scene { heightfield_cells: n, field_layers: n + 2, ..Scene::default() };
    let mut sim = Simulator::new(scene, 1).unwrap();
    let dt = sim.scene().dt;
    for k in 0..(seconds / dt) as usize {
        sim.step(&toss(k as f64 * dt));
    }
    sim
}

fn steps(c: &mut Criterion) {
    for (name, n, at) in [("air 21²/23³", 21, 0.25), ("air 39²/41³", 39, 0.25), ("rest 21²/23³", 21, 0.0)] {
        let sim = prepared(n, at);
        let pose = toss(at);
        c.bench_function(&format!("step {name}"), |b| {
            b.iter_batched_ref(|| sim.clone(), |s| s.step(&pose), BatchSize::SmallInput)
        });
    }
}

fn stages(c: &mut Criterion) {
    let mut sim = prepared(21, 0.25);
    sim.set_profiling(true);
    let pose = toss(0.25);
    let mut acc = [0.0f64; 4];
    let n = 2000;
    for _ in 0..n {
        let mut s = sim.clone();
        s.step(&pose);
        let t = s.stage_times().unwrap_or_default();
        for (a, v) in acc.iter_mut().zip([t.inner, t.field, t.particles, t.conversions]) {
            *a += v;
        }
    }
    println!(
        "stages at 21²/23³, rice in the air (mean of {n}): inner {:.1} µs, field {:.1} µs, particles {:.1} µs, conversions {:.1} µs",
        acc[0] / n as f64 * 1e6,
        acc[1] / n as f64 * 1e6,
        acc[2] / n as f64 * 1e6,
        acc[3] / n as f64 * 1e6
    );
    let _ = c;
}

criterion_group!(benches, steps, stages);
criterion_main!(benches);
