//! The scene: a table, the pan (bottom, side wall, handle) at the fused pose,
//! the inner rice as a surface over the drawn heights (2.14–2.16) with the
//! sliding rice texture (3.1–3.5), the upper rice as grains per field cell
//! scaled in steps with its drawn volume (3.3.3), outer rice as clumps of
//! grains within each particle's radius (3.4) — all grains one instanced
//! mesh — and the debug layers.
//!
//! [`Drawing`] lives as long as its OpenGL context: materials, the texture
//! and the static meshes are made once; [`Drawing::update`] rebuilds only
//! what a snapshot changes.

use nalgebra::{Point3, Vector2, Vector3};
use rand::{Rng, SeedableRng};
use three_d::{
    AmbientLight, Camera, ClearState, Context, CpuMaterial, CpuMesh, CpuTexture, DirectionalLight, Gm, Indices,
    InstancedMesh, Instances, Mat4, Mesh, PhysicalMaterial, Positions, RenderTarget, Srgba, TextureData, Vec2, Vec3,
    Viewport, Wrapping, degrees, vec2, vec3,
};

use super::convert::mat4;
use super::layers::{self, Layers};
use super::texture::{TILE, rice_tile};
use crate::sim::Snapshot;
use crate::sim::particles::GRAIN_VOLUME;
use crate::sim::probability_field::ProbabilityField;
use crate::sim::table::PATCH;

/// Half the table top's side (m): rice landing beyond it is on the floor,
/// out of view.
const TABLE_HALF: f32 = 0.6;

const RICE: Srgba = Srgba { r: 240, g: 226, b: 190, a: 255 };

/// A grain's length (m).
const GRAIN: f64 = 0.004;

fn v(p: Vector3<f64>) -> Vec3 {
    vec3(p.x as f32, p.y as f32, p.z as f32)
}

/// The camera the offscreen frames use (and the window starts from).
pub fn default_camera(width: u32, height: u32) -> Camera {
    Camera::new_perspective(
        Viewport::new_at_origo(width, height),
        vec3(0.0, -0.55, 0.45),
        vec3(0.0, 0.0, 0.05),
        vec3(0.0, 0.0, 1.0),
        degrees(45.0),
        0.01,
        10.0,
    )
}

/// A piece of the pan with its transformation in the pan's frame.
struct Part {
    object: Gm<Mesh, PhysicalMaterial>,
    local: Mat4,
}

/// Everything drawn, kept between frames.
pub struct Drawing {
    context: Context,
    table: Gm<Mesh, PhysicalMaterial>,
    pan: Vec<Part>,
    /// The outline the pan's meshes were built for.
    pan_shape: ((Vec<Vector2<f64>>, f64), Option<f64>),
    rice: PhysicalMaterial,
    textured_rice: PhysicalMaterial,
    plain: PhysicalMaterial,
    glass: PhysicalMaterial,
    grain_mesh: CpuMesh,
    surface: Option<Gm<Mesh, PhysicalMaterial>>,
    grains: Option<Gm<InstancedMesh, PhysicalMaterial>>,
    opaque_layers: Option<Gm<InstancedMesh, PhysicalMaterial>>,
    glass_layers: Option<Gm<InstancedMesh, PhysicalMaterial>>,
    ellipsoid: Option<Gm<Mesh, PhysicalMaterial>>,
    lights: (DirectionalLight, AmbientLight),
    grain_count: usize,
}

fn material(context: &Context, color: Srgba, metallic: f32, roughness: f32) -> PhysicalMaterial {
    PhysicalMaterial::new_opaque(context, &CpuMaterial { albedo: color, metallic, roughness, ..Default::default() })
}

fn rice_texture() -> CpuTexture {
    let size = 256;
    CpuTexture {
        data: TextureData::RgbaU8(rice_tile(size, 11)),
        width: size as u32,
        height: size as u32,
        wrap_s: Wrapping::Repeat,
        wrap_t: Wrapping::Repeat,
        ..Default::default()
    }
}

