//! WGSL helpers of the effect and rain nodes. The rain physics' numbers
//! (the Gunn-Kinzer table, Marshall-Palmer's N0 and Λ, the splash table,
//! the bins of the integrals) are written from `rainforge_physics`, their
//! one copy; the node library's f32 evaluation, which the differential test
//! runs against this WGSL, is tested against the same functions in f64.

use super::helper::Helper;
use rainforge_graph::rain::{BINS, GUNN_KINZER, N0};
use std::sync::OnceLock;

fn leak(s: String) -> &'static str {
    Box::leak(s.into_boxed_str())
}

fn terminal_velocity() -> &'static str {
    let table: Vec<String> = GUNN_KINZER
        .iter()
        .map(|(_, v)| crate::emit::literal(&rainforge_graph::Value::F32(*v as f32)))
        .collect();
    leak(format!(
        r#"// Gunn & Kinzer (1949) fall speed, m/s, of a drop of diameter d mm:
// their table, linear between points (0.1 mm steps to 1 mm, then 0.2 mm).
fn rf_terminal_velocity(d: f32) -> f32 {{
    var v = array<f32, 34>({});
    if d <= 0.1 {{
        let x = max(d, 0.0) / 0.1;
        return v[0] * x * x;
    }}
    if d >= 5.8 {{
        return v[33];
    }}
    let x = select(9.0 + (d - 1.0) / 0.2, (d - 0.1) / 0.1, d < 1.0);
    let i = u32(clamp(i32(floor(x)), 0, 32));
    let t = x - f32(i);
    return v[i] + (v[i + 1u] - v[i]) * t;
}}
"#,
        table.join(", ")
    ))
}

fn rain_functions() -> &'static str {
    let n0 = crate::emit::decimal(N0);
    let d = |x: f64| crate::emit::decimal(x as f32);
    let (la, lb, lmin) = (
        d(rainforge_physics::LAMBDA_A),
        d(rainforge_physics::LAMBDA_B),
        d(rainforge_physics::LAMBDA_MIN_RATE),
    );
    let sign = if rainforge_physics::LAMBDA_B < 0.0 {
        "-"
    } else {
        ""
    };
    leak(format!(
        r#"// Marshall-Palmer Lambda, 1/mm.
fn rf_lambda(rain_rate: f32) -> f32 {{
    return {la} * pow(max(rain_rate, {lmin}), {sign}{lb});
}}

// Drops per m3 with diameters in [lo, hi] mm.
fn rf_drop_density(rain_rate: f32, lo: f32, hi: f32) -> f32 {{
    if rain_rate <= 0.0 || hi <= lo {{
        return 0.0;
    }}
    let l = rf_lambda(rain_rate);
    return {n0} / l * (exp(-l * lo) - exp(-l * hi));
}}

// exp(-l D) over [a, a + w] mm integrated exactly (x), and the D of its
// centroid (y): a bin of the integrals over drop size.
fn rf_exp_bin(l: f32, a: f32, w: f32) -> vec2<f32> {{
    let x = l * w;
    // (1 - e^-x) / x and the centroid's offset in bins, 1/x - 1/(e^x - 1):
    // their series where the direct forms cancel
    var mass = 1.0 - x * (0.5 - x * (1.0 / 6.0 - x / 24.0));
    var offset = 0.5 - x * (1.0 / 12.0 - x * x / 720.0);
    if x >= 0.1 {{
        let e = exp(-x);
        mass = (1.0 - e) / x;
        offset = 1.0 / x - e / (1.0 - e);
    }}
    return vec2<f32>(exp(-l * a) * w * mass, a + w * offset);
}}

// Drops through a horizontal m2 per s with diameters in [lo, hi] mm.
fn rf_drop_flux(rain_rate: f32, lo: f32, hi: f32) -> f32 {{
    if rain_rate <= 0.0 || hi <= lo {{
        return 0.0;
    }}
    let l = rf_lambda(rain_rate);
    let w = (hi - lo) / {bins}.0;
    var s = 0.0;
    for (var i = 0u; i < {bins}u; i = i + 1u) {{
        let bin = rf_exp_bin(l, lo + f32(i) * w, w);
        s = s + {n0} * bin.x * rf_terminal_velocity(bin.y);
    }}
    return s;
}}

// Inverse of the exponential N(D) truncated to [a, b], for u in [0, 1).
fn rf_drop_inverse(u: f32, a: f32, b: f32, l: f32) -> f32 {{
    let span = 1.0 - exp(-l * (b - a));
    return a - log(1.0 - u * span) / l;
}}

// A drop diameter in [lo, hi] mm for u in [0, 1), distributed as N(D) or,
// with flux, as N(D) v(D).
fn rf_drop_diameter(u_in: f32, rain_rate: f32, lo: f32, hi_in: f32, flux: bool) -> f32 {{
    let hi = max(hi_in, lo);
    let l = rf_lambda(rain_rate);
    let u = clamp(u_in, 0.0, 0.999999);
    if !flux {{
        return clamp(rf_drop_inverse(u, lo, hi, l), lo, hi);
    }}
    let w = (hi - lo) / {bins}.0;
    var total = 0.0;
    for (var i = 0u; i < {bins}u; i = i + 1u) {{
        let bin = rf_exp_bin(l, f32(i) * w, w);
        total = total + bin.x * rf_terminal_velocity(lo + bin.y);
    }}
    let target_weight = u * total;
    var acc = 0.0;
    for (var i = 0u; i < {bins}u; i = i + 1u) {{
        let bin = rf_exp_bin(l, f32(i) * w, w);
        let wi = bin.x * rf_terminal_velocity(lo + bin.y);
        if acc + wi > target_weight || i == {bins}u - 1u {{
            let a = lo + f32(i) * w;
            let t = clamp((target_weight - acc) / max(wi, 1e-30), 0.0, 0.999999);
            return clamp(rf_drop_inverse(t, a, a + w, l), lo, hi);
        }}
        acc = acc + wi;
    }}
    return hi;
}}
"#,
        bins = BINS
    ))
}

