//! A renderer of its own that uses a rainforge preset's looks.
//!
//! It has its own mesh (a ground of 40 x 80 m and a block standing on it),
//! its own camera, pipeline, lighting and tone map. Its ground is shaded by
//! the preset's wet material, called as a WGSL function from its own
//! fragment shader (the module `rainforge compile --module` writes, with
//! its bind group from [`Looks::material`]); the preset's rain, splashes,
//! fog and lens drops are drawn over its frame by [`Looks`]. Headless: the
//! frame is read back as an image.

use glam::{Mat4, Vec3};
use rainforge_runtime::{HostFrame, Looks, LooksTargets};
use wgpu::util::DeviceExt;

/// What to draw.
#[derive(Debug, Clone)]
pub struct Options {
    /// A built-in preset, a preset file or a bundle folder.
    pub source: String,
    pub width: u32,
    pub height: u32,
    /// Seconds since the rain began.
    pub time: f32,
    /// The rain rate instead of the preset's, mm/h.
    pub rain_mm_h: Option<f32>,
    /// Whether the looks' effects and fog are drawn over the frame.
    pub looks: bool,
    /// Frames drawn before the one kept, 1/30 s apart (the first lays the
    /// host's depth into what the drops stop on).
    pub warmup: u32,
    /// Whether each frame is waited for and timed ([`Frame::frame_ms`]).
    pub timed: bool,
}

impl Default for Options {
    fn default() -> Self {
        Options {
            source: "heavy-rain".into(),
            width: 640,
            height: 360,
            time: 1200.0,
            rain_mm_h: None,
            looks: true,
            warmup: 2,
            timed: false,
        }
    }
}

/// The frame drawn, and where the host's own geometry is.
pub struct Frame {
    pub image: image::RgbaImage,
    /// The block's outline on screen (x0, y0, x1, y1), pixels.
    pub block: [u32; 4],
    /// The first row below the horizon where the ground is seen.
    pub horizon_row: u32,
    /// The adapter it ran on.
    pub adapter: String,
    /// Each frame's time (scene, looks, tone map, submitted and waited
    /// for), ms, where timed; the first one pays the effects' prewarm.
    pub frame_ms: Vec<f64>,
}

const FRAME_DT: f32 = 1.0 / 30.0;
const COLOR: wgpu::TextureFormat = wgpu::TextureFormat::Rgba16Float;
const DEPTH: wgpu::TextureFormat = wgpu::TextureFormat::Depth32Float;
const OUTPUT: wgpu::TextureFormat = wgpu::TextureFormat::Rgba8UnormSrgb;
/// The block: its near face 6 m ahead, 2 m wide, 3 m tall.
const BLOCK_MIN: Vec3 = Vec3::new(-1.0, 0.0, 6.0);
const BLOCK_MAX: Vec3 = Vec3::new(1.0, 3.0, 8.0);

/// The host's own shader: its uniform in group 0, the preset's material
/// (the module, in group 1) for the ground.
const HOST_WGSL: &str = r#"
struct HostUniform {
    view_proj: mat4x4<f32>,
    camera: vec4<f32>,     // xyz, w: time
    weather: vec4<f32>,    // rain rate, wetness, water level, drop scale
    wind: vec4<f32>,       // xy: wind, z: splash probability
    sun_dir: vec4<f32>,
    sun: vec4<f32>,
    sky_up: vec4<f32>,
    sky_horizon: vec4<f32>,
    sky_ground: vec4<f32>,
}
@group(0) @binding(0) var<uniform> host: HostUniform;

struct VsIn {
    @location(0) position: vec3<f32>,
    @location(1) normal: vec3<f32>,
    @location(2) uv: vec2<f32>,
}
struct VsOut {
    @builtin(position) clip: vec4<f32>,
    @location(0) world: vec3<f32>,
    @location(1) normal: vec3<f32>,
    @location(2) uv: vec2<f32>,
}

@vertex
fn host_vs(v: VsIn) -> VsOut {
    var o: VsOut;
    o.clip = host.view_proj * vec4<f32>(v.position, 1.0);
    o.world = v.position;
    o.normal = v.normal;
    o.uv = v.uv;
    return o;
}

fn host_ambient(n: vec3<f32>) -> vec3<f32> {
    let up = mix(host.sky_horizon.rgb, host.sky_up.rgb, saturate(n.y));
    return mix(host.sky_ground.rgb, up, n.y * 0.5 + 0.5);
}

