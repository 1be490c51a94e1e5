//! The adapter, the device and its queue, and the errors of rendering:
//! every wgpu error (validation, out of memory, internal, uncaptured, a lost
//! device) ends up in a [`RenderError`]; wgpu's default handler, which
//! panics, never runs.

use crate::targets::MAX_SIZE;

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
        Gpu::with_storage_limit(u64::MAX)
    }

    /// A device that binds at most `max_bytes` per storage buffer (or what
    /// the adapter allows, if less): to check effect budgets against a
    /// smaller GPU than this one.
    pub fn with_storage_limit(max_bytes: u64) -> Result<Gpu, RenderError> {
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
        // 32-bit float radiance where the adapter blends and filters it
        let features = adapter.features() & crate::targets::HDR_FEATURES;
        let (device, queue) = pollster::block_on(
            adapter.request_device(&wgpu::DeviceDescriptor {
                label: Some("rainforge"),
                required_features: features,
                // effects bind their particle rings whole: as large as the
                // adapter allows
                required_limits: wgpu::Limits {
                    max_storage_buffer_binding_size: adapter
                        .limits()
                        .max_storage_buffer_binding_size
                        .min(max_bytes),
                    max_buffer_size: adapter.limits().max_buffer_size,
                    ..wgpu::Limits::default()
                },
                experimental_features: wgpu::ExperimentalFeatures::disabled(),
                memory_hints: wgpu::MemoryHints::Performance,
                trace: wgpu::Trace::Off,
            }),
        )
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

    /// The host's own device and queue (an embedding: [`crate::looks`]).
    /// Its uncaptured-error handler stays the host's: every call of the
    /// runtime on it runs inside error scopes of its own.
    pub fn of_host(device: &wgpu::Device, queue: &wgpu::Queue) -> Gpu {
        Gpu {
            device: device.clone(),
            queue: queue.clone(),
            adapter_info: device.adapter_info(),
            uncaptured: Default::default(),
        }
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

    /// Waits until the work submitted so far is done; an error names
    /// `what`.
    pub fn wait(&self, what: &'static str) -> Result<(), RenderError> {
        self.device
            .poll(wgpu::PollType::wait_indefinitely())
            .map(|_| ())
            .map_err(|e| RenderError::Gpu {
                what,
                message: e.to_string(),
            })
    }

    /// Runs `f`, turning GPU validation errors into an error naming `what`.
    pub fn checked<T>(&self, what: &'static str, f: impl FnOnce() -> T) -> Result<T, RenderError> {
        let scopes = self.scopes();
        let value = f();
        scopes.finish(self, what).map(|_| value)
    }
}

/// A buffer the GPU copies into and the CPU maps.
fn staging(gpu: &Gpu, size: u64) -> wgpu::Buffer {
    gpu.device.create_buffer(&wgpu::BufferDescriptor {
        label: Some("readback"),
        size,
        usage: wgpu::BufferUsages::COPY_DST | wgpu::BufferUsages::MAP_READ,
        mapped_at_creation: false,
    })
}

/// Runs `copy` into a staging buffer of `size` bytes, waits, and returns
/// its bytes; errors (the copy's included) name `what`.
fn read_back(
    gpu: &Gpu,
    size: u64,
    what: &'static str,
    copy: impl FnOnce(&mut wgpu::CommandEncoder, &wgpu::Buffer),
) -> Result<Vec<u8>, RenderError> {
    let scopes = gpu.scopes();
    let buffer = staging(gpu, size);
    let mut enc = gpu
        .device
        .create_command_encoder(&wgpu::CommandEncoderDescriptor {
            label: Some("readback"),
        });
    copy(&mut enc, &buffer);
    gpu.queue.submit([enc.finish()]);
    let slice = buffer.slice(..);
    slice.map_async(wgpu::MapMode::Read, |_| {});
    let fail = |message: String| RenderError::Gpu { what, message };
    gpu.device
        .poll(wgpu::PollType::wait_indefinitely())
        .map_err(|e| fail(e.to_string()))?;
    scopes.finish(gpu, what)?;
    let data = slice
        .get_mapped_range()
        .map_err(|e| fail(e.to_string()))?
        .to_vec();
    buffer.unmap();
    Ok(data)
}

/// Copies the first `size` bytes of a buffer (with COPY_SRC) to the CPU.
pub(crate) fn read_buffer(
    gpu: &Gpu,
    buffer: &wgpu::Buffer,
    size: u64,
) -> Result<Vec<u8>, RenderError> {
    read_buffer_at(gpu, buffer, 0, size)
}

/// Copies `size` bytes of a buffer (with COPY_SRC) from `offset` (a
/// multiple of 4) to the CPU.
pub(crate) fn read_buffer_at(
    gpu: &Gpu,
    buffer: &wgpu::Buffer,
    offset: u64,
    size: u64,
) -> Result<Vec<u8>, RenderError> {
    let size = size.div_ceil(4) * 4;
    read_back(gpu, size, "reading a buffer back", |enc, staging| {
        enc.copy_buffer_to_buffer(buffer, offset, staging, 0, size)
    })
}

/// Copies a texture to the CPU as tightly packed rows.
pub(crate) fn read_texture(
    gpu: &Gpu,
    texture: &wgpu::Texture,
    w: u32,
    h: u32,
    bytes_per_pixel: u32,
) -> Result<Vec<u8>, RenderError> {
    read_texture_layer(gpu, texture, w, h, bytes_per_pixel, 0)
}

/// Copies layer `layer` of a texture to the CPU as tightly packed rows.
pub(crate) fn read_texture_layer(
    gpu: &Gpu,
    texture: &wgpu::Texture,
    w: u32,
    h: u32,
    bytes_per_pixel: u32,
    layer: u32,
) -> Result<Vec<u8>, RenderError> {
    let row = bytes_per_pixel * w;
    let padded =
        row.div_ceil(wgpu::COPY_BYTES_PER_ROW_ALIGNMENT) * wgpu::COPY_BYTES_PER_ROW_ALIGNMENT;
    let data = read_back(
        gpu,
        (padded * h) as u64,
        "reading the frame back",
        |enc, buffer| {
            enc.copy_texture_to_buffer(
                wgpu::TexelCopyTextureInfo {
                    texture,
                    mip_level: 0,
                    origin: wgpu::Origin3d {
                        x: 0,
                        y: 0,
                        z: layer,
                    },
                    aspect: wgpu::TextureAspect::All,
                },
                wgpu::TexelCopyBufferInfo {
                    buffer,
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
            )
        },
    )?;
    let mut pixels = Vec::with_capacity((row * h) as usize);
    for y in 0..h as usize {
        let start = y * padded as usize;
        pixels.extend_from_slice(&data[start..start + row as usize]);
    }
    Ok(pixels)
}

/// The bytes of an interface's uniform block: each field takes its value
/// from `values` (by parameter name) when given there with the field's
/// type, and the interface's default otherwise.
pub(crate) fn uniform_bytes(
    interface: &rainforge_codegen::Interface,
    values: &std::collections::BTreeMap<String, rainforge_graph::Value>,
) -> Vec<u8> {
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

// ---------------------------------------------------------------------------
// Pipeline helpers: attachments, bind group entries, pipelines.

/// A colour attachment cleared to transparent black.
pub(crate) fn clear(view: &wgpu::TextureView) -> Option<wgpu::RenderPassColorAttachment<'_>> {
    Some(wgpu::RenderPassColorAttachment {
        view,
        depth_slice: None,
        resolve_target: None,
        ops: wgpu::Operations {
            load: wgpu::LoadOp::Clear(wgpu::Color::TRANSPARENT),
            store: wgpu::StoreOp::Store,
        },
    })
}

/// A colour attachment drawn over (what it holds kept).
pub(crate) fn over(view: &wgpu::TextureView) -> Option<wgpu::RenderPassColorAttachment<'_>> {
    Some(wgpu::RenderPassColorAttachment {
        view,
        depth_slice: None,
        resolve_target: None,
        ops: wgpu::Operations {
            load: wgpu::LoadOp::Load,
            store: wgpu::StoreOp::Store,
        },
    })
}

/// A depth attachment cleared to the far plane.
pub(crate) fn clear_depth(
    view: &wgpu::TextureView,
) -> Option<wgpu::RenderPassDepthStencilAttachment<'_>> {
    Some(wgpu::RenderPassDepthStencilAttachment {
        view,
        depth_ops: Some(wgpu::Operations {
            load: wgpu::LoadOp::Clear(1.0),
            store: wgpu::StoreOp::Store,
        }),
        stencil_ops: None,
    })
}

