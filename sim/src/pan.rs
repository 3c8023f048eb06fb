//! The pan (2.2, 3.2.1) in its own frame: origin at the bottom's centre
//! `C_c`, z along the bottom's normal. A flat pan is a convex polygon bottom
//! with vertical sides of height `h` (the thesis's); a wok is a spherical
//! bowl of radius `R` whose lip, a circle, lies `h` above its lowest point
//! (the thesis names a wok as future work). Its pose is a yaw-free rotation
//! and a position.

use nalgebra::{Matrix2, UnitQuaternion, Vector2, Vector3};
use serde::{Deserialize, Serialize};

use super::convex_hull;

/// The pan's shape.
#[derive(Debug, Clone, PartialEq)]
pub struct Pan {
    /// The outline seen from above, counter-clockwise, in the pan frame
    /// (m), centred on its centroid: the flat pan's bottom, the wok's lip.
    pub polygon: Vec<Vector2<f64>>,
    /// Height of the vertical sides, or of the wok's lip over its lowest point (m).
    pub height: f64,
    /// Outward unit normals of the edges (edge i from vertex i to i+1).
    normals: Vec<Vector2<f64>>,
    /// The wok's bowl radius `R` (m); `None` for a flat pan.
    bowl: Option<f64>,
}

/// Why a pan shape was refused.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum PanError {
    /// Fewer than three distinct vertices, or no area.
    #[error("the pan polygon is degenerate (it needs at least three corners enclosing an area)")]
    Degenerate,
    /// The polygon is not convex.
    #[error("the pan polygon is not convex")]
    NotConvex,
    /// A size that is not a positive finite number.
    #[error("the pan's {0} must be a positive number")]
    Size(&'static str),
    /// A wok deeper than half its width (no spherical bowl has that lip).
    #[error("a wok {diameter} m across can be at most {} m deep (a half sphere), not {depth} m", diameter / 2.0)]
    TooDeep {
        /// Across at the lip (m).
        diameter: f64,
        /// Depth asked for (m).
        depth: f64,
    },
}

impl Pan {
    /// A pan from a convex polygon (either winding) and a side height.
    pub fn new(polygon: &[Vector2<f64>], height: f64) -> Result<Self, PanError> {
        if !(height.is_finite() && height > 0.0) {
            return Err(PanError::Size("side height"));
        }
        let hull = convex_hull::graham_scan(polygon);
        if hull.len() < 3 || convex_hull::area(&hull) < 1e-8 {
            return Err(PanError::Degenerate);
        }
        let mut distinct: Vec<Vector2<f64>> = polygon.to_vec();
        distinct.dedup_by(|a, b| (*a - *b).norm() < 1e-12);
        if distinct.len() > 1 && (distinct[0] - distinct[distinct.len() - 1]).norm() < 1e-12 {
            distinct.pop();
        }
        if hull.len() != distinct.len() {
            return Err(PanError::NotConvex);
        }
        let c = convex_hull::centroid(&hull);
        let polygon: Vec<Vector2<f64>> = hull.iter().map(|p| p - c).collect();
        let n = polygon.len();
        let normals = (0..n)
            .map(|i| {
                let e = polygon[(i + 1) % n] - polygon[i];
                Vector2::new(e.y, -e.x).normalize()
            })
            .collect();
        Ok(Self { polygon, height, normals, bowl: None })
    }

    /// A wok: a spherical bowl `diameter` across at its lip and `depth`
    /// deep (bowl radius `R = (r² + d²)/2d` for lip radius `r`), its lip a
    /// circle drawn as a polygon of `sides` corners. Ko & Hu's wok: 39 cm
    /// across, 13 cm deep, `R` ≈ 21 cm.
    pub fn wok(diameter: f64, depth: f64, sides: usize) -> Result<Self, PanError> {
        if !(depth.is_finite() && depth > 0.0) {
            return Err(PanError::Size("depth"));
        }
        let r = diameter / 2.0;
        if diameter.is_finite() && depth > r {
            return Err(PanError::TooDeep { diameter, depth });
        }
        let mut pan = Self::circle(diameter, depth, sides)?;
        pan.bowl = Some((r * r + depth * depth) / (2.0 * depth));
        Ok(pan)
    }

    /// The wok's bowl radius (m), `None` for a flat pan.
    pub fn bowl(&self) -> Option<f64> {
        self.bowl
    }

