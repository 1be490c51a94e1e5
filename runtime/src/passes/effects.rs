//! Effects: particle systems compiled from effect graphs (the effect
//! contract of `rainforge-codegen`), simulated on the GPU at a fixed step
//! and drawn over the lit scene.
//!
//! Each effect owns its particle ring, state, indirect arguments and the
//! pipelines of its module's entry points. Before a frame, [`EffectsPass`]
//! runs the steps between the last frame's time and this one's (a step is
//! spawn, initialize through an indirect dispatch, update); the frame then
//! scans the live counts, writes the live particles' draw items in slot
//! order and draws them with an indirect draw, blended into the HDR target
//! and the tone-mapped output, depth-tested against the scene.
//!
//! Time: an effect's steps lie on a grid from an epoch, the first frame's
//! time minus the prewarm. The state at a time is the same whatever frame
//! rate reached it. A frame earlier than the last one, or more than
//! [`MAX_GAP_S`] after it, starts the effect again (with its prewarm).

use super::{FrameContext, Pass, Resource};
use crate::frame::uniforms::LightingUniform;
use crate::gpu::{Gpu, RenderError};
use crate::scene::traffic::CarSpec;
use bytemuck::{Pod, Zeroable};
use rainforge_codegen::Interface;
use rainforge_codegen::effect_contract::{self as fx, EffectInterface};
use rainforge_graph::Value;
use std::collections::BTreeMap;
use std::sync::Mutex;

/// A frame later than this after the last one restarts the effects.
pub const MAX_GAP_S: f64 = 10.0;
/// Steps written to the step uniform ring per submission.
const STEPS_PER_SUBMIT: usize = 64;

/// An effect to run: its compiled module and parameter values.
#[derive(Debug, Clone)]
pub struct EffectModule {
    /// The name reports use (the effect graph's name).
    pub name: String,
    pub wgsl: String,
    pub interface: Interface,
    /// Values of exposed parameters (defaults for those not named).
    pub parameters: BTreeMap<String, Value>,
}

/// What an effect reports after a frame.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct EffectStats {
    /// Particles alive at the frame.
    pub live: u32,
    /// Births per second at the last step (its births x the step rate,
    /// births from events included).
    pub spawned_per_s: f32,
    /// Events raised at the last step (gathered only where another effect
    /// spawns on them).
    pub events: u32,
    /// Births so far.
    pub spawned: u32,
    /// Steps simulated since the effect (re)started, prewarm included.
    pub steps: u64,
    /// Births from another effect's events per second at the last step
    /// (part of `spawned_per_s`).
    pub from_events_per_s: f32,
}

/// One particle as the GPU holds it (the contract's `Particle`).
#[repr(C)]
#[derive(Debug, Clone, Copy, PartialEq, Pod, Zeroable)]
pub struct ParticleData {
    pub position: [f32; 3],
    pub age: f32,
    pub velocity: [f32; 3],
    pub lifetime: f32,
    pub color: [f32; 3],
    pub size: f32,
    pub custom: [f32; 4],
    pub id: u32,
    pub alive: u32,
    pub pad: [u32; 2],
}

/// The contract's `EffectFrame`.
#[repr(C)]
#[derive(Clone, Copy, Pod, Zeroable)]
pub(crate) struct EffectFrameUniform {
    pub(crate) view_proj: [[f32; 4]; 4],
    pub(crate) camera_pos: [f32; 4],
    pub(crate) camera_forward: [f32; 4],
    pub(crate) camera_right: [f32; 4],
    pub(crate) camera_velocity: [f32; 4],
    pub(crate) time: [f32; 4],
    pub(crate) weather: [f32; 4],
    pub(crate) wind: [f32; 4],
    pub(crate) ambient: [f32; 4],
    pub(crate) counters: [u32; 4],
    pub(crate) lights_pos: [[f32; 4]; fx::MAX_LIGHTS],
    pub(crate) lights_color: [[f32; 4]; fx::MAX_LIGHTS],
    pub(crate) lights_dir: [[f32; 4]; fx::MAX_LIGHTS],
    pub(crate) cars: [[f32; 4]; fx::MAX_CARS],
    pub(crate) surface: [f32; 4],
    pub(crate) sources: [u32; 4],
    pub(crate) wheels: [SourceRecord; fx::MAX_SOURCES],
    pub(crate) glows: [SourceRecord; fx::MAX_SOURCES],
}

/// The contract's `Source`: a wheel or a light a spawn context runs for.
#[repr(C)]
#[derive(Debug, Clone, Copy, PartialEq, Pod, Zeroable)]
pub(crate) struct SourceRecord {
    pub(crate) position: [f32; 4],
    pub(crate) velocity: [f32; 4],
    pub(crate) direction: [f32; 4],
    pub(crate) outward: [f32; 4],
    pub(crate) water: [f32; 4],
    pub(crate) light: [f32; 4],
}

/// Bytes between two step uniforms in the ring (a multiple of the dynamic
/// offset alignment every adapter accepts).
const SLOT: u64 = (std::mem::size_of::<EffectFrameUniform>() as u64).div_ceil(256) * 256;

/// The step a frame uniform is for: its time and length, s, where the
/// frame lies after it (s), its number.
#[derive(Clone, Copy)]
struct StepAt {
    time: f64,
    dt: f64,
    offset: f32,
    step: u64,
}

struct Sim {
    started: bool,
    /// Time of step 0, s.
    epoch: f64,
    /// Steps done.
    steps: u64,
    last_time: f64,
}

