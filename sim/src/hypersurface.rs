//! Deformation hypersurfaces of the upper region (3.6): the ellipsoid that
//! carries the upper rice, its collision with the pan (3.22–3.25), the
//! no-crossing rule over cell labels (3.26), and the convex prisms laid in
//! the conversion regions once its centre has left the field (3.27–3.36).

use nalgebra::{Matrix3, Vector2, Vector3};

use super::convex_hull;
use super::pan::Pan;
use super::probability_field::{FACES, ProbabilityField};

/// An ellipsoid in the field's frame (3.6.3): centre `O_e`, semi-axes
/// `a, b, c` along the unit columns `e_a, e_b, e_c` of `basis`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Ellipsoid {
    /// `O_e`, pan frame (m).
    pub centre: Vector3<f64>,
    /// `a, b, c` (m).
    pub axes: [f64; 3],
    /// Columns `e_a, e_b, e_c`.
    pub basis: Matrix3<f64>,
}

impl Ellipsoid {
    /// A sphere.
    pub fn sphere(centre: Vector3<f64>, r: f64) -> Self {
        Self { centre, axes: [r; 3], basis: Matrix3::identity() }
    }

    /// With every semi-axis at least `r_min` (3.37).
    pub fn at_least(mut self, r_min: f64) -> Self {
        self.axes = self.axes.map(|a| if a.is_finite() { a.max(r_min) } else { r_min });
        self
    }

    /// Whether `p` is inside.
    pub fn contains(&self, p: Vector3<f64>) -> bool {
        let d = p - self.centre;
        (0..3).map(|i| (d.dot(&self.basis.column(i)) / self.axes[i]).powi(2)).sum::<f64>() <= 1.0
    }

    /// Half the extent along each world axis of the field frame.
    pub fn half_extent(&self) -> Vector3<f64> {
        Vector3::from_fn(|r, _| (0..3).map(|i| (self.axes[i] * self.basis[(r, i)]).powi(2)).sum::<f64>().sqrt())
    }

    /// The six tips `O_e ± a e_a, ± b e_b, ± c e_c` (3.27–3.32).
    pub fn tips(&self) -> [Vector3<f64>; 6] {
        let t = |i: usize, s: f64| self.centre + self.basis.column(i).into_owned() * (s * self.axes[i]);
        [t(0, 1.0), t(0, -1.0), t(1, 1.0), t(1, -1.0), t(2, 1.0), t(2, -1.0)]
    }

    /// The field cells whose centres are inside and whose label passes the
    /// no-crossing rule `|s − s_o| ≤ 1` (3.26) against the centre's label.
    pub fn target_cells(&self, field: &ProbabilityField, pan: &Pan) -> Vec<usize> {
        let s_o = i16::from(field.label_at(pan, self.centre));
        let ext = self.half_extent();
        let lo = field.origin;
        let range = |a: usize| {
            let from = ((self.centre[a] - ext[a] - lo[a]) / field.l).ceil().max(0.0);
            let to = ((self.centre[a] + ext[a] - lo[a]) / field.l).floor().min(field.dims[a] as f64 - 1.0);
            (from as usize, to)
        };
        let (rx, ry, rz) = (range(0), range(1), range(2));
        if rx.1 < rx.0 as f64 || ry.1 < ry.0 as f64 || rz.1 < rz.0 as f64 {
            return Vec::new();
        }
        let passes = |i: usize, j: usize, k: usize| (i16::from(field.label_ijk(i, j, k)) - s_o).abs() <= 1;
        let form = self.quadratic_form();
        let mut out = Vec::new();
        for k in rz.0..=rz.1 as usize {
            for j in ry.0..=ry.1 as usize {
                let Some((from, to)) = self.row_span(&form, field, j, k, (rx.0, rx.1 as usize)) else { continue };
                for i in from..=to {
                    let c = field.index(i, j, k);
                    // the span's ends are tested exactly; between them every centre is inside
                    let inside = (i > from + 1 && i + 1 < to) || self.contains(field.centre(c));
                    if inside && passes(i, j, k) {
                        out.push(c);
                    }
                }
            }
        }
        out
    }

    /// `Q = B·diag(1/a², 1/b², 1/c²)·Bᵀ`: a point `p` is inside when
    /// `(p − O_e)ᵀ Q (p − O_e) ≤ 1`.
    fn quadratic_form(&self) -> Matrix3<f64> {
        let inv = Matrix3::from_diagonal(&Vector3::from(self.axes.map(|a| 1.0 / (a * a))));
        self.basis * inv * self.basis.transpose()
    }

