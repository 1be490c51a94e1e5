//! What each node computes: every node kind's generated WGSL runs on the GPU
//! (lavapipe in CI) over a few hundred random inputs, edge values among them,
//! and is compared with the reference evaluator (`rainforge_graph::eval`);
//! then whole random graphs are compared the same way. A kind the library
//! gains is tested here without a line more: the loop runs over the library.

use crate::render::{gpu, lock};
use rainforge_codegen::probe::{self, Probe};
use rainforge_graph::eval::{self, Args, Derivatives, Surface, Texels};
use rainforge_graph::library::{NodeDef, PortType};
use rainforge_graph::{Node, NodeId, Setting, Value, ValueType, library};
use std::collections::BTreeMap;

/// Probes are drawn over a target this wide; one pixel per evaluation.
const WIDTH: u32 = 32;
/// Rows of pixels (quads of 2x2 pixels share derivatives).
const HEIGHT: u32 = 16;
const PIXELS: usize = (WIDTH * HEIGHT) as usize;

/// What group 1 of a probe binds: a uniform block and textures.
#[derive(Default)]
struct Group1 {
    uniform: Option<(u32, Vec<u8>)>,
    sampler: Option<u32>,
    textures: Vec<(u32, Texels)>,
}

/// Runs a probe: `inputs` holds `probe.stride` vec4s per pixel; returns
/// `probe.outputs` vec4s per pixel.
fn run(probe: &Probe, inputs: &[[f32; 4]], group1: &Group1) -> Vec<[f32; 4]> {
    let g = gpu();
    let device = &g.device;
    let scope = device.push_error_scope(wgpu::ErrorFilter::Validation);
    let module = device.create_shader_module(wgpu::ShaderModuleDescriptor {
        label: Some("probe"),
        source: wgpu::ShaderSource::Wgsl(probe.wgsl.as_str().into()),
    });
    let bytes =
        |v: &[[f32; 4]]| -> Vec<u8> { v.iter().flatten().flat_map(|c| c.to_le_bytes()).collect() };
    let upload = |width: u32, height: u32, format: wgpu::TextureFormat, data: &[u8]| {
        let size = wgpu::Extent3d {
            width,
            height,
            depth_or_array_layers: 1,
        };
        let tex = device.create_texture(&wgpu::TextureDescriptor {
            label: Some("probe texture"),
            size,
            mip_level_count: 1,
            sample_count: 1,
            dimension: wgpu::TextureDimension::D2,
            format,
            usage: wgpu::TextureUsages::TEXTURE_BINDING | wgpu::TextureUsages::COPY_DST,
            view_formats: &[],
        });
        let texel = format.block_copy_size(None).expect("a colour format");
        g.queue.write_texture(
            wgpu::TexelCopyTextureInfo {
                texture: &tex,
                mip_level: 0,
                origin: wgpu::Origin3d::ZERO,
                aspect: wgpu::TextureAspect::All,
            },
            data,
            wgpu::TexelCopyBufferLayout {
                offset: 0,
                bytes_per_row: Some(texel * width),
                rows_per_image: Some(height),
            },
            size,
        );
        tex.create_view(&Default::default())
    };
    let storage = |read_only: bool, binding: u32| wgpu::BindGroupLayoutEntry {
        binding,
        visibility: wgpu::ShaderStages::FRAGMENT,
        ty: wgpu::BindingType::Buffer {
            ty: wgpu::BufferBindingType::Storage { read_only },
            has_dynamic_offset: false,
            min_binding_size: None,
        },
        count: None,
    };
    let probe_layout = device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
        label: Some("probe buffers"),
        entries: &[
            wgpu::BindGroupLayoutEntry {
                binding: probe::INPUT_BINDING,
                visibility: wgpu::ShaderStages::FRAGMENT,
                ty: wgpu::BindingType::Texture {
                    sample_type: wgpu::TextureSampleType::Float { filterable: false },
                    view_dimension: wgpu::TextureViewDimension::D2,
                    multisampled: false,
                },
                count: None,
            },
            storage(false, probe::OUTPUT_BINDING),
        ],
    });
    let mut entries1 = Vec::new();
    if let Some((binding, _)) = &group1.uniform {
        entries1.push(wgpu::BindGroupLayoutEntry {
            binding: *binding,
            visibility: wgpu::ShaderStages::FRAGMENT,
            ty: wgpu::BindingType::Buffer {
                ty: wgpu::BufferBindingType::Uniform,
                has_dynamic_offset: false,
                min_binding_size: None,
            },
            count: None,
        });
    }
    if let Some(binding) = group1.sampler {
        entries1.push(wgpu::BindGroupLayoutEntry {
            binding,
            visibility: wgpu::ShaderStages::FRAGMENT,
            ty: wgpu::BindingType::Sampler(wgpu::SamplerBindingType::Filtering),
            count: None,
        });
    }
    let texture = |binding| wgpu::BindGroupLayoutEntry {
        binding,
        visibility: wgpu::ShaderStages::FRAGMENT,
        ty: wgpu::BindingType::Texture {
            sample_type: wgpu::TextureSampleType::Float { filterable: true },
            view_dimension: wgpu::TextureViewDimension::D2,
            multisampled: false,
        },
        count: None,
    };
    for (binding, _) in &group1.textures {
        entries1.push(texture(*binding));
    }
    let layout1 = device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
        label: Some("probe material"),
        entries: &entries1,
    });
    // the runtime's water maps (group 0), with the simulations off: the
    // reference evaluator's water is still
    // and the rain map (bindings 6, 7), not drawn: the open sky the
    // reference evaluator sees
    let water =
        (probe.wgsl.contains("rf_water_frame") || probe.wgsl.contains("rf_rain_map")).then(|| {
            let layout = device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
                label: Some("probe water"),
                entries: &[
                    wgpu::BindGroupLayoutEntry {
                        binding: 6,
                        visibility: wgpu::ShaderStages::FRAGMENT,
                        ty: wgpu::BindingType::Buffer {
                            ty: wgpu::BufferBindingType::Uniform,
                            has_dynamic_offset: false,
                            min_binding_size: None,
                        },
                        count: None,
                    },
                    wgpu::BindGroupLayoutEntry {
                        binding: 7,
                        visibility: wgpu::ShaderStages::FRAGMENT,
                        ty: wgpu::BindingType::Texture {
                            sample_type: wgpu::TextureSampleType::Float { filterable: false },
                            view_dimension: wgpu::TextureViewDimension::D2,
                            multisampled: false,
                        },
                        count: None,
                    },
                    wgpu::BindGroupLayoutEntry {
                        binding: 2,
                        visibility: wgpu::ShaderStages::FRAGMENT,
                        ty: wgpu::BindingType::Buffer {
                            ty: wgpu::BufferBindingType::Uniform,
                            has_dynamic_offset: false,
                            min_binding_size: None,
                        },
                        count: None,
                    },
                    texture(3),
                    texture(4),
                    wgpu::BindGroupLayoutEntry {
                        binding: 5,
                        visibility: wgpu::ShaderStages::FRAGMENT,
                        ty: wgpu::BindingType::Sampler(wgpu::SamplerBindingType::Filtering),
                        count: None,
                    },
                ],
            });
            // tile 2 m, section from (-8, 0), 16 m; both off
            let frame: Vec<u8> = [2.0f32, 0.0, 0.0, 0.0, -8.0, 0.0, 16.0, 0.0]
                .iter()
                .flat_map(|f| f.to_le_bytes())
                .collect();
            let uniform = device.create_buffer(&wgpu::BufferDescriptor {
                label: Some("probe water frame"),
                size: 32,
                usage: wgpu::BufferUsages::UNIFORM | wgpu::BufferUsages::COPY_DST,
                mapped_at_creation: false,
            });
            g.queue.write_buffer(&uniform, 0, &frame);
            let map = upload(1, 1, wgpu::TextureFormat::Rgba8Unorm, &[128, 128, 128, 0]);
            let sampler = device.create_sampler(&Default::default());
            let rain_frame = device.create_buffer(&wgpu::BufferDescriptor {
                label: Some("probe rain map"),
                size: 96,
                usage: wgpu::BufferUsages::UNIFORM,
                mapped_at_creation: false,
            });
            let rain_depth = device
                .create_texture(&wgpu::TextureDescriptor {
                    label: Some("probe rain map"),
                    size: wgpu::Extent3d {
                        width: 1,
                        height: 1,
                        depth_or_array_layers: 1,
                    },
                    mip_level_count: 1,
                    sample_count: 1,
                    dimension: wgpu::TextureDimension::D2,
                    format: wgpu::TextureFormat::R32Float,
                    usage: wgpu::TextureUsages::TEXTURE_BINDING,
                    view_formats: &[],
                })
                .create_view(&Default::default());
            let group = device.create_bind_group(&wgpu::BindGroupDescriptor {
                label: Some("probe water"),
                layout: &layout,
                entries: &[
                    wgpu::BindGroupEntry {
                        binding: 6,
                        resource: rain_frame.as_entire_binding(),
                    },
                    wgpu::BindGroupEntry {
                        binding: 7,
                        resource: wgpu::BindingResource::TextureView(&rain_depth),
                    },
                    wgpu::BindGroupEntry {
                        binding: 2,
                        resource: uniform.as_entire_binding(),
                    },
                    wgpu::BindGroupEntry {
                        binding: 3,
                        resource: wgpu::BindingResource::TextureView(&map),
                    },
                    wgpu::BindGroupEntry {
                        binding: 4,
                        resource: wgpu::BindingResource::TextureView(&map),
                    },
                    wgpu::BindGroupEntry {
                        binding: 5,
                        resource: wgpu::BindingResource::Sampler(&sampler),
                    },
                ],
            });
            (layout, group)
        });
    // the scene surface's own material (group 3) at the reference
    // evaluator's defaults: the factors of `AssetSurface::default()`, white
    // textures and a flat normal map (exact in half floats)
    let surface = probe.wgsl.contains("rf_surface_block").then(|| {
        let a = rainforge_graph::eval::AssetSurface::default();
        let block: Vec<u8> = [
            a.base_color[0],
            a.base_color[1],
            a.base_color[2],
            1.0,
            a.metallic,
            a.roughness,
            1.0,
            0.0,
            a.emission[0],
            a.emission[1],
            a.emission[2],
            0.0,
        ]
        .iter()
        .flat_map(|f| f.to_le_bytes())
        .collect();
        let uniform = device.create_buffer(&wgpu::BufferDescriptor {
            label: Some("probe surface"),
            size: block.len() as u64,
            usage: wgpu::BufferUsages::UNIFORM | wgpu::BufferUsages::COPY_DST,
            mapped_at_creation: false,
        });
        g.queue.write_buffer(&uniform, 0, &block);
        let white = upload(1, 1, wgpu::TextureFormat::Rgba8Unorm, &[255; 4]);
        // 0.5, 0.5, 1, 1 as half floats
        let flat = [0x00, 0x38, 0x00, 0x38, 0x00, 0x3c, 0x00, 0x3c];
        let flat = upload(1, 1, wgpu::TextureFormat::Rgba16Float, &flat);
        let sampler = device.create_sampler(&Default::default());
        let mut entries = vec![
            wgpu::BindGroupLayoutEntry {
                binding: 0,
                visibility: wgpu::ShaderStages::FRAGMENT,
                ty: wgpu::BindingType::Buffer {
                    ty: wgpu::BufferBindingType::Uniform,
                    has_dynamic_offset: false,
                    min_binding_size: None,
                },
                count: None,
            },
            wgpu::BindGroupLayoutEntry {
                binding: 1,
                visibility: wgpu::ShaderStages::FRAGMENT,
                ty: wgpu::BindingType::Sampler(wgpu::SamplerBindingType::Filtering),
                count: None,
            },
        ];
        entries.extend((2..6).map(texture));
        let layout = device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
            label: Some("probe surface"),
            entries: &entries,
        });
        let views = [&white, &white, &flat, &white];
        let mut group_entries = vec![
            wgpu::BindGroupEntry {
                binding: 0,
                resource: uniform.as_entire_binding(),
            },
            wgpu::BindGroupEntry {
                binding: 1,
                resource: wgpu::BindingResource::Sampler(&sampler),
            },
        ];
        for (i, v) in views.iter().enumerate() {
            group_entries.push(wgpu::BindGroupEntry {
                binding: 2 + i as u32,
                resource: wgpu::BindingResource::TextureView(v),
            });
        }
        let group = device.create_bind_group(&wgpu::BindGroupDescriptor {
            label: Some("probe surface"),
            layout: &layout,
            entries: &group_entries,
        });
        (layout, group)
    });
    let layout = device.create_pipeline_layout(&wgpu::PipelineLayoutDescriptor {
        label: Some("probe"),
        bind_group_layouts: &[
            water.as_ref().map(|w| &w.0),
            Some(&layout1),
            Some(&probe_layout),
            surface.as_ref().map(|s| &s.0),
        ],
        immediate_size: 0,
    });
    let pipeline = device.create_render_pipeline(&wgpu::RenderPipelineDescriptor {
        label: Some("probe"),
        layout: Some(&layout),
        vertex: wgpu::VertexState {
            module: &module,
            entry_point: Some(probe::VERTEX_ENTRY),
            compilation_options: Default::default(),
            buffers: &[],
        },
        primitive: wgpu::PrimitiveState::default(),
        depth_stencil: None,
        multisample: Default::default(),
        fragment: Some(wgpu::FragmentState {
            module: &module,
            entry_point: Some(probe::ENTRY),
            compilation_options: Default::default(),
            targets: &[Some(wgpu::TextureFormat::Rgba8Unorm.into())],
        }),
        multiview_mask: None,
        cache: None,
    });
    let buffer = |label, contents: &[u8], usage| {
        let b = device.create_buffer(&wgpu::BufferDescriptor {
            label: Some(label),
            size: contents.len().max(16) as u64,
            usage: usage | wgpu::BufferUsages::COPY_DST,
            mapped_at_creation: false,
        });
        g.queue.write_buffer(&b, 0, contents);
        b
    };
    let input = upload(
        WIDTH * probe.stride as u32,
        HEIGHT,
        wgpu::TextureFormat::Rgba32Float,
        &bytes(inputs),
    );
    let out_size = (PIXELS * probe.outputs * 16) as u64;
    let output = device.create_buffer(&wgpu::BufferDescriptor {
        label: Some("probe out"),
        size: out_size,
        usage: wgpu::BufferUsages::STORAGE | wgpu::BufferUsages::COPY_SRC,
        mapped_at_creation: false,
    });
    let readback = device.create_buffer(&wgpu::BufferDescriptor {
        label: Some("probe read-back"),
        size: out_size,
        usage: wgpu::BufferUsages::MAP_READ | wgpu::BufferUsages::COPY_DST,
        mapped_at_creation: false,
    });
    let uniform = group1.uniform.as_ref().map(|(b, data)| {
        (
            *b,
            buffer("probe uniform", data, wgpu::BufferUsages::UNIFORM),
        )
    });
    let sampler = device.create_sampler(&wgpu::SamplerDescriptor {
        address_mode_u: wgpu::AddressMode::Repeat,
        address_mode_v: wgpu::AddressMode::Repeat,
        mag_filter: wgpu::FilterMode::Linear,
        min_filter: wgpu::FilterMode::Linear,
        ..Default::default()
    });
    let views: Vec<(u32, wgpu::TextureView)> = group1
        .textures
        .iter()
        // sampled textures are RGBA8 (filterable everywhere), as the runtime's
        .map(|(binding, t)| {
            let data: Vec<u8> = t
                .data
                .iter()
                .flatten()
                .map(|c| (c * 255.0).round() as u8)
                .collect();
            (
                *binding,
                upload(t.width, t.height, wgpu::TextureFormat::Rgba8Unorm, &data),
            )
        })
        .collect();
    let mut group_entries = Vec::new();
    if let Some((binding, b)) = &uniform {
        group_entries.push(wgpu::BindGroupEntry {
            binding: *binding,
            resource: b.as_entire_binding(),
        });
    }
    if let Some(binding) = group1.sampler {
        group_entries.push(wgpu::BindGroupEntry {
            binding,
            resource: wgpu::BindingResource::Sampler(&sampler),
        });
    }
    for (binding, v) in &views {
        group_entries.push(wgpu::BindGroupEntry {
            binding: *binding,
            resource: wgpu::BindingResource::TextureView(v),
        });
    }
    let group1_bind = device.create_bind_group(&wgpu::BindGroupDescriptor {
        label: Some("probe material"),
        layout: &layout1,
        entries: &group_entries,
    });
    let probe_bind = device.create_bind_group(&wgpu::BindGroupDescriptor {
        label: Some("probe buffers"),
        layout: &probe_layout,
        entries: &[
            wgpu::BindGroupEntry {
                binding: probe::INPUT_BINDING,
                resource: wgpu::BindingResource::TextureView(&input),
            },
            wgpu::BindGroupEntry {
                binding: probe::OUTPUT_BINDING,
                resource: output.as_entire_binding(),
            },
        ],
    });
    let target = device.create_texture(&wgpu::TextureDescriptor {
        label: Some("probe target"),
        size: wgpu::Extent3d {
            width: WIDTH,
            height: HEIGHT,
            depth_or_array_layers: 1,
        },
        mip_level_count: 1,
        sample_count: 1,
        dimension: wgpu::TextureDimension::D2,
        format: wgpu::TextureFormat::Rgba8Unorm,
        usage: wgpu::TextureUsages::RENDER_ATTACHMENT,
        view_formats: &[],
    });
    let view = target.create_view(&Default::default());
    let mut enc = device.create_command_encoder(&Default::default());
    {
        let mut pass = enc.begin_render_pass(&wgpu::RenderPassDescriptor {
            label: Some("probe"),
            color_attachments: &[Some(wgpu::RenderPassColorAttachment {
                view: &view,
                depth_slice: None,
                resolve_target: None,
                ops: wgpu::Operations {
                    load: wgpu::LoadOp::Clear(wgpu::Color::TRANSPARENT),
                    store: wgpu::StoreOp::Store,
                },
            })],
            depth_stencil_attachment: None,
            timestamp_writes: None,
            occlusion_query_set: None,
            multiview_mask: None,
        });
        pass.set_pipeline(&pipeline);
        if let Some((_, group)) = &water {
            pass.set_bind_group(0, group, &[]);
        }
        pass.set_bind_group(1, &group1_bind, &[]);
        pass.set_bind_group(2, &probe_bind, &[]);
        if let Some((_, group)) = &surface {
            pass.set_bind_group(3, group, &[]);
        }
        pass.draw(0..3, 0..1);
    }
    enc.copy_buffer_to_buffer(&output, 0, &readback, 0, out_size);
    g.queue.submit([enc.finish()]);
    if let Some(e) = pollster::block_on(scope.pop()) {
        panic!("probe: {e}\n{}", probe.wgsl);
    }
    let slice = readback.slice(..);
    slice.map_async(wgpu::MapMode::Read, |_| {});
    g.device
        .poll(wgpu::PollType::wait_indefinitely())
        .expect("the probe finishes");
    let data = slice.get_mapped_range().expect("mapped");
    let out: Vec<[f32; 4]> = data
        .chunks_exact(16)
        .map(|c| {
            std::array::from_fn(|i| f32::from_le_bytes(c[4 * i..4 * i + 4].try_into().unwrap()))
        })
        .collect();
    drop(data);
    readback.unmap();
    out
}

