//! Offscreen rendering (no display, an EGL device: Mesa's software one is
//! enough). Skipped with a printed reason where no EGL device exists.
#![cfg(feature = "viewer")]

use std::path::Path;

use chahan::viewer::{Offscreen, RenderOptions, render_recording};

/// Luminance spread, the share of rice-coloured pixels, and the share of
/// those whose four neighbours are rice too (high: a surface; low: grains).
fn stats(pixels: &[[u8; 4]], w: usize) -> (f64, f64, f64) {
    let lum: Vec<f64> =
        pixels.iter().map(|p| 0.299 * f64::from(p[0]) + 0.587 * f64::from(p[1]) + 0.114 * f64::from(p[2])).collect();
    let mean = lum.iter().sum::<f64>() / lum.len() as f64;
    let sd = (lum.iter().map(|l| (l - mean).powi(2)).sum::<f64>() / lum.len() as f64).sqrt();
    let rice = |p: &[u8; 4]| p[0] > 215 && p[1] > 190 && p[2] < 215;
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

#[test]
fn a_resting_frame_and_a_frame_with_the_rice_in_the_air() {
    let offscreen = match Offscreen::new() {
        Ok(o) => o,
        Err(e) => {
            println!("skipped: {e}");
            return;
        }
    };
    drop(offscreen);
    let rec = Path::new(env!("CARGO_MANIFEST_DIR")).join("recordings/tosses.jsonl");
    let dir = std::env::temp_dir().join(format!("chahan-render-{}", std::process::id()));
    let frame = |t: f64| {
        let out = dir.join(format!("{t}"));
        let opts = RenderOptions { fps: 30.0, at: Some(t), width: 320, height: 240 };
        let files = render_recording(&rec, &out, &opts).unwrap();
        assert_eq!(files.len(), 1);
        let decoder = png::Decoder::new(std::io::BufReader::new(std::fs::File::open(&files[0]).unwrap()));
        let mut reader = decoder.read_info().unwrap();
        let mut buf = vec![0; reader.output_buffer_size()];
        let info = reader.next_frame(&mut buf).unwrap();
        assert_eq!((info.width, info.height), (320, 240));
        buf.chunks(4).map(|c| [c[0], c[1], c[2], c[3]]).collect::<Vec<_>>()
    };
    let (sd, rice, solid) = stats(&frame(1.0), 320);
    assert!(sd > 10.0, "the resting frame is not blank: {sd}");
    assert!(rice > 0.05 && solid > 0.7, "the rice covers the pan as a surface: {rice} {solid}");
    let (sd, rice, grains) = stats(&frame(2.1), 320);
    assert!(sd > 10.0, "the toss frame is not blank: {sd}");
    assert!(rice > 0.01 && grains < solid - 0.2, "the rice in the air is drawn as grains: {rice} {grains} vs {solid}");
    std::fs::remove_dir_all(dir).ok();
}