    /// The cells `i` of row `(j, k)` within `range` whose centres may be
    /// inside: the solution of the quadratic along x, widened by one cell on
    /// each side so rounding cannot leave a cell out (the ends are then tested
    /// with [`Ellipsoid::contains`]).
    fn row_span(
        &self,
        q: &Matrix3<f64>,
        field: &ProbabilityField,
        j: usize,
        k: usize,
        range: (usize, usize),
    ) -> Option<(usize, usize)> {
        let dy = field.origin.y + j as f64 * field.l - self.centre.y;
        let dz = field.origin.z + k as f64 * field.l - self.centre.z;
        let b = q[(0, 1)] * dy + q[(0, 2)] * dz;
        let c = q[(1, 1)] * dy * dy + 2.0 * q[(1, 2)] * dy * dz + q[(2, 2)] * dz * dz - 1.0;
        let disc = b * b - q[(0, 0)] * c;
        if !(disc >= 0.0 && q[(0, 0)] > 0.0) {
            return None;
        }
        let root = disc.sqrt();
        let to_i = |dx: f64| (self.centre.x + dx - field.origin.x) / field.l;
        let lo = (to_i((-b - root) / q[(0, 0)]).ceil() - 1.0).max(range.0 as f64);
        let hi = (to_i((-b + root) / q[(0, 0)]).floor() + 1.0).min(range.1 as f64);
        (lo <= hi).then_some((lo as usize, hi as usize))
    }

    /// The shape matrix `Σ axis² e eᵀ`: `d` is inside when `dᵀ S⁻¹ d ≤ 1`,
    /// and a uniform ellipsoid's covariance is `S / 5`.
    pub fn shape(&self) -> Matrix3<f64> {
        let d = Matrix3::from_diagonal(&Vector3::from(self.axes.map(|a| a * a)));
        self.basis * d * self.basis.transpose()
    }

    /// The ellipsoid at `centre` with shape matrix `s` (symmetric, positive):
    /// its semi-axes and basis from the eigen-decomposition, the basis kept
    /// right-handed; `None` if `s` is not finite or does not converge.
    pub fn from_shape(centre: Vector3<f64>, s: &Matrix3<f64>) -> Option<Self> {
        if !s.iter().all(|v| v.is_finite()) {
            return None;
        }
        let eig = nalgebra::SymmetricEigen::try_new(*s, f64::EPSILON, 200)?;
        let mut basis = eig.eigenvectors;
        if basis.determinant() < 0.0 {
            basis.column_mut(2).neg_mut();
        }
        Some(Self { centre, axes: [0, 1, 2].map(|i| eig.eigenvalues[i].max(0.0).sqrt()), basis })
    }

    /// Rotates the basis by `r` (3.18–3.20: `R(−Δθ)` keeps its world attitude).
    pub fn rotate_basis(&mut self, r: &Matrix3<f64>) {
        self.basis = r * self.basis;
    }
}

/// An orthonormal basis with `e_a` along `a_dir` and `e_c` along `c_dir`
/// made orthogonal to it (`e_b = e_a × e_c`, as the thesis writes).
pub fn basis_from(a_dir: Vector3<f64>, c_dir: Vector3<f64>) -> Matrix3<f64> {
    let e_a = a_dir.try_normalize(1e-15).unwrap_or_else(Vector3::x);
    let mut e_c = c_dir - e_a * c_dir.dot(&e_a);
    if e_c.norm() < 1e-9 {
        e_c = any_perpendicular(e_a);
    }
    let e_c = e_c.normalize();
    let e_b = e_a.cross(&e_c);
    Matrix3::from_columns(&[e_a, e_b, e_c])
}

/// A unit vector perpendicular to `v`.
pub fn any_perpendicular(v: Vector3<f64>) -> Vector3<f64> {
    let other = if v.x.abs() < 0.9 { Vector3::x() } else { Vector3::y() };
    v.cross(&other).normalize()
}

/// What the collision rule did to the ellipsoid's step.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Contact {
    /// Surface normals hit (the velocity's component into each is removed).
    pub normals: [Option<Vector3<f64>>; 4],
}

