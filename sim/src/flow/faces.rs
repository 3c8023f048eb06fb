//! The faces of the flow's staggered grid: one between each pair of
//! neighbouring heightfield cells along x and along y, each knowing its
//! cells, its neighbours and the bed under it.

use nalgebra::{Matrix2, Vector2, Vector3};

use crate::heightfield::Heightfield;
use crate::pan::Pan;

/// No cell, or no face.
pub const NONE: u32 = u32::MAX;

/// What a face lets through.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum FaceKind {
    /// Between two cells over the bottom.
    Open,
    /// Between a cell over the bottom and one beyond a flat pan's wall: nothing passes.
    Wall,
    /// Between a cell in a wok and one beyond its lip: rice leaves, none comes in.
    Lip {
        /// The cell inside is the face's low side (the lip's outward direction is +axis).
        inside_low: bool,
        /// The sector of the lip the face belongs to (by angle).
        sector: u8,
    },
}

impl FaceKind {
    /// Whether rice can move through it.
    pub fn moves(self) -> bool {
        !matches!(self, Self::Wall)
    }
}

/// One face.
#[derive(Debug, Clone, PartialEq)]
pub struct Face {
    /// Its own index.
    pub index: u32,
    /// 0: between cells along x (the velocity is along x); 1: along y.
    pub axis: usize,
    /// The cell on its low side (`NONE` beyond the pan).
    pub lo: u32,
    /// The cell on its high side.
    pub hi: u32,
    /// What it lets through.
    pub kind: FaceKind,
    /// Its centre (pan frame, m).
    pub at: Vector2<f64>,
    /// The bed's height there (m).
    pub bed: f64,
    /// The bed's gradient there.
    pub bed_gradient: Vector2<f64>,
    /// The bed's Hessian there (1/m).
    pub hessian: Matrix2<f64>,
    /// `|∇b|²` there.
    pub s2: f64,
    /// `1 + |∇b|²`.
    pub one_s2: f64,
    /// `√(1 + |∇b|²)`.
    pub root: f64,
    /// The bed's unit normal there.
    pub normal: Vector3<f64>,
    /// The four faces of the other axis around it, for the velocity across it.
    pub cross: [u32; 4],
    /// The faces of its own axis before and after it along the axis.
    pub along: [u32; 2],
    /// The faces of its own axis beside it (−, + across the axis).
    pub side: [u32; 2],
    /// The cell behind the upwind cell that rice can come from, for rice
    /// moving toward `+axis` (behind `lo`) and toward `−axis` (behind `hi`).
    pub behind: [u32; 2],
}

impl Face {
    /// Sets the gradient of the plane the rice slides on here, and what
    /// follows from it (`s2`, `one_s2`, `root`, `normal`).
    pub fn set_gradient(&mut self, slope: Vector2<f64>) {
        let s2 = slope.norm_squared();
        let root = (1.0 + s2).sqrt();
        self.bed_gradient = slope;
        (self.s2, self.one_s2, self.root) = (s2, 1.0 + s2, root);
        self.normal = Vector3::new(-slope.x, -slope.y, 1.0) / root;
    }
}

