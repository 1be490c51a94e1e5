//! The call of a function graph.
//!
//! Each node's definition (ports, defaults, ranges, docs) in [`definitions`],
//! what it computes on the CPU in [`eval`], keyed by kind; its WGSL is in
//! `codegen/src/nodes/function.rs`.

use super::build::*;

pub(super) fn definitions() -> Vec<NodeDef> {
    vec![
        node(FUNCTION_CALL, "Function", Function, "Calls a function graph (its own .ron file, named by path relative to this graph's file): its inputs are the function's parameters, its outputs the function's outputs. The code generator writes the function once, as a WGSL function, however many nodes call it.")
            .s("path", SettingKind::FunctionPath, Setting::Text(String::new()), "The function graph file, relative to this graph's file.")
            .only(SURFACE).0,
    ]
}

/// What each kind of this file computes.
pub(super) fn eval(kind: &str) -> Option<EvalFn> {
    let e: EvalFn = match kind {
        // evaluated through its function's nodes, inlined (crate::function::inline)
        crate::definition::FUNCTION_CALL => |_| Vec::new(),
        _ => return None,
    };
    Some(e)
}
