//! The panel at the window's right (egui, through three-d): the session's
//! controls (a button for every key), the scene to play in, a recording to
//! start and stop, live plots of the last seconds, the rice in each region,
//! the step's cost and the remote's state.

use std::path::PathBuf;
use std::time::{Duration, Instant};

use three_d::Key;
use three_d::egui;

use super::history::History;
use super::layers::Layers;
use crate::session::{Control, Setup, Status};
use crate::sim::{Model, PanShape};

/// The panel's width (logical points).
pub const WIDTH: f32 = 250.0;

/// Frame figures the window measures.
#[derive(Debug, Clone, Copy, Default)]
pub struct FrameStats {
    /// Frames drawn in the last second.
    pub fps: f64,
    /// Median CPU time to build and draw a frame over the last second (s).
    pub frame_s: f64,
    /// Grains drawn.
    pub grains: usize,
}

/// What a click asks for.
#[derive(Debug, Clone, PartialEq)]
pub enum Action {
    /// What this key does.
    Key(Key),
    /// A control the keys do not have.
    Send(Control),
}

/// What the panel shows.
pub struct Shown<'a> {
    /// The latest status.
    pub status: &'a Status,
    /// The window's own figures.
    pub frame: FrameStats,
    /// The debug layers drawn.
    pub layers: Layers,
    /// The mouse and keys drive an emulated remote.
    pub emulated_hand: bool,
    /// The last seconds of figures, for the plots.
    pub history: &'a History,
}

/// What the panel keeps between frames.
#[derive(Debug, Clone)]
pub struct PanelState {
    /// The file a recording started now would write.
    pub file: String,
    /// A set-up asked for and not yet in the status (shown meanwhile).
    pending: Option<(Setup, Instant)>,
    /// The angle of repose while its slider is dragged.
    repose: Option<f64>,
}

impl Default for PanelState {
    fn default() -> Self {
        Self { file: default_file(std::time::SystemTime::now()), pending: None, repose: None }
    }
}

/// `chahan-YYYYMMDD-HHMMSS.jsonl` (UTC) in the current folder.
pub fn default_file(now: std::time::SystemTime) -> String {
    let s = now.duration_since(std::time::UNIX_EPOCH).map_or(0, |d| d.as_secs());
    let (days, rest) = (s / 86_400, s % 86_400);
    // days since 1970-01-01 to a civil date (Hinnant's algorithm)
    let z = days as i64 + 719_468;
    let era = z.div_euclid(146_097);
    let doe = z.rem_euclid(146_097);
    let yoe = (doe - doe / 1460 + doe / 36_524 - doe / 146_096) / 365;
    let doy = doe - (365 * yoe + yoe / 4 - yoe / 100);
    let mp = (5 * doy + 2) / 153;
    let day = doy - (153 * mp + 2) / 5 + 1;
    let month = if mp < 10 { mp + 3 } else { mp - 9 };
    let year = yoe + era * 400 + i64::from(month <= 2);
    format!("chahan-{year:04}{month:02}{day:02}-{:02}{:02}{:02}.jsonl", rest / 3600, rest / 60 % 60, rest % 60)
}

/// Lays the panel out in `ui`; the clicks, in order.
pub fn show(ui: &mut egui::Ui, shown: &Shown<'_>, state: &mut PanelState) -> Vec<Action> {
    let mut out = Vec::new();
    egui::Panel::right("chahan-panel").exact_size(WIDTH).resizable(false).show_inside(ui, |ui| {
        egui::ScrollArea::vertical().show(ui, |ui| {
            controls(ui, shown, &mut out);
            ui.separator();
            scene(ui, shown.status, state, &mut out);
            if shown.status.speed.is_none() {
                ui.separator();
                recording(ui, shown.status, state, &mut out);
                ui.separator();
                // what a player holding the remote looks for first
                figures(ui, shown, |section| section == "Remote");
            }
            ui.separator();
            plots(ui, shown.history);
            ui.separator();
            figures(ui, shown, |section| section != "Remote");
        });
    });
    out
}