struct Effect {
    name: String,
    interface: EffectInterface,
    /// The module's whole interface (its parameter block).
    module_interface: Interface,
    params: Option<wgpu::Buffer>,
    spawn: wgpu::ComputePipeline,
    initialize: wgpu::ComputePipeline,
    update: wgpu::ComputePipeline,
    scan: wgpu::ComputePipeline,
    compact: wgpu::ComputePipeline,
    event_scan: wgpu::ComputePipeline,
    event_compact: wgpu::ComputePipeline,
    draw: wgpu::RenderPipeline,
    frames: wgpu::Buffer,
    frame_group: wgpu::BindGroup,
    params_group: wgpu::BindGroup,
    storage_group: wgpu::BindGroup,
    draw_group: wgpu::BindGroup,
    particles: wgpu::Buffer,
    state: wgpu::Buffer,
    indirect: wgpu::Buffer,
    dispatch: wgpu::Buffer,
    groups: wgpu::Buffer,
    /// The events raised at the last step, compacted.
    events: wgpu::Buffer,
    /// Whether an effect spawns on this one's events (then each step
    /// gathers them).
    gather_events: bool,
    /// Where its events are drops landing on the ripples (update's
    /// `landings`): their bindings and the ring of their step uniforms.
    landing: Option<(wgpu::BindGroup, wgpu::Buffer)>,
    sim: Mutex<Sim>,
}

/// The effects of a frame, as one pass: their steps, their draws into the
/// linear radiance, then the frame tone mapped again into the output (the
/// streaks of a drop are often a fraction of a level of an 8-bit image;
/// they add up in the HDR target, not in the output).
pub struct EffectsPass {
    effects: Vec<Effect>,
    cars: Vec<CarSpec>,
    /// The scene's fixed lights (street lamps).
    lights: Vec<crate::scene::Light>,
    tonemap: wgpu::RenderPipeline,
    tonemap_layout: wgpu::BindGroupLayout,
    tonemap_group: Option<wgpu::BindGroup>,
    landings: crate::resources::landings::Landings,
}

pub(crate) const TONEMAP: &str = include_str!("tonemap.wgsl");

fn buffer_entry(
    binding: u32,
    visibility: wgpu::ShaderStages,
    ty: wgpu::BufferBindingType,
    dynamic: bool,
) -> wgpu::BindGroupLayoutEntry {
    wgpu::BindGroupLayoutEntry {
        binding,
        visibility,
        ty: wgpu::BindingType::Buffer {
            ty,
            has_dynamic_offset: dynamic,
            min_binding_size: None,
        },
        count: None,
    }
}

fn storage(
    device: &wgpu::Device,
    label: &str,
    size: u64,
    extra: wgpu::BufferUsages,
) -> wgpu::Buffer {
    device.create_buffer(&wgpu::BufferDescriptor {
        label: Some(label),
        size: size.max(16),
        usage: wgpu::BufferUsages::STORAGE | wgpu::BufferUsages::COPY_DST | extra,
        mapped_at_creation: false,
    })
}