impl Contact {
    /// `v` less its component into each surface hit (none bounces).
    pub fn stop(&self, mut v: Vector3<f64>) -> Vector3<f64> {
        for n in self.normals.iter().flatten() {
            let into = v.dot(n);
            if into < 0.0 {
                v -= n * into;
            }
        }
        v
    }
}

/// The three pan-collision cases (3.22–3.25) for the step `from → to`
/// (pan frame), repeated until the step crosses no pan surface (at most
/// eight rounds). Returns the corrected end point and the surfaces hit.
pub fn collide(pan: &Pan, from: Vector3<f64>, to: Vector3<f64>, gamma: f64) -> (Vector3<f64>, Contact) {
    let (mut a, mut b) = (from, to);
    let mut contact = Contact::default();
    if pan.bowl().is_some() {
        // a wok: one curved surface, its normal facing the side the step came from
        for round in 0..8 {
            let Some((s, facing)) = pan.bowl_crossing(a, b) else { break };
            let point = a + (b - a) * s;
            let rest = b - point;
            let slide = rest - facing * rest.dot(&facing);
            a = point + facing * gamma;
            b = a + slide;
            if round < 4 {
                contact.normals[round] = Some(facing);
            }
        }
        return (b, contact);
    }
    for round in 0..8 {
        let inside = a.z > 0.0 && pan.contains(a.xy());
        let bottom = bottom_crossing(pan, a, b);
        let side = pan.side_crossing(a, b);
        let hit = match (bottom, side) {
            (Some(s), Some((t, n))) if t < s => Some((t, Vector3::new(n.x, n.y, 0.0))),
            (Some(s), _) => Some((s, Vector3::z())),
            (None, Some((t, n))) => Some((t, Vector3::new(n.x, n.y, 0.0))),
            (None, None) => None,
        };
        let Some((s, normal)) = hit else { break };
        let point = a + (b - a) * s;
        // The surface's normal facing where the step came from.
        let facing = if normal.z != 0.0 {
            if inside || a.z > 0.0 { Vector3::z() } else { -Vector3::z() }
        } else if inside {
            -normal // (3.23): from inside, the wall's inward normal
        } else {
            normal // (3.25): from outside, its outward normal
        };
        // the rest of the step, slid along the surface (e in 3.23)
        let rest = b - point;
        let slide = rest - facing * rest.dot(&facing);
        a = point + facing * gamma; // (3.24)
        b = a + slide;
        if round < 4 {
            contact.normals[round] = Some(facing);
        }
    }
    (b, contact)
}

/// Where `a → b` crosses the bottom polygon (z = 0 over the bottom).
fn bottom_crossing(pan: &Pan, a: Vector3<f64>, b: Vector3<f64>) -> Option<f64> {
    if (a.z > 0.0) == (b.z > 0.0) || a.z == b.z {
        return None;
    }
    let s = a.z / (a.z - b.z);
    let p = a + (b - a) * s;
    (s > 1e-12 && pan.contains(p.xy())).then_some(s)
}

/// A convex prism hypersurface (3.6.10): a polygon on one face of the field,
/// one cell deep (`h_p = l`), i.e. a set of that face's conversion cells.
#[derive(Debug, Clone, PartialEq)]
pub struct Prism {
    /// Which face (index into [`FACES`]).
    pub face: usize,
    /// The base polygon in the face's two other coordinates (m).
    pub polygon: Vec<Vector2<f64>>,
    /// `O_p` (3.33): the mean of the polygon's vertices, pan frame.
    pub centre: Vector3<f64>,
    /// The conversion cells it covers.
    pub cells: Vec<usize>,
}

/// The face plane's coordinate along `axis` (the field's outer boundary).
fn face_plane(field: &ProbabilityField, face: usize) -> (usize, f64, Vector3<f64>) {
    let (axis, high) = FACES[face];
    let lo = field.origin[axis] - field.l / 2.0;
    let hi = lo + field.dims[axis] as f64 * field.l;
    let mut inward = Vector3::zeros();
    inward[axis] = if high { -1.0 } else { 1.0 };
    (axis, if high { hi } else { lo }, inward)
}

