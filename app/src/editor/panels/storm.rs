//! The weather panel's storm: the rain rate over time as a plot of its
//! keys, with wetness and water level below it and the preview's time
//! marked. A key is dragged to move it, a double click adds one, a right
//! click removes one; each press is one undo step, as every weather knob.

use egui_plot::{Line, Plot, PlotPoint, PlotPoints, Points, VLine};
use rainforge_presets::weather::{Interpolation, RainTimeline, Weather};

/// How near (points) the pointer must be to a key to take it.
const GRAB: f32 = 10.0;
/// Samples of the curves along the plot.
const SAMPLES: usize = 241;

const RATE: egui::Color32 = egui::Color32::from_rgb(70, 130, 230);
const WETNESS: egui::Color32 = egui::Color32::from_rgb(230, 140, 40);
const WATER: egui::Color32 = egui::Color32::from_rgb(40, 170, 150);
const NOW: egui::Color32 = egui::Color32::from_rgb(220, 60, 60);

fn view_id() -> egui::Id {
    egui::Id::new("rainforge storm view")
}

/// Where (seconds, mm/h) was drawn on screen in the last frame's storm
/// plot, if one was shown: how a test points at a key as a user does.
pub fn screen_of(ctx: &egui::Context, t_s: f32, rate: f32) -> Option<egui::Pos2> {
    let transform: egui_plot::PlotTransform = ctx.data(|d| d.get_temp(view_id()))?;
    Some(transform.position_from_point(&PlotPoint::new(t_s as f64 / 60.0, rate as f64)))
}

/// What a pointer did to the keys.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum KeyEdit {
    /// Key `index` dragged to (seconds, mm/h).
    Move(usize, f32, f32),
    /// A key added at (seconds, mm/h).
    Add(f32, f32),
    Remove(usize),
}

/// Applies a pointer's edit to the timeline.
pub fn apply(tl: &mut RainTimeline, edit: KeyEdit) {
    match edit {
        KeyEdit::Move(i, t, r) => tl.move_key(i, t, r),
        KeyEdit::Add(t, r) => {
            tl.add_key(t, r);
        }
        KeyEdit::Remove(i) => {
            tl.remove_key(i);
        }
    }
}

