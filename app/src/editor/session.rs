//! The editing session, free of any UI: the document, one undo history for
//! graph and preset-level edits, the revision, analysis and diagnostics, the
//! compile requests and their results, saving, autosave and recovery. The
//! editor's panels read it and send it their edits; a script or a test can
//! drive it without a window.

use super::files::{Doc, Recent, Recovery};
use super::ops;
use super::worker::{CompileOutcome, Compiler, Wake};
use rainforge_codegen::{CompileError, CompiledShader};
use rainforge_graph::{Analysis, Edit, Graph, History, Library, NodeId, Value};
use rainforge_presets::Preset;
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::time::Duration;

/// The newest successful compilation.
pub struct Good {
    pub shader: CompiledShader,
    pub elapsed: Duration,
    pub revision: u64,
}

/// A wait for the compiler that ran out of time.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct TimedOut;

/// What a change of the document asks of the views and the preview.
#[derive(Debug, Clone, PartialEq)]
pub enum Change {
    /// The graph's structure changed: a compilation was requested.
    Structure,
    /// Only exposed parameter values changed: new uniforms, no compilation.
    Parameters(BTreeMap<String, Value>),
    /// Nothing the compiler or the preview's uniforms see (layout, a
    /// parameter's range or name of a value already sent).
    Layout,
    /// Preset-level state changed (weather, traffic, water, seed, textures,
    /// fields, effects): the preview's context is stale.
    Scene,
}

/// Everything of a preset but its graph: what the weather, traffic, water
/// and texture controls edit, and what one of their undo steps restores.
#[derive(Debug, Clone, PartialEq)]
pub struct Scene {
    pub weather: rainforge_presets::weather::Weather,
    pub seed: u64,
    pub textures: BTreeMap<String, String>,
    pub traffic: rainforge_presets::preset::Traffic,
    pub effects: Vec<rainforge_presets::effects::EffectRef>,
    pub fields: Vec<rainforge_presets::fields::FieldRef>,
    pub water: rainforge_presets::water::WaterSim,
    pub parameters: BTreeMap<String, Value>,
}

impl Scene {
    pub fn of(p: &Preset) -> Scene {
        Scene {
            weather: p.weather.clone(),
            seed: p.seed,
            textures: p.textures.clone(),
            traffic: p.traffic,
            effects: p.effects.clone(),
            fields: p.fields.clone(),
            water: p.water,
            parameters: p.parameters.clone(),
        }
    }

    fn put(self, p: &mut Preset) {
        p.weather = self.weather;
        p.seed = self.seed;
        p.textures = self.textures;
        p.traffic = self.traffic;
        p.effects = self.effects;
        p.fields = self.fields;
        p.water = self.water;
        p.parameters = self.parameters;
    }
}

/// One step of the session's history: a step of the graph's own history,
/// or the preset-level state before (for undo) or after (for redo) an edit.
enum Step {
    Graph,
    Scene(Box<Scene>),
}

/// Where a function being edited is used: the graph the editor entered it
/// from (with its functions), and the path of calls down to this one.
#[derive(Debug, Clone)]
pub struct FunctionContext {
    pub root: Graph,
    pub chain: Vec<String>,
}

impl FunctionContext {
    /// The root graph with the function at the end of the chain replaced by
    /// `function`.
    pub fn with(&self, function: &Graph) -> Graph {
        let mut root = self.root.clone();
        let mut at = &mut root;
        for key in &self.chain {
            match at.functions.get_mut(key) {
                Some(f) => at = f,
                None => return root,
            }
        }
        *at = function.clone();
        root
    }
}

