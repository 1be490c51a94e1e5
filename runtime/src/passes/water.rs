//! Dynamic water: two wave-equation grids simulated on the GPU at a fixed
//! step, whose heights and slopes material graphs sample through the
//! `water.ripples` and `water.waves` nodes (group 0, bindings 2 to 5 of the
//! frame: see `rainforge_codegen::helpers`, `rf_water`).
//!
//! - [`RIPPLES`]: a tiling grid struck by the rain's drops: per step as many
//!   impacts as the weather's drop flux over the tile's area gives (a seeded
//!   sequence per absolute step), each at a seeded point with the push of a
//!   drop whose diameter is drawn from Marshall-Palmer's flux distribution
//!   (the push grows with the square root of the drop's kinetic energy);
//! - [`WAVES`]: a walled grid over the road in front of the camera, pushed
//!   along every wheel's path since the last step (so the wake is
//!   continuous), more with speed and water depth, and held to zero where
//!   the material has no standing water (its water depth, evaluated on the
//!   CPU over the grid).
//!
//! Time: steps lie on the grid t = K / step_hz of absolute step numbers K;
//! the first frame (and a frame earlier than the last one, or more than
//! [`super::effects::MAX_GAP_S`] after it) starts the water again
//! [`PREWARM_S`] before it. The state at a time is therefore the same at any
//! frame rate.

use super::{FrameContext, Pass, Resource};
use crate::gpu::{Gpu, RenderError};
use crate::scene::traffic::CarSpec;
use rainforge_presets::water::{Grid, WaterSim};
use std::sync::Mutex;

/// The name of the rain-ripple simulation.
pub const RIPPLES: &str = "ripples";
/// The name of the puddle-wave simulation.
pub const WAVES: &str = "puddle_waves";
/// Seconds of water simulated before the first frame.
pub const PREWARM_S: f64 = 1.0;
/// Most impacts of one step (a cloudburst on a 2 x 2 m tile has ~1,300 at
/// 60 steps a second).
pub const MAX_IMPACTS_PER_STEP: usize = 4096;
/// Most wheels that push waves.
pub const MAX_WHEELS: usize = 64;
const STEPS_PER_SUBMIT: usize = 64;
/// Bytes of one step uniform (`Step` of water.wgsl), and between two in the
/// ring (a multiple of the dynamic-offset alignment).
const STEP_BYTES: usize = 64 + 2 * MAX_WHEELS * 16;
const SLOT: u64 = 2304;
/// Samples along each side of the waves' water mask (the material's water
/// depth, evaluated on the CPU).
const MASK_SAMPLES: usize = 64;
/// Depth of the crater a 2 mm drop pushes, mm (strength 1): about its
/// diameter.
const DROP_PUSH_MM: f32 = 2.5;
/// Share of the water under a tyre it pushes down per step at 10 m/s (up to
/// twice that at 20 m/s and above).
const WHEEL_PUSH: f32 = 0.6;

const SHADER: &str = include_str!("water.wgsl");
/// Bytes of the impacts' counters after the cells' pushes (all struck,
/// those of drawn drops, 2 spare).
const COUNTER_BYTES: u64 = 16;
/// The plan of a step that landings do not strike.
const NOT_PLANNED: [i32; 3] = [-1, 0, 0];

/// A simulation's figures at the last frame.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct SimStats {
    /// Impacts (drops; wheels in water) per second over the frame's steps.
    pub impacts_per_s: f32,
    /// Of the ripples' drops, those an effect drew that landed on the tile,
    /// per second.
    pub landings_per_s: f32,
    /// Cells along x and z.
    pub grid: [u32; 2],
    /// Steps since the simulation started.
    pub steps: u64,
}

struct GridSim {
    name: &'static str,
    grid: Grid,
    periodic: bool,
    /// The heights before and now: step s (counted from the simulation's
    /// first) reads `state[s % 2]` and overwrites `state[(s + 1) % 2]`,
    /// which held the heights before, with the next ones.
    state: [wgpu::Buffer; 2],
    impulse: wgpu::Buffer,
    impacts: wgpu::Buffer,
    mask: wgpu::Buffer,
    uniforms: wgpu::Buffer,
    /// `groups[j]` reads `state[j]` and writes `state[1 - j]`.
    groups: [wgpu::BindGroup; 2],
    _texture: wgpu::Texture,
    view: wgpu::TextureView,
}

#[derive(Default)]
struct SimState {
    started: bool,
    /// Absolute step number of the first step.
    epoch: i64,
    steps: u64,
    last_time: f64,
    origin: [f32; 2],
    used: [bool; 2],
    mask_key: Option<(u64, [u32; 5])>,
    /// The waves' mask on the CPU (water depth 0..1 per cell).
    depth: Vec<f32>,
    stats: [SimStats; 2],
    /// The steps of the last frame the ripples ran, until the impacts it
    /// struck are read back.
    unread: Option<u64>,
}

impl SimState {
    /// Whether a frame at time `t` starts the simulations again.
    fn restarts(&self, t: f64, origin: [f32; 2], used: [bool; 2]) -> bool {
        !self.started
            || t < self.last_time - 1e-9
            || t - self.last_time > super::effects::MAX_GAP_S
            || self.origin != origin
            || self.used != used
    }
}

/// The absolute step before the first of simulations that start again at
/// `t`.
fn restart_epoch(t: f64, hz: f64) -> i64 {
    ((t - PREWARM_S) * hz).floor() as i64
}

