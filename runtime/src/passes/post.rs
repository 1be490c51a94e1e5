//! Post-processing (`post.wgsl`): exposure, the ACES fit, FXAA, into the
//! sRGB output.

use super::{
    COMMON, FLOAT, FULLSCREEN, FrameContext, Pass, PipelineSpec, Resource, Shared, begin, clear,
    module, pipeline, sampler_entry, target, texture_entry,
};
use crate::targets::{OUTPUT, Targets};
use rainforge_codegen::contract::PRELUDE;

pub(crate) const WGSL: &str = include_str!("post.wgsl");

pub struct PostPass {
    layout: wgpu::BindGroupLayout,
    pipeline: wgpu::RenderPipeline,
    group: Option<wgpu::BindGroup>,
}

impl PostPass {
    pub fn new(s: &Shared) -> PostPass {
        let layout = s
            .device
            .create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
                label: Some("tonemap inputs"),
                entries: &[texture_entry(0, FLOAT), sampler_entry(1)],
            });
        let m = module(
            s.device,
            "tonemap",
            format!("{PRELUDE}{COMMON}{FULLSCREEN}{WGSL}"),
        );
        let pipeline = pipeline(
            s.device,
            PipelineSpec {
                label: "tonemap",
                module: &m,
                vs: "vs_fullscreen",
                fs: "fs_tonemap",
                buffers: &[],
                layouts: &[Some(s.frame_layout), Some(&layout)],
                targets: &[target(OUTPUT)],
                depth: None,
            },
        );
        PostPass {
            layout,
            pipeline,
            group: None,
        }
    }
}

impl Pass for PostPass {
    fn name(&self) -> &'static str {
        "tonemap"
    }
    fn reads(&self) -> &'static [Resource] {
        &[Resource::Hdr]
    }
    fn writes(&self) -> &'static [Resource] {
        &[Resource::Output]
    }
    fn bind(&mut self, s: &Shared, t: &Targets) {
        self.group = Some(s.device.create_bind_group(&wgpu::BindGroupDescriptor {
            label: Some("tonemap inputs"),
            layout: &self.layout,
            entries: &[
                wgpu::BindGroupEntry {
                    binding: 0,
                    resource: wgpu::BindingResource::TextureView(&t.hdr),
                },
                wgpu::BindGroupEntry {
                    binding: 1,
                    resource: wgpu::BindingResource::Sampler(s.linear_clamp),
                },
            ],
        }));
    }
    fn encode(&self, ctx: &FrameContext, enc: &mut wgpu::CommandEncoder) {
        let mut pass = begin(enc, "tonemap", &[clear(&ctx.targets.output_view)], None);
        pass.set_bind_group(0, ctx.frame_group, &[]);
        pass.set_bind_group(1, self.group.as_ref().expect("bound to the targets"), &[]);
        pass.set_pipeline(&self.pipeline);
        pass.draw(0..3, 0..1);
    }
}
