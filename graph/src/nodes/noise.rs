//! Procedural noise in world or surface coordinates.
//!
//! Each node's definition (ports, defaults, ranges, docs) in [`definitions`],
//! what it computes on the CPU in [`eval`], keyed by kind; its WGSL is in
//! `codegen/src/nodes/noise.rs`.

use super::build::*;

pub(super) fn definitions() -> Vec<NodeDef> {
    vec![
        node("noise.value", "Value noise", Noise, "Smoothly interpolated random values on a lattice, in [0, 1].")
            .i("uv", V2, vec2(0.0, 0.0), "Coordinates.")
            .r("scale", F, f(1.0), (0.0, 100.0), "Lattice cells per unit.")
            .o("value", OF, "Noise in [0, 1].")
            .seed().rule(UV_SCALE).0,
        node("noise.gradient", "Gradient noise", Noise, "Perlin-style gradient noise, remapped to [0, 1].")
            .i("uv", V2, vec2(0.0, 0.0), "Coordinates.")
            .r("scale", F, f(1.0), (0.0, 100.0), "Lattice cells per unit.")
            .o("value", OF, "Noise in [0, 1].")
            .seed().rule(UV_SCALE).0,
        node("noise.fbm", "fBm", Noise, "Fractal Brownian motion: octaves of gradient (or value) noise summed with falling amplitude, in [0, 1].")
            .i("uv", V2, vec2(0.0, 0.0), "Coordinates.")
            .r("scale", F, f(1.0), (0.0, 100.0), "Cells per unit of the first octave.")
            .r("lacunarity", F, f(2.0), (1.0, 4.0), "Frequency factor between octaves.")
            .r("gain", F, f(0.5), (0.0, 1.0), "Amplitude factor between octaves.")
            .o("value", OF, "Noise in [0, 1].")
            .seed()
            .s("octaves", SettingKind::Int { min: 1, max: 12 }, Setting::Int(5), "Number of octaves.")
            .s("basis", SettingKind::Choice(&["gradient", "value"]), Setting::Text("gradient".into()), "Noise summed per octave.")
            .rule(UV_SCALE).0,
        node("noise.cellular", "Cellular noise", Noise, "Worley noise: distance to the nearest of one random point per cell.")
            .i("uv", V2, vec2(0.0, 0.0), "Coordinates.")
            .r("scale", F, f(1.0), (0.0, 100.0), "Cells per unit.")
            .r("jitter", F, f(1.0), (0.0, 1.0), "How far points wander from cell centres.")
            .o("distance", OF, "Distance to the nearest point, in cells (about 0 to 1).")
            .o("cell", OF, "A random value in [0, 1] per nearest cell.")
            .seed().rule(UV_SCALE).0,
    ]
}

/// What each kind of this file computes.
pub(super) fn eval(kind: &str) -> Option<EvalFn> {
    let e: EvalFn = match kind {
        "noise.value" => |a| {
            let (uv, s) = (a.v2(0), a.f(1));
            vec![f(value_noise([uv[0] * s, uv[1] * s], a.seed()))]
        },
        "noise.gradient" => |a| {
            let (uv, s) = (a.v2(0), a.f(1));
            vec![f(gradient_noise([uv[0] * s, uv[1] * s], a.seed()))]
        },
        "noise.fbm" => |a| {
            let (uv, s) = (a.v2(0), a.f(1));
            let basis: fn([f32; 2], u32) -> f32 = if a.text_setting("basis") == "value" {
                value_noise
            } else {
                gradient_noise
            };
            let p = [uv[0] * s, uv[1] * s];
            vec![f(fbm(
                p,
                a.int_setting("octaves"),
                a.f(2),
                a.f(3),
                a.seed(),
                basis,
            ))]
        },
        "noise.cellular" => |a| {
            let (uv, s) = (a.v2(0), a.f(1));
            let (d, cell) = cellular([uv[0] * s, uv[1] * s], a.f(2), a.seed());
            vec![f(d), f(cell)]
        },
        _ => return None,
    };
    Some(e)
}

