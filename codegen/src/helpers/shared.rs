//! The WGSL helpers of the material and field nodes (noise, road, normals,
//! wet surfaces, water, fields), in emission order.

use super::helper::Helper;

pub const HELPERS: &[Helper] = &[
    Helper {
        name: "rf_hash_u32",
        deps: &[],
        code: r#"// PCG hash of one 32-bit word.
fn rf_hash_u32(x: u32) -> u32 {
    let s = x * 747796405u + 2891336453u;
    let w = ((s >> ((s >> 28u) + 4u)) ^ s) * 277803737u;
    return (w >> 22u) ^ w;
}
"#,
    },
    Helper {
        name: "rf_hash_cell",
        deps: &["rf_hash_u32"],
        code: r#"// Hash of a lattice cell and a seed.
fn rf_hash_cell(cell: vec2<i32>, seed: u32) -> u32 {
    return rf_hash_u32(bitcast<u32>(cell.x) ^ rf_hash_u32(bitcast<u32>(cell.y) ^ rf_hash_u32(seed)));
}
"#,
    },
    Helper {
        name: "rf_rand_cell",
        deps: &["rf_hash_cell"],
        code: r#"// Uniform random number in [0, 1] per lattice cell.
fn rf_rand_cell(cell: vec2<i32>, seed: u32) -> f32 {
    return f32(rf_hash_cell(cell, seed) >> 8u) * (1.0 / 16777215.0);
}
"#,
    },
    Helper {
        name: "rf_value_noise",
        deps: &["rf_rand_cell"],
        code: r#"// Value noise in [0, 1].
fn rf_value_noise(p: vec2<f32>, seed: u32) -> f32 {
    let i = vec2<i32>(floor(p));
    let f = fract(p);
    let u = f * f * (3.0 - 2.0 * f);
    let a = rf_rand_cell(i, seed);
    let b = rf_rand_cell(i + vec2<i32>(1, 0), seed);
    let c = rf_rand_cell(i + vec2<i32>(0, 1), seed);
    let d = rf_rand_cell(i + vec2<i32>(1, 1), seed);
    return mix(mix(a, b, u.x), mix(c, d, u.x), u.y);
}
"#,
    },
    Helper {
        name: "rf_gradient_noise",
        deps: &["rf_hash_cell"],
        code: r#"// Unit gradient of a lattice cell.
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
"#,
    },
    Helper {
        name: "rf_fbm_gradient",
        deps: &["rf_gradient_noise"],
        code: r#"// fBm of gradient noise, normalised to [0, 1].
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
"#,
    },
    Helper {
        name: "rf_fbm_value",
        deps: &["rf_value_noise"],
        code: r#"// fBm of value noise, normalised to [0, 1].
fn rf_fbm_value(p: vec2<f32>, octaves: i32, lacunarity: f32, gain: f32, seed: u32) -> f32 {
    var sum = 0.0;
    var amplitude = 1.0;
    var norm = 0.0;
    var q = p;
    for (var o = 0; o < octaves; o++) {
        sum += amplitude * rf_value_noise(q, seed + u32(o) * 1013u);
        norm += amplitude;
        amplitude *= gain;
        q *= lacunarity;
    }
    return sum / max(norm, 1e-6);
}
"#,
    },
    Helper {
        name: "rf_cellular",
        deps: &["rf_hash_cell", "rf_hash_u32"],
        code: r#"struct RfCellular {
    distance: f32,
    cell: f32,
}

// Worley noise: distance to the nearest feature point, one per cell.
fn rf_cellular(p: vec2<f32>, jitter: f32, seed: u32) -> RfCellular {
    let i = vec2<i32>(floor(p));
    let f = fract(p);
    var best = 8.0;
    var id = 0.0;
    for (var y = -1; y <= 1; y++) {
        for (var x = -1; x <= 1; x++) {
            let h = rf_hash_cell(i + vec2<i32>(x, y), seed);
            let o = vec2<f32>(f32(h & 0xffffu), f32(h >> 16u)) * (1.0 / 65535.0);
            let d = length(vec2<f32>(f32(x), f32(y)) + 0.5 + jitter * (o - 0.5) - f);
            if d < best {
                best = d;
                id = f32(rf_hash_u32(h) >> 8u) * (1.0 / 16777215.0);
            }
        }
    }
    return RfCellular(best, id);
}
"#,
    },
    Helper {
        name: "rf_remap",
        deps: &[],
        code: r#"// x mapped linearly from [in_min, in_max] to [out_min, out_max].
fn rf_remap(x: f32, in_min: f32, in_max: f32, out_min: f32, out_max: f32) -> f32 {
    return out_min + (x - in_min) / (in_max - in_min) * (out_max - out_min);
}
"#,
    },
    Helper {
        name: "rf_remap2",
        deps: &[],
        code: r#"fn rf_remap2(x: vec2<f32>, in_min: vec2<f32>, in_max: vec2<f32>, out_min: vec2<f32>, out_max: vec2<f32>) -> vec2<f32> {
    return out_min + (x - in_min) / (in_max - in_min) * (out_max - out_min);
}
"#,
    },
    Helper {
        name: "rf_remap3",
        deps: &[],
        code: r#"fn rf_remap3(x: vec3<f32>, in_min: vec3<f32>, in_max: vec3<f32>, out_min: vec3<f32>, out_max: vec3<f32>) -> vec3<f32> {
    return out_min + (x - in_min) / (in_max - in_min) * (out_max - out_min);
}
"#,
    },
    Helper {
        name: "rf_remap4",
        deps: &[],
        code: r#"fn rf_remap4(x: vec4<f32>, in_min: vec4<f32>, in_max: vec4<f32>, out_min: vec4<f32>, out_max: vec4<f32>) -> vec4<f32> {
    return out_min + (x - in_min) / (in_max - in_min) * (out_max - out_min);
}
"#,
    },
    Helper {
        name: "rf_lane_markings",
        deps: &[],
        code: r#"// Paint mask of a two-lane road: edge lines and a dashed centre line.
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
"#,
    },
    Helper {
        name: "rf_rut_profile",
        deps: &[],
        code: r#"// Height across a lane worn by two wheel tracks: 0 on the crown, -depth in a rut.
fn rf_rut_profile(uv: vec2<f32>, road_width: f32, track_width: f32, rut_width: f32, depth: f32) -> f32 {
    let lane = max(0.5 * road_width, 1e-3);
    let lx = uv.x - lane * floor(uv.x / lane);
    let c = 0.5 * lane;
    let hw = max(0.5 * rut_width, 1e-3);
    let d1 = (lx - (c - 0.5 * track_width)) / hw;
    let d2 = (lx - (c + 0.5 * track_width)) / hw;
    let r1 = max(0.0, 1.0 - d1 * d1);
    let r2 = max(0.0, 1.0 - d2 * d2);
    return -depth * max(r1 * r1, r2 * r2);
}
"#,
    },
    Helper {
        name: "rf_safe_normalize",
        deps: &[],
        code: r#"// Unit vector, or +z for a zero vector.
fn rf_safe_normalize(v: vec3<f32>) -> vec3<f32> {
    let l = length(v);
    return select(vec3<f32>(0.0, 0.0, 1.0), v / max(l, 1e-12), l > 1e-12);
}
"#,
    },
    Helper {
        name: "rf_height_to_normal",
        deps: &[],
        code: r#"// Tangent-space normal of a height field h(uv) from screen-space derivatives.
fn rf_height_to_normal(h: f32, uv: vec2<f32>, strength: f32) -> vec3<f32> {
    let dhdx = dpdx(h);
    let dhdy = dpdy(h);
    let duvdx = dpdx(uv);
    let duvdy = dpdy(uv);
    let det = duvdx.x * duvdy.y - duvdx.y * duvdy.x;
    let g = vec2<f32>(dhdx * duvdy.y - dhdy * duvdx.y, duvdx.x * dhdy - duvdy.x * dhdx) / select(1.0, det, abs(det) > 1e-20);
    let grad = select(vec2<f32>(0.0), g, abs(det) > 1e-20);
    return normalize(vec3<f32>(-strength * grad.x, -strength * grad.y, 1.0));
}
"#,
    },
    Helper {
        name: "rf_normal_blend_udn",
        deps: &["rf_safe_normalize"],
        code: r#"// UDN blend of two tangent-space normals.
fn rf_normal_blend_udn(base: vec3<f32>, detail: vec3<f32>) -> vec3<f32> {
    return rf_safe_normalize(vec3<f32>(base.xy + detail.xy, base.z));
}
"#,
    },
    Helper {
        name: "rf_normal_strength",
        deps: &["rf_safe_normalize"],
        code: r#"// Scales a tangent-space normal's deviation from flat.
fn rf_normal_strength(n: vec3<f32>, strength: f32) -> vec3<f32> {
    return rf_safe_normalize(vec3<f32>(n.xy * strength, n.z));
}
"#,
    },
    Helper {
        name: "rf_wet",
        deps: &[],
        code: r#"struct RfWet {
    albedo: vec3<f32>,
    roughness: f32,
}
"#,
    },
    Helper {
        name: "rf_wet_darken_gloss",
        deps: &["rf_wet"],
        code: r#"// Wet darkening and gloss: albedo *= lerp(1, 0.3, wet); smoothness = min(1, smoothness * lerp(1, 2.5, wet)).
fn rf_wet_darken_gloss(albedo: vec3<f32>, roughness: f32, wetness: f32) -> RfWet {
    let w = saturate(wetness);
    let smoothness = min(1.0, (1.0 - roughness) * mix(1.0, 2.5, w));
    return RfWet(albedo * mix(1.0, 0.3, w), 1.0 - smoothness);
}
"#,
    },
    Helper {
        name: "rf_wet_porous",
        deps: &["rf_wet"],
        code: r#"// Lagarde's porous wet surface.
fn rf_wet_porous(albedo: vec3<f32>, roughness: f32, metallic: f32, wetness: f32) -> RfWet {
    let w = saturate(wetness);
    let gloss = 1.0 - roughness;
    let porosity = saturate(((1.0 - gloss) - 0.5) / 0.4);
    let factor = mix(1.0, 0.2, (1.0 - metallic) * porosity);
    let wet_gloss = mix(1.0, gloss, mix(1.0, factor, 0.5 * w));
    return RfWet(albedo * mix(1.0, factor, w), 1.0 - wet_gloss);
}
"#,
    },
    Helper {
        name: "rf_wet_film",
        deps: &["rf_wet"],
        code: r#"// A water film over the surface (Lekner & Dorf): the diffuse light under
// it crosses it twice and is trapped by total internal reflection, where
// the surface is rough (porous) enough for the water to meet it.
fn rf_wet_film(albedo: vec3<f32>, roughness: f32, metallic: f32, wetness: f32) -> RfWet {
    let porosity = saturate((roughness - 0.5) / 0.4);
    let w = saturate(wetness) * porosity * (1.0 - saturate(metallic));
    let film = 0.5175 / (1.0 - 0.472 * saturate(albedo));
    let smoothness = min(1.0, (1.0 - roughness) * mix(1.0, 2.5, saturate(wetness)));
    return RfWet(albedo * mix(vec3<f32>(1.0), film, w), 1.0 - smoothness);
}
"#,
    },
    Helper {
        name: "rf_puddle_mask",
        deps: &[],
        code: r#"struct RfPuddle {
    mask: f32,
    depth: f32,
}

