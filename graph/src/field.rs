//! The tiling generators of field graphs, on the CPU: lattice noise and
//! cellular noise whose lattice wraps around after `period` cells, so that a
//! field over texture coordinates [0, 1)^2 tiles seamlessly. They follow the
//! WGSL helpers of the code generator (`rf_tiled_*`) operation by operation.

use crate::eval::{hash_u32, to_i32};

fn fract(x: f32) -> f32 {
    x - x.floor()
}

fn mix(a: f32, b: f32, t: f32) -> f32 {
    a * (1.0 - t) + b * t
}

/// The seed of a node in a bake: the bake's seed and the node's own.
pub fn field_seed(bake: u32, node: u32) -> u32 {
    hash_u32(bake ^ hash_u32(node))
}

/// The period of a generator: its scale rounded, at least 1 cell.
pub fn period(scale: f32) -> i32 {
    to_i32(scale.round()).max(1)
}

/// A cell of a point wrapped into [0, period), or a neighbour of one (-1
/// to period), wrapped.
fn wrap(c: i32, period: i32) -> i32 {
    if c < 0 {
        c.wrapping_add(period)
    } else if c >= period {
        c.wrapping_sub(period)
    } else {
        c
    }
}

/// A point wrapped into [0, period) along each axis.
fn wrap_point(p: [f32; 2], period: i32) -> [f32; 2] {
    let n = period as f32;
    [p[0] - n * (p[0] / n).floor(), p[1] - n * (p[1] / n).floor()]
}

fn cell_hash(c: [i32; 2], period: i32, seed: u32) -> u32 {
    crate::eval::hash_cell([wrap(c[0], period), wrap(c[1], period)], seed)
}

fn corners(p: [f32; 2]) -> ([i32; 2], [f32; 2]) {
    (
        [to_i32(p[0].floor()), to_i32(p[1].floor())],
        [fract(p[0]), fract(p[1])],
    )
}

/// Value noise in [0, 1] with a lattice of `period` cells.
pub fn tiled_value(p: [f32; 2], period: i32, seed: u32) -> f32 {
    let (i, fr) = corners(wrap_point(p, period));
    let u = [
        fr[0] * fr[0] * (3.0 - 2.0 * fr[0]),
        fr[1] * fr[1] * (3.0 - 2.0 * fr[1]),
    ];
    let r = |x: i32, y: i32| {
        (cell_hash([i[0].wrapping_add(x), i[1].wrapping_add(y)], period, seed) >> 8) as f32
            * (1.0 / 16777215.0)
    };
    mix(
        mix(r(0, 0), r(1, 0), u[0]),
        mix(r(0, 1), r(1, 1), u[0]),
        u[1],
    )
}

// the digits of the WGSL helper's constant, not the library's TAU
#[allow(clippy::approx_constant)]
/// Gradient noise in [0, 1] with a lattice of `period` cells.
pub fn tiled_gradient(p: [f32; 2], period: i32, seed: u32) -> f32 {
    let (i, fr) = corners(wrap_point(p, period));
    let fade = |f: f32| f * f * f * (f * (f * 6.0 - 15.0) + 10.0);
    let u = [fade(fr[0]), fade(fr[1])];
    let g = |x: i32, y: i32| {
        let h = cell_hash([i[0].wrapping_add(x), i[1].wrapping_add(y)], period, seed);
        let a = (h >> 8) as f32 * (6.2831853 / 16777216.0);
        let (dx, dy) = (fr[0] - x as f32, fr[1] - y as f32);
        a.cos() * dx + a.sin() * dy
    };
    (0.5 + 0.70710678
        * mix(
            mix(g(0, 0), g(1, 0), u[0]),
            mix(g(0, 1), g(1, 1), u[0]),
            u[1],
        ))
    .clamp(0.0, 1.0)
}

/// fBm over texture coordinates: octave o has 2^o x `period` cells (so
/// every octave tiles), amplitude gain^o, normalised to [0, 1].
pub fn tiled_fbm(
    uv: [f32; 2],
    period: i32,
    octaves: i64,
    gain: f32,
    seed: u32,
    gradient: bool,
) -> f32 {
    let (mut sum, mut amplitude, mut norm) = (0.0f32, 1.0f32, 0.0f32);
    let mut cells = period;
    for o in 0..octaves.max(0) {
        let s = seed.wrapping_add((o as u32).wrapping_mul(1013));
        let p = [uv[0] * cells as f32, uv[1] * cells as f32];
        let n = if gradient {
            tiled_gradient(p, cells, s)
        } else {
            tiled_value(p, cells, s)
        };
        sum += amplitude * n;
        norm += amplitude;
        amplitude *= gain;
        cells = cells.wrapping_mul(2);
    }
    sum / norm.max(1e-6)
}