impl EffectsPass {
    /// Builds the effects' pipelines and buffers. An effect whose budget
    /// does not fit the adapter is refused with a message naming the effect
    /// and its spawn node.
    pub fn new(
        gpu: &Gpu,
        shared: &super::Shared,
        modules: &[EffectModule],
        cars: &[CarSpec],
        lights: &[crate::scene::Light],
        landings: &crate::resources::landings::Landings,
    ) -> Result<EffectsPass, RenderError> {
        let mut effects: Vec<Effect> = Vec::new();
        for m in modules {
            let mut e = build(gpu, m, &effects)?;
            if e.interface.landings && e.interface.raises_events {
                e.landing = Some(landings.effect_group(
                    shared.device,
                    &e.events,
                    &e.state,
                    STEPS_PER_SUBMIT,
                ));
            }
            effects.push(e);
        }
        // events are gathered only where another effect spawns on them
        let names: Vec<Option<String>> = effects
            .iter()
            .map(|e| e.interface.events_of.clone())
            .collect();
        for e in &mut effects {
            e.gather_events = e.interface.raises_events
                && names.iter().any(|n| n.as_deref() == Some(e.name.as_str()));
        }
        let (tonemap, tonemap_layout) = gpu.checked("the tone-map pipeline", || {
            let layout = shared
                .device
                .create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
                    label: Some("tone map input"),
                    entries: &[crate::gpu::texture_entry(0, crate::gpu::FLOAT)],
                });
            let m = crate::gpu::module(
                shared.device,
                "tone map",
                format!(
                    "{}{}{}{TONEMAP}",
                    rainforge_codegen::contract::PRELUDE,
                    super::COMMON,
                    super::FULLSCREEN
                ),
            );
            let p = crate::gpu::pipeline(
                shared.device,
                crate::gpu::PipelineSpec {
                    label: "tone map",
                    module: &m,
                    vs: "vs_fullscreen",
                    fs: "fs_tonemap",
                    buffers: &[],
                    layouts: &[Some(shared.frame_layout), Some(&layout)],
                    targets: &[crate::gpu::target(crate::targets::OUTPUT)],
                    depth: None,
                },
            );
            (p, layout)
        })?;
        Ok(EffectsPass {
            effects,
            cars: cars.to_vec(),
            lights: lights.to_vec(),
            tonemap,
            tonemap_layout,
            tonemap_group: None,
            landings: landings.clone(),
        })
    }

    pub fn names(&self) -> Vec<&str> {
        self.effects.iter().map(|e| e.name.as_str()).collect()
    }

    /// Runs the steps up to the frame's time (and the prewarm of effects
    /// that start), submitting as it goes. The effects' steps run in the
    /// order of their times (an effect before the ones after it in the list
    /// at equal times), so an effect spawning on another's events reads the
    /// events of the same step.
    pub(crate) fn prepare(&self, gpu: &Gpu, ctx: &FrameContext) -> Result<(), RenderError> {
        if self.effects.is_empty() {
            return Ok(());
        }
        let t = ctx.state.time as f64;
        let mut sims = Vec::with_capacity(self.effects.len());
        for e in &self.effects {
            sims.push(e.sim.lock().map_err(|_| RenderError::Gpu {
                what: "an effect",
                message: "a previous frame failed while simulating it".into(),
            })?);
        }
        let dt = |e: &Effect| 1.0 / e.interface.step_hz.max(1) as f64;
        // one effect starting again starts them all: events couple them
        let restart = sims
            .iter()
            .any(|s| !s.started || t < s.last_time - 1e-9 || t - s.last_time > MAX_GAP_S);
        let mut enc = gpu
            .device
            .create_command_encoder(&wgpu::CommandEncoderDescriptor {
                label: Some("effect steps"),
            });
        let mut encoded = false;
        // drops landing on the ripples, where the water runs them
        let feed = ctx.landing_feed;
        let feeds = |e: &Effect| feed.is_some() && e.landing.is_some();
        if self.effects.iter().any(feeds) {
            self.landings.encode_start(&mut enc);
            encoded = true;
        }
        let mut landing_bytes: Vec<Vec<u8>> = vec![Vec::new(); self.effects.len()];
        if restart {
            for (e, sim) in self.effects.iter().zip(sims.iter_mut()) {
                let prewarm = (e.interface.prewarm_ms as f64 / 1000.0 / dt(e)).ceil();
                sim.epoch = t - prewarm * dt(e);
                sim.steps = 0;
                sim.started = true;
                for b in [&e.particles, &e.state, &e.indirect, &e.groups, &e.events] {
                    enc.clear_buffer(b, 0, None);
                }
            }
            encoded = true;
        }
        let targets: Vec<u64> = self
            .effects
            .iter()
            .zip(sims.iter_mut())
            .map(|(e, sim)| {
                sim.last_time = t;
                // a frame time is an f32: a time on the step grid may come
                // a rounding error short of it
                let slack = 1e-6 + 2.0 * t.abs() * f32::EPSILON as f64 / dt(e);
                ((t - sim.epoch) / dt(e) + slack).floor().max(0.0) as u64
            })
            .collect();
        let n = self.effects.len();
        // the wheels at each step time, for every wheel effect of the step
        // (the water under them costs a graph evaluation per wheel)
        let mut wheels = BTreeMap::new();
        let mut pending = vec![0usize; n];
        let mut bytes: Vec<Vec<u8>> = vec![Vec::new(); n];
        loop {
            let next = (0..n)
                .filter(|&i| sims[i].steps < targets[i])
                .min_by(|&a, &b| {
                    let at = |i: usize| sims[i].epoch + sims[i].steps as f64 * dt(&self.effects[i]);
                    at(a).total_cmp(&at(b)).then(a.cmp(&b))
                });
            let Some(i) = next else { break };
            let e = &self.effects[i];
            let step = sims[i].steps;
            let step_time = sims[i].epoch + step as f64 * dt(e);
            let u = self.frame_uniform(
                ctx,
                StepAt {
                    time: step_time,
                    dt: dt(e),
                    offset: 0.0,
                    step,
                },
                &e.interface.emitter,
                &mut wheels,
            );
            bytes[i].resize(pending[i] * SLOT as usize, 0);
            bytes[i].extend_from_slice(bytemuck::bytes_of(&u));
            let land = match (&feed, feeds(e)) {
                (Some(feed), true) => feed.step(step_time + dt(e)).map(|u| {
                    let b = &mut landing_bytes[i];
                    b.resize(
                        pending[i] * crate::resources::landings::STEP_SLOT as usize,
                        0,
                    );
                    b.extend_from_slice(bytemuck::bytes_of(&u));
                    pending[i] as u32
                }),
                _ => None,
            };
            self.encode_step(&mut enc, e, pending[i] as u32 * SLOT as u32, land);
            encoded = true;
            sims[i].steps += 1;
            pending[i] += 1;
            let done = (0..n).all(|j| sims[j].steps >= targets[j]);
            if pending[i] == STEPS_PER_SUBMIT || done {
                for (j, e) in self.effects.iter().enumerate() {
                    if pending[j] > 0 {
                        gpu.queue.write_buffer(&e.frames, 0, &bytes[j]);
                    }
                    if let Some((_, ring)) = &e.landing
                        && !landing_bytes[j].is_empty()
                    {
                        gpu.queue.write_buffer(ring, 0, &landing_bytes[j]);
                    }
                    pending[j] = 0;
                    bytes[j].clear();
                    landing_bytes[j].clear();
                }
                let batch = std::mem::replace(
                    &mut enc,
                    gpu.device.create_command_encoder(&Default::default()),
                );
                gpu.queue.submit([batch.finish()]);
                encoded = false;
                if !done {
                    // the rings are rewritten for the next batch
                    gpu.wait("simulating an effect")?;
                }
            }
        }
        if encoded {
            gpu.queue.submit([enc.finish()]);
        }
        // each effect's frame uniform (in the last slot): where the frame
        // lies between two steps
        for (e, sim) in self.effects.iter().zip(sims.iter()) {
            let last_step_time = sim.epoch + sim.steps as f64 * dt(e);
            let offset = (t - last_step_time).clamp(0.0, dt(e));
            // drawing reads no sources
            let u = self.frame_uniform(
                ctx,
                StepAt {
                    time: last_step_time,
                    dt: dt(e),
                    offset: offset as f32,
                    step: sim.steps,
                },
                "none",
                &mut wheels,
            );
            gpu.queue.write_buffer(
                &e.frames,
                STEPS_PER_SUBMIT as u64 * SLOT,
                bytemuck::bytes_of(&u),
            );
        }
        Ok(())
    }

    /// One step of one effect: spawn, initialize (indirect), update, and
    /// the step's events where the effect raises them.
    fn encode_step(
        &self,
        enc: &mut wgpu::CommandEncoder,
        e: &Effect,
        offset: u32,
        land: Option<u32>,
    ) {
        let bind = |pass: &mut wgpu::ComputePass<'_>| {
            pass.set_bind_group(0, &e.frame_group, &[offset]);
            pass.set_bind_group(1, &e.params_group, &[]);
            pass.set_bind_group(2, &e.storage_group, &[]);
        };
        {
            let mut pass = enc.begin_compute_pass(&wgpu::ComputePassDescriptor {
                label: Some("effect spawn"),
                timestamp_writes: None,
            });
            bind(&mut pass);
            pass.set_pipeline(&e.spawn);
            pass.dispatch_workgroups(1, 1, 1);
        }
        enc.copy_buffer_to_buffer(&e.state, fx::STATE_DISPATCH_OFFSET, &e.dispatch, 0, 32);
        let mut pass = enc.begin_compute_pass(&wgpu::ComputePassDescriptor {
            label: Some("effect step"),
            timestamp_writes: None,
        });
        bind(&mut pass);
        pass.set_pipeline(&e.initialize);
        pass.dispatch_workgroups_indirect(&e.dispatch, 0);
        pass.set_pipeline(&e.update);
        pass.dispatch_workgroups_indirect(&e.dispatch, 16);
        if e.gather_events || land.is_some() {
            pass.set_pipeline(&e.event_scan);
            pass.dispatch_workgroups(1, 1, 1);
            pass.set_pipeline(&e.event_compact);
            pass.dispatch_workgroups(e.interface.groups, 1, 1);
        }
        if let (Some(slot), Some((group, _))) = (land, &e.landing) {
            self.landings.encode_append(&mut pass, group, slot);
        }
    }

    fn frame_uniform(
        &self,
        ctx: &FrameContext,
        at: StepAt,
        emitter: &str,
        wheel_cache: &mut BTreeMap<u64, Vec<SourceRecord>>,
    ) -> EffectFrameUniform {
        let f = ctx.state;
        let l: &LightingUniform = ctx.lighting;
        let (w, h) = (ctx.targets.width, ctx.targets.height);
        let cam = f.camera;
        let fwd = cam.target - cam.position;
        let fwd = glam::Vec3::new(fwd.x, 0.0, fwd.z)
            .try_normalize()
            .unwrap_or(glam::Vec3::Z);
        let right = fwd.cross(glam::Vec3::Y).normalize();
        let mut u = EffectFrameUniform::zeroed();
        u.view_proj = ctx.frame.view_proj;
        u.camera_pos = [cam.position.x, cam.position.y, cam.position.z, f.exposure];
        u.camera_forward = [fwd.x, fwd.y, fwd.z, (cam.fov_y.to_radians() * 0.5).tan()];
        u.camera_right = [right.x, right.y, right.z, h as f32];
        u.camera_velocity = [
            f.camera_velocity.x,
            f.camera_velocity.y,
            f.camera_velocity.z,
            w as f32,
        ];
        let StepAt {
            time: step_time,
            dt,
            offset,
            step,
        } = at;
        u.time = [step_time as f32, dt as f32, offset, 0.0];
        u.weather = [f.rain_rate, f.wetness, f.water_level, l.sky[1]];
        // the cars nearest the camera, in the order of the scene (a
        // source keeps its index from step to step)
        let mut states: Vec<_> = self
            .cars
            .iter()
            .map(|c| {
                c.with_speed(f.car_speed_kmh)
                    .at(step_time as f32, f.water_film_mm)
            })
            .collect();
        states.sort_by(|a, b| {
            a.position
                .distance_squared(cam.position)
                .total_cmp(&b.position.distance_squared(cam.position))
        });
        states.truncate(fx::MAX_CARS);
        states.sort_by_key(|c| c.id);
        let cars: Vec<[f32; 4]> = states
            .iter()
            .map(|c| [c.position.x, c.position.z, 0.0, 1.0])
            .collect();
        u.surface = [
            f.extinction,
            f.water_film_mm,
            f.texture_water_mm,
            f.puddle_depth_mm,
        ];
        match emitter {
            "wheels" => {
                let wheels = wheel_cache
                    .entry(step_time.to_bits())
                    .or_insert_with(|| wheel_sources(&states, f, ctx.water));
                u.sources[0] = wheels.len() as u32;
                u.wheels[..wheels.len()].copy_from_slice(wheels);
            }
            "lights" if f.night => {
                let mut lights = self.lights.clone();
                for c in &states {
                    crate::scene::traffic::lights_of(c, &mut lights);
                }
                lights.sort_by(|a, b| {
                    a.position
                        .distance_squared(cam.position)
                        .total_cmp(&b.position.distance_squared(cam.position))
                });
                let glows: Vec<SourceRecord> = lights
                    .iter()
                    .take(fx::MAX_SOURCES)
                    .enumerate()
                    .map(|(i, l)| light_source(l, i))
                    .collect();
                u.sources[1] = glows.len() as u32;
                u.glows[..glows.len()].copy_from_slice(&glows);
            }
            _ => {}
        }
        u.wind = [f.wind[0], f.wind[1], l.params[0], cars.len() as f32];
        let mean = |i: usize| {
            (l.ambient_up[i] + l.ambient_horizon[i] * 2.0 + l.ambient_ground[i]) * 0.25 * l.sky[3]
        };
        u.ambient = [mean(0), mean(1), mean(2), 0.0];
        u.counters = [step as u32, 0, 0, 0];
        u.lights_pos = l.lights_pos;
        u.lights_color = l.lights_color;
        u.lights_dir = l.lights_dir;
        for (i, c) in cars.iter().enumerate() {
            u.cars[i] = *c;
        }
        u
    }

    /// Reads each effect's figures back (waits for the GPU).
    pub fn stats(&self, gpu: &Gpu) -> Result<Vec<(String, EffectStats)>, RenderError> {
        let mut out = Vec::new();
        for e in &self.effects {
            let bytes = crate::gpu::read_buffer(gpu, &e.state, fx::STATE_SIZE as u64)?;
            let word =
                |i: usize| u32::from_le_bytes(bytes[4 * i..4 * i + 4].try_into().expect("4 bytes"));
            let steps = e.sim.lock().map(|s| s.steps).unwrap_or(0);
            out.push((
                e.name.clone(),
                EffectStats {
                    live: word(3),
                    spawned_per_s: word(2) as f32 * e.interface.step_hz as f32,
                    events: word(6),
                    spawned: word(0),
                    steps,
                    from_events_per_s: word(7) as f32 * e.interface.step_hz as f32,
                },
            ));
        }
        Ok(out)
    }

    /// Reads an effect's particle ring back (for tests and tools).
    pub fn particles(&self, gpu: &Gpu, index: usize) -> Result<Vec<ParticleData>, RenderError> {
        let Some(e) = self.effects.get(index) else {
            return Ok(Vec::new());
        };
        let size = e.interface.capacity as u64 * fx::PARTICLE_STRIDE as u64;
        let bytes = crate::gpu::read_buffer(gpu, &e.particles, size)?;
        Ok(bytemuck::pod_collect_to_vec(&bytes))
    }

    /// Sets the exposed parameters of the effect named `name` (defaults for
    /// those not named): only its uniform is rewritten.
    pub fn set_parameters(&self, gpu: &Gpu, name: &str, values: &BTreeMap<String, Value>) {
        for e in self.effects.iter().filter(|e| e.name == name) {
            if let Some(buffer) = &e.params {
                let bytes = crate::gpu::uniform_bytes(&e.module_interface, values);
                gpu.queue.write_buffer(buffer, 0, &bytes);
            }
        }
    }
}

