// ---- rainforge runtime: tone mapping (ACES fit) and FXAA into an sRGB target -
@group(1) @binding(0) var hdr: texture_2d<f32>;
@group(1) @binding(1) var hdr_sampler: sampler;

fn aces(x: vec3<f32>) -> vec3<f32> {
    // Narkowicz's fit of the ACES filmic curve
    return saturate((x * (2.51 * x + 0.03)) / (x * (2.43 * x + 0.59) + 0.14));
}


fn ldr(uv: vec2<f32>) -> vec3<f32> {
    return aces(textureSampleLevel(hdr, hdr_sampler, uv, 0.0).rgb * lighting.sky.y);
}

// A texel without filtering (cheaper than a sample on software rasterisers).
fn ldr_at(px: vec2<i32>, size: vec2<i32>) -> vec3<f32> {
    return aces(textureLoad(hdr, clamp(px, vec2<i32>(0), size - 1), 0).rgb * lighting.sky.y);
}

fn luma(c: vec3<f32>) -> f32 {
    return dot(c, vec3<f32>(0.299, 0.587, 0.114));
}

@fragment
fn fs_tonemap(s: Screen) -> @location(0) vec4<f32> {
    let isize = vec2<i32>(textureDimensions(hdr));
    let size = vec2<f32>(isize);
    let px = 1.0 / size;
    let p = vec2<i32>(s.position.xy);
    let c = ldr_at(p, isize);
    let nw = ldr_at(p + vec2<i32>(-1, -1), isize);
    let ne = ldr_at(p + vec2<i32>(1, -1), isize);
    let sw = ldr_at(p + vec2<i32>(-1, 1), isize);
    let se = ldr_at(p + vec2<i32>(1, 1), isize);
    let lc = luma(c);
    let lnw = luma(nw);
    let lne = luma(ne);
    let lsw = luma(sw);
    let lse = luma(se);
    let lmin = min(lc, min(min(lnw, lne), min(lsw, lse)));
    let lmax = max(lc, max(max(lnw, lne), max(lsw, lse)));
    var out = c;
    if lmax - lmin > max(0.0312, lmax * 0.125) {
        // FXAA: blend along the edge direction
        var dir = vec2<f32>(-((lnw + lne) - (lsw + lse)), (lnw + lsw) - (lne + lse));
        let reduce = max((lnw + lne + lsw + lse) * 0.03125, 1.0 / 128.0);
        let scale = 1.0 / (min(abs(dir.x), abs(dir.y)) + reduce);
        dir = clamp(dir * scale, vec2<f32>(-8.0), vec2<f32>(8.0)) * px;
        let a = 0.5 * (ldr(s.uv + dir * (1.0 / 3.0 - 0.5)) + ldr(s.uv + dir * (2.0 / 3.0 - 0.5)));
        let b = a * 0.5 + 0.25 * (ldr(s.uv - dir * 0.5) + ldr(s.uv + dir * 0.5));
        let lb = luma(b);
        out = select(b, a, lb < lmin || lb > lmax);
    }
    // the output target is sRGB: the store encodes
    return vec4<f32>(out, 1.0);
}