// The host's own shading: Lambert and a Schlick-weighted sky reflection.
fn host_shade(albedo: vec3<f32>, n: vec3<f32>, roughness: f32, p: vec3<f32>) -> vec3<f32> {
    let v = normalize(host.camera.xyz - p);
    let l = host.sun_dir.xyz;
    let diffuse = albedo / 3.14159265 * host.sun.rgb * max(dot(n, l), 0.0) + albedo * host_ambient(n);
    let f = 0.04 + 0.96 * pow(1.0 - max(dot(n, v), 0.0), 5.0);
    let gloss = (1.0 - roughness) * (1.0 - roughness);
    let r = reflect(-v, n);
    return diffuse * (1.0 - f) + f * gloss * host_ambient(r);
}

@fragment
fn host_ground(v: VsOut) -> @location(0) vec4<f32> {
    let n = normalize(v.normal);
    let m = material(MaterialInput(
        v.world, v.uv, n, normalize(host.camera.xyz - v.world), host.camera.w,
        Weather(host.weather.x, host.weather.y, host.weather.z, host.wind.xy, host.weather.w, host.wind.z),
    ));
    // the ground's tangent frame: +x, and n x t
    let t = vec3<f32>(1.0, 0.0, 0.0);
    let b = cross(n, t);
    let wn = normalize(t * m.normal.x + b * m.normal.y + n * m.normal.z);
    return vec4<f32>(host_shade(m.base_color, wn, m.roughness, v.world) + m.emission, 1.0);
}

@fragment
fn host_block(v: VsOut) -> @location(0) vec4<f32> {
    return vec4<f32>(host_shade(vec3<f32>(0.42, 0.36, 0.3), normalize(v.normal), 0.8, v.world), 1.0);
}

// The host's own tone map: exponential, at the looks' exposure.
@group(0) @binding(0) var hdr: texture_2d<f32>;
struct TonemapUniform { exposure: vec4<f32> }
@group(0) @binding(1) var<uniform> tone: TonemapUniform;

@vertex
fn host_fullscreen(@builtin(vertex_index) i: u32) -> @builtin(position) vec4<f32> {
    let p = vec2<f32>(f32((i << 1u) & 2u), f32(i & 2u));
    return vec4<f32>(p * 2.0 - 1.0, 0.0, 1.0);
}

@fragment
fn host_tonemap(@builtin(position) p: vec4<f32>) -> @location(0) vec4<f32> {
    let c = textureLoad(hdr, vec2<i32>(p.xy), 0).rgb;
    return vec4<f32>(vec3<f32>(1.0) - exp(-c * tone.exposure.x), 1.0);
}
"#;

#[repr(C)]
#[derive(Clone, Copy, bytemuck::Pod, bytemuck::Zeroable)]
struct HostUniform {
    view_proj: [[f32; 4]; 4],
    camera: [f32; 4],
    weather: [f32; 4],
    wind: [f32; 4],
    sun_dir: [f32; 4],
    sun: [f32; 4],
    sky_up: [f32; 4],
    sky_horizon: [f32; 4],
    sky_ground: [f32; 4],
}

#[repr(C)]
#[derive(Clone, Copy, bytemuck::Pod, bytemuck::Zeroable)]
struct Vertex {
    position: [f32; 3],
    normal: [f32; 3],
    uv: [f32; 2],
}

