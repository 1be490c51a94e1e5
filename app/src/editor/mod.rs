//! The authoring editor: node graph, live preview, parameters, weather,
//! diagnostics and code. `Editor::ui` draws one frame into any egui `Ui`, so
//! the same code runs in the window (`rainforge edit`) and in headless UI
//! tests.
//!
//! Its parts, each a struct in its own file: the [`Session`] (the document,
//! its one undo history and everything about it that is not on screen,
//! changed only through its commands), the [`live::LivePreview`], the
//! [`graph_view::GraphView`], the [`previews::NodePreviews`] and the
//! [`panels::Panels`] (menus, side and bottom panels, prompts). The view
//! and the panels read the session and hand back what the user asked for;
//! the editor passes it to the session and brings the parts in line with
//! the [`Change`] it reports.

pub mod bench;
pub mod files;
pub use rainforge_graph::ops;
pub mod graph_view;
mod input;
pub mod live;
pub mod panels;
pub mod previews;
pub mod session;
mod textures;
pub mod viewer;
pub mod worker;

use egui::{Pos2, Rect, Vec2};
use files::{Doc, Recovery};
use graph_view::{GraphView, MAX_SCALE, MIN_SCALE};
use live::LivePreview;
use panels::Panels;
pub use panels::{AfterPrompt, BottomTab, PathAction, Prompt};
use previews::NodePreviews;
use rainforge_graph::{Edit, Graph, Library, NodeId};
use std::path::Path;
use std::path::PathBuf;
use std::time::{Duration, Instant};
use viewer::Request;

pub use live::{PreviewCamera, StructuralEdit};
pub use session::{Change, Good, Session};

/// How often unsaved work is written to the recovery file.
pub const AUTOSAVE_EVERY: Duration = Duration::from_secs(5);

/// Options for starting the editor.
#[derive(Debug, Clone)]
pub struct Options {
    /// Render the live preview (off in most UI tests).
    pub preview: bool,
    /// Where recent files and the recovery file live.
    pub state_dir: PathBuf,
    /// Whether the preview's rain clock plays when a document with rain
    /// opens (the window's; off in UI tests, which step the clock
    /// themselves).
    pub play: bool,
}

impl Default for Options {
    fn default() -> Self {
        Options {
            preview: true,
            state_dir: files::state_dir(),
            play: true,
        }
    }
}

/// The editor: its parts, and what passes between them.
pub struct Editor {
    /// The document and everything about it that is not on screen.
    pub session: Session,
    pub lib: &'static Library,
    pub live: LivePreview,
    pub view: GraphView,
    pub previews: NodePreviews,
    pub panels: Panels,
    last_autosave: Instant,
    pointer_group_open: bool,
    /// Set when the window may close.
    pub quit: bool,
    /// UI frames drawn; the view is framed on the graph once node sizes are known.
    frames: u64,
    /// The files the open document reads, watched for what other programs
    /// change in them.
    watched: Option<Watched>,
    /// Whether the rain clock plays when a document with rain opens.
    play: bool,
    /// The scene file given in place of the preset's (`edit --scene`).
    scene_override: Option<PathBuf>,
    /// The scene file the preview draws (none: the built-in street).
    scene_loaded: Option<PathBuf>,
    /// The editor's settings (the UI scale), as saved.
    pub settings: files::Settings,
    /// Whether the saved UI scale was given to egui yet.
    scale_applied: bool,
}

/// A watch over the open document's folders and its scene's (see
/// [`crate::watch`]).
pub struct Watched {
    /// The document's file.
    doc: Option<PathBuf>,
    /// The scene file.
    scene: Option<PathBuf>,
    /// None where the folders could not be watched.
    watch: Option<crate::watch::Watch>,
}

