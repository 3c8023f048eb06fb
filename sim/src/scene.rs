//! A scene: the pan, the rice, the grids, the step and the model's
//! parameters, as the simulator takes it (scene files are read in the
//! crate's `scene` module), and its validation.

use nalgebra::Vector2;
use serde::{Deserialize, Serialize};

use super::pan::{self, Pan, PanError};
use super::params::{Model, ParamError, Params};

/// Which pan a scene has.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum PanShape {
    /// A flat bottom with a vertical wall (the thesis's pan).
    #[default]
    Flat,
    /// A spherical bowl (Ko & Hu's wok).
    Wok,
}

/// The pan's shape in a scene.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct PanSpec {
    /// `"flat"` or `"wok"` (default: flat).
    pub shape: PanShape,
    /// Across (m): a round flat pan's bottom (default: 0.325, the thesis's
    /// pan) or the wok's lip (default: 0.39, Ko & Hu's); unused with `polygon`.
    pub diameter: Option<f64>,
    /// Corners of the polygon a round outline is drawn and simulated as (default: 64).
    pub sides: usize,
    /// Height of a flat pan's side wall (m) (default: 0.066, the thesis's pan).
    pub height: f64,
    /// Depth of a wok from its lip to its lowest point (m) (default: 0.13, Ko & Hu's).
    pub depth: Option<f64>,
    /// A flat pan's convex bottom polygon (m, pan frame) instead of a round one.
    pub polygon: Option<Vec<[f64; 2]>>,
}

impl Default for PanSpec {
    fn default() -> Self {
        let t = pan::THESIS_PAN;
        Self { shape: PanShape::Flat, diameter: None, sides: t.sides, height: t.height, depth: None, polygon: None }
    }
}

/// Ko & Hu's wok: 39 cm across at the lip, 13 cm deep.
pub const KO_HU_WOK: (f64, f64) = (0.39, 0.13);

/// Which regions a scene has. A region left out is never allocated or computed.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct Regions {
    /// The probability field above the pan (tossing). Without it the rice never leaves the pan.
    pub upper: bool,
    /// Free particles outside the field. Without them rice leaving the field counts as spilled.
    pub outer: bool,
}

impl Default for Regions {
    fn default() -> Self {
        Self { upper: true, outer: true }
    }
}

/// A scene: the pan, the rice, the grids, the step and the parameters.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct Scene {
    /// The pan.
    pub pan: PanSpec,
    /// Rice volume (m³). 1.2e-3: two servings of 600 cm³ (4.3).
    pub rice_volume: f64,
    /// Heightfield cells per side. 21, as in the thesis (441 cells).
    pub heightfield_cells: usize,
    /// Layers of the probability field (its XY is `heightfield_cells + 2`). 23.
    pub field_layers: usize,
    /// The fixed simulation step (s). 1/240.
    pub dt: f64,
    /// Which regions exist.
    pub regions: Regions,
    /// Compute texture sliding (only the viewer uses it).
    pub texture_sliding: bool,
    /// The model parameters.
    pub params: Params,
    /// The model inside the pan: `"granular"` (default) or `"thesis"`.
    pub model: Model,
}

impl Default for Scene {
    fn default() -> Self {
        Self {
            pan: PanSpec::default(),
            rice_volume: 1.2e-3,
            heightfield_cells: 21,
            field_layers: 23,
            dt: 1.0 / 240.0,
            regions: Regions::default(),
            texture_sliding: true,
            params: Params::default(),
            model: Model::default(),
        }
    }
}

/// Why a scene was refused.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum SceneError {
    /// The pan's shape.
    #[error("pan: {0}")]
    Pan(#[from] PanError),
    /// A model parameter.
    #[error("params: {0}")]
    Param(#[from] ParamError),
    /// Two keys that do not go together.
    #[error("{0}")]
    Conflict(&'static str),
    /// Another key out of range.
    #[error("{key} = {value} is out of range: {range}")]
    Range {
        /// The key.
        key: &'static str,
        /// The value given.
        value: f64,
        /// What is allowed.
        range: &'static str,
    },
}

impl Scene {
    /// The bed's friction angle δ (degrees) in this scene's pan
    /// ([`Params::bed_friction_in`]).
    pub fn bed_friction_deg(&self) -> f64 {
        self.params.bed_friction_in(self.pan.shape == PanShape::Wok)
    }

    /// The table's height (m, world): `floor_z` if set, else the model's.
    pub fn floor_z(&self) -> f64 {
        self.params.floor_z.unwrap_or(self.model.floor_z())
    }

    /// The pan this scene describes.
    pub fn build_pan(&self) -> Result<Pan, SceneError> {
        let spec = &self.pan;
        Ok(match (spec.shape, &spec.polygon) {
            (PanShape::Wok, Some(_)) => {
                return Err(SceneError::Conflict("pan.polygon describes a flat pan: leave it out for a wok"));
            }
            (PanShape::Wok, None) => {
                Pan::wok(spec.diameter.unwrap_or(KO_HU_WOK.0), spec.depth.unwrap_or(KO_HU_WOK.1), spec.sides)?
            }
            (PanShape::Flat, Some(pts)) => {
                Pan::new(&pts.iter().map(|p| Vector2::new(p[0], p[1])).collect::<Vec<_>>(), spec.height)?
            }
            (PanShape::Flat, None) => {
                if spec.depth.is_some() {
                    return Err(SceneError::Conflict("pan.depth is a wok's: a flat pan has pan.height"));
                }
                Pan::circle(spec.diameter.unwrap_or(pan::THESIS_PAN.diameter), spec.height, spec.sides)?
            }
        })
    }

    /// Checks every value; the simulator only runs validated scenes.
    pub fn validate(&self) -> Result<Pan, SceneError> {
        let range = |key, value: f64, ok: bool, range| {
            if ok && value.is_finite() { Ok(()) } else { Err(SceneError::Range { key, value, range }) }
        };
        range("rice_volume", self.rice_volume, self.rice_volume >= 0.0, ">= 0 m³")?;
        let n = self.heightfield_cells as f64;
        range("heightfield_cells", n, (1.0..=200.0).contains(&n), "1 to 200")?;
        let z = self.field_layers as f64;
        range("field_layers", z, (3.0..=400.0).contains(&z), "3 to 400")?;
        range("dt", self.dt, self.dt > 0.0 && self.dt <= 0.1, "0 < dt <= 0.1 s")?;
        range("pan.sides", self.pan.sides as f64, (3..=4096).contains(&self.pan.sides), "3 to 4096")?;
        self.params.validate()?;
        let pan = self.build_pan()?;
        Ok(pan)
    }
}
