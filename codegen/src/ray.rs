//! The material for rays: the same compiled module with the G-buffer entry
//! point replaced by a compute entry point, [`RAY_ENTRY`], that evaluates
//! `material()` at ray hits a path tracer found. Nothing of the graph's own
//! code changes; what a fragment stage has and a compute stage has not is
//! given otherwise:
//! - implicit-level texture samples (`textureSample`) read level 0: a path
//!   tracer filters by sampling the pixel many times;
//! - the helpers that take screen-space derivatives read the ray's
//!   footprint instead (the width in metres a pixel covers at the hit):
//!   the lane markings' edge, how much of the water maps a pixel resolves.
//!   `normal.from_height` has no derivative to take and gives the flat
//!   normal.
//!
//! Each hit is evaluated twice: under the frame's weather and dry (rain,
//! wetness and water level zero), so that a tracer can put a water film
//! over the dry surface as physics wets it, with the wetness, water depth,
//! water normal and roughness the graph gives.
//!
//! Bindings: groups 0, 1 and 3 as the material contract has them; group
//! [`RAY_GROUP`]: binding 0 the hits (read), 1 what the material gave at
//! each (written), 2 a uniform: x the draw whose hits this dispatch shades,
//! y the number of hits.

use crate::CompileError;
use crate::contract::{EPILOGUE, PRELUDE};

/// The compute entry point of a ray module.
pub const RAY_ENTRY: &str = "cs_material";
/// The group of the hits and their results.
pub const RAY_GROUP: u32 = 2;
/// Invocations per workgroup of [`RAY_ENTRY`].
pub const RAY_WORKGROUP: u32 = 64;

/// The hit record and the material's results, as a tracer lays them out
/// (every member a `vec4<f32>`, so the layout is the same in every
/// language).
pub const RAY_TYPES: &str = r#"
// ---- rainforge shader contract: the material at ray hits --------------------
struct RfRayHit {
    position_footprint: vec4<f32>, // xyz: world position, w: the pixel's footprint there (m)
    normal_draw: vec4<f32>,        // xyz: interpolated normal (unit), w: the draw (an integer)
    uv: vec4<f32>,                 // xy: texture coordinate
    tangent: vec4<f32>,            // xyz: world tangent, w: bitangent sign
    view_hit: vec4<f32>,           // xyz: towards the ray's origin (unit), w: 1 for a hit
}

struct RfRaySurface {
    albedo_metallic: vec4<f32>,     // wet: the material under the frame's weather
    normal_roughness: vec4<f32>,    // xyz: world normal (unit)
    emission_wetness: vec4<f32>,
    water: vec4<f32>,               // x: water depth
    dry_albedo_metallic: vec4<f32>, // the same surface dry
    dry_normal_roughness: vec4<f32>,
}
"#;

const RAY_EPILOGUE: &str = r#"
@group(2) @binding(0) var<storage, read> rf_ray_hits: array<RfRayHit>;
@group(2) @binding(1) var<storage, read_write> rf_ray_surfaces: array<RfRaySurface>;
@group(2) @binding(2) var<uniform> rf_ray_draw: vec4<u32>;

// A texture sampled at level 0 (no derivatives in a compute stage).
fn rf_ray_sample(t: texture_2d<f32>, s: sampler, uv: vec2<f32>) -> vec4<f32> {
    return textureSampleLevel(t, s, uv, 0.0);
}

fn rf_ray_world_normal(h: RfRayHit, n: vec3<f32>, m: vec3<f32>) -> vec3<f32> {
    let t = normalize(h.tangent.xyz - n * dot(n, h.tangent.xyz) + vec3<f32>(1e-6, 0.0, 0.0));
    let b = cross(n, t) * select(-1.0, 1.0, h.tangent.w >= 0.0);
    return normalize(t * m.x + b * m.y + n * m.z);
}

