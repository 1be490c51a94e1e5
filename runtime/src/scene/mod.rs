//! The road scene: a straight two-lane road (the material surface), kerbs,
//! pavements, buildings, street lamps and car proxies, built from a seed;
//! its lights; and the camera presets.
//!
//! World: y up, the road runs along +z; x = 0 is the centre line. The road's
//! uv is in metres: u across from the left kerb (0 .. [`ROAD_WIDTH`]), v
//! along the road.

pub mod binding;
pub mod file;
pub mod gltf_export;
pub mod gltf_import;
pub mod ground;
pub mod lod;
pub mod parts;
pub mod rig;
pub mod side_street;
pub mod traffic;

use crate::scene::traffic::{CarSpec, Traffic};
use glam::Vec3;

pub use parts::*;

/// The ground beyond the pavement on each side, m: under the buildings'
/// setback (up to 2.5 m) and their 12 m depth, and a margin behind them.
const GROUND_WIDTH: f32 = 20.0;
const LAMP_SPACING: f32 = 30.0;
const LAMP_HEIGHT: f32 = 6.5;

/// Scene options.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SceneOptions {
    pub seed: u64,
    /// Whether cars drive (`--no-cars` turns them off).
    pub cars: bool,
    pub traffic: Traffic,
}

impl Default for SceneOptions {
    fn default() -> Self {
        SceneOptions {
            seed: 1,
            cars: true,
            traffic: Traffic::default(),
        }
    }
}

/// A drawable part of a scene: triangles of one material, in world space.
#[derive(Debug, Clone)]
pub struct Surface {
    /// The mesh's (or its node's) name, which bindings match.
    pub name: String,
    /// Index into [`Scene::materials`].
    pub material: usize,
    /// The vertices, shared between triangles where they agree.
    pub vertices: Vec<RoadVertex>,
    /// Three indices into `vertices` a triangle, counter-clockwise seen
    /// from outside.
    pub indices: Vec<u32>,
}

impl Surface {
    /// A surface of unshared vertices, three a triangle.
    pub fn unindexed(name: &str, material: usize, vertices: Vec<RoadVertex>) -> Surface {
        let indices = (0..vertices.len() as u32).collect();
        Surface {
            name: name.to_string(),
            material,
            vertices,
            indices,
        }
    }

    pub fn triangle_count(&self) -> usize {
        self.indices.len() / 3
    }

    /// The triangles' corners.
    pub fn triangles(&self) -> impl Iterator<Item = [RoadVertex; 3]> + '_ {
        self.indices.chunks_exact(3).map(|t| {
            [
                self.vertices[t[0] as usize],
                self.vertices[t[1] as usize],
                self.vertices[t[2] as usize],
            ]
        })
    }

    /// The surface's bounding box (min, max).
    pub fn bounds(&self) -> (Vec3, Vec3) {
        bounds_of(&self.vertices)
    }
}

/// The bounding box (min, max) of vertices.
pub fn bounds_of(vertices: &[RoadVertex]) -> (Vec3, Vec3) {
    vertices.iter().fold(
        (Vec3::splat(f32::INFINITY), Vec3::splat(f32::NEG_INFINITY)),
        |(lo, hi), v| {
            let p = Vec3::from(v.position);
            (lo.min(p), hi.max(p))
        },
    )
}

/// The geometry, materials, lights and cameras of a scene.
#[derive(Debug, Clone, Default)]
pub struct Scene {
    /// What stands still, each surface bound to a material graph when the
    /// scene is drawn ([`binding`]).
    pub surfaces: Vec<Surface>,
    pub materials: Vec<SurfaceMaterial>,
    /// The lights that stand still.
    pub lights: Vec<Light>,
    /// The paths cars drive ([`traffic::Lane`]).
    pub lanes: Vec<traffic::Lane>,
    /// The cars; where they are depends on the time ([`crate::traffic`]).
    pub cars: Vec<CarSpec>,
    /// The scene's own cameras, by name.
    pub cameras: Vec<(String, Camera)>,
    /// The cameras that move (a glTF animation of a camera node), by name:
    /// keys of (seconds from the first frame, camera), linear between.
    pub camera_paths: Vec<(String, Vec<(f32, Camera)>)>,
}

