//! The wgpu renderer: a compiled material on the road scene under a weather
//! state, rendered offscreen and read back.
//!
//! Passes per frame:
//! 1. **reflection** (half resolution): the sky and the props mirrored in the
//!    road plane, shaded forward — the planar reflection of the thesis;
//! 2. **G-buffer**: the road with the generated `fs_material`, the props with
//!    their own fragment stage, into the contract's four targets;
//! 3. **lighting**: GGX + Smith + Fresnel-Schlick for the sun, lamps and
//!    headlights, energy-conserving diffuse, sky ambient, planar reflection
//!    (distorted by the surface normal, stretched by roughness) with Fresnel,
//!    ambient waves on standing water, extinction from the rain;
//! 4. **tone mapping**: exposure, the ACES fit, FXAA, sRGB encoding.

use crate::scene::{Camera, Light, PropVertex, RoadVertex, Scene};
use crate::traffic::{CarSpec, CarState};
use bytemuck::{Pod, Zeroable};
use glam::{Mat4, Vec3, Vec4};
use rainforge_codegen::Interface;
use rainforge_codegen::contract::PRELUDE;
use rainforge_graph::Value;
use std::collections::BTreeMap;
use wgpu::util::DeviceExt;

const COMMON: &str = include_str!("shaders/common.wgsl");
const PROPS: &str = include_str!("shaders/props.wgsl");
const FULLSCREEN: &str = include_str!("shaders/fullscreen.wgsl");
const LIGHTING: &str = include_str!("shaders/lighting.wgsl");
const TONEMAP: &str = include_str!("shaders/tonemap.wgsl");

pub const MAX_LIGHTS: usize = 12;
/// Largest output side, pixels.
pub const MAX_SIZE: u32 = 8192;
const DEPTH: wgpu::TextureFormat = wgpu::TextureFormat::Depth32Float;
const HDR: wgpu::TextureFormat = wgpu::TextureFormat::Rgba16Float;
/// The output: 8-bit sRGB, encoded by the store (read back as sRGB bytes).
pub const OUTPUT: wgpu::TextureFormat = wgpu::TextureFormat::Rgba8UnormSrgb;
/// G-buffer formats: 8 bits where the values are in 0..1 and smooth (albedo
/// and metallic, the encoded normal and roughness), half floats for emission
/// (HDR) and water depth (small values that drive thresholds).
const GBUFFER: [wgpu::TextureFormat; 4] = [
    wgpu::TextureFormat::Rgba8Unorm,
    wgpu::TextureFormat::Rgba8Unorm,
    wgpu::TextureFormat::Rgba16Float,
    wgpu::TextureFormat::Rgba16Float,
];

#[derive(Debug, thiserror::Error)]
pub enum RenderError {
    #[error(
        "no GPU adapter found (install a Vulkan driver; for software rendering Mesa's lavapipe, Debian package mesa-vulkan-drivers): {0}"
    )]
    NoAdapter(String),
    #[error("the GPU device could not be created: {0}")]
    Device(String),
    #[error(
        "the adapter {0} cannot run the renderer: it needs Vulkan, Metal or DirectX 12, and wgpu's OpenGL backend lacks what the lighting pass reads (on Debian without a GPU: apt-get install mesa-vulkan-drivers, and leave WGPU_BACKEND unset or set it to vulkan)"
    )]
    UnsupportedAdapter(String),
    #[error("the GPU refused {what}: {message}")]
    Gpu { what: &'static str, message: String },
    #[error("size {0}x{1} is not allowed: each side must be 1 to {MAX_SIZE} pixels")]
    Size(u32, u32),
    #[error("{0}")]
    Material(String),
}

