//! `chahan replay` and `chahan decode`: a recording through the same
//! decoding code as a live remote, then (replay) fusion and simulator.

use std::io::Write;
use std::path::{Path, PathBuf};
use std::time::Instant;

use anyhow::{Context, Result};
use serde::Serialize;

use crate::recording::{self, Recording};
use crate::runtime::{Pipeline, Summary, TraceRow};
use crate::sim::{Scene, Simulator};

/// A usage error: exit status 2 (a bad scene file, for example).
#[derive(Debug, thiserror::Error)]
#[error("{0}")]
pub struct UsageError(pub String);

/// Reads a scene file; every problem is one sentence naming the file and key.
pub fn read_scene(path: &Path) -> Result<Scene> {
    let text = std::fs::read_to_string(path)
        .map_err(|e| UsageError(format!("cannot read the scene file {}: {e}", path.display())))?;
    let scene: Scene =
        serde_json::from_str(&text).map_err(|e| UsageError(format!("scene file {}: {e}", path.display())))?;
    scene.validate().map_err(|e| UsageError(format!("scene file {}: {e}", path.display())))?;
    Ok(scene)
}

/// The scene a recording replays with: `--scene` if given, else the header's, else the default.
pub fn scene_for(rec: &Recording, scene_file: Option<&Path>, path: &Path) -> Result<Scene> {
    if let Some(f) = scene_file {
        return read_scene(f);
    }
    match &rec.header.scene {
        Some(v) if !v.is_null() => {
            let scene: Scene = serde_json::from_value(v.clone())
                .with_context(|| format!("the scene in the header of {} is not valid", path.display()))?;
            scene.validate().with_context(|| format!("the scene in the header of {} is not valid", path.display()))?;
            Ok(scene)
        }
        _ => Ok(Scene::default()),
    }
}

/// Options of a replay.
#[derive(Debug, Clone, Default)]
pub struct ReplayOptions {
    /// Scene file overriding the recording's.
    pub scene: Option<PathBuf>,
    /// Seed overriding the recording's.
    pub seed: Option<u64>,
    /// Trace output.
    pub trace: Option<PathBuf>,
    /// Write every Nth step to the trace.
    pub trace_every: u64,
}

/// What a replay reports.
#[derive(Debug, Clone, Serialize)]
pub struct ReplaySummary {
    /// The recording.
    pub recording: String,
    /// Run figures.
    #[serde(flatten)]
    pub run: Summary,
    /// Wall time of the run (s).
    pub wall_s: f64,
    /// Steps per wall second.
    pub steps_per_s: f64,
    /// Reports the decoder skipped (truncated, unknown, out of order) plus
    /// invalid MotionPlus frames.
    pub decode_warnings: u64,
    /// Warnings about the file (a cut-off last line).
    pub file_warnings: Vec<String>,
}

/// The toss recording, built in: what `chahan` with no arguments replays.
pub const DEMO: (&str, &str) = ("recordings/tosses.jsonl", include_str!("../recordings/tosses.jsonl"));

/// Replays a recording headless, as fast as possible.
pub fn replay(path: &Path, opts: &ReplayOptions) -> Result<ReplaySummary> {
    replay_recording(&recording::read(path)?, path, opts)
}

/// Replays the built-in demo recording.
pub fn replay_demo(opts: &ReplayOptions) -> Result<ReplaySummary> {
    let path = Path::new(DEMO.0);
    replay_recording(&recording::parse(path, DEMO.1)?, path, opts)
}

