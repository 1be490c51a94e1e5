//! The WGSL of the utility nodes (`graph/src/nodes/utility.rs` defines them).

use super::prelude::*;

/// The code of a node of this file's kinds; `None` for another kind (or
/// one whose code the compiler writes).
pub(super) fn emit(def: &NodeDef, _node: &Node, _t: ValueType, a: &[String]) -> Option<NodeCode> {
    Some(match def.kind {
        // linked through before analysis; alone it passes its literal on
        rainforge_graph::library::REROUTE => single(def, a[0].clone()),
        _ => return None,
    })
}
