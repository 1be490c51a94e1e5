//! What a scene is made of, below the scene and everything that reads it
//! (traffic, camera rigs, imports): the street's dimensions, vertices,
//! lights, cameras and surface materials.

use bytemuck::{Pod, Zeroable};
use glam::{Mat4, Vec3};

pub const ROAD_WIDTH: f32 = 7.0;
/// Candela per unit of the renderer's radiant intensity: what a glTF
/// light's `intensity` is divided by (a built-in street lamp, 45 units,
/// is 2,250 cd).
pub const CANDELA_PER_UNIT: f32 = 50.0;
pub const ROAD_START: f32 = -40.0;
pub const ROAD_END: f32 = 400.0;
/// The built-in street's kerbs: their top's height over the road and
/// their width, m (the pavements' top is a centimetre below the kerbs').
pub const KERB_HEIGHT: f32 = 0.15;
pub const KERB_WIDTH: f32 = 0.2;
/// The width of each pavement beyond its kerb, m.
pub const PAVEMENT_WIDTH: f32 = 3.0;

/// A vertex of the material surface (the layout the runtime's vertex stage reads).
#[repr(C)]
#[derive(Debug, Clone, Copy, Pod, Zeroable)]
pub struct RoadVertex {
    pub position: [f32; 3],
    pub normal: [f32; 3],
    pub uv: [f32; 2],
    pub tangent: [f32; 4],
}

/// A light of the scene.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Light {
    pub position: Vec3,
    /// Radiant intensity (rgb), in the renderer's units.
    pub color: Vec3,
    pub range: f32,
    /// A spot's direction and cone cosine; none for omni lights.
    pub spot: Option<(Vec3, f32)>,
    /// Lit only at night.
    pub night_only: bool,
}

/// The cameras' near and far planes, metres.
pub const NEAR_M: f32 = 0.1;
pub const FAR_M: f32 = 800.0;

/// Camera presets.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum CameraPreset {
    /// From the driver's seat in the right lane, looking down the road.
    Driver,
    /// Standing on the left pavement, looking across and along the road.
    Roadside,
    /// Looking straight down on the road from 25 m.
    Top,
}

impl CameraPreset {
    pub const ALL: [(&'static str, CameraPreset); 3] = [
        ("driver", CameraPreset::Driver),
        ("roadside", CameraPreset::Roadside),
        ("top", CameraPreset::Top),
    ];

    pub fn from_name(name: &str) -> Option<CameraPreset> {
        Self::ALL.iter().find(|(n, _)| *n == name).map(|(_, c)| *c)
    }

    pub fn name(self) -> &'static str {
        Self::ALL
            .iter()
            .find(|(_, c)| *c == self)
            .map(|(n, _)| *n)
            .unwrap_or("driver")
    }
}

#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Camera {
    pub position: Vec3,
    pub target: Vec3,
    pub up: Vec3,
    /// Vertical field of view, degrees.
    pub fov_y: f32,
    /// A projection of the camera's own (clip depth 0 at the near plane to
    /// 1 at the far one, as wgpu's): a host renderer's, or a recorded
    /// camera's intrinsics. None: the perspective of `fov_y` at the frame's
    /// aspect, from [`NEAR_M`] to [`FAR_M`].
    pub projection: Option<Mat4>,
}

impl Camera {
    /// The road point (x, z) `metres` ahead of the camera along its line of
    /// sight, or the point under it where it looks straight down.
    pub fn ground_ahead(&self, metres: f32) -> glam::Vec2 {
        let p = glam::Vec2::new(self.position.x, self.position.z);
        let d = glam::Vec2::new(
            self.target.x - self.position.x,
            self.target.z - self.position.z,
        );
        if d.length() < 1e-3 {
            p
        } else {
            p + d.normalize() * metres
        }
    }

