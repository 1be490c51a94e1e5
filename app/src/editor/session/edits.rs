//! The session's commands and its one undo history: graph edits, graph
//! commands and preset-level states, interleaved.

use super::state::{Scene, Step};
use super::{Change, Session};
use crate::editor::files::Doc;
use rainforge_graph::{Edit, Graph, History, NodeId, PortRef, ops};
use std::path::{Path, PathBuf};

impl Session {
    // ------------------------------------------------------------------
    // edits and the history

    /// Applies a graph edit through the history (one undo step).
    pub fn apply(&mut self, edit: Edit) -> Result<Change, String> {
        self.history
            .apply(&mut self.doc.preset.graph, edit)
            .map_err(|e| e.to_string())?;
        Ok(self.changed())
    }

    /// Applies edits as one undo step: those that apply; the first refusal
    /// is returned beside the change.
    pub fn apply_group(&mut self, edits: Vec<Edit>) -> (Change, Option<String>) {
        self.command(|g, h| {
            h.begin_group();
            let mut refused = None;
            for e in edits {
                if let Err(e) = h.apply(g, e) {
                    refused.get_or_insert(e.to_string());
                }
            }
            h.end_group();
            refused
        })
    }

    /// Applies edits as one undo step, stopping at the first refusal.
    pub fn apply_all(&mut self, edits: Vec<Edit>) -> (Change, Result<(), String>) {
        self.command(|g, h| {
            h.begin_group();
            let r = edits
                .into_iter()
                .try_for_each(|e| h.apply(g, e).map_err(|e| e.to_string()));
            h.end_group();
            r
        })
    }

    /// Runs a graph command (a function of the graph crate's `ops` that
    /// applies its edits through the history as one undo step).
    fn command<T>(&mut self, run: impl FnOnce(&mut Graph, &mut History) -> T) -> (Change, T) {
        let r = run(&mut self.doc.preset.graph, &mut self.history);
        (self.changed(), r)
    }

    /// Adds a node of `kind` at a graph position, linked to a wire's other
    /// end when given (see [`ops::insert_node`]).
    pub fn insert_node(
        &mut self,
        kind: &str,
        at: (f32, f32),
        link_from: Option<PortRef>,
        link_to: Option<PortRef>,
    ) -> (Change, Result<NodeId, String>) {
        let lib = self.lib;
        self.command(|g, h| ops::insert_node(g, h, lib, kind, at, link_from, link_to))
    }

    /// Pastes copied nodes, at a graph position or beside the originals.
    pub fn paste(
        &mut self,
        clip: &Graph,
        at: Option<(f32, f32)>,
    ) -> (Change, Result<Vec<NodeId>, String>) {
        self.command(|g, h| ops::paste(g, h, clip, at))
    }

    /// Removes nodes and their links.
    pub fn delete_nodes(&mut self, nodes: &[NodeId]) -> Change {
        self.command(|g, h| ops::delete_nodes(g, h, nodes)).0
    }

    /// Exposes an unconnected input's literal as a parameter (see
    /// [`ops::expose_input`]).
    pub fn expose_input(&mut self, node: NodeId, port: &str) -> (Change, Result<String, String>) {
        let lib = self.lib;
        self.command(|g, h| ops::expose_input(g, h, lib, node, port))
    }

    /// Renames an exposed parameter and the nodes that read it.
    pub fn rename_parameter(&mut self, old: &str, new: &str) -> (Change, Result<(), String>) {
        self.command(|g, h| ops::rename_parameter(g, h, old, new))
    }

    /// Makes a function of `nodes`, written to `rel` (relative to the
    /// document's folder; it must not exist), and puts one call of it in
    /// their place: one undo step (the file stays). Returns the call node
    /// and the file written.
    pub fn make_function(&mut self, rel: &str, nodes: &[NodeId]) -> Result<MadeFunction, String> {
        let rel = rel.trim();
        if !rel.ends_with(".ron") {
            return Err(format!("{rel}: a function is saved as a .ron file"));
        }
        let full = self.doc.base_dir().join(rel);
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
        let made =
            rainforge_graph::function::make_function(self.graph(), self.lib, nodes, rel, &name)?;
        crate::write_atomic(&full, made.function.to_ron().as_bytes())
            .map_err(|e| format!("{}: cannot write: {e}", full.display()))?;
        self.doc
            .preset
            .graph
            .functions
            .insert(rel.to_string(), made.function);
        let (change, r) = self.apply_all(made.edits);
        Ok((change, r.map(|()| (made.call, full))))
    }

    /// Advances the rain clock by `seconds` (the preview's play button): not
    /// an undo step.
    pub fn advance_clock(&mut self, seconds: f32) {
        self.doc.preset.weather.time += seconds;
    }
    /// The preset-level state, for a control to change and hand back to
    /// [`Session::set_conditions`] or [`Session::set_scene`].
    pub fn scene(&self) -> Scene {
        Scene::of(&self.doc.preset)
    }