/// The shaders of the runtime, without a material, as one WGSL text per
/// module (for validation and tests).
pub fn runtime_modules() -> [(&'static str, String); 4] {
    [
        ("props", format!("{PRELUDE}{COMMON}{PROPS}")),
        ("sky", format!("{PRELUDE}{COMMON}{FULLSCREEN}")),
        (
            "lighting",
            format!("{PRELUDE}{COMMON}{FULLSCREEN}{LIGHTING}"),
        ),
        ("tonemap", format!("{PRELUDE}{COMMON}{FULLSCREEN}{TONEMAP}")),
    ]
}

/// The adapter, device and queue.
pub struct Gpu {
    pub device: wgpu::Device,
    pub queue: wgpu::Queue,
    pub adapter_info: wgpu::AdapterInfo,
    /// Errors no scope caught (and a lost device), kept for the next check
    /// instead of reaching wgpu's default handler, which panics.
    uncaptured: std::sync::Arc<std::sync::Mutex<Vec<String>>>,
}

/// Error scopes for every filter wgpu has, pushed together and popped in
/// reverse order.
pub struct Scopes {
    guards: Vec<wgpu::ErrorScopeGuard>,
}

impl Scopes {
    /// Pops the scopes; the first error any of them caught, or an error that
    /// reached the device's uncaptured handler meanwhile, names `what`.
    pub fn finish(mut self, gpu: &Gpu, what: &'static str) -> Result<(), RenderError> {
        let mut first = None;
        while let Some(g) = self.guards.pop() {
            if let Some(e) = pollster::block_on(g.pop()) {
                first.get_or_insert(e.to_string());
            }
        }
        let uncaptured = gpu.take_uncaptured();
        match first.or(uncaptured) {
            None => Ok(()),
            Some(message) => Err(RenderError::Gpu { what, message }),
        }
    }
}

impl Gpu {
    /// Opens the first adapter (any backend wgpu finds; on a machine without
    /// a GPU, lavapipe's software Vulkan).
    pub fn new() -> Result<Gpu, RenderError> {
        // Vulkan, Metal or DX12 unless WGPU_BACKEND says otherwise: wgpu's GL
        // backend cannot run the renderer, and on a machine without a Vulkan
        // driver it is all wgpu would find
        let mut desc = wgpu::InstanceDescriptor::new_without_display_handle_from_env();
        let chosen = std::env::var_os("WGPU_BACKEND").is_some();
        if !chosen {
            desc.backends = wgpu::Backends::PRIMARY;
        }
        let options = wgpu::RequestAdapterOptions {
            power_preference: wgpu::PowerPreference::HighPerformance,
            force_fallback_adapter: false,
            compatible_surface: None,
            apply_limit_buckets: false,
        };
        let adapter = match pollster::block_on(wgpu::Instance::new(desc).request_adapter(&options))
        {
            Ok(a) => a,
            Err(e) => {
                // name what there is instead, if anything
                if !chosen {
                    let mut all = wgpu::InstanceDescriptor::new_without_display_handle_from_env();
                    all.backends = wgpu::Backends::all();
                    if let Ok(a) =
                        pollster::block_on(wgpu::Instance::new(all).request_adapter(&options))
                    {
                        let i = a.get_info();
                        return Err(RenderError::UnsupportedAdapter(format!(
                            "{} ({:?}, {:?})",
                            i.name, i.backend, i.device_type
                        )));
                    }
                }
                return Err(RenderError::NoAdapter(e.to_string()));
            }
        };
        let adapter_info = adapter.get_info();
        if adapter_info.backend == wgpu::Backend::Gl {
            return Err(RenderError::UnsupportedAdapter(format!(
                "{} ({:?}, {:?})",
                adapter_info.name, adapter_info.backend, adapter_info.device_type
            )));
        }
        let (device, queue) = pollster::block_on(adapter.request_device(&wgpu::DeviceDescriptor {
            label: Some("rainforge"),
            required_features: wgpu::Features::empty(),
            required_limits: wgpu::Limits::default(),
            experimental_features: wgpu::ExperimentalFeatures::disabled(),
            memory_hints: wgpu::MemoryHints::Performance,
            trace: wgpu::Trace::Off,
        }))
        .map_err(|e| RenderError::Device(e.to_string()))?;
        let uncaptured = std::sync::Arc::new(std::sync::Mutex::new(Vec::new()));
        let sink = uncaptured.clone();
        device.on_uncaptured_error(std::sync::Arc::new(move |e: wgpu::Error| {
            if let Ok(mut v) = sink.lock() {
                v.push(e.to_string());
            }
        }));
        let sink = uncaptured.clone();
        device.set_device_lost_callback(move |reason, message| {
            if let Ok(mut v) = sink.lock() {
                v.push(format!("the device was lost ({reason:?}): {message}"));
            }
        });
        Ok(Gpu {
            device,
            queue,
            adapter_info,
            uncaptured,
        })
    }

    /// Pushes error scopes for validation, out-of-memory and internal errors.
    pub fn scopes(&self) -> Scopes {
        Scopes {
            guards: [
                wgpu::ErrorFilter::Validation,
                wgpu::ErrorFilter::OutOfMemory,
                wgpu::ErrorFilter::Internal,
            ]
            .into_iter()
            .map(|f| self.device.push_error_scope(f))
            .collect(),
        }
    }

    /// The first error that reached no scope since the last call, if any.
    pub fn take_uncaptured(&self) -> Option<String> {
        let mut v = self.uncaptured.lock().ok()?;
        let first = v.first().cloned();
        v.clear();
        first
    }

    /// "name (backend, device type)".
    pub fn adapter_name(&self) -> String {
        format!(
            "{} ({:?}, {:?})",
            self.adapter_info.name, self.adapter_info.backend, self.adapter_info.device_type
        )
    }

    /// Runs `f`, turning GPU validation errors into an error naming `what`.
    pub fn checked<T>(&self, what: &'static str, f: impl FnOnce() -> T) -> Result<T, RenderError> {
        let scopes = self.scopes();
        let value = f();
        scopes.finish(self, what).map(|_| value)
    }
}

/// The material's pipeline and bindings: all a material swap replaces.
struct MaterialPass {
    pipeline: wgpu::RenderPipeline,
    group: Option<wgpu::BindGroup>,
    uniform: Option<wgpu::Buffer>,
}

fn material_pass(
    gpu: &Gpu,
    frame_layout: &wgpu::BindGroupLayout,
    material: &Material,
) -> Result<MaterialPass, RenderError> {
    let device = &gpu.device;
    let linked = crate::linked_source(&material.wgsl);
    let module = gpu.checked("the material shader", || {
        device.create_shader_module(wgpu::ShaderModuleDescriptor {
            label: Some("material"),
            source: wgpu::ShaderSource::Wgsl(linked.into()),
        })
    })?;
    let (layout, group, uniform) = material_bindings(gpu, material)?;
    let road_layout = wgpu::VertexBufferLayout {
        array_stride: std::mem::size_of::<RoadVertex>() as u64,
        step_mode: wgpu::VertexStepMode::Vertex,
        attributes: &wgpu::vertex_attr_array![0 => Float32x3, 1 => Float32x3, 2 => Float32x2, 3 => Float32x4],
    };
    let gbuffer_targets: Vec<_> = GBUFFER.iter().map(|f| target(*f)).collect();
    let mut layouts = vec![Some(frame_layout)];
    if let Some(l) = &layout {
        layouts.push(Some(l));
    }
    let pipeline = gpu.checked("the material pipeline", || {
        pipeline(
            device,
            PipelineSpec {
                label: "material",
                module: &module,
                vs: crate::VERTEX_ENTRY,
                fs: rainforge_codegen::contract::FRAGMENT_ENTRY,
                buffers: &[Some(road_layout)],
                layouts: &layouts,
                targets: &gbuffer_targets,
                depth: depth_state(true, wgpu::CompareFunction::Less),
            },
        )
    })?;
    Ok(MaterialPass {
        pipeline,
        group,
        uniform,
    })
}

/// A material ready to bind: the compiled module, its interface, the values
/// of its uniform block and its textures.
#[derive(Debug, Clone)]
pub struct Material {
    pub wgsl: String,
    pub interface: Interface,
    /// RGBA8 textures by binding name.
    pub textures: BTreeMap<String, image::RgbaImage>,
}

impl Material {
    /// The uniform block filled with the interface's defaults.
    fn uniform_bytes(&self) -> Vec<u8> {
        uniform_bytes(&self.interface, &BTreeMap::new())
    }
}

/// The bytes of an interface's uniform block: each field takes its value
/// from `values` (by parameter name) when given there with the field's
/// type, and the interface's default otherwise.
fn uniform_bytes(interface: &Interface, values: &BTreeMap<String, Value>) -> Vec<u8> {
    let Some(block) = &interface.uniforms else {
        return Vec::new();
    };
    let mut bytes = vec![0u8; block.size as usize];
    for f in &block.fields {
        let v = values
            .get(&f.name)
            .filter(|v| v.ty() == f.default.ty())
            .unwrap_or(&f.default);
        for (i, c) in v.components().iter().enumerate() {
            let at = f.offset as usize + 4 * i;
            bytes[at..at + 4].copy_from_slice(&c.to_le_bytes());
        }
    }
    bytes
}

/// Everything that changes per frame.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FrameState {
    pub camera: Camera,
    /// Animation time, seconds.
    pub time: f32,
    pub rain_rate: f32,
    pub wetness: f32,
    pub water_level: f32,
    /// Wind over the ground (x, z), m/s.
    pub wind: [f32; 2],
    /// Towards the sun.
    pub sun_dir: Vec3,
    pub night: bool,
    pub cloudiness: f32,
    /// Extinction of rain and fog, 1/m.
    pub extinction: f32,
    pub reflections: bool,
    /// Water film above the road texture, mm (under every wheel).
    pub water_film_mm: f32,
}

