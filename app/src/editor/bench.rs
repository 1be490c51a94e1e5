//! `rainforge bench --editor N`: the editor's UI frame time on a large graph,
//! headless (egui layout and tessellation, no window), with the preview
//! paused and running.

use super::files::Doc;
use super::{Editor, Options};
use std::io::Write;
use std::sync::Arc;
use std::time::{Duration, Instant};

fn frame(ctx: &egui::Context, editor: &mut Editor, t: f64, hover: egui::Pos2) -> Duration {
    frame_and_delay(ctx, editor, t, hover).0
}

/// A UI frame's time and the delay it asks before the next one.
fn frame_and_delay(
    ctx: &egui::Context,
    editor: &mut Editor,
    t: f64,
    hover: egui::Pos2,
) -> (Duration, Duration) {
    let input = egui::RawInput {
        screen_rect: Some(egui::Rect::from_min_size(
            egui::Pos2::ZERO,
            egui::vec2(1400.0, 860.0),
        )),
        time: Some(t),
        events: vec![egui::Event::PointerMoved(hover)],
        ..Default::default()
    };
    let start = Instant::now();
    let mut out = ctx.run_ui(input, |ui| editor.ui(ui));
    let _ = ctx.tessellate(std::mem::take(&mut out.shapes), out.pixels_per_point);
    // no painter here: the texture updates are measured as made, then dropped
    out.textures_delta.clear();
    let delay = out
        .viewport_output
        .get(&egui::ViewportId::ROOT)
        .map(|v| v.repaint_delay)
        .unwrap_or(Duration::MAX);
    (start.elapsed(), delay)
}

/// An editor on `doc` with its live preview on, keeping its state in
/// `state`.
fn previewing(doc: Doc, state: &std::path::Path) -> Editor {
    Editor::new(
        doc,
        Options {
            preview: true,
            state_dir: state.to_path_buf(),
            play: false,
        },
        Arc::new(|| {}),
    )
}

