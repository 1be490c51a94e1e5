//! The G-buffer: the cars, then the scene's surfaces, each with its graph's
//! generated `fs_material` (the cars' parts and the surfaces not bound to a
//! graph the wet layer's, a bound graph; the road's last) (its pipeline
//! lives in [`crate::material`], so a material swap touches nothing here),
//! into the contract's four targets and the depth.

use super::{FrameContext, Pass, Resource, Shared};
use crate::gpu::{begin, clear, clear_depth};
use crate::scene::binding::Slot;
use rainforge_codegen::contract::SURFACE_GROUP;

pub struct GBufferPass;

impl GBufferPass {
    pub fn new(_: &Shared) -> GBufferPass {
        GBufferPass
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
        let wet = &ctx.surface_materials[0];
        pass.set_pipeline(&wet.pipeline);
        if let Some(g) = &wet.group {
            pass.set_bind_group(1, g, &[]);
        }
        ctx.geometry.draw_cars(&mut pass, SURFACE_GROUP);
        let vp = glam::Mat4::from_cols_array_2d(&ctx.frame.view_proj);
        let cam = &ctx.state.camera;
        let detail =
            crate::surfaces::Detail::of_camera(cam.position, cam.fov_y, ctx.targets.height);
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
            ctx.surfaces.draw(
                &mut pass,
                slot,
                vp,
                detail,
                m.surface.then_some(SURFACE_GROUP),
            );
        }
    }
}