fn button(ui: &mut egui::Ui, label: &str, action: Action, out: &mut Vec<Action>) {
    if ui.button(label).clicked() {
        out.push(action);
    }
}

fn controls(ui: &mut egui::Ui, shown: &Shown<'_>, out: &mut Vec<Action>) {
    let s = shown.status;
    ui.heading("chahan");
    ui.label(&s.source);
    if let Some(speed) = s.speed {
        ui.horizontal(|ui| {
            button(ui, if s.paused { "Resume (Space)" } else { "Pause (Space)" }, Action::Key(Key::Space), out);
            button(ui, "Step (N)", Action::Key(Key::N), out);
        });
        ui.horizontal(|ui| {
            ui.label("speed");
            for (label, x) in [("×1", 1.0), ("×¼", 0.25), ("×1/10", 0.1)] {
                if ui.selectable_label((speed - x).abs() < 1e-9, label).clicked() {
                    out.push(Action::Send(Control::SetSpeed(x)));
                }
            }
            button(ui, "½ (−)", Action::Key(Key::Minus), out);
            button(ui, "2 (+)", Action::Key(Key::Plus), out);
        });
        button(ui, "Restart, rice refilled (R)", Action::Key(Key::R), out);
    } else {
        button(ui, "Refill the rice", Action::Send(Control::Refill), out);
        ui.label("pause and slow motion: replays only");
    }
    ui.horizontal(|ui| {
        button(ui, "Rest position (H)", Action::Key(Key::H), out);
        button(ui, "Quit (Q)", Action::Key(Key::Q), out);
    });
    if shown.emulated_hand {
        ui.horizontal(|ui| {
            button(ui, "Toss (T)", Action::Key(Key::T), out);
            button(ui, "Turn over (F)", Action::Key(Key::F), out);
        });
    }
    let l = shown.layers;
    ui.horizontal_wrapped(|ui| {
        for (on, label, key) in [
            (l.voxels, "voxels (V)", Key::V),
            (l.labels, "labels (L)", Key::L),
            (l.regions, "regions (G)", Key::G),
            (l.hypersurface, "hypersurface (E)", Key::E),
        ] {
            if ui.selectable_label(on, label).clicked() {
                out.push(Action::Key(key));
            }
        }
    });
}

/// The grids offered (cells along a side).
const GRIDS: [usize; 5] = [21, 31, 41, 61, 81];
/// The steps offered (Hz).
const RATES: [f64; 5] = [120.0, 240.0, 300.0, 480.0, 600.0];
/// The angles of repose the slider spans (degrees).
const REPOSE: std::ops::RangeInclusive<f64> = 10.0..=60.0;

fn step_label(dt: f64) -> String {
    format!("{:.2} ms ({:.0} Hz)", dt * 1e3, if dt > 0.0 { 1.0 / dt } else { 0.0 })
}

