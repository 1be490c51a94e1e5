//! The live preview: the renderer's worker, the image it sends back, its
//! camera and clock controls, and what is sent to it when the session's
//! document compiles or its preset-level state changes. It reads the
//! session; the one thing it changes there is the rain clock while playing.

use super::session::{Good, Session};
use super::worker::{self, MaterialSource, Preview, PreviewEvent};
use egui::{Color32, Pos2, Rect, Vec2};
use rainforge_graph::{Graph, Value};
use rainforge_runtime::preset::frame_at;
use rainforge_runtime::renderer::FrameState;
use rainforge_runtime::scene::CameraPreset;
use std::collections::BTreeMap;
use std::path::Path;
use std::time::{Duration, Instant};

/// What the preview looks through: a camera of the scene it draws (one the
/// scene animates moves along its animation; `ego` rides the traffic's
/// lane), or the preset's `camera_path`.
#[derive(Debug, Clone, PartialEq)]
pub enum View {
    /// A camera of the scene by name, or `ego`
    /// ([`rainforge_runtime::scene::rig::rig_of`], as `render --camera`).
    Named(String),
    /// The preset's `camera_path` (as `render` follows it).
    Path,
}

/// The preview's camera: a view, or an effect's close-up, turned and
/// pulled by orbit drags.
#[derive(Debug, Clone, PartialEq)]
pub struct PreviewCamera {
    pub view: View,
    /// An effect graph's close-up (`Camera::effect_view`) in place of the
    /// view's camera.
    pub close_up: Option<rainforge_runtime::scene::Camera>,
    pub yaw: f32,
    pub pitch: f32,
    pub zoom: f32,
}

impl PreviewCamera {
    pub fn of(view: View) -> PreviewCamera {
        PreviewCamera {
            view,
            close_up: None,
            yaw: 0.0,
            pitch: 0.0,
            zoom: 1.0,
        }
    }

    fn named(name: &str) -> PreviewCamera {
        PreviewCamera::of(View::Named(name.into()))
    }

    fn close_up(c: rainforge_runtime::scene::Camera) -> PreviewCamera {
        PreviewCamera {
            close_up: Some(c),
            ..PreviewCamera::named(DEFAULT_CAMERA)
        }
    }

    /// Whether this is the view `other` picks (whatever the orbit).
    fn shows(&self, other: &PreviewCamera) -> bool {
        self.view == other.view && self.close_up == other.close_up
    }

    /// `c` turned and pulled by the orbit drags about its target.
    fn orbit(&self, mut c: rainforge_runtime::scene::Camera) -> rainforge_runtime::scene::Camera {
        if self.yaw == 0.0 && self.pitch == 0.0 && self.zoom == 1.0 {
            return c;
        }
        let arm = c.position - c.target;
        let rot = glam::Quat::from_rotation_y(self.yaw);
        let side = arm.cross(c.up).normalize_or_zero();
        let tilt = if side.length_squared() > 0.0 {
            glam::Quat::from_axis_angle(side, self.pitch)
        } else {
            glam::Quat::IDENTITY
        };
        let arm = rot * tilt * arm * self.zoom;
        c.position = c.target + arm;
        if c.position.y < 0.3 {
            c.position.y = 0.3;
        }
        c
    }
}

use rainforge_runtime::scene::rig::{CameraAt, CameraRig, DEFAULT_CAMERA};

/// How long a structural edit took to reach the screen: compiling the graph
/// (off the UI thread), building the new material pipeline, one frame.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct StructuralEdit {
    pub compile: Duration,
    pub pipeline: Duration,
    pub frame: Duration,
}

impl StructuralEdit {
    pub fn total(&self) -> Duration {
        self.compile + self.pipeline + self.frame
    }
}

