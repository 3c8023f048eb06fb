//! The window viewer under a virtual X display (`xvfb-run`, Mesa's software
//! OpenGL): `replay` and `play --emulate` open a window, run, and a
//! screenshot of it shows the scene; with no display, `replay` and the
//! default job fall back to headless and `play` says why it cannot open.
//! Skipped with a printed reason where `xvfb-run` is missing, unless
//! `CHAHAN_REQUIRE_XVFB` is set (CI sets it: there the test must run).
#![cfg(feature = "viewer")]

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

const BIN: &str = env!("CARGO_BIN_EXE_chahan");

/// Says why a test did not run where `cargo test` shows it: on stderr
/// itself, not through `println!`, which the harness keeps unless it fails.
fn skipped(why: &str) {
    use std::io::Write;
    let test = std::thread::current().name().unwrap_or("a test").to_string();
    // one write, so that parallel tests do not cut into the line
    let _ = std::io::stderr().lock().write_all(format!("{test}: skipped: {why}\n").as_bytes());
}

fn xvfb_run() -> Option<PathBuf> {
    let found = std::env::var_os("PATH")
        .into_iter()
        .flat_map(|p| std::env::split_paths(&p).collect::<Vec<_>>())
        .map(|d| d.join("xvfb-run"))
        .find(|p| p.is_file());
    if found.is_none() {
        assert!(
            std::env::var_os("CHAHAN_REQUIRE_XVFB").is_none(),
            "CHAHAN_REQUIRE_XVFB is set but xvfb-run is missing"
        );
        skipped("no xvfb-run (install the xvfb and xauth packages)");
    }
    found
}

fn under_xvfb(xvfb: &Path, args: &[&str]) -> Output {
    Command::new(xvfb)
        .args(["-a", "-s", "-screen 0 1024x768x24", BIN])
        .args(args)
        .current_dir(env!("CARGO_MANIFEST_DIR"))
        .output()
        .unwrap()
}

/// A shell script (the program and a simulated user) under one virtual display.
fn shell_under_xvfb(xvfb: &Path, script: &str) -> Output {
    Command::new(xvfb)
        .args(["-a", "-s", "-screen 0 1024x768x24", "sh", "-c", script])
        .current_dir(env!("CARGO_MANIFEST_DIR"))
        .output()
        .unwrap()
}

fn headless(args: &[&str]) -> Output {
    Command::new(BIN)
        .args(args)
        .env_remove("DISPLAY")
        .env_remove("WAYLAND_DISPLAY")
        .current_dir(env!("CARGO_MANIFEST_DIR"))
        .output()
        .unwrap()
}

fn read_png(path: &Path) -> (usize, usize, Vec<[u8; 4]>) {
    let decoder = png::Decoder::new(std::io::BufReader::new(std::fs::File::open(path).unwrap()));
    let mut reader = decoder.read_info().unwrap();
    let mut buf = vec![0; reader.output_buffer_size()];
    let info = reader.next_frame(&mut buf).unwrap();
    (info.width as usize, info.height as usize, buf.chunks(4).map(|c| [c[0], c[1], c[2], c[3]]).collect())
}

fn share(pixels: &[[u8; 4]], f: impl Fn(&[u8; 4]) -> bool) -> f64 {
    pixels.iter().filter(|p| f(p)).count() as f64 / pixels.len() as f64
}

