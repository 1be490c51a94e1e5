//! The WGSL of the field nodes (`graph/src/nodes/field.rs` defines them).

use super::prelude::*;

/// The code of a node of this file's kinds; `None` for another kind (or
/// one whose code the compiler writes).
pub(super) fn emit(def: &NodeDef, node: &Node, t: ValueType, a: &[String]) -> Option<NodeCode> {
    let seed = || format!("{}u", def.int_setting(node, "seed"));
    let s = SURFACE;
    Some(match def.kind {
        "field.uv" => single(def, format!("{s}.uv")),
        "field.image" => call(
            def,
            "rf_field_image",
            &[
                crate::emit::image_var(node.id.0),
                format!("{s}.uv"),
                a[0].clone(),
                a[1].clone(),
                a[2].clone(),
                match def.text_setting(node, "tiling").as_str() {
                    "clamp" => "1u",
                    "mirror" => "2u",
                    _ => "0u",
                }
                .into(),
            ],
        ),
        "field.noise" => call(
            def,
            "rf_tiled_fbm",
            &[
                format!("{s}.uv + {}", a[0]),
                format!("rf_period({})", a[1]),
                format!("{}", def.int_setting(node, "octaves")),
                a[2].clone(),
                format!("rf_field_seed({s}.seed, {})", seed()),
                if def.text_setting(node, "basis") == "value" {
                    "1u"
                } else {
                    "0u"
                }
                .into(),
            ],
        ),
        "field.gradient" => {
            let uv = format!("({s}.uv + {})", a[0]);
            let expr = match def.text_setting(node, "shape").as_str() {
                "ramp_u" => format!("1.0 - 2.0 * abs(fract({uv}.x) - 0.5)"),
                "ramp_v" => format!("1.0 - 2.0 * abs(fract({uv}.y) - 0.5)"),
                "square" => {
                    format!("2.0 * max(abs(fract({uv}.x) - 0.5), abs(fract({uv}.y) - 0.5))")
                }
                _ => format!("2.0 * length(fract({uv}) - 0.5)"),
            };
            single(def, expr)
        }
        // generators: the warped texel, their scalar inputs, their seed
        "field.wheel_paths" | "field.patches" | "field.bricks" => {
            let mut args = vec![format!("{s}.uv + {}", a[0])];
            args.extend(a[1..].iter().cloned());
            args.push(format!("rf_field_seed({s}.seed, {})", seed()));
            let helper = match def.kind {
                "field.wheel_paths" => "rf_field_wheel_paths",
                "field.patches" => "rf_field_patches",
                _ => "rf_field_bricks",
            };
            call(def, helper, &args)
        }
        "field.levels" => {
            let ty = t.wgsl();
            single(
                def,
                format!(
                    "mix({ty}({o0}), {ty}({o1}), pow(clamp(({x} - {ty}({i0})) / max({i1} - {i0}, 1e-6), {ty}(0.0), {ty}(1.0)), {ty}(1.0 / max({g}, 1e-3))))",
                    x = a[0],
                    i0 = a[1],
                    i1 = a[2],
                    g = a[3],
                    o0 = a[4],
                    o1 = a[5]
                ),
            )
        }
        "field.histogram_scan" => {
            let ty = t.wgsl();
            single(
                def,
                format!(
                    "clamp(({x} - {ty}((1.0 - {p}) - 0.5 * (1.0 - {c}))) / max(1.0 - {c}, 1e-4), {ty}(0.0), {ty}(1.0))",
                    x = a[0],
                    p = a[1],
                    c = a[2]
                ),
            )
        }
        "field.curves" => {
            let smooth = def.text_setting(node, "interpolation") == "smooth";
            let one = |x: &str| {
                format!(
                    "rf_field_curve({x}, {}, {}, {}, {}, {}, {smooth})",
                    a[1], a[2], a[3], a[4], a[5]
                )
            };
            let n = t.components();
            let expr = if n == 1 {
                one(&a[0])
            } else {
                let parts: Vec<String> = ["x", "y", "z", "w"][..n]
                    .iter()
                    .map(|c| one(&format!("{}.{c}", a[0])))
                    .collect();
                format!("{}({})", t.wgsl(), parts.join(", "))
            };
            NodeCode {
                expr,
                ..call(def, "rf_field_curve", a)
            }
        }
        "field.blend" => {
            let ty = t.wgsl();
            let (b, l) = (&a[0], &a[1]);
            let one = format!("{ty}(1.0)");
            let mixed = match def.text_setting(node, "mode").as_str() {
                "multiply" => format!("{b} * {l}"),
                "screen" => format!("{one} - ({one} - {b}) * ({one} - {l})"),
                "overlay" => format!(
                    "select({one} - 2.0 * ({one} - {b}) * ({one} - {l}), 2.0 * {b} * {l}, {b} < {ty}(0.5))"
                ),
                "add" => format!("{b} + {l}"),
                "subtract" => format!("{b} - {l}"),
                "lighten" => format!("max({b}, {l})"),
                "darken" => format!("min({b}, {l})"),
                _ => l.clone(),
            };
            single(def, format!("mix({b}, {mixed}, {})", a[2]))
        }
        "field.blur" => filter(
            t,
            "rf_field_blur",
            format!("rf_field_blur({}, {s}.id, {})", a[0], a[1]),
        ),
        "field.transform" => filter(
            t,
            "rf_field_transform",
            format!(
                "rf_field_transform({}, {s}.uv, {}, {}, {}, {})",
                a[0],
                a[1],
                a[2],
                a[3],
                def.text_setting(node, "mode") != "free"
            ),
        ),
        "field.warp" => filter(
            t,
            "rf_field_bilinear",
            format!("rf_field_bilinear({}, {s}.uv + {} * {})", a[0], a[2], a[1]),
        ),
        "field.directional_blur" => filter(
            t,
            "rf_field_directional_blur",
            format!(
                "rf_field_directional_blur({}, {s}.uv, {}, {})",
                a[0], a[1], a[2]
            ),
        ),
        "field.slope_blur" => filter(
            t,
            "rf_field_slope_blur",
            format!("rf_field_slope_blur({}, {s}.uv, {} * {})", a[0], a[1], a[2]),
        ),
        "field.edge_detect" => filter(
            t,
            "rf_field_edge_detect",
            format!("rf_field_edge_detect({}, {s}.id, {})", a[0], a[1]),
        ),
        "field.morphology" => filter(
            t,
            "rf_field_morphology",
            format!(
                "rf_field_morphology({}, {s}.id, {}, {})",
                a[0],
                a[1],
                def.text_setting(node, "mode") == "erode"
            ),
        ),
        "field.distance" => NodeCode {
            expr: format!("rf_field_distance({}, {s}.id, {})", a[0], a[1]),
            ..call(def, "rf_field_distance", a)
        },
        "field.normal" => call(
            def,
            "rf_field_normal",
            &[a[0].clone(), format!("{s}.id"), a[1].clone()],
        ),
        "field.cells" => call(
            def,
            "rf_tiled_cells",
            &[
                format!("{s}.uv + {}", a[0]),
                format!("rf_period({})", a[1]),
                a[2].clone(),
                format!("rf_field_seed({s}.seed, {})", seed()),
            ],
        ),
        _ => return None,
    })
}
