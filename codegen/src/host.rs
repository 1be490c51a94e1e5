//! The material for another renderer's shaders: the compiled module with
//! the runtime's part of the contract taken out. What is left is the
//! contract's input and output structs (`Weather`, `MaterialInput`,
//! `MaterialOutput`), the helpers and `fn material(surface: MaterialInput)
//! -> MaterialOutput`, with no entry point and no `Frame` uniform: the host
//! calls `material` from a fragment shader of its own.
//!
//! What the material reads is declared in one bind group the host chooses
//! ([`HostInterface::group`]): its parameter block, sampler and textures at
//! the bindings the material contract gives them (0, 1, then one per
//! texture), then, where the graph samples them, the runtime's resources
//! it reads (the water simulations, the rain-occlusion map, the scene
//! surface's own material), numbered on after the textures in the order
//! the module declares them. [`HostInterface`] says what each binding is;
//! it is written as JSON beside the module (`compile --module`).
//!
//! The graph's own code is unchanged word for word. A module that takes
//! screen-space derivatives (lane markings, `normal.from_height`, the
//! water maps' resolution) must be called from a fragment stage.

#![warn(missing_docs)]

use crate::contract::{EPILOGUE, PRELUDE};
use crate::{CompileError, CompiledShader, Target};
use serde::{Deserialize, Serialize};

/// The version of [`HostInterface`]'s layout.
pub const HOST_INTERFACE_VERSION: u32 = 1;

/// The part of the contract's prelude a host's module keeps: the structs
/// `material` takes and gives (up to the runtime's `Frame`).
pub fn host_prelude() -> &'static str {
    let end = PRELUDE
        .find("// Frame uniforms, owned by the runtime.")
        .expect("the prelude declares the frame uniforms");
    &PRELUDE[..end]
}

/// What one binding of a host module's group holds.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct HostBinding {
    /// Its binding number in the host's group.
    pub binding: u32,
    /// The variable's name in the module.
    pub name: String,
    /// `uniform`, `sampler` or `texture_2d<f32>`.
    pub kind: String,
    /// What it is: `parameters`, `sampler`, `texture` (the material's,
    /// named by `texture`), or `runtime` (one of rainforge's resources,
    /// named by `resource`).
    pub role: String,
    /// The texture's name in the graph (for `texture`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub texture: Option<String>,
    /// For `runtime`: `water` (the water simulations' uniform), `ripples`,
    /// `puddle_waves`, `water_sampler`, `rain_map`, `rain_depth`,
    /// `surface` (the scene surface's glTF factors), `surface_sampler`,
    /// `surface_base_color`, `surface_metallic_roughness`,
    /// `surface_normal`, `surface_emissive`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub resource: Option<String>,
    /// The group and binding this has in rainforge's own renderer.
    pub runtime_group: u32,
    /// See `runtime_group`.
    pub runtime_binding: u32,
}

/// What a host module reads, for a host that binds it itself: the group,
/// each binding, the parameter block's layout with its defaults, and the
/// simulations the runtime runs for it.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct HostInterface {
    /// [`HOST_INTERFACE_VERSION`].
    pub version: u32,
    /// The function to call (`material`).
    pub function: String,
    /// The struct it takes (`MaterialInput`).
    pub input: String,
    /// The struct it gives (`MaterialOutput`).
    pub output: String,
    /// The bind group every binding is in.
    pub group: u32,
    /// Each binding of the group.
    pub bindings: Vec<HostBinding>,
    /// The parameter block (binding 0 of the group), as naga laid it out.
    pub uniforms: Option<crate::UniformBlock>,
    /// The water simulations the material samples (run by the runtime:
    /// `Looks` binds them).
    pub simulations: Vec<String>,
    /// Whether the module takes screen-space derivatives, so that it runs
    /// in a fragment stage only.
    pub fragment_only: bool,
}

/// A material as a module for a host's shaders.
#[derive(Debug, Clone)]
pub struct HostModule {
    /// The module: the structs, the resources, the helpers, `material`.
    pub wgsl: String,
    /// What it reads ([`HostModule::interface_json`]).
    pub interface: HostInterface,
    module: naga::Module,
    info: naga::valid::ModuleInfo,
}

