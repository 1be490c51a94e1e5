//! The WGSL of the force nodes (`graph/src/nodes/force.rs` defines them).

use super::prelude::*;

/// The code of a node of this file's kinds; `None` for another kind (or
/// one whose code the compiler writes).
pub(super) fn emit(def: &NodeDef, node: &Node, _t: ValueType, a: &[String]) -> Option<NodeCode> {
    let s = SURFACE;
    Some(match def.kind {
        "effect.collision" => {
            let cars = def.text_setting(node, "with") != "ground";
            call(def, "rf_collision", &[a[0].clone(), cars.to_string()])
        }
        "force.gravity" => single(
            def,
            format!("{} - vec3<f32>(0.0f, {} * {s}.dt, 0.0f)", a[0], a[1]),
        ),
        "force.drag" => NodeCode {
            helper: Some("rf_drag"),
            ..single(
                def,
                format!("rf_drag({}, {}, {}, {s}.dt)", a[0], a[1], a[2]),
            )
        },
        _ => return None,
    })
}