/// The ground (uv in metres) and the block, as two index ranges.
fn mesh() -> (
    Vec<Vertex>,
    Vec<u32>,
    std::ops::Range<u32>,
    std::ops::Range<u32>,
) {
    let mut v = Vec::new();
    let mut i = Vec::new();
    let mut quad = |v: &mut Vec<Vertex>, corners: [Vec3; 4], n: Vec3| {
        let base = v.len() as u32;
        for c in corners {
            v.push(Vertex {
                position: c.to_array(),
                normal: n.to_array(),
                uv: [c.x + 20.0, c.z],
            });
        }
        i.extend([base, base + 1, base + 2, base, base + 2, base + 3]);
    };
    quad(
        &mut v,
        [
            Vec3::new(-20.0, 0.0, -5.0),
            Vec3::new(-20.0, 0.0, 80.0),
            Vec3::new(20.0, 0.0, 80.0),
            Vec3::new(20.0, 0.0, -5.0),
        ],
        Vec3::Y,
    );
    let (a, b) = (BLOCK_MIN, BLOCK_MAX);
    let c = |x: f32, y: f32, z: f32| Vec3::new(x, y, z);
    // the faces the camera can see: front, top, the two sides
    let faces = [
        (
            [
                c(a.x, a.y, a.z),
                c(a.x, b.y, a.z),
                c(b.x, b.y, a.z),
                c(b.x, a.y, a.z),
            ],
            Vec3::NEG_Z,
        ),
        (
            [
                c(a.x, b.y, a.z),
                c(a.x, b.y, b.z),
                c(b.x, b.y, b.z),
                c(b.x, b.y, a.z),
            ],
            Vec3::Y,
        ),
        (
            [
                c(a.x, a.y, b.z),
                c(a.x, b.y, b.z),
                c(a.x, b.y, a.z),
                c(a.x, a.y, a.z),
            ],
            Vec3::NEG_X,
        ),
        (
            [
                c(b.x, a.y, a.z),
                c(b.x, b.y, a.z),
                c(b.x, b.y, b.z),
                c(b.x, a.y, b.z),
            ],
            Vec3::X,
        ),
    ];
    for (corners, n) in faces {
        quad(&mut v, corners, n);
    }
    (v, i, 0..6, 6..30)
}

fn camera(width: u32, height: u32) -> (Mat4, Mat4, Vec3) {
    let eye = Vec3::new(0.3, 1.5, 0.0);
    let view = Mat4::look_at_rh(eye, Vec3::new(0.3, 0.9, 20.0), Vec3::Y);
    let projection =
        Mat4::perspective_rh(55f32.to_radians(), width as f32 / height as f32, 0.1, 500.0);
    (view, projection, eye)
}

