//! The live window for `play`, `replay` and the default job. It runs on the
//! main thread and only reads the frames the simulation thread publishes
//! (latest wins); what the user does becomes [`Control`]s for that thread,
//! or — in `play --emulate` — the emulated hand's intent. The simulation
//! never waits for a frame.
//!
//! Keys: Space pause, N single step, + / − replay speed, R restart, H (or
//! Home, or the remote's Home button) rest position, V / L / G / E debug
//! layers, Q or Esc quit. Mouse: drag to orbit (right drag when the left
//! button tilts the emulated pan), wheel to zoom. The panel at the right
//! ([`super::panel`]) has a button for each key, slow motion, the scene,
//! recording and live plots; the overlay says only what the mouse does.

use std::path::PathBuf;
use std::sync::Arc;
use std::time::{Duration, Instant};

use crossbeam_channel::Sender;
use three_d::{
    Camera, ClearState, ColorMaterial, Context, CpuMaterial, CpuTexture, Event, FrameInput, FrameInputGenerator, GUI,
    Gm, Key, MouseButton, Rectangle, RenderTarget, Srgba, SurfaceSettings, TextureData, Vec3, Viewport,
    WindowedContext,
};
use winit::event::WindowEvent;
use winit::event_loop::{ControlFlow, EventLoop};
use winit::platform::run_return::EventLoopExtRunReturn;

use super::draw::{Drawing, default_camera};
use super::error::{NoViewer, ViewerError};
use super::history::History;
use super::layers::Layers;
use super::overlay;
use super::panel::{self, Action, FrameStats, PanelState};
use crate::remote::hand::HandInput;
use crate::session::{Control, Frame, Mailbox};
use crate::stats::RollingMedian;

/// Take a picture of the window and close it (for tests and CI).
#[derive(Debug, Clone)]
pub struct Screenshot {
    /// Where to write the PNG.
    pub path: PathBuf,
    /// After this many seconds of wall time.
    pub after_s: f64,
}

/// What the window shows and whom it talks to.
pub struct WindowOptions {
    /// The window's title.
    pub title: String,
    /// Frames from the simulation thread.
    pub mailbox: Arc<Mailbox>,
    /// Controls to it.
    pub controls: Sender<Control>,
    /// In `play --emulate`: the hand the mouse and keys drive.
    pub hand: Option<Arc<HandInput>>,
    /// A screenshot to take, then close.
    pub screenshot: Option<Screenshot>,
    /// Initial size (logical pixels).
    pub size: (u32, u32),
    /// Set by Ctrl-C: close.
    pub interrupt: Option<Arc<std::sync::atomic::AtomicBool>>,
}

/// Whether a display to open a window on is configured.
pub fn display_available() -> bool {
    if cfg!(any(target_os = "windows", target_os = "macos")) {
        return true;
    }
    ["DISPLAY", "WAYLAND_DISPLAY"].iter().any(|v| std::env::var_os(v).is_some_and(|x| !x.is_empty()))
}

/// [`NoViewer`] where no display is configured.
pub fn check_display() -> Result<(), NoViewer> {
    if display_available() {
        Ok(())
    } else {
        Err(NoViewer("no display for the viewer (neither DISPLAY nor WAYLAND_DISPLAY is set)".into()))
    }
}

/// An event loop, or one sentence why not (winit panics where it cannot
/// connect to the display: caught here, quietly).
fn event_loop() -> Result<EventLoop<()>, NoViewer> {
    check_display()?;
    let hook = std::panic::take_hook();
    std::panic::set_hook(Box::new(|_| {}));
    let made = std::panic::catch_unwind(EventLoop::new);
    std::panic::set_hook(hook);
    made.map_err(|e| {
        let why = e
            .downcast_ref::<String>()
            .cloned()
            .or_else(|| e.downcast_ref::<&str>().map(|s| s.to_string()))
            .unwrap_or_default();
        let why = if why.is_empty() { String::new() } else { format!(" ({why})") };
        NoViewer(format!("cannot connect to the display for the viewer{why}"))
    })
}

