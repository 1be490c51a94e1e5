//! Texture samples of the runtime's bindings.
//!
//! Each node's definition (ports, defaults, ranges, docs) in [`definitions`],
//! what it computes on the CPU in [`eval`], keyed by kind; its WGSL is in
//! `codegen/src/nodes/texture.rs`.

use super::build::*;

pub(super) fn definitions() -> Vec<NodeDef> {
    vec![
        node(
            "texture.sample",
            "Texture sample",
            Texture,
            "Samples a 2D texture bound by the runtime with a repeating linear sampler.",
        )
        .i("uv", V2, vec2(0.0, 0.0), "Coordinates.")
        .s(
            "texture",
            SettingKind::TextureName,
            Setting::Text("albedo".into()),
            "Name of the texture binding.",
        )
        .o("rgba", OV4, "Colour and alpha.")
        .o("rgb", OV3, "Colour.")
        .o("a", OF, "Alpha.")
        .only(SURFACE)
        .0,
    ]
}

/// What each kind of this file computes.
pub(super) fn eval(kind: &str) -> Option<EvalFn> {
    let e: EvalFn = match kind {
        "texture.sample" => |a| {
            let c = a.textures.sample(&a.text_setting("texture"), a.v2(0));
            vec![Value::Vec4(c), v3([c[0], c[1], c[2]]), f(c[3])]
        },
        _ => return None,
    };
    Some(e)
}
