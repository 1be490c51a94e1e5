//! The graph view: egui-snarl's widget over the session's graph, the
//! comment boxes' titles, the breadcrumb of functions entered and the node
//! palette. It reads the session and gives back what the user asked for
//! (edits, one undo step each, and requests such as "insert a node here"),
//! which the editor hands to the session; then [`GraphView::sync`] brings
//! the widget in line with the graph.

use super::previews::NodePreviews;
use super::session::Session;
use super::viewer::{self, Request, Viewer};
use egui::emath::TSTransform;
use egui::{Color32, Key, Pos2, Rect, Vec2};
use egui_snarl::{InPinId, NodeId as SnarlId, OutPinId, Snarl};
use rainforge_graph::{Edit, Graph, Library, NodeId, ops};
use std::collections::BTreeMap;

pub const MIN_SCALE: f32 = 0.05;
pub const MAX_SCALE: f32 = 2.0;

/// How far beyond the view a wire's curve may reach (graph units).
const WIRE_MARGIN: f32 = 200.0;

/// What the sizes of the parts of nodes depend on besides the graph's
/// revision: the previews shown (all, the chosen ones) and the nodes' errors
/// (a title with errors is longer), by a hash of them.
type PartsKey = (u64, bool, std::collections::BTreeSet<NodeId>, u64);

/// What the user asked of the graph view in one frame.
#[derive(Debug, Default)]
pub struct Asked {
    /// Edits, one undo step each, in order.
    pub edits: Vec<Vec<Edit>>,
    /// Why a link was refused.
    pub refusal: Option<String>,
    pub requests: Vec<Request>,
    /// Go back up this many functions (the breadcrumb).
    pub leave: Option<usize>,
}

/// The graph widget's state.
pub struct GraphView {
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
    /// Graph-space position of the pointer over the view.
    pointer_graph_pos: Option<Pos2>,
    pub selection: Vec<NodeId>,
    /// The selection the graph view showed last frame.
    view_selection: Vec<NodeId>,
    /// The search palette (Tab): where, and its query.
    pub palette: Option<(Pos2, String)>,
    menu_query: String,
    /// A comment whose title is being edited, and its text so far.
    comment_edit: Option<(u32, String)>,
    /// Where the parts of nodes were last drawn (nodes outside the view
    /// take that room only), and what they were measured under.
    parts: viewer::PartSizes,
    parts_key: Option<PartsKey>,
    /// Nodes outside the view drawn as room only in the last frame.
    pub culled: usize,
    /// Nodes drawn in overview in the last frame (zoomed out so far that
    /// their text would be unreadable).
    pub overviewed: usize,
    /// The smallest text the last frame drew in the graph, in points.
    pub smallest_text: Option<f32>,
}

impl Default for GraphView {
    fn default() -> Self {
        GraphView {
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
            comment_edit: None,
            parts: Default::default(),
            parts_key: None,
            culled: 0,
            overviewed: 0,
            smallest_text: None,
        }
    }
}

impl GraphView {
    /// A fresh widget state for a new document: no stale selection.
    pub fn reset(&mut self, graph: &Graph, lib: &Library) {
        self.snarl = Snarl::new();
        self.to_snarl.clear();
        self.auto_pos.clear();
        self.snarl_gen += 1;
        self.rects.clear();
        self.selection.clear();
        self.view_selection.clear();
        self.sync(graph, lib);
    }

