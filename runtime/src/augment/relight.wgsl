// ---- rainforge augment: a recorded frame as the looks' host ------------------
// Per pixel of the recorded frame: its position from the depth, its normal
// from the depth's neighbours, its role from the classes. The road and the
// pavement take the preset's material (the `--module` function, group 1):
// their radiance darkens by what the material's wet albedo keeps of its
// dry albedo, and they mirror what the frame shows along the reflected ray
// (marched through the depth), or the frame's own sky where the ray leaves
// it, by the water's Fresnel and the wet surface's gloss. Everything else
// keeps its radiance. The depth is written for the looks, and the wetness
// and standing water for the labels.

struct Relight {
    projection: mat4x4<f32>,   // view to clip
    view_to_world: mat4x4<f32>,
    camera: vec4<f32>,         // world xyz, w: time
    weather: vec4<f32>,        // rain rate, wetness, water level, drop scale
    wind: vec4<f32>,           // xy: wind, z: splash probability, w: puddle depth mm
    sky: vec4<f32>,            // the frame's sky radiance; w: 1 where it has sky
    horizon: vec4<f32>,        // the preset's horizon light (no sky seen)
    size: vec4<f32>,           // width, height, far m, 0
}
@group(0) @binding(0) var<uniform> r: Relight;
@group(0) @binding(1) var radiance: texture_2d<f32>;
@group(0) @binding(2) var depth_m: texture_2d<f32>;
@group(0) @binding(3) var roles: texture_2d<u32>;

const ROLE_ROAD: u32 = 1u;
const ROLE_PAVEMENT: u32 = 2u;
const ROLE_SKY: u32 = 5u;

struct RelightOut {
    @location(0) color: vec4<f32>,
    @location(1) wet: vec4<f32>,   // wetness, standing water mm, role, 1
    @builtin(frag_depth) depth: f32,
}

@vertex
fn vs_relight(@builtin(vertex_index) i: u32) -> @builtin(position) vec4<f32> {
    let p = vec2<f32>(f32((i << 1u) & 2u), f32(i & 2u));
    return vec4<f32>(p * 2.0 - 1.0, 0.0, 1.0);
}

fn size_i() -> vec2<i32> {
    return vec2<i32>(r.size.xy);
}

// The depth at a pixel (clamped to the frame); 0: nothing there.
fn metres(px: vec2<i32>) -> f32 {
    return textureLoad(depth_m, clamp(px, vec2<i32>(0), size_i() - vec2<i32>(1)), 0).x;
}

// A pixel's point in view space at depth d (along -z).
fn view_at(px: vec2<f32>, d: f32) -> vec3<f32> {
    let ndc = vec2<f32>(px.x / r.size.x * 2.0 - 1.0, 1.0 - px.y / r.size.y * 2.0);
    let p = r.projection;
    return vec3<f32>((ndc.x + p[2].x) * d / p[0].x, (ndc.y + p[2].y) * d / p[1].y, -d);
}

fn view_of(px: vec2<i32>) -> vec3<f32> {
    return view_at(vec2<f32>(px) + vec2<f32>(0.5), metres(px));
}

// The normal from the neighbours, across the side of each axis whose
// depth is nearer the pixel's (an edge does not bend it), facing the camera.
fn normal_of(px: vec2<i32>, p: vec3<f32>) -> vec3<f32> {
    let l = view_of(px - vec2<i32>(1, 0));
    let rr = view_of(px + vec2<i32>(1, 0));
    let u = view_of(px - vec2<i32>(0, 1));
    let d = view_of(px + vec2<i32>(0, 1));
    let dx = select(p - l, rr - p, abs(rr.z - p.z) < abs(p.z - l.z));
    let dy = select(p - u, d - p, abs(d.z - p.z) < abs(p.z - u.z));
    var n = normalize(cross(dy, dx));
    if dot(n, -p) < 0.0 {
        n = -n;
    }
    return n;
}

