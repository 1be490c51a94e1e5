//! A preset's looks in another renderer's frame: the embedding API.
//!
//! [`Looks`] is built with the host's device, queue and target formats and
//! owns its pipelines, as egui-wgpu, glyphon and vello do. Each frame the
//! host calls [`Looks::prepare`] with its camera, time and weather (which
//! steps the effects and the water to that time), then [`Looks::draw`]
//! into its own command encoder, over its own colour and depth:
//!
//! 1. the host's depth and radiance are read into the looks' own targets;
//! 2. the rain's extinction and in-scattering (the weather's fog) are laid
//!    over them by the host's depth;
//! 3. the preset's effects are drawn: rain streaks, splashes and ripples
//!    where drops meet what the host's depth shows, spray from the host's
//!    wheels, glows, the lens and windscreen drops, each depth-tested
//!    against the host's depth;
//! 4. the result is written back into the host's colour, which the host
//!    then tone maps as it does its own frame.
//!
//! Drops stop on the surfaces the host's depth shows: each draw lays that
//! depth, unprojected, into the rain-occlusion map the next steps collide
//! with (so a surface first seen in a frame stops drops from the next one),
//! and under everything lies the ground plane y = 0.
//!
//! The host's own surfaces take the preset's material through
//! [`Looks::material`]: the material as a WGSL function (the module
//! `rainforge compile --module` writes) and the bind group of what it
//! reads, its water simulations included, which the looks keep running.
//!
//! Conventions: the world is rainforge's (metres, y up); the view matrix is
//! right-handed, looking down -z; clip depth runs from 0 at the near plane
//! to 1 at the far one (wgpu's, not reversed); the colour is linear
//! radiance in the sky model's units (the looks' [`Looks::exposure`] maps
//! them to a display as rainforge's tone map does). The colour texture is
//! read and written, so it needs `TEXTURE_BINDING` and `RENDER_ATTACHMENT`;
//! the depth is read only, so it needs `TEXTURE_BINDING`.

#![warn(missing_docs)]

use crate::frame::FrameState;
use crate::gpu::{Gpu, RenderError};
use crate::material::Material;
use crate::renderer::Renderer;
use crate::resources::rain_map::DepthMesh;
use glam::{Mat4, Vec3};
use rainforge_presets::weather::Weather;
use rainforge_presets::{Bundle, Preset};
use std::collections::BTreeMap;

/// The host's targets: the formats of the colour and depth the looks draw
/// over, and their size in pixels.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LooksTargets {
    /// A colour format that renders and blends (linear radiance is best:
    /// `Rgba16Float`; an sRGB 8-bit format works, clipped at 1).
    pub color: wgpu::TextureFormat,
    /// A depth format (its depth aspect is read).
    pub depth: wgpu::TextureFormat,
    /// Pixels across.
    pub width: u32,
    /// Pixels down.
    pub height: u32,
}

/// A car of the host's, for the effects that spray from wheels.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct HostCar {
    /// Its ground centre, m.
    pub position: Vec3,
    /// m/s.
    pub velocity: Vec3,
    /// The horizontal direction it points (unit).
    pub forward: Vec3,
    /// Where each tyre touches the ground.
    pub wheels: [Vec3; 4],
}

/// What the host says of a frame.
#[derive(Debug, Clone, PartialEq)]
pub struct HostFrame {
    /// World to view (right-handed, looking down -z).
    pub view: Mat4,
    /// View to clip (depth 0 near to 1 far): the host's own projection.
    pub projection: Mat4,
    /// The camera's velocity, m/s (the streaks lean against it).
    pub camera_velocity: Vec3,
    /// Seconds since the rain began: the weather model's clock (how wet
    /// things are) and the effects'.
    pub time: f32,
    /// Seconds since the host's last frame. A frame whose time is not the
    /// last one's plus `dt` is a cut: the effects start again (with their
    /// prewarm) instead of carrying on.
    pub dt: f32,
    /// The weather instead of the preset's.
    pub weather: Option<Weather>,
    /// The rain rate instead of the weather's, mm/h.
    pub rain_mm_h: Option<f32>,
    /// The camera's exposure time, s (how long a streak is).
    pub exposure_s: Option<f32>,
    /// The host's cars, if any.
    pub cars: Vec<HostCar>,
    /// The host's lights (street lamps, shop fronts; its cars' headlights
    /// come with `cars`): what the rain is lit by, and where the glow
    /// effects glow. Those marked `night_only` light only at night.
    pub lights: Vec<crate::scene::Light>,
}

