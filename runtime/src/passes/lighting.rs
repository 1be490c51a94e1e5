//! Deferred lighting (`lighting.wgsl`): reads the G-buffer, the depth and
//! the planar reflection; writes linear radiance and, tone mapped (exposure,
//! ACES), the sRGB output; the radiance alone where the effects draw into
//! it and tone map the frame after them (the frame is tone mapped once).

use super::{FrameContext, Pass, Resource, Shared};
use crate::frame::{COMMON, FULLSCREEN};
use crate::gpu::{
    FLOAT, PipelineSpec, begin, clear, module, pipeline, sampler_entry, target, texture_entry,
};
use crate::targets::{OUTPUT, Targets};
use rainforge_codegen::contract::PRELUDE;

pub(crate) const WGSL: &str = include_str!("lighting.wgsl");

pub struct LightingPass {
    layout: wgpu::BindGroupLayout,
    pipeline: wgpu::RenderPipeline,
    /// The radiance alone, for a frame a later pass tone maps.
    radiance_only: wgpu::RenderPipeline,
    group: Option<wgpu::BindGroup>,
}

impl LightingPass {
    pub fn new(s: &Shared) -> LightingPass {
        let layout = s
            .device
            .create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
                label: Some("lighting inputs"),
                entries: &[
                    texture_entry(0, FLOAT),
                    texture_entry(1, FLOAT),
                    texture_entry(2, FLOAT),
                    texture_entry(3, FLOAT),
                    texture_entry(4, wgpu::TextureSampleType::Depth),
                    texture_entry(5, FLOAT),
                    sampler_entry(6),
                ],
            });
        let m = module(
            s.device,
            "lighting",
            format!("{PRELUDE}{COMMON}{FULLSCREEN}{WGSL}"),
        );
        let layouts = [Some(s.frame_layout), Some(&layout)];
        let hdr = target(crate::targets::hdr(s.device));
        let both = [hdr.clone(), target(OUTPUT)];
        let radiance = [hdr];
        let spec = |fs, targets| PipelineSpec {
            label: "lighting",
            module: &m,
            vs: "vs_fullscreen",
            fs,
            buffers: &[],
            layouts: &layouts,
            targets,
            depth: None,
        };
        let pipeline_both = pipeline(s.device, spec("fs_lighting", &both));
        let radiance_only = pipeline(s.device, spec("fs_lighting_radiance", &radiance));
        LightingPass {
            layout,
            pipeline: pipeline_both,
            radiance_only,
            group: None,
        }
    }
}

fn tex(binding: u32, v: &wgpu::TextureView) -> wgpu::BindGroupEntry<'_> {
    wgpu::BindGroupEntry {
        binding,
        resource: wgpu::BindingResource::TextureView(v),
    }
}

impl Pass for LightingPass {
    fn name(&self) -> &'static str {
        "lighting"
    }
    fn reads(&self) -> &'static [Resource] {
        &[
            Resource::GBuffer,
            Resource::Depth,
            Resource::Reflection,
            Resource::SunMap,
        ]
    }
    fn writes(&self) -> &'static [Resource] {
        &[Resource::Hdr, Resource::Output]
    }
    fn bind(&mut self, s: &Shared, t: &Targets) {
        self.group = Some(s.device.create_bind_group(&wgpu::BindGroupDescriptor {
            label: Some("lighting inputs"),
            layout: &self.layout,
            entries: &[
                tex(0, &t.gbuffer[0]),
                tex(1, &t.gbuffer[1]),
                tex(2, &t.gbuffer[2]),
                tex(3, &t.gbuffer[3]),
                tex(4, &t.depth),
                tex(5, &t.reflection),
                wgpu::BindGroupEntry {
                    binding: 6,
                    resource: wgpu::BindingResource::Sampler(s.linear_clamp),
                },
            ],
        }));
    }
    fn encode(&self, ctx: &FrameContext, enc: &mut wgpu::CommandEncoder) {
        let t = ctx.targets;
        // tone mapped here, beside the radiance, unless a later pass (the
        // effects, drawn into the radiance) tone maps the frame
        let (targets, pipeline) = if ctx.tone_mapped_later {
            (&[clear(&t.hdr)][..], &self.radiance_only)
        } else {
            (&[clear(&t.hdr), clear(&t.output_view)][..], &self.pipeline)
        };
        let mut pass = begin(enc, "lighting", targets, None);
        pass.set_bind_group(0, ctx.frame_group, &[]);
        pass.set_bind_group(1, self.group.as_ref().expect("bound to the targets"), &[]);
        pass.set_pipeline(pipeline);
        pass.draw(0..3, 0..1);
    }
}