/// The water simulations of a frame, as one pass (it runs before the
/// G-buffer, which samples its maps).
pub struct WaterPass {
    settings: WaterSim,
    seed: u64,
    ripples: GridSim,
    waves: GridSim,
    impacts: wgpu::ComputePipeline,
    /// Strikes a step's landings of drawn drops.
    land: wgpu::ComputePipeline,
    step: wgpu::ComputePipeline,
    pack: wgpu::ComputePipeline,
    landings: crate::resources::landings::Landings,
    plan: crate::resources::landings::Plan,
    /// The uniform materials read (binding 2 of the frame group).
    frame: wgpu::Buffer,
    sampler: wgpu::Sampler,
    cars: Vec<CarSpec>,
    sim: Mutex<SimState>,
}

/// Bytes of the water frame uniform (`RfWaterFrame`).
pub const FRAME_BYTES: u64 = 32;

/// The frame-group layout entries of the water (bindings 2 to 5).
pub(crate) fn frame_entries() -> [wgpu::BindGroupLayoutEntry; 4] {
    let fragment = wgpu::ShaderStages::FRAGMENT;
    let map = |binding| wgpu::BindGroupLayoutEntry {
        binding,
        visibility: fragment,
        ty: wgpu::BindingType::Texture {
            sample_type: wgpu::TextureSampleType::Float { filterable: true },
            view_dimension: wgpu::TextureViewDimension::D2,
            multisampled: false,
        },
        count: None,
    };
    [
        crate::gpu::uniform_entry(2),
        map(3),
        map(4),
        wgpu::BindGroupLayoutEntry {
            binding: 5,
            visibility: fragment,
            ty: wgpu::BindingType::Sampler(wgpu::SamplerBindingType::Filtering),
            count: None,
        },
    ]
}