#[repr(C)]
#[derive(Clone, Copy, Pod, Zeroable)]
struct FrameUniform {
    view_proj: [[f32; 4]; 4],
    camera_time: [f32; 4],
    weather: [f32; 4],
    wind: [f32; 4],
}

#[repr(C)]
#[derive(Clone, Copy, Pod, Zeroable)]
struct LightingUniform {
    inv_view_proj: [[f32; 4]; 4],
    sun_dir: [f32; 4],
    sun_color: [f32; 4],
    sky: [f32; 4],
    fog_color: [f32; 4],
    params: [f32; 4],
    ambient_up: [f32; 4],
    ambient_horizon: [f32; 4],
    ambient_ground: [f32; 4],
    lights_pos: [[f32; 4]; MAX_LIGHTS],
    lights_color: [[f32; 4]; MAX_LIGHTS],
    lights_dir: [[f32; 4]; MAX_LIGHTS],
}

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Pass {
    Reflection,
    GBuffer,
    Lighting,
    Tonemap,
}

impl Pass {
    fn name(self) -> &'static str {
        match self {
            Pass::Reflection => "reflection",
            Pass::GBuffer => "g-buffer",
            Pass::Lighting => "lighting",
            Pass::Tonemap => "tonemap",
        }
    }
}

struct Targets {
    width: u32,
    height: u32,
    gbuffer: Vec<wgpu::TextureView>,
    depth: wgpu::TextureView,
    reflection: wgpu::TextureView,
    reflection_depth: wgpu::TextureView,
    hdr: wgpu::TextureView,
    hdr_texture: wgpu::Texture,
    output: wgpu::Texture,
    output_view: wgpu::TextureView,
    lighting_group: wgpu::BindGroup,
    tonemap_group: wgpu::BindGroup,
}

/// A renderer of one material on one scene at one size.
pub struct Renderer {
    frame_layout: wgpu::BindGroupLayout,
    lighting_layout: wgpu::BindGroupLayout,
    tonemap_layout: wgpu::BindGroupLayout,
    frame_buffer: wgpu::Buffer,
    reflect_frame_buffer: wgpu::Buffer,
    lighting_buffer: wgpu::Buffer,
    frame_group: wgpu::BindGroup,
    reflect_frame_group: wgpu::BindGroup,
    material_pipeline: wgpu::RenderPipeline,
    material_group: Option<wgpu::BindGroup>,
    /// The material's parameter block and the interface that lays it out.
    material_uniform: Option<wgpu::Buffer>,
    material_interface: Interface,
    material_swaps: u64,
    props_pipeline: wgpu::RenderPipeline,
    props_forward_pipeline: wgpu::RenderPipeline,
    sky_pipeline: wgpu::RenderPipeline,
    lighting_pipeline: wgpu::RenderPipeline,
    tonemap_pipeline: wgpu::RenderPipeline,
    road: (wgpu::Buffer, u32),
    props: (wgpu::Buffer, u32),
    lights: Vec<Light>,
    /// The cars, and their vertices of the frame being drawn (rewritten
    /// from the frame's time before each frame).
    cars: Vec<CarSpec>,
    car_buffer: wgpu::Buffer,
    car_vertices: std::sync::atomic::AtomicU32,
    linear_clamp: wgpu::Sampler,
    targets: Targets,
    triangles: usize,
}

fn uniform_entry(binding: u32) -> wgpu::BindGroupLayoutEntry {
    wgpu::BindGroupLayoutEntry {
        binding,
        visibility: wgpu::ShaderStages::VERTEX | wgpu::ShaderStages::FRAGMENT,
        ty: wgpu::BindingType::Buffer {
            ty: wgpu::BufferBindingType::Uniform,
            has_dynamic_offset: false,
            min_binding_size: None,
        },
        count: None,
    }
}

fn texture_entry(binding: u32, sample_type: wgpu::TextureSampleType) -> wgpu::BindGroupLayoutEntry {
    wgpu::BindGroupLayoutEntry {
        binding,
        visibility: wgpu::ShaderStages::FRAGMENT,
        ty: wgpu::BindingType::Texture {
            sample_type,
            view_dimension: wgpu::TextureViewDimension::D2,
            multisampled: false,
        },
        count: None,
    }
}

fn sampler_entry(binding: u32) -> wgpu::BindGroupLayoutEntry {
    wgpu::BindGroupLayoutEntry {
        binding,
        visibility: wgpu::ShaderStages::FRAGMENT,
        ty: wgpu::BindingType::Sampler(wgpu::SamplerBindingType::Filtering),
        count: None,
    }
}

const FLOAT: wgpu::TextureSampleType = wgpu::TextureSampleType::Float { filterable: true };

fn target(format: wgpu::TextureFormat) -> Option<wgpu::ColorTargetState> {
    Some(wgpu::ColorTargetState {
        format,
        blend: None,
        write_mask: wgpu::ColorWrites::ALL,
    })
}

fn depth_state(write: bool, compare: wgpu::CompareFunction) -> Option<wgpu::DepthStencilState> {
    Some(wgpu::DepthStencilState {
        format: DEPTH,
        depth_write_enabled: Some(write),
        depth_compare: Some(compare),
        stencil: Default::default(),
        bias: Default::default(),
    })
}

struct PipelineSpec<'a> {
    label: &'static str,
    module: &'a wgpu::ShaderModule,
    vs: &'static str,
    fs: &'static str,
    buffers: &'a [Option<wgpu::VertexBufferLayout<'a>>],
    layouts: &'a [Option<&'a wgpu::BindGroupLayout>],
    targets: &'a [Option<wgpu::ColorTargetState>],
    depth: Option<wgpu::DepthStencilState>,
}

fn pipeline(device: &wgpu::Device, s: PipelineSpec) -> wgpu::RenderPipeline {
    let layout = device.create_pipeline_layout(&wgpu::PipelineLayoutDescriptor {
        label: Some(s.label),
        bind_group_layouts: s.layouts,
        immediate_size: 0,
    });
    device.create_render_pipeline(&wgpu::RenderPipelineDescriptor {
        label: Some(s.label),
        layout: Some(&layout),
        vertex: wgpu::VertexState {
            module: s.module,
            entry_point: Some(s.vs),
            compilation_options: Default::default(),
            buffers: s.buffers,
        },
        primitive: wgpu::PrimitiveState::default(),
        depth_stencil: s.depth,
        multisample: Default::default(),
        fragment: Some(wgpu::FragmentState {
            module: s.module,
            entry_point: Some(s.fs),
            compilation_options: Default::default(),
            targets: s.targets,
        }),
        multiview_mask: None,
        cache: None,
    })
}

