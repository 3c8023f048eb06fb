//! Offscreen rendering (no display, an EGL device: Mesa's software one is
//! enough). Skipped with a printed reason where no EGL device exists.
#![cfg(feature = "viewer")]

use std::path::Path;

use chahan::render::{RenderOptions, render_recording};
use chahan::viewer::Offscreen;

/// Luminance spread, the share of rice-coloured pixels, and the share of
/// those whose four neighbours are rice too (high: a surface; low: grains).
fn stats(pixels: &[[u8; 4]], w: usize) -> (f64, f64, f64) {
    let lum: Vec<f64> =
        pixels.iter().map(|p| 0.299 * f64::from(p[0]) + 0.587 * f64::from(p[1]) + 0.114 * f64::from(p[2])).collect();
    let mean = lum.iter().sum::<f64>() / lum.len() as f64;
    let sd = (lum.iter().map(|l| (l - mean).powi(2)).sum::<f64>() / lum.len() as f64).sqrt();
    // light and warm: the textured surface and the grains, not the sky (bluer) or the table (darker)
    let rice = |p: &[u8; 4]| p[0] > 170 && p[1] > 160 && p[0] >= p[2].saturating_add(8);
    let is: Vec<bool> = pixels.iter().map(rice).collect();
    let count = is.iter().filter(|&&r| r).count();
    let h = pixels.len() / w;
    let interior = (1..h - 1)
        .flat_map(|y| (1..w - 1).map(move |x| (x, y)))
        .filter(|&(x, y)| {
            is[y * w + x] && is[y * w + x - 1] && is[y * w + x + 1] && is[(y - 1) * w + x] && is[(y + 1) * w + x]
        })
        .count();
    (sd, count as f64 / pixels.len() as f64, interior as f64 / count.max(1) as f64)
}

/// The pixels of columns `x` and rows `y` of a frame `w` wide.
fn crop(pixels: &[[u8; 4]], w: usize, x: std::ops::Range<usize>, y: std::ops::Range<usize>) -> Vec<[u8; 4]> {
    y.flat_map(|j| pixels[j * w + x.start..j * w + x.end].to_vec()).collect()
}

/// 2×2 block means.
fn downsample(pixels: &[[u8; 4]], w: usize) -> Vec<[u8; 4]> {
    let h = pixels.len() / w;
    (0..h / 2)
        .flat_map(|y| (0..w / 2).map(move |x| (x, y)))
        .map(|(x, y)| {
            let at = |dx: usize, dy: usize| pixels[(2 * y + dy) * w + 2 * x + dx];
            let mut m = [0u8; 4];
            for c in 0..4 {
                let sum: u32 = [at(0, 0), at(1, 0), at(0, 1), at(1, 1)].iter().map(|p| u32::from(p[c])).sum();
                m[c] = (sum / 4) as u8;
            }
            m
        })
        .collect()
}

/// Says why a test did not run where `cargo test` shows it: on stderr
/// itself, not through `println!`, which the harness keeps unless it fails.
fn skipped(why: &str) {
    use std::io::Write;
    let test = std::thread::current().name().unwrap_or("a test").to_string();
    // one write, so that parallel tests do not cut into the line
    let _ = std::io::stderr().lock().write_all(format!("{test}: skipped: {why}\n").as_bytes());
}

