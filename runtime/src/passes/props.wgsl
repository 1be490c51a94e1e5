// ---- rainforge runtime: forward shading of the scene's surfaces and the
// cars in the planar reflection, from their materials' factors
struct PropOut {
    @builtin(position) clip_position: vec4<f32>,
    @location(0) world_position: vec3<f32>,
    @location(1) normal: vec3<f32>,
    @location(2) albedo_roughness: vec4<f32>,
    // rgb: emission, w: metallic
    @location(3) emission: vec4<f32>,
}

// In the blurred, half-resolution mirror, a surface is wet by the
// `wet.porous` node's function (Lagarde: porous materials darken, metals
// and smooth paint do not), by the weather's wetness, walls less.
fn wet_prop(albedo: vec3<f32>, roughness: f32, metallic: f32, n: vec3<f32>) -> vec4<f32> {
    let w = frame.weather.y * mix(0.6, 1.0, saturate(n.y));
    let wet = rf_wet_porous(albedo, roughness, metallic, w);
    return vec4<f32>(wet.albedo, wet.roughness);
}

// Forward shading for the mirrored reflection pass.
@fragment
fn fs_props_forward(v: PropOut) -> @location(0) vec4<f32> {
    let n = normalize(v.normal);
    let wet = wet_prop(v.albedo_roughness.rgb, v.albedo_roughness.a, v.emission.w, n);
    var col = wet.rgb * sky_ambient(n) + v.emission.rgb;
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