fn texture(
    device: &wgpu::Device,
    label: &str,
    w: u32,
    h: u32,
    format: wgpu::TextureFormat,
    extra: wgpu::TextureUsages,
) -> wgpu::Texture {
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
        usage: wgpu::TextureUsages::RENDER_ATTACHMENT
            | wgpu::TextureUsages::TEXTURE_BINDING
            | extra,
        view_formats: &[],
    })
}

/// The sky of `common.wgsl` without the sun's disk and glow, for the
/// ambient light computed once per frame. `mode`: 0 day, 1 overcast, 2 night.
fn sky_radiance(d: Vec3, mode: f32, cloud: f32, sun_intensity: f32) -> Vec3 {
    let up = d.y;
    if mode > 1.5 {
        let glow = Vec3::new(0.012, 0.009, 0.006) * (1.0 - up.abs().clamp(0.0, 1.0)).powi(6);
        return Vec3::new(0.002, 0.0025, 0.005)
            .lerp(Vec3::new(0.0006, 0.0008, 0.002), up.clamp(0.0, 1.0))
            + glow;
    }
    let h = up.clamp(0.0, 1.0).powf(0.45);
    let clear = Vec3::new(0.75, 0.82, 0.92).lerp(Vec3::new(0.22, 0.4, 0.78), h) * 0.6;
    let overcast = Vec3::new(0.62, 0.64, 0.68) * (0.55 + 0.45 * up.clamp(0.0, 1.0)) * 0.55;
    let col = clear.lerp(overcast, cloud);
    if up < 0.0 {
        return col.lerp(
            Vec3::new(0.18, 0.17, 0.16) * (0.4 + 0.6 * sun_intensity),
            (-up * 8.0).clamp(0.0, 1.0),
        );
    }
    col
}

fn mat(m: Mat4) -> [[f32; 4]; 4] {
    m.to_cols_array_2d()
}