/// The splash fraction of thesis Table 4.4, from `rainforge_physics::SPLASH`.
fn splash_fraction() -> &'static str {
    let [(r0, f0), (r1, f1), (r2, f2)] = rainforge_physics::SPLASH;
    let d = |x: f64| crate::emit::decimal(x as f32);
    leak(format!(
        r#"// Fraction of landing drops that splash (thesis Table 4.4): {f0} at
// {r0} mm/h and below, {f1} at {r1}, {f2} from {r2}, interpolated in log R; 0
// without rain.
fn rf_splash_fraction(r: f32) -> f32 {{
    if r <= 0.0 {{
        return 0.0;
    }}
    if r <= {r0d} {{
        return {f0d};
    }}
    if r <= {r1d} {{
        return mix({f0d}, {f1d}, log(r / {r0d}) / log({q1}));
    }}
    return mix({f1d}, {f2d}, min(log(r / {r1d}) / log({q2}), 1.0));
}}
"#,
        r0d = d(r0),
        r1d = d(r1),
        f0d = d(f0),
        f1d = d(f1),
        f2d = d(f2),
        q1 = d(r1 / r0),
        q2 = d(r2 / r1),
    ))
}

/// The lens helpers: the glass, the impacts on it, a drop sliding, a wiper
/// (`rainforge_graph::lens` is their f32 reference).
fn lens_impacts() -> &'static str {
    let n0 = crate::emit::decimal(N0);
    leak(format!(
        r#"struct RfLensImpacts {{
    rate: f32,
    diameter: f32,
}}

// The speed at which drops of diameter d mm cross a glass of normal n
// moving at velocity in a wind (x, z).
fn rf_lens_crossing(d: f32, wind: vec2<f32>, velocity: vec3<f32>, n: vec3<f32>) -> f32 {{
    let rel = vec3<f32>(wind.x - velocity.x, -rf_terminal_velocity(d) - velocity.y, wind.y - velocity.z);
    return abs(dot(rel, n));
}}

// Impacts per second on a glass (area x (1 - shelter) x the integral of
// N(D) |(v(D) - v_glass) . n| dD over [lo, hi]), and a diameter drawn from
// them for u in [0, 1).
fn rf_lens_impacts(rain_rate: f32, lo: f32, hi_in: f32, wind: vec2<f32>, velocity: vec3<f32>, normal: vec3<f32>, area: f32, shelter: f32, u: f32) -> RfLensImpacts {{
    let hi = max(hi_in, lo);
    if rain_rate <= 0.0 || hi <= lo {{
        return RfLensImpacts(0.0, lo);
    }}
    let l = rf_lambda(rain_rate);
    let w = (hi - lo) / {bins}.0;
    var total = 0.0;
    for (var i = 0u; i < {bins}u; i = i + 1u) {{
        let bin = rf_exp_bin(l, lo + f32(i) * w, w);
        total = total + bin.x * rf_lens_crossing(bin.y, wind, velocity, normal);
    }}
    let rate = {n0} * total * max(area, 0.0) * (1.0 - clamp(shelter, 0.0, 1.0));
    let target_weight = clamp(u, 0.0, 0.999999) * total;
    var acc = 0.0;
    var diameter = hi;
    for (var i = 0u; i < {bins}u; i = i + 1u) {{
        let bin = rf_exp_bin(l, lo + f32(i) * w, w);
        let wi = bin.x * rf_lens_crossing(bin.y, wind, velocity, normal);
        if acc + wi > target_weight || i == {bins}u - 1u {{
            let t = clamp((target_weight - acc) / max(wi, 1e-30), 0.0, 1.0);
            diameter = lo + (f32(i) + t) * w;
            break;
        }}
        acc = acc + wi;
    }}
    return RfLensImpacts(rate, diameter);
}}
"#,
        bins = BINS
    ))
}

