//! What the effects' parts share: an effect's buffers and pipelines, its
//! simulation's state, the uniform layouts, and the helpers that build
//! them. Below the pass and its building, drawing and stepping.

pub(super) use super::super::{FrameContext, Pass, Resource};
pub(super) use crate::frame::uniforms::LightingUniform;
pub(super) use crate::gpu::{Gpu, RenderError};
pub(super) use crate::scene::traffic::CarSpec;
pub(super) use bytemuck::{Pod, Zeroable};
pub(super) use rainforge_codegen::Interface;
pub(super) use rainforge_codegen::effect_contract::{self as fx, EffectInterface};
pub(super) use rainforge_graph::Value;
pub(super) use std::collections::BTreeMap;
pub(super) use std::sync::Mutex;

/// The u32 word of `EffectState::layer_drops`.
pub(super) const LAYER_DROPS_WORD: usize = 19;
/// The u32 word of `EffectState::unseen_drops` (after the per-source
/// arrays; a module of an earlier contract leaves it 0).
pub(super) const UNSEEN_DROPS_WORD: usize = 148;
/// The u32 words of `EffectState::represented` and `drawn` (a module of
/// an earlier contract leaves them 0).
pub(super) const REPRESENTED_WORD: usize = 149;
pub(super) const DRAWN_WORD: usize = 150;

/// A frame later than this after the last one restarts the effects.
pub const MAX_GAP_S: f64 = 10.0;
/// Steps written to the step uniform ring per submission.
pub(super) const STEPS_PER_SUBMIT: usize = 64;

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
    /// What they stand for: the sum of their weights (initialize's
    /// weight: a particle drawn for several where they are small in the
    /// view stands for them all), at the frame. `live` where every
    /// particle stands for one.
    pub represented: u32,
    /// The live particles the frame draws in the view (the others lie
    /// wholly outside it, or are of no weight).
    pub drawn: u32,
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
    /// Drops its rain layer stands for at the frame (beyond its
    /// particles; 0 without a layer or at full detail): with `live`, the
    /// drops of the whole rain box, with `unseen_drops`.
    pub layer_drops: f32,
    /// Drops of the rain box nearer than its layer that are not particles:
    /// out of the view (the particles live in `rain.lod`'s view box, not
    /// behind the camera, above or beside what it sees); 0 without a layer
    /// or at full detail.
    pub unseen_drops: f32,
    /// A lens effect's (space: lens) share of the frame its drops cover at
    /// the frame (the sum of their discs, before their blur); none for an
    /// effect in the world.
    pub covered_fraction: Option<f32>,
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
    /// 0 for a free slot, else the bits of the particle's weight.
    pub alive: u32,
    pub pad: [u32; 2],
}

impl ParticleData {
    /// What a live particle stands for (its weight; 0 for a free slot).
    pub fn weight(&self) -> f32 {
        if self.alive == 0 {
            0.0
        } else {
            f32::from_bits(self.alive)
        }
    }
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
    pub(crate) rain: [f32; 4],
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
    pub(crate) inverse_view_proj: [[f32; 4]; 4],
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
pub(super) const SLOT: u64 = (std::mem::size_of::<EffectFrameUniform>() as u64).div_ceil(256) * 256;

/// The step a frame uniform is for: its time and length, s, where the
/// frame lies after it (s), its number.
#[derive(Clone, Copy)]
pub(super) struct StepAt {
    pub(super) time: f64,
    pub(super) dt: f64,
    pub(super) offset: f32,
    pub(super) step: u64,
    pub(super) seed: u32,
    /// At a steady start's step, the span of births it starts with, s.
    pub(super) steady: f32,
}

pub(super) struct Sim {
    pub(super) started: bool,
    /// Added to the step numbers the random numbers are drawn from
    /// ([`EffectsPass::restart`]; 0 unless a sample sets it).
    pub(super) seed: u32,
    /// Time of step 0, s.
    pub(super) epoch: f64,
    /// Steps done.
    pub(super) steps: u64,
    pub(super) last_time: f64,
    /// The rain detail it started at (full: every drop a particle).
    pub(super) full: bool,
}

/// A rain layer's pipelines: its draw, the layout of the scene depth it
/// reads, and its count of the drops it stands for.
pub(super) struct Layer {
    pub(super) draw: wgpu::RenderPipeline,
    pub(super) depth: wgpu::BindGroupLayout,
    pub(super) count: wgpu::ComputePipeline,
}

/// What a lens effect adds to an effect: its frame sums, its merge stage
/// and its draw's group over the copy of the frame it refracts.
pub(super) struct LensParts {
    pub(super) state: wgpu::Buffer,
    /// The merge stage's pipelines ([`fx::LENS_MERGE_ENTRIES`]; none where
    /// drops do not merge).
    pub(super) merge: Vec<wgpu::ComputePipeline>,
    pub(super) draw_layout: wgpu::BindGroupLayout,
    pub(super) draw_group: Option<wgpu::BindGroup>,
}

pub(super) struct Effect {
    pub(super) name: String,
    pub(super) interface: EffectInterface,
    /// The module's whole interface (its parameter block).
    pub(super) module_interface: Interface,
    pub(super) params: Option<wgpu::Buffer>,
    pub(super) spawn: wgpu::ComputePipeline,
    pub(super) initialize: wgpu::ComputePipeline,
    pub(super) update: wgpu::ComputePipeline,
    pub(super) scan: wgpu::ComputePipeline,
    pub(super) compact: wgpu::ComputePipeline,
    pub(super) event_scan: wgpu::ComputePipeline,
    pub(super) event_compact: wgpu::ComputePipeline,
    pub(super) draw: wgpu::RenderPipeline,
    pub(super) frames: wgpu::Buffer,
    pub(super) frame_group: wgpu::BindGroup,
    pub(super) params_group: wgpu::BindGroup,
    pub(super) storage_group: wgpu::BindGroup,
    pub(super) draw_group: wgpu::BindGroup,
    pub(super) particles: wgpu::Buffer,
    pub(super) state: wgpu::Buffer,
    /// Its draw items (the lens draw's group binds them at the targets).
    pub(super) draws: wgpu::Buffer,
    pub(super) indirect: wgpu::Buffer,
    pub(super) dispatch: wgpu::Buffer,
    pub(super) groups: wgpu::Buffer,
    /// The events raised at the last step, compacted.
    pub(super) events: wgpu::Buffer,
    /// Whether an effect spawns on this one's events (then each step
    /// gathers them).
    pub(super) gather_events: bool,
    /// Where its events are drops landing on the ripples (update's
    /// `landings`): their bindings and the ring of their step uniforms.
    pub(super) landing: Option<(wgpu::BindGroup, wgpu::Buffer)>,
    /// The rain layer's draw and its scene-depth layout, where the module
    /// has one; its group, once bound to the targets.
    pub(super) layer: Option<Layer>,
    pub(super) layer_group: Option<wgpu::BindGroup>,
    /// The layer's pixels per side at the bound targets' size.
    pub(super) layer_factor: u32,
    /// Its lens parts, where it is a camera effect.
    pub(super) lens: Option<LensParts>,
    pub(super) sim: Mutex<Sim>,
}

pub(crate) const TONEMAP: &str = include_str!("tonemap.wgsl");

pub(super) fn buffer_entry(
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

pub(super) fn storage(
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
