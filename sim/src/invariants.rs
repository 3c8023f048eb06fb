//! The simulator's invariants, checked in one place: what every property
//! test, stability case and fuzzer asks of a state.

use crate::simulator::Simulator;

/// An invariant a simulator state broke, with what was found.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum Violation {
    /// A region's volume is negative or not finite.
    #[error("{region} volume is {value} m³")]
    Volume {
        /// The region.
        region: &'static str,
        /// Its volume (m³).
        value: f64,
    },
    /// The volumes no longer add up to the rice in the scene.
    #[error("the regions hold {held} m³ of the scene's {total} m³")]
    Drift {
        /// What the regions hold (m³).
        held: f64,
        /// The rice put into the scene (m³).
        total: f64,
    },
    /// A height is negative, not finite, or lies outside the bottom.
    #[error("heightfield cell {cell} holds {height} m")]
    Height {
        /// The cell.
        cell: usize,
        /// Its height (m).
        height: f64,
    },
    /// The heights do not hold the heightfield's volume.
    #[error("the heights hold {held} m³, the heightfield's books {volume} m³")]
    HeightBooks {
        /// `Σ f l²` (m³).
        held: f64,
        /// `V_c` (m³).
        volume: f64,
    },
    /// A field cell's expectation is negative or not finite.
    #[error("field cell {cell} holds {value}")]
    Expectation {
        /// The cell.
        cell: usize,
        /// Its expectation (m³ × δ).
        value: f64,
    },
    /// The field's cells do not hold `E_up`.
    #[error("the field's cells hold {held}, E_up is {e_up}")]
    FieldBooks {
        /// `Σ E`.
        held: f64,
        /// `E_up`.
        e_up: f64,
    },
    /// The tracer no longer adds up to what was marked.
    #[error("the carriers hold {held} m³ of tracer, {marked} m³ marked")]
    TracerDrift {
        /// What the carriers hold, spilled included (m³).
        held: f64,
        /// The tracer marked (m³).
        marked: f64,
    },
    /// A carrier's tracer share is outside [0, 1] or not finite, or rice-less tracer.
    #[error("a tracer share of {share}")]
    TracerShare {
        /// The share.
        share: f64,
    },
    /// A particle's position, velocity or volume is not finite, or its volume negative.
    #[error("particle {id} is not finite or has a negative volume")]
    Particle {
        /// Its id.
        id: u64,
    },
}

/// Relative tolerance of the volume books (rounding over long runs).
const BOOKS: f64 = 1e-9;

impl Simulator {
    /// Checks every invariant of the state: volumes finite and non-negative
    /// and adding up to the rice put into the scene (to 1e-9 relative),
    /// heights finite, non-negative, zero outside the bottom and holding the
    /// heightfield's volume, field expectations finite and non-negative and
    /// holding `E_up`, particles finite; the tracer, once marked, adding up
    /// to what was marked and every share within [0, 1].
    pub fn check_invariants(&self) -> Result<(), Violation> {
        let t = self.totals();
        for (region, value) in [("inner", t.inner), ("upper", t.upper), ("outer", t.outer), ("spilled", t.spilled)] {
            if !value.is_finite() || value < 0.0 {
                return Err(Violation::Volume { region, value });
            }
        }
        let total = self.rice_in_scene();
        if (t.sum() - total).abs() > BOOKS * total.max(f64::MIN_POSITIVE) {
            return Err(Violation::Drift { held: t.sum(), total });
        }
        let hf = self.heightfield();
        for (cell, (&height, &inside)) in hf.heights().iter().zip(hf.inside()).enumerate() {
            if !height.is_finite() || height < 0.0 || (!inside && height != 0.0) {
                return Err(Violation::Height { cell, height });
            }
        }
        let held = hf.height_volume();
        if (held - hf.volume()).abs() > BOOKS * hf.volume().max(total) {
            return Err(Violation::HeightBooks { held, volume: hf.volume() });
        }
        if let Some(f) = self.field() {
            let mut held = 0.0;
            for (c, value) in f.stored_cells() {
                if !value.is_finite() || value < 0.0 {
                    return Err(Violation::Expectation { cell: c, value });
                }
                held += value;
            }
            if (held - f.e_up()).abs() > BOOKS * total * self.scene().params.delta {
                return Err(Violation::FieldBooks { held, e_up: f.e_up() });
            }
        }
        for q in self.particles() {
            let finite = q.position.iter().chain(q.velocity.iter()).all(|v| v.is_finite()) && q.volume.is_finite();
            if !finite || q.volume < 0.0 {
                return Err(Violation::Particle { id: q.id });
            }
        }
        if let Some(tr) = self.tracer() {
            let held = self.rice_held();
            let (sum, marked) = (tr.total(&held), tr.marked());
            if !sum.is_finite() || (sum - marked).abs() > BOOKS * total {
                return Err(Violation::TracerDrift { held: sum, marked });
            }
            if let Some(share) = tr.stray_share(&held, BOOKS) {
                return Err(Violation::TracerShare { share });
            }
        }
        Ok(())
    }
}