impl Renderer {
    pub fn new(
        gpu: &Gpu,
        material: &Material,
        scene: &Scene,
        width: u32,
        height: u32,
    ) -> Result<Renderer, RenderError> {
        if width == 0 || height == 0 || width > MAX_SIZE || height > MAX_SIZE {
            return Err(RenderError::Size(width, height));
        }
        let device = &gpu.device;
        let frame_layout = device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
            label: Some("frame"),
            entries: &[uniform_entry(0), uniform_entry(1)],
        });
        let lighting_layout = device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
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
        let tonemap_layout = device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
            label: Some("tonemap inputs"),
            entries: &[texture_entry(0, FLOAT), sampler_entry(1)],
        });
        let uniform = |label, size: usize| {
            device.create_buffer(&wgpu::BufferDescriptor {
                label: Some(label),
                size: size as u64,
                usage: wgpu::BufferUsages::UNIFORM | wgpu::BufferUsages::COPY_DST,
                mapped_at_creation: false,
            })
        };
        let frame_buffer = uniform("frame", std::mem::size_of::<FrameUniform>());
        let reflect_frame_buffer = uniform("reflected frame", std::mem::size_of::<FrameUniform>());
        let lighting_buffer = uniform("lighting", std::mem::size_of::<LightingUniform>());
        let frame_group_of = |buf: &wgpu::Buffer| {
            device.create_bind_group(&wgpu::BindGroupDescriptor {
                label: Some("frame"),
                layout: &frame_layout,
                entries: &[
                    wgpu::BindGroupEntry {
                        binding: 0,
                        resource: buf.as_entire_binding(),
                    },
                    wgpu::BindGroupEntry {
                        binding: 1,
                        resource: lighting_buffer.as_entire_binding(),
                    },
                ],
            })
        };
        let frame_group = frame_group_of(&frame_buffer);
        let reflect_frame_group = frame_group_of(&reflect_frame_buffer);

        // ---- the material
        let gbuffer_targets: Vec<_> = GBUFFER.iter().map(|f| target(*f)).collect();
        let MaterialPass {
            pipeline: material_pipeline,
            group: material_group,
            uniform: material_uniform,
        } = material_pass(gpu, &frame_layout, material)?;

        // ---- the runtime's own shaders
        let [props_src, sky_src, lighting_src, tonemap_src] = runtime_modules();
        let module = |label: &'static str, src: String| {
            gpu.checked("a runtime shader", || {
                device.create_shader_module(wgpu::ShaderModuleDescriptor {
                    label: Some(label),
                    source: wgpu::ShaderSource::Wgsl(src.into()),
                })
            })
        };
        let props_module = module("props", props_src.1)?;
        let sky_module = module("sky", sky_src.1)?;
        let lighting_module = module("lighting", lighting_src.1)?;
        let tonemap_module = module("tonemap", tonemap_src.1)?;
        let prop_layout = wgpu::VertexBufferLayout {
            array_stride: std::mem::size_of::<PropVertex>() as u64,
            step_mode: wgpu::VertexStepMode::Vertex,
            attributes: &wgpu::vertex_attr_array![0 => Float32x3, 1 => Float32x3, 2 => Float32x4, 3 => Float32x4],
        };
        let (
            props_pipeline,
            props_forward_pipeline,
            sky_pipeline,
            lighting_pipeline,
            tonemap_pipeline,
        ) = gpu.checked("the runtime pipelines", || {
            (
                pipeline(
                    device,
                    PipelineSpec {
                        label: "props",
                        module: &props_module,
                        vs: "vs_props",
                        fs: "fs_props_gbuffer",
                        buffers: &[Some(prop_layout.clone())],
                        layouts: &[Some(&frame_layout)],
                        targets: &gbuffer_targets,
                        depth: depth_state(true, wgpu::CompareFunction::Less),
                    },
                ),
                pipeline(
                    device,
                    PipelineSpec {
                        label: "props (reflected)",
                        module: &props_module,
                        vs: "vs_props",
                        fs: "fs_props_forward",
                        buffers: &[Some(prop_layout.clone())],
                        layouts: &[Some(&frame_layout)],
                        targets: &[target(HDR)],
                        depth: depth_state(true, wgpu::CompareFunction::Less),
                    },
                ),
                pipeline(
                    device,
                    PipelineSpec {
                        label: "sky (reflected)",
                        module: &sky_module,
                        vs: "vs_fullscreen",
                        fs: "fs_sky",
                        buffers: &[],
                        layouts: &[Some(&frame_layout)],
                        targets: &[target(HDR)],
                        depth: depth_state(false, wgpu::CompareFunction::Always),
                    },
                ),
                pipeline(
                    device,
                    PipelineSpec {
                        label: "lighting",
                        module: &lighting_module,
                        vs: "vs_fullscreen",
                        fs: "fs_lighting",
                        buffers: &[],
                        layouts: &[Some(&frame_layout), Some(&lighting_layout)],
                        targets: &[target(HDR)],
                        depth: None,
                    },
                ),
                pipeline(
                    device,
                    PipelineSpec {
                        label: "tonemap",
                        module: &tonemap_module,
                        vs: "vs_fullscreen",
                        fs: "fs_tonemap",
                        buffers: &[],
                        layouts: &[Some(&frame_layout), Some(&tonemap_layout)],
                        targets: &[target(OUTPUT)],
                        depth: None,
                    },
                ),
            )
        })?;

        let vertex_buffer = |label, bytes: &[u8]| {
            device.create_buffer_init(&wgpu::util::BufferInitDescriptor {
                label: Some(label),
                contents: bytes,
                usage: wgpu::BufferUsages::VERTEX,
            })
        };
        let road = (
            vertex_buffer("road", bytemuck::cast_slice(&scene.road)),
            scene.road.len() as u32,
        );
        let props = (
            vertex_buffer("props", bytemuck::cast_slice(&scene.props)),
            scene.props.len() as u32,
        );
        let car_buffer = device.create_buffer(&wgpu::BufferDescriptor {
            label: Some("cars"),
            size: (scene.cars.len().max(1)
                * crate::traffic::vertices_per_car()
                * std::mem::size_of::<PropVertex>()) as u64,
            usage: wgpu::BufferUsages::VERTEX | wgpu::BufferUsages::COPY_DST,
            mapped_at_creation: false,
        });
        let linear_clamp = device.create_sampler(&wgpu::SamplerDescriptor {
            label: Some("linear clamp"),
            address_mode_u: wgpu::AddressMode::ClampToEdge,
            address_mode_v: wgpu::AddressMode::ClampToEdge,
            address_mode_w: wgpu::AddressMode::ClampToEdge,
            mag_filter: wgpu::FilterMode::Linear,
            min_filter: wgpu::FilterMode::Linear,
            ..Default::default()
        });
        let targets = make_targets(
            device,
            &lighting_layout,
            &tonemap_layout,
            &linear_clamp,
            width,
            height,
        );
        Ok(Renderer {
            frame_layout,
            lighting_layout,
            tonemap_layout,
            frame_buffer,
            reflect_frame_buffer,
            lighting_buffer,
            frame_group,
            reflect_frame_group,
            material_pipeline,
            material_group,
            material_uniform,
            material_interface: material.interface.clone(),
            material_swaps: 0,
            props_pipeline,
            props_forward_pipeline,
            sky_pipeline,
            lighting_pipeline,
            tonemap_pipeline,
            road,
            props,
            lights: scene.lights.clone(),
            cars: scene.cars.clone(),
            car_buffer,
            car_vertices: std::sync::atomic::AtomicU32::new(0),
            linear_clamp,
            targets,
            triangles: scene.triangles(),
        })
    }

    pub fn size(&self) -> (u32, u32) {
        (self.targets.width, self.targets.height)
    }

    pub fn triangles(&self) -> usize {
        self.triangles
    }

    /// Changes the output size.
    pub fn resize(&mut self, gpu: &Gpu, width: u32, height: u32) -> Result<(), RenderError> {
        if width == 0 || height == 0 || width > MAX_SIZE || height > MAX_SIZE {
            return Err(RenderError::Size(width, height));
        }
        self.targets = make_targets(
            &gpu.device,
            &self.lighting_layout,
            &self.tonemap_layout,
            &self.linear_clamp,
            width,
            height,
        );
        Ok(())
    }

    /// Sets the material's exposed parameters (by name) without rebuilding
    /// anything: only the uniform block is rewritten. Parameters not named
    /// take their defaults; names the material does not have, or values of
    /// another type, are ignored.
    pub fn set_parameters(&self, gpu: &Gpu, values: &BTreeMap<String, Value>) {
        if let Some(buffer) = &self.material_uniform {
            let bytes = uniform_bytes(&self.material_interface, values);
            gpu.queue.write_buffer(buffer, 0, &bytes);
        }
    }

    /// Swaps the material: only its pipeline and bindings are built; the
    /// scene, targets and the other passes stay. On an error the old
    /// material stays.
    pub fn set_material(&mut self, gpu: &Gpu, material: &Material) -> Result<(), RenderError> {
        let m = material_pass(gpu, &self.frame_layout, material)?;
        self.material_pipeline = m.pipeline;
        self.material_group = m.group;
        self.material_uniform = m.uniform;
        self.material_interface = material.interface.clone();
        self.material_swaps += 1;
        Ok(())
    }

    /// How many times [`Renderer::set_material`] swapped the material.
    pub fn material_swaps(&self) -> u64 {
        self.material_swaps
    }

    /// The frame-group layout (group 0), for callers building their own pipelines.
    pub fn frame_layout(&self) -> &wgpu::BindGroupLayout {
        &self.frame_layout
    }

    /// The output texture ([`OUTPUT`]: RGBA8 sRGB).
    pub fn output(&self) -> &wgpu::Texture {
        &self.targets.output
    }

    fn write_uniforms(&self, gpu: &Gpu, f: &FrameState) {
        let (w, h) = self.size();
        let aspect = w as f32 / h as f32;
        let vp = f.camera.view_proj(aspect);
        let cam = f.camera.position;
        let weather = [f.rain_rate, f.wetness, f.water_level, 0.0];
        let wind = [f.wind[0], f.wind[1], 0.0, 0.0];
        let frame = FrameUniform {
            view_proj: mat(vp),
            camera_time: [cam.x, cam.y, cam.z, f.time],
            weather,
            wind,
        };
        // the mirror image in the road plane y = 0
        let mirror = Mat4::from_scale(Vec3::new(1.0, -1.0, 1.0));
        let reflected = FrameUniform {
            view_proj: mat(vp * mirror),
            camera_time: [cam.x, -cam.y, cam.z, f.time],
            weather,
            wind,
        };
        gpu.queue
            .write_buffer(&self.frame_buffer, 0, bytemuck::bytes_of(&frame));
        gpu.queue.write_buffer(
            &self.reflect_frame_buffer,
            0,
            bytemuck::bytes_of(&reflected),
        );

        // the cars where the frame's time puts them
        let mut car_vertices = Vec::new();
        let mut car_lights = Vec::new();
        crate::traffic::geometry(
            &self.cars_at(f.time, f.water_film_mm),
            &mut car_vertices,
            &mut car_lights,
        );
        if !car_vertices.is_empty() {
            gpu.queue
                .write_buffer(&self.car_buffer, 0, bytemuck::cast_slice(&car_vertices));
        }
        self.car_vertices.store(
            car_vertices.len() as u32,
            std::sync::atomic::Ordering::Relaxed,
        );
        let mut lights: Vec<&Light> = self
            .lights
            .iter()
            .chain(&car_lights)
            .filter(|l| f.night || !l.night_only)
            .collect();
        lights.sort_by(|a, b| {
            let (da, db) = (
                a.position.distance_squared(cam),
                b.position.distance_squared(cam),
            );
            da.total_cmp(&db)
        });
        lights.truncate(MAX_LIGHTS);
        let mut u = LightingUniform::zeroed();
        u.inv_view_proj = mat(vp.inverse());
        let sun_intensity = if f.night {
            0.0
        } else {
            (f.sun_dir.y * 4.0).clamp(0.0, 1.0) * 1.1
        };
        u.sun_dir = Vec4::from((f.sun_dir.normalize(), sun_intensity)).to_array();
        let mode = if f.night {
            2.0
        } else if f.cloudiness >= 0.75 {
            1.0
        } else {
            0.0
        };
        u.sun_color = [1.0, 0.95, 0.88, mode];
        let exposure = if f.night {
            2.5
        } else {
            1.1 + 0.5 * f.cloudiness
        };
        let ambient = if f.night {
            1.0
        } else {
            1.0 - 0.2 * f.cloudiness
        };
        u.sky = [
            f.cloudiness.clamp(0.0, 1.0),
            exposure,
            f.extinction.max(0.0),
            ambient,
        ];
        let fog = if f.night {
            [0.012, 0.011, 0.012]
        } else {
            [
                0.55 * (1.0 - 0.2 * f.cloudiness),
                0.58 * (1.0 - 0.2 * f.cloudiness),
                0.62 * (1.0 - 0.2 * f.cloudiness),
            ]
        };
        let wind_speed = (f.wind[0] * f.wind[0] + f.wind[1] * f.wind[1]).sqrt();
        u.fog_color = [fog[0], fog[1], fog[2], 0.6 + 0.1 * wind_speed.min(10.0)];
        let sky = |d: Vec3| sky_radiance(d, mode, f.cloudiness.clamp(0.0, 1.0), sun_intensity);
        u.ambient_up = Vec4::from((sky(Vec3::Y), 0.0)).to_array();
        u.ambient_horizon = Vec4::from((sky(Vec3::new(0.7, 0.1, 0.7).normalize()), 0.0)).to_array();
        let night_ground = if f.night {
            Vec3::new(0.004, 0.0035, 0.003)
        } else {
            Vec3::ZERO
        };
        let ground = Vec3::new(0.12, 0.115, 0.11) * (0.3 + 0.7 * sun_intensity) + night_ground;
        u.ambient_ground = Vec4::from((ground, 0.0)).to_array();
        u.params = [
            lights.len() as f32,
            if f.reflections { 1.0 } else { 0.0 },
            0.35,
            1.0 / h as f32,
        ];
        for (i, l) in lights.iter().enumerate() {
            u.lights_pos[i] = [l.position.x, l.position.y, l.position.z, l.range];
            let (dir, cone) = l.spot.unwrap_or((Vec3::NEG_Y, -2.0));
            u.lights_color[i] = [l.color.x, l.color.y, l.color.z, cone];
            u.lights_dir[i] = [dir.x, dir.y, dir.z, 0.0];
        }
        gpu.queue
            .write_buffer(&self.lighting_buffer, 0, bytemuck::bytes_of(&u));
    }

    /// The cars at `time` seconds, over a water film of `film_mm`: where
    /// they are, how fast, and their wheels.
    pub fn cars_at(&self, time: f32, film_mm: f32) -> Vec<CarState> {
        self.cars.iter().map(|c| c.at(time, film_mm)).collect()
    }

    /// Renders one frame into the output texture and waits for the GPU.
    pub fn render(&self, gpu: &Gpu, f: &FrameState) -> Result<(), RenderError> {
        self.render_passes(gpu, f, false).map(|_| ())
    }

    /// Renders one frame with each pass submitted and waited for on its own,
    /// and returns the time of each.
    pub fn render_timed(
        &self,
        gpu: &Gpu,
        f: &FrameState,
    ) -> Result<Vec<(&'static str, std::time::Duration)>, RenderError> {
        self.render_passes(gpu, f, true)
    }

    fn render_passes(
        &self,
        gpu: &Gpu,
        f: &FrameState,
        timed: bool,
    ) -> Result<Vec<(&'static str, std::time::Duration)>, RenderError> {
        self.write_uniforms(gpu, f);
        let scopes = gpu.scopes();
        let wait = || {
            gpu.device
                .poll(wgpu::PollType::wait_indefinitely())
                .map_err(|e| RenderError::Gpu {
                    what: "waiting for the frame",
                    message: e.to_string(),
                })
        };
        let mut passes = vec![Pass::GBuffer, Pass::Lighting, Pass::Tonemap];
        if f.reflections {
            passes.insert(0, Pass::Reflection);
        }
        let mut times = Vec::new();
        let mut enc = gpu
            .device
            .create_command_encoder(&wgpu::CommandEncoderDescriptor {
                label: Some("frame"),
            });
        for pass in passes {
            let start = std::time::Instant::now();
            self.encode(&mut enc, pass);
            if timed {
                let done = std::mem::replace(
                    &mut enc,
                    gpu.device.create_command_encoder(&Default::default()),
                );
                gpu.queue.submit([done.finish()]);
                wait()?;
                times.push((pass.name(), start.elapsed()));
            }
        }
        gpu.queue.submit([enc.finish()]);
        wait()?;
        scopes.finish(gpu, "the frame")?;
        Ok(times)
    }

    fn draw_cars(&self, pass: &mut wgpu::RenderPass<'_>) {
        let n = self.car_vertices.load(std::sync::atomic::Ordering::Relaxed);
        if n > 0 {
            pass.set_vertex_buffer(0, self.car_buffer.slice(..));
            pass.draw(0..n, 0..1);
        }
    }

    fn encode(&self, enc: &mut wgpu::CommandEncoder, which: Pass) {
        let t = &self.targets;
        let clear = |view| {
            Some(wgpu::RenderPassColorAttachment {
                view,
                depth_slice: None,
                resolve_target: None,
                ops: wgpu::Operations {
                    load: wgpu::LoadOp::Clear(wgpu::Color::TRANSPARENT),
                    store: wgpu::StoreOp::Store,
                },
            })
        };
        let depth = |view| {
            Some(wgpu::RenderPassDepthStencilAttachment {
                view,
                depth_ops: Some(wgpu::Operations {
                    load: wgpu::LoadOp::Clear(1.0),
                    store: wgpu::StoreOp::Store,
                }),
                stencil_ops: None,
            })
        };
        match which {
            Pass::Reflection => {
                let mut pass = enc.begin_render_pass(&wgpu::RenderPassDescriptor {
                    label: Some("reflection"),
                    color_attachments: &[clear(&t.reflection)],
                    depth_stencil_attachment: depth(&t.reflection_depth),
                    timestamp_writes: None,
                    occlusion_query_set: None,
                    multiview_mask: None,
                });
                pass.set_bind_group(0, &self.reflect_frame_group, &[]);
                pass.set_pipeline(&self.sky_pipeline);
                pass.draw(0..3, 0..1);
                pass.set_pipeline(&self.props_forward_pipeline);
                pass.set_vertex_buffer(0, self.props.0.slice(..));
                pass.draw(0..self.props.1, 0..1);
                self.draw_cars(&mut pass);
            }
            Pass::GBuffer => {
                let attachments: Vec<_> = t.gbuffer.iter().map(clear).collect();
                let mut pass = enc.begin_render_pass(&wgpu::RenderPassDescriptor {
                    label: Some("g-buffer"),
                    color_attachments: &attachments,
                    depth_stencil_attachment: depth(&t.depth),
                    timestamp_writes: None,
                    occlusion_query_set: None,
                    multiview_mask: None,
                });
                pass.set_bind_group(0, &self.frame_group, &[]);
                // props first: they hide much of the road's fragments
                pass.set_pipeline(&self.props_pipeline);
                pass.set_vertex_buffer(0, self.props.0.slice(..));
                pass.draw(0..self.props.1, 0..1);
                self.draw_cars(&mut pass);
                pass.set_pipeline(&self.material_pipeline);
                if let Some(g) = &self.material_group {
                    pass.set_bind_group(1, g, &[]);
                }
                pass.set_vertex_buffer(0, self.road.0.slice(..));
                pass.draw(0..self.road.1, 0..1);
            }
            Pass::Lighting | Pass::Tonemap => {
                let (view, pipeline, group) = match which {
                    Pass::Lighting => (&t.hdr, &self.lighting_pipeline, &t.lighting_group),
                    _ => (&t.output_view, &self.tonemap_pipeline, &t.tonemap_group),
                };
                let mut pass = enc.begin_render_pass(&wgpu::RenderPassDescriptor {
                    label: Some(which.name()),
                    color_attachments: &[clear(view)],
                    depth_stencil_attachment: None,
                    timestamp_writes: None,
                    occlusion_query_set: None,
                    multiview_mask: None,
                });
                pass.set_bind_group(0, &self.frame_group, &[]);
                pass.set_bind_group(1, group, &[]);
                pass.set_pipeline(pipeline);
                pass.draw(0..3, 0..1);
            }
        }
    }

    /// Reads the output back (sRGB-encoded RGBA8).
    pub fn read_rgba(&self, gpu: &Gpu) -> Result<image::RgbaImage, RenderError> {
        let (w, h) = self.size();
        let pixels = read_texture(gpu, &self.targets.output, w, h, 4)?;
        Ok(image::RgbaImage::from_raw(w, h, pixels).expect("the buffer holds the whole image"))
    }

    /// Reads the linear HDR radiance before tone mapping, RGBA per pixel.
    pub fn read_hdr(&self, gpu: &Gpu) -> Result<Vec<[f32; 4]>, RenderError> {
        let (w, h) = self.size();
        let bytes = read_texture(gpu, &self.targets.hdr_texture, w, h, 8)?;
        Ok(bytes
            .chunks_exact(8)
            .map(|p| {
                let c = |i: usize| half::f16::from_le_bytes([p[2 * i], p[2 * i + 1]]).to_f32();
                [c(0), c(1), c(2), c(3)]
            })
            .collect())
    }
}

