//! What a frame of the viewer costs with about 15 000 grains: the toss
//! recording's snapshot with the rice in the air, plus outer particles
//! until the grain count reaches the target, drawn offscreen at the
//! window's size. Prints the median of building the frame (CPU: meshes and
//! instances) and of drawing it (until the pixels are read back, so the
//! GPU — here Mesa's software rasteriser — has finished).
//!
//! `cargo run --release --example frame_cost [-- GRAINS]`

use std::path::Path;
use std::time::Instant;

use chahan::replay::{Prepared, ReplayOptions};
use chahan::sim::particles::Particle;
use chahan::stats::median;
use chahan::viewer::draw::{Drawing, default_camera};
use chahan::viewer::layers::Layers;
use nalgebra::Vector3;
use three_d::{DepthTexture2D, Interpolation, RenderTarget, Texture2D, Wrapping};

fn main() -> anyhow::Result<()> {
    let target: usize = std::env::args().nth(1).map_or(Ok(15_000), |a| a.parse())?;
    let path = Path::new("recordings/tosses.jsonl");
    let prepared = Prepared::new(&chahan::recording::read(path)?, path, &ReplayOptions::default(), true)?;
    let mut pipeline = prepared.pipeline()?;
    for s in prepared.samples.iter().take_while(|s| s.t - prepared.samples[0].t < 2.15) {
        pipeline.push(s, &mut |_| {});
    }
    let mut snapshot = pipeline.sim().snapshot();
    let offscreen = chahan::viewer::Offscreen::new()?;
    let mut drawing = Drawing::new(&offscreen.context);
    drawing.update(&snapshot, None, Layers::default());
    // a cloud of 12-grain clumps over the pan until the count is reached
    let mut k = 0usize;
    while drawing.grain_count() < target {
        for _ in 0..200 {
            let a = k as f64 * 2.399;
            let r = 0.15 * ((k % 997) as f64 / 997.0).sqrt();
            let position = Vector3::new(r * a.cos(), r * a.sin(), 0.05 + 0.1 * ((k % 61) as f64 / 61.0));
            snapshot.particles.push(Particle {
                position,
                velocity: Vector3::zeros(),
                volume: 7.2e-6,
                radius: 0.006,
                id: 0,
            });
            k += 1;
        }
        drawing.update(&snapshot, None, Layers::default());
    }
    let (w, h) = (1024, 720);
    let color = Texture2D::new_empty::<[u8; 4]>(
        &offscreen.context,
        w,
        h,
        Interpolation::Nearest,
        Interpolation::Nearest,
        None,
        Wrapping::ClampToEdge,
        Wrapping::ClampToEdge,
    );
    let depth = DepthTexture2D::new::<f32>(&offscreen.context, w, h, Wrapping::ClampToEdge, Wrapping::ClampToEdge);
    let camera = default_camera(w, h);
    let (mut build, mut draw) = (Vec::new(), Vec::new());
    for step in 0..25 {
        snapshot.step = step;
        let t0 = Instant::now();
        drawing.update(&snapshot, None, Layers::default());
        let t1 = Instant::now();
        let target = RenderTarget::new(color.as_color_target(None), depth.as_depth_target());
        drawing.draw(&target, &camera);
        let _pixels: Vec<[u8; 4]> = target.read_color();
        build.push((t1 - t0).as_secs_f64());
        draw.push(t1.elapsed().as_secs_f64());
    }
    println!(
        "{} grains at {w}×{h}: build {:.1} ms, draw {:.1} ms (medians of 25 frames; software OpenGL here)",
        drawing.grain_count(),
        median(&build) * 1e3,
        median(&draw) * 1e3
    );
    Ok(())
}
