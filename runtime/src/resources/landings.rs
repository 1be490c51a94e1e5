//! Drops an effect draws, landing on the rain-ripple tile.
//!
//! An effect whose update context sets `landings: ripples` (the built-in
//! rain) raises an event where a drop hits something. After each of its
//! steps, [`Landings`] takes the events on the road (below
//! [`ROAD_HEIGHT_M`]) inside one tile-aligned square of the ripple tile's
//! side ahead of the camera ([`ripple_window`]) into the frame's list, with
//! the water step the effect's step ends in and the push of the drop's
//! diameter and speed. The water pass then strikes the tile with them at
//! their steps, in place of as many of its seeded drops (the tile is struck
//! at the weather's flux either way; where more drops land than are seeded,
//! the rest are set against later steps). The tile's square under the drops
//! lies on the tile's own grid, so the ring of a drawn drop spreads where it
//! landed (at the `water.ripples` node's tile scale 1).
//!
//! The effects simulate before the water each frame (the renderer prepares
//! them first), so a frame's landings reach the same frame's water steps.

use crate::gpu::Gpu;
use bytemuck::{Pod, Zeroable};

/// Most landings one frame takes: a frame with more (a long gap between
/// frames under heavy rain) takes none, and its seeded drops strike alone
/// (which landings would be kept is not deterministic).
pub const MAX_LANDINGS: u64 = 32768;
/// Most water steps of one frame that landings strike (steps past them get
/// their seeded drops alone).
pub const MAX_PLANNED_STEPS: usize = 4096;
/// Highest landing that strikes the ripples, m above the road (the kerbs
/// and pavements, not the cars).
pub const ROAD_HEIGHT_M: f32 = 0.25;
/// How far ahead of the camera the square the drops strike lies, m.
pub const WINDOW_AHEAD_M: f32 = 3.0;
/// Threads of `cs_land` (landings.wgsl: `LAND_THREADS`), in workgroups of 64.
const LAND_GROUPS: u32 = 16;
const HEADER_BYTES: u64 = 32;
const RECORD_BYTES: u64 = 32;
/// Bytes between two landing-step uniforms (the dynamic-offset alignment).
pub(crate) const STEP_SLOT: u64 = 256;

/// The effect state's word holding its last step's events (`EffectState`
/// of the effect contract; landings.wgsl: `EVENTS_WORD`).
pub const EVENTS_WORD: u32 = 6;

pub(crate) const STRUCTS: &str = include_str!("landing.wgsl");
const SHADER: &str = include_str!("landings.wgsl");

/// The uniform of one effect step's landings (`LandingStep` of
/// landings.wgsl).
#[repr(C)]
#[derive(Debug, Clone, Copy, Pod, Zeroable, PartialEq)]
pub struct LandingStep {
    pub window: [f32; 4],
    pub drop: [f32; 4],
    pub step: [i32; 4],
}

/// A landing the water took: where the drop landed, where on the tile
/// (cells), how hard, and the absolute water step it struck.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LandingRecord {
    /// Where the drop landed (x, z), m.
    pub position: [f32; 2],
    pub cell: [f32; 2],
    pub push_mm: f32,
    pub radius_cells: f32,
    pub step: i64,
}

/// What the water tells an effect's step of its landings this frame.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LandingFeed {
    /// The square struck: corner (x, z), side m, cells per side.
    pub window: [f32; 4],
    /// Push of a 2 mm drop at its terminal speed (mm), its d^3 v^2, the
    /// cell side (mm), the highest landing (m).
    pub drop: [f32; 4],
    /// Water steps a second.
    pub step_hz: u32,
    /// The first water step of the frame: the landings of effect steps
    /// that end before it are not taken.
    pub first_step: i64,
}

impl LandingFeed {
    /// The uniform of an effect step that ends at `end_s`: the water step
    /// it ends in; `None` for a step before the frame's water steps (an
    /// effect's prewarm longer than the water's).
    pub fn step(&self, end_s: f64) -> Option<LandingStep> {
        let k = (end_s * self.step_hz as f64 + 1e-6).floor();
        (k >= (self.first_step - 2) as f64).then(|| LandingStep {
            window: self.window,
            drop: self.drop,
            step: [k.clamp(i32::MIN as f64, i32::MAX as f64) as i32, 0, 0, 0],
        })
    }
}