/// Renders the host's frame (with the looks over it, where asked).
pub fn render(o: &Options) -> Result<Frame, Box<dyn std::error::Error>> {
    let instance =
        wgpu::Instance::new(wgpu::InstanceDescriptor::new_without_display_handle_from_env());
    let adapter =
        pollster::block_on(instance.request_adapter(&wgpu::RequestAdapterOptions::default()))?;
    let (device, queue) = pollster::block_on(adapter.request_device(&wgpu::DeviceDescriptor {
        label: Some("host"),
        required_features: adapter.features() & rainforge_runtime::targets::HDR_FEATURES,
        required_limits: adapter.limits(),
        ..Default::default()
    }))?;
    let (w, h) = (o.width, o.height);
    let source = rainforge_runtime::preset::resolve_source(&o.source)?;
    let mut looks = Looks::of_source(
        &device,
        &queue,
        LooksTargets {
            color: COLOR,
            depth: DEPTH,
            width: w,
            height: h,
        },
        &source,
    )?;
    let material = looks.material(1)?;
    let shader = format!("{}{HOST_WGSL}", material.module.wgsl);
    let module = device.create_shader_module(wgpu::ShaderModuleDescriptor {
        label: Some("host"),
        source: wgpu::ShaderSource::Wgsl(shader.into()),
    });
    let uniform_entry = |binding| wgpu::BindGroupLayoutEntry {
        binding,
        visibility: wgpu::ShaderStages::VERTEX | wgpu::ShaderStages::FRAGMENT,
        ty: wgpu::BindingType::Buffer {
            ty: wgpu::BufferBindingType::Uniform,
            has_dynamic_offset: false,
            min_binding_size: None,
        },
        count: None,
    };
    let host_layout = device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
        label: Some("host"),
        entries: &[uniform_entry(0)],
    });
    let host_buffer = device.create_buffer(&wgpu::BufferDescriptor {
        label: Some("host"),
        size: std::mem::size_of::<HostUniform>() as u64,
        usage: wgpu::BufferUsages::UNIFORM | wgpu::BufferUsages::COPY_DST,
        mapped_at_creation: false,
    });
    let host_group = device.create_bind_group(&wgpu::BindGroupDescriptor {
        label: Some("host"),
        layout: &host_layout,
        entries: &[wgpu::BindGroupEntry {
            binding: 0,
            resource: host_buffer.as_entire_binding(),
        }],
    });
    let scene_layout = device.create_pipeline_layout(&wgpu::PipelineLayoutDescriptor {
        label: Some("host scene"),
        bind_group_layouts: &[Some(&host_layout), Some(&material.layout)],
        immediate_size: 0,
    });
    let pipeline = |fs: &str| {
        device.create_render_pipeline(&wgpu::RenderPipelineDescriptor {
            label: Some(fs),
            layout: Some(&scene_layout),
            vertex: wgpu::VertexState {
                module: &module,
                entry_point: Some("host_vs"),
                compilation_options: Default::default(),
                buffers: &[Some(wgpu::VertexBufferLayout {
                    array_stride: std::mem::size_of::<Vertex>() as u64,
                    step_mode: wgpu::VertexStepMode::Vertex,
                    attributes: &wgpu::vertex_attr_array![0 => Float32x3, 1 => Float32x3, 2 => Float32x2],
                })],
            },
            primitive: wgpu::PrimitiveState::default(),
            depth_stencil: Some(wgpu::DepthStencilState {
                format: DEPTH,
                depth_write_enabled: Some(true),
                depth_compare: Some(wgpu::CompareFunction::Less),
                stencil: Default::default(),
                bias: Default::default(),
            }),
            multisample: Default::default(),
            fragment: Some(wgpu::FragmentState {
                module: &module,
                entry_point: Some(fs),
                compilation_options: Default::default(),
                targets: &[Some(COLOR.into())],
            }),
            multiview_mask: None,
            cache: None,
        })
    };
    let ground = pipeline("host_ground");
    let block = pipeline("host_block");
    let (vertices, indices, ground_range, block_range) = mesh();
    let vb = device.create_buffer_init(&wgpu::util::BufferInitDescriptor {
        label: Some("host vertices"),
        contents: bytemuck::cast_slice(&vertices),
        usage: wgpu::BufferUsages::VERTEX,
    });
    let ib = device.create_buffer_init(&wgpu::util::BufferInitDescriptor {
        label: Some("host indices"),
        contents: bytemuck::cast_slice(&indices),
        usage: wgpu::BufferUsages::INDEX,
    });
    let texture = |label, format, usage| {
        device.create_texture(&wgpu::TextureDescriptor {
            label: Some(label),
            size: wgpu::Extent3d {
                width: w,
                height: h,
                depth_or_array_layers: 1,
            },
            mip_level_count: 1,
            sample_count: 1,
            dimension: wgpu::TextureDimension::D2,
            format,
            usage,
            view_formats: &[],
        })
    };
    let attach = wgpu::TextureUsages::RENDER_ATTACHMENT | wgpu::TextureUsages::TEXTURE_BINDING;
    let color = texture("host colour", COLOR, attach);
    let depth = texture("host depth", DEPTH, attach);
    let output = texture(
        "host output",
        OUTPUT,
        wgpu::TextureUsages::RENDER_ATTACHMENT | wgpu::TextureUsages::COPY_SRC,
    );
    let (color_view, depth_view, output_view) = (
        color.create_view(&Default::default()),
        depth.create_view(&Default::default()),
        output.create_view(&Default::default()),
    );
    // the tone map: its own pipeline over the host's radiance
    let tone_layout = device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
        label: Some("host tone map"),
        entries: &[
            wgpu::BindGroupLayoutEntry {
                binding: 0,
                visibility: wgpu::ShaderStages::FRAGMENT,
                ty: wgpu::BindingType::Texture {
                    sample_type: wgpu::TextureSampleType::Float { filterable: false },
                    view_dimension: wgpu::TextureViewDimension::D2,
                    multisampled: false,
                },
                count: None,
            },
            uniform_entry(1),
        ],
    });
    let tone_buffer = device.create_buffer(&wgpu::BufferDescriptor {
        label: Some("host tone map"),
        size: 16,
        usage: wgpu::BufferUsages::UNIFORM | wgpu::BufferUsages::COPY_DST,
        mapped_at_creation: false,
    });
    let tone_group = device.create_bind_group(&wgpu::BindGroupDescriptor {
        label: Some("host tone map"),
        layout: &tone_layout,
        entries: &[
            wgpu::BindGroupEntry {
                binding: 0,
                resource: wgpu::BindingResource::TextureView(&color_view),
            },
            wgpu::BindGroupEntry {
                binding: 1,
                resource: tone_buffer.as_entire_binding(),
            },
        ],
    });
    let tone_pipeline_layout = device.create_pipeline_layout(&wgpu::PipelineLayoutDescriptor {
        label: Some("host tone map"),
        bind_group_layouts: &[Some(&tone_layout)],
        immediate_size: 0,
    });
    let tonemap = device.create_render_pipeline(&wgpu::RenderPipelineDescriptor {
        label: Some("host tone map"),
        layout: Some(&tone_pipeline_layout),
        vertex: wgpu::VertexState {
            module: &module,
            entry_point: Some("host_fullscreen"),
            compilation_options: Default::default(),
            buffers: &[],
        },
        primitive: wgpu::PrimitiveState::default(),
        depth_stencil: None,
        multisample: Default::default(),
        fragment: Some(wgpu::FragmentState {
            module: &module,
            entry_point: Some("host_tonemap"),
            compilation_options: Default::default(),
            targets: &[Some(OUTPUT.into())],
        }),
        multiview_mask: None,
        cache: None,
    });

    let (view, projection, eye) = camera(w, h);
    let frames = o.warmup + 1;
    let mut frame_ms = Vec::new();
    for k in 0..frames {
        let started = std::time::Instant::now();
        let time = o.time - (frames - 1 - k) as f32 * FRAME_DT;
        let mut frame = HostFrame::new(view, projection, time, FRAME_DT);
        frame.rain_mm_h = o.rain_mm_h;
        looks.prepare(&queue, &frame)?;
        let f = looks.frame_state().expect("prepared");
        let light = looks.lighting().expect("prepared");
        let wb = f.weather;
        let v4 = |v: Vec3| [v.x, v.y, v.z, 0.0];
        let u = HostUniform {
            view_proj: (projection * view).to_cols_array_2d(),
            camera: [eye.x, eye.y, eye.z, f.time],
            weather: [wb.rain_rate, wb.wetness, wb.water_level, wb.drop_scale],
            wind: [wb.wind[0], wb.wind[1], wb.splash_probability, 0.0],
            sun_dir: v4(light.sun_direction),
            sun: v4(light.sun),
            sky_up: v4(light.ambient_up),
            sky_horizon: v4(light.ambient_horizon),
            sky_ground: v4(light.ambient_ground),
        };
        queue.write_buffer(&host_buffer, 0, bytemuck::bytes_of(&u));
        queue.write_buffer(
            &tone_buffer,
            0,
            bytemuck::bytes_of(&[light.exposure, 0.0, 0.0, 0.0]),
        );
        let mut enc = device.create_command_encoder(&Default::default());
        {
            let sky = light.ambient_horizon;
            let mut pass = enc.begin_render_pass(&wgpu::RenderPassDescriptor {
                label: Some("host scene"),
                color_attachments: &[Some(wgpu::RenderPassColorAttachment {
                    view: &color_view,
                    depth_slice: None,
                    resolve_target: None,
                    ops: wgpu::Operations {
                        load: wgpu::LoadOp::Clear(wgpu::Color {
                            r: sky.x as f64,
                            g: sky.y as f64,
                            b: sky.z as f64,
                            a: 1.0,
                        }),
                        store: wgpu::StoreOp::Store,
                    },
                })],
                depth_stencil_attachment: Some(wgpu::RenderPassDepthStencilAttachment {
                    view: &depth_view,
                    depth_ops: Some(wgpu::Operations {
                        load: wgpu::LoadOp::Clear(1.0),
                        store: wgpu::StoreOp::Store,
                    }),
                    stencil_ops: None,
                }),
                timestamp_writes: None,
                occlusion_query_set: None,
                multiview_mask: None,
            });
            pass.set_vertex_buffer(0, vb.slice(..));
            pass.set_index_buffer(ib.slice(..), wgpu::IndexFormat::Uint32);
            pass.set_bind_group(0, &host_group, &[]);
            pass.set_bind_group(material.group_index(), &material.group, &[]);
            pass.set_pipeline(&ground);
            pass.draw_indexed(ground_range.clone(), 0, 0..1);
            pass.set_pipeline(&block);
            pass.draw_indexed(block_range.clone(), 0, 0..1);
        }
        if o.looks {
            looks.draw(&mut enc, &color_view, &depth_view)?;
        }
        {
            let mut pass = enc.begin_render_pass(&wgpu::RenderPassDescriptor {
                label: Some("host tone map"),
                color_attachments: &[Some(wgpu::RenderPassColorAttachment {
                    view: &output_view,
                    depth_slice: None,
                    resolve_target: None,
                    ops: wgpu::Operations {
                        load: wgpu::LoadOp::Clear(wgpu::Color::BLACK),
                        store: wgpu::StoreOp::Store,
                    },
                })],
                depth_stencil_attachment: None,
                timestamp_writes: None,
                occlusion_query_set: None,
                multiview_mask: None,
            });
            pass.set_pipeline(&tonemap);
            pass.set_bind_group(0, &tone_group, &[]);
            pass.draw(0..3, 0..1);
        }
        queue.submit([enc.finish()]);
        if o.timed {
            device.poll(wgpu::PollType::wait_indefinitely())?;
            frame_ms.push(started.elapsed().as_secs_f64() * 1e3);
        }
    }
    let image = image::RgbaImage::from_raw(w, h, read_back(&device, &queue, &output, 4)?)
        .expect("the whole image");
    // the block's outline and the horizon, by the host's own camera
    let vp = projection * view;
    let screen = |p: Vec3| {
        let c = vp.project_point3(p);
        Vec3::new(
            (c.x * 0.5 + 0.5) * w as f32,
            (0.5 - c.y * 0.5) * h as f32,
            c.z,
        )
    };
    let corners: Vec<Vec3> = (0..8)
        .map(|i| {
            let pick = |bit: usize, a: f32, b: f32| if i & bit == 0 { a } else { b };
            screen(Vec3::new(
                pick(1, BLOCK_MIN.x, BLOCK_MAX.x),
                pick(2, BLOCK_MIN.y, BLOCK_MAX.y),
                pick(4, BLOCK_MIN.z, BLOCK_MAX.z),
            ))
        })
        .collect();
    let fold =
        |f: fn(f32, f32) -> f32, g: fn(&Vec3) -> f32, start| corners.iter().map(g).fold(start, f);
    let block = [
        fold(f32::min, |c| c.x, f32::MAX).max(0.0) as u32,
        fold(f32::min, |c| c.y, f32::MAX).max(0.0) as u32,
        fold(f32::max, |c| c.x, 0.0).min(w as f32) as u32,
        fold(f32::max, |c| c.y, 0.0).min(h as f32) as u32,
    ];
    let horizon_row = screen(Vec3::new(0.3, 0.0, 80.0)).y.ceil().max(0.0) as u32;
    Ok(Frame {
        image,
        block,
        horizon_row,
        adapter: adapter.get_info().name,
        frame_ms,
    })
}

