//! The scene: a table, the pan (bottom, side wall, handle) at the fused pose,
//! the inner rice as a surface over the drawn heights (2.14–2.16), the upper
//! rice as grains per field cell scaled with its drawn volume (3.3.3), and
//! outer rice as clumps of grains within each particle's radius (3.4), all
//! grains one instanced mesh.

use nalgebra::{Point3, Vector3};
use rand::{Rng, SeedableRng};
use three_d::{
    AmbientLight, Camera, ClearState, CpuMaterial, CpuMesh, DirectionalLight, Gm, Indices, InstancedMesh, Instances,
    Mat4, Mesh, PhysicalMaterial, Positions, RenderTarget, Srgba, Vec3, Viewport, degrees, vec3,
};

use crate::sim::Snapshot;

const RICE: Srgba = Srgba { r: 240, g: 226, b: 190, a: 255 };

fn v(p: Vector3<f64>) -> Vec3 {
    vec3(p.x as f32, p.y as f32, p.z as f32)
}

/// Everything drawn for one snapshot.
pub struct Scene {
    camera: Camera,
    objects: Vec<Gm<Mesh, PhysicalMaterial>>,
    grains: Option<Gm<InstancedMesh, PhysicalMaterial>>,
    lights: (DirectionalLight, AmbientLight),
}

fn material(context: &three_d::Context, color: Srgba, metallic: f32, roughness: f32) -> PhysicalMaterial {
    PhysicalMaterial::new_opaque(context, &CpuMaterial { albedo: color, metallic, roughness, ..Default::default() })
}

impl Scene {
    /// Builds the scene's meshes from a snapshot.
    pub fn new(context: &three_d::Context, s: &Snapshot) -> Self {
        let rotation = s.pose.rotation.to_rotation_matrix().into_inner();
        let origin = s.pose.position;
        let to_world = |p: Vector3<f64>| rotation * p + origin;
        let pose = Mat4::from_translation(v(origin)) * mat4(&rotation);
        let (n, l) = s.grid;
        let radius = n as f64 * l / 2.0;
        let mut objects = Vec::new();
        // the table, 2 cm below the pan's rest position
        let mut table =
            Gm::new(Mesh::new(context, &CpuMesh::square()), material(context, Srgba::new(120, 90, 70, 255), 0.0, 0.8));
        table.set_transformation(Mat4::from_translation(vec3(0.0, 0.0, -0.1)) * Mat4::from_scale(0.6));
        objects.push(table);
        // the bottom (a disc) and the side wall (a cylinder), dark steel
        let steel = |c| material(context, c, 0.6, 0.4);
        let mut bottom = Gm::new(Mesh::new(context, &CpuMesh::circle(64)), steel(Srgba::new(70, 72, 78, 255)));
        bottom.set_transformation(pose * Mat4::from_scale(radius as f32));
        objects.push(bottom);
        let mut wall = Gm::new(Mesh::new(context, &CpuMesh::cylinder(64)), steel(Srgba::new(90, 92, 98, 255)));
        wall.set_transformation(
            pose * Mat4::from_nonuniform_scale(radius as f32, radius as f32, 0.066)
                * Mat4::from_angle_y(degrees(-90.0)),
        );
        objects.push(wall);
        let mut handle =
            Gm::new(Mesh::new(context, &CpuMesh::cube()), material(context, Srgba::new(40, 30, 25, 255), 0.0, 0.9));
        handle.set_transformation(
            pose * Mat4::from_translation(vec3(0.0, -(radius as f32) - 0.12, 0.05))
                * Mat4::from_nonuniform_scale(0.015, 0.12, 0.012),
        );
        objects.push(handle);
        if let Some(rice) = rice_surface(s) {
            let mut m = Gm::new(Mesh::new(context, &rice), material(context, RICE, 0.0, 0.9));
            m.set_transformation(pose);
            objects.push(m);
        }
        let grains = grains(s, &to_world).map(|instances| {
            let mut sphere = CpuMesh::sphere(6);
            sphere.transform(Mat4::from_nonuniform_scale(1.0, 0.55, 0.55)).ok();
            Gm::new(InstancedMesh::new(context, &instances, &sphere), material(context, RICE, 0.0, 0.9))
        });
        let camera = Camera::new_perspective(
            Viewport::new_at_origo(1, 1),
            vec3(0.0, -0.55, 0.45),
            vec3(0.0, 0.0, 0.05),
            vec3(0.0, 0.0, 1.0),
            degrees(45.0),
            0.01,
            10.0,
        );
        let lights = (
            DirectionalLight::new(context, 2.5, Srgba::WHITE, vec3(-0.4, 0.5, -1.0)),
            AmbientLight::new(context, 0.45, Srgba::WHITE),
        );
        Self { camera, objects, grains, lights }
    }

