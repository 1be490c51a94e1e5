//! The modal prompts: paths, unsaved changes, recovery.

use crate::editor::files;
use crate::editor::{AfterPrompt, Editor, PathAction, Prompt};
use egui::Key;
use std::path::{Path, PathBuf};

impl Editor {
    pub(in crate::editor) fn prompt_window(&mut self, ctx: &egui::Context) {
        let Some(prompt) = self.panels.prompt.take() else {
            return;
        };
        let mut keep = true;
        let modal = egui::Modal::new(egui::Id::new("prompt")).show(ctx, |ui| match &prompt {
            Prompt::Unsaved(then) => {
                ui.heading("Unsaved changes");
                ui.label(format!("Save the changes to {}?", self.session.doc().title()));
                ui.horizontal(|ui| {
                    if ui.button("Save").clicked() {
                        keep = false;
                        match self.save() {
                            Ok(()) if !self.is_dirty() => self.run_after(then.clone()),
                            Ok(()) => {}
                            Err(e) => self.set_status(e),
                        }
                    }
                    if ui.button("Discard").clicked() {
                        keep = false;
                        self.session.mark_saved();
                        self.run_after(then.clone());
                    }
                    if ui.button("Cancel").clicked() {
                        keep = false;
                    }
                });
            }
            Prompt::FileChanged(path) => {
                ui.heading("The file changed on disk");
                ui.label(format!(
                    "Another program changed {}. Take its version? Your unsaved edits would go (undo takes them back).",
                    path.display()
                ));
                ui.horizontal(|ui| {
                    if ui.button("Take the file's version").clicked() {
                        keep = false;
                        match crate::editor::files::Doc::open(path) {
                            Ok(doc) => self.take_file_version(doc),
                            Err(e) => self.set_status(format!("{e} (the look stays as it was)")),
                        }
                    }
                    if ui.button("Keep mine").clicked() {
                        keep = false;
                    }
                });
            }
            Prompt::Recover(r) => {
                ui.heading("Recover unsaved work?");
                let what = r
                    .path
                    .as_ref()
                    .map(|p| p.display().to_string())
                    .unwrap_or_else(|| "an untitled document".into());
                ui.label(format!(
                    "The last session ended with unsaved changes to {what} (autosaved {}).",
                    ago(r.saved_at)
                ));
                ui.horizontal(|ui| {
                    if ui.button("Recover").clicked() {
                        keep = false;
                        if let Err(e) = self.recover(r) {
                            self.set_status(format!("cannot recover: {e}"));
                        }
                    }
                    if ui.button("Discard").clicked() {
                        keep = false;
                        self.session.clear_recovery();
                    }
                });
            }
            Prompt::Path(action, text) => {
                let mut text = text.clone();
                let title = match action {
                    PathAction::Open => "Open a graph or preset (.ron)",
                    PathAction::SaveAs => "Save as (.ron)",
                    PathAction::ExportBundle => "Export a bundle to a folder",
                    PathAction::MakeFunction => {
                        "Make a function of the selection: its file (.ron, relative to the document's folder)"
                    }
                    PathAction::Texture => "The texture's image file (PNG)",
                };
                ui.heading(title);
                let r = ui.add(
                    egui::TextEdit::singleline(&mut text)
                        .desired_width(420.0)
                        .id(egui::Id::new("path-field")),
                );
                if !ui.ctx().memory(|m| m.focused().is_some()) {
                    r.request_focus();
                }
                let mut go = ui.input(|i| i.key_pressed(Key::Enter));
                // the folder the path points into, to pick from
                let dir = files::folder_of(&text);
                ui.weak(format!("in {}", dir.display()));
                let ext = match action {
                    PathAction::ExportBundle => None,
                    PathAction::Texture => Some(".png"),
                    _ => Some(".ron"),
                };
                let entries = files::listing_of(&dir, ext, 300);
                egui::ScrollArea::vertical()
                    .max_height(220.0)
                    .auto_shrink([false, true])
                    .show(ui, |ui| {
                        if (dir.parent().is_some() || dir == Path::new("."))
                            && ui.selectable_label(false, "▸ ../").clicked()
                        {
                            let up = if dir == Path::new(".") {
                                PathBuf::from("..")
                            } else {
                                dir.parent().map(Path::to_path_buf).unwrap_or(dir.clone())
                            };
                            text = format!("{}/", up.display());
                        }
                        for e in entries {
                            let label = if e.is_dir {
                                format!("▸ {}/", e.name)
                            } else {
                                format!("   {}", e.name)
                            };
                            let r = ui.selectable_label(false, label);
                            let full = dir.join(&e.name);
                            if r.double_clicked() && !e.is_dir {
                                text = full.display().to_string();
                                go = true;
                            } else if r.clicked() {
                                text = if e.is_dir {
                                    format!("{}/", full.display())
                                } else {
                                    full.display().to_string()
                                };
                            }
                        }
                    });
                ui.horizontal(|ui| {
                    if ui.button("OK").clicked() || go {
                        keep = false;
                        let path = PathBuf::from(text.trim());
                        let res = match action {
                            PathAction::Open => {
                                self.guarded(AfterPrompt::Open(path));
                                Ok(())
                            }
                            PathAction::SaveAs => self.save_as(&path),
                            PathAction::ExportBundle => self.export_bundle(&path),
                            PathAction::MakeFunction => {
                                self.make_function(&path.to_string_lossy()).map(|_| ())
                            }
                            PathAction::Texture => match self.panels.texture_target.take() {
                                Some(binding) => self.set_texture(&binding, &path),
                                None => Ok(()),
                            },
                        };
                        if let Err(e) = res {
                            self.set_status(e);
                        }
                    }
                    if ui.button("Cancel").clicked() {
                        keep = false;
                    }
                });
                if keep {
                    self.panels.prompt = Some(Prompt::Path(*action, text));
                }
            }
        });
        if modal.should_close() {
            keep = false;
        }
        if keep && self.panels.prompt.is_none() {
            self.panels.prompt = Some(prompt);
        }
    }
}

pub(in crate::editor) fn ago(unix: u64) -> String {
    let now = std::time::SystemTime::now()
        .duration_since(std::time::UNIX_EPOCH)
        .map(|d| d.as_secs())
        .unwrap_or(unix);
    let s = now.saturating_sub(unix);
    match s {
        0..=59 => format!("{s} s ago"),
        60..=3599 => format!("{} min ago", s / 60),
        _ => format!("{} h ago", s / 3600),
    }
}