fn tmp(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("chahan-window-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    dir.join(name)
}

fn text(o: &Output) -> String {
    format!("{}{}", String::from_utf8_lossy(&o.stdout), String::from_utf8_lossy(&o.stderr))
}

#[test]
fn replay_opens_a_window_and_its_screenshot_shows_the_scene() {
    let Some(xvfb) = xvfb_run() else { return };
    let shot = tmp("replay.png");
    let out = under_xvfb(&xvfb, &["replay", "recordings/tosses.jsonl", "--screenshot", shot.to_str().unwrap()]);
    assert!(out.status.success(), "{}", text(&out));
    assert!(text(&out).contains("replayed recordings/tosses.jsonl"), "{}", text(&out));
    let (w, h, px) = read_png(&shot);
    assert!(w >= 640 && h >= 480, "{w}×{h}");
    let rice = share(&px, |p| p[0] > 200 && p[1] > 185 && p[2] > 150 && p[2] < 240);
    let steel = share(&px, |p| p[0] < 110 && p[0] > 15 && (i32::from(p[2]) - i32::from(p[0])).abs() < 20);
    let table = share(&px, |p| p[0] > 130 && p[0] < 190 && p[1] > 90 && p[1] < 140 && p[2] < 110);
    assert!(rice > 0.05, "the rice shows: {rice}");
    assert!(steel > 0.05, "the pan shows: {steel}");
    assert!(table > 0.1, "the table shows: {table}");
    // the overlay: one line, white on a dark box at the top left
    let corner: Vec<[u8; 4]> =
        (10..32).flat_map(|y| (10..500).map(move |x| (x, y))).map(|(x, y)| px[y * w + x]).collect();
    assert!(share(&corner, |p| p[0] > 200 && p[1] > 200 && p[2] > 200) > 0.01, "overlay text");
    assert!(share(&corner, |p| p[0] < 110 && p[1] < 110) > 0.5, "overlay box");
    let below: Vec<[u8; 4]> =
        (40..100).flat_map(|y| (10..500).map(move |x| (x, y))).map(|(x, y)| px[y * w + x]).collect();
    assert!(share(&below, |p| p[0] < 110 && p[1] < 110) < 0.05, "only one line: the panel has the figures");
}

#[test]
fn play_emulate_is_driven_from_the_window_and_records() {
    let Some(xvfb) = xvfb_run() else { return };
    let (shot, rec) = (tmp("play.png"), tmp("play.jsonl"));
    let out = under_xvfb(
        &xvfb,
        &[
            "play",
            "--emulate",
            "--record",
            rec.to_str().unwrap(),
            "--screenshot",
            shot.to_str().unwrap(),
            "--screenshot-after",
            "2",
        ],
    );
    assert!(out.status.success(), "{}", text(&out));
    assert!(text(&out).contains("played"), "{}", text(&out));
    let (_, _, px) = read_png(&shot);
    assert!(share(&px, |p| p[0] > 200 && p[1] > 185 && p[2] > 150) > 0.05, "the rice shows");
    let replayed = headless(&["replay", rec.to_str().unwrap(), "--headless", "--json"]);
    assert!(replayed.status.success(), "{}", text(&replayed));
    let summary: serde_json::Value = serde_json::from_slice(&replayed.stdout).unwrap();
    assert!(summary["samples"].as_u64().unwrap() > 100, "{summary}");
}

#[test]
fn without_a_display_replay_falls_back_to_headless_and_play_says_why() {
    let out = headless(&["replay", "recordings/slide.jsonl"]);
    assert!(out.status.success(), "{}", text(&out));
    assert!(String::from_utf8_lossy(&out.stderr).contains("no display for the viewer"), "{}", text(&out));
    assert!(String::from_utf8_lossy(&out.stdout).contains("replayed recordings/slide.jsonl"), "{}", text(&out));
    let out = headless(&[]);
    assert!(out.status.success() && String::from_utf8_lossy(&out.stdout).contains("replayed"), "{}", text(&out));
    let out = headless(&["play", "--emulate"]);
    assert_eq!(out.status.code(), Some(1), "{}", text(&out));
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(err.contains("no display") && err.contains("--headless") && err.lines().count() == 1, "{err}");
}

/// `xdotool`, to drive the window like a user (skipped without it, unless required).
fn xdotool() -> bool {
    let found = Command::new("xdotool").arg("--version").output().is_ok_and(|o| o.status.success());
    if !found {
        assert!(std::env::var_os("CHAHAN_REQUIRE_XVFB").is_none(), "CHAHAN_REQUIRE_XVFB is set but xdotool is missing");
        skipped("no xdotool");
    }
    found
}

/// Xvfb and xdotool both, for a test that drives the window as a user
/// does (`None`, with the skip said, without them unless required).
fn driven_display() -> Option<PathBuf> {
    let xvfb = xvfb_run()?;
    xdotool().then_some(xvfb)
}

#[test]
fn the_mouse_tilts_the_emulated_pan_and_keys_toss_it_and_turn_it_over() {
    let Some(xvfb) = driven_display() else { return };
    let rec = tmp("driven.jsonl");
    // a user: a toss (T), a drag to the right held 1.5 s, then turning the pan over (F)
    let script = format!(
        "{BIN} play --emulate --record {} --seconds 7 & pid=$!; sleep 2.5; xdotool mousemove 512 400; \
         xdotool key t; sleep 1.2; xdotool mousedown 1; xdotool mousemove 562 400; sleep 0.1; \
         xdotool mousemove 612 400; sleep 1.5; xdotool mouseup 1; sleep 1; xdotool key f; wait $pid",
        rec.display()
    );
    let out = shell_under_xvfb(&xvfb, &script);
    assert!(out.status.success(), "{}", text(&out));
    let decoded = headless(&["decode", rec.to_str().unwrap()]);
    let accel: Vec<[f64; 3]> = String::from_utf8_lossy(&decoded.stdout)
        .lines()
        .map(|l| {
            let v: serde_json::Value = serde_json::from_str(l).unwrap();
            let a = &v["accel"];
            [0, 1, 2].map(|k| a[k].as_f64().unwrap())
        })
        .collect();
    let max_up = accel.iter().map(|a| a[2]).fold(f64::MIN, f64::max);
    let min_x = accel.iter().map(|a| a[0]).fold(f64::MAX, f64::min);
    let last = accel.last().unwrap();
    assert!(max_up > 2.0, "the toss pushes the remote up: {max_up} g");
    assert!(min_x < -0.25, "the drag tilts the pan: {min_x} g along x");
    assert!(last[2] < -0.8, "the pan ends upside down: {last:?}");
    assert!(text(&out).contains("spilled"), "{}", text(&out));
}

#[test]
fn the_mouse_orbits_the_camera_and_a_key_shows_a_debug_layer() {
    let Some(xvfb) = driven_display() else { return };
    let shoot = |name: &str, user: &str| {
        let shot = tmp(name);
        let script = format!(
            "{BIN} replay recordings/slide.jsonl --screenshot {} --screenshot-after 1.6 & pid=$!; sleep 0.8; {user} wait $pid",
            shot.display()
        );
        let out = shell_under_xvfb(&xvfb, &script);
        assert!(out.status.success(), "{}", text(&out));
        read_png(&shot).2
    };
    let plain = shoot("plain.png", "");
    let orbited = shoot(
        "orbited.png",
        "xdotool mousemove 500 400 mousedown 1; xdotool mousemove 560 390; xdotool mousemove 640 380; xdotool mouseup 1;",
    );
    let labels = shoot("labels.png", "xdotool mousemove 500 400 key l;");
    let differ = |a: &[[u8; 4]], b: &[[u8; 4]]| {
        a.iter().zip(b).filter(|(p, q)| (0..3).any(|c| p[c].abs_diff(q[c]) > 40)).count() as f64 / a.len() as f64
    };
    assert!(differ(&plain, &orbited) > 0.1, "the drag turned the camera: {}", differ(&plain, &orbited));
    let blue = |px: &[[u8; 4]]| share(px, |p| p[2] > 150 && p[0] < 120 && p[1] < 170);
    assert!(blue(&labels) > blue(&plain) + 0.01, "the L key drew the labels: {} vs {}", blue(&labels), blue(&plain));
}

#[test]
fn ctrl_c_closes_the_window_and_keeps_the_recording() {
    let Some(xvfb) = xvfb_run() else { return };
    let rec = tmp("interrupted.jsonl");
    let script = format!("{BIN} play --emulate --record {} & p=$!; sleep 2.5; kill -INT $p; wait $p", rec.display());
    let out = shell_under_xvfb(&xvfb, &script);
    assert!(out.status.success(), "exit 0 after Ctrl-C: {}", text(&out));
    assert!(text(&out).contains("played"), "the summary is printed: {}", text(&out));
    let replayed = headless(&["replay", rec.to_str().unwrap(), "--headless", "--json"]);
    assert!(replayed.status.success(), "{}", text(&replayed));
}

/// The panel's share of the window's right side (its width in points; the
/// virtual display's scale is 1).
const PANEL: usize = 250;

#[test]
fn play_chef_writes_the_window_with_its_panel() {
    let Some(xvfb) = xvfb_run() else { return };
    let shot = tmp("chef-panel.png");
    let out = under_xvfb(
        &xvfb,
        &["play", "--emulate", "--script", "chef", "--screenshot", shot.to_str().unwrap(), "--screenshot-after", "3"],
    );
    assert!(out.status.success(), "{}", text(&out));
    let (w, h, px) = read_png(&shot);
    let panel: Vec<[u8; 4]> =
        (0..h).flat_map(|y| (w - PANEL + 4..w).map(move |x| (x, y))).map(|(x, y)| px[y * w + x]).collect();
    let table = share(&panel, |p| p[0] > 130 && p[0] < 190 && p[1] > 90 && p[1] < 140 && p[2] < 110);
    let dark = share(&panel, |p| p[0] < 70 && p[1] < 70 && p[2] < 70);
    let light = share(&panel, |p| p[0] > 150 && p[1] > 150 && p[2] > 150);
    assert!(table < 0.01, "the panel hides the table: {table}");
    assert!(dark > 0.6, "the panel's dark fill: {dark}");
    assert!(light > 0.005, "the panel's text: {light}");
    let scene: Vec<[u8; 4]> =
        (0..h).flat_map(|y| (0..w - PANEL).map(move |x| (x, y))).map(|(x, y)| px[y * w + x]).collect();
    assert!(share(&scene, |p| p[0] > 200 && p[1] > 185 && p[2] > 150) > 0.03, "the rice shows beside it");
}

/// The simulated seconds a replay's summary gives.
fn simulated_s(o: &Output) -> f64 {
    let t = text(o);
    let line = t.lines().find(|l| l.starts_with("replayed")).unwrap_or_else(|| panic!("{t}"));
    let before = line.split(" s simulated").next().unwrap_or_else(|| panic!("{line}"));
    before.rsplit(' ').next().and_then(|x| x.parse().ok()).unwrap_or_else(|| panic!("{line}"))
}

#[test]
fn a_click_on_the_panels_pause_button_stops_the_replay() {
    let Some(xvfb) = driven_display() else { return };
    let run = |user: &str| {
        let shot = tmp("paused.png");
        let script = format!(
            // (the click 1.5 s after the window shows: on a loaded machine
            // it may take longer than that to open)
            "{BIN} replay recordings/tosses.jsonl --screenshot {} --screenshot-after 4 & pid=$!; \
             xdotool search --sync --onlyvisible --name 'chahan' >/dev/null; sleep 1.5; {user} wait $pid",
            shot.display()
        );
        let out = shell_under_xvfb(&xvfb, &script);
        assert!(out.status.success(), "{}", text(&out));
        simulated_s(&out)
    };
    let (x, y) = PAUSE_BUTTON;
    let paused = run(&format!("xdotool mousemove {x} {y} click 1;"));
    assert!(paused < 2.5, "paused after about 1.5 s: {paused} s simulated");
    let played = run("");
    assert!(played > paused + 1.0, "without the click it runs on: {played} s against {paused} s");
}

/// Where the panel's Pause button is in a 1024-wide window.
const PAUSE_BUTTON: (u32, u32) = (820, 53);

/// The volume `name` in a play summary's end figures (cm³).
fn end_volume(o: &Output, name: &str) -> f64 {
    let t = text(o);
    let line = t.lines().find(|l| l.starts_with("played")).unwrap_or_else(|| panic!("{t}"));
    let after = line.split(&format!("{name} ")).last().unwrap_or_else(|| panic!("{line}"));
    after.split(' ').next().and_then(|x| x.parse().ok()).unwrap_or_else(|| panic!("{line}"))
}

#[test]
fn a_click_on_refill_fills_the_emptied_pan_in_live_play() {
    let Some(xvfb) = driven_display() else { return };
    // the pan turned over (F) and back: its rice spilled; then perhaps Refill
    let run = |user: &str| {
        let script = format!(
            "{BIN} play --emulate --seconds 9 & pid=$!; sleep 2; xdotool mousemove 400 400 key f; sleep 2.5; \
             xdotool key f; sleep 1.5; {user} wait $pid"
        );
        let out = shell_under_xvfb(&xvfb, &script);
        assert!(out.status.success(), "{}", text(&out));
        out
    };
    let spilled = run("");
    assert!(end_volume(&spilled, "spilled") > 100.0, "{}", text(&spilled));
    let (x, y) = REFILL_BUTTON;
    let refilled = run(&format!("xdotool mousemove {x} {y} click 1;"));
    assert!(end_volume(&refilled, "inner") > 1000.0, "{}", text(&refilled));
    assert!(end_volume(&refilled, "spilled") < 1.0, "{}", text(&refilled));
}

/// Where the panel's Refill button is in live play (a 1024-wide window).
const REFILL_BUTTON: (u32, u32) = (820, 53);

/// Where the panel's controls are in a 1024-wide window: in `play --emulate`
/// (the emulated hand's buttons above them) and in a replay.
const LIVE_WOK: (u32, u32) = (864, 203);
const RECORD_BUTTON: (u32, u32) = (828, 375);
const REPLAY_WOK: (u32, u32) = (864, 206);
/// The replay's plots, without their legends: x, and y of the step's cost,
/// the tilt, the volumes.
const REPLAY_PLOTS: (std::ops::Range<usize>, [std::ops::Range<usize>; 3]) = (812..1016, [365..428, 445..508, 525..585]);

/// The pixels of a screenshot in a rectangle.
fn crop(w: usize, px: &[[u8; 4]], xs: std::ops::Range<usize>, ys: std::ops::Range<usize>) -> Vec<[u8; 4]> {
    ys.flat_map(|y| xs.clone().map(move |x| (x, y))).map(|(x, y)| px[y * w + x]).collect()
}

/// The share of dark steel where a wok's bowl reaches out past a flat
/// pan's wall (beside a flat pan the table shows there).
fn bowl(w: usize, px: &[[u8; 4]]) -> f64 {
    share(&crop(w, px, 125..165, 285..330), |p| p[0] < 80 && p[1] < 80 && p[2] < 80)
}

/// A user under one virtual display: `program` started in `dir`, then
/// `user` run `after` seconds after its window shows; what the program wrote.
fn session(xvfb: &Path, dir: &Path, program: &str, after: f64, user: &str) -> Output {
    // every program is bounded: `timeout` ends it if the window never
    // closes; on a loaded machine the window may take seconds to open
    let script = format!(
        "(cd '{}' && exec timeout 60 {program}) & pid=$!; \
         xdotool search --sync --onlyvisible --name 'chahan' >/dev/null; sleep {after}; {user} wait $pid",
        dir.display()
    );
    let out = shell_under_xvfb(xvfb, &script);
    assert!(out.status.success(), "{}", text(&out));
    out
}

#[test]
fn choosing_the_wok_in_the_panel_rebuilds_the_live_pan_at_once_and_ends_the_recording() {
    let Some(xvfb) = driven_display() else { return };
    let dir = tmp("wok-recordings");
    std::fs::create_dir_all(&dir).unwrap();
    let shoot = |name: &str, user: &str| {
        let shot = tmp(name);
        let program = format!("{BIN} play --emulate --screenshot {} --screenshot-after 4", shot.display());
        let out = session(&xvfb, &dir, &program, 2.0, user);
        let (w, _, px) = read_png(&shot);
        (bowl(w, &px), String::from_utf8_lossy(&out.stderr).to_string())
    };
    let ((x, y), (rx, ry)) = (LIVE_WOK, RECORD_BUTTON);
    let (flat, _) = shoot("live-flat.png", "");
    // recording, then the wok: a recording holds one scene, so it ends there
    let (wok, said) = shoot(
        "live-wok.png",
        &format!("xdotool mousemove {rx} {ry} click 1; sleep 0.5; xdotool mousemove {x} {y} click 1;"),
    );
    assert!(flat < 0.05, "beside the flat pan, the table: {flat}");
    assert!(wok > 0.5, "the wok's bowl reaches out there: {wok}");
    assert!(said.contains("the scene changed"), "{said}");
}

#[test]
fn a_new_scene_in_a_replay_restarts_it_with_that_scene() {
    let Some(xvfb) = driven_display() else { return };
    let shot = tmp("replay-wok.png");
    let program =
        format!("{BIN} replay recordings/tosses.jsonl --screenshot {} --screenshot-after 4.5", shot.display());
    let (x, y) = REPLAY_WOK;
    let here = Path::new(env!("CARGO_MANIFEST_DIR"));
    let out = session(&xvfb, here, &program, 2.5, &format!("xdotool mousemove {x} {y} click 1;"));
    let (w, _, px) = read_png(&shot);
    assert!(bowl(w, &px) > 0.5, "the replay goes on in the wok: {}", bowl(w, &px));
    let simulated = simulated_s(&out);
    assert!(simulated < 3.0, "restarted from 0 s about 2.5 s in: {simulated} s simulated since");
}

#[test]
fn the_panel_plots_the_last_seconds() {
    let Some(xvfb) = xvfb_run() else { return };
    let shoot = |name: &str, after: f64| {
        let shot = tmp(name);
        let program =
            format!("{BIN} replay recordings/tosses.jsonl --screenshot {} --screenshot-after {after}", shot.display());
        session(&xvfb, Path::new(env!("CARGO_MANIFEST_DIR")), &program, 0.0, "");
        let (w, _, px) = read_png(&shot);
        REPLAY_PLOTS.1.map(|ys| crop(w, &px, REPLAY_PLOTS.0, ys))
    };
    let (early, late) = (shoot("plots-early.png", 1.5), shoot("plots-late.png", 3.5));
    // the step's cost in its plot, the rice's line (inner) in the volumes'
    let cost = share(&late[0], |p| p[1] > 190 && p[0] < 150 && p[2] < 150);
    let inner = share(&late[2], |p| p[0] > 220 && p[1] > 205 && (150..200).contains(&p[2]));
    assert!(cost > 0.001 && inner > 0.0008, "drawn: {cost} {inner}");
    let (early, late) = (early.concat(), late.concat());
    let changed = early.iter().zip(&late).filter(|(p, q)| (0..3).any(|c| p[c].abs_diff(q[c]) > 40)).count();
    let changed = changed as f64 / early.len() as f64;
    assert!(changed > 0.005, "the plots move on: {changed}");
}

#[test]
fn a_recording_started_and_stopped_from_the_panel_replays() {
    let Some(xvfb) = driven_display() else { return };
    // in a folder of its own: the recordings get the panel's default names there
    let dir = tmp("panel-recordings");
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    let (x, y) = RECORD_BUTTON;
    let click = format!("xdotool mousemove {x} {y} click 1;");
    // start, stop 2.5 s later; start again and close the window with Q while it records
    let user = format!("{click} sleep 2.5; {click} sleep 1; {click} sleep 1.5; xdotool mousemove 500 400 key q;");
    let program = format!("{BIN} play --emulate --seconds 20");
    let out = session(&xvfb, &dir, &program, 2.0, &user);
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(err.contains("stopped from the panel") && err.contains("the play ended"), "{}", text(&out));
    let mut files: Vec<PathBuf> = std::fs::read_dir(&dir)
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.file_name().is_some_and(|n| n.to_string_lossy().starts_with("chahan-")))
        .collect();
    files.sort();
    assert_eq!(files.len(), 2, "{files:?}");
    for (file, seconds) in files.iter().zip([2.5, 1.5]) {
        let rec = headless(&["replay", file.to_str().unwrap(), "--headless", "--json"]);
        assert!(rec.status.success(), "{}", text(&rec));
        let summary: serde_json::Value = serde_json::from_slice(&rec.stdout).unwrap();
        let samples = summary["samples"].as_u64().unwrap() as f64;
        assert!((samples - seconds * 100.0).abs() < 60.0, "{file:?}: {samples} samples in about {seconds} s");
        let header: serde_json::Value =
            serde_json::from_str(std::fs::read_to_string(file).unwrap().lines().next().unwrap()).unwrap();
        assert_eq!(header["scene"]["pan"]["shape"], "flat", "the scene played is in the header");
    }
}