pub fn value_noise(p: [f32; 2], seed: u32) -> f32 {
    let i = floor_cell(p);
    let fr = [fract(p[0]), fract(p[1])];
    let u = [
        fr[0] * fr[0] * (3.0 - 2.0 * fr[0]),
        fr[1] * fr[1] * (3.0 - 2.0 * fr[1]),
    ];
    let a = rand_cell(i, seed);
    let b = rand_cell(add_cell(i, 1, 0), seed);
    let c = rand_cell(add_cell(i, 0, 1), seed);
    let d = rand_cell(add_cell(i, 1, 1), seed);
    mix(mix(a, b, u[0]), mix(c, d, u[0]), u[1])
}

// the digits of the WGSL helper's constant, not the library's TAU
#[allow(clippy::approx_constant)]
fn cell_gradient(cell: [i32; 2], seed: u32) -> [f32; 2] {
    let a = (hash_cell(cell, seed) >> 8) as f32 * k(6.2831853 / 16777216.0);
    [a.cos(), a.sin()]
}

#[allow(clippy::approx_constant)]
pub fn gradient_noise(p: [f32; 2], seed: u32) -> f32 {
    let i = floor_cell(p);
    let fr = [fract(p[0]), fract(p[1])];
    let fade = |f: f32| f * f * f * (f * (f * 6.0 - 15.0) + 10.0);
    let u = [fade(fr[0]), fade(fr[1])];
    let a = dot(&cell_gradient(i, seed), &fr);
    let b = dot(
        &cell_gradient(add_cell(i, 1, 0), seed),
        &[fr[0] - 1.0, fr[1]],
    );
    let c = dot(
        &cell_gradient(add_cell(i, 0, 1), seed),
        &[fr[0], fr[1] - 1.0],
    );
    let d = dot(
        &cell_gradient(add_cell(i, 1, 1), seed),
        &[fr[0] - 1.0, fr[1] - 1.0],
    );
    clamp(
        0.5 + k(0.70710678) * mix(mix(a, b, u[0]), mix(c, d, u[0]), u[1]),
        0.0,
        1.0,
    )
}

pub fn fbm(
    p: [f32; 2],
    octaves: i64,
    lacunarity: f32,
    gain: f32,
    seed: u32,
    noise: fn([f32; 2], u32) -> f32,
) -> f32 {
    let (mut sum, mut amplitude, mut norm) = (0.0f32, 1.0f32, 0.0f32);
    let mut q = p;
    for o in 0..octaves.max(0) {
        sum += amplitude * noise(q, seed.wrapping_add((o as u32).wrapping_mul(1013)));
        norm += amplitude;
        amplitude *= gain;
        q = [q[0] * lacunarity, q[1] * lacunarity];
    }
    sum / norm.max(k(1e-6))
}

/// Worley noise: (distance to the nearest feature point, its cell's random value).
pub fn cellular(p: [f32; 2], jitter: f32, seed: u32) -> (f32, f32) {
    let i = floor_cell(p);
    let fr = [fract(p[0]), fract(p[1])];
    let mut best = 8.0f32;
    let mut id = 0.0f32;
    for y in -1..=1 {
        for x in -1..=1 {
            let h = hash_cell(add_cell(i, x, y), seed);
            let o = [
                (h & 0xffff) as f32 * k(1.0 / 65535.0),
                (h >> 16) as f32 * k(1.0 / 65535.0),
            ];
            let d = length(&[
                x as f32 + 0.5 + jitter * (o[0] - 0.5) - fr[0],
                y as f32 + 0.5 + jitter * (o[1] - 0.5) - fr[1],
            ]);
            if d < best {
                best = d;
                id = (hash_u32(h) >> 8) as f32 * k(1.0 / 16777215.0);
            }
        }
    }
    (best, id)
}
