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

mod build;
mod draw;
mod offscreen;
mod simulate;

mod parts;

pub(crate) use parts::TONEMAP;
use parts::*;
pub use parts::{EffectModule, EffectStats, MAX_GAP_S, ParticleData};

/// The effects of a frame, as one pass: their steps, their draws into the
/// linear radiance, then the frame tone mapped again into the output (the
/// streaks of a drop are often a fraction of a level of an 8-bit image;
/// they add up in the HDR target, not in the output).
pub struct EffectsPass {
    effects: Vec<Effect>,
    cars: Vec<CarSpec>,
    /// The cars of an embedding's host at a time, instead of the scene's:
    /// where they are at each step, moved on by their velocities.
    pub(crate) host_cars: std::sync::Mutex<Option<(f32, Vec<crate::scene::traffic::CarState>)>>,
    /// The scene's fixed lights (street lamps).
    pub(crate) lights: Vec<crate::scene::Light>,
    tonemap: wgpu::RenderPipeline,
    tonemap_layout: wgpu::BindGroupLayout,
    tonemap_group: Option<wgpu::BindGroup>,
    /// The tone map's input in a labelled frame: the radiance before the
    /// effects.
    wet_group: Option<wgpu::BindGroup>,
    landings: crate::resources::landings::Landings,
    /// The lower resolutions effects are drawn at (one per factor used).
    offscreen: Vec<offscreen::Offscreen>,
    /// The frame the lens effects refract (a copy of the radiance after
    /// the world's effects), where there are lens effects; and its sampler.
    lens_scene: Option<(wgpu::Texture, wgpu::TextureView)>,
    lens_sampler: wgpu::Sampler,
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
        // the lens effects last: they refract the frame the world's made
        let lens = |m: &&EffectModule| {
            m.interface
                .effect
                .as_ref()
                .is_some_and(|e| e.space == "lens")
        };
        let ordered = modules
            .iter()
            .filter(|m| !lens(m))
            .chain(modules.iter().filter(lens));
        for m in ordered {
            let mut e = build::build(gpu, m, &effects, shared.rain_map)?;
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
                    crate::frame::COMMON,
                    crate::frame::FULLSCREEN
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
        let mut factors: Vec<u32> = effects
            .iter()
            .flat_map(|e| {
                // auto: half or quarter by the frame's height
                let layer: &[u32] = match (&e.layer, e.interface.layer_resolution) {
                    (None, _) => &[],
                    (Some(_), 0) => &[2, 4],
                    (Some(_), _) => std::slice::from_ref(&e.interface.layer_resolution),
                };
                std::iter::once(e.interface.resolution).chain(layer.iter().copied())
            })
            .filter(|&f| f > 1)
            .collect();
        factors.sort_unstable();
        factors.dedup();
        let offscreen = factors
            .into_iter()
            .map(|f| {
                gpu.checked("the off-screen particles' pipelines", || {
                    offscreen::Offscreen::new(shared.device, f)
                })
            })
            .collect::<Result<_, _>>()?;
        let lens_sampler = shared.device.create_sampler(&wgpu::SamplerDescriptor {
            label: Some("lens scene"),
            mag_filter: wgpu::FilterMode::Linear,
            min_filter: wgpu::FilterMode::Linear,
            ..Default::default()
        });
        Ok(EffectsPass {
            offscreen,
            lens_scene: None,
            lens_sampler,
            effects,
            cars: cars.to_vec(),
            host_cars: Default::default(),
            lights: lights.to_vec(),
            tonemap,
            tonemap_layout,
            tonemap_group: None,
            wet_group: None,
            landings: landings.clone(),
        })
    }

    /// Starts every effect again at the next frame (with its prewarm),
    /// its random numbers drawn from `seed`.
    pub fn restart(&self, seed: u64) {
        let mixed = (seed ^ (seed >> 32)) as u32;
        for e in &self.effects {
            if let Ok(mut s) = e.sim.lock() {
                s.started = false;
                s.seed = mixed.wrapping_mul(0x9E37_79B9);
            }
        }
    }

    /// How many of the effects are lens effects (the last ones, drawn
    /// over the frame the others made).
    pub fn lens_count(&self) -> usize {
        self.effects.iter().filter(|e| e.lens.is_some()).count()
    }

    /// The effects' names, in the order they are drawn: the world's, then
    /// the lens effects.
    pub fn names(&self) -> Vec<&str> {
        self.effects.iter().map(|e| e.name.as_str()).collect()
    }

