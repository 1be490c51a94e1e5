//! The effects' draws: the live particles' draw items, drawn into the
//! linear radiance, and the frame tone mapped again into the output.

use super::EffectsPass;
use super::offscreen::Offscreen;
use super::parts::*;

impl EffectsPass {
    /// Encodes the frame's draws of every effect.
    pub(super) fn draw(&self, ctx: &FrameContext, enc: &mut wgpu::CommandEncoder) {
        let frame_offset = (STEPS_PER_SUBMIT as u64 * SLOT) as u32;
        // a labelled frame keeps the radiance before the effects and after
        // each of them, for the labels to tell what each one covers
        let labels = ctx.targets.labels.as_ref();
        if let Some(l) = labels {
            crate::passes::labels::snapshot(enc, ctx.targets, l, 0);
        }
        // each lower resolution's depth, once, before its first effect;
        // what the effects draw at it waits there (each draw over the
        // last), composited over the frame once, after the last of the
        // world's effects (off-screen particles: one composite a
        // resolution, however many effects draw at it). A labelled frame
        // composites each draw at once instead, so that the snapshot after
        // each effect holds it: the order of what lies over what then
        // follows the effects', and the frame may differ from the one
        // without labels by that (a level of an 8-bit image at most, in
        // the frames measured).
        let mut low = LowFrame::new(self.offscreen.len(), labels.is_some());
        for (k, e) in self.effects.iter().enumerate() {
            // the lens effects after the world's: they refract its frame
            if e.lens.is_some() {
                continue;
            }
            {
                let mut pass = enc.begin_compute_pass(&wgpu::ComputePassDescriptor {
                    label: Some("effect draw list"),
                    timestamp_writes: None,
                });
                draw_list(&mut pass, e, frame_offset);
                if let Some(l) = &e.layer {
                    pass.set_pipeline(&l.count);
                    pass.dispatch_workgroups(1, 1, 1);
                }
            }
            let t = ctx.targets;
            let at = self
                .offscreen
                .iter()
                .position(|o| o.factor == e.interface.resolution);
            if let Some(i) = at {
                let o = &self.offscreen[i];
                let clear = low.before_draw(o, i, enc);
                if let Some(mut pass) = o.begin(enc, clear) {
                    pass.set_pipeline(&e.draw);
                    pass.set_bind_group(0, &e.frame_group, &[frame_offset]);
                    pass.set_bind_group(1, &e.params_group, &[]);
                    pass.set_bind_group(fx::DRAW_GROUP, &e.draw_group, &[]);
                    pass.draw_indirect(&e.indirect, fx::DRAW_ARGS_OFFSET);
                }
                low.after_draw(o, i, enc, &t.hdr);
            } else {
                let mut pass = crate::gpu::begin(
                    enc,
                    "effect",
                    &[crate::gpu::over(&t.hdr)],
                    Some(wgpu::RenderPassDepthStencilAttachment {
                        view: &t.depth,
                        depth_ops: Some(wgpu::Operations {
                            load: wgpu::LoadOp::Load,
                            store: wgpu::StoreOp::Store,
                        }),
                        stencil_ops: None,
                    }),
                );
                pass.set_pipeline(&e.draw);
                pass.set_bind_group(0, &e.frame_group, &[frame_offset]);
                pass.set_bind_group(1, &e.params_group, &[]);
                pass.set_bind_group(fx::DRAW_GROUP, &e.draw_group, &[]);
                pass.draw_indirect(&e.indirect, fx::DRAW_ARGS_OFFSET);
            }
            self.draw_layer(e, ctx, enc, frame_offset, &mut low);
            if let Some(l) = labels {
                crate::passes::labels::snapshot(enc, t, l, k as u32 + 1);
            }
        }
        low.finish(&self.offscreen, enc, &ctx.targets.hdr);
        self.draw_lens(ctx, enc, frame_offset);
        // and the frame without them, tone mapped as the frame is
        if let (Some(l), Some(group)) = (labels, &self.wet_group) {
            let mut pass = crate::gpu::begin(
                enc,
                "tone map without effects",
                &[crate::gpu::clear(&l.wet_view)],
                None,
            );
            pass.set_pipeline(&self.tonemap);
            pass.set_bind_group(0, ctx.frame_group, &[]);
            pass.set_bind_group(1, group, &[]);
            pass.draw(0..3, 0..1);
        }
        // the frame with its effects, tone mapped into the output
        let mut pass = crate::gpu::begin(
            enc,
            "tone map",
            &[crate::gpu::clear(&ctx.targets.output_view)],
            None,
        );
        pass.set_pipeline(&self.tonemap);
        pass.set_bind_group(0, ctx.frame_group, &[]);
        pass.set_bind_group(
            1,
            self.tonemap_group.as_ref().expect("bound to the targets"),
            &[],
        );
        pass.draw(0..3, 0..1);
    }

