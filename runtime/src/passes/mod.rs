//! The frame as a list of passes. Each pass is a module with its WGSL beside
//! it; it declares the targets it reads and writes, and the renderer orders
//! the list by those declarations ([`order`]) and encodes each pass in turn.
//! A new pass (an effect, a water simulation, a bake) is a new module and one
//! more entry in the renderer's list.
//!
//! The passes of the road scene, in the order the declarations give:
//! 0. [`water`]: the rain ripples and the puddle waves, stepped on the GPU;
//!    their maps are the frame group's bindings 2 to 5, which materials
//!    sample;
//! 1. [`reflection`] (half resolution): the sky and the props mirrored in the
//!    road plane, shaded forward: the planar reflection of the thesis;
//! 2. [`gbuffer`]: the props with their own fragment stage and the road with
//!    the material's generated `fs_material`, into the contract's targets;
//! 3. [`lighting`]: GGX + Smith + Fresnel-Schlick for the sun, lamps and
//!    headlights, energy-conserving diffuse, sky ambient, the planar reflection
//!    (distorted by the normal, stretched by roughness), standing water as
//!    water (its waves are the material's normal), extinction from the rain; then exposure and the ACES
//!    fit into the sRGB output, beside the linear radiance;
//! 4. [`effects`] (when the frame has effects): the particle systems of
//!    effect graphs, simulated at a fixed step and blended over the linear
//!    radiance, which it then tone maps into the output again.
//!
//! Before the frame is encoded each pass prepares what must be submitted
//! first (the simulations' steps), the effects before the rest: the water
//! takes the [`landings`] of the effects' drops on the ripple tile.

pub mod effects;
pub mod gbuffer;
pub mod landings;
pub mod lighting;
pub mod reflection;
pub mod water;

use crate::material::MaterialPass;
use crate::renderer::FrameState;
use crate::targets::Targets;
use rainforge_codegen::contract::PRELUDE;

pub(crate) const COMMON: &str = include_str!("common.wgsl");
pub(crate) const FULLSCREEN: &str = include_str!("fullscreen.wgsl");
pub(crate) const PROPS: &str = include_str!("props.wgsl");

/// A target passes read and write.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum Resource {
    /// The planar reflection (and its depth).
    Reflection,
    /// The contract's G-buffer targets.
    GBuffer,
    /// The scene's depth.
    Depth,
    /// Linear radiance.
    Hdr,
    /// The tone-mapped image.
    Output,
    /// The water simulations' maps (frame group, bindings 2 to 5).
    Water,
}

/// What every pass of a frame may use: the targets, the frame's uniforms
/// (as bind groups), the scene's geometry and the material.
pub struct FrameContext<'a> {
    pub targets: &'a Targets,
    pub state: &'a FrameState,
    /// Group 0 for the main camera, and for the camera mirrored in the road.
    pub frame_group: &'a wgpu::BindGroup,
    pub reflect_frame_group: &'a wgpu::BindGroup,
    pub geometry: &'a Geometry,
    /// The cars of this frame: where they are, how fast, and every wheel's
    /// contact point, velocity and the water film under it.
    pub cars: &'a [crate::traffic::CarState],
    pub(crate) material: &'a MaterialPass,
    /// Where the material holds standing water.
    pub(crate) water: Option<&'a crate::material::WaterProbe>,
    /// The water simulations (the effects' landings strike the ripples).
    pub(crate) water_sim: &'a water::WaterPass,
    /// Which material this is (it counts the renderer's material swaps).
    pub(crate) material_generation: u64,
    pub(crate) frame: &'a crate::uniforms::FrameUniform,
    pub(crate) lighting: &'a crate::uniforms::LightingUniform,
}

/// The scene's vertex buffers, with their vertex counts.
pub struct Geometry {
    pub road: (wgpu::Buffer, u32),
    pub props: (wgpu::Buffer, u32),
    /// The cars of the frame, rewritten from the frame's time before each
    /// frame, and how many of its vertices are in use.
    pub cars: wgpu::Buffer,
    pub car_vertices: std::sync::atomic::AtomicU32,
}

