//! nalgebra's types into three-d's.

use three_d::Mat4;

/// Converts a rotation matrix.
pub fn mat4(r: &nalgebra::Matrix3<f64>) -> Mat4 {
    let c = |j: usize| three_d::Vec4::new(r[(0, j)] as f32, r[(1, j)] as f32, r[(2, j)] as f32, 0.0);
    Mat4::from_cols(c(0), c(1), c(2), three_d::Vec4::new(0.0, 0.0, 0.0, 1.0))
}
