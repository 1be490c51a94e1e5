//! An effect's buffers, bind groups and pipelines, built from its module.

use super::parts::*;

pub(super) fn build(
    gpu: &Gpu,
    m: &EffectModule,
    before: &[Effect],
    rain_map: &crate::resources::rain_map::RainMap,
) -> Result<Effect, RenderError> {
    let device = &gpu.device;
    let Some(interface) = m.interface.effect.clone() else {
        return Err(RenderError::Material(format!(
            "effect {:?}: the module is not an effect (its interface has no effect part)",
            m.name
        )));
    };
    check_budget(gpu, m, &interface)?;
    let particle_bytes = interface.capacity as u64 * fx::PARTICLE_STRIDE as u64;
    let draw_bytes = interface.capacity as u64 * fx::DRAW_ITEM_STRIDE as u64;
    let source = event_source(m, &interface, before)?;
    let scopes = gpu.scopes();
    let module = device.create_shader_module(wgpu::ShaderModuleDescriptor {
        label: Some("effect"),
        source: wgpu::ShaderSource::Wgsl(m.wgsl.as_str().into()),
    });
    let lens = interface.space == "lens";
    let merge = lens && interface.merge;
    if merge && interface.capacity > fx::LENS_MERGE_CAPACITY {
        return Err(RenderError::Material(format!(
            "effect {:?}: node #{} (effect.spawn): drops that merge (lens.merge) keep at most {} particles; its budget is {}",
            m.name,
            interface.spawn_node,
            fx::LENS_MERGE_CAPACITY,
            interface.capacity
        )));
    }
    let [frame_layout, params_layout, storage_layout, draw_layout] =
        layouts(device, m, source.is_some(), lens, merge);
    let lens_draw_layout = lens.then(|| lens_draw_layout(device));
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
    let [map_projection, map_depth] = rain_map.bindings();
    let frame_group = device.create_bind_group(&wgpu::BindGroupDescriptor {
        label: Some("effect frame"),
        layout: &frame_layout,
        entries: &[
            wgpu::BindGroupEntry {
                binding: 0,
                resource: wgpu::BindingResource::Buffer(wgpu::BufferBinding {
                    buffer: &frames,
                    offset: 0,
                    size: std::num::NonZeroU64::new(
                        std::mem::size_of::<EffectFrameUniform>() as u64
                    ),
                }),
            },
            map_projection,
            map_depth,
        ],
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
    // its sums, then the merge grid's cells
    let lens_state = storage(
        device,
        "lens state",
        fx::LENS_STATE_SIZE + (fx::LENS_GRID * fx::LENS_GRID * 4) as u64,
        wgpu::BufferUsages::COPY_SRC,
    );
    let lens_merges = storage(
        device,
        "lens merges",
        interface.capacity as u64 * fx::LENS_MERGE_STRIDE as u64,
        wgpu::BufferUsages::empty(),
    );
    if lens {
        bound.push((fx::LENS_STATE_BINDING, &lens_state));
    }
    if merge {
        bound.push((fx::LENS_MERGES_BINDING, &lens_merges));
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
    let Pipelines {
        spawn,
        initialize,
        update,
        scan,
        compact,
        event_scan,
        event_compact,
        draw,
    } = pipelines(
        device,
        &module,
        [
            &frame_layout,
            &params_layout,
            &storage_layout,
            lens_draw_layout.as_ref().unwrap_or(&draw_layout),
        ],
        &interface,
    );
    let lens = lens_draw_layout.map(|draw_layout| {
        let layout = device.create_pipeline_layout(&wgpu::PipelineLayoutDescriptor {
            label: Some("lens merge"),
            bind_group_layouts: &[
                Some(&frame_layout),
                Some(&params_layout),
                Some(&storage_layout),
            ],
            immediate_size: 0,
        });
        let merge = if merge {
            fx::LENS_MERGE_ENTRIES
                .iter()
                .map(|entry| {
                    device.create_compute_pipeline(&wgpu::ComputePipelineDescriptor {
                        label: Some("lens merge"),
                        layout: Some(&layout),
                        module: &module,
                        entry_point: Some(entry),
                        compilation_options: Default::default(),
                        cache: None,
                    })
                })
                .collect()
        } else {
            Vec::new()
        };
        LensParts {
            state: lens_state,
            merge,
            draw_layout,
            draw_group: None,
        }
    });
    let layer = (interface.layer_slices > 0).then(|| {
        let (draw, depth) = layer_pipeline(device, &module, &frame_layout, &params_layout);
        let layout = device.create_pipeline_layout(&wgpu::PipelineLayoutDescriptor {
            label: Some("rain layer count"),
            bind_group_layouts: &[
                Some(&frame_layout),
                Some(&params_layout),
                Some(&storage_layout),
            ],
            immediate_size: 0,
        });
        let count = device.create_compute_pipeline(&wgpu::ComputePipelineDescriptor {
            label: Some("rain layer count"),
            layout: Some(&layout),
            module: &module,
            entry_point: Some(fx::LAYER_COUNT_ENTRY),
            compilation_options: Default::default(),
            cache: None,
        });
        Layer { draw, depth, count }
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
        draws,
        indirect,
        dispatch,
        groups,
        events,
        gather_events: false,
        landing: None,
        layer,
        layer_group: None,
        layer_factor: 1,
        lens,
        sim: Mutex::new(Sim {
            started: false,
            seed: 0,
            epoch: 0.0,
            steps: 0,
            last_time: 0.0,
            full: false,
        }),
    })
}

/// The budget against what the adapter can bind: refused naming the
/// effect and its spawn node.
fn check_budget(
    gpu: &Gpu,
    m: &EffectModule,
    interface: &EffectInterface,
) -> Result<(), RenderError> {
    let device = &gpu.device;
    let limits = device.limits();
    let particle_bytes = interface.capacity as u64 * fx::PARTICLE_STRIDE as u64;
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
    Ok(())
}

/// The effect whose events spawn particles here: one before it, stepping
/// at the same rate, that raises events.
fn event_source<'e>(
    m: &EffectModule,
    interface: &EffectInterface,
    before: &'e [Effect],
) -> Result<Option<&'e Effect>, RenderError> {
    Ok(match &interface.events_of {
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
    })
}

/// The compute pipelines of an effect's entry points and its draw.
struct Pipelines {
    spawn: wgpu::ComputePipeline,
    initialize: wgpu::ComputePipeline,
    update: wgpu::ComputePipeline,
    scan: wgpu::ComputePipeline,
    compact: wgpu::ComputePipeline,
    event_scan: wgpu::ComputePipeline,
    event_compact: wgpu::ComputePipeline,
    draw: wgpu::RenderPipeline,
}

/// The pipelines over the effect's frame, parameter, storage and draw
/// layouts.
fn pipelines(
    device: &wgpu::Device,
    module: &wgpu::ShaderModule,
    [frame_layout, params_layout, storage_layout, draw_layout]: [&wgpu::BindGroupLayout; 4],
    interface: &EffectInterface,
) -> Pipelines {
    let compute_layout = device.create_pipeline_layout(&wgpu::PipelineLayoutDescriptor {
        label: Some("effect compute"),
        bind_group_layouts: &[
            Some(frame_layout),
            Some(params_layout),
            Some(storage_layout),
        ],
        immediate_size: 0,
    });
    let compute = |entry: &str| {
        device.create_compute_pipeline(&wgpu::ComputePipelineDescriptor {
            label: Some("effect"),
            layout: Some(&compute_layout),
            module,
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
        bind_group_layouts: &[Some(frame_layout), Some(params_layout), Some(draw_layout)],
        immediate_size: 0,
    });
    let targets = premultiplied(device);
    // a lens effect draws over the whole frame, in front of everything
    let lens = interface.space == "lens";
    let draw = device.create_render_pipeline(&wgpu::RenderPipelineDescriptor {
        label: Some("effect draw"),
        layout: Some(&render_layout),
        vertex: wgpu::VertexState {
            module,
            entry_point: Some(interface.vertex.as_str()),
            compilation_options: Default::default(),
            buffers: &[],
        },
        primitive: wgpu::PrimitiveState::default(),
        depth_stencil: if lens {
            None
        } else {
            crate::gpu::depth_state(false, wgpu::CompareFunction::Less)
        },
        multisample: Default::default(),
        fragment: Some(wgpu::FragmentState {
            module,
            entry_point: Some(interface.fragment.as_str()),
            compilation_options: Default::default(),
            targets: &targets,
        }),
        multiview_mask: None,
        cache: None,
    });
    Pipelines {
        spawn,
        initialize,
        update,
        scan,
        compact,
        event_scan,
        event_compact,
        draw,
    }
}

/// The premultiplied blend of the effects' draws: radiance into the HDR
/// target; its alpha (1 where the lighting wrote it) keeps what the
/// effects let through of the scene behind them, the product of their
/// (1 - opacity), which the rain's opacity label reads.
pub(super) fn premultiplied(device: &wgpu::Device) -> [Option<wgpu::ColorTargetState>; 1] {
    [Some(wgpu::ColorTargetState {
        format: crate::targets::hdr(device),
        blend: Some(wgpu::BlendState {
            color: wgpu::BlendComponent {
                src_factor: wgpu::BlendFactor::One,
                dst_factor: wgpu::BlendFactor::OneMinusSrcAlpha,
                operation: wgpu::BlendOperation::Add,
            },
            alpha: wgpu::BlendComponent {
                src_factor: wgpu::BlendFactor::Zero,
                dst_factor: wgpu::BlendFactor::OneMinusSrcAlpha,
                operation: wgpu::BlendOperation::Add,
            },
        }),
        write_mask: wgpu::ColorWrites::ALL,
    })]
}

/// A rain layer's full-screen draw (over the frame, parameter and scene
/// depth groups), blended as the particles are, and its depth's layout.
fn layer_pipeline(
    device: &wgpu::Device,
    module: &wgpu::ShaderModule,
    frame_layout: &wgpu::BindGroupLayout,
    params_layout: &wgpu::BindGroupLayout,
) -> (wgpu::RenderPipeline, wgpu::BindGroupLayout) {
    let depth_layout = device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
        label: Some("rain layer depth"),
        entries: &[crate::gpu::texture_entry(
            fx::LAYER_DEPTH_BINDING,
            wgpu::TextureSampleType::Float { filterable: false },
        )],
    });
    let pipeline = crate::gpu::pipeline(
        device,
        crate::gpu::PipelineSpec {
            label: "rain layer",
            module,
            vs: fx::LAYER_VERTEX_ENTRY,
            fs: fx::LAYER_FRAGMENT_ENTRY,
            buffers: &[],
            layouts: &[Some(frame_layout), Some(params_layout), Some(&depth_layout)],
            targets: &premultiplied(device),
            depth: None,
        },
    );
    (pipeline, depth_layout)
}