impl Geometry {
    /// Draws the props and the cars with the pipeline set.
    pub fn draw_props(&self, pass: &mut wgpu::RenderPass<'_>) {
        let cars = self.car_vertices.load(std::sync::atomic::Ordering::Relaxed);
        for (buffer, n) in [(&self.props.0, self.props.1), (&self.cars, cars)] {
            if n > 0 {
                pass.set_vertex_buffer(0, buffer.slice(..));
                pass.draw(0..n, 0..1);
            }
        }
    }
}

/// What the passes share when they are built.
pub struct Shared<'a> {
    pub device: &'a wgpu::Device,
    /// Group 0: the frame uniform (binding 0) and the lighting uniform (1).
    pub frame_layout: &'a wgpu::BindGroupLayout,
    pub linear_clamp: &'a wgpu::Sampler,
}

/// One pass of the frame.
pub trait Pass {
    fn name(&self) -> &'static str;
    /// Targets the pass reads, written by passes before it.
    fn reads(&self) -> &'static [Resource];
    /// Targets the pass writes.
    fn writes(&self) -> &'static [Resource];
    /// Whether the pass runs in this frame.
    fn enabled(&self, state: &FrameState) -> bool {
        let _ = state;
        true
    }
    /// (Re)binds the targets the pass reads, after they were (re)made.
    fn bind(&mut self, shared: &Shared, targets: &Targets) {
        let _ = (shared, targets);
    }
    /// Work before the frame's encoder: what must be submitted first
    /// (simulation steps).
    fn prepare(
        &self,
        gpu: &crate::gpu::Gpu,
        ctx: &FrameContext,
    ) -> Result<(), crate::gpu::RenderError> {
        let _ = (gpu, ctx);
        Ok(())
    }
    fn encode(&self, ctx: &FrameContext, enc: &mut wgpu::CommandEncoder);
    /// The effects pass, if this is it.
    fn as_effects(&self) -> Option<&effects::EffectsPass> {
        None
    }
    /// The water pass, if this is it.
    fn as_water(&self) -> Option<&water::WaterPass> {
        None
    }
}

/// An order for the passes in which every pass comes after the passes that
/// write what it reads, and otherwise keeps its place in the list. Refuses a
/// read nothing writes, and passes that need each other.
pub fn order(passes: &[&dyn Pass]) -> Result<Vec<usize>, String> {
    let n = passes.len();
    let mut needs: Vec<Vec<usize>> = vec![Vec::new(); n];
    for (j, p) in passes.iter().enumerate() {
        for r in p.reads() {
            let writers: Vec<usize> = (0..n)
                .filter(|&i| i != j && passes[i].writes().contains(r))
                .collect();
            if writers.is_empty() {
                return Err(format!(
                    "pass {:?} reads {r:?}, which no pass writes",
                    p.name()
                ));
            }
            needs[j].extend(writers);
        }
    }
    let mut done = vec![false; n];
    let mut out = Vec::with_capacity(n);
    while out.len() < n {
        let next = (0..n).find(|&j| !done[j] && needs[j].iter().all(|&i| done[i]));
        match next {
            Some(j) => {
                done[j] = true;
                out.push(j);
            }
            None => {
                let stuck: Vec<&str> = (0..n)
                    .filter(|&j| !done[j])
                    .map(|j| passes[j].name())
                    .collect();
                return Err(format!("passes {stuck:?} read each other's targets"));
            }
        }
    }
    Ok(out)
}

/// The shaders of the runtime, without a material, as one WGSL text per
/// module (for validation and tests).
pub fn runtime_modules() -> [(&'static str, String); 4] {
    [
        ("props", format!("{PRELUDE}{COMMON}{PROPS}")),
        ("sky", format!("{PRELUDE}{COMMON}{FULLSCREEN}")),
        (
            "lighting",
            format!("{PRELUDE}{COMMON}{FULLSCREEN}{}", lighting::WGSL),
        ),
        (
            "tonemap",
            format!("{PRELUDE}{COMMON}{FULLSCREEN}{}", effects::TONEMAP),
        ),
    ]
}

/// A colour attachment cleared to transparent black.
pub(crate) fn clear(view: &wgpu::TextureView) -> Option<wgpu::RenderPassColorAttachment<'_>> {
    Some(wgpu::RenderPassColorAttachment {
        view,
        depth_slice: None,
        resolve_target: None,
        ops: wgpu::Operations {
            load: wgpu::LoadOp::Clear(wgpu::Color::TRANSPARENT),
            store: wgpu::StoreOp::Store,
        },
    })
}