/// Where the square of the ripple tile that drawn drops strike lies for a
/// camera: the tile (of side `side`, on its own grid from the origin) under
/// the road point [`WINDOW_AHEAD_M`] ahead of the camera, or under the
/// camera where it looks straight down.
pub fn ripple_window(camera: &crate::scene::Camera, side: f32) -> [f32; 2] {
    let at = camera.ground_ahead(WINDOW_AHEAD_M);
    let side = side.max(1e-3);
    [(at.x / side).floor() * side, (at.y / side).floor() * side]
}

/// The frame's list of landings, shared by the effects (which fill it) and
/// the water (which plans and strikes them), and the pipelines that do it.
#[derive(Clone)]
pub struct Landings {
    /// Header (count, surplus, taken, first, steps, 0, 0, 0) and records.
    pub(crate) list: wgpu::Buffer,
    append_layout: wgpu::BindGroupLayout,
    append: wgpu::ComputePipeline,
    plan_layout: wgpu::BindGroupLayout,
    plan_count: wgpu::ComputePipeline,
    plan_carry: wgpu::ComputePipeline,
}

fn entry(binding: u32, ty: wgpu::BufferBindingType, dynamic: bool) -> wgpu::BindGroupLayoutEntry {
    wgpu::BindGroupLayoutEntry {
        binding,
        visibility: wgpu::ShaderStages::COMPUTE,
        ty: wgpu::BindingType::Buffer {
            ty,
            has_dynamic_offset: dynamic,
            min_binding_size: None,
        },
        count: None,
    }
}

fn buffer(binding: u32, b: &wgpu::Buffer) -> wgpu::BindGroupEntry<'_> {
    wgpu::BindGroupEntry {
        binding,
        resource: b.as_entire_binding(),
    }
}

/// The per-step buffers of a frame's plan, owned by the water pass.
pub(crate) struct Plan {
    /// Per planned step: seeded drops left out, landings, seeded drops, 0.
    pub plan: wgpu::Buffer,
    /// Per planned step: the workgroups of its landings' dispatch.
    pub args: wgpu::Buffer,
    /// The frame's first water step and the steps planned.
    pub frame: wgpu::Buffer,
    group: wgpu::BindGroup,
}