    /// The bottom's height over the point `xy` of the pan frame (m): 0 for
    /// a flat pan, `R − √(R² − r²)` in a wok (taken at the lip beyond it).
    pub fn bed(&self, xy: Vector2<f64>) -> f64 {
        match self.bowl {
            None => 0.0,
            Some(radius) => radius - (radius * radius - xy.norm_squared().min(self.lip_r2())).sqrt(),
        }
    }

    /// The bottom's gradient `∇b` at `xy` (0 for a flat pan).
    pub fn bed_gradient(&self, xy: Vector2<f64>) -> Vector2<f64> {
        match self.bowl {
            None => Vector2::zeros(),
            Some(radius) => xy / (radius * radius - xy.norm_squared().min(self.lip_r2())).sqrt(),
        }
    }

    /// The bottom's Hessian `∇∇b` at `xy` (1/m; 0 for a flat pan):
    /// `I/w + x xᵀ/w³` with `w = √(R² − r²)`.
    pub fn bed_hessian(&self, xy: Vector2<f64>) -> Matrix2<f64> {
        match self.bowl {
            None => Matrix2::zeros(),
            Some(radius) => {
                let w = (radius * radius - xy.norm_squared().min(self.lip_r2())).sqrt();
                Matrix2::identity() / w + xy * xy.transpose() / (w * w * w)
            }
        }
    }

    /// The squared radius the bowl's formulas are taken at most (the lip's
    /// circumscribed radius, kept under `R`).
    fn lip_r2(&self) -> f64 {
        let lip = self.polygon.iter().map(|p| p.norm_squared()).fold(0.0, f64::max);
        self.bowl.map_or(lip, |radius| lip.min(radius * radius * (1.0 - 1e-9)))
    }

    /// A circular pan of `diameter` as a regular polygon of `sides` corners.
    pub fn circle(diameter: f64, height: f64, sides: usize) -> Result<Self, PanError> {
        if !(diameter.is_finite() && diameter > 0.0) {
            return Err(PanError::Size("diameter"));
        }
        let r = diameter / 2.0;
        let pts: Vec<Vector2<f64>> = (0..sides.max(3))
            .map(|k| {
                let a = std::f64::consts::TAU * k as f64 / sides.max(3) as f64;
                Vector2::new(r * a.cos(), r * a.sin())
            })
            .collect();
        Self::new(&pts, height)
    }

    /// The thesis's pan: 32.5 cm across, sides 6.6 cm (a 64-gon).
    pub fn thesis() -> Self {
        Self::circle(THESIS_PAN.diameter, THESIS_PAN.height, THESIS_PAN.sides)
            .unwrap_or_else(|_| unreachable!("constant pan is valid"))
    }

    /// The radius of the largest circle about the origin inside the bottom
    /// polygon (m): a path between two points within it, above the bottom
    /// and below the rim, crosses no wall.
    pub fn inscribed_radius(&self) -> f64 {
        wall_distance(&self.polygon, Vector2::zeros()).max(0.0)
    }

    /// Half the largest extent along x or y (the heightfield covers ±this).
    pub fn half_extent(&self) -> f64 {
        self.polygon.iter().map(|p| p.x.abs().max(p.y.abs())).fold(0.0, f64::max)
    }

    /// Whether a point of the bottom plane is over the bottom.
    pub fn contains(&self, p: Vector2<f64>) -> bool {
        convex_hull::contains(&self.polygon, p)
    }

    /// The bottom's area (m²).
    pub fn area(&self) -> f64 {
        convex_hull::area(&self.polygon)
    }

    /// Where the segment `a → b` (pan frame) crosses a side wall (0 ≤ z ≤ h)
    /// first, as (parameter along the segment, outward wall normal).
    pub fn side_crossing(&self, a: Vector3<f64>, b: Vector3<f64>) -> Option<(f64, Vector2<f64>)> {
        let n = self.polygon.len();
        let mut best: Option<(f64, Vector2<f64>)> = None;
        for i in 0..n {
            let (p, q, nrm) = (self.polygon[i], self.polygon[(i + 1) % n], self.normals[i]);
            let da = (a.xy() - p).dot(&nrm);
            let db = (b.xy() - p).dot(&nrm);
            if da.signum() == db.signum() || da == db {
                continue;
            }
            let s = da / (da - db);
            let hit = a + (b - a) * s;
            let along = (hit.xy() - p).dot(&(q - p)) / (q - p).norm_squared();
            let on_wall = (-1e-9..=1.0 + 1e-9).contains(&along) && hit.z >= 0.0 && hit.z <= self.height;
            if on_wall && s > 1e-12 && best.is_none_or(|(t, _)| s < t) {
                best = Some((s, nrm));
            }
        }
        best
    }

