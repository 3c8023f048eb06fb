//! What a viewer draws (feature `render`), built on request.

use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;

use super::Simulator;
use crate::render::{self, Snapshot};

impl Simulator {
    /// What the viewer draws now. Random draws for the drawn heights and
    /// volumes come from a generator seeded by the seed and the step, so
    /// taking snapshots never changes the simulation.
    pub fn snapshot(&self) -> Snapshot {
        let p = &self.scene.params;
        let mut rng = ChaCha8Rng::seed_from_u64(self.seed ^ self.steps.wrapping_mul(0x9E37_79B9_7F4A_7C15));
        let drawn_heights = render::drawn_heights(self.inner.heights(), &mut rng, p.alpha);
        let field_cells = self.field.as_ref().map_or_else(Vec::new, |f| {
            render::drawn_volumes(f, &mut rng, p.detail, p.delta).into_iter().map(|(c, v)| (f.centre(c), v)).collect()
        });
        Snapshot {
            step: self.steps,
            t: self.time(),
            pose: self.pose,
            pan: (self.pan.polygon.clone(), self.pan.height),
            bowl: self.pan.bowl(),
            bed: self.inner.bed().to_vec(),
            grid: (self.inner.n(), self.inner.l()),
            heights: self.inner.heights().to_vec(),
            drawn_heights,
            inside: self.inner.inside().to_vec(),
            texture_offsets: self.texture.as_ref().map(|t| t.offsets().to_vec()),
            field_cells,
            particles: self.particles().to_vec(),
            table: (self.scene.floor_z(), self.table.patches()),
            totals: self.totals(),
            ellipsoid: self.upper.as_ref().map(|u| u.ellipsoid),
            prisms: self.upper.as_ref().map_or_else(Vec::new, |u| u.prisms.clone()),
        }
    }
}
