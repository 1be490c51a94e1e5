//! Arithmetic and the WGSL built-ins, per component.
//!
//! Each node's definition (ports, defaults, ranges, docs) in [`definitions`],
//! what it computes on the CPU in [`eval`], keyed by kind; its WGSL is in
//! `codegen/src/nodes/math.rs`.

use super::build::*;

pub(super) fn definitions() -> Vec<NodeDef> {
    vec![
        binary("math.add", "Add", 0.0, 0.0, "a + b."),
        binary("math.sub", "Subtract", 0.0, 0.0, "a - b."),
        binary("math.mul", "Multiply", 1.0, 1.0, "a * b, per component."),
        binary("math.div", "Divide", 1.0, 1.0, "a / b, per component."),
        binary(
            "math.min",
            "Minimum",
            0.0,
            0.0,
            "The smaller of a and b, per component.",
        ),
        binary(
            "math.max",
            "Maximum",
            0.0,
            0.0,
            "The larger of a and b, per component.",
        ),
        binary(
            "math.pow",
            "Power",
            1.0,
            1.0,
            "a raised to the power b (a should be non-negative).",
        ),
        binary(
            "math.step",
            "Step",
            0.5,
            0.0,
            "0 where b < a (the edge), else 1.",
        ),
        node(
            "math.lerp",
            "Lerp",
            Math,
            "Linear interpolation a + (b - a) * t (WGSL mix).",
        )
        .i("a", T, f(0.0), "Value at t = 0.")
        .i("b", T, f(1.0), "Value at t = 1.")
        .r("t", T, f(0.5), (0.0, 1.0), "Blend factor.")
        .o("out", OT, "Interpolated value.")
        .0,
        node("math.clamp", "Clamp", Math, "x limited to [lo, hi].")
            .i("x", T, f(0.0), "Input value.")
            .i("lo", T, f(0.0), "Lower bound.")
            .i("hi", T, f(1.0), "Upper bound.")
            .o("out", OT, "Clamped value.")
            .rule(ConstRule::NotAbove { lo: "lo", hi: "hi" })
            .0,
        unary("math.saturate", "Saturate", "x clamped to [0, 1]."),
        unary("math.one_minus", "One minus", "1 - x."),
        unary("math.abs", "Absolute", "|x|, per component."),
        unary("math.negate", "Negate", "-x."),
        unary(
            "math.floor",
            "Floor",
            "The largest integer not above x, per component.",
        ),
        unary("math.fract", "Fraction", "x - floor(x), per component."),
        unary(
            "math.sqrt",
            "Square root",
            "The square root of x (x should be non-negative).",
        ),
        unary("math.sin", "Sine", "sin(x), x in radians."),
        unary("math.cos", "Cosine", "cos(x), x in radians."),
        node(
            "math.smoothstep",
            "Smoothstep",
            Math,
            "Hermite step from 0 at edge0 to 1 at edge1.",
        )
        .i("edge0", T, f(0.0), "Where the step starts.")
        .i("edge1", T, f(1.0), "Where the step ends.")
        .i("x", T, f(0.5), "Input value.")
        .o("out", OT, "Smoothed step.")
        .rule(ConstRule::Below {
            lo: "edge0",
            hi: "edge1",
        })
        .0,
        node(
            "math.remap",
            "Remap",
            Math,
            "Maps x linearly from [in_min, in_max] to [out_min, out_max] (not clamped).",
        )
        .i("x", T, f(0.5), "Input value.")
        .i("in_min", T, f(0.0), "Input range start.")
        .i(
            "in_max",
            T,
            f(1.0),
            "Input range end (must differ from in_min).",
        )
        .i("out_min", T, f(0.0), "Output range start.")
        .i("out_max", T, f(1.0), "Output range end.")
        .o("out", OT, "Remapped value.")
        .helper()
        .0,
    ]
}

/// What each kind of this file computes.
pub(super) fn eval(kind: &str) -> Option<EvalFn> {
    let e: EvalFn = match kind {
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
        _ => return None,
    };
    Some(e)
}

fn remap(x: f32, in_min: f32, in_max: f32, out_min: f32, out_max: f32) -> f32 {
    out_min + (x - in_min) / (in_max - in_min) * (out_max - out_min)
}
