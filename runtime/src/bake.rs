//! Bakes a compiled field graph to textures on the GPU: every output at
//! every texel of a square of `size` texels, in tiles of at most
//! [`TILE`] texels a side (the GPU holds one tile of each output at a time),
//! each tile read back and encoded into the output's channels and bits.

use crate::gpu::{Gpu, RenderError};
use bytemuck::{Pod, Zeroable};
use rainforge_codegen::Interface;
use rainforge_codegen::field_contract as fc;
use rainforge_graph::Value;
use std::collections::BTreeMap;
use std::time::{Duration, Instant};

/// Sides a bake may have: powers of two in this range.
pub const MIN_SIZE: u32 = 16;
pub const MAX_SIZE: u32 = 8192;
/// Most texels a side the GPU bakes at once.
pub const TILE: u32 = 2048;

/// The `FieldFrame` uniform of the field contract.
#[repr(C)]
#[derive(Debug, Clone, Copy, Pod, Zeroable)]
pub struct FieldFrame {
    pub size: u32,
    pub seed: u32,
    pub origin: [u32; 2],
    pub tile: u32,
    pub pad: [u32; 3],
}

/// Bits per channel of a baked texture.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Bits {
    Eight,
    Sixteen,
    Float,
}

impl Bits {
    pub fn parse(s: &str) -> Option<Bits> {
        match s {
            "8" => Some(Bits::Eight),
            "16" => Some(Bits::Sixteen),
            "float" => Some(Bits::Float),
            _ => None,
        }
    }
    pub fn name(self) -> &'static str {
        match self {
            Bits::Eight => "8",
            Bits::Sixteen => "16",
            Bits::Float => "float",
        }
    }
}

/// One baked texture: its texels row by row (row 0 at v = 0), `channels`
/// per texel (1 grey, 3 rgb, 4 rgba) of `bits` each.
#[derive(Debug, Clone, PartialEq)]
pub struct Baked {
    pub name: String,
    pub size: u32,
    pub channels: usize,
    pub bits: Bits,
    /// u8, u16 or f32 per channel (little-endian words for the last two).
    pub data: Vec<u8>,
}

impl Baked {
    /// Channel `c` of texel (x, y), in [0, 1] for 8 and 16 bits.
    pub fn value(&self, x: u32, y: u32, c: usize) -> f32 {
        let i = (y as usize * self.size as usize + x as usize) * self.channels + c;
        match self.bits {
            Bits::Eight => self.data[i] as f32 / 255.0,
            Bits::Sixteen => {
                u16::from_le_bytes([self.data[2 * i], self.data[2 * i + 1]]) as f32 / 65535.0
            }
            Bits::Float => f32::from_le_bytes([
                self.data[4 * i],
                self.data[4 * i + 1],
                self.data[4 * i + 2],
                self.data[4 * i + 3],
            ]),
        }
    }

    fn put(&mut self, i: usize, v: f32) {
        match self.bits {
            Bits::Eight => self.data[i] = (v.clamp(0.0, 1.0) * 255.0).round() as u8,
            Bits::Sixteen => {
                let w = (v.clamp(0.0, 1.0) * 65535.0).round() as u16;
                self.data[2 * i..2 * i + 2].copy_from_slice(&w.to_le_bytes());
            }
            Bits::Float => self.data[4 * i..4 * i + 4].copy_from_slice(&v.to_le_bytes()),
        }
    }
}

/// The time of one pass over all its tiles: on the GPU (submitted and
/// waited for), and reading its outputs back and encoding them.
#[derive(Debug, Clone)]
pub struct PassTime {
    pub entry: String,
    pub computed: Duration,
    pub read_back: Duration,
}

/// A bake's textures and the time of each pass.
#[derive(Debug, Clone)]
pub struct Bake {
    pub outputs: Vec<Baked>,
    pub passes: Vec<PassTime>,
}