impl Editor {
    /// An editor on `doc`. `wake` is called from the worker threads when a
    /// result is ready (the window requests a repaint with it).
    pub fn new(doc: Doc, options: Options, wake: std::sync::Arc<dyn Fn() + Send + Sync>) -> Editor {
        let recovery = Recovery::find(&options.state_dir);
        let settings = files::Settings::load(&options.state_dir);
        let session = Session::new(doc, options.state_dir, wake.clone());
        let mut e = Editor {
            lib: session.lib(),
            session,
            live: LivePreview::new(options.preview, wake.clone()),
            view: GraphView::default(),
            previews: NodePreviews::new(wake),
            panels: Panels::new(recovery.map(|r| Prompt::Recover(Box::new(r)))),
            last_autosave: Instant::now(),
            pointer_group_open: false,
            quit: false,
            frames: 0,
            watched: None,
            play: options.play,
            settings,
            scale_applied: false,
            scene_override: None,
            // the preview starts on the built-in street
            scene_loaded: None,
        };
        e.live.playing = e.play && e.session.doc().has_rain();
        e.live.open_view(&e.session);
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
        self.session.doc()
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

    /// Applies edits as one undo step (those that apply).
    pub(crate) fn apply_group(&mut self, edits: Vec<Edit>) {
        let (c, _) = self.session.apply_group(edits);
        self.after(c);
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

    /// Takes the outcome of a session command: the view and the preview
    /// follow its change, and its result is handed on.
    fn run<T>(&mut self, (change, result): (Change, T)) -> T {
        self.after(change);
        result
    }

    /// Brings the view and the preview in line with a change.
    fn after(&mut self, c: Change) {
        self.sync_view();
        match c {
            Change::Parameters(values) => self.live.send_parameters(&self.session, values),
            Change::Scene => self.send_preview_context(),
            Change::Structure | Change::Layout => {}
        }
    }

    fn sync_view(&mut self) {
        self.view.sync(self.session.graph(), self.lib);
    }

    /// Sends the live preview what it runs besides the graph.
    fn send_preview_context(&mut self) {
        if let Some(m) = self.live.send_context(&mut self.session) {
            self.set_status(m);
        }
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
        if let Some(m) = self.live.send_compiled(&self.session) {
            self.set_status(m);
        }
    }

    /// Hands the edits the view asked for to the session, one undo step
    /// each, and shows a refused link. Returns whether the graph changed.
    fn take_view_edits(&mut self, edits: Vec<Vec<Edit>>, mut refusal: Option<String>) -> bool {
        let mut changed = false;
        for step in edits.into_iter().filter(|s| !s.is_empty()) {
            let (c, refused) = self.session.apply_group(step);
            changed |= refused.is_none();
            refusal = refused.or(refusal);
            self.after(c);
        }
        if let Some(r) = refusal {
            self.set_status(format!("link refused: {r}"));
        }
        changed
    }

    // ------------------------------------------------------------------
    // commands

    /// What other programs changed in the open document's files: the
    /// document's own file reloads (one undo step; asked first over unsaved
    /// edits; a version that does not read keeps the look and says why),
    /// the others (functions, textures, pictures, fields, scene) bind the
    /// material again.
    fn poll_files(&mut self) {
        let path = self.session.doc().path.clone();
        let scene = self.scene_wanted();
        if self
            .watched
            .as_ref()
            .is_none_or(|w| w.doc != path || w.scene != scene)
        {
            let source = path
                .as_ref()
                .map(|p| p.display().to_string())
                .unwrap_or_default();
            let folders = crate::watch::folders_of(&source, scene.as_deref());
            // (a folder that cannot be watched is not tried again until the
            // document or its scene changes)
            let watch = crate::watch::Watch::new(&folders, &[]);
            if let Err(e) = &watch {
                self.set_status(format!("{e}: changes on disk are not followed"));
            }
            self.watched = Some(Watched {
                doc: path.clone(),
                scene: scene.clone(),
                watch: watch.ok(),
            });
        }
        // the scene the document names now (a reload may name another)
        if self.scene_loaded != scene {
            self.load_scene(scene.clone());
        }
        let Some(changed) = self
            .watched
            .as_ref()
            .and_then(|w| w.watch.as_ref())
            .and_then(|w| w.next(std::time::Duration::ZERO))
        else {
            return;
        };
        let doc = path.as_deref().map(crate::watch::canonical);
        let (own, others): (Vec<PathBuf>, Vec<PathBuf>) = changed
            .into_iter()
            .partition(|c| Some(crate::watch::canonical(c)) == doc);
        if !others.is_empty() {
            // a change beside the scene (its glTF, binding, graphs or
            // pictures) reads the scene again
            let mut scene_read = true;
            if let Some(file) = &scene {
                let folder = crate::watch::canonical(&rainforge_presets::document::folder_of(file));
                if others.iter().any(|c| {
                    c.parent()
                        .is_some_and(|p| crate::watch::canonical(p) == folder)
                }) {
                    scene_read = self.load_scene(scene.clone());
                }
            }
            let c = self.session.reload_resources();
            self.after(c);
            if scene_read {
                let names: Vec<String> = others.iter().map(|p| p.display().to_string()).collect();
                self.set_status(format!("reloaded after a change to {}", names.join(", ")));
            }
        }
        if let (false, Some(file)) = (own.is_empty(), path) {
            self.file_changed(&file);
        }
    }

    /// The scene file the preview should draw: `edit --scene`'s, or the one
    /// the preset names (beside its file); none for the built-in street.
    pub fn scene_wanted(&self) -> Option<PathBuf> {
        self.scene_override.clone().or_else(|| {
            let doc = self.session.doc();
            doc.preset.scene.as_ref().map(|s| doc.base_dir().join(s))
        })
    }

    /// Draws the scene in `path` (the built-in street for none) from now
    /// on, in place of `edit --scene`'s or the preset's.
    pub fn set_scene_file(
        &mut self,
        path: PathBuf,
        loaded: rainforge_runtime::scene::file::LoadedScene,
    ) {
        self.scene_override = Some(path.clone());
        self.scene_loaded = Some(path);
        self.live.set_scene(loaded);
    }

    /// Reads the scene file (the built-in street for none) into the
    /// preview; one that does not read leaves the scene as it was and says
    /// why (false).
    fn load_scene(&mut self, path: Option<PathBuf>) -> bool {
        self.scene_loaded = path.clone();
        match rainforge_runtime::scene::file::scene_for(path.as_deref(), 0, None) {
            Ok(loaded) => {
                if let Some(w) = loaded.warnings.first() {
                    self.set_status(format!("scene: {w}"));
                } else if let Some(p) = &path {
                    self.set_status(format!("scene {} read", p.display()));
                }
                self.live.set_scene(loaded);
                true
            }
            Err(e) => {
                self.set_status(format!("{e} (the scene stays as it was)"));
                false
            }
        }
    }

    /// The document's file changed on disk.
    fn file_changed(&mut self, path: &std::path::Path) {
        let doc = match Doc::open(path) {
            Ok(d) => d,
            Err(e) => {
                // the last good look stays
                self.set_status(format!("{e} (the look stays as it was)"));
                return;
            }
        };
        if doc.to_text() == self.session.saved_text() {
            // what this editor saved, or the same again
            return;
        }
        if self.is_dirty() {
            self.panels.prompt = Some(Prompt::FileChanged(path.to_path_buf()));
        } else {
            self.take_file_version(doc);
        }
    }

    /// Takes the file's version of the document (one undo step).
    pub(crate) fn take_file_version(&mut self, doc: Doc) {
        let c = self.session.take_file_version(doc);
        self.after(c);
        self.set_status(format!(
            "{} changed on disk: reloaded (undo takes it back)",
            self.session.doc().title()
        ));
    }

    /// The interface's scale: the saved one at the start; a change made
    /// with Ctrl + / Ctrl - / Ctrl 0 (egui's keyboard zoom) is saved.
    fn ui_scale(&mut self, ctx: &egui::Context) {
        if !self.scale_applied {
            self.scale_applied = true;
            ctx.set_zoom_factor(self.settings.ui_scale);
            return;
        }
        let now = ctx.zoom_factor();
        if (now - self.settings.ui_scale).abs() < 1e-4 {
            return;
        }
        let clamped = now.clamp(
            *files::Settings::SCALES.start(),
            *files::Settings::SCALES.end(),
        );
        if clamped != now {
            ctx.set_zoom_factor(clamped);
        }
        self.settings.ui_scale = clamped;
        match self.settings.save(self.session.state_dir()) {
            Ok(()) => self.set_status(format!(
                "interface at {:.0} % (Ctrl 0 for 100 %)",
                clamped * 100.0
            )),
            Err(e) => self.set_status(format!("the UI scale is not saved: {e}")),
        }
    }

    pub fn set_status(&mut self, msg: impl Into<String>) {
        self.panels.status = Some((msg.into(), Instant::now()));
    }

    pub fn add_node(&mut self, kind: &str, at: Pos2) -> Result<NodeId, String> {
        let done = self.session.insert_node(kind, (at.x, at.y), None, None);
        self.run(done)
    }

    /// Links output `from.port` of one node into input `to.port` of another,
    /// through the same check the editor's wires use.
    pub fn connect(&mut self, from: (NodeId, &str), to: (NodeId, &str)) -> Result<(), String> {
        let f = rainforge_graph::PortRef::new(from.0, from.1);
        let t = rainforge_graph::PortRef::new(to.0, to.1);
        let link = ops::check_link(self.graph(), self.lib, self.session.analysis(), &f, &t)?;
        self.apply(Edit::Connect(link))
    }

    /// Drops a wire from output pin `out` of one node onto input pin `input`
    /// of another, as the mouse does: the view's `connect` hook decides, and
    /// a refusal is shown in the status bar. Returns whether a link was made.
    pub fn drop_wire(&mut self, from: NodeId, out: usize, to: NodeId, input: usize) -> bool {
        match self.view.drop_wire(&self.session, (from, out), (to, input)) {
            Some(asked) => self.take_view_edits(asked.edits, asked.refusal),
            None => false,
        }
    }

    /// True while a compilation of the newest revision is outstanding.
    pub fn compile_pending(&self) -> bool {
        self.session.compile_pending()
    }

    /// A node's rectangle in graph space as last drawn.
    pub fn graph_rect_of(&self, id: NodeId) -> Option<Rect> {
        self.view.graph_rect_of(id)
    }

    /// Where the node editor is on screen.
    pub fn graph_view_rect(&self) -> Rect {
        self.view.rect()
    }

    /// A node's rectangle on screen as last drawn.
    pub fn node_screen_rect(&self, id: NodeId) -> Option<Rect> {
        self.view.node_screen_rect(id)
    }

    /// Exposes an unconnected input's literal as a parameter (see
    /// [`ops::expose_input`]).
    pub fn expose_input(&mut self, node: NodeId, port: &str) -> Result<String, String> {
        let done = self.session.expose_input(node, port);
        self.run(done)
    }

    pub fn copy_selection(&self) -> Option<String> {
        if self.view.selection.is_empty() {
            return None;
        }
        Some(ops::copy_nodes(self.graph(), &self.view.selection).to_ron())
    }

    pub fn paste_text(&mut self, text: &str) -> Result<Vec<NodeId>, String> {
        let clip = ops::parse_clipboard(text)?;
        let at = self.view.pointer().map(|p| (p.x, p.y));
        let done = self.session.paste(&clip, at);
        self.run(done)
    }

    pub fn delete_selection(&mut self) {
        let sel = std::mem::take(&mut self.view.selection);
        let c = self.session.delete_nodes(&sel);
        self.after(c);
    }

    pub fn duplicate(&mut self, nodes: &[NodeId]) {
        if nodes.is_empty() {
            return;
        }
        let clip = ops::copy_nodes(self.graph(), nodes);
        let done = self.session.paste(&clip, None);
        if let Err(e) = self.run(done) {
            self.set_status(e);
        }
    }

    /// Where a node is shown: its saved position, or the one the view gave
    /// a node the document places nowhere.
    pub(crate) fn node_pos(&self, id: NodeId) -> Option<Pos2> {
        self.view.node_pos(self.graph(), id)
    }

    /// The view a document opens with: the whole graph, at most at its
    /// native size (a graph too large to read whole opens in overview,
    /// its titles readable).
    pub fn opening_view(&mut self) {
        self.view
            .frame_nodes(self.session.graph(), self.lib, &[], MIN_SCALE, 1.0);
    }

    /// Makes the view show these nodes (all nodes when empty).
    pub fn frame_nodes(&mut self, nodes: &[NodeId]) {
        self.view
            .frame_nodes(self.session.graph(), self.lib, nodes, MIN_SCALE, MAX_SCALE);
    }

    /// Lays the graph out tidily (see [`ops::arrange`]), using the sizes the
    /// nodes were drawn at, as one undo step.
    pub fn arrange(&mut self) {
        let moves = self.view.arranged(self.session.graph(), self.lib);
        self.apply_group(moves);
        self.frame_nodes(&[]);
    }

    pub fn new_document(&mut self, doc: Doc) {
        self.session.replace(doc);
        self.reset_view();
    }

    /// A fresh widget state for a new document: no stale selection, framed
    /// on the new graph.
    fn reset_view(&mut self) {
        // the preview's clock from the new document's time, playing where
        // it rains
        self.live.clock_s = 0.0;
        self.live.playing = self.play && self.session.doc().has_rain();
        self.live.open_view(&self.session);
        self.view.reset(self.session.graph(), self.lib);
        self.send_preview_context();
        self.frames = 0;
    }

    pub fn open(&mut self, path: &Path) -> Result<(), String> {
        self.session.open(path)?;
        self.reset_view();
        Ok(())
    }

    /// Frames the selected nodes in a new comment box (one undo step).
    pub fn comment_selection(&mut self, text: &str) -> Option<u32> {
        if self.view.selection.is_empty() {
            self.set_status("select the nodes to comment");
            return None;
        }
        let id = self
            .graph()
            .comments
            .iter()
            .map(|c| c.id + 1)
            .max()
            .unwrap_or(1);
        let mut nodes = self.view.selection.clone();
        nodes.sort();
        let r = self.apply(Edit::SetComment {
            id,
            comment: Some(rainforge_graph::document::Comment {
                id,
                text: text.to_string(),
                nodes,
            }),
        });
        if let Err(e) = r {
            self.set_status(e);
            return None;
        }
        Some(id)
    }

    /// Puts a reroute dot on the wire into input `to`, halfway along it
    /// (one undo step).
    pub fn insert_reroute(&mut self, to: &rainforge_graph::PortRef) -> Result<NodeId, String> {
        let link = self
            .graph()
            .link_into(to)
            .cloned()
            .ok_or_else(|| format!("no wire into {to}"))?;
        let pos = |e: &Editor, n: NodeId| e.node_pos(n).unwrap_or(Pos2::ZERO);
        let (a, b) = (pos(self, link.from.node), pos(self, link.to.node));
        let id = self.graph().next_id();
        let at = a + (b - a) * 0.5 + Vec2::new(80.0, 0.0);
        let edits = vec![
            Edit::AddNode {
                node: rainforge_graph::Node::new(id, rainforge_graph::library::REROUTE),
                layout: Some(rainforge_graph::NodeLayout::at(at.x, at.y)),
            },
            Edit::Connect(rainforge_graph::Link::new(
                link.from.clone(),
                rainforge_graph::PortRef::new(id, "in"),
            )),
            Edit::Connect(rainforge_graph::Link::new(
                rainforge_graph::PortRef::new(id, "out"),
                link.to.clone(),
            )),
        ];
        let done = self.session.apply_all(edits);
        self.run(done).map(|()| id)
    }

    /// Moves a comment's nodes by `delta` (graph units).
    pub fn move_comment(&mut self, id: u32, delta: Vec2) {
        let graph = self.session.graph();
        let Some(c) = graph.comments.iter().find(|c| c.id == id) else {
            return;
        };
        let moves = self.view.comment_moves(graph, c, delta);
        self.apply_group(moves);
    }

    // ------------------------------------------------------------------
    // functions

    /// Asks for the file of a function made of the selection.
    pub fn ask_make_function(&mut self) {
        if self.view.selection.is_empty() {
            self.set_status("select the nodes to make a function of");
            return;
        }
        let mut k = 1;
        let default = loop {
            let p = format!("functions/function_{k}.ron");
            if !self.session.doc().base_dir().join(&p).exists() {
                break p;
            }
            k += 1;
        };
        self.panels.prompt = Some(Prompt::Path(PathAction::MakeFunction, default));
    }

    /// Makes a function of the selected nodes, saved at `rel` (relative to
    /// the document's folder), and puts one call of it in their place (one
    /// undo step; the file stays).
    pub fn make_function(&mut self, rel: &str) -> Result<NodeId, String> {
        let selection = self.view.selection.clone();
        let done = self.session.make_function(rel, &selection)?;
        let (call, full) = self.run(done)?;
        self.view.selection = vec![call];
        self.set_status(format!("made the function {}", full.display()));
        Ok(call)
    }

    /// Edits the function call node `id` calls: its file becomes the
    /// document until [`Editor::leave_function`]; the preview shows the
    /// graph it was entered from with the function as edited.
    pub fn enter_function(&mut self, id: NodeId) -> Result<(), String> {
        self.session.enter_function(id)?;
        self.reset_view();
        Ok(())
    }

    /// Goes back up `levels` documents (1: to the one the function was
    /// entered from), saving each function left that has changes; the
    /// graphs above read the functions again.
    pub fn leave_function(&mut self, levels: usize) -> Result<(), String> {
        let r = self.session.leave_function(levels);
        self.reset_view();
        r
    }

    pub fn open_builtin(&mut self, name: &str) -> Result<(), String> {
        let doc = Doc::builtin(name).ok_or_else(|| format!("no built-in preset {name:?}"))?;
        self.new_document(doc);
        Ok(())
    }

    pub fn save(&mut self) -> Result<(), String> {
        match self.session.doc().path.clone() {
            Some(p) => self.save_as(&p),
            None => {
                self.panels.prompt = Some(Prompt::Path(
                    PathAction::SaveAs,
                    default_save_name(self.session.doc()),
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
        self.reset_view();
        Ok(())
    }

    /// Asks to run `then`, first prompting when there are unsaved changes.
    pub fn guarded(&mut self, then: AfterPrompt) {
        if self.is_dirty() {
            self.panels.prompt = Some(Prompt::Unsaved(then));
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
        self.ui_scale(&ctx);
        self.poll_workers(&ctx);
        self.poll_files();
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
                    if !self.session.doc().is_field() {
                        ui.separator();
                        self.weather_panel(ui);
                    }
                });
            });
        egui::Panel::right("preview")
            .default_size(420.0)
            .resizable(true)
            .show(ui, |ui| self.live.ui(ui, &mut self.session));
        egui::Panel::bottom("bottom")
            .default_size(190.0)
            .resizable(true)
            .show(ui, |ui| self.bottom_panel(ui));
        egui::CentralPanel::default().show(ui, |ui| {
            let asked = self.view.show(ui, &self.session, &mut self.previews);
            self.take_asked(asked);
        });

        if let Some((kind, at)) = self.view.palette_window(&ctx, &self.session)
            && let Err(e) = self.add_node(kind, at)
        {
            self.set_status(e);
        }
        self.prompt_window(&ctx);
        self.frames += 1;
        if self.frames == 2 {
            // once the nodes were drawn (and measured) the graph is framed
            self.opening_view();
            ctx.request_repaint();
        }

        if !ctx.input(|i| i.pointer.any_down()) {
            let moves = self.view.moved_nodes(self.session.graph());
            if !moves.is_empty() {
                self.apply_group(moves);
            }
        }
        if self.last_autosave.elapsed() >= AUTOSAVE_EVERY {
            self.last_autosave = Instant::now();
            self.autosave();
        }
        let view = &self.view;
        self.previews.request(&self.session, |id| view.in_view(id));
        if self.session.compile_pending() || self.previews.busy() {
            ctx.request_repaint_after(Duration::from_millis(30));
        } else if self.live.playing {
            // the clock advances by the time between frames: the preview,
            // which frames arrive to wake the UI, gets the machine
            ctx.request_repaint_after(Duration::from_millis(100));
        }
        ctx.request_repaint_after(AUTOSAVE_EVERY);
    }

    /// Does what the graph view was asked this frame.
    fn take_asked(&mut self, asked: graph_view::Asked) {
        if let Some(levels) = asked.leave
            && let Err(e) = self.leave_function(levels)
        {
            self.set_status(e);
        }
        self.take_view_edits(asked.edits, asked.refusal);
        for r in asked.requests {
            self.take_request(r);
        }
    }

    fn take_request(&mut self, r: Request) {
        let problem = match r {
            Request::Insert {
                kind,
                at,
                link_from,
                link_to,
            } => {
                let done = self
                    .session
                    .insert_node(&kind, (at.x, at.y), link_from, link_to);
                self.run(done).err()
            }
            Request::Delete(id) => {
                let c = self.session.delete_nodes(&[id]);
                self.after(c);
                None
            }
            Request::Duplicate(id) => {
                self.duplicate(&[id]);
                None
            }
            Request::Expose(id, port) => self.expose_input(id, &port).err(),
            Request::Enter(id) => self.enter_function(id).err(),
            Request::SetTexture(binding) => {
                self.ask_texture(&binding);
                None
            }
            Request::TogglePreview(id) => {
                self.previews.toggle(id, self.session.graph());
                None
            }
            Request::Reroute(to) => self.insert_reroute(&to).err(),
            Request::Comment(id) => {
                if !self.view.selection.contains(&id) {
                    self.view.selection = vec![id];
                }
                self.comment_selection("comment");
                None
            }
            Request::MakeFunction(id) => {
                if !self.view.selection.contains(&id) {
                    self.view.selection = vec![id];
                }
                self.ask_make_function();
                None
            }
        };
        if let Some(e) = problem {
            self.set_status(e);
        }
    }

    /// Whether node `id` shows its preview.
    pub fn previewed(&self, id: NodeId) -> bool {
        self.previews.shows(id)
    }

    /// Turns one node's preview on or off.
    pub fn set_node_preview(&mut self, id: NodeId, on: bool) {
        self.previews.set(id, on);
    }

    /// Waits until the previews of the newest request arrived (for tests
    /// and tools).
    pub fn wait_for_previews(&mut self, ctx: &egui::Context, timeout: Duration) -> bool {
        self.previews.wait(ctx, timeout)
    }

    /// The pixels of a node's preview in the newest atlas.
    pub fn node_preview(&self, id: NodeId) -> Option<Vec<u8>> {
        self.previews.pixels(id)
    }

    fn poll_workers(&mut self, ctx: &egui::Context) {
        self.previews.poll(ctx);
        if self.session.poll() {
            self.compiled();
        }
        self.live.poll(ctx, self.session.good());
    }

    /// A hash of the last preview image's pixels (for tests).
    #[doc(hidden)]
    pub fn preview_frames_image_hash(&self) -> u64 {
        self.live.hash
    }

    /// Waits until more than `after` preview frames have arrived, the last
    /// of them showing everything sent to the preview so far (a frame in
    /// flight from before an edit does not count), for tests and tools.
    pub fn wait_for_preview(&mut self, ctx: &egui::Context, after: u64, timeout: Duration) -> bool {
        self.live.wait(ctx, after, timeout, self.session.good())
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