impl Scene {
    pub fn triangles(&self) -> usize {
        (self.surfaces.iter().map(|s| s.indices.len()).sum::<usize>()
            + self.cars.len() * crate::scene::traffic::vertices_per_car())
            / 3
    }

    /// Puts `traffic`'s cars on the scene's lanes (seeded), or takes them
    /// off.
    pub fn drive(&mut self, seed: u64, traffic: Option<&Traffic>) {
        self.cars = match traffic {
            Some(t) => traffic::cars(seed, t, &self.lanes),
            None => Vec::new(),
        };
    }

    /// The scene's camera named `name`.
    pub fn camera(&self, name: &str) -> Option<Camera> {
        self.cameras
            .iter()
            .find(|(n, _)| n == name)
            .map(|(_, c)| *c)
    }
}

/// xorshift64*: deterministic per seed.
struct Rng(u64);

impl Rng {
    fn new(seed: u64) -> Rng {
        Rng(seed.wrapping_mul(0x9e37_79b9_7f4a_7c15) | 1)
    }
    fn next(&mut self) -> f32 {
        self.0 ^= self.0 >> 12;
        self.0 ^= self.0 << 25;
        self.0 ^= self.0 >> 27;
        ((self.0.wrapping_mul(0x2545_f491_4f6c_dd1d) >> 40) as f32) / ((1u64 << 24) as f32)
    }
    fn range(&mut self, a: f32, b: f32) -> f32 {
        a + (b - a) * self.next()
    }
}

/// A scene's surfaces as they are built, one per material (in the
/// order their materials first appear).
#[derive(Default)]
pub struct Meshes {
    materials: Vec<SurfaceMaterial>,
    vertices: Vec<Vec<RoadVertex>>,
    indices: Vec<Vec<u32>>,
}

impl Meshes {
    /// The index of material `m`, added where no material of its name is.
    fn material(&mut self, m: SurfaceMaterial) -> usize {
        if let Some(i) = self.materials.iter().position(|x| x.name == m.name) {
            return i;
        }
        self.materials.push(m);
        self.vertices.push(Vec::new());
        self.indices.push(Vec::new());
        self.materials.len() - 1
    }

    /// A quad of material slot `i`: its corners counter-clockwise seen from
    /// outside, two triangles (0 1 2, 0 2 3).
    fn quad(&mut self, i: usize, corners: [RoadVertex; 4]) {
        let first = self.vertices[i].len() as u32;
        self.vertices[i].extend(corners);
        self.indices[i].extend([0, 1, 2, 0, 2, 3].map(|k| first + k));
    }

    /// An axis-aligned box from `min` to `max` of material `m`, its faces
    /// mapped in metres (u and v along the face's two axes).
    pub fn cuboid(&mut self, min: Vec3, max: Vec3, m: SurfaceMaterial) {
        let i = self.material(m);
        for axis in 0..3 {
            for positive in [false, true] {
                // the face's normal, and its u and v axes
                let n = Vec3::AXES[axis] * if positive { 1.0 } else { -1.0 };
                let (ua, va) = match axis {
                    0 => (2, 1),
                    1 => (0, 2),
                    _ => (0, 1),
                };
                let at = |u: bool, v: bool| {
                    let mut p = if positive { max } else { min };
                    p[ua] = if u { max[ua] } else { min[ua] };
                    p[va] = if v { max[va] } else { min[va] };
                    p
                };
                let t = Vec3::AXES[ua];
                let w = n.cross(t).dot(Vec3::AXES[va]).signum();
                let mut q = [
                    at(false, false),
                    at(true, false),
                    at(true, true),
                    at(false, true),
                ];
                // counter-clockwise seen from outside
                if (q[1] - q[0]).cross(q[2] - q[0]).dot(n) < 0.0 {
                    q.reverse();
                }
                let corners = q.map(|p| RoadVertex {
                    position: p.to_array(),
                    normal: n.to_array(),
                    uv: [p[ua], p[va]],
                    tangent: [t.x, t.y, t.z, w],
                });
                self.quad(i, corners);
            }
        }
    }

