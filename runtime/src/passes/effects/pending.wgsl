// What waits at the lower resolutions, composited once into a frame-sized
// target (over nothing: no light, everything let through), then laid over
// a copy of the frame: a labelled frame's snapshot after each effect holds
// the frame as it will be drawn.

@group(0) @binding(0) var pending: texture_2d<f32>;

@vertex
fn vs_pending(@builtin(vertex_index) i: u32) -> @builtin(position) vec4<f32> {
    let p = vec2<f32>(f32((i << 1u) & 2u), f32(i & 2u));
    return vec4<f32>(p * 2.0 - 1.0, 0.0, 1.0);
}

@fragment
fn fs_pending_over(@builtin(position) p: vec4<f32>) -> @location(0) vec4<f32> {
    let c = textureLoad(pending, vec2<i32>(p.xy), 0);
    return vec4<f32>(c.rgb, 1.0 - c.a);
}
