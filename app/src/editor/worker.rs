//! Work off the UI thread: compiling the graph, and rendering the preview.
//!
//! Both workers take the newest request and drop older ones still queued, so
//! a burst of edits (a slider drag) costs one compilation, not one per frame.

use rainforge_codegen::{CompileError, CompiledShader, Interface};
use rainforge_graph::{Graph, Value};
use rainforge_runtime::passes::effects::EffectModule;
use rainforge_runtime::renderer::{FrameState, Gpu, Material, Renderer};
use rainforge_runtime::scene::{self, SceneOptions};
use std::collections::BTreeMap;
use std::path::PathBuf;
use std::sync::mpsc::{Receiver, Sender, channel};
use std::time::{Duration, Instant};

/// Something to tell the UI that a result is waiting.
pub type Wake = Box<dyn Fn() + Send + 'static>;

/// The result of compiling one revision of the graph.
pub struct CompileOutcome {
    pub revision: u64,
    pub result: Result<CompiledShader, CompileError>,
    pub elapsed: Duration,
}

/// A thread that runs `work` on the newest job sent (older ones still
/// queued are dropped: a burst of edits costs one run) and sends each
/// result back, waking the UI.
pub fn spawn_latest<J: Send + 'static, R: Send + 'static>(
    name: &str,
    work: impl Fn(J) -> R + Send + 'static,
    wake: Wake,
) -> (Sender<J>, Receiver<R>) {
    let (jobs, job_rx) = channel::<J>();
    let (result_tx, results) = channel();
    std::thread::Builder::new()
        .name(name.into())
        .spawn(move || {
            while let Ok(mut job) = job_rx.recv() {
                while let Ok(newer) = job_rx.try_recv() {
                    job = newer;
                }
                if result_tx.send(work(job)).is_err() {
                    break;
                }
                wake();
            }
        })
        .expect("a thread can be started");
    (jobs, results)
}

/// Compiles graphs on a thread of its own.
pub struct Compiler {
    jobs: Sender<(u64, Graph)>,
    results: Receiver<CompileOutcome>,
    /// The newest revision sent.
    pub requested: Option<u64>,
}

impl Compiler {
    pub fn spawn(wake: Wake) -> Compiler {
        let (jobs, results) = spawn_latest(
            "rainforge-compile",
            |(revision, graph): (u64, Graph)| {
                let start = Instant::now();
                let result = rainforge_codegen::compile(&graph);
                CompileOutcome {
                    revision,
                    result,
                    elapsed: start.elapsed(),
                }
            },
            wake,
        );
        Compiler {
            jobs,
            results,
            requested: None,
        }
    }

    pub fn request(&mut self, revision: u64, graph: Graph) {
        self.requested = Some(revision);
        let _ = self.jobs.send((revision, graph));
    }

    /// The newest outcome that has arrived, if any.
    pub fn poll(&mut self) -> Option<CompileOutcome> {
        let mut last = None;
        while let Ok(o) = self.results.try_recv() {
            last = Some(o);
        }
        last
    }

    /// Waits for the outcome of the newest request.
    pub fn wait(&mut self, timeout: Duration) -> Option<CompileOutcome> {
        let want = self.requested?;
        let deadline = Instant::now() + timeout;
        loop {
            let left = deadline.checked_duration_since(Instant::now())?;
            match self.results.recv_timeout(left) {
                Ok(o) if o.revision >= want => return Some(o),
                Ok(_) => continue,
                Err(_) => return None,
            }
        }
    }
}

/// A compiled material and where its textures are.
pub struct MaterialSource {
    pub wgsl: String,
    pub interface: Interface,
    pub textures: BTreeMap<String, PathBuf>,
    /// Fields baked (or taken from the cache) for the other bindings.
    pub fields: Vec<rainforge_runtime::fields::FieldSource>,
    /// Where the material holds standing water (the wheels' puddles).
    pub water: Option<std::sync::Arc<rainforge_runtime::material::WaterProbe>>,
}

impl MaterialSource {
    fn load(self) -> Result<Material, String> {
        let mut textures = BTreeMap::new();
        for (name, path) in &self.textures {
            let img = rainforge_runtime::preset::load_texture(path)
                .map_err(|e| format!("texture {name:?}: {e}"))?;
            textures.insert(name.clone(), img);
        }
        Ok(Material {
            wgsl: self.wgsl,
            interface: self.interface,
            textures,
            fields: self.fields,
            water: self.water,
        })
    }
}