/// The bind group layouts of an effect: its frame uniform, its parameter
/// block, its storage (with the storage of the effect it spawns on, if
/// any) and its draw items.
fn layouts(
    device: &wgpu::Device,
    m: &EffectModule,
    spawns_on_events: bool,
    lens: bool,
    merge: bool,
) -> [wgpu::BindGroupLayout; 4] {
    let all =
        wgpu::ShaderStages::COMPUTE | wgpu::ShaderStages::VERTEX | wgpu::ShaderStages::FRAGMENT;
    let rw = wgpu::BufferBindingType::Storage { read_only: false };
    let frame_layout = device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
        label: Some("effect frame"),
        entries: &{
            let [a, b] = crate::resources::rain_map::layout_entries(all);
            [
                buffer_entry(0, all, wgpu::BufferBindingType::Uniform, true),
                a,
                b,
            ]
        },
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
    if spawns_on_events {
        let ro = wgpu::BufferBindingType::Storage { read_only: true };
        for b in [fx::SOURCE_EVENTS_BINDING, fx::SOURCE_STATE_BINDING] {
            storage_entries.push(buffer_entry(b, wgpu::ShaderStages::COMPUTE, ro, false));
        }
    }
    if lens {
        storage_entries.push(buffer_entry(
            fx::LENS_STATE_BINDING,
            wgpu::ShaderStages::COMPUTE,
            rw,
            false,
        ));
    }
    if merge {
        storage_entries.push(buffer_entry(
            fx::LENS_MERGES_BINDING,
            wgpu::ShaderStages::COMPUTE,
            rw,
            false,
        ));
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
    [frame_layout, params_layout, storage_layout, draw_layout]
}

/// A lens draw's group: its draw items, the copy of the frame it refracts
/// and that copy's sampler.
fn lens_draw_layout(device: &wgpu::Device) -> wgpu::BindGroupLayout {
    device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
        label: Some("lens draw"),
        entries: &[
            buffer_entry(
                fx::DRAW_BINDING,
                wgpu::ShaderStages::VERTEX,
                wgpu::BufferBindingType::Storage { read_only: true },
                false,
            ),
            crate::gpu::texture_entry(
                fx::LENS_SCENE_BINDING,
                wgpu::TextureSampleType::Float { filterable: true },
            ),
            wgpu::BindGroupLayoutEntry {
                binding: fx::LENS_SAMPLER_BINDING,
                visibility: wgpu::ShaderStages::FRAGMENT,
                ty: wgpu::BindingType::Sampler(wgpu::SamplerBindingType::Filtering),
                count: None,
            },
        ],
    })
}