/// A render pass over `color` (and `depth`), labelled.
pub(crate) fn begin<'e>(
    enc: &'e mut wgpu::CommandEncoder,
    label: &'static str,
    color: &[Option<wgpu::RenderPassColorAttachment<'_>>],
    depth: Option<wgpu::RenderPassDepthStencilAttachment<'_>>,
) -> wgpu::RenderPass<'e> {
    enc.begin_render_pass(&wgpu::RenderPassDescriptor {
        label: Some(label),
        color_attachments: color,
        depth_stencil_attachment: depth,
        timestamp_writes: None,
        occlusion_query_set: None,
        multiview_mask: None,
    })
}

/// A shader module from WGSL.
pub(crate) fn module(
    device: &wgpu::Device,
    label: &'static str,
    wgsl: String,
) -> wgpu::ShaderModule {
    device.create_shader_module(wgpu::ShaderModuleDescriptor {
        label: Some(label),
        source: wgpu::ShaderSource::Wgsl(wgsl.into()),
    })
}

pub(crate) fn uniform_entry(binding: u32) -> wgpu::BindGroupLayoutEntry {
    wgpu::BindGroupLayoutEntry {
        binding,
        // compute too: the reference tracer evaluates materials at its hits
        visibility: wgpu::ShaderStages::VERTEX
            | wgpu::ShaderStages::FRAGMENT
            | wgpu::ShaderStages::COMPUTE,
        ty: wgpu::BindingType::Buffer {
            ty: wgpu::BufferBindingType::Uniform,
            has_dynamic_offset: false,
            min_binding_size: None,
        },
        count: None,
    }
}

