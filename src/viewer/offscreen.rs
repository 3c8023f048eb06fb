//! Offscreen rendering needs no display: an EGL device (Mesa's software
//! one is enough) gives a surfaceless OpenGL context that three-d draws into.

use std::path::Path;
use std::sync::Arc;

use three_d::{Context, DepthTexture2D, Interpolation, RenderTarget, Texture2D, Wrapping};

use super::error::ViewerError;
use super::{draw, layers};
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
    pub fn new() -> Result<Self, ViewerError> {
        use glutin::prelude::*;
        let device = glutin::api::egl::device::Device::query_devices()
            .map_err(|e| ViewerError::graphics("no EGL available for offscreen rendering", e))?
            .next()
            .ok_or(ViewerError::NoEgl(
                "no EGL device for offscreen rendering (install Mesa's libegl1 and libegl-mesa0)",
            ))?;
        // SAFETY: no raw display is passed, as the call requires.
        let display = unsafe { glutin::api::egl::display::Display::with_device(&device, None) }
            .map_err(|e| ViewerError::graphics("the EGL device cannot open a display", e))?;
        let template = glutin::config::ConfigTemplateBuilder::default()
            .with_surface_type(glutin::config::ConfigSurfaceTypes::empty())
            .build();
        // SAFETY: the template is valid and the display outlives the configs.
        let config = unsafe { display.find_configs(template) }
            .map_err(|e| ViewerError::graphics("no EGL configuration", e))?
            .next()
            .ok_or(ViewerError::NoEgl("no EGL configuration without a surface"))?;
        let attributes = glutin::context::ContextAttributesBuilder::new()
            .with_context_api(glutin::context::ContextApi::OpenGl(Some(glutin::context::Version::new(3, 3))))
            .build(None);
        // SAFETY: the configuration comes from this display.
        let current = unsafe { display.create_context(&config, &attributes) }
            .map_err(|e| ViewerError::graphics("cannot create an OpenGL 3.3 context", e))?
            .make_current_surfaceless()
            .map_err(|e| ViewerError::graphics("cannot make the OpenGL context current", e))?;
        // SAFETY: the context is current on this thread and outlives the loader.
        let gl = unsafe {
            glow::Context::from_loader_function(|name| match std::ffi::CString::new(name) {
                Ok(c) => display.get_proc_address(&c).cast(),
                Err(_) => std::ptr::null(),
            })
        };
        let context = Context::from_gl_context(Arc::new(gl)).map_err(|e| ViewerError::graphics("three-d", e))?;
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
pub fn write_png(path: &Path, width: u32, height: u32, pixels: &[[u8; 4]]) -> Result<(), ViewerError> {
    let failed = |source| ViewerError::Png { path: path.to_path_buf(), source };
    let file = std::fs::File::create(path).map_err(|e| failed(png::EncodingError::IoError(e)))?;
    let mut encoder = png::Encoder::new(std::io::BufWriter::new(file), width, height);
    encoder.set_color(png::ColorType::Rgba);
    encoder.set_depth(png::BitDepth::Eight);
    let mut writer = encoder.write_header().map_err(failed)?;
    let rows: Vec<u8> = pixels.iter().flatten().copied().collect();
    writer.write_image_data(&rows).map_err(failed)
}