/// The scene's controls: a change is a new simulator, at once.
fn scene(ui: &mut egui::Ui, s: &Status, state: &mut PanelState, out: &mut Vec<Action>) {
    if let Some((want, at)) = state.pending {
        if want == s.setup || at.elapsed() > Duration::from_secs(2) {
            state.pending = None;
        }
    }
    let now = state.pending.map_or(s.setup, |p| p.0);
    let mut want = now;
    ui.strong("Scene");
    ui.horizontal(|ui| {
        ui.label("pan");
        ui.radio_value(&mut want.pan, PanShape::Flat, "flat");
        ui.radio_value(&mut want.pan, PanShape::Wok, "wok");
    });
    ui.horizontal(|ui| {
        ui.label("model");
        ui.radio_value(&mut want.model, Model::Granular, "granular");
        ui.radio_value(&mut want.model, Model::Thesis, "thesis");
    });
    ui.horizontal(|ui| {
        ui.label("grid");
        egui::ComboBox::from_id_salt("grid").selected_text(format!("{0}² cells", now.grid)).show_ui(ui, |ui| {
            let mut grids = GRIDS.to_vec();
            if !grids.contains(&now.grid) && now.grid > 0 {
                grids.push(now.grid);
                grids.sort_unstable();
            }
            for n in grids {
                ui.selectable_value(&mut want.grid, n, format!("{n}² ({} cells)", n * n));
            }
        });
    });
    ui.horizontal(|ui| {
        ui.label("step");
        egui::ComboBox::from_id_salt("step").selected_text(step_label(now.dt)).show_ui(ui, |ui| {
            for hz in RATES {
                ui.selectable_value(&mut want.dt, 1.0 / hz, step_label(1.0 / hz));
            }
        });
    });
    let mut repose = state.repose.unwrap_or(now.repose_deg);
    let slider = ui.add(egui::Slider::new(&mut repose, REPOSE).step_by(1.0).suffix("°").text("repose"));
    if slider.dragged() {
        state.repose = Some(repose);
    }
    if slider.drag_stopped() || (slider.changed() && !slider.dragged()) {
        state.repose = None;
        want.repose_deg = repose;
    }
    if want != now {
        state.pending = Some((want, Instant::now()));
        out.push(Action::Send(Control::Rebuild(want)));
    }
    let hint = if s.speed.is_some() {
        "a new scene restarts the replay from 0 s"
    } else {
        "a new scene: the pan full again at once"
    };
    // one line whatever it says, so that what follows stays where it is
    ui.add(egui::Label::new(s.note.as_deref().unwrap_or(hint)).truncate());
}

/// Live play: the file to record into, and the button.
fn recording(ui: &mut egui::Ui, s: &Status, state: &mut PanelState, out: &mut Vec<Action>) {
    ui.strong("Recording");
    match &s.recording {
        Some(file) => {
            let mut file = file.clone();
            ui.add_enabled(false, egui::TextEdit::singleline(&mut file).desired_width(f32::INFINITY));
            button(ui, "Stop recording", Action::Send(Control::Record(None)), out);
            ui.colored_label(egui::Color32::from_rgb(230, 80, 70), "recording");
        }
        None => {
            ui.add(egui::TextEdit::singleline(&mut state.file).desired_width(f32::INFINITY));
            let name = state.file.trim();
            if ui.add_enabled(!name.is_empty(), egui::Button::new("Start recording")).clicked() {
                out.push(Action::Send(Control::Record(Some(PathBuf::from(name)))));
                state.file = default_file(std::time::SystemTime::now());
            }
            ui.add(egui::Label::new(s.recording_note.as_deref().unwrap_or("not recording")).truncate());
        }
    }
}

/// The plots' colours: step, budget; pitch, roll; inner, upper, outer, spilled.
const COST: [egui::Color32; 2] = [egui::Color32::from_rgb(120, 210, 120), egui::Color32::from_rgb(230, 80, 70)];
const TILT: [egui::Color32; 2] = [egui::Color32::from_rgb(100, 170, 250), egui::Color32::from_rgb(240, 200, 60)];
const RICE: [egui::Color32; 4] = [
    egui::Color32::from_rgb(240, 225, 170),
    egui::Color32::from_rgb(250, 150, 60),
    egui::Color32::from_rgb(230, 80, 70),
    egui::Color32::from_rgb(160, 160, 160),
];

/// A plot's title and its series' names in their colours.
fn legend(ui: &mut egui::Ui, title: &str, names: &[(&str, egui::Color32)]) {
    ui.horizontal(|ui| {
        ui.spacing_mut().item_spacing.x = 6.0;
        ui.label(title);
        for (name, colour) in names {
            ui.colored_label(*colour, *name);
        }
    });
}