impl Pass for EffectsPass {
    fn name(&self) -> &'static str {
        "effects"
    }
    fn reads(&self) -> &'static [Resource] {
        &[Resource::Depth, Resource::Hdr, Resource::Output]
    }
    fn writes(&self) -> &'static [Resource] {
        &[Resource::Hdr, Resource::Output]
    }
    fn enabled(&self, state: &crate::frame::FrameState) -> bool {
        state.effects && !self.effects.is_empty()
    }
    fn prepare(&self, gpu: &Gpu, ctx: &FrameContext) -> Result<(), RenderError> {
        EffectsPass::prepare(self, gpu, ctx)
    }
    fn bind(&mut self, s: &super::Shared, t: &crate::targets::Targets) {
        self.tonemap_group = Some(s.device.create_bind_group(&wgpu::BindGroupDescriptor {
            label: Some("tone map input"),
            layout: &self.tonemap_layout,
            entries: &[wgpu::BindGroupEntry {
                binding: 0,
                resource: wgpu::BindingResource::TextureView(&t.hdr),
            }],
        }));
    }
    fn as_effects(&self) -> Option<&EffectsPass> {
        Some(self)
    }
    fn encode(&self, ctx: &FrameContext, enc: &mut wgpu::CommandEncoder) {
        let frame_offset = (STEPS_PER_SUBMIT as u64 * SLOT) as u32;
        for e in &self.effects {
            {
                let mut pass = enc.begin_compute_pass(&wgpu::ComputePassDescriptor {
                    label: Some("effect draw list"),
                    timestamp_writes: None,
                });
                pass.set_bind_group(0, &e.frame_group, &[frame_offset]);
                pass.set_bind_group(1, &e.params_group, &[]);
                pass.set_bind_group(2, &e.storage_group, &[]);
                pass.set_pipeline(&e.scan);
                pass.dispatch_workgroups(1, 1, 1);
                pass.set_pipeline(&e.compact);
                pass.dispatch_workgroups(e.interface.groups, 1, 1);
            }
            let t = ctx.targets;
            let mut pass = crate::gpu::begin(
                enc,
                "effect",
                &[Some(wgpu::RenderPassColorAttachment {
                    view: &t.hdr,
                    depth_slice: None,
                    resolve_target: None,
                    ops: wgpu::Operations {
                        load: wgpu::LoadOp::Load,
                        store: wgpu::StoreOp::Store,
                    },
                })],
                Some(wgpu::RenderPassDepthStencilAttachment {
                    view: &t.depth,
                    depth_ops: Some(wgpu::Operations {
                        load: wgpu::LoadOp::Load,
                        store: wgpu::StoreOp::Store,
                    }),
                    stencil_ops: None,
                }),
            );
            pass.set_pipeline(&e.draw);
            pass.set_bind_group(0, &e.frame_group, &[frame_offset]);
            pass.set_bind_group(1, &e.params_group, &[]);
            pass.set_bind_group(fx::DRAW_GROUP, &e.draw_group, &[]);
            pass.draw_indirect(&e.indirect, fx::DRAW_ARGS_OFFSET);
        }
        // the frame with its effects, tone mapped into the output
        let mut pass = crate::gpu::begin(
            enc,
            "tone map",
            &[crate::gpu::clear(&ctx.targets.output_view)],
            None,
        );
        pass.set_pipeline(&self.tonemap);
        pass.set_bind_group(0, ctx.frame_group, &[]);
        pass.set_bind_group(
            1,
            self.tonemap_group.as_ref().expect("bound to the targets"),
            &[],
        );
        pass.draw(0..3, 0..1);
    }
}

