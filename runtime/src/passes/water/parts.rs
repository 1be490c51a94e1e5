//! What the water pass's parts share: the names, limits and layouts of the
//! simulations, and the pipelines a grid's step runs. Below the pass and
//! its grids, impacts and steps.

pub(super) use super::super::{FrameContext, Pass, Resource};
pub(super) use crate::gpu::{Gpu, RenderError};
pub(super) use crate::scene::traffic::CarSpec;
pub(super) use rainforge_presets::water::{Grid, WaterSim};
pub(super) use std::sync::Mutex;

/// The name of the rain-ripple simulation (as compiled interfaces list it).
pub const RIPPLES: &str = rainforge_codegen::SIMULATIONS[0].0;
/// The name of the puddle-wave simulation.
pub const WAVES: &str = rainforge_codegen::SIMULATIONS[1].0;
/// Seconds of water simulated before the first frame.
pub const PREWARM_S: f64 = 1.0;
/// Most impacts of one step (a cloudburst on a 2 x 2 m tile has ~1,300 at
/// 60 steps a second).
pub const MAX_IMPACTS_PER_STEP: usize = 4096;
/// Most wheels that push waves.
pub const MAX_WHEELS: usize = 64;
pub(super) const STEPS_PER_SUBMIT: usize = 64;
/// Bytes of one step uniform (`Step` of water.wgsl), and between two in the
/// ring (a multiple of the dynamic-offset alignment).
pub(super) const STEP_BYTES: usize = 64 + 2 * MAX_WHEELS * 16;
pub(super) const SLOT: u64 = 2304;
/// Samples along each side of the waves' water mask (the material's water
/// depth, evaluated on the CPU).
pub(super) const MASK_SAMPLES: usize = 64;
/// Depth of the crater a 2 mm drop pushes, mm (strength 1): about its
/// diameter.
pub(super) const DROP_PUSH_MM: f32 = 2.5;
/// Share of the water under a tyre it pushes down per step at 10 m/s (up to
/// twice that at 20 m/s and above).
pub(super) const WHEEL_PUSH: f32 = 0.6;

pub(super) const SHADER: &str = include_str!("water.wgsl");
/// Bytes of the impacts' counters after the cells' pushes (all struck,
/// those of drawn drops, 2 spare).
pub(super) const COUNTER_BYTES: u64 = 16;
/// The plan of a step that landings do not strike.
pub(super) const NOT_PLANNED: [i32; 3] = [-1, 0, 0];

/// The pipelines a grid's step and pack run, and the landings' plan.
pub(super) struct StepPipelines<'a> {
    pub(super) impacts: &'a wgpu::ComputePipeline,
    pub(super) land: &'a wgpu::ComputePipeline,
    pub(super) step: &'a wgpu::ComputePipeline,
    pub(super) pack: &'a wgpu::ComputePipeline,
    pub(super) plan_args: &'a wgpu::Buffer,
}
