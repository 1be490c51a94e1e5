// ---- rainforge runtime: lighting uniforms and shared functions --------------
const MAX_LIGHTS: u32 = 12u;
const PI: f32 = 3.14159265;

struct Lighting {
    inv_view_proj: mat4x4<f32>,
    sun_dir: vec4<f32>,     // xyz: towards the sun, w: sun intensity (0 at night)
    sun_color: vec4<f32>,   // rgb, w: sky mode (0 day, 1 overcast, 2 night)
    sky: vec4<f32>,         // x: cloudiness, y: exposure, z: fog extinction 1/m, w: ambient scale
    fog_color: vec4<f32>,   // rgb, w: unused
    params: vec4<f32>,      // x: light count, y: reflections (0/1), z: reflection roughness spread, w: 1/viewport height
    ambient_up: vec4<f32>,      // sky light from above (rgb), computed once per frame
    ambient_horizon: vec4<f32>, // from the horizon
    ambient_ground: vec4<f32>,  // bounced from the ground
    lights_pos: array<vec4<f32>, 12>,   // xyz position, w range (m)
    lights_color: array<vec4<f32>, 12>, // rgb radiant intensity, w: cosine of the spot cone (-2 for omni)
    lights_dir: array<vec4<f32>, 12>,   // xyz spot direction
}

@group(0) @binding(1) var<uniform> lighting: Lighting;

fn night_factor() -> f32 {
    return select(0.0, 1.0, lighting.sun_color.w > 1.5);
}

// Analytic sky: clear gradient with sun disk and glow, overcast grey, or night.
// (One return at the end: llvmpipe compiles a fragment shader again at
// every draw when a function it inlines returns early, and keeps the code.)
fn sky_radiance(d_in: vec3<f32>) -> vec3<f32> {
    let d = normalize(d_in);
    let up = d.y;
    let cloud = lighting.sky.x;
    // night: a dark gradient and a glow at the horizon
    let g = 1.0 - saturate(abs(up));
    let g2 = g * g;
    let glow = vec3<f32>(0.012, 0.009, 0.006) * (g2 * g2 * g2);
    let night = mix(vec3<f32>(0.002, 0.0025, 0.005), vec3<f32>(0.0006, 0.0008, 0.002), saturate(up)) + glow;
    // day: powers by multiplication and sqrt (transcendental functions
    // are slow on software rasterisers)
    let h = sqrt(saturate(up));
    let clear = mix(vec3<f32>(0.75, 0.82, 0.92), vec3<f32>(0.22, 0.4, 0.78), h) * 0.6;
    let overcast = vec3<f32>(0.62, 0.64, 0.68) * (0.55 + 0.45 * saturate(up)) * 0.55;
    var col = mix(clear, overcast, cloud);
    let mu = dot(d, normalize(lighting.sun_dir.xyz));
    let sun = lighting.sun_color.rgb * lighting.sun_dir.w;
    let m3 = saturate(mu) * saturate(mu) * saturate(mu);
    var m48 = m3 * m3;
    m48 = m48 * m48;
    m48 = m48 * m48;
    m48 = m48 * m48;
    col += sun * (smoothstep(0.99985, 0.99995, mu) * 60.0 + m48 * 0.6) * (1.0 - cloud);
    // below the horizon: the ground's bounce light
    let ground = vec3<f32>(0.18, 0.17, 0.16) * (0.4 + 0.6 * lighting.sun_dir.w);
    col = mix(col, ground, saturate(-up * 8.0));
    // (both are computed and one chosen: llvmpipe compiles a fragment
    // shader again at every draw where it branches here, and keeps the code)
    return select(col, night, lighting.sun_color.w > 1.5);
}

// Irradiance-like ambient from the sky for a normal: the sky's radiance
// overhead, at the horizon and from the ground, blended by the normal.
fn sky_ambient(n: vec3<f32>) -> vec3<f32> {
    let t = n.y * 0.5 + 0.5;
    return mix(lighting.ambient_ground.rgb, mix(lighting.ambient_horizon.rgb, lighting.ambient_up.rgb, saturate(n.y)), t) * lighting.sky.w;
}