/// Cellular noise over texture coordinates with `period` x `period` cells:
/// the distance to the nearest feature point (in cells), the distance to
/// the edge between it and the second nearest (F2 - F1: cracks where it is
/// small), and the nearest cell's random value.
pub fn tiled_cells(uv: [f32; 2], period: i32, jitter: f32, seed: u32) -> [f32; 3] {
    let (i, fr) = corners(wrap_point(
        [uv[0] * period as f32, uv[1] * period as f32],
        period,
    ));
    let (mut f1, mut f2, mut id) = (8.0f32, 8.0f32, 0.0f32);
    for y in -1..=1 {
        for x in -1..=1 {
            let h = cell_hash([i[0].wrapping_add(x), i[1].wrapping_add(y)], period, seed);
            let o = [
                (h & 0xffff) as f32 * (1.0 / 65535.0),
                (h >> 16) as f32 * (1.0 / 65535.0),
            ];
            let dx = x as f32 + 0.5 + jitter * (o[0] - 0.5) - fr[0];
            let dy = y as f32 + 0.5 + jitter * (o[1] - 0.5) - fr[1];
            let d = (dx * dx + dy * dy).sqrt();
            if d < f1 {
                f2 = f1;
                f1 = d;
                id = (hash_u32(h) >> 8) as f32 * (1.0 / 16777215.0);
            } else if d < f2 {
                f2 = d;
            }
        }
    }
    [f1, f2 - f1, id]
}

/// The value of a tiling gradient `shape` at texture coordinates `uv`.
pub fn gradient(uv: [f32; 2], shape: &str) -> f32 {
    let f = [fract(uv[0]) - 0.5, fract(uv[1]) - 0.5];
    match shape {
        "ramp_u" => 1.0 - 2.0 * f[0].abs(),
        "ramp_v" => 1.0 - 2.0 * f[1].abs(),
        "square" => 2.0 * f[0].abs().max(f[1].abs()),
        _ => 2.0 * (f[0] * f[0] + f[1] * f[1]).sqrt(),
    }
}

/// Bricks over texture coordinates: (mask, edge distance in brick
/// heights, the brick's random value).
pub fn bricks(
    uv: [f32; 2],
    columns: f32,
    rows: f32,
    mortar: f32,
    offset: f32,
    seed: u32,
) -> [f32; 3] {
    let (nc, nr) = (period(columns), period(rows));
    let (fc, fr) = (nc as f32, nr as f32);
    let p = [uv[0] * fc, uv[1] * fr];
    let p = [
        p[0] - fc * (p[0] / fc).floor(),
        p[1] - fr * (p[1] / fr).floor(),
    ];
    let row = crate::eval::to_i32(p[1].floor());
    let shift = if row & 1 == 1 { offset } else { 0.0 };
    let x = p[0] + shift;
    let col = crate::eval::to_i32(x.floor());
    let (lx, ly) = (fract(x), fract(p[1]));
    let aspect = fr / fc;
    let edge = ((lx.min(1.0 - lx)) * aspect).min(ly.min(1.0 - ly));
    let mask = if edge >= 0.5 * mortar { 1.0 } else { 0.0 };
    let id = (crate::eval::hash_cell([wrap(col, nc), wrap(row, nr)], seed) >> 8) as f32
        * (1.0 / 16777215.0);
    [mask, edge, id]
}

/// The wheel paths of lanes along v: (rut depth, tyre track, distance
/// from the lane's centre line).
pub fn wheel_paths(
    uv: [f32; 2],
    lanes: f32,
    track_width: f32,
    rut_width: f32,
    wander: f32,
    waves: f32,
    seed: u32,
) -> [f32; 3] {
    let (n, k) = (period(lanes) as f32, period(waves) as f32);
    let phase = (hash_u32(seed) >> 8) as f32 * (1.0 / 16777215.0);
    let shift = wander * (std::f32::consts::TAU * (k * uv[1] + phase)).sin();
    let x = fract(uv[0] * n + shift);
    let hw = (0.5 * rut_width).max(1e-3);
    let d1 = (x - (0.5 - 0.5 * track_width)) / hw;
    let d2 = (x - (0.5 + 0.5 * track_width)) / hw;
    let r1 = (1.0 - d1 * d1).max(0.0);
    let r2 = (1.0 - d2 * d2).max(0.0);
    let t1 = (1.0 - 4.0 * d1 * d1).max(0.0);
    let t2 = (1.0 - 4.0 * d2 * d2).max(0.0);
    [(r1 * r1).max(r2 * r2), t1.max(t2), (x - 0.5).abs() * 2.0]
}

