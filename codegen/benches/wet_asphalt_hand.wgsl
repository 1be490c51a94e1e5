// Hand-written wet asphalt: the same formula as examples/wet_asphalt.ron, written
// directly against the shader contract, to compare the generated code with.
// ---- rainforge shader contract v1 -------------------------------------------
// The weather block, driven by the rain-control model.
struct Weather {
    rain_rate: f32,     // mm/h
    wetness: f32,       // 0 dry .. 1 drenched
    water_level: f32,   // 0 none .. 1 full puddles
    wind: vec2<f32>,    // m/s over the ground (x, z)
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

// ---- helpers ----------------------------------------------------------------

// PCG hash of one 32-bit word.
fn rf_hash_u32(x: u32) -> u32 {
    let s = x * 747796405u + 2891336453u;
    let w = ((s >> ((s >> 28u) + 4u)) ^ s) * 277803737u;
    return (w >> 22u) ^ w;
}

// Hash of a lattice cell and a seed.
fn rf_hash_cell(cell: vec2<i32>, seed: u32) -> u32 {
    return rf_hash_u32(bitcast<u32>(cell.x) ^ rf_hash_u32(bitcast<u32>(cell.y) ^ rf_hash_u32(seed)));
}

// Unit gradient of a lattice cell.
fn rf_cell_gradient(cell: vec2<i32>, seed: u32) -> vec2<f32> {
    let a = f32(rf_hash_cell(cell, seed) >> 8u) * (6.2831853 / 16777216.0);
    return vec2<f32>(cos(a), sin(a));
}

// Gradient (Perlin-style) noise remapped to [0, 1].
fn rf_gradient_noise(p: vec2<f32>, seed: u32) -> f32 {
    let i = vec2<i32>(floor(p));
    let f = fract(p);
    let u = f * f * f * (f * (f * 6.0 - 15.0) + 10.0);
    let a = dot(rf_cell_gradient(i, seed), f);
    let b = dot(rf_cell_gradient(i + vec2<i32>(1, 0), seed), f - vec2<f32>(1.0, 0.0));
    let c = dot(rf_cell_gradient(i + vec2<i32>(0, 1), seed), f - vec2<f32>(0.0, 1.0));
    let d = dot(rf_cell_gradient(i + vec2<i32>(1, 1), seed), f - vec2<f32>(1.0, 1.0));
    return clamp(0.5 + 0.70710678 * mix(mix(a, b, u.x), mix(c, d, u.x), u.y), 0.0, 1.0);
}

// fBm of gradient noise, normalised to [0, 1].
fn rf_fbm_gradient(p: vec2<f32>, octaves: i32, lacunarity: f32, gain: f32, seed: u32) -> f32 {
    var sum = 0.0;
    var amplitude = 1.0;
    var norm = 0.0;
    var q = p;
    for (var o = 0; o < octaves; o++) {
        sum += amplitude * rf_gradient_noise(q, seed + u32(o) * 1013u);
        norm += amplitude;
        amplitude *= gain;
        q *= lacunarity;
    }
    return sum / max(norm, 1e-6);
}

// Paint mask of a two-lane road: edge lines and a dashed centre line.
fn rf_lane_markings(uv: vec2<f32>, road_width: f32, line_width: f32, edge_inset: f32, dash_length: f32, gap_length: f32) -> f32 {
    let x = uv.x;
    let hw = 0.5 * line_width;
    let aa = max(fwidth(x), 1e-4);
    let left = 1.0 - smoothstep(hw - aa, hw + aa, abs(x - edge_inset - hw));
    let right = 1.0 - smoothstep(hw - aa, hw + aa, abs(x - (road_width - edge_inset - hw)));
    let centre = 1.0 - smoothstep(hw - aa, hw + aa, abs(x - 0.5 * road_width));
    let period = max(dash_length + gap_length, 1e-3);
    let s = fract(uv.y / period) * period;
    let av = max(fwidth(uv.y), 1e-4);
    let dash = smoothstep(0.0, av, s) * (1.0 - smoothstep(dash_length - av, dash_length + av, s));
    return max(max(left, right), centre * dash);
}

// ---- material -----------------------------------------------------------------
fn material(surface: MaterialInput) -> MaterialOutput {
    let grain = rf_fbm_gradient(surface.uv * 6.0, 3, 2.0, 0.5, 11u);
    let asphalt = mix(vec3<f32>(0.035, 0.035, 0.04), vec3<f32>(0.11, 0.105, 0.1), grain);
    let paint = rf_lane_markings(surface.uv, 7.0, 0.15, 0.3, 3.0, 9.0);
    let albedo = mix(asphalt, vec3<f32>(0.75, 0.75, 0.72), paint);
    let roughness = mix(0.85, 0.55, paint);
    let wetness = surface.weather.wetness;
    let w = saturate(wetness);
    let smoothness = min(1.0, (1.0 - roughness) * mix(1.0, 2.5, w));
    return MaterialOutput(albedo * mix(1.0, 0.3, w), 1.0 - smoothness, 0.0, vec3<f32>(0.0, 0.0, 1.0), vec3<f32>(0.0), wetness, 0.0);
}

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
        Weather(frame.weather.x, frame.weather.y, frame.weather.z, frame.wind.xy),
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
