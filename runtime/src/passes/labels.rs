//! The frame's labels, for datasets: drawn after the effects, from the
//! frame that was rendered.
//! - **ids** ([`crate::targets::IDS`]): the cars and the scene's surfaces
//!   drawn again, at the levels of detail the G-buffer drew, with their own
//!   depth test, each writing its semantic class (a car also its place
//!   among the cars, from 1): what the G-buffer shows at each pixel;
//! - **values** ([`crate::targets::LABEL_VALUES`]): the frame's raw depth,
//!   the effects' opacity over the pixel (the HDR alpha after the effects:
//!   the product of what each let through), the G-buffer's wetness and
//!   standing water;
//! - **lens** ([`crate::targets::LABEL_LENS`]): the opacity of the drops
//!   on the glass (the lens effects, drawn last; the values' opacity is
//!   then the world's effects');
//! - **effects** ([`crate::targets::LABEL_EFFECTS`]): which effect hides
//!   most of the pixel and how much, which adds the largest share of its
//!   light without hiding it (a glow), the albedo's luminance (paint).
//!
//! The effects pass keeps the radiance before the effects and after each
//! ([`snapshot`]) and tone maps the frame without them; without effects,
//! this pass keeps the one layer and copies the output.

use super::{FrameContext, Pass, Resource, Shared};
use crate::gpu::{FLOAT, PipelineSpec, begin, module, pipeline, texture_entry, uniform_entry};
use crate::targets::{LabelTargets, Targets};
use rainforge_codegen::contract::PRELUDE;

const IDS_WGSL: &str = include_str!("labels.wgsl");
const VALUES_WGSL: &str = include_str!("label_values.wgsl");

/// The most effects a labelled frame tells apart (their numbers share a
/// half float with the glow's).
pub const MAX_LABELLED_EFFECTS: u32 = 31;

/// The id module: the prelude's frame, the car constants, the entries.
pub fn ids_source() -> String {
    format!(
        "{PRELUDE}const RF_CAR_CLASS: u32 = {}u;\nconst RF_VERTICES_PER_CAR: u32 = {}u;\n{IDS_WGSL}",
        crate::dataset::classes::CAR,
        crate::scene::traffic::vertices_per_car()
    )
}

/// The values module for a frame whose lens effects start at effect
/// number `lens_from` (0: none).
pub fn values_source(lens_from: u32) -> String {
    format!("const RF_LENS_FROM: u32 = {lens_from}u;\n{VALUES_WGSL}")
}

pub struct LabelPass {
    surface_ids: wgpu::RenderPipeline,
    car_ids: wgpu::RenderPipeline,
    values: wgpu::RenderPipeline,
    layout: wgpu::BindGroupLayout,
    group: Option<wgpu::BindGroup>,
    info: wgpu::Buffer,
    /// The effects the frame has.
    effects: u32,
}

impl LabelPass {
    pub fn new(s: &Shared, effects: u32, lens: u32) -> LabelPass {
        let device = s.device;
        let ids = module(device, "label ids", ids_source());
        let id_pipeline = |vs: &'static str| {
            pipeline(
                device,
                PipelineSpec {
                    label: "label ids",
                    module: &ids,
                    vs,
                    fs: "fs_ids",
                    buffers: &[Some(crate::frame::surface_vertex_layout())],
                    layouts: &[Some(s.frame_layout)],
                    targets: &[crate::gpu::target(crate::targets::IDS)],
                    depth: crate::gpu::depth_state(true, wgpu::CompareFunction::Less),
                },
            )
        };
        let surface_ids = id_pipeline("vs_surface_ids");
        let car_ids = id_pipeline("vs_car_ids");
        let layout = device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
            label: Some("label values"),
            entries: &[
                wgpu::BindGroupLayoutEntry {
                    binding: 0,
                    visibility: wgpu::ShaderStages::FRAGMENT,
                    ty: wgpu::BindingType::Texture {
                        sample_type: FLOAT,
                        view_dimension: wgpu::TextureViewDimension::D2Array,
                        multisampled: false,
                    },
                    count: None,
                },
                texture_entry(1, wgpu::TextureSampleType::Depth),
                texture_entry(2, FLOAT),
                texture_entry(3, FLOAT),
                texture_entry(4, FLOAT),
                uniform_entry(5),
            ],
        });
        // the lens effects are the last ones drawn
        let lens = lens.min(effects);
        let lens_from = if lens > 0 { effects - lens + 1 } else { 0 };
        let values_module = module(device, "label values", values_source(lens_from));
        let values = pipeline(
            device,
            PipelineSpec {
                label: "label values",
                module: &values_module,
                vs: "vs_values",
                fs: "fs_values",
                buffers: &[],
                layouts: &[Some(&layout)],
                targets: &[
                    crate::gpu::target(crate::targets::LABEL_VALUES),
                    crate::gpu::target(crate::targets::LABEL_EFFECTS),
                    crate::gpu::target(crate::targets::LABEL_LENS),
                ],
                depth: None,
            },
        );
        let info = device.create_buffer(&wgpu::BufferDescriptor {
            label: Some("label info"),
            size: 16,
            usage: wgpu::BufferUsages::UNIFORM | wgpu::BufferUsages::COPY_DST,
            mapped_at_creation: false,
        });
        LabelPass {
            surface_ids,
            car_ids,
            values,
            layout,
            group: None,
            info,
            effects,
        }
    }

    /// The effects drawn in frame `f`.
    fn drawn(&self, f: &crate::frame::FrameState) -> u32 {
        if f.effects { self.effects } else { 0 }
    }
}