    /// Brings the snarl view in line with the graph: nodes, positions and
    /// wires. Snarl ids of surviving nodes stay the same.
    pub fn sync(&mut self, graph: &Graph, lib: &Library) {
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
            .filter_map(|n| Some((n.id, lib.def_of(graph, n)?)))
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

    /// The node moves made by dragging in the view since the graph was
    /// last synced.
    pub fn moved_nodes(&self, graph: &Graph) -> Vec<Edit> {
        let mut moves = Vec::new();
        for (id, s) in &self.to_snarl {
            let Some(info) = self.snarl.get_node_info(*s) else {
                continue;
            };
            let cur = graph.layout.get(id).map(|l| (l.x, l.y));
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
        moves
    }

    /// Where a node is shown: its saved position, or the one the view gave
    /// a node the document places nowhere.
    pub fn node_pos(&self, graph: &Graph, id: NodeId) -> Option<Pos2> {
        graph
            .layout
            .get(&id)
            .map(|l| Pos2::new(l.x, l.y))
            .or_else(|| self.auto_pos.get(&id).copied())
    }

    /// A node's rectangle in graph space as last drawn.
    pub fn graph_rect_of(&self, id: NodeId) -> Option<Rect> {
        self.rects.get(&id).copied()
    }

    /// Where the node editor is on screen.
    pub fn rect(&self) -> Rect {
        self.graph_rect
    }

    /// A node's rectangle on screen as last drawn.
    pub fn node_screen_rect(&self, id: NodeId) -> Option<Rect> {
        self.rects.get(&id).map(|r| self.transform * *r)
    }

    /// The pointer's graph-space position while it is over the view.
    pub fn pointer(&self) -> Option<Pos2> {
        self.pointer_graph_pos
    }

    /// Whether a node's last drawn rectangle meets the view (true before it
    /// is drawn).
    pub fn in_view(&self, id: NodeId) -> bool {
        let view = self.transform.inverse() * self.graph_rect;
        self.rects.get(&id).is_none_or(|r| r.intersects(view))
    }

    /// Makes the view show these nodes (all nodes when empty), never
    /// zooming out below `min_scale`: when the nodes do not fit, the
    /// right-hand side (the output) is shown.
    pub fn frame_nodes(
        &mut self,
        graph: &Graph,
        lib: &Library,
        nodes: &[NodeId],
        min_scale: f32,
        max_scale: f32,
    ) {
        let ids: Vec<NodeId> = if nodes.is_empty() {
            graph.nodes.iter().map(|n| n.id).collect()
        } else {
            nodes.to_vec()
        };
        let mut bb = Rect::NOTHING;
        for id in &ids {
            let r = self.rects.get(id).copied().or_else(|| {
                let (w, h) = ops::estimated_size(graph, lib, *id);
                let at = self.node_pos(graph, *id)?;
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

    /// Makes the view show graph point `at` in its middle at zoom `scale`.
    pub fn look_at(&mut self, at: Pos2, scale: f32) {
        let scale = scale.clamp(MIN_SCALE, MAX_SCALE);
        let translation = self.graph_rect.center().to_vec2() - at.to_vec2() * scale;
        self.set_transform = Some(TSTransform::new(translation, scale));
    }

    /// The moves that lay the graph out tidily (see [`ops::arrange`]),
    /// using the sizes the nodes were drawn at.
    pub fn arranged(&self, graph: &Graph, lib: &Library) -> Vec<Edit> {
        let scale_free = |r: &Rect| (r.width(), r.height());
        let sizes: BTreeMap<NodeId, (f32, f32)> = graph
            .nodes
            .iter()
            .map(|n| {
                let s = self
                    .rects
                    .get(&n.id)
                    .map(scale_free)
                    .unwrap_or_else(|| ops::estimated_size(graph, lib, n.id));
                (n.id, s)
            })
            .collect();
        ops::arrange(graph, |id| sizes.get(&id).copied().unwrap_or((160.0, 60.0)))
            .into_iter()
            .map(|(id, (x, y))| Edit::Move { node: id, x, y })
            .collect()
    }

    /// Drops a wire from output pin `out` of one node onto input pin
    /// `input` of another, as the mouse does: the viewer's `connect` hook
    /// decides what to ask for.
    pub fn drop_wire(
        &mut self,
        session: &Session,
        from: (NodeId, usize),
        to: (NodeId, usize),
    ) -> Option<Asked> {
        use egui_snarl::ui::SnarlViewer;
        let (Some(fs), Some(ts)) = (
            self.to_snarl.get(&from.0).copied(),
            self.to_snarl.get(&to.0).copied(),
        ) else {
            return None;
        };
        let out_pin = self.snarl.out_pin(OutPinId {
            node: fs,
            output: from.1,
        });
        let in_pin = self.snarl.in_pin(InPinId {
            node: ts,
            input: to.1,
        });
        let mut viewer = Viewer::new(session, self.transform, &mut self.menu_query);
        viewer.connect(&out_pin, &in_pin, &mut self.snarl);
        Some(Asked {
            edits: viewer.edits,
            refusal: viewer.refusal,
            ..Asked::default()
        })
    }

    /// Draws the view for one frame.
    pub fn show(
        &mut self,
        ui: &mut egui::Ui,
        session: &Session,
        previews: &mut NodePreviews,
    ) -> Asked {
        let mut asked = Asked::default();
        if session.depth() > 0 {
            asked.leave = breadcrumb(ui, session);
        }
        self.graph_rect = ui.max_rect();
        let hover = ui.input(|i| i.pointer.hover_pos());
        self.cull_wires();
        // the rooms of the parts of nodes hold while nothing that sizes a
        // node changed
        let errors = {
            use std::hash::{Hash, Hasher};
            let mut h = std::collections::hash_map::DefaultHasher::new();
            session.node_errors().hash(&mut h);
            h.finish()
        };
        let parts_key = (
            session.revision(),
            previews.all,
            previews.on.clone(),
            errors,
        );
        if self.parts_key.as_ref() != Some(&parts_key) {
            self.parts.clear();
            self.parts_key = Some(parts_key);
        }
        let mut viewer = Viewer::new(session, self.transform, &mut self.menu_query);
        viewer.set_transform = self.set_transform.take();
        viewer.parts = std::mem::take(&mut self.parts);
        viewer.previews = Some(previews.view(session.revision()));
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
        viewer.last_rects = std::mem::take(&mut self.rects);
        widget.show(&mut self.snarl, &mut viewer, ui);
        ui.ctx().input_mut(|i| i.modifiers = saved_modifiers);
        let Viewer {
            edits,
            refusal,
            requests,
            transform,
            rects,
            previews_drawn,
            parts,
            culled,
            overviewed,
            smallest_text,
            ..
        } = viewer;
        self.parts = parts;
        self.culled = culled;
        self.overviewed = overviewed;
        self.smallest_text = smallest_text;
        previews.drawn = previews_drawn;
        self.transform = transform;
        self.rects = rects;
        asked.edits = edits;
        asked.refusal = refusal;
        asked.requests = requests;
        asked.edits.extend(self.comment_titles(ui, session.graph()));
        self.pointer_graph_pos = hover
            .filter(|p| self.graph_rect.contains(*p))
            .map(|p| self.transform.inverse() * p);
        // the view's selection, when it changed there (a selection the
        // editor set stays until then)
        let in_view: Vec<NodeId> = egui_snarl::ui::get_selected_nodes(
            egui::Id::new(("rainforge-graph", self.snarl_gen)),
            ui.ctx(),
        )
        .into_iter()
        .filter_map(|s| self.snarl.get_node(s).copied())
        .collect();
        if in_view != self.view_selection {
            self.selection = in_view.clone();
            self.view_selection = in_view;
        }
        if session.graph().nodes.is_empty() {
            ui.centered_and_justified(|ui| {
                ui.weak("Empty graph: press Tab or right-click to add nodes.");
            });
        }
        asked
    }

    /// Each comment's title over its box: drag it to move the framed
    /// nodes, double-click to rename, right-click to remove. Returns the
    /// edits asked for.
    fn comment_titles(&mut self, ui: &mut egui::Ui, graph: &Graph) -> Vec<Vec<Edit>> {
        let mut asked = Vec::new();
        let scale = self.transform.scaling;
        for c in &graph.comments {
            let Some(r) = viewer::comment_rect(c, &self.rects) else {
                continue;
            };
            let at = self.transform * r.min;
            if !self.graph_rect.contains(at) {
                continue;
            }
            let mut drag = Vec2::ZERO;
            let mut rename = None;
            let mut remove = false;
            let mut edit = self.comment_edit.take();
            egui::Area::new(egui::Id::new(("comment", self.snarl_gen, c.id)))
                .fixed_pos(at + Vec2::new(6.0, 4.0))
                .order(egui::Order::Foreground)
                .show(ui.ctx(), |ui| {
                    ui.set_max_width((r.width() * scale - 12.0).max(60.0));
                    match &mut edit {
                        Some((id, text)) if *id == c.id => {
                            let t = ui.text_edit_singleline(text);
                            if t.lost_focus() {
                                rename = Some(text.clone());
                            } else {
                                t.request_focus();
                            }
                        }
                        _ => {
                            let l = ui.add(
                                egui::Label::new(
                                    egui::RichText::new(format!("▤ {}", c.text))
                                        .strong()
                                        .color(Color32::from_rgb(190, 210, 240)),
                                )
                                .selectable(false)
                                .sense(egui::Sense::click_and_drag()),
                            );
                            if l.dragged() {
                                drag = l.drag_delta() / scale.max(1e-3);
                            }
                            if l.double_clicked() {
                                edit = Some((c.id, c.text.clone()));
                            }
                            l.on_hover_text(
                                "drag to move the framed nodes, double-click to rename",
                            )
                            .context_menu(|ui| {
                                if ui.button("Rename").clicked() {
                                    edit = Some((c.id, c.text.clone()));
                                    ui.close();
                                }
                                if ui.button("Remove comment").clicked() {
                                    remove = true;
                                    ui.close();
                                }
                            });
                        }
                    }
                });
            self.comment_edit = if rename.is_some() { None } else { edit };
            if drag != Vec2::ZERO {
                asked.push(self.comment_moves(graph, c, drag));
            }
            if let Some(text) = rename {
                let mut c2 = c.clone();
                c2.text = text;
                asked.push(vec![Edit::SetComment {
                    id: c.id,
                    comment: Some(c2),
                }]);
            }
            if remove {
                asked.push(vec![Edit::SetComment {
                    id: c.id,
                    comment: None,
                }]);
            }
        }
        asked
    }

    /// The moves of a comment's nodes by `delta` (graph units).
    pub fn comment_moves(
        &self,
        graph: &Graph,
        c: &rainforge_graph::document::Comment,
        delta: Vec2,
    ) -> Vec<Edit> {
        c.nodes
            .iter()
            .filter_map(|n| {
                let at = self.node_pos(graph, *n)?;
                Some(Edit::Move {
                    node: *n,
                    x: at.x + delta.x,
                    y: at.y + delta.y,
                })
            })
            .collect()
    }

    /// The search palette (Tab). Returns the kind picked and where (graph
    /// space).
    pub fn palette_window(
        &mut self,
        ctx: &egui::Context,
        session: &Session,
    ) -> Option<(&'static str, Pos2)> {
        let (at, mut query) = self.palette.take()?;
        let mut open = true;
        let mut pick = None;
        let lib = session.lib();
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
                        let kind = session.graph().kind;
                        let found: Vec<_> = lib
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
            return Some((kind, self.transform.inverse() * at));
        }
        if open && !ctx.input(|i| i.key_pressed(Key::Escape)) {
            self.palette = Some((at, query));
        }
        None
    }
}

/// Inside a function: the documents it was entered from, each a button
/// back to it, and the function's own name. Returns how many levels to go
/// back up when one was clicked.
fn breadcrumb(ui: &mut egui::Ui, session: &Session) -> Option<usize> {
    let mut back = None;
    ui.horizontal(|ui| {
        let depth = session.depth();
        for (i, title) in session.outer_titles().into_iter().enumerate() {
            if ui
                .button(title)
                .on_hover_text("back to this graph (the function is saved)")
                .clicked()
            {
                back = Some(depth - i);
            }
            ui.label("›");
        }
        ui.strong(format!("ƒ {}", session.doc().title()));
        if ui.small_button("⬆ leave").clicked() {
            back = Some(1);
        }
    });
    ui.separator();
    back
}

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
