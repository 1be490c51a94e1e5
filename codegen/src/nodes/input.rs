//! The WGSL of the input nodes (`graph/src/nodes/input.rs` defines them).

use super::prelude::*;

/// The code of a node of this file's kinds; `None` for another kind (or
/// one whose code the compiler writes).
pub(super) fn emit(def: &NodeDef, node: &Node, _t: ValueType, _a: &[String]) -> Option<NodeCode> {
    let s = SURFACE;
    Some(match def.kind {
        "input.uv" => single(def, format!("{s}.uv")),
        "input.world_position" => single(def, format!("{s}.world_position")),
        "input.normal" => single(def, format!("{s}.normal")),
        "input.view_dir" => single(def, format!("{s}.view_dir")),
        "input.surface" => NodeCode {
            expr: format!("rf_surface({s}.uv)"),
            ..call(def, "rf_surface", &[])
        },
        "input.sheltered" => NodeCode {
            expr: format!("rf_sheltered({s}.world_position, {s}.normal)"),
            ..call(def, "rf_sheltered", &[])
        },
        "input.time" => single(def, format!("{s}.time")),
        // a member of the contracts' Weather per output: both are the
        // weather block's fields (a test holds the WGSL structs to them)
        "input.weather" => {
            let access: Vec<String> = def.outputs.iter().map(|o| format!(".{}", o.name)).collect();
            let access: Vec<&str> = access.iter().map(String::as_str).collect();
            fields(def, format!("{s}.weather"), &access)
        }
        "input.parameter" => single(
            def,
            format!("{PARAMS}.{}", param_field(&def.text_setting(node, "name"))),
        ),
        "effect.delta_time" => single(def, format!("{s}.dt")),
        "effect.camera" => fields(
            def,
            format!("{s}.camera"),
            &[".position", ".forward", ".right", ".velocity", ".exposure"],
        ),
        _ => return None,
    })
}

#[cfg(test)]
mod tests {
    use rainforge_graph::ValueType;
    use rainforge_graph::weather::FIELDS;

    /// The members of struct `name` in `wgsl`, with their WGSL types.
    fn members(wgsl: &str, name: &str) -> Vec<(String, String)> {
        let module = naga::front::wgsl::parse_str(wgsl).expect("the prelude parses");
        let (_, ty) = module
            .types
            .iter()
            .find(|(_, t)| t.name.as_deref() == Some(name))
            .unwrap_or_else(|| panic!("no struct {name}"));
        let naga::TypeInner::Struct { members, .. } = &ty.inner else {
            panic!("{name} is not a struct");
        };
        members
            .iter()
            .map(|m| {
                let t = match &module.types[m.ty].inner {
                    naga::TypeInner::Scalar(_) => "f32".to_string(),
                    naga::TypeInner::Vector { size, .. } => format!("vec{}<f32>", *size as u8),
                    other => format!("{other:?}"),
                };
                (m.name.clone().unwrap_or_default(), t)
            })
            .collect()
    }

    #[test]
    fn both_contracts_weather_structs_are_the_declared_block() {
        let want: Vec<(String, String)> = FIELDS
            .iter()
            .map(|f| (f.name.to_string(), f.ty.wgsl().to_string()))
            .collect();
        assert!(
            FIELDS
                .iter()
                .all(|f| matches!(f.ty, ValueType::F32 | ValueType::Vec2))
        );
        for (what, prelude) in [
            (
                "material",
                format!("{}\nfn main_() {{}}", crate::contract::PRELUDE),
            ),
            (
                "effect",
                format!("{}\nfn main_() {{}}", crate::effect_contract::PRELUDE),
            ),
        ] {
            assert_eq!(
                members(&prelude, "Weather"),
                want,
                "the {what} contract's Weather"
            );
        }
    }
}