    /// Whether the path `a → b` (pan frame) passes through the pan's shell:
    /// the bottom polygon or a side wall below the rim, or the wok's bowl.
    pub fn passes_through(&self, a: Vector3<f64>, b: Vector3<f64>) -> bool {
        if self.bowl.is_some() {
            return self.bowl_crossing(a, b).is_some();
        }
        let bottom = (a.z > 0.0) != (b.z > 0.0) && a.z != b.z && {
            let s = a.z / (a.z - b.z);
            self.contains((a + (b - a) * s).xy())
        };
        bottom || self.side_crossing(a, b).is_some()
    }

    /// Where the segment `a → b` (pan frame) first crosses a wok's bowl
    /// below its lip: the parameter along the segment and the bowl's normal
    /// facing the side `a` lies on (into the bowl from above its surface,
    /// out of it from below). `None` for a flat pan.
    pub fn bowl_crossing(&self, a: Vector3<f64>, b: Vector3<f64>) -> Option<(f64, Vector3<f64>)> {
        let radius = self.bowl?;
        let c = Vector3::new(0.0, 0.0, radius);
        let (d, m) = (b - a, a - c);
        let (qa, qb, qc) = (d.norm_squared(), 2.0 * m.dot(&d), m.norm_squared() - radius * radius);
        if qa <= 0.0 {
            return None;
        }
        let disc = qb * qb - 4.0 * qa * qc;
        if disc < 0.0 {
            return None;
        }
        let root = disc.sqrt();
        let inside = qc < 0.0;
        [(-qb - root) / (2.0 * qa), (-qb + root) / (2.0 * qa)]
            .into_iter()
            .filter(|&s| s > 1e-12 && s <= 1.0)
            .map(|s| (s, a + d * s))
            .find(|(_, p)| p.z <= self.height && self.contains(p.xy()))
            .map(|(s, p)| {
                let into = (c - p) / radius;
                (s, if inside { into } else { -into })
            })
    }

    /// Whether a point of the pan frame lies inside a wok's bowl (above its
    /// surface, in its sphere); false for a flat pan.
    pub fn in_bowl(&self, p: Vector3<f64>) -> bool {
        self.bowl.is_some_and(|radius| (p - Vector3::new(0.0, 0.0, radius)).norm_squared() < radius * radius)
    }

    /// Whether a heightfield cell at `p` with spacing `l` touches the side
    /// wall (2.7): one of its eight neighbours is outside the bottom.
    pub fn touches_wall(&self, p: Vector2<f64>, l: f64) -> bool {
        [(-1.0, 0.0), (1.0, 0.0), (0.0, -1.0), (0.0, 1.0), (-1.0, -1.0), (1.0, 1.0), (-1.0, 1.0), (1.0, -1.0)]
            .iter()
            .any(|&(dx, dy)| !self.contains(p + Vector2::new(dx * l, dy * l)))
    }
}

/// The pan's pose and motion at one step (world frame, z up).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct PanPose {
    /// Rotation from the pan frame to the world (yaw removed: only pitch and roll).
    pub rotation: UnitQuaternion<f64>,
    /// Position of the pan centre relative to its rest position (m).
    pub position: Vector3<f64>,
    /// Velocity of the pan centre (m/s).
    pub velocity: Vector3<f64>,
    /// Acceleration of the pan centre, gravity excluded (m/s²), over the
    /// step that ends at this pose: `velocity` changed by `acceleration·dt`
    /// while the pan moves (the fusion's zero-velocity update sets both to
    /// zero when the remote comes to rest).
    pub acceleration: Vector3<f64>,
    /// Angular velocity of the pan (world, rad/s), as the samples measured
    /// it; `None`: the simulator takes the rotation's change over its step
    /// (right for a pose given anew at every step, not for one held).
    #[serde(default)]
    pub angular_velocity: Option<Vector3<f64>>,
}

impl Default for PanPose {
    fn default() -> Self {
        Self {
            rotation: UnitQuaternion::identity(),
            position: Vector3::zeros(),
            velocity: Vector3::zeros(),
            acceleration: Vector3::zeros(),
            angular_velocity: None,
        }
    }
}