/// A small deterministic random source (SplitMix64).
struct Rng(u64);

impl Rng {
    fn next(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9e37_79b9_7f4a_7c15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
        z ^ (z >> 31)
    }
    fn unit(&mut self) -> f32 {
        (self.next() >> 40) as f32 / (1u64 << 24) as f32
    }
    fn range(&mut self, lo: f32, hi: f32) -> f32 {
        lo + (hi - lo) * self.unit()
    }
}

/// Where a kind's inputs are drawn from: the port's slider range widened a
/// little past both edges (edges included), or a domain the function is
/// defined and well-behaved on.
fn domain(def: &NodeDef, input: &str) -> (f32, f32) {
    match (def.kind, input) {
        ("math.pow", "a") | ("math.sqrt", _) => (0.0, 9.0),
        ("math.pow", "b") => (-3.0, 3.0),
        ("math.sin" | "math.cos", _) => (-12.0, 12.0),
        // coordinates times scale reach some 70 cells: far enough for the
        // hashes to wander, near enough for f32 to resolve the cell
        (k, "uv") if k.starts_with("noise.") => (-6.0, 6.0),
        (k, "scale") if k.starts_with("noise.") => (0.0, 12.0),
        (k, "uv") if k.starts_with("road.") => (-2.0, 16.0),
        ("normal.from_height", "height") => (-1.0, 1.0),
        _ => match def.input(input).and_then(|i| i.range) {
            Some((lo, hi)) => {
                let pad = 0.05 * (hi - lo);
                (lo - pad, hi + pad)
            }
            None => (-4.0, 4.0),
        },
    }
}