/// The last seconds: step cost against its budget, tilt, volumes.
fn plots(ui: &mut egui::Ui, history: &History) {
    use egui_plot::{HLine, Line, Plot};
    let end = history.last_t().unwrap_or(0.0);
    let plot = |id: &str| {
        Plot::new(id.to_string())
            .height(56.0)
            .allow_drag(false)
            .allow_zoom(false)
            .allow_scroll(false)
            .allow_boxed_zoom(false)
            .allow_double_click_reset(false)
            .show_x(false)
            .show_y(false)
            .show_axes([false, true])
            .include_x(end - History::SPAN_S)
            .include_x(end)
            .include_y(0.0)
            .y_axis_min_width(30.0)
    };
    ui.strong(format!("The last {:.0} s", History::SPAN_S));
    // the cost on a log scale: tens of µs against a budget of milliseconds
    // would otherwise lie on the axis
    legend(ui, "step (ms, log):", &[("cost", COST[0]), ("budget", COST[1])]);
    let budget = history.points().last().map_or(1.0, |p| p.budget_ms);
    let log = |ms: f64| ms.max(1e-3).log10();
    let decade = |m: egui_plot::GridMark, _: &std::ops::RangeInclusive<f64>| {
        format!("{:.*}", (-m.value.round()).max(0.0) as usize, 10f64.powf(m.value.round()))
    };
    let cost = plot("cost")
        .include_y(-2.0)
        .include_y(log(budget * 4.0))
        .y_grid_spacer(egui_plot::uniform_grid_spacer(|_| [1.0, 1.0, 1.0]))
        .y_axis_formatter(decade);
    cost.show(ui, |p| {
        p.hline(HLine::new("budget", log(budget)).color(COST[1]));
        p.line(Line::new("cost", history.series(|q| Some(log(q.step_ms)))).color(COST[0]).width(1.5));
    });
    legend(ui, "tilt (°):", &[("pitch", TILT[0]), ("roll", TILT[1])]);
    plot("tilt").include_y(-10.0).include_y(10.0).show(ui, |p| {
        p.line(Line::new("pitch", history.series(|q| q.tilt_deg.map(|t| t.0))).color(TILT[0]).width(1.5));
        p.line(Line::new("roll", history.series(|q| q.tilt_deg.map(|t| t.1))).color(TILT[1]).width(1.5));
    });
    let names = ["inner", "upper", "outer", "spilled"];
    legend(ui, "cm³:", &[(names[0], RICE[0]), (names[1], RICE[1]), (names[2], RICE[2]), (names[3], RICE[3])]);
    plot("volumes").show(ui, |p| {
        for (k, name) in names.into_iter().enumerate() {
            p.line(Line::new(name, history.series(|q| Some(q.volumes[k]))).color(RICE[k]).width(1.5));
        }
    });
}

