//! The reference evaluator: what every node kind computes, on the CPU, in
//! f32, written to follow the WGSL the code generator emits for it (the same
//! formulas, the same order of operations, the same hashes).
//!
//! Each node definition in [`crate::library`] names its evaluation function
//! next to its ports and rules. The evaluator is the specification the GPU
//! code is tested against (a differential test runs every kind's generated
//! WGSL over random inputs and compares), and what previews and bakes can
//! fall back on where there is no GPU.
//!
//! Screen-space derivatives (`dpdx`, `dpdy`, `fwidth`) are those of a 2x2
//! pixel quad, as a GPU computes them: [`evaluate_quad`] evaluates a whole
//! graph at the four pixels of a quad and gives every node the fine
//! differences of its inputs.

use crate::analysis::Analysis;
use crate::document::{Graph, Node, NodeId};
use crate::library::{Library, NodeDef, PortType};
use crate::types::{Value, ValueType};
use std::collections::{BTreeMap, HashMap};

/// What the runtime's vertex stage and frame give a material at one point
/// (the contract's `MaterialInput`).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Surface {
    pub world_position: [f32; 3],
    pub uv: [f32; 2],
    pub normal: [f32; 3],
    pub view_dir: [f32; 3],
    pub time: f32,
    pub rain_rate: f32,
    pub wetness: f32,
    pub water_level: f32,
    pub wind: [f32; 2],
    /// The bake's seed (field graphs: `FieldInput.seed`).
    pub seed: u32,
    /// What an effect's contexts read (particle, camera, step); zero in
    /// materials.
    pub effect: EffectPoint,
}

/// The particle, camera and simulation step an effect context sees (the
/// effect contract's `Particle` and `EffectFrame`).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct EffectPoint {
    pub position: [f32; 3],
    pub velocity: [f32; 3],
    pub age: f32,
    pub lifetime: f32,
    pub size: f32,
    pub color: [f32; 3],
    pub custom: [f32; 4],
    /// Birth number of the particle.
    pub id: u32,
    /// Number of the simulation step.
    pub step: u32,
    /// Seconds per step.
    pub dt: f32,
    pub camera_position: [f32; 3],
    pub camera_forward: [f32; 3],
    pub camera_right: [f32; 3],
    pub camera_velocity: [f32; 3],
    pub exposure: f32,
    /// Mean sky light around the particle (radiance, linear RGB).
    pub ambient: [f32; 3],
    /// The event the particle was born from: position, velocity, size,
    /// custom, and whether there was one.
    pub event_position: [f32; 3],
    pub event_velocity: [f32; 3],
    pub event_size: f32,
    pub event_custom: [f32; 4],
    pub from_event: bool,
    /// The emitter's source (the contract's `Source`, field by field:
    /// position, velocity, direction, outward, water, light).
    pub source: [[f32; 4]; 6],
    /// Extinction of the air, 1/m.
    pub extinction: f32,
}

/// Textures a graph samples, by binding name.
pub trait Textures {
    /// The filtered colour at `uv` (repeating, linear), as the runtime's
    /// sampler gives it.
    fn sample(&self, name: &str, uv: [f32; 2]) -> [f32; 4];
}

/// No textures: every sample is transparent black.
pub struct NoTextures;

impl Textures for NoTextures {
    fn sample(&self, _: &str, _: [f32; 2]) -> [f32; 4] {
        [0.0; 4]
    }
}

/// A texture held as RGBA texels, sampled like the runtime's sampler
/// (repeat addressing, bilinear filtering, texel centres at half-integers).
#[derive(Debug, Clone, PartialEq)]
pub struct Texels {
    pub width: u32,
    pub height: u32,
    /// Row-major, `width * height` texels.
    pub data: Vec<[f32; 4]>,
}

impl Texels {
    pub fn sample(&self, uv: [f32; 2]) -> [f32; 4] {
        if self.width == 0
            || self.height == 0
            || self.data.len() < (self.width * self.height) as usize
        {
            return [0.0; 4]; // no texels: transparent black, as an unbound texture
        }
        let (w, h) = (self.width as i64, self.height as i64);
        let x = uv[0] * self.width as f32 - 0.5;
        let y = uv[1] * self.height as f32 - 0.5;
        let (x0, y0) = (x.floor(), y.floor());
        let (fx, fy) = (x - x0, y - y0);
        let texel = |i: i64, j: i64| {
            let (i, j) = (i.rem_euclid(w), j.rem_euclid(h));
            self.data[(j * w + i) as usize]
        };
        let (i, j) = (x0 as i64, y0 as i64);
        let (a, b, c, d) = (
            texel(i, j),
            texel(i + 1, j),
            texel(i, j + 1),
            texel(i + 1, j + 1),
        );
        let mut out = [0.0; 4];
        for k in 0..4 {
            let top = a[k] * (1.0 - fx) + b[k] * fx;
            let bottom = c[k] * (1.0 - fx) + d[k] * fx;
            out[k] = top * (1.0 - fy) + bottom * fy;
        }
        out
    }
}

impl Textures for BTreeMap<String, Texels> {
    fn sample(&self, name: &str, uv: [f32; 2]) -> [f32; 4] {
        self.get(name).map(|t| t.sample(uv)).unwrap_or([0.0; 4])
    }
}

/// The arguments of one node evaluation.
pub struct Args<'a> {
    pub def: &'a NodeDef,
    pub node: &'a Node,
    /// The node's resolved generic type.
    pub t: ValueType,
    /// Input values in definition order, converted to their port types.
    pub inputs: &'a [Value],
    /// Screen-space derivatives of each input along x and y.
    pub ddx: &'a [Value],
    pub ddy: &'a [Value],
    pub surface: &'a Surface,
    /// Values of the graph's exposed parameters.
    pub parameters: &'a dyn Fn(&str) -> Option<Value>,
    pub textures: &'a dyn Textures,
}