const LENS: &[Helper] = &[
    Helper {
        name: "rf_lens_glass",
        deps: &[],
        code: r#"struct RfLensGlass {
    normal: vec3<f32>,
    up: vec3<f32>,
    right: vec3<f32>,
    centre: vec3<f32>,
    area: f32,
    gravity: vec3<f32>,
    air: vec3<f32>,
    outside: f32,
}

// The glass before the camera (distance m ahead along its horizontal
// forward, tilt degrees from the horizontal), and gravity and the air
// stream along it at a point (glass coordinates).
fn rf_lens_glass(distance: f32, tilt: f32, width: f32, height: f32, at: vec3<f32>, spread: f32, cam: Camera, wind: vec2<f32>) -> RfLensGlass {
    let t = radians(tilt);
    let s = sin(t);
    let c = cos(t);
    let fwd = cam.forward;
    let normal = vec3<f32>(s * fwd.x, c + s * fwd.y, s * fwd.z);
    let up = vec3<f32>(-c * fwd.x, s - c * fwd.y, -c * fwd.z);
    let v = cam.velocity;
    let rel = vec3<f32>(wind.x - v.x, -v.y, wind.y - v.z);
    let along = dot(rel, up);
    let across = dot(rel, cam.right);
    let side = clamp(at.x / max(0.5 * width, 0.001), -1.0, 1.0);
    return RfLensGlass(
        normal,
        up,
        cam.right,
        cam.position + distance * fwd,
        width * height,
        vec3<f32>(0.0, -9.81 * s, 0.0),
        vec3<f32>(across + spread * side * abs(along), along, 0.0),
        select(0.0, 1.0, abs(at.x) > 0.5 * width || abs(at.y) > 0.5 * height),
    );
}
"#,
    },
    Helper {
        name: "rf_lens_impacts",
        deps: &["rf_rain", "rf_terminal_velocity"],
        code: "",
    },
    Helper {
        name: "rf_lens_cap",
        deps: &[],
        code: r#"// The contact radius (x, m) and height (y) of a spherical cap of contact
// angle theta (radians) holding a sphere of diameter d m.
fn rf_lens_cap(d: f32, theta: f32) -> vec2<f32> {
    let s = max(sin(theta), 0.001);
    let c = cos(theta);
    let f = (2.0 - 3.0 * c + c * c * c) / (s * s * s);
    let a = d * pow(0.5 / max(f, 0.000001), 1.0 / 3.0);
    return vec2<f32>(a, a * (1.0 - c) / s);
}
"#,
    },
    Helper {
        name: "rf_lens_slide",
        deps: &["rf_lens_cap"],
        code: r#"struct RfLensSlide {
    velocity: vec3<f32>,
    sliding: f32,
    critical: f32,
}

// A drop on the glass over a step: its weight and the air's drag against
// the hold of contact-angle hysteresis (Furmidge), slowed by friction when
// it slides; and the diameter (mm) above which drops slide there.
fn rf_lens_slide(d_in: f32, velocity: vec3<f32>, gravity: vec3<f32>, air: vec3<f32>, share: f32, contact_angle: f32, hysteresis: f32, drag: f32, friction: f32, dt: f32) -> RfLensSlide {
    let d = max(d_in, 0.000001);
    let theta = radians(clamp(contact_angle, 5.0, 175.0));
    let cap = rf_lens_cap(d, theta);
    let a = cap.x;
    let h = cap.y;
    let volume = 3.14159265 * d * d * d / 6.0;
    let m = 1000.0 * volume;
    let frontal = 0.5 * 3.14159265 * a * h;
    let u = vec2<f32>(share * air.x - velocity.x, share * air.y - velocity.y);
    let speed = sqrt(u.x * u.x + u.y * u.y);
    let k_air = 0.5 * 1.2 * max(drag, 0.0) * frontal * speed;
    let force = vec2<f32>(m * gravity.x + k_air * u.x, m * gravity.y + k_air * u.y);
    let f = sqrt(force.x * force.x + force.y * force.y);
    let hold = 0.072 * 2.0 * a * max(hysteresis, 0.0);
    let sliding = f > hold;
    var v = vec3<f32>(0.0);
    if sliding {
        // the drag and the friction implicit in the new velocity
        let kk = k_air / m;
        let held = hold / (f * m);
        let k = 1.0 / (1.0 + dt * (kk + max(friction, 0.0)));
        v = vec3<f32>((velocity.x + dt * (gravity.x + kk * share * air.x - force.x * held)) * k, (velocity.y + dt * (gravity.y + kk * share * air.y - force.y * held)) * k, 0.0);
    }
    let c1 = a / d;
    let c2 = h / d;
    let g = sqrt(gravity.x * gravity.x + gravity.y * gravity.y);
    let ua = share * sqrt(air.x * air.x + air.y * air.y);
    let k3 = 1000.0 * 3.14159265 / 6.0 * g;
    let k2 = 0.5 * 1.2 * max(drag, 0.0) * 0.5 * 3.14159265 * c1 * c2 * ua * ua;
    let k1 = 0.072 * 2.0 * c1 * max(hysteresis, 0.0);
    var critical = 1.0;
    if k3 > 1e-9 {
        critical = (-k2 + sqrt(k2 * k2 + 4.0 * k3 * k1)) / (2.0 * k3);
    } else if k2 > 1e-12 {
        critical = k1 / k2;
    }
    return RfLensSlide(v, select(0.0, 1.0, sliding), min(critical * 1000.0, 1000.0));
}
"#,
    },
    Helper {
        name: "rf_lens_wiper",
        deps: &[],
        code: r#"struct RfLensWiper {
    swept: f32,
    angle: f32,
}

