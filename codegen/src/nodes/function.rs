//! The WGSL of the function nodes (`graph/src/nodes/function.rs` defines them).

use super::prelude::*;

/// The code of a node of this file's kinds; `None` for another kind (or
/// one whose code the compiler writes).
pub(super) fn emit(def: &NodeDef, _node: &Node, _t: ValueType, a: &[String]) -> Option<NodeCode> {
    let s = SURFACE;
    Some(match def.kind {
        // a call of a function graph, written once as a WGSL function
        rainforge_graph::library::FUNCTION_CALL => {
            let name = def.function?;
            let mut args = vec![s.to_string()];
            args.extend(a.iter().cloned());
            NodeCode {
                expr: format!("{name}({})", args.join(", ")),
                access: def
                    .outputs
                    .iter()
                    .map(|o| {
                        (
                            o.name,
                            format!(".{}", rainforge_graph::function::output_field(o.name)),
                        )
                    })
                    .collect(),
                helper: None,
                texture: None,
            }
        }
        _ => return None,
    })
}
