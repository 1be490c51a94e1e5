//! The rain-occlusion map: the scene's surfaces seen from the sky along the
//! rain's fall direction (tilted by the wind), as the depth of the first
//! surface a falling drop meets, over a square around the camera. The
//! effects' `Collision` stops drops on whatever it holds (roofs, balconies,
//! awnings, the kerbs), and materials' `input.sheltered` keeps dry what it
//! covers. It is drawn again only when the square or the fall direction
//! moves (the scene's surfaces stand still).
//!
//! Frame group bindings 6 (its projection) and 7 (the depth), in the
//! materials' and the effects' group 0 alike; declared by the `rf_rain_map`
//! helper only in modules that read it.
//!
//! The same map drawn along the sunlight ([`MapKind::Sun`], bindings 8 and
//! 9, over a wider square) is the sun's shadow map, which the lighting
//! pass reads.

use crate::frame::FrameState;
use crate::gpu::{Gpu, RenderError};
use bytemuck::{Pod, Zeroable};
use glam::{Mat4, Vec3};
use wgpu::util::DeviceExt;

/// Texels on a side.
pub const TEXELS: u32 = 1024;
/// Half the side of the square the map covers, m.
pub const HALF_SIDE_M: f32 = 64.0;
/// How far above the square the map looks from, m (and twice: its depth).
pub const HEIGHT_M: f32 = 150.0;
/// The fall speed the map tilts with: a drop of about 2 mm (m/s).
pub const FALL_SPEED: f32 = 6.5;
/// The map's square follows the camera in steps of this, m.
const SNAP_M: f32 = 8.0;

pub const PROJECTION_BINDING: u32 = 6;
pub const DEPTH_BINDING: u32 = 7;
pub const SUN_PROJECTION_BINDING: u32 = 8;
pub const SUN_DEPTH_BINDING: u32 = 9;
/// Half the side of the square the sun's map covers, m.
pub const SUN_HALF_SIDE_M: f32 = 96.0;

/// Along what a map looks at the scene.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum MapKind {
    /// The rain's fall (tilted by the wind).
    Rain,
    /// The sunlight: the sun's shadow map.
    Sun,
}

impl MapKind {
    fn direction(self, f: &FrameState) -> Vec3 {
        match self {
            MapKind::Rain => fall_direction(f),
            // a sun lower than about 5 degrees casts shadows longer than the
            // map: looked at from that height
            MapKind::Sun => {
                let d = -f.sun_dir.normalize_or(Vec3::Y);
                Vec3::new(d.x, d.y.min(-0.09), d.z).normalize()
            }
        }
    }

    fn half_side(self) -> f32 {
        match self {
            MapKind::Rain => HALF_SIDE_M,
            MapKind::Sun => SUN_HALF_SIDE_M,
        }
    }

    /// Its bindings in the frame group: the projection, the depth.
    pub fn bindings(self) -> (u32, u32) {
        match self {
            MapKind::Rain => (PROJECTION_BINDING, DEPTH_BINDING),
            MapKind::Sun => (SUN_PROJECTION_BINDING, SUN_DEPTH_BINDING),
        }
    }
}

/// `RfRainMap` of the `rf_rain_map` helper.
#[repr(C)]
#[derive(Clone, Copy, Pod, Zeroable, PartialEq)]
pub(crate) struct RainMapUniform {
    view_proj: [[f32; 4]; 4],
    /// x: texels on a side; y: 1 when drawn; z: depth range m; w: unused.
    params: [f32; 4],
    /// xyz: the fall direction (unit, down).
    fall: [f32; 4],
}

/// Where the map is for a frame: its centre and fall direction, quantised,
/// so that a frame that moves neither draws nothing.
#[derive(Debug, Clone, Copy, PartialEq)]
struct Placement {
    centre: [i32; 2],
    fall: [i32; 3],
}