/// A component: now and then an edge value (range ends, zero, negative
/// zero, one), else uniform over the domain.
fn component(rng: &mut Rng, (lo, hi): (f32, f32), range: Option<(f32, f32)>) -> f32 {
    let r = rng.unit();
    if r < 0.2 {
        let mut edges = vec![0.0, -0.0, 1.0, 0.5];
        if lo < 0.0 {
            edges.push(-1.0);
        }
        if let Some((a, b)) = range {
            edges.extend([a, b]);
        }
        edges.retain(|e| (lo..=hi).contains(e));
        edges.push(lo);
        edges[(rng.next() % edges.len() as u64) as usize]
    } else {
        rng.range(lo, hi)
    }
}

fn random_value(rng: &mut Rng, ty: ValueType, dom: (f32, f32), range: Option<(f32, f32)>) -> Value {
    let c: Vec<f32> = (0..ty.components())
        .map(|_| component(rng, dom, range))
        .collect();
    eval::from_components(ty, &c)
}

fn random_surface(rng: &mut Rng) -> Surface {
    let unit3 = |rng: &mut Rng| {
        let v = [
            rng.range(-1.0, 1.0),
            rng.range(-1.0, 1.0),
            rng.range(-1.0, 1.0),
        ];
        eval::safe_normalize(v)
    };
    let mut s = Surface {
        world_position: [
            rng.range(-20.0, 20.0),
            rng.range(0.0, 2.0),
            rng.range(-50.0, 50.0),
        ],
        uv: [rng.range(0.0, 7.0), rng.range(-50.0, 50.0)],
        normal: unit3(rng),
        view_dir: unit3(rng),
        time: rng.range(0.0, 100.0),
        weather: rainforge_graph::WeatherBlock {
            rain_rate: rng.range(0.0, 100.0),
            wetness: rng.unit(),
            water_level: rng.unit(),
            wind: [rng.range(-10.0, 10.0), rng.range(-10.0, 10.0)],
            drop_scale: 0.0,
            splash_probability: 0.0,
        },
        seed: 0,
        effect: Default::default(),
        asset: Default::default(),
    };
    // from the draws above, so the random inputs after them stay as they
    // were
    s.weather.drop_scale = 3.0 * s.weather.wetness;
    s.weather.splash_probability = s.weather.water_level;
    s
}