// Puddles where the water level rises above the blended ground (puddle map: 1 low; height: negative low).
fn rf_puddle_mask(puddle_map: f32, height: f32, water_level: f32, height_weight: f32, softness: f32) -> RfPuddle {
    let ground = mix(1.0 - puddle_map, saturate(1.0 + height), saturate(height_weight));
    let depth = max(0.0, water_level - ground);
    return RfPuddle(saturate(depth / max(softness, 1e-4)), depth);
}
"#,
    },
    Helper {
        name: "rf_puddle_surface",
        deps: &["rf_safe_normalize"],
        code: r#"struct RfPuddleSurface {
    albedo: vec3<f32>,
    roughness: f32,
    normal: vec3<f32>,
}

// Standing water over a surface.
fn rf_puddle_surface(albedo: vec3<f32>, roughness: f32, normal: vec3<f32>, puddle: f32, water_normal: vec3<f32>, water_roughness: f32) -> RfPuddleSurface {
    let p = saturate(puddle);
    return RfPuddleSurface(mix(albedo, 0.8 * albedo, p), mix(roughness, water_roughness, p), rf_safe_normalize(mix(normal, water_normal, p)));
}
"#,
    },
    Helper {
        name: "rf_water",
        deps: &["rf_safe_normalize"],
        code: r#"// ---- rainforge shader contract v2: the runtime's water simulations --------
// Both maps are rgba: x the height (mm), yz its slope along world x and z
// (m per m). The ripple map tiles; the wave map covers one road section.
struct RfWaterFrame {
    ripples: vec4<f32>, // x: tile side, m; y: 1 while the simulation runs
    waves: vec4<f32>,   // xy: the section's corner (x, z), m; z: its side, m; w: 1 while it runs
}

@group(0) @binding(2) var<uniform> rf_water_frame: RfWaterFrame;
@group(0) @binding(3) var rf_ripple_map: texture_2d<f32>;
@group(0) @binding(4) var rf_wave_map: texture_2d<f32>;
@group(0) @binding(5) var rf_water_sampler: sampler;

struct RfWater {
    height: f32,
    normal: vec3<f32>,
    roughness: f32,
}

// How much of a map with cells of `cell` m a pixel sees: a pixel over n x n
// cells sees their mean slope, whose spread over uncorrelated ripples falls
// as 1 / n (sampling the map's one level instead would alias into speckle).
fn rf_water_resolved(p: vec3<f32>, cell: f32) -> f32 {
    return 1.0 / max(1.0, length(fwidth(p.xz)) / max(cell, 1e-6));
}

// A height (mm) and its world slope added to a tangent-space normal of the
// road (tangent +x, bitangent -z).
fn rf_water_add(normal: vec3<f32>, height: f32, slope: vec2<f32>) -> RfWater {
    return RfWater(height, rf_safe_normalize(vec3<f32>(normal.x - slope.x, normal.y + slope.y, normal.z)), 0.0);
}

// A map's sample seen by a pixel that resolves `seen` of it: the resolved
// slope tilts the normal, the rest roughens the water (its slope variance
// added to the squared roughness).
fn rf_water_seen(normal: vec3<f32>, roughness: f32, m: vec4<f32>, strength: f32, seen: f32) -> RfWater {
    let slope = m.yz * strength;
    var w = rf_water_add(normal, m.x * strength, slope * seen);
    w.roughness = min(1.0, sqrt(roughness * roughness + 2.0 * dot(slope, slope) * (1.0 - seen * seen)));
    return w;
}
"#,
    },
    Helper {
        name: "rf_water_ambient",
        deps: &["rf_water"],
        code: r#"// Four swells scrolled with the wind (thesis 4.4.1): deep-water speeds,
// slopes falling with frequency.
fn rf_water_ambient(p: vec3<f32>, t: f32, wind: vec2<f32>, normal: vec3<f32>, strength: f32, scale: f32, speed: f32) -> RfWater {
    let gust = 0.6 + 0.1 * min(length(wind), 10.0);
    let drift = (0.3 + 0.15 * length(wind)) * speed;
    let s = max(scale, 1e-3);
    var height = 0.0;
    var slope = vec2<f32>(0.0);
    let dirs = array<vec2<f32>, 4>(vec2<f32>(0.96, 0.28), vec2<f32>(-0.37, 0.93), vec2<f32>(0.6, -0.8), vec2<f32>(-0.9, -0.43));
    let ks = array<f32, 4>(7.0, 11.0, 17.0, 23.0);
    for (var i = 0; i < 4; i++) {
        let d = dirs[i];
        let k = ks[i] / s;
        let grow = dot(p.xz, d) * k + t * drift * sqrt(9.81 * ks[i]) * 0.35 + f32(i) * 1.7;
        // into [-pi, pi]: sin and cos are only accurate there, and the
        // phase grows with the time
        let phase = grow - 6.2831855 * floor(grow * 0.15915494 + 0.5);
        let steep = strength * gust * 0.03 / (1.0 + 0.3 * f32(i));
        slope += d * cos(phase) * steep;
        height += sin(phase) * steep / k * 1000.0;
    }
    return rf_water_add(normal, height, slope);
}
"#,
    },
    Helper {
        name: "rf_water_ripples",
        deps: &["rf_water"],
        code: r#"// The rain-ripple tile at a road point.
fn rf_water_ripples(p: vec3<f32>, normal: vec3<f32>, roughness: f32, strength: f32, scale: f32) -> RfWater {
    let s = max(scale, 1e-3);
    let side = rf_water_frame.ripples.x * s;
    let cell = side / f32(textureDimensions(rf_ripple_map).x);
    // heights scale with the tile, slopes stay
    let m = textureSampleLevel(rf_ripple_map, rf_water_sampler, p.xz / side, 0.0) * rf_water_frame.ripples.y * vec4<f32>(s, 1.0, 1.0, 1.0);
    return rf_water_seen(normal, roughness, m, strength, rf_water_resolved(p, cell));
}
"#,
    },
    Helper {
        name: "rf_water_waves",
        deps: &["rf_water"],
        code: r#"// The puddle-wave grid at a road point (flat outside its section).
fn rf_water_waves(p: vec3<f32>, normal: vec3<f32>, roughness: f32, strength: f32) -> RfWater {
    let uv = (p.xz - rf_water_frame.waves.xy) / max(rf_water_frame.waves.z, 1e-3);
    let inside = f32(all(uv > vec2<f32>(0.0)) && all(uv < vec2<f32>(1.0))) * rf_water_frame.waves.w;
    let cell = rf_water_frame.waves.z / f32(textureDimensions(rf_wave_map).x);
    let m = textureSampleLevel(rf_wave_map, rf_water_sampler, uv, 0.0) * inside;
    return rf_water_seen(normal, roughness, m, strength, rf_water_resolved(p, cell));
}
"#,
    },
    Helper {
        name: "rf_fresnel_schlick",
        deps: &[],
        code: r#"// Schlick's Fresnel approximation.
fn rf_fresnel_schlick(f0: f32, n: vec3<f32>, v: vec3<f32>) -> f32 {
    let c = saturate(dot(n, v));
    return f0 + (1.0 - f0) * pow(1.0 - c, 5.0);
}
"#,
    },
    Helper {
        name: "rf_field_seed",
        deps: &["rf_hash_u32"],
        code: r#"// The seed of a field node in a bake: the bake's seed and the node's own.
fn rf_field_seed(bake: u32, node: u32) -> u32 {
    return rf_hash_u32(bake ^ rf_hash_u32(node));
}
"#,
    },
    Helper {
        name: "rf_tiled_cell",
        deps: &["rf_hash_cell"],
        code: r#"// The hash of a lattice cell wrapped around a period of cells: a cell
// of a point wrapped into [0, period) and its neighbours, -1 to period
// (compares, no integer division).
fn rf_tiled_cell(c: vec2<i32>, period: i32, seed: u32) -> u32 {
    let p = vec2<i32>(period);
    let w = select(select(c, c - p, c >= p), c + p, c < vec2<i32>(0));
    return rf_hash_cell(w, seed);
}

// A point wrapped into [0, period) along each axis.
fn rf_tiled_point(p: vec2<f32>, period: i32) -> vec2<f32> {
    let n = f32(period);
    return p - n * floor(p / n);
}

// A generator's period: its scale rounded, at least one cell.
fn rf_period(scale: f32) -> i32 {
    return max(i32(round(scale)), 1);
}
"#,
    },
    Helper {
        name: "rf_tiled_value",
        deps: &["rf_tiled_cell"],
        code: r#"// Value noise in [0, 1] on a lattice of `period` cells.
fn rf_tiled_value(point: vec2<f32>, period: i32, seed: u32) -> f32 {
    let p = rf_tiled_point(point, period);
    let i = vec2<i32>(floor(p));
    let f = fract(p);
    let u = f * f * (3.0 - 2.0 * f);
    let a = f32(rf_tiled_cell(i, period, seed) >> 8u) * (1.0 / 16777215.0);
    let b = f32(rf_tiled_cell(i + vec2<i32>(1, 0), period, seed) >> 8u) * (1.0 / 16777215.0);
    let c = f32(rf_tiled_cell(i + vec2<i32>(0, 1), period, seed) >> 8u) * (1.0 / 16777215.0);
    let d = f32(rf_tiled_cell(i + vec2<i32>(1, 1), period, seed) >> 8u) * (1.0 / 16777215.0);
    return mix(mix(a, b, u.x), mix(c, d, u.x), u.y);
}
"#,
    },
    Helper {
        name: "rf_tiled_gradient",
        deps: &["rf_tiled_cell"],
        code: r#"// A lattice corner's gradient dotted with the offset to it.
fn rf_tiled_corner(i: vec2<i32>, corner: vec2<i32>, f: vec2<f32>, period: i32, seed: u32) -> f32 {
    let a = f32(rf_tiled_cell(i + corner, period, seed) >> 8u) * (6.2831853 / 16777216.0);
    let d = f - vec2<f32>(corner);
    return cos(a) * d.x + sin(a) * d.y;
}

// Gradient noise in [0, 1] on a lattice of `period` cells.
fn rf_tiled_gradient(point: vec2<f32>, period: i32, seed: u32) -> f32 {
    let p = rf_tiled_point(point, period);
    let i = vec2<i32>(floor(p));
    let f = fract(p);
    let u = f * f * f * (f * (f * 6.0 - 15.0) + 10.0);
    let a = rf_tiled_corner(i, vec2<i32>(0, 0), f, period, seed);
    let b = rf_tiled_corner(i, vec2<i32>(1, 0), f, period, seed);
    let c = rf_tiled_corner(i, vec2<i32>(0, 1), f, period, seed);
    let d = rf_tiled_corner(i, vec2<i32>(1, 1), f, period, seed);
    return clamp(0.5 + 0.70710678 * mix(mix(a, b, u.x), mix(c, d, u.x), u.y), 0.0, 1.0);
}
"#,
    },
    Helper {
        name: "rf_tiled_fbm",
        deps: &["rf_tiled_gradient", "rf_tiled_value", "rf_field_seed"],
        code: r#"// fBm over texture coordinates that tiles (octave o: 2^o x period
// cells) of gradient noise (basis 0) or value noise (1), normalised to
// [0, 1].
fn rf_tiled_fbm(uv: vec2<f32>, period: i32, octaves: i32, gain: f32, seed: u32, basis: u32) -> f32 {
    var sum = 0.0;
    var amplitude = 1.0;
    var norm = 0.0;
    var cells = period;
    for (var o = 0; o < octaves; o++) {
        let p = uv * f32(cells);
        let s = seed + u32(o) * 1013u;
        var n: f32;
        if basis == 1u {
            n = rf_tiled_value(p, cells, s);
        } else {
            n = rf_tiled_gradient(p, cells, s);
        }
        sum += amplitude * n;
        norm += amplitude;
        amplitude *= gain;
        cells *= 2;
    }
    return sum / max(norm, 1e-6);
}
"#,
    },
    Helper {
        name: "rf_field_image",
        deps: &[],
        code: r#"struct RfImage {
    color: vec4<f32>,
    value: f32,
}

