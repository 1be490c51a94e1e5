//! WGSL's built-in functions and the code generator's shared helpers
//! (hashes, cell arithmetic, safe normalisation), in f32, as the
//! specification and the emitted WGSL define them. The node evaluations
//! under [`crate::nodes`] are written with these.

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
pub fn k(x: f64) -> f32 {
    x as f32
}

pub fn hash_u32(x: u32) -> u32 {
    let s = x.wrapping_mul(747796405).wrapping_add(2891336453);
    let w = ((s >> ((s >> 28) + 4)) ^ s).wrapping_mul(277803737);
    (w >> 22) ^ w
}

pub fn hash_cell(cell: [i32; 2], seed: u32) -> u32 {
    hash_u32(cell[0] as u32 ^ hash_u32(cell[1] as u32 ^ hash_u32(seed)))
}

pub fn rand_cell(cell: [i32; 2], seed: u32) -> f32 {
    (hash_cell(cell, seed) >> 8) as f32 * k(1.0 / 16777215.0)
}

/// WGSL's `i32(x)` of an f32: rounds toward zero and clamps to the i32
/// values an f32 can hold, [-2^31, 2^31 - 128].
pub fn to_i32(x: f32) -> i32 {
    x.clamp(-2_147_483_648.0, 2_147_483_520.0) as i32
}

pub fn floor_cell(p: [f32; 2]) -> [i32; 2] {
    [to_i32(p[0].floor()), to_i32(p[1].floor())]
}

pub fn add_cell(c: [i32; 2], x: i32, y: i32) -> [i32; 2] {
    [c[0].wrapping_add(x), c[1].wrapping_add(y)]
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

pub fn scale3(c: [f32; 3], s: f32) -> [f32; 3] {
    [c[0] * s, c[1] * s, c[2] * s]
}