/// A probe texture with distinct texels (multiples of 1/255, exact in RGBA8).
fn probe_texture() -> Texels {
    let (w, h) = (5, 3);
    Texels {
        width: w,
        height: h,
        data: (0..w * h)
            .map(|i| {
                let b = |k: u32| ((i * k + 40) % 256) as f32 / 255.0;
                [b(37), b(61), b(13), b(29)]
            })
            .collect(),
    }
}

/// The tolerance of a kind's comparison: |gpu - cpu| <= abs + rel * |cpu|
/// per component. Vulkan allows 2.5 ulp for division and more for the
/// transcendental built-ins (sin, cos, pow, sqrt through inverse sqrt), so
/// kinds built on them get a wider band; the bands were checked on llvmpipe
/// (Mesa 22.3, LLVM 15), where most kinds agree to a few ulp.
fn tolerance(kind: &str) -> (f32, f32) {
    match kind {
        "math.sin" | "math.cos" | "math.pow" => (2e-5, 2e-4),
        // noise in [0, 1]: a few ulp of the coordinates, magnified by the
        // scale, and cos/sin of the lattice gradients
        k if k.starts_with("noise.") => (5e-5, 1e-4),
        // bilinear filtering weights carry 8 bits on lavapipe
        "texture.sample" => (5e-3, 0.0),
        // sin and cos of phases of hundreds of radians (metres x wave
        // numbers and times): an ulp of the phase, times swells of up to
        // a hundred mm
        "water.ambient" => (2e-2, 2e-3),
        // exp, log and pow over a table and a 32-bin sum
        k if k.starts_with("rain.") => (1e-4, 5e-4),
        _ => (2e-6, 2e-5),
    }
}