impl Drawing {
    /// Materials, texture and static meshes on `context`.
    pub fn new(context: &Context) -> Self {
        let table =
            Gm::new(Mesh::new(context, &CpuMesh::square()), material(context, Srgba::new(120, 90, 70, 255), 0.0, 0.8));
        let textured_rice = PhysicalMaterial::new_opaque(
            context,
            &CpuMaterial { albedo_texture: Some(rice_texture()), roughness: 0.9, metallic: 0.0, ..Default::default() },
        );
        let mut grain_mesh = CpuMesh::sphere(3);
        grain_mesh.transform(Mat4::from_nonuniform_scale(1.0, 0.55, 0.55)).ok();
        let glass = PhysicalMaterial::new_transparent(
            context,
            &CpuMaterial { albedo: Srgba::new(255, 255, 255, 90), roughness: 0.8, ..Default::default() },
        );
        Self {
            context: context.clone(),
            table,
            pan: Vec::new(),
            pan_shape: ((Vec::new(), 0.0), None),
            rice: material(context, RICE, 0.0, 0.9),
            textured_rice,
            plain: material(context, Srgba::WHITE, 0.0, 0.7),
            glass,
            grain_mesh,
            surface: None,
            grains: None,
            opaque_layers: None,
            glass_layers: None,
            ellipsoid: None,
            lights: (
                DirectionalLight::new(context, 2.5, Srgba::WHITE, vec3(-0.4, 0.5, -1.0)),
                AmbientLight::new(context, 0.45, Srgba::WHITE),
            ),
            grain_count: 0,
        }
    }

    /// Grains drawn in the last update.
    pub fn grain_count(&self) -> usize {
        self.grain_count
    }

    /// Follows a snapshot (and the field, for the debug layers).
    pub fn update(&mut self, s: &Snapshot, field: Option<&ProbabilityField>, shown: Layers) {
        let rotation = s.pose.rotation.to_rotation_matrix().into_inner();
        let origin = s.pose.position;
        let to_world = |p: Vector3<f64>| rotation * p + origin;
        let pose = Mat4::from_translation(v(origin)) * mat4(&rotation);
        if self.pan_shape.0 != s.pan || self.pan_shape.1 != s.bowl {
            self.pan_shape = (s.pan.clone(), s.bowl);
            self.pan = self.pan_parts();
        }
        for p in &mut self.pan {
            p.object.set_transformation(pose * p.local);
        }
        self.table.set_transformation(
            Mat4::from_translation(vec3(0.0, 0.0, s.table.0 as f32)) * Mat4::from_scale(TABLE_HALF),
        );
        self.surface = rice_surface(s).map(|mesh| {
            let textured = s.texture_offsets.is_some();
            let m = if textured { self.textured_rice.clone() } else { self.rice.clone() };
            let mut g = Gm::new(Mesh::new(&self.context, &mesh), m);
            g.set_transformation(pose);
            g
        });
        let instances = grains(s, &to_world);
        self.grain_count = instances.as_ref().map_or(0, |i| i.transformations.len());
        self.grains =
            instances.map(|i| Gm::new(InstancedMesh::new(&self.context, &i, &self.grain_mesh), self.rice.clone()));
        let set = layers::build(s, field, shown, &to_world, &rotation);
        let cube = CpuMesh::cube();
        self.opaque_layers =
            set.cubes.map(|i| Gm::new(InstancedMesh::new(&self.context, &i, &cube), self.plain.clone()));
        self.glass_layers =
            set.glass.map(|i| Gm::new(InstancedMesh::new(&self.context, &i, &cube), self.glass.clone()));
        self.ellipsoid = set.ellipsoid.map(|m| {
            let mut g = Gm::new(Mesh::new(&self.context, &CpuMesh::sphere(24)), self.glass.clone());
            g.set_transformation(m);
            g
        });
    }

