//! The node graph view and the node palette.

use super::super::*;

impl Editor {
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
        let mut viewer = Viewer::new(&mut self.session, self.transform, &mut self.menu_query);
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
