//! The WGSL of the water nodes (`graph/src/nodes/water.rs` defines them).

use super::prelude::*;

/// The code of a node of this file's kinds; `None` for another kind (or
/// one whose code the compiler writes).
pub(super) fn emit(def: &NodeDef, _node: &Node, _t: ValueType, a: &[String]) -> Option<NodeCode> {
    let s = SURFACE;
    Some(match def.kind {
        "water.ambient" => NodeCode {
            expr: format!(
                "rf_water_ambient({s}.world_position, {s}.time, {s}.weather.wind, {})",
                a.join(", ")
            ),
            ..call(def, "rf_water_ambient", a)
        },
        "water.ripples" => NodeCode {
            expr: format!("rf_water_ripples({s}.world_position, {})", a.join(", ")),
            ..call(def, "rf_water_ripples", a)
        },
        "water.waves" => NodeCode {
            expr: format!("rf_water_waves({s}.world_position, {})", a.join(", ")),
            ..call(def, "rf_water_waves", a)
        },
        _ => return None,
    })
}