/// The generic types a kind is tested with.
fn types_of(def: &NodeDef) -> Vec<ValueType> {
    if def.inputs.iter().any(|i| i.ty == PortType::Generic) {
        ValueType::ALL.to_vec()
    } else {
        vec![ValueType::F32]
    }
}

/// Settings to test a kind with (seeds, octaves, noise bases).
fn settings_of(def: &NodeDef, variant: usize) -> BTreeMap<String, Setting> {
    let mut s = BTreeMap::new();
    for sdef in &def.settings {
        let v = match sdef.name {
            "seed" => Setting::Int([0, 1, 4_294_967_295, 77_777][variant % 4]),
            "octaves" => Setting::Int([5, 1, 12, 3][variant % 4]),
            "basis" => Setting::Text(["gradient", "value"][variant % 2].into()),
            "weight" => Setting::Text(["flux", "number"][variant % 2].into()),
            // the names the probe binds
            "texture" => Setting::Text(probe::PROBE_TEXTURE.into()),
            "name" => Setting::Text(probe::PROBE_PARAMETER.into()),
            _ => continue,
        };
        s.insert(sdef.name.to_string(), v);
    }
    s
}

/// CPU evaluation of one probe pixel, from the per-pixel inputs of its quad.
#[allow(clippy::too_many_arguments)]
fn cpu_eval(
    def: &NodeDef,
    node: &Node,
    t: ValueType,
    quad: &[Vec<Value>; 4],
    p: usize,
    surface: &Surface,
    parameter: Value,
    textures: &BTreeMap<String, Texels>,
    derivatives: Derivatives,
) -> Vec<Value> {
    let (ddx, ddy) = eval::quad_derivatives(quad, p, derivatives);
    let params = move |_: &str| Some(parameter);
    let args = Args {
        def,
        node,
        t,
        inputs: &quad[p],
        ddx: &ddx,
        ddy: &ddy,
        surface,
        parameters: &params,
        textures,
    };
    (def.eval)(&args)
}

