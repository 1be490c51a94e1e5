//! The renderer: a compiled material on the road scene under a weather
//! state, rendered offscreen and read back. A frame is the list of passes in
//! [`crate::passes`], ordered by what each reads and writes as it prepares
//! and as it draws; the renderer
//! owns what they share (targets, frame uniforms, geometry, the material).

pub use crate::frame::uniforms::MAX_LIGHTS;
use crate::frame::uniforms::{FrameUniform, LightingUniform, frame_uniforms, lighting_uniform};
pub use crate::frame::{DEFAULT_EXPOSURE_S, FrameState};
use crate::gpu::read_texture;
use crate::gpu::uniform_bytes;
use crate::gpu::uniform_entry;
pub use crate::gpu::{Gpu, RenderError, Scopes};
pub use crate::material::Material;
use crate::material::{MaterialPass, material_pass};
use crate::passes::{self, Pass};
use crate::passes::{FrameContext, Geometry, Shared};
use crate::scene::traffic::{CarSpec, CarState};
use crate::scene::{Light, Scene};
pub use crate::targets::{MAX_SIZE, OUTPUT};
use crate::targets::{Targets, make_targets};
use rainforge_codegen::Interface;
use rainforge_graph::Value;
use std::collections::BTreeMap;

/// A renderer of one material on one scene at one size.
pub struct Renderer {
    pub(crate) frame_layout: wgpu::BindGroupLayout,
    frame_buffer: wgpu::Buffer,
    reflect_frame_buffer: wgpu::Buffer,
    lighting_buffer: wgpu::Buffer,
    pub(crate) frame_group: wgpu::BindGroup,
    reflect_frame_group: wgpu::BindGroup,
    /// The road's material (the preset's, which `set_material` swaps).
    pub(crate) material: MaterialPass,
    /// The wet layer and the graphs the scene binds, in that order: the
    /// pipelines of the surfaces that are not the road.
    pub(crate) surface_materials: Vec<MaterialPass>,
    pub(crate) surfaces: crate::surfaces::Surfaces,
    rain_map: std::sync::Arc<crate::resources::rain_map::RainMap>,
    /// The sun's shadow map (the rain map's drawing, along the sunlight).
    sun_map: std::sync::Arc<crate::resources::rain_map::RainMap>,
    /// The interface that lays out the material's parameter block.
    material_interface: Interface,
    /// What binding the material's fields did (baked or cached).
    field_reports: Vec<crate::fields::FieldReport>,
    water_probe: Option<std::sync::Arc<crate::material::WaterProbe>>,
    /// The water under the wheels, from the graph of the surface each is on.
    wheel_water: crate::scene::ground::WheelWater,
    material_swaps: u64,
    /// The passes of the road scene (reflection, G-buffer, lighting), the
    /// water simulations and the effects; `order` is the order the passes
    /// of [`Renderer::passes`] prepare and draw in.
    passes: Vec<Box<dyn Pass>>,
    water: passes::water::WaterPass,
    effects: Option<passes::effects::EffectsPass>,
    /// The labels, where the frame is labelled ([`Renderer::set_labels`]).
    labels: Option<passes::labels::LabelPass>,
    order: passes::Order,
    pub(crate) geometry: Geometry,
    lights: Vec<Light>,
    cars: Vec<CarSpec>,
    linear_clamp: wgpu::Sampler,
    targets: Targets,
    triangles: usize,
    /// The effects' drops landing on the ripple tile, for the water.
    landings: crate::resources::landings::Landings,
    /// The height of the road's plane, which the planar reflection mirrors
    /// ([`crate::scene::binding::mirror_height`]).
    pub(crate) mirror_y: f32,
}

impl Renderer {
    /// A renderer of `scene` with the road's surfaces drawn by `material`
    /// and every other surface by the wet layer.
    pub fn new(
        gpu: &Gpu,
        material: &Material,
        scene: &Scene,
        width: u32,
        height: u32,
    ) -> Result<Renderer, RenderError> {
        Renderer::with_bindings(gpu, material, scene, &[], &[], width, height)
    }