/// Patches over texture coordinates: (mask, edge distance in cells, the
/// patch's random value).
pub fn patches(
    uv: [f32; 2],
    scale: f32,
    amount: f32,
    min_size: f32,
    max_size: f32,
    seed: u32,
) -> [f32; 3] {
    let n = period(scale);
    let nf = n as f32;
    let (i, f) = corners(wrap_point([uv[0] * nf, uv[1] * nf], n));
    let h = cell_hash(i, n, seed);
    let r = |k: u32| (hash_u32(h ^ k.wrapping_mul(0x9e37_79b9)) >> 8) as f32 * (1.0 / 16777215.0);
    if r(1) >= amount {
        return [0.0; 3];
    }
    // a margin of 0.05 cells: patches never touch the cells' edges (nor,
    // so, the field's)
    let (lo, hi) = (min_size.clamp(0.0, 0.9), max_size.clamp(0.0, 0.9));
    let (w, hgt) = (mix(lo, hi, r(2)), mix(lo, hi, r(3)));
    let (cx, cy) = (
        mix(0.05 + 0.5 * w, 0.95 - 0.5 * w, r(4)),
        mix(0.05 + 0.5 * hgt, 0.95 - 0.5 * hgt, r(5)),
    );
    let edge = (0.5 * w - (f[0] - cx).abs()).min(0.5 * hgt - (f[1] - cy).abs());
    if edge > 0.0 {
        [1.0, edge, r(6)]
    } else {
        [0.0; 3]
    }
}

/// A histogram scan of one component.
pub fn histogram_scan(x: f32, position: f32, contrast: f32) -> f32 {
    let width = 1.0 - contrast;
    let low = (1.0 - position) - 0.5 * width;
    ((x - low) / width.max(1e-4)).clamp(0.0, 1.0)
}

/// A curve through five points (in order of x) at one component.
pub fn curve(x: f32, p: [[f32; 2]; 5], smooth: bool) -> f32 {
    if x <= p[0][0] {
        return p[0][1];
    }
    for i in 0..4 {
        let (a, b) = (p[i], p[i + 1]);
        if x <= b[0] {
            let t = ((x - a[0]) / (b[0] - a[0]).max(1e-6)).clamp(0.0, 1.0);
            let t = if smooth { t * t * (3.0 - 2.0 * t) } else { t };
            return mix(a[1], b[1], t);
        }
    }
    p[4][1]
}

/// Levels of one component.
pub fn levels(x: f32, in_low: f32, in_high: f32, gamma: f32, out_low: f32, out_high: f32) -> f32 {
    let t = ((x - in_low) / (in_high - in_low).max(1e-6)).clamp(0.0, 1.0);
    mix(out_low, out_high, t.powf(1.0 / gamma.max(1e-3)))
}

/// One component of a blend of `layer` over `base`.
pub fn blend(base: f32, layer: f32, opacity: f32, mode: &str) -> f32 {
    let b = match mode {
        "multiply" => base * layer,
        "screen" => 1.0 - (1.0 - base) * (1.0 - layer),
        "overlay" => {
            if base < 0.5 {
                2.0 * base * layer
            } else {
                1.0 - 2.0 * (1.0 - base) * (1.0 - layer)
            }
        }
        "add" => base + layer,
        "subtract" => base - layer,
        "lighten" => base.max(layer),
        "darken" => base.min(layer),
        _ => layer,
    };
    mix(base, b, opacity)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn generators_wrap_around_their_period() {
        for period in [1, 3, 8] {
            for k in 0..20 {
                let u = k as f32 / 20.0;
                let a = tiled_fbm([u, 0.0], period, 4, 0.5, 9, true);
                let b = tiled_fbm([u, 1.0], period, 4, 0.5, 9, true);
                assert!((a - b).abs() < 1e-4, "{period} {u}: {a} {b}");
                let a = tiled_cells([0.0, u], period, 1.0, 9);
                let b = tiled_cells([1.0, u], period, 1.0, 9);
                for c in 0..3 {
                    assert!((a[c] - b[c]).abs() < 1e-4, "{period} {u}: {a:?} {b:?}");
                }
            }
        }
    }
}
