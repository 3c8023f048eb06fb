//! The procedural rice texture the inner rice's surface slides (3.1–3.5):
//! a tile of cooked grains — short, rounded, slightly translucent ellipses
//! at random positions and angles — that wraps at its edges, so it repeats
//! without seams. Pure: the same seed gives the same pixels.

use rand::{Rng, SeedableRng};

/// The tile's side in the pan (m): 4 cm, eight grains across.
pub const TILE: f64 = 0.04;

/// A grain's half length and half width, as fractions of the tile.
const HALF_LENGTH: f64 = 0.0026 / TILE;
const HALF_WIDTH: f64 = 0.0012 / TILE;

/// Grains per tile: enough to cover it twice over, as a bed of rice is.
const GRAINS: usize = 260;

/// `size × size` RGBA pixels of rice, rows from the top.
pub fn rice_tile(size: usize, seed: u64) -> Vec<[u8; 4]> {
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(seed);
    // the gaps between grains: shadowed, a little darker and warmer
    let mut shade = vec![0.55f64; size * size];
    for _ in 0..GRAINS {
        let (cx, cy) = (rng.random::<f64>(), rng.random::<f64>());
        let angle = rng.random::<f64>() * std::f64::consts::PI;
        let brightness = 0.85 + 0.15 * rng.random::<f64>();
        draw_grain(&mut shade, size, (cx, cy), angle, brightness);
    }
    shade
        .iter()
        .map(|&s| {
            let c = |base: f64| (base * s).round().clamp(0.0, 255.0) as u8;
            [c(250.0), c(240.0), c(215.0), 255]
        })
        .collect()
}

/// One grain: an ellipse, brightest along its middle, wrapped at the edges.
fn draw_grain(shade: &mut [f64], size: usize, centre: (f64, f64), angle: f64, brightness: f64) {
    let (sin, cos) = angle.sin_cos();
    let reach = (HALF_LENGTH * size as f64).ceil() as i64 + 1;
    let (px, py) = ((centre.0 * size as f64) as i64, (centre.1 * size as f64) as i64);
    for dy in -reach..=reach {
        for dx in -reach..=reach {
            let (x, y) = (dx as f64 / size as f64, dy as f64 / size as f64);
            let along = (x * cos + y * sin) / HALF_LENGTH;
            let across = (-x * sin + y * cos) / HALF_WIDTH;
            let r2 = along * along + across * across;
            if r2 >= 1.0 {
                continue;
            }
            // a rounded top lit from above: bright centre, darker rim
            let value = brightness * (0.78 + 0.22 * (1.0 - r2).sqrt());
            let (ix, iy) = ((px + dx).rem_euclid(size as i64), (py + dy).rem_euclid(size as i64));
            shade[iy as usize * size + ix as usize] = value;
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_tile_is_mostly_grains_and_repeatable() {
        let a = rice_tile(128, 3);
        assert_eq!(a, rice_tile(128, 3));
        let bright = a.iter().filter(|p| p[0] > 180).count() as f64 / a.len() as f64;
        assert!(bright > 0.6 && bright < 0.99, "grain cover {bright}");
    }
}