/// The storm's controls: a constant rate becomes a timeline (and back), the
/// interpolation, and the plot of its keys.
pub(super) fn storm_ui(ui: &mut egui::Ui, w: &mut Weather) {
    if w.rain_timeline.is_none() {
        if ui
            .button("storm timeline")
            .on_hover_text("make the rain a rate that changes over time")
            .clicked()
        {
            let tl = RainTimeline::of_constant(w.rain_rate, w.stopped_after);
            w.set_timeline(RainTimeline {
                interpolation: Interpolation::Linear,
                ..tl
            });
        }
        return;
    }
    let now_rate = w.rate_at(w.time);
    ui.horizontal(|ui| {
        if ui
            .button("constant rate")
            .on_hover_text("rain at the rate falling now, from time 0")
            .clicked()
        {
            w.set_constant_rate(now_rate);
        }
        if let Some(tl) = &mut w.rain_timeline {
            ui.radio_value(&mut tl.interpolation, Interpolation::Linear, "linear");
            ui.radio_value(&mut tl.interpolation, Interpolation::Step, "steps");
        }
    });
    let Some(tl) = w.rain_timeline.clone() else {
        return;
    };
    let id = ui.id().with("storm key");
    // a drag holds its key and the plot's span, so the axis does not
    // rescale under the pointer while the last key moves
    let held: Option<(Option<usize>, f64)> = ui.data(|d| d.get_temp(id));
    let span = held.map_or(w.plot_span() as f64, |h| h.1);
    let dragged = held.and_then(|h| h.0);
    let minutes = |t: f64| t / 60.0;
    // the curves do not depend on the preview's time: stepped again only
    // when the storm or the span changes, not every frame the clock runs
    let key = (
        Weather {
            time: 0.0,
            ..w.clone()
        },
        span,
    );
    let cache = ui.id().with("storm curves");
    type Curves = (
        Weather,
        f64,
        std::sync::Arc<Vec<rainforge_presets::weather::Sample>>,
    );
    let cached: Option<Curves> = ui.data(|d| d.get_temp(cache));
    let samples = match cached {
        Some((cw, cs, samples)) if cw == key.0 && cs == key.1 => samples,
        _ => {
            let samples = std::sync::Arc::new(w.over_time(span as f32, SAMPLES));
            ui.data_mut(|d| d.insert_temp(cache, (key.0, key.1, samples.clone())));
            samples
        }
    };
    let peak = tl.keys.iter().map(|k| k.1 as f64).fold(1.0, f64::max);
    let now = minutes(w.time as f64);
    let keys: Vec<[f64; 2]> = tl
        .keys
        .iter()
        .map(|&(t, r)| [minutes(t as f64), r as f64])
        .collect();
    let shown = Plot::new("storm rate")
        .height(130.0)
        .allow_drag(false)
        .allow_zoom(false)
        .allow_scroll(false)
        .allow_boxed_zoom(false)
        .allow_double_click_reset(false)
        .include_x(0.0)
        .include_x(minutes(span))
        .include_y(0.0)
        .include_y(peak * 1.15)
        .y_axis_label("mm/h")
        .link_axis("storm", [true, false])
        .show(ui, |p| {
            p.line(
                Line::new(
                    "rain rate",
                    PlotPoints::from(
                        samples
                            .iter()
                            .map(|s| [minutes(s.time_s), s.rain_rate_mm_h])
                            .collect::<Vec<_>>(),
                    ),
                )
                .color(RATE),
            );
            p.points(
                Points::new("keys", PlotPoints::from(keys.clone()))
                    .radius(5.0)
                    .color(RATE),
            );
            p.vline(VLine::new("now", now).color(NOW));
        });
    let (response, transform) = (&shown.response, &shown.transform);
    ui.ctx().data_mut(|d| d.insert_temp(view_id(), *transform));
    let pointer = response.interact_pointer_pos().or(response.hover_pos());
    let key_at = |pos: egui::Pos2| {
        keys.iter()
            .enumerate()
            .map(|(i, k)| {
                let at = transform.position_from_point(&PlotPoint::new(k[0], k[1]));
                (i, at.distance(pos))
            })
            .filter(|(_, d)| *d <= GRAB)
            .min_by(|a, b| a.1.total_cmp(&b.1))
            .map(|(i, _)| i)
    };
    let nearest = pointer.and_then(key_at);
    let value = |pos: egui::Pos2| {
        let v = transform.value_from_position(pos);
        ((v.x * 60.0) as f32, v.y as f32)
    };
    let mut edit = None;
    if response.drag_started() {
        // the key under the press, not where the pointer has moved since
        let pressed = ui.input(|i| i.pointer.press_origin()).and_then(key_at);
        ui.data_mut(|d| d.insert_temp(id, (pressed, span)));
    }
    if response.dragged()
        && let (Some(i), Some(pos)) = (dragged, pointer)
    {
        let (t, r) = value(pos);
        edit = Some(KeyEdit::Move(i, t, r));
    }
    if response.drag_stopped() {
        ui.data_mut(|d| d.remove::<(Option<usize>, f64)>(id));
    }
    if response.double_clicked()
        && nearest.is_none()
        && let Some(pos) = pointer
    {
        let (t, r) = value(pos);
        edit = Some(KeyEdit::Add(t, r));
    }
    if response.secondary_clicked()
        && let Some(i) = nearest
    {
        edit = Some(KeyEdit::Remove(i));
    }
    if let (Some(e), Some(tl)) = (edit, &mut w.rain_timeline) {
        apply(tl, e);
    }
    if nearest.is_some() {
        response
            .clone()
            .on_hover_text("drag the key; right click removes it");
    }
    Plot::new("storm surface")
        .height(80.0)
        .allow_drag(false)
        .allow_zoom(false)
        .allow_scroll(false)
        .allow_boxed_zoom(false)
        .include_x(0.0)
        .include_x(minutes(span))
        .include_y(0.0)
        .include_y(1.0)
        .x_axis_label("min")
        .link_axis("storm", [true, false])
        .show(ui, |p| {
            for (name, colour, value) in [
                (
                    "wetness",
                    WETNESS,
                    (|s| s.wetness) as fn(&rainforge_presets::weather::Sample) -> f64,
                ),
                ("water level", WATER, |s| s.water_level),
            ] {
                p.line(
                    Line::new(
                        name,
                        PlotPoints::from(
                            samples
                                .iter()
                                .map(|s| [minutes(s.time_s), value(s)])
                                .collect::<Vec<_>>(),
                        ),
                    )
                    .color(colour),
                );
            }
            p.vline(VLine::new("now", now).color(NOW));
        });
    ui.horizontal_wrapped(|ui| {
        for (name, colour) in [
            ("rain rate", RATE),
            ("wetness", WETNESS),
            ("water level", WATER),
            ("now", NOW),
        ] {
            ui.colored_label(colour, name);
        }
    });
}
