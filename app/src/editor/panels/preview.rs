//! The live preview: the image, its camera, pause and reflections.

use super::super::*;

impl Editor {
    pub(in crate::editor) fn preview_panel(&mut self, ui: &mut egui::Ui) {
        ui.horizontal(|ui| {
            ui.heading("Preview");
            ui.checkbox(&mut self.paused, "pause");
            // a field is shown flat: no road to reflect in, no camera
            if !self.session.doc.is_field() {
                ui.checkbox(&mut self.reflections, "reflections");
            }
        });
        // a field graph: its outputs, baked and tiled 2 x 2
        let outputs: Vec<String> = self
            .session
            .good
            .as_ref()
            .and_then(|g| g.shader.interface.field.as_ref())
            .map(|f| f.outputs.iter().map(|o| o.name.clone()).collect())
            .unwrap_or_default();
        if !outputs.is_empty() {
            ui.horizontal_wrapped(|ui| {
                ui.label(format!(
                    "field, baked at {0} x {0}, tiled 2 x 2; output:",
                    worker::FIELD_PREVIEW_SIZE
                ));
                for (i, name) in outputs.iter().enumerate() {
                    if ui.selectable_label(self.field_output == i, name).clicked() {
                        self.field_output = i;
                        if let Some(p) = &self.preview {
                            p.set_field_output(i);
                        }
                        self.preview_sent = None;
                    }
                }
            });
            ui.horizontal(|ui| {
                ui.label("seed");
                let seed = ui
                    .add(egui::DragValue::new(&mut self.field_seed).range(0..=u32::MAX))
                    .on_hover_text(
                        "The bake's seed (bake --seed): every random node derives its own from it.",
                    );
                let next = ui
                    .small_button("next")
                    .on_hover_text("Bake with the next seed.");
                if next.clicked() {
                    self.field_seed = self.field_seed.wrapping_add(1);
                }
                if seed.changed() || next.clicked() {
                    if let Some(p) = &self.preview {
                        p.set_field_seed(self.field_seed);
                    }
                    self.preview_sent = None;
                }
            });
        }
        if !self.session.doc.is_field() {
            ui.horizontal(|ui| {
                for (name, c) in CameraPreset::ALL {
                    if ui
                        .selectable_label(
                            self.camera.preset == c
                                && self.camera.yaw == 0.0
                                && self.camera.pitch == 0.0
                                && self.camera.zoom == 1.0,
                            name,
                        )
                        .clicked()
                    {
                        self.camera = PreviewCamera {
                            preset: c,
                            yaw: 0.0,
                            pitch: 0.0,
                            zoom: 1.0,
                        };
                    }
                }
            });
        }
        let width = ui.available_width().max(64.0);
        let size = Vec2::new(width, (width * 9.0 / 16.0).round());
        let (rect, resp) = ui.allocate_exact_size(size, egui::Sense::click_and_drag());
        self.preview_rect = Some(rect);
        if resp.dragged() {
            let d = resp.drag_delta();
            self.camera.yaw -= d.x * 0.01;
            self.camera.pitch = (self.camera.pitch + d.y * 0.005).clamp(-0.6, 0.6);
        }
        if resp.hovered() {
            let scroll = ui.input(|i| i.smooth_scroll_delta.y);
            if scroll != 0.0 {
                self.camera.zoom = (self.camera.zoom * (1.0 - scroll * 0.002)).clamp(0.3, 3.0);
            }
        }
        match &self.preview_tex {
            Some(t) => {
                ui.painter().image(
                    t.id(),
                    rect,
                    Rect::from_min_max(Pos2::ZERO, Pos2::new(1.0, 1.0)),
                    Color32::WHITE,
                );
            }
            None if self.preview_status.starts_with("no preview") => {
                // no adapter the renderer can use: say why, the editor works on
                ui.painter().rect_filled(rect, 2.0, Color32::from_gray(30));
                let galley = ui.painter().layout(
                    self.preview_status.clone(),
                    egui::FontId::proportional(13.0),
                    Color32::from_rgb(230, 190, 80),
                    (rect.width() - 16.0).max(40.0),
                );
                let at = rect.center() - galley.size() / 2.0;
                ui.painter().galley(at, galley, Color32::WHITE);
            }
            None => {
                ui.painter().rect_filled(rect, 2.0, Color32::from_gray(30));
                ui.painter().text(
                    rect.center(),
                    egui::Align2::CENTER_CENTER,
                    match (&self.preview, &self.session.good, &self.session.failed) {
                        (None, _, _) => "preview off",
                        (Some(_), None, Some(_)) => {
                            "nothing to show: the graph does not compile yet"
                        }
                        _ => "rendering…",
                    },
                    egui::FontId::proportional(14.0),
                    Color32::GRAY,
                );
            }
        }
        // the reason there is no preview is shown in its place
        let status = if self.preview_status.starts_with("no preview") {
            ""
        } else {
            self.preview_status.as_str()
        };
        ui.weak(format!(
            "{}{}",
            status,
            self.preview_render
                .map(|d| format!(" · {:.0} ms a frame", d.as_secs_f64() * 1000.0))
                .unwrap_or_default()
        ));
        if !self.session.doc.is_field() {
            ui.weak("drag to orbit, scroll to zoom");
        }

        if self.playing {
            let dt = ui.input(|i| i.stable_dt).min(0.1);
            // one second of the rain clock per 1/60 of a second shown: a
            // minute of rain a second
            self.session.doc.preset.weather.time += dt * 60.0;
        }
        // send the frame to render
        if let Some(p) = &self.preview
            && !self.paused
            && self.session.good.is_some()
        {
            let ppp = ui.ctx().pixels_per_point();
            let mut w = ((size.x * ppp) as u32).clamp(64, 960);
            // while something is being dragged or the rain clock runs, a
            // slow adapter (software rendering) previews at half resolution
            // so the picture keeps up; full resolution once it settles
            let busy = self.playing || ui.input(|i| i.pointer.any_down());
            self.preview_full_width = w;
            let slow = self
                .preview_full_render
                .is_some_and(|d| d > Duration::from_millis(50));
            if busy && slow {
                w = (w / 2).max(64);
            }
            let h = (w * 9 / 16).max(36);
            let weather = &self.session.doc.preset.weather;
            let (wt, d) = weather_at(weather, weather.time);
            let mut f = frame_state(&wt, &d, self.camera.preset, self.reflections);
            f.camera = self.camera.camera();
            f.car_speed_kmh = Some(self.session.doc.preset.traffic.speed_kmh);
            let state = (f, w, h);
            if self.preview_sent.as_ref() != Some(&state) {
                p.render(f, w, h);
                self.preview_sent = Some(state);
            }
        }
    }
}