    /// A box standing on `base` (the centre of its bottom) of `size`, each
    /// face `n` x `n` quads (12 n² triangles), of material `m`.
    pub fn subdivided_box(&mut self, base: Vec3, size: Vec3, n: usize, m: SurfaceMaterial) {
        let i = self.material(m);
        let lo = base - Vec3::new(size.x / 2.0, 0.0, size.z / 2.0);
        let n = n.max(1);
        for axis in 0..3 {
            for positive in [false, true] {
                let normal = Vec3::AXES[axis] * if positive { 1.0 } else { -1.0 };
                let (ua, va) = match axis {
                    0 => (2, 1),
                    1 => (0, 2),
                    _ => (0, 1),
                };
                let at = |u: f32, v: f32| {
                    let mut p = lo;
                    p[axis] += if positive { size[axis] } else { 0.0 };
                    p[ua] += u * size[ua];
                    p[va] += v * size[va];
                    p
                };
                let t = Vec3::AXES[ua];
                let w = normal.cross(t).dot(Vec3::AXES[va]).signum();
                let step = 1.0 / n as f32;
                // the face's (n + 1)² grid of vertices, shared by its quads
                let first = self.vertices[i].len() as u32;
                for a in 0..=n {
                    for b in 0..=n {
                        let p = at(a as f32 * step, b as f32 * step);
                        self.vertices[i].push(RoadVertex {
                            position: p.to_array(),
                            normal: normal.to_array(),
                            uv: [p[ua], p[va]],
                            tangent: [t.x, t.y, t.z, w],
                        });
                    }
                }
                let g = |a: usize, b: usize| first + (a * (n + 1) + b) as u32;
                // counter-clockwise seen from outside
                let (p0, p1, p2) = (at(0.0, 0.0), at(step, 0.0), at(step, step));
                let reversed = (p1 - p0).cross(p2 - p0).dot(normal) < 0.0;
                for a in 0..n {
                    for b in 0..n {
                        let mut q = [g(a, b), g(a + 1, b), g(a + 1, b + 1), g(a, b + 1)];
                        if reversed {
                            q.reverse();
                        }
                        self.indices[i].extend([0, 1, 2, 0, 2, 3].map(|k| q[k]));
                    }
                }
            }
        }
    }

    pub fn into_surfaces(self) -> (Vec<Surface>, Vec<SurfaceMaterial>) {
        let surfaces = self
            .vertices
            .into_iter()
            .zip(self.indices)
            .enumerate()
            .filter(|(_, (_, i))| !i.is_empty())
            .map(|(i, (vertices, indices))| Surface {
                name: self.materials[i].name.clone(),
                material: i,
                vertices,
                indices,
            })
            .collect();
        (surfaces, self.materials)
    }
}

/// The built-in street's cameras, by the names of [`CameraPreset`].
pub fn preset_cameras() -> Vec<(String, Camera)> {
    CameraPreset::ALL
        .iter()
        .map(|(n, c)| (n.to_string(), Camera::preset(*c)))
        .collect()
}