    /// Reads each effect's figures back (waits for the GPU).
    pub fn stats(&self, gpu: &Gpu) -> Result<Vec<(String, EffectStats)>, RenderError> {
        let mut out = Vec::new();
        for e in &self.effects {
            let bytes = crate::gpu::read_buffer(gpu, &e.state, fx::STATE_SIZE as u64)?;
            let word =
                |i: usize| u32::from_le_bytes(bytes[4 * i..4 * i + 4].try_into().expect("4 bytes"));
            let steps = e.sim.lock().map(|s| s.steps).unwrap_or(0);
            let covered_fraction = match &e.lens {
                Some(l) => {
                    let b = crate::gpu::read_buffer(gpu, &l.state, fx::LENS_STATE_SIZE)?;
                    let units = u32::from_le_bytes(b[0..4].try_into().expect("4 bytes"));
                    Some((units as f64 * fx::LENS_COVER_UNIT) as f32)
                }
                None => None,
            };
            // before contract 4 a particle stands for one, and the
            // module counts neither
            let (represented, drawn) = if e.module_interface.contract_version >= 4 {
                (word(REPRESENTED_WORD), word(DRAWN_WORD))
            } else {
                (word(3), word(3))
            };
            out.push((
                e.name.clone(),
                EffectStats {
                    live: word(3),
                    represented,
                    drawn,
                    spawned_per_s: word(2) as f32 * e.interface.step_hz as f32,
                    events: word(6),
                    spawned: word(0),
                    steps,
                    from_events_per_s: word(7) as f32 * e.interface.step_hz as f32,
                    layer_drops: f32::from_bits(word(LAYER_DROPS_WORD)),
                    unseen_drops: f32::from_bits(word(UNSEEN_DROPS_WORD)),
                    covered_fraction,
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

/// What the effects' drawing reads.
pub const READS: &[Resource] = &[
    Resource::Particles,
    Resource::Depth,
    Resource::Hdr,
    Resource::Output,
];
/// What it writes: the particles blended over the radiance and the output,
/// and the labels' snapshot of the frame before each effect.
pub const WRITES: &[Resource] = &[Resource::Hdr, Resource::Output, Resource::LabelSnapshots];

impl Pass for EffectsPass {
    fn name(&self) -> &'static str {
        "effects"
    }
    fn reads(&self) -> &'static [Resource] {
        READS
    }
    fn writes(&self) -> &'static [Resource] {
        WRITES
    }
    // the systems step at a fixed rate before the frame is drawn
    fn prepare_reads(&self) -> &'static [Resource] {
        // drops stop on what the rain map holds
        &[Resource::RainMap]
    }
    fn prepare_writes(&self) -> &'static [Resource] {
        &[Resource::Landings, Resource::Particles]
    }
    fn prepare_name(&self) -> Option<&'static str> {
        Some("effect steps")
    }
    fn enabled(&self, state: &crate::frame::FrameState) -> bool {
        state.effects && !self.effects.is_empty()
    }
    fn prepare(&self, gpu: &Gpu, ctx: &FrameContext) -> Result<(), RenderError> {
        EffectsPass::prepare(self, gpu, ctx)
    }
    fn bind(&mut self, s: &super::Shared, t: &crate::targets::Targets) {
        // the layers' resolutions at this size, and the targets of the
        // resolutions drawn at it (an auto layer uses one of two)
        for e in &mut self.effects {
            e.layer_factor = fx::layer_factor(e.interface.layer_resolution, t.height);
        }
        for o in &mut self.offscreen {
            let used = self.effects.iter().any(|e| {
                e.interface.resolution == o.factor
                    || (e.layer.is_some() && e.layer_factor == o.factor)
            });
            if used {
                o.bind(s.device, t);
            } else {
                o.unbind();
            }
        }
        for e in &mut self.effects {
            // the scene's depth at the layer's resolution
            let depth = self
                .offscreen
                .iter()
                .find(|o| o.factor == e.layer_factor)
                .and_then(|o| o.depth())
                .unwrap_or(&t.depth);
            e.layer_group = e.layer.as_ref().map(|l| {
                s.device.create_bind_group(&wgpu::BindGroupDescriptor {
                    label: Some("rain layer depth"),
                    layout: &l.depth,
                    entries: &[wgpu::BindGroupEntry {
                        binding: fx::LAYER_DEPTH_BINDING,
                        resource: wgpu::BindingResource::TextureView(depth),
                    }],
                })
            });
        }
        // the copy of the frame the lens effects refract, at its size
        self.lens_scene = self.effects.iter().any(|e| e.lens.is_some()).then(|| {
            let texture = s.device.create_texture(&wgpu::TextureDescriptor {
                label: Some("lens scene"),
                size: wgpu::Extent3d {
                    width: t.width,
                    height: t.height,
                    depth_or_array_layers: 1,
                },
                mip_level_count: 1,
                sample_count: 1,
                dimension: wgpu::TextureDimension::D2,
                format: crate::targets::hdr(s.device),
                usage: wgpu::TextureUsages::TEXTURE_BINDING | wgpu::TextureUsages::COPY_DST,
                view_formats: &[],
            });
            let view = texture.create_view(&Default::default());
            (texture, view)
        });
        for e in &mut self.effects {
            let (Some(l), Some((_, view))) = (&mut e.lens, &self.lens_scene) else {
                continue;
            };
            l.draw_group = Some(s.device.create_bind_group(&wgpu::BindGroupDescriptor {
                label: Some("lens draw"),
                layout: &l.draw_layout,
                entries: &[
                    wgpu::BindGroupEntry {
                        binding: fx::DRAW_BINDING,
                        resource: e.draws.as_entire_binding(),
                    },
                    wgpu::BindGroupEntry {
                        binding: fx::LENS_SCENE_BINDING,
                        resource: wgpu::BindingResource::TextureView(view),
                    },
                    wgpu::BindGroupEntry {
                        binding: fx::LENS_SAMPLER_BINDING,
                        resource: wgpu::BindingResource::Sampler(&self.lens_sampler),
                    },
                ],
            }));
        }
        self.tonemap_group = Some(s.device.create_bind_group(&wgpu::BindGroupDescriptor {
            label: Some("tone map input"),
            layout: &self.tonemap_layout,
            entries: &[wgpu::BindGroupEntry {
                binding: 0,
                resource: wgpu::BindingResource::TextureView(&t.hdr),
            }],
        }));
        self.wet_group = t.labels.as_ref().map(|l| {
            s.device.create_bind_group(&wgpu::BindGroupDescriptor {
                label: Some("tone map input without effects"),
                layout: &self.tonemap_layout,
                entries: &[wgpu::BindGroupEntry {
                    binding: 0,
                    resource: wgpu::BindingResource::TextureView(&l.before_effects),
                }],
            })
        });
    }
    fn encode(&self, ctx: &FrameContext, enc: &mut wgpu::CommandEncoder) {
        self.draw(ctx, enc);
    }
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
            "{}\nconst RF_CAPACITY: u32 = 64u;\nconst RF_GROUPS: u32 = 1u;\nconst RF_EMITTER: u32 = 0u;\nconst RF_SHAPE: u32 = 0u;\nfn rf_event_count() -> u32 {{ return 0u; }}\nfn rf_source_event(i: u32) -> EventRecord {{ return rf_no_event(); }}\nfn effect_spawn(s: EffectInput) -> SpawnOutput {{ return SpawnOutput(0.0, 0.0, 0.0); }}\nfn effect_initialize(s: EffectInput) -> InitializeOutput {{ return InitializeOutput(vec3<f32>(0.0), vec3<f32>(0.0), 1.0, 0.0, vec3<f32>(0.0), vec4<f32>(0.0)); }}\nfn effect_update(s: EffectInput) -> UpdateOutput {{ return UpdateOutput(vec3<f32>(0.0), 0.0, vec3<f32>(0.0), vec4<f32>(0.0), 0.0, 0.0); }}\nfn effect_output(s: EffectInput) -> DrawOutput {{ return DrawOutput(vec3<f32>(0.0), 0.0, 0.0, vec3<f32>(0.0)); }}\nfn rf_hash_u32(x: u32) -> u32 {{ return x; }}\n{}{}",
            fx::PRELUDE,
            fx::EPILOGUE,
            fx::world_draw()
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
            camera_velocity, time, weather, wind, rain, ambient, counters, lights_pos, lights_color,
            lights_dir, cars, surface, sources, wheels, glows, inverse_view_proj);
        assert_eq!(members, rust);
        let (size, members) = naga_layout("Source");
        assert_eq!(size as usize, size_of::<SourceRecord>());
        let rust = offsets!(SourceRecord: position, velocity, direction, outward, water, light);
        assert_eq!(members, rust);
        let (size, members) = naga_layout("EffectState");
        assert_eq!(size, fx::STATE_SIZE);
        let word = |name: &str| {
            members
                .iter()
                .find(|(n, _)| n == name)
                .map(|(_, o)| *o as usize / 4)
        };
        assert_eq!(word("layer_drops"), Some(LAYER_DROPS_WORD));
        assert_eq!(word("unseen_drops"), Some(UNSEEN_DROPS_WORD));
        assert_eq!(word("represented"), Some(REPRESENTED_WORD));
        assert_eq!(word("drawn"), Some(DRAWN_WORD));
        let (size, _) = naga_layout("Particle");
        assert_eq!(size, fx::PARTICLE_STRIDE);
    }
}