// A wiper's angle (radians) at time t: out from rest by sweep degrees and
// back once a period (0: parked).
fn rf_lens_wiper_angle(t: f32, period: f32, rest: f32, sweep: f32) -> f32 {
    var phase = 0.0;
    if period > 0.0 {
        phase = 0.5 - 0.5 * cos(6.28318531 * t / period);
    }
    return radians(rest + sweep * phase);
}

// Whether the blade passed over a point during the step that ends at t.
fn rf_lens_wiper(p: vec3<f32>, pivot: vec3<f32>, reach: f32, width: f32, rest: f32, sweep: f32, period: f32, t: f32, dt: f32) -> RfLensWiper {
    let a1 = rf_lens_wiper_angle(t, period, rest, sweep);
    let a0 = rf_lens_wiper_angle(t - dt, period, rest, sweep);
    let dx = p.x - pivot.x;
    let dy = p.y - pivot.y;
    let r = sqrt(dx * dx + dy * dy);
    if period <= 0.0 || r > reach || r < 0.0001 {
        return RfLensWiper(0.0, a1);
    }
    let phi = atan2(dy, dx);
    let margin = 0.5 * width / r;
    let lo = min(a0, a1) - margin;
    let hi = max(a0, a1) + margin;
    var swept = 0.0;
    for (var k = -1; k <= 1; k = k + 1) {
        let q = phi + f32(k) * 6.28318531;
        if q >= lo && q <= hi {
            swept = 1.0;
        }
    }
    return RfLensWiper(swept, a1);
}
"#,
    },
];

const EFFECT: &[Helper] = &[
    Helper {
        name: "rf_random4",
        deps: &["rf_hash_u32"],
        code: r#"// Four random numbers in [0, 1) for a seed, a particle and a salt.
fn rf_random4(seed: u32, id: u32, salt: u32) -> vec4<f32> {
    var h = rf_hash_u32(seed ^ rf_hash_u32(id ^ rf_hash_u32(salt)));
    var out = vec4<f32>(0.0);
    for (var i = 0u; i < 4u; i = i + 1u) {
        out[i] = f32(h >> 8u) * (1.0 / 16777216.0);
        h = rf_hash_u32(h);
    }
    return out;
}
"#,
    },
    Helper {
        name: "rf_particle_attributes",
        deps: &[],
        code: r#"struct RfAttributes {
    position: vec3<f32>,
    velocity: vec3<f32>,
    age: f32,
    lifetime: f32,
    age_fraction: f32,
    size: f32,
    color: vec3<f32>,
    custom: vec4<f32>,
    id: f32,
    weight: f32,
}

fn rf_particle_attributes(p: Particle) -> RfAttributes {
    let weight = select(0.0, bitcast<f32>(p.alive), p.alive != 0u);
    return RfAttributes(p.position, p.velocity, p.age, p.lifetime, saturate(p.age / max(p.lifetime, 1e-6)), p.size, p.color, p.custom, f32(p.id), weight);
}
"#,
    },
    Helper {
        name: "rf_particle_lod",
        deps: &[],
        code: r#"struct RfParticleLod {
    born: f32,
    weight: f32,
    fraction: f32,
}

