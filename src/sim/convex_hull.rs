//! 2D convex hulls (Graham scan, as the thesis uses in 3.6.11 and 3.7.1)
//! and polygon area/centroid.

use nalgebra::Vector2;

/// The convex hull of `points`, counter-clockwise, without collinear points.
/// Fewer than three distinct points give what there is (0, 1 or 2 points).
pub fn graham_scan(points: &[Vector2<f64>]) -> Vec<Vector2<f64>> {
    let finite: Vec<Vector2<f64>> = points.iter().copied().filter(|p| p.x.is_finite() && p.y.is_finite()).collect();
    let Some(&pivot) = finite.iter().min_by(|a, b| a.y.total_cmp(&b.y).then(a.x.total_cmp(&b.x))) else {
        return Vec::new();
    };
    let mut rest: Vec<Vector2<f64>> = finite.into_iter().filter(|p| (p - pivot).norm_squared() > 0.0).collect();
    // By angle about the pivot (all points lie at angles 0..=π from it), then
    // by distance. A cross-product comparator is not a total order once
    // nearly collinear points round differently, which sorting must not meet.
    let key = |p: &Vector2<f64>| {
        let d = p - pivot;
        (d.y.atan2(d.x), d.norm_squared())
    };
    rest.sort_by(|a, b| {
        let (ka, kb) = (key(a), key(b));
        ka.0.total_cmp(&kb.0).then(ka.1.total_cmp(&kb.1))
    });
    rest.dedup_by(|a, b| (*a - *b).norm_squared() == 0.0);
    let mut hull = vec![pivot];
    for p in rest {
        while hull.len() >= 2 && cross(hull[hull.len() - 2], hull[hull.len() - 1], p) <= 0.0 {
            hull.pop();
        }
        hull.push(p);
    }
    hull
}

/// z of (b − a) × (c − a): > 0 for a left turn.
pub fn cross(a: Vector2<f64>, b: Vector2<f64>, c: Vector2<f64>) -> f64 {
    (b.x - a.x) * (c.y - a.y) - (b.y - a.y) * (c.x - a.x)
}

/// Signed area (positive counter-clockwise) of a polygon.
pub fn area(poly: &[Vector2<f64>]) -> f64 {
    let n = poly.len();
    (0..n).map(|i| poly[i].x * poly[(i + 1) % n].y - poly[(i + 1) % n].x * poly[i].y).sum::<f64>() / 2.0
}

/// The area centroid of a polygon (the vertex mean when its area is zero).
pub fn centroid(poly: &[Vector2<f64>]) -> Vector2<f64> {
    let a = area(poly);
    let n = poly.len();
    if n == 0 {
        return Vector2::zeros();
    }
    if a.abs() < 1e-18 {
        return poly.iter().sum::<Vector2<f64>>() / n as f64;
    }
    let mut c = Vector2::zeros();
    for i in 0..n {
        let (p, q) = (poly[i], poly[(i + 1) % n]);
        c += (p + q) * (p.x * q.y - q.x * p.y);
    }
    c / (6.0 * a)
}

/// Whether `p` is inside (or on) a counter-clockwise convex polygon.
pub fn contains(poly: &[Vector2<f64>], p: Vector2<f64>) -> bool {
    let n = poly.len();
    n >= 3 && (0..n).all(|i| cross(poly[i], poly[(i + 1) % n], p) >= -1e-12)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn v(x: f64, y: f64) -> Vector2<f64> {
        Vector2::new(x, y)
    }

    #[test]
    fn hull_of_a_square_with_inner_and_collinear_points() {
        let pts = [v(0., 0.), v(1., 0.), v(1., 1.), v(0., 1.), v(0.5, 0.5), v(0.5, 0.), v(1., 1.)];
        let h = graham_scan(&pts);
        assert_eq!(h, vec![v(0., 0.), v(1., 0.), v(1., 1.), v(0., 1.)]);
        assert_eq!(area(&h), 1.0);
        assert_eq!(centroid(&h), v(0.5, 0.5));
        assert!(contains(&h, v(0.2, 0.9)) && !contains(&h, v(1.1, 0.5)));
    }

    #[test]
    fn degenerate_inputs() {
        assert!(graham_scan(&[]).is_empty());
        assert_eq!(graham_scan(&[v(1., 1.), v(1., 1.)]), vec![v(1., 1.)]);
        assert_eq!(graham_scan(&[v(0., 0.), v(1., 1.), v(2., 2.)]).len(), 2);
        assert_eq!(graham_scan(&[v(f64::NAN, 0.), v(0., 0.)]), vec![v(0., 0.)]);
    }

    proptest::proptest! {
        #[test]
        fn hulls_of_grid_points_are_convex_and_hold_every_point(
            pts in proptest::collection::vec((-12i32..12, -12i32..12), 0..60),
            l in 0.001f64..0.1,
        ) {
            let pts: Vec<Vector2<f64>> = pts.iter().map(|&(x, y)| v(f64::from(x) * l, f64::from(y) * l)).collect();
            let h = graham_scan(&pts);
            if h.len() >= 3 {
                for i in 0..h.len() {
                    proptest::prop_assert!(cross(h[i], h[(i + 1) % h.len()], h[(i + 2) % h.len()]) > 0.0);
                }
                for p in &pts {
                    // inside, or on an edge within rounding
                    proptest::prop_assert!(contains(&h, *p)
                        || (0..h.len()).any(|i| cross(h[i], h[(i + 1) % h.len()], *p).abs() < 1e-9));
                }
            }
        }
    }

    #[test]
    fn triangle_area_and_centroid_by_hand() {
        let t = [v(0., 0.), v(3., 0.), v(0., 3.)];
        assert_eq!(area(&t), 4.5);
        assert!((centroid(&t) - v(1., 1.)).norm() < 1e-12);
    }
}