/// The variables of the runtime a material may declare, by name: what the
/// interface calls them.
const RUNTIME_RESOURCES: [(&str, &str); 12] = [
    ("rf_water_frame", "water"),
    ("rf_ripple_map", "ripples"),
    ("rf_wave_map", "puddle_waves"),
    ("rf_water_sampler", "water_sampler"),
    ("rf_rain_map", "rain_map"),
    ("rf_rain_depth", "rain_depth"),
    ("rf_surface_block", "surface"),
    ("rf_surface_sampler", "surface_sampler"),
    ("rf_surface_base", "surface_base_color"),
    ("rf_surface_mr", "surface_metallic_roughness"),
    ("rf_surface_normal", "surface_normal"),
    ("rf_surface_emissive", "surface_emissive"),
];

/// The host module of a compiled material, its bindings in `group`.
/// Refuses a module that is not a material's.
pub fn host_module(compiled: &CompiledShader, group: u32) -> Result<HostModule, CompileError> {
    host_module_of(&compiled.wgsl, &compiled.interface, group)
}

/// The host module of a material module's WGSL (as `compile` wrote it, or
/// a bundle holds it) and its interface.
pub fn host_module_of(
    wgsl: &str,
    iface: &crate::Interface,
    group: u32,
) -> Result<HostModule, CompileError> {
    let refuse = |message: String| CompileError::Shader {
        nodes: vec![],
        message,
        rendered: String::new(),
    };
    if iface.effect.is_some() || iface.field.is_some() {
        return Err(refuse(
            "only a material compiles to a module for a host's shaders (this is an effect or a field graph)".into(),
        ));
    }
    let Some(body) = wgsl.strip_suffix(EPILOGUE) else {
        return Err(refuse(
            "not a material module: it does not end with the G-buffer entry point".into(),
        ));
    };
    let Some(at) = body.find(PRELUDE) else {
        return Err(refuse("not a material module: no contract prelude".into()));
    };
    // the header (what generated it) stays on top
    let (header, rest) = (&body[..at], &body[at + PRELUDE.len()..]);
    let material_group = crate::contract::MATERIAL_GROUP;
    // the material's own bindings keep their numbers; the runtime's follow
    let mut next = iface
        .textures
        .iter()
        .map(|t| t.binding + 1)
        .chain(iface.sampler.map(|(_, b)| b + 1))
        .chain(iface.uniforms.as_ref().map(|u| u.binding + 1))
        .max()
        .unwrap_or(0);
    let mut bindings = Vec::new();
    let mut out = String::with_capacity(wgsl.len());
    out.push_str(header);
    out.push_str(host_prelude());
    out.push_str(&format!(
        "// Every binding below is in group {group}; what each holds is in the\n// module's interface (JSON).\n"
    ));
    for line in rest.split_inclusive('\n') {
        let Some((g, b, decl)) = parse_binding(line) else {
            out.push_str(line);
            continue;
        };
        let name = var_name(decl);
        let kind = var_kind(decl);
        let (binding, role, texture, resource) = if g == material_group {
            let texture = iface
                .textures
                .iter()
                .find(|t| t.binding == b)
                .map(|t| t.name.clone());
            let role = if iface.uniforms.as_ref().is_some_and(|u| u.binding == b) {
                "parameters"
            } else if iface.sampler.is_some_and(|(_, s)| s == b) {
                "sampler"
            } else if texture.is_some() {
                "texture"
            } else {
                return Err(refuse(format!(
                    "the material declares binding {b} of its group, which its interface does not list"
                )));
            };
            (b, role, texture, None)
        } else {
            let Some((_, resource)) = RUNTIME_RESOURCES.iter().find(|(v, _)| *v == name) else {
                return Err(refuse(format!(
                    "the material reads {name} (group {g}, binding {b}) of the runtime, which a host module cannot carry"
                )));
            };
            let binding = next;
            next += 1;
            (binding, "runtime", None, Some(resource.to_string()))
        };
        out.push_str(&format!("@group({group}) @binding({binding}) {decl}"));
        bindings.push(HostBinding {
            binding,
            name: name.to_string(),
            kind: kind.to_string(),
            role: role.to_string(),
            texture,
            resource,
            runtime_group: g,
            runtime_binding: b,
        });
    }
    let fragment_only = ["dpdx", "dpdy", "fwidth"]
        .iter()
        .any(|d| crate::ray::find_call(&out, d).is_some());
    let (module, info) = crate::parse_derived(&out)?;
    Ok(HostModule {
        wgsl: out,
        interface: HostInterface {
            version: HOST_INTERFACE_VERSION,
            function: crate::contract::MATERIAL_FUNCTION.to_string(),
            input: "MaterialInput".into(),
            output: "MaterialOutput".into(),
            group,
            bindings,
            uniforms: iface.uniforms.clone(),
            simulations: iface.simulations.clone(),
            fragment_only,
        },
        module,
        info,
    })
}