/// The texture format of a contract format name.
fn texture_format(name: &str) -> wgpu::TextureFormat {
    match name {
        "rgba8unorm" => wgpu::TextureFormat::Rgba8Unorm,
        "r32float" => wgpu::TextureFormat::R32Float,
        _ => wgpu::TextureFormat::Rgba32Float,
    }
}

/// The graph with every output at `bits` (`bake --format`).
pub fn at_bits(graph: &rainforge_graph::Graph, bits: Bits) -> rainforge_graph::Graph {
    let mut g = graph.clone();
    for n in g
        .nodes
        .iter_mut()
        .filter(|n| n.kind == rainforge_graph::library::FIELD_OUTPUT)
    {
        n.settings.insert(
            "bits".into(),
            rainforge_graph::document::Setting::Text(bits.name().into()),
        );
    }
    g
}

fn channels_of(s: &str) -> usize {
    match s {
        "rgb" => 3,
        "rgba" => 4,
        _ => 1,
    }
}

/// The images a field reads (its `field.image` nodes), by the file name its
/// interface gives.
pub type FieldImages = BTreeMap<String, std::sync::Arc<image::DynamicImage>>;

/// Reads the images a field's interface names, relative to `base` (the
/// graph file's folder). An error names the file.
pub fn load_images(
    interface: &Interface,
    base: &std::path::Path,
) -> Result<FieldImages, RenderError> {
    let mut out = FieldImages::new();
    for i in interface.field.iter().flat_map(|f| &f.images) {
        if out.contains_key(&i.file) {
            continue;
        }
        let path = base.join(&i.file);
        let img = image::open(&path).map_err(|e| {
            RenderError::Material(format!(
                "{}: cannot read the image of node #{} (field.image): {e}",
                path.display(),
                i.node
            ))
        })?;
        // a picture larger than a texture's side is the file's fault
        let side = MAX_SIZE;
        if img.width() > side || img.height() > side || img.width() == 0 || img.height() == 0 {
            return Err(RenderError::Material(format!(
                "{}: the image of node #{} (field.image) is {}x{}: each side must be 1 to {side} pixels",
                path.display(),
                i.node,
                img.width(),
                img.height()
            )));
        }
        out.insert(i.file.clone(), std::sync::Arc::new(img));
    }
    Ok(out)
}

/// An image's texels as 32-bit floats, RGBA, row by row: 8 and 16 bits
/// over their largest value (exact for 16 bits), floats as they are; an
/// sRGB colour decoded to linear.
fn image_texels(img: &image::DynamicImage, srgb: bool) -> Vec<f32> {
    let decode = |c: f32| {
        if c <= 0.04045 {
            c / 12.92
        } else {
            ((c + 0.055) / 1.055).powf(2.4)
        }
    };
    let rgba: Vec<f32> = match img {
        image::DynamicImage::ImageRgb32F(_) | image::DynamicImage::ImageRgba32F(_) => {
            img.to_rgba32f().into_raw()
        }
        image::DynamicImage::ImageLuma16(_)
        | image::DynamicImage::ImageLumaA16(_)
        | image::DynamicImage::ImageRgb16(_)
        | image::DynamicImage::ImageRgba16(_) => img
            .to_rgba16()
            .into_raw()
            .into_iter()
            .map(|v| v as f32 / 65535.0)
            .collect(),
        _ => img
            .to_rgba8()
            .into_raw()
            .into_iter()
            .map(|v| v as f32 / 255.0)
            .collect(),
    };
    if !srgb {
        return rgba;
    }
    rgba.chunks_exact(4)
        .flat_map(|p| [decode(p[0]), decode(p[1]), decode(p[2]), p[3]])
        .collect()
}

