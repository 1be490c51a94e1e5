//! The WGSL of the input nodes (`graph/src/nodes/input.rs` defines them).

use super::*;

/// The code of a node of this file's kinds; `None` for another kind (or
/// one whose code the compiler writes).
pub(super) fn emit(def: &NodeDef, node: &Node, _t: ValueType, _a: &[String]) -> Option<NodeCode> {
    let s = SURFACE;
    Some(match def.kind {
        "input.uv" => single(def, format!("{s}.uv")),
        "input.world_position" => single(def, format!("{s}.world_position")),
        "input.normal" => single(def, format!("{s}.normal")),
        "input.view_dir" => single(def, format!("{s}.view_dir")),
        "input.time" => single(def, format!("{s}.time")),
        "input.weather" => fields(
            def,
            format!("{s}.weather"),
            &[".rain_rate", ".wetness", ".water_level", ".wind"],
        ),
        "input.parameter" => single(
            def,
            format!("{PARAMS}.{}", param_field(&def.text_setting(node, "name"))),
        ),
        "effect.delta_time" => single(def, format!("{s}.dt")),
        "effect.camera" => fields(
            def,
            format!("{s}.camera"),
            &[".position", ".forward", ".right", ".velocity", ".exposure"],
        ),
        _ => return None,
    })
}