// What the frame shows along a view-space ray from p: marched through the
// depth; the frame's sky (or the preset's horizon) where it leaves it.
fn reflected(p: vec3<f32>, dir: vec3<f32>) -> vec3<f32> {
    var t = 0.15;
    for (var i = 0; i < 48; i++) {
        let q = p + dir * t;
        if q.z > -0.05 {
            break;
        }
        let c = r.projection * vec4<f32>(q, 1.0);
        let ndc = c.xy / c.w;
        if any(abs(ndc) > vec2<f32>(1.0)) {
            break;
        }
        let px = vec2<i32>(vec2<f32>(ndc.x * 0.5 + 0.5, 0.5 - ndc.y * 0.5) * r.size.xy);
        let scene = metres(px);
        let ray = -q.z;
        if scene > 0.0 && ray > scene && ray - scene < max(0.3, 0.05 * ray) {
            return textureLoad(radiance, px, 0).rgb;
        }
        t *= 1.12;
    }
    return select(r.horizon.rgb, r.sky.rgb, r.sky.w > 0.5);
}

@fragment
fn fs_relight(@builtin(position) frag: vec4<f32>) -> RelightOut {
    let px = vec2<i32>(frag.xy);
    let seen = textureLoad(radiance, px, 0).rgb;
    let role = textureLoad(roles, px, 0).x;
    let d = metres(px);
    var out: RelightOut;
    out.color = vec4<f32>(seen, 1.0);
    out.wet = vec4<f32>(0.0, 0.0, f32(role), 1.0);
    if d <= 0.0 || role == ROLE_SKY {
        out.depth = 1.0;
        return out;
    }
    let p = view_at(frag.xy, d);
    let clip = r.projection * vec4<f32>(p, 1.0);
    out.depth = clamp(clip.z / clip.w, 0.0, 1.0);
    if role != ROLE_ROAD && role != ROLE_PAVEMENT {
        return out;
    }
    let to_world = r.view_to_world;
    let world = (to_world * vec4<f32>(p, 1.0)).xyz;
    let up_view = normalize((transpose(to_world) * vec4<f32>(0.0, 1.0, 0.0, 0.0)).xyz);
    var n = normal_of(px, p);
    // a road is level where it is nearly so: its mirror is then exact
    if dot(n, up_view) > 0.85 {
        n = up_view;
    }
    let n_world = normalize((to_world * vec4<f32>(n, 0.0)).xyz);
    let v_world = normalize(r.camera.xyz - world);
    let uv = world.xz;
    let wet = material(MaterialInput(world, uv, n_world, v_world, r.camera.w,
        Weather(r.weather.x, r.weather.y, r.weather.z, r.wind.xy, r.weather.w, r.wind.z)));
    let dry = material(MaterialInput(world, uv, n_world, v_world, r.camera.w,
        Weather(0.0, 0.0, 0.0, r.wind.xy, r.weather.w, r.wind.z)));
    let keep = clamp(wet.base_color / max(dry.base_color, vec3<f32>(1e-4)), vec3<f32>(0.0), vec3<f32>(1.5));
    // the water's normal (ripples, waves), about the surface's
    let t = normalize(vec3<f32>(1.0, 0.0, 0.0) - n_world * n_world.x + vec3<f32>(0.0, 0.0, 1e-5));
    let b = cross(n_world, t);
    let wn_world = normalize(t * wet.normal.x + b * wet.normal.y + n_world * wet.normal.z);
    let wn = normalize((transpose(to_world) * vec4<f32>(wn_world, 0.0)).xyz);
    let v = normalize(-p);
    let c = saturate(dot(wn, v));
    let fresnel = 0.02 + 0.98 * pow(1.0 - c, 5.0);
    let gloss = (1.0 - saturate(wet.roughness)) * (1.0 - saturate(wet.roughness)) * saturate(wet.wetness * 4.0);
    let mirrored = reflected(p, reflect(-v, wn));
    let lit = seen * keep * (1.0 - fresnel * gloss) + mirrored * fresnel * gloss;
    out.color = vec4<f32>(lit, 1.0);
    out.wet = vec4<f32>(saturate(wet.wetness), max(wet.water_depth, 0.0) * r.wind.w, f32(role), 1.0);
    return out;
}