/// The faces of `hf`'s cells in `pan` that touch a cell over the bottom,
/// and per cell its faces (−x, +x, −y, +y).
pub fn build(pan: &Pan, hf: &Heightfield) -> (Vec<Face>, Vec<[u32; 4]>) {
    let n = hf.n;
    let inside = |i: isize, j: isize| -> u32 {
        if i < 0 || j < 0 || i >= n as isize || j >= n as isize {
            return NONE;
        }
        let c = j as usize * n + i as usize;
        if hf.inside[c] { c as u32 } else { NONE }
    };
    let half = (n as f64 - 1.0) / 2.0;
    let wok = pan.bowl().is_some();
    // x-face (i, j) lies between cells (i − 1, j) and (i, j), i in 0..=n; y-face (i, j) likewise in j
    let mut id = [vec![NONE; (n + 1) * n], vec![NONE; (n + 1) * n]];
    let mut faces = Vec::new();
    let mut place = Vec::new();
    for axis in 0..2 {
        for a in 0..n {
            for b in 0..=n {
                // b runs along the axis, a across it
                let (i, j) = if axis == 0 { (b as isize, a as isize) } else { (a as isize, b as isize) };
                let (lo, hi) =
                    if axis == 0 { (inside(i - 1, j), inside(i, j)) } else { (inside(i, j - 1), inside(i, j)) };
                if lo == NONE && hi == NONE {
                    continue;
                }
                let mut at = Vector2::new(i as f64 - half, j as f64 - half) * hf.l;
                at[axis] -= 0.5 * hf.l;
                let kind = if lo != NONE && hi != NONE {
                    FaceKind::Open
                } else if wok {
                    let angle = at.y.atan2(at.x).rem_euclid(std::f64::consts::TAU);
                    let sector = ((angle / std::f64::consts::TAU * super::LIP_SECTORS as f64) as usize)
                        .min(super::LIP_SECTORS - 1) as u8;
                    FaceKind::Lip { inside_low: hi == NONE, sector }
                } else {
                    FaceKind::Wall
                };
                id[axis][a * (n + 1) + b] = faces.len() as u32;
                place.push((a as isize, b as isize));
                let mut face = Face {
                    index: faces.len() as u32,
                    axis,
                    lo,
                    hi,
                    kind,
                    at,
                    bed: pan.bed(at),
                    bed_gradient: Vector2::zeros(),
                    hessian: pan.bed_hessian(at),
                    s2: 0.0,
                    one_s2: 1.0,
                    root: 1.0,
                    normal: Vector3::z(),
                    cross: [NONE; 4],
                    along: [NONE; 2],
                    side: [NONE; 2],
                    behind: [NONE; 2],
                };
                face.set_gradient(pan.bed_gradient(at));
                faces.push(face);
            }
        }
    }
    let face_id = |axis: usize, a: isize, b: isize| -> u32 {
        if a < 0 || b < 0 || a >= n as isize || b > n as isize {
            NONE
        } else {
            id[axis][a as usize * (n + 1) + b as usize]
        }
    };
    for (f, &(a, b)) in faces.iter_mut().zip(&place) {
        let (axis, other) = (f.axis, 1 - f.axis);
        f.along = [face_id(axis, a, b - 1), face_id(axis, a, b + 1)];
        f.side = [face_id(axis, a - 1, b), face_id(axis, a + 1, b)];
        // the other axis's faces of its two cells (the cells at b − 1 and b along its axis)
        f.cross =
            [face_id(other, b - 1, a), face_id(other, b - 1, a + 1), face_id(other, b, a), face_id(other, b, a + 1)];
    }
    let walls: Vec<bool> = faces.iter().map(|f| f.kind == FaceKind::Wall).collect();
    for f in &mut faces {
        for c in f.cross.iter_mut().chain(f.along.iter_mut()).chain(f.side.iter_mut()) {
            if *c != NONE && walls[*c as usize] {
                *c = NONE;
            }
        }
    }
    let mut cell_faces = vec![[NONE; 4]; n * n];
    for (c, slot) in cell_faces.iter_mut().enumerate() {
        if !hf.inside[c] {
            continue;
        }
        let (i, j) = ((c % n) as isize, (c / n) as isize);
        *slot = [face_id(0, j, i), face_id(0, j, i + 1), face_id(1, i, j), face_id(1, i, j + 1)];
    }
    // the cell upstream of cell `c` along `axis` (behind it for rice moving
    // toward +axis when `forward`), if rice can come from there
    let upstream = |faces: &[Face], c: u32, axis: usize, forward: bool| -> u32 {
        if c == NONE {
            return NONE;
        }
        let f = cell_faces[c as usize][2 * axis + usize::from(!forward)];
        if f == NONE {
            return NONE;
        }
        let face = &faces[f as usize];
        let other = if forward { face.lo } else { face.hi };
        if face.kind.moves() { other } else { NONE }
    };
    let behind: Vec<[u32; 2]> =
        faces.iter().map(|f| [upstream(&faces, f.lo, f.axis, true), upstream(&faces, f.hi, f.axis, false)]).collect();
    for (f, b) in faces.iter_mut().zip(behind) {
        f.behind = b;
    }
    (faces, cell_faces)
}

/// Per cell, the neighbours its depth's slope is taken over: along x and
/// along y, the cell across its low and its high face where rice can pass
/// (`NONE` beside a wall or beyond the pan).
pub fn slope_neighbours(faces: &[Face], cell_faces: &[[u32; 4]]) -> Vec<[u32; 4]> {
    cell_faces
        .iter()
        .map(|f| {
            let side = |face: u32, low: bool| -> u32 {
                if face == NONE {
                    return NONE;
                }
                let fc = &faces[face as usize];
                if !fc.kind.moves() {
                    return NONE;
                }
                if low { fc.lo } else { fc.hi }
            };
            [side(f[0], true), side(f[1], false), side(f[2], true), side(f[3], false)]
        })
        .collect()
}