@compute @workgroup_size(64)
fn cs_material(@builtin(global_invocation_id) gid: vec3<u32>) {
    let i = gid.x;
    if i >= rf_ray_draw.y {
        return;
    }
    let h = rf_ray_hits[i];
    if h.view_hit.w < 0.5 || u32(h.normal_draw.w + 0.5) != rf_ray_draw.x {
        return;
    }
    rf_ray_footprint = h.position_footprint.w;
    let n = normalize(h.normal_draw.xyz);
    let p = h.position_footprint.xyz;
    let wet = material(MaterialInput(
        p, h.uv.xy, n, h.view_hit.xyz, frame.camera_time.w,
        Weather(frame.weather.x, frame.weather.y, frame.weather.z, frame.wind.xy, frame.rain.x, frame.rain.y),
    ));
    let dry = material(MaterialInput(
        p, h.uv.xy, n, h.view_hit.xyz, frame.camera_time.w,
        Weather(0.0, 0.0, 0.0, frame.wind.xy, frame.rain.x, frame.rain.y),
    ));
    rf_ray_surfaces[i] = RfRaySurface(
        vec4<f32>(max(wet.base_color, vec3<f32>(0.0)), saturate(wet.metallic)),
        vec4<f32>(rf_ray_world_normal(h, n, wet.normal), saturate(wet.roughness)),
        vec4<f32>(max(wet.emission, vec3<f32>(0.0)), saturate(wet.wetness)),
        vec4<f32>(max(wet.water_depth, 0.0), 0.0, 0.0, 0.0),
        vec4<f32>(max(dry.base_color, vec3<f32>(0.0)), saturate(dry.metallic)),
        vec4<f32>(rf_ray_world_normal(h, n, dry.normal), saturate(dry.roughness)),
    );
}
"#;

/// The helpers whose fragment-stage code takes derivatives, and their
/// code for rays: the lane markings' edges as wide as the ray's footprint;
/// no height derivatives, so the flat normal; the water maps resolved as
/// far as the footprint resolves their cells.
const RAY_HELPERS: [(&str, &str); 3] = [
    (
        "rf_lane_markings",
        r#"fn rf_lane_markings(uv: vec2<f32>, road_width: f32, line_width: f32, edge_inset: f32, dash_length: f32, gap_length: f32) -> f32 {
    let x = uv.x;
    let hw = 0.5 * line_width;
    let aa = max(0.5 * rf_ray_footprint, 1e-4);
    let left = 1.0 - smoothstep(hw - aa, hw + aa, abs(x - edge_inset - hw));
    let right = 1.0 - smoothstep(hw - aa, hw + aa, abs(x - (road_width - edge_inset - hw)));
    let centre = 1.0 - smoothstep(hw - aa, hw + aa, abs(x - 0.5 * road_width));
    let period = max(dash_length + gap_length, 1e-3);
    let s = fract(uv.y / period) * period;
    let av = aa;
    let dash = smoothstep(0.0, av, s) * (1.0 - smoothstep(dash_length - av, dash_length + av, s));
    return max(max(left, right), centre * dash);
}
"#,
    ),
    (
        "rf_height_to_normal",
        r#"fn rf_height_to_normal(h: f32, uv: vec2<f32>, strength: f32) -> vec3<f32> {
    return vec3<f32>(0.0, 0.0, 1.0);
}
"#,
    ),
    (
        "rf_water_resolved",
        r#"fn rf_water_resolved(p: vec3<f32>, cell: f32) -> f32 {
    return 1.0 / max(1.0, rf_ray_footprint / max(cell, 1e-6));
}
"#,
    ),
];