// Fewer, heavier particles where what they draw is small in the view: at
// p, a width (m) narrower than `pixels` pixels is born with the
// probability width / (pixels' width there), at least 1 / max_weight, and
// a particle born stands for 1 / that. Every particle is born, each for
// one, at full detail (the frame's rain.z) or where the pixel's size is
// not known.
fn rf_particle_lod(p: vec3<f32>, width: f32, pixels: f32, max_weight: f32, u: f32, camera: vec3<f32>) -> RfParticleLod {
    let dist = max(length(p - camera), 1e-3);
    let resolved = 2.0 * fx.camera_forward.w / max(fx.camera_right.w, 1.0) * dist * max(pixels, 0.01);
    var fraction = clamp(max(width, 0.0) / max(resolved, 1e-30), 1.0 / clamp(max_weight, 1.0, 1024.0), 1.0);
    fraction = select(fraction, 1.0, fx.rain.z > 0.5 || resolved <= 1e-9);
    return RfParticleLod(select(0.0, 1.0, u < fraction), 1.0 / fraction, fraction);
}
"#,
    },
    Helper {
        name: "rf_collision",
        deps: &["rf_rain_map"],
        code: r#"struct RfCollision {
    hit: f32,
    height: f32,
    landed: f32,
}

// What is under the point: the first surface of the scene a drop falling
// along the rain map's direction meets (the runtime's rain-occlusion map:
// the road, kerbs, roofs, balconies), and the cars of the frame (a body
// 1.8 x 0.95 x 4.4 m along its heading, a cabin up to 1.45 m over its
// ground). `height`: the top of what is under the point. Without
// `with_cars`, the scene's surfaces only.
fn rf_collision(p: vec3<f32>, with_cars: bool) -> RfCollision {
    let m = rf_rain_map_at(p);
    // the surface under the point, along the fall
    var top = (p + rf_rain_map.fall.xyz * (m.y - m.x) * rf_rain_map.params.z).y;
    var hit = m.x >= m.y - m.z;
    let cars = select(0u, u32(fx.wind.w), with_cars);
    for (var i = 0u; i < min(cars, 16u); i = i + 1u) {
        let c = fx.cars[i];
        // the point in the car's frame: across and along it
        let ahead = vec2<f32>(sin(c.z), cos(c.z));
        let q = p.xz - c.xy;
        let d = abs(vec2<f32>(dot(q, vec2<f32>(ahead.y, -ahead.x)), dot(q, ahead)));
        if d.x < 0.9 && d.y < 2.2 {
            let cabin = d.x < 0.8 && d.y < 1.05;
            let car_top = c.w + select(0.95, 1.45, cabin);
            if p.y <= car_top && !hit {
                hit = true;
                top = car_top;
            } else if !hit {
                top = max(top, car_top);
            }
        }
    }
    // landed: on the surface or less than a step's fall (0.5 m) under it;
    // a point deeper in (born inside a building) is hit, not landed
    let landed = hit && top - p.y <= 0.5;
    return RfCollision(select(0.0, 1.0, hit), top, select(0.0, 1.0, landed));
}
"#,
    },
    Helper {
        name: "rf_drag",
        deps: &[],
        code: r#"// Relaxes v towards target with time constant tau over a step dt.
fn rf_drag(v: vec3<f32>, target_v: vec3<f32>, tau: f32, dt: f32) -> vec3<f32> {
    let k = 1.0 - exp(-dt / max(tau, 1e-3));
    return v + (target_v - v) * k;
}
"#,
    },
    Helper {
        name: "rf_rain_container",
        deps: &[],
        code: r#"struct RfContainer {
    position: vec3<f32>,
    scale: f32,
    area: f32,
}

// A point on the top of the box that follows the camera (its middle
// `across` to the right), denser near it (density falling linearly from
// `near_density` to that x far along the view), 1 / density, and the
// density-weighted top area.
fn rf_rain_container(u: vec2<f32>, width: f32, depth: f32, near: f32, top: f32, far_in: f32, across: f32, near_in: f32, cam: Camera) -> RfContainer {
    let far = clamp(far_in, 0.01, 1.0);
    let near_density = clamp(near_in, 0.01, 1.0);
    var z01 = u.y;
    if abs(1.0 - far) >= 1e-4 {
        let b = far - 1.0;
        z01 = (-1.0 + sqrt(max(1.0 + 2.0 * b * u.y * (1.0 + far) * 0.5, 0.0))) / b;
    }
    let density = near_density * (1.0 + (far - 1.0) * z01);
    let x = across + (u.x - 0.5) * width;
    let z = near + z01 * depth;
    let p = cam.position + cam.right * x + cam.forward * z;
    return RfContainer(vec3<f32>(p.x, top, p.z), 1.0 / density, width * depth * (1.0 + far) * 0.5 * near_density);
}
"#,
    },
    Helper {
        name: "rf_rain_lod",
        deps: &["rf_terminal_velocity"],
        code: r#"struct RfRainLod {
    start: f32,
    box_depth: f32,
    box_far_density: f32,
    weight: f32,
    view_near: f32,
    view_depth: f32,
    view_width: f32,
    view_across: f32,
    view_top: f32,
    view_density: f32,
    view_far_density: f32,
    born_inside: f32,
    in_view: f32,
}