/// A node kind's evaluation: one value per output port, in definition order.
pub type EvalFn = fn(&Args) -> Vec<Value>;

impl Args<'_> {
    /// Input `i` as components.
    pub fn c(&self, i: usize) -> &[f32] {
        self.inputs[i].components()
    }
    /// Input `i` as a scalar.
    pub fn f(&self, i: usize) -> f32 {
        self.inputs[i].components()[0]
    }
    pub fn v2(&self, i: usize) -> [f32; 2] {
        let c = self.c(i);
        [c[0], c[1]]
    }
    pub fn v3(&self, i: usize) -> [f32; 3] {
        let c = self.c(i);
        [c[0], c[1], c[2]]
    }
    pub fn int_setting(&self, name: &str) -> i64 {
        self.def.int_setting(self.node, name)
    }
    pub fn text_setting(&self, name: &str) -> String {
        self.def.text_setting(self.node, name)
    }
    pub fn seed(&self) -> u32 {
        self.int_setting("seed") as u32
    }

    /// Applies `f` per component to inputs `ins` (all of the node's type `t`).
    pub fn map(&self, ins: &[usize], f: impl Fn(&[f32]) -> f32) -> Value {
        let n = self.t.components();
        let mut out = [0.0f32; 4];
        let mut xs = [0.0f32; 8];
        for (k, o) in out.iter_mut().enumerate().take(n) {
            for (j, &i) in ins.iter().enumerate() {
                let c = self.c(i);
                xs[j] = if c.len() == 1 { c[0] } else { c[k] };
            }
            *o = f(&xs[..ins.len()]);
        }
        from_components(self.t, &out[..n])
    }
}

/// A value of type `ty` from its components.
pub fn from_components(ty: ValueType, c: &[f32]) -> Value {
    match ty {
        ValueType::F32 => Value::F32(c[0]),
        ValueType::Vec2 => Value::Vec2([c[0], c[1]]),
        ValueType::Vec3 => Value::Vec3([c[0], c[1], c[2]]),
        ValueType::Vec4 => Value::Vec4([c[0], c[1], c[2], c[3]]),
    }
}

pub fn f(x: f32) -> Value {
    Value::F32(x)
}
pub fn v2(c: [f32; 2]) -> Value {
    Value::Vec2(c)
}
pub fn v3(c: [f32; 3]) -> Value {
    Value::Vec3(c)
}

// ---------------------------------------------------------------------------
// WGSL built-ins, in f32, as the specification defines them.

pub fn saturate(x: f32) -> f32 {
    x.clamp(0.0, 1.0)
}
pub fn mix(a: f32, b: f32, t: f32) -> f32 {
    a * (1.0 - t) + b * t
}
pub fn clamp(x: f32, lo: f32, hi: f32) -> f32 {
    x.max(lo).min(hi)
}
pub fn smoothstep(lo: f32, hi: f32, x: f32) -> f32 {
    let t = clamp((x - lo) / (hi - lo), 0.0, 1.0);
    t * t * (3.0 - 2.0 * t)
}
pub fn step(edge: f32, x: f32) -> f32 {
    if x >= edge { 1.0 } else { 0.0 }
}
pub fn fract(x: f32) -> f32 {
    x - x.floor()
}
pub fn sign(x: f32) -> f32 {
    if x > 0.0 {
        1.0
    } else if x < 0.0 {
        -1.0
    } else {
        0.0
    }
}
/// WGSL's `pow`, defined as exp2(y log2(x)): indeterminate (NaN here) for
/// x < 0, and for x = 0 with y <= 0.
pub fn pow(x: f32, y: f32) -> f32 {
    if x < 0.0 || (x == 0.0 && y <= 0.0) {
        f32::NAN
    } else {
        x.powf(y)
    }
}
pub fn dot(a: &[f32], b: &[f32]) -> f32 {
    a.iter().zip(b).fold(0.0, |s, (x, y)| s + x * y)
}
pub fn length(a: &[f32]) -> f32 {
    dot(a, a).sqrt()
}
pub fn normalize3(v: [f32; 3]) -> [f32; 3] {
    let l = length(&v);
    [v[0] / l, v[1] / l, v[2] / l]
}
/// A constant of the WGSL helpers: an abstract-float expression, evaluated in
/// f64 and converted to f32 where it meets an f32 (as WGSL does).
fn k(x: f64) -> f32 {
    x as f32
}

// ---------------------------------------------------------------------------
// The helper functions of the code generator (`codegen/src/helpers.rs`).

pub fn hash_u32(x: u32) -> u32 {
    let s = x.wrapping_mul(747796405).wrapping_add(2891336453);
    let w = ((s >> ((s >> 28) + 4)) ^ s).wrapping_mul(277803737);
    (w >> 22) ^ w
}

pub fn hash_cell(cell: [i32; 2], seed: u32) -> u32 {
    hash_u32(cell[0] as u32 ^ hash_u32(cell[1] as u32 ^ hash_u32(seed)))
}

fn rand_cell(cell: [i32; 2], seed: u32) -> f32 {
    (hash_cell(cell, seed) >> 8) as f32 * k(1.0 / 16777215.0)
}

/// WGSL's `i32(x)` of an f32: rounds toward zero and clamps to the i32
/// values an f32 can hold, [-2^31, 2^31 - 128].
pub fn to_i32(x: f32) -> i32 {
    x.clamp(-2_147_483_648.0, 2_147_483_520.0) as i32
}