/// The live preview's state.
pub struct LivePreview {
    worker: Option<Preview>,
    tex: Option<egui::TextureHandle>,
    /// Frames received.
    pub frames: u64,
    /// The last message to the worker the last frame shows.
    seen: u64,
    /// Renderers the worker built, and materials it swapped into one.
    pub builds: u64,
    pub swaps: u64,
    /// The last structural edit's way to new pixels.
    pub structural_edit: Option<StructuralEdit>,
    /// A hash of the last image's pixels.
    pub hash: u64,
    pub status: String,
    pub render: Option<Duration>,
    /// The last frame's size in pixels.
    pub last_size: [usize; 2],
    /// Render time of the last frame at full resolution, and that width.
    full_render: Option<Duration>,
    full_width: u32,
    /// Render time of the last frame at full resolution with the rain
    /// clock running (the effects carrying on, not starting).
    playing_render: Option<Duration>,
    /// Where the image is on screen.
    pub rect: Option<Rect>,
    sent: Option<(FrameState, u32, u32)>,
    /// The output a field graph's preview shows.
    field_output: usize,
    /// The seed the field preview bakes with (as `bake --seed`).
    field_seed: u32,
    pub paused: bool,
    /// Whether the rain clock runs (a minute of rain a second).
    pub playing: bool,
    /// How far the rain clock has run ahead of the document's time, s: the
    /// preview's own, so that a playing clock edits nothing (the time
    /// slider sets the document's time and starts the clock from it).
    pub clock_s: f32,
    pub reflections: bool,
    pub camera: PreviewCamera,
    /// The camera's clock, s: how far a moving view (a camera path, a
    /// scene's animated camera, `ego`) has gone; it runs in real time while
    /// the rain clock plays.
    pub ride_s: f32,
    /// The scene the preview draws (its cameras, animations and lanes are
    /// the views).
    scene: std::sync::Arc<rainforge_runtime::Scene>,
    /// The close-up of the effect graph being edited (none for materials
    /// and for effects that fill the view).
    pub effect_view: Option<rainforge_runtime::scene::Camera>,
}

impl LivePreview {
    /// Draws `scene` instead of the built-in street; a view it has not
    /// gives way to its default one.
    pub fn set_scene(&mut self, scene: rainforge_runtime::scene::file::LoadedScene) {
        let mut views = scene.scene.clone();
        let options = rainforge_runtime::SceneOptions::default();
        views.drive(options.seed, Some(&options.traffic));
        self.scene = std::sync::Arc::new(views);
        if let View::Named(n) = &self.camera.view
            && !rainforge_runtime::scene::rig::camera_names(&self.scene).contains(n)
        {
            self.camera = PreviewCamera::named(DEFAULT_CAMERA);
        }
        self.sent = None;
        if let Some(w) = &self.worker {
            w.set_scene(scene);
        }
    }

    /// The view a document opens with: its camera path where it has one
    /// (as `render` follows it), else the scene's driver, from the start.
    pub fn open_view(&mut self, session: &Session) {
        self.camera = match session.doc().preset.camera_path {
            Some(_) => PreviewCamera::of(View::Path),
            None => PreviewCamera::named(DEFAULT_CAMERA),
        };
        self.ride_s = 0.0;
        self.sent = None;
    }

    /// The scene the preview draws.
    pub fn scene(&self) -> &rainforge_runtime::Scene {
        &self.scene
    }

    /// How the view moves: the preset's camera path, or the scene's camera
    /// of that name (`ego` riding at the traffic's speed); the problem when
    /// it cannot be followed.
    pub fn rig(&self, session: &Session) -> Result<CameraRig, String> {
        let preset = &session.doc().preset;
        match &self.camera.view {
            View::Path => match &preset.camera_path {
                Some(text) => rainforge_runtime::scene::rig::parse_path(text)
                    .map_err(|e| format!("camera_path: {e}")),
                None => Err("the preset has no camera_path".into()),
            },
            View::Named(name) => rainforge_runtime::scene::rig::rig_of(
                &self.scene,
                name,
                preset.traffic.speed_kmh,
                0.0,
            ),
        }
    }

    /// Where the preview's camera is now and how fast it moves: the
    /// effect's close-up, or the view at the camera's clock, turned by the
    /// orbit drags. A view that cannot be followed stands at the scene's
    /// default one.
    pub fn frame_camera(&self, session: &Session) -> CameraAt {
        if let Some(c) = self.camera.close_up {
            return CameraAt {
                camera: self.camera.orbit(c),
                velocity: glam::Vec3::ZERO,
            };
        }
        let at = self
            .rig(session)
            .or_else(|_| {
                rainforge_runtime::scene::rig::rig_of(&self.scene, DEFAULT_CAMERA, 0.0, 0.0)
            })
            .map(|r| r.at(self.ride_s))
            .unwrap_or(CameraAt {
                camera: rainforge_runtime::scene::Camera::preset(CameraPreset::Driver),
                velocity: glam::Vec3::ZERO,
            });
        CameraAt {
            camera: self.camera.orbit(at.camera),
            velocity: at.velocity,
        }
    }