impl HostFrame {
    /// A frame from a still camera with the preset's weather, following
    /// a frame `dt` seconds before it.
    pub fn new(view: Mat4, projection: Mat4, time: f32, dt: f32) -> HostFrame {
        HostFrame {
            view,
            projection,
            camera_velocity: Vec3::ZERO,
            time,
            dt,
            weather: None,
            rain_mm_h: None,
            exposure_s: None,
            cars: Vec::new(),
            lights: Vec::new(),
        }
    }
}

/// What the effects of the last frame drawn cover, per pixel, row by row:
/// the opacity of the world's effects (rain, splashes, spray: 1 - what
/// they let through of the host's frame) and of the drops on the glass
/// (the lens effects, drawn over them).
#[derive(Debug, Clone, PartialEq)]
pub struct Masks {
    /// Pixels across.
    pub width: u32,
    /// Pixels down.
    pub height: u32,
    /// The world's effects' opacity, 0 to 1.
    pub rain: Vec<f32>,
    /// The lens effects' opacity, 0 to 1.
    pub lens: Vec<f32>,
    /// The host's frame as the looks drew it before their effects (after
    /// the fog): linear radiance.
    pub before: Vec<[f32; 3]>,
}

/// The light of a frame in the looks' units, for a host that lights its
/// own scene as rainforge lights the rain: the sun, the sky's ambient
/// light from above, the horizon and the ground, and the exposure
/// rainforge's tone map applies.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct HostLighting {
    /// Towards the sun (unit).
    pub sun_direction: Vec3,
    /// The sun's irradiance on a surface facing it, as the lighting pass
    /// takes it: a Lambert surface of albedo a reflects a · sun · cos θ / π
    /// of it. 0 at night.
    pub sun: Vec3,
    /// The sky's light from above (a surface facing up reflects albedo times it).
    pub ambient_up: Vec3,
    /// The sky's light from the horizon.
    pub ambient_horizon: Vec3,
    /// The light from the ground.
    pub ambient_ground: Vec3,
    /// The exposure rainforge's tone map applies (`aces(radiance * exposure)`).
    pub exposure: f32,
    /// Whether it is night (the street lamps and headlights on).
    pub night: bool,
}

/// The preset's material for the host's own shaders: its module (the WGSL
/// function and what it reads, as `compile --module` writes them), and
/// the bind group of those resources, in the module's group.
pub struct HostMaterial {
    /// The module and its interface.
    pub module: rainforge_codegen::host::HostModule,
    /// The layout of [`HostMaterial::group`], for the host's pipeline layout.
    pub layout: wgpu::BindGroupLayout,
    /// What the module reads, bound.
    pub group: wgpu::BindGroup,
    params: Option<wgpu::Buffer>,
}

impl HostMaterial {
    /// The bind group's index in the host's pipeline layout.
    pub fn group_index(&self) -> u32 {
        self.module.interface.group
    }
}

/// A preset's effects, fog and material, drawn into another renderer's
/// frame.
pub struct Looks {
    gpu: Gpu,
    renderer: Renderer,
    material: Material,
    preset: Preset,
    targets: LooksTargets,
    blits: Blits,
    mesh: DepthMesh,
    state: Option<FrameState>,
    /// The time of the last frame prepared.
    last_time: Option<f32>,
    /// The seed the effects start from (again, at a cut).
    seed: std::sync::atomic::AtomicU64,
}