/// Measures and writes the figures to `report`; the error says what was asked
/// wrong.
pub fn run(report: &mut dyn Write, nodes: usize, frames: u32) -> Result<(), String> {
    if !(1..=20_000).contains(&nodes) {
        return Err("--editor takes 1 to 20000 nodes".into());
    }
    let state = std::env::temp_dir().join(format!("rainforge-bench-state-{}", std::process::id()));
    let graph = rainforge_graph::ops::big_graph(nodes);
    let n = graph.nodes.len();
    let mut doc = Doc::builtin("wet-asphalt").ok_or("no preset")?;
    doc.preset.graph = graph;
    let ctx = egui::Context::default();
    let mut editor = previewing(doc, &state);
    let mut t = 0.0;
    // warm up: compile, first preview frame, fonts
    for _ in 0..5 {
        t += 1.0 / 60.0;
        frame(&ctx, &mut editor, t, egui::pos2(600.0, 400.0));
    }
    editor.wait_for_compile(Duration::from_secs(60));
    let median = |mut v: Vec<f64>| {
        v.sort_by(f64::total_cmp);
        v[v.len() / 2]
    };
    let mut measure = |editor: &mut Editor, paused: bool| {
        editor.live.paused = paused;
        editor.live.playing = !paused;
        let mut v = Vec::new();
        for i in 0..frames {
            t += 1.0 / 60.0;
            let hover = egui::pos2(400.0 + (i % 50) as f32 * 4.0, 400.0);
            v.push(frame(&ctx, editor, t, hover).as_secs_f64() * 1e3);
        }
        median(v)
    };
    let paused = measure(&mut editor, true);
    let before = editor.live.frames;
    let running = measure(&mut editor, false);
    let shown = editor.live.frames - before;
    // every node on screen at once (Home)
    editor.frame_nodes(&[]);
    let culled = editor.view.culled;
    let overviewed = editor.view.overviewed;
    let (given, wires) = editor.view.wires_given();
    let all_paused = measure(&mut editor, true);
    let all_running = measure(&mut editor, false);
    // node previews on for every node, at the opening view: the UI frame
    // with them drawn, and their refresh in the background
    editor.opening_view();
    editor.previews.all = true;
    measure(&mut editor, true);
    editor.wait_for_previews(&ctx, Duration::from_secs(120));
    let refresh = editor
        .previews
        .atlas
        .as_ref()
        .map(|a| (a.tiles.len(), a.elapsed.as_secs_f64() * 1e3));
    let with_previews = measure(&mut editor, true);
    let drawn = editor.previews.drawn.len();
    editor.previews.all = false;

    // structural edits (a literal of the output changes, so the graph
    // recompiles): compile, the new material's pipeline, one frame
    let out = editor
        .graph()
        .nodes
        .iter()
        .find(|n| n.kind == rainforge_graph::MATERIAL_OUTPUT)
        .map(|n| n.id);
    let mut edits = Vec::new();
    if let Some(out) = out {
        for k in 0..5 {
            let swaps = editor.live.swaps;
            let value = rainforge_graph::Value::F32(0.05 + 0.1 * k as f32);
            let _ = editor.apply(rainforge_graph::Edit::SetLiteral {
                node: out,
                port: "metallic".into(),
                value: Some(value),
            });
            let deadline = Instant::now() + Duration::from_secs(120);
            while editor.live.swaps == swaps && Instant::now() < deadline {
                t += 1.0 / 60.0;
                frame(&ctx, &mut editor, t, egui::pos2(600.0, 400.0));
                let seen = editor.live.frames;
                editor.wait_for_preview(&ctx, seen, Duration::from_millis(50));
            }
            if let Some(e) = editor
                .live
                .structural_edit
                .filter(|_| editor.live.swaps > swaps)
            {
                edits.push(e);
            }
        }
    }
    let _ = std::fs::remove_dir_all(&state);
    // (the UI's clock goes on from the frames above)
    let clock = Instant::now();
    let base = t + 1.0;
    let rain = Doc::builtin("heavy-rain").ok_or("no preset")?;
    rain_preview(
        report,
        &ctx,
        (clock, base),
        rain,
        "heavy-rain, its effects on",
    )?;
    // every built-in effect graph, framed on its particles
    for (name, _) in rainforge_presets::effects::BUILTIN {
        let doc = Doc::builtin_effect(name).ok_or("no effect")?;
        let what = format!("the {name} effect graph, framed on it");
        rain_preview(report, &ctx, (clock, base), doc, &what)?;
    }
    let _ = writeln!(
        report,
        "editor UI frame, {n} nodes, 1400x860 points, median of {frames} (layout + tessellation, no window)"
    );
    let _ = writeln!(
        report,
        "(the opening view frames the whole graph: {overviewed} of the {n} nodes are drawn in overview, their titles readable and their rows as room, {culled} lie outside it and only take their room; {given} of the {wires} wires may show there and are drawn)"
    );
    let _ = writeln!(report, "{:<30} {:>9} {:>7}", "view, preview", "ms", "FPS");
    for (label, ms) in [
        ("opening view, paused", paused),
        ("opening view, running", running),
        ("all nodes in view, paused", all_paused),
        ("all nodes in view, running", all_running),
    ] {
        let _ = writeln!(report, "{label:<30} {ms:>9.2} {:>7.1}", 1000.0 / ms);
    }
    let _ = writeln!(
        report,
        "{:<30} {with_previews:>9.2} {:>7.1}   ({drawn} node previews drawn)",
        "opening view, node previews",
        1000.0 / with_previews
    );
    match refresh {
        Some((n, ms)) => drop(writeln!(
            report,
            "node previews of the {n} nodes in view: refreshed in {ms:.1} ms in the background (one evaluation of the graph per texel of a {0}x{0} patch, one atlas)",
            super::previews::TILE
        )),
        None => drop(writeln!(report, "node previews: none arrived")),
    }
    let _ = writeln!(
        report,
        "preview frames shown while running: {shown} ({})",
        editor.live.status
    );
    if edits.is_empty() {
        let _ = writeln!(
            report,
            "structural edit to pixels: no preview frame arrived"
        );
    } else {
        let ms = |f: &dyn Fn(&super::StructuralEdit) -> Duration| {
            median(edits.iter().map(|e| f(e).as_secs_f64() * 1e3).collect())
        };
        let _ = writeln!(
            report,
            "structural edit to pixels, median of {}: {:.1} ms (compile {:.1} + material pipeline {:.1} + frame {:.1}); renderer built {} time(s), material swapped {} time(s)",
            edits.len(),
            ms(&|e| e.total()),
            ms(&|e| e.compile),
            ms(&|e| e.pipeline),
            ms(&|e| e.frame),
            editor.live.builds,
            editor.live.swaps
        );
    }
    Ok(())
}