    /// The bottom, the side wall and the handle for the pan's outline.
    fn pan_parts(&self) -> Vec<Part> {
        let ((outline, height), bowl) = &self.pan_shape;
        let c = &self.context;
        let steel = |colour| material(c, colour, 0.6, 0.4);
        let (bottom, wall) = match bowl {
            Some(radius) => wok_meshes(outline, *radius),
            None => pan_meshes(outline, *height),
        };
        let near = outline.iter().map(|p| p.y).fold(0.0, f64::min) as f32;
        let handle =
            Mat4::from_translation(vec3(0.0, near - 0.12, 0.05)) * Mat4::from_nonuniform_scale(0.015, 0.12, 0.012);
        // a wok's bowl faces the lights more than a flat bottom: carbon steel, less mirror-like
        let inside = if bowl.is_some() {
            material(c, Srgba::new(96, 90, 86, 255), 0.25, 0.6)
        } else {
            steel(Srgba::new(70, 72, 78, 255))
        };
        vec![
            Part { object: Gm::new(Mesh::new(c, &bottom), inside), local: Mat4::from_scale(1.0) },
            Part {
                object: Gm::new(Mesh::new(c, &wall), steel(Srgba::new(90, 92, 98, 255))),
                local: Mat4::from_scale(1.0),
            },
            Part {
                object: Gm::new(Mesh::new(c, &CpuMesh::cube()), material(c, Srgba::new(40, 30, 25, 255), 0.0, 0.9)),
                local: handle,
            },
        ]
    }

    /// Draws into a render target with a camera.
    pub fn draw(&self, target: &RenderTarget<'_>, camera: &Camera) {
        let lights: [&dyn three_d::Light; 2] = [&self.lights.0, &self.lights.1];
        target.clear(ClearState::color_and_depth(0.82, 0.86, 0.9, 1.0, 1.0));
        target.render(camera, &self.table, &lights);
        for p in &self.pan {
            target.render(camera, &p.object, &lights);
        }
        if let Some(o) = &self.surface {
            target.render(camera, o, &lights);
        }
        for g in [&self.grains, &self.opaque_layers].into_iter().flatten() {
            target.render(camera, g, &lights);
        }
        // translucent last, so what is behind shows through
        if let Some(g) = &self.glass_layers {
            target.render(camera, g, &lights);
        }
        if let Some(e) = &self.ellipsoid {
            target.render(camera, e, &lights);
        }
    }
}

/// The pan's bottom (a fan over the polygon) and side wall (a quad per
/// edge, normals pointing away from the centre so it shades round).
fn pan_meshes(outline: &[Vector2<f64>], height: f64) -> (CpuMesh, CpuMesh) {
    let n = outline.len() as u32;
    let p = |v: &Vector2<f64>, z: f64| vec3(v.x as f32, v.y as f32, z as f32);
    let mut bottom_positions = vec![vec3(0.0, 0.0, 0.0)];
    bottom_positions.extend(outline.iter().map(|v| p(v, 0.0)));
    let bottom_indices = (0..n).flat_map(|i| [0, 1 + i, 1 + (i + 1) % n]).collect();
    let bottom = CpuMesh {
        normals: Some(vec![vec3(0.0, 0.0, 1.0); bottom_positions.len()]),
        positions: Positions::F32(bottom_positions),
        indices: Indices::U32(bottom_indices),
        ..Default::default()
    };
    let (mut positions, mut normals, mut indices) = (Vec::new(), Vec::new(), Vec::new());
    for i in 0..outline.len() {
        let (a, b) = (&outline[i], &outline[(i + 1) % outline.len()]);
        let base = positions.len() as u32;
        positions.extend([p(a, 0.0), p(b, 0.0), p(b, height), p(a, height)]);
        for v in [a, b, b, a] {
            let out = v.try_normalize(1e-12).unwrap_or_default();
            normals.push(vec3(out.x as f32, out.y as f32, 0.0));
        }
        indices.extend([base, base + 1, base + 2, base, base + 2, base + 3]);
    }
    let wall = CpuMesh {
        positions: Positions::F32(positions),
        normals: Some(normals),
        indices: Indices::U32(indices),
        ..Default::default()
    };
    (bottom, wall)
}