fn floor_cell(p: [f32; 2]) -> [i32; 2] {
    [to_i32(p[0].floor()), to_i32(p[1].floor())]
}

fn add_cell(c: [i32; 2], x: i32, y: i32) -> [i32; 2] {
    [c[0].wrapping_add(x), c[1].wrapping_add(y)]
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

fn lane_markings(a: &Args) -> Vec<Value> {
    let uv = a.v2(0);
    let (road_width, line_width, edge_inset, dash_length, gap_length) =
        (a.f(1), a.f(2), a.f(3), a.f(4), a.f(5));
    let fwidth =
        |i: usize, c: usize| a.ddx[i].components()[c].abs() + a.ddy[i].components()[c].abs();
    let x = uv[0];
    let hw = 0.5 * line_width;
    let aa = fwidth(0, 0).max(k(1e-4));
    let left = 1.0 - smoothstep(hw - aa, hw + aa, (x - edge_inset - hw).abs());
    let right = 1.0 - smoothstep(hw - aa, hw + aa, (x - (road_width - edge_inset - hw)).abs());
    let centre = 1.0 - smoothstep(hw - aa, hw + aa, (x - 0.5 * road_width).abs());
    let period = (dash_length + gap_length).max(k(1e-3));
    let s = fract(uv[1] / period) * period;
    let av = fwidth(0, 1).max(k(1e-4));
    let dash = smoothstep(0.0, av, s) * (1.0 - smoothstep(dash_length - av, dash_length + av, s));
    vec![f(left.max(right).max(centre * dash))]
}

fn rut_profile(a: &Args) -> Vec<Value> {
    let uv = a.v2(0);
    let (road_width, track_width, rut_width, depth) = (a.f(1), a.f(2), a.f(3), a.f(4));
    let lane = (0.5 * road_width).max(k(1e-3));
    let lx = uv[0] - lane * (uv[0] / lane).floor();
    let c = 0.5 * lane;
    let hw = (0.5 * rut_width).max(k(1e-3));
    let d1 = (lx - (c - 0.5 * track_width)) / hw;
    let d2 = (lx - (c + 0.5 * track_width)) / hw;
    let r1 = (1.0 - d1 * d1).max(0.0);
    let r2 = (1.0 - d2 * d2).max(0.0);
    vec![f(-depth * (r1 * r1).max(r2 * r2))]
}

/// Unit vector, or +z for a zero vector.
pub fn safe_normalize(v: [f32; 3]) -> [f32; 3] {
    let l = length(&v);
    if l > k(1e-12) {
        let m = l.max(k(1e-12));
        [v[0] / m, v[1] / m, v[2] / m]
    } else {
        [0.0, 0.0, 1.0]
    }
}

fn height_to_normal(a: &Args) -> Vec<Value> {
    let strength = a.f(2);
    let dhdx = a.ddx[0].components()[0];
    let dhdy = a.ddy[0].components()[0];
    let duvdx = a.ddx[1].components();
    let duvdy = a.ddy[1].components();
    let det = duvdx[0] * duvdy[1] - duvdx[1] * duvdy[0];
    let ok = det.abs() > k(1e-20);
    let d = if ok { det } else { 1.0 };
    let g = [
        (dhdx * duvdy[1] - dhdy * duvdx[1]) / d,
        (duvdx[0] * dhdy - duvdy[0] * dhdx) / d,
    ];
    let grad = if ok { g } else { [0.0, 0.0] };
    vec![v3(normalize3([
        -strength * grad[0],
        -strength * grad[1],
        1.0,
    ]))]
}

fn blend_udn(a: &Args) -> Vec<Value> {
    let (b, d) = (a.v3(0), a.v3(1));
    vec![v3(safe_normalize([b[0] + d[0], b[1] + d[1], b[2]]))]
}

fn normal_strength(a: &Args) -> Vec<Value> {
    let (n, s) = (a.v3(0), a.f(1));
    vec![v3(safe_normalize([n[0] * s, n[1] * s, n[2]]))]
}

fn scale3(c: [f32; 3], s: f32) -> [f32; 3] {
    [c[0] * s, c[1] * s, c[2] * s]
}

fn wet_darken_gloss(a: &Args) -> Vec<Value> {
    let (albedo, roughness, wetness) = (a.v3(0), a.f(1), a.f(2));
    let w = saturate(wetness);
    let smoothness = ((1.0 - roughness) * mix(1.0, 2.5, w)).min(1.0);
    vec![v3(scale3(albedo, mix(1.0, 0.3, w))), f(1.0 - smoothness)]
}

fn wet_porous(a: &Args) -> Vec<Value> {
    let (albedo, roughness, metallic, wetness) = (a.v3(0), a.f(1), a.f(2), a.f(3));
    let w = saturate(wetness);
    let gloss = 1.0 - roughness;
    let porosity = saturate(((1.0 - gloss) - 0.5) / 0.4);
    let factor = mix(1.0, 0.2, (1.0 - metallic) * porosity);
    let wet_gloss = mix(1.0, gloss, mix(1.0, factor, 0.5 * w));
    vec![v3(scale3(albedo, mix(1.0, factor, w))), f(1.0 - wet_gloss)]
}

fn puddle_mask(a: &Args) -> Vec<Value> {
    let (puddle_map, height, water_level, height_weight, softness) =
        (a.f(0), a.f(1), a.f(2), a.f(3), a.f(4));
    let ground = mix(
        1.0 - puddle_map,
        saturate(1.0 + height),
        saturate(height_weight),
    );
    let depth = (water_level - ground).max(0.0);
    vec![f(saturate(depth / softness.max(k(1e-4)))), f(depth)]
}

fn puddle_surface(a: &Args) -> Vec<Value> {
    let (albedo, roughness, normal, puddle, water_normal, water_roughness) =
        (a.v3(0), a.f(1), a.v3(2), a.f(3), a.v3(4), a.f(5));
    let p = saturate(puddle);
    let m = |x: [f32; 3], y: [f32; 3]| [mix(x[0], y[0], p), mix(x[1], y[1], p), mix(x[2], y[2], p)];
    vec![
        v3(m(albedo, scale3(albedo, 0.8))),
        f(mix(roughness, water_roughness, p)),
        v3(safe_normalize(m(normal, water_normal))),
    ]
}

/// A height (mm) and world slope added to a road tangent-space normal.
fn water_add(normal: [f32; 3], height: f32, slope: [f32; 2]) -> Vec<Value> {
    vec![
        f(height),
        v3(safe_normalize([
            normal[0] - slope[0],
            normal[1] + slope[1],
            normal[2],
        ])),
    ]
}

/// `water.ambient`: the four swells of `rf_water_ambient`.
/// A field generator of three scalar outputs: its warped texture
/// coordinates (input 0 the warp), its other inputs as scalars, and its
/// seed under the bake's.
fn generator(a: &Args, pattern: impl Fn([f32; 2], &[f32], u32) -> [f32; 3]) -> Vec<Value> {
    let (w, uv) = (a.v2(0), a.surface.uv);
    let seed = crate::field::field_seed(a.surface.seed, a.seed());
    let x: Vec<f32> = (1..a.inputs.len()).map(|i| a.f(i)).collect();
    let out = pattern([uv[0] + w[0], uv[1] + w[1]], &x, seed);
    out.iter().map(|&v| f(v)).collect()
}

fn water_ambient(a: &Args) -> Vec<Value> {
    let (normal, strength, scale, speed) = (a.v3(0), a.f(1), a.f(2), a.f(3));
    let p = a.surface.world_position;
    let wind = length(&a.surface.wind);
    let gust = k(0.6) + k(0.1) * wind.min(k(10.0));
    let drift = (k(0.3) + k(0.15) * wind) * speed;
    let s = scale.max(k(1e-3));
    let dirs = [[0.96f32, 0.28], [-0.37, 0.93], [0.6, -0.8], [-0.9, -0.43]];
    let ks = [7.0f32, 11.0, 17.0, 23.0];
    let (mut height, mut slope) = (0.0f32, [0.0f32; 2]);
    for i in 0..4 {
        let d = dirs[i];
        let kk = ks[i] / s;
        let grow = (p[0] * d[0] + p[2] * d[1]) * kk
            + a.surface.time * drift * (k(9.81) * ks[i]).sqrt() * k(0.35)
            + i as f32 * k(1.7);
        let phase = grow - k(6.2831855) * (grow * k(0.15915494) + k(0.5)).floor();
        let steep = strength * gust * k(0.03) / (k(1.0) + k(0.3) * i as f32);
        slope[0] += d[0] * phase.cos() * steep;
        slope[1] += d[1] * phase.cos() * steep;
        height += phase.sin() * steep / kk * k(1000.0);
    }
    water_add(normal, height, slope)
}

fn fresnel_schlick(a: &Args) -> Vec<Value> {
    let (f0, n, v) = (a.f(0), a.v3(1), a.v3(2));
    let c = saturate(dot(&n, &v));
    vec![f(f0 + (1.0 - f0) * (1.0 - c).powf(5.0))]
}

/// Four random numbers in [0, 1) for a seed, a particle and a salt (the
/// effect helper `rf_random4`).
pub fn random4(seed: u32, id: u32, salt: u32) -> [f32; 4] {
    let mut h = hash_u32(seed ^ hash_u32(id ^ hash_u32(salt)));
    let mut out = [0.0; 4];
    for o in &mut out {
        *o = (h >> 8) as f32 * k(1.0 / 16777216.0);
        h = hash_u32(h);
    }
    out
}

/// Half width of the road, width of a kerb and of a pavement, and their
/// height, m (the runtime's scene).
pub const ROAD_HALF_WIDTH: f32 = 3.5;
pub const KERB_AND_PAVEMENT: f32 = 3.2;
pub const KERB_HEIGHT: f32 = 0.15;

/// Height of the ground at `x` across the road: the road at 0, kerbs and
/// pavements at [`KERB_HEIGHT`], the ground beyond at 0.
pub fn ground_height(x: f32) -> f32 {
    let ax = x.abs();
    if ax > ROAD_HALF_WIDTH && ax < ROAD_HALF_WIDTH + KERB_AND_PAVEMENT {
        KERB_HEIGHT
    } else {
        0.0
    }
}

fn rain_container(a: &Args) -> Vec<Value> {
    let (u, width, depth, near, top, far) = (a.v2(0), a.f(1), a.f(2), a.f(3), a.f(4), a.f(5));
    let p = &a.surface.effect;
    let far = clamp(far, k(0.01), 1.0);
    // density along the view falls linearly from 1 to `far`: sample z by
    // inverting its cumulative distribution
    let z01 = if (1.0 - far).abs() < k(1e-4) {
        u[1]
    } else {
        let b = far - 1.0;
        (-1.0 + (1.0 + 2.0 * b * u[1] * (1.0 + far) * 0.5).max(0.0).sqrt()) / b
    };
    let density = 1.0 + (far - 1.0) * z01;
    let x = (u[0] - 0.5) * width;
    let z = near + z01 * depth;
    let (c, fw, r) = (p.camera_position, p.camera_forward, p.camera_right);
    let position = [
        c[0] + r[0] * x + fw[0] * z,
        top,
        c[2] + r[2] * x + fw[2] * z,
    ];
    vec![
        v3(position),
        f(1.0 / density),
        f(width * depth * (1.0 + far) * 0.5),
    ]
}

fn remap(x: f32, in_min: f32, in_max: f32, out_min: f32, out_max: f32) -> f32 {
    out_min + (x - in_min) / (in_max - in_min) * (out_max - out_min)
}

/// The evaluation of each node kind, keyed by kind id. The library attaches
/// these to the definitions.
pub fn for_kind(kind: &str) -> Option<EvalFn> {
    let e: EvalFn = match kind {
        "input.uv" => |a| vec![v2(a.surface.uv)],
        "field.uv" => |a| vec![v2(a.surface.uv)],
        "field.noise" => |a| {
            let (w, uv) = (a.v2(0), a.surface.uv);
            let seed = crate::field::field_seed(a.surface.seed, a.seed());
            vec![f(crate::field::tiled_fbm(
                [uv[0] + w[0], uv[1] + w[1]],
                crate::field::period(a.f(1)),
                a.int_setting("octaves"),
                a.f(2),
                seed,
                a.text_setting("basis") != "value",
            ))]
        },
        "field.cells" => |a| {
            let (w, uv) = (a.v2(0), a.surface.uv);
            let seed = crate::field::field_seed(a.surface.seed, a.seed());
            let c = crate::field::tiled_cells(
                [uv[0] + w[0], uv[1] + w[1]],
                crate::field::period(a.f(1)),
                a.f(2),
                seed,
            );
            vec![f(c[0]), f(c[1]), f(c[2])]
        },
        "field.gradient" => |a| {
            let (w, uv) = (a.v2(0), a.surface.uv);
            let shape = a.text_setting("shape");
            vec![f(crate::field::gradient(
                [uv[0] + w[0], uv[1] + w[1]],
                &shape,
            ))]
        },
        "field.wheel_paths" => |a| {
            generator(a, |uv, x, seed| {
                crate::field::wheel_paths(uv, x[0], x[1], x[2], x[3], x[4], seed)
            })
        },
        "field.patches" => |a| {
            generator(a, |uv, x, seed| {
                crate::field::patches(uv, x[0], x[1], x[2], x[3], seed)
            })
        },
        "field.bricks" => |a| {
            generator(a, |uv, x, seed| {
                crate::field::bricks(uv, x[0], x[1], x[2], x[3], seed)
            })
        },
        "field.levels" => |a| {
            let (lo, hi, g, olo, ohi) = (a.f(1), a.f(2), a.f(3), a.f(4), a.f(5));
            vec![a.map(&[0], |x| crate::field::levels(x[0], lo, hi, g, olo, ohi))]
        },
        "field.histogram_scan" => |a| {
            let (position, contrast) = (a.f(1), a.f(2));
            vec![a.map(&[0], |x| {
                crate::field::histogram_scan(x[0], position, contrast)
            })]
        },
        "field.curves" => |a| {
            let p = [a.v2(1), a.v2(2), a.v2(3), a.v2(4), a.v2(5)];
            let smooth = a.text_setting("interpolation") == "smooth";
            vec![a.map(&[0], |x| crate::field::curve(x[0], p, smooth))]
        },
        "field.blend" => |a| {
            let (opacity, mode) = (a.f(2), a.text_setting("mode"));
            vec![a.map(&[0, 1], |x| crate::field::blend(x[0], x[1], opacity, &mode))]
        },
        // filters read neighbours, which one point does not have: a blur of
        // one point is the point, its slope flat
        "field.blur"
        | "field.transform"
        | "field.warp"
        | "field.directional_blur"
        | "field.slope_blur"
        | "field.morphology" => |a| vec![a.inputs[0]],
        "field.edge_detect" => |a| vec![a.map(&[0], |_| 0.0)],
        "field.distance" => |a| vec![f(if a.f(0) >= 0.5 { 0.0 } else { 1.0 })],
        "field.normal" => |_| vec![v3([0.0, 0.0, 1.0]), v3([0.5, 0.5, 1.0])],
        crate::library::FIELD_OUTPUT => |a| a.inputs.to_vec(),
        crate::library::FUNCTION_OUTPUT => |a| a.inputs.to_vec(),
        crate::library::REROUTE => |a| a.inputs.to_vec(),
        // evaluated through its function's nodes, inlined (crate::function::inline)
        crate::library::FUNCTION_CALL => |_| Vec::new(),
        "input.world_position" => |a| vec![v3(a.surface.world_position)],
        "input.normal" => |a| vec![v3(a.surface.normal)],
        "input.view_dir" => |a| vec![v3(a.surface.view_dir)],
        "input.time" => |a| vec![f(a.surface.time)],
        "input.weather" => |a| {
            let s = a.surface;
            vec![f(s.rain_rate), f(s.wetness), f(s.water_level), v2(s.wind)]
        },
        "input.parameter" => |a| {
            let name = a.text_setting("name");
            vec![(a.parameters)(&name).unwrap_or(Value::F32(0.0))]
        },
        "const.float" | "const.vec2" | "const.vec3" | "const.color" | "const.vec4" => {
            |a| vec![a.inputs[0]]
        }
        "math.add" => |a| vec![a.map(&[0, 1], |x| x[0] + x[1])],
        "math.sub" => |a| vec![a.map(&[0, 1], |x| x[0] - x[1])],
        "math.mul" => |a| vec![a.map(&[0, 1], |x| x[0] * x[1])],
        "math.div" => |a| vec![a.map(&[0, 1], |x| x[0] / x[1])],
        "math.min" => |a| vec![a.map(&[0, 1], |x| x[0].min(x[1]))],
        "math.max" => |a| vec![a.map(&[0, 1], |x| x[0].max(x[1]))],
        "math.pow" => |a| vec![a.map(&[0, 1], |x| pow(x[0], x[1]))],
        "math.step" => |a| vec![a.map(&[0, 1], |x| step(x[0], x[1]))],
        "math.lerp" => |a| vec![a.map(&[0, 1, 2], |x| mix(x[0], x[1], x[2]))],
        "math.clamp" => |a| vec![a.map(&[0, 1, 2], |x| clamp(x[0], x[1], x[2]))],
        "math.saturate" => |a| vec![a.map(&[0], |x| saturate(x[0]))],
        "math.one_minus" => |a| vec![a.map(&[0], |x| 1.0 - x[0])],
        "math.abs" => |a| vec![a.map(&[0], |x| x[0].abs())],
        "math.negate" => |a| vec![a.map(&[0], |x| -x[0])],
        "math.floor" => |a| vec![a.map(&[0], |x| x[0].floor())],
        "math.fract" => |a| vec![a.map(&[0], |x| fract(x[0]))],
        "math.sqrt" => |a| vec![a.map(&[0], |x| x[0].sqrt())],
        "math.sin" => |a| vec![a.map(&[0], |x| x[0].sin())],
        "math.cos" => |a| vec![a.map(&[0], |x| x[0].cos())],
        "math.smoothstep" => |a| vec![a.map(&[0, 1, 2], |x| smoothstep(x[0], x[1], x[2]))],
        "math.remap" => |a| vec![a.map(&[0, 1, 2, 3, 4], |x| remap(x[0], x[1], x[2], x[3], x[4]))],
        "vector.dot" => |a| vec![f(dot(a.c(0), a.c(1)))],
        "vector.normalize" => |a| {
            if a.t == ValueType::F32 {
                vec![f(sign(a.f(0)))]
            } else {
                let l = length(a.c(0));
                vec![a.map(&[0], |x| x[0] / l)]
            }
        },
        "vector.length" => |a| vec![f(length(a.c(0)))],
        "vector.split" => |a| {
            let c = a.c(0);
            (0..4)
                .map(|i| {
                    f(if c.len() == 1 {
                        c[0]
                    } else {
                        c.get(i).copied().unwrap_or(0.0)
                    })
                })
                .collect()
        },
        "vector.combine" => |a| {
            let c = [a.f(0), a.f(1), a.f(2), a.f(3)];
            vec![v2([c[0], c[1]]), v3([c[0], c[1], c[2]]), Value::Vec4(c)]
        },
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
        "road.lane_markings" => lane_markings,
        "road.rut_profile" => rut_profile,
        "normal.from_height" => height_to_normal,
        "normal.blend_udn" => blend_udn,
        "normal.strength" => normal_strength,
        "texture.sample" => |a| {
            let c = a.textures.sample(&a.text_setting("texture"), a.v2(0));
            vec![Value::Vec4(c), v3([c[0], c[1], c[2]]), f(c[3])]
        },
        "wet.darken_gloss" => wet_darken_gloss,
        "wet.porous" => wet_porous,
        "wet.puddle_mask" => puddle_mask,
        "wet.puddle_surface" => puddle_surface,
        "wet.fresnel_schlick" => fresnel_schlick,
        "water.ambient" => water_ambient,
        // the simulations live on the GPU: on the CPU the water is still
        "water.ripples" | "water.waves" => |a| {
            let mut out = water_add(a.v3(0), 0.0, [0.0, 0.0]);
            // min(1, sqrt(r² + 0)), as the helper
            out.push(f(a.f(1).abs().min(1.0)));
            out
        },
        // the material output: its inputs, as the runtime receives them
        crate::library::MATERIAL_OUTPUT => |a| a.inputs.to_vec(),
        // effect contexts: likewise
        "effect.spawn" | "effect.initialize" | "effect.update" | "effect.output" => {
            |a| a.inputs.to_vec()
        }
        "particle.attributes" => |a| {
            let p = &a.surface.effect;
            vec![
                v3(p.position),
                v3(p.velocity),
                f(p.age),
                f(p.lifetime),
                f(saturate(p.age / p.lifetime.max(k(1e-6)))),
                f(p.size),
                v3(p.color),
                Value::Vec4(p.custom),
                f(p.id as f32),
            ]
        },
        "particle.random" => |a| {
            let p = &a.surface.effect;
            let salt = if a.text_setting("vary") == "step" {
                p.step.wrapping_add(1)
            } else {
                0x9e37_79b9
            };
            let r = random4(a.seed(), p.id, salt);
            vec![f(r[0]), v3([r[1], r[2], r[3]])]
        },
        "effect.delta_time" => |a| vec![f(a.surface.effect.dt)],
        "particle.event" => |a| {
            let p = &a.surface.effect;
            vec![
                v3(p.event_position),
                v3(p.event_velocity),
                f(p.event_size),
                Value::Vec4(p.event_custom),
                f(if p.from_event { 1.0 } else { 0.0 }),
            ]
        },
        "effect.camera" => |a| {
            let p = &a.surface.effect;
            vec![
                v3(p.camera_position),
                v3(p.camera_forward),
                v3(p.camera_right),
                v3(p.camera_velocity),
                f(p.exposure),
            ]
        },
        "effect.collision" => |a| {
            // the road and pavements; the cars are the runtime's
            let p = a.v3(0);
            let h = ground_height(p[0]);
            vec![f(if p[1] <= h { 1.0 } else { 0.0 }), f(h)]
        },
        "force.gravity" => |a| {
            let (v, g, dt) = (a.v3(0), a.f(1), a.surface.effect.dt);
            vec![v3([v[0], v[1] - g * dt, v[2]])]
        },
        "force.drag" => |a| {
            let (v, t, tau, dt) = (a.v3(0), a.v3(1), a.f(2), a.surface.effect.dt);
            let k = 1.0 - (-dt / tau.max(self::k(1e-3))).exp();
            vec![v3([
                v[0] + (t[0] - v[0]) * k,
                v[1] + (t[1] - v[1]) * k,
                v[2] + (t[2] - v[2]) * k,
            ])]
        },
        "rain.terminal_velocity" => |a| vec![f(crate::rain::terminal_velocity(a.f(0)))],
        "rain.drop_diameter" => |a| {
            let flux = a.text_setting("weight") != "number";
            vec![f(crate::rain::drop_diameter(
                a.f(0),
                a.f(1),
                a.f(2),
                a.f(3),
                flux,
            ))]
        },
        "rain.drop_flux" => |a| vec![f(crate::rain::drop_flux(a.f(0), a.f(1), a.f(2)))],
        "rain.drop_density" => |a| vec![f(crate::rain::drop_density(a.f(0), a.f(1), a.f(2)))],
        "rain.container" => rain_container,
        "particle.source" => |a| {
            let [p, v, d, o, w, l] = a.surface.effect.source;
            let xyz = |q: [f32; 4]| v3([q[0], q[1], q[2]]);
            vec![
                xyz(p),
                xyz(v),
                f(v[3]),
                xyz(d),
                xyz(o),
                f(d[3]),
                f(p[3]),
                f(w[0]),
                f(w[1]),
                xyz(l),
                f(l[3]),
                f(o[3]),
            ]
        },
        "rain.splash_fraction" => |a| vec![f(crate::rain::splash_fraction(a.f(0)))],
        "rain.extinction" => |a| vec![f(a.surface.effect.extinction)],
        "spray.water" => |a| {
            crate::rain::spray_water(a.f(0), a.f(1), a.f(2), a.f(3), a.f(4), a.f(5), a.f(6))
                .map(f)
                .to_vec()
        },
        "light.glow" => |a| {
            let (r, l) = crate::rain::glow(
                a.v3(0),
                a.v3(1),
                a.v3(2),
                a.f(3),
                a.f(4),
                a.f(5),
                a.surface.effect.camera_position,
            );
            vec![f(r), v3(l)]
        },
        "rain.drop_radiance" => |a| {
            // the sky light alone: the lamps of a frame are the runtime's
            vec![v3(scale3(a.surface.effect.ambient, 0.94))]
        },
        _ => return None,
    };
    Some(e)
}

// ---------------------------------------------------------------------------
// Whole graphs.

/// Evaluation of a graph that cannot run.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum EvalError {
    #[error("the graph does not type-check; analyse it first")]
    NotAnalysed,
}