impl Placement {
    fn of(f: &FrameState, kind: MapKind) -> Placement {
        let c = f.camera.ground_ahead(kind.half_side() * 0.35);
        let d = kind.direction(f);
        Placement {
            centre: [(c.x / SNAP_M).round() as i32, (c.y / SNAP_M).round() as i32],
            fall: [
                (d.x * 100.0).round() as i32,
                (d.y * 100.0).round() as i32,
                (d.z * 100.0).round() as i32,
            ],
        }
    }

    fn direction(&self) -> Vec3 {
        Vec3::new(
            self.fall[0] as f32,
            self.fall[1] as f32,
            self.fall[2] as f32,
        )
        .normalize()
    }

    fn view_proj(&self, half_side: f32) -> Mat4 {
        let centre = Vec3::new(
            self.centre[0] as f32 * SNAP_M,
            0.0,
            self.centre[1] as f32 * SNAP_M,
        );
        let d = self.direction();
        let eye = centre - d * (HEIGHT_M / -d.y);
        let view = Mat4::look_at_rh(eye, eye + d, Vec3::Z);
        let s = half_side;
        Mat4::orthographic_rh(-s, s, -s, s, 0.0, 2.0 * HEIGHT_M / -d.y) * view
    }
}

/// The direction drops fall in a frame: the fall speed and the wind.
pub fn fall_direction(f: &FrameState) -> Vec3 {
    let w = f.weather.wind;
    Vec3::new(w[0], -FALL_SPEED, w[1]).normalize()
}

/// The map and what it was last drawn for.
pub struct RainMap {
    kind: MapKind,
    pub(crate) uniform: wgpu::Buffer,
    pub(crate) view: wgpu::TextureView,
    depth: wgpu::TextureView,
    pipeline: wgpu::RenderPipeline,
    frame_layout: wgpu::BindGroupLayout,
    drawn: std::sync::Mutex<Option<Placement>>,
    /// How many times it was drawn (for tests and the bench).
    pub(crate) draws: std::sync::atomic::AtomicU64,
}

// The map's depth written as a colour: a float texture every shading
// language can load from (GLSL cannot load from a depth texture).
const SHADER: &str = r#"
struct RainMapDraw { view_proj: mat4x4<f32> }
@group(0) @binding(0) var<uniform> map: RainMapDraw;
@vertex
fn vs_map(@location(0) position: vec3<f32>) -> @builtin(position) vec4<f32> {
    return map.view_proj * vec4<f32>(position, 1.0);
}
@fragment
fn fs_map(@builtin(position) p: vec4<f32>) -> @location(0) vec4<f32> {
    return vec4<f32>(p.z, 0.0, 0.0, 1.0);
}
"#;

/// The format of the map.
const FORMAT: wgpu::TextureFormat = wgpu::TextureFormat::R32Float;

impl RainMap {
    pub fn new(gpu: &Gpu) -> Result<RainMap, RenderError> {
        RainMap::of_kind(gpu, MapKind::Rain)
    }

