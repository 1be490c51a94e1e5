//! How a node is drawn in the graph view: its title, its inputs' literals,
//! its body (preview and settings), and the node palette of the context
//! menus. Each asks for edits; nothing here writes the graph.

use super::{Request, Viewer};
use egui::{Color32, Pos2, Ui};
use rainforge_graph::library::{Hint, SettingKind};
use rainforge_graph::ops::node_label;
use rainforge_graph::{Edit, NodeId, PortRef, Setting, Value, ValueType};

impl Viewer<'_> {
    /// The palette: a search field and the kinds matching it; `filter`
    /// narrows the list (compatible kinds for a dropped wire).
    pub(super) fn palette(
        &mut self,
        ui: &mut Ui,
        at: Pos2,
        candidates: Vec<(&'static str, &'static str)>,
        link: (Option<PortRef>, Option<PortRef>),
    ) {
        ui.set_min_width(260.0);
        let r = ui.add(
            egui::TextEdit::singleline(self.query)
                .hint_text("search nodes")
                .id_salt("palette-query"),
        );
        r.request_focus();
        let q = self.query.clone();
        // the kinds this graph may hold, and where the wire's other end
        // runs (an effect context) the kinds that may run there
        let kind = self.graph.kind;
        let stages: Vec<rainforge_graph::library::Stage> = [&link.0, &link.1]
            .into_iter()
            .flatten()
            .filter_map(|p| self.analysis.stages.get(&p.node))
            .flatten()
            .copied()
            .collect();
        let matching: Vec<&rainforge_graph::NodeDef> = self
            .lib
            .search(&q)
            .filter(|d| d.allowed_in_kind(kind) && stages.iter().all(|s| d.allowed_in(*s)))
            .collect();
        let list: Vec<(&'static str, &'static str)> = candidates
            .into_iter()
            .filter(|(k, _)| matching.iter().any(|d| d.kind == *k))
            .collect();
        let enter = ui.input(|i| i.key_pressed(egui::Key::Enter));
        egui::ScrollArea::vertical()
            .max_height(320.0)
            .show(ui, |ui| {
                for (i, (kind, _port)) in list.iter().enumerate() {
                    let Some(def) = self.lib.get(kind) else {
                        continue;
                    };
                    let label = format!("{}   ({})", def.name, def.category.name());
                    let b = ui.button(label).on_hover_text(def.doc);
                    if b.clicked() || (enter && i == 0) {
                        self.requests.push(Request::Insert {
                            kind: kind.to_string(),
                            at,
                            link_from: link.0.clone(),
                            link_to: link.1.clone(),
                        });
                        self.query.clear();
                        ui.close();
                    }
                }
                if list.is_empty() {
                    ui.weak("no node matches");
                }
            });
    }

    pub(super) fn literal_ui(
        &mut self,
        ui: &mut Ui,
        node: NodeId,
        input: &rainforge_graph::library::InputDef,
    ) {
        let Some(n) = self.node(node) else {
            return;
        };
        let current = n.inputs.get(input.name).cloned().unwrap_or(input.default);
        let mut v = current;
        let mut comps: Vec<f32> = v.components().to_vec();
        let mut changed = false;
        match (current.ty(), input.hint) {
            (ValueType::Vec3, Hint::Color) if comps.len() == 3 => {
                let mut rgb = [comps[0], comps[1], comps[2]];
                if ui.color_edit_button_rgb(&mut rgb).changed() {
                    comps = rgb.to_vec();
                    changed = true;
                }
            }
            _ => {
                for c in comps.iter_mut() {
                    let r = match input.range {
                        Some((lo, hi)) => ui.add(
                            egui::DragValue::new(c)
                                .range(lo..=hi)
                                .speed(((hi - lo) / 200.0).max(1e-4)),
                        ),
                        None => ui.add(egui::DragValue::new(c).speed(0.01)),
                    };
                    changed |= r.changed();
                }
            }
        }
        if changed {
            v = match comps.len() {
                1 => Value::F32(comps[0]),
                2 => Value::Vec2([comps[0], comps[1]]),
                3 => Value::Vec3([comps[0], comps[1], comps[2]]),
                _ => Value::Vec4([comps[0], comps[1], comps[2], comps[3]]),
            };
            if v != current && v.is_finite() {
                self.apply(Edit::SetLiteral {
                    node,
                    port: input.name.to_string(),
                    value: Some(v),
                });
            }
        }
    }

    /// A node's title: its label, a dot for a reroute.
    pub(super) fn title_of(&self, node: NodeId) -> String {
        if self
            .graph
            .node(node)
            .is_some_and(|n| n.kind == rainforge_graph::library::REROUTE)
        {
            return "•".into();
        }
        node_label(self.graph, self.lib, node)
    }

    /// A node's title: its label (a warning with the errors when it has
    /// any), the preview's switch, the function call's double-click.
    pub(super) fn header_ui(&mut self, id: NodeId, ui: &mut Ui) {
        let title = self.title_of(id);
        match self.errors.get(&id) {
            Some(msgs) => {
                ui.add(
                    egui::Label::new(
                        egui::RichText::new(format!("⚠ {title}"))
                            .color(Color32::from_rgb(255, 90, 80))
                            .strong(),
                    )
                    .selectable(false),
                )
                .on_hover_text(msgs.join("\n"));
            }
            None => {
                let call = self
                    .graph
                    .node(id)
                    .is_some_and(|n| n.kind == rainforge_graph::library::FUNCTION_CALL);
                let text = if call { format!("ƒ {title}") } else { title };
                let r =
                    ui.add(egui::Label::new(egui::RichText::new(text).strong()).selectable(false));
                // the node's frame takes the clicks: a double click over
                // the title is read from the pointer
                let on_screen = self.transform * r.rect;
                if call
                    && ui.input(|i| {
                        i.pointer
                            .button_double_clicked(egui::PointerButton::Primary)
                            && i.pointer
                                .latest_pos()
                                .is_some_and(|p| on_screen.contains(p))
                    })
                {
                    self.requests.push(Request::Enter(id));
                }
                // a shown preview's switch (the node menu turns one on)
                if self.previews.as_ref().is_some_and(|p| p.shows(id))
                    && ui
                        .small_button("👁")
                        .on_hover_text("hide the node's preview")
                        .clicked()
                {
                    self.requests.push(Request::TogglePreview(id));
                }
                if let Some(def) = self.def(id) {
                    let hint = if call {
                        format!("{}\n(double-click to edit the function)", def.doc)
                    } else {
                        def.doc.to_string()
                    };
                    r.on_hover_text(hint);
                }
            }
        }
    }

    /// A node's body: its preview when shown, and its settings.
    pub(super) fn body_ui(&mut self, id: NodeId, ui: &mut Ui) {
        let Some(def) = self.def(id) else {
            return;
        };
        let Some(n) = self.graph.node(id) else { return };
        if let Some(p) = self.previews.as_ref().filter(|p| p.shows(id)) {
            let size = egui::Vec2::splat(super::PREVIEW_SIZE);
            match p.atlas.and_then(|(a, tex)| a.uv_of(id).map(|uv| (tex, uv))) {
                Some((tex, uv)) => {
                    let tint = if p.stale {
                        Color32::from_gray(130)
                    } else {
                        Color32::WHITE
                    };
                    let r = ui.add(egui::Image::new((tex, size)).uv(uv).tint(tint));
                    if p.stale {
                        ui.painter().text(
                            r.rect.left_top() + egui::vec2(4.0, 2.0),
                            egui::Align2::LEFT_TOP,
                            "updating",
                            egui::FontId::proportional(super::READABLE_TEXT),
                            Color32::WHITE,
                        );
                    }
                    if let Some(note) = def.preview_note {
                        ui.scope(|ui| {
                            ui.set_max_width(size.x);
                            ui.add(
                                egui::Label::new(egui::RichText::new(note).weak())
                                    .wrap()
                                    .selectable(false),
                            )
                            .on_hover_text("node previews evaluate the graph on the CPU, which does not run the simulations");
                        });
                    }
                    self.previews_drawn.push(id);
                }
                None => {
                    // the room the preview will take, so that the node
                    // keeps its size when it arrives
                    let (r, _) = ui.allocate_exact_size(size, egui::Sense::hover());
                    ui.painter().text(
                        r.left_top() + egui::vec2(4.0, 2.0),
                        egui::Align2::LEFT_TOP,
                        "preview…",
                        egui::FontId::proportional(super::READABLE_TEXT),
                        ui.visuals().weak_text_color(),
                    );
                }
            }
        }
        let mut edits = Vec::new();
        ui.vertical(|ui| {
            for s in &def.settings {
                let cur = n.settings.get(s.name).cloned().unwrap_or(s.default.clone());
                ui.horizontal(|ui| {
                    ui.add(egui::Label::new(s.name).selectable(false))
                        .on_hover_text(s.doc);
                    match (&s.kind, &cur) {
                        (SettingKind::Int { min, max }, Setting::Int(v)) => {
                            let mut x = *v;
                            if ui
                                .add(egui::DragValue::new(&mut x).range(*min..=*max))
                                .changed()
                            {
                                edits.push((s.name, Setting::Int(x)));
                            }
                        }
                        (SettingKind::Choice(words), Setting::Text(t)) => {
                            egui::ComboBox::from_id_salt((id.0, s.name))
                                .selected_text(t.as_str())
                                .show_ui(ui, |ui| {
                                    for w in words.iter() {
                                        if ui.selectable_label(t == w, *w).clicked() && t != w {
                                            edits.push((s.name, Setting::Text(w.to_string())));
                                        }
                                    }
                                });
                        }
                        (SettingKind::ParameterName, Setting::Text(t)) => {
                            egui::ComboBox::from_id_salt((id.0, s.name))
                                .selected_text(t.as_str())
                                .show_ui(ui, |ui| {
                                    for p in &self.graph.parameters {
                                        if ui.selectable_label(*t == p.name, &p.name).clicked()
                                            && *t != p.name
                                        {
                                            edits.push((s.name, Setting::Text(p.name.clone())));
                                        }
                                    }
                                });
                        }
                        (_, Setting::Text(t)) => {
                            let key = egui::Id::new(("setting-text", id.0, s.name));
                            let mut text = ui
                                .data(|d| d.get_temp::<String>(key))
                                .unwrap_or_else(|| t.clone());
                            let r =
                                ui.add(egui::TextEdit::singleline(&mut text).desired_width(90.0));
                            if r.lost_focus() {
                                if text != *t {
                                    edits.push((s.name, Setting::Text(text.clone())));
                                }
                                ui.data_mut(|d| d.remove::<String>(key));
                            } else if r.has_focus() {
                                ui.data_mut(|d| d.insert_temp(key, text));
                            }
                        }
                        (_, other) => {
                            ui.label(other.to_string());
                        }
                    }
                });
            }
        });
        for (name, value) in edits {
            self.apply(Edit::SetSetting {
                node: id,
                name: name.to_string(),
                value: Some(value),
            });
        }
    }
}