/// The wheels of the cars as sources: contact, velocity, travel direction,
/// tyre, the outward side, and the water under each (held in the texture,
/// the film above it, the material's puddle there).
fn wheel_sources(
    cars: &[crate::scene::traffic::CarState],
    f: &crate::frame::FrameState,
    water: Option<&crate::material::WaterProbe>,
) -> Vec<SourceRecord> {
    let mut out = Vec::new();
    for c in cars {
        let forward = glam::Vec3::new(0.0, 0.0, c.dir);
        for w in &c.wheels {
            if out.len() == fx::MAX_SOURCES {
                return out;
            }
            let side = (w.contact.x - c.position.x).signum();
            let puddle =
                water.map_or(0.0, |p| p.depth(&f.surface_at(w.contact))) * f.puddle_depth_mm;
            let film = w.water_film_mm.max(0.0);
            let texture = f.texture_water_mm.max(0.0);
            let index = out.len() as f32;
            out.push(SourceRecord {
                position: [
                    w.contact.x,
                    w.contact.y,
                    w.contact.z,
                    crate::scene::traffic::WHEEL_RADIUS,
                ],
                velocity: [
                    w.velocity.x,
                    w.velocity.y,
                    w.velocity.z,
                    w.velocity.length(),
                ],
                direction: [
                    forward.x,
                    forward.y,
                    forward.z,
                    crate::scene::traffic::TYRE_WIDTH,
                ],
                outward: [side, 0.0, 0.0, index],
                water: [texture + film + puddle, puddle, film, texture],
                light: [0.0, 0.0, 0.0, -2.0],
            });
        }
    }
    out
}