// The rain's level of detail: where a drop of `diameter` mm is `pixels`
// wide at the frame's pixel size (the layer's start along the view), the
// box ending at start + band with the whole box's density profile, the
// part of it the view sees (its pyramid to there, widened upwind by the
// drift of the slowest drop as it falls from the top and by a streak and
// a step), a particle's weight there (fading out over the band), and
// whether a drop at p moving at `vel` was born in the whole box (left its
// top inside it: the drops a box born lower takes from the whole one),
// and whether it comes near the view's pyramid before it falls below it.
// Full detail (the frame's rain.z) puts the start out of reach.
fn rf_rain_lod(near: f32, depth: f32, far_in: f32, diameter: f32, pixels: f32, band_in: f32, p: vec3<f32>, width: f32, top: f32, min_diameter: f32, vel: vec3<f32>, cam: Camera) -> RfRainLod {
    let resolved = 2.0 * fx.camera_forward.w / max(fx.camera_right.w, 1.0) * pixels;
    var start = min(diameter * 0.001 / max(resolved, 1e-9), 1e4);
    start = select(start, 1e4, fx.rain.z > 0.5 || resolved <= 1e-9);
    let band = max(band_in, 0.0);
    let whole = max(depth, 0.1);
    let far_d = clamp(far_in, 0.01, 1.0);
    let d = clamp(start + band - near, 0.1, whole);
    let far = 1.0 + (far_d - 1.0) * d / whole;
    let z = dot(p - cam.position, cam.forward);
    let t = clamp((z - start) / max(band, 1e-3), 0.0, 1.0);
    let v = rf_rain_view(start, band, near, whole, far_d, width, top, min_diameter, cam);
    // where the drop left the whole box's top, from the camera then (the
    // box follows it)
    var inside = 1.0;
    let fall = -vel.y;
    if fall > 1e-3 {
        let age = max(top - p.y, 0.0) / fall;
        let born = p - cam.position - vec3<f32>(vel.x - cam.velocity.x, 0.0, vel.z - cam.velocity.z) * age;
        let bx = dot(born, cam.right);
        let bz = dot(born, cam.forward);
        inside = select(0.0, 1.0, abs(bx) <= 0.5 * max(width, 0.0) && bz >= near - 1e-4 && bz <= near + whole + 1e-4);
    }
    let seen = rf_rain_in_view(p - cam.position, vel, near + d, start, cam);
    return RfRainLod(start, d, far, 1.0 - t * t * (3.0 - 2.0 * t), v.near, v.depth, v.width, v.across, v.top, v.density, v.far_density, inside, seen);
}

// Whether a drop at `rel` from the camera moving at `vel` comes within a
// streak and a step of the view's pyramid to `end` along the view (its
// planes moved out by that) before it falls below the pyramid's lowest
// point: its path relative to the camera clipped by the planes. 1 where
// the view is not known or looks back, or at full detail.
fn rf_rain_in_view(rel: vec3<f32>, vel: vec3<f32>, end: f32, start: f32, cam: Camera) -> f32 {
    var c: array<vec3<f32>, 4>;
    var low = 0.0;
    var seen = start < 1e4;
    for (var k = 0u; k < 4u; k = k + 1u) {
        let ndc = vec2<f32>(select(-1.0, 1.0, (k & 1u) != 0u), select(-1.0, 1.0, (k & 2u) != 0u));
        let a = fx.inverse_view_proj * vec4<f32>(ndc, 0.0, 1.0);
        let b = fx.inverse_view_proj * vec4<f32>(ndc, 1.0, 1.0);
        c[k] = b.xyz / b.w - a.xyz / a.w;
        let along = dot(c[k], cam.forward);
        seen = seen && along > 1e-4;
        low = min(low, c[k].y * (max(end, 0.0) / max(along, 1e-4)));
    }
    if !seen {
        return 1.0;
    }
    let drift = vec3<f32>(fx.wind.x - cam.velocity.x, 0.0, fx.wind.y - cam.velocity.z);
    let span = max(cam.exposure, 0.0) + max(fx.time.y, 0.0);
    let margin = 0.1 + (rf_terminal_velocity(8.0) + length(drift)) * span;
    let d = vel - cam.velocity;
    let fall = -d.y;
    var t1 = 0.0;
    if fall > 1e-3 {
        t1 = max((rel.y - (low - margin)) / fall, 0.0);
    }
    var t0 = 0.0;
    let centre = c[0] + c[1] + c[2] + c[3];
    // the four sides (corner pairs), the far end and the camera's plane
    for (var k = 0u; k < 6u; k = k + 1u) {
        var n = -cam.forward;
        var off = end + margin;
        if k == 5u {
            n = cam.forward;
            off = margin;
        } else if k < 4u {
            var ends = array<vec2<u32>, 4>(vec2<u32>(0u, 1u), vec2<u32>(1u, 3u), vec2<u32>(3u, 2u), vec2<u32>(2u, 0u));
            let e = ends[k];
            n = cross(c[e.x], c[e.y]);
            let len = length(n);
            if len < 1e-9 {
                continue;
            }
            n = n * (select(1.0, -1.0, dot(n, centre) < 0.0) / len);
            off = margin;
        }
        // n . (rel + t d) + off >= 0
        let a = dot(n, rel) + off;
        let b = dot(n, d);
        if abs(b) < 1e-9 {
            if a < 0.0 {
                return 0.0;
            }
            continue;
        }
        let t = -a / b;
        if b > 0.0 {
            t0 = max(t0, t);
        } else {
            t1 = min(t1, t);
        }
    }
    return select(0.0, 1.0, t0 <= t1);
}

