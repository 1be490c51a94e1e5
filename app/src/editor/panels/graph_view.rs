//! The node graph view and the node palette.

use super::super::*;

impl Editor {
    /// Frames the selected nodes in a new comment box (one undo step).
    pub fn comment_selection(&mut self, text: &str) -> Option<u32> {
        if self.selection.is_empty() {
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
        let mut nodes = self.selection.clone();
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
        self.session.history.begin_group();
        let edits = [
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
        let mut r = Ok(id);
        for e in edits {
            if let Err(e) = self
                .session
                .history
                .apply(&mut self.session.doc.preset.graph, e)
            {
                r = Err(e.to_string());
                break;
            }
        }
        self.session.history.end_group();
        self.graph_changed();
        r
    }

    /// Moves a comment's nodes by `delta` (graph units).
    pub fn move_comment(&mut self, id: u32, delta: Vec2) {
        let Some(c) = self.graph().comments.iter().find(|c| c.id == id).cloned() else {
            return;
        };
        let moves: Vec<Edit> = c
            .nodes
            .iter()
            .filter_map(|n| {
                let at = self.node_pos(*n)?;
                Some(Edit::Move {
                    node: *n,
                    x: at.x + delta.x,
                    y: at.y + delta.y,
                })
            })
            .collect();
        self.apply_group(moves);
    }

    /// Each comment's title over its box: drag it to move the framed
    /// nodes, double-click to rename, right-click to remove.
    fn comment_titles(&mut self, ui: &mut egui::Ui) {
        let comments = self.graph().comments.clone();
        let scale = self.transform.scaling;
        for c in comments {
            let Some(r) = viewer::comment_rect(&c, &self.rects) else {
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
                self.move_comment(c.id, drag);
            }
            if let Some(text) = rename {
                let mut c2 = c.clone();
                c2.text = text;
                let _ = self.apply(Edit::SetComment {
                    id: c.id,
                    comment: Some(c2),
                });
            }
            if remove {
                let _ = self.apply(Edit::SetComment {
                    id: c.id,
                    comment: None,
                });
            }
        }
    }

    /// Inside a function: the documents it was entered from, each a button
    /// back to it, and the function's own name.
    fn breadcrumb(&mut self, ui: &mut egui::Ui) {
        let mut back = None;
        ui.horizontal(|ui| {
            let depth = self.stack.len();
            for (i, s) in self.stack.iter().enumerate() {
                if ui
                    .button(s.doc.title())
                    .on_hover_text("back to this graph (the function is saved)")
                    .clicked()
                {
                    back = Some(depth - i);
                }
                ui.label("›");
            }
            ui.strong(format!("ƒ {}", self.session.doc.title()));
            if ui.small_button("⬆ leave").clicked() {
                back = Some(1);
            }
        });
        ui.separator();
        if let Some(levels) = back
            && let Err(e) = self.leave_function(levels)
        {
            self.set_status(e);
        }
    }

    pub(in crate::editor) fn graph_view(&mut self, ui: &mut egui::Ui) {
        if !self.stack.is_empty() {
            self.breadcrumb(ui);
        }
        self.graph_rect = ui.max_rect();
        let hover = ui.input(|i| i.pointer.hover_pos());
        let stale = self.previewer_pending();
        self.cull_wires();
        // the rooms of the parts of nodes hold while nothing that sizes a
        // node changed
        let errors = {
            use std::hash::{Hash, Hasher};
            let mut h = std::collections::hash_map::DefaultHasher::new();
            self.session.node_errors.hash(&mut h);
            h.finish()
        };
        let parts_key = (
            self.session.revision,
            self.previews_all,
            self.previews_on.clone(),
            errors,
        );
        if self.parts_key.as_ref() != Some(&parts_key) {
            self.parts.clear();
            self.parts_key = Some(parts_key);
        }
        let mut viewer = Viewer::new(&mut self.session, self.transform, &mut self.menu_query);
        viewer.set_transform = self.set_transform.take();
        viewer.parts = std::mem::take(&mut self.parts);
        viewer.previews = Some(viewer::PreviewsView {
            all: self.previews_all,
            on: &self.previews_on,
            atlas: self
                .atlas
                .as_ref()
                .zip(self.atlas_tex.as_ref().map(|t| t.id())),
            stale,
        });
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
            changed,
            refusal,
            requests,
            transform,
            rects,
            previews_drawn,
            parts,
            culled,
            ..
        } = viewer;
        self.parts = parts;
        self.culled = culled;
        self.previews_drawn = previews_drawn;
        self.transform = transform;
        self.rects = rects;
        self.comment_titles(ui);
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
                        &mut self.session.doc.preset.graph,
                        &mut self.session.history,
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
                    ops::delete_nodes(
                        &mut self.session.doc.preset.graph,
                        &mut self.session.history,
                        &[id],
                    );
                    self.graph_changed();
                }
                Request::Duplicate(id) => self.duplicate(&[id]),
                Request::Expose(id, port) => {
                    if let Err(e) = self.expose_input(id, &port) {
                        self.set_status(e);
                    }
                }
                Request::Enter(id) => {
                    if let Err(e) = self.enter_function(id) {
                        self.set_status(e);
                    }
                }
                Request::SetTexture(binding) => self.ask_texture(&binding),
                Request::TogglePreview(id) => {
                    let on = !self.previewed(id);
                    if self.previews_all && !on {
                        // one off of all: the others stay on
                        self.previews_all = false;
                        self.previews_on = self.graph().nodes.iter().map(|n| n.id).collect();
                    }
                    self.set_node_preview(id, on);
                }
                Request::Reroute(to) => {
                    if let Err(e) = self.insert_reroute(&to) {
                        self.set_status(e);
                    }
                }
                Request::Comment(id) => {
                    if !self.selection.contains(&id) {
                        self.selection = vec![id];
                    }
                    self.comment_selection("comment");
                }
                Request::MakeFunction(id) => {
                    if !self.selection.contains(&id) {
                        self.selection = vec![id];
                    }
                    self.ask_make_function();
                }
            }
        }
        if self.graph().nodes.is_empty() {
            ui.centered_and_justified(|ui| {
                ui.weak("Empty graph: press Tab or right-click to add nodes.");
            });
        }
    }

    pub(in crate::editor) fn palette_window(&mut self, ctx: &egui::Context) {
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
                        let kind = self.session.doc.preset.graph.kind;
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
}

pub(in crate::editor) fn snarl_style() -> egui_snarl::ui::SnarlStyle {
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