/// The panel's figures as (name, value) rows, by section.
pub fn rows(shown: &Shown<'_>) -> Vec<(&'static str, Vec<(&'static str, String)>)> {
    let s = shown.status;
    let mut time = format!("{:.2} s", s.t);
    if let Some(d) = s.duration {
        time += &format!(" / {d:.2} s");
    }
    if s.paused {
        time += "  paused";
    }
    let mut session = vec![("time", time)];
    if let Some(speed) = s.speed {
        session.push(("speed", format!("×{}", trim(speed))));
    }
    let t = &s.totals;
    let cm3 = |v: f64| format!("{:.1} cm³", v * 1e6);
    let rice = vec![
        ("inner", cm3(t.inner)),
        ("upper", cm3(t.upper)),
        ("outer", cm3(t.outer)),
        ("spilled", cm3(t.spilled)),
        ("grains drawn", shown.frame.grains.to_string()),
    ];
    let cost = vec![
        ("step", format!("{:.0} µs of {:.0} µs", s.step_median_s * 1e6, s.step_budget_s * 1e6)),
        ("behind", format!("{} steps", s.steps_behind)),
        ("frame", format!("{:.1} ms, {:.0} fps", shown.frame.frame_s * 1e3, shown.frame.fps)),
    ];
    let mut out = vec![("Session", session), ("Rice", rice), ("Cost", cost)];
    if s.speed.is_none() {
        let mut remote = Vec::new();
        if let Some(m) = &s.remote_model {
            remote.push(("model", m.clone()));
        }
        if let Some(d) = &s.remote_detail {
            remote.push(("", d.clone()));
        }
        if let Some(c) = s.connected {
            remote.push(("link", if c { "connected" } else { "disconnected: waiting for it" }.into()));
        }
        remote.push(("MotionPlus", if s.motion_plus.is_empty() { "—".into() } else { s.motion_plus.clone() }));
        if let Some(b) = s.battery {
            // a full set of batteries reads about 0xC8 (200)
            remote.push(("battery", format!("{:.0} %", (f64::from(b) / 2.0).min(100.0))));
        }
        if let Some(known) = s.bias_known {
            remote.push(("gyro bias", if known { "learnt" } else { "learning: hold it still" }.into()));
        }
        if let Some(l) = s.latency_median_s {
            remote.push(("latency", format!("{:.2} ms", l * 1e3)));
        }
        remote.push(("warning", s.warning.clone().unwrap_or_else(|| "none".into())));
        out.push(("Remote", remote));
    }
    out
}

fn trim(x: f64) -> String {
    let s = format!("{x:.3}");
    s.trim_end_matches('0').trim_end_matches('.').to_string()
}

/// The sections of [`rows`] that `which` names.
fn figures(ui: &mut egui::Ui, shown: &Shown<'_>, which: fn(&str) -> bool) {
    let s = shown.status;
    for (section, rows) in rows(shown).into_iter().filter(|(section, _)| which(section)) {
        ui.strong(section);
        if section == "Remote" && s.bias_known == Some(false) {
            ui.colored_label(egui::Color32::from_rgb(250, 200, 80), crate::session::bias_message(false));
        }
        egui::Grid::new(section).num_columns(2).striped(true).show(ui, |ui| {
            for (name, value) in rows {
                ui.label(name);
                ui.add(egui::Label::new(value).wrap());
                ui.end_row();
            }
        });
        if section == "Cost" && s.step_budget_s > 0.0 {
            let share = (s.step_median_s / s.step_budget_s) as f32;
            ui.add(egui::ProgressBar::new(share.min(1.0)).text(format!("{:.0} % of real time", share * 100.0)));
        }
        ui.add_space(6.0);
    }
    if let (true, Some(why)) = (which("Session"), &s.ended) {
        ui.label(format!("ended: {why}"));
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_panel_names_the_remote_only_live() {
        let live = Status {
            remote_model: Some("Wii Remote Plus".into()),
            remote_detail: Some("RVL-CNT-01-TR, emulated".into()),
            connected: Some(false),
            warning: Some("battery low".into()),
            t: 1.5,
            ..Status::default()
        };
        let history = History::default();
        let shown = Shown {
            status: &live,
            frame: FrameStats::default(),
            layers: Layers::default(),
            emulated_hand: false,
            history: &history,
        };
        let r = rows(&shown);
        let find = |r: &[(&str, Vec<(&str, String)>)], section: &str, name: &str| {
            r.iter()
                .find(|(s, _)| *s == section)
                .and_then(|(_, rows)| rows.iter().find(|(n, _)| *n == name))
                .map(|r| r.1.clone())
        };
        assert_eq!(find(&r, "Session", "time").as_deref(), Some("1.50 s"));
        assert_eq!(find(&r, "Remote", "model").as_deref(), Some("Wii Remote Plus"));
        assert_eq!(find(&r, "Remote", "").as_deref(), Some("RVL-CNT-01-TR, emulated"));
        assert_eq!(find(&r, "Remote", "link").as_deref(), Some("disconnected: waiting for it"));
        assert_eq!(find(&r, "Remote", "warning").as_deref(), Some("battery low"));
        let replay = Status { speed: Some(0.25), ..live.clone() };
        let shown = Shown { status: &replay, ..shown };
        let r = rows(&shown);
        assert!(!r.iter().any(|(s, _)| *s == "Remote"));
        assert_eq!(find(&r, "Session", "speed").as_deref(), Some("×0.25"));
    }

    #[test]
    fn the_default_file_is_named_by_the_utc_time() {
        let at = std::time::UNIX_EPOCH + Duration::from_secs(1_781_600_000);
        assert_eq!(default_file(at), "chahan-20260616-085320.jsonl");
        assert_eq!(default_file(std::time::UNIX_EPOCH), "chahan-19700101-000000.jsonl");
        assert_eq!(step_label(1.0 / 240.0), "4.17 ms (240 Hz)");
    }
}
