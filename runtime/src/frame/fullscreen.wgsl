// ---- rainforge runtime: full-screen passes -----------------------------------
struct Screen {
    @builtin(position) position: vec4<f32>,
    @location(0) uv: vec2<f32>,
}

@vertex
fn vs_fullscreen(@builtin(vertex_index) i: u32) -> Screen {
    let p = vec2<f32>(f32((i << 1u) & 2u), f32(i & 2u));
    var o: Screen;
    o.position = vec4<f32>(p * 2.0 - 1.0, 0.0, 1.0);
    o.uv = vec2<f32>(p.x, 1.0 - p.y);
    return o;
}

fn view_ray(uv: vec2<f32>, depth: f32) -> vec3<f32> {
    let ndc = vec4<f32>(uv.x * 2.0 - 1.0, 1.0 - uv.y * 2.0, depth, 1.0);
    let w = lighting.inv_view_proj * ndc;
    return w.xyz / w.w;
}

fn sky_with_fog(d: vec3<f32>) -> vec3<f32> {
    return fog(sky_radiance(d), 3000.0 * (1.0 - 0.9 * saturate(d.y)));
}

// Sky behind the mirrored scene of the reflection pass: the main camera's
// ray for this pixel, mirrored in the road plane.
@fragment
fn fs_sky(s: Screen) -> @location(0) vec4<f32> {
    let d = normalize(view_ray(s.uv, 1.0) - view_ray(s.uv, 0.0));
    return vec4<f32>(sky_with_fog(vec3<f32>(d.x, -d.y, d.z)), 1.0);
}
