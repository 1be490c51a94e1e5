//! The editing session, free of any UI: the document, one undo history for
//! graph and preset-level edits, the revision, analysis and diagnostics, the
//! compile requests and their results, saving, autosave and recovery, and
//! the stack of functions entered. Its state is read through accessors and
//! changed only by its commands (an edit, a group of edits, a graph command
//! such as inserting or pasting nodes, a new preset-level state): the
//! editor's view and panels hand it what they want changed, and a script or
//! a test drives it the same way without a window.

mod documents;
mod edits;

mod state;
pub use state::{FunctionContext, Scene};

use super::files::{Doc, Recent};
use super::worker::{CompileOutcome, Compiler};
use rainforge_codegen::{CompileError, CompiledShader};
use rainforge_graph::{Analysis, Graph, History, Library, NodeId, Value, ops};
use state::Step;
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::sync::Arc;
use std::time::Duration;

/// Called from the compiler's thread when a result is ready.
pub type Wake = Arc<dyn Fn() + Send + Sync>;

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

/// One document being edited, with its history, analysis and compile
/// state; the documents a function was entered from wait in `outer`.
pub struct Session {
    doc: Doc,
    /// The graph's edits; [`Session::undo`] interleaves them with the
    /// preset-level steps.
    history: History,
    undo_steps: Vec<Step>,
    redo_steps: Vec<Step>,
    /// Graph history steps already entered in `undo_steps`.
    known_graph_steps: usize,
    /// Inside a pointer press: whether a preset-level step was recorded.
    scene_group: Option<bool>,
    /// Bumped by every change of the graph or the preset.
    revision: u64,
    saved_text: String,
    scene_dirty: bool,
    dirty_cache: std::cell::Cell<Option<(u64, bool)>>,
    lib: &'static Library,
    analysis: Analysis,
    /// Messages by node: analysis and compile errors.
    node_errors: BTreeMap<NodeId, Vec<String>>,
    /// Messages not tied to a node.
    errors: Vec<String>,
    good: Option<Good>,
    /// The latest compile failure, if the newest revision failed.
    failed: Option<CompileError>,
    compiler: Compiler,
    last_compile_key: Option<String>,
    compiled_params: BTreeMap<String, Value>,
    state_dir: PathBuf,
    recent: Recent,
    autosaved_text: Option<String>,
    /// Why the functions the graph calls could not be read.
    function_error: Option<rainforge_graph::function::FunctionError>,
    /// Set while a function is edited: what compiles is the graph it was
    /// entered from, with the function as edited.
    context: Option<FunctionContext>,
    /// The sessions of the documents a function was entered from,
    /// outermost first (empty in those sessions themselves).
    outer: Vec<Session>,
    wake: Wake,
}

impl Session {
    /// A session on `doc`; `wake` is called from the compiler's thread when
    /// a result is ready. The first compilation is requested at once.
    pub fn new(doc: Doc, state_dir: PathBuf, wake: Wake) -> Session {
        let w = wake.clone();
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
            compiler: Compiler::spawn(Box::new(move || w())),
            last_compile_key: None,
            compiled_params: BTreeMap::new(),
            state_dir,
            recent,
            autosaved_text: None,
            function_error: None,
            context: None,
            outer: Vec::new(),
            wake,
        };
        s.changed();
        s
    }

    pub fn graph(&self) -> &Graph {
        self.doc.graph()
    }

    // ------------------------------------------------------------------
    // what the views read

    /// The document being edited.
    pub fn doc(&self) -> &Doc {
        &self.doc
    }

    pub fn lib(&self) -> &'static Library {
        self.lib
    }

    /// The graph's history (graph edits only; see [`Session::can_undo`]).
    pub fn history(&self) -> &History {
        &self.history
    }

    /// The analysis of the newest revision.
    pub fn analysis(&self) -> &Analysis {
        &self.analysis
    }

    /// Bumped by every change of the graph or the preset.
    pub fn revision(&self) -> u64 {
        self.revision
    }

    /// Messages by node: analysis and compile errors.
    pub fn node_errors(&self) -> &BTreeMap<NodeId, Vec<String>> {
        &self.node_errors
    }

    /// Messages not tied to a node.
    pub fn errors(&self) -> &[String] {
        &self.errors
    }

    /// The newest successful compilation.
    pub fn good(&self) -> Option<&Good> {
        self.good.as_ref()
    }

    /// The latest compile failure, if the newest revision failed.
    pub fn failed(&self) -> Option<&CompileError> {
        self.failed.as_ref()
    }

    /// Why the functions the graph calls could not be read.
    pub fn function_error(&self) -> Option<&rainforge_graph::function::FunctionError> {
        self.function_error.as_ref()
    }

    pub fn state_dir(&self) -> &Path {
        &self.state_dir
    }

    pub fn recent(&self) -> &Recent {
        &self.recent
    }

    /// Adds a message not tied to a node until the next change (a problem
    /// of what the preview runs beside the graph).
    pub fn report(&mut self, message: String) {
        self.errors.push(message);
    }

    /// How many functions deep the session is (0: the document opened).
    pub fn depth(&self) -> usize {
        self.outer.len()
    }

    /// The titles of the documents a function was entered from, outermost
    /// first.
    pub fn outer_titles(&self) -> Vec<String> {
        self.outer.iter().map(|s| s.doc.title()).collect()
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
    /// The document's text as last saved (or opened).
    pub fn saved_text(&self) -> &str {
        &self.saved_text
    }

    pub fn mark_saved(&mut self) {
        self.saved_text = self.doc.to_text();
        self.scene_dirty = false;
        self.dirty_cache.set(None);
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
}
