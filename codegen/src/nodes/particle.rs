//! The WGSL of the particle nodes (`graph/src/nodes/particle.rs` defines them).

use super::prelude::*;

/// The code of a node of this file's kinds; `None` for another kind (or
/// one whose code the compiler writes).
pub(super) fn emit(def: &NodeDef, node: &Node, _t: ValueType, _a: &[String]) -> Option<NodeCode> {
    let seed = || format!("{}u", def.int_setting(node, "seed"));
    let s = SURFACE;
    Some(match def.kind {
        // ---- effects: `surface` is the context's EffectInput
        "particle.attributes" => call(def, "rf_particle_attributes", &[format!("{s}.particle")]),
        "particle.lod" => {
            let mut args = _a.to_vec();
            args.push(format!("{s}.camera.position"));
            call(def, "rf_particle_lod", &args)
        }
        "particle.random" => {
            let salt = if def.text_setting(node, "vary") == "step" {
                format!("{s}.step + 1u")
            } else {
                "0x9e3779b9u".to_string()
            };
            NodeCode {
                expr: format!("rf_random4({}, {s}.particle.id, {salt})", seed()),
                access: vec![("value", ".x".into()), ("vector", ".yzw".into())],
                helper: Some("rf_random4"),
                texture: None,
            }
        }
        "particle.event" => fields(
            def,
            format!("{s}.event"),
            &[".position", ".velocity", ".size", ".custom", ".from_event"],
        ),
        "particle.source" => fields(
            def,
            format!("{s}.source"),
            &[
                ".position.xyz",
                ".velocity.xyz",
                ".velocity.w",
                ".direction.xyz",
                ".outward.xyz",
                ".direction.w",
                ".position.w",
                ".water.x",
                ".water.y",
                ".light.rgb",
                ".light.w",
                ".outward.w",
            ],
        ),
        _ => return None,
    })
}
