//! Road markings and profiles, in metres across and along the road.
//!
//! Each node's definition (ports, defaults, ranges, docs) in [`definitions`],
//! what it computes on the CPU in [`eval`], keyed by kind; its WGSL is in
//! `codegen/src/nodes/road.rs`.

use super::build::*;

pub(super) fn definitions() -> Vec<NodeDef> {
    vec![
        node("road.lane_markings", "Lane markings", Road, "Paint mask of a two-lane road: solid edge lines and a dashed centre line. uv in metres: u across the road from the left kerb, v along it.")
            .i("uv", V2, vec2(0.0, 0.0), "Road coordinates in metres (u across from the left kerb, v along).")
            .r("road_width", F, f(7.0), (2.0, 30.0), "Width of the road, metres.")
            .r("line_width", F, f(0.15), (0.05, 0.5), "Width of a painted line, metres.")
            .r("edge_inset", F, f(0.3), (0.0, 2.0), "Distance of the edge lines from the kerb, metres.")
            .r("dash_length", F, f(3.0), (0.5, 20.0), "Length of a centre-line dash, metres.")
            .r("gap_length", F, f(9.0), (0.0, 30.0), "Gap between dashes, metres.")
            .o("mask", OF, "1 on paint, 0 on asphalt, anti-aliased (by screen-space derivatives: materials only).")
            .only(SURFACE).0,
        node("road.rut_profile", "Rut profile", Road, "Height across a lane worn by wheel tracks: two ruts per lane, 0 on the crown, -depth at the bottom of a rut. Water gathers in the ruts first.")
            .i("uv", V2, vec2(0.0, 0.0), "Road coordinates in metres (u across from the left kerb, v along).")
            .r("road_width", F, f(7.0), (2.0, 30.0), "Width of the road, metres.")
            .r("track_width", F, f(1.8), (1.0, 2.5), "Distance between the two wheel tracks of a lane, metres.")
            .r("rut_width", F, f(0.6), (0.1, 1.5), "Width of one rut, metres.")
            .r("depth", F, f(1.0), (0.0, 1.0), "Rut depth (normalised height units).")
            .o("height", OF, "Height in [-depth, 0].").0,
    ]
}

/// What each kind of this file computes.
pub(super) fn eval(kind: &str) -> Option<EvalFn> {
    let e: EvalFn = match kind {
        "road.lane_markings" => lane_markings,
        "road.rut_profile" => rut_profile,
        _ => return None,
    };
    Some(e)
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
