//! Where the rain's drops strike the ripples, drawn from the drop flux with
//! a seeded generator keyed by the step (not by the frame that runs it),
//! and where the puddle waves' section lies.

use super::parts::*;

/// SplitMix64 of a word.
fn mix64(mut z: u64) -> u64 {
    z = z.wrapping_add(0x9e37_79b9_7f4a_7c15);
    z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
    z ^ (z >> 31)
}

/// A uniform number in [0, 1) for (seed, step, index, salt).
fn unit(seed: u64, step: i64, index: u64, salt: u64) -> f64 {
    let h = mix64(seed ^ mix64(step as u64 ^ mix64(index.wrapping_mul(4) + salt)));
    (h >> 11) as f64 / (1u64 << 53) as f64
}

/// A drop's kinetic energy at its terminal speed, up to a constant: d^3 v^2
/// (mm, m/s).
pub(super) fn drop_energy(d: f32) -> f32 {
    let v = rainforge_graph::rain::terminal_velocity(d);
    d * d * d * v * v
}

/// The drops striking the ripple tile at absolute step `k`: how many (the
/// flux over the tile's area in one step, its fraction drawn), and per drop
/// (cell x, cell y, push mm, radius in cells).
pub fn ripple_impacts(
    grid: &Grid,
    step_hz: u32,
    seed: u64,
    k: i64,
    flux_m2_s: f32,
    rain_rate: f32,
) -> Vec<[f32; 4]> {
    if !(flux_m2_s > 0.0 && rain_rate > 0.0) {
        return Vec::new();
    }
    let expected = flux_m2_s as f64 * (grid.size_m as f64).powi(2) / step_hz.max(1) as f64;
    let count =
        ((expected + unit(seed, k, u64::MAX / 8, 0)).floor() as usize).min(MAX_IMPACTS_PER_STEP);
    let n = grid.grid as f64;
    let cell_mm = grid.cell_m() * 1000.0;
    // kinetic energy of a 2 mm drop: the push of `DROP_PUSH_MM`
    let energy = drop_energy;
    let reference = energy(2.0);
    (0..count as u64)
        .map(|i| {
            let d = rainforge_graph::rain::drop_diameter(
                unit(seed, k, i, 3) as f32,
                rain_rate,
                0.0,
                6.0,
                true,
            );
            let push = grid.strength * DROP_PUSH_MM * (energy(d) / reference).sqrt();
            [
                (unit(seed, k, i, 1) * n) as f32,
                (unit(seed, k, i, 2) * n) as f32,
                push,
                (3.0 * d / cell_mm).max(1.6),
            ]
        })
        .collect()
}

/// Where the waves' grid lies for a camera: its corner (x, z), on whole
/// metres (a camera that moves a little, as the editor's orbit does, keeps
/// the section and its waves). The section starts about a metre ahead of
/// the camera, centred on its line of sight; a camera looking straight down
/// gets the section centred under it.
pub fn waves_origin(camera: &crate::scene::Camera, side: f32) -> [f32; 2] {
    let centre = camera.ground_ahead(1.0 + side / 2.0);
    [
        (centre.x - side / 2.0).round(),
        (centre.y - side / 2.0).round(),
    ]
}