    /// A preview whose worker runs when `on` (off in most UI tests); `wake`
    /// is called from it when an image is ready.
    pub fn new(on: bool, wake: std::sync::Arc<dyn Fn() + Send + Sync>) -> LivePreview {
        LivePreview {
            worker: on.then(|| Preview::spawn(Box::new(move || wake()))),
            tex: None,
            frames: 0,
            seen: 0,
            builds: 0,
            swaps: 0,
            structural_edit: None,
            hash: 0,
            status: "starting".into(),
            render: None,
            full_render: None,
            playing_render: None,
            full_width: 0,
            rect: None,
            sent: None,
            last_size: [0, 0],
            field_output: 0,
            field_seed: 0,
            paused: false,
            playing: false,
            clock_s: 0.0,
            reflections: true,
            camera: PreviewCamera::named(DEFAULT_CAMERA),
            ride_s: 0.0,
            scene: std::sync::Arc::new(preview_street()),
            effect_view: None,
        }
    }

    /// New values of the exposed parameters (no recompilation).
    pub fn send_parameters(&self, session: &Session, values: BTreeMap<String, Value>) {
        if let Some(p) = &self.worker {
            if session.doc().is_effect() {
                p.set_effect_parameters(&effect_name(session.graph()), values);
            } else {
                p.set_parameters(values);
            }
        }
    }

    /// What the preview runs besides the graph: for a material, the
    /// preset's effects (the rain the weather panel's rain rate drives); for
    /// an effect graph, the road's puddle material under it. Returns a
    /// problem to show.
    pub fn send_context(&mut self, session: &mut Session) -> Option<String> {
        let p = self.worker.as_ref()?;
        let doc = session.doc();
        p.set_water(doc.preset.water, doc.preset.seed);
        let mut problem = None;
        if doc.is_effect() {
            let road = rainforge_presets::library::get("heavy-rain").expect("a built-in preset");
            match rainforge_runtime::preset::material_of_preset(&road, Path::new(".")) {
                Ok(m) => p.set_material(MaterialSource {
                    wgsl: m.wgsl,
                    interface: m.interface,
                    textures: BTreeMap::new(),
                    fields: m.fields,
                    water: m.water,
                }),
                Err(e) => session.report(e.to_string()),
            }
        } else {
            match rainforge_runtime::preset::effects_of_preset(&doc.preset, &doc.base_dir()) {
                Ok(fx) => p.set_effects(fx),
                Err(e) => {
                    p.set_effects(Vec::new());
                    problem = Some(format!("effects: {e}"));
                }
            }
        }
        self.sent = None;
        problem
    }

    /// Sends the newest compilation to the preview. Returns a problem to
    /// show.
    pub fn send_compiled(&mut self, session: &Session) -> Option<String> {
        // an effect graph opens framed on its particles (a new close-up
        // replaces the view; the street views stay one click away)
        if let Some(good) = session.good() {
            let view = good.shader.interface.effect.as_ref().and_then(|fx| {
                rainforge_runtime::scene::Camera::effect_view(fx, || preview_street().lights)
            });
            if view != self.effect_view {
                self.effect_view = view;
                if let Some(c) = view {
                    self.camera = PreviewCamera::close_up(c);
                }
            }
        }
        let (Some(p), Some(good)) = (&self.worker, session.good()) else {
            return None;
        };
        let (wgsl, interface) = (good.shader.wgsl.clone(), good.shader.interface.clone());
        let doc = session.doc();
        let mut problem = None;
        if let Some(effect) = &interface.effect {
            // an effect on another's events previews with it (a built-in
            // one) before it
            let mut effects = Vec::new();
            if let Some((name, source)) = effect.events_of.clone().and_then(|name| {
                let g = rainforge_presets::effects::builtin(&name)?;
                Some((name, rainforge_codegen::compile(&g).ok()?))
            }) {
                effects.push(rainforge_runtime::passes::effects::EffectModule {
                    name,
                    wgsl: source.wgsl,
                    interface: source.interface,
                    parameters: BTreeMap::new(),
                });
            }
            effects.push(rainforge_runtime::passes::effects::EffectModule {
                name: effect_name(session.graph()),
                wgsl,
                interface,
                parameters: session.compiled_parameters().clone(),
            });
            p.set_effects(effects);
        } else {
            let base = doc.base_dir();
            let mut textures: std::collections::BTreeMap<String, std::path::PathBuf> = interface
                .textures
                .iter()
                .filter_map(|t| {
                    doc.preset
                        .textures
                        .get(&t.name)
                        .map(|rel| (t.name.clone(), base.join(rel)))
                })
                .collect();
            // a field graph's pictures (field.image), by their file name
            for i in interface.field.iter().flat_map(|f| &f.images) {
                textures.insert(i.file.clone(), base.join(&i.file));
            }
            let fields = match rainforge_runtime::preset::fields_of_preset(&doc.preset, &base) {
                Ok(f) => f,
                Err(e) => {
                    problem = Some(format!("fields: {e}"));
                    Vec::new()
                }
            };
            p.set_material(MaterialSource {
                wgsl,
                interface,
                textures,
                fields,
                water: rainforge_runtime::material::WaterProbe::new(
                    &doc.preset.graph_with_values(),
                )
                .map(std::sync::Arc::new),
            });
        }
        self.sent = None;
        problem
    }

