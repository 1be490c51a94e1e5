//! The G-buffer: the props with their own fragment stage (`props.wgsl`),
//! then the road with the material's generated `fs_material` (its pipeline
//! lives in [`crate::material`], so a material swap touches nothing here),
//! into the contract's four targets and the depth.

use super::{FrameContext, PROPS, Pass, Resource, Shared};
use crate::frame::COMMON;
use crate::frame::prop_layout;
use crate::gpu::{PipelineSpec, begin, clear, clear_depth, depth_state, module, pipeline, target};
use crate::targets::GBUFFER;
use rainforge_codegen::contract::PRELUDE;

pub struct GBufferPass {
    props: wgpu::RenderPipeline,
}

impl GBufferPass {
    pub fn new(s: &Shared) -> GBufferPass {
        let props_module = module(s.device, "props", format!("{PRELUDE}{COMMON}{PROPS}"));
        let targets: Vec<_> = GBUFFER.iter().map(|f| target(*f)).collect();
        let props = pipeline(
            s.device,
            PipelineSpec {
                label: "props",
                module: &props_module,
                vs: "vs_props",
                fs: "fs_props_gbuffer",
                buffers: &[Some(prop_layout())],
                layouts: &[Some(s.frame_layout)],
                targets: &targets,
                depth: depth_state(true, wgpu::CompareFunction::Less),
            },
        );
        GBufferPass { props }
    }
}

impl Pass for GBufferPass {
    fn name(&self) -> &'static str {
        "g-buffer"
    }
    fn reads(&self) -> &'static [Resource] {
        // the material samples the water maps
        &[Resource::Water]
    }
    fn writes(&self) -> &'static [Resource] {
        &[Resource::GBuffer, Resource::Depth]
    }
    fn encode(&self, ctx: &FrameContext, enc: &mut wgpu::CommandEncoder) {
        let t = ctx.targets;
        let attachments: Vec<_> = t.gbuffer.iter().map(clear).collect();
        let mut pass = begin(enc, "g-buffer", &attachments, clear_depth(&t.depth));
        pass.set_bind_group(0, ctx.frame_group, &[]);
        // props first: they hide much of the road's fragments
        pass.set_pipeline(&self.props);
        ctx.geometry.draw_props(&mut pass);
        pass.set_pipeline(&ctx.material.pipeline);
        if let Some(g) = &ctx.material.group {
            pass.set_bind_group(1, g, &[]);
        }
        let (road, n) = &ctx.geometry.road;
        pass.set_vertex_buffer(0, road.slice(..));
        pass.draw(0..*n, 0..1);
    }
}