/// A wok: its bowl (rings of the sphere of `radius` out to the lip
/// `outline`, normals toward the sphere's centre) and a narrow lip band.
fn wok_meshes(outline: &[Vector2<f64>], radius: f64) -> (CpuMesh, CpuMesh) {
    const RINGS: usize = 16;
    let sectors = outline.len();
    let bed = |r2: f64| radius - (radius * radius - r2.min(radius * radius)).sqrt();
    let (mut positions, mut normals, mut indices) = (vec![vec3(0.0, 0.0, 0.0)], vec![vec3(0.0, 0.0, 1.0)], Vec::new());
    for k in 1..=RINGS {
        let f = k as f64 / RINGS as f64;
        for v in outline {
            let p = v * f;
            let z = bed(p.norm_squared());
            positions.push(vec3(p.x as f32, p.y as f32, z as f32));
            let n = (Vector3::new(0.0, 0.0, radius) - Vector3::new(p.x, p.y, z)).normalize();
            normals.push(vec3(n.x as f32, n.y as f32, n.z as f32));
        }
    }
    let at = |ring: usize, i: usize| (1 + (ring - 1) * sectors + i % sectors) as u32;
    for i in 0..sectors {
        indices.extend([0, at(1, i), at(1, i + 1)]);
        for ring in 1..RINGS {
            let (a, b, c, d) = (at(ring, i), at(ring, i + 1), at(ring + 1, i + 1), at(ring + 1, i));
            indices.extend([a, b, c, a, c, d]);
        }
    }
    let bowl = CpuMesh {
        positions: Positions::F32(positions),
        normals: Some(normals),
        indices: Indices::U32(indices),
        ..Default::default()
    };
    // the lip: a band a centimetre wide, turned outward
    let (mut positions, mut normals, mut indices) = (Vec::new(), Vec::new(), Vec::new());
    for i in 0..sectors {
        let (a, b) = (&outline[i], &outline[(i + 1) % sectors]);
        let z = bed(a.norm_squared()) as f32;
        let out = |v: &Vector2<f64>| v * (1.0 + 0.01 / v.norm().max(1e-9));
        let base = positions.len() as u32;
        let p = |v: Vector2<f64>| vec3(v.x as f32, v.y as f32, z);
        positions.extend([p(*a), p(*b), p(out(b)), p(out(a))]);
        normals.extend([vec3(0.0, 0.0, 1.0); 4]);
        indices.extend([base, base + 1, base + 2, base, base + 2, base + 3]);
    }
    let lip = CpuMesh {
        positions: Positions::F32(positions),
        normals: Some(normals),
        indices: Indices::U32(indices),
        ..Default::default()
    };
    (bowl, lip)
}

/// Where the ray from the pan's centre through `p` leaves the convex
/// `outline` (a little inside it), or `p` if it is inside.
fn onto_outline(p: Vector2<f64>, outline: &[Vector2<f64>]) -> Vector2<f64> {
    let mut t = 1.0f64;
    for i in 0..outline.len() {
        let (a, b) = (outline[i], outline[(i + 1) % outline.len()]);
        let normal = Vector2::new(b.y - a.y, a.x - b.x); // outward for a counter-clockwise polygon
        let towards = normal.dot(&p);
        if towards > 0.0 {
            t = t.min(0.995 * normal.dot(&a) / towards);
        }
    }
    p * t.max(0.0)
}

/// Rice thinner than this (m) is drawn as the rice's edge, not as a surface:
/// a third of a grain's thickness.
const THIN: f64 = 0.001;