fn storage_entry(binding: u32, read_only: bool) -> wgpu::BindGroupLayoutEntry {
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

/// SplitMix64 of a word.
fn mix64(mut z: u64) -> u64 {
    z = z.wrapping_add(0x9e37_79b9_7f4a_7c15);
    z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
    z ^ (z >> 31)
}

/// A uniform number in [0, 1) for (seed, step, index, salt).
fn unit(seed: u64, step: i64, index: u64, salt: u64) -> f64 {
    let h = mix64(seed ^ mix64(step as u64 ^ mix64(index.wrapping_mul(4) + salt)));
    (h >> 11) as f64 / (1u64 << 53) as f64
}

/// A drop's kinetic energy at its terminal speed, up to a constant: d^3 v^2
/// (mm, m/s).
fn drop_energy(d: f32) -> f32 {
    let v = rainforge_graph::rain::terminal_velocity(d);
    d * d * d * v * v
}

/// The drops striking the ripple tile at absolute step `k`: how many (the
/// flux over the tile's area in one step, its fraction drawn), and per drop
/// (cell x, cell y, push mm, radius in cells).
pub fn ripple_impacts(
    grid: &Grid,
    step_hz: u32,
    seed: u64,
    k: i64,
    flux_m2_s: f32,
    rain_rate: f32,
) -> Vec<[f32; 4]> {
    if !(flux_m2_s > 0.0 && rain_rate > 0.0) {
        return Vec::new();
    }
    let expected = flux_m2_s as f64 * (grid.size_m as f64).powi(2) / step_hz.max(1) as f64;
    let count =
        ((expected + unit(seed, k, u64::MAX / 8, 0)).floor() as usize).min(MAX_IMPACTS_PER_STEP);
    let n = grid.grid as f64;
    let cell_mm = grid.cell_m() * 1000.0;
    // kinetic energy of a 2 mm drop: the push of `DROP_PUSH_MM`
    let energy = drop_energy;
    let reference = energy(2.0);
    (0..count as u64)
        .map(|i| {
            let d = rainforge_graph::rain::drop_diameter(
                unit(seed, k, i, 3) as f32,
                rain_rate,
                0.0,
                6.0,
                true,
            );
            let push = grid.strength * DROP_PUSH_MM * (energy(d) / reference).sqrt();
            [
                (unit(seed, k, i, 1) * n) as f32,
                (unit(seed, k, i, 2) * n) as f32,
                push,
                (3.0 * d / cell_mm).max(1.6),
            ]
        })
        .collect()
}

/// Where the waves' grid lies for a camera: its corner (x, z), on whole
/// metres (a camera that moves a little, as the editor's orbit does, keeps
/// the section and its waves). The section starts about a metre ahead of
/// the camera, centred on its line of sight; a camera looking straight down
/// gets the section centred under it.
pub fn waves_origin(camera: &crate::scene::Camera, side: f32) -> [f32; 2] {
    let centre = camera.ground_ahead(1.0 + side / 2.0);
    [
        (centre.x - side / 2.0).round(),
        (centre.y - side / 2.0).round(),
    ]
}

impl GridSim {
    fn new(
        device: &wgpu::Device,
        layout: &wgpu::BindGroupLayout,
        name: &'static str,
        grid: Grid,
        periodic: bool,
        impact_slots: usize,
        landings: (&wgpu::Buffer, &wgpu::Buffer),
    ) -> GridSim {
        let n = grid.grid as u64;
        let storage = |label: &str, size: u64| {
            device.create_buffer(&wgpu::BufferDescriptor {
                label: Some(label),
                size: size.max(16),
                usage: wgpu::BufferUsages::STORAGE
                    | wgpu::BufferUsages::COPY_DST
                    | wgpu::BufferUsages::COPY_SRC,
                mapped_at_creation: false,
            })
        };
        let state = [
            storage("water state a", n * n * 4),
            storage("water state b", n * n * 4),
        ];
        // the cells' pushes, then the counters of impacts struck
        let impulse = storage("water impulses", n * n * 4 + COUNTER_BYTES);
        let impacts = storage("water impacts", impact_slots as u64 * 16);
        let mask = storage("water mask", n * n * 4);
        let uniforms = device.create_buffer(&wgpu::BufferDescriptor {
            label: Some("water steps"),
            size: SLOT * (STEPS_PER_SUBMIT as u64 + 1),
            usage: wgpu::BufferUsages::UNIFORM | wgpu::BufferUsages::COPY_DST,
            mapped_at_creation: false,
        });
        let texture = device.create_texture(&wgpu::TextureDescriptor {
            label: Some(name),
            size: wgpu::Extent3d {
                width: grid.grid,
                height: grid.grid,
                depth_or_array_layers: 1,
            },
            mip_level_count: 1,
            sample_count: 1,
            dimension: wgpu::TextureDimension::D2,
            format: wgpu::TextureFormat::Rgba16Float,
            usage: wgpu::TextureUsages::STORAGE_BINDING | wgpu::TextureUsages::TEXTURE_BINDING,
            view_formats: &[],
        });
        let view = texture.create_view(&Default::default());
        let group = |j: usize| {
            device.create_bind_group(&wgpu::BindGroupDescriptor {
                label: Some(name),
                layout,
                entries: &[
                    wgpu::BindGroupEntry {
                        binding: 0,
                        resource: wgpu::BindingResource::Buffer(wgpu::BufferBinding {
                            buffer: &uniforms,
                            offset: 0,
                            size: wgpu::BufferSize::new(STEP_BYTES as u64),
                        }),
                    },
                    wgpu::BindGroupEntry {
                        binding: 1,
                        resource: state[j].as_entire_binding(),
                    },
                    wgpu::BindGroupEntry {
                        binding: 2,
                        resource: state[1 - j].as_entire_binding(),
                    },
                    wgpu::BindGroupEntry {
                        binding: 3,
                        resource: impulse.as_entire_binding(),
                    },
                    wgpu::BindGroupEntry {
                        binding: 4,
                        resource: impacts.as_entire_binding(),
                    },
                    wgpu::BindGroupEntry {
                        binding: 5,
                        resource: mask.as_entire_binding(),
                    },
                    wgpu::BindGroupEntry {
                        binding: 6,
                        resource: wgpu::BindingResource::TextureView(&view),
                    },
                    wgpu::BindGroupEntry {
                        binding: 7,
                        resource: landings.0.as_entire_binding(),
                    },
                    wgpu::BindGroupEntry {
                        binding: 8,
                        resource: landings.1.as_entire_binding(),
                    },
                ],
            })
        };
        let groups = [group(0), group(1)];
        GridSim {
            name,
            grid,
            periodic,
            state,
            impulse,
            impacts,
            mask,
            uniforms,
            groups,
            _texture: texture,
            view,
        }
    }

    fn cells(&self) -> u32 {
        self.grid.grid
    }

    /// One step uniform.
    fn step_bytes(
        &self,
        step_hz: u32,
        origin: [f32; 2],
        impacts: (u32, u32),
        plan: [i32; 3],
        wheels: &[[f32; 8]],
    ) -> Vec<u8> {
        let mut b = Vec::with_capacity(SLOT as usize);
        let wheels = &wheels[..wheels.len().min(MAX_WHEELS)];
        for w in [self.cells(), impacts.0, impacts.1, wheels.len() as u32] {
            b.extend_from_slice(&w.to_le_bytes());
        }
        let periodic = if self.periodic { 1.0f32 } else { 0.0 };
        for f in [
            self.grid.courant(step_hz),
            self.grid.damping,
            self.grid.cell_m(),
            periodic,
            origin[0],
            origin[1],
            0.0,
            0.0,
        ] {
            b.extend_from_slice(&f.to_le_bytes());
        }
        for w in [plan[0], plan[1], plan[2], 0] {
            b.extend_from_slice(&w.to_le_bytes());
        }
        for w in wheels {
            for f in w {
                b.extend_from_slice(&f.to_le_bytes());
            }
        }
        b.resize(SLOT as usize, 0);
        b
    }

    fn encode_step(
        &self,
        enc: &mut wgpu::CommandEncoder,
        pass: &WaterPass,
        parity: usize,
        slot: usize,
        impacts: u32,
        planned: Option<usize>,
    ) {
        let mut c = enc.begin_compute_pass(&wgpu::ComputePassDescriptor {
            label: Some(self.name),
            timestamp_writes: None,
        });
        let offset = (slot as u64 * SLOT) as u32;
        c.set_bind_group(0, &self.groups[parity], &[offset]);
        if impacts > 0 {
            c.set_pipeline(&pass.impacts);
            c.dispatch_workgroups(impacts.div_ceil(64), 1, 1);
        }
        if let Some(j) = planned {
            c.set_pipeline(&pass.land);
            c.dispatch_workgroups_indirect(&pass.plan.args, j as u64 * 16);
        }
        c.set_pipeline(&pass.step);
        let g = self.cells().div_ceil(8);
        c.dispatch_workgroups(g, g, 1);
    }

    fn encode_pack(&self, enc: &mut wgpu::CommandEncoder, pass: &WaterPass, parity: usize) {
        let mut c = enc.begin_compute_pass(&wgpu::ComputePassDescriptor {
            label: Some("water maps"),
            timestamp_writes: None,
        });
        let offset = (STEPS_PER_SUBMIT as u64 * SLOT) as u32;
        c.set_bind_group(0, &self.groups[parity], &[offset]);
        c.set_pipeline(&pass.pack);
        let g = self.cells().div_ceil(8);
        c.dispatch_workgroups(g, g, 1);
    }

    fn clear(&self, enc: &mut wgpu::CommandEncoder) {
        for b in [&self.state[0], &self.state[1], &self.impulse] {
            enc.clear_buffer(b, 0, None);
        }
    }
}

impl WaterPass {
    /// Builds the simulations of `settings` (checked: see
    /// [`WaterSim::check`]; settings that do not check are refused here too).
    pub fn new(
        gpu: &Gpu,
        settings: &WaterSim,
        seed: u64,
        cars: &[CarSpec],
        landings: &crate::resources::landings::Landings,
    ) -> Result<WaterPass, RenderError> {
        if let Some(problem) = settings.check().into_iter().next() {
            return Err(RenderError::Material(problem));
        }
        let device = &gpu.device;
        gpu.checked("the water simulations", || {
            let layout = device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
                label: Some("water"),
                entries: &[
                    wgpu::BindGroupLayoutEntry {
                        binding: 0,
                        visibility: wgpu::ShaderStages::COMPUTE,
                        ty: wgpu::BindingType::Buffer {
                            ty: wgpu::BufferBindingType::Uniform,
                            has_dynamic_offset: true,
                            min_binding_size: wgpu::BufferSize::new(STEP_BYTES as u64),
                        },
                        count: None,
                    },
                    storage_entry(1, true),
                    storage_entry(2, false),
                    storage_entry(3, false),
                    storage_entry(4, true),
                    storage_entry(5, true),
                    wgpu::BindGroupLayoutEntry {
                        binding: 6,
                        visibility: wgpu::ShaderStages::COMPUTE,
                        ty: wgpu::BindingType::StorageTexture {
                            access: wgpu::StorageTextureAccess::WriteOnly,
                            format: wgpu::TextureFormat::Rgba16Float,
                            view_dimension: wgpu::TextureViewDimension::D2,
                        },
                        count: None,
                    },
                    storage_entry(7, true),
                    storage_entry(8, true),
                ],
            });
            let pipeline_layout = device.create_pipeline_layout(&wgpu::PipelineLayoutDescriptor {
                label: Some("water"),
                bind_group_layouts: &[Some(&layout)],
                immediate_size: 0,
            });
            let module = crate::gpu::module(
                device,
                "water",
                format!("{}{SHADER}", crate::resources::landings::STRUCTS),
            );
            let plan = landings.plan(device);
            let compute = |entry: &str| {
                device.create_compute_pipeline(&wgpu::ComputePipelineDescriptor {
                    label: Some("water"),
                    layout: Some(&pipeline_layout),
                    module: &module,
                    entry_point: Some(entry),
                    compilation_options: Default::default(),
                    cache: None,
                })
            };
            let ripples = GridSim::new(
                device,
                &layout,
                RIPPLES,
                settings.ripples,
                true,
                STEPS_PER_SUBMIT * MAX_IMPACTS_PER_STEP,
                (&landings.list, &plan.plan),
            );
            let waves = GridSim::new(
                device,
                &layout,
                WAVES,
                settings.waves,
                false,
                1,
                (&landings.list, &plan.plan),
            );
            let frame = device.create_buffer(&wgpu::BufferDescriptor {
                label: Some("water frame"),
                size: FRAME_BYTES,
                usage: wgpu::BufferUsages::UNIFORM | wgpu::BufferUsages::COPY_DST,
                mapped_at_creation: false,
            });
            let sampler = device.create_sampler(&wgpu::SamplerDescriptor {
                label: Some("water"),
                address_mode_u: wgpu::AddressMode::Repeat,
                address_mode_v: wgpu::AddressMode::Repeat,
                mag_filter: wgpu::FilterMode::Linear,
                min_filter: wgpu::FilterMode::Linear,
                ..Default::default()
            });
            // the ripples stand in water everywhere (materials mask them)
            let n = settings.ripples.grid as usize;
            gpu.queue
                .write_buffer(&ripples.mask, 0, bytemuck::cast_slice(&vec![1.0f32; n * n]));
            for g in [&ripples, &waves] {
                let constants =
                    g.step_bytes(settings.step_hz, [0.0, 0.0], (0, 0), NOT_PLANNED, &[]);
                gpu.queue
                    .write_buffer(&g.uniforms, STEPS_PER_SUBMIT as u64 * SLOT, &constants);
            }
            WaterPass {
                settings: *settings,
                seed,
                ripples,
                waves,
                impacts: compute("cs_impacts"),
                land: compute("cs_land_impacts"),
                step: compute("cs_step"),
                landings: landings.clone(),
                plan,
                pack: compute("cs_pack"),
                frame,
                sampler,
                cars: cars.to_vec(),
                sim: Mutex::new(SimState::default()),
            }
        })
    }

    pub fn settings(&self) -> &WaterSim {
        &self.settings
    }

    /// The frame-group entries of the water (bindings 2 to 5).
    pub(crate) fn frame_bindings(&self) -> [wgpu::BindGroupEntry<'_>; 4] {
        [
            wgpu::BindGroupEntry {
                binding: 2,
                resource: self.frame.as_entire_binding(),
            },
            wgpu::BindGroupEntry {
                binding: 3,
                resource: wgpu::BindingResource::TextureView(&self.ripples.view),
            },
            wgpu::BindGroupEntry {
                binding: 4,
                resource: wgpu::BindingResource::TextureView(&self.waves.view),
            },
            wgpu::BindGroupEntry {
                binding: 5,
                resource: wgpu::BindingResource::Sampler(&self.sampler),
            },
        ]
    }

    /// Whether the simulations run in this frame.
    fn running(&self, f: &crate::frame::FrameState) -> bool {
        self.settings.simulation && f.simulation
    }

    /// What an effect's drops landing this frame strike: the square of the
    /// ripple tile ahead of the camera and the push of a drop; `None` where
    /// the ripples do not run (off, or the material does not sample them).
    pub(crate) fn landing_feed(
        &self,
        f: &crate::frame::FrameState,
        material: &crate::material::MaterialPass,
    ) -> Option<crate::resources::landings::LandingFeed> {
        if !(self.running(f) && material.samples_water[0]) {
            return None;
        }
        let g = &self.settings.ripples;
        let corner = crate::resources::landings::ripple_window(&f.camera, g.size_m);
        // the first step the frame will run: landings before it strike none
        let origin = waves_origin(&f.camera, self.settings.waves.size_m);
        let used = material.samples_water;
        let (t, hz) = (f.time as f64, self.settings.step_hz as f64);
        let first_step = match self.sim.lock() {
            Ok(sim) if !sim.restarts(t, origin, used) => sim.epoch + sim.steps as i64 + 1,
            _ => restart_epoch(t, hz) + 1,
        };
        Some(crate::resources::landings::LandingFeed {
            first_step,
            window: [corner[0], corner[1], g.size_m, g.grid as f32],
            drop: [
                g.strength * DROP_PUSH_MM,
                drop_energy(2.0),
                g.cell_m() * 1000.0,
                crate::resources::landings::ROAD_HEIGHT_M,
            ],
            step_hz: self.settings.step_hz,
        })
    }

    /// The waves' water mask over the grid at `origin`: the material's water
    /// depth (0..1) at [`MASK_SAMPLES`]² points, bilinear between them.
    fn depth_grid(
        &self,
        probe: Option<&crate::material::WaterProbe>,
        f: &crate::frame::FrameState,
        origin: [f32; 2],
    ) -> Vec<f32> {
        let n = self.waves.cells() as usize;
        let Some(probe) = probe else {
            return vec![0.0; n * n];
        };
        let m = MASK_SAMPLES;
        let side = self.settings.waves.size_m;
        let at = |i: usize, j: usize| {
            let x = origin[0] + (i as f32 + 0.5) / m as f32 * side;
            let z = origin[1] + (j as f32 + 0.5) / m as f32 * side;
            probe.depth(&f.surface_at(glam::Vec3::new(x, 0.0, z)))
        };
        let coarse: Vec<f32> = (0..m * m).map(|k| at(k % m, k / m)).collect();
        let sample = |u: f32, v: f32| {
            let x = (u * m as f32 - 0.5).clamp(0.0, (m - 1) as f32);
            let y = (v * m as f32 - 0.5).clamp(0.0, (m - 1) as f32);
            let (x0, y0) = (x.floor() as usize, y.floor() as usize);
            let (x1, y1) = ((x0 + 1).min(m - 1), (y0 + 1).min(m - 1));
            let (tx, ty) = (x - x0 as f32, y - y0 as f32);
            let c = |i: usize, j: usize| coarse[j * m + i];
            let top = c(x0, y0) + (c(x1, y0) - c(x0, y0)) * tx;
            let bottom = c(x0, y1) + (c(x1, y1) - c(x0, y1)) * tx;
            top + (bottom - top) * ty
        };
        (0..n * n)
            .map(|k| {
                let (i, j) = (k % n, k / n);
                sample((i as f32 + 0.5) / n as f32, (j as f32 + 0.5) / n as f32)
            })
            .collect()
    }

    /// The wheels pushing the waves during absolute step `k`: each one's path
    /// since the step before, tyre half-width and push.
    fn wheels_at(
        &self,
        f: &crate::frame::FrameState,
        k: i64,
        origin: [f32; 2],
        depth: &[f32],
    ) -> Vec<[f32; 8]> {
        let g = &self.settings.waves;
        let dt = 1.0 / self.settings.step_hz as f64;
        let (t0, t1) = (((k - 1) as f64 * dt) as f32, (k as f64 * dt) as f32);
        let n = g.grid as i64;
        let mut out = Vec::new();
        for c in &self.cars {
            let c = c.with_speed(f.car_speed_kmh);
            let (before, now) = (c.at(t0, f.water_film_mm), c.at(t1, f.water_film_mm));
            for (a, b) in before.wheels.iter().zip(&now.wheels) {
                let cell = |v: f32, o: f32| ((v - o) / g.cell_m()).floor() as i64;
                let (x, y) = (cell(b.contact.x, origin[0]), cell(b.contact.z, origin[1]));
                if x < 0 || y < 0 || x >= n || y >= n {
                    continue;
                }
                let puddle = depth[(y * n + x) as usize];
                let water_mm = puddle * f.puddle_depth_mm + f.water_film_mm;
                let speed = b.velocity.length();
                let push = g.strength * WHEEL_PUSH * water_mm * (speed / 10.0).min(2.0);
                if puddle <= 0.0 || push <= 0.0 {
                    continue;
                }
                out.push([
                    a.contact.x,
                    a.contact.z,
                    b.contact.x,
                    b.contact.z,
                    0.12,
                    push,
                    0.0,
                    0.0,
                ]);
            }
        }
        out.truncate(MAX_WHEELS);
        out
    }

    /// Runs the steps up to the frame's time and packs the maps.
    fn run(&self, gpu: &Gpu, ctx: &FrameContext) -> Result<(), RenderError> {
        let f = ctx.state;
        let on = self.running(f);
        // only the grids the material samples
        let used = ctx.material.samples_water.map(|u| u && on);
        let origin = waves_origin(&f.camera, self.settings.waves.size_m);
        let flag = |b: bool| if b { 1.0 } else { 0.0 };
        let frame = [
            self.settings.ripples.size_m,
            flag(used[0]),
            0.0,
            0.0,
            origin[0],
            origin[1],
            self.settings.waves.size_m,
            flag(used[1]),
        ];
        gpu.queue
            .write_buffer(&self.frame, 0, bytemuck::cast_slice(&frame));
        if !used.contains(&true) {
            return Ok(());
        }
        let mut sim = self.sim.lock().map_err(|_| RenderError::Gpu {
            what: "the water simulations",
            message: "a previous frame failed while simulating them".into(),
        })?;
        let hz = self.settings.step_hz as f64;
        let t = f.time as f64;
        let mut enc = gpu
            .device
            .create_command_encoder(&wgpu::CommandEncoderDescriptor {
                label: Some("water steps"),
            });
        let restart = sim.restarts(t, origin, used);
        if restart {
            sim.started = true;
            sim.epoch = restart_epoch(t, hz);
            sim.steps = 0;
            sim.origin = origin;
            sim.used = used;
            sim.mask_key = None;
            sim.stats = Default::default();
            self.ripples.clear(&mut enc);
            self.waves.clear(&mut enc);
            self.landings.encode_restart(&mut enc);
        }
        sim.last_time = t;
        // the waves' mask, where the material or its water changed: the
        // material's water depth under the weather in steps of 1/200, so
        // the mask of a frame depends on its weather alone, not on the
        // frames before it
        let q = |x: f32| (x.max(0.0) * 200.0).round() as u32;
        let key = (
            ctx.material_generation,
            [
                q(f.water_level),
                q(f.wetness),
                q(f.rain_rate),
                origin[0].to_bits(),
                origin[1].to_bits(),
            ],
        );
        if used[1] && sim.mask_key != Some(key) {
            let [level, wetness, rain, _, _] = key.1.map(|v| v as f32 / 200.0);
            let weather = crate::frame::FrameState {
                water_level: level,
                wetness,
                rain_rate: rain,
                ..*f
            };
            sim.depth = self.depth_grid(ctx.water, &weather, origin);
            let mask: Vec<f32> = sim
                .depth
                .iter()
                .map(|d| (d * 25.0).clamp(0.0, 1.0))
                .collect();
            gpu.queue
                .write_buffer(&self.waves.mask, 0, bytemuck::cast_slice(&mask));
            sim.mask_key = Some(key);
        }
        // f32 frame times: a time on the step grid may come a rounding
        // error short of it
        let slack = 1e-6 + 2.0 * t.abs() * f32::EPSILON as f64 * hz;
        let target = ((t * hz + slack).floor() as i64 - sim.epoch).max(0) as u64;
        let first = sim.steps;
        let first_k = sim.epoch + first as i64 + 1;
        // the seeded drops of every step of the frame, and the plan of the
        // drawn drops' landings that stand in for some of them
        let seeded: Vec<Vec<[f32; 4]>> = if used[0] {
            (first..target.max(first))
                .map(|s| {
                    ripple_impacts(
                        &self.settings.ripples,
                        self.settings.step_hz,
                        self.seed,
                        sim.epoch + s as i64 + 1,
                        f.drop_flux_m2_s,
                        f.rain_rate,
                    )
                })
                .collect()
        } else {
            Vec::new()
        };
        let planned = seeded
            .len()
            .min(crate::resources::landings::MAX_PLANNED_STEPS);
        if used[0] && !seeded.is_empty() {
            // the frame's counts of impacts struck
            let n = self.ripples.cells() as u64;
            enc.clear_buffer(&self.ripples.impulse, n * n * 4, Some(COUNTER_BYTES));
            let counts: Vec<u32> = seeded.iter().map(|h| h.len() as u32).collect();
            self.landings
                .encode_plan(gpu, &mut enc, &self.plan, first_k, &counts);
        }
        let (mut drops, mut wheels_in_water) = (0usize, 0usize);
        let mut batch_uniforms = [Vec::new(), Vec::new()];
        let mut impacts: Vec<[f32; 4]> = Vec::new();
        let mut pending = 0usize;
        while sim.steps < target {
            let k = sim.epoch + sim.steps as i64 + 1;
            let parity = (sim.steps % 2) as usize;
            let j = (sim.steps - first) as usize;
            let empty = Vec::new();
            let hits = seeded.get(j).unwrap_or(&empty);
            let plan_of_step = (j < planned).then_some(j);
            let plan = match plan_of_step {
                Some(j) => [j as i32, first_k as i32, planned as i32],
                None => NOT_PLANNED,
            };
            let first_hit = impacts.len() as u32;
            drops += hits.len();
            impacts.extend_from_slice(hits);
            batch_uniforms[0].extend(self.ripples.step_bytes(
                self.settings.step_hz,
                [0.0, 0.0],
                (hits.len() as u32, first_hit),
                plan,
                &[],
            ));
            let wheels = if used[1] {
                self.wheels_at(f, k, origin, &sim.depth)
            } else {
                Vec::new()
            };
            wheels_in_water += wheels.len();
            batch_uniforms[1].extend(self.waves.step_bytes(
                self.settings.step_hz,
                origin,
                (0, 0),
                NOT_PLANNED,
                &wheels,
            ));
            if used[0] {
                self.ripples.encode_step(
                    &mut enc,
                    self,
                    parity,
                    pending,
                    hits.len() as u32,
                    plan_of_step,
                );
            }
            if used[1] {
                self.waves
                    .encode_step(&mut enc, self, parity, pending, 0, None);
            }
            sim.steps += 1;
            pending += 1;
            if pending == STEPS_PER_SUBMIT || sim.steps == target {
                gpu.queue
                    .write_buffer(&self.ripples.uniforms, 0, &batch_uniforms[0]);
                gpu.queue
                    .write_buffer(&self.waves.uniforms, 0, &batch_uniforms[1]);
                if !impacts.is_empty() {
                    gpu.queue.write_buffer(
                        &self.ripples.impacts,
                        0,
                        bytemuck::cast_slice(&impacts),
                    );
                }
                let batch = std::mem::replace(
                    &mut enc,
                    gpu.device.create_command_encoder(&Default::default()),
                );
                gpu.queue.submit([batch.finish()]);
                if sim.steps < target {
                    // the rings are rewritten for the next batch
                    gpu.wait("simulating the water")?;
                }
                pending = 0;
                impacts.clear();
                batch_uniforms = [Vec::new(), Vec::new()];
            }
        }
        // the frame's landings are taken (those of a frame the water
        // does not step are dropped)
        self.landings.encode_start(&mut enc);
        let parity = (sim.steps % 2) as usize;
        if used[0] {
            self.ripples.encode_pack(&mut enc, self, parity);
        }
        if used[1] {
            self.waves.encode_pack(&mut enc, self, parity);
        }
        gpu.queue.submit([enc.finish()]);
        let ran = sim.steps - first;
        let steps = sim.steps;
        if used[0] && ran > 0 {
            sim.unread = Some(ran);
        }
        for (i, (g, count)) in [(&self.ripples, drops), (&self.waves, wheels_in_water)]
            .into_iter()
            .enumerate()
        {
            let s = &mut sim.stats[i];
            if ran > 0 {
                s.impacts_per_s = (count as f64 * hz / ran as f64) as f32;
            }
            s.grid = [g.cells(), g.cells()];
            s.steps = steps;
        }
        Ok(())
    }

    /// Each simulation's figures at the last frame, by name (the ripples'
    /// drops with the landings of drawn drops, read back).
    pub fn stats(&self, gpu: &Gpu) -> Result<Vec<(&'static str, SimStats)>, RenderError> {
        let mut sim = self.sim.lock().map_err(|_| RenderError::Gpu {
            what: "the water simulations",
            message: "a previous frame failed while simulating them".into(),
        })?;
        if let Some(ran) = sim.unread.take() {
            let n = self.ripples.cells() as u64;
            let bytes = crate::gpu::read_buffer_at(gpu, &self.ripples.impulse, n * n * 4, 8)?;
            let counts: &[u32] = bytemuck::cast_slice(&bytes);
            let per_s = |c: u32| (c as f64 * self.settings.step_hz as f64 / ran as f64) as f32;
            let r = &mut sim.stats[0];
            r.impacts_per_s = per_s(counts[0]);
            r.landings_per_s = per_s(counts[1]);
        }
        let s = sim.stats;
        let grid = |g: &GridSim| [g.cells(), g.cells()];
        Ok(vec![
            (
                RIPPLES,
                SimStats {
                    grid: grid(&self.ripples),
                    ..s[0]
                },
            ),
            (
                WAVES,
                SimStats {
                    grid: grid(&self.waves),
                    ..s[1]
                },
            ),
        ])
    }

    /// The heights (mm) of simulation `name` at the last frame, row by row
    /// (rows along z), and its side in cells.
    pub fn heights(&self, gpu: &Gpu, name: &str) -> Result<(Vec<f32>, u32), RenderError> {
        let g = if name == RIPPLES {
            &self.ripples
        } else {
            &self.waves
        };
        let steps = self.sim.lock().map(|s| s.steps).unwrap_or(0);
        let n = g.cells() as u64;
        let bytes = crate::gpu::read_buffer(gpu, &g.state[(steps % 2) as usize], n * n * 4)?;
        Ok((bytemuck::cast_slice(&bytes).to_vec(), g.cells()))
    }

    /// The drawn drops' landings the ripples took at the last frame they
    /// ran, with the absolute step each struck.
    pub fn landings(
        &self,
        gpu: &Gpu,
    ) -> Result<Vec<crate::resources::landings::LandingRecord>, RenderError> {
        self.landings.records(gpu)
    }

    /// The absolute step of the heights [`Self::heights`] reads.
    pub fn last_step(&self) -> i64 {
        self.sim
            .lock()
            .map(|s| s.epoch + s.steps as i64)
            .unwrap_or(0)
    }

    /// Where the waves' grid lies (its corner, x and z) and its side, m.
    pub fn waves_section(&self, camera: &crate::scene::Camera) -> ([f32; 2], f32) {
        let side = self.settings.waves.size_m;
        (waves_origin(camera, side), side)
    }

    /// Times `n` steps of each grid alone (submitted together, waited for):
    /// the ripple step and the puddle step, in ms each.
    pub fn time_steps(&self, gpu: &Gpu, n: usize) -> Result<(f64, f64), RenderError> {
        let n = n.clamp(1, STEPS_PER_SUBMIT);
        let wait = || {
            gpu.device
                .poll(wgpu::PollType::wait_indefinitely())
                .map_err(|e| RenderError::Gpu {
                    what: "timing the water",
                    message: e.to_string(),
                })
        };
        let mut out = [0.0; 2];
        for (i, g) in [&self.ripples, &self.waves].into_iter().enumerate() {
            let bytes = g.step_bytes(self.settings.step_hz, [0.0, 0.0], (0, 0), NOT_PLANNED, &[]);
            let ring: Vec<u8> = (0..n).flat_map(|_| bytes.iter().copied()).collect();
            gpu.queue.write_buffer(&g.uniforms, 0, &ring);
            wait()?;
            let start = std::time::Instant::now();
            let mut enc = gpu.device.create_command_encoder(&Default::default());
            for s in 0..n {
                g.encode_step(&mut enc, self, s % 2, s, 0, None);
            }
            g.encode_pack(&mut enc, self, n % 2);
            gpu.queue.submit([enc.finish()]);
            wait()?;
            out[i] = start.elapsed().as_secs_f64() * 1000.0 / n as f64;
        }
        // the states were stepped outside the simulation's time: start again
        if let Ok(mut s) = self.sim.lock() {
            s.started = false;
        }
        Ok((out[0], out[1]))
    }
}

