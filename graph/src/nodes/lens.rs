//! Water on the glass before the camera: the glass, the impacts of the
//! rain on it, the drops sliding, merging and wiped (`crate::lens` holds
//! their physics). The lens output context that draws them is an output
//! node (`output.rs`).
//!
//! Each node's definition (ports, defaults, ranges, docs) in [`definitions`],
//! what it computes on the CPU in [`eval`], keyed by kind; its WGSL is in
//! `codegen/src/nodes/lens.rs`.

use super::build::*;
use crate::lens;

/// The kind id of a lens effect's output context.
pub const LENS_OUTPUT: &str = "lens.output";
/// The kind id of the node that merges touching drops on the glass.
pub const LENS_MERGE: &str = "lens.merge";

/// Whether a graph is a camera effect: its output context draws on the
/// glass before the camera.
pub fn is_lens_effect(graph: &crate::Graph) -> bool {
    graph.kind == crate::document::GraphKind::Effect
        && graph.nodes.iter().any(|n| n.kind == LENS_OUTPUT)
}

pub(super) fn definitions() -> Vec<NodeDef> {
    vec![
        node("lens.glass", "Glass", Lens, "The glass before the camera, in the world: a plane `distance` m ahead of the eye along the camera's horizontal forward, tilted `tilt` degrees from the horizontal (90: an upright lens cover; 25-35: a raked windscreen), `width` x `height` m around the point straight ahead. Its normal, up (along the glass) and right axes, its area; gravity along it and the air stream over it at a point (glass coordinates: x right, y up along the glass, m), from the wind and the camera's velocity: a car at speed drives the air up the windscreen, spreading out by `spread` at its sides.")
            .r("distance", F, f(0.7), (0.005, 5.0), "From the eye to the glass, m.")
            .r("tilt", F, f(30.0), (5.0, 90.0), "Angle from the horizontal, degrees.")
            .r("width", F, f(1.4), (0.01, 4.0), "Width, m.")
            .r("height", F, f(0.8), (0.01, 4.0), "Height along the glass, m.")
            .i("position", V3, vec3(0.0, 0.0, 0.0), "A point on the glass (glass coordinates, m): where the air stream is taken.")
            .r("spread", F, f(0.3), (0.0, 2.0), "The air stream's outward part at the glass's sides, relative to its part up the glass.")
            .o("normal", OV3, "Outward unit normal, world.")
            .o("up", OV3, "Unit vector up along the glass, world.")
            .o("right", OV3, "Unit vector across it (the camera's right), world.")
            .o("centre", OV3, "The point straight ahead of the eye on it, world, m.")
            .o("area", OF, "width x height, m².")
            .o("gravity", OV3, "Gravity along the glass, m/s² (glass coordinates).")
            .o("air", OV3, "The air's velocity over the glass at the point, m/s (glass coordinates): the wind less the camera's velocity, along the glass.")
            .o("outside", OF, "1 where the point is off the glass (beyond half its width or height from its centre).")
            .only(&Stage::EFFECT).0,
        node("lens.impacts", "Glass impacts", Lens, "Raindrops hitting a glass: area x (1 - shelter) x the integral of N(D) |(v(D) - v_glass) . n| dD over [min, max], v(D) the fall speed with the wind (a car at 90 km/h meets several times the drops a parked one catches), and a diameter drawn from the drops that hit for a uniform number.")
            .sizes()
            .i("wind", V2, vec2(0.0, 0.0), "Wind over the ground (x, z), m/s.")
            .i("velocity", V3, vec3(0.0, 0.0, 0.0), "The glass's velocity, m/s (the camera's).")
            .i("normal", V3, vec3(0.0, 1.0, 0.0), "The glass's unit normal, world.")
            .r("area", F, f(1.0), (0.0, 100.0), "The glass's area, m².")
            .r("shelter", F, f(0.0), (0.0, 1.0), "Share of the drops kept off it (a hood over a lens).")
            .r("u", F, f(0.5), (0.0, 1.0), "A uniform random number, for the diameter.")
            .o("rate", OF, "Impacts per second.")
            .o("diameter", OF, "A diameter of the drops that hit, mm.")
            .helper().0,
        node("lens.slide", "Slide on glass", Lens, "A drop on the glass over one step: its weight along the glass and the air stream's drag (½ ρ C_d A u², A the frontal area of a spherical cap of the contact angle) against the hold of contact-angle hysteresis (Furmidge: γ w (cos θr - cos θa), w the contact width). Held, it stays; beyond the hold it slides, slowed by friction. Also the diameter above which drops slide there.")
            .r("diameter", F, f(0.002), (0.0, 0.05), "The drop's size as a sphere's diameter, m (its volume).")
            .i("velocity", V3, vec3(0.0, 0.0, 0.0), "Its velocity on the glass, m/s (glass coordinates).")
            .i("gravity", V3, vec3(0.0, -9.81, 0.0), "Gravity along the glass, m/s² (Glass's gravity).")
            .i("air", V3, vec3(0.0, 0.0, 0.0), "The air stream over the glass, m/s (Glass's air).")
            .r("air_share", F, f(0.5), (0.0, 1.0), "Share of the air stream that reaches the drop through the boundary layer.")
            .r("contact_angle", F, f(50.0), (5.0, 175.0), "Contact angle, degrees (clean glass 40-60; treated, hydrophobic glass more).")
            .r("hysteresis", F, f(0.23), (0.0, 1.0), "cos θr - cos θa: 0.2-0.3 on clean glass, less on treated glass.")
            .r("drag", F, f(1.0), (0.0, 4.0), "Drag coefficient of the drop.")
            .r("friction", F, f(30.0), (0.0, 1000.0), "How fast a sliding drop's speed relaxes, 1/s.")
            .r("dt", F, f(1.0 / 30.0), (0.0, 1.0), "The step, s (Delta time).")
            .o("velocity", OV3, "Its velocity after the step (zero where it is held).")
            .o("sliding", OF, "1 where it slides.")
            .o("critical", OF, "The diameter above which drops slide here, mm.")
            .helper().0,
        node("lens.wiper", "Wiper", Lens, "A wiper blade sweeping the glass about a pivot: out from `rest` by `sweep` degrees and back once a period. Whether it passed over a point during the step that ends at `time` (the point is cleared), and its angle now.")
            .i("position", V3, vec3(0.0, 0.0, 0.0), "The point (glass coordinates, m).")
            .i("pivot", V3, vec3(0.0, -0.45, 0.0), "The blade's pivot (glass coordinates, m).")
            .r("length", F, f(0.6), (0.0, 4.0), "The blade's reach, m.")
            .r("width", F, f(0.03), (0.0, 0.5), "The blade's width, m.")
            .r("rest", F, f(0.0), (-180.0, 360.0), "Where it rests, degrees from the glass's x axis.")
            .r("sweep", F, f(110.0), (0.0, 360.0), "How far it sweeps, degrees (counter-clockwise from rest).")
            .r("period", F, f(1.2), (0.0, 60.0), "Seconds for a sweep out and back (0: parked).")
            .r("time", F, f(0.0), (0.0, 1.0e6), "Time, s (Time).")
            .r("dt", F, f(1.0 / 30.0), (0.0, 1.0), "The step, s (Delta time).")
            .o("swept", OF, "1 where the blade passed over the point during the step.")
            .o("angle", OF, "The blade's angle now, radians.")
            .helper().0,
        node("lens.defocus", "Defocus", Lens, "How far out of focus the glass is: a camera focused at `focus` m sees a point on the glass `distance` m away as a disc aperture x |1 - distance / focus| across, measured on the glass.")
            .r("aperture", F, f(4.0), (0.0, 100.0), "The aperture's diameter, mm (focal length / f-number).")
            .r("focus", F, f(20.0), (0.01, 1.0e4), "Where the camera is focused, m.")
            .r("distance", F, f(0.7), (0.001, 100.0), "From the camera to the glass, m.")
            .o("blur", OF, "The blur's diameter on the glass, m.").0,
        node(LENS_MERGE, "Merge on contact", Lens, "Drops that touch on the glass merge: before the update, each drop that touches a larger one (within the sum of their contact radii, Slide's cap of the contact angle) gives it its volume and momentum (mass and momentum kept) and ends. Its presence turns the merge on; `merged` is 1 for a drop that took others in at this step.")
            .s("contact_angle", SettingKind::Int { min: 5, max: 175 }, Setting::Int(50), "Contact angle, degrees (as Slide's): the drops' contact radius.")
            .o("merged", OF, "1 where the drop took in others at this step.")
            .preview_note("Merging needs the drops around: the preview shows 0.")
            .only(UPDATE).0,
    ]
}