/// Copies the frame's radiance into layer `layer` of the labels' snapshots.
pub(crate) fn snapshot(enc: &mut wgpu::CommandEncoder, t: &Targets, l: &LabelTargets, layer: u32) {
    if layer >= l.layers {
        return;
    }
    enc.copy_texture_to_texture(
        wgpu::TexelCopyTextureInfo {
            texture: &t.hdr_texture,
            mip_level: 0,
            origin: wgpu::Origin3d::ZERO,
            aspect: wgpu::TextureAspect::All,
        },
        wgpu::TexelCopyTextureInfo {
            texture: &l.snapshots,
            mip_level: 0,
            origin: wgpu::Origin3d {
                x: 0,
                y: 0,
                z: layer,
            },
            aspect: wgpu::TextureAspect::All,
        },
        wgpu::Extent3d {
            width: t.width,
            height: t.height,
            depth_or_array_layers: 1,
        },
    );
}

/// What the labels read: the G-buffer and depth (ids, depth), the frame
/// (the rain's opacity), and the effects' snapshots of it.
pub const READS: &[Resource] = &[
    Resource::GBuffer,
    Resource::Depth,
    Resource::Hdr,
    Resource::Output,
    Resource::LabelSnapshots,
];

impl Pass for LabelPass {
    fn name(&self) -> &'static str {
        "labels"
    }
    fn reads(&self) -> &'static [Resource] {
        READS
    }
    fn writes(&self) -> &'static [Resource] {
        // without effects it takes the one snapshot itself
        &[Resource::Labels, Resource::LabelSnapshots]
    }
    fn enabled(&self, f: &crate::frame::FrameState) -> bool {
        f.labels && self.group.is_some()
    }
    fn bind(&mut self, s: &Shared, t: &Targets) {
        self.group = t.labels.as_ref().map(|l| {
            let view = |v| wgpu::BindingResource::TextureView(v);
            s.device.create_bind_group(&wgpu::BindGroupDescriptor {
                label: Some("label values"),
                layout: &self.layout,
                entries: &[
                    wgpu::BindGroupEntry {
                        binding: 0,
                        resource: view(&l.snapshots_view),
                    },
                    wgpu::BindGroupEntry {
                        binding: 1,
                        resource: view(&t.depth),
                    },
                    wgpu::BindGroupEntry {
                        binding: 2,
                        resource: view(&t.gbuffer[0]),
                    },
                    wgpu::BindGroupEntry {
                        binding: 3,
                        resource: view(&t.gbuffer[2]),
                    },
                    wgpu::BindGroupEntry {
                        binding: 4,
                        resource: view(&t.gbuffer[3]),
                    },
                    wgpu::BindGroupEntry {
                        binding: 5,
                        resource: self.info.as_entire_binding(),
                    },
                ],
            })
        });
    }
    fn prepare(
        &self,
        gpu: &crate::gpu::Gpu,
        ctx: &FrameContext,
    ) -> Result<(), crate::gpu::RenderError> {
        let info = [self.drawn(ctx.state), 0, 0, 0];
        gpu.queue
            .write_buffer(&self.info, 0, bytemuck::cast_slice(&info));
        Ok(())
    }
    fn encode(&self, ctx: &FrameContext, enc: &mut wgpu::CommandEncoder) {
        let (t, Some(l), Some(group)) = (ctx.targets, ctx.targets.labels.as_ref(), &self.group)
        else {
            return;
        };
        if self.drawn(ctx.state) == 0 {
            // no effects drew: the frame is its own frame without them
            snapshot(enc, t, l, 0);
            enc.copy_texture_to_texture(
                t.output.as_image_copy(),
                l.wet.as_image_copy(),
                wgpu::Extent3d {
                    width: t.width,
                    height: t.height,
                    depth_or_array_layers: 1,
                },
            );
        }
        {
            let mut pass = begin(
                enc,
                "label ids",
                &[crate::gpu::clear(&l.ids_view)],
                crate::gpu::clear_depth(&l.ids_depth),
            );
            pass.set_bind_group(0, ctx.frame_group, &[]);
            pass.set_pipeline(&self.car_ids);
            ctx.geometry.cars.draw_all(&mut pass);
            pass.set_pipeline(&self.surface_ids);
            let vp = glam::Mat4::from_cols_array_2d(&ctx.frame.view_proj);
            let cam = &ctx.state.camera;
            let detail = crate::surfaces::Detail::of_camera(cam.position, cam.fov_y, t.height);
            ctx.surfaces.draw_every(&mut pass, vp, detail, true);
        }
        let mut pass = begin(
            enc,
            "label values",
            &[
                crate::gpu::clear(&l.values_view),
                crate::gpu::clear(&l.effects_view),
                crate::gpu::clear(&l.lens_view),
            ],
            None,
        );
        pass.set_pipeline(&self.values);
        pass.set_bind_group(0, group, &[]);
        pass.draw(0..3, 0..1);
    }
}