/// Bakes a field module at `size` texels a side with `seed`, its exposed
/// parameters at `values` (defaults for those not named), each output at
/// the channels and bits its node sets (see [`at_bits`]). A field that
/// reads images bakes with [`bake_with`].
pub fn bake(
    gpu: &Gpu,
    wgsl: &str,
    interface: &Interface,
    size: u32,
    seed: u32,
    values: &BTreeMap<String, Value>,
) -> Result<Bake, RenderError> {
    bake_with(
        gpu,
        wgsl,
        interface,
        size,
        seed,
        values,
        &FieldImages::new(),
    )
}

/// [`bake`], with the images the field reads ([`load_images`]).
pub fn bake_with(
    gpu: &Gpu,
    wgsl: &str,
    interface: &Interface,
    size: u32,
    seed: u32,
    values: &BTreeMap<String, Value>,
    images: &FieldImages,
) -> Result<Bake, RenderError> {
    let Some(field) = &interface.field else {
        return Err(RenderError::Material(
            "the module is not a field (its interface has no field part)".into(),
        ));
    };
    if !size.is_power_of_two() || !(MIN_SIZE..=MAX_SIZE).contains(&size) {
        return Err(RenderError::Size(size, size));
    }
    if let Some(i) = field.images.iter().find(|i| !images.contains_key(&i.file)) {
        return Err(RenderError::Material(format!(
            "node #{} (field.image) reads {}, which was not given to the bake",
            i.node, i.file
        )));
    }
    let device = &gpu.device;
    let tile = size.min(TILE);
    let uniform = wgpu::BindingType::Buffer {
        ty: wgpu::BufferBindingType::Uniform,
        has_dynamic_offset: false,
        min_binding_size: None,
    };
    let (frame_layout, frame_buffer, params, passes, textures) = gpu.checked("the bake", || {
        let module = crate::gpu::module(device, "field", wgsl.to_string());
        let frame_layout = device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
            label: Some("field frame"),
            entries: &[compute_entry(0, uniform)],
        });
        let frame_buffer = device.create_buffer(&wgpu::BufferDescriptor {
            label: Some("field frame"),
            size: std::mem::size_of::<FieldFrame>() as u64,
            usage: wgpu::BufferUsages::UNIFORM | wgpu::BufferUsages::COPY_DST,
            mapped_at_creation: false,
        });
        let params = interface.uniforms.as_ref().map(|_| {
            let layout = device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
                label: Some("field parameters"),
                entries: &[compute_entry(0, uniform)],
            });
            let bytes = crate::gpu::uniform_bytes(interface, values);
            let buffer = device.create_buffer(&wgpu::BufferDescriptor {
                label: Some("field parameters"),
                size: bytes.len().max(16) as u64,
                usage: wgpu::BufferUsages::UNIFORM | wgpu::BufferUsages::COPY_DST,
                mapped_at_creation: false,
            });
            gpu.queue.write_buffer(&buffer, 0, &bytes);
            let group = device.create_bind_group(&wgpu::BindGroupDescriptor {
                label: Some("field parameters"),
                layout: &layout,
                entries: &[wgpu::BindGroupEntry {
                    binding: 0,
                    resource: buffer.as_entire_binding(),
                }],
            });
            (layout, group)
        });
        let texture = |label, side: u32, format: &str, usage| {
            let t = device.create_texture(&wgpu::TextureDescriptor {
                label: Some(label),
                size: wgpu::Extent3d {
                    width: side,
                    height: side,
                    depth_or_array_layers: 1,
                },
                mip_level_count: 1,
                sample_count: 1,
                dimension: wgpu::TextureDimension::D2,
                format: texture_format(format),
                usage: wgpu::TextureUsages::STORAGE_BINDING | usage,
                view_formats: &[],
            });
            let v = t.create_view(&Default::default());
            (t, v)
        };
        // the outputs, a tile at a time, read back
        let textures: Vec<(wgpu::Texture, wgpu::TextureView)> = field
            .outputs
            .iter()
            .map(|o| {
                texture(
                    "field output",
                    tile,
                    &o.format,
                    wgpu::TextureUsages::COPY_SRC,
                )
            })
            .collect();
        // the values filters read, whole
        let mids: Vec<(wgpu::Texture, wgpu::TextureView)> = field
            .intermediates
            .iter()
            .map(|m| {
                texture(
                    "field intermediate",
                    size,
                    &m.format,
                    wgpu::TextureUsages::TEXTURE_BINDING,
                )
            })
            .collect();
        // the images, whole, as floats
        let pictures: Vec<(wgpu::Texture, wgpu::TextureView)> = field
            .images
            .iter()
            .filter_map(|i| images.get(&i.file).map(|img| (i, img)))
            .map(|(i, img)| {
                let t = wgpu::util::DeviceExt::create_texture_with_data(
                    device,
                    &gpu.queue,
                    &wgpu::TextureDescriptor {
                        label: Some("field image"),
                        size: wgpu::Extent3d {
                            width: img.width(),
                            height: img.height(),
                            depth_or_array_layers: 1,
                        },
                        mip_level_count: 1,
                        sample_count: 1,
                        dimension: wgpu::TextureDimension::D2,
                        format: wgpu::TextureFormat::Rgba32Float,
                        usage: wgpu::TextureUsages::TEXTURE_BINDING,
                        view_formats: &[],
                    },
                    wgpu::util::TextureDataOrder::LayerMajor,
                    bytemuck::cast_slice(&image_texels(img, i.srgb)),
                );
                let v = t.create_view(&Default::default());
                (t, v)
            })
            .collect();
        let passes: Vec<(String, wgpu::ComputePipeline, wgpu::BindGroup)> = field
            .passes
            .iter()
            .map(|p| {
                let targets = PassTargets {
                    outputs: &textures,
                    mids: &mids,
                    images: &pictures,
                };
                let layouts = [Some(&frame_layout), params.as_ref().map(|p| &p.0)];
                pass_pipeline(device, &module, field, p, &targets, layouts)
            })
            .collect();
        (frame_layout, frame_buffer, params, passes, (textures, mids))
    })?;
    let (textures, _mids) = textures;
    let frame_group = device.create_bind_group(&wgpu::BindGroupDescriptor {
        label: Some("field frame"),
        layout: &frame_layout,
        entries: &[wgpu::BindGroupEntry {
            binding: 0,
            resource: frame_buffer.as_entire_binding(),
        }],
    });
    let mut outputs = empty_outputs(field, size);
    let mut times = Vec::new();
    let scopes = gpu.scopes();
    let tiles = size / tile;
    for (entry_name, pipeline, group) in &passes {
        let (mut computed, mut read) = (Duration::ZERO, Duration::ZERO);
        let pass = field.passes.iter().find(|p| &p.entry == entry_name);
        for ty in 0..tiles {
            for tx in 0..tiles {
                let f = FieldFrame {
                    size,
                    seed,
                    origin: [tx * tile, ty * tile],
                    tile,
                    pad: [0; 3],
                };
                gpu.queue
                    .write_buffer(&frame_buffer, 0, bytemuck::bytes_of(&f));
                let mut enc = device.create_command_encoder(&Default::default());
                {
                    let mut c = enc.begin_compute_pass(&wgpu::ComputePassDescriptor {
                        label: Some("field"),
                        timestamp_writes: None,
                    });
                    c.set_pipeline(pipeline);
                    c.set_bind_group(0, &frame_group, &[]);
                    if let Some((_, g)) = &params {
                        c.set_bind_group(1, g, &[]);
                    }
                    c.set_bind_group(2, group, &[]);
                    let g = tile.div_ceil(fc::WORKGROUP);
                    c.dispatch_workgroups(g, g, 1);
                }
                gpu.queue.submit([enc.finish()]);
                let t0 = Instant::now();
                gpu.wait("baking a field")?;
                computed += t0.elapsed();
                let t0 = Instant::now();
                let tile_at = [tx * tile, ty * tile, tile];
                for &i in pass.map(|p| p.outputs.as_slice()).unwrap_or(&[]) {
                    read_tile(gpu, field, &textures[i].0, i, &mut outputs[i], tile_at)?;
                }
                read += t0.elapsed();
            }
        }
        times.push(PassTime {
            entry: entry_name.clone(),
            computed,
            read_back: read,
        });
    }
    scopes.finish(gpu, "the bake")?;
    Ok(Bake {
        outputs,
        passes: times,
    })
}

