//! The WGSL of the lens nodes (`graph/src/nodes/lens.rs` defines them).

use super::prelude::*;

/// The code of a node of this file's kinds; `None` for another kind (or
/// one whose code the compiler writes).
pub(super) fn emit(def: &NodeDef, _node: &Node, _t: ValueType, a: &[String]) -> Option<NodeCode> {
    let s = SURFACE;
    Some(match def.kind {
        "lens.glass" => {
            let mut args = a.to_vec();
            args.push(format!("{s}.camera"));
            args.push(format!("{s}.weather.wind"));
            call(def, "rf_lens_glass", &args)
        }
        "lens.impacts" => call(def, "rf_lens_impacts", a),
        "lens.slide" => call(def, "rf_lens_slide", a),
        "lens.wiper" => call(def, "rf_lens_wiper", a),
        "lens.defocus" => single(
            def,
            format!(
                "max({}, 0.0f) * 0.001f * abs(1.0f - {} / max({}, 0.001f))",
                a[0], a[2], a[1]
            ),
        ),
        // the merge stage marks a drop that took others in at this step
        rainforge_graph::nodes::LENS_MERGE => single(
            def,
            format!("select(0.0f, 1.0f, {s}.particle.pad1 == {s}.step + 1u)"),
        ),
        _ => return None,
    })
}
