//! The WGSL of the noise nodes (`graph/src/nodes/noise.rs` defines them).

use super::prelude::*;

/// The code of a node of this file's kinds; `None` for another kind (or
/// one whose code the compiler writes).
pub(super) fn emit(def: &NodeDef, node: &Node, _t: ValueType, a: &[String]) -> Option<NodeCode> {
    let seed = || format!("{}u", def.int_setting(node, "seed"));
    Some(match def.kind {
        "noise.value" => call(
            def,
            "rf_value_noise",
            &[format!("{} * {}", a[0], a[1]), seed()],
        ),
        "noise.gradient" => call(
            def,
            "rf_gradient_noise",
            &[format!("{} * {}", a[0], a[1]), seed()],
        ),
        "noise.fbm" => {
            let helper = if def.text_setting(node, "basis") == "value" {
                "rf_fbm_value"
            } else {
                "rf_fbm_gradient"
            };
            let octaves = format!("{}", def.int_setting(node, "octaves"));
            call(
                def,
                helper,
                &[
                    format!("{} * {}", a[0], a[1]),
                    octaves,
                    a[2].clone(),
                    a[3].clone(),
                    seed(),
                ],
            )
        }
        "noise.cellular" => call(
            def,
            "rf_cellular",
            &[format!("{} * {}", a[0], a[1]), a[2].clone(), seed()],
        ),
        _ => return None,
    })
}
