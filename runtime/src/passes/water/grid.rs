//! One simulation grid (the ripples' tile or the puddle waves' section):
//! its height fields, impulses, uniforms and the dispatches of a step.

use super::parts::*;

pub(super) struct GridSim {
    pub(super) name: &'static str,
    pub(super) grid: Grid,
    pub(super) periodic: bool,
    /// The heights before and now: step s (counted from the simulation's
    /// first) reads `state[s % 2]` and overwrites `state[(s + 1) % 2]`,
    /// which held the heights before, with the next ones.
    pub(super) state: [wgpu::Buffer; 2],
    pub(super) impulse: wgpu::Buffer,
    pub(super) impacts: wgpu::Buffer,
    pub(super) mask: wgpu::Buffer,
    pub(super) uniforms: wgpu::Buffer,
    /// `groups[j]` reads `state[j]` and writes `state[1 - j]`.
    pub(super) groups: [wgpu::BindGroup; 2],
    pub(super) _texture: wgpu::Texture,
    pub(super) view: wgpu::TextureView,
}

impl GridSim {
    pub(super) fn new(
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

    pub(super) fn cells(&self) -> u32 {
        self.grid.grid
    }

    /// One step uniform.
    pub(super) fn step_bytes(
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

    pub(super) fn encode_step(
        &self,
        enc: &mut wgpu::CommandEncoder,
        pass: &StepPipelines,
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
            c.set_pipeline(pass.impacts);
            c.dispatch_workgroups(impacts.div_ceil(64), 1, 1);
        }
        if let Some(j) = planned {
            c.set_pipeline(pass.land);
            c.dispatch_workgroups_indirect(pass.plan_args, j as u64 * 16);
        }
        c.set_pipeline(pass.step);
        let g = self.cells().div_ceil(8);
        c.dispatch_workgroups(g, g, 1);
    }

    pub(super) fn encode_pack(
        &self,
        enc: &mut wgpu::CommandEncoder,
        pass: &StepPipelines,
        parity: usize,
    ) {
        let mut c = enc.begin_compute_pass(&wgpu::ComputePassDescriptor {
            label: Some("water maps"),
            timestamp_writes: None,
        });
        let offset = (STEPS_PER_SUBMIT as u64 * SLOT) as u32;
        c.set_bind_group(0, &self.groups[parity], &[offset]);
        c.set_pipeline(pass.pack);
        let g = self.cells().div_ceil(8);
        c.dispatch_workgroups(g, g, 1);
    }

    pub(super) fn clear(&self, enc: &mut wgpu::CommandEncoder) {
        for b in [&self.state[0], &self.state[1], &self.impulse] {
            enc.clear_buffer(b, 0, None);
        }
    }
}