/// A light as a source: where, its spot, its intensity.
fn light_source(l: &crate::scene::Light, index: usize) -> SourceRecord {
    let (axis, cone) = l.spot.map_or((glam::Vec3::ZERO, -2.0), |(d, c)| (d, c));
    SourceRecord {
        position: [l.position.x, l.position.y, l.position.z, 0.0],
        velocity: [0.0; 4],
        direction: [axis.x, axis.y, axis.z, 0.0],
        outward: [0.0, 0.0, 0.0, index as f32],
        water: [0.0; 4],
        light: [l.color.x, l.color.y, l.color.z, cone],
    }
}

fn build(gpu: &Gpu, m: &EffectModule, before: &[Effect]) -> Result<Effect, RenderError> {
    let device = &gpu.device;
    let Some(interface) = m.interface.effect.clone() else {
        return Err(RenderError::Material(format!(
            "effect {:?}: the module is not an effect (its interface has no effect part)",
            m.name
        )));
    };
    // the budget against what the adapter can bind
    let limits = device.limits();
    let particle_bytes = interface.capacity as u64 * fx::PARTICLE_STRIDE as u64;
    let draw_bytes = interface.capacity as u64 * fx::DRAW_ITEM_STRIDE as u64;
    let most = limits
        .max_storage_buffer_binding_size
        .min(limits.max_buffer_size);
    if particle_bytes > most || interface.groups > limits.max_compute_workgroups_per_dimension {
        return Err(RenderError::Material(format!(
            "effect {:?}: node #{} (effect.spawn): a budget of {} particles needs {} MiB of particle storage and {} workgroups; this adapter ({}) binds at most {} MiB and dispatches at most {} workgroups, so at most {} particles",
            m.name,
            interface.spawn_node,
            interface.capacity,
            particle_bytes.div_ceil(1 << 20),
            interface.groups,
            gpu.adapter_info.name,
            most >> 20,
            limits.max_compute_workgroups_per_dimension,
            (most / fx::PARTICLE_STRIDE as u64)
                .min(limits.max_compute_workgroups_per_dimension as u64 * fx::WORKGROUP as u64),
        )));
    }
    // the effect whose events spawn particles here
    let source = match &interface.events_of {
        None => None,
        Some(name) => {
            let Some(src) = before.iter().find(|e| &e.name == name) else {
                return Err(RenderError::Material(format!(
                    "effect {:?}: node #{} (effect.spawn): spawns on the events of effect {name:?}, which does not come before it ({})",
                    m.name,
                    interface.spawn_node,
                    if before.is_empty() {
                        "it is the first effect".to_string()
                    } else {
                        format!(
                            "before it: {}",
                            before
                                .iter()
                                .map(|e| format!("{:?}", e.name))
                                .collect::<Vec<_>>()
                                .join(", ")
                        )
                    }
                )));
            };
            if src.interface.step_hz != interface.step_hz || !src.interface.raises_events {
                return Err(RenderError::Material(format!(
                    "effect {:?}: node #{} (effect.spawn): effect {name:?} {}",
                    m.name,
                    interface.spawn_node,
                    if src.interface.raises_events {
                        format!(
                            "steps {} times a second and this one {}: events need the same step",
                            src.interface.step_hz, interface.step_hz
                        )
                    } else {
                        "raises no events (its update context's event input is not used)"
                            .to_string()
                    }
                )));
            }
            Some(src)
        }
    };
    let scopes = gpu.scopes();
    let module = device.create_shader_module(wgpu::ShaderModuleDescriptor {
        label: Some("effect"),
        source: wgpu::ShaderSource::Wgsl(m.wgsl.as_str().into()),
    });
    let all =
        wgpu::ShaderStages::COMPUTE | wgpu::ShaderStages::VERTEX | wgpu::ShaderStages::FRAGMENT;
    let rw = wgpu::BufferBindingType::Storage { read_only: false };
    let frame_layout = device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
        label: Some("effect frame"),
        entries: &[buffer_entry(0, all, wgpu::BufferBindingType::Uniform, true)],
    });
    let params_entries: Vec<_> = m
        .interface
        .uniforms
        .iter()
        .map(|_| buffer_entry(0, all, wgpu::BufferBindingType::Uniform, false))
        .collect();
    let params_layout = device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
        label: Some("effect parameters"),
        entries: &params_entries,
    });
    let mut storage_entries: Vec<_> = [0, 1, 2, 3, 4, 6]
        .into_iter()
        .map(|b| buffer_entry(b, wgpu::ShaderStages::COMPUTE, rw, false))
        .collect();
    if source.is_some() {
        let ro = wgpu::BufferBindingType::Storage { read_only: true };
        for b in [fx::SOURCE_EVENTS_BINDING, fx::SOURCE_STATE_BINDING] {
            storage_entries.push(buffer_entry(b, wgpu::ShaderStages::COMPUTE, ro, false));
        }
    }
    let storage_layout = device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
        label: Some("effect storage"),
        entries: &storage_entries,
    });
    let draw_layout = device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
        label: Some("effect draw"),
        entries: &[buffer_entry(
            fx::DRAW_BINDING,
            wgpu::ShaderStages::VERTEX,
            wgpu::BufferBindingType::Storage { read_only: true },
            false,
        )],
    });
    let frames = device.create_buffer(&wgpu::BufferDescriptor {
        label: Some("effect frames"),
        size: SLOT * (STEPS_PER_SUBMIT as u64 + 1),
        usage: wgpu::BufferUsages::UNIFORM
            | wgpu::BufferUsages::COPY_DST
            | wgpu::BufferUsages::COPY_SRC,
        mapped_at_creation: false,
    });
    let params = m.interface.uniforms.as_ref().map(|block| {
        let bytes = crate::gpu::uniform_bytes(&m.interface, &m.parameters);
        let b = device.create_buffer(&wgpu::BufferDescriptor {
            label: Some("effect parameters"),
            size: (block.size as u64).max(16),
            usage: wgpu::BufferUsages::UNIFORM | wgpu::BufferUsages::COPY_DST,
            mapped_at_creation: false,
        });
        gpu.queue.write_buffer(&b, 0, &bytes);
        b
    });
    let particles = storage(
        device,
        "particles",
        particle_bytes,
        wgpu::BufferUsages::COPY_SRC,
    );
    let state = storage(
        device,
        "effect state",
        fx::STATE_SIZE as u64,
        wgpu::BufferUsages::COPY_SRC,
    );
    let indirect = storage(
        device,
        "effect indirect",
        fx::INDIRECT_WORDS as u64 * 4,
        wgpu::BufferUsages::INDIRECT | wgpu::BufferUsages::COPY_SRC,
    );
    let dispatch = device.create_buffer(&wgpu::BufferDescriptor {
        label: Some("effect dispatch"),
        size: 32,
        usage: wgpu::BufferUsages::INDIRECT | wgpu::BufferUsages::COPY_DST,
        mapped_at_creation: false,
    });
    let groups = storage(
        device,
        "effect groups",
        interface.groups as u64 * 16, // live and event counts per workgroup, each then their offsets
        wgpu::BufferUsages::empty(),
    );
    let draws = storage(
        device,
        "effect draws",
        draw_bytes,
        wgpu::BufferUsages::COPY_SRC,
    );
    let frame_group = device.create_bind_group(&wgpu::BindGroupDescriptor {
        label: Some("effect frame"),
        layout: &frame_layout,
        entries: &[wgpu::BindGroupEntry {
            binding: 0,
            resource: wgpu::BindingResource::Buffer(wgpu::BufferBinding {
                buffer: &frames,
                offset: 0,
                size: std::num::NonZeroU64::new(std::mem::size_of::<EffectFrameUniform>() as u64),
            }),
        }],
    });
    let params_group = device.create_bind_group(&wgpu::BindGroupDescriptor {
        label: Some("effect parameters"),
        layout: &params_layout,
        entries: &params
            .iter()
            .map(|b| wgpu::BindGroupEntry {
                binding: 0,
                resource: b.as_entire_binding(),
            })
            .collect::<Vec<_>>(),
    });
    let events = storage(
        device,
        "effect events",
        interface.capacity as u64 * fx::EVENT_STRIDE as u64,
        wgpu::BufferUsages::COPY_SRC,
    );
    let mut bound: Vec<(u32, &wgpu::Buffer)> = vec![
        (0, &particles),
        (1, &state),
        (2, &indirect),
        (3, &groups),
        (4, &draws),
        (6, &events),
    ];
    if let Some(src) = source {
        bound.push((fx::SOURCE_EVENTS_BINDING, &src.events));
        bound.push((fx::SOURCE_STATE_BINDING, &src.state));
    }
    let storage_group = device.create_bind_group(&wgpu::BindGroupDescriptor {
        label: Some("effect storage"),
        layout: &storage_layout,
        entries: &bound
            .iter()
            .map(|(binding, b)| wgpu::BindGroupEntry {
                binding: *binding,
                resource: b.as_entire_binding(),
            })
            .collect::<Vec<_>>(),
    });
    let draw_group = device.create_bind_group(&wgpu::BindGroupDescriptor {
        label: Some("effect draw"),
        layout: &draw_layout,
        entries: &[wgpu::BindGroupEntry {
            binding: fx::DRAW_BINDING,
            resource: draws.as_entire_binding(),
        }],
    });
    let compute_layout = device.create_pipeline_layout(&wgpu::PipelineLayoutDescriptor {
        label: Some("effect compute"),
        bind_group_layouts: &[
            Some(&frame_layout),
            Some(&params_layout),
            Some(&storage_layout),
        ],
        immediate_size: 0,
    });
    let compute = |entry: &str| {
        device.create_compute_pipeline(&wgpu::ComputePipelineDescriptor {
            label: Some("effect"),
            layout: Some(&compute_layout),
            module: &module,
            entry_point: Some(entry),
            compilation_options: Default::default(),
            cache: None,
        })
    };
    let spawn = compute(fx::SPAWN_ENTRY);
    let initialize = compute(fx::INITIALIZE_ENTRY);
    let update = compute(fx::UPDATE_ENTRY);
    let scan = compute(fx::SCAN_ENTRY);
    let compact = compute(fx::COMPACT_ENTRY);
    let event_scan = compute(fx::EVENT_SCAN_ENTRY);
    let event_compact = compute(fx::EVENT_COMPACT_ENTRY);
    let render_layout = device.create_pipeline_layout(&wgpu::PipelineLayoutDescriptor {
        label: Some("effect draw"),
        bind_group_layouts: &[
            Some(&frame_layout),
            Some(&params_layout),
            Some(&draw_layout),
        ],
        immediate_size: 0,
    });
    // premultiplied radiance into the HDR target
    let premultiplied = wgpu::BlendState {
        color: wgpu::BlendComponent {
            src_factor: wgpu::BlendFactor::One,
            dst_factor: wgpu::BlendFactor::OneMinusSrcAlpha,
            operation: wgpu::BlendOperation::Add,
        },
        alpha: wgpu::BlendComponent::OVER,
    };
    let targets = [Some(wgpu::ColorTargetState {
        format: crate::targets::HDR,
        blend: Some(premultiplied),
        write_mask: wgpu::ColorWrites::ALL,
    })];
    let draw = device.create_render_pipeline(&wgpu::RenderPipelineDescriptor {
        label: Some("effect draw"),
        layout: Some(&render_layout),
        vertex: wgpu::VertexState {
            module: &module,
            entry_point: Some(fx::VERTEX_ENTRY),
            compilation_options: Default::default(),
            buffers: &[],
        },
        primitive: wgpu::PrimitiveState::default(),
        depth_stencil: crate::gpu::depth_state(false, wgpu::CompareFunction::Less),
        multisample: Default::default(),
        fragment: Some(wgpu::FragmentState {
            module: &module,
            entry_point: Some(fx::FRAGMENT_ENTRY),
            compilation_options: Default::default(),
            targets: &targets,
        }),
        multiview_mask: None,
        cache: None,
    });
    scopes
        .finish(gpu, "the effect's pipelines")
        .map_err(|e| match e {
            RenderError::Gpu { message, .. } => {
                RenderError::Material(format!("effect {:?}: {message}", m.name))
            }
            other => other,
        })?;
    Ok(Effect {
        name: m.name.clone(),
        interface,
        module_interface: m.interface.clone(),
        params,
        spawn,
        initialize,
        update,
        scan,
        compact,
        event_scan,
        event_compact,
        draw,
        frames,
        frame_group,
        params_group,
        storage_group,
        draw_group,
        particles,
        state,
        indirect,
        dispatch,
        groups,
        events,
        gather_events: false,
        landing: None,
        sim: Mutex::new(Sim {
            started: false,
            epoch: 0.0,
            steps: 0,
            last_time: 0.0,
        }),
    })
}