impl PanPose {
    /// A still pan tilted by `pitch` about x then `roll` about y.
    pub fn tilted(pitch: f64, roll: f64) -> Self {
        Self { rotation: pitch_roll(pitch, roll), ..Self::default() }
    }

    /// Whether every number is finite.
    pub fn is_finite(&self) -> bool {
        self.rotation.coords.iter().chain(self.position.iter()).chain(self.velocity.iter()).all(|v| v.is_finite())
            && self.acceleration.iter().all(|v| v.is_finite())
            && self.angular_velocity.is_none_or(|w| w.iter().all(|v| v.is_finite()))
    }
}

/// Rotation by `pitch` about x, then `roll` about y (the pan's convention).
pub fn pitch_roll(pitch: f64, roll: f64) -> UnitQuaternion<f64> {
    UnitQuaternion::from_axis_angle(&Vector3::x_axis(), pitch)
        * UnitQuaternion::from_axis_angle(&Vector3::y_axis(), roll)
}

/// Pitch and roll of an up vector given in the remote's frame, with
/// `R = R_x(pitch)·R_y(roll)` taking the remote frame to the world:
/// `up = (−sin roll·cos pitch, sin pitch, cos roll·cos pitch)`.
pub fn pitch_roll_of(up: Vector3<f64>) -> (f64, f64) {
    (up.y.clamp(-1.0, 1.0).asin(), (-up.x).atan2(up.z))
}

/// `R_x(pitch)·R_y(roll)` for the up vector `up = R⁻¹ ẑ` (unit), without
/// trigonometry. With `up = (−sin r·cos p, sin p, cos r·cos p)` the half
/// angles are the directions of `(1 + cos p, sin p)` and
/// `(cos p + up.z, −up.x) = cos p·(1 + cos r, sin r)`, so the quaternion
/// `(c_p c_r, s_p c_r, c_p s_r, s_p s_r)` (half angles) is their products
/// under one normalisation: two square roots in a row, not five.
pub fn pitch_roll_rotation(up: Vector3<f64>) -> UnitQuaternion<f64> {
    let sp = up.y.clamp(-1.0, 1.0);
    let cp = (1.0 - sp * sp).max(0.0).sqrt();
    let (pc, ps) = (1.0 + cp, sp);
    let (mut rc, mut rs) = (cp + up.z, -up.x);
    let roll_norm2 = rc * rc + rs * rs;
    if roll_norm2 < 1e-24 {
        // upside down (roll π), or pitch ±90° where roll is undefined (take 0)
        (rc, rs) = if cp > 1e-9 { (0.0, 1.0) } else { (1.0, 0.0) };
    }
    let inv = 1.0 / ((pc * pc + ps * ps) * (rc * rc + rs * rs)).sqrt();
    UnitQuaternion::new_unchecked(nalgebra::Quaternion::new(pc * rc * inv, ps * rc * inv, pc * rs * inv, ps * rs * inv))
}

/// The distance from a point inside a convex polygon (counter-clockwise) to
/// its boundary (m); negative outside.
pub fn wall_distance(polygon: &[Vector2<f64>], p: Vector2<f64>) -> f64 {
    let n = polygon.len();
    (0..n)
        .map(|i| {
            let (a, b) = (polygon[i], polygon[(i + 1) % n]);
            let e = b - a;
            let outward = Vector2::new(e.y, -e.x) / e.norm().max(1e-300);
            (a - p).dot(&outward)
        })
        .fold(f64::INFINITY, f64::min)
}

/// The thesis's pan (4.3): its size, and the polygon a round pan is drawn and simulated as.
pub struct ThesisPan {
    /// Across (m): 32.5 cm.
    pub diameter: f64,
    /// Side wall height (m): 6.6 cm.
    pub height: f64,
    /// Corners of the polygon approximating its circle: 64.
    pub sides: usize,
}

/// The thesis's pan.
pub const THESIS_PAN: ThesisPan = ThesisPan { diameter: 0.325, height: 0.066, sides: 64 };

/// Standard gravity (m/s²): 9.80665, the unit the remote's accelerometer
/// reads in. The driver defines the same constant; the program checks at
/// compile time that the two agree.
pub const GRAVITY: f64 = 9.80665;