impl Looks {
    /// The looks of a bundle (as `rainforge export` writes it), for targets
    /// of `targets`' formats and size.
    pub fn new(
        device: &wgpu::Device,
        queue: &wgpu::Queue,
        targets: LooksTargets,
        bundle: &Bundle,
    ) -> Result<Looks, RenderError> {
        let material = crate::preset::material_of_bundle(bundle)?;
        let effects = crate::preset::effects_of_bundle(bundle);
        Looks::build(device, queue, targets, &bundle.preset, material, &effects)
    }

    /// The looks of a render source ([`crate::preset::resolve_source`]: a
    /// built-in preset's name, a preset file or a bundle folder).
    pub fn of_source(
        device: &wgpu::Device,
        queue: &wgpu::Queue,
        targets: LooksTargets,
        source: &crate::preset::Source,
    ) -> Result<Looks, RenderError> {
        Looks::build(
            device,
            queue,
            targets,
            &source.preset,
            source.material.clone(),
            &source.effects,
        )
    }

    fn build(
        device: &wgpu::Device,
        queue: &wgpu::Queue,
        targets: LooksTargets,
        preset: &Preset,
        material: Material,
        effects: &[crate::passes::effects::EffectModule],
    ) -> Result<Looks, RenderError> {
        let gpu = Gpu::of_host(device, queue);
        let scene = crate::Scene {
            surfaces: Vec::new(),
            materials: Vec::new(),
            lights: Vec::new(),
            lanes: Vec::new(),
            cars: Vec::new(),
            cameras: Vec::new(),
            camera_paths: Vec::new(),
        };
        let mut renderer = Renderer::new(&gpu, &material, &scene, targets.width, targets.height)?;
        renderer.set_effects(&gpu, effects)?;
        renderer.set_water(&gpu, &preset.water, preset.seed)?;
        renderer.restart(preset.seed);
        let hdr = renderer.targets().hdr_texture.format();
        let blits = Blits::new(&gpu, &renderer, targets, hdr)?;
        let mesh = DepthMesh::new(&gpu)?;
        let (material, _) = crate::fields::bind(&gpu, &material)?;
        Ok(Looks {
            material: material.into_owned(),
            gpu,
            renderer,
            preset: preset.clone(),
            targets,
            blits,
            mesh,
            state: None,
            last_time: None,
            seed: preset.seed.into(),
        })
    }

    /// The preset the looks are of.
    pub fn preset(&self) -> &Preset {
        &self.preset
    }

    /// The size the looks draw at now.
    pub fn size(&self) -> (u32, u32) {
        self.renderer.size()
    }

    /// Changes the size of the targets the looks draw over.
    pub fn resize(&mut self, width: u32, height: u32) -> Result<(), RenderError> {
        self.renderer.resize(&self.gpu, width, height)?;
        self.targets.width = width;
        self.targets.height = height;
        Ok(())
    }

    /// Starts the effects and the water again at the next frame, their
    /// random numbers drawn from `seed`.
    pub fn restart(&self, seed: u64) {
        self.seed.store(seed, std::sync::atomic::Ordering::Relaxed);
        self.renderer.restart(seed);
    }

    /// Each effect's figures at the last frame (waits for the GPU).
    pub fn effect_stats(
        &self,
    ) -> Result<Vec<(String, crate::passes::effects::EffectStats)>, RenderError> {
        self.renderer.effect_stats(&self.gpu)
    }

    /// The names of the effects the looks draw.
    pub fn effect_names(&self) -> Vec<String> {
        self.renderer.effect_names()
    }

    /// The multiplier rainforge's tone map applies to the radiance of the
    /// last frame prepared (the weather's exposure), for a host that tone
    /// maps as rainforge does; 1 before any.
    pub fn exposure(&self) -> f32 {
        self.state
            .as_ref()
            .map_or(1.0, |f| crate::frame::uniforms::exposure_of(f))
    }