/// What the preview worker is asked to do.
enum PreviewMsg {
    /// A new material: WGSL, interface and texture files by binding name;
    /// the renderer swaps it in (the first one builds the renderer).
    Material(Box<MaterialSource>),
    Parameters(BTreeMap<String, Value>),
    /// The effects the preview runs (replacing those it had).
    Effects(Vec<EffectModule>),
    /// New parameter values of the effect of that name (uniforms only).
    EffectParameters(String, BTreeMap<String, Value>),
    /// The water simulations' settings and seed (the preset's).
    Water(rainforge_presets::water::WaterSim, u64),
    /// Which output of a field graph the preview shows.
    FieldOutput(usize),
    /// The seed a field graph's preview bakes with.
    FieldSeed(u32),
    Frame(FrameState, u32, u32),
    /// The scene the preview draws instead of the built-in street, before
    /// its first material.
    Scene(Box<rainforge_runtime::scene::file::LoadedScene>),
}

/// Texels a side of the editor's field bakes.
pub const FIELD_PREVIEW_SIZE: u32 = 256;

/// A baked field output as a preview: tiled 2 x 2 (so that seams would
/// show) in a `w` x `h` image, on a dark ground.
pub fn field_preview(o: &rainforge_runtime::bake::Baked, w: u32, h: u32) -> image::RgbaImage {
    let mut img = image::RgbaImage::from_pixel(w, h, image::Rgba([24, 24, 28, 255]));
    let n = o.size;
    let side = (w.min(h) / 2).max(1);
    let (x0, y0) = ((w - 2 * side.min(w / 2)) / 2, (h - 2 * side.min(h / 2)) / 2);
    let byte = |v: f32| (v.clamp(0.0, 1.0) * 255.0).round() as u8;
    for y in 0..(2 * side).min(h) {
        for x in 0..(2 * side).min(w) {
            let (tx, ty) = ((x % side) * n / side, (y % side) * n / side);
            let c = |k: usize| byte(o.value(tx, ty, k.min(o.channels - 1)));
            let px = match o.channels {
                1 => [c(0), c(0), c(0), 255],
                _ => [c(0), c(1), c(2), 255],
            };
            if x0 + x < w && y0 + y < h {
                img.put_pixel(x0 + x, y0 + y, image::Rgba(px));
            }
        }
    }
    img
}

/// A rendered preview frame, or why there is none.
pub enum PreviewEvent {
    Image {
        image: image::RgbaImage,
        render: Duration,
        /// On the first frame after a new material: how long building its
        /// pipeline took (the renderer swaps the material, nothing else).
        swap: Option<Duration>,
        /// Renderers built and materials swapped so far.
        builds: u64,
        swaps: u64,
        /// The number of the last message to the preview this frame
        /// reflects (see [`Preview::sent`]).
        seen: u64,
    },
    Error(String),
    /// The adapter the preview renders on.
    Adapter(String),
}

/// Renders the preview on a thread of its own with its own device, so a
/// slow frame (a software rasteriser) never stalls the editor.
pub struct Preview {
    tx: Option<Sender<(u64, PreviewMsg)>>,
    rx: Receiver<PreviewEvent>,
    /// Messages sent so far: each frame says up to which it reflects.
    sent: std::sync::atomic::AtomicU64,
    thread: Option<std::thread::JoinHandle<()>>,
}

impl Drop for Preview {
    /// Closes the preview's channel and waits for its thread to drop its
    /// device (at most the frame it is rendering): a process that exits
    /// while a software driver still renders on another thread can die of
    /// a signal as the driver is torn down.
    fn drop(&mut self) {
        self.tx = None;
        if let Some(t) = self.thread.take() {
            let _ = t.join();
        }
    }
}

impl Preview {
    pub fn spawn(wake: Wake) -> Preview {
        let (tx, msg_rx) = channel::<(u64, PreviewMsg)>();
        let (event_tx, rx) = channel();
        let thread = std::thread::Builder::new()
            .name("rainforge-preview".into())
            .spawn(move || preview_loop(msg_rx, event_tx, wake))
            .expect("a thread can be started");
        Preview {
            tx: Some(tx),
            rx,
            sent: Default::default(),
            thread: Some(thread),
        }
    }

    fn send(&self, msg: PreviewMsg) {
        let n = self.sent.fetch_add(1, std::sync::atomic::Ordering::Relaxed) + 1;
        if let Some(tx) = &self.tx {
            let _ = tx.send((n, msg));
        }
    }

    /// How many messages (materials, values, frames wanted) were sent: a
    /// frame whose `seen` is at least this shows all of them.
    pub fn sent(&self) -> u64 {
        self.sent.load(std::sync::atomic::Ordering::Relaxed)
    }

