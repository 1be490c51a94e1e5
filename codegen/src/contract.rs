//! The shader contract between generated materials and the runtime.
//!
//! The runtime owns the vertex stage, lighting and the frame uniforms; a
//! material graph compiles to `fn material(surface: MaterialInput) ->
//! MaterialOutput`. The generated module also carries a fragment entry point,
//! [`FRAGMENT_ENTRY`], that evaluates the material for the vertex stage's
//! [`VertexOutput`] and writes it to a G-buffer of [`GBUFFER_TARGETS`] colour
//! targets, which the runtime's lighting pass reads:
//!
//! | target | .rgb                 | .a        |
//! |--------|----------------------|-----------|
//! | 0      | base colour (linear) | metallic  |
//! | 1      | world normal * 0.5 + 0.5 | roughness |
//! | 2      | emission             | wetness   |
//! | 3      | x: water depth, y: 1 where shaded |  |
//!
//! Bind groups: group [`FRAME_GROUP`] belongs to the runtime (binding 0: the
//! `Frame` uniform below; since version 2, bindings 2 to 5: the water
//! simulations' uniform, ripple map, wave map and sampler, declared by the
//! `rf_water` helper only in modules whose graph samples them, so a version 1
//! module is a version 2 module that samples no water); group
//! [`MATERIAL_GROUP`] to the material (binding 0:
//! its parameter uniform, binding 1: the sampler, then one binding per
//! texture, in the order the interface lists them). Since version 3, group
//! [`SURFACE_GROUP`] belongs to the scene's surface the material is drawn on,
//! bound per draw (binding 0: its glTF factors, 1: a sampler, 2 to 5: its
//! base colour, metallic-roughness, normal and emissive textures), declared
//! by the `rf_surface` helper only in modules that read `input.surface`; a
//! module records version 3 only then, so one that does not runs where
//! version 2 does.

/// Version of this contract; a module records the oldest version that runs
/// it, bundles record that, and the runtime reads every version up to this
/// one.
pub const CONTRACT_VERSION: u32 = 3;
/// The version a module needs that reads no scene surface.
pub const CONTRACT_VERSION_WITHOUT_SURFACE: u32 = 2;
pub const FRAME_GROUP: u32 = 0;
pub const MATERIAL_GROUP: u32 = 1;
pub const SURFACE_GROUP: u32 = 3;
pub const PARAMS_BINDING: u32 = 0;
pub const SAMPLER_BINDING: u32 = 1;
pub const FIRST_TEXTURE_BINDING: u32 = 2;
pub const FRAGMENT_ENTRY: &str = "fs_material";
pub const MATERIAL_FUNCTION: &str = "material";
pub const GBUFFER_TARGETS: u32 = 4;

/// Types and runtime-owned bindings every generated module starts with.
pub const PRELUDE: &str = r#"// ---- rainforge shader contract v1 -------------------------------------------
// The weather block, driven by the rain-control model.
struct Weather {
    rain_rate: f32,     // mm/h
    wetness: f32,       // 0 dry .. 1 drenched
    water_level: f32,   // 0 none .. 1 full puddles
    wind: vec2<f32>,    // m/s over the ground (x, z)
    drop_scale: f32,    // drops relative to the rate's (a pinned streak density; 1 unpinned)
    splash_probability: f32, // share of landing drops that splash
}

struct MaterialInput {
    world_position: vec3<f32>,
    uv: vec2<f32>,
    normal: vec3<f32>,   // world space, unit
    view_dir: vec3<f32>, // towards the camera, unit
    time: f32,           // seconds
    weather: Weather,
}

struct MaterialOutput {
    base_color: vec3<f32>,
    roughness: f32,
    metallic: f32,
    normal: vec3<f32>,   // tangent space
    emission: vec3<f32>,
    wetness: f32,
    water_depth: f32,
}

// Frame uniforms, owned by the runtime.
struct Frame {
    view_proj: mat4x4<f32>,
    camera_time: vec4<f32>, // xyz: camera position, w: time in seconds
    weather: vec4<f32>,     // rain rate mm/h, wetness, water level, unused
    wind: vec4<f32>,        // xy: wind (x, z) m/s
    rain: vec4<f32>,        // x: drop scale, y: splash probability
}

@group(0) @binding(0) var<uniform> frame: Frame;

// What the runtime's vertex stage passes on.
struct VertexOutput {
    @builtin(position) clip_position: vec4<f32>,
    @location(0) world_position: vec3<f32>,
    @location(1) uv: vec2<f32>,
    @location(2) normal: vec3<f32>,
    @location(3) tangent: vec4<f32>, // xyz: world tangent, w: bitangent sign
}

struct GBuffer {
    @location(0) albedo_metallic: vec4<f32>,
    @location(1) normal_roughness: vec4<f32>,
    @location(2) emission_wetness: vec4<f32>,
    @location(3) water: vec4<f32>,
}
"#;

/// The fragment entry point every generated module ends with.
pub const EPILOGUE: &str = r#"
// ---- rainforge shader contract v1: G-buffer entry point --------------------
@fragment
fn fs_material(v: VertexOutput) -> GBuffer {
    let n = normalize(v.normal);
    let surface = MaterialInput(
        v.world_position,
        v.uv,
        n,
        normalize(frame.camera_time.xyz - v.world_position),
        frame.camera_time.w,
        Weather(frame.weather.x, frame.weather.y, frame.weather.z, frame.wind.xy, frame.rain.x, frame.rain.y),
    );
    let m = material(surface);
    let t = normalize(v.tangent.xyz - n * dot(n, v.tangent.xyz));
    let b = cross(n, t) * v.tangent.w;
    let world_normal = normalize(t * m.normal.x + b * m.normal.y + n * m.normal.z);
    return GBuffer(
        vec4<f32>(m.base_color, saturate(m.metallic)),
        vec4<f32>(world_normal * 0.5 + 0.5, saturate(m.roughness)),
        vec4<f32>(m.emission, saturate(m.wetness)),
        vec4<f32>(max(m.water_depth, 0.0), 1.0, 0.0, 0.0),
    );
}
"#;