/// The outputs of a bake, zeroed, at their channels and bits.
fn empty_outputs(field: &fc::FieldInterface, size: u32) -> Vec<Baked> {
    field
        .outputs
        .iter()
        .map(|o| {
            let bits = Bits::parse(&o.bits).unwrap_or(Bits::Eight);
            let channels = channels_of(&o.channels);
            let per = match bits {
                Bits::Eight => 1,
                Bits::Sixteen => 2,
                Bits::Float => 4,
            };
            Baked {
                name: o.name.clone(),
                size,
                channels,
                bits,
                data: vec![0; size as usize * size as usize * channels * per],
            }
        })
        .collect()
}

/// Reads output `i`'s tile back from `texture` into `out`, at texel
/// `[x0, y0]` of the whole output, `tile` texels a side.
fn read_tile(
    gpu: &Gpu,
    field: &fc::FieldInterface,
    texture: &wgpu::Texture,
    i: usize,
    out: &mut Baked,
    [x0, y0, tile]: [u32; 3],
) -> Result<(), RenderError> {
    let format = texture_format(&field.outputs[i].format);
    let (per, floats) = match format {
        wgpu::TextureFormat::Rgba8Unorm => (4, false),
        wgpu::TextureFormat::R32Float => (1, true),
        _ => (4, true),
    };
    let bpp = if floats { 4 * per } else { 4 };
    let bytes = crate::gpu::read_texture(gpu, texture, tile, tile, bpp)?;
    let n = out.channels;
    for y in 0..tile as usize {
        let row = (y0 as usize + y) * out.size as usize + x0 as usize;
        for x in 0..tile as usize {
            let at = (row + x) * n;
            let texel = (y * tile as usize + x) * bpp as usize;
            if floats {
                let t: &[f32] = bytemuck::cast_slice(&bytes[texel..texel + bpp as usize]);
                for c in 0..n {
                    out.put(at + c, t[c.min(per as usize - 1)]);
                }
            } else {
                // 8 bits: the bytes the GPU wrote
                out.data[at..at + n].copy_from_slice(&bytes[texel..texel + n]);
            }
        }
    }
    Ok(())
}

