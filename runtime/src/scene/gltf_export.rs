//! A scene written as glTF 2.0 (binary, `.glb`): every surface a mesh of
//! one primitive (positions, normals, uvs in metres, tangents) under a node
//! of its name, its material's metallic-roughness factors (emission above 1
//! as `KHR_materials_emissive_strength`, lamps lit at night as the
//! material's extras `{"night_only": true}`), the lights as
//! `KHR_lights_punctual` point and spot lights in candela, the cameras, and
//! the lanes (empty nodes whose extras hold `"lane": [[x, y, z], ...]`).
//! [`super::gltf_import`] reads it back to the same scene.

use crate::scene::{CANDELA_PER_UNIT, Scene};
use glam::{Mat4, Vec3};
use serde_json::{Value, json};

/// The scene as the bytes of a `.glb` file.
pub fn to_glb(scene: &Scene) -> Vec<u8> {
    let mut bin: Vec<u8> = Vec::new();
    let mut views = Vec::new();
    let mut accessors = Vec::new();
    // one buffer view and accessor per attribute of a surface
    // f32 attributes of 2 to 4 components, or (1 component) u32 indices
    let mut attribute = |data: Vec<u32>, components: usize, bounds: Option<(Vec3, Vec3)>| {
        let offset = bin.len();
        let indices = components == 1;
        bin.extend(data.iter().flat_map(|w| w.to_le_bytes()));
        let target = if indices { 34963 } else { 34962 };
        views.push(json!({"buffer": 0, "byteOffset": offset, "byteLength": data.len() * 4, "target": target}));
        let ty = match components {
            1 => "SCALAR",
            2 => "VEC2",
            3 => "VEC3",
            _ => "VEC4",
        };
        let mut a = json!({
            "bufferView": views.len() - 1,
            "componentType": if indices { 5125 } else { 5126 },
            "count": data.len() / components,
            "type": ty,
        });
        if let Some((lo, hi)) = bounds {
            a["min"] = json!(lo.to_array());
            a["max"] = json!(hi.to_array());
        }
        accessors.push(a);
        accessors.len() - 1
    };
    let mut meshes = Vec::new();
    let mut nodes = Vec::new();
    for s in &scene.surfaces {
        let v = &s.vertices;
        let bits = |f: f32| f.to_bits();
        let pos = attribute(
            v.iter().flat_map(|v| v.position.map(bits)).collect(),
            3,
            Some(s.bounds()),
        );
        let nor = attribute(v.iter().flat_map(|v| v.normal.map(bits)).collect(), 3, None);
        let uv = attribute(v.iter().flat_map(|v| v.uv.map(bits)).collect(), 2, None);
        let tan = attribute(
            v.iter().flat_map(|v| v.tangent.map(bits)).collect(),
            4,
            None,
        );
        let ind = attribute(s.indices.clone(), 1, None);
        meshes.push(json!({
            "name": s.name,
            "primitives": [{
                "attributes": {"POSITION": pos, "NORMAL": nor, "TEXCOORD_0": uv, "TANGENT": tan},
                "indices": ind,
                "material": s.material,
            }],
        }));
        nodes.push(json!({"name": s.name, "mesh": meshes.len() - 1}));
    }
    let materials: Vec<Value> = scene
        .materials
        .iter()
        .map(|m| {
            let strength = m.emissive.iter().cloned().fold(0.0f32, f32::max);
            let mut j = json!({
                "name": m.name,
                "pbrMetallicRoughness": {
                    "baseColorFactor": m.base_color,
                    "metallicFactor": m.metallic,
                    "roughnessFactor": m.roughness,
                },
            });
            if strength > 0.0 {
                let scale = strength.max(1.0);
                j["emissiveFactor"] = json!(m.emissive.map(|e| e / scale));
                if scale > 1.0 {
                    j["extensions"] =
                        json!({"KHR_materials_emissive_strength": {"emissiveStrength": scale}});
                }
            }
            if m.night_only {
                j["extras"] = json!({"night_only": true});
            }
            j
        })
        .collect();
    let mut lights = Vec::new();
    for l in &scene.lights {
        let peak = l.color.max_element().max(1e-6);
        let mut j = json!({
            "color": (l.color / peak).to_array(),
            "intensity": peak * CANDELA_PER_UNIT,
            "range": l.range,
        });
        let mut node = json!({"name": format!("Light.{:03}", lights.len() + 1), "translation": l.position.to_array()});
        match l.spot {
            Some((dir, cos_outer)) => {
                j["type"] = json!("spot");
                j["spot"] = json!({"innerConeAngle": 0.0, "outerConeAngle": cos_outer.clamp(-1.0, 1.0).acos()});
                // a spot shines down its node's -z
                let r = glam::Quat::from_rotation_arc(Vec3::NEG_Z, dir.normalize());
                node["rotation"] = json!(r.to_array());
            }
            None => j["type"] = json!("point"),
        }
        if l.night_only {
            j["extras"] = json!({"night_only": true});
        }
        node["extensions"] = json!({"KHR_lights_punctual": {"light": lights.len()}});
        lights.push(j);
        nodes.push(node);
    }
    let mut cameras = Vec::new();
    for (name, c) in &scene.cameras {
        let world = Mat4::look_at_rh(c.position, c.target, c.up).inverse();
        let (_, r, t) = world.to_scale_rotation_translation();
        cameras.push(json!({
            "name": name,
            "type": "perspective",
            "perspective": {"yfov": c.fov_y.to_radians(), "znear": 0.1, "zfar": 800.0},
        }));
        nodes.push(json!({
            "name": name,
            "camera": cameras.len() - 1,
            "translation": t.to_array(),
            "rotation": r.to_array(),
        }));
    }
    // the lanes, as nodes with their path in the extras
    for lane in &scene.lanes {
        let points: Vec<[f32; 3]> = lane.points().iter().map(|p| p.to_array()).collect();
        nodes.push(json!({"name": lane.name, "extras": {"lane": points}}));
    }
    while !bin.len().is_multiple_of(4) {
        bin.push(0);
    }
    let root = json!({
        "asset": {"version": "2.0", "generator": concat!("rainforge ", env!("CARGO_PKG_VERSION"))},
        "extensionsUsed": ["KHR_lights_punctual", "KHR_materials_emissive_strength"],
        "extensions": {"KHR_lights_punctual": {"lights": lights}},
        "scene": 0,
        "scenes": [{"name": "street", "nodes": (0..nodes.len()).collect::<Vec<_>>()}],
        "nodes": nodes,
        "meshes": meshes,
        "materials": materials,
        "cameras": cameras,
        "accessors": accessors,
        "bufferViews": views,
        "buffers": [{"byteLength": bin.len()}],
    });
    let mut text = serde_json::to_vec(&root).expect("a scene always serialises");
    while !text.len().is_multiple_of(4) {
        text.push(b' ');
    }
    let total = 12 + 8 + text.len() + 8 + bin.len();
    let mut out = Vec::with_capacity(total);
    out.extend(b"glTF");
    out.extend(2u32.to_le_bytes());
    out.extend((total as u32).to_le_bytes());
    out.extend((text.len() as u32).to_le_bytes());
    out.extend(b"JSON");
    out.extend(text);
    out.extend((bin.len() as u32).to_le_bytes());
    out.extend(b"BIN\0");
    out.extend(bin);
    out
}
