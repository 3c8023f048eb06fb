//! The per-step trace (RECORDING.md's trace format): one JSON object per step.

use std::fs::File;
use std::io::{BufWriter, Write};
use std::path::{Path, PathBuf};

use serde::Serialize;

/// One row of the trace format (see the README): everything per step.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct TraceRow {
    /// Simulation time (s).
    pub t: f64,
    /// Estimated world up in the remote's frame.
    pub up: [f64; 3],
    /// Pitch (rad).
    pub pitch: f64,
    /// Roll (rad).
    pub roll: f64,
    /// Pan displacement from rest, world frame (m).
    pub pos: [f64; 3],
    /// Pan linear acceleration, world frame, gravity removed (m/s²).
    pub acc: [f64; 3],
    /// Heightfield volume (m³).
    pub inner: f64,
    /// Field volume (m³).
    pub upper: f64,
    /// Particle volume (m³).
    pub outer: f64,
    /// Spilled volume (m³).
    pub spilled: f64,
    /// Centre of mass of the rice in play, world frame (m).
    pub com: [f64; 3],
}

/// Why a trace could not be written.
#[derive(Debug, thiserror::Error)]
pub enum TraceError {
    /// The file could not be created.
    #[error("cannot write the trace {}: {source}", path.display())]
    Create {
        /// The file.
        path: PathBuf,
        /// Why.
        source: std::io::Error,
    },
    /// A row or the final flush failed.
    #[error("cannot write the trace: {source}")]
    Write {
        /// Why.
        source: std::io::Error,
    },
}

/// Writes trace rows (RECORDING.md's trace format), every `every`-th step;
/// the first write error is kept and reported by [`TraceWriter::finish`].
pub struct TraceWriter {
    out: Option<BufWriter<File>>,
    every: u64,
    n: u64,
    failed: Option<std::io::Error>,
}

impl TraceWriter {
    /// A writer to `path` (none: rows are dropped).
    pub fn create(path: Option<&Path>, every: u64) -> Result<Self, TraceError> {
        let out = match path {
            Some(p) => Some(BufWriter::new(
                File::create(p).map_err(|source| TraceError::Create { path: p.to_path_buf(), source })?,
            )),
            None => None,
        };
        Ok(Self { out, every: every.max(1), n: 0, failed: None })
    }

    /// Takes one step's row.
    pub fn row(&mut self, row: &TraceRow) {
        self.n += 1;
        if (self.n - 1) % self.every != 0 || self.failed.is_some() {
            return;
        }
        if let Some(w) = self.out.as_mut() {
            let written =
                serde_json::to_writer(&mut *w, row).map_err(std::io::Error::from).and_then(|()| w.write_all(b"\n"));
            if let Err(e) = written {
                self.failed = Some(e);
            }
        }
    }

    /// Flushes; the first error, if any.
    pub fn finish(self) -> Result<(), TraceError> {
        if let Some(source) = self.failed {
            return Err(TraceError::Write { source });
        }
        if let Some(mut w) = self.out {
            w.flush().map_err(|source| TraceError::Write { source })?;
        }
        Ok(())
    }
}