/// A depth attachment cleared to the far plane.
pub(crate) fn clear_depth(
    view: &wgpu::TextureView,
) -> Option<wgpu::RenderPassDepthStencilAttachment<'_>> {
    Some(wgpu::RenderPassDepthStencilAttachment {
        view,
        depth_ops: Some(wgpu::Operations {
            load: wgpu::LoadOp::Clear(1.0),
            store: wgpu::StoreOp::Store,
        }),
        stencil_ops: None,
    })
}

/// A render pass over `color` (and `depth`), labelled.
pub(crate) fn begin<'e>(
    enc: &'e mut wgpu::CommandEncoder,
    label: &'static str,
    color: &[Option<wgpu::RenderPassColorAttachment<'_>>],
    depth: Option<wgpu::RenderPassDepthStencilAttachment<'_>>,
) -> wgpu::RenderPass<'e> {
    enc.begin_render_pass(&wgpu::RenderPassDescriptor {
        label: Some(label),
        color_attachments: color,
        depth_stencil_attachment: depth,
        timestamp_writes: None,
        occlusion_query_set: None,
        multiview_mask: None,
    })
}

/// A shader module from WGSL.
pub(crate) fn module(
    device: &wgpu::Device,
    label: &'static str,
    wgsl: String,
) -> wgpu::ShaderModule {
    device.create_shader_module(wgpu::ShaderModuleDescriptor {
        label: Some(label),
        source: wgpu::ShaderSource::Wgsl(wgsl.into()),
    })
}

/// The vertex layout of props (and cars).
pub(crate) fn prop_layout() -> wgpu::VertexBufferLayout<'static> {
    const ATTRS: [wgpu::VertexAttribute; 4] =
        wgpu::vertex_attr_array![0 => Float32x3, 1 => Float32x3, 2 => Float32x4, 3 => Float32x4];
    wgpu::VertexBufferLayout {
        array_stride: std::mem::size_of::<crate::scene::PropVertex>() as u64,
        step_mode: wgpu::VertexStepMode::Vertex,
        attributes: &ATTRS,
    }
}

pub(crate) fn uniform_entry(binding: u32) -> wgpu::BindGroupLayoutEntry {
    wgpu::BindGroupLayoutEntry {
        binding,
        visibility: wgpu::ShaderStages::VERTEX | wgpu::ShaderStages::FRAGMENT,
        ty: wgpu::BindingType::Buffer {
            ty: wgpu::BufferBindingType::Uniform,
            has_dynamic_offset: false,
            min_binding_size: None,
        },
        count: None,
    }
}

pub(crate) fn texture_entry(
    binding: u32,
    sample_type: wgpu::TextureSampleType,
) -> wgpu::BindGroupLayoutEntry {
    wgpu::BindGroupLayoutEntry {
        binding,
        visibility: wgpu::ShaderStages::FRAGMENT,
        ty: wgpu::BindingType::Texture {
            sample_type,
            view_dimension: wgpu::TextureViewDimension::D2,
            multisampled: false,
        },
        count: None,
    }
}

pub(crate) fn sampler_entry(binding: u32) -> wgpu::BindGroupLayoutEntry {
    wgpu::BindGroupLayoutEntry {
        binding,
        visibility: wgpu::ShaderStages::FRAGMENT,
        ty: wgpu::BindingType::Sampler(wgpu::SamplerBindingType::Filtering),
        count: None,
    }
}

pub(crate) const FLOAT: wgpu::TextureSampleType =
    wgpu::TextureSampleType::Float { filterable: true };

pub(crate) fn target(format: wgpu::TextureFormat) -> Option<wgpu::ColorTargetState> {
    Some(wgpu::ColorTargetState {
        format,
        blend: None,
        write_mask: wgpu::ColorWrites::ALL,
    })
}

pub(crate) fn depth_state(
    write: bool,
    compare: wgpu::CompareFunction,
) -> Option<wgpu::DepthStencilState> {
    Some(wgpu::DepthStencilState {
        format: crate::targets::DEPTH,
        depth_write_enabled: Some(write),
        depth_compare: Some(compare),
        stencil: Default::default(),
        bias: Default::default(),
    })
}

