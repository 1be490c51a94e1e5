//! Dynamic water: ambient waves and the runtime's ripple and puddle simulations.
//!
//! Each node's definition (ports, defaults, ranges, docs) in [`definitions`],
//! what it computes on the CPU in [`eval`], keyed by kind; its WGSL is in
//! `codegen/src/nodes/water.rs`.

use super::build::*;

pub(super) fn definitions() -> Vec<NodeDef> {
    vec![
        node("water.ambient", "Ambient waves", Water, "Small wind-driven waves on standing water (thesis 4.4.1): four directional swells scrolled with the wind, added to the incoming normal. Height in mm; the normal is the road's tangent space (x across, y along the road).")
            .dir("normal", vec3(0.0, 0.0, 1.0), "Tangent-space normal to add the waves to.")
            .r("strength", F, f(1.0), (0.0, 4.0), "Steepness of the waves (wave displacement).")
            .r("scale", F, f(1.0), (0.05, 10.0), "Size of the waves: 1 gives wavelengths of about 0.3 to 0.9 m.")
            .r("speed", F, f(1.0), (0.0, 4.0), "How fast the waves travel, times their deep-water speed.")
            .o("height", OF, "Surface height, mm.")
            .o("normal", OV3, "Tangent-space normal with the waves.").only(SURFACE).0,
        node("water.ripples", "Rain ripples", Water, "Rings of the rain's drops on standing water: samples the runtime's ripple simulation (a wave-equation grid struck at the weather's drop flux), tiled over the road. A pixel that spans n x n cells sees their mean slope (1/n of it) and the rest as roughness. Flat where the simulation is off.")
            .dir("normal", vec3(0.0, 0.0, 1.0), "Tangent-space normal to add the ripples to.")
            .r("roughness", F, f(0.02), (0.0, 1.0), "Roughness of the water without the ripples.")
            .r("strength", F, f(1.0), (0.0, 4.0), "Steepness of the rings.")
            .r("scale", F, f(1.0), (0.1, 10.0), "Size of the tile, times the simulation's.")
            .o("height", OF, "Surface height, mm.")
            .o("normal", OV3, "Tangent-space normal with the rings a pixel resolves.")
            .o("roughness", OF, "Roughness with the rings too fine for a pixel (their slopes' spread).").only(SURFACE)
            .preview_note("still water: the rings run in the live preview").0,
        node("water.waves", "Puddle waves", Water, "Waves the cars' wheels push through standing water: samples the runtime's puddle simulation over the road in front of the camera. Flat outside it and where the simulation is off.")
            .dir("normal", vec3(0.0, 0.0, 1.0), "Tangent-space normal to add the waves to.")
            .r("roughness", F, f(0.02), (0.0, 1.0), "Roughness of the water without the waves.")
            .r("strength", F, f(1.0), (0.0, 4.0), "Steepness of the waves.")
            .o("height", OF, "Surface height, mm.")
            .o("normal", OV3, "Tangent-space normal with the waves a pixel resolves.")
            .o("roughness", OF, "Roughness with the waves too fine for a pixel.").only(SURFACE)
            .preview_note("still water: the waves run in the live preview").0,
    ]
}

/// What each kind of this file computes.
pub(super) fn eval(kind: &str) -> Option<EvalFn> {
    let e: EvalFn = match kind {
        "water.ambient" => water_ambient,
        // the simulations live on the GPU: on the CPU the water is still
        "water.ripples" | "water.waves" => |a| {
            let mut out = water_add(a.v3(0), 0.0, [0.0, 0.0]);
            // min(1, sqrt(r² + 0)), as the helper
            out.push(f(a.f(1).abs().min(1.0)));
            out
        },
        _ => return None,
    };
    Some(e)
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

fn water_ambient(a: &Args) -> Vec<Value> {
    let (normal, strength, scale, speed) = (a.v3(0), a.f(1), a.f(2), a.f(3));
    let p = a.surface.world_position;
    let wind = length(&a.surface.weather.wind);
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