// An image's texel at integer coordinates c beyond its edges as the
// tiling says: 0 repeat, 1 clamp to the edge, 2 mirror at each edge.
fn rf_image_texel(t: texture_2d<f32>, c: vec2<i32>, tiling: u32) -> vec4<f32> {
    let n = vec2<i32>(textureDimensions(t));
    var q = ((c % n) + n) % n;
    if tiling == 1u {
        q = clamp(c, vec2<i32>(0), n - vec2<i32>(1));
    } else if tiling == 2u {
        let p = 2 * n;
        let m = ((c % p) + p) % p;
        q = select(m, p - vec2<i32>(1) - m, m >= n);
    }
    return textureLoad(t, q, 0);
}

// An image over the field: the field's coordinates turned by `rotation`
// degrees about the centre, times `scale`, plus `offset`, read bilinearly.
fn rf_field_image(t: texture_2d<f32>, uv: vec2<f32>, offset: vec2<f32>, scale: vec2<f32>, rotation: f32, tiling: u32) -> RfImage {
    let a = radians(rotation);
    let d = uv - vec2<f32>(0.5);
    let r = vec2<f32>(cos(a) * d.x - sin(a) * d.y, sin(a) * d.x + cos(a) * d.y);
    let q = r * scale + vec2<f32>(0.5) + offset;
    let p = q * vec2<f32>(textureDimensions(t)) - vec2<f32>(0.5);
    let i = vec2<i32>(floor(p));
    let f = p - floor(p);
    let c00 = rf_image_texel(t, i, tiling);
    let c10 = rf_image_texel(t, i + vec2<i32>(1, 0), tiling);
    let c01 = rf_image_texel(t, i + vec2<i32>(0, 1), tiling);
    let c11 = rf_image_texel(t, i + vec2<i32>(1, 1), tiling);
    let c = mix(mix(c00, c10, f.x), mix(c01, c11, f.x), f.y);
    return RfImage(c, c.x);
}
"#,
    },
    Helper {
        name: "rf_field_bricks",
        deps: &["rf_tiled_cell", "rf_field_seed"],
        code: r#"struct RfBricks {
    mask: f32,
    edge: f32,
    brick: f32,
}