    /// Sets the conditions the preview runs under (the weather, traffic and
    /// water controls' state, read every frame) as one undo step (one per
    /// pointer press); the material is not bound again. Returns whether
    /// anything changed.
    pub fn set_conditions(&mut self, scene: Scene) -> bool {
        let before = self.scene();
        if scene == before {
            return false;
        }
        scene.put(&mut self.doc.preset);
        self.recorded(before);
        true
    }

    /// Records a preset-level change from `before` as one undo step (one per
    /// pointer press).
    fn recorded(&mut self, before: Scene) {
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
    }

    /// Replaces the preset-level state as one undo step; the material is
    /// bound again (its textures may have changed).
    pub fn set_scene(&mut self, scene: Scene) -> Change {
        if self.set_conditions(scene) {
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
            // steps a failed graph command took back (see `ops::paste`)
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
                self.graph_step(back);
                Some(self.changed())
            }
            Step::Scene(other) => {
                to.push(Step::Scene(Box::new(Scene::of(&self.doc.preset))));
                other.put(&mut self.doc.preset);
                Some(self.scene_changed())
            }
            Step::Reload(other) => {
                to.push(Step::Reload(Box::new(Scene::of(&self.doc.preset))));
                self.graph_step(back);
                other.put(&mut self.doc.preset);
                Some(self.scene_changed())
            }
        }
    }

    /// Undoes (or redoes) the newest step of the graph's own history.
    fn graph_step(&mut self, back: bool) {
        let g = &mut self.doc.preset.graph;
        if back {
            self.history.undo(g);
        } else {
            self.history.redo(g);
        }
        self.known_graph_steps = self.history.undo_len();
    }

    /// Reads again what the document reads besides its own file (the
    /// functions it calls, its textures, pictures and fields): a file of
    /// theirs changed on disk. No undo step: the document is the same.
    pub fn reload_resources(&mut self) -> Change {
        self.doc.preset.graph.functions.clear();
        self.revision += 1;
        self.last_compile_key = None;
        self.changed();
        Change::Scene
    }

    /// Takes the version of the document's file that another program wrote
    /// as one undo step: the graph edited into the file's (its nodes, links,
    /// parameters and comments) and the preset-level state set to the
    /// file's. The document is then as saved.
    pub fn take_file_version(&mut self, file: Doc) -> Change {
        let before = self.scene();
        let cur = self.graph().clone();
        let new = &file.preset.graph;
        let same_graph = cur.nodes == new.nodes
            && cur.links == new.links
            && cur.parameters == new.parameters
            && cur.comments == new.comments
            && cur.layout == new.layout;
        self.sync_steps();
        let graph_steps = self.undo_steps.len();
        let mut change = Change::Layout;
        if !same_graph {
            let mut edits = Vec::new();
            for c in &cur.comments {
                edits.push(Edit::SetComment {
                    id: c.id,
                    comment: None,
                });
            }
            edits.extend(cur.nodes.iter().map(|n| Edit::RemoveNode(n.id)));
            edits.extend(
                cur.parameters
                    .iter()
                    .map(|p| Edit::RemoveParameter(p.name.clone())),
            );
            edits.extend(new.parameters.iter().cloned().map(Edit::AddParameter));
            edits.extend(new.nodes.iter().map(|n| Edit::AddNode {
                node: n.clone(),
                layout: new.layout.get(&n.id).cloned(),
            }));
            edits.extend(new.links.iter().cloned().map(Edit::Connect));
            edits.extend(new.comments.iter().map(|c| Edit::SetComment {
                id: c.id,
                comment: Some(c.clone()),
            }));
            change = self.apply_group(edits).0;
            self.sync_steps();
        }
        let after = Scene::of(&file.preset);
        if after != before {
            after.put(&mut self.doc.preset);
            // one step: the graph's (if it changed) with the scene before
            let graph_step = self.undo_steps.len() > graph_steps;
            if graph_step {
                self.undo_steps.pop();
                self.undo_steps.push(Step::Reload(Box::new(before)));
            } else {
                self.undo_steps.push(Step::Scene(Box::new(before)));
            }
            self.redo_steps.clear();
            change = self.scene_changed();
        }
        self.doc.preset.name = file.preset.name.clone();
        self.doc.preset.description = file.preset.description.clone();
        self.mark_saved();
        change
    }

    fn scene_changed(&mut self) -> Change {
        self.scene_dirty = true;
        self.revision += 1;
        // textures and fields are bound with the material: rebuild it
        self.last_compile_key = None;
        self.changed();
        Change::Scene
    }
}

/// What making a function changed, and the call node and the file written
/// (or why the edit could not be made after the file was).
pub type MadeFunction = (Change, Result<(NodeId, PathBuf), String>);
