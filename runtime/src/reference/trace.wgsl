// ---- rainforge runtime: the reference path tracer ---------------------------
// A wavefront path tracer: every path of a batch is a ray through a pixel
// (jittered), its throughput and its radiance. A batch is some samples of
// a range of pixels (the whole image where it fits the buffers). Each bounce the paths are
// traced through the scene's BVH (`cs_trace`), the material graphs of the
// surfaces they hit evaluate there (their ray modules, `cs_material`, one
// dispatch a draw), and `cs_shade` lights the hit and draws the next
// direction. `cs_accumulate` adds the batch's paths into each pixel's sums.
//
// Light: the realtime frame's sun (a directional light, shadowed), sky
// (`sky_with_fog`), lamps and headlights (`light_at`, shadowed), the
// surfaces' emission, and the rain's extinction along every segment with
// the realtime fog's coefficient and in-scattered colour. Surfaces: the
// realtime BRDF over the surface dry where it holds no water; where it is
// wet, a water film (n = 1.33) over it: the water's Fresnel reflection off
// the water's own normal and roughness, and under it the dry surface's
// diffuse light, transmitted twice and trapped by total internal reflection
// (a smooth film over a Lambertian base: Lekner & Dorf 1988).

struct Node {
    lo: vec3<f32>,
    count: u32, // triangles of a leaf; 0: an inner node
    hi: vec3<f32>,
    first: u32, // the leaf's first triangle, or the inner node's first child
}

struct Path {
    origin: vec4<f32>,     // xyz, w: the pixel's footprint so far (m)
    dir: vec4<f32>,        // xyz (unit), w: 1 alive
    throughput: vec4<f32>,
    radiance: vec4<f32>,
    state: vec4<u32>,      // x: random state, y: pixel, z: bounce
}

struct Params {
    size: vec4<u32>,  // width, height, paths a batch, the batch's first sample
    opts: vec4<u32>,  // x: seed, y: most bounces, z: 1 under a uniform sky
    sky: vec4<f32>,   // rgb: the uniform sky, w: the pixel's angle (rad)
    motion: vec4<f32>, // xyz: the camera's travel over the exposure (m)
    range: vec4<u32>,  // x: the batch's first pixel, y: its pixels
}

@group(1) @binding(0) var<storage, read> nodes: array<Node>;
@group(1) @binding(1) var<storage, read> tris: array<vec4<f32>>;
@group(1) @binding(2) var<storage, read> attrs: array<vec4<f32>>;
@group(1) @binding(3) var<storage, read_write> paths: array<Path>;
@group(1) @binding(4) var<storage, read_write> hits: array<RfRayHit>;
@group(1) @binding(5) var<storage, read> surfs: array<RfRaySurface>;
@group(1) @binding(6) var<storage, read_write> accum: array<vec4<f32>>;
@group(1) @binding(7) var<uniform> params: Params;

const WATER_N: f32 = 1.33;
// the share of diffuse light inside the film that the water-air interface
// reflects back: 1 - (1 - r_e) / n^2, r_e = 0.066 the hemispherical mean
// of the external reflectance at n = 1.33
const WATER_INTERNAL: f32 = 0.4720;
const EPS: f32 = 2e-3;
// how far around a point light its fixture reaches (a street lamp's head
// holds its light 0.37 m from its farthest corner)
const LIGHT_CLEARANCE: f32 = 0.45;

// ---- random numbers (PCG hash) -------------------------------------------
fn pcg(v: u32) -> u32 {
    let s = v * 747796405u + 2891336453u;
    let w = ((s >> ((s >> 28u) + 4u)) ^ s) * 277803737u;
    return (w >> 22u) ^ w;
}

fn rand(i: u32) -> f32 {
    let r = pcg(paths[i].state.x);
    paths[i].state.x = r;
    return f32(r >> 8u) / 16777216.0;
}

// ---- the scene's BVH -----------------------------------------------------
struct Hit {
    t: f32,
    u: f32,
    v: f32,
    tri: u32,
}

fn tri_hit(o: vec3<f32>, d: vec3<f32>, k: u32) -> vec3<f32> {
    let a = tris[3u * k].xyz;
    let e1 = tris[3u * k + 1u].xyz - a;
    let e2 = tris[3u * k + 2u].xyz - a;
    let pv = cross(d, e2);
    let det = dot(e1, pv);
    var out = vec3<f32>(-1.0, 0.0, 0.0);
    if abs(det) > 1e-12 {
        let inv = 1.0 / det;
        let tv = o - a;
        let u = dot(tv, pv) * inv;
        let qv = cross(tv, e1);
        let v = dot(d, qv) * inv;
        let t = dot(e2, qv) * inv;
        if u >= 0.0 && v >= 0.0 && u + v <= 1.0 {
            out = vec3<f32>(t, u, v);
        }
    }
    return out;
}