fn replay_recording(rec: &Recording, path: &Path, opts: &ReplayOptions) -> Result<ReplaySummary> {
    let rec = rec.clone();
    let mut scene = scene_for(&rec, opts.scene.as_deref(), path)?;
    scene.texture_sliding = false; // only the viewer draws it
    let fusion = scene.fusion.clone();
    let sim = Simulator::new(scene, opts.seed.unwrap_or(rec.header.seed))?;
    let bias = rec.header.user_calibration.as_ref().and_then(|u| u.gyro_bias);
    let mut pipeline = Pipeline::new(sim, fusion, bias);
    let (samples, counters) = recording::decode_samples(&rec);
    let mut trace = match &opts.trace {
        Some(p) => Some(std::io::BufWriter::new(
            std::fs::File::create(p).with_context(|| format!("cannot write the trace {}", p.display()))?,
        )),
        None => None,
    };
    let every = opts.trace_every.max(1);
    let mut n = 0u64;
    let mut io_error: Option<std::io::Error> = None;
    let mut write = |row: &TraceRow| {
        n += 1;
        if let (Some(w), true, None) = (trace.as_mut(), (n - 1) % every == 0, io_error.as_ref()) {
            if let Err(e) =
                serde_json::to_writer(&mut *w, row).map_err(std::io::Error::from).and_then(|()| w.write_all(b"\n"))
            {
                io_error = Some(e);
            }
        }
    };
    let start = Instant::now();
    for s in &samples {
        pipeline.push(s, &mut write);
    }
    let run = pipeline.finish(&mut write);
    let wall = start.elapsed().as_secs_f64();
    if let Some(e) = io_error {
        anyhow::bail!("cannot write the trace: {e}");
    }
    if let Some(mut w) = trace {
        w.flush().context("cannot write the trace")?;
    }
    Ok(ReplaySummary {
        recording: path.display().to_string(),
        steps_per_s: run.steps as f64 / wall.max(1e-9),
        wall_s: wall,
        decode_warnings: counters.skipped() + counters.invalid_gyro_frames,
        file_warnings: rec.warnings.clone(),
        run,
    })
}

impl std::fmt::Display for ReplaySummary {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        let r = &self.run;
        writeln!(
            f,
            "replayed {}: {:.2} s simulated in {:.2} s ({} steps, {:.0} steps/s)",
            self.recording, r.duration_s, self.wall_s, r.steps, self.steps_per_s
        )?;
        writeln!(
            f,
            "samples {}, decode warnings {}, dropouts {} (longest gap {:.3} s), rejected samples {}",
            r.samples, self.decode_warnings, r.dropouts, r.longest_gap_s, r.rejected_samples
        )?;
        let e = &r.end;
        writeln!(
            f,
            "volumes at the end: inner {:.1} cm³, upper {:.1} cm³, outer {:.1} cm³, spilled {:.1} cm³",
            e.inner * 1e6,
            e.upper * 1e6,
            e.outer * 1e6,
            e.spilled * 1e6
        )?;
        let c = &r.conversions;
        write!(
            f,
            "conversions: inner→upper {}, upper→inner {}, upper→outer {} particles, outer→upper {} particles",
            c.inner_to_upper, c.upper_to_inner, c.upper_to_outer, c.outer_to_upper
        )?;
        for w in &self.file_warnings {
            write!(f, "\nwarning: {w}")?;
        }
        Ok(())
    }
}

/// One line of `chahan decode`.
#[derive(Debug, Serialize)]
struct DecodedLine {
    t: f64,
    buttons: u16,
    accel: Option<[f64; 3]>,
    gyro: Option<[f64; 3]>,
    gyro_fast: Option<[bool; 3]>,
}

/// Prints every decoded data report as JSON Lines.
pub fn decode(path: &Path, out: &mut dyn Write) -> Result<()> {
    let rec = recording::read(path)?;
    for w in &rec.warnings {
        eprintln!("warning: {w}");
    }
    let (samples, _) = recording::decode_samples(&rec);
    for s in samples {
        let line = DecodedLine { t: s.t, buttons: s.buttons, accel: s.accel, gyro: s.gyro, gyro_fast: s.gyro_fast };
        serde_json::to_writer(&mut *out, &line).map_err(std::io::Error::from)?;
        out.write_all(b"\n")?;
    }
    Ok(())
}