/// Which derivatives this adapter takes: a probe of `dpdx(x * x)` where x
/// varies along the quad's rows.
fn adapter_derivatives() -> Derivatives {
    use std::sync::OnceLock;
    static D: OnceLock<Derivatives> = OnceLock::new();
    *D.get_or_init(|| {
        let lib = library();
        let def = lib.get("normal.from_height").unwrap();
        let node = Node::new(NodeId(1), def.kind);
        let probe = probe::node_module(def, &node, ValueType::F32, ValueType::F32, WIDTH).unwrap();
        // height = u^2 + v^2 over a quad; uv = (u, v) linear
        let mut inputs = vec![[0.0; 4]; PIXELS * probe.stride];
        for y in 0..HEIGHT as usize {
            for x in 0..WIDTH as usize {
                let i = y * WIDTH as usize + x;
                let (u, v) = (x as f32, y as f32);
                inputs[i * probe.stride + probe::SURFACE_SLOTS] = [u * v, 0.0, 0.0, 0.0];
                inputs[i * probe.stride + probe::SURFACE_SLOTS + 1] = [u, v, 0.0, 0.0];
                inputs[i * probe.stride + probe::SURFACE_SLOTS + 2] = [1.0, 0.0, 0.0, 0.0];
            }
        }
        let out = run(&probe, &inputs, &Group1::default());
        // h = u v: dh/du = v, which differs between the quad's rows only
        // with fine derivatives; the normal's x is -v / |.|
        let row0 = out[0][0];
        let row1 = out[WIDTH as usize][0];
        if (row0 - row1).abs() > 1e-4 {
            Derivatives::Fine
        } else {
            Derivatives::Coarse
        }
    })
}

