//! The WGSL of the vector nodes (`graph/src/nodes/vector.rs` defines them).

use super::prelude::*;

/// The code of a node of this file's kinds; `None` for another kind (or
/// one whose code the compiler writes).
pub(super) fn emit(def: &NodeDef, _node: &Node, t: ValueType, a: &[String]) -> Option<NodeCode> {
    Some(match def.kind {
        "vector.dot" if t == ValueType::F32 => single(def, format!("{} * {}", a[0], a[1])),
        "vector.dot" => single(def, format!("dot({}, {})", a[0], a[1])),
        "vector.normalize" if t == ValueType::F32 => single(def, format!("sign({})", a[0])),
        "vector.normalize" => single(def, format!("normalize({})", a[0])),
        "vector.length" => single(def, format!("length({})", a[0])),
        "vector.split" if t == ValueType::F32 => fields(def, a[0].clone(), &["", "", "", ""]),
        "vector.split" => fields(def, a[0].clone(), &[".x", ".y", ".z", ".w"]),
        "vector.combine" => fields(
            def,
            format!("vec4<f32>({}, {}, {}, {})", a[0], a[1], a[2], a[3]),
            &[".xy", ".xyz", ""],
        ),
        "vector.cross" => single(def, format!("cross({}, {})", a[0], a[1])),
        _ => return None,
    })
}