// Radiance arriving from light `i` at `p` (w; 0 out of range), and its
// direction (one return, as in `sky_radiance`).
fn light_at(i: u32, p: vec3<f32>) -> vec4<f32> {
    let lp = lighting.lights_pos[i];
    let to = lp.xyz - p;
    let d2 = max(dot(to, to), 1e-4);
    var out = vec4<f32>(0.0, 1.0, 0.0, 0.0);
    if d2 < lp.w * lp.w {
        let lc = lighting.lights_color[i];
        let d = sqrt(d2);
        let l = to / d;
        let x = d2 / (lp.w * lp.w);
        let window = (1.0 - x * x) * (1.0 - x * x);
        // omni lights (w -2) have no cone
        let c = dot(-l, lighting.lights_dir[i].xyz);
        let spot = select(1.0, smoothstep(lc.w, mix(lc.w, 1.0, 0.3), c), lc.w > -1.5);
        out = vec4<f32>(l, window * spot / d2);
    }
    return out;
}

// Narkowicz's fit of the ACES filmic curve.
fn aces(x: vec3<f32>) -> vec3<f32> {
    return saturate((x * (2.51 * x + 0.03)) / (x * (2.43 * x + 0.59) + 0.14));
}

fn fog(col: vec3<f32>, dist: f32) -> vec3<f32> {
    let t = exp(-lighting.sky.z * dist);
    return col * t + lighting.fog_color.rgb * (1.0 - t);
}

// ---- the BRDF of the lighting pass and the reference tracer ---------------
// Fresnel reflectance of a dielectric (both polarisations averaged) for the
// cosine `c_in` on the side of relative index `eta`: water is 1.33.
fn fresnel_dielectric(c_in: f32, eta: f32) -> f32 {
    let c = saturate(c_in);
    let s2 = (1.0 - c * c) / (eta * eta);
    let ct = sqrt(max(0.0, 1.0 - s2));
    let rs = (c - eta * ct) / (c + eta * ct);
    let rp = (eta * c - ct) / (eta * c + ct);
    // past the critical angle (from inside) everything is reflected
    return select(0.5 * (rs * rs + rp * rp), 1.0, s2 >= 1.0);
}

fn d_ggx(nh: f32, a: f32) -> f32 {
    let a2 = a * a;
    let d = nh * nh * (a2 - 1.0) + 1.0;
    return a2 / (PI * d * d);
}

fn g_smith(nv: f32, nl: f32, roughness: f32) -> f32 {
    let k = (roughness + 1.0) * (roughness + 1.0) / 8.0;
    return (nv / (nv * (1.0 - k) + k)) * (nl / (nl * (1.0 - k) + k));
}

fn pow5(x: f32) -> f32 {
    let x2 = x * x;
    return x2 * x2 * x;
}

fn f_schlick(f0: vec3<f32>, c: f32) -> vec3<f32> {
    return f0 + (1.0 - f0) * pow5(1.0 - saturate(c));
}

fn f_schlick_rough(f0: vec3<f32>, c: f32, roughness: f32) -> vec3<f32> {
    return f0 + (max(vec3<f32>(1.0 - roughness), f0) - f0) * pow5(1.0 - saturate(c));
}

fn brdf(n: vec3<f32>, v: vec3<f32>, l: vec3<f32>, nv: f32, roughness: f32, f0: vec3<f32>, diffuse_color: vec3<f32>) -> vec3<f32> {
    // one return (see `sky_radiance`)
    let nl = dot(n, l);
    var out = vec3<f32>(0.0);
    if nl > 0.0 {
        let h = normalize(v + l);
        let nh = max(dot(n, h), 0.0);
        let f = f_schlick(f0, dot(h, v));
        let spec = d_ggx(nh, roughness * roughness) * g_smith(nv, nl, roughness) * f / (4.0 * nv * nl + 1e-4);
        let diffuse = (1.0 - f) * diffuse_color / PI;
        out = (diffuse + spec) * nl;
    }
    return out;
}
