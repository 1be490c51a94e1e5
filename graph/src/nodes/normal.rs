//! Tangent-space normals: from heights, blended, scaled.
//!
//! Each node's definition (ports, defaults, ranges, docs) in [`definitions`],
//! what it computes on the CPU in [`eval`], keyed by kind; its WGSL is in
//! `codegen/src/nodes/normal.rs`.

use super::build::*;

pub(super) fn definitions() -> Vec<NodeDef> {
    vec![
        node("normal.from_height", "Height to normal", Normal, "Tangent-space normal from a height field, using screen-space derivatives of the height against the uv.")
            .i("height", F, f(0.0), "Height, in the units of uv.")
            .i("uv", V2, vec2(0.0, 0.0), "The coordinates the height is a function of.")
            .r("strength", F, f(1.0), (0.0, 10.0), "Bump strength.")
            .o("normal", OV3, "Tangent-space unit normal.").only(SURFACE).0,
        node("normal.blend_udn", "Blend normals (UDN)", Normal, "Combines a base and a detail tangent-space normal the UDN way: normalize(base.xy + detail.xy, base.z).")
            .dir("base", vec3(0.0, 0.0, 1.0), "Base normal.")
            .dir("detail", vec3(0.0, 0.0, 1.0), "Detail normal.")
            .o("normal", OV3, "Blended unit normal.").0,
        node("normal.strength", "Normal strength", Normal, "Scales a tangent-space normal's deviation from flat; 0 gives flat, 1 leaves it.")
            .dir("normal", vec3(0.0, 0.0, 1.0), "Tangent-space normal.")
            .r("strength", F, f(1.0), (0.0, 4.0), "Strength.")
            .o("normal", OV3, "Adjusted unit normal.").0,
    ]
}

/// What each kind of this file computes.
pub(super) fn eval(kind: &str) -> Option<EvalFn> {
    let e: EvalFn = match kind {
        "normal.from_height" => height_to_normal,
        "normal.blend_udn" => blend_udn,
        "normal.strength" => normal_strength,
        _ => return None,
    };
    Some(e)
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