    /// A map along what `kind` says.
    pub fn of_kind(gpu: &Gpu, kind: MapKind) -> Result<RainMap, RenderError> {
        let device = &gpu.device;
        gpu.checked("the rain map", || {
            let size = wgpu::Extent3d {
                width: TEXELS,
                height: TEXELS,
                depth_or_array_layers: 1,
            };
            let depth = device.create_texture(&wgpu::TextureDescriptor {
                label: Some("rain map depth"),
                size,
                mip_level_count: 1,
                sample_count: 1,
                dimension: wgpu::TextureDimension::D2,
                format: crate::targets::DEPTH,
                usage: wgpu::TextureUsages::RENDER_ATTACHMENT,
                view_formats: &[],
            });
            let texture = device.create_texture(&wgpu::TextureDescriptor {
                label: Some("rain map"),
                size: wgpu::Extent3d {
                    width: TEXELS,
                    height: TEXELS,
                    depth_or_array_layers: 1,
                },
                mip_level_count: 1,
                sample_count: 1,
                dimension: wgpu::TextureDimension::D2,
                format: FORMAT,
                usage: wgpu::TextureUsages::RENDER_ATTACHMENT
                    | wgpu::TextureUsages::TEXTURE_BINDING,
                view_formats: &[],
            });
            let uniform = device.create_buffer_init(&wgpu::util::BufferInitDescriptor {
                label: Some("rain map projection"),
                contents: bytemuck::bytes_of(&RainMapUniform::zeroed()),
                usage: wgpu::BufferUsages::UNIFORM | wgpu::BufferUsages::COPY_DST,
            });
            let frame_layout = device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
                label: Some("rain map draw"),
                entries: &[crate::gpu::uniform_entry(0)],
            });
            let module = crate::gpu::module(device, "rain map", SHADER.to_string());
            let layout = device.create_pipeline_layout(&wgpu::PipelineLayoutDescriptor {
                label: Some("rain map"),
                bind_group_layouts: &[Some(&frame_layout)],
                immediate_size: 0,
            });
            let pipeline = device.create_render_pipeline(&wgpu::RenderPipelineDescriptor {
                label: Some("rain map"),
                layout: Some(&layout),
                vertex: wgpu::VertexState {
                    module: &module,
                    entry_point: Some("vs_map"),
                    compilation_options: Default::default(),
                    buffers: &[Some(crate::frame::surface_vertex_layout())],
                },
                primitive: wgpu::PrimitiveState::default(),
                depth_stencil: crate::gpu::depth_state(true, wgpu::CompareFunction::Less),
                multisample: Default::default(),
                fragment: Some(wgpu::FragmentState {
                    module: &module,
                    entry_point: Some("fs_map"),
                    compilation_options: Default::default(),
                    targets: &[Some(FORMAT.into())],
                }),
                multiview_mask: None,
                cache: None,
            });
            RainMap {
                kind,
                uniform,
                view: texture.create_view(&Default::default()),
                depth: depth.create_view(&Default::default()),
                pipeline,
                frame_layout,
                drawn: std::sync::Mutex::new(None),
                draws: std::sync::atomic::AtomicU64::new(0),
            }
        })
    }

    /// Along what the map looks.
    pub fn kind(&self) -> MapKind {
        self.kind
    }

    /// Draws the map for frame `f` where it moved since it was last drawn.
    pub(crate) fn update(
        &self,
        gpu: &Gpu,
        f: &FrameState,
        surfaces: &crate::surfaces::Surfaces,
    ) -> Result<(), RenderError> {
        let place = Placement::of(f, self.kind);
        let mut drawn = self.drawn.lock().unwrap_or_else(|e| e.into_inner());
        if *drawn == Some(place) {
            return Ok(());
        }
        let (vp, u) = self.uniform_of(&place);
        let device = &gpu.device;
        let draw_uniform = device.create_buffer_init(&wgpu::util::BufferInitDescriptor {
            label: Some("rain map draw"),
            contents: bytemuck::bytes_of(&u.view_proj),
            usage: wgpu::BufferUsages::UNIFORM,
        });
        let group = device.create_bind_group(&wgpu::BindGroupDescriptor {
            label: Some("rain map draw"),
            layout: &self.frame_layout,
            entries: &[wgpu::BindGroupEntry {
                binding: 0,
                resource: draw_uniform.as_entire_binding(),
            }],
        });
        let mut enc = device.create_command_encoder(&wgpu::CommandEncoderDescriptor {
            label: Some("rain map"),
        });
        {
            let mut pass = self.begin(&mut enc, "rain map");
            pass.set_pipeline(&self.pipeline);
            pass.set_bind_group(0, &group, &[]);
            // no level coarser than a texel
            let texel = 2.0 * self.kind.half_side() / TEXELS as f32;
            surfaces.draw_every(&mut pass, vp, crate::surfaces::Detail::Texel(texel), false);
        }
        gpu.queue
            .write_buffer(&self.uniform, 0, bytemuck::bytes_of(&u));
        gpu.queue.submit([enc.finish()]);
        self.draws
            .fetch_add(1, std::sync::atomic::Ordering::Relaxed);
        *drawn = Some(place);
        Ok(())
    }

    /// The map's projection at `place`, and its uniform.
    fn uniform_of(&self, place: &Placement) -> (Mat4, RainMapUniform) {
        let vp = place.view_proj(self.kind.half_side());
        let d = place.direction();
        let u = RainMapUniform {
            view_proj: vp.to_cols_array_2d(),
            params: [TEXELS as f32, 1.0, 2.0 * HEIGHT_M / -d.y, 0.0],
            fall: [d.x, d.y, d.z, 0.0],
        };
        (vp, u)
    }

    /// A pass drawing the map, cleared to the far end: the open sky.
    fn begin<'e>(
        &self,
        enc: &'e mut wgpu::CommandEncoder,
        label: &'static str,
    ) -> wgpu::RenderPass<'e> {
        let colour = wgpu::RenderPassColorAttachment {
            view: &self.view,
            resolve_target: None,
            depth_slice: None,
            ops: wgpu::Operations {
                load: wgpu::LoadOp::Clear(wgpu::Color::WHITE),
                store: wgpu::StoreOp::Store,
            },
        };
        crate::gpu::begin(
            enc,
            label,
            &[Some(colour)],
            crate::gpu::clear_depth(&self.depth),
        )
    }

    /// The frame group's entries for the map (bindings 6 and 7; the sun's
    /// 8 and 9).
    pub(crate) fn bindings(&self) -> [wgpu::BindGroupEntry<'_>; 2] {
        let (projection, depth) = self.kind.bindings();
        [
            wgpu::BindGroupEntry {
                binding: projection,
                resource: self.uniform.as_entire_binding(),
            },
            wgpu::BindGroupEntry {
                binding: depth,
                resource: wgpu::BindingResource::TextureView(&self.view),
            },
        ]
    }
}