/// `@group(g) @binding(b) rest` at the start of a line: g, b and the
/// declaration after them.
fn parse_binding(line: &str) -> Option<(u32, u32, &str)> {
    let rest = line.strip_prefix("@group(")?;
    let (g, rest) = rest.split_once(')')?;
    let rest = rest.trim_start().strip_prefix("@binding(")?;
    let (b, rest) = rest.split_once(')')?;
    Some((
        g.trim().parse().ok()?,
        b.trim().parse().ok()?,
        rest.trim_start(),
    ))
}

/// The variable a `var<...> name: type;` declaration declares.
fn var_name(decl: &str) -> &str {
    let after = decl
        .strip_prefix("var")
        .map(|s| match s.find('>') {
            Some(i) if s.trim_start().starts_with('<') => &s[i + 1..],
            _ => s,
        })
        .unwrap_or(decl);
    after.split(':').next().unwrap_or("").trim()
}

fn var_kind(decl: &str) -> &str {
    if decl.starts_with("var<uniform>") {
        "uniform"
    } else if decl.contains(": sampler") {
        "sampler"
    } else {
        "texture_2d<f32>"
    }
}

impl HostModule {
    /// The interface as JSON (what `compile --module` writes beside the
    /// module).
    pub fn interface_json(&self) -> String {
        let mut s =
            serde_json::to_string_pretty(&self.interface).expect("the interface is plain data");
        s.push('\n');
        s
    }

    /// The module in another language, from the validated module. GLSL,
    /// HLSL and MSL get the functions and the resources' declarations with
    /// no entry point; MSL passes the resources to the functions as
    /// arguments, as Metal has no global resources. SPIR-V holds no
    /// library of functions without an entry point, and is refused.
    pub fn emit(&self, target: Target) -> Result<Vec<u8>, CompileError> {
        let err = |e: &dyn std::fmt::Display| CompileError::Backend {
            target,
            message: e.to_string(),
        };
        Ok(match target {
            Target::Wgsl => self.wgsl.clone().into_bytes(),
            Target::SpirV => {
                return Err(err(
                    &"a SPIR-V module holds entry points, not a function for another shader to call: write WGSL, GLSL, HLSL or MSL",
                ));
            }
            Target::Glsl => {
                // GLSL's writer writes for one entry point: one of the
                // fragment stage only (the stage a material runs in; the
                // writer leaves out what a stage of its own cannot call),
                // with every item written, then taken out again
                let anchor = format!(
                    "{}\n@fragment\nfn rf_module_anchor(@builtin(position) p: vec4<f32>) {{ _ = dpdx(p.x); }}\n",
                    self.wgsl
                );
                let module = naga::front::wgsl::parse_str(&anchor).map_err(|e| err(&e))?;
                let info = crate::validator()
                    .validate(&module)
                    .map_err(|e| err(&e.into_inner()))?;
                let options = naga::back::glsl::Options {
                    version: naga::back::glsl::Version::Desktop(450),
                    writer_flags: naga::back::glsl::WriterFlags::INCLUDE_UNUSED_ITEMS,
                    ..Default::default()
                };
                let pipeline = naga::back::glsl::PipelineOptions {
                    shader_stage: naga::ShaderStage::Fragment,
                    entry_point: "rf_module_anchor".into(),
                    multiview: None,
                };
                let mut text = String::new();
                let mut w = naga::back::glsl::Writer::new(
                    &mut text,
                    &module,
                    &info,
                    &options,
                    &pipeline,
                    naga::proc::BoundsCheckPolicies::default(),
                )
                .map_err(|e| err(&e))?;
                w.write().map_err(|e| err(&e))?;
                strip_glsl_anchor(&text)
                    .ok_or_else(|| {
                        err(&"the GLSL writer's entry point was not where it writes it")
                    })?
                    .into_bytes()
            }
            Target::Hlsl => {
                crate::write_hlsl(&self.module, &self.info, None).map_err(|e| err(&e))?
            }
            Target::Msl => crate::write_msl(&self.module, &self.info, None).map_err(|e| err(&e))?,
        })
    }
}