/// A texture's texels read back, row by row without padding
/// (`texel` bytes each).
pub fn read_back(
    device: &wgpu::Device,
    queue: &wgpu::Queue,
    texture: &wgpu::Texture,
    texel: u32,
) -> Result<Vec<u8>, Box<dyn std::error::Error>> {
    let (w, h) = (texture.width(), texture.height());
    let row = (texel * w).div_ceil(256) * 256;
    let buffer = device.create_buffer(&wgpu::BufferDescriptor {
        label: Some("host readback"),
        size: (row * h) as u64,
        usage: wgpu::BufferUsages::COPY_DST | wgpu::BufferUsages::MAP_READ,
        mapped_at_creation: false,
    });
    let mut enc = device.create_command_encoder(&Default::default());
    enc.copy_texture_to_buffer(
        texture.as_image_copy(),
        wgpu::TexelCopyBufferInfo {
            buffer: &buffer,
            layout: wgpu::TexelCopyBufferLayout {
                offset: 0,
                bytes_per_row: Some(row),
                rows_per_image: Some(h),
            },
        },
        wgpu::Extent3d {
            width: w,
            height: h,
            depth_or_array_layers: 1,
        },
    );
    queue.submit([enc.finish()]);
    buffer.slice(..).map_async(wgpu::MapMode::Read, |_| {});
    device.poll(wgpu::PollType::wait_indefinitely())?;
    let data = buffer.slice(..).get_mapped_range()?.to_vec();
    let mut texels = Vec::with_capacity((texel * w * h) as usize);
    for y in 0..h {
        let start = (y * row) as usize;
        texels.extend_from_slice(&data[start..start + (texel * w) as usize]);
    }
    Ok(texels)
}