    /// The light of the last frame prepared (none before one).
    pub fn lighting(&self) -> Option<HostLighting> {
        let f = self.state.as_ref()?;
        let (w, h) = self.size();
        let u = crate::frame::uniforms::lighting_uniform(f, std::iter::empty(), w, h);
        let v = |a: [f32; 4]| Vec3::new(a[0], a[1], a[2]);
        Some(HostLighting {
            sun_direction: v(u.sun_dir),
            sun: v(u.sun_color) * u.sun_dir[3] * (1.0 - 0.85 * u.sky[0]) * std::f32::consts::PI,
            ambient_up: v(u.ambient_up) * u.sky[3],
            ambient_horizon: v(u.ambient_horizon) * u.sky[3],
            ambient_ground: v(u.ambient_ground) * u.sky[3],
            exposure: u.sky[1],
            night: f.night,
        })
    }

    /// The frame state of the last frame prepared.
    pub fn frame_state(&self) -> Option<&FrameState> {
        self.state.as_ref()
    }

    /// The weather of a host frame (the preset's, or the frame's, with its
    /// rain rate) at its time, and what the weather model derives from it.
    pub fn weather_of(&self, host: &HostFrame) -> (Weather, rainforge_presets::weather::Derived) {
        let mut weather = host
            .weather
            .clone()
            .unwrap_or_else(|| self.preset.weather.clone());
        if let Some(rate) = host.rain_mm_h {
            weather.rain_rate = rate.max(0.0);
            weather.rain_timeline = None;
        }
        crate::preset::weather_at(&weather, host.time)
    }

    /// The rainforge frame state of a host frame: its camera, time and
    /// weather through the weather model.
    pub fn frame_of(&self, host: &HostFrame) -> FrameState {
        let (w, d) = self.weather_of(host);
        let mut f = crate::preset::frame_state(&w, &d, crate::CameraPreset::Driver, false);
        f.camera = crate::Camera::of_matrices(host.view, host.projection);
        f.camera_velocity = host.camera_velocity;
        f.exposure = host
            .exposure_s
            .unwrap_or(crate::frame::DEFAULT_EXPOSURE_S)
            .max(0.0);
        f.labels = false;
        f
    }

    /// Steps the effects and the water simulations to the frame's time and
    /// writes what the frame's drawing reads. Call once a frame, before
    /// [`Looks::draw`].
    pub fn prepare(&mut self, queue: &wgpu::Queue, host: &HostFrame) -> Result<(), RenderError> {
        // the host's queue is the looks' (its device made both)
        let _ = queue;
        let f = self.frame_of(host);
        if let Some(last) = self.last_time
            && (host.time - (last + host.dt)).abs() > 1e-3
        {
            self.renderer
                .restart(self.seed.load(std::sync::atomic::Ordering::Relaxed));
        }
        self.last_time = Some(host.time);
        let cars: Vec<crate::traffic::CarState> = host
            .cars
            .iter()
            .enumerate()
            .map(|(i, c)| host_car(i, c, f.water_film_mm))
            .collect();
        self.renderer.set_host_cars(Some((host.time, cars)));
        self.renderer.set_lights(&host.lights);
        self.renderer.host_prepare(&self.gpu, &f)?;
        self.state = Some(f);
        Ok(())
    }