    /// A renderer of `scene` whose surfaces are drawn by the graphs
    /// `bindings` give them (indices into `bound`), the road's by
    /// `material`, the rest by the wet layer ([`crate::scene::binding`]).
    pub fn with_bindings(
        gpu: &Gpu,
        material: &Material,
        scene: &Scene,
        bindings: &[crate::scene::binding::Binding],
        bound: &[Material],
        width: u32,
        height: u32,
    ) -> Result<Renderer, RenderError> {
        if width == 0 || height == 0 || width > MAX_SIZE || height > MAX_SIZE {
            return Err(RenderError::Size(width, height));
        }
        let device = &gpu.device;
        let [w2, w3, w4, w5] = passes::water::frame_entries();
        let [r6, r7] = crate::resources::rain_map::layout_entries(
            wgpu::ShaderStages::VERTEX | wgpu::ShaderStages::FRAGMENT | wgpu::ShaderStages::COMPUTE,
        );
        let [s8, s9] = crate::resources::rain_map::layout_entries_of(
            crate::resources::rain_map::MapKind::Sun,
            wgpu::ShaderStages::FRAGMENT,
        );
        let frame_layout = device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
            label: Some("frame"),
            entries: &[
                uniform_entry(0),
                uniform_entry(1),
                w2,
                w3,
                w4,
                w5,
                r6,
                r7,
                s8,
                s9,
            ],
        });
        let rain_map = std::sync::Arc::new(crate::resources::rain_map::RainMap::new(gpu)?);
        let sun_map = std::sync::Arc::new(crate::resources::rain_map::RainMap::of_kind(
            gpu,
            crate::resources::rain_map::MapKind::Sun,
        )?);
        let uniform = |label, size: usize| {
            device.create_buffer(&wgpu::BufferDescriptor {
                label: Some(label),
                size: size as u64,
                usage: wgpu::BufferUsages::UNIFORM | wgpu::BufferUsages::COPY_DST,
                mapped_at_creation: false,
            })
        };
        let frame_buffer = uniform("frame", std::mem::size_of::<FrameUniform>());
        let reflect_frame_buffer = uniform("reflected frame", std::mem::size_of::<FrameUniform>());
        let lighting_buffer = uniform("lighting", std::mem::size_of::<LightingUniform>());
        let landings = crate::resources::landings::Landings::new(gpu)?;
        let water = passes::water::WaterPass::new(
            gpu,
            &rainforge_presets::water::WaterSim::default(),
            0,
            &scene.cars,
            &landings,
        )?;
        let (frame_group, reflect_frame_group) = frame_groups(
            device,
            &frame_layout,
            [&frame_buffer, &reflect_frame_buffer],
            &lighting_buffer,
            &water,
            [&rain_map, &sun_map],
        );
        let surface_layout = crate::surfaces::surface_layout(device);
        let (material, field_reports) = crate::fields::bind(gpu, material)?;
        let material = material.as_ref();
        let material_built = material_pass(gpu, &frame_layout, &surface_layout, material)?;
        let slots = crate::scene::binding::slots(scene, bindings);
        if let Some(i) = bindings.iter().map(|b| b.graph).find(|&i| i >= bound.len()) {
            return Err(RenderError::Material(format!(
                "a surface binding names graph {i}, of {} bound",
                bound.len()
            )));
        }
        let mut surface_materials = Vec::new();
        let wet_layer = crate::preset::wet_layer()?;
        let wheel_water = crate::scene::ground::WheelWater::new(
            scene,
            &slots,
            std::iter::once(&wet_layer)
                .chain(bound)
                .map(|m| m.water.clone())
                .collect(),
        );
        for m in std::iter::once(&wet_layer).chain(bound) {
            let (m, _) = crate::fields::bind(gpu, m)?;
            surface_materials.push(material_pass(
                gpu,
                &frame_layout,
                &surface_layout,
                m.as_ref(),
            )?);
        }
        let surfaces = crate::surfaces::Surfaces::new(gpu, surface_layout.clone(), scene, &slots)?;
        let linear_clamp = device.create_sampler(&wgpu::SamplerDescriptor {
            label: Some("linear clamp"),
            address_mode_u: wgpu::AddressMode::ClampToEdge,
            address_mode_v: wgpu::AddressMode::ClampToEdge,
            address_mode_w: wgpu::AddressMode::ClampToEdge,
            mag_filter: wgpu::FilterMode::Linear,
            min_filter: wgpu::FilterMode::Linear,
            ..Default::default()
        });

        // the passes of the frame: one entry each
        let shared = Shared {
            device,
            frame_layout: &frame_layout,
            linear_clamp: &linear_clamp,
            surface_layout: &surface_layout,
            rain_map: &rain_map,
        };
        let passes: Vec<Box<dyn Pass>> = gpu.checked("the runtime pipelines", || {
            vec![
                Box::new(crate::passes::rain_map::RainMapPass(rain_map.clone())) as Box<dyn Pass>,
                Box::new(crate::passes::rain_map::RainMapPass(sun_map.clone())),
                Box::new(passes::reflection::ReflectionPass::new(&shared)),
                Box::new(passes::gbuffer::GBufferPass::new(&shared)),
                Box::new(passes::lighting::LightingPass::new(&shared)),
            ]
        })?;

        let paints: Vec<glam::Vec3> = scene.cars.iter().map(|c| c.paint).collect();
        let geometry = Geometry {
            cars: crate::surfaces::CarSurfaces::new(gpu, &surface_layout, &paints)?,
        };
        let targets = make_targets(device, width, height);
        let mut r = Renderer {
            frame_layout,
            frame_buffer,
            reflect_frame_buffer,
            lighting_buffer,
            frame_group,
            reflect_frame_group,
            material: material_built,
            surface_materials,
            surfaces,
            rain_map,
            sun_map,
            material_interface: material.interface.clone(),
            water_probe: material.water.clone(),
            wheel_water,
            material_swaps: 0,
            field_reports,
            passes,
            water,
            effects: None,
            labels: None,
            order: passes::Order::default(),
            geometry,
            lights: scene.lights.clone(),
            cars: scene.cars.clone(),
            linear_clamp,
            targets,
            triangles: scene.triangles(),
            landings,
            mirror_y: crate::scene::binding::mirror_height(scene, &slots),
        };
        r.order_passes()?;
        r.bind_passes(gpu);
        Ok(r)
    }

    /// Every pass of the frame, in the list's order: the water simulations,
    /// the road scene's passes, the effects (when there are any).
    fn passes(&self) -> Vec<&dyn Pass> {
        let mut list: Vec<&dyn Pass> = vec![&self.water];
        list.extend(self.passes.iter().map(|p| p.as_ref()));
        if let Some(e) = &self.effects {
            list.push(e);
        }
        if let Some(l) = &self.labels {
            list.push(l);
        }
        list
    }

    /// Orders the passes by what each reads and writes.
    fn order_passes(&mut self) -> Result<(), RenderError> {
        self.order = passes::order(&self.passes()).map_err(|message| RenderError::Gpu {
            what: "the pass list",
            message,
        })?;
        Ok(())
    }

    /// What the passes share when they are built.
    fn shared<'a>(&'a self, gpu: &'a Gpu) -> Shared<'a> {
        Shared {
            device: &gpu.device,
            frame_layout: &self.frame_layout,
            linear_clamp: &self.linear_clamp,
            surface_layout: &self.surfaces.layout,
            rain_map: &self.rain_map,
        }
    }

    fn bind_passes(&mut self, gpu: &Gpu) {
        // the fields, not `shared`: the passes are borrowed to bind
        let shared = Shared {
            device: &gpu.device,
            frame_layout: &self.frame_layout,
            linear_clamp: &self.linear_clamp,
            surface_layout: &self.surfaces.layout,
            rain_map: &self.rain_map,
        };
        self.water.bind(&shared, &self.targets);
        for p in &mut self.passes {
            p.bind(&shared, &self.targets);
        }
        if let Some(e) = &mut self.effects {
            e.bind(&shared, &self.targets);
        }
        if let Some(l) = &mut self.labels {
            l.bind(&shared, &self.targets);
        }
    }

    /// The names of the passes in the order they draw.
    pub fn pass_order(&self) -> Vec<&'static str> {
        let list = self.passes();
        self.order.encode.iter().map(|&i| list[i].name()).collect()
    }

    pub fn size(&self) -> (u32, u32) {
        (self.targets.width, self.targets.height)
    }

    pub fn triangles(&self) -> usize {
        self.triangles
    }

    /// Changes the output size.
    pub fn resize(&mut self, gpu: &Gpu, width: u32, height: u32) -> Result<(), RenderError> {
        if width == 0 || height == 0 || width > MAX_SIZE || height > MAX_SIZE {
            return Err(RenderError::Size(width, height));
        }
        self.targets = make_targets(&gpu.device, width, height);
        if self.labels.is_some() {
            self.make_labels(gpu)?;
        }
        self.bind_passes(gpu);
        Ok(())
    }

    /// Whether frames are labelled: their ids, depth, the effects'
    /// opacity, wetness and water, and the frame without its effects, for
    /// [`Renderer::read_labels`] ([`passes::labels`]).
    pub fn set_labels(&mut self, gpu: &Gpu, on: bool) -> Result<(), RenderError> {
        if on {
            self.make_labels(gpu)?;
        } else {
            self.labels = None;
            self.targets.labels = None;
        }
        self.order_passes()?;
        self.bind_passes(gpu);
        Ok(())
    }

    /// The label pass and targets for the effects the frame has.
    fn make_labels(&mut self, gpu: &Gpu) -> Result<(), RenderError> {
        let effects = self.effect_names().len() as u32;
        let lens = self.effects().map_or(0, |e| e.lens_count()) as u32;
        if effects > passes::labels::MAX_LABELLED_EFFECTS {
            return Err(RenderError::Gpu {
                what: "the labels",
                message: format!(
                    "a labelled frame tells at most {} effects apart; it has {effects}",
                    passes::labels::MAX_LABELLED_EFFECTS
                ),
            });
        }
        let (w, h) = self.size();
        let shared = self.shared(gpu);
        let pass = gpu.checked("the label pipelines", || {
            passes::labels::LabelPass::new(&shared, effects, lens)
        })?;
        self.targets.labels = Some(crate::targets::make_label_targets(
            &gpu.device,
            w,
            h,
            effects,
        ));
        self.labels = Some(pass);
        Ok(())
    }

    /// Starts the effects and the water simulations again at the next
    /// frame, with their random numbers drawn from `seed` (a dataset's
    /// sample: what it shows depends on its seed and time, never on the
    /// frames before it).
    pub fn restart(&self, seed: u64) {
        if let Some(e) = &self.effects {
            e.restart(seed);
        }
        self.water.restart(seed);
    }

    /// The labels of the last frame ([`Renderer::set_labels`]).
    pub fn read_labels(&self, gpu: &Gpu) -> Result<crate::dataset::FrameLabels, RenderError> {
        let Some(l) = &self.targets.labels else {
            return Err(RenderError::Gpu {
                what: "the labels",
                message: "the frame is not labelled".into(),
            });
        };
        let (w, h) = self.size();
        let ids = read_texture(gpu, &l.ids, w, h, 4)?;
        let values = read_texture(gpu, &l.values, w, h, 16)?;
        let effects = read_texture(gpu, &l.effects, w, h, 8)?;
        let wet = read_texture(gpu, &l.wet, w, h, 4)?;
        let lens = read_texture(gpu, &l.lens, w, h, 4)?;
        // the targets' texels are little-endian, as the CPUs we run on
        let halves: Vec<u16> = bytemuck::pod_collect_to_vec(&effects);
        Ok(crate::dataset::FrameLabels {
            width: w,
            height: h,
            ids: bytemuck::pod_collect_to_vec(&ids),
            values: bytemuck::pod_collect_to_vec(&values),
            effects: halves
                .chunks_exact(4)
                .map(|c| std::array::from_fn(|i| half::f16::from_bits(c[i]).to_f32()))
                .collect(),
            wet: image::RgbaImage::from_raw(w, h, wet).expect("the buffer holds the whole image"),
            lens: bytemuck::pod_collect_to_vec(&lens),
            lens_effects: self.effects().map_or(0, |e| e.lens_count()),
            effect_names: self.effect_names(),
        })
    }

    /// Sets the material's exposed parameters (by name) without rebuilding
    /// anything: only the uniform block is rewritten. Parameters not named
    /// take their defaults; names the material does not have, or values of
    /// another type, are ignored.
    pub fn set_parameters(&self, gpu: &Gpu, values: &BTreeMap<String, Value>) {
        if let Some(buffer) = &self.material.uniform {
            let bytes = uniform_bytes(&self.material_interface, values);
            gpu.queue.write_buffer(buffer, 0, &bytes);
        }
    }

    /// The water probe of the bound material (reading its textures): where
    /// the wheels stand in puddles.
    pub fn water_probe(&self) -> Option<&crate::material::WaterProbe> {
        self.water_probe.as_deref()
    }

    /// What binding the current material's fields did: per field, baked
    /// now or read from a cache, and how long it took.
    pub fn field_reports(&self) -> &[crate::fields::FieldReport] {
        &self.field_reports
    }

    /// Swaps the material: only its pipeline and bindings are built; the
    /// scene, targets and the other passes stay. On an error the old
    /// material stays.
    pub fn set_material(&mut self, gpu: &Gpu, material: &Material) -> Result<(), RenderError> {
        let (material, reports) = crate::fields::bind(gpu, material)?;
        let material = material.as_ref();
        self.material = material_pass(gpu, &self.frame_layout, &self.surfaces.layout, material)?;
        self.field_reports = reports;
        self.material_interface = material.interface.clone();
        self.water_probe = material.water.clone();
        self.material_swaps += 1;
        Ok(())
    }

    /// Sets the effects the frame runs (replacing those it had): their
    /// pipelines and particle buffers are built; the rest stays. On an
    /// error the old effects stay.
    pub fn set_effects(
        &mut self,
        gpu: &Gpu,
        effects: &[passes::effects::EffectModule],
    ) -> Result<(), RenderError> {
        let shared = self.shared(gpu);
        let built = passes::effects::EffectsPass::new(
            gpu,
            &shared,
            effects,
            &self.cars,
            &self.lights,
            &self.landings,
        )?;
        let before = self.effects.replace(built);
        if effects.is_empty() {
            self.effects = None;
        }
        if self.labels.is_some() {
            self.make_labels(gpu)?;
        }
        if let Err(e) = self.order_passes() {
            self.effects = before;
            self.order_passes()?;
            return Err(e);
        }
        self.bind_passes(gpu);
        Ok(())
    }

    /// Sets the water simulations (replacing those the frame had, and
    /// starting them again): `settings` are checked first, and on an error
    /// the old ones stay. `seed` draws the drops' impacts.
    pub fn set_water(
        &mut self,
        gpu: &Gpu,
        settings: &rainforge_presets::water::WaterSim,
        seed: u64,
    ) -> Result<(), RenderError> {
        let water = passes::water::WaterPass::new(gpu, settings, seed, &self.cars, &self.landings)?;
        let (a, b) = frame_groups(
            &gpu.device,
            &self.frame_layout,
            [&self.frame_buffer, &self.reflect_frame_buffer],
            &self.lighting_buffer,
            &water,
            [&self.rain_map, &self.sun_map],
        );
        self.frame_group = a;
        self.reflect_frame_group = b;
        self.water = water;
        Ok(())
    }

    fn water_pass(&self) -> &passes::water::WaterPass {
        &self.water
    }

    /// The water simulations' figures at the last frame: those the material
    /// samples, while they run.
    pub fn simulation_stats(
        &self,
        gpu: &Gpu,
    ) -> Result<Vec<(&'static str, passes::water::SimStats)>, RenderError> {
        let w = self.water_pass();
        let used = self.material.samples_water;
        Ok(w.stats(gpu)?
            .into_iter()
            .zip(used)
            .filter(|((_, s), used)| *used && s.steps > 0)
            .map(|(s, _)| s)
            .collect())
    }

    /// The water simulations (for tests and tools).
    pub fn water(&self) -> &passes::water::WaterPass {
        self.water_pass()
    }

    fn effects(&self) -> Option<&passes::effects::EffectsPass> {
        self.effects.as_ref()
    }

    /// The names of the effects the frame runs.
    pub fn effect_names(&self) -> Vec<String> {
        self.effects()
            .map(|e| e.names().into_iter().map(String::from).collect())
            .unwrap_or_default()
    }

    /// Each effect's figures at the last frame (waits for the GPU).
    pub fn effect_stats(
        &self,
        gpu: &Gpu,
    ) -> Result<Vec<(String, passes::effects::EffectStats)>, RenderError> {
        match self.effects() {
            Some(e) => e.stats(gpu),
            None => Ok(Vec::new()),
        }
    }

    /// The particle ring of effect `index` (for tests and tools), in the
    /// order of [`Renderer::effect_names`] (the lens effects last).
    pub fn effect_particles(
        &self,
        gpu: &Gpu,
        index: usize,
    ) -> Result<Vec<passes::effects::ParticleData>, RenderError> {
        match self.effects() {
            Some(e) => e.particles(gpu, index),
            None => Ok(Vec::new()),
        }
    }

    /// Sets the exposed parameters of the effect named `name`: only its
    /// uniform is rewritten.
    pub fn set_effect_parameters(&self, gpu: &Gpu, name: &str, values: &BTreeMap<String, Value>) {
        if let Some(e) = self.effects() {
            e.set_parameters(gpu, name, values);
        }
    }

    /// How many times [`Renderer::set_material`] swapped the material.
    pub fn material_swaps(&self) -> u64 {
        self.material_swaps
    }

    /// The frame-group layout (group 0), for callers building their own pipelines.
    pub fn frame_layout(&self) -> &wgpu::BindGroupLayout {
        &self.frame_layout
    }

    /// The output texture ([`OUTPUT`]: RGBA8 sRGB).
    pub fn output(&self) -> &wgpu::Texture {
        &self.targets.output
    }

    /// Writes the frame's uniforms and car geometry; returns the cars and
    /// the uniforms.
    fn write_uniforms(
        &self,
        gpu: &Gpu,
        f: &FrameState,
    ) -> (Vec<CarState>, FrameUniform, FrameUniform, LightingUniform) {
        let (w, h) = self.size();
        let (frame, reflected) = frame_uniforms(f, w, h, self.mirror_y);
        gpu.queue
            .write_buffer(&self.frame_buffer, 0, bytemuck::bytes_of(&frame));
        gpu.queue.write_buffer(
            &self.reflect_frame_buffer,
            0,
            bytemuck::bytes_of(&reflected),
        );
        // the cars where the frame's time puts them
        let mut car_vertices = Vec::new();
        let mut car_lights = Vec::new();
        let cars = self.cars_of(f);
        crate::scene::traffic::geometry(&cars, &mut car_vertices, &mut car_lights);
        self.geometry.cars.write(gpu, &car_vertices, f.night);
        self.surfaces.write(gpu, f.night);
        let mut u = lighting_uniform(f, self.lights.iter().chain(&car_lights), w, h);
        u.fog_color[3] = self.mirror_y;
        gpu.queue
            .write_buffer(&self.lighting_buffer, 0, bytemuck::bytes_of(&u));
        (cars, frame, reflected, u)
    }

    /// The cars at `time` seconds, over a water film of `film_mm`: where
    /// they are, how fast, and their wheels.
    pub fn cars_at(&self, time: f32, film_mm: f32) -> Vec<CarState> {
        self.cars.iter().map(|c| c.at(time, film_mm)).collect()
    }

    /// Whether far surfaces are drawn at coarser levels of detail (on
    /// unless turned off; [`crate::scene::lod`]).
    pub fn set_lod(&self, on: bool) {
        self.surfaces
            .lod
            .store(on, std::sync::atomic::Ordering::Relaxed);
    }

    /// Triangles of the scene's surfaces drawn (every pass) since this was
    /// last asked.
    pub fn take_drawn_triangles(&self) -> u64 {
        self.surfaces
            .drawn
            .swap(0, std::sync::atomic::Ordering::Relaxed)
    }

    /// The standing water (0 to 1 of the frame's puddle depth) under a
    /// wheel touching `at`: the graph of the surface there evaluated at its
    /// uv (the road's material on a road surface or the ground plane).
    pub fn puddle_under(&self, f: &FrameState, at: glam::Vec3) -> f32 {
        self.wheel_water.puddle(f, self.water_probe.as_deref(), at)
    }

    /// The name of the lane car `id` drives.
    pub fn lane_of(&self, id: u32) -> Option<&str> {
        self.cars
            .iter()
            .find(|c| c.id == id)
            .map(|c| c.lane.name.as_str())
    }

    /// The cars of a frame: at its time, its traffic speed, over its film.
    pub fn cars_of(&self, f: &FrameState) -> Vec<CarState> {
        self.cars
            .iter()
            .map(|c| c.with_speed(f.car_speed_kmh).at(f.time, f.water_film_mm))
            .collect()
    }

    /// Renders one frame into the output texture and waits for the GPU.
    pub fn render(&self, gpu: &Gpu, f: &FrameState) -> Result<(), RenderError> {
        self.render_passes(gpu, f, false).map(|_| ())
    }

    /// Renders one frame with each pass submitted and waited for on its own,
    /// and returns the time of each.
    pub fn render_timed(
        &self,
        gpu: &Gpu,
        f: &FrameState,
    ) -> Result<Vec<(&'static str, std::time::Duration)>, RenderError> {
        self.render_passes(gpu, f, true)
    }

    fn render_passes(
        &self,
        gpu: &Gpu,
        f: &FrameState,
        timed: bool,
    ) -> Result<Vec<(&'static str, std::time::Duration)>, RenderError> {
        let (cars, frame, reflect_frame, lighting) = self.write_uniforms(gpu, f);
        let scopes = gpu.scopes();
        let wait = || {
            gpu.device
                .poll(wgpu::PollType::wait_indefinitely())
                .map_err(|e| RenderError::Gpu {
                    what: "waiting for the frame",
                    message: e.to_string(),
                })
        };
        let ctx = self.context(f, &cars, [&frame, &reflect_frame], &lighting);
        let mut times = Vec::new();
        let list = self.passes();
        for &i in &self.order.prepare {
            let pass = list[i];
            if pass.enabled(f) {
                let start = std::time::Instant::now();
                pass.prepare(gpu, &ctx)?;
                if let (true, Some(name)) = (timed, pass.prepare_name()) {
                    // the steps the frame ran, waited for
                    wait()?;
                    times.push((name, start.elapsed()));
                }
            }
        }
        let mut enc = gpu
            .device
            .create_command_encoder(&wgpu::CommandEncoderDescriptor {
                label: Some("frame"),
            });
        for &i in &self.order.encode {
            let pass = list[i];
            if !pass.enabled(f) {
                continue;
            }
            let start = std::time::Instant::now();
            pass.encode(&ctx, &mut enc);
            if timed {
                let done = std::mem::replace(
                    &mut enc,
                    gpu.device.create_command_encoder(&Default::default()),
                );
                gpu.queue.submit([done.finish()]);
                wait()?;
                times.push((pass.name(), start.elapsed()));
            }
        }
        gpu.queue.submit([enc.finish()]);
        wait()?;
        scopes.finish(gpu, "the frame")?;
        Ok(times)
    }

    /// For an embedding ([`crate::looks`]): the frame's uniforms written,
    /// and the water simulations and the effects stepped to its time. No
    /// pass of the scene runs (the host draws its own).
    pub(crate) fn host_prepare(&self, gpu: &Gpu, f: &FrameState) -> Result<(), RenderError> {
        let (cars, frame, reflect_frame, lighting) = self.write_uniforms(gpu, f);
        let scopes = gpu.scopes();
        let ctx = self.context(f, &cars, [&frame, &reflect_frame], &lighting);
        let list = self.passes();
        // the list: the water, the scene's passes, the effects, the labels
        let scene = 1..=self.passes.len();
        for &i in self.order.prepare.iter().filter(|i| !scene.contains(i)) {
            if list[i].enabled(f) {
                list[i].prepare(gpu, &ctx)?;
            }
        }
        scopes.finish(gpu, "the looks' steps")
    }

    /// For an embedding: the effects of frame `f` (prepared last) encoded
    /// over the renderer's radiance and depth, which the embedding filled
    /// from the host's frame. Returns whether there were any.
    pub(crate) fn host_encode_effects(
        &self,
        gpu: &Gpu,
        f: &FrameState,
        enc: &mut wgpu::CommandEncoder,
    ) -> bool {
        let Some(effects) = self.effects.as_ref().filter(|e| e.enabled(f)) else {
            return false;
        };
        let (cars, frame, reflect_frame, lighting) = self.write_uniforms(gpu, f);
        let ctx = self.context(f, &cars, [&frame, &reflect_frame], &lighting);
        effects.encode(&ctx, enc);
        true
    }

    /// The cars of an embedding's host at a time, which the effects' wheel
    /// emitters read instead of the scene's (none: the scene's).
    pub(crate) fn set_host_cars(&self, cars: Option<(f32, Vec<CarState>)>) {
        if let Some(e) = &self.effects
            && let Ok(mut h) = e.host_cars.lock()
        {
            *h = cars;
        }
    }

    /// The lights that stand still (an embedding's host's), instead of the
    /// scene's: what lights the frame and the effects, and what glows.
    pub(crate) fn set_lights(&mut self, lights: &[Light]) {
        if self.lights != lights {
            self.lights = lights.to_vec();
            if let Some(e) = &mut self.effects {
                e.lights = lights.to_vec();
            }
        }
    }

    /// How many of the effects are lens effects (drawn last).
    pub(crate) fn lens_count(&self) -> usize {
        self.effects().map_or(0, |e| e.lens_count())
    }

    /// The rain-occlusion map (for an embedding, which draws it from the
    /// host's depth).
    pub(crate) fn rain_map(&self) -> &crate::resources::rain_map::RainMap {
        &self.rain_map
    }

    /// The render targets (for an embedding, which fills the radiance and
    /// the depth from the host's frame).
    pub(crate) fn targets(&self) -> &Targets {
        &self.targets
    }

    /// The frame group (group 0: the frame and lighting uniforms).
    pub(crate) fn frame_group(&self) -> &wgpu::BindGroup {
        &self.frame_group
    }

    /// What the passes read of frame `f`.
    fn context<'a>(
        &'a self,
        f: &'a FrameState,
        cars: &'a [CarState],
        [frame, reflect_frame]: [&'a FrameUniform; 2],
        lighting: &'a LightingUniform,
    ) -> FrameContext<'a> {
        FrameContext {
            targets: &self.targets,
            state: f,
            frame_group: &self.frame_group,
            reflect_frame_group: &self.reflect_frame_group,
            geometry: &self.geometry,
            cars,
            material: &self.material,
            surface_materials: &self.surface_materials,
            surfaces: &self.surfaces,
            water: self.water_probe.as_deref(),
            wheel_water: &self.wheel_water,
            landing_feed: self.water_pass().landing_feed(f, &self.material),
            material_generation: self.material_swaps,
            frame,
            reflect_frame,
            lighting,
            tone_mapped_later: self.effects().is_some_and(|e| passes::Pass::enabled(e, f)),
        }
    }

    /// Draws the effects of the last frame (`f`, rendered last) again, over
    /// `radiance` instead of that frame's surfaces (linear, a pixel each,
    /// row by row: the reference's traced image), without stepping them:
    /// [`Renderer::read_hdr`] and [`Renderer::read_rgba`] then give the
    /// composite. Nothing is drawn where the frame has no effects.
    pub fn composite_effects(
        &self,
        gpu: &Gpu,
        f: &FrameState,
        radiance: &[[f32; 3]],
    ) -> Result<bool, RenderError> {
        let Some(effects) = &self.effects else {
            return Ok(false);
        };
        if !effects.enabled(f) {
            return Ok(false);
        }
        let (w, h) = self.size();
        if radiance.len() != (w * h) as usize {
            return Err(RenderError::Size(w, h));
        }
        let texture = &self.targets.hdr_texture;
        let bytes: Vec<u8> = if texture.format() == wgpu::TextureFormat::Rgba32Float {
            bytemuck::cast_slice(
                &radiance
                    .iter()
                    .flat_map(|c| [c[0], c[1], c[2], 1.0])
                    .collect::<Vec<f32>>(),
            )
            .to_vec()
        } else {
            radiance
                .iter()
                .flat_map(|c| [c[0], c[1], c[2], 1.0])
                .flat_map(|v| half::f16::from_f32(v).to_le_bytes())
                .collect()
        };
        let texel = bytes.len() as u32 / (w * h);
        let scopes = gpu.scopes();
        gpu.queue.write_texture(
            texture.as_image_copy(),
            &bytes,
            wgpu::TexelCopyBufferLayout {
                offset: 0,
                bytes_per_row: Some(texel * w),
                rows_per_image: Some(h),
            },
            wgpu::Extent3d {
                width: w,
                height: h,
                depth_or_array_layers: 1,
            },
        );
        let (cars, frame, reflect_frame, lighting) = self.write_uniforms(gpu, f);
        let ctx = self.context(f, &cars, [&frame, &reflect_frame], &lighting);
        let mut enc = gpu
            .device
            .create_command_encoder(&wgpu::CommandEncoderDescriptor {
                label: Some("effects over the reference"),
            });
        effects.encode(&ctx, &mut enc);
        gpu.queue.submit([enc.finish()]);
        gpu.device
            .poll(wgpu::PollType::wait_indefinitely())
            .map_err(|e| RenderError::Gpu {
                what: "waiting for the effects",
                message: e.to_string(),
            })?;
        scopes.finish(gpu, "the effects over the reference")?;
        Ok(true)
    }

    /// Reads the output back (sRGB-encoded RGBA8).
    pub fn read_rgba(&self, gpu: &Gpu) -> Result<image::RgbaImage, RenderError> {
        let (w, h) = self.size();
        let pixels = read_texture(gpu, &self.targets.output, w, h, 4)?;
        Ok(image::RgbaImage::from_raw(w, h, pixels).expect("the buffer holds the whole image"))
    }

    /// Reads the linear HDR radiance before tone mapping, RGBA per pixel.
    pub fn read_hdr(&self, gpu: &Gpu) -> Result<Vec<[f32; 4]>, RenderError> {
        let (w, h) = self.size();
        if self.targets.hdr_texture.format() == wgpu::TextureFormat::Rgba32Float {
            let bytes = read_texture(gpu, &self.targets.hdr_texture, w, h, 16)?;
            return Ok(bytemuck::pod_collect_to_vec(&bytes)
                .chunks_exact(4)
                .map(|p: &[f32]| [p[0], p[1], p[2], p[3]])
                .collect());
        }
        let bytes = read_texture(gpu, &self.targets.hdr_texture, w, h, 8)?;
        Ok(bytes
            .chunks_exact(8)
            .map(|p| {
                let c = |i: usize| half::f16::from_le_bytes([p[2 * i], p[2 * i + 1]]).to_f32();
                [c(0), c(1), c(2), c(3)]
            })
            .collect())
    }
}

/// The frame groups (group 0) of the main and the mirrored camera.
fn frame_groups(
    device: &wgpu::Device,
    layout: &wgpu::BindGroupLayout,
    frames: [&wgpu::Buffer; 2],
    lighting: &wgpu::Buffer,
    water: &passes::water::WaterPass,
    [rain_map, sun_map]: [&crate::resources::rain_map::RainMap; 2],
) -> (wgpu::BindGroup, wgpu::BindGroup) {
    let group = |buf: &wgpu::Buffer| {
        let [w2, w3, w4, w5] = water.frame_bindings();
        let [r6, r7] = rain_map.bindings();
        let [s8, s9] = sun_map.bindings();
        device.create_bind_group(&wgpu::BindGroupDescriptor {
            label: Some("frame"),
            layout,
            entries: &[
                wgpu::BindGroupEntry {
                    binding: 0,
                    resource: buf.as_entire_binding(),
                },
                wgpu::BindGroupEntry {
                    binding: 1,
                    resource: lighting.as_entire_binding(),
                },
                w2,
                w3,
                w4,
                w5,
                r6,
                r7,
                s8,
                s9,
            ],
        })
    };
    (group(frames[0]), group(frames[1]))
}
