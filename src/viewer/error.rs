//! The viewer's errors: one sentence each, keeping what the graphics layer said.

use std::path::PathBuf;

/// A graphics library's error, kept as the source.
pub type GraphicsError = Box<dyn std::error::Error + Send + Sync>;

/// No window can be opened here (no display, no OpenGL): one sentence why.
/// A command that meets it runs headless instead, or says to.
#[derive(Debug, thiserror::Error)]
#[error("{0}")]
pub struct NoViewer(pub String);

/// Why the viewer could not draw.
#[derive(Debug, thiserror::Error)]
pub enum ViewerError {
    /// No window here.
    #[error(transparent)]
    NoWindow(#[from] NoViewer),
    /// Offscreen rendering found no EGL device or configuration.
    #[error("{0}")]
    NoEgl(&'static str),
    /// The OpenGL layer refused a step (`what` says which).
    #[error("{what} ({source})")]
    Graphics {
        /// What was being done.
        what: &'static str,
        /// What the graphics layer said.
        source: GraphicsError,
    },
    /// A picture could not be written.
    #[error("cannot write {}: {source}", path.display())]
    Png {
        /// The file.
        path: PathBuf,
        /// What the encoder said.
        source: png::EncodingError,
    },
}

impl ViewerError {
    /// A graphics layer's error while doing `what`.
    pub fn graphics(what: &'static str, source: impl std::error::Error + Send + Sync + 'static) -> Self {
        Self::Graphics { what, source: Box::new(source) }
    }
}