/// Opens the window and runs it until it is closed or quit; returns then.
pub fn run(opts: WindowOptions) -> Result<(), ViewerError> {
    let mut event_loop = event_loop()?;
    let window = winit::window::WindowBuilder::new()
        .with_title(&opts.title)
        .with_inner_size(winit::dpi::LogicalSize::new(f64::from(opts.size.0), f64::from(opts.size.1)))
        .build(&event_loop)
        .map_err(|e| NoViewer(format!("cannot open the viewer's window ({e})")))?;
    let context = WindowedContext::from_winit_window(&window, SurfaceSettings::default())
        .or_else(|_| {
            WindowedContext::from_winit_window(&window, SurfaceSettings { multisamples: 0, ..Default::default() })
        })
        .map_err(|e| NoViewer(format!("cannot create an OpenGL context for the viewer ({e})")))?;
    let mut inputs = FrameInputGenerator::from_winit_window(&window);
    let mut app = App::new(&context, opts);
    let mut failure: Option<ViewerError> = None;
    let mut next_frame = Instant::now();
    event_loop.run_return(|event, _, flow| {
        *flow = ControlFlow::WaitUntil(next_frame);
        match event {
            winit::event::Event::MainEventsCleared if Instant::now() >= next_frame => window.request_redraw(),
            winit::event::Event::RedrawRequested(_) => {
                // about 60 frames a second: the simulation keeps the rest of the machine
                next_frame = Instant::now() + Duration::from_millis(16);
                let mut frame = inputs.generate(&context);
                match app.frame(&mut frame) {
                    Ok(true) => *flow = ControlFlow::Exit,
                    Ok(false) => {
                        if let Err(e) = context.swap_buffers() {
                            failure = Some(ViewerError::graphics("the viewer's window failed", e));
                            *flow = ControlFlow::Exit;
                        }
                    }
                    Err(e) => {
                        failure = Some(e);
                        *flow = ControlFlow::Exit;
                    }
                }
            }
            winit::event::Event::WindowEvent { ref event, .. } => {
                inputs.handle_winit_window_event(event);
                match event {
                    WindowEvent::Resized(size) => context.resize(*size),
                    WindowEvent::ScaleFactorChanged { new_inner_size, .. } => context.resize(**new_inner_size),
                    WindowEvent::CloseRequested => *flow = ControlFlow::Exit,
                    _ => {}
                }
            }
            _ => {}
        }
    });
    app.quit();
    failure.map_or(Ok(()), Err)
}

/// The window's state between frames.
struct App {
    context: Context,
    opts: WindowOptions,
    drawing: Drawing,
    camera: Camera,
    layers: Layers,
    last: Option<Frame>,
    dirty: bool,
    /// The overlay, and whether it is a replay's.
    overlay: Option<(Gm<Rectangle, ColorMaterial>, bool)>,
    frame_times: RollingMedian,
    frames: std::collections::VecDeque<Instant>,
    opened: Instant,
    /// Where a left drag that tilts the emulated pan started.
    drag_from: Option<(f32, f32)>,
    home_until: Option<Instant>,
    gui: GUI,
    /// The left button went down over the panel: its drag is the panel's.
    press_in_panel: bool,
    panel_state: PanelState,
    /// The last seconds of figures, for the panel's plots.
    history: History,
}

/// Radians of tilt per pixel of drag.
const TILT_PER_PIXEL: f64 = 0.004;
/// Where the camera orbits.
const TARGET: Vec3 = Vec3 { x: 0.0, y: 0.0, z: 0.05 };

impl App {
    fn new(context: &Context, opts: WindowOptions) -> Self {
        Self {
            context: context.clone(),
            drawing: Drawing::new(context),
            camera: default_camera(opts.size.0, opts.size.1),
            layers: Layers::default(),
            last: None,
            dirty: false,
            overlay: None,
            frame_times: RollingMedian::default(),
            frames: std::collections::VecDeque::new(),
            opened: Instant::now(),
            drag_from: None,
            home_until: None,
            gui: GUI::new(context),
            press_in_panel: false,
            panel_state: PanelState::default(),
            history: History::default(),
            opts,
        }
    }

    fn send(&self, c: Control) {
        // the simulation thread gone means it ended: nothing to tell it
        let _ = self.opts.controls.send(c);
    }

    fn quit(&self) {
        self.send(Control::Quit);
        if let Some(h) = &self.opts.hand {
            h.update(|t| t.home = false);
        }
    }