/// The layout entries of bindings 6 and 7, visible to `stages`.
pub(crate) fn layout_entries(stages: wgpu::ShaderStages) -> [wgpu::BindGroupLayoutEntry; 2] {
    layout_entries_of(MapKind::Rain, stages)
}

/// The layout entries of a map's bindings, visible to `stages`.
pub(crate) fn layout_entries_of(
    kind: MapKind,
    stages: wgpu::ShaderStages,
) -> [wgpu::BindGroupLayoutEntry; 2] {
    let (projection, depth) = kind.bindings();
    [
        wgpu::BindGroupLayoutEntry {
            binding: projection,
            visibility: stages,
            ty: wgpu::BindingType::Buffer {
                ty: wgpu::BufferBindingType::Uniform,
                has_dynamic_offset: false,
                min_binding_size: None,
            },
            count: None,
        },
        wgpu::BindGroupLayoutEntry {
            binding: depth,
            visibility: stages,
            ty: wgpu::BindingType::Texture {
                sample_type: wgpu::TextureSampleType::Float { filterable: false },
                view_dimension: wgpu::TextureViewDimension::D2,
                multisampled: false,
            },
            count: None,
        },
    ]
}

/// Grid cells across the host's depth the depth mesh draws (and down:
/// in proportion to the frame).
pub const DEPTH_MESH_COLUMNS: u32 = 192;

/// The rain map drawn from another renderer's depth ([`crate::looks`]):
/// the host's depth, unprojected, as a mesh of a grid over its frame,
/// seen along the fall as the scene's surfaces are. A cell whose corners
/// lie at distances more than a quarter apart spans an edge (a car's
/// outline against the road behind it), and is left out, as is the sky,
/// and so is a cell steeper than 60 degrees: drops run down a wall, and
/// splash where a surface faces up.
pub(crate) struct DepthMesh {
    pipeline: wgpu::RenderPipeline,
    layout: wgpu::BindGroupLayout,
    uniform: wgpu::Buffer,
}