    /// New water knobs: a problem to show when unstable or malformed, else
    /// sent.
    pub fn send_water(
        &mut self,
        water: rainforge_presets::water::WaterSim,
        seed: u64,
    ) -> Option<String> {
        if let Some(problem) = water.check().into_iter().next() {
            return Some(problem);
        }
        if let Some(p) = &self.worker {
            p.set_water(water, seed);
            self.sent = None;
        }
        None
    }

    /// Takes the images and messages that arrived.
    pub fn poll(&mut self, ctx: &egui::Context, good: Option<&Good>) {
        let events = self.worker.as_ref().map(|p| p.poll()).unwrap_or_default();
        for e in events {
            self.take_event(ctx, e, good);
        }
    }

    fn take_event(&mut self, ctx: &egui::Context, e: PreviewEvent, good: Option<&Good>) {
        match e {
            PreviewEvent::Image {
                image,
                render,
                swap,
                builds,
                swaps,
                seen,
            } => {
                self.seen = seen;
                self.builds = builds;
                self.swaps = swaps;
                if let (Some(swap), Some(g)) = (swap, good) {
                    self.structural_edit = Some(StructuralEdit {
                        compile: g.elapsed,
                        pipeline: swap,
                        frame: render,
                    });
                }
                let size = [image.width() as usize, image.height() as usize];
                self.hash = {
                    use std::hash::{Hash, Hasher};
                    let mut h = std::collections::hash_map::DefaultHasher::new();
                    image.as_raw().hash(&mut h);
                    h.finish()
                };
                let color = egui::ColorImage::from_rgba_unmultiplied(size, image.as_raw());
                match &mut self.tex {
                    Some(t) => t.set(color, egui::TextureOptions::LINEAR),
                    None => {
                        self.tex =
                            Some(ctx.load_texture("preview", color, egui::TextureOptions::LINEAR))
                    }
                }
                self.frames += 1;
                self.render = Some(render);
                self.last_size = size;
                if image.width() == self.full_width {
                    self.full_render = Some(render);
                    if self.playing {
                        self.playing_render = Some(render);
                    }
                }
            }
            PreviewEvent::Error(m) => self.status = m,
            PreviewEvent::Adapter(a) => self.status = a,
        }
    }

    /// Waits until more than `after` frames have arrived, the last of them
    /// showing everything sent to the worker so far (a frame in flight from
    /// before an edit does not count).
    pub fn wait(
        &mut self,
        ctx: &egui::Context,
        after: u64,
        timeout: Duration,
        good: Option<&Good>,
    ) -> bool {
        let deadline = Instant::now() + timeout;
        let wanted = self.worker.as_ref().map(|p| p.sent()).unwrap_or(0);
        while self.frames <= after || self.seen < wanted {
            let Some(left) = deadline.checked_duration_since(Instant::now()) else {
                return false;
            };
            let Some(p) = &self.worker else { return false };
            match p.wait(left) {
                Some(e) => self.take_event(ctx, e, good),
                None => return false,
            }
        }
        true
    }

