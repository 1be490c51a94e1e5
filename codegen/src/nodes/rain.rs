//! The WGSL of the rain nodes (`graph/src/nodes/rain.rs` defines them).

use super::prelude::*;

/// The code of a node of this file's kinds; `None` for another kind (or
/// one whose code the compiler writes).
pub(super) fn emit(def: &NodeDef, node: &Node, _t: ValueType, a: &[String]) -> Option<NodeCode> {
    let s = SURFACE;
    Some(match def.kind {
        "rain.terminal_velocity" => call(def, "rf_terminal_velocity", a),
        "rain.drop_diameter" => {
            let flux = def.text_setting(node, "weight") != "number";
            NodeCode {
                helper: Some("rf_rain"),
                ..single(def, format!("rf_drop_diameter({}, {flux})", a.join(", ")))
            }
        }
        "rain.drop_flux" => NodeCode {
            helper: Some("rf_rain"),
            ..single(def, format!("rf_drop_flux({})", a.join(", ")))
        },
        "rain.drop_density" => NodeCode {
            helper: Some("rf_rain"),
            ..single(def, format!("rf_drop_density({})", a.join(", ")))
        },
        "rain.container" => {
            let mut args = a.to_vec();
            args.push(format!("{s}.camera"));
            call(def, "rf_rain_container", &args)
        }
        "rain.drop_radiance" => call(def, "rf_drop_radiance", a),
        "rain.lod" => {
            let mut args = a.to_vec();
            args.push(format!("{s}.camera"));
            call(def, "rf_rain_lod", &args)
        }
        "rain.splash_fraction" => call(def, "rf_splash_fraction", a),
        "rain.extinction" => single(def, "fx.surface.x".into()),
        "spray.water" => call(def, "rf_spray_water", a),
        "light.glow" => {
            let mut args = a.to_vec();
            args.push(format!("{s}.camera.position"));
            call(def, "rf_glow", &args)
        }
        _ => return None,
    })
}