    /// One frame; true when the window should close.
    fn frame(&mut self, input: &mut FrameInput) -> Result<bool, ViewerError> {
        let start = Instant::now();
        let panel_px = (panel::WIDTH * input.device_pixel_ratio).round() as u32;
        let hand = self.opts.hand.clone();
        for action in self.panel(input) {
            let quit = match action {
                Action::Key(k) => self.key(k, hand.as_deref()),
                Action::Send(c) => {
                    self.send(c);
                    false
                }
            };
            if quit {
                return Ok(true);
            }
        }
        let panel_from = input.viewport.width.saturating_sub(panel_px) as f32;
        if self.handle_events(&mut input.events, panel_from) {
            return Ok(true);
        }
        let interrupted = self.opts.interrupt.as_ref().is_some_and(|i| i.load(std::sync::atomic::Ordering::Relaxed));
        if interrupted || self.opts.mailbox.ended.load(std::sync::atomic::Ordering::Relaxed) {
            // the simulation thread is done (play over, or it failed): nothing more to show
            return Ok(true);
        }
        if self.home_until.is_some_and(|t| Instant::now() >= t) {
            self.home_until = None;
            if let Some(h) = &self.opts.hand {
                h.update(|t| t.home = false);
            }
        }
        self.opts.mailbox.want_field.store(self.layers.need_field(), std::sync::atomic::Ordering::Relaxed);
        if let Some(f) = self.opts.mailbox.take() {
            self.history.push(&f.status);
            self.last = Some(f);
            self.dirty = true;
        }
        if let (true, Some(f)) = (self.dirty, &self.last) {
            self.drawing.update(&f.snapshot, f.field.as_ref(), self.layers);
            self.dirty = false;
        }
        let scene = Viewport { width: input.viewport.width.saturating_sub(panel_px).max(1), ..input.viewport };
        self.camera.set_viewport(scene);
        let screen = input.screen();
        self.drawing.draw(&screen, &self.camera);
        self.draw_overlay(&screen, scene);
        screen.write(|| self.gui.render()).map_err(|e| ViewerError::graphics("the viewer's panel failed", e))?;
        self.opts.mailbox.shown.store(true, std::sync::atomic::Ordering::Relaxed);
        self.frame_times.push(start.elapsed().as_secs_f64());
        let now = Instant::now();
        self.frames.push_back(now);
        while self.frames.front().is_some_and(|t| now.duration_since(*t) > Duration::from_secs(1)) {
            self.frames.pop_front();
        }
        if let Some(shot) = &self.opts.screenshot {
            if self.opened.elapsed().as_secs_f64() >= shot.after_s {
                let pixels: Vec<[u8; 4]> = screen.read_color();
                super::write_png(&shot.path, input.viewport.width, input.viewport.height, &pixels)?;
                return Ok(true);
            }
        }
        Ok(false)
    }

    /// The panel laid out over this frame's events; its clicks.
    fn panel(&mut self, input: &mut FrameInput) -> Vec<Action> {
        let none = crate::session::Status::default();
        let shown = panel::Shown {
            status: self.last.as_ref().map_or(&none, |f| &f.status),
            frame: self.frame_stats(),
            layers: self.layers,
            emulated_hand: self.opts.hand.is_some(),
            history: &self.history,
        };
        let mut actions = Vec::new();
        let state = &mut self.panel_state;
        self.gui.update(&mut input.events, input.accumulated_time, input.viewport, input.device_pixel_ratio, |ui| {
            actions = panel::show(ui, &shown, state)
        });
        actions
    }

    fn frame_stats(&self) -> FrameStats {
        FrameStats {
            fps: self.frames.len() as f64,
            frame_s: self.frame_times.median(),
            grains: self.drawing.grain_count(),
        }
    }