impl Landings {
    pub fn new(gpu: &Gpu) -> Result<Landings, crate::gpu::RenderError> {
        let device = &gpu.device;
        gpu.checked("the ripples' landings", || {
            use wgpu::BufferBindingType::{Storage, Uniform};
            let list = device.create_buffer(&wgpu::BufferDescriptor {
                label: Some("landings"),
                size: HEADER_BYTES + MAX_LANDINGS * RECORD_BYTES,
                usage: wgpu::BufferUsages::STORAGE
                    | wgpu::BufferUsages::COPY_DST
                    | wgpu::BufferUsages::COPY_SRC,
                mapped_at_creation: false,
            });
            let append_layout = device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
                label: Some("landings of an effect"),
                entries: &[
                    entry(0, Uniform, true),
                    entry(1, Storage { read_only: true }, false),
                    entry(2, Storage { read_only: true }, false),
                    entry(3, Storage { read_only: false }, false),
                ],
            });
            let plan_layout = device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
                label: Some("landings' plan"),
                entries: &[
                    entry(3, Storage { read_only: false }, false),
                    entry(4, Storage { read_only: false }, false),
                    entry(5, Storage { read_only: false }, false),
                    entry(6, Uniform, false),
                ],
            });
            let module = crate::gpu::module(device, "landings", format!("{STRUCTS}{SHADER}"));
            let compute = |layout: &wgpu::BindGroupLayout, entry: &str| {
                let pl = device.create_pipeline_layout(&wgpu::PipelineLayoutDescriptor {
                    label: Some("landings"),
                    bind_group_layouts: &[Some(layout)],
                    immediate_size: 0,
                });
                device.create_compute_pipeline(&wgpu::ComputePipelineDescriptor {
                    label: Some(entry),
                    layout: Some(&pl),
                    module: &module,
                    entry_point: Some(entry),
                    compilation_options: Default::default(),
                    cache: None,
                })
            };
            Landings {
                append: compute(&append_layout, "cs_land"),
                plan_count: compute(&plan_layout, "cs_plan_count"),
                plan_carry: compute(&plan_layout, "cs_plan_carry"),
                list,
                append_layout,
                plan_layout,
            }
        })
    }

    /// The bindings of an effect's landings: its step uniforms (a ring of
    /// `slots`), its events and its state.
    pub(crate) fn effect_group(
        &self,
        device: &wgpu::Device,
        events: &wgpu::Buffer,
        state: &wgpu::Buffer,
        slots: usize,
    ) -> (wgpu::BindGroup, wgpu::Buffer) {
        let steps = device.create_buffer(&wgpu::BufferDescriptor {
            label: Some("landing steps"),
            size: STEP_SLOT * slots as u64,
            usage: wgpu::BufferUsages::UNIFORM | wgpu::BufferUsages::COPY_DST,
            mapped_at_creation: false,
        });
        let group = device.create_bind_group(&wgpu::BindGroupDescriptor {
            label: Some("landings of an effect"),
            layout: &self.append_layout,
            entries: &[
                wgpu::BindGroupEntry {
                    binding: 0,
                    resource: wgpu::BindingResource::Buffer(wgpu::BufferBinding {
                        buffer: &steps,
                        offset: 0,
                        size: wgpu::BufferSize::new(std::mem::size_of::<LandingStep>() as u64),
                    }),
                },
                buffer(1, events),
                buffer(2, state),
                buffer(3, &self.list),
            ],
        });
        (group, steps)
    }

    /// Takes the landings of the effect step just encoded (its events
    /// gathered) into the list.
    pub(crate) fn encode_append(
        &self,
        pass: &mut wgpu::ComputePass<'_>,
        group: &wgpu::BindGroup,
        slot: u32,
    ) {
        pass.set_pipeline(&self.append);
        pass.set_bind_group(0, group, &[slot * STEP_SLOT as u32]);
        pass.dispatch_workgroups(LAND_GROUPS, 1, 1);
    }

    /// Starts the frame's list (its landings; the carried surplus stays).
    pub(crate) fn encode_start(&self, enc: &mut wgpu::CommandEncoder) {
        enc.clear_buffer(&self.list, 0, Some(4));
    }

    /// Starts over: no surplus carried.
    pub(crate) fn encode_restart(&self, enc: &mut wgpu::CommandEncoder) {
        enc.clear_buffer(&self.list, 4, Some(4));
    }

    /// The water's per-step plan buffers.
    pub(crate) fn plan(&self, device: &wgpu::Device) -> Plan {
        let make = |label, size: u64, usage| {
            device.create_buffer(&wgpu::BufferDescriptor {
                label: Some(label),
                size,
                usage: usage | wgpu::BufferUsages::COPY_DST,
                mapped_at_creation: false,
            })
        };
        let steps = MAX_PLANNED_STEPS as u64 * 16;
        let plan = make("landing plan", steps, wgpu::BufferUsages::STORAGE);
        let args = make(
            "landing dispatches",
            steps,
            wgpu::BufferUsages::STORAGE | wgpu::BufferUsages::INDIRECT,
        );
        let frame = make("landing plan frame", 16, wgpu::BufferUsages::UNIFORM);
        let group = device.create_bind_group(&wgpu::BindGroupDescriptor {
            label: Some("landings' plan"),
            layout: &self.plan_layout,
            entries: &[
                buffer(3, &self.list),
                buffer(4, &plan),
                buffer(5, &args),
                buffer(6, &frame),
            ],
        });
        Plan {
            plan,
            args,
            frame,
            group,
        }
    }

    /// Plans the frame's water steps from `first` on: writes each step's
    /// seeded drops, then counts each step's landings and sets how many
    /// seeded drops each leaves out.
    pub(crate) fn encode_plan(
        &self,
        gpu: &Gpu,
        enc: &mut wgpu::CommandEncoder,
        plan: &Plan,
        first: i64,
        seeded: &[u32],
    ) {
        let n = seeded.len().min(MAX_PLANNED_STEPS);
        let words: Vec<u32> = seeded[..n].iter().flat_map(|&s| [0, 0, s, 0]).collect();
        if !words.is_empty() {
            gpu.queue
                .write_buffer(&plan.plan, 0, bytemuck::cast_slice(&words));
        }
        let frame = [
            first.clamp(i32::MIN as i64, i32::MAX as i64) as i32,
            n as i32,
            0,
            0,
        ];
        gpu.queue
            .write_buffer(&plan.frame, 0, bytemuck::cast_slice(&frame));
        let mut c = enc.begin_compute_pass(&wgpu::ComputePassDescriptor {
            label: Some("landing plan"),
            timestamp_writes: None,
        });
        c.set_bind_group(0, &plan.group, &[]);
        c.set_pipeline(&self.plan_count);
        c.dispatch_workgroups(4, 1, 1);
        c.set_pipeline(&self.plan_carry);
        c.dispatch_workgroups(1, 1, 1);
    }

    /// The landings of the last frame the water planned, with the water
    /// step each strikes (those that strike none left out).
    pub(crate) fn records(&self, gpu: &Gpu) -> Result<Vec<LandingRecord>, crate::gpu::RenderError> {
        let head = crate::gpu::read_buffer(gpu, &self.list, HEADER_BYTES)?;
        let words: &[u32] = bytemuck::cast_slice(&head);
        let (taken, first, steps) = (words[2] as u64, words[3] as i32, words[4] as i32);
        let bytes = crate::gpu::read_buffer(
            gpu,
            &self.list,
            HEADER_BYTES + taken.min(MAX_LANDINGS) * RECORD_BYTES,
        )?;
        let slot = |k: i32| {
            if steps <= 0 || k < first - 2 || k > first + steps + 1 {
                None
            } else {
                Some((k - first).clamp(0, steps - 1))
            }
        };
        Ok(bytes[HEADER_BYTES as usize..]
            .chunks_exact(RECORD_BYTES as usize)
            .filter_map(|r| {
                let f: &[f32] = bytemuck::cast_slice(&r[..16]);
                let k = i32::from_le_bytes([r[16], r[17], r[18], r[19]]);
                let world = |i: usize| f32::from_le_bytes([r[i], r[i + 1], r[i + 2], r[i + 3]]);
                slot(k).map(|j| LandingRecord {
                    position: [world(20), world(24)],
                    cell: [f[0], f[1]],
                    push_mm: f[2],
                    radius_cells: f[3],
                    step: first as i64 + j as i64,
                })
            })
            .collect())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rainforge_codegen::effect_contract as fx;

    /// The landings read the effects' events and state by the contract's
    /// layout: the events' records field by field, and the word of the
    /// state that counts them.
    #[test]
    fn landings_read_the_effect_contracts_layout() {
        let ours = format!("{STRUCTS}{SHADER}");
        assert!(ours.contains(&format!("const EVENTS_WORD: u32 = {EVENTS_WORD}u;")));
        let (size, members) = crate::frame::uniforms::tests::naga_layout(&ours, "LandingEvent");
        assert_eq!(size, fx::EVENT_STRIDE);
        let effect = crate::passes::effects::tests::contract_module();
        let (size, theirs) = crate::frame::uniforms::tests::naga_layout(&effect, "EventRecord");
        assert_eq!(size, fx::EVENT_STRIDE);
        assert_eq!(members, theirs);
        let (_, state) = crate::frame::uniforms::tests::naga_layout(&effect, "EffectState");
        let events = state.iter().find(|(n, _)| n == "events").unwrap();
        assert_eq!(events.1, 4 * EVENTS_WORD);
    }
}