// The distance at which a ray enters a node's box (a very large one where
// it misses it).
fn box_hit(lo: vec3<f32>, hi: vec3<f32>, o: vec3<f32>, inv: vec3<f32>, tmax: f32) -> f32 {
    let t0 = (lo - o) * inv;
    let t1 = (hi - o) * inv;
    let tn = max(max(min(t0.x, t1.x), min(t0.y, t1.y)), max(min(t0.z, t1.z), 0.0));
    let tf = min(min(max(t0.x, t1.x), max(t0.y, t1.y)), min(max(t0.z, t1.z), tmax));
    return select(3.0e38, tn, tn <= tf);
}

// The nearest hit before `tmax`; with `any`, the first found.
fn trace(o: vec3<f32>, d: vec3<f32>, tmax: f32, any: bool) -> Hit {
    var best = Hit(tmax, 0.0, 0.0, 0xffffffffu);
    let inv = 1.0 / select(d, vec3<f32>(1e-20), abs(d) < vec3<f32>(1e-20));
    var stack: array<u32, 64>;
    var sp = 0u;
    var node = 0u;
    var done = arrayLength(&nodes) == 0u;
    if !done && box_hit(nodes[0].lo, nodes[0].hi, o, inv, best.t) > 1.0e38 {
        done = true;
    }
    while !done {
        let n = nodes[node];
        var next = false;
        if n.count > 0u {
            for (var k = 0u; k < n.count; k++) {
                let h = tri_hit(o, d, n.first + k);
                if h.x > 1e-4 && h.x < best.t {
                    best = Hit(h.x, h.y, h.z, n.first + k);
                }
            }
            if any && best.tri != 0xffffffffu {
                done = true;
            }
        } else {
            let a = n.first;
            let b = n.first + 1u;
            let ta = box_hit(nodes[a].lo, nodes[a].hi, o, inv, best.t);
            let tb = box_hit(nodes[b].lo, nodes[b].hi, o, inv, best.t);
            let near = select(b, a, ta <= tb);
            let far = select(a, b, ta <= tb);
            let tnear = min(ta, tb);
            let tfar = max(ta, tb);
            if tnear < 1.0e38 {
                if tfar < 1.0e38 && sp < 64u {
                    stack[sp] = far;
                    sp++;
                }
                node = near;
                next = true;
            }
        }
        if !done && !next {
            if sp == 0u {
                done = true;
            } else {
                sp--;
                node = stack[sp];
            }
        }
    }
    return best;
}

fn occluded(o: vec3<f32>, d: vec3<f32>, dist: f32) -> bool {
    return trace(o, d, dist, true).tri != 0xffffffffu;
}

// ---- the paths -------------------------------------------------------------
fn basis(n: vec3<f32>) -> mat3x3<f32> {
    let s = select(-1.0, 1.0, n.z >= 0.0);
    let a = -1.0 / (s + n.z);
    let b = n.x * n.y * a;
    let t = vec3<f32>(1.0 + s * n.x * n.x * a, s * b, -s * n.x);
    let bt = vec3<f32>(b, s + n.y * n.y * a, -n.y);
    return mat3x3<f32>(t, bt, n);
}

fn camera_dir(px: vec2<f32>) -> vec3<f32> {
    let uv = px / vec2<f32>(f32(params.size.x), f32(params.size.y));
    return normalize(view_ray(uv, 1.0) - view_ray(uv, 0.0));
}

@compute @workgroup_size(64)
fn cs_camera(@builtin(global_invocation_id) gid: vec3<u32>) {
    let i = gid.x;
    let pixels = params.range.y;
    if i >= pixels * params.size.z {
        return;
    }
    let pixel = params.range.x + i % pixels;
    let sample = i / pixels + params.size.w;
    paths[i].state = vec4<u32>(pcg(pcg(pcg(params.opts.x) ^ pixel) ^ (sample * 0x9e3779b9u)), pixel, 0u, 0u);
    let jitter = vec2<f32>(rand(i), rand(i));
    let px = vec2<f32>(f32(pixel % params.size.x), f32(pixel / params.size.x)) + jitter;
    // each sample at its own time in the shutter
    let shutter = rand(i) - 0.5;
    paths[i].origin = vec4<f32>(frame.camera_time.xyz + params.motion.xyz * shutter, 0.0);
    paths[i].dir = vec4<f32>(camera_dir(px), 1.0);
    paths[i].throughput = vec4<f32>(1.0);
    paths[i].radiance = vec4<f32>(0.0);
}