/// Copies a texture to the CPU as tightly packed rows.
fn read_texture(
    gpu: &Gpu,
    texture: &wgpu::Texture,
    w: u32,
    h: u32,
    bytes_per_pixel: u32,
) -> Result<Vec<u8>, RenderError> {
    let scopes = gpu.scopes();
    let row = bytes_per_pixel * w;
    let padded =
        row.div_ceil(wgpu::COPY_BYTES_PER_ROW_ALIGNMENT) * wgpu::COPY_BYTES_PER_ROW_ALIGNMENT;
    let buffer = gpu.device.create_buffer(&wgpu::BufferDescriptor {
        label: Some("readback"),
        size: (padded * h) as u64,
        usage: wgpu::BufferUsages::COPY_DST | wgpu::BufferUsages::MAP_READ,
        mapped_at_creation: false,
    });
    let mut enc = gpu
        .device
        .create_command_encoder(&wgpu::CommandEncoderDescriptor {
            label: Some("readback"),
        });
    enc.copy_texture_to_buffer(
        wgpu::TexelCopyTextureInfo {
            texture,
            mip_level: 0,
            origin: wgpu::Origin3d::ZERO,
            aspect: wgpu::TextureAspect::All,
        },
        wgpu::TexelCopyBufferInfo {
            buffer: &buffer,
            layout: wgpu::TexelCopyBufferLayout {
                offset: 0,
                bytes_per_row: Some(padded),
                rows_per_image: Some(h),
            },
        },
        wgpu::Extent3d {
            width: w,
            height: h,
            depth_or_array_layers: 1,
        },
    );
    gpu.queue.submit([enc.finish()]);
    let slice = buffer.slice(..);
    slice.map_async(wgpu::MapMode::Read, |_| {});
    gpu.device
        .poll(wgpu::PollType::wait_indefinitely())
        .map_err(|e| RenderError::Gpu {
            what: "reading the frame back",
            message: e.to_string(),
        })?;
    scopes.finish(gpu, "reading the frame back")?;
    let data = slice.get_mapped_range().map_err(|e| RenderError::Gpu {
        what: "reading the frame back",
        message: e.to_string(),
    })?;
    let mut pixels = Vec::with_capacity((row * h) as usize);
    for y in 0..h as usize {
        let start = y * padded as usize;
        pixels.extend_from_slice(&data[start..start + row as usize]);
    }
    drop(data);
    buffer.unmap();
    Ok(pixels)
}

