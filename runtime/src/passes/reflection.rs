//! The planar reflection (thesis 4.4.1): the sky, the surfaces standing on the road and the cars mirrored in
//! the road plane y = 0, shaded forward at half resolution. The lighting
//! pass reads it where the road reflects. The sky's fragment stage is in
//! `fullscreen.wgsl`, the cars' in `props.wgsl`, the surfaces' vertex stage
//! in `surface_forward.wgsl`.

use super::{FrameContext, PROPS, Pass, Resource, SURFACE_FORWARD, Shared};
use crate::frame::FrameState;
use crate::frame::prop_layout;
use crate::frame::{COMMON, FULLSCREEN};
use crate::gpu::{PipelineSpec, begin, clear, clear_depth, depth_state, module, pipeline, target};
use crate::targets::HDR;
use rainforge_codegen::contract::PRELUDE;

pub struct ReflectionPass {
    sky: wgpu::RenderPipeline,
    props: wgpu::RenderPipeline,
    surfaces: wgpu::RenderPipeline,
}

impl ReflectionPass {
    pub fn new(s: &Shared) -> ReflectionPass {
        let sky_module = module(s.device, "sky", format!("{PRELUDE}{COMMON}{FULLSCREEN}"));
        let props_module = module(s.device, "props", format!("{PRELUDE}{COMMON}{PROPS}"));
        let sky = pipeline(
            s.device,
            PipelineSpec {
                label: "sky (reflected)",
                module: &sky_module,
                vs: "vs_fullscreen",
                fs: "fs_sky",
                buffers: &[],
                layouts: &[Some(s.frame_layout)],
                targets: &[target(HDR)],
                depth: depth_state(false, wgpu::CompareFunction::Always),
            },
        );
        let props = pipeline(
            s.device,
            PipelineSpec {
                label: "props (reflected)",
                module: &props_module,
                vs: "vs_props",
                fs: "fs_props_forward",
                buffers: &[Some(prop_layout())],
                layouts: &[Some(s.frame_layout)],
                targets: &[target(HDR)],
                depth: depth_state(true, wgpu::CompareFunction::Less),
            },
        );
        let surface_module = module(
            s.device,
            "surfaces (reflected)",
            format!("{PRELUDE}{COMMON}{PROPS}{SURFACE_FORWARD}"),
        );
        let surfaces = pipeline(
            s.device,
            PipelineSpec {
                label: "surfaces (reflected)",
                module: &surface_module,
                vs: "vs_surface",
                fs: "fs_props_forward",
                buffers: &[Some(crate::frame::surface_vertex_layout())],
                layouts: &[Some(s.frame_layout), None, None, Some(s.surface_layout)],
                targets: &[target(HDR)],
                depth: depth_state(true, wgpu::CompareFunction::Less),
            },
        );
        ReflectionPass {
            sky,
            props,
            surfaces,
        }
    }
}

impl Pass for ReflectionPass {
    fn name(&self) -> &'static str {
        "reflection"
    }
    fn reads(&self) -> &'static [Resource] {
        &[]
    }
    fn writes(&self) -> &'static [Resource] {
        &[Resource::Reflection]
    }
    fn enabled(&self, state: &FrameState) -> bool {
        state.reflections
    }
    fn encode(&self, ctx: &FrameContext, enc: &mut wgpu::CommandEncoder) {
        let t = ctx.targets;
        let mut pass = begin(
            enc,
            "reflection",
            &[clear(&t.reflection)],
            clear_depth(&t.reflection_depth),
        );
        pass.set_bind_group(0, ctx.reflect_frame_group, &[]);
        pass.set_pipeline(&self.sky);
        pass.draw(0..3, 0..1);
        pass.set_pipeline(&self.props);
        ctx.geometry.draw_cars(&mut pass);
        // what stands on the road, not the road (the mirror's plane)
        pass.set_pipeline(&self.surfaces);
        let vp = glam::Mat4::from_cols_array_2d(&ctx.reflect_frame.view_proj);
        for slot in ctx.surfaces.slots() {
            if slot != crate::scene::binding::Slot::Road {
                ctx.surfaces.draw(&mut pass, slot, vp, Some(3));
            }
        }
    }
}