@compute @workgroup_size(64)
fn cs_trace(@builtin(global_invocation_id) gid: vec3<u32>) {
    let i = gid.x;
    if i >= params.range.y * params.size.z {
        return;
    }
    let path = paths[i];
    var rec: RfRayHit;
    rec.view_hit = vec4<f32>(0.0);
    if path.dir.w > 0.5 {
        let o = path.origin.xyz;
        let d = path.dir.xyz;
        let h = trace(o, d, 1.0e30, false);
        if h.tri != 0xffffffffu {
            let w = 1.0 - h.u - h.v;
            let k = 9u * h.tri;
            let n = normalize(attrs[k].xyz * w + attrs[k + 3u].xyz * h.u + attrs[k + 6u].xyz * h.v);
            let uv = vec2<f32>(attrs[k].w, attrs[k + 2u].x) * w + vec2<f32>(attrs[k + 3u].w, attrs[k + 5u].x) * h.u + vec2<f32>(attrs[k + 6u].w, attrs[k + 8u].x) * h.v;
            let tangent = attrs[k + 1u] * w + attrs[k + 4u] * h.u + attrs[k + 7u] * h.v;
            let draw = attrs[k + 2u].y;
            let p = o + d * h.t;
            // surfaces are seen from both sides: the normal faces the ray
            let facing = select(-1.0, 1.0, dot(n, d) < 0.0);
            rec.position_footprint = vec4<f32>(p, path.origin.w + h.t * params.sky.w);
            rec.normal_draw = vec4<f32>(n * facing, draw);
            rec.uv = vec4<f32>(uv, h.t, 0.0);
            rec.tangent = vec4<f32>(tangent.xyz, tangent.w);
            rec.view_hit = vec4<f32>(-d, 1.0);
        } else {
            rec.uv = vec4<f32>(0.0, 0.0, 1.0e30, 0.0);
        }
    }
    hits[i] = rec;
}

// Smith's masking and shadowing for GGX of width `a` (separable): a
// smooth mirror reflects all Fresnel gives it (the lighting pass's remapped
// k darkens smooth surfaces away from the normal).
fn smith_ggx(nv: f32, nl: f32, a: f32) -> f32 {
    let a2 = a * a;
    return (2.0 * nv / (nv + sqrt(a2 + (1.0 - a2) * nv * nv))) * (2.0 * nl / (nl + sqrt(a2 + (1.0 - a2) * nl * nl)));
}

struct Bsdf {
    cover: f32,            // the share of the surface under water
    n_w: vec3<f32>,        // the water's normal
    r_w: f32,
    n_d: vec3<f32>,        // the surface's own
    r_d: f32,
    albedo: vec3<f32>,
    metallic: f32,
}

// The wet surface's BRDF times the cosine, towards `l` from `v`: the water's
// reflection, and the dry surface's light through the film.
fn wet_brdf(b: Bsdf, v: vec3<f32>, l: vec3<f32>) -> vec3<f32> {
    let nl = dot(b.n_w, l);
    let nv = max(dot(b.n_w, v), 1e-3);
    var out = vec3<f32>(0.0);
    if nl > 0.0 {
        let h = normalize(v + l);
        let a = b.r_w * b.r_w;
        let f = fresnel_dielectric(dot(h, v), WATER_N);
        out += vec3<f32>(d_ggx(max(dot(b.n_w, h), 0.0), a) * smith_ggx(nv, nl, a) * f / (4.0 * nv * nl + 1e-4) * nl);
        let through = (1.0 - fresnel_dielectric(nl, WATER_N)) * (1.0 - fresnel_dielectric(nv, WATER_N));
        let nld = max(dot(b.n_d, l), 0.0);
        let rho = b.albedo * (1.0 - b.metallic);
        // where the water meets a rough (porous) surface, the light it
        // scatters is trapped in the film; a smooth one (paint, glass)
        // scatters under its own coat, which the film barely changes
        let porosity = saturate((b.r_d - 0.5) / 0.4);
        let trapped = rho / (PI * WATER_N * WATER_N * (1.0 - rho * WATER_INTERNAL));
        let coated = rho / PI;
        let diffuse = mix(coated, trapped, porosity) * nld;
        let metal = b.metallic * brdf(b.n_d, v, l, max(dot(b.n_d, v), 1e-3), b.r_d, b.albedo, vec3<f32>(0.0));
        out += through * (diffuse + metal);
    }
    return out;
}