pub(crate) fn texture_entry(
    binding: u32,
    sample_type: wgpu::TextureSampleType,
) -> wgpu::BindGroupLayoutEntry {
    wgpu::BindGroupLayoutEntry {
        binding,
        visibility: wgpu::ShaderStages::FRAGMENT | wgpu::ShaderStages::COMPUTE,
        ty: wgpu::BindingType::Texture {
            sample_type,
            view_dimension: wgpu::TextureViewDimension::D2,
            multisampled: false,
        },
        count: None,
    }
}

pub(crate) fn sampler_entry(binding: u32) -> wgpu::BindGroupLayoutEntry {
    wgpu::BindGroupLayoutEntry {
        binding,
        visibility: wgpu::ShaderStages::FRAGMENT | wgpu::ShaderStages::COMPUTE,
        ty: wgpu::BindingType::Sampler(wgpu::SamplerBindingType::Filtering),
        count: None,
    }
}

/// A storage buffer of a compute stage.
pub(crate) fn storage_entry(binding: u32, read_only: bool) -> wgpu::BindGroupLayoutEntry {
    wgpu::BindGroupLayoutEntry {
        binding,
        visibility: wgpu::ShaderStages::COMPUTE,
        ty: wgpu::BindingType::Buffer {
            ty: wgpu::BufferBindingType::Storage { read_only },
            has_dynamic_offset: false,
            min_binding_size: None,
        },
        count: None,
    }
}

pub(crate) const FLOAT: wgpu::TextureSampleType =
    wgpu::TextureSampleType::Float { filterable: true };

pub(crate) fn target(format: wgpu::TextureFormat) -> Option<wgpu::ColorTargetState> {
    Some(wgpu::ColorTargetState {
        format,
        blend: None,
        write_mask: wgpu::ColorWrites::ALL,
    })
}

pub(crate) fn depth_state(
    write: bool,
    compare: wgpu::CompareFunction,
) -> Option<wgpu::DepthStencilState> {
    Some(wgpu::DepthStencilState {
        format: crate::targets::DEPTH,
        depth_write_enabled: Some(write),
        depth_compare: Some(compare),
        stencil: Default::default(),
        bias: Default::default(),
    })
}

pub(crate) struct PipelineSpec<'a> {
    pub(crate) label: &'static str,
    pub(crate) module: &'a wgpu::ShaderModule,
    pub(crate) vs: &'static str,
    pub(crate) fs: &'static str,
    pub(crate) buffers: &'a [Option<wgpu::VertexBufferLayout<'a>>],
    pub(crate) layouts: &'a [Option<&'a wgpu::BindGroupLayout>],
    pub(crate) targets: &'a [Option<wgpu::ColorTargetState>],
    pub(crate) depth: Option<wgpu::DepthStencilState>,
}

pub(crate) fn pipeline(device: &wgpu::Device, s: PipelineSpec) -> wgpu::RenderPipeline {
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
