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

mod grid;
mod impacts;
mod step;

mod parts;

use crate::gpu::storage_entry;
use grid::GridSim;
use impacts::drop_energy;
pub use impacts::{ripple_impacts, waves_origin};
use parts::*;
pub use parts::{MAX_IMPACTS_PER_STEP, MAX_WHEELS, PREWARM_S, RIPPLES, WAVES};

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

#[derive(Default)]
struct SimState {
    started: bool,
    /// Absolute step number of the first step.
    epoch: i64,
    steps: u64,
    last_time: f64,
    origin: [f32; 2],
    used: [bool; 2],
    mask_key: Option<(u64, [u32; 6])>,
    /// The waves' mask on the CPU (water depth 0..1 per cell).
    depth: Vec<f32>,
    stats: [SimStats; 2],
    /// The steps of the last frame the ripples ran, until the impacts it
    /// struck are read back.
    unread: Option<u64>,
    /// Whether each grid is still at rest since it started (both of its
    /// states all zero): a step that strikes it with nothing leaves it so,
    /// and is not run.
    at_rest: [bool; 2],
}

impl SimState {
    /// Whether a frame at time `t` starts the simulations again.
    fn restarts(&self, t: f64, origin: [f32; 2], used: [bool; 2], continuous: bool) -> bool {
        !self.started
            || t < self.last_time - 1e-9
            || (t - self.last_time > super::effects::MAX_GAP_S && !continuous)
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
    /// Draws the drops' impacts ([`WaterPass::restart`] sets it).
    seed: std::sync::atomic::AtomicU64,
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
    // and compute: the reference tracer's materials sample them too
    let fragment = wgpu::ShaderStages::FRAGMENT | wgpu::ShaderStages::COMPUTE;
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

impl WaterPass {
    /// The pipelines a grid's step and pack run.
    fn pipelines(&self) -> StepPipelines<'_> {
        StepPipelines {
            impacts: &self.impacts,
            land: &self.land,
            step: &self.step,
            pack: &self.pack,
            plan_args: &self.plan.args,
        }
    }

    /// Starts the simulations again at the next frame, their drops drawn
    /// from `seed`.
    pub(crate) fn restart(&self, seed: u64) {
        self.seed.store(seed, std::sync::atomic::Ordering::Relaxed);
        if let Ok(mut s) = self.sim.lock() {
            s.started = false;
        }
    }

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
                seed: std::sync::atomic::AtomicU64::new(seed),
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
            Ok(sim) if !sim.restarts(t, origin, used, f.continuous) => {
                let next = sim.epoch + sim.steps as i64 + 1;
                if f.continuous {
                    // a continuous frame runs only its last few steps
                    let last = (t * hz + 1e-6).floor() as i64;
                    next.max(last - crate::frame::CONTINUOUS_STEPS as i64 + 1)
                } else {
                    next
                }
            }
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
                g.encode_step(&mut enc, &self.pipelines(), s % 2, s, 0, None);
            }
            g.encode_pack(&mut enc, &self.pipelines(), n % 2);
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
        &[]
    }
    // the ripples take the drawn drops' landings; the maps are stepped
    // before the frame is drawn
    fn prepare_reads(&self) -> &'static [Resource] {
        &[Resource::Landings]
    }
    fn prepare_writes(&self) -> &'static [Resource] {
        &[Resource::Water]
    }
    fn prepare_name(&self) -> Option<&'static str> {
        Some("water steps")
    }
    fn prepare(&self, gpu: &Gpu, ctx: &FrameContext) -> Result<(), RenderError> {
        self.run(gpu, ctx)
    }
    fn encode(&self, _ctx: &FrameContext, _enc: &mut wgpu::CommandEncoder) {}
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