#[test]
fn every_node_kind_computes_what_the_reference_evaluator_says() {
    let _g = lock();
    let derivatives = adapter_derivatives();
    eprintln!("adapter derivatives: {derivatives:?}");
    let lib = library();
    let textures: BTreeMap<String, Texels> =
        [(probe::PROBE_TEXTURE.to_string(), probe_texture())].into();
    let mut report = Vec::new();
    let mut tested = 0;
    // the probe is a material: the kinds a material may hold (the effect
    // contexts' own nodes run in effect modules, tested in `effects`)
    let probed: Vec<_> = lib
        .defs()
        .iter()
        .filter(|d| !d.is_output() && d.allowed_in(rainforge_graph::library::Stage::Surface))
        // a call computes its function's nodes (compared in `functions`)
        .filter(|d| d.kind != rainforge_graph::library::FUNCTION_CALL)
        .collect();
    for def in probed.iter().copied() {
        tested += 1;
        let mut rng = Rng(def
            .kind
            .bytes()
            .fold(0x5eed, |h, b| h.wrapping_mul(31) ^ b as u64));
        let (abs, rel) = tolerance(def.kind);
        let (mut compared, mut skipped, mut worst) = (0usize, 0usize, 0.0f32);
        let mut failures = Vec::new();
        for (variant, t) in types_of(def).into_iter().enumerate() {
            let mut node = Node::new(NodeId(1), def.kind);
            node.settings = settings_of(def, variant);
            let param_ty = t;
            let parameter = random_value(&mut rng, param_ty, (-4.0, 4.0), None);
            let probe = probe::node_module(def, &node, t, param_ty, WIDTH)
                .unwrap_or_else(|| panic!("{}: no probe", def.kind));
            // per quad: a base value and small steps along x and y
            let mut pixel_inputs: Vec<Vec<Value>> = vec![Vec::new(); PIXELS];
            let mut surfaces = vec![Surface::default(); PIXELS];
            for qy in 0..HEIGHT as usize / 2 {
                for qx in 0..WIDTH as usize / 2 {
                    let s = random_surface(&mut rng);
                    let bases: Vec<(Value, Value, Value)> = def
                        .inputs
                        .iter()
                        .map(|i| {
                            let ty = match i.ty {
                                PortType::Fixed(t) => t,
                                PortType::Generic => t,
                            };
                            let dom = domain(def, i.name);
                            let step = 0.01 * (dom.1 - dom.0);
                            (
                                random_value(&mut rng, ty, dom, i.range),
                                random_value(&mut rng, ty, (-step, step), None),
                                random_value(&mut rng, ty, (-step, step), None),
                            )
                        })
                        .collect();
                    for (k, (dx, dy)) in [(0, 0), (1, 0), (0, 1), (1, 1)].into_iter().enumerate() {
                        let pixel = (qy * 2 + dy) * WIDTH as usize + qx * 2 + dx;
                        let _ = k;
                        let mut s = s;
                        s.uv[0] += 0.01 * dx as f32;
                        s.uv[1] += 0.01 * dy as f32;
                        surfaces[pixel] = s;
                        pixel_inputs[pixel] = bases
                            .iter()
                            .map(|(b, sx, sy)| {
                                let c: Vec<f32> = (0..b.components().len())
                                    .map(|j| {
                                        b.components()[j]
                                            + dx as f32 * sx.components()[j]
                                            + dy as f32 * sy.components()[j]
                                    })
                                    .collect();
                                eval::from_components(b.ty(), &c)
                            })
                            .collect();
                    }
                }
            }
            let mut buffer = vec![[0.0f32; 4]; PIXELS * probe.stride];
            for p in 0..PIXELS {
                let s = probe::pack_surface(&surfaces[p]);
                buffer[p * probe.stride..p * probe.stride + probe::SURFACE_SLOTS]
                    .copy_from_slice(&s);
                for (i, v) in pixel_inputs[p].iter().enumerate() {
                    let mut slot = [0.0; 4];
                    slot[..v.components().len()].copy_from_slice(v.components());
                    buffer[p * probe.stride + probe::SURFACE_SLOTS + i] = slot;
                }
            }
            let mut group1 = Group1::default();
            if def.kind == "input.parameter" {
                let mut bytes = vec![0u8; 16];
                for (i, c) in parameter.components().iter().enumerate() {
                    bytes[4 * i..4 * i + 4].copy_from_slice(&c.to_le_bytes());
                }
                group1.uniform = Some((rainforge_codegen::contract::PARAMS_BINDING, bytes));
            }
            if def.kind == "texture.sample" {
                group1.sampler = Some(rainforge_codegen::contract::SAMPLER_BINDING);
                group1.textures = vec![(
                    rainforge_codegen::contract::FIRST_TEXTURE_BINDING,
                    probe_texture(),
                )];
            }
            let out = run(&probe, &buffer, &group1);
            for p in 0..PIXELS {
                let (y, x) = (p / WIDTH as usize, p % WIDTH as usize);
                let quad_of = |k: usize| ((y & !1) + k / 2) * WIDTH as usize + (x & !1) + k % 2;
                let quad: [Vec<Value>; 4] =
                    std::array::from_fn(|k| pixel_inputs[quad_of(k)].clone());
                let k = (y % 2) * 2 + x % 2;
                let cpu = cpu_eval(
                    def,
                    &node,
                    t,
                    &quad,
                    k,
                    &surfaces[p],
                    parameter,
                    &textures,
                    derivatives,
                );
                // a pixel near a discontinuity or where the function is
                // ill-conditioned (a nudge of the inputs by a few ulp moves the
                // result past the tolerance) says nothing about the code
                let nudged: [Vec<Value>; 4] = std::array::from_fn(|q| {
                    quad[q]
                        .iter()
                        .map(|v| {
                            let c: Vec<f32> =
                                v.components().iter().map(|c| c * (1.0 + 1.5e-7)).collect();
                            eval::from_components(v.ty(), &c)
                        })
                        .collect()
                });
                let cpu2 = cpu_eval(
                    def,
                    &node,
                    t,
                    &nudged,
                    k,
                    &surfaces[p],
                    parameter,
                    &textures,
                    derivatives,
                );
                for (slot, ((port, ty), v)) in probe.output_types.iter().zip(&cpu).enumerate() {
                    let Some(ty) = ty else { continue };
                    let v = eval::convert(*v, *ty);
                    let g = out[p * probe.outputs + slot];
                    let gv = eval::from_components(*ty, &g[..ty.components()]);
                    let stable = eval::close(eval::convert(cpu2[slot], *ty), v, abs, rel);
                    if !v.is_finite() || !stable {
                        skipped += 1;
                        continue;
                    }
                    compared += 1;
                    for (a, b) in gv.components().iter().zip(v.components()) {
                        worst = worst.max((a - b).abs() / (abs + rel * b.abs()));
                    }
                    if !eval::close(gv, v, abs, rel) && failures.len() < 5 {
                        failures.push(format!(
                            "  {} ({t}) output {port}: GPU {gv}, reference {v}, inputs {:?} (pixel {p}, buffer {:?})",
                            def.kind, quad[k], &buffer[p * probe.stride..(p + 1) * probe.stride]
                        ));
                    }
                }
            }
        }
        report.push(format!(
            "{:24} compared {compared:5}, skipped {skipped:4}, worst {worst:.3} of the tolerance",
            def.kind
        ));
        assert!(
            failures.is_empty(),
            "{} differs from its reference evaluation:\n{}",
            def.kind,
            failures.join("\n")
        );
        assert!(
            compared >= 200 && skipped * 5 <= compared,
            "{}: only {compared} comparisons ({skipped} skipped as ill-conditioned)",
            def.kind
        );
    }
    eprintln!("{}", report.join("\n"));
    assert_eq!(tested, probed.len());
    assert!(tested >= 40, "only {tested} kinds probed");
}

/// The texture every binding of a random graph samples.
fn graph_textures(interface: &rainforge_codegen::Interface) -> BTreeMap<String, Texels> {
    interface
        .textures
        .iter()
        .map(|t| (t.name.clone(), probe_texture()))
        .collect()
}