fn make_targets(
    device: &wgpu::Device,
    lighting_layout: &wgpu::BindGroupLayout,
    tonemap_layout: &wgpu::BindGroupLayout,
    sampler: &wgpu::Sampler,
    width: u32,
    height: u32,
) -> Targets {
    let none = wgpu::TextureUsages::empty();
    let view = |t: wgpu::Texture| t.create_view(&Default::default());
    let gbuffer: Vec<wgpu::TextureView> = GBUFFER
        .iter()
        .enumerate()
        .map(|(i, f)| {
            view(texture(
                device,
                &format!("g-buffer {i}"),
                width,
                height,
                *f,
                none,
            ))
        })
        .collect();
    let depth = view(texture(device, "depth", width, height, DEPTH, none));
    let (rw, rh) = (width.div_ceil(2), height.div_ceil(2));
    let reflection = view(texture(device, "reflection", rw, rh, HDR, none));
    let reflection_depth = view(texture(device, "reflection depth", rw, rh, DEPTH, none));
    let hdr_texture = texture(
        device,
        "hdr",
        width,
        height,
        HDR,
        wgpu::TextureUsages::COPY_SRC,
    );
    let hdr = hdr_texture.create_view(&Default::default());
    let output = texture(
        device,
        "output",
        width,
        height,
        OUTPUT,
        wgpu::TextureUsages::COPY_SRC,
    );
    let output_view = output.create_view(&Default::default());
    fn tex(binding: u32, v: &wgpu::TextureView) -> wgpu::BindGroupEntry<'_> {
        wgpu::BindGroupEntry {
            binding,
            resource: wgpu::BindingResource::TextureView(v),
        }
    }
    let lighting_group = device.create_bind_group(&wgpu::BindGroupDescriptor {
        label: Some("lighting inputs"),
        layout: lighting_layout,
        entries: &[
            tex(0, &gbuffer[0]),
            tex(1, &gbuffer[1]),
            tex(2, &gbuffer[2]),
            tex(3, &gbuffer[3]),
            tex(4, &depth),
            tex(5, &reflection),
            wgpu::BindGroupEntry {
                binding: 6,
                resource: wgpu::BindingResource::Sampler(sampler),
            },
        ],
    });
    let tonemap_group = device.create_bind_group(&wgpu::BindGroupDescriptor {
        label: Some("tonemap inputs"),
        layout: tonemap_layout,
        entries: &[
            tex(0, &hdr),
            wgpu::BindGroupEntry {
                binding: 1,
                resource: wgpu::BindingResource::Sampler(sampler),
            },
        ],
    });
    Targets {
        width,
        height,
        gbuffer,
        depth,
        reflection,
        reflection_depth,
        hdr,
        hdr_texture,
        output,
        output_view,
        lighting_group,
        tonemap_group,
    }
}

