//! The weather, traffic and water knobs the preview runs under.

use crate::editor::Editor;
use rainforge_presets::weather::{INTENSITIES, Sky};
use rainforge_runtime::preset::weather_at;

impl Editor {
    pub(in crate::editor) fn weather_panel(&mut self, ui: &mut egui::Ui) {
        ui.heading("Weather");
        // the controls change a copy, handed to the session: one undo step
        // per pointer press
        let mut scene = self.session.scene();
        let w = &mut scene.weather;
        if w.rain_timeline.is_none() {
            ui.horizontal(|ui| {
                ui.label("rain");
                ui.add(
                    egui::Slider::new(&mut w.rain_rate, 0.0..=200.0)
                        .logarithmic(true)
                        .suffix(" mm/h"),
                );
            });
            ui.horizontal_wrapped(|ui| {
                for (name, rate) in INTENSITIES {
                    if ui
                        .selectable_label((w.rain_rate - rate).abs() < 1e-3, name)
                        .clicked()
                    {
                        w.rain_rate = rate;
                    }
                }
            });
        }
        super::storm::storm_ui(ui, w);
        ui.horizontal(|ui| {
            ui.label("time");
            let end = w.plot_span().max(7200.0);
            // the document's time; the preview's clock runs on from it
            let mut shown = w.time + self.live.clock_s;
            if ui
                .add(egui::Slider::new(&mut shown, 0.0..=end).suffix(" s"))
                .changed()
            {
                w.time = shown;
                self.live.clock_s = 0.0;
            }
            let label = if self.live.playing { "⏸" } else { "▶" };
            if ui
                .button(label)
                .on_hover_text("run the rain clock")
                .clicked()
            {
                self.live.playing = !self.live.playing;
            }
        });
        if w.rain_timeline.is_none() {
            let mut stops = w.stopped_after.is_some();
            ui.horizontal(|ui| {
                ui.checkbox(&mut stops, "rain stops after");
                let mut s = w.stopped_after.unwrap_or(600.0);
                if stops {
                    ui.add(
                        egui::DragValue::new(&mut s)
                            .range(0.0..=86400.0)
                            .suffix(" s"),
                    );
                }
                w.stopped_after = stops.then_some(s);
            });
        }
        ui.horizontal(|ui| {
            for (label, sky) in [
                ("day", Sky::Day),
                ("overcast", Sky::Overcast),
                ("night", Sky::Night),
            ] {
                ui.radio_value(&mut w.sky, sky, label);
            }
        });
        ui.horizontal(|ui| {
            ui.label("sun");
            ui.add(
                egui::DragValue::new(&mut w.sun.altitude_deg)
                    .range(-30.0..=90.0)
                    .suffix("° alt"),
            );
            ui.add(
                egui::DragValue::new(&mut w.sun.azimuth_deg)
                    .range(0.0..=360.0)
                    .suffix("° az"),
            );
        });
        ui.horizontal(|ui| {
            ui.label("clouds");
            ui.add(egui::Slider::new(&mut w.cloudiness, 0.0..=1.0));
        });
        ui.horizontal(|ui| {
            ui.label("cars");
            ui.add(
                egui::Slider::new(
                    &mut scene.traffic.speed_kmh,
                    0.0..=rainforge_presets::preset::Traffic::MAX_SPEED_KMH,
                )
                .suffix(" km/h"),
            )
            .on_hover_text("speed of the traffic: tyres throw spray above about 48 km/h");
        });
        water_controls(ui, &mut scene.water);
        let w = &mut scene.weather;
        ui.horizontal(|ui| {
            ui.label("wind");
            ui.add(
                egui::DragValue::new(&mut w.wind.speed)
                    .range(0.0..=40.0)
                    .suffix(" m/s"),
            );
            ui.add(
                egui::DragValue::new(&mut w.wind.direction_deg)
                    .range(0.0..=360.0)
                    .suffix("°"),
            );
        });
        let (_, d) = weather_at(w, w.time);
        egui::Grid::new("derived").num_columns(2).show(ui, |ui| {
            ui.label("intensity");
            ui.label(d.intensity);
            ui.end_row();
            ui.label("wetness");
            ui.label(format!("{:.2}", d.wetness.value));
            ui.end_row();
            ui.label("water level");
            ui.label(format!("{:.2}", d.water_level.value));
            ui.end_row();
            ui.label("visibility");
            ui.label(format!("{:.0} m", d.visibility_m.value));
            ui.end_row();
            ui.label("drops");
            ui.label(format!("{:.0} /m³", d.drops_per_m3.value));
            ui.end_row();
        });
        let seed = scene.seed;
        let water = scene.water;
        let water_changed = water != self.session.doc().preset.water;
        self.session.set_conditions(scene);
        if water_changed {
            self.water_changed(water, seed);
        }
    }

    /// New water knobs: shown when unstable or malformed, else sent.
    fn water_changed(&mut self, water: rainforge_presets::water::WaterSim, seed: u64) {
        if let Some(problem) = self.live.send_water(water, seed) {
            self.set_status(problem);
        }
    }
}

/// The water simulations' knobs (the preset's `water`): on/off, and per
/// grid its wave speed, damping and strength.
fn water_controls(ui: &mut egui::Ui, water: &mut rainforge_presets::water::WaterSim) {
    ui.collapsing("water", |ui| {
        ui.checkbox(&mut water.simulation, "simulation")
            .on_hover_text("rain ripples and the waves wheels push through puddles");
        for (name, g, fastest) in [
            ("ripples", &mut water.ripples, 1.0),
            ("waves", &mut water.waves, 5.0),
        ] {
            ui.label(name);
            ui.horizontal(|ui| {
                ui.add(
                    egui::DragValue::new(&mut g.speed_m_s)
                        .range(0.01..=fastest)
                        .speed(0.01)
                        .suffix(" m/s"),
                )
                .on_hover_text("wave speed");
                ui.add(
                    egui::DragValue::new(&mut g.damping)
                        .range(0.5..=1.0)
                        .speed(0.001)
                        .prefix("damping "),
                );
                ui.add(
                    egui::DragValue::new(&mut g.strength)
                        .range(0.0..=10.0)
                        .speed(0.05)
                        .prefix("strength "),
                );
            });
        }
    });
}