// Running-bond bricks over texture coordinates that tile.
fn rf_field_bricks(uv: vec2<f32>, columns: f32, rows: f32, mortar: f32, offset: f32, seed: u32) -> RfBricks {
    let n = vec2<i32>(rf_period(columns), rf_period(rows));
    let nf = vec2<f32>(n);
    let q = uv * nf;
    let p = q - nf * floor(q / nf);
    let row = i32(floor(p.y));
    let x = p.x + select(0.0, offset, (row & 1) == 1);
    let col = i32(floor(x));
    let lx = fract(x);
    let ly = fract(p.y);
    let edge = min(min(lx, 1.0 - lx) * (nf.y / nf.x), min(ly, 1.0 - ly));
    let c = vec2<i32>(col, row);
    let w = select(select(c, c - n, c >= n), c + n, c < vec2<i32>(0));
    let id = f32(rf_hash_cell(w, seed) >> 8u) * (1.0 / 16777215.0);
    return RfBricks(select(0.0, 1.0, edge >= 0.5 * mortar), edge, id);
}
"#,
    },
    Helper {
        name: "rf_field_wheel_paths",
        deps: &["rf_tiled_cell", "rf_field_seed"],
        code: r#"struct RfWheelPaths {
    rut: f32,
    track: f32,
    centre: f32,
}