    /// Draws the prepared frame's fog and effects over the host's colour
    /// and depth (views of the whole textures, of the formats and size the
    /// looks were built for), encoded into the host's encoder. The host
    /// submits it.
    pub fn draw(
        &self,
        encoder: &mut wgpu::CommandEncoder,
        color: &wgpu::TextureView,
        depth: &wgpu::TextureView,
    ) -> Result<(), RenderError> {
        let Some(f) = &self.state else {
            return Err(RenderError::Gpu {
                what: "the looks",
                message: "draw before prepare: no frame is prepared".into(),
            });
        };
        let scopes = self.gpu.scopes();
        let t = self.renderer.targets();
        let device = &self.gpu.device;
        let group = |layout: &wgpu::BindGroupLayout, view: &wgpu::TextureView| {
            device.create_bind_group(&wgpu::BindGroupDescriptor {
                label: Some("looks input"),
                layout,
                entries: &[wgpu::BindGroupEntry {
                    binding: 0,
                    resource: wgpu::BindingResource::TextureView(view),
                }],
            })
        };
        // the host's depth and radiance into the looks' targets
        {
            let g = group(&self.blits.depth_layout, depth);
            let mut pass = crate::gpu::begin(
                encoder,
                "looks: the host's depth",
                &[],
                crate::gpu::clear_depth(&t.depth),
            );
            pass.set_pipeline(&self.blits.depth_in);
            pass.set_bind_group(0, &g, &[]);
            pass.draw(0..3, 0..1);
        }
        {
            let g = group(&self.blits.color_layout, color);
            let mut pass = crate::gpu::begin(
                encoder,
                "looks: the host's radiance",
                &[crate::gpu::clear(&t.hdr)],
                None,
            );
            pass.set_pipeline(&self.blits.color_in);
            pass.set_bind_group(0, &g, &[]);
            pass.draw(0..3, 0..1);
        }
        // the weather's extinction and in-scattering by the host's depth
        if f.extinction > 0.0 {
            let g = group(&self.blits.depth_layout, &t.depth);
            let mut pass =
                crate::gpu::begin(encoder, "looks: fog", &[crate::gpu::over(&t.hdr)], None);
            pass.set_pipeline(&self.blits.fog);
            pass.set_bind_group(0, self.renderer.frame_group(), &[]);
            pass.set_bind_group(1, &g, &[]);
            pass.draw(0..3, 0..1);
        }
        // what the next steps' drops stop on
        self.renderer.rain_map().encode_from_depth(
            &self.gpu,
            encoder,
            f,
            &self.mesh,
            depth,
            self.renderer.size(),
        );
        self.renderer.host_encode_effects(&self.gpu, f, encoder);
        // back into the host's colour
        {
            let g = group(&self.blits.color_layout, &t.hdr);
            let mut pass = crate::gpu::begin(
                encoder,
                "looks: back to the host",
                &[crate::gpu::over(color)],
                None,
            );
            pass.set_pipeline(&self.blits.color_out);
            pass.set_bind_group(0, &g, &[]);
            pass.draw(0..3, 0..1);
        }
        scopes.finish(&self.gpu, "the looks' draw")
    }

    /// Whether the looks keep what their effects cover ([`Looks::read_masks`]);
    /// off unless turned on (it copies the frame after each effect).
    pub fn set_masks(&mut self, on: bool) -> Result<(), RenderError> {
        self.renderer.set_labels(&self.gpu, on)
    }

    /// What the effects of the last frame drawn cover (after the host
    /// submitted it; waits for the GPU). Masks must be on.
    pub fn read_masks(&self) -> Result<Masks, RenderError> {
        let Some(l) = &self.renderer.targets().labels else {
            return Err(RenderError::Gpu {
                what: "the looks' masks",
                message: "masks are off (Looks::set_masks)".into(),
            });
        };
        let (w, h) = self.size();
        let texel =
            if self.renderer.targets().hdr_texture.format() == wgpu::TextureFormat::Rgba32Float {
                16
            } else {
                8
            };
        let rgba = |layer: u32| -> Result<Vec<[f32; 4]>, RenderError> {
            let bytes =
                crate::gpu::read_texture_layer(&self.gpu, &l.snapshots, w, h, texel, layer)?;
            Ok(bytes
                .chunks_exact(texel as usize)
                .map(|p| {
                    std::array::from_fn(|k| match texel {
                        16 => {
                            f32::from_le_bytes([p[4 * k], p[4 * k + 1], p[4 * k + 2], p[4 * k + 3]])
                        }
                        _ => half::f16::from_le_bytes([p[2 * k], p[2 * k + 1]]).to_f32(),
                    })
                })
                .collect())
        };
        let alpha = |layer: u32| -> Result<Vec<f32>, RenderError> {
            Ok(rgba(layer)?.iter().map(|p| p[3]).collect())
        };
        // layer 0: before the effects; k: after effect k (the lens ones last)
        let effects = self.renderer.effect_names().len() as u32;
        let lens = self.renderer.lens_count() as u32;
        let first = rgba(0)?;
        let before: Vec<f32> = first.iter().map(|p| p[3]).collect();
        let world = alpha(effects - lens)?;
        let after = alpha(effects)?;
        let through = |a: f32, b: f32| (1.0 - a / b.max(1e-6)).clamp(0.0, 1.0);
        Ok(Masks {
            width: w,
            height: h,
            rain: world
                .iter()
                .zip(&before)
                .map(|(a, b)| through(*a, *b))
                .collect(),
            lens: after
                .iter()
                .zip(&world)
                .map(|(a, b)| through(*a, *b))
                .collect(),
            before: first.iter().map(|p| [p[0], p[1], p[2]]).collect(),
        })
    }

