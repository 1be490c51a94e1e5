//! The authoring editor: node graph, live preview, parameters, weather,
//! diagnostics and code. `Editor::ui` draws one frame into any egui `Ui`, so
//! the same code runs in the window (`rainforge edit`) and in headless UI
//! tests.

pub mod bench;
pub mod files;
pub mod ops;
pub mod viewer;
pub mod worker;

use egui::emath::TSTransform;
use egui::{Color32, Key, Modifiers, Pos2, Rect, Vec2};
use egui_snarl::{InPinId, NodeId as SnarlId, OutPinId, Snarl};
use files::{Doc, Recent, Recovery};
use rainforge_codegen::{CompileError, CompiledShader};
use rainforge_graph::{Analysis, Edit, Graph, History, Library, NodeId, Value, ValueType};
use rainforge_presets::weather::{INTENSITIES, Sky};
use rainforge_runtime::frame::{frame_state, weather_at};
use rainforge_runtime::scene::CameraPreset;
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};
use viewer::{Request, Viewer, insert_node};
use worker::{CompileOutcome, Compiler, MaterialSource, Preview, PreviewEvent};

/// How often unsaved work is written to the recovery file.
pub const AUTOSAVE_EVERY: Duration = Duration::from_secs(5);

/// Options for starting the editor.
#[derive(Debug, Clone)]
pub struct Options {
    /// Render the live preview (off in most UI tests).
    pub preview: bool,
    /// Where recent files and the recovery file live.
    pub state_dir: PathBuf,
}

impl Default for Options {
    fn default() -> Self {
        Options {
            preview: true,
            state_dir: files::state_dir(),
        }
    }
}

/// The last successful compilation, kept on screen while the graph is
/// invalid.
pub struct Good {
    pub shader: CompiledShader,
    pub elapsed: Duration,
    pub revision: u64,
}

/// A modal question.
#[derive(Debug, Clone, PartialEq)]
pub enum Prompt {
    /// Unsaved changes: save, discard or cancel before `then`.
    Unsaved(AfterPrompt),
    /// A recovery file was found.
    Recover(Box<Recovery>),
    /// A path to open, save to or export to.
    Path(PathAction, String),
}

#[derive(Debug, Clone, PartialEq)]
pub enum AfterPrompt {
    Quit,
    New,
    Open(PathBuf),
    OpenBuiltin(String),
    NewEffect,
    OpenBuiltinEffect(String),
}

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum PathAction {
    Open,
    SaveAs,
    ExportBundle,
}

/// Which tab of the bottom panel is shown.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum BottomTab {
    Diagnostics,
    Code,
}

/// The preview's camera: a preset, turned and pulled by orbit drags.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PreviewCamera {
    pub preset: CameraPreset,
    pub yaw: f32,
    pub pitch: f32,
    pub zoom: f32,
}