/// The live preview of a document (a rain preset, an effect graph) with the
/// rain clock playing, in real time: UI frames as a window runs them (when
/// the UI asks for one, at most 60 a second, or when a preview frame
/// arrives), each advancing the clock by its own time; the preview frames
/// that arrive in 10 s, at the size the panel gives them.
fn rain_preview(
    report: &mut dyn Write,
    ctx: &egui::Context,
    (start, base): (Instant, f64),
    doc: Doc,
    what: &str,
) -> Result<(), String> {
    let state = std::env::temp_dir().join(format!("rainforge-bench-rain-{}", std::process::id()));
    let mut editor = previewing(doc, &state);
    let now = |s: &Instant| base + s.elapsed().as_secs_f64();
    for _ in 0..5 {
        frame(ctx, &mut editor, now(&start), egui::pos2(600.0, 400.0));
    }
    editor.wait_for_compile(Duration::from_secs(60));
    // the first frame (the effects' start) before the clock plays
    let seen = editor.live.frames;
    frame(ctx, &mut editor, now(&start), egui::pos2(600.0, 400.0));
    editor.wait_for_preview(ctx, seen, Duration::from_secs(120));
    editor.live.paused = false;
    editor.live.playing = true;
    let clock = editor.live.clock_s;
    let before = editor.live.frames;
    let t0 = Instant::now();
    let mut renders = Vec::new();
    let mut counted = editor.live.frames;
    while t0.elapsed() < Duration::from_secs(10) {
        let (_, delay) = frame_and_delay(ctx, &mut editor, now(&start), egui::pos2(600.0, 400.0));
        if editor.live.frames > counted {
            counted = editor.live.frames;
            renders.extend(editor.live.render);
        }
        // the next UI frame: when asked, or when the next preview frame
        // arrives (a window wakes for it)
        let next = Instant::now() + delay.clamp(Duration::from_millis(16), Duration::from_secs(1));
        let frames = editor.live.frames;
        while Instant::now() < next && t0.elapsed() < Duration::from_secs(10) {
            let left = next.saturating_duration_since(Instant::now());
            let arrived = editor.wait_for_preview(ctx, frames, left.min(Duration::from_millis(20)));
            if editor.live.frames > counted {
                counted = editor.live.frames;
                renders.extend(editor.live.render);
            }
            if arrived {
                break;
            }
        }
    }
    let secs = t0.elapsed().as_secs_f64();
    let shown = editor.live.frames - before;
    let rain_s = editor.session.doc().preset.weather.time - clock;
    renders.sort();
    let median = renders
        .get(renders.len() / 2)
        .map(|d| format!("{:.0} ms", d.as_secs_f64() * 1e3))
        .unwrap_or_else(|| "none".into());
    let [w, h] = editor.live.last_size;
    let _ = writeln!(
        report,
        "live preview of {what}, the rain clock playing ({rain_s:.0} s of rain in {secs:.1} s): {shown} frames, {:.2} frames a second at {w}x{h} (median render {median}; {})",
        shown as f64 / secs,
        editor.live.status
    );
    let _ = std::fs::remove_dir_all(&state);
    Ok(())
}