    pub fn set_material(&self, source: MaterialSource) {
        self.send(PreviewMsg::Material(Box::new(source)));
    }

    pub fn set_parameters(&self, values: BTreeMap<String, Value>) {
        self.send(PreviewMsg::Parameters(values));
    }

    /// The effects to run over the material (an effect graph being edited,
    /// or a preset's effects).
    pub fn set_effects(&self, effects: Vec<EffectModule>) {
        self.send(PreviewMsg::Effects(effects));
    }

    /// New parameter values of one effect: only its uniform is rewritten.
    pub fn set_effect_parameters(&self, name: &str, values: BTreeMap<String, Value>) {
        self.send(PreviewMsg::EffectParameters(name.to_string(), values));
    }

    /// The water simulations to run (the preset's settings and seed).
    pub fn set_water(&self, water: rainforge_presets::water::WaterSim, seed: u64) {
        self.send(PreviewMsg::Water(water, seed));
    }

    /// The output of a field graph to show (by its index).
    pub fn set_field_output(&self, index: usize) {
        self.send(PreviewMsg::FieldOutput(index));
    }

    /// The seed the field graph's preview bakes with.
    pub fn set_field_seed(&self, seed: u32) {
        self.send(PreviewMsg::FieldSeed(seed));
    }

    /// The scene to draw instead of the built-in street (sent before the
    /// first material; later, it replaces the renderer at the next one).
    pub fn set_scene(&self, scene: rainforge_runtime::scene::file::LoadedScene) {
        self.send(PreviewMsg::Scene(Box::new(scene)));
    }

    pub fn render(&self, frame: FrameState, width: u32, height: u32) {
        self.send(PreviewMsg::Frame(frame, width, height));
    }

    pub fn poll(&self) -> Vec<PreviewEvent> {
        self.rx.try_iter().collect()
    }

    /// Waits for the next event.
    pub fn wait(&self, timeout: Duration) -> Option<PreviewEvent> {
        self.rx.recv_timeout(timeout).ok()
    }
}