    /// Lays a host frame's depth into what the effects' drops stop on,
    /// without stepping or drawing anything: for a frame that stands alone
    /// (a recorded one), whose drops must stop on its own depth from its
    /// first step. [`Looks::draw`] does this for the next frame anyway.
    pub fn lay_depth(
        &self,
        encoder: &mut wgpu::CommandEncoder,
        host: &HostFrame,
        depth: &wgpu::TextureView,
    ) -> Result<(), RenderError> {
        let f = self.frame_of(host);
        let scopes = self.gpu.scopes();
        self.renderer.rain_map().encode_from_depth(
            &self.gpu,
            encoder,
            &f,
            &self.mesh,
            depth,
            self.renderer.size(),
        );
        scopes.finish(&self.gpu, "the looks' rain map")
    }

    /// The preset's material for the host's shaders, its resources in bind
    /// group `group` of the host's pipeline layout. A material that reads
    /// the scene surface's own glTF material (`input.surface`) is refused:
    /// the host binds its own per the module's interface.
    pub fn material(&self, group: u32) -> Result<HostMaterial, RenderError> {
        let fail = |m: String| RenderError::Material(m);
        let compiled_module = rainforge_codegen::host::host_module_of(
            &self.material.wgsl,
            &self.material.interface,
            group,
        )
        .map_err(|e| fail(e.to_string()))?;
        let device = &self.gpu.device;
        let m = &self.material;
        let params = m.interface.uniforms.as_ref().map(|_| {
            wgpu::util::DeviceExt::create_buffer_init(
                device,
                &wgpu::util::BufferInitDescriptor {
                    label: Some("host material parameters"),
                    contents: &crate::gpu::uniform_bytes(&m.interface, &BTreeMap::new()),
                    usage: wgpu::BufferUsages::UNIFORM | wgpu::BufferUsages::COPY_DST,
                },
            )
        });
        let sampler = crate::material::material_sampler(device);
        let mut views = BTreeMap::new();
        for t in &m.interface.textures {
            let img = m.textures.get(&t.name).ok_or_else(|| {
                fail(format!(
                    "the material samples texture {:?}, which was not provided",
                    t.name
                ))
            })?;
            views.insert(
                t.binding,
                crate::material::upload_texture(&self.gpu, &t.name, img, false),
            );
        }
        let water = self.renderer.water().frame_bindings();
        let rain = self.renderer.rain_map().bindings();
        let [w2, w3, w4, w5] = crate::passes::water::frame_entries();
        let [r6, r7] = crate::resources::rain_map::layout_entries(wgpu::ShaderStages::FRAGMENT);
        let runtime_layouts = [w2, w3, w4, w5, r6, r7];
        let mut layout_entries = Vec::new();
        let mut entries = Vec::new();
        for b in &compiled_module.interface.bindings {
            let (layout, resource) = match b.role.as_str() {
                "parameters" => (
                    crate::gpu::uniform_entry(b.binding),
                    params.as_ref().expect("a block").as_entire_binding(),
                ),
                "sampler" => (
                    crate::gpu::sampler_entry(b.binding),
                    wgpu::BindingResource::Sampler(&sampler),
                ),
                "texture" => (
                    crate::gpu::texture_entry(b.binding, crate::gpu::FLOAT),
                    wgpu::BindingResource::TextureView(&views[&b.runtime_binding]),
                ),
                _ if b.runtime_group == rainforge_codegen::contract::FRAME_GROUP => {
                    let found = water
                        .iter()
                        .chain(rain.iter())
                        .find(|e| e.binding == b.runtime_binding);
                    let layout = runtime_layouts
                        .iter()
                        .find(|e| e.binding == b.runtime_binding);
                    let (Some(e), Some(l)) = (found, layout) else {
                        return Err(fail(format!(
                            "the material reads {} of the runtime, which the looks do not bind",
                            b.name
                        )));
                    };
                    let mut l = *l;
                    l.binding = b.binding;
                    (l, e.resource.clone())
                }
                _ => {
                    return Err(fail(format!(
                        "the material reads {} (the scene surface's own material): bind the host's surface per the module's interface",
                        b.name
                    )));
                }
            };
            layout_entries.push(layout);
            entries.push(wgpu::BindGroupEntry {
                binding: b.binding,
                resource,
            });
        }
        let (layout, bind) = self.gpu.checked("the host material's bindings", || {
            let layout = device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
                label: Some("host material"),
                entries: &layout_entries,
            });
            let bind = device.create_bind_group(&wgpu::BindGroupDescriptor {
                label: Some("host material"),
                layout: &layout,
                entries: &entries,
            });
            (layout, bind)
        })?;
        Ok(HostMaterial {
            module: compiled_module,
            layout,
            group: bind,
            params,
        })
    }

    /// Sets a host material's exposed parameters (by name; defaults for
    /// those not named).
    pub fn set_material_parameters(
        &self,
        material: &HostMaterial,
        values: &BTreeMap<String, rainforge_graph::Value>,
    ) {
        if let Some(b) = &material.params {
            let bytes = crate::gpu::uniform_bytes(&self.material.interface, values);
            self.gpu.queue.write_buffer(b, 0, &bytes);
        }
    }
}