/// The ray module of a material module (the WGSL `compile` wrote, or a
/// bundle holds): validated by naga. Refuses a module that is not a
/// material's, and one whose code takes derivatives this cannot replace.
pub fn ray_module(material_wgsl: &str) -> Result<String, CompileError> {
    let refuse = |message: String| CompileError::Shader {
        nodes: vec![],
        message,
        rendered: String::new(),
    };
    let Some(body) = material_wgsl.strip_suffix(EPILOGUE) else {
        return Err(refuse(
            "not a material module: it does not end with the G-buffer entry point".into(),
        ));
    };
    let mut wgsl = body.to_string();
    for (name, code) in RAY_HELPERS {
        // the function's definition, to the closing brace at its line start
        if let Some(start) = find_call(&wgsl, &format!("fn {name}")) {
            let end = wgsl[start..]
                .find("\n}\n")
                .map(|e| start + e + 3)
                .ok_or_else(|| refuse(format!("the helper {name} does not end")))?;
            wgsl.replace_range(start..end, code);
        }
    }
    wgsl = wgsl.replace("textureSample(", "rf_ray_sample(");
    for d in ["dpdx", "dpdy", "fwidth"] {
        if let Some(at) = find_call(&wgsl, d) {
            let line = wgsl[..at].lines().count() + 1;
            return Err(refuse(format!(
                "line {line} of the material takes a screen-space derivative ({d}), which a ray has not"
            )));
        }
    }
    // the types after the contract's prelude, the footprint before the code
    let prelude_end = wgsl
        .find(PRELUDE)
        .map(|i| i + PRELUDE.len())
        .ok_or_else(|| refuse("not a material module: no contract prelude".into()))?;
    wgsl.insert_str(
        prelude_end,
        &format!("{RAY_TYPES}\n// the width a pixel covers at the hit being shaded (m)\nvar<private> rf_ray_footprint: f32;\n"),
    );
    wgsl.push_str(RAY_EPILOGUE);
    crate::parse_derived(&wgsl)?;
    Ok(wgsl)
}

/// Where `name(` is called as a function (not as the end of a longer name).
pub(crate) fn find_call(wgsl: &str, name: &str) -> Option<usize> {
    let pat = format!("{name}(");
    wgsl.match_indices(&pat).map(|(i, _)| i).find(|&i| {
        !wgsl[..i]
            .chars()
            .next_back()
            .is_some_and(|c| c.is_alphanumeric() || c == '_')
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn graph(path: &str) -> rainforge_graph::Graph {
        let text = std::fs::read_to_string(format!("{}/../{path}", env!("CARGO_MANIFEST_DIR")))
            .expect("an example");
        rainforge_graph::Graph::from_ron(&text).expect("a graph")
    }

    #[test]
    fn every_example_material_has_a_ray_module() {
        for path in [
            "examples/wet_asphalt.ron",
            "examples/wet_layer.ron",
            "examples/puddles.ron",
            "examples/porous_wet.ron",
            "examples/dry_asphalt.ron",
        ] {
            let c = crate::compile(&graph(path)).expect(path);
            let ray = ray_module(&c.wgsl).unwrap_or_else(|e| panic!("{path}: {e}"));
            assert!(ray.contains("fn cs_material("), "{path}");
            assert!(!ray.contains("fn fs_material("), "{path}");
            assert!(find_call(&ray, "fwidth").is_none() && find_call(&ray, "dpdx").is_none());
            // the graph's own code is the fragment module's, word for word
            let own = &c.wgsl[c.wgsl.find("fn material(").unwrap()..c.wgsl.find(EPILOGUE).unwrap()];
            assert!(
                ray.contains(&own.replace("textureSample(", "rf_ray_sample(")),
                "{path}"
            );
        }
    }

    #[test]
    fn a_module_that_is_not_a_material_is_refused() {
        assert!(ray_module("fn main() {}").is_err());
        let c = crate::compile(&graph("examples/wet_asphalt.ron")).unwrap();
        // a derivative the ray module cannot replace names its line
        let planted = c.wgsl.replace(
            "fn material(",
            "fn rf_planted(x: f32) -> f32 { return dpdx(x); }\nfn material(",
        );
        let e = ray_module(&planted).unwrap_err().to_string();
        assert!(e.contains("dpdx") && e.contains("line "), "{e}");
    }
}
