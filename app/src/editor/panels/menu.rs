//! The menu bar and the status bar.

use crate::editor::{AfterPrompt, Editor, PathAction, Prompt, default_save_name};
use egui::Color32;
use rainforge_codegen::CompileError;
use std::time::Duration;

impl Editor {
    pub(in crate::editor) fn menu_bar(&mut self, ui: &mut egui::Ui) {
        egui::MenuBar::new().ui(ui, |ui| {
            ui.menu_button("File", |ui| {
                if ui.button("New   Ctrl+N").clicked() {
                    self.guarded(AfterPrompt::New);
                    ui.close();
                }
                if ui.button("Open…   Ctrl+O").clicked() {
                    self.panels.prompt = Some(Prompt::Path(PathAction::Open, String::new()));
                    ui.close();
                }
                ui.menu_button("Open built-in preset", |ui| {
                    for name in rainforge_presets::library::names() {
                        if ui.button(name).clicked() {
                            self.guarded(AfterPrompt::OpenBuiltin(name.to_string()));
                            ui.close();
                        }
                    }
                });
                if ui.button("New effect").clicked() {
                    self.guarded(AfterPrompt::NewEffect);
                    ui.close();
                }
                ui.menu_button("Open built-in effect", |ui| {
                    for (name, _) in rainforge_presets::effects::BUILTIN {
                        if ui.button(*name).clicked() {
                            self.guarded(AfterPrompt::OpenBuiltinEffect(name.to_string()));
                            ui.close();
                        }
                    }
                });
                ui.menu_button("Open recent", |ui| {
                    if self.session.recent().files.is_empty() {
                        ui.weak("no recent files");
                    }
                    for p in self.session.recent().files.clone() {
                        if ui.button(p.display().to_string()).clicked() {
                            self.guarded(AfterPrompt::Open(p));
                            ui.close();
                        }
                    }
                });
                ui.separator();
                if ui.button("Save   Ctrl+S").clicked() {
                    if let Err(e) = self.save() {
                        self.set_status(e);
                    }
                    ui.close();
                }
                if ui.button("Save As…").clicked() {
                    self.panels.prompt = Some(Prompt::Path(
                        PathAction::SaveAs,
                        default_save_name(self.session.doc()),
                    ));
                    ui.close();
                }
                if ui.button("Export bundle…").clicked() {
                    self.panels.prompt = Some(Prompt::Path(
                        PathAction::ExportBundle,
                        format!(
                            "{}-bundle",
                            self.session.doc().preset.name.replace(' ', "-")
                        ),
                    ));
                    ui.close();
                }
                ui.separator();
                if ui.button("Quit").clicked() {
                    self.guarded(AfterPrompt::Quit);
                    ui.close();
                }
            });
            ui.menu_button("Edit", |ui| {
                if ui
                    .add_enabled(self.session.can_undo(), egui::Button::new("Undo   Ctrl+Z"))
                    .clicked()
                {
                    self.undo();
                    ui.close();
                }
                if ui
                    .add_enabled(
                        self.session.can_redo(),
                        egui::Button::new("Redo   Ctrl+Shift+Z"),
                    )
                    .clicked()
                {
                    self.redo();
                    ui.close();
                }
                ui.separator();
                if ui.button("Copy   Ctrl+C").clicked() {
                    if let Some(t) = self.copy_selection() {
                        ui.ctx().copy_text(t);
                    }
                    ui.close();
                }
                if ui.button("Duplicate   Ctrl+D").clicked() {
                    let sel = self.view.selection.clone();
                    self.duplicate(&sel);
                    ui.close();
                }
                if ui.button("Comment the selection   C").clicked() {
                    self.comment_selection("comment");
                    ui.close();
                }
                if ui.button("Make function…   Ctrl+G").clicked() {
                    self.ask_make_function();
                    ui.close();
                }
                if ui.button("Delete   Del").clicked() {
                    self.delete_selection();
                    ui.close();
                }
                ui.separator();
                if ui.button("Add node…   Tab").clicked() {
                    self.view.palette = Some((self.view.rect().center(), String::new()));
                    ui.close();
                }
                if ui.button("Arrange nodes").clicked() {
                    self.arrange();
                    ui.close();
                }
                if ui.button("Frame selection   F").clicked() {
                    let sel = self.view.selection.clone();
                    self.frame_nodes(&sel);
                    ui.close();
                }
                if ui.button("Frame all   Home").clicked() {
                    self.frame_nodes(&[]);
                    ui.close();
                }
                ui.separator();
                let ctx = ui.ctx().clone();
                if ui.button("Larger interface   Ctrl +").clicked() {
                    egui::gui_zoom::zoom_in(&ctx);
                    ui.close();
                }
                if ui.button("Smaller interface   Ctrl -").clicked() {
                    egui::gui_zoom::zoom_out(&ctx);
                    ui.close();
                }
                if ui
                    .button(format!(
                        "Interface at 100 % (now {:.0} %)   Ctrl 0",
                        ctx.zoom_factor() * 100.0
                    ))
                    .clicked()
                {
                    ctx.set_zoom_factor(1.0);
                    ui.close();
                }
            });
            ui.checkbox(&mut self.previews.all, "Node previews")
                .on_hover_text(
                    "show every node's output on it (or one by one: Show preview in a node's menu)",
                );
            ui.separator();
            let dirty = if self.is_dirty() { " •" } else { "" };
            ui.label(format!("{}{dirty}", self.session.doc().title()));
        });
    }

    pub(in crate::editor) fn status_bar(&mut self, ui: &mut egui::Ui) {
        ui.horizontal(|ui| {
            let (n_err, n_warn) = (
                self.session.analysis().blocking_errors().len()
                    + usize::from(matches!(
                        self.session.failed(),
                        Some(CompileError::Shader { .. })
                    )),
                self.session.analysis().warnings().len(),
            );
            if n_err > 0 {
                ui.colored_label(Color32::from_rgb(255, 100, 90), format!("{n_err} error(s)"));
            } else {
                ui.colored_label(Color32::from_rgb(120, 200, 120), "compiles");
            }
            if n_warn > 0 {
                ui.colored_label(
                    Color32::from_rgb(230, 190, 80),
                    format!("{n_warn} warning(s)"),
                );
            }
            if self.session.compile_pending() {
                ui.spinner();
                ui.label("compiling");
            }
            ui.separator();
            ui.label(format!(
                "{} nodes, {} links",
                self.graph().nodes.len(),
                self.graph().links.len()
            ));
            if let Some((msg, at)) = &self.panels.status
                && at.elapsed() < Duration::from_secs(8)
            {
                ui.separator();
                ui.label(egui::RichText::new(msg).color(Color32::from_rgb(250, 200, 120)));
            }
        });
    }
}