#[repr(C)]
#[derive(Clone, Copy, Pod, Zeroable)]
struct DepthMeshUniform {
    map_view_proj: [[f32; 4]; 4],
    inv_view_proj: [[f32; 4]; 4],
    /// x, y: grid columns and rows; z, w: the depth's size in pixels.
    grid: [f32; 4],
    /// xyz: the host's camera.
    eye: [f32; 4],
}

const DEPTH_MESH_SHADER: &str = r#"
struct DepthMeshDraw {
    map_view_proj: mat4x4<f32>,
    inv_view_proj: mat4x4<f32>,
    grid: vec4<f32>,
    eye: vec4<f32>,
}
@group(0) @binding(0) var<uniform> d: DepthMeshDraw;
@group(0) @binding(1) var host_depth: texture_depth_2d;

// The world position under grid corner c; w: 1 where the depth holds a
// surface (not the far plane).
fn corner(c: vec2<u32>) -> vec4<f32> {
    let size = d.grid.zw;
    let px = min(vec2<f32>(c) / d.grid.xy * size, size - vec2<f32>(1.0));
    let z = textureLoad(host_depth, vec2<i32>(px), 0);
    let centre = (px + vec2<f32>(0.5)) / size;
    let ndc = vec4<f32>(centre.x * 2.0 - 1.0, 1.0 - centre.y * 2.0, z, 1.0);
    let w = d.inv_view_proj * ndc;
    return vec4<f32>(w.xyz / w.w, select(0.0, 1.0, z < 1.0));
}

@vertex
fn vs_depth_mesh(@builtin(vertex_index) i: u32) -> @builtin(position) vec4<f32> {
    let tri = i / 3u;
    let cell = tri / 2u;
    let cols = u32(d.grid.x);
    let a = vec2<u32>(cell % cols, cell / cols);
    var c = array<vec2<u32>, 3>(a, a + vec2<u32>(1u, 0u), a + vec2<u32>(0u, 1u));
    if tri % 2u == 1u {
        c = array<vec2<u32>, 3>(a + vec2<u32>(1u, 0u), a + vec2<u32>(1u, 1u), a + vec2<u32>(0u, 1u));
    }
    let p0 = corner(c[0]);
    let p1 = corner(c[1]);
    let p2 = corner(c[2]);
    let r0 = distance(p0.xyz, d.eye.xyz);
    let r1 = distance(p1.xyz, d.eye.xyz);
    let r2 = distance(p2.xyz, d.eye.xyz);
    let near = min(r0, min(r1, r2));
    let far = max(r0, max(r1, r2));
    // what faces up: a wall stops no drop (they run down it), and no
    // splash starts on it
    let n = normalize(cross(p1.xyz - p0.xyz, p2.xyz - p0.xyz));
    let whole = p0.w * p1.w * p2.w > 0.5 && far < near * 1.25 && abs(n.y) > 0.5;
    var p = array<vec3<f32>, 3>(p0.xyz, p1.xyz, p2.xyz);
    // a cell left out: its three corners at one point outside the map
    let out = vec4<f32>(2.0, 2.0, 2.0, 1.0);
    return select(out, d.map_view_proj * vec4<f32>(p[i % 3u], 1.0), whole);
}

@fragment
fn fs_depth_mesh(@builtin(position) p: vec4<f32>) -> @location(0) vec4<f32> {
    return vec4<f32>(p.z, 0.0, 0.0, 1.0);
}
"#;

