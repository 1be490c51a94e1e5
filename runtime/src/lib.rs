//! The rainforge runtime: renders a compiled material on the road scene
//! under a weather state (headless or in the editor's preview).
//!
//! - [`renderer`]: the renderer, which owns what its passes share;
//! - [`passes`]: the frame as a list of passes, each with its WGSL, ordered
//!   by the targets they read and write;
//! - [`frame`]: what every pass shares: the frame state and context, the
//!   scene's geometry, the frame's uniforms; [`resources`]: buffers one pass
//!   writes and another reads (the landings of drops);
//! - [`gpu`], [`targets`], [`material`]: the adapter, its errors and the
//!   pipeline helpers, the render targets, the material's description,
//!   bindings and pipeline;
//! - [`scene`] (with [`traffic`]): the road scene and the cars driving
//!   through it;
//! - [`preset`]: from a preset or bundle and a weather state to a material
//!   and a frame;
//! - [`bake`], [`fields`]: field graphs baked to textures, and the fields a
//!   material's textures come from (baked when it is bound, cached).
//!
//! This file holds the runtime side of the shader contract: the vertex stage
//! that feeds a compiled material's fragment entry point.
//!
//! A material module (from `rainforge-codegen`) declares the contract types,
//! including `VertexOutput`; [`VERTEX_STAGE`] is WGSL written against those
//! types. [`link`] appends it to a material module and validates the pair as
//! one naga module, so a vertex stage and a material that link here agree on
//! every location and type.

pub mod augment;
pub mod bake;
pub mod bench;
pub mod dataset;
pub mod fields;
pub mod frame;
pub mod gpu;
pub mod looks;
pub mod material;
pub mod passes;
pub mod preset;
pub mod reference;
pub mod renderer;
pub mod resources;
pub mod scene;
pub(crate) mod surfaces;
pub mod targets;
pub use frame::uniforms;
pub use scene::traffic;

pub use looks::{HostCar, HostFrame, HostLighting, HostMaterial, Looks, LooksTargets, Masks};
pub use renderer::{FrameState, Gpu, Material, RenderError, Renderer};
pub use scene::{Camera, CameraPreset, Scene, SceneOptions};

use rainforge_codegen::CompiledShader;

/// The shaders of the runtime, without a material, as one WGSL text per
/// module (for validation and tests).
pub fn runtime_modules() -> [(&'static str, String); 7] {
    use frame::{COMMON, FULLSCREEN};
    use passes::{effects, labels, lighting, reflection};
    use rainforge_codegen::contract::PRELUDE;
    [
        (
            "surfaces (reflected)",
            reflection::reflected_surfaces_source(),
        ),
        ("sky", format!("{PRELUDE}{COMMON}{FULLSCREEN}")),
        (
            "lighting",
            format!("{PRELUDE}{COMMON}{FULLSCREEN}{}", lighting::WGSL),
        ),
        (
            "tonemap",
            format!("{PRELUDE}{COMMON}{FULLSCREEN}{}", effects::TONEMAP),
        ),
        ("label ids", labels::ids_source()),
        ("label values", labels::values_source(0)),
        ("label values with lens effects", labels::values_source(3)),
    ]
}

/// Entry point name of the vertex stage.
pub const VERTEX_ENTRY: &str = "vs_main";

/// Byte stride of one vertex: position, normal, uv, tangent (all f32).
pub const VERTEX_STRIDE: u64 = (3 + 3 + 2 + 4) * 4;

/// The vertex stage: world-space vertices transformed by the frame's
/// view-projection; normals and tangents pass through in world space.
pub const VERTEX_STAGE: &str = r#"
// ---- rainforge runtime: vertex stage -----------------------------------------
struct VertexInput {
    @location(0) position: vec3<f32>,
    @location(1) normal: vec3<f32>,
    @location(2) uv: vec2<f32>,
    @location(3) tangent: vec4<f32>,
}

@vertex
fn vs_main(vin: VertexInput) -> VertexOutput {
    var out: VertexOutput;
    out.clip_position = frame.view_proj * vec4<f32>(vin.position, 1.0);
    out.world_position = vin.position;
    out.uv = vin.uv;
    out.normal = vin.normal;
    out.tangent = vin.tangent;
    return out;
}
"#;

#[derive(Debug, thiserror::Error)]
pub enum LinkError {
    #[error("the vertex stage does not link with the material: {0}")]
    Invalid(String),
}

/// A material module with the runtime's vertex stage appended, validated.
#[derive(Debug, Clone)]
pub struct LinkedShader {
    pub wgsl: String,
    pub vertex_entry: &'static str,
    pub fragment_entry: String,
}

/// A material module's WGSL with the runtime's vertex stage appended: the
/// module the renderer builds its material pipeline from.
pub fn linked_source(material_wgsl: &str) -> String {
    format!("{material_wgsl}{VERTEX_STAGE}")
}

/// Appends the vertex stage to a compiled material and validates the whole
/// module.
pub fn link(material: &CompiledShader) -> Result<LinkedShader, LinkError> {
    let wgsl = linked_source(&material.wgsl);
    rainforge_codegen::validate_wgsl(&wgsl).map_err(LinkError::Invalid)?;
    Ok(LinkedShader {
        wgsl,
        vertex_entry: VERTEX_ENTRY,
        fragment_entry: material.interface.entry_point.clone(),
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn vertex_stage_links_with_a_material() {
        let graph = rainforge_graph::Graph::from_ron(
            r#"(format_version: 1, nodes: [(id: 1, kind: "input.uv"), (id: 2, kind: "noise.value"), (id: 3, kind: "output.material")],
               links: [(from: (node: 1, port: "uv"), to: (node: 2, port: "uv")), (from: (node: 2, port: "value"), to: (node: 3, port: "roughness"))])"#,
        )
        .unwrap();
        let compiled = rainforge_codegen::compile(&graph).unwrap();
        let linked = link(&compiled).unwrap();
        let module = naga::front::wgsl::parse_str(&linked.wgsl).unwrap();
        let stages: Vec<_> = module
            .entry_points
            .iter()
            .map(|e| (e.name.as_str(), e.stage))
            .collect();
        assert!(stages.contains(&(VERTEX_ENTRY, naga::ShaderStage::Vertex)));
        assert!(stages.contains(&("fs_material", naga::ShaderStage::Fragment)));
    }

    #[test]
    fn runtime_shaders_validate() {
        for (name, src) in runtime_modules() {
            rainforge_codegen::validate_wgsl(&src).unwrap_or_else(|e| panic!("{name}:\n{e}"));
        }
    }

    #[test]
    fn a_mismatched_vertex_stage_is_refused() {
        let graph = rainforge_graph::Graph::from_ron(
            r#"(format_version: 1, nodes: [(id: 1, kind: "output.material")])"#,
        )
        .unwrap();
        let compiled = rainforge_codegen::compile(&graph).unwrap();
        let mut broken = compiled.clone();
        // a contract whose VertexOutput lacks the uv field the vertex stage writes
        broken.wgsl = broken.wgsl.replace("    @location(1) uv: vec2<f32>,\n", "");
        assert!(link(&broken).is_err());
    }
}