impl PreviewCamera {
    fn camera(&self) -> rainforge_runtime::scene::Camera {
        let mut c = rainforge_runtime::scene::Camera::preset(self.preset);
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

pub struct Editor {
    pub doc: Doc,
    pub history: History,
    /// Bumped by every change of the graph.
    pub revision: u64,
    saved_text: String,
    weather_dirty: bool,
    dirty_cache: std::cell::Cell<Option<(u64, bool)>>,
    pub lib: &'static Library,
    pub analysis: Analysis,
    /// Messages by node: analysis and compile errors.
    pub node_errors: BTreeMap<NodeId, Vec<String>>,
    /// Messages not tied to a node.
    pub errors: Vec<String>,
    pub good: Option<Good>,
    /// The latest compile failure, if the newest revision failed.
    pub failed: Option<CompileError>,
    compiler: Compiler,
    compiled_key: Option<String>,
    last_compile_key: Option<String>,
    compiled_params: BTreeMap<String, Value>,
    preview: Option<Preview>,
    preview_tex: Option<egui::TextureHandle>,
    pub preview_frames: u64,
    /// Renderers the preview built, and materials it swapped into one.
    pub preview_builds: u64,
    pub preview_swaps: u64,
    /// The last structural edit's way to new pixels.
    pub structural_edit: Option<StructuralEdit>,
    pub preview_hash: u64,
    pub preview_status: String,
    pub preview_render: Option<Duration>,
    /// Render time of the last frame at full preview resolution, and that width.
    preview_full_render: Option<Duration>,
    preview_full_width: u32,
    pub preview_rect: Option<Rect>,
    preview_sent: Option<(rainforge_runtime::renderer::FrameState, u32, u32)>,
    /// The output a field graph's preview shows.
    field_output: usize,
    /// The seed the field preview bakes with (as `bake --seed`).
    field_seed: u32,
    pub paused: bool,
    pub playing: bool,
    pub reflections: bool,
    pub camera: PreviewCamera,
    snarl: Snarl<NodeId>,
    to_snarl: BTreeMap<NodeId, SnarlId>,
    /// Shown positions of nodes the document has no position for.
    auto_pos: BTreeMap<NodeId, Pos2>,
    snarl_gen: u64,
    transform: TSTransform,
    set_transform: Option<TSTransform>,
    rects: BTreeMap<NodeId, Rect>,
    graph_rect: Rect,
    /// Graph-space position for nodes added by keyboard.
    pointer_graph_pos: Option<Pos2>,
    pub selection: Vec<NodeId>,
    palette: Option<(Pos2, String)>,
    menu_query: String,
    /// A transient message: refused links, errors of commands.
    pub status: Option<(String, Instant)>,
    pub prompt: Option<Prompt>,
    pub bottom: BottomTab,
    pub state_dir: PathBuf,
    pub recent: Recent,
    last_autosave: Instant,
    autosaved_text: Option<String>,
    pointer_group_open: bool,
    /// Set when the window may close.
    pub quit: bool,
    code_scroll_to: Option<usize>,
    code_focus: Option<NodeId>,
    /// UI frames drawn; the view is framed on the graph once node sizes are known.
    frames: u64,
}

impl Editor {
    /// An editor on `doc`. `wake` is called from the worker threads when a
    /// result is ready (the window requests a repaint with it).
    pub fn new(doc: Doc, options: Options, wake: std::sync::Arc<dyn Fn() + Send + Sync>) -> Editor {
        let w1 = wake.clone();
        let compiler = Compiler::spawn(Box::new(move || w1()));
        let preview = options.preview.then(|| {
            let w2 = wake.clone();
            Preview::spawn(Box::new(move || w2()))
        });
        let lib = rainforge_graph::library();
        let analysis = rainforge_graph::analyze(doc.graph(), lib);
        let recent = Recent::load(&options.state_dir);
        let recovery = Recovery::find(&options.state_dir);
        let mut e = Editor {
            saved_text: doc.to_text(),
            doc,
            history: History::new(),
            revision: 0,
            weather_dirty: false,
            dirty_cache: std::cell::Cell::new(None),
            lib,
            analysis,
            node_errors: BTreeMap::new(),
            errors: Vec::new(),
            good: None,
            failed: None,
            compiler,
            compiled_key: None,
            last_compile_key: None,
            compiled_params: BTreeMap::new(),
            preview,
            preview_tex: None,
            preview_frames: 0,
            preview_builds: 0,
            preview_swaps: 0,
            structural_edit: None,
            preview_hash: 0,
            preview_status: "starting".into(),
            preview_render: None,
            preview_full_render: None,
            preview_full_width: 0,
            preview_rect: None,
            preview_sent: None,
            field_output: 0,
            field_seed: 0,
            paused: false,
            playing: false,
            reflections: true,
            camera: PreviewCamera {
                preset: CameraPreset::Driver,
                yaw: 0.0,
                pitch: 0.0,
                zoom: 1.0,
            },
            snarl: Snarl::new(),
            to_snarl: BTreeMap::new(),
            auto_pos: BTreeMap::new(),
            snarl_gen: 0,
            transform: TSTransform::IDENTITY,
            set_transform: None,
            rects: BTreeMap::new(),
            graph_rect: Rect::from_min_size(Pos2::ZERO, Vec2::splat(400.0)),
            pointer_graph_pos: None,
            selection: Vec::new(),
            palette: None,
            menu_query: String::new(),
            status: None,
            prompt: recovery.map(|r| Prompt::Recover(Box::new(r))),
            bottom: BottomTab::Diagnostics,
            state_dir: options.state_dir,
            recent,
            last_autosave: Instant::now(),
            autosaved_text: None,
            pointer_group_open: false,
            quit: false,
            code_scroll_to: None,
            code_focus: None,
            frames: 0,
        };
        e.graph_changed();
        e.send_preview_context();
        e
    }

    // ------------------------------------------------------------------
    // document state

    pub fn graph(&self) -> &Graph {
        self.doc.graph()
    }

    /// True when there are changes not saved to the document's file.
    pub fn is_dirty(&self) -> bool {
        if self.weather_dirty {
            return true;
        }
        // comparing the text costs a serialisation: once per revision
        if let Some((rev, d)) = self.dirty_cache.get()
            && rev == self.revision
        {
            return d;
        }
        let d = self.doc.to_text() != self.saved_text;
        self.dirty_cache.set(Some((self.revision, d)));
        d
    }

    /// Marks the current text as saved.
    fn mark_saved(&mut self) {
        self.saved_text = self.doc.to_text();
        self.weather_dirty = false;
        self.dirty_cache.set(None);
    }

    /// Applies an edit through the history (one undo step).
    pub fn apply(&mut self, edit: Edit) -> Result<(), String> {
        let r = self
            .history
            .apply(&mut self.doc.preset.graph, edit)
            .map_err(|e| e.to_string());
        if r.is_ok() {
            self.graph_changed();
        }
        r
    }

    pub fn undo(&mut self) {
        if self.history.undo(&mut self.doc.preset.graph) {
            self.graph_changed();
        }
    }

    pub fn redo(&mut self) {
        if self.history.redo(&mut self.doc.preset.graph) {
            self.graph_changed();
        }
    }

    /// After any change of the graph: analysis, view, and a compile or a
    /// uniform update.
    fn graph_changed(&mut self) {
        self.revision += 1;
        self.analysis = rainforge_graph::analyze(self.graph(), self.lib);
        self.sync_view();
        let key = ops::structure_key(self.graph());
        if self.last_compile_key.as_ref() == Some(&key) {
            // Only parameter values (or layout) changed: new uniforms, no
            // recompilation.
            let values = self.parameter_values();
            if values != self.compiled_params {
                if let Some(p) = &self.preview {
                    if self.doc.is_effect() {
                        p.set_effect_parameters(&self.effect_name(), values.clone());
                    } else {
                        p.set_parameters(values.clone());
                    }
                }
                self.compiled_params = values;
            }
        } else {
            self.last_compile_key = Some(key);
            self.compiler.request(self.revision, self.graph().clone());
        }
        self.collect_errors();
    }

    /// The name the preview runs the edited effect graph under.
    fn effect_name(&self) -> String {
        let n = &self.graph().name;
        if n.is_empty() {
            "effect".into()
        } else {
            n.clone()
        }
    }

    /// What the preview runs besides the graph: for a material, the
    /// preset's effects (the rain the weather panel's rain rate drives); for
    /// an effect graph, the road's puddle material under it.
    fn send_preview_context(&mut self) {
        let Some(p) = &self.preview else { return };
        p.set_water(self.doc.preset.water, self.doc.preset.seed);
        if self.doc.is_effect() {
            let road = rainforge_presets::library::get("heavy-rain").expect("a built-in preset");
            match rainforge_runtime::frame::material_of_preset(&road, Path::new(".")) {
                Ok(m) => p.set_material(MaterialSource {
                    wgsl: m.wgsl,
                    interface: m.interface,
                    textures: BTreeMap::new(),
                    fields: m.fields,
                    water: m.water,
                }),
                Err(e) => self.errors.push(e.to_string()),
            }
        } else {
            match rainforge_runtime::frame::effects_of_preset(
                &self.doc.preset,
                &self.doc.base_dir(),
            ) {
                Ok(fx) => p.set_effects(fx),
                Err(e) => {
                    p.set_effects(Vec::new());
                    self.status = Some((format!("effects: {e}"), Instant::now()));
                }
            }
        }
        self.preview_sent = None;
    }

    fn parameter_values(&self) -> BTreeMap<String, Value> {
        self.graph()
            .parameters
            .iter()
            .map(|p| (p.name.clone(), p.default))
            .collect()
    }

    fn collect_errors(&mut self) {
        let mut by_node: BTreeMap<NodeId, Vec<String>> = BTreeMap::new();
        let mut loose = Vec::new();
        let blocking: Vec<String> = self
            .analysis
            .blocking_errors()
            .iter()
            .map(|e| e.to_string())
            .collect();
        for e in &self.analysis.errors {
            let msg = e.to_string();
            let msg = if blocking.contains(&msg) {
                msg
            } else {
                format!("warning (unused by the output): {msg}")
            };
            let nodes = e.nodes();
            if nodes.is_empty() {
                loose.push(msg);
            } else {
                for n in nodes {
                    by_node.entry(n).or_default().push(msg.clone());
                }
            }
        }
        if let Some(CompileError::Shader { nodes, message, .. }) = &self.failed {
            if nodes.is_empty() {
                loose.push(message.clone());
            }
            for n in nodes {
                by_node.entry(*n).or_default().push(message.clone());
            }
        } else if let Some(CompileError::Backend { .. }) = &self.failed {
            loose.extend(self.failed.as_ref().map(|e| e.to_string()));
        }
        self.node_errors = by_node;
        self.errors = loose;
    }

    /// Waits until the newest revision is compiled (for tests and tools).
    pub fn wait_for_compile(&mut self, timeout: Duration) -> bool {
        if self.compiler.requested.is_none() {
            return true;
        }
        match self.compiler.wait(timeout) {
            Some(o) => {
                self.take_outcome(o);
                true
            }
            None => false,
        }
    }

    fn take_outcome(&mut self, o: CompileOutcome) {
        if Some(o.revision) != self.compiler.requested {
            return;
        }
        self.compiler.requested = None;
        match o.result {
            Ok(shader) => {
                self.failed = None;
                self.compiled_key = self.last_compile_key.clone();
                self.compiled_params = self.parameter_values();
                if let Some(p) = &self.preview
                    && shader.interface.effect.is_some()
                {
                    // an effect on another's events previews with it (a
                    // built-in one) before it
                    let mut effects = Vec::new();
                    if let Some(source) = shader
                        .interface
                        .effect
                        .as_ref()
                        .and_then(|e| e.events_of.clone())
                        .and_then(|name| {
                            let g = rainforge_presets::effects::builtin(&name)?;
                            Some((name, rainforge_codegen::compile(&g).ok()?))
                        })
                    {
                        let (name, source) = source;
                        effects.push(rainforge_runtime::passes::effects::EffectModule {
                            name,
                            wgsl: source.wgsl,
                            interface: source.interface,
                            parameters: BTreeMap::new(),
                        });
                    }
                    effects.push(rainforge_runtime::passes::effects::EffectModule {
                        name: self.effect_name(),
                        wgsl: shader.wgsl.clone(),
                        interface: shader.interface.clone(),
                        parameters: self.compiled_params.clone(),
                    });
                    p.set_effects(effects);
                    self.preview_sent = None;
                } else if let Some(p) = &self.preview {
                    let base = self.doc.base_dir();
                    let textures = shader
                        .interface
                        .textures
                        .iter()
                        .filter_map(|t| {
                            self.doc
                                .preset
                                .textures
                                .get(&t.name)
                                .map(|rel| (t.name.clone(), base.join(rel)))
                        })
                        .collect();
                    let fields =
                        match rainforge_runtime::frame::fields_of_preset(&self.doc.preset, &base) {
                            Ok(f) => f,
                            Err(e) => {
                                self.status = Some((format!("fields: {e}"), Instant::now()));
                                Vec::new()
                            }
                        };
                    p.set_material(MaterialSource {
                        wgsl: shader.wgsl.clone(),
                        interface: shader.interface.clone(),
                        textures,
                        fields,
                        water: rainforge_runtime::material::WaterProbe::new(
                            &self.doc.preset.graph_with_values(),
                        )
                        .map(std::sync::Arc::new),
                    });
                    self.preview_sent = None;
                }
                self.good = Some(Good {
                    shader,
                    elapsed: o.elapsed,
                    revision: o.revision,
                });
            }
            Err(e) => self.failed = Some(e),
        }
        self.collect_errors();
    }

    /// Brings the snarl view in line with the graph: nodes, positions and
    /// wires. Snarl ids of surviving nodes stay the same.
    fn sync_view(&mut self) {
        let graph = &self.doc.preset.graph;
        let gone: Vec<NodeId> = self
            .to_snarl
            .keys()
            .filter(|id| graph.node(**id).is_none())
            .copied()
            .collect();
        for id in gone {
            if let Some(s) = self.to_snarl.remove(&id) {
                self.snarl.remove_node(s);
            }
        }
        // nodes without a saved position (graphs written by scripts) are
        // shown arranged; the document keeps no position until one is moved
        // (once shown, a node keeps its place: later edits do not move it)
        self.auto_pos
            .retain(|id, _| graph.node(*id).is_some() && !graph.layout.contains_key(id));
        if graph
            .nodes
            .iter()
            .any(|n| !graph.layout.contains_key(&n.id) && !self.auto_pos.contains_key(&n.id))
        {
            let lib = self.lib;
            for (id, (x, y)) in ops::arrange(graph, |id| ops::estimated_size(graph, lib, id)) {
                if !graph.layout.contains_key(&id) {
                    self.auto_pos.entry(id).or_insert(Pos2::new(x, y));
                }
            }
        }
        for n in graph.nodes.iter() {
            let pos = graph
                .layout
                .get(&n.id)
                .map(|l| Pos2::new(l.x, l.y))
                .or_else(|| self.auto_pos.get(&n.id).copied())
                .unwrap_or(Pos2::ZERO);
            match self.to_snarl.get(&n.id) {
                Some(s) => {
                    if let Some(info) = self.snarl.get_node_info_mut(*s) {
                        info.pos = pos;
                    }
                }
                None => {
                    let s = self.snarl.insert_node(pos, n.id);
                    self.to_snarl.insert(n.id, s);
                }
            }
        }
        let mut want = std::collections::BTreeSet::new();
        for l in &graph.links {
            let (Some(fs), Some(ts)) = (
                self.to_snarl.get(&l.from.node),
                self.to_snarl.get(&l.to.node),
            ) else {
                continue;
            };
            let (Some(fd), Some(td)) = (
                ops::def_of(graph, self.lib, l.from.node),
                ops::def_of(graph, self.lib, l.to.node),
            ) else {
                continue;
            };
            let (Some(o), Some(i)) = (
                fd.outputs.iter().position(|o| o.name == l.from.port),
                td.inputs.iter().position(|i| i.name == l.to.port),
            ) else {
                continue;
            };
            want.insert((fs.0, o, ts.0, i));
        }
        let have: Vec<(OutPinId, InPinId)> = self.snarl.wires().collect();
        for (o, i) in have {
            if !want.remove(&(o.node.0, o.output, i.node.0, i.input)) {
                self.snarl.disconnect(o, i);
            }
        }
        for (fs, o, ts, i) in want {
            self.snarl.connect(
                OutPinId {
                    node: SnarlId(fs),
                    output: o,
                },
                InPinId {
                    node: SnarlId(ts),
                    input: i,
                },
            );
        }
    }

    /// Records node moves made by dragging in the view as one undo step.
    fn commit_moves(&mut self) {
        let mut moves = Vec::new();
        for (id, s) in &self.to_snarl {
            let Some(info) = self.snarl.get_node_info(*s) else {
                continue;
            };
            let cur = self.graph().layout.get(id).map(|l| (l.x, l.y));
            let (x, y) = match cur {
                Some(c) => c,
                None => match self.auto_pos.get(id) {
                    Some(p) => (p.x, p.y),
                    None => continue,
                },
            };
            let moved = (x - info.pos.x).abs() > 0.01 || (y - info.pos.y).abs() > 0.01;
            if moved {
                moves.push(Edit::Move {
                    node: *id,
                    x: info.pos.x,
                    y: info.pos.y,
                });
            }
        }
        if moves.is_empty() {
            return;
        }
        self.history.begin_group();
        for m in moves {
            let _ = self.history.apply(&mut self.doc.preset.graph, m);
        }
        self.history.end_group();
        self.graph_changed();
    }

    // ------------------------------------------------------------------
    // commands

    pub fn set_status(&mut self, msg: impl Into<String>) {
        self.status = Some((msg.into(), Instant::now()));
    }

    pub fn add_node(&mut self, kind: &str, at: Pos2) -> Result<NodeId, String> {
        let r = insert_node(
            &mut self.doc.preset.graph,
            &mut self.history,
            self.lib,
            kind,
            at,
            None,
            None,
        );
        self.graph_changed();
        r
    }

    /// Links output `from.port` of one node into input `to.port` of another,
    /// through the same check the editor's wires use.
    pub fn connect(&mut self, from: (NodeId, &str), to: (NodeId, &str)) -> Result<(), String> {
        let f = rainforge_graph::PortRef::new(from.0, from.1);
        let t = rainforge_graph::PortRef::new(to.0, to.1);
        let link = ops::check_link(self.graph(), self.lib, &self.analysis, &f, &t)?;
        self.apply(Edit::Connect(link))
    }

    /// Drops a wire from output pin `out` of one node onto input pin `input`
    /// of another, as the mouse does: the view's `connect` hook decides, and
    /// a refusal is shown in the status bar. Returns whether a link was made.
    pub fn drop_wire(&mut self, from: NodeId, out: usize, to: NodeId, input: usize) -> bool {
        use egui_snarl::ui::SnarlViewer;
        let (Some(fs), Some(ts)) = (
            self.to_snarl.get(&from).copied(),
            self.to_snarl.get(&to).copied(),
        ) else {
            return false;
        };
        let out_pin = self.snarl.out_pin(OutPinId {
            node: fs,
            output: out,
        });
        let in_pin = self.snarl.in_pin(InPinId { node: ts, input });
        let mut viewer = Viewer::new(
            &mut self.doc.preset.graph,
            &mut self.history,
            self.lib,
            &self.analysis,
            &self.node_errors,
            self.transform,
            &mut self.menu_query,
        );
        viewer.connect(&out_pin, &in_pin, &mut self.snarl);
        let (changed, refusal) = (viewer.changed, viewer.refusal);
        self.after_view_edits(changed, refusal);
        changed
    }

    /// What a viewer reports after its edits: a refused link, a changed graph.
    fn after_view_edits(&mut self, changed: bool, refusal: Option<String>) {
        if let Some(r) = refusal {
            self.set_status(format!("link refused: {r}"));
        }
        if changed {
            self.graph_changed();
        }
    }

    /// True while a compilation of the newest revision is outstanding.
    pub fn compile_pending(&self) -> bool {
        self.compiler.requested.is_some()
    }

    /// A node's rectangle in graph space as last drawn.
    pub fn graph_rect_of(&self, id: NodeId) -> Option<Rect> {
        self.rects.get(&id).copied()
    }

    /// Where the node editor is on screen.
    pub fn graph_view_rect(&self) -> Rect {
        self.graph_rect
    }

    /// The graph-space rectangle of a node as last drawn, and the transform
    /// from graph space to the screen.
    pub fn node_screen_rect(&self, id: NodeId) -> Option<Rect> {
        self.rects.get(&id).map(|r| self.transform * *r)
    }

    /// Exposes an unconnected input's literal as a parameter (see
    /// [`ops::expose_input`]).
    pub fn expose_input(&mut self, node: NodeId, port: &str) -> Result<String, String> {
        let r = ops::expose_input(
            &mut self.doc.preset.graph,
            &mut self.history,
            self.lib,
            node,
            port,
        );
        self.graph_changed();
        r
    }

    pub fn copy_selection(&self) -> Option<String> {
        if self.selection.is_empty() {
            return None;
        }
        Some(ops::copy_nodes(self.graph(), &self.selection).to_ron())
    }

    pub fn paste_text(&mut self, text: &str) -> Result<Vec<NodeId>, String> {
        let clip = ops::parse_clipboard(text)?;
        let at = self.pointer_graph_pos.map(|p| (p.x, p.y));
        let r = ops::paste(&mut self.doc.preset.graph, &mut self.history, &clip, at);
        self.graph_changed();
        r
    }

    pub fn delete_selection(&mut self) {
        let sel = std::mem::take(&mut self.selection);
        ops::delete_nodes(&mut self.doc.preset.graph, &mut self.history, &sel);
        self.graph_changed();
    }

    pub fn duplicate(&mut self, nodes: &[NodeId]) {
        if nodes.is_empty() {
            return;
        }
        let clip = ops::copy_nodes(self.graph(), nodes);
        if let Err(e) = ops::paste(&mut self.doc.preset.graph, &mut self.history, &clip, None) {
            self.set_status(e);
        }
        self.graph_changed();
    }

    /// Makes the view show these nodes (all nodes when empty).
    pub fn frame_nodes(&mut self, nodes: &[NodeId]) {
        self.frame_nodes_at_least(nodes, MIN_SCALE, MAX_SCALE);
    }

    /// Like [`Editor::frame_nodes`], but never zooms out below `min_scale`:
    /// when the nodes do not fit, the right-hand side (the output) is shown.
    fn frame_nodes_at_least(&mut self, nodes: &[NodeId], min_scale: f32, max_scale: f32) {
        let ids: Vec<NodeId> = if nodes.is_empty() {
            self.graph().nodes.iter().map(|n| n.id).collect()
        } else {
            nodes.to_vec()
        };
        let mut bb = Rect::NOTHING;
        for id in &ids {
            let r = self.rects.get(id).copied().or_else(|| {
                let (w, h) = ops::estimated_size(self.graph(), self.lib, *id);
                let at = self
                    .graph()
                    .layout
                    .get(id)
                    .map(|l| Pos2::new(l.x, l.y))
                    .or_else(|| self.auto_pos.get(id).copied())?;
                Some(Rect::from_min_size(at, Vec2::new(w, h)))
            });
            if let Some(r) = r {
                bb = bb.union(r);
            }
        }
        if !bb.is_finite() || !self.graph_rect.is_finite() {
            return;
        }
        let bb = bb.expand(40.0);
        let view = self.graph_rect;
        let fit = (view.width() / bb.width()).min(view.height() / bb.height());
        let scale = fit.clamp(min_scale.max(MIN_SCALE), max_scale.min(MAX_SCALE));
        let translation = if scale > fit {
            // too big to show whole: keep the output end in view
            view.right_center().to_vec2() - bb.right_center().to_vec2() * scale
        } else {
            view.center().to_vec2() - bb.center().to_vec2() * scale
        };
        self.set_transform = Some(TSTransform::new(translation, scale));
    }

    /// Lays the graph out tidily (see [`ops::arrange`]), using the sizes the
    /// nodes were drawn at, as one undo step.
    pub fn arrange(&mut self) {
        let scale_free = |r: &Rect| (r.width(), r.height());
        let sizes: BTreeMap<NodeId, (f32, f32)> = self
            .graph()
            .nodes
            .iter()
            .map(|n| {
                let s = self
                    .rects
                    .get(&n.id)
                    .map(scale_free)
                    .unwrap_or_else(|| ops::estimated_size(self.graph(), self.lib, n.id));
                (n.id, s)
            })
            .collect();
        let positions = ops::arrange(self.graph(), |id| {
            sizes.get(&id).copied().unwrap_or((160.0, 60.0))
        });
        self.history.begin_group();
        for (id, (x, y)) in positions {
            let _ = self
                .history
                .apply(&mut self.doc.preset.graph, Edit::Move { node: id, x, y });
        }
        self.history.end_group();
        self.graph_changed();
        self.frame_nodes(&[]);
    }

    pub fn new_document(&mut self, doc: Doc) {
        self.doc = doc;
        self.history = History::new();
        self.mark_saved();
        self.snarl = Snarl::new();
        self.to_snarl.clear();
        self.auto_pos.clear();
        // a fresh widget state: no stale selection, framed on the new graph
        self.snarl_gen += 1;
        self.rects.clear();
        self.selection.clear();
        self.good = None;
        self.failed = None;
        self.last_compile_key = None;
        self.autosaved_text = None;
        self.graph_changed();
        self.send_preview_context();
        self.frames = 0;
    }

    pub fn open(&mut self, path: &Path) -> Result<(), String> {
        let doc = Doc::open(path)?;
        self.recent.add(&self.state_dir, path);
        self.new_document(doc);
        Recovery::clear(&self.state_dir);
        Ok(())
    }

    pub fn open_builtin(&mut self, name: &str) -> Result<(), String> {
        let doc = Doc::builtin(name).ok_or_else(|| format!("no built-in preset {name:?}"))?;
        self.new_document(doc);
        Ok(())
    }

    pub fn save(&mut self) -> Result<(), String> {
        match self.doc.path.clone() {
            Some(p) => self.save_as(&p),
            None => {
                self.prompt = Some(Prompt::Path(
                    PathAction::SaveAs,
                    default_save_name(&self.doc),
                ));
                Ok(())
            }
        }
    }

    pub fn save_as(&mut self, path: &Path) -> Result<(), String> {
        if path.extension().is_none_or(|e| e != "ron") {
            return Err(format!("{}: save as a .ron file", path.display()));
        }
        self.doc.preset.metadata.graph_hash = rainforge_presets::preset::graph_hash(self.graph());
        self.doc.save_to(path)?;
        self.doc.path = Some(path.to_path_buf());
        self.mark_saved();
        self.recent.add(&self.state_dir, path);
        Recovery::clear(&self.state_dir);
        self.autosaved_text = None;
        self.set_status(format!("saved {}", path.display()));
        Ok(())
    }

    pub fn export_bundle(&mut self, out: &Path) -> Result<(), String> {
        let mut preset = self.doc.preset.clone();
        preset.kind = rainforge_presets::PresetKind::Material;
        let base = self.doc.base_dir();
        let fields = if preset.fields.is_empty() {
            Vec::new()
        } else {
            // baked already for the preview, in most cases: from memory
            let gpu = rainforge_runtime::Gpu::new().map_err(|e| e.to_string())?;
            rainforge_runtime::fields::bake_for_bundle(&gpu, &preset, &base)
                .map_err(|e| e.to_string())?
        };
        rainforge_presets::bundle::export(&preset, &base, out, true, &fields)
            .map_err(|e| e.to_string())?;
        self.set_status(format!("exported bundle {}", out.display()));
        Ok(())
    }

    /// Writes the recovery file when there is unsaved work that changed
    /// since the last write. Returns true when it wrote.
    pub fn autosave(&mut self) -> bool {
        if !self.is_dirty() {
            return false;
        }
        let text = self.doc.to_text();
        if self.autosaved_text.as_ref() == Some(&text) {
            return false;
        }
        match Recovery::of(&self.doc).write(&self.state_dir) {
            Ok(()) => {
                self.autosaved_text = Some(text);
                true
            }
            Err(e) => {
                self.set_status(format!("autosave failed: {e}"));
                false
            }
        }
    }

    /// Restores the work of a recovery file.
    pub fn recover(&mut self, r: &Recovery) -> Result<(), String> {
        let doc = r.document()?;
        let saved = match &doc.path {
            Some(p) => std::fs::read_to_string(p).unwrap_or_default(),
            None => String::new(),
        };
        self.new_document(doc);
        // recovered work is unsaved work
        self.saved_text = saved;
        self.dirty_cache.set(None);
        Ok(())
    }

    /// Asks to run `then`, first prompting when there are unsaved changes.
    pub fn guarded(&mut self, then: AfterPrompt) {
        if self.is_dirty() {
            self.prompt = Some(Prompt::Unsaved(then));
        } else {
            self.run_after(then);
        }
    }

    fn run_after(&mut self, then: AfterPrompt) {
        let r = match then {
            AfterPrompt::Quit => {
                Recovery::clear(&self.state_dir);
                self.quit = true;
                Ok(())
            }
            AfterPrompt::New => {
                self.new_document(Doc::untitled());
                Ok(())
            }
            AfterPrompt::Open(p) => self.open(&p),
            AfterPrompt::OpenBuiltin(n) => self.open_builtin(&n),
            AfterPrompt::NewEffect => {
                self.new_document(Doc::untitled_effect());
                Ok(())
            }
            AfterPrompt::OpenBuiltinEffect(n) => match Doc::builtin_effect(&n) {
                Some(doc) => {
                    self.new_document(doc);
                    Ok(())
                }
                None => Err(format!("no built-in effect {n:?}")),
            },
        };
        if let Err(e) = r {
            self.set_status(e);
        }
    }

    // ------------------------------------------------------------------
    // the frame

    /// Draws one frame. Call once per frame with the window's root `Ui`.
    pub fn ui(&mut self, ui: &mut egui::Ui) {
        let ctx = ui.ctx().clone();
        self.poll_workers(&ctx);
        self.pointer_grouping(&ctx);
        self.shortcuts(&ctx);

        egui::Panel::top("menu").show(ui, |ui| self.menu_bar(ui));
        egui::Panel::bottom("status").show(ui, |ui| self.status_bar(ui));
        egui::Panel::left("side")
            .default_size(290.0)
            .resizable(true)
            .show(ui, |ui| {
                egui::ScrollArea::vertical().show(ui, |ui| {
                    self.parameters_panel(ui);
                    // a field has no road and no weather: it is baked flat
                    if !self.doc.is_field() {
                        ui.separator();
                        self.weather_panel(ui);
                    }
                });
            });
        egui::Panel::right("preview")
            .default_size(420.0)
            .resizable(true)
            .show(ui, |ui| self.preview_panel(ui));
        egui::Panel::bottom("bottom")
            .default_size(190.0)
            .resizable(true)
            .show(ui, |ui| self.bottom_panel(ui));
        egui::CentralPanel::default().show(ui, |ui| self.graph_view(ui));

        self.palette_window(&ctx);
        self.prompt_window(&ctx);
        self.frames += 1;
        if self.frames == 2 {
            // text at its native size (the graph widget renders text at
            // twice the scale): a large graph opens at its output end
            self.frame_nodes_at_least(&[], 0.5, 0.8);
            ctx.request_repaint();
        }

        if !ctx.input(|i| i.pointer.any_down()) {
            self.commit_moves();
        }
        if self.last_autosave.elapsed() >= AUTOSAVE_EVERY {
            self.last_autosave = Instant::now();
            self.autosave();
        }
        if self.compiler.requested.is_some() || self.playing {
            ctx.request_repaint_after(Duration::from_millis(30));
        }
        ctx.request_repaint_after(AUTOSAVE_EVERY);
    }

    fn poll_workers(&mut self, ctx: &egui::Context) {
        if let Some(o) = self.compiler.poll() {
            self.take_outcome(o);
        }
        let events = self.preview.as_ref().map(|p| p.poll()).unwrap_or_default();
        for e in events {
            self.take_preview_event(ctx, e);
        }
    }

    fn take_preview_event(&mut self, ctx: &egui::Context, e: PreviewEvent) {
        match e {
            PreviewEvent::Image {
                image,
                render,
                swap,
                builds,
                swaps,
            } => {
                self.preview_builds = builds;
                self.preview_swaps = swaps;
                if let (Some(swap), Some(g)) = (swap, &self.good) {
                    self.structural_edit = Some(StructuralEdit {
                        compile: g.elapsed,
                        pipeline: swap,
                        frame: render,
                    });
                }
                let size = [image.width() as usize, image.height() as usize];
                self.preview_hash = {
                    use std::hash::{Hash, Hasher};
                    let mut h = std::collections::hash_map::DefaultHasher::new();
                    image.as_raw().hash(&mut h);
                    h.finish()
                };
                let color = egui::ColorImage::from_rgba_unmultiplied(size, image.as_raw());
                match &mut self.preview_tex {
                    Some(t) => t.set(color, egui::TextureOptions::LINEAR),
                    None => {
                        self.preview_tex =
                            Some(ctx.load_texture("preview", color, egui::TextureOptions::LINEAR))
                    }
                }
                self.preview_frames += 1;
                self.preview_render = Some(render);
                if image.width() == self.preview_full_width {
                    self.preview_full_render = Some(render);
                }
            }
            PreviewEvent::Error(m) => self.preview_status = m,
            PreviewEvent::Adapter(a) => self.preview_status = a,
        }
    }

    /// A hash of the last preview image's pixels (for tests).
    #[doc(hidden)]
    pub fn preview_frames_image_hash(&self) -> u64 {
        self.preview_hash
    }

    /// Waits until more than `after` preview frames have arrived (for tests
    /// and tools).
    pub fn wait_for_preview(&mut self, ctx: &egui::Context, after: u64, timeout: Duration) -> bool {
        let deadline = Instant::now() + timeout;
        while self.preview_frames <= after {
            let Some(left) = deadline.checked_duration_since(Instant::now()) else {
                return false;
            };
            let Some(p) = &self.preview else { return false };
            match p.wait(left) {
                Some(e) => self.take_preview_event(ctx, e),
                None => return false,
            }
        }
        true
    }

    /// Everything done during one press of the pointer (a drag of a slider,
    /// a node or a wire) undoes as one step.
    fn pointer_grouping(&mut self, ctx: &egui::Context) {
        let down = ctx.input(|i| i.pointer.any_down());
        if down && !self.pointer_group_open {
            self.history.begin_group();
            self.pointer_group_open = true;
        } else if !down && self.pointer_group_open {
            self.history.end_group();
            self.pointer_group_open = false;
        }
    }

    fn shortcuts(&mut self, ctx: &egui::Context) {
        if ctx.input(|i| i.viewport().close_requested()) && !self.quit {
            if self.is_dirty() {
                ctx.send_viewport_cmd(egui::ViewportCommand::CancelClose);
                self.prompt = Some(Prompt::Unsaved(AfterPrompt::Quit));
            } else {
                Recovery::clear(&self.state_dir);
                self.quit = true;
            }
        }
        let typing = ctx.egui_wants_keyboard_input();
        let cmd = |k: Key| ctx.input_mut(|i| i.consume_key(Modifiers::COMMAND, k));
        if cmd(Key::S)
            && let Err(e) = self.save()
        {
            self.set_status(e);
        }
        if cmd(Key::O) {
            self.prompt = Some(Prompt::Path(PathAction::Open, String::new()));
        }
        if cmd(Key::N) {
            self.guarded(AfterPrompt::New);
        }
        if typing || self.prompt.is_some() {
            return;
        }
        if ctx.input_mut(|i| i.consume_key(Modifiers::COMMAND | Modifiers::SHIFT, Key::Z))
            || cmd(Key::Y)
        {
            self.redo();
        }
        if cmd(Key::Z) {
            self.undo();
        }
        if cmd(Key::D) {
            let sel = self.selection.clone();
            self.duplicate(&sel);
        }
        let (copy, cut, paste) = ctx.input(|i| {
            let mut r = (false, false, None);
            for e in &i.events {
                match e {
                    egui::Event::Copy => r.0 = true,
                    egui::Event::Cut => r.1 = true,
                    egui::Event::Paste(t) => r.2 = Some(t.clone()),
                    _ => {}
                }
            }
            r
        });
        if (copy || cut)
            && let Some(text) = self.copy_selection()
        {
            ctx.copy_text(text);
            if cut {
                self.delete_selection();
            }
        }
        if let Some(t) = paste
            && let Err(e) = self.paste_text(&t)
        {
            self.set_status(e);
        }
        let plain = |k: Key| ctx.input_mut(|i| i.consume_key(Modifiers::NONE, k));
        if plain(Key::Delete) || plain(Key::X) || plain(Key::Backspace) {
            self.delete_selection();
        }
        if plain(Key::F) {
            let sel = self.selection.clone();
            self.frame_nodes(&sel);
        }
        if plain(Key::Home) {
            self.frame_nodes(&[]);
        }
        if plain(Key::Tab) {
            let at = ctx
                .input(|i| i.pointer.hover_pos())
                .unwrap_or(self.graph_rect.center());
            self.palette = Some((at, String::new()));
        }
        if plain(Key::Escape) {
            self.palette = None;
        }
    }

    fn menu_bar(&mut self, ui: &mut egui::Ui) {
        egui::MenuBar::new().ui(ui, |ui| {
            ui.menu_button("File", |ui| {
                if ui.button("New   Ctrl+N").clicked() {
                    self.guarded(AfterPrompt::New);
                    ui.close();
                }
                if ui.button("Open…   Ctrl+O").clicked() {
                    self.prompt = Some(Prompt::Path(PathAction::Open, String::new()));
                    ui.close();
                }
                ui.menu_button("Open built-in preset", |ui| {
                    for name in rainforge_presets::library::names() {
                        if ui.button(name).clicked() {
                            self.guarded(AfterPrompt::OpenBuiltin(name.to_string()));
                            ui.close();
                        }
                    }
                });
                if ui.button("New effect").clicked() {
                    self.guarded(AfterPrompt::NewEffect);
                    ui.close();
                }
                ui.menu_button("Open built-in effect", |ui| {
                    for (name, _) in rainforge_presets::effects::BUILTIN {
                        if ui.button(*name).clicked() {
                            self.guarded(AfterPrompt::OpenBuiltinEffect(name.to_string()));
                            ui.close();
                        }
                    }
                });
                ui.menu_button("Open recent", |ui| {
                    if self.recent.files.is_empty() {
                        ui.weak("no recent files");
                    }
                    for p in self.recent.files.clone() {
                        if ui.button(p.display().to_string()).clicked() {
                            self.guarded(AfterPrompt::Open(p));
                            ui.close();
                        }
                    }
                });
                ui.separator();
                if ui.button("Save   Ctrl+S").clicked() {
                    if let Err(e) = self.save() {
                        self.set_status(e);
                    }
                    ui.close();
                }
                if ui.button("Save As…").clicked() {
                    self.prompt = Some(Prompt::Path(
                        PathAction::SaveAs,
                        default_save_name(&self.doc),
                    ));
                    ui.close();
                }
                if ui.button("Export bundle…").clicked() {
                    self.prompt = Some(Prompt::Path(
                        PathAction::ExportBundle,
                        format!("{}-bundle", self.doc.preset.name.replace(' ', "-")),
                    ));
                    ui.close();
                }
                ui.separator();
                if ui.button("Quit").clicked() {
                    self.guarded(AfterPrompt::Quit);
                    ui.close();
                }
            });
            ui.menu_button("Edit", |ui| {
                if ui
                    .add_enabled(self.history.can_undo(), egui::Button::new("Undo   Ctrl+Z"))
                    .clicked()
                {
                    self.undo();
                    ui.close();
                }
                if ui
                    .add_enabled(
                        self.history.can_redo(),
                        egui::Button::new("Redo   Ctrl+Shift+Z"),
                    )
                    .clicked()
                {
                    self.redo();
                    ui.close();
                }
                ui.separator();
                if ui.button("Copy   Ctrl+C").clicked() {
                    if let Some(t) = self.copy_selection() {
                        ui.ctx().copy_text(t);
                    }
                    ui.close();
                }
                if ui.button("Duplicate   Ctrl+D").clicked() {
                    let sel = self.selection.clone();
                    self.duplicate(&sel);
                    ui.close();
                }
                if ui.button("Delete   Del").clicked() {
                    self.delete_selection();
                    ui.close();
                }
                ui.separator();
                if ui.button("Add node…   Tab").clicked() {
                    self.palette = Some((self.graph_rect.center(), String::new()));
                    ui.close();
                }
                if ui.button("Arrange nodes").clicked() {
                    self.arrange();
                    ui.close();
                }
                if ui.button("Frame selection   F").clicked() {
                    let sel = self.selection.clone();
                    self.frame_nodes(&sel);
                    ui.close();
                }
                if ui.button("Frame all   Home").clicked() {
                    self.frame_nodes(&[]);
                    ui.close();
                }
            });
            ui.separator();
            let dirty = if self.is_dirty() { " •" } else { "" };
            ui.label(format!("{}{dirty}", self.doc.title()));
        });
    }

    fn status_bar(&mut self, ui: &mut egui::Ui) {
        ui.horizontal(|ui| {
            let (n_err, n_warn) = (
                self.analysis.blocking_errors().len()
                    + usize::from(matches!(self.failed, Some(CompileError::Shader { .. }))),
                self.analysis.warnings().len(),
            );
            if n_err > 0 {
                ui.colored_label(Color32::from_rgb(255, 100, 90), format!("{n_err} error(s)"));
            } else {
                ui.colored_label(Color32::from_rgb(120, 200, 120), "compiles");
            }
            if n_warn > 0 {
                ui.colored_label(
                    Color32::from_rgb(230, 190, 80),
                    format!("{n_warn} warning(s)"),
                );
            }
            if self.compiler.requested.is_some() {
                ui.spinner();
                ui.label("compiling");
            }
            ui.separator();
            ui.label(format!(
                "{} nodes, {} links",
                self.graph().nodes.len(),
                self.graph().links.len()
            ));
            if let Some((msg, at)) = &self.status
                && at.elapsed() < Duration::from_secs(8)
            {
                ui.separator();
                ui.label(egui::RichText::new(msg).color(Color32::from_rgb(250, 200, 120)));
            }
        });
    }

    fn parameters_panel(&mut self, ui: &mut egui::Ui) {
        ui.heading("Parameters");
        let params = self.graph().parameters.clone();
        if params.is_empty() {
            ui.weak("No exposed parameters. Add one, then read it with a Parameter node.");
        }
        let mut edits: Vec<Edit> = Vec::new();
        let mut rename: Option<(String, String)> = None;
        for p in &params {
            egui::CollapsingHeader::new(format!("{} : {}", p.name, p.ty))
                .id_salt(("param", &p.name))
                .default_open(true)
                .show(ui, |ui| {
                    let key = egui::Id::new(("param-name", &p.name));
                    let mut name = ui
                        .data(|d| d.get_temp::<String>(key))
                        .unwrap_or_else(|| p.name.clone());
                    ui.horizontal(|ui| {
                        ui.label("name");
                        let r = ui.text_edit_singleline(&mut name);
                        if r.has_focus() {
                            ui.data_mut(|d| d.insert_temp(key, name.clone()));
                        }
                        if r.lost_focus() {
                            ui.data_mut(|d| d.remove::<String>(key));
                            if name != p.name {
                                rename = Some((p.name.clone(), name.clone()));
                            }
                        }
                    });
                    let (lo, hi) = p.range.unwrap_or((0.0, 1.0));
                    let mut q = p.clone();
                    let mut comps = q.default.components().to_vec();
                    let mut changed = false;
                    ui.horizontal(|ui| {
                        ui.label("value");
                        for c in comps.iter_mut() {
                            changed |= ui
                                .add(egui::Slider::new(c, lo..=hi.max(lo + 1e-6)))
                                .changed();
                        }
                    });
                    let (mut lo2, mut hi2) = (lo, hi);
                    ui.horizontal(|ui| {
                        ui.label("range");
                        changed |= ui.add(egui::DragValue::new(&mut lo2).speed(0.01)).changed();
                        changed |= ui.add(egui::DragValue::new(&mut hi2).speed(0.01)).changed();
                    });
                    if changed {
                        q.default = value_of(p.ty, &comps);
                        if hi2 > lo2 {
                            q.range = Some((lo2, hi2));
                        }
                        if q != *p {
                            edits.push(Edit::UpdateParameter {
                                name: p.name.clone(),
                                parameter: q,
                            });
                        }
                    }
                    if !p.doc.is_empty() {
                        ui.weak(&p.doc);
                    }
                    if ui.small_button("remove").clicked() {
                        edits.push(Edit::RemoveParameter(p.name.clone()));
                    }
                });
        }
        ui.horizontal(|ui| {
            for (label, ty) in [("+ f32", ValueType::F32), ("+ vec3", ValueType::Vec3)] {
                if ui.button(label).clicked() {
                    let mut i = params.len() + 1;
                    let name = loop {
                        let n = format!("param_{i}");
                        if self.graph().parameter(&n).is_none() {
                            break n;
                        }
                        i += 1;
                    };
                    edits.push(Edit::AddParameter(rainforge_graph::Parameter {
                        name,
                        ty,
                        default: Value::splat(ty, 0.5),
                        range: Some((0.0, 1.0)),
                        doc: String::new(),
                    }));
                }
            }
        });
        for e in edits {
            if let Err(m) = self.apply(e) {
                self.set_status(m);
            }
        }
        if let Some((old, new)) = rename {
            let r =
                ops::rename_parameter(&mut self.doc.preset.graph, &mut self.history, &old, &new);
            self.graph_changed();
            if let Err(m) = r {
                self.set_status(m);
            }
        }
    }

    fn weather_panel(&mut self, ui: &mut egui::Ui) {
        ui.heading("Weather");
        let before = self.doc.preset.weather.clone();
        let w = &mut self.doc.preset.weather;
        ui.horizontal(|ui| {
            ui.label("rain");
            ui.add(
                egui::Slider::new(&mut w.rain_rate, 0.0..=200.0)
                    .logarithmic(true)
                    .suffix(" mm/h"),
            );
        });
        ui.horizontal_wrapped(|ui| {
            for (name, rate) in INTENSITIES {
                if ui
                    .selectable_label((w.rain_rate - rate).abs() < 1e-3, name)
                    .clicked()
                {
                    w.rain_rate = rate;
                }
            }
        });
        ui.horizontal(|ui| {
            ui.label("time");
            ui.add(egui::Slider::new(&mut w.time, 0.0..=7200.0).suffix(" s"));
            let label = if self.playing { "⏸" } else { "▶" };
            if ui
                .button(label)
                .on_hover_text("run the rain clock")
                .clicked()
            {
                self.playing = !self.playing;
            }
        });
        let mut stops = w.stopped_after.is_some();
        ui.horizontal(|ui| {
            ui.checkbox(&mut stops, "rain stops after");
            let mut s = w.stopped_after.unwrap_or(600.0);
            if stops {
                ui.add(
                    egui::DragValue::new(&mut s)
                        .range(0.0..=86400.0)
                        .suffix(" s"),
                );
            }
            w.stopped_after = stops.then_some(s);
        });
        ui.horizontal(|ui| {
            for (label, sky) in [
                ("day", Sky::Day),
                ("overcast", Sky::Overcast),
                ("night", Sky::Night),
            ] {
                ui.radio_value(&mut w.sky, sky, label);
            }
        });
        ui.horizontal(|ui| {
            ui.label("sun");
            ui.add(
                egui::DragValue::new(&mut w.sun.altitude_deg)
                    .range(-30.0..=90.0)
                    .suffix("° alt"),
            );
            ui.add(
                egui::DragValue::new(&mut w.sun.azimuth_deg)
                    .range(0.0..=360.0)
                    .suffix("° az"),
            );
        });
        ui.horizontal(|ui| {
            ui.label("clouds");
            ui.add(egui::Slider::new(&mut w.cloudiness, 0.0..=1.0));
        });
        let speed_before = self.doc.preset.traffic.speed_kmh;
        ui.horizontal(|ui| {
            ui.label("cars");
            ui.add(
                egui::Slider::new(
                    &mut self.doc.preset.traffic.speed_kmh,
                    0.0..=rainforge_presets::preset::Traffic::MAX_SPEED_KMH,
                )
                .suffix(" km/h"),
            )
            .on_hover_text("speed of the traffic: tyres throw spray above about 48 km/h");
        });
        self.water_controls(ui);
        let w = &mut self.doc.preset.weather;
        ui.horizontal(|ui| {
            ui.label("wind");
            ui.add(
                egui::DragValue::new(&mut w.wind.speed)
                    .range(0.0..=40.0)
                    .suffix(" m/s"),
            );
            ui.add(
                egui::DragValue::new(&mut w.wind.direction_deg)
                    .range(0.0..=360.0)
                    .suffix("°"),
            );
        });
        let (_, d) = weather_at(w, w.time);
        egui::Grid::new("derived").num_columns(2).show(ui, |ui| {
            ui.label("intensity");
            ui.label(d.intensity);
            ui.end_row();
            ui.label("wetness");
            ui.label(format!("{:.2}", d.wetness.value));
            ui.end_row();
            ui.label("water level");
            ui.label(format!("{:.2}", d.water_level.value));
            ui.end_row();
            ui.label("visibility");
            ui.label(format!("{:.0} m", d.visibility_m.value));
            ui.end_row();
            ui.label("drops");
            ui.label(format!("{:.0} /m³", d.drops_per_m3.value));
            ui.end_row();
        });
        if (self.doc.preset.weather != before && !self.playing)
            || self.doc.preset.traffic.speed_kmh != speed_before
        {
            self.weather_dirty = true;
        }
    }

    /// The water simulations' knobs (the preset's `water`): on/off, and per
    /// grid its wave speed, damping and strength. Unstable or malformed
    /// values are shown, not sent.
    fn water_controls(&mut self, ui: &mut egui::Ui) {
        let before = self.doc.preset.water;
        let water = &mut self.doc.preset.water;
        ui.collapsing("water", |ui| {
            ui.checkbox(&mut water.simulation, "simulation")
                .on_hover_text("rain ripples and the waves wheels push through puddles");
            for (name, g, fastest) in [
                ("ripples", &mut water.ripples, 1.0),
                ("waves", &mut water.waves, 5.0),
            ] {
                ui.label(name);
                ui.horizontal(|ui| {
                    ui.add(
                        egui::DragValue::new(&mut g.speed_m_s)
                            .range(0.01..=fastest)
                            .speed(0.01)
                            .suffix(" m/s"),
                    )
                    .on_hover_text("wave speed");
                    ui.add(
                        egui::DragValue::new(&mut g.damping)
                            .range(0.5..=1.0)
                            .speed(0.001)
                            .prefix("damping "),
                    );
                    ui.add(
                        egui::DragValue::new(&mut g.strength)
                            .range(0.0..=10.0)
                            .speed(0.05)
                            .prefix("strength "),
                    );
                });
            }
        });
        if self.doc.preset.water != before {
            self.weather_dirty = true;
            let problems = self.doc.preset.water.check();
            match (problems.first(), &self.preview) {
                (Some(problem), _) => self.status = Some((problem.clone(), Instant::now())),
                (None, Some(p)) => {
                    p.set_water(self.doc.preset.water, self.doc.preset.seed);
                    self.preview_sent = None;
                }
                (None, None) => {}
            }
        }
    }

    fn preview_panel(&mut self, ui: &mut egui::Ui) {
        ui.horizontal(|ui| {
            ui.heading("Preview");
            ui.checkbox(&mut self.paused, "pause");
            // a field is shown flat: no road to reflect in, no camera
            if !self.doc.is_field() {
                ui.checkbox(&mut self.reflections, "reflections");
            }
        });
        // a field graph: its outputs, baked and tiled 2 x 2
        let outputs: Vec<String> = self
            .good
            .as_ref()
            .and_then(|g| g.shader.interface.field.as_ref())
            .map(|f| f.outputs.iter().map(|o| o.name.clone()).collect())
            .unwrap_or_default();
        if !outputs.is_empty() {
            ui.horizontal_wrapped(|ui| {
                ui.label(format!(
                    "field, baked at {0} x {0}, tiled 2 x 2; output:",
                    worker::FIELD_PREVIEW_SIZE
                ));
                for (i, name) in outputs.iter().enumerate() {
                    if ui.selectable_label(self.field_output == i, name).clicked() {
                        self.field_output = i;
                        if let Some(p) = &self.preview {
                            p.set_field_output(i);
                        }
                        self.preview_sent = None;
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
                    if let Some(p) = &self.preview {
                        p.set_field_seed(self.field_seed);
                    }
                    self.preview_sent = None;
                }
            });
        }
        if !self.doc.is_field() {
            ui.horizontal(|ui| {
                for (name, c) in CameraPreset::ALL {
                    if ui
                        .selectable_label(
                            self.camera.preset == c
                                && self.camera.yaw == 0.0
                                && self.camera.pitch == 0.0
                                && self.camera.zoom == 1.0,
                            name,
                        )
                        .clicked()
                    {
                        self.camera = PreviewCamera {
                            preset: c,
                            yaw: 0.0,
                            pitch: 0.0,
                            zoom: 1.0,
                        };
                    }
                }
            });
        }
        let width = ui.available_width().max(64.0);
        let size = Vec2::new(width, (width * 9.0 / 16.0).round());
        let (rect, resp) = ui.allocate_exact_size(size, egui::Sense::click_and_drag());
        self.preview_rect = Some(rect);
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
        match &self.preview_tex {
            Some(t) => {
                ui.painter().image(
                    t.id(),
                    rect,
                    Rect::from_min_max(Pos2::ZERO, Pos2::new(1.0, 1.0)),
                    Color32::WHITE,
                );
            }
            None if self.preview_status.starts_with("no preview") => {
                // no adapter the renderer can use: say why, the editor works on
                ui.painter().rect_filled(rect, 2.0, Color32::from_gray(30));
                let galley = ui.painter().layout(
                    self.preview_status.clone(),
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
                    match (&self.preview, &self.good, &self.failed) {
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
        // the reason there is no preview is shown in its place
        let status = if self.preview_status.starts_with("no preview") {
            ""
        } else {
            self.preview_status.as_str()
        };
        ui.weak(format!(
            "{}{}",
            status,
            self.preview_render
                .map(|d| format!(" · {:.0} ms a frame", d.as_secs_f64() * 1000.0))
                .unwrap_or_default()
        ));
        if !self.doc.is_field() {
            ui.weak("drag to orbit, scroll to zoom");
        }

        if self.playing {
            let dt = ui.input(|i| i.stable_dt).min(0.1);
            // one second of the rain clock per 1/60 of a second shown: a
            // minute of rain a second
            self.doc.preset.weather.time += dt * 60.0;
        }
        // send the frame to render
        if let Some(p) = &self.preview
            && !self.paused
            && self.good.is_some()
        {
            let ppp = ui.ctx().pixels_per_point();
            let mut w = ((size.x * ppp) as u32).clamp(64, 960);
            // while something is being dragged or the rain clock runs, a
            // slow adapter (software rendering) previews at half resolution
            // so the picture keeps up; full resolution once it settles
            let busy = self.playing || ui.input(|i| i.pointer.any_down());
            self.preview_full_width = w;
            let slow = self
                .preview_full_render
                .is_some_and(|d| d > Duration::from_millis(50));
            if busy && slow {
                w = (w / 2).max(64);
            }
            let h = (w * 9 / 16).max(36);
            let weather = &self.doc.preset.weather;
            let (wt, d) = weather_at(weather, weather.time);
            let mut f = frame_state(&wt, &d, self.camera.preset, self.reflections);
            f.camera = self.camera.camera();
            f.car_speed_kmh = Some(self.doc.preset.traffic.speed_kmh);
            let state = (f, w, h);
            if self.preview_sent.as_ref() != Some(&state) {
                p.render(f, w, h);
                self.preview_sent = Some(state);
            }
        }
    }

    fn bottom_panel(&mut self, ui: &mut egui::Ui) {
        ui.horizontal(|ui| {
            let n = self.node_errors.len() + self.errors.len();
            ui.selectable_value(&mut self.bottom, BottomTab::Diagnostics, format!("Diagnostics ({n})"));
            ui.selectable_value(&mut self.bottom, BottomTab::Code, "WGSL");
            ui.separator();
            if let Some(g) = &self.good {
                let s = &g.shader.stats;
                ui.label(format!(
                    "{} nodes used · {} naga expressions · {} texture samples · {} lines · compiled in {:.1} ms",
                    s.nodes,
                    s.naga_expressions,
                    s.texture_samples,
                    s.lines,
                    g.elapsed.as_secs_f64() * 1000.0
                ));
                if let Some(e) = &self.structural_edit {
                    ui.label(format!(
                        "· edit to pixels {:.0} ms (compile {:.1} + pipeline {:.1} + frame {:.0})",
                        e.total().as_secs_f64() * 1000.0,
                        e.compile.as_secs_f64() * 1000.0,
                        e.pipeline.as_secs_f64() * 1000.0,
                        e.frame.as_secs_f64() * 1000.0
                    ));
                }
                if g.revision != self.revision && self.failed.is_some() {
                    ui.colored_label(Color32::from_rgb(230, 190, 80), "(last good shader)");
                }
            }
        });
        ui.separator();
        match self.bottom {
            BottomTab::Diagnostics => self.diagnostics(ui),
            BottomTab::Code => self.code_view(ui),
        }
    }

    fn diagnostics(&mut self, ui: &mut egui::Ui) {
        egui::ScrollArea::vertical().show(ui, |ui| {
            if self.node_errors.is_empty() && self.errors.is_empty() {
                ui.weak("No problems.");
            }
            for e in &self.errors {
                ui.colored_label(Color32::from_rgb(255, 110, 100), e);
            }
            let mut frame = None;
            for (id, msgs) in &self.node_errors {
                for m in msgs {
                    let label = ops::node_label(self.graph(), self.lib, *id);
                    if ui
                        .link(format!("{label}: {m}"))
                        .on_hover_text("click to show the node")
                        .clicked()
                    {
                        frame = Some(*id);
                    }
                }
            }
            if let Some(CompileError::Shader { rendered, .. }) = &self.failed {
                ui.separator();
                ui.label(egui::RichText::new(rendered).monospace());
            }
            if let Some(id) = frame {
                self.frame_nodes(&[id]);
            }
        });
    }

    fn code_view(&mut self, ui: &mut egui::Ui) {
        let Some(g) = &self.good else {
            ui.weak("Nothing compiled yet.");
            return;
        };
        let wgsl = &g.shader.wgsl;
        let focus = self.selection.first().copied();
        let spans: Vec<std::ops::Range<usize>> = focus
            .map(|n| g.shader.source_map.spans_of(n).collect())
            .unwrap_or_default();
        if focus != self.code_focus {
            self.code_focus = focus;
            self.code_scroll_to = spans
                .first()
                .map(|r| wgsl[..r.start.min(wgsl.len())].matches('\n').count());
        }
        let mono = egui::FontId::monospace(12.0);
        let mut job = egui::text::LayoutJob::default();
        let normal = egui::TextFormat {
            font_id: mono.clone(),
            color: ui.visuals().text_color(),
            ..Default::default()
        };
        let lit = egui::TextFormat {
            font_id: mono.clone(),
            color: Color32::WHITE,
            background: Color32::from_rgb(70, 60, 20),
            ..Default::default()
        };
        let mut at = 0;
        let mut sorted = spans.clone();
        sorted.sort_by_key(|r| r.start);
        for r in sorted {
            let (s, e) = (r.start.max(at).min(wgsl.len()), r.end.min(wgsl.len()));
            if s >= e || !wgsl.is_char_boundary(s) || !wgsl.is_char_boundary(e) {
                continue;
            }
            job.append(&wgsl[at..s], 0.0, normal.clone());
            job.append(&wgsl[s..e], 0.0, lit.clone());
            at = e;
        }
        job.append(&wgsl[at..], 0.0, normal);
        let row = ui.fonts_mut(|f| f.row_height(&mono));
        let mut area = egui::ScrollArea::both().auto_shrink([false, false]);
        if let Some(line) = self.code_scroll_to.take() {
            area = area.vertical_scroll_offset((line as f32 - 2.0).max(0.0) * row);
        }
        area.show(ui, |ui| {
            ui.add(egui::Label::new(job).selectable(true).extend());
        });
    }

    fn graph_view(&mut self, ui: &mut egui::Ui) {
        self.graph_rect = ui.max_rect();
        let hover = ui.input(|i| i.pointer.hover_pos());
        let mut viewer = Viewer::new(
            &mut self.doc.preset.graph,
            &mut self.history,
            self.lib,
            &self.analysis,
            &self.node_errors,
            self.transform,
            &mut self.menu_query,
        );
        viewer.set_transform = self.set_transform.take();
        let widget = egui_snarl::ui::SnarlWidget::new()
            .id(egui::Id::new(("rainforge-graph", self.snarl_gen)))
            .style(snarl_style());
        // A plain click selects only the node under the pointer and a plain
        // click on empty space clears the selection, as in other node
        // editors. The graph widget selects with Shift (add) and
        // Shift+Ctrl (only this), so the click is shown to it that way.
        let saved_modifiers = ui.input(|i| i.modifiers);
        let plain_click = ui.input(|i| i.pointer.primary_clicked() && i.modifiers.is_none());
        if plain_click
            && let Some(pos) = ui.input(|i| i.pointer.interact_pos())
            && self.graph_rect.contains(pos)
        {
            let on_node = self
                .rects
                .values()
                .any(|r| (self.transform * *r).contains(pos));
            ui.ctx().input_mut(|i| {
                i.modifiers.shift = on_node;
                i.modifiers.ctrl = true;
                i.modifiers.command = true;
            });
        }
        widget.show(&mut self.snarl, &mut viewer, ui);
        ui.ctx().input_mut(|i| i.modifiers = saved_modifiers);
        let Viewer {
            changed,
            refusal,
            requests,
            transform,
            rects,
            ..
        } = viewer;
        self.transform = transform;
        self.rects = rects;
        self.pointer_graph_pos = hover
            .filter(|p| self.graph_rect.contains(*p))
            .map(|p| self.transform.inverse() * p);
        self.selection = egui_snarl::ui::get_selected_nodes(
            egui::Id::new(("rainforge-graph", self.snarl_gen)),
            ui.ctx(),
        )
        .into_iter()
        .filter_map(|s| self.snarl.get_node(s).copied())
        .collect();
        self.after_view_edits(changed, refusal);
        for r in requests {
            match r {
                Request::Insert {
                    kind,
                    at,
                    link_from,
                    link_to,
                } => {
                    let res = insert_node(
                        &mut self.doc.preset.graph,
                        &mut self.history,
                        self.lib,
                        &kind,
                        at,
                        link_from,
                        link_to,
                    );
                    self.graph_changed();
                    if let Err(e) = res {
                        self.set_status(e);
                    }
                }
                Request::Delete(id) => {
                    ops::delete_nodes(&mut self.doc.preset.graph, &mut self.history, &[id]);
                    self.graph_changed();
                }
                Request::Duplicate(id) => self.duplicate(&[id]),
                Request::Expose(id, port) => {
                    if let Err(e) = self.expose_input(id, &port) {
                        self.set_status(e);
                    }
                }
            }
        }
        if self.graph().nodes.is_empty() {
            ui.centered_and_justified(|ui| {
                ui.weak("Empty graph: press Tab or right-click to add nodes.");
            });
        }
    }

    fn palette_window(&mut self, ctx: &egui::Context) {
        let Some((at, mut query)) = self.palette.take() else {
            return;
        };
        let mut open = true;
        let mut pick = None;
        egui::Window::new("Add node")
            .id(egui::Id::new("palette"))
            .fixed_pos(at)
            .collapsible(false)
            .resizable(false)
            .open(&mut open)
            .show(ctx, |ui| {
                let r = ui.add(
                    egui::TextEdit::singleline(&mut query)
                        .hint_text("search name, category, doc")
                        .id(egui::Id::new("palette-search")),
                );
                r.request_focus();
                let enter = ui.input(|i| i.key_pressed(Key::Enter));
                egui::ScrollArea::vertical()
                    .max_height(300.0)
                    .show(ui, |ui| {
                        // the kinds this graph may hold (material or effect)
                        let kind = self.doc.preset.graph.kind;
                        let found: Vec<_> = self
                            .lib
                            .search(&query)
                            .filter(|d| d.allowed_in_kind(kind))
                            .collect();
                        for (i, d) in found.iter().enumerate() {
                            let b = ui
                                .button(format!("{}   ({})", d.name, d.category.name()))
                                .on_hover_text(d.doc);
                            if b.clicked() || (enter && i == 0) {
                                pick = Some(d.kind);
                            }
                        }
                        if found.is_empty() {
                            ui.weak("no node matches");
                        }
                    });
            });
        if let Some(kind) = pick {
            let g = self.transform.inverse() * at;
            if let Err(e) = self.add_node(kind, g) {
                self.set_status(e);
            }
        } else if open && !ctx.input(|i| i.key_pressed(Key::Escape)) {
            self.palette = Some((at, query));
        }
    }

    fn prompt_window(&mut self, ctx: &egui::Context) {
        let Some(prompt) = self.prompt.take() else {
            return;
        };
        let mut keep = true;
        let modal = egui::Modal::new(egui::Id::new("prompt")).show(ctx, |ui| match &prompt {
            Prompt::Unsaved(then) => {
                ui.heading("Unsaved changes");
                ui.label(format!("Save the changes to {}?", self.doc.title()));
                ui.horizontal(|ui| {
                    if ui.button("Save").clicked() {
                        keep = false;
                        match self.save() {
                            Ok(()) if !self.is_dirty() => self.run_after(then.clone()),
                            Ok(()) => {}
                            Err(e) => self.set_status(e),
                        }
                    }
                    if ui.button("Discard").clicked() {
                        keep = false;
                        self.mark_saved();
                        self.run_after(then.clone());
                    }
                    if ui.button("Cancel").clicked() {
                        keep = false;
                    }
                });
            }
            Prompt::Recover(r) => {
                ui.heading("Recover unsaved work?");
                let what = r
                    .path
                    .as_ref()
                    .map(|p| p.display().to_string())
                    .unwrap_or_else(|| "an untitled document".into());
                ui.label(format!(
                    "The last session ended with unsaved changes to {what} (autosaved {}).",
                    ago(r.saved_at)
                ));
                ui.horizontal(|ui| {
                    if ui.button("Recover").clicked() {
                        keep = false;
                        if let Err(e) = self.recover(r) {
                            self.set_status(format!("cannot recover: {e}"));
                        }
                    }
                    if ui.button("Discard").clicked() {
                        keep = false;
                        Recovery::clear(&self.state_dir);
                    }
                });
            }
            Prompt::Path(action, text) => {
                let mut text = text.clone();
                let title = match action {
                    PathAction::Open => "Open a graph or preset (.ron)",
                    PathAction::SaveAs => "Save as (.ron)",
                    PathAction::ExportBundle => "Export a bundle to a folder",
                };
                ui.heading(title);
                let r = ui.add(
                    egui::TextEdit::singleline(&mut text)
                        .desired_width(420.0)
                        .id(egui::Id::new("path-field")),
                );
                if !ui.ctx().memory(|m| m.focused().is_some()) {
                    r.request_focus();
                }
                let mut go = ui.input(|i| i.key_pressed(Key::Enter));
                // the folder the path points into, to pick from
                let dir = files::folder_of(&text);
                ui.weak(format!("in {}", dir.display()));
                let entries = files::listing(&dir, *action != PathAction::ExportBundle, 300);
                egui::ScrollArea::vertical()
                    .max_height(220.0)
                    .auto_shrink([false, true])
                    .show(ui, |ui| {
                        if (dir.parent().is_some() || dir == Path::new("."))
                            && ui.selectable_label(false, "▸ ../").clicked()
                        {
                            let up = if dir == Path::new(".") {
                                PathBuf::from("..")
                            } else {
                                dir.parent().map(Path::to_path_buf).unwrap_or(dir.clone())
                            };
                            text = format!("{}/", up.display());
                        }
                        for e in entries {
                            let label = if e.is_dir {
                                format!("▸ {}/", e.name)
                            } else {
                                format!("   {}", e.name)
                            };
                            let r = ui.selectable_label(false, label);
                            let full = dir.join(&e.name);
                            if r.double_clicked() && !e.is_dir {
                                text = full.display().to_string();
                                go = true;
                            } else if r.clicked() {
                                text = if e.is_dir {
                                    format!("{}/", full.display())
                                } else {
                                    full.display().to_string()
                                };
                            }
                        }
                    });
                ui.horizontal(|ui| {
                    if ui.button("OK").clicked() || go {
                        keep = false;
                        let path = PathBuf::from(text.trim());
                        let res = match action {
                            PathAction::Open => {
                                self.guarded(AfterPrompt::Open(path));
                                Ok(())
                            }
                            PathAction::SaveAs => self.save_as(&path),
                            PathAction::ExportBundle => self.export_bundle(&path),
                        };
                        if let Err(e) = res {
                            self.set_status(e);
                        }
                    }
                    if ui.button("Cancel").clicked() {
                        keep = false;
                    }
                });
                if keep {
                    self.prompt = Some(Prompt::Path(*action, text));
                }
            }
        });
        if modal.should_close() {
            keep = false;
        }
        if keep && self.prompt.is_none() {
            self.prompt = Some(prompt);
        }
    }
}

/// A value of type `ty` from components; missing ones are 0 (a document may
/// declare a parameter whose default has another type).
fn value_of(ty: ValueType, comps: &[f32]) -> Value {
    let mut c = [0.0f32; 4];
    for (d, s) in c.iter_mut().zip(comps) {
        *d = *s;
    }
    match ty {
        ValueType::F32 => Value::F32(c[0]),
        ValueType::Vec2 => Value::Vec2([c[0], c[1]]),
        ValueType::Vec3 => Value::Vec3([c[0], c[1], c[2]]),
        ValueType::Vec4 => Value::Vec4([c[0], c[1], c[2], c[3]]),
    }
}

fn default_save_name(doc: &Doc) -> String {
    match &doc.path {
        Some(p) => p.display().to_string(),
        None => format!(
            "{}.ron",
            doc.preset
                .name
                .chars()
                .map(|c| if c.is_ascii_alphanumeric() || c == '-' || c == '_' {
                    c
                } else {
                    '-'
                })
                .collect::<String>()
        ),
    }
}

fn ago(unix: u64) -> String {
    let now = std::time::SystemTime::now()
        .duration_since(std::time::UNIX_EPOCH)
        .map(|d| d.as_secs())
        .unwrap_or(unix);
    let s = now.saturating_sub(unix);
    match s {
        0..=59 => format!("{s} s ago"),
        60..=3599 => format!("{} min ago", s / 60),
        _ => format!("{} h ago", s / 3600),
    }
}

const MIN_SCALE: f32 = 0.05;
const MAX_SCALE: f32 = 2.0;

fn snarl_style() -> egui_snarl::ui::SnarlStyle {
    let mut s = egui_snarl::ui::SnarlStyle::new();
    s.collapsible = Some(true);
    s.bg_pattern = Some(egui_snarl::ui::BackgroundPattern::grid(
        Vec2::splat(40.0),
        0.0,
    ));
    s.select_rect_contained = Some(true);
    s.min_scale = Some(MIN_SCALE);
    s.max_scale = Some(MAX_SCALE);
    s
}