/// A host's car as the effects read one.
fn host_car(i: usize, c: &HostCar, film_mm: f32) -> crate::traffic::CarState {
    let wheel = |contact: Vec3| crate::scene::traffic::Wheel {
        contact,
        velocity: c.velocity,
        angle: 0.0,
        water_film_mm: film_mm,
    };
    crate::traffic::CarState {
        id: i as u32,
        position: c.position,
        velocity: c.velocity,
        speed_kmh: c.velocity.length() * 3.6,
        forward: c.forward.normalize_or(Vec3::Z),
        paint: Vec3::splat(0.5),
        distance: 0.0,
        wheels: c.wheels.map(wheel),
    }
}

/// The looks' full-screen passes: the host's depth and radiance in, the
/// fog, the radiance out.
struct Blits {
    color_layout: wgpu::BindGroupLayout,
    depth_layout: wgpu::BindGroupLayout,
    color_in: wgpu::RenderPipeline,
    depth_in: wgpu::RenderPipeline,
    fog: wgpu::RenderPipeline,
    color_out: wgpu::RenderPipeline,
}

const BLITS: &str = r#"
@group(1) @binding(0) var fog_depth: texture_depth_2d;

@fragment
fn fs_fog(s: Screen) -> @location(0) vec4<f32> {
    let d = textureLoad(fog_depth, vec2<i32>(s.position.xy), 0);
    let far = view_ray(s.uv, 1.0);
    let near = view_ray(s.uv, 0.0);
    let ray = normalize(far - near);
    // the sky as rainforge's sky is fogged
    var dist = 3000.0 * (1.0 - 0.9 * saturate(ray.y));
    if d < 1.0 {
        dist = length(view_ray(s.uv, d) - frame.camera_time.xyz);
    }
    let t = exp(-lighting.sky.z * dist);
    // premultiplied: the fog's light over (1 - t) of what is behind
    return vec4<f32>(lighting.fog_color.rgb * (1.0 - t), 1.0 - t);
}
"#;

/// The copies' full-screen triangle (pixel positions only).
const COPY_VERTEX: &str = r#"
struct Screen {
    @builtin(position) position: vec4<f32>,
}

@vertex
fn vs_copy(@builtin(vertex_index) i: u32) -> Screen {
    let p = vec2<f32>(f32((i << 1u) & 2u), f32(i & 2u));
    var o: Screen;
    o.position = vec4<f32>(p * 2.0 - 1.0, 0.0, 1.0);
    return o;
}
"#;

