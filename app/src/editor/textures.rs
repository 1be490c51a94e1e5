//! Texture files in the editor: a texture node's binding set from the path
//! prompt or by dropping an image on the window; the preset records the
//! file relative to its own folder, as one undo step.

use super::*;

impl Editor {
    /// Asks for the image file of texture binding `binding`.
    pub fn ask_texture(&mut self, binding: &str) {
        self.panels.texture_target = Some(binding.to_string());
        let current = self.session.doc().preset.textures.get(binding).map(|rel| {
            self.session
                .doc()
                .base_dir()
                .join(rel)
                .display()
                .to_string()
        });
        self.panels.prompt = Some(Prompt::Path(
            PathAction::Texture,
            current.unwrap_or_default(),
        ));
    }

    /// Binds texture `binding` to the image at `path` instead of a field or
    /// another file: one undo step.
    pub fn set_texture(&mut self, binding: &str, path: &Path) -> Result<(), String> {
        if !rainforge_graph::document::is_identifier(binding) {
            return Err(format!("{binding:?} is not a texture binding name"));
        }
        image::image_dimensions(path)
            .map_err(|e| format!("{}: not an image the runtime reads: {e}", path.display()))?;
        let rel = files::relative_to(path, &self.session.doc().base_dir());
        let rel_text = rel.to_string_lossy().replace('\\', "/");
        let mut scene = self.session.scene();
        scene.textures.insert(binding.to_string(), rel_text.clone());
        // a binding comes from a file or from a field, not both
        for f in scene.fields.iter_mut() {
            f.textures.remove(binding);
        }
        scene.fields.retain(|f| !f.textures.is_empty());
        let c = self.session.set_scene(scene);
        self.after(c);
        let note = if self.session.doc().kind == files::DocKind::Graph {
            " (a bare graph file does not keep it: save as a preset)"
        } else {
            ""
        };
        self.set_status(format!("texture {binding:?}: {rel_text}{note}"));
        Ok(())
    }

    /// Image files dropped on the window: onto a selected texture node they
    /// set its file, elsewhere each becomes a new texture node with it.
    pub(super) fn take_dropped_files(&mut self, ctx: &egui::Context) {
        let dropped: Vec<PathBuf> = ctx.input(|i| {
            i.raw
                .dropped_files
                .iter()
                .map(|f| f.path().to_path_buf())
                .collect()
        });
        for path in dropped {
            let selected = self.view.selection.iter().find_map(|id| {
                let n = self.graph().node(*id)?;
                (n.kind == "texture.sample").then(|| match n.settings.get("texture") {
                    Some(rainforge_graph::Setting::Text(t)) => t.clone(),
                    _ => String::new(),
                })
            });
            let binding = match selected.filter(|b| !b.is_empty()) {
                Some(b) => b,
                None => match self.texture_node_for(&path) {
                    Ok(b) => b,
                    Err(e) => {
                        self.set_status(e);
                        continue;
                    }
                },
            };
            if let Err(e) = self.set_texture(&binding, &path) {
                self.set_status(e);
            }
        }
    }

    /// A new texture node at the pointer, its binding named after the file.
    fn texture_node_for(&mut self, path: &Path) -> Result<String, String> {
        let stem: String = path
            .file_stem()
            .map(|s| s.to_string_lossy().to_lowercase())
            .unwrap_or_default()
            .chars()
            .map(|c| if c.is_ascii_alphanumeric() { c } else { '_' })
            .take(48)
            .collect();
        let binding = if stem.starts_with(|c: char| c.is_ascii_alphabetic()) {
            stem
        } else {
            format!("tex_{stem}")
        };
        let at = self.view.pointer().unwrap_or(Pos2::ZERO);
        let id = self.add_node("texture.sample", at)?;
        self.apply(Edit::SetSetting {
            node: id,
            name: "texture".into(),
            value: Some(rainforge_graph::Setting::Text(binding.clone())),
        })?;
        Ok(binding)
    }
}
