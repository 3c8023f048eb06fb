//! The outer particles (3.4, 3.5): their free fall, outer → upper (3.7.1,
//! 3.37–3.80), and rice landing straight on the rice in the pan.

use nalgebra::{Vector2, Vector3};

use super::Simulator;
use super::flight::UpperMotion;
use crate::contact;
use crate::conversion;
use crate::outputs::Landed;
use crate::pan::PanPose;
use crate::particles::Particle;

impl Simulator {
    /// Free fall of the outer particles, those that come down through the
    /// table lying on it (spilled); with
    /// [`Rules::particle_contact`](super::Rules) they meet the pan on the
    /// way ([`contact`]). `fresh_after`: the last id before this step
    /// (particles after it were made at this pose).
    pub(super) fn move_particles(&mut self, last: &PanPose, pose: &PanPose, fresh_after: u64) {
        let meet = self.rules.particle_contact;
        let Some(ps) = self.particles.as_mut() else { return };
        let (dt, p, floor_z) = (self.scene.dt, &self.scene.params, self.scene.floor_z());
        let fallen = if meet {
            let sweep = contact::Sweep::new(&self.pan, last, pose, p.gamma);
            ps.step_with(dt, floor_z, &mut |before, q| {
                sweep.meet(before, q.id > fresh_after, q);
            })
        } else {
            ps.step(dt, floor_z)
        };
        // summed first, then added: the spilled total rounds as it always has
        self.spilled += fallen.iter().map(|q| q.volume).sum::<f64>();
        for q in fallen {
            self.table.put(q.position.xy(), q.volume);
        }
    }

    /// Particles inside the field's interior join the upper rice. Into an
    /// empty field they make a fitted ellipsoid moving with their mean
    /// velocity (3.80); into a field that already holds rice they are added
    /// where they are (the thesis leaves them flying through the pan), the
    /// group's velocity becoming the mass-weighted mean.
    ///
    /// With [`Rules::particle_contact`](super::Rules) only rice over the
    /// bottom, above it and not rising is caught, and none by a group whose
    /// centre has left the field (its prisms laid): rice that left cannot be
    /// pulled back to leave again in the same toss. Caught rice made since
    /// the last throw, or caught while another group holds the field, lands
    /// on the rice in the pan ([`Simulator::land_on_surface`]) instead of
    /// making a group.
    pub(super) fn absorb_particles(&mut self, pose: &PanPose, fresh_after: u64, landed: &mut Landed) {
        let (rule, first) = (self.rules.particle_contact, self.toss_first_id);
        let leaving = self.upper.as_ref().is_some_and(|u| !u.prisms.is_empty());
        let (Some(field), Some(ps)) = (self.field.as_mut(), self.particles.as_mut()) else { return };
        let r = pose.rotation;
        let to_pan = |x: Vector3<f64>| r.inverse_transform_vector(&(x - pose.position));
        let caught = |q: &Particle| {
            let at = to_pan(q.position);
            let falling = || r.inverse_transform_vector(&(q.velocity - pose.velocity)).z <= 0.0;
            let over_bottom = || at.z >= self.pan.bed(at.xy()) && self.pan.contains(at.xy());
            field.in_interior(at) && (!rule || (!leaving && over_bottom() && falling()))
        };
        let entering = ps.take_where(caught);
        let busy = rule && !field.is_empty();
        let (to_surface, entering): (Vec<Particle>, Vec<Particle>) =
            entering.into_iter().partition(|q| busy || (rule && q.id >= first));
        self.land_on_surface(to_surface, pose, fresh_after, landed);
        let (Some(field), true) = (self.field.as_mut(), !entering.is_empty()) else { return };
        let p = &self.scene.params;
        let centres: Vec<Vector3<f64>> = entering.iter().map(|q| to_pan(q.position)).collect();
        let velocities: Vec<Vector3<f64>> =
            entering.iter().map(|q| r.inverse_transform_vector(&(q.velocity - pose.velocity))).collect();
        let amount: f64 = entering.iter().map(|q| q.volume * p.delta).sum();
        let mean_v = velocities.iter().zip(&entering).map(|(v, q)| v * q.volume).sum::<Vector3<f64>>()
            / entering.iter().map(|q| q.volume).sum::<f64>();
        self.counts.outer_to_upper += entering.len() as u64;
        match self.upper.as_mut().filter(|_| !field.is_empty()) {
            Some(up) => {
                let before = field.e_up();
                for (c, q) in centres.iter().zip(&entering) {
                    if let Some([i, j, k]) = field.cell_at(*c) {
                        field.add(field.index(i, j, k), q.volume * p.delta);
                    }
                }
                up.velocity = (up.velocity * before + mean_v * amount) / (before + amount);
            }
            None => {
                let radii: Vec<f64> = entering.iter().map(|q| q.radius).collect();
                let up_dir = r.inverse_transform_vector(&Vector3::z());
                let ellipsoid = conversion::fit_particles(&centres, &radii, up_dir, p, field.l());
                let mut cells = ellipsoid.target_cells(field, &self.pan);
                if cells.is_empty() {
                    cells = centres
                        .iter()
                        .filter_map(|c| field.cell_at(*c))
                        .map(|[i, j, k]| field.index(i, j, k))
                        .collect();
                }
                let each = amount / cells.len().max(1) as f64;
                for c in cells {
                    field.add(c, each);
                }
                self.upper = Some(UpperMotion::new(ellipsoid, mean_v));
            }
        }
    }

    /// Particles over the pan that may not join the field fly on until they
    /// reach the rice's surface in the pan and land there (outer → inner);
    /// particles made this step (after id `fresh_after`) land no sooner
    /// than the next.
    fn land_on_surface(&mut self, list: Vec<Particle>, pose: &PanPose, fresh_after: u64, landed: &mut Landed) {
        let Some(ps) = self.particles.as_mut() else { return };
        let to_pan = |x: Vector3<f64>| pose.rotation.inverse_transform_vector(&(x - pose.position));
        let (landing, on): (Vec<Particle>, Vec<Particle>) = list.into_iter().partition(|q| {
            let at = to_pan(q.position);
            q.id <= fresh_after && at.z <= self.inner.surface_at(at.xy()) + q.radius
        });
        ps.put_back(on);
        let deposits: Vec<(f64, Vector2<f64>, f64)> =
            landing.iter().map(|q| (q.volume, to_pan(q.position).xy(), q.radius.max(self.inner.l()))).collect();
        let (mass, momentum) = landing.iter().fold((0.0, Vector2::zeros()), |(m, p), q| {
            let v = pose.rotation.inverse_transform_vector(&(q.velocity - pose.velocity));
            (m + q.volume, p + v.xy() * q.volume)
        });
        let v = if mass > 0.0 { momentum / mass } else { Vector2::zeros() };
        let ratio = self.scene.params.deposit_height_ratio;
        self.with_momentum(v, |hf| hf.deposit_all(&deposits, ratio));
        deposits.iter().for_each(|&(v, at, _)| landed.add(v, at));
        self.counts.outer_to_inner += landing.len() as u64;
    }
}
