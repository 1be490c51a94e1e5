//! The WGSL of the normal nodes (`graph/src/nodes/normal.rs` defines them).

use super::prelude::*;

/// The code of a node of this file's kinds; `None` for another kind (or
/// one whose code the compiler writes).
pub(super) fn emit(def: &NodeDef, _node: &Node, _t: ValueType, a: &[String]) -> Option<NodeCode> {
    Some(match def.kind {
        "normal.from_height" => call(def, "rf_height_to_normal", a),
        "normal.blend_udn" => call(def, "rf_normal_blend_udn", a),
        "normal.strength" => call(def, "rf_normal_strength", a),
        _ => return None,
    })
}
