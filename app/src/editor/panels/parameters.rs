//! The exposed parameters: values, ranges, names.

use crate::editor::Editor;
use egui::Color32;
use rainforge_graph::{Edit, Value, ValueType};

impl Editor {
    pub(in crate::editor) fn parameters_panel(&mut self, ui: &mut egui::Ui) {
        ui.heading("Parameters");
        if let Some(parent) = self.session.doc().preset.parent.clone() {
            ui.label(format!("an instance of {parent}: values only"));
        }
        let params = self.graph().parameters.clone();
        if params.is_empty() {
            ui.weak("No exposed parameters. Add one, then read it with a Parameter node.");
        }
        let mut edits: Vec<Edit> = Vec::new();
        let mut rename: Option<(String, String)> = None;
        for p in &params {
            egui::CollapsingHeader::new(format!("{} : {}", p.name, p.ty))
                .id_salt(("param", &p.name))
                .default_open(true)
                .show(ui, |ui| {
                    let key = egui::Id::new(("param-name", &p.name));
                    let mut name = ui
                        .data(|d| d.get_temp::<String>(key))
                        .unwrap_or_else(|| p.name.clone());
                    ui.horizontal(|ui| {
                        ui.label("name");
                        let r = ui.text_edit_singleline(&mut name);
                        if r.has_focus() {
                            ui.data_mut(|d| d.insert_temp(key, name.clone()));
                        }
                        if r.lost_focus() {
                            ui.data_mut(|d| d.remove::<String>(key));
                            if name != p.name {
                                rename = Some((p.name.clone(), name.clone()));
                            }
                        }
                    });
                    let (lo, hi) = p.range.unwrap_or((0.0, 1.0));
                    let mut q = p.clone();
                    let mut comps = q.default.components().to_vec();
                    let mut changed = false;
                    ui.horizontal(|ui| {
                        ui.label("value");
                        for c in comps.iter_mut() {
                            changed |= ui
                                .add(egui::Slider::new(c, lo..=hi.max(lo + 1e-6)))
                                .changed();
                        }
                    });
                    let (mut lo2, mut hi2) = (lo, hi);
                    ui.horizontal(|ui| {
                        ui.label("range");
                        changed |= ui.add(egui::DragValue::new(&mut lo2).speed(0.01)).changed();
                        changed |= ui.add(egui::DragValue::new(&mut hi2).speed(0.01)).changed();
                    });
                    if changed {
                        q.default = value_of(p.ty, &comps);
                        if hi2 > lo2 {
                            q.range = Some((lo2, hi2));
                        }
                        if q != *p {
                            edits.push(Edit::UpdateParameter {
                                name: p.name.clone(),
                                parameter: q,
                            });
                        }
                    }
                    // an instance: its value overrides the parent's, or is it
                    if let Some(parent) = self.session.doc().parent_value(&p.name) {
                        ui.horizontal(|ui| {
                            if self.session.doc().overrides(&p.name) {
                                ui.colored_label(
                                    Color32::from_rgb(230, 190, 80),
                                    format!("overrides {parent}"),
                                );
                                if ui
                                    .small_button("reset")
                                    .on_hover_text("back to the parent's value")
                                    .clicked()
                                {
                                    let mut q = p.clone();
                                    q.default = parent;
                                    edits.push(Edit::UpdateParameter {
                                        name: p.name.clone(),
                                        parameter: q,
                                    });
                                }
                            } else {
                                ui.weak("the parent's value");
                            }
                        });
                    }
                    if !p.doc.is_empty() {
                        ui.weak(&p.doc);
                    }
                    if ui.small_button("remove").clicked() {
                        edits.push(Edit::RemoveParameter(p.name.clone()));
                    }
                });
        }
        ui.horizontal(|ui| {
            for (label, ty) in [("+ f32", ValueType::F32), ("+ vec3", ValueType::Vec3)] {
                if ui.button(label).clicked() {
                    let mut i = params.len() + 1;
                    let name = loop {
                        let n = format!("param_{i}");
                        if self.graph().parameter(&n).is_none() {
                            break n;
                        }
                        i += 1;
                    };
                    edits.push(Edit::AddParameter(rainforge_graph::Parameter {
                        name,
                        ty,
                        default: Value::splat(ty, 0.5),
                        range: Some((0.0, 1.0)),
                        doc: String::new(),
                    }));
                }
            }
        });
        for e in edits {
            if let Err(m) = self.apply(e) {
                self.set_status(m);
            }
        }
        if let Some((old, new)) = rename {
            let done = self.session.rename_parameter(&old, &new);
            if let Err(m) = self.run(done) {
                self.set_status(m);
            }
        }
    }
}

/// A value of type `ty` from components; missing ones are 0 (a document may
/// declare a parameter whose default has another type).
pub(in crate::editor) fn value_of(ty: ValueType, comps: &[f32]) -> Value {
    let mut c = [0.0f32; 4];
    for (d, s) in c.iter_mut().zip(comps) {
        *d = *s;
    }
    match ty {
        ValueType::F32 => Value::F32(c[0]),
        ValueType::Vec2 => Value::Vec2([c[0], c[1]]),
        ValueType::Vec3 => Value::Vec3([c[0], c[1], c[2]]),
        ValueType::Vec4 => Value::Vec4([c[0], c[1], c[2], c[3]]),
    }
}