struct RfRainView {
    near: f32,
    depth: f32,
    width: f32,
    across: f32,
    top: f32,
    density: f32,
    far_density: f32,
}

// The part of the whole box (near, depth, far density, width, top)
// nearer than start + band that the view sees: its pyramid from the
// camera to there, bounded in the box's axes, widened upwind by the drift
// of the slowest drop as it falls from the top, raised by a streak and a
// step and widened by the drift over them
// (the whole part where the view is not known or looks back or down).
fn rf_rain_view(start: f32, band: f32, near: f32, whole: f32, far_d: f32, width: f32, top: f32, min_diameter: f32, cam: Camera) -> RfRainView {
    let end = near + clamp(start + band - near, 0.1, whole);
    let far = 1.0 + (far_d - 1.0) * (end - near) / whole;
    var out = RfRainView(near, end - near, max(width, 0.0), 0.0, top, 1.0, far);
    var lo = vec3<f32>(0.0);
    var hi = vec3<f32>(0.0);
    var seen = start < 1e4;
    for (var k = 0u; k < 4u; k = k + 1u) {
        let ndc = vec2<f32>(select(-1.0, 1.0, (k & 1u) != 0u), select(-1.0, 1.0, (k & 2u) != 0u));
        let a = fx.inverse_view_proj * vec4<f32>(ndc, 0.0, 1.0);
        let b = fx.inverse_view_proj * vec4<f32>(ndc, 1.0, 1.0);
        let c = b.xyz / b.w - a.xyz / a.w;
        let along = dot(c, cam.forward);
        seen = seen && along > 1e-4;
        let q = c * (max(end, 0.0) / max(along, 1e-4));
        let e = vec3<f32>(dot(q, cam.right), q.y, 0.0);
        lo = min(lo, e);
        hi = max(hi, e);
    }
    if !seen {
        return out;
    }
    let drift = vec3<f32>(fx.wind.x - cam.velocity.x, 0.0, fx.wind.y - cam.velocity.z);
    let dx = dot(drift, cam.right);
    let dz = dot(drift, cam.forward);
    // above: a streak's length and a step's fall, and a little more; on
    // the sides, the drift over them (the streaks are as wide as a drop)
    let span = max(cam.exposure, 0.0) + max(fx.time.y, 0.0);
    let margin = 0.1 + (rf_terminal_velocity(8.0) + sqrt(dx * dx + dz * dz)) * span;
    let side = 0.1 + sqrt(dx * dx + dz * dz) * span;
    let view_top = min(cam.position.y + hi.y + margin, top);
    // a drop seen at height y was born at the top (top - y) / v ago, the
    // drift carrying it since: the box reaches upwind that far
    let age = max(view_top - (cam.position.y + lo.y - margin), 0.0) / max(rf_terminal_velocity(max(min_diameter, 0.05)), 0.05);
    let ax = -dx * age;
    let az = -dz * age;
    let hw = 0.5 * max(width, 0.0);
    let lo_x = max(lo.x + min(ax, 0.0) - side, -hw);
    let hi_x = min(hi.x + max(ax, 0.0) + side, hw);
    let n = max(min(az, 0.0) - side, near);
    let f = min(end + max(az, 0.0), near + whole);
    if hi_x <= lo_x || f <= n {
        return out;
    }
    let dn = 1.0 + (far_d - 1.0) * clamp((n - near) / whole, 0.0, 1.0);
    let df = 1.0 + (far_d - 1.0) * clamp((f - near) / whole, 0.0, 1.0);
    return RfRainView(n, f - n, hi_x - lo_x, 0.5 * (lo_x + hi_x), view_top, dn, df / dn);
}
"#,
    },
    Helper {
        name: "rf_drop_radiance",
        deps: &[],
        code: r#"// Radiance of a drop (Garg & Nayar): it refracts a ~165 degree view of
// its surroundings and passes ~94 % of it: 0.94 x (sky light + the
// irradiance of the lamps and headlights at the drop / pi).
// The loop runs to the contract's 12 lights with a guard: one bounded by
// the frame's light count costs some software rasterisers a shader compile
// per draw where it runs per fragment (a rain layer).
fn rf_drop_radiance(p: vec3<f32>) -> vec3<f32> {
    var e = vec3<f32>(0.0);
    let n = u32(fx.wind.z);
    for (var i = 0u; i < 12u; i = i + 1u) {
        let lp = fx.lights_pos[i];
        let to = lp.xyz - p;
        let d2 = max(dot(to, to), 0.04);
        if i < n && d2 < lp.w * lp.w {
            let lc = fx.lights_color[i];
            let l = to * inverseSqrt(d2);
            let x = d2 / (lp.w * lp.w);
            var spot = 1.0;
            if lc.w > -1.5 {
                spot = smoothstep(lc.w, mix(lc.w, 1.0, 0.3), dot(-l, fx.lights_dir[i].xyz));
            }
            e = e + lc.rgb * ((1.0 - x * x) * (1.0 - x * x) * spot / d2);
        }
    }
    return 0.94 * (fx.ambient.rgb + e / 3.14159265);
}
"#,
    },
    Helper {
        name: "rf_splash_fraction",
        deps: &[],
        // written by `splash_fraction` from the physics' table
        code: "",
    },
    Helper {
        name: "rf_spray_water",
        deps: &[],
        code: r#"struct RfSprayWater {
    available: f32,
    mist: f32,
    tread_pickup: f32,
    waves: f32,
}