    /// A close-up framing where an effect's particles are, for its
    /// preview: the road just ahead, where drops land (an effect spawning
    /// on another's events: splashes), the right lane from its pavement at
    /// wheel height (a wheel emitter: spray), the street lamp nearest the
    /// driver's seat (a light emitter: glows); none for an effect that
    /// fills the view (the rain), which the street views show.
    /// `lights` are the scene's (read for a light emitter only).
    pub fn effect_view(
        effect: &rainforge_codegen::effect_contract::EffectInterface,
        lights: impl FnOnce() -> Vec<Light>,
    ) -> Option<Camera> {
        let driver = Camera::preset(CameraPreset::Driver);
        if effect.events_of.is_some() {
            return Some(Camera {
                position: Vec3::new(1.2, 1.0, 0.0),
                target: Vec3::new(1.75, 0.0, 3.0),
                up: Vec3::Y,
                fov_y: 50.0,
                projection: None,
            });
        }
        match effect.emitter.as_str() {
            "wheels" => Some(Camera {
                position: Vec3::new(ROAD_WIDTH * 0.5 + 1.5, 0.9, 10.0),
                target: Vec3::new(1.75, 0.35, 16.0),
                up: Vec3::Y,
                fov_y: 55.0,
                projection: None,
            }),
            "lights" => {
                let lights = lights();
                let lamp = lights
                    .iter()
                    .filter(|l| l.night_only && l.position.z > driver.position.z + 4.0)
                    .min_by(|a, b| {
                        a.position
                            .distance_squared(driver.position)
                            .total_cmp(&b.position.distance_squared(driver.position))
                    })?;
                Some(Camera {
                    position: Vec3::new(driver.position.x, 1.5, lamp.position.z - 10.0),
                    target: lamp.position,
                    up: Vec3::Y,
                    fov_y: 45.0,
                    projection: None,
                })
            }
            _ => None,
        }
    }

    pub fn preset(p: CameraPreset) -> Camera {
        match p {
            CameraPreset::Driver => Camera {
                position: Vec3::new(1.75, 1.25, 0.0),
                target: Vec3::new(1.6, 0.85, 30.0),
                up: Vec3::Y,
                fov_y: 55.0,
                projection: None,
            },
            CameraPreset::Roadside => Camera {
                position: Vec3::new(-5.2, 1.7, 6.0),
                target: Vec3::new(1.5, 0.2, 28.0),
                up: Vec3::Y,
                fov_y: 55.0,
                projection: None,
            },
            CameraPreset::Top => Camera {
                position: Vec3::new(0.0, 25.0, 20.0),
                target: Vec3::new(0.0, 0.0, 20.0),
                up: Vec3::Z,
                fov_y: 40.0,
                projection: None,
            },
        }
    }

    pub fn view_proj(&self, aspect: f32) -> Mat4 {
        let proj = self.projection.unwrap_or_else(|| {
            Mat4::perspective_rh(self.fov_y.to_radians(), aspect, NEAR_M, FAR_M)
        });
        proj * Mat4::look_at_rh(self.position, self.target, self.up)
    }

    /// The camera of a view matrix (world to view, right-handed, looking
    /// down -z) and a projection: where it is, what it looks at, its up,
    /// the vertical field of view the projection gives.
    pub fn of_matrices(view: Mat4, projection: Mat4) -> Camera {
        let world = view.inverse();
        let position = world.w_axis.truncate();
        let forward = -world.z_axis.truncate().normalize_or(Vec3::NEG_Z);
        let up = world.y_axis.truncate().normalize_or(Vec3::Y);
        let fov_y = (2.0 * (1.0 / projection.y_axis.y.abs().max(1e-6)).atan()).to_degrees();
        Camera {
            position,
            target: position + forward,
            up,
            fov_y,
            projection: Some(projection),
        }
    }
}

/// A surface's own material, as glTF's metallic-roughness model gives it:
/// what `input.surface` reads where the surface is drawn.
#[derive(Debug, Clone, PartialEq)]
pub struct SurfaceMaterial {
    pub name: String,
    /// Linear RGBA.
    pub base_color: [f32; 4],
    pub metallic: f32,
    pub roughness: f32,
    /// Linear RGB radiance (the factor times the emissive strength).
    pub emissive: [f32; 3],
    /// Lit only at night (lamp heads, windows); the glTF material's extras
    /// `{"night_only": true}`.
    pub night_only: bool,
    pub normal_scale: f32,
    pub textures: SurfaceTextures,
}

impl SurfaceMaterial {
    /// A material of one colour and roughness, not metallic, not lit.
    pub fn plain(name: &str, albedo: Vec3, roughness: f32) -> SurfaceMaterial {
        SurfaceMaterial {
            name: name.to_string(),
            base_color: [albedo.x, albedo.y, albedo.z, 1.0],
            metallic: 0.0,
            roughness,
            emissive: [0.0; 3],
            night_only: false,
            normal_scale: 1.0,
            textures: SurfaceTextures::default(),
        }
    }
}

/// The textures of a surface's material (RGBA8, as the asset stores them:
/// base colour and emission sRGB-encoded, the others linear).
#[derive(Debug, Clone, Default, PartialEq)]
pub struct SurfaceTextures {
    pub base_color: Option<std::sync::Arc<image::RgbaImage>>,
    pub metallic_roughness: Option<std::sync::Arc<image::RgbaImage>>,
    pub normal: Option<std::sync::Arc<image::RgbaImage>>,
    pub emissive: Option<std::sync::Arc<image::RgbaImage>>,
}
