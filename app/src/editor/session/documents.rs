//! The session's documents: functions entered and left, opening, saving,
//! exporting, autosave and recovery.

use super::Session;
use super::state::FunctionContext;
use crate::editor::files::{Doc, Recovery};
use rainforge_graph::{History, NodeId};
use std::path::Path;

impl Session {
    // ------------------------------------------------------------------
    // functions entered

    /// Edits the function call node `id` calls: its file becomes the
    /// document until [`Session::leave_function`]; what compiles is the
    /// graph it was entered from with the function as edited, under that
    /// graph's weather, fields, textures and water.
    pub fn enter_function(&mut self, id: NodeId) -> Result<(), String> {
        let node = self.graph().node(id).ok_or("no such node")?;
        let rel = rainforge_graph::function::path_of(node)
            .ok_or("the call names no function file")?
            .to_string();
        if !self.graph().functions.contains_key(&rel) {
            return Err(match &self.function_error {
                Some(e) => e.to_string(),
                None => format!("{rel} is not loaded"),
            });
        }
        let path = self.doc.base_dir().join(&rel);
        let mut doc = Doc::open(&path)?;
        let scene = self.scene();
        let context = match &self.context {
            Some(c) => FunctionContext {
                root: c.root.clone(),
                chain: c.chain.iter().cloned().chain([rel]).collect(),
            },
            None => FunctionContext {
                root: self.graph().clone(),
                chain: vec![rel],
            },
        };
        doc.preset.weather = scene.weather;
        doc.preset.fields = scene.fields;
        doc.preset.textures = scene.textures;
        doc.preset.water = scene.water;
        doc.preset.seed = scene.seed;
        let mut inner = Session::new(doc, self.state_dir.clone(), self.wake.clone());
        inner.context = Some(context);
        inner.mark_saved();
        inner.changed();
        let mut outer = std::mem::replace(self, inner);
        self.outer = std::mem::take(&mut outer.outer);
        self.outer.push(outer);
        Ok(())
    }

    /// Goes back up `levels` documents (1: to the one the function was
    /// entered from), saving each function left that has changes; the
    /// graphs above read the functions again.
    pub fn leave_function(&mut self, levels: usize) -> Result<(), String> {
        for _ in 0..levels {
            if self.outer.is_empty() {
                break;
            }
            if self.is_dirty() {
                let path = self.doc.path.clone().ok_or("the function has no file")?;
                self.save_as(&path)?;
            }
            let mut rest = std::mem::take(&mut self.outer);
            let mut up = rest.pop().expect("checked");
            up.outer = rest;
            *self = up;
            self.reload_functions();
        }
        Ok(())
    }

    // ------------------------------------------------------------------
    // files

    /// Replaces the document; the history starts empty, and no function is
    /// entered.
    pub fn replace(&mut self, doc: Doc) {
        self.outer.clear();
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