pub struct Session {
    pub doc: Doc,
    /// The graph's edits; [`Session::undo`] interleaves them with the
    /// preset-level steps.
    pub history: History,
    undo_steps: Vec<Step>,
    redo_steps: Vec<Step>,
    /// Graph history steps already entered in `undo_steps`.
    known_graph_steps: usize,
    /// Inside a pointer press: whether a preset-level step was recorded.
    scene_group: Option<bool>,
    /// Bumped by every change of the graph or the preset.
    pub revision: u64,
    saved_text: String,
    scene_dirty: bool,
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
    last_compile_key: Option<String>,
    compiled_params: BTreeMap<String, Value>,
    pub state_dir: PathBuf,
    pub recent: Recent,
    autosaved_text: Option<String>,
    /// Why the functions the graph calls could not be read.
    pub function_error: Option<rainforge_graph::function::FunctionError>,
    /// Set while a function is edited: what compiles is the graph it was
    /// entered from, with the function as edited.
    pub context: Option<FunctionContext>,
}

impl Session {
    /// A session on `doc`; `wake` is called from the compiler's thread when
    /// a result is ready. The first compilation is requested at once.
    pub fn new(doc: Doc, state_dir: PathBuf, wake: Wake) -> Session {
        let lib = rainforge_graph::library();
        let analysis = rainforge_graph::analyze(doc.graph(), lib);
        let recent = Recent::load(&state_dir);
        let mut s = Session {
            saved_text: doc.to_text(),
            doc,
            history: History::new(),
            undo_steps: Vec::new(),
            redo_steps: Vec::new(),
            known_graph_steps: 0,
            scene_group: None,
            revision: 0,
            scene_dirty: false,
            dirty_cache: std::cell::Cell::new(None),
            lib,
            analysis,
            node_errors: BTreeMap::new(),
            errors: Vec::new(),
            good: None,
            failed: None,
            compiler: Compiler::spawn(wake),
            last_compile_key: None,
            compiled_params: BTreeMap::new(),
            state_dir,
            recent,
            autosaved_text: None,
            function_error: None,
            context: None,
        };
        s.changed();
        s
    }

    pub fn graph(&self) -> &Graph {
        self.doc.graph()
    }

