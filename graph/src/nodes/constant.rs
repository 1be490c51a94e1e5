//! Constant values.
//!
//! Each node's definition (ports, defaults, ranges, docs) in [`definitions`],
//! what it computes on the CPU in [`eval`], keyed by kind; its WGSL is in
//! `codegen/src/nodes/constant.rs`.

use super::build::*;

pub(super) fn definitions() -> Vec<NodeDef> {
    vec![
        node(
            "const.float",
            "Float",
            Constant,
            "A constant number. Also passes through a connected value.",
        )
        .i("value", F, f(0.0), "The value.")
        .o("out", OF, "The value.")
        .0,
        node("const.vec2", "Vector 2", Constant, "A constant 2-vector.")
            .i("value", V2, vec2(0.0, 0.0), "The value.")
            .o("out", OV2, "The value.")
            .0,
        node("const.vec3", "Vector 3", Constant, "A constant 3-vector.")
            .i("value", V3, vec3(0.0, 0.0, 0.0), "The value.")
            .o("out", OV3, "The value.")
            .0,
        node(
            "const.color",
            "Colour",
            Constant,
            "A constant linear RGB colour.",
        )
        .color("value", vec3(0.5, 0.5, 0.5), "The colour (linear RGB).")
        .o("out", OV3, "The colour.")
        .0,
        node("const.vec4", "Vector 4", Constant, "A constant 4-vector.")
            .i(
                "value",
                PortType::Fixed(ValueType::Vec4),
                Value::Vec4([0.0; 4]),
                "The value.",
            )
            .o("out", OV4, "The value.")
            .0,
    ]
}

/// What each kind of this file computes.
pub(super) fn eval(kind: &str) -> Option<EvalFn> {
    let e: EvalFn = match kind {
        "const.float" | "const.vec2" | "const.vec3" | "const.color" | "const.vec4" => {
            |a| vec![a.inputs[0]]
        }
        _ => return None,
    };
    Some(e)
}
