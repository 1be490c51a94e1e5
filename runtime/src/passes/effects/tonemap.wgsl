// ---- rainforge runtime: tone mapping after the effects ----------------------
@group(1) @binding(0) var hdr_in: texture_2d<f32>;

@fragment
fn fs_tonemap(s: Screen) -> @location(0) vec4<f32> {
    let c = textureLoad(hdr_in, vec2<i32>(s.position.xy), 0).rgb;
    return vec4<f32>(aces(c * lighting.sky.y), 1.0);
}