/// The force per unit mass on the rice in the pan frame: gravity plus the
/// inertial force of the pan's translation (3.6.2; the inertial force of
/// its rotation is ignored, as in the thesis).
pub fn force_in_pan(pose: &PanPose) -> Vector3<f64> {
    let world = Vector3::new(0.0, 0.0, -GRAVITY) - pose.acceleration;
    pose.rotation.inverse_transform_vector(&world)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn thesis_pan_dimensions() {
        let p = Pan::thesis();
        assert!((p.half_extent() - 0.1625).abs() < 1e-9);
        let circle = std::f64::consts::PI * 0.1625f64.powi(2);
        assert!((p.area() - circle).abs() / circle < 0.01);
    }

    #[test]
    fn refuses_bad_shapes() {
        let v = |x, y| Vector2::new(x, y);
        let concave = [v(0., 0.), v(2., 0.), v(1., 0.5), v(2., 2.), v(0., 2.)];
        assert_eq!(Pan::new(&concave, 0.1), Err(PanError::NotConvex));
        assert_eq!(Pan::new(&[v(0., 0.), v(1., 1.), v(2., 2.)], 0.1), Err(PanError::Degenerate));
        assert_eq!(Pan::new(&[v(0., 0.), v(1., 0.), v(0., 1.)], -1.0), Err(PanError::Size("side height")));
        assert!(Pan::circle(f64::NAN, 0.1, 8).is_err());
        // clockwise input is accepted and re-wound
        assert!(Pan::new(&[v(0., 0.), v(0., 1.), v(1., 1.), v(1., 0.)], 0.1).is_ok());
    }

    #[test]
    fn side_crossing_from_inside_and_outside() {
        let v = |x, y| Vector2::new(x, y);
        let p = Pan::new(&[v(-1., -1.), v(1., -1.), v(1., 1.), v(-1., 1.)], 0.5).unwrap();
        let (s, n) = p.side_crossing(Vector3::new(0.0, 0.0, 0.2), Vector3::new(2.0, 0.0, 0.2)).unwrap();
        assert!((s - 0.5).abs() < 1e-12 && (n - v(1., 0.)).norm() < 1e-12);
        // from outside in
        let (s, n) = p.side_crossing(Vector3::new(-3.0, 0.0, 0.2), Vector3::new(0.0, 0.0, 0.2)).unwrap();
        assert!((s - 2.0 / 3.0).abs() < 1e-12 && (n - v(-1., 0.)).norm() < 1e-12);
        // above the rim: no wall
        assert!(p.side_crossing(Vector3::new(0.0, 0.0, 0.7), Vector3::new(2.0, 0.0, 0.7)).is_none());
    }

    #[test]
    fn force_is_gravity_minus_pan_acceleration_in_the_pan_frame() {
        let f = force_in_pan(&PanPose::default());
        assert!((f - Vector3::new(0.0, 0.0, -GRAVITY)).norm() < 1e-12);
        let tilted = PanPose::tilted(0.0, 20f64.to_radians());
        let f = force_in_pan(&tilted);
        // rolled about y by +20°: gravity has an x component in the pan frame
        assert!((f.x.abs() - GRAVITY * 20f64.to_radians().sin()).abs() < 1e-9);
        let falling = PanPose { acceleration: Vector3::new(0.0, 0.0, -2.0 * GRAVITY), ..PanPose::default() };
        assert!(force_in_pan(&falling).z > 0.0);
    }

    #[test]
    fn pitch_and_roll_convention() {
        for (p, r) in [(0.3, 0.0), (0.0, -0.4), (0.5, 0.7), (-1.2, 2.5)] {
            let up = pitch_roll(p, r).inverse_transform_vector(&Vector3::z());
            let (p2, r2) = pitch_roll_of(up);
            assert!((p - p2).abs() < 1e-12 && (r - r2).abs() < 1e-12, "({p}, {r}) → ({p2}, {r2})");
        }
        // tilting the remote's +y end up (positive pitch) shows +y in "up"
        let up = pitch_roll(0.2, 0.0).inverse_transform_vector(&Vector3::z());
        assert!(up.y > 0.0);
    }

    #[test]
    fn the_rotation_from_up_matches_pitch_then_roll() {
        for (p, r) in [(0.3, 0.0), (0.0, -0.4), (0.5, 0.7), (-1.2, 2.5), (0.0, 3.1)] {
            let q = pitch_roll(p, r);
            let up = q.inverse_transform_vector(&Vector3::z());
            assert!(pitch_roll_rotation(up).angle_to(&q) < 1e-9, "({p}, {r})");
        }
    }
}
