//! The WGSL of the texture nodes (`graph/src/nodes/texture.rs` defines them).

use super::prelude::*;

/// The code of a node of this file's kinds; `None` for another kind (or
/// one whose code the compiler writes).
pub(super) fn emit(def: &NodeDef, node: &Node, _t: ValueType, a: &[String]) -> Option<NodeCode> {
    Some(match def.kind {
        "texture.sample" => {
            let name = def.text_setting(node, "texture");
            NodeCode {
                expr: format!("textureSample({}, {SAMPLER}, {})", texture_var(&name), a[0]),
                access: vec![
                    ("rgba", String::new()),
                    ("rgb", ".rgb".into()),
                    ("a", ".a".into()),
                ],
                helper: None,
                texture: Some(name),
            }
        }
        _ => return None,
    })
}