// The wheel paths of lanes along v: ruts, tyre tracks, distance from the
// lane's centre line; whole lanes across and whole waves down, so it tiles.
fn rf_field_wheel_paths(uv: vec2<f32>, lanes: f32, track_width: f32, rut_width: f32, wander: f32, waves: f32, seed: u32) -> RfWheelPaths {
    let n = f32(rf_period(lanes));
    let k = f32(rf_period(waves));
    let phase = f32(rf_hash_u32(seed) >> 8u) * (1.0 / 16777215.0);
    let shift = wander * sin(6.2831855 * (k * uv.y + phase));
    let x = fract(uv.x * n + shift);
    let hw = max(0.5 * rut_width, 1e-3);
    let d1 = (x - (0.5 - 0.5 * track_width)) / hw;
    let d2 = (x - (0.5 + 0.5 * track_width)) / hw;
    let r1 = max(1.0 - d1 * d1, 0.0);
    let r2 = max(1.0 - d2 * d2, 0.0);
    let t1 = max(1.0 - 4.0 * d1 * d1, 0.0);
    let t2 = max(1.0 - 4.0 * d2 * d2, 0.0);
    return RfWheelPaths(max(r1 * r1, r2 * r2), max(t1, t2), abs(x - 0.5) * 2.0);
}
"#,
    },
    Helper {
        name: "rf_field_curve",
        deps: &[],
        code: r#"// A curve through five points in order of x, at one component.
fn rf_field_curve(x: f32, p0: vec2<f32>, p1: vec2<f32>, p2: vec2<f32>, p3: vec2<f32>, p4: vec2<f32>, smooth_: bool) -> f32 {
    if x <= p0.x {
        return p0.y;
    }
    var p = array<vec2<f32>, 5>(p0, p1, p2, p3, p4);
    for (var i = 0; i < 4; i++) {
        let a = p[i];
        let b = p[i + 1];
        if x <= b.x {
            var t = clamp((x - a.x) / max(b.x - a.x, 1e-6), 0.0, 1.0);
            if smooth_ {
                t = t * t * (3.0 - 2.0 * t);
            }
            return mix(a.y, b.y, t);
        }
    }
    return p4.y;
}
"#,
    },
    Helper {
        name: "rf_field_patches",
        deps: &["rf_tiled_cell", "rf_field_seed"],
        code: r#"struct RfPatches {
    mask: f32,
    edge: f32,
    tone: f32,
}

// Random number k of a patch's cell hash.
fn rf_patch_rand(h: u32, k: u32) -> f32 {
    return f32(rf_hash_u32(h ^ (k * 0x9e3779b9u)) >> 8u) * (1.0 / 16777215.0);
}

