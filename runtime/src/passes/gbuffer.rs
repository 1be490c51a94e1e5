//! The G-buffer: the cars with their own fragment stage (`props.wgsl`),
//! then the scene's surfaces, each with its graph's generated `fs_material`
//! (the wet layer, a bound graph; the road's last) (its pipeline
//! lives in [`crate::material`], so a material swap touches nothing here),
//! into the contract's four targets and the depth.

use super::{FrameContext, PROPS, Pass, Resource, Shared};
use crate::frame::COMMON;
use crate::frame::prop_layout;
use crate::gpu::{PipelineSpec, begin, clear, clear_depth, depth_state, module, pipeline, target};
use crate::scene::binding::Slot;
use crate::targets::GBUFFER;
use rainforge_codegen::contract::{PRELUDE, SURFACE_GROUP};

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
        // the materials sample the water maps and the rain map
        &[Resource::Water, Resource::RainMap]
    }
    fn writes(&self) -> &'static [Resource] {
        &[Resource::GBuffer, Resource::Depth]
    }
    fn encode(&self, ctx: &FrameContext, enc: &mut wgpu::CommandEncoder) {
        let t = ctx.targets;
        let attachments: Vec<_> = t.gbuffer.iter().map(clear).collect();
        let mut pass = begin(enc, "g-buffer", &attachments, clear_depth(&t.depth));
        pass.set_bind_group(0, ctx.frame_group, &[]);
        // the cars and what stands beside the road first: they hide much
        // of the road's fragments
        pass.set_pipeline(&self.props);
        ctx.geometry.draw_cars(&mut pass);
        let vp = glam::Mat4::from_cols_array_2d(&ctx.frame.view_proj);
        let mut slots = ctx.surfaces.slots();
        slots.sort_by_key(|s| *s == Slot::Road);
        for slot in slots {
            let m = match slot {
                Slot::Road => ctx.material,
                Slot::WetLayer => &ctx.surface_materials[0],
                Slot::Bound(i) => &ctx.surface_materials[1 + i],
            };
            pass.set_pipeline(&m.pipeline);
            if let Some(g) = &m.group {
                pass.set_bind_group(1, g, &[]);
            }
            ctx.surfaces
                .draw(&mut pass, slot, vp, m.surface.then_some(SURFACE_GROUP));
        }
    }
}
