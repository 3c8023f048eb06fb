//! The outer region (3.4, 3.5): free-falling clumps of rice that do not
//! interact, in the world frame (relative to the pan's rest position).

use nalgebra::Vector3;

use super::pan::GRAVITY;

/// One grain clump's volume (m³): 0.6 cm³, the outer particle of the
/// thesis's table 4.2 (and the drawn clump of the viewer).
pub const GRAIN_VOLUME: f64 = 0.6e-6;

/// One outer particle `Q`: a clump of grains.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Particle {
    /// Centre `C_Q`, world frame (m).
    pub position: Vector3<f64>,
    /// Velocity `v_Q` (m/s).
    pub velocity: Vector3<f64>,
    /// Volume `V_Q` (m³).
    pub volume: f64,
    /// Radius `r_Q` of the clump (m).
    pub radius: f64,
    /// A number [`Particles::add`] gives each particle, distinct within a
    /// run (0 until it is added), so a particle can be followed step to step.
    pub id: u64,
}

/// The outer particles.
#[derive(Debug, Clone, Default)]
pub struct Particles {
    /// Those in flight.
    list: Vec<Particle>,
    /// The last id given.
    last_id: u64,
}

impl Particles {
    /// Those in flight.
    pub fn list(&self) -> &[Particle] {
        &self.list
    }

    /// Takes out the particles for which `pred` holds (in their order),
    /// keeping the others in theirs.
    pub fn take_where(&mut self, pred: impl FnMut(&Particle) -> bool) -> Vec<Particle> {
        let (taken, kept): (Vec<Particle>, Vec<Particle>) = self.list.drain(..).partition(pred);
        self.list = kept;
        taken
    }

    /// Puts back particles taken out with [`Particles::take_where`] (their ids kept).
    pub fn put_back(&mut self, list: Vec<Particle>) {
        self.list.extend(list);
    }

    /// The last id given (0 before the first particle).
    pub fn last_id(&self) -> u64 {
        self.last_id
    }

    /// Adds a particle in flight with the next id.
    pub fn add(&mut self, mut q: Particle) {
        self.last_id += 1;
        q.id = self.last_id;
        self.list.push(q);
    }

    /// Volume in flight.
    pub fn volume(&self) -> f64 {
        self.list.iter().map(|p| p.volume).sum()
    }

    /// Free fall over `dt` (exact for constant gravity); returns the
    /// particles that came down through `floor_z` (the table) and left play,
    /// each at the point where its step crossed it.
    pub fn step(&mut self, dt: f64, floor_z: f64) -> Vec<Particle> {
        self.step_with(dt, floor_z, &mut |_, _| {})
    }

    /// [`Particles::step`], with `meet` called for each particle after its
    /// fall with its position before (to resolve a contact, see
    /// [`contact`](super::contact)).
    pub fn step_with(
        &mut self,
        dt: f64,
        floor_z: f64,
        meet: &mut dyn FnMut(Vector3<f64>, &mut Particle),
    ) -> Vec<Particle> {
        let g = Vector3::new(0.0, 0.0, -GRAVITY);
        let mut fallen = Vec::new();
        self.list.retain_mut(|p| {
            let before = p.position;
            p.position += p.velocity * dt + g * (0.5 * dt * dt);
            p.velocity += g * dt;
            meet(before, p);
            if p.position.z < floor_z {
                // where the step (taken as straight) crossed the table
                let drop = before.z - p.position.z;
                let s = if drop > 0.0 { ((before.z - floor_z) / drop).clamp(0.0, 1.0) } else { 1.0 };
                let mut down = *p;
                down.position = before + (p.position - before) * s;
                down.position.z = floor_z;
                fallen.push(down);
                false
            } else {
                true
            }
        });
        fallen
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn free_fall_is_exact_at_any_step() {
        for dt in [1.0f64 / 30.0, 1.0 / 960.0] {
            let mut ps = Particles::default();
            ps.list.push(Particle {
                position: Vector3::zeros(),
                velocity: Vector3::new(1.0, 0.0, 3.0),
                volume: 1e-6,
                radius: 0.01,
                id: 0,
            });
            let steps = (0.3 / dt).round() as usize;
            for _ in 0..steps {
                ps.step(dt, -10.0);
            }
            let t = steps as f64 * dt;
            let p = ps.list[0].position;
            assert!((p.z - (3.0 * t - 0.5 * GRAVITY * t * t)).abs() < 1e-12);
            assert!((p.x - t).abs() < 1e-12);
        }
    }

    #[test]
    fn below_the_floor_is_spilled() {
        let mut ps = Particles::default();
        ps.list.push(Particle {
            position: Vector3::new(0.0, 0.0, -0.79),
            velocity: Vector3::new(1.0, 0.0, -1.0),
            volume: 2e-6,
            radius: 0.01,
            id: 1,
        });
        ps.list.push(Particle {
            position: Vector3::zeros(),
            velocity: Vector3::zeros(),
            volume: 1e-6,
            radius: 0.01,
            id: 2,
        });
        let fallen = ps.step(0.05, -0.8);
        assert_eq!(fallen.len(), 1);
        assert_eq!(fallen[0].volume, 2e-6);
        // it lies where it came through the table, not where its step ended
        // (1 cm below, at 1.06 m/s down: a sixth of the 5 cm its step went on)
        let at = fallen[0].position;
        assert!((at.z + 0.8).abs() < 1e-15 && at.x > 0.006 && at.x < 0.01, "{at}");
        assert_eq!(ps.list.len(), 1);
        assert_eq!(ps.volume(), 1e-6);
    }
}