const COPIES: &str = r#"

@group(0) @binding(0) var copy_color: texture_2d<f32>;

@fragment
fn fs_color(s: Screen) -> @location(0) vec4<f32> {
    return vec4<f32>(textureLoad(copy_color, vec2<i32>(s.position.xy), 0).rgb, 1.0);
}
"#;

const DEPTH_COPY: &str = r#"

@group(0) @binding(0) var copy_depth: texture_depth_2d;

@fragment
fn fs_depth(s: Screen) -> @builtin(frag_depth) f32 {
    return textureLoad(copy_depth, vec2<i32>(s.position.xy), 0);
}
"#;

impl Blits {
    fn new(
        gpu: &Gpu,
        renderer: &Renderer,
        targets: LooksTargets,
        hdr: wgpu::TextureFormat,
    ) -> Result<Blits, RenderError> {
        let device = &gpu.device;
        gpu.checked("the looks' pipelines", || {
            let texture = |sample_type| wgpu::BindGroupLayoutEntry {
                binding: 0,
                visibility: wgpu::ShaderStages::FRAGMENT,
                ty: wgpu::BindingType::Texture {
                    sample_type,
                    view_dimension: wgpu::TextureViewDimension::D2,
                    multisampled: false,
                },
                count: None,
            };
            let color_layout = device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
                label: Some("looks colour"),
                entries: &[texture(wgpu::TextureSampleType::Float {
                    filterable: false,
                })],
            });
            let depth_layout = device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
                label: Some("looks depth"),
                entries: &[texture(wgpu::TextureSampleType::Depth)],
            });
            let copies =
                crate::gpu::module(device, "looks copies", format!("{COPY_VERTEX}{COPIES}"));
            let depth_copy = crate::gpu::module(
                device,
                "looks depth copy",
                format!("{COPY_VERTEX}{DEPTH_COPY}"),
            );
            let fog_module = crate::gpu::module(
                device,
                "looks fog",
                format!(
                    "{}{}{}{BLITS}",
                    rainforge_codegen::contract::PRELUDE,
                    crate::frame::COMMON,
                    crate::frame::FULLSCREEN
                ),
            );
            let copy = |label, format, layout: &wgpu::BindGroupLayout| {
                crate::gpu::pipeline(
                    device,
                    crate::gpu::PipelineSpec {
                        label,
                        module: &copies,
                        vs: "vs_copy",
                        fs: "fs_color",
                        buffers: &[],
                        layouts: &[Some(layout)],
                        targets: &[crate::gpu::target(format)],
                        depth: None,
                    },
                )
            };
            let color_in = copy("looks: colour in", hdr, &color_layout);
            let color_out = copy("looks: colour out", targets.color, &color_layout);
            let depth_in = crate::gpu::pipeline(
                device,
                crate::gpu::PipelineSpec {
                    label: "looks: depth in",
                    module: &depth_copy,
                    vs: "vs_copy",
                    fs: "fs_depth",
                    buffers: &[],
                    layouts: &[Some(&depth_layout)],
                    targets: &[],
                    depth: crate::gpu::depth_state(true, wgpu::CompareFunction::Always),
                },
            );
            let fog = crate::gpu::pipeline(
                device,
                crate::gpu::PipelineSpec {
                    label: "looks: fog",
                    module: &fog_module,
                    vs: "vs_fullscreen",
                    fs: "fs_fog",
                    buffers: &[],
                    layouts: &[Some(renderer.frame_layout()), Some(&depth_layout)],
                    targets: &[Some(wgpu::ColorTargetState {
                        format: hdr,
                        blend: Some(wgpu::BlendState::PREMULTIPLIED_ALPHA_BLENDING),
                        write_mask: wgpu::ColorWrites::COLOR,
                    })],
                    depth: None,
                },
            );
            Blits {
                color_layout,
                depth_layout,
                color_in,
                depth_in,
                fog,
                color_out,
            }
        })
    }
}