impl Pass for WaterPass {
    fn name(&self) -> &'static str {
        "water"
    }
    fn reads(&self) -> &'static [Resource] {
        &[]
    }
    fn writes(&self) -> &'static [Resource] {
        &[Resource::Water]
    }
    fn prepare(&self, gpu: &Gpu, ctx: &FrameContext) -> Result<(), RenderError> {
        self.run(gpu, ctx)
    }
    fn encode(&self, _ctx: &FrameContext, _enc: &mut wgpu::CommandEncoder) {}
    fn as_water(&self) -> Option<&WaterPass> {
        Some(self)
    }
}

/// Phase speed, m/s, of a wave of `wavelength_m` along a grid axis in the
/// discrete scheme: sin²(ω dt / 2) = c sin²(k h / 2) (the 5-point stencil's
/// dispersion), so short waves run slower than `speed_m_s`.
pub fn scheme_phase_speed(grid: &Grid, step_hz: u32, wavelength_m: f64) -> f64 {
    let dt = 1.0 / step_hz.max(1) as f64;
    let h = grid.cell_m() as f64;
    let k = std::f64::consts::TAU / wavelength_m;
    let s = (grid.courant(step_hz) as f64).sqrt() * (k * h / 2.0).sin();
    2.0 / dt * s.clamp(-1.0, 1.0).asin() / k
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The rings of the default tile (a drop's crater and rim span about
    /// 2.5 cm; rings widen to a few cm as they spread) run at the speed of
    /// capillary-gravity waves of their wavelength, within 10 %. (Longer
    /// waves, in the gravity range, run slower than on real water: 6 cm at
    /// about 0.25 m/s instead of 0.33.)
    #[test]
    fn ripples_spread_at_about_the_capillary_gravity_speed() {
        let g = Grid::RIPPLES;
        let ring = 2.0 * 1.6 * g.cell_m() as f64;
        for wavelength in [ring, 0.03, 0.035, 0.04] {
            let scheme = scheme_phase_speed(&g, 60, wavelength);
            let water = rainforge_presets::water::capillary_gravity_speed(wavelength);
            assert!(
                (scheme - water).abs() / water < 0.10,
                "{wavelength} m: {scheme} vs {water} m/s"
            );
        }
        // long waves run at the wave speed itself
        assert!((scheme_phase_speed(&g, 60, 1.0) - g.speed_m_s as f64).abs() < 1e-3);
    }

    #[test]
    fn impacts_follow_the_flux_and_the_seed() {
        let g = Grid::RIPPLES;
        let flux = 900.0;
        let total: usize = (0..600)
            .map(|k| ripple_impacts(&g, 60, 7, k, flux, 10.0).len())
            .sum();
        // 10 s of 900 drops per m² per s on 4 m²
        let expected = flux as f64 * 4.0 * 10.0;
        assert!(
            (total as f64 - expected).abs() / expected < 0.01,
            "{total} vs {expected}"
        );
        assert!(ripple_impacts(&g, 60, 7, 3, 0.0, 0.0).is_empty());
        assert_eq!(
            ripple_impacts(&g, 60, 7, 42, flux, 10.0),
            ripple_impacts(&g, 60, 7, 42, flux, 10.0)
        );
        assert_ne!(
            ripple_impacts(&g, 60, 7, 42, flux, 10.0),
            ripple_impacts(&g, 60, 8, 42, flux, 10.0)
        );
        // larger drops push harder
        let hits = ripple_impacts(&g, 60, 7, 5, flux, 10.0);
        for h in &hits {
            assert!(h[0] >= 0.0 && h[0] < 256.0 && h[1] >= 0.0 && h[1] < 256.0);
            assert!(h[2] >= 0.0 && h[2].is_finite());
        }
        assert!(hits.iter().any(|h| h[2] > 0.3));
    }
}