type MaterialBindings = (
    Option<wgpu::BindGroupLayout>,
    Option<wgpu::BindGroup>,
    Option<wgpu::Buffer>,
);

/// The material's bind group (group 1) from its interface.
fn material_bindings(gpu: &Gpu, m: &Material) -> Result<MaterialBindings, RenderError> {
    let device = &gpu.device;
    let iface = &m.interface;
    if iface.uniforms.is_none() && iface.textures.is_empty() {
        return Ok((None, None, None));
    }
    let mut entries = Vec::new();
    if let Some(u) = &iface.uniforms {
        entries.push(uniform_entry(u.binding));
    }
    if let Some((_, binding)) = iface.sampler {
        entries.push(sampler_entry(binding));
    }
    for t in &iface.textures {
        entries.push(texture_entry(t.binding, FLOAT));
    }
    let layout = device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
        label: Some("material"),
        entries: &entries,
    });
    let uniform = iface.uniforms.as_ref().map(|u| {
        let buffer = device.create_buffer_init(&wgpu::util::BufferInitDescriptor {
            label: Some("material parameters"),
            contents: &m.uniform_bytes(),
            usage: wgpu::BufferUsages::UNIFORM | wgpu::BufferUsages::COPY_DST,
        });
        (buffer, u.binding)
    });
    let sampler = device.create_sampler(&wgpu::SamplerDescriptor {
        label: Some("material sampler"),
        address_mode_u: wgpu::AddressMode::Repeat,
        address_mode_v: wgpu::AddressMode::Repeat,
        mag_filter: wgpu::FilterMode::Linear,
        min_filter: wgpu::FilterMode::Linear,
        ..Default::default()
    });
    let mut views = Vec::new();
    for t in &iface.textures {
        let img = m.textures.get(&t.name).ok_or_else(|| {
            RenderError::Material(format!(
                "the material samples texture {:?}, which was not provided",
                t.name
            ))
        })?;
        let tex = device.create_texture(&wgpu::TextureDescriptor {
            label: Some(&t.name),
            size: wgpu::Extent3d {
                width: img.width(),
                height: img.height(),
                depth_or_array_layers: 1,
            },
            mip_level_count: 1,
            sample_count: 1,
            dimension: wgpu::TextureDimension::D2,
            format: wgpu::TextureFormat::Rgba8Unorm,
            usage: wgpu::TextureUsages::TEXTURE_BINDING | wgpu::TextureUsages::COPY_DST,
            view_formats: &[],
        });
        gpu.queue.write_texture(
            wgpu::TexelCopyTextureInfo {
                texture: &tex,
                mip_level: 0,
                origin: wgpu::Origin3d::ZERO,
                aspect: wgpu::TextureAspect::All,
            },
            img.as_raw(),
            wgpu::TexelCopyBufferLayout {
                offset: 0,
                bytes_per_row: Some(4 * img.width()),
                rows_per_image: Some(img.height()),
            },
            wgpu::Extent3d {
                width: img.width(),
                height: img.height(),
                depth_or_array_layers: 1,
            },
        );
        views.push((t.binding, tex.create_view(&Default::default())));
    }
    let mut group_entries = Vec::new();
    if let Some((buffer, binding)) = &uniform {
        group_entries.push(wgpu::BindGroupEntry {
            binding: *binding,
            resource: buffer.as_entire_binding(),
        });
    }
    if let Some((_, binding)) = iface.sampler {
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
    let group = gpu.checked("the material's bindings", || {
        device.create_bind_group(&wgpu::BindGroupDescriptor {
            label: Some("material"),
            layout: &layout,
            entries: &group_entries,
        })
    })?;
    Ok((Some(layout), Some(group), uniform.map(|(b, _)| b)))
}