// Rectangular patches, at most one per cell of a lattice that tiles.
fn rf_field_patches(uv: vec2<f32>, scale: f32, amount: f32, min_size: f32, max_size: f32, seed: u32) -> RfPatches {
    let n = rf_period(scale);
    let p = rf_tiled_point(uv * f32(n), n);
    let i = vec2<i32>(floor(p));
    let f = fract(p);
    let h = rf_tiled_cell(i, n, seed);
    if rf_patch_rand(h, 1u) >= amount {
        return RfPatches(0.0, 0.0, 0.0);
    }
    // a margin of 0.05 cells: patches never touch the cells' edges
    let lo = clamp(min_size, 0.0, 0.9);
    let hi = clamp(max_size, 0.0, 0.9);
    let w = mix(lo, hi, rf_patch_rand(h, 2u));
    let ht = mix(lo, hi, rf_patch_rand(h, 3u));
    let cx = mix(0.05 + 0.5 * w, 0.95 - 0.5 * w, rf_patch_rand(h, 4u));
    let cy = mix(0.05 + 0.5 * ht, 0.95 - 0.5 * ht, rf_patch_rand(h, 5u));
    let edge = min(0.5 * w - abs(f.x - cx), 0.5 * ht - abs(f.y - cy));
    if edge > 0.0 {
        return RfPatches(1.0, edge, rf_patch_rand(h, 6u));
    }
    return RfPatches(0.0, 0.0, 0.0);
}
"#,
    },
    Helper {
        name: "rf_field_texel",
        deps: &[],
        code: r#"// A texel of a baked intermediate, wrapping around the field.
fn rf_field_texel(t: texture_2d<f32>, id: vec2<i32>) -> vec4<f32> {
    let n = i32(rf_field_frame.size);
    return textureLoad(t, ((id % n) + n) % n, 0);
}
"#,
    },
    Helper {
        name: "rf_field_blur",
        deps: &["rf_field_texel"],
        code: r#"// Gaussian blur of an intermediate: 7 x 7 taps over `radius` (fields).
fn rf_field_blur(t: texture_2d<f32>, id: vec2<u32>, radius: f32) -> vec4<f32> {
    let spacing = radius * f32(rf_field_frame.size) / 3.0;
    var sum = vec4<f32>(0.0);
    var weight = 0.0;
    for (var y = -3; y <= 3; y++) {
        for (var x = -3; x <= 3; x++) {
            let w = exp(-0.5 * f32(x * x + y * y) * (4.0 / 9.0));
            let at = vec2<i32>(id) + vec2<i32>(round(vec2<f32>(f32(x), f32(y)) * spacing));
            sum += w * rf_field_texel(t, at);
            weight += w;
        }
    }
    return sum / weight;
}
"#,
    },
    Helper {
        name: "rf_field_bilinear",
        deps: &["rf_field_texel"],
        code: r#"// A baked intermediate read bilinearly at texture coordinates (texel
// centres at half texels), wrapping around the field.
fn rf_field_bilinear(t: texture_2d<f32>, uv: vec2<f32>) -> vec4<f32> {
    let n = f32(rf_field_frame.size);
    let p = (uv - floor(uv)) * n - 0.5;
    let f = floor(p);
    let w = p - f;
    let i = vec2<i32>(f);
    let a = rf_field_texel(t, i);
    let b = rf_field_texel(t, i + vec2<i32>(1, 0));
    let c = rf_field_texel(t, i + vec2<i32>(0, 1));
    let d = rf_field_texel(t, i + vec2<i32>(1, 1));
    return mix(mix(a, b, w.x), mix(c, d, w.x), w.y);
}
"#,
    },
    Helper {
        name: "rf_field_transform",
        deps: &["rf_field_bilinear"],
        code: r#"// Where a transformed field reads its input: about the field's centre,
// tile repeats, rotated by `degrees`, shifted by `offset`; safe rounds the
// tiling to whole repeats and the rotation to quarter turns.
fn rf_field_transform(t: texture_2d<f32>, uv: vec2<f32>, tile: f32, offset: vec2<f32>, degrees: f32, safe: bool) -> vec4<f32> {
    var k = tile;
    var c = cos(radians(degrees));
    var s = sin(radians(degrees));
    if safe {
        k = max(round(tile), 1.0);
        let q = ((i32(round(degrees / 90.0)) % 4) + 4) % 4;
        c = select(select(select(0.0, -1.0, q == 2), 0.0, q == 1), 1.0, q == 0);
        s = select(select(select(-1.0, 0.0, q == 2), 1.0, q == 1), 0.0, q == 0);
    }
    let v = uv - 0.5 - offset;
    let r = vec2<f32>(c * v.x + s * v.y, c * v.y - s * v.x);
    return rf_field_bilinear(t, r * k + 0.5);
}
"#,
    },
    Helper {
        name: "rf_field_directional_blur",
        deps: &["rf_field_bilinear"],
        code: r#"// 9 even taps along a direction, centred on the texel.
fn rf_field_directional_blur(t: texture_2d<f32>, uv: vec2<f32>, degrees: f32, length: f32) -> vec4<f32> {
    let d = vec2<f32>(cos(radians(degrees)), sin(radians(degrees))) * length;
    var sum = vec4<f32>(0.0);
    for (var k = 0; k < 9; k++) {
        sum += rf_field_bilinear(t, uv + d * (f32(k) / 8.0 - 0.5));
    }
    return sum / 9.0;
}
"#,
    },
    Helper {
        name: "rf_field_slope_blur",
        deps: &["rf_field_bilinear"],
        code: r#"// 9 even taps from the texel to uv + reach, one-sided.
fn rf_field_slope_blur(t: texture_2d<f32>, uv: vec2<f32>, reach: vec2<f32>) -> vec4<f32> {
    var sum = vec4<f32>(0.0);
    for (var k = 0; k < 9; k++) {
        sum += rf_field_bilinear(t, uv + reach * (f32(k) / 8.0));
    }
    return sum / 9.0;
}
"#,
    },
    Helper {
        name: "rf_field_edge_detect",
        deps: &["rf_field_texel"],
        code: r#"// The Sobel gradient's magnitude per component, a unit step giving 1.
fn rf_field_edge_detect(t: texture_2d<f32>, id: vec2<u32>, strength: f32) -> vec4<f32> {
    let c = vec2<i32>(id);
    let tl = rf_field_texel(t, c + vec2<i32>(-1, -1));
    let tc = rf_field_texel(t, c + vec2<i32>(0, -1));
    let tr = rf_field_texel(t, c + vec2<i32>(1, -1));
    let ml = rf_field_texel(t, c + vec2<i32>(-1, 0));
    let mr = rf_field_texel(t, c + vec2<i32>(1, 0));
    let bl = rf_field_texel(t, c + vec2<i32>(-1, 1));
    let bc = rf_field_texel(t, c + vec2<i32>(0, 1));
    let br = rf_field_texel(t, c + vec2<i32>(1, 1));
    let gx = (tr + 2.0 * mr + br) - (tl + 2.0 * ml + bl);
    let gy = (bl + 2.0 * bc + br) - (tl + 2.0 * tc + tr);
    return clamp(sqrt(gx * gx + gy * gy) * (0.25 * strength), vec4<f32>(0.0), vec4<f32>(1.0));
}
"#,
    },
    Helper {
        name: "rf_field_morphology",
        deps: &["rf_field_texel"],
        code: r#"// The maximum (or, eroding, the minimum) over the 7 x 7 taps inside a
// disc of `radius` (fields).
fn rf_field_morphology(t: texture_2d<f32>, id: vec2<u32>, radius: f32, erode: bool) -> vec4<f32> {
    let spacing = radius * f32(rf_field_frame.size) / 3.0;
    var out = rf_field_texel(t, vec2<i32>(id));
    for (var y = -3; y <= 3; y++) {
        for (var x = -3; x <= 3; x++) {
            if x * x + y * y > 9 {
                continue;
            }
            let at = vec2<i32>(id) + vec2<i32>(round(vec2<f32>(f32(x), f32(y)) * spacing));
            let v = rf_field_texel(t, at);
            out = select(max(out, v), min(out, v), erode);
        }
    }
    return out;
}
"#,
    },
    Helper {
        name: "rf_field_distance",
        deps: &["rf_field_texel"],
        code: r#"// Distance to the nearest texel at or above 0.5 over 15 x 15 taps of a
// disc of `radius` (fields), over the radius: 0 on the mask, 1 beyond.
fn rf_field_distance(t: texture_2d<f32>, id: vec2<u32>, radius: f32) -> f32 {
    let spacing = radius * f32(rf_field_frame.size) / 7.0;
    var best = 1.0;
    for (var y = -7; y <= 7; y++) {
        for (var x = -7; x <= 7; x++) {
            let r = sqrt(f32(x * x + y * y)) / 7.0;
            if r > 1.0 || r >= best {
                continue;
            }
            let at = vec2<i32>(id) + vec2<i32>(round(vec2<f32>(f32(x), f32(y)) * spacing));
            if rf_field_texel(t, at).x >= 0.5 {
                best = r;
            }
        }
    }
    return best;
}
"#,
    },
    Helper {
        name: "rf_field_normal",
        deps: &["rf_field_texel"],
        code: r#"struct RfFieldNormal {
    normal: vec3<f32>,
    encoded: vec3<f32>,
}