    /// Draws into a render target of the given size.
    pub fn draw(mut self, target: &RenderTarget<'_>, width: u32, height: u32) {
        self.camera.set_viewport(Viewport::new_at_origo(width, height));
        let lights: [&dyn three_d::Light; 2] = [&self.lights.0, &self.lights.1];
        target.clear(ClearState::color_and_depth(0.82, 0.86, 0.9, 1.0, 1.0));
        for o in &self.objects {
            target.render(&self.camera, o, &lights);
        }
        if let Some(g) = &self.grains {
            target.render(&self.camera, g, &lights);
        }
    }
}

fn mat4(r: &nalgebra::Matrix3<f64>) -> Mat4 {
    let c = |j: usize| three_d::Vec4::new(r[(0, j)] as f32, r[(1, j)] as f32, r[(2, j)] as f32, 0.0);
    Mat4::from_cols(c(0), c(1), c(2), three_d::Vec4::new(0.0, 0.0, 0.0, 1.0))
}

/// The inner rice: a surface over the drawn heights, in the pan's frame.
fn rice_surface(s: &Snapshot) -> Option<CpuMesh> {
    let (n, l) = s.grid;
    let h = &s.drawn_heights;
    if !h.iter().any(|&x| x > 0.0) {
        return None;
    }
    let half = (n as f32 - 1.0) / 2.0;
    let positions: Vec<Vec3> = (0..n * n)
        .map(|c| vec3(((c % n) as f32 - half) * l as f32, ((c / n) as f32 - half) * l as f32, h[c] as f32 + 0.0005))
        .collect();
    let mut indices = Vec::new();
    for j in 0..n.saturating_sub(1) {
        for i in 0..n - 1 {
            let (a, b, c, d) = (j * n + i, j * n + i + 1, (j + 1) * n + i, (j + 1) * n + i + 1);
            // a quad over the bottom where any corner holds rice
            if [a, b, c, d].iter().all(|&k| s.inside[k]) && [a, b, c, d].iter().any(|&k| h[k] > 0.0) {
                indices.extend([a as u32, b as u32, d as u32, a as u32, d as u32, c as u32]);
            }
        }
    }
    let mut mesh =
        CpuMesh { positions: Positions::F32(positions), indices: Indices::U32(indices), ..Default::default() };
    mesh.compute_normals();
    Some(mesh)
}

/// Grain instances: field cells by drawn volume, particles as clumps.
fn grains(s: &Snapshot, to_world: &dyn Fn(Vector3<f64>) -> Vector3<f64>) -> Option<Instances> {
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(s.step);
    let (_, l) = s.grid;
    let grain = 0.004f64;
    let mut transformations = Vec::new();
    let mut put = |p: Vector3<f64>, scale: f64, rng: &mut rand_chacha::ChaCha8Rng| {
        let yaw = rng.random::<f32>() * std::f32::consts::TAU;
        transformations.push(
            Mat4::from_translation(v(p)) * Mat4::from_angle_z(three_d::radians(yaw)) * Mat4::from_scale(scale as f32),
        );
    };
    for &(centre, volume) in &s.field_cells {
        // grains per cell in steps with its drawn volume (3.3.3)
        let count = ((volume / l.powi(3)) * 6.0).ceil().clamp(1.0, 6.0) as usize;
        for _ in 0..count {
            let jitter =
                Vector3::new(rng.random::<f64>() - 0.5, rng.random::<f64>() - 0.5, rng.random::<f64>() - 0.5) * l;
            put(to_world(centre + jitter), grain, &mut rng);
        }
    }
    for p in &s.particles {
        let count = ((p.volume / 0.6e-6).ceil() as usize).clamp(1, 12);
        for _ in 0..count {
            let d = Vector3::new(rng.random::<f64>() - 0.5, rng.random::<f64>() - 0.5, rng.random::<f64>() - 0.5)
                * (2.0 * p.radius);
            put(Point3::from(p.position + d).coords, grain, &mut rng);
        }
    }
    (!transformations.is_empty()).then(|| Instances { transformations, ..Default::default() })
}
