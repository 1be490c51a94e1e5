//! What every part of a frame reads: the state that changes per frame, the
//! frame's uniforms and the WGSL every pass links with. Nothing here knows
//! a pass, a resource or a material (the context the passes encode with is
//! [`crate::passes::context`]).

pub mod uniforms;

use glam::Vec3;

/// The WGSL every pass of the frame links with: the frame and lighting
/// uniforms, the sky, shared lighting functions.
pub(crate) const COMMON: &str = include_str!("common.wgsl");
/// The full-screen triangle of post passes.
pub(crate) const FULLSCREEN: &str = include_str!("fullscreen.wgsl");

/// Everything that changes per frame.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FrameState {
    pub camera: crate::scene::Camera,
    /// Animation time, seconds.
    pub time: f32,
    /// What materials and effects read of the weather (rain rate, wetness,
    /// water level, wind), as the weather declaration lays it out.
    pub weather: rainforge_graph::WeatherBlock,
    /// Towards the sun.
    pub sun_dir: Vec3,
    pub night: bool,
    pub cloudiness: f32,
    /// Extinction of rain and fog, 1/m.
    pub extinction: f32,
    pub reflections: bool,
    /// Water film above the road texture, mm (under every wheel).
    pub water_film_mm: f32,
    /// Water held in the road's texture, mm (its mean depth x wetness).
    pub texture_water_mm: f32,
    /// Depth of a full puddle, mm (the material's water depth 1).
    pub puddle_depth_mm: f32,
    /// Speed of the traffic, km/h, instead of the scene's; none: the
    /// scene's.
    pub car_speed_kmh: Option<f32>,
    /// The camera's exposure time, s (the motion blur of rain streaks).
    pub exposure: f32,
    /// The camera's velocity, m/s (streaks lean against it).
    pub camera_velocity: Vec3,
    /// Whether the effects run (`render --no-effects` turns them off).
    pub effects: bool,
    /// Whether rain is drawn drop by drop all the way, its layer left out
    /// (`render --rain-detail full`, the reference the layer is held to).
    pub full_rain_detail: bool,
    /// Whether the water simulations run (`render --no-simulation` turns
    /// them off; the preset's `water.simulation` too).
    pub simulation: bool,
    /// Drops through a horizontal m² per second (the weather model's).
    pub drop_flux_m2_s: f32,
    /// Whether a renderer that labels its frames labels this one
    /// ([`crate::Renderer::set_labels`]).
    pub labels: bool,
    /// A clock running faster than the frames (the editor's preview playing
    /// a minute of rain a second): a frame later than the last carries the
    /// effects and the water on from where they were, a few steps, instead
    /// of simulating every step between or starting them again. Such a
    /// frame is not the one a render at that time gives; off for renders.
    pub continuous: bool,
}

/// The most steps a continuous frame ([`FrameState::continuous`]) runs of
/// each simulation.
pub const CONTINUOUS_STEPS: u64 = 1;

/// The default exposure time of the camera, s.
pub const DEFAULT_EXPOSURE_S: f32 = 1.0 / 60.0;

impl FrameState {
    /// The frame's weather block, as materials and effects read it.
    pub fn weather_block(&self) -> rainforge_graph::WeatherBlock {
        self.weather
    }

    /// What a material sees at a point of the road (y = 0) in this frame,
    /// for its evaluation on the CPU.
    pub fn surface_at(&self, at: Vec3) -> rainforge_graph::eval::Surface {
        rainforge_graph::eval::Surface {
            world_position: at.to_array(),
            uv: [at.x + crate::scene::ROAD_WIDTH / 2.0, at.z],
            normal: [0.0, 1.0, 0.0],
            view_dir: (self.camera.position - at).normalize_or_zero().to_array(),
            time: self.time,
            weather: self.weather_block(),
            ..Default::default()
        }
    }
}

/// The vertex layout of the scene's surfaces and the cars (the material
/// contract's vertex stage: position, normal, uv, tangent).
pub(crate) fn surface_vertex_layout() -> wgpu::VertexBufferLayout<'static> {
    const ATTRS: [wgpu::VertexAttribute; 4] =
        wgpu::vertex_attr_array![0 => Float32x3, 1 => Float32x3, 2 => Float32x2, 3 => Float32x4];
    wgpu::VertexBufferLayout {
        array_stride: std::mem::size_of::<crate::scene::RoadVertex>() as u64,
        step_mode: wgpu::VertexStepMode::Vertex,
        attributes: &ATTRS,
    }
}
