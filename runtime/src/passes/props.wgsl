// ---- rainforge runtime: scene props (kerbs, pavements, buildings, lamps, cars)
struct PropIn {
    @location(0) position: vec3<f32>,
    @location(1) normal: vec3<f32>,
    @location(2) albedo_roughness: vec4<f32>,
    @location(3) emission: vec4<f32>, // rgb, w: 1 = lit only at night
}

struct PropOut {
    @builtin(position) clip_position: vec4<f32>,
    @location(0) world_position: vec3<f32>,
    @location(1) normal: vec3<f32>,
    @location(2) albedo_roughness: vec4<f32>,
    @location(3) emission: vec3<f32>,
}

@vertex
fn vs_props(v: PropIn) -> PropOut {
    var o: PropOut;
    o.clip_position = frame.view_proj * vec4<f32>(v.position, 1.0);
    o.world_position = v.position;
    o.normal = v.normal;
    o.albedo_roughness = v.albedo_roughness;
    o.emission = v.emission.rgb * mix(1.0, night_factor(), v.emission.w);
    return o;
}

// Rain darkens props too, less than porous asphalt; upward faces hold water.
fn wet_prop(albedo: vec3<f32>, roughness: f32, n: vec3<f32>) -> vec4<f32> {
    let w = frame.weather.y * mix(0.6, 1.0, saturate(n.y));
    return vec4<f32>(albedo * mix(1.0, 0.55, w), roughness * mix(1.0, 0.55, w));
}

@fragment
fn fs_props_gbuffer(v: PropOut) -> GBuffer {
    let n = normalize(v.normal);
    let wet = wet_prop(v.albedo_roughness.rgb, v.albedo_roughness.a, n);
    return GBuffer(
        vec4<f32>(wet.rgb, 0.0),
        vec4<f32>(n * 0.5 + 0.5, saturate(wet.a)),
        vec4<f32>(v.emission, frame.weather.y),
        vec4<f32>(0.0, 1.0, 0.0, 0.0),
    );
}

// Forward shading for the mirrored reflection pass.
@fragment
fn fs_props_forward(v: PropOut) -> @location(0) vec4<f32> {
    let n = normalize(v.normal);
    let wet = wet_prop(v.albedo_roughness.rgb, v.albedo_roughness.a, n);
    var col = wet.rgb * sky_ambient(n) + v.emission;
    let sun = normalize(lighting.sun_dir.xyz);
    col += wet.rgb / PI * lighting.sun_color.rgb * lighting.sun_dir.w * saturate(dot(n, sun)) * (1.0 - 0.8 * lighting.sky.x) * PI;
    let count = u32(lighting.params.x);
    for (var i = 0u; i < count; i++) {
        let l = light_at(i, v.world_position);
        col += wet.rgb / PI * lighting.lights_color[i].rgb * l.w * saturate(dot(n, l.xyz));
    }
    let dist = length(v.world_position - frame.camera_time.xyz);
    return vec4<f32>(fog(col, dist), 1.0);
}