    /// The preview panel: the image, its camera, pause and reflections, a
    /// field's outputs and seed; sends the frame to render.
    pub fn ui(&mut self, ui: &mut egui::Ui, session: &mut Session) {
        let field = session.doc().is_field();
        ui.horizontal(|ui| {
            ui.heading("Preview");
            ui.checkbox(&mut self.paused, "pause");
            // the rain clock, on the preview itself
            if !field {
                let label = if self.playing {
                    "⏸ rain clock"
                } else {
                    "▶ rain clock"
                };
                if ui
                    .button(label)
                    .on_hover_text("run the rain clock: a minute of rain a second")
                    .clicked()
                {
                    self.playing = !self.playing;
                }
            }
            // a field is shown flat: no road to reflect in, no camera
            if !field {
                ui.checkbox(&mut self.reflections, "reflections");
            }
        });
        self.field_controls(ui, session);
        if !field {
            self.views(ui, session);
        }
        let size = self.image(ui, session);
        // the reason there is no preview is shown in its place
        let status = if self.status.starts_with("no preview") {
            ""
        } else {
            self.status.as_str()
        };
        ui.weak(format!(
            "{}{}",
            status,
            self.render
                .map(|d| format!(" · {:.0} ms a frame", d.as_secs_f64() * 1000.0))
                .unwrap_or_default()
        ));
        if !field {
            ui.weak("drag to orbit, scroll to zoom");
        }

        if self.playing {
            let dt = ui.input(|i| i.stable_dt).min(0.1);
            // one second of the rain clock per 1/60 of a second shown: a
            // minute of rain a second; the camera moves in real time
            self.clock_s += dt * 60.0;
            self.ride_s += dt;
        }
        self.send_frame(ui, session, size);
    }

    /// A field graph: its outputs, baked and tiled 2 x 2, and the seed.
    fn field_controls(&mut self, ui: &mut egui::Ui, session: &Session) {
        let outputs: Vec<String> = session
            .good()
            .and_then(|g| g.shader.interface.field.as_ref())
            .map(|f| f.outputs.iter().map(|o| o.name.clone()).collect())
            .unwrap_or_default();
        if outputs.is_empty() {
            return;
        }
        ui.horizontal_wrapped(|ui| {
            ui.label(format!(
                "field, baked at {0} x {0}, tiled 2 x 2; output:",
                worker::FIELD_PREVIEW_SIZE
            ));
            for (i, name) in outputs.iter().enumerate() {
                if ui.selectable_label(self.field_output == i, name).clicked() {
                    self.field_output = i;
                    if let Some(p) = &self.worker {
                        p.set_field_output(i);
                    }
                    self.sent = None;
                }
            }
        });
        ui.horizontal(|ui| {
            ui.label("seed");
            let seed = ui
                .add(egui::DragValue::new(&mut self.field_seed).range(0..=u32::MAX))
                .on_hover_text(
                    "The bake's seed (bake --seed): every random node derives its own from it.",
                );
            let next = ui
                .small_button("next")
                .on_hover_text("Bake with the next seed.");
            if next.clicked() {
                self.field_seed = self.field_seed.wrapping_add(1);
            }
            if seed.changed() || next.clicked() {
                if let Some(p) = &self.worker {
                    p.set_field_seed(self.field_seed);
                }
                self.sent = None;
            }
        });
    }

    /// The views: the effect's close-up, the scene's cameras (`ego` among
    /// them) and the preset's camera path; for a moving one, its clock.
    fn views(&mut self, ui: &mut egui::Ui, session: &Session) {
        let mut pick = None;
        ui.horizontal_wrapped(|ui| {
            if let Some(view) = self.effect_view {
                let close = PreviewCamera::close_up(view);
                if ui
                    .selectable_label(self.camera.shows(&close), "effect")
                    .on_hover_text("a close-up of where the effect's particles are")
                    .clicked()
                {
                    pick = Some(close);
                }
            }
            for name in rainforge_runtime::scene::rig::camera_names(&self.scene) {
                let c = PreviewCamera::named(&name);
                let hint = if name == "ego" {
                    "ride with the traffic at its speed".to_string()
                } else if let Some(lane) =
                    name.strip_prefix(rainforge_runtime::scene::rig::LANE_PREFIX)
                {
                    format!("ride lane {lane} from its start at the traffic's speed")
                } else if self.scene.camera_paths.iter().any(|(n, _)| *n == name) {
                    format!("the scene's camera {name}, along its animation")
                } else {
                    format!("the scene's camera {name}")
                };
                if ui
                    .selectable_label(self.camera.shows(&c), &name)
                    .on_hover_text(hint)
                    .clicked()
                {
                    pick = Some(c);
                }
            }
            if session.doc().preset.camera_path.is_some() {
                let c = PreviewCamera::of(View::Path);
                if ui
                    .selectable_label(self.camera.shows(&c), "path")
                    .on_hover_text("the preset's camera_path, as render follows it")
                    .clicked()
                {
                    pick = Some(c);
                }
            }
        });
        if let Some(c) = pick {
            self.camera = c;
        }
        if self.camera.close_up.is_some() {
            return;
        }
        match self.rig(session) {
            Ok(rig) => {
                if let Some(end) = ride_length(&rig) {
                    ui.horizontal(|ui| {
                        ui.label("camera at");
                        ui.add(
                            egui::Slider::new(&mut self.ride_s, 0.0..=end)
                                .suffix(" s")
                                .clamping(egui::SliderClamping::Never),
                        )
                        .on_hover_text(
                            "where the moving camera is: it runs in real time while the rain clock plays",
                        );
                        if ui.small_button("⏮").on_hover_text("back to the start").clicked() {
                            self.ride_s = 0.0;
                        }
                    });
                }
            }
            Err(e) => {
                ui.colored_label(Color32::from_rgb(230, 190, 80), e);
            }
        }
    }

