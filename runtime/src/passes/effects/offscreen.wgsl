// Off-screen particles (after GPU Gems 3, chapter 23): an effect drawn at
// a fraction of the frame's resolution against the scene's depth brought
// down to it, then composited over the frame with an upsample that keeps
// to the scene's depth edges. `RF_FACTOR` (full-resolution pixels per side
// of a low-resolution one) and the projection's `RF_NEAR` and `RF_FAR` are
// declared before.

@group(0) @binding(0) var full_depth: texture_depth_2d;
@group(0) @binding(1) var low_color: texture_2d<f32>;
@group(0) @binding(2) var low_depth: texture_depth_2d;

@vertex
fn vs_offscreen(@builtin(vertex_index) i: u32) -> @builtin(position) vec4<f32> {
    let p = vec2<f32>(f32((i << 1u) & 2u), f32(i & 2u));
    return vec4<f32>(p * 2.0 - 1.0, 0.0, 1.0);
}

// The nearest depth of the block of full-resolution pixels under a
// low-resolution one: the particles hide behind whatever is in front in it.
@fragment
fn fs_depth_down(@builtin(position) p: vec4<f32>) -> @builtin(frag_depth) f32 {
    let size = vec2<i32>(textureDimensions(full_depth));
    let base = vec2<i32>(p.xy) * RF_FACTOR;
    var d = 1.0;
    for (var y = 0; y < RF_FACTOR; y = y + 1) {
        for (var x = 0; x < RF_FACTOR; x = x + 1) {
            let at = min(base + vec2<i32>(x, y), size - vec2<i32>(1));
            d = min(d, textureLoad(full_depth, at, 0));
        }
    }
    return d;
}

fn rf_linear(d: f32) -> f32 {
    return RF_NEAR * RF_FAR / max(RF_FAR - d * (RF_FAR - RF_NEAR), 1e-6);
}

// The low-resolution radiance and transmittance at a full-resolution
// pixel: the four texels around it, bilinear, each weighed down by how far
// its depth lies from the pixel's (so that a particle in front of a wall
// does not bleed onto the wall's edge, nor the wall's hiding onto the sky).
@fragment
fn fs_composite(@builtin(position) p: vec4<f32>) -> @location(0) vec4<f32> {
    let low = vec2<i32>(textureDimensions(low_color));
    let z = rf_linear(textureLoad(full_depth, vec2<i32>(p.xy), 0));
    let u = p.xy / f32(RF_FACTOR) - 0.5;
    let i0 = vec2<i32>(floor(u));
    let f = u - floor(u);
    var sum = vec4<f32>(0.0);
    var weight = 0.0;
    for (var k = 0; k < 4; k = k + 1) {
        let o = vec2<i32>(k & 1, k >> 1u);
        let at = clamp(i0 + o, vec2<i32>(0), low - vec2<i32>(1));
        let b = mix(1.0 - f.x, f.x, f32(o.x)) * mix(1.0 - f.y, f.y, f32(o.y));
        let zl = rf_linear(textureLoad(low_depth, at, 0));
        let close = 1.0 / (1e-3 + abs(zl - z) / max(z, 1e-3));
        let w = b * close * close + 1e-6;
        sum = sum + w * textureLoad(low_color, at, 0);
        weight = weight + w;
    }
    let c = sum / weight;
    // premultiplied radiance, and what it lets through as 1 - alpha
    return vec4<f32>(c.rgb, 1.0 - c.a);
}
