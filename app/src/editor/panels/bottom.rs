//! The bottom tabs: diagnostics and the generated code.

use crate::editor::{BottomTab, Editor};
use egui::Color32;
use rainforge_codegen::CompileError;
use rainforge_graph::ops;

impl Editor {
    pub(in crate::editor) fn bottom_panel(&mut self, ui: &mut egui::Ui) {
        ui.horizontal(|ui| {
            let n = self.session.node_errors().len() + self.session.errors().len();
            ui.selectable_value(&mut self.panels.bottom, BottomTab::Diagnostics, format!("Diagnostics ({n})"));
            ui.selectable_value(&mut self.panels.bottom, BottomTab::Code, "WGSL");
            ui.separator();
            if let Some(g) = self.session.good() {
                let s = &g.shader.stats;
                ui.label(format!(
                    "{} nodes used · {} naga expressions · {} texture samples · {} lines · compiled in {:.1} ms",
                    s.nodes,
                    s.naga_expressions,
                    s.texture_samples,
                    s.lines,
                    g.elapsed.as_secs_f64() * 1000.0
                ));
                if let Some(e) = &self.live.structural_edit {
                    ui.label(format!(
                        "· edit to pixels {:.0} ms (compile {:.1} + pipeline {:.1} + frame {:.0})",
                        e.total().as_secs_f64() * 1000.0,
                        e.compile.as_secs_f64() * 1000.0,
                        e.pipeline.as_secs_f64() * 1000.0,
                        e.frame.as_secs_f64() * 1000.0
                    ));
                }
                if g.revision != self.session.revision() && self.session.failed().is_some() {
                    ui.colored_label(Color32::from_rgb(230, 190, 80), "(last good shader)");
                }
            }
        });
        ui.separator();
        match self.panels.bottom {
            BottomTab::Diagnostics => self.diagnostics(ui),
            BottomTab::Code => self.code_view(ui),
        }
    }

    pub(in crate::editor) fn diagnostics(&mut self, ui: &mut egui::Ui) {
        egui::ScrollArea::vertical().show(ui, |ui| {
            if self.session.node_errors().is_empty() && self.session.errors().is_empty() {
                ui.weak("No problems.");
            }
            for e in self.session.errors() {
                ui.colored_label(Color32::from_rgb(255, 110, 100), e);
            }
            let mut frame = None;
            for (id, msgs) in self.session.node_errors() {
                for m in msgs {
                    let label = ops::node_label(self.graph(), self.lib, *id);
                    if ui
                        .link(format!("{label}: {m}"))
                        .on_hover_text("click to show the node")
                        .clicked()
                    {
                        frame = Some(*id);
                    }
                }
            }
            if let Some(CompileError::Shader { rendered, .. }) = self.session.failed() {
                ui.separator();
                ui.label(egui::RichText::new(rendered).monospace());
            }
            if let Some(id) = frame {
                self.frame_nodes(&[id]);
            }
        });
    }

    pub(in crate::editor) fn code_view(&mut self, ui: &mut egui::Ui) {
        let Some(g) = self.session.good() else {
            ui.weak("Nothing compiled yet.");
            return;
        };
        let wgsl = &g.shader.wgsl;
        let focus = self.view.selection.first().copied();
        let spans: Vec<std::ops::Range<usize>> = focus
            .map(|n| g.shader.source_map.spans_of(n).collect())
            .unwrap_or_default();
        if focus != self.panels.code_focus {
            self.panels.code_focus = focus;
            self.panels.code_scroll_to = spans
                .first()
                .map(|r| wgsl[..r.start.min(wgsl.len())].matches('\n').count());
        }
        let mono = egui::FontId::monospace(12.0);
        let mut job = egui::text::LayoutJob::default();
        let normal = egui::TextFormat {
            font_id: mono.clone(),
            color: ui.visuals().text_color(),
            ..Default::default()
        };
        let lit = egui::TextFormat {
            font_id: mono.clone(),
            color: Color32::WHITE,
            background: Color32::from_rgb(70, 60, 20),
            ..Default::default()
        };
        let mut at = 0;
        let mut sorted = spans.clone();
        sorted.sort_by_key(|r| r.start);
        for r in sorted {
            let (s, e) = (r.start.max(at).min(wgsl.len()), r.end.min(wgsl.len()));
            if s >= e || !wgsl.is_char_boundary(s) || !wgsl.is_char_boundary(e) {
                continue;
            }
            job.append(&wgsl[at..s], 0.0, normal.clone());
            job.append(&wgsl[s..e], 0.0, lit.clone());
            at = e;
        }
        job.append(&wgsl[at..], 0.0, normal);
        let row = ui.fonts_mut(|f| f.row_height(&mono));
        let mut area = egui::ScrollArea::both().auto_shrink([false, false]);
        if let Some(line) = self.panels.code_scroll_to.take() {
            area = area.vertical_scroll_offset((line as f32 - 2.0).max(0.0) * row);
        }
        area.show(ui, |ui| {
            ui.add(egui::Label::new(job).selectable(true).extend());
        });
    }
}