fn preview_loop(rx: Receiver<(u64, PreviewMsg)>, tx: Sender<PreviewEvent>, wake: Wake) {
    let send = |e: PreviewEvent| {
        let ok = tx.send(e).is_ok();
        wake();
        ok
    };
    let gpu = match Gpu::new() {
        Ok(g) => g,
        Err(e) => {
            send(PreviewEvent::Error(format!("no preview: {e}")));
            // Keep draining so senders never block or fail loudly.
            while rx.recv().is_ok() {}
            return;
        }
    };
    send(PreviewEvent::Adapter(gpu.adapter_name()));
    let mut scene = scene::build(&SceneOptions::default());
    let mut bindings: Vec<rainforge_runtime::scene::binding::Binding> = Vec::new();
    let mut bound: Vec<Material> = Vec::new();
    let mut renderer: Option<Renderer> = None;
    let mut builds = 0u64;
    let mut params = BTreeMap::new();
    let mut frame: Option<(FrameState, u32, u32)> = None;
    // kept across messages until there is a frame to render them with
    let mut material = None;
    let mut new_params = None;
    let mut effects: Option<Vec<EffectModule>> = None;
    let mut effect_params: BTreeMap<String, BTreeMap<String, Value>> = BTreeMap::new();
    // the water wanted, and what the renderer runs
    let mut water: Option<(rainforge_presets::water::WaterSim, u64)> = None;
    let mut water_set: Option<(rainforge_presets::water::WaterSim, u64, u64)> = None;
    // a field graph: its module, its bake (redone when it or its values
    // change) and the output shown
    let mut field: Option<Box<MaterialSource>> = None;
    let mut field_bake: Option<rainforge_runtime::bake::Bake> = None;
    let mut field_output = 0usize;
    let mut field_seed = 0u32;
    let mut seen = 0u64;
    while let Ok(first) = rx.recv() {
        for (n, msg) in std::iter::once(first).chain(rx.try_iter()) {
            seen = n;
            match msg {
                PreviewMsg::Material(m) => material = Some(m),
                PreviewMsg::Parameters(v) => new_params = Some(v),
                PreviewMsg::Effects(e) => {
                    effect_params.clear();
                    effects = Some(e);
                }
                PreviewMsg::EffectParameters(name, v) => {
                    effect_params.insert(name, v);
                }
                PreviewMsg::Water(w, seed) => water = Some((w, seed)),
                PreviewMsg::FieldOutput(i) => field_output = i,
                PreviewMsg::FieldSeed(s) => {
                    if s != field_seed {
                        field_seed = s;
                        field_bake = None;
                    }
                }
                PreviewMsg::Frame(f, w, h) => frame = Some((f, w, h)),
                PreviewMsg::Scene(loaded) => {
                    scene = loaded.scene;
                    // the built-in street's traffic, on the scene's lanes
                    let options = SceneOptions::default();
                    scene.drive(options.seed, Some(&options.traffic));
                    bindings = loaded.bindings;
                    bound = loaded.bound;
                    // built again with the next material
                    renderer = None;
                }
            }
        }
        let Some((state, w, h)) = frame else { continue };
        // a field graph is baked and shown flat, not on the road
        if material
            .as_ref()
            .is_some_and(|m| m.interface.field.is_some())
        {
            field = material.take();
            field_bake = None;
        } else if material.is_some() {
            field = None;
        }
        if let Some(f) = &field {
            if let Some(v) = new_params.take() {
                params = v;
                field_bake = None;
            }
            let start = Instant::now();
            if field_bake.is_none() {
                // its pictures came as the material's textures
                let images: rainforge_runtime::bake::FieldImages = f
                    .textures
                    .iter()
                    .filter_map(|(k, path)| {
                        let img = rainforge_runtime::preset::load_texture(path).ok()?;
                        Some((k.clone(), std::sync::Arc::new(img)))
                    })
                    .collect();
                match rainforge_runtime::bake::bake_with(
                    &gpu,
                    &f.wgsl,
                    &f.interface,
                    FIELD_PREVIEW_SIZE,
                    field_seed,
                    &params,
                    &images,
                ) {
                    Ok(b) => field_bake = Some(b),
                    Err(e) => {
                        if !send(PreviewEvent::Error(e.to_string())) {
                            return;
                        }
                        continue;
                    }
                }
            }
            if let Some(o) = field_bake.as_ref().and_then(|b| {
                b.outputs
                    .get(field_output.min(b.outputs.len().saturating_sub(1)))
            }) {
                let event = PreviewEvent::Image {
                    image: field_preview(o, w, h),
                    render: start.elapsed(),
                    swap: None,
                    builds,
                    swaps: 0,
                    seen,
                };
                if !send(event) {
                    return;
                }
            }
            continue;
        }
        let mut swap = None;
        if let Some(source) = material.take() {
            let start = Instant::now();
            // the first material builds the renderer; later ones only swap
            // the material's pipeline and bindings
            let done = source.load().and_then(|m| match renderer.as_mut() {
                Some(r) => r.set_material(&gpu, &m).map_err(|e| e.to_string()),
                None => Renderer::with_bindings(&gpu, &m, &scene, &bindings, &bound, w, h)
                    .map(|r| {
                        builds += 1;
                        renderer = Some(r);
                    })
                    .map_err(|e| e.to_string()),
            });
            match done {
                Ok(()) => {
                    swap = Some(start.elapsed());
                    // A new material starts from its own defaults.
                    params.clear();
                }
                // The last good renderer stays on screen.
                Err(e) => {
                    if !send(PreviewEvent::Error(e)) {
                        return;
                    }
                }
            }
        }
        let Some(r) = renderer.as_mut() else { continue };
        if let Some(v) = new_params.take() {
            params = v;
        }
        r.set_parameters(&gpu, &params);
        if let Some(fx) = effects.take() {
            // on an error the effects that ran stay
            if let Err(e) = r.set_effects(&gpu, &fx)
                && !send(PreviewEvent::Error(e.to_string()))
            {
                return;
            }
        }
        for (name, values) in &effect_params {
            r.set_effect_parameters(&gpu, name, values);
        }
        // a new renderer starts with the default water: set it again
        if let Some((w, seed)) = water
            && water_set != Some((w, seed, builds))
        {
            water_set = Some((w, seed, builds));
            if let Err(e) = r.set_water(&gpu, &w, seed)
                && !send(PreviewEvent::Error(e.to_string()))
            {
                return;
            }
        }
        if r.size() != (w, h) && r.resize(&gpu, w, h).is_err() {
            continue;
        }
        let start = Instant::now();
        let result = r.render(&gpu, &state).and_then(|_| r.read_rgba(&gpu));
        let event = match result {
            Ok(image) => PreviewEvent::Image {
                image,
                render: start.elapsed(),
                swap,
                builds,
                swaps: r.material_swaps(),
                seen,
            },
            Err(e) => PreviewEvent::Error(e.to_string()),
        };
        if !send(event) {
            return;
        }
    }
}
