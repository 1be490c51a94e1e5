//! The WGSL of the road nodes (`graph/src/nodes/road.rs` defines them).

use super::prelude::*;

/// The code of a node of this file's kinds; `None` for another kind (or
/// one whose code the compiler writes).
pub(super) fn emit(def: &NodeDef, _node: &Node, _t: ValueType, a: &[String]) -> Option<NodeCode> {
    Some(match def.kind {
        "road.lane_markings" => call(def, "rf_lane_markings", a),
        "road.rut_profile" => call(def, "rf_rut_profile", a),
        _ => return None,
    })
}
