//! The WGSL of the output nodes (`graph/src/nodes/output.rs` defines them).

use super::prelude::*;

/// The code of a node of this file's kinds; `None` for another kind (or
/// one whose code the compiler writes).
pub(super) fn emit(def: &NodeDef, _node: &Node, t: ValueType, a: &[String]) -> Option<NodeCode> {
    Some(match def.kind {
        // a function's output: the value its function returns
        rainforge_graph::library::FUNCTION_OUTPUT => single(def, a[0].clone()),
        // an output the pass function returns beside its root's
        rainforge_graph::library::FIELD_OUTPUT => NodeCode {
            expr: crate::field_contract::texel_of(&a[0], t),
            access: Vec::new(),
            helper: None,
            texture: None,
        },
        _ => return None,
    })
}
