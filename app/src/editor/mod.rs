//! The authoring editor: node graph, live preview, parameters, weather,
//! diagnostics and code. `Editor::ui` draws one frame into any egui `Ui`, so
//! the same code runs in the window (`rainforge edit`) and in headless UI
//! tests.

pub mod bench;
pub mod files;
pub use rainforge_graph::ops;
mod panels;
pub mod previews;
pub mod session;
mod textures;
pub mod viewer;
pub mod worker;

use egui::emath::TSTransform;
use egui::{Color32, Key, Modifiers, Pos2, Rect, Vec2};
use egui_snarl::{InPinId, NodeId as SnarlId, OutPinId, Snarl};
use files::{Doc, Recovery};
use rainforge_codegen::CompileError;
use rainforge_graph::{Edit, Graph, Library, NodeId, Value, ValueType};
use rainforge_presets::weather::{INTENSITIES, Sky};
use rainforge_runtime::preset::{frame_state, weather_at};
use rainforge_runtime::scene::CameraPreset;
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};
use viewer::{Request, Viewer, insert_node};
use worker::{MaterialSource, Preview, PreviewEvent};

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

pub use session::{Change, Good, Session};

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
    /// The file of a function made of the selection, relative to the
    /// document's folder.
    MakeFunction,
    /// The image file of the texture binding `Editor::texture_target`.
    Texture,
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

