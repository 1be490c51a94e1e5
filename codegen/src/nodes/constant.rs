//! The WGSL of the constant nodes (`graph/src/nodes/constant.rs` defines them).

use super::prelude::*;

/// The code of a node of this file's kinds; `None` for another kind (or
/// one whose code the compiler writes).
pub(super) fn emit(def: &NodeDef, _node: &Node, _t: ValueType, a: &[String]) -> Option<NodeCode> {
    Some(match def.kind {
        "const.float" | "const.vec2" | "const.vec3" | "const.color" | "const.vec4" => {
            single(def, a[0].clone())
        }
        _ => return None,
    })
}