/// The GLSL text without the anchor's `layout(local_size_x ...) in;` and
/// `void main()`: what is left is the declarations and the functions.
fn strip_glsl_anchor(text: &str) -> Option<String> {
    let main = text.rfind("\nvoid main()")?;
    let mut out: String = text[..main + 1]
        .lines()
        .filter(|l| !l.starts_with("layout(local_size_x"))
        .map(|l| format!("{l}\n"))
        .collect();
    while out.ends_with("\n\n") {
        out.pop();
    }
    Some(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn compiled(path: &str) -> CompiledShader {
        let text = std::fs::read_to_string(format!("{}/../{path}", env!("CARGO_MANIFEST_DIR")))
            .expect("an example");
        crate::compile(&rainforge_graph::Graph::from_ron(&text).expect("a graph")).expect(path)
    }

    const MATERIALS: [&str; 5] = [
        "examples/wet_asphalt.ron",
        "examples/wet_layer.ron",
        "examples/puddles.ron",
        "examples/porous_wet.ron",
        "examples/dry_asphalt.ron",
    ];

    #[test]
    fn every_example_material_has_a_host_module() {
        for path in MATERIALS {
            let c = compiled(path);
            let h = host_module(&c, 2).unwrap_or_else(|e| panic!("{path}: {e}"));
            assert!(h.module.entry_points.is_empty(), "{path}");
            assert!(!h.wgsl.contains("var<uniform> frame"), "{path}");
            assert!(!h.wgsl.contains("struct GBuffer") && !h.wgsl.contains("struct Frame "));
            // the graph's own code, word for word
            let own = &c.wgsl[c.wgsl.find("fn material(").unwrap()..c.wgsl.find(EPILOGUE).unwrap()];
            assert!(h.wgsl.contains(own), "{path}");
            // every binding in the host's group, each number once
            let mut numbers: Vec<u32> = h.interface.bindings.iter().map(|b| b.binding).collect();
            let declared = h.wgsl.matches("@group(").count();
            assert_eq!(declared, numbers.len(), "{path}");
            assert_eq!(
                h.wgsl.matches("@group(2) @binding(").count(),
                declared,
                "{path}"
            );
            numbers.sort_unstable();
            numbers.dedup();
            assert_eq!(numbers.len(), h.interface.bindings.len(), "{path}");
            for t in &c.interface.textures {
                let b = h
                    .interface
                    .bindings
                    .iter()
                    .find(|b| b.texture.as_deref() == Some(&t.name));
                assert_eq!(b.map(|b| b.binding), Some(t.binding), "{path}: {}", t.name);
            }
            for target in [Target::Glsl, Target::Hlsl, Target::Msl] {
                let text = String::from_utf8(
                    h.emit(target)
                        .unwrap_or_else(|e| panic!("{path} {target}: {e}")),
                )
                .unwrap();
                assert!(text.contains("material"), "{path} {target}:\n{text}");
                assert!(
                    !text.contains("rf_module_anchor") && !text.contains("void main()"),
                    "{path} {target}:\n{text}"
                );
            }
            assert!(h.emit(Target::SpirV).is_err());
        }
    }

    #[test]
    fn the_simulations_a_material_samples_are_bound_after_its_textures() {
        let c = compiled("examples/puddles.ron");
        let h = host_module(&c, 1).unwrap();
        let last_texture = c
            .interface
            .textures
            .iter()
            .map(|t| t.binding)
            .max()
            .unwrap();
        let water = h
            .interface
            .bindings
            .iter()
            .find(|b| b.resource.as_deref() == Some("ripples"))
            .unwrap();
        assert!(water.binding > last_texture);
        assert_eq!((water.runtime_group, water.runtime_binding), (0, 3));
        assert!(h.wgsl.contains(&format!(
            "@group(1) @binding({}) var rf_ripple_map",
            water.binding
        )));
        let json: serde_json::Value = serde_json::from_str(&h.interface_json()).unwrap();
        assert_eq!(json["group"], 1);
        assert_eq!(json["function"], "material");
        assert!(
            json["simulations"]
                .as_array()
                .unwrap()
                .iter()
                .any(|s| s == "ripples")
        );
        assert_eq!(json["uniforms"]["binding"], 0);
    }

    #[test]
    fn what_is_not_a_material_is_refused() {
        let c = compiled("examples/effects/rain.ron");
        assert!(
            host_module(&c, 1)
                .unwrap_err()
                .to_string()
                .contains("only a material")
        );
        let mut broken = compiled("examples/wet_asphalt.ron");
        broken.wgsl = broken.wgsl.replace("fn fs_material(", "fn fs_other(");
        assert!(host_module(&broken, 1).is_err());
    }
}