/// A fresh folder of this run for the test `name`'s frames.
fn out_dir(name: &str) -> std::path::PathBuf {
    let dir = std::env::temp_dir().join(format!("chahan-render-{name}-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

/// Whether an EGL device renders here; where none does, says so (and fails
/// under `CHAHAN_REQUIRE_XVFB`).
fn offscreen_works() -> bool {
    match Offscreen::new() {
        Ok(_) => true,
        Err(e) => {
            assert!(std::env::var_os("CHAHAN_REQUIRE_XVFB").is_none(), "CHAHAN_REQUIRE_XVFB is set but: {e}");
            skipped(&e.to_string());
            false
        }
    }
}

#[test]
fn a_resting_frame_and_a_frame_with_the_rice_in_the_air() {
    if !offscreen_works() {
        return;
    }
    let dir = out_dir("frames");
    let frame = |t: f64| bundled_frame("tosses", t, &dir.join(format!("{t}")));
    // (the surface's rice texture has darker gaps between grains: judge
    // coverage on 2×2 block means, as the eye does from a distance)
    let (sd, rice, solid) = stats(&downsample(&frame(1.0), 320), 160);
    assert!(sd > 10.0, "the resting frame is not blank: {sd}");
    println!("resting: rice {rice}, solid {solid}");
    assert!(rice > 0.05 && solid > 0.7, "the rice covers the pan as a surface: {rice} {solid}");
    let (sd, rice, grains) = stats(&downsample(&frame(4.05), 320), 160);
    assert!(sd > 10.0, "the toss frame is not blank: {sd}");
    assert!(rice > 0.01 && grains < solid - 0.2, "the rice in the air is drawn as grains: {rice} {grains} vs {solid}");
    std::fs::remove_dir_all(dir).ok();
}

#[test]
fn the_debug_layers_draw_the_field_its_labels_and_its_box() {
    if !offscreen_works() {
        return;
    }
    let rec = Path::new(env!("CARGO_MANIFEST_DIR")).join("recordings/tosses.jsonl");
    let dir = out_dir("layers");
    let count = |layers| {
        let opts = RenderOptions { fps: 30.0, at: Some(2.15), width: 320, height: 240, layers, scene: None };
        let files = render_recording(&rec, &dir, &opts).unwrap();
        let decoder = png::Decoder::new(std::io::BufReader::new(std::fs::File::open(&files[0]).unwrap()));
        let mut reader = decoder.read_info().unwrap();
        let mut buf = vec![0; reader.output_buffer_size()];
        reader.next_frame(&mut buf).unwrap();
        // saturated blue: the heat ramp's low end and the "above" label
        buf.chunks(4).filter(|c| c[2] > 150 && c[0] < 120 && c[1] < 170).count()
    };
    let plain = count(chahan::viewer::layers::Layers::default());
    let all = count(chahan::viewer::layers::Layers::from_names(&["all".into()]).unwrap());
    assert!(plain < 50 && all > 2000, "blue pixels without layers {plain}, with {all}");
    std::fs::remove_dir_all(dir).ok();
}

#[test]
fn render_takes_a_scene_like_replay_and_refuses_a_bad_one() {
    if !offscreen_works() {
        return;
    }
    let dir = out_dir("scene");
    let rec = Path::new(env!("CARGO_MANIFEST_DIR")).join("recordings/slide.jsonl");
    let render = |scene: &str| {
        let file = dir.join("scene.json");
        std::fs::write(&file, scene).unwrap();
        std::process::Command::new(env!("CARGO_BIN_EXE_chahan"))
            .args(["render", rec.to_str().unwrap(), "--out", dir.join("frames").to_str().unwrap()])
            .args(["--at", "5", "--width", "64", "--height", "48", "--scene", file.to_str().unwrap()])
            .output()
            .unwrap()
    };
    let ok = render(r#"{"heightfield_cells": 41, "field_layers": 43}"#);
    assert!(ok.status.success(), "{}", String::from_utf8_lossy(&ok.stderr));
    assert!(dir.join("frames/frame_00000.png").is_file());
    let bad = render(r#"{"params": {"repose_deg": 95}}"#);
    assert_eq!(bad.status.code(), Some(2), "{}", String::from_utf8_lossy(&bad.stderr));
    assert!(String::from_utf8_lossy(&bad.stderr).contains("repose_deg"));
    std::fs::remove_dir_all(dir).ok();
}

/// One 320×240 frame of the bundled recording `name` at `t`, into `dir`.
fn bundled_frame(name: &str, t: f64, dir: &Path) -> Vec<[u8; 4]> {
    scene_frame(name, t, dir, None)
}

/// [`bundled_frame`] in the scene of file `scene`.
fn scene_frame(name: &str, t: f64, dir: &Path, scene: Option<std::path::PathBuf>) -> Vec<[u8; 4]> {
    let rec = Path::new(env!("CARGO_MANIFEST_DIR")).join("recordings").join(format!("{name}.jsonl"));
    let opts = RenderOptions { fps: 30.0, at: Some(t), width: 320, height: 240, layers: Default::default(), scene };
    let files = render_recording(&rec, dir, &opts).unwrap();
    assert_eq!(files.len(), 1);
    let decoder = png::Decoder::new(std::io::BufReader::new(std::fs::File::open(&files[0]).unwrap()));
    let mut reader = decoder.read_info().unwrap();
    let mut buf = vec![0; reader.output_buffer_size()];
    let info = reader.next_frame(&mut buf).unwrap();
    assert_eq!((info.width, info.height), (320, 240));
    buf.chunks(4).map(|c| [c[0], c[1], c[2], c[3]]).collect()
}

#[test]
fn the_wok_is_drawn_as_a_bowl_with_the_rice_lying_in_it() {
    if !offscreen_works() {
        return;
    }
    let dir = out_dir("wok");
    // after the tossing, the rice at rest in the bowl's bottom: a surface
    let rest = bundled_frame("wok", 9.5, &dir.join("rest"));
    let (sd, _, _) = stats(&rest, 320);
    // (judged in the bowl's middle: what spilled lies on the table as grains)
    let (_, rice, solid) = stats(&downsample(&crop(&rest, 320, 100..220, 80..150), 120), 60);
    assert!(sd > 10.0 && rice > 0.3 && solid > 0.7, "the rice lies as a surface: {sd} {rice} {solid}");
    // the bowl is deeper than a flat pan's wall: its dark inside spans the
    // frame's middle rows from well above the rice to below it
    let dark = |p: &[u8; 4]| u32::from(p[0]) + u32::from(p[1]) + u32::from(p[2]) < 200;
    let column: Vec<bool> = (0..240).map(|y| dark(&rest[y * 320 + 160])).collect();
    assert!(column.iter().filter(|&&d| d).count() > 20, "{column:?}");
    // mid-toss, rice in the air is drawn as grains
    let air = bundled_frame("wok", 4.08, &dir.join("air"));
    let (_, rice, grains) = stats(&downsample(&air, 320), 160);
    assert!(rice > 0.01 && grains < solid - 0.2, "grains in the air: {rice} {grains}");
    std::fs::remove_dir_all(dir).ok();
}

/// Dark pixels (the pan's steel showing through) with rice on nearly all
/// sides: at least 90 % of the 9×9 square around them rice-coloured.
fn specks(pixels: &[[u8; 4]], w: usize) -> usize {
    let dark = |p: &[u8; 4]| u32::from(p[0]) + u32::from(p[1]) + u32::from(p[2]) < 200;
    let h = pixels.len() / w;
    (4..h - 4)
        .flat_map(|y| (4..w - 4).map(move |x| (x, y)))
        .filter(|&(x, y)| dark(&pixels[y * w + x]))
        .filter(|&(x, y)| {
            let around = (y - 4..=y + 4).flat_map(|j| (x - 4..=x + 4).map(move |i| (i, j)));
            around.filter(|&(i, j)| lit_rice(&pixels[j * w + i])).count() >= 73
        })
        .count()
}

#[test]
fn a_tilt_held_renders_the_rice_without_a_dark_speck() {
    if !offscreen_works() {
        return;
    }
    let dir = out_dir("specks");
    for n in [41, 81] {
        let scene = dir.join(format!("scene-{n}.json"));
        std::fs::write(&scene, format!(r#"{{"heightfield_cells": {n}, "field_layers": {}}}"#, n + 2)).unwrap();
        // `slide` 4 s in: the pan held at 20°
        let mut frame = scene_frame("slide", 4.0, &dir.join(format!("{n}")), Some(scene));
        let (_, rice, _) = stats(&frame, 320);
        assert!(rice > 0.05, "{n}²: the rice is in view: {rice}");
        assert_eq!(specks(&frame, 320), 0, "{n}²: a dark speck inside the rice");
        // the detector sees one: a 2×2 hole painted into the rice's middle
        let middle = (0..frame.len()).find(|&i| deep_in_rice(&frame, 320, i)).unwrap();
        for d in [0, 1, 320, 321] {
            frame[middle + d] = [30, 30, 35, 255];
        }
        assert!(specks(&frame, 320) >= 4, "{n}²: the painted hole is found");
    }
    std::fs::remove_dir_all(dir).ok();
}

/// Whether pixel `i` lies 6 px or more inside rice on every side.
fn deep_in_rice(pixels: &[[u8; 4]], w: usize, i: usize) -> bool {
    let (x, y, h) = (i % w, i / w, pixels.len() / w);
    x >= 6
        && y >= 6
        && x + 7 < w
        && y + 7 < h
        && (y - 6..=y + 7).all(|j| (x - 6..=x + 7).all(|k| lit_rice(&pixels[j * w + k])))
}

/// Rice-coloured, its shaded side too: light and warm.
fn lit_rice(p: &[u8; 4]) -> bool {
    p[0] > 150 && p[1] > 140 && p[0] >= p[2].saturating_add(8)
}

#[test]
fn rice_that_fell_out_lies_on_the_table() {
    if !offscreen_works() {
        return;
    }
    let dir = out_dir("table");
    // `flip` at its end: the pan is empty, all its rice on the table below
    let frame = bundled_frame("flip", 6.0, &dir);
    let rows = |from: usize, to: usize| {
        let part = &frame[from * 320..to * 320];
        part.iter().filter(|p| lit_rice(p)).count() as f64 / part.len() as f64
    };
    // the table starts about a quarter down the frame; under the pan's
    // front edge (the lower third) the heap shows
    let (sky, low) = (rows(0, 60), rows(160, 240));
    println!("rice: sky {sky}, lower third {low}");
    // (nothing flies then: what landed past the table top is on the floor)
    assert!(sky == 0.0, "no rice in the sky: {sky}");
    assert!(low > 0.02, "the spilled rice shows on the table: {low}");
    std::fs::remove_dir_all(dir).ok();
}
