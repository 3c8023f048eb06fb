//! Drawing the pan and the rice, offscreen (`chahan render`). The viewer
//! only reads the simulator's snapshots; the simulation never waits for it.
//!
//! Offscreen rendering needs no display: an EGL device (Mesa's software
//! one is enough) gives a surfaceless OpenGL context that three-d draws into.

pub mod draw;
pub mod layers;
pub mod live;
pub mod overlay;
pub mod texture;
pub mod window;

use std::path::Path;
use std::sync::Arc;

use anyhow::{Context as _, Result, anyhow};
use three_d::{Context, DepthTexture2D, Interpolation, RenderTarget, Texture2D, Wrapping};

use crate::sim::Snapshot;

/// What one offscreen frame shows.
#[derive(Clone, Copy)]
pub struct Shown<'a> {
    /// The simulator's snapshot.
    pub snapshot: &'a Snapshot,
    /// The probability field, for the debug layers.
    pub field: Option<&'a crate::sim::probability_field::ProbabilityField>,
    /// The debug layers drawn.
    pub layers: layers::Layers,
}

/// An OpenGL context with no window.
pub struct Offscreen {
    /// three-d's context.
    pub context: Context,
    _current: glutin::api::egl::context::PossiblyCurrentContext,
}

impl Offscreen {
    /// A surfaceless context on the first EGL device, or one sentence why not.
    pub fn new() -> Result<Self> {
        use glutin::prelude::*;
        let device = glutin::api::egl::device::Device::query_devices()
            .map_err(|e| anyhow!("no EGL available for offscreen rendering ({e})"))?
            .next()
            .context("no EGL device for offscreen rendering (install Mesa's libegl1 and libegl-mesa0)")?;
        // SAFETY: no raw display is passed, as the call requires.
        let display = unsafe { glutin::api::egl::display::Display::with_device(&device, None) }
            .map_err(|e| anyhow!("the EGL device cannot open a display ({e})"))?;
        let template = glutin::config::ConfigTemplateBuilder::default()
            .with_surface_type(glutin::config::ConfigSurfaceTypes::empty())
            .build();
        // SAFETY: the template is valid and the display outlives the configs.
        let config = unsafe { display.find_configs(template) }
            .map_err(|e| anyhow!("no EGL configuration ({e})"))?
            .next()
            .context("no EGL configuration without a surface")?;
        let attributes = glutin::context::ContextAttributesBuilder::new()
            .with_context_api(glutin::context::ContextApi::OpenGl(Some(glutin::context::Version::new(3, 3))))
            .build(None);
        // SAFETY: the configuration comes from this display.
        let current = unsafe { display.create_context(&config, &attributes) }
            .map_err(|e| anyhow!("cannot create an OpenGL 3.3 context ({e})"))?
            .make_current_surfaceless()
            .map_err(|e| anyhow!("cannot make the OpenGL context current ({e})"))?;
        // SAFETY: the context is current on this thread and outlives the loader.
        let gl = unsafe {
            glow::Context::from_loader_function(|name| match std::ffi::CString::new(name) {
                Ok(c) => display.get_proc_address(&c).cast(),
                Err(_) => std::ptr::null(),
            })
        };
        let context = Context::from_gl_context(Arc::new(gl)).map_err(|e| anyhow!("three-d: {e}"))?;
        Ok(Self { context, _current: current })
    }

    /// Draws a snapshot into `width × height` RGBA pixels.
    pub fn render(&self, drawing: &mut draw::Drawing, frame: Shown<'_>, width: u32, height: u32) -> Vec<[u8; 4]> {
        drawing.update(frame.snapshot, frame.field, frame.layers);
        let color = Texture2D::new_empty::<[u8; 4]>(
            &self.context,
            width,
            height,
            Interpolation::Nearest,
            Interpolation::Nearest,
            None,
            Wrapping::ClampToEdge,
            Wrapping::ClampToEdge,
        );
        let depth =
            DepthTexture2D::new::<f32>(&self.context, width, height, Wrapping::ClampToEdge, Wrapping::ClampToEdge);
        let target = RenderTarget::new(color.as_color_target(None), depth.as_depth_target());
        drawing.draw(&target, &draw::default_camera(width, height));
        target.read_color()
    }
}

/// Writes RGBA pixels (rows from the top, as three-d returns them) as a PNG.
pub fn write_png(path: &Path, width: u32, height: u32, pixels: &[[u8; 4]]) -> Result<()> {
    let file = std::fs::File::create(path).with_context(|| format!("cannot write {}", path.display()))?;
    let mut encoder = png::Encoder::new(std::io::BufWriter::new(file), width, height);
    encoder.set_color(png::ColorType::Rgba);
    encoder.set_depth(png::BitDepth::Eight);
    let mut writer = encoder.write_header().with_context(|| format!("cannot write {}", path.display()))?;
    let rows: Vec<u8> = pixels.iter().flatten().copied().collect();
    writer.write_image_data(&rows).with_context(|| format!("cannot write {}", path.display()))
}

/// What `chahan render` draws.
#[derive(Debug, Clone)]
pub struct RenderOptions {
    /// Frames per second of simulated time.
    pub fps: f64,
    /// One frame at this time instead (s).
    pub at: Option<f64>,
    /// Image width.
    pub width: u32,
    /// Image height.
    pub height: u32,
    /// Debug layers to draw.
    pub layers: layers::Layers,
}

/// Replays `path` headless and writes PNG frames into `out`; returns their paths.
pub fn render_recording(path: &Path, out: &Path, opts: &RenderOptions) -> Result<Vec<std::path::PathBuf>> {
    let rec = crate::recording::read(path)?;
    let prepared = crate::replay::Prepared::new(&rec, path, &crate::replay::ReplayOptions::default(), true)?;
    std::fs::create_dir_all(out).with_context(|| format!("cannot create {}", out.display()))?;
    let offscreen = Offscreen::new()?;
    let mut drawing = draw::Drawing::new(&offscreen.context);
    let mut pipeline = prepared.pipeline()?;
    let samples = &prepared.samples;
    let step = 1.0 / opts.fps.max(1e-3);
    let mut next = opts.at.unwrap_or(0.0);
    let mut written = Vec::new();
    for s in samples {
        pipeline.push(s, &mut |_| {});
        while pipeline.sim().time() >= next && (opts.at.is_none() || written.is_empty()) {
            let snapshot = pipeline.sim().snapshot();
            let field = if opts.layers.need_field() { pipeline.sim().field().cloned() } else { None };
            let shown = Shown { snapshot: &snapshot, field: field.as_ref(), layers: opts.layers };
            let pixels = offscreen.render(&mut drawing, shown, opts.width, opts.height);
            let file = out.join(format!("frame_{:05}.png", written.len()));
            write_png(&file, opts.width, opts.height, &pixels)?;
            written.push(file);
            next += step;
        }
        if opts.at.is_some() && !written.is_empty() {
            break;
        }
    }
    if written.is_empty() {
        anyhow::bail!("{} is shorter than the time asked for", path.display());
    }
    Ok(written)
}