fn eval_bsdf(b: Bsdf, v: vec3<f32>, l: vec3<f32>) -> vec3<f32> {
    let f0 = mix(vec3<f32>(0.04), b.albedo, b.metallic);
    let dry = brdf(b.n_d, v, l, max(dot(b.n_d, v), 1e-3), b.r_d, f0, b.albedo * (1.0 - b.metallic));
    return mix(dry, wet_brdf(b, v, l), b.cover);
}

// The lobes' shares: the water's mirror, the surface's own specular, its
// diffuse light.
fn lobes(b: Bsdf) -> vec3<f32> {
    let w = b.cover * 0.5;
    let s = (1.0 - b.cover) * 0.4;
    return vec3<f32>(w, s, 1.0 - w - s);
}

fn ggx_pdf(n: vec3<f32>, r: f32, v: vec3<f32>, l: vec3<f32>) -> f32 {
    let h = normalize(v + l);
    let nh = max(dot(n, h), 0.0);
    let vh = max(dot(v, h), 1e-4);
    return select(0.0, d_ggx(nh, r * r) * nh / (4.0 * vh), dot(n, l) > 0.0);
}

fn pdf_bsdf(b: Bsdf, v: vec3<f32>, l: vec3<f32>) -> f32 {
    let p = lobes(b);
    return p.x * ggx_pdf(b.n_w, b.r_w, v, l) + p.y * ggx_pdf(b.n_d, b.r_d, v, l) + p.z * max(dot(b.n_d, l), 0.0) / PI;
}

fn sample_ggx(n: vec3<f32>, r: f32, v: vec3<f32>, u: vec2<f32>) -> vec3<f32> {
    let a = r * r;
    let phi = 2.0 * PI * u.x;
    let ct = sqrt((1.0 - u.y) / (1.0 + (a * a - 1.0) * u.y));
    let st = sqrt(max(0.0, 1.0 - ct * ct));
    let h = basis(n) * vec3<f32>(st * cos(phi), st * sin(phi), ct);
    return reflect(-v, h);
}

// Which lobe a sample draws from: 0 the water's, 1 the surface's specular,
// 2 its diffuse light.
fn sample_lobe(i: u32, b: Bsdf) -> u32 {
    let p = lobes(b);
    let pick = rand(i);
    return select(select(2u, 1u, pick < p.x + p.y), 0u, pick < p.x);
}

fn sample_bsdf(i: u32, b: Bsdf, v: vec3<f32>, lobe: u32) -> vec3<f32> {
    let u = vec2<f32>(rand(i), rand(i));
    var l: vec3<f32>;
    if lobe == 0u {
        l = sample_ggx(b.n_w, b.r_w, v, u);
    } else if lobe == 1u {
        l = sample_ggx(b.n_d, b.r_d, v, u);
    } else {
        let r = sqrt(u.x);
        let phi = 2.0 * PI * u.y;
        l = basis(b.n_d) * vec3<f32>(r * cos(phi), r * sin(phi), sqrt(max(0.0, 1.0 - u.x)));
    }
    return l;
}

fn sky(d: vec3<f32>) -> vec3<f32> {
    return select(sky_with_fog(d), params.sky.rgb, params.opts.z == 1u);
}

