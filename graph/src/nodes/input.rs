//! Nodes that read what the runtime gives a graph: surface coordinates, the weather, time, parameters, the camera and step of an effect.
//!
//! Each node's definition (ports, defaults, ranges, docs) in [`definitions`],
//! what it computes on the CPU in [`eval`], keyed by kind; its WGSL is in
//! `codegen/src/nodes/input.rs`.

use super::build::*;

pub(super) fn definitions() -> Vec<NodeDef> {
    vec![
        node("input.uv", "UV", Input, "Surface texture coordinates. On the road both are in metres: u across the road from the left kerb (0 to the road width), v along it.")
            .o("uv", OV2, "Texture coordinates.").only(SURFACE).0,
        node("input.world_position", "World position", Input, "Position of the shaded point in world space, metres (y up).")
            .o("position", OV3, "World-space position.").only(SURFACE).0,
        node("input.normal", "Normal", Input, "Geometric normal of the surface, world space, unit length.")
            .o("normal", OV3, "World-space normal.").only(SURFACE).0,
        node("input.view_dir", "View direction", Input, "Unit vector from the shaded point towards the camera, world space.")
            .o("view_dir", OV3, "Direction to the viewer.").only(SURFACE).0,
        node("input.surface", "Surface", Input, "The scene asset's own material where the graph is drawn: the glTF metallic-roughness factors times their textures at the asset's uv (base colour, roughness, metallic, normal map, emission). The wet layer darkens and glosses these by the weather; on the built-in street each surface carries its own.")
            .o("base_color", OV3, "Base colour, linear RGB.")
            .o("roughness", OF, "Perceptual roughness, 0 .. 1.")
            .o("metallic", OF, "Metalness, 0 .. 1.")
            .o("normal", OV3, "The normal map's normal, tangent space (0, 0, 1 where it has none).")
            .o("emission", OV3, "Emitted radiance, linear RGB (lamps and windows lit at night are dark by day).")
            .o("uv", OV2, "The asset's texture coordinates (planar, in metres, where it has none).")
            .only(SURFACE)
            .preview_note("glTF's default material: a surface's own shows in the live preview").0,
        node("input.sheltered", "Sheltered", Input, "How covered the point is from the rain: 0 in the open, 1 under a roof, balcony or awning, soft at the edge of a cover. From the runtime's rain-occlusion map (the scene seen along the rain's fall, which the wind tilts). The CPU reference and node previews see open sky (0).")
            .o("sheltered", OF, "0 open .. 1 under cover.")
            .only(SURFACE)
            .preview_note("open sky: the cover shows in the live preview").0,
        node("input.time", "Time", Input, "Animation time in seconds.")
            .o("time", OF, "Seconds.").0,
        // its outputs are the weather block's, as declared
        crate::weather::FIELDS.iter().fold(
            node("input.weather", "Weather", Input, "The weather block driven by the rain-control model: rain rate, surface wetness, water level and wind."),
            |b, f| b.o(f.name, OutputType::Fixed(f.ty), f.doc),
        ).0,
        node("input.parameter", "Parameter", Input, "Reads an exposed parameter of the graph; the runtime sets it as a uniform without recompiling.")
            .s("name", SettingKind::ParameterName, Setting::Text(String::new()), "Name of the exposed parameter.")
            .o("value", OutputType::Parameter, "The parameter's value.").only(&Stage::EVERY).0,
        node("effect.delta_time", "Delta time", Input, "The fixed simulation step, seconds.")
            .o("dt", OF, "Seconds per step.").only(SIMULATION).0,
        node("effect.camera", "Camera", Input, "The camera the effect is seen from: its position, its horizontal forward and right axes, its velocity and its exposure time.")
            .o("position", OV3, "World position, m.")
            .o("forward", OV3, "Horizontal unit vector along the view.")
            .o("right", OV3, "Horizontal unit vector to the right.")
            .o("velocity", OV3, "Velocity, m/s.")
            .o("exposure", OF, "Exposure time, s (motion blur of streaks).")
            .only(&Stage::EFFECT).0,
    ]
}

/// What each kind of this file computes.
pub(super) fn eval(kind: &str) -> Option<EvalFn> {
    let e: EvalFn = match kind {
        "input.uv" => |a| vec![v2(a.surface.uv)],
        "input.world_position" => |a| vec![v3(a.surface.world_position)],
        "input.normal" => |a| vec![v3(a.surface.normal)],
        "input.view_dir" => |a| vec![v3(a.surface.view_dir)],
        "input.surface" => |a| {
            let m = &a.surface.asset;
            vec![
                v3(m.base_color),
                f(m.roughness),
                f(m.metallic),
                v3(m.normal),
                v3(m.emission),
                v2(a.surface.uv),
            ]
        },
        // no scene on the CPU: the open sky
        "input.sheltered" => |_| vec![f(0.0)],
        "input.time" => |a| vec![f(a.surface.time)],
        "input.weather" => |a| a.surface.weather.values().to_vec(),
        "input.parameter" => |a| {
            let name = a.text_setting("name");
            vec![(a.parameters)(&name).unwrap_or(Value::F32(0.0))]
        },
        "effect.delta_time" => |a| vec![f(a.surface.effect.dt)],
        "effect.camera" => |a| {
            let p = &a.surface.effect;
            vec![
                v3(p.camera_position),
                v3(p.camera_forward),
                v3(p.camera_right),
                v3(p.camera_velocity),
                f(p.exposure),
            ]
        },
        _ => return None,
    };
    Some(e)
}