    /// The lens effects' draws: the frame so far copied, then each one's
    /// drops over it, refracting the copy.
    fn draw_lens(&self, ctx: &FrameContext, enc: &mut wgpu::CommandEncoder, frame_offset: u32) {
        let Some((scene, _)) = &self.lens_scene else {
            return;
        };
        let t = ctx.targets;
        enc.copy_texture_to_texture(
            t.hdr_texture.as_image_copy(),
            scene.as_image_copy(),
            wgpu::Extent3d {
                width: t.width,
                height: t.height,
                depth_or_array_layers: 1,
            },
        );
        for (k, e) in self.effects.iter().enumerate() {
            let Some(LensParts {
                state,
                draw_group: Some(group),
                ..
            }) = &e.lens
            else {
                continue;
            };
            enc.clear_buffer(state, 0, Some(fx::LENS_STATE_SIZE));
            {
                let mut pass = enc.begin_compute_pass(&wgpu::ComputePassDescriptor {
                    label: Some("lens draw list"),
                    timestamp_writes: None,
                });
                draw_list(&mut pass, e, frame_offset);
            }
            let mut pass = crate::gpu::begin(enc, "lens", &[crate::gpu::over(&t.hdr)], None);
            pass.set_pipeline(&e.draw);
            pass.set_bind_group(0, &e.frame_group, &[frame_offset]);
            pass.set_bind_group(1, &e.params_group, &[]);
            pass.set_bind_group(2, group, &[]);
            pass.draw_indirect(&e.indirect, fx::DRAW_ARGS_OFFSET);
            drop(pass);
            if let Some(l) = ctx.targets.labels.as_ref() {
                crate::passes::labels::snapshot(enc, ctx.targets, l, k as u32 + 1);
            }
        }
    }

    /// A rain layer's draw (the drops beyond its particles, per pixel, at
    /// its resolution: off screen and composited where that is below the
    /// frame's), where the effect has one and rain is layered.
    fn draw_layer(
        &self,
        e: &Effect,
        ctx: &FrameContext,
        enc: &mut wgpu::CommandEncoder,
        frame_offset: u32,
        low: &mut LowFrame,
    ) {
        let t = ctx.targets;
        let (Some(Layer { draw: pipeline, .. }), Some(group), false) =
            (&e.layer, &e.layer_group, ctx.state.full_rain_detail)
        else {
            return;
        };
        let at = self
            .offscreen
            .iter()
            .position(|o| o.factor == e.layer_factor);
        let draw = |pass: &mut wgpu::RenderPass<'_>| {
            pass.set_pipeline(pipeline);
            pass.set_bind_group(0, &e.frame_group, &[frame_offset]);
            pass.set_bind_group(1, &e.params_group, &[]);
            pass.set_bind_group(2, group, &[]);
            pass.draw(0..fx::LAYER_VERTICES, 0..1);
        };
        match at {
            Some(i) => {
                let o = &self.offscreen[i];
                let clear = low.before_draw(o, i, enc);
                if let Some(mut pass) = o.begin_color(enc, clear) {
                    draw(&mut pass);
                }
                low.after_draw(o, i, enc, &t.hdr);
            }
            None => {
                let mut pass =
                    crate::gpu::begin(enc, "rain layer", &[crate::gpu::over(&t.hdr)], None);
                draw(&mut pass);
            }
        }
    }
}

/// An effect's draw list for the frame: its live count scanned, then its
/// live particles' draw items written over the slots the last step's update
/// ran over.
fn draw_list(pass: &mut wgpu::ComputePass<'_>, e: &Effect, frame_offset: u32) {
    pass.set_bind_group(0, &e.frame_group, &[frame_offset]);
    pass.set_bind_group(1, &e.params_group, &[]);
    pass.set_bind_group(2, &e.storage_group, &[]);
    pass.set_pipeline(&e.scan);
    pass.dispatch_workgroups(1, 1, 1);
    pass.set_pipeline(&e.compact);
    pass.dispatch_workgroups_indirect(&e.dispatch, 16);
}

/// A frame's lower resolutions, as its effects draw at them: whether each
/// has the scene's depth brought down yet, and whether it holds draws not
/// yet composited (a labelled frame composites each draw at once).
struct LowFrame {
    depth_done: Vec<bool>,
    drawn: Vec<bool>,
    at_once: bool,
}

impl LowFrame {
    fn new(resolutions: usize, at_once: bool) -> LowFrame {
        LowFrame {
            depth_done: vec![false; resolutions],
            drawn: vec![false; resolutions],
            at_once,
        }
    }

    /// Before a draw at resolution `i`: its depth brought down once;
    /// whether the draw clears its target (nothing waits there).
    fn before_draw(&mut self, o: &Offscreen, i: usize, enc: &mut wgpu::CommandEncoder) -> bool {
        if !self.depth_done[i] {
            o.encode_depth(enc);
            self.depth_done[i] = true;
        }
        !self.drawn[i]
    }

    /// After it: waiting, or composited over `hdr` at once.
    fn after_draw(
        &mut self,
        o: &Offscreen,
        i: usize,
        enc: &mut wgpu::CommandEncoder,
        hdr: &wgpu::TextureView,
    ) {
        self.drawn[i] = !self.at_once;
        if self.at_once {
            o.encode_composite(enc, hdr);
        }
    }

    /// After the world's effects: what waits, composited over `hdr`.
    fn finish(
        &self,
        offscreen: &[Offscreen],
        enc: &mut wgpu::CommandEncoder,
        hdr: &wgpu::TextureView,
    ) {
        for (o, _) in offscreen.iter().zip(&self.drawn).filter(|(_, d)| **d) {
            o.encode_composite(enc, hdr);
        }
    }
}