/// The prisms for an ellipsoid whose centre left the field moving along
/// `dir` (3.6.11): one per face with `n_Bj · e' < 0`, from the six tips
/// projected along `e'` onto the face plane and their 2D convex hull.
pub fn prisms_for(field: &ProbabilityField, ell: &Ellipsoid, dir: Vector3<f64>) -> Vec<Prism> {
    let Some(e) = dir.try_normalize(1e-15) else { return Vec::new() };
    let mut out = Vec::new();
    for face in 0..FACES.len() {
        let (axis, plane, inward) = face_plane(field, face);
        if inward.dot(&e) >= 0.0 {
            continue;
        }
        let (u, v) = ((axis + 1) % 3, (axis + 2) % 3);
        let pts: Vec<Vector2<f64>> = ell
            .tips()
            .iter()
            .map(|t| {
                let s = (plane - t[axis]) / e[axis];
                let p = t + e * s;
                Vector2::new(p[u], p[v])
            })
            .collect();
        let hull = convex_hull::graham_scan(&pts);
        let cells = cells_under(field, face, &hull);
        if cells.is_empty() {
            continue;
        }
        let mean = hull.iter().sum::<Vector2<f64>>() / hull.len().max(1) as f64;
        let mut centre = Vector3::zeros();
        centre[axis] = plane;
        centre[u] = mean.x;
        centre[v] = mean.y;
        out.push(Prism { face, polygon: hull, centre, cells });
    }
    out
}

/// The face's conversion cells whose centre lies in the polygon or within
/// half a cell of it (so a degenerate hull still covers the cells it passes).
fn cells_under(field: &ProbabilityField, face: usize, hull: &[Vector2<f64>]) -> Vec<usize> {
    let (axis, high) = FACES[face];
    let (u, v) = ((axis + 1) % 3, (axis + 2) % 3);
    let layer = if high { field.dims[axis] - 1 } else { 0 };
    let mut out = Vec::new();
    for b in 0..field.dims[v] {
        for a in 0..field.dims[u] {
            let mut ijk = [0; 3];
            ijk[axis] = layer;
            ijk[u] = a;
            ijk[v] = b;
            let c = field.index(ijk[0], ijk[1], ijk[2]);
            if field.region_of(c) != Some(face) {
                continue;
            }
            let m = field.centre(c);
            let p = Vector2::new(m[u], m[v]);
            if convex_hull::contains(hull, p) || distance_to_polygon(hull, p) <= field.l / 2.0 {
                out.push(c);
            }
        }
    }
    out
}