/// The editor's view of a [`Session`]: the graph widget, the preview and
/// the panels' own state.
pub struct Editor {
    /// The document and everything about it that is not on screen.
    pub session: Session,
    pub lib: &'static Library,
    preview: Option<Preview>,
    preview_tex: Option<egui::TextureHandle>,
    pub preview_frames: u64,
    /// The last message to the preview the last frame shows.
    preview_seen: u64,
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
    /// Every link as a wire of the graph widget, with the nodes it joins
    /// (the widget holds those that may show: `cull_wires`).
    wires: Vec<(OutPinId, InPinId, NodeId, NodeId)>,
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
    /// The selection the graph view showed last frame.
    view_selection: Vec<NodeId>,
    palette: Option<(Pos2, String)>,
    menu_query: String,
    /// A transient message: refused links, errors of commands.
    pub status: Option<(String, Instant)>,
    pub prompt: Option<Prompt>,
    pub bottom: BottomTab,
    last_autosave: Instant,
    pointer_group_open: bool,
    /// Wakes the window when a worker has a result (new sessions get it).
    wake: std::sync::Arc<dyn Fn() + Send + Sync>,
    /// The documents a function was entered from, outermost first.
    pub stack: Vec<Session>,
    /// The texture binding the path prompt picks a file for.
    texture_target: Option<String>,
    /// A comment whose title is being edited, and its text so far.
    comment_edit: Option<(u32, String)>,
    /// Node previews: on for every node, or for these.
    pub previews_all: bool,
    pub previews_on: std::collections::BTreeSet<NodeId>,
    previewer: previews::Previewer,
    /// The newest atlas of node previews, and its texture.
    pub atlas: Option<previews::PreviewAtlas>,
    atlas_tex: Option<egui::TextureHandle>,
    /// The nodes the last request covered, its revision, and when it was
    /// made if some textures it samples were not baked yet.
    atlas_asked: Option<(u64, Vec<NodeId>, Option<Instant>)>,
    /// Nodes whose preview the last frame drew.
    pub previews_drawn: Vec<NodeId>,
    /// Where the parts of nodes were last drawn (nodes outside the view
    /// take that room only), and what they were measured under.
    parts: viewer::PartSizes,
    parts_key: Option<PartsKey>,
    /// Nodes outside the view drawn as room only in the last frame.
    pub culled: usize,
    /// The textures the previews sample, for the preset's files and fields
    /// (by what they were read for), and whether all of them were there.
    preview_textures: Option<(String, bool, previews::TextureSet)>,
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
        let preview = options.preview.then(|| {
            let w2 = wake.clone();
            Preview::spawn(Box::new(move || w2()))
        });
        let recovery = Recovery::find(&options.state_dir);
        let session = Session::new(doc, options.state_dir, Box::new(move || w1()));
        let mut e = Editor {
            lib: session.lib,
            session,
            preview,
            preview_tex: None,
            preview_frames: 0,
            preview_seen: 0,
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
            wires: Vec::new(),
            auto_pos: BTreeMap::new(),
            snarl_gen: 0,
            transform: TSTransform::IDENTITY,
            set_transform: None,
            rects: BTreeMap::new(),
            graph_rect: Rect::from_min_size(Pos2::ZERO, Vec2::splat(400.0)),
            pointer_graph_pos: None,
            selection: Vec::new(),
            view_selection: Vec::new(),
            palette: None,
            menu_query: String::new(),
            status: None,
            prompt: recovery.map(|r| Prompt::Recover(Box::new(r))),
            bottom: BottomTab::Diagnostics,
            last_autosave: Instant::now(),
            pointer_group_open: false,
            quit: false,
            code_scroll_to: None,
            code_focus: None,
            frames: 0,
            wake: wake.clone(),
            stack: Vec::new(),
            texture_target: None,
            comment_edit: None,
            previews_all: false,
            previews_on: Default::default(),
            previewer: {
                let w = wake.clone();
                previews::Previewer::spawn(Box::new(move || w()))
            },
            atlas: None,
            atlas_tex: None,
            atlas_asked: None,
            previews_drawn: Vec::new(),
            parts: Default::default(),
            parts_key: None,
            culled: 0,
            preview_textures: None,
        };
        e.sync_view();
        e.send_preview_context();
        e
    }

    // ------------------------------------------------------------------
    // document state

    pub fn graph(&self) -> &Graph {
        self.session.graph()
    }

    /// The document being edited.
    pub fn doc(&self) -> &Doc {
        &self.session.doc
    }

    /// True when there are changes not saved to the document's file.
    pub fn is_dirty(&self) -> bool {
        self.session.is_dirty()
    }

    /// Applies an edit through the history (one undo step).
    pub fn apply(&mut self, edit: Edit) -> Result<(), String> {
        let c = self.session.apply(edit)?;
        self.after(c);
        Ok(())
    }

    /// Undoes the newest step: a graph edit, or a weather, parameter or
    /// other preset-level one.
    pub fn undo(&mut self) {
        if let Some(c) = self.session.undo() {
            self.after(c);
        }
    }

    pub fn redo(&mut self) {
        if let Some(c) = self.session.redo() {
            self.after(c);
        }
    }

    /// After the view edited the graph in place (through the history).
    fn graph_changed(&mut self) {
        let c = self.session.changed();
        self.after(c);
    }

    /// Brings the view and the preview in line with a change.
    fn after(&mut self, c: Change) {
        self.sync_view();
        match c {
            Change::Parameters(values) => {
                if let Some(p) = &self.preview {
                    if self.session.doc.is_effect() {
                        p.set_effect_parameters(&self.effect_name(), values);
                    } else {
                        p.set_parameters(values);
                    }
                }
            }
            Change::Scene => self.send_preview_context(),
            Change::Structure | Change::Layout => {}
        }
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
        p.set_water(self.session.doc.preset.water, self.session.doc.preset.seed);
        if self.session.doc.is_effect() {
            let road = rainforge_presets::library::get("heavy-rain").expect("a built-in preset");
            match rainforge_runtime::preset::material_of_preset(&road, Path::new(".")) {
                Ok(m) => p.set_material(MaterialSource {
                    wgsl: m.wgsl,
                    interface: m.interface,
                    textures: BTreeMap::new(),
                    fields: m.fields,
                    water: m.water,
                }),
                Err(e) => self.session.errors.push(e.to_string()),
            }
        } else {
            match rainforge_runtime::preset::effects_of_preset(
                &self.session.doc.preset,
                &self.session.doc.base_dir(),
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

    /// Waits until the newest revision is compiled (for tests and tools).
    pub fn wait_for_compile(&mut self, timeout: Duration) -> bool {
        match self.session.wait(timeout) {
            Ok(compiled) => {
                if compiled {
                    self.compiled();
                }
                true
            }
            Err(session::TimedOut) => false,
        }
    }

    /// Sends the newest compilation to the preview.
    fn compiled(&mut self) {
        let (Some(p), Some(good)) = (&self.preview, &self.session.good) else {
            return;
        };
        let (wgsl, interface) = (good.shader.wgsl.clone(), good.shader.interface.clone());
        let doc = &self.session.doc;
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
                name: self.effect_name(),
                wgsl,
                interface,
                parameters: self.session.compiled_parameters().clone(),
            });
            p.set_effects(effects);
        } else {
            let base = doc.base_dir();
            let textures = interface
                .textures
                .iter()
                .filter_map(|t| {
                    doc.preset
                        .textures
                        .get(&t.name)
                        .map(|rel| (t.name.clone(), base.join(rel)))
                })
                .collect();
            let mut problem = None;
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
            if let Some(m) = problem {
                self.set_status(m);
            }
        }
        self.preview_sent = None;
    }

    /// Brings the snarl view in line with the graph: nodes, positions and
    /// wires. Snarl ids of surviving nodes stay the same.
    fn sync_view(&mut self) {
        let graph = &self.session.doc.preset.graph;
        let ids: std::collections::HashSet<NodeId> = graph.nodes.iter().map(|n| n.id).collect();
        let gone: Vec<NodeId> = self
            .to_snarl
            .keys()
            .filter(|id| !ids.contains(id))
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
            .retain(|id, _| ids.contains(id) && !graph.layout.contains_key(id));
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
        let defs: std::collections::HashMap<NodeId, &rainforge_graph::NodeDef> = graph
            .nodes
            .iter()
            .filter_map(|n| Some((n.id, self.lib.def_of(graph, n)?)))
            .collect();
        let mut wires = Vec::with_capacity(graph.links.len());
        for l in &graph.links {
            let (Some(fs), Some(ts)) = (
                self.to_snarl.get(&l.from.node),
                self.to_snarl.get(&l.to.node),
            ) else {
                continue;
            };
            let (Some(fd), Some(td)) = (defs.get(&l.from.node), defs.get(&l.to.node)) else {
                continue;
            };
            let (Some(o), Some(i)) = (
                fd.outputs.iter().position(|o| o.name == l.from.port),
                td.inputs.iter().position(|i| i.name == l.to.port),
            ) else {
                continue;
            };
            let out = OutPinId {
                node: *fs,
                output: o,
            };
            let input = InPinId {
                node: *ts,
                input: i,
            };
            wires.push((out, input, l.from.node, l.to.node));
        }
        self.wires = wires;
        self.cull_wires();
    }

    /// Gives the graph widget the wires that may show in the view: those
    /// whose ends' rectangles (as last drawn), with room for the curve, meet
    /// it. The widget looks every wire up for every pin of every node, so a
    /// large graph's wires far from the view cost most of a frame. A wire
    /// with an end not drawn yet, or before the view has a size, is given.
    fn cull_wires(&mut self) {
        // a view set this frame (Home, framing) is the one drawn
        let transform = self.set_transform.unwrap_or(self.transform);
        let view = (transform.inverse() * self.graph_rect).expand(WIRE_MARGIN);
        let shows = |a: NodeId, b: NodeId| match (self.rects.get(&a), self.rects.get(&b)) {
            (Some(ra), Some(rb)) => ra.union(*rb).intersects(view),
            _ => true,
        };
        let want: std::collections::HashSet<(OutPinId, InPinId)> = self
            .wires
            .iter()
            .filter(|(_, _, a, b)| !self.graph_rect.is_positive() || shows(*a, *b))
            .map(|(o, i, _, _)| (*o, *i))
            .collect();
        let have: Vec<(OutPinId, InPinId)> = self.snarl.wires().collect();
        let mut missing = want;
        for w in have {
            if !missing.remove(&w) {
                self.snarl.disconnect(w.0, w.1);
            }
        }
        for (o, i) in missing {
            self.snarl.connect(o, i);
        }
    }

    /// How many wires the graph widget holds, of how many links it shows
    /// (see `cull_wires`).
    pub fn wires_given(&self) -> (usize, usize) {
        (self.snarl.wires().count(), self.wires.len())
    }

    /// Whether the graph widget was given the wire of a link (see
    /// `cull_wires`).
    pub fn wire_shown(&self, link: &rainforge_graph::Link) -> bool {
        self.wires.iter().any(|(o, i, from, to)| {
            *from == link.from.node
                && *to == link.to.node
                && self.snarl.wires().any(|w| w == (*o, *i))
        })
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
        if !moves.is_empty() {
            self.apply_group(moves);
        }
    }

    /// Applies edits as one undo step (those that apply).
    pub(crate) fn apply_group(&mut self, edits: Vec<Edit>) {
        self.session.history.begin_group();
        for e in edits {
            let _ = self
                .session
                .history
                .apply(&mut self.session.doc.preset.graph, e);
        }
        self.session.history.end_group();
        self.graph_changed();
    }

    // ------------------------------------------------------------------
    // commands

    pub fn set_status(&mut self, msg: impl Into<String>) {
        self.status = Some((msg.into(), Instant::now()));
    }

    pub fn add_node(&mut self, kind: &str, at: Pos2) -> Result<NodeId, String> {
        let r = insert_node(
            &mut self.session.doc.preset.graph,
            &mut self.session.history,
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
        let link = ops::check_link(self.graph(), self.lib, &self.session.analysis, &f, &t)?;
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
        let mut viewer = Viewer::new(&mut self.session, self.transform, &mut self.menu_query);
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
        self.session.compile_pending()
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
            &mut self.session.doc.preset.graph,
            &mut self.session.history,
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
        let r = ops::paste(
            &mut self.session.doc.preset.graph,
            &mut self.session.history,
            &clip,
            at,
        );
        self.graph_changed();
        r
    }

    pub fn delete_selection(&mut self) {
        let sel = std::mem::take(&mut self.selection);
        ops::delete_nodes(
            &mut self.session.doc.preset.graph,
            &mut self.session.history,
            &sel,
        );
        self.graph_changed();
    }

    pub fn duplicate(&mut self, nodes: &[NodeId]) {
        if nodes.is_empty() {
            return;
        }
        let clip = ops::copy_nodes(self.graph(), nodes);
        if let Err(e) = ops::paste(
            &mut self.session.doc.preset.graph,
            &mut self.session.history,
            &clip,
            None,
        ) {
            self.set_status(e);
        }
        self.graph_changed();
    }

    /// Where a node is shown: its saved position, or the one the view gave
    /// a node the document places nowhere.
    pub(crate) fn node_pos(&self, id: NodeId) -> Option<Pos2> {
        self.graph()
            .layout
            .get(&id)
            .map(|l| Pos2::new(l.x, l.y))
            .or_else(|| self.auto_pos.get(&id).copied())
    }

    /// The view a document opens with: text at its native size, a large
    /// graph at its output end.
    pub fn opening_view(&mut self) {
        self.frame_nodes_at_least(&[], 0.5, 0.8);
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
                let at = self.node_pos(*id)?;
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
        self.session.history.begin_group();
        for (id, (x, y)) in positions {
            let _ = self.session.history.apply(
                &mut self.session.doc.preset.graph,
                Edit::Move { node: id, x, y },
            );
        }
        self.session.history.end_group();
        self.graph_changed();
        self.frame_nodes(&[]);
    }

    pub fn new_document(&mut self, doc: Doc) {
        self.session.replace(doc);
        self.stack.clear();
        self.reset_view();
    }

    /// A fresh widget state for a new document: no stale selection, framed
    /// on the new graph.
    fn reset_view(&mut self) {
        self.snarl = Snarl::new();
        self.to_snarl.clear();
        self.auto_pos.clear();
        self.snarl_gen += 1;
        self.rects.clear();
        self.selection.clear();
        self.view_selection.clear();
        self.sync_view();
        self.send_preview_context();
        self.frames = 0;
    }

    pub fn open(&mut self, path: &Path) -> Result<(), String> {
        self.session.open(path)?;
        self.stack.clear();
        self.reset_view();
        Ok(())
    }

    // ------------------------------------------------------------------
    // functions

    /// Asks for the file of a function made of the selection.
    pub fn ask_make_function(&mut self) {
        if self.selection.is_empty() {
            self.set_status("select the nodes to make a function of");
            return;
        }
        let mut k = 1;
        let default = loop {
            let p = format!("functions/function_{k}.ron");
            if !self.session.doc.base_dir().join(&p).exists() {
                break p;
            }
            k += 1;
        };
        self.prompt = Some(Prompt::Path(PathAction::MakeFunction, default));
    }

    /// Makes a function of the selected nodes, saved at `rel` (relative to
    /// the document's folder), and puts one call of it in their place (one
    /// undo step; the file stays).
    pub fn make_function(&mut self, rel: &str) -> Result<NodeId, String> {
        let rel = rel.trim();
        if !rel.ends_with(".ron") {
            return Err(format!("{rel}: a function is saved as a .ron file"));
        }
        let full = self.session.doc.base_dir().join(rel);
        if full.exists() {
            return Err(format!(
                "{}: exists already; choose another name",
                full.display()
            ));
        }
        let name = Path::new(rel)
            .file_stem()
            .map(|s| s.to_string_lossy().replace('_', " "))
            .unwrap_or_else(|| "function".into());
        let made = rainforge_graph::function::make_function(
            self.graph(),
            self.lib,
            &self.selection,
            rel,
            &name,
        )?;
        crate::write_atomic(&full, made.function.to_ron().as_bytes())
            .map_err(|e| format!("{}: cannot write: {e}", full.display()))?;
        let g = &mut self.session.doc.preset.graph;
        g.functions.insert(rel.to_string(), made.function);
        self.session.history.begin_group();
        let mut result = Ok(());
        for e in made.edits {
            if let Err(e) = self.session.history.apply(g, e) {
                result = Err(e.to_string());
                break;
            }
        }
        self.session.history.end_group();
        self.graph_changed();
        result?;
        self.selection = vec![made.call];
        self.set_status(format!("made the function {}", full.display()));
        Ok(made.call)
    }

    /// Edits the function call node `id` calls: its file becomes the
    /// document until [`Editor::leave_function`]; the preview shows the
    /// graph it was entered from with the function as edited.
    pub fn enter_function(&mut self, id: NodeId) -> Result<(), String> {
        let node = self.graph().node(id).ok_or("no such node")?;
        let rel = rainforge_graph::function::path_of(node)
            .ok_or("the call names no function file")?
            .to_string();
        if !self.graph().functions.contains_key(&rel) {
            return Err(match &self.session.function_error {
                Some(e) => e.to_string(),
                None => format!("{rel} is not loaded"),
            });
        }
        let path = self.session.doc.base_dir().join(&rel);
        let mut doc = Doc::open(&path)?;
        // it previews under the weather, fields and water of where it is used
        let scene = self.session.scene();
        let context = match &self.session.context {
            Some(c) => session::FunctionContext {
                root: c.root.clone(),
                chain: c.chain.iter().cloned().chain([rel]).collect(),
            },
            None => session::FunctionContext {
                root: self.graph().clone(),
                chain: vec![rel],
            },
        };
        doc.preset.weather = scene.weather;
        doc.preset.fields = scene.fields;
        doc.preset.textures = scene.textures;
        doc.preset.water = scene.water;
        doc.preset.seed = scene.seed;
        let w = self.wake.clone();
        let mut inner = Session::new(doc, self.session.state_dir.clone(), Box::new(move || w()));
        inner.context = Some(context);
        inner.mark_saved();
        inner.changed();
        let outer = std::mem::replace(&mut self.session, inner);
        self.stack.push(outer);
        self.reset_view();
        Ok(())
    }

    /// Goes back up `levels` documents (1: to the one the function was
    /// entered from), saving each function left that has changes; the
    /// graphs above read the functions again.
    pub fn leave_function(&mut self, levels: usize) -> Result<(), String> {
        for _ in 0..levels {
            if self.stack.is_empty() {
                break;
            }
            if self.session.is_dirty() {
                let path = self
                    .session
                    .doc
                    .path
                    .clone()
                    .ok_or("the function has no file")?;
                self.session.save_as(&path)?;
            }
            self.session = self.stack.pop().expect("checked");
            self.session.reload_functions();
        }
        self.reset_view();
        Ok(())
    }

    pub fn open_builtin(&mut self, name: &str) -> Result<(), String> {
        let doc = Doc::builtin(name).ok_or_else(|| format!("no built-in preset {name:?}"))?;
        self.new_document(doc);
        Ok(())
    }

    pub fn save(&mut self) -> Result<(), String> {
        match self.session.doc.path.clone() {
            Some(p) => self.save_as(&p),
            None => {
                self.prompt = Some(Prompt::Path(
                    PathAction::SaveAs,
                    default_save_name(&self.session.doc),
                ));
                Ok(())
            }
        }
    }

    pub fn save_as(&mut self, path: &Path) -> Result<(), String> {
        self.session.save_as(path)?;
        self.set_status(format!("saved {}", path.display()));
        Ok(())
    }

    pub fn export_bundle(&mut self, out: &Path) -> Result<(), String> {
        self.session.export_bundle(out)?;
        self.set_status(format!("exported bundle {}", out.display()));
        Ok(())
    }

    /// Writes the recovery file when there is unsaved work that changed
    /// since the last write. Returns true when it wrote.
    pub fn autosave(&mut self) -> bool {
        match self.session.autosave() {
            Ok(wrote) => wrote,
            Err(e) => {
                self.set_status(format!("autosave failed: {e}"));
                false
            }
        }
    }

    /// Restores the work of a recovery file.
    pub fn recover(&mut self, r: &Recovery) -> Result<(), String> {
        self.session.recover(r)?;
        self.stack.clear();
        self.reset_view();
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
                self.session.clear_recovery();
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
        self.take_dropped_files(&ctx);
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
                    if !self.session.doc.is_field() {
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
            self.opening_view();
            ctx.request_repaint();
        }

        if !ctx.input(|i| i.pointer.any_down()) {
            self.commit_moves();
        }
        if self.last_autosave.elapsed() >= AUTOSAVE_EVERY {
            self.last_autosave = Instant::now();
            self.autosave();
        }
        self.request_previews();
        if self.session.compile_pending() || self.playing || self.previewer.requested.is_some() {
            ctx.request_repaint_after(Duration::from_millis(30));
        }
        ctx.request_repaint_after(AUTOSAVE_EVERY);
    }

    /// Whether node `id` shows its preview.
    pub fn previewed(&self, id: NodeId) -> bool {
        self.previews_all || self.previews_on.contains(&id)
    }

    /// Whether the shown previews are older than the graph.
    fn previewer_pending(&self) -> bool {
        self.atlas
            .as_ref()
            .is_some_and(|a| a.revision != self.session.revision)
            || self.previewer.requested.is_some()
    }

    /// Turns one node's preview on or off.
    pub fn set_node_preview(&mut self, id: NodeId, on: bool) {
        if on {
            self.previews_on.insert(id);
        } else {
            self.previews_on.remove(&id);
        }
    }

    /// Asks for the previews of the previewed nodes in view when the graph
    /// or the set changed since the last request.
    fn request_previews(&mut self) {
        let view = self.transform.inverse() * self.graph_rect;
        let mut nodes: Vec<NodeId> = self
            .graph()
            .nodes
            .iter()
            .map(|n| n.id)
            .filter(|id| self.previewed(*id))
            .filter(|id| self.rects.get(id).is_none_or(|r| r.intersects(view)))
            .collect();
        nodes.sort();
        if nodes.is_empty() {
            return;
        }
        let rev = self.session.revision;
        if let Some((r, n, incomplete)) = &self.atlas_asked
            && *r == rev
            && *n == nodes
            // textures still baking: asked again now and then
            && incomplete.is_none_or(|t| t.elapsed() < Duration::from_secs(1))
        {
            return;
        }
        let textures = self.textures_for_previews();
        let w = &self.session.doc.preset.weather;
        let (wk, d) = weather_at(w, w.time);
        self.previewer.request(previews::PreviewJob {
            seq: 0,
            textures,
            revision: rev,
            graph: self.graph().clone(),
            nodes: nodes.clone(),
            weather: rainforge_graph::WeatherBlock {
                rain_rate: wk.rain_rate,
                wetness: d.wetness.value as f32,
                water_level: d.water_level.value as f32,
                wind: [0.0, 0.0],
            },
            time: w.time,
        });
        let complete = self.preview_textures.as_ref().is_some_and(|t| t.1);
        self.atlas_asked = Some((rev, nodes, (!complete).then(Instant::now)));
    }

    /// The preset's texture files and baked fields as the previews read
    /// them; fields not baked yet (the live preview bakes them) read black
    /// until they are.
    fn textures_for_previews(&mut self) -> previews::TextureSet {
        let preset = &self.session.doc.preset;
        let key = format!("{:?}{:?}", preset.textures, preset.fields);
        if let Some((k, complete, t)) = &self.preview_textures
            && *k == key
            && *complete
        {
            return t.clone();
        }
        let base = self.session.doc.base_dir();
        let mut map = BTreeMap::new();
        let mut complete = true;
        for (name, rel) in &preset.textures {
            match image::open(base.join(rel)) {
                Ok(img) => {
                    map.insert(name.clone(), previews::texels_of(&img));
                }
                Err(_) => complete = false,
            }
        }
        match rainforge_runtime::preset::fields_of_preset(preset, &base) {
            Ok(sources) => {
                for src in sources {
                    match rainforge_runtime::fields::remembered(&src) {
                        Some(t) => {
                            for (binding, output) in &src.textures {
                                if let Some(img) = t.outputs.get(output) {
                                    map.insert(binding.clone(), previews::texels_of(img));
                                }
                            }
                        }
                        None => complete = false,
                    }
                }
            }
            Err(_) => complete = false,
        }
        let t = std::sync::Arc::new(map);
        self.preview_textures = Some((key, complete, t.clone()));
        t
    }

    fn take_atlas(&mut self, ctx: &egui::Context, a: previews::PreviewAtlas) {
        let size = [a.image.width() as usize, a.image.height() as usize];
        let color = egui::ColorImage::from_rgba_unmultiplied(size, a.image.as_raw());
        match &mut self.atlas_tex {
            Some(t) => t.set(color, egui::TextureOptions::NEAREST),
            None => {
                self.atlas_tex =
                    Some(ctx.load_texture("node-previews", color, egui::TextureOptions::NEAREST))
            }
        }
        self.atlas = Some(a);
    }

    /// Waits until the previews of the newest request arrived (for tests
    /// and tools).
    pub fn wait_for_previews(&mut self, ctx: &egui::Context, timeout: Duration) -> bool {
        if self.previewer.requested.is_none() {
            return self.atlas.is_some();
        }
        match self.previewer.wait(timeout) {
            Some(a) => {
                self.take_atlas(ctx, a);
                true
            }
            None => false,
        }
    }

    /// The pixels of a node's preview in the newest atlas.
    pub fn node_preview(&self, id: NodeId) -> Option<Vec<u8>> {
        self.atlas.as_ref()?.tile_pixels(id)
    }

    fn poll_workers(&mut self, ctx: &egui::Context) {
        if let Some(a) = self.previewer.poll() {
            self.take_atlas(ctx, a);
        }
        if self.session.poll() {
            self.compiled();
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
                seen,
            } => {
                self.preview_seen = seen;
                self.preview_builds = builds;
                self.preview_swaps = swaps;
                if let (Some(swap), Some(g)) = (swap, &self.session.good) {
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

    /// Waits until more than `after` preview frames have arrived, the last
    /// of them showing everything sent to the preview so far (a frame in
    /// flight from before an edit does not count), for tests and tools.
    pub fn wait_for_preview(&mut self, ctx: &egui::Context, after: u64, timeout: Duration) -> bool {
        let deadline = Instant::now() + timeout;
        let wanted = self.preview.as_ref().map(|p| p.sent()).unwrap_or(0);
        while self.preview_frames <= after || self.preview_seen < wanted {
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
            self.session.begin_group();
            self.pointer_group_open = true;
        } else if !down && self.pointer_group_open {
            self.session.end_group();
            self.pointer_group_open = false;
        }
    }

    fn shortcuts(&mut self, ctx: &egui::Context) {
        if ctx.input(|i| i.viewport().close_requested()) && !self.quit {
            if self.is_dirty() {
                ctx.send_viewport_cmd(egui::ViewportCommand::CancelClose);
                self.prompt = Some(Prompt::Unsaved(AfterPrompt::Quit));
            } else {
                self.session.clear_recovery();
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
        if cmd(Key::G) {
            self.ask_make_function();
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
        if plain(Key::C) {
            self.comment_selection("comment");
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

const MIN_SCALE: f32 = 0.05;
const MAX_SCALE: f32 = 2.0;

/// What the sizes of the parts of nodes depend on besides the graph's
/// revision: the previews shown (all, the chosen ones) and the nodes' errors
/// (a title with errors is longer), by a hash of them.
type PartsKey = (u64, bool, std::collections::BTreeSet<NodeId>, u64);

/// How far beyond the view a wire's curve may reach (graph units).
const WIRE_MARGIN: f32 = 200.0;