/// Builds the built-in street for a seed: the road ("Road"), kerbs,
/// pavements, buildings with their windows, street lamps, each a surface
/// of its own material as an imported scene's would be.
pub fn build(options: &SceneOptions) -> Scene {
    let mut rng = Rng::new(options.seed);
    let half = ROAD_WIDTH / 2.0;
    let mut m = Meshes::default();

    // the road: strips along z so interpolation stays precise
    let road = m.material(SurfaceMaterial::plain("Road", Vec3::splat(0.08), 0.9));
    let step = 20.0;
    let mut z = ROAD_START;
    while z < ROAD_END {
        let z1 = (z + step).min(ROAD_END);
        let v = |x: f32, z: f32| RoadVertex {
            position: [x, 0.0, z],
            normal: [0.0, 1.0, 0.0],
            uv: [x + half, z],
            tangent: [1.0, 0.0, 0.0, 1.0],
        };
        let (a, b, c, d) = (v(-half, z), v(half, z), v(half, z1), v(-half, z1));
        // a d c, a c b
        m.quad(road, [a, d, c, b]);
        z = z1;
    }

    let concrete = Vec3::new(0.32, 0.31, 0.3);
    let kerb = Vec3::new(0.42, 0.41, 0.4);
    let forecourt = Vec3::new(0.28, 0.27, 0.26);
    let mut building = 0;
    for side in [-1.0f32, 1.0] {
        let inner = half * side;
        let kerb_outer = (half + KERB_WIDTH) * side;
        let pave_outer = (half + KERB_WIDTH + PAVEMENT_WIDTH) * side;
        let (x0, x1) = (inner.min(kerb_outer), inner.max(kerb_outer));
        m.cuboid(
            Vec3::new(x0, -0.05, ROAD_START),
            Vec3::new(x1, KERB_HEIGHT, ROAD_END),
            SurfaceMaterial::plain("Kerb", kerb, 0.7),
        );
        let (x0, x1) = (kerb_outer.min(pave_outer), kerb_outer.max(pave_outer));
        m.cuboid(
            Vec3::new(x0, -0.05, ROAD_START),
            Vec3::new(x1, KERB_HEIGHT - 0.01, ROAD_END),
            SurfaceMaterial::plain("Pavement", concrete, 0.8),
        );
        // the ground from the pavement's edge under the buildings' setback,
        // their gaps and behind them: paved, at the pavement's height (no
        // hole for the sky to show through at the pavement's far edge)
        let ground_outer = (half + KERB_WIDTH + PAVEMENT_WIDTH + GROUND_WIDTH) * side;
        let (x0, x1) = (pave_outer.min(ground_outer), pave_outer.max(ground_outer));
        m.cuboid(
            Vec3::new(x0, -0.05, ROAD_START),
            Vec3::new(x1, KERB_HEIGHT - 0.01, ROAD_END),
            SurfaceMaterial::plain("Pavement.Forecourt", forecourt, 0.85),
        );
        // buildings
        let mut z = ROAD_START;
        while z < ROAD_END {
            let len = rng.range(10.0, 22.0);
            let gap = rng.range(0.0, 4.0);
            let height = rng.range(7.0, 26.0);
            let setback = rng.range(0.5, 2.5);
            let depth = 12.0;
            let tone = rng.range(0.25, 0.55);
            let tint = Vec3::new(
                rng.range(0.9, 1.1),
                rng.range(0.85, 1.0),
                rng.range(0.75, 0.95),
            );
            let x_near = (half + KERB_WIDTH + PAVEMENT_WIDTH + setback) * side;
            let x_far = x_near + depth * side;
            building += 1;
            m.cuboid(
                Vec3::new(x_near.min(x_far), 0.0, z),
                Vec3::new(x_near.max(x_far), height, z + len),
                SurfaceMaterial::plain(&format!("Facade.{building:03}"), tint * tone, 0.85),
            );
            // lit windows at night: a band per floor on the street face;
            // a building's windows are one material, of its first one's glow
            let floors = (height / 3.2) as i32;
            let mut window: Option<SurfaceMaterial> = None;
            for f in 0..floors {
                if rng.next() < 0.45 {
                    let y = 1.2 + f as f32 * 3.2;
                    let wz0 = z + rng.range(1.0, len * 0.4);
                    let wz1 = (wz0 + rng.range(1.5, len * 0.5)).min(z + len - 0.5);
                    let face = x_near - 0.03 * side;
                    let glow = Vec3::new(1.0, 0.75, 0.45) * rng.range(0.08, 0.3);
                    let w = window.get_or_insert_with(|| SurfaceMaterial {
                        emissive: glow.to_array(),
                        night_only: true,
                        ..SurfaceMaterial::plain(
                            &format!("Window.{building:03}"),
                            Vec3::splat(0.05),
                            0.2,
                        )
                    });
                    m.cuboid(
                        Vec3::new(face.min(face + 0.02 * side), y, wz0),
                        Vec3::new(face.max(face + 0.02 * side), y + 1.4, wz1),
                        w.clone(),
                    );
                }
            }
            z += len + gap;
        }
    }

    // street lamps: a pole on the pavement, an arm, an emissive head
    let mut lights = Vec::new();
    let lamp_color = Vec3::new(1.0, 0.72, 0.42);
    let pole = SurfaceMaterial::plain("LampPole", Vec3::new(0.3, 0.3, 0.32), 0.5);
    let head = SurfaceMaterial {
        emissive: (lamp_color * 40.0).to_array(),
        night_only: true,
        ..SurfaceMaterial::plain("LampHead", Vec3::splat(0.1), 0.3)
    };
    let mut z = ROAD_START + 10.0;
    let mut i = 0;
    while z < ROAD_END {
        let side = if i % 2 == 0 { 1.0 } else { -1.0 };
        let pole_x = (half + KERB_WIDTH + 0.5) * side;
        let head_x = (half - 0.8) * side;
        m.cuboid(
            Vec3::new(pole_x - 0.08, 0.0, z - 0.08),
            Vec3::new(pole_x + 0.08, LAMP_HEIGHT, z + 0.08),
            pole.clone(),
        );
        let (ax0, ax1) = (pole_x.min(head_x), pole_x.max(head_x));
        m.cuboid(
            Vec3::new(ax0, LAMP_HEIGHT - 0.1, z - 0.05),
            Vec3::new(ax1, LAMP_HEIGHT, z + 0.05),
            pole.clone(),
        );
        m.cuboid(
            Vec3::new(head_x - 0.3, LAMP_HEIGHT - 0.45, z - 0.2),
            Vec3::new(head_x + 0.3, LAMP_HEIGHT - 0.08, z + 0.2),
            head.clone(),
        );
        lights.push(Light {
            position: Vec3::new(head_x, LAMP_HEIGHT - 0.3, z),
            color: lamp_color * 45.0,
            range: 28.0,
            spot: None,
            night_only: true,
        });
        // alternate sides: each side has a lamp every LAMP_SPACING metres
        z += LAMP_SPACING / 2.0;
        i += 1;
    }

    let (surfaces, materials) = m.into_surfaces();
    let mut scene = Scene {
        surfaces,
        materials,
        lights,
        lanes: traffic::builtin_lanes(),
        cars: Vec::new(),
        cameras: preset_cameras(),
        camera_paths: Vec::new(),
    };
    scene.drive(options.seed, options.cars.then_some(&options.traffic));
    scene
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Whether an upward-facing triangle of `scene` lies under (x, z).
    fn ground_under(scene: &Scene, x: f32, z: f32) -> bool {
        scene.surfaces.iter().any(|s| {
            s.triangles().any(|t| {
                let p: Vec<Vec3> = t.iter().map(|v| Vec3::from(v.position)).collect();
                let n = (p[1] - p[0]).cross(p[2] - p[0]);
                if n.y.abs() < 1e-6 {
                    return false;
                }
                // barycentric in the xz plane
                let d = |a: Vec3, b: Vec3| (b.x - a.x) * (z - a.z) - (b.z - a.z) * (x - a.x);
                let (d0, d1, d2) = (d(p[0], p[1]), d(p[1], p[2]), d(p[2], p[0]));
                (d0 >= 0.0 && d1 >= 0.0 && d2 >= 0.0) || (d0 <= 0.0 && d1 <= 0.0 && d2 <= 0.0)
            })
        })
    }

    #[test]
    fn the_built_in_street_has_ground_from_the_road_past_the_buildings() {
        let scene = build(&SceneOptions {
            cars: false,
            ..SceneOptions::default()
        });
        // to the far face of the deepest-set building (2.5 m setback, 12 m
        // deep) and a metre on
        let outer = ROAD_WIDTH / 2.0 + KERB_WIDTH + PAVEMENT_WIDTH + 2.5 + 12.0 + 1.0;
        let mut holes = Vec::new();
        let mut z = ROAD_START + 0.3;
        while z < ROAD_START + 120.0 {
            let mut x = -outer + 0.05;
            while x < outer {
                if !ground_under(&scene, x, z) {
                    holes.push((x, z));
                }
                x += 0.25;
            }
            z += 1.7;
        }
        assert!(
            holes.is_empty(),
            "{} holes, the first at {:?}",
            holes.len(),
            &holes[..holes.len().min(5)]
        );
    }
}