    /// The image, orbited by drags and zoomed by scrolling; its size.
    fn image(&mut self, ui: &mut egui::Ui, session: &Session) -> Vec2 {
        let width = ui.available_width().max(64.0);
        let size = Vec2::new(width, (width * 9.0 / 16.0).round());
        let (rect, resp) = ui.allocate_exact_size(size, egui::Sense::click_and_drag());
        self.rect = Some(rect);
        if resp.dragged() {
            let d = resp.drag_delta();
            self.camera.yaw -= d.x * 0.01;
            self.camera.pitch = (self.camera.pitch + d.y * 0.005).clamp(-0.6, 0.6);
        }
        if resp.hovered() {
            let scroll = ui.input(|i| i.smooth_scroll_delta.y);
            if scroll != 0.0 {
                self.camera.zoom = (self.camera.zoom * (1.0 - scroll * 0.002)).clamp(0.3, 3.0);
            }
        }
        match &self.tex {
            Some(t) => {
                ui.painter().image(
                    t.id(),
                    rect,
                    Rect::from_min_max(Pos2::ZERO, Pos2::new(1.0, 1.0)),
                    Color32::WHITE,
                );
            }
            None if self.status.starts_with("no preview") => {
                // no adapter the renderer can use: say why, the editor works on
                ui.painter().rect_filled(rect, 2.0, Color32::from_gray(30));
                let galley = ui.painter().layout(
                    self.status.clone(),
                    egui::FontId::proportional(13.0),
                    Color32::from_rgb(230, 190, 80),
                    (rect.width() - 16.0).max(40.0),
                );
                let at = rect.center() - galley.size() / 2.0;
                ui.painter().galley(at, galley, Color32::WHITE);
            }
            None => {
                ui.painter().rect_filled(rect, 2.0, Color32::from_gray(30));
                ui.painter().text(
                    rect.center(),
                    egui::Align2::CENTER_CENTER,
                    match (&self.worker, session.good(), session.failed()) {
                        (None, _, _) => "preview off",
                        (Some(_), None, Some(_)) => {
                            "nothing to show: the graph does not compile yet"
                        }
                        _ => "rendering…",
                    },
                    egui::FontId::proportional(14.0),
                    Color32::GRAY,
                );
            }
        }
        size
    }

    /// The frame the preview renders now: the document's weather at the
    /// rain clock, through the view's camera at the camera's clock.
    pub fn frame(&self, session: &Session) -> FrameState {
        let weather = &session.doc().preset.weather;
        let mut f = frame_at(
            weather,
            weather.time + self.clock_s,
            CameraPreset::Driver,
            self.reflections,
        )
        .state;
        let at = self.frame_camera(session);
        f.camera = at.camera;
        f.camera_velocity = at.velocity;
        f.car_speed_kmh = Some(session.doc().preset.traffic.speed_kmh);
        // a camera effect previews behind glass driven at the traffic's
        // speed (the street stands still: the glass meets the air and the
        // rain as the moving car's does)
        if rainforge_graph::nodes::is_lens_effect(session.graph())
            && at.velocity == glam::Vec3::ZERO
        {
            let c = f.camera;
            let ahead = c.target - c.position;
            let ahead = glam::Vec3::new(ahead.x, 0.0, ahead.z).normalize_or_zero();
            f.camera_velocity = ahead * session.doc().preset.traffic.speed_kmh / 3.6;
        }
        // the clock playing a minute of rain a second: the effects and the
        // water carry on from frame to frame instead of starting again
        f.continuous = self.playing;
        f
    }