/// How screen-space derivatives are taken over a 2x2 quad. WGSL's `dpdx`
/// and `dpdy` may be either; an adapter picks one.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Derivatives {
    /// Per row (x) and per column (y) of the quad.
    Fine,
    /// One difference per quad, from its top row and left column.
    Coarse,
}

/// The value of every output port of every node the output uses, at the
/// four pixels of a 2x2 quad (order: (0,0), (1,0), (0,1), (1,1)).
pub type QuadValues = HashMap<(NodeId, &'static str), [Value; 4]>;

/// Evaluates the nodes the material output uses at the four pixels of a
/// quad, giving derivative nodes the fine differences across the quad.
/// Returns the material output's inputs (in definition order) per pixel,
/// and every port's values.
pub fn evaluate_quad(
    graph: &Graph,
    lib: &Library,
    analysis: &Analysis,
    quad: &[Surface; 4],
    parameters: &dyn Fn(&str) -> Option<Value>,
    textures: &dyn Textures,
    derivatives: Derivatives,
) -> Result<([Vec<Value>; 4], QuadValues), EvalError> {
    let mut incoming: HashMap<(NodeId, &str), (NodeId, &str)> = HashMap::new();
    for l in &graph.links {
        incoming.insert(
            (l.to.node, l.to.port.as_str()),
            (l.from.node, l.from.port.as_str()),
        );
    }
    let mut values: QuadValues = HashMap::new();
    let mut result: [Vec<Value>; 4] = Default::default();
    for &id in &analysis.order {
        let node = graph.node(id).ok_or(EvalError::NotAnalysed)?;
        let def = lib.get(&node.kind).ok_or(EvalError::NotAnalysed)?;
        let t = *analysis.generic.get(&id).ok_or(EvalError::NotAnalysed)?;
        // inputs per pixel, converted to their port types
        let mut ins: [Vec<Value>; 4] = Default::default();
        for input in &def.inputs {
            let to = match input.ty {
                PortType::Fixed(t) => t,
                PortType::Generic => t,
            };
            let px: [Value; 4] = match incoming.get(&(id, input.name)) {
                Some(&(from, port)) => {
                    let def_from = lib.get(&graph.node(from).ok_or(EvalError::NotAnalysed)?.kind);
                    let port = def_from
                        .and_then(|d| d.output(port))
                        .ok_or(EvalError::NotAnalysed)?
                        .name;
                    values
                        .get(&(from, port))
                        .ok_or(EvalError::NotAnalysed)?
                        .map(|v| convert(v, to))
                }
                None => {
                    let v = node.inputs.get(input.name).unwrap_or(&input.default);
                    [convert(*v, to); 4]
                }
            };
            for (p, v) in px.iter().enumerate() {
                ins[p].push(*v);
            }
        }
        for p in 0..4 {
            let (ddx, ddy) = quad_derivatives(&ins, p, derivatives);
            let args = Args {
                def,
                node,
                t,
                inputs: &ins[p],
                ddx: &ddx,
                ddy: &ddy,
                surface: &quad[p],
                parameters,
                textures,
            };
            let out = (def.eval)(&args);
            if def.is_output() {
                result[p] = out;
                continue;
            }
            for (o, v) in def.outputs.iter().zip(out) {
                values.entry((id, o.name)).or_insert([Value::F32(0.0); 4])[p] = v;
            }
        }
    }
    Ok((result, values))
}

/// The derivatives at pixel `p` (0..4) of a quad of per-pixel values.
pub fn quad_derivatives(
    values: &[Vec<Value>; 4],
    p: usize,
    derivatives: Derivatives,
) -> (Vec<Value>, Vec<Value>) {
    let (row, col) = match derivatives {
        Derivatives::Fine => (p / 2, p % 2),
        Derivatives::Coarse => (0, 0),
    };
    let n = values[p].len();
    let diff = |a: usize, b: usize, i: usize| sub(values[a][i], values[b][i]);
    let ddx = (0..n).map(|i| diff(row * 2 + 1, row * 2, i)).collect();
    let ddy = (0..n).map(|i| diff(2 + col, col, i)).collect();
    (ddx, ddy)
}

/// Evaluates the graph at one point, where every derivative is zero.
pub fn evaluate_point(
    graph: &Graph,
    lib: &Library,
    analysis: &Analysis,
    surface: &Surface,
    parameters: &dyn Fn(&str) -> Option<Value>,
    textures: &dyn Textures,
) -> Result<Vec<Value>, EvalError> {
    let quad = [*surface; 4];
    let ([first, ..], _) = evaluate_quad(
        graph,
        lib,
        analysis,
        &quad,
        parameters,
        textures,
        Derivatives::Fine,
    )?;
    Ok(first)
}

/// A value converted for a port (splat or truncate); values that do not
/// convert are returned as they are (analysis refuses them first).
pub fn convert(v: Value, to: ValueType) -> Value {
    v.convert(to).unwrap_or(v)
}

fn sub(a: Value, b: Value) -> Value {
    let (x, y) = (a.components(), b.components());
    let c: Vec<f32> = x.iter().zip(y).map(|(p, q)| p - q).collect();
    from_components(a.ty(), &c)
}

/// Whether `a` and `b` agree within `abs + rel * |b|` per component (NaN
/// agrees with NaN, infinities of one sign with each other).
pub fn close(a: Value, b: Value, abs: f32, rel: f32) -> bool {
    a.ty() == b.ty()
        && a.components().iter().zip(b.components()).all(|(x, y)| {
            (x.is_nan() && y.is_nan())
                || x == y
                || (x.is_finite() && y.is_finite() && (x - y).abs() <= abs + rel * y.abs())
        })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_kind_has_an_evaluation() {
        for d in crate::library::library().defs() {
            assert!(for_kind(d.kind).is_some(), "{} has no evaluation", d.kind);
        }
    }

    #[test]
    fn builtins_follow_the_spec() {
        assert_eq!(step(0.5, 0.5), 1.0);
        assert_eq!(step(0.5, 0.4), 0.0);
        assert_eq!(smoothstep(0.0, 1.0, 0.5), 0.5);
        assert_eq!(mix(2.0, 4.0, 0.25), 2.5);
        assert_eq!(fract(-0.25), 0.75);
        assert_eq!(sign(-0.0), 0.0);
        assert_eq!(safe_normalize([0.0; 3]), [0.0, 0.0, 1.0]);
    }

    #[test]
    fn pcg_hash_matches_known_values() {
        // PCG-RXS-M-XS 32: hash(0) and hash(1) as the WGSL helper computes them
        assert_eq!(hash_u32(0), 129708002);
        assert_eq!(hash_u32(1), 2831084092);
    }

    #[test]
    fn noise_stays_in_range_and_is_continuous() {
        for i in 0..200 {
            let p = [i as f32 * 0.173 - 17.0, i as f32 * 0.091 + 3.0];
            for n in [value_noise(p, 7), gradient_noise(p, 7)] {
                assert!((0.0..=1.0).contains(&n), "{n} at {p:?}");
            }
            let q = [p[0] + 1e-3, p[1]];
            assert!((value_noise(p, 7) - value_noise(q, 7)).abs() < 0.01);
            let (d, c) = cellular(p, 1.0, 3);
            assert!((0.0..1.5).contains(&d) && (0.0..=1.0).contains(&c));
        }
    }

    #[test]
    fn texels_sample_bilinear_with_repeat() {
        let t = Texels {
            width: 2,
            height: 1,
            data: vec![[0.0; 4], [1.0; 4]],
        };
        assert_eq!(t.sample([0.25, 0.5])[0], 0.0);
        assert_eq!(t.sample([0.75, 0.5])[0], 1.0);
        assert_eq!(t.sample([0.5, 0.5])[0], 0.5);
        // wraps: half-way between the last texel and the first
        assert_eq!(t.sample([1.0, 0.5])[0], 0.5);
    }
}