pub(crate) struct PipelineSpec<'a> {
    pub(crate) label: &'static str,
    pub(crate) module: &'a wgpu::ShaderModule,
    pub(crate) vs: &'static str,
    pub(crate) fs: &'static str,
    pub(crate) buffers: &'a [Option<wgpu::VertexBufferLayout<'a>>],
    pub(crate) layouts: &'a [Option<&'a wgpu::BindGroupLayout>],
    pub(crate) targets: &'a [Option<wgpu::ColorTargetState>],
    pub(crate) depth: Option<wgpu::DepthStencilState>,
}

pub(crate) fn pipeline(device: &wgpu::Device, s: PipelineSpec) -> wgpu::RenderPipeline {
    let layout = device.create_pipeline_layout(&wgpu::PipelineLayoutDescriptor {
        label: Some(s.label),
        bind_group_layouts: s.layouts,
        immediate_size: 0,
    });
    device.create_render_pipeline(&wgpu::RenderPipelineDescriptor {
        label: Some(s.label),
        layout: Some(&layout),
        vertex: wgpu::VertexState {
            module: s.module,
            entry_point: Some(s.vs),
            compilation_options: Default::default(),
            buffers: s.buffers,
        },
        primitive: wgpu::PrimitiveState::default(),
        depth_stencil: s.depth,
        multisample: Default::default(),
        fragment: Some(wgpu::FragmentState {
            module: s.module,
            entry_point: Some(s.fs),
            compilation_options: Default::default(),
            targets: s.targets,
        }),
        multiview_mask: None,
        cache: None,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    struct Fake(&'static str, &'static [Resource], &'static [Resource]);
    impl Pass for Fake {
        fn name(&self) -> &'static str {
            self.0
        }
        fn reads(&self) -> &'static [Resource] {
            self.1
        }
        fn writes(&self) -> &'static [Resource] {
            self.2
        }
        fn encode(&self, _: &FrameContext, _: &mut wgpu::CommandEncoder) {}
    }

    use Resource::*;
    const REFLECT: Fake = Fake("reflection", &[], &[Reflection]);
    const WATER: Fake = Fake("water", &[], &[Water]);
    const GBUF: Fake = Fake("g-buffer", &[Water], &[GBuffer, Depth]);
    const LIGHT: Fake = Fake("lighting", &[GBuffer, Depth, Reflection], &[Hdr]);
    const POST: Fake = Fake("post", &[Hdr], &[Output]);
    // the renderer's own list: lighting writes the output itself
    const LIT: Fake = Fake("lighting", &[GBuffer, Depth, Reflection], &[Hdr, Output]);

    fn names(passes: &[&dyn Pass]) -> Vec<&'static str> {
        order(passes)
            .unwrap()
            .into_iter()
            .map(|i| passes[i].name())
            .collect()
    }

    #[test]
    fn passes_run_after_what_they_read() {
        let want = ["water", "reflection", "g-buffer", "lighting", "post"];
        assert_eq!(names(&[&WATER, &REFLECT, &GBUF, &LIGHT, &POST]), want);
        // whatever the list's order
        assert_eq!(
            names(&[&POST, &LIGHT, &GBUF, &REFLECT, &WATER]),
            ["reflection", "water", "g-buffer", "lighting", "post"]
        );
        assert_eq!(
            names(&[&LIGHT, &POST, &REFLECT, &GBUF, &WATER]),
            ["reflection", "water", "g-buffer", "lighting", "post"]
        );
    }

    #[test]
    fn the_renderers_passes_are_in_order() {
        assert_eq!(
            names(&[&WATER, &LIT, &GBUF, &REFLECT]),
            ["water", "g-buffer", "reflection", "lighting"]
        );
    }

    #[test]
    fn a_read_nothing_writes_or_a_loop_is_refused() {
        let e = order(&[&LIGHT, &POST]).unwrap_err();
        assert!(e.contains("lighting") && e.contains("GBuffer"), "{e}");
        let a = Fake("a", &[Hdr], &[Output]);
        let b = Fake("b", &[Output], &[Hdr]);
        assert!(order(&[&a, &b]).unwrap_err().contains("each other"));
    }
}