    /// Sends the frame to render when it differs from the last one sent.
    fn send_frame(&mut self, ui: &egui::Ui, session: &Session, size: Vec2) {
        let Some(p) = &self.worker else { return };
        if self.paused || session.good().is_none() {
            return;
        }
        let ppp = ui.ctx().pixels_per_point();
        let mut w = ((size.x * ppp) as u32).clamp(64, 960);
        // while something is being dragged, a slow adapter (software
        // rendering: a frame over 50 ms) previews at half resolution so the
        // picture follows the hand; while the rain clock runs, only where
        // the pane's size cannot play 4 frames a second; full resolution
        // once it settles
        let dragging = ui.input(|i| i.pointer.any_down());
        if w != self.full_width {
            self.playing_render = None;
        }
        self.full_width = w;
        w = preview_width(
            w,
            dragging,
            self.playing,
            self.full_render,
            self.playing_render,
        );
        let h = (w * 9 / 16).max(36);
        let f = self.frame(session);
        let state = (f, w, h);
        if self.sent.as_ref() != Some(&state) {
            p.render(f, w, h);
            self.sent = Some(state);
        }
    }
}

/// The longest frame the preview plays at the pane's size with the rain
/// clock running (4 frames a second); slower, it plays at half the size.
const PLAYING_FRAME_MS: u64 = 250;

/// The width the preview renders at, for the pane's `full` width: half of
/// it while something is dragged on an adapter slower than 50 ms a frame
/// at full width (`full_render`), or while the rain clock plays where a
/// full-width frame played slower than 4 frames a second
/// (`playing_render`); else the pane's.
fn preview_width(
    full: u32,
    dragging: bool,
    playing: bool,
    full_render: Option<Duration>,
    playing_render: Option<Duration>,
) -> u32 {
    let slower = |d: Option<Duration>, ms: u64| d.is_some_and(|d| d > Duration::from_millis(ms));
    if (dragging && slower(full_render, 50))
        || (playing && slower(playing_render, PLAYING_FRAME_MS))
    {
        (full / 2).max(64)
    } else {
        full
    }
}

/// How long a moving view runs before it wraps or holds, s (none for one
/// that stands still): a path's last key, a minute of riding.
fn ride_length(rig: &CameraRig) -> Option<f32> {
    match rig {
        CameraRig::Fixed(_) => None,
        CameraRig::Lane { speed, .. } | CameraRig::Ego { speed, .. } if *speed == 0.0 => None,
        CameraRig::Path(keys) => keys.last().map(|(t, _)| t.max(1.0)),
        CameraRig::Ego { .. } | CameraRig::Lane { .. } => Some(60.0),
    }
}

/// The street the preview draws (its lamps frame a light effect).
fn preview_street() -> rainforge_runtime::Scene {
    rainforge_runtime::scene::build(&rainforge_runtime::SceneOptions::default())
}

/// The name the preview runs an edited effect graph under.
fn effect_name(graph: &Graph) -> String {
    if graph.name.is_empty() {
        "effect".into()
    } else {
        graph.name.clone()
    }
}

#[cfg(test)]
mod width_tests {
    use crate::editor::live::preview_width;
    use std::time::Duration;

    #[test]
    fn the_playing_preview_keeps_the_pane_s_size_while_it_plays_4_frames_a_second() {
        let ms = |m: u64| Some(Duration::from_millis(m));
        // the start (effects prewarming) was slow, but no playing frame yet
        assert_eq!(preview_width(402, false, true, ms(900), None), 402);
        // playing at 5 frames a second: the pane's size
        assert_eq!(preview_width(402, false, true, ms(900), ms(200)), 402);
        // slower than 4: half
        assert_eq!(preview_width(402, false, true, ms(200), ms(300)), 201);
        // dragging on a slow adapter: half; on a fast one, or settled: full
        assert_eq!(preview_width(402, true, false, ms(60), None), 201);
        assert_eq!(preview_width(402, true, false, ms(30), None), 402);
        assert_eq!(preview_width(402, false, false, ms(900), ms(900)), 402);
        assert_eq!(preview_width(100, true, false, ms(60), None), 64);
    }
}