/// Distance from `p` to the boundary of a polygon (or point, or segment).
pub fn distance_to_polygon(poly: &[Vector2<f64>], p: Vector2<f64>) -> f64 {
    match poly.len() {
        0 => f64::INFINITY,
        1 => (poly[0] - p).norm(),
        n => (0..n)
            .map(|i| {
                let (a, b) = (poly[i], poly[(i + 1) % n]);
                let ab = b - a;
                let t = ((p - a).dot(&ab) / ab.norm_squared().max(1e-300)).clamp(0.0, 1.0);
                (a + ab * t - p).norm()
            })
            .fold(f64::INFINITY, f64::min),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::heightfield::Heightfield;

    fn setup() -> (Pan, ProbabilityField) {
        let pan = Pan::thesis();
        let hf = Heightfield::new(&pan, 21);
        let f = ProbabilityField::new(&pan, &hf, 23);
        (pan, f)
    }

    #[test]
    fn ellipsoid_membership_and_extent() {
        let e = Ellipsoid { centre: Vector3::zeros(), axes: [2.0, 1.0, 0.5], basis: Matrix3::identity() };
        assert!(e.contains(Vector3::new(1.9, 0.0, 0.0)) && !e.contains(Vector3::new(0.0, 1.1, 0.0)));
        assert!((e.half_extent() - Vector3::new(2.0, 1.0, 0.5)).norm() < 1e-12);
        let tilted = Ellipsoid { basis: basis_from(Vector3::new(1.0, 1.0, 0.0), Vector3::z()), ..e };
        let h = tilted.half_extent();
        // e_a = (1,1,0)/√2 (a = 2), e_b = e_a × z = (1,−1,0)/√2 (b = 1): √(2 + ½) along x and y
        assert!((h.x - 2.5f64.sqrt()).abs() < 1e-12 && (h.y - 2.5f64.sqrt()).abs() < 1e-12);
        assert!((h.z - 0.5).abs() < 1e-12);
    }

    #[test]
    fn a_sphere_of_r_min_always_holds_a_cell_centre() {
        let (pan, f) = setup();
        let r_min = 3f64.sqrt() / 2.0 * f.l;
        for k in 0..50 {
            let t = k as f64 * 0.37;
            let c = Vector3::new(0.05 * t.sin(), 0.04 * (2.0 * t).cos(), 0.03 + 0.01 * t.cos());
            assert!(!Ellipsoid::sphere(c, r_min * 1.0001).target_cells(&f, &pan).is_empty(), "at {c:?}");
        }
    }

    #[test]
    fn labels_forbid_adding_across_the_wall() {
        let (pan, f) = setup();
        // inside the pan, low: a big sphere reaches outside the wall and below the bottom
        let e = Ellipsoid::sphere(Vector3::new(0.15, 0.0, 0.02), 0.06);
        let cells = e.target_cells(&f, &pan);
        assert!(!cells.is_empty());
        assert!(cells.iter().all(|&c| f.label(c) <= 1), "only inside (0) and above-rim (1) cells");
    }

    #[test]
    fn collision_with_the_bottom_puts_the_centre_above_it() {
        let pan = Pan::thesis();
        let (p, c) = collide(&pan, Vector3::new(0.0, 0.0, 0.02), Vector3::new(0.01, 0.0, -0.03), 0.004);
        // (3.22): I_B + γ n_bottom, then the rest of the step slides along the bottom
        assert!((p.z - 0.004).abs() < 1e-12, "{p:?}");
        assert!((p.x - 0.01).abs() < 1e-12);
        assert_eq!(c.normals[0], Some(Vector3::z()));
    }

    #[test]
    fn collision_with_the_side_from_inside_and_outside() {
        let v = |x, y| Vector2::new(x, y);
        let pan = Pan::new(&[v(-0.15, -0.15), v(0.15, -0.15), v(0.15, 0.15), v(-0.15, 0.15)], 0.06).unwrap();
        let from = Vector3::new(0.0, 0.0, 0.03);
        let to = Vector3::new(0.3, 0.0, 0.03);
        let (p, c) = collide(&pan, from, to, 0.004);
        assert!(pan.contains(p.xy()), "stays inside: {p:?}");
        assert!(c.normals[0].unwrap().x < 0.0, "inward normal");
        let (q, c) = collide(&pan, Vector3::new(0.4, 0.0, 0.03), Vector3::new(0.0, 0.0, 0.03), 0.004);
        assert!(!pan.contains(q.xy()), "stays outside: {q:?}");
        assert!(c.normals[0].unwrap().x > 0.0, "outward normal");
        // above the rim nothing is hit
        let (r, c) = collide(&pan, Vector3::new(0.0, 0.0, 0.1), Vector3::new(0.4, 0.0, 0.1), 0.004);
        assert_eq!((r, c), (Vector3::new(0.4, 0.0, 0.1), Contact::default()));
    }

    #[test]
    fn prisms_are_made_on_the_faces_the_motion_points_through() {
        let (_, f) = setup();
        let e = Ellipsoid::sphere(Vector3::new(0.25, 0.0, 0.1), 0.05);
        let prisms = prisms_for(&f, &e, Vector3::new(1.0, 0.0, 0.0));
        assert_eq!(prisms.len(), 1);
        assert_eq!(prisms[0].face, 1); // +x face
        // the tips project along +x to a diamond of half-width 5 cm: about 7×7 cells, cut to the diamond
        let n = prisms[0].cells.len();
        assert!((15..=60).contains(&n), "{n} cells");
        assert!(prisms[0].cells.iter().all(|&c| f.region_of(c) == Some(1)));
        // moving out and down: the +x face, and the bottom face where the
        // projected tips still land inside the field
        let low = Ellipsoid::sphere(Vector3::new(0.16, 0.0, 0.1), 0.05);
        let down = prisms_for(&f, &low, Vector3::new(0.3, 0.0, -1.0));
        assert_eq!(down.iter().map(|p| p.face).collect::<Vec<_>>(), vec![1, 4]);
        // a face whose projection misses the field gets none
        let far = prisms_for(&f, &e, Vector3::new(1.0, 0.0, -1.0));
        assert_eq!(far.iter().map(|p| p.face).collect::<Vec<_>>(), vec![1]);
    }

    #[test]
    fn distance_to_degenerate_polygons() {
        let v = |x, y| Vector2::new(x, y);
        assert_eq!(distance_to_polygon(&[v(0., 0.)], v(3., 4.)), 5.0);
        assert_eq!(distance_to_polygon(&[v(0., 0.), v(2., 0.)], v(1., 1.)), 1.0);
    }
}