@compute @workgroup_size(64)
fn cs_shade(@builtin(global_invocation_id) gid: vec3<u32>) {
    let i = gid.x;
    if i >= params.range.y * params.size.z || paths[i].dir.w < 0.5 {
        return;
    }
    let h = hits[i];
    var thr = paths[i].throughput.rgb;
    var rad = paths[i].radiance.rgb;
    let uniform_sky = params.opts.z == 1u;
    if h.view_hit.w < 0.5 {
        rad += thr * sky(paths[i].dir.xyz);
        paths[i].radiance = vec4<f32>(rad, 0.0);
        paths[i].dir.w = 0.0;
        return;
    }
    // the rain's extinction and in-scattering along the segment
    if !uniform_sky {
        let t = exp(-lighting.sky.z * h.uv.z);
        rad += thr * (1.0 - t) * lighting.fog_color.rgb;
        thr *= t;
    }
    let s = surfs[i];
    let p = h.position_footprint.xyz;
    let v = h.view_hit.xyz;
    let ng = h.normal_draw.xyz;
    // a shading normal turned away from the viewer is bent back to face it
    var b: Bsdf;
    b.cover = saturate(max(s.emission_wetness.w, s.water.x * 25.0));
    b.n_w = normalize(s.normal_roughness.xyz + ng * max(0.0, -dot(s.normal_roughness.xyz, v) + 0.01));
    b.r_w = clamp(s.normal_roughness.w, 0.02, 1.0);
    b.n_d = normalize(s.dry_normal_roughness.xyz + ng * max(0.0, -dot(s.dry_normal_roughness.xyz, v) + 0.01));
    b.r_d = clamp(s.dry_normal_roughness.w, 0.02, 1.0);
    b.albedo = s.dry_albedo_metallic.rgb;
    b.metallic = s.dry_albedo_metallic.w;
    // emission is seen along camera rays and mirror-like bounces; the light
    // it casts on the rest of the scene is the lamps' and headlights' own
    // (their point lights), as in the realtime frame, not counted twice
    if paths[i].state.w == 0u {
        rad += thr * s.emission_wetness.rgb;
    }
    let o = p + ng * EPS;
    if !uniform_sky {
        // the sun
        let l = normalize(lighting.sun_dir.xyz);
        let sun_rad = lighting.sun_color.rgb * lighting.sun_dir.w * (1.0 - 0.85 * lighting.sky.x) * PI;
        if lighting.sun_dir.w > 0.0 && dot(ng, l) > 0.0 && !occluded(o, l, 1.0e30) {
            rad += thr * eval_bsdf(b, v, l) * sun_rad;
        }
        // lamps and headlights
        let count = u32(lighting.params.x);
        for (var k = 0u; k < count; k++) {
            let li = light_at(k, p);
            if li.w > 0.0 && dot(ng, li.xyz) > 0.0 {
                let dist = length(lighting.lights_pos[k].xyz - p);
                // a lamp's light sits in its head: the last LIGHT_CLEARANCE
                // of the way is the fixture's, which the light leaves by
                if !occluded(o, li.xyz, max(dist - LIGHT_CLEARANCE, 0.0)) {
                    rad += thr * eval_bsdf(b, v, li.xyz) * lighting.lights_color[k].rgb * li.w;
                }
            }
        }
    }
    // the next direction
    let pick = sample_lobe(i, b);
    let l = sample_bsdf(i, b, v, pick);
    // after a diffuse or rough bounce, emission is no longer seen
    let rough = select(b.r_d, b.r_w, pick == 0u) > 0.25 || pick == 2u;
    paths[i].state.w = select(0u, 1u, rough || paths[i].state.w == 1u);
    let pdf = pdf_bsdf(b, v, l);
    var alive = dot(ng, l) > 0.0 && pdf > 1e-8;
    if alive {
        thr *= eval_bsdf(b, v, l) / pdf;
    }
    let bounce = paths[i].state.z + 1u;
    if bounce >= params.opts.y {
        alive = false;
    }
    if alive && bounce >= 3u {
        let q = clamp(max(thr.r, max(thr.g, thr.b)), 0.05, 1.0);
        if rand(i) > q {
            alive = false;
        } else {
            thr /= q;
        }
    }
    paths[i].state.z = bounce;
    paths[i].origin = vec4<f32>(o, h.position_footprint.w);
    paths[i].dir = vec4<f32>(l, select(0.0, 1.0, alive));
    paths[i].throughput = vec4<f32>(thr, 1.0);
    paths[i].radiance = vec4<f32>(rad, 0.0);
}

// Each pixel's sums over the batch's paths: radiance (rgb) and samples (w),
// then the squared luminance (x).
@compute @workgroup_size(64)
fn cs_accumulate(@builtin(global_invocation_id) gid: vec3<u32>) {
    let j = gid.x;
    let pixels = params.range.y;
    if j >= pixels {
        return;
    }
    let pixel = params.range.x + j;
    var sum = accum[2u * pixel];
    var sq = accum[2u * pixel + 1u];
    for (var s = 0u; s < params.size.z; s++) {
        let r = paths[j + s * pixels].radiance.rgb;
        // a sample that went wrong (not a number) counts as black
        let ok = all(r == r) && all(abs(r) < vec3<f32>(1.0e30));
        let c = select(vec3<f32>(0.0), r, ok);
        let y = dot(c, vec3<f32>(0.2126, 0.7152, 0.0722));
        sum += vec4<f32>(c, 1.0);
        sq.x += y * y;
    }
    accum[2u * pixel] = sum;
    accum[2u * pixel + 1u] = sq;
}
