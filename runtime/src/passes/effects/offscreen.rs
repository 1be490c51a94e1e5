//! Off-screen particles: an effect whose output asks for half or quarter
//! resolution is drawn into targets of that size, against the scene's
//! depth brought down to it (the nearest depth of each block), and
//! composited over the frame's radiance with an upsample that keeps to the
//! scene's depth edges (`offscreen.wgsl`).

use super::build;

const WGSL: &str = include_str!("offscreen.wgsl");

/// The pipelines of one resolution factor, and its targets once bound.
pub(super) struct Offscreen {
    pub(super) factor: u32,
    down: wgpu::RenderPipeline,
    composite: wgpu::RenderPipeline,
    down_layout: wgpu::BindGroupLayout,
    composite_layout: wgpu::BindGroupLayout,
    bound: Option<Bound>,
}

struct Bound {
    color: wgpu::TextureView,
    depth: wgpu::TextureView,
    down_group: wgpu::BindGroup,
    composite_group: wgpu::BindGroup,
}

impl Offscreen {
    pub(super) fn new(device: &wgpu::Device, factor: u32) -> Offscreen {
        let raw = wgpu::TextureSampleType::Float { filterable: false };
        let depth = wgpu::TextureSampleType::Depth;
        let down_layout = device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
            label: Some("off-screen depth"),
            entries: &[crate::gpu::texture_entry(0, depth)],
        });
        let composite_layout = device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
            label: Some("off-screen composite"),
            entries: &[
                crate::gpu::texture_entry(0, depth),
                crate::gpu::texture_entry(1, raw),
                crate::gpu::texture_entry(2, depth),
            ],
        });
        let module = crate::gpu::module(
            device,
            "off-screen particles",
            format!(
                "const RF_FACTOR: i32 = {factor};\nconst RF_NEAR: f32 = {:?};\nconst RF_FAR: f32 = {:?};\n{WGSL}",
                crate::scene::NEAR_M,
                crate::scene::FAR_M
            ),
        );
        let down = crate::gpu::pipeline(
            device,
            crate::gpu::PipelineSpec {
                label: "off-screen depth",
                module: &module,
                vs: "vs_offscreen",
                fs: "fs_depth_down",
                buffers: &[],
                layouts: &[Some(&down_layout)],
                targets: &[],
                depth: crate::gpu::depth_state(true, wgpu::CompareFunction::Always),
            },
        );
        let composite = crate::gpu::pipeline(
            device,
            crate::gpu::PipelineSpec {
                label: "off-screen composite",
                module: &module,
                vs: "vs_offscreen",
                fs: "fs_composite",
                buffers: &[],
                layouts: &[Some(&composite_layout)],
                targets: &build::premultiplied(device),
                depth: None,
            },
        );
        Offscreen {
            factor,
            down,
            composite,
            down_layout,
            composite_layout,
            bound: None,
        }
    }

    /// Its targets for a frame of the targets' size.
    pub(super) fn bind(&mut self, device: &wgpu::Device, t: &crate::targets::Targets) {
        let (w, h) = (
            t.width.div_ceil(self.factor).max(1),
            t.height.div_ceil(self.factor).max(1),
        );
        let texture = |label: &str, format: wgpu::TextureFormat| {
            crate::targets::texture(device, label, w, h, format, wgpu::TextureUsages::empty())
                .create_view(&Default::default())
        };
        let color = texture("off-screen radiance", crate::targets::hdr(device));
        let depth = texture("off-screen depth", crate::targets::DEPTH);
        let down_group = device.create_bind_group(&wgpu::BindGroupDescriptor {
            label: Some("off-screen depth"),
            layout: &self.down_layout,
            entries: &[wgpu::BindGroupEntry {
                binding: 0,
                resource: wgpu::BindingResource::TextureView(&t.depth),
            }],
        });
        let composite_group = device.create_bind_group(&wgpu::BindGroupDescriptor {
            label: Some("off-screen composite"),
            layout: &self.composite_layout,
            entries: &[
                wgpu::BindGroupEntry {
                    binding: 0,
                    resource: wgpu::BindingResource::TextureView(&t.depth),
                },
                wgpu::BindGroupEntry {
                    binding: 1,
                    resource: wgpu::BindingResource::TextureView(&color),
                },
                wgpu::BindGroupEntry {
                    binding: 2,
                    resource: wgpu::BindingResource::TextureView(&depth),
                },
            ],
        });
        self.bound = Some(Bound {
            color,
            depth,
            down_group,
            composite_group,
        });
    }

    /// Drops its targets (no effect draws at this resolution at the
    /// targets' size).
    pub(super) fn unbind(&mut self) {
        self.bound = None;
    }

    /// Its depth target (the scene's depth at this resolution), once bound.
    pub(super) fn depth(&self) -> Option<&wgpu::TextureView> {
        self.bound.as_ref().map(|b| &b.depth)
    }

    /// The scene's depth brought down to this resolution (once a frame,
    /// before the first effect drawn at it).
    pub(super) fn encode_depth(&self, enc: &mut wgpu::CommandEncoder) {
        let Some(b) = &self.bound else { return };
        let mut pass = crate::gpu::begin(
            enc,
            "off-screen depth",
            &[],
            Some(wgpu::RenderPassDepthStencilAttachment {
                view: &b.depth,
                depth_ops: Some(wgpu::Operations {
                    load: wgpu::LoadOp::Clear(1.0),
                    store: wgpu::StoreOp::Store,
                }),
                stencil_ops: None,
            }),
        );
        pass.set_pipeline(&self.down);
        pass.set_bind_group(0, &b.down_group, &[]);
        pass.draw(0..3, 0..1);
    }

    /// A pass drawing into this resolution's radiance against its depth:
    /// cleared first (nothing added, everything let through) where `clear`,
    /// else over what the frame's earlier effects drew at it.
    pub(super) fn begin<'e>(
        &self,
        enc: &'e mut wgpu::CommandEncoder,
        clear: bool,
    ) -> Option<wgpu::RenderPass<'e>> {
        self.pass(enc, true, clear)
    }

    /// The same without its depth (a draw that reads it: a rain layer).
    pub(super) fn begin_color<'e>(
        &self,
        enc: &'e mut wgpu::CommandEncoder,
        clear: bool,
    ) -> Option<wgpu::RenderPass<'e>> {
        self.pass(enc, false, clear)
    }

    fn pass<'e>(
        &self,
        enc: &'e mut wgpu::CommandEncoder,
        with_depth: bool,
        clear: bool,
    ) -> Option<wgpu::RenderPass<'e>> {
        let b = self.bound.as_ref()?;
        let depth = with_depth.then(|| wgpu::RenderPassDepthStencilAttachment {
            view: &b.depth,
            depth_ops: Some(wgpu::Operations {
                load: wgpu::LoadOp::Load,
                store: wgpu::StoreOp::Store,
            }),
            stencil_ops: None,
        });
        Some(crate::gpu::begin(
            enc,
            "off-screen effect",
            &[Some(wgpu::RenderPassColorAttachment {
                view: &b.color,
                depth_slice: None,
                resolve_target: None,
                ops: wgpu::Operations {
                    load: if clear {
                        wgpu::LoadOp::Clear(wgpu::Color {
                            r: 0.0,
                            g: 0.0,
                            b: 0.0,
                            a: 1.0,
                        })
                    } else {
                        wgpu::LoadOp::Load
                    },
                    store: wgpu::StoreOp::Store,
                },
            })],
            depth,
        ))
    }

    /// What was drawn at this resolution, over the frame's radiance.
    pub(super) fn encode_composite(
        &self,
        enc: &mut wgpu::CommandEncoder,
        onto: &wgpu::TextureView,
    ) {
        let Some(b) = &self.bound else { return };
        let mut pass =
            crate::gpu::begin(enc, "off-screen composite", &[crate::gpu::over(onto)], None);
        pass.set_pipeline(&self.composite);
        pass.set_bind_group(0, &b.composite_group, &[]);
        pass.draw(0..3, 0..1);
    }
}