#[test]
fn random_graphs_compute_what_the_reference_evaluator_says() {
    use proptest::strategy::{Strategy, ValueTree};
    use proptest::test_runner::{Config, RngAlgorithm, TestRng, TestRunner};
    let _g = lock();
    let derivatives = adapter_derivatives();
    let lib = library();
    let mut runner = TestRunner::new_with_rng(
        Config::default(),
        TestRng::deterministic_rng(RngAlgorithm::ChaCha),
    );
    let strategy = crate::random_graphs::recipe();
    let (mut graphs, mut compared, mut skipped, mut tries) = (0, 0usize, 0usize, 0);
    let mut rng = Rng(0x9a9e);
    while graphs < 60 && tries < 20_000 {
        tries += 1;
        let mut recipe = strategy.new_tree(&mut runner).unwrap().current();
        recipe.format = 255;
        recipe.effect = false;
        let graph = crate::random_graphs::build(&recipe);
        let Ok(compiled) = rainforge_codegen::compile(&graph) else {
            continue;
        };
        graphs += 1;
        let analysis = rainforge_graph::analyze(&graph, lib);
        let probe = probe::material_module(&compiled, WIDTH);
        let textures = graph_textures(&compiled.interface);
        // values pass through many nodes; filtered texels carry 8-bit weights
        let (abs, rel) = if textures.is_empty() {
            (1e-3f32, 1e-3f32)
        } else {
            (8e-3, 8e-3)
        };
        let params = |name: &str| graph.parameter(name).map(|p| p.default);
        // a surface per quad, moving a little along x and y
        let mut surfaces = vec![Surface::default(); PIXELS];
        for qy in 0..HEIGHT as usize / 2 {
            for qx in 0..WIDTH as usize / 2 {
                let s = random_surface(&mut rng);
                let step = [rng.range(-0.05, 0.05), rng.range(-0.05, 0.05)];
                for (dx, dy) in [(0, 0), (1, 0), (0, 1), (1, 1)] {
                    let mut s = s;
                    s.uv[0] += step[0] * dx as f32 + 0.01 * dy as f32;
                    s.uv[1] += step[1] * dy as f32 + 0.01 * dx as f32;
                    s.world_position[0] += 0.03 * dx as f32;
                    s.world_position[2] += 0.03 * dy as f32;
                    surfaces[(qy * 2 + dy) * WIDTH as usize + qx * 2 + dx] = s;
                }
            }
        }
        let buffer: Vec<[f32; 4]> = surfaces.iter().flat_map(probe::pack_surface).collect();
        let mut group1 = Group1::default();
        let iface = &compiled.interface;
        if let Some(block) = &iface.uniforms {
            let mut bytes = vec![0u8; block.size as usize];
            for f in &block.fields {
                for (i, c) in f.default.components().iter().enumerate() {
                    let at = f.offset as usize + 4 * i;
                    bytes[at..at + 4].copy_from_slice(&c.to_le_bytes());
                }
            }
            group1.uniform = Some((block.binding, bytes));
        }
        group1.sampler = iface.sampler.map(|(_, b)| b);
        group1.textures = iface
            .textures
            .iter()
            .map(|t| (t.binding, probe_texture()))
            .collect();
        let out = run(&probe, &buffer, &group1);
        for qy in 0..HEIGHT as usize / 2 {
            for qx in 0..WIDTH as usize / 2 {
                let at = |k: usize| (qy * 2 + k / 2) * WIDTH as usize + qx * 2 + k % 2;
                let quad: [Surface; 4] = std::array::from_fn(|k| surfaces[at(k)]);
                let eval = |quad: &[Surface; 4]| {
                    eval::evaluate_quad(
                        &graph,
                        lib,
                        &analysis,
                        quad,
                        &params,
                        &textures,
                        derivatives,
                    )
                    .expect("an accepted graph evaluates")
                };
                let (cpu, values) = eval(&quad);
                // a value the specification leaves indeterminate (NaN, an
                // infinity) on the way makes the pixel's result undefined
                let defined: [bool; 4] =
                    std::array::from_fn(|k| values.values().all(|v| v[k].is_finite()));
                let nudged = quad.map(|mut s| {
                    s.uv = s.uv.map(|c| c * (1.0 + 1.5e-7));
                    s.world_position = s.world_position.map(|c| c * (1.0 + 1.5e-7));
                    s
                });
                let cpu2 = eval(&nudged).0;
                for k in 0..4 {
                    if !defined[k] {
                        skipped += probe.outputs;
                        continue;
                    }
                    for (slot, ((port, ty), v)) in
                        probe.output_types.iter().zip(&cpu[k]).enumerate()
                    {
                        let ty = ty.expect("material outputs have types");
                        let g = out[at(k) * probe.outputs + slot];
                        let gv = eval::from_components(ty, &g[..ty.components()]);
                        if !v.is_finite() || !eval::close(cpu2[k][slot], *v, abs, rel) {
                            skipped += 1;
                            continue;
                        }
                        compared += 1;
                        assert!(
                            eval::close(gv, *v, abs, rel),
                            "output {port}: GPU {gv}, reference {v} at {:?}\n{}\n{}",
                            quad[k],
                            graph.to_ron(),
                            compiled.wgsl
                        );
                    }
                }
            }
        }
    }
    eprintln!(
        "random graphs on the GPU: {graphs} graphs, {compared} values compared, {skipped} skipped as ill-conditioned"
    );
    assert_eq!(graphs, 60, "too few random graphs compiled");
    assert!(skipped * 4 <= compared, "{skipped} skipped of {compared}");
}
