//! The planar reflection (thesis 4.4.1): the sky, the surfaces standing on the road and the cars mirrored in
//! the road's plane (its height found from the scene:
//! [`crate::scene::binding::mirror_height`]), shaded forward at half resolution. The
//! lighting pass reads it where the surfaces facing up near that plane
//! reflect (the road, the pavements, the kerbs' tops). The sky's fragment stage is in
//! `fullscreen.wgsl`, the cars' and surfaces' in `surface_forward.wgsl`
//! (over the forward shading of `props.wgsl`).

use super::{FrameContext, Pass, Resource, Shared};
use crate::frame::FrameState;
use crate::frame::{COMMON, FULLSCREEN};
use crate::gpu::{PipelineSpec, begin, clear, clear_depth, depth_state, module, pipeline, target};
use crate::targets::REFLECTION;
use rainforge_codegen::contract::PRELUDE;

const PROPS: &str = include_str!("props.wgsl");
const SURFACE_FORWARD: &str = include_str!("surface_forward.wgsl");

/// The planar reflection's module: the forward shading of `props.wgsl`
/// over the `wet.porous` node's helper, and the surfaces' vertex stage.
pub(crate) fn reflected_surfaces_source() -> String {
    format!(
        "{PRELUDE}{COMMON}{}{PROPS}{SURFACE_FORWARD}",
        rainforge_codegen::helper_source(&["rf_wet_porous"])
    )
}

pub struct ReflectionPass {
    sky: wgpu::RenderPipeline,
    surfaces: wgpu::RenderPipeline,
}

impl ReflectionPass {
    pub fn new(s: &Shared) -> ReflectionPass {
        let sky_module = module(s.device, "sky", format!("{PRELUDE}{COMMON}{FULLSCREEN}"));
        let sky = pipeline(
            s.device,
            PipelineSpec {
                label: "sky (reflected)",
                module: &sky_module,
                vs: "vs_fullscreen",
                fs: "fs_sky",
                buffers: &[],
                layouts: &[Some(s.frame_layout)],
                targets: &[target(REFLECTION)],
                depth: depth_state(false, wgpu::CompareFunction::Always),
            },
        );
        let surface_module = module(
            s.device,
            "surfaces (reflected)",
            reflected_surfaces_source(),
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
                targets: &[target(REFLECTION)],
                depth: depth_state(true, wgpu::CompareFunction::Less),
            },
        );
        ReflectionPass { sky, surfaces }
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
        // the cars and what stands on the road, not the road (the mirror's
        // plane), each from its material's factors
        pass.set_pipeline(&self.surfaces);
        ctx.geometry.draw_cars(&mut pass, 3);
        let vp = glam::Mat4::from_cols_array_2d(&ctx.reflect_frame.view_proj);
        // the mirrored eye, onto the half-height target
        let cam = &ctx.state.camera;
        let eye = glam::Vec3::new(
            cam.position.x,
            2.0 * ctx.lighting.fog_color[3] - cam.position.y,
            cam.position.z,
        );
        let detail =
            crate::surfaces::Detail::of_camera(eye, cam.fov_y, ctx.targets.height.div_ceil(2));
        for slot in ctx.surfaces.slots() {
            if slot != crate::scene::binding::Slot::Road {
                ctx.surfaces.draw(&mut pass, slot, vp, detail, Some(3));
            }
        }
    }
}