/// The inner rice: a surface over the drawn heights, in the pan's frame.
/// Each quad has its own four vertices, so its texture coordinates carry
/// its own sliding offset (3.5); normals come from the height gradient, so
/// the surface still shades smoothly.
fn rice_surface(s: &Snapshot) -> Option<CpuMesh> {
    let (n, l) = s.grid;
    let depth = &s.drawn_heights;
    if n < 2 || !depth.iter().any(|&x| x > 0.0) {
        return None;
    }
    // the surface over the bottom (a wok's bowl; 0 in a flat pan)
    let h: Vec<f64> = depth.iter().enumerate().map(|(c, d)| d + s.bed.get(c).copied().unwrap_or(0.0)).collect();
    let half = (n as f64 - 1.0) / 2.0;
    let xy = |c: usize| Vector2::new(((c % n) as f64 - half) * l, ((c / n) as f64 - half) * l);
    let normal = |c: usize| {
        let (i, j) = (c % n, c / n);
        let at = |i: usize, j: usize| h[j * n + i];
        let dx = (at((i + 1).min(n - 1), j) - at(i.saturating_sub(1), j)) / (2.0 * l);
        let dy = (at(i, (j + 1).min(n - 1)) - at(i, j.saturating_sub(1))) / (2.0 * l);
        vec3(-dx as f32, -dy as f32, 1.0)
    };
    // the rice's edge: a corner holding none is drawn halfway toward the
    // middle of its neighbours that do (the same place in every quad it is
    // a corner of), so the edge runs along the rice, without steps or teeth,
    // on the bottom there (a wok's rising side: not above it)
    let bed = |c: usize| s.bed.get(c).copied().unwrap_or(0.0);
    let edge = |c: usize| {
        let (i, j) = ((c % n) as isize, (c / n) as isize);
        let around = (-1..=1).flat_map(|dj| (-1..=1).map(move |di| (i + di, j + dj)));
        let inside = |&(i, j): &(isize, isize)| i >= 0 && j >= 0 && i < n as isize && j < n as isize;
        let filled: Vec<usize> =
            around.filter(inside).map(|(i, j)| j as usize * n + i as usize).filter(|&k| depth[k] > THIN).collect();
        let count = filled.len().max(1) as f64;
        let middle = filled.iter().map(|&k| xy(k)).sum::<Vector2<f64>>() / count;
        let under = filled.iter().map(|&k| bed(k)).sum::<f64>() / count;
        (xy(c) + 0.5 * (middle - xy(c)), 0.5 * (bed(c) + under))
    };
    let (mut positions, mut normals, mut uvs, mut indices) = (Vec::new(), Vec::new(), Vec::<Vec2>::new(), Vec::new());
    let outline = &s.pan.0;
    for j in 0..n - 1 {
        for i in 0..n - 1 {
            let corners = [j * n + i, j * n + i + 1, (j + 1) * n + i + 1, (j + 1) * n + i];
            // a quad over the bottom where any corner holds rice; corners
            // outside the bottom are moved onto its rim, at the height of
            // the corners inside, so the surface ends along the wall
            let inside: Vec<usize> = corners.iter().copied().filter(|&k| s.inside[k]).collect();
            if inside.is_empty() || !corners.iter().any(|&k| depth[k] > THIN) {
                continue;
            }
            let rim_height = inside.iter().map(|&k| h[k]).sum::<f64>() / inside.len() as f64;
            let offset = s.texture_offsets.as_ref().and_then(|o| o.get(j * (n - 1) + i)).copied().unwrap_or_default();
            let base = positions.len() as u32;
            for &k in &corners {
                let (p, height) = if !s.inside[k] {
                    (onto_outline(xy(k), outline), rim_height)
                } else if depth[k] <= THIN {
                    edge(k)
                } else {
                    (xy(k), h[k])
                };
                positions.push(vec3(p.x as f32, p.y as f32, height as f32 + 0.0005));
                normals.push(normal(k));
                let uv = (p - offset) / TILE;
                uvs.push(vec2(uv.x as f32, uv.y as f32));
            }
            indices.extend([base, base + 1, base + 2, base, base + 2, base + 3]);
        }
    }
    if indices.is_empty() {
        return None;
    }
    Some(CpuMesh {
        positions: Positions::F32(positions),
        normals: Some(normals),
        uvs: Some(uvs),
        indices: Indices::U32(indices),
        ..Default::default()
    })
}

