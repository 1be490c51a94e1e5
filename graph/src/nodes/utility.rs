//! Layout helpers that pass values on.
//!
//! Each node's definition (ports, defaults, ranges, docs) in [`definitions`],
//! what it computes on the CPU in [`eval`], keyed by kind; its WGSL is in
//! `codegen/src/nodes/utility.rs`.

use super::build::*;

pub(super) fn definitions() -> Vec<NodeDef> {
    vec![
        node(REROUTE, "Reroute", Utility, "A dot on a wire that passes its value on unchanged, to route wires tidily. The code generator links through it: it writes no code.")
            .i("in", T, f(0.0), "The value.")
            .o("out", OT, "The same value.").only(&Stage::EVERY).0,
    ]
}

/// What each kind of this file computes.
pub(super) fn eval(kind: &str) -> Option<EvalFn> {
    let e: EvalFn = match kind {
        crate::definition::REROUTE => |a| a.inputs.to_vec(),
        _ => return None,
    };
    Some(e)
}
