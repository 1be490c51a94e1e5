//! Forces and collisions of an effect's update context.
//!
//! Each node's definition (ports, defaults, ranges, docs) in [`definitions`],
//! what it computes on the CPU in [`eval`], keyed by kind; its WGSL is in
//! `codegen/src/nodes/force.rs`.

use super::build::*;

pub(super) fn definitions() -> Vec<NodeDef> {
    vec![
        node("effect.collision", "Collision", Force, "Whether the particle is at or below the scene's surfaces: the first surface a drop falling along the rain meets (the runtime's rain-occlusion map of the scene: road, kerbs, roofs, balconies; the ground plane y = 0 under it all), and the cars of the frame. The CPU reference knows the built-in street's ground only.")
            .i("position", V3, vec3(0.0, 0.0, 0.0), "The point tested (the particle's position).")
            .o("hit", OF, "1 on or under a surface, else 0.")
            .o("height", OF, "Height of the top of what is under the point (road, kerb, pavement or a car), m.")
            .o("landed", OF, "1 on a surface or less than a step's fall (0.5 m) under it: where a drop lands. A point deeper in (born inside a building) is hit but has not landed.")
            .s("with", SettingKind::Choice(&["scene", "ground"]), Setting::Text("scene".into()), "scene: the ground and the cars; ground: the road, kerbs and pavements only (spray born at a wheel, under the car's body).")
            .only(&[Stage::Initialize, Stage::Update]).0,
        node("force.gravity", "Gravity", Force, "velocity + (0, -g, 0) x step.")
            .i("velocity", V3, vec3(0.0, 0.0, 0.0), "Velocity, m/s.")
            .r("g", F, f(9.81), (0.0, 30.0), "Acceleration, m/s².")
            .o("velocity", OV3, "New velocity.").only(UPDATE).0,
        node("force.drag", "Drag", Force, "Relaxes velocity towards a target velocity (the air's motion plus terminal fall) with a time constant: v + (target - v)(1 - exp(-step / tau)).")
            .i("velocity", V3, vec3(0.0, 0.0, 0.0), "Velocity, m/s.")
            .i("target", V3, vec3(0.0, 0.0, 0.0), "Velocity the drag pulls towards, m/s.")
            .r("time_constant", F, f(0.5), (0.001, 10.0), "Seconds to close 63 % of the gap.")
            .o("velocity", OV3, "New velocity.").only(UPDATE).0,
    ]
}

/// What each kind of this file computes.
pub(super) fn eval(kind: &str) -> Option<EvalFn> {
    let e: EvalFn = match kind {
        "effect.collision" => |a| {
            // the road and pavements; the cars are the runtime's
            let p = a.v3(0);
            let h = ground_height(p[0]);
            let hit = p[1] <= h;
            let landed = hit && h - p[1] <= 0.5;
            vec![
                f(if hit { 1.0 } else { 0.0 }),
                f(h),
                f(if landed { 1.0 } else { 0.0 }),
            ]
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
        _ => return None,
    };
    Some(e)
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