// Water a tyre can throw (Flintsch et al.): M_w = v b WFD rho_w, kg/s,
// spent on capillary adhesion (the first `capillary` mm), tread pickup (up
// to `tread` mm), then bow and side waves; thrown from the onset speed on,
// all of it from the full speed.
fn rf_spray_water(v: f32, b: f32, depth_mm: f32, capillary: f32, tread: f32, onset_kmh: f32, full_kmh: f32) -> RfSprayWater {
    let speed = max(v, 0.0);
    let per_mm = speed * max(b, 0.0) * 1e-3 * 1000.0;
    let d = max(depth_mm, 0.0);
    let kmh = speed * 3.6;
    var thrown = select(0.0, 1.0, kmh >= full_kmh);
    if full_kmh > onset_kmh {
        thrown = smoothstep(onset_kmh, full_kmh, kmh);
    }
    thrown = select(0.0, thrown, kmh > onset_kmh);
    let c = min(d, max(capillary, 0.0));
    let t = min(d, max(tread, c)) - c;
    let w = d - c - t;
    return RfSprayWater(per_mm * d, per_mm * c * thrown, per_mm * t * thrown, per_mm * w * thrown);
}
"#,
    },
    Helper {
        name: "rf_glow",
        deps: &[],
        code: r#"struct RfGlow {
    radius: f32,
    radiance: vec3<f32>,
}

// Glow of a point light in rain (after Sun et al. 2005): over the optical
// thickness T = beta d to the camera a share T exp(-T) of the light reaching
// it is scattered once into a halo, whose angular radius grows with T.
// Returns the halo's radius at the light and its mean radiance.
fn rf_glow(p: vec3<f32>, intensity: vec3<f32>, axis: vec3<f32>, cone: f32, beta: f32, spread: f32, eye: vec3<f32>) -> RfGlow {
    let to_eye = eye - p;
    let d = max(length(to_eye), 0.5);
    let t = max(beta, 0.0) * d;
    // a spot seen from outside its cone still lights the rain in its beam
    var facing = 1.0;
    if cone > -1.5 && dot(axis, axis) > 1e-6 {
        facing = mix(0.05, 1.0, smoothstep(cone, mix(cone, 1.0, 0.3), dot(normalize(axis), to_eye / d)));
    }
    let theta = min(max(spread, 0.0) * (0.02 + 0.6 * sqrt(t)), 0.6);
    let solid = 3.14159265 * theta * theta;
    let scattered = max(intensity, vec3<f32>(0.0)) * facing / (d * d) * t * exp(-t);
    var radiance = vec3<f32>(0.0);
    if solid > 1e-8 {
        radiance = scattered / solid;
    }
    return RfGlow(d * tan(theta), radiance);
}
"#,
    },
];

/// The effect and rain helpers.
pub fn helpers() -> &'static [Helper] {
    static ALL: OnceLock<Vec<Helper>> = OnceLock::new();
    ALL.get_or_init(|| {
        let mut v = vec![
            Helper {
                name: "rf_terminal_velocity",
                deps: &[],
                code: terminal_velocity(),
            },
            Helper {
                name: "rf_rain",
                deps: &["rf_terminal_velocity"],
                code: rain_functions(),
            },
        ];
        v.extend(EFFECT.iter().chain(LENS).map(|h| Helper {
            name: h.name,
            deps: h.deps,
            code: match h.name {
                "rf_splash_fraction" => splash_fraction(),
                "rf_lens_impacts" => lens_impacts(),
                _ => h.code,
            },
        }));
        v
    })
}