    /// True when there are changes not saved to the document's file.
    pub fn is_dirty(&self) -> bool {
        if self.scene_dirty {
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
    pub fn mark_saved(&mut self) {
        self.saved_text = self.doc.to_text();
        self.scene_dirty = false;
        self.dirty_cache.set(None);
    }

    // ------------------------------------------------------------------
    // edits and the history

    /// Applies a graph edit through the history (one undo step).
    pub fn apply(&mut self, edit: Edit) -> Result<Change, String> {
        self.history
            .apply(&mut self.doc.preset.graph, edit)
            .map_err(|e| e.to_string())?;
        Ok(self.changed())
    }

    /// The preset-level state, to hand back to [`Session::scene_edited`]
    /// after a control changed it in place.
    pub fn scene(&self) -> Scene {
        Scene::of(&self.doc.preset)
    }

    /// Records a preset-level edit made in place since `before` was taken
    /// as one undo step (one per pointer press). Returns whether anything
    /// changed.
    pub fn scene_edited(&mut self, before: Scene) -> bool {
        if Scene::of(&self.doc.preset) == before {
            return false;
        }
        self.sync_steps();
        let record = match &mut self.scene_group {
            Some(recorded) => !std::mem::replace(recorded, true),
            None => true,
        };
        if record {
            self.undo_steps.push(Step::Scene(Box::new(before)));
            self.redo_steps.clear();
        }
        self.scene_dirty = true;
        self.revision += 1;
        true
    }

    /// Replaces the preset-level state as one undo step; the material is
    /// bound again (its textures may have changed).
    pub fn set_scene(&mut self, scene: Scene) -> Change {
        let before = self.scene();
        scene.put(&mut self.doc.preset);
        if self.scene_edited(before) {
            self.scene_changed()
        } else {
            Change::Layout
        }
    }

    /// Starts a group: the graph edits and the preset-level edits until
    /// [`Session::end_group`] undo as one step each.
    pub fn begin_group(&mut self) {
        self.history.begin_group();
        self.scene_group = Some(false);
    }

    pub fn end_group(&mut self) {
        self.history.end_group();
        self.scene_group = None;
    }

    /// Enters the graph history's new steps into the session's.
    fn sync_steps(&mut self) {
        let n = self.history.undo_len();
        if n > self.known_graph_steps {
            for _ in self.known_graph_steps..n {
                self.undo_steps.push(Step::Graph);
            }
            self.redo_steps.clear();
        } else {
            // steps undone on the graph's history directly
            let mut gone = self.known_graph_steps - n;
            while gone > 0 {
                match self
                    .undo_steps
                    .iter()
                    .rposition(|s| matches!(s, Step::Graph))
                {
                    Some(i) => {
                        self.undo_steps.remove(i);
                    }
                    None => break,
                }
                gone -= 1;
            }
        }
        self.known_graph_steps = n;
    }

    pub fn can_undo(&mut self) -> bool {
        self.sync_steps();
        !self.undo_steps.is_empty()
    }

    pub fn can_redo(&mut self) -> bool {
        self.sync_steps();
        !self.redo_steps.is_empty()
    }

    /// Undoes the newest step, graph or preset-level.
    pub fn undo(&mut self) -> Option<Change> {
        self.step(true)
    }

    /// Redoes the newest undone step.
    pub fn redo(&mut self) -> Option<Change> {
        self.step(false)
    }

    /// Takes a step off the undo (or redo) stack, reverts it and puts its
    /// opposite on the other stack.
    fn step(&mut self, back: bool) -> Option<Change> {
        if self.scene_group.is_some() {
            self.end_group();
        }
        self.sync_steps();
        let (from, to) = if back {
            (&mut self.undo_steps, &mut self.redo_steps)
        } else {
            (&mut self.redo_steps, &mut self.undo_steps)
        };
        match from.pop()? {
            Step::Graph => {
                to.push(Step::Graph);
                let g = &mut self.doc.preset.graph;
                if back {
                    self.history.undo(g);
                } else {
                    self.history.redo(g);
                }
                self.known_graph_steps = self.history.undo_len();
                Some(self.changed())
            }
            Step::Scene(other) => {
                to.push(Step::Scene(Box::new(Scene::of(&self.doc.preset))));
                other.put(&mut self.doc.preset);
                Some(self.scene_changed())
            }
        }
    }

    fn scene_changed(&mut self) -> Change {
        self.scene_dirty = true;
        self.revision += 1;
        // textures and fields are bound with the material: rebuild it
        self.last_compile_key = None;
        self.changed();
        Change::Scene
    }

    /// After any change of the graph: a new revision, analysis, and a
    /// compile request or new parameter values.
    pub fn changed(&mut self) -> Change {
        self.revision += 1;
        self.load_functions();
        self.analysis = rainforge_graph::analyze(self.graph(), self.lib);
        // inside a function, the graph it was entered from
        let outer = self.context.as_ref().map(|c| c.with(self.graph()));
        let key = ops::structure_key(outer.as_ref().unwrap_or(self.graph()));
        let change = if self.last_compile_key.as_ref() == Some(&key) {
            let values = self.parameter_values();
            if values != self.compiled_params {
                self.compiled_params = values.clone();
                Change::Parameters(values)
            } else {
                Change::Layout
            }
        } else {
            self.last_compile_key = Some(key);
            let target = outer.unwrap_or_else(|| self.graph().clone());
            self.compiler.request(self.revision, target);
            Change::Structure
        };
        self.collect_errors();
        change
    }

    /// Reads functions that calls name and that are not read yet (a new
    /// call, a changed path).
    fn load_functions(&mut self) {
        let g = self.graph();
        let missing = g.nodes.iter().any(|n| {
            rainforge_graph::function::path_of(n).is_some_and(|p| !g.functions.contains_key(p))
        });
        if missing || (self.function_error.is_some() && rainforge_graph::function::has_calls(g)) {
            self.function_error = self.doc.load_functions().err();
        } else if !rainforge_graph::function::has_calls(g) {
            self.function_error = None;
        }
    }

    /// Reads every function the graph calls again (one was edited).
    pub fn reload_functions(&mut self) -> Change {
        self.doc.preset.graph.functions.clear();
        self.changed()
    }

    /// The exposed parameters' values the graph holds.
    pub fn parameter_values(&self) -> BTreeMap<String, Value> {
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
        if let Some(e) = &self.function_error {
            by_node.entry(e.node()).or_default().push(e.to_string());
        }
        self.node_errors = by_node;
        self.errors = loose;
    }

    // ------------------------------------------------------------------
    // compilation

    /// True while a compilation of the newest revision is outstanding.
    pub fn compile_pending(&self) -> bool {
        self.compiler.requested.is_some()
    }

    /// Takes a finished compilation of the newest revision, if one arrived;
    /// true when it compiled (the new result is in `good`).
    pub fn poll(&mut self) -> bool {
        match self.compiler.poll() {
            Some(o) => self.take_outcome(o),
            None => false,
        }
    }

    /// Waits until the newest revision is compiled; true when it compiled
    /// (the new result is in `good`), false when it failed or none was
    /// outstanding.
    pub fn wait(&mut self, timeout: Duration) -> Result<bool, TimedOut> {
        if self.compiler.requested.is_none() {
            return Ok(false);
        }
        match self.compiler.wait(timeout) {
            Some(o) => Ok(self.take_outcome(o)),
            None => Err(TimedOut),
        }
    }

    fn take_outcome(&mut self, o: CompileOutcome) -> bool {
        if Some(o.revision) != self.compiler.requested {
            return false;
        }
        self.compiler.requested = None;
        let ok = match o.result {
            Ok(shader) => {
                self.failed = None;
                self.compiled_params = self.parameter_values();
                self.good = Some(Good {
                    shader,
                    elapsed: o.elapsed,
                    revision: o.revision,
                });
                true
            }
            Err(e) => {
                self.failed = Some(e);
                false
            }
        };
        self.collect_errors();
        ok
    }

    /// The parameter values the newest compilation was made with.
    pub fn compiled_parameters(&self) -> &BTreeMap<String, Value> {
        &self.compiled_params
    }

    // ------------------------------------------------------------------
    // files

    /// Replaces the document; the history starts empty.
    pub fn replace(&mut self, doc: Doc) {
        self.doc = doc;
        self.history = History::new();
        self.undo_steps.clear();
        self.redo_steps.clear();
        self.known_graph_steps = 0;
        self.scene_group = None;
        self.mark_saved();
        self.good = None;
        self.failed = None;
        self.last_compile_key = None;
        self.autosaved_text = None;
        self.changed();
    }

    pub fn open(&mut self, path: &Path) -> Result<(), String> {
        let doc = Doc::open(path)?;
        self.recent.add(&self.state_dir, path);
        self.replace(doc);
        Recovery::clear(&self.state_dir);
        Ok(())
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
        Ok(())
    }

    /// Exports the document as a bundle (its fields baked).
    pub fn export_bundle(&self, out: &Path) -> Result<(), String> {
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
            .map(|_| ())
            .map_err(|e| e.to_string())
    }

    /// Writes the recovery file when there is unsaved work that changed
    /// since the last write. Returns whether it wrote.
    pub fn autosave(&mut self) -> Result<bool, String> {
        if !self.is_dirty() {
            return Ok(false);
        }
        let text = self.doc.to_text();
        if self.autosaved_text.as_ref() == Some(&text) {
            return Ok(false);
        }
        Recovery::of(&self.doc).write(&self.state_dir)?;
        self.autosaved_text = Some(text);
        Ok(true)
    }

    /// Restores the work of a recovery file (as unsaved work).
    pub fn recover(&mut self, r: &Recovery) -> Result<(), String> {
        let doc = r.document()?;
        let saved = match &doc.path {
            Some(p) => std::fs::read_to_string(p).unwrap_or_default(),
            None => String::new(),
        };
        self.replace(doc);
        self.saved_text = saved;
        self.dirty_cache.set(None);
        Ok(())
    }

    /// Forgets the recovery file (the work is saved or given up).
    pub fn clear_recovery(&self) {
        Recovery::clear(&self.state_dir);
    }
}