/// What each kind of this file computes.
pub(super) fn eval(kind: &str) -> Option<EvalFn> {
    let e: EvalFn = match kind {
        "lens.glass" => |a| {
            let p = &a.surface.effect;
            let (distance, tilt, width, height) = (a.f(0), a.f(1), a.f(2), a.f(3));
            let (at, spread) = (a.v3(4), a.f(5));
            let g = lens::glass(
                p.camera_position,
                p.camera_forward,
                p.camera_right,
                distance,
                tilt,
            );
            let wind = a.surface.weather.wind;
            let v = p.camera_velocity;
            let rel = [wind[0] - v[0], -v[1], wind[1] - v[2]];
            let along = dot(&rel, &g.up);
            let across = dot(&rel, &g.right);
            let side = clamp(at[0] / (0.5 * width).max(1e-3), -1.0, 1.0);
            let s = tilt.to_radians().sin();
            vec![
                v3(g.normal),
                v3(g.up),
                v3(g.right),
                v3(g.centre),
                f(width * height),
                v3([0.0, -lens::G * s, 0.0]),
                v3([across + spread * side * along.abs(), along, 0.0]),
                f(if at[0].abs() > 0.5 * width || at[1].abs() > 0.5 * height {
                    1.0
                } else {
                    0.0
                }),
            ]
        },
        "lens.impacts" => |a| {
            let i = lens::impacts(
                a.f(0),
                a.f(1),
                a.f(2),
                a.v2(3),
                a.v3(4),
                a.v3(5),
                a.f(6),
                a.f(7),
                a.f(8),
            );
            vec![f(i.rate), f(i.diameter)]
        },
        "lens.slide" => |a| {
            let s = lens::slide(
                a.f(0),
                a.v3(1),
                a.v3(2),
                a.v3(3),
                a.f(4),
                a.f(5),
                a.f(6),
                a.f(7),
                a.f(8),
                a.f(9),
            );
            vec![v3(s.velocity), f(s.sliding), f(s.critical)]
        },
        "lens.wiper" => |a| {
            let (swept, angle) = lens::wiper(
                a.v3(0),
                a.v3(1),
                a.f(2),
                a.f(3),
                a.f(4),
                a.f(5),
                a.f(6),
                a.f(7),
                a.f(8),
            );
            vec![f(swept), f(angle)]
        },
        "lens.defocus" => |a| {
            vec![f(a.f(0).max(0.0)
                * 1e-3
                * (1.0 - a.f(2) / a.f(1).max(1e-3)).abs())]
        },
        // the neighbours are the GPU's
        LENS_MERGE => |_| vec![f(0.0)],
        _ => return None,
    };
    Some(e)
}