/// The textures a field pass writes and reads: the output tiles and the
/// intermediates, whole.
struct PassTargets<'a> {
    outputs: &'a [(wgpu::Texture, wgpu::TextureView)],
    mids: &'a [(wgpu::Texture, wgpu::TextureView)],
    /// The images, in the order of the interface's.
    images: &'a [(wgpu::Texture, wgpu::TextureView)],
}

/// A compute binding of a bake.
fn compute_entry(binding: u32, ty: wgpu::BindingType) -> wgpu::BindGroupLayoutEntry {
    wgpu::BindGroupLayoutEntry {
        binding,
        visibility: wgpu::ShaderStages::COMPUTE,
        ty,
        count: None,
    }
}

/// One pass of a field: its entry point's pipeline over the frame and
/// parameter layouts, and the bind group of what it writes and reads.
fn pass_pipeline(
    device: &wgpu::Device,
    module: &wgpu::ShaderModule,
    field: &fc::FieldInterface,
    p: &fc::FieldPass,
    t: &PassTargets,
    [frame_layout, params_layout]: [Option<&wgpu::BindGroupLayout>; 2],
) -> (String, wgpu::ComputePipeline, wgpu::BindGroup) {
    let store = |format: &str| wgpu::BindingType::StorageTexture {
        access: wgpu::StorageTextureAccess::WriteOnly,
        format: texture_format(format),
        view_dimension: wgpu::TextureViewDimension::D2,
    };
    let mid = |k: usize| &field.intermediates[k];
    // outputs (tiles), intermediates written whole, and read
    let mut entries: Vec<wgpu::BindGroupLayoutEntry> = p
        .outputs
        .iter()
        .map(|&i| compute_entry(field.outputs[i].binding, store(&field.outputs[i].format)))
        .collect();
    entries.extend(p.writes.iter().map(|&k| {
        compute_entry(
            fc::WRITE_BINDING_OFFSET + mid(k).binding,
            store(&mid(k).format),
        )
    }));
    entries.extend(p.reads.iter().map(|&k| {
        compute_entry(
            fc::READ_BINDING_OFFSET + mid(k).binding,
            wgpu::BindingType::Texture {
                sample_type: wgpu::TextureSampleType::Float { filterable: false },
                view_dimension: wgpu::TextureViewDimension::D2,
                multisampled: false,
            },
        )
    }));
    let mut resources: Vec<wgpu::BindGroupEntry> = p
        .outputs
        .iter()
        .map(|&i| wgpu::BindGroupEntry {
            binding: field.outputs[i].binding,
            resource: wgpu::BindingResource::TextureView(&t.outputs[i].1),
        })
        .collect();
    for (offset, list) in [
        (fc::WRITE_BINDING_OFFSET, &p.writes),
        (fc::READ_BINDING_OFFSET, &p.reads),
    ] {
        resources.extend(list.iter().map(|&k| wgpu::BindGroupEntry {
            binding: offset + mid(k).binding,
            resource: wgpu::BindingResource::TextureView(&t.mids[k].1),
        }));
    }
    // every pass binds every image
    for (i, (_, view)) in field.images.iter().zip(t.images) {
        entries.push(compute_entry(
            i.binding,
            wgpu::BindingType::Texture {
                sample_type: wgpu::TextureSampleType::Float { filterable: false },
                view_dimension: wgpu::TextureViewDimension::D2,
                multisampled: false,
            },
        ));
        resources.push(wgpu::BindGroupEntry {
            binding: i.binding,
            resource: wgpu::BindingResource::TextureView(view),
        });
    }
    let layout = device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
        label: Some("field outputs"),
        entries: &entries,
    });
    let group = device.create_bind_group(&wgpu::BindGroupDescriptor {
        label: Some("field outputs"),
        layout: &layout,
        entries: &resources,
    });
    let pl = device.create_pipeline_layout(&wgpu::PipelineLayoutDescriptor {
        label: Some("field"),
        bind_group_layouts: &[frame_layout, params_layout, Some(&layout)],
        immediate_size: 0,
    });
    let pipeline = device.create_compute_pipeline(&wgpu::ComputePipelineDescriptor {
        label: Some("field"),
        layout: Some(&pl),
        module,
        entry_point: Some(p.entry.as_str()),
        compilation_options: Default::default(),
        cache: None,
    });
    (p.entry.clone(), pipeline, group)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_frame_uniform_matches_the_contract() {
        let module = naga::front::wgsl::parse_str(fc::PRELUDE).expect("the field prelude parses");
        let (_, ty) = module
            .types
            .iter()
            .find(|(_, t)| t.name.as_deref() == Some("FieldFrame"))
            .unwrap();
        let naga::TypeInner::Struct { members, span } = &ty.inner else {
            panic!("FieldFrame is a struct");
        };
        assert_eq!(*span as usize, std::mem::size_of::<FieldFrame>());
        let offsets: Vec<u32> = members.iter().map(|m| m.offset).collect();
        assert_eq!(offsets[..5], [0, 4, 8, 16, 20]);
        assert_eq!(std::mem::offset_of!(FieldFrame, origin), 8);
        assert_eq!(std::mem::offset_of!(FieldFrame, tile), 16);
    }
}
