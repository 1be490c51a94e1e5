//! The WGSL of the wet nodes (`graph/src/nodes/wet.rs` defines them).

use super::prelude::*;

/// The code of a node of this file's kinds; `None` for another kind (or
/// one whose code the compiler writes).
pub(super) fn emit(def: &NodeDef, _node: &Node, _t: ValueType, a: &[String]) -> Option<NodeCode> {
    Some(match def.kind {
        "wet.darken_gloss" => call(def, "rf_wet_darken_gloss", a),
        "wet.porous" => call(def, "rf_wet_porous", a),
        "wet.film" => call(def, "rf_wet_film", a),
        "wet.puddle_mask" => call(def, "rf_puddle_mask", a),
        "wet.puddle_surface" => call(def, "rf_puddle_surface", a),
        "wet.fresnel_schlick" => call(def, "rf_fresnel_schlick", a),
        _ => return None,
    })
}