/// Grain instances: field cells by drawn volume, particles as clumps.
fn grains(s: &Snapshot, to_world: &dyn Fn(Vector3<f64>) -> Vector3<f64>) -> Option<Instances> {
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(s.step);
    let (_, l) = s.grid;
    let mut transformations = Vec::new();
    let mut put = |p: Vector3<f64>, rng: &mut rand_chacha::ChaCha8Rng| {
        let yaw = rng.random::<f32>() * std::f32::consts::TAU;
        let tilt = (rng.random::<f32>() - 0.5) * 1.2;
        transformations.push(
            Mat4::from_translation(v(p))
                * Mat4::from_angle_z(three_d::radians(yaw))
                * Mat4::from_angle_y(three_d::radians(tilt))
                * Mat4::from_scale(GRAIN as f32),
        );
    };
    for &(centre, volume) in &s.field_cells {
        // grains per cell in steps with its drawn volume (3.3.3)
        let count = ((volume / l.powi(3)) * 6.0).ceil().clamp(1.0, 6.0) as usize;
        for _ in 0..count {
            let jitter =
                Vector3::new(rng.random::<f64>() - 0.5, rng.random::<f64>() - 0.5, rng.random::<f64>() - 0.5) * l;
            put(to_world(centre + jitter), &mut rng);
        }
    }
    for p in &s.particles {
        let count = ((p.volume / GRAIN_VOLUME).ceil() as usize).clamp(1, 12);
        for _ in 0..count {
            let d = Vector3::new(rng.random::<f64>() - 0.5, rng.random::<f64>() - 0.5, rng.random::<f64>() - 0.5)
                * (2.0 * p.radius);
            put(Point3::from(p.position + d).coords, &mut rng);
        }
    }
    let (table_z, patches) = &s.table;
    let on_the_table = |c: &Vector2<f64>| c.x.abs().max(c.y.abs()) < f64::from(TABLE_HALF) - PATCH / 2.0;
    for &(centre, volume) in patches.iter().filter(|(c, _)| on_the_table(c)) {
        // the same grains in a patch from frame to frame, as deep as its rice
        let seed = centre.x.to_bits() ^ centre.y.to_bits().rotate_left(29);
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(seed);
        let depth = volume / (PATCH * PATCH);
        let count = ((volume / GRAIN_VOLUME * 12.0).ceil() as usize).clamp(1, 120);
        for _ in 0..count {
            let d = Vector2::new(rng.random::<f64>() - 0.5, rng.random::<f64>() - 0.5) * PATCH;
            let z = table_z + 0.3 * GRAIN + rng.random::<f64>() * depth;
            put(Vector3::new(centre.x + d.x, centre.y + d.y, z), &mut rng);
        }
    }
    (!transformations.is_empty()).then(|| Instances { transformations, ..Default::default() })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::sim::{Scene, Simulator};

    fn uvs(mesh: &CpuMesh) -> Vec<Vec2> {
        mesh.uvs.clone().unwrap_or_default()
    }

    #[test]
    fn each_quad_carries_its_own_texture_offset() {
        let mut s = Simulator::new(Scene::default(), 1).unwrap().snapshot();
        let quads = (s.grid.0 - 1) * (s.grid.0 - 1);
        s.texture_offsets = Some(vec![Vector2::zeros(); quads]);
        let still = rice_surface(&s).unwrap();
        s.texture_offsets = Some(vec![Vector2::new(0.01, 0.0); quads]);
        let slid = rice_surface(&s).unwrap();
        let (a, b) = (uvs(&still), uvs(&slid));
        assert_eq!(a.len(), b.len());
        assert!(!a.is_empty());
        // the texture moved 1 cm along +x: its coordinates under each vertex moved back
        for (p, q) in a.iter().zip(&b) {
            assert!(((p.x - q.x) - (0.01 / TILE) as f32).abs() < 1e-4 && (p.y - q.y).abs() < 1e-6);
        }
    }

    #[test]
    fn a_square_pan_is_drawn_square_and_the_rice_ends_at_its_wall() {
        let square = [(-0.1, -0.1), (0.1, -0.1), (0.1, 0.1), (-0.1, 0.1)].map(|(x, y)| Vector2::new(x, y));
        let (bottom, wall) = pan_meshes(&square, 0.05);
        assert_eq!((bottom.indices.len(), wall.indices.len()), (Some(12), Some(24)));
        let p = onto_outline(Vector2::new(0.3, 0.0), &square);
        assert!((p - Vector2::new(0.0995, 0.0)).norm() < 1e-9, "{p}");
        assert_eq!(onto_outline(Vector2::new(0.05, 0.02), &square), Vector2::new(0.05, 0.02));
    }
}
