// ---- rainforge runtime: the frame's label values -----------------------------
// Per pixel, from the frame's depth, G-buffer and the radiance kept before
// the effects (layer 0) and after each (layer k): the raw depth, the
// effects' opacity (1 - what they let through, which the HDR alpha
// carries), the wetness and the standing water; which effect hides most of
// the pixel and how much, which adds the largest share of its light
// without hiding it (a glow) and that share, and the albedo's luminance;
// and apart, the opacity of the drops on the glass (the lens effects, the
// last ones drawn): the world's effects' opacity leaves them out.

@group(0) @binding(0) var snapshots: texture_2d_array<f32>;
@group(0) @binding(1) var depth_map: texture_depth_2d;
@group(0) @binding(2) var g_albedo: texture_2d<f32>;
@group(0) @binding(3) var g_emission: texture_2d<f32>;
@group(0) @binding(4) var g_water: texture_2d<f32>;
// x: effects drawn this frame (RF_LENS_FROM, the first lens effect's
// number, 0 for none, is declared before)
@group(0) @binding(5) var<uniform> info: vec4<u32>;

struct Values {
    @location(0) values: vec4<f32>,
    @location(1) effects: vec4<f32>,
    @location(2) lens: vec4<f32>,
}

@vertex
fn vs_values(@builtin(vertex_index) i: u32) -> @builtin(position) vec4<f32> {
    let p = vec2<f32>(f32((i << 1u) & 2u), f32(i & 2u));
    return vec4<f32>(p * 2.0 - 1.0, 0.0, 1.0);
}

fn luminance(c: vec3<f32>) -> f32 {
    return dot(c, vec3<f32>(0.2126, 0.7152, 0.0722));
}

@fragment
fn fs_values(@builtin(position) position: vec4<f32>) -> Values {
    let px = vec2<i32>(position.xy);
    let depth = textureLoad(depth_map, px, 0);
    let albedo = textureLoad(g_albedo, px, 0);
    let wetness = textureLoad(g_emission, px, 0).a;
    let water = textureLoad(g_water, px, 0).x;
    var before = textureLoad(snapshots, px, 0, 0);
    var hides = 0.0;
    var hider = 0.0;
    var adds = 0.0;
    var adder = 0.0;
    for (var k = 1u; k <= info.x; k++) {
        let after = textureLoad(snapshots, px, k, 0);
        let through = after.a / max(before.a, 1e-6);
        let opacity = saturate(1.0 - through);
        if opacity > hides {
            hides = opacity;
            hider = f32(k);
        }
        let added = max(luminance(after.rgb) - luminance(before.rgb) * through, 0.0);
        let share = added / max(luminance(after.rgb), 1e-4);
        if share > adds {
            adds = share;
            adder = f32(k);
        }
        before = after;
    }
    // what the world's effects let through: the layer before the first
    // lens effect (a constant of the module: a second uniform in the
    // shader's arithmetic made llvmpipe compile it again at every draw)
    let world = textureLoad(snapshots, px, max(RF_LENS_FROM, 1u) - 1u, 0).a;
    let has_lens = (RF_LENS_FROM > 0u) & (RF_LENS_FROM <= info.x);
    let opacity = select(saturate(1.0 - before.a), saturate(1.0 - world), has_lens);
    let lens = select(0.0, saturate(1.0 - before.a / max(world, 1e-6)), has_lens);
    return Values(
        vec4<f32>(depth, opacity, wetness, water),
        vec4<f32>(hider + 32.0 * adder, hides, adds, luminance(albedo.rgb)),
        vec4<f32>(lens, 0.0, 0.0, 0.0),
    );
}