// The normal of a baked height from central differences (slopes per
// 1/256 of the field, times strength).
fn rf_field_normal(t: texture_2d<f32>, id: vec2<u32>, strength: f32) -> RfFieldNormal {
    let c = vec2<i32>(id);
    let dx = rf_field_texel(t, c + vec2<i32>(1, 0)).x - rf_field_texel(t, c - vec2<i32>(1, 0)).x;
    let dy = rf_field_texel(t, c + vec2<i32>(0, 1)).x - rf_field_texel(t, c - vec2<i32>(0, 1)).x;
    let per = 0.5 * f32(rf_field_frame.size) / 256.0 * strength;
    let n = normalize(vec3<f32>(-dx * per, -dy * per, 1.0));
    return RfFieldNormal(n, n * 0.5 + 0.5);
}
"#,
    },
    Helper {
        name: "rf_tiled_cells",
        deps: &["rf_tiled_cell", "rf_hash_u32", "rf_field_seed"],
        code: r#"struct RfCells {
    distance: f32,
    edge: f32,
    cell: f32,
}

// Cellular noise over texture coordinates with period x period cells that
// tiles: F1, F2 - F1 and the nearest cell's random value.
fn rf_tiled_cells(uv: vec2<f32>, period: i32, jitter: f32, seed: u32) -> RfCells {
    let p = rf_tiled_point(uv * f32(period), period);
    let i = vec2<i32>(floor(p));
    let f = fract(p);
    var f1 = 8.0;
    var f2 = 8.0;
    var id = 0.0;
    for (var y = -1; y <= 1; y++) {
        for (var x = -1; x <= 1; x++) {
            let h = rf_tiled_cell(i + vec2<i32>(x, y), period, seed);
            let o = vec2<f32>(f32(h & 0xffffu), f32(h >> 16u)) * (1.0 / 65535.0);
            let v = vec2<f32>(f32(x), f32(y)) + 0.5 + jitter * (o - 0.5) - f;
            let d = sqrt(v.x * v.x + v.y * v.y);
            if d < f1 {
                f2 = f1;
                f1 = d;
                id = f32(rf_hash_u32(h) >> 8u) * (1.0 / 16777215.0);
            } else if d < f2 {
                f2 = d;
            }
        }
    }
    return RfCells(f1, f2 - f1, id);
}
"#,
    },
    Helper {
        name: "rf_surface",
        deps: &["rf_safe_normalize"],
        code: r#"// ---- rainforge shader contract v3: the scene surface's own material ------
// Group 3, bound per draw by the runtime: the glTF metallic-roughness
// factors and their textures (1 x 1 white, or a flat normal, where the
// asset has none).
struct RfSurfaceBlock {
    base_color: vec4<f32>, // linear rgb, a: alpha
    pbr: vec4<f32>,        // x: metallic, y: roughness, z: normal scale
    emission: vec4<f32>,   // linear rgb (the night's lamps already dark by day)
}

@group(3) @binding(0) var<uniform> rf_surface_block: RfSurfaceBlock;
@group(3) @binding(1) var rf_surface_sampler: sampler;
@group(3) @binding(2) var rf_surface_base: texture_2d<f32>;
@group(3) @binding(3) var rf_surface_mr: texture_2d<f32>;
@group(3) @binding(4) var rf_surface_normal: texture_2d<f32>;
@group(3) @binding(5) var rf_surface_emissive: texture_2d<f32>;

struct RfSurface {
    base_color: vec3<f32>,
    roughness: f32,
    metallic: f32,
    normal: vec3<f32>,
    emission: vec3<f32>,
    uv: vec2<f32>,
}

fn rf_surface(uv: vec2<f32>) -> RfSurface {
    let base = rf_surface_block.base_color.rgb * textureSample(rf_surface_base, rf_surface_sampler, uv).rgb;
    // glTF: roughness in green, metalness in blue
    let mr = textureSample(rf_surface_mr, rf_surface_sampler, uv);
    let t = textureSample(rf_surface_normal, rf_surface_sampler, uv).xyz * 2.0 - 1.0;
    let n = rf_safe_normalize(vec3<f32>(t.xy * rf_surface_block.pbr.z, t.z));
    let e = rf_surface_block.emission.rgb * textureSample(rf_surface_emissive, rf_surface_sampler, uv).rgb;
    return RfSurface(base, saturate(rf_surface_block.pbr.y * mr.g), saturate(rf_surface_block.pbr.x * mr.b), n, e, uv);
}
"#,
    },
    Helper {
        name: "rf_rain_map",
        deps: &[],
        code: r#"// ---- rainforge runtime: the rain-occlusion map (group 0, bindings 6, 7) ---
// The scene's surfaces seen along the rain's fall: the depth of the first
// surface a drop meets, over a square around the camera.
struct RfRainMap {
    view_proj: mat4x4<f32>,
    params: vec4<f32>, // x: texels on a side, y: 1 once drawn, z: depth range m
    fall: vec4<f32>,   // xyz: the fall direction (unit, down)
}

@group(0) @binding(6) var<uniform> rf_rain_map: RfRainMap;
@group(0) @binding(7) var rf_rain_depth: texture_2d<f32>;

// The map at the texel `t` (clamped to the map).
fn rf_rain_texel(t: vec2<i32>) -> f32 {
    let n = i32(rf_rain_map.params.x);
    return textureLoad(rf_rain_depth, clamp(t, vec2<i32>(0), vec2<i32>(n - 1)), 0).x;
}

// Where `p` is in the map: x its depth, y the depth of the first surface
// over it, z a depth bias of a millimetre (the map is exact on flat
// ground). Under every scene lies the ground plane y = 0, which is all
// there is outside the map (or before it is drawn).
fn rf_rain_map_at(p: vec3<f32>) -> vec3<f32> {
    let c = rf_rain_map.view_proj * vec4<f32>(p, 1.0);
    let uv = vec2<f32>(c.x * 0.5 + 0.5, 0.5 - c.y * 0.5);
    let n = rf_rain_map.params.x;
    let inside = rf_rain_map.params.y > 0.5 && all(uv >= vec2<f32>(0.0)) && all(uv < vec2<f32>(1.0)) && c.z <= 1.0;
    let t = vec2<i32>(floor(uv * n));
    // the ground: p + fall * s with y = 0, its depth along the fall
    let fall = select(vec3<f32>(0.0, -1.0, 0.0), rf_rain_map.fall.xyz, rf_rain_map.params.y > 0.5);
    let range = max(rf_rain_map.params.z, 1.0);
    let ground = c.z + (p.y / max(-fall.y, 1e-3)) / range;
    let d = select(ground, min(rf_rain_texel(t), ground), inside);
    return vec3<f32>(c.z, d, 0.001 / range);
}

"#,
    },
    Helper {
        name: "rf_sheltered",
        deps: &["rf_rain_map"],
        code: r#"// How covered `p` is from the rain, 0 open .. 1 under cover, soft over a
// texel at the edge of a cover (the four texels around it, weighted as a
// bilinear filter weighs them).
fn rf_sheltered(p: vec3<f32>, n: vec3<f32>) -> f32 {
    // lifted off its own surface by more than a texel (12.5 cm), so that a
    // wall is not under the edge of its own roof
    let q = p + n * 0.2;
    let c = rf_rain_map.view_proj * vec4<f32>(q, 1.0);
    let uv = vec2<f32>(c.x * 0.5 + 0.5, 0.5 - c.y * 0.5);
    let open = rf_rain_map.params.y < 0.5 || any(uv < vec2<f32>(0.0)) || any(uv >= vec2<f32>(1.0));
    let f = uv * rf_rain_map.params.x - 0.5;
    let t = vec2<i32>(floor(f));
    let w = fract(f);
    let z = c.z - 0.1 / max(rf_rain_map.params.z, 1.0);
    let c00 = select(0.0, 1.0, z > rf_rain_texel(t));
    let c10 = select(0.0, 1.0, z > rf_rain_texel(t + vec2<i32>(1, 0)));
    let c01 = select(0.0, 1.0, z > rf_rain_texel(t + vec2<i32>(0, 1)));
    let c11 = select(0.0, 1.0, z > rf_rain_texel(t + vec2<i32>(1, 1)));
    let covered = mix(mix(c00, c10, w.x), mix(c01, c11, w.x), w.y);
    return select(covered, 0.0, open);
}
"#,
    },
];