    /// Keys and mouse not the panel's (it starts at x `panel_from`); true on quit.
    fn handle_events(&mut self, events: &mut [Event], panel_from: f32) -> bool {
        let hand = self.opts.hand.clone();
        for event in events.iter_mut() {
            match event {
                Event::MousePress { position, handled: false, .. } if position.x >= panel_from => {
                    self.press_in_panel = true;
                }
                Event::MouseWheel { position, .. } if position.x >= panel_from => {}
                Event::MouseMotion { .. } if self.press_in_panel => {}
                Event::MouseRelease { .. } if self.press_in_panel => self.press_in_panel = false,
                Event::KeyPress { kind, handled: false, .. } if self.key(*kind, hand.as_deref()) => return true,
                Event::MousePress { button: MouseButton::Left, position, handled: false, .. } if hand.is_some() => {
                    self.drag_from = Some((position.x, position.y));
                }
                Event::MouseRelease { button: MouseButton::Left, .. } if hand.is_some() => {
                    self.drag_from = None;
                    if let Some(h) = &hand {
                        h.update(|t| (t.pitch, t.roll) = (0.0, 0.0));
                    }
                }
                Event::MouseMotion { button: Some(MouseButton::Left), position, .. } if hand.is_some() => {
                    if let (Some(h), Some((x0, y0))) = (&hand, self.drag_from) {
                        let (dx, dy) = (f64::from(position.x - x0), f64::from(position.y - y0));
                        h.update(|t| (t.pitch, t.roll) = (dy * TILT_PER_PIXEL, dx * TILT_PER_PIXEL));
                    }
                }
                Event::MouseMotion { button: Some(b), delta, .. }
                    if *b == MouseButton::Right || (*b == MouseButton::Left && hand.is_none()) =>
                {
                    self.camera.rotate_around_with_fixed_up(TARGET, 0.01 * delta.0, 0.01 * delta.1);
                }
                Event::MouseWheel { delta, .. } => {
                    let distance = three_d::InnerSpace::magnitude(self.camera.position() - TARGET);
                    let amount = distance * (1.0 - (-delta.1 * 0.01).exp());
                    self.camera.zoom_towards(TARGET, amount, 0.1, 3.0);
                }
                _ => {}
            }
        }
        false
    }

    /// One key; true on quit.
    fn key(&mut self, key: Key, hand: Option<&HandInput>) -> bool {
        match key {
            Key::Q | Key::Escape => return true,
            Key::Space => self.send(Control::TogglePause),
            Key::N => self.send(Control::Step),
            Key::Plus | Key::Equals => self.send(Control::Speed(2.0)),
            Key::Minus => self.send(Control::Speed(0.5)),
            Key::R => self.send(Control::Restart),
            Key::H | Key::Home => match hand {
                // the emulated remote's own Home button: the recording holds the press
                Some(h) => {
                    h.update(|t| t.home = true);
                    self.home_until = Some(Instant::now() + Duration::from_millis(150));
                }
                None => self.send(Control::ResetRest),
            },
            Key::T | Key::ArrowUp if hand.is_some() => {
                if let Some(h) = hand {
                    h.update(|t| t.tosses += 1);
                }
            }
            Key::F if hand.is_some() => {
                if let Some(h) = hand {
                    h.update(|t| t.turned_over = !t.turned_over);
                }
            }
            Key::V => self.toggle(|l| &mut l.voxels),
            Key::L => self.toggle(|l| &mut l.labels),
            Key::G => self.toggle(|l| &mut l.regions),
            Key::E => self.toggle(|l| &mut l.hypersurface),
            _ => {}
        }
        false
    }

    fn toggle(&mut self, which: fn(&mut Layers) -> &mut bool) {
        let flag = which(&mut self.layers);
        *flag = !*flag;
        self.dirty = true;
    }

    /// The overlay, made again only when the session's kind shows.
    fn draw_overlay(&mut self, screen: &RenderTarget<'_>, viewport: Viewport) {
        let replay = self.last.as_ref().is_some_and(|f| f.status.speed.is_some());
        if self.overlay.as_ref().is_none_or(|o| o.1 != replay) {
            let lines = overlay::lines(replay, self.opts.hand.is_some());
            let width = viewport.width.clamp(200, 760);
            self.overlay = overlay::rasterise(&lines, width).map(|(w, h, pixels)| {
                let texture =
                    CpuTexture { data: TextureData::RgbaU8(pixels), width: w, height: h, ..Default::default() };
                let material = ColorMaterial::new_transparent(
                    &self.context,
                    &CpuMaterial { albedo: Srgba::WHITE, albedo_texture: Some(texture), ..Default::default() },
                );
                let centre = (w as f32 / 2.0 + 8.0, viewport.height as f32 - h as f32 / 2.0 - 8.0);
                (
                    Gm::new(Rectangle::new(&self.context, centre, three_d::degrees(0.0), w as f32, h as f32), material),
                    replay,
                )
            });
        }
        if let Some((o, _)) = &self.overlay {
            screen.clear(ClearState::depth(1.0));
            screen.render(Camera::new_2d(viewport), o, &[]);
        }
    }
}