impl DepthMesh {
    pub(crate) fn new(gpu: &Gpu) -> Result<DepthMesh, RenderError> {
        let device = &gpu.device;
        gpu.checked("the rain map of the host's depth", || {
            let layout = device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
                label: Some("host depth mesh"),
                entries: &[
                    crate::gpu::uniform_entry(0),
                    wgpu::BindGroupLayoutEntry {
                        binding: 1,
                        visibility: wgpu::ShaderStages::VERTEX,
                        ty: wgpu::BindingType::Texture {
                            sample_type: wgpu::TextureSampleType::Depth,
                            view_dimension: wgpu::TextureViewDimension::D2,
                            multisampled: false,
                        },
                        count: None,
                    },
                ],
            });
            let module = crate::gpu::module(device, "host depth mesh", DEPTH_MESH_SHADER.into());
            let pipeline = crate::gpu::pipeline(
                device,
                crate::gpu::PipelineSpec {
                    label: "host depth mesh",
                    module: &module,
                    vs: "vs_depth_mesh",
                    fs: "fs_depth_mesh",
                    buffers: &[],
                    layouts: &[Some(&layout)],
                    targets: &[Some(FORMAT.into())],
                    depth: crate::gpu::depth_state(true, wgpu::CompareFunction::Less),
                },
            );
            let uniform = device.create_buffer(&wgpu::BufferDescriptor {
                label: Some("host depth mesh"),
                size: std::mem::size_of::<DepthMeshUniform>() as u64,
                usage: wgpu::BufferUsages::UNIFORM | wgpu::BufferUsages::COPY_DST,
                mapped_at_creation: false,
            });
            DepthMesh {
                pipeline,
                layout,
                uniform,
            }
        })
    }
}

impl RainMap {
    /// Encodes the map of frame `f` drawn from a host's depth (`depth`, of
    /// `size` pixels, seen through the frame's camera): what the effects'
    /// next steps collide with. The map's projection is written now.
    pub(crate) fn encode_from_depth(
        &self,
        gpu: &Gpu,
        enc: &mut wgpu::CommandEncoder,
        f: &FrameState,
        mesh: &DepthMesh,
        depth: &wgpu::TextureView,
        size: (u32, u32),
    ) {
        let place = Placement::of(f, self.kind);
        let (vp, u) = self.uniform_of(&place);
        let (w, h) = size;
        let rows = (DEPTH_MESH_COLUMNS * h).div_ceil(w.max(1)).max(1);
        let camera = f.camera.view_proj(w as f32 / h.max(1) as f32);
        let eye = f.camera.position;
        let m = DepthMeshUniform {
            map_view_proj: vp.to_cols_array_2d(),
            inv_view_proj: camera.inverse().to_cols_array_2d(),
            grid: [DEPTH_MESH_COLUMNS as f32, rows as f32, w as f32, h as f32],
            eye: [eye.x, eye.y, eye.z, 0.0],
        };
        gpu.queue
            .write_buffer(&mesh.uniform, 0, bytemuck::bytes_of(&m));
        gpu.queue
            .write_buffer(&self.uniform, 0, bytemuck::bytes_of(&u));
        let group = gpu.device.create_bind_group(&wgpu::BindGroupDescriptor {
            label: Some("host depth mesh"),
            layout: &mesh.layout,
            entries: &[
                wgpu::BindGroupEntry {
                    binding: 0,
                    resource: mesh.uniform.as_entire_binding(),
                },
                wgpu::BindGroupEntry {
                    binding: 1,
                    resource: wgpu::BindingResource::TextureView(depth),
                },
            ],
        });
        let mut pass = self.begin(enc, "rain map of the host's depth");
        pass.set_pipeline(&mesh.pipeline);
        pass.set_bind_group(0, &group, &[]);
        pass.draw(0..DEPTH_MESH_COLUMNS * rows * 6, 0..1);
        drop(pass);
        self.draws
            .fetch_add(1, std::sync::atomic::Ordering::Relaxed);
        // the scene's own drawing (none in a host) would start again
        *self.drawn.lock().unwrap_or_else(|e| e.into_inner()) = None;
    }
}
