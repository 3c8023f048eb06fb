//! What only drawing needs (feature `render`): the snapshot a viewer
//! draws, the drawn heights and volumes (2.14–2.16, 3.9–3.14) and the
//! texture sliding (3.1–3.5). Nothing here changes the simulation.

mod drawn;
mod texture;

use nalgebra::{Vector2, Vector3};

pub use drawn::{drawn_heights, drawn_volume, drawn_volumes};
pub use texture::TextureSliding;

use crate::hypersurface::{Ellipsoid, Prism};
use crate::outputs::Totals;
use crate::pan::PanPose;
use crate::particles::Particle;

/// What the viewer draws: built on request, never every step.
#[derive(Debug, Clone)]
pub struct Snapshot {
    /// Step number.
    pub step: u64,
    /// Simulation time (s).
    pub t: f64,
    /// The pan's pose.
    pub pose: PanPose,
    /// The pan's bottom polygon (pan frame, counter-clockwise) and wall height (m).
    pub pan: (Vec<Vector2<f64>>, f64),
    /// A wok's bowl: the radius of its sphere (m); `None` for a flat pan
    /// (the polygon is then the lip, the height the depth).
    pub bowl: Option<f64>,
    /// The bottom's height under each heightfield cell (m, pan frame; 0 in a
    /// flat pan): the rice's surface is `bed + drawn height`.
    pub bed: Vec<f64>,
    /// Heightfield cells per side and spacing (m).
    pub grid: (usize, f64),
    /// Heights (m).
    pub heights: Vec<f64>,
    /// Drawn heights (2.14–2.16).
    pub drawn_heights: Vec<f64>,
    /// Which heightfield cells lie over the bottom.
    pub inside: Vec<bool>,
    /// Texture offsets per quad (m), if computed.
    pub texture_offsets: Option<Vec<Vector2<f64>>>,
    /// Drawn field cells: centre (pan frame) and drawn volume (m³, 3.9–3.14).
    pub field_cells: Vec<(Vector3<f64>, f64)>,
    /// Outer particles.
    pub particles: Vec<Particle>,
    /// The table's height (m, world) and the rice lying on it: each patch's
    /// centre (world x, y) and volume (m³), see [`Table`](crate::table::Table).
    pub table: (f64, Vec<(Vector2<f64>, f64)>),
    /// Volumes.
    pub totals: Totals,
    /// The ellipsoidal hypersurface, for the debug layers.
    pub ellipsoid: Option<Ellipsoid>,
    /// Prisms, for the debug layers.
    pub prisms: Vec<Prism>,
}