#[cfg(test)]
pub(crate) mod tests {
    use super::*;
    use std::mem::{offset_of, size_of};

    /// (size, member offsets) of a struct in naga's layout of the contract.
    fn naga_layout(name: &str) -> (u32, Vec<(String, u32)>) {
        crate::frame::uniforms::tests::naga_layout(&contract_module(), name)
    }

    /// The effect contract with stub contexts: a module naga lays out.
    pub(crate) fn contract_module() -> String {
        format!(
            "{}\nconst RF_CAPACITY: u32 = 64u;\nconst RF_GROUPS: u32 = 1u;\nconst RF_EMITTER: u32 = 0u;\nconst RF_SHAPE: u32 = 0u;\nfn rf_event_count() -> u32 {{ return 0u; }}\nfn rf_source_event(i: u32) -> EventRecord {{ return rf_no_event(); }}\nfn effect_spawn(s: EffectInput) -> SpawnOutput {{ return SpawnOutput(0.0, 0.0, 0.0); }}\nfn effect_initialize(s: EffectInput) -> InitializeOutput {{ return InitializeOutput(vec3<f32>(0.0), vec3<f32>(0.0), 1.0, 0.0, vec3<f32>(0.0), vec4<f32>(0.0)); }}\nfn effect_update(s: EffectInput) -> UpdateOutput {{ return UpdateOutput(vec3<f32>(0.0), 0.0, vec3<f32>(0.0), vec4<f32>(0.0), 0.0, 0.0); }}\nfn effect_output(s: EffectInput) -> DrawOutput {{ return DrawOutput(vec3<f32>(0.0), 0.0, 0.0, vec3<f32>(0.0)); }}\n{}",
            fx::PRELUDE,
            fx::EPILOGUE
        )
    }

    #[test]
    fn the_effect_frame_matches_the_contract_layout() {
        let (size, members) = naga_layout("EffectFrame");
        assert_eq!(size as usize, size_of::<EffectFrameUniform>());
        macro_rules! offsets {
            ($t:ty: $($f:ident),*) => {
                vec![$((stringify!($f).to_string(), offset_of!($t, $f) as u32)),*]
            };
        }
        let rust = offsets!(EffectFrameUniform: view_proj, camera_pos, camera_forward, camera_right,
            camera_velocity, time, weather, wind, ambient, counters, lights_pos, lights_color,
            lights_dir, cars, surface, sources, wheels, glows);
        assert_eq!(members, rust);
        let (size, members) = naga_layout("Source");
        assert_eq!(size as usize, size_of::<SourceRecord>());
        let rust = offsets!(SourceRecord: position, velocity, direction, outward, water, light);
        assert_eq!(members, rust);
        let (size, _) = naga_layout("EffectState");
        assert_eq!(size, fx::STATE_SIZE);
        let (size, _) = naga_layout("Particle");
        assert_eq!(size, fx::PARTICLE_STRIDE);
    }
}
