//! The WGSL of the math nodes (`graph/src/nodes/math.rs` defines them).

use super::prelude::*;

/// The code of a node of this file's kinds; `None` for another kind (or
/// one whose code the compiler writes).
pub(super) fn emit(def: &NodeDef, _node: &Node, t: ValueType, a: &[String]) -> Option<NodeCode> {
    Some(match def.kind {
        "math.add" => single(def, format!("{} + {}", a[0], a[1])),
        "math.sub" => single(def, format!("{} - {}", a[0], a[1])),
        "math.mul" => single(def, format!("{} * {}", a[0], a[1])),
        "math.div" => single(def, format!("{} / {}", a[0], a[1])),
        "math.min" => single(def, format!("min({}, {})", a[0], a[1])),
        "math.max" => single(def, format!("max({}, {})", a[0], a[1])),
        "math.pow" => single(def, format!("pow({}, {})", a[0], a[1])),
        "math.step" => single(def, format!("step({}, {})", a[0], a[1])),
        "math.lerp" => single(def, format!("mix({}, {}, {})", a[0], a[1], a[2])),
        "math.clamp" => single(def, format!("clamp({}, {}, {})", a[0], a[1], a[2])),
        "math.saturate" => single(def, format!("saturate({})", a[0])),
        "math.one_minus" => single(def, format!("1.0f - {}", a[0])),
        "math.abs" => single(def, format!("abs({})", a[0])),
        "math.negate" => single(def, format!("-{}", a[0])),
        "math.floor" => single(def, format!("floor({})", a[0])),
        "math.fract" => single(def, format!("fract({})", a[0])),
        "math.sqrt" => single(def, format!("sqrt({})", a[0])),
        "math.sin" => single(def, format!("sin({})", a[0])),
        "math.cos" => single(def, format!("cos({})", a[0])),
        "math.smoothstep" => single(def, format!("smoothstep({}, {}, {})", a[0], a[1], a[2])),
        // a helper, so that no operator combines two literal arguments into
        // a constant expression that could overflow
        "math.remap" => call(def, REMAP_HELPERS[t.components() - 1], a),
        _ => return None,
    })
}
